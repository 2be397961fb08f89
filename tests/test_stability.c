/* test_stability.c - where each method fails. Every case pushes a method
 * past its limit, asserts that it fails there, and asserts that the renderer
 * notices: the planner's flag, its corrected choice, or a method's warning. */
#include "alf.h"
#include "check.h"
#include "eng_scene.h"
#include "peers.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define MM 1e-3
#define NM 1e-9
#define DEG (M_PI / 180)

static alf_gather *square(double a, double lambda, double Z, double half, int samples)
{
    alf_gather_desc d = {0};
    d.occ.u[0] = 1, d.occ.v[1] = 1;
    d.occ.x = d.occ.y = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = a};
    d.src = (alf_source){.kind = ALF_SOURCE_PLANE, .dir = {0, 0, 1}};
    d.lambda = lambda;
    d.method = ALF_METHOD_SEPARABLE;
    d.samples = samples;
    d.receivers.lo[0] = -half, d.receivers.hi[0] = half;
    d.receivers.lo[2] = d.receivers.hi[2] = Z;
    alf_gather *g;
    alf_error e;
    if (alf_gather_create(&d, &g, &e)) {
        printf("gather: %s\n", e.msg);
        exit(1);
    }
    return g;
}

/* Max error / peak and min / peak of Ix over [-half, half] against Fresnel integrals. */
static double profile(alf_gather *g, double a, double lambda, double Z, double half, double *minrel)
{
    alf_slit s = {0, a};
    double peak = 0, err = 0, mn = 0;
    for (int i = 0; i <= 1200; i++) {
        double X = -half + 2 * half * i / 1200, ref = alf_ref_slits_1d(&s, 1, lambda, Z, 0, 0, 0, X);
        double v = alf_gather_axis(g, 0, X, Z);
        peak = fmax(peak, ref);
        err = fmax(err, fabs(v - ref));
        mn = fmin(mn, v);
    }
    if (minrel) *minrel = mn / peak;
    return err / peak;
}

static void undersampled(void)
{
    double a = 0.5 * MM, lam = 700 * NM, Z = 10 * MM, half = 0.6 * MM, mn, mn2;
    alf_gather *g = square(a, lam, Z, half, 0);
    int nyq = alf_gather_get_plan(g)->x.nyquist;
    double good = profile(g, a, lam, Z, half, &mn);
    alf_gather_destroy(g);
    g = square(a, lam, Z, half, nyq / 4);
    double bad = profile(g, a, lam, Z, half, &mn2);
    int flag = alf_gather_get_plan(g)->undersampled;
    alf_gather_destroy(g);
    printf("     square 10 mm: planner %.1e of peak (min %.1e); Nyquist/4 %.1e (min %.1e)\n", good, mn, bad, mn2);
    check_report(bad > 1e-2 && mn2 < -1e-3, "under-sampled gather aliases, irradiance negative",
                 "error %.2e > 1e-2, min %.2e < -1e-3 of peak", bad, mn2);
    check_report(flag && good <= 1e-3 && mn >= -1e-4, "planner flags it; its own choice is sound",
                 "flagged %d; planner error %.2e, min %.2e >= -1e-4", flag, good, mn);
}

static void near_zone(void)
{
    /* the 10 mm plan's sample count used at 0.5 mm (Fresnel number 714) */
    double a = 0.5 * MM, lam = 700 * NM, half = 0.3 * MM;
    alf_gather *g = square(a, lam, 10 * MM, half, 0);
    int m10 = alf_gather_get_plan(g)->x.samples;
    alf_gather_destroy(g);
    g = square(a, lam, 0.5 * MM, half, m10);
    double fixed = profile(g, a, lam, 0.5 * MM, half, NULL);
    int flag = alf_gather_get_plan(g)->undersampled;
    alf_gather_destroy(g);
    g = square(a, lam, 0.5 * MM, half, 0);
    int m05 = alf_gather_get_plan(g)->x.samples;
    double planned = profile(g, a, lam, 0.5 * MM, half, NULL);
    alf_gather_destroy(g);
    check_report(fixed > 1e-2, "near zone 0.5 mm at the 10 mm sample count fails", "%d samples: error %.2e > 1e-2",
                 m10, fixed);
    check_report(flag && m05 > 4 * m10 && planned <= 1e-3, "planner flags it and scales samples with 1/Z",
                 "flagged %d; %d samples, error %.2e <= 1e-3", flag, m05, planned);
}

static void paraxial(void)
{
    double A = 0.035 * MM, sep = 0.2 * MM, lam = 550 * NM, Z = 1.0;
    alf_rect2 r[2] = {{-0.5 * sep, 0, A, A}, {0.5 * sep, 0, A, A}};
    double peak = alf_ref_rs(r, 2, lam, 0, 0, 0, 0, 0, Z, 0);
    double lim[2] = {0.25 * DEG, 20 * DEG}, err[2];
    int flag[2];
    for (int c = 0; c < 2; c++) {
        alf_gather_desc d = {0};
        d.occ.u[0] = 1, d.occ.v[1] = 1;
        d.occ.x = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = A, .count = 2, .separation = sep};
        d.occ.y = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = A};
        d.src = (alf_source){.kind = ALF_SOURCE_PLANE, .dir = {0, 0, 1}};
        d.lambda = lam;
        d.method = ALF_METHOD_SEPARABLE;
        d.tol = 1e-3;
        d.receivers.hi[0] = Z * tan(lim[c]);
        d.receivers.lo[2] = d.receivers.hi[2] = Z;
        alf_gather *g;
        alf_error e;
        if (alf_gather_create(&d, &g, &e)) exit(1);
        flag[c] = alf_gather_get_plan(g)->beyond_paraxial;
        err[c] = 0;
        for (int i = 0; i <= 800; i++) {
            double X = d.receivers.hi[0] * i / 800;
            err[c] = fmax(err[c], fabs(alf_gather_irradiance_local(g, X, 0, Z) - alf_ref_rs(r, 2, lam, 0, 0, 0, X, 0, Z, 0)) / peak);
        }
        alf_gather_destroy(g);
    }
    check_report(err[1] > 1e-3 && flag[1], "Young's to 20 deg departs from Rayleigh-Sommerfeld, flagged",
                 "error %.2e > 1e-3, beyond_paraxial %d", err[1], flag[1]);
    check_report(err[0] <= 1e-3 && !flag[0], "Young's to 0.25 deg within 1e-3, not flagged", "error %.2e, flag %d",
                 err[0], flag[0]);
}

/* The box room's light: a point source 50 m away, 15 degrees off the
 * aperture's normal. Paraxial about the normal, the gather is not the
 * physics on the lit spot; the planner must say so. */
static void tilted_source(void)
{
    double A = 1 * MM, lam = 550 * NM, Z = 20 * MM, t = 15 * DEG, zs = 50 * cos(t), xs = -50 * sin(t);
    alf_gather_desc d = {0};
    d.occ.u[0] = 1, d.occ.v[1] = 1;
    d.occ.x = d.occ.y = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = A};
    d.src = (alf_source){.kind = ALF_SOURCE_POINT, .pos = {xs, 0, -zs}};
    d.lambda = lam;
    d.method = ALF_METHOD_SEPARABLE;
    double c = Z * tan(t);
    d.receivers.lo[0] = c - 0.7 * MM, d.receivers.hi[0] = c + 0.7 * MM;
    d.receivers.lo[1] = -0.7 * MM, d.receivers.hi[1] = 0.7 * MM;
    d.receivers.lo[2] = d.receivers.hi[2] = Z;
    alf_gather *g;
    alf_error e;
    if (alf_gather_create(&d, &g, &e)) exit(1);
    alf_rect2 r = {0, 0, A, A};
    double peak = 0, err = 0;
    for (int i = 0; i <= 40; i++) {
        double X = c - 0.6 * MM + 1.2 * MM * i / 40;
        double rs = alf_ref_rs(&r, 1, lam, xs, 0, zs, X, 0, Z, 0);
        peak = fmax(peak, rs);
        err = fmax(err, fabs(alf_gather_irradiance_local(g, X, 0, Z) - rs));
    }
    int flag = alf_gather_get_plan(g)->beyond_paraxial;
    alf_gather_destroy(g);
    check_report(err / peak > 1e-2 && flag, "source 15 deg off the normal: off Rayleigh-Sommerfeld, flagged",
                 "error %.2e of peak on the lit spot, beyond_paraxial %d", err / peak, flag);
}

/* Float accumulation of a near-zone gather at a large sample count. */
static void precision(void)
{
    double a = 0.5 * MM, lam = 700 * NM, Z = 10 * MM, X = 0.2 * MM;
    int m = 4000000;
    alf_tx_desc td = {.kind = ALF_TX_SLITS, .width = a};
    alf_transformer *t;
    alf_error e;
    alf_transformer_create(&td, lam, &t, &e);
    float sf = 0;
    double sd = 0, h = a / m;
    for (int i = 0; i < m; i++) {
        double x = -0.5 * a + (i + 0.5) * h, v = alf_transformer_eval(t, x, (X - x) / Z) * h;
        sf += (float)v;
        sd += v;
    }
    alf_transformer_destroy(t);
    alf_slit s = {0, a};
    double ref = alf_ref_slits_1d(&s, 1, lam, Z, 0, 0, 0, X);
    double ef = fabs(sf / (lam * Z) - ref) / ref, ed = fabs(sd / (lam * Z) - ref) / ref;
    alf_gather *g = square(a, lam, Z, X, m);
    double eg = fabs(alf_gather_axis(g, 0, X, Z) - ref) / ref;
    alf_gather_destroy(g);
    /* float alone would fail the Fig. 11 bound of the validation (1e-5): the
     * test's own loop, so a measurement to print, not a check on the library */
    printf("     float accumulation at 4e6 samples: float %.2e, double %.2e of I\n", ef, ed);
    check_report(eg <= 1e-8, "the gather accumulates in double", "gather at 4e6 samples: %.2e <= 1e-8", eg);
}

static double asm_error(double Z, int *aliased)
{
    double a = 0.5 * MM, lam = 700 * NM, dx = 2.5e-6;
    int n = 512;
    alf_asm_desc ad = {n, n, dx, dx, -0.5 * n * dx, -0.5 * n * dx, lam, ALF_ASM_EXACT, 1, 0};
    alf_asm *as;
    alf_error e;
    if (alf_asm_create(&ad, &as, &e)) {
        printf("asm: %s\n", e.msg);
        exit(1);
    }
    double *tx = calloc(2 * (size_t)n, sizeof *tx);
    /* edges fall on samples: half weight there, the trapezoid's share */
    for (int i = 0; i < n; i++) {
        double d = fabs(ad.x0 + i * dx) - 0.5 * a;
        tx[2 * i] = d < -1e-12 ? 1 : d < 1e-12 ? 0.5 : 0;
    }
    alf_asm_propagate_separable(as, tx, tx, Z, &e);
    alf_asm_info info;
    alf_asm_get_info(as, &info);
    *aliased = info.aliased;
    alf_slit s = {0, a};
    double peak = 0, err = 0;
    for (int i = 0; i <= 200; i++) {
        double X = -0.3 * MM + 0.6 * MM * i / 200;
        double ref = alf_ref_slits_1d(&s, 1, lam, Z, 0, 0, 0, X) * alf_ref_slits_1d(&s, 1, lam, Z, 0, 0, 0, 0);
        peak = fmax(peak, ref);
        err = fmax(err, fabs(alf_asm_sample(as, X, 0) - ref));
    }
    free(tx);
    alf_asm_destroy(as);
    return err / peak;
}

static void angular_spectrum(void)
{
    int f10, fnear, ffar;
    double e10 = asm_error(10 * MM, &f10), enear = asm_error(0.5 * MM, &fnear), efar = asm_error(3.0, &ffar);
    printf("     angular spectrum, 512 x 2.5 um grid: 0.5 mm %.2e, 10 mm %.2e, 3 m %.2e of peak\n", enear, e10, efar);
    check_report(e10 <= 2e-2 && f10 == 0, "angular spectrum at 10 mm: sound, no warning", "error %.2e, aliased %d", e10, f10);
    check_report(enear > 5e-2 && (fnear & 2), "angular spectrum too near (0.5 mm) fails, warns", "error %.2e, aliased %d",
                 enear, fnear);
    check_report(efar > 0.1 && (ffar & 1), "angular spectrum too far (3 m) fails, warns", "error %.2e, aliased %d",
                 efar, ffar);
}

static void progressive_partial(void)
{
    eng_scene s;
    eng_error e;
    eng_scene_builtin("young", NULL, &s, &e);
    s.render.w = 64, s.render.h = 48;
    eng_accum *a;
    eng_frame *f, *full;
    eng_accum_create(64, 48, &a, &e);
    eng_frame_create(64, 48, 1, &f, &e);
    eng_frame_create(64, 48, 1, &full, &e);
    eng_scene x = s;
    x.render.method = ALF_METHOD_SEPARABLE;
    x.render.levels = 4;
    eng_frame_render(&x, full, &e);
    eng_accum_step(a, &s, 0, 1, f, &e);
    double peak = 0, err = 0;
    for (int k = 0; k < 64 * 48; k++) {
        peak = fmax(peak, full->irr[k]);
        err = fmax(err, fabs(f->irr[k] - full->irr[k]));
    }
    eng_accum_status st = eng_accum_get_status(a);
    check_report(err / peak > 1e-2 && !st.converged && st.level == 1, "partial progressive frame: wrong, and says so",
                 "level %d of %d, error %.2e of peak, converged %d", st.level, st.levels, err / peak, st.converged);
    eng_accum_destroy(a);
    eng_frame_destroy(f);
    eng_frame_destroy(full);
}

int main(void)
{
    undersampled();
    near_zone();
    paraxial();
    tilted_source();
    precision();
    angular_spectrum();
    progressive_partial();
    return check_summary("test_stability");
}
