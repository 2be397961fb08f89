/* transformer.c - light field transformers T(x, theta): the corrected Table 1
 * of physics.md in closed form, and the exact Wigner distribution of a sampled
 * (step-function) transmittance tabulated with FFTW. */
#include "internal.h"
/* complex.h first: fftw_complex is then C99's double complex. */
#include <complex.h>
#include <fftw3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Cap on a sampled transformer's table (doubles), about 512 MiB. */
#define ALF_TABLE_MAX_ENTRIES (64L * 1024 * 1024)

struct alf_transformer {
    alf_tx_kind kind;
    double lambda;
    double center;
    /* SLITS and BIN_GRATING: n slits of width a, centres c0 + k s. */
    int nslit;
    double a, c0, s;
    /* SIN_GRATING: tile width a, pitch p, modulation m. LENS: aperture a, focal f. */
    double p, m, f;
    int niv, npt;
    alf_interval *iv;
    alf_point_term pt[3];
    /* SAMPLED: T at cell centres x0 + (i + 1/2) dx, theta_lo + j dth. */
    double *tab;
    alf_table_info info;
    double span;
};

/* Accessors tolerate NULL (alf.h): an absent transformer is open space. */
alf_tx_kind alf_transformer_kind(const alf_transformer *t) { return t ? t->kind : ALF_TX_OPEN; }

int alf_transformer_support(const alf_transformer *t, const alf_interval **iv)
{
    if (iv) *iv = t ? t->iv : NULL;
    return t ? t->niv : 0;
}

int alf_transformer_points(const alf_transformer *t, const alf_point_term **pt)
{
    if (pt) *pt = t ? t->pt : NULL;
    return t ? t->npt : 0;
}

double alf_transformer_span(const alf_transformer *t) { return t ? t->span : 0.0; }

double alf_transformer_feature(const alf_transformer *t)
{
    if (!t) return 0.0;
    switch (t->kind) {
    case ALF_TX_SLITS:
    case ALF_TX_BIN_GRATING:
    case ALF_TX_LENS: return t->a;
    case ALF_TX_SIN_GRATING: return 0.5 * t->p;
    case ALF_TX_SAMPLED: return t->info.dx;
    case ALF_TX_OPEN:
    case ALF_TX_PINHOLES: return 0.0;
    }
    return 0.0;
}

alf_result alf_transformer_get_table_info(const alf_transformer *t, alf_table_info *info)
{
    if (!t || !info || t->kind != ALF_TX_SAMPLED) return ALF_ERR_PARAM;
    *info = t->info;
    return ALF_OK;
}

void alf_transformer_destroy(alf_transformer *t)
{
    if (!t) return;
    free(t->iv);
    free(t->tab);
    free(t);
}

double alf__transformer_bytes(const alf_transformer *t)
{
    if (!t) return 0.0;
    /* slit_support allocates a slot for every term before merging */
    double niv = t->kind == ALF_TX_SLITS || t->kind == ALF_TX_BIN_GRATING ? 2.0 * t->nslit - 1.0 : 1.0;
    double b = alf__alloc(sizeof *t);
    if (t->iv) b += alf__alloc(niv * sizeof *t->iv);
    if (t->tab) b += alf__alloc((double)t->info.nx * t->info.ntheta * sizeof *t->tab);
    return b;
}

/* Sorted, merged intervals [c - w/2, c + w/2] for the slits' own terms and
 * their midpoint cross terms (centres c0 + k s / 2, k = 0 .. 2n - 2). */
static alf_result slit_support(alf_transformer *t)
{
    int nk = 2 * t->nslit - 1;
    t->iv = malloc(sizeof *t->iv * (size_t)nk);
    if (!t->iv) return ALF_ERR_ALLOC;
    t->niv = 0;
    for (int k = 0; k < nk; k++) {
        double c = t->c0 + 0.5 * k * t->s;
        double lo = c - 0.5 * t->a, hi = c + 0.5 * t->a;
        if (t->niv && lo <= t->iv[t->niv - 1].hi) {
            t->iv[t->niv - 1].hi = hi;
        } else {
            t->iv[t->niv].lo = lo;
            t->iv[t->niv].hi = hi;
            t->niv++;
        }
    }
    return ALF_OK;
}

static alf_result one_interval(alf_transformer *t, double lo, double hi)
{
    t->iv = malloc(sizeof *t->iv);
    if (!t->iv) return ALF_ERR_ALLOC;
    t->iv[0].lo = lo;
    t->iv[0].hi = hi;
    t->niv = 1;
    return ALF_OK;
}

/* Row of the table, theta interpolated by Catmull-Rom. */
static double table_row(const alf_transformer *t, int i, double theta)
{
    const alf_table_info *in = &t->info;
    if (i < 0 || i >= in->nx) return 0.0;
    double u = (theta - in->theta_lo) / in->theta_step;
    /* The range test in double, before the conversion: an angle far outside
     * the table (or a step that underflows) gave u = -inf, and converting it
     * to int was undefined (fuzz_gather, UBSan). Same rows as j in
     * [1, ntheta - 3]; NaN is out. */
    if (!(u >= 1.0 && u < in->ntheta - 2.0)) return 0.0;
    int j = (int)floor(u);
    double w[4];
    alf__cr_weights(u - j, w);
    const double *r = t->tab + (size_t)i * (size_t)in->ntheta + (size_t)(j - 1);
    return w[0] * r[0] + w[1] * r[1] + w[2] * r[2] + w[3] * r[3];
}

static double eval_sampled(const alf_transformer *t, double x, double theta)
{
    double u = (x - t->info.x0) / t->info.dx;
    /* below -2 or from nx + 1 on, all four rows are outside the table (as
     * in table_row, tested before converting to int) */
    if (!(u >= -2.0 && u < t->info.nx + 1.0)) return 0.0;
    int i = (int)floor(u);
    double w[4];
    alf__cr_weights(u - i, w);
    return w[0] * table_row(t, i - 1, theta) + w[1] * table_row(t, i, theta) +
           w[2] * table_row(t, i + 1, theta) + w[3] * table_row(t, i + 2, theta);
}

/* N slits: the slits' own rect terms and, at each pair's midpoint, the
 * interference term 2 T_rect cos(2 pi d theta / lambda). Only midpoints
 * within a/2 of x contribute, so a call costs O(n), not O(n^2). */
static double eval_slits(const alf_transformer *t, double x, double theta)
{
    double h = 0.5 * t->s, sum = 0.0;
    int nk = 2 * t->nslit - 1;
    int klo = 0, khi = nk - 1;
    if (t->nslit > 1) {
        /* clamped in double, then converted: a NaN or huge x (fuzz_gather,
         * UBSan) was converted to int first. The same range as before for
         * every x: klo 0 where it was below, khi nk - 1 above, and an empty
         * one (klo nk, khi -1) where the slits are all out of reach. */
        double lo = ceil((x - 0.5 * t->a - t->c0) / h), hi = floor((x + 0.5 * t->a - t->c0) / h);
        klo = lo > 0 ? (lo < nk ? (int)lo : nk) : 0;
        khi = hi < nk - 1 ? (hi > -1 ? (int)hi : -1) : nk - 1;
    }
    for (int k = klo; k <= khi; k++) {
        double tr = alf__t_rect(x - (t->c0 + k * h), theta, t->a, t->lambda);
        if (tr == 0.0) continue;
        int nlo = k - (t->nslit - 1) > 0 ? k - (t->nslit - 1) : 0;
        double w = 0.0;
        for (int n = nlo; 2 * n <= k; n++) {
            int mm = k - n;
            if (mm == n) w += 1.0;
            else w += 2.0 * cos(2.0 * M_PI * (mm - n) * t->s * theta / t->lambda);
        }
        sum += w * tr;
    }
    return sum;
}

/* Finite sinusoidal grating: sum over Fourier pairs (q1, q2) of
 * c1 c2 cos(2 pi (q1 - q2) x / p) T_rect,W(x, theta - lambda (q1 + q2) / 2p). */
static double eval_sin_grating(const alf_transformer *t, double x, double theta)
{
    double c[3] = {0.25 * t->m, 0.5, 0.25 * t->m}, sum = 0.0;
    for (int q1 = -1; q1 <= 1; q1++)
        for (int q2 = -1; q2 <= 1; q2++) {
            double tr = alf__t_rect(x, theta - t->lambda * (q1 + q2) / (2.0 * t->p), t->a, t->lambda);
            if (tr != 0.0) sum += c[q1 + 1] * c[q2 + 1] * cos(2.0 * M_PI * (q1 - q2) * x / t->p) * tr;
        }
    return sum;
}

double alf_transformer_eval(const alf_transformer *t, double x, double theta)
{
    if (!t) return 0.0;
    switch (t->kind) {
    case ALF_TX_SLITS:
    case ALF_TX_BIN_GRATING: return eval_slits(t, x, theta);
    case ALF_TX_SIN_GRATING: return eval_sin_grating(t, x - t->center, theta);
    case ALF_TX_LENS: {
        double xl = x - t->center;
        return alf__t_rect(xl, theta + xl / t->f, t->a, t->lambda);
    }
    case ALF_TX_SAMPLED: return eval_sampled(t, x, theta);
    case ALF_TX_OPEN:
    case ALF_TX_PINHOLES: return 0.0;
    }
    return 0.0;
}

/* |sum_{k < n} exp(-i 2 pi k v)|^2 = (sin(n pi v)/sin(pi v))^2: periodic in v
 * with period 1, so reduced to r = v - round(v) in [-1/2, 1/2], where it is
 * n sinc(n r)/sinc(r) with sinc(r) >= 2/pi: no pole at the principal maxima. */
static double array_factor2(int n, double v)
{
    if (n <= 1) return 1.0;
    double r = v - round(v), q = n * alf__sinc(n * r) / alf__sinc(r);
    return q * q;
}

int alf__transformer_has_marginal(const alf_transformer *t)
{
    return t->kind == ALF_TX_SLITS || t->kind == ALF_TX_BIN_GRATING || t->kind == ALF_TX_SIN_GRATING;
}

double alf__transformer_marginal(const alf_transformer *t, double theta)
{
    double f = theta / t->lambda;
    switch (t->kind) {
    case ALF_TX_SLITS:
    case ALF_TX_BIN_GRATING: {
        double e = t->a * alf__sinc(t->a * f);
        return e * e * array_factor2(t->nslit, t->s * f);
    }
    case ALF_TX_SIN_GRATING: {
        double q = 1.0 / t->p;
        double u = 0.5 * alf__sinc(t->a * f) + 0.25 * t->m * (alf__sinc(t->a * (f - q)) + alf__sinc(t->a * (f + q)));
        return t->a * t->a * u * u;
    }
    default: return NAN;
    }
}

/* Local frequency of T(x, theta(x)) along x. A rect term's phase is
 * 2 pi L theta / lambda with L = a - 2|x|: its x-derivative is bounded by
 * (2 |theta| + a |slope|) / lambda; a cross term adds d |slope| / lambda for
 * its cos(2 pi d theta / lambda), a grating its x-periodic factor. */
double alf_transformer_local_freq(const alf_transformer *t, double theta_max, double slope)
{
    if (!t) return 0.0;
    double l = t->lambda, s = fabs(slope);
    switch (t->kind) {
    case ALF_TX_SLITS:
    case ALF_TX_BIN_GRATING:
        return (2.0 * theta_max + (t->a + (t->nslit - 1) * t->s) * s) / l;
    case ALF_TX_SIN_GRATING:
        return (2.0 * (theta_max + l / t->p) + t->a * s) / l + 2.0 / t->p;
    case ALF_TX_LENS: {
        double th = theta_max + 0.5 * t->a / t->f;
        return (2.0 * th + t->a * fabs(s - 1.0 / t->f)) / l;
    }
    case ALF_TX_SAMPLED: {
        /* A mask's own detail bounds it: the table cannot hold more than its
         * cells resolve, a cell's step is what a sample must see. */
        double th = fabs(t->info.theta_lo) > theta_max ? fabs(t->info.theta_lo) : theta_max;
        return (2.0 * th + t->span * s) / l + 1.0 / t->info.dx;
    }
    case ALF_TX_OPEN:
    case ALF_TX_PINHOLES: return 0.0;
    }
    return 0.0;
}

static alf_result check_desc(const alf_tx_desc *d, double lambda, alf_error *err)
{
    alf_result r;
    if ((r = alf__length(err, "wavelength", lambda))) return r;
    if ((r = alf__coord(err, "center", d->center))) return r;
    switch (d->kind) {
    case ALF_TX_OPEN: return ALF_OK;
    case ALF_TX_SLITS:
        if ((r = alf__length(err, "slit width", d->width))) return r;
        if (d->count < 0 || d->count > 100000)
            return alf__fail(err, ALF_ERR_PARAM, "slit count = %d must be in [1, 100000]", d->count);
        if (d->count > 1) {
            if ((r = alf__length(err, "slit separation", d->separation))) return r;
            if (d->separation < d->width)
                return alf__fail(err, ALF_ERR_PARAM, "slit separation = %g m is less than the slit width %g m (slits overlap)",
                                 d->separation, d->width);
            /* the outermost edges, in the domain as every length is */
            double span = (d->count - 1) * d->separation + d->width;
            if (!(span <= ALF_LENGTH_MAX))
                return alf__fail(err, ALF_ERR_PARAM, "%d slits %g m apart span %g m, over %g m", d->count, d->separation,
                                 span, ALF_LENGTH_MAX);
        }
        return ALF_OK;
    case ALF_TX_PINHOLES:
        return alf__length(err, "pinhole separation", d->separation);
    case ALF_TX_SIN_GRATING:
        if ((r = alf__length(err, "grating width", d->width))) return r;
        if ((r = alf__length(err, "grating pitch", d->pitch))) return r;
        if (!isfinite(d->modulation) || d->modulation < 0.0 || d->modulation > 1.0)
            return alf__fail(err, ALF_ERR_PARAM, "grating modulation = %g must be in [0, 1]", d->modulation);
        return ALF_OK;
    case ALF_TX_BIN_GRATING:
        if ((r = alf__length(err, "grating width", d->width))) return r;
        if ((r = alf__length(err, "grating pitch", d->pitch))) return r;
        if (!isfinite(d->duty) || d->duty <= 0.0 || d->duty > 1.0)
            return alf__fail(err, ALF_ERR_PARAM, "grating duty cycle = %g must be in (0, 1]", d->duty);
        if (d->width < d->pitch)
            return alf__fail(err, ALF_ERR_PARAM, "grating width = %g m is less than one pitch %g m", d->width, d->pitch);
        if (d->width / d->pitch > 100000)
            return alf__fail(err, ALF_ERR_PARAM, "grating width / pitch = %g exceeds 100000 slits", d->width / d->pitch);
        return ALF_OK;
    case ALF_TX_LENS:
        if ((r = alf__length(err, "lens aperture width", d->width))) return r;
        return alf__length(err, "lens focal length", d->focal);
    case ALF_TX_SAMPLED:
        return alf__fail(err, ALF_ERR_PARAM, "transformer kind SAMPLED is made by alf_transformer_create_sampled");
    }
    return alf__fail(err, ALF_ERR_PARAM, "transformer kind = %d is unknown", (int)d->kind);
}

alf_result alf_transformer_create(const alf_tx_desc *d, double lambda, alf_transformer **out, alf_error *err)
{
    if (!out) return alf__fail(err, ALF_ERR_PARAM, "transformer: out (alf_transformer **) is NULL");
    *out = NULL;
    if (!d) return alf__fail(err, ALF_ERR_PARAM, "transformer: desc is NULL");
    alf_result r = check_desc(d, lambda, err);
    if (r) return r;
    alf_transformer *t = calloc(1, sizeof *t);
    if (!t) return alf__fail(err, ALF_ERR_ALLOC, "transformer: out of memory");
    t->kind = d->kind;
    t->lambda = lambda;
    t->center = d->center;
    switch (d->kind) {
    case ALF_TX_OPEN: break;
    case ALF_TX_SLITS:
        t->nslit = d->count > 1 ? d->count : 1;
        t->a = d->width;
        t->s = t->nslit > 1 ? d->separation : 0.0;
        t->c0 = d->center - 0.5 * (t->nslit - 1) * t->s;
        t->span = (t->nslit - 1) * t->s + t->a;
        r = slit_support(t);
        break;
    case ALF_TX_BIN_GRATING: {
        double duty = d->duty;
        t->nslit = (int)floor(d->width / d->pitch + 1e-9);
        t->a = duty * d->pitch;
        t->s = d->pitch;
        t->c0 = d->center - 0.5 * (t->nslit - 1) * t->s;
        t->span = (t->nslit - 1) * t->s + t->a;
        r = slit_support(t);
        break;
    }
    case ALF_TX_PINHOLES: {
        double h = 0.5 * d->separation;
        t->pt[0] = (alf_point_term){d->center - h, 1.0, 0.0};
        t->pt[1] = (alf_point_term){d->center, 2.0, d->separation / lambda};
        t->pt[2] = (alf_point_term){d->center + h, 1.0, 0.0};
        t->npt = 3;
        t->span = d->separation;
        break;
    }
    case ALF_TX_SIN_GRATING:
        t->a = d->width;
        t->p = d->pitch;
        t->m = d->modulation;
        t->span = d->width;
        r = one_interval(t, d->center - 0.5 * d->width, d->center + 0.5 * d->width);
        break;
    case ALF_TX_LENS:
        t->a = d->width;
        t->f = d->focal;
        t->span = d->width;
        r = one_interval(t, d->center - 0.5 * d->width, d->center + 0.5 * d->width);
        break;
    case ALF_TX_SAMPLED: break;
    }
    if (r) {
        alf_transformer_destroy(t);
        return alf__fail(err, r, "transformer: out of memory");
    }
    /* A centre so far out that an opening's edges (or the pinholes) round
     * to one number (1e308 m: fuzz_gather) left an opening of no width and
     * NaN irradiance. */
    int collapsed = t->npt == 3 && !(t->pt[2].x > t->pt[0].x);
    for (int i = 0; i < t->niv; i++) collapsed |= !(t->iv[i].hi > t->iv[i].lo);
    if (collapsed) {
        alf_transformer_destroy(t);
        return alf__fail(err, ALF_ERR_PARAM,
                         "the pattern's openings (width or separation %g m) round to none at center = %g m",
                         d->kind == ALF_TX_PINHOLES ? d->separation : d->width, d->center);
    }
    *out = t;
    return ALF_OK;
}

/* The table's rows: row i is T(x_i, theta_j) for j < nth at theta_j =
 * (jlo + j) dth, by one FFT of g over k (buf: nfft complex, scratch). The
 * FFT is planned and destroyed here: FFTW's planner, not thread-safe.
 * Returns 1 when out of memory (tab then unfilled), else 0. */
static int wigner_rows(const double complex *tc, int n, double dx, double lambda, long nfft, long jlo, long nth,
                           double dth, fftw_complex *buf, double *tab)
{
    /* The sinc factor is the transform of one cell of g; it is the same for
     * every row. */
    double *cellf = malloc(sizeof *cellf * (size_t)nth);
    if (!cellf) return 1;
    fftw_plan plan = fftw_plan_dft_1d((int)nfft, buf, buf, FFTW_FORWARD, FFTW_ESTIMATE);
    for (long j = 0; j < nth; j++) cellf[j] = 2.0 * dx * alf__sinc(2.0 * dx * (jlo + j) * dth / lambda);
    for (int i = 0; i < n; i++) {
        for (long k = 0; k < nfft; k++) buf[k] = 0.0;
        int kmax = i < n - 1 - i ? i : n - 1 - i;
        for (int k = -kmax; k <= kmax; k++) {
            double complex g = tc[i + k] * conj(tc[i - k]);
            long idx = k >= 0 ? k : nfft + k;
            buf[idx] = g;
        }
        fftw_execute(plan);
        double *row = tab + (size_t)i * (size_t)nth;
        for (long j = 0; j < nth; j++) {
            long jj = ((jlo + j) % nfft + nfft) % nfft;
            row[j] = cellf[j] * creal(buf[jj]);
        }
    }
    fftw_destroy_plan(plan);
    free(cellf);
    return 0;
}

/* Exact Wigner distribution of the step function t, at cell centres x_i:
 * g(s) = t(x_i + s/2) t*(x_i - s/2) is constant on s in ((2k-1) dx, (2k+1) dx)
 * with value t[i+k] t*[i-k], so
 *   T(x_i, theta) = 2 dx sinc(2 dx theta / lambda) P_i(theta),
 *   P_i(theta) = sum_k t[i+k] t*[i-k] exp(-i 4 pi k dx theta / lambda),
 * and P_i is one FFT per row on the grid theta_j = j lambda / (2 dx N),
 * periodic in theta with period lambda / (2 dx). */
alf_result alf_transformer_create_sampled(const alf_sampled_desc *d, double lambda, alf_transformer **out,
                                          alf_error *err)
{
    alf_result r;
    if (!out) return alf__fail(err, ALF_ERR_PARAM, "sampled transformer: out (alf_transformer **) is NULL");
    *out = NULL;
    if (!d) return alf__fail(err, ALF_ERR_PARAM, "sampled transformer: desc is NULL");
    if ((r = alf__length(err, "wavelength", lambda))) return r;
    if (!d->t) return alf__fail(err, ALF_ERR_PARAM, "sampled transmittance: samples pointer is NULL");
    if (d->n < 2 || d->n > 1000000)
        return alf__fail(err, ALF_ERR_PARAM, "sampled transmittance: sample count n = %d must be in [2, 1000000]", d->n);
    if ((r = alf__length(err, "sample spacing dx", d->dx))) return r;
    if ((r = alf__coord(err, "first sample x0", d->x0))) return r;
    if ((r = alf__coord(err, "sampled transmittance: its end x0 + n dx", d->x0 + d->n * d->dx))) return r;
    if ((r = alf__finite(err, "theta_lo", d->theta_lo))) return r;
    if ((r = alf__finite(err, "theta_hi", d->theta_hi))) return r;
    if (!(d->theta_hi > d->theta_lo))
        return alf__fail(err, ALF_ERR_PARAM, "theta range [%g, %g] is empty", d->theta_lo, d->theta_hi);
    if (!isfinite(d->margin) || d->margin < 0.0)
        return alf__fail(err, ALF_ERR_PARAM, "table margin = %g must be >= 0", d->margin);
    for (int i = 0; i < 2 * d->n; i++)
        if (!isfinite(d->t[i]))
            return alf__fail(err, ALF_ERR_PARAM, "sampled transmittance: sample %d is not finite", i / 2);
    /* The table holds products of samples summed over the FFT: samples of
     * 1e300 filled it with inf and NaN (fuzz_gather). A transmittance is at
     * most 1 in magnitude; 1e100 leaves any caller's scale room. */
    for (int i = 0; i < 2 * d->n; i++)
        if (!(fabs(d->t[i]) <= 1e100))
            return alf__fail(err, ALF_ERR_PARAM, "sampled transmittance: sample %d = %g is beyond 1e100 in magnitude",
                             i / 2, d->t[i]);

    int n = d->n;
    double margin = d->margin > 0.0 ? d->margin : 8.0;
    /* theta step resolves the narrowest lobe lambda / (2 W), W = n dx. */
    /* a margin of 1e300 made (long)(margin n) undefined and this loop endless
     * (fuzzing, issue 13): the FFT is at least margin n long, so refuse it
     * where that alone passes the table's limit */
    if (!(margin * n <= (double)ALF_TABLE_MAX_ENTRIES))
        return alf__fail(err, ALF_ERR_ALLOC, "sampled transformer: table margin %g x %d samples exceeds %ld", margin, n,
                         ALF_TABLE_MAX_ENTRIES);
    long nfft = 1;
    while (nfft < (long)ceil(margin * n) || nfft < 2L * n + 1) nfft *= 2;
    double dth = lambda / (2.0 * d->dx * (double)nfft);
    /* Two extra nodes each side feed the cubic interpolation at the ends. */
    /* In double until the size is known to fit: theta / dth passes the range
     * of long for a wide cell (dx 1e300: fuzzing, issue 13), and converting
     * it was undefined. */
    double jlo_d = floor(d->theta_lo / dth) - 2, jhi_d = ceil(d->theta_hi / dth) + 2;
    if (!((jhi_d - jlo_d + 1) * n <= (double)ALF_TABLE_MAX_ENTRIES))
        return alf__fail(err, ALF_ERR_ALLOC,
                         "sampled transformer: table of %d x %.0f entries exceeds %ld (narrow the theta range [%g, %g])",
                         n, jhi_d - jlo_d + 1, ALF_TABLE_MAX_ENTRIES, d->theta_lo, d->theta_hi);
    long jlo = (long)jlo_d, jhi = (long)jhi_d;
    long nth = jhi - jlo + 1;

    alf_transformer *t = calloc(1, sizeof *t);
    double *tab = malloc(sizeof *tab * (size_t)n * (size_t)nth);
    fftw_complex *buf = fftw_alloc_complex((size_t)nfft);
    if (!t || !tab || !buf) {
        free(t);
        free(tab);
        fftw_free(buf);
        return alf__fail(err, ALF_ERR_ALLOC, "sampled transformer: out of memory");
    }
    const double complex *tc = (const double complex *)(const void *)d->t;
    int oom = wigner_rows(tc, n, d->dx, lambda, nfft, jlo, nth, dth, buf, tab);
    fftw_free(buf);
    if (oom) {
        free(tab);
        free(t);
        return alf__fail(err, ALF_ERR_ALLOC, "sampled transformer: out of memory");
    }

    t->kind = ALF_TX_SAMPLED;
    t->lambda = lambda;
    t->tab = tab;
    t->info.nx = n;
    t->info.ntheta = (int)nth;
    t->info.x0 = d->x0 + 0.5 * d->dx;
    t->info.dx = d->dx;
    t->info.theta_lo = jlo * dth;
    t->info.theta_step = dth;
    snprintf(t->info.reason, sizeof t->info.reason,
             "theta [%.4g, %.4g] rad from the receivers, step %.3g rad = lambda/(2W)/%.0f (W = %.4g m, %ld-point FFT)",
             d->theta_lo, d->theta_hi, dth, lambda / (2.0 * n * d->dx) / dth, n * d->dx, nfft);
    /* Support: the hull of the non-zero cells (T vanishes outside it). */
    int first = -1, last = -1;
    for (int i = 0; i < n; i++)
        if (tc[i] != 0.0) {
            if (first < 0) first = i;
            last = i;
        }
    if (first < 0) first = last = 0;
    t->span = (last - first + 1) * d->dx;
    if (one_interval(t, d->x0 + first * d->dx, d->x0 + (last + 1) * d->dx)) {
        alf_transformer_destroy(t);
        return alf__fail(err, ALF_ERR_ALLOC, "sampled transformer: out of memory");
    }
    *out = t;
    return ALF_OK;
}

int alf__transformer_openings(const alf_transformer *t, double *c0, double *s, double *a)
{
    if (!t || (t->kind != ALF_TX_SLITS && t->kind != ALF_TX_BIN_GRATING)) return 0;
    *c0 = t->c0, *s = t->s, *a = t->a;
    return t->nslit;
}
