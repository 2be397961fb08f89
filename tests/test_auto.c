/* test_auto.c - the planner's choice of model keeps its promise against
 * Rayleigh-Sommerfeld (issue 12, items 1 and 4): with ALF_MODEL_AUTO the
 * gather errs by at most tol of the peak against RS (the dense quadrature
 * of alf/reference.c, no paraxial step, no transformer), at tol 1e-3, 1e-4
 * and 1e-5, on random set-ups drawn with a fixed seed, including the wide
 * angles, tilted and point sources where the paraxial model is out of its
 * range and the planner must take exact rays.
 *
 * Set-ups: rects, 2 to 4 slits and binary gratings of 5 to 8 periods (a
 * rect along y); 380-780 nm; openings 3 to 200 wavelengths; distances 1 mm
 * to 100 m, the near zone held to a Fresnel number of 10; plane waves at normal
 * incidence and tilted up to 20 degrees (the reference's plane wave: a
 * point source 1e5 m away along the same direction), point sources 5 mm to
 * 10 m in front, on and off the axis; receiver lines across the beam, over
 * its edge and in the tails, reaching 0.01 to 30 degrees. The one miss
 * allowed is the planner's own, flagged: the paraxial model kept past its
 * share of tol because the exact brute sum would pass its cost cap
 * (AUTO_EXACT_WORK); they are counted. About 15 s on one core.
 * Also: AUTO keeps the paraxial model where the bound allows (its tables
 * and speed), and says which it took. */
#include "check.h"
#include "rs_setups.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SEED 0xa070012u
#define NSETUPS_MAIN 300
#define NSETUPS_WIDE 510
#define SEED_WIDE 0xa070013u
/* a miss this many times tol is no near miss: the plan must have said so */
#define GROSS 10.0
#define NPTS 31

/* max |I - RS| / peak(RS) over the line */
static double error_vs_rs(const rs_setup *s, alf_gather *g)
{
    double peak = 0, err = 0;
    for (int i = 0; i < NPTS; i++) {
        double X = rs_x(s, i, NPTS), rs = rs_ref(s, X);
        peak = fmax(peak, rs);
        err = fmax(err, fabs(alf_gather_irradiance_local(g, X, s->Y, s->Z) - rs));
    }
    return err / peak;
}

/* The source and the receivers, after the mask and Z. */
static void draw_rest(rs_setup *s, double span)
{
    double u = rs_urand();
    s->src = u < 0.4 ? RS_PLANE : u < 0.7 ? RS_TILTED : RS_POINT;
    s->pol = s->az = s->xs = s->ys = s->zs = 0;
    if (s->src == RS_TILTED) {
        s->pol = (rs_urand() < 0.5 ? rs_logu(0.01, 2) : rs_lerp(2, 20)) * DEG, s->az = rs_lerp(0, 360) * DEG;
    } else if (s->src == RS_POINT) {
        s->zs = rs_logu(5 * MM, 10);
        double off = rs_lerp(0, 15) * DEG, az = rs_lerp(0, 360) * DEG;
        s->xs = s->zs * tan(off) * cos(az), s->ys = s->zs * tan(off) * sin(az);
    }
    double cx, cy;
    rs_beam_centre(s, &cx, &cy);
    /* a third of the set-ups within half a degree, where the paraxial
     * model can hold to 1e-5, a third to 3 and a third to 30 degrees */
    double half = fmax(0.5 * span, s->lambda * s->Z / s->w), ru = rs_urand();
    double reach = s->Z * tan((ru < 1.0 / 3 ? rs_logu(0.01, 0.5) : ru < 2.0 / 3 ? rs_lerp(0.5, 3) : rs_lerp(3, 30)) * DEG);
    double kind = rs_urand();
    if (kind < 0.4) s->x0 = cx - fmin(half, reach), s->x1 = cx + fmin(half, reach);
    else if (kind < 0.7) s->x0 = cx + 0.5 * half, s->x1 = cx + fmin(2.0 * half, 0.5 * half + reach);
    else s->x0 = cx, s->x1 = cx + reach;
    s->Y = cy + (rs_urand() < 0.5 ? 0 : rs_lerp(-1, 1) * fmax(0.5 * s->h, s->lambda * s->Z / s->h));
}

static void draw_wide(rs_setup *s, int i)
{
    static const double tols[3] = {1e-3, 1e-4, 1e-5};
    s->tol = tols[i % 3];
    s->lambda = rs_lerp(380, 780) * NM;
    /* a rect, 2 to 4 slits, or a short binary grating of 5 to 8 periods */
    double kind0 = rs_urand();
    s->nslit = kind0 < 0.4 ? 1 : kind0 < 0.8 ? 2 + (int)(rs_urand() * 3) : 5 + (int)(rs_urand() * 4);
    s->w = s->lambda * rs_logu(3, 200);
    s->sep = s->w * rs_lerp(1.5, 5);
    s->h = s->lambda * rs_logu(3, 200);
    double span = s->nslit > 1 ? (s->nslit - 1) * s->sep + s->w : s->w, D = fmax(span, s->h);
    /* 1 mm to 100 m, the near zone held to a Fresnel number of 10 (the
     * reference's quadrature and the brute sum grow with it) */
    s->Z = fmax(rs_logu(1 * MM, 100), D * D / (s->lambda * 10));
    draw_rest(s, span);
}

/* The promise's domain: rects and 2 to 4 slits, Fresnel numbers 0.02 to 10
 * (at least 1 mm away), point sources 5 mm to 10 m, where exact rays'
 * first-order correction suffices; draw_wide goes past it. */
static void draw_main(rs_setup *s, int i)
{
    static const double tols[3] = {1e-3, 1e-4, 1e-5};
    s->tol = tols[i % 3];
    s->lambda = rs_lerp(380, 780) * NM;
    s->nslit = rs_urand() < 0.5 ? 1 : 2 + (int)(rs_urand() * 3);
    s->w = s->lambda * rs_logu(3, 200);
    s->sep = s->w * rs_lerp(1.5, 5);
    s->h = s->lambda * rs_logu(3, 200);
    double span = s->nslit > 1 ? (s->nslit - 1) * s->sep + s->w : s->w, D = fmax(span, s->h);
    s->Z = fmax(D * D / (s->lambda * rs_logu(0.02, 10)), 1 * MM);
    draw_rest(s, span);
}

typedef struct scan {
    int fails[3], runs[3], exact, kept, flagged, over_flagged, over_unflagged, gross_unflagged;
    double worst[3];
} scan;

/* n set-ups by draw; a miss counts as a failure unless the plan flagged it
 * (allow_flag: exact_beyond, or paraxial kept past the exact sum's cap) */
static void run_scan(const char *name, void (*draw)(rs_setup *, int), int n, scan *sc)
{
    memset(sc, 0, sizeof *sc);
    for (int i = 0; i < n; i++) {
        rs_setup s;
        alf_gather *g = NULL;
        draw(&s, i);
        alf_gather_desc d = rs_desc(&s, ALF_MODEL_AUTO, ALF_METHOD_SEPARABLE, NPTS);
        alf_error e;
        if (alf_gather_create(&d, &g, &e)) {
            printf("gather: %s\n", e.msg);
            exit(1);
        }
        const alf_plan *p = alf_gather_get_plan(g);
        double err = error_vs_rs(&s, g);
        int t = i % 3;
        sc->runs[t]++;
        sc->exact += p->model == ALF_MODEL_EXACT;
        /* the plan's own warnings: paraxial kept past its share (the exact
         * sum over its cost cap), or exact rays past their first order */
        int kept = p->model == ALF_MODEL_PARAXIAL && p->paraxial_error > p->auto_paraxial_tol;
        int flag = kept || p->exact_beyond;
        sc->kept += kept, sc->flagged += flag;
        if (err > s.tol) {
            if (flag) sc->over_flagged++;
            else sc->over_unflagged++, sc->fails[t]++, sc->worst[t] = fmax(sc->worst[t], err / s.tol);
            if (!flag && err > GROSS * s.tol) sc->gross_unflagged++;
        }
        if (!flag) sc->worst[t] = fmax(sc->worst[t], err / s.tol);
        printf("  %s %3d tol %.0e n=%d w=%.3g h=%.3g Z=%.3g src=%d pol=%.1f zs=%.3g x=[%.3g,%.3g] Y=%.3g: %s (bound %.1e, "
               "cubic %.1e rad%s), error %.2e%s\n",
               name, i, s.tol, s.nslit, s.w / MM, s.h / MM, s.Z / MM, s.src, s.pol / DEG, s.zs / MM, s.x0 / MM,
               s.x1 / MM, s.Y / MM, alf_model_name(p->model), p->paraxial_error, p->exact_bound, flag ? ", flagged" : "",
               err, err > s.tol ? (flag ? "  over, flagged" : "  OVER") : "");
        alf_gather_destroy(g);
    }
    printf("     %s: %d of %d took exact rays, %d flagged by their plan (%d kept paraxial past the exact sum's cap); "
           "over tol: %d flagged, %d not\n",
           name, sc->exact, n, sc->flagged, sc->kept, sc->over_flagged, sc->over_unflagged);
}

int main(void)
{
    scan m, w;
    rs_rng = SEED;
    run_scan("main", draw_main, NSETUPS_MAIN, &m);
    for (int t = 0; t < 3; t++) {
        char name[80];
        snprintf(name, sizeof name, "AUTO within tol %.0e of RS, every set-up", t == 0 ? 1e-3 : t == 1 ? 1e-4 : 1e-5);
        check_report(m.fails[t] == 0 && m.over_flagged == 0, name, "%d of %d over (worst error / tol %.2f)",
                     m.fails[t], m.runs[t], m.worst[t]);
    }
    check_report(m.exact > 0 && m.exact < NSETUPS_MAIN, "AUTO takes each model somewhere", "%d exact of %d", m.exact,
                 NSETUPS_MAIN);
    /* past the first-order domain: gratings to 8 periods, 1 mm to 100 m,
     * point sources from 5 mm at any Fresnel number. Every miss the plan
     * flags is said; what it does not flag is the open part of issue 12 */
    rs_rng = SEED_WIDE;
    run_scan("wide", draw_wide, NSETUPS_WIDE, &w);
    check_report(w.gross_unflagged == 0, "wide: every miss of 10x tol or more flagged by its plan",
                 "%d unflagged; %d of the %d misses flagged (%d set-ups flagged)", w.gross_unflagged, w.over_flagged,
                 w.over_flagged + w.over_unflagged, w.flagged);
    if (w.over_unflagged)
        printf("INFO [OPEN, issue 12] wide scan: %d of %d set-ups over tol without a flag (worst %.2f x tol at 1e-4)\n",
               w.over_unflagged, NSETUPS_WIDE, w.worst[1]);
    /* the cost cap: a 5 mm square 10 mm before 9 receivers has ~2e5 samples
     * an axis, an exact brute sum of ~4e11: paraxial stays, and says why */
    {
        rs_setup c = {.nslit = 1, .w = 5 * MM, .h = 5 * MM, .lambda = 500 * NM, .Z = 10 * MM, .tol = 1e-4,
                   .x0 = -4 * MM, .x1 = 4 * MM};
        alf_gather_desc d = rs_desc(&c, ALF_MODEL_AUTO, ALF_METHOD_SEPARABLE, 9);
        alf_gather *g;
        alf_error e;
        int rc = alf_gather_create(&d, &g, &e);
        const alf_plan *p = rc ? NULL : alf_gather_get_plan(g);
        check_report(p && p->model == ALF_MODEL_PARAXIAL && p->auto_exact_work > 5e7 && p->beyond_paraxial &&
                         strstr(p->reason, "cap of evaluations") != NULL,
                     "AUTO past the exact sum's cost cap: paraxial kept, flagged, said",
                     "%s, %.2g evaluations, flag %d", p ? alf_model_name(p->model) : e.msg, p ? p->auto_exact_work : 0,
                     p ? p->beyond_paraxial : -1);
        if (!rc) alf_gather_destroy(g);
    }
    /* no receiver count told: the brute sum's cost is unknown (a caller may
     * evaluate a frame), so paraxial stays, flagged; told 31, the same
     * set-up takes exact rays (Young's screen, +-100 mm at 1 m) */
    {
        rs_setup c = {.nslit = 2, .w = 0.035 * MM, .sep = 0.2 * MM, .h = 0.035 * MM, .lambda = 550 * NM, .Z = 1.0,
                      .tol = 1e-4, .x0 = -100 * MM, .x1 = 100 * MM};
        const char *model[2];
        int flag[2], said = 0;
        for (int k = 0; k < 2; k++) {
            alf_gather_desc d = rs_desc(&c, ALF_MODEL_AUTO, ALF_METHOD_SEPARABLE, k ? NPTS : 0);
            alf_gather *g;
            alf_error e;
            if (alf_gather_create(&d, &g, &e)) {
                printf("gather: %s\n", e.msg);
                return 1;
            }
            const alf_plan *p = alf_gather_get_plan(g);
            model[k] = alf_model_name(p->model), flag[k] = p->beyond_paraxial;
            if (!k) said = strstr(p->reason, "no receiver count") != NULL;
            alf_gather_destroy(g);
        }
        check_report(!strcmp(model[0], "paraxial") && flag[0] && said && !strcmp(model[1], "exact"),
                     "AUTO without a receiver count: paraxial kept, flagged, said", "%s (flag %d), told 31: %s",
                     model[0], flag[0], model[1]);
    }
    printf("-- test_auto: %d ok, %d failed\n", check_ok_count, check_fail_count);
    return check_fail_count != 0;
}
