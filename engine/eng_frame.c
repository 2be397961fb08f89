/* eng_frame.c - one frame: meshes, G-buffer, shadow map, the ALF shading
 * pass over tiles, resolve to an image (architecture.md steps 1-6, 8, 9). */
#include "eng_scene.h"
#include "eng_internal.h"
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif


static eng_result make_mesh(const eng_mesh_spec *m, double t, int id, eng_mesh **out, eng_error *err)
{
    eng_result r;
    switch (m->kind) {
    case ENG_MESH_PLANE: r = eng_mesh_plane_create(&m->plane, out, err); break;
    case ENG_MESH_BOX:
    case ENG_MESH_ROOM: {
        eng_box_desc b = m->box;
        b.inward = m->kind == ENG_MESH_ROOM;
        r = eng_mesh_box_create(&b, out, err);
        break;
    }
    case ENG_MESH_WAVY: r = eng_mesh_wavy_create(&m->wavy, t, out, err); break;
    case ENG_MESH_OBJ: {
        r = eng_mesh_load_obj(m->obj_path, out, err);
        if (r) break;
        double sc = m->obj_scale > 0 ? m->obj_scale : 1.0;
        for (int i = 0; i < (*out)->nv; i++)
            for (int k = 0; k < 3; k++) (*out)->pos[3 * i + k] = (*out)->pos[3 * i + k] * sc + m->obj_offset[k];
        break;
    }
    default: return eng_fail(err, ENG_ERR_PARAM, "mesh kind %d is unknown", (int)m->kind);
    }
    if (r) return r;
    for (int c = 0; c < 3; c++) (*out)->albedo[c] = m->albedo[c];
    (*out)->id = id;
    return ENG_OK;
}

/* What the shading pass needs of the occluder: one gather per wavelength,
 * and the beam outside which its light is negligible. */
typedef struct optics {
    int nl;
    int borrowed;                          /* the gathers and shadow map belong to a frame's cache */
    unsigned char *mask;                   /* per pixel: lit, as the receivers were found (this frame's) */
    int mask_kept;                         /* mask belongs to the frame's cache (reused, not freed) */
    alf_gather *g[ALF_MAX_WAVELENGTHS];
    double th0[2], cen[2], half[2], spread[2], zs; /* beam: centre slope, centre and half width at the occluder, spread */
    double org[3], u[3], v[3], n[3];       /* the occluder's frame */
    alf_box box;                           /* the receivers the gathers were planned for */
    int planar;
    eng_shadow *shadow;
} optics;

static void optics_free(optics *o)
{
    if (!o->mask_kept) free(o->mask);
    o->mask = NULL;
    if (o->borrowed) return;
    for (int l = 0; l < o->nl; l++) alf_gather_destroy(o->g[l]);
    eng_shadow_destroy(o->shadow);
}

/* ------------------------------------------------------------ frame cache
 * A frame keeps the gathers (and the shadow map) its last render made, keyed
 * by everything their making read: the whole alf_gather_desc, byte for byte,
 * and for the shadow map its camera and the casters. A render that asks for
 * an identical desc gets the same object, so output is byte-identical to a
 * fresh frame's: the cache only memoises a deterministic function. Entries
 * not asked for by a render are freed at its end. */
#define CACHE_MAX (2 * ALF_MAX_WAVELENGTHS)

typedef struct cache_entry {
    alf_gather_desc d;
    alf_gather *g;
    int used;
} cache_entry;

struct eng_frame_cache {
    int n;
    cache_entry e[CACHE_MAX];
    eng_shadow *shadow;                    /* with the key it was rendered for */
    eng_shadow_desc sd;
    int nm;
    eng_mesh_spec meshes[ENG_SCENE_MAX_MESHES];
    double time;
    int reused, planned;                   /* this render's gathers */
    unsigned char *mask;                   /* the lit mask's buffer, mask_n pixels, kept to spare page faults */
    size_t mask_n;
};

static void cache_begin(struct eng_frame_cache *c)
{
    for (int i = 0; i < c->n; i++) c->e[i].used = 0;
    c->reused = c->planned = 0;
}

static void cache_end(struct eng_frame_cache *c)
{
    int k = 0;
    for (int i = 0; i < c->n; i++)
        if (c->e[i].used) c->e[k++] = c->e[i];
        else alf_gather_destroy(c->e[i].g);
    c->n = k;
}

static void cache_clear(struct eng_frame_cache *c)
{
    cache_begin(c);
    cache_end(c);
    eng_shadow_destroy(c->shadow);
    c->shadow = NULL;
    free(c->mask);
    c->mask = NULL;
    c->mask_n = 0;
}

/* A gather for desc d (zeroed before it was filled, so memcmp sees fields):
 * the cached one if any, else a new one the cache owns (c NULL: the caller). */
static alf_result cached_gather(struct eng_frame_cache *c, const alf_gather_desc *d, alf_gather **g, alf_error *err)
{
    if (!c) return alf_gather_create(d, g, err);
    for (int i = 0; i < c->n; i++)
        if (!memcmp(&c->e[i].d, d, sizeof *d)) {
            c->e[i].used = 1;
            c->reused++;
            *g = c->e[i].g;
            return ALF_OK;
        }
    if (c->n == CACHE_MAX) {
        /* a render asks for at most one gather per wavelength, half the
         * room: an entry the last render made and this one has not used is
         * there to give up */
        int i = 0;
        while (c->e[i].used) i++;
        alf_gather_destroy(c->e[i].g);
        c->e[i] = c->e[--c->n];
    }
    alf_result r = alf_gather_create(d, g, err);
    if (r) return r;
    c->e[c->n++] = (cache_entry){*d, *g, 1};
    c->planned++;
    return ALF_OK;
}

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* The geometric beam through the occluder along the source's rays, widened by
 * diffraction to the tenth side lobe of its narrowest opening, 10 lambda / a:
 * beyond that the sinc^2 envelope is below 1e-3 of the peak. */
static eng_result beam(const eng_scene *s, optics *o, eng_error *err)
{
    alf_error fe;
    if (alf_occluder_frame(&s->occluder, o->u, o->v, o->n, &fe)) return eng_fail(err, ENG_ERR_PARAM, "%s", fe.msg);
    memcpy(o->org, s->occluder.origin, sizeof o->org);
    const double *u = o->u, *v = o->v, *n = o->n;
    double lmax = 0;
    for (int l = 0; l < s->spectrum.n; l++) lmax = fmax(lmax, s->spectrum.lambda[l]);
    for (int k = 0; k < 2; k++) {
        alf_transformer *t;
        alf_error ae;
        if (alf_transformer_create(k ? &s->occluder.y : &s->occluder.x, lmax, &t, &ae))
            return eng_fail(err, ENG_ERR_PARAM, "occluder: %s", ae.msg);
        double feat = alf_transformer_feature(t), span = alf_transformer_span(t);
        const alf_interval *iv;
        int niv = alf_transformer_support(t, &iv);
        const alf_point_term *pt;
        int npt = alf_transformer_points(t, &pt);
        double lo = niv ? iv[0].lo : (npt ? pt[0].x : 0), hi = niv ? iv[niv - 1].hi : (npt ? pt[npt - 1].x : 0);
        o->cen[k] = 0.5 * (lo + hi);
        o->half[k] = fmax(0.5 * (hi - lo), 0.5 * span);
        o->spread[k] = feat > 0 ? 10 * lmax / feat : 4.0;
        alf_transformer_destroy(t);
    }
    o->zs = 0;
    if (s->source.kind == ALF_SOURCE_PLANE) {
        double dz = dot3(s->source.dir, n);
        o->th0[0] = dot3(s->source.dir, u) / dz;
        o->th0[1] = dot3(s->source.dir, v) / dz;
    } else {
        double d[3] = {s->source.pos[0] - s->occluder.origin[0], s->source.pos[1] - s->occluder.origin[1],
                       s->source.pos[2] - s->occluder.origin[2]};
        o->zs = -dot3(d, n);
        o->th0[0] = -dot3(d, u) / o->zs;
        o->th0[1] = -dot3(d, v) / o->zs;
    }
    return ENG_OK;
}

static void to_local(const optics *o, const double p[3], double loc[3])
{
    double d[3] = {p[0] - o->org[0], p[1] - o->org[1], p[2] - o->org[2]};
    loc[0] = dot3(d, o->u), loc[1] = dot3(d, o->v), loc[2] = dot3(d, o->n);
}

static int in_beam(const optics *o, const double p[3])
{
    if (!(p[2] > 0)) return 0;
    if (o->planar) return 1;
    for (int k = 0; k < 2; k++) {
        double grow = o->zs > 0 ? 1 + p[2] / o->zs : 1;
        if (fabs(p[k] - o->cen[k] * grow - o->th0[k] * p[2]) > o->half[k] * grow + p[2] * o->spread[k]) return 0;
    }
    return 1;
}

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
    f->cache = calloc(1, sizeof *f->cache);
    eng_result r = eng_image_create(w, h, 3, &f->png, err);
    if (r || !f->irr || !f->rgb || !f->cache) {
        eng_frame_destroy(f);
        return r ? r : eng_fail(err, ENG_ERR_ALLOC, "frame: out of memory for %dx%d x %d", w, h, nl);
    }
    *out = f;
    return ENG_OK;
}

void eng_frame_destroy(eng_frame *f)
{
    if (!f) return;
    if (f->cache) cache_clear(f->cache);
    free(f->cache);
    free(f->irr);
    free(f->rgb);
    eng_image_destroy(f->png);
    free(f);
}

/* Lit by the occluder: inside its beam and not shadowed; loc gets p in the occluder frame. */
static int lit_at(const optics *o, const double p[3], double loc[3])
{
    to_local(o, p, loc);
    return in_beam(o, loc) && (!o->shadow || eng_shadow_visible(o->shadow, p, 2e-5));
}

/* The shadow map for camera sd over the scene's casters: kept while neither
 * changes (time counts only where a mesh is animated). */
static eng_result cached_shadow(struct eng_frame_cache *c, const eng_scene *s, const eng_shadow_desc *sd,
                                const eng_mesh *const *meshes, int nm, optics *o, eng_error *err)
{
    int animated = 0;
    for (int i = 0; i < s->nmeshes; i++) animated |= s->meshes[i].kind == ENG_MESH_WAVY;
    double t = animated ? s->time : 0;
    int same = c->shadow && !memcmp(&c->sd, sd, sizeof *sd) && c->nm == s->nmeshes && c->time == t &&
               !memcmp(c->meshes, s->meshes, sizeof *s->meshes * (size_t)s->nmeshes);
    if (!same) {
        eng_result r;
        if (!c->shadow || memcmp(&c->sd, sd, sizeof *sd)) {
            eng_shadow_destroy(c->shadow);
            c->shadow = NULL;
            if ((r = eng_shadow_create(sd, &c->shadow, err))) return r;
            c->sd = *sd;
        }
        c->nm = -1; /* until rendered */
        if ((r = eng_shadow_render(c->shadow, meshes, nm, err))) return r;
        c->nm = s->nmeshes;
        memcpy(c->meshes, s->meshes, sizeof *s->meshes * (size_t)s->nmeshes);
        c->time = t;
    }
    o->shadow = c->shadow;
    return ENG_OK;
}

/* The beam and the shadow map: what decides which pixels the occluder lights. */
static eng_result optics_beam(const eng_scene *s, const eng_mesh *const *meshes, int nm, struct eng_frame_cache *cache,
                              optics *o, eng_error *err)
{
    memset(o, 0, sizeof *o);
    o->planar = s->planar_screen;
    o->borrowed = cache != NULL;
    eng_result r = beam(s, o, err);
    if (r) return r;
    /* The shadow map first: the receivers are the pixels it lets light reach. */
    if (s->shadows) {
        /* Depth from the occluder's centre along its normal over the beam. */
        double ang = 0;
        for (int k = 0; k < 2; k++) ang = fmax(ang, fabs(atan(o->th0[k])) + atan(o->spread[k]));
        double fov = fmin(2 * ang + 0.2, 170 * M_PI / 180), tgt[3];
        for (int k = 0; k < 3; k++) tgt[k] = o->org[k] + o->n[k];
        eng_shadow_desc sd;
        memset(&sd, 0, sizeof sd);
        sd.camera = eng_camera_look_at(o->org, tgt, o->v, fov, 1e-5, 100);
        sd.w = sd.h = 1024;
        if (cache) r = cached_shadow(cache, s, &sd, meshes, nm, o, err);
        else if (!(r = eng_shadow_create(&sd, &o->shadow, err))) r = eng_shadow_render(o->shadow, meshes, nm, err);
        if (r) {
            optics_free(o);
            return r;
        }
    }
    return ENG_OK;
}

/* The gather desc for the pixels the occluder lights (d's lambda unset);
 * returns how many they are. */
static long surface_desc(const eng_scene *s, const eng_gbuffer *gb, optics *o, alf_method method, int levels,
                         alf_gather_desc *dp)
{
    alf_gather_desc d;
    memset(&d, 0, sizeof d); /* a cache key: padding too */
    memcpy(&d.occ, &s->occluder, sizeof d.occ);
    memcpy(&d.src, &s->source, sizeof d.src);
    d.method = method;
    d.levels = levels;
    d.samples = s->render.samples;
    d.tol = s->render.tol;
    /* Receivers: the visible pixels the occluder lights (inside its beam,
     * not in shadow), in the occluder frame. */
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, th[2] = {0, 0};
    long count = 0, np = (long)gb->w * gb->h;
    if (o->mask) memset(o->mask, 0, (size_t)np);
    else o->mask = calloc((size_t)np, 1); /* NULL: shading tests each pixel again */
    unsigned char *mask = o->mask;
#pragma omp parallel for schedule(static) reduction(min : lo[:3]) reduction(max : hi[:3], th[:2]) reduction(+ : count)
    for (long k = 0; k < np; k++) {
        if (gb->id[k] < 0) continue;
        double p[3];
        if (!lit_at(o, gb->pos + 3 * k, p)) continue;
        if (mask) mask[k] = 1;
        for (int c = 0; c < 3; c++) lo[c] = fmin(lo[c], p[c]), hi[c] = fmax(hi[c], p[c]);
        /* theta2 - theta1 at the occluder's edges: the angles this pixel needs */
        for (int c = 0; c < 2; c++)
            for (int e = -1; e <= 1; e += 2) {
                double x = o->cen[c] + e * o->half[c];
                double t1 = o->zs > 0 ? (x + o->th0[c] * o->zs) / o->zs : o->th0[c];
                double a = fabs((p[c] - x) / p[2] - t1); /* finite: p[2] > 0 in the beam */
                if (a > th[c]) th[c] = a;
            }
        count++;
    }
    if (count == 0) return 0; /* nothing visible is lit by the occluder */
    if (!o->planar) {
        /* Room for moving meshes: a plan that still holds when the surface
         * moves a little lets accumulation keep its history, and a frame its
         * gathers. */
        alf_box sb;
        memcpy(sb.lo, lo, sizeof lo), memcpy(sb.hi, hi, sizeof hi);
        alf_box_settle(&sb);
        memcpy(lo, sb.lo, sizeof lo), memcpy(hi, sb.hi, sizeof hi);
        for (int c = 0; c < 2; c++)
            if (th[c] > 0) th[c] = exp2(ceil(4 * log2(th[c])) / 4);
    }
    memcpy(d.receivers.lo, lo, sizeof lo);
    memcpy(d.receivers.hi, hi, sizeof hi);
    o->box = d.receivers;
    /* a quarter more, for meshes that move within the box */
    for (int c = 0; c < 2; c++) d.theta_max[c] = o->planar ? 0 : 1.25 * th[c];
    /* every lit pixel once, plus its footprint filter: a table larger than
     * that costs more than it saves (an accumulating viewer re-plans seldom,
     * so allow it a few hundred frames) */
    d.receiver_count = count * (levels > 1 ? 256 : 16);
    if (!o->planar) d.receiver_count = 1L << (int)ceil(log2((double)d.receiver_count));
    memcpy(dp, &d, sizeof d);
    return count;
}

static eng_result optics_make(const eng_scene *s, const eng_gbuffer *gb, const eng_mesh *const *meshes, int nm,
                              alf_method method, int levels, struct eng_frame_cache *cache, optics *o,
                              eng_error *err)
{
    eng_result r = optics_beam(s, meshes, nm, cache, o, err);
    if (r) return r;
    size_t np = (size_t)gb->w * gb->h;
    if (cache && cache->mask_n != np) {
        free(cache->mask);
        cache->mask = malloc(np);
        cache->mask_n = cache->mask ? np : 0;
    }
    if (cache && cache->mask) o->mask = cache->mask, o->mask_kept = 1;
    alf_gather_desc d;
    if (surface_desc(s, gb, o, method, levels, &d) == 0) return ENG_OK;
    alf_error ae;
    o->nl = s->spectrum.n;
    for (int l = 0; l < o->nl; l++) {
        d.lambda = s->spectrum.lambda[l];
        if (cached_gather(cache, &d, &o->g[l], &ae)) {
            o->nl = l;
            optics_free(o);
            return eng_fail(err, ENG_ERR_PARAM, "%s at %.1f nm: %s", s->name, d.lambda * 1e9, ae.msg);
        }
    }
    return ENG_OK;
}

/* The edge response at one wavelength over the sensor's w columns,
 * E(X) = int_{-inf}^X LSF / int LSF, by the trapezoid rule on a grid far
 * finer than the PSF's first zero. cache NULL: the gather is made and freed
 * here. plan, if not NULL, gets the gather's plan. */
static eng_result edge_row(const eng_scene *s, double lam, struct eng_frame_cache *cache, int w, double *row,
                           alf_plan *plan, eng_error *err)
{
    double sx = s->screen[0], a = s->occluder.x.width, z0 = lam * s->focal / a;
    double R = fmax(0.5 * sx + 40 * z0, 80 * z0), h = z0 / 8;
    int n = (int)ceil(2 * R / h) + 1;
    alf_gather_desc d;
    memset(&d, 0, sizeof d); /* a cache key */
    memcpy(&d.occ, &s->occluder, sizeof d.occ);
    d.occ.y.kind = ALF_TX_OPEN;
    memcpy(&d.src, &s->source, sizeof d.src);
    d.lambda = lam;
    d.method = ALF_METHOD_SEPARABLE;
    d.samples = s->render.samples;
    d.tol = s->render.tol;
    d.receivers.lo[0] = -R, d.receivers.hi[0] = R;
    d.receivers.lo[2] = d.receivers.hi[2] = s->focal;
    d.receiver_count = n; /* the line spread function's points */
    alf_gather *g;
    alf_error ae;
    if (cached_gather(cache, &d, &g, &ae)) return eng_fail(err, ENG_ERR_PARAM, "%s: %s", s->name, ae.msg);
    if (plan) *plan = *alf_gather_get_plan(g);
    double *cum = malloc(sizeof *cum * (size_t)n), *lsf = malloc(sizeof *lsf * (size_t)n);
    if (!cum || !lsf) {
        free(cum), free(lsf);
        if (!cache) alf_gather_destroy(g);
        return eng_fail(err, ENG_ERR_ALLOC, "lens: out of memory");
    }
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++) lsf[i] = alf_gather_axis(g, 0, -R + i * h, s->focal);
    cum[0] = 0;
    for (int i = 1; i < n; i++) cum[i] = cum[i - 1] + 0.5 * h * (lsf[i - 1] + lsf[i]);
    for (int i = 0; i < w; i++) {
        double X = -0.5 * sx + (i + 0.5) * sx / w, u = (X + R) / h;
        int k = (int)floor(u);
        double e = k < 0 ? 0 : k >= n - 1 ? cum[n - 1] : cum[k] + (u - k) * (cum[k + 1] - cum[k]);
        row[i] = e / cum[n - 1];
    }
    free(cum), free(lsf);
    if (!cache) alf_gather_destroy(g);
    return ENG_OK;
}

/* Lens: the edge response per wavelength, the same in every row. */
static eng_result lens_edge(const eng_scene *s, eng_frame *f, eng_error *err)
{
    int w = f->w, nl = s->spectrum.n;
    double *row = malloc(sizeof *row * (size_t)w);
    if (!row) return eng_fail(err, ENG_ERR_ALLOC, "lens: out of memory");
    for (int l = 0; l < nl; l++) {
        eng_result r = edge_row(s, s->spectrum.lambda[l], f->cache, w, row, l == 0 ? &f->plan : NULL, err);
        if (r) {
            free(row);
            return r;
        }
        for (int i = 0; i < w; i++)
            for (int j = 0; j < f->h; j++) f->irr[((size_t)j * w + i) * nl + l] = (float)row[i];
    }
    free(row);
    for (long k = 0; k < (long)f->w * f->h; k++) {
        double rgb[3], irr[ALF_MAX_WAVELENGTHS];
        for (int l = 0; l < nl; l++) irr[l] = f->irr[k * nl + l];
        alf_spectrum_resolve(&s->spectrum, irr, rgb);
        for (int c = 0; c < 3; c++) f->rgb[3 * k + c] = (float)rgb[c];
    }
    return ENG_OK;
}

/* The fabric's gather at one wavelength: the curtain lit along its normal,
 * receivers at a Fraunhofer distance *Z = 100 W^2 / lambda over the angles
 * the camera sees around a light. */
static eng_result fabric_desc(const eng_scene *s, int w, int h, double lam, alf_gather_desc *d, double *Z,
                              eng_error *err)
{
    double ty = tan(0.5 * s->camera.fovy), asp = s->camera.aspect > 0 ? s->camera.aspect : (double)w / h;
    double tx = ty * asp, W = fmax(s->occluder.x.width, s->occluder.y.width);
    *Z = 100 * W * W / lam;
    memset(d, 0, sizeof *d); /* a cache key */
    memcpy(&d->occ, &s->occluder, sizeof d->occ);
    double fu[3], fv[3];
    d->src.kind = ALF_SOURCE_PLANE;
    alf_error fe;
    if (alf_occluder_frame(&d->occ, fu, fv, d->src.dir, &fe)) return eng_fail(err, ENG_ERR_PARAM, "%s: %s", s->name, fe.msg);
    d->lambda = lam;
    d->method = ALF_METHOD_SEPARABLE;
    d->samples = s->render.samples;
    d->tol = s->render.tol > 0 ? s->render.tol : 1e-3;
    double reach = 2.2 * fmax(tx, ty);
    d->receivers.lo[0] = d->receivers.lo[1] = -reach * *Z;
    d->receivers.hi[0] = d->receivers.hi[1] = reach * *Z;
    d->receivers.lo[2] = d->receivers.hi[2] = *Z;
    return ENG_OK;
}

/* Fabric: a distant light seen through the curtain spreads into the curtain's
 * far-field pattern around its direction. The pattern depends on angle only
 * (the rendered point's pattern applied to the whole scene): per axis
 * F(theta) = Z Ix(theta Z, Z) at a Fraunhofer distance Z, so that
 * F(theta_x) F(theta_y) is irradiance times Z^2, per steradian. */
static eng_result fabric(const eng_scene *s, const eng_gbuffer *gb, eng_frame *f, eng_error *err)
{
    int w = f->w, h = f->h, nl = s->spectrum.n, nL = s->nlights;
    double right[3], up[3], fwd[3];
    eng_camera_basis(&s->camera, right, up, fwd);
    double ty = tan(0.5 * s->camera.fovy), asp = s->camera.aspect > 0 ? s->camera.aspect : (double)w / h;
    double tx = ty * asp;
    /* Power per steradian E I Z^2 over the pupil (the tile) is the radiance
     * a pixel sees: E F(theta_x) F(theta_y) / (Wx Wy). */
    double pupil = 1.0 / (s->occluder.x.width * s->occluder.y.width);
    size_t per = (size_t)nL * nl;
    double *fx = calloc(per * (size_t)w, sizeof *fx), *fy = calloc(per * (size_t)h, sizeof *fy);
    if (!fx || !fy) {
        free(fx), free(fy);
        return eng_fail(err, ENG_ERR_ALLOC, "fabric: out of memory");
    }
    for (int l = 0; l < nl; l++) {
        double lam = s->spectrum.lambda[l], Z;
        alf_gather_desc d;
        eng_result r = fabric_desc(s, w, h, lam, &d, &Z, err);
        if (r) {
            free(fx), free(fy);
            return r;
        }
        alf_gather *g;
        alf_error ae;
        if (cached_gather(f->cache, &d, &g, &ae)) {
            free(fx), free(fy);
            return eng_fail(err, ENG_ERR_PARAM, "%s: %s", s->name, ae.msg);
        }
        if (l == 0) f->plan = *alf_gather_get_plan(g);
        for (int L = 0; L < nL; L++) {
            double dl[3], ox, oy;
            for (int k = 0; k < 3; k++) dl[k] = s->lights[L].pos[k] - s->camera.eye[k];
            double dz = dot3(dl, fwd);
            /* occluder frame: x = camera right, y = camera down */
            ox = dot3(dl, right) / dz;
            oy = -dot3(dl, up) / dz;
            double *cx = fx + ((size_t)L * nl + l) * (size_t)w, *cy = fy + ((size_t)L * nl + l) * (size_t)h;
#pragma omp parallel for schedule(static)
            for (int i = 0; i < w; i++) {
                double th = (2.0 * (i + 0.5) / w - 1) * tx - ox;
                cx[i] = Z * alf_gather_axis(g, 0, th * Z, Z);
            }
#pragma omp parallel for schedule(static)
            for (int j = 0; j < h; j++) {
                double th = -(1 - 2.0 * (j + 0.5) / h) * ty - oy;
                cy[j] = Z * alf_gather_axis(g, 1, th * Z, Z);
            }
        }
    }
#pragma omp parallel for schedule(static)
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            size_t k = (size_t)j * w + i;
            double irr[ALF_MAX_WAVELENGTHS] = {0}, rgb[3] = {0, 0, 0};
            for (int L = 0; L < nL; L++) {
                double dl[3];
                for (int c = 0; c < 3; c++) dl[c] = s->lights[L].pos[c] - s->camera.eye[c];
                double e = pupil / dot3(dl, dl);
                double lr[3];
                for (int l = 0; l < nl; l++) irr[l] = fx[((size_t)L * nl + l) * w + i] * fy[((size_t)L * nl + l) * h + j] * e;
                alf_spectrum_resolve(&s->spectrum, irr, lr);
                for (int c = 0; c < 3; c++) rgb[c] += lr[c] * s->lights[L].power[c];
                for (int l = 0; l < nl; l++) f->irr[k * nl + l] += (float)irr[l];
            }
            if (gb->id[k] >= 0)
                for (int c = 0; c < 3; c++) rgb[c] += gb->albedo[3 * k + c] / M_PI * s->ambient[c];
            for (int c = 0; c < 3; c++) f->rgb[3 * k + c] = (float)rgb[c];
        }
    free(fx), free(fy);
    return ENG_OK;
}

/* Direct light and the ALF irradiance at each visible pixel, one tile per task. */

/* The pixel's footprint in the occluder frame: half its extent along X and
 * Y, from the neighbouring pixels of the same surface. */
static void footprint(const optics *o, const eng_gbuffer *gb, int i, int j, const double loc[3], double half[2])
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
        to_local(o, gb->pos + 3 * kk, nb);
        for (int c = 0; c < 2; c++) half[c] = fmax(half[c], 0.5 * fabs(nb[c] - loc[c]));
    }
}

/* Whether filtered() would average more than the point at this lambda
 * (its own expression, so the answer is the same bit for bit). */
static int needs_filter(const optics *o, double lambda, const double loc[3], const double half[2])
{
    for (int c = 0; c < 2; c++) {
        double f = 2 * o->half[c] / (lambda * loc[2]);
        if (ceil(2 * half[c] * f * 4) > 1) return 1;
    }
    return 0;
}

/* Box filter of I over the footprint: I is Ix Iy, so its mean over an
 * axis-aligned box is the product of the axes' means, each by the midpoint
 * rule with enough points for the finest fringe, span / (lambda Z), 4 to a
 * period. Returns the point value where a pixel resolves the fringes. */
static double filtered(const alf_gather *g, const optics *o, double lambda, const double loc[3], const double half[2],
                       double point, int n[2], double *fringe_px)
{
    *fringe_px = INFINITY;
    const alf_plan *pl = alf_gather_get_plan(g);
    for (int c = 0; c < 2; c++) {
        /* with a table a point costs O(1); without, a whole gather: then a
         * few points only, which still take the edge off the aliasing */
        int cap = (c ? pl->y.table_n : pl->x.table_n) > 0 ? 64 : 4;
        double f = 2 * o->half[c] / (lambda * loc[2]);
        double want = ceil(2 * half[c] * f * 4);
        n[c] = want > cap ? cap : (int)want;
        if (half[c] > 0) *fringe_px = fmin(*fringe_px, 1.0 / (2 * half[c] * f));
    }
    if (n[0] <= 1 && n[1] <= 1) return point;
    double m[2];
    for (int c = 0; c < 2; c++) {
        if (n[c] <= 1) {
            m[c] = alf_gather_axis(g, c, loc[c], loc[2]);
            continue;
        }
        double acc = 0;
        for (int q = 0; q < n[c]; q++)
            acc += alf_gather_axis(g, c, loc[c] - half[c] + (q + 0.5) * 2 * half[c] / n[c], loc[2]);
        m[c] = acc / n[c];
    }
    return m[0] * m[1];
}

/* lit: NULL to gather here; else the pixels whose f->irr the caller filled,
 * 2 where that is the full gather (filtered like the one-shot frame). */
/* A planar screen seen head-on: Ix depends on the column and Iy on the row,
 * so each is gathered once per line, at the (X, Z) or (Y, Z) of the line's
 * first lit pixel. A pixel uses them where its own coordinates agree to
 * 1e-12 of its distance: the G-buffer's interpolation jitters the last bits
 * of positions along a line, and the pattern does not vary on that scale.
 * Not used with progressive levels, whose one-shot frame must equal the
 * viewer's per-pixel accumulation bit for bit. */
typedef struct line_cache {
    int n, stride;              /* lines; doubles per line: key coordinate, Z, then one value per wavelength */
    double *v;
    unsigned char *ok;
} line_cache;

static void line_cache_free(line_cache *c)
{
    free(c->v), free(c->ok);
    memset(c, 0, sizeof *c);
}

static int line_cache_make(const eng_gbuffer *gb, const optics *o, int axis, line_cache *c)
{
    int n = axis ? gb->h : gb->w, m = axis ? gb->w : gb->h, nl = o->nl;
    c->n = n, c->stride = 2 + nl;
    c->v = malloc(sizeof *c->v * (size_t)n * c->stride);
    c->ok = calloc((size_t)n, 1);
    if (!c->v || !c->ok) {
        line_cache_free(c);
        return 0;
    }
#pragma omp parallel for schedule(dynamic, 4)
    for (int a = 0; a < n; a++) {
        double *v = c->v + (size_t)a * c->stride, loc[3];
        for (int b = 0; b < m; b++) {
            size_t k = axis ? (size_t)a * gb->w + b : (size_t)b * gb->w + a;
            if (gb->id[k] < 0 || !lit_at(o, gb->pos + 3 * k, loc)) continue;
            v[0] = loc[axis], v[1] = loc[2];
            for (int l = 0; l < nl; l++) v[2 + l] = alf_gather_axis(o->g[l], axis, loc[axis], loc[2]);
            c->ok[a] = 1;
            break;
        }
    }
    return 1;
}

static const double *line_values(const line_cache *c, int a, int axis, const double loc[3])
{
    if (!c->v || !c->ok[a]) return NULL;
    const double *v = c->v + (size_t)a * c->stride;
    double eps = 1e-12 * (fabs(loc[axis]) + fabs(loc[2]));
    return fabs(v[0] - loc[axis]) <= eps && fabs(v[1] - loc[2]) <= eps ? v + 2 : NULL;
}

static void shade_surface(const eng_scene *s, const eng_gbuffer *gb, const optics *o, const unsigned char *lit,
                          eng_frame *f)
{
    eng_tile_grid grid = gb->grid;
    int nl = f->nl;
    double lambda_min = INFINITY;
    for (int l = 0; l < nl; l++) lambda_min = fmin(lambda_min, s->spectrum.lambda[l]);
    line_cache cols = {0}, rows = {0};
    if (!lit && o->planar && o->nl > 0 && s->render.method != ALF_METHOD_BRUTE && s->render.levels <= 1 &&
        (!line_cache_make(gb, o, 0, &cols) || !line_cache_make(gb, o, 1, &rows)))
        line_cache_free(&cols), line_cache_free(&rows); /* out of memory: gather per pixel */
    long nlit = 0, nfilt = 0;
    int np0 = 0, np1 = 0;
    double fringe = INFINITY;
#pragma omp parallel for schedule(dynamic, 1) reduction(+ : nlit, nfilt) reduction(max : np0, np1) \
    reduction(min : fringe)
    for (int t = 0; t < grid.count; t++) {
        eng_rect r = eng_tile_grid_rect(&grid, t);
        for (int j = r.y0; j < r.y1; j++)
            for (int i = r.x0; i < r.x1; i++) {
                size_t k = (size_t)j * gb->w + i;
                float *out = f->rgb + 3 * k;
                if (gb->id[k] < 0) {
                    out[0] = out[1] = out[2] = 0;
                    continue;
                }
                const double *p = gb->pos + 3 * k;
                double nrm[3] = {gb->normal[3 * k], gb->normal[3 * k + 1], gb->normal[3 * k + 2]};
                double e[3] = {s->ambient[0], s->ambient[1], s->ambient[2]};
                for (int L = 0; L < s->nlights; L++) {
                    double d[3] = {s->lights[L].pos[0] - p[0], s->lights[L].pos[1] - p[1], s->lights[L].pos[2] - p[2]};
                    double r2 = dot3(d, d), c = dot3(d, nrm) / sqrt(r2);
                    if (c > 0)
                        for (int q = 0; q < 3; q++) e[q] += s->lights[L].power[q] * c / r2;
                }
                if (o->nl > 0) {
                    double loc[3];
                    to_local(o, p, loc);
                    if (lit ? lit[k] : o->mask ? o->mask[k] : lit_at(o, p, loc)) {
                        double irr[ALF_MAX_WAVELENGTHS], rgb[3];
                        const double *cx = line_values(&cols, i, 0, loc), *cy = line_values(&rows, j, 1, loc);
                        for (int l = 0; l < nl; l++) {
                            if (lit) {
                                irr[l] = f->irr[k * nl + l];
                                continue;
                            }
                            irr[l] = cx && cy ? cx[l] * cy[l] : alf_gather_irradiance_local(o->g[l], loc[0], loc[1], loc[2]);
                            f->irr[k * nl + l] = (float)irr[l];
                        }
                        /* The raw frame keeps point samples; the picture
                         * integrates each pixel's footprint where fringes are
                         * finer than it (the separable and table gathers). */
                        nlit++;
                        if (lit ? lit[k] == 2 : s->render.method != ALF_METHOD_BRUTE) {
                            double half[2], fr = INFINITY;
                            int n[2] = {0, 0};
                            footprint(o, gb, i, j, loc, half);
                            /* the shortest wavelength has the finest fringes:
                             * if it needs no filter, none does */
                            for (int l = needs_filter(o, lambda_min, loc, half) ? 0 : nl; l < nl; l++) {
                                int nw[2];
                                double fw;
                                irr[l] = filtered(o->g[l], o, s->spectrum.lambda[l], loc, half, irr[l], nw, &fw);
                                for (int c = 0; c < 2; c++) n[c] = nw[c] > n[c] ? nw[c] : n[c];
                                fr = fmin(fr, fw);
                            }
                            if (n[0] > 1 || n[1] > 1) {
                                nfilt++;
                                np0 = n[0] > np0 ? n[0] : np0, np1 = n[1] > np1 ? n[1] : np1;
                                fringe = fmin(fringe, fr);
                            }
                        }
                        /* Surface irradiance: I cos, the angle between the normal
                         * and the way back to the occluder. A planar screen is
                         * seen from behind, its normal along the light. */
                        double d[3] = {s->occluder.origin[0] - p[0], s->occluder.origin[1] - p[1],
                                       s->occluder.origin[2] - p[2]};
                        double c = dot3(d, nrm) / sqrt(dot3(d, d));
                        if (o->planar) c = fabs(c);
                        alf_spectrum_resolve(&s->spectrum, irr, rgb);
                        if (c > 0)
                            for (int q = 0; q < 3; q++) e[q] += s->source_scale * c * rgb[q];
                    }
                }
                for (int q = 0; q < 3; q++) out[q] = (float)(gb->albedo[3 * k + q] / M_PI * e[q]);
            }
    }
    line_cache_free(&cols), line_cache_free(&rows);
    f->lit = nlit, f->filtered = nfilt;
    f->filter_points[0] = np0, f->filter_points[1] = np1;
    f->fringe_pixels = nfilt ? fringe : 0;
    f->receivers = o->box;
}

static void resolve(const eng_scene *s, eng_frame *f)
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
            for (int c = 0; c < 3; c++) v[c] = f->rgb[3 * k + c] * ex;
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

/* Meshes and the G-buffer of one frame. */
typedef struct gpass {
    eng_mesh *meshes[ENG_SCENE_MAX_MESHES];
    eng_raster *ras;
    eng_gbuffer *gb;
    int nm;
} gpass;

static void gpass_free(gpass *g)
{
    eng_gbuffer_destroy(g->gb);
    eng_raster_destroy(g->ras);
    for (int i = 0; i < g->nm; i++) eng_mesh_destroy(g->meshes[i]);
    memset(g, 0, sizeof *g);
}

static eng_result gpass_run(const eng_scene *s, int w, int h, gpass *g, eng_error *err)
{
    eng_result r;
    memset(g, 0, sizeof *g);
    for (int i = 0; i < s->nmeshes; i++, g->nm++)
        if ((r = make_mesh(&s->meshes[i], s->time, i, &g->meshes[i], err))) return r;
    eng_raster_desc rd = {.w = w, .h = h, .tile = s->render.tile, .cull = ENG_CULL_BACK};
    if ((r = eng_raster_create(&rd, &g->ras, err)) || (r = eng_gbuffer_create(w, h, &g->gb, err)) ||
        (r = eng_raster_begin(g->ras, &s->camera, err)))
        return r;
    for (int i = 0; i < g->nm; i++)
        if ((r = eng_raster_draw(g->ras, g->meshes[i], err))) return r;
    return eng_raster_gbuffer(g->ras, g->gb, err);
}

static void summarise(const eng_scene *s, eng_frame *f)
{
    char wl[64];
    if (s->spectrum.n == 1) snprintf(wl, sizeof wl, "1 wavelength (%.0f nm)", s->spectrum.lambda[0] * 1e9);
    else snprintf(wl, sizeof wl, "%d wavelengths (%.0f-%.0f nm)", s->spectrum.n, s->spectrum.lambda[0] * 1e9,
                  s->spectrum.lambda[s->spectrum.n - 1] * 1e9);
    snprintf(f->summary, sizeof f->summary, "%s %dx%d t=%.3f s: %s; x %d y %d samples per axis (%s, Nyquist %d, %d)%s%s; %.1f ms",
             s->name, f->w, f->h, s->time, wl, f->plan.x.samples, f->plan.y.samples,
             s->render.samples ? "forced" : "planner", f->plan.x.nyquist, f->plan.y.nyquist,
             f->plan.undersampled ? " UNDER-SAMPLED" : "", f->plan.beyond_paraxial ? " beyond paraxial range" : "",
             f->ms_total);
}

eng_result eng_frame_render(const eng_scene *s, eng_frame *f, eng_error *err)
{
    eng_result r;
    double t0 = omp_get_wtime();
    if ((r = eng_scene_check(s, err))) return r;
    if (f->w != s->render.w || f->h != s->render.h || f->nl != s->spectrum.n)
        return eng_fail(err, ENG_ERR_PARAM, "frame %dx%d x %d does not match the scene's %dx%d x %d", f->w, f->h, f->nl,
                    s->render.w, s->render.h, s->spectrum.n);
    memset(f->irr, 0, sizeof *f->irr * (size_t)f->w * f->h * f->nl);
    memset(&f->plan, 0, sizeof f->plan);
    f->lit = f->filtered = 0;
    f->filter_points[0] = f->filter_points[1] = 0;
    f->fringe_pixels = 0;
    memset(&f->receivers, 0, sizeof f->receivers);

    gpass gp;
    optics o = {0};
    cache_begin(f->cache);
    if ((r = gpass_run(s, f->w, f->h, &gp, err))) goto done;
    double t1 = omp_get_wtime();

    if (s->shading == ENG_SHADE_LENS_EDGE) {
        r = lens_edge(s, f, err);
    } else if (s->shading == ENG_SHADE_FABRIC) {
        r = fabric(s, gp.gb, f, err);
    } else {
        if (s->has_occluder && (r = optics_make(s, gp.gb, (const eng_mesh *const *)gp.meshes, gp.nm, s->render.method,
                                                s->render.levels, f->cache, &o, err)))
            goto done;
        if (o.nl > 0) f->plan = *alf_gather_get_plan(o.g[0]);
        shade_surface(s, gp.gb, &o, NULL, f);
    }
    if (r) goto done;
    resolve(s, f);
    double t2 = omp_get_wtime();
    f->ms_gbuffer = 1e3 * (t1 - t0);
    f->ms_shade = 1e3 * (t2 - t1);
    f->ms_total = 1e3 * (t2 - t0);
    summarise(s, f);
    size_t sl = strlen(f->summary);
    snprintf(f->summary + sl, sizeof f->summary - sl, "; gathers: %d kept, %d planned", f->cache->reused,
             f->cache->planned);
done:
    f->gathers_reused = f->cache->reused;
    f->gathers_planned = f->cache->planned;
    if (r) cache_clear(f->cache); /* a failed render keeps nothing */
    else cache_end(f->cache);
    optics_free(&o);
    gpass_free(&gp);
    return r;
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

/* ------------------------------------------------------------ accumulation */

#define ACCUM_LEVELS 4          /* 27 fine samples per level-0 sample */
#define REUSE_FRACTION 0.1      /* of the local fringe spacing */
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
    int have;                   /* a plan (optics) and history exist */
    eng_scene key;              /* the scene the history belongs to */
    optics o;
    history hist[2];
    int cur;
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

eng_result eng_accum_create(int w, int h, eng_accum **out, eng_error *err)
{
    *out = NULL;
    if (w < 1 || h < 1 || w > ENG_MAX_DIM || h > ENG_MAX_DIM)
        return eng_fail(err, ENG_ERR_PARAM, "accumulation size %dx%d is outside 1..%d", w, h, ENG_MAX_DIM);
    eng_accum *a = calloc(1, sizeof *a);
    if (!a || !(a->lit = calloc((size_t)w * h, 1)) || !(a->credit = calloc((size_t)w * h, sizeof *a->credit))) {
        if (a) free(a->lit);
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
    optics_free(&a->o);
    history_free(&a->hist[0]);
    history_free(&a->hist[1]);
    free(a->lit);
    free(a->credit);
    free(a);
}

eng_accum_status eng_accum_get_status(const eng_accum *a) { return a->st; }

/* What moves the diffraction pattern itself: the occluder, its source, the
 * wavelengths and the gather's model. A change of these resets. Scenes are
 * built zeroed (eng_scene_builtin, eng_scene_load), so memcmp sees fields. */
static int pattern_changed(const eng_scene *a, const eng_scene *b)
{
    return memcmp(&a->occluder, &b->occluder, sizeof a->occluder) || memcmp(&a->source, &b->source, sizeof a->source) ||
           memcmp(&a->spectrum, &b->spectrum, sizeof a->spectrum) || a->source_scale != b->source_scale ||
           a->render.samples != b->render.samples || a->render.tol != b->render.tol ||
           a->render.levels != b->render.levels || a->has_occluder != b->has_occluder || a->shadows != b->shadows ||
           a->render.w != b->render.w || a->render.h != b->render.h;
}

static int inside(const alf_box *b, const double p[3])
{
    for (int c = 0; c < 3; c++)
        if (p[c] < b->lo[c] || p[c] > b->hi[c]) return 0;
    return 1;
}

/* Shift between two occluder-frame points in units of the local fringe
 * spacing lambda Z / span, per axis (the pattern scales with X / Z). */
static double pattern_shift(const optics *o, double lambda, const double p[3], const double q[3])
{
    double worst = 0;
    for (int c = 0; c < 2; c++) {
        double spacing = lambda * p[2] / fmax(2 * o->half[c], 1e-12);
        double d = fabs(p[c] - q[c]) + fabs(p[2] - q[2]) * fabs(p[c]) / p[2];
        worst = fmax(worst, d / spacing);
    }
    return worst;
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
    gpass gp;
    if ((r = gpass_run(s, a->w, a->h, &gp, err))) {
        gpass_free(&gp);
        return r;
    }
    double t1 = omp_get_wtime();
    size_t n = (size_t)a->w * a->h;
    int reset = !a->have || pattern_changed(&a->key, s);
    /* A lit pixel outside the receivers the plan was made for: replan. */
    if (!reset && a->o.nl > 0)
        for (size_t k = 0; k < n && !reset; k++) {
            double loc[3];
            if (gp.gb->id[k] >= 0 && lit_at(&a->o, gp.gb->pos + 3 * k, loc) && !inside(&a->o.box, loc)) reset = 1;
        }
    int moved = !reset && memcmp(&a->key, s, sizeof *s) != 0;
    /* nothing was lit when planned; the view may have turned to the beam */
    if (moved && a->o.nl == 0 && s->has_occluder) reset = 1, moved = 0;
    if (reset) {
        optics_free(&a->o);
        memset(&a->o, 0, sizeof a->o);
        a->L = s->render.levels > 1 ? s->render.levels : ACCUM_LEVELS;
        a->nl = s->spectrum.n;
        a->have = 0;
        if (s->has_occluder && (r = optics_make(s, gp.gb, (const eng_mesh *const *)gp.meshes, gp.nm,
                                                ALF_METHOD_SEPARABLE, a->L, NULL, &a->o, err))) {
            gpass_free(&gp);
            return r;
        }
        if (!history_alloc(&a->hist[0], n, a->nl) || !history_alloc(&a->hist[1], n, a->nl)) {
            gpass_free(&gp);
            return eng_fail(err, ENG_ERR_ALLOC, "accumulation: out of memory");
        }
        a->have = 1;
    } else if (a->o.shadow && moved) {
        eng_shadow_render(a->o.shadow, (const eng_mesh *const *)gp.meshes, gp.nm, NULL); /* casters may have moved */
    }
    a->key = *s;
    memset(f->irr, 0, sizeof *f->irr * n * (size_t)f->nl);
    memset(&f->plan, 0, sizeof f->plan);
    const optics *o = &a->o;
    const history *old = &a->hist[a->cur];
    history *nw = &a->hist[1 - a->cur];
    int L = a->L, nl = a->nl, W = a->w, H = a->h;
    long cost[MAX_LEVELS_ACCUM], total = 0;
    for (int l = 0; l < L && o->nl > 0; l++) {
        int cx = alf_gather_level_samples(o->g[0], 0, l), cy = alf_gather_level_samples(o->g[0], 1, l);
        cost[l] = cx > cy ? cx : cy;
        total += cost[l];
    }
    long lit_n = 0, kept = 0, done_min = L, samples_min = total;
    eng_tile_grid grid = gp.gb->grid;
#pragma omp parallel for schedule(dynamic, 1) reduction(+ : lit_n, kept) reduction(min : done_min, samples_min)
    for (int t = 0; t < grid.count; t++) {
        eng_rect rc = eng_tile_grid_rect(&grid, t);
        for (int j = rc.y0; j < rc.y1; j++)
            for (int i = rc.x0; i < rc.x1; i++) {
                size_t k = (size_t)j * W + i;
                double loc[3];
                a->lit[k] = o->nl > 0 && gp.gb->id[k] >= 0 && lit_at(o, gp.gb->pos + 3 * k, loc);
                nw->lev[k] = 0;
                if (!a->lit[k]) continue;
                lit_n++;
                double *ac = nw->acc + k * (size_t)nl * 4;
                /* Whose history: this pixel's while nothing moves; under motion
                 * the nearest point in pattern space within REUSE_RADIUS. */
                long src = -1;
                if (!moved) {
                    if (old->lev[k] > 0) src = (long)k;
                } else if (temporal) {
                    double best = REUSE_FRACTION;
                    for (int dj = -REUSE_RADIUS; dj <= REUSE_RADIUS; dj++)
                        for (int di = -REUSE_RADIUS; di <= REUSE_RADIUS; di++) {
                            int ii = i + di, jj = j + dj;
                            if (ii < 0 || jj < 0 || ii >= W || jj >= H) continue;
                            size_t q = (size_t)jj * W + ii;
                            if (old->lev[q] <= 0) continue;
                            double sh = pattern_shift(o, s->spectrum.lambda[0], loc, old->loc + 3 * q);
                            if (sh < best) best = sh, src = (long)q;
                        }
                    if (src >= 0) kept++;
                }
                int lev = 0;
                /* the point the sums were started at: kept with the history, so
                 * that drift over many frames is bounded by REUSE_FRACTION */
                const double *from = loc;
                if (src >= 0) {
                    lev = old->lev[src];
                    memcpy(ac, old->acc + (size_t)src * nl * 4, sizeof *ac * (size_t)nl * 4);
                    from = old->loc + 3 * (size_t)src;
                } else {
                    for (int l = 0; l < nl; l++) {
                        ac[4 * l] = ac[4 * l + 1] = 0;
                        ac[4 * l + 2] = alf_gather_axis_points(o->g[l], 0, loc[0], loc[2]);
                        ac[4 * l + 3] = alf_gather_axis_points(o->g[l], 1, loc[1], loc[2]);
                    }
                }
                /* budget 0: one level a step. Otherwise each pixel earns
                 * `budget` samples a step and spends them on whole levels; a
                 * pixel starting afresh always does level 0 (it has nothing to
                 * show), and fresh pixels start with staggered credit so the
                 * expensive levels spread over steps instead of landing on one. */
                double *cr = &a->credit[k];
                if (lev == 0) cr[0] = budget > 0 ? budget * (double)((k * 2654435761u) % 1024u) / 1024.0 : 0;
                cr[0] += (double)budget;
                while (lev < L) {
                    if (budget > 0 && lev > 0 && cr[0] < (double)cost[lev]) break;
                    for (int l = 0; l < nl; l++) {
                        ac[4 * l] += alf_gather_axis_level(o->g[l], 0, lev, loc[0], loc[2]);
                        ac[4 * l + 1] += alf_gather_axis_level(o->g[l], 1, lev, loc[1], loc[2]);
                    }
                    cr[0] -= (double)cost[lev];
                    lev++;
                    if (budget == 0) break;
                }
                if (cr[0] < 0) cr[0] = 0;
                nw->lev[k] = (signed char)lev;
                if (lev == L) a->lit[k] = 2;
                memcpy(nw->loc + 3 * k, from, sizeof loc);
                for (int l = 0; l < nl; l++) {
                    double ix = alf_gather_axis_partial(o->g[l], 0, lev, ac[4 * l], ac[4 * l + 2], loc[2]);
                    double iy = alf_gather_axis_partial(o->g[l], 1, lev, ac[4 * l + 1], ac[4 * l + 3], loc[2]);
                    f->irr[k * nl + l] = (float)(ix * iy);
                }
                long sd = 0;
                for (int l = 0; l < lev; l++) sd += cost[l];
                if (lev < done_min) done_min = lev;
                if (sd < samples_min) samples_min = sd;
            }
    }
    a->cur = 1 - a->cur;
    if (o->nl > 0) f->plan = *alf_gather_get_plan(o->g[0]);
    shade_surface(s, gp.gb, o, a->lit, f);
    resolve(s, f);
    gpass_free(&gp);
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
    summarise(s, f);
    return ENG_OK;
}

/* ------------------------------------------------------- wavelength count */

/* The band a spectrum of equal bins covers, in nm. */
static void spectrum_band(const alf_spectrum *sp, double *lo, double *hi)
{
    double bin = sp->n > 1 ? (sp->lambda[sp->n - 1] - sp->lambda[0]) / (sp->n - 1) : 0;
    *lo = (sp->lambda[0] - 0.5 * bin) * 1e9, *hi = (sp->lambda[sp->n - 1] + 0.5 * bin) * 1e9;
}

/* Lens: the colour test on what the sensor shows, the edge response. The
 * same rule as alf_spectrum_choose: the smallest count whose columns are
 * within max_de of 31 wavelengths' (colours over the reference's peak). */
static eng_result lens_wavelengths(const eng_scene *s, double lo, double hi, double max_de, alf_spectrum_choice *c,
                                   eng_error *err)
{
    static const int counts[] = {3, 4, 5, 7, 9, 11, 15, 21};
    const int ref_n = 31, nc = (int)(sizeof counts / sizeof *counts);
    int w = s->render.w;
    double *row = malloc(sizeof *row * (size_t)w * ALF_MAX_WAVELENGTHS);
    double *ref = malloc(sizeof *ref * 3 * (size_t)w), *rgb = malloc(sizeof *rgb * 3 * (size_t)w);
    eng_result r = ENG_OK;
    if (!row || !ref || !rgb) {
        r = eng_fail(err, ENG_ERR_ALLOC, "lens: out of memory");
        goto out;
    }
    double peak = 0;
    for (int q = -1; q < nc; q++) {
        int n = q < 0 ? ref_n : counts[q];
        alf_spectrum sp;
        alf_error ae;
        if (alf_spectrum_make(&sp, n, lo, hi, &ae)) continue; /* cannot be white-balanced */
        for (int l = 0; l < n; l++)
            if ((r = edge_row(s, sp.lambda[l], NULL, w, row + (size_t)l * w, NULL, err))) goto out;
        double *dst = q < 0 ? ref : rgb, worst = 0;
        for (int i = 0; i < w; i++) {
            double irr[ALF_MAX_WAVELENGTHS];
            for (int l = 0; l < n; l++) irr[l] = row[(size_t)l * w + i];
            alf_spectrum_resolve(&sp, irr, dst + 3 * i);
            if (q < 0)
                for (int k = 0; k < 3; k++) peak = fmax(peak, dst[3 * i + k]);
        }
        if (q < 0) continue;
        for (int i = 0; i < w && peak > 0; i++) {
            double a[3], b[3];
            for (int k = 0; k < 3; k++) a[k] = fmax(0, rgb[3 * i + k] / peak), b[k] = fmax(0, ref[3 * i + k] / peak);
            worst = fmax(worst, alf_delta_e76(a, b));
        }
        if (c->ntried < 12) c->tried[c->ntried] = n, c->delta_e[c->ntried++] = worst;
        if (n == 7) c->delta_e_7 = worst;
        if (c->n == 0 && worst <= max_de) c->n = n;
    }
    c->reference_n = ref_n;
    c->probes = w;
    if (c->n == 0) c->n = ref_n;
    {
        int q = 0;
        while (q < c->ntried && c->tried[q] != c->n) q++;
        int len = snprintf(c->reason, sizeof c->reason, "chose %d wavelengths: ", c->n);
        if (q < c->ntried)
            len += snprintf(c->reason + len, sizeof c->reason - (size_t)len, "worst Delta E76 %.3g <= %.2g against %d",
                            c->delta_e[q], max_de, ref_n);
        else
            len += snprintf(c->reason + len, sizeof c->reason - (size_t)len, "no count below %d reaches Delta E76 <= %.2g",
                            ref_n, max_de);
        len += snprintf(c->reason + len, sizeof c->reason - (size_t)len, " over %d sensor columns of the edge response", w);
        if (q > 0 && q <= c->ntried)
            snprintf(c->reason + len, sizeof c->reason - (size_t)len, "; %d gives %.3g", c->tried[q - 1],
                     c->delta_e[q - 1]);
    }
out:
    free(row), free(ref), free(rgb);
    return r;
}

eng_result eng_scene_plan_wavelengths(eng_scene *s, double max_delta_e, alf_spectrum_choice *out, eng_error *err)
{
    eng_result r;
    alf_spectrum_choice c;
    memset(&c, 0, sizeof c);
    c.n = s->spectrum.n;
    c.max_delta_e = max_delta_e > 0 ? max_delta_e : 2.3;
    if ((r = eng_scene_check(s, err))) return r;
    if (!s->spectrum_auto || !s->has_occluder) {
        snprintf(c.reason, sizeof c.reason, "%d wavelength%s, as the scene sets", c.n, c.n == 1 ? "" : "s");
        *out = c;
        return ENG_OK;
    }
    double lo, hi;
    spectrum_band(&s->spectrum, &lo, &hi);
    alf_gather_desc d;
    alf_error ae;
    int choose = 1;
    if (s->shading == ENG_SHADE_LENS_EDGE) {
        c.n = 0;
        if ((r = lens_wavelengths(s, lo, hi, c.max_delta_e, &c, err))) return r;
        choose = 0;
    } else if (s->shading == ENG_SHADE_FABRIC) {
        double Z;
        if ((r = fabric_desc(s, s->render.w, s->render.h, 550e-9, &d, &Z, err))) return r;
    } else {
        gpass gp;
        optics o;
        if ((r = gpass_run(s, s->render.w, s->render.h, &gp, err)) ||
            (r = optics_beam(s, (const eng_mesh *const *)gp.meshes, gp.nm, NULL, &o, err))) {
            gpass_free(&gp);
            return r;
        }
        long lit = surface_desc(s, gp.gb, &o, ALF_METHOD_SEPARABLE, 1, &d);
        optics_free(&o);
        gpass_free(&gp);
        if (lit == 0) {
            snprintf(c.reason, sizeof c.reason, "%d wavelengths: no pixel is lit by the occluder to test", c.n);
            *out = c;
            return ENG_OK;
        }
    }
    if (choose && alf_spectrum_choose(&d, lo, hi, c.max_delta_e, &c, &ae))
        return eng_fail(err, ENG_ERR_PARAM, "%s: wavelengths: %s", s->name, ae.msg);
    if (alf_spectrum_make(&s->spectrum, c.n, lo, hi, &ae))
        return eng_fail(err, ENG_ERR_PARAM, "%s: %d wavelengths: %s", s->name, c.n, ae.msg);
    s->spectrum_auto = 0;
    *out = c;
    return ENG_OK;
}
