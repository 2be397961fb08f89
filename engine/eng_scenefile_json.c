/* eng_scenefile_json.c - the strict JSON layer under scene files (see
 * eng_scenefile_json.h): reading the file, key positions, messages and the
 * typed readers.
 *
 * jansson gives positions for syntax errors only, so a second, tiny scanner
 * walks the (already validated) text once and records the position of every
 * key and array element under its path; messages look the path up there. */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif
#include "eng_scenefile_json.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SF_MAX_BYTES (16L << 20) /* a scene file is a few kB; refuse runaway input */
#define SF_MAX_POS 65536         /* positions recorded; beyond, messages fall back to a parent */
#define SF_MAX_DEPTH 4096        /* the scanner's recursion; jansson's own limit is lower */
#define SF_READ_CHUNK 4096       /* bytes added to the buffer per read */

/* ------------------------------------------------------------ positions */

typedef struct sf_scan {
    sf *f;
    const char *t;
    size_t n, i;
    int line, col;
    char path[SF_PATH];
    int deep; /* > 0 while the path overflowed: record nothing */
} sf_scan;

static void scan_adv(sf_scan *s)
{
    unsigned char c = (unsigned char)s->t[s->i++];
    if (c == '\n') {
        s->line++;
        s->col = 1;
    } else if ((c & 0xC0) != 0x80) {
        s->col++; /* columns in characters, like jansson */
    }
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
    f->pos[f->npos++] = (sf_pos){p, line, col};
}

/* Appends c to the path at *k unless that would overflow it: then *over. */
static void path_put(sf_scan *s, size_t *k, char c, int *over)
{
    if (*k + 1 >= SF_PATH) {
        *over = 1;
        return;
    }
    s->path[(*k)++] = c;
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
    if (key && l) path_put(s, &k, '.', over);
    while (s->i < s->n && s->t[s->i] != '"') {
        char c = s->t[s->i];
        if (c == '\\' && s->i + 1 < s->n) {
            scan_adv(s);
            c = s->t[s->i];
            c = c == 'n' ? '\n' : c == 't' ? '\t' : c;
        }
        if (key) path_put(s, &k, c, over);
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

/* Past the opening bracket: 1 if close follows at once (an empty container). */
static int scan_open(sf_scan *s, char close)
{
    scan_adv(s);
    scan_ws(s);
    if (s->i < s->n && s->t[s->i] == close) {
        scan_adv(s);
        return 1;
    }
    return 0;
}

/* After a member: 1 past the closing bracket, -1 past a comma (another member
 * follows), 0 for anything else. */
static int scan_next(sf_scan *s, char close)
{
    scan_ws(s);
    if (s->i >= s->n) return 0;
    if (s->t[s->i] == close) {
        scan_adv(s);
        return 1;
    }
    if (s->t[s->i] != ',') return 0;
    scan_adv(s);
    return -1;
}

static int scan_value(sf_scan *s, int depth);

static int scan_object(sf_scan *s, int depth)
{
    if (scan_open(s, '}')) return 1;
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
        int end = scan_next(s, '}');
        if (end >= 0) return end;
    }
}

static int scan_array(sf_scan *s, int depth)
{
    if (scan_open(s, ']')) return 1;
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
        int end = scan_next(s, ']');
        if (end >= 0) return end;
    }
}

static int scan_value(sf_scan *s, int depth)
{
    scan_ws(s);
    if (s->i >= s->n || depth > SF_MAX_DEPTH) return 0;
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

/* ------------------------------------------------------------- messages */

static eng_result sf_vfail(const sf *f, const char *path, const char *fmt, va_list ap)
{
    char what[256];
    vsnprintf(what, sizeof what, fmt, ap);
    int line, col;
    sf_lookup(f, path, &line, &col);
    if (path[0]) return eng_fail(f->err, ENG_ERR_PARSE, "%s:%d:%d: %s: %s", f->name, line, col, path, what);
    return eng_fail(f->err, ENG_ERR_PARSE, "%s:%d:%d: %s", f->name, line, col, what);
}

eng_result eng_sf_fail(const sf *f, const char *path, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    eng_result r = sf_vfail(f, path, fmt, ap);
    va_end(ap);
    return r;
}

eng_result eng_sf_fail_key(const sf *f, const char *path, const char *key, const char *fmt, ...)
{
    char p[SF_PATH];
    eng_sf_join(p, path, key);
    va_list ap;
    va_start(ap, fmt);
    eng_result r = sf_vfail(f, p, fmt, ap);
    va_end(ap);
    return r;
}

eng_result eng_sf_missing(const sf *f, const char *path, const char *key)
{
    return eng_sf_fail(f, path, "missing key %s", key);
}

void eng_sf_join(char dst[SF_PATH], const char *parent, const char *key)
{
    if (snprintf(dst, SF_PATH, "%s%s%s", parent, parent[0] ? "." : "", key) >= SF_PATH) dst[SF_PATH - 1] = 0;
}

void eng_sf_join_idx(char dst[SF_PATH], const char *parent, size_t i)
{
    if (snprintf(dst, SF_PATH, "%s[%zu]", parent, i) >= SF_PATH) dst[SF_PATH - 1] = 0;
}

const char *eng_sf_what(const json_t *v)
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

void eng_sf_name_list(char *dst, size_t cap, const char *const *names, int quoted)
{
    size_t l = 0;
    dst[0] = 0;
    for (int i = 0; names[i] && l < cap; i++)
        l += (size_t)snprintf(dst + l, cap - l, quoted ? "%s\"%s\"" : "%s%s", i ? ", " : "", names[i]);
}

/* -------------------------------------------------------------- readers */

eng_result eng_sf_want(const sf *f, const json_t *v, const char *path, int ok, const char *expected)
{
    if (ok) return ENG_OK;
    return eng_sf_fail(f, path, "expected %s, got %s", expected, eng_sf_what(v));
}

eng_result eng_sf_check_keys(const sf *f, const json_t *obj, const char *path, const char *const *keys,
                             const char *what)
{
    const char *k;
    json_t *v;
    json_object_foreach((json_t *)obj, k, v) {
        int found = 0;
        for (int i = 0; keys[i] && !found; i++) found = !strcmp(k, keys[i]);
        if (!found) {
            char list[160];
            eng_sf_name_list(list, sizeof list, keys, 0);
            return eng_sf_fail_key(f, path, k, "unknown key for %s (keys: %s)", what, list);
        }
    }
    return ENG_OK;
}

eng_result eng_sf_need_object(const sf *f, const json_t *v, const char *path)
{
    return eng_sf_want(f, v, path, json_is_object(v), "an object");
}

static eng_result check_range(const sf *f, const char *path, double x, int flags)
{
    switch (flags & NUM_CHECK) {
    case NUM_POS:
        if (!(x > 0)) return eng_sf_fail(f, path, "%g must be > 0", x);
        break;
    case NUM_NONNEG:
        if (!(x >= 0)) return eng_sf_fail(f, path, "%g must be >= 0", x);
        break;
    case NUM_DUTY:
        if (!(x > 0 && x <= 1)) return eng_sf_fail(f, path, "%g must be in (0, 1]", x);
        break;
    case NUM_UNIT:
        if (!(x >= 0 && x <= 1)) return eng_sf_fail(f, path, "%g must be in [0, 1]", x);
        break;
    }
    return ENG_OK;
}

/* One number at path: finite, in range, and still finite once scaled. */
static eng_result scaled_number(const sf *f, const json_t *v, const char *path, int flags, double scale, double *out)
{
    TRY(eng_sf_want(f, v, path, json_is_number(v), "a number"));
    double x = json_number_value(v);
    if (!isfinite(x)) return eng_sf_fail(f, path, "%g is not finite", x);
    TRY(check_range(f, path, x, flags));
    double y = x * scale;
    if (!isfinite(y)) return eng_sf_fail(f, path, "%g is out of range", x);
    *out = y;
    return ENG_OK;
}

eng_result eng_sf_num_key(const sf *f, const json_t *obj, const char *path, const char *key, int flags, double scale,
                          double *out, int *present)
{
    char p[SF_PATH];
    json_t *v = json_object_get(obj, key);
    if (present) *present = v != NULL;
    if (!v) return flags & NUM_REQ ? eng_sf_missing(f, path, key) : ENG_OK;
    eng_sf_join(p, path, key);
    return scaled_number(f, v, p, flags, scale, out);
}

eng_result eng_sf_vec_key(const sf *f, const json_t *obj, const char *path, const char *key, int n, int flags,
                          double scale, double *out, int *present)
{
    char p[SF_PATH], q[SF_PATH];
    double tmp[4];
    json_t *v = json_object_get(obj, key);
    if (present) *present = v != NULL;
    if (!v) return flags & NUM_REQ ? eng_sf_missing(f, path, key) : ENG_OK;
    eng_sf_join(p, path, key);
    if (!json_is_array(v)) return eng_sf_fail(f, p, "expected an array of %d numbers, got %s", n, eng_sf_what(v));
    if ((int)json_array_size(v) != n) return eng_sf_fail(f, p, "expected %d numbers, got %zu", n, json_array_size(v));
    int nonzero = 0;
    for (int i = 0; i < n; i++) {
        json_t *e = json_array_get(v, (size_t)i);
        eng_sf_join_idx(q, p, (size_t)i);
        TRY(scaled_number(f, e, q, flags, scale, &tmp[i]));
        nonzero |= json_number_value(e) != 0;
    }
    if ((flags & NUM_NONZERO) && !nonzero) return eng_sf_fail(f, p, "must not be a zero vector");
    memcpy(out, tmp, (size_t)n * sizeof *out);
    return ENG_OK;
}

eng_result eng_sf_int_value(const sf *f, const json_t *v, const char *p, long lo, long hi, int *out)
{
    if (!json_is_integer(v)) return eng_sf_fail(f, p, "expected an integer, got %s", eng_sf_what(v));
    json_int_t x = json_integer_value(v);
    if (x < lo || x > hi) return eng_sf_fail(f, p, "%lld must be in %ld..%ld", (long long)x, lo, hi);
    *out = (int)x;
    return ENG_OK;
}

eng_result eng_sf_int_key(const sf *f, const json_t *obj, const char *path, const char *key, int req, long lo, long hi,
                          int *out)
{
    char p[SF_PATH];
    json_t *v = json_object_get(obj, key);
    if (!v) return req ? eng_sf_missing(f, path, key) : ENG_OK;
    eng_sf_join(p, path, key);
    return eng_sf_int_value(f, v, p, lo, hi, out);
}

eng_result eng_sf_bool_key(const sf *f, const json_t *obj, const char *path, const char *key, int *out)
{
    char p[SF_PATH];
    json_t *v = json_object_get(obj, key);
    if (!v) return ENG_OK;
    eng_sf_join(p, path, key);
    TRY(eng_sf_want(f, v, p, json_is_boolean(v), "true or false"));
    *out = json_is_true(v);
    return ENG_OK;
}

eng_result eng_sf_enum_value(const sf *f, const json_t *v, const char *p, const char *const *names, int *out)
{
    char list[160];
    eng_sf_name_list(list, sizeof list, names, 1);
    if (!json_is_string(v)) return eng_sf_fail(f, p, "expected one of %s, got %s", list, eng_sf_what(v));
    const char *s = json_string_value(v);
    for (int i = 0; names[i]; i++)
        if (!strcmp(s, names[i])) {
            *out = i;
            return ENG_OK;
        }
    return eng_sf_fail(f, p, "\"%.40s\" is not one of %s", s, list);
}

eng_result eng_sf_enum_key(const sf *f, const json_t *obj, const char *path, const char *key, int req,
                           const char *const *names, int *out)
{
    char p[SF_PATH];
    json_t *v = json_object_get(obj, key);
    if (!v) return req ? eng_sf_missing(f, path, key) : ENG_OK;
    eng_sf_join(p, path, key);
    return eng_sf_enum_value(f, v, p, names, out);
}

/* ---------------------------------------------------------- open, close */

static eng_result read_text(const char *path, char **out, size_t *len, eng_error *err)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) return eng_fail(err, ENG_ERR_IO, "cannot open scene file '%s': %s", path, strerror(errno));
    char *buf = NULL;
    size_t n = 0, cap = 0;
    for (;;) {
        if (!eng_grow((void **)&buf, &cap, n + SF_READ_CHUNK, 1)) {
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

eng_result eng_sf_open(sf *f, const char *path, eng_error *err, json_t **root)
{
    memset(f, 0, sizeof *f);
    *root = NULL;
    f->path = path;
    f->err = err;
    size_t pl = strlen(path);
    /* Messages must keep room for line, key and value: shorten a long path from the left. */
    if (pl < sizeof f->name) {
        snprintf(f->name, sizeof f->name, "%s", path);
    } else {
        snprintf(f->name, sizeof f->name, "...%s", path + pl - (sizeof f->name - 4));
    }

    char *text = NULL;
    TRY(read_text(path, &text, &f->len, err));
    f->text = text;

    json_error_t je;
    *root = json_loadb(text, f->len, JSON_REJECT_DUPLICATES | JSON_DECODE_ANY, &je);
    if (!*root) {
        if (je.line > 0) return eng_fail(err, ENG_ERR_PARSE, "%s:%d:%d: %s", f->name, je.line, je.column, je.text);
        return eng_fail(err, ENG_ERR_PARSE, "%s: %s", f->name, je.text);
    }
    sf_scan sc = {.f = f, .t = text, .n = f->len, .line = 1, .col = 1};
    scan_value(&sc, 0);
    return ENG_OK;
}

void eng_sf_close(sf *f)
{
    for (size_t i = 0; i < f->npos; i++) free(f->pos[i].path);
    free(f->pos);
    free((char *)f->text);
    f->pos = NULL;
    f->text = NULL;
    f->npos = f->cap = 0;
}
