/* test_render.c - frames: raw output against Fourier optics pixel by pixel,
 * golden frames, determinism across thread counts, and alf-render's handling
 * of bad flags. `test_render --update` rewrites the golden manifest and PNGs
 * (make golden-update); nothing else does. */
#include "check.h"
#include "eng_scene.h"
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define GOLDEN_DIR "assets/golden"
#define GOLDEN_SIZE 64
/* Golden hashes are exact for the compiler that wrote them; another compiler
 * or CPU may round differently, so there the frame is compared with the PNG
 * beside the manifest: at most 2/255 per channel on at most 1% of pixels. */
#define GOLDEN_TOL_LEVELS 2
#define GOLDEN_TOL_FRACTION 0.01

static eng_frame *render(const char *name, const eng_scene_overrides *o, int w, int h, eng_scene *out)
{
    eng_scene s;
    eng_error e;
    if (eng_scene_builtin(name, o, &s, &e)) {
        printf("scene %s: %s\n", name, e.msg);
        exit(1);
    }
    s.render.w = w, s.render.h = h;
    eng_frame *f;
    if (eng_frame_create(w, h, s.spectrum.n, &f, &e) || eng_frame_render(&s, f, &e)) {
        printf("render %s: %s\n", name, e.msg);
        exit(1);
    }
    if (out) *out = s;
    return f;
}

/* ------------------------------------------ raw output vs Fourier optics */

static double ref_axis(const alf_tx_desc *t, double lambda, double Z, double X)
{
    alf_slit sl[2];
    int n = t->count > 1 ? 2 : 1;
    for (int k = 0; k < n; k++) {
        sl[k].width = t->width;
        sl[k].center = n == 1 ? 0 : (k ? 0.5 : -0.5) * t->separation;
    }
    return alf_ref_slits_1d(sl, n, lambda, Z, 0, 0, 0, X);
}

static void raw_vs_reference(const char *name, const eng_scene_overrides *o, const char *label)
{
    eng_scene s;
    int w = 96, h = 80;
    eng_frame *f = render(name, o, w, h, &s);
    double Z = s.meshes[0].plane.centre[2], lam = s.spectrum.lambda[0], sx = s.screen[0], sy = s.screen[1];
    double peak = 0, maxerr = 0;
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            double X = -0.5 * sx + (i + 0.5) * sx / w, Y = 0.5 * sy - (j + 0.5) * sy / h;
            double ref = ref_axis(&s.occluder.x, lam, Z, X) * ref_axis(&s.occluder.y, lam, Z, Y);
            peak = fmax(peak, ref);
            maxerr = fmax(maxerr, fabs(f->irr[(size_t)j * w + i] - ref));
        }
    /* and through the file: the PFM holds the same numbers, rows bottom-up */
    eng_error e;
    eng_imagef *img = NULL;
    double ferr = 1;
    mkdir("build", 0755);
    if (!eng_frame_write_pfm(f, "build/test_render_raw.pfm", &e) && !eng_imagef_read_pfm("build/test_render_raw.pfm", &img, &e)) {
        ferr = 0;
        for (int j = 0; j < h; j++)
            for (int i = 0; i < w; i++)
                ferr = fmax(ferr, fabs(img->pixels[(size_t)j * img->stride + i] - f->irr[(size_t)j * w + i]));
    }
    char buf[96];
    snprintf(buf, sizeof buf, "%s raw frame vs Fresnel integrals, /peak", label);
    check_le(buf, maxerr / peak, 1e-3);
    snprintf(buf, sizeof buf, "%s PFM read back equals the frame", label);
    check_le(buf, ferr, 0);
    eng_imagef_destroy(img);
    eng_frame_destroy(f);
}

/* -------------------------------------------------- pixel footprint */

/* Fringes finer than a pixel: the picture integrates each pixel's footprint,
 * so a low-resolution frame matches a high-resolution one averaged down,
 * while the raw frame stays point-sampled (and aliases). */
static void footprint_filter(void)
{
    int lo = 48, f = 16, hi = lo * f;
    eng_frame *a = render("young", NULL, lo, lo, NULL), *b = render("young", NULL, hi, hi, NULL);
    eng_scene s;
    eng_error e;
    eng_scene_builtin("young", NULL, &s, &e);
    double Z = s.meshes[0].plane.centre[2], sx = s.screen[0];
    double peak = 0, ef = 0, ep = 0;
    for (int j = 0; j < lo; j++)
        for (int i = 0; i < lo; i++) {
            double avg = 0;
            for (int q = 0; q < f; q++)
                for (int p = 0; p < f; p++) avg += b->rgb[3 * ((size_t)(j * f + q) * hi + (i * f + p))];
            avg /= f * f;
            double X = -0.5 * sx + (i + 0.5) * sx / lo, Y = 0.5 * sx - (j + 0.5) * sx / lo;
            double c = Z / sqrt(X * X + Y * Y + Z * Z);
            double point = a->irr[(size_t)j * lo + i] * c / M_PI;
            peak = fmax(peak, avg);
            ef = fmax(ef, fabs(a->rgb[3 * ((size_t)j * lo + i)] - avg));
            ep = fmax(ep, fabs(point - avg));
        }
    printf("     young %dx%d (pixel %.2f mm, fringe 2.75 mm) vs %dx%d averaged: filtered %.2e, point-sampled %.2e of peak\n",
           lo, lo, sx / lo * 1e3, hi, hi, ef / peak, ep / peak);
    check_le("footprint-filtered low-res vs averaged high-res, /peak", ef / peak, 2e-2);
    check_report(ep / peak > 5e-2 && ep > 10 * ef, "point-sampled low-res aliases",
                 "%.2e > 5e-2 of peak and > 10x the filtered frame's", ep / peak);
    eng_frame_destroy(a);
    eng_frame_destroy(b);
}

/* ------------------------------------------------- golden, determinism */

static uint64_t frame_hash(const eng_frame *f)
{
    uint64_t h = eng_image_hash(f->png);
    return eng_fnv1a64(h, f->irr, sizeof *f->irr * (size_t)f->w * f->h * f->nl);
}

static int read_manifest(const char *scene, char *hash, char *compiler)
{
    FILE *m = fopen(GOLDEN_DIR "/manifest.txt", "r");
    if (!m) return 0;
    char line[512], sc[64], hs[32], cc[256];
    int sz, found = 0;
    while (fgets(line, sizeof line, m))
        if (line[0] != '#' && sscanf(line, "%63s %d %31s %255[^\n]", sc, &sz, hs, cc) == 4 && !strcmp(sc, scene) &&
            sz == GOLDEN_SIZE) {
            strcpy(hash, hs);
            strcpy(compiler, cc);
            found = 1;
        }
    fclose(m);
    return found;
}

static void golden(int update)
{
    FILE *m = NULL;
    if (update) {
        mkdir(GOLDEN_DIR, 0755);
        m = fopen(GOLDEN_DIR "/manifest.txt.tmp", "w");
        if (!m) {
            printf("cannot write " GOLDEN_DIR "/manifest.txt.tmp\n");
            exit(1);
        }
        fprintf(m, "# scene size hash-of-decoded-png-pixels compiler; written by make golden-update\n");
    }
    for (int k = 0; eng_scene_names[k]; k++) {
        const char *name = eng_scene_names[k];
        uint64_t hs[3];
        int threads[3] = {1, 2, 4};
        eng_frame *f0 = NULL;
        for (int t = 0; t < 3; t++) {
            omp_set_num_threads(threads[t]);
            eng_frame *f = render(name, NULL, GOLDEN_SIZE, GOLDEN_SIZE, NULL);
            hs[t] = frame_hash(f);
            if (t == 0) f0 = f;
            else eng_frame_destroy(f);
        }
        omp_set_num_threads(2);
        char buf[128], what[512];
        snprintf(buf, sizeof buf, "%s byte-identical at 1, 2 and 4 threads", name);
        snprintf(what, sizeof what, "%016llx %016llx %016llx", (unsigned long long)hs[0], (unsigned long long)hs[1],
                 (unsigned long long)hs[2]);
        check_true(buf, hs[0] == hs[1] && hs[1] == hs[2], what);

        char png[256], hash[32];
        snprintf(png, sizeof png, GOLDEN_DIR "/%s.png", name);
        snprintf(hash, sizeof hash, "%016llx", (unsigned long long)eng_image_hash(f0->png));
        eng_error e;
        if (update) {
            if (eng_image_write_png(f0->png, png, &e)) printf("%s\n", e.msg);
            fprintf(m, "%s %d %s %s\n", name, GOLDEN_SIZE, hash, __VERSION__);
        } else {
            char want[32], cc[256];
            snprintf(buf, sizeof buf, "%s golden frame %dx%d", name, GOLDEN_SIZE, GOLDEN_SIZE);
            if (!read_manifest(name, want, cc)) {
                check_true(buf, 0, "no entry in " GOLDEN_DIR "/manifest.txt (run make golden-update)");
            } else if (!strcmp(cc, __VERSION__)) {
                snprintf(what, sizeof what, "hash %s, manifest %s", hash, want);
                check_true(buf, !strcmp(hash, want), what);
            } else {
                /* another compiler: decoded PNG within the stated tolerance */
                eng_image *g = NULL;
                long off = 0, total = (long)GOLDEN_SIZE * GOLDEN_SIZE * 3;
                if (!eng_image_read_png(png, 3, &g, &e))
                    for (int y = 0; y < GOLDEN_SIZE; y++)
                        for (int x = 0; x < GOLDEN_SIZE * 3; x++) {
                            int d = abs(g->pixels[y * g->stride + x] - f0->png->pixels[y * f0->png->stride + x]);
                            if (d > GOLDEN_TOL_LEVELS) off = total;
                            else if (d) off++;
                        }
                else off = total;
                snprintf(what, sizeof what, "compiler differs (%s): %ld of %ld channels off by <= %d", cc, off, total,
                         GOLDEN_TOL_LEVELS);
                check_true(buf, off <= GOLDEN_TOL_FRACTION * total, what);
                eng_image_destroy(g);
            }
        }
        eng_frame_destroy(f0);
    }
    if (update) {
        fclose(m);
        rename(GOLDEN_DIR "/manifest.txt.tmp", GOLDEN_DIR "/manifest.txt");
        printf("wrote " GOLDEN_DIR "/manifest.txt and PNGs\n");
    }
}

/* ------------------------------------------------------- alf-render CLI */

/* The build directory this test runs from: make sanitize's runs its own alf-render. */
static char bin[512];

/* Runs BIN/alf-render ARGS. */
static int run(const char *args) { return check_run(bin, "alf-render", args, "build/test_render_err.txt"); }

static int exists(const char *p) { return check_exists(p); }

static void cli(void)
{
    FILE *j = fopen("build/test_render_bad.json", "w");
    if (j) {
        fputs("{\n  \"name\": \"bad\",\n  \"colour\": 3\n}\n", j);
        fclose(j);
    }
    const char *bad[] = {
        "build/test_render_bad.json -o build/cli.png",
        "assets/scenes/young.json --slit-width 0.1 -o build/cli.png",
        "nosuch -o build/cli.png",
        "young --res 0x10 -o build/cli.png",
        "young --res 12 -o build/cli.png",
        "young --slit-width -1 -o build/cli.png",
        "young --wavelength abc -o build/cli.png",
        "young --method fast -o build/cli.png",
        "young --samples 1.5 -o build/cli.png",
        "young --bogus -o build/cli.png",
        "young -o build/cli.jpg",
        "young --frames 3 -o build/cli.png",
        "young --frames 2 --out-pattern build/cli%s.png",
        "fabric --duty 0 -o build/cli.png",
        "young --separation 0.01 -o build/cli.png",
        "build/nosuch.json -o build/cli.png",
        "young --pfm build/cli.pfm",
    };
    int n = (int)(sizeof bad / sizeof bad[0]), good = 0;
    for (int i = 0; i < n; i++) {
        remove("build/cli.png");
        remove("build/cli.pfm");
        int rc = run(bad[i]);
        if (rc == 2 && !exists("build/cli.png") && !exists("build/cli.pfm") && !exists("build/cli0.png")) good++;
        else printf("     alf-render %s: status %d\n", bad[i], rc);
    }
    char what[64];
    snprintf(what, sizeof what, "%d of %d: exit 2, no file written", good, n);
    check_true("alf-render rejects bad flags", good == n, what);
    remove("build/cli.png");
    int rc = run("aperture --res 32x32 -o build/cli.png --pfm build/cli.pfm");
    check_true("alf-render writes PNG and PFM", rc == 0 && exists("build/cli.png") && exists("build/cli.pfm"), "status 0, both files");
    remove("build/cli.png");
    rc = run("assets/scenes/young.json --res 32x32 -o build/cli.png");
    check_true("alf-render renders a scene file", rc == 0 && exists("build/cli.png"), "assets/scenes/young.json");
}

int main(int argc, char **argv)
{
    check_build_dir(argv[0], bin, sizeof bin);
    int update = argc > 1 && !strcmp(argv[1], "--update");
    if (!update) {
        eng_scene_overrides o;
        eng_scene_overrides_init(&o);
        raw_vs_reference("young", &o, "young");
        o.distance_mm = 10;
        raw_vs_reference("aperture", &o, "aperture 10 mm");
        o.distance_mm = 3000;
        raw_vs_reference("aperture", &o, "aperture 3 m");
        footprint_filter();
    }
    golden(update);
    if (!update) cli();
    return check_summary("test_render");
}
