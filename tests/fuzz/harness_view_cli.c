/* harness_view_cli.c - alf-view's command line (demos/alf-view.c) from any
 * bytes: one argument a line, then after an empty line bytes the command
 * line may name as in.json (a scene) or in.txt (a script); run in-process
 * like harness_render_cli.c, with SDL's dummy video driver in both modes (a
 * window opens on no display).
 * Time is bounded where the flags allow what no fuzzer can wait for: --res
 * 8x8 goes first (FUZZ_RES; default 256x256) and a larger --res is lowered
 * to it; --frames and --screenshot-after above 3 become 3, --budget-samples
 * above 1000 becomes 1000, an f-number below 5.6 5.6, a --width past 5 mm
 * 5, --scale above 4
 * (up to the 16 it accepts) becomes 4 and --scale 1 goes first (the default, 512 / max(W, H), makes
 * an 8x8 frame a 512x512 window, whose screenshot's PNG encoding was a
 * third of the time); a window run with neither --frames nor
 * --screenshot (it would run until q) gets --frames 3 in front; built-in
 * scenes get --wavelengths 3 unless the input fixes the count (white
 * light's colour test costs a second or more at every change).
 * Properties: exit status 0, 1 or 2, and 1 or 2 with a message on stderr. */
#define main alf_view_main
#include "../../demos/alf-view.c"
#undef main
#include "fuzz.h"
#include <limits.h>

static void cap_value(const char *f, char *v)
{
    char *end;
    double x = strtod(v, &end);
    int number = end != v && !*end && isfinite(x);
    if (!strcmp(f, "--res")) {
        int w, h;
        char extra;
        if (sscanf(v, "%dx%d%c", &w, &h, &extra) == 2 && w >= 1 && h >= 1 && w <= 4096 && h <= 4096 &&
            (w > FUZZ_RES || h > FUZZ_RES))
            snprintf(v, FUZZ_MAX_ARG, "%dx%d", w > FUZZ_RES ? FUZZ_RES : w, h > FUZZ_RES ? FUZZ_RES : h);
    } else if ((!strcmp(f, "--frames") || !strcmp(f, "--screenshot-after")) && number && x > 3) {
        snprintf(v, FUZZ_MAX_ARG, "3");
    } else if (!strcmp(f, "--budget-samples") && number && x > 1000) {
        snprintf(v, FUZZ_MAX_ARG, "1000");
    } else if (!strcmp(f, "--scale") && number && x > 4 && x <= 16 && x == floor(x)) {
        snprintf(v, FUZZ_MAX_ARG, "4");
    } else {
        fuzz_cap_override(f, v);
    }
}

static int is_switch(const char *f)
{
    return !strcmp(f, "--headless") || !strcmp(f, "--no-temporal") || !strcmp(f, "--verbose") || !strcmp(f, "--white");
}

int fuzz_view_cli(const uint8_t *data, size_t size)
{
    static fuzz_argv a;
    fuzz_split_argv(data, size, "alf-view", &a);
    fuzz_scratch_clean();
    char path[PATH_MAX];
    if (a.nrest && (fuzz_write_scratch("in.json", a.rest, a.nrest, path) ||
                    fuzz_write_scratch("in.txt", a.rest, a.nrest, path)))
        return fuzz_fail("view_cli", "cannot write in.json");
    int headless = 0, frames = 0, shot = 0;
    const char *scene = NULL;
    for (int i = 1; i < a.argc; i++) {
        const char *f = a.argv[i];
        if (f[0] != '-') scene = scene ? scene : f;
        if (f[0] != '-') continue;
        if (is_switch(f)) {
            headless |= !strcmp(f, "--headless");
            continue;
        }
        frames |= !strcmp(f, "--frames");
        shot |= !strcmp(f, "--screenshot");
        if (i + 1 < a.argc) cap_value(f, a.argv[++i]);
    }
    if ((!scene || !cli_ends_with(scene, ".json")) && !fuzz_argv_find(&a, "--wavelengths"))
        fuzz_argv_insert(&a, 1, "--wavelengths"), fuzz_argv_insert(&a, 2, "3");
    if (!headless && !frames && !shot) fuzz_argv_insert(&a, 1, "--frames"), fuzz_argv_insert(&a, 2, "3");
    fuzz_argv_insert(&a, 1, "--scale");
    fuzz_argv_insert(&a, 2, "1");
    fuzz_argv_insert(&a, 1, "--res");
    fuzz_argv_insert(&a, 2, FUZZ_RES_ARG);
    setenv("SDL_VIDEODRIVER", "dummy", 1);
    fuzz_run r;
    fuzz_run_main(alf_view_main, &a, NULL, 0, &r);
    fuzz_scratch_clean();
    if (r.rc < 0 || r.rc > 2) return fuzz_fail("view_cli", "exit status %d: '%s'", r.rc, r.err);
    if (r.rc && !r.err[0]) return fuzz_fail("view_cli", "exit status %d without a message", r.rc);
    return 0;
}
