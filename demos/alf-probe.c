/* alf-probe - irradiance behind an aperture at points read from stdin.
 * All input is read and checked before anything is computed, so a bad line
 * or flag leaves stdout empty. */
#include "alf.h"
#include "cli.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static void usage(FILE *f)
{
    fputs("usage: alf-probe --aperture rect --width MM [--height MM]\n"
          "                 | --aperture slits --width MM --separation MM [--count N] [--height MM]\n"
          "                 --wavelength NM [--source plane [--source-direction POLAR,AZIMUTH]\n"
          "                 | --source point --source-distance MM [--source-offset X,Y]]\n"
          "                 [--method brute|separable|table] [--model auto|paraxial|exact] [--samples auto|N]\n"
          "                 [--tol T] [--max-memory MB] [--explain] [--quiet]\n"
          "\n"
          "Reads lines 'X Y Z' (mm, occluder frame, Z > 0 downstream) on stdin and writes\n"
          "'X Y Z I' per line, I the irradiance relative to the illumination at the occluder\n"
          "(1 with no occluder under a plane wave). Slits lie along x, separation centre to\n"
          "centre; the height (y) defaults to the width: square holes, as in Young's set-up.\n"
          "\n"
          "  --aperture rect|slits  opening: one rectangle, or --count (default 2) slits\n"
          "  --width MM             opening width along x\n"
          "  --height MM            opening height along y (default: the width)\n"
          "  --separation MM        slits' centre-to-centre distance\n"
          "  --count N              number of slits (default 2)\n"
          "  --wavelength NM        wavelength in nanometres\n"
          "  --source plane|point   plane wave (default: along +z), or a point source\n"
          "  --source-direction POLAR,AZIMUTH  plane wave's direction (degrees): POLAR in [0, 90)\n"
          "                         from the occluder's normal, AZIMUTH from +x towards +y (default 0,0)\n"
          "  --source-distance MM   point source's distance before the occluder plane\n"
          "  --source-offset X,Y    point source's offset across the axis (mm, default 0,0)\n"
          "  --method M             brute (the paper's 2D loop), separable (default), table\n"
          "  --model M              the rays' geometry: auto (default: paraxial where its derived bound\n"
          "                         against Rayleigh-Sommerfeld is within half of --tol, else exact),\n"
          "                         paraxial (the paper's), or exact (direction cosines, Rayleigh-\n"
          "                         Sommerfeld's weights; needs --method brute, which auto takes for it)\n"
          "  --samples auto|N       occluder samples per axis: the planner's choice (default) or N\n"
          "  --tol T                planner's target error relative to peak (default 1e-4)\n"
          "  --explain              print the planner's choices on stderr (and the memory it took)\n"
          "  --quiet                no progress on stderr (planning or evaluating past a second shows it:\n"
          "                         a bar on a terminal, a line per tenth otherwise)\n"
          "  --max-memory MB        refuse a plan needing more memory, the points and their results\n"
          "                         included (default: half the machine's); exit 2, nothing on stdout\n"
          "Exit status: 0 on success, 2 on bad flags or input (nothing written to stdout).\n",
          f);
}

static const char prog[] = "alf-probe";

typedef struct options {
    const char *aperture, *source;
    double width, height, sep, lambda_nm, zs_mm, tol, max_mb;
    double dir_deg[2], offset_mm[2];
    int has_dir, has_offset;
    int count, samples, method, model, explain, quiet; /* the lengths stay 0 until given: positive() takes none <= 0 */
} options;

static int positive(const char *flag, const char *s, double *out)
{
    return cli_num_above(prog, flag, s, 0, HUGE_VAL, out);
}

/* One flag with its value: 1, or 0 after a message. */
static int parse_flag(void *ctx, const char *f, const char *v)
{
    options *o = ctx;
    long n;
    if (!strcmp(f, "--aperture")) {
        if (strcmp(v, "rect") && strcmp(v, "slits")) return !cli_fail(prog, "--aperture must be rect or slits, got '%s'", v);
        o->aperture = v;
    } else if (!strcmp(f, "--width")) return positive(f, v, &o->width);
    else if (!strcmp(f, "--height")) return positive(f, v, &o->height);
    else if (!strcmp(f, "--separation")) return positive(f, v, &o->sep);
    else if (!strcmp(f, "--wavelength")) return positive(f, v, &o->lambda_nm);
    else if (!strcmp(f, "--source-distance")) return positive(f, v, &o->zs_mm);
    else if (!strcmp(f, "--source-direction")) {
        /* polar < 90: the light must cross the occluder plane */
        const double lo[2] = {0, -360}, hi[2] = {90, 360};
        const int open[2] = {1, 0};
        o->has_dir = 1;
        const char *const names[2] = {"POLAR", "AZIMUTH"};
        return cli_pair(prog, f, v, names, "degrees", lo, hi, open, o->dir_deg);
    } else if (!strcmp(f, "--source-offset")) {
        const double lo[2] = {-1e6, -1e6}, hi[2] = {1e6, 1e6};
        const int open[2] = {0, 0};
        o->has_offset = 1;
        const char *const names[2] = {"X", "Y"};
        return cli_pair(prog, f, v, names, "mm", lo, hi, open, o->offset_mm);
    }
    else if (!strcmp(f, "--tol")) return positive(f, v, &o->tol);
    else if (!strcmp(f, "--max-memory")) return cli_max_memory(prog, f, v, &o->max_mb);
    else if (!strcmp(f, "--count")) {
        if (!cli_long(v, 1, 100000, &n)) return !cli_fail(prog, "--count must be an integer in [1, 100000], got '%s'", v);
        o->count = (int)n;
    } else if (!strcmp(f, "--source")) {
        if (strcmp(v, "plane") && strcmp(v, "point")) return !cli_fail(prog, "--source must be plane or point, got '%s'", v);
        o->source = v;
    } else if (!strcmp(f, "--method")) return cli_method(prog, v, &o->method);
    else if (!strcmp(f, "--model")) {
        if (strcmp(v, "auto") && strcmp(v, "paraxial") && strcmp(v, "exact"))
            return !cli_fail(prog, "--model must be auto, paraxial or exact, got '%s'", v);
        o->model = !strcmp(v, "exact") ? ALF_MODEL_EXACT : !strcmp(v, "auto") ? ALF_MODEL_AUTO : ALF_MODEL_PARAXIAL;
    }
    else if (!strcmp(f, "--samples")) {
        if (!strcmp(v, "auto")) o->samples = 0;
        else if (cli_long(v, 1, 10000000, &n)) o->samples = (int)n;
        else return !cli_fail(prog, "--samples must be auto or an integer in [1, 10000000], got '%s'", v);
    } else return !cli_fail(prog, "unknown flag '%s' (see --help)", f);
    return 1;
}

static int toggle(void *ctx, const char *f)
{
    if (!strcmp(f, "--explain")) ((options *)ctx)->explain = 1;
    else if (!strcmp(f, "--quiet")) ((options *)ctx)->quiet = 1;
    else return 0;
    return 1;
}

/* Reads the command line into *o: -1 when main goes on, else the exit
 * status (0 after --help, 2 after a message). */
static int parse_args(int argc, char **argv, options *o)
{
    const cli_spec spec = {.prog = prog, .usage = usage, .toggle = toggle, .flag = parse_flag, .ctx = o};
    int rc = cli_args(&spec, argc, argv);
    if (rc >= 0) return rc;
    if (!o->aperture) return cli_fail(prog, "--aperture rect|slits is required (see --help)");
    if (o->width <= 0) return cli_fail(prog, "--width MM is required");
    if (o->lambda_nm <= 0) return cli_fail(prog, "--wavelength NM is required");
    if (!strcmp(o->aperture, "slits") && o->sep <= 0 && o->count > 1)
        return cli_fail(prog, "--aperture slits needs --separation MM");
    if (!strcmp(o->source, "point") && o->zs_mm <= 0) return cli_fail(prog, "--source point needs --source-distance MM");
    if (o->zs_mm > 0 && strcmp(o->source, "point")) return cli_fail(prog, "--source-distance goes with --source point");
    if (o->model == ALF_MODEL_EXACT && o->method != ALF_METHOD_BRUTE)
        return cli_fail(prog, "--model exact runs with --method brute only for now");
    if (o->has_offset && strcmp(o->source, "point")) return cli_fail(prog, "--source-offset goes with --source point");
    if (o->has_dir && strcmp(o->source, "plane")) return cli_fail(prog, "--source-direction goes with --source plane");
    if (o->height <= 0) o->height = o->width;
    return -1;
}

/* Reads and checks every line of stdin before anything is computed: 0 with
 * *out (the caller frees it) holding *n points, else the exit status. */
static int read_points(double **out, size_t *n_out, const options *o)
{
    /* the array doubles as it grows, and while realloc moves it both copies
     * are held: checked against the cap before each growth, so a huge stdin
     * is refused before it is read into memory */
    double mem_cap = cli_memory_cap(o->max_mb);
    size_t cap = 1024, n = 0;
    double *pts = malloc(sizeof *pts * 3 * cap);
    char line[1024];
    long lineno = 0;
    while (pts && fgets(line, sizeof line, stdin)) {
        lineno++;
        char *p = line;
        while (*p == ' ' || *p == '\t') p++;
        if (*p == '\n' || *p == '\0' || *p == '#') continue;
        double xyz[3];
        char extra;
        int got = sscanf(p, "%lf %lf %lf %c", &xyz[0], &xyz[1], &xyz[2], &extra);
        if (got != 3 || !isfinite(xyz[0]) || !isfinite(xyz[1]) || !isfinite(xyz[2])) {
            line[strcspn(line, "\n")] = 0;
            fprintf(stderr, "alf-probe: stdin line %ld: expected three numbers 'X Y Z' (mm), got '%s'\n", lineno, line);
            free(pts);
            return 2;
        }
        if (xyz[2] <= 0) {
            fprintf(stderr, "alf-probe: stdin line %ld: Z = %g mm is not behind the occluder (Z must be > 0)\n", lineno,
                    xyz[2]);
            free(pts);
            return 2;
        }
        if (n == cap) {
            double need = (double)sizeof *pts * 3 * (3.0 * cap) + (double)(2 * cap) * sizeof(double);
            if (need > mem_cap) {
                fprintf(stderr, "alf-probe: stdin line %ld: more than %zu points need about %.4g MB, over the memory "
                        "cap of %.4g MB%s\n", lineno, n, need / 1048576.0, mem_cap / 1048576.0,
                        cli_memory_why(o->max_mb));
                free(pts);
                return 2;
            }
            cap *= 2;
            double *q = realloc(pts, sizeof *pts * 3 * cap);
            if (!q) break;
            pts = q;
        }
        memcpy(pts + 3 * n, xyz, sizeof xyz);
        n++;
    }
    if (!pts) {
        fputs("alf-probe: out of memory\n", stderr);
        return 1;
    }
    *out = pts;
    *n_out = n;
    return 0;
}

/* The gather under the memory cap: the points read and their results
 * (held while the gather is) first, and what they leave is the gather's,
 * which its planner checks before it allocates. 0, or the exit status
 * after a message. */
/* Seconds a block of points takes between two checks of the bar and of a
 * signal: a quarter, so that Ctrl-C stops within a second. */
#define PROBE_BLOCK_S 0.25

/* Progress: the plan's stages through its hook, then the points'
 * evaluation, on one bar; a signal stops either (nothing on stdout). */
static int on_plan(void *user, double fraction, double eta_s, const char *stage)
{
    cli_progress *bar = user;
    bar->what = stage;
    return cli_progress_update(bar, fraction, eta_s);
}

static int create_gather(const options *o, alf_gather_desc *d, size_t n, alf_gather **g, cli_progress *bar)
{
    alf_progress hook = {on_plan, bar};
    d->progress = &hook;
    double cap = cli_memory_cap(o->max_mb), mine = (double)n * 4 * sizeof(double);
    if (mine > cap)
        return cli_fail(prog, "%zu points need about %.4g MB, over the memory cap of %.4g MB%s", n, mine / 1048576.0,
                        cap / 1048576.0, cli_memory_why(o->max_mb));
    d->max_bytes = fmax(cap - mine, 1.0); /* 0 would be the default: 1 byte refuses any plan */
    alf_error e;
    alf_result r = alf_gather_create(d, g, &e);
    d->progress = NULL;
    cli_progress_end(bar);
    if (r == ALF_ERR_CANCELLED && cli_signal_caught()) {
        fprintf(stderr, "alf-probe: stopped by signal %d while planning; nothing written\n", cli_signal_status() - 128);
        return cli_signal_status();
    }
    if (r) {
        fprintf(stderr, "alf-probe: %s%s\n", e.msg,
                e.code != ALF_ERR_ALLOC ? "" : o->max_mb > 0 ? " (the cap: --max-memory less the points)"
                                                             : " (the cap: half this machine's memory less the points; "
                                                               "--max-memory to change it)");
        return 2;
    }
    if (o->explain)
        fprintf(stderr, "alf-probe: memory: the gather %.4g MB and the points %.4g MB, of the cap %.4g MB\n",
                alf_gather_get_plan(*g)->bytes / 1048576.0, mine / 1048576.0, cap / 1048576.0);
    return 0;
}

int main(int argc, char **argv)
{
    options o = {.source = "plane", .count = 2, .method = ALF_METHOD_SEPARABLE, .model = ALF_MODEL_AUTO};
    int rc = parse_args(argc, argv, &o);
    if (rc >= 0) return rc;
    double *pts;
    size_t n;
    if ((rc = read_points(&pts, &n, &o))) return rc;
    if (n == 0) {
        free(pts);
        return 0;
    }

    alf_gather_desc d = {0};
    d.lambda = o.lambda_nm * 1e-9;
    d.method = (alf_method)o.method;
    d.model = (alf_model)o.model;
    d.samples = o.samples;
    d.tol = o.tol;
    /* the planner builds no table of more nodes than points: without the
     * count, two points behind three slits filled 200 x 2358 nodes, 18 s
     * (fuzzing, issue 13) */
    d.receiver_count = (long)n;
    d.occ.u[0] = 1;
    d.occ.v[1] = 1;
    d.occ.x.kind = ALF_TX_SLITS;
    d.occ.x.width = o.width * 1e-3;
    if (!strcmp(o.aperture, "slits")) {
        d.occ.x.count = o.count;
        d.occ.x.separation = o.sep * 1e-3;
    }
    d.occ.y.kind = ALF_TX_SLITS;
    d.occ.y.width = o.height * 1e-3;
    if (!strcmp(o.source, "point")) {
        d.src.kind = ALF_SOURCE_POINT;
        d.src.pos[0] = o.offset_mm[0] * 1e-3;
        d.src.pos[1] = o.offset_mm[1] * 1e-3;
        d.src.pos[2] = -o.zs_mm * 1e-3;
    } else {
        double pol = o.dir_deg[0] * (M_PI / 180), az = o.dir_deg[1] * (M_PI / 180);
        d.src.kind = ALF_SOURCE_PLANE;
        d.src.dir[0] = sin(pol) * cos(az);
        d.src.dir[1] = sin(pol) * sin(az);
        d.src.dir[2] = cos(pol);
    }
    for (int k = 0; k < 3; k++) d.receivers.lo[k] = d.receivers.hi[k] = pts[k] * 1e-3;
    for (size_t i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) {
            double v = pts[3 * i + k] * 1e-3;
            if (v < d.receivers.lo[k]) d.receivers.lo[k] = v;
            if (v > d.receivers.hi[k]) d.receivers.hi[k] = v;
        }

    alf_gather *g;
    cli_progress bar;
    cli_signals_catch();
    cli_progress_begin(&bar, prog, o.quiet);
    if ((rc = create_gather(&o, &d, n, &g, &bar))) {
        free(pts);
        return rc;
    }
    const alf_plan *plan = alf_gather_get_plan(g);
    if (o.explain) fprintf(stderr, "alf-probe: %s\n", plan->reason);
    if (plan->undersampled)
        fprintf(stderr, "alf-probe: warning: --samples %d is below the sampling criterion (%d, %d per axis): expect aliasing\n",
                o.samples, plan->x.nyquist, plan->y.nyquist);
    if (plan->beyond_paraxial && plan->model == ALF_MODEL_PARAXIAL) {
        /* the flag's own numbers: the model's bound at these receivers against
         * the tolerance it is held to (the planner's, at least 1e-3) */
        double held = plan->model_requested == ALF_MODEL_AUTO && plan->paraxial_error <= 1e-3 ? plan->auto_paraxial_tol
                      : o.tol > 1e-3 ? o.tol : 1e-3;
        char bt[64];
        fprintf(stderr, "alf-probe: warning: receivers reach %.2f deg; the paraxial model's error bound there is %s, "
                "over the tolerance %.2g\n", plan->max_angle * 180 / 3.14159265358979,
                alf_bound_text(plan->paraxial_error, bt, sizeof bt), held);
    }

    double *irr = malloc(sizeof *irr * n);
    if (!irr) {
        fputs("alf-probe: out of memory\n", stderr);
        alf_gather_destroy(g);
        free(pts);
        return 1;
    }
    /* in blocks of about PROBE_BLOCK_S each (a point costs from ~1 us to
     * tens of ms: the block follows what the last one took), the bar updated
     * and a signal checked between them; the values are the same whatever
     * the blocks or threads */
    cli_progress_begin(&bar, prog, o.quiet);
    bar.what = "evaluating";
    long block = 16;
    for (long b0 = 0, b1; b0 < (long)n; b0 = b1) {
        b1 = b0 + block < (long)n ? b0 + block : (long)n;
        double t0 = cli_progress_elapsed(&bar);
#pragma omp parallel for schedule(dynamic, 1)
        for (long i = b0; i < b1; i++)
            irr[i] = alf_gather_irradiance_local(g, pts[3 * i] * 1e-3, pts[3 * i + 1] * 1e-3, pts[3 * i + 2] * 1e-3);
        double dt = cli_progress_elapsed(&bar) - t0;
        long next = dt > 0 ? (long)(block * PROBE_BLOCK_S / dt) : block * 4;
        block = next < 1 ? 1 : next > 65536 ? 65536 : next;
        if (cli_progress_update(&bar, (double)b1 / (double)n, -1.0)) {
            cli_progress_end(&bar);
            fprintf(stderr, "alf-probe: stopped by signal %d after %ld of %zu points; nothing written\n",
                    cli_signal_status() - 128, b1, n);
            alf_gather_destroy(g);
            free(irr);
            free(pts);
            return cli_signal_status();
        }
    }
    cli_progress_end(&bar);
    for (size_t i = 0; i < n; i++)
        printf("%.9g %.9g %.9g %.12g\n", pts[3 * i], pts[3 * i + 1], pts[3 * i + 2], irr[i]);
    alf_gather_destroy(g);
    free(irr);
    free(pts);
    /* a signal while the points were being written: the output is whole
     * only if it came after the last line, so say it and exit as stopped */
    if (cli_signal_caught()) {
        fprintf(stderr, "alf-probe: stopped by signal %d while writing; the output may be cut\n",
                cli_signal_status() - 128);
        return cli_signal_status();
    }
    return 0;
}
