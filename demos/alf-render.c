/* alf-render - headless frame dumps of the built-in scenes or a scene file.
 * Everything on the command line is checked before any rendering starts, and
 * an output file is either complete or absent. */
#include "eng_scene.h"
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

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
          "  --res WxH               resolution (default 512x512)\n"
          "  --frames N              render N frames of the animation (time step 1/30 s)\n"
          "  --out-pattern PAT       printf pattern for frame files, e.g. 'f%04d.png'\n"
          "  --explain               print the planner's choices and reasons\n"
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
          "Scene overrides (built-in scenes):\n"
          "  --slit-width MM --separation MM   young, wavy (two slits along x)\n"
          "  --distance MM           young, aperture, wavy: occluder to screen\n"
          "  --wavelength NM         monochrome wavelength\n"
          "  --white                 white light over 380-780 nm; the planner picks the count\n"
          "                          (colour test against 31 wavelengths, dE <= 2.3)\n"
          "  --wavelengths N         fix the count for white light (2..64)\n"
          "  --screen MM             young, aperture: side of the square screen; lens: sensor width\n"
          "  --width MM              aperture, box: aperture width\n"
          "  --fnumber N             lens (f = 18 mm)\n"
          "  --pitch MM --duty D     fabric: grating pitch and duty cycle\n"
          "  --light POLAR,AZIMUTH   box: the distant source's direction\n"
          "  --time S                wavy: animation time\n"
          "Exit status: 0 on success, 2 on bad flags or a bad scene file (no file written).\n",
          f);
}

static int bad(const char *fmt, const char *a)
{
    fputs("alf-render: ", stderr);
    fprintf(stderr, fmt, a);
    fputs("\n", stderr);
    return 2;
}

static int num(const char *flag, const char *s, double lo, double hi, double *out)
{
    char *end;
    errno = 0;
    double v = s ? strtod(s, &end) : NAN;
    if (!s || errno || end == s || *end || !isfinite(v) || v < lo || v > hi) {
        fprintf(stderr, "alf-render: %s needs a number in [%g, %g], got '%s'\n", flag, lo, hi, s ? s : "(nothing)");
        return 0;
    }
    *out = v;
    return 1;
}

static int ends_with(const char *s, const char *suf)
{
    size_t n = strlen(s), m = strlen(suf);
    return n >= m && !strcmp(s + n - m, suf);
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

int main(int argc, char **argv)
{
    const char *scene_arg = NULL, *out = NULL, *pfm = NULL, *pattern = NULL;
    int w = 0, h = 0, frames = 1, method = -1, samples = -1, explain = 0, tonemap = -1, scene_flags = 0, levels = -1;
    double exposure = -1, tol = -1, log_range = -1;
    eng_scene_overrides ov;
    eng_scene_overrides_init(&ov);

    for (int i = 1; i < argc; i++) {
        const char *f = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        double x;
        if (!strcmp(f, "--help") || !strcmp(f, "-h")) {
            usage(stdout);
            return 0;
        }
        if (f[0] != '-') {
            if (scene_arg) return bad("more than one scene given ('%s')", f);
            scene_arg = f;
            continue;
        }
        if (!strcmp(f, "--white")) {
            ov.white = 1, scene_flags = 1;
            continue;
        }
        if (!strcmp(f, "--explain")) {
            explain = 1;
            continue;
        }
        if (!v) return bad("%s needs a value", f);
        i++;
        if (!strcmp(f, "-o") || !strcmp(f, "--output")) out = v;
        else if (!strcmp(f, "--pfm")) pfm = v;
        else if (!strcmp(f, "--out-pattern")) pattern = v;
        else if (!strcmp(f, "--res")) {
            char extra;
            if (sscanf(v, "%dx%d%c", &w, &h, &extra) != 2 || w < 1 || h < 1 || w > ENG_MAX_DIM || h > ENG_MAX_DIM)
                return bad("--res must be WxH with each side in 1..16384, got '%s'", v);
        } else if (!strcmp(f, "--frames")) {
            if (!num(f, v, 1, 100000, &x)) return 2;
            if (x != floor(x)) return bad("--frames must be a whole number, got '%s'", v);
            frames = (int)x;
        } else if (!strcmp(f, "--method")) {
            if ((method = alf_method_parse(v)) < 0) return bad("--method must be brute, separable or table, got '%s'", v);
        } else if (!strcmp(f, "--samples")) {
            if (!strcmp(v, "auto")) samples = 0;
            else if (!num(f, v, 1, 1e7, &x)) return 2;
            else if (x != floor(x)) return bad("--samples must be auto or a whole number, got '%s'", v);
            else samples = (int)x;
        } else if (!strcmp(f, "--levels")) {
            if (!num(f, v, 1, 8, &x)) return 2;
            if (x != floor(x)) return bad("--levels must be a whole number in 1..8, got '%s'", v);
            levels = (int)x;
        } else if (!strcmp(f, "--tol")) {
            if (!num(f, v, 1e-12, 0.5, &tol)) return 2;
        } else if (!strcmp(f, "--exposure")) {
            if (!num(f, v, 1e-30, 1e30, &exposure)) return 2;
        } else if (!strcmp(f, "--tonemap")) {
            if (!strcmp(v, "exposure")) tonemap = ENG_TONE_EXPOSURE;
            else if (!strcmp(v, "log")) tonemap = ENG_TONE_LOG;
            else return bad("--tonemap must be exposure or log, got '%s'", v);
        } else if (!strcmp(f, "--log-range")) {
            if (!num(f, v, 0.1, 20, &log_range)) return 2;
        } else {
            scene_flags = 1;
            if (!strcmp(f, "--slit-width")) { if (!num(f, v, 1e-6, 1e3, &ov.slit_width_mm)) return 2; }
            else if (!strcmp(f, "--separation")) { if (!num(f, v, 1e-6, 1e3, &ov.separation_mm)) return 2; }
            else if (!strcmp(f, "--distance")) { if (!num(f, v, 1e-3, 1e8, &ov.distance_mm)) return 2; }
            else if (!strcmp(f, "--wavelength")) { if (!num(f, v, 100, 3000, &ov.wavelength_nm)) return 2; }
            else if (!strcmp(f, "--screen")) { if (!num(f, v, 1e-6, 1e6, &ov.screen_mm)) return 2; }
            else if (!strcmp(f, "--width")) { if (!num(f, v, 1e-6, 1e3, &ov.width_mm)) return 2; }
            else if (!strcmp(f, "--fnumber")) { if (!num(f, v, 0.5, 1000, &ov.fnumber)) return 2; }
            else if (!strcmp(f, "--pitch")) { if (!num(f, v, 1e-5, 100, &ov.pitch_mm)) return 2; }
            else if (!strcmp(f, "--duty")) {
                if (!num(f, v, 0, 1, &ov.duty)) return 2;
                if (ov.duty <= 0) return bad("--duty must be in (0, 1], got '%s'", v);
            } else if (!strcmp(f, "--time")) {
                if (!num(f, v, -1e6, 1e6, &ov.time)) return 2;
                ov.have_time = 1;
            } else if (!strcmp(f, "--wavelengths")) {
                if (!num(f, v, 2, ALF_MAX_WAVELENGTHS, &x)) return 2;
                if (x != floor(x)) return bad("--wavelengths must be a whole number in 2..64, got '%s'", v);
                ov.wavelengths = (int)x;
            } else if (!strcmp(f, "--light")) {
                char extra;
                if (sscanf(v, "%lf,%lf%c", &ov.light_deg[0], &ov.light_deg[1], &extra) != 2 ||
                    !isfinite(ov.light_deg[0]) || !isfinite(ov.light_deg[1]) || fabs(ov.light_deg[0]) >= 80)
                    return bad("--light must be POLAR,AZIMUTH in degrees with |POLAR| < 80, got '%s'", v);
                ov.have_light = 1;
            } else {
                return bad("unknown flag '%s' (see --help)", f);
            }
        }
    }
    if (!scene_arg) return bad("no scene given (%s)", "young, aperture, box, wavy, lens, fabric or FILE.json");
    if (frames > 1 && !pattern) return bad("--frames %s needs --out-pattern 'f%%04d.png'", "N > 1");
    if (frames == 1 && !out && !pattern) return bad("no output: give -o out.png%s", "");
    if (pattern && !pattern_ok(pattern)) return bad("--out-pattern '%s' must hold exactly one %%d conversion", pattern);
    if (out && !ends_with(out, ".png")) return bad("-o '%s' must name a .png file", out);
    if (pfm && !ends_with(pfm, ".pfm")) return bad("--pfm '%s' must name a .pfm file", pfm);
    if (pfm && frames > 1) return bad("--pfm writes one frame; use it without --frames (got %s)", "--frames");

    eng_scene s;
    eng_error e;
    eng_result r;
    if (ends_with(scene_arg, ".json")) {
        if (scene_flags) return bad("scene overrides go with built-in scenes; edit the file '%s' instead", scene_arg);
        r = eng_scene_load(scene_arg, &s, &e);
    } else {
        r = eng_scene_builtin(scene_arg, &ov, &s, &e);
    }
    if (r) {
        fprintf(stderr, "alf-render: %s\n", e.msg);
        return 2;
    }
    if (w) s.render.w = w, s.render.h = h;
    if (method >= 0) s.render.method = (alf_method)method;
    if (samples >= 0) s.render.samples = samples;
    if (tol > 0) s.render.tol = tol;
    if (levels > 0) s.render.levels = levels;
    if (exposure > 0) s.render.exposure = exposure;
    if (tonemap >= 0) s.render.tonemap = (eng_tonemap)tonemap;
    if (log_range > 0) s.render.log_range = log_range;
    if ((r = eng_scene_check(&s, &e))) {
        fprintf(stderr, "alf-render: %s\n", e.msg);
        return 2;
    }

    /* White light without a count: the planner's colour test picks it. */
    alf_spectrum_choice wl;
    if ((r = eng_scene_plan_wavelengths(&s, 0, &wl, &e))) {
        fprintf(stderr, "alf-render: %s\n", e.msg);
        return 2;
    }

    eng_frame *fr;
    if (eng_frame_create(s.render.w, s.render.h, s.spectrum.n, &fr, &e)) {
        fprintf(stderr, "alf-render: %s\n", e.msg);
        return 1;
    }
    int tty = isatty(2);
    double t0 = s.time, az0 = s.source.pos[0];
    (void)az0;
    for (int k = 0; k < frames; k++) {
        eng_scene sk = s;
        sk.time = t0 + k / 30.0;
        if (eng_frame_render(&sk, fr, &e)) {
            fprintf(stderr, "alf-render: %s\n", e.msg);
            eng_frame_destroy(fr);
            return 2;
        }
        char name[4096];
        const char *png = out;
        if (pattern) {
            snprintf(name, sizeof name, pattern, k);
            png = name;
        }
        if (eng_image_write_png(fr->png, png, &e)) {
            fprintf(stderr, "alf-render: %s\n", e.msg);
            eng_frame_destroy(fr);
            return 1;
        }
        if (pfm && eng_frame_write_pfm(fr, pfm, &e)) {
            remove(png); /* both or neither */
            fprintf(stderr, "alf-render: %s\n", e.msg);
            eng_frame_destroy(fr);
            return 1;
        }
        printf("frame %d: %s\n", k, fr->summary);
        if (explain) explain_frame(&s, &wl, fr, k);
        fflush(stdout);
        if (tty && frames > 1) {
            int bar = 40 * (k + 1) / frames;
            fprintf(stderr, "\r[%.*s%*s] %d/%d", bar, "########################################", 40 - bar, "", k + 1,
                    frames);
            if (k + 1 == frames) fputc('\n', stderr);
        }
    }
    eng_frame_destroy(fr);
    return 0;
}
