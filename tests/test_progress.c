/* test_progress.c - the progress and cancellation hook (alf_progress) of
 * the planner and what is built on it (issue 13): the hook's calls (from
 * the calling thread, non-decreasing fractions from 0 to exactly 1, an
 * estimate at the first), a cancel at the first, a middle and the last call
 * (ALF_ERR_CANCELLED, *out NULL, no call after it; leaks are LeakSanitizer's
 * in `make sanitize`), values byte-identical with and without a hook and for
 * 1 and 2 threads, the tables' nodes equal to the direct gather's to the
 * bit, kept plans kept whatever the hook, and the same through the gather
 * set, the effect, the colour test and a frame. No timing is asserted. */
#include "alf.h"
#include "alf_effect.h"
#include "check.h"
#include "eng_scene.h"
#include "internal.h" /* the tables, for the bitwise check against the direct gather */
#include <omp.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_CALLS 100000

/* What a hook saw. */
/* The calls that cancel: by number, or by what they report. */
#define CANCEL_MIDDLE (-1)       /* the first call strictly between 0 and 1 */
#define CANCEL_LAST (-2)         /* the call that reports 1 */

typedef struct rec {
    int calls, cancel_at;        /* the call (1-based) that returns 1, CANCEL_MIDDLE or _LAST; 0: none */
    int cancelled_at;            /* the call that did */
    int rising, in_range, same_thread, after_cancel;
    double first, last, first_eta, max_gap, t_last;
    const char *first_stage;
    int saw_table;               /* a call in the X x 1/Z table's stage */
    pthread_t caller;
} rec;

static void rec_init(rec *r, int cancel_at)
{
    memset(r, 0, sizeof *r);
    r->cancel_at = cancel_at;
    r->rising = r->in_range = r->same_thread = 1;
    r->last = -1;
    r->caller = pthread_self();
}

static int hook(void *user, double f, double eta, const char *stage)
{
    rec *r = user;
    double t = omp_get_wtime();
    if (r->cancelled_at) r->after_cancel++;
    if (r->calls == 0) r->first = f, r->first_eta = eta, r->first_stage = stage;
    else r->max_gap = fmax(r->max_gap, t - r->t_last);
    r->t_last = t;
    if (f < r->last) r->rising = 0;
    if (!(f >= 0 && f <= 1)) r->in_range = 0;
    if (!pthread_equal(pthread_self(), r->caller)) r->same_thread = 0;
    if (stage && !strcmp(stage, "X x 1/Z table")) r->saw_table = 1;
    r->last = f;
    r->calls++;
    int stop = r->cancel_at > 0 ? r->calls == r->cancel_at
               : r->cancel_at == CANCEL_MIDDLE ? f > 0 && f < 1
               : r->cancel_at == CANCEL_LAST ? f == 1 : 0;
    if (stop && !r->cancelled_at) r->cancelled_at = r->calls;
    return stop;
}

/* A recorder and the hook that feeds it. */
typedef struct hooked {
    rec r;
    alf_progress p;
} hooked;

static const alf_progress *hooked_init(hooked *h, int cancel_at)
{
    rec_init(&h->r, cancel_at);
    h->p = (alf_progress){hook, &h->r};
    return &h->p;
}

/* Young's slits on a deep box of receivers: an X x 1/Z table of some
 * 30 000 nodes on each axis, long enough for reports between the first
 * and the last. */
static alf_gather_desc young(void)
{
    alf_gather_desc d;
    memset(&d, 0, sizeof d);
    d.occ = (alf_occluder){.u = {1, 0, 0}, .v = {0, 1, 0},
                           .x = {.kind = ALF_TX_SLITS, .width = 35e-6, .count = 2, .separation = 0.2e-3},
                           .y = {.kind = ALF_TX_SLITS, .width = 35e-6}};
    d.src = (alf_source){.kind = ALF_SOURCE_PLANE, .dir = {0, 0, 1}};
    d.lambda = 550e-9;
    d.method = ALF_METHOD_TABLE;
    d.far_field = -1;
    d.receivers = (alf_box){{-0.01, -0.01, 0.9}, {0.01, 0.01, 1.1}};
    /* tol 1e-6: with the Gauss rule's fewer samples a 1e-4 plan ends between
     * two reports on a quiet machine */
    d.tol = 1e-6;
    return d;
}

/* Bitwise equality of two gathers' irradiance over a grid of the box. */
static int same_values(const alf_gather *a, const alf_gather *b, const alf_box *box)
{
    for (int i = 0; i <= 40; i++)
        for (int j = 0; j <= 40; j++)
            for (int k = 0; k <= 2; k++) {
                double X = box->lo[0] + (box->hi[0] - box->lo[0]) * i / 40.0;
                double Y = box->lo[1] + (box->hi[1] - box->lo[1]) * j / 40.0;
                double Z = box->lo[2] + (box->hi[2] - box->lo[2]) * k / 2.0;
                double u = alf_gather_irradiance_local(a, X, Y, Z), v = alf_gather_irradiance_local(b, X, Y, Z);
                if (memcmp(&u, &v, sizeof u)) return 0;
            }
    return 1;
}

static int same_tables(const alf_gather *a, const alf_gather *b)
{
    for (int k = 0; k < 2; k++) {
        int tn[2], tnz[2];
        double x0, dx, u0, du;
        const double *ta = alf__gather_table(a, k, &tn[0], &tnz[0], &x0, &dx, &u0, &du);
        const double *tb = alf__gather_table(b, k, &tn[1], &tnz[1], &x0, &dx, &u0, &du);
        if (tn[0] != tn[1] || tnz[0] != tnz[1] || !ta || !tb) return 0;
        if (memcmp(ta, tb, sizeof *ta * (size_t)tn[0] * (size_t)tnz[0])) return 0;
    }
    return 1;
}

static void gather_hook(void)
{
    alf_gather_desc d = young();
    alf_gather *bare, *g, *one;
    alf_error e;
    if (alf_gather_create(&d, &bare, &e)) {
        check_true("young's slits on a deep box: a gather", 0, e.msg);
        return;
    }
    hooked h, h1;
    const rec *r = &h.r, *r1 = &h1.r;
    d.progress = hooked_init(&h, 0);
    double t0 = omp_get_wtime();
    alf_result res = alf_gather_create(&d, &g, &e);
    double took = omp_get_wtime() - t0;
    char what[256];
    snprintf(what, sizeof what, "%d calls (max gap %.3f s), first %g (eta %.3g s of %.3g s), last %g; %s, %s",
             r->calls, r->max_gap, r->first, r->first_eta, took, r->last, r->rising ? "non-decreasing" : "FALLS",
             r->same_thread ? "all from the caller" : "FROM ANOTHER THREAD");
    check_true("gather: calls from 0 to exactly 1, rising, caller's thread",
               !res && r->calls >= 3 && r->first == 0 && r->last == 1 && r->rising && r->in_range && r->same_thread, what);
    check_true("gather: an estimate at the first call, the table's stage seen",
               !res && r->first_eta > 0 && r->first_stage && !strcmp(r->first_stage, "probing samples") && r->saw_table,
               what);
    if (res) {
        alf_gather_destroy(bare);
        return;
    }
    const alf_plan *pa = alf_gather_get_plan(bare), *pb = alf_gather_get_plan(g);
    check_true("gather: the same plan with a hook as without", !memcmp(pa, pb, sizeof *pa), pb->reason);
    int tables = pa->x.table == ALF_TABLE_BUILT && pa->y.table == ALF_TABLE_BUILT;
    check_true("gather: the same tables and irradiance, to the bit",
               tables && same_tables(bare, g) && same_values(bare, g, &d.receivers),
               tables ? "both axes tabulated" : "NO TABLE BUILT");
    /* one thread against the default (two on this machine), both hooked */
    int nth = omp_get_max_threads();
    omp_set_num_threads(1);
    d.progress = hooked_init(&h1, 0);
    alf_result res1 = alf_gather_create(&d, &one, &e);
    omp_set_num_threads(nth);
    snprintf(what, sizeof what, "%d threads against 1: %d and %d calls", nth, r->calls, r1->calls);
    check_true("gather: the same tables and irradiance on 1 thread", !res1 && same_tables(one, g) &&
               same_values(one, g, &d.receivers) && r1->last == 1 && r1->rising, what);
    if (!res1) alf_gather_destroy(one);
    alf_gather_destroy(g);
    alf_gather_destroy(bare);
}

/* A table's nodes are the direct gather's sums at the nodes, to the bit:
 * the table's polled loop does the same additions in the same order. */
static void nodes_are_direct(void)
{
    alf_gather_desc d = young();
    alf_gather *t, *s;
    alf_error e;
    hooked h;
    d.progress = hooked_init(&h, 0);
    d.samples = 9000; /* more than a poll's worth: each node's sum is polled in chunks */
    d.receivers = (alf_box){{-0.01, -0.01, 1.0}, {0.01, 0.01, 1.0}};
    if (alf_gather_create(&d, &t, &e)) {
        check_true("table nodes: a table gather", 0, e.msg);
        return;
    }
    d.method = ALF_METHOD_SEPARABLE;
    d.progress = NULL;
    if (alf_gather_create(&d, &s, &e)) {
        alf_gather_destroy(t);
        check_true("table nodes: a separable gather", 0, e.msg);
        return;
    }
    long nodes = 0, differ = 0;
    for (int k = 0; k < 2; k++) {
        int tn, tnz;
        double x0, dx, u0, du;
        const double *tab = alf__gather_table(t, k, &tn, &tnz, &x0, &dx, &u0, &du);
        for (int iz = 0; tab && iz < tnz; iz++)
            for (int ix = 0; ix < tn; ix++) {
                double v = alf_gather_axis(s, k, x0 + (double)ix * dx, 1.0 / (u0 + (double)iz * du));
                differ += memcmp(&v, &tab[(size_t)iz * tn + ix], sizeof v) != 0;
                nodes++;
            }
    }
    char what[160];
    snprintf(what, sizeof what, "%ld nodes, %ld differ; %d samples on x (polled every %d)", nodes, differ,
             alf_gather_get_plan(t)->x.samples, ALF__POLL_EVALS);
    check_true("table nodes equal the direct gather's, to the bit",
               nodes > 500 && differ == 0 && alf_gather_get_plan(t)->x.samples > ALF__POLL_EVALS, what);
    alf_gather_destroy(s);
    alf_gather_destroy(t);
}

static void gather_cancel(void)
{
    int at[3] = {1, CANCEL_MIDDLE, CANCEL_LAST};
    const char *names[3] = {"gather: cancel at the first call", "gather: cancel at a middle call",
                            "gather: cancel at the last call"};
    for (int q = 0; q < 3; q++) {
        alf_gather_desc d = young();
        rec r;
        rec_init(&r, at[q]);
        alf_progress p = {hook, &r};
        d.progress = &p;
        alf_gather *g = (alf_gather *)&d; /* not NULL: create must clear it */
        alf_error e;
        alf_result res = alf_gather_create(&d, &g, &e);
        char what[320];
        snprintf(what, sizeof what, "at call %d (fraction %g): %s, out %s, %d calls after; '%s'", r.cancelled_at, r.last,
                 alf_result_str(res), g ? "SET" : "NULL", r.after_cancel, e.msg);
        check_true(names[q], res == ALF_ERR_CANCELLED && e.code == ALF_ERR_CANCELLED && !g && r.cancelled_at == r.calls &&
                   (q != 1 || r.cancelled_at > 1) && r.after_cancel == 0 && strstr(e.msg, "cancelled"), what);
        alf_gather_destroy(g);
    }
    check_true("alf_result_str(ALF_ERR_CANCELLED)", !strcmp(alf_result_str(ALF_ERR_CANCELLED), "cancelled"),
               alf_result_str(ALF_ERR_CANCELLED));
}

/* The set keeps a gather whose desc differs only in its hook; a cancelled
 * update leaves the set as it was. */
static void set_keeps(void)
{
    alf_gather_set *s;
    alf_error e;
    if (alf_gather_set_create(&s, &e)) return;
    alf_gather_desc d = young();
    d.receivers.lo[2] = d.receivers.hi[2] = 1.0; /* quick */
    rec ra, rb, rc;
    rec_init(&ra, 0), rec_init(&rb, 0), rec_init(&rc, 1);
    alf_progress pa = {hook, &ra}, pb = {hook, &rb}, pc = {hook, &rc};
    int kept = -1, planned = -1;
    d.progress = &pa;
    alf_result r1 = alf_gather_set_update(s, &d, 1, &kept, &planned, &e);
    const alf_gather *g1 = alf_gather_set_get(s, 0);
    char what[256];
    snprintf(what, sizeof what, "%s: %d kept, %d planned; %d calls, last %g", alf_result_str(r1), kept, planned,
             ra.calls, ra.last);
    check_true("set: a new gather reported to its desc's hook", !r1 && planned == 1 && ra.calls >= 2 && ra.first == 0 &&
               ra.last == 1 && ra.rising, what);
    d.progress = &pb;
    alf_result r2 = alf_gather_set_update(s, &d, 1, &kept, &planned, &e);
    snprintf(what, sizeof what, "%s: %d kept, %d planned, the same gather %s; the new hook's %d calls, last %g",
             alf_result_str(r2), kept, planned, alf_gather_set_get(s, 0) == g1 ? "yes" : "NO", rb.calls, rb.last);
    check_true("set: another hook keeps the plan", !r2 && kept == 1 && planned == 0 && alf_gather_set_get(s, 0) == g1 &&
               rb.last == 1, what);
    d.tol = 1e-5;
    d.progress = &pc;
    alf_result r3 = alf_gather_set_update(s, &d, 1, &kept, &planned, &e);
    snprintf(what, sizeof what, "%s, the old gather %s", alf_result_str(r3), alf_gather_set_get(s, 0) == g1 ? "kept" : "LOST");
    check_true("set: a cancelled update keeps what the set had", r3 == ALF_ERR_CANCELLED && alf_gather_set_get(s, 0) == g1,
               what);
    alf_gather_set_destroy(s);
}

static alf_effect_desc young_effect(const alf_progress *p)
{
    alf_gather_desc g = young();
    alf_effect_desc d;
    memset(&d, 0, sizeof d);
    d.occ = g.occ;
    d.src = g.src;
    d.nwavelengths = 3;
    d.lo_nm = 400, d.hi_nm = 700;
    d.has_receivers = 1;
    d.receivers = (alf_box){{-0.01, -0.01, 1.0}, {0.01, 0.01, 1.0}};
    d.progress = p;
    return d;
}

static void effect_keeps(void)
{
    rec ra, rb, rc;
    rec_init(&ra, 0), rec_init(&rb, 0), rec_init(&rc, CANCEL_MIDDLE);
    alf_progress pa = {hook, &ra}, pb = {hook, &rb}, pc = {hook, &rc};
    alf_effect_desc d = young_effect(&pa);
    alf_effect *fx;
    alf_error e;
    if (alf_effect_create(&d, &fx, &e)) {
        check_true("effect: created", 0, e.msg);
        return;
    }
    const alf_gather *g0 = alf_effect_get_gather(fx, 0);
    int a_calls = ra.calls;
    d.progress = &pb;
    alf_result r = alf_effect_update(fx, &d, &e);
    char what[256];
    snprintf(what, sizeof what, "create: %d calls, last %g; update: %s, the same gather %s, %d calls", a_calls, ra.last,
             alf_result_str(r), alf_effect_get_gather(fx, 0) == g0 ? "yes" : "NO", ra.calls - a_calls + rb.calls);
    check_true("effect: an update of the hook alone keeps the plan", a_calls >= 2 && ra.last == 1 && !r &&
               alf_effect_get_gather(fx, 0) == g0 && ra.calls == a_calls && rb.calls == 0, what);
    alf_box wider = {{-0.02, -0.02, 1.0}, {0.02, 0.02, 1.0}};
    r = alf_effect_plan_box(fx, &wider, &e);
    snprintf(what, sizeof what, "%s; the new hook %d calls (last %g), the old %d more", alf_result_str(r), rb.calls,
             rb.last, ra.calls - a_calls);
    check_true("effect: the next plan reports to the new hook", !r && rb.calls >= 2 && rb.last == 1 && ra.calls == a_calls,
               what);
    const alf_gather *g1 = alf_effect_get_gather(fx, 0);
    alf_effect_info before, after;
    alf_effect_get_info(fx, &before);
    /* a new configuration's plan cancelled: the effect as it was */
    d.progress = &pc;
    d.tol = 1e-9; /* long enough for a middle report on a quiet machine */
    d.receivers = wider;
    r = alf_effect_update(fx, &d, &e);
    alf_effect_get_info(fx, &after);
    snprintf(what, sizeof what, "%s at call %d; gather %s, plan %s", alf_result_str(r), rc.cancelled_at,
             alf_effect_get_gather(fx, 0) == g1 ? "kept" : "LOST",
             !memcmp(&before, &after, sizeof before) ? "kept" : "CHANGED");
    check_true("effect: a cancelled update keeps the effect as it was", r == ALF_ERR_CANCELLED && rc.cancelled_at > 1 &&
               alf_effect_get_gather(fx, 0) == g1 && !memcmp(&before, &after, sizeof before), what);
    /* a plan cancelled: the one before stays (the update changes the hook alone) */
    d = young_effect(&pc);
    rec_init(&rc, CANCEL_LAST);
    alf_result ru = alf_effect_update(fx, &d, &e);
    alf_box wide = {{-0.03, -0.03, 1.0}, {0.03, 0.03, 1.0}};
    r = alf_effect_plan_box(fx, &wide, &e);
    alf_effect_get_info(fx, &after);
    snprintf(what, sizeof what, "update %s; plan %s at call %d; gather %s, plan %s", alf_result_str(ru), alf_result_str(r),
             rc.cancelled_at, alf_effect_get_gather(fx, 0) == g1 ? "kept" : "LOST",
             !memcmp(&before, &after, sizeof before) ? "kept" : "CHANGED");
    check_true("effect: a cancelled plan keeps the one before", !ru && r == ALF_ERR_CANCELLED && rc.cancelled_at > 0 &&
               alf_effect_get_gather(fx, 0) == g1 && !memcmp(&before, &after, sizeof before), what);
    alf_effect_destroy(fx);
}

static void colour_test(void)
{
    alf_gather_desc d = young();
    d.method = ALF_METHOD_SEPARABLE;
    d.far_field = 0;
    d.receivers = (alf_box){{-0.005, -0.002, 1.0}, {0.005, 0.002, 1.0}};
    alf_spectrum_choice bare, hooked, untouched;
    alf_error e;
    if (alf_spectrum_choose(&d, 380, 780, 0, &bare, &e)) {
        check_true("colour test: runs", 0, e.msg);
        return;
    }
    rec r;
    rec_init(&r, 0);
    alf_progress p = {hook, &r};
    d.progress = &p;
    alf_result res = alf_spectrum_choose(&d, 380, 780, 0, &hooked, &e);
    char what[256];
    snprintf(what, sizeof what, "%d calls, first %g, last %g, %s; choice %d (%s)", r.calls, r.first, r.last,
             r.rising ? "rising" : "FALLS", hooked.n, !memcmp(&bare, &hooked, sizeof bare) ? "the same" : "DIFFERS");
    check_true("colour test: hook from 0 to 1 on the caller's thread, the same choice",
               !res && r.calls >= 3 && r.first == 0 && r.last == 1 && r.rising && r.same_thread &&
                   !memcmp(&bare, &hooked, sizeof bare), what);
    int at[2] = {1, CANCEL_MIDDLE};
    for (int q = 0; q < 2; q++) {
        rec c;
        rec_init(&c, at[q]);
        alf_progress pc = {hook, &c};
        d.progress = &pc;
        memset(&untouched, 0x5a, sizeof untouched);
        alf_spectrum_choice out = untouched;
        res = alf_spectrum_choose(&d, 380, 780, 0, &out, &e);
        snprintf(what, sizeof what, "call %d (fraction %g): %s, out %s, %d calls after", c.cancelled_at, c.last,
                 alf_result_str(res), !memcmp(&out, &untouched, sizeof out) ? "untouched" : "WRITTEN", c.after_cancel);
        check_true(q ? "colour test: cancel at a middle call" : "colour test: cancel at the first call",
                   res == ALF_ERR_CANCELLED && c.cancelled_at == (q ? c.calls : 1) && c.last < 1 &&
                       !memcmp(&out, &untouched, sizeof out) && c.after_cancel == 0, what);
    }
}

/* What a frame's hook saw, by stage. */
typedef struct frame_rec {
    rec plan, lines, render; /* the planner's stages, a screen's line gathers (its own stage), the tiles */
    int order_ok, in_render, cancel_plan;
} frame_rec;

static int frame_hook(void *user, double f, double eta, const char *stage)
{
    frame_rec *r = user;
    if (!strcmp(stage, "planning: lines")) {
        if (r->in_render || r->plan.calls == 0) r->order_ok = 0;
        return hook(&r->lines, f, eta, stage);
    }
    if (!strncmp(stage, "planning", 8)) {
        if (r->in_render || r->lines.calls) r->order_ok = 0;
        return hook(&r->plan, f, eta, stage) || (r->cancel_plan && r->plan.calls >= 2);
    }
    r->in_render = 1;
    return hook(&r->render, f, eta, stage);
}

static void frame(void)
{
    eng_scene s;
    eng_error e;
    eng_scene_overrides ov;
    eng_scene_overrides_init(&ov);
    ov.screen_mm = 20;
    if (eng_scene_builtin("young", &ov, &s, &e)) {
        check_true("frame: young", 0, e.msg);
        return;
    }
    s.render.w = s.render.h = 96;
    s.render.tol = 1e-5;
    eng_frame *bare, *f;
    if (eng_frame_create(96, 96, 1, &bare, &e) || eng_frame_create(96, 96, 1, &f, &e)) {
        check_true("frame: created", 0, e.msg);
        return;
    }
    frame_rec r;
    memset(&r, 0, sizeof r);
    r.order_ok = 1;
    rec_init(&r.plan, 0), rec_init(&r.render, 0);
    r.cancel_plan = 1;
    eng_frame_set_progress(f, frame_hook, &r);
    eng_result c = eng_frame_render(&s, f, &e);
    char what[512];
    snprintf(what, sizeof what, "%s after %d planning calls, %d rendering ('%s')", eng_result_str(c), r.plan.calls,
             r.render.calls, e.msg);
    check_true("frame: a cancel while planning is ENG_ERR_CANCELLED", c == ENG_ERR_CANCELLED && r.plan.calls == 2 &&
               r.render.calls == 0, what);
    memset(&r, 0, sizeof r);
    r.order_ok = 1;
    rec_init(&r.plan, 0), rec_init(&r.lines, 0), rec_init(&r.render, 0);
    eng_result rb = eng_frame_render(&s, bare, &e), rf = eng_frame_render(&s, f, &e);
    snprintf(what, sizeof what, "planning %d calls (%g to %g), lines %d (%g to %g), rendering %d (%g to %g), %s; "
             "pixels %s", r.plan.calls, r.plan.first, r.plan.last, r.lines.calls, r.lines.first, r.lines.last,
             r.render.calls, r.render.first, r.render.last,
             r.order_ok ? "planning first" : "PLANNING AFTER RENDERING",
             !rb && !rf && !memcmp(bare->png->pixels, f->png->pixels, (size_t)f->png->stride * f->h) &&
                     !memcmp(bare->irr, f->irr, sizeof *f->irr * 96 * 96)
                 ? "the same"
                 : "DIFFER");
    check_true("frame: planning, lines and rendering each rise to 1; the frame the same as without",
               !rb && !rf && r.plan.calls >= 2 && r.plan.first == 0 && r.plan.last == 1 && r.plan.rising &&
                   r.lines.calls >= 2 && r.lines.last == 1 && r.lines.rising &&
                   r.render.last == 1 && r.render.rising && r.order_ok &&
                   !memcmp(bare->png->pixels, f->png->pixels, (size_t)f->png->stride * f->h) &&
                   !memcmp(bare->irr, f->irr, sizeof *f->irr * 96 * 96),
               what);
    eng_frame_destroy(f);
    eng_frame_destroy(bare);
}

int main(void)
{
    gather_hook();
    nodes_are_direct();
    gather_cancel();
    set_keeps();
    effect_keeps();
    colour_test();
    frame();
    return check_summary("test_progress");
}
