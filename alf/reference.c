/* reference.c - the Fourier-optics reference of physics.md section 6:
 * Fresnel integrals, the paraxial slit formula built on them, and a direct
 * Rayleigh-Sommerfeld quadrature. Nothing here uses the ALF path (Wigner
 * transformers, gather), so the two can check each other. */
#include "alf.h"

#include <complex.h>
#include <math.h>

#define REF_PI 3.14159265358979323846

/* ------------------------------------------------------ Fresnel integrals */

/* Below this |x| the power series; above, the continued fraction. At x = 2
 * the largest series term is ~1e2 (digits lost to cancellation: ~1e-14) and
 * the fraction converges in well under the iteration cap. */
#define FRESNEL_SERIES_MAX 2.0
#define FRESNEL_CF_MAX_ITER 400

/* C + iS = x sum_k (i u)^k / (k! (2k + 1)), u = pi x^2 / 2: even k feed C,
 * odd k feed S, with alternating signs. */
static void fresnel_series(double x, double *c, double *s)
{
    double u = 0.5 * REF_PI * x * x;
    double term = x;            /* x u^k / k! */
    double sc = 0.0, ss = 0.0;
    for (int k = 0; k < 200; k++) {
        double t = term / (2 * k + 1);
        switch (k & 3) {
        case 0: sc += t; break;
        case 1: ss += t; break;
        case 2: sc -= t; break;
        default: ss -= t; break;
        }
        if (k > u && t < 1e-18 * fabs(x)) break;
        term *= u / (k + 1);
    }
    *c = sc;
    *s = ss;
}

/* exp(i pi x^2 / 2) with x^2 reduced modulo 4 before it meets pi: at x = 50
 * the phase is ~4e3 rad, and multiplying an unreduced x^2 by a rounded pi
 * would lose digits there needlessly. x^2 = hi + lo exactly (fma). */
static double complex fresnel_phase(double x)
{
    double hi = x * x;
    double lo = fma(x, x, -hi);
    double red = fmod(hi, 4.0) + lo;
    double a = 0.5 * REF_PI * red;
    return cos(a) + I * sin(a);
}

/* With z = (sqrt(pi)/2)(1 - i) x, C + iS = (1 + i)/2 erf(z), and for Re z > 0
 * erfc(z) = exp(-z^2)/sqrt(pi) K(z), K = 1/(z + (1/2)/(z + 1/(z + (3/2)/(z + ...)))),
 * here exp(-z^2) = exp(i pi x^2/2). K is evaluated by the modified Lentz
 * method, in explicit real arithmetic: the library's complex division guards
 * against overflow that cannot occur here and made a call ~3x slower. At
 * x = 2 it takes 74 terms, at x = 3 31, at x = 50 7. */
static double complex cdiv_plain(double complex a, double complex b)
{
    double br = creal(b), bi = cimag(b), n = br * br + bi * bi;
    double ar = creal(a), ai = cimag(a);
    return ((ar * br + ai * bi) + I * (ai * br - ar * bi)) / n;
}

static void fresnel_cf(double x, double *c, double *s)
{
    const double tiny = 1e-150;    /* squared below, so kept above sqrt(DBL_MIN) */
    double zr = 0.5 * sqrt(REF_PI) * x, zi = -zr;       /* z = zr + i zi */
    double fr = zr, fi = zi, cr = zr, ci = zi, dr = 0.0, di = 0.0;
    for (int j = 1; j <= FRESNEL_CF_MAX_ITER; j++) {
        double a = 0.5 * j;
        /* d = 1/(z + a d) */
        dr = zr + a * dr;
        di = zi + a * di;
        double n = dr * dr + di * di;
        if (n < tiny * tiny) { dr = tiny; di = 0.0; n = tiny * tiny; }
        dr /= n;
        di = -di / n;
        /* c = z + a/c */
        double m = cr * cr + ci * ci;
        if (m < tiny * tiny) { cr = tiny; ci = 0.0; m = tiny * tiny; }
        double icr = cr / m, ici = -ci / m;
        cr = zr + a * icr;
        ci = zi + a * ici;
        double er = cr * dr - ci * di, ei = cr * di + ci * dr;   /* delta = c d */
        double tr = fr * er - fi * ei;
        fi = fr * ei + fi * er;
        fr = tr;
        if ((er - 1.0) * (er - 1.0) + ei * ei < 1e-32) break;
    }
    double complex erfc_z = cdiv_plain(fresnel_phase(x), sqrt(REF_PI) * (fr + I * fi));
    /* (1 + i)/2 (p + i q) with p + i q = 1 - erfc(z). */
    double p = 1.0 - creal(erfc_z), q = -cimag(erfc_z);
    *c = 0.5 * (p - q);
    *s = 0.5 * (p + q);
}

void alf_fresnel(double x, double *c, double *s)
{
    double ax = fabs(x), cv, sv;
    if (isnan(x)) {
        cv = sv = x;
    } else if (isinf(x)) {
        cv = sv = 0.5;
    } else if (ax <= FRESNEL_SERIES_MAX) {
        fresnel_series(ax, &cv, &sv);
    } else {
        fresnel_cf(ax, &cv, &sv);
    }
    /* Both are odd. */
    if (x < 0) { cv = -cv; sv = -sv; }
    if (c) *c = cv;
    if (s) *s = sv;
}

/* ------------------------------------------------------ paraxial slits */

double alf_ref_slits_1d(const alf_slit *slits, int n, double lambda, double Z,
                        double xs, double zs, double theta0, double X)
{
    if (!(Z > 0.0) || !(lambda > 0.0) || n <= 0 || !slits) return 0.0;

    /* Completing the square in the source and receiver phases leaves a single
     * quadratic phase about x_c with curvature 1/Z_eff (physics.md section 6). */
    double zeff, xc, gain;
    if (zs > 0.0) {
        zeff = Z * zs / (Z + zs);
        xc = zeff * (xs / zs + X / Z);
        gain = zs / (zs + Z);
    } else {
        zeff = Z;
        xc = X - theta0 * Z;
        gain = 1.0;
    }
    double scale = sqrt(2.0 / (lambda * zeff));
    double re = 0.0, im = 0.0;
    for (int i = 0; i < n; i++) {
        double c0, s0, c1, s1;
        alf_fresnel(scale * (slits[i].center - 0.5 * slits[i].width - xc), &c0, &s0);
        alf_fresnel(scale * (slits[i].center + 0.5 * slits[i].width - xc), &c1, &s1);
        re += c1 - c0;
        im += s1 - s0;
    }
    return gain * 0.5 * (re * re + im * im);
}

/* ------------------------------------------------ Rayleigh-Sommerfeld */

/* 8-point Gauss-Legendre on [-1, 1], positive half (nodes, weights), to 21
 * digits from mpmath (roots of P_8 by findroot, w = 2/((1 - x^2) P_8'(x)^2)). */
#define GL_N 8
static const double gl_x[GL_N / 2] = {
    0.183434642495649807836, 0.525532409916328990818,
    0.796666477413626727966, 0.960289856497536287172,
};
static const double gl_w[GL_N / 2] = {
    0.362683783378361990213, 0.313706645877887269069,
    0.222381034453374482052, 0.101228536290376258666,
};

/* One axis of the phase-gradient bound: the receiver (or source) at
 * coordinate p along the axis, at perpendicular distance between dmin and
 * dmax (over the rectangle's other axis) and normal distance h. */
typedef struct rs_axis {
    double p, dmin, dmax, h;        /* receiver */
    double ps, dsmin, dsmax, hs;    /* source, hs = 0: plane wave */
} rs_axis;

/* Bounds of u / sqrt(u^2 + d^2 + h^2) over d in [dmin, dmax]. */
static double dir_sup(double u, double dmin, double dmax, double h)
{
    double d = u >= 0.0 ? dmin : dmax;
    return u / sqrt(u * u + d * d + h * h);
}

static double dir_inf(double u, double dmin, double dmax, double h)
{
    double d = u >= 0.0 ? dmax : dmin;
    return u / sqrt(u * u + d * d + h * h);
}

/* Upper bound of |d(r + rho)/dx| over [a, b] x (the other axis): each
 * direction cosine (x - p)/r grows with x, so the sum is largest at b and
 * smallest at a. */
static double rs_grad(const rs_axis *ax, double a, double b)
{
    double hi = dir_sup(b - ax->p, ax->dmin, ax->dmax, ax->h);
    double lo = dir_inf(a - ax->p, ax->dmin, ax->dmax, ax->h);
    if (ax->hs > 0.0) {
        hi += dir_sup(b - ax->ps, ax->dsmin, ax->dsmax, ax->hs);
        lo += dir_inf(a - ax->ps, ax->dsmin, ax->dsmax, ax->hs);
    }
    return fmax(fabs(hi), fabs(lo));
}

/* The end of the sub-interval starting at a over which the phase k(r + rho)
 * changes by at most phi (bound: max gradient over it times its length).
 * The first guess uses the gradient at a alone, so that cells follow the
 * local gradient: a near-zone aperture (gradient ~ |x|) then needs half the
 * cells per axis that the maximum over the whole rectangle would ask for.
 * Shrinking to phi/g can only lower the bound over the shorter interval, so
 * the test after one shrink passes; the loop cap is for rounding. */
static double rs_next(const rs_axis *ax, double k, double phi, double a, double end)
{
    double len = end - a;
    double g0 = k * rs_grad(ax, a, a);
    if (g0 * len > phi) len = phi / g0;
    for (int it = 0; it < 4; it++) {
        double g = k * rs_grad(ax, a, a + len);
        if (g * len <= phi) break;
        len = phi / g;
    }
    /* An absurd k could make the step vanish below a's ulp: never hang. */
    if (!(a + len > a)) return end;
    return a + len < end ? a + len : end;
}

/* Distance from q to [lo, hi] (0 inside) and to its far end. */
static void span_dist(double q, double lo, double hi, double *dmin, double *dmax)
{
    *dmin = q < lo ? lo - q : (q > hi ? q - hi : 0.0);
    *dmax = fmax(fabs(lo - q), fabs(hi - q));
}

/* Nodes and weights of the Gauss-Legendre rule on [a, b]. */
static void gl_map(double a, double b, double x[GL_N], double w[GL_N])
{
    double m = 0.5 * (a + b), hw = 0.5 * (b - a);
    for (int i = 0; i < GL_N / 2; i++) {
        x[GL_N / 2 - 1 - i] = m - hw * gl_x[i];
        x[GL_N / 2 + i] = m + hw * gl_x[i];
        w[GL_N / 2 - 1 - i] = w[GL_N / 2 + i] = hw * gl_w[i];
    }
}

typedef struct rs_ctx {
    double k, X, Y, Z, R0;
    int point;
    double xs, ys, zs, Rs0;
} rs_ctx;

/* Sum over one sub-cell of w t U_in exp(ikr) Z/r^2, phases relative to the
 * distances R0 (receiver to the occluder origin) and Rs0 (source to it):
 * r - R0 = (x(x - 2X) + y(y - 2Y))/(r + R0) keeps full relative precision
 * where r itself (~1 m) would leave ~1e-9 rad of rounding in k r. */
static double complex rs_cell(const rs_ctx *g, const double xn[GL_N], const double wx[GL_N],
                              const double yn[GL_N], const double wy[GL_N])
{
    double complex sum = 0.0;
    double Z2 = g->Z * g->Z, zs2 = g->zs * g->zs;
    for (int i = 0; i < GL_N; i++) {
        double x = xn[i];
        double dx2 = (x - g->X) * (x - g->X), ex = x * (x - 2.0 * g->X);
        double dxs2 = (x - g->xs) * (x - g->xs), exs = x * (x - 2.0 * g->xs);
        double complex row = 0.0;
        for (int j = 0; j < GL_N; j++) {
            double y = yn[j], dy = y - g->Y;
            double r2 = dx2 + dy * dy + Z2, r = sqrt(r2);
            double path = (ex + y * (y - 2.0 * g->Y)) / (r + g->R0);
            double amp = wy[j] * g->Z / r2;
            if (g->point) {
                double dys = y - g->ys;
                double rho = sqrt(dxs2 + dys * dys + zs2);
                path += (exs + y * (y - 2.0 * g->ys)) / (rho + g->Rs0);
                amp *= g->zs / rho;
            }
            double ph = g->k * path;
            row += amp * (cos(ph) + I * sin(ph));
        }
        sum += wx[i] * row;
    }
    return sum;
}

/* The kernel is physics.md's, first Rayleigh-Sommerfeld for kr >> 1: the
 * exact one carries a further factor (1 + i/(kr)), a relative correction
 * lambda/(2 pi r) ~ 1e-5 at 10 mm (mostly a phase) left out here. */
double alf_ref_rs(const alf_rect2 *rects, int n, double lambda,
                  double xs, double ys, double zs,
                  double X, double Y, double Z, double per_rad)
{
    if (!(Z > 0.0) || !(lambda > 0.0) || n <= 0 || !rects) return 0.0;
    if (!(per_rad > 0.0)) per_rad = 4.0;

    rs_ctx g = { .k = 2.0 * REF_PI / lambda, .X = X, .Y = Y, .Z = Z,
                 .R0 = sqrt(X * X + Y * Y + Z * Z), .point = zs > 0.0 };
    if (g.point) {
        g.xs = xs; g.ys = ys; g.zs = zs;
        g.Rs0 = sqrt(xs * xs + ys * ys + zs * zs);
    }
    /* GL_N nodes per cell at per_rad nodes per radian. */
    double phi = GL_N / per_rad;

    double complex total = 0.0;
    for (int q = 0; q < n; q++) {
        double x0 = rects[q].cx - 0.5 * fabs(rects[q].wx), x1 = x0 + fabs(rects[q].wx);
        double y0 = rects[q].cy - 0.5 * fabs(rects[q].wy), y1 = y0 + fabs(rects[q].wy);
        if (!(x1 > x0) || !(y1 > y0)) continue;

        rs_axis ax = { .p = X, .h = Z }, ay = { .p = Y, .h = Z };
        span_dist(Y, y0, y1, &ax.dmin, &ax.dmax);
        span_dist(X, x0, x1, &ay.dmin, &ay.dmax);
        if (g.point) {
            ax.ps = xs; ax.hs = zs;
            ay.ps = ys; ay.hs = zs;
            span_dist(ys, y0, y1, &ax.dsmin, &ax.dsmax);
            span_dist(xs, x0, x1, &ay.dsmin, &ay.dsmax);
        }

        double complex acc = 0.0;
        for (double xa = x0; xa < x1;) {
            double xb = rs_next(&ax, g.k, phi, xa, x1);
            double xn[GL_N], wx[GL_N];
            gl_map(xa, xb, xn, wx);
            /* y cells are recomputed per x strip rather than stored: a few
             * square roots each, against 64 nodes of sqrt and sincos. */
            for (double ya = y0; ya < y1;) {
                double yb = rs_next(&ay, g.k, phi, ya, y1);
                double yn[GL_N], wy[GL_N];
                gl_map(ya, yb, yn, wy);
                acc += rs_cell(&g, xn, wx, yn, wy);
                ya = yb;
            }
            xa = xb;
        }
        total += acc;
    }
    /* U = total / (i lambda); only |U|^2 is returned. */
    double re = creal(total), im = cimag(total);
    return (re * re + im * im) / (lambda * lambda);
}
