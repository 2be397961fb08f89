/* eng_scenefile_json.h - the strict JSON layer under scene files; private to
 * eng_scenefile.c and eng_scenefile_json.c, not installed.
 *
 * eng_sf_open reads a file whole, parses it with jansson and records where
 * every key and array element stands; the readers below then take typed
 * values out of the tree, and every message they write is an ENG_ERR_PARSE
 * naming "file:line:column: key.path: what". A reader either fills its output
 * or fails and leaves it untouched. Paths are borrowed strings like
 * "meshes[1].albedo"; "" is the top level. Single-threaded: one sf per load. */
#ifndef ENG_SCENEFILE_JSON_H
#define ENG_SCENEFILE_JSON_H

#include "eng_internal.h"

#include <jansson.h>

#define SF_PATH 160        /* longest key path kept for messages */
#define SF_MAX_INT 1000000 /* samples, counts: far beyond anything renderable */

#define TRY(x)               \
    do {                     \
        eng_result r_ = (x); \
        if (r_) return r_;   \
    } while (0)

typedef struct sf_pos {
    char *path;
    int line, col;
} sf_pos;

/* One scene file being read. */
typedef struct sf {
    char name[112];   /* the file as messages name it */
    const char *path; /* as given, for the directory of relative OBJ paths */
    const char *text;
    size_t len;
    sf_pos *pos;
    size_t npos, cap;
    eng_error *err;
} sf;

/* Reads and parses path (borrowed: kept in f) into *root, owned by the caller
 * until eng_sf_close. Syntax errors give jansson's file:line:column. */
eng_result eng_sf_open(sf *f, const char *path, eng_error *err, json_t **root);
/* Frees what eng_sf_open allocated (not root); safe after a failed open. */
void eng_sf_close(sf *f);

/* The message "file:line:column: path: what" for the position of path (or of
 * its nearest recorded parent); returns ENG_ERR_PARSE. */
eng_result eng_sf_fail(const sf *f, const char *path, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
/* The same at path.key. */
eng_result eng_sf_fail_key(const sf *f, const char *path, const char *key, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
eng_result eng_sf_missing(const sf *f, const char *path, const char *key);

/* dst = parent.key or parent[i], cut at SF_PATH - 1 bytes. */
void eng_sf_join(char dst[SF_PATH], const char *parent, const char *key);
void eng_sf_join_idx(char dst[SF_PATH], const char *parent, size_t i);
/* "an object", "a string", ... for messages. */
const char *eng_sf_what(const json_t *v);
/* names (NULL-terminated) as "a, b, c" or, quoted, "\"a\", \"b\"", cut to cap. */
void eng_sf_name_list(char *dst, size_t cap, const char *const *names, int quoted);

/* ENG_OK if ok, else "expected <expected>, got <what v is>". */
eng_result eng_sf_want(const sf *f, const json_t *v, const char *path, int ok, const char *expected);
eng_result eng_sf_need_object(const sf *f, const json_t *v, const char *path);
/* Every key of obj must be in keys (NULL-terminated); `what` says whose keys
 * they are, for the message. */
eng_result eng_sf_check_keys(const sf *f, const json_t *obj, const char *path, const char *const *keys,
                             const char *what);

/* Flags for number readers: one range check, and what else is asked. */
enum {
    NUM_ANY = 0, /* finite */
    NUM_POS,     /* > 0 */
    NUM_NONNEG,  /* >= 0 */
    NUM_DUTY,    /* (0, 1] */
    NUM_UNIT,    /* [0, 1] */
    NUM_CHECK = 7,
    NUM_REQ = 8,     /* key must be present */
    NUM_NONZERO = 16 /* vectors: not all zero */
};

/* obj.key, a number, times scale into *out; absent: *out untouched (and an
 * error if NUM_REQ). *present (may be NULL) says which. */
eng_result eng_sf_num_key(const sf *f, const json_t *obj, const char *path, const char *key, int flags, double scale,
                          double *out, int *present);
/* obj.key, an array of n (at most 4) numbers, each times scale. */
eng_result eng_sf_vec_key(const sf *f, const json_t *obj, const char *path, const char *key, int n, int flags,
                          double scale, double *out, int *present);
/* An integer in lo..hi; the _key readers leave *out untouched when the key is
 * absent (an error if req). */
eng_result eng_sf_int_value(const sf *f, const json_t *v, const char *p, long lo, long hi, int *out);
eng_result eng_sf_int_key(const sf *f, const json_t *obj, const char *path, const char *key, int req, long lo, long hi,
                          int *out);
eng_result eng_sf_bool_key(const sf *f, const json_t *obj, const char *path, const char *key, int *out);
/* A string that must be one of names (NULL-terminated): its index. */
eng_result eng_sf_enum_value(const sf *f, const json_t *v, const char *p, const char *const *names, int *out);
eng_result eng_sf_enum_key(const sf *f, const json_t *obj, const char *path, const char *key, int req,
                           const char *const *names, int *out);

#endif
