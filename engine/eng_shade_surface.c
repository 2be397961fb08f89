/* eng_shade_surface.c - the ALF surfaces: every visible pixel the
 * occluder's beam reaches gets direct light plus the ALF irradiance that
 * alf_effect plans and the gathers return, filtered over its footprint in
 * the picture (the raw frame keeps point samples). */
#include "eng_shade.h"
#include <omp.h>
#include <stdlib.h>
#include <string.h>

/* A surface seen head-on (a planar screen, or any camera looking along the
 * occluder's normal with up along +-v, as the box's inset does): Ix depends
 * on the column and Iy on the row, so each is gathered once per line, at
 * the (X, Z) or (Y, Z) of the line's first lit pixel, with its footprint
 * filter's axis mean for that pixel's half width. A pixel uses the point
 * values where its own coordinates agree to LINE_MATCH of its distance, and
 * the means where its half widths agree as well: the G-buffer's
 * interpolation jitters the last bits of positions along a line, and the
 * pattern does not vary on that scale. Not used with progressive levels,
 * whose one-shot frame must equal the viewer's per-pixel accumulation bit
 * for bit. */
#define LINE_MATCH 1e-12
/* The camera's forward and up against the occluder's n and +-v (unit
 * vectors' difference): 1e-9 rad tilts Z by 1e-9 of the view's width, far
 * beyond LINE_MATCH, so a looser test would only fill lines no pixel uses. */
#define HEAD_ON_TOL 1e-9

/* Per line: key coordinate, Z, half width along the key axis, then per
 * wavelength LINE_PER doubles: the point value, the filter's axis mean, its
 * points and its finest fringe in footprints (alf_effect_footprint_axis). */
enum { LINE_KEY, LINE_Z, LINE_HALF, LINE_VALUES, LINE_POINT = 0, LINE_MEAN, LINE_N, LINE_FRINGE, LINE_PER };

typedef struct eng_lines {
    int n, stride;              /* lines; doubles per line */
    double *v;
    unsigned char *ok;
    size_t nv, nok;             /* capacities: kept between frames */
} eng_lines;

static void lines_free(eng_lines **c)
{
    if (*c) free((*c)->v), free((*c)->ok);
    free(*c);
    *c = NULL;
}

/* The pixel's footprint in the occluder frame: half its extent along X and
 * Y, from the neighbouring pixels of the same surface. */
static void footprint(const alf_effect *fx, const eng_gbuffer *gb, int i, int j, const double loc[3], double half[2])
{
    half[0] = half[1] = 0;
    const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
    size_t k = (size_t)j * gb->w + i;
    for (int q = 0; q < 4; q++) {
        int ii = i + di[q], jj = j + dj[q];
        if (ii < 0 || jj < 0 || ii >= gb->w || jj >= gb->h) continue;
        size_t kk = (size_t)jj * gb->w + ii;
        if (gb->id[kk] != gb->id[k]) continue;
        double nb[3];
        alf_effect_to_local(fx, gb->pos + 3 * kk, nb);
        for (int c = 0; c < 2; c++) half[c] = fmax(half[c], 0.5 * fabs(nb[c] - loc[c]));
    }
}

/* Line a's values from its first lit pixel (i, j) into v. */
static void line_fill(double *v, const eng_gbuffer *gb, const eng_surface *sf, int axis, int nl, int i, int j)
{
    double loc[3], half[2];
    alf_effect_to_local(sf->fx, gb->pos + 3 * ((size_t)j * gb->w + i), loc);
    footprint(sf->fx, gb, i, j, loc, half);
    v[LINE_KEY] = loc[axis], v[LINE_Z] = loc[2], v[LINE_HALF] = half[axis];
    for (int l = 0; l < nl; l++) {
        double *w = v + LINE_VALUES + LINE_PER * l;
        int n;
        w[LINE_MEAN] = alf_effect_footprint_axis(sf->fx, l, axis, loc, half[axis], &n, &w[LINE_FRINGE]);
        /* one point: the mean is that gather (the same call), not done twice */
        w[LINE_POINT] = n <= 1 ? w[LINE_MEAN] : alf_gather_axis(alf_effect_get_gather(sf->fx, l), axis, loc[axis], loc[2]);
        w[LINE_N] = n;
    }
}

/* Gathers each line's values into *pc (made or grown as needed); 0 when out
 * of memory, and the frame then gathers per pixel. The calling thread asks
 * progress (NULL: none) after each of its lines whether to stop (*stop). */
static int lines_fill(eng_lines **pc, const eng_gbuffer *gb, const eng_surface *sf, int axis, int nl,
                      const alf_progress *progress, int *stop)
{
    int n = axis ? gb->h : gb->w, m = axis ? gb->w : gb->h;
    if (!*pc && !(*pc = calloc(1, sizeof **pc))) return 0;
    eng_lines *c = *pc;
    c->n = n, c->stride = LINE_VALUES + LINE_PER * nl;
    if (!eng_grow((void **)&c->v, &c->nv, (size_t)n * c->stride, sizeof *c->v) ||
        !eng_grow((void **)&c->ok, &c->nok, (size_t)n, 1)) {
        lines_free(pc);
        return 0;
    }
    memset(c->ok, 0, (size_t)n);
    int filled = 0;
#pragma omp parallel for schedule(dynamic, 4)
    for (int a = 0; a < n; a++) {
        int halt, done;
#pragma omp atomic read
        halt = *stop;
        if (halt) continue;
#pragma omp atomic capture
        done = filled++;
        /* its own stage, columns then rows: a screen's lines at many
         * wavelengths of long sums take seconds */
        if (progress && omp_get_thread_num() == 0 &&
            progress->fn(progress->user, 0.5 * (axis + (double)done / n), -1.0, "lines")) {
#pragma omp atomic write
            *stop = 1;
        }
        for (int b = 0; b < m; b++) {
            int i = axis ? b : a, j = axis ? a : b;
            if (!sf->lit[(size_t)j * gb->w + i]) continue;
            line_fill(c->v + (size_t)a * c->stride, gb, sf, axis, nl, i, j);
            c->ok[a] = 1;
            break;
        }
    }
    /* the axis done: columns end the stage's first half, rows all of it */
    if (progress && !*stop && progress->fn(progress->user, 0.5 * (axis + 1), -1.0, "lines")) *stop = 1;
    return 1;
}

/* Line a where the pixel at loc lies on it (key coordinate and Z agree),
 * else NULL. */
static const double *line_values(const eng_lines *c, int a, int axis, const double loc[3])
{
    if (!c || !c->ok[a]) return NULL;
    const double *v = c->v + (size_t)a * c->stride;
    double eps = LINE_MATCH * (fabs(loc[axis]) + fabs(loc[2]));
    return fabs(v[LINE_KEY] - loc[axis]) <= eps && fabs(v[LINE_Z] - loc[2]) <= eps ? v : NULL;
}

/* Whether line v's filter is the pixel's: its half width along the line's
 * axis agrees too (a neighbour on another part of the same surface widens
 * a pixel's footprint without moving it). */
static int line_footprint_agrees(const double *v, int axis, const double loc[3], const double half[2])
{
    return fabs(v[LINE_HALF] - half[axis]) <= LINE_MATCH * (fabs(loc[axis]) + fabs(loc[2]));
}

/* The camera looks along the occluder's normal (either way) with up along
 * +-v: then a column keeps X and a row Y on any plane of constant Z. */
static int head_on(const eng_scene *s)
{
    double u[3], v[3], n[3], up[3], fwd[3], df = 0, dv = 0, sf = 0, sv = 0;
    alf_error ae;
    if (alf_occluder_frame(&s->occluder, u, v, n, &ae)) return 0;
    eng_camera_basis(&s->camera, NULL, up, fwd);
    if (eng_dot3(fwd, n) < 0) sf = 1;
    if (eng_dot3(up, v) < 0) sv = 1;
    for (int k = 0; k < 3; k++) {
        double a = fwd[k] - (sf ? -n[k] : n[k]), b = up[k] - (sv ? -v[k] : v[k]);
        df += a * a, dv += b * b;
    }
    return sqrt(df) <= HEAD_ON_TOL && sqrt(dv) <= HEAD_ON_TOL;
}

void eng_surface_release(eng_surface *sf)
{
    alf_effect_destroy(sf->fx);
    eng_shadow_destroy(sf->shadow);
    free(sf->recv), free(sf->lit);
    lines_free(&sf->cols), lines_free(&sf->rows);
    memset(sf, 0, sizeof *sf);
}

/* The shadow map from the occluder's centre along its normal over the
 * beam: kept while neither its camera nor the casters change (time counts
 * only where a mesh is animated). */
static eng_result shadow_update(eng_surface *sf, const eng_renderer *r, const eng_scene *s, eng_error *err)
{
    alf_beam b;
    alf_effect_get_beam(sf->fx, &b);
    double u[3], v[3], n[3], ang = 0, tgt[3];
    alf_error ae;
    if (alf_occluder_frame(&s->occluder, u, v, n, &ae)) return eng_fail_alf(err, &ae, "%s", s->name);
    for (int k = 0; k < 2; k++) ang = fmax(ang, fabs(atan(b.th0[k])) + atan(b.spread[k] > 0 ? b.spread[k] : ENG_SHADOW_OPEN_SPREAD));
    double fov = fmin(2 * ang + ENG_SHADOW_FOV_MARGIN, ENG_SHADOW_FOV_MAX_DEG * ENG_PI / 180);
    for (int k = 0; k < 3; k++) tgt[k] = s->occluder.origin[k] + n[k];
    eng_shadow_desc sd;
    memset(&sd, 0, sizeof sd);
    sd.camera = eng_camera_look_at(s->occluder.origin, tgt, v, fov, ENG_SHADOW_NEAR, ENG_SHADOW_FAR);
    sd.w = sd.h = ENG_SHADOW_SIZE;
    int animated = 0;
    for (int i = 0; i < s->nmeshes; i++) animated |= s->meshes[i].kind == ENG_MESH_WAVY;
    double t = animated ? s->time : 0;
    if (sf->shadow && !memcmp(&sf->sd, &sd, sizeof sd) && sf->shadow_nm == s->nmeshes && sf->shadow_time == t &&
        !memcmp(sf->shadow_meshes, s->meshes, sizeof *s->meshes * (size_t)s->nmeshes))
        return ENG_OK;
    eng_result e;
    if (!sf->shadow || memcmp(&sf->sd, &sd, sizeof sd)) {
        eng_shadow_destroy(sf->shadow);
        sf->shadow = NULL;
        if ((e = eng_shadow_create(&sd, &sf->shadow, err))) return e;
        sf->sd = sd;
    }
    sf->shadow_nm = -1; /* until rendered */
    if ((e = eng_shadow_render(sf->shadow, (const eng_mesh *const *)r->meshes, r->nm, err))) return e;
    sf->shadow_nm = s->nmeshes;
    memcpy(sf->shadow_meshes, s->meshes, sizeof *s->meshes * (size_t)s->nmeshes);
    sf->shadow_time = t;
    return ENG_OK;
}

void eng_scene_effect_desc(const eng_scene *s, alf_method method, int levels, int keep_inside, alf_effect_desc *d)
{
    memset(d, 0, sizeof *d); /* alf_effect_update compares it byte for byte */
    memcpy(&d->occ, &s->occluder, sizeof d->occ);
    memcpy(&d->src, &s->source, sizeof d->src);
    memcpy(&d->spectrum, &s->spectrum, sizeof d->spectrum);
    d->method = method;
    d->samples = s->render.samples;
    d->tol = s->render.tol;
    d->levels = levels;
    /* a head-on screen: every pixel is a receiver, and it does not move */
    d->shade_all = s->planar_screen;
    d->fixed_receivers = s->planar_screen;
    d->keep_inside = keep_inside;
    d->max_bytes = s->render.max_bytes;
}

/* The lit spot (eng_frame.spot): the lit pixels' range in the occluder
 * frame, cut per culled axis to the beam's geometric footprint at their mean
 * Z widened by ENG_SPOT_REACH of the beam's widening: 0.3 of the near
 * zone's 7 sqrt(lambda Z) leaves edge waves below 0.6 % of the open
 * irradiance outside (1/(2 pi^2 w^2) at w = 2.1 sqrt 2), 0.3 of the far
 * zone's 10 lobes keeps 3 of them. What a camera frames to show the pattern,
 * not the plan's padded box. */
#define ENG_SPOT_REACH 0.3

static void surface_spot(eng_surface *sf, const eng_gbuffer *gb)
{
    alf_box b = {{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
    sf->has_spot = 0;
    for (size_t k = 0; k < sf->npix; k++) {
        if (!sf->lit[k]) continue;
        double loc[3];
        alf_effect_to_local(sf->fx, gb->pos + 3 * k, loc);
        for (int c = 0; c < 3; c++) b.lo[c] = fmin(b.lo[c], loc[c]), b.hi[c] = fmax(b.hi[c], loc[c]);
    }
    if (!(b.lo[2] <= b.hi[2])) return;
    alf_beam bm;
    alf_effect_get_beam(sf->fx, &bm);
    double Z = 0.5 * (b.lo[2] + b.hi[2]), grow = bm.zs > 0 ? 1.0 + Z / bm.zs : 1.0;
    for (int c = 0; c < 2; c++) {
        if (!bm.cull[c]) continue;
        double wide = ENG_SPOT_REACH * alf_beam_widening(&bm, c, Z);
        b.lo[c] = fmax(b.lo[c], bm.xlo[c] * grow + bm.th0[c] * Z - wide);
        b.hi[c] = fmin(b.hi[c], bm.xhi[c] * grow + bm.th0[c] * Z + wide);
        if (!(b.lo[c] < b.hi[c])) return;
    }
    sf->spot = b;
    sf->has_spot = 1;
}

static eng_result effect_update(eng_surface *sf, const eng_scene *s, alf_method method, int levels, int keep_inside,
                                const alf_progress *progress, eng_error *err)
{
    alf_effect_desc d;
    eng_scene_effect_desc(s, method, levels, keep_inside, &d);
    d.progress = progress; /* no part of the configuration: an update keeps the plan */
    alf_error ae;
    alf_result r = sf->fx ? alf_effect_update(sf->fx, &d, &ae) : alf_effect_create(&d, &sf->fx, &ae);
    return r ? eng_fail_alf(err, &ae, "%s", s->name) : ENG_OK;
}

eng_result eng_surface_prepare(eng_renderer *r, const eng_scene *s, alf_method method, int levels, int keep_inside,
                               eng_error *err)
{
    eng_surface *sf = &r->surface;
    const eng_gbuffer *gb = r->gb;
    size_t np = (size_t)gb->w * gb->h;
    sf->planned = 0;
    sf->prefilled = NULL;
    sf->lines = 0;
    if (!s->has_occluder) return ENG_OK;
    eng_result e = effect_update(sf, s, method, levels, keep_inside, r->progress, err);
    if (e) return e;
    if (s->shadows && (e = shadow_update(sf, r, s, err))) return e;
    if (sf->npix != np) {
        free(sf->recv), free(sf->lit);
        sf->recv = malloc(np), sf->lit = malloc(np);
        sf->npix = sf->recv && sf->lit ? np : 0;
        if (!sf->npix) return eng_fail(err, ENG_ERR_ALLOC, "%s: out of memory for the lit mask", s->name);
    }
    const eng_shadow *sh = s->shadows ? sf->shadow : NULL;
    /* Receivers: the visible pixels inside the beam the shadow map lets light reach. */
#pragma omp parallel for schedule(static)
    for (long k = 0; k < (long)np; k++)
        sf->recv[k] = gb->id[k] >= 0 && alf_effect_in_beam(sf->fx, gb->pos + 3 * k) &&
                      (!sh || eng_shadow_visible(sh, gb->pos + 3 * k, ENG_SHADOW_BIAS));
    alf_error ae;
    if (alf_effect_plan_masked(sf->fx, gb->pos, sf->recv, np, sf->lit, &ae)) return eng_fail_alf(err, &ae, "%s", s->name);
    alf_effect_info info;
    alf_effect_get_info(sf->fx, &info);
    sf->planned = !info.dark;
    sf->has_spot = 0;
    if (sf->planned) surface_spot(sf, gb);
    sf->lambda_min = INFINITY;
    for (int l = 0; l < s->spectrum.n; l++) sf->lambda_min = fmin(sf->lambda_min, s->spectrum.lambda[l]);
    if (sf->planned && (s->planar_screen || head_on(s)) && !s->render.per_pixel && method != ALF_METHOD_BRUTE &&
        levels <= 1) {
        int stop = 0;
        sf->lines = lines_fill(&sf->cols, gb, sf, 0, s->spectrum.n, r->progress, &stop) &&
                    lines_fill(&sf->rows, gb, sf, 1, s->spectrum.n, r->progress, &stop);
        if (stop) {
            sf->lines = 0;
            return eng_fail(err, ENG_ERR_CANCELLED, "%s: cancelled while gathering the lines", s->name);
        }
    }
    return ENG_OK;
}

static eng_result surface_prepare(eng_renderer *r, const eng_scene *s, eng_frame *f, eng_error *err)
{
    eng_result e = eng_surface_prepare(r, s, s->render.method, s->render.levels, 0, err);
    if (e || !r->surface.planned) return e;
    alf_effect_info info;
    alf_effect_get_info(r->surface.fx, &info);
    f->plan = info.plan;
    f->receivers = info.box;
    f->has_spot = r->surface.has_spot;
    f->spot = r->surface.spot;
    f->gathers_reused = info.gathers_kept;
    f->gathers_planned = info.gathers_planned;
    return ENG_OK;
}

/* The picture integrates each pixel's footprint where fringes are finer than
 * it (the separable and table gathers); the shortest wavelength has the
 * finest fringes: if it needs no filter, none does. */
static void filter_pixel(const eng_surface *sf, const eng_scene *s, const eng_gbuffer *gb, int i, int j,
                         const double loc[3], const double *cx, const double *cy, double *irr, eng_shade_stats *st)
{
    double half[2], fr = INFINITY;
    int n[2] = {0, 0}, nl = s->spectrum.n;
    footprint(sf->fx, gb, i, j, loc, half);
    /* the lines' axis means where both lines' footprints are the pixel's,
     * combined as alf_effect_footprint combines them */
    int lines = cx && cy && line_footprint_agrees(cx, 0, loc, half) && line_footprint_agrees(cy, 1, loc, half);
    int needed = alf_effect_footprint_needed(sf->fx, sf->lambda_min, loc, half);
    for (int l = needed ? 0 : nl; l < nl; l++) {
        int nw[2];
        double fw;
        if (lines) {
            const double *wx = cx + LINE_VALUES + LINE_PER * l, *wy = cy + LINE_VALUES + LINE_PER * l;
            nw[0] = (int)wx[LINE_N], nw[1] = (int)wy[LINE_N];
            fw = fmin(wx[LINE_FRINGE], wy[LINE_FRINGE]);
            if (nw[0] > 1 || nw[1] > 1) irr[l] = wx[LINE_MEAN] * wy[LINE_MEAN];
        } else {
            irr[l] = alf_effect_footprint(sf->fx, l, loc, half, irr[l], nw, &fw);
        }
        for (int c = 0; c < 2; c++) n[c] = nw[c] > n[c] ? nw[c] : n[c];
        fr = fmin(fr, fw);
    }
    st->line_filters += needed && lines;
    if (n[0] > 1 || n[1] > 1) {
        st->filtered++;
        for (int c = 0; c < 2; c++) st->points[c] = n[c] > st->points[c] ? n[c] : st->points[c];
        st->fringe = fmin(st->fringe, fr);
    }
}

/* The ALF irradiance of a lit pixel at every wavelength into irr (and the
 * raw frame), then its share of the pixel's light into e. */
static void alf_pixel(const eng_surface *sf, const eng_scene *s, const eng_gbuffer *gb, eng_frame *f, int i, int j,
                      double e[3], eng_shade_stats *st)
{
    size_t k = (size_t)j * gb->w + i;
    int nl = f->nl;
    const double *p = gb->pos + 3 * k;
    double loc[3], irr[ALF_MAX_WAVELENGTHS], rgb[3];
    alf_effect_to_local(sf->fx, p, loc);
    const double *cx = sf->lines ? line_values(sf->cols, i, 0, loc) : NULL;
    const double *cy = sf->lines ? line_values(sf->rows, j, 1, loc) : NULL;
    for (int l = 0; l < nl; l++) {
        if (sf->prefilled) {
            irr[l] = f->irr[k * nl + l];
            continue;
        }
        irr[l] = cx && cy ? cx[LINE_VALUES + LINE_PER * l + LINE_POINT] * cy[LINE_VALUES + LINE_PER * l + LINE_POINT]
                          : alf_gather_irradiance_local(alf_effect_get_gather(sf->fx, l), loc[0], loc[1], loc[2]);
        f->irr[k * nl + l] = eng_float(irr[l]);
    }
    st->lit++;
    st->line_points += cx && cy && !sf->prefilled;
    if (sf->prefilled ? sf->prefilled[k] == 2 : s->render.method != ALF_METHOD_BRUTE)
        filter_pixel(sf, s, gb, i, j, loc, cx, cy, irr, st);
    /* Surface irradiance: the gather's value (through planes parallel to
     * the occluder) re-projected onto the surface, alf's one rule. A planar
     * screen is seen from behind, its normal along the light. */
    double nrm[3] = {gb->normal[3 * k], gb->normal[3 * k + 1], gb->normal[3 * k + 2]};
    double c = alf_gather_surface_factor(alf_effect_get_gather(sf->fx, 0), p, nrm, s->planar_screen);
    alf_spectrum_resolve(&s->spectrum, irr, rgb);
    if (c > 0)
        for (int q = 0; q < 3; q++) e[q] += s->source_scale * c * rgb[q];
}

static void surface_tile(const eng_renderer *r, const eng_scene *s, eng_frame *f, eng_rect rect, eng_shade_stats *st)
{
    const eng_surface *sf = &r->surface;
    const eng_gbuffer *gb = r->gb;
    const unsigned char *lit = sf->prefilled ? sf->prefilled : sf->lit;
    for (int j = rect.y0; j < rect.y1; j++)
        for (int i = rect.x0; i < rect.x1; i++) {
            size_t k = (size_t)j * gb->w + i;
            float *out = f->rgb + 3 * k;
            if (gb->id[k] < 0) {
                out[0] = out[1] = out[2] = 0;
                continue;
            }
            double nrm[3] = {gb->normal[3 * k], gb->normal[3 * k + 1], gb->normal[3 * k + 2]}, e[3];
            eng_shade_direct(s, gb->pos + 3 * k, nrm, e);
            if (sf->planned && lit[k]) alf_pixel(sf, s, gb, f, i, j, e, st);
            for (int q = 0; q < 3; q++) out[q] = eng_float(gb->albedo[3 * k + q] / ENG_PI * e[q]);
        }
}

const eng_shader eng_shader_surface = {"surface", surface_prepare, surface_tile};
