/*
 * msrubber: the mount and its controller (see msrubber_mount.h), operation for operation as
 * msrubber.simulation.mount.mount_path and the engine's pieces that it calls (_law_command,
 * _inverse_command, _actuate). Compile with -ffp-contract=off.
 */
#include <math.h>

#include "msrubber_mount.h"

void msr_mount_init(msr_mount *mt, const msr_material *m, const msr_device *d, const msr_law *law, double dt,
                    int exact, int method, double B_lo, double B_hi, double tol, double tau_b, double slew,
                    int predictor, double deflection0, double rate0, const double y0[MSR_N_SENSORS])
{
    int i;
    mt->material = *m;
    mt->device = *d;
    mt->law = *law;
    mt->dt = dt;
    mt->exact = exact;
    mt->method = method;
    mt->B_lo = B_lo;
    mt->B_hi = B_hi;
    mt->tol = tol;
    mt->predictor = predictor;
    msr_maxwell_coefficients(m, dt, exact, &mt->coeffs);
    msr_grid_table_init(&mt->table, m, B_lo, B_hi);
    /* a passive magnet has long been on; a controlled one starts off (the engine's start) */
    msr_actuator_init(&mt->actuator, tau_b, slew, dt, law->code == MSR_LAW_CONSTANT_FIELD ? law->field : 0.0);
    msr_state_init(&mt->state, 0.0);
    for (i = 0; i < MSR_N_SENSORS; i++) {
        mt->y_prev[i] = y0[i];
    }
    mt->deflection_prev = deflection0;
    mt->rate_prev = rate0;
    mt->acceleration_prev = 0.0;
    mt->B_prev = -1.0;
}

msr_mount_output msr_mount_rest_output(const msr_mount *mt)
{
    msr_mount_output o;
    o.rubber_force = 0.0;
    o.force = mt->device.parallel_stiffness * mt->deflection_prev + mt->device.damping * mt->rate_prev;
    o.field = mt->actuator.field;
    o.desired_force = NAN;
    o.saturated = 0;
    o.status = 0;
    return o;
}

/* engine._law_command for one corner: a held field (*held = 1), or the desired force (*held = 0) */
static double msr_law_command(const msr_law *law, const double y[MSR_N_SENSORS], double deflection_prev,
                              double B_lo, double predicted, int *held)
{
    int s;
    double u = 0.0;
    if (law->code == MSR_LAW_CONSTANT_FIELD) {
        *held = 1;
        return law->field;
    }
    if (law->code == MSR_LAW_SKYHOOK_ON_OFF) {
        *held = 1;
        return y[MSR_SENSOR_BODY_VELOCITY] * deflection_prev > 0.0 ? law->field : B_lo;
    }
    *held = 0;
    for (s = 0; s < MSR_N_SENSORS; s++) {
        u += law->gain[s] * y[s];
    }
    return law->linear_plus_u ? u + law->k_lin * predicted : u;
}

msr_mount_output msr_mount_step(const msr_mount *mt, double dt, double deflection, double deflection_velocity,
                                const double y[MSR_N_SENSORS], msr_mount *next)
{
    msr_mount_output o;
    double predicted, command, B, rubber;
    int held, i, finite = isfinite(deflection) && isfinite(deflection_velocity) && isfinite(dt) && dt > 0.0;
    for (i = 0; i < MSR_N_SENSORS; i++) {
        finite = finite && isfinite(y[i]);
    }
    *next = *mt;
    if (!finite) {
        o = msr_mount_rest_output(mt);
        o.force = NAN;
        o.status = 1;
        return o;
    }
    if (dt != mt->dt) {
        next->dt = dt;
        msr_maxwell_coefficients(&mt->material, dt, mt->exact, &next->coeffs);
        next->actuator.dt = dt;
        next->actuator.lag = mt->actuator.tau_b > 0.0 ? exp(-dt / mt->actuator.tau_b) : 0.0;
    }
    predicted = mt->deflection_prev + dt * mt->rate_prev;
    if (mt->predictor == 0) {
        predicted += 0.5 * dt * dt * mt->acceleration_prev;
    }
    command = msr_law_command(&mt->law, mt->y_prev, mt->deflection_prev, mt->B_lo, predicted, &held);
    o.desired_force = NAN;
    o.saturated = 0;
    if (!held) {
        msr_inverse_result r = msr_device_required_field(mt->method, &mt->device, &mt->material, &next->coeffs,
                                                         &mt->table, &mt->state, predicted, command, mt->B_lo,
                                                         mt->B_hi, mt->tol, mt->B_prev);
        o.desired_force = command;
        o.saturated = r.saturated;
        command = r.field;
    }
    B = msr_actuator_step(&next->actuator, command);
    o.force = msr_device_step(&mt->device, &mt->material, &next->coeffs, &mt->state, deflection, deflection_velocity,
                              B, &next->state, &rubber);
    o.rubber_force = rubber;
    o.field = B;
    o.status = 0;
    next->B_prev = B;
    for (i = 0; i < MSR_N_SENSORS; i++) {
        next->y_prev[i] = y[i];
    }
    next->acceleration_prev = 4.0 / (dt * dt) * (deflection - mt->deflection_prev - dt * mt->rate_prev)
                              - mt->acceleration_prev;
    next->deflection_prev = deflection;
    next->rate_prev = deflection_velocity;
    return o;
}
