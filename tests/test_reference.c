/* test_reference.c - the Fourier-optics reference against independent values:
 * mpmath's Fresnel integrals, Gauss-Legendre quadratures written here (not
 * the library's), closed forms, and the paraxial limit of Rayleigh-Sommerfeld. */
#include "alf.h"
#include "check.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <time.h>

#define PI 3.14159265358979323846

/* C(x), S(x) from mpmath 1.3.0 at 40 digits (mp.fresnelc, mp.fresnels, the
 * pi t^2/2 convention: C(1) = 0.7798934004, S(1) = 0.4382591474), printed to
 * 18 digits by
 *   python3 -c "import mpmath as mp; mp.mp.dps = 40; x = mp.mpf(repr(X));
 *               print('%.17e, %.17e' % (mp.fresnelc(x), mp.fresnels(x)))"
 * for each X below. */
static const double fresnel_table[][3] = {
    {0.0, 0.00000000000000000e+00, 0.00000000000000000e+00},
    {1e-08, 1.00000000000000002e-08, 5.23598775598298905e-25},
    {0.0001, 9.99999999999999912e-05, 5.23598775598298879e-13},
    {0.01, 9.99999997532598911e-03, 5.23598774675493055e-07},
    {0.05, 4.99999228937706638e-02, 6.54497748556154242e-05},
    {0.1, 9.99975326270850645e-02, 5.23589547612210546e-04},
    {0.123456789, 1.23449712750858712e-01, 9.85203107000633214e-04},
    {0.2, 1.99921057594453083e-01, 4.18760916165676188e-03},
    {0.3, 2.99400976052047185e-01, 1.41169980065765852e-02},
    {0.4, 3.97480759172359421e-01, 3.33594326606131836e-02},
    {0.5, 4.92344225871446384e-01, 6.47324328599992727e-02},
    {0.6, 5.81095446991652276e-01, 1.10540207359386966e-01},
    {0.7, 6.59652351904510437e-01, 1.72136457863477449e-01},
    {0.8, 7.22844171896356080e-01, 2.49341393053917781e-01},
    {0.9, 7.64823021273326464e-01, 3.39776344393140195e-01},
    {1.0, 7.79893400376822865e-01, 4.38259147390354764e-01},
    {1.1, 7.63806666062011974e-01, 5.36497911096820435e-01},
    {1.2, 7.15437722923073394e-01, 6.23400918546249683e-01},
    {1.3, 6.38550454727029204e-01, 6.86333285534650117e-01},
    {1.4, 5.43095783546256428e-01, 7.13525077363412086e-01},
    {1.5, 4.45261176039821516e-01, 6.97504960082093062e-01},
    {1.6, 3.65461683440487684e-01, 6.38887683509380855e-01},
    {1.7, 3.23826876003900255e-01, 5.49195940321568488e-01},
    {1.8, 3.33632927221557074e-01, 4.50938769267583084e-01},
    {1.9, 3.94470534891522950e-01, 3.73347317816981161e-01},
    {2.0, 4.88253406075340735e-01, 3.43415678363698240e-01},
    {2.1, 5.81564135060833931e-01, 3.74273359378103687e-01},
    {2.25, 6.40124209946554612e-01, 5.05302226823693745e-01},
    {2.4, 5.54961405856428169e-01, 6.19689964945683625e-01},
    {2.5, 4.57413009641777057e-01, 6.19181755819592894e-01},
    {2.6, 3.88937496191969045e-01, 5.49989323152719423e-01},
    {2.75, 4.23263796283662785e-01, 4.13990901475781992e-01},
    {3.0, 6.05720789297685580e-01, 4.96312998967375019e-01},
    {3.25, 4.26338655598020755e-01, 5.64221199567141340e-01},
    {3.5, 5.32572435028000890e-01, 4.15248011972437547e-01},
    {4.0, 4.98426033038177618e-01, 4.20515754246928442e-01},
    {4.5, 5.26025915053538795e-01, 4.34272975048703602e-01},
    {5.0, 5.63631188704012187e-01, 4.99191381917116872e-01},
    {6.0, 4.99531467855501121e-01, 4.46960761236930293e-01},
    {7.0, 5.45467092546969790e-01, 4.99704789453446763e-01},
    {7.5, 5.16018250152336377e-01, 4.60701232946830630e-01},
    {8.0, 4.99802180377197147e-01, 4.60214214393014465e-01},
    {9.0, 5.35366127468119846e-01, 4.99861045629684919e-01},
    {10.0, 4.99898694205515748e-01, 4.68169978584882240e-01},
    {12.5, 5.09696907669700439e-01, 4.76454042741099149e-01},
    {15.0, 5.21220531674373433e-01, 4.99969979809702758e-01},
    {20.0, 4.99987334972344377e-01, 4.84084535925953907e-01},
    {25.0, 5.12732385539770186e-01, 4.99993515469476180e-01},
    {31.4159, 4.89889326312532791e-01, 5.00658953843034604e-01},
    {40.0, 4.99998416857445449e-01, 4.92042253790273110e-01},
    {45.5, 4.97323808898723019e-01, 5.06463707628291959e-01},
    {50.0, 4.99999189430727964e-01, 4.93633802585938752e-01},
};

#define N_TABLE ((int)(sizeof fresnel_table / sizeof fresnel_table[0]))

/* --------------------------------------------- the tests' own quadrature */

/* Gauss-Legendre rule of order n <= 32 on [-1, 1], by Newton's method on the
 * three-term recurrence: independent of the library's tabulated 8-point rule. */
typedef struct gl_rule { int n; double x[32], w[32]; } gl_rule;

static void gl_make(gl_rule *g, int n)
{
    g->n = n;
    for (int i = 0; i < n; i++) {
        double x = cos(PI * (i + 0.75) / (n + 0.5)), dp = 1.0;
        for (int it = 0; it < 100; it++) {
            double p0 = 1.0, p1 = x;
            for (int k = 2; k <= n; k++) {
                double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = n * (x * p1 - p0) / (x * x - 1.0);
            double dx = p1 / dp;
            x -= dx;
            if (fabs(dx) < 1e-16) break;
        }
        g->x[i] = x;
        g->w[i] = 2.0 / ((1.0 - x * x) * dp * dp);
    }
}

/* int_0^x exp(i pi t^2/2) dt, panels of at most 0.5 rad of phase each. */
static double complex fresnel_quad(const gl_rule *g, double x)
{
    int m = (int)ceil(x * PI * x / 0.5) + 1;
    double h = x / m;
    double complex sum = 0.0;
    for (int p = 0; p < m; p++) {
        double mid = (p + 0.5) * h;
        for (int i = 0; i < g->n; i++) {
            double t = mid + 0.5 * h * g->x[i];
            sum += 0.5 * h * g->w[i] * cexp(I * 0.5 * PI * t * t);
        }
    }
    return sum;
}

/* Paraxial 1D field behind slits, summed as phasors without completing the
 * square: U = 1/sqrt(i lambda Z) int t(x) U_in(x) exp(i pi (X - x)^2/(lambda Z)) dx,
 * U_in = exp(i pi (x - xs)^2/(lambda zs)) (point source) or
 * exp(i 2 pi theta0 x / lambda) (plane wave). Returns |U|^2. */
static double slits_direct(const gl_rule *g, const alf_slit *sl, int n, double lambda,
                           double Z, double xs, double zs, double theta0, double X)
{
    double complex sum = 0.0;
    for (int q = 0; q < n; q++) {
        double a = sl[q].center - 0.5 * sl[q].width, b = a + sl[q].width;
        double far = fmax(fabs(X - a), fabs(X - b)) / Z;
        if (zs > 0) far += fmax(fabs(a - xs), fabs(b - xs)) / zs;
        else far += fabs(theta0);
        double grad = 2.0 * PI / lambda * far;
        int m = (int)ceil(grad * (b - a) / 1.0) + 1;
        double h = (b - a) / m;
        for (int p = 0; p < m; p++) {
            double mid = a + (p + 0.5) * h;
            for (int i = 0; i < g->n; i++) {
                double x = mid + 0.5 * h * g->x[i];
                double ph = PI * (X - x) * (X - x) / (lambda * Z);
                if (zs > 0) ph += PI * (x - xs) * (x - xs) / (lambda * zs);
                else ph += 2.0 * PI * theta0 * x / lambda;
                sum += 0.5 * h * g->w[i] * cexp(I * ph);
            }
        }
    }
    return creal(sum * conj(sum)) / (lambda * Z);
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* ------------------------------------------------------------- Fresnel */

static void test_fresnel(const gl_rule *g)
{
    double ec = 0.0, es = 0.0, eodd = 0.0, xc = 0.0, xsv = 0.0;
    for (int i = 0; i < N_TABLE; i++) {
        double x = fresnel_table[i][0], c, s, cm, sm;
        alf_fresnel(x, &c, &s);
        alf_fresnel(-x, &cm, &sm);
        if (fabs(c - fresnel_table[i][1]) > ec) { ec = fabs(c - fresnel_table[i][1]); xc = x; }
        if (fabs(s - fresnel_table[i][2]) > es) { es = fabs(s - fresnel_table[i][2]); xsv = x; }
        /* C and S are odd: at -x, minus mpmath's value at x */
        eodd = fmax(eodd, fmax(fabs(cm + fresnel_table[i][1]), fabs(sm + fresnel_table[i][2])));
    }
    char what[96];
    snprintf(what, sizeof what, "C: max |error| over %d mpmath points (worst x = %g)", N_TABLE, xc);
    check_le(what, ec, 1e-9);
    snprintf(what, sizeof what, "S: max |error| over %d mpmath points (worst x = %g)", N_TABLE, xsv);
    check_le(what, es, 1e-9);
    check_le("fresnel: C(-x), S(-x) vs minus mpmath at x", eodd, 1e-9);

    /* C(1), S(1) as physics.md quotes them, to its 10 digits. */
    double c1, s1;
    alf_fresnel(1.0, &c1, &s1);
    check_near("fresnel: C(1) (physics.md)", c1, 0.7798934004, 5e-11);
    check_near("fresnel: S(1) (physics.md)", s1, 0.4382591474, 5e-11);

    /* A second method: 20-point Gauss-Legendre panels of <= 0.5 rad. */
    static const double xq[] = { 0.37, 1.41, 1.999, 2.001, 3.3, 7.7, 15.2, 33.3 };
    double eq = 0.0;
    for (unsigned i = 0; i < sizeof xq / sizeof xq[0]; i++) {
        double c, s;
        double complex q = fresnel_quad(g, xq[i]);
        alf_fresnel(xq[i], &c, &s);
        eq = fmax(eq, fmax(fabs(c - creal(q)), fabs(s - cimag(q))));
    }
    check_le("fresnel: vs 20-point Gauss-Legendre panels, 8 x to 33.3", eq, 1e-9);

    /* The join of the series and the continued fraction at |x| = 2: across
     * 2 +- 1e-9 C moves by cos(2 pi) 2e-9 and S by sin(2 pi) 2e-9 = 0 (to
     * O(1e-17) for the curvature). A branch offset shows up here. */
    double ca, sa, cb, sb;
    alf_fresnel(2.0 - 1e-9, &ca, &sa);
    alf_fresnel(2.0 + 1e-9, &cb, &sb);
    check_near("fresnel: C jump across the branch join at x = 2", cb - ca, 2e-9, 1e-13);
    check_near("fresnel: S jump across the branch join at x = 2", sb - sa, 0.0, 1e-13);

    /* Limits: C, S -> 1/2 with the asymptote C - 1/2 ~ sin(pi x^2/2)/(pi x). */
    double cl, sl;
    alf_fresnel(1e6 + 0.5, &cl, &sl);
    /* x^2 = 1e12 + 1e6 + 1/4 = 1/4 (mod 4): the phase is pi/8. */
    check_near("fresnel: C(1e6 + 1/2) asymptote", cl, 0.5 + sin(PI / 8) / (PI * (1e6 + 0.5)), 1e-15);
    alf_fresnel(INFINITY, &cl, &sl);
    check_true("fresnel: C(inf) = S(inf) = 1/2", cl == 0.5 && sl == 0.5, "exact");
}

/* --------------------------------------------------------- slits (1D) */

typedef struct slit_case {
    const char *name;
    alf_slit sl[2];
    int n;
    double lambda, Z, xs, zs, theta0, xlo, xhi;
} slit_case;

static void test_slits(const gl_rule *g)
{
    const double mm = 1e-3, nm = 1e-9;
    const slit_case cases[] = {
        { "slits: 0.5 mm slit, 700 nm, 10 mm, plane",
          { { 0, 0.5 * mm } }, 1, 700 * nm, 10 * mm, 0, 0, 0, -0.6 * mm, 0.6 * mm },
        { "slits: 0.5 mm slit, 10 mm, point 0.5 m, xs 0.3 mm",
          { { 0, 0.5 * mm } }, 1, 700 * nm, 10 * mm, 0.3 * mm, 0.5, 0, -0.6 * mm, 0.6 * mm },
        { "slits: 0.5 mm slit, 3 m, plane, theta0 2e-4",
          { { 0.1 * mm, 0.5 * mm } }, 1, 700 * nm, 3.0, 0, 0, 2e-4, -10 * mm, 10 * mm },
        { "slits: Young's 2 x 0.035 mm at +-0.1 mm, 1 m, plane",
          { { -0.1 * mm, 0.035 * mm }, { 0.1 * mm, 0.035 * mm } }, 2, 550 * nm, 1.0, 0, 0, 0,
          -100 * mm, 100 * mm },
        { "slits: Young's, 1 m, point 0.2 m, xs -0.05 mm",
          { { -0.1 * mm, 0.035 * mm }, { 0.1 * mm, 0.035 * mm } }, 2, 550 * nm, 1.0, -0.05 * mm, 0.2, 0,
          -100 * mm, 100 * mm },
        { "slits: Young's, 1 m, plane, theta0 -0.01",
          { { -0.1 * mm, 0.035 * mm }, { 0.1 * mm, 0.035 * mm } }, 2, 550 * nm, 1.0, 0, 0, -0.01,
          -100 * mm, 100 * mm },
    };
    const int npts = 401;
    for (unsigned c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        const slit_case *k = &cases[c];
        double peak = 0.0, err = 0.0;
        for (int i = 0; i < npts; i++) {
            /* An irrational-ish offset keeps the grid off symmetric points. */
            double X = k->xlo + (k->xhi - k->xlo) * (i + 0.318) / npts;
            double ref = alf_ref_slits_1d(k->sl, k->n, k->lambda, k->Z, k->xs, k->zs, k->theta0, X);
            double dir = slits_direct(g, k->sl, k->n, k->lambda, k->Z, k->xs, k->zs, k->theta0, X);
            peak = fmax(peak, dir);
            err = fmax(err, fabs(ref - dir));
        }
        check_le(k->name, err / peak, 1e-7);
    }

    /* Square aperture, plane wave, centre: 4 (C(al)^2 + S(al)^2)^2 with
     * al = h sqrt(2/(lambda Z)); the literals are that formula in mpmath
     * (40 digits) for h = 0.25 mm, 700 nm. */
    static const double zq[3] = { 0.01, 0.02, 3.0 };
    static const double iq[3] = { 1.4246066671062263, 1.4435559972842116, 0.014150325261557045 };
    alf_slit sq = { 0.0, 0.5 * mm };
    for (int i = 0; i < 3; i++) {
        double ix = alf_ref_slits_1d(&sq, 1, 700 * nm, zq[i], 0, 0, 0, 0.0);
        /* the closed form with C, S from the test's own quadrature, not alf_fresnel */
        double al = 0.25 * mm * sqrt(2.0 / (700 * nm * zq[i]));
        double complex q = fresnel_quad(g, al);
        double cs = creal(q) * creal(q) + cimag(q) * cimag(q), closed = 4.0 * cs * cs;
        char what[96];
        snprintf(what, sizeof what, "square centre Z = %g m: Ix Iy vs mpmath", zq[i]);
        check_near(what, ix * ix, iq[i], 1e-9 * iq[i]);
        snprintf(what, sizeof what, "square centre Z = %g m: 4(C^2+S^2)^2 by quadrature vs mpmath", zq[i]);
        check_near(what, closed, iq[i], 1e-12 * iq[i]);
    }

    /* No occluder in effect: a slit 1 m wide. The edges' ripple is
     * ~ sqrt(2)/(pi w) ~ 3e-4 in field at w ~ 1.6e3 (point source) and less
     * for the plane wave; 1e-3 of the open value bounds it. */
    alf_slit wide = { 0.0, 1.0 };
    double ip = alf_ref_slits_1d(&wide, 1, 550 * nm, 1.0, 0, 0, 0, 1 * mm);
    check_near("slits: open limit, plane wave -> 1", ip, 1.0, 1e-3);
    double is = alf_ref_slits_1d(&wide, 1, 550 * nm, 1.0, 0.0, 0.5, 0, 1 * mm);
    check_near("slits: open limit, point 0.5 m, Z 1 m -> zs/(zs+Z)", is, 0.5 / 1.5, 1e-3 / 3);
}

/* ------------------------------------------------ Rayleigh-Sommerfeld */

static double cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* Paraxial 2D irradiance of rectangles that form a separable mask
 * (xs[] x ys[]), as the product of the two 1D references. */
static double paraxial_2d(const alf_slit *sx, int nx, const alf_slit *sy, int ny, double lambda,
                          double xs, double ys, double zs, double X, double Y, double Z)
{
    return alf_ref_slits_1d(sx, nx, lambda, Z, xs, zs, 0.0, X) *
           alf_ref_slits_1d(sy, ny, lambda, Z, ys, zs, 0.0, Y);
}

static void test_rs(void)
{
    const double mm = 1e-3, nm = 1e-9, deg = PI / 180.0;
    char what[128];

    /* Far zone, 0.5 mm square at 3 m, 700 nm. Beyond paraxial, |U|^2 carries
     * (Z/r)^4 ~ 1 - 2 theta^2 (obliquity and 1/r) and a phase error
     * k rho^4/(8 Z^3) < 1e-5 rad: at <= 0.06 degrees, 2 theta^2 = 2e-6. */
    alf_rect2 sq = { 0, 0, 0.5 * mm, 0.5 * mm };
    alf_slit s1 = { 0, 0.5 * mm };
    {
        double peak = paraxial_2d(&s1, 1, &s1, 1, 700 * nm, 0, 0, 0, 0, 0, 3.0);
        double pts[][2] = { { 0, 0 }, { 3.0 * tan(0.05 * deg), 0 },
                            { 3.0 * tan(0.05 * deg), 3.0 * tan(0.03 * deg) } };
        for (int i = 0; i < 3; i++) {
            double rs = alf_ref_rs(&sq, 1, 700 * nm, 0, 0, 0, pts[i][0], pts[i][1], 3.0, 0);
            double px = paraxial_2d(&s1, 1, &s1, 1, 700 * nm, 0, 0, 0, pts[i][0], pts[i][1], 3.0);
            snprintf(what, sizeof what, "rs: 0.5 mm square 3 m, (%.3g, %.3g) mm vs paraxial / peak",
                     pts[i][0] / mm, pts[i][1] / mm);
            check_le(what, fabs(rs - px) / peak, 1e-5);
        }
    }

    /* Young's holes (0.035 mm squares at +-0.1 mm, 1 m, 550 nm): the mask is
     * separable, so paraxial = two slits in x times one slit in y; the two
     * holes' relative phase is what this checks. At theta^2 <= 3.4e-5 the
     * models differ by the obliquity, 2 theta^2 = 6.8e-5 relative, and the
     * fringe phase, k d X theta^2/2 = 1.9e-4 rad at X = 5 mm: measured 1.8e-4
     * of the value there, 7.8e-5 of the peak. */
    alf_rect2 yh[2] = { { -0.1 * mm, 0, 0.035 * mm, 0.035 * mm }, { 0.1 * mm, 0, 0.035 * mm, 0.035 * mm } };
    alf_slit ysx[2] = { { -0.1 * mm, 0.035 * mm }, { 0.1 * mm, 0.035 * mm } };
    alf_slit ysy = { 0, 0.035 * mm };
    {
        double peak = paraxial_2d(ysx, 2, &ysy, 1, 550 * nm, 0, 0, 0, 0, 0, 1.0);
        double pts[][2] = { { 0, 0 }, { 1.375 * mm, 0 }, { 2.75 * mm, 2 * mm }, { 5 * mm, -3 * mm } };
        double err = 0.0;
        for (int i = 0; i < 4; i++) {
            double rs = alf_ref_rs(yh, 2, 550 * nm, 0, 0, 0, pts[i][0], pts[i][1], 1.0, 0);
            double px = paraxial_2d(ysx, 2, &ysy, 1, 550 * nm, 0, 0, 0, pts[i][0], pts[i][1], 1.0);
            err = fmax(err, fabs(rs - px) / peak);
        }
        check_le("rs: Young's holes 1 m, 4 points <= 0.34 deg, vs paraxial / peak", err, 2e-4);
    }

    /* Point source (0.2, -0.1, -1000) mm before the 0.5 mm square, Z = 3 m:
     * checks U_in's normalisation (zs/rho) against the (zs/(zs+Z))^2 law. */
    {
        double xs = 0.2 * mm, ys = -0.1 * mm, zs = 1.0, Z = 3.0;
        double cx = -xs * Z / zs, cy = -ys * Z / zs;   /* the source's projection */
        double peak = paraxial_2d(&s1, 1, &s1, 1, 700 * nm, xs, ys, zs, cx, cy, Z);
        double pts[][2] = { { cx, cy }, { cx + 2 * mm, cy }, { cx - 1 * mm, cy + 3 * mm } };
        double err = 0.0;
        for (int i = 0; i < 3; i++) {
            double rs = alf_ref_rs(&sq, 1, 700 * nm, xs, ys, zs, pts[i][0], pts[i][1], Z, 0);
            double px = paraxial_2d(&s1, 1, &s1, 1, 700 * nm, xs, ys, zs, pts[i][0], pts[i][1], Z);
            err = fmax(err, fabs(rs - px) / peak);
        }
        check_le("rs: point source 1 m, square, Z 3 m, vs paraxial / peak", err, 1e-5);
    }

    /* Near zone, 0.5 mm square at 10 mm: here the paraxial model itself errs
     * (phase k rho^4/(8 Z^3) up to 1.8e-2 rad at the corners, (Z/r)^4 down
     * to 0.995 there), so the bound is that of the model, not the quadrature. */
    {
        double peak = paraxial_2d(&s1, 1, &s1, 1, 700 * nm, 0, 0, 0, 0, 0, 0.01);
        double pts[][2] = { { 0, 0 }, { 0.2 * mm, 0 }, { 0.3 * mm, 0.1 * mm } };
        double err = 0.0;
        for (int i = 0; i < 3; i++) {
            double rs = alf_ref_rs(&sq, 1, 700 * nm, 0, 0, 0, pts[i][0], pts[i][1], 0.01, 0);
            double px = paraxial_2d(&s1, 1, &s1, 1, 700 * nm, 0, 0, 0, pts[i][0], pts[i][1], 0.01);
            err = fmax(err, fabs(rs - px) / peak);
        }
        check_le("rs: near zone 10 mm, 3 points, vs paraxial / peak", err, 1e-2);
    }

    /* Convergence (doubling the node density) and cost per receiver point. */
    {
        struct { const char *name; const alf_rect2 *r; int n; double lambda, xs, ys, zs, X, Y, Z; } cv[] = {
            { "Young's 20 deg", yh, 2, 550 * nm, 0, 0, 0, tan(20 * deg), 0, 1.0 },
            { "Young's 14 x 14 deg", yh, 2, 550 * nm, 0, 0, 0, tan(14 * deg), tan(14 * deg), 1.0 },
            { "Young's 0.2 deg", yh, 2, 550 * nm, 0, 0, 0, tan(0.2 * deg), 0, 1.0 },
            { "square 10 mm axis", &sq, 1, 700 * nm, 0, 0, 0, 0, 0, 0.01 },
            { "square 10 mm (0.3, 0.1) mm", &sq, 1, 700 * nm, 0, 0, 0, 0.3 * mm, 0.1 * mm, 0.01 },
            { "square 3 m, 1 deg", &sq, 1, 700 * nm, 0, 0, 0, tan(1 * deg), 0, 3.0 },
            { "square 10 mm, point 0.5 m", &sq, 1, 700 * nm, 0.1 * mm, 0, 0.5, 0.1 * mm, 0.05 * mm, 0.01 },
        };
        for (unsigned i = 0; i < sizeof cv / sizeof cv[0]; i++) {
            double t0 = cpu_s();
            double a = alf_ref_rs(cv[i].r, cv[i].n, cv[i].lambda, cv[i].xs, cv[i].ys, cv[i].zs,
                                  cv[i].X, cv[i].Y, cv[i].Z, 4);
            double t1 = cpu_s();
            double b = alf_ref_rs(cv[i].r, cv[i].n, cv[i].lambda, cv[i].xs, cv[i].ys, cv[i].zs,
                                  cv[i].X, cv[i].Y, cv[i].Z, 8);
            double d = alf_ref_rs(cv[i].r, cv[i].n, cv[i].lambda, cv[i].xs, cv[i].ys, cv[i].zs,
                                  cv[i].X, cv[i].Y, cv[i].Z, 0);
            double c = alf_ref_rs(cv[i].r, cv[i].n, cv[i].lambda, cv[i].xs, cv[i].ys, cv[i].zs,
                                  cv[i].X, cv[i].Y, cv[i].Z, 16);
            snprintf(what, sizeof what, "rs: per_rad 4 -> 8 relative change, %s", cv[i].name);
            check_le(what, fabs(a - b) / fabs(b), 1e-8);
            /* the default density (per_rad 0) against four times as many nodes */
            snprintf(what, sizeof what, "rs: default nodes vs per_rad 16, relative, %s", cv[i].name);
            check_le(what, fabs(d - c) / fabs(c), 1e-8);
            /* timing is the bench's business: printed, not asserted */
            printf("     rs: CPU %.3g ms per point at per_rad 4, %s\n", 1e3 * (t1 - t0), cv[i].name);
        }
    }

    /* Open-ish: wide squares at 1 m, 550 nm, on axis (Fresnel numbers 45 and
     * 180; 20 mm at 10 mm would need ~1e11 nodes). The on-axis paraxial value
     * is (1 + 2 f (sin - cos)(pi al^2/2) + 2 f^2 + O(al^-3))^2 with
     * f < 1/(pi al) (C - 1/2 = f sin - g cos, S likewise), so |I - 1| <= 2A + A^2,
     * A = 2 sqrt(2) f + 2 f^2: the ripple envelope. RS meets
     * the paraxial value to the model's ~ rho^4 phase error (3.6e-3 rad at
     * the 10 mm square's corners, 5.7e-2 at the 20 mm's). */
    {
        static const double wq[2] = { 10e-3, 20e-3 }, tol[2] = { 1e-3, 5e-3 };
        for (int i = 0; i < 2; i++) {
            alf_rect2 big = { 0, 0, wq[i], wq[i] };
            alf_slit bs = { 0, wq[i] };
            double rs = alf_ref_rs(&big, 1, 550 * nm, 0, 0, 0, 0, 0, 1.0, 0);
            double px = paraxial_2d(&bs, 1, &bs, 1, 550 * nm, 0, 0, 0, 0, 0, 1.0);
            double al = 0.5 * wq[i] * sqrt(2.0 / (550 * nm * 1.0));
            snprintf(what, sizeof what, "rs: %g mm square 1 m on axis, |I - 1| in ripple envelope", wq[i] / mm);
            double f = 1.0 / (PI * al), A = 2.0 * sqrt(2.0) * f + 2.0 * f * f;
            check_le(what, fabs(rs - 1.0), 2.0 * A + A * A);
            snprintf(what, sizeof what, "rs: %g mm square 1 m on axis vs paraxial, relative", wq[i] / mm);
            check_le(what, fabs(rs - px) / px, tol[i]);
        }
    }
}

int main(void)
{
    gl_rule g;
    gl_make(&g, 20);
    double t0 = now_s();
    test_fresnel(&g);
    test_slits(&g);
    test_rs();
    printf("(%.2f s)\n", now_s() - t0);
    return check_summary("test_reference");
}
