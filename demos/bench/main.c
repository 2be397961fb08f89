/* alf-bench - speed against accuracy (issue 5): every method of this
 * repository on the paper's scenes, in one process, timed over the same
 * receivers and scored against the same reference.
 *
 * What is timed: the receiver evaluation of one frame, that is creating the
 * method's object (planning, sample sets, tables, FFT plans) and evaluating
 * the irradiance at every receiver (the screen's pixels, or the visible
 * pixels inside the occluder's beam for the 3D scenes), with OpenMP over
 * receivers. The rasteriser is not in it (it is the same for every method);
 * the targets time whole frames with eng_frame_render as well. Repeats and
 * the brute forces' subsets: runner.c. The methods: methods.c.
 *
 * Error: max |I - ref| / peak(ref) over a fixed subset of receivers (a strided
 * grid of about 1000 pixels) that is the same for every method of a scene;
 * error_full is the same over every receiver where the method evaluated
 * them all. ref is the Fresnel-integral reference (alf_ref_slits_1d), the
 * paraxial model that ALF and OPD discretise; for the lens the exact
 * paraxial focal-plane pattern, Fraunhofer sinc^2. error_rs is against
 * Rayleigh-Sommerfeld (alf_ref_rs) on a smaller subset, where it is
 * affordable; model_rs in the log is the Fresnel reference's own error there.
 *
 * Output: CSVs in --out (default build/bench), one per scene plus the two
 * stability sweeps, the ratios and the targets; progress on stderr; the
 * ratios and the target table on stdout. The parts are listed in bench.h. */
#include "bench.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

void say(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fflush(stderr);
}

void *xcalloc(size_t n, size_t sz)
{
    void *p = calloc(n ? n : 1, sz);
    if (!p) {
        fprintf(stderr, "alf-bench: out of memory (%zu x %zu bytes)\n", n, sz);
        exit(1);
    }
    return p;
}

/* Whether --only names a part (every part without --only). */
int wanted(const bench_ctx *bc, const char *name) { return !bc->opt.only[0] || strstr(bc->opt.only, name) != NULL; }

/* The CPU, its vector units, the compiler, threads and load: on stdout and in machine.txt. */
static void machine(const bench_ctx *bc)
{
    char model[256] = "unknown", line[1024];
    int cpus = 0, avx512 = 0, avx2 = 0;
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (f) {
        while (fgets(line, sizeof line, f)) {
            if (!strncmp(line, "model name", 10) && !cpus++) {
                char *c = strchr(line, ':');
                if (c) snprintf(model, sizeof model, "%s", c + 2);
                model[strcspn(model, "\n")] = 0;
            }
            if (!strncmp(line, "flags", 5))
                avx512 |= strstr(line, " avx512f") != NULL, avx2 |= strstr(line, " avx2") != NULL;
        }
        fclose(f);
    }
    double load = NAN;
    f = fopen("/proc/loadavg", "r");
    if (f) {
        if (fscanf(f, "%lf", &load) != 1) load = NAN;
        fclose(f);
    }
    char desc[600];
    snprintf(desc, sizeof desc, "%s, %d logical CPUs%s%s; gcc %s; OpenMP %d threads; load average %.2f at start",
             model, cpus, avx2 ? ", AVX2" : "", avx512 ? ", AVX-512" : "", __VERSION__, omp_get_max_threads(), load);
    printf("machine: %s\n", desc);
    FILE *m = csv_open(bc, "machine.txt", desc);
    fclose(m);
}

static int mkdirs(const char *path)
{
    char p[1024];
    snprintf(p, sizeof p, "%s", path);
    for (char *c = p + 1; *c; c++)
        if (*c == '/') {
            *c = 0;
            if (mkdir(p, 0777) && errno != EEXIST) return -1;
            *c = '/';
        }
    return mkdir(p, 0777) && errno != EEXIST ? -1 : 0;
}

static void usage(FILE *f)
{
    fputs("usage: alf-bench [--quick] [--out DIR] [--reps N] [--only LIST]\n"
          "\n"
          "Speed against accuracy of the ALF gather (brute, separable, tabulated,\n"
          "progressive) and the peer methods (OPD phasor sums, band-limited angular\n"
          "spectrum) on the paper's scenes, the stability sweeps (Fresnel number,\n"
          "receiver angle), the ratios at equal error and issue 5's targets.\n"
          "\n"
          "  --quick       small sweep, a few seconds (what tests/test_bench.c runs)\n"
          "  --out DIR     where the CSVs go (default build/bench)\n"
          "  --reps N      repeats per configuration, median reported (default 5, quick 2)\n"
          "  --only LIST   comma-separated parts: young, aperture-near, aperture-far, box,\n"
          "                wavy, lens, young-white, fresnel, angle, targets\n"
          "  --help        this text\n"
          "\n"
          "CSVs: SCENE.csv and all.csv (scene,method,variant,parameter,median_ms,error,...),\n"
          "stability_fresnel.csv, stability_angle.csv, ratios.csv, targets.csv; progress on\n"
          "stderr, the ratio and target tables on stdout. Exit status 0, or 2 on bad flags.\n",
          f);
}

/* The options into o; returns -1 to go on, else the exit status (0 after --help, 2 on bad flags). */
static int parse_args(int argc, char **argv, bench_opt *o)
{
    int reps_set = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(argv[i], "--quick")) {
            o->quick = 1;
        } else if (!strcmp(argv[i], "--out") && i + 1 < argc) {
            o->out = argv[++i];
        } else if (!strcmp(argv[i], "--only") && i + 1 < argc) {
            snprintf(o->only, sizeof o->only, "%s", argv[++i]);
        } else if (!strcmp(argv[i], "--reps") && i + 1 < argc) {
            char *end;
            long v = strtol(argv[++i], &end, 10);
            if (*end || v < 1 || v > MAXREP) {
                fprintf(stderr, "alf-bench: --reps needs 1..%d, got '%s'\n", MAXREP, argv[i]);
                return 2;
            }
            o->reps = (int)v, reps_set = 1;
        } else {
            fprintf(stderr, "alf-bench: unknown or incomplete option '%s'\n", argv[i]);
            usage(stderr);
            return 2;
        }
    }
    if (o->quick && !reps_set) o->reps = 2;
    return -1;
}

/* Young's white light, its rows appended to all.csv (or to nowhere when
 * all.csv cannot be reopened). */
static void white_part(bench_ctx *bc, const result_set *young)
{
    FILE *a2 = fopen("/dev/null", "w");
    char path[1024];
    snprintf(path, sizeof path, "%s/all.csv", bc->opt.out);
    FILE *app = fopen(path, "a");
    young_white(bc, app ? app : a2, young);
    if (app) fclose(app);
    fclose(a2);
}

static void print_load_at_end(void)
{
    FILE *la = fopen("/proc/loadavg", "r");
    char lbuf[128] = "?";
    if (la) {
        if (!fgets(lbuf, sizeof lbuf, la)) snprintf(lbuf, sizeof lbuf, "?");
        fclose(la);
    }
    lbuf[strcspn(lbuf, "\n")] = 0;
    printf("\nload average at the end: %s (other processes on this machine share its 2 cores)\n", lbuf);
}

int main(int argc, char **argv)
{
    /* large (the result sets): on the heap, not the stack */
    bench_ctx *bc = xcalloc(1, sizeof *bc);
    bc->opt = (bench_opt){0, 5, "build/bench", ""};
    bc->white_ms7 = bc->white_err7 = bc->white_build7 = NAN;
    bc->t1_ratio = bc->t1_err = NAN;
    snprintf(bc->t1_note, sizeof bc->t1_note, "young not run");
    int st = parse_args(argc, argv, &bc->opt);
    if (st < 0 && mkdirs(bc->opt.out)) {
        fprintf(stderr, "alf-bench: cannot create %s: %s\n", bc->opt.out, strerror(errno));
        st = 1;
    }
    if (st >= 0) {
        free(bc);
        return st;
    }
    double t0 = now();
    machine(bc);
    FILE *all = csv_open(bc, "all.csv", SWEEP_HEADER);
    const result_set *young = sweep_scenes(bc, all);
    fclose(all);
    if (young && (wanted(bc, "young-white") || wanted(bc, "targets"))) white_part(bc, young);
    if (wanted(bc, "fresnel")) stability_fresnel(bc);
    if (wanted(bc, "angle")) stability_angle(bc);
    ratios(bc);
    if (!bc->opt.quick && wanted(bc, "targets")) targets(bc);
    else printf("\n(targets: not measured with --quick or without 'targets' in --only)\n");
    print_load_at_end();
    say("alf-bench: done in %.1f s; CSVs in %s\n", now() - t0, bc->opt.out);
    free(bc);
    return 0;
}
