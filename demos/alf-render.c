/* alf-render - headless frame dumps of the built-in scenes or a scene file.
 * Everything on the command line is checked before any rendering starts, and
 * an output file is either complete or absent. */
#include "cli.h"
#include "eng_scene.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char prog[] = "alf-render";

static void usage(FILE *f)
{
    fputs("usage: alf-render SCENE|FILE.json [overrides] -o out.png [--pfm out.pfm] [--res WxH]\n"
          "                  [--method brute|separable|table] [--samples auto|N]\n"
          "                  [--frames N --out-pattern 'f%04d.png']\n"
          "\n"
          "Scenes: young, aperture, box, wavy, lens, fabric (physics.md section 8), or a scene\n"
          "file (assets/scenes/README.md). Lengths in mm, wavelengths in nm, angles in degrees.\n"
          "\n"
          "Output:\n"
          "  -o, --output FILE       PNG (tone-mapped, sRGB)\n"
          "  --pfm FILE              raw linear PFM: 'Pf' irradiance for one wavelength (point\n"
          "                          samples at pixel centres), else 'PF' linear sRGB\n"
          "  --exr FILE              linear OpenEXR, 32-bit float: Y irradiance for one wavelength,\n"
          "                          else RGB linear sRGB (the PFM's numbers)\n"
          "  --res WxH               resolution (default 512x512)\n"
          "  --inset on|off          the PNG's inset: the lit spot seen head-on by a second camera,\n"
          "                          a third of the width, its own auto exposure (default: the\n"
          "                          scene's; on for box); the PFM and EXR keep the main view\n"
          "  --inset-pfm FILE        the inset's raw PFM, as --pfm (needs the inset)\n"
          "  --frames N              render N frames of the animation (time step 1/30 s)\n"
          "  --out-pattern PAT       printf pattern for frame files, e.g. 'f%04d.png'\n"
          "  --explain               print the planner's choices and reasons\n"
          "  --quiet                 no progress on stderr (shown for work over a second: the colour\n"
          "                          test, the planner - with its estimate first - and the frames)\n"
          CLI_MAX_MEMORY_HELP
          "Gather:\n"
          "  --method M              brute (the paper's 2D loop), separable, table (default)\n"
          "  --samples auto|N        occluder samples per axis (default: the planner's)\n"
          "  --tol T                 planner's target error relative to peak (default 1e-4)\n"
          "  --levels L              progressive levels of the gather (samples rounded to 3^(L-1));\n"
          "                          with --method separable equals alf-view's converged frame at L\n"
          "Tone:\n"
          "  --exposure E            linear multiplier (default: auto, peak to white)\n"
          "  --tonemap exposure|log  log: the paper's log intensity\n"
          "  --log-range D           decades shown by the log tone map (default 4)\n"
          "Scene overrides (built-in scenes):\n",
          f);
    cli_override_help(f);
    fputs("Exit status: 0 on success, 2 on bad flags, a bad scene file or a render over the memory cap,\n"
          "1 when a file cannot be written (no file written in each case); 130 or 143 when SIGINT or\n"
          "SIGTERM stopped it, planning or rendering, within a second (frames finished before stay,\n"
          "the one under way is not written).\n", f);
}

/* A pattern must hold exactly one integer conversion. */
static int pattern_ok(const char *p)
{
    int conv = 0;
    for (const char *c = p; *c; c++) {
        if (*c != '%') continue;
        if (c[1] == '%') {
            c++;
            continue;
        }
        c++;
        while (*c >= '0' && *c <= '9') c++;
        if (*c != 'd') return 0;
        conv++;
    }
    return conv == 1;
}

/* --explain: each choice the planner made for this frame, and why. */
static void explain_frame(const eng_scene *s, const alf_spectrum_choice *wl, const eng_frame *f, int k)
{
    if (k == 0) {
        printf("  wavelengths: %s\n", wl->reason);
        if (wl->ntried) {
            printf("  colour test: worst CIE76 Delta E against %d wavelengths over %d probes:", wl->reference_n, wl->probes);
            for (int q = 0; q < wl->ntried; q++) printf("%s %d: %.2f", q ? "," : "", wl->tried[q], wl->delta_e[q]);
            printf(" (threshold %.2g; 7 against %d: %.2f)\n", wl->max_delta_e, wl->reference_n, wl->delta_e_7);
        }
    }
    if (k > 0 && f->gathers_planned == 0) {
        printf("  plan: kept from the frame before (%d gathers)\n", f->gathers_reused);
        return;
    }
    printf("  plan: %s\n", f->plan.reason);
    printf("  memory: frame buffers %.4g MB; the first wavelength's gather %.4g MB, under the optics' cap %.4g MB\n",
           eng_scene_bytes(s) / 1048576.0, f->plan.bytes / 1048576.0, f->plan.max_bytes / 1048576.0);
    if (s->shading != ENG_SHADE_SURFACE) {
        printf("  filtering: none; %s\n", s->shading == ENG_SHADE_LENS_EDGE
                                               ? "the lens's edge response is integrated per sensor column"
                                               : "the fabric's far field is sampled per pixel direction");
        return;
    }
    const alf_box *b = &f->receivers;
    if (f->lit)
        printf("  receivers: %ld lit pixels; box X %.4g..%.4g, Y %.4g..%.4g, Z %.4g..%.4g mm%s\n", f->lit,
               b->lo[0] * 1e3, b->hi[0] * 1e3, b->lo[1] * 1e3, b->hi[1] * 1e3, b->lo[2] * 1e3, b->hi[2] * 1e3,
               s->planar_screen ? "" : " (padded and snapped so moving surfaces keep the plan)");
    else
        printf("  receivers: no visible pixel is lit by the occluder\n");
    if (s->render.method == ALF_METHOD_BRUTE)
        printf("  filtering: none (the brute gather is the paper's per-pixel reference)\n");
    else if (f->filtered)
        printf("  filtering: %ld of %ld lit pixels averaged over their footprint, fringes down to %.2g pixel; up to %d x "
               "%d points (a pixel costs %s); the PFM keeps point samples\n",
               f->filtered, f->lit, f->fringe_pixels, f->filter_points[0], f->filter_points[1],
               f->plan.x.table_n > 0 ? "a table look-up each, cap 64" : "a whole gather each, cap 4");
    else if (f->lit)
        printf("  filtering: none needed, every lit pixel resolves its fringes (4 pixels per period or more)\n");
}

typedef struct options {
    const char *scene, *out, *pfm, *exr, *pattern, *inset_pfm;
    int inset;                  /* -1: the scene's, else 0 or 1 */
    int w, h, frames, method, samples, explain, tonemap, scene_flags, levels, quiet;
    double exposure, tol, log_range, max_mb;
    eng_scene_overrides ov;
} options;

/* A flag of alf-render's own that takes a value: 1, or 0 after a message. */
static int parse_flag(void *ctx, const char *f, const char *v)
{
    options *o = ctx;
    long n;
    double x;
    if (!strcmp(f, "-o") || !strcmp(f, "--output")) o->out = v;
    else if (!strcmp(f, "--pfm")) o->pfm = v;
    else if (!strcmp(f, "--exr")) o->exr = v;
    else if (!strcmp(f, "--inset-pfm")) o->inset_pfm = v;
    else if (!strcmp(f, "--inset")) {
        if (!strcmp(v, "on")) o->inset = 1;
        else if (!strcmp(v, "off")) o->inset = 0;
        else return !cli_fail(prog, "--inset must be on or off, got '%s'", v);
    }
    else if (!strcmp(f, "--out-pattern")) o->pattern = v;
    else if (!strcmp(f, "--res")) return cli_res(prog, v, ENG_MAX_DIM, &o->w, &o->h);
    else if (!strcmp(f, "--frames")) {
        if (!cli_whole(prog, f, v, 1, 100000, &n)) return 0;
        o->frames = (int)n;
    } else if (!strcmp(f, "--method")) return cli_method(prog, v, &o->method);
    else if (!strcmp(f, "--samples")) {
        if (!strcmp(v, "auto")) o->samples = 0;
        else if (!cli_num(prog, f, v, 1, 1e7, &x)) return 0;
        else if (x != floor(x)) return !cli_fail(prog, "--samples must be auto or a whole number, got '%s'", v);
        else o->samples = (int)x;
    } else if (!strcmp(f, "--levels")) {
        if (!cli_whole(prog, f, v, 1, 8, &n)) return 0;
        o->levels = (int)n;
    } else if (!strcmp(f, "--tol")) return cli_num(prog, f, v, 1e-12, 0.5, &o->tol);
    else if (!strcmp(f, "--exposure")) return cli_num(prog, f, v, 1e-30, 1e30, &o->exposure);
    else if (!strcmp(f, "--tonemap")) {
        if (!strcmp(v, "exposure")) o->tonemap = ENG_TONE_EXPOSURE;
        else if (!strcmp(v, "log")) o->tonemap = ENG_TONE_LOG;
        else return !cli_fail(prog, "--tonemap must be exposure or log, got '%s'", v);
    } else if (!strcmp(f, "--log-range")) return cli_num(prog, f, v, 0.1, 20, &o->log_range);
    else if (!strcmp(f, "--max-memory")) return cli_max_memory(prog, f, v, &o->max_mb);
    else return !cli_fail(prog, "unknown flag '%s' (see --help)", f);
    return 1;
}

/* The flags that only make sense together: -1 if they do, else 2. */
static int check_args(const options *o)
{
    if (!o->scene) return cli_fail(prog, "no scene given (%s)", "young, aperture, box, wavy, lens, fabric or FILE.json");
    if (o->frames > 1 && !o->pattern) return cli_fail(prog, "--frames N > 1 needs --out-pattern 'f%%04d.png'");
    if (o->frames == 1 && !o->out && !o->pattern) return cli_fail(prog, "no output: give -o out.png");
    if (o->pattern && !pattern_ok(o->pattern))
        return cli_fail(prog, "--out-pattern '%s' must hold exactly one %%d conversion", o->pattern);
    if (o->out && !cli_ends_with(o->out, ".png")) return cli_fail(prog, "-o '%s' must name a .png file", o->out);
    if (o->pfm && !cli_ends_with(o->pfm, ".pfm")) return cli_fail(prog, "--pfm '%s' must name a .pfm file", o->pfm);
    if (o->pfm && o->frames > 1) return cli_fail(prog, "--pfm writes one frame; use it without --frames (got --frames)");
    if (o->exr && !cli_ends_with(o->exr, ".exr")) return cli_fail(prog, "--exr '%s' must name a .exr file", o->exr);
    if (o->exr && o->frames > 1) return cli_fail(prog, "--exr writes one frame; use it without --frames (got --frames)");
    if (o->inset_pfm && !cli_ends_with(o->inset_pfm, ".pfm"))
        return cli_fail(prog, "--inset-pfm '%s' must name a .pfm file", o->inset_pfm);
    if (o->inset_pfm && o->frames > 1)
        return cli_fail(prog, "--inset-pfm writes one frame; use it without --frames (got --frames)");
    if (o->inset_pfm && o->inset == 0) return cli_fail(prog, "--inset-pfm '%s' needs the inset (got --inset off)", o->inset_pfm);
    /* one file each: two outputs on one path would leave only the last */
    const char *paths[4] = {o->out, o->pfm, o->exr, o->inset_pfm}, *flags[4] = {"-o", "--pfm", "--exr", "--inset-pfm"};
    for (int i = 0; i < 4; i++)
        for (int j = i + 1; j < 4; j++)
            if (paths[i] && paths[j] && !strcmp(paths[i], paths[j]))
                return cli_fail(prog, "%s and %s both name '%s': give each output its own file", flags[i], flags[j],
                                paths[i]);
    return -1;
}

static int toggle(void *ctx, const char *f)
{
    options *o = ctx;
    if (!strcmp(f, "--explain")) o->explain = 1;
    else if (!strcmp(f, "--quiet")) o->quiet = 1;
    else return 0;
    return 1;
}

/* Reads the command line into *o: -1 when main goes on, else the exit
 * status (0 after --help, 2 after a message). */
static int parse_args(int argc, char **argv, options *o)
{
    const cli_spec spec = {.prog = prog, .usage = usage, .scene = &o->scene, .ov = &o->ov,
                           .scene_flags = &o->scene_flags, .toggle = toggle, .flag = parse_flag, .ctx = o};
    int rc = cli_args(&spec, argc, argv);
    return rc >= 0 ? rc : check_args(o);
}

/* The scene with the command line's changes, checked: 0, or 2 after a message. */
static int scene_build(const options *o, eng_scene *s)
{
    eng_error e;
    eng_result r;
    if (cli_ends_with(o->scene, ".json")) {
        if (o->scene_flags)
            return cli_fail(prog, "scene overrides go with built-in scenes; edit the file '%s' instead", o->scene);
        r = eng_scene_load(o->scene, s, &e);
    } else {
        r = eng_scene_builtin(o->scene, &o->ov, s, &e);
    }
    if (r) return cli_fail(prog, "%s", e.msg);
    if (o->w) s->render.w = o->w, s->render.h = o->h;
    if (o->method >= 0) s->render.method = (alf_method)o->method;
    if (o->samples >= 0) s->render.samples = o->samples;
    if (o->tol > 0) s->render.tol = o->tol;
    if (o->levels > 0) s->render.levels = o->levels;
    if (o->exposure > 0) s->render.exposure = o->exposure;
    if (o->tonemap >= 0) s->render.tonemap = (eng_tonemap)o->tonemap;
    if (o->log_range > 0) s->render.log_range = o->log_range;
    if (o->inset >= 0) s->render.inset = o->inset;
    if (o->inset_pfm && !s->render.inset)
        return cli_fail(prog, "--inset-pfm '%s': scene %s has no inset (add --inset on)", o->inset_pfm, s->name);
    if (eng_scene_check(s, &e)) return cli_fail(prog, "%s", e.msg);
    return 0;
}

/* Two bars: the rendering's over all frames, the frames before this one
 * and its own share; and a planning stage's (the colour test, a frame's
 * plan), each with its own clock and the planner's estimate. */
typedef struct render_progress {
    cli_progress bar, plan;
    int k, frames, quiet, planning;
    char what[96];
    double stage_s; /* planning's clock when its stage began */
} render_progress;

static int plan_update(render_progress *p, const char *what, double fraction, double eta_s)
{
    if (!p->planning) {
        cli_progress_end(&p->bar); /* its line ends; it shows again when rendering goes on */
        cli_progress_begin(&p->plan, prog, p->quiet);
        p->planning = 1;
    }
    char was[sizeof p->what];
    snprintf(was, sizeof was, "%s", p->what);
    if (p->frames > 1) snprintf(p->what, sizeof p->what, "frame %d of %d, %s", p->k + 1, p->frames, what);
    else snprintf(p->what, sizeof p->what, "%s", what);
    if (strcmp(was, p->what)) { /* a new stage counts its tenths, and its ETA, afresh */
        p->plan.last_decile = -1;
        p->stage_s = cli_progress_elapsed(&p->plan);
    }
    if (eta_s < 0 && fraction > 0) eta_s = (cli_progress_elapsed(&p->plan) - p->stage_s) * (1 - fraction) / fraction;
    p->plan.what = p->what;
    return cli_progress_update(&p->plan, fraction, eta_s);
}

static void plan_end(render_progress *p)
{
    if (p->planning) {
        cli_progress_end(&p->plan);
        p->bar.t0 += cli_progress_elapsed(&p->plan); /* the rendering's clock leaves planning out */
    }
    p->planning = 0;
}

static int on_colour_test(void *user, double fraction, double eta_s, const char *stage)
{
    (void)stage; /* its gathers' stages: the test is the one to show */
    return plan_update(user, "colour test", fraction, eta_s);
}

static int on_progress(void *user, double fraction, double eta_s, const char *stage)
{
    render_progress *p = user;
    if (strcmp(stage, "rendering")) return plan_update(p, stage, fraction, eta_s);
    plan_end(p);
    return cli_progress_update(&p->bar, (p->k + fraction) / p->frames, -1);
}

/* The raw files the flags ask for, all or none: 0, or 1 with e filled and
 * the ones written removed. */
static int write_raw(const options *o, const eng_frame *fr, eng_error *e)
{
    const char *done[3];
    int n = 0, bad = 0;
    if (o->pfm && !(bad = eng_frame_write_pfm(fr, o->pfm, e) != ENG_OK)) done[n++] = o->pfm;
    if (!bad && o->exr && !(bad = eng_frame_write_exr(fr, o->exr, e) != ENG_OK)) done[n++] = o->exr;
    if (!bad && o->inset_pfm) {
        if (!fr->inset_shown) {
            snprintf(e->msg, sizeof e->msg, "--inset-pfm '%s': this frame has no inset (nothing lit to frame, or "
                     "a picture under 24 pixels a side)", o->inset_pfm);
            e->code = ENG_ERR_UNSUPPORTED; /* a frame the flag cannot serve: nothing written, exit 1 */
            bad = 1;
        } else bad = eng_frame_write_pfm(fr->inset, o->inset_pfm, e) != ENG_OK;
    }
    for (int i = 0; bad && i < n; i++) remove(done[i]);
    return bad;
}

/* Renders frame k and writes its files: 0, or the exit status. */
static int render_one(const options *o, const eng_scene *s, const alf_spectrum_choice *wl, eng_frame *fr, int k,
                      render_progress *pr)
{
    eng_error e;
    eng_scene sk = *s;
    sk.time = s->time + k / 30.0;
    pr->k = k;
    eng_result r = eng_frame_render(&sk, fr, &e);
    plan_end(pr);
    if (r) {
        cli_progress_end(&pr->bar);
        if (e.code == ENG_ERR_CANCELLED) return 0; /* the caller reports the signal */
        fprintf(stderr, "alf-render: %s%s\n", e.msg,
                e.code != ENG_ERR_ALLOC ? ""
                : o->max_mb > 0 ? " (the cap: what --max-memory leaves after the frame's buffers)"
                                : " (the cap: what half this machine's memory leaves after the frame's buffers; "
                                  "--max-memory to change it)");
        return 2;
    }
    char name[4096];
    const char *png = o->out;
    if (o->pattern) {
        snprintf(name, sizeof name, o->pattern, k);
        png = name;
    }
    if (eng_image_write_png(fr->png, png, &e)) {
        cli_progress_end(&pr->bar);
        fprintf(stderr, "alf-render: %s\n", e.msg);
        return 1;
    }
    if (write_raw(o, fr, &e)) {
        remove(png); /* all or none */
        cli_progress_end(&pr->bar);
        fprintf(stderr, "alf-render: %s\n", e.msg);
        return 1;
    }
    if (pr->bar.shown && pr->bar.tty) fputc('\r', stderr);
    printf("frame %d: %s\n", k, fr->summary);
    if (o->explain) explain_frame(s, wl, fr, k);
    fflush(stdout);
    return 0;
}

/* The render's memory against the cap, before anything is allocated: the
 * frame's buffers here, and what they leave is the optics' cap
 * (s->render.max_bytes), which their planner checks before it allocates
 * samples and tables. */
static int memory_check(const options *o, eng_scene *s)
{
    double need = eng_scene_bytes(s), cap = cli_memory_cap(o->max_mb);
    s->render.max_bytes = fmax(cap - need, 1.0); /* 0 would be the default: 1 byte refuses any plan */
    if (need <= cap) return 0;
    return cli_fail(prog, "%dx%d at %d wavelengths needs about %.4g MB, over the memory cap of %.4g MB%s", s->render.w,
                    s->render.h, s->spectrum.n, need / 1048576.0, cap / 1048576.0, cli_memory_why(o->max_mb));
}

int main(int argc, char **argv)
{
    options o = {.frames = 1, .inset = -1, .method = -1, .samples = -1, .tonemap = -1, .levels = -1,
                 .exposure = -1, .tol = -1, .log_range = -1};
    eng_scene_overrides_init(&o.ov);
    int rc = parse_args(argc, argv, &o);
    if (rc >= 0) return rc;
    eng_scene s;
    eng_error e;
    if (scene_build(&o, &s) || memory_check(&o, &s)) return 2;
    rc = 0;
    cli_signals_catch();
    render_progress pr = {.frames = o.frames, .quiet = o.quiet};

    /* White light without a count: the planner's colour test picks it. */
    alf_spectrum_choice wl;
    alf_progress test = {on_colour_test, &pr};
    eng_result wr = eng_scene_plan_wavelengths(&s, 0, &test, &wl, &e);
    plan_end(&pr);
    if (wr == ENG_ERR_CANCELLED) {
        fprintf(stderr, "alf-render: stopped by signal %d during the colour test; nothing written\n",
                cli_signal_status() - 128);
        return cli_signal_status();
    }
    if (wr) return cli_fail(prog, "%s", e.msg);
    /* the clock starts with the frames: a quick render after a long colour
     * test shows no burst of tenths */
    cli_progress_begin(&pr.bar, prog, o.quiet);
    if (memory_check(&o, &s)) return 2;
    eng_frame *fr;
    if (eng_frame_create(s.render.w, s.render.h, s.spectrum.n, &fr, &e)) {
        fprintf(stderr, "alf-render: %s\n", e.msg);
        return 1;
    }
    eng_frame_set_progress(fr, on_progress, &pr);
    char what[64];
    for (int k = 0; k < o.frames && !rc && !cli_signal_caught(); k++) {
        snprintf(what, sizeof what, o.frames > 1 ? "frame %d of %d" : "rendering", k + 1, o.frames);
        pr.bar.what = what;
        rc = render_one(&o, &s, &wl, fr, k, &pr);
    }
    cli_progress_end(&pr.bar);
    eng_frame_destroy(fr);
    if (!rc && cli_signal_caught()) {
        fprintf(stderr, "alf-render: stopped by signal %d; the frame under way was not written\n",
                cli_signal_status() - 128);
        return cli_signal_status();
    }
    return rc;
}
