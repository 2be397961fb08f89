/* alf-probe - irradiance behind an aperture at points read from stdin.
 * All input is read and checked before anything is computed, so a bad line
 * or flag leaves stdout empty. */
#include "alf.h"
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void usage(FILE *f)
{
    fputs("usage: alf-probe --aperture rect --width MM [--height MM]\n"
          "                 | --aperture slits --width MM --separation MM [--count N] [--height MM]\n"
          "                 --wavelength NM [--source plane | --source point --source-distance MM]\n"
          "                 [--method brute|separable|table] [--samples auto|N] [--tol T] [--explain]\n"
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
          "  --source plane|point   plane wave along +z (default), or a point source on the axis\n"
          "  --source-distance MM   point source's distance before the occluder\n"
          "  --method M             brute (the paper's 2D loop), separable (default), table\n"
          "  --samples auto|N       occluder samples per axis: the planner's choice (default) or N\n"
          "  --tol T                planner's target error relative to peak (default 1e-4)\n"
          "  --explain              print the planner's choices on stderr\n"
          "Exit status: 0 on success, 2 on bad flags or input (nothing written to stdout).\n",
          f);
}

static int bad(const char *fmt, const char *a, const char *b)
{
    fputs("alf-probe: ", stderr);
    fprintf(stderr, fmt, a, b);
    fputs("\n", stderr);
    return 2;
}

/* A number in (0, inf) for flag `flag`, else NaN. */
static double parse_positive(const char *flag, const char *s, int *ok)
{
    char *end;
    errno = 0;
    double v = s ? strtod(s, &end) : 0.0;
    if (!s || errno || end == s || *end || !(v > 0.0) || !isfinite(v)) {
        bad("%s needs a positive number, got '%s'", flag, s ? s : "(nothing)");
        *ok = 0;
        return NAN;
    }
    return v;
}

int main(int argc, char **argv)
{
    const char *aperture = NULL, *source = "plane";
    double width = 0, height = 0, sep = 0, lambda_nm = 0, zs_mm = 0, tol = 0;
    int count = 2, samples = 0, method = ALF_METHOD_SEPARABLE, explain = 0, ok = 1;
    int have_width = 0, have_height = 0, have_sep = 0, have_zs = 0;

    for (int i = 1; i < argc; i++) {
        const char *f = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(f, "--help") || !strcmp(f, "-h")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(f, "--explain")) {
            explain = 1;
            continue;
        }
        if (!v) return bad("%s needs a value%s", f, "");
        i++;
        if (!strcmp(f, "--aperture")) {
            if (strcmp(v, "rect") && strcmp(v, "slits")) return bad("--aperture must be rect or slits, got '%s'%s", v, "");
            aperture = v;
        } else if (!strcmp(f, "--width")) width = parse_positive(f, v, &ok), have_width = 1;
        else if (!strcmp(f, "--height")) height = parse_positive(f, v, &ok), have_height = 1;
        else if (!strcmp(f, "--separation")) sep = parse_positive(f, v, &ok), have_sep = 1;
        else if (!strcmp(f, "--wavelength")) lambda_nm = parse_positive(f, v, &ok);
        else if (!strcmp(f, "--source-distance")) zs_mm = parse_positive(f, v, &ok), have_zs = 1;
        else if (!strcmp(f, "--tol")) tol = parse_positive(f, v, &ok);
        else if (!strcmp(f, "--count")) {
            char *end;
            long c = strtol(v, &end, 10);
            if (*end || end == v || c < 1 || c > 100000) return bad("--count must be an integer in [1, 100000], got '%s'%s", v, "");
            count = (int)c;
        } else if (!strcmp(f, "--source")) {
            if (strcmp(v, "plane") && strcmp(v, "point")) return bad("--source must be plane or point, got '%s'%s", v, "");
            source = v;
        } else if (!strcmp(f, "--method")) {
            method = alf_method_parse(v);
            if (method < 0) return bad("--method must be brute, separable or table, got '%s'%s", v, "");
        } else if (!strcmp(f, "--samples")) {
            if (!strcmp(v, "auto")) samples = 0;
            else {
                char *end;
                long n = strtol(v, &end, 10);
                if (*end || end == v || n < 1 || n > 10000000)
                    return bad("--samples must be auto or an integer in [1, 10000000], got '%s'%s", v, "");
                samples = (int)n;
            }
        } else {
            return bad("unknown flag '%s' (see --help)%s", f, "");
        }
        if (!ok) return 2;
    }
    if (!aperture) return bad("--aperture rect|slits is required (see --help)%s%s", "", "");
    if (!have_width) return bad("--width MM is required%s%s", "", "");
    if (lambda_nm <= 0) return bad("--wavelength NM is required%s%s", "", "");
    if (!strcmp(aperture, "slits") && !have_sep && count > 1) return bad("--aperture slits needs --separation MM%s%s", "", "");
    if (!strcmp(source, "point") && !have_zs) return bad("--source point needs --source-distance MM%s%s", "", "");
    if (have_zs && strcmp(source, "point")) return bad("--source-distance goes with --source point%s%s", "", "");
    if (!have_height) height = width;

    /* Read and check every line before computing anything. */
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
    if (n == 0) {
        free(pts);
        return 0;
    }

    alf_gather_desc d = {0};
    d.lambda = lambda_nm * 1e-9;
    d.method = (alf_method)method;
    d.samples = samples;
    d.tol = tol;
    /* the planner builds no table of more nodes than points: without the
     * count, two points behind three slits filled 200 x 2358 nodes, 18 s
     * (fuzzing, issue 13) */
    d.receiver_count = (long)n;
    d.occ.u[0] = 1;
    d.occ.v[1] = 1;
    d.occ.x.kind = ALF_TX_SLITS;
    d.occ.x.width = width * 1e-3;
    if (!strcmp(aperture, "slits")) {
        d.occ.x.count = count;
        d.occ.x.separation = sep * 1e-3;
    }
    d.occ.y.kind = ALF_TX_SLITS;
    d.occ.y.width = height * 1e-3;
    if (!strcmp(source, "point")) {
        d.src.kind = ALF_SOURCE_POINT;
        d.src.pos[2] = -zs_mm * 1e-3;
    } else {
        d.src.kind = ALF_SOURCE_PLANE;
        d.src.dir[2] = 1;
    }
    for (int k = 0; k < 3; k++) d.receivers.lo[k] = d.receivers.hi[k] = pts[k] * 1e-3;
    for (size_t i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) {
            double v = pts[3 * i + k] * 1e-3;
            if (v < d.receivers.lo[k]) d.receivers.lo[k] = v;
            if (v > d.receivers.hi[k]) d.receivers.hi[k] = v;
        }

    alf_gather *g;
    alf_error e;
    if (alf_gather_create(&d, &g, &e)) {
        fprintf(stderr, "alf-probe: %s\n", e.msg);
        free(pts);
        return 2;
    }
    const alf_plan *plan = alf_gather_plan(g);
    if (explain) fprintf(stderr, "alf-probe: %s\n", plan->reason);
    if (plan->undersampled)
        fprintf(stderr, "alf-probe: warning: --samples %d is below the sampling criterion (%d, %d per axis): expect aliasing\n",
                samples, plan->x.nyquist, plan->y.nyquist);
    if (plan->beyond_paraxial)
        fprintf(stderr, "alf-probe: warning: receivers reach %.2f deg, beyond the paraxial limit %.2f deg\n",
                plan->max_angle * 180 / 3.14159265358979, plan->paraxial_limit * 180 / 3.14159265358979);

    double *irr = malloc(sizeof *irr * n);
    if (!irr) {
        fputs("alf-probe: out of memory\n", stderr);
        return 1;
    }
#pragma omp parallel for schedule(dynamic, 64)
    for (long i = 0; i < (long)n; i++)
        irr[i] = alf_gather_irradiance_local(g, pts[3 * i] * 1e-3, pts[3 * i + 1] * 1e-3, pts[3 * i + 2] * 1e-3);
    for (size_t i = 0; i < n; i++)
        printf("%.9g %.9g %.9g %.12g\n", pts[3 * i], pts[3 * i + 1], pts[3 * i + 2], irr[i]);
    alf_gather_destroy(g);
    free(irr);
    free(pts);
    return 0;
}
