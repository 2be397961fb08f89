/* alf_effect.h - the engine plugin: wave-optics irradiance for a G-buffer
 * that someone else's rasteriser (GPU or CPU) produced. Needs only alf.h.
 *
 * Manual
 * ------
 * What: an alf_effect is one occluder (aperture, slits, grating, lens) lit by
 * one source, at a set of wavelengths. Hand it a G-buffer - world positions
 * and, optionally, normals of the visible pixels - and it returns irradiance
 * per pixel and wavelength, or linear sRGB per pixel. Underneath it is one
 * alf_gather per wavelength (alf.h), planned for the receivers you show it.
 *
 * Usage, once per frame or whenever a receiver moves:
 *
 *     alf_effect_desc d = {0};
 *     d.occ = occluder;  d.src = source;              // world space, metres
 *     d.nwavelengths = 8; d.lo_nm = 400; d.hi_nm = 700;  // or d.spectrum
 *     // d.method 0: the planner's choice (ALF_METHOD_AUTO)
 *     alf_effect *e;  alf_error err;
 *     if (alf_effect_create(&d, &e, &err)) fail(err.msg);
 *     alf_effect_plan(e, gbuf_pos, npix, &err);        // one thread, once
 *     // any number of threads, each on its own slice [i0, i1):
 *     alf_effect_shade_rgb(e, gbuf_pos + 3 * i0, gbuf_nrm + 3 * i0, i1 - i0,
 *                          rgb + 3 * i0, &err);
 *     alf_effect_destroy(e);
 *
 * Planning: the sampling planner sizes each gather from the receivers' box,
 * so the effect models no more than the scene needs. Two ways to give it:
 *  - alf_effect_plan(e, positions, count): the box of the given points that
 *    lie inside the occluder's beam (below), padded and snapped outward by
 *    alf_box_settle (alf.h). Call it with the G-buffer you are about to
 *    shade, every frame if you like: receivers that move a little give the
 *    same box, and a plan for the box it already has keeps its gathers
 *    (info.kept), which is what a new plan would make. Points that are
 *    non-finite or outside the beam do not widen the box.
 *  - a world-space box, in desc.receivers (with desc.has_receivers = 1, planned
 *    at create) or with alf_effect_plan_box(): its eight corners are taken to
 *    the occluder frame and the box clipped to the beam. Every corner must be
 *    behind the occluder; a box that reaches the occluder plane cannot be
 *    planned (the sample count grows as 1/Z) - plan from points instead.
 * Shading an effect that was never planned is an error, not an implicit plan:
 * a plan on first use would race between threads shading at once. If no
 * receiver lies inside the beam the plan is "dark" and every point shades to
 * 0 until the next plan. Points outside the planned box but inside the beam
 * are evaluated too; the planner's tolerance is promised only inside the box.
 * A new plan is built aside and swapped in on success: on failure the
 * previous plan stays - also when desc.progress's hook cancels it
 * (ALF_ERR_CANCELLED), which it does within about 0.05 s of work. Cost: a plan makes one gather per wavelength. The
 * separable and brute gathers only lay out samples (microseconds); the
 * table method fills its tables then, nodes times samples per wavelength:
 * milliseconds for a flat screen, but a deep box (a wavy or tilted receiver
 * spanning a range of Z) can take seconds, paid again only when the
 * settled box changes.
 *
 * The beam ("beam culling"): the geometric shadow of the occluder's openings
 * along the source's rays, widened on each side at distance Z by the larger
 * of Z desc.beam_lobes (0: 10) lambda_max / a, a the narrowest opening of
 * that axis (10 lambda / a reaches the tenth side lobe, where sinc^2 is below
 * 1e-3 of the peak), plus, for a lens, the angle its aperture's edge is bent
 *  through (a / 2f); and 7 sqrt(lambda_max Z), where a straight edge's
 * near-zone fringes fall below 1e-3 of the peak (alf_beam). An axis
 * without an opening (ALF_TX_OPEN, ideal pinholes) is not culled. A point
 * outside the beam gets exactly 0 at every wavelength and costs no gather.
 * desc.shade_all = 1 switches culling off: every point behind the occluder is
 * gathered (a screen whose dark fringes far out are wanted in a log view).
 * Points on or in front of the occluder plane (Z <= 0) always get 0.
 *
 * Output: alf_effect_shade writes count * nwavelengths floats, pixel-major:
 * irradiance[i * nwavelengths + l]. alf_effect_shade_rgb writes 3 floats per
 * pixel: linear sRGB through the spectrum's weights (alf_spectrum_resolve),
 * so I = 1 at every wavelength gives (1, 1, 1). Irradiance is relative to the
 * illumination's at the occluder (alf.h): 1 for a plane wave and no occluder.
 * With normal == NULL it is the gather's value, the irradiance on a plane
 * facing the occluder. With normals (need not be unit length) both functions
 * multiply by cos = n . d / (|n| |d|), d from the point to the occluder's
 * origin (the way the light arrives); cos <= 0 (the light reaches the back
 * face) or a zero or non-finite normal gives 0, unless desc.two_sided, which
 * uses |cos| (a screen lit from behind).
 *
 * Non-finite positions (NaN or infinite, as some engines store for sky
 * pixels) are not an error: they shade to 0, and plan ignores them.
 * count 0 is allowed everywhere: nothing is read or written, and the pointers
 * may then be NULL. A plan from 0 points is dark.
 *
 * Threading: create, plan, plan_box and destroy change the effect; call them
 * from one thread while no shade is running. shade and shade_rgb read the
 * effect only (it is const) and write only their own output: call them from
 * any number of threads at once, each on its own slice of pixels. The effect
 * starts no threads while shading (planning may use OpenMP to fill tables).
 * A pixel's value depends only on its own inputs: any split into slices
 * gives the same bytes as one call over the whole buffer.
 *
 * Ownership: alf_effect_create returns an object the caller owns and frees
 * with alf_effect_destroy (NULL is accepted). The desc and every array
 * passed in are borrowed for the duration of the call only, except
 * desc.progress, which the effect reports through until the next update. Pointers
 * returned by the accessors are borrowed from the effect: valid until the
 * next plan or destroy.
 *
 * Errors: every function that can fail returns alf_result (ALF_OK = 0) and,
 * when err is not NULL, fills err->msg with a sentence naming the bad
 * parameter and its value. A rejected shade writes nothing.
 *
 * Units: SI metres and radians, world space; wavelengths in nanometres only
 * in lo_nm and hi_nm (alf_spectrum holds metres).
 *
 * Installed: `make install PREFIX=/usr/local` puts this header and alf.h in
 * PREFIX/include/alf/, libalf.a in PREFIX/lib and alf.pc in
 * PREFIX/lib/pkgconfig. Include it as <alf/alf_effect.h>; build with
 *     cc app.c $(pkg-config --cflags --libs alf)
 */
#ifndef ALF_EFFECT_H
#define ALF_EFFECT_H

#include "alf.h"
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct alf_effect alf_effect;

/* Zero means default where a default exists. */
typedef struct alf_effect_desc {
    alf_occluder occ;        /* world pose and transmittance factors (alf.h) */
    alf_source src;          /* world space */

    /* Wavelengths: spectrum as given when spectrum.n > 0; otherwise
     * nwavelengths (1..ALF_MAX_WAVELENGTHS) over [lo_nm, hi_nm] as
     * alf_spectrum_make makes them (n = 1: lo_nm alone, grey weights). */
    alf_spectrum spectrum;
    int nwavelengths;
    double lo_nm, hi_nm;

    alf_method method;       /* 0 (ALF_METHOD_AUTO): the planner's choice, a table where it pays,
                                else direct sums; BRUTE is the O(M^2) reference */
    int samples;             /* per axis, forced; 0: the planner's choice */
    double tol;              /* planner's target error relative to peak; 0: 1e-4 */

    int has_receivers;       /* 1: plan now from `receivers`; 0: wait for alf_effect_plan */
    alf_box receivers;       /* WORLD space here (alf_box's lo/hi), unlike alf_gather_desc */

    double beam_lobes;       /* beam widening in lambda_max / narrowest opening; 0: 10 */
    int shade_all;           /* 1: no beam culling */
    int two_sided;           /* 1: |cos| when normals are given */

    int levels;              /* progressive levels of every gather (alf_gather_desc.levels); 0: none */
    int fixed_receivers;     /* 1: the receivers do not move (a screen): plan for their exact box,
                                not padded and snapped, and the angles from its corners */
    int keep_inside;         /* 1: a plan from points keeps the gathers it has while every lit point
                                lies inside their box (an accumulator, whose history is worth more
                                than a tighter plan); 0: the plan is what a fresh effect would make */
    const alf_progress *progress; /* optional (alf.h): reports and cancels every plan - the one create
                                or update makes, and alf_effect_plan*, _plan_box and
                                _choose_wavelengths - until the next update; borrowed, it must
                                outlive them. Not part of the configuration: an update that changes
                                only this keeps the plan */
    double max_bytes;        /* memory cap of the effect and its gathers, every wavelength's together, in
                                bytes (alf.h, Memory); 0: alf_memory_default(), half the machine's
                                physical memory; INFINITY: none. A plan over it fails with ALF_ERR_ALLOC
                                and the plan before stays. The colour test
                                (alf_effect_choose_wavelengths) caps each of its gathers by it */
} alf_effect_desc;

/* The beam, in the occluder frame: per axis the pattern's extent
 * [xlo, xhi] at the occluder, the central ray's slope th0 and zs the point
 * source's distance (0: a plane wave); at distance Z it is widened each side
 * by alf_beam_widening, max(Z spread, edge sqrt(Z)): the far zone's side
 * lobes to the beam_lobes-th (spread = beam_lobes lambda_max / narrowest
 * opening, plus a lens's bending), or the near zone's edge waves to where
 * they fall below 1e-3 of the peak (edge = 7 sqrt(lambda_max)).
 * alf_beam_contains says whether an occluder-frame point is inside; an axis
 * with cull[k] = 0 is not culled, and no point outside the gathers' domain
 * (alf.h: Z below ALF_LENGTH_MIN, a coordinate past ALF_LENGTH_MAX) is. */
typedef struct alf_beam {
    int cull[2];
    double xlo[2], xhi[2], span[2], spread[2], th0[2], zs, edge;
} alf_beam;
double alf_beam_widening(const alf_beam *b, int axis, double Z);
int alf_beam_contains(const alf_beam *b, const double local[3]);

/* What the effect holds now. */
typedef struct alf_effect_info {
    int nwavelengths;
    int planned;             /* a plan exists (possibly dark) */
    int dark;                /* planned, but no receiver in the beam: all 0 */
    size_t plan_points;      /* points given to the last alf_effect_plan (0 after a box plan) */
    size_t plan_lit;         /* of those, finite, behind the occluder and in the beam */
    int kept;                /* the last plan kept every gather it had (nothing re-planned) */
    int gathers_kept, gathers_planned; /* of the last plan's gathers, kept and made afresh */
    alf_box box;             /* the box the gathers were planned for, OCCLUDER frame */
    double theta_max[2];     /* and the planner's hints (alf_gather_desc): a gather made with these,  */
    long receiver_count;     /* the box and the effect's desc at one wavelength is the plan's gather */
    alf_plan plan;           /* the planner's choice at the first wavelength (plan.bytes: its gather's) */
    double bytes;            /* the effect's memory: its structs and every wavelength's gather (each its
                                alf_plan.bytes), what desc.max_bytes was checked against */
    double max_bytes;        /* that cap (desc.max_bytes, 0 resolved) */
} alf_effect_info;

alf_result alf_effect_create(const alf_effect_desc *desc, alf_effect **out, alf_error *err);
void alf_effect_destroy(alf_effect *e);
/* Gives the effect a new desc. A desc equal to the one it has (byte for
 * byte) changes nothing, not even the plan; another one is checked as
 * create checks it and needs a new plan (planned at once from
 * desc.receivers if has_receivers), which keeps every gather whose own
 * inputs did not change. On failure the effect is as it was. Not concurrent
 * with shading. */
alf_result alf_effect_update(alf_effect *e, const alf_effect_desc *d, alf_error *err);

/* Plan from receivers: 3 doubles (world x, y, z) per point. Not concurrent
 * with shading. */
alf_result alf_effect_plan(alf_effect *e, const double *positions, size_t count, alf_error *err);
/* The same, with receivers (NULL: all) marking which points may receive
 * light at all (a shadow map's verdict, a surface id), and lit (NULL: not
 * wanted) getting 1 for each point that is a receiver inside the beam, 0
 * otherwise: the points the plan was made for. The plan's hints are
 * computed here: the angles the lit points need (theta_max) and how many
 * evaluations the plan will serve (receiver_count, lit points times 16, or
 * 256 with progressive levels). Runs an OpenMP loop over the points. */
alf_result alf_effect_plan_masked(alf_effect *e, const double *positions, const unsigned char *receivers,
                                  size_t count, unsigned char *lit, alf_error *err);
/* Plan from a world-space box (lo <= hi, finite, all of it behind the occluder). */
alf_result alf_effect_plan_box(alf_effect *e, const alf_box *world, alf_error *err);

/* pos: 3 doubles per pixel (world); normal: 3 floats per pixel or NULL;
 * irradiance: count * nwavelengths floats, pixel then wavelength. */
alf_result alf_effect_shade(const alf_effect *e, const double *pos, const float *normal, size_t count,
                            float *irradiance, alf_error *err);
/* rgb: 3 floats per pixel, linear sRGB. */
alf_result alf_effect_shade_rgb(const alf_effect *e, const double *pos, const float *normal, size_t count,
                                float *rgb, alf_error *err);

void alf_effect_get_info(const alf_effect *e, alf_effect_info *dest);
int alf_effect_get_nwavelengths(const alf_effect *e);
/* The wavelengths and their sRGB weights. */
const alf_spectrum *alf_effect_get_spectrum(const alf_effect *e);
/* The gather of wavelength l, for direct use (alf_gather_axis and so on);
 * NULL when unplanned, dark, or l is out of range. Borrowed. */
const alf_gather *alf_effect_get_gather(const alf_effect *e, int l);

/* The colour test of alf_spectrum_choose (alf.h) over the receivers of the
 * last plan (its box and angles): how many wavelengths white light over
 * [lo_nm, hi_nm] needs there. The effect must be planned and not dark. */
alf_result alf_effect_choose_wavelengths(const alf_effect *e, double lo_nm, double hi_nm, double max_delta_e,
                                         alf_spectrum_choice *out, alf_error *err);

/* For a renderer that shades pixels itself (the engine): the beam test and
 * the occluder frame of alf_effect_shade, and the beam's numbers. Read-only,
 * thread-safe. A NULL effect is outside every beam. */
int alf_effect_in_beam(const alf_effect *e, const double world[3]);
void alf_effect_to_local(const alf_effect *e, const double world[3], double local[3]);
void alf_effect_get_beam(const alf_effect *e, alf_beam *dest);

/* Footprint filtering: the box mean of I over a pixel's footprint, half
 * widths half[2] along X and Y around the occluder-frame point loc, at
 * wavelength l. I is Ix Iy, so the mean over an axis-aligned box is the
 * product of the axes' means, each by the midpoint rule with 4 points per
 * finest fringe (alf_fringe_frequency of the beam's extent), at most 64
 * per axis where the axis is tabulated and 4 where each point is a whole
 * gather. Returns `point` (the caller's point sample) where the pixel
 * resolves the fringes; n gets the points used per axis and fringe_px the
 * finest fringe period in footprints. footprint_needed says, from the same
 * expression, whether any averaging happens at wavelength lambda (the
 * shortest wavelength has the finest fringes: if it needs none, none does).
 * Read-only, thread-safe. */
int alf_effect_footprint_needed(const alf_effect *e, double lambda, const double loc[3], const double half[2]);
double alf_effect_footprint(const alf_effect *e, int l, const double loc[3], const double half[2], double point,
                            int n[2], double *fringe_px);
/* One axis of that filter: the mean of I's axis factor (alf_gather_axis)
 * along axis c (0: X, 1: Y) over [loc[c] - half, loc[c] + half] at loc[2],
 * by the same rule and cap, or the factor at loc[c] itself where one point
 * suffices (*n <= 1); *n gets the points, fringe_px the finest fringe
 * period in footprints along that axis (INFINITY for half 0). So that a
 * caller can keep it for a line of pixels sharing X (or Y), Z and half:
 * alf_effect_footprint is Ix's mean times Iy's, each this function's, where
 * either axis takes more than one point, and `point` otherwise. No gather
 * at l, or c not 0 or 1: 0, with *n 0. Read-only, thread-safe. */
double alf_effect_footprint_axis(const alf_effect *e, int l, int c, const double loc[3], double half, int *n,
                                 double *fringe_px);
/* How far the pattern moved between two occluder-frame points p and q, in
 * units of the local fringe spacing lambda Z / span per axis (the worst
 * axis): an accumulator reuses history where this is small. */
double alf_effect_pattern_shift(const alf_effect *e, double lambda, const double p[3], const double q[3]);

#ifdef __cplusplus
}
#endif
#endif
