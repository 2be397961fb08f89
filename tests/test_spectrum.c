/* test_spectrum.c - colour matching, sRGB and the wavelength set against
 * independent values: the CIE 1931 2-degree table, the sRGB standard's
 * published matrices, closed forms of CIE L*a*b*. */
#include "alf.h"
#include "check.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

/* CIE 1931 2-degree colour matching functions at 10 nm, 380-780 nm, as
 * tabulated in CIE 015:2018 Table T.4 (nm, xbar, ybar, zbar). */
static const double cie1931_10nm[][4] = {
    { 380.0, 0.001368, 0.000039, 0.006450 },
    { 390.0, 0.004243, 0.000120, 0.020050 },
    { 400.0, 0.014310, 0.000396, 0.067850 },
    { 410.0, 0.043510, 0.001210, 0.207400 },
    { 420.0, 0.134380, 0.004000, 0.645600 },
    { 430.0, 0.283900, 0.011600, 1.385600 },
    { 440.0, 0.348280, 0.023000, 1.747060 },
    { 450.0, 0.336200, 0.038000, 1.772110 },
    { 460.0, 0.290800, 0.060000, 1.669200 },
    { 470.0, 0.195360, 0.090980, 1.287640 },
    { 480.0, 0.095640, 0.139020, 0.812950 },
    { 490.0, 0.032010, 0.208020, 0.465180 },
    { 500.0, 0.004900, 0.323000, 0.272000 },
    { 510.0, 0.009300, 0.503000, 0.158200 },
    { 520.0, 0.063270, 0.710000, 0.078250 },
    { 530.0, 0.165500, 0.862000, 0.042160 },
    { 540.0, 0.290400, 0.954000, 0.020300 },
    { 550.0, 0.433450, 0.994950, 0.008750 },
    { 560.0, 0.594500, 0.995000, 0.003900 },
    { 570.0, 0.762100, 0.952000, 0.002100 },
    { 580.0, 0.916300, 0.870000, 0.001650 },
    { 590.0, 1.026300, 0.757000, 0.001100 },
    { 600.0, 1.062200, 0.631000, 0.000800 },
    { 610.0, 1.002600, 0.503000, 0.000340 },
    { 620.0, 0.854450, 0.381000, 0.000190 },
    { 630.0, 0.642400, 0.265000, 0.000050 },
    { 640.0, 0.447900, 0.175000, 0.000020 },
    { 650.0, 0.283500, 0.107000, 0.000000 },
    { 660.0, 0.164900, 0.061000, 0.000000 },
    { 670.0, 0.087400, 0.032000, 0.000000 },
    { 680.0, 0.046770, 0.017000, 0.000000 },
    { 690.0, 0.022700, 0.008210, 0.000000 },
    { 700.0, 0.011359, 0.004102, 0.000000 },
    { 710.0, 0.005790, 0.002091, 0.000000 },
    { 720.0, 0.002899, 0.001047, 0.000000 },
    { 730.0, 0.001440, 0.000520, 0.000000 },
    { 740.0, 0.000690, 0.000249, 0.000000 },
    { 750.0, 0.000332, 0.000120, 0.000000 },
    { 760.0, 0.000166, 0.000060, 0.000000 },
    { 770.0, 0.000083, 0.000030, 0.000000 },
    { 780.0, 0.000042, 0.000015, 0.000000 },
};
#define N_CIE ((int)(sizeof cie1931_10nm / sizeof cie1931_10nm[0]))

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* int_lo^hi of each CMF by the midpoint rule at 0.01 nm (the fit is smooth:
 * its error is ~1e-9 of the integral). */
static void cmf_integral(double lo, double hi, double out[3])
{
    int n = (int)((hi - lo) / 0.01 + 0.5);
    double h = (hi - lo) / n;
    out[0] = out[1] = out[2] = 0.0;
    for (int i = 0; i < n; i++) {
        double v[3];
        alf_cie_xyz(lo + (i + 0.5) * h, v);
        for (int c = 0; c < 3; c++) out[c] += v[c] * h;
    }
}

static void test_cmf(void)
{
    /* Against the CIE table: the multi-lobe fit is good to ~1 % of each
     * function's peak (WSS 2013, Fig. 2). */
    double err[3] = { 0, 0, 0 };
    for (int i = 0; i < N_CIE; i++) {
        double v[3];
        alf_cie_xyz(cie1931_10nm[i][0], v);
        for (int c = 0; c < 3; c++) err[c] = fmax(err[c], fabs(v[c] - cie1931_10nm[i][c + 1]));
    }
    check_le("cmf: max |xbar - CIE 1931 10 nm table|", err[0], 0.02);
    check_le("cmf: max |ybar - CIE 1931 10 nm table|", err[1], 0.02);
    check_le("cmf: max |zbar - CIE 1931 10 nm table|", err[2], 0.02);

    /* ybar peaks at 555 nm with value 1 by the definition of luminance. */
    double v[3], peak = 0.0, at = 0.0;
    alf_cie_xyz(555.0, v);
    check_near("cmf: ybar(555 nm) = 1", v[1], 1.0, 0.02);
    for (double nm = 500.0; nm <= 620.0; nm += 0.01) {
        alf_cie_xyz(nm, v);
        if (v[1] > peak) { peak = v[1]; at = nm; }
    }
    check_near("cmf: ybar peak value", peak, 1.0, 0.02);
    check_near("cmf: ybar peak wavelength (nm)", at, 555.0, 3.0);

    /* 106.857 = the CIE 1 nm table's sum of ybar over 360-830 nm; equal
     * energy white has X = Y = Z by construction of the CMFs. */
    double in[3];
    cmf_integral(360.0, 830.0, in);
    check_near("cmf: int ybar 360-830 nm", in[1], 106.857, 0.01 * 106.857);
    check_near("cmf: int xbar / int ybar (equal-energy white)", in[0] / in[1], 1.0, 0.02);
    check_near("cmf: int zbar / int ybar (equal-energy white)", in[2] / in[1], 1.0, 0.02);
    /* And the 10 nm table's own sums agree with the fit's integrals. */
    double ts[3] = { 0, 0, 0 };
    for (int i = 0; i < N_CIE; i++)
        for (int c = 0; c < 3; c++) ts[c] += 10.0 * cie1931_10nm[i][c + 1];
    double fit[3];
    cmf_integral(375.0, 785.0, fit);
    check_near("cmf: int xbar 375-785 nm vs 10 nm table sum", fit[0], ts[0], 0.01 * ts[0]);
    check_near("cmf: int zbar 375-785 nm vs 10 nm table sum", fit[2], ts[2], 0.01 * ts[2]);
}

static void test_srgb(void)
{
    /* IEC 61966-2-1's 4-digit matrices: ours are the exact solution from the
     * primaries, so they agree with the rounded ones to ~5e-4. */
    static const double m4_to_rgb[3][3] = {
        { 3.2406, -1.5372, -0.4986 }, { -0.9689, 1.8758, 0.0415 }, { 0.0557, -0.2040, 1.0570 } };
    static const double m4_to_xyz[3][3] = {
        { 0.4124, 0.3576, 0.1805 }, { 0.2126, 0.7152, 0.0722 }, { 0.0193, 0.1192, 0.9505 } };
    double e_rgb = 0.0, e_xyz = 0.0;
    for (int j = 0; j < 3; j++) {
        double unit[3] = { 0, 0, 0 }, col[3];
        unit[j] = 1.0;
        alf_xyz_to_linear_srgb(unit, col);
        for (int i = 0; i < 3; i++) e_rgb = fmax(e_rgb, fabs(col[i] - m4_to_rgb[i][j]));
        alf_linear_srgb_to_xyz(unit, col);
        for (int i = 0; i < 3; i++) e_xyz = fmax(e_xyz, fabs(col[i] - m4_to_xyz[i][j]));
    }
    check_le("srgb: XYZ -> RGB vs IEC 4-digit matrix", e_rgb, 5e-4);
    check_le("srgb: RGB -> XYZ vs IEC 4-digit matrix", e_xyz, 1e-4);

    /* Round trips. */
    static const double probes[][3] = {
        { 0.95047, 1.0, 1.08883 }, { 0.2, 0.7, 0.1 }, { 1.5, -0.3, 4.0 }, { 1e-6, 2e-6, 5e-7 } };
    double rt = 0.0;
    for (int i = 0; i < 4; i++) {
        double rgb[3], back[3];
        alf_xyz_to_linear_srgb(probes[i], rgb);
        alf_linear_srgb_to_xyz(rgb, back);
        for (int c = 0; c < 3; c++) rt = fmax(rt, fabs(back[c] - probes[i][c]) / fmax(1.0, fabs(probes[i][c])));
        alf_linear_srgb_to_xyz(probes[i], rgb);
        alf_xyz_to_linear_srgb(rgb, back);
        for (int c = 0; c < 3; c++) rt = fmax(rt, fabs(back[c] - probes[i][c]) / fmax(1.0, fabs(probes[i][c])));
    }
    check_le("srgb: XYZ <-> linear sRGB round trips", rt, 1e-12);

    /* D65 (the 2-degree white, as commonly tabulated) is sRGB's white. */
    double rgb[3];
    alf_xyz_to_linear_srgb(probes[0], rgb);
    double ew = fmax(fabs(rgb[0] - 1.0), fmax(fabs(rgb[1] - 1.0), fabs(rgb[2] - 1.0)));
    check_le("srgb: D65 (0.95047, 1, 1.08883) -> (1, 1, 1)", ew, 1e-3);

    /* Transfer curve. The standard's two pieces meet at 0.0031308 to 3e-8
     * (its constants are rounded); encode(0.5) = 1.055 0.5^(1/2.4) - 0.055. */
    double t = 0.0031308;
    double below = alf_srgb_encode(t), above = alf_srgb_encode(nextafter(t, 1.0));
    check_near("srgb: encode(0.0031308) = 12.92 x", below, 12.92 * t, 1e-15);
    check_near("srgb: encode continuous across 0.0031308", above, below, 1e-7);
    check_near("srgb: encode(0.5)", alf_srgb_encode(0.5), 0.735356983052449, 1e-12);
    check_true("srgb: encode(1) = 1, encode(0) = 0", alf_srgb_encode(1.0) == 1.0 && alf_srgb_encode(0.0) == 0.0,
               "exact");
    check_true("srgb: encode clamps (-1, 2, NaN) to (0, 1, 0)",
               alf_srgb_encode(-1.0) == 0.0 && alf_srgb_encode(2.0) == 1.0 && alf_srgb_encode(NAN) == 0.0,
               "exact");
    /* Monotone over [0, 1]. */
    int mono = 1;
    for (int i = 1; i <= 10000; i++) mono &= alf_srgb_encode(i * 1e-4) > alf_srgb_encode((i - 1) * 1e-4);
    check_true("srgb: encode strictly increasing on a 1e-4 grid", mono, "monotone");
}

static void test_delta_e(void)
{
    const double black[3] = { 0, 0, 0 }, white[3] = { 1, 1, 1 }, red[3] = { 1, 0, 0 };
    const double c1[3] = { 0.3, 0.5, 0.2 };
    check_near("dE76: black vs white", alf_delta_e76(black, white), 100.0, 1e-12);
    /* Greys: a* = b* = 0, L* = 116 Y^(1/3) - 16 above (6/29)^3. */
    const double g2[3] = { 0.2, 0.2, 0.2 }, g1[3] = { 0.1, 0.1, 0.1 };
    check_near("dE76: grey 0.2 vs grey 0.1 = 116 (cbrt 0.2 - cbrt 0.1)", alf_delta_e76(g2, g1),
               116.0 * (cbrt(0.2) - cbrt(0.1)), 1e-9);
    /* Below (6/29)^3 = 0.008856 the linear piece: L* = 903.3 Y. */
    const double g0[3] = { 0.001, 0.001, 0.001 };
    check_near("dE76: grey 0.001 vs black = (29/3)^3 0.001", alf_delta_e76(g0, black),
               pow(29.0 / 3.0, 3) * 0.001, 1e-9);
    /* sRGB red is L*a*b* (53.2408, 80.0925, 67.2032) with white
     * (0.95047, 1, 1.08883) (B. Lindbloom's calculator); our white, from the
     * primaries, differs by ~1e-4. */
    check_near("dE76: red vs black", alf_delta_e76(red, black),
               sqrt(53.2408 * 53.2408 + 80.0925 * 80.0925 + 67.2032 * 67.2032), 0.01);
    /* sRGB green is (87.7347, -86.1827, 83.1793) by the same calculator */
    const double green[3] = { 0, 1, 0 };
    check_near("dE76: red vs green (Lindbloom's L*a*b*)", alf_delta_e76(red, green),
               sqrt(pow(53.2408 - 87.7347, 2) + pow(80.0925 + 86.1827, 2) + pow(67.2032 - 83.1793, 2)), 0.01);
    check_near("dE76: symmetric", alf_delta_e76(red, c1), alf_delta_e76(c1, red), 1e-12);
}

static int contains(const char *s, const char *what) { return strstr(s, what) != NULL; }

static void test_spectrum(void)
{
    alf_spectrum s;
    alf_error err;
    double ones[ALF_MAX_WAVELENGTHS], rgb[3];
    for (int i = 0; i < ALF_MAX_WAVELENGTHS; i++) ones[i] = 1.0;

    /* 31 bins over 400-710 nm: centres 405, 415, ..., 705 nm, in metres. */
    alf_result r = alf_spectrum_make(&s, 31, 400.0, 710.0, &err);
    check_true("spectrum: make(31, 400, 710) ok", r == ALF_OK && s.n == 31, "ALF_OK");
    check_near("spectrum: lambda[0] = 405 nm (m)", s.lambda[0], 405e-9, 1e-21);
    check_near("spectrum: lambda[30] = 705 nm (m)", s.lambda[30], 705e-9, 1e-21);
    alf_spectrum_resolve(&s, ones, rgb);
    double ew = fmax(fabs(rgb[0] - 1.0), fmax(fabs(rgb[1] - 1.0), fabs(rgb[2] - 1.0)));
    check_le("spectrum: 31 wavelengths, I = 1 resolves to (1, 1, 1)", ew, 1e-12);

    /* Before balancing, weight = M^-1 CMF(lambda) bin: the balance is one
     * positive factor per channel, so ratios across wavelengths of one
     * channel are those of the CMF rows in sRGB. */
    double a[3], b[3], ra[3], rb[3];
    alf_cie_xyz(505.0, a);
    alf_cie_xyz(605.0, b);
    alf_xyz_to_linear_srgb(a, ra);
    alf_xyz_to_linear_srgb(b, rb);
    double er = 0.0;
    for (int c = 0; c < 3; c++)
        er = fmax(er, fabs(s.weight[10][c] / s.weight[20][c] - ra[c] / rb[c]) / fabs(ra[c] / rb[c]));
    check_le("spectrum: weight ratios 505/605 nm = sRGB(CMF) ratios", er, 1e-12);

    r = alf_spectrum_make(&s, 7, 380.0, 780.0, &err);
    alf_spectrum_resolve(&s, ones, rgb);
    ew = fmax(fabs(rgb[0] - 1.0), fmax(fabs(rgb[1] - 1.0), fabs(rgb[2] - 1.0)));
    check_le("spectrum: 7 wavelengths, I = 1 resolves to (1, 1, 1)", r == ALF_OK ? ew : 1.0, 1e-12);

    /* Resolve is linear: 0.25 everywhere gives 0.25. */
    double q[ALF_MAX_WAVELENGTHS];
    for (int i = 0; i < 7; i++) q[i] = 0.25;
    alf_spectrum_resolve(&s, q, rgb);
    check_near("spectrum: I = 0.25 resolves to 0.25 (green)", rgb[1], 0.25, 1e-12);

    r = alf_spectrum_make(&s, 1, 550.0, NAN, &err);
    alf_spectrum_resolve(&s, ones, rgb);
    check_true("spectrum: n = 1 (hi ignored) gives 550 nm and grey (1, 1, 1)",
               r == ALF_OK && s.n == 1 && s.lambda[0] == 550e-9 && rgb[0] == 1.0 && rgb[1] == 1.0 &&
                   rgb[2] == 1.0,
               "exact");

    /* Rejections, each naming its parameter. s stays as it was. */
    struct { const char *name; int n; double lo, hi; const char *want; } bad[] = {
        { "n = 0", 0, 400, 700, "n = 0" },
        { "n = 65", 65, 400, 700, "n = 65" },
        { "n = -3", -3, 400, 700, "n = -3" },
        { "lo NaN", 7, NAN, 700, "lo_nm" },
        { "lo = 0", 7, 0.0, 700, "lo_nm = 0" },
        { "lo = -5, n = 1", 1, -5.0, 0, "lo_nm = -5" },
        { "lo inf, n = 1", 1, INFINITY, 0, "lo_nm" },
        { "hi < lo", 7, 700, 400, "hi_nm = 400" },
        { "hi = lo, n > 1", 7, 500, 500, "hi_nm = 500" },
        { "hi NaN, n > 1", 7, 400, NAN, "hi_nm" },
        { "deep red range, no net green", 4, 660, 700, "green channel" },
        { "n = 2 over 380-780 nm, no net red", 2, 380, 780, "red channel" },
    };
    alf_spectrum keep;
    alf_spectrum_make(&keep, 3, 450, 650, NULL);
    for (unsigned i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        alf_spectrum t = keep;
        memset(&err, 0, sizeof err);
        r = alf_spectrum_make(&t, bad[i].n, bad[i].lo, bad[i].hi, &err);
        char what[96];
        snprintf(what, sizeof what, "spectrum: rejects %s", bad[i].name);
        int ok = r == ALF_ERR_PARAM && err.code == ALF_ERR_PARAM && contains(err.msg, bad[i].want) &&
                 memcmp(&t, &keep, sizeof t) == 0;
        check_true(what, ok, err.msg);
        /* And with err NULL: the same code, no crash. */
        r = alf_spectrum_make(&t, bad[i].n, bad[i].lo, bad[i].hi, NULL);
        if (r != ALF_ERR_PARAM) check_true(what, 0, "err = NULL changed the result");
    }
    alf_spectrum_make(&s, 0, 400, 700, &err);
    check_true("spectrum: n = 0 message as documented",
               strcmp(err.msg, "spectrum: wavelength count n = 0 is out of range [1, 64]") == 0, err.msg);
}

/* ---------------------------------------------- wavelength count choice */

#define MM 1e-3

/* Young's double slit as the built-in "young" scene (engine/eng_scene.c):
 * slits 0.035 mm wide, 0.2 mm apart, screen 1 m away, receivers over
 * +-half_x, +-half_y; white light there is 380-780 nm. */
static alf_gather_desc young_desc(double half_x, double half_y)
{
    alf_gather_desc d;
    memset(&d, 0, sizeof d);
    d.occ.u[0] = 1.0;
    d.occ.v[1] = 1.0;
    d.occ.x = (alf_tx_desc){ .kind = ALF_TX_SLITS, .width = 0.035 * MM, .count = 2, .separation = 0.2 * MM };
    d.occ.y = (alf_tx_desc){ .kind = ALF_TX_SLITS, .width = 0.035 * MM };
    d.src = (alf_source){ .kind = ALF_SOURCE_PLANE, .dir = { 0, 0, 1 } };
    d.receivers = (alf_box){ { -half_x, -half_y, 1.0 }, { half_x, half_y, 1.0 } };
    d.receiver_count = 512L * 512L;
    return d;
}

/* The worst Delta E of n wavelengths against `ref` wavelengths over a grid
 * of nx x ny receivers at Z = 1 m behind Young's slits, from the
 * Fresnel-integral reference per axis (not the ALF gather), the colours
 * scaled by the reference's brightest channel and clamped below at 0. */
static double young_fresnel_delta_e(int n, int ref, double half_x, double half_y, int nx, int ny)
{
    const alf_slit two[2] = { { -0.1 * MM, 0.035 * MM }, { 0.1 * MM, 0.035 * MM } };
    const alf_slit one[1] = { { 0.0, 0.035 * MM } };
    const int counts[2] = { ref, n };
    alf_spectrum s[2];
    static double ix[2][ALF_MAX_WAVELENGTHS][2001], iy[2][ALF_MAX_WAVELENGTHS][201];
    if (nx > 2001 || ny > 201) return NAN;
    for (int q = 0; q < 2; q++) {
        if (alf_spectrum_make(&s[q], counts[q], 380.0, 780.0, NULL)) return NAN;
        for (int l = 0; l < s[q].n; l++) {
            for (int i = 0; i < nx; i++)
                ix[q][l][i] = alf_ref_slits_1d(two, 2, s[q].lambda[l], 1.0, 0, 0, 0,
                                               nx > 1 ? -half_x + 2 * half_x * i / (nx - 1) : 0.0);
            for (int j = 0; j < ny; j++)
                iy[q][l][j] = alf_ref_slits_1d(one, 1, s[q].lambda[l], 1.0, 0, 0, 0,
                                               ny > 1 ? -half_y + 2 * half_y * j / (ny - 1) : 0.0);
        }
    }
    double peak = 0.0, worst = 0.0;
    for (int pass = 0; pass < 2; pass++)
        for (int j = 0; j < ny; j++)
            for (int i = 0; i < nx; i++) {
                double rgb[2][3];
                for (int q = 0; q < 2; q++) {
                    double I[ALF_MAX_WAVELENGTHS];
                    for (int l = 0; l < s[q].n; l++) I[l] = ix[q][l][i] * iy[q][l][j];
                    alf_spectrum_resolve(&s[q], I, rgb[q]);
                    for (int c = 0; c < 3; c++) rgb[q][c] = fmax(rgb[q][c], 0.0);
                }
                if (pass == 0) {
                    peak = fmax(peak, fmax(rgb[0][0], fmax(rgb[0][1], rgb[0][2])));
                } else {
                    for (int q = 0; q < 2; q++)
                        for (int c = 0; c < 3; c++) rgb[q][c] /= peak;
                    worst = fmax(worst, alf_delta_e76(rgb[1], rgb[0]));
                }
            }
    return worst;
}

static double tried_delta_e(const alf_spectrum_choice *c, int n)
{
    for (int i = 0; i < c->ntried; i++)
        if (c->tried[i] == n) return c->delta_e[i];
    return NAN;
}

/* The choice is the smallest tried count that passes: its Delta E is within
 * the threshold and the next smaller tried count's is not (31: none does). */
static void check_smallest(const char *what, const alf_spectrum_choice *c)
{
    char name[96], msg[160];
    int at = -1, ok = 1;
    for (int i = 0; i < c->ntried; i++)
        if (c->tried[i] == c->n) at = i;
    if (c->n == c->reference_n) {
        for (int i = 0; i < c->ntried; i++) ok &= c->delta_e[i] > c->max_delta_e;
        snprintf(msg, sizeof msg, "n = %d, all %d tried counts > %.2f (largest tried %d: %.3g)", c->n, c->ntried,
                 c->max_delta_e, c->tried[c->ntried - 1], c->delta_e[c->ntried - 1]);
    } else {
        ok = at >= 0 && c->delta_e[at] <= c->max_delta_e && (at == 0 || c->delta_e[at - 1] > c->max_delta_e);
        for (int i = 0; i < at; i++) ok &= c->delta_e[i] > c->max_delta_e;
        snprintf(msg, sizeof msg, "n = %d: Delta E %.3g <= %.2f; next smaller %d: %.3g", c->n,
                 at >= 0 ? c->delta_e[at] : NAN, c->max_delta_e, at > 0 ? c->tried[at - 1] : 0,
                 at > 0 ? c->delta_e[at - 1] : NAN);
    }
    snprintf(name, sizeof name, "choose: %s, smallest passing count", what);
    check_true(name, ok, msg);
}

static void test_choose(void)
{
    alf_spectrum_choice c;
    alf_error err;
    char msg[300];

    /* 1. Young's in white light over the 512 x 512 scene's 200 x 200 mm
     * screen against an independent recomputation: Fresnel integrals per
     * wavelength on a grid of 2001 x 201 receivers (0.1 mm along X, 16 per
     * finest fringe), colours as the renderer forms them. */
    alf_gather_desc d = young_desc(100 * MM, 100 * MM);
    double t0 = now_s();
    alf_result r = alf_spectrum_choose(&d, 380.0, 780.0, 0.0, &c, &err);
    double dt = now_s() - t0;
    check_true("choose: young white ok", r == ALF_OK, r ? err.msg : c.reason);
    if (r) return;
    printf("     young white, 200 x 200 mm at 1 m: %d probes, %.3f s; Delta E against 31:", c.probes, dt);
    for (int i = 0; i < c.ntried; i++) printf(" %d: %.3g", c.tried[i], c.delta_e[i]);
    printf("\n     %s\n", c.reason);
    double f7 = young_fresnel_delta_e(7, 31, 100 * MM, 100 * MM, 2001, 201);
    double f21 = young_fresnel_delta_e(21, 31, 100 * MM, 100 * MM, 2001, 201);
    check_near("choose: young 7 vs 31 Delta E vs Fresnel recomputation", c.delta_e_7, f7, 0.15 * f7);
    check_near("choose: young 21 vs 31 Delta E vs Fresnel recomputation", tried_delta_e(&c, 21), f21, 0.15 * f21);
    check_true("choose: young 200 mm screen needs 31 (21 > 2.3 by Fresnel too)", c.n == 31 && f21 > 2.3, c.reason);
    check_true("choose: young reports 7 against 31, the default threshold, 31 vs 61",
               c.delta_e_7 == tried_delta_e(&c, 7) && c.max_delta_e == 2.3 && c.reference_n == 31 &&
                   isfinite(c.delta_e_check) && c.delta_e_check > 0,
               c.reason);
    check_smallest("young 200 mm", &c);

    /* A looser threshold picks the smallest count within it, even where a
     * larger count is worse (9 > 7 here: convergence is not monotone). */
    alf_spectrum_choice loose;
    double thr = 0.5 * (c.delta_e_7 + tried_delta_e(&c, 5));
    r = alf_spectrum_choose(&d, 380.0, 780.0, thr, &loose, &err);
    snprintf(msg, sizeof msg, "threshold %.3g: n = %d (%s)", thr, loose.n, r ? err.msg : loose.reason);
    check_true("choose: young, threshold between 5 and 7's Delta E gives 7", r == ALF_OK && loose.n == 7, msg);

    /* 2. No diffraction colour: nothing in the way, under a plane wave
     * (I = 1) and a point source 0.5 m before the plane ((zs/(zs + Z))^2,
     * the same at every wavelength) over Z = 0.5 ... 2 m. Every count gives
     * the reference's colour: the smallest one is chosen. */
    alf_gather_desc open = young_desc(50 * MM, 50 * MM);
    open.occ.x = open.occ.y = (alf_tx_desc){ .kind = ALF_TX_OPEN };
    r = alf_spectrum_choose(&open, 380.0, 780.0, 0.0, &c, &err);
    check_le("choose: open, plane wave: worst Delta E of 3 vs 31", r == ALF_OK ? c.delta_e[0] : 1.0, 1e-9);
    check_true("choose: open, plane wave: smallest count 3", r == ALF_OK && c.n == 3 && c.tried[0] == 3,
               r ? err.msg : c.reason);
    open.src = (alf_source){ .kind = ALF_SOURCE_POINT, .pos = { 0, 0, -0.5 } };
    open.receivers.lo[2] = 0.5;
    open.receivers.hi[2] = 2.0;
    r = alf_spectrum_choose(&open, 380.0, 780.0, 0.0, &c, &err);
    double worst = 0.0;
    for (int i = 0; r == ALF_OK && i < c.ntried; i++) worst = fmax(worst, c.delta_e[i]);
    check_le("choose: open, point source, 3 Z: worst Delta E of any count", r == ALF_OK ? worst : 1.0, 1e-9);
    snprintf(msg, sizeof msg, "n = %d, %d probes (3 Z planes of 17 x 17)", c.n, c.probes);
    check_true("choose: open, point source: 3 wavelengths", r == ALF_OK && c.n == 3 && c.probes == 3 * 17 * 17, msg);

    /* 3. Few fringes need fewer wavelengths than many: the central fringe
     * (+-0.5 mm, the first minimum at 550 nm is at 1.4 mm) against the
     * whole screen, where higher orders of each wavelength separate. */
    alf_gather_desc centre = young_desc(0.5 * MM, 0.5 * MM);
    alf_spectrum_choice few, many = c;
    r = alf_spectrum_choose(&centre, 380.0, 780.0, 0.0, &few, &err);
    if (r) {
        check_true("choose: young central fringe ok", 0, err.msg);
        return;
    }
    alf_spectrum_choose(&d, 380.0, 780.0, 0.0, &many, &err);
    printf("     young central fringe +-0.5 mm:");
    for (int i = 0; i < few.ntried; i++) printf(" %d: %.3g", few.tried[i], few.delta_e[i]);
    printf("\n     %s\n", few.reason);
    snprintf(msg, sizeof msg, "central fringe %d < whole screen %d", few.n, many.n);
    check_true("choose: few fringes need fewer wavelengths than many", few.n < many.n, msg);
    check_smallest("young central fringe", &few);
    check_smallest("young whole screen", &many);
    /* On the axis alone: Ix Iy ~ (2a)^2 a^2 / (lambda Z)^2 (Fraunhofer), a
     * white tilted to blue as 1/lambda^2, which 7 bins of 57 nm already
     * render visibly off (the CMF lobes are narrower than the bins); the
     * gather matches Fresnel to 1e-4 here, so the two agree to 1 %. */
    alf_gather_desc axis = young_desc(0.0, 0.0);
    r = alf_spectrum_choose(&axis, 380.0, 780.0, 0.0, &c, &err);
    double f7c = young_fresnel_delta_e(7, 31, 0.0, 0.0, 1, 1);
    check_near("choose: young on axis, 7 vs 31 Delta E vs Fresnel", r == ALF_OK ? c.delta_e_7 : NAN, f7c, 0.01 * f7c);

    /* 4. Bad input: rejected with a message naming the value; *out untouched. */
    alf_gather_desc behind = young_desc(1 * MM, 1 * MM);
    behind.receivers.lo[2] = -0.25;
    alf_gather_desc with_tx = young_desc(1 * MM, 1 * MM);
    alf_transformer *t = NULL;
    alf_transformer_create(&with_tx.occ.x, 550e-9, &t, NULL);
    with_tx.tx = t;
    alf_gather_desc nan_box = young_desc(1 * MM, 1 * MM);
    nan_box.receivers.hi[0] = NAN;
    alf_gather_desc flat_box = young_desc(1 * MM, 1 * MM);
    flat_box.receivers.lo[1] = 2 * MM;
    alf_gather_desc bad_slit = young_desc(1 * MM, 1 * MM);
    bad_slit.occ.y.width = -0.035 * MM;
    alf_gather_desc bad_tol = young_desc(1 * MM, 1 * MM);
    bad_tol.tol = 2.0;
    alf_gather_desc ok = young_desc(1 * MM, 1 * MM);
    struct { const char *name; const alf_gather_desc *d; double lo, hi, thr; alf_result code; const char *want; } bad[] = {
        { "lo = hi", &ok, 500, 500, 0, ALF_ERR_PARAM, "hi_nm = 500" },
        { "lo > hi", &ok, 780, 380, 0, ALF_ERR_PARAM, "hi_nm = 380" },
        { "lo NaN", &ok, NAN, 780, 0, ALF_ERR_PARAM, "lo_nm = nan" },
        { "lo = -1", &ok, -1, 780, 0, ALF_ERR_PARAM, "lo_nm = -1" },
        { "hi inf", &ok, 380, INFINITY, 0, ALF_ERR_PARAM, "hi_nm = inf" },
        { "threshold NaN", &ok, 380, 780, NAN, ALF_ERR_PARAM, "max_delta_e = nan" },
        { "box behind the occluder", &behind, 380, 780, 0, ALF_ERR_GEOMETRY, "Z = -0.25" },
        { "a transformer given", &with_tx, 380, 780, 0, ALF_ERR_PARAM, "d->tx must be NULL" },
        { "box NaN", &nan_box, 380, 780, 0, ALF_ERR_PARAM, "axis 0 = [-0.001, nan]" },
        { "box empty", &flat_box, 380, 780, 0, ALF_ERR_PARAM, "axis 1 = [0.002, 0.001]" },
        { "negative slit width", &bad_slit, 380, 780, 0, ALF_ERR_PARAM, "slit width = -3.5e-05" },
        { "tolerance 2", &bad_tol, 380, 780, 0, ALF_ERR_PARAM, "tolerance = 2" },
        { "deep red, 31 not balanced", &ok, 660, 700, 0, ALF_ERR_PARAM, "green channel" },
        { "d NULL", NULL, 380, 780, 0, ALF_ERR_PARAM, "gather desc d is NULL" },
    };
    alf_spectrum_choice keep;
    memset(&keep, 0x5a, sizeof keep);
    for (unsigned i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        alf_spectrum_choice out = keep;
        memset(&err, 0, sizeof err);
        r = alf_spectrum_choose(bad[i].d, bad[i].lo, bad[i].hi, bad[i].thr, &out, &err);
        char what[96];
        snprintf(what, sizeof what, "choose: rejects %s", bad[i].name);
        check_true(what, r == bad[i].code && err.code == r && contains(err.msg, bad[i].want) &&
                             memcmp(&out, &keep, sizeof out) == 0, err.msg);
        if (alf_spectrum_choose(bad[i].d, bad[i].lo, bad[i].hi, bad[i].thr, &out, NULL) != bad[i].code)
            check_true(what, 0, "err = NULL changed the result");
    }
    r = alf_spectrum_choose(&ok, 380, 780, 0, NULL, &err);
    check_true("choose: rejects out NULL", r == ALF_ERR_PARAM && contains(err.msg, "out is NULL"), err.msg);
    alf_transformer_destroy(t);
}

int main(void)
{
    double t0 = now_s();
    test_cmf();
    test_srgb();
    test_delta_e();
    test_spectrum();
    test_choose();
    printf("(%.2f s)\n", now_s() - t0);
    return check_summary("test_spectrum");
}
