/* harness_render_cli.c - alf-render's command line (demos/alf-render.c)
 * from any bytes: one argument a line, then after an empty line the bytes of
 * a scene file the command line may name as in.json (fuzz.h). The program is
 * included whole with its main renamed and run in-process: it returns from
 * main on every path (no exit() in it or the libraries; fuzz_run_main aborts
 * if one appears), so there is no fork per input.
 *
 * Time is bounded by values the flags allow but no fuzzer can wait for: the
 * harness puts --res 8x8 first (FUZZ_RES; the default is 512x512) and
 * lowers what the input asks beyond 8x8 pixels, 3 frames, 256 samples or 5
 * levels, a tolerance below 1e-6, an f-number below 5.6 and a width past
 * 5 mm; a scene file
 * asking more gets the same caps as flags put before it. White light in a
 * built-in scene gets --wavelengths 3 in front unless the input fixes the
 * count: the planner's colour test (alf_spectrum_choose) costs a second or
 * more. Rejected inputs keep their values, so every check of the flags is
 * reached as written.
 * Properties: exit status 0, 1 or 2; 2 and 1 with a message on stderr; 2
 * writes no file ("no file written"), 0 writes at least one. */
#define main alf_render_main
#include "../../demos/alf-render.c"
#undef main
#include "fuzz.h"
#include <limits.h>

/* Lowers a too costly value of flag f in place. */
static void cap_value(const char *f, char *v)
{
    char *end;
    double x = strtod(v, &end);
    int number = end != v && !*end && isfinite(x);
    if (!strcmp(f, "--res")) {
        int w, h;
        char extra;
        if (sscanf(v, "%dx%d%c", &w, &h, &extra) == 2 && w >= 1 && h >= 1 && w <= ENG_MAX_DIM && h <= ENG_MAX_DIM &&
            (w > FUZZ_RES || h > FUZZ_RES))
            snprintf(v, FUZZ_MAX_ARG, "%dx%d", w > FUZZ_RES ? FUZZ_RES : w, h > FUZZ_RES ? FUZZ_RES : h);
    } else if (!strcmp(f, "--frames") && number && x > 3) {
        snprintf(v, FUZZ_MAX_ARG, "3");
    } else if (!strcmp(f, "--samples") && number && x > 256) {
        snprintf(v, FUZZ_MAX_ARG, "256");
    } else if (!strcmp(f, "--levels") && number && x > 5) {
        snprintf(v, FUZZ_MAX_ARG, "5");
    } else if (!strcmp(f, "--tol") && number && x > 0 && x < 1e-6) {
        snprintf(v, FUZZ_MAX_ARG, "1e-6");
    } else {
        fuzz_cap_override(f, v);
    }
}

int fuzz_render_cli(const uint8_t *data, size_t size)
{
    static fuzz_argv a;
    fuzz_split_argv(data, size, "alf-render", &a);
    fuzz_scratch_clean();
    char path[PATH_MAX];
    int wrote = 0;
    if (a.nrest) {
        if (fuzz_write_scratch("in.json", a.rest, a.nrest, path)) return fuzz_fail("render_cli", "cannot write in.json");
        wrote = 1;
        /* the file's own costly settings, capped by flags in front */
        eng_scene *s = malloc(sizeof *s);
        eng_error e;
        if (s && !eng_scene_load(path, s, &e)) {
            if (s->render.samples > 256) fuzz_argv_insert(&a, 1, "--samples"), fuzz_argv_insert(&a, 2, "256");
            if (s->render.tol > 0 && s->render.tol < 1e-6) fuzz_argv_insert(&a, 1, "--tol"), fuzz_argv_insert(&a, 2, "1e-6");
        }
        free(s);
    }
    const char *scene = NULL;
    for (int i = 1; i < a.argc; i++) {
        const char *f = a.argv[i];
        if (f[0] != '-') scene = scene ? scene : f;
        if (f[0] != '-' || !strcmp(f, "--white") || !strcmp(f, "--explain")) continue;
        if (i + 1 < a.argc) cap_value(f, a.argv[++i]);
    }
    /* white light in a built-in scene: 3 wavelengths unless the input fixes
     * the count (the planner's colour test costs a second or more a frame) */
    if (scene && !cli_ends_with(scene, ".json") && !fuzz_argv_find(&a, "--wavelengths"))
        fuzz_argv_insert(&a, 1, "--wavelengths"), fuzz_argv_insert(&a, 2, "3");
    fuzz_argv_insert(&a, 1, "--res");
    fuzz_argv_insert(&a, 2, FUZZ_RES_ARG);
    fuzz_run r;
    fuzz_run_main(alf_render_main, &a, NULL, 0, &r);
    int files = fuzz_scratch_clean() - wrote;
    int help = fuzz_argv_find(&a, "--help") || fuzz_argv_find(&a, "-h");
    if (r.rc < 0 || r.rc > 2) return fuzz_fail("render_cli", "exit status %d", r.rc);
    if (r.rc && strncmp(r.err, "alf-render: ", 12))
        return fuzz_fail("render_cli", "exit status %d without a message: '%s'", r.rc, r.err);
    if (r.rc == 2 && files) return fuzz_fail("render_cli", "exit status 2, but %d files written (%s)", files, r.err);
    if (r.rc == 0 && !files && !help) return fuzz_fail("render_cli", "exit status 0 and no file written");
    return 0;
}
