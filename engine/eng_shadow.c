/* eng_shadow.c - depth maps from a viewpoint, rendered by the same rasteriser,
 * and the "is this point seen from there" lookup. */
#include "eng_internal.h"

#include <stdlib.h>
#include <string.h>

struct eng_shadow {
    eng_camera cam;
    int w, h;
    eng_raster *r;
    float *depth;
    int rendered;
    /* The projection, precomputed so that a query is a few multiplies. */
    double right[3], up[3], fwd[3];
    double kx, ky;          /* ndc per unit of view-space x, y (at depth 1 for perspective) */
};

eng_result eng_shadow_create(const eng_shadow_desc *d, eng_shadow **out, eng_error *err)
{
    if (!d || !out)
        return eng_fail(err, ENG_ERR_PARAM, "eng_shadow_create: desc or out is NULL");
    *out = NULL;
    eng_result res = eng_camera_check(&d->camera, err);
    if (res)
        return res;
    eng_shadow *s = calloc(1, sizeof *s);
    if (!s)
        return eng_fail(err, ENG_ERR_ALLOC, "out of memory for a shadow map");
    eng_raster_desc rd = { .w = d->w, .h = d->h, .tile = d->tile, .cull = d->cull };
    res = eng_raster_create(&rd, &s->r, err);
    if (res) {
        free(s);
        return res;
    }
    s->cam = d->camera;
    s->w = d->w;
    s->h = d->h;
    s->depth = malloc((size_t)d->w * d->h * sizeof *s->depth);
    if (!s->depth) {
        eng_shadow_destroy(s);
        return eng_fail(err, ENG_ERR_ALLOC, "out of memory for a %d x %d shadow map", d->w, d->h);
    }
    for (size_t k = 0; k < (size_t)d->w * d->h; k++)
        s->depth[k] = INFINITY;
    eng_camera_basis(&s->cam, s->right, s->up, s->fwd);
    if (s->cam.proj == ENG_PROJ_ORTHO) {
        s->kx = 2 / s->cam.sx;
        s->ky = 2 / s->cam.sy;
    } else {
        double aspect = s->cam.aspect > 0 ? s->cam.aspect : (double)d->w / d->h;
        double t = tan(0.5 * s->cam.fovy);
        s->kx = 1 / (t * aspect);
        s->ky = 1 / t;
    }
    *out = s;
    return ENG_OK;
}

void eng_shadow_destroy(eng_shadow *s)
{
    if (!s)
        return;
    eng_raster_destroy(s->r);
    free(s->depth);
    free(s);
}

eng_result eng_shadow_render(eng_shadow *s, const eng_mesh *const *meshes, int n, eng_error *err)
{
    if (!s || (n > 0 && !meshes) || n < 0)
        return eng_fail(err, ENG_ERR_PARAM, "eng_shadow_render: NULL map or meshes, or n = %d", n);
    s->rendered = 0;
    eng_result res = eng_raster_begin(s->r, &s->cam, err);
    for (int i = 0; i < n && !res; i++)
        res = eng_raster_draw(s->r, meshes[i], err);
    if (!res)
        res = eng_raster_depth(s->r, s->depth, err);
    s->rendered = res == ENG_OK;
    return res;
}

eng_shadow_hit eng_shadow_query(const eng_shadow *s, const double p[3], double bias)
{
    if (!s || !s->rendered || !eng_finite3(p))
        return ENG_SHADOW_OUTSIDE;
    double d[3];
    eng_sub3(p, s->cam.eye, d);
    double X = eng_dot3(s->right, d), Y = eng_dot3(s->up, d), Z = eng_dot3(s->fwd, d);
    if (!(Z >= s->cam.znear && Z <= s->cam.zfar))
        return ENG_SHADOW_OUTSIDE;
    double nx = X * s->kx, ny = Y * s->ky;
    if (s->cam.proj == ENG_PROJ_PERSPECTIVE)
        nx /= Z, ny /= Z;
    double px = (nx * 0.5 + 0.5) * s->w, py = (0.5 - ny * 0.5) * s->h;
    if (!(px >= 0 && px < s->w && py >= 0 && py < s->h))
        return ENG_SHADOW_OUTSIDE;
    int i = (int)px, j = (int)py;
    if (i >= s->w) i = s->w - 1;    /* px just below w can round up */
    if (j >= s->h) j = s->h - 1;
    float m = s->depth[(size_t)j * s->w + i];
    return Z > (double)m + bias ? ENG_SHADOW_OCCLUDED : ENG_SHADOW_VISIBLE;
}

int eng_shadow_visible(const eng_shadow *s, const double p[3], double bias)
{
    return eng_shadow_query(s, p, bias) != ENG_SHADOW_OCCLUDED;
}

const float *eng_shadow_get_depth(const eng_shadow *s, int *w, int *h)
{
    if (!s)
        return NULL;
    if (w) *w = s->w;
    if (h) *h = s->h;
    return s->depth;
}

const eng_camera *eng_shadow_get_camera(const eng_shadow *s)
{
    return s ? &s->cam : NULL;
}
