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

/* A copy of a frame's raw irradiance and radiance, to tell whether the next
 * render changed them. */
typedef struct snap { size_t ni, nr; float *irr, *rgb; } snap;

static snap take(const eng_frame *f)
{
    snap s = {(size_t)f->w * f->h * f->nl, (size_t)f->w * f->h * 3, NULL, NULL};
    s.irr = malloc(sizeof *s.irr * s.ni), s.rgb = malloc(sizeof *s.rgb * s.nr);
    memcpy(s.irr, f->irr, sizeof *s.irr * s.ni);
    memcpy(s.rgb, f->rgb, sizeof *s.rgb * s.nr);
    return s;
}

/* Pixels whose raw irradiance (or radiance) differs from the snapshot's. */
static long changed(const snap *s, const eng_frame *f, int radiance)
{
    long n = 0;
    if (radiance) {
        for (size_t k = 0; k < s->nr; k++) n += s->rgb[k] != f->rgb[k];
    } else {
        for (size_t k = 0; k < s->ni && k < (size_t)f->w * f->h * f->nl; k++) n += s->irr[k] != f->irr[k];
    }
    return n;
}

static void snap_free(snap *s) { free(s->irr), free(s->rgb); }

/* Enough signal: the box's lit spot is some 430 pixels at 1024x1024 (108 at 512). */
#define BOX_RES 1024
#define MIN_LIT 300

/* A still scene rendered twice plans once; the second frame is the first. */
static void still(const char *name, const eng_scene_overrides *o, int w)
{
    /* the box with its inset (341^2 at 1024^2): its frame is kept too */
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
                          lit_pixels(f) >= MIN_LIT && equals_fresh(&s, f), what);
    eng_frame_destroy(f);
}

int main(void)
{
    still("young", NULL, 96);
    eng_scene_overrides white;
    eng_scene_overrides_init(&white);
    white.white = 1;
    still("young", &white, 64);
    still("box", NULL, BOX_RES);
    still("lens", NULL, 64);
    still("fabric", NULL, 64);

    /* The wavy mesh animated: each frame, rendered after the ones before it,
     * equals the same time rendered afresh, and the snapped receiver box
     * holds the plan over three seconds of motion: the README's "the wavy
     * mesh plans once in 90 frames". */
    {
        eng_scene s = scene("wavy", NULL, 128, 128);
        eng_frame *f = frame_for(&s);
        int frames = 90, planned = 0, mismatched = 0, compared = 0;
        long moved = 0;
        snap before = {0};
        for (int k = 0; k < frames; k++) {
            s.time = k / 30.0;
            render(&s, f);
            planned += f->gathers_planned;
            if (k == 1) moved = changed(&before, f, 0);
            if (k == 0) before = take(f);
            if (k % 22 == 3) {
                compared++;
                mismatched += !equals_fresh(&s, f);
            }
        }
        char what[160];
        snprintf(what, sizeof what, "%ld pixels changed from frame 0 to 1 (%ld lit)", moved, lit_pixels(f));
        check_true("wavy animated: the mesh moves, the frame changes", moved >= MIN_LIT, what);
        snprintf(what, sizeof what, "%d of %d frames equal a fresh render", compared - mismatched, compared);
        check_true("wavy animated: kept plans change no byte", mismatched == 0 && compared == 4, what);
        check_near("wavy animated: gathers planned in 90 frames (README: once)", planned, 1, 0);
        snap_free(&before);
        eng_frame_destroy(f);
    }

    /* What the gathers read changes: they are planned again and the frame is
     * the fresh one - after it is shown to have changed at all. A diffuse
     * light does not enter the gathers. */
    {
        eng_scene s = scene("young", NULL, 64, 64);
        eng_frame *f = frame_for(&s);
        render(&s, f);
        snap b = take(f);
        s.spectrum.lambda[0] = 600e-9;
        render(&s, f);
        char what[160];
        long ch = changed(&b, f, 0);
        snprintf(what, sizeof what, "%ld of %ld pixels' irradiance changed", ch, lit_pixels(f));
        check_true("young: a new wavelength changes the frame", ch >= MIN_LIT, what);
        snprintf(what, sizeof what, "kept %d planned %d; same as fresh %d", f->gathers_reused, f->gathers_planned,
                 equals_fresh(&s, f));
        check_true("young: a new wavelength is planned afresh", f->gathers_reused == 0 && f->gathers_planned == 1 &&
                                                                     equals_fresh(&s, f),
                   what);
        snap_free(&b);
        eng_frame_destroy(f);

        eng_scene bx = scene("box", NULL, BOX_RES, BOX_RES);
        f = frame_for(&bx);
        render(&bx, f);
        long lit0 = lit_pixels(f);
        snprintf(what, sizeof what, "%ld >= %d", lit0, MIN_LIT);
        check_true("box: the lit spot has enough pixels", lit0 >= MIN_LIT, what);

        b = take(f);
        bx.lights[0].pos[0] += 0.002;
        render(&bx, f);
        long rad = changed(&b, f, 1), irr = changed(&b, f, 0);
        snprintf(what, sizeof what, "radiance changed in %ld channels, irradiance in %ld pixels", rad, irr);
        check_true("box: a moved room light changes the radiance, not the irradiance", rad > 1000 && irr == 0, what);
        snprintf(what, sizeof what, "kept %d planned %d; same as fresh %d", f->gathers_reused, f->gathers_planned,
                 equals_fresh(&bx, f));
        check_true("box: a moved room light keeps the gather", f->gathers_reused == 1 && equals_fresh(&bx, f), what);
        snap_free(&b);

        b = take(f);
        bx.occluder.x.width *= 1.1;
        render(&bx, f);
        irr = changed(&b, f, 0);
        snprintf(what, sizeof what, "%ld pixels' irradiance changed, %ld lit", irr, lit_pixels(f));
        check_true("box: a wider aperture changes the spot", irr >= MIN_LIT, what);
        snprintf(what, sizeof what, "kept %d planned %d; same as fresh %d", f->gathers_reused, f->gathers_planned,
                 equals_fresh(&bx, f));
        check_true("box: a wider aperture is planned afresh", f->gathers_planned == 1 && equals_fresh(&bx, f), what);
        snap_free(&b);

        /* the second box moves up by 4 mm: the spot on its top moves with
         * it, and the shadow map must follow */
        b = take(f);
        bx.meshes[1].box.centre[1] += 0.004;
        render(&bx, f);
        irr = changed(&b, f, 0);
        snprintf(what, sizeof what, "%ld pixels' irradiance changed, %ld lit", irr, lit_pixels(f));
        check_true("box: a moved caster changes the spot", irr >= MIN_LIT, what);
        snprintf(what, sizeof what, "kept %d planned %d; same as fresh %d", f->gathers_reused, f->gathers_planned,
                 equals_fresh(&bx, f));
        check_true("box: a moved caster re-renders the shadow", equals_fresh(&bx, f), what);
        snap_free(&b);
        eng_frame_destroy(f);
    }
    return check_summary("test_cache");
}
