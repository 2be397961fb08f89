/* test_scenefile.c - scene files (engine/eng_scenefile.c): unit conversion
 * against hand-computed SI values, "base" overrides that change only their
 * own section, one bad file per error class with the exact line and key the
 * message must name, jansson's syntax-error lines, the shipped
 * assets/scenes/NAME.json equal to the built-ins field by field, and a fuzz
 * of truncations and wrong types that must fail cleanly.
 *
 * Run from the repository root (as `make test` does), or pass it as argv[1].
 * Temporary files go to build/test_scenefile/. */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif
#include "check.h"
#include "eng_scene.h"

#include <errno.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define PI 3.14159265358979323846
#define DIR "build/test_scenefile"

static const char *root = ".";

static void die(const char *what, const char *msg)
{
    printf("FATAL %s: %s\n", what, msg ? msg : "");
    exit(2);
}

static void write_text(const char *path, const char *text, size_t n)
{
    FILE *fp = fopen(path, "wb");
    if (!fp || fwrite(text, 1, n, fp) != n || fclose(fp)) die("write", path);
}

/* Writes DIR/name and loads it. */
static eng_result load_text(const char *name, const char *text, eng_scene *s, eng_error *err, char *path, size_t pn)
{
    snprintf(path, pn, DIR "/%s", name);
    write_text(path, text, strlen(text));
    memset(err, 0, sizeof *err);
    return eng_scene_load(path, s, err);
}

/* ------------------------------------------------------- scene compare */

typedef struct diff {
    double rel;
    int n;
    char names[2048];
} diff;

static void d_add(diff *d, const char *name)
{
    size_t l = strlen(d->names);
    if (d->n++ < 40) snprintf(d->names + l, sizeof d->names - l, "%s%s", l ? " " : "", name);
}

static void d_num(diff *d, const char *name, double a, double b)
{
    if (a == b) return;
    double m = fabs(a) > fabs(b) ? fabs(a) : fabs(b);
    if (!(fabs(a - b) <= d->rel * m)) d_add(d, name);
}

static void d_int(diff *d, const char *name, long a, long b)
{
    if (a != b) d_add(d, name);
}

static void d_vec(diff *d, const char *name, const double *a, const double *b, int n)
{
    char q[96];
    for (int i = 0; i < n; i++) {
        snprintf(q, sizeof q, "%s[%d]", name, i);
        d_num(d, q, a[i], b[i]);
    }
}

static void d_tx(diff *d, const char *p, const alf_tx_desc *a, const alf_tx_desc *b)
{
    char q[96];
#define TXN(f) (snprintf(q, sizeof q, "%s.%s", p, #f), d_num(d, q, a->f, b->f))
    snprintf(q, sizeof q, "%s.kind", p), d_int(d, q, a->kind, b->kind);
    snprintf(q, sizeof q, "%s.count", p), d_int(d, q, a->count, b->count);
    TXN(width), TXN(separation), TXN(pitch), TXN(duty), TXN(modulation), TXN(focal), TXN(center);
#undef TXN
}

/* Every field of eng_scene; names of those differing by more than rel go to d. */
static void scene_diff(const eng_scene *a, const eng_scene *b, diff *d)
{
    char q[96];
    if (strcmp(a->name, b->name)) d_add(d, "name");
    const eng_camera *ca = &a->camera, *cb = &b->camera;
    d_int(d, "camera.proj", ca->proj, cb->proj);
    d_vec(d, "camera.eye", ca->eye, cb->eye, 3);
    d_vec(d, "camera.target", ca->target, cb->target, 3);
    d_vec(d, "camera.up", ca->up, cb->up, 3);
    d_num(d, "camera.fovy", ca->fovy, cb->fovy);
    d_num(d, "camera.aspect", ca->aspect, cb->aspect);
    d_num(d, "camera.sx", ca->sx, cb->sx);
    d_num(d, "camera.sy", ca->sy, cb->sy);
    d_num(d, "camera.znear", ca->znear, cb->znear);
    d_num(d, "camera.zfar", ca->zfar, cb->zfar);
    d_int(d, "planar_screen", a->planar_screen, b->planar_screen);
    d_vec(d, "screen", a->screen, b->screen, 2);
    d_int(d, "nmeshes", a->nmeshes, b->nmeshes);
    for (int i = 0; i < a->nmeshes && i < b->nmeshes && i < ENG_SCENE_MAX_MESHES; i++) {
        const eng_mesh_spec *ma = &a->meshes[i], *mb = &b->meshes[i];
#define MN(f) (snprintf(q, sizeof q, "meshes[%d]." #f, i), d_num(d, q, ma->f, mb->f))
#define MI(f) (snprintf(q, sizeof q, "meshes[%d]." #f, i), d_int(d, q, ma->f, mb->f))
#define MV(f, n) (snprintf(q, sizeof q, "meshes[%d]." #f, i), d_vec(d, q, ma->f, mb->f, n))
        MI(kind);
        MV(plane.centre, 3), MV(plane.u, 3), MV(plane.v, 3), MN(plane.size_u), MN(plane.size_v);
        MI(plane.div_u), MI(plane.div_v);
        MV(box.centre, 3), MV(box.size, 3), MI(box.div), MI(box.inward);
        MV(wavy.centre, 3), MV(wavy.u, 3), MV(wavy.v, 3), MN(wavy.size_u), MN(wavy.size_v);
        MI(wavy.res), MI(wavy.nwaves);
        for (int k = 0; k < ENG_WAVY_MAX_WAVES; k++) {
            const eng_wave *wa = &ma->wavy.waves[k], *wb = &mb->wavy.waves[k];
            snprintf(q, sizeof q, "meshes[%d].wavy.waves[%d].amp", i, k), d_num(d, q, wa->amp, wb->amp);
            snprintf(q, sizeof q, "meshes[%d].wavy.waves[%d].kx", i, k), d_num(d, q, wa->kx, wb->kx);
            snprintf(q, sizeof q, "meshes[%d].wavy.waves[%d].ky", i, k), d_num(d, q, wa->ky, wb->ky);
            snprintf(q, sizeof q, "meshes[%d].wavy.waves[%d].omega", i, k), d_num(d, q, wa->omega, wb->omega);
            snprintf(q, sizeof q, "meshes[%d].wavy.waves[%d].phase", i, k), d_num(d, q, wa->phase, wb->phase);
        }
        snprintf(q, sizeof q, "meshes[%d].obj_path", i);
        if (strcmp(ma->obj_path, mb->obj_path)) d_add(d, q);
        MN(obj_scale), MV(obj_offset, 3);
        for (int c = 0; c < 3; c++) {
            snprintf(q, sizeof q, "meshes[%d].albedo[%d]", i, c);
            if (ma->albedo[c] != mb->albedo[c]) d_add(d, q);   /* floats: written to round-trip exactly */
        }
#undef MN
#undef MI
#undef MV
    }
    d_int(d, "nlights", a->nlights, b->nlights);
    for (int i = 0; i < a->nlights && i < b->nlights && i < ENG_SCENE_MAX_LIGHTS; i++) {
        snprintf(q, sizeof q, "lights[%d].pos", i), d_vec(d, q, a->lights[i].pos, b->lights[i].pos, 3);
        snprintf(q, sizeof q, "lights[%d].power", i), d_vec(d, q, a->lights[i].power, b->lights[i].power, 3);
        snprintf(q, sizeof q, "lights[%d].visible", i), d_int(d, q, a->lights[i].visible, b->lights[i].visible);
    }
    d_vec(d, "ambient", a->ambient, b->ambient, 3);
    d_int(d, "has_occluder", a->has_occluder, b->has_occluder);
    d_vec(d, "occluder.origin", a->occluder.origin, b->occluder.origin, 3);
    d_vec(d, "occluder.u", a->occluder.u, b->occluder.u, 3);
    d_vec(d, "occluder.v", a->occluder.v, b->occluder.v, 3);
    d_tx(d, "occluder.x", &a->occluder.x, &b->occluder.x);
    d_tx(d, "occluder.y", &a->occluder.y, &b->occluder.y);
    d_int(d, "source.kind", a->source.kind, b->source.kind);
    d_vec(d, "source.dir", a->source.dir, b->source.dir, 3);
    d_vec(d, "source.pos", a->source.pos, b->source.pos, 3);
    d_num(d, "source_scale", a->source_scale, b->source_scale);
    d_int(d, "spectrum.n", a->spectrum.n, b->spectrum.n);
    d_int(d, "spectrum_auto", a->spectrum_auto, b->spectrum_auto);
    for (int i = 0; i < a->spectrum.n && i < b->spectrum.n && i < ALF_MAX_WAVELENGTHS; i++) {
        snprintf(q, sizeof q, "spectrum.lambda[%d]", i), d_num(d, q, a->spectrum.lambda[i], b->spectrum.lambda[i]);
        snprintf(q, sizeof q, "spectrum.weight[%d]", i), d_vec(d, q, a->spectrum.weight[i], b->spectrum.weight[i], 3);
    }
    d_int(d, "shading", a->shading, b->shading);
    d_num(d, "focal", a->focal, b->focal);
    d_num(d, "pixel_pitch", a->pixel_pitch, b->pixel_pitch);
    d_num(d, "time", a->time, b->time);
    d_int(d, "shadows", a->shadows, b->shadows);
    const eng_render_settings *ra = &a->render, *rb = &b->render;
    d_int(d, "render.w", ra->w, rb->w), d_int(d, "render.h", ra->h, rb->h);
    d_int(d, "render.method", ra->method, rb->method), d_int(d, "render.samples", ra->samples, rb->samples);
    d_num(d, "render.tol", ra->tol, rb->tol), d_num(d, "render.exposure", ra->exposure, rb->exposure);
    d_int(d, "render.tonemap", ra->tonemap, rb->tonemap);
    d_num(d, "render.log_range", ra->log_range, rb->log_range), d_int(d, "render.tile", ra->tile, rb->tile);
}

/* ------------------------------------------------------ valid files */

static const char *full_a =
    "{\n"
    "  \"name\": \"full a\",\n"
    "  \"camera\": {\"projection\": \"perspective\", \"eye_mm\": [10, 20, 300], \"target_mm\": [0, -5, 0],\n"
    "             \"up\": [0, 1, 0], \"fovy_deg\": 90, \"aspect\": 1.5, \"znear_mm\": 0.5, \"zfar_mm\": 2500},\n"
    "  \"meshes\": [\n"
    "    {\"type\": \"plane\", \"centre_mm\": [1, 2, 3], \"u\": [1, 0, 0], \"v\": [0, 0, 1], \"size_mm\": [200, 100],\n"
    "     \"div\": [3, 7], \"albedo\": [0.25, 0.5, 1]},\n"
    "    {\"type\": \"box\", \"centre_mm\": [0, 10, 0], \"size_mm\": [20, 30, 40], \"div\": 5},\n"
    "    {\"type\": \"room\", \"centre_mm\": [0, 20, 0], \"size_mm\": [40, 40, 40]},\n"
    "    {\"type\": \"wavy\", \"centre_mm\": [0, -1, 0], \"size_mm\": [150, 120], \"res\": 64,\n"
    "     \"waves\": [{\"amp_mm\": 2, \"k_rad_per_mm\": [0.1, -0.05], \"omega\": 3, \"phase_deg\": 180},\n"
    "               {\"amp_mm\": 0.5, \"k_rad_per_mm\": [0, 0.2]}]},\n"
    "    {\"type\": \"obj\", \"path\": \"bunny.obj\", \"scale_mm\": 25, \"offset_mm\": [0, 0, -7]}\n"
    "  ],\n"
    "  \"lights\": [{\"position_mm\": [-10, 35, 15], \"power\": [0.5, 0.25, 0], \"visible\": true},\n"
    "             {\"position_mm\": [0, 0, 0], \"power\": [1, 1, 1]}],\n"
    "  \"ambient\": [0.01, 0.02, 0.03],\n"
    "  \"occluder\": {\"origin_mm\": [0, 1000, 0], \"u\": [1, 0, 0], \"v\": [0, 0, 1],\n"
    "               \"x\": {\"type\": \"slits\", \"width_mm\": 0.035, \"count\": 2, \"separation_mm\": 0.2, \"center_mm\": 0.01},\n"
    "               \"y\": {\"type\": \"bin_grating\", \"width_mm\": 2, \"pitch_mm\": 0.1, \"duty\": 0.5}},\n"
    "  \"source\": {\"type\": \"plane\", \"direction\": [0, -1, 0], \"scale\": 2.5},\n"
    "  \"wavelengths\": {\"count\": 7, \"from_nm\": 380, \"to_nm\": 780},\n"
    "  \"shading\": {\"type\": \"fabric\", \"pixel_pitch_um\": 4.5},\n"
    "  \"time\": 1.25,\n"
    "  \"shadows\": true,\n"
    "  \"render\": {\"width\": 320, \"height\": 200, \"method\": \"brute\", \"samples\": 300, \"tol\": 0.001,\n"
    "             \"exposure\": 2, \"tonemap\": \"log\", \"log_range\": 5, \"tile\": 32}\n"
    "}\n";

static const char *full_b =
    "{\"name\": \"full b\",\n"
    " \"screen\": {\"size_mm\": [0.064, 0.048], \"centre_mm\": [0, 0, 18], \"normal\": [0, 0, 1], \"up\": [0, 1, 0]},\n"
    " \"meshes\": [{\"type\": \"plane\", \"centre_mm\": [0, 0, 18], \"size_mm\": [0.064, 0.048]}],\n"
    " \"occluder\": {\"origin_mm\": [0, 0, 0], \"u\": [1, 0, 0], \"v\": [0, 1, 0],\n"
    "              \"x\": {\"type\": \"sin_grating\", \"width_mm\": 3, \"pitch_mm\": 0.25, \"modulation\": 0.75},\n"
    "              \"y\": {\"type\": \"pinholes\", \"separation_mm\": 0.4}},\n"
    " \"source\": {\"type\": \"point\", \"position_mm\": [0, 0, -500]},\n"
    " \"wavelengths\": {\"nm\": 633},\n"
    " \"shading\": {\"type\": \"lens_edge\", \"focal_mm\": 18, \"pixel_pitch_um\": 0.125}\n"
    "}\n";

static const char *full_c =
    "{\"camera\": {\"projection\": \"ortho\", \"eye_mm\": [0, 0, 100], \"target_mm\": [0, 0, 0],\n"
    "             \"size_mm\": [30, 20], \"znear_mm\": -5, \"zfar_mm\": 200},\n"
    " \"meshes\": [], \"wavelengths\": {\"nm\": 500}, \"shading\": \"surface\",\n"
    " \"occluder\": {\"origin_mm\": [0, 0, 50], \"u\": [0, 1, 0], \"v\": [1, 0, 0],\n"
    "              \"x\": {\"type\": \"lens\", \"width_mm\": 5, \"focal_mm\": 40}, \"y\": {\"type\": \"open\"}},\n"
    " \"source\": {\"type\": \"plane\", \"direction\": [0, 0, -1]},\n"
    " \"render\": {\"exposure\": \"auto\", \"samples\": \"auto\"}}\n";

static void test_units(void)
{
    eng_scene s;
    eng_error err;
    char path[256];
    eng_result r = load_text("full_a.json", full_a, &s, &err, path, sizeof path);
    check_true("full_a loads", r == ENG_OK, err.msg);
    if (r) return;
    check_true("name", !strcmp(s.name, "full a"), s.name);
    check_near("slit width_mm 0.035 -> 3.5e-5 m", s.occluder.x.width, 3.5e-5, 1e-18);
    check_near("slit separation_mm 0.2 -> 2e-4 m", s.occluder.x.separation, 2e-4, 1e-18);
    check_near("slit center_mm 0.01 -> 1e-5 m", s.occluder.x.center, 1e-5, 1e-19);
    check_true("slit count 2, kind slits", s.occluder.x.count == 2 && s.occluder.x.kind == ALF_TX_SLITS, "");
    check_true("y bin_grating", s.occluder.y.kind == ALF_TX_BIN_GRATING, "");
    check_near("grating pitch_mm 0.1 -> 1e-4 m", s.occluder.y.pitch, 1e-4, 1e-19);
    check_near("grating duty 0.5 (no unit)", s.occluder.y.duty, 0.5, 0);
    check_near("occluder origin_mm y 1000 -> 1 m", s.occluder.origin[1], 1.0, 1e-15);
    check_near("fovy_deg 90 -> pi/2 rad", s.camera.fovy, PI / 2, 1e-15);
    check_near("aspect 1.5 (no unit)", s.camera.aspect, 1.5, 0);
    check_near("camera eye_mm z 300 -> 0.3 m", s.camera.eye[2], 0.3, 1e-16);
    check_near("camera target_mm y -5 -> -5e-3 m", s.camera.target[1], -5e-3, 1e-18);
    check_near("znear_mm 0.5 -> 5e-4 m", s.camera.znear, 5e-4, 1e-19);
    check_near("zfar_mm 2500 -> 2.5 m", s.camera.zfar, 2.5, 1e-15);
    check_true("camera, not a planar screen", s.camera.proj == ENG_PROJ_PERSPECTIVE && !s.planar_screen, "");
    check_true("5 meshes of the 5 kinds",
               s.nmeshes == 5 && s.meshes[0].kind == ENG_MESH_PLANE && s.meshes[1].kind == ENG_MESH_BOX &&
                   s.meshes[2].kind == ENG_MESH_ROOM && s.meshes[3].kind == ENG_MESH_WAVY &&
                   s.meshes[4].kind == ENG_MESH_OBJ, "");
    check_near("plane size_mm 200 -> size_u 0.2 m", s.meshes[0].plane.size_u, 0.2, 1e-16);
    check_near("plane size_mm 100 -> size_v 0.1 m", s.meshes[0].plane.size_v, 0.1, 1e-16);
    check_true("plane div [3, 7]", s.meshes[0].plane.div_u == 3 && s.meshes[0].plane.div_v == 7, "");
    check_true("plane v [0, 0, 1] as given", s.meshes[0].plane.v[2] == 1 && s.meshes[0].plane.v[1] == 0, "");
    check_true("plane albedo [0.25, 0.5, 1]",
               s.meshes[0].albedo[0] == 0.25f && s.meshes[0].albedo[1] == 0.5f && s.meshes[0].albedo[2] == 1.0f, "");
    check_true("albedo absent -> 0.8 (eng_mesh's default)", s.meshes[1].albedo[1] == 0.8f, "");
    check_near("box size_mm 30 -> 0.03 m", s.meshes[1].box.size[1], 0.03, 1e-17);
    check_true("box div 5, room div absent 0", s.meshes[1].box.div == 5 && s.meshes[2].box.div == 0, "");
    check_near("wavy size_mm 120 -> size_v 0.12 m", s.meshes[3].wavy.size_v, 0.12, 1e-16);
    check_true("wavy res 64, 2 waves", s.meshes[3].wavy.res == 64 && s.meshes[3].wavy.nwaves == 2, "");
    check_near("wave amp_mm 2 -> 2e-3 m", s.meshes[3].wavy.waves[0].amp, 2e-3, 1e-18);
    check_near("wave k_rad_per_mm 0.1 -> kx 100 rad/m", s.meshes[3].wavy.waves[0].kx, 100, 1e-12);
    check_near("wave k_rad_per_mm -0.05 -> ky -50 rad/m", s.meshes[3].wavy.waves[0].ky, -50, 1e-12);
    check_near("wave omega 3 rad/s", s.meshes[3].wavy.waves[0].omega, 3, 0);
    check_near("wave phase_deg 180 -> pi", s.meshes[3].wavy.waves[0].phase, PI, 1e-15);
    check_near("wave phase absent -> 0", s.meshes[3].wavy.waves[1].phase, 0, 0);
    check_true("obj path relative to the scene file", !strcmp(s.meshes[4].obj_path, DIR "/bunny.obj"),
               s.meshes[4].obj_path);
    check_near("obj scale_mm 25 -> 0.025 m per unit", s.meshes[4].obj_scale, 0.025, 1e-17);
    check_near("obj offset_mm -7 -> -7e-3 m", s.meshes[4].obj_offset[2], -7e-3, 1e-18);
    check_true("2 lights", s.nlights == 2, "");
    check_near("light position_mm x -10 -> -0.01 m", s.lights[0].pos[0], -0.01, 1e-17);
    check_near("light power (no unit)", s.lights[0].power[1], 0.25, 0);
    check_true("light visible true, absent false", s.lights[0].visible == 1 && s.lights[1].visible == 0, "");
    check_near("ambient [2] 0.03", s.ambient[2], 0.03, 0);
    check_true("plane source along -y", s.source.kind == ALF_SOURCE_PLANE && s.source.dir[1] == -1, "");
    check_near("source scale 2.5", s.source_scale, 2.5, 0);
    alf_spectrum ref;
    alf_spectrum_make(&ref, 7, 380, 780, NULL);
    double dl = 0;
    for (int i = 0; i < 7; i++) dl += fabs(s.spectrum.lambda[i] - ref.lambda[i]) + fabs(s.spectrum.weight[i][0] - ref.weight[i][0]);
    check_true("7 wavelengths", s.spectrum.n == 7, "");
    check_near("band 380..780 nm = alf_spectrum_make(7, 380, 780)", dl, 0, 0);
    check_near("first bin centre 380 + 400/14 nm", s.spectrum.lambda[0], (380 + 400.0 / 14) * 1e-9, 1e-20);
    check_true("shading fabric", s.shading == ENG_SHADE_FABRIC, "");
    check_near("pixel_pitch_um 4.5 -> 4.5e-6 m", s.pixel_pitch, 4.5e-6, 1e-21);
    check_near("time 1.25 s", s.time, 1.25, 0);
    check_true("shadows true", s.shadows == 1, "");
    check_true("render 320x200 brute log tile 32",
               s.render.w == 320 && s.render.h == 200 && s.render.method == ALF_METHOD_BRUTE &&
                   s.render.tonemap == ENG_TONE_LOG && s.render.tile == 32 && s.render.samples == 300, "");
    check_true("render tol 1e-3 exposure 2 log_range 5",
               s.render.tol == 0.001 && s.render.exposure == 2 && s.render.log_range == 5, "");

    r = load_text("full_b.json", full_b, &s, &err, path, sizeof path);
    check_true("full_b loads", r == ENG_OK, err.msg);
    if (!r) {
        double c[3] = { 0, 0, 0.018 }, n[3] = { 0, 0, 1 }, up[3] = { 0, 1, 0 };
        eng_camera cam = eng_camera_screen(c, n, up, 6.4e-5, 4.8e-5);
        eng_scene t = s;
        t.camera = cam;
        diff d = { .rel = 1e-15 };
        scene_diff(&s, &t, &d);
        check_true("screen -> camera = eng_camera_screen(centre, normal, up, size)", d.n == 0, d.names);
        check_true("screen -> planar_screen 1, ortho", s.planar_screen == 1 && s.camera.proj == ENG_PROJ_ORTHO, "");
        check_near("screen size_mm 0.048 -> 4.8e-5 m", s.screen[1], 4.8e-5, 1e-19);
        check_true("sin_grating x, pinholes y",
                   s.occluder.x.kind == ALF_TX_SIN_GRATING && s.occluder.y.kind == ALF_TX_PINHOLES, "");
        check_near("modulation 0.75", s.occluder.x.modulation, 0.75, 0);
        check_near("pinhole separation_mm 0.4 -> 4e-4 m", s.occluder.y.separation, 4e-4, 1e-19);
        check_near("point source position_mm -500 -> -0.5 m", s.source.pos[2], -0.5, 1e-16);
        check_near("source scale absent -> 1", s.source_scale, 1, 0);
        check_near("one wavelength nm 633 -> 633e-9 m", s.spectrum.lambda[0], 633e-9, 1e-22);
        check_true("one wavelength, grey weight", s.spectrum.n == 1 && s.spectrum.weight[0][1] == 1, "");
        check_near("lens_edge focal_mm 18 -> 0.018 m", s.focal, 0.018, 1e-17);
        check_near("pixel_pitch_um 0.125 -> 1.25e-7 m", s.pixel_pitch, 1.25e-7, 1e-22);
        check_true("no render section: the built-ins' 512x512 table",
                   s.render.w == 512 && s.render.h == 512 && s.render.method == ALF_METHOD_TABLE, "");
        check_true("plane u, v, div absent -> 0 (their defaults)",
                   s.meshes[0].plane.u[0] == 0 && s.meshes[0].plane.div_u == 0, "");
    }
    r = load_text("full_c.json", full_c, &s, &err, path, sizeof path);
    check_true("full_c loads", r == ENG_OK, err.msg);
    if (!r) {
        check_true("ortho camera", s.camera.proj == ENG_PROJ_ORTHO && s.camera.fovy == 0, "");
        check_near("ortho size_mm 30 -> sx 0.03 m", s.camera.sx, 0.03, 1e-17);
        check_near("ortho znear_mm -5 -> -5e-3 m (allowed)", s.camera.znear, -5e-3, 1e-18);
        check_true("no name -> the file's stem", !strcmp(s.name, "full_c"), s.name);
        check_true("lens x, open y", s.occluder.x.kind == ALF_TX_LENS && s.occluder.y.kind == ALF_TX_OPEN, "");
        check_near("lens focal_mm 40 -> 0.04 m", s.occluder.x.focal, 0.04, 1e-17);
        check_true("no meshes, no lights", s.nmeshes == 0 && s.nlights == 0, "");
        check_true("exposure, samples \"auto\" -> 0", s.render.exposure == 0 && s.render.samples == 0, "");
    }
}

/* ------------------------------------------------------ base overrides */

static void test_base(void)
{
    eng_scene s, ref;
    eng_error err;
    char path[256];
    static const char *const names[] = { "young", "box" };
    for (int i = 0; i < 2; i++) {
        if (eng_scene_builtin(names[i], NULL, &ref, &err)) die("builtin", err.msg);
        char text[256], what[96];
        snprintf(text, sizeof text, "{\"base\": \"%s\",\n \"ambient\": [0.1, 0.2, 0.3]}\n", names[i]);
        eng_result r = load_text("base_ambient.json", text, &s, &err, path, sizeof path);
        snprintf(what, sizeof what, "base %s + ambient loads", names[i]);
        check_true(what, r == ENG_OK, err.msg);
        if (r) continue;
        diff d = { .rel = 0 };
        scene_diff(&s, &ref, &d);
        snprintf(what, sizeof what, "base %s + ambient: differs in ambient[0..2] only", names[i]);
        check_true(what, d.n == 3 && !strcmp(d.names, "ambient[0] ambient[1] ambient[2]"), d.names);
        check_near("overridden ambient[1]", s.ambient[1], 0.2, 0);
    }

    if (eng_scene_builtin("young", NULL, &ref, &err)) die("builtin", err.msg);
    const char *occ =
        "{\"base\": \"young\", \"name\": \"young wide\",\n"
        " \"occluder\": {\"origin_mm\": [0, 0, 0], \"u\": [1, 0, 0], \"v\": [0, 1, 0],\n"
        "  \"x\": {\"type\": \"slits\", \"width_mm\": 0.05, \"count\": 2, \"separation_mm\": 0.2},\n"
        "  \"y\": {\"type\": \"slits\", \"width_mm\": 0.035}}}\n";
    eng_result r = load_text("base_occluder.json", occ, &s, &err, path, sizeof path);
    check_true("base young + occluder + name loads", r == ENG_OK, err.msg);
    if (!r) {
        diff d = { .rel = 0 };
        scene_diff(&s, &ref, &d);
        check_true("base young + occluder: differs in name and occluder.x.width only",
                   d.n == 2 && !strcmp(d.names, "name occluder.x.width"), d.names);
        check_near("overridden x width 0.05 mm", s.occluder.x.width, 5e-5, 1e-19);
    }
    /* A section replaces the whole section: render without method gets the default, not the base's. */
    if (eng_scene_builtin("fabric", NULL, &ref, &err)) die("builtin", err.msg);
    r = load_text("base_render.json", "{\"base\": \"fabric\", \"render\": {\"width\": 64, \"height\": 48}}", &s, &err,
                  path, sizeof path);
    check_true("base fabric + render loads", r == ENG_OK, err.msg);
    if (!r) {
        diff d = { .rel = 0 };
        scene_diff(&s, &ref, &d);
        check_true("base fabric + render: the whole render section replaced",
                   !strcmp(d.names, "render.w render.h render.method render.tonemap render.log_range"), d.names);
    }
    r = load_text("base_noocc.json", "{\"base\": \"box\", \"occluder\": null}", &s, &err, path, sizeof path);
    check_true("base box + occluder null: no occluder", r == ENG_OK && s.has_occluder == 0, err.msg);
}

/* ------------------------------------------------------- bad files */

typedef struct bad {
    const char *name;   /* file */
    const char *text;
    int line;           /* line the message must give */
    const char *key;    /* key path the message must name */
    const char *also;   /* another substring, e.g. the value */
} bad;

static const bad bads[] = {
    { "unknown_top.json", "{\n  \"name\": \"x\",\n  \"colour\": [1, 0, 0]\n}\n", 3, "colour", "unknown key" },
    { "unknown_nested.json",
      "{\"base\": \"young\",\n \"occluder\": {\"origin_mm\": [0, 0, 0], \"u\": [1, 0, 0], \"v\": [0, 1, 0],\n"
      "  \"x\": {\"type\": \"slits\",\n         \"widht_mm\": 0.035},\n  \"y\": {\"type\": \"open\"}}}\n",
      4, "occluder.x.widht_mm", "unknown key" },
    { "key_for_other_type.json",
      "{\"base\": \"young\",\n \"occluder\": {\"origin_mm\": [0, 0, 0], \"u\": [1, 0, 0], \"v\": [0, 1, 0],\n"
      "  \"x\": {\"type\": \"slits\", \"width_mm\": 0.035},\n  \"y\": {\"type\": \"pinholes\", \"separation_mm\": 0.2,\n"
      "        \"focal_mm\": 5}}}\n",
      5, "occluder.y.focal_mm", "pinholes" },
    { "wrong_type_time.json", "{\"base\": \"wavy\",\n\n \"time\": \"soon\"}\n", 3, "time", "expected a number" },
    { "wrong_type_elem.json",
      "{\"base\": \"box\",\n \"meshes\": [\n  {\"type\": \"box\", \"centre_mm\": [0, 0, 0], \"size_mm\": [1, 1, 1],\n"
      "   \"albedo\": [0.5, 0.5, 0.5]},\n  {\"type\": \"box\", \"centre_mm\": [0, 0, 0], \"size_mm\": [1, 1, 1],\n"
      "   \"albedo\": [0.5, \"grey\", 0.5]}]}\n",
      6, "meshes[1].albedo[1]", "expected a number" },
    { "wrong_length.json", "{\"base\": \"box\",\n \"ambient\": [0.1, 0.2]}\n", 2, "ambient", "expected 3 numbers" },
    { "negative_width.json",
      "{\n  \"base\": \"young\",\n  \"occluder\": {\n    \"origin_mm\": [0, 0, 0],\n    \"u\": [1, 0, 0],\n"
      "    \"v\": [0, 1, 0],\n    \"x\": {\n      \"type\": \"slits\",\n      \"count\": 2,\n"
      "      \"separation_mm\": 0.2,\n      \"center_mm\": 0,\n      \"width_mm\": -0.5\n    },\n"
      "    \"y\": {\"type\": \"open\"}\n  }\n}\n",
      12, "occluder.x.width_mm", "-0.5 must be > 0" },
    { "duty.json",
      "{\"base\": \"fabric\",\n \"occluder\": {\"origin_mm\": [0, 0, -10], \"u\": [1, 0, 0], \"v\": [0, -1, 0],\n"
      "  \"x\": {\"type\": \"bin_grating\", \"width_mm\": 2, \"pitch_mm\": 0.1, \"duty\": 0.5},\n"
      "  \"y\": {\"type\": \"bin_grating\", \"width_mm\": 2, \"pitch_mm\": 0.1,\n         \"duty\": 1.5}}}\n",
      5, "occluder.y.duty", "1.5 must be in (0, 1]" },
    { "duty_zero.json",
      "{\"base\": \"fabric\",\n \"occluder\": {\"origin_mm\": [0, 0, -10], \"u\": [1, 0, 0], \"v\": [0, -1, 0],\n"
      "  \"x\": {\"type\": \"bin_grating\", \"width_mm\": 2, \"pitch_mm\": 0.1, \"duty\": 0},\n"
      "  \"y\": {\"type\": \"open\"}}}\n",
      3, "occluder.x.duty", "0 must be in (0, 1]" },
    { "wavelength_count.json", "{\"base\": \"young\",\n \"wavelengths\": {\"count\": \"many\", \"from_nm\": 380, \"to_nm\": 780}}\n",
      2, "wavelengths.count", "\"many\" must be \"auto\" or an integer" },
    { "wavelength_zero.json", "{\"base\": \"young\",\n \"wavelengths\": {\n   \"nm\": 0}}\n", 3, "wavelengths.nm",
      "must be > 0" },
    { "wavelength_band.json", "{\"base\": \"young\",\n \"wavelengths\": {\"count\": 7,\n  \"from_nm\": -380, \"to_nm\": 780}}\n",
      3, "wavelengths.from_nm", "-380 must be > 0" },
    { "width_zero.json", "{\"base\": \"young\",\n \"render\": {\"height\": 100,\n            \"width\": 0}}\n", 3,
      "render.width", "0 must be in 1..16384" },
    { "height_big.json", "{\"base\": \"young\",\n \"render\": {\"height\": 16385, \"width\": 10}}\n", 2,
      "render.height", "16385" },
    { "unknown_method.json", "{\"base\": \"young\",\n \"render\": {\n  \"method\": \"fast\"}}\n", 3, "render.method",
      "\"fast\" is not one of" },
    { "unknown_mesh_type.json",
      "{\"base\": \"young\",\n \"meshes\": [{\"type\": \"plane\", \"centre_mm\": [0, 0, 1000], \"size_mm\": [200, 200]},\n"
      "  {\"type\": \"sphere\"}]}\n",
      3, "meshes[1].type", "\"sphere\"" },
    { "integer.json",
      "{\"base\": \"young\",\n \"occluder\": {\"origin_mm\": [0, 0, 0], \"u\": [1, 0, 0], \"v\": [0, 1, 0],\n"
      "  \"x\": {\"type\": \"slits\", \"width_mm\": 0.035, \"count\": 2.5, \"separation_mm\": 0.2},\n"
      "  \"y\": {\"type\": \"open\"}}}\n",
      3, "occluder.x.count", "expected an integer" },
    { "missing_key.json",
      "{\"base\": \"young\",\n \"occluder\": {\"origin_mm\": [0, 0, 0], \"u\": [1, 0, 0], \"v\": [0, 1, 0],\n"
      "  \"x\": {\"type\": \"slits\"},\n  \"y\": {\"type\": \"open\"}}}\n",
      3, "occluder.x", "missing key width_mm" },
    { "overflow.json",
      "{\"base\": \"wavy\",\n \"meshes\": [{\"type\": \"wavy\",\n  \"waves\": [{\"amp_mm\": 1, \"k_rad_per_mm\": [1e307, 0]}]}]}\n",
      3, "meshes[0].waves[0].k_rad_per_mm[0]", "out of range" },
    { "camera_and_screen.json",
      "{\"base\": \"young\",\n \"camera\": {\"eye_mm\": [0, 0, 1], \"target_mm\": [0, 0, 0], \"fovy_deg\": 40,"
      " \"znear_mm\": 1, \"zfar_mm\": 10},\n \"screen\": {\"size_mm\": [1, 1], \"centre_mm\": [0, 0, 0], \"normal\": [0, 0, 1]}}\n",
      3, "screen", "exclusive" },
    { "fovy.json",
      "{\"base\": \"box\",\n \"camera\": {\"eye_mm\": [0, 0, 1], \"target_mm\": [0, 0, 0],\n"
      "            \"fovy_deg\": 180, \"znear_mm\": 1, \"zfar_mm\": 10}}\n",
      3, "camera.fovy_deg", "180 must be in (0, 180)" },
    { "not_unit.json",
      "{\"base\": \"young\",\n \"occluder\": {\"origin_mm\": [0, 0, 0],\n   \"u\": [2, 0, 0], \"v\": [0, 1, 0],\n"
      "  \"x\": {\"type\": \"open\"}, \"y\": {\"type\": \"open\"}}}\n",
      3, "occluder.u", "unit vector" },
    { "bad_base.json", "{\n \"base\": \"yung\"}\n", 2, "base", "not a built-in scene" },
    { "no_view.json", "{\"meshes\": [],\n \"wavelengths\": {\"nm\": 500}}\n", 1, "", "missing key camera or screen" },
    { "top_array.json", "[1, 2, 3]\n", 1, "", "must be an object" },
    { "zero_vector.json",
      "{\"base\": \"young\",\n \"source\": {\"type\": \"plane\",\n  \"direction\": [0, 0, 0]}}\n", 3,
      "source.direction", "zero vector" },
    { "name_long.json",
      "{\"base\": \"young\",\n\"name\": \"aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa\"}\n", 2, "name",
      "length 72" },
    { "samples.json", "{\"base\": \"young\",\n \"render\": {\"samples\": \"many\"}}\n", 2, "render.samples", "auto" },
};

static void too_many(const char *name, const char *key, const char *item, int n, int line_of_key)
{
    size_t cap = 64 + (size_t)(n + 1) * (strlen(item) + 4);
    char *t = malloc(cap);
    size_t l = (size_t)snprintf(t, cap, "{\"base\": \"box\",\n \"%s\": [\n", key);
    for (int i = 0; i < n; i++) l += (size_t)snprintf(t + l, cap - l, "  %s%s\n", item, i + 1 < n ? "," : "");
    snprintf(t + l, cap - l, " ]}\n");
    eng_scene s;
    eng_error err;
    char path[256], want[300], what[96];
    eng_result r = load_text(name, t, &s, &err, path, sizeof path);
    snprintf(want, sizeof want, "%s:%d:", path, line_of_key);
    snprintf(what, sizeof what, "%d %s: parse error at %s's line", n, key, key);
    check_true(what, r == ENG_ERR_PARSE && !strncmp(err.msg, want, strlen(want)) && strstr(err.msg, key) &&
                         strstr(err.msg, "at most"), err.msg);
    free(t);
}

static void test_bad(void)
{
    int n = (int)(sizeof bads / sizeof bads[0]);
    for (int i = 0; i < n; i++) {
        const bad *b = &bads[i];
        eng_scene s, before;
        eng_error err;
        char path[256], want[320], what[96];
        memset(&s, 0xA5, sizeof s);
        before = s;
        eng_result r = load_text(b->name, b->text, &s, &err, path, sizeof path);
        /* file:line:column: key: ...  (top-level messages have no key) */
        snprintf(want, sizeof want, "%s:%d:", path, b->line);
        int ok = r == ENG_ERR_PARSE && !strncmp(err.msg, want, strlen(want));
        if (b->key[0]) {
            snprintf(want, sizeof want, ": %s: ", b->key);
            ok = ok && strstr(err.msg, want);
        }
        ok = ok && strstr(err.msg, b->also);
        snprintf(what, sizeof what, "bad %s: line %d, key", b->name, b->line);
        check_true(what, ok, err.msg);
        if (i == 0) check_true("a failed load leaves *s untouched", !memcmp(&s, &before, sizeof s), "");
    }
    char item[160];
    snprintf(item, sizeof item, "{\"type\": \"box\", \"centre_mm\": [0, 0, 0], \"size_mm\": [1, 1, 1]}");
    too_many("many_meshes.json", "meshes", item, ENG_SCENE_MAX_MESHES + 1, 2);
    snprintf(item, sizeof item, "{\"position_mm\": [0, 0, 0], \"power\": [1, 1, 1]}");
    too_many("many_lights.json", "lights", item, ENG_SCENE_MAX_LIGHTS + 1, 2);

    /* "count": "auto" leaves the count to the planner: 7 until it runs. */
    {
        eng_scene a;
        eng_error ae;
        char ap[256];
        eng_result ar = load_text("auto.json",
                                  "{\"base\": \"young\", \"wavelengths\": {\"count\": \"auto\", \"from_nm\": 400, "
                                  "\"to_nm\": 700}}\n",
                                  &a, &ae, ap, sizeof ap);
        char what[160];
        snprintf(what, sizeof what, "status %d, auto %d, n %d, %.1f-%.1f nm", (int)ar, a.spectrum_auto, a.spectrum.n,
                 a.spectrum.lambda[0] * 1e9, a.spectrum.lambda[a.spectrum.n - 1] * 1e9);
        check_true("\"count\": \"auto\" is the planner's, over the band", ar == ENG_OK && a.spectrum_auto == 1 &&
                   a.spectrum.n == 7 && fabs(a.spectrum.lambda[0] - 421.42857e-9) < 1e-13, what);
    }

    /* What only eng_scene_check sees comes through with the file's name. */
    eng_scene s;
    eng_error err;
    char path[256];
    eng_result r = load_text("check.json",
                             "{\"base\": \"fabric\",\n \"camera\": {\"eye_mm\": [0, 0, 0], \"target_mm\": [0, 0, -1],"
                             " \"up\": [0, 0, 1], \"fovy_deg\": 5, \"znear_mm\": 1, \"zfar_mm\": 10}}\n",
                             &s, &err, path, sizeof path);
    check_true("eng_scene_check's error, prefixed with the file",
               r != ENG_OK && !strncmp(err.msg, path, strlen(path)) && strstr(err.msg, "parallel"), err.msg);

    r = eng_scene_load(DIR "/does_not_exist.json", &s, &err);
    check_true("missing file: ENG_ERR_IO naming it", r == ENG_ERR_IO && strstr(err.msg, "does_not_exist.json"), err.msg);
}

/* ---------------------------------------------------- syntax errors */

typedef struct syn { const char *name, *text; int line; } syn;

static const syn syns[] = {
    { "syn_comma.json", "{\n  \"base\": \"young\",\n  \"time\": 1\n  \"shadows\": true\n}\n", 4 },
    { "syn_truncated.json", "{\n  \"base\": \"young\",\n  \"render\": {\"width\": 64,\n", 4 },
    { "syn_nan.json", "{\"base\": \"young\",\n\n\n \"time\": NaN}\n", 4 },
    { "syn_duplicate.json", "{\"base\": \"young\",\n \"time\": 1,\n \"time\": 2}\n", 3 },
    { "syn_empty.json", "", 1 },
    { "syn_trailing.json", "{\"base\": \"young\"}\n\n{}\n", 3 },
};

static void test_syntax(void)
{
    for (size_t i = 0; i < sizeof syns / sizeof syns[0]; i++) {
        eng_scene s;
        eng_error err;
        char path[256], want[300], what[96];
        json_error_t je;
        eng_result r = load_text(syns[i].name, syns[i].text, &s, &err, path, sizeof path);
        /* The line must be jansson's own, and that must be the one expected. */
        json_t *j = json_loads(syns[i].text, JSON_REJECT_DUPLICATES | JSON_DECODE_ANY, &je);
        json_decref(j);
        snprintf(want, sizeof want, "%s:%d:", path, syns[i].line);
        snprintf(what, sizeof what, "syntax %s: jansson's line %d", syns[i].name, je.line);
        check_true(what, r == ENG_ERR_PARSE && !j && je.line == syns[i].line && !strncmp(err.msg, want, strlen(want)),
                   err.msg);
    }
    /* Nesting beyond jansson's depth limit is its syntax error; within it, the
     * position scanner recurses as deep and the value is a type error. */
    for (int deep = 0; deep < 2; deep++) {
        int levels = deep ? 100000 : 1500;
        size_t n = (size_t)levels * 2 + 32;
        char *t = malloc(n), path[256], what[96];
        size_t l = (size_t)snprintf(t, n, "{\"base\": \"young\",\n \"name\": ");
        for (int k = 0; k < levels; k++) t[l++] = '[';
        for (int k = 0; k < levels; k++) t[l++] = ']';
        snprintf(t + l, n - l, "}\n");
        eng_scene s;
        eng_error err;
        eng_result r = load_text("syn_deep.json", t, &s, &err, path, sizeof path);
        snprintf(what, sizeof what, "%d nested arrays: parse error on line 2", levels);
        char want[300];
        snprintf(want, sizeof want, "%s:2:", path);
        check_true(what, r == ENG_ERR_PARSE && !strncmp(err.msg, want, strlen(want)) &&
                             (deep || strstr(err.msg, "name: expected a string")), err.msg);
        free(t);
    }
}

/* --------------------------------------------------- shipped files */

/* The scenes' physical parameters as physics.md section 8 and the README
 * state them, written down here in SI: each shipped file and each built-in
 * is checked against these, field by field. (The files are generated from
 * the built-ins by tests/gen_scenes.c, so comparing the two with each other
 * only shows the generator ran; it is kept as a consistency check.) */
typedef struct expect { const char *field; double value; } expect;

static double field_of(const eng_scene *s, const char *f)
{
    const alf_occluder *o = &s->occluder;
    double d[3] = {s->source.pos[0] - o->origin[0], s->source.pos[1] - o->origin[1], s->source.pos[2] - o->origin[2]};
    if (!strcmp(f, "x.kind")) return o->x.kind;
    if (!strcmp(f, "y.kind")) return o->y.kind;
    if (!strcmp(f, "x.width")) return o->x.width;
    if (!strcmp(f, "y.width")) return o->y.width;
    if (!strcmp(f, "x.count")) return o->x.count > 1 ? o->x.count : 1;
    if (!strcmp(f, "y.count")) return o->y.count > 1 ? o->y.count : 1;
    if (!strcmp(f, "x.separation")) return o->x.separation;
    if (!strcmp(f, "x.pitch")) return o->x.pitch;
    if (!strcmp(f, "y.pitch")) return o->y.pitch;
    if (!strcmp(f, "x.duty")) return o->x.duty;
    if (!strcmp(f, "y.duty")) return o->y.duty;
    if (!strcmp(f, "x.focal")) return o->x.focal;
    if (!strcmp(f, "y.focal")) return o->y.focal;
    if (!strcmp(f, "source.kind")) return s->source.kind;
    if (!strcmp(f, "source.distance")) return sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!strcmp(f, "lambda")) return s->spectrum.lambda[0];
    if (!strcmp(f, "wavelengths")) return s->spectrum.n;
    if (!strcmp(f, "white.auto")) return s->spectrum_auto;
    if (!strcmp(f, "band.lo")) return s->spectrum.lambda[0] - 0.5 * (s->spectrum.lambda[1] - s->spectrum.lambda[0]);
    if (!strcmp(f, "screen.x")) return s->screen[0];
    if (!strcmp(f, "screen.y")) return s->screen[1];
    if (!strcmp(f, "screen.Z")) return s->meshes[0].plane.centre[2] - o->origin[2];
    if (!strcmp(f, "mesh0.size")) return s->meshes[0].box.size[0];
    if (!strcmp(f, "mesh1.size")) return s->meshes[1].box.size[0];
    if (!strcmp(f, "room.top - aperture")) return s->meshes[0].box.centre[1] + 0.5 * s->meshes[0].box.size[1] - o->origin[1];
    if (!strcmp(f, "wavy.size_u")) return s->meshes[0].wavy.size_u;
    if (!strcmp(f, "wavy.size_v")) return s->meshes[0].wavy.size_v;
    if (!strcmp(f, "wavy.distance")) return o->origin[1] - s->meshes[0].wavy.centre[1];
    if (!strcmp(f, "shading")) return s->shading;
    if (!strcmp(f, "focal")) return s->focal;
    if (!strcmp(f, "shadows")) return s->shadows;
    return NAN;
}

#define E_END {NULL, 0}
static const struct { const char *scene; expect e[24]; } physical[] = {
    /* Young's (Fig. 9): slits 0.035 mm, separation 0.2 mm, 1 m, screen 200 x 200 mm, 550 nm */
    {"young", {{"x.kind", ALF_TX_SLITS}, {"x.count", 2}, {"x.width", 0.035e-3}, {"x.separation", 0.2e-3},
               {"y.kind", ALF_TX_SLITS}, {"y.count", 1}, {"y.width", 0.035e-3}, {"screen.Z", 1.0},
               {"screen.x", 0.2}, {"screen.y", 0.2}, {"source.kind", ALF_SOURCE_PLANE}, {"lambda", 550e-9},
               {"wavelengths", 1}, E_END}},
    /* Square aperture 0.5 x 0.5 mm, 700 nm (Fig. 10), near zone at 10 mm */
    {"aperture", {{"x.kind", ALF_TX_SLITS}, {"x.count", 1}, {"x.width", 0.5e-3}, {"y.kind", ALF_TX_SLITS},
                  {"y.count", 1}, {"y.width", 0.5e-3}, {"screen.Z", 0.01}, {"source.kind", ALF_SOURCE_PLANE},
                  {"lambda", 700e-9}, {"wavelengths", 1}, E_END}},
    /* Box (Fig. 12): room 40 mm, box 20 mm, a source 50 m away through a 1 x 1 mm aperture in the ceiling */
    {"box", {{"mesh0.size", 40e-3}, {"mesh1.size", 20e-3}, {"x.kind", ALF_TX_SLITS}, {"x.width", 1e-3},
             {"y.width", 1e-3}, {"source.kind", ALF_SOURCE_POINT}, {"source.distance", 50.0},
             {"room.top - aperture", 0.01e-3}, {"shadows", 1}, {"lambda", 550e-9}, E_END}},
    /* Wavy mesh (Fig. 13): 200 x 200 mm surface, the aperture 1000 mm away */
    {"wavy", {{"wavy.size_u", 0.2}, {"wavy.size_v", 0.2}, {"wavy.distance", 1.0},
              {"source.kind", ALF_SOURCE_PLANE}, E_END}},
    /* Camera PSF (Fig. 14): f = 18 mm at F/5.6, white light, the planner's count */
    {"lens", {{"x.kind", ALF_TX_LENS}, {"y.kind", ALF_TX_LENS}, {"x.width", 18e-3 / 5.6}, {"y.width", 18e-3 / 5.6},
              {"x.focal", 18e-3}, {"y.focal", 18e-3}, {"focal", 18e-3}, {"screen.Z", 18e-3},
              {"shading", ENG_SHADE_LENS_EDGE}, {"white.auto", 1}, {"band.lo", 380e-9}, E_END}},
    /* Fabric (Fig. 1): binary gratings, pitch 0.1 mm, duty 0.5, a 2 mm tile, white light */
    {"fabric", {{"x.kind", ALF_TX_BIN_GRATING}, {"y.kind", ALF_TX_BIN_GRATING}, {"x.pitch", 0.1e-3},
                {"y.pitch", 0.1e-3}, {"x.duty", 0.5}, {"y.duty", 0.5}, {"x.width", 2e-3}, {"y.width", 2e-3},
                {"shading", ENG_SHADE_FABRIC}, {"white.auto", 1}, {"band.lo", 380e-9}, E_END}},
};

/* Names of the fields of s that differ from the written-down values. */
static int physical_diff(const eng_scene *s, const expect *e, char *names, size_t n)
{
    int bad = 0;
    names[0] = 0;
    for (int k = 0; e[k].field; k++) {
        double v = field_of(s, e[k].field), w = e[k].value;
        if (!(fabs(v - w) <= 1e-12 * fabs(w))) {
            size_t l = strlen(names);
            snprintf(names + l, n - l, "%s%s = %.6g (want %.6g)", bad++ ? ", " : "", e[k].field, v, w);
        }
    }
    return bad;
}

static void test_shipped(void)
{
    for (int i = 0; eng_scene_names[i]; i++) {
        eng_scene ref, s;
        eng_error err;
        char path[512], what[96], names[1024];
        if (eng_scene_builtin(eng_scene_names[i], NULL, &ref, &err)) die("builtin", err.msg);
        snprintf(path, sizeof path, "%s/assets/scenes/%s.json", root, eng_scene_names[i]);
        char *text = check_slurp(path, NULL);
        snprintf(what, sizeof what, "assets/scenes/%s.json exists, no \"base\"", eng_scene_names[i]);
        check_true(what, text && !strstr(text, "\"base\""), path);
        free(text);
        eng_result r = eng_scene_load(path, &s, &err);
        snprintf(what, sizeof what, "assets/scenes/%s.json loads", eng_scene_names[i]);
        check_true(what, r == ENG_OK, r ? err.msg : path);
        const expect *e = NULL;
        for (size_t k = 0; k < sizeof physical / sizeof physical[0]; k++)
            if (!strcmp(physical[k].scene, eng_scene_names[i])) e = physical[k].e;
        if (!e) {
            snprintf(what, sizeof what, "%s: physical parameters written down", eng_scene_names[i]);
            check_true(what, 0, "no entry in physical[]");
            continue;
        }
        int nf = 0;
        while (e[nf].field) nf++;
        int bad = physical_diff(&ref, e, names, sizeof names);
        snprintf(what, sizeof what, "builtin %s: %d physical parameters (physics.md)", eng_scene_names[i], nf);
        check_true(what, bad == 0, bad ? names : "every one");
        if (r) continue;
        bad = physical_diff(&s, e, names, sizeof names);
        snprintf(what, sizeof what, "%s.json: %d physical parameters (physics.md)", eng_scene_names[i], nf);
        check_true(what, bad == 0, bad ? names : "every one");
        diff d = { .rel = 1e-12 };
        scene_diff(&s, &ref, &d);
        snprintf(what, sizeof what, "%s.json == builtin, every field (consistency)", eng_scene_names[i]);
        check_true(what, d.n == 0, d.n ? d.names : "every field");
    }
}

/* ---------------------------------------------------------- fuzz */

static int msg_has_file_line(const char *msg, const char *path)
{
    size_t l = strlen(path);
    return !strncmp(msg, path, l) && msg[l] == ':' && msg[l + 1] >= '1' && msg[l + 1] <= '9';
}

typedef struct fuzz { int runs, errors, bad_msgs, ok; char path[256]; char first_bad[256]; } fuzz;

static void fuzz_one(fuzz *z, const char *text, size_t n, int must_fail)
{
    eng_scene s;
    eng_error err;
    write_text(z->path, text, n);
    memset(&err, 0, sizeof err);
    eng_result r = eng_scene_load(z->path, &s, &err);
    z->runs++;
    if (r == ENG_OK) {
        z->ok++;
        if (must_fail && !z->bad_msgs++) snprintf(z->first_bad, sizeof z->first_bad, "loaded a truncated file");
        return;
    }
    z->errors++;
    /* Parse errors carry file:line; what eng_scene_check rejects carries the file. */
    int good = r == ENG_ERR_PARSE ? msg_has_file_line(err.msg, z->path) : !strncmp(err.msg, z->path, strlen(z->path));
    if (!good && !z->bad_msgs++) snprintf(z->first_bad, sizeof z->first_bad, "%s", err.msg);
}

/* Calls fn on every value of the tree, depth first. */
static void mutate_all(fuzz *z, json_t *rootj, json_t *node, json_t *const *repl, int nrepl)
{
    if (json_is_object(node)) {
        const char *k;
        json_t *v;
        void *tmp;
        json_object_foreach_safe(node, tmp, k, v) {
            json_incref(v);
            for (int i = 0; i < nrepl; i++) {
                json_object_set(node, k, repl[i]);
                char *t = json_dumps(rootj, JSON_INDENT(1));
                fuzz_one(z, t, strlen(t), 0);
                free(t);
            }
            json_object_set(node, k, v);
            mutate_all(z, rootj, v, repl, nrepl);
            json_decref(v);
        }
    } else if (json_is_array(node)) {
        for (size_t j = 0; j < json_array_size(node); j++) {
            json_t *v = json_incref(json_array_get(node, j));
            for (int i = 0; i < nrepl; i++) {
                json_array_set(node, j, repl[i]);
                char *t = json_dumps(rootj, JSON_INDENT(1));
                fuzz_one(z, t, strlen(t), 0);
                free(t);
            }
            json_array_set(node, j, v);
            mutate_all(z, rootj, v, repl, nrepl);
            json_decref(v);
        }
    }
}

static void test_fuzz(void)
{
    char path[512];
    snprintf(path, sizeof path, "%s/assets/scenes/box.json", root);
    char *text = check_slurp(path, NULL);
    if (!text) {
        check_true("fuzz: box.json readable", 0, path);
        return;
    }
    size_t n = strlen(text), last = n;
    while (last > 0 && text[last - 1] != '}') last--;
    fuzz z = { 0 };
    snprintf(z.path, sizeof z.path, DIR "/fuzz.json");
    for (size_t k = 0; k + 1 < last; k++) fuzz_one(&z, text, k, 1);
    char what[128];
    snprintf(what, sizeof what, "fuzz: %d truncations of box.json all fail with file:line", z.runs);
    check_true(what, z.errors == z.runs && z.bad_msgs == 0, z.bad_msgs ? z.first_bad : "");

    json_t *rootj = json_loads(text, 0, NULL);
    json_t *repl[] = { json_string("x"), json_integer(-1), json_real(1e300), json_true(), json_null(),
                       json_array(), json_object(), json_pack("[iiii]", 1, 2, 3, 4), json_real(0.5) };
    int nrepl = (int)(sizeof repl / sizeof repl[0]);
    fuzz m = { 0 };
    snprintf(m.path, sizeof m.path, DIR "/mutant.json");
    mutate_all(&m, rootj, rootj, repl, nrepl);
    snprintf(what, sizeof what, "fuzz: %d wrong-type mutants, %d rejected, messages name file (and line)", m.runs,
             m.errors);
    check_true(what, m.runs > 500 && m.bad_msgs == 0 && m.errors > m.runs * 8 / 10, m.bad_msgs ? m.first_bad : "");
    for (int i = 0; i < nrepl; i++) json_decref(repl[i]);
    json_decref(rootj);

    /* Byte noise: every byte of a file flipped to a few values. */
    fuzz b = { 0 };
    snprintf(b.path, sizeof b.path, DIR "/noise.json");
    static const char noise[] = { '"', '{', ']', ',', '-', '0', 'e', '\\', '\0', (char)0xff };
    char *t = malloc(n);
    for (size_t k = 0; k < n; k += 3)
        for (size_t j = 0; j < sizeof noise; j++) {
            memcpy(t, text, n);
            t[k] = noise[j];
            fuzz_one(&b, t, n, 0);
        }
    snprintf(what, sizeof what, "fuzz: %d byte-noise files, %d rejected, no crash, messages name file", b.runs,
             b.errors);
    check_true(what, b.bad_msgs == 0 && b.errors > 0, b.bad_msgs ? b.first_bad : "");
    free(t);
    free(text);
}

/* --wavelength NM makes every built-in scene monochrome at NM, the lens and
 * the fabric (white by default) included: they used to ignore it. */
static void test_wavelength_override(void)
{
    for (int i = 0; eng_scene_names[i]; i++) {
        eng_scene_overrides ov;
        eng_scene_overrides_init(&ov);
        ov.wavelength_nm = 450 + 10 * i;
        eng_scene s;
        eng_error err;
        char what[96];
        snprintf(what, sizeof what, "--wavelength %g: %s is monochrome at it", ov.wavelength_nm, eng_scene_names[i]);
        if (eng_scene_builtin(eng_scene_names[i], &ov, &s, &err)) die("builtin", err.msg);
        check_true(what, s.spectrum.n == 1 && fabs(s.spectrum.lambda[0] - ov.wavelength_nm * 1e-9) < 1e-15, "");
        eng_scene_overrides_init(&ov);
        if (eng_scene_builtin(eng_scene_names[i], &ov, &s, &err)) die("builtin", err.msg);
        int white = !strcmp(eng_scene_names[i], "lens") || !strcmp(eng_scene_names[i], "fabric");
        snprintf(what, sizeof what, "no override: %s is %s", eng_scene_names[i], white ? "white" : "monochrome");
        check_true(what, white ? s.spectrum.n > 1 : s.spectrum.n == 1, "");
    }
}

int main(int argc, char **argv)
{
    if (argc > 1) root = argv[1];
    mkdir("build", 0755);
    if (mkdir(DIR, 0755) && errno != EEXIST) die("mkdir", DIR);
    test_units();
    test_base();
    test_bad();
    test_syntax();
    test_shipped();
    test_fuzz();
    test_wavelength_override();
    return check_summary("test_scenefile");
}
