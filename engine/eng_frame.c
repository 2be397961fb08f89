/* eng_frame.c - one frame in order: the renderer's G-buffer, one shader
 * over the tiles (eng_shade.h: ALF surfaces, the lens, the fabric), then
 * the resolve to an image (architecture.md steps 1-6, 8, 9). */
#include "eng_shade.h"
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

eng_result eng_frame_create(int w, int h, int nl, eng_frame **out, eng_error *err)
{
    *out = NULL;
    if (w < 1 || h < 1 || w > ENG_MAX_DIM || h > ENG_MAX_DIM)
        return eng_fail(err, ENG_ERR_PARAM, "frame size %dx%d is outside 1..%d", w, h, ENG_MAX_DIM);
    if (nl < 1 || nl > ALF_MAX_WAVELENGTHS)
        return eng_fail(err, ENG_ERR_PARAM, "frame wavelengths %d outside 1..%d", nl, ALF_MAX_WAVELENGTHS);
    eng_frame *f = calloc(1, sizeof *f);
    if (!f) return eng_fail(err, ENG_ERR_ALLOC, "frame: out of memory");
    f->w = w, f->h = h, f->nl = nl;
    f->irr = calloc((size_t)w * h * nl, sizeof *f->irr);
    f->rgb = calloc((size_t)w * h * 3, sizeof *f->rgb);
    eng_result r = eng_image_create(w, h, 3, &f->png, err);
    if (!r) r = eng_renderer_create(&f->renderer, err);
    if (r || !f->irr || !f->rgb) {
        eng_frame_destroy(f);
        return r ? r : eng_fail(err, ENG_ERR_ALLOC, "frame: out of memory for %dx%d x %d", w, h, nl);
    }
    *out = f;
    return ENG_OK;
}

void eng_frame_destroy(eng_frame *f)
{
    if (!f) return;
    eng_renderer_destroy(f->renderer);
    eng_frame_destroy(f->inset);
    free(f->irr);
    free(f->rgb);
    eng_image_destroy(f->png);
    free(f);
}

void eng_frame_set_progress(eng_frame *f, int (*fn)(void *user, double fraction, double eta_s, const char *stage),
                            void *user)
{
    f->progress = (alf_progress){fn, user};
}

/* The optics' progress (alf_progress) as the frame's planning stage. */
static int frame_planning(void *user, double fraction, double eta_s, const char *stage)
{
    eng_frame *f = user;
    if (stage[0] && strcmp(stage, "planning")) snprintf(f->stage, sizeof f->stage, "planning: %s", stage);
    else snprintf(f->stage, sizeof f->stage, "planning");
    f->plan_fraction = fraction;
    return f->progress.fn(f->progress.user, fraction, eta_s, f->stage);
}

/* The caller's progress as tiles finish; 1 once it asked to stop. */
static int tile_done(eng_frame *f, int *done, int *stop, int count)
{
    int d, s;
#pragma omp atomic capture
    d = ++*done;
#pragma omp atomic read
    s = *stop;
    if (s || !f->progress.fn || (d % (count / 64 + 1) && d != count)) return s;
#pragma omp critical(eng_frame_progress)
    if (!*stop && f->progress.fn(f->progress.user, (double)d / count, -1.0, "rendering")) {
#pragma omp atomic write
        *stop = 1;
    }
#pragma omp atomic read
    s = *stop;
    return s;
}

/* Work units of the shading pass: tiles, each cut into bands of rows where
 * the grid has fewer than PROGRESS_UNITS tiles, so that a small but slow
 * frame (one 64x64 tile at 32x32 of direct gathers: a minute) still reports
 * its progress and stops within a second. Pixels are shaded independently,
 * so the cut changes no value. */
#define PROGRESS_UNITS 64

static eng_rect unit_rect(const eng_tile_grid *g, int bands, int u)
{
    eng_rect t = eng_tile_grid_rect(g, u / bands);
    int b = u % bands, h = t.y1 - t.y0;
    t.y1 = t.y0 + (int)((long)h * (b + 1) / bands);
    t.y0 = t.y0 + (int)((long)h * b / bands);
    return t;
}

eng_result eng_shade_tiles(const eng_shader *sh, eng_renderer *r, const eng_scene *s, eng_frame *f)
{
    eng_tile_grid grid = r->gb->grid;
    int bands = grid.count >= PROGRESS_UNITS ? 1 : (PROGRESS_UNITS + grid.count - 1) / grid.count;
    if (bands > grid.size) bands = grid.size;
    int units = grid.count * bands;
    /* per unit, summed after the parallel pass (out of memory: shaded all
     * the same, counted as nothing) */
    eng_shade_stats *st = eng_grow((void **)&r->stats, &r->nstats, (size_t)units, sizeof *r->stats) ? r->stats : NULL;
    eng_shade_stats spare;
    int done = 0, stop = 0;
#pragma omp parallel for schedule(dynamic, 1) private(spare)
    for (int u = 0; u < units; u++) {
        int halt;
#pragma omp atomic read
        halt = stop;
        if (halt) continue;
        eng_shade_stats *ts = st ? &st[u] : &spare;
        *ts = (eng_shade_stats){0, 0, {0, 0}, INFINITY, 0, 0};
        eng_rect rect = unit_rect(&grid, bands, u);
        if (rect.y1 > rect.y0) sh->tile(r, s, f, rect, ts);
        tile_done(f, &done, &stop, units);
    }
    if (stop) return ENG_ERR_CANCELLED;
    eng_shade_stats sum = {0, 0, {0, 0}, INFINITY, 0, 0};
    for (int t = 0; st && t < units; t++) {
        sum.lit += st[t].lit, sum.filtered += st[t].filtered;
        sum.line_points += st[t].line_points, sum.line_filters += st[t].line_filters;
        for (int c = 0; c < 2; c++) sum.points[c] = st[t].points[c] > sum.points[c] ? st[t].points[c] : sum.points[c];
        sum.fringe = fmin(sum.fringe, st[t].fringe);
    }
    f->lit = sum.lit, f->filtered = sum.filtered;
    f->line_points = sum.line_points, f->line_filters = sum.line_filters;
    f->filter_points[0] = sum.points[0], f->filter_points[1] = sum.points[1];
    f->fringe_pixels = sum.filtered ? sum.fringe : 0;
    return ENG_OK;
}

void eng_frame_resolve(const eng_scene *s, eng_frame *f)
{
    long n = (long)f->w * f->h;
    double peak = 0;
    for (long k = 0; k < n; k++)
        for (int c = 0; c < 3; c++) peak = fmax(peak, f->rgb[3 * k + c]);
    double ex = s->render.exposure > 0 ? s->render.exposure : (peak > 0 ? 1.0 / peak : 1.0);
    double range = s->render.log_range > 0 ? s->render.log_range : 4.0;
    eng_image *img = f->png;
#pragma omp parallel for schedule(static)
    for (int j = 0; j < f->h; j++)
        for (int i = 0; i < f->w; i++) {
            long k = (long)j * f->w + i;
            double v[3];
            /* bounded, so that a scene file's exposure (any number > 0) times
             * a saturated pixel stays finite through the log map below */
            for (int c = 0; c < 3; c++) v[c] = fmax(-1e300, fmin(1e300, f->rgb[3 * k + c] * ex));
            if (s->render.tonemap == ENG_TONE_LOG) {
                /* log intensity, as the paper shows: luminance mapped over
                 * `range` decades below the peak, chromaticity kept */
                double y = 0.2126 * v[0] + 0.7152 * v[1] + 0.0722 * v[2];
                double m = fmax(v[0], fmax(v[1], v[2]));
                double t = y > 0 ? fmax(0.0, 1.0 + log10(y) / range) : 0.0;
                for (int c = 0; c < 3; c++) v[c] = m > 0 ? t * v[c] / m : 0.0;
            }
            uint8_t *px = img->pixels + (size_t)j * img->stride + 3 * (size_t)i;
            for (int c = 0; c < 3; c++) {
                double e = alf_srgb_encode(v[c] < 0 ? 0 : v[c] > 1 ? 1 : v[c]);
                px[c] = (uint8_t)lround(e * 255.0);
            }
        }
}

void eng_frame_summarise(const eng_scene *s, eng_frame *f)
{
    char wl[64];
    if (s->spectrum.n == 1) snprintf(wl, sizeof wl, "1 wavelength (%.0f nm)", s->spectrum.lambda[0] * 1e9);
    else snprintf(wl, sizeof wl, "%d wavelengths (%.0f-%.0f nm)", s->spectrum.n, s->spectrum.lambda[0] * 1e9,
                  s->spectrum.lambda[s->spectrum.n - 1] * 1e9);
    /* a warning gives the numbers it is computed from: the receivers'
     * angle, the model's bound there and the tolerance it breaks */
    char par[160] = "", bt[64];
    if (f->plan.beyond_paraxial)
        snprintf(par, sizeof par, " beyond paraxial range (receivers to %.2f deg; its error bound %s, over %.0e)",
                 f->plan.max_angle * 180.0 / ENG_PI, alf_bound_text(f->plan.paraxial_error, bt, sizeof bt),
                 fmax(f->plan.tol, 1e-3));
    snprintf(f->summary, sizeof f->summary, "%s %dx%d t=%.3f s: %s; x %d y %d samples per axis (%s, Nyquist %d, %d)%s%s; %.1f ms",
             s->name, f->w, f->h, s->time, wl, f->plan.x.samples, f->plan.y.samples,
             s->render.samples ? "forced" : "planner", f->plan.x.nyquist, f->plan.y.nyquist,
             f->plan.undersampled ? " UNDER-SAMPLED" : "", par, f->ms_total);
}

static const eng_shader *shader_of(const eng_scene *s)
{
    return s->shading == ENG_SHADE_LENS_EDGE ? &eng_shader_lens
           : s->shading == ENG_SHADE_FABRIC  ? &eng_shader_fabric
                                             : &eng_shader_surface;
}

/* What a render reports afresh. */
static void frame_clear(eng_frame *f)
{
    memset(f->irr, 0, sizeof *f->irr * (size_t)f->w * f->h * f->nl);
    memset(&f->plan, 0, sizeof f->plan);
    f->lit = f->filtered = f->line_points = f->line_filters = 0;
    f->filter_points[0] = f->filter_points[1] = 0;
    f->fringe_pixels = 0;
    f->gathers_reused = f->gathers_planned = 0;
    memset(&f->receivers, 0, sizeof f->receivers);
    f->has_spot = f->inset_shown = 0;
    f->ms_plan = f->ms_inset = 0;
}

eng_result eng_frame_render(const eng_scene *s, eng_frame *f, eng_error *err)
{
    eng_result r;
    double t0 = omp_get_wtime();
    if ((r = eng_scene_check(s, err))) return r;
    if (f->w != s->render.w || f->h != s->render.h || f->nl != s->spectrum.n)
        return eng_fail(err, ENG_ERR_PARAM, "frame %dx%d x %d does not match the scene's %dx%d x %d", f->w, f->h, f->nl,
                        s->render.w, s->render.h, s->spectrum.n);
    frame_clear(f);
    const eng_gbuffer *gb;
    if ((r = eng_renderer_gbuffer(f->renderer, s, &gb, err))) return r;
    double t1 = omp_get_wtime();
    const eng_shader *sh = shader_of(s);
    /* the optics report through the renderer while they plan */
    alf_progress plan = {frame_planning, f};
    f->plan_fraction = 0;
    f->renderer->progress = f->progress.fn ? &plan : NULL;
    double tp = omp_get_wtime();
    r = sh->prepare(f->renderer, s, f, err);
    f->ms_plan = 1e3 * (omp_get_wtime() - tp);
    f->renderer->progress = NULL;
    if (r) return r;
    if (eng_shade_tiles(sh, f->renderer, s, f)) return eng_fail(err, ENG_ERR_CANCELLED, "%s: render cancelled", s->name);
    eng_frame_resolve(s, f);
    double t2 = omp_get_wtime();
    f->ms_gbuffer = 1e3 * (t1 - t0);
    f->ms_shade = 1e3 * (t2 - t1);
    f->ms_total = 1e3 * (t2 - t0);
    eng_frame_summarise(s, f);
    size_t sl = strlen(f->summary);
    snprintf(f->summary + sl, sizeof f->summary - sl, "; gathers: %d kept, %d planned", f->gathers_reused,
             f->gathers_planned);
    double ti = omp_get_wtime();
    if ((r = eng_frame_inset(s, f, err))) return r;
    double t3 = omp_get_wtime();
    f->ms_inset = 1e3 * (t3 - ti);
    f->ms_total = 1e3 * (t3 - t0);
    return ENG_OK;
}

eng_result eng_frame_write_pfm(const eng_frame *f, const char *path, eng_error *err)
{
    eng_imagef *img;
    int ch = f->nl == 1 ? 1 : 3;
    eng_result r = eng_imagef_create(f->w, f->h, ch, &img, err);
    if (r) return r;
    for (int j = 0; j < f->h; j++)
        for (int i = 0; i < f->w; i++) {
            size_t k = (size_t)j * f->w + i;
            float *px = img->pixels + (size_t)j * img->stride + (size_t)ch * i;
            if (ch == 1) px[0] = f->irr[k];
            else for (int c = 0; c < 3; c++) px[c] = f->rgb[3 * k + c];
        }
    r = eng_imagef_write_pfm(img, path, err);
    eng_imagef_destroy(img);
    return r;
}


double eng_scene_bytes(const eng_scene *s)
{
    double px = (double)s->render.w * s->render.h, nl = s->spectrum.n;
    /* frame: irradiance, linear rgb, 8-bit image; G-buffer: position,
     * normal, albedo, id, depth; the shader's two masks; bins and lines */
    double frame = px * (4 * nl + 12 + 3), gbuf = px * (24 + 12 + 12 + 4 + 4), masks = 2 * px;
    double shadow = s->shadows ? (double)ENG_SHADOW_SIZE * ENG_SHADOW_SIZE * (4 + 4) : 0;
    /* a line: key, Z, half width, then value, mean, count, fringe per wavelength */
    double lines = (double)(s->render.w + s->render.h) * (3 + 4 * nl) * 8;
    double inset = 0;
    if (s->render.inset) {
        eng_scene si = *s;
        si.render.w /= ENG_INSET_FRACTION, si.render.h /= ENG_INSET_FRACTION, si.render.inset = 0;
        inset = eng_scene_bytes(&si);
    }
    return frame + gbuf + masks + shadow + lines + inset;
}
