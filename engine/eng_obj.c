/* eng_obj.c - a Wavefront OBJ loader that names the file and line of every
 * error and treats any input, however broken, as data (never trusts a count,
 * an index or a line length). */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif
#include "eng_internal.h"

#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_FILE ((size_t)1 << 31)      /* 2 GiB */
#define READ_CHUNK 65536                /* bytes added to the buffer per read */
#define MAX_TOKENS 64                   /* kept per line; a longer face is split as it is read */
#define MAX_V_TOKENS 8                  /* "v x y z" and w, or r g b colours */
/* Fibonacci hashing: times 2^64 / golden ratio, then drop the 20 low bits (the
 * poorly mixed ones); the 44 left index any table (at most ~2^31 slots). */
#define HASH_MUL 0x9e3779b97f4a7c15ull
#define HASH_SHIFT 20

typedef struct obj {
    const char *name;
    long line;
    eng_error *err;
    double *v;  size_t nv, cap_v;       /* 3 per position */
    double *vn; size_t nn, cap_n;       /* 3 per normal, normalised */
    size_t nvt;
    int32_t *c; size_t nc, cap_c;       /* 2 per triangle corner: position, normal (-1: none) */
    int all_normals;
    int32_t *face; size_t cap_face;     /* one face's corners, 2 each */
} obj;

/* Statements this loader does not need but must not reject. */
static const char *const ignored[] = {
    "o", "g", "s", "usemtl", "mtllib", "l", "p", "vp", "cstype", "deg", "bmat", "step", "curv",
    "curv2", "surf", "parm", "trim", "hole", "scrv", "sp", "end", "con", "mg", "bevel",
    "c_interp", "d_interp", "lod", "shadow_obj", "trace_obj", "ctech", "stech", "maplib", "usemap",
};

static eng_result bad(obj *o, const char *fmt, const char *what)
{
    char detail[160];
    snprintf(detail, sizeof detail, fmt, what);
    return eng_fail(o->err, ENG_ERR_PARSE, "%s:%ld: %s", o->name, o->line, detail);
}

static int parse_double(const char *s, double *out)
{
    char *end;
    errno = 0;
    double x = strtod(s, &end);
    if (end == s || *end || !isfinite(x))
        return 0;
    *out = x;
    return 1;
}

/* An OBJ index: 1-based, or negative relative to the `count` seen so far.
 * Returns the 0-based index, or -1 if malformed or out of range. */
static long parse_index(const char *s, const char *end, size_t count)
{
    if (s == end)
        return -1;
    const char *p = s;
    int neg = 0;
    if (*p == '-' || *p == '+')
        neg = *p++ == '-';
    if (p == end)
        return -1;
    long long v = 0;
    for (; p < end; p++) {
        if (*p < '0' || *p > '9')
            return -1;
        v = v * 10 + (*p - '0');
        if (v > INT_MAX)
            return -1;
    }
    if (v == 0)
        return -1;
    long long i = neg ? (long long)count - v : v - 1;
    return (i >= 0 && (size_t)i < count) ? (long)i : -1;
}

static eng_result parse_corner(obj *o, const char *tok, int32_t *vi, int32_t *ni)
{
    const char *s1 = strchr(tok, '/'), *end = tok + strlen(tok);
    const char *s2 = s1 ? strchr(s1 + 1, '/') : NULL;
    if (s2 && strchr(s2 + 1, '/'))
        return bad(o, "face corner '%s' has more than three fields", tok);
    long v = parse_index(tok, s1 ? s1 : end, o->nv);
    if (v < 0)
        return bad(o, "face corner '%s': bad or out-of-range vertex index", tok);
    *vi = (int32_t)v;
    *ni = -1;
    if (s1) {
        const char *t_end = s2 ? s2 : end;
        if (t_end > s1 + 1 && parse_index(s1 + 1, t_end, o->nvt) < 0)
            return bad(o, "face corner '%s': bad or out-of-range texture index", tok);
        if (!s2 && t_end == s1 + 1)
            return bad(o, "face corner '%s': empty texture index", tok);
        if (s2) {
            long n = parse_index(s2 + 1, end, o->nn);
            if (n < 0)
                return bad(o, "face corner '%s': bad or out-of-range normal index", tok);
            *ni = (int32_t)n;
        }
    }
    return ENG_OK;
}

static int is_blank(char c)
{
    return c == ' ' || c == '\t' || c == '\v' || c == '\f';
}

/* The next blank-separated token from *p, NUL-terminated in place, with *p
 * past it; NULL at the end of the line. */
static char *next_token(char **p)
{
    char *s = *p;
    while (is_blank(*s))
        s++;
    if (!*s) {
        *p = s;
        return NULL;
    }
    char *t = s;
    while (*s && !is_blank(*s))
        s++;
    if (*s)
        *s++ = 0;
    *p = s;
    return t;
}

static eng_result out_of_memory(const obj *o)
{
    return eng_fail(o->err, ENG_ERR_ALLOC, "%s:%ld: out of memory", o->name, o->line);
}

/* "v x y z [w | r g b]" or "vn x y z". */
static eng_result parse_vertex(obj *o, char *const *tok, int nt, int more)
{
    const char *kw = tok[0];
    int is_n = kw[1] == 'n';
    /* v may carry w or vertex colours after x y z. */
    if (nt < 4 || (is_n && nt != 4) || nt > MAX_V_TOKENS || more)
        return bad(o, "'%s' needs three numbers", kw);
    double x[3];
    for (int k = 0; k < 3; k++)
        if (!parse_double(tok[1 + k], &x[k]))
            return bad(o, "'%s' is not a finite number", tok[1 + k]);
    for (int k = 4; k < nt; k++) {
        double ignore;
        if (!parse_double(tok[k], &ignore))
            return bad(o, "'%s' is not a finite number", tok[k]);
    }
    size_t *n = is_n ? &o->nn : &o->nv;
    if (*n >= ENG_MESH_MAX_ELEMS)
        return bad(o, "more than 2^28 '%s' lines", kw);
    if (is_n) {
        if (!eng_grow((void **)&o->vn, &o->cap_n, 3 * (o->nn + 1), sizeof *o->vn))
            return out_of_memory(o);
        if (eng_normalize3(x, o->vn + 3 * o->nn) == 0 || !eng_finite3(o->vn + 3 * o->nn))
            return bad(o, "%s has zero (or overflowing) length", "normal");
    } else {
        if (!eng_grow((void **)&o->v, &o->cap_v, 3 * (o->nv + 1), sizeof *o->v))
            return out_of_memory(o);
        memcpy(o->v + 3 * o->nv, x, sizeof x);
    }
    (*n)++;
    return ENG_OK;
}

/* "vt u [v [w]]": counted for index checks, otherwise unused. */
static eng_result parse_texcoord(obj *o, char *const *tok, int nt)
{
    if (nt < 2 || nt > 4)
        return bad(o, "'%s' needs one to three numbers", tok[0]);
    for (int k = 1; k < nt; k++) {
        double ignore;
        if (!parse_double(tok[k], &ignore))
            return bad(o, "'%s' is not a finite number", tok[k]);
    }
    o->nvt++;
    return ENG_OK;
}

/* "f c1 c2 c3 ...": a polygon of any size, fanned into triangles from c1.
 * tok holds the first nt tokens; with more set, the rest of the line follows
 * the last one, still to be split. */
static eng_result parse_face(obj *o, char *const *tok, int nt, int more)
{
    size_t nf = 0;
    char *p = tok[1];
    for (int k = 1;; k++) {
        const char *t;
        if (k < nt) {
            t = tok[k];
            p = tok[k] + strlen(tok[k]) + 1;
        } else {
            if (k == nt && !more)
                break;
            if (!(t = next_token(&p)))
                break;
        }
        if (!eng_grow((void **)&o->face, &o->cap_face, 2 * (nf + 1), sizeof *o->face))
            return out_of_memory(o);
        eng_result r = parse_corner(o, t, &o->face[2 * nf], &o->face[2 * nf + 1]);
        if (r)
            return r;
        if (o->face[2 * nf + 1] < 0)
            o->all_normals = 0;
        nf++;
    }
    if (nf < 3) {
        char n[16];
        snprintf(n, sizeof n, "%zu", nf);
        return bad(o, "face has %s corners, needs at least 3", n);
    }
    size_t ntri = nf - 2;
    if (o->nc / 3 + ntri > ENG_MESH_MAX_ELEMS)
        return bad(o, "more than 2^28 %s", "triangles");
    if (!eng_grow((void **)&o->c, &o->cap_c, 2 * (o->nc + 3 * ntri), sizeof *o->c))
        return out_of_memory(o);
    for (size_t k = 1; k + 1 < nf; k++) {
        size_t pick[3] = { 0, k, k + 1 };
        for (int j = 0; j < 3; j++) {
            o->c[2 * o->nc] = o->face[2 * pick[j]];
            o->c[2 * o->nc + 1] = o->face[2 * pick[j] + 1];
            o->nc++;
        }
    }
    return ENG_OK;
}

static eng_result parse_line(obj *o, char *line)
{
    char *tok[MAX_TOKENS];
    int nt = 0, more = 0;
    for (char *p = line;;) {
        char *q = p;
        while (is_blank(*q))
            q++;
        if (!*q)
            break;
        if (nt == MAX_TOKENS) {     /* only faces can be this long: parse_face splits the rest */
            more = 1;
            break;
        }
        tok[nt++] = next_token(&p);
    }
    if (nt == 0)
        return ENG_OK;
    const char *kw = tok[0];
    if (!strcmp(kw, "v") || !strcmp(kw, "vn"))
        return parse_vertex(o, tok, nt, more);
    if (!strcmp(kw, "vt"))
        return parse_texcoord(o, tok, nt);
    if (!strcmp(kw, "f"))
        return parse_face(o, tok, nt, more);
    for (size_t k = 0; k < sizeof ignored / sizeof *ignored; k++)
        if (!strcmp(kw, ignored[k]))
            return ENG_OK;
    return bad(o, "unknown statement '%.40s'", kw);
}

/* Vertices from unique (position, normal) pairs, through an open-addressing table. */
static eng_result build_with_normals(obj *o, eng_mesh *m, size_t *nv_out)
{
    size_t cap = 16;
    while (cap < 2 * o->nc)
        cap *= 2;
    uint64_t *key = malloc(cap * sizeof *key);
    uint32_t *val = malloc(cap * sizeof *val);
    if (!key || !val) {
        free(key);
        free(val);
        return eng_fail(o->err, ENG_ERR_ALLOC, "%s: out of memory for %zu corners", o->name, o->nc);
    }
    memset(key, 0xff, cap * sizeof *key);
    size_t nv = 0;
    for (size_t i = 0; i < o->nc; i++) {
        uint64_t k = (uint64_t)(uint32_t)o->c[2 * i] << 32 | (uint32_t)o->c[2 * i + 1];
        size_t h = (size_t)((k * HASH_MUL) >> HASH_SHIFT) & (cap - 1);
        while (key[h] != UINT64_MAX && key[h] != k)
            h = (h + 1) & (cap - 1);
        if (key[h] == UINT64_MAX) {
            if (nv == (size_t)m->nv) {
                free(key);
                free(val);
                return eng_fail(o->err, ENG_ERR_ALLOC, "%s: more than %d distinct vertices",
                                o->name, m->nv);
            }
            key[h] = k;
            val[h] = (uint32_t)nv;
            memcpy(m->pos + 3 * nv, o->v + 3 * o->c[2 * i], 3 * sizeof *m->pos);
            memcpy(m->normal + 3 * nv, o->vn + 3 * o->c[2 * i + 1], 3 * sizeof *m->normal);
            nv++;
        }
        m->idx[i] = val[h];
    }
    free(key);
    free(val);
    *nv_out = nv;
    return ENG_OK;
}

eng_result eng_mesh_parse_obj(const char *text, size_t len, const char *name,
                              eng_mesh **out, eng_error *err)
{
    if (!out)
        return eng_fail(err, ENG_ERR_PARAM, "eng_mesh_parse_obj: out is NULL");
    *out = NULL;
    if (!name)
        name = "<obj>";
    if (!text && len)
        return eng_fail(err, ENG_ERR_PARAM, "%s: text is NULL", name);
    obj o = { .name = name, .err = err, .all_normals = 1 };
    char *line = NULL;
    size_t cap_line = 0;
    eng_result r = ENG_OK;
    for (size_t at = 0; at < len && !r;) {
        const char *s = text + at;
        const char *nl = memchr(s, '\n', len - at);
        size_t n = nl ? (size_t)(nl - s) : len - at;
        at += n + (nl != NULL);
        o.line++;
        if (memchr(s, 0, n)) {
            r = bad(&o, "%s", "NUL byte in a text line (binary file?)");
            break;
        }
        const char *hash = memchr(s, '#', n);
        if (hash)
            n = (size_t)(hash - s);
        while (n > 0 && (s[n - 1] == '\r' || s[n - 1] == ' ' || s[n - 1] == '\t'))
            n--;
        if (!eng_grow((void **)&line, &cap_line, n + 1, 1)) {
            r = eng_fail(err, ENG_ERR_ALLOC, "%s:%ld: out of memory for a line", name, o.line);
            break;
        }
        memcpy(line, s, n);
        line[n] = 0;
        r = parse_line(&o, line);
    }
    free(line);
    if (!r && o.nc == 0)
        r = eng_fail(err, ENG_ERR_PARSE, "%s: no faces (%zu vertices, %ld lines)", name, o.nv, o.line);
    eng_mesh *m = NULL;
    if (!r) {
        int nv = o.all_normals ? (int)(o.nc < ENG_MESH_MAX_ELEMS ? o.nc : ENG_MESH_MAX_ELEMS) : (int)o.nv;
        r = eng_mesh_create(nv, (int)(o.nc / 3), &m, err);
    }
    if (!r) {
        if (o.all_normals) {
            size_t nv = 0;
            r = build_with_normals(&o, m, &nv);
            m->nv = (int)nv;    /* the arrays are larger than needed; fine to leave */
        } else {
            memcpy(m->pos, o.v, 3 * o.nv * sizeof *m->pos);
            for (size_t i = 0; i < o.nc; i++)
                m->idx[i] = (uint32_t)o.c[2 * i];
            eng_mesh_compute_normals(m);
        }
    }
    free(o.v);
    free(o.vn);
    free(o.c);
    free(o.face);
    if (r) {
        eng_mesh_destroy(m);
        return r;
    }
    *out = m;
    return ENG_OK;
}

eng_result eng_mesh_load_obj(const char *path, eng_mesh **out, eng_error *err)
{
    if (!path || !out)
        return eng_fail(err, ENG_ERR_PARAM, "eng_mesh_load_obj: path or out is NULL");
    *out = NULL;
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return eng_fail(err, ENG_ERR_IO, "cannot open '%s': %s", path, strerror(errno));
    char *buf = NULL;
    size_t n = 0, cap = 0;
    eng_result r = ENG_OK;
    for (;;) {
        if (n == cap && !eng_grow((void **)&buf, &cap, n + READ_CHUNK, 1)) {
            r = eng_fail(err, ENG_ERR_ALLOC, "'%s': out of memory reading the file", path);
            break;
        }
        size_t got = fread(buf + n, 1, cap - n, fp);
        n += got;
        if (got == 0) {
            if (ferror(fp))
                r = eng_fail(err, ENG_ERR_IO, "cannot read '%s': %s", path, strerror(errno));
            break;
        }
        if (n > MAX_FILE) {
            r = eng_fail(err, ENG_ERR_ALLOC, "'%s' is larger than 2 GiB", path);
            break;
        }
    }
    fclose(fp);
    if (!r)
        r = eng_mesh_parse_obj(buf, n, path, out, err);
    free(buf);
    return r;
}
