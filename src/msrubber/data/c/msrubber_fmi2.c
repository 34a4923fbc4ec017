/*
 * msrubber: the mount and its controller as an FMI 2.0 co-simulation FMU (msrubber export fmu).
 *
 * The value references, the start values and the variables' roles are generated into
 * msrubber_fmu_vars.h (MSR_VR_*, MSR_FMU_GUID) from the table in msrubber.export.fmu, which also writes
 * modelDescription.xml; the equations are msrubber_mount.c's.
 *
 * Step semantics: fmi2DoStep(t, h) advances the mount from t to t + h to the deflection and rate set as
 * inputs, read as their values at t + h (the end of the step, as a force element of an implicit
 * integrator: a master that iterates a step restores the state with fmi2SetFMUstate and steps again), and
 * keeps the measured outputs set with them for the next step's law. An explicit master that sets the
 * values at t couples one step late. Every allocation goes through the host's allocateMemory.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "msrubber_fmi2.h"
#include "msrubber_mount.h"
#include "msrubber_fmu_vars.h"

enum { MODE_INSTANTIATED, MODE_INITIALISATION, MODE_STEP, MODE_TERMINATED, MODE_ERROR };

typedef struct {
    double real[MSR_N_REALS];
    int integer[MSR_N_INTEGERS];
    int boolean[MSR_N_BOOLEANS];
    int mode;
    double time;
    msr_mount mount;
    msr_mount_output out;
} msr_fmu_state;

typedef struct {
    fmi2CallbackFunctions cb;
    char name[128];
    msr_fmu_state s;
} msr_fmu;

static void msr_log(msr_fmu *f, fmi2Status status, const char *message)
{
    if (f->cb.logger != NULL) {
        f->cb.logger(f->cb.componentEnvironment, f->name, status, status == fmi2OK ? "logAll" : "logStatusError",
                     "%s", message);
    }
}

static void msr_device_of(const msr_fmu_state *s, msr_device *d)
{
    int per_stack = s->integer[MSR_VR_LAYERS] / s->integer[MSR_VR_STACKS];
    d->strain_per_deflection = 1.0 / (per_stack * s->real[MSR_VR_LAYER_THICKNESS]);
    d->force_per_stress = s->integer[MSR_VR_STACKS] * s->real[MSR_VR_LAYER_AREA];
    d->parallel_stiffness = s->real[MSR_VR_PARALLEL_STIFFNESS];
    d->damping = s->real[MSR_VR_DAMPING];
}

static void msr_law_of(const msr_fmu_state *s, msr_law *law)
{
    law->code = s->integer[MSR_VR_LAW];
    law->field = s->real[MSR_VR_LAW_FIELD];
    law->gain[MSR_SENSOR_SUSPENSION_DEFLECTION] = s->real[MSR_VR_GAIN_SUSPENSION_DEFLECTION];
    law->gain[MSR_SENSOR_TIRE_DEFLECTION] = s->real[MSR_VR_GAIN_TIRE_DEFLECTION];
    law->gain[MSR_SENSOR_BODY_VELOCITY] = s->real[MSR_VR_GAIN_BODY_VELOCITY];
    law->gain[MSR_SENSOR_WHEEL_VELOCITY] = s->real[MSR_VR_GAIN_WHEEL_VELOCITY];
    law->k_lin = s->real[MSR_VR_K_LIN];
    law->linear_plus_u = s->integer[MSR_VR_LINEAR_PLUS_U];
}

static void msr_sensors_of(const msr_fmu_state *s, double y[MSR_N_SENSORS])
{
    y[MSR_SENSOR_SUSPENSION_DEFLECTION] = s->real[MSR_VR_DEFLECTION];
    y[MSR_SENSOR_TIRE_DEFLECTION] = s->real[MSR_VR_TIRE_DEFLECTION];
    y[MSR_SENSOR_BODY_VELOCITY] = s->real[MSR_VR_BODY_VELOCITY];
    y[MSR_SENSOR_WHEEL_VELOCITY] = s->real[MSR_VR_WHEEL_VELOCITY];
}

/* the parameters' checks; NULL if they are fine, else the reason */
static const char *msr_check(const msr_fmu_state *s)
{
    const double *r = s->real;
    if (s->integer[MSR_VR_LAYERS] < 1 || s->integer[MSR_VR_STACKS] < 1
        || s->integer[MSR_VR_LAYERS] % s->integer[MSR_VR_STACKS] != 0) {
        return "layers must be a positive multiple of stacks";
    }
    if (!(r[MSR_VR_LAYER_THICKNESS] > 0.0) || !(r[MSR_VR_LAYER_AREA] > 0.0) || !(r[MSR_VR_PARALLEL_STIFFNESS] >= 0.0)
        || !(r[MSR_VR_DAMPING] >= 0.0)) {
        return "layer_thickness and layer_area must be > 0, parallel_stiffness and damping >= 0";
    }
    if (!(r[MSR_VR_B_LOWER] >= 0.0) || !(r[MSR_VR_B_UPPER] > r[MSR_VR_B_LOWER]) || !isfinite(r[MSR_VR_B_UPPER])) {
        return "the field range needs 0 <= B_lower < B_upper (finite)";
    }
    if (!(r[MSR_VR_TAU_B] >= 0.0) || !(r[MSR_VR_SLEW_RATE] >= 0.0) || !isfinite(r[MSR_VR_TAU_B])) {
        return "tau_b and slew_rate must be >= 0";
    }
    if (s->integer[MSR_VR_LAW] < MSR_LAW_CONSTANT_FIELD || s->integer[MSR_VR_LAW] > MSR_LAW_SEMI_ACTIVE_FORCE) {
        return "law must be 0 (constant field), 1 (on-off skyhook) or 2 (desired force)";
    }
    if (s->integer[MSR_VR_PREDICTOR] < 0 || s->integer[MSR_VR_PREDICTOR] > 1 || s->integer[MSR_VR_INVERSE_METHOD] < 0
        || s->integer[MSR_VR_INVERSE_METHOD] > 1) {
        return "predictor and inverse_method must be 0 or 1";
    }
    return NULL;
}

static void msr_outputs(msr_fmu_state *s)
{
    s->real[MSR_VR_FORCE] = s->out.force;
    s->real[MSR_VR_FIELD] = s->out.field;
    s->real[MSR_VR_DESIRED_FORCE] = s->out.desired_force;
    s->real[MSR_VR_RUBBER_FORCE] = s->out.rubber_force;
    s->boolean[MSR_VR_SATURATED] = s->out.saturated;
}

static void msr_start(msr_fmu_state *s, double step)
{
    msr_material m = MSR_MATERIAL_INIT;
    msr_device d;
    msr_law law;
    double y[MSR_N_SENSORS];
    msr_device_of(s, &d);
    msr_law_of(s, &law);
    msr_sensors_of(s, y);
    msr_mount_init(&s->mount, &m, &d, &law, step, MSR_EXACT, s->integer[MSR_VR_INVERSE_METHOD], s->real[MSR_VR_B_LOWER],
                   s->real[MSR_VR_B_UPPER], MSR_TOL, s->real[MSR_VR_TAU_B], s->real[MSR_VR_SLEW_RATE],
                   s->integer[MSR_VR_PREDICTOR], s->real[MSR_VR_DEFLECTION], s->real[MSR_VR_DEFLECTION_VELOCITY], y);
    s->out = msr_mount_rest_output(&s->mount);
    msr_outputs(s);
}

static void msr_defaults(msr_fmu_state *s)
{
    memset(s, 0, sizeof(*s));
    MSR_FMU_START(s->real, s->integer, s->boolean);
    s->mode = MODE_INSTANTIATED;
}

/* ------------------------------------------------------------------------------------------- FMI 2.0 */
MSR_FMI2_EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
MSR_FMI2_EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

MSR_FMI2_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[])
{
    (void)c; (void)on; (void)n; (void)cats;
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String location,
                                              const fmi2CallbackFunctions *cb, fmi2Boolean visible,
                                              fmi2Boolean logging)
{
    msr_fmu *f;
    (void)location; (void)visible; (void)logging;
    if (cb == NULL || cb->allocateMemory == NULL || cb->freeMemory == NULL) {
        return NULL;
    }
    if (type != fmi2CoSimulation || guid == NULL || strcmp(guid, MSR_FMU_GUID) != 0) {
        if (cb->logger != NULL) {
            cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                       "this FMU is co-simulation only, with the GUID %s", MSR_FMU_GUID);
        }
        return NULL;
    }
    f = (msr_fmu *)cb->allocateMemory(1, sizeof(msr_fmu));
    if (f == NULL) {
        return NULL;
    }
    memcpy((void *)&f->cb, cb, sizeof(*cb));
    snprintf(f->name, sizeof(f->name), "%s", name != NULL ? name : "msrubber_mount");
    msr_defaults(&f->s);
    return f;
}

MSR_FMI2_EXPORT void fmi2FreeInstance(fmi2Component c)
{
    msr_fmu *f = (msr_fmu *)c;
    if (f != NULL) {
        f->cb.freeMemory(f);
    }
}

MSR_FMI2_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol,
                                               fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop)
{
    msr_fmu *f = (msr_fmu *)c;
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    if (f == NULL || f->s.mode != MODE_INSTANTIATED) {
        return fmi2Error;
    }
    f->s.time = start;
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    msr_fmu *f = (msr_fmu *)c;
    if (f == NULL || f->s.mode != MODE_INSTANTIATED) {
        return fmi2Error;
    }
    f->s.mode = MODE_INITIALISATION;
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    msr_fmu *f = (msr_fmu *)c;
    const char *why;
    if (f == NULL || f->s.mode != MODE_INITIALISATION) {
        return fmi2Error;
    }
    why = msr_check(&f->s);
    if (why != NULL) {
        msr_log(f, fmi2Error, why);
        f->s.mode = MODE_ERROR;
        return fmi2Error;
    }
    msr_start(&f->s, MSR_DT);
    f->s.mode = MODE_STEP;
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Status fmi2Terminate(fmi2Component c)
{
    msr_fmu *f = (msr_fmu *)c;
    if (f == NULL) {
        return fmi2Error;
    }
    f->s.mode = MODE_TERMINATED;
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component c)
{
    msr_fmu *f = (msr_fmu *)c;
    if (f == NULL) {
        return fmi2Error;
    }
    msr_defaults(&f->s);
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[])
{
    msr_fmu *f = (msr_fmu *)c;
    size_t i;
    if (f == NULL) {
        return fmi2Error;
    }
    if (f->s.mode == MODE_INITIALISATION && msr_check(&f->s) == NULL) {
        msr_start(&f->s, MSR_DT);  /* the outputs at the start, from the values set so far */
    }
    for (i = 0; i < n; i++) {
        if (vr[i] >= MSR_N_REALS) {
            msr_log(f, fmi2Error, "unknown Real value reference");
            return fmi2Error;
        }
        value[i] = f->s.real[vr[i]];
    }
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[])
{
    msr_fmu *f = (msr_fmu *)c;
    size_t i;
    if (f == NULL) {
        return fmi2Error;
    }
    for (i = 0; i < n; i++) {
        if (vr[i] >= MSR_N_INTEGERS) {
            return fmi2Error;
        }
        value[i] = f->s.integer[vr[i]];
    }
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[])
{
    msr_fmu *f = (msr_fmu *)c;
    size_t i;
    if (f == NULL) {
        return fmi2Error;
    }
    for (i = 0; i < n; i++) {
        if (vr[i] >= MSR_N_BOOLEANS) {
            return fmi2Error;
        }
        value[i] = f->s.boolean[vr[i]];
    }
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[])
{
    (void)c; (void)vr; (void)value;
    return n == 0 ? fmi2OK : fmi2Error;
}

/* a variable's role (MSR_ROLE_*): what may be set when */
static fmi2Status msr_settable(msr_fmu *f, int role)
{
    if (role == MSR_ROLE_INPUT || role == MSR_ROLE_TUNABLE) {
        return fmi2OK;
    }
    if (role == MSR_ROLE_FIXED && (f->s.mode == MODE_INSTANTIATED || f->s.mode == MODE_INITIALISATION)) {
        return fmi2OK;
    }
    msr_log(f, fmi2Error, role == MSR_ROLE_FIXED ? "a fixed parameter can be set only before initialisation ends"
                                                 : "an output cannot be set");
    return fmi2Error;
}

MSR_FMI2_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[])
{
    static const int roles[MSR_N_REALS] = MSR_REAL_ROLES;
    msr_fmu *f = (msr_fmu *)c;
    size_t i;
    if (f == NULL) {
        return fmi2Error;
    }
    for (i = 0; i < n; i++) {
        if (vr[i] >= MSR_N_REALS || msr_settable(f, roles[vr[i]]) != fmi2OK) {
            return fmi2Error;
        }
        f->s.real[vr[i]] = value[i];
    }
    if (f->s.mode == MODE_STEP) {  /* the tunable law's numbers reach the running mount */
        msr_law_of(&f->s, &f->s.mount.law);
    }
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                          const fmi2Integer value[])
{
    msr_fmu *f = (msr_fmu *)c;
    size_t i;
    if (f == NULL) {
        return fmi2Error;
    }
    for (i = 0; i < n; i++) {
        if (vr[i] >= MSR_N_INTEGERS || msr_settable(f, MSR_ROLE_FIXED) != fmi2OK) {
            return fmi2Error;
        }
        f->s.integer[vr[i]] = value[i];
    }
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                          const fmi2Boolean value[])
{
    (void)c; (void)vr; (void)value;
    return n == 0 ? fmi2OK : fmi2Error;  /* the only Boolean is an output */
}

MSR_FMI2_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                         const fmi2String value[])
{
    (void)c; (void)vr; (void)value;
    return n == 0 ? fmi2OK : fmi2Error;
}

MSR_FMI2_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    msr_fmu *f = (msr_fmu *)c;
    msr_fmu_state *s;
    if (f == NULL || state == NULL) {
        return fmi2Error;
    }
    s = (msr_fmu_state *)*state;
    if (s == NULL) {
        s = (msr_fmu_state *)f->cb.allocateMemory(1, sizeof(msr_fmu_state));
        if (s == NULL) {
            return fmi2Error;
        }
    }
    *s = f->s;
    *state = s;
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    msr_fmu *f = (msr_fmu *)c;
    if (f == NULL || state == NULL) {
        return fmi2Error;
    }
    f->s = *(const msr_fmu_state *)state;
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    msr_fmu *f = (msr_fmu *)c;
    if (f == NULL || state == NULL) {
        return fmi2Error;
    }
    if (*state != NULL) {
        f->cb.freeMemory(*state);
        *state = NULL;
    }
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    (void)c; (void)state;
    *size = sizeof(msr_fmu_state);
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    (void)c;
    if (state == NULL || size < sizeof(msr_fmu_state)) {
        return fmi2Error;
    }
    memcpy(bytes, state, sizeof(msr_fmu_state));
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                                   fmi2FMUstate *state)
{
    msr_fmu *f = (msr_fmu *)c;
    msr_fmu_state *s;
    if (f == NULL || state == NULL || size != sizeof(msr_fmu_state)) {
        return fmi2Error;
    }
    s = (msr_fmu_state *)f->cb.allocateMemory(1, sizeof(msr_fmu_state));
    if (s == NULL) {
        return fmi2Error;
    }
    memcpy(s, bytes, sizeof(msr_fmu_state));
    *state = s;
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                                        const fmi2ValueReference z[], size_t nz,
                                                        const fmi2Real du[], fmi2Real dz[])
{
    (void)c; (void)u; (void)nu; (void)z; (void)nz; (void)du; (void)dz;
    return fmi2Error;  /* providesDirectionalDerivative = false */
}

MSR_FMI2_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)c; (void)vr; (void)n; (void)order; (void)value;
    return fmi2Error;  /* canInterpolateInputs = false */
}

MSR_FMI2_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)c; (void)vr; (void)n; (void)order; (void)value;
    return fmi2Error;  /* maxOutputDerivativeOrder = 0 */
}

MSR_FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior)
{
    msr_fmu *f = (msr_fmu *)c;
    msr_mount next;
    double y[MSR_N_SENSORS];
    msr_mount_output o;
    (void)no_prior;
    if (f == NULL || f->s.mode != MODE_STEP) {
        return fmi2Error;
    }
    if (!(h > 0.0) || fabs(t - f->s.time) > 1e-9 * (1.0 + fabs(t))) {
        msr_log(f, fmi2Error, "fmi2DoStep: the step must be > 0 and start at the FMU's time");
        return fmi2Error;
    }
    msr_sensors_of(&f->s, y);
    o = msr_mount_step(&f->s.mount, h, f->s.real[MSR_VR_DEFLECTION], f->s.real[MSR_VR_DEFLECTION_VELOCITY], y, &next);
    if (o.status != 0) {
        msr_log(f, fmi2Error, "fmi2DoStep: an input is not a finite number");
        return fmi2Error;
    }
    f->s.mount = next;
    f->s.out = o;
    f->s.time = t + h;
    msr_outputs(&f->s);
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Status fmi2CancelStep(fmi2Component c)
{
    (void)c;
    return fmi2Error;
}

MSR_FMI2_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)c; (void)s; (void)value;
    return fmi2Discard;
}

MSR_FMI2_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    msr_fmu *f = (msr_fmu *)c;
    if (f == NULL || s != fmi2LastSuccessfulTime) {
        return fmi2Discard;
    }
    *value = f->s.time;
    return fmi2OK;
}

MSR_FMI2_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)c; (void)s; (void)value;
    return fmi2Discard;
}

MSR_FMI2_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    (void)c; (void)s; (void)value;
    return fmi2Discard;
}

MSR_FMI2_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)c; (void)s; (void)value;
    return fmi2Discard;
}
