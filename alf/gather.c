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
#include "internal.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A table larger than this (nodes per axis) is not built: the planner falls
 * back to the separable gather and says so. */
#define TABLE_MAX_NODES (4L * 1024 * 1024)
/* A far-field node summed over the samples costs one receiver's gather (a
 * closed-form node, lens, slits or grating, one evaluation): a separable
 * gather that does not know how many receivers it serves (receiver_count 0)
 * spends no more on a far-field table than this many gathers, the receivers
 * of a few frame rows. */
#define FAR_NODES_UNCOUNTED 8192L
#define MIN_SAMPLES_PER_INTERVAL 4
#define MAX_LEVELS 8

typedef struct axis {
    alf_transformer *own;
    const alf_transformer *t;
    int open;
    int n;
    double *x, *w;
    /* Progressive levels: samples are stored level by level, level l is
     * [lstart[l], lstart[l + 1]); after levels 0..k the sum times lscale[k]
     * is the midpoint rule on a grid 3^(L-1-k) times coarser. */
    int levels;
    int lstart[MAX_LEVELS + 1];
    double lscale[MAX_LEVELS];
    int npt;
    const alf_point_term *pt;
    int psrc;              /* point source along this axis */
    double xs, zs, th0;
    int tn, tnz;           /* table nodes along X and along u = 1/Z */
    double tx0, tdx, tu0, tdu;
    double *tab;
    /* Far field: P(theta) = sum_i T(x_i, theta) w_i at fth0 + j fdth,
     * j < fn, read at theta = (X - fc)/Z - th0. */
    int fn;
    double fc, fth0, fdth;
    double *ftab;
} axis;

struct alf_gather {
    double lambda;
    alf_method method;
    int levels, lmul;       /* progressive levels; lmul = 3^(levels - 1) */
    double o[3], u[3], v[3], n[3];
    axis ax[2];
    alf_plan plan;
};

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static inline double theta1(const axis *a, double x) { return a->psrc ? (x - a->xs) / a->zs : a->th0; }

/* One entry of the axis sum, unnormalised: entry i of n distributed
 * samples, then npt point terms, then the open-space delta. */
static inline double axis_entry(const axis *a, double lambda, int i, double X, double uz)
{
    if (i < a->n) {
        double x = a->x[i];
        return alf_transformer_eval(a->t, x, (X - x) * uz - theta1(a, x)) * a->w[i];
    }
    i -= a->n;
    if (i < a->npt) {
        const alf_point_term *p = &a->pt[i];
        return p->freq == 0.0 ? p->amp : p->amp * cos(2.0 * M_PI * p->freq * ((X - p->x) * uz - theta1(a, p->x)));
    }
    return lambda / (uz + (a->psrc ? 1.0 / a->zs : 0.0));
}

static inline int axis_entries(const axis *a) { return a->n + a->npt + (a->open ? 1 : 0); }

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
static double axis_direct(const axis *a, double lambda, double X, double Z)
{
    double uz = 1.0 / Z, acc = 0.0;
    for (int l = 0; l < a->levels; l++) acc += level_sum(a, lambda, l, X, uz);
    return (acc * a->lscale[a->levels - 1] + points_sum(a, lambda, X, uz)) * uz / lambda;
}

int alf_gather_levels(const alf_gather *g) { return g->ax[0].levels; }

int alf_gather_level_samples(const alf_gather *g, int axis_index, int level)
{
    const axis *a = &g->ax[axis_index ? 1 : 0];
    if (level < 0 || level >= a->levels) return 0;
    return a->lstart[level + 1] - a->lstart[level];
}

double alf_gather_axis_level(const alf_gather *g, int axis_index, int level, double X, double Z)
{
    const axis *a = &g->ax[axis_index ? 1 : 0];
    if (!(Z > 0.0) || level < 0 || level >= a->levels) return 0.0;
    return level_sum(a, g->lambda, level, X, 1.0 / Z);
}

double alf_gather_axis_points(const alf_gather *g, int axis_index, double X, double Z)
{
    const axis *a = &g->ax[axis_index ? 1 : 0];
    if (!(Z > 0.0)) return 0.0;
    return points_sum(a, g->lambda, X, 1.0 / Z);
}

double alf_gather_axis_partial(const alf_gather *g, int axis_index, int levels_done, double acc, double points,
                               double Z)
{
    const axis *a = &g->ax[axis_index ? 1 : 0];
    if (!(Z > 0.0) || levels_done < 1) return 0.0;
    if (levels_done > a->levels) levels_done = a->levels;
    double uz = 1.0 / Z;
    return (acc * a->lscale[levels_done - 1] + points) * uz / g->lambda;
}

static double axis_table(const axis *a, double lambda, double X, double Z)
{
    double fx = (X - a->tx0) / a->tdx;
    int i = (int)floor(fx);
    if (i < 1 || i + 2 >= a->tn) return axis_direct(a, lambda, X, Z);
    double wx[4], wz[4] = {0.0, 1.0, 0.0, 0.0};
    alf__cr_weights(fx - i, wx);
    int k = 1;
    if (a->tnz > 1) {
        double fz = (1.0 / Z - a->tu0) / a->tdu;
        k = (int)floor(fz);
        if (k < 1 || k + 2 >= a->tnz) return axis_direct(a, lambda, X, Z);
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
    if (!(f >= 1.0 && f < (double)(a->fn - 2))) return axis_direct(a, lambda, X, Z);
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

/* P(theta) = Int T(x, theta) dx by the axis's midpoint samples. */
static double far_sum(const axis *a, double theta)
{
    double s = 0.0;
    for (int i = 0; i < a->n; i++) s += alf_transformer_eval(a->t, a->x[i], theta) * a->w[i];
    return s;
}

double alf__gather_far_sum(const alf_gather *g, int axis_index, double theta)
{
    return far_sum(&g->ax[axis_index ? 1 : 0], theta);
}

double alf_gather_axis(const alf_gather *g, int axis_index, double X, double Z)
{
    const axis *a = &g->ax[axis_index ? 1 : 0];
    if (!(Z > 0.0)) return 0.0;
    if (a->ftab) return axis_far(a, g->lambda, X, Z);
    return a->tab ? axis_table(a, g->lambda, X, Z) : axis_direct(a, g->lambda, X, Z);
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

double alf_gather_irradiance_local(const alf_gather *g, double X, double Y, double Z)
{
    if (!(Z > 0.0)) return 0.0;
    if (g->method == ALF_METHOD_BRUTE) return brute(g, X, Y, Z);
    return alf_gather_axis(g, 0, X, Z) * alf_gather_axis(g, 1, Y, Z);
}

void alf_gather_to_local(const alf_gather *g, const double pos[3], double local[3])
{
    double d[3] = {pos[0] - g->o[0], pos[1] - g->o[1], pos[2] - g->o[2]};
    local[0] = dot3(d, g->u);
    local[1] = dot3(d, g->v);
    local[2] = dot3(d, g->n);
}

double alf_gather_irradiance(const alf_gather *g, const double pos[3])
{
    double p[3];
    alf_gather_to_local(g, pos, p);
    return alf_gather_irradiance_local(g, p[0], p[1], p[2]);
}

alf_result alf_gather_eval_local(const alf_gather *g, double X, double Y, double Z, double *out, alf_error *err)
{
    alf_result r;
    if ((r = alf__finite(err, "receiver X", X)) || (r = alf__finite(err, "receiver Y", Y)) ||
        (r = alf__finite(err, "receiver Z", Z)))
        return r;
    if (Z <= 0.0)
        return alf__fail(err, ALF_ERR_GEOMETRY, "receiver Z = %g m is not behind the occluder (Z must be > 0)", Z);
    *out = alf_gather_irradiance_local(g, X, Y, Z);
    return ALF_OK;
}

const alf_plan *alf_gather_plan(const alf_gather *g) { return &g->plan; }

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

alf_result alf_occluder_frame(const alf_occluder *occ, double u[3], double v[3], double n[3], alf_error *err)
{
    alf_result r;
    if ((r = check_vec(err, "occluder u", occ->u)) || (r = check_vec(err, "occluder v", occ->v))) return r;
    double nu = sqrt(dot3(occ->u, occ->u));
    if (!(nu > 0.0)) return alf__fail(err, ALF_ERR_PARAM, "occluder u axis has zero length");
    for (int i = 0; i < 3; i++) u[i] = occ->u[i] / nu;
    double pv = dot3(occ->v, u);
    for (int i = 0; i < 3; i++) v[i] = occ->v[i] - pv * u[i];
    double nv = sqrt(dot3(v, v));
    if (!(nv > 1e-12 * sqrt(dot3(occ->v, occ->v))))
        return alf__fail(err, ALF_ERR_PARAM, "occluder v axis is zero or parallel to u");
    for (int i = 0; i < 3; i++) v[i] /= nv;
    n[0] = u[1] * v[2] - u[2] * v[1];
    n[1] = u[2] * v[0] - u[0] * v[2];
    n[2] = u[0] * v[1] - u[1] * v[0];
    return ALF_OK;
}

/* ----------------------------------------------------------------- planner */

int alf_plan_samples(const alf_transformer *t, double lambda, double fmax, double margin)
{
    (void)lambda;
    const alf_interval *iv;
    int niv = alf_transformer_support(t, &iv), total = 0;
    for (int k = 0; k < niv; k++) {
        int m = (int)ceil(margin * 2.0 * (iv[k].hi - iv[k].lo) * fmax);
        total += m > MIN_SAMPLES_PER_INTERVAL ? m : MIN_SAMPLES_PER_INTERVAL;
    }
    return total;
}

/* Paraxial error model, fitted to nothing: against Rayleigh-Sommerfeld the
 * paraxial amplitude 1/Z stands for Z/r^2, so irradiance is off by
 * 1 - cos^4 ~ 2 angle^2 of itself; and the dropped phase k Z rho^4 / 8
 * differs between two points of the occluder by up to pi D angle^3 / lambda,
 * shifting fringes, of which about half shows in irradiance. Both scale with
 * the pattern's local irradiance, which outside the geometric beam falls
 * under the envelope (lambda / (pi a angle))^2 of its narrowest opening a. */
double alf_paraxial_error_model(double span, double feature, double lambda, double angle, double outside)
{
    double a = fabs(angle), o = fabs(outside);
    double env = 1.0;
    if (feature > 0.0 && o > 0.0) {
        double q = lambda / (M_PI * feature * o);
        env = q * q < 1.0 ? q * q : 1.0;
    }
    return (2.0 * a * a + 0.5 * M_PI * span / lambda * a * a * a) * env;
}

double alf_paraxial_limit(double span, double feature, double lambda, double tol)
{
    double lo = 0.0, hi = 1.0;
    if (alf_paraxial_error_model(span, feature, lambda, hi, hi) <= tol) return hi;
    for (int it = 0; it < 100; it++) {
        double mid = 0.5 * (lo + hi);
        if (alf_paraxial_error_model(span, feature, lambda, mid, mid) <= tol) lo = mid; else hi = mid;
    }
    return lo;
}

/* Largest |theta2 - theta1| over the receivers and the occluder: the
 * argument is linear in x, X and 1/Z, so its extremes are at the corners. */
static double theta_extreme(const axis *a, double xlo, double xhi, double Xlo, double Xhi, double Zlo, double Zhi)
{
    double m = 0.0, xv[2] = {xlo, xhi}, Xv[2] = {Xlo, Xhi}, Zv[2] = {Zlo, Zhi};
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++)
            for (int k = 0; k < 2; k++) {
                double th = fabs((Xv[j] - xv[i]) / Zv[k] - theta1(a, xv[i]));
                if (th > m) m = th;
            }
    return m;
}

/* Midpoint samples, m[i] in interval i, stored level by level: fine sample
 * j of an interval joins level l when it is the midpoint of a cell
 * 3^(L-1-l) samples wide, j mod s = (s - 1)/2; midpoints of thirds nest, so
 * each level's union is a midpoint grid. */
static int fill_samples(axis *a, const alf_gather *g, const alf_interval *iv, int niv, const int *m, int total)
{
    free(a->x);
    free(a->w);
    a->x = malloc(sizeof *a->x * (size_t)(total > 0 ? total : 1));
    a->w = malloc(sizeof *a->w * (size_t)(total > 0 ? total : 1));
    if (!a->x || !a->w) return 1;
    int c = 0, L = g->levels;
    a->levels = L;
    for (int l = 0; l < L; l++) {
        long sl = 1;
        for (int q = 0; q < L - 1 - l; q++) sl *= 3;
        a->lscale[l] = (double)sl;
        a->lstart[l] = c;
        for (int i = 0; i < niv; i++) {
            double h = (iv[i].hi - iv[i].lo) / m[i];
            for (int j = 0; j < m[i]; j++) {
                int lev = 0;
                for (long s2 = (long)(g->lmul); s2 >= 1; s2 /= 3, lev++)
                    if (j % s2 == (s2 - 1) / 2) break;
                if (lev != l) continue;
                a->x[c] = iv[i].lo + (j + 0.5) * h;
                a->w[c] = h;
                c++;
            }
        }
    }
    a->lstart[L] = c;
    a->n = total;
    return 0;
}

/* Midpoint sum of the distributed part with m[i] cells per interval. */
static double midpoint_sum(const axis *a, const alf_interval *iv, int niv, const int *m, int mult, double X, double Z)
{
    double s = 0.0, uz = 1.0 / Z;
    for (int i = 0; i < niv; i++) {
        int n = m[i] * mult;
        double h = (iv[i].hi - iv[i].lo) / n;
        for (int j = 0; j < n; j++) {
            double x = iv[i].lo + (j + 0.5) * h;
            s += alf_transformer_eval(a->t, x, (X - x) * uz - theta1(a, x)) * h;
        }
    }
    return s * uz;
}

/* Estimated error of the rule with m samples, relative to the axis's peak
 * over the probes: 17 receivers across X at the nearest, middle and
 * farthest Z (point terms are exact and cancel). */
static double probe_error(const axis *a, double lambda, const alf_interval *iv, int niv, const int *m, double Xlo,
                          double Xhi, double Zlo, double Zhi)
{
    (void)lambda;
    double worst = 0.0, peak = 0.0;
    double zs[3] = {Zlo, 0.5 * (Zlo + Zhi), Zhi};
    for (int kz = 0; kz < (Zhi > Zlo ? 3 : 1); kz++)
        for (int kx = 0; kx < 17; kx++) {
            double X = Xlo + (Xhi - Xlo) * kx / 16.0;
            double coarse = midpoint_sum(a, iv, niv, m, 1, X, zs[kz]), fine = midpoint_sum(a, iv, niv, m, 3, X, zs[kz]);
            worst = fmax(worst, fabs(coarse - fine) * 9.0 / 8.0);
            peak = fmax(peak, fabs(fine));
        }
    return peak > 0.0 ? worst / peak : 0.0;
}

static alf_result plan_axis(alf_gather *g, axis *a, alf_axis_plan *p, const alf_gather_desc *d, int k,
                            double tol, alf_error *err)
{
    double Xlo = d->receivers.lo[k], Xhi = d->receivers.hi[k];
    double Zlo = d->receivers.lo[2], Zhi = d->receivers.hi[2];
    const alf_interval *iv;
    int niv = alf_transformer_support(a->t, &iv);
    a->npt = alf_transformer_points(a->t, &a->pt);
    a->open = alf_transformer_kind(a->t) == ALF_TX_OPEN;
    memset(p, 0, sizeof *p);
    p->intervals = niv;
    p->points = a->npt;
    a->levels = g->levels;
    for (int l = 0; l <= g->levels; l++) a->lstart[l] = 0;
    for (int l = 0; l < g->levels; l++) a->lscale[l] = 1.0;
    if (niv == 0) return ALF_OK;

    /* The box's corners bound the angles; a caller that knows its receivers
     * (a beam along a tilted source) may know a tighter bound. */
    double th = theta_extreme(a, iv[0].lo, iv[niv - 1].hi, Xlo, Xhi, Zlo, Zhi);
    if (d->theta_max[k] > 0.0 && d->theta_max[k] < th) th = d->theta_max[k];
    double slope = 1.0 / Zlo + (a->psrc ? 1.0 / a->zs : 0.0);
    p->fmax = alf_transformer_local_freq(a->t, th, slope);
    /* The midpoint rule's error falls as 1/M^2: a margin of 2 over Nyquist
     * holds about 1e-5 of peak in the near zone, tighter tolerances scale it
     * by sqrt. In the far zone the oscillation is slow and what is left is
     * the rule's endpoint and kink terms, (h^2/24) [T'] ~ 1/(3 M^2) of peak
     * per interval (measured 1.7e-3 at M = 25): a floor of 1/sqrt(tol). */
    double margin = 2.0 * (tol < 1e-4 ? sqrt(1e-4 / tol) : 1.0);
    int floor_m = (int)ceil(1.0 / sqrt(tol));
    if (floor_m < MIN_SAMPLES_PER_INTERVAL) floor_m = MIN_SAMPLES_PER_INTERVAL;
    double width = 0.0;
    for (int i = 0; i < niv; i++) width += iv[i].hi - iv[i].lo;
    int *m = malloc(sizeof *m * (size_t)(niv > 0 ? niv : 1));
    if (!m) return alf__fail(err, ALF_ERR_ALLOC, "gather: out of memory");
    int total = 0, nyq = 0, under = 0;
    for (int i = 0; i < niv; i++) {
        double w = iv[i].hi - iv[i].lo;
        /* Counts in double first: 2 w fmax passes INT_MAX for a wide pattern
         * close to the occluder, and converting it to int was undefined
         * (found by fuzzing, issue 13). Nyquist saturates at 1e9; a planned
         * count past the limit fails here as it would below. */
        double qd = ceil(2.0 * w * p->fmax);
        int q = qd >= 1.0 ? (qd < 5e8 ? (int)qd : 500000000) : 1;
        nyq = (double)nyq + q < 1e9 ? nyq + q : 1000000000;
        if (d->samples > 0) {
            m[i] = (int)lround(d->samples * w / width);
            if (m[i] < 1) m[i] = 1;
        } else {
            double md = ceil(margin * 2.0 * w * p->fmax);
            if (!((double)total + md <= 50000000.0)) {
                free(m);
                return alf__fail(err, ALF_ERR_ALLOC,
                                 "gather: %.3g samples per axis requested (fmax %.3g /m); limit is 50000000",
                                 (double)total + md, p->fmax);
            }
            m[i] = (int)md;
            if (m[i] < floor_m) m[i] = floor_m;
        }
        if (m[i] % g->lmul) m[i] += g->lmul - m[i] % g->lmul;
        if (m[i] < q) under = 1;
        total += m[i];
    }
    /* The criterion is a bound from the integrand's frequency; the rule's
     * actual error depends on more (kinks, endpoints, the zone). So check it:
     * at probe receivers compare M samples with 3M (error ~ 1/M^2, so
     * e(M) ~ 9/8 |I_M - I_3M|) and refine until each axis holds tol / 2. */
    /* Probing costs 51 receivers at M and 3M: skip it where that is more
     * than the criterion's own count can be trusted to need (and fail fast
     * on counts past the limit). */
    if (d->samples == 0 && total <= 50000000 && (double)total * 4.0 * 51.0 <= 4e8) {
        /* at most 16 times the criterion's count, and only while refining
         * pays: outside the rule's 1/M^2 regime the estimate stops falling */
        double grown = 1.0, last = INFINITY;
        for (int it = 0; it < 6; it++) {
            double e = probe_error(a, g->lambda, iv, niv, m, Xlo, Xhi, Zlo, Zhi);
            p->probe_error = e;
            if (!(e > 0.5 * tol) || e > 0.5 * last || grown >= 16.0) break;
            last = e;
            double f = fmin(fmin(4.0, 1.05 * sqrt(e / (0.5 * tol))), 16.0 / grown);
            grown *= f;
            total = 0;
            for (int i = 0; i < niv; i++) {
                m[i] = (int)ceil(m[i] * f);
                if (m[i] % g->lmul) m[i] += g->lmul - m[i] % g->lmul;
                total += m[i];
            }
            if (total > 50000000) break;
        }
    }
    if (total > 50000000) {
        free(m);
        return alf__fail(err, ALF_ERR_ALLOC, "gather: %d samples per axis requested (fmax %.3g /m); limit is 50000000",
                         total, p->fmax);
    }
    if (fill_samples(a, g, iv, niv, m, total)) {
        free(m);
        return alf__fail(err, ALF_ERR_ALLOC, "gather: out of memory for %d samples", total);
    }
    free(m);
    p->samples = total;
    p->nyquist = nyq;
    g->plan.undersampled |= under;
    return ALF_OK;
}

/* Catmull-Rom on a sinusoid of period P sampled every h errs by about
 * (2 pi h / P)^3 / 12 of its amplitude: nodes per period for a tolerance. */
static double nodes_per_period(double tol)
{
    return 2.0 * M_PI / cbrt(12.0 * tol);
}

/* Nodes of the X x 1/Z table: along X and along u = 1/Z, their steps and
 * the first u. */
typedef struct table_dims {
    long tn, tnz;
    double h, du, ulo, ppp;
} table_dims;

static void table_size(const alf_gather *g, const axis *a, const alf_gather_desc *d, int k, double tol,
                       table_dims *t)
{
    double l = g->lambda, Xlo = d->receivers.lo[k], Xhi = d->receivers.hi[k];
    double Zlo = d->receivers.lo[2], Zhi = d->receivers.hi[2];
    double span = alf_transformer_span(a->t);
    double ppp = nodes_per_period(tol);
    /* |Ix|'s band limit in X is span / (lambda Z); in u = 1/Z the phase
     * difference of two occluder points varies at span max|X - x| / lambda. */
    double fX = span / (l * Zlo);
    double h = fX > 0.0 ? 1.0 / (fX * ppp) : (Xhi - Xlo) / 8.0;
    if (!(h > 0.0)) h = 1e-6;
    long tn = (long)ceil((Xhi - Xlo) / h) + 5;
    long tnz = 1;
    double du = 0.0, ulo = 1.0 / Zhi, uhi = 1.0 / Zlo;
    /* receivers on one plane, up to rounding of their positions */
    if (Zhi - Zlo <= 1e-9 * Zlo) Zhi = Zlo;
    if (Zhi > Zlo) {
        const alf_interval *iv;
        int niv = alf_transformer_support(a->t, &iv);
        double xc = niv ? 0.5 * (iv[0].lo + iv[niv - 1].hi) : 0.0;
        double reach = fmax(fabs(Xlo - xc), fabs(Xhi - xc)) + span;
        double fu = span * reach / l + 1.0;
        du = 1.0 / (fu * ppp);
        tnz = (long)ceil((uhi - ulo) / du) + 5;
    }
    *t = (table_dims){tn, tnz, h, du, ulo, ppp};
}

static alf_result build_table(alf_gather *g, axis *a, alf_axis_plan *p, const alf_gather_desc *d, int k,
                              double tol, char *why, size_t whylen)
{
    double l = g->lambda, Xlo = d->receivers.lo[k];
    if (a->n == 0 && a->npt == 0) {
        snprintf(why, whylen, "open: exact, no table");
        return ALF_OK;
    }
    table_dims td;
    table_size(g, a, d, k, tol, &td);
    long tn = td.tn, tnz = td.tnz;
    double h = td.h, du = td.du, ulo = td.ulo, ppp = td.ppp;
    if ((double)tn * (double)tnz > (double)TABLE_MAX_NODES) {
        snprintf(why, whylen, "table would need %ld x %ld nodes (> %ld): separable gather used", tn, tnz,
                 TABLE_MAX_NODES);
        return ALF_OK;
    }
    /* A node costs what a receiver costs: more nodes than receivers is more
     * work than gathering at the receivers themselves. */
    if (d->receiver_count > 0 && (double)tn * (double)tnz > (double)d->receiver_count) {
        snprintf(why, whylen, "table of %ld x %ld nodes exceeds the %ld receivers: separable gather used", tn, tnz,
                 d->receiver_count);
        return ALF_OK;
    }
    a->tab = malloc(sizeof *a->tab * (size_t)tn * (size_t)tnz);
    if (!a->tab) return ALF_ERR_ALLOC;
    a->tn = (int)tn;
    a->tnz = (int)tnz;
    a->tdx = h;
    a->tx0 = Xlo - 2.0 * h;
    a->tdu = du;
    a->tu0 = tnz > 1 ? ulo - 2.0 * du : ulo;
    long total = tn * tnz;
    /* Each node is independent: the split over threads cannot change a value. */
#pragma omp parallel for schedule(static)
    for (long q = 0; q < total; q++) {
        long iz = q / tn, ix = q % tn;
        double Z = 1.0 / (a->tu0 + (double)iz * a->tdu);
        a->tab[q] = axis_direct(a, l, a->tx0 + (double)ix * a->tdx, Z);
    }
    p->table_n = a->tn;
    p->table_nz = a->tnz;
    snprintf(why, whylen, "table %d x %d (%.0f nodes per fringe of span/(lambda Z))", a->tn, a->tnz, ppp);
    return ALF_OK;
}

/* ------------------------------------------------------------- far field
 *
 * Per axis, plane wave at theta0, pattern centred at c, y = x - c: the
 * paraxial field is U(X) = A Int t(x) exp(-i kappa y) exp(i q(y)) dx with
 * |A|^2 = 1/(lambda Z), kappa = 2 pi ((X - c)/Z - theta0)/lambda and
 * q = pi y^2/(lambda Z) (the tilt is linear in x, so q does not depend on
 * it). Dropping q leaves I_F = P(theta)/(lambda Z) with
 * P(theta) = |Int t exp(-i 2 pi theta x/lambda) dx|^2 = Int T(x, theta) dx
 * (integrate Eq. 3 over x), one function of theta = (X - c)/Z - theta0.
 *
 * The error. |U|^2 does not change when U is multiplied by exp(-i q0), so
 * take q~ = q - q0 with q0 = <q>, the mean under |t|, instead of q. Write
 * U/A = u_F + i V + R with u_F = Int t e^{-i kappa y}, V = Int t q~ e^{-i kappa y},
 * |R| <= Int |t| q~^2 / 2 (from |e^{iq} - 1 - iq| <= q^2/2). With
 * M0 = Int |t|, var = <q~^2> and dev = <|q~|> (means under |t|):
 *  - t real and even about c (slits of equal widths placed symmetrically,
 *    gratings, a rect): u_F and V are real, so the first-order term
 *    2 Re(u_F* i V) vanishes and
 *    |I - I_F| lambda Z <= 2 |u_F||R| + (|V| + |R|)^2 <= M0^2 [var + (dev + var/2)^2];
 *  - any other t: |U/A - u_F| <= M0 dev, so
 *    |I - I_F| lambda Z <= M0^2 (2 dev + dev^2).
 * Relative to the peak Pk of P over the receivers' angles, both carry the
 * factor M0^2 / Pk (1 for t >= 0 when theta = 0 is among them). With
 * phi = pi (D/2)^2/(lambda Zmin), q = phi (y/(D/2))^2: a single rect has
 * var = 4 phi^2/45 and dev = 4 phi/(9 sqrt 3) = 0.2566 phi, so the bound is
 * 0.155 phi^2 + O(phi^3) (without the constant phase, (1/9 + 1/5) phi^2);
 * two narrow slits far apart have q nearly constant over t, var and dev
 * near 0, as they must: their far-field error is a common phase. Asymmetric
 * or complex t: 2 dev ~ 0.51 phi for a rect, first order.
 *
 * Behind a lens, t = rect(y/a) exp(-i pi y^2/(lambda f)), the lens's chirp
 * and q partly cancel: U/A = Int rect(y/a) e^{-i kappa y} e^{i q_L} dy with
 * q_L = pi y^2 (1/Z - 1/f)/lambda, the same kappa. Dropping q_L (not q)
 * leaves I_F = P_a(theta)/(lambda Z) at the same theta = (X - c)/Z - theta0,
 * with P_a(theta) = |Int rect(y/a) e^{-i 2 pi theta y/lambda} dy|^2
 * = a^2 sinc^2(a theta/lambda) the bare aperture's power spectrum. In
 * Wigner terms T_lens(x, th) = T_rect(y, th + y/f), so the gather's
 * argument (X - x)/Z - theta0 + y/f = theta - y (1/Z - 1/f): at Z = f the
 * gather is Int T_rect(y, theta) dy = P_a(theta) exactly (the focus of a
 * tilted wave at X = c + f theta0), and P_a(theta) = Int T_lens(x, theta - y/f) dx
 * is the marginal of the unsheared rect. The residual integrand rect e^{i q_L}
 * is the real even case above with 1/Z replaced by 1/Z - 1/f (whose sign is
 * immaterial: only q~^2 and |q~| enter), so the second-order bound holds with
 * phi = pi (a/2)^2 max |1/Z - 1/f| / lambda over the receivers' [Zmin, Zmax]
 * (1/Z - 1/f is monotone: an end), 0 at the focal plane. The planner takes
 * whichever form bounds lower, this one or the plain one (the lens's chirp
 * kept in t, first order in pi (a/2)^2/(lambda Zmin), for Z >> f); P_a is
 * tabulated in closed form, one value a node instead of a sum over samples.
 *
 * Slits and gratings have one too: P(theta) = Int T(x, theta) dx is the power
 * spectrum |t^(theta/lambda)|^2, t^(f) = Int t(x) exp(-i 2 pi f x) dx, with
 * no other factor (Eq. 3 integrated over x is the autocorrelation's Fourier
 * transform), so n slits of width a at pitch s give a^2 sinc^2(a theta/lambda)
 * (sin(n pi v)/sin(pi v))^2, v = s theta/lambda, and the sinusoidal grating
 * its three shifted sincs squared (alf__transformer_marginal): O(1) a node,
 * where the sum over samples is O(samples x slits), and exact, where the sum
 * carries the midpoint rule's error (sized to tol/2 at the probe receivers;
 * at the nodes, Z = infinity, measured up to 1.3 tol/2).
 * tests/test_farfield.c measures both against the Fresnel integrals, the
 * closed forms against the sums at every node. */

/* Moments of |t| about c in units of phi: var and dev of y^2 - <y^2>,
 * y = (x - c)/(D/2), and M0 = Int |t| dx. known = 0: t is not known here
 * (a sampled or borrowed transformer). */
typedef struct far_moments {
    int known, real_even;
    double m0, var, dev;
} far_moments;

/* Int_l^r |y^2 - mu| dy, mu >= 0: pieces split where the sign turns. */
static double abs_dev_piece(double l, double r, double mu)
{
    double cut[4] = {l, -sqrt(mu), sqrt(mu), r}, s = 0.0;
    for (int i = 0; i < 3; i++) {
        double p = fmax(l, cut[i]), q = fmin(r, cut[i + 1]);
        if (q > p) s += fabs((q * q * q - p * p * p) / 3.0 - mu * (q - p));
    }
    return s;
}

/* n rects of width w at centres c0 + j s, uniform |t| = 1 on them. */
static void rects_moments(int n, double w, double c0, double s, double c, double half, far_moments *mo)
{
    double len = 0.0, m2 = 0.0, m4 = 0.0, dev = 0.0;
    for (int j = 0; j < n; j++) {
        double l = (c0 + j * s - 0.5 * w - c) / half, r = (c0 + j * s + 0.5 * w - c) / half;
        len += r - l;
        m2 += (r * r * r - l * l * l) / 3.0;
        m4 += (pow(r, 5) - pow(l, 5)) / 5.0;
    }
    double s1 = m2 / len;
    for (int j = 0; j < n; j++) {
        double l = (c0 + j * s - 0.5 * w - c) / half, r = (c0 + j * s + 0.5 * w - c) / half;
        dev += abs_dev_piece(l, r, s1);
    }
    mo->known = 1;
    mo->m0 = n * w;
    mo->var = fmax(0.0, m4 / len - s1 * s1);
    mo->dev = dev / len;
}

/* The moments from the desc the axis's transformer was made from; the
 * sinusoidal grating's weight 1/2 + (m/2) cos by the gather's own samples,
 * which resolve its pitch. */
static void far_moments_of(const axis *a, const alf_tx_desc *td, double c, double half, far_moments *mo)
{
    memset(mo, 0, sizeof *mo);
    if (!a->own || !(half > 0.0)) return;
    switch (td->kind) {
    case ALF_TX_SLITS: {
        int n = td->count > 1 ? td->count : 1;
        double s = n > 1 ? td->separation : 0.0;
        rects_moments(n, td->width, td->center - 0.5 * (n - 1) * s, s, c, half, mo);
        mo->real_even = 1;
        return;
    }
    case ALF_TX_BIN_GRATING: {
        /* the transformer's slits: floor(W/p) of width duty p at pitch p */
        int n = (int)floor(td->width / td->pitch + 1e-9);
        rects_moments(n, td->duty * td->pitch, td->center - 0.5 * (n - 1) * td->pitch, td->pitch, c, half, mo);
        mo->real_even = 1;
        return;
    }
    case ALF_TX_LENS:
        rects_moments(1, td->width, td->center, 0.0, c, half, mo);
        return;
    case ALF_TX_SIN_GRATING: {
        double m0 = 0.0, m2 = 0.0, m4 = 0.0, dev = 0.0;
        for (int pass = 0; pass < 2; pass++)
            for (int i = 0; i < a->n; i++) {
                double wt = (0.5 + 0.5 * td->modulation * cos(2.0 * M_PI * (a->x[i] - td->center) / td->pitch)) * a->w[i];
                double y2 = (a->x[i] - c) * (a->x[i] - c) / (half * half);
                if (pass == 0) {
                    m0 += wt;
                    m2 += wt * y2;
                    m4 += wt * y2 * y2;
                } else {
                    dev += wt * fabs(y2 - m2 / m0);
                }
            }
        if (!(m0 > 0.0)) return;
        mo->known = 1;
        mo->real_even = 1;
        mo->m0 = m0;
        mo->var = fmax(0.0, m4 / m0 - (m2 / m0) * (m2 / m0));
        mo->dev = dev / m0;
        return;
    }
    default: return;
    }
}

/* The bound above at phase phi, times ratio = M0^2 / Pk. */
static double far_bound(const far_moments *mo, double phi, double ratio)
{
    if (!mo->known || !(ratio < INFINITY)) return INFINITY;
    double v = phi * phi * mo->var, e = phi * mo->dev;
    double b = mo->real_even ? v + (e + 0.5 * v) * (e + 0.5 * v) : e * (2.0 + e);
    return b * ratio;
}

/* Decides the far-field shortcut for one axis and builds its table of P
 * over the receivers' theta = (X - c)/Z - theta0 (the box's corners, within
 * the caller's theta_max). The error budget: the approximation tol/4, the
 * planner's rule tol/2, Catmull-Rom tol/4 at the finest period of P,
 * lambda/D (the autocorrelation of t reaches |s| <= D). */
static alf_result plan_far(alf_gather *g, axis *a, alf_axis_plan *p, const alf_gather_desc *d, int k, double tol,
                           char *why, size_t whylen)
{
    const char *an = k ? "y" : "x";
    const alf_interval *iv;
    int niv = alf_transformer_support(a->t, &iv);
    if (niv == 0 || a->n == 0) {
        snprintf(why, whylen, "%s far field n/a (no distributed part)", an);
        return ALF_OK;
    }
    double l = g->lambda, c = 0.5 * (iv[0].lo + iv[niv - 1].hi), half = 0.5 * (iv[niv - 1].hi - iv[0].lo);
    double Xlo = d->receivers.lo[k], Xhi = d->receivers.hi[k], Zlo = d->receivers.lo[2], Zhi = d->receivers.hi[2];
    double ftol = 0.25 * tol, flimit = tol > 1e-3 ? tol : 1e-3;
    p->fresnel_number = half * half / (l * Zlo);
    const char *no = d->far_field < 0 ? "off by request"
                     : g->method == ALF_METHOD_BRUTE ? "not with the brute method (the paper's loop, the reference)"
                     : g->levels > 1 ? "not with progressive levels"
                     : a->psrc ? "not for a point source (plane waves only)" : NULL;
    if (a->psrc) {
        snprintf(why, whylen, "%s far field %s: N_F %.3g", an, no, p->fresnel_number);
        return ALF_OK;
    }
    double phi = M_PI * p->fresnel_number;
    const alf_tx_desc *txd = k ? &d->occ.y : &d->occ.x;
    far_moments mo;
    far_moments_of(a, txd, c, half, &mo);
    /* A lens: the bare aperture's form (above), real and even, at the worst
     * 1/Z - 1/f, where it bounds lower than the lens's chirp kept in t. */
    int lens = 0;
    if (mo.known && txd->kind == ALF_TX_LENS) {
        double fl = txd->focal, nl = half * half * fmax(fabs(1.0 / Zlo - 1.0 / fl), fabs(1.0 / Zhi - 1.0 / fl)) / l;
        far_moments ml = mo;
        ml.real_even = 1;
        if (far_bound(&ml, M_PI * nl, 1.0) <= far_bound(&mo, phi, 1.0)) {
            lens = 1;
            mo = ml;
            p->fresnel_number = nl;
            phi = M_PI * nl;
        }
    }
    const char *ltag = lens ? " (the lens's aperture at 1/Z - 1/f)" : "";
    /* P in closed form: the lens's aperture form, or t's own power spectrum */
    int marg = !lens && alf__transformer_has_marginal(a->t);
    /* M0^2 >= Pk: the bound can only grow once the table shows the peak */
    p->far_field_error = far_bound(&mo, phi, 1.0);
    if (no) {
        snprintf(why, whylen, "%s far field %s: N_F %.3g, bound %.2g", an, no, p->fresnel_number, p->far_field_error);
        return ALF_OK;
    }
    int force = d->far_field > 0;
    if (!force && !(p->far_field_error <= ftol)) {
        if (mo.known)
            snprintf(why, whylen, "%s near/intermediate zone: N_F=%.3g%s, bound %.2g > tol/4 = %.2g", an,
                     p->fresnel_number, ltag, p->far_field_error, ftol);
        else
            snprintf(why, whylen, "%s near/intermediate zone: N_F=%.3g, far-field bound unknown (t not known here)",
                     an, p->fresnel_number);
        return ALF_OK;
    }
    double tlo = INFINITY, thi = -INFINITY, Xv[2] = {Xlo, Xhi}, Zv[2] = {Zlo, Zhi};
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) {
            double th = (Xv[i] - c) / Zv[j] - a->th0;
            tlo = fmin(tlo, th);
            thi = fmax(thi, th);
        }
    double hint = d->theta_max[k];
    if (hint > 0.0 && fmax(tlo, -hint) <= fmin(thi, hint)) {
        tlo = fmax(tlo, -hint);
        thi = fmin(thi, hint);
    }
    double ppp = nodes_per_period(ftol), dth = l / (2.0 * half) / ppp;
    double nodes = ceil((thi - tlo) / dth) + 5.0;
    /* Work, in transformer evaluations: a node of P costs a sum over the
     * axis's samples, as a receiver's gather does; a closed form one. */
    double ncost = lens || marg ? 1.0 : (double)a->n, rcost = (double)a->n;
    const char *cost = NULL;
    char costbuf[160];
    if (nodes > (double)TABLE_MAX_NODES) {
        snprintf(costbuf, sizeof costbuf, "its table would need %.0f nodes (> %ld)", nodes, TABLE_MAX_NODES);
        cost = costbuf;
    } else if (!force && d->receiver_count > 0 && nodes * ncost > (double)d->receiver_count * rcost) {
        snprintf(costbuf, sizeof costbuf, "its table of %.0f nodes costs more than the %ld receivers", nodes,
                 d->receiver_count);
        cost = costbuf;
    } else if (!force && d->receiver_count <= 0 && g->method == ALF_METHOD_SEPARABLE &&
               nodes * ncost > (double)FAR_NODES_UNCOUNTED * rcost) {
        snprintf(costbuf, sizeof costbuf,
                 "its table of %.0f nodes costs more than the %ld receivers' gathers a separable gather spends "
                 "on an unknown receiver count", nodes, FAR_NODES_UNCOUNTED);
        cost = costbuf;
    } else if (!force && g->method == ALF_METHOD_TABLE) {
        table_dims td;
        table_size(g, a, d, k, tol, &td);
        if ((double)td.tn * (double)td.tnz * rcost <= nodes * ncost) {
            snprintf(costbuf, sizeof costbuf, "the exact X x 1/Z table (%ld x %ld) costs no more than its %.0f nodes",
                     td.tn, td.tnz, nodes);
            cost = costbuf;
        }
    }
    if (cost) {
        snprintf(why, whylen, "%s far field%s not used: N_F %.3g%s, bound %.2g, but %s", an,
                 force ? " (forced)" : "", p->fresnel_number, ltag, p->far_field_error, cost);
        return ALF_OK;
    }
    long fn = (long)nodes;
    double *tab = malloc(sizeof *tab * (size_t)fn);
    if (!tab) return ALF_ERR_ALLOC;
    double th0 = tlo - 2.0 * dth;
    /* Z = infinity: theta no longer depends on x (the lens's form: P_a in
     * closed form; slits and gratings: their power spectrum); each node
     * independent. */
    double aw = txd->width;
#pragma omp parallel for schedule(static)
    for (long j = 0; j < fn; j++) {
        double th = th0 + (double)j * dth, s = 0.0;
        if (lens) {
            s = aw * alf__sinc(aw * th / l);
            s *= s;
        } else if (marg) {
            s = alf__transformer_marginal(a->t, th);
        } else {
            s = far_sum(a, th);
        }
        tab[j] = s;
    }
    double pk = 0.0;
    for (long j = 2; j < fn - 2; j++) pk = fmax(pk, tab[j]);
    p->far_field_error = far_bound(&mo, phi, pk > 0.0 ? mo.m0 * mo.m0 / pk : INFINITY);
    if (!force && !(p->far_field_error <= ftol)) {
        free(tab);
        snprintf(why, whylen, "%s near/intermediate zone: N_F=%.3g%s, bound %.2g (of the receivers' peak) > tol/4 = %.2g",
                 an, p->fresnel_number, ltag, p->far_field_error, ftol);
        return ALF_OK;
    }
    a->ftab = tab;
    a->fn = (int)fn;
    a->fc = c;
    a->fth0 = th0;
    a->fdth = dth;
    p->far_field = 1;
    p->table_n = a->fn;
    p->table_nz = 1;
    int beyond = !(p->far_field_error <= flimit);
    if (beyond) g->plan.far_field_beyond = 1;
    snprintf(why, whylen, "%s far field%s: N_F %.3g%s, bound %.2g %s %s %.2g: 1D table of %d nodes over theta [%.4g, %.4g] "
             "(%.0f per lambda/D, %s)",
             an, beyond ? " FORCED BEYOND ITS RANGE" : force ? " (forced)" : "", p->fresnel_number, ltag,
             p->far_field_error, beyond ? ">" : "<=", beyond ? "max(tol, 1e-3)" : force ? "max(tol, 1e-3)" : "tol/4",
             beyond || force ? flimit : ftol, a->fn, tlo, thi, ppp,
             lens || marg ? "closed form" : "summed over the samples");
    return ALF_OK;
}

alf_result alf_gather_create(const alf_gather_desc *d, alf_gather **out, alf_error *err)
{
    alf_result r;
    *out = NULL;
    if ((r = alf__positive(err, "wavelength", d->lambda))) return r;
    if (d->method < ALF_METHOD_BRUTE || d->method > ALF_METHOD_TABLE)
        return alf__fail(err, ALF_ERR_PARAM, "gather method = %d is unknown", (int)d->method);
    if (d->samples < 0) return alf__fail(err, ALF_ERR_PARAM, "samples = %d must be >= 0 (0: planner)", d->samples);
    if (d->levels < 0 || d->levels > MAX_LEVELS)
        return alf__fail(err, ALF_ERR_PARAM, "progressive levels = %d must be in [0, %d]", d->levels, MAX_LEVELS);
    if (!isfinite(d->tol) || d->tol < 0.0 || d->tol >= 1.0)
        return alf__fail(err, ALF_ERR_PARAM, "tolerance = %g must be in [0, 1)", d->tol);
    if ((r = check_vec(err, "occluder origin", d->occ.origin)) || (r = check_vec(err, "occluder u", d->occ.u)) ||
        (r = check_vec(err, "occluder v", d->occ.v)))
        return r;
    for (int k = 0; k < 3; k++) {
        if (!isfinite(d->receivers.lo[k]) || !isfinite(d->receivers.hi[k]) || d->receivers.lo[k] > d->receivers.hi[k])
            return alf__fail(err, ALF_ERR_PARAM, "receiver box axis %d = [%g, %g] is empty or not finite", k,
                             d->receivers.lo[k], d->receivers.hi[k]);
    }
    if (d->receivers.lo[2] <= 0.0)
        return alf__fail(err, ALF_ERR_GEOMETRY,
                         "receiver box reaches Z = %g m: receivers must be behind the occluder (Z > 0)",
                         d->receivers.lo[2]);

    alf_gather *g = calloc(1, sizeof *g);
    if (!g) return alf__fail(err, ALF_ERR_ALLOC, "gather: out of memory");
    g->lambda = d->lambda;
    g->method = d->method;
    g->levels = d->levels > 1 ? d->levels : 1;
    g->lmul = 1;
    for (int l = 1; l < g->levels; l++) g->lmul *= 3;
    double tol = d->tol > 0.0 ? d->tol : 1e-4;

    for (int i = 0; i < 3; i++) g->o[i] = d->occ.origin[i];
    if ((r = alf_occluder_frame(&d->occ, g->u, g->v, g->n, err))) goto fail;

    /* The source in the occluder frame. */
    if (d->src.kind == ALF_SOURCE_PLANE) {
        double dl[3] = {dot3(d->src.dir, g->u), dot3(d->src.dir, g->v), dot3(d->src.dir, g->n)};
        if ((r = check_vec(err, "source direction", d->src.dir))) goto fail;
        if (!(dl[2] > 0.0)) {
            r = alf__fail(err, ALF_ERR_GEOMETRY,
                          "plane wave direction (%g, %g, %g) does not travel through the occluder (n . dir = %g <= 0)",
                          d->src.dir[0], d->src.dir[1], d->src.dir[2], dl[2]);
            goto fail;
        }
        g->ax[0].th0 = dl[0] / dl[2];
        g->ax[1].th0 = dl[1] / dl[2];
    } else if (d->src.kind == ALF_SOURCE_POINT) {
        double loc[3];
        if ((r = check_vec(err, "source position", d->src.pos))) goto fail;
        alf_gather_to_local(g, d->src.pos, loc);
        if (!(loc[2] < 0.0)) {
            r = alf__fail(err, ALF_ERR_GEOMETRY, "point source is not in front of the occluder (its Z = %g m must be < 0)",
                          loc[2]);
            goto fail;
        }
        for (int k = 0; k < 2; k++) {
            g->ax[k].psrc = 1;
            g->ax[k].xs = loc[k];
            g->ax[k].zs = -loc[2];
        }
    } else {
        r = alf__fail(err, ALF_ERR_PARAM, "source kind = %d is unknown", (int)d->src.kind);
        goto fail;
    }

    for (int k = 0; k < 2; k++) {
        const alf_transformer *given = k ? d->ty : d->tx;
        if (given) {
            g->ax[k].t = given;
        } else {
            alf_error e2;
            r = alf_transformer_create(k ? &d->occ.y : &d->occ.x, d->lambda, &g->ax[k].own, &e2);
            if (r) {
                alf__fail(err, r, "occluder %s axis: %s", k ? "y" : "x", e2.msg);
                goto fail;
            }
            g->ax[k].t = g->ax[k].own;
        }
        if ((r = plan_axis(g, &g->ax[k], k ? &g->plan.y : &g->plan.x, d, k, tol, err))) goto fail;
    }

    /* Paraxial range: the widest angle between a receiver and a point of the
     * occluder, and how far receivers reach outside the geometric beam. */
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
    double ptol = tol > 1e-3 ? tol : 1e-3;
    g->plan.max_angle = atan(ang);
    g->plan.paraxial_limit = alf_paraxial_limit(span, feat, d->lambda, ptol);
    /* Two regions: the lit beam at its own angle, where the envelope is 1
     * (a tilted source is the case), and the widest receivers outside it. */
    double in_beam = sqrt(beam[0] * beam[0] + beam[1] * beam[1]);
    g->plan.paraxial_error = fmax(alf_paraxial_error_model(span, feat, d->lambda, fmin(in_beam, ang), 0.0),
                                  alf_paraxial_error_model(span, feat, d->lambda, ang, outside));
    g->plan.beyond_paraxial = g->plan.paraxial_error > ptol;

    char why[2][160] = {"", ""}, far[2][320] = {"", ""};
    for (int k = 0; k < 2; k++)
        if ((r = plan_far(g, &g->ax[k], k ? &g->plan.y : &g->plan.x, d, k, tol, far[k], sizeof far[k]))) {
            r = alf__fail(err, r, "gather: out of memory for the far-field table");
            goto fail;
        }
    if (d->method == ALF_METHOD_TABLE)
        for (int k = 0; k < 2; k++)
            if (!g->ax[k].ftab &&
                (r = build_table(g, &g->ax[k], k ? &g->plan.y : &g->plan.x, d, k, tol, why[k], sizeof why[k])))
                goto fail;

    snprintf(g->plan.reason, sizeof g->plan.reason,
             "%s: x %d samples (Nyquist %d, fmax %.3g/m, %d intervals, %d point terms)%s%s; "
             "y %d samples (Nyquist %d, fmax %.3g/m)%s%s; %s; max angle %.2f deg vs paraxial limit %.2f deg for %.0e%s",
             alf_method_name(d->method), g->plan.x.samples, g->plan.x.nyquist, g->plan.x.fmax, g->plan.x.intervals,
             g->plan.x.points, why[0][0] ? ", " : "", why[0], g->plan.y.samples, g->plan.y.nyquist, g->plan.y.fmax,
             why[1][0] ? ", " : "", why[1],
             d->samples ? (g->plan.undersampled ? "FORCED BELOW NYQUIST: expect aliasing" : "forced count")
                        : "planner's count, Nyquist x margin",
             g->plan.max_angle * 180.0 / M_PI, g->plan.paraxial_limit * 180.0 / M_PI, ptol,
             g->plan.beyond_paraxial ? " (BEYOND PARAXIAL RANGE)" : "");
    size_t used = strlen(g->plan.reason);
    snprintf(g->plan.reason + used, sizeof g->plan.reason - used, "; %s; %s", far[0], far[1]);
    *out = g;
    return ALF_OK;
fail:
    alf_gather_destroy(g);
    return r;
}
