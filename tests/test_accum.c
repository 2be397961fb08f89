/* test_accum.c - progressive refinement and temporal accumulation. */
#include "check.h"
#include "eng_scene.h"
#include "frames.h"
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define LEVELS 4
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static void step(eng_accum *a, const eng_scene *s, long budget, int temporal, eng_frame *f)
{
    eng_error e;
    if (eng_accum_step(a, s, budget, temporal, f, &e)) {
        printf("accum step: %s\n", e.msg);
        exit(1);
    }
}

/* The one-shot frame the accumulation must converge to. */
static eng_frame *exact(const eng_scene *s)
{
    eng_scene x = *s;
    x.render.method = ALF_METHOD_SEPARABLE;
    x.render.levels = LEVELS;
    eng_frame *f = frame_for(&x);
    eng_error e;
    if (eng_frame_render(&x, f, &e)) {
        printf("render: %s\n", e.msg);
        exit(1);
    }
    return f;
}

/* Root-mean-square difference over the pixels b lights, and b's peak. */
static double rms_diff(const eng_frame *a, const eng_frame *b, double *peak)
{
    double d = 0, p = 0;
    long n = 0;
    for (size_t k = 0; k < (size_t)a->w * a->h * a->nl; k++) {
        if (b->irr[k] == 0) continue;
        d += (a->irr[k] - b->irr[k]) * (double)(a->irr[k] - b->irr[k]);
        p = fmax(p, fabs(b->irr[k]));
        n++;
    }
    if (peak) *peak = p;
    return n ? sqrt(d / n) : 0;
}

static double max_diff(const eng_frame *a, const eng_frame *b, double *peak)
{
    double d = 0, p = 0;
    for (size_t k = 0; k < (size_t)a->w * a->h * a->nl; k++) {
        d = fmax(d, fabs(a->irr[k] - b->irr[k]));
        p = fmax(p, fabs(b->irr[k]));
    }
    if (peak) *peak = p;
    return d;
}

/* physics.md Table 1, written out here: the rect's transformer
 * T_rect(x, theta) = 2 (A - 2|x|) sinc(2 (A - 2|x|) theta / lambda) for
 * |x| < A/2, and for slits at centres c_k the sum of T_rect(x - c_k) and,
 * at each pair's midpoint, 2 T_rect(x - (c_j + c_k)/2) cos(2 pi (c_k - c_j) theta / lambda). */
static double t_rect(double x, double theta, double A, double lambda)
{
    double L = A - 2 * fabs(x);
    if (L <= 0) return 0;
    double u = 2 * L * theta / lambda;
    return 2 * L * (u == 0 ? 1 : sin(M_PI * u) / (M_PI * u));
}

/* Midpoint rule on a grid of `per` cells per support interval (each slit
 * and each pair's midpoint, width A), written out here: the flatland gather
 * of physics.md Eq. 5 for a plane wave at normal incidence. */
static double midpoint_axis(const alf_tx_desc *t, double lambda, int per, double X, double Z)
{
    int n = t->count > 1 ? t->count : 1;
    double A = t->width, c[8];
    for (int k = 0; k < n; k++) c[k] = t->center + (k - 0.5 * (n - 1)) * t->separation;
    double s = 0;
    for (int j = 0; j < n; j++)
        for (int k = j; k < n; k++) {
            double m = 0.5 * (c[j] + c[k]), h = A / per, w = j == k ? 1 : 2;
            for (int q = 0; q < per; q++) {
                double x = m - 0.5 * A + (q + 0.5) * h, th = (X - x) / Z;
                s += w * t_rect(x - m, th, A, lambda) * (j == k ? 1 : cos(2 * M_PI * (c[k] - c[j]) * th / lambda)) * h;
            }
        }
    return s / (lambda * Z);
}

static void test_progressive(void)
{
    eng_scene s = scene("young", NULL, 96, 64);
    eng_accum *a;
    eng_error e;
    if (eng_accum_create(96, 64, &a, &e)) exit(1);
    eng_frame *f = frame_for(&s), *fx = exact(&s);
    const alf_plan *plan = &fx->plan;
    int perx = plan->x.samples / plan->x.intervals, pery = plan->y.samples / plan->y.intervals;
    double Z = s.meshes[0].plane.centre[2], lam = s.spectrum.lambda[0], peak;
    double errs[LEVELS];
    int grid_ok = 1, conv_ok = 1;
    double worst_grid = 0;
    for (int k = 1; k <= LEVELS; k++) {
        step(a, &s, 0, 1, f);
        eng_accum_status st = eng_accum_get_status(a);
        if (st.level != k || st.converged != (k == LEVELS)) conv_ok = 0;
        errs[k - 1] = max_diff(f, fx, &peak) / peak;
        /* every intermediate image is the gather on the level's sub-grid */
        int div = 1;
        for (int q = k; q < LEVELS; q++) div *= 3;
        for (int i = 0; i < 96; i += 7) {
            int j = 31;
            double X = -0.5 * s.screen[0] + (i + 0.5) * s.screen[0] / 96;
            double Y = 0.5 * s.screen[1] - (j + 0.5) * s.screen[1] / 64;
            double want = midpoint_axis(&s.occluder.x, lam, perx / div, X, Z) * midpoint_axis(&s.occluder.y, lam, pery / div, Y, Z);
            double got = f->irr[(size_t)j * 96 + i];
            worst_grid = fmax(worst_grid, fabs(got - want) / peak);
        }
    }
    /* the frame stores floats: 2^-24 = 6e-8 of the peak at most */
    if (worst_grid > 1e-7) grid_ok = 0;
    printf("     young: error vs full render after levels 1..%d:", LEVELS);
    for (int k = 0; k < LEVELS; k++) printf(" %.2e", errs[k]);
    printf(" (samples per interval %d, %d, %d, %d)\n", perx / 27, perx / 9, perx / 3, perx);
    char what[128];
    snprintf(what, sizeof what, "worst |partial - midpoint on sub-grid| / peak %.2e <= 1e-7", worst_grid);
    check_true("progressive: each level is the gather on its sub-grid", grid_ok, what);
    check_true("progressive: error falls level by level", errs[0] > errs[1] && errs[1] > errs[2] && errs[2] > errs[3],
               "monotone");
    check_true("progressive: status counts levels, converged at the last", conv_ok, "levels 1..4");
    check_true("progressive: last level byte-identical to the full render",
               !memcmp(f->irr, fx->irr, sizeof *f->irr * 96 * 64) && eng_image_hash(f->png) == eng_image_hash(fx->png),
               "irradiance and PNG pixels");
    /* a further step does no work and changes nothing */
    step(a, &s, 0, 1, f);
    check_true("progressive: converged frame stays identical", !memcmp(f->irr, fx->irr, sizeof *f->irr * 96 * 64),
               "after one more step");

    /* the same at 1 thread */
    omp_set_num_threads(1);
    eng_accum *a1;
    eng_accum_create(96, 64, &a1, &e);
    eng_frame *f1 = frame_for(&s);
    for (int k = 0; k < 2; k++) step(a1, &s, 0, 1, f1);
    omp_set_num_threads(2);
    eng_accum *a2;
    eng_accum_create(96, 64, &a2, &e);
    eng_frame *f2 = frame_for(&s);
    for (int k = 0; k < 2; k++) step(a2, &s, 0, 1, f2);
    check_true("progressive: partial frames identical at 1 and 2 threads",
               !memcmp(f1->irr, f2->irr, sizeof *f1->irr * 96 * 64), "level 2");
    /* A budget below a level's cost: pixels spend whole levels as their
     * credit allows, so convergence takes about total / budget steps and
     * still ends on the full render. */
    eng_accum *ab;
    eng_accum_create(96, 64, &ab, &e);
    long budget = 30, total = eng_accum_get_status(a).samples_total;
    int steps = 0;
    do {
        step(ab, &s, budget, 1, f);
        steps++;
    } while (!eng_accum_get_status(ab).converged && steps < 1000);
    char bw[160];
    snprintf(bw, sizeof bw, "%d steps at %ld samples a step for %ld samples; final frame identical", steps, budget, total);
    check_true("budget below a level: spread over steps, converges to the full render",
               steps >= (total - 12) / budget && steps <= total / budget + 3 &&
                   !memcmp(f->irr, fx->irr, sizeof *f->irr * 96 * 64),
               bw);
    eng_accum_destroy(ab);
    eng_accum_destroy(a1), eng_accum_destroy(a2), eng_accum_destroy(a);
    eng_frame_destroy(f1), eng_frame_destroy(f2), eng_frame_destroy(f), eng_frame_destroy(fx);
}

static void test_temporal(void)
{
    int w = 96, h = 96, frames = 10;
    eng_scene_overrides o;
    eng_scene_overrides_init(&o);
    eng_scene s = scene("wavy", &o, w, h);
    eng_accum *with, *without;
    eng_error e;
    eng_accum_create(w, h, &with, &e);
    eng_accum_create(w, h, &without, &e);
    eng_frame *fw = frame_for(&s), *fo = frame_for(&s);
    long budget = 0;
    int better = 1;
    printf("     wavy, one level per frame (budget %ld): rms error / peak with | without accumulation:\n    ", budget);
    double reused = 0;
    for (int t = 0; t < frames; t++) {
        eng_scene st = s;
        st.time = t / 30.0;
        step(with, &st, budget, 1, fw);
        step(without, &st, budget, 0, fo);
        reused = eng_accum_get_status(with).reused;
        eng_frame *fx = exact(&st);
        double peak, ew = rms_diff(fw, fx, &peak) / peak, eo = rms_diff(fo, fx, NULL) / peak;
        printf(" %d: %.3f|%.3f", t, ew, eo);
        if (t >= 1 && !(ew < eo)) better = 0;
        eng_frame_destroy(fx);
    }
    printf("\n     history reused on %.0f%% of lit pixels in the last frame\n", 100 * reused);
    check_true("temporal: under motion, every frame after the first has lower rms error with accumulation", better,
               "frames 1..9");
    eng_accum_destroy(with), eng_accum_destroy(without);
    eng_frame_destroy(fw), eng_frame_destroy(fo);
}

/* The box at 1024x1024, where its lit spot is some 430 pixels (at 64x64 it
 * was 2): after the jump the frame must differ from the converged one before
 * it, and equal a fresh accumulation's first frame. */
static void test_light_jump(void)
{
    int w = 1024, h = 1024;
    size_t n = (size_t)w * h;
    eng_scene_overrides o;
    eng_scene_overrides_init(&o);
    eng_scene s = scene("box", &o, w, h);
    eng_accum *a, *fresh;
    eng_error e;
    eng_accum_create(w, h, &a, &e);
    eng_accum_create(w, h, &fresh, &e);
    eng_frame *f = frame_for(&s), *g = frame_for(&s);
    for (int k = 0; k < LEVELS; k++) step(a, &s, 0, 1, f);
    int conv = eng_accum_get_status(a).converged;
    long lit0 = 0;
    for (size_t k = 0; k < n; k++) lit0 += f->irr[k] != 0;
    float *before = malloc(sizeof *before * n);
    memcpy(before, f->irr, sizeof *before * n);
    o.light_deg[0] = 5;
    o.light_deg[1] = 200;
    o.have_light = 1;
    eng_scene s2 = scene("box", &o, w, h);
    step(a, &s2, 0, 1, f);
    int reset = eng_accum_get_status(a).reset;
    step(fresh, &s2, 0, 1, g);
    long lit1 = 0, moved = 0, stale = 0;
    for (size_t k = 0; k < n; k++) {
        lit1 += f->irr[k] != 0;
        moved += f->irr[k] != before[k];
        stale += before[k] != 0 && f->irr[k] == before[k];
    }
    char what[160];
    snprintf(what, sizeof what, "%ld lit before, %ld after", lit0, lit1);
    check_true("light jump: the spot has enough pixels before and after", lit0 >= 300 && lit1 >= 300, what);
    snprintf(what, sizeof what, "%ld pixels changed; %ld of the old spot's kept their value", moved, stale);
    check_true("light jump: the frame changed", moved >= 300 && stale == 0, what);
    check_true("light jump: converged before, reset at the jump", conv && reset, "status");
    check_true("light jump: no trace of the old pattern 1 frame after",
               !memcmp(f->irr, g->irr, sizeof *f->irr * n), "equals a fresh accumulation's first frame");
    free(before);
    eng_accum_destroy(a), eng_accum_destroy(fresh);
    eng_frame_destroy(f), eng_frame_destroy(g);
}

int main(void)
{
    omp_set_num_threads(2);
    test_progressive();
    test_temporal();
    test_light_jump();
    return check_summary("test_accum");
}
