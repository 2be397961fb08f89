/* test_fuzz_replay.c - replays the fuzz corpus without clang or libFuzzer:
 * every file in tests/fuzz/corpus/NAME/ (the seeds) and tests/fuzz/regress/NAME/
 * (inputs that once crashed, hung or broke a property, kept after the fix)
 * goes through the same harness function the fuzzer runs (tests/fuzz/
 * harness_NAME.c), one check per input: it returns without a crash or a
 * sanitiser report (`make sanitize` runs this too) and its properties hold
 * (for the loaders: a rejected input gives a message naming the file).
 * Run from the repository's top directory, as make test does. */
#include "check.h"
#include "fuzz/fuzz.h"
#include <dirent.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static const struct {
    const char *name;
    int (*fn)(const uint8_t *, size_t);
} targets[] = {
    {"scene", fuzz_scene},           {"obj", fuzz_obj},           {"viewscript", fuzz_viewscript},
    {"render_cli", fuzz_render_cli}, {"probe_cli", fuzz_probe_cli}, {"view_cli", fuzz_view_cli},
    {"gather", fuzz_gather},         {"effect", fuzz_effect},
};

/* A hang, as libFuzzer's -timeout names one: no input of the corpus takes
 * over a second here (the slowest 0.54 s on the loaded 2-core machine;
 * the library harnesses cancel at an estimate of 0.05 s), and a finding kept
 * for a hang took minutes (regress/effect/gauss-probe-peak-sin-grating-45deg:
 * over 5 min before the Gauss rule's peak probe reported and cancelled).
 * Generous, so that a sanitised or loaded run does not trip it. */
#define HANG_MS 60000.0

static int by_name(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

/* Replays every file of dir through fn; returns how many there were. */
static int replay(const char *dir, const char *name, int (*fn)(const uint8_t *, size_t))
{
    DIR *d = opendir(dir);
    if (!d) return 0;
    char *names[4096];
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) && n < 4096)
        if (e->d_name[0] != '.') names[n++] = strdup(e->d_name);
    closedir(d);
    qsort(names, (size_t)n, sizeof *names, by_name);
    for (int i = 0; i < n; i++) {
        char path[1024], label[1100];
        snprintf(path, sizeof path, "%s/%s", dir, names[i]);
        FILE *f = fopen(path, "rb");
        uint8_t *buf = NULL;
        size_t len = 0, cap = 0;
        int ok = f != NULL;
        while (f) {
            if (len == cap && !(buf = realloc(buf, cap = cap ? 2 * cap : 65536))) {
                ok = 0;
                break;
            }
            size_t got = fread(buf + len, 1, cap - len, f);
            len += got;
            if (!got) break;
        }
        if (f) fclose(f);
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        int bad = ok ? fn(buf ? buf : (const uint8_t *)"", len) : 1;
        clock_gettime(CLOCK_MONOTONIC, &t1);
        char what[96];
        double ms = 1e3 * (double)(t1.tv_sec - t0.tv_sec) + 1e-6 * (double)(t1.tv_nsec - t0.tv_nsec);
        snprintf(what, sizeof what, "%s, %.0f ms", ok ? (bad ? "a property broke (above)" : ms > HANG_MS ? "HUNG" : "ok")
                                                 : "unreadable", ms);
        snprintf(label, sizeof label, "%s: %s", name, path + strlen("tests/fuzz/"));
        check_true(label, ok && !bad && ms <= HANG_MS, what);
        free(buf);
        free(names[i]);
    }
    return n;
}

int main(void)
{
    for (size_t t = 0; t < sizeof targets / sizeof *targets; t++) {
        char dir[256];
        snprintf(dir, sizeof dir, "tests/fuzz/corpus/%s", targets[t].name);
        int seeds = replay(dir, targets[t].name, targets[t].fn);
        snprintf(dir, sizeof dir, "tests/fuzz/regress/%s", targets[t].name);
        replay(dir, targets[t].name, targets[t].fn);
        char what[64];
        snprintf(what, sizeof what, "%d seed inputs", seeds);
        snprintf(dir, sizeof dir, "%s has a seed corpus", targets[t].name);
        check_true(dir, seeds > 0, what);
    }
    return check_summary("test_fuzz_replay");
}
