/* eng_scenefile.c - scene files: JSON in millimetres, nanometres and degrees
 * (format in assets/scenes/README.md) read into an eng_scene in SI units.
 *
 * Strict by design: an unknown or misplaced key, a wrong type or length, a
 * value out of range is an ENG_ERR_PARSE naming "file:line:column: key.path".
 * This file is the schema, one reader per section; the JSON layer under it
 * (positions, messages, typed values) is eng_scenefile_json.c. The scene is
 * built aside and copied out only on success. */
#include "eng_scene.h"
#include "eng_scenefile_json.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Units: SI = file value * scale. */
#define MM 1e-3 /* the built-ins write x * 1e-3: the same rounding */
#define UM 1e-6
#define PER_MM 1e3 /* rad/mm to rad/m */

/* Limits that eng_scene_check or alf would also refuse, said here with the
 * key's position. */
#define SF_MAX_SLITS 100000   /* alf_transformer_create's slit count */
#define SF_MAX_LOG_DECADES 20 /* eng_scene_check's log tonemap range */
#define SF_RENDER_DIM 512     /* the built-ins' render width and height (eng_scene.c) */
/* alf_occluder wants an orthonormal frame: a typo here would shear the
 * pattern, while typed decimals like (0.6, 0.8, 0) still pass. */
#define SF_UNIT_EPS 1e-9

/* An object whose "type" (one of names) picks its keys: every key must be in
 * all (whose names the object in messages), then in by_kind[type]. */
static eng_result typed_keys(const sf *f, const json_t *v, const char *path, const char *const *all, const char *whose,
                             const char *const *names, const char *const *const *by_kind, int *kind)
{
    char what[48];
    TRY(eng_sf_check_keys(f, v, path, all, whose));
    TRY(eng_sf_enum_key(f, v, path, "type", 1, names, kind));
    snprintf(what, sizeof what, "type \"%s\"", names[*kind]);
    return eng_sf_check_keys(f, v, path, by_kind[*kind], what);
}

/* A key that may be the string "auto": 1 if it is, 0 if absent or another
 * type (for the caller's reader), an error for any other string. */
static eng_result auto_key(const sf *f, const json_t *obj, const char *path, const char *key, const char *fmt,
                           int *is_auto)
{
    const json_t *x = json_object_get(obj, key);
    *is_auto = 0;
    if (!x || !json_is_string(x)) return ENG_OK;
    if (strcmp(json_string_value(x), "auto")) return eng_sf_fail_key(f, path, key, fmt, json_string_value(x));
    *is_auto = 1;
    return ENG_OK;
}

/* ------------------------------------------------------- camera, screen */

static const char *const proj_names[] = {"perspective", "ortho", NULL};

static eng_result parse_camera(const sf *f, const json_t *v, const char *path, eng_camera *c)
{
    static const char *const all[] = {"projection", "eye_mm",  "target_mm", "up",      "fovy_deg",
                                      "aspect",     "size_mm", "znear_mm",  "zfar_mm", NULL};
    static const char *const persp[] = {"projection", "eye_mm",   "target_mm", "up", "fovy_deg",
                                        "aspect",     "znear_mm", "zfar_mm",   NULL};
    static const char *const ortho[] = {"projection", "eye_mm",   "target_mm", "up",
                                        "size_mm",    "znear_mm", "zfar_mm",   NULL};
    int proj = ENG_PROJ_PERSPECTIVE;
    TRY(eng_sf_need_object(f, v, path));
    TRY(eng_sf_check_keys(f, v, path, all, "a camera"));
    TRY(eng_sf_enum_key(f, v, path, "projection", 0, proj_names, &proj));
    TRY(eng_sf_check_keys(f, v, path, proj == ENG_PROJ_ORTHO ? ortho : persp,
                          proj == ENG_PROJ_ORTHO ? "an ortho camera" : "a perspective camera"));
    memset(c, 0, sizeof *c);
    c->proj = (eng_projection)proj;
    TRY(eng_sf_vec_key(f, v, path, "eye_mm", 3, NUM_REQ, MM, c->eye, NULL));
    TRY(eng_sf_vec_key(f, v, path, "target_mm", 3, NUM_REQ, MM, c->target, NULL));
    if (c->eye[0] == c->target[0] && c->eye[1] == c->target[1] && c->eye[2] == c->target[2])
        return eng_sf_fail_key(f, path, "target_mm", "equals eye_mm");
    TRY(eng_sf_vec_key(f, v, path, "up", 3, NUM_NONZERO, 1.0, c->up, NULL));
    if (proj == ENG_PROJ_PERSPECTIVE) {
        double deg = 0;
        TRY(eng_sf_num_key(f, v, path, "fovy_deg", NUM_REQ, 1.0, &deg, NULL));
        if (!(deg > 0 && deg < 180)) return eng_sf_fail_key(f, path, "fovy_deg", "%g must be in (0, 180)", deg);
        c->fovy = deg * ENG_PI / 180; /* the built-ins' order of operations */
        TRY(eng_sf_num_key(f, v, path, "aspect", NUM_POS, 1.0, &c->aspect, NULL));
    } else {
        double sz[2];
        TRY(eng_sf_vec_key(f, v, path, "size_mm", 2, NUM_REQ | NUM_POS, MM, sz, NULL));
        c->sx = sz[0], c->sy = sz[1];
    }
    int znear_flags = NUM_REQ | (proj == ENG_PROJ_PERSPECTIVE ? NUM_POS : 0);
    TRY(eng_sf_num_key(f, v, path, "znear_mm", znear_flags, MM, &c->znear, NULL));
    TRY(eng_sf_num_key(f, v, path, "zfar_mm", NUM_REQ, MM, &c->zfar, NULL));
    if (!(c->zfar > c->znear))
        return eng_sf_fail_key(f, path, "zfar_mm", "%g must be > znear_mm %g", c->zfar / MM, c->znear / MM);
    return ENG_OK;
}

static eng_result parse_screen(const sf *f, const json_t *v, const char *path, eng_scene *s)
{
    static const char *const keys[] = {"size_mm", "centre_mm", "normal", "up", NULL};
    double size[2], centre[3], normal[3], up[3] = {0, 0, 0};
    TRY(eng_sf_need_object(f, v, path));
    TRY(eng_sf_check_keys(f, v, path, keys, "a screen"));
    TRY(eng_sf_vec_key(f, v, path, "size_mm", 2, NUM_REQ | NUM_POS, MM, size, NULL));
    TRY(eng_sf_vec_key(f, v, path, "centre_mm", 3, NUM_REQ, MM, centre, NULL));
    TRY(eng_sf_vec_key(f, v, path, "normal", 3, NUM_REQ | NUM_NONZERO, 1.0, normal, NULL));
    TRY(eng_sf_vec_key(f, v, path, "up", 3, NUM_NONZERO, 1.0, up, NULL));
    s->planar_screen = 1;
    s->screen[0] = size[0], s->screen[1] = size[1];
    s->camera = eng_camera_screen(centre, normal, up, size[0], size[1]);
    return ENG_OK;
}

/* --------------------------------------------------------- meshes, lights */

static const char *const mesh_names[] = {"plane", "box", "room", "wavy", "obj", NULL};

static eng_result parse_wave(const sf *f, const json_t *v, const char *path, eng_wave *w)
{
    static const char *const keys[] = {"amp_mm", "k_rad_per_mm", "omega", "phase_deg", NULL};
    double k[2];
    TRY(eng_sf_need_object(f, v, path));
    TRY(eng_sf_check_keys(f, v, path, keys, "a wave"));
    memset(w, 0, sizeof *w);
    TRY(eng_sf_num_key(f, v, path, "amp_mm", NUM_REQ, MM, &w->amp, NULL));
    TRY(eng_sf_vec_key(f, v, path, "k_rad_per_mm", 2, NUM_REQ, PER_MM, k, NULL));
    w->kx = k[0], w->ky = k[1];
    TRY(eng_sf_num_key(f, v, path, "omega", 0, 1.0, &w->omega, NULL));
    double deg = 0;
    TRY(eng_sf_num_key(f, v, path, "phase_deg", 0, 1.0, &deg, NULL));
    w->phase = deg * ENG_PI / 180;
    return ENG_OK;
}

/* OBJ paths are relative to the scene file's directory. */
static eng_result parse_obj_path(const sf *f, const json_t *v, const char *path, eng_mesh_spec *m)
{
    char p[SF_PATH];
    json_t *o = json_object_get(v, "path");
    if (!o) return eng_sf_missing(f, path, "path");
    eng_sf_join(p, path, "path");
    TRY(eng_sf_want(f, o, p, json_is_string(o), "a string"));
    const char *s = json_string_value(o);
    if (!s[0]) return eng_sf_fail(f, p, "is empty");
    const char *slash = strrchr(f->path, '/');
    size_t dl = s[0] == '/' || !slash ? 0 : (size_t)(slash - f->path) + 1;
    size_t sl = strlen(s);
    if (dl + sl >= sizeof m->obj_path)
        return eng_sf_fail(f, p, "\"%.40s...\" is longer than %zu bytes with the scene's directory", s,
                           sizeof m->obj_path - 1);
    memcpy(m->obj_path, f->path, dl);
    memcpy(m->obj_path + dl, s, sl + 1);
    return ENG_OK;
}

static eng_result parse_plane(const sf *f, const json_t *v, const char *path, eng_plane_desc *d)
{
    char p[SF_PATH], q[SF_PATH];
    double sz[2];
    TRY(eng_sf_vec_key(f, v, path, "centre_mm", 3, NUM_REQ, MM, d->centre, NULL));
    TRY(eng_sf_vec_key(f, v, path, "u", 3, NUM_NONZERO, 1.0, d->u, NULL));
    TRY(eng_sf_vec_key(f, v, path, "v", 3, NUM_NONZERO, 1.0, d->v, NULL));
    TRY(eng_sf_vec_key(f, v, path, "size_mm", 2, NUM_REQ | NUM_POS, MM, sz, NULL));
    d->size_u = sz[0], d->size_v = sz[1];
    json_t *dv = json_object_get(v, "div");
    if (!dv) return ENG_OK;
    eng_sf_join(p, path, "div");
    if (!json_is_array(dv) || json_array_size(dv) != 2)
        return eng_sf_fail(f, p, "expected an array of 2 integers, got %s%s", eng_sf_what(dv),
                           json_is_array(dv) ? " of another length" : "");
    int du = 0, dvv = 0;
    eng_sf_join_idx(q, p, 0);
    TRY(eng_sf_int_value(f, json_array_get(dv, 0), q, 1, ENG_MESH_MAX_DIV, &du));
    eng_sf_join_idx(q, p, 1);
    TRY(eng_sf_int_value(f, json_array_get(dv, 1), q, 1, ENG_MESH_MAX_DIV, &dvv));
    d->div_u = du, d->div_v = dvv;
    return ENG_OK;
}

static eng_result parse_wavy(const sf *f, const json_t *v, const char *path, eng_wavy_desc *d)
{
    char p[SF_PATH], q[SF_PATH];
    double sz[2] = {0, 0};
    TRY(eng_sf_vec_key(f, v, path, "centre_mm", 3, 0, MM, d->centre, NULL));
    TRY(eng_sf_vec_key(f, v, path, "u", 3, NUM_NONZERO, 1.0, d->u, NULL));
    TRY(eng_sf_vec_key(f, v, path, "v", 3, NUM_NONZERO, 1.0, d->v, NULL));
    TRY(eng_sf_vec_key(f, v, path, "size_mm", 2, NUM_POS, MM, sz, NULL));
    d->size_u = sz[0], d->size_v = sz[1];
    TRY(eng_sf_int_key(f, v, path, "res", 0, 1, ENG_MESH_MAX_DIV, &d->res));
    json_t *w = json_object_get(v, "waves");
    if (!w) return ENG_OK;
    eng_sf_join(p, path, "waves");
    TRY(eng_sf_want(f, w, p, json_is_array(w), "an array"));
    if (json_array_size(w) > ENG_WAVY_MAX_WAVES)
        return eng_sf_fail(f, p, "%zu waves, at most %d", json_array_size(w), ENG_WAVY_MAX_WAVES);
    for (size_t i = 0; i < json_array_size(w); i++) {
        eng_sf_join_idx(q, p, i);
        TRY(parse_wave(f, json_array_get(w, i), q, &d->waves[i]));
    }
    d->nwaves = (int)json_array_size(w);
    return ENG_OK;
}

static eng_result parse_mesh(const sf *f, const json_t *v, const char *path, eng_mesh_spec *m)
{
    static const char *const all[] = {"type", "albedo", "centre_mm", "u",        "v",         "size_mm", "div",
                                      "res",  "waves",  "path",      "scale_mm", "offset_mm", NULL};
    static const char *const plane[] = {"type", "albedo", "centre_mm", "u", "v", "size_mm", "div", NULL};
    static const char *const box[] = {"type", "albedo", "centre_mm", "size_mm", "div", NULL};
    static const char *const wavy[] = {"type", "albedo", "centre_mm", "u", "v", "size_mm", "res", "waves", NULL};
    static const char *const obj[] = {"type", "albedo", "path", "scale_mm", "offset_mm", NULL};
    static const char *const *const by_kind[] = {plane, box, box, wavy, obj};
    int kind = 0;
    TRY(eng_sf_need_object(f, v, path));
    TRY(typed_keys(f, v, path, all, "a mesh", mesh_names, by_kind, &kind));
    memset(m, 0, sizeof *m);
    m->kind = (eng_mesh_kind)kind;
    double alb[3] = {ENG_DEFAULT_ALBEDO, ENG_DEFAULT_ALBEDO, ENG_DEFAULT_ALBEDO};
    TRY(eng_sf_vec_key(f, v, path, "albedo", 3, NUM_UNIT, 1.0, alb, NULL));
    for (int c = 0; c < 3; c++) m->albedo[c] = (float)alb[c];
    switch (m->kind) {
    case ENG_MESH_PLANE: return parse_plane(f, v, path, &m->plane);
    case ENG_MESH_BOX:
    case ENG_MESH_ROOM:
        TRY(eng_sf_vec_key(f, v, path, "centre_mm", 3, NUM_REQ, MM, m->box.centre, NULL));
        TRY(eng_sf_vec_key(f, v, path, "size_mm", 3, NUM_REQ | NUM_POS, MM, m->box.size, NULL));
        /* inward stays 0 as in the built-ins: eng_frame takes it from the kind. */
        return eng_sf_int_key(f, v, path, "div", 0, 1, ENG_MESH_MAX_DIV, &m->box.div);
    case ENG_MESH_WAVY: return parse_wavy(f, v, path, &m->wavy);
    case ENG_MESH_OBJ:
        TRY(parse_obj_path(f, v, path, m));
        TRY(eng_sf_num_key(f, v, path, "scale_mm", NUM_POS, MM, &m->obj_scale, NULL));
        return eng_sf_vec_key(f, v, path, "offset_mm", 3, 0, MM, m->obj_offset, NULL);
    }
    return ENG_OK;
}

static eng_result parse_light(const sf *f, const json_t *v, const char *path, eng_light *l)
{
    static const char *const keys[] = {"position_mm", "power", "visible", NULL};
    TRY(eng_sf_need_object(f, v, path));
    TRY(eng_sf_check_keys(f, v, path, keys, "a light"));
    memset(l, 0, sizeof *l);
    TRY(eng_sf_vec_key(f, v, path, "position_mm", 3, NUM_REQ, MM, l->pos, NULL));
    TRY(eng_sf_vec_key(f, v, path, "power", 3, NUM_REQ | NUM_NONNEG, 1.0, l->power, NULL));
    return eng_sf_bool_key(f, v, path, "visible", &l->visible);
}

/* An array of at most max objects, each parsed by fn into out[i * size]. */
static eng_result parse_list(const sf *f, const json_t *v, const char *path, int max, void *out, size_t size,
                             eng_result (*fn)(const sf *, const json_t *, const char *, void *), int *n)
{
    char p[SF_PATH];
    TRY(eng_sf_want(f, v, path, json_is_array(v), "an array"));
    if (json_array_size(v) > (size_t)max)
        return eng_sf_fail(f, path, "%zu entries, at most %d", json_array_size(v), max);
    for (size_t i = 0; i < json_array_size(v); i++) {
        eng_sf_join_idx(p, path, i);
        TRY(fn(f, json_array_get(v, i), p, (char *)out + i * size));
    }
    *n = (int)json_array_size(v);
    return ENG_OK;
}

static eng_result mesh_fn(const sf *f, const json_t *v, const char *p, void *out)
{
    return parse_mesh(f, v, p, out);
}

static eng_result light_fn(const sf *f, const json_t *v, const char *p, void *out)
{
    return parse_light(f, v, p, out);
}

/* ------------------------------------------------------ occluder, source */

static const char *const tx_names[] = {"open", "slits", "pinholes", "sin_grating", "bin_grating", "lens", NULL};

/* The keys of each kind but open (center_mm is read for all). */
static eng_result parse_axis_kind(const sf *f, const json_t *v, const char *path, alf_tx_desc *d)
{
    switch (d->kind) {
    case ALF_TX_OPEN: break;
    case ALF_TX_SLITS:
        TRY(eng_sf_num_key(f, v, path, "width_mm", NUM_REQ | NUM_POS, MM, &d->width, NULL));
        TRY(eng_sf_int_key(f, v, path, "count", 0, 1, SF_MAX_SLITS, &d->count));
        TRY(eng_sf_num_key(f, v, path, "separation_mm", (d->count > 1 ? NUM_REQ : 0) | NUM_POS, MM, &d->separation,
                           NULL));
        if (d->count > 1 && d->separation < d->width)
            return eng_sf_fail_key(f, path, "separation_mm", "%g is less than width_mm %g (slits overlap)",
                                   d->separation / MM, d->width / MM);
        break;
    case ALF_TX_PINHOLES:
        TRY(eng_sf_num_key(f, v, path, "separation_mm", NUM_REQ | NUM_POS, MM, &d->separation, NULL));
        break;
    case ALF_TX_SIN_GRATING:
        TRY(eng_sf_num_key(f, v, path, "width_mm", NUM_REQ | NUM_POS, MM, &d->width, NULL));
        TRY(eng_sf_num_key(f, v, path, "pitch_mm", NUM_REQ | NUM_POS, MM, &d->pitch, NULL));
        TRY(eng_sf_num_key(f, v, path, "modulation", NUM_REQ | NUM_UNIT, 1.0, &d->modulation, NULL));
        break;
    case ALF_TX_BIN_GRATING:
        TRY(eng_sf_num_key(f, v, path, "width_mm", NUM_REQ | NUM_POS, MM, &d->width, NULL));
        TRY(eng_sf_num_key(f, v, path, "pitch_mm", NUM_REQ | NUM_POS, MM, &d->pitch, NULL));
        TRY(eng_sf_num_key(f, v, path, "duty", NUM_REQ | NUM_DUTY, 1.0, &d->duty, NULL));
        if (d->width < d->pitch)
            return eng_sf_fail_key(f, path, "width_mm", "%g is less than one pitch_mm %g", d->width / MM,
                                   d->pitch / MM);
        break;
    case ALF_TX_LENS:
        TRY(eng_sf_num_key(f, v, path, "width_mm", NUM_REQ | NUM_POS, MM, &d->width, NULL));
        TRY(eng_sf_num_key(f, v, path, "focal_mm", NUM_REQ | NUM_POS, MM, &d->focal, NULL));
        break;
    case ALF_TX_SAMPLED: break;
    }
    return ENG_OK;
}

static eng_result parse_axis(const sf *f, const json_t *v, const char *path, alf_tx_desc *d)
{
    static const char *const all[] = {"type",     "center_mm", "width_mm",   "separation_mm", "count",
                                      "pitch_mm", "duty",      "modulation", "focal_mm",      NULL};
    static const char *const open[] = {"type", "center_mm", NULL};
    static const char *const slits[] = {"type", "center_mm", "width_mm", "count", "separation_mm", NULL};
    static const char *const pinholes[] = {"type", "center_mm", "separation_mm", NULL};
    static const char *const sin[] = {"type", "center_mm", "width_mm", "pitch_mm", "modulation", NULL};
    static const char *const bin[] = {"type", "center_mm", "width_mm", "pitch_mm", "duty", NULL};
    static const char *const lens[] = {"type", "center_mm", "width_mm", "focal_mm", NULL};
    static const char *const *const by_kind[] = {open, slits, pinholes, sin, bin, lens};
    int kind = 0;
    TRY(eng_sf_need_object(f, v, path));
    TRY(typed_keys(f, v, path, all, "an occluder axis", tx_names, by_kind, &kind));
    memset(d, 0, sizeof *d);
    d->kind = (alf_tx_kind)kind;
    TRY(eng_sf_num_key(f, v, path, "center_mm", 0, MM, &d->center, NULL));
    return parse_axis_kind(f, v, path, d);
}

static eng_result unit_vector(const sf *f, const char *path, const char *key, const double u[3])
{
    if (fabs(sqrt(eng_dot3(u, u)) - 1) > SF_UNIT_EPS)
        return eng_sf_fail_key(f, path, key, "(%g, %g, %g) must be a unit vector", u[0], u[1], u[2]);
    return ENG_OK;
}

/* occluder.key, an axis, required. */
static eng_result axis_key(const sf *f, const json_t *v, const char *path, const char *key, alf_tx_desc *d)
{
    char p[SF_PATH];
    json_t *a = json_object_get(v, key);
    if (!a) return eng_sf_missing(f, path, key);
    eng_sf_join(p, path, key);
    return parse_axis(f, a, p, d);
}

static eng_result parse_occluder(const sf *f, const json_t *v, const char *path, eng_scene *s)
{
    static const char *const keys[] = {"origin_mm", "u", "v", "x", "y", NULL};
    if (json_is_null(v)) {
        s->has_occluder = 0;
        return ENG_OK;
    }
    TRY(eng_sf_want(f, v, path, json_is_object(v), "an object or null"));
    TRY(eng_sf_check_keys(f, v, path, keys, "the occluder"));
    alf_occluder o;
    memset(&o, 0, sizeof o);
    TRY(eng_sf_vec_key(f, v, path, "origin_mm", 3, NUM_REQ, MM, o.origin, NULL));
    TRY(eng_sf_vec_key(f, v, path, "u", 3, NUM_REQ, 1.0, o.u, NULL));
    TRY(eng_sf_vec_key(f, v, path, "v", 3, NUM_REQ, 1.0, o.v, NULL));
    TRY(unit_vector(f, path, "u", o.u));
    TRY(unit_vector(f, path, "v", o.v));
    if (fabs(eng_dot3(o.u, o.v)) > SF_UNIT_EPS)
        return eng_sf_fail_key(f, path, "v", "must be orthogonal to u (u . v = %g)", eng_dot3(o.u, o.v));
    TRY(axis_key(f, v, path, "x", &o.x));
    TRY(axis_key(f, v, path, "y", &o.y));
    s->occluder = o;
    s->has_occluder = 1;
    return ENG_OK;
}

static const char *const src_names[] = {"plane", "point", NULL};

static eng_result parse_source(const sf *f, const json_t *v, const char *path, eng_scene *s)
{
    static const char *const all[] = {"type", "direction", "position_mm", "scale", NULL};
    static const char *const plane[] = {"type", "direction", "scale", NULL};
    static const char *const point[] = {"type", "position_mm", "scale", NULL};
    static const char *const *const by_kind[] = {plane, point};
    int kind = 0;
    TRY(eng_sf_need_object(f, v, path));
    TRY(typed_keys(f, v, path, all, "a source", src_names, by_kind, &kind));
    alf_source src;
    memset(&src, 0, sizeof src);
    src.kind = (alf_source_kind)kind;
    if (kind == ALF_SOURCE_PLANE) {
        TRY(eng_sf_vec_key(f, v, path, "direction", 3, NUM_REQ | NUM_NONZERO, 1.0, src.dir, NULL));
    } else {
        TRY(eng_sf_vec_key(f, v, path, "position_mm", 3, NUM_REQ, MM, src.pos, NULL));
    }
    double scale = 1.0;
    TRY(eng_sf_num_key(f, v, path, "scale", NUM_NONNEG, 1.0, &scale, NULL));
    s->source = src;
    s->source_scale = scale;
    return ENG_OK;
}

/* ------------------------------------------------ wavelengths, shading */

static eng_result parse_wavelengths(const sf *f, const json_t *v, const char *path, alf_spectrum *sp, int *autocount)
{
    static const char *const all[] = {"nm", "count", "from_nm", "to_nm", NULL};
    static const char *const one[] = {"nm", NULL};
    static const char *const band[] = {"count", "from_nm", "to_nm", NULL};
    char p[SF_PATH];
    alf_error ae;
    int n = 1;
    double lo = 0, hi = 0;
    TRY(eng_sf_need_object(f, v, path));
    TRY(eng_sf_check_keys(f, v, path, all, "wavelengths"));
    if (json_object_get(v, "nm")) {
        TRY(eng_sf_check_keys(f, v, path, one, "one wavelength"));
        TRY(eng_sf_num_key(f, v, path, "nm", NUM_REQ | NUM_POS, 1.0, &lo, NULL));
        eng_sf_join(p, path, "nm");
    } else {
        TRY(eng_sf_check_keys(f, v, path, band, "a band of wavelengths"));
        /* "auto": the planner's colour test picks it (ENG_AUTO_WAVELENGTHS until it runs) */
        int is_auto;
        TRY(auto_key(f, v, path, "count", "\"%s\" must be \"auto\" or an integer", &is_auto));
        if (is_auto) {
            *autocount = 1;
            n = ENG_AUTO_WAVELENGTHS;
        } else {
            TRY(eng_sf_int_key(f, v, path, "count", 1, 2, ALF_MAX_WAVELENGTHS, &n));
        }
        TRY(eng_sf_num_key(f, v, path, "from_nm", NUM_REQ | NUM_POS, 1.0, &lo, NULL));
        TRY(eng_sf_num_key(f, v, path, "to_nm", NUM_REQ | NUM_POS, 1.0, &hi, NULL));
        if (!(hi > lo)) return eng_sf_fail_key(f, path, "to_nm", "%g must be > from_nm %g", hi, lo);
        eng_sf_join(p, path, "count");
    }
    if (alf_spectrum_make(sp, n, lo, hi, &ae)) return eng_sf_fail(f, p, "%s", ae.msg);
    return ENG_OK;
}

static const char *const shade_names[] = {"surface", "lens_edge", "fabric", NULL};

static eng_result parse_shading(const sf *f, const json_t *v, const char *path, eng_scene *s)
{
    static const char *const all[] = {"type", "focal_mm", "pixel_pitch_um", NULL};
    static const char *const surface[] = {"type", NULL};
    static const char *const lens[] = {"type", "focal_mm", "pixel_pitch_um", NULL};
    static const char *const fabric[] = {"type", "pixel_pitch_um", NULL};
    static const char *const *const by_kind[] = {surface, lens, fabric};
    int kind = 0;
    double focal = 0, pitch = 0;
    if (json_is_string(v)) {
        /* Shorthand for {"type": ...}; lens_edge needs focal_mm so must be an object. */
        TRY(eng_sf_enum_value(f, v, path, shade_names, &kind));
    } else {
        TRY(eng_sf_want(f, v, path, json_is_object(v), "a string or an object"));
        TRY(typed_keys(f, v, path, all, "shading", shade_names, by_kind, &kind));
        int focal_flags = (kind == ENG_SHADE_LENS_EDGE ? NUM_REQ : 0) | NUM_POS;
        TRY(eng_sf_num_key(f, v, path, "focal_mm", focal_flags, MM, &focal, NULL));
        TRY(eng_sf_num_key(f, v, path, "pixel_pitch_um", NUM_POS, UM, &pitch, NULL));
    }
    if (kind == ENG_SHADE_LENS_EDGE && !(focal > 0)) return eng_sf_missing(f, path, "focal_mm (shading \"lens_edge\")");
    s->shading = (eng_shading)kind;
    s->focal = focal;
    s->pixel_pitch = pitch;
    return ENG_OK;
}

/* --------------------------------------------------------------- render */

static const char *const method_names[] = {"auto", "brute", "separable", "table", NULL}; /* index = alf_method */
static const char *const tone_names[] = {"exposure", "log", NULL};

/* The built-ins' render defaults: a section replaces them all. */
static void render_defaults(eng_render_settings *r)
{
    memset(r, 0, sizeof *r);
    r->w = r->h = SF_RENDER_DIM;
    r->method = ALF_METHOD_TABLE;
    r->tonemap = ENG_TONE_EXPOSURE;
}

static eng_result parse_render(const sf *f, const json_t *v, const char *path, eng_render_settings *r)
{
    static const char *const keys[] = {"width",    "height",  "method",    "samples", "tol",
                                       "exposure", "tonemap", "log_range", "tile",    "inset", NULL};
    int m = ALF_METHOD_TABLE, t = ENG_TONE_EXPOSURE, is_auto;
    TRY(eng_sf_need_object(f, v, path));
    TRY(eng_sf_check_keys(f, v, path, keys, "render"));
    render_defaults(r);
    TRY(eng_sf_int_key(f, v, path, "width", 0, 1, ENG_MAX_DIM, &r->w));
    TRY(eng_sf_int_key(f, v, path, "height", 0, 1, ENG_MAX_DIM, &r->h));
    TRY(eng_sf_enum_key(f, v, path, "method", 0, method_names, &m));
    r->method = (alf_method)m;
    TRY(auto_key(f, v, path, "samples", "\"%.40s\" must be \"auto\" or an integer", &is_auto));
    if (!is_auto) TRY(eng_sf_int_key(f, v, path, "samples", 0, 1, SF_MAX_INT, &r->samples));
    TRY(eng_sf_num_key(f, v, path, "tol", NUM_POS, 1.0, &r->tol, NULL));
    if (!(r->tol < 1)) return eng_sf_fail_key(f, path, "tol", "%g must be < 1", r->tol);
    TRY(auto_key(f, v, path, "exposure", "\"%.40s\" must be \"auto\" or a number > 0", &is_auto));
    if (!is_auto) TRY(eng_sf_num_key(f, v, path, "exposure", NUM_POS, 1.0, &r->exposure, NULL));
    TRY(eng_sf_enum_key(f, v, path, "tonemap", 0, tone_names, &t));
    r->tonemap = (eng_tonemap)t;
    TRY(eng_sf_num_key(f, v, path, "log_range", NUM_POS, 1.0, &r->log_range, NULL));
    if (!(r->log_range <= SF_MAX_LOG_DECADES))
        return eng_sf_fail_key(f, path, "log_range", "%g decades must be <= %d", r->log_range, SF_MAX_LOG_DECADES);
    TRY(eng_sf_bool_key(f, v, path, "inset", &r->inset));
    return eng_sf_int_key(f, v, path, "tile", 0, ENG_TILE_MIN, ENG_TILE_MAX, &r->tile);
}

/* ---------------------------------------------------------------- scene */

/* "base": a built-in to start from; without one, what no default can stand for. */
static eng_result parse_base(const sf *f, const json_t *root, eng_scene *s, int *based)
{
    json_t *v = json_object_get(root, "base");
    *based = 0;
    if (v) {
        TRY(eng_sf_want(f, v, "base", json_is_string(v), "a string"));
        const char *b = json_string_value(v);
        char list[128];
        for (int i = 0; eng_scene_names[i]; i++)
            if (!strcmp(b, eng_scene_names[i])) *based = 1;
        eng_sf_name_list(list, sizeof list, eng_scene_names, 0);
        if (!*based) return eng_sf_fail(f, "base", "\"%.40s\" is not a built-in scene (%s)", b, list);
        eng_error be;
        if (eng_scene_builtin(b, NULL, s, &be)) return eng_sf_fail(f, "base", "%s", be.msg);
        return ENG_OK;
    }
    s->source_scale = 1.0;
    render_defaults(&s->render);
    static const char *const required[] = {"meshes", "wavelengths", NULL};
    for (int i = 0; required[i]; i++)
        if (!json_object_get(root, required[i])) return eng_sf_fail(f, "", "missing key %s (no \"base\")", required[i]);
    if (!json_object_get(root, "camera") && !json_object_get(root, "screen"))
        return eng_sf_fail(f, "", "missing key camera or screen (no \"base\")");
    if (json_object_get(root, "occluder") && !json_is_null(json_object_get(root, "occluder")) &&
        !json_object_get(root, "source"))
        return eng_sf_fail(f, "occluder", "an occluder needs a source (missing key source)");
    return ENG_OK;
}

/* "name", else the base's, else the file's stem. */
static eng_result parse_name(const sf *f, const json_t *root, eng_scene *s, int based)
{
    json_t *v = json_object_get(root, "name");
    if (v) {
        TRY(eng_sf_want(f, v, "name", json_is_string(v), "a string"));
        size_t l = strlen(json_string_value(v));
        if (l == 0 || l >= sizeof s->name)
            return eng_sf_fail(f, "name", "length %zu must be 1..%zu bytes", l, sizeof s->name - 1);
        memcpy(s->name, json_string_value(v), l + 1);
    } else if (!based) {
        const char *b = strrchr(f->path, '/');
        b = b ? b + 1 : f->path;
        size_t l = strcspn(b, ".");
        if (l >= sizeof s->name) l = sizeof s->name - 1;
        memcpy(s->name, b, l);
        s->name[l] = 0;
        if (!l) snprintf(s->name, sizeof s->name, "scene");
    }
    return ENG_OK;
}

static eng_result parse_view(const sf *f, const json_t *root, eng_scene *s)
{
    json_t *cam = json_object_get(root, "camera"), *scr = json_object_get(root, "screen");
    if (cam && scr) return eng_sf_fail(f, "screen", "camera and screen are exclusive: a screen sets the camera");
    if (cam) {
        TRY(parse_camera(f, cam, "camera", &s->camera));
        s->planar_screen = 0;
        s->screen[0] = s->screen[1] = 0;
    }
    if (scr) TRY(parse_screen(f, scr, "screen", s));
    return ENG_OK;
}

static eng_result parse_scene(sf *f, const json_t *root, eng_scene *s)
{
    static const char *const keys[] = {"name",    "base",    "camera",   "screen", "meshes",
                                       "lights",  "ambient", "occluder", "source", "wavelengths",
                                       "shading", "time",    "shadows",  "render", NULL};
    json_t *v;
    if (!json_is_object(root)) return eng_sf_fail(f, "", "the top level must be an object, got %s", eng_sf_what(root));
    TRY(eng_sf_check_keys(f, root, "", keys, "a scene"));

    memset(s, 0, sizeof *s);
    int based;
    TRY(parse_base(f, root, s, &based));
    TRY(parse_name(f, root, s, based));
    TRY(parse_view(f, root, s));
    if ((v = json_object_get(root, "meshes"))) {
        memset(s->meshes, 0, sizeof s->meshes);
        TRY(parse_list(f, v, "meshes", ENG_SCENE_MAX_MESHES, s->meshes, sizeof s->meshes[0], mesh_fn, &s->nmeshes));
    }
    if ((v = json_object_get(root, "lights"))) {
        memset(s->lights, 0, sizeof s->lights);
        TRY(parse_list(f, v, "lights", ENG_SCENE_MAX_LIGHTS, s->lights, sizeof s->lights[0], light_fn, &s->nlights));
    }
    TRY(eng_sf_vec_key(f, root, "", "ambient", 3, NUM_NONNEG, 1.0, s->ambient, NULL));
    if ((v = json_object_get(root, "occluder"))) TRY(parse_occluder(f, v, "occluder", s));
    if ((v = json_object_get(root, "source"))) TRY(parse_source(f, v, "source", s));
    if ((v = json_object_get(root, "wavelengths")))
        TRY(parse_wavelengths(f, v, "wavelengths", &s->spectrum, &s->spectrum_auto));
    if ((v = json_object_get(root, "shading"))) TRY(parse_shading(f, v, "shading", s));
    TRY(eng_sf_num_key(f, root, "", "time", 0, 1.0, &s->time, NULL));
    TRY(eng_sf_bool_key(f, root, "", "shadows", &s->shadows));
    if ((v = json_object_get(root, "render"))) TRY(parse_render(f, v, "render", &s->render));
    return ENG_OK;
}

eng_result eng_scene_load(const char *path, eng_scene *s, eng_error *err)
{
    if (!path || !*path) return eng_fail(err, ENG_ERR_PARAM, "scene file path is empty");
    if (!s) return eng_fail(err, ENG_ERR_PARAM, "scene output is NULL");
    sf f;
    json_t *root;
    eng_result r = eng_sf_open(&f, path, err, &root);
    if (r) {
        eng_sf_close(&f);
        return r;
    }
    eng_scene *tmp = malloc(sizeof *tmp);
    r = tmp ? parse_scene(&f, root, tmp) : eng_fail(err, ENG_ERR_ALLOC, "out of memory for a scene");
    if (!r) {
        eng_error ce;
        r = eng_scene_check(tmp, &ce);
        if (r) eng_fail(err, r, "%s: %s", f.name, ce.msg);
    }
    if (!r) *s = *tmp;
    free(tmp);
    json_decref(root);
    eng_sf_close(&f);
    return r;
}
