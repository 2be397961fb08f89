/* test_onepath.c - the engine shades ALF through the plugin: a scene
 * rendered by eng_frame_render and the same G-buffer shaded the way an
 * embedding engine does (demos/embed.c: alf_effect_plan, then
 * alf_effect_shade from the public plugin header only) give the same
 * irradiance, pixel for pixel, and the plugin's lit mask is the frame's. */
#include "alf_effect.h"
#include "check.h"
#include "eng_scene.h"
#include "frames.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* What an embedding engine hands the plugin for this scene: its occluder,
 * source and wavelengths, and, for a screen that does not move, no culling
 * and no room for motion. */
static alf_effect_desc embed_desc(const eng_scene *s)
{
    alf_effect_desc d;
    memset(&d, 0, sizeof d);
    d.occ = s->occluder;
    d.src = s->source;
    d.spectrum = s->spectrum;
    d.method = s->render.method;
    d.samples = s->render.samples;
    d.tol = s->render.tol;
    d.shade_all = s->planar_screen;
    d.fixed_receivers = s->planar_screen;
    return d;
}

/* Renders s (size w) both ways; returns the pixels that differ, and
 * counts the lit ones and the largest irradiance seen. */
static long compare(const char *name, int w, long *lit, double *peak)
{
    eng_scene s;
    eng_error e;
    if (eng_scene_builtin(name, NULL, &s, &e)) {
        printf("%s: %s\n", name, e.msg);
        exit(1);
    }
    s.render.w = s.render.h = w;
    eng_frame *f = frame_for(&s);
    if (eng_frame_render(&s, f, &e)) {
        printf("render %s: %s\n", name, e.msg);
        exit(1);
    }
    eng_renderer *r;
    const eng_gbuffer *gb;
    if (eng_renderer_create(&r, &e) || eng_renderer_gbuffer(r, &s, &gb, &e)) {
        printf("gbuffer %s: %s\n", name, e.msg);
        exit(1);
    }
    size_t np = (size_t)w * w;
    int nl = s.spectrum.n;
    double *pos = malloc(sizeof *pos * 3 * np);
    float *irr = malloc(sizeof *irr * np * (size_t)nl);
    size_t n = 0;
    long *at = malloc(sizeof *at * np);
    for (size_t k = 0; k < np; k++)
        if (gb->id[k] >= 0) memcpy(pos + 3 * n, gb->pos + 3 * k, sizeof *pos * 3), at[n++] = (long)k;
    alf_effect_desc d = embed_desc(&s);
    alf_effect *fx;
    alf_error ae;
    if (alf_effect_create(&d, &fx, &ae) || alf_effect_plan(fx, pos, n, &ae) ||
        alf_effect_shade(fx, pos, NULL, n, irr, &ae)) {
        printf("plugin %s: %s\n", name, ae.msg);
        exit(1);
    }
    long differ = 0;
    *lit = 0, *peak = 0;
    for (size_t i = 0; i < n; i++)
        for (int l = 0; l < nl; l++) {
            float a = f->irr[(size_t)at[i] * nl + l], b = irr[i * nl + l];
            differ += a != b;
            *lit += b > 0;
            if (b > *peak) *peak = b;
        }
    alf_effect_info info;
    alf_effect_get_info(fx, &info);
    char what[160];
    snprintf(what, sizeof what, "frame lit %ld, plugin lit %zu", f->lit, info.plan_lit);
    char label[96];
    snprintf(label, sizeof label, "%s: the plugin lights the frame's pixels", name);
    check_true(label, (size_t)f->lit == info.plan_lit && f->lit > 0, what);
    alf_effect_destroy(fx);
    eng_renderer_destroy(r);
    eng_frame_destroy(f);
    free(pos), free(irr), free(at);
    return differ;
}

int main(void)
{
    static const char *const scenes[] = {"young", "aperture", "wavy"};
    for (int q = 0; q < 3; q++) {
        long lit;
        double peak;
        long differ = compare(scenes[q], 128, &lit, &peak);
        char label[96], what[128];
        snprintf(label, sizeof label, "%s 128x128: engine = plugin, pixel for pixel", scenes[q]);
        snprintf(what, sizeof what, "%ld of %ld lit values differ (peak %.3g)", differ, lit, peak);
        check_true(label, differ == 0 && lit > 500 && peak > 0, what);
    }
    return check_summary("test_onepath");
}
