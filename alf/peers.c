/* peers.c - OPD phasor sums, the first of the peers the ALF gather is
 * measured against (see peers.h); the angular spectrum method is in
 * peers_asm.c. */
#include "peers.h"
#include "internal.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------- OPD sample sets */

struct alf_peer_samples {
    int n;
    alf_peer_sample *s;
};

/* Sample sets stay below this so that counts, and the products of counts
 * the brute sum forms, never overflow an int. */
#define PEER_MAX_SAMPLES (1 << 28)

static alf_result samples_alloc(long long n, alf_peer_samples **out, alf_error *err)
{
    if (n > PEER_MAX_SAMPLES)
        return alf__fail(err, ALF_ERR_ALLOC, "samples: %lld samples exceed the limit of %d", n,
                    PEER_MAX_SAMPLES);
    alf_peer_samples *s = calloc(1, sizeof *s);
    if (!s) return alf__fail(err, ALF_ERR_ALLOC, "samples: out of memory");
    s->n = (int)n;
    if (n > 0) {
        s->s = malloc((size_t)n * sizeof *s->s);
        if (!s->s) {
            free(s);
            return alf__fail(err, ALF_ERR_ALLOC, "samples: out of memory for %lld samples", n);
        }
    }
    *out = s;
    return ALF_OK;
}

alf_result alf_peer_samples_create_slits(const alf_peer_slits_desc *desc,
                                         alf_peer_samples **out, alf_error *err)
{
    if (!out) return alf__fail(err, ALF_ERR_PARAM, "samples: out = NULL must point to a result");
    *out = NULL;
    if (!desc) return alf__fail(err, ALF_ERR_PARAM, "samples: desc = NULL must point to a slits desc");
    if (desc->count < 1 || !desc->slits)
        return alf__fail(err, ALF_ERR_PARAM, "samples: count = %d must be >= 1 with slits given",
                    desc->count);
    if (desc->per_slit < 0)
        return alf__fail(err, ALF_ERR_PARAM, "samples: per_slit = %d must be >= 0", desc->per_slit);
    if (desc->per_slit == 0 && desc->samples < 1)
        return alf__fail(err, ALF_ERR_PARAM, "samples: samples = %d must be >= 1 (or per_slit > 0)",
                    desc->samples);
    double total_w = 0.0;
    for (int k = 0; k < desc->count; k++) {
        const alf_slit *sl = &desc->slits[k];
        if (!isfinite(sl->center))
            return alf__fail(err, ALF_ERR_PARAM, "samples: slits[%d].center = %g m must be finite", k,
                        sl->center);
        if (!alf__finite_pos(sl->width))
            return alf__fail(err, ALF_ERR_PARAM, "samples: slits[%d].width = %g m must be > 0", k,
                        sl->width);
        total_w += sl->width;
    }

    /* Per slit counts first, so the allocation is exact. Splitting by the
     * rounded cumulative width keeps the total at `samples` and is the same
     * on every run. */
    long long total = 0;
    int *cnt = malloc((size_t)desc->count * sizeof *cnt);
    if (!cnt) return alf__fail(err, ALF_ERR_ALLOC, "samples: out of memory");
    double cum = 0.0;
    long long prev = 0;
    for (int k = 0; k < desc->count; k++) {
        long long m;
        if (desc->per_slit > 0) {
            m = desc->per_slit;
        } else {
            cum += desc->slits[k].width;
            long long upto = llround((double)desc->samples * cum / total_w);
            m = upto - prev;
            prev = upto;
            if (m < 1) m = 1;
        }
        cnt[k] = (int)m;
        total += m;
    }
    alf_peer_samples *s;
    alf_result r = samples_alloc(total, &s, err);
    if (r != ALF_OK) {
        free(cnt);
        return r;
    }
    int j = 0;
    for (int k = 0; k < desc->count; k++) {
        const alf_slit *sl = &desc->slits[k];
        double h = sl->width / cnt[k], x0 = sl->center - 0.5 * sl->width;
        for (int i = 0; i < cnt[k]; i++, j++)
            s->s[j] = (alf_peer_sample){x0 + (i + 0.5) * h, 1.0, 0.0, h};
    }
    free(cnt);
    *out = s;
    return alf__ok(err);
}

alf_result alf_peer_samples_create_sampled(const double *t, int n, double x0, double dx,
                                           int oversample, alf_peer_samples **out,
                                           alf_error *err)
{
    if (!out) return alf__fail(err, ALF_ERR_PARAM, "samples: out = NULL must point to a result");
    *out = NULL;
    if (n < 1 || !t)
        return alf__fail(err, ALF_ERR_PARAM, "samples: n = %d must be >= 1 with t given", n);
    if (!isfinite(x0)) return alf__fail(err, ALF_ERR_PARAM, "samples: x0 = %g m must be finite", x0);
    if (!alf__finite_pos(dx)) return alf__fail(err, ALF_ERR_PARAM, "samples: dx = %g m must be > 0", dx);
    if (oversample < 0)
        return alf__fail(err, ALF_ERR_PARAM, "samples: oversample = %d must be >= 0", oversample);
    int os = oversample ? oversample : 1;
    long long nz = 0;
    for (int i = 0; i < n; i++) {
        if (!isfinite(t[2 * i]) || !isfinite(t[2 * i + 1]))
            return alf__fail(err, ALF_ERR_PARAM, "samples: t[%d] = %g%+gi must be finite", i,
                        t[2 * i], t[2 * i + 1]);
        if (t[2 * i] != 0.0 || t[2 * i + 1] != 0.0) nz++;
    }
    alf_peer_samples *s;
    alf_result r = samples_alloc(nz * os, &s, err);
    if (r != ALF_OK) return r;
    double h = dx / os;
    int j = 0;
    for (int i = 0; i < n; i++) {
        if (t[2 * i] == 0.0 && t[2 * i + 1] == 0.0) continue;
        for (int k = 0; k < os; k++, j++)
            s->s[j] = (alf_peer_sample){x0 + i * dx + (k + 0.5) * h, t[2 * i], t[2 * i + 1], h};
    }
    *out = s;
    return alf__ok(err);
}

alf_result alf_peer_samples_create(const alf_peer_sample *smp, int n, alf_peer_samples **out,
                                   alf_error *err)
{
    if (!out) return alf__fail(err, ALF_ERR_PARAM, "samples: out = NULL must point to a result");
    *out = NULL;
    if (n < 0 || (n > 0 && !smp))
        return alf__fail(err, ALF_ERR_PARAM, "samples: n = %d must be >= 0 with samples given", n);
    for (int i = 0; i < n; i++) {
        const alf_peer_sample *q = &smp[i];
        if (!isfinite(q->x) || !isfinite(q->re) || !isfinite(q->im))
            return alf__fail(err, ALF_ERR_PARAM, "samples: s[%d] = (x %g m, t %g%+gi) must be finite",
                        i, q->x, q->re, q->im);
        if (!alf__finite_pos(q->w))
            return alf__fail(err, ALF_ERR_PARAM, "samples: s[%d].w = %g m must be > 0", i, q->w);
    }
    alf_peer_samples *s;
    alf_result r = samples_alloc(n, &s, err);
    if (r != ALF_OK) return r;
    if (n > 0) memcpy(s->s, smp, (size_t)n * sizeof *smp);
    *out = s;
    return alf__ok(err);
}

void alf_peer_samples_destroy(alf_peer_samples *s)
{
    if (!s) return;
    free(s->s);
    free(s);
}

int alf_peer_samples_count(const alf_peer_samples *s) { return s ? s->n : 0; }
const alf_peer_sample *alf_peer_samples_data(const alf_peer_samples *s) { return s ? s->s : NULL; }

/* ------------------------------------------------------------ OPD method
 *
 * Per axis, with u = 1/Z and theta = X/Z, the sum is
 *     S(theta, u) = Sum_j c_j exp(i (A x_j^2 - B x_j)),  c_j = t_j w_j,
 *     A = pi (1/zs + u)/lambda,  B = 2 pi (theta + s)/lambda,
 * s = xs/zs for a point source and -theta0 for a plane wave, and
 * |U|^2 = (u/lambda) |S|^2. The constant phases pi (X^2/Z + xs^2/zs)/lambda
 * are left out of the loop. S is a trigonometric polynomial in theta and in u,
 * which is why the table lives on (theta, u). */

/* One table axis. k intervals over [lo, hi] and one ghost node beyond each
 * end, so Catmull-Rom has its four nodes everywhere inside; k == 0 is a
 * single node for a range of zero width. */
typedef struct tab_dim {
    int k, n;
    double lo, hi, h, first;
} tab_dim;

typedef struct opd_axis {
    int open;                   /* no occluder along this axis */
    int n;
    double *x, *x2, *cre, *cim;     /* structure of arrays for the inner loop */
    double s;                   /* xs/zs (point) or -theta0 (plane) */
    double pos_src;             /* xs (point) or theta0 (plane), for the field's phases */
    double xmin, xmax, x2min, x2max;
    int has_table;
    tab_dim dt, du;
    double *g;                  /* du.n rows of dt.n values: |S|^2 / lambda */
    alf_peer_table_info info;
} opd_axis;

struct alf_peer_opd {
    alf_method method;
    alf_source_kind kind;
    double lambda, inv_zs, zs;
    opd_axis ax[2];
};

static double axis_sum(const opd_axis *a, double lambda, double inv_zs, double th, double u,
                       double *sre, double *sim)
{
    double A = M_PI * (inv_zs + u) / lambda, B = 2.0 * M_PI * (th + a->s) / lambda;
    double re = 0.0, im = 0.0;
    for (int j = 0; j < a->n; j++) {
        double ph = A * a->x2[j] - B * a->x[j];
        double c = cos(ph), s = sin(ph);
        re += a->cre[j] * c - a->cim[j] * s;
        im += a->cre[j] * s + a->cim[j] * c;
    }
    if (sre) *sre = re;
    if (sim) *sim = im;
    return (re * re + im * im) / lambda;
}

/* |U|^2 along an axis at (theta, u) by the direct sum; open axis analytic. */
static double axis_direct(const alf_peer_opd *o, int axis, double th, double u)
{
    const opd_axis *a = &o->ax[axis];
    if (a->open) return u / (u + o->inv_zs);
    return u * axis_sum(a, o->lambda, o->inv_zs, th, u, NULL, NULL);
}

/* Catmull-Rom weights for the cell [p1, p2] at fraction t. */
static void cr_weights(double t, double w[4])
{
    double t2 = t * t, t3 = t2 * t;
    w[0] = 0.5 * (-t + 2.0 * t2 - t3);
    w[1] = 0.5 * (2.0 - 5.0 * t2 + 3.0 * t3);
    w[2] = 0.5 * (t + 4.0 * t2 - 3.0 * t3);
    w[3] = 0.5 * (-t2 + t3);
}

static void dim_set(tab_dim *d, double lo, double hi, int k)
{
    d->lo = lo;
    d->hi = hi;
    d->k = k;
    if (k == 0) {
        d->n = 1;
        d->h = 0.0;
        d->first = lo;
    } else {
        d->n = k + 3;
        d->h = (hi - lo) / k;
        d->first = lo - d->h;
    }
}

static double dim_node(const tab_dim *d, int i) { return d->k ? d->first + i * d->h : d->lo; }

/* Where v falls: first node index and 1 or 4 weights; 0 if outside. A single
 * node accepts v within rounding (1e-12 relative) of it; a range accepts a
 * rounding-sized overshoot of its ends (the cubic extrapolates a hair). */
static int dim_locate(const tab_dim *d, double v, int *i0, double w[4])
{
    if (d->k == 0) {
        if (!(fabs(v - d->lo) <= 1e-12 * fabs(d->lo))) return 0;
        *i0 = 0;
        w[0] = 1.0;
        return 1;
    }
    double s = (v - d->first) / d->h;
    if (!(s >= 1.0 - 1e-6 && s <= d->k + 1.0 + 1e-6)) return 0;
    int i = (int)floor(s);
    if (i < 1) i = 1;
    if (i > d->k) i = d->k;
    cr_weights(s - i, w);
    *i0 = i - 1;
    return 4;
}

static double tab_interp(const opd_axis *a, int it0, const double *wt, int nt, int iu0,
                         const double *wu, int nu)
{
    double v = 0.0;
    for (int p = 0; p < nu; p++) {
        const double *row = a->g + (size_t)(iu0 + p) * a->dt.n + it0;
        double r = 0.0;
        for (int q = 0; q < nt; q++) r += wt[q] * row[q];
        v += wu[p] * r;
    }
    return v;
}

/* |U|^2 from the table into *v; 0 if (th, u) is outside it. */
static int axis_table(const opd_axis *a, double th, double u, double *v)
{
    int it0, iu0;
    double wt[4], wu[4];
    int nt = dim_locate(&a->dt, th, &it0, wt);
    if (!nt) return 0;
    int nu = dim_locate(&a->du, u, &iu0, wu);
    if (!nu) return 0;
    *v = u * tab_interp(a, it0, wt, nt, iu0, wu, nu);
    return 1;
}

/* Fill g from the direct sum on the current grid. */
static void tab_fill(alf_peer_opd *o, int axis)
{
    opd_axis *a = &o->ax[axis];
    long long total = (long long)a->dt.n * a->du.n;
    #pragma omp parallel for schedule(dynamic, 16)
    for (long long idx = 0; idx < total; idx++) {
        int iu = (int)(idx / a->dt.n), it = (int)(idx % a->dt.n);
        double u = dim_node(&a->du, iu), th = dim_node(&a->dt, it);
        a->g[idx] = axis_sum(a, o->lambda, o->inv_zs, th, u, NULL, NULL);
    }
}

/* Largest Catmull-Rom error along one table dimension (0: theta, 1: u),
 * relative to peak, measured against the direct sum in every interior cell
 * at a point where the leading h^3 term of the error peaks, t = 1/2 - 1/(2
 * sqrt 3) in even cells and 1/2 + 1/(2 sqrt 3) in odd ones (at the midpoint
 * that term vanishes and would flatter the table). Rows are the interior
 * nodes of the other dimension. */
static double tab_check(const alf_peer_opd *o, int axis, int dim, double peak)
{
    const opd_axis *a = &o->ax[axis];
    const tab_dim *along = dim ? &a->du : &a->dt, *other = dim ? &a->dt : &a->du;
    if (along->k == 0 || peak <= 0.0) return 0.0;
    int rows = other->k ? other->k + 1 : 1, r0 = other->k ? 1 : 0;
    long long total = (long long)rows * along->k;
    double *e = malloc((size_t)total * sizeof *e);
    if (!e) return INFINITY;
    const double tq[2] = {0.5 - 0.5 / sqrt(3.0), 0.5 + 0.5 / sqrt(3.0)};
    #pragma omp parallel for schedule(dynamic, 16)
    for (long long idx = 0; idx < total; idx++) {
        int cell = (int)(idx % along->k) + 1, side = cell % 2;
        int row = (int)(idx / along->k) + r0;
        double w[4], one = 1.0;
        cr_weights(tq[side], w);
        double v = dim_node(along, cell) + tq[side] * along->h;
        double th, u, interp;
        if (dim == 0) {
            th = v;
            u = dim_node(other, row);
            interp = tab_interp(a, cell - 1, w, 4, row, &one, 1);
        } else {
            th = dim_node(other, row);
            u = v;
            interp = tab_interp(a, row, &one, 1, cell - 1, w, 4);
        }
        double direct = axis_sum(a, o->lambda, o->inv_zs, th, u, NULL, NULL);
        e[idx] = u * fabs(interp - direct);
    }
    double m = 0.0;
    for (long long i = 0; i < total; i++) m = e[i] > m ? e[i] : m;
    free(e);
    return m / peak;
}

static double tab_peak(const opd_axis *a)
{
    double p = 0.0;
    int t0 = a->dt.k ? 1 : 0, t1 = a->dt.k ? a->dt.k + 1 : 0;
    int u0 = a->du.k ? 1 : 0, u1 = a->du.k ? a->du.k + 1 : 0;
    for (int iu = u0; iu <= u1; iu++)
        for (int it = t0; it <= t1; it++) {
            double v = dim_node(&a->du, iu) * a->g[(size_t)iu * a->dt.n + it];
            p = v > p ? v : p;
        }
    return p;
}

/* Intervals for a first guess: 8 a finest period, at least 2. */
static int initial_k(double range, double fmax)
{
    if (!(range > 0.0)) return 0;
    double k = ceil(8.0 * range * fmax);
    if (k < 2.0) k = 2.0;
    return k > 1e9 ? 1000000000 : (int)k;
}

/* Build the table of one axis over theta in [tlo, thi], u in [ulo, uhi].
 * Each dimension gets half the axis budget when both vary. The step is then
 * refined from the measured error, which scales as h^3. */
static alf_result tab_build(alf_peer_opd *o, int axis, double tlo, double thi, double ulo,
                            double uhi, double tol, long long max_nodes, alf_error *err)
{
    opd_axis *a = &o->ax[axis];
    const char *name = axis ? "y" : "x";
    double ft = (a->xmax - a->xmin) / o->lambda;
    double fu = (a->x2max - a->x2min) / (2.0 * o->lambda);
    int kt = initial_k(thi - tlo, ft), ku = initial_k(uhi - ulo, fu);
    double budget = 0.5 * tol;  /* per axis: I = Ix Iy errs by the sum */
    double bt = (kt && ku) ? 0.5 * budget : budget, bu = bt;
    double et = 0.0, eu = 0.0, peak = 0.0;
    int iter;
    for (iter = 0; iter < 12; iter++) {
        dim_set(&a->dt, tlo, thi, kt);
        dim_set(&a->du, ulo, uhi, ku);
        long long nodes = (long long)a->dt.n * a->du.n;
        if (nodes > max_nodes)
            return alf__fail(err, ALF_ERR_ALLOC,
                        "opd: tol = %g needs %lld table nodes on axis %s, more than max_nodes = %lld",
                        tol, nodes, name, max_nodes);
        free(a->g);
        a->g = malloc((size_t)nodes * sizeof *a->g);
        if (!a->g) return alf__fail(err, ALF_ERR_ALLOC, "opd: out of memory for %lld table nodes", nodes);
        tab_fill(o, axis);
        peak = tab_peak(a);
        et = tab_check(o, axis, 0, peak);
        eu = tab_check(o, axis, 1, peak);
        if (et <= bt && eu <= bu) break;
        /* Aim 20% under budget so the next pass usually succeeds. */
        if (et > bt) kt = (int)fmin(1e9, ceil(kt * 1.2 * cbrt(et / bt)) + 1);
        if (eu > bu) ku = (int)fmin(1e9, ceil(ku * 1.2 * cbrt(eu / bu)) + 1);
    }
    if (iter == 12)
        return alf__fail(err, ALF_ERR_PARAM, "opd: tol = %g not reached on axis %s (error %.3g)", tol,
                    name, et + eu);
    a->has_table = 1;
    alf_peer_table_info *in = &a->info;
    in->n_theta = a->dt.k + 1;
    in->n_u = a->du.k + 1;
    in->theta_lo = tlo;
    in->theta_step = a->dt.h;
    in->u_lo = ulo;
    in->u_step = a->du.h;
    in->peak = peak;
    in->err_est = et + eu;
    snprintf(in->reason, sizeof in->reason,
             "axis %s: %d x %d nodes over X/Z [%.4g, %.4g], 1/Z [%.4g, %.4g] 1/m; "
             "finest periods %.3g rad, %.3g 1/m; interpolation error %.2g of peak (budget %.2g), %d passes",
             name, in->n_theta, in->n_u, tlo, thi, ulo, uhi, ft > 0 ? 1.0 / ft : INFINITY,
             fu > 0 ? 1.0 / fu : INFINITY, in->err_est, budget, iter + 1);
    return ALF_OK;
}

static alf_result axis_init(opd_axis *a, const alf_peer_samples *s)
{
    if (!s) {
        a->open = 1;
        return ALF_OK;
    }
    a->n = s->n;
    size_t sz = (size_t)(s->n > 0 ? s->n : 1) * sizeof(double);
    a->x = malloc(sz);
    a->x2 = malloc(sz);
    a->cre = malloc(sz);
    a->cim = malloc(sz);
    if (!a->x || !a->x2 || !a->cre || !a->cim) return ALF_ERR_ALLOC;
    a->xmin = a->x2min = INFINITY;
    a->xmax = a->x2max = -INFINITY;
    for (int j = 0; j < s->n; j++) {
        const alf_peer_sample *q = &s->s[j];
        a->x[j] = q->x;
        a->x2[j] = q->x * q->x;
        a->cre[j] = q->re * q->w;
        a->cim[j] = q->im * q->w;
        a->xmin = fmin(a->xmin, q->x);
        a->xmax = fmax(a->xmax, q->x);
        a->x2min = fmin(a->x2min, a->x2[j]);
        a->x2max = fmax(a->x2max, a->x2[j]);
    }
    if (s->n == 0) a->xmin = a->xmax = a->x2min = a->x2max = 0.0;
    return ALF_OK;
}

static void axis_free(opd_axis *a)
{
    free(a->x);
    free(a->x2);
    free(a->cre);
    free(a->cim);
    free(a->g);
}

void alf_peer_opd_destroy(alf_peer_opd *o)
{
    if (!o) return;
    axis_free(&o->ax[0]);
    axis_free(&o->ax[1]);
    free(o);
}

alf_result alf_peer_opd_create(const alf_peer_opd_desc *desc, alf_peer_opd **out, alf_error *err)
{
    if (!out) return alf__fail(err, ALF_ERR_PARAM, "opd: out = NULL must point to a result");
    *out = NULL;
    if (!desc) return alf__fail(err, ALF_ERR_PARAM, "opd: desc = NULL must point to an opd desc");
    const alf_peer_light *L = &desc->light;
    if (!alf__finite_pos(L->lambda))
        return alf__fail(err, ALF_ERR_PARAM, "opd: light.lambda = %g m must be > 0", L->lambda);
    if (L->kind == ALF_SOURCE_PLANE) {
        if (!isfinite(L->theta0) || !isfinite(L->phi0))
            return alf__fail(err, ALF_ERR_PARAM, "opd: light tilt (theta0 %g, phi0 %g) rad must be finite",
                        L->theta0, L->phi0);
    } else if (L->kind == ALF_SOURCE_POINT) {
        if (!alf__finite_pos(L->zs))
            return alf__fail(err, ALF_ERR_PARAM, "opd: light.zs = %g m must be > 0 (source before the occluder)",
                        L->zs);
        if (!isfinite(L->xs) || !isfinite(L->ys))
            return alf__fail(err, ALF_ERR_PARAM, "opd: light (xs %g, ys %g) m must be finite", L->xs,
                        L->ys);
    } else {
        return alf__fail(err, ALF_ERR_PARAM, "opd: light.kind = %d must be ALF_SOURCE_PLANE or ALF_SOURCE_POINT",
                    (int)L->kind);
    }
    if (desc->method < ALF_METHOD_AUTO || desc->method > ALF_METHOD_TABLE)
        return alf__fail(err, ALF_ERR_PARAM, "opd: method = %d must be AUTO, BRUTE, SEPARABLE or TABLE",
                    (int)desc->method);
    alf_method method = desc->method == ALF_METHOD_AUTO ? ALF_METHOD_TABLE : desc->method;
    double tol = desc->tol == 0.0 ? 1e-4 : desc->tol;
    long long max_nodes = desc->max_nodes == 0 ? (1LL << 22) : desc->max_nodes;
    const alf_box *bx = &desc->receivers;
    if (method == ALF_METHOD_TABLE) {
        if (!(tol > 0.0 && tol < 1.0))
            return alf__fail(err, ALF_ERR_PARAM, "opd: tol = %g must be in (0, 1)", desc->tol);
        if (desc->max_nodes < 0)
            return alf__fail(err, ALF_ERR_PARAM, "opd: max_nodes = %d must be >= 0", desc->max_nodes);
        for (int i = 0; i < 3; i++) {
            if (!isfinite(bx->lo[i]) || !isfinite(bx->hi[i]) || !(bx->lo[i] <= bx->hi[i]))
                return alf__fail(err, ALF_ERR_PARAM,
                            "opd: receivers [%g, %g] m along axis %d must be finite with lo <= hi",
                            bx->lo[i], bx->hi[i], i);
        }
        if (!(bx->lo[2] > 0.0))
            return alf__fail(err, ALF_ERR_GEOMETRY,
                        "opd: receivers.lo[2] = %g m must be > 0 (receivers behind the occluder)",
                        bx->lo[2]);
    }

    alf_peer_opd *o = calloc(1, sizeof *o);
    if (!o) return alf__fail(err, ALF_ERR_ALLOC, "opd: out of memory");
    o->method = method;
    o->kind = L->kind;
    o->lambda = L->lambda;
    o->zs = L->kind == ALF_SOURCE_POINT ? L->zs : 0.0;
    o->inv_zs = L->kind == ALF_SOURCE_POINT ? 1.0 / L->zs : 0.0;
    const alf_peer_samples *smp[2] = {desc->x, desc->y};
    for (int k = 0; k < 2; k++) {
        opd_axis *a = &o->ax[k];
        if (axis_init(a, smp[k]) != ALF_OK) {
            alf_peer_opd_destroy(o);
            return alf__fail(err, ALF_ERR_ALLOC, "opd: out of memory for the samples");
        }
        if (L->kind == ALF_SOURCE_POINT) {
            a->pos_src = k ? L->ys : L->xs;
            a->s = a->pos_src / L->zs;
        } else {
            a->pos_src = k ? L->phi0 : L->theta0;
            a->s = -a->pos_src;
        }
    }
    if (method == ALF_METHOD_TABLE) {
        double zl = bx->lo[2], zh = bx->hi[2];
        for (int k = 0; k < 2; k++) {
            if (o->ax[k].open) continue;
            double xl = bx->lo[k], xh = bx->hi[k];
            /* X/Z over the box is extreme at its corners. */
            double tlo = fmin(xl / zl, xl / zh), thi = fmax(xh / zl, xh / zh);
            alf_result r = tab_build(o, k, tlo, thi, 1.0 / zh, 1.0 / zl, tol, max_nodes, err);
            if (r != ALF_OK) {
                alf_peer_opd_destroy(o);
                return r;
            }
        }
    }
    *out = o;
    return alf__ok(err);
}

double alf_peer_opd_axis(const alf_peer_opd *o, int axis, double X, double Z)
{
    if (!o || (axis != 0 && axis != 1) || !(Z > 0.0) || !isfinite(X) || !isfinite(Z)) return 0.0;
    return axis_direct(o, axis, X / Z, 1.0 / Z);
}

double alf_peer_opd_axis_table(const alf_peer_opd *o, int axis, double X, double Z)
{
    if (!o || (axis != 0 && axis != 1) || !(Z > 0.0) || !isfinite(X) || !isfinite(Z)) return 0.0;
    const opd_axis *a = &o->ax[axis];
    double th = X / Z, u = 1.0 / Z;
    double v;
    if (a->has_table && axis_table(a, th, u, &v)) return v;
    return axis_direct(o, axis, th, u);
}

static double brute(const alf_peer_opd *o, double X, double Y, double Z)
{
    const opd_axis *ax = &o->ax[0], *ay = &o->ax[1];
    double u = 1.0 / Z;
    if (ax->open || ay->open)  /* nothing to pair: an open axis is its analytic factor */
        return axis_direct(o, 0, X * u, u) * axis_direct(o, 1, Y * u, u);
    double A = M_PI * (o->inv_zs + u) / o->lambda;
    double Bx = 2.0 * M_PI * (X * u + ax->s) / o->lambda;
    double By = 2.0 * M_PI * (Y * u + ay->s) / o->lambda;
    double re = 0.0, im = 0.0;
    for (int i = 0; i < ax->n; i++) {
        double px = A * ax->x2[i] - Bx * ax->x[i];
        for (int j = 0; j < ay->n; j++) {
            /* The 2D path difference of pair (i, j), one exponential each. */
            double ph = px + (A * ay->x2[j] - By * ay->x[j]);
            double cr = ax->cre[i] * ay->cre[j] - ax->cim[i] * ay->cim[j];
            double ci = ax->cre[i] * ay->cim[j] + ax->cim[i] * ay->cre[j];
            double c = cos(ph), s = sin(ph);
            re += cr * c - ci * s;
            im += cr * s + ci * c;
        }
    }
    double f = u / o->lambda;
    return f * f * (re * re + im * im);
}

double alf_peer_opd_irradiance(const alf_peer_opd *o, double X, double Y, double Z)
{
    if (!o || !(Z > 0.0) || !isfinite(X) || !isfinite(Y) || !isfinite(Z)) return 0.0;
    switch (o->method) {
    case ALF_METHOD_BRUTE:
        return brute(o, X, Y, Z);
    case ALF_METHOD_TABLE:
        return alf_peer_opd_axis_table(o, 0, X, Z) * alf_peer_opd_axis_table(o, 1, Y, Z);
    default:
        return alf_peer_opd_axis(o, 0, X, Z) * alf_peer_opd_axis(o, 1, Y, Z);
    }
}

alf_result alf_peer_opd_eval(const alf_peer_opd *o, double X, double Y, double Z, double *out,
                             alf_error *err)
{
    if (!o || !out) return alf__fail(err, ALF_ERR_PARAM, "opd: o and out must not be NULL");
    if (!isfinite(X) || !isfinite(Y) || !isfinite(Z))
        return alf__fail(err, ALF_ERR_PARAM, "opd: receiver (%g, %g, %g) m must be finite", X, Y, Z);
    if (!(Z > 0.0))
        return alf__fail(err, ALF_ERR_GEOMETRY, "opd: Z = %g m must be > 0 (receiver behind the occluder)",
                    Z);
    *out = alf_peer_opd_irradiance(o, X, Y, Z);
    return alf__ok(err);
}

void alf_peer_opd_field(const alf_peer_opd *o, int axis, double X, double Z, double dest[2])
{
    if (!dest) return;
    dest[0] = dest[1] = 0.0;
    if (!o || (axis != 0 && axis != 1) || !(Z > 0.0) || !isfinite(X) || !isfinite(Z)) return;
    const opd_axis *a = &o->ax[axis];
    double lam = o->lambda;
    double complex U;
    if (a->open) {
        /* Unobstructed paraxial fields (complete the square in the sum). */
        if (o->kind == ALF_SOURCE_POINT) {
            double d = X - a->pos_src;
            U = sqrt(o->zs / (o->zs + Z)) * cexp(I * M_PI * d * d / (lam * (o->zs + Z)));
        } else {
            double t0 = a->pos_src;
            U = cexp(I * M_PI * (2.0 * X * t0 - t0 * t0 * Z) / lam);
        }
    } else {
        double re, im;
        axis_sum(a, lam, o->inv_zs, X / Z, 1.0 / Z, &re, &im);
        double ph = M_PI * X * X / (lam * Z) - M_PI / 4.0;
        if (o->kind == ALF_SOURCE_POINT) ph += M_PI * a->pos_src * a->pos_src / (lam * o->zs);
        U = (re + I * im) * cexp(I * ph) / sqrt(lam * Z);
    }
    dest[0] = creal(U);
    dest[1] = cimag(U);
}

alf_result alf_peer_opd_get_table_info(const alf_peer_opd *o, int axis, alf_peer_table_info *info)
{
    if (!o || !info || (axis != 0 && axis != 1)) return ALF_ERR_PARAM;
    if (o->method != ALF_METHOD_TABLE) return ALF_ERR_UNSUPPORTED;
    if (o->ax[axis].open) {
        memset(info, 0, sizeof *info);
        snprintf(info->reason, sizeof info->reason, "axis %s: open, analytic factor",
                 axis ? "y" : "x");
        return ALF_OK;
    }
    *info = o->ax[axis].info;
    return ALF_OK;
}
