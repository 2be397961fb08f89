/* alf-view - the interactive viewer: any scene in an SDL2 window, refined
 * progressively (eng_accum) within a frame budget, with keys for the camera,
 * the light, the occluder, the spectrum and the tone map.
 *
 * Input takes one path in both modes: SDL events, from the window or pushed
 * from a script (--headless replays one under SDL's dummy video driver), go
 * through the same handler, and mouse motion and wheel are summed over a
 * frame and applied once at its end, so a script recorded with --record
 * replays the same changes in the same frames. Headless work per frame is
 * fixed in samples (--budget-samples), never in milliseconds, and the time
 * step is 1/30 s: its dumps do not depend on the machine.
 *
 * Every change rebuilds the scene from its overrides (eng_scene_builtin); a
 * change the scene rejects is undone and its message shown. */
#include "cli.h"
#include "eng_scene.h"
#include <SDL.h>
#include <SDL_ttf.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define MM 1e-3
#define FONT_PATH "/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf"
#define NBUILTIN 6
#define FILE_SCENE NBUILTIN /* index of the scene file in view.ss */
#define HEADLESS_DT (1.0 / 30.0)
#define STATUS_LEN 512 /* one overlay line */

static const char prog[] = "alf-view";

static const char *const key_help[] = {
    "1-6      young aperture box wavy lens fabric",
    "0        the scene file given on the command line",
    "drag     orbit the camera (box, wavy, 3D files)",
    "c        frame the lit spot (3D scenes)",
    "z x      zoom in/out, as the mouse wheel: the",
    "         camera (3D) or the screen (planar)",
    "arrows   light: box source direction; tilt a",
    "         plane source; fabric: move the lights",
    "[ ]      slit width      ; '  slit separation",
    ", .      occluder to screen distance",
    "a s      aperture width (aperture, box)",
    "f g      F-number (lens)",
    "o p      grating pitch   j k  duty (fabric)",
    "b n      wavelength -/+ 10 nm",
    "w        white light / one wavelength",
    "m        gather: brute, separable, table",
    "- =      exposure -/+ 1/2 stop (log: range)",
    "l        log tone map on/off",
    "t        temporal accumulation on/off",
    "space    pause the animation",
    "r        reset this scene",
    "F12      screenshot alf-view-NNNN.png",
    "h        this help      q Esc  quit",
};

static void usage(FILE *f)
{
    fputs("usage: alf-view [SCENE|FILE.json] [overrides] [--res WxH] [--scale N] [--budget-ms MS]\n"
          "                [--budget-samples N] [--method brute|separable|table] [--no-temporal]\n"
          "                [--frames N] [--screenshot FILE.png --screenshot-after N]\n"
          "                [--script FILE] [--record FILE] [--verbose] [--max-memory MB]\n"
          "       alf-view [SCENE|FILE.json] --headless --frames N [--script FILE] [--dump-dir DIR]\n"
          "                [--budget-samples N] [--res WxH] [overrides]\n"
          "\n"
          "Scenes: young (default), aperture, box, wavy, lens, fabric, or a scene file\n"
          "(assets/scenes/README.md). Lengths in mm, wavelengths in nm, angles in degrees.\n"
          "\n"
          "Window:\n"
          "  --res WxH               render resolution (default 256x256)\n"
          "  --scale N               window pixels per rendered pixel (default: 512 / max(W, H), >= 1)\n"
          "  --budget-ms MS          frame time to hold (default 33): the gather samples done\n"
          "                          per frame adapt to it\n"
          "  --budget-samples N      fixed work per frame instead: occluder samples per pixel\n"
          "                          per axis, 0: one refinement level per frame\n"
          "  --method M              gather: separable (default), brute, table (one-shot renders)\n"
          "                          separable shows the planner's exact model (table, far field,\n"
          "                          direct sums) every frame where it fits the budget, and refines\n"
          "                          progressively (with temporal accumulation) where it does not;\n"
          "                          the overlay says which, and the cost it found\n"
          "  --progressive           always refine progressively (never the exact model)\n"
          "  --no-temporal           no history reuse under motion\n"
          "  --frames N              quit after N frames\n"
          "  --screenshot FILE.png   write the window (with the overlay) after frame\n"
          "  --screenshot-after N    N (default 10), then quit\n"
          "  --record FILE           write the input as a script (format below)\n"
          "  --verbose               print the status of each frame that steps, and its times\n"
          "                          (the step, its G-buffer, the inset, the rest of the frame)\n"
          CLI_MAX_MEMORY_HELP
          "                          (the frame and the accumulator at --res, and the plans' tables)\n"
          "Headless (no window; SDL's dummy video driver):\n"
          "  --headless --frames N   run N frames, time step 1/30 s\n"
          "  --script FILE           input events to replay (also in a window)\n"
          "  --dump-dir DIR          write DIR/frame0000.png ... (created if missing)\n"
          "  --budget-samples N      work per frame (default 0: one level)\n"
          "                          headless decides exact or progressive by the plan's estimated\n"
          "                          cost against --budget-ms (deterministic), a window by time\n"
          "Scene overrides (the first scene), as alf-render:\n",
          f);
    cli_override_help(f);
    fputs("\nKeys:\n", f);
    for (size_t i = 0; i < sizeof key_help / sizeof *key_help; i++) fprintf(f, "  %s\n", key_help[i]);
    fputs("Occluder keys step lengths by a factor 1.1, the F-number by a third of a stop,\n"
          "the duty by 0.05; a change the scene rejects is undone and the overlay says why.\n"
          "\n"
          "Script: one event per line, FRAME KIND ARGS; the events of frame F are applied\n"
          "before frame F is rendered (frame 0 is the first), in file order.\n"
          "  FRAME key NAME          a key press; NAME is an SDL key name: w, Right, Space, [, '\n"
          "  FRAME drag DX DY        mouse moved DX, DY window pixels with the left button held\n"
          "  FRAME wheel N           mouse wheel N steps (N > 0 zooms in)\n"
          "  FRAME time S            set the animation time to S seconds\n"
          "  # ...                   a comment; so is FRAME # ..., and # ... after an event\n"
          "--record writes key, drag and wheel events with their frames; replayed, the\n"
          "animation time steps 1/30 s a frame instead of following the clock.\n"
          "Example:  0 # closer fringes (slits further apart), then 10 nm redder\n"
          "          3 key '\n"
          "          5 key n\n"
          "Exit status: 0 on success, 2 on bad flags, a bad scene file, a bad script line\n"
          "(the message names it) or a first frame over the memory cap (a later change over it\n"
          "is rejected like any other), 1 when SDL or a file write fails.\n",
          f);
}

/* ------------------------------------------------------------ parameters */

/* The occluder parameters the keys change: each maps to one field of
 * eng_scene_overrides and applies to some built-in scenes. */
enum { P_SLIT, P_SEP, P_DIST, P_WIDTH, P_FNUM, P_PITCH, P_DUTY, P_LAMBDA, P_SCREEN, P_COUNT };

static const struct {
    const char *name, *unit;
    unsigned scenes; /* bit i: eng_scene_names[i] */
} params[P_COUNT] = {
    [P_SLIT] = {"slit", "mm", 1u | 8u},        [P_SEP] = {"sep", "mm", 1u | 8u},
    [P_DIST] = {"Z", "mm", 1u | 2u | 8u},      [P_WIDTH] = {"width", "mm", 2u | 4u},
    [P_FNUM] = {"F/", "", 16u},                [P_PITCH] = {"pitch", "mm", 32u},
    [P_DUTY] = {"duty", "", 32u},              [P_LAMBDA] = {"lambda", "nm", 1u | 2u | 4u | 8u | 16u},
    [P_SCREEN] = {"screen", "mm", 1u | 2u | 16u},
};

static double *param_field(eng_scene_overrides *o, int p)
{
    switch (p) {
    case P_SLIT: return &o->slit_width_mm;
    case P_SEP: return &o->separation_mm;
    case P_DIST: return &o->distance_mm;
    case P_WIDTH: return &o->width_mm;
    case P_FNUM: return &o->fnumber;
    case P_PITCH: return &o->pitch_mm;
    case P_DUTY: return &o->duty;
    case P_LAMBDA: return &o->wavelength_nm;
    default: return &o->screen_mm;
    }
}

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void occluder_normal(const eng_scene *s, double n[3])
{
    const double *u = s->occluder.u, *v = s->occluder.v;
    n[0] = u[1] * v[2] - u[2] * v[1];
    n[1] = u[2] * v[0] - u[0] * v[2];
    n[2] = u[0] * v[1] - u[1] * v[0];
}

/* The parameter's value in the built scene, in the units of the overrides. */
static double param_value(const eng_scene *s, int p)
{
    const alf_tx_desc *x = &s->occluder.x;
    switch (p) {
    case P_SLIT: return x->width / MM;
    case P_SEP: return x->separation / MM;
    case P_WIDTH: return x->width / MM;
    case P_FNUM: return x->width > 0 ? s->focal / x->width : NAN;
    case P_PITCH: return x->pitch / MM;
    case P_DUTY: return x->duty;
    case P_LAMBDA: return s->spectrum.lambda[0] * 1e9;
    case P_SCREEN: return s->screen[0] / MM;
    case P_DIST: {
        /* from the occluder to the first mesh's centre, along its normal */
        const eng_mesh_spec *m = &s->meshes[0];
        const double *c = m->kind == ENG_MESH_WAVY ? m->wavy.centre : m->plane.centre;
        double d[3] = {c[0] - s->occluder.origin[0], c[1] - s->occluder.origin[1], c[2] - s->occluder.origin[2]}, n[3];
        occluder_normal(s, n);
        return fabs(dot3(d, n)) / MM;
    }
    default: return NAN;
    }
}

/* ---------------------------------------------------------------- state */

/* What the keys change in one scene; kept while the viewer shows others. */
typedef struct scene_state {
    int init;                   /* defaults below taken from the scene's first build */
    eng_scene_overrides ov, ov0; /* current, and initial (r resets to it) */
    double slope[2];            /* plane source: added slope along the occluder's u, v */
    double shift[2];            /* point source or lights (fabric): shift, m */
    int orbit;                  /* a 3D scene: the camera orbits its target */
    int orbited;                /* dragged or zoomed: the eye comes from the orbit (else the
                                   scene's own, bit for bit, as alf-render has it) */
    double target[3], dist, dist0, yaw, pitch;
    int tone;                   /* -1: the scene's; else an eng_tonemap */
    double stops;               /* exposure relative to ex_base, in stops */
    double ex_base;             /* the scene's exposure, or 1/peak when it was auto */
    double log_range;           /* 0: the scene's */
    int spot_exposure;          /* framed the lit spot: auto exposure, its peak to white, no inset */
    double znear;               /* framed the lit spot: the framing rule's near plane (0: the scene's) */
    double time;                /* animation time, s */
    double tbase;               /* headless: time = tbase + tsteps / 30, as alf-render --frames has it */
    long tsteps;
    int white;                  /* scene file: white light instead of the file's spectrum */
    int wl_planned;             /* white light: wl holds the planner's spectrum, chosen when it was switched on */
    alf_spectrum wl;
} scene_state;

typedef struct view {
    int w, h, headless;
    const char *file;
    eng_scene file_scene;
    int cur;                    /* 0..5 built-in, FILE_SCENE the file */
    scene_state ss[NBUILTIN + 1];
    alf_method method;
    int temporal, paused, help;
    eng_scene s;                /* the current scene, built from ss[cur] */
    eng_frame *f;
    eng_accum *acc;
    eng_accum_status st;        /* of the last step */
    int progressive;            /* the last step went through eng_accum */
    int stepped;                /* a step ran this frame */
    int dirty;                  /* the scene changed since the last step */
    int new_accum;              /* start the history afresh */
    long fixed_budget;          /* samples per step; -1: adapt to target_ms */
    long budget;                /* the budget of the last step */
    long did;                   /* samples the last step evaluated */
    double target_ms, cost_ms, over_ms; /* per sample, and the rest of a frame */
    double frame_ms, step_ms;   /* the last frame that stepped, and its step (less the inset) */
    double inset_ms;            /* the box's inset in that step: a cost of the spot's moves, not of
                                 * the samples, so kept out of the budget */
    long frame;
    /* The exact model (the planner's: kept table, far field, closed form or
     * direct sums), rendered whole every frame when it fits the budget;
     * progressive refinement only where it does not. Decided per scene and
     * wavelength count, by measured time in a window and by the plan's
     * estimated cost headless (deterministic). */
    int exact;                  /* the last step showed the exact model */
    int no_exact;               /* --progressive: always refine */
    int exact_known, exact_fits, exact_cur, exact_nl;
    double exact_ms;            /* measured (window) or estimated (headless) */
    double prog_ms;             /* a window's refining step, the cheaper of two in a row that kept the
                                 * history: the exact frame is kept where it costs no more (a loaded
                                 * machine fits neither in the budget) */
    double prog_prev;           /* the last such step, 0 after a reset or an exact frame */
    int quit, shot_request;
    int verbose;                /* windowed: print each stepped frame's status */
    double max_mb;              /* --max-memory (0: half the machine's) */
    char msg[STATUS_LEN];
    /* The view the last frame showed, put back when a change's plan passes
     * the memory cap: only the planner knows the size of a plan's tables,
     * so view_build cannot reject such a change as it does the others. */
    struct {
        int have, cur;
        alf_method method;
        scene_state ss[NBUILTIN + 1];
        eng_scene s;
    } shown;
} view;

static int is_3d(const eng_scene *s)
{
    return !s->planar_screen && s->shading == ENG_SHADE_SURFACE && s->camera.proj == ENG_PROJ_PERSPECTIVE;
}

static int is_animated(const eng_scene *s)
{
    for (int i = 0; i < s->nmeshes; i++)
        if (s->meshes[i].kind == ENG_MESH_WAVY) return 1;
    return 0;
}

static const char *scene_label(const view *v)
{
    if (v->cur < FILE_SCENE) return eng_scene_names[v->cur];
    const char *slash = strrchr(v->file, '/'); /* the file, not its "name", which may be a built-in's */
    return slash ? slash + 1 : v->file;
}

static int param_applies(const view *v, int p)
{
    return v->cur < NBUILTIN && (params[p].scenes >> v->cur & 1u);
}

static void state_reset(scene_state *ss, const eng_scene_overrides *ov)
{
    memset(ss, 0, sizeof *ss);
    ss->ov = ss->ov0 = *ov;
    ss->tone = -1;
}

/* Defaults the keys start from, read off the scene as built. */
static void state_init(scene_state *ss, const eng_scene *s)
{
    ss->init = 1;
    ss->time = ss->tbase = s->time;
    ss->tsteps = 0;
    if (is_3d(s)) {
        const eng_camera *c = &s->camera;
        double d[3] = {c->eye[0] - c->target[0], c->eye[1] - c->target[1], c->eye[2] - c->target[2]};
        ss->orbit = 1;
        memcpy(ss->target, c->target, sizeof ss->target);
        ss->dist = ss->dist0 = sqrt(dot3(d, d));
        ss->yaw = atan2(d[0], d[2]);
        ss->pitch = asin(d[1] / ss->dist);
    }
}

/* The memory a view of s holds: the frame and the accumulator at --res
 * (eng_scene_bytes, eng_accum_bytes) and the optics' plans, which the
 * exact frame's renderer and the accumulator's hold at once: each gets
 * half of what the buffers leave of --max-memory (s->render.max_bytes).
 * ENG_ERR_ALLOC with the estimate and the cap when the buffers pass it. */
static eng_result view_memory(const view *v, eng_scene *s, eng_error *e)
{
    double cap = cli_memory_cap(v->max_mb), need = eng_scene_bytes(s) + eng_accum_bytes(s);
    if (need > cap) {
        snprintf(e->msg, sizeof e->msg, "%dx%d at %d wavelengths needs about %.4g MB, over the memory cap of %.4g MB%s",
                 s->render.w, s->render.h, s->spectrum.n, need / 1048576.0, cap / 1048576.0, cli_memory_why(v->max_mb));
        return e->code = ENG_ERR_ALLOC;
    }
    s->render.max_bytes = fmax(0.5 * (cap - need), 1.0); /* 0 would be the default: 1 byte refuses any plan */
    return ENG_OK;
}

/* Builds scene `cur` with its state into *out; *out is untouched on failure. */
static eng_result view_build(view *v, int cur, eng_scene *out, eng_error *e)
{
    scene_state *ss = &v->ss[cur];
    eng_scene s;
    eng_result r;
    if (cur == FILE_SCENE) {
        s = v->file_scene;
        alf_error ae;
        if (ss->white && alf_spectrum_make(&s.spectrum, 7, 380.0, 780.0, &ae)) {
            snprintf(e->msg, sizeof e->msg, "%s", ae.msg);
            return e->code = ENG_ERR_PARAM;
        }
        if (ss->white) s.spectrum_auto = 1;
    } else if ((r = eng_scene_builtin(eng_scene_names[cur], &ss->ov, &s, e))) {
        return r;
    }
    if (!ss->init) state_init(ss, &s);
    s.render.w = v->w, s.render.h = v->h;
    s.render.method = v->method;
    if (ss->tone >= 0) s.render.tonemap = (eng_tonemap)ss->tone;
    if (ss->log_range > 0) s.render.log_range = ss->log_range;
    if (ss->spot_exposure) s.render.exposure = 0, s.render.inset = 0;
    if (ss->stops != 0 && ss->ex_base > 0) s.render.exposure = ss->ex_base * exp2(ss->stops);
    if (ss->orbited) {
        double cp = cos(ss->pitch);
        s.camera.eye[0] = ss->target[0] + ss->dist * cp * sin(ss->yaw);
        s.camera.eye[1] = ss->target[1] + ss->dist * sin(ss->pitch);
        s.camera.eye[2] = ss->target[2] + ss->dist * cp * cos(ss->yaw);
        memcpy(s.camera.target, ss->target, sizeof ss->target);
        if (ss->znear > 0) s.camera.znear = ss->znear;
    }
    if (s.has_occluder && s.source.kind == ALF_SOURCE_PLANE && (ss->slope[0] || ss->slope[1])) {
        /* tilt: the direction's slopes along u and v grow, its part along n stays */
        double n[3], *d = s.source.dir;
        occluder_normal(&s, n);
        double dn = dot3(d, n);
        for (int k = 0; k < 3; k++) d[k] = d[k] / dn + ss->slope[0] * s.occluder.u[k] + ss->slope[1] * s.occluder.v[k];
    }
    if (s.shading == ENG_SHADE_FABRIC) {
        for (int i = 0; i < s.nlights; i++) s.lights[i].pos[0] += ss->shift[0], s.lights[i].pos[1] += ss->shift[1];
    } else if (s.has_occluder && s.source.kind == ALF_SOURCE_POINT && cur == FILE_SCENE) {
        for (int k = 0; k < 3; k++) s.source.pos[k] += ss->shift[0] * s.occluder.u[k] + ss->shift[1] * s.occluder.v[k];
    }
    if (is_animated(&s)) s.time = ss->time;
    if ((r = eng_scene_check(&s, e))) return r;
    if ((r = view_memory(v, &s, e))) return r;
    if (s.spectrum_auto) {
        /* White light's count is planned once, when it is switched on (or
         * the scene first shown): replanning at every key would stall the
         * view for a second each time. */
        alf_spectrum_choice c;
        if (!ss->wl_planned) {
            if ((r = eng_scene_plan_wavelengths(&s, 0, NULL, &c, e))) return r;
            ss->wl = s.spectrum, ss->wl_planned = 1;
        } else {
            s.spectrum = ss->wl, s.spectrum_auto = 0;
        }
        /* the count chosen sets the buffers */
        if ((r = view_memory(v, &s, e))) return r;
    }
    *out = s;
    return ENG_OK;
}

/* Rebuilds after a change to ss[cur]; a rejected change is undone. */
static void view_commit(view *v, const scene_state *before, const char *what)
{
    eng_error e = {0};
    eng_scene s;
    if (view_build(v, v->cur, &s, &e)) {
        v->ss[v->cur] = *before;
        snprintf(v->msg, sizeof v->msg, "rejected: %s", e.msg);
        return;
    }
    v->s = s;
    v->dirty = 1;
    snprintf(v->msg, sizeof v->msg, "%s", what);
}

static void view_select(view *v, int cur)
{
    if (cur == FILE_SCENE && !v->file) {
        snprintf(v->msg, sizeof v->msg, "no scene file was given on the command line");
        return;
    }
    eng_error e = {0};
    eng_scene s;
    if (view_build(v, cur, &s, &e)) {
        snprintf(v->msg, sizeof v->msg, "rejected: %s", e.msg);
        return;
    }
    v->cur = cur;
    v->s = s;
    v->dirty = v->new_accum = 1;
    snprintf(v->msg, sizeof v->msg, "scene %s", scene_label(v));
}

static void view_param(view *v, int p, int dir)
{
    char what[160];
    if (!param_applies(v, p)) {
        snprintf(v->msg, sizeof v->msg, "%s: no %s to change%s", scene_label(v), params[p].name,
                 v->cur == FILE_SCENE ? " (edit the scene file)" : "");
        return;
    }
    scene_state *ss = &v->ss[v->cur], before = *ss;
    if (p == P_LAMBDA && v->s.spectrum.n > 1) {
        snprintf(v->msg, sizeof v->msg, "white light: press w for one wavelength first");
        return;
    }
    double *fld = param_field(&ss->ov, p), x = isnan(*fld) ? param_value(&v->s, p) : *fld;
    if (p == P_DUTY) x = fmin(1.0, fmax(0.05, x + 0.05 * dir));
    else if (p == P_LAMBDA) x = fmin(780.0, fmax(380.0, x + 10.0 * dir));
    else if (p == P_FNUM) x *= pow(2.0, dir / 6.0); /* a third of a stop */
    else x *= pow(1.1, dir);
    *fld = x;
    snprintf(what, sizeof what, "%s %.4g %s", params[p].name, x, params[p].unit);
    view_commit(v, &before, what);
}

static void view_light(view *v, int dx, int dy)
{
    scene_state *ss = &v->ss[v->cur], before = *ss;
    char what[160];
    const eng_scene *s = &v->s;
    if (v->cur == 2) { /* box: the distant source's direction */
        if (!ss->ov.have_light) {
            double d[3], n;
            for (int k = 0; k < 3; k++) d[k] = s->occluder.origin[k] - s->source.pos[k];
            n = sqrt(dot3(d, d));
            ss->ov.light_deg[0] = acos(-d[1] / n) * 180 / M_PI;
            ss->ov.light_deg[1] = atan2(d[2], d[0]) * 180 / M_PI;
            ss->ov.have_light = 1;
        }
        ss->ov.light_deg[0] = fmin(78.0, fmax(-78.0, ss->ov.light_deg[0] - 2.0 * dy));
        ss->ov.light_deg[1] += 5.0 * dx;
        snprintf(what, sizeof what, "light polar %.1f azimuth %.1f deg", ss->ov.light_deg[0], ss->ov.light_deg[1]);
    } else if (s->shading == ENG_SHADE_FABRIC) {
        ss->shift[0] += 0.02 * dx, ss->shift[1] += 0.02 * dy;
        snprintf(what, sizeof what, "lights moved %+.2f %+.2f m", ss->shift[0], ss->shift[1]);
    } else if (s->has_occluder && s->source.kind == ALF_SOURCE_PLANE) {
        /* a planar screen's pattern moves by a 50th of the screen per press */
        double step = 0.004;
        if (s->planar_screen) {
            double z = param_value(s, P_DIST) * MM;
            if (z > 0) step = s->screen[0] / 50 / z;
        }
        ss->slope[0] += step * dx, ss->slope[1] += step * dy;
        snprintf(what, sizeof what, "source tilted %.3f %.3f deg", atan(ss->slope[0]) * 180 / M_PI,
                 atan(ss->slope[1]) * 180 / M_PI);
    } else if (s->has_occluder && s->source.kind == ALF_SOURCE_POINT && v->cur == FILE_SCENE) {
        double d[3];
        for (int k = 0; k < 3; k++) d[k] = s->occluder.origin[k] - s->source.pos[k];
        double step = 0.02 * sqrt(dot3(d, d));
        ss->shift[0] += step * dx, ss->shift[1] += step * dy;
        snprintf(what, sizeof what, "source moved %+.4g %+.4g m", ss->shift[0], ss->shift[1]);
    } else {
        snprintf(v->msg, sizeof v->msg, "%s: no light to move", scene_label(v));
        return;
    }
    view_commit(v, &before, what);
}

static void view_drag(view *v, int dx, int dy)
{
    scene_state *ss = &v->ss[v->cur], before = *ss;
    if (!ss->orbit) return; /* planar and fabric views are fixed */
    ss->orbited = 1;
    ss->yaw -= 0.005 * dx;
    ss->pitch = fmin(1.5, fmax(-1.5, ss->pitch + 0.005 * dy));
    char what[96];
    snprintf(what, sizeof what, "orbit yaw %.1f pitch %.1f deg", ss->yaw * 180 / M_PI, ss->pitch * 180 / M_PI);
    view_commit(v, &before, what);
}

static void view_zoom(view *v, int steps)
{
    scene_state *ss = &v->ss[v->cur], before = *ss;
    char what[96];
    if (ss->orbit) {
        ss->orbited = 1;
        ss->dist = fmin(3.0 * ss->dist0, fmax(0.2 * ss->dist0, ss->dist * pow(0.9, steps)));
        snprintf(what, sizeof what, "camera distance %.4g mm", ss->dist / MM);
    } else if (param_applies(v, P_SCREEN)) {
        double *fld = &ss->ov.screen_mm;
        *fld = (isnan(*fld) ? param_value(&v->s, P_SCREEN) : *fld) * pow(0.9, steps);
        snprintf(what, sizeof what, "screen %.4g mm", *fld);
    } else {
        snprintf(v->msg, sizeof v->msg, "%s: no zoom", scene_label(v));
        return;
    }
    view_commit(v, &before, what);
}

static void view_white(view *v)
{
    scene_state *ss = &v->ss[v->cur], before = *ss;
    if (v->cur == 5) {
        snprintf(v->msg, sizeof v->msg, "fabric: always white light");
        return;
    }
    int white = v->s.spectrum.n == 1;
    ss->wl_planned = 0; /* plan the count afresh for this view */
    if (v->cur == FILE_SCENE) ss->white = white;
    else {
        ss->ov.white = white;
        if (v->cur == 4) ss->ov.have_light = !white; /* the lens scene is white unless asked otherwise */
    }
    view_commit(v, &before, white ? "white light" : "one wavelength");
}

static double frame_peak(const eng_frame *f)
{
    double peak = 0;
    for (long k = 0; k < 3L * f->w * f->h; k++) peak = fmax(peak, f->rgb[k]);
    return peak;
}

static void view_exposure(view *v, int dir)
{
    scene_state *ss = &v->ss[v->cur], before = *ss;
    char what[96];
    if (v->s.render.tonemap == ENG_TONE_LOG) {
        double r = v->s.render.log_range > 0 ? v->s.render.log_range : 4.0;
        ss->log_range = fmin(20.0, fmax(0.5, r + 0.5 * dir));
        snprintf(what, sizeof what, "log range %.1f decades", ss->log_range);
    } else {
        if (ss->stops == 0) {
            /* leaving auto: the steps count from the exposure shown now */
            double peak = v->f ? frame_peak(v->f) : 0;
            ss->ex_base = v->s.render.exposure > 0 ? v->s.render.exposure : peak > 0 ? 1.0 / peak : 1.0;
        }
        ss->stops += 0.5 * dir;
        snprintf(what, sizeof what, "exposure %+.1f stops", ss->stops);
    }
    view_commit(v, &before, what);
}

/* Keypad and shifted variants to the key the handler knows. */
static SDL_Keycode key_normal(SDL_Keycode k)
{
    switch (k) {
    case SDLK_KP_PLUS: case SDLK_PLUS: return SDLK_EQUALS;
    case SDLK_KP_MINUS: return SDLK_MINUS;
    case SDLK_KP_0: return SDLK_0;
    case SDLK_KP_1: return SDLK_1;
    case SDLK_KP_2: return SDLK_2;
    case SDLK_KP_3: return SDLK_3;
    case SDLK_KP_4: return SDLK_4;
    case SDLK_KP_5: return SDLK_5;
    case SDLK_KP_6: return SDLK_6;
    default: return k;
    }
}

static int key_known(SDL_Keycode k)
{
    static const char keys[] = "0123456[];',.asfgopjkbnwm-=lthrqz xc";
    if (k > 0 && k < 127 && strchr(keys, (int)k)) return 1;
    return k == SDLK_LEFT || k == SDLK_RIGHT || k == SDLK_UP || k == SDLK_DOWN || k == SDLK_ESCAPE || k == SDLK_F12 ||
           k == SDLK_SPACE;
}

static void key_name(SDL_Keycode k, char *buf, size_t n)
{
    if (k > 32 && k < 127) snprintf(buf, n, "%c", (char)k);
    else snprintf(buf, n, "%s", SDL_GetKeyName(k));
}

/* Looks at the lit spot head-on from close by, as the box's inset does:
 * the orbit swings to look along the occluder's normal (its pitch held
 * within the orbit's +-1.5 rad, the yaw kept when the normal is vertical),
 * then the engine's framing rule (eng_scene_spot_camera, the inset's)
 * brings the spot's box to fill the view; auto exposure, and no inset: the
 * view is the inset's now. */
static void view_frame_spot(view *v)
{
    scene_state *ss = &v->ss[v->cur], before = *ss;
    if (!ss->orbit || !v->f || !v->f->has_spot) {
        snprintf(v->msg, sizeof v->msg, "%s: no lit spot to frame", scene_label(v));
        return;
    }
    double n[3];
    occluder_normal(&v->s, n);
    double horiz = sqrt(n[0] * n[0] + n[2] * n[2]);
    if (horiz > 1e-6) ss->yaw = atan2(-n[0], -n[2]);
    ss->pitch = fmin(1.5, fmax(-1.5, asin(fmin(1.0, fmax(-1.0, -n[1])))));
    eng_camera cam = v->s.camera, out;
    double cp = cos(ss->pitch), d[3] = {cp * sin(ss->yaw), sin(ss->pitch), cp * cos(ss->yaw)};
    for (int k = 0; k < 3; k++) cam.eye[k] = cam.target[k] + d[k];
    eng_error e;
    if (eng_scene_spot_camera(&v->s, &v->f->spot, &cam, v->w, v->h, &out, &e)) {
        *ss = before;
        snprintf(v->msg, sizeof v->msg, "%s: cannot frame the lit spot: %s", scene_label(v), e.msg);
        return;
    }
    memcpy(ss->target, out.target, sizeof ss->target);
    double back[3] = {out.eye[0] - out.target[0], out.eye[1] - out.target[1], out.eye[2] - out.target[2]};
    ss->dist = sqrt(dot3(back, back));
    ss->znear = out.znear;
    ss->orbited = 1;
    ss->spot_exposure = 1, ss->stops = 0;
    const alf_box *b = &v->f->spot;
    char what[128];
    snprintf(what, sizeof what, "framed the lit spot head-on: %.3g mm across, camera %.3g mm away",
             fmax(b->hi[0] - b->lo[0], b->hi[1] - b->lo[1]) / MM, ss->dist / MM);
    view_commit(v, &before, what);
}

static void view_key(view *v, SDL_Keycode k)
{
    if (k >= SDLK_1 && k <= SDLK_6) {
        view_select(v, (int)(k - SDLK_1));
        return;
    }
    switch (k) {
    case SDLK_0: view_select(v, FILE_SCENE); break;
    case SDLK_LEFTBRACKET: view_param(v, P_SLIT, -1); break;
    case SDLK_RIGHTBRACKET: view_param(v, P_SLIT, 1); break;
    case SDLK_SEMICOLON: view_param(v, P_SEP, -1); break;
    case SDLK_QUOTE: view_param(v, P_SEP, 1); break;
    case SDLK_COMMA: view_param(v, P_DIST, -1); break;
    case SDLK_PERIOD: view_param(v, P_DIST, 1); break;
    case SDLK_a: view_param(v, P_WIDTH, -1); break;
    case SDLK_s: view_param(v, P_WIDTH, 1); break;
    case SDLK_f: view_param(v, P_FNUM, -1); break;
    case SDLK_g: view_param(v, P_FNUM, 1); break;
    case SDLK_o: view_param(v, P_PITCH, -1); break;
    case SDLK_p: view_param(v, P_PITCH, 1); break;
    case SDLK_j: view_param(v, P_DUTY, -1); break;
    case SDLK_k: view_param(v, P_DUTY, 1); break;
    case SDLK_b: view_param(v, P_LAMBDA, -1); break;
    case SDLK_n: view_param(v, P_LAMBDA, 1); break;
    case SDLK_c: view_frame_spot(v); break;
    case SDLK_z: view_zoom(v, 1); break;
    case SDLK_x: view_zoom(v, -1); break;
    case SDLK_LEFT: view_light(v, -1, 0); break;
    case SDLK_RIGHT: view_light(v, 1, 0); break;
    case SDLK_UP: view_light(v, 0, 1); break;
    case SDLK_DOWN: view_light(v, 0, -1); break;
    case SDLK_w: view_white(v); break;
    case SDLK_MINUS: view_exposure(v, -1); break;
    case SDLK_EQUALS: view_exposure(v, 1); break;
    case SDLK_m: {
        static const char *const names[] = {"auto", "brute", "separable (progressive)", "table"};
        v->method = v->method == ALF_METHOD_BRUTE ? ALF_METHOD_SEPARABLE : v->method == ALF_METHOD_SEPARABLE ? ALF_METHOD_TABLE
                                                                                                         : ALF_METHOD_BRUTE;
        scene_state before = v->ss[v->cur];
        v->new_accum = 1;
        view_commit(v, &before, names[v->method]);
        break;
    }
    case SDLK_l: {
        scene_state *ss = &v->ss[v->cur], before = *ss;
        ss->tone = v->s.render.tonemap == ENG_TONE_LOG ? ENG_TONE_EXPOSURE : ENG_TONE_LOG;
        view_commit(v, &before, ss->tone == ENG_TONE_LOG ? "log tone map" : "exposure tone map");
        break;
    }
    case SDLK_t:
        v->temporal = !v->temporal;
        snprintf(v->msg, sizeof v->msg, "temporal accumulation %s", v->temporal ? "on" : "off");
        break;
    case SDLK_SPACE:
        v->paused = !v->paused;
        snprintf(v->msg, sizeof v->msg, "%s", v->paused ? "paused" : "running");
        break;
    case SDLK_h: v->help = !v->help; break;
    case SDLK_r: {
        scene_state before = v->ss[v->cur];
        state_reset(&v->ss[v->cur], &before.ov0);
        v->new_accum = 1;
        view_commit(v, &before, "reset");
        break;
    }
    case SDLK_F12: v->shot_request = 1; break;
    case SDLK_q:
    case SDLK_ESCAPE: v->quit = 1; break;
    default: break;
    }
}

/* ---------------------------------------------------------------- steps */

static double now_ms(void) { return 1e3 * (double)SDL_GetPerformanceCounter() / (double)SDL_GetPerformanceFrequency(); }

/* Picks the next step's samples: a frame costs over_ms plus cost_ms per
 * sample, both followed by a moving average; growth is at most doubling so
 * one cheap step cannot overshoot the budget. */
static void budget_update(view *v, long n)
{
    if (v->fixed_budget >= 0 || n <= 0) return;
    double g = v->f->ms_gbuffer > 0 && v->f->ms_gbuffer < v->step_ms ? v->f->ms_gbuffer : 0;
    double per = (v->step_ms - g) / (double)n, over = v->over_ms + g;
    v->cost_ms = v->cost_ms > 0 ? 0.7 * v->cost_ms + 0.3 * per : per;
    double want = (v->target_ms - over) / v->cost_ms;
    double cap = 2.0 * (double)(v->budget > n ? v->budget : n);
    if (want > cap) want = cap;
    if (v->st.samples_total > 0 && want > (double)v->st.samples_total) want = (double)v->st.samples_total;
    v->budget = want < 1 ? 1 : (long)want;
}

/* Fixed costs of the plan's work, for a deterministic estimate of an exact
 * frame: a direct sample is a transformer evaluation (a sine and a few
 * products), a look-up a Catmull-Rom read of a table, and each visible pixel
 * its G-buffer share and resolve. Measured on this project's 2-core
 * machine (wavy 512^2: 7.8 ms G-buffer, 10.4 ms shading). */
#define EST_NS_SAMPLE 6.0
#define EST_NS_LOOKUP 4.0
#define EST_NS_PIXEL 30.0

/* Estimated ms of an exact frame from its plan: each lit pixel gathers both
 * axes at its filter's points, each axis a look-up (table, far field) or a
 * direct sum; every pixel pays the G-buffer and the resolve. */
static double exact_estimate_ms(const eng_frame *f)
{
    const alf_axis_plan *ax[2] = {&f->plan.x, &f->plan.y};
    double per = 0;
    for (int k = 0; k < 2; k++) {
        double pts = f->filter_points[k] > 1 ? f->filter_points[k] : 1;
        int lookup = ax[k]->far_field || ax[k]->table_n > 0;
        per += pts * (lookup ? EST_NS_LOOKUP : EST_NS_SAMPLE * (ax[k]->samples + ax[k]->points));
    }
    int nl = f->nl;
    double inset = f->inset_shown ? exact_estimate_ms(f->inset) : 0; /* rendered with the frame */
    return inset + 1e-6 * ((double)f->lit * nl * per + (double)f->w * f->h * EST_NS_PIXEL);
}

/* The exact model's frame into v->f: 1 when it fits the budget (shown, and
 * used while the scene stays the same), 0 when the view refines instead. */
static int view_exact(view *v, eng_error *e, eng_result *r)
{
    int scene_same = v->exact_cur == v->cur && v->exact_nl == v->s.spectrum.n;
    int same = v->exact_known && scene_same;
    if (same && !v->exact_fits) return 0;
    if (!scene_same) v->prog_ms = 0;
    v->prog_prev = 0;
    eng_scene es = v->s;
    es.render.method = ALF_METHOD_TABLE; /* the planner's model: a table, the far field or direct sums */
    double t0 = now_ms();
    if ((*r = eng_frame_render(&es, v->f, e))) return 1;
    /* a window measures what the next frames of this scene pay: not the
     * planning of the gathers they keep (a change that replans refines
     * progressively meanwhile, where the frame does not fit), nor the
     * inset, kept while its spot stays */
    double ms = v->headless ? exact_estimate_ms(v->f) : now_ms() - t0 - v->f->ms_plan - v->f->ms_inset;
    v->exact_ms = ms;
    v->exact_cur = v->cur, v->exact_nl = v->s.spectrum.n;
    v->exact_known = 1;
    /* a window keeps the exact model while a frame fits, or while it costs
     * no more than a refining step did: a frame over the budget hands the
     * scene to progressive refinement only where refining is cheaper.
     * Headless decides by the estimate alone (deterministic). */
    v->exact_fits = ms <= v->target_ms || (!v->headless && v->prog_ms > 0 && ms <= v->prog_ms);
    return v->exact_fits || !same;
}

static eng_result view_step(view *v, eng_error *e)
{
    eng_result r;
    if (!v->f || v->f->nl != v->s.spectrum.n) {
        eng_frame_destroy(v->f);
        v->f = NULL;
        if ((r = eng_frame_create(v->w, v->h, v->s.spectrum.n, &v->f, e))) return r;
    }
    double t0 = now_ms();
    v->stepped = 1;
    v->exact = 0;
    int whole = v->s.render.method != ALF_METHOD_SEPARABLE;
    r = ENG_OK;
    if (!whole && !v->no_exact && view_exact(v, e, &r)) {
        if (r) return r;
        whole = v->exact = 1;
    } else if (whole) {
        /* accumulation refines the separable gather only: others render whole */
        if ((r = eng_frame_render(&v->s, v->f, e))) return r;
    }
    if (whole) {
        v->inset_ms = v->f->ms_inset;
        v->step_ms = now_ms() - t0 - v->inset_ms;
        v->progressive = 0;
        memset(&v->st, 0, sizeof v->st);
        v->st.level = v->st.levels = 1;
        v->st.samples_done = v->st.samples_total = v->f->plan.x.samples;
        v->st.converged = v->st.reset = 1;
        v->did = v->st.samples_done;
        v->dirty = 0;
        v->new_accum = 1; /* refinement, if it comes back, starts afresh */
        return ENG_OK;
    }
    if (v->new_accum || !v->acc) {
        eng_accum_destroy(v->acc);
        v->acc = NULL;
        if ((r = eng_accum_create(v->w, v->h, &v->acc, e))) return r;
        v->new_accum = 0;
        memset(&v->st, 0, sizeof v->st);
    }
    long before = v->st.samples_done;
    long budget = v->fixed_budget >= 0 ? v->fixed_budget : v->budget;
    if ((r = eng_accum_step(v->acc, &v->s, budget, v->temporal, v->f, e))) return r;
    /* the box's inset, an exact frame of its own kept while its scene stays:
     * rendered whole when the spot moves, timed apart from the samples */
    double ti = now_ms();
    if ((r = eng_frame_inset(&v->s, v->f, e))) return r;
    v->inset_ms = now_ms() - ti;
    v->step_ms = ti - t0;
    v->progressive = 1;
    v->budget = budget;
    v->st = eng_accum_get_status(v->acc);
    v->dirty = 0;
    v->did = v->st.reset ? v->st.samples_done : v->st.samples_done - before;
    budget_update(v, v->did);
    if (!v->headless && !v->no_exact) {
        /* refining costs more than the exact frame did: measure it again.
         * Judged by two steps in a row that kept the history, the cheaper:
         * a step that reset it plans the gathers the next ones keep, and the
         * first after it takes about twice the next ones (young 512^2: 65-107
         * ms against 30-60), as may any one step on a loaded machine. */
        if (!v->st.reset && v->prog_prev > 0) {
            v->prog_ms = fmin(v->prog_prev, v->step_ms);
            if (v->exact_known && v->prog_ms >= v->exact_ms) v->exact_known = 0;
        }
        v->prog_prev = v->st.reset ? 0 : v->step_ms;
    }
    return ENG_OK;
}

/* After a plan's refusal: where its cap came from. */
static const char *memory_tail(const view *v)
{
    return v->max_mb > 0 ? " (half of what --max-memory leaves after the buffers)"
                         : " (half of what half this machine's memory leaves after the buffers; --max-memory to change it)";
}

/* A step of a changed or refining view. A plan over the memory cap (or
 * memory running out) after the first frame rejects the changes since the
 * last frame, as view_commit rejects a key the scene refuses: the view the
 * last frame showed comes back, is rendered again and the overlay says
 * why. The first frame has nothing to go back to: its refusal is the
 * caller's (exit 2). */
static eng_result view_update(view *v, eng_error *e)
{
    eng_result r = view_step(v, e);
    if (r == ENG_ERR_ALLOC && v->shown.have) {
        char why[STATUS_LEN];
        snprintf(why, sizeof why, "rejected: %s%s", e->msg, memory_tail(v));
        v->cur = v->shown.cur, v->method = v->shown.method;
        memcpy(v->ss, v->shown.ss, sizeof v->ss);
        v->s = v->shown.s;
        v->dirty = v->new_accum = 1;
        r = view_step(v, e);
        memcpy(v->msg, why, sizeof v->msg);
    }
    if (r) return r;
    v->shown.have = 1, v->shown.cur = v->cur, v->shown.method = v->method;
    memcpy(v->shown.ss, v->ss, sizeof v->ss);
    v->shown.s = v->s;
    return ENG_OK;
}

/* The overlay's text, also printed per frame in headless mode. */
static int status_lines(const view *v, char lines[][STATUS_LEN], int max)
{
    int n = 0;
    const eng_scene *s = &v->s;
    char wl[48], tone[48], p[STATUS_LEN] = "";
    if (s->spectrum.n == 1) snprintf(wl, sizeof wl, "%.0f nm", s->spectrum.lambda[0] * 1e9);
    else if (v->ss[v->cur].wl_planned)
        snprintf(wl, sizeof wl, "white (%d wavelengths, planned)", s->spectrum.n);
    else snprintf(wl, sizeof wl, "white (%d wavelengths)", s->spectrum.n);
    if (s->render.tonemap == ENG_TONE_LOG)
        snprintf(tone, sizeof tone, "log %.1f decades", s->render.log_range > 0 ? s->render.log_range : 4.0);
    else if (v->ss[v->cur].stops != 0) snprintf(tone, sizeof tone, "exposure %+.1f stops", v->ss[v->cur].stops);
    else snprintf(tone, sizeof tone, "exposure %s", s->render.exposure > 0 ? "scene" : "auto");
    static const char *const mname[] = {"auto", "brute", "separable", "table"};
    snprintf(lines[n++], STATUS_LEN, "%s %dx%d  %s  %s  %s%s", scene_label(v), v->w, v->h, wl,
             mname[s->render.method], tone, v->paused && is_animated(s) ? "  PAUSED" : "");
    for (int k = 0; k < P_COUNT; k++) {
        if (!param_applies(v, k) || (k == P_LAMBDA)) continue;
        size_t l = strlen(p);
        snprintf(p + l, sizeof p - l, "%s%s %.4g%s%s", l ? "  " : "", params[k].name, param_value(s, k),
                 *params[k].unit ? " " : "", params[k].unit);
    }
    if (is_animated(s)) {
        size_t l = strlen(p);
        snprintf(p + l, sizeof p - l, "%st %.2f s", l ? "  " : "", s->time);
    }
    if (*p) snprintf(lines[n++], STATUS_LEN, "%s", p);
    char ms[64] = "";
    if (!v->headless) snprintf(ms, sizeof ms, "%.1f ms/frame", v->frame_ms); /* headless lines stay deterministic */
    if (v->progressive) {
        if (v->fixed_budget >= 0)
            snprintf(lines[n++], STATUS_LEN, "%s%sbudget %ld samples (fixed), did %ld", ms, *ms ? "  " : "",
                     v->budget, v->did);
        else
            snprintf(lines[n++], STATUS_LEN, "%s, target %.0f  budget %ld samples, did %ld", ms, v->target_ms,
                     v->budget, v->did);
        char hist[48] = "";
        if (v->st.reset) snprintf(hist, sizeof hist, "  history reset");
        else if (v->st.reused > 0) snprintf(hist, sizeof hist, "  reused %.0f%%", 100 * v->st.reused);
        snprintf(lines[n++], STATUS_LEN, "level %d/%d  samples %ld/%ld  %s%s%s", v->st.level, v->st.levels,
                 v->st.samples_done, v->st.samples_total, v->st.converged ? "converged" : "refining", hist,
                 v->temporal ? "" : "  (no temporal)");
        if (v->exact_known)
            snprintf(lines[n++], STATUS_LEN, "progressive: the exact frame takes %.0f ms %s > budget %.0f",
                     v->exact_ms, v->headless ? "estimated" : "measured", v->target_ms);
        else if (v->no_exact)
            snprintf(lines[n++], STATUS_LEN, "progressive (--progressive)");
    } else if (v->exact) {
        const alf_plan *pl = v->f ? &v->f->plan : NULL;
        char ax[2][40];
        for (int k = 0; pl && k < 2; k++) {
            const alf_axis_plan *a = k ? &pl->y : &pl->x;
            if (a->far_field) snprintf(ax[k], sizeof ax[k], "far field");
            else if (a->table_n > 0) snprintf(ax[k], sizeof ax[k], "table %dx%d", a->table_n, a->table_nz);
            else snprintf(ax[k], sizeof ax[k], "%d samples", a->samples);
        }
        snprintf(lines[n++], STATUS_LEN, "%s%sEXACT: the planner's model, x %s, y %s", ms, *ms ? "  " : "",
                 pl ? ax[0] : "-", pl ? ax[1] : "-");
        if (v->exact_fits && v->exact_ms <= v->target_ms)
            snprintf(lines[n++], STATUS_LEN, "converged: the exact frame every frame, %.1f ms %s <= budget %.0f",
                     v->exact_ms, v->headless ? "estimated" : "measured", v->target_ms);
        else if (v->exact_fits)
            snprintf(lines[n++], STATUS_LEN, "converged: the exact frame every frame, %.1f ms measured > budget "
                     "%.0f but <= a refining step's %.1f ms", v->exact_ms, v->target_ms, v->prog_ms);
        else
            snprintf(lines[n++], STATUS_LEN, "converged: the exact frame, %.1f ms %s > budget %.0f: changes refine "
                     "progressively", v->exact_ms, v->headless ? "estimated" : "measured", v->target_ms);
    } else {
        snprintf(lines[n++], STATUS_LEN, "%s%sone-shot %s: x %d y %d samples", ms, *ms ? "  " : "",
                 mname[s->render.method], v->f ? v->f->plan.x.samples : 0, v->f ? v->f->plan.y.samples : 0);
        snprintf(lines[n++], STATUS_LEN, "converged (press m for progressive)");
    }
    snprintf(lines[n++], STATUS_LEN, "%s", *v->msg ? v->msg : "h: help");
    return n < max ? n : max;
}

/* --------------------------------------------------------------- script */

typedef enum { EV_KEY, EV_DRAG, EV_WHEEL, EV_TIME } ev_kind;

typedef struct script_event {
    long frame;
    int line;
    ev_kind kind;
    SDL_Keycode key;
    int dx, dy;
    double t;
} script_event;

static int script_fail(const char *path, int line, const char *what, const char *tok)
{
    fprintf(stderr, "alf-view: %s:%d: %s%s%s%s\n", path, line, what, tok ? " '" : "", tok ? tok : "", tok ? "'" : "");
    return 2;
}

static int cmp_event(const void *a, const void *b)
{
    const script_event *x = a, *y = b;
    if (x->frame != y->frame) return x->frame < y->frame ? -1 : 1;
    return x->line < y->line ? -1 : x->line > y->line;
}

/* Reads a script; on a bad line prints FILE:LINE and the reason, returns 2. */
static int script_load(const char *path, script_event **out, int *count)
{
    FILE *fp = fopen(path, "r");
    if (!fp) {
        fprintf(stderr, "alf-view: cannot open script '%s': %s\n", path, strerror(errno));
        return 2;
    }
    script_event *ev = NULL;
    int n = 0, cap = 0, line = 0, rc = 0;
    char buf[1024];
    while (fgets(buf, sizeof buf, fp)) {
        line++;
        size_t len = strlen(buf);
        if (len == sizeof buf - 1 && buf[len - 1] != '\n' && !feof(fp)) {
            rc = script_fail(path, line, "line longer than 1022 characters", NULL);
            break;
        }
        char *save, *tok[8];
        int nt = 0;
        for (char *t = strtok_r(buf, " \t\r\n", &save); t && nt < 8; t = strtok_r(NULL, " \t\r\n", &save))
            tok[nt++] = t;
        if (nt == 0 || tok[0][0] == '#') continue;
        script_event e = {.line = line};
        if (!cli_long(tok[0], 0, 100000000, &e.frame)) {
            rc = script_fail(path, line, "FRAME must be a whole number >= 0, got", tok[0]);
            break;
        }
        if (nt < 2) {
            rc = script_fail(path, line, "missing event kind after the frame (key, drag, wheel, time)", NULL);
            break;
        }
        if (tok[1][0] == '#') continue;
        int args;
        const char *k = tok[1];
        if (!strcmp(k, "key")) args = 1;
        else if (!strcmp(k, "drag")) args = 2;
        else if (!strcmp(k, "wheel") || !strcmp(k, "time")) args = 1;
        else {
            rc = script_fail(path, line, "unknown event kind (key, drag, wheel, time)", k);
            break;
        }
        if (nt < 2 + args) {
            const char *need = !strcmp(k, "drag") ? "drag needs DX DY"
                               : !strcmp(k, "key")  ? "key needs a key name"
                               : !strcmp(k, "wheel") ? "wheel needs N"
                                                     : "time needs S";
            rc = script_fail(path, line, need, NULL);
            break;
        }
        if (nt > 2 + args && tok[2 + args][0] != '#') {
            rc = script_fail(path, line, "unexpected text after the event", tok[2 + args]);
            break;
        }
        long a, b;
        if (!strcmp(k, "key")) {
            e.kind = EV_KEY;
            e.key = key_normal(SDL_GetKeyFromName(tok[2]));
            if (e.key == SDLK_UNKNOWN || !key_known(e.key)) {
                rc = script_fail(path, line,
                                 e.key == SDLK_UNKNOWN ? "unknown key name" : "key does nothing in alf-view", tok[2]);
                break;
            }
        } else if (!strcmp(k, "drag")) {
            e.kind = EV_DRAG;
            if (!cli_long(tok[2], -100000, 100000, &a) || !cli_long(tok[3], -100000, 100000, &b)) {
                rc = script_fail(path, line, "drag DX DY must be whole numbers of pixels, got",
                                 cli_long(tok[2], -100000, 100000, &a) ? tok[3] : tok[2]);
                break;
            }
            e.dx = (int)a, e.dy = (int)b;
        } else if (!strcmp(k, "wheel")) {
            e.kind = EV_WHEEL;
            if (!cli_long(tok[2], -1000, 1000, &a)) {
                rc = script_fail(path, line, "wheel N must be a whole number in -1000..1000, got", tok[2]);
                break;
            }
            e.dy = (int)a;
        } else {
            e.kind = EV_TIME;
            char *end;
            errno = 0;
            e.t = strtod(tok[2], &end);
            if (errno || end == tok[2] || *end || !isfinite(e.t) || fabs(e.t) > 1e6) {
                rc = script_fail(path, line, "time S must be a number of seconds, got", tok[2]);
                break;
            }
        }
        if (n == cap) {
            cap = cap ? 2 * cap : 64;
            script_event *ne = realloc(ev, (size_t)cap * sizeof *ev);
            if (!ne) {
                rc = script_fail(path, line, "out of memory", NULL);
                break;
            }
            ev = ne;
        }
        ev[n++] = e;
    }
    if (!rc && ferror(fp)) rc = script_fail(path, line, "read error", NULL);
    fclose(fp);
    if (rc) {
        free(ev);
        return rc;
    }
    if (n) qsort(ev, (size_t)n, sizeof *ev, cmp_event); /* an empty script has ev NULL: qsort's is nonnull */
    *out = ev;
    *count = n;
    return 0;
}

static Uint32 ev_time_type; /* an SDL user event: set the animation time */

/* Pushes frame `frame`'s script events into SDL's queue, so that replay and
 * live input meet in one handler. */
static void script_push(const script_event *ev, int n, int *next, long frame)
{
    for (; *next < n && ev[*next].frame <= frame; (*next)++) {
        const script_event *e = &ev[*next];
        if (e->frame < frame) continue;
        SDL_Event s;
        memset(&s, 0, sizeof s);
        switch (e->kind) {
        case EV_KEY:
            s.type = SDL_KEYDOWN;
            s.key.state = SDL_PRESSED;
            s.key.keysym.sym = e->key;
            s.key.keysym.scancode = SDL_GetScancodeFromKey(e->key);
            break;
        case EV_DRAG:
            s.type = SDL_MOUSEMOTION;
            s.motion.state = SDL_BUTTON_LMASK;
            s.motion.xrel = e->dx, s.motion.yrel = e->dy;
            break;
        case EV_WHEEL:
            s.type = SDL_MOUSEWHEEL;
            s.wheel.y = e->dy;
            s.wheel.direction = SDL_MOUSEWHEEL_NORMAL;
            break;
        case EV_TIME:
            s.type = ev_time_type;
            s.user.code = (Sint32)(e - ev);
            break;
        }
        SDL_PushEvent(&s);
    }
}

/* Drains SDL's queue into the view; drag and wheel are summed and applied
 * at the end, once per frame, and written to the record file if any. */
static void view_events(view *v, const script_event *ev, FILE *rec)
{
    SDL_Event e;
    int dx = 0, dy = 0, wheel = 0;
    char name[64];
    while (SDL_PollEvent(&e)) {
        if (e.type == SDL_QUIT) v->quit = 1;
        else if (e.type == SDL_KEYDOWN) {
            SDL_Keycode k = key_normal(e.key.keysym.sym);
            if (!key_known(k)) continue;
            if (rec) {
                key_name(k, name, sizeof name);
                fprintf(rec, "%ld key %s\n", v->frame, name);
            }
            view_key(v, k);
        } else if (e.type == SDL_MOUSEMOTION && (e.motion.state & SDL_BUTTON_LMASK)) {
            dx += e.motion.xrel, dy += e.motion.yrel;
        } else if (e.type == SDL_MOUSEWHEEL) {
            wheel += e.wheel.direction == SDL_MOUSEWHEEL_FLIPPED ? -e.wheel.y : e.wheel.y;
        } else if (e.type == ev_time_type && ev) {
            scene_state *ss = &v->ss[v->cur], before = *ss;
            ss->time = ss->tbase = ev[e.user.code].t;
            ss->tsteps = 0;
            view_commit(v, &before, "time set");
        }
    }
    if (dx || dy) {
        if (rec) fprintf(rec, "%ld drag %d %d\n", v->frame, dx, dy);
        view_drag(v, dx, dy);
    }
    if (wheel) {
        if (rec) fprintf(rec, "%ld wheel %d\n", v->frame, wheel);
        view_zoom(v, wheel);
    }
}

/* Time moves on for an animated scene unless paused. */
static void view_advance(view *v, double dt)
{
    if (v->paused || !is_animated(&v->s) || dt <= 0) return;
    scene_state *ss = &v->ss[v->cur];
    if (v->headless) {
        /* frame k at t0 + k / 30 to the bit, as alf-render --frames renders it */
        ss->tsteps++;
        ss->time = ss->tbase + ss->tsteps / 30.0;
    } else {
        ss->time += dt;
        ss->tbase = ss->time, ss->tsteps = 0;
    }
    v->s.time = ss->time;
    v->dirty = 1;
}

/* --------------------------------------------------------------- window */

typedef struct window {
    SDL_Window *win;
    SDL_Renderer *ren;
    SDL_Texture *tex;
    TTF_Font *font;
    int ww, wh;
} window;

static int window_open(window *wd, int w, int h, int scale)
{
    memset(wd, 0, sizeof *wd);
    wd->ww = w * scale, wd->wh = h * scale;
    SDL_SetHint(SDL_HINT_RENDER_SCALE_QUALITY, "nearest");
    wd->win = SDL_CreateWindow("alf-view", SDL_WINDOWPOS_CENTERED, SDL_WINDOWPOS_CENTERED, wd->ww, wd->wh,
                               SDL_WINDOW_SHOWN);
    if (!wd->win) return fprintf(stderr, "alf-view: SDL_CreateWindow: %s\n", SDL_GetError()), 0;
    wd->ren = SDL_CreateRenderer(wd->win, -1, 0);
    if (!wd->ren) return fprintf(stderr, "alf-view: SDL_CreateRenderer: %s\n", SDL_GetError()), 0;
    wd->tex = SDL_CreateTexture(wd->ren, SDL_PIXELFORMAT_RGB24, SDL_TEXTUREACCESS_STREAMING, w, h);
    if (!wd->tex) return fprintf(stderr, "alf-view: SDL_CreateTexture: %s\n", SDL_GetError()), 0;
    if (TTF_Init() == 0) wd->font = TTF_OpenFont(FONT_PATH, 13);
    if (!wd->font) fprintf(stderr, "alf-view: no overlay: cannot open %s: %s\n", FONT_PATH, TTF_GetError());
    SDL_SetRenderDrawBlendMode(wd->ren, SDL_BLENDMODE_BLEND);
    return 1;
}

static void window_close(window *wd)
{
    if (wd->font) TTF_CloseFont(wd->font);
    if (TTF_WasInit()) TTF_Quit();
    if (wd->tex) SDL_DestroyTexture(wd->tex);
    if (wd->ren) SDL_DestroyRenderer(wd->ren);
    if (wd->win) SDL_DestroyWindow(wd->win);
}

static void window_upload(window *wd, const eng_image *img)
{
    void *px;
    int pitch;
    if (SDL_LockTexture(wd->tex, NULL, &px, &pitch)) return;
    for (int j = 0; j < img->h; j++)
        memcpy((uint8_t *)px + (size_t)j * pitch, img->pixels + (size_t)j * img->stride, (size_t)img->w * 3);
    SDL_UnlockTexture(wd->tex);
}

/* Lines of text on a translucent panel; returns the panel's bottom. */
static int window_text(window *wd, const char *const *lines, int n, int x, int y)
{
    if (!wd->font || n == 0) return y;
    int lh = TTF_FontLineSkip(wd->font), wmax = 0;
    for (int i = 0; i < n; i++) {
        int tw = 0, th = 0;
        TTF_SizeUTF8(wd->font, *lines[i] ? lines[i] : " ", &tw, &th);
        if (tw > wmax) wmax = tw;
    }
    SDL_Rect bg = {x, y, wmax + 8, n * lh + 6};
    SDL_SetRenderDrawColor(wd->ren, 0, 0, 0, 170);
    SDL_RenderFillRect(wd->ren, &bg);
    SDL_Color white = {235, 235, 235, 255};
    for (int i = 0; i < n; i++) {
        if (!*lines[i]) continue;
        SDL_Surface *sf = TTF_RenderUTF8_Blended(wd->font, lines[i], white);
        if (!sf) continue;
        SDL_Texture *t = SDL_CreateTextureFromSurface(wd->ren, sf);
        if (t) {
            SDL_Rect d = {x + 4, y + 3 + i * lh, sf->w, sf->h};
            SDL_RenderCopy(wd->ren, t, NULL, &d);
            SDL_DestroyTexture(t);
        }
        SDL_FreeSurface(sf);
    }
    return y + bg.h;
}

static void window_draw(window *wd, const view *v)
{
    SDL_RenderClear(wd->ren);
    SDL_RenderCopy(wd->ren, wd->tex, NULL, NULL);
    char lines[8][STATUS_LEN];
    const char *lp[8];
    int n = status_lines(v, lines, 8);
    for (int i = 0; i < n; i++) lp[i] = lines[i];
    int y = window_text(wd, lp, n, 4, 4);
    if (v->help) window_text(wd, key_help, (int)(sizeof key_help / sizeof *key_help), 4, y + 4);
}

/* The window as drawn, overlay included, to a PNG. */
static int window_shot(window *wd, const char *path)
{
    int w, h;
    eng_image *img;
    eng_error e;
    if (SDL_GetRendererOutputSize(wd->ren, &w, &h) || eng_image_create(w, h, 3, &img, &e)) {
        fprintf(stderr, "alf-view: screenshot: %s\n", SDL_GetError());
        return 0;
    }
    int ok = SDL_RenderReadPixels(wd->ren, NULL, SDL_PIXELFORMAT_RGB24, img->pixels, img->stride) == 0;
    if (!ok) fprintf(stderr, "alf-view: SDL_RenderReadPixels: %s\n", SDL_GetError());
    else if (eng_image_write_png(img, path, &e)) {
        fprintf(stderr, "alf-view: %s\n", e.msg);
        ok = 0;
    }
    eng_image_destroy(img);
    return ok;
}

/* ----------------------------------------------------------------- main */

typedef struct options {
    const char *scene, *script, *record, *dump_dir, *shot;
    int headless, scale;
    long frames, shot_after;
    int scene_flags, have_budget, have_after;
    eng_scene_overrides ov; /* for the first scene */
} options;

/* One line per frame on stdout: the overlay's lines joined. */
static void print_status(const view *v)
{
    char lines[8][STATUS_LEN];
    int n = status_lines(v, lines, 8);
    printf("frame %04ld: %s%s", v->frame, v->stepped ? "" : "(unchanged) ", lines[0]);
    for (int i = 1; i < n; i++) printf(" | %s", lines[i]);
    printf("\n");
}

static int run_headless(view *v, const options *o, const script_event *ev, int nev)
{
    int next = 0;
    char path[4200];
    eng_error e;
    for (v->frame = 0; v->frame < o->frames && !v->quit; v->frame++) {
        double t0 = now_ms();
        /* time first, so that a script's `time S` holds for its frame */
        if (v->frame > 0) view_advance(v, HEADLESS_DT);
        script_push(ev, nev, &next, v->frame);
        view_events(v, ev, NULL);
        if (v->quit) break;
        v->stepped = 0;
        if ((v->dirty || !v->st.converged) && view_update(v, &e)) {
            fprintf(stderr, "alf-view: frame %ld: %s%s\n", v->frame, e.msg, e.code == ENG_ERR_ALLOC ? memory_tail(v) : "");
            return e.code == ENG_ERR_ALLOC ? 2 : 1;
        }
        if (o->dump_dir) {
            snprintf(path, sizeof path, "%s/frame%04ld.png", o->dump_dir, v->frame);
            if (eng_image_write_png(v->f->png, path, &e)) {
                fprintf(stderr, "alf-view: %s\n", e.msg);
                return 1;
            }
        }
        v->frame_ms = now_ms() - t0;
        print_status(v);
        v->msg[0] = 0;
    }
    fflush(stdout);
    return 0;
}

static int run_window(view *v, const options *o, const script_event *ev, int nev, FILE *rec)
{
    window wd;
    int scale = o->scale;
    if (scale <= 0) scale = 512 / (v->w > v->h ? v->w : v->h) > 1 ? 512 / (v->w > v->h ? v->w : v->h) : 1;
    if (!window_open(&wd, v->w, v->h, scale)) {
        window_close(&wd);
        return 1;
    }
    int next = 0, rc = 0;
    double t_prev = now_ms();
    eng_error e;
    for (v->frame = 0; !v->quit; v->frame++) {
        double t0 = now_ms(), wait = 0;
        view_advance(v, fmin(1.0, (t0 - t_prev) * 1e-3)); /* real time, but not a stall's jump */
        t_prev = t0;
        script_push(ev, nev, &next, v->frame);
        view_events(v, ev, rec);
        if (v->quit) break;
        v->stepped = 0;
        if (v->dirty || !v->st.converged) {
            if (view_update(v, &e)) {
                fprintf(stderr, "alf-view: frame %ld: %s%s\n", v->frame, e.msg,
                        e.code == ENG_ERR_ALLOC ? memory_tail(v) : "");
                rc = e.code == ENG_ERR_ALLOC ? 2 : 1;
                break;
            }
            window_upload(&wd, v->f->png);
        } else {
            /* idle; not SDL_WaitEventTimeout(NULL, ...), which leaves SDL's poll
             * sentinel queued ahead of the next frame's pushed script events */
            double w0 = now_ms();
            SDL_Delay(10);
            wait = now_ms() - w0;
        }
        window_draw(&wd, v);
        int last = o->frames > 0 && v->frame + 1 >= o->frames;
        if (o->shot && v->frame + 1 == o->shot_after) {
            if (!window_shot(&wd, o->shot)) rc = 1;
            last = 1;
        }
        if (v->shot_request) {
            char name[64];
            snprintf(name, sizeof name, "alf-view-%04ld.png", v->frame);
            if (window_shot(&wd, name)) snprintf(v->msg, sizeof v->msg, "wrote %s", name);
            v->shot_request = 0;
        }
        SDL_RenderPresent(wd.ren);
        double ms = now_ms() - t0 - wait;
        if (v->stepped) {
            double rest = ms - v->step_ms - v->inset_ms; /* the inset, a one-off, stays out of the budget */
            v->over_ms = v->over_ms > 0 ? 0.7 * v->over_ms + 0.3 * rest : rest;
            v->frame_ms = ms;
            if (v->verbose)
                print_status(v), printf("     step %.1f ms (G-buffer %.1f), inset %.1f ms, rest %.1f ms\n", v->step_ms,
                                        v->f->ms_gbuffer, v->inset_ms, rest);
        }
        if (last) break;
    }
    window_close(&wd);
    return rc;
}

/* What the command line fills in. */
typedef struct args {
    view *v;
    options *o;
} args;

/* A flag of alf-view's own that takes a value: 1, or 0 after a message. */
static int parse_flag(void *ctx, const char *f, const char *val)
{
    view *v = ((args *)ctx)->v;
    options *o = ((args *)ctx)->o;
    long x;
    int m;
    if (!strcmp(f, "--res")) return cli_res(prog, val, 4096, &v->w, &v->h);
    if (!strcmp(f, "--scale")) {
        if (!cli_whole(prog, f, val, 1, 16, &x)) return 0;
        o->scale = (int)x;
    } else if (!strcmp(f, "--budget-ms")) return cli_num(prog, f, val, 1, 10000, &v->target_ms);
    else if (!strcmp(f, "--budget-samples")) {
        o->have_budget = 1;
        return cli_whole(prog, f, val, 0, 100000000, &v->fixed_budget);
    } else if (!strcmp(f, "--method")) {
        if (!cli_method(prog, val, &m)) return 0;
        v->method = (alf_method)m;
    } else if (!strcmp(f, "--frames")) return cli_whole(prog, f, val, 1, 10000000, &o->frames);
    else if (!strcmp(f, "--screenshot")) {
        if (!cli_ends_with(val, ".png")) return !cli_fail(prog, "--screenshot '%s' must name a .png file", val);
        o->shot = val;
    } else if (!strcmp(f, "--screenshot-after")) {
        o->have_after = 1;
        return cli_whole(prog, f, val, 1, 10000000, &o->shot_after);
    } else if (!strcmp(f, "--script")) o->script = val;
    else if (!strcmp(f, "--record")) o->record = val;
    else if (!strcmp(f, "--dump-dir")) o->dump_dir = val;
    else if (!strcmp(f, "--max-memory")) return cli_max_memory(prog, f, val, &v->max_mb);
    else return !cli_fail(prog, "unknown flag '%s' (see --help)", f);
    return 1;
}

/* The flags that only make sense together, and the headless budget: -1 if
 * they fit, else 2. */
static int check_args(view *v, options *o)
{
    if (!o->scene) o->scene = "young";
    v->headless = o->headless;
    if (o->headless) {
        if (!o->frames) return cli_fail(prog, "--headless needs --frames N");
        if (o->shot) return cli_fail(prog, "--screenshot needs a window; in --headless use --dump-dir (got '%s')", o->shot);
        if (o->record) return cli_fail(prog, "--record needs a window (got '%s')", o->record);
        if (!o->have_budget) v->fixed_budget = 0; /* one level per frame: never milliseconds */
    } else if (o->dump_dir) {
        return cli_fail(prog, "--dump-dir goes with --headless (got '%s')", o->dump_dir);
    }
    if (o->have_after && !o->shot) return cli_fail(prog, "--screenshot-after needs --screenshot FILE.png");
    if (o->shot && o->frames && o->shot_after > o->frames)
        return cli_fail(prog, "--screenshot-after is beyond --frames (quit first): no screenshot would be taken");
    return -1;
}

static int toggle(void *ctx, const char *f)
{
    args *a = ctx;
    if (!strcmp(f, "--headless")) a->o->headless = 1;
    else if (!strcmp(f, "--no-temporal")) a->v->temporal = 0;
    else if (!strcmp(f, "--progressive")) a->v->no_exact = 1;
    else if (!strcmp(f, "--verbose")) a->v->verbose = 1;
    else return 0;
    return 1;
}

/* Reads the command line into *v and *o: -1 when main goes on, else the
 * exit status (0 after --help, 2 after a message). */
static int parse_args(int argc, char **argv, view *v, options *o)
{
    args a = {v, o};
    const cli_spec spec = {.prog = prog, .usage = usage, .scene = &o->scene, .ov = &o->ov,
                           .scene_flags = &o->scene_flags, .toggle = toggle, .flag = parse_flag, .ctx = &a};
    int rc = cli_args(&spec, argc, argv);
    return rc >= 0 ? rc : check_args(v, o);
}

int main(int argc, char **argv)
{
    options o = {.shot_after = 10};
    eng_scene_overrides_init(&o.ov);
    /* static, not calloc'd: main's early returns (a bad flag, --help) leaked
     * it (LeakSanitizer under fuzzing, issue 13) */
    static view vs;
    view *v = &vs;
    memset(v, 0, sizeof *v);
    v->w = v->h = 256; /* shown at 2x: the finest level of 512x512 takes seconds */
    v->method = ALF_METHOD_SEPARABLE;
    v->temporal = 1;
    v->fixed_budget = -1;
    v->target_ms = 33;
    int rc = parse_args(argc, argv, v, &o);
    if (rc >= 0) return rc;

    eng_error e = {0};
    eng_scene_overrides none;
    eng_scene_overrides_init(&none);
    for (int i = 0; i <= FILE_SCENE; i++) state_reset(&v->ss[i], &none);
    int cur = -1;
    if (cli_ends_with(o.scene, ".json")) {
        if (o.scene_flags)
            return cli_fail(prog, "scene overrides go with built-in scenes; edit the file '%s' instead", o.scene);
        if (eng_scene_load(o.scene, &v->file_scene, &e)) return cli_fail(prog, "%s", e.msg);
        v->file = o.scene;
        cur = FILE_SCENE;
    } else {
        for (int i = 0; i < NBUILTIN; i++)
            if (!strcmp(o.scene, eng_scene_names[i])) cur = i;
        if (cur < 0)
            return cli_fail(prog, "unknown scene '%s' (young, aperture, box, wavy, lens, fabric or FILE.json)", o.scene);
        state_reset(&v->ss[cur], &o.ov);
    }
    v->cur = cur;
    if (view_build(v, cur, &v->s, &e)) return cli_fail(prog, "%s", e.msg);
    v->dirty = v->new_accum = 1;

    if (o.headless) SDL_setenv("SDL_VIDEODRIVER", "dummy", 1);
    if (SDL_Init(SDL_INIT_VIDEO)) {
        fprintf(stderr, "alf-view: SDL_Init: %s\n", SDL_GetError());
        return 1;
    }
    ev_time_type = SDL_RegisterEvents(1);
    script_event *ev = NULL;
    int nev = 0;
    if (o.script && (rc = script_load(o.script, &ev, &nev))) {
        SDL_Quit();
        return rc;
    }
    if (o.dump_dir && mkdir(o.dump_dir, 0777) && errno != EEXIST) {
        fprintf(stderr, "alf-view: --dump-dir '%s': %s\n", o.dump_dir, strerror(errno));
        free(ev);
        SDL_Quit();
        return 2;
    }
    FILE *rec = NULL;
    if (o.record) {
        if (!(rec = fopen(o.record, "w"))) {
            fprintf(stderr, "alf-view: --record '%s': %s\n", o.record, strerror(errno));
            free(ev);
            SDL_Quit();
            return 2;
        }
        fprintf(rec, "# alf-view script recorded from %s (format: alf-view --help)\n", o.scene);
    }
    rc = o.headless ? run_headless(v, &o, ev, nev) : run_window(v, &o, ev, nev, rec);
    if (rec && fclose(rec)) {
        fprintf(stderr, "alf-view: --record '%s': write failed\n", o.record);
        rc = 1;
    }
    free(ev);
    eng_accum_destroy(v->acc);
    eng_frame_destroy(v->f);
    SDL_Quit();
    return rc;
}
