/* test_paraxial_bound.c - the planner's bound on the paraxial model's own
 * error (plan.paraxial_error, derived in alf/paraxial.c; issue 12, item 6)
 * against what the paraxial model errs by, measured: the paraxial field by
 * Fresnel integrals (alf_ref_slits_1d, no transformer, no samples) against
 * Rayleigh-Sommerfeld by the dense quadrature of alf/reference.c (no
 * paraxial step), max over a line of receivers over RS's peak there.
 *
 * Random set-ups with a fixed seed: rects and 2 to 4 slits (a rect along
 * y); 380-780 nm; openings 2 to 400 wavelengths; distances from a Fresnel
 * number of 30 (the near zone) to 0.01 (far); plane waves at normal
 * incidence, tilted up to 25 degrees (the reference's plane wave is a
 * point source 1e5 m away along the same direction, its curvature over the
 * openings ~1e-5 rad), and point sources 3 mm to 10 m in front, on and off
 * the axis; receiver lines across the beam, over its edge and out in the
 * tails, reaching up to 40 degrees from the occluder's normal, on the
 * beam's centre line, within its width, or as far off it along y as along x.
 *
 * Asserted, for every set-up: the bound is at least the measured error
 * (a bound that errs low would let the planner keep a model that misses
 * tol); and over all of them the median of bound / measured stays under 6
 * and its 90th percentile under 30 (the old angle model, kept where this
 * bound does not apply, was 36 times high on the square at 10 mm: a bound
 * that loose sends the planner to the exact model where it is not needed).
 * Then the issue's own cases, each named. */
#include "check.h"
#include "rs_setups.h"
#include <stdio.h>
#include <stdlib.h>

#define SEED 0x9a7a0012u
#define NSETUPS 400
#define NPTS 41
/* Tightness is counted where a bound decides something: measured errors
 * from the tolerances the planner is asked (1e-6 and up) to 1e-2, past
 * which bound and measurement agree the model is out whatever the ratio.
 * Every set-up counts for the promise. */
#define TIGHT_LO 1e-6
#define TIGHT_HI 1e-2

/* The measured paraxial error and the planner's bound (and whether it was
 * derived: the test fails on one that is not). */
static double measure(const rs_setup *s, double *bound, int *derived)
{
    alf_gather_desc d = rs_desc(s, ALF_MODEL_PARAXIAL, ALF_METHOD_SEPARABLE, 0);
    alf_gather *g;
    alf_error e;
    if (alf_gather_create(&d, &g, &e)) {
        printf("gather: %s\n", e.msg);
        exit(1);
    }
    *bound = alf_gather_get_plan(g)->paraxial_error;
    *derived = alf_gather_get_plan(g)->paraxial_derived;
    alf_gather_destroy(g);
    double peak = 0, err = 0;
    for (int i = 0; i < NPTS; i++) {
        double X = rs_x(s, i, NPTS), rs = rs_ref(s, X);
        peak = fmax(peak, rs);
        err = fmax(err, fabs(rs_fresnel(s, X) - rs));
    }
    return err / peak;
}

static void draw(rs_setup *s)
{
    s->tol = 1e-3;
    s->lambda = rs_lerp(380, 780) * NM;
    s->nslit = rs_urand() < 0.5 ? 1 : 2 + (int)(rs_urand() * 3);
    s->w = s->lambda * rs_logu(2, 400);
    s->sep = s->w * rs_lerp(1.5, 5);
    s->h = s->lambda * rs_logu(2, 400);
    double span = s->nslit > 1 ? (s->nslit - 1) * s->sep + s->w : s->w;
    double D = fmax(span, s->h);
    double N = rs_logu(0.01, 30); /* Fresnel number of the widest extent */
    s->Z = D * D / (s->lambda * N);
    if (s->Z < 0.5 * MM) s->Z = 0.5 * MM;
    double u = rs_urand();
    s->src = u < 0.4 ? RS_PLANE : u < 0.7 ? RS_TILTED : RS_POINT;
    s->pol = s->az = s->xs = s->ys = s->zs = 0;
    if (s->src == RS_TILTED) {
        s->pol = rs_lerp(0, 25) * DEG, s->az = rs_lerp(0, 360) * DEG;
    } else if (s->src == RS_POINT) {
        s->zs = rs_logu(3 * MM, 10);
        double off = rs_lerp(0, 20) * DEG, az = rs_lerp(0, 360) * DEG;
        s->xs = s->zs * tan(off) * cos(az), s->ys = s->zs * tan(off) * sin(az);
    }
    double cx, cy;
    rs_beam_centre(s, &cx, &cy);
    /* the beam's half width on the receivers: geometric or diffracted */
    double half = fmax(0.5 * span, s->lambda * s->Z / s->w);
    double reach = s->Z * tan(rs_lerp(1, 40) * DEG);
    double kind = rs_urand();
    if (kind < 0.4) { /* across the beam */
        s->x0 = cx - fmin(half, reach), s->x1 = cx + fmin(half, reach);
    } else if (kind < 0.7) { /* over its edge */
        s->x0 = cx + 0.5 * half, s->x1 = cx + fmin(2.0 * half, 0.5 * half + reach);
    } else { /* out in the tails, to a wide angle */
        s->x0 = cx, s->x1 = cx + reach;
    }
    /* Y: on the beam's centre line, within its width along y, or off it
     * as far as the line reaches along x (diagonal directions, where the
     * cross terms of h count) */
    double yk = rs_urand();
    s->Y = cy + (yk < 0.4 ? 0 : yk < 0.75 ? rs_lerp(-1, 1) * fmax(0.5 * s->h, s->lambda * s->Z / s->h)
                                          : (rs_urand() < 0.5 ? -1 : 1) * rs_lerp(0.5, 1) * fmax(fabs(s->x1 - cx), fabs(s->x0 - cx)));
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The issue's own cases (issue 12, "Why"), each held to the bound and the
 * bound to within NAMED_RATIO of what it bounds. */
#define NAMED_RATIO 10.0
static void named(const char *name, rs_setup s)
{
    double b;
    int der;
    double m = measure(&s, &b, &der);
    char what[160];
    snprintf(what, sizeof what, "%s: bound >= measured, within %.0fx", name, NAMED_RATIO);
    check_report(der && m <= b && b <= NAMED_RATIO * m, what, "measured %.2e, bound %.2e (%.1fx)", m, b, b / m);
}

static void named_cases(void)
{
    named("Young's screen +-100 mm at 1 m",
          (rs_setup){.nslit = 2, .w = 0.035 * MM, .sep = 0.2 * MM, .h = 0.035 * MM, .lambda = 550 * NM, .Z = 1.0,
                  .x0 = -100 * MM, .x1 = 100 * MM});
    named("0.5 mm square at 10 mm, 700 nm, across its edges",
          (rs_setup){.nslit = 1, .w = 0.5 * MM, .h = 0.5 * MM, .lambda = 700 * NM, .Z = 10 * MM, .x0 = -0.6 * MM,
                  .x1 = 0.6 * MM});
    named("5 um slits 20 um apart, 600 nm, 1 mm, to 35 deg",
          (rs_setup){.nslit = 2, .w = 5e-6, .sep = 20e-6, .h = 5e-6, .lambda = 600 * NM, .Z = 1 * MM, .x0 = 0,
                  .x1 = 1 * MM * tan(35 * DEG)});
    named("0.8 x 0.3 mm rect at 25 mm, 633 nm, within 3 deg at Y 0.1 mm",
          (rs_setup){.nslit = 1, .w = 0.8 * MM, .h = 0.3 * MM, .lambda = 633 * NM, .Z = 25 * MM,
                  .x0 = -25 * MM * tan(3 * DEG), .x1 = 25 * MM * tan(3 * DEG), .Y = 0.1 * MM});
}

int main(void)
{
    rs_rng = SEED;
    double ratio[NSETUPS];
    int nr = 0, low = 0, underived = 0;
    double worst_low = 0;
    for (int i = 0; i < NSETUPS; i++) {
        rs_setup s;
        draw(&s);
        double b;
        int der;
        double m = measure(&s, &b, &der);
        if (!der) underived++;
        if (m > b) low++;
        worst_low = fmax(worst_low, m / b);
        if (m > TIGHT_LO && m <= TIGHT_HI) ratio[nr++] = b / m;
        printf("  %3d n=%d w=%.3g sep=%.3g h=%.3g lam=%.0f Z=%.3g src=%d pol=%.1f zs=%.3g x=[%.3g,%.3g] Y=%.3g: measured %.2e bound %.2e (%.1fx)%s\n",
               i, s.nslit, s.w / MM, s.sep / MM, s.h / MM, s.lambda / NM, s.Z / MM, s.src, s.pol / DEG, s.zs / MM, s.x0 / MM,
               s.x1 / MM, s.Y / MM, m, b, b / m, m > b ? "  LOW" : "");
    }
    qsort(ratio, nr, sizeof *ratio, cmp);
    double med = nr ? ratio[nr / 2] : 0, p90 = nr ? ratio[(int)(0.9 * nr)] : 0;
    named_cases();
    check_report(low == 0, "bound >= measured paraxial error, every set-up", "%d of %d below (largest measured/bound %.2f)",
                 low, NSETUPS, worst_low);
    check_report(underived == 0, "bound derived for every rect and slits set-up", "%d not derived", underived);
    printf("     %d set-ups with measured error in (%.0e, %.0e]\n", nr, TIGHT_LO, TIGHT_HI);
    check_le("median bound / measured", med, 6);
    check_le("90th percentile bound / measured", p90, 30);
    printf("-- test_paraxial_bound: %d ok, %d failed\n", check_ok_count, check_fail_count);
    return check_fail_count != 0;
}
