/* eng_image.c - 8-bit and float images, PNG via stb, PFM, pixel hashes.
 *
 * The one translation unit of the project that compiles the stb_image_write
 * and stb_image implementations (their symbols are exported from here: no
 * other .c may define STB_IMAGE*_IMPLEMENTATION). stb's global settings are
 * left at their defaults and must stay so (they are shared by every thread;
 * stbi_flip_vertically_on_write in particular would flip every PNG). */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif
#include "eng_internal.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wimplicit-fallthrough"
#endif
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image_write.h>
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#define STBI_ONLY_PNM
#include <stb_image.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

#define FNV1A64_PRIME 0x100000001b3ull    /* FNV's 64-bit prime, 2^40 + 2^8 + 0xb3 */

uint64_t eng_fnv1a64(uint64_t h, const void *data, size_t n)
{
    const unsigned char *p = data;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= FNV1A64_PRIME;
    }
    return h;
}

static uint64_t hash_header(int w, int h, int channels)
{
    int v[3] = { w, h, channels };
    uint64_t hh = ENG_FNV1A64_INIT;
    for (int i = 0; i < 3; i++) {
        uint32_t u = (uint32_t)v[i];
        unsigned char b[4] = { (unsigned char)u, (unsigned char)(u >> 8), (unsigned char)(u >> 16),
                               (unsigned char)(u >> 24) };
        hh = eng_fnv1a64(hh, b, 4);
    }
    return hh;
}

uint64_t eng_image_hash(const eng_image *img)
{
    if (!img || !img->pixels)
        return ENG_FNV1A64_INIT;
    uint64_t h = hash_header(img->w, img->h, img->channels);
    for (int y = 0; y < img->h; y++)
        h = eng_fnv1a64(h, img->pixels + (size_t)y * img->stride, (size_t)img->w * img->channels);
    return h;
}

uint64_t eng_imagef_hash(const eng_imagef *img)
{
    if (!img || !img->pixels)
        return ENG_FNV1A64_INIT;
    uint64_t h = hash_header(img->w, img->h, img->channels);
    for (int y = 0; y < img->h; y++)
        h = eng_fnv1a64(h, img->pixels + (size_t)y * img->stride,
                        (size_t)img->w * img->channels * sizeof(float));
    return h;
}

/* ------------------------------------------------------------- 8-bit */

eng_result eng_image_create(int w, int h, int channels, eng_image **out, eng_error *err)
{
    if (!out)
        return eng_fail(err, ENG_ERR_PARAM, "eng_image_create: out is NULL");
    *out = NULL;
    if (w < 1 || w > ENG_MAX_DIM || h < 1 || h > ENG_MAX_DIM)
        return eng_fail(err, ENG_ERR_PARAM, "image size %d x %d outside [1, %d]", w, h, ENG_MAX_DIM);
    if (channels < 1 || channels > 4)
        return eng_fail(err, ENG_ERR_PARAM, "image channels %d outside [1, 4]", channels);
    eng_image *img = calloc(1, sizeof *img);
    if (!img)
        return eng_fail(err, ENG_ERR_ALLOC, "out of memory for an image");
    img->pixels = calloc((size_t)w * h * channels, 1);
    if (!img->pixels) {
        free(img);
        return eng_fail(err, ENG_ERR_ALLOC, "out of memory for a %d x %d x %d image", w, h, channels);
    }
    img->w = w;
    img->h = h;
    img->channels = channels;
    img->stride = w * channels;
    *out = img;
    return ENG_OK;
}

void eng_image_destroy(eng_image *img)
{
    if (!img)
        return;
    free(img->pixels);
    free(img);
}

typedef struct png_sink {
    FILE *fp;
    int failed;
} png_sink;

static void png_write_cb(void *ctx, void *data, int size)
{
    png_sink *s = ctx;
    if (size > 0 && fwrite(data, 1, (size_t)size, s->fp) != (size_t)size)
        s->failed = 1;
}

eng_result eng_image_write_png(const eng_image *img, const char *path, eng_error *err)
{
    if (!img || !img->pixels || !path)
        return eng_fail(err, ENG_ERR_PARAM, "eng_image_write_png: NULL image, pixels or path");
    if (img->w < 1 || img->w > ENG_MAX_DIM || img->h < 1 || img->h > ENG_MAX_DIM ||
        img->channels < 1 || img->channels > 4 || img->stride < img->w * img->channels)
        return eng_fail(err, ENG_ERR_PARAM, "'%s': bad image %d x %d x %d, stride %d", path,
                        img->w, img->h, img->channels, img->stride);
    eng_tmpfile tf;
    eng_result r = eng_tmpfile_open(&tf, path, err);
    if (r)
        return r;
    png_sink sink = { tf.fp, 0 };
    int ok = stbi_write_png_to_func(png_write_cb, &sink, img->w, img->h, img->channels,
                                    img->pixels, img->stride);
    if (!ok || sink.failed)
        eng_fail(err, ENG_ERR_IO, "cannot encode or write PNG '%s'%s", path,
                 sink.failed ? ": write failed" : "");
    return eng_tmpfile_close(&tf, path, ok && !sink.failed, err);
}

eng_result eng_image_read_png(const char *path, int channels, eng_image **out, eng_error *err)
{
    if (!path || !out)
        return eng_fail(err, ENG_ERR_PARAM, "eng_image_read_png: path or out is NULL");
    *out = NULL;
    if (channels < 0 || channels > 4)
        return eng_fail(err, ENG_ERR_PARAM, "'%s': channels %d outside [0, 4]", path, channels);
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return eng_fail(err, ENG_ERR_IO, "cannot open '%s': %s", path, strerror(errno));
    int w, h, n;
    /* Rows top-down whatever any other code set globally (the override is thread-local). */
    stbi_set_flip_vertically_on_load_thread(0);
    stbi_uc *data = stbi_load_from_file(fp, &w, &h, &n, channels);
    fclose(fp);
    if (!data)
        return eng_fail(err, ENG_ERR_PARSE, "cannot decode '%s': %s", path, stbi_failure_reason());
    int ch = channels ? channels : n;
    eng_result r = ENG_OK;
    if (w > ENG_MAX_DIM || h > ENG_MAX_DIM)
        r = eng_fail(err, ENG_ERR_ALLOC, "'%s' is %d x %d, larger than %d", path, w, h, ENG_MAX_DIM);
    else
        r = eng_image_create(w, h, ch, out, err);
    if (!r)
        memcpy((*out)->pixels, data, (size_t)w * h * ch);
    stbi_image_free(data);
    return r;
}

/* ------------------------------------------------------------- float */

eng_result eng_imagef_create(int w, int h, int channels, eng_imagef **out, eng_error *err)
{
    if (!out)
        return eng_fail(err, ENG_ERR_PARAM, "eng_imagef_create: out is NULL");
    *out = NULL;
    if (w < 1 || w > ENG_MAX_DIM || h < 1 || h > ENG_MAX_DIM)
        return eng_fail(err, ENG_ERR_PARAM, "image size %d x %d outside [1, %d]", w, h, ENG_MAX_DIM);
    if (channels != 1 && channels != 3)
        return eng_fail(err, ENG_ERR_PARAM, "float image channels %d: need 1 or 3", channels);
    eng_imagef *img = calloc(1, sizeof *img);
    if (!img)
        return eng_fail(err, ENG_ERR_ALLOC, "out of memory for an image");
    img->pixels = calloc((size_t)w * h * channels, sizeof *img->pixels);
    if (!img->pixels) {
        free(img);
        return eng_fail(err, ENG_ERR_ALLOC, "out of memory for a %d x %d x %d float image", w, h, channels);
    }
    img->w = w;
    img->h = h;
    img->channels = channels;
    img->stride = w * channels;
    *out = img;
    return ENG_OK;
}

void eng_imagef_destroy(eng_imagef *img)
{
    if (!img)
        return;
    free(img->pixels);
    free(img);
}

eng_result eng_imagef_write_pfm(const eng_imagef *img, const char *path, eng_error *err)
{
    if (!img || !img->pixels || !path)
        return eng_fail(err, ENG_ERR_PARAM, "eng_imagef_write_pfm: NULL image, pixels or path");
    if (img->w < 1 || img->w > ENG_MAX_DIM || img->h < 1 || img->h > ENG_MAX_DIM ||
        (img->channels != 1 && img->channels != 3) || img->stride < img->w * img->channels)
        return eng_fail(err, ENG_ERR_PARAM, "'%s': bad float image %d x %d x %d, stride %d", path,
                        img->w, img->h, img->channels, img->stride);
    size_t rowf = (size_t)img->w * img->channels;
    unsigned char *row = malloc(rowf * 4);
    if (!row)
        return eng_fail(err, ENG_ERR_ALLOC, "out of memory for a PFM row");
    eng_tmpfile tf;
    eng_result r = eng_tmpfile_open(&tf, path, err);
    if (r) {
        free(row);
        return r;
    }
    FILE *fp = tf.fp;
    int ok = fprintf(fp, "%s\n%d %d\n-1\n", img->channels == 3 ? "PF" : "Pf", img->w, img->h) > 0;
    /* The format stores the bottom row first; scale -1 says little-endian. */
    for (int y = img->h - 1; ok && y >= 0; y--) {
        const float *src = img->pixels + (size_t)y * img->stride;
        for (size_t i = 0; i < rowf; i++) {
            uint32_t u;
            memcpy(&u, src + i, 4);
            row[4 * i + 0] = (unsigned char)u;
            row[4 * i + 1] = (unsigned char)(u >> 8);
            row[4 * i + 2] = (unsigned char)(u >> 16);
            row[4 * i + 3] = (unsigned char)(u >> 24);
        }
        ok = fwrite(row, 4, rowf, fp) == rowf;
    }
    free(row);
    if (!ok)
        eng_fail(err, ENG_ERR_IO, "cannot write PFM '%s': %s", path, strerror(errno));
    return eng_tmpfile_close(&tf, path, ok, err);
}

/* One whitespace-delimited header token; consumes the single byte after it. */
static int pfm_token(FILE *fp, char *tok, int cap)
{
    int c, n = 0;
    do {
        c = fgetc(fp);
    } while (c == ' ' || c == '\t' || c == '\n' || c == '\r');
    while (c != EOF && c != ' ' && c != '\t' && c != '\n' && c != '\r') {
        if (n + 1 >= cap)
            return 0;
        tok[n++] = (char)c;
        c = fgetc(fp);
    }
    tok[n] = 0;
    return n > 0 && c != EOF;
}

static int parse_int(const char *s, int *v)
{
    char *end;
    errno = 0;
    long x = strtol(s, &end, 10);
    if (errno || end == s || *end || x < 1 || x > ENG_MAX_DIM)
        return 0;
    *v = (int)x;
    return 1;
}

eng_result eng_imagef_read_pfm(const char *path, eng_imagef **out, eng_error *err)
{
    if (!path || !out)
        return eng_fail(err, ENG_ERR_PARAM, "eng_imagef_read_pfm: path or out is NULL");
    *out = NULL;
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return eng_fail(err, ENG_ERR_IO, "cannot open '%s': %s", path, strerror(errno));
    char t0[8], t1[16], t2[16], t3[64];
    int w, h, ch;
    eng_result r = ENG_OK;
    if (!pfm_token(fp, t0, sizeof t0) || (strcmp(t0, "PF") && strcmp(t0, "Pf"))) {
        r = eng_fail(err, ENG_ERR_PARSE, "'%s': not a PFM file (no 'PF' or 'Pf' magic)", path);
        goto done;
    }
    ch = t0[1] == 'F' ? 3 : 1;
    if (!pfm_token(fp, t1, sizeof t1) || !pfm_token(fp, t2, sizeof t2) ||
        !parse_int(t1, &w) || !parse_int(t2, &h)) {
        r = eng_fail(err, ENG_ERR_PARSE, "'%s': bad PFM size (need two integers in [1, %d])", path,
                     ENG_MAX_DIM);
        goto done;
    }
    char *end = t3;
    double scale = 0;
    if (pfm_token(fp, t3, sizeof t3))
        scale = strtod(t3, &end);
    if (!(scale != 0 && isfinite(scale)) || *end) {
        r = eng_fail(err, ENG_ERR_PARSE, "'%s': bad PFM scale (need a non-zero number)", path);
        goto done;
    }
    r = eng_imagef_create(w, h, ch, out, err);
    if (r)
        goto done;
    size_t rowf = (size_t)w * ch;
    unsigned char *row = malloc(rowf * 4);
    if (!row) {
        r = eng_fail(err, ENG_ERR_ALLOC, "out of memory for a PFM row");
        goto done;
    }
    int little = scale < 0;
    for (int y = h - 1; y >= 0 && !r; y--) {
        if (fread(row, 4, rowf, fp) != rowf) {
            r = eng_fail(err, ENG_ERR_PARSE, "'%s': PFM data ends early (row %d of %d from the bottom)",
                         path, h - 1 - y, h);
            break;
        }
        float *dst = (*out)->pixels + (size_t)y * (*out)->stride;
        for (size_t i = 0; i < rowf; i++) {
            const unsigned char *b = row + 4 * i;
            uint32_t u = little ? (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24
                                : (uint32_t)b[3] | (uint32_t)b[2] << 8 | (uint32_t)b[1] << 16 | (uint32_t)b[0] << 24;
            memcpy(dst + i, &u, 4);
        }
    }
    free(row);
done:
    fclose(fp);
    if (r) {
        eng_imagef_destroy(*out);
        *out = NULL;
    }
    return r;
}
