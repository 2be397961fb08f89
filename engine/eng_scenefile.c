/* eng_scenefile.c - scene files: JSON in millimetres, nanometres and degrees
 * (format in assets/scenes/README.md) read into an eng_scene in SI units.
 *
 * Strict by design: an unknown or misplaced key, a wrong type or length, a
 * value out of range is an ENG_ERR_PARSE naming "file:line:column: key.path".
 * jansson gives positions for syntax errors only, so a second, tiny scanner
 * walks the (already validated) text once and records the position of every
 * key and array element under its path; messages look the path up there.
 * The scene is built aside and copied out only on success. */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif
#include "eng_internal.h"
#include "eng_scene.h"

#include <errno.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SF_PATH 160                 /* longest key path kept for messages */
#define SF_MAX_BYTES (16L << 20)    /* a scene file is a few kB; refuse runaway input */
#define SF_MAX_POS 65536            /* positions recorded; beyond, messages fall back to a parent */
#define SF_MAX_INT 1000000          /* samples, counts: far beyond anything renderable */

#define TRY(x) do { eng_result r_ = (x); if (r_) return r_; } while (0)

typedef struct sf_pos {
    char *path;
    int line, col;
} sf_pos;

/* One scene file being read. */
typedef struct sf {
    char name[112];         /* the file as messages name it */
    const char *path;       /* as given, for the directory of relative OBJ paths */
    const char *text;
    size_t len;
    sf_pos *pos;
    size_t npos, cap;
    eng_error *err;
} sf;

/* ------------------------------------------------------------ positions */

typedef struct sf_scan {
    sf *f;
    const char *t;
    size_t n, i;
    int line, col;
    char path[SF_PATH];
    int deep;               /* > 0 while the path overflowed: record nothing */
} sf_scan;

static void scan_adv(sf_scan *s)
{
    unsigned char c = (unsigned char)s->t[s->i++];
    if (c == '\n') s->line++, s->col = 1;
    else if ((c & 0xC0) != 0x80) s->col++;  /* columns in characters, like jansson */
}

static void scan_ws(sf_scan *s)
{
    while (s->i < s->n && strchr(" \t\r\n", s->t[s->i]) && s->t[s->i]) scan_adv(s);
}

static void scan_record(sf_scan *s, int line, int col)
{
    sf *f = s->f;
    if (s->deep || f->npos >= SF_MAX_POS) return;
    if (!eng_grow((void **)&f->pos, &f->cap, f->npos + 1, sizeof *f->pos)) return;
    size_t l = strlen(s->path);
    char *p = malloc(l + 1);
    if (!p) return;
    memcpy(p, s->path, l + 1);
    f->pos[f->npos++] = (sf_pos){ p, line, col };
}

/* A string token. With key set, its text (simple escapes undone) is appended
 * to the path as ".key"; a key using \u escapes then just is not found, and
 * messages use its parent. A path too long to hold records nothing below it. */
static int scan_string(sf_scan *s, int key, int *over)
{
    size_t l = strlen(s->path), k = l;
    *over = 0;
    if (s->i >= s->n || s->t[s->i] != '"') return 0;
    scan_adv(s);
    if (key && l) {
        if (k + 1 < SF_PATH) s->path[k++] = '.';
        else *over = 1;
    }
    while (s->i < s->n && s->t[s->i] != '"') {
        char c = s->t[s->i];
        if (c == '\\' && s->i + 1 < s->n) {
            scan_adv(s);
            c = s->t[s->i];
            if (c == 'n') c = '\n';
            else if (c == 't') c = '\t';
        }
        if (key) {
            if (k + 1 < SF_PATH) s->path[k++] = c;
            else *over = 1;
        }
        scan_adv(s);
    }
    s->path[k] = 0;
    s->deep += *over;
    if (s->i >= s->n) return 0;
    scan_adv(s);
    return 1;
}

static void scan_pop(sf_scan *s, size_t l, int over)
{
    s->path[l] = 0;
    s->deep -= over;
}

static int scan_value(sf_scan *s, int depth);

static int scan_object(sf_scan *s, int depth)
{
    scan_adv(s);  /* { */
    scan_ws(s);
    if (s->i < s->n && s->t[s->i] == '}') { scan_adv(s); return 1; }
    for (;;) {
        scan_ws(s);
        int line = s->line, col = s->col, over;
        size_t l = strlen(s->path);
        if (!scan_string(s, 1, &over)) return 0;
        scan_record(s, line, col);
        scan_ws(s);
        int ok = s->i < s->n && s->t[s->i] == ':';
        if (ok) {
            scan_adv(s);
            ok = scan_value(s, depth + 1);
        }
        scan_pop(s, l, over);
        if (!ok) return 0;
        scan_ws(s);
        if (s->i >= s->n) return 0;
        if (s->t[s->i] == '}') { scan_adv(s); return 1; }
        if (s->t[s->i] != ',') return 0;
        scan_adv(s);
    }
}

static int scan_array(sf_scan *s, int depth)
{
    scan_adv(s);  /* [ */
    scan_ws(s);
    if (s->i < s->n && s->t[s->i] == ']') { scan_adv(s); return 1; }
    for (size_t idx = 0;; idx++) {
        scan_ws(s);
        size_t l = strlen(s->path);
        int w = snprintf(s->path + l, SF_PATH - l, "[%zu]", idx);
        int over = w < 0 || (size_t)w >= SF_PATH - l;
        s->deep += over;
        scan_record(s, s->line, s->col);
        int ok = scan_value(s, depth + 1);
        scan_pop(s, l, over);
        if (!ok) return 0;
        scan_ws(s);
        if (s->i >= s->n) return 0;
        if (s->t[s->i] == ']') { scan_adv(s); return 1; }
        if (s->t[s->i] != ',') return 0;
        scan_adv(s);
    }
}

static int scan_value(sf_scan *s, int depth)
{
    scan_ws(s);
    if (s->i >= s->n || depth > 4096) return 0;
    char c = s->t[s->i];
    if (c == '{') return scan_object(s, depth);
    if (c == '[') return scan_array(s, depth);
    int over;
    if (c == '"') return scan_string(s, 0, &over);
    /* number or literal */
    while (s->i < s->n && !strchr(",]}: \t\r\n", s->t[s->i]) && s->t[s->i]) scan_adv(s);
    return 1;
}

/* Position of a path, else of its nearest recorded ancestor, else 1:1. */
static void sf_lookup(const sf *f, const char *path, int *line, int *col)
{
    char p[SF_PATH];
    snprintf(p, sizeof p, "%s", path);
    *line = 1, *col = 1;
    for (;;) {
        for (size_t i = 0; i < f->npos; i++)
            if (!strcmp(f->pos[i].path, p)) {
                *line = f->pos[i].line, *col = f->pos[i].col;
                return;
            }
        char *dot = strrchr(p, '.'), *br = strrchr(p, '[');
        char *cut = dot > br ? dot : br;
        if (!cut) return;
        *cut = 0;
    }
}

static eng_result sf_fail(const sf *f, const char *path, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static eng_result sf_fail(const sf *f, const char *path, const char *fmt, ...)
{
    char what[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    int line, col;
    sf_lookup(f, path, &line, &col);
    if (path[0])
        return eng_fail(f->err, ENG_ERR_PARSE, "%s:%d:%d: %s: %s", f->name, line, col, path, what);
    return eng_fail(f->err, ENG_ERR_PARSE, "%s:%d:%d: %s", f->name, line, col, what);
}

/* -------------------------------------------------------------- readers */

static void join(char dst[SF_PATH], const char *parent, const char *key)
{
    if (snprintf(dst, SF_PATH, "%s%s%s", parent, parent[0] ? "." : "", key) >= SF_PATH)
        dst[SF_PATH - 1] = 0;
}

static void join_idx(char dst[SF_PATH], const char *parent, size_t i)
{
    if (snprintf(dst, SF_PATH, "%s[%zu]", parent, i) >= SF_PATH)
        dst[SF_PATH - 1] = 0;
}

static const char *json_what(const json_t *v)
{
    switch (json_typeof(v)) {
    case JSON_OBJECT: return "an object";
    case JSON_ARRAY: return "an array";
    case JSON_STRING: return "a string";
    case JSON_INTEGER: return "an integer";
    case JSON_REAL: return "a number";
    case JSON_TRUE: return "true";
    case JSON_FALSE: return "false";
    case JSON_NULL: return "null";
    }
    return "?";
}

static eng_result want(const sf *f, const json_t *v, const char *path, int ok, const char *expected)
{
    if (ok) return ENG_OK;
    return sf_fail(f, path, "expected %s, got %s", expected, json_what(v));
}

/* Every key of obj must be in keys (NULL-terminated); `what` says whose keys
 * they are, for the message. */
static eng_result check_keys(const sf *f, const json_t *obj, const char *path, const char *const *keys,
                             const char *what)
{
    const char *k;
    json_t *v;
    json_object_foreach((json_t *)obj, k, v) {
        int found = 0;
        for (int i = 0; keys[i] && !found; i++) found = !strcmp(k, keys[i]);
        if (!found) {
            char p[SF_PATH], list[160] = "";
            size_t l = 0;
            for (int i = 0; keys[i] && l < sizeof list; i++)
                l += (size_t)snprintf(list + l, sizeof list - l, "%s%s", i ? ", " : "", keys[i]);
            join(p, path, k);
            return sf_fail(f, p, "unknown key for %s (keys: %s)", what, list);
        }
    }
    return ENG_OK;
}

static eng_result need_object(const sf *f, const json_t *v, const char *path)
{
    return want(f, v, path, json_is_object(v), "an object");
}

enum {
    NUM_ANY = 0,    /* finite */
    NUM_POS,        /* > 0 */
    NUM_NONNEG,     /* >= 0 */
    NUM_DUTY,       /* (0, 1] */
    NUM_UNIT,       /* [0, 1] */
    NUM_CHECK = 7,
    NUM_REQ = 8,    /* key must be present */
    NUM_NONZERO = 16 /* vectors: not all zero */
};

static eng_result check_range(const sf *f, const char *path, double x, int flags)
{
    switch (flags & NUM_CHECK) {
    case NUM_POS: if (!(x > 0)) return sf_fail(f, path, "%g must be > 0", x); break;
    case NUM_NONNEG: if (!(x >= 0)) return sf_fail(f, path, "%g must be >= 0", x); break;
    case NUM_DUTY: if (!(x > 0 && x <= 1)) return sf_fail(f, path, "%g must be in (0, 1]", x); break;
    case NUM_UNIT: if (!(x >= 0 && x <= 1)) return sf_fail(f, path, "%g must be in [0, 1]", x); break;
    }
    return ENG_OK;
}

static eng_result missing(const sf *f, const char *path, const char *key)
{
    return sf_fail(f, path, "missing key %s", key);
}

/* obj.key, a number, times scale into *out; absent: *out untouched (and an
 * error if NUM_REQ). *present (may be NULL) says which. */
static eng_result num_key(const sf *f, const json_t *obj, const char *path, const char *key, int flags,
                          double scale, double *out, int *present)
{
    char p[SF_PATH];
    json_t *v = json_object_get(obj, key);
    if (present) *present = v != NULL;
    if (!v) return flags & NUM_REQ ? missing(f, path, key) : ENG_OK;
    join(p, path, key);
    TRY(want(f, v, p, json_is_number(v), "a number"));
    double x = json_number_value(v);
    if (!isfinite(x)) return sf_fail(f, p, "%g is not finite", x);
    TRY(check_range(f, p, x, flags));
    double y = x * scale;
    if (!isfinite(y)) return sf_fail(f, p, "%g is out of range", x);
    *out = y;
    return ENG_OK;
}

/* obj.key, an array of n numbers, each times scale. */
static eng_result vec_key(const sf *f, const json_t *obj, const char *path, const char *key, int n, int flags,
                          double scale, double *out, int *present)
{
    char p[SF_PATH], q[SF_PATH];
    double tmp[4];
    json_t *v = json_object_get(obj, key);
    if (present) *present = v != NULL;
    if (!v) return flags & NUM_REQ ? missing(f, path, key) : ENG_OK;
    join(p, path, key);
    if (!json_is_array(v)) return sf_fail(f, p, "expected an array of %d numbers, got %s", n, json_what(v));
    if ((int)json_array_size(v) != n)
        return sf_fail(f, p, "expected %d numbers, got %zu", n, json_array_size(v));
    int nonzero = 0;
    for (int i = 0; i < n; i++) {
        json_t *e = json_array_get(v, (size_t)i);
        join_idx(q, p, (size_t)i);
        TRY(want(f, e, q, json_is_number(e), "a number"));
        double x = json_number_value(e);
        if (!isfinite(x)) return sf_fail(f, q, "%g is not finite", x);
        TRY(check_range(f, q, x, flags));
        tmp[i] = x * scale;
        if (!isfinite(tmp[i])) return sf_fail(f, q, "%g is out of range", x);
        nonzero |= x != 0;
    }
    if ((flags & NUM_NONZERO) && !nonzero) return sf_fail(f, p, "must not be a zero vector");
    memcpy(out, tmp, (size_t)n * sizeof *out);
    return ENG_OK;
}

static eng_result int_value(const sf *f, const json_t *v, const char *p, long lo, long hi, int *out)
{
    if (!json_is_integer(v)) return sf_fail(f, p, "expected an integer, got %s", json_what(v));
    json_int_t x = json_integer_value(v);
    if (x < lo || x > hi) return sf_fail(f, p, "%lld must be in %ld..%ld", (long long)x, lo, hi);
    *out = (int)x;
    return ENG_OK;
}

static eng_result int_key(const sf *f, const json_t *obj, const char *path, const char *key, int req, long lo,
                          long hi, int *out)
{
    char p[SF_PATH];
    json_t *v = json_object_get(obj, key);
    if (!v) return req ? missing(f, path, key) : ENG_OK;
    join(p, path, key);
    return int_value(f, v, p, lo, hi, out);
}

static eng_result bool_key(const sf *f, const json_t *obj, const char *path, const char *key, int *out)
{
    char p[SF_PATH];
    json_t *v = json_object_get(obj, key);
    if (!v) return ENG_OK;
    join(p, path, key);
    TRY(want(f, v, p, json_is_boolean(v), "true or false"));
    *out = json_is_true(v);
    return ENG_OK;
}

/* A string that must be one of names (NULL-terminated): its index. */
static eng_result enum_value(const sf *f, const json_t *v, const char *p, const char *const *names, int *out)
{
    char list[160] = "";
    size_t l = 0;
    for (int i = 0; names[i] && l < sizeof list; i++)
        l += (size_t)snprintf(list + l, sizeof list - l, "%s\"%s\"", i ? ", " : "", names[i]);
    if (!json_is_string(v)) return sf_fail(f, p, "expected one of %s, got %s", list, json_what(v));
    const char *s = json_string_value(v);
    for (int i = 0; names[i]; i++)
        if (!strcmp(s, names[i])) {
            *out = i;
            return ENG_OK;
        }
    return sf_fail(f, p, "\"%.40s\" is not one of %s", s, list);
}

static eng_result enum_key(const sf *f, const json_t *obj, const char *path, const char *key, int req,
                           const char *const *names, int *out)
{
    char p[SF_PATH];
    json_t *v = json_object_get(obj, key);
    if (!v) return req ? missing(f, path, key) : ENG_OK;
    join(p, path, key);
    return enum_value(f, v, p, names, out);
}

/* ------------------------------------------------------------- sections */

#define MM 1e-3                     /* the built-ins write x * 1e-3: the same rounding */
#define DEG (ENG_PI / 180.0)

static const char *const proj_names[] = { "perspective", "ortho", NULL };

static eng_result parse_camera(const sf *f, const json_t *v, const char *path, eng_camera *c)
{
    static const char *const all[] = { "projection", "eye_mm", "target_mm", "up", "fovy_deg", "aspect",
                                       "size_mm", "znear_mm", "zfar_mm", NULL };
    static const char *const persp[] = { "projection", "eye_mm", "target_mm", "up", "fovy_deg", "aspect",
                                         "znear_mm", "zfar_mm", NULL };
    static const char *const ortho[] = { "projection", "eye_mm", "target_mm", "up", "size_mm", "znear_mm",
                                         "zfar_mm", NULL };
    char p[SF_PATH];
    int proj = ENG_PROJ_PERSPECTIVE;
    TRY(need_object(f, v, path));
    TRY(check_keys(f, v, path, all, "a camera"));
    TRY(enum_key(f, v, path, "projection", 0, proj_names, &proj));
    TRY(check_keys(f, v, path, proj == ENG_PROJ_ORTHO ? ortho : persp,
                   proj == ENG_PROJ_ORTHO ? "an ortho camera" : "a perspective camera"));
    memset(c, 0, sizeof *c);
    c->proj = (eng_projection)proj;
    TRY(vec_key(f, v, path, "eye_mm", 3, NUM_REQ, MM, c->eye, NULL));
    TRY(vec_key(f, v, path, "target_mm", 3, NUM_REQ, MM, c->target, NULL));
    if (c->eye[0] == c->target[0] && c->eye[1] == c->target[1] && c->eye[2] == c->target[2]) {
        join(p, path, "target_mm");
        return sf_fail(f, p, "equals eye_mm");
    }
    TRY(vec_key(f, v, path, "up", 3, NUM_NONZERO, 1.0, c->up, NULL));
    if (proj == ENG_PROJ_PERSPECTIVE) {
        double deg = 0;
        TRY(num_key(f, v, path, "fovy_deg", NUM_REQ, 1.0, &deg, NULL));
        if (!(deg > 0 && deg < 180)) {
            join(p, path, "fovy_deg");
            return sf_fail(f, p, "%g must be in (0, 180)", deg);
        }
        c->fovy = deg * ENG_PI / 180;   /* the built-ins' order of operations */
        TRY(num_key(f, v, path, "aspect", NUM_POS, 1.0, &c->aspect, NULL));
    } else {
        double sz[2];
        TRY(vec_key(f, v, path, "size_mm", 2, NUM_REQ | NUM_POS, MM, sz, NULL));
        c->sx = sz[0], c->sy = sz[1];
    }
    TRY(num_key(f, v, path, "znear_mm", NUM_REQ | (proj == ENG_PROJ_PERSPECTIVE ? NUM_POS : 0), MM, &c->znear,
                NULL));
    TRY(num_key(f, v, path, "zfar_mm", NUM_REQ, MM, &c->zfar, NULL));
    if (!(c->zfar > c->znear)) {
        join(p, path, "zfar_mm");
        return sf_fail(f, p, "%g must be > znear_mm %g", c->zfar / MM, c->znear / MM);
    }
    return ENG_OK;
}

static eng_result parse_screen(const sf *f, const json_t *v, const char *path, eng_scene *s)
{
    static const char *const keys[] = { "size_mm", "centre_mm", "normal", "up", NULL };
    double size[2], centre[3], normal[3], up[3] = { 0, 0, 0 };
    TRY(need_object(f, v, path));
    TRY(check_keys(f, v, path, keys, "a screen"));
    TRY(vec_key(f, v, path, "size_mm", 2, NUM_REQ | NUM_POS, MM, size, NULL));
    TRY(vec_key(f, v, path, "centre_mm", 3, NUM_REQ, MM, centre, NULL));
    TRY(vec_key(f, v, path, "normal", 3, NUM_REQ | NUM_NONZERO, 1.0, normal, NULL));
    TRY(vec_key(f, v, path, "up", 3, NUM_NONZERO, 1.0, up, NULL));
    s->planar_screen = 1;
    s->screen[0] = size[0], s->screen[1] = size[1];
    s->camera = eng_camera_screen(centre, normal, up, size[0], size[1]);
    return ENG_OK;
}

static const char *const mesh_names[] = { "plane", "box", "room", "wavy", "obj", NULL };

static eng_result parse_wave(const sf *f, const json_t *v, const char *path, eng_wave *w)
{
    static const char *const keys[] = { "amp_mm", "k_rad_per_mm", "omega", "phase_deg", NULL };
    double k[2];
    TRY(need_object(f, v, path));
    TRY(check_keys(f, v, path, keys, "a wave"));
    memset(w, 0, sizeof *w);
    TRY(num_key(f, v, path, "amp_mm", NUM_REQ, MM, &w->amp, NULL));
    TRY(vec_key(f, v, path, "k_rad_per_mm", 2, NUM_REQ, 1e3, k, NULL));
    w->kx = k[0], w->ky = k[1];
    TRY(num_key(f, v, path, "omega", 0, 1.0, &w->omega, NULL));
    double deg = 0;
    TRY(num_key(f, v, path, "phase_deg", 0, 1.0, &deg, NULL));
    w->phase = deg * ENG_PI / 180;
    return ENG_OK;
}

/* OBJ paths are relative to the scene file's directory. */
static eng_result parse_obj_path(const sf *f, const json_t *v, const char *path, eng_mesh_spec *m)
{
    char p[SF_PATH];
    json_t *o = json_object_get(v, "path");
    if (!o) return missing(f, path, "path");
    join(p, path, "path");
    TRY(want(f, o, p, json_is_string(o), "a string"));
    const char *s = json_string_value(o);
    if (!s[0]) return sf_fail(f, p, "is empty");
    const char *slash = strrchr(f->path, '/');
    size_t dl = s[0] == '/' || !slash ? 0 : (size_t)(slash - f->path) + 1;
    size_t sl = strlen(s);
    if (dl + sl >= sizeof m->obj_path)
        return sf_fail(f, p, "\"%.40s...\" is longer than %zu bytes with the scene's directory", s,
                       sizeof m->obj_path - 1);
    memcpy(m->obj_path, f->path, dl);
    memcpy(m->obj_path + dl, s, sl + 1);
    return ENG_OK;
}

static eng_result parse_mesh(const sf *f, const json_t *v, const char *path, eng_mesh_spec *m)
{
    static const char *const all[] = { "type", "albedo", "centre_mm", "u", "v", "size_mm", "div", "res",
                                       "waves", "path", "scale_mm", "offset_mm", NULL };
    static const char *const plane[] = { "type", "albedo", "centre_mm", "u", "v", "size_mm", "div", NULL };
    static const char *const box[] = { "type", "albedo", "centre_mm", "size_mm", "div", NULL };
    static const char *const wavy[] = { "type", "albedo", "centre_mm", "u", "v", "size_mm", "res", "waves", NULL };
    static const char *const obj[] = { "type", "albedo", "path", "scale_mm", "offset_mm", NULL };
    static const char *const *const by_kind[] = { plane, box, box, wavy, obj };
    static const char *const what[] = { "type \"plane\"", "type \"box\"", "type \"room\"", "type \"wavy\"",
                                        "type \"obj\"" };
    char p[SF_PATH], q[SF_PATH];
    int kind = 0;
    TRY(need_object(f, v, path));
    TRY(check_keys(f, v, path, all, "a mesh"));
    TRY(enum_key(f, v, path, "type", 1, mesh_names, &kind));
    TRY(check_keys(f, v, path, by_kind[kind], what[kind]));
    memset(m, 0, sizeof *m);
    m->kind = (eng_mesh_kind)kind;
    double alb[3] = { 0.8, 0.8, 0.8 };  /* eng_mesh's default */
    TRY(vec_key(f, v, path, "albedo", 3, NUM_UNIT, 1.0, alb, NULL));
    for (int c = 0; c < 3; c++) m->albedo[c] = (float)alb[c];
    switch (m->kind) {
    case ENG_MESH_PLANE: {
        eng_plane_desc *d = &m->plane;
        double sz[2];
        TRY(vec_key(f, v, path, "centre_mm", 3, NUM_REQ, MM, d->centre, NULL));
        TRY(vec_key(f, v, path, "u", 3, NUM_NONZERO, 1.0, d->u, NULL));
        TRY(vec_key(f, v, path, "v", 3, NUM_NONZERO, 1.0, d->v, NULL));
        TRY(vec_key(f, v, path, "size_mm", 2, NUM_REQ | NUM_POS, MM, sz, NULL));
        d->size_u = sz[0], d->size_v = sz[1];
        json_t *dv = json_object_get(v, "div");
        if (dv) {
            join(p, path, "div");
            if (!json_is_array(dv) || json_array_size(dv) != 2)
                return sf_fail(f, p, "expected an array of 2 integers, got %s%s", json_what(dv),
                               json_is_array(dv) ? " of another length" : "");
            int du = 0, dvv = 0;
            join_idx(q, p, 0);
            TRY(int_value(f, json_array_get(dv, 0), q, 1, 4096, &du));
            join_idx(q, p, 1);
            TRY(int_value(f, json_array_get(dv, 1), q, 1, 4096, &dvv));
            d->div_u = du, d->div_v = dvv;
        }
        break;
    }
    case ENG_MESH_BOX:
    case ENG_MESH_ROOM:
        TRY(vec_key(f, v, path, "centre_mm", 3, NUM_REQ, MM, m->box.centre, NULL));
        TRY(vec_key(f, v, path, "size_mm", 3, NUM_REQ | NUM_POS, MM, m->box.size, NULL));
        TRY(int_key(f, v, path, "div", 0, 1, 4096, &m->box.div));
        /* inward stays 0 as in the built-ins: eng_frame takes it from the kind. */
        break;
    case ENG_MESH_WAVY: {
        eng_wavy_desc *d = &m->wavy;
        double sz[2] = { 0, 0 };
        TRY(vec_key(f, v, path, "centre_mm", 3, 0, MM, d->centre, NULL));
        TRY(vec_key(f, v, path, "u", 3, NUM_NONZERO, 1.0, d->u, NULL));
        TRY(vec_key(f, v, path, "v", 3, NUM_NONZERO, 1.0, d->v, NULL));
        TRY(vec_key(f, v, path, "size_mm", 2, NUM_POS, MM, sz, NULL));
        d->size_u = sz[0], d->size_v = sz[1];
        TRY(int_key(f, v, path, "res", 0, 1, 4096, &d->res));
        json_t *w = json_object_get(v, "waves");
        if (w) {
            join(p, path, "waves");
            TRY(want(f, w, p, json_is_array(w), "an array"));
            if (json_array_size(w) > ENG_WAVY_MAX_WAVES)
                return sf_fail(f, p, "%zu waves, at most %d", json_array_size(w), ENG_WAVY_MAX_WAVES);
            for (size_t i = 0; i < json_array_size(w); i++) {
                join_idx(q, p, i);
                TRY(parse_wave(f, json_array_get(w, i), q, &d->waves[i]));
            }
            d->nwaves = (int)json_array_size(w);
        }
        break;
    }
    case ENG_MESH_OBJ: {
        TRY(parse_obj_path(f, v, path, m));
        TRY(num_key(f, v, path, "scale_mm", NUM_POS, MM, &m->obj_scale, NULL));
        TRY(vec_key(f, v, path, "offset_mm", 3, 0, MM, m->obj_offset, NULL));
        break;
    }
    }
    return ENG_OK;
}

static eng_result parse_light(const sf *f, const json_t *v, const char *path, eng_light *l)
{
    static const char *const keys[] = { "position_mm", "power", "visible", NULL };
    TRY(need_object(f, v, path));
    TRY(check_keys(f, v, path, keys, "a light"));
    memset(l, 0, sizeof *l);
    TRY(vec_key(f, v, path, "position_mm", 3, NUM_REQ, MM, l->pos, NULL));
    TRY(vec_key(f, v, path, "power", 3, NUM_REQ | NUM_NONNEG, 1.0, l->power, NULL));
    return bool_key(f, v, path, "visible", &l->visible);
}

/* An array of at most max objects, each parsed by fn into out[i * size]. */
static eng_result parse_list(const sf *f, const json_t *v, const char *path, int max, void *out, size_t size,
                             eng_result (*fn)(const sf *, const json_t *, const char *, void *), int *n)
{
    char p[SF_PATH];
    TRY(want(f, v, path, json_is_array(v), "an array"));
    if (json_array_size(v) > (size_t)max)
        return sf_fail(f, path, "%zu entries, at most %d", json_array_size(v), max);
    for (size_t i = 0; i < json_array_size(v); i++) {
        join_idx(p, path, i);
        TRY(fn(f, json_array_get(v, i), p, (char *)out + i * size));
    }
    *n = (int)json_array_size(v);
    return ENG_OK;
}

static eng_result mesh_fn(const sf *f, const json_t *v, const char *p, void *out) { return parse_mesh(f, v, p, out); }
static eng_result light_fn(const sf *f, const json_t *v, const char *p, void *out) { return parse_light(f, v, p, out); }

static const char *const tx_names[] = { "open", "slits", "pinholes", "sin_grating", "bin_grating", "lens", NULL };

static eng_result parse_axis(const sf *f, const json_t *v, const char *path, alf_tx_desc *d)
{
    static const char *const all[] = { "type", "center_mm", "width_mm", "separation_mm", "count", "pitch_mm",
                                       "duty", "modulation", "focal_mm", NULL };
    static const char *const open[] = { "type", "center_mm", NULL };
    static const char *const slits[] = { "type", "center_mm", "width_mm", "count", "separation_mm", NULL };
    static const char *const pinholes[] = { "type", "center_mm", "separation_mm", NULL };
    static const char *const sin[] = { "type", "center_mm", "width_mm", "pitch_mm", "modulation", NULL };
    static const char *const bin[] = { "type", "center_mm", "width_mm", "pitch_mm", "duty", NULL };
    static const char *const lens[] = { "type", "center_mm", "width_mm", "focal_mm", NULL };
    static const char *const *const by_kind[] = { open, slits, pinholes, sin, bin, lens };
    char what[48], p[SF_PATH];
    int kind = 0;
    TRY(need_object(f, v, path));
    TRY(check_keys(f, v, path, all, "an occluder axis"));
    TRY(enum_key(f, v, path, "type", 1, tx_names, &kind));
    snprintf(what, sizeof what, "type \"%s\"", tx_names[kind]);
    TRY(check_keys(f, v, path, by_kind[kind], what));
    memset(d, 0, sizeof *d);
    d->kind = (alf_tx_kind)kind;
    TRY(num_key(f, v, path, "center_mm", 0, MM, &d->center, NULL));
    switch (d->kind) {
    case ALF_TX_OPEN: break;
    case ALF_TX_SLITS:
        TRY(num_key(f, v, path, "width_mm", NUM_REQ | NUM_POS, MM, &d->width, NULL));
        TRY(int_key(f, v, path, "count", 0, 1, 100000, &d->count));
        TRY(num_key(f, v, path, "separation_mm", (d->count > 1 ? NUM_REQ : 0) | NUM_POS, MM, &d->separation,
                    NULL));
        if (d->count > 1 && d->separation < d->width) {
            join(p, path, "separation_mm");
            return sf_fail(f, p, "%g is less than width_mm %g (slits overlap)", d->separation / MM, d->width / MM);
        }
        break;
    case ALF_TX_PINHOLES:
        TRY(num_key(f, v, path, "separation_mm", NUM_REQ | NUM_POS, MM, &d->separation, NULL));
        break;
    case ALF_TX_SIN_GRATING:
        TRY(num_key(f, v, path, "width_mm", NUM_REQ | NUM_POS, MM, &d->width, NULL));
        TRY(num_key(f, v, path, "pitch_mm", NUM_REQ | NUM_POS, MM, &d->pitch, NULL));
        TRY(num_key(f, v, path, "modulation", NUM_REQ | NUM_UNIT, 1.0, &d->modulation, NULL));
        break;
    case ALF_TX_BIN_GRATING:
        TRY(num_key(f, v, path, "width_mm", NUM_REQ | NUM_POS, MM, &d->width, NULL));
        TRY(num_key(f, v, path, "pitch_mm", NUM_REQ | NUM_POS, MM, &d->pitch, NULL));
        TRY(num_key(f, v, path, "duty", NUM_REQ | NUM_DUTY, 1.0, &d->duty, NULL));
        if (d->width < d->pitch) {
            join(p, path, "width_mm");
            return sf_fail(f, p, "%g is less than one pitch_mm %g", d->width / MM, d->pitch / MM);
        }
        break;
    case ALF_TX_LENS:
        TRY(num_key(f, v, path, "width_mm", NUM_REQ | NUM_POS, MM, &d->width, NULL));
        TRY(num_key(f, v, path, "focal_mm", NUM_REQ | NUM_POS, MM, &d->focal, NULL));
        break;
    case ALF_TX_SAMPLED: break;
    }
    return ENG_OK;
}

static eng_result parse_occluder(const sf *f, const json_t *v, const char *path, eng_scene *s)
{
    static const char *const keys[] = { "origin_mm", "u", "v", "x", "y", NULL };
    char p[SF_PATH];
    if (json_is_null(v)) {
        s->has_occluder = 0;
        return ENG_OK;
    }
    TRY(want(f, v, path, json_is_object(v), "an object or null"));
    TRY(check_keys(f, v, path, keys, "the occluder"));
    alf_occluder o;
    memset(&o, 0, sizeof o);
    TRY(vec_key(f, v, path, "origin_mm", 3, NUM_REQ, MM, o.origin, NULL));
    TRY(vec_key(f, v, path, "u", 3, NUM_REQ, 1.0, o.u, NULL));
    TRY(vec_key(f, v, path, "v", 3, NUM_REQ, 1.0, o.v, NULL));
    /* alf_occluder wants an orthonormal frame; a typo here would shear the pattern. */
    if (fabs(sqrt(eng_dot3(o.u, o.u)) - 1) > 1e-9) {
        join(p, path, "u");
        return sf_fail(f, p, "(%g, %g, %g) must be a unit vector", o.u[0], o.u[1], o.u[2]);
    }
    if (fabs(sqrt(eng_dot3(o.v, o.v)) - 1) > 1e-9) {
        join(p, path, "v");
        return sf_fail(f, p, "(%g, %g, %g) must be a unit vector", o.v[0], o.v[1], o.v[2]);
    }
    if (fabs(eng_dot3(o.u, o.v)) > 1e-9) {
        join(p, path, "v");
        return sf_fail(f, p, "must be orthogonal to u (u . v = %g)", eng_dot3(o.u, o.v));
    }
    json_t *a = json_object_get(v, "x");
    if (!a) return missing(f, path, "x");
    join(p, path, "x");
    TRY(parse_axis(f, a, p, &o.x));
    a = json_object_get(v, "y");
    if (!a) return missing(f, path, "y");
    join(p, path, "y");
    TRY(parse_axis(f, a, p, &o.y));
    s->occluder = o;
    s->has_occluder = 1;
    return ENG_OK;
}

static const char *const src_names[] = { "plane", "point", NULL };

static eng_result parse_source(const sf *f, const json_t *v, const char *path, eng_scene *s)
{
    static const char *const all[] = { "type", "direction", "position_mm", "scale", NULL };
    static const char *const plane[] = { "type", "direction", "scale", NULL };
    static const char *const point[] = { "type", "position_mm", "scale", NULL };
    int kind = 0;
    TRY(need_object(f, v, path));
    TRY(check_keys(f, v, path, all, "a source"));
    TRY(enum_key(f, v, path, "type", 1, src_names, &kind));
    TRY(check_keys(f, v, path, kind == ALF_SOURCE_POINT ? point : plane,
                   kind == ALF_SOURCE_POINT ? "type \"point\"" : "type \"plane\""));
    alf_source src;
    memset(&src, 0, sizeof src);
    src.kind = (alf_source_kind)kind;
    if (kind == ALF_SOURCE_PLANE) TRY(vec_key(f, v, path, "direction", 3, NUM_REQ | NUM_NONZERO, 1.0, src.dir, NULL));
    else TRY(vec_key(f, v, path, "position_mm", 3, NUM_REQ, MM, src.pos, NULL));
    double scale = 1.0;
    TRY(num_key(f, v, path, "scale", NUM_NONNEG, 1.0, &scale, NULL));
    s->source = src;
    s->source_scale = scale;
    return ENG_OK;
}

static eng_result parse_wavelengths(const sf *f, const json_t *v, const char *path, alf_spectrum *sp, int *autocount)
{
    static const char *const all[] = { "nm", "count", "from_nm", "to_nm", NULL };
    static const char *const one[] = { "nm", NULL };
    static const char *const band[] = { "count", "from_nm", "to_nm", NULL };
    char p[SF_PATH];
    alf_error ae;
    int n = 1;
    double lo = 0, hi = 0;
    TRY(need_object(f, v, path));
    TRY(check_keys(f, v, path, all, "wavelengths"));
    if (json_object_get(v, "nm")) {
        TRY(check_keys(f, v, path, one, "one wavelength"));
        TRY(num_key(f, v, path, "nm", NUM_REQ | NUM_POS, 1.0, &lo, NULL));
        join(p, path, "nm");
    } else {
        TRY(check_keys(f, v, path, band, "a band of wavelengths"));
        /* "auto": the planner's colour test picks it (7 until it runs) */
        const json_t *c = json_object_get(v, "count");
        if (c && json_is_string(c)) {
            join(p, path, "count");
            if (strcmp(json_string_value(c), "auto"))
                return sf_fail(f, p, "\"%s\" must be \"auto\" or an integer", json_string_value(c));
            *autocount = 1, n = 7;
        } else {
            TRY(int_key(f, v, path, "count", 1, 2, ALF_MAX_WAVELENGTHS, &n));
        }
        TRY(num_key(f, v, path, "from_nm", NUM_REQ | NUM_POS, 1.0, &lo, NULL));
        TRY(num_key(f, v, path, "to_nm", NUM_REQ | NUM_POS, 1.0, &hi, NULL));
        join(p, path, "to_nm");
        if (!(hi > lo)) return sf_fail(f, p, "%g must be > from_nm %g", hi, lo);
        join(p, path, "count");
    }
    if (alf_spectrum_make(sp, n, lo, hi, &ae)) return sf_fail(f, p, "%s", ae.msg);
    return ENG_OK;
}

static const char *const shade_names[] = { "surface", "lens_edge", "fabric", NULL };

static eng_result parse_shading(const sf *f, const json_t *v, const char *path, eng_scene *s)
{
    static const char *const all[] = { "type", "focal_mm", "pixel_pitch_um", NULL };
    static const char *const surface[] = { "type", NULL };
    static const char *const lens[] = { "type", "focal_mm", "pixel_pitch_um", NULL };
    static const char *const fabric[] = { "type", "pixel_pitch_um", NULL };
    static const char *const *const by_kind[] = { surface, lens, fabric };
    char what[32];
    int kind = 0;
    double focal = 0, pitch = 0;
    if (json_is_string(v)) {
        /* Shorthand for {"type": ...}; lens_edge needs focal_mm so must be an object. */
        TRY(enum_value(f, v, path, shade_names, &kind));
    } else {
        TRY(want(f, v, path, json_is_object(v), "a string or an object"));
        TRY(check_keys(f, v, path, all, "shading"));
        TRY(enum_key(f, v, path, "type", 1, shade_names, &kind));
        snprintf(what, sizeof what, "type \"%s\"", shade_names[kind]);
        TRY(check_keys(f, v, path, by_kind[kind], what));
        TRY(num_key(f, v, path, "focal_mm", (kind == ENG_SHADE_LENS_EDGE ? NUM_REQ : 0) | NUM_POS, MM, &focal, NULL));
        TRY(num_key(f, v, path, "pixel_pitch_um", NUM_POS, 1e-6, &pitch, NULL));
    }
    if (kind == ENG_SHADE_LENS_EDGE && !(focal > 0)) return missing(f, path, "focal_mm (shading \"lens_edge\")");
    s->shading = (eng_shading)kind;
    s->focal = focal;
    s->pixel_pitch = pitch;
    return ENG_OK;
}

static const char *const method_names[] = { "auto", "brute", "separable", "table", NULL }; /* index = alf_method */
static const char *const tone_names[] = { "exposure", "log", NULL };

/* The built-ins' render defaults: a section replaces them all. */
static void render_defaults(eng_render_settings *r)
{
    memset(r, 0, sizeof *r);
    r->w = r->h = 512;
    r->method = ALF_METHOD_TABLE;
    r->tonemap = ENG_TONE_EXPOSURE;
}

static eng_result parse_render(const sf *f, const json_t *v, const char *path, eng_render_settings *r)
{
    static const char *const keys[] = { "width", "height", "method", "samples", "tol", "exposure", "tonemap",
                                        "log_range", "tile", NULL };
    char p[SF_PATH];
    int m = ALF_METHOD_TABLE, t = ENG_TONE_EXPOSURE;
    TRY(need_object(f, v, path));
    TRY(check_keys(f, v, path, keys, "render"));
    render_defaults(r);
    TRY(int_key(f, v, path, "width", 0, 1, ENG_MAX_DIM, &r->w));
    TRY(int_key(f, v, path, "height", 0, 1, ENG_MAX_DIM, &r->h));
    TRY(enum_key(f, v, path, "method", 0, method_names, &m));
    r->method = (alf_method)m;
    json_t *x = json_object_get(v, "samples");
    if (x) {
        join(p, path, "samples");
        if (json_is_string(x)) {
            if (strcmp(json_string_value(x), "auto"))
                return sf_fail(f, p, "\"%.40s\" must be \"auto\" or an integer", json_string_value(x));
        } else {
            TRY(int_value(f, x, p, 1, SF_MAX_INT, &r->samples));
        }
    }
    TRY(num_key(f, v, path, "tol", NUM_POS, 1.0, &r->tol, NULL));
    if (!(r->tol < 1)) {
        join(p, path, "tol");
        return sf_fail(f, p, "%g must be < 1", r->tol);
    }
    x = json_object_get(v, "exposure");
    if (x && json_is_string(x)) {
        join(p, path, "exposure");
        if (strcmp(json_string_value(x), "auto"))
            return sf_fail(f, p, "\"%.40s\" must be \"auto\" or a number > 0", json_string_value(x));
    } else {
        TRY(num_key(f, v, path, "exposure", NUM_POS, 1.0, &r->exposure, NULL));
    }
    TRY(enum_key(f, v, path, "tonemap", 0, tone_names, &t));
    r->tonemap = (eng_tonemap)t;
    TRY(num_key(f, v, path, "log_range", NUM_POS, 1.0, &r->log_range, NULL));
    if (!(r->log_range <= 20)) {
        join(p, path, "log_range");
        return sf_fail(f, p, "%g decades must be <= 20", r->log_range);
    }
    TRY(int_key(f, v, path, "tile", 0, 8, 256, &r->tile));
    return ENG_OK;
}

/* ---------------------------------------------------------------- scene */

static eng_result parse_scene(sf *f, const json_t *root, eng_scene *s)
{
    static const char *const keys[] = { "name", "base", "camera", "screen", "meshes", "lights", "ambient",
                                        "occluder", "source", "wavelengths", "shading", "time", "shadows",
                                        "render", NULL };
    json_t *v;
    if (!json_is_object(root)) return sf_fail(f, "", "the top level must be an object, got %s", json_what(root));
    TRY(check_keys(f, root, "", keys, "a scene"));

    memset(s, 0, sizeof *s);
    int based = 0;
    if ((v = json_object_get(root, "base"))) {
        TRY(want(f, v, "base", json_is_string(v), "a string"));
        const char *b = json_string_value(v);
        char list[128] = "";
        size_t l = 0;
        for (int i = 0; eng_scene_names[i]; i++) {
            if (!strcmp(b, eng_scene_names[i])) based = 1;
            if (l < sizeof list) l += (size_t)snprintf(list + l, sizeof list - l, "%s%s", i ? ", " : "", eng_scene_names[i]);
        }
        if (!based) return sf_fail(f, "base", "\"%.40s\" is not a built-in scene (%s)", b, list);
        eng_error be;
        if (eng_scene_builtin(b, NULL, s, &be)) return sf_fail(f, "base", "%s", be.msg);
    } else {
        s->source_scale = 1.0;
        render_defaults(&s->render);
        /* What no default can stand for. */
        static const char *const required[] = { "meshes", "wavelengths", NULL };
        for (int i = 0; required[i]; i++)
            if (!json_object_get(root, required[i])) return sf_fail(f, "", "missing key %s (no \"base\")", required[i]);
        if (!json_object_get(root, "camera") && !json_object_get(root, "screen"))
            return sf_fail(f, "", "missing key camera or screen (no \"base\")");
        if (json_object_get(root, "occluder") && !json_is_null(json_object_get(root, "occluder")) &&
            !json_object_get(root, "source"))
            return sf_fail(f, "occluder", "an occluder needs a source (missing key source)");
    }

    if ((v = json_object_get(root, "name"))) {
        TRY(want(f, v, "name", json_is_string(v), "a string"));
        size_t l = strlen(json_string_value(v));
        if (l == 0 || l >= sizeof s->name)
            return sf_fail(f, "name", "length %zu must be 1..%zu bytes", l, sizeof s->name - 1);
        memcpy(s->name, json_string_value(v), l + 1);
    } else if (!based) {
        /* The file's stem. */
        const char *b = strrchr(f->path, '/');
        b = b ? b + 1 : f->path;
        size_t l = strcspn(b, ".");
        if (l >= sizeof s->name) l = sizeof s->name - 1;
        memcpy(s->name, b, l);
        s->name[l] = 0;
        if (!l) snprintf(s->name, sizeof s->name, "scene");
    }

    json_t *cam = json_object_get(root, "camera"), *scr = json_object_get(root, "screen");
    if (cam && scr) return sf_fail(f, "screen", "camera and screen are exclusive: a screen sets the camera");
    if (cam) {
        TRY(parse_camera(f, cam, "camera", &s->camera));
        s->planar_screen = 0;
        s->screen[0] = s->screen[1] = 0;
    }
    if (scr) TRY(parse_screen(f, scr, "screen", s));
    if ((v = json_object_get(root, "meshes"))) {
        memset(s->meshes, 0, sizeof s->meshes);
        TRY(parse_list(f, v, "meshes", ENG_SCENE_MAX_MESHES, s->meshes, sizeof s->meshes[0], mesh_fn, &s->nmeshes));
    }
    if ((v = json_object_get(root, "lights"))) {
        memset(s->lights, 0, sizeof s->lights);
        TRY(parse_list(f, v, "lights", ENG_SCENE_MAX_LIGHTS, s->lights, sizeof s->lights[0], light_fn, &s->nlights));
    }
    TRY(vec_key(f, root, "", "ambient", 3, NUM_NONNEG, 1.0, s->ambient, NULL));
    if ((v = json_object_get(root, "occluder"))) TRY(parse_occluder(f, v, "occluder", s));
    if ((v = json_object_get(root, "source"))) TRY(parse_source(f, v, "source", s));
    if ((v = json_object_get(root, "wavelengths"))) TRY(parse_wavelengths(f, v, "wavelengths", &s->spectrum, &s->spectrum_auto));
    if ((v = json_object_get(root, "shading"))) TRY(parse_shading(f, v, "shading", s));
    TRY(num_key(f, root, "", "time", 0, 1.0, &s->time, NULL));
    TRY(bool_key(f, root, "", "shadows", &s->shadows));
    if ((v = json_object_get(root, "render"))) TRY(parse_render(f, v, "render", &s->render));
    return ENG_OK;
}

static eng_result read_text(const char *path, char **out, size_t *len, eng_error *err)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) return eng_fail(err, ENG_ERR_IO, "cannot open scene file '%s': %s", path, strerror(errno));
    char *buf = NULL;
    size_t n = 0, cap = 0;
    for (;;) {
        if (!eng_grow((void **)&buf, &cap, n + 4096, 1)) {
            free(buf);
            fclose(fp);
            return eng_fail(err, ENG_ERR_ALLOC, "out of memory reading '%s'", path);
        }
        size_t got = fread(buf + n, 1, cap - n, fp);
        n += got;
        if (n > (size_t)SF_MAX_BYTES) {
            free(buf);
            fclose(fp);
            return eng_fail(err, ENG_ERR_PARSE, "%s: larger than %ld bytes: not a scene file", path, SF_MAX_BYTES);
        }
        if (got == 0) break;
    }
    int bad = ferror(fp);
    fclose(fp);
    if (bad) {
        free(buf);
        return eng_fail(err, ENG_ERR_IO, "cannot read scene file '%s'", path);
    }
    *out = buf;
    *len = n;
    return ENG_OK;
}

eng_result eng_scene_load(const char *path, eng_scene *s, eng_error *err)
{
    if (!path || !*path) return eng_fail(err, ENG_ERR_PARAM, "scene file path is empty");
    if (!s) return eng_fail(err, ENG_ERR_PARAM, "scene output is NULL");
    sf f;
    memset(&f, 0, sizeof f);
    f.path = path;
    f.err = err;
    size_t pl = strlen(path);
    /* Messages must keep room for line, key and value: shorten a long path from the left. */
    if (pl < sizeof f.name) snprintf(f.name, sizeof f.name, "%s", path);
    else snprintf(f.name, sizeof f.name, "...%s", path + pl - (sizeof f.name - 4));

    char *text = NULL;
    eng_result r = read_text(path, &text, &f.len, err);
    if (r) return r;
    f.text = text;

    json_error_t je;
    json_t *root = json_loadb(text, f.len, JSON_REJECT_DUPLICATES | JSON_DECODE_ANY, &je);
    if (!root) {
        if (je.line > 0)
            r = eng_fail(err, ENG_ERR_PARSE, "%s:%d:%d: %s", f.name, je.line, je.column, je.text);
        else
            r = eng_fail(err, ENG_ERR_PARSE, "%s: %s", f.name, je.text);
        free(text);
        return r;
    }
    sf_scan sc = { .f = &f, .t = text, .n = f.len, .line = 1, .col = 1 };
    scan_value(&sc, 0);

    eng_scene *tmp = malloc(sizeof *tmp);
    if (!tmp) r = eng_fail(err, ENG_ERR_ALLOC, "out of memory for a scene");
    else r = parse_scene(&f, root, tmp);
    if (!r) {
        eng_error ce;
        r = eng_scene_check(tmp, &ce);
        if (r) eng_fail(err, r, "%s: %s", f.name, ce.msg);
        else *s = *tmp;
    }
    free(tmp);
    json_decref(root);
    for (size_t i = 0; i < f.npos; i++) free(f.pos[i].path);
    free(f.pos);
    free(text);
    return r;
}
