/* peers_asm.c - the band-limited angular spectrum method (Matsushima &
 * Shimobaba 2009), the second peer the ALF gather is measured against (see
 * peers.h); the OPD sums are in peers.c. */
#include "peers.h"
#include "internal.h"

/* complex.h first: fftw_complex is then C99's double complex. */
#include <complex.h>
#include <fftw3.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ----------------------------------------------------------------- ASM */

struct alf_asm {
    alf_asm_desc d;
    int px, py;
    fftw_complex *buf;              /* px * py, 2D only */
    fftw_plan fwd, inv;
    fftw_complex *bx, *by;          /* px and py, separable */
    fftw_plan fwdx, invx, fwdy, invy;
    double *field, *irr;            /* nx * ny */
    alf_asm_info info;
};

void alf_asm_destroy(alf_asm *a)
{
    if (!a) return;
    if (a->fwd) fftw_destroy_plan(a->fwd);
    if (a->inv) fftw_destroy_plan(a->inv);
    if (a->fwdx) fftw_destroy_plan(a->fwdx);
    if (a->invx) fftw_destroy_plan(a->invx);
    if (a->fwdy) fftw_destroy_plan(a->fwdy);
    if (a->invy) fftw_destroy_plan(a->invy);
    fftw_free(a->buf);
    fftw_free(a->bx);
    fftw_free(a->by);
    free(a->field);
    free(a->irr);
    free(a);
}

/* Grids stay below this many points (per padded FFT) so sizes fit an int. */
#define ASM_MAX_POINTS (1LL << 28)

alf_result alf_asm_create(const alf_asm_desc *desc, alf_asm **out, alf_error *err)
{
    if (!out) return alf__fail(err, ALF_ERR_PARAM, "asm: out = NULL must point to a result");
    *out = NULL;
    if (!desc) return alf__fail(err, ALF_ERR_PARAM, "asm: desc = NULL must point to an asm desc");
    if (desc->nx < 2) return alf__fail(err, ALF_ERR_PARAM, "asm: nx = %d must be >= 2", desc->nx);
    if (desc->ny < 2) return alf__fail(err, ALF_ERR_PARAM, "asm: ny = %d must be >= 2", desc->ny);
    if (!alf__finite_pos(desc->dx)) return alf__fail(err, ALF_ERR_PARAM, "asm: dx = %g m must be > 0", desc->dx);
    if (!alf__finite_pos(desc->dy)) return alf__fail(err, ALF_ERR_PARAM, "asm: dy = %g m must be > 0", desc->dy);
    if (!isfinite(desc->x0) || !isfinite(desc->y0))
        return alf__fail(err, ALF_ERR_PARAM, "asm: origin (x0 %g, y0 %g) m must be finite", desc->x0,
                    desc->y0);
    if (!alf__finite_pos(desc->lambda))
        return alf__fail(err, ALF_ERR_PARAM, "asm: lambda = %g m must be > 0", desc->lambda);
    if (desc->transfer != ALF_ASM_EXACT && desc->transfer != ALF_ASM_FRESNEL)
        return alf__fail(err, ALF_ERR_PARAM, "asm: transfer = %d must be ALF_ASM_EXACT or ALF_ASM_FRESNEL",
                    (int)desc->transfer);
    long long pts = 4LL * desc->nx * desc->ny;
    if (!desc->separable && pts > ASM_MAX_POINTS)
        return alf__fail(err, ALF_ERR_ALLOC, "asm: padded grid %d x %d exceeds %lld points",
                    2 * desc->nx, 2 * desc->ny, ASM_MAX_POINTS);
    if ((long long)desc->nx * desc->ny > ASM_MAX_POINTS)
        return alf__fail(err, ALF_ERR_ALLOC, "asm: grid %d x %d exceeds %lld points", desc->nx,
                    desc->ny, ASM_MAX_POINTS);

    alf_asm *a = calloc(1, sizeof *a);
    if (!a) return alf__fail(err, ALF_ERR_ALLOC, "asm: out of memory");
    a->d = *desc;
    a->px = 2 * desc->nx;
    a->py = 2 * desc->ny;
    size_t n = (size_t)desc->nx * desc->ny;
    a->field = calloc(2 * n, sizeof *a->field);
    a->irr = calloc(n, sizeof *a->irr);
    a->bx = fftw_malloc((size_t)a->px * sizeof *a->bx);
    a->by = fftw_malloc((size_t)a->py * sizeof *a->by);
    if (!desc->separable) a->buf = fftw_malloc((size_t)a->px * a->py * sizeof *a->buf);
    if (!a->field || !a->irr || !a->bx || !a->by || (!desc->separable && !a->buf)) {
        alf_asm_destroy(a);
        return alf__fail(err, ALF_ERR_ALLOC, "asm: out of memory for a %d x %d grid", desc->nx, desc->ny);
    }
    /* FFTW_ESTIMATE: deterministic, quick to plan, and it leaves the arrays alone. */
    a->fwdx = fftw_plan_dft_1d(a->px, a->bx, a->bx, FFTW_FORWARD, FFTW_ESTIMATE);
    a->invx = fftw_plan_dft_1d(a->px, a->bx, a->bx, FFTW_BACKWARD, FFTW_ESTIMATE);
    a->fwdy = fftw_plan_dft_1d(a->py, a->by, a->by, FFTW_FORWARD, FFTW_ESTIMATE);
    a->invy = fftw_plan_dft_1d(a->py, a->by, a->by, FFTW_BACKWARD, FFTW_ESTIMATE);
    if (!desc->separable) {
        a->fwd = fftw_plan_dft_2d(a->py, a->px, a->buf, a->buf, FFTW_FORWARD, FFTW_ESTIMATE);
        a->inv = fftw_plan_dft_2d(a->py, a->px, a->buf, a->buf, FFTW_BACKWARD, FFTW_ESTIMATE);
    }
    if (!a->fwdx || !a->invx || !a->fwdy || !a->invy || (!desc->separable && (!a->fwd || !a->inv))) {
        alf_asm_destroy(a);
        return alf__fail(err, ALF_ERR_ALLOC, "asm: FFTW could not plan a %d x %d transform", a->px, a->py);
    }
    a->info.px = a->px;
    a->info.py = a->py;
    *out = a;
    return alf__ok(err);
}

/* Frequency of FFT bin k of p bins at spacing d; bin p/2 is the negative Nyquist. */
static double bin_freq(int k, int p, double d) { return (k < (p + 1) / 2 ? k : k - p) / (p * d); }

/* Band limit of Matsushima & Shimobaba (their Eq. 21), or its paraxial
 * counterpart: beyond it the sampled transfer function aliases in the
 * frequency domain (its local frequency exceeds 1/(2 du)). */
static double band_limit(const alf_asm *a, int p, double d, double z)
{
    if (a->d.no_band_limit) return INFINITY;
    double du = 1.0 / (p * d), lam = a->d.lambda;
    if (a->d.transfer == ALF_ASM_FRESNEL) return 1.0 / (2.0 * du * lam * z);
    double q = 2.0 * du * z;
    return 1.0 / (lam * sqrt(q * q + 1.0));
}

/* Transfer function without the carrier exp(i 2 pi z/lambda): written as
 * -2 pi z f^2/(1/lambda + sqrt(1/lambda^2 - f^2)), whose phase keeps its
 * digits where the textbook form subtracts two numbers near 2 pi z/lambda
 * (4e7 rad at 3 m). Returns 0 if evanescent (exact form). */
static double complex transfer(const alf_asm *a, double f2, double z)
{
    double lam = a->d.lambda;
    if (a->d.transfer == ALF_ASM_FRESNEL) return cexp(-I * M_PI * lam * z * f2);
    double il = 1.0 / lam, q = il * il - f2;
    if (q <= 0.0) return 0.0;
    return cexp(-I * 2.0 * M_PI * z * f2 / (il + sqrt(q)));
}

static alf_result check_z(double z, alf_error *err)
{
    if (!alf__finite_pos(z))
        return alf__fail(err, ALF_ERR_PARAM, "asm: z = %g m must be > 0 and finite", z);
    return ALF_OK;
}

static alf_result check_mask(const double *t, long long n, const char *name, alf_error *err)
{
    if (!t) return alf__fail(err, ALF_ERR_PARAM, "asm: %s = NULL must point to the mask", name);
    for (long long i = 0; i < n; i++)
        if (!isfinite(t[2 * i]) || !isfinite(t[2 * i + 1]))
            return alf__fail(err, ALF_ERR_PARAM, "asm: %s[%lld] = %g%+gi must be finite", name, i,
                        t[2 * i], t[2 * i + 1]);
    return ALF_OK;
}

/* Where the method fails, said rather than shown. Far: the band limit
 * leaves under 1 % of the spectrum, so the propagated field no longer fits
 * the padded window and wraps. Near: the field's chirp at the window's edge,
 * (half width) / (lambda Z), passes the grid's Nyquist 1/(2 dx). */
static void asm_warn(alf_asm *a)
{
    double z = a->info.z, lx = a->d.lambda * z;
    double fx = 0.5 * a->d.nx * a->d.dx / lx, fy = 0.5 * a->d.ny * a->d.dy / lx;
    a->info.aliased = 0;
    if (a->info.kept < 0.01) a->info.aliased |= 1;
    if (fx > 0.5 / a->d.dx || fy > 0.5 / a->d.dy) a->info.aliased |= 2;
}

alf_result alf_asm_propagate(alf_asm *a, const double *t, double z, alf_error *err)
{
    if (!a) return alf__fail(err, ALF_ERR_PARAM, "asm: a = NULL must point to an asm");
    if (a->d.separable)
        return alf__fail(err, ALF_ERR_UNSUPPORTED,
                    "asm: separable = 1 objects have no 2D transform; use alf_asm_propagate_separable");
    alf_result r = check_z(z, err);
    if (r != ALF_OK) return r;
    int nx = a->d.nx, ny = a->d.ny, px = a->px, py = a->py;
    r = check_mask(t, (long long)nx * ny, "t", err);
    if (r != ALF_OK) return r;

    memset(a->buf, 0, (size_t)px * py * sizeof *a->buf);
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            a->buf[(size_t)j * px + i] = t[2 * ((size_t)j * nx + i)] + I * t[2 * ((size_t)j * nx + i) + 1];
        }
    fftw_execute(a->fwd);

    double flx = band_limit(a, px, a->d.dx, z), fly = band_limit(a, py, a->d.dy, z);
    double norm = 1.0 / ((double)px * py);
    long long kept = 0;
    #pragma omp parallel for schedule(static) reduction(+ : kept)
    for (int ky = 0; ky < py; ky++) {
        double fy = bin_freq(ky, py, a->d.dy);
        int yin = fabs(fy) <= fly;
        for (int kx = 0; kx < px; kx++) {
            double fx = bin_freq(kx, px, a->d.dx);
            double complex h = 0.0;
            if (yin && fabs(fx) <= flx) h = transfer(a, fx * fx + fy * fy, z);
            if (h != 0.0) kept++;
            a->buf[(size_t)ky * px + kx] *= h * norm;
        }
    }
    fftw_execute(a->inv);

    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            size_t o = (size_t)j * nx + i;
            double re = creal(a->buf[(size_t)j * px + i]), im = cimag(a->buf[(size_t)j * px + i]);
            a->field[2 * o] = re;
            a->field[2 * o + 1] = im;
            a->irr[o] = re * re + im * im;
        }
    a->info.z = z;
    a->info.fx_limit = isfinite(flx) ? flx : 0.5 / a->d.dx;
    a->info.fy_limit = isfinite(fly) ? fly : 0.5 / a->d.dy;
    a->info.kept = (double)kept / ((double)px * py);
    asm_warn(a);
    return alf__ok(err);
}

/* One 1D ASM in place on buffer b of p bins (n inputs); returns bins kept. */
static int asm_1d(const alf_asm *a, fftw_complex *b, fftw_plan fwd, fftw_plan inv, int p, int n,
                  double d, const double *t, double z, double *flim)
{
    memset(b, 0, (size_t)p * sizeof *b);
    for (int i = 0; i < n; i++) {
        b[i] = t[2 * i] + I * t[2 * i + 1];
    }
    fftw_execute(fwd);
    double fl = band_limit(a, p, d, z);
    int kept = 0;
    for (int k = 0; k < p; k++) {
        double f = bin_freq(k, p, d);
        double complex h = fabs(f) <= fl ? transfer(a, f * f, z) : 0.0;
        if (h != 0.0) kept++;
        b[k] *= h / p;
    }
    fftw_execute(inv);
    *flim = isfinite(fl) ? fl : 0.5 / d;
    return kept;
}

alf_result alf_asm_propagate_separable(alf_asm *a, const double *tx, const double *ty, double z,
                                       alf_error *err)
{
    if (!a) return alf__fail(err, ALF_ERR_PARAM, "asm: a = NULL must point to an asm");
    alf_result r = check_z(z, err);
    if (r == ALF_OK) r = check_mask(tx, a->d.nx, "tx", err);
    if (r == ALF_OK) r = check_mask(ty, a->d.ny, "ty", err);
    if (r != ALF_OK) return r;
    int nx = a->d.nx, ny = a->d.ny;
    int kx = asm_1d(a, a->bx, a->fwdx, a->invx, a->px, nx, a->d.dx, tx, z, &a->info.fx_limit);
    int ky = asm_1d(a, a->by, a->fwdy, a->invy, a->py, ny, a->d.dy, ty, z, &a->info.fy_limit);
    for (int j = 0; j < ny; j++) {
        double yr = creal(a->by[j]), yi = cimag(a->by[j]), iy = yr * yr + yi * yi;
        for (int i = 0; i < nx; i++) {
            size_t o = (size_t)j * nx + i;
            double xr = creal(a->bx[i]), xi = cimag(a->bx[i]);
            a->field[2 * o] = xr * yr - xi * yi;
            a->field[2 * o + 1] = xr * yi + xi * yr;
            a->irr[o] = (xr * xr + xi * xi) * iy;
        }
    }
    a->info.z = z;
    a->info.kept = ((double)kx / a->px) * ((double)ky / a->py);
    asm_warn(a);
    return alf__ok(err);
}

const double *alf_asm_field(const alf_asm *a) { return a ? a->field : NULL; }
const double *alf_asm_irradiance(const alf_asm *a) { return a ? a->irr : NULL; }

void alf_asm_get_info(const alf_asm *a, alf_asm_info *info)
{
    if (a && info) *info = a->info;
}

double alf_asm_sample(const alf_asm *a, double X, double Y)
{
    if (!a) return NAN;
    int nx = a->d.nx, ny = a->d.ny;
    double fx = (X - a->d.x0) / a->d.dx, fy = (Y - a->d.y0) / a->d.dy;
    if (!(fx >= 0.0 && fx <= nx - 1 && fy >= 0.0 && fy <= ny - 1)) return NAN;
    int i = (int)fx, j = (int)fy;
    if (i > nx - 2) i = nx - 2;
    if (j > ny - 2) j = ny - 2;
    double s = fx - i, t = fy - j;
    const double *r0 = a->irr + (size_t)j * nx + i, *r1 = r0 + nx;
    return (1.0 - t) * ((1.0 - s) * r0[0] + s * r0[1]) + t * ((1.0 - s) * r1[0] + s * r1[1]);
}
