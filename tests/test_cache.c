/* test_cache.c - a frame keeps its gathers and shadow map between renders.
 * Reuse must never change a byte: every frame rendered through a kept cache
 * is compared with the same scene rendered into a fresh frame. */
#include "check.h"
#include "eng_scene.h"
#include "frames.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void render(const eng_scene *s, eng_frame *f)
{
    eng_error e;
    if (eng_frame_render(s, f, &e)) {
        printf("render %s: %s\n", s->name, e.msg);
        exit(1);
    }
}

/* Both the raw irradiance and the picture, byte for byte. */
static int same(const eng_frame *a, const eng_frame *b)
{
    size_t n = (size_t)a->w * a->h;
    return !memcmp(a->irr, b->irr, sizeof *a->irr * n * (size_t)a->nl) &&
           !memcmp(a->rgb, b->rgb, sizeof *a->rgb * n * 3) &&
           !memcmp(a->png->pixels, b->png->pixels, (size_t)a->png->stride * a->h);
}

/* s rendered into a fresh frame equals f. */
static int equals_fresh(const eng_scene *s, const eng_frame *f)
{
    eng_frame *g = frame_for(s);
    render(s, g);
    int ok = same(f, g) && g->gathers_reused == 0;
    eng_frame_destroy(g);
    return ok;
}

static long lit_pixels(const eng_frame *f)
{
    long n = 0;
    for (size_t k = 0; k < (size_t)f->w * f->h; k++) n += f->irr[k * f->nl] != 0.0f;
    return n;
}

/* A still scene rendered twice plans once; the second frame is the first. */
static void still(const char *name, const eng_scene_overrides *o, int w)
{
    eng_scene s = scene(name, o, w, w);
    eng_frame *f = frame_for(&s);
    render(&s, f);
    int planned = f->gathers_planned;
    render(&s, f);
    char what[160], label[64];
    snprintf(what, sizeof what, "first render planned %d, second kept %d planned %d; %ld lit pixels; same bytes as fresh %d",
             planned, f->gathers_reused, f->gathers_planned, lit_pixels(f), equals_fresh(&s, f));
    snprintf(label, sizeof label, "%s %dx%d x %d: second render reuses", name, w, w, s.spectrum.n);
    check_true(label, planned == s.spectrum.n && f->gathers_reused == s.spectrum.n && f->gathers_planned == 0 &&
                          lit_pixels(f) > 0 && equals_fresh(&s, f), what);
    eng_frame_destroy(f);
}

int main(void)
{
    still("young", NULL, 96);
    eng_scene_overrides white;
    eng_scene_overrides_init(&white);
    white.white = 1;
    still("young", &white, 64);
    still("box", NULL, 192);
    still("lens", NULL, 64);
    still("fabric", NULL, 64);

    /* The wavy mesh animated: each frame, rendered after the ones before it,
     * equals the same time rendered afresh, and the snapped receiver box
     * holds the plan over a second of motion. */
    {
        eng_scene s = scene("wavy", NULL, 128, 128);
        eng_frame *f = frame_for(&s);
        int frames = 30, planned = 0, mismatched = 0, compared = 0;
        for (int k = 0; k < frames; k++) {
            s.time = k / 30.0;
            render(&s, f);
            planned += f->gathers_planned;
            if (k % 7 == 3) {
                compared++;
                mismatched += !equals_fresh(&s, f);
            }
        }
        char what[160];
        snprintf(what, sizeof what, "%d of %d frames equal a fresh render", compared - mismatched, compared);
        check_true("wavy animated: kept plans change no byte", mismatched == 0 && compared == 4, what);
        snprintf(what, sizeof what, "%d gathers planned in %d frames", planned, frames);
        check_le("wavy animated: plans made over 1 s of motion", planned, 2);
        check_true("wavy animated: the first frame plans", planned >= 1, what);
        eng_frame_destroy(f);
    }

    /* What the gathers read changes: they are planned again and the frame is
     * the fresh one. A diffuse light does not enter the gathers. */
    {
        eng_scene s = scene("young", NULL, 64, 64);
        eng_frame *f = frame_for(&s);
        render(&s, f);
        s.spectrum.lambda[0] = 600e-9;
        render(&s, f);
        char what[160];
        snprintf(what, sizeof what, "kept %d planned %d; same as fresh %d", f->gathers_reused, f->gathers_planned,
                 equals_fresh(&s, f));
        check_true("young: a new wavelength is planned afresh", f->gathers_reused == 0 && f->gathers_planned == 1 &&
                                                                     equals_fresh(&s, f),
                   what);
        eng_frame_destroy(f);

        eng_scene b = scene("box", NULL, 96, 96);
        f = frame_for(&b);
        render(&b, f);
        b.lights[0].pos[0] += 0.002;
        render(&b, f);
        snprintf(what, sizeof what, "kept %d planned %d; same as fresh %d", f->gathers_reused, f->gathers_planned,
                 equals_fresh(&b, f));
        check_true("box: a moved room light keeps the gather", f->gathers_reused == 1 && equals_fresh(&b, f), what);
        b.occluder.x.width *= 1.1;
        render(&b, f);
        snprintf(what, sizeof what, "kept %d planned %d; same as fresh %d", f->gathers_reused, f->gathers_planned,
                 equals_fresh(&b, f));
        check_true("box: a wider aperture is planned afresh", f->gathers_planned == 1 && equals_fresh(&b, f), what);
        /* the second box moves into the beam: its shadow map must follow */
        b.meshes[1].box.centre[1] += 0.004;
        render(&b, f);
        snprintf(what, sizeof what, "kept %d planned %d; same as fresh %d", f->gathers_reused, f->gathers_planned,
                 equals_fresh(&b, f));
        check_true("box: a moved caster re-renders the shadow", equals_fresh(&b, f), what);
        eng_frame_destroy(f);
    }
    return check_summary("test_cache");
}
