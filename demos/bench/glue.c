/* glue.c - the bench's copies of engine and optics internals, one small
 * function each, until the public API that replaces them lands (issue 9,
 * "one path from the G-buffer to the gather"). Above each: the call that
 * will replace its body. Nothing else in demos/bench may copy engine or
 * optics internals: add it here, with its replacement named. */
#include "bench.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* Replaced by eng_renderer_create, which makes and keeps the scene's meshes
 * (engine/eng_scene.h); a copy of eng_frame.c's make_mesh. */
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

/* G-buffer of an engine scene at w x h and the given time with the engine's
 * rasteriser; the caller destroys it. Replaced by an eng_renderer made once
 * per scene (eng_renderer_create / eng_renderer_destroy) and, per frame,
 * eng_renderer_gbuffer(r, es, &gb, &err) with es->render.w, h = w, h and
 * es->time = time: that G-buffer then belongs to the renderer, so the
 * callers' eng_gbuffer_destroy go, and meshes stop being rebuilt each call. */
eng_gbuffer *glue_gbuffer(const eng_scene *es, int w, int h, double time)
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

/* Irradiance of the scene's ambient and diffuse point lights at p with unit
 * normal n, as eng_frame.c shades. Replaced by eng_shade_direct(s, p, n, e)
 * (engine/eng_scene.h), the same signature. */
void glue_shade_direct(const eng_scene *s, const double p[3], const double n[3], double e[3])
{
    for (int q = 0; q < 3; q++) e[q] = s->ambient[q];
    for (int L = 0; L < s->nlights; L++) {
        double d[3] = {s->lights[L].pos[0] - p[0], s->lights[L].pos[1] - p[1], s->lights[L].pos[2] - p[2]};
        double r2 = dot3(d, d), c = dot3(d, n) / sqrt(r2);
        if (c > 0)
            for (int q = 0; q < 3; q++) e[q] += s->lights[L].power[q] * c / r2;
    }
}

/* The occluder's frame and beam of an engine scene (the bench's copy of
 * eng_frame.c's beam). Replaced by an alf_effect made once per scene from
 * its occluder, source and spectrum (alf_effect_create, alf/alf_effect.h;
 * beam_lobes 0 is the same 10 lambda / opening). The engine's test has since
 * centred the beam on the openings' support (its cen): where an occluder's
 * openings are off its origin the lit receivers will differ, so compare the
 * scenes' receiver counts (stderr) when replacing. */
void glue_beam_make(const eng_scene *es, beam *b)
{
    alf_error ae;
    bench_source_local sl;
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
    glue_source_local(&es->occluder, &es->source, &sl, &ae);
    b->zs = sl.zs;
    b->th0[0] = sl.th0[0], b->th0[1] = sl.th0[1];
}

/* 1 when world point w is inside the beam; local gets it in the occluder
 * frame either way (the bench's gathers take local coordinates). Replaced
 * by alf_effect_in_beam(e, w) (alf/alf_effect.h) for the test; local then
 * from the occluder frame that alf_occluder_frame gives (public already). */
int glue_beam_test(const beam *b, const double w[3], double local[3])
{
    double d[3] = {w[0] - b->o[0], w[1] - b->o[1], w[2] - b->o[2]};
    local[0] = dot3(d, b->u), local[1] = dot3(d, b->v), local[2] = dot3(d, b->n);
    if (!(local[2] > 0)) return 0;
    for (int k = 0; k < 2; k++) {
        double grow = b->zs > 0 ? 1 + local[2] / b->zs : 1;
        if (fabs(local[k] - b->th0[k] * local[2]) > b->half[k] * grow + local[2] * b->spread[k]) return 0;
    }
    return 1;
}

/* The source in the occluder frame: a plane wave's direction slopes, or a
 * point's position and the slopes from it through the origin; for the
 * peers' light (scene_optics) and the beam (glue_beam_make), which had a
 * copy each. Replaced by alf_source_local(occ, src, dest, err) (alf/alf.h),
 * whose alf_source_local has these fields. */
alf_result glue_source_local(const alf_occluder *occ, const alf_source *src, bench_source_local *dest,
                             alf_error *err)
{
    double u[3], v[3], n[3];
    memset(dest, 0, sizeof *dest);
    alf_result r = alf_occluder_frame(occ, u, v, n, err);
    if (r) return r;
    if (src->kind == ALF_SOURCE_PLANE) {
        double dz = dot3(src->dir, n);
        dest->th0[0] = dot3(src->dir, u) / dz;
        dest->th0[1] = dot3(src->dir, v) / dz;
        return ALF_OK;
    }
    double d[3] = {src->pos[0] - occ->origin[0], src->pos[1] - occ->origin[1], src->pos[2] - occ->origin[2]};
    dest->point = 1;
    dest->xs[0] = dot3(d, u);
    dest->xs[1] = dot3(d, v);
    dest->zs = -dot3(d, n);
    dest->th0[0] = -dest->xs[0] / dest->zs;
    dest->th0[1] = -dest->xs[1] / dest->zs;
    return ALF_OK;
}
