/*
 * msrubber: the MS-rubber material of Wang et al. (2021), its inverse model and the field actuator,
 * in C99 with no dependencies beyond <math.h>: fixed-size state in structs, no heap, no globals,
 * double only. The equations are those of the compiled kernels of the Python package msrubber
 * (msrubber.materials.kernels, msrubber.inverse.kernels); a differential test holds this code to them.
 *
 * The sizes (Maxwell elements, the robust method's grid) and the parameters are in the generated header
 * msrubber_params.h. Units: strain [-], stress [Pa], field [T], time [s].
 *
 * Compile with -ffp-contract=off (no fused multiply-add), so that the arithmetic is the Python
 * kernels' own, operation by operation.
 */
#ifndef MSRUBBER_MATERIAL_H
#define MSRUBBER_MATERIAL_H

#include "msrubber_params.h"

#if MSR_N_MAXWELL > 0
#define MSR_NM_ALLOC MSR_N_MAXWELL
#else
#define MSR_NM_ALLOC 1
#endif

#if MSR_N_GRID < 2
#error "MSR_N_GRID must be >= 2"
#endif

/* Material parameters: p = {mu_e0 [Pa], tau_fmax0 [Pa], gamma_half0 [-], B_s [T], delta1, delta2,
 * delta3 [-]}, Maxwell moduli G [Pa] and relaxation times eta [s]. */
typedef struct {
    double p[7];
    double G[MSR_NM_ALLOC];
    double eta[MSR_NM_ALLOC];
} msr_material;

/* Committed state of the material: the strain and direction of the last step, the last reversal point
 * and its friction stress, the friction stress of the last step, the Maxwell stresses. */
typedef struct {
    double gamma_prev;
    double direction;
    double gamma_s;
    double tau_fs;
    double tau_f_prev;
    double tau_m[MSR_NM_ALLOC];
} msr_state;

/* Per-element coefficients of the recursive Maxwell update for one time step. */
typedef struct {
    double decay[MSR_NM_ALLOC];
    double gain[MSR_NM_ALLOC];
} msr_coeffs;

/* The result of an inverse solve. */
typedef struct {
    double field;      /* [T] */
    double stress;     /* the stress at that field [Pa] */
    int saturated;     /* 1: the target is out of the field range (the closest stress is returned) */
    int evaluations;   /* material evaluations */
} msr_inverse_result;

/* The field law at the robust method's grid of a field range (and its two ends, the bisection's first
 * evaluations), computed once by msr_grid_table_init: a solve then skips the tanh there, with the same
 * numbers. */
typedef struct {
    double B_lo;
    double B_hi;
    double mu_e[MSR_N_GRID];
    double tau_fmax[MSR_N_GRID];
    double gamma_half[MSR_N_GRID];
} msr_grid_table;

/* Field actuator: first-order lag tau_b [s] (0: none) and slew limit [T/s] (0: none). */
typedef struct {
    double tau_b;
    double slew;
    double lag;        /* exp(-dt / tau_b), set by msr_actuator_init */
    double dt;
    double field;      /* the applied field [T] */
} msr_actuator;

/* The device (msrubber.vehicle.MSRubberDevice): shear strain per metre of deflection [1/m], force per
 * unit stress [m^2] (stacks x layer area), the parallel spring [N/m] and damper [N s/m]. */
typedef struct {
    double strain_per_deflection;
    double force_per_stress;
    double parallel_stiffness;
    double damping;
} msr_device;

/* Eqs. (8)-(10): the field-dependent mu_e [Pa], tau_fmax [Pa], gamma_half [-] at field B [T]. */
void msr_field_dependent(const double p[7], double B, double *mu_e, double *tau_fmax, double *gamma_half);

/* The Maxwell coefficients for step dt [s]; exact = 1: exact for linear strain over the step, 0: the
 * paper's Eq. (6). */
void msr_maxwell_coefficients(const msr_material *m, double dt, int exact, msr_coeffs *c);

/* A state at rest at strain gamma0. */
void msr_state_init(msr_state *s, double gamma0);

/* One step to strain gamma at field B: returns the stress [Pa], writes the tangent d stress / d gamma
 * [Pa] (if tangent is not NULL) and the new state into out (which may not alias s). */
double msr_step(const msr_material *m, const msr_coeffs *c, const msr_state *s, double gamma, double B,
                msr_state *out, double *tangent);

/* The field law at the grid of [B_lo, B_hi] [T]. */
void msr_grid_table_init(msr_grid_table *t, const msr_material *m, double B_lo, double B_hi);

/* The inverse model: the field in [B_lo, B_hi] whose stress at strain gamma (a trial step from s, which
 * is not modified) is target [Pa]. method 0: the paper's bisection, Eqs. (12)-(18); 1: the robust method
 * (every sign change on a grid of MSR_N_GRID fields, Brent on the bracket nearest B_prev; B_prev < 0: no
 * preference). tol [T]. table: msr_grid_table_init of the same material and range, or NULL (the same
 * result, computed in full). */
msr_inverse_result msr_inverse(int method, const msr_material *m, const msr_coeffs *c, const msr_grid_table *table,
                               const msr_state *s, double gamma, double target, double B_lo, double B_hi, double tol,
                               double B_prev);

/* One step of the device to deflection [m] and its rate [m/s] at field B [T]: returns the device's force on
 * the body [N], the rubber's (force_per_stress x stress) plus the parallel spring and damper; writes the
 * rubber's force alone into rubber_force (if not NULL; simulate's rubber_force_N) and the new state into
 * out. */
double msr_device_step(const msr_device *d, const msr_material *m, const msr_coeffs *c, const msr_state *s,
                       double deflection, double deflection_velocity, double B, msr_state *out, double *rubber_force);

/* The field for a desired rubber force [N] at the step to deflection [m]: the inverse model on the stress
 * force / force_per_stress at the strain of the deflection (the result's stress is in Pa; times
 * force_per_stress it is the rubber's force). */
msr_inverse_result msr_device_required_field(int method, const msr_device *d, const msr_material *m,
                                             const msr_coeffs *c, const msr_grid_table *table, const msr_state *s,
                                             double deflection, double force, double B_lo, double B_hi, double tol,
                                             double B_prev);

/* The actuator at rest at field B0 for steps of dt [s]. */
void msr_actuator_init(msr_actuator *a, double tau_b, double slew, double dt, double B0);

/* The applied field after one step towards the command B [T] (lag, then slew); returns it. */
double msr_actuator_step(msr_actuator *a, double B);

#endif
