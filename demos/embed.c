/* embed - the smallest engine that uses the ALF plugin: it makes its own
 * G-buffer (a planar screen behind two slits, positions and normals by hand,
 * no engine/ code) and shades it with alf_effect from the installed library
 * only:
 *
 *     make install PREFIX=$HOME/.local
 *     cc -std=c11 -O2 -fopenmp demos/embed.c -o embed \
 *        $(PKG_CONFIG_PATH=$HOME/.local/lib/pkgconfig pkg-config --cflags --libs alf)
 *
 * Built with -fopenmp it shades rows from several threads, as an engine
 * shades its tiles; without, one row after another. The image is the same. */
#include <alf/alf_effect.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static void usage(FILE *f)
{
    fputs("usage: embed [--size N] [--screen-mm S] [--distance-mm Z] [--wavelengths N]\n"
          "             [--method brute|separable|table] [-o FILE.ppm] [--help]\n"
          "\n"
          "Young's two slits (0.035 mm wide, 0.2 mm apart along x, 0.035 mm tall) lit by a\n"
          "plane wave along +z; a square screen facing them Z behind. The program builds\n"
          "the screen's G-buffer (world positions and normals of N x N pixels), plans the\n"
          "plugin from it and shades it, then prints the plan, statistics and probe\n"
          "lines 'probe i j x y z I I_cos r g b' (metres; I relative to the plane wave,\n"
          "I_cos with the normal's cosine, rgb linear sRGB of the first wavelength set).\n"
          "\n"
          "  --size N          pixels per side (default 256, 2..4096)\n"
          "  --screen-mm S     screen side (default 40)\n"
          "  --distance-mm Z   slits to screen (default 1000)\n"
          "  --wavelengths N   1: 550 nm (default); N > 1: N over 400-700 nm\n"
          "  --method M        gather method (default table)\n"
          "  -o FILE.ppm       write the image (binary PPM, sRGB, exposed to the peak)\n"
          "Exit status: 0 on success, 2 on bad flags, 1 on failure (no file written).\n",
          f);
}

static int bad(const char *flag, const char *value)
{
    fprintf(stderr, "embed: bad value '%s' for %s (see --help)\n", value ? value : "(nothing)", flag);
    return 2;
}

static int parse_num(const char *s, double lo, double hi, double *out)
{
    char *end;
    errno = 0;
    double v = s ? strtod(s, &end) : NAN;
    if (!s || errno || end == s || *end || !(v >= lo && v <= hi)) return 0;
    *out = v;
    return 1;
}

static double now_s(void)
{
    struct timespec ts;
    timespec_get(&ts, TIME_UTC);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* All or nothing: a temporary beside the target, renamed when complete. */
static int write_ppm(const char *path, int n, const float *rgb, double exposure)
{
    char tmp[4096];
    if (snprintf(tmp, sizeof tmp, "%s.tmp", path) >= (int)sizeof tmp) return 0;
    FILE *f = fopen(tmp, "wb");
    if (!f) return 0;
    int ok = fprintf(f, "P6\n%d %d\n255\n", n, n) > 0;
    for (long k = 0; ok && k < (long)n * n; k++) {
        unsigned char px[3];
        for (int c = 0; c < 3; c++) {
            double v = rgb[3 * k + c] * exposure;
            px[c] = (unsigned char)lround(255.0 * alf_srgb_encode(v < 0 ? 0 : v > 1 ? 1 : v));
        }
        ok = fwrite(px, 1, 3, f) == 3;
    }
    if (fclose(f) != 0) ok = 0;
    if (!ok || rename(tmp, path) != 0) {
        remove(tmp);
        return 0;
    }
    return 1;
}

int main(int argc, char **argv)
{
    double size = 256, screen_mm = 40, dist_mm = 1000, nwl = 1;
    int method = ALF_METHOD_TABLE;
    const char *out_path = NULL;
    for (int i = 1; i < argc; i++) {
        const char *f = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(f, "--help") || !strcmp(f, "-h")) {
            usage(stdout);
            return 0;
        }
        i++;
        if (!strcmp(f, "--size")) { if (!parse_num(v, 2, 4096, &size) || size != floor(size)) return bad(f, v); }
        else if (!strcmp(f, "--screen-mm")) { if (!parse_num(v, 1e-3, 1e5, &screen_mm)) return bad(f, v); }
        else if (!strcmp(f, "--distance-mm")) { if (!parse_num(v, 1e-3, 1e6, &dist_mm)) return bad(f, v); }
        else if (!strcmp(f, "--wavelengths")) {
            if (!parse_num(v, 1, ALF_MAX_WAVELENGTHS, &nwl) || nwl != floor(nwl)) return bad(f, v);
        } else if (!strcmp(f, "--method")) { if ((method = alf_method_parse(v)) < 0) return bad(f, v); }
        else if (!strcmp(f, "-o")) { if (!v) return bad(f, v); out_path = v; }
        else {
            fprintf(stderr, "embed: unknown flag '%s' (see --help)\n", f);
            return 2;
        }
    }
    int n = (int)size;
    size_t np = (size_t)n * n;
    double S = screen_mm * 1e-3, Z = dist_mm * 1e-3;

    /* The engine's side: a G-buffer of the screen. Row j = 0 is the top (+y). */
    double *pos = malloc(sizeof *pos * 3 * np);
    float *nrm = malloc(sizeof *nrm * 3 * np), *rgb = malloc(sizeof *rgb * 3 * np);
    float *irr = malloc(sizeof *irr * np * (size_t)nwl);
    if (!pos || !nrm || !rgb || !irr) {
        fprintf(stderr, "embed: out of memory\n");
        return 1;
    }
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) {
            size_t k = (size_t)j * n + i;
            pos[3 * k] = ((i + 0.5) / n - 0.5) * S;
            pos[3 * k + 1] = (0.5 - (j + 0.5) / n) * S;
            pos[3 * k + 2] = Z;
            nrm[3 * k] = 0, nrm[3 * k + 1] = 0, nrm[3 * k + 2] = -1; /* facing the slits */
        }

    /* The plugin's side. */
    alf_effect_desc d = {0};
    d.occ.u[0] = 1, d.occ.v[1] = 1;
    d.occ.x = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = 0.035e-3, .count = 2, .separation = 0.2e-3};
    d.occ.y = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = 0.035e-3};
    d.src = (alf_source){.kind = ALF_SOURCE_PLANE, .dir = {0, 0, 1}};
    d.nwavelengths = (int)nwl;
    d.lo_nm = nwl > 1 ? 400 : 550;
    d.hi_nm = 700;
    d.method = (alf_method)method;
    alf_effect *e;
    alf_error err;
    double t0 = now_s();
    if (alf_effect_create(&d, &e, &err) || alf_effect_plan(e, pos, np, &err)) {
        fprintf(stderr, "embed: %s\n", err.msg);
        return 1;
    }
    double t1 = now_s();
    int nl = alf_effect_get_nwavelengths(e), failed = 0;
    /* One row per task, as an engine gives each thread its own tiles. */
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 1) reduction(| : failed)
#endif
    for (int j = 0; j < n; j++) {
        size_t k = (size_t)j * n;
        alf_error e2;
        if (alf_effect_shade(e, pos + 3 * k, NULL, (size_t)n, irr + k * nl, &e2) ||
            alf_effect_shade_rgb(e, pos + 3 * k, nrm + 3 * k, (size_t)n, rgb + 3 * k, &e2))
            failed |= 1;
    }
    double t2 = now_s();
    if (failed) {
        fprintf(stderr, "embed: shading failed\n");
        return 1;
    }

    alf_effect_info info;
    alf_effect_get_info(e, &info);
    double peak = 0, sum = 0, rgb_peak = 0;
    for (size_t k = 0; k < np; k++) {
        peak = fmax(peak, irr[k * nl]);
        sum += irr[k * nl];
        for (int c = 0; c < 3; c++) rgb_peak = fmax(rgb_peak, rgb[3 * k + c]);
    }
    printf("embed: %dx%d screen %.6g mm at %.6g mm, %d wavelength(s) %.1f-%.1f nm, method %s\n", n, n, screen_mm,
           dist_mm, nl, alf_effect_get_spectrum(e)->lambda[0] * 1e9, alf_effect_get_spectrum(e)->lambda[nl - 1] * 1e9,
           alf_method_name((alf_method)method));
    printf("plan: %s\n", info.plan.reason);
    printf("lit %zu of %zu pixels\n", info.plan_lit, info.plan_points);
    printf("peak %.9g mean %.9g (first wavelength)\n", peak, sum / (double)np);
    int probes[3][2] = {{n / 2, n / 2}, {n / 2 + n / 8, n / 2}, {n / 2, n / 2 + n / 8}};
    for (int q = 0; q < 3; q++) {
        int i = probes[q][0], j = probes[q][1];
        size_t k = (size_t)j * n + i;
        float ic[ALF_MAX_WAVELENGTHS];
        if (alf_effect_shade(e, pos + 3 * k, nrm + 3 * k, 1, ic, &err)) {
            fprintf(stderr, "embed: %s\n", err.msg);
            return 1;
        }
        printf("probe %d %d %.17g %.17g %.17g %.9g %.9g %.9g %.9g %.9g\n", i, j, pos[3 * k], pos[3 * k + 1],
               pos[3 * k + 2], irr[k * nl], ic[0], rgb[3 * k], rgb[3 * k + 1], rgb[3 * k + 2]);
    }
    fprintf(stderr, "embed: plan %.1f ms, shade %.1f ms\n", 1e3 * (t1 - t0), 1e3 * (t2 - t1));
    if (out_path) {
        if (!write_ppm(out_path, n, rgb, rgb_peak > 0 ? 1.0 / rgb_peak : 1.0)) {
            fprintf(stderr, "embed: cannot write %s: %s\n", out_path, strerror(errno));
            return 1;
        }
        printf("wrote %s\n", out_path);
    }
    alf_effect_destroy(e);
    free(pos), free(nrm), free(rgb), free(irr);
    return 0;
}
