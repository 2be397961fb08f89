/* eng_accum.c - progressive refinement and temporal accumulation over
 * frames (the viewer's loop; eng_scene.h). The plan is the surface shader's
 * alf_effect with progressive levels; the history lives in the pattern's
 * space. */
#include "eng_shade.h"
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#define ACCUM_LEVELS 4          /* 27 fine samples per level-0 sample */
/* History is reused from a point at most this fraction of the local fringe
 * spacing away (the drift of the reused sums, kept with them, is bounded by
 * it). The drift's error must stay below a fresh level 0's: on the wavy mesh
 * at the default tol the stale sums erred by 1.3, 0.8 and 0.5 % rms of peak
 * at 0.1, 0.05 and 0.03 against 0.7 % for a fresh level 0 (the Gauss-rule
 * planner's halved share per axis made level 0 finer: it was 2.0 %). */
#define REUSE_FRACTION 0.03
#define REUSE_RADIUS 6          /* pixels searched for a surface point's history */
#define MAX_LEVELS_ACCUM 8

/* The history lives in the pattern's space: each pixel keeps its partial
 * sums and the occluder-frame point they were gathered at. The pattern is
 * fixed in that space while meshes move through it, so a pixel takes over
 * the history of whichever nearby pixel last saw (nearly) the same point. */
typedef struct history {
    double *acc;                /* per pixel, per wavelength: x sum, y sum, x points, y points */
    double *loc;                /* per pixel: occluder-frame point of the sums */
    signed char *lev;           /* per pixel: levels done, 0 none */
} history;

struct eng_accum {
    int w, h, nl, L;
    int have;                   /* a plan and history exist */
    eng_scene key;              /* the scene the history belongs to */
    eng_renderer *r;            /* meshes, G-buffer, shadow map and the effect (planned with keep_inside) */
    history hist[2];
    int cur;
    int planned;                /* the last step's plan lit something */
    unsigned char *lit;
    double *credit;             /* per pixel: samples it may still spend, carried between steps */
    eng_accum_status st;
};

static void history_free(history *h)
{
    free(h->acc), free(h->loc), free(h->lev);
    memset(h, 0, sizeof *h);
}

static int history_alloc(history *h, size_t n, int nl)
{
    history_free(h);
    h->acc = calloc(n * (size_t)nl * 4, sizeof *h->acc);
    h->loc = calloc(n * 3, sizeof *h->loc);
    h->lev = calloc(n, 1);
    return h->acc && h->loc && h->lev;
}

double eng_accum_bytes(const eng_scene *s)
{
    double px = (double)s->render.w * s->render.h, nl = s->spectrum.n;
    double hist = px * (nl * 4 * sizeof(double) + 3 * sizeof(double) + sizeof(signed char));
    return 2 * hist + px * (1 + sizeof(double)) + eng_scene_bytes(s);
}

eng_result eng_accum_create(int w, int h, eng_accum **out, eng_error *err)
{
    *out = NULL;
    if (w < 1 || h < 1 || w > ENG_MAX_DIM || h > ENG_MAX_DIM)
        return eng_fail(err, ENG_ERR_PARAM, "accumulation size %dx%d is outside 1..%d", w, h, ENG_MAX_DIM);
    eng_accum *a = calloc(1, sizeof *a);
    if (!a || !(a->lit = calloc((size_t)w * h, 1)) || !(a->credit = calloc((size_t)w * h, sizeof *a->credit)) ||
        eng_renderer_create(&a->r, NULL)) {
        if (a) free(a->lit), free(a->credit);
        free(a);
        return eng_fail(err, ENG_ERR_ALLOC, "accumulation: out of memory for %dx%d", w, h);
    }
    a->w = w, a->h = h;
    *out = a;
    return ENG_OK;
}

void eng_accum_destroy(eng_accum *a)
{
    if (!a) return;
    eng_renderer_destroy(a->r);
    history_free(&a->hist[0]);
    history_free(&a->hist[1]);
    free(a->lit);
    free(a->credit);
    free(a);
}

eng_accum_status eng_accum_get_status(const eng_accum *a) { return a->st; }

/* What one step's pixels share (read-only but for their own entries). */
typedef struct step_ctx {
    eng_accum *a;
    const eng_scene *s;
    const eng_gbuffer *gb;
    const alf_effect *fx;
    eng_frame *f;
    const history *old;
    history *nw;
    const long *cost;
    int L, nl, W, H;
    long budget;
    int moved, temporal;
} step_ctx;

/* Whose history pixel (i, j) takes: its own while nothing moves; under
 * motion the nearest point in pattern space within REUSE_RADIUS; -1 none. */
static long history_source(const step_ctx *c, int i, int j, const double loc[3], long *kept)
{
    size_t k = (size_t)j * c->W + i;
    long src = -1;
    if (!c->moved) return c->old->lev[k] > 0 ? (long)k : -1;
    if (!c->temporal) return -1;
    double best = REUSE_FRACTION;
    for (int dj = -REUSE_RADIUS; dj <= REUSE_RADIUS; dj++)
        for (int di = -REUSE_RADIUS; di <= REUSE_RADIUS; di++) {
            int ii = i + di, jj = j + dj;
            if (ii < 0 || jj < 0 || ii >= c->W || jj >= c->H) continue;
            size_t q = (size_t)jj * c->W + ii;
            if (c->old->lev[q] <= 0) continue;
            double sh = alf_effect_pattern_shift(c->fx, c->s->spectrum.lambda[0], loc, c->old->loc + 3 * q);
            if (sh < best) best = sh, src = (long)q;
        }
    if (src >= 0) (*kept)++;
    return src;
}

/* One lit pixel: take over history, spend the budget on whole levels, write
 * the partial gather into the raw frame. Returns the levels done and in *sd
 * the samples they hold. */
static int accum_pixel(const step_ctx *c, int i, int j, long *kept, long *sd)
{
    size_t k = (size_t)j * c->W + i;
    int nl = c->nl, L = c->L;
    long budget = c->budget;
    double loc[3];
    alf_effect_to_local(c->fx, c->gb->pos + 3 * k, loc);
    double *ac = c->nw->acc + k * (size_t)nl * 4;
    long src = history_source(c, i, j, loc, kept);
    int lev = 0;
    /* the point the sums were started at: kept with the history, so that
     * drift over many frames is bounded by REUSE_FRACTION */
    const double *from = loc;
    if (src >= 0) {
        lev = c->old->lev[src];
        memcpy(ac, c->old->acc + (size_t)src * nl * 4, sizeof *ac * (size_t)nl * 4);
        from = c->old->loc + 3 * (size_t)src;
    } else {
        for (int l = 0; l < nl; l++) {
            const alf_gather *g = alf_effect_get_gather(c->fx, l);
            ac[4 * l] = ac[4 * l + 1] = 0;
            ac[4 * l + 2] = alf_gather_axis_points(g, 0, loc[0], loc[2]);
            ac[4 * l + 3] = alf_gather_axis_points(g, 1, loc[1], loc[2]);
        }
    }
    /* budget 0: one level a step. Otherwise each pixel earns `budget`
     * samples a step and spends them on whole levels; a pixel starting
     * afresh always does level 0 (it has nothing to show), and fresh pixels
     * start with staggered credit so the expensive levels spread over steps
     * instead of landing on one. */
    double *cr = &c->a->credit[k];
    if (lev == 0) cr[0] = budget > 0 ? budget * (double)((k * 2654435761u) % 1024u) / 1024.0 : 0;
    cr[0] += (double)budget;
    while (lev < L) {
        if (budget > 0 && lev > 0 && cr[0] < (double)c->cost[lev]) break;
        for (int l = 0; l < nl; l++) {
            const alf_gather *g = alf_effect_get_gather(c->fx, l);
            ac[4 * l] += alf_gather_axis_level(g, 0, lev, loc[0], loc[2]);
            ac[4 * l + 1] += alf_gather_axis_level(g, 1, lev, loc[1], loc[2]);
        }
        cr[0] -= (double)c->cost[lev];
        lev++;
        if (budget == 0) break;
    }
    if (cr[0] < 0) cr[0] = 0;
    c->nw->lev[k] = (signed char)lev;
    if (lev == L) c->a->lit[k] = 2;
    memcpy(c->nw->loc + 3 * k, from, sizeof loc);
    for (int l = 0; l < nl; l++) {
        const alf_gather *g = alf_effect_get_gather(c->fx, l);
        double ix = alf_gather_axis_partial(g, 0, lev, ac[4 * l], ac[4 * l + 2], loc[2]);
        double iy = alf_gather_axis_partial(g, 1, lev, ac[4 * l + 1], ac[4 * l + 3], loc[2]);
        c->f->irr[k * nl + l] = eng_float(ix * iy);
    }
    *sd = 0;
    for (int l = 0; l < lev; l++) *sd += c->cost[l];
    return lev;
}

eng_result eng_accum_step(eng_accum *a, const eng_scene *s, long budget, int temporal, eng_frame *f, eng_error *err)
{
    eng_result r;
    double t0 = omp_get_wtime();
    if ((r = eng_scene_check(s, err))) return r;
    if (s->shading != ENG_SHADE_SURFACE) {
        /* lens and fabric are one pass: nothing to accumulate */
        a->st = (eng_accum_status){1, 1, 0, 0, 1, 0, 0.0};
        return eng_frame_render(s, f, err);
    }
    if (f->w != a->w || f->h != a->h || s->render.w != a->w || s->render.h != a->h || f->nl != s->spectrum.n)
        return eng_fail(err, ENG_ERR_PARAM, "accumulation %dx%d: frame %dx%d x %d or scene %dx%d does not match", a->w,
                        a->h, f->w, f->h, f->nl, s->render.w, s->render.h);
    if (budget < 0) return eng_fail(err, ENG_ERR_PARAM, "accumulation budget = %ld must be >= 0", budget);
    const eng_gbuffer *gb;
    if ((r = eng_renderer_gbuffer(a->r, s, &gb, err))) return r;
    double t1 = omp_get_wtime();
    size_t n = (size_t)a->w * a->h;
    int levels = s->render.levels > 1 ? s->render.levels : ACCUM_LEVELS;
    /* The plan is kept while every lit pixel stays inside it (keep_inside):
     * a pixel's history is worth more than a tighter plan. */
    if ((r = eng_surface_prepare(a->r, s, ALF_METHOD_SEPARABLE, levels, 1, err))) return r;
    alf_effect_info info;
    alf_effect_get_info(a->r->surface.fx, &info);
    int planned = a->r->surface.planned;
    /* what the picture's inset and alf-view's framing read, as a render sets them */
    f->receivers = planned ? info.box : (alf_box){{0, 0, 0}, {0, 0, 0}};
    f->has_spot = planned && a->r->surface.has_spot;
    f->spot = a->r->surface.spot;
    /* History holds partial sums of the plan's gathers: it stays valid while
     * alf kept every gather (the effect's keep_inside), and only then. */
    int reset = !a->have || (planned && !info.kept) || planned != a->planned;
    int moved = !reset && memcmp(&a->key, s, sizeof *s) != 0;
    if (reset) {
        a->L = levels;
        a->nl = s->spectrum.n;
        a->have = 0;
        if (!history_alloc(&a->hist[0], n, a->nl) || !history_alloc(&a->hist[1], n, a->nl))
            return eng_fail(err, ENG_ERR_ALLOC, "accumulation: out of memory");
        a->have = 1;
    }
    a->planned = planned;
    a->key = *s;
    memset(f->irr, 0, sizeof *f->irr * n * (size_t)f->nl);
    memset(&f->plan, 0, sizeof f->plan);
    const alf_effect *fx = a->r->surface.fx;
    const unsigned char *lit_now = a->r->surface.lit;
    const history *old = &a->hist[a->cur];
    history *nw = &a->hist[1 - a->cur];
    int L = a->L, nl = a->nl, W = a->w, H = a->h;
    long cost[MAX_LEVELS_ACCUM], total = 0;
    const alf_gather *g0 = planned ? alf_effect_get_gather(fx, 0) : NULL;
    for (int l = 0; l < L && g0; l++) {
        int cx = alf_gather_level_samples(g0, 0, l), cy = alf_gather_level_samples(g0, 1, l);
        cost[l] = cx > cy ? cx : cy;
        total += cost[l];
    }
    long lit_n = 0, kept = 0, done_min = L, samples_min = total;
    step_ctx c = {a, s, gb, fx, f, old, nw, cost, L, nl, W, H, budget, moved, temporal};
    eng_tile_grid grid = gb->grid;
#pragma omp parallel for schedule(dynamic, 1) reduction(+ : lit_n, kept) reduction(min : done_min, samples_min)
    for (int t = 0; t < grid.count; t++) {
        eng_rect rc = eng_tile_grid_rect(&grid, t);
        for (int j = rc.y0; j < rc.y1; j++)
            for (int i = rc.x0; i < rc.x1; i++) {
                size_t k = (size_t)j * W + i;
                a->lit[k] = planned && lit_now[k];
                nw->lev[k] = 0;
                if (!a->lit[k]) continue;
                lit_n++;
                long sd;
                int lev = accum_pixel(&c, i, j, &kept, &sd);
                if (lev < done_min) done_min = lev;
                if (sd < samples_min) samples_min = sd;
            }
    }
    a->cur = 1 - a->cur;
    if (planned) f->plan = info.plan;
    a->r->surface.prefilled = a->lit;
    eng_result cancel = eng_shade_tiles(&eng_shader_surface, a->r, s, f);
    a->r->surface.prefilled = NULL;
    if (cancel) return eng_fail(err, cancel, "%s: accumulation step cancelled", s->name);
    eng_frame_resolve(s, f);
    double t2 = omp_get_wtime();
    f->ms_gbuffer = 1e3 * (t1 - t0);
    f->ms_shade = 1e3 * (t2 - t1);
    f->ms_total = 1e3 * (t2 - t0);
    a->st.levels = L;
    a->st.level = lit_n ? (int)done_min : L;
    a->st.samples_total = total;
    a->st.samples_done = lit_n ? samples_min : total;
    a->st.converged = a->st.level >= L;
    a->st.reset = reset;
    a->st.reused = lit_n ? (double)kept / lit_n : 0.0;
    eng_frame_summarise(s, f);
    return ENG_OK;
}

