/* alf-bench - speed against accuracy (issue 5): every method of this
 * repository on the paper's scenes, in one process, timed over the same
 * receivers and scored against the same reference.
 *
 * What is timed: the receiver evaluation of one frame, that is creating the
 * method's object (planning, sample sets, tables, FFT plans) and evaluating
 * the irradiance at every receiver (the screen's pixels, or the visible
 * pixels inside the occluder's beam for the 3D scenes), with OpenMP over
 * receivers. The rasteriser is not in it (it is the same for every method);
 * the targets below time whole frames with eng_frame_render as well.
 * Repeats are interleaved: repeat r runs every configuration of a scene once
 * before repeat r + 1 starts, and the median is reported.
 *
 * Error: max |I - ref| / peak(ref) over a fixed subset of receivers (a strided
 * grid of about 1000 pixels) that is the same for every method of a scene;
 * error_full is the same over every receiver where the method evaluated
 * them all. ref is the Fresnel-integral reference (alf_ref_slits_1d), the
 * paraxial model that ALF and OPD discretise; for the lens the exact
 * paraxial focal-plane pattern, Fraunhofer sinc^2. error_rs is against
 * Rayleigh-Sommerfeld (alf_ref_rs) on a smaller subset, where it is
 * affordable; model_rs in the log is the Fresnel reference's own error there.
 *
 * Brute-force gathers (alf-brute, opd brute) at paper sizes cannot evaluate
 * a whole frame in a benchmark: they are timed on a subset of receivers
 * (timed_pixels) and the time scaled to the frame's receivers, the build
 * counted once. Their error comes from the full error subset.
 *
 * The angular spectrum runs as one 1D band-limited ASM per axis ("sep",
 * exactly the separable ASM of peers.h: the other axis is a 2-point dummy
 * grid whose transfer function is 1 to 1e-13) and, where the grid fits in
 * memory, as the 2D ASM. Against the Fresnel reference it uses the Fresnel
 * transfer function (the same model, so the error is the method's own);
 * against Rayleigh-Sommerfeld in the angle sweep, the exact one.
 *
 * Output: CSVs in --out (default build/bench), one per scene plus the two
 * stability sweeps, the ratios and the targets; progress on stderr; the
 * ratios and the target table on stdout. */
#include "eng_scene.h"
#include "peers.h"

#include <errno.h>
#include <math.h>
#include <omp.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define MM 1e-3
#define MAXREP 9
#define MAXCFG 160

static struct {
    int quick, reps;
    const char *out;
    char only[64];
} opt = {0, 5, "build/bench", ""};

static double now(void) { return omp_get_wtime(); }

static void say(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void say(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fflush(stderr);
}

static void *xcalloc(size_t n, size_t sz)
{
    void *p = calloc(n ? n : 1, sz);
    if (!p) {
        fprintf(stderr, "alf-bench: out of memory (%zu x %zu bytes)\n", n, sz);
        exit(1);
    }
    return p;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(const double *v, int n)
{
    double t[MAXREP];
    if (n <= 0) return NAN;
    memcpy(t, v, sizeof *t * (size_t)n);
    qsort(t, (size_t)n, sizeof *t, cmp_double);
    return n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]);
}

static int wanted(const char *name) { return !opt.only[0] || strstr(opt.only, name) != NULL; }

/* ------------------------------------------------------------------ scenes */

/* One axis of a separable occluder, in the occluder frame. */
typedef struct axis_desc {
    int lens;               /* 1: a thin lens behind a rect aperture */
    int nsl;
    alf_slit sl[8];         /* SLITS: the openings */
    double a, f;            /* LENS: aperture width and focal length */
    double lo, hi;          /* support */
} axis_desc;

typedef struct bench_scene {
    char name[32];
    int w, h;
    long n;                 /* receivers */
    double *p;              /* 3 n: X, Y, Z in the occluder frame */
    double *ref;            /* n: Fresnel (lens: Fraunhofer) reference */
    double peak;
    long *sub, nsub;        /* error subset, indices into receivers */
    long *rs, nrs;          /* Rayleigh-Sommerfeld subset (indices) */
    double *ref_rs;         /* nrs */
    double model_rs;        /* max |ref - ref_rs| / peak on the RS subset */
    alf_box box;            /* receivers' box, occluder frame */
    alf_occluder occ;
    alf_source src;
    double lambda;
    axis_desc ax[2];
    alf_peer_light light;   /* the source in the occluder frame */
    int planar;             /* a screen parallel to the occluder at Z: receiver j w + i is pixel (i, j) */
    double Z, x0, y0, dxp, dyp; /* planar: pixel (i, j) at X = x0 + i dxp, Y = y0 + j dyp */
    double lit_fraction;    /* receivers / pixels */
} bench_scene;

static void scene_free(bench_scene *s)
{
    free(s->p), free(s->ref), free(s->sub), free(s->rs), free(s->ref_rs);
    memset(s, 0, sizeof *s);
}

static int axis_from_tx(const alf_tx_desc *t, axis_desc *a)
{
    memset(a, 0, sizeof *a);
    if (t->kind == ALF_TX_SLITS) {
        int c = t->count > 0 ? t->count : 1;
        if (c > 8) return -1;
        a->nsl = c;
        for (int i = 0; i < c; i++) {
            a->sl[i].center = t->center + (i - 0.5 * (c - 1)) * t->separation;
            a->sl[i].width = t->width;
        }
        a->lo = a->sl[0].center - 0.5 * t->width;
        a->hi = a->sl[c - 1].center + 0.5 * t->width;
        return 0;
    }
    if (t->kind == ALF_TX_LENS) {
        a->lens = 1;
        a->a = t->width;
        a->f = t->focal;
        a->lo = t->center - 0.5 * t->width;
        a->hi = t->center + 0.5 * t->width;
        return 0;
    }
    return -1;
}

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static double sinc(double u) { return fabs(u) < 1e-8 ? 1.0 : sin(M_PI * u) / (M_PI * u); }

/* The reference along one axis: Fresnel integrals; for a lens (receivers in
 * its focal plane) the exact paraxial pattern A^2/(lambda f) sinc^2. */
static double ref_axis(const bench_scene *s, int k, double X, double Z)
{
    const axis_desc *a = &s->ax[k];
    const alf_peer_light *L = &s->light;
    if (a->lens) {
        double u = a->a * X / (s->lambda * a->f);
        return a->a * a->a / (s->lambda * a->f) * sinc(u) * sinc(u);
    }
    if (L->kind == ALF_SOURCE_POINT)
        return alf_ref_slits_1d(a->sl, a->nsl, s->lambda, Z, k ? L->ys : L->xs, L->zs, 0, X);
    return alf_ref_slits_1d(a->sl, a->nsl, s->lambda, Z, 0, 0, k ? L->phi0 : L->theta0, X);
}

static double ref_rs_at(const bench_scene *s, const double *p)
{
    if (s->ax[0].lens || s->ax[1].lens) return NAN;
    if (s->light.kind == ALF_SOURCE_PLANE && (s->light.theta0 != 0 || s->light.phi0 != 0)) return NAN;
    alf_rect2 r[64];
    int n = 0;
    for (int i = 0; i < s->ax[0].nsl; i++)
        for (int j = 0; j < s->ax[1].nsl; j++)
            r[n++] = (alf_rect2){s->ax[0].sl[i].center, s->ax[1].sl[j].center, s->ax[0].sl[i].width,
                                 s->ax[1].sl[j].width};
    const alf_peer_light *L = &s->light;
    if (L->kind == ALF_SOURCE_POINT) return alf_ref_rs(r, n, s->lambda, L->xs, L->ys, L->zs, p[0], p[1], p[2], 0);
    return alf_ref_rs(r, n, s->lambda, 0, 0, 0, p[0], p[1], p[2], 0);
}

/* Occluder, source and light in the occluder frame from an engine scene. */
static int scene_optics(const eng_scene *es, bench_scene *s, double lambda)
{
    double u[3], v[3], n[3];
    alf_error ae;
    if (alf_occluder_frame(&es->occluder, u, v, n, &ae)) {
        fprintf(stderr, "alf-bench: %s: %s\n", es->name, ae.msg);
        return -1;
    }
    s->occ = es->occluder;
    s->src = es->source;
    s->lambda = lambda;
    if (axis_from_tx(&es->occluder.x, &s->ax[0]) || axis_from_tx(&es->occluder.y, &s->ax[1])) {
        fprintf(stderr, "alf-bench: %s: occluder kind not benchmarked\n", es->name);
        return -1;
    }
    memset(&s->light, 0, sizeof s->light);
    s->light.lambda = lambda;
    if (es->source.kind == ALF_SOURCE_PLANE) {
        double dz = dot3(es->source.dir, n);
        s->light.kind = ALF_SOURCE_PLANE;
        s->light.theta0 = dot3(es->source.dir, u) / dz;
        s->light.phi0 = dot3(es->source.dir, v) / dz;
    } else {
        double d[3] = {es->source.pos[0] - es->occluder.origin[0], es->source.pos[1] - es->occluder.origin[1],
                       es->source.pos[2] - es->occluder.origin[2]};
        s->light.kind = ALF_SOURCE_POINT;
        s->light.xs = dot3(d, u);
        s->light.ys = dot3(d, v);
        s->light.zs = -dot3(d, n);
    }
    return 0;
}

/* The error subset (about `want` receivers, strided) and the RS subset. */
static void scene_subsets(bench_scene *s, long want, long want_rs)
{
    if (s->planar) {
        int st = (int)fmax(1, floor(sqrt((double)s->w * s->h / want)));
        long c = 0;
        s->sub = xcalloc((size_t)(s->w / st + 2) * (s->h / st + 2) + 1, sizeof *s->sub);
        for (int j = st / 2; j < s->h; j += st)
            for (int i = st / 2; i < s->w; i += st) s->sub[c++] = (long)j * s->w + i;
        s->sub[c++] = (long)(s->h / 2) * s->w + s->w / 2; /* the centre, where the peak is */
        s->nsub = c;
    } else {
        long st = s->n / want > 1 ? s->n / want : 1, c = 0;
        s->sub = xcalloc((size_t)(s->n / st + 1), sizeof *s->sub);
        for (long k = st / 2; k < s->n; k += st) s->sub[c++] = k;
        s->nsub = c;
    }
    if (want_rs <= 0) {
        s->rs = xcalloc(1, sizeof *s->rs);
        s->nrs = 0;
        return;
    }
    long st = s->nsub / want_rs > 1 ? s->nsub / want_rs : 1, c = 0;
    s->rs = xcalloc((size_t)(s->nsub / st + 1), sizeof *s->rs);
    for (long k = 0; k < s->nsub && c < want_rs; k += st) s->rs[c++] = s->sub[k];
    s->nrs = c;
}

/* Reference at every receiver, the peak, the receivers' box, RS subset. */
static void scene_reference(bench_scene *s)
{
    s->ref = xcalloc((size_t)s->n, sizeof *s->ref);
    if (s->planar) {
        double *rx = xcalloc((size_t)s->w, sizeof *rx), *ry = xcalloc((size_t)s->h, sizeof *ry);
        for (int i = 0; i < s->w; i++) rx[i] = ref_axis(s, 0, s->x0 + i * s->dxp, s->Z);
        for (int j = 0; j < s->h; j++) ry[j] = ref_axis(s, 1, s->y0 + j * s->dyp, s->Z);
#pragma omp parallel for schedule(static)
        for (long k = 0; k < s->n; k++) s->ref[k] = rx[k % s->w] * ry[k / s->w];
        free(rx), free(ry);
    } else {
#pragma omp parallel for schedule(dynamic, 256)
        for (long k = 0; k < s->n; k++) {
            const double *p = s->p + 3 * k;
            s->ref[k] = ref_axis(s, 0, p[0], p[2]) * ref_axis(s, 1, p[1], p[2]);
        }
    }
    s->peak = 0;
    for (int c = 0; c < 3; c++) s->box.lo[c] = INFINITY, s->box.hi[c] = -INFINITY;
    for (long k = 0; k < s->n; k++) {
        s->peak = fmax(s->peak, s->ref[k]);
        for (int c = 0; c < 3; c++) {
            s->box.lo[c] = fmin(s->box.lo[c], s->p[3 * k + c]);
            s->box.hi[c] = fmax(s->box.hi[c], s->p[3 * k + c]);
        }
    }
    s->ref_rs = xcalloc((size_t)s->nrs, sizeof *s->ref_rs);
    double t0 = now();
#pragma omp parallel for schedule(dynamic, 1)
    for (long k = 0; k < s->nrs; k++) s->ref_rs[k] = ref_rs_at(s, s->p + 3 * s->rs[k]);
    s->model_rs = 0;
    for (long k = 0; k < s->nrs; k++) s->model_rs = fmax(s->model_rs, fabs(s->ref[s->rs[k]] - s->ref_rs[k]) / s->peak);
    say("  %s: %ld receivers (%.1f%% of %dx%d), peak %.4g, error subset %ld, RS subset %ld (%.1f s); "
        "Fresnel reference vs RS: %.2e of peak\n",
        s->name, s->n, 100 * s->lit_fraction, s->w, s->h, s->peak, s->nsub, s->nrs, now() - t0, s->model_rs);
}

/* A planar screen parallel to the occluder (young, aperture, lens), pixel
 * centres as eng_frame_render's planar screens have them. */
static int scene_planar(bench_scene *s, const char *label, const char *builtin, const eng_scene_overrides *ov,
                        int w, double lambda_override)
{
    eng_scene es;
    eng_error ee;
    memset(s, 0, sizeof *s);
    if (eng_scene_builtin(builtin, ov, &es, &ee)) {
        fprintf(stderr, "alf-bench: %s\n", ee.msg);
        return -1;
    }
    snprintf(s->name, sizeof s->name, "%s", label);
    double lam = lambda_override > 0 ? lambda_override : es.spectrum.lambda[0];
    if (scene_optics(&es, s, lam)) return -1;
    s->w = s->h = w;
    s->planar = 1;
    s->Z = es.meshes[0].plane.centre[2] - es.occluder.origin[2];
    s->dxp = es.screen[0] / w;
    s->dyp = -es.screen[1] / w;
    s->x0 = -0.5 * es.screen[0] + 0.5 * s->dxp;
    s->y0 = 0.5 * es.screen[1] + 0.5 * s->dyp;
    s->n = (long)w * w;
    s->lit_fraction = 1;
    s->p = xcalloc((size_t)s->n * 3, sizeof *s->p);
    for (int j = 0; j < w; j++)
        for (int i = 0; i < w; i++) {
            double *p = s->p + 3 * ((long)j * w + i);
            p[0] = s->x0 + i * s->dxp, p[1] = s->y0 + j * s->dyp, p[2] = s->Z;
        }
    return 0;
}

static eng_result mesh_make(const eng_mesh_spec *m, double t, int id, eng_mesh **out, eng_error *err)
{
    eng_result r;
    eng_box_desc b = m->box;
    switch (m->kind) {
    case ENG_MESH_PLANE: r = eng_mesh_plane_create(&m->plane, out, err); break;
    case ENG_MESH_BOX:
    case ENG_MESH_ROOM:
        b.inward = m->kind == ENG_MESH_ROOM;
        r = eng_mesh_box_create(&b, out, err);
        break;
    case ENG_MESH_WAVY: r = eng_mesh_wavy_create(&m->wavy, t, out, err); break;
    default: return ENG_ERR_PARAM;
    }
    if (r) return r;
    for (int c = 0; c < 3; c++) (*out)->albedo[c] = m->albedo[c];
    (*out)->id = id;
    return ENG_OK;
}

/* G-buffer of an engine scene at w x h with the engine's rasteriser. */
static eng_gbuffer *scene_gbuffer(const eng_scene *es, int w, int h, double time)
{
    eng_mesh *meshes[ENG_SCENE_MAX_MESHES] = {0};
    eng_raster *ras = NULL;
    eng_gbuffer *gb = NULL;
    eng_error ee;
    int ok = 1;
    for (int i = 0; i < es->nmeshes && ok; i++) ok = !mesh_make(&es->meshes[i], time, i, &meshes[i], &ee);
    eng_raster_desc rd = {.w = w, .h = h, .tile = es->render.tile, .cull = ENG_CULL_BACK};
    ok = ok && !eng_raster_create(&rd, &ras, &ee) && !eng_gbuffer_create(w, h, &gb, &ee) &&
         !eng_raster_begin(ras, &es->camera, &ee);
    for (int i = 0; i < es->nmeshes && ok; i++) ok = !eng_raster_draw(ras, meshes[i], &ee);
    ok = ok && !eng_raster_gbuffer(ras, gb, &ee);
    for (int i = 0; i < es->nmeshes; i++) eng_mesh_destroy(meshes[i]);
    eng_raster_destroy(ras);
    if (!ok) {
        fprintf(stderr, "alf-bench: %s: %s\n", es->name, ee.msg);
        eng_gbuffer_destroy(gb);
        return NULL;
    }
    return gb;
}

/* The engine's beam test (eng_frame.c): the occluder's shadow along the
 * source's rays widened by 10 lambda / (narrowest opening) a side. */
typedef struct beam { double u[3], v[3], n[3], o[3], th0[2], half[2], spread[2], zs; } beam;

static void beam_make(const eng_scene *es, beam *b)
{
    alf_error ae;
    alf_occluder_frame(&es->occluder, b->u, b->v, b->n, &ae);
    memcpy(b->o, es->occluder.origin, sizeof b->o);
    double lmax = 0;
    for (int l = 0; l < es->spectrum.n; l++) lmax = fmax(lmax, es->spectrum.lambda[l]);
    for (int k = 0; k < 2; k++) {
        alf_transformer *t;
        alf_transformer_create(k ? &es->occluder.y : &es->occluder.x, lmax, &t, &ae);
        double feat = alf_transformer_feature(t), span = alf_transformer_span(t);
        b->half[k] = 0.5 * span;
        b->spread[k] = feat > 0 ? 10 * lmax / feat : 4.0;
        alf_transformer_destroy(t);
    }
    b->zs = 0;
    if (es->source.kind == ALF_SOURCE_PLANE) {
        double dz = dot3(es->source.dir, b->n);
        b->th0[0] = dot3(es->source.dir, b->u) / dz;
        b->th0[1] = dot3(es->source.dir, b->v) / dz;
    } else {
        double d[3] = {es->source.pos[0] - b->o[0], es->source.pos[1] - b->o[1], es->source.pos[2] - b->o[2]};
        b->zs = -dot3(d, b->n);
        b->th0[0] = -dot3(d, b->u) / b->zs;
        b->th0[1] = -dot3(d, b->v) / b->zs;
    }
}

static void beam_local(const beam *b, const double *w, double *p)
{
    double d[3] = {w[0] - b->o[0], w[1] - b->o[1], w[2] - b->o[2]};
    p[0] = dot3(d, b->u), p[1] = dot3(d, b->v), p[2] = dot3(d, b->n);
}

static int beam_in(const beam *b, const double *p)
{
    if (!(p[2] > 0)) return 0;
    for (int k = 0; k < 2; k++) {
        double grow = b->zs > 0 ? 1 + p[2] / b->zs : 1;
        if (fabs(p[k] - b->th0[k] * p[2]) > b->half[k] * grow + p[2] * b->spread[k]) return 0;
    }
    return 1;
}

/* A 3D scene (box, wavy): receivers are the visible pixels in the beam. */
static int scene_surface(bench_scene *s, const char *label, const char *builtin, int w)
{
    eng_scene es;
    eng_error ee;
    memset(s, 0, sizeof *s);
    if (eng_scene_builtin(builtin, NULL, &es, &ee)) {
        fprintf(stderr, "alf-bench: %s\n", ee.msg);
        return -1;
    }
    snprintf(s->name, sizeof s->name, "%s", label);
    if (scene_optics(&es, s, es.spectrum.lambda[0])) return -1;
    s->w = s->h = w;
    eng_gbuffer *gb = scene_gbuffer(&es, w, w, es.time);
    if (!gb) return -1;
    beam b;
    beam_make(&es, &b);
    s->p = xcalloc((size_t)w * w * 3, sizeof *s->p);
    long c = 0;
    for (long k = 0; k < (long)w * w; k++) {
        if (gb->id[k] < 0) continue;
        double p[3];
        beam_local(&b, gb->pos + 3 * k, p);
        if (!beam_in(&b, p)) continue;
        memcpy(s->p + 3 * c, p, sizeof p);
        c++;
    }
    eng_gbuffer_destroy(gb);
    s->n = c;
    s->lit_fraction = (double)c / ((double)w * w);
    return c > 0 ? 0 : -1;
}

/* ---------------------------------------------------------------- methods */

enum { BM_ALF_BRUTE, BM_ALF_SEP, BM_ALF_TABLE, BM_ALF_PROG, BM_OPD, BM_ASM, BM_COUNT };
static const char *const bm_name[BM_COUNT] = {"alf-brute", "alf-separable", "alf-table", "alf-progressive",
                                              "opd", "angular-spectrum"};

typedef struct cfg {
    int method;
    int variant;            /* OPD: alf_method; ASM: 0 sep, 1 2D; ALF table: 1 forced samples */
    int samples;            /* per axis, forced; 0: the planner's */
    double tol;
    int q;                  /* ASM: grid spacing = pixel pitch / q */
    int levels, level;      /* progressive: K and k */
    int exact;              /* ASM: exact transfer function */
    int ext;                /* ASM: window = ext x (screen and aperture); 0: 1 */
    int fixed_n;            /* ASM: a fixed grid of fixed_n nodes at fixed_d, centred (0: fit the screen) */
    double fixed_d;
    char vname[32], param[64];
    double t[MAXREP], bt[MAXREP]; /* per run: total and (multi-wavelength) build, ms */
    int nt;
    long timed;             /* receivers timed (brute: a subset) */
    double err, err_full, err_rs;
    int sx, sy;
    long nodes;
    char note[200];
    int failed;
    int noerr;              /* skip the error bookkeeping (multi-wavelength runs) */
    double first_s;         /* wall time of the first run, s */
    double build_ms;        /* the last run's build (planning, samples, tables, FFTs) */
    double coverage;        /* fraction of receivers the method gave a value for (first run) */
} cfg;

static void cfg_name(cfg *c)
{
    switch (c->method) {
    case BM_ALF_BRUTE:
    case BM_ALF_SEP: snprintf(c->vname, sizeof c->vname, "%s", bm_name[c->method]); snprintf(c->param, sizeof c->param, "M=%d", c->samples); break;
    case BM_ALF_TABLE:
        snprintf(c->vname, sizeof c->vname, "%s", c->samples ? "alf-table-M" : "alf-table");
        if (c->samples) snprintf(c->param, sizeof c->param, "tol=%.0e M=%d", c->tol, c->samples);
        else snprintf(c->param, sizeof c->param, "tol=%.0e", c->tol);
        break;
    case BM_ALF_PROG:
        snprintf(c->vname, sizeof c->vname, "alf-progressive");
        snprintf(c->param, sizeof c->param, "k=%d/%d M=%d", c->level, c->levels, c->samples);
        break;
    case BM_OPD:
        snprintf(c->vname, sizeof c->vname, "opd-%s", alf_method_name((alf_method)c->variant));
        if (c->variant == ALF_METHOD_TABLE) snprintf(c->param, sizeof c->param, "table tol=%.0e M=%d", c->tol, c->samples);
        else snprintf(c->param, sizeof c->param, "%s M=%d", alf_method_name((alf_method)c->variant), c->samples);
        break;
    case BM_ASM:
        snprintf(c->vname, sizeof c->vname, "asm-%s%s", c->variant ? "2d" : "sep", c->fixed_n ? "-fixed" : "");
        if (c->fixed_n)
            snprintf(c->param, sizeof c->param, "%s %s n=%d d=%.3gum", c->variant ? "2d" : "sep",
                     c->exact ? "exact-tf" : "fresnel-tf", c->fixed_n, c->fixed_d * 1e6);
        else
            snprintf(c->param, sizeof c->param, "%s %s q=%d w=%d", c->variant ? "2d" : "sep", c->exact ? "exact-tf" : "fresnel-tf",
                     c->q, c->ext > 1 ? c->ext : 1);
        break;
    }
}

static cfg mk(int method, int variant, int samples, double tol, int q)
{
    cfg c;
    memset(&c, 0, sizeof c);
    c.method = method, c.variant = variant, c.samples = samples, c.tol = tol, c.q = q;
    c.err = c.err_full = c.err_rs = NAN;
    cfg_name(&c);
    return c;
}

static alf_peer_samples *peer_axis(const bench_scene *s, int k, int M)
{
    const axis_desc *a = &s->ax[k];
    alf_peer_samples *ps = NULL;
    alf_error e;
    if (a->lens) {
        alf_peer_sample *v = xcalloc((size_t)M, sizeof *v);
        double h = a->a / M;
        for (int i = 0; i < M; i++) {
            double x = a->lo + (i + 0.5) * h, ph = -M_PI * x * x / (s->lambda * a->f);
            v[i] = (alf_peer_sample){x, cos(ph), sin(ph), h};
        }
        alf_peer_samples_create(v, M, &ps, &e);
        free(v);
    } else {
        alf_peer_slits_desc d = {a->sl, a->nsl, M, 0};
        if (alf_peer_samples_create_slits(&d, &ps, &e)) fprintf(stderr, "alf-bench: %s\n", e.msg);
    }
    return ps;
}

/* The smallest n' >= n with no prime factor above 7 (fast FFTs). */
static int smooth(int n)
{
    for (;; n++) {
        int m = n;
        for (int p = 2; p <= 7; p++)
            while (m % p == 0) m /= p;
        if (m == 1) return n;
    }
}

/* One 1D band-limited ASM along axis k of a planar scene; the other axis a
 * 2-point dummy at 1 km spacing (its transfer function is 1 to 1e-13). */
typedef struct asm_axis { alf_asm *a; double x0, d; int n; } asm_axis;

static void asm_lattice(const bench_scene *s, int k, const cfg *c, double *x0, double *d, int *n)
{
    if (c->fixed_n) {
        *d = c->fixed_d, *n = c->fixed_n;
        *x0 = -(0.5 * c->fixed_n - 0.5) * c->fixed_d;
        return;
    }
    int q = c->q;
    double c0 = k ? s->y0 : s->x0, pitch = fabs(k ? s->dyp : s->dxp);
    double half = 0.5 * (k ? s->h : s->w) * pitch, ctr = c0 + (k ? -1 : 1) * (half - 0.5 * pitch);
    double lo = fmin(ctr - half, s->ax[k].lo), hi = fmax(ctr + half, s->ax[k].hi);
    if (c->ext > 1) { /* a wider window lifts the band limit, window / (lambda Z) */
        double mid = 0.5 * (lo + hi), hw = 0.5 * (hi - lo) * c->ext;
        lo = mid - hw, hi = mid + hw;
    }
    *d = q > 0 ? pitch / q : pitch * -q; /* q < 0: coarser than the pixels, read back bilinearly */
    /* nodes at c0 + m d: every pixel centre is a node */
    long mlo = (long)floor((lo - c0) / *d), mhi = (long)ceil((hi - c0) / *d);
    *n = smooth((int)(mhi - mlo + 1)); /* FFT-friendly: the window grows on the far side */
    *x0 = c0 + mlo * *d;
}

/* Cell-averaged mask of axis k on n nodes from x0 at spacing d (re, im). */
static void asm_mask(const bench_scene *s, int k, double x0, double d, int n, double *t)
{
    const axis_desc *a = &s->ax[k];
    for (int i = 0; i < n; i++) {
        double x = x0 + i * d, c = 0;
        if (a->lens) {
            c = fmax(0, fmin(x + 0.5 * d, a->hi) - fmax(x - 0.5 * d, a->lo)) / d;
            double ph = -M_PI * x * x / (s->lambda * a->f);
            t[2 * i] = c * cos(ph), t[2 * i + 1] = c * sin(ph);
            continue;
        }
        for (int j = 0; j < a->nsl; j++) {
            double lo = a->sl[j].center - 0.5 * a->sl[j].width, hi = lo + a->sl[j].width;
            c += fmax(0, fmin(x + 0.5 * d, hi) - fmax(x - 0.5 * d, lo)) / d;
        }
        t[2 * i] = c, t[2 * i + 1] = 0;
    }
}

static int asm_axis_make(const bench_scene *s, int k, const cfg *c, double Z, asm_axis *out)
{
    double x0, d;
    int n, exact = c->exact;
    asm_lattice(s, k, c, &x0, &d, &n);
    double *t = xcalloc(2 * (size_t)n, sizeof *t), dummy[4] = {1, 0, 1, 0};
    asm_mask(s, k, x0, d, n, t);
    alf_asm_desc ad = {k ? 2 : n, k ? n : 2, k ? 1e3 : d, k ? d : 1e3, k ? 0 : x0, k ? x0 : 0, s->lambda,
                       exact ? ALF_ASM_EXACT : ALF_ASM_FRESNEL, 1, 0};
    alf_error e;
    int r = alf_asm_create(&ad, &out->a, &e);
    if (!r) r = k ? alf_asm_propagate_separable(out->a, dummy, t, Z, &e) : alf_asm_propagate_separable(out->a, t, dummy, Z, &e);
    free(t);
    if (r) {
        fprintf(stderr, "alf-bench: asm: %s\n", e.msg);
        alf_asm_destroy(out->a);
        out->a = NULL;
        return -1;
    }
    out->x0 = x0, out->d = d, out->n = n;
    return 0;
}

static double asm_axis_at(const asm_axis *a, int k, double X)
{
    return k ? alf_asm_sample(a->a, 0, X) : alf_asm_sample(a->a, X, 0);
}

/* Max |I - ref| / peak over a list of receivers (NaN values skipped and
 * counted in *missing). */
static double err_over(const bench_scene *s, const double *I, const long *idx, long n, long *missing)
{
    double e = 0;
    long miss = 0;
    for (long k = 0; k < n; k++) {
        long i = idx ? idx[k] : k;
        if (isnan(I[i])) {
            miss++;
            continue;
        }
        e = fmax(e, fabs(I[i] - s->ref[i]));
    }
    if (missing) *missing = miss;
    return miss == n ? NAN : e / s->peak;
}

/* Runs one configuration once: build and evaluate over the receivers (or,
 * for brute forces after the first run, over a timed subset). On the first
 * run also fills the errors. Returns 0 or -1 (the configuration failed). */
static int run_cfg(const bench_scene *s, cfg *c, double *I)
{
    int brute = c->method == BM_ALF_BRUTE || (c->method == BM_OPD && c->variant == ALF_METHOD_BRUTE);
    /* O(M) a receiver, the same work everywhere: may be timed on a subset */
    int direct = brute || c->method == BM_ALF_SEP || c->method == BM_ALF_PROG ||
                 (c->method == BM_OPD && c->variant == ALF_METHOD_SEPARABLE);
    int first = c->nt == 0;
    /* receivers to evaluate: all; brute forces the error subset on the first
     * run; later runs of slow direct methods a spread-out part of the frame */
    const long *idx = NULL;
    long *pick = NULL;
    long cnt = s->n;
    if (brute && first) {
        idx = s->sub;
        cnt = s->nsub;
    } else if (direct && !first && c->timed < s->n) {
        cnt = c->timed;
        pick = xcalloc((size_t)cnt, sizeof *pick);
        double st = (double)s->n / cnt;
        for (long k = 0; k < cnt; k++) pick[k] = (long)(k * st + 0.5 * st);
        idx = pick;
    }
    double t0 = now(), tb = 0;
    alf_error e;
    if (c->method <= BM_ALF_PROG) {
        alf_gather_desc d = {0};
        d.occ = s->occ;
        d.src = s->src;
        d.lambda = s->lambda;
        d.method = c->method == BM_ALF_BRUTE ? ALF_METHOD_BRUTE : c->method == BM_ALF_TABLE ? ALF_METHOD_TABLE
                                                                                          : ALF_METHOD_SEPARABLE;
        d.samples = c->samples;
        d.tol = c->tol;
        d.receivers = s->box;
        if (c->method == BM_ALF_PROG) d.levels = c->levels;
        /* alf-separable is the O(M) sum itself; the far-field table is the
         * planner's model, charted with alf-table */
        if (c->method == BM_ALF_SEP) d.far_field = -1;
        alf_gather *g;
        if (alf_gather_create(&d, &g, &e)) {
            snprintf(c->note, sizeof c->note, "%.190s", e.msg);
            return -1;
        }
        tb = now() - t0;
        if (c->method == BM_ALF_PROG) {
            int K = c->level;
#pragma omp parallel for schedule(dynamic, 256)
            for (long k = 0; k < cnt; k++) {
                long i = idx ? idx[k] : k;
                const double *p = s->p + 3 * i;
                double ax = 0, ay = 0;
                for (int l = 0; l < K; l++) {
                    ax += alf_gather_axis_level(g, 0, l, p[0], p[2]);
                    ay += alf_gather_axis_level(g, 1, l, p[1], p[2]);
                }
                double px = alf_gather_axis_points(g, 0, p[0], p[2]), py = alf_gather_axis_points(g, 1, p[1], p[2]);
                I[i] = alf_gather_axis_partial(g, 0, K, ax, px, p[2]) * alf_gather_axis_partial(g, 1, K, ay, py, p[2]);
            }
        } else {
#pragma omp parallel for schedule(dynamic, 64)
            for (long k = 0; k < cnt; k++) {
                long i = idx ? idx[k] : k;
                const double *p = s->p + 3 * i;
                I[i] = alf_gather_irradiance_local(g, p[0], p[1], p[2]);
            }
        }
        if (first) {
            const alf_plan *pl = alf_gather_get_plan(g);
            c->sx = pl->x.samples, c->sy = pl->y.samples;
            c->nodes = (long)pl->x.table_n * (pl->x.table_nz > 0 ? pl->x.table_nz : 1) +
                       (long)pl->y.table_n * (pl->y.table_nz > 0 ? pl->y.table_nz : 1);
            if (!pl->x.table_n && !pl->y.table_n) c->nodes = 0;
            char *n = c->note;
            size_t L = sizeof c->note;
            n[0] = 0;
            if (c->method == BM_ALF_TABLE && strstr(pl->reason, "separable gather used"))
                snprintf(n, L, "table too large: planner fell back to separable;");
            if (pl->undersampled) snprintf(n + strlen(n), L - strlen(n), " under-sampled (Nyquist %d %d);", pl->x.nyquist, pl->y.nyquist);
            if (pl->beyond_paraxial) snprintf(n + strlen(n), L - strlen(n), " beyond paraxial %.1f deg;", pl->max_angle * 180 / M_PI);
        }
        alf_gather_destroy(g);
    } else if (c->method == BM_OPD) {
        alf_peer_samples *px = peer_axis(s, 0, c->samples), *py = peer_axis(s, 1, c->samples);
        alf_peer_opd_desc d = {0};
        d.x = px, d.y = py;
        d.light = s->light;
        d.method = (alf_method)c->variant;
        d.receivers = s->box;
        d.tol = c->tol;
        alf_peer_opd *o = NULL;
        alf_result r = px && py ? alf_peer_opd_create(&d, &o, &e) : ALF_ERR_PARAM;
        if (first) {
            c->sx = px ? alf_peer_samples_count(px) : 0;
            c->sy = py ? alf_peer_samples_count(py) : 0;
        }
        alf_peer_samples_destroy(px);
        alf_peer_samples_destroy(py);
        if (r) {
            snprintf(c->note, sizeof c->note, "%.190s", e.msg);
            return -1;
        }
        tb = now() - t0;
#pragma omp parallel for schedule(dynamic, 64)
        for (long k = 0; k < cnt; k++) {
            long i = idx ? idx[k] : k;
            const double *p = s->p + 3 * i;
            I[i] = alf_peer_opd_irradiance(o, p[0], p[1], p[2]);
        }
        if (first && c->variant == ALF_METHOD_TABLE) {
            alf_peer_table_info ti;
            c->nodes = 0;
            for (int k = 0; k < 2; k++)
                if (!alf_peer_opd_get_table_info(o, k, &ti)) c->nodes += (long)ti.n_theta * (ti.n_u > 0 ? ti.n_u : 1);
        }
        alf_peer_opd_destroy(o);
    } else { /* ASM, planar scenes */
        if (c->variant == 0) {
            asm_axis ax, ay;
            if (asm_axis_make(s, 0, c, s->Z, &ax)) return -1;
            if (asm_axis_make(s, 1, c, s->Z, &ay)) {
                alf_asm_destroy(ax.a);
                return -1;
            }
            tb = now() - t0;
#pragma omp parallel for schedule(static)
            for (long k = 0; k < cnt; k++) {
                const double *p = s->p + 3 * k;
                I[k] = asm_axis_at(&ax, 0, p[0]) * asm_axis_at(&ay, 1, p[1]);
            }
            if (first) c->sx = ax.n, c->sy = ay.n;
            alf_asm_destroy(ax.a);
            alf_asm_destroy(ay.a);
        } else {
            double x0, y0, dx, dy;
            int nx, ny;
            asm_lattice(s, 0, c, &x0, &dx, &nx);
            asm_lattice(s, 1, c, &y0, &dy, &ny);
            double *tx = xcalloc(2 * (size_t)nx, sizeof *tx), *ty = xcalloc(2 * (size_t)ny, sizeof *ty);
            double *t2 = xcalloc(2 * (size_t)nx * ny, sizeof *t2);
            asm_mask(s, 0, x0, dx, nx, tx);
            asm_mask(s, 1, y0, dy, ny, ty);
            for (int j = 0; j < ny; j++)
                for (int i = 0; i < nx; i++) {
                    double *v = t2 + 2 * ((size_t)j * nx + i);
                    v[0] = tx[2 * i] * ty[2 * j] - tx[2 * i + 1] * ty[2 * j + 1];
                    v[1] = tx[2 * i] * ty[2 * j + 1] + tx[2 * i + 1] * ty[2 * j];
                }
            alf_asm_desc ad = {nx, ny, dx, dy, x0, y0, s->lambda, c->exact ? ALF_ASM_EXACT : ALF_ASM_FRESNEL, 0, 0};
            alf_asm *a = NULL;
            alf_result r = alf_asm_create(&ad, &a, &e);
            if (!r) r = alf_asm_propagate(a, t2, s->Z, &e);
            free(tx), free(ty), free(t2);
            if (r) {
                snprintf(c->note, sizeof c->note, "%.190s", e.msg);
                alf_asm_destroy(a);
                return -1;
            }
            tb = now() - t0;
#pragma omp parallel for schedule(static)
            for (long k = 0; k < cnt; k++) {
                const double *p = s->p + 3 * k;
                I[k] = alf_asm_sample(a, p[0], p[1]);
            }
            if (first) c->sx = nx, c->sy = ny;
            alf_asm_destroy(a);
        }
    }
    double t1 = now();
    double ms = 1e3 * (t1 - t0);
    c->build_ms = 1e3 * tb;
    free(pick);
    if (cnt < s->n) /* build once, evaluation scaled from the receivers run to the frame's */
        ms = 1e3 * (tb + (t1 - t0 - tb) * (double)s->n / (double)cnt);
    if (first) {
        c->first_s = t1 - t0;
        c->timed = s->n;
        if (brute || (direct && ms > 1500)) {
            /* later runs: about 0.15 s of evaluation each, at least 256 receivers */
            double per = (t1 - t0 - tb) / (double)cnt;
            long want = (long)(0.15 / fmax(per, 1e-9));
            c->timed = want < 256 ? 256 : want > s->n ? s->n : want;
        }
    }
    if (c->nt < MAXREP) c->t[c->nt++] = ms;
    if (first && !c->noerr) {
        long miss = 0;
        c->err = err_over(s, I, s->sub, s->nsub, &miss);
        long nan_all = 0;
        if (!brute)
            for (long k = 0; k < s->n; k++) nan_all += isnan(I[k]);
        c->coverage = brute ? 1.0 - (double)miss / s->nsub : 1.0 - (double)nan_all / s->n;
        if (!brute) {
            c->err_full = err_over(s, I, NULL, s->n, NULL);
            if (miss) snprintf(c->note + strlen(c->note), sizeof c->note - strlen(c->note), " %ld of subset outside the grid;", miss);
        }
        double er = 0;
        int have = 0;
        for (long k = 0; k < s->nrs; k++) {
            double v = I[s->rs[k]];
            if (isnan(v) || isnan(s->ref_rs[k])) continue;
            er = fmax(er, fabs(v - s->ref_rs[k]));
            have = 1;
        }
        c->err_rs = have ? er / s->peak : NAN;
    }
    return 0;
}

/* ------------------------------------------------------------------- CSV */

static FILE *csv_open(const char *file, const char *header)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", opt.out, file);
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "alf-bench: cannot write %s: %s\n", path, strerror(errno));
        exit(1);
    }
    fprintf(f, "%s\n", header);
    return f;
}

static void clean(char *s)
{
    for (; *s; s++)
        if (*s == ',' || *s == '\n' || *s == '"') *s = ';';
}

#define SWEEP_HEADER                                                                                         \
    "scene,method,variant,parameter,median_ms,error,error_full,error_rs,pixels,timed_pixels,samples_x,"     \
    "samples_y,table_nodes,reps,note"

static void csv_row(FILE *f, const bench_scene *s, cfg *c)
{
    if (c->timed < s->n && !strstr(c->note, "scaled"))
        snprintf(c->note + strlen(c->note), sizeof c->note - strlen(c->note),
                 " %s; repeats timed on %ld receivers and scaled to %ld;",
                 c->method == BM_ALF_BRUTE || (c->method == BM_OPD && c->variant == ALF_METHOD_BRUTE)
                     ? "error and first timing on the error subset"
                     : "first run over every receiver",
                 c->timed, s->n);
    clean(c->note);
    fprintf(f, "%s,%s,%s,%s,%.6g,%.6g,%.6g,%.6g,%ld,%ld,%d,%d,%ld,%d,%s\n", s->name, bm_name[c->method], c->vname,
            c->param, median(c->t, c->nt), c->err, c->err_full, c->err_rs, s->n, c->timed, c->sx, c->sy, c->nodes,
            c->nt, c->note);
}

/* ------------------------------------------------------------ the sweeps */

typedef struct result_set {
    char scene[32];
    int n;
    cfg c[MAXCFG];
} result_set;

static result_set results[12];
static int nresults;

/* Runs configurations interleaved: reps rounds over all of them. */
static void run_all(const bench_scene *s, cfg *c, int n, int reps)
{
    double *I = xcalloc((size_t)s->n, sizeof *I);
    for (int r = 0; r < reps; r++) {
        double t0 = now();
        for (int i = 0; i < n; i++) {
            /* a family (method and variant) whose previous, smaller member took
             * more than 8 s to run stops there */
            if (r == 0 && i > 0 && !strcmp(c[i].vname, c[i - 1].vname) && c[i].method != BM_ALF_PROG &&
                (c[i - 1].failed == 2 || (c[i - 1].nt && c[i - 1].first_s > 4))) {
                c[i].failed = 2;
                say("    %-16s %-28s skipped: the previous one took over 4 s\n", c[i].vname, c[i].param);
            }
            if (c[i].failed) continue;
            /* slow configurations get fewer repeats: 3 above 1 s a frame, 1
             * above 4 s (direct methods are timed on a subset instead) */
            if (c[i].nt && c[i].timed == s->n && ((r >= 3 && c[i].t[0] > 1000) || (r >= 1 && c[i].t[0] > 4000))) continue;
            for (long k = 0; k < s->n; k++) I[k] = NAN;
            if (run_cfg(s, &c[i], I)) {
                c[i].failed = 1;
                say("    %s %s failed: %s\n", c[i].vname, c[i].param, c[i].note);
            } else if (r == 0) {
                say("    %-16s %-28s %10.3f ms  err %.2e (full %.2e, RS %.2e)  M %d %d%s%s\n", c[i].vname, c[i].param,
                    c[i].t[0], c[i].err, c[i].err_full, c[i].err_rs, c[i].sx, c[i].sy, c[i].note[0] ? "  " : "",
                    c[i].note);
            }
        }
        say("  %s: repeat %d of %d done (%.1f s)\n", s->name, r + 1, reps, now() - t0);
    }
    free(I);
}

static int add(cfg *c, int n, cfg x)
{
    if (n < MAXCFG) c[n++] = x;
    return n;
}

/* The OPD table's sample count for a tolerance: the smallest M of the OPD
 * separable sweep whose error is below tol / 2 (else the largest). */
static int opd_samples_for(const cfg *c, int n, double tol)
{
    int best = 0, largest = 0;
    for (int i = 0; i < n; i++) {
        if (c[i].method != BM_OPD || c[i].variant != ALF_METHOD_SEPARABLE || c[i].failed) continue;
        if (c[i].samples > largest) largest = c[i].samples;
        if (c[i].err <= 0.5 * tol && (!best || c[i].samples < best)) best = c[i].samples;
    }
    return best ? best : largest;
}

typedef struct qe { int q, ext; } qe; /* ASM: grid refinement and window factor */

typedef struct sweep_spec {
    const int *brute, *sep, *obrute;
    int nbrute, nsep, nobrute;
    const double *tol;
    int ntol;
    const qe *asm_q, *asm2_q;
    int nq, nq2;
    int prog_m, prog_k;     /* progressive: M and K levels (0: none) */
} sweep_spec;

static void sweep_scene(bench_scene *s, const sweep_spec *sp, FILE *all)
{
    result_set *rs = &results[nresults++];
    snprintf(rs->scene, sizeof rs->scene, "%s", s->name);
    cfg *c = rs->c;
    int n = 0;
    for (int i = 0; i < sp->nbrute; i++) n = add(c, n, mk(BM_ALF_BRUTE, 0, sp->brute[i], 0, 0));
    for (int i = 0; i < sp->nsep; i++) n = add(c, n, mk(BM_ALF_SEP, 0, sp->sep[i], 0, 0));
    for (int i = 0; i < sp->ntol; i++) n = add(c, n, mk(BM_ALF_TABLE, 0, 0, sp->tol[i], 0));
    for (int k = 1; k <= sp->prog_k; k++) {
        cfg x = mk(BM_ALF_PROG, 0, sp->prog_m, 0, 0);
        x.levels = sp->prog_k, x.level = k;
        cfg_name(&x);
        n = add(c, n, x);
    }
    for (int i = 0; i < sp->nobrute; i++) n = add(c, n, mk(BM_OPD, ALF_METHOD_BRUTE, sp->obrute[i], 0, 0));
    for (int i = 0; i < sp->nsep; i++) n = add(c, n, mk(BM_OPD, ALF_METHOD_SEPARABLE, sp->sep[i], 0, 0));
    if (s->planar) {
        for (int v = 0; v < 2; v++)
            for (int i = 0; i < (v ? sp->nq2 : sp->nq); i++) {
                const qe *e = v ? &sp->asm2_q[i] : &sp->asm_q[i];
                cfg x = mk(BM_ASM, v, 0, 0, e->q);
                x.ext = e->ext;
                cfg_name(&x);
                n = add(c, n, x);
            }
    }
    say("%s: %d configurations, %d repeats\n", s->name, n, opt.reps);
    run_all(s, c, n, opt.reps);
    /* second phase: OPD tables, sized by the OPD separable errors just measured */
    int n0 = n;
    for (int i = 0; i < sp->ntol; i++) {
        cfg x = mk(BM_OPD, ALF_METHOD_TABLE, opd_samples_for(c, n0, sp->tol[i]), sp->tol[i], 0);
        n = add(c, n, x);
    }
    run_all(s, c + n0, n - n0, opt.reps);
    rs->n = n;
    char file[64];
    snprintf(file, sizeof file, "%s.csv", s->name);
    FILE *f = csv_open(file, SWEEP_HEADER);
    for (int i = 0; i < n; i++)
        if (!c[i].failed) {
            csv_row(f, s, &c[i]);
            csv_row(all, s, &c[i]);
        }
    fclose(f);
}

/* ------------------------------------------------------ stability: Fresnel
 * Square 0.5 mm, 700 nm, distance 0.5 mm .. 10 m, every method at a fixed
 * model size (and the planner beside them, which is not fixed). */
static void stability_fresnel(void)
{
    static const double full_mm[] = {0.5, 1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 3000, 10000};
    static const double quick_mm[] = {10, 3000};
    const double *zmm = opt.quick ? quick_mm : full_mm;
    int nz = opt.quick ? 2 : (int)(sizeof full_mm / sizeof *full_mm);
    int w = opt.quick ? 32 : 128, M = 256, reps = opt.quick ? 1 : 3;
    FILE *f = csv_open("stability_fresnel.csv",
                       "scene,method,variant,parameter,distance_mm,fresnel_number,median_ms,error,coverage,"
                       "model_error_rs,samples_x,samples_y,note");
    say("stability against the Fresnel number: square 0.5 mm, 700 nm, %d distances, %dx%d receivers\n", nz, w, w);
    for (int iz = 0; iz < nz; iz++) {
        bench_scene s;
        eng_scene_overrides ov;
        eng_scene_overrides_init(&ov);
        ov.distance_mm = zmm[iz];
        if (scene_planar(&s, "square-0.5mm", "aperture", &ov, w, 0)) continue;
        /* error over every receiver; RS on five points of the centre row */
        s.nsub = s.n;
        s.sub = xcalloc((size_t)s.n, sizeof *s.sub);
        for (long k = 0; k < s.n; k++) s.sub[k] = k;
        s.nrs = opt.quick ? 0 : 5;
        s.rs = xcalloc(5, sizeof *s.rs);
        for (int m = 0; m < s.nrs; m++) s.rs[m] = (long)(w / 2) * w + w / 2 + m * (w / 2 - 1) / 4;
        scene_reference(&s);
        double a = s.ax[0].sl[0].width, nf = 0.25 * a * a / (s.lambda * s.Z);
        cfg c[8];
        int n = 0;
        c[n++] = mk(BM_ALF_SEP, 0, M, 0, 0);
        c[n++] = mk(BM_ALF_TABLE, 1, M, 1e-4, 0);
        c[n++] = mk(BM_ALF_TABLE, 0, 0, 1e-4, 0);
        c[n++] = mk(BM_OPD, ALF_METHOD_SEPARABLE, M, 0, 0);
        c[n++] = mk(BM_OPD, ALF_METHOD_TABLE, M, 1e-4, 0);
        cfg fx = mk(BM_ASM, 0, 0, 0, 1);
        fx.fixed_n = 512, fx.fixed_d = 2.5e-6;
        cfg_name(&fx);
        c[n++] = fx;
        c[n++] = mk(BM_ASM, 0, 0, 0, 512 / w);
        run_all(&s, c, n, reps);
        for (int i = 0; i < n; i++) {
            if (c[i].failed) continue;
            clean(c[i].note);
            fprintf(f, "%s,%s,%s,%s,%.6g,%.6g,%.6g,%.6g,%.4g,%.6g,%d,%d,%s\n", s.name, bm_name[c[i].method], c[i].vname,
                    c[i].param, zmm[iz], nf, median(c[i].t, c[i].nt), c[i].err, c[i].coverage,
                    s.nrs ? s.model_rs : NAN, c[i].sx, c[i].sy, c[i].note);
        }
        scene_free(&s);
    }
    fclose(f);
}

/* -------------------------------------------------------- stability: angle
 * Two 10 um slits 50 um apart (square holes), 550 nm, 20 mm: receivers on
 * a 64-point segment of Y = 0 three fringes wide centred at angle theta;
 * error against Rayleigh-Sommerfeld relative to the segment's own peak (the
 * envelope falls off axis: relative to the on-axis peak every method would
 * look perfect). Fixed cost: the sample counts and grids that suit the
 * on-axis segment, kept for every angle. */
static void angle_scene(bench_scene *s, double theta, double *fres)
{
    memset(s, 0, sizeof *s);
    snprintf(s->name, sizeof s->name, "double-slit-20mm");
    double lam = 550e-9, Z = 0.02, a = 10e-6, d = 50e-6, period = lam * Z / d;
    s->occ = (alf_occluder){.u = {1, 0, 0}, .v = {0, 1, 0}};
    s->occ.x = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = a, .count = 2, .separation = d};
    s->occ.y = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = a};
    s->src = (alf_source){.kind = ALF_SOURCE_PLANE, .dir = {0, 0, 1}};
    s->lambda = lam;
    axis_from_tx(&s->occ.x, &s->ax[0]);
    axis_from_tx(&s->occ.y, &s->ax[1]);
    s->light = (alf_peer_light){.kind = ALF_SOURCE_PLANE, .lambda = lam};
    s->w = 64, s->h = 1, s->n = 64;
    s->lit_fraction = 1;
    s->p = xcalloc(3 * 64, sizeof *s->p);
    double xc = Z * tan(theta);
    for (int i = 0; i < 64; i++) {
        s->p[3 * i] = xc + (i / 63.0 - 0.5) * 3 * period;
        s->p[3 * i + 1] = 0;
        s->p[3 * i + 2] = Z;
    }
    s->nsub = s->nrs = 64;
    s->sub = xcalloc(64, sizeof *s->sub);
    s->rs = xcalloc(64, sizeof *s->rs);
    for (int i = 0; i < 64; i++) s->sub[i] = s->rs[i] = i;
    /* the reference of this sweep is Rayleigh-Sommerfeld; Fresnel aside */
    s->ref = xcalloc(64, sizeof *s->ref);
    s->ref_rs = xcalloc(64, sizeof *s->ref_rs);
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < 64; i++) {
        s->ref[i] = s->ref_rs[i] = ref_rs_at(s, s->p + 3 * i);
        fres[i] = ref_axis(s, 0, s->p[3 * i], Z) * ref_axis(s, 1, 0, Z);
    }
    s->peak = 0;
    for (int c = 0; c < 3; c++) s->box.lo[c] = INFINITY, s->box.hi[c] = -INFINITY;
    for (int i = 0; i < 64; i++) {
        s->peak = fmax(s->peak, s->ref[i]);
        for (int c = 0; c < 3; c++) s->box.lo[c] = fmin(s->box.lo[c], s->p[3 * i + c]), s->box.hi[c] = fmax(s->box.hi[c], s->p[3 * i + c]);
    }
    s->model_rs = 0;
    for (int i = 0; i < 64; i++) s->model_rs = fmax(s->model_rs, fabs(fres[i] - s->ref[i]) / s->peak);
}

/* An ASM of the angle scene over a fixed grid: 2D exact (sized for the
 * on-axis segment) or 1D-per-axis Fresnel (a window reaching theta_max). */
typedef struct angle_asm { alf_asm *a, *b; int sep; double ms[MAXREP]; int nt; char param[64]; int nx, ny; } angle_asm;

static void angle_asm_run(const bench_scene *s, angle_asm *A, double theta_max)
{
    double t0 = now();
    alf_error e;
    const double Z = 0.02;
    alf_asm_destroy(A->a), alf_asm_destroy(A->b);
    A->a = A->b = NULL;
    if (!A->sep) {
        /* 1 um x 4 um cells over +-2 mm: the band limit, about window / (2 z)
         * in angle, must pass the 10 um slits' spectrum (first zero at
         * lambda / a = 3 deg) and the window must hold the receivers */
        int nx = opt.quick ? 1024 : 4096, ny = opt.quick ? 256 : 1024;
        double dx = 1e-6, dy = 4e-6, x0 = -(0.5 * nx - 0.5) * dx, y0 = -(0.5 * ny - 0.5) * dy;
        double *tx = xcalloc(2 * (size_t)nx, sizeof *tx), *ty = xcalloc(2 * (size_t)ny, sizeof *ty);
        double *t2 = xcalloc(2 * (size_t)nx * ny, sizeof *t2);
        asm_mask(s, 0, x0, dx, nx, tx);
        asm_mask(s, 1, y0, dy, ny, ty);
        for (int j = 0; j < ny; j++)
            for (int i = 0; i < nx; i++) t2[2 * ((size_t)j * nx + i)] = tx[2 * i] * ty[2 * j];
        alf_asm_desc ad = {nx, ny, dx, dy, x0, y0, s->lambda, ALF_ASM_EXACT, 0, 0};
        if (alf_asm_create(&ad, &A->a, &e) || alf_asm_propagate(A->a, t2, Z, &e)) say("    asm: %s\n", e.msg);
        free(tx), free(ty), free(t2);
        snprintf(A->param, sizeof A->param, "2d exact-tf %dx%d dx=1um dy=4um", nx, ny);
        A->nx = nx, A->ny = ny;
    } else {
        double dx = 0.25e-6, dy = 1e-6, xlo = -0.5e-3, xhi = Z * tan(theta_max) + 0.5e-3;
        int nx = (int)ceil((xhi - xlo) / dx) + 1, ny = 4001;
        double y0 = -(0.5 * ny - 0.5) * dy, dummy[4] = {1, 0, 1, 0};
        double *tx = xcalloc(2 * (size_t)nx, sizeof *tx), *ty = xcalloc(2 * (size_t)ny, sizeof *ty);
        asm_mask(s, 0, xlo, dx, nx, tx);
        asm_mask(s, 1, y0, dy, ny, ty);
        alf_asm_desc ax = {nx, 2, dx, 1e3, xlo, 0, s->lambda, ALF_ASM_FRESNEL, 1, 0};
        alf_asm_desc ay = {2, ny, 1e3, dy, 0, y0, s->lambda, ALF_ASM_FRESNEL, 1, 0};
        if (alf_asm_create(&ax, &A->a, &e) || alf_asm_propagate_separable(A->a, tx, dummy, Z, &e) ||
            alf_asm_create(&ay, &A->b, &e) || alf_asm_propagate_separable(A->b, dummy, ty, Z, &e))
            say("    asm: %s\n", e.msg);
        free(tx), free(ty);
        snprintf(A->param, sizeof A->param, "sep fresnel-tf nx=%d dx=0.25um", nx);
        A->nx = nx, A->ny = ny;
    }
    if (A->nt < MAXREP) A->ms[A->nt++] = 1e3 * (now() - t0);
}

static double angle_asm_at(const angle_asm *A, const double *p)
{
    if (!A->a) return NAN;
    if (!A->sep) return alf_asm_sample(A->a, p[0], p[1]);
    return alf_asm_sample(A->a, p[0], 0) * alf_asm_sample(A->b, 0, p[1]);
}

static void stability_angle(void)
{
    static const double full_deg[] = {0, 0.5, 1, 2, 3, 5, 7.5, 10, 15, 20, 25, 30};
    static const double quick_deg[] = {0, 20};
    const double *deg = opt.quick ? quick_deg : full_deg;
    int na = opt.quick ? 2 : (int)(sizeof full_deg / sizeof *full_deg), reps = opt.quick ? 1 : 3;
    double theta_max = deg[na - 1] * M_PI / 180;
    FILE *f = csv_open("stability_angle.csv",
                       "scene,method,variant,parameter,angle_deg,median_ms,error,error_fresnel,model_error_rs,"
                       "local_peak,coverage,samples_x,samples_y,note");
    say("stability against the receiver angle: two 10 um slits 50 um apart, 550 nm, 20 mm, %d angles\n", na);
    /* fixed cost: the planner's sample count for the on-axis segment */
    double fres[64];
    bench_scene s;
    angle_scene(&s, 0, fres);
    alf_gather_desc gd = {.occ = s.occ, .src = s.src, .lambda = s.lambda, .method = ALF_METHOD_SEPARABLE,
                          .tol = 1e-4, .receivers = s.box};
    alf_gather *g;
    alf_error e;
    int M0 = 200;
    double peak0 = s.peak;
    if (!alf_gather_create(&gd, &g, &e)) {
        M0 = alf_gather_get_plan(g)->x.samples;
        alf_gather_destroy(g);
    }
    say("  fixed cost: M = %d per axis (the planner's on axis, tol 1e-4)\n", M0);
    angle_asm A2 = {.sep = 0}, A1 = {.sep = 1};
    for (int r = 0; r < reps; r++) {
        angle_asm_run(&s, &A2, theta_max);
        angle_asm_run(&s, &A1, theta_max);
    }
    scene_free(&s);
    for (int ia = 0; ia < na; ia++) {
        double th = deg[ia] * M_PI / 180;
        angle_scene(&s, th, fres);
        cfg c[8];
        int n = 0;
        c[n++] = mk(BM_ALF_SEP, 0, M0, 0, 0);
        c[n++] = mk(BM_ALF_TABLE, 1, M0, 1e-4, 0);
        c[n++] = mk(BM_ALF_TABLE, 0, 0, 1e-4, 0);
        c[n++] = mk(BM_OPD, ALF_METHOD_SEPARABLE, M0, 0, 0);
        c[n++] = mk(BM_OPD, ALF_METHOD_TABLE, M0, 1e-4, 0);
        run_all(&s, c, n, reps);
        double I[64];
        for (int i = 0; i <= n; i++) {
            double ef = 0, cov = 1, ms;
            const char *mname, *vname, *param;
            char note[200] = "";
            int sx = 0, sy = 0;
            double err;
            if (i < n) {
                if (c[i].failed) continue;
                cfg once = c[i];
                once.nt = 0;
                for (int k = 0; k < 64; k++) I[k] = NAN;
                run_cfg(&s, &once, I);
                mname = bm_name[c[i].method], vname = c[i].vname, param = c[i].param;
                ms = median(c[i].t, c[i].nt), err = c[i].err;
                sx = c[i].sx, sy = c[i].sy;
                snprintf(note, sizeof note, "%s", c[i].note);
            } else {
                for (int k = 0; k < 64; k++) I[k] = 0;
                mname = bm_name[BM_ASM];
                vname = param = "";
                ms = err = 0;
            }
            for (int pass = 0; pass < (i < n ? 1 : 2); pass++) {
                angle_asm *A = pass ? &A1 : &A2;
                long miss = 0;
                if (i == n) {
                    for (int k = 0; k < 64; k++) I[k] = angle_asm_at(A, s.p + 3 * k);
                    vname = A->sep ? "asm-sep-fixed" : "asm-2d-fixed";
                    param = A->param;
                    ms = median(A->ms, A->nt);
                    err = err_over(&s, I, NULL, 64, &miss);
                    sx = A->nx, sy = A->ny;
                    snprintf(note, sizeof note, "%s", A->sep ? "window reaches the largest angle" : "grid sized for the on-axis segment");
                }
                ef = 0;
                int any = 0;
                for (int k = 0; k < 64; k++) {
                    if (isnan(I[k])) continue;
                    ef = fmax(ef, fabs(I[k] - fres[k]));
                    any = 1;
                }
                cov = 0;
                for (int k = 0; k < 64; k++) cov += !isnan(I[k]);
                cov /= 64;
                clean(note);
                fprintf(f, "%s,%s,%s,%s,%.6g,%.6g,%.6g,%.6g,%.6g,%.4g,%.4g,%d,%d,%s\n", s.name, mname, vname, param, deg[ia], ms,
                        err, any ? ef / s.peak : NAN, s.model_rs, s.peak / peak0, cov, sx, sy, note);
            }
        }
        say("  %.1f deg: Fresnel model vs RS %.2e of the local peak\n", deg[ia], s.model_rs);
        scene_free(&s);
    }
    alf_asm_destroy(A2.a), alf_asm_destroy(A2.b), alf_asm_destroy(A1.a), alf_asm_destroy(A1.b);
    fclose(f);
}

/* ------------------------------------------------------ Young's, white
 * Model size in wavelengths: n wavelengths over 380-780 nm, resolved to
 * linear sRGB, against the Fresnel reference at 61 wavelengths. */
static double young_white_ms7 = NAN, young_white_err7 = NAN, young_white_build7 = NAN;

static void young_white(FILE *all, const result_set *mono)
{
    static const int full_n[] = {3, 5, 7, 11, 15, 31};
    static const int quick_n[] = {3, 7};
    const int *nl = opt.quick ? quick_n : full_n;
    int nn = opt.quick ? 2 : 6, w = opt.quick ? 128 : 512, NREF = 61;
    bench_scene s;
    if (scene_planar(&s, "young-white", "young", NULL, w, 550e-9)) return;
    scene_subsets(&s, 512, 0);
    scene_reference(&s); /* 550 nm: the box and subsets; the colour reference below */
    alf_spectrum sref, sp[8];
    alf_error e;
    alf_spectrum_make(&sref, NREF, 380, 780, &e);
    double *ref = xcalloc(3 * (size_t)s.n, sizeof *ref), peak = 0;
    {
        double *rx = xcalloc((size_t)NREF * w, sizeof *rx), *ry = xcalloc((size_t)NREF * w, sizeof *ry);
        for (int l = 0; l < NREF; l++) {
            bench_scene sl = s;
            sl.lambda = sref.lambda[l];
            for (int i = 0; i < w; i++) rx[l * w + i] = ref_axis(&sl, 0, s.x0 + i * s.dxp, s.Z);
            for (int j = 0; j < w; j++) ry[l * w + j] = ref_axis(&sl, 1, s.y0 + j * s.dyp, s.Z);
        }
#pragma omp parallel for schedule(static)
        for (long k = 0; k < s.n; k++) {
            double irr[ALF_MAX_WAVELENGTHS];
            for (int l = 0; l < NREF; l++) irr[l] = rx[l * w + k % w] * ry[l * w + k / w];
            alf_spectrum_resolve(&sref, irr, ref + 3 * k);
        }
        free(rx), free(ry);
        for (long k = 0; k < 3 * s.n; k++) peak = fmax(peak, ref[k]);
    }
    int mopd = opd_samples_for(mono->c, mono->n, 1e-3);
    for (int i = 0; i < nn; i++) alf_spectrum_make(&sp[i], nl[i], 380, 780, &e);
    cfg c[2 * 8];
    int nc = 0;
    for (int i = 0; i < nn; i++) {
        cfg a = mk(BM_ALF_TABLE, 0, 0, 1e-3, 0), o = mk(BM_OPD, ALF_METHOD_TABLE, mopd, 1e-3, 0);
        cfg *x[2] = {&a, &o};
        for (int m = 0; m < 2; m++) {
            x[m]->variant = m == 1 ? ALF_METHOD_TABLE : 0;
            x[m]->levels = nl[i]; /* the wavelength count, for this sweep */
            char p[64];
            snprintf(p, sizeof p, "n=%d %.50s", nl[i], x[m]->param);
            snprintf(x[m]->param, sizeof x[m]->param, "%s", p);
            c[nc++] = *x[m];
        }
    }
    say("young-white: %d configurations (wavelengths x method), %d repeats, reference %d wavelengths\n", nc,
        opt.reps < 3 ? opt.reps : 3, NREF);
    double *I = xcalloc((size_t)s.n, sizeof *I), *rgb = xcalloc(3 * (size_t)s.n, sizeof *rgb);
    int reps = opt.reps < 3 ? opt.reps : 3;
    for (int r = 0; r < reps; r++) {
        for (int i = 0; i < nc; i++) {
            int si = 0;
            while (nl[si] != c[i].levels) si++;
            const alf_spectrum *S = &sp[si];
            double t0 = now(), build = 0;
            memset(rgb, 0, 3 * sizeof *rgb * (size_t)s.n);
            int fail = 0;
            for (int l = 0; l < S->n && !fail; l++) {
                bench_scene sl = s;
                sl.lambda = sl.light.lambda = S->lambda[l];
                cfg once = c[i];
                once.levels = 0, once.nt = 0, once.noerr = 1;
                fail = run_cfg(&sl, &once, I);
                build += once.build_ms;
                if (l == 0 && r == 0) c[i].sx = once.sx, c[i].sy = once.sy, c[i].nodes = once.nodes;
                const double *wl = S->weight[l];
#pragma omp parallel for schedule(static)
                for (long k = 0; k < s.n; k++)
                    for (int q = 0; q < 3; q++) rgb[3 * k + q] += wl[q] * I[k];
            }
            if (fail) {
                c[i].failed = 1;
                continue;
            }
            if (c[i].nt < MAXREP) {
                c[i].t[c[i].nt] = 1e3 * (now() - t0);
                c[i].bt[c[i].nt++] = build;
            }
            if (r == 0) {
                double em = 0, ef = 0, de = 0;
                for (long k = 0; k < s.n; k++)
                    for (int q = 0; q < 3; q++) ef = fmax(ef, fabs(rgb[3 * k + q] - ref[3 * k + q]));
                for (long m = 0; m < s.nsub; m++) {
                    long k = s.sub[m];
                    double a[3], b[3];
                    for (int q = 0; q < 3; q++) {
                        em = fmax(em, fabs(rgb[3 * k + q] - ref[3 * k + q]));
                        a[q] = rgb[3 * k + q] / peak, b[q] = ref[3 * k + q] / peak;
                    }
                    de += alf_delta_e76(a, b);
                }
                c[i].err = em / peak, c[i].err_full = ef / peak;
                c[i].timed = s.n;
                snprintf(c[i].note, sizeof c[i].note, "mean dE76 %.3g over the subset (rgb / peak); reference %d wavelengths",
                         de / s.nsub, NREF);
                say("    %-16s %-28s %10.3f ms  err %.2e (full %.2e)  %s\n", c[i].vname, c[i].param, c[i].t[0], c[i].err,
                    c[i].err_full, c[i].note);
            }
        }
        say("  young-white: repeat %d of %d done\n", r + 1, reps);
    }
    result_set *rs = &results[nresults++];
    snprintf(rs->scene, sizeof rs->scene, "%s", s.name);
    rs->n = nc;
    memcpy(rs->c, c, sizeof *c * (size_t)nc);
    FILE *f = csv_open("young-white.csv", SWEEP_HEADER);
    for (int i = 0; i < nc; i++) {
        if (c[i].failed) continue;
        csv_row(f, &s, &c[i]);
        csv_row(all, &s, &c[i]);
        if (c[i].levels == 7 && c[i].method == BM_ALF_TABLE && c[i].tol == 1e-3)
            young_white_ms7 = median(c[i].t, c[i].nt), young_white_err7 = c[i].err,
            young_white_build7 = median(c[i].bt, c[i].nt);
    }
    fclose(f);
    free(I), free(rgb), free(ref);
    scene_free(&s);
}

/* ------------------------------------------------------------------ ratios */

typedef struct frontier { int n; double t[MAXCFG], e[MAXCFG]; } frontier;

static int in_method(const cfg *c, const char *m)
{
    if (!strcmp(m, "alf-table")) return c->method == BM_ALF_TABLE && !c->variant && !c->samples;
    if (!strcmp(m, "opd-table")) return c->method == BM_OPD && c->variant == ALF_METHOD_TABLE;
    return !strcmp(bm_name[c->method], m);
}

/* The fastest time for each error: points sorted by time, each kept if it
 * is more accurate than every faster one. */
static void frontier_of(const result_set *rs, const char *m, frontier *fr)
{
    int idx[MAXCFG], n = 0;
    for (int i = 0; i < rs->n; i++) {
        const cfg *c = &rs->c[i];
        if (c->failed || !in_method(c, m) || !(c->err >= 0)) continue;
        idx[n++] = i;
    }
    for (int i = 1; i < n; i++)
        for (int j = i; j > 0 && median(rs->c[idx[j]].t, rs->c[idx[j]].nt) < median(rs->c[idx[j - 1]].t, rs->c[idx[j - 1]].nt); j--) {
            int t = idx[j];
            idx[j] = idx[j - 1], idx[j - 1] = t;
        }
    fr->n = 0;
    double best = INFINITY;
    for (int i = 0; i < n; i++) {
        const cfg *c = &rs->c[idx[i]];
        double e = fmax(c->err, 1e-16);
        if (e < best) {
            fr->t[fr->n] = median(c->t, c->nt), fr->e[fr->n] = e;
            fr->n++;
            best = e;
        }
    }
}

/* Time to reach error e, log-log between frontier points. *bound = 1 when
 * even the fastest configuration is more accurate than e (then the time is
 * an upper bound). NaN when e is never reached. */
static double time_at(const frontier *fr, double e, int *bound)
{
    *bound = 0;
    if (fr->n == 0 || e < fr->e[fr->n - 1] * (1 - 1e-12)) return NAN;
    if (e >= fr->e[0]) {
        *bound = 1;
        return fr->t[0];
    }
    for (int i = 0; i + 1 < fr->n; i++)
        if (fr->e[i] >= e && e >= fr->e[i + 1]) {
            double a = log(fr->e[i]), b = log(fr->e[i + 1]), u = (log(e) - a) / (b - a);
            return exp(log(fr->t[i]) + u * (log(fr->t[i + 1]) - log(fr->t[i])));
        }
    return fr->t[fr->n - 1];
}

static double t1_ratio = NAN, t1_err = NAN;
static char t1_note[160] = "young not run";

static void ratios(void)
{
    FILE *f = csv_open("ratios.csv", "scene,table_method,other,error_level,level_kind,ms_table,ms_other,ratio,note");
    printf("\nSpeed ratios at equal error (time of the other method / time of alf-table, interpolated\n"
           "log-log on each method's fastest-for-its-error curve; '<=' or '>=' where one side's\n"
           "cheapest configuration was already more accurate than the level, so its time is a bound)\n\n");
    printf("| scene | against | error (of peak) | alf-table ms | other ms | ratio |\n|---|---|---|---|---|---|\n");
    static const char *others[] = {"alf-brute", "alf-separable", "alf-progressive", "opd", "angular-spectrum"};
    for (int r = 0; r < nresults; r++) {
        const result_set *rs = &results[r];
        frontier ft;
        frontier_of(rs, "alf-table", &ft);
        if (!ft.n) continue;
        double best_peer_t = NAN, best_peer_e = NAN;
        const char *best_peer = NULL;
        for (int o = 0; o < 5; o++) {
            frontier fo;
            frontier_of(rs, others[o], &fo);
            if (!fo.n) continue;
            double tight = fmax(ft.e[ft.n - 1], fo.e[fo.n - 1]);
            double lv[4] = {tight, 1e-2, 1e-3, 1e-4};
            for (int l = 0; l < 4; l++) {
                if (l > 0 && (lv[l] < tight * (1 + 1e-9) || lv[l] > fmax(ft.e[0], fo.e[0]))) continue;
                int bt, bo;
                double tt = time_at(&ft, lv[l], &bt), to = time_at(&fo, lv[l], &bo);
                if (isnan(tt) || isnan(to)) continue;
                double ratio = to / tt;
                const char *rel = bt && !bo ? ">=" : bo && !bt ? "<=" : bt && bo ? "~" : "";
                char note[160];
                snprintf(note, sizeof note, "%s%s", bt ? "alf-table time is an upper bound; " : "",
                         bo ? "other time is an upper bound" : "");
                fprintf(f, "%s,alf-table,%s,%.3g,%s,%.6g,%.6g,%.6g,%s%s\n", rs->scene, others[o], lv[l],
                        l ? "fixed" : "tightest common", tt, to, ratio, rel[0] ? rel : "", note);
                printf("| %s | %s | %.2g%s | %.4g | %.4g | %s%.3g |\n", rs->scene, others[o], lv[l], l ? "" : " (tightest common)",
                       tt, to, rel, ratio);
                if (l == 0 && !strcmp(rs->scene, "young") && !strcmp(others[o], "alf-brute")) {
                    t1_ratio = ratio, t1_err = lv[l];
                    snprintf(t1_note, sizeof t1_note, "at %.2g of peak: alf-table %.4g ms; alf-brute %.4g ms%s", lv[l], tt, to,
                             bo ? " (brute's cheapest point, an upper bound)" : "");
                }
            }
        }
        /* the best peer: the fastest of OPD and ASM at the tightest error
         * that alf-table and at least one of them reach, and at 1e-3 */
        frontier fp[2];
        frontier_of(rs, "opd", &fp[0]);
        frontier_of(rs, "angular-spectrum", &fp[1]);
        double pmin = INFINITY;
        for (int k = 0; k < 2; k++)
            if (fp[k].n) pmin = fmin(pmin, fp[k].e[fp[k].n - 1]);
        double lv2[2] = {fmax(ft.e[ft.n - 1], pmin), 1e-3};
        for (int l = 0; l < 2 && isfinite(pmin); l++) {
            int bt, bo, bb = 0;
            double tt = time_at(&ft, lv2[l], &bt), best = NAN;
            for (int k = 0; k < 2; k++) {
                double to = fp[k].n ? time_at(&fp[k], lv2[l], &bo) : NAN;
                if (!isnan(to) && (isnan(best) || to < best)) best = to, best_peer = k ? "angular-spectrum" : "opd", bb = bo;
            }
            if (isnan(tt) || isnan(best)) continue;
            if (l == 1 && lv2[1] < lv2[0]) continue;
            best_peer_t = best / tt, best_peer_e = lv2[l];
            const char *rel = bt && !bb ? ">=" : bb && !bt ? "<=" : bt && bb ? "~" : "";
            printf("| %s | best peer (%s) | %.2g%s | %.4g | %.4g | %s%.3g |\n", rs->scene, best_peer, best_peer_e,
                   l ? "" : " (tightest a peer reaches)", tt, best, rel, best_peer_t);
            fprintf(f, "%s,alf-table,best-peer:%s,%.3g,%s,%.6g,%.6g,%.6g,%s\n", rs->scene, best_peer, best_peer_e,
                    l ? "fixed" : "tightest a peer reaches", tt, best, best_peer_t, rel);
        }
    }
    fclose(f);
}

/* ---------------------------------------------------------------- targets */

static FILE *tf;

static void target(const char *name, const char *scene, double measured, double bound, const char *unit, int higher_is_better,
                   const char *note)
{
    int pass = higher_is_better ? measured >= bound : measured <= bound;
    char by[96] = "";
    if (!isnan(measured) && !pass)
        snprintf(by, sizeof by, "missed by %.3gx", higher_is_better ? bound / measured : measured / bound);
    const char *st = isnan(measured) ? "N/A" : pass ? "PASS" : "MISS";
    printf("| %s | %.4g %s | %s %.4g %s | %s%s%s | %s |\n", name, measured, unit, higher_is_better ? ">=" : "<=", bound, unit,
           st, by[0] ? ", " : "", by, note);
    char n2[400], n1[160];
    snprintf(n2, sizeof n2, "%s%s%s", by, by[0] ? "; " : "", note);
    snprintf(n1, sizeof n1, "%s", name);
    clean(n2);
    clean(n1);
    /* margin: how far inside its bound a target is (> 1 passes), for the chart */
    double margin = higher_is_better ? measured / bound : bound / measured;
    fprintf(tf, "%s,%s,%.6g,%.6g,%s,%s,%.6g,%s\n", n1, scene, measured, bound, unit, st, margin, n2);
}

/* Median whole-frame time of eng_frame_render (after one warm-up frame);
 * also the medians of its G-buffer and shading parts. */
/* Median time of eng_frame_render over reps frames rendered into one frame
 * after a first (cold) one, as an application renders: the frame keeps what
 * it planned. dt advances the scene's time per frame (animation). *cold gets
 * the first frame's time and *planned the gathers planned after it. */
static double frame_ms(eng_scene *es, int reps, double dt, double *gbuf, double *shade, double *cold, int *planned,
                       char *summary, size_t sl)
{
    eng_frame *f;
    eng_error ee;
    double tt[MAXREP], tg[MAXREP], ts[MAXREP];
    if (eng_frame_create(es->render.w, es->render.h, es->spectrum.n, &f, &ee)) return NAN;
    double t0 = es->time;
    int n = 0;
    if (planned) *planned = 0;
    for (int r = -1; r < reps && n < MAXREP; r++) {
        es->time = t0 + (r + 1) * dt;
        if (eng_frame_render(es, f, &ee)) {
            fprintf(stderr, "alf-bench: %s\n", ee.msg);
            break;
        }
        if (r < 0) {
            if (cold) *cold = f->ms_total;
            continue;
        }
        if (planned) *planned += f->gathers_planned;
        tt[n] = f->ms_total, tg[n] = f->ms_gbuffer, ts[n] = f->ms_shade;
        n++;
    }
    es->time = t0;
    if (summary) snprintf(summary, sl, "%s", f->summary);
    eng_frame_destroy(f);
    if (gbuf) *gbuf = median(tg, n);
    if (shade) *shade = median(ts, n);
    return median(tt, n);
}

/* Per-pixel cost of the plain diffuse shading (ambient and point lights,
 * as eng_frame.c shades) against the ALF term of the same pixels (to the
 * occluder frame, beam test, gather, cos), on one G-buffer. */
static void shading_cost(const char *name, int w, double *diffuse_ns, double *alf_ns, double *alf_build_ms, long *nvis,
                         long *nlit)
{
    eng_scene es;
    eng_error ee;
    *diffuse_ns = *alf_ns = *alf_build_ms = NAN;
    if (eng_scene_builtin(name, NULL, &es, &ee)) return;
    eng_gbuffer *gb = scene_gbuffer(&es, w, w, es.time);
    if (!gb) return;
    beam b;
    beam_make(&es, &b);
    long np = (long)w * w, nv = 0, nl = 0;
    long *vis = xcalloc((size_t)np, sizeof *vis), *lit = xcalloc((size_t)np, sizeof *lit);
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (long k = 0; k < np; k++) {
        if (gb->id[k] < 0) continue;
        vis[nv++] = k;
        double p[3];
        beam_local(&b, gb->pos + 3 * k, p);
        if (!beam_in(&b, p)) continue;
        lit[nl++] = k;
        for (int c = 0; c < 3; c++) lo[c] = fmin(lo[c], p[c]), hi[c] = fmax(hi[c], p[c]);
    }
    float *out = xcalloc(3 * (size_t)np, sizeof *out);
    double td[MAXREP], ta[MAXREP], tb[MAXREP];
    int reps = opt.reps;
    for (int r = 0; r < reps; r++) {
        double t0 = now();
#pragma omp parallel for schedule(static)
        for (long m = 0; m < nv; m++) {
            long k = vis[m];
            const double *p = gb->pos + 3 * k;
            double nrm[3] = {gb->normal[3 * k], gb->normal[3 * k + 1], gb->normal[3 * k + 2]};
            double e[3] = {es.ambient[0], es.ambient[1], es.ambient[2]};
            for (int L = 0; L < es.nlights; L++) {
                double d[3] = {es.lights[L].pos[0] - p[0], es.lights[L].pos[1] - p[1], es.lights[L].pos[2] - p[2]};
                double r2 = dot3(d, d), c = dot3(d, nrm) / sqrt(r2);
                if (c > 0)
                    for (int q = 0; q < 3; q++) e[q] += es.lights[L].power[q] * c / r2;
            }
            for (int q = 0; q < 3; q++) out[3 * k + q] = (float)(gb->albedo[3 * k + q] / M_PI * e[q]);
        }
        double t1 = now();
        alf_gather_desc d = {.occ = es.occluder, .src = es.source, .lambda = es.spectrum.lambda[0],
                             .method = es.render.method, .tol = es.render.tol};
        memcpy(d.receivers.lo, lo, sizeof lo);
        memcpy(d.receivers.hi, hi, sizeof hi);
        alf_gather *g;
        alf_error ae;
        if (alf_gather_create(&d, &g, &ae)) {
            fprintf(stderr, "alf-bench: %s: %s\n", name, ae.msg);
            break;
        }
        double t2 = now();
#pragma omp parallel for schedule(static)
        for (long m = 0; m < nl; m++) {
            long k = lit[m];
            const double *p = gb->pos + 3 * k;
            double loc[3], nrm[3] = {gb->normal[3 * k], gb->normal[3 * k + 1], gb->normal[3 * k + 2]};
            beam_local(&b, p, loc);
            if (!beam_in(&b, loc)) continue;
            double I = alf_gather_irradiance_local(g, loc[0], loc[1], loc[2]);
            double d3[3] = {es.occluder.origin[0] - p[0], es.occluder.origin[1] - p[1], es.occluder.origin[2] - p[2]};
            double c = dot3(d3, nrm) / sqrt(dot3(d3, d3));
            if (c > 0)
                for (int q = 0; q < 3; q++) out[3 * k + q] += (float)(gb->albedo[3 * k + q] / M_PI * es.source_scale * c * I);
        }
        double t3 = now();
        alf_gather_destroy(g);
        td[r] = 1e9 * (t1 - t0) / fmax(1, nv);
        ta[r] = 1e9 * (t3 - t2) / fmax(1, nl);
        tb[r] = 1e3 * (t2 - t1);
    }
    *diffuse_ns = median(td, reps), *alf_ns = median(ta, reps), *alf_build_ms = median(tb, reps);
    *nvis = nv, *nlit = nl;
    free(vis), free(lit), free(out);
    eng_gbuffer_destroy(gb);
}

/* The wavy mesh animated with one table built over the receivers of the
 * whole animation (exact to its tolerance for every receiver in its box):
 * per frame the G-buffer, the beam test and the table look-ups. */
static double wavy_cached_ms(int w, double *err_out, double *gbuf_ms, char *why, size_t wl)
{
    *gbuf_ms = NAN;
    *err_out = NAN;
    eng_scene es;
    eng_error ee;
    if (eng_scene_builtin("wavy", NULL, &es, &ee)) return NAN;
    beam b;
    beam_make(&es, &b);
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int fr = 0; fr < 16; fr++) { /* the receivers' box over 16 frames of the animation */
        eng_gbuffer *gb = scene_gbuffer(&es, w, w, fr / 30.0);
        if (!gb) return NAN;
        for (long k = 0; k < (long)w * w; k++) {
            if (gb->id[k] < 0) continue;
            double p[3];
            beam_local(&b, gb->pos + 3 * k, p);
            if (!beam_in(&b, p)) continue;
            for (int c = 0; c < 3; c++) lo[c] = fmin(lo[c], p[c]), hi[c] = fmax(hi[c], p[c]);
        }
        eng_gbuffer_destroy(gb);
    }
    /* the surface's full vertical excursion: the sum of the wave amplitudes */
    double amp = 0;
    for (int i = 0; i < es.meshes[0].wavy.nwaves; i++) amp += fabs(es.meshes[0].wavy.waves[i].amp);
    if (es.meshes[0].wavy.nwaves == 0) amp = 0.01;
    lo[2] -= amp, hi[2] += amp;
    alf_gather_desc d = {.occ = es.occluder, .src = es.source, .lambda = es.spectrum.lambda[0], .method = ALF_METHOD_TABLE,
                         .tol = es.render.tol};
    memcpy(d.receivers.lo, lo, sizeof lo);
    memcpy(d.receivers.hi, hi, sizeof hi);
    alf_gather *g;
    alf_error ae;
    double tb0 = now();
    if (alf_gather_create(&d, &g, &ae)) return NAN;
    double tbuild = 1e3 * (now() - tb0);
    bench_scene s;
    memset(&s, 0, sizeof s);
    scene_optics(&es, &s, es.spectrum.lambda[0]);
    float *irr = xcalloc((size_t)w * w, sizeof *irr);
    double t[MAXREP], tg[MAXREP], err = 0;
    int reps = opt.reps;
    for (int r = 0; r < reps; r++) {
        double tm = (20 + r) / 30.0, t0 = now();
        eng_gbuffer *gb = scene_gbuffer(&es, w, w, tm);
        if (!gb) break;
        tg[r] = 1e3 * (now() - t0);
#pragma omp parallel for schedule(dynamic, 1024)
        for (long k = 0; k < (long)w * w; k++) {
            irr[k] = 0;
            if (gb->id[k] < 0) continue;
            double p[3];
            beam_local(&b, gb->pos + 3 * k, p);
            if (beam_in(&b, p)) irr[k] = (float)alf_gather_irradiance_local(g, p[0], p[1], p[2]);
        }
        t[r] = 1e3 * (now() - t0);
        if (r == 0) { /* the error of this frame against the Fresnel reference */
            double peak = 0, e = 0;
            for (long k = 0; k < (long)w * w; k += 7) {
                if (gb->id[k] < 0) continue;
                double p[3];
                beam_local(&b, gb->pos + 3 * k, p);
                if (!beam_in(&b, p)) continue;
                double ref = ref_axis(&s, 0, p[0], p[2]) * ref_axis(&s, 1, p[1], p[2]);
                peak = fmax(peak, ref);
                e = fmax(e, fabs(irr[k] - ref));
            }
            err = e / peak;
        }
        eng_gbuffer_destroy(gb);
    }
    snprintf(why, wl, "table built once over 16 frames' receivers in %.0f ms; %s", tbuild, alf_gather_get_plan(g)->reason);
    alf_gather_destroy(g);
    free(irr);
    *err_out = err;
    *gbuf_ms = median(tg, reps);
    return median(t, reps);
}

static void targets(void)
{
    tf = csv_open("targets.csv", "target,scene,measured,bound,unit,status,margin,note");
    printf("\nTargets (issue 5) on this machine; benchmarks, not tests\n\n");
    printf("| target | measured | bound | status | note |\n|---|---|---|---|---|\n");
    eng_scene es;
    eng_error ee;
    char sum[512], note[1200];
    double g, sh;

    target("young 512x512: alf-table vs alf-brute at equal error", "young", t1_ratio, 1000, "x", 1, t1_note);

    eng_scene_overrides ov;
    eng_scene_overrides_init(&ov);
    ov.white = 1;
    double cold;
    int planned;
    ov.wavelengths = 7; /* the target's count; the planner's own choice is measured below */
    if (!eng_scene_builtin("young", &ov, &es, &ee)) {
        double ms = frame_ms(&es, opt.reps, 0, &g, &sh, &cold, &planned, sum, sizeof sum);
        snprintf(note, sizeof note, "eng_frame_render, frames after the first (G-buffer %.1f ms; shading %.1f ms; %d gathers "
                 "planned in %d frames; the first frame, planning 7 tables, %.0f ms); %s", g, sh, planned, opt.reps, cold, sum);
        target("young 512x512 white 7 wavelengths per frame (renderer)", "young", ms, 50, "ms", 0, note);
    }
    snprintf(note, sizeof note, "receiver evaluation only: 7 tables (tol 1e-3) built in %.1f ms; 262144 x 7 look-ups and the "
             "colour sum in the rest; colour error %.2g of peak against 61 wavelengths (the 7-wavelength quadrature; "
             "the tables add < 1e-3)", young_white_build7, young_white_err7);
    target("young 512x512 white 7 wavelengths per frame (receivers)", "young-white", young_white_ms7, 50, "ms", 0, note);
    ov.wavelengths = 0;
    alf_spectrum_choice wc;
    if (!eng_scene_builtin("young", &ov, &es, &ee) && !eng_scene_plan_wavelengths(&es, 0, &wc, &ee)) {
        double ms = frame_ms(&es, opt.reps, 0, &g, &sh, &cold, &planned, sum, sizeof sum);
        snprintf(note, sizeof note, "the planner's count: %s; 7 against 31 wavelengths Delta E %.3g; frames after the first "
                 "(G-buffer %.1f ms; shading %.1f ms; first frame %.0f ms)", wc.reason, wc.delta_e_7, g, sh, cold);
        char name[96];
        snprintf(name, sizeof name, "young 512x512 white with the planner's %d wavelengths per frame (renderer)", wc.n);
        target(name, "young", ms, 50, "ms", 0, note);
    }

    if (!eng_scene_builtin("wavy", NULL, &es, &ee)) {
        int reps = opt.reps < 30 ? 30 : opt.reps;
        double ms = frame_ms(&es, reps, 1.0 / 30, &g, &sh, &cold, &planned, sum, sizeof sum);
        snprintf(note, sizeof note, "eng_frame_render at t = k/30 s into one frame (G-buffer %.1f ms, the bound; shading %.1f "
                 "ms; %d gathers planned in %d frames after the first, which planned the table in %.0f ms); %s", g, sh,
                 planned, reps, cold, sum);
        target("wavy 512x512 animated (renderer)", "wavy", 1e3 / ms, 30, "fps", 1, note);
        double sh_alf = sh, ms_alf = ms;
        es.has_occluder = 0;
        double ms0 = frame_ms(&es, reps, 1.0 / 30, &g, &sh, &cold, NULL, sum, sizeof sum);
        snprintf(note, sizeof note, "eng_frame_render shading pass with the occluder %.1f ms vs without %.1f ms (whole frames "
                 "%.1f / %.1f ms)", sh_alf, sh, ms_alf, ms0);
        target("wavy 512x512 animated: shading with ALF / plain diffuse (frame)", "wavy", sh_alf / sh, 3, "x", 0, note);
    }
    {
        double err = NAN, gms = NAN;
        char why[1200] = "";
        double ms = wavy_cached_ms(512, &err, &gms, why, sizeof why);
        snprintf(note, sizeof note, "own loop, per frame %.1f ms: rasterising the G-buffer %.1f ms, beam test and table look-ups "
                 "the rest; error %.2g of peak vs Fresnel; %.400s", ms, gms, err, why);
        target("wavy 512x512 animated (own loop, one table over 16 frames)", "wavy", 1e3 / ms, 30, "fps", 1, note);
    }

    if (!eng_scene_builtin("box", NULL, &es, &ee)) {
        es.render.w = es.render.h = 1024;
        double ms = frame_ms(&es, opt.reps, 0, &g, &sh, &cold, &planned, sum, sizeof sum);
        snprintf(note, sizeof note, "eng_frame_render, frames after the first (G-buffer %.1f ms; shading %.1f ms; first frame "
                 "%.0f ms); %s", g, sh, cold, sum);
        target("box 1024x1024 per frame", "box", ms, 1000, "ms", 0, note);
        double sh_alf = sh, cold_alf = cold;
        es.has_occluder = 0;
        double ms0 = frame_ms(&es, opt.reps, 0, &g, &sh, &cold, NULL, sum, sizeof sum);
        snprintf(note, sizeof note, "eng_frame_render shading pass with the occluder %.1f ms vs without %.1f ms (whole frames %.1f / "
                 "%.1f ms; the first frame with the occluder, planning and the shadow map, %.0f ms)", sh_alf, sh, ms, ms0,
                 cold_alf);
        target("box 1024x1024: shading with ALF / plain diffuse (frame)", "box", sh_alf / sh, 3, "x", 0, note);
    }
    static const char *sc[2] = {"box", "wavy"};
    static const int res[2] = {1024, 512};
    for (int i = 0; i < 2; i++) {
        double dn, an, bm;
        long nv = 0, nl = 0;
        shading_cost(sc[i], res[i], &dn, &an, &bm, &nv, &nl);
        double amort = an + 1e6 * bm / fmax(1, nl);
        snprintf(note, sizeof note, "own loop on one %dx%d G-buffer: diffuse %.3g ns per visible pixel (%ld); ALF %.3g ns per lit pixel "
                 "(%ld) excluding planning and tables (%.3g ms; %.3g ns per lit pixel with them)",
                 res[i], res[i], dn, nv, an, nl, bm, amort);
        char name[96];
        snprintf(name, sizeof name, "%s %dx%d: ALF / diffuse shading cost per pixel", sc[i], res[i], res[i]);
        target(name, sc[i], an / dn, 3, "x", 0, note);
    }
    fclose(tf);
}

/* ------------------------------------------------------------------ main */

static void machine(void)
{
    char model[256] = "unknown", line[1024];
    int cpus = 0, avx512 = 0, avx2 = 0;
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (f) {
        while (fgets(line, sizeof line, f)) {
            if (!strncmp(line, "model name", 10) && !cpus++) {
                char *c = strchr(line, ':');
                if (c) snprintf(model, sizeof model, "%s", c + 2);
                model[strcspn(model, "\n")] = 0;
            }
            if (!strncmp(line, "flags", 5)) avx512 |= strstr(line, " avx512f") != NULL, avx2 |= strstr(line, " avx2") != NULL;
        }
        fclose(f);
    }
    double load = NAN;
    f = fopen("/proc/loadavg", "r");
    if (f) {
        if (fscanf(f, "%lf", &load) != 1) load = NAN;
        fclose(f);
    }
    char desc[600];
    snprintf(desc, sizeof desc, "%s, %d logical CPUs%s%s; gcc %s; OpenMP %d threads; load average %.2f at start", model, cpus,
             avx2 ? ", AVX2" : "", avx512 ? ", AVX-512" : "", __VERSION__, omp_get_max_threads(), load);
    printf("machine: %s\n", desc);
    FILE *m = csv_open("machine.txt", desc);
    fclose(m);
}

static int mkdirs(const char *path)
{
    char p[1024];
    snprintf(p, sizeof p, "%s", path);
    for (char *c = p + 1; *c; c++)
        if (*c == '/') {
            *c = 0;
            if (mkdir(p, 0777) && errno != EEXIST) return -1;
            *c = '/';
        }
    return mkdir(p, 0777) && errno != EEXIST ? -1 : 0;
}

static void usage(FILE *f)
{
    fputs("usage: alf-bench [--quick] [--out DIR] [--reps N] [--only LIST]\n"
          "\n"
          "Speed against accuracy of the ALF gather (brute, separable, tabulated,\n"
          "progressive) and the peer methods (OPD phasor sums, band-limited angular\n"
          "spectrum) on the paper's scenes, the stability sweeps (Fresnel number,\n"
          "receiver angle), the ratios at equal error and issue 5's targets.\n"
          "\n"
          "  --quick       small sweep, a few seconds (what tests/test_bench.c runs)\n"
          "  --out DIR     where the CSVs go (default build/bench)\n"
          "  --reps N      repeats per configuration, median reported (default 5, quick 2)\n"
          "  --only LIST   comma-separated parts: young, aperture-near, aperture-far, box,\n"
          "                wavy, lens, young-white, fresnel, angle, targets\n"
          "  --help        this text\n"
          "\n"
          "CSVs: SCENE.csv and all.csv (scene,method,variant,parameter,median_ms,error,...),\n"
          "stability_fresnel.csv, stability_angle.csv, ratios.csv, targets.csv; progress on\n"
          "stderr, the ratio and target tables on stdout. Exit status 0, or 2 on bad flags.\n",
          f);
}

#define N(a) (int)(sizeof(a) / sizeof *(a))

int main(int argc, char **argv)
{
    int reps_set = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(argv[i], "--quick")) {
            opt.quick = 1;
        } else if (!strcmp(argv[i], "--out") && i + 1 < argc) {
            opt.out = argv[++i];
        } else if (!strcmp(argv[i], "--only") && i + 1 < argc) {
            snprintf(opt.only, sizeof opt.only, "%s", argv[++i]);
        } else if (!strcmp(argv[i], "--reps") && i + 1 < argc) {
            char *end;
            long v = strtol(argv[++i], &end, 10);
            if (*end || v < 1 || v > MAXREP) {
                fprintf(stderr, "alf-bench: --reps needs 1..%d, got '%s'\n", MAXREP, argv[i]);
                return 2;
            }
            opt.reps = (int)v, reps_set = 1;
        } else {
            fprintf(stderr, "alf-bench: unknown or incomplete option '%s'\n", argv[i]);
            usage(stderr);
            return 2;
        }
    }
    if (opt.quick && !reps_set) opt.reps = 2;
    if (mkdirs(opt.out)) {
        fprintf(stderr, "alf-bench: cannot create %s: %s\n", opt.out, strerror(errno));
        return 1;
    }
    double t0 = now();
    machine();
    FILE *all = csv_open("all.csv", SWEEP_HEADER);
    int W = opt.quick ? 128 : 512;
    bench_scene s;

    /* Young's: 250,000 occluder samples (500 per axis) is the paper's gather */
    static const int y_brute[] = {25, 50, 100, 200, 500}, y_sep[] = {12, 25, 50, 100, 200, 400, 800};
    static const int y_obrute[] = {25, 50, 100, 200};
    static const qe y_q[] = {{1, 1}, {3, 1}, {9, 1}, {27, 1}, {81, 1}, {243, 1}, {729, 1}, {2187, 1}};
    static const double tols[] = {1e-1, 3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6};
    static const int q_brute[] = {25, 50}, q_sep[] = {25, 50, 100, 200}, q_obrute[] = {25};
    static const qe q_q[] = {{3, 1}, {27, 1}, {81, 1}}, qa_q[] = {{1, 1}, {3, 2}}, qa_q2[] = {{1, 1}};
    static const double q_tols[] = {1e-2, 1e-3, 1e-4};
    static const int a_brute[] = {25, 50, 100, 200, 400}, a_sep[] = {25, 50, 100, 200, 400};
    static const int a_obrute[] = {25, 50, 100, 200};
    static const qe a_q[] = {{1, 1}, {3, 1}, {9, 1}, {27, 1}, {1, 2}, {3, 2}, {9, 2}, {27, 2}, {3, 4}, {9, 4}, {27, 4}};
    static const qe a_q2[] = {{1, 1}, {2, 1}, {1, 2}};
    static const int b_brute[] = {25, 50, 100, 200, 400}, b_sep[] = {25, 50, 100, 200, 400, 800};
    static const int b_obrute[] = {25, 50, 100, 200};
    static const qe l_q[] = {{-16, 1}, {-8, 1}, {-4, 1}, {-2, 1}, {1, 1}, {2, 1}};
    result_set *young_mono = NULL;

    if (wanted("young") || wanted("young-white") || wanted("targets")) {
        if (!scene_planar(&s, "young", "young", NULL, W, 0)) {
            scene_subsets(&s, 512, opt.quick ? 16 : 128);
            scene_reference(&s);
            sweep_spec sp = opt.quick ? (sweep_spec){q_brute, q_sep, q_obrute, N(q_brute), N(q_sep), N(q_obrute), q_tols, N(q_tols),
                                                     q_q, NULL, N(q_q), 0, 108, 3}
                                      : (sweep_spec){y_brute, y_sep, y_obrute, N(y_brute), N(y_sep), N(y_obrute), tols, N(tols),
                                                     y_q, NULL, N(y_q), 0, 216, 4};
            sweep_scene(&s, &sp, all);
            young_mono = &results[nresults - 1];
            scene_free(&s);
        }
    }
    const char *ap[2] = {"aperture-near", "aperture-far"};
    const double apd[2] = {10, 3000};
    for (int k = 0; k < 2; k++) {
        if (!wanted(ap[k]) || (opt.quick && k)) continue;
        eng_scene_overrides ov;
        eng_scene_overrides_init(&ov);
        ov.distance_mm = apd[k];
        if (scene_planar(&s, ap[k], "aperture", &ov, W, 0)) continue;
        scene_subsets(&s, 512, opt.quick ? 8 : (k ? 128 : 64));
        scene_reference(&s);
        sweep_spec sp = opt.quick ? (sweep_spec){q_brute, q_sep, q_obrute, N(q_brute), N(q_sep), N(q_obrute), q_tols, N(q_tols), qa_q,
                                                 qa_q2, N(qa_q), N(qa_q2), 108, 3}
                                  : (sweep_spec){a_brute, a_sep, a_obrute, N(a_brute), N(a_sep), N(a_obrute), tols, N(tols), a_q, a_q2,
                                                 N(a_q), N(a_q2), 216, 4};
        sweep_scene(&s, &sp, all);
        scene_free(&s);
    }
    if (!opt.quick) {
        const char *sn[3] = {"box", "wavy", "lens"};
        for (int k = 0; k < 3; k++) {
            if (!wanted(sn[k])) continue;
            int ok;
            if (k < 2) {
                ok = !scene_surface(&s, sn[k], sn[k], k == 0 ? 1024 : 512);
            } else {
                eng_scene_overrides ov;
                eng_scene_overrides_init(&ov);
                ov.wavelength_nm = 550;
                ov.have_light = 1; /* monochrome */
                ok = !scene_planar(&s, "lens", "lens", &ov, 512, 550e-9);
            }
            if (!ok) continue;
            scene_subsets(&s, 512, k == 2 ? 0 : 128);
            scene_reference(&s);
            sweep_spec sp = {b_brute, b_sep, b_obrute, N(b_brute), N(b_sep), N(b_obrute), tols, N(tols), l_q, NULL,
                             k == 2 ? N(l_q) : 0, 0, 216, 4};
            sweep_scene(&s, &sp, all);
            scene_free(&s);
        }
    }
    fclose(all);
    if (young_mono && (wanted("young-white") || wanted("targets"))) {
        FILE *a2 = fopen("/dev/null", "w");
        char path[1024];
        snprintf(path, sizeof path, "%s/all.csv", opt.out);
        FILE *app = fopen(path, "a");
        young_white(app ? app : a2, young_mono);
        if (app) fclose(app);
        fclose(a2);
    }
    if (wanted("fresnel")) stability_fresnel();
    if (wanted("angle")) stability_angle();
    ratios();
    if (!opt.quick && wanted("targets")) targets();
    else printf("\n(targets: not measured with --quick or without 'targets' in --only)\n");
    FILE *la = fopen("/proc/loadavg", "r");
    char lbuf[128] = "?";
    if (la) {
        if (!fgets(lbuf, sizeof lbuf, la)) snprintf(lbuf, sizeof lbuf, "?");
        fclose(la);
    }
    lbuf[strcspn(lbuf, "\n")] = 0;
    printf("\nload average at the end: %s (other processes on this machine share its 2 cores)\n", lbuf);
    say("alf-bench: done in %.1f s; CSVs in %s\n", now() - t0, opt.out);
    return 0;
}
