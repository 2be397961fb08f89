/* eng_scene.h - scenes and frames: what is in a scene (meshes, camera,
 * lights, the diffracting occluder and its source, wavelengths, render
 * settings), the paper's six built-in scenes, scene files (JSON), and the
 * frame that shades a G-buffer with the ALF gather and resolves it to an
 * image.
 *
 * Manual
 * ------
 * A scene is plain data (eng_scene) built by eng_scene_builtin() or
 * eng_scene_load(); meshes are described, not made, so a scene can be
 * copied, overridden and re-animated freely. eng_frame_render() turns a scene
 * into images: G-buffer pass (eng.h's rasteriser), a shadow map from the
 * occluder's centre, one OpenMP pass over tiles that shades each visible
 * pixel with direct diffuse light plus the ALF irradiance per wavelength,
 * then the resolve (spectrum to linear sRGB, exposure or log tone map, sRGB
 * curve).
 *
 * Units: scene structs hold SI metres and radians like eng.h and alf.h; scene
 * files and command lines take millimetres, nanometres and degrees.
 *
 * Raw output: eng_frame.irr holds, per pixel and wavelength, the ALF
 * irradiance at the surface point as physics.md defines it (relative to the
 * illumination at the occluder, before the surface's n . d and albedo), as
 * point samples at pixel centres: for the planar-screen scenes this is what
 * compares with Fourier optics pixel by pixel.
 *
 * Errors: eng_result and eng_error from eng.h; scene file errors name the
 * file, line and key. Threading: a frame renders with OpenMP inside; scenes
 * and frames are used by one thread at a time. Output is byte-identical for
 * any OMP_NUM_THREADS.
 */
#ifndef ENG_SCENE_H
#define ENG_SCENE_H

#include "alf.h"
#include "alf_effect.h"
#include "eng.h"

#ifdef __cplusplus
extern "C" {
#endif

#define ENG_SCENE_MAX_MESHES 16
#define ENG_SCENE_MAX_LIGHTS 16

typedef enum eng_mesh_kind { ENG_MESH_PLANE = 0, ENG_MESH_BOX, ENG_MESH_ROOM, ENG_MESH_WAVY, ENG_MESH_OBJ } eng_mesh_kind;

typedef struct eng_mesh_spec {
    eng_mesh_kind kind;
    eng_plane_desc plane;   /* PLANE */
    eng_box_desc box;       /* BOX, ROOM (inward set by the kind) */
    eng_wavy_desc wavy;     /* WAVY, animated by the frame's time */
    char obj_path[256];     /* OBJ */
    double obj_scale;       /* OBJ: metres per file unit; 0: 1 */
    double obj_offset[3];   /* OBJ: translation, m */
    float albedo[3];
} eng_mesh_spec;

/* A diffuse point light (not diffracted): irradiance `power / r^2` times n.l. */
typedef struct eng_light {
    double pos[3];
    double power[3];        /* linear rgb, W/sr-like units: irradiance 1 at 1 m */
    int visible;            /* FABRIC: drawn as a bright point seen through the curtain */
} eng_light;

/* How the ALF irradiance reaches pixels. */
typedef enum eng_shading {
    ENG_SHADE_SURFACE = 0,  /* gather at each visible surface point (young, aperture, box, wavy) */
    ENG_SHADE_LENS_EDGE,    /* lens: a step edge imaged through the lens PSF (planar sensor) */
    ENG_SHADE_FABRIC        /* fabric: the curtain's far-field pattern around each visible light */
} eng_shading;

typedef enum eng_tonemap { ENG_TONE_EXPOSURE = 0, ENG_TONE_LOG } eng_tonemap;

typedef struct eng_render_settings {
    int w, h;
    alf_method method;
    int samples;            /* per axis; 0: the planner */
    double tol;             /* planner tolerance; 0: 1e-4 */
    double exposure;        /* multiplies linear rgb before the sRGB curve; 0: auto, 1/peak */
    eng_tonemap tonemap;
    double log_range;       /* ENG_TONE_LOG: decades shown below the frame's peak; 0: 4 */
    int tile;               /* 0: 64 */
    int levels;             /* progressive levels of the gather (alf_gather_desc.levels); 0: 1 */
    double max_bytes;       /* memory cap of the optics' gathers, bytes (alf_effect_desc.max_bytes, every
                               wavelength's together; the lens's and the fabric's gather sets likewise;
                               each of the colour test's gathers): a plan over it fails with
                               ENG_ERR_ALLOC and its message. 0: half the machine's memory. Not in scene
                               files: the program's (alf-render and alf-view give --max-memory less
                               eng_scene_bytes) */
    int inset;              /* 1: the picture gets an inset of the lit spot (eng_frame_inset); the box sets it */
    int per_pixel;          /* 1: every lit pixel gathers for itself, even where a head-on view shares one
                               gather per column and row (the two agree to 1e-12 of the coordinates): what
                               tests compare the lines with. Not in scene files; 0 */
} eng_render_settings;

typedef struct eng_scene {
    char name[64];
    eng_camera camera;
    int planar_screen;      /* head-on screen: pixel centres map to screen X, Y exactly */
    double screen[2];       /* planar screen's size, m */
    int nmeshes;
    eng_mesh_spec meshes[ENG_SCENE_MAX_MESHES];
    int nlights;
    eng_light lights[ENG_SCENE_MAX_LIGHTS];
    double ambient[3];      /* diffuse room light: irradiance reaching every surface */
    int has_occluder;
    alf_occluder occluder;
    alf_source source;
    double source_scale;    /* the diffracted light's irradiance at the occluder */
    alf_spectrum spectrum;
    int spectrum_auto;      /* white light whose count eng_scene_plan_wavelengths picks (spectrum holds 7 till then) */
    eng_shading shading;
    double focal;           /* LENS_EDGE: focal length, m; sensor pixel pitch below */
    double pixel_pitch;     /* LENS_EDGE, FABRIC: m per pixel on the sensor */
    double time;            /* s, animation time */
    int shadows;            /* shadow map from the occluder's centre */
    eng_render_settings render;
} eng_scene;

/* The built-in scenes' names, NULL-terminated. */
extern const char *const eng_scene_names[];

/* Named overrides of a built-in scene (NAN or 0 fields: keep the scene's).
 * Millimetres, nanometres, degrees, as on the command line. */
typedef struct eng_scene_overrides {
    double slit_width_mm, separation_mm, distance_mm, wavelength_nm, screen_mm;
    double width_mm;        /* aperture width */
    double fnumber;         /* lens */
    double pitch_mm, duty;  /* fabric */
    double light_deg[2];    /* box: the distant source's direction, polar and azimuth */
    double time;            /* wavy */
    int white;              /* 1: white light */
    int wavelengths;        /* count for white light; 0: the planner's (see eng_scene_plan_wavelengths) */
    int have_light, have_time;
} eng_scene_overrides;

void eng_scene_overrides_init(eng_scene_overrides *o);

/* Fills *s with built-in scene `name` with overrides applied (o may be NULL). */
eng_result eng_scene_builtin(const char *name, const eng_scene_overrides *o, eng_scene *s, eng_error *err);
/* Reads a scene file (documented in assets/scenes/README.md). */
eng_result eng_scene_load(const char *path, eng_scene *s, eng_error *err);
/* Checks every field of a scene (called by the two above and by render). */
eng_result eng_scene_check(const eng_scene *s, eng_error *err);

/* For white light whose count is the planner's (s->spectrum_auto): the
 * colour-convergence test of alf_spectrum_choose over the receivers this
 * view lights (the visible pixels in the beam; the lens's sensor line; the
 * fabric's far field) picks the smallest count within max_delta_e (CIE76;
 * 0: 2.3, one just-noticeable difference) of 31 wavelengths, sets
 * s->spectrum to it and clears spectrum_auto. A scene with a fixed count,
 * one wavelength or no lit pixel is left as it is; *out then says why
 * (out->n is the scene's count, ntried 0). progress (NULL: none; alf.h's
 * alf_progress, stage "colour test") reports and cancels it: cancelled,
 * it returns ENG_ERR_CANCELLED with s as it was. */
eng_result eng_scene_plan_wavelengths(eng_scene *s, double max_delta_e, const alf_progress *progress,
                                      alf_spectrum_choice *out, eng_error *err);

/* -------------------------------------------------------------- renderer
 * What a frame keeps between renders: the meshes (made once, a wavy mesh
 * moved in place, an OBJ file read once), the rasteriser and G-buffer, the
 * shadow map, and the optics (alf_effect and kept gathers). A frame owns
 * one, and so does an accumulator; a program that draws its own way (the
 * bench) may make one to get a scene's G-buffer. One thread at a time. */
typedef struct eng_renderer eng_renderer;

eng_result eng_renderer_create(eng_renderer **out, eng_error *err);
void eng_renderer_destroy(eng_renderer *r);
/* The G-buffer of scene s at its render size, tile and time: meshes made
 * or moved as the scene says, then rasterised. *gb is borrowed until the
 * next call or destroy. */
eng_result eng_renderer_gbuffer(eng_renderer *r, const eng_scene *s, const eng_gbuffer **gb, eng_error *err);
/* The meshes of the last G-buffer (borrowed likewise). */
const eng_mesh *const *eng_renderer_get_meshes(const eng_renderer *r, int *n);
/* The plugin desc the frame shades the scene's ALF surfaces with: its
 * occluder, source and wavelengths, the gather's settings, and for a
 * head-on screen no culling and no room for motion. A program that shades
 * the scene's G-buffer itself through alf_effect (the bench) makes the same
 * plan from it. */
void eng_scene_effect_desc(const eng_scene *s, alf_method method, int levels, int keep_inside, alf_effect_desc *d);
/* Direct light reaching a surface point with normal n (need not be unit):
 * the scene's ambient plus each diffuse point light's power n.l / r^2.
 * Pure, thread-safe. */
void eng_shade_direct(const eng_scene *s, const double p[3], const double n[3], double e[3]);

/* ----------------------------------------------------------------- frames */

typedef struct eng_frame {
    int w, h, nl;           /* pixels, wavelengths */
    float *irr;             /* w h nl: ALF irradiance (raw, see manual); 0 where no diffracted light */
    float *rgb;             /* w h 3: linear sRGB radiance before tone mapping */
    eng_image *png;         /* w h 3: tone-mapped, sRGB-encoded */
    alf_plan plan;          /* the first wavelength's plan */
    char summary[512];      /* one line: time, samples and why, wavelengths */
    double ms_gbuffer, ms_shade, ms_total;
    double ms_plan;         /* eng_frame_render: of ms_shade, the shader's planning (the gathers it
                               planned afresh), which the next render of the same scene skips */
    double ms_inset;        /* eng_frame_render: of ms_total, eng_frame_inset's (its own planning and
                               render; little once it keeps its frame) */
    long lit;               /* pixels the occluder's light reaches */
    long filtered;          /* of them, how many the picture filters over their footprint */
    int filter_points[2];   /* most points a filtered pixel used per axis */
    double fringe_pixels;   /* finest fringe period over the pixel footprint among filtered pixels */
    long line_points;       /* of the lit pixels, how many took their point value from line gathers (a
                               head-on view: one gather per column and row, see render.per_pixel) */
    long line_filters;      /* and how many of the filtered ones their footprint filter */
    alf_box receivers;      /* the box the gathers were planned for (occluder frame) */
    int has_spot;           /* the ALF surfaces lit a spot this render (see spot) */
    alf_box spot;           /* the lit spot, occluder frame: per axis the beam's geometric footprint
                               widened to where its edge waves fade (ENG_SPOT_REACH), within the lit
                               pixels' range, over their Z range */
    struct eng_frame *inset;/* render.inset: the inset's own frame, its raw irradiance and picture
                               (NULL until one is rendered; see eng_frame_inset) */
    int inset_shown;        /* this render's picture holds the inset, at inset_rect (border outside) */
    eng_rect inset_rect;
    eng_camera inset_camera;/* the camera the inset was rendered with */
    int gathers_reused;     /* of this render's gathers, how many the frame kept from its last */
    int gathers_planned;    /* and how many it planned afresh */
    struct eng_renderer *renderer;  /* what the frame keeps between renders (see eng_frame_render) */
    alf_progress progress;  /* see eng_frame_set_progress */
    double plan_fraction;   /* the planning stage's last fraction, and its label */
    char stage[64];
} eng_frame;

eng_result eng_frame_create(int w, int h, int nl, eng_frame **out, eng_error *err);
void eng_frame_destroy(eng_frame *f);
/* Renders scene s at its render settings into f (f's size must match).
 * The frame keeps the gathers and the shadow map this render planned; the
 * next render of f reuses each one whose every input is unchanged (an
 * animation whose surfaces move within the plan's receiver box, snapped to a
 * coarse grid so small motions give the same box, replans nothing). Reuse
 * never changes a byte: the output equals a fresh frame's. */
eng_result eng_frame_render(const eng_scene *s, eng_frame *f, eng_error *err);
/* Progress of a render, in two stages: fn(user, fraction, eta_s, stage)
 * is called with stage "planning" or "planning: <what>" while the optics
 * plan (alf_progress of alf.h: fraction, eta_s and <what> are the
 * planner's, "probing samples", "X x 1/Z table" ...; the first call at
 * once with its estimate, then about every 0.05 s; then "planning: lines"
 * at 1 between a planar screen's line gathers), and with stage
 * "rendering" (eta_s -1) as the shading pass finishes tiles, at most every
 * 1/64 of the frame. Each stage's fraction rises from 0 to 1. Calls come
 * from the thread that called eng_frame_render, never two at once. A
 * nonzero return asks the render to stop: the planner stops within about
 * 0.05 s of work (keeping the plan it had), the tiles not yet begun are
 * skipped, and eng_frame_render returns ENG_ERR_CANCELLED, the frame's
 * images then incomplete. fn NULL removes it. Progress never changes a
 * pixel. */
void eng_frame_set_progress(eng_frame *f, int (*fn)(void *user, double fraction, double eta_s, const char *stage),
                            void *user);
/* The inset (render.inset), called by eng_frame_render after the main
 * view: a second camera looks at f's lit spot (f->spot, as eng_frame_render
 * or eng_accum_step left it) head-on, and the scene is rendered through it
 * as a frame of its own (f->inset: the same G-buffer, gather and shading
 * path as any frame, so as deterministic) at a third of f's width and
 * height, with auto exposure (its peak to white), then drawn with a 2-pixel
 * white border into f->png's corner diagonally across from the spot. The
 * same scene renders the same inset: a second call keeps its frame. Only
 * the picture changes: f->irr and f->rgb stay the main view's. No inset
 * when render.inset is 0, nothing is lit, or it would be under 8 pixels a
 * side (f->inset_shown 0). Accumulation does not draw it: a viewer calls
 * this after eng_accum_step. */
eng_result eng_frame_inset(const eng_scene *s, eng_frame *f, eng_error *err);
/* The inset's width and height for a w x h picture. */
#define ENG_INSET_FRACTION 3
/* The camera that frames a lit spot (eng_frame.spot, occluder frame of s's
 * occluder) for a w x h image, by eng.h's framing rule over the spot box's
 * corners: with view's direction, up and lens (alf-view's orbit camera),
 * or, view NULL, head-on along the occluder's normal with the scene
 * camera's lens and up along the occluder's +-v, whichever is nearer the
 * scene camera's forward (the inset). */
eng_result eng_scene_spot_camera(const eng_scene *s, const alf_box *spot, const eng_camera *view, int w, int h,
                                 eng_camera *out, eng_error *err);
/* The spot box's centre in world space. */
void eng_scene_spot_centre(const eng_scene *s, const alf_box *spot, double c[3]);
/* Bytes a render of s allocates for its frame, G-buffer, rasteriser bins,
 * masks, line caches and shadow map, and those of its inset's frame where
 * render.inset asks for one (the gathers' samples and tables come on top;
 * render.max_bytes bounds them, the main view's and the inset's together):
 * what a program checks against a memory cap before it creates the frame. */
double eng_scene_bytes(const eng_scene *s);
/* OpenEXR, 32-bit float, lossless: channel Y of the irradiance for one
 * wavelength, else B, G, R of the linear sRGB; the same numbers as the PFM
 * below, top row first. Written whole or not at all. */
eng_result eng_frame_write_exr(const eng_frame *f, const char *path, eng_error *err);
/* Raw PFM: 'Pf' of the irradiance for one wavelength, else 'PF' linear sRGB. */
eng_result eng_frame_write_pfm(const eng_frame *f, const char *path, eng_error *err);

/* ----------------------------------------------------------- accumulation
 * Progressive refinement and temporal accumulation over frames (the
 * viewer's loop). While nothing changes, each step adds one level of occluder
 * samples: level 0 is a coarse midpoint grid per support interval and each
 * level refines it by 3 (midpoints nest), so every intermediate image is the
 * gather over a regular sub-grid and after the last level the frame is
 * byte-identical to eng_frame_render with the method forced to separable.
 * When meshes or lights move, history is reused per pixel where the surface
 * point moved less than `reuse_fraction` of the local fringe spacing, and
 * rejected elsewhere; a change of occluder, wavelengths or source that moves
 * the pattern resets it. The work per step is fixed in samples (`budget`),
 * never in milliseconds, so the frames do not depend on the machine. */
typedef struct eng_accum eng_accum;

typedef struct eng_accum_status {
    int level, levels;          /* levels done, of levels in all */
    long samples_done, samples_total;  /* per pixel per axis, summed over levels */
    int converged;              /* all levels done: equals the full render */
    int reset;                  /* this step discarded the history */
    double reused;              /* fraction of lit pixels whose history was kept */
} eng_accum_status;

eng_result eng_accum_create(int w, int h, eng_accum **out, eng_error *err);
void eng_accum_destroy(eng_accum *a);
/* One step of scene s into f. budget: occluder samples per pixel per axis
 * this step may evaluate (0: exactly one level). temporal: 0 disables history
 * reuse under motion (every moving frame starts afresh). */
eng_result eng_accum_step(eng_accum *a, const eng_scene *s, long budget, int temporal, eng_frame *f,
                          eng_error *err);
eng_accum_status eng_accum_get_status(const eng_accum *a);
/* Bytes an accumulator at s's render size and wavelengths allocates: its
 * two histories, masks and credits, and its renderer's G-buffer, masks and
 * shadow map as eng_scene_bytes counts them (the frame's part with them: an
 * over-count of 4 nl + 15 bytes a pixel); its plan's gathers on top. */
double eng_accum_bytes(const eng_scene *s);

#ifdef __cplusplus
}
#endif
#endif
