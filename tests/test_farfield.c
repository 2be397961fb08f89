/* test_farfield.c - the gather's far-field (Fraunhofer) shortcut against the
 * Fresnel-integral reference (alf_ref_slits_1d, which knows nothing of the
 * ALF path): where the planner takes it, what it costs in accuracy, that its
 * bound holds and is not vacuous, and where it must not be used. */
#include "alf.h"
#include "check.h"
#include "internal.h"   /* the far-field table and the sum over samples, for section 7 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MM 1e-3
#define NM 1e-9
#define NX 2001

/* Slits along x (y open), plane wave tilted by th0 in x, receivers on the
 * plane Z over [X0, X1]. */
typedef struct setup {
    alf_tx_kind kind;
    double width, sep, pitch, duty;
    int count;
    double lambda, th0, X0, X1, Z0, Z1;
    double modulation, focal;   /* SIN_GRATING, LENS */
    double center;              /* the pattern's offset along x */
} setup;

static alf_gather_desc desc_of(const setup *s, alf_method m, double tol, int far)
{
    alf_gather_desc d = {0};
    d.occ.u[0] = 1;
    d.occ.v[1] = 1;
    d.occ.x.kind = s->kind;
    d.occ.x.width = s->width;
    d.occ.x.separation = s->sep;
    d.occ.x.count = s->count;
    d.occ.x.pitch = s->pitch;
    d.occ.x.duty = s->duty;
    d.occ.x.modulation = s->modulation;
    d.occ.x.focal = s->focal;
    d.occ.x.center = s->center;
    d.occ.y.kind = ALF_TX_OPEN;
    d.src.kind = ALF_SOURCE_PLANE;
    d.src.dir[0] = s->th0;
    d.src.dir[2] = 1;
    d.lambda = s->lambda;
    d.method = m;
    d.tol = tol;
    d.far_field = far;
    d.receivers.lo[0] = s->X0, d.receivers.hi[0] = s->X1;
    d.receivers.lo[2] = s->Z0, d.receivers.hi[2] = s->Z1 > s->Z0 ? s->Z1 : s->Z0;
    return d;
}

/* A gather every check here needs: if it cannot be made, that is the
 * failure to report, and nothing after it can run. */
static alf_gather *make(const alf_gather_desc *d)
{
    alf_gather *g = NULL;
    alf_error e;
    if (alf_gather_create(d, &g, &e) != ALF_OK) {
        check_true("gather created", 0, e.msg);
        exit(check_summary("test_farfield"));
    }
    return g;
}

/* The slits of the setup as the reference wants them. */
static int slits_of(const setup *s, alf_slit *sl, int max)
{
    int n = 1;
    double w = s->width, step = 0;
    if (s->kind == ALF_TX_SLITS) {
        n = s->count > 1 ? s->count : 1;
        step = s->sep;
    } else {
        n = (int)floor(s->width / s->pitch + 1e-9);
        w = s->duty * s->pitch;
        step = s->pitch;
    }
    if (n > max) n = max;
    for (int i = 0; i < n; i++) sl[i] = (alf_slit){s->center + (i - 0.5 * (n - 1)) * step, w};
    return n;
}

static double ref_at(const setup *s, double Z, double X)
{
    alf_slit sl[64];
    int n = slits_of(s, sl, 64);
    return alf_ref_slits_1d(sl, n, s->lambda, Z, 0, 0, s->th0, X);
}

/* Largest |gather - reference| over NX receivers on the plane Z, relative to
 * the reference's peak there (or, with far_peak, to the gather's own peak:
 * the far-field bound is stated relative to the far-field pattern's). */
static double err_vs_ref(const alf_gather *g, const setup *s, double Z, int far_peak)
{
    double worst = 0, pr = 0, pg = 0;
    for (int i = 0; i < NX; i++) {
        double X = s->X0 + (s->X1 - s->X0) * i / (NX - 1), a = alf_gather_axis(g, 0, X, Z), b = ref_at(s, Z, X);
        worst = fmax(worst, fabs(a - b));
        pr = fmax(pr, b);
        pg = fmax(pg, a);
    }
    return worst / (far_peak ? pg : pr);
}

/* Half the pattern's span D/2, for N_F = (D/2)^2 / (lambda Z). */
static double half_span(const setup *s)
{
    if (s->kind == ALF_TX_SIN_GRATING || s->kind == ALF_TX_LENS) return 0.5 * s->width;
    alf_slit sl[64];
    int n = slits_of(s, sl, 64);
    return 0.5 * (sl[n - 1].center - sl[0].center + sl[0].width);
}

/* A setup at Fresnel number nf, receivers over `lobes` far-field lobes of
 * width lambda/feature either side of the beam's centre. */
static setup at_fresnel(setup s, double nf, double feature, double lobes)
{
    double h = half_span(&s);
    s.Z0 = s.Z1 = h * h / (s.lambda * nf);
    double c = s.center + s.th0 * s.Z0, w = lobes * s.lambda * s.Z0 / feature;
    s.X0 = c - w, s.X1 = c + w;
    return s;
}

static const setup SLIT = {.kind = ALF_TX_SLITS, .width = 0.1 * MM, .count = 1, .lambda = 500 * NM};
static const setup YOUNG = {.kind = ALF_TX_SLITS, .width = 0.035 * MM, .sep = 0.2 * MM, .count = 2, .lambda = 550 * NM};
static const setup GRATING = {.kind = ALF_TX_BIN_GRATING, .width = 0.5 * MM, .pitch = 0.05 * MM, .duty = 0.3,
                              .lambda = 600 * NM};

/* ------------------------------------------- 1. the planner takes it */

static void auto_case(const char *name, setup s, double nf, double feature, double lobes, double tol)
{
    s = at_fresnel(s, nf, feature, lobes);
    alf_gather_desc d = desc_of(&s, ALF_METHOD_SEPARABLE, tol, 0);
    alf_gather *g = make(&d);
    const alf_plan *p = alf_gather_get_plan(g);
    double e = err_vs_ref(g, &s, s.Z0, 0);
    /* alf_gather_irradiance_local goes through it too (y is open: Iy = 1) */
    double X = 0.3 * s.X0 + 0.7 * s.X1, d3 = fabs(alf_gather_irradiance_local(g, X, 0, s.Z0) - alf_gather_axis(g, 0, X, s.Z0));
    char msg[256], lab[128];
    snprintf(msg, sizeof msg, "far_field %d, N_F %.3g, bound %.2e, %d nodes, 3D - axis %.1e", p->x.far_field,
             p->x.fresnel_number, p->x.far_field_error, p->x.table_n, d3);
    snprintf(lab, sizeof lab, "1 %s: auto takes the far field", name);
    check_true(lab, p->x.far_field == 1 && p->x.table_nz == 1 && p->x.table_n > 0 && d3 == 0 &&
                        p->x.far == ALF_FAR_TAKEN && p->x.far_why == ALF_FAR_WHY_NONE && !p->far_field_forced,
               msg);
    snprintf(lab, sizeof lab, "1 %s: vs Fresnel integrals / peak (tol %.0e)", name, tol);
    check_le(lab, e, tol);
    alf_gather_destroy(g);
}

static void test_auto(void)
{
    setup tilt = SLIT, ytilt = YOUNG;
    tilt.th0 = 3e-3;
    ytilt.th0 = -2e-3;
    auto_case("slit N_F 1e-3", SLIT, 1e-3, SLIT.width, 6, 1e-4);
    auto_case("slit N_F 1e-2 tol 1e-3", SLIT, 1e-2, SLIT.width, 6, 1e-3);
    auto_case("slit N_F 3e-3 tilted 3 mrad", tilt, 3e-3, SLIT.width, 6, 1e-4);
    auto_case("Young N_F 5e-3", YOUNG, 5e-3, YOUNG.width, 2, 1e-4);
    auto_case("Young N_F 1e-2 tilted -2 mrad", ytilt, 1e-2, YOUNG.width, 2, 2e-4);
    auto_case("grating N_F 2e-3", GRATING, 2e-3, GRATING.pitch, 3.5, 1e-4);

    /* receivers over a range of Z: the 1D table replaces the X x 1/Z one */
    setup s = at_fresnel(SLIT, 2e-3, SLIT.width, 6);
    s.Z1 = 3 * s.Z0;
    alf_gather_desc d = desc_of(&s, ALF_METHOD_TABLE, 1e-4, 0);
    alf_gather *g = make(&d);
    const alf_plan *p = alf_gather_get_plan(g);
    double worst = 0;
    for (int k = 0; k < 5; k++) {
        double Z = s.Z0 + (s.Z1 - s.Z0) * k / 4;
        worst = fmax(worst, err_vs_ref(g, &s, Z, 0));
    }
    char msg[160];
    snprintf(msg, sizeof msg, "far_field %d, %d x %d nodes", p->x.far_field, p->x.table_n, p->x.table_nz);
    check_true("1 slit Z in [Z0, 3 Z0], table method: far field", p->x.far_field == 1 && p->x.table_nz == 1, msg);
    check_le("1 slit Z in [Z0, 3 Z0]: vs Fresnel / peak, 5 planes", worst, 1e-4);
    alf_gather_destroy(g);
}

/* ------------------------------------- 2. the bound holds, and is real */

static void test_bound(void)
{
    const double nfs[] = {0.01, 0.03, 0.1, 0.2};
    /* tol well below the bound, so that what is measured is the far field's
     * own error (the grating's many intervals make 1e-5 slow: 1e-4 from 0.03) */
    struct { const char *name; setup s; double feature, lobes, tol, nf_min; } cases[] = {
        {"slit", SLIT, SLIT.width, 6, 1e-5, 0},
        {"slit tilted 5 mrad", SLIT, SLIT.width, 6, 1e-5, 0},
        {"Young", YOUNG, YOUNG.width, 2, 1e-5, 0},
        {"grating 10 x 0.015 mm", GRATING, GRATING.pitch, 3.5, 1e-4, 0.03},
    };
    cases[1].s.th0 = 5e-3;
    double lo = INFINITY, hi = 0;
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++)
        for (size_t k = 0; k < sizeof nfs / sizeof nfs[0]; k++) {
            if (nfs[k] < cases[c].nf_min) continue;
            setup s = at_fresnel(cases[c].s, nfs[k], cases[c].feature, cases[c].lobes);
            alf_gather_desc d = desc_of(&s, ALF_METHOD_SEPARABLE, cases[c].tol, 1);
            alf_gather *g = make(&d);
            const alf_plan *p = alf_gather_get_plan(g);
            double e = err_vs_ref(g, &s, s.Z0, 1), b = p->x.far_field_error;
            char lab[128];
            snprintf(lab, sizeof lab, "2 %s N_F %.2g: measured <= bound (ratio %.2f)", cases[c].name,
                     p->x.fresnel_number, e / b);
            check_report(p->x.far_field == 1 && e <= b, lab, "%.3e <= %.3e", e, b);
            /* the README: "measured errors are 0.50-0.57 of the bound from
             * N_F 0.01 to 0.2" - at the two digits it prints */
            snprintf(lab, sizeof lab, "2 %s N_F %.2g: measured / bound in the README's 0.50-0.57", cases[c].name,
                     p->x.fresnel_number);
            check_report(e / b >= 0.495 && e / b < 0.575, lab, "%.4f in [0.495, 0.575)", e / b);
            lo = fmin(lo, e / b), hi = fmax(hi, e / b);
            alf_gather_destroy(g);
        }
    printf("     measured / bound over all cases: %.4f .. %.4f\n", lo, hi);
}

/* ---------------------------------------------- 3. pushed past its limit */

static void test_beyond(void)
{
    setup s = at_fresnel(SLIT, 0.5, SLIT.width, 6);
    double tol = 1e-3;
    alf_gather_desc d = desc_of(&s, ALF_METHOD_SEPARABLE, tol, 1);
    alf_gather *g = make(&d);
    const alf_plan *p = alf_gather_get_plan(g);
    double e = err_vs_ref(g, &s, s.Z0, 0);
    printf("     forced: %s\n", p->reason);
    check_report(e > 30 * tol, "3 forced far field at N_F 0.5: error / peak vs Fresnel", "%.3e > 30 tol = %.1e", e,
                 30 * tol);
    check_true("3 forced: plan flags far_field_beyond and says why",
               p->x.far_field == 1 && p->far_field_beyond && p->x.far == ALF_FAR_FORCED_BEYOND &&
                   p->x.far_field_error > fmax(tol, 1e-3),
               p->reason);
    alf_gather_destroy(g);

    d.far_field = 0;
    g = make(&d);
    p = alf_gather_get_plan(g);
    e = err_vs_ref(g, &s, s.Z0, 0);
    char msg[160];
    snprintf(msg, sizeof msg, "far_field %d, beyond %d, N_F %.3g, bound %.2g", p->x.far_field, p->far_field_beyond,
             p->x.fresnel_number, p->x.far_field_error);
    check_true("3 auto at N_F 0.5 declines the far field", p->x.far_field == 0 && !p->far_field_beyond &&
                   p->x.far == ALF_FAR_DECLINED && p->x.far_why == ALF_FAR_WHY_BOUND &&
                   fabs(p->x.fresnel_number - 0.5) < 5e-4, msg);
    check_le("3 auto at N_F 0.5: error / peak vs Fresnel", e, tol);
    alf_gather_destroy(g);
}

/* ----------------------------------------------- 4. where it is never used */

static int same_bits(const alf_gather *a, const alf_gather *b, const setup *s, int use3d)
{
    for (int i = 0; i < 257; i++) {
        double X = s->X0 + (s->X1 - s->X0) * i / 256;
        double va = use3d ? alf_gather_irradiance_local(a, X, 0, s->Z0) : alf_gather_axis(a, 0, X, s->Z0);
        double vb = use3d ? alf_gather_irradiance_local(b, X, 0, s->Z0) : alf_gather_axis(b, 0, X, s->Z0);
        if (memcmp(&va, &vb, sizeof va)) return 0;
    }
    return 1;
}

static void test_never(void)
{
    setup s = at_fresnel(SLIT, 1e-3, SLIT.width, 6);
    struct { const char *name; alf_method m; int levels, point; } cases[] = {
        {"brute", ALF_METHOD_BRUTE, 0, 0},
        {"levels 3", ALF_METHOD_SEPARABLE, 3, 0},
        {"point source", ALF_METHOD_SEPARABLE, 0, 1},
        {"point source, table", ALF_METHOD_TABLE, 0, 1},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        alf_gather *g[3];
        for (int f = -1; f <= 1; f++) {
            alf_gather_desc d = desc_of(&s, cases[c].m, 1e-4, f);
            d.levels = cases[c].levels;
            if (cases[c].point) {
                d.src.kind = ALF_SOURCE_POINT;
                d.src.pos[2] = -1e3;
            }
            g[f + 1] = make(&d);
        }
        const alf_plan *pa = alf_gather_get_plan(g[1]), *pf = alf_gather_get_plan(g[2]);
        char lab[128], msg[160];
        snprintf(lab, sizeof lab, "4 %s: neither auto nor forced takes it", cases[c].name);
        snprintf(msg, sizeof msg, "auto %d, forced %d, N_F %.3g", pa->x.far_field, pf->x.far_field, pa->x.fresnel_number);
        check_true(lab, pa->x.far_field == 0 && pf->x.far_field == 0 && !pf->far_field_beyond, msg);
        snprintf(lab, sizeof lab, "4 %s: auto and forced equal never, bit for bit", cases[c].name);
        check_true(lab, same_bits(g[0], g[1], &s, 1) && same_bits(g[0], g[2], &s, 1), "257 receivers");
        for (int f = 0; f < 3; f++) alf_gather_destroy(g[f]);
    }
    /* where auto declines, the gather is the one it always was */
    setup n = at_fresnel(YOUNG, 0.05, YOUNG.width, 2);
    alf_gather_desc d = desc_of(&n, ALF_METHOD_SEPARABLE, 1e-4, 0);
    alf_gather *a = make(&d);
    d.far_field = -1;
    alf_gather *b = make(&d);
    check_true("4 Young N_F 0.05: auto declines, equals never bit for bit",
               alf_gather_get_plan(a)->x.far_field == 0 && same_bits(a, b, &n, 0), alf_gather_get_plan(a)->reason);
    alf_gather_destroy(a);
    alf_gather_destroy(b);
    /* a borrowed transformer: t unknown here, so no bound and no auto */
    alf_transformer *t;
    alf_error e;
    if (alf_transformer_create(&(alf_tx_desc){.kind = ALF_TX_SLITS, .width = SLIT.width}, SLIT.lambda, &t, &e)) {
        printf("transformer: %s\n", e.msg);
        exit(1);
    }
    d = desc_of(&s, ALF_METHOD_SEPARABLE, 1e-4, 0);
    d.tx = t;
    a = make(&d);
    char msg[160];
    snprintf(msg, sizeof msg, "far_field %d, bound %g", alf_gather_get_plan(a)->x.far_field,
             alf_gather_get_plan(a)->x.far_field_error);
    check_true("4 borrowed transformer: bound unknown, auto declines",
               alf_gather_get_plan(a)->x.far_field == 0 && isinf(alf_gather_get_plan(a)->x.far_field_error), msg);
    alf_gather_destroy(a);
    alf_transformer_destroy(t);
}

/* ------------------------------------ 5. shortcut vs the full gather */

static void test_consistency(void)
{
    /* a sinusoidal grating (t >= 0, even: second order) and two lenses
     * beside the slit: a weak one (Z < 2 f: the aperture's form at
     * 1/Z - 1/f, second order) and a strong one seen from 13 f (its chirp
     * kept in t: complex, the first-order bound in 1/Z) */
    setup sg = {.kind = ALF_TX_SIN_GRATING, .width = 0.5 * MM, .pitch = 0.05 * MM, .lambda = 600 * NM, .modulation = 0.8};
    setup ln = {.kind = ALF_TX_LENS, .width = 0.2 * MM, .lambda = 500 * NM, .focal = 10.0};
    setup ls = ln;
    ls.focal = 0.05;
    struct { const char *name; setup s; double nf, feature, lobes; int lens_form; } cases[] = {
        {"slit", SLIT, 1e-3, SLIT.width, 6, -1},
        {"slit", SLIT, 1e-2, SLIT.width, 6, -1},
        {"slit", SLIT, 0.1, SLIT.width, 6, -1},
        {"sin grating m 0.8", sg, 0.03, sg.pitch, 1.5, -1},
        {"lens f 10 m", ln, 0.03, ln.width, 4, 1},
        {"lens f 0.05 m", ls, 0.03, ls.width, 4, 0},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        setup s = at_fresnel(cases[k].s, cases[k].nf, cases[k].feature, cases[k].lobes);
        double tol = 1e-5;
        alf_gather_desc d = desc_of(&s, ALF_METHOD_SEPARABLE, tol, 1);
        alf_gather *f = make(&d);
        d.far_field = -1;
        alf_gather *n = make(&d);
        double worst = 0, pk = 0;
        for (int i = 0; i < NX; i++) {
            double X = s.X0 + (s.X1 - s.X0) * i / (NX - 1), a = alf_gather_axis(f, 0, X, s.Z0);
            worst = fmax(worst, fabs(a - alf_gather_axis(n, 0, X, s.Z0)));
            pk = fmax(pk, a);
        }
        double b = alf_gather_get_plan(f)->x.far_field_error;
        char lab[128];
        snprintf(lab, sizeof lab, "5 %s N_F %.0e: |far - separable| / peak <= bound + tol", cases[k].name,
                 cases[k].nf);
        check_report(alf_gather_get_plan(f)->x.far_field == 1 && worst / pk <= b + tol, lab, "%.3e <= %.3e + %.0e",
                     worst / pk, b, tol);
        if (cases[k].lens_form >= 0) {
            int lf = alf_gather_get_plan(f)->x.far_lens_form;
            snprintf(lab, sizeof lab, "5 %s at Z = %.3g f: the %s form", cases[k].name, s.Z0 / s.focal,
                     cases[k].lens_form ? "aperture's" : "chirp's");
            check_report(lf == cases[k].lens_form, lab, "N_F %.3g, bound %.3g", alf_gather_get_plan(f)->x.fresnel_number, b);
        }
        alf_gather_destroy(f);
        alf_gather_destroy(n);
    }
}

/* ------------------------------------------- 6. behind a lens, near focus */

static double sinc(double u) { return u == 0 ? 1 : sin(3.14159265358979323846 * u) / (3.14159265358979323846 * u); }

/* Fresnel-integral irradiance behind a thin lens, independent of the ALF
 * path: the lens's chirp and propagation's leave U ~ Int_{-a/2}^{a/2}
 * exp(i pi kap y^2/lambda - i 2 pi th y/lambda) dy, kap = 1/Z - 1/f,
 * th = (X - c)/Z - theta0, y = x - c; completing the square (|kap|: the
 * sign conjugates U and mirrors y), I = |dC + i dS|^2 / (2 |kap| Z) at
 * w = sqrt(2 |kap|/lambda) (y - th/|kap|); at kap = 0 Fraunhofer,
 * a^2 sinc^2(a th/lambda)/(lambda Z). */
static double ref_lens(const setup *s, double Z, double X)
{
    double a = s->width, l = s->lambda, kap = fabs(1 / Z - 1 / s->focal), th = (X - s->center) / Z - s->th0;
    if (kap == 0) return pow(a * sinc(a * th / l), 2) / (l * Z);
    double sc = sqrt(2 * kap / l), yc = th / kap, c0, s0, c1, s1;
    alf_fresnel(sc * (-0.5 * a - yc), &c0, &s0);
    alf_fresnel(sc * (0.5 * a - yc), &c1, &s1);
    return ((c1 - c0) * (c1 - c0) + (s1 - s0) * (s1 - s0)) / (2 * kap * Z);
}

/* Largest |g - r| / peak over NX receivers on the plane Z, r the lens
 * reference (ref 0: sinc^2 always, 1: ref_lens) or the gather h; the peak
 * is g's own (the far-field bound is relative to the pattern's). */
static double lens_err(const alf_gather *g, const alf_gather *h, const setup *s, double Z, int fraunhofer)
{
    double worst = 0, pk = 0;
    for (int i = 0; i < NX; i++) {
        double X = s->X0 + (s->X1 - s->X0) * i / (NX - 1), a = alf_gather_axis(g, 0, X, Z);
        double th = (X - s->center) / Z - s->th0, F = pow(s->width * sinc(s->width * th / s->lambda), 2) / (s->lambda * Z);
        double r = h ? alf_gather_axis(h, 0, X, Z) : fraunhofer ? F : ref_lens(s, Z, X);
        worst = fmax(worst, fabs(a - r));
        pk = fmax(pk, a);
    }
    return worst / pk;
}

/* The engine's lens scene (engine/eng_frame.c edge_row): f 18 mm at F/5.6,
 * receivers on Z = f over X in [-R, R], R = 80 lambda f/a (its sensor is
 * narrower), n = 2R/h + 1 of them at h = lambda f/(8 a). */
static setup lens_scene(double lambda, double center, double th0, long *count)
{
    setup s = {.kind = ALF_TX_LENS, .focal = 18 * MM, .width = 18 * MM / 5.6, .lambda = lambda, .center = center,
               .th0 = th0};
    double z0 = lambda * s.focal / s.width, R = 80 * z0, c = center + th0 * s.focal;
    s.X0 = c - R, s.X1 = c + R, s.Z0 = s.Z1 = s.focal;
    *count = (long)ceil(2 * R / (z0 / 8)) + 1;
    return s;
}

/* |1/Z - 1/f| at which the aperture's real even bound of section 2 is b:
 * phi = pi (a/2)^2 kap / lambda, b ~ 0.1547 phi^2 (var 4/45, dev 4/(9 sqrt 3)). */
static double kap_for(const setup *s, double b)
{
    double phi = sqrt(b / 0.1547);
    return phi * s->lambda / (3.14159265358979323846 * 0.25 * s->width * s->width);
}

static void test_lens_focus(void)
{
    double tol = 1e-4;
    long n;
    /* the reference's own two forms meet: Fresnel at |kap| = 1e-6 /m vs sinc^2 */
    setup s = lens_scene(550 * NM, 0, 0, &n);
    double worst = 0, pk = s.width * s.width / (s.lambda * s.focal);
    for (int i = 0; i < NX; i++) {
        double X = s.X0 + (s.X1 - s.X0) * i / (NX - 1), Z = 1 / (1 / s.focal + 1e-6);
        worst = fmax(worst, fabs(ref_lens(&s, Z, X) - ref_lens(&s, s.focal, X) * s.focal / Z));
    }
    check_le("6 reference: Fresnel form at 1/Z - 1/f = 1e-6/m vs sinc^2 / peak", worst / pk, 1e-6);

    /* (a) at the focal plane: the bound is 0, auto takes it for both methods */
    struct { const char *name; double lambda, center, th0; alf_method m; int counted; } cases[] = {
        {"separable 550 nm", 550 * NM, 0, 0, ALF_METHOD_SEPARABLE, 1},
        {"table 550 nm", 550 * NM, 0, 0, ALF_METHOD_TABLE, 1},
        {"separable 409 nm, count unknown", 409 * NM, 0, 0, ALF_METHOD_SEPARABLE, 0},
        {"separable, lens at 0.25 mm, tilt 2 mrad", 550 * NM, 0.25 * MM, 2e-3, ALF_METHOD_SEPARABLE, 1},
        {"table, lens at -0.1 mm, tilt -1 mrad", 751 * NM, -0.1 * MM, -1e-3, ALF_METHOD_TABLE, 1},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        s = lens_scene(cases[k].lambda, cases[k].center, cases[k].th0, &n);
        alf_gather_desc d = desc_of(&s, cases[k].m, tol, 0);
        d.receiver_count = cases[k].counted ? n : 0;
        alf_gather *g = make(&d);
        d.method = ALF_METHOD_SEPARABLE;
        d.far_field = -1;
        alf_gather *ref = make(&d);
        const alf_plan *p = alf_gather_get_plan(g);
        char lab[128], msg[512];
        if (k == 0) printf("     at focus: %s\n", p->reason);
        snprintf(msg, sizeof msg, "far_field %d, N_F %.3g, bound %.3g, %d nodes, receiver_count %ld (%d samples)",
                 p->x.far_field, p->x.fresnel_number, p->x.far_field_error, p->x.table_n, d.receiver_count,
                 p->x.samples);
        snprintf(lab, sizeof lab, "6a %s: auto takes it at Z = f", cases[k].name);
        check_true(lab, p->x.far_field == 1 && p->x.far_field_error == 0 && p->x.fresnel_number == 0 &&
                            p->x.far == ALF_FAR_TAKEN && p->x.far_lens_form && p->x.far_closed_form,
                   msg);
        snprintf(lab, sizeof lab, "6a %s: vs separable (never) / peak", cases[k].name);
        check_le(lab, lens_err(g, ref, &s, s.focal, 0), tol);
        snprintf(lab, sizeof lab, "6a %s: vs Fraunhofer sinc^2 / peak", cases[k].name);
        check_le(lab, lens_err(g, NULL, &s, s.focal, 1), 0.25 * tol);
        alf_gather_destroy(g);
        alf_gather_destroy(ref);
    }
    /* a table node is one closed-form value, a receiver a sum over the
     * samples: declined only where the nodes outnumber n x samples */
    s = lens_scene(550 * NM, 0, 0, &n);
    alf_gather_desc d = desc_of(&s, ALF_METHOD_SEPARABLE, tol, 0);
    d.receiver_count = 1;
    alf_gather *g = make(&d);
    check_true("6a one receiver: the table costs more, declined",
               alf_gather_get_plan(g)->x.far_field == 0 && alf_gather_get_plan(g)->x.far == ALF_FAR_DECLINED &&
                   alf_gather_get_plan(g)->x.far_why == ALF_FAR_WHY_DEARER && alf_gather_get_plan(g)->receiver_count == 1,
               alf_gather_get_plan(g)->reason);
    alf_gather_destroy(g);

    /* (b) slightly off focus, bound ~ tol/10: before, beyond, and a Z range
     * across the focus whose ends are that far off */
    s = lens_scene(550 * NM, 0, 0, &n);
    double kap = kap_for(&s, 0.1 * tol), f = s.focal;
    struct { const char *name; double z0, z1; } off[] = {
        {"before focus", 1 / (1 / f + kap), 0},
        {"beyond focus", 1 / (1 / f - kap), 0},
        {"Z across the focus", 1 / (1 / f + kap), 1 / (1 / f - kap)},
    };
    for (size_t k = 0; k < sizeof off / sizeof off[0]; k++) {
        setup o = s;
        o.Z0 = off[k].z0, o.Z1 = off[k].z1;
        alf_gather_desc od = desc_of(&o, ALF_METHOD_SEPARABLE, tol, 0);
        od.receiver_count = n;
        g = make(&od);
        const alf_plan *p = alf_gather_get_plan(g);
        double b = p->x.far_field_error, e = 0, eF = 0;
        int planes = o.Z1 > o.Z0 ? 5 : 1;
        for (int i = 0; i < planes; i++) {
            double Z = planes > 1 ? o.Z0 + (o.Z1 - o.Z0) * i / (planes - 1) : o.Z0;
            e = fmax(e, lens_err(g, NULL, &o, Z, 0));
            /* the approximation alone: Fraunhofer's sinc^2 vs Fresnel */
            double w = 0, pk2 = 0;
            for (int j = 0; j < NX; j++) {
                double X = o.X0 + (o.X1 - o.X0) * j / (NX - 1), th = X / Z;
                double F = pow(o.width * sinc(o.width * th / o.lambda), 2) / (o.lambda * Z);
                w = fmax(w, fabs(F - ref_lens(&o, Z, X)));
                pk2 = fmax(pk2, F);
            }
            eF = fmax(eF, w / pk2);
        }
        char lab[128], msg[200];
        snprintf(msg, sizeof msg, "far_field %d, Z - f = %.3g um .. %.3g um, N_F %.3g, bound %.3g", p->x.far_field,
                 (o.Z0 - f) / 1e-6, (fmax(o.Z0, o.Z1) - f) / 1e-6, p->x.fresnel_number, b);
        snprintf(lab, sizeof lab, "6b %s, bound ~ tol/10: auto takes it", off[k].name);
        check_true(lab, p->x.far_field == 1 && b > 0.05 * tol && b <= 0.25 * tol, msg);
        snprintf(lab, sizeof lab, "6b %s: gather vs Fresnel <= bound (ratio %.2f)", off[k].name, e / b);
        check_report(e <= b, lab, "%.3e <= %.3e", e, b);
        snprintf(lab, sizeof lab, "6b %s: sinc^2 alone vs Fresnel <= bound (ratio %.2f)", off[k].name, eF / b);
        check_report(eF <= b && eF >= 0.05 * b, lab, "%.3e <= %.3e", eF, b);
        alf_gather_destroy(g);
    }

    /* (c) well off focus, bound >> tol: auto declines, forced is flagged */
    setup o = s;
    o.Z0 = o.Z1 = 1 / (1 / f + kap_for(&s, 0.05));
    tol = 1e-3;
    alf_gather_desc od = desc_of(&o, ALF_METHOD_SEPARABLE, tol, 1);
    od.receiver_count = n;
    g = make(&od);
    const alf_plan *p = alf_gather_get_plan(g);
    double e = lens_err(g, NULL, &o, o.Z0, 0);
    printf("     forced off focus: %s\n", p->reason);
    char lab[128];
    snprintf(lab, sizeof lab, "6c forced, Z - f = %.3g um: error vs Fresnel", (o.Z0 - f) / 1e-6);
    check_report(e > 10 * tol && e <= p->x.far_field_error, lab, "%.3e > 10 tol = %.0e, <= bound %.3e", e, 10 * tol,
                 p->x.far_field_error);
    check_true("6c forced: far_field_beyond, and the plan says so",
               p->x.far_field == 1 && p->far_field_beyond && p->x.far == ALF_FAR_FORCED_BEYOND &&
                   p->x.far_lens_form,
               "");
    alf_gather_destroy(g);
    od.far_field = 0;
    g = make(&od);
    p = alf_gather_get_plan(g);
    char msg[200];
    snprintf(msg, sizeof msg, "far_field %d, beyond %d, N_F %.3g, bound %.3g", p->x.far_field, p->far_field_beyond,
             p->x.fresnel_number, p->x.far_field_error);
    check_true("6c auto declines", p->x.far_field == 0 && !p->far_field_beyond && p->x.far == ALF_FAR_DECLINED &&
                                       (p->x.far_why == ALF_FAR_WHY_BOUND || p->x.far_why == ALF_FAR_WHY_BOUND_AT_PEAK) &&
                                       p->x.far_lens_form,
               msg);
    double pk3 = 0, w3 = 0;
    for (int i = 0; i < NX; i++) {
        double X = o.X0 + (o.X1 - o.X0) * i / (NX - 1), r = ref_lens(&o, o.Z0, X);
        w3 = fmax(w3, fabs(alf_gather_axis(g, 0, X, o.Z0) - r));
        pk3 = fmax(pk3, r);
    }
    check_le("6c auto: separable vs Fresnel / peak", w3 / pk3, tol);
    alf_gather_destroy(g);
}

/* ------------------------- 7. closed-form nodes: slits and gratings */

/* The transformer the gather makes for the setup's x axis. */
static alf_transformer *tx_of(const setup *s)
{
    alf_gather_desc d = desc_of(s, ALF_METHOD_SEPARABLE, 1e-4, 0);
    alf_transformer *t;
    alf_error e;
    if (alf_transformer_create(&d.occ.x, s->lambda, &t, &e)) {
        check_true("transformer created", 0, e.msg);
        exit(check_summary("test_farfield"));
    }
    return t;
}

/* Largest |closed-form node - sum over g's samples at that node| / peak,
 * every stride-th node of f's table; with g3 (3x the samples of g) the
 * Richardson value (9 S(3M) - S(M))/8, which cancels the midpoint rule's
 * h^2 term where every kink of T in x stays on a cell's edge or centre. */
static double node_err(const alf_gather *f, const alf_gather *g, const alf_gather *g3, int stride, int *checked)
{
    int n;
    double th0, dth, pk = 0, worst = 0;
    const double *tab = alf__gather_far_table(f, 0, &n, &th0, &dth);
    *checked = 0;
    if (!tab) return INFINITY;
    for (int j = 0; j < n; j++) pk = fmax(pk, tab[j]);
    int m = (n + stride - 1) / stride;
#pragma omp parallel for schedule(dynamic, 16) reduction(max : worst)
    for (int q = 0; q < m; q++) {
        int j = q * stride;
        double th = th0 + j * dth, v = alf__gather_far_sum(g, 0, th);
        if (g3) v = (9 * alf__gather_far_sum(g3, 0, th) - v) / 8;
        worst = fmax(worst, fabs(tab[j] - v));
    }
    *checked = m;
    return worst / pk;
}

static void test_closed_form(void)
{
    setup y_off = YOUNG, five = {.kind = ALF_TX_SLITS, .width = 0.02 * MM, .sep = 0.05 * MM, .count = 5, .lambda = 600 * NM};
    setup g_off = GRATING, five_off = five, wavy = {.kind = ALF_TX_SLITS, .width = 0.01 * MM, .sep = 0.1 * MM, .count = 2,
                                                    .lambda = 550 * NM};
    setup fab = {.kind = ALF_TX_BIN_GRATING, .width = 2 * MM, .pitch = 0.1 * MM, .duty = 0.5, .lambda = 550 * NM};
    setup sg = {.kind = ALF_TX_SIN_GRATING, .width = 0.5 * MM, .pitch = 0.05 * MM, .lambda = 600 * NM, .modulation = 0.8,
                .center = -0.04 * MM};
    y_off.center = 0.3 * MM, y_off.th0 = -2e-3;
    five_off.center = -0.11 * MM, five_off.th0 = 1.5e-3;
    /* 0.52 mm of 0.05 mm pitch: the transformer keeps floor(W/p) = 10 whole slits, centred */
    g_off.width = 0.52 * MM, g_off.center = 0.07 * MM, g_off.th0 = 1e-3;
    /* m: cells per unit for the Richardson check (the sinusoid's 10
     * periods across one unit want more) */
    struct { const char *name; setup s; double nf, feature, lobes; int fresnel, m; } cases[] = {
        {"single slit", SLIT, 1e-3, SLIT.width, 6, 1, 2000},
        {"Young's pair", YOUNG, 5e-3, YOUNG.width, 2, 1, 2000},
        {"Young's pair at 0.3 mm, -2 mrad", y_off, 5e-3, YOUNG.width, 2, 1, 2000},
        {"wavy's pair 0.01/0.1 mm", wavy, 5e-3, wavy.width, 2, 1, 2000},
        {"5 slits", five, 3e-3, five.width, 2, 1, 2000},
        {"5 slits at -0.11 mm, 1.5 mrad", five_off, 3e-3, five.width, 2, 1, 2000},
        {"grating tile 10 x 0.015 mm", GRATING, 2e-3, GRATING.pitch, 3.5, 1, 2000},
        {"grating 0.52 mm tile at 0.07 mm, 1 mrad", g_off, 2e-3, GRATING.pitch, 3.5, 1, 2000},
        {"fabric tile 20 x 0.05 mm (duty 0.5)", fab, 2e-3, fab.pitch, 2.5, 1, 1000},
        {"sin grating m 0.8 at -0.04 mm", sg, 1e-3, sg.pitch, 1.5, 0, 8000},
    };
    double tol = 1e-4;
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        setup s = at_fresnel(cases[k].s, cases[k].nf, cases[k].feature, cases[k].lobes);
        alf_gather_desc d = desc_of(&s, ALF_METHOD_SEPARABLE, tol, 0);
        alf_gather *f = make(&d);
        const alf_plan *p = alf_gather_get_plan(f);
        char lab[160], msg[256];
        int checked;
        snprintf(msg, sizeof msg, "far_field %d, N_F %.3g, bound %.2g, %d nodes, %d samples", p->x.far_field,
                 p->x.fresnel_number, p->x.far_field_error, p->x.table_n, p->x.samples);
        snprintf(lab, sizeof lab, "7 %s: auto takes it, closed-form nodes", cases[k].name);
        check_true(lab, p->x.far_field == 1 && p->x.far == ALF_FAR_TAKEN && !p->far_field_forced && p->x.far_closed_form,
                   msg);
        /* the planner's own samples, as the table was filled before: the
         * midpoint rule sized to tol/2 at the receivers' probes, here at
         * Z = infinity (its nodes), within the planner's tol */
        double e = node_err(f, f, NULL, 1, &checked);
        snprintf(lab, sizeof lab, "7 %s: vs the sum over its %d samples, all %d nodes / peak", cases[k].name,
                 p->x.samples, checked);
        check_report(e <= tol, lab, "%.3e <= tol %.0e (%.2f of tol/2)", e, tol, e / (0.5 * tol));
        /* many more samples: the midpoint rule converges onto the closed form.
         * T's kinks in x (slit centres, pair midpoints, their +-a/2) sit at
         * multiples of half the narrowest interval from its ends when every
         * interval is a whole number of the narrowest (merged ones too):
         * M (even) cells on each such unit keep them on cell edges at M and 3M. */
        alf_transformer *t = tx_of(&s);
        const alf_interval *iv;
        int niv = alf_transformer_support(t, &iv), units = 0, whole = 1;
        double unit = INFINITY;
        for (int i = 0; i < niv; i++) unit = fmin(unit, iv[i].hi - iv[i].lo);
        for (int i = 0; i < niv; i++) {
            double q = (iv[i].hi - iv[i].lo) / unit;
            whole &= fabs(q - round(q)) <= 1e-9 * q;
            units += (int)round(q);
        }
        alf_transformer_destroy(t);
        int M = cases[k].m, stride = p->x.table_n / 150 + 1;
        d.far_field = -1;
        d.samples = units * M;
        alf_gather *g = make(&d);
        d.samples = units * 3 * M;
        alf_gather *g3 = make(&d);
        double raw = node_err(f, g3, NULL, stride, &checked), rich = node_err(f, g, g3, stride, &checked);
        snprintf(lab, sizeof lab, "7 %s: vs Richardson of %d, %d samples, %d nodes / peak", cases[k].name, units * M,
                 3 * units * M, checked);
        check_report(whole && rich <= 1e-12, lab, "%.3e <= 1.000e-12 (at %d alone %.2e; %d intervals, %d units)", rich,
                     3 * units * M, raw, niv, units);
        alf_gather_destroy(g);
        alf_gather_destroy(g3);
        /* exact nodes: what is left against Fresnel is the approximation's
         * bound and Catmull-Rom's tol/4, no midpoint rule */
        if (cases[k].fresnel) {
            double b = p->x.far_field_error, r = err_vs_ref(f, &s, s.Z0, 1);
            snprintf(lab, sizeof lab, "7 %s: vs Fresnel integrals / peak <= bound + tol/4", cases[k].name);
            check_report(r <= b + 0.25 * tol, lab, "%.3e <= %.2e + %.1e", r, b, 0.25 * tol);
        }
        alf_gather_destroy(f);
    }

    /* The fabric scene's gather (engine/eng_frame.c fabric_desc): a 2 mm tile
     * at Z = 100 W^2/lambda, tol 1e-3, receivers over +-2.2 tan(fov/2) Z;
     * its many samples made a summed table cost more than the receivers. */
    setup fs = fab;
    fs.width = 2 * MM;
    fs.Z0 = fs.Z1 = 100 * fs.width * fs.width / fs.lambda;
    fs.X1 = 2.2 * tan(2.5 * M_PI / 180) * fs.Z0, fs.X0 = -fs.X1;
    long counts[] = {0, 2048};
    for (int c = 0; c < 2; c++) {
        alf_gather_desc d = desc_of(&fs, ALF_METHOD_SEPARABLE, 1e-3, 0);
        d.occ.y = d.occ.x;
        d.receivers.lo[1] = fs.X0, d.receivers.hi[1] = fs.X1;
        d.receiver_count = counts[c];
        alf_gather *g = make(&d);
        const alf_plan *p = alf_gather_get_plan(g);
        char lab[128], msg[256];
        snprintf(msg, sizeof msg, "x %d y %d, %d nodes, %d samples, N_F %.3g, bound %.2g", p->x.far_field,
                 p->y.far_field, p->x.table_n, p->x.samples, p->x.fresnel_number, p->x.far_field_error);
        snprintf(lab, sizeof lab, "7 fabric scene, receiver_count %ld: both axes far field", counts[c]);
        check_true(lab, p->x.far_field && p->y.far_field && p->x.far_closed_form && p->y.far_closed_form, msg);
        if (c == 0) printf("     fabric: %s\n", p->reason);
        alf_gather_destroy(g);
    }
}

/* ---------------------------------------- 8. the plan's decisions as data
 *
 * Each branch of the planner, read from the plan's fields (never its
 * prose): the setups are the smallest that reach the branch, the expected
 * decision follows from the rules in alf.h. */

static alf_gather_desc desc2(alf_tx_desc x, alf_tx_desc y, alf_method m, double tol, double X, double Y, double Z0,
                             double Z1)
{
    alf_gather_desc d = {0};
    d.occ.u[0] = 1;
    d.occ.v[1] = 1;
    d.occ.x = x;
    d.occ.y = y;
    d.src.kind = ALF_SOURCE_PLANE;
    d.src.dir[2] = 1;
    d.lambda = 550 * NM;
    d.method = m;
    d.tol = tol;
    d.receivers = (alf_box){{-X, -Y, Z0}, {X, Y, Z1}};
    return d;
}

/* Creates the gather and checks the x axis's table and far field (and the
 * y axis's table); returns the gather for further checks. */
static alf_gather *decide(const char *name, const alf_gather_desc *d, alf_table_status tx, alf_table_status ty,
                          alf_far_status fx, alf_far_why wx)
{
    alf_gather *g = make(d);
    const alf_plan *p = alf_gather_get_plan(g);
    char lab[160], msg[1400];
    snprintf(lab, sizeof lab, "8 %s: table %d/%d, far %d why %d", name, (int)tx, (int)ty, (int)fx, (int)wx);
    snprintf(msg, sizeof msg, "table %d/%d, far %d why %d; %s", (int)p->x.table, (int)p->y.table, (int)p->x.far,
             (int)p->x.far_why, p->reason);
    check_true(lab, p->x.table == tx && p->y.table == ty && p->x.far == fx && p->x.far_why == wx, msg);
    return g;
}

static void test_decisions(void)
{
    printf("8 the plan's decisions as data\n");
    const alf_tx_desc slit = {.kind = ALF_TX_SLITS, .width = 0.1 * MM}, open = {.kind = ALF_TX_OPEN};
    const alf_tx_desc rect = {.kind = ALF_TX_SLITS, .width = 1 * MM}, lens = {.kind = ALF_TX_LENS, .width = 1 * MM, .focal = 0.1};
    const alf_tx_desc young = {.kind = ALF_TX_SLITS, .width = 0.035 * MM, .count = 2, .separation = 0.2 * MM};
    const alf_tx_desc pin = {.kind = ALF_TX_PINHOLES, .separation = 0.2 * MM};
    char msg[256];

    /* tables: built, open, the far field's instead, dearer, over the cap, not asked */
    alf_gather_desc d = desc2(slit, slit, ALF_METHOD_TABLE, 1e-3, 1 * MM, 1 * MM, 0.01, 0.01);
    alf_gather *g = decide("slit at N_F 0.45, table", &d, ALF_TABLE_BUILT, ALF_TABLE_BUILT, ALF_FAR_DECLINED,
                           ALF_FAR_WHY_BOUND);
    const alf_plan *p = alf_gather_get_plan(g);
    check_true("8 a built table's nodes are those the planner sized",
               p->x.table_n == p->x.table_need_n && p->x.table_nz == p->x.table_need_nz && p->x.table_nz == 1, "");
    alf_gather_destroy(g);
    d = desc2(slit, open, ALF_METHOD_TABLE, 1e-3, 30 * MM, 1 * MM, 2.0, 2.0);
    g = decide("slit at N_F 0.002, table", &d, ALF_TABLE_FAR_FIELD, ALF_TABLE_OPEN, ALF_FAR_TAKEN, ALF_FAR_WHY_NONE);
    p = alf_gather_get_plan(g);
    snprintf(msg, sizeof msg, "y far %d why %d, x theta [%g, %g], %.0f nodes, table_n %d", (int)p->y.far,
             (int)p->y.far_why, p->x.far_theta_lo, p->x.far_theta_hi, p->x.far_nodes, p->x.table_n);
    check_true("8 its open y axis: no far field (no distributed part); x's range is the box's angles",
               p->y.far == ALF_FAR_NOT_APPLICABLE && p->y.far_why == ALF_FAR_WHY_NO_DISTRIBUTED &&
                   fabs(p->x.far_theta_lo + 0.015) < 1e-12 && fabs(p->x.far_theta_hi - 0.015) < 1e-12 &&
                   p->x.far_nodes == p->x.table_n && p->x.far_closed_form,
               msg);
    alf_gather_destroy(g);
    d.receiver_count = 1;
    alf_gather_destroy(decide("the same for one receiver", &d, ALF_TABLE_DEARER, ALF_TABLE_OPEN, ALF_FAR_DECLINED,
                              ALF_FAR_WHY_DEARER));
    d = desc2(rect, rect, ALF_METHOD_TABLE, 1e-4, 2 * MM, 2 * MM, 0.05, 0.06);
    g = decide("1 mm square, Z 50-60 mm, table", &d, ALF_TABLE_OVER_CAP, ALF_TABLE_OVER_CAP, ALF_FAR_DECLINED,
               ALF_FAR_WHY_BOUND);
    p = alf_gather_get_plan(g);
    snprintf(msg, sizeof msg, "%ld x %ld", p->x.table_need_n, p->x.table_need_nz);
    check_true("8 over the cap: the table it would have needed, > 4M nodes, none read",
               (double)p->x.table_need_n * p->x.table_need_nz > 4.0 * 1024 * 1024 && p->x.table_n == 0, msg);
    alf_gather_destroy(g);
    d = desc2(pin, open, ALF_METHOD_TABLE, 1e-4, 5 * MM, 5 * MM, 1, 1);
    alf_gather_destroy(decide("pinholes, table: point terms tabulate", &d, ALF_TABLE_BUILT, ALF_TABLE_OPEN,
                              ALF_FAR_NOT_APPLICABLE, ALF_FAR_WHY_NO_DISTRIBUTED));

    /* the far field ruled out, in the planner's order */
    d = desc2(young, slit, ALF_METHOD_SEPARABLE, 1e-4, 20 * MM, 5 * MM, 1.0, 1.0);
    alf_gather_destroy(decide("Young's, separable", &d, ALF_TABLE_NOT_ASKED, ALF_TABLE_NOT_ASKED, ALF_FAR_DECLINED,
                              ALF_FAR_WHY_BOUND));
    d.far_field = -1;
    alf_gather_destroy(decide("Young's, far field off", &d, ALF_TABLE_NOT_ASKED, ALF_TABLE_NOT_ASKED,
                              ALF_FAR_NOT_APPLICABLE, ALF_FAR_WHY_OFF));
    d.far_field = 0;
    d.levels = 3;
    alf_gather_destroy(decide("Young's, 3 levels", &d, ALF_TABLE_NOT_ASKED, ALF_TABLE_NOT_ASKED,
                              ALF_FAR_NOT_APPLICABLE, ALF_FAR_WHY_LEVELS));
    d.levels = 0;
    d.method = ALF_METHOD_BRUTE;
    d.samples = 30;
    g = decide("Young's, brute, 30 samples", &d, ALF_TABLE_NOT_ASKED, ALF_TABLE_NOT_ASKED, ALF_FAR_NOT_APPLICABLE,
               ALF_FAR_WHY_BRUTE);
    p = alf_gather_get_plan(g);
    check_true("8 a forced count is said as such", p->samples_forced && !p->undersampled && p->x.samples == 30, "");
    alf_gather_destroy(g);
    d.method = ALF_METHOD_SEPARABLE;
    d.samples = 0;
    d.src = (alf_source){.kind = ALF_SOURCE_POINT, .pos = {0, 0, -0.5}};
    d.far_field = 1;
    g = decide("Young's, point source, forced", &d, ALF_TABLE_NOT_ASKED, ALF_TABLE_NOT_ASKED,
               ALF_FAR_NOT_APPLICABLE, ALF_FAR_WHY_POINT_SOURCE);
    p = alf_gather_get_plan(g);
    snprintf(msg, sizeof msg, "N_F %g, bound %g", p->x.fresnel_number, p->x.far_field_error);
    check_true("8 a point source: flagged, N_F set, no bound", p->point_source && p->far_field_forced &&
                   p->x.fresnel_number > 0 && p->x.far_field_error == 0 && !p->samples_forced, msg);
    alf_gather_destroy(g);
    d.far_field = -1;
    alf_gather_destroy(decide("Young's, point source, off", &d, ALF_TABLE_NOT_ASKED, ALF_TABLE_NOT_ASKED,
                              ALF_FAR_NOT_APPLICABLE, ALF_FAR_WHY_OFF));

    /* declined by its bound once the table shows the receivers' peak */
    d = desc2(young, open, ALF_METHOD_SEPARABLE, 1e-3, 20 * MM, 1 * MM, 1, 1);
    d.receivers.lo[0] = 15 * MM;
    alf_gather_destroy(decide("Young's, receivers 15-20 mm off the beam", &d, ALF_TABLE_NOT_ASKED,
                              ALF_TABLE_NOT_ASKED, ALF_FAR_DECLINED, ALF_FAR_WHY_BOUND_AT_PEAK));

    /* declined by its cost: a lens's chirp kept in t (no closed form) at 50 m */
    d = desc2(lens, open, ALF_METHOD_SEPARABLE, 0.1, 12000 * MM, 1 * MM, 50, 50);
    g = decide("lens at 50 m, receivers +-12 m, count unknown", &d, ALF_TABLE_NOT_ASKED, ALF_TABLE_NOT_ASKED,
               ALF_FAR_DECLINED, ALF_FAR_WHY_DEARER_UNCOUNTED);
    p = alf_gather_get_plan(g);
    snprintf(msg, sizeof msg, "%.0f nodes, closed %d, lens form %d", p->x.far_nodes, p->x.far_closed_form,
             p->x.far_lens_form);
    check_true("8 its nodes are sums, more than 8192", p->x.far_nodes > 8192 && !p->x.far_closed_form &&
                   !p->x.far_lens_form, msg);
    alf_gather_destroy(g);
    d = desc2(lens, open, ALF_METHOD_TABLE, 0.1, 100 * MM, 1 * MM, 50, 50);
    g = decide("lens at 50 m, receivers +-0.1 m, table", &d, ALF_TABLE_BUILT, ALF_TABLE_OPEN, ALF_FAR_DECLINED,
               ALF_FAR_WHY_TABLE_CHEAPER);
    p = alf_gather_get_plan(g);
    snprintf(msg, sizeof msg, "%ld x %ld vs %.0f", p->x.table_need_n, p->x.table_need_nz, p->x.far_nodes);
    check_true("8 the X x 1/Z table costs no more than P's", (double)p->x.table_need_n * p->x.table_need_nz <=
                   p->x.far_nodes, msg);
    alf_gather_destroy(g);
    d = desc2(slit, open, ALF_METHOD_SEPARABLE, 1e-8, 6000 * MM, 1 * MM, 1, 1);
    d.samples = 50;
    d.far_field = 1;
    g = decide("slit forced over +-6 rad at tol 1e-8", &d, ALF_TABLE_NOT_ASKED, ALF_TABLE_NOT_ASKED,
               ALF_FAR_DECLINED, ALF_FAR_WHY_OVER_CAP);
    p = alf_gather_get_plan(g);
    snprintf(msg, sizeof msg, "%.0f nodes", p->x.far_nodes);
    check_true("8 even forced, P's table keeps to the cap", p->x.far_nodes > 4.0 * 1024 * 1024 &&
                   p->far_field_forced && p->undersampled && !p->x.far_field, msg);
    alf_gather_destroy(g);

    /* AUTO, the zero method: runs as TABLE, to the bit */
    check_true("8 method names: auto parses and prints",
               alf_method_parse("auto") == ALF_METHOD_AUTO && ALF_METHOD_AUTO == 0 &&
                   !strcmp(alf_method_name(ALF_METHOD_AUTO), "auto") && alf_method_parse("fast") == -1 &&
                   alf_method_parse(NULL) == -1,
               "");
    d = desc2(slit, slit, ALF_METHOD_TABLE, 1e-3, 1 * MM, 1 * MM, 0.01, 0.01);
    alf_gather *gt = make(&d);
    d.method = ALF_METHOD_AUTO;
    g = decide("slit at N_F 0.45, auto", &d, ALF_TABLE_BUILT, ALF_TABLE_BUILT, ALF_FAR_DECLINED, ALF_FAR_WHY_BOUND);
    p = alf_gather_get_plan(g);
    int same = p->method == ALF_METHOD_TABLE && p->requested == ALF_METHOD_AUTO &&
               alf_gather_get_plan(gt)->requested == ALF_METHOD_TABLE && p->x.table_n == alf_gather_get_plan(gt)->x.table_n;
    for (int i = 0; same && i <= 200; i++) {
        double X = -1 * MM + 2 * MM * i / 200;
        same = alf_gather_irradiance_local(g, X, 0.7 * X, 0.01) == alf_gather_irradiance_local(gt, X, 0.7 * X, 0.01);
    }
    check_true("8 auto: the plan says TABLE, the gather is the table's to the bit (201 receivers)", same, p->reason);
    alf_gather_destroy(g);
    alf_gather_destroy(gt);

    /* t not known to the planner: a borrowed sampled transformer */
    double t[2 * 64] = {0};
    for (int i = 11; i < 50; i++) t[2 * i] = 1.0;
    alf_sampled_desc sd = {.t = t, .n = 64, .x0 = -32e-6, .dx = 1e-6, .theta_lo = -0.03, .theta_hi = 0.03};
    alf_transformer *tx = NULL;
    alf_error e;
    alf_result r = alf_transformer_create_sampled(&sd, 550 * NM, &tx, &e);
    check_true("8 sampled transformer made", r == ALF_OK, r ? e.msg : "");
    if (r) return;
    d = desc2(rect, open, ALF_METHOD_SEPARABLE, 1e-3, 20 * MM, 1 * MM, 1.0, 1.0);
    d.tx = tx;
    g = decide("sampled slit, borrowed", &d, ALF_TABLE_NOT_ASKED, ALF_TABLE_NOT_ASKED, ALF_FAR_DECLINED,
               ALF_FAR_WHY_BOUND_UNKNOWN);
    check_true("8 its bound is unknown: INFINITY", isinf(alf_gather_get_plan(g)->x.far_field_error), "");
    alf_gather_destroy(g);
    alf_transformer_destroy(tx);
}

int main(void)
{
    printf("far-field shortcut of the ALF gather vs Fresnel integrals\n");
    test_auto();
    test_bound();
    test_beyond();
    test_never();
    test_consistency();
    test_lens_focus();
    test_closed_form();
    test_decisions();
    return check_summary("test_farfield");
}
