/* spectrum.c - wavelengths, CIE 1931 colour matching and sRGB (physics.md
 * section 7). No tables: the CMFs are an analytic fit and the sRGB matrices
 * follow from the standard's primaries. */
#include "alf.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* ------------------------------------------------ colour matching */

/* Wyman, Sloan, Shirley, "Simple Analytic Approximations to the CIE XYZ
 * Color Matching Functions", JCGT 2(2), 2013: the multi-lobe fit of CIE 1931
 * 2-degree, each lobe a Gaussian with different widths either side of its
 * centre. The paper gives inverse widths; they are kept as printed. */
static double lobe(double nm, double mu, double inv_lo, double inv_hi)
{
    double t = (nm - mu) * (nm < mu ? inv_lo : inv_hi);
    return exp(-0.5 * t * t);
}

void alf_cie_xyz(double lambda_nm, double xyz[3])
{
    double l = lambda_nm;
    xyz[0] = 0.362 * lobe(l, 442.0, 0.0624, 0.0374) + 1.056 * lobe(l, 599.8, 0.0264, 0.0323)
           - 0.065 * lobe(l, 501.1, 0.0490, 0.0382);
    xyz[1] = 0.821 * lobe(l, 568.8, 0.0213, 0.0247) + 0.286 * lobe(l, 530.9, 0.0613, 0.0322);
    xyz[2] = 1.217 * lobe(l, 437.0, 0.0845, 0.0278) + 0.681 * lobe(l, 459.0, 0.0385, 0.0725);
}

/* ------------------------------------------------------------ sRGB */

/* Linear sRGB <-> XYZ from IEC 61966-2-1's primaries (0.64, 0.33),
 * (0.30, 0.60), (0.15, 0.06) and white D65 (0.3127, 0.3290), solved in 40
 * digits (mpmath) and rounded: the two are inverse to ~1e-16, which the
 * standard's 4-digit matrices are not (~1e-4), so a round trip is exact to
 * rounding. The 4-digit values are these rounded. */
static const double rgb_to_xyz[3][3] = {
    { 0.41239079926595951, 0.35758433938387796, 0.18048078840183429 },
    { 0.21263900587151036, 0.71516867876775592, 0.072192315360733714 },
    { 0.019330818715591849, 0.11919477979462599, 0.95053215224966059 },
};
static const double xyz_to_rgb[3][3] = {
    { 3.2409699419045213, -1.5373831775700935, -0.49861076029300327 },
    { -0.96924363628087984, 1.8759675015077206, 0.041555057407175612 },
    { 0.055630079696993608, -0.20397695888897657, 1.0569715142428786 },
};

static void mat3_apply(const double m[3][3], const double v[3], double dest[3])
{
    double a = v[0], b = v[1], c = v[2];   /* v may alias dest */
    for (int i = 0; i < 3; i++) dest[i] = m[i][0] * a + m[i][1] * b + m[i][2] * c;
}

void alf_xyz_to_linear_srgb(const double xyz[3], double rgb[3])
{
    mat3_apply(xyz_to_rgb, xyz, rgb);
}

void alf_linear_srgb_to_xyz(const double rgb[3], double xyz[3])
{
    mat3_apply(rgb_to_xyz, rgb, xyz);
}

double alf_srgb_encode(double linear)
{
    /* The range is [0, 1]: clamp (NaN to 0), and return 1 exactly at 1,
     * where 1.055 - 0.055 in doubles is one ulp short. */
    if (!(linear > 0.0)) return 0.0;
    if (linear >= 1.0) return 1.0;
    if (linear <= 0.0031308) return 12.92 * linear;
    return 1.055 * pow(linear, 1.0 / 2.4) - 0.055;
}

/* CIE 1976 f(t): cube root above (6/29)^3, its tangent line below. */
static double lab_f(double t)
{
    const double d = 6.0 / 29.0;
    if (t > d * d * d) return cbrt(t);
    return t / (3.0 * d * d) + 4.0 / 29.0;
}

static void linear_srgb_to_lab(const double rgb[3], double lab[3])
{
    /* The white is linear sRGB (1, 1, 1) through the same matrix, so white
     * maps to L* = 100, a* = b* = 0 exactly rather than to ~1e-4 of a D65
     * XYZ rounded elsewhere. */
    static const double one[3] = { 1.0, 1.0, 1.0 };
    double w[3], xyz[3];
    alf_linear_srgb_to_xyz(one, w);
    alf_linear_srgb_to_xyz(rgb, xyz);
    double fx = lab_f(xyz[0] / w[0]), fy = lab_f(xyz[1] / w[1]), fz = lab_f(xyz[2] / w[2]);
    lab[0] = 116.0 * fy - 16.0;
    lab[1] = 500.0 * (fx - fy);
    lab[2] = 200.0 * (fy - fz);
}

double alf_delta_e76(const double rgb_a[3], const double rgb_b[3])
{
    double a[3], b[3];
    linear_srgb_to_lab(rgb_a, a);
    linear_srgb_to_lab(rgb_b, b);
    double dl = a[0] - b[0], da = a[1] - b[1], db = a[2] - b[2];
    return sqrt(dl * dl + da * da + db * db);
}

/* ------------------------------------------------------- spectrum */

alf_result alf_spectrum_make(alf_spectrum *s, int n, double lo_nm, double hi_nm, alf_error *err)
{
    static const char *chan[3] = { "red", "green", "blue" };
    if (n < 1 || n > ALF_MAX_WAVELENGTHS) {
        if (err) {
            err->code = ALF_ERR_PARAM;
            snprintf(err->msg, sizeof err->msg,
                     "spectrum: wavelength count n = %d is out of range [1, %d]", n, ALF_MAX_WAVELENGTHS);
        }
        return ALF_ERR_PARAM;
    }
    if (!isfinite(lo_nm) || !(lo_nm > 0.0)) {
        if (err) {
            err->code = ALF_ERR_PARAM;
            snprintf(err->msg, sizeof err->msg,
                     "spectrum: lo_nm = %g must be a finite wavelength > 0 nm", lo_nm);
        }
        return ALF_ERR_PARAM;
    }
    if (!s) {
        if (err) {
            err->code = ALF_ERR_PARAM;
            snprintf(err->msg, sizeof err->msg, "spectrum: output s is NULL");
        }
        return ALF_ERR_PARAM;
    }

    /* Built aside and copied on success: a rejected call leaves *s as it was. */
    alf_spectrum out;
    memset(&out, 0, sizeof out);
    out.n = n;
    if (n == 1) {
        out.lambda[0] = lo_nm * 1e-9;
        out.weight[0][0] = out.weight[0][1] = out.weight[0][2] = 1.0;
        *s = out;
        return ALF_OK;
    }

    /* Equal bins require a range; hi == lo would make every bin empty. */
    if (!isfinite(hi_nm) || !(hi_nm > lo_nm)) {
        if (err) {
            err->code = ALF_ERR_PARAM;
            snprintf(err->msg, sizeof err->msg,
                     "spectrum: hi_nm = %g must be finite and exceed lo_nm = %g for n = %d wavelengths",
                     hi_nm, lo_nm, n);
        }
        return ALF_ERR_PARAM;
    }

    /* Midpoint rule of the CMF integral per bin, into linear sRGB. */
    double bin = (hi_nm - lo_nm) / n, sum[3] = { 0.0, 0.0, 0.0 };
    for (int i = 0; i < n; i++) {
        double nm = lo_nm + (i + 0.5) * bin, xyz[3];
        out.lambda[i] = nm * 1e-9;
        alf_cie_xyz(nm, xyz);
        for (int c = 0; c < 3; c++) xyz[c] *= bin;
        alf_xyz_to_linear_srgb(xyz, out.weight[i]);
        for (int c = 0; c < 3; c++) sum[c] += out.weight[i][c];
    }
    /* White balance to the equal-energy source, per channel. A set whose
     * light gives a channel no net positive response (a deep-red range, or
     * n = 2 over the visible: the sRGB of spectral colours goes negative)
     * cannot be balanced: dividing by it would flip or blow up the channel. */
    for (int c = 0; c < 3; c++) {
        if (!(sum[c] > 0.0) || !isfinite(sum[c])) {
            if (err) {
                err->code = ALF_ERR_PARAM;
                snprintf(err->msg, sizeof err->msg,
                         "spectrum: n = %d wavelengths over [lo_nm, hi_nm] = [%g, %g] give the %s channel "
                         "a net response of %g, which cannot be white-balanced (use more wavelengths or a "
                         "wider range)",
                         n, lo_nm, hi_nm, chan[c], sum[c]);
            }
            return ALF_ERR_PARAM;
        }
    }
    for (int i = 0; i < n; i++)
        for (int c = 0; c < 3; c++) out.weight[i][c] /= sum[c];
    *s = out;
    return ALF_OK;
}

void alf_spectrum_resolve(const alf_spectrum *s, const double *irradiance, double rgb[3])
{
    rgb[0] = rgb[1] = rgb[2] = 0.0;
    for (int i = 0; i < s->n; i++)
        for (int c = 0; c < 3; c++) rgb[c] += s->weight[i][c] * irradiance[i];
}
