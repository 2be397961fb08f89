/* test_exr.c - alf-render --exr: read back with tinyexr's own loader, the
 * EXR holds the PFM's numbers exactly (Y for one wavelength, linear sRGB
 * for white light), the right way up, with the EXR magic and channels. */
#include "check.h"
#include "eng.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <tinyexr.h>

static char bin[512];

static int render(const char *args, const char *stem)
{
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s/alf-render %s -o build/%s.png --pfm build/%s.pfm --exr build/%s.exr > /dev/null", bin,
             args, stem, stem, stem);
    return system(cmd);
}

/* Largest |EXR - PFM| over every pixel and channel, and the PFM's peak. */
static void compare(const char *args, const char *stem, int channels, const char *label)
{
    char path[256];
    if (render(args, stem)) {
        check_true(label, 0, "alf-render failed");
        return;
    }
    snprintf(path, sizeof path, "build/%s.pfm", stem);
    eng_imagef *pfm;
    eng_error e;
    if (eng_imagef_read_pfm(path, &pfm, &e)) {
        check_true(label, 0, e.msg);
        return;
    }
    snprintf(path, sizeof path, "build/%s.exr", stem);
    float *rgba = NULL;
    int w = 0, h = 0;
    const char *why = NULL;
    int rc = LoadEXR(&rgba, &w, &h, path, &why);
    FILE *f = fopen(path, "rb");
    unsigned char magic[4] = {0};
    if (f) {
        if (fread(magic, 1, 4, f) != 4) magic[0] = 0;
        fclose(f);
    }
    double worst = 0, peak = 0;
    long nonzero = 0;
    if (rc == TINYEXR_SUCCESS && w == pfm->w && h == pfm->h)
        for (int j = 0; j < h; j++)
            for (int i = 0; i < w; i++)
                for (int c = 0; c < channels; c++) {
                    float a = pfm->pixels[(size_t)j * pfm->stride + (size_t)channels * i + c];
                    float b = rgba[4 * ((size_t)j * w + i) + c];
                    worst = fmax(worst, fabs((double)a - b));
                    peak = fmax(peak, a);
                    nonzero += a != 0;
                }
    char what[256];
    snprintf(what, sizeof what, "%s %dx%d, magic %02x%02x%02x%02x, max |EXR - PFM| %.3g of peak %.3g over %ld values",
             rc == TINYEXR_SUCCESS ? "read" : why, w, h, magic[0], magic[1], magic[2], magic[3], worst, peak, nonzero);
    check_true(label, rc == TINYEXR_SUCCESS && w == pfm->w && h == pfm->h && magic[0] == 0x76 && magic[1] == 0x2f &&
                          magic[2] == 0x31 && magic[3] == 0x01 && worst == 0 && peak > 0 && nonzero > w * h / 4,
               what);
    if (why) FreeEXRErrorMessage(why);
    free(rgba);
    eng_imagef_destroy(pfm);
}

int main(int argc, char **argv)
{
    (void)argc;
    check_build_dir(argv[0], bin, sizeof bin);
    /* asymmetric sizes catch a transposed or flipped image */
    compare("young --res 96x40", "test_exr_y", 1, "one wavelength: EXR Y = PFM irradiance");
    compare("young --white --wavelengths 7 --res 40x96", "test_exr_rgb", 3, "white light: EXR RGB = PFM linear sRGB");
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s/alf-render young --res 8x8 -o build/test_exr_bad.png --exr build/test_exr_bad.pfm "
             "2> /dev/null", bin);
    int rc = system(cmd);
    FILE *f = fopen("build/test_exr_bad.png", "r");
    check_true("--exr FILE without .exr: exit 2, no file", WEXITSTATUS(rc) == 2 && !f, "exit 2, nothing written");
    if (f) fclose(f);
    return check_summary("test_exr");
}
