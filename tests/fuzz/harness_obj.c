/* harness_obj.c - Wavefront OBJ text (engine/eng_obj.c) from any bytes,
 * through eng_mesh_parse_obj, and an accepted mesh through the rasteriser
 * (eng_raster, a 16 x 16 G-buffer from a perspective and an orthographic
 * camera): vertices anywhere a finite double reaches. Properties: a rejected
 * file gives a message naming the file and no mesh; an accepted mesh passes
 * eng_mesh_validate, draws without error, and every covered pixel has a
 * finite position, normal and depth. */
#include "fuzz.h"
#include "eng.h"
#include <math.h>
#include <string.h>

static int raster(eng_mesh *m, int ortho)
{
    static const double eye[3] = {0.3, 0.2, 3}, at[3] = {0, 0, 0}, up[3] = {0, 1, 0};
    eng_camera c = ortho ? eng_camera_ortho(eye, at, up, 4, 4, 0.1, 10) : eng_camera_look_at(eye, at, up, 1.0, 0.1, 10);
    eng_raster_desc d = {.w = 16, .h = 16, .tile = 8, .cull = ortho ? ENG_CULL_BACK : ENG_CULL_NONE};
    eng_raster *r = NULL;
    eng_gbuffer *gb = NULL;
    eng_error e;
    int bad = 0;
    if (eng_raster_create(&d, &r, &e) || eng_gbuffer_create(16, 16, &gb, &e))
        bad = fuzz_fail("obj", "raster set-up: %s", e.msg);
    else if (eng_raster_begin(r, &c, &e) || eng_raster_draw(r, m, &e) || eng_raster_gbuffer(r, gb, &e))
        bad = fuzz_fail("obj", "a valid mesh (%d vertices, %d triangles) does not draw: %s", m->nv, m->nt, e.msg);
    else
        for (int k = 0; k < 256 && !bad; k++) {
            if (gb->id[k] < 0) continue;
            int ok = isfinite(gb->depth[k]);
            for (int i = 0; i < 3; i++) ok &= isfinite(gb->pos[3 * k + i]) && isfinite(gb->normal[3 * k + i]);
            if (!ok) bad = fuzz_fail("obj", "pixel %d covered with a non-finite position, normal or depth", k);
        }
    eng_gbuffer_destroy(gb);
    eng_raster_destroy(r);
    return bad;
}

int fuzz_obj(const uint8_t *data, size_t size)
{
    eng_mesh *m = NULL;
    eng_error e;
    memset(&e, 0, sizeof e);
    eng_result r = eng_mesh_parse_obj((const char *)data, size, "fuzz.obj", &m, &e);
    int bad = 0;
    if (r) {
        if (!e.msg[0] || !strstr(e.msg, "fuzz.obj"))
            bad = fuzz_fail("obj", "rejected (%s) without a message naming the file: '%s'", eng_result_str(r), e.msg);
        if (m) bad = fuzz_fail("obj", "rejected, but a mesh was returned");
        return bad;
    }
    if (!m) return fuzz_fail("obj", "accepted without a mesh");
    if (eng_mesh_validate(m, &e)) bad = fuzz_fail("obj", "accepted, but eng_mesh_validate says: %s", e.msg);
    else if (m->nt <= 4096) bad = raster(m, 0) || raster(m, 1);
    eng_mesh_destroy(m);
    return bad;
}
