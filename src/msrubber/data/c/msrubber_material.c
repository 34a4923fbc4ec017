/*
 * msrubber: the MS-rubber material, its inverse model and the field actuator in C99 (see
 * msrubber_material.h). Each function names the Python kernel it follows; the comments there give the
 * reasons (docs/interpretations.md M2, M4, I1, I4).
 */
#include <math.h>
#include <stddef.h>

#include "msrubber_material.h"

static double msr_abs(double x) { return x < 0.0 ? -x : x; }

/* materials.kernels.field_dependent */
void msr_field_dependent(const double p[7], double B, double *mu_e, double *tau_fmax, double *gamma_half)
{
    double t = tanh(B / p[3]);
    double t2 = t * t;
    *mu_e = (1.0 + p[6] * t2) * p[0];
    *tau_fmax = (1.0 + p[4] * t2) * p[1];
    *gamma_half = (1.0 + p[5] * t2) * p[2];
}

/* materials.kernels.friction_stress: Berg's smooth friction, Eq. (2), and its tangent */
static double msr_friction_stress(double gamma, double s, double gamma_s, double tau_fs, double tau_fmax,
                                  double gamma_half, double *dtau)
{
    double x = gamma - gamma_s;
    double se = s != 0.0 ? s : 1.0;
    double num = tau_fmax - se * tau_fs;
    double c = gamma_half * (1.0 - se * tau_fs / tau_fmax);
    double den = c + se * x;
    double slope0, r;
    if (c <= 0.0) {
        *dtau = 0.0;
        return tau_fs;
    }
    slope0 = tau_fmax / gamma_half;
    if (s == 0.0 || x == 0.0) {
        *dtau = slope0;
        return tau_fs;
    }
    r = c / den;
    *dtau = slope0 * r * r;
    return tau_fs + x * num / den;
}

/* materials.kernels.friction_update: reversal bookkeeping and the field-drop rule (M4) */
static double msr_friction_update(const msr_state *st, double gamma, double tau_fmax, double gamma_half,
                                  double *dtau, double *s_out, double *gamma_s_out, double *tau_fs_out)
{
    double g_prev = st->gamma_prev;
    double s_prev = st->direction;
    double dg = gamma - g_prev;
    double s, gamma_s, tau_fs, tau_f, unused;
    if (dg > 0.0) {
        s = 1.0;
    } else if (dg < 0.0) {
        s = -1.0;
    } else {
        s = s_prev;
    }
    gamma_s = st->gamma_s;
    tau_fs = st->tau_fs;
    if (tau_fs > tau_fmax) {
        tau_fs = tau_fmax;
    } else if (tau_fs < -tau_fmax) {
        tau_fs = -tau_fmax;
    }
    if (s != s_prev) {
        double tau_rev = msr_friction_stress(g_prev, s_prev, gamma_s, tau_fs, tau_fmax, gamma_half, &unused);
        gamma_s = g_prev;
        tau_fs = tau_rev;
    }
    tau_f = msr_friction_stress(gamma, s, gamma_s, tau_fs, tau_fmax, gamma_half, dtau);
    *s_out = s;
    *gamma_s_out = gamma_s;
    *tau_fs_out = tau_fs;
    return tau_f;
}

/* materials.kernels.maxwell_coefficients */
void msr_maxwell_coefficients(const msr_material *m, double dt, int exact, msr_coeffs *c)
{
    int i;
    for (i = 0; i < MSR_N_MAXWELL; i++) {
        double r = dt / m->eta[i];
        c->decay[i] = exp(-r);
        c->gain[i] = exact ? m->G[i] * (-expm1(-r)) / r : m->G[i] * exp(-0.5 * r);
    }
    if (MSR_N_MAXWELL == 0) {
        c->decay[0] = 0.0;
        c->gain[0] = 0.0;
    }
}

void msr_state_init(msr_state *s, double gamma0)
{
    int i;
    s->gamma_prev = gamma0;
    s->direction = 0.0;
    s->gamma_s = gamma0;
    s->tau_fs = 0.0;
    s->tau_f_prev = 0.0;
    for (i = 0; i < MSR_NM_ALLOC; i++) {
        s->tau_m[i] = 0.0;
    }
}

/* materials.kernels.friction_elastic_stress: the elastic + friction stress of a trial step */
static double msr_friction_elastic_stress(const msr_state *s, double gamma, double mu_e, double tau_fmax,
                                          double gamma_half)
{
    double dtau, sd, gs, tfs;
    double tau_f = msr_friction_update(s, gamma, tau_fmax, gamma_half, &dtau, &sd, &gs, &tfs);
    return mu_e * gamma + tau_f;
}

/* materials.kernels.maxwell_stress */
static double msr_maxwell_stress(const msr_coeffs *c, const msr_state *s, double gamma)
{
    double dg = gamma - s->gamma_prev;
    double acc = 0.0;
    int i;
    for (i = 0; i < MSR_N_MAXWELL; i++) {
        acc += c->decay[i] * s->tau_m[i] + c->gain[i] * dg;
    }
    return acc;
}

/* materials.kernels.step_coeffs_into */
double msr_step(const msr_material *m, const msr_coeffs *c, const msr_state *s, double gamma, double B,
                msr_state *out, double *tangent)
{
    double mu_e, tau_fmax, gamma_half, dtau, sd, gs, tfs, tau_f, stress, tan_, dg;
    int i;
    msr_field_dependent(m->p, B, &mu_e, &tau_fmax, &gamma_half);
    tau_f = msr_friction_update(s, gamma, tau_fmax, gamma_half, &dtau, &sd, &gs, &tfs);
    stress = mu_e * gamma + tau_f;
    tan_ = mu_e + dtau;
    dg = gamma - s->gamma_prev;
    for (i = 0; i < MSR_N_MAXWELL; i++) {
        double t = c->decay[i] * s->tau_m[i] + c->gain[i] * dg;
        out->tau_m[i] = t;
        stress += t;
        tan_ += c->gain[i];
    }
    out->gamma_prev = gamma;
    out->direction = sd;
    out->gamma_s = gs;
    out->tau_fs = tfs;
    out->tau_f_prev = tau_f;
    if (tangent != NULL) {
        *tangent = tan_;
    }
    return stress;
}

/* --------------------------------------------------------------------------- the inverse model */
/* g(B) = target - ve - f(gamma, B), Eq. (12) */
static double msr_g(const msr_material *m, const msr_state *s, double gamma, double target, double ve, double B)
{
    double mu_e, tau_fmax, gamma_half;
    msr_field_dependent(m->p, B, &mu_e, &tau_fmax, &gamma_half);
    return target - ve - msr_friction_elastic_stress(s, gamma, mu_e, tau_fmax, gamma_half);
}

/* g at grid point i of [B_lo, B_hi]: from the table when it is of that range (inverse.kernels._params) */
static double msr_g_grid(const msr_material *m, const msr_grid_table *t, const msr_state *s, double gamma,
                         double target, double ve, double B, int i, double B_lo, double B_hi)
{
    if (t != NULL && t->B_lo == B_lo && t->B_hi == B_hi && i >= 0 && i < MSR_N_GRID) {
        return target - ve - msr_friction_elastic_stress(s, gamma, t->mu_e[i], t->tau_fmax[i], t->gamma_half[i]);
    }
    return msr_g(m, s, gamma, target, ve, B);
}

/* inverse.kernels._is_root */
static int msr_is_root(double gv, double target)
{
    double a = msr_abs(target);
    return msr_abs(gv) <= MSR_ROOT_RTOL * (1.0 > a ? 1.0 : a);
}

static msr_inverse_result msr_result(double B, double stress, int saturated, int n)
{
    msr_inverse_result r;
    r.field = B;
    r.stress = stress;
    r.saturated = saturated;
    r.evaluations = n;
    return r;
}

/* inverse.kernels.bisection_field */
static msr_inverse_result msr_bisection(const msr_material *m, const msr_grid_table *t, const msr_state *s,
                                        double gamma, double target, double B_lo, double B_hi, double tol, double ve)
{
    double g_lo = msr_g_grid(m, t, s, gamma, target, ve, B_lo, 0, B_lo, B_hi);
    double g_hi = msr_g_grid(m, t, s, gamma, target, ve, B_hi, MSR_N_GRID - 1, B_lo, B_hi);
    double lo = B_lo, hi = B_hi;
    int n = 2;
    if (msr_is_root(g_lo, target)) {
        return msr_result(B_lo, target - g_lo, 0, n);
    }
    if (msr_is_root(g_hi, target)) {
        return msr_result(B_hi, target - g_hi, 0, n);
    }
    if (g_lo * g_hi > 0.0) {
        if (msr_abs(g_lo) <= msr_abs(g_hi)) {
            return msr_result(B_lo, target - g_lo, 1, n);
        }
        return msr_result(B_hi, target - g_hi, 1, n);
    }
    while (hi - lo > tol) {
        double mid = 0.5 * (lo + hi);
        double g_mid = msr_g(m, s, gamma, target, ve, mid);
        n += 1;
        if (g_mid == 0.0) {
            return msr_result(mid, target, 0, n);
        }
        if (g_lo * g_mid < 0.0) {
            hi = mid;
            g_hi = g_mid;
        } else {
            lo = mid;
            g_lo = g_mid;
        }
    }
    if (msr_abs(g_lo) <= msr_abs(g_hi)) {
        return msr_result(lo, target - g_lo, 0, n);
    }
    return msr_result(hi, target - g_hi, 0, n);
}

/* inverse.kernels._brent: Brent's zeroin on [a, b] with fa fb < 0; writes g(root) and the evaluations */
static double msr_brent(const msr_material *m, const msr_state *s, double gamma, double target, double a,
                        double b, double fa, double fb, double tol, double ve, double *f_root, int *evals)
{
    double c = a, fc = fa, d = b - a, e = b - a;
    int it, n = 0;
    for (it = 0; it < MSR_BRENT_ITER; it++) {
        double tol1, xm;
        if (fb * fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if (msr_abs(fc) < msr_abs(fb)) {  /* a, b, c = b, c, b and fa, fb, fc = fb, fc, fb */
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        tol1 = 2.0 * MSR_BRENT_EPS * msr_abs(b) + 0.5 * tol;
        xm = 0.5 * (c - b);
        if (msr_abs(xm) <= tol1 || fb == 0.0) {
            *f_root = fb;
            *evals = n;
            return b;
        }
        if (msr_abs(e) >= tol1 && msr_abs(fa) > msr_abs(fb)) {
            double pp, q, r, sv = fb / fa, lim1, lim2;
            if (a == c) {
                pp = 2.0 * xm * sv;
                q = 1.0 - sv;
            } else {
                q = fa / fc;
                r = fb / fc;
                pp = sv * (2.0 * xm * q * (q - r) - (b - a) * (r - 1.0));
                q = (q - 1.0) * (r - 1.0) * (sv - 1.0);
            }
            if (pp > 0.0) {
                q = -q;
            }
            pp = msr_abs(pp);
            lim1 = 3.0 * xm * q - msr_abs(tol1 * q);
            lim2 = msr_abs(e * q);
            if (2.0 * pp < (lim1 < lim2 ? lim1 : lim2)) {
                e = d;
                d = pp / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        if (msr_abs(d) > tol1) {
            b += d;
        } else {
            b += xm > 0 ? tol1 : -tol1;
        }
        fb = msr_g(m, s, gamma, target, ve, b);
        n += 1;
    }
    *f_root = fb;
    *evals = n;
    return b;
}

/* the i-th field of the robust method's grid */
static double msr_grid(double B_lo, double B_hi, double h, int i, int m)
{
    return i < m - 1 ? B_lo + i * h : B_hi;
}

/* inverse.kernels.robust_field (without a field table: the same fields and numbers) */
static msr_inverse_result msr_robust(const msr_material *m, const msr_grid_table *t, const msr_state *s,
                                     double gamma, double target, double B_lo, double B_hi, double tol, double B_prev,
                                     double ve)
{
    const int mg = MSR_N_GRID;
    double work[MSR_N_GRID];
    double h = (B_hi - B_lo) / (mg - 1);
    int n_local = 0, c = -2, n, i, best_i = -1, min_i = 0, at_bound, k;
    double ga = 0.0, gb = 0.0, best_dist = INFINITY, g_a = 0.0, g_b = 0.0, g_prev = 0.0, min_abs = INFINITY;
    double g_min = 0.0, lo, hi, best_B, best_abs, best_g, g_ref, B_ref, gtol, x1, x2, s1, s2, groot, root;
    if (B_lo <= B_prev && B_prev <= B_hi) {
        int cc = (int)((B_prev - B_lo) / h);
        double a;
        c = cc < mg - 2 ? cc : mg - 2;
        a = B_lo + c * h;
        if (B_prev > a || c == 0) {
            double b = c + 1 < mg - 1 ? B_lo + (c + 1) * h : B_hi;
            ga = msr_g_grid(m, t, s, gamma, target, ve, a, c, B_lo, B_hi);
            gb = msr_g_grid(m, t, s, gamma, target, ve, b, c + 1, B_lo, B_hi);
            n_local = 2;
            if (ga * gb < 0.0 && !msr_is_root(ga, target) && !msr_is_root(gb, target)) {
                root = msr_brent(m, s, gamma, target, a, b, ga, gb, tol, ve, &groot, &k);
                return msr_result(root, target - groot, 0, 2 + k);
            }
        } else {
            c = -2;
        }
    }
    for (i = 0; i < mg; i++) {
        if (i == c) {
            work[i] = ga;
        } else if (i == c + 1) {
            work[i] = gb;
        } else {
            work[i] = msr_g_grid(m, t, s, gamma, target, ve, msr_grid(B_lo, B_hi, h, i, mg), i, B_lo, B_hi);
        }
    }
    n = mg + n_local - (c >= 0 ? 2 : 0);
    for (i = 0; i < mg; i++) {
        double B = msr_grid(B_lo, B_hi, h, i, mg);
        double gi = work[i];
        if (msr_is_root(gi, target)) {
            return msr_result(B, target - gi, 0, n);
        }
        if (msr_abs(gi) < min_abs) {
            min_abs = msr_abs(gi);
            min_i = i;
            g_min = gi;
        }
        if (i > 0 && g_prev * gi < 0.0) {
            double a = B - h, dist;
            if (B_prev < 0.0) {
                dist = a;
            } else if (B_prev < a) {
                dist = a - B_prev;
            } else if (B_prev > B) {
                dist = B_prev - B;
            } else {
                dist = 0.0;
            }
            if (dist < best_dist) {
                best_dist = dist;
                best_i = i;
                g_a = g_prev;
                g_b = gi;
            }
        }
        g_prev = gi;
    }
    if (best_i >= 0) {
        double b = msr_grid(B_lo, B_hi, h, best_i, mg);
        double a = B_lo + (best_i - 1) * h;
        root = msr_brent(m, s, gamma, target, a, b, g_a, g_b, tol, ve, &groot, &k);
        return msr_result(root, target - groot, 0, n + k);
    }
    lo = B_lo + (min_i - 1 > 0 ? min_i - 1 : 0) * h;
    hi = B_lo + (min_i + 1) * h;
    if (B_hi < hi) {
        hi = B_hi;
    }
    best_B = msr_grid(B_lo, B_hi, h, min_i, mg);
    best_abs = min_abs;
    best_g = g_min;
    g_ref = g_min;
    B_ref = best_B;
    at_bound = min_i == 0 || min_i == mg - 1;
    gtol = (at_bound ? MSR_GOLDEN_BOUND_RTOL : MSR_GOLDEN_RTOL) * (B_hi - B_lo);
    if (tol > gtol) {
        gtol = tol;
    }
    x1 = hi - MSR_INVPHI * (hi - lo);
    x2 = lo + MSR_INVPHI * (hi - lo);
    s1 = msr_g(m, s, gamma, target, ve, x1);
    s2 = msr_g(m, s, gamma, target, ve, x2);
    n += 2;
    for (;;) {
        int towards_lo;
        double x_new, s_new;
        if (s1 * g_ref < 0.0 || s2 * g_ref < 0.0) {
            double x = s1 * g_ref < 0.0 ? x1 : x2;
            double sx = s1 * g_ref < 0.0 ? s1 : s2;
            if (B_ref < x) {
                root = msr_brent(m, s, gamma, target, B_ref, x, g_ref, sx, tol, ve, &groot, &k);
            } else {
                root = msr_brent(m, s, gamma, target, x, B_ref, sx, g_ref, tol, ve, &groot, &k);
            }
            return msr_result(root, target - groot, 0, n + k);
        }
        if (hi - lo <= gtol) {
            double ms = msr_abs(s1) < msr_abs(s2) ? msr_abs(s1) : msr_abs(s2);
            double at = msr_abs(target);
            if (gtol > tol && ms <= MSR_KINK_RTOL * (1.0 > at ? 1.0 : at)) {
                gtol = tol;
            } else {
                break;
            }
        }
        towards_lo = msr_abs(s1) <= msr_abs(s2);
        if (towards_lo) {
            hi = x2;
            x2 = x1;
            s2 = s1;
            x1 = hi - MSR_INVPHI * (hi - lo);
            x_new = x1;
        } else {
            lo = x1;
            x1 = x2;
            s1 = s2;
            x2 = lo + MSR_INVPHI * (hi - lo);
            x_new = x2;
        }
        s_new = msr_g(m, s, gamma, target, ve, x_new);
        n += 1;
        if (towards_lo) {
            s1 = s_new;
        } else {
            s2 = s_new;
        }
    }
    if (msr_abs(s1) < best_abs) {
        best_abs = msr_abs(s1);
        best_B = x1;
        best_g = s1;
    }
    if (msr_abs(s2) < best_abs) {
        best_abs = msr_abs(s2);
        best_B = x2;
        best_g = s2;
    }
    {
        double at = msr_abs(target);
        int reached = msr_abs(best_g) <= MSR_REACH_RTOL * (1.0 > at ? 1.0 : at);
        return msr_result(best_B, target - best_g, !reached, n);
    }
}

/* inverse.kernels.field_table, the grid rows */
void msr_grid_table_init(msr_grid_table *t, const msr_material *m, double B_lo, double B_hi)
{
    const int mg = MSR_N_GRID;
    double h = (B_hi - B_lo) / (mg - 1);
    int i;
    t->B_lo = B_lo;
    t->B_hi = B_hi;
    for (i = 0; i < mg; i++) {
        msr_field_dependent(m->p, msr_grid(B_lo, B_hi, h, i, mg), &t->mu_e[i], &t->tau_fmax[i], &t->gamma_half[i]);
    }
}

/* inverse.kernels.solve_into */
msr_inverse_result msr_inverse(int method, const msr_material *m, const msr_coeffs *c, const msr_grid_table *table,
                               const msr_state *s, double gamma, double target, double B_lo, double B_hi, double tol,
                               double B_prev)
{
    double ve = msr_maxwell_stress(c, s, gamma);
    if (method == 0) {
        return msr_bisection(m, table, s, gamma, target, B_lo, B_hi, tol, ve);
    }
    return msr_robust(m, table, s, gamma, target, B_lo, B_hi, tol, B_prev, ve);
}

/* --------------------------------------------------------------------------- the device */
/* the device of the vehicle kernels: strain = deflection x strain_per_deflection, rubber force =
 * force_per_stress x stress, plus k x deflection + c x rate */
double msr_device_step(const msr_device *d, const msr_material *m, const msr_coeffs *c, const msr_state *s,
                       double deflection, double deflection_velocity, double B, msr_state *out, double *rubber_force)
{
    double stress = msr_step(m, c, s, deflection * d->strain_per_deflection, B, out, NULL);
    double fr = d->force_per_stress * stress;
    if (rubber_force != NULL) {
        *rubber_force = fr;
    }
    return fr + d->parallel_stiffness * deflection + d->damping * deflection_velocity;
}

msr_inverse_result msr_device_required_field(int method, const msr_device *d, const msr_material *m,
                                             const msr_coeffs *c, const msr_grid_table *table, const msr_state *s,
                                             double deflection, double force, double B_lo, double B_hi, double tol,
                                             double B_prev)
{
    return msr_inverse(method, m, c, table, s, deflection * d->strain_per_deflection, force / d->force_per_stress,
                       B_lo, B_hi, tol, B_prev);
}

/* --------------------------------------------------------------------------- the field actuator */
void msr_actuator_init(msr_actuator *a, double tau_b, double slew, double dt, double B0)
{
    a->tau_b = tau_b;
    a->slew = slew;
    a->dt = dt;
    a->lag = tau_b > 0.0 ? exp(-dt / tau_b) : 0.0;
    a->field = B0;
}

/* the actuator of the vehicle kernel: B + (B_act - B) lag, then the slew limit */
double msr_actuator_step(msr_actuator *a, double B)
{
    if (a->tau_b > 0.0) {
        B = B + (a->field - B) * a->lag;
    }
    if (a->slew > 0.0) {
        double lo = a->field - a->slew * a->dt, hi = a->field + a->slew * a->dt;
        B = B > lo ? B : lo;
        B = B < hi ? B : hi;
    }
    a->field = B;
    return B;
}
