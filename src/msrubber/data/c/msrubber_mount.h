/*
 * msrubber: one MS-rubber mount with its controller, stepped once per sample by a host that owns the car
 * (the C form of msrubber.simulation.mount, held to it by a differential test). C99, no heap, no
 * globals, double only; the state is a struct, and a step writes the next state into another struct,
 * so that a host can try a step again (an implicit integrator's iteration) by keeping the old one.
 *
 * A step from t to t + dt takes the device's deflection [m] and its rate [m/s] at t + dt and the corner's
 * measured outputs at t + dt (kept for the next step). Its law reads, as the package's engine does, the
 * measured outputs of the previous sample, and its inverse model the deflection predicted from the
 * previous sample (d + dt r + dt^2/2 a, with a the deflection's Newmark acceleration; predictor 1: without
 * it). The field follows the command through the actuator's lag and slew limit.
 */
#ifndef MSRUBBER_MOUNT_H
#define MSRUBBER_MOUNT_H

#include "msrubber_material.h"

/* A corner's law (msrubber.control.laws.corner_law): code MSR_LAW_*, the constant or on field [T], the gain
 * of the desired force on the measured outputs (MSR_SENSOR_* order) [N per unit], and the rubber's linear
 * stiffness [N/m] added to it when linear_plus_u is 1 (the force law "linear+u"). */
typedef struct {
    int code;
    double field;
    double gain[MSR_N_SENSORS];
    double k_lin;
    int linear_plus_u;
} msr_law;

/* Everything the mount needs and its committed state. */
typedef struct {
    msr_material material;
    msr_device device;
    msr_law law;
    double dt;              /* the step of the coefficients below [s] */
    int exact;              /* Maxwell update: 1 exact for linear strain, 0 the paper's Eq. (6) */
    int method;             /* inverse model: 0 bisection, 1 robust */
    double B_lo, B_hi, tol; /* field range and tolerance [T] */
    int predictor;          /* 0 Newmark's deflection predictor, 1 without the acceleration */
    msr_coeffs coeffs;
    msr_grid_table table;
    msr_actuator actuator;
    msr_state state;        /* the material at the last sample */
    double y_prev[MSR_N_SENSORS];
    double deflection_prev, rate_prev, acceleration_prev;
    double B_prev;          /* the last applied field [T]; -1 before the first step */
} msr_mount;

/* What a step returns: the device's force on the body [N] (the rubber, the parallel spring and the damper;
 * the sign of msrubber simulate's rubber_force_N), the rubber's force alone [N], the applied field [T],
 * the desired force [N] (NaN for a law without one), whether the inverse model saturated, and a status
 * (0 ok, 1 a non-finite input). */
typedef struct {
    double force;
    double rubber_force;
    double field;
    double desired_force;
    int saturated;
    int status;
} msr_mount_output;

/* A mount at rest: the material unstrained, the field at the law's constant field (or the bottom of the
 * range for a controlled law... 0, as the engine's controlled magnet starts off), the measured outputs y0
 * at the start. */
void msr_mount_init(msr_mount *mt, const msr_material *m, const msr_device *d, const msr_law *law, double dt,
                    int exact, int method, double B_lo, double B_hi, double tol, double tau_b, double slew,
                    int predictor, double deflection0, double rate0, const double y0[MSR_N_SENSORS]);

/* The force at rest (the output before the first step). */
msr_mount_output msr_mount_rest_output(const msr_mount *mt);

/* One step of dt [s] (the coefficients are recomputed if it differs from the mount's) to the deflection and
 * rate at its end, with the measured outputs there; the next state into next (which may not alias mt). */
msr_mount_output msr_mount_step(const msr_mount *mt, double dt, double deflection, double deflection_velocity,
                                const double y[MSR_N_SENSORS], msr_mount *next);

#endif
