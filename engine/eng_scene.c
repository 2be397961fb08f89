/* eng_scene.c - the paper's six scenes (physics.md section 8) as plain data,
 * their command-line overrides, and the checks every scene passes. */
#include "eng_scene.h"
#include "eng_internal.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define MM 1e-3

const char *const eng_scene_names[] = {"young", "aperture", "box", "wavy", "lens", "fabric", NULL};


void eng_scene_overrides_init(eng_scene_overrides *o)
{
    memset(o, 0, sizeof *o);
    o->slit_width_mm = o->separation_mm = o->distance_mm = o->wavelength_nm = o->screen_mm = NAN;
    o->width_mm = o->fnumber = o->pitch_mm = o->duty = o->time = NAN;
    o->light_deg[0] = o->light_deg[1] = NAN;
}

static void set3(double d[3], double x, double y, double z) { d[0] = x, d[1] = y, d[2] = z; }
static double pick(double v, double def) { return isnan(v) ? def : v; }

static void defaults(eng_scene *s, const char *name)
{
    memset(s, 0, sizeof *s);
    snprintf(s->name, sizeof s->name, "%s", name);
    s->render.w = s->render.h = 512;
    s->render.method = ALF_METHOD_TABLE;
    s->render.tonemap = ENG_TONE_EXPOSURE;
    s->source_scale = 1.0;
    set3(s->occluder.u, 1, 0, 0);
    set3(s->occluder.v, 0, 1, 0);
}

/* A head-on planar screen of sx x sy at distance z behind an occluder at the
 * origin facing +z, seen from behind so that image right is occluder +X. */
static void planar_screen(eng_scene *s, double z, double sx, double sy)
{
    double c[3] = {0, 0, z}, n[3] = {0, 0, 1}, up[3] = {0, 1, 0};
    s->planar_screen = 1;
    s->screen[0] = sx;
    s->screen[1] = sy;
    s->camera = eng_camera_screen(c, n, up, sx, sy);
    s->nmeshes = 1;
    eng_mesh_spec *m = &s->meshes[0];
    m->kind = ENG_MESH_PLANE;
    set3(m->plane.centre, 0, 0, z);
    set3(m->plane.u, 1, 0, 0);
    set3(m->plane.v, 0, 1, 0);
    m->plane.size_u = sx;
    m->plane.size_v = sy;
    m->plane.div_u = m->plane.div_v = 1;
    m->albedo[0] = m->albedo[1] = m->albedo[2] = 1.0f;
}

static eng_result spectrum(eng_scene *s, const eng_scene_overrides *o, double mono_nm, eng_error *err)
{
    alf_error ae;
    int white = o && o->white;
    int n = white ? (o->wavelengths > 0 ? o->wavelengths : 7) : 1;
    s->spectrum_auto = white && o->wavelengths <= 0;
    double nm = o ? pick(o->wavelength_nm, mono_nm) : mono_nm;
    if (alf_spectrum_make(&s->spectrum, n, white ? 380.0 : nm, 780.0, &ae))
        return eng_fail(err, ENG_ERR_PARAM, "%s: %s", s->name, ae.msg);
    return ENG_OK;
}

static eng_result young(eng_scene *s, const eng_scene_overrides *o, eng_error *err)
{
    double a = pick(o->slit_width_mm, 0.035) * MM, d = pick(o->separation_mm, 0.2) * MM;
    double z = pick(o->distance_mm, 1000) * MM, sc = pick(o->screen_mm, 200) * MM;
    planar_screen(s, z, sc, sc);
    s->has_occluder = 1;
    s->occluder.x = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = a, .count = 2, .separation = d};
    s->occluder.y = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = a};
    s->source = (alf_source){.kind = ALF_SOURCE_PLANE, .dir = {0, 0, 1}};
    return spectrum(s, o, 550, err);
}

static eng_result aperture(eng_scene *s, const eng_scene_overrides *o, eng_error *err)
{
    double a = pick(o->width_mm, 0.5) * MM, z = pick(o->distance_mm, 10) * MM;
    double nm = pick(o->wavelength_nm, 700);
    /* The lit area and four diffraction lobes beyond it. */
    double sc = pick(o->screen_mm, 2 * (0.6 * a + 4 * nm * 1e-9 * z / a) / MM) * MM;
    planar_screen(s, z, sc, sc);
    s->has_occluder = 1;
    s->occluder.x = s->occluder.y = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = a};
    s->source = (alf_source){.kind = ALF_SOURCE_PLANE, .dir = {0, 0, 1}};
    return spectrum(s, o, 700, err);
}

/* Room 40 mm with a 20 mm box on its floor, lit by diffuse room light and by
 * a source 50 m away whose light enters through a 1 x 1 mm aperture in the
 * ceiling; the light's direction is a parameter. */
static eng_result box(eng_scene *s, const eng_scene_overrides *o, eng_error *err)
{
    double room = 40 * MM, a = pick(o->width_mm, 1.0) * MM;
    /* the azimuth reduced first (fmod is exact): any finite angle is one,
     * and past 1e306 degrees the product in radians overflows */
    double pol = pick(o->light_deg[0], 15) * M_PI / 180, az = fmod(pick(o->light_deg[1], 30), 360.0) * M_PI / 180;
    s->nmeshes = 2;
    s->meshes[0].kind = ENG_MESH_ROOM;
    set3(s->meshes[0].box.centre, 0, 0.5 * room, 0);
    set3(s->meshes[0].box.size, room, room, room);
    s->meshes[0].box.div = 4;
    s->meshes[0].albedo[0] = 0.75f, s->meshes[0].albedo[1] = 0.72f, s->meshes[0].albedo[2] = 0.65f;
    s->meshes[1].kind = ENG_MESH_BOX;
    set3(s->meshes[1].box.centre, 6 * MM, 10 * MM, -4 * MM);
    set3(s->meshes[1].box.size, 20 * MM, 20 * MM, 20 * MM);
    s->meshes[1].box.div = 2;
    s->meshes[1].albedo[0] = 0.6f, s->meshes[1].albedo[1] = 0.65f, s->meshes[1].albedo[2] = 0.8f;
    double eye[3] = {-17 * MM, 30 * MM, 18 * MM}, tgt[3] = {2 * MM, 8 * MM, -6 * MM}, up[3] = {0, 1, 0};
    s->camera = eng_camera_look_at(eye, tgt, up, 70 * M_PI / 180, 1 * MM, 200 * MM);
    s->ambient[0] = s->ambient[1] = s->ambient[2] = 0.08;
    s->nlights = 1;
    set3(s->lights[0].pos, -10 * MM, 35 * MM, 15 * MM);
    s->lights[0].power[0] = s->lights[0].power[1] = s->lights[0].power[2] = 2e-4;
    s->has_occluder = 1;
    /* Ceiling aperture facing down: u = +x, v = +z, n = u x v = -y. */
    set3(s->occluder.origin, 0, room - 0.01 * MM, 0);
    set3(s->occluder.u, 1, 0, 0);
    set3(s->occluder.v, 0, 0, 1);
    s->occluder.x = s->occluder.y = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = a};
    double dir[3] = {sin(pol) * cos(az), -cos(pol), sin(pol) * sin(az)};
    s->source.kind = ALF_SOURCE_POINT;
    for (int k = 0; k < 3; k++) s->source.pos[k] = s->occluder.origin[k] - 50.0 * dir[k];
    s->source_scale = 4.0;
    s->shadows = 1;
    /* the room's diffuse light near white; the spot saturates, and its
     * fringes (0.07 pixel at 512^2) show in an inset of their own */
    s->render.exposure = 8.0;
    s->render.inset = 1;
    return spectrum(s, o, 550, err);
}

/* Fig. 13: a 200 x 200 mm wavy surface 1000 mm below two narrow slits. */
static eng_result wavy(eng_scene *s, const eng_scene_overrides *o, eng_error *err)
{
    double z = pick(o->distance_mm, 1000) * MM;
    double a = pick(o->slit_width_mm, 0.01) * MM, d = pick(o->separation_mm, 0.1) * MM;
    s->nmeshes = 1;
    eng_mesh_spec *m = &s->meshes[0];
    m->kind = ENG_MESH_WAVY;
    set3(m->wavy.u, 1, 0, 0);
    set3(m->wavy.v, 0, 0, -1);
    m->wavy.size_u = m->wavy.size_v = 200 * MM;
    m->wavy.res = 128;
    m->albedo[0] = m->albedo[1] = m->albedo[2] = 0.9f;
    double eye[3] = {0, 0.16, 0.26}, tgt[3] = {0, 0, 0}, up[3] = {0, 1, 0};
    s->camera = eng_camera_look_at(eye, tgt, up, 50 * M_PI / 180, 0.01, 2.0);
    s->ambient[0] = s->ambient[1] = s->ambient[2] = 0.02;
    s->has_occluder = 1;
    set3(s->occluder.origin, 0, z, 0);
    set3(s->occluder.u, 1, 0, 0);
    set3(s->occluder.v, 0, 0, 1);
    s->occluder.x = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = a, .count = 2, .separation = d};
    s->occluder.y = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = a};
    s->source = (alf_source){.kind = ALF_SOURCE_PLANE, .dir = {0, -1, 0}};
    /* A bright source: through two 10 um slits the peak irradiance is
     * (2a)^2 a^2 / (lambda Z)^2 ~ 1.3e-7 of it. */
    s->source_scale = 2e6;
    s->time = o->have_time ? o->time : 0.0;
    return spectrum(s, o, 550, err);
}

/* Fig. 14: f = 18 mm behind a square pupil of side f/N imaging a sharp
 * black-white step edge; the sensor sees the edge blurred by the PSF. */
static eng_result lens(eng_scene *s, const eng_scene_overrides *o, eng_error *err)
{
    double f = 18 * MM, n = pick(o->fnumber, 5.6), sc = pick(o->screen_mm, 0.064) * MM;
    planar_screen(s, f, sc, sc);
    s->shading = ENG_SHADE_LENS_EDGE;
    s->focal = f;
    s->has_occluder = 1;
    s->occluder.x = s->occluder.y = (alf_tx_desc){.kind = ALF_TX_LENS, .width = f / n, .focal = f};
    s->source = (alf_source){.kind = ALF_SOURCE_PLANE, .dir = {0, 0, 1}};
    eng_scene_overrides w = *o;
    w.white |= !w.have_light && !isfinite(w.wavelength_nm); /* white unless a wavelength is asked */
    return spectrum(s, &w, 550, err);
}

/* Fig. 1: bright point lights seen through a curtain of woven binary
 * gratings right in front of the camera: orders q lambda / p around each. */
static eng_result fabric(eng_scene *s, const eng_scene_overrides *o, eng_error *err)
{
    double p = pick(o->pitch_mm, 0.1) * MM, duty = pick(o->duty, 0.5);
    s->shading = ENG_SHADE_FABRIC;
    s->nmeshes = 1;
    eng_mesh_spec *m = &s->meshes[0];
    m->kind = ENG_MESH_PLANE;
    set3(m->plane.centre, 0, 0, -10.0);
    set3(m->plane.u, 1, 0, 0);
    set3(m->plane.v, 0, 1, 0);
    m->plane.size_u = m->plane.size_v = 4.0;
    m->plane.div_u = m->plane.div_v = 1;
    m->albedo[0] = 0.3f, m->albedo[1] = 0.3f, m->albedo[2] = 0.35f;
    double eye[3] = {0, 0, 0}, tgt[3] = {0, 0, -1}, up[3] = {0, 1, 0};
    s->camera = eng_camera_look_at(eye, tgt, up, 5 * M_PI / 180, 0.1, 100);
    s->ambient[0] = s->ambient[1] = s->ambient[2] = 0.003;
    const double lp[4][3] = {{-0.25, 0.12, -9.9}, {0.2, -0.15, -9.9}, {0.05, 0.3, -9.9}, {-0.1, -0.3, -9.9}};
    const double pw[4][3] = {{1, 1, 1}, {1, 0.85, 0.6}, {0.7, 0.8, 1}, {1, 1, 1}};
    s->nlights = 4;
    for (int i = 0; i < 4; i++) {
        memcpy(s->lights[i].pos, lp[i], sizeof lp[i]);
        memcpy(s->lights[i].power, pw[i], sizeof pw[i]);
        s->lights[i].visible = 1;
    }
    /* The curtain's tile within the camera's pupil: 2 mm of weave. */
    s->has_occluder = 1;
    set3(s->occluder.origin, 0, 0, -0.01);
    set3(s->occluder.u, 1, 0, 0);
    set3(s->occluder.v, 0, -1, 0);
    s->occluder.x = s->occluder.y = (alf_tx_desc){.kind = ALF_TX_BIN_GRATING, .width = 2 * MM, .pitch = p, .duty = duty};
    s->source = (alf_source){.kind = ALF_SOURCE_PLANE, .dir = {0, 0, -1}};
    s->render.tonemap = ENG_TONE_LOG;
    s->render.log_range = 4;
    s->render.method = ALF_METHOD_SEPARABLE;
    eng_scene_overrides w = *o;
    w.white |= !isfinite(w.wavelength_nm); /* white unless a wavelength is asked */
    return spectrum(s, &w, 550, err);
}

eng_result eng_scene_builtin(const char *name, const eng_scene_overrides *ov, eng_scene *s, eng_error *err)
{
    eng_scene_overrides none;
    if (!ov) {
        eng_scene_overrides_init(&none);
        ov = &none;
    }
    if (!name) return eng_fail(err, ENG_ERR_PARAM, "scene name is NULL");
    eng_result r;
    defaults(s, name);
    if (!strcmp(name, "young")) r = young(s, ov, err);
    else if (!strcmp(name, "aperture")) r = aperture(s, ov, err);
    else if (!strcmp(name, "box")) r = box(s, ov, err);
    else if (!strcmp(name, "wavy")) r = wavy(s, ov, err);
    else if (!strcmp(name, "lens")) r = lens(s, ov, err);
    else if (!strcmp(name, "fabric")) r = fabric(s, ov, err);
    else return eng_fail(err, ENG_ERR_PARAM, "unknown scene '%s' (young, aperture, box, wavy, lens, fabric)", name);
    if (r) return r;
    return eng_scene_check(s, err);
}

static eng_result finite3(eng_error *err, const char *scene, const char *what, const double v[3])
{
    for (int i = 0; i < 3; i++)
        if (!isfinite(v[i])) return eng_fail(err, ENG_ERR_PARAM, "%s: %s[%d] = %g is not finite", scene, what, i, v[i]);
    return ENG_OK;
}

eng_result eng_scene_check(const eng_scene *s, eng_error *err)
{
    eng_result r;
    const char *n = s->name;
    const eng_render_settings *rs = &s->render;
    if (rs->w < 1 || rs->w > ENG_MAX_DIM || rs->h < 1 || rs->h > ENG_MAX_DIM)
        return eng_fail(err, ENG_ERR_PARAM, "%s: resolution %dx%d is outside 1..%d", n, rs->w, rs->h, ENG_MAX_DIM);
    if (rs->method < ALF_METHOD_AUTO || rs->method > ALF_METHOD_TABLE)
        return eng_fail(err, ENG_ERR_PARAM, "%s: gather method %d is unknown", n, (int)rs->method);
    if (rs->samples < 0) return eng_fail(err, ENG_ERR_PARAM, "%s: samples = %d must be >= 0 (0: auto)", n, rs->samples);
    if (!isfinite(rs->tol) || rs->tol < 0 || rs->tol >= 1)
        return eng_fail(err, ENG_ERR_PARAM, "%s: tolerance = %g must be in [0, 1)", n, rs->tol);
    if (!isfinite(rs->exposure) || rs->exposure < 0)
        return eng_fail(err, ENG_ERR_PARAM, "%s: exposure = %g must be >= 0 (0: auto)", n, rs->exposure);
    if (!isfinite(rs->log_range) || rs->log_range < 0 || rs->log_range > 20)
        return eng_fail(err, ENG_ERR_PARAM, "%s: log range = %g decades must be in [0, 20]", n, rs->log_range);
    if (!(rs->max_bytes >= 0))
        return eng_fail(err, ENG_ERR_PARAM, "%s: max_bytes = %g must be >= 0 (0: half the machine's memory)", n,
                        rs->max_bytes);
    if (rs->inset != 0 && rs->inset != 1) return eng_fail(err, ENG_ERR_PARAM, "%s: inset = %d must be 0 or 1", n, rs->inset);
    if (rs->tile != 0 && (rs->tile < 8 || rs->tile > 256))
        return eng_fail(err, ENG_ERR_PARAM, "%s: tile = %d must be 0 or in 8..256", n, rs->tile);
    if ((r = eng_camera_check(&s->camera, err))) return r;
    if (s->nmeshes < 0 || s->nmeshes > ENG_SCENE_MAX_MESHES)
        return eng_fail(err, ENG_ERR_PARAM, "%s: %d meshes, at most %d", n, s->nmeshes, ENG_SCENE_MAX_MESHES);
    if (s->nlights < 0 || s->nlights > ENG_SCENE_MAX_LIGHTS)
        return eng_fail(err, ENG_ERR_PARAM, "%s: %d lights, at most %d", n, s->nlights, ENG_SCENE_MAX_LIGHTS);
    for (int i = 0; i < s->nlights; i++) {
        if ((r = finite3(err, n, "light position", s->lights[i].pos))) return r;
        for (int c = 0; c < 3; c++)
            if (!isfinite(s->lights[i].power[c]) || s->lights[i].power[c] < 0)
                return eng_fail(err, ENG_ERR_PARAM, "%s: light %d power = %g must be >= 0", n, i, s->lights[i].power[c]);
    }
    for (int c = 0; c < 3; c++)
        if (!isfinite(s->ambient[c]) || s->ambient[c] < 0)
            return eng_fail(err, ENG_ERR_PARAM, "%s: ambient = %g must be >= 0", n, s->ambient[c]);
    if (s->spectrum.n < 1 || s->spectrum.n > ALF_MAX_WAVELENGTHS)
        return eng_fail(err, ENG_ERR_PARAM, "%s: %d wavelengths, must be 1..%d", n, s->spectrum.n, ALF_MAX_WAVELENGTHS);
    for (int i = 0; i < s->spectrum.n; i++)
        if (!(s->spectrum.lambda[i] > 0) || !isfinite(s->spectrum.lambda[i]))
            return eng_fail(err, ENG_ERR_PARAM, "%s: wavelength %g m must be > 0", n, s->spectrum.lambda[i]);
    if (!isfinite(s->time)) return eng_fail(err, ENG_ERR_PARAM, "%s: time = %g is not finite", n, s->time);
    if (!isfinite(s->source_scale) || s->source_scale < 0)
        return eng_fail(err, ENG_ERR_PARAM, "%s: source scale = %g must be >= 0", n, s->source_scale);
    if (s->has_occluder) {
        /* The optics library checks the occluder in full: build one transformer per axis. */
        for (int k = 0; k < 2; k++) {
            alf_transformer *t;
            alf_error ae;
            if (alf_transformer_create(k ? &s->occluder.y : &s->occluder.x, s->spectrum.lambda[0], &t, &ae))
                return eng_fail(err, ENG_ERR_PARAM, "%s: occluder %s axis: %s", n, k ? "y" : "x", ae.msg);
            alf_transformer_destroy(t);
        }
        if ((r = finite3(err, n, "occluder origin", s->occluder.origin))) return r;
        if ((r = finite3(err, n, "source position", s->source.pos))) return r;
        if ((r = finite3(err, n, "source direction", s->source.dir))) return r;
    }
    if (s->shading == ENG_SHADE_LENS_EDGE && !(s->focal > 0 && s->planar_screen))
        return eng_fail(err, ENG_ERR_PARAM, "%s: lens shading needs a focal length > 0 and a planar sensor", n);
    if (s->planar_screen && !(s->screen[0] > 0 && s->screen[1] > 0))
        return eng_fail(err, ENG_ERR_PARAM, "%s: screen %g x %g m must be > 0", n, s->screen[0], s->screen[1]);
    return ENG_OK;
}
