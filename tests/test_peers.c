/* test_peers.c - the OPD phasor sums and the band-limited angular spectrum
 * method (alf/peers.h) against analytic values (pinhole fringes, Gaussian
 * beams, Fraunhofer sinc^2, the unobstructed normalisation), the Fresnel
 * integrals of alf/reference.c, and each other (brute vs separable vs
 * table, 2D vs separable ASM, 1 vs 2 threads). Timings are printed as
 * "TIME" lines for the record; they are not asserted. */
#include "peers.h"
#include "check.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* Deterministic uniform numbers in [0, 1) for receiver positions. */
static double rnd(unsigned long long *s)
{
    *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(*s >> 11) / 9007199254740992.0;
}

static int has(const alf_error *e, const char *what) { return strstr(e->msg, what) != NULL; }

static alf_peer_samples *slits(const alf_slit *s, int n, int total, int per_slit)
{
    alf_peer_slits_desc d = {s, n, total, per_slit};
    alf_peer_samples *out = NULL;
    alf_error e;
    if (alf_peer_samples_create_slits(&d, &out, &e) != ALF_OK) printf("slits: %s\n", e.msg);
    return out;
}

static alf_peer_opd *opd(const alf_peer_samples *x, const alf_peer_samples *y, double lambda,
                         double zs, alf_method m)
{
    alf_peer_opd_desc d = {0};
    d.x = x;
    d.y = y;
    d.light.lambda = lambda;
    d.method = m;
    if (zs > 0) {
        d.light.kind = ALF_SOURCE_POINT;
        d.light.zs = zs;
    }
    alf_peer_opd *o = NULL;
    alf_error e;
    if (alf_peer_opd_create(&d, &o, &e) != ALF_OK) printf("opd: %s\n", e.msg);
    return o;
}

/* ------------------------------------------------------ bad parameters */

static void test_bad_params(void)
{
    alf_error e;
    alf_peer_samples *s = NULL;
    alf_slit sl = {0, 1e-3};
    alf_peer_samples *good = slits(&sl, 1, 10, 0);

    alf_peer_opd_desc d = {0};
    d.x = good;
    d.method = ALF_METHOD_SEPARABLE;
    alf_peer_opd *o = (alf_peer_opd *)1;
    d.light.lambda = -1;
    alf_result r = alf_peer_opd_create(&d, &o, &e);
    check_true("opd rejects lambda = -1", r == ALF_ERR_PARAM && o == NULL && has(&e, "lambda = -1 m"),
               e.msg);
    d.light.lambda = 0;
    r = alf_peer_opd_create(&d, &o, &e);
    check_true("opd rejects lambda = 0", r == ALF_ERR_PARAM && has(&e, "lambda = 0"), e.msg);
    d.light.lambda = NAN;
    r = alf_peer_opd_create(&d, &o, &e);
    check_true("opd rejects lambda = NaN", r == ALF_ERR_PARAM && has(&e, "lambda = nan"), e.msg);
    d.light.lambda = 500e-9;
    d.light.kind = ALF_SOURCE_POINT;
    d.light.zs = 0;
    r = alf_peer_opd_create(&d, &o, &e);
    check_true("opd rejects point source zs = 0", r == ALF_ERR_PARAM && has(&e, "zs = 0"), e.msg);
    d.light.kind = ALF_SOURCE_PLANE;
    d.light.theta0 = INFINITY;
    r = alf_peer_opd_create(&d, &o, &e);
    check_true("opd rejects theta0 = inf", r == ALF_ERR_PARAM && has(&e, "theta0 inf"), e.msg);
    d.light.theta0 = 0;
    d.method = ALF_METHOD_TABLE;
    d.receivers = (alf_box){{-1e-3, -1e-3, 0}, {1e-3, 1e-3, 1}};
    r = alf_peer_opd_create(&d, &o, &e);
    check_true("opd table rejects receivers at Z = 0", r == ALF_ERR_GEOMETRY && has(&e, "lo[2] = 0"),
               e.msg);
    d.receivers.lo[2] = 0.5;
    d.tol = -1;
    r = alf_peer_opd_create(&d, &o, &e);
    check_true("opd table rejects tol = -1", r == ALF_ERR_PARAM && has(&e, "tol = -1"), e.msg);
    d.tol = 1e-12;
    d.max_nodes = 100;
    r = alf_peer_opd_create(&d, &o, &e);
    check_true("opd table refuses a tol beyond max_nodes", r == ALF_ERR_ALLOC && has(&e, "max_nodes = 100"),
               e.msg);

    d.method = ALF_METHOD_SEPARABLE;
    d.tol = 0;
    d.max_nodes = 0;
    r = alf_peer_opd_create(&d, &o, &e);
    double v = -1;
    alf_result r0 = alf_peer_opd_eval(o, 0, 0, 0, &v, &e);
    check_true("opd eval rejects Z = 0", r == ALF_OK && r0 == ALF_ERR_GEOMETRY && has(&e, "Z = 0"), e.msg);
    r0 = alf_peer_opd_eval(o, 0, 0, -1, &v, &e);
    check_true("opd eval rejects Z = -1", r0 == ALF_ERR_GEOMETRY && has(&e, "Z = -1"), e.msg);
    r0 = alf_peer_opd_eval(o, NAN, 0, 1, &v, &e);
    check_true("opd eval rejects X = NaN", r0 == ALF_ERR_PARAM && has(&e, "(nan, 0, 1)"), e.msg);
    check_true("opd irradiance is 0 behind the occluder and for NaN",
               alf_peer_opd_irradiance(o, 0, 0, -1) == 0 && alf_peer_opd_irradiance(o, 0, NAN, 1) == 0,
               "Z = -1 and Y = NaN give 0");
    alf_peer_opd_destroy(o);

    alf_slit bad = {0, 0};
    alf_peer_slits_desc sd = {&bad, 1, 10, 0};
    r = alf_peer_samples_create_slits(&sd, &s, &e);
    check_true("samples reject slit width = 0", r == ALF_ERR_PARAM && s == NULL && has(&e, "width = 0"),
               e.msg);
    sd.slits = &sl;
    sd.samples = 0;
    r = alf_peer_samples_create_slits(&sd, &s, &e);
    check_true("samples reject samples = 0", r == ALF_ERR_PARAM && has(&e, "samples = 0"), e.msg);
    double t[4] = {1, 0, 1, 0};
    r = alf_peer_samples_create_sampled(t, 2, 0, NAN, 0, &s, &e);
    check_true("samples reject dx = NaN", r == ALF_ERR_PARAM && has(&e, "dx = nan"), e.msg);
    r = alf_peer_samples_create_sampled(t, 0, 0, 1e-6, 0, &s, &e);
    check_true("samples reject n = 0", r == ALF_ERR_PARAM && has(&e, "n = 0"), e.msg);
    t[2] = NAN;
    r = alf_peer_samples_create_sampled(t, 2, 0, 1e-6, 0, &s, &e);
    check_true("samples reject t[1] = NaN", r == ALF_ERR_PARAM && has(&e, "t[1]"), e.msg);

    alf_asm *a = (alf_asm *)1;
    alf_asm_desc ad = {1, 8, 1e-6, 1e-6, 0, 0, 500e-9, ALF_ASM_EXACT, 0, 0};
    r = alf_asm_create(&ad, &a, &e);
    check_true("asm rejects nx = 1", r == ALF_ERR_PARAM && a == NULL && has(&e, "nx = 1"), e.msg);
    ad.nx = 8;
    ad.ny = 0;
    r = alf_asm_create(&ad, &a, &e);
    check_true("asm rejects ny = 0", r == ALF_ERR_PARAM && has(&e, "ny = 0"), e.msg);
    ad.ny = 8;
    ad.dy = -1e-6;
    r = alf_asm_create(&ad, &a, &e);
    check_true("asm rejects dy < 0", r == ALF_ERR_PARAM && has(&e, "dy = -1e-06"), e.msg);
    ad.dy = 1e-6;
    ad.lambda = -1;
    r = alf_asm_create(&ad, &a, &e);
    check_true("asm rejects lambda = -1", r == ALF_ERR_PARAM && has(&e, "lambda = -1 m"), e.msg);
    ad.lambda = NAN;
    r = alf_asm_create(&ad, &a, &e);
    check_true("asm rejects lambda = NaN", r == ALF_ERR_PARAM && has(&e, "lambda = nan"), e.msg);
    ad.lambda = 500e-9;
    r = alf_asm_create(&ad, &a, &e);
    double mask[2 * 64] = {0}, m1[16] = {0};
    alf_result rz = alf_asm_propagate(a, mask, 0, &e);
    check_true("asm rejects z = 0", r == ALF_OK && rz == ALF_ERR_PARAM && has(&e, "z = 0"), e.msg);
    rz = alf_asm_propagate(a, mask, NAN, &e);
    check_true("asm rejects z = NaN", rz == ALF_ERR_PARAM && has(&e, "z = nan"), e.msg);
    mask[2 * 9 + 1] = NAN;
    rz = alf_asm_propagate(a, mask, 1e-3, &e);
    check_true("asm rejects a NaN in the mask", rz == ALF_ERR_PARAM && has(&e, "t[9]"), e.msg);
    check_true("asm sample outside the grid is NaN", isnan(alf_asm_sample(a, -1e-6, 0)), "X = -1 um");
    alf_asm_destroy(a);
    ad.separable = 1;
    alf_asm_create(&ad, &a, &e);
    rz = alf_asm_propagate(a, mask, 1e-3, &e);
    check_true("separable asm has no 2D propagate", rz == ALF_ERR_UNSUPPORTED, e.msg);
    rz = alf_asm_propagate_separable(a, m1, m1, -2, &e);
    check_true("separable asm rejects z = -2", rz == ALF_ERR_PARAM && has(&e, "z = -2"), e.msg);
    alf_asm_destroy(a);
    alf_peer_samples_destroy(good);
}

/* ------------------------------------------------------------- pinholes
 * Two ideal pinholes of strength w at +-a: |U|^2 = w^2/(lambda Z) (2 + 2 cos dphi),
 * dphi = 2 pi (2a) (X/Z + xs/zs)/lambda (the quadratic phases of the two are equal). */
static void test_pinholes(void)
{
    double lam = 550e-9, Z = 1.0, a = 0.1e-3, w = 1e-6, zs = 0.7, xs = 0.3e-3;
    alf_peer_sample p[2] = {{-a, 1, 0, w}, {a, 1, 0, w}};
    alf_peer_samples *s;
    alf_error e;
    alf_peer_samples_create(p, 2, &s, &e);
    const char *name[3] = {"pinholes 1D plane: 2 + 2 cos fringes, err/peak",
                           "pinholes 1D point source (xs 0.3 mm): fringes, err/peak",
                           "pinholes 2D brute, point source: product of fringes"};
    for (int k = 0; k < 3; k++) {
        /* An off-axis point source (xs, -xs) pins the sign convention of xs. */
        alf_peer_opd_desc d = {0};
        d.x = s;
        d.y = k == 2 ? s : NULL;
        d.light = k ? (alf_peer_light){ALF_SOURCE_POINT, lam, 0, 0, xs, -xs, zs}
                    : (alf_peer_light){ALF_SOURCE_PLANE, lam, 0, 0, 0, 0, 0};
        d.method = k == 2 ? ALF_METHOD_BRUTE : ALF_METHOD_SEPARABLE;
        alf_peer_opd *o;
        alf_peer_opd_create(&d, &o, &e);
        double worst = 0, f1 = w * w / (lam * Z), pk = k == 0 ? 4 * f1 : k == 1 ? 4 * f1 * zs / (zs + Z) : 16 * f1 * f1;
        for (int i = 0; i <= 400; i++) {
            double X = -5e-3 + 10e-3 * i / 400, Y = 0.37 * X;
            double fx = 2 + 2 * cos(2 * M_PI * 2 * a * (X / Z + (k ? xs / zs : 0)) / lam);
            double fy = 2 + 2 * cos(2 * M_PI * 2 * a * (Y / Z - xs / zs) / lam);
            /* k == 1: y is open, and an open axis lit by a point source gives zs/(zs + Z). */
            double want = k == 0 ? f1 * fx : k == 1 ? f1 * fx * zs / (zs + Z) : f1 * f1 * fx * fy;
            worst = fmax(worst, fabs(alf_peer_opd_irradiance(o, X, Y, Z) - want) / pk);
        }
        check_le(name[k], worst, 1e-12);
        alf_peer_opd_destroy(o);
    }
    alf_peer_samples_destroy(s);
}

/* --------------------------------------------------- Gaussian amplitude
 * t(x) = exp(-x^2/w0^2): the sum is a Gaussian integral,
 *   I(X) = pi / (lambda Z |al|) exp(-b^2 / (2 w0^2 |al|^2)),
 *   al = 1/w0^2 - i pi/(lambda Z_eff),  b = 2 pi (X/Z + xs/zs)/lambda,
 * which tends to zs/(zs + Z) (1 for a plane wave) as w0 grows: the
 * unobstructed normalisation, reached without edge ripple. */
static double gauss_ref(double w0, double lam, double Z, double xs, double zs, double X)
{
    double zeff = zs > 0 ? Z * zs / (Z + zs) : Z;
    double complex al = 1.0 / (w0 * w0) - I * M_PI / (lam * zeff);
    double b = 2 * M_PI * (X / Z + (zs > 0 ? xs / zs : 0)) / lam, m = cabs(al);
    return M_PI / (lam * Z * m) * exp(-b * b / (2 * w0 * w0 * m * m));
}

static alf_peer_samples *gauss_samples(double w0, int n)
{
    double *t = malloc(2 * (size_t)n * sizeof *t), dx = 12 * w0 / n, x0 = -6 * w0;
    for (int i = 0; i < n; i++) {
        double x = x0 + (i + 0.5) * dx;
        t[2 * i] = exp(-x * x / (w0 * w0));
        t[2 * i + 1] = 0;
    }
    alf_peer_samples *s;
    alf_error e;
    if (alf_peer_samples_create_sampled(t, n, x0, dx, 0, &s, &e) != ALF_OK) printf("%s\n", e.msg);
    free(t);
    return s;
}

static void test_gaussian(void)
{
    double lam = 500e-9, Z = 1.0, zs = 2.0, xs = 1e-3;
    /* Rayleigh range 1000 Z: the beam has barely begun to spread. */
    double w0 = sqrt(1000 * lam * Z / M_PI);
    alf_peer_samples *s = gauss_samples(w0, 60000);
    alf_peer_opd *pw = opd(s, s, lam, 0, ALF_METHOD_SEPARABLE);
    alf_peer_opd *ps = opd(s, s, lam, zs, ALF_METHOD_SEPARABLE);
    double ipw = alf_peer_opd_irradiance(pw, 0, 0, Z), ips = alf_peer_opd_irradiance(ps, 0, 0, Z);
    check_near("wide Gaussian, plane wave: I(0) -> 1", ipw, 1.0, 2e-6);
    check_near("wide Gaussian, point source: I(0) -> (zs/(zs+Z))^2", ips,
               (zs / (zs + Z)) * (zs / (zs + Z)), 2e-6);
    alf_peer_opd_destroy(pw);
    alf_peer_opd_destroy(ps);
    alf_peer_samples_destroy(s);

    /* Rayleigh range = Z: beam radius sqrt(2) w0 at the screen; off-axis
     * source shifts it to X = -xs Z/zs. */
    w0 = sqrt(lam * Z / M_PI);
    s = gauss_samples(w0, 20000);
    double worst = 0, peak = 0;
    for (int k = 0; k < 2; k++) {
        alf_peer_opd_desc d = {0};
        d.x = s;
        d.light = (alf_peer_light){k ? ALF_SOURCE_POINT : ALF_SOURCE_PLANE, lam, 0, 0, xs, 0, zs};
        d.method = ALF_METHOD_SEPARABLE;
        alf_peer_opd *o;
        alf_error e;
        alf_peer_opd_create(&d, &o, &e);
        for (int i = 0; i <= 200; i++) {
            double X = -4 * w0 - (k ? xs * Z / zs : 0) + 8 * w0 * i / 200;
            double want = gauss_ref(w0, lam, Z, xs, k ? zs : 0, X);
            peak = fmax(peak, want);
            worst = fmax(worst, fabs(alf_peer_opd_axis(o, 0, X, Z) - want));
        }
        alf_peer_opd_destroy(o);
    }
    check_le("Gaussian beam (z_R = Z), plane + point source: err/peak", worst / peak, 1e-10);

    /* The complex field with the phases the sum leaves out put back:
     * U = exp(-i pi/4)/sqrt(lambda Z) exp(i pi (X^2/Z + xs^2/zs)/lambda) sqrt(pi/al) exp(-b^2/(4 al)). */
    alf_peer_opd_desc d = {0};
    d.x = s;
    d.light = (alf_peer_light){ALF_SOURCE_POINT, lam, 0, 0, xs, 0, zs};
    d.method = ALF_METHOD_SEPARABLE;
    alf_peer_opd *o;
    alf_error e;
    alf_peer_opd_create(&d, &o, &e);
    double zeff = Z * zs / (Z + zs), fworst = 0;
    double complex al = 1.0 / (w0 * w0) - I * M_PI / (lam * zeff);
    for (int i = 0; i <= 100; i++) {
        double X = -1e-3 + 2e-3 * i / 100, b = 2 * M_PI * (X / Z + xs / zs) / lam, U[2];
        double complex want = cexp(-I * M_PI / 4 + I * M_PI * (X * X / Z + xs * xs / zs) / lam) / sqrt(lam * Z) *
                              csqrt(M_PI / al) * cexp(-b * b / (4 * al));
        alf_peer_opd_field(o, 0, X, Z, U);
        fworst = fmax(fworst, cabs(U[0] + I * U[1] - want));
    }
    check_le("Gaussian beam field, point source, phases restored: |dU|/sqrt(peak)", fworst / sqrt(peak), 1e-9);
    alf_peer_opd_destroy(o);
    alf_peer_samples_destroy(s);
}

/* ------------------------------------------------------------ Fraunhofer
 * Slit of width A far away: I_1D = (A^2/(lambda Z)) sinc^2(A X/(lambda Z)).
 * The neglected phase pi x^2/(lambda Z) averages eps = pi h^2/(3 lambda Z)
 * over the slit, so |I - I_F| <= (2 eps + eps^2) peak (plus sampling). */
static void test_fraunhofer(void)
{
    double A = 0.5e-3, lam = 700e-9, Z = 100.0, h = A / 2;
    alf_slit sl = {0, A};
    alf_peer_samples *s = slits(&sl, 1, 2000, 0);
    alf_peer_opd *o = opd(s, s, lam, 0, ALF_METHOD_SEPARABLE);
    double peak = A * A / (lam * Z), worst = 0;
    for (int i = 0; i <= 600; i++) {
        double X = -0.6 + 1.2 * i / 600, u = A * X / (lam * Z);
        double sinc = u == 0 ? 1 : sin(M_PI * u) / (M_PI * u);
        worst = fmax(worst, fabs(alf_peer_opd_axis(o, 0, X, Z) - peak * sinc * sinc));
    }
    double eps = M_PI * h * h / (3 * lam * Z);
    check_le("slit at 100 m vs Fraunhofer sinc^2: err/peak", worst / peak, 2 * eps + eps * eps);
    /* 2D square, brute, at the first zero along x and the peak. */
    alf_peer_samples *s2 = slits(&sl, 1, 200, 0);
    alf_peer_opd *b = opd(s2, s2, lam, 0, ALF_METHOD_BRUTE);
    double zero = alf_peer_opd_irradiance(b, lam * Z / A, 0, Z), top = alf_peer_opd_irradiance(b, 0, 0, Z);
    check_le("square at 100 m, brute: I(first zero)/peak", zero / (peak * peak), 1e-5);
    check_near("square at 100 m, brute: I(0)/(A^2/(lambda Z))^2", top / (peak * peak), 1.0, 2 * eps);
    alf_peer_opd_destroy(b);
    alf_peer_opd_destroy(o);
    alf_peer_samples_destroy(s2);
    alf_peer_samples_destroy(s);
}

/* ------------------------------------------------- vs Fresnel integrals */

/* Max |OPD - reference| / peak of the reference for a centred square:
 * along a 1D profile of n1 receivers over [-R, R] (the axis factor), and
 * over an n2 x n2 grid of I(X, Y) (relative to the 2D peak; n2 = 0: none); the larger. */
static double square_err(double A, double lam, double Z, double xs, double zs, int M, double R, int n1,
                         int n2, double *peak_out)
{
    alf_slit sl = {0, A};
    alf_peer_samples *s = slits(&sl, 1, M, 0);
    alf_peer_opd_desc d = {0};
    d.x = d.y = s;
    d.light = (alf_peer_light){zs > 0 ? ALF_SOURCE_POINT : ALF_SOURCE_PLANE, lam, 0, 0, xs, xs, zs};
    d.method = ALF_METHOD_SEPARABLE;
    alf_peer_opd *o;
    alf_error e;
    alf_peer_opd_create(&d, &o, &e);
    double peak = 0, worst = 0, peak2 = 0, worst2 = 0;
    for (int i = 0; i < n1; i++) {
        double X = -R + 2 * R * i / (n1 - 1), ref = alf_ref_slits_1d(&sl, 1, lam, Z, xs, zs, 0, X);
        peak = fmax(peak, ref);
        worst = fmax(worst, fabs(alf_peer_opd_axis(o, 0, X, Z) - ref));
    }
    double *rx = malloc((size_t)(n2 > 0 ? n2 : 1) * sizeof *rx);
    for (int i = 0; i < n2; i++) rx[i] = alf_ref_slits_1d(&sl, 1, lam, Z, xs, zs, 0, -R + 2 * R * i / (n2 - 1));
    for (int j = 0; j < n2; j++)
        for (int i = 0; i < n2; i++) {
            double X = -R + 2 * R * i / (n2 - 1), Y = -R + 2 * R * j / (n2 - 1), ref = rx[i] * rx[j];
            peak2 = fmax(peak2, ref);
            worst2 = fmax(worst2, fabs(alf_peer_opd_irradiance(o, X, Y, Z) - ref));
        }
    free(rx);
    alf_peer_opd_destroy(o);
    alf_peer_samples_destroy(s);
    if (peak_out) *peak_out = n2 ? peak2 : peak;
    return n2 ? fmax(worst / peak, worst2 / peak2) : worst / peak;
}

static void test_fresnel_square(void)
{
    double A = 0.5e-3, lam = 700e-9, pk;
    double e10 = square_err(A, lam, 0.01, 0, 0, 2000, 0.6e-3, 1201, 41, &pk);
    check_le("OPD square 0.5 mm, 10 mm, M 2000/axis vs Fresnel: err/peak", e10, 1e-4);
    printf("     (peak %.5f)\n", pk);
    double e3 = square_err(A, lam, 3.0, 0, 0, 2000, 15e-3, 1201, 41, &pk);
    check_le("OPD square 0.5 mm, 3 m, M 2000/axis vs Fresnel: err/peak", e3, 1e-4);
    printf("     (peak %.5f)\n", pk);
    double ept = square_err(A, lam, 0.01, 0.1e-3, 0.5, 2000, 0.6e-3, 1201, 41, &pk);
    check_le("OPD square, point source (0.1 mm, -0.5 m), 10 mm: err/peak", ept, 1e-4);
    printf("     (peak %.5f)\n", pk);
    /* Midpoint sampling: the error falls as 1/M^2 (Euler-Maclaurin). */
    double e500 = square_err(A, lam, 0.01, 0, 0, 500, 0.6e-3, 1201, 0, NULL);
    double e1000 = square_err(A, lam, 0.01, 0, 0, 1000, 0.6e-3, 1201, 0, NULL);
    printf("     10 mm: err/peak %.3e at M 500, %.3e at M 1000, %.3e at M 2000\n", e500, e1000, e10);
    check_near("OPD midpoint error ratio M 500 -> 1000 (1/M^2: 4)", e500 / e1000, 4.0, 0.4);

    /* Young's: 0.035 mm slits 0.2 mm apart, 1 m, +-100 mm, 550 nm. */
    alf_slit ys[2] = {{-0.1e-3, 0.035e-3}, {0.1e-3, 0.035e-3}};
    int per[3] = {25, 50, 100};
    double ey[3];
    for (int k = 0; k < 3; k++) {
        alf_peer_samples *s = slits(ys, 2, 0, per[k]);
        alf_peer_opd *o = opd(s, NULL, 550e-9, 0, ALF_METHOD_SEPARABLE);
        double peak = 0, worst = 0;
        for (int i = 0; i <= 4000; i++) {
            double X = -0.1 + 0.2 * i / 4000, ref = alf_ref_slits_1d(ys, 2, 550e-9, 1.0, 0, 0, 0, X);
            peak = fmax(peak, ref);
            worst = fmax(worst, fabs(alf_peer_opd_irradiance(o, X, 0.0, 1.0) - ref));
        }
        ey[k] = worst / peak;
        alf_peer_opd_destroy(o);
        alf_peer_samples_destroy(s);
    }
    printf("     Young's err/peak: %.3e at 50, %.3e at 100, %.3e at 200 samples across the pair\n",
           ey[0], ey[1], ey[2]);
    check_le("OPD Young's, 50 samples across the pair vs Fresnel", ey[0], 1e-3);
    check_le("OPD Young's, 100 samples across the pair vs Fresnel", ey[1], 2e-4);

    /* A tilted plane wave moves the pattern to X = theta0 Z. */
    double th = 2e-3, worst = 0, peak = 0;
    alf_peer_samples *s = slits(ys, 2, 0, 100);
    alf_peer_opd_desc d = {0};
    d.x = s;
    d.light = (alf_peer_light){ALF_SOURCE_PLANE, 550e-9, th, 0, 0, 0, 0};
    d.method = ALF_METHOD_SEPARABLE;
    alf_peer_opd *o;
    alf_error e;
    alf_peer_opd_create(&d, &o, &e);
    for (int i = 0; i <= 1000; i++) {
        double X = -0.02 + 0.04 * i / 1000, ref = alf_ref_slits_1d(ys, 2, 550e-9, 1.0, 0, 0, th, X);
        peak = fmax(peak, ref);
        worst = fmax(worst, fabs(alf_peer_opd_axis(o, 0, X, 1.0) - ref));
    }
    check_le("OPD Young's, plane wave tilted 2 mrad vs Fresnel", worst / peak, 1e-4);
    /* The field with every phase against the Fresnel integrals' field,
     * written out here: with xc = X - theta0 Z the phases complete to
     * U = exp(-i pi/4)/sqrt(2) exp(i pi (X^2 - xc^2)/(lambda Z)) Sum [dC + i dS],
     * w = sqrt(2/(lambda Z)) (x - xc) at the slits' edges. */
    double fworst = 0, lz = 550e-9 * 1.0;
    for (int i = 0; i <= 200; i++) {
        double X = -0.02 + 0.04 * i / 200, xc = X - th * 1.0, sc = sqrt(2 / lz), U[2];
        double complex sum = 0;
        for (int k = 0; k < 2; k++) {
            double c0, s0, c1, s1;
            alf_fresnel(sc * (ys[k].center - 0.5 * ys[k].width - xc), &c0, &s0);
            alf_fresnel(sc * (ys[k].center + 0.5 * ys[k].width - xc), &c1, &s1);
            sum += (c1 - c0) + I * (s1 - s0);
        }
        double complex want = cexp(-I * M_PI / 4 + I * M_PI * (X * X - xc * xc) / lz) / sqrt(2.0) * sum;
        alf_peer_opd_field(o, 0, X, 1.0, U);
        fworst = fmax(fworst, cabs(U[0] + I * U[1] - want));
    }
    check_le("OPD field, tilted 2 mrad, phases restored vs Fresnel field: |dU|/sqrt(peak)", fworst / sqrt(peak), 1e-4);
    alf_peer_opd_destroy(o);
    alf_peer_samples_destroy(s);
}

/* ------------------------------------------------------ brute vs separable */
static void test_brute_vs_separable(void)
{
    double A = 0.5e-3, lam = 700e-9;
    alf_slit sq = {0, A};
    alf_peer_samples *s = slits(&sq, 1, 200, 0);
    alf_peer_opd *b = opd(s, s, lam, 0.5, ALF_METHOD_BRUTE), *p = opd(s, s, lam, 0.5, ALF_METHOD_SEPARABLE);
    double worst = 0, peak = 0, tb = 0, tp = 0, sink = 0;
    unsigned long long seed = 1;
    for (int i = 0; i < 64; i++) {
        double X = (rnd(&seed) - 0.5) * 1.2e-3, Y = (rnd(&seed) - 0.5) * 1.2e-3;
        double t0 = now(), vb = alf_peer_opd_irradiance(b, X, Y, 0.01);
        double t1 = now(), vp = alf_peer_opd_irradiance(p, X, Y, 0.01);
        double t2 = now();
        tb += t1 - t0;
        tp += t2 - t1;
        sink += vp;
        peak = fmax(peak, vp);
        worst = fmax(worst, fabs(vb - vp));
    }
    check_le("brute vs separable, square 200 x 200, point source: |d|/peak", worst / peak, 1e-10);
    printf("TIME OPD brute %.3g us/receiver (40000 pairs), separable %.3g us (400 samples)\n",
           1e6 * tb / 64, 1e6 * tp / 64);
    alf_peer_opd_destroy(b);
    alf_peer_opd_destroy(p);

    /* Young's slits 1 mm high, 1 m, +-100 mm, plane wave. */
    alf_slit ys[2] = {{-0.1e-3, 0.035e-3}, {0.1e-3, 0.035e-3}}, hy = {0, 1e-3};
    alf_peer_samples *sx = slits(ys, 2, 0, 100), *sy = slits(&hy, 1, 100, 0);
    b = opd(sx, sy, 550e-9, 0, ALF_METHOD_BRUTE);
    p = opd(sx, sy, 550e-9, 0, ALF_METHOD_SEPARABLE);
    worst = peak = 0;
    for (int i = 0; i < 64; i++) {
        double X = (rnd(&seed) - 0.5) * 0.2, Y = (rnd(&seed) - 0.5) * 0.2;
        double vb = alf_peer_opd_irradiance(b, X, Y, 1.0), vp = alf_peer_opd_irradiance(p, X, Y, 1.0);
        peak = fmax(peak, alf_peer_opd_irradiance(p, 0, 0, 1.0));
        worst = fmax(worst, fabs(vb - vp));
    }
    check_le("brute vs separable, Young's 200 x 100, +-100 mm: |d|/peak", worst / peak, 1e-10);
    alf_peer_opd_destroy(b);
    alf_peer_opd_destroy(p);
    alf_peer_samples_destroy(sx);
    alf_peer_samples_destroy(sy);
    alf_peer_samples_destroy(s);
    if (sink < 0) printf("%g\n", sink);
}

/* ------------------------------------------------------------------ table */

/* Max |table - separable| / (peak of I) over n random receivers in box,
 * and the time per receiver of each (timed in bulk, clock calls outside). */
static double table_err(const alf_peer_opd *t, const alf_peer_opd *p, const alf_box *bx, int n,
                        double *ns_tab, double *ns_sep)
{
    alf_peer_table_info ix, iy;
    alf_peer_opd_get_table_info(t, 0, &ix);
    alf_peer_opd_get_table_info(t, 1, &iy);
    double peak = (ix.n_theta ? ix.peak : 1.0) * (iy.n_theta ? iy.peak : 1.0), worst = 0;
    double *r = malloc(3 * (size_t)n * sizeof *r), *vt = malloc(2 * (size_t)n * sizeof *vt), *vp = vt + n;
    unsigned long long seed = 7;
    for (int i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) r[3 * i + k] = bx->lo[k] + (bx->hi[k] - bx->lo[k]) * rnd(&seed);
    double t0 = now();
    for (int i = 0; i < n; i++) vt[i] = alf_peer_opd_irradiance(t, r[3 * i], r[3 * i + 1], r[3 * i + 2]);
    double t1 = now();
    for (int i = 0; i < n; i++) vp[i] = alf_peer_opd_irradiance(p, r[3 * i], r[3 * i + 1], r[3 * i + 2]);
    double t2 = now();
    for (int i = 0; i < n; i++) worst = fmax(worst, fabs(vt[i] - vp[i]));
    if (ns_tab) *ns_tab = 1e9 * (t1 - t0) / n;
    if (ns_sep) *ns_sep = 1e9 * (t2 - t1) / n;
    free(r);
    free(vt);
    return worst / peak;
}

/* Max |table - direct| / peak of one axis' factor over n random X, Z. */
static double table_axis_err(const alf_peer_opd *t, int axis, const alf_box *bx, int n)
{
    alf_peer_table_info in;
    alf_peer_opd_get_table_info(t, axis, &in);
    unsigned long long seed = 11;
    double worst = 0;
    for (int i = 0; i < n; i++) {
        double X = bx->lo[axis] + (bx->hi[axis] - bx->lo[axis]) * rnd(&seed);
        double Z = bx->lo[2] + (bx->hi[2] - bx->lo[2]) * rnd(&seed);
        worst = fmax(worst, fabs(alf_peer_opd_axis_table(t, axis, X, Z) - alf_peer_opd_axis(t, axis, X, Z)));
    }
    return worst / in.peak;
}

static alf_peer_opd *table(const alf_peer_samples *x, const alf_peer_samples *y, double lam, double zs,
                           alf_box bx, double *build_s)
{
    alf_peer_opd_desc d = {0};
    d.x = x;
    d.y = y;
    d.light.lambda = lam;
    if (zs > 0) {
        d.light.kind = ALF_SOURCE_POINT;
        d.light.zs = zs;
    }
    d.method = ALF_METHOD_TABLE;
    d.receivers = bx;
    alf_peer_opd *o = NULL;
    alf_error e;
    double t0 = now();
    if (alf_peer_opd_create(&d, &o, &e) != ALF_OK) printf("table: %s\n", e.msg);
    if (build_s) *build_s = now() - t0;
    return o;
}

static void test_table(void)
{
    double A = 0.5e-3, lam = 700e-9, tb, nt, np;
    alf_slit sq = {0, A};
    alf_peer_samples *s = slits(&sq, 1, 1000, 0);
    alf_peer_table_info info;

    /* One plane at 10 mm. */
    alf_box plane = {{-0.6e-3, -0.6e-3, 0.01}, {0.6e-3, 0.6e-3, 0.01}};
    alf_peer_opd *t = table(s, s, lam, 0, plane, &tb), *p = opd(s, s, lam, 0, ALF_METHOD_SEPARABLE);
    alf_peer_opd_get_table_info(t, 0, &info);
    printf("     %s\n", info.reason);
    double e = table_err(t, p, &plane, 5000, &nt, &np);
    check_le("table vs separable, square, plane at 10 mm: |d|/peak", e, 1e-4);
    /* The estimate must not flatter: a midpoint check would (there the h^3 term vanishes). */
    double ea = table_axis_err(t, 0, &plane, 5000);
    printf("     axis error %.3e measured on 5000 receivers, %.3e estimated at build\n", ea, info.err_est);
    check_le("table's error estimate holds: measured / estimated", ea / info.err_est, 1.5);
    printf("TIME OPD table build %.3g s (%d nodes/axis, M 1000); %.3g ns/receiver vs separable %.3g ns\n",
           tb, info.n_theta * info.n_u, nt, np);
    /* Outside the box: the direct sum, to the bit. */
    double X = 2e-3, Y = 0.1e-3, Z = 0.02;
    check_true("table outside its box falls back to the direct sum",
               alf_peer_opd_irradiance(t, X, Y, Z) == alf_peer_opd_irradiance(p, X, Y, Z), "X 2 mm, Z 20 mm");
    /* A desc left at 0 for its method is AUTO: the as_table table, not the brute sum. */
    alf_peer_opd_desc ad = {.x = s, .y = s, .light = {.lambda = lam}, .receivers = plane};
    alf_peer_opd *a = NULL;
    alf_peer_table_info ai;
    alf_error ae;
    alf_result ar = alf_peer_opd_create(&ad, &a, &ae);
    int as_table = ar == ALF_OK && alf_peer_opd_get_table_info(a, 0, &ai) == ALF_OK && ai.n_theta == info.n_theta &&
               ai.n_u == info.n_u;
    for (int i = 0; as_table && i <= 100; i++) {
        double Xi = -0.6e-3 + 1.2e-3 * i / 100;
        as_table = alf_peer_opd_irradiance(a, Xi, 0.3 * Xi, 0.01) == alf_peer_opd_irradiance(t, Xi, 0.3 * Xi, 0.01);
    }
    check_true("method 0 (AUTO) is the table, bit for bit over 101 receivers", as_table, ar ? ae.msg : "");
    alf_peer_opd_destroy(a);
    alf_peer_opd_destroy(t);

    /* A box over Z = 20..30 mm, point source 0.5 m: a 2D table per axis.
     * 400 samples keep the build short; accuracy against Fresnel is not the
     * point here. */
    alf_box box = {{-0.4e-3, -0.4e-3, 0.02}, {0.4e-3, 0.4e-3, 0.03}};
    alf_peer_samples *s4 = slits(&sq, 1, 400, 0);
    alf_peer_opd_destroy(p);
    t = table(s4, s4, lam, 0.5, box, &tb);
    p = opd(s4, s4, lam, 0.5, ALF_METHOD_SEPARABLE);
    alf_peer_opd_get_table_info(t, 0, &info);
    printf("     %s\n", info.reason);
    e = table_err(t, p, &box, 10000, &nt, &np);
    check_le("table vs separable, square, box Z 20..30 mm, point source", e, 1e-4);
    ea = table_axis_err(t, 1, &box, 5000);
    printf("     axis error %.3e measured on 5000 receivers, %.3e estimated at build\n", ea, info.err_est);
    check_le("2D table's error estimate holds: measured / estimated", ea / info.err_est, 1.5);
    printf("TIME OPD table build %.3g s (%d x %d nodes/axis); %.3g ns/receiver vs separable %.3g ns\n", tb,
           info.n_theta, info.n_u, nt, np);
    alf_peer_opd_destroy(t);
    alf_peer_opd_destroy(p);

    /* Young's screen, open along y. */
    alf_slit ys[2] = {{-0.1e-3, 0.035e-3}, {0.1e-3, 0.035e-3}};
    alf_peer_samples *sx = slits(ys, 2, 0, 100);
    alf_box scr = {{-0.1, -0.1, 1.0}, {0.1, 0.1, 1.0}};
    t = table(sx, NULL, 550e-9, 0, scr, &tb);
    p = opd(sx, NULL, 550e-9, 0, ALF_METHOD_SEPARABLE);
    alf_peer_opd_get_table_info(t, 0, &info);
    printf("     %s\n", info.reason);
    e = table_err(t, p, &scr, 20000, &nt, &np);
    check_le("table vs separable, Young's screen +-100 mm", e, 1e-4);
    printf("TIME OPD table build %.3g s (%d nodes); %.3g ns/receiver vs separable %.3g ns (200 samples)\n",
           tb, info.n_theta, nt, np);
    alf_peer_opd_destroy(t);

    /* The table does not depend on the thread count. */
#ifdef _OPENMP
    int nth = omp_get_max_threads();
    omp_set_num_threads(1);
    alf_peer_opd *t1 = table(s4, s4, lam, 0.5, box, NULL);
    omp_set_num_threads(nth > 1 ? nth : 2);
    alf_peer_opd *t2 = table(s4, s4, lam, 0.5, box, NULL);
    omp_set_num_threads(nth);
    int same = t1 && t2;
    unsigned long long seed = 3;
    for (int i = 0; same && i < 2000; i++) {
        double X = (rnd(&seed) - 0.5) * 0.8e-3, Y = (rnd(&seed) - 0.5) * 0.8e-3, Z = 0.02 + 0.01 * rnd(&seed);
        double a = alf_peer_opd_irradiance(t1, X, Y, Z), b = alf_peer_opd_irradiance(t2, X, Y, Z);
        same = memcmp(&a, &b, sizeof a) == 0;
    }
    check_true("table identical with 1 and 2 threads", same, "2000 receivers, bitwise");
    alf_peer_opd_destroy(t1);
    alf_peer_opd_destroy(t2);
#endif
    alf_peer_opd_destroy(p);
    alf_peer_samples_destroy(sx);
    alf_peer_samples_destroy(s4);
    alf_peer_samples_destroy(s);
}

/* -------------------------------------------------------------------- ASM */

/* A centred square of half-width h on an n x n grid with spacing d whose
 * cell edges fall on the square's edges (h/d whole). */
static void square_mask(int n, double d, double h, double x0, double *t1, double *t2)
{
    for (int i = 0; i < n; i++) {
        t1[2 * i] = fabs(x0 + i * d) < h ? 1.0 : 0.0;
        t1[2 * i + 1] = 0;
    }
    if (t2)
        for (int j = 0; j < n; j++)
            for (int i = 0; i < n; i++) {
                t2[2 * ((size_t)j * n + i)] = t1[2 * i] * t1[2 * j];
                t2[2 * ((size_t)j * n + i) + 1] = 0;
            }
}

/* Max |ASM - Fresnel| / peak over the grid points with |X|, |Y| <= R. */
static double asm_err(const alf_asm *a, const alf_asm_desc *ad, double lam, double A, double Z, double R)
{
    alf_slit sl = {0, A};
    int n = ad->nx;
    double *r1 = malloc((size_t)n * sizeof *r1), peak = 0, worst = 0;
    for (int i = 0; i < n; i++) r1[i] = alf_ref_slits_1d(&sl, 1, lam, Z, 0, 0, 0, ad->x0 + i * ad->dx);
    const double *irr = alf_asm_irradiance(a);
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) {
            if (fabs(ad->x0 + i * ad->dx) > R || fabs(ad->y0 + j * ad->dy) > R) continue;
            double ref = r1[i] * r1[j];
            peak = fmax(peak, ref);
            worst = fmax(worst, fabs(irr[(size_t)j * n + i] - ref));
        }
    free(r1);
    return worst / peak;
}

/* Max |ASM - RS| and |Fresnel - RS| / peak (2.0, the pattern's) at 12 grid
 * points on a diagonal out to 0.6 mm, 0.085 rad off axis: Rayleigh-Sommerfeld
 * is the second, non-paraxial reference. */
static void asm_vs_rs(const alf_asm *a, const alf_asm_desc *ad, double A, double *e_asm, double *e_fr)
{
    alf_rect2 rect = {0, 0, A, A};
    alf_slit sl = {0, A};
    double wa = 0, wf = 0, lam = ad->lambda, Z = 0.01;
    for (int k = 0; k < 12; k++) {
        double X = ad->x0 + ad->dx * floor((0.05e-3 * (k + 1) - ad->x0) / ad->dx);
        double Y = ad->y0 + ad->dy * floor((0.025e-3 * (k + 1) - ad->y0) / ad->dy);
        double rs = alf_ref_rs(&rect, 1, lam, 0, 0, 0, X, Y, Z, 0);
        double fr = alf_ref_slits_1d(&sl, 1, lam, Z, 0, 0, 0, X) * alf_ref_slits_1d(&sl, 1, lam, Z, 0, 0, 0, Y);
        wa = fmax(wa, fabs(alf_asm_sample(a, X, Y) - rs));
        wf = fmax(wf, fabs(fr - rs));
    }
    *e_asm = wa / 2.0;
    *e_fr = wf / 2.0;
}

static void test_asm(void)
{
    /* 512^2 at 2.5 um: a 1.28 mm window (2.56 mm padded) holds the 10 mm
     * pattern, and the band limit (1.8e5 1/m) passes the angles that reach
     * +-0.6 mm; the square's edges fall on cell edges. */
    int n = 512;
    double d = 2.5e-6, lam = 700e-9, A = 0.5e-3, x0 = -(n / 2 - 0.5) * d;
    double *t1 = malloc(2 * (size_t)n * sizeof *t1), *t2 = malloc(2 * (size_t)n * n * sizeof *t2);
    square_mask(n, d, A / 2, x0, t1, t2);
    alf_asm_desc ad = {n, n, d, d, x0, x0, lam, ALF_ASM_EXACT, 0, 0};
    alf_asm *a, *f, *sep;
    alf_error e;
    double t0 = now();
    alf_asm_create(&ad, &a, &e);
    double t1s = now();
    alf_asm_propagate(a, t2, 0.01, &e);
    double t2s = now();
    alf_asm_info info;
    alf_asm_get_info(a, &info);
    double e10 = asm_err(a, &ad, lam, A, 0.01, 0.6e-3);
    check_le("ASM exact 512^2 @ 2.5 um, square at 10 mm vs Fresnel: err/peak", e10, 1e-2);
    printf("     band limit %.3g 1/m, %.1f%% of bins kept\n", info.fx_limit, 100 * info.kept);
    printf("TIME ASM create %.3g s, propagate 1024^2 FFTs %.3g s\n", t1s - t0, t2s - t1s);

    double rs_asm, rs_fr;
    asm_vs_rs(a, &ad, A, &rs_asm, &rs_fr);
    printf("     vs Rayleigh-Sommerfeld on 12 points: ASM exact %.3e, Fresnel reference %.3e of peak\n",
           rs_asm, rs_fr);
    check_le("ASM exact 512^2 vs Rayleigh-Sommerfeld, 12 points to 0.6 mm: |d|/peak", rs_asm, 3e-3);
    int gi = 100, gj = 300;
    double gx = x0 + gi * d, gy = x0 + gj * d;
    const double *irr = alf_asm_irradiance(a);
    double mid = 0.25 * (irr[gj * n + gi] + irr[gj * n + gi + 1] + irr[(gj + 1) * n + gi] +
                         irr[(gj + 1) * n + gi + 1]);
    check_near("ASM sample: bilinear at a cell centre is the mean of 4", alf_asm_sample(a, gx + d / 2, gy + d / 2),
               mid, 1e-15);

    /* Fresnel transfer function: the 2D and separable runs must agree, the
     * 2D transfer function and its band limit being separable. */
    ad.transfer = ALF_ASM_FRESNEL;
    alf_asm_create(&ad, &f, &e);
    alf_asm_propagate(f, t2, 0.01, &e);
    double ef = asm_err(f, &ad, lam, A, 0.01, 0.6e-3);
    check_le("ASM Fresnel-TF 512^2, square at 10 mm vs Fresnel: err/peak", ef, 1e-2);
    ad.separable = 1;
    alf_asm_create(&ad, &sep, &e);
    t0 = now();
    alf_asm_propagate_separable(sep, t1, t1, 0.01, &e);
    double tsep = now() - t0;
    const double *Is = alf_asm_irradiance(sep), *If = alf_asm_irradiance(f);
    double worst = 0, peak = 0;
    for (size_t i = 0; i < (size_t)n * n; i++) {
        peak = fmax(peak, If[i]);
        worst = fmax(worst, fabs(If[i] - Is[i]));
    }
    check_le("ASM Fresnel-TF: separable 1D vs 2D: |d|/peak", worst / peak, 1e-10);
    printf("TIME ASM separable 2 x 1024-point FFTs + 512^2 outer product %.3g s\n", tsep);
    /* Exact TF: the separable run leaves out the cross term of the square root. */
    alf_asm_destroy(sep);
    ad.transfer = ALF_ASM_EXACT;
    alf_asm_create(&ad, &sep, &e);
    alf_asm_propagate_separable(sep, t1, t1, 0.01, &e);
    Is = alf_asm_irradiance(sep);
    const double *Ia = alf_asm_irradiance(a);
    worst = 0;
    for (size_t i = 0; i < (size_t)n * n; i++) worst = fmax(worst, fabs(Ia[i] - Is[i]));
    printf("     ASM exact-TF: separable vs 2D differ by %.3e of peak (non-paraxial cross term)\n", worst / peak);
    double es = asm_err(sep, &ad, lam, A, 0.01, 0.6e-3);
    check_le("ASM exact-TF separable, square at 10 mm vs Fresnel: err/peak", es, 1e-2);
    alf_asm_destroy(sep);
    alf_asm_destroy(f);
    ad.separable = 0;

    /* What the band limit buys: at 0.1 m the sampled transfer function
     * aliases beyond 1/(2 du lambda Z) = 1.8e4 1/m; cut there, the same grid
     * still matches the reference. */
    alf_asm_propagate(a, t2, 0.1, &e);
    double ebl = asm_err(a, &ad, lam, A, 0.1, 0.6e-3);
    ad.no_band_limit = 1;
    alf_asm *nb;
    alf_result rb = alf_asm_create(&ad, &nb, &e);
    if (rb == ALF_OK) rb = alf_asm_propagate(nb, t2, 0.1, &e);
    double enb = rb == ALF_OK ? asm_err(nb, &ad, lam, A, 0.1, 0.6e-3) : NAN;
    ad.no_band_limit = 0;
    alf_asm_destroy(nb);
    printf("     0.1 m: err/peak %.3e band-limited, %.3e without the band limit\n", ebl, enb);
    check_le("ASM 512^2 at 0.1 m, band-limited vs Fresnel: err/peak", ebl, 1e-2);
    check_true("ASM 512^2 at 0.1 m without the band limit aliases: err/peak > 0.1", enb > 0.1,
               "plain ASM, same grid");

    /* The known failure: the same grid at 3 m. The pattern (first zero at
     * 4.2 mm) is wider than the window and the band limit (1/(2 du lambda Z)
     * = 610 1/m) cuts inside the main lobe of the spectrum (2000 1/m): the
     * field left is badly wrong. A stability chart plots this error. */
    alf_result r3 = alf_asm_propagate(a, t2, 3.0, &e);
    alf_asm_get_info(a, &info);
    /* A failed propagation would leave the 10 mm field and fake a large error. */
    double e3 = r3 == ALF_OK && info.z == 3.0 ? asm_err(a, &ad, lam, A, 3.0, 0.6e-3) : NAN;
    printf("     3 m: err/peak %.3g, band limit %.3g 1/m, %.4f%% of bins kept\n", e3, info.fx_limit,
           100 * info.kept);
    check_true("ASM 512^2 at 3 m fails: err/peak > 0.1", e3 > 0.1, "the window and band limit are too small");
    alf_asm_destroy(a);
    free(t1);
    free(t2);
}

int main(void)
{
    double t0 = now();
    void (*tests[])(void) = {test_bad_params, test_pinholes, test_gaussian, test_fraunhofer,
                             test_fresnel_square, test_brute_vs_separable, test_table, test_asm};
    const char *names[] = {"bad params", "pinholes", "gaussian", "fraunhofer", "fresnel", "brute",
                           "table", "asm"};
    for (int i = 0; i < 8; i++) {
        double t = now();
        tests[i]();
        printf("TIME section %s %.2f s\n", names[i], now() - t);
    }
    printf("TIME test_peers total %.2f s\n", now() - t0);
    return check_summary("test_peers");
}
