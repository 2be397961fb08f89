/* eng_gbuffer.c - G-buffer storage, its hash and debug pictures. */
#include "eng_internal.h"

#include <stdlib.h>
#include <string.h>

/* ENG_VIEW_ID: channel levels from 64 up, so that no id reads as the black of
 * an empty pixel. */
#define ID_LEVEL_MIN 64
#define ID_LEVEL_MASK 0xbf      /* 64 + 0xbf = 255 */
/* ENG_VIEW_DEPTH: near white to far grey, with black left to empty pixels. */
#define DEPTH_FAR_GREY 0.1

eng_result eng_gbuffer_create(int w, int h, eng_gbuffer **out, eng_error *err)
{
    if (!out)
        return eng_fail(err, ENG_ERR_PARAM, "eng_gbuffer_create: out is NULL");
    *out = NULL;
    if (w < 1 || w > ENG_MAX_DIM || h < 1 || h > ENG_MAX_DIM)
        return eng_fail(err, ENG_ERR_PARAM, "G-buffer size %d x %d outside [1, %d]", w, h, ENG_MAX_DIM);
    eng_gbuffer *gb = calloc(1, sizeof *gb);
    if (!gb)
        return eng_fail(err, ENG_ERR_ALLOC, "out of memory for a G-buffer");
    size_t n = (size_t)w * h;
    gb->w = w;
    gb->h = h;
    gb->grid = eng_tile_grid_make(w, h, ENG_TILE_DEFAULT);
    gb->pos = calloc(3 * n, sizeof *gb->pos);
    gb->normal = calloc(3 * n, sizeof *gb->normal);
    gb->albedo = calloc(3 * n, sizeof *gb->albedo);
    gb->id = malloc(n * sizeof *gb->id);
    gb->depth = malloc(n * sizeof *gb->depth);
    if (!gb->pos || !gb->normal || !gb->albedo || !gb->id || !gb->depth) {
        eng_gbuffer_destroy(gb);
        return eng_fail(err, ENG_ERR_ALLOC, "out of memory for a %d x %d G-buffer", w, h);
    }
    for (size_t k = 0; k < n; k++)
        gb->id[k] = -1, gb->depth[k] = INFINITY;
    *out = gb;
    return ENG_OK;
}

void eng_gbuffer_destroy(eng_gbuffer *gb)
{
    if (!gb)
        return;
    free(gb->pos);
    free(gb->normal);
    free(gb->albedo);
    free(gb->id);
    free(gb->depth);
    free(gb);
}

static uint64_t hash_u32(uint64_t h, uint32_t v)
{
    unsigned char b[4] = { (unsigned char)v, (unsigned char)(v >> 8), (unsigned char)(v >> 16),
                           (unsigned char)(v >> 24) };
    return eng_fnv1a64(h, b, 4);
}

uint64_t eng_gbuffer_hash(const eng_gbuffer *gb)
{
    uint64_t h = ENG_FNV1A64_INIT;
    if (!gb)
        return h;
    size_t n = (size_t)gb->w * gb->h;
    h = hash_u32(h, (uint32_t)gb->w);
    h = hash_u32(h, (uint32_t)gb->h);
    h = eng_fnv1a64(h, gb->pos, 3 * n * sizeof *gb->pos);
    h = eng_fnv1a64(h, gb->normal, 3 * n * sizeof *gb->normal);
    h = eng_fnv1a64(h, gb->albedo, 3 * n * sizeof *gb->albedo);
    h = eng_fnv1a64(h, gb->id, n * sizeof *gb->id);
    h = eng_fnv1a64(h, gb->depth, n * sizeof *gb->depth);
    return h;
}

static uint8_t to_u8(double v)
{
    if (!(v > 0)) return 0;
    if (v >= 1) return 255;
    return (uint8_t)(v * 255 + 0.5);
}

static double srgb(double c)
{
    return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1 / 2.4) - 0.055;
}

eng_result eng_gbuffer_to_image(const eng_gbuffer *gb, eng_gbuffer_view view,
                                eng_image *dst, eng_error *err)
{
    if (!gb || !dst || !dst->pixels)
        return eng_fail(err, ENG_ERR_PARAM, "eng_gbuffer_to_image: NULL G-buffer or image");
    if (dst->w != gb->w || dst->h != gb->h || (dst->channels != 3 && dst->channels != 4) ||
        dst->stride < dst->w * dst->channels)
        return eng_fail(err, ENG_ERR_PARAM, "image %d x %d x %d (stride %d) does not fit G-buffer %d x %d",
                        dst->w, dst->h, dst->channels, dst->stride, gb->w, gb->h);
    if (view != ENG_VIEW_NORMAL && view != ENG_VIEW_ALBEDO && view != ENG_VIEW_ID && view != ENG_VIEW_DEPTH)
        return eng_fail(err, ENG_ERR_PARAM, "unknown G-buffer view %d", (int)view);
    double lo = INFINITY, hi = -INFINITY;
    if (view == ENG_VIEW_DEPTH)
        for (size_t k = 0; k < (size_t)gb->w * gb->h; k++)
            if (gb->id[k] >= 0 && isfinite(gb->depth[k])) {
                if (gb->depth[k] < lo) lo = gb->depth[k];
                if (gb->depth[k] > hi) hi = gb->depth[k];
            }
    for (int y = 0; y < gb->h; y++)
        for (int x = 0; x < gb->w; x++) {
            size_t k = (size_t)y * gb->w + x;
            uint8_t *p = dst->pixels + (size_t)y * dst->stride + (size_t)x * dst->channels;
            double c[3] = { 0, 0, 0 };
            if (gb->id[k] >= 0) {
                switch (view) {
                case ENG_VIEW_NORMAL:
                    for (int i = 0; i < 3; i++) c[i] = gb->normal[3 * k + i] * 0.5 + 0.5;
                    break;
                case ENG_VIEW_ALBEDO:
                    for (int i = 0; i < 3; i++) c[i] = srgb(gb->albedo[3 * k + i]);
                    break;
                case ENG_VIEW_ID: {
                    /* A fixed, well-spread colour per id. */
                    uint64_t hh = hash_u32(ENG_FNV1A64_INIT, (uint32_t)gb->id[k]);
                    for (int i = 0; i < 3; i++) c[i] = (ID_LEVEL_MIN + ((hh >> (8 * i)) & ID_LEVEL_MASK)) / 255.0;
                    break;
                }
                case ENG_VIEW_DEPTH: {
                    double t = hi > lo ? (gb->depth[k] - lo) / (hi - lo) : 0;
                    c[0] = c[1] = c[2] = 1 - (1 - DEPTH_FAR_GREY) * t;
                    break;
                }
                }
            }
            for (int i = 0; i < 3; i++)
                p[i] = to_u8(c[i]);
            if (dst->channels == 4)
                p[3] = gb->id[k] >= 0 ? 255 : 0;
        }
    return ENG_OK;
}
