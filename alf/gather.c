/* gather.c - the ALF gather (physics.md section 4) three ways, and the
 * sampling planner (section 5) that sizes it from the receivers.
 *
 * Per axis the flatland irradiance is
 *   Ix(X, Z) = 1/(lambda Z) [ sum_i T(x_i, th(x_i)) dx_i + sum_k w_k(th(x_k)) + open ]
 * with th(x) = (X - x)/Z - theta1(x): midpoint samples over the distributed
 * part's support, point terms evaluated directly, and for an open axis the
 * delta lambda delta(th) integrated exactly (lambda Z_eff). In the far field
 * of a plane wave the planner may replace the sum by the Fraunhofer limit,
 * one tabulated function of angle (plan_far, with its error bound). */
#include "gather_impl.h"
#include <float.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static double level_sum(const axis *a, double lambda, int l, double X, double uz)
{
    double s = 0.0;
    for (int i = a->lstart[l]; i < a->lstart[l + 1]; i++) s += axis_entry(a, lambda, i, X, uz);
    return s;
}

static double points_sum(const axis *a, double lambda, double X, double uz)
{
    double s = 0.0;
    for (int i = a->n; i < axis_entries(a); i++) s += axis_entry(a, lambda, i, X, uz);
    return s;
}

/* Level sums in level order, then the point terms, times 1/(lambda Z):
 * Ix(X, Z). The progressive path (alf_gather_axis_level and _partial) does
 * exactly these operations, so its last level equals this to the bit. */
double alf__axis_direct(const axis *a, double lambda, double X, double Z)
{
    double uz = 1.0 / Z, acc = 0.0;
    for (int l = 0; l < a->levels; l++) acc += level_sum(a, lambda, l, X, uz);
    return (acc * a->lscale[a->levels - 1] + points_sum(a, lambda, X, uz)) * uz / lambda;
}

/* Accessors and evaluations tolerate a NULL gather: 0 (alf.h). */
int alf_gather_levels(const alf_gather *g) { return g ? g->ax[0].levels : 0; }

int alf_gather_level_samples(const alf_gather *g, int axis_index, int level)
{
    if (!g) return 0;
    const axis *a = &g->ax[axis_index ? 1 : 0];
    if (level < 0 || level >= a->levels) return 0;
    return a->lstart[level + 1] - a->lstart[level];
}

double alf_gather_axis_level(const alf_gather *g, int axis_index, int level, double X, double Z)
{
    if (!g) return 0.0;
    const axis *a = &g->ax[axis_index ? 1 : 0];
    if (!(Z > 0.0) || level < 0 || level >= a->levels) return 0.0;
    return level_sum(a, g->lambda, level, X, 1.0 / Z);
}

double alf_gather_axis_points(const alf_gather *g, int axis_index, double X, double Z)
{
    if (!g) return 0.0;
    const axis *a = &g->ax[axis_index ? 1 : 0];
    if (!(Z > 0.0)) return 0.0;
    return points_sum(a, g->lambda, X, 1.0 / Z);
}

double alf_gather_axis_partial(const alf_gather *g, int axis_index, int levels_done, double acc, double points,
                               double Z)
{
    if (!g) return 0.0;
    const axis *a = &g->ax[axis_index ? 1 : 0];
    if (!(Z > 0.0) || levels_done < 1) return 0.0;
    if (levels_done > a->levels) levels_done = a->levels;
    double uz = 1.0 / Z;
    return (acc * a->lscale[levels_done - 1] + points) * uz / g->lambda;
}

static double axis_table(const axis *a, double lambda, double X, double Z)
{
    double fx = (X - a->tx0) / a->tdx;
    /* The range tests in double, before converting to int: a NaN fx (or
     * fz) was converted, which is undefined (fuzz_gather, fuzz_effect,
     * UBSan). The same nodes as i in [1, tn - 3], k in [1, tnz - 3]. */
    if (!(fx >= 1.0 && fx < a->tn - 2.0)) return alf__axis_direct(a, lambda, X, Z);
    int i = (int)floor(fx);
    double wx[4], wz[4] = {0.0, 1.0, 0.0, 0.0};
    alf__cr_weights(fx - i, wx);
    int k = 1;
    if (a->tnz > 1) {
        double fz = (1.0 / Z - a->tu0) / a->tdu;
        if (!(fz >= 1.0 && fz < a->tnz - 2.0)) return alf__axis_direct(a, lambda, X, Z);
        k = (int)floor(fz);
        alf__cr_weights(fz - k, wz);
    }
    double s = 0.0;
    for (int r = 0; r < 4; r++) {
        if (wz[r] == 0.0) continue;
        const double *row = a->tab + (size_t)(a->tnz > 1 ? k - 1 + r : 0) * (size_t)a->tn + (size_t)(i - 1);
        s += wz[r] * (wx[0] * row[0] + wx[1] * row[1] + wx[2] * row[2] + wx[3] * row[3]);
    }
    return s;
}

/* Fraunhofer: Ix = P((X - c)/Z - theta0) / (lambda Z), P interpolated like
 * the tables; outside its range the full gather. */
static double axis_far(const axis *a, double lambda, double X, double Z)
{
    double uz = 1.0 / Z, f = ((X - a->fc) * uz - a->th0 - a->fth0) / a->fdth;
    if (!(f >= 1.0 && f < (double)(a->fn - 2))) return alf__axis_direct(a, lambda, X, Z);
    int i = (int)f;
    double w[4];
    alf__cr_weights(f - i, w);
    const double *p = a->ftab + (i - 1);
    double s = w[0] * p[0] + w[1] * p[1] + w[2] * p[2] + w[3] * p[3];
    return (s + points_sum(a, lambda, X, uz)) * uz / lambda;
}

const double *alf__gather_far_table(const alf_gather *g, int axis_index, int *n, double *theta0, double *dtheta)
{
    const axis *a = &g->ax[axis_index ? 1 : 0];
    *n = a->ftab ? a->fn : 0;
    *theta0 = a->fth0;
    *dtheta = a->fdth;
    return a->ftab;
}

double alf__gather_far_sum(const alf_gather *g, int axis_index, double theta)
{
    return alf__far_sum(&g->ax[axis_index ? 1 : 0], theta);
}

double alf_gather_axis(const alf_gather *g, int axis_index, double X, double Z)
{
    if (!g) return 0.0;
    const axis *a = &g->ax[axis_index ? 1 : 0];
    if (!(Z > 0.0)) return 0.0;
    if (a->ftab) return axis_far(a, g->lambda, X, Z);
    return a->tab ? axis_table(a, g->lambda, X, Z) : alf__axis_direct(a, g->lambda, X, Z);
}

/* The paper's loop: every (x_i, y_j) sample of the 2D occluder, T evaluated
 * as the product of its factors at that sample, O(Mx My) per receiver. */
static double brute(const alf_gather *g, double X, double Y, double Z)
{
    const axis *ax = &g->ax[0], *ay = &g->ax[1];
    double uz = 1.0 / Z, s = 0.0, l = g->lambda;
    int mx = axis_entries(ax), my = axis_entries(ay);
    for (int i = 0; i < mx; i++)
        for (int j = 0; j < my; j++) s += axis_entry(ax, l, i, X, uz) * axis_entry(ay, l, j, Y, uz);
    return s * (uz / l) * (uz / l);
}

/* T and its first three derivatives in theta at (x, th), by central
 * differences of step h (g->dth, a 32nd of the narrowest lobe
 * lambda / D: truncation ~1e-2 of the corrections below, which are ~1e-3
 * of T; rounding ~1e-14). */
static void t_derivs(const alf_transformer *t, double x, double th, double h, double d[4])
{
    double m2 = alf_transformer_eval(t, x, th - 2.0 * h), m1 = alf_transformer_eval(t, x, th - h);
    double z = alf_transformer_eval(t, x, th), p1 = alf_transformer_eval(t, x, th + h);
    double p2 = alf_transformer_eval(t, x, th + 2.0 * h);
    d[0] = z;
    d[1] = (p1 - m1) / (2.0 * h);
    d[2] = (p1 - 2.0 * z + m1) / (h * h);
    d[3] = (p2 - 2.0 * p1 + 2.0 * m1 - m2) / (2.0 * h * h * h);
}

/* Third derivatives of a distance r = |rho - P| over the occluder plane, as
 * (xxx, xxy, xyy, yyy): with u the unit vector from P to rho (its in-plane
 * part u[0], u[1]), d3r_ijk = -(u_i d_jk + u_j d_ik + u_k d_ij
 * - 3 u_i u_j u_k) / r^2. */
static void third(const double u[2], double r2, double t[4])
{
    t[0] = -(3.0 * u[0] - 3.0 * u[0] * u[0] * u[0]) / r2;
    t[1] = -(u[1] - 3.0 * u[0] * u[0] * u[1]) / r2;
    t[2] = -(u[0] - 3.0 * u[0] * u[1] * u[1]) / r2;
    t[3] = -(3.0 * u[1] - 3.0 * u[1] * u[1] * u[1]) / r2;
}

/* Exact rays (alf_model EXACT, physics.md 9): every (x_i, y_j) sample with
 * its own distance r to the receiver, the transformer read at the
 * difference of direction cosines, weighted by the Rayleigh-Sommerfeld
 * kernel's Z^2/r^4 and the incident intensity there, (rho0/rho)^2 for a
 * point source. Only distributed parts (creation checks).
 *
 * Beyond the Wigner form's first-order path difference s . grad(r + rs),
 * two points rho +- s/2 differ in phase by k/24 D3(r + rs)[s, s, s] and in
 * amplitude by 1 + s.H.s/4, H the Hessian of ln(Z/r^2); with s^n under the
 * Wigner integral equal to (i/k)^n d^n/dtheta^n, to first order
 *   T -> T + 1/(24 k^2) sum g_ijk d3T/dth_i dth_j dth_k - 1/(4 k^2) sum H_ij d2T/dth_i dth_j,
 * every term a product of an x and a y derivative. What is left is the
 * cubic phase's square (plan.exact_bound, squared over 2) and O(s^4) terms:
 * the 0.5 mm square at 10 mm goes from 7.6e-4 to 7.3e-5 of peak against
 * Rayleigh-Sommerfeld. */
static double brute_exact(const alf_gather *g, double X, double Y, double Z)
{
    const axis *ax = &g->ax[0], *ay = &g->ax[1];
    double s = 0.0, Z2 = Z * Z, k = 2.0 * M_PI / g->lambda, k2 = k * k, h = g->dth;
    int point = ax->psrc;
    double xs = ax->xs, ys = ay->xs, zs2 = ax->zs * ax->zs;
    for (int i = 0; i < ax->n; i++) {
        double x = ax->x[i], dx = X - x, dx2 = dx * dx, row = 0.0;
        double sx = x - xs, sx2 = sx * sx;
        for (int j = 0; j < ay->n; j++) {
            double y = ay->x[j], dy = Y - y, r2 = dx2 + dy * dy + Z2, r = sqrt(r2);
            double a1, b1, win = 1.0, u[2] = {-dx / r, -dy / r}, gc[4], gs[4];
            third(u, r2, gc);
            if (point) {
                double sy = y - ys, rho2 = sx2 + sy * sy + zs2, rho = sqrt(rho2), us[2] = {sx / rho, sy / rho};
                a1 = us[0], b1 = us[1], win = g->rho0 * g->rho0 / rho2;
                third(us, rho2, gs);
                for (int q = 0; q < 4; q++) gc[q] += gs[q];
            } else {
                a1 = g->dcos[0], b1 = g->dcos[1];
            }
            double tx[4], ty[4];
            t_derivs(ax->t, x, -u[0] - a1, h, tx);
            t_derivs(ay->t, y, -u[1] - b1, h, ty);
            double hxx = (4.0 * u[0] * u[0] - 2.0) / r2, hxy = 4.0 * u[0] * u[1] / r2, hyy = (4.0 * u[1] * u[1] - 2.0) / r2;
            if (point) {
                /* the incident amplitude rho0/rho varies too: the Hessian of
                 * ln(1/rho), (2 us_i us_j - d_ij)/rho^2 (left out before, it
                 * left 1.2e-5 of peak behind a point source 8.9 mm away at
                 * 23 degrees: tests/test_auto.c) */
                double sy = y - ys, rho2 = sx2 + sy * sy + zs2, us0 = sx / sqrt(rho2), us1 = sy / sqrt(rho2);
                hxx += (2.0 * us0 * us0 - 1.0) / rho2, hxy += 2.0 * us0 * us1 / rho2, hyy += (2.0 * us1 * us1 - 1.0) / rho2;
            }
            double T = tx[0] * ty[0] +
                       (gc[0] * tx[3] * ty[0] + 3.0 * gc[1] * tx[2] * ty[1] + 3.0 * gc[2] * tx[1] * ty[2] +
                        gc[3] * tx[0] * ty[3]) / (24.0 * k2) -
                       (hxx * tx[2] * ty[0] + 2.0 * hxy * tx[1] * ty[1] + hyy * tx[0] * ty[2]) / (4.0 * k2);
            row += T * ay->w[j] * win / (r2 * r2);
        }
        s += row * ax->w[i];
    }
    return s * Z2 / (g->lambda * g->lambda);
}

double alf_gather_irradiance_local(const alf_gather *g, double X, double Y, double Z)
{
    if (!g || !(Z > 0.0)) return 0.0;
    if (g->model == ALF_MODEL_EXACT) return brute_exact(g, X, Y, Z);
    if (g->method == ALF_METHOD_BRUTE) return brute(g, X, Y, Z);
    return alf_gather_axis(g, 0, X, Z) * alf_gather_axis(g, 1, Y, Z);
}

void alf_gather_to_local(const alf_gather *g, const double pos[3], double local[3])
{
    if (!local) return;
    if (!g || !pos) {
        local[0] = local[1] = local[2] = 0.0;
        return;
    }
    double d[3] = {pos[0] - g->o[0], pos[1] - g->o[1], pos[2] - g->o[2]};
    local[0] = dot3(d, g->u);
    local[1] = dot3(d, g->v);
    local[2] = dot3(d, g->n);
}

/* The paraxial value is irradiance through planes parallel to the occluder
 * (its unobstructed value is 1 under any tilt: the illumination's irradiance
 * on the occluder plane carries over to every parallel plane), so a surface
 * takes it times cos(n, d) / cos(n_occ, d): the flux through the parallel
 * plane re-projected onto the surface. With w = p - origin, cos(n_occ, d) =
 * n_occ . w / |w| and cos(n, d) = -n . w / (|n| |w|) (the normal faces back
 * to the occluder), so |w| cancels. */
double alf_gather_surface_factor(const alf_gather *g, const double p[3], const double nrm[3], int two_sided)
{
    if (!g || !p || !nrm) return 0.0;
    double w[3] = {p[0] - g->o[0], p[1] - g->o[1], p[2] - g->o[2]};
    double z = dot3(w, g->n), nn = dot3(nrm, nrm);
    if (!(z > 0.0) || !(nn > 0.0) || !isfinite(nn)) return 0.0;
    double c = -dot3(w, nrm) / (sqrt(nn) * z);
    if (two_sided) c = fabs(c);
    return c > 0.0 && isfinite(c) ? c : 0.0;
}

double alf_gather_irradiance(const alf_gather *g, const double pos[3])
{
    if (!g || !pos) return 0.0;
    double p[3];
    alf_gather_to_local(g, pos, p);
    return alf_gather_irradiance_local(g, p[0], p[1], p[2]);
}

alf_result alf_gather_eval_local(const alf_gather *g, double X, double Y, double Z, double *out, alf_error *err)
{
    alf_result r;
    if (!g) return alf__fail(err, ALF_ERR_PARAM, "gather eval: gather is NULL");
    if (!out) return alf__fail(err, ALF_ERR_PARAM, "gather eval: out (double *) is NULL");
    if ((r = alf__coord(err, "receiver X", X)) || (r = alf__coord(err, "receiver Y", Y)) ||
        (r = alf__coord(err, "receiver Z", Z)))
        return r;
    if (Z <= 0.0)
        return alf__fail(err, ALF_ERR_GEOMETRY, "receiver Z = %g m is not behind the occluder (Z must be > 0)", Z);
    if ((r = alf__length(err, "receiver Z", Z))) return r;
    *out = alf_gather_irradiance_local(g, X, Y, Z);
    return ALF_OK;
}

const alf_plan *alf_gather_get_plan(const alf_gather *g) { return g ? &g->plan : NULL; }

void alf_gather_destroy(alf_gather *g)
{
    if (!g) return;
    for (int k = 0; k < 2; k++) {
        alf_transformer_destroy(g->ax[k].own);
        free(g->ax[k].x);
        free(g->ax[k].w);
        free(g->ax[k].tab);
        free(g->ax[k].ftab);
    }
    free(g);
}

static alf_result check_vec(alf_error *err, const char *what, const double v[3])
{
    for (int i = 0; i < 3; i++)
        if (!isfinite(v[i])) return alf__fail(err, ALF_ERR_PARAM, "%s[%d] = %g is not finite", what, i, v[i]);
    return ALF_OK;
}

/* A point's coordinates, in the domain (alf.h). */
static alf_result check_pos(alf_error *err, const char *what, const double v[3])
{
    alf_result r;
    char name[96];
    for (int i = 0; i < 3; i++) {
        snprintf(name, sizeof name, "%s[%d]", what, i);
        if ((r = alf__coord(err, name, v[i]))) return r;
    }
    return ALF_OK;
}

alf_result alf_occluder_frame(const alf_occluder *occ, double u[3], double v[3], double n[3], alf_error *err)
{
    alf_result r;
    if (!occ || !u || !v || !n)
        return alf__fail(err, ALF_ERR_PARAM, "occluder frame: %s is NULL",
                         !occ ? "occluder" : !u ? "u (double[3])" : !v ? "v (double[3])" : "n (double[3])");
    if ((r = check_vec(err, "occluder u", occ->u)) || (r = check_vec(err, "occluder v", occ->v))) return r;
    /* an axis need not be unit, and the square of a component past 1e154
     * overflows, below 1e-162 underflows: such an axis is scaled first */
    double su[3], sv[3];
    if (!alf__scaled_dir(occ->u, su)) return alf__fail(err, ALF_ERR_PARAM, "occluder u axis has zero length");
    if (!alf__scaled_dir(occ->v, sv)) return alf__fail(err, ALF_ERR_PARAM, "occluder v axis is zero or parallel to u");
    double nu = sqrt(dot3(su, su));
    for (int i = 0; i < 3; i++) u[i] = su[i] / nu;
    double pv = dot3(sv, u);
    for (int i = 0; i < 3; i++) v[i] = sv[i] - pv * u[i];
    double nv = sqrt(dot3(v, v));
    if (!(nv > 1e-12 * sqrt(dot3(sv, sv))))
        return alf__fail(err, ALF_ERR_PARAM, "occluder v axis is zero or parallel to u");
    for (int i = 0; i < 3; i++) v[i] /= nv;
    n[0] = u[1] * v[2] - u[2] * v[1];
    n[1] = u[2] * v[0] - u[0] * v[2];
    n[2] = u[0] * v[1] - u[1] * v[0];
    return ALF_OK;
}

/* Everything a desc can get wrong before anything is built. */
static alf_result check_desc(const alf_gather_desc *d, alf_error *err)
{
    alf_result r;
    if ((r = alf__length(err, "wavelength", d->lambda))) return r;
    /* Light's wavelengths, gamma rays to microwaves: a subnormal wavelength
     * made irradiance inf, 1e300 m or more NaN (fuzz_gather). */
    if (!(d->lambda >= ALF_LAMBDA_MIN && d->lambda <= ALF_LAMBDA_MAX))
        return alf__fail(err, ALF_ERR_PARAM, "wavelength = %g m is outside [%g, %g] m", d->lambda, ALF_LAMBDA_MIN,
                         ALF_LAMBDA_MAX);
    if (d->method < ALF_METHOD_AUTO || d->method > ALF_METHOD_TABLE)
        return alf__fail(err, ALF_ERR_PARAM, "gather method = %d is unknown", (int)d->method);
    if (d->samples < 0) return alf__fail(err, ALF_ERR_PARAM, "samples = %d must be >= 0 (0: planner)", d->samples);
    if (d->model != ALF_MODEL_PARAXIAL && d->model != ALF_MODEL_EXACT && d->model != ALF_MODEL_AUTO)
        return alf__fail(err, ALF_ERR_PARAM, "gather model = %d is unknown (0 paraxial, 1 exact, 2 auto)", (int)d->model);
    if (d->model == ALF_MODEL_EXACT && d->method != ALF_METHOD_BRUTE)
        return alf__fail(err, ALF_ERR_UNSUPPORTED,
                         "the exact model runs as the brute method only for now (method %s asked; issue 12)",
                         alf_method_name(d->method));
    if (d->levels < 0 || d->levels > MAX_LEVELS)
        return alf__fail(err, ALF_ERR_PARAM, "progressive levels = %d must be in [0, %d]", d->levels, MAX_LEVELS);
    if (!isfinite(d->tol) || d->tol < 0.0 || d->tol >= 1.0)
        return alf__fail(err, ALF_ERR_PARAM, "tolerance = %g must be in [0, 1)", d->tol);
    /* Below double precision a tolerance asks the impossible, and a
     * subnormal one made the planner's counts NaN or past int (fuzz_gather,
     * UBSan in the far field's node count). */
    if (d->tol > 0.0 && d->tol < ALF_TOL_MIN)
        return alf__fail(err, ALF_ERR_PARAM, "tolerance = %g is below %g (double precision); 0 is the default",
                         d->tol, ALF_TOL_MIN);
    if ((r = check_pos(err, "occluder origin", d->occ.origin)) || (r = check_vec(err, "occluder u", d->occ.u)) ||
        (r = check_vec(err, "occluder v", d->occ.v)))
        return r;
    for (int k = 0; k < 3; k++) {
        if (!isfinite(d->receivers.lo[k]) || !isfinite(d->receivers.hi[k]) || d->receivers.lo[k] > d->receivers.hi[k])
            return alf__fail(err, ALF_ERR_PARAM, "receiver box axis %d = [%g, %g] is empty or not finite", k,
                             d->receivers.lo[k], d->receivers.hi[k]);
        if (!(fmax(-d->receivers.lo[k], d->receivers.hi[k]) <= ALF_LENGTH_MAX))
            return alf__fail(err, ALF_ERR_PARAM, "receiver box axis %d = [%g, %g] m reaches past +-%g m", k,
                             d->receivers.lo[k], d->receivers.hi[k], ALF_LENGTH_MAX);
    }
    if (d->receivers.lo[2] <= 0.0)
        return alf__fail(err, ALF_ERR_GEOMETRY,
                         "receiver box reaches Z = %g m: receivers must be behind the occluder (Z > 0)",
                         d->receivers.lo[2]);
    if (d->receivers.lo[2] < ALF_LENGTH_MIN)
        return alf__fail(err, ALF_ERR_PARAM, "receiver box reaches Z = %g m: receivers must be at least %g m behind the occluder",
                         d->receivers.lo[2], ALF_LENGTH_MIN);
    /* and at the far end 1/Z must stay a normal number: Z = 1.8e308 m made
     * the table's 1/Z steps NaN (fuzz_gather) */
    if (!(1.0 / d->receivers.hi[2] >= DBL_MIN))
        return alf__fail(err, ALF_ERR_GEOMETRY, "receiver box reaches Z = %g m: too far (1/Z underflows)",
                         d->receivers.hi[2]);
    return ALF_OK;
}

/* The source in the occluder frame: a plane wave's tilt per axis, or a
 * point source's position in front of the occluder. */
static alf_result place_source(alf_gather *g, const alf_occluder *occ, const alf_source *src, alf_error *err)
{
    alf_result r;
    if (src->kind == ALF_SOURCE_PLANE && (r = check_vec(err, "source direction", src->dir))) return r;
    if (src->kind == ALF_SOURCE_POINT && (r = check_pos(err, "source position", src->pos))) return r;
    alf_source_local sl; /* the one source-frame set-up (rules.c) */
    if ((r = alf_source_local_make(occ, src, &sl, err))) return r;
    /* a point source 1e308 m off the axis, 3 mm in front, gave rays of
     * infinite angle and NaN irradiance (fuzz_gather) */
    for (int k = 0; k < 2 && sl.point; k++)
        if (!isfinite(sl.xs[k] / sl.zs) || !isfinite(1.0 / sl.zs))
            return alf__fail(err, ALF_ERR_GEOMETRY,
                             "point source %g m off the axis and %g m in front: its rays' angle overflows", sl.xs[k],
                             sl.zs);
    /* exact rays: a plane wave's direction cosines from its slopes, and a
     * point source's distance to the origin */
    double q = sqrt(1.0 + sl.th0[0] * sl.th0[0] + sl.th0[1] * sl.th0[1]);
    g->dcos[0] = sl.point ? 0.0 : sl.th0[0] / q;
    g->dcos[1] = sl.point ? 0.0 : sl.th0[1] / q;
    g->rho0 = sl.point ? sqrt(sl.xs[0] * sl.xs[0] + sl.xs[1] * sl.xs[1] + sl.zs * sl.zs) : 0.0;
    for (int k = 0; k < 2; k++) {
        g->ax[k].th0 = sl.point ? 0.0 : sl.th0[k];
        g->ax[k].psrc = sl.point;
        g->ax[k].xs = sl.xs[k];
        g->ax[k].zs = sl.zs;
    }
    return ALF_OK;
}

/* The X x 1/Z tables the plan expects, as alf__build_table will size them
 * (the far field may take their place): a refusal's estimate. */
static void pending_tables(const alf_gather *g, const alf_gather_desc *d, const axis_size sz[2], alf__mem *mem)
{
    for (int k = 0; k < 2 && g->method == ALF_METHOD_TABLE; k++) {
        const axis *a = &g->ax[k];
        if (sz[k].total == 0 && a->npt == 0) continue;
        table_dims td;
        alf__table_size(g, a, d, k, alf__table_tol(k ? &g->plan.y : &g->plan.x), &td);
        double nodes = (double)td.tn * (double)td.tnz;
        if (nodes <= (double)TABLE_MAX_NODES && (d->receiver_count <= 0 || nodes <= (double)d->receiver_count))
            mem->pending[2 + k] = alf__alloc(nodes * sizeof(double));
    }
}

/* Each axis's transformer (the caller's, or made from the occluder's
 * desc) and its samples: both axes' counts first, from which the estimate
 * of the whole create starts, then their probes. */
static alf_result make_axes(alf_gather *g, const alf_gather_desc *d, double tol, plan_run *run, alf_error *err)
{
    alf_result r = ALF_OK;
    axis_size sz[2];
    memset(sz, 0, sizeof sz);
    for (int k = 0; k < 2 && !r; k++) {
        const alf_transformer *given = k ? d->ty : d->tx;
        if (given) {
            g->ax[k].t = given;
        } else {
            alf_error e2;
            r = alf_transformer_create(k ? &d->occ.y : &d->occ.x, d->lambda, &g->ax[k].own, &e2);
            if (r) {
                alf__fail(err, r, "occluder %s axis: %s", k ? "y" : "x", e2.msg);
                break;
            }
            g->ax[k].t = g->ax[k].own;
            /* its intervals (2 count - 1 at most 100000 slits: 3.2 MB) counted as made */
            if (alf__mem_take(&run->mem, alf__transformer_bytes(g->ax[k].own), k ? "y transformer" : "x transformer")) {
                r = ALF_ERR_ALLOC;
                break;
            }
        }
        r = alf__plan_axis_size(g, &g->ax[k], k ? &g->plan.y : &g->plan.x, d, k, tol, &sz[k], &run->mem, err);
    }
    if (!r) pending_tables(g, d, sz, &run->mem);
    if (!r) {
        alf__plan_begin(run, g, d, tol, sz);
        if (alf__prog_stage(&run->pr, "probing samples"))
            r = alf__fail(err, ALF_ERR_CANCELLED, "gather: cancelled by the progress hook at its first report");
    }
    for (int k = 0; k < 2 && !r; k++) {
        r = alf__plan_axis_sample(g, &g->ax[k], k ? &g->plan.y : &g->plan.x, d, k, tol, &sz[k], run, err);
        const axis *a = &g->ax[k];
        if (!r && g->model == ALF_MODEL_EXACT && (a->open || a->npt > 0 || a->n == 0))
            r = alf__fail(err, ALF_ERR_UNSUPPORTED,
                          "the exact model sums distributed parts only for now: the %s axis is %s (issue 12)",
                          k ? "y" : "x", a->open ? "open" : a->npt ? "pinholes (point terms)" : "empty");
    }
    free(sz[0].m);
    free(sz[1].m);
    return r;
}

/* c (1 - c^2), the third derivative of a distance along a direction whose
 * cosine with the ray is c, times r^2/3, at its largest for cosines up to
 * cmax (it peaks at 1/sqrt 3). */
static double cubic_shape(double cmax)
{
    double c = fmin(cmax, 1.0 / sqrt(3.0));
    return c * (1.0 - c * c);
}

/* The exact model's dropped phase: two occluder points s apart about
 * their midpoint differ in path by s . grad r + (1/24) d3r[s, s, s] + O(s^5),
 * and along a unit direction whose cosine with the ray is c, d3r/dt3 =
 * -3 c (1 - c^2) / r^2. Over pairs within the pattern's diagonal D, the
 * receivers at r >= Zmin and a point source at rho >= zs, the phase
 * the Wigner form drops is at most k D^3 / 24 (3 f(c)/r^2 + 3 f(c_s)/rho^2). */
static double exact_bound(const alf_gather *g, const alf_gather_desc *d)
{
    double ext[2][2], reach2 = 0.0, sreach2 = 0.0;
    for (int k = 0; k < 2; k++) {
        const alf_interval *iv;
        int niv = alf_transformer_support(g->ax[k].t, &iv);
        ext[k][0] = niv ? iv[0].lo : 0.0, ext[k][1] = niv ? iv[niv - 1].hi : 0.0;
        double far = fmax(fabs(d->receivers.hi[k] - ext[k][0]), fabs(d->receivers.lo[k] - ext[k][1]));
        reach2 += far * far;
        if (g->ax[k].psrc) {
            double fs = fmax(fabs(ext[k][0] - g->ax[k].xs), fabs(ext[k][1] - g->ax[k].xs));
            sreach2 += fs * fs;
        }
    }
    double D = hypot(ext[0][1] - ext[0][0], ext[1][1] - ext[1][0]), k = 2.0 * M_PI / d->lambda;
    double Zmin = d->receivers.lo[2], c = sqrt(reach2 / (reach2 + Zmin * Zmin));
    double b = 3.0 * cubic_shape(c) / (Zmin * Zmin);
    if (g->ax[0].psrc) {
        double zs = g->ax[0].zs, cs = sqrt(sreach2 / (sreach2 + zs * zs));
        b += 3.0 * cubic_shape(cs) / (zs * zs);
    }
    return k * D * D * D / 24.0 * b;
}

/* Paraxial range: the widest angle between a receiver and a point of the
 * occluder, and how far receivers reach outside the geometric beam. */
static void paraxial_range(alf_gather *g, const alf_gather_desc *d, double tol)
{
    double wide[2], outb[2], beam[2];
    for (int k = 0; k < 2; k++) {
        const alf_interval *iv;
        int niv = alf_transformer_support(g->ax[k].t, &iv);
        double xlo = niv ? iv[0].lo : 0.0, xhi = niv ? iv[niv - 1].hi : 0.0;
        double Zlo = d->receivers.lo[2];
        wide[k] = fmax(fabs(d->receivers.hi[k] - xlo), fabs(d->receivers.lo[k] - xhi)) / Zlo;
        /* the beam: the occluder's shadow along the incident direction */
        double b0 = g->ax[k].psrc ? -g->ax[k].xs / g->ax[k].zs : g->ax[k].th0;
        outb[k] = fmax(0.0, fmax((d->receivers.hi[k] - xhi) / Zlo - b0, (xlo - d->receivers.lo[k]) / Zlo + b0));
        /* inside the beam: its own tilt plus the occluder seen from there */
        beam[k] = fabs(b0) + 0.5 * (xhi - xlo) / Zlo;
    }
    double ang = sqrt(wide[0] * wide[0] + wide[1] * wide[1]);
    double outside = sqrt(outb[0] * outb[0] + outb[1] * outb[1]);
    double span = fmax(alf_transformer_span(g->ax[0].t), alf_transformer_span(g->ax[1].t));
    double feat = fmin(alf_transformer_feature(g->ax[0].t), alf_transformer_feature(g->ax[1].t));
    if (feat <= 0.0) feat = fmax(alf_transformer_feature(g->ax[0].t), alf_transformer_feature(g->ax[1].t));
    double ptol = tol > MODEL_TOL_FLOOR ? tol : MODEL_TOL_FLOOR;
    g->plan.max_angle = atan(ang);
    g->plan.paraxial_limit = alf_paraxial_limit(span, feat, d->lambda, ptol);
    /* Two regions: the lit beam at its own angle, where the envelope is 1
     * (a tilted source is the case), and the widest receivers outside it. */
    double in_beam = sqrt(beam[0] * beam[0] + beam[1] * beam[1]);
    g->plan.paraxial_error = fmax(alf_paraxial_error_model(span, feat, d->lambda, fmin(in_beam, ang), 0.0),
                                  alf_paraxial_error_model(span, feat, d->lambda, ang, outside));
    /* the derived bound where a choice or a warning reads it: not for exact
     * rays asked by name */
    double b;
    g->plan.paraxial_derived = d->model != ALF_MODEL_EXACT && alf__paraxial_bound(g, d, &b);
    if (g->plan.paraxial_derived) g->plan.paraxial_error = b;
    g->plan.beyond_paraxial = g->plan.paraxial_error > ptol;
}

/* AUTO's choice, after the samples and the paraxial bound: paraxial where
 * the bound is within the model's half of tol, else EXACT (brute) where
 * it applies. */
static void choose_model(alf_gather *g, const alf_gather_desc *d, double tol)
{
    alf_plan *pl = &g->plan;
    pl->auto_paraxial_tol = (1.0 - AUTO_SAMPLE_SHARE) * tol;
    pl->auto_exact_work = (double)g->ax[0].n * g->ax[1].n * (d->receiver_count > 0 ? (double)d->receiver_count : 1.0);
    if (pl->paraxial_error <= pl->auto_paraxial_tol) return;
    /* past its share the paraxial model stays only flagged */
    pl->beyond_paraxial = 1;
    for (int k = 0; k < 2; k++) {
        const axis *a = &g->ax[k];
        if (a->open || a->npt > 0 || a->n == 0) return;
    }
    /* the brute exact sum, M_x M_y a receiver, within its cap over a known
     * number of receivers (with none told, a caller may evaluate a whole
     * frame: no cap could hold), or the paraxial model stays */
    if (d->receiver_count <= 0 || pl->auto_exact_work > AUTO_EXACT_WORK) return;
    g->model = ALF_MODEL_EXACT;
    g->method = ALF_METHOD_BRUTE;
}

/* The far field per axis, then the X x 1/Z tables where it is not used. */
static alf_result make_tables(alf_gather *g, const alf_gather_desc *d, double tol, plan_run *run, alf_error *err)
{
    alf_result r;
    for (int k = 0; k < 2; k++)
        if ((r = alf__plan_far(g, &g->ax[k], k ? &g->plan.y : &g->plan.x, d, k, tol, run)))
            return run->mem.refused ? r : r == ALF_ERR_CANCELLED ? alf__fail(err, r, "gather: cancelled by the progress hook while filling "
                                                      "the %s axis's far-field table", k ? "y" : "x")
                                          : alf__fail(err, r, "gather: out of memory for the far-field table");
    if (g->method != ALF_METHOD_TABLE) return ALF_OK;
    for (int k = 0; k < 2; k++) {
        alf_axis_plan *p = k ? &g->plan.y : &g->plan.x;
        if (g->ax[k].ftab) {
            p->table = ALF_TABLE_FAR_FIELD;
        } else if ((r = alf__build_table(g, &g->ax[k], p, d, k, tol, run))) {
            return run->mem.refused ? r : alf__fail(err, r, "gather: %s the %s axis's %ld x %ld table",
                             r == ALF_ERR_CANCELLED ? "cancelled by the progress hook while filling" : "out of memory for",
                             k ? "y" : "x", p->table_need_n, p->table_need_nz);
        }
    }
    return ALF_OK;
}

alf_result alf_gather_create(const alf_gather_desc *d, alf_gather **out, alf_error *err)
{
    return alf__gather_create(d, 0.0, "alf_gather_desc.max_bytes", out, err);
}

alf_result alf__gather_create(const alf_gather_desc *d, double outside, const char *field, alf_gather **out,
                              alf_error *err)
{
    alf_result r;
    if (!out) return alf__fail(err, ALF_ERR_PARAM, "gather: out (alf_gather **) is NULL");
    *out = NULL;
    if (!d) return alf__fail(err, ALF_ERR_PARAM, "gather: desc is NULL");
    if ((r = check_desc(d, err))) return r;
    /* the memory, counted from the first allocation on; the cap changes no choice */
    plan_run run;
    memset(&run, 0, sizeof run);
    if ((r = alf__max_bytes(err, field, d->max_bytes, &run.mem.cap))) return r;
    run.mem.outside = outside, run.mem.field = field, run.mem.err = err;
    if (alf__mem_take(&run.mem, alf__alloc(sizeof(alf_gather)), "gather")) return ALF_ERR_ALLOC;
    alf_gather *g = calloc(1, sizeof *g);
    if (!g) return alf__fail(err, ALF_ERR_ALLOC, "gather: out of memory");
    g->lambda = d->lambda;
    g->method = d->method == ALF_METHOD_AUTO ? ALF_METHOD_TABLE : d->method;
    g->model = d->model == ALF_MODEL_AUTO ? ALF_MODEL_PARAXIAL : d->model;
    g->levels = d->levels > 1 ? d->levels : 1;
    g->lmul = 1;
    for (int l = 1; l < g->levels; l++) g->lmul *= 3;
    double tol = d->tol > 0.0 ? d->tol : DEFAULT_TOL;
    /* AUTO: half of tol to the samples, half to the model it keeps */
    double stol = d->model == ALF_MODEL_AUTO ? AUTO_SAMPLE_SHARE * tol : tol;
    alf_plan *pl = &g->plan;
    pl->method = g->method;
    pl->requested = d->method;
    pl->tol = tol;
    pl->samples_forced = d->samples > 0;
    pl->far_field_forced = d->far_field > 0;
    pl->point_source = d->src.kind == ALF_SOURCE_POINT;
    pl->receiver_count = d->receiver_count;

    /* progress, in estimated seconds; the hook changes no value */
    run.cores1 = run.cores = 1.0;
    alf__prog_begin(&run.pr, d->progress, 1.0);

    for (int i = 0; i < 3; i++) g->o[i] = d->occ.origin[i];
    if ((r = alf_occluder_frame(&d->occ, g->u, g->v, g->n, err)) || (r = place_source(g, &d->occ, &d->src, err)) ||
        (r = make_axes(g, d, stol, &run, err)))
        goto fail;
    paraxial_range(g, d, tol);
    if (d->model == ALF_MODEL_AUTO) choose_model(g, d, tol);
    pl->model = g->model;
    pl->model_requested = d->model;
    pl->method = g->method;
    pl->exact_bound = g->model == ALF_MODEL_EXACT ? exact_bound(g, d) : 0.0;
    /* what the first-order correction leaves, about the cubic phase's
     * square over 2, against the model's share of tol (AUTO) or the floor
     * a model asked by name is held to */
    pl->exact_beyond = g->model == ALF_MODEL_EXACT &&
                       0.5 * pl->exact_bound * pl->exact_bound >
                           (d->model == ALF_MODEL_AUTO ? pl->auto_paraxial_tol : fmax(tol, MODEL_TOL_FLOOR));
    double span = fmax(alf_transformer_span(g->ax[0].t), alf_transformer_span(g->ax[1].t));
    g->dth = d->lambda / (32.0 * (span > 0.0 ? span : d->lambda));
    if ((r = make_tables(g, d, stol, &run, err))) goto fail;
    pl->bytes = run.mem.peak;
    pl->max_bytes = run.mem.cap;
    alf__plan_reason(pl);
    if (alf__prog_end(&run.pr)) {
        r = alf__fail(err, ALF_ERR_CANCELLED, "gather: cancelled by the progress hook at its last report");
        goto fail;
    }
    *out = g;
    return ALF_OK;
fail:
    alf_gather_destroy(g);
    return r;
}
