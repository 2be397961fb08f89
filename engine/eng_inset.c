/* eng_inset.c - the inset: a second camera on the lit spot, rendered as a
 * frame of its own at a third of the picture's size and drawn into its
 * corner. The box room's spot is a few pixels of the main view (its fringes
 * 0.07 pixel at 512^2); seen head-on from close by, the same room, hole,
 * light and wavelength show the near-zone pattern over most of the inset.
 * Only the picture changes: the raw frame (irr, rgb, PFM, EXR) is the main
 * view's. */
#include "eng_shade.h"
#include <omp.h>
#include <stdio.h>
#include <string.h>

#define INSET_BORDER 2      /* pixels of white around it */
#define INSET_MIN 8         /* pixels a side below which no inset is drawn */

/* The spot box's eight corners in world space. */
static eng_result spot_corners(const eng_scene *s, const alf_box *b, double pts[8][3], eng_error *err)
{
    double u[3], v[3], n[3];
    alf_error ae;
    if (alf_occluder_frame(&s->occluder, u, v, n, &ae)) return eng_fail_alf(err, &ae, "%s", s->name);
    for (int q = 0; q < 8; q++) {
        double X = q & 1 ? b->hi[0] : b->lo[0], Y = q & 2 ? b->hi[1] : b->lo[1], Z = q & 4 ? b->hi[2] : b->lo[2];
        for (int k = 0; k < 3; k++) pts[q][k] = s->occluder.origin[k] + X * u[k] + Y * v[k] + Z * n[k];
    }
    return ENG_OK;
}

eng_result eng_scene_spot_camera(const eng_scene *s, const alf_box *spot, const eng_camera *view, int w, int h,
                                 eng_camera *out, eng_error *err)
{
    double pts[8][3], u[3], v[3], n[3];
    eng_result r = spot_corners(s, spot, pts, err);
    if (r) return r;
    if (view) return eng_camera_frame_box(view, (const double (*)[3])pts, 8, w, h, out, err);
    /* Head-on: looking along the occluder's normal, the light's way, with
     * the scene camera's lens. Up is the occluder's v (or -v, whichever the
     * scene camera looks along, so that the inset's top is roughly the main
     * view's far side): its columns then keep X and its rows Y, the axes the
     * pattern factors along, and orbiting the main view leaves it alone. */
    alf_error ae;
    if (alf_occluder_frame(&s->occluder, u, v, n, &ae)) return eng_fail_alf(err, &ae, "%s", s->name);
    eng_camera c = s->camera;
    double fwd[3], up[3], ctr[3] = {0, 0, 0};
    eng_camera_basis(&s->camera, NULL, NULL, fwd);
    double sign = eng_dot3(fwd, v) < 0 ? -1.0 : 1.0;
    for (int k = 0; k < 3; k++) up[k] = sign * v[k];
    for (int q = 0; q < 8; q++)
        for (int k = 0; k < 3; k++) ctr[k] += pts[q][k] / 8;
    for (int k = 0; k < 3; k++) c.target[k] = ctr[k], c.eye[k] = ctr[k] - n[k], c.up[k] = up[k];
    c.aspect = 0;
    return eng_camera_frame_box(&c, (const double (*)[3])pts, 8, w, h, out, err);
}

/* The inset's progress as its main frame's stages, "inset: <stage>". */
static int inset_progress(void *user, double fraction, double eta_s, const char *stage)
{
    eng_frame *f = user;
    char st[96];
    snprintf(st, sizeof st, "inset: %s", stage);
    return f->progress.fn(f->progress.user, fraction, eta_s, st);
}

/* The inset's frame for scene si, rendered unless the last one was of the
 * same scene (then its bytes are what a render would give). */
static eng_result inset_render(const eng_scene *si, eng_frame *f, eng_error *err)
{
    eng_renderer *r = f->renderer;
    eng_frame *in = f->inset;
    if (in && r->inset_have && in->w == si->render.w && in->h == si->render.h && in->nl == si->spectrum.n &&
        !memcmp(&r->inset_key, si, sizeof *si))
        return ENG_OK;
    eng_result e;
    if (in && (in->w != si->render.w || in->h != si->render.h || in->nl != si->spectrum.n)) {
        eng_frame_destroy(in);
        f->inset = in = NULL;
    }
    if (!in && (e = eng_frame_create(si->render.w, si->render.h, si->spectrum.n, &f->inset, err))) return e;
    r->inset_have = 0;
    eng_frame_set_progress(f->inset, f->progress.fn ? inset_progress : NULL, f);
    if ((e = eng_frame_render(si, f->inset, err))) return e;
    r->inset_key = *si;
    r->inset_have = 1;
    return ENG_OK;
}

/* Draws the inset, bordered, into the corner of f->png diagonally across
 * from the spot, so that the main view's spot stays in sight. */
static void inset_draw(const eng_scene *s, eng_frame *f)
{
    const eng_image *src = f->inset->png;
    eng_image *dst = f->png;
    double c[3], px[2] = {0, 0};
    eng_scene_spot_centre(s, &f->spot, c);
    eng_camera_project(&s->camera, f->w, f->h, c, px, NULL);
    int right = px[0] < 0.5 * f->w, bottom = px[1] < 0.5 * f->h, B = INSET_BORDER;
    int x0 = right ? f->w - src->w - B : B, y0 = bottom ? f->h - src->h - B : B;
    for (int y = y0 - B; y < y0 + src->h + B; y++)
        memset(dst->pixels + (size_t)y * dst->stride + 3 * (size_t)(x0 - B), 255, 3 * (size_t)(src->w + 2 * B));
    for (int y = 0; y < src->h; y++)
        memcpy(dst->pixels + (size_t)(y0 + y) * dst->stride + 3 * (size_t)x0, src->pixels + (size_t)y * src->stride,
               3 * (size_t)src->w);
    f->inset_rect = (eng_rect){x0, y0, x0 + src->w, y0 + src->h};
    f->inset_shown = 1;
}

void eng_scene_spot_centre(const eng_scene *s, const alf_box *spot, double c[3])
{
    double pts[8][3];
    memset(c, 0, 3 * sizeof *c);
    if (spot_corners(s, spot, pts, NULL)) return;
    for (int q = 0; q < 8; q++)
        for (int k = 0; k < 3; k++) c[k] += pts[q][k] / 8;
}

eng_result eng_frame_inset(const eng_scene *s, eng_frame *f, eng_error *err)
{
    f->inset_shown = 0;
    int iw = f->w / ENG_INSET_FRACTION, ih = f->h / ENG_INSET_FRACTION;
    if (!s->render.inset || !f->has_spot || iw < INSET_MIN || ih < INSET_MIN) return ENG_OK;
    double t0 = omp_get_wtime();
    eng_scene si = *s;
    eng_error ce;
    size_t l = strlen(f->summary);
    if (eng_scene_spot_camera(s, &f->spot, NULL, iw, ih, &si.camera, &ce)) {
        /* a spot no camera frames (a scene file's odd lens): the picture
         * goes without, and says why */
        snprintf(f->summary + l, sizeof f->summary - l, "; no inset: %s", ce.msg);
        return ENG_OK;
    }
    eng_result e;
    si.planar_screen = 0; /* its pixels no longer map to a screen's X, Y */
    si.render.w = iw, si.render.h = ih;
    si.render.exposure = 0; /* its own peak to white: the fringes, not the room */
    si.render.inset = 0;
    /* one cap over both views' optics: the inset's gathers get what the
     * main view's leave (its buffers are in eng_scene_bytes already) */
    alf_effect_info mi;
    alf_effect_get_info(f->renderer->surface.fx, &mi);
    double cap = s->render.max_bytes > 0 ? s->render.max_bytes : alf_memory_default();
    si.render.max_bytes = fmax(cap - mi.bytes, 1.0); /* 0 would be the default: 1 byte refuses any plan */
    if ((e = inset_render(&si, f, err))) return e;
    f->inset_camera = si.camera;
    inset_draw(s, f);
    double ext = fmax(f->spot.hi[0] - f->spot.lo[0], f->spot.hi[1] - f->spot.lo[1]);
    snprintf(f->summary + l, sizeof f->summary - l, "; inset %dx%d of the lit spot, %.3g mm across, %.1f ms", iw, ih,
             ext * 1e3, 1e3 * (omp_get_wtime() - t0));
    return ENG_OK;
}
