/* eng_core.c - result strings, error messages, growable arrays, safe file output. */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif
#include "eng_internal.h"

#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define GROW_MIN 16     /* first capacity: small arrays skip the 1, 2, 4, 8 reallocations */

const char *eng_result_str(eng_result r)
{
    switch (r) {
    case ENG_OK: return "ok";
    case ENG_ERR_PARAM: return "bad parameter";
    case ENG_ERR_ALLOC: return "out of memory or too large";
    case ENG_ERR_IO: return "input/output error";
    case ENG_ERR_PARSE: return "malformed input file";
    }
    return "unknown result";
}

eng_result eng_fail(eng_error *err, eng_result code, const char *fmt, ...)
{
    if (err) {
        va_list ap;
        err->code = code;
        va_start(ap, fmt);
        vsnprintf(err->msg, sizeof err->msg, fmt, ap);
        va_end(ap);
    }
    return code;
}

int eng_grow(void **p, size_t *cap, size_t need, size_t size)
{
    if (need <= *cap)
        return 1;
    size_t n = *cap ? *cap : GROW_MIN;
    while (n < need) {
        if (n > SIZE_MAX / 2)
            return 0;
        n *= 2;
    }
    if (n > SIZE_MAX / size)
        return 0;
    void *q = realloc(*p, n * size);
    if (!q)
        return 0;
    *p = q;
    *cap = n;
    return 1;
}

eng_result eng_tmpfile_open(eng_tmpfile *t, const char *path, eng_error *err)
{
    t->tmp = NULL;
    t->fp = NULL;
    if (!path || !*path)
        return eng_fail(err, ENG_ERR_PARAM, "output path is empty");
    static const char suffix[] = ".XXXXXX";
    size_t n = strlen(path);
    t->tmp = malloc(n + sizeof suffix);
    if (!t->tmp)
        return eng_fail(err, ENG_ERR_ALLOC, "out of memory for a temporary name");
    memcpy(t->tmp, path, n);
    memcpy(t->tmp + n, suffix, sizeof suffix);
    /* mkstemp: a fresh name in the destination's directory, so rename is atomic. */
    int fd = mkstemp(t->tmp);
    if (fd < 0) {
        eng_result r = eng_fail(err, ENG_ERR_IO, "cannot create a temporary file for '%s': %s",
                                path, strerror(errno));
        free(t->tmp);
        t->tmp = NULL;
        return r;
    }
    /* mkstemp makes the file 0600; an image is meant to be readable. The umask
     * is not consulted because reading it means setting it, which races. */
    (void)fchmod(fd, 0644);
    t->fp = fdopen(fd, "wb");
    if (!t->fp) {
        eng_result r = eng_fail(err, ENG_ERR_IO, "cannot open '%s': %s", t->tmp, strerror(errno));
        close(fd);
        unlink(t->tmp);
        free(t->tmp);
        t->tmp = NULL;
        return r;
    }
    return ENG_OK;
}

eng_result eng_tmpfile_close(eng_tmpfile *t, const char *path, int ok, eng_error *err)
{
    eng_result r = ENG_OK;
    FILE *fp = t->fp;
    if (!fp)
        return eng_fail(err, ENG_ERR_IO, "'%s' was not opened", path);
    if (ok && (fflush(fp) != 0 || ferror(fp)))
        ok = 0, r = eng_fail(err, ENG_ERR_IO, "cannot write '%s': %s", path, strerror(errno));
    if (fclose(fp) != 0 && ok)
        ok = 0, r = eng_fail(err, ENG_ERR_IO, "cannot close '%s': %s", path, strerror(errno));
    if (ok && rename(t->tmp, path) != 0)
        ok = 0, r = eng_fail(err, ENG_ERR_IO, "cannot rename '%s' to '%s': %s", t->tmp, path,
                             strerror(errno));
    if (!ok) {
        unlink(t->tmp);
        if (r == ENG_OK)
            r = ENG_ERR_IO;     /* the caller's failure: its message stands */
    }
    free(t->tmp);
    t->tmp = NULL;
    t->fp = NULL;
    return r;
}
