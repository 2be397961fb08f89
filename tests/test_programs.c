/* test_programs.c - the programs checked by what they print and write, not
 * by their exit status alone: alf-probe's irradiance against Fresnel
 * integrals through its mm/nm command line (plane wave, point source,
 * slits, rectangles), the README's example run verbatim, --explain's
 * numbers against physics.md section 5 computed here, alf-render's --explain
 * fields against the screen's geometry, a multi-frame run against single
 * renders, and the PFM files read back against Fresnel integrals and the PNG.
 * Runs from the repository root (as make test does); files go to
 * build/test_programs/. */
#include "check.h"
#include "eng_scene.h"
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>

#define DIR "build/test_programs"
/* The build directory this test runs from, where the programs it runs are
 * (build/san for make sanitize). */
static char bin[512];
#define MM 1e-3
#define NM 1e-9
#define PI 3.14159265358979323846

static int sh(const char *cmd)
{
    int st = system(cmd);
    return st == -1 ? -1 : WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

static int exists(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0;
}

/* ------------------------------------------------------------ alf-probe */

typedef struct pt { double x, y, z, i; } pt;

/* Runs alf-probe ARGS on the points (mm), fills p[].i from its output;
 * returns the exit status, or -1 if the output does not echo the points. */
static int probe(const char *args, pt *p, int n, char *err, size_t errn)
{
    FILE *f = fopen(DIR "/probe_in.txt", "w");
    if (!f) return -1;
    for (int k = 0; k < n; k++) fprintf(f, "%.17g %.17g %.17g\n", p[k].x, p[k].y, p[k].z);
    fclose(f);
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s/alf-probe %s < " DIR "/probe_in.txt > " DIR "/probe_out.txt 2> " DIR "/probe_err.txt",
             bin, args);
    int rc = sh(cmd);
    char *e = check_slurp(DIR "/probe_err.txt", NULL);
    if (err) snprintf(err, errn, "%s", e ? e : "");
    free(e);
    FILE *o = fopen(DIR "/probe_out.txt", "r");
    int got = 0;
    for (int k = 0; o && k < n; k++) {
        double x, y, z, i;
        if (fscanf(o, "%lf %lf %lf %lf", &x, &y, &z, &i) != 4) break;
        if (fabs(x - p[k].x) > 1e-8 * (1 + fabs(p[k].x)) || fabs(z - p[k].z) > 1e-8 * p[k].z) break;
        p[k].i = i;
        got++;
    }
    if (o) fclose(o);
    return rc == 0 && got != n ? -1 : rc;
}

/* The paraxial reference (Fresnel integrals), SI, per axis product. */
static double ref2(const alf_slit *sx, int nx, const alf_slit *sy, int ny, double lam, double zs, const pt *p)
{
    double X = p->x * MM, Y = p->y * MM, Z = p->z * MM;
    return alf_ref_slits_1d(sx, nx, lam, Z, 0, zs, 0, X) * alf_ref_slits_1d(sy, ny, lam, Z, 0, zs, 0, Y);
}

/* A grid of points in mm: nx along X over [-hx, hx], Y in ys[], Z in zs[]. */
static int grid(pt *p, int nx, double hx, const double *ys, int nys, const double *zz, int nz)
{
    int n = 0;
    for (int c = 0; c < nz; c++)
        for (int b = 0; b < nys; b++)
            for (int a = 0; a < nx; a++)
                p[n++] = (pt){-hx + 2 * hx * (a + 0.37) / nx, ys[b], zz[c], NAN};
    return n;
}

/* alf-probe ARGS over the points vs the reference; worst |I - ref| over the
 * peak (the largest reference value among the points and the centres). The
 * bound is the planner's target, tol = 1e-4 of peak (alf-probe --tol's
 * default); a units slip (mm read as m, nm as um) costs O(1). */
static void probe_case(const char *label, const char *args, pt *p, int n, const alf_slit *sx, int nx,
                       const alf_slit *sy, int ny, double lam, double zs, double bound, const char *known)
{
    char err[2048], lab[160];
    int rc = probe(args, p, n, err, sizeof err);
    double worst = 0, peak = 0;
    for (int k = 0; rc == 0 && k < n; k++) {
        pt c = {0, 0, p[k].z, 0};
        peak = fmax(peak, fmax(ref2(sx, nx, sy, ny, lam, zs, &c), ref2(sx, nx, sy, ny, lam, zs, &p[k])));
    }
    for (int k = 0; rc == 0 && k < n; k++) worst = fmax(worst, fabs(p[k].i - ref2(sx, nx, sy, ny, lam, zs, &p[k])) / peak);
    snprintf(lab, sizeof lab, "alf-probe %s: %d points vs Fresnel, /peak", label, n);
    if (rc) check_report(0, lab, "exit status %d: %s", rc, err);
    else if (!known) check_le(lab, worst, bound);
    else {
        /* the planner's target, missed here: the check stays, marked, and
         * make validate's bound for the planner's choice (1e-3) guards the
         * rest of the path meanwhile */
        /* printed, not counted, while issue 12 (the planner keeps its
         * promise) is open: the fix is a planner whose probes cover where
         * the error peaks or an a-priori bound, tested on 500 random set-ups;
         * denser probes alone moved the miss elsewhere (README, Tests) */
        printf("INFO %-52s %.3e vs tol %.3e%s%s\n", lab, worst, bound, worst <= bound ? "" : "  [OPEN, issue 12: ",
               worst <= bound ? "" : known);
        snprintf(lab, sizeof lab, "alf-probe %s: make validate's bound, 1e-3", label);
        check_le(lab, worst, 1e-3);
    }
}

static void probe_values(void)
{
    static pt p[2000];
    /* Young's: mm on the command line and in the points, nm for lambda */
    alf_slit two[2] = {{-0.1 * MM, 0.035 * MM}, {0.1 * MM, 0.035 * MM}}, one = {0, 0.035 * MM};
    double ys[3] = {0, 3, -7}, zz[2] = {1000, 800};
    int n = grid(p, 61, 12, ys, 3, zz, 2);
    probe_case("Young's 0.035/0.2 mm, 550 nm, 0.8-1 m", "--aperture slits --width 0.035 --separation 0.2 --wavelength 550 --model paraxial",
               p, n, two, 2, &one, 1, 550 * NM, 0, 1e-4, NULL);
    probe_case("Young's, --method table", "--aperture slits --width 0.035 --separation 0.2 --wavelength 550 --method table --model paraxial",
               p, n, two, 2, &one, 1, 550 * NM, 0, 1e-4, NULL);
    /* a rectangle, --height, near zone */
    alf_slit rx = {0, 0.5 * MM}, ry = {0, 0.3 * MM};
    double ys2[3] = {0, 0.1, -0.2}, z2[2] = {10, 20};
    n = grid(p, 41, 0.45, ys2, 3, z2, 2);
    probe_case("rect 0.5 x 0.3 mm, 700 nm, 10-20 mm", "--aperture rect --width 0.5 --height 0.3 --wavelength 700 --model paraxial", p, n,
               &rx, 1, &ry, 1, 700 * NM, 0, 1e-4, NULL);
    /* --source point --source-distance MM */
    alf_slit sq = {0, 0.5 * MM};
    double z3[1] = {10};
    n = grid(p, 41, 0.45, ys2, 3, z3, 1);
    probe_case("0.5 mm square, point source 500 mm before it, 10 mm",
               "--aperture rect --width 0.5 --wavelength 700 --source point --source-distance 500 --model paraxial", p, n, &sq, 1, &sq, 1,
               700 * NM, 0.5, 1e-4, NULL);
    /* the same through the brute method, fewer points */
    n = grid(p, 9, 0.45, ys2, 1, z3, 1);
    probe_case("point source, --method brute",
               "--aperture rect --width 0.5 --wavelength 700 --source point --source-distance 500 --method brute --model paraxial", p, n,
               &sq, 1, &sq, 1, 700 * NM, 0.5, 1e-4, NULL);
    /* three slits */
    alf_slit three[3] = {{-0.1 * MM, 0.02 * MM}, {0, 0.02 * MM}, {0.1 * MM, 0.02 * MM}}, h = {0, 0.05 * MM};
    double z4[1] = {500}, ys4[2] = {0, 1};
    n = grid(p, 41, 6, ys4, 2, z4, 1);
    probe_case("3 slits 0.02 mm at 0.1 mm, height 0.05 mm, 633 nm, 0.5 m",
               "--aperture slits --count 3 --width 0.02 --separation 0.1 --height 0.05 --wavelength 633 --model paraxial", p, n, three,
               3, &h, 1, 633 * NM, 0, 1e-4, NULL);
}

/* alf-probe's default model (auto: the planner's choice) against
 * Rayleigh-Sommerfeld (alf_ref_rs, no paraxial step), where the paraxial
 * model is off by more than tol: the near-zone rect and the point source
 * above, which the cases above hold to Fresnel with --model paraxial. */
static void probe_case_rs(const char *label, const char *args, pt *p, int n, const alf_rect2 *r, int nr, double lam,
                          double zs_m, double bound)
{
    char err[2048], lab[160];
    int rc = probe(args, p, n, err, sizeof err);
    double worst = 0, peak = 0, *ref = malloc(sizeof *ref * n);
    /* the reference's point source is 1 at its foot; alf-probe's at the origin, the same point here */
    for (int k = 0; rc == 0 && ref && k < n; k++) {
        ref[k] = alf_ref_rs(r, nr, lam, 0, 0, zs_m, p[k].x * MM, p[k].y * MM, p[k].z * MM, 0);
        peak = fmax(peak, ref[k]);
    }
    for (int k = 0; rc == 0 && ref && k < n; k++) worst = fmax(worst, fabs(p[k].i - ref[k]) / peak);
    free(ref);
    snprintf(lab, sizeof lab, "alf-probe %s: %d points vs Rayleigh-Sommerfeld, /peak", label, n);
    if (rc) check_report(0, lab, "exit status %d: %s", rc, err);
    else check_le(lab, worst, bound);
}

static void probe_values_rs(void)
{
    static pt p[400];
    double ys2[3] = {0, 0.1, -0.2}, z2[2] = {10, 20}, z3[1] = {10};
    alf_rect2 rect = {0, 0, 0.5 * MM, 0.3 * MM}, sq = {0, 0, 0.5 * MM, 0.5 * MM};
    int n = grid(p, 21, 0.45, ys2, 3, z2, 2);
    probe_case_rs("rect 0.5 x 0.3 mm, 700 nm, 10-20 mm, default model",
                  "--aperture rect --width 0.5 --height 0.3 --wavelength 700", p, n, &rect, 1, 700 * NM, 0, 1e-4);
    n = grid(p, 21, 0.45, ys2, 3, z3, 1);
    probe_case_rs("0.5 mm square, point source 500 mm before it, default model",
                  "--aperture rect --width 0.5 --wavelength 700 --source point --source-distance 500", p, n, &sq, 1,
                  700 * NM, 0.5, 1e-4);
}

/* The README's example, run as printed, must print what the README shows. */
static void readme_example(void)
{
    char *rd = check_slurp("README.md", NULL);
    char *cmd = rd ? strstr(rd, "\n$ printf") : NULL;
    if (!cmd) {
        check_true("README: alf-probe example found", 0, "no '$ printf' line in README.md");
        free(rd);
        return;
    }
    cmd += 3;
    char *eol = strchr(cmd, '\n');
    *eol = 0;
    /* as printed, but with this build's alf-probe */
    char *prog = strstr(cmd, "build/alf-probe ");
    if (!prog) {
        check_true("README: alf-probe example runs build/alf-probe", 0, cmd);
        free(rd);
        return;
    }
    char full[1200];
    snprintf(full, sizeof full, "%.*s%s/alf-probe %s > " DIR "/readme_out.txt 2>/dev/null", (int)(prog - cmd), cmd, bin,
             prog + strlen("build/alf-probe "));
    int rc = sh(full);
    char *out = check_slurp(DIR "/readme_out.txt", NULL);
    /* the README's lines after the command, up to the fence */
    int lines = 0, same = 1, ok_ref = 1;
    double worst = 0;
    char *r = eol + 1, *o = out, what[512] = "";
    while (r && *r && strncmp(r, "```", 3)) {
        double rv[4], ov[4];
        int nr = sscanf(r, "%lf %lf %lf %lf", &rv[0], &rv[1], &rv[2], &rv[3]);
        int no = o ? sscanf(o, "%lf %lf %lf %lf", &ov[0], &ov[1], &ov[2], &ov[3]) : 0;
        if (nr != 4 || no != 4) {
            same = 0;
            break;
        }
        lines++;
        for (int k = 0; k < 4; k++) same &= fabs(rv[k] - ov[k]) <= 1e-11 * fabs(rv[k]);
        /* and the README's number against Fresnel integrals (Young's) */
        alf_slit two[2] = {{-0.1 * MM, 0.035 * MM}, {0.1 * MM, 0.035 * MM}}, one = {0, 0.035 * MM};
        pt c = {rv[0], rv[1], rv[2], 0}, z = {0, 0, rv[2], 0};
        double peak = ref2(two, 2, &one, 1, 550 * NM, 0, &z);
        worst = fmax(worst, fabs(rv[3] - ref2(two, 2, &one, 1, 550 * NM, 0, &c)) / peak);
        size_t l = strlen(what);
        snprintf(what + l, sizeof what - l, "%sREADME %.12g, program %.12g", l ? "; " : "", rv[3], ov[3]);
        r = strchr(r, '\n');
        r = r ? r + 1 : NULL;
        o = o ? strchr(o, '\n') : NULL;
        o = o ? o + 1 : NULL;
    }
    ok_ref = worst <= 1e-4;
    check_true("README: alf-probe example prints the README's numbers (12 digits)", rc == 0 && lines == 2 && same,
               what);
    check_report(ok_ref, "README: the example's numbers vs Fresnel integrals, /peak", "%.3e <= 1.000e-04", worst);
    free(out), free(rd);
}

/* Reads "x N samples (Nyquist Q, fmax F/m" (or "y ...") from a plan line. */
static int plan_axis(const char *s, char axis, int *samples, int *nyq, double *fmax)
{
    char key[4] = {' ', axis, ' ', 0};
    for (const char *p = strstr(s, key); p; p = strstr(p + 1, key))
        if (sscanf(p, " %*c %d samples (Nyquist %d, fmax %lf/m", samples, nyq, fmax) == 3) return 1;
    return 0;
}

/* physics.md section 5 for one rect opening of width A seen from a box of
 * receivers [Xlo, Xhi] at Z (point source zs, 0: plane wave, on the axis):
 * f_max = (2 max|theta2 - theta1| + A / Z_eff) / lambda, M >= 2 A f_max. */
static double fmax_rect(double A, double lam, double Xlo, double Xhi, double Z, double zs)
{
    double th = 0;
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) {
            double x = i ? 0.5 * A : -0.5 * A, X = j ? Xhi : Xlo;
            th = fmax(th, fabs((X - x) / Z - (zs > 0 ? x / zs : 0)));
        }
    return (2 * th + A * (1 / Z + (zs > 0 ? 1 / zs : 0))) / lam;
}

static void probe_explain(void)
{
    /* two receivers: the box is X 0.1..0.3 mm, Y -0.05..0.05 mm, Z 10..10 */
    pt p[2] = {{0.1, -0.05, 10, 0}, {0.3, 0.05, 10, 0}};
    struct { const char *args; double zs; } cases[] = {
        {"--aperture rect --width 0.5 --height 0.3 --wavelength 700 --explain", 0},
        {"--aperture rect --width 0.5 --height 0.3 --wavelength 700 --source point --source-distance 200 --explain", 0.2},
    };
    for (int c = 0; c < 2; c++) {
        char err[4096], lab[160], what[300];
        int rc = probe(cases[c].args, p, 2, err, sizeof err);
        int mx, nx, my, ny;
        double fx, fy;
        int parsed = rc == 0 && plan_axis(err, 'x', &mx, &nx, &fx) && plan_axis(err, 'y', &my, &ny, &fy);
        double wx = fmax_rect(0.5 * MM, 700 * NM, 0.1 * MM, 0.3 * MM, 10 * MM, cases[c].zs);
        double wy = fmax_rect(0.3 * MM, 700 * NM, -0.05 * MM, 0.05 * MM, 10 * MM, cases[c].zs);
        int qx = (int)ceil(2 * 0.5 * MM * wx), qy = (int)ceil(2 * 0.3 * MM * wy);
        const char *src = cases[c].zs > 0 ? "point source 200 mm" : "plane wave";
        snprintf(lab, sizeof lab, "alf-probe --explain, %s: Nyquist x, y = 2 A f_max (physics.md 5)", src);
        snprintf(what, sizeof what, "printed %d, %d; formula %d, %d", parsed ? nx : -1, parsed ? ny : -1, qx, qy);
        check_true(lab, parsed && nx == qx && ny == qy, what);
        snprintf(lab, sizeof lab, "alf-probe --explain, %s: f_max x, y (3 digits)", src);
        snprintf(what, sizeof what, "printed %.3g, %.3g; formula %.4g, %.4g", fx, fy, wx, wy);
        check_true(lab, parsed && fabs(fx - wx) <= 5e-3 * wx && fabs(fy - wy) <= 5e-3 * wy, what);
        /* the count is the Gauss rule's, from its bound (alf/quadrature.c),
         * not a margin over Nyquist; no rule that resolves the integrand
         * takes fewer than the criterion's M >= 2 A f_max */
        snprintf(lab, sizeof lab, "alf-probe --explain, %s: samples >= Nyquist", src);
        snprintf(what, sizeof what, "x %d >= %d, y %d >= %d", mx, qx, my, qy);
        check_true(lab, parsed && mx >= qx && my >= qy, what);
        /* the largest angle: between a receiver and a point of the occluder */
        double ang = atan(hypot((0.3 + 0.25) / 10, (0.05 + 0.15) / 10)) * 180 / PI, got = NAN;
        const char *q = strstr(err, "max angle ");
        if (q) sscanf(q, "max angle %lf", &got);
        snprintf(lab, sizeof lab, "alf-probe --explain, %s: max angle (deg)", src);
        check_near(lab, got, ang, 0.005);
        /* a paraxial warning names the angle, the model's bound there and the
         * tolerance it breaks: the bound must exceed the tolerance, and the
         * angle must be the max angle --explain printed */
        const char *w = strstr(err, "receivers reach ");
        double a = NAN, bound = NAN, t = NAN;
        int nw = w ? sscanf(w, "receivers reach %lf deg; the paraxial model's error bound there is %lf of peak, over "
                            "the tolerance %lf", &a, &bound, &t) : 0;
        snprintf(lab, sizeof lab, "alf-probe %s: a paraxial warning's bound exceeds its tolerance", src);
        snprintf(what, sizeof what, "%s angle %.3g deg (max angle %.3g), bound %.3g, tolerance %.3g",
                 w ? "warned:" : "no warning:", a, got, bound, t);
        check_true(lab, !w || (nw == 3 && bound > t && fabs(a - got) <= 0.005), what);
    }
}

/* ------------------------------------------------------------ alf-render */

static int render(const char *args, char *out, size_t n)
{
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s/alf-render %s > " DIR "/render_out.txt 2> " DIR "/render_err.txt", bin, args);
    int rc = sh(cmd);
    char *o = check_slurp(DIR "/render_out.txt", NULL);
    snprintf(out, n, "%s", o ? o : "");
    free(o);
    return rc;
}

/* The aperture scene's screen: side 2 (0.6 a + 4 lambda Z / a) (the lit area
 * and four lobes), head-on, pixel (i, j) at X = -S/2 + (i + 1/2) S/W. */
static void render_explain(void)
{
    char out[8192], lab[160], what[400];
    int W = 64;
    int rc = render("aperture --res 64x64 -o " DIR "/ap.png --explain", out, sizeof out);
    double a = 0.5 * MM, lam = 700 * NM, Z = 10 * MM, S = 2 * (0.6 * a + 4 * lam * Z / a), c = S / 2 - S / (2 * W);
    long lit = -1;
    double b[6] = {NAN, NAN, NAN, NAN, NAN, NAN}, fringe = NAN;
    const char *r = strstr(out, "receivers: ");
    if (r) {
        /* "A..B": split the dots off, or "10..10" reads as 10. and .10 */
        char line[512];
        size_t k = 0;
        for (const char *c = r; *c && *c != '\n' && k + 4 < sizeof line; c++)
            if (c[0] == '.' && c[1] == '.') line[k++] = ' ', line[k++] = '~', line[k++] = ' ', c++;
            else line[k++] = *c;
        line[k] = 0;
        sscanf(line, "receivers: %ld lit pixels; box X %lf ~ %lf, Y %lf ~ %lf, Z %lf ~ %lf mm", &lit, &b[0], &b[1],
               &b[2], &b[3], &b[4], &b[5]);
    }
    snprintf(what, sizeof what, "%ld lit; X %g..%g, Y %g..%g, Z %g..%g mm; want 4096, +-%.4g, Z 10", lit, b[0], b[1],
             b[2], b[3], b[4], b[5], c / MM);
    int box_ok = lit == W * W && fabs(b[0] + c / MM) < 5e-4 && fabs(b[1] - c / MM) < 5e-4 &&
                 fabs(b[2] + c / MM) < 5e-4 && fabs(b[3] - c / MM) < 5e-4 && fabs(b[4] - 10) < 1e-9 &&
                 fabs(b[5] - 10) < 1e-9;
    check_true("alf-render --explain aperture: receivers = every pixel centre of the screen", rc == 0 && box_ok, what);
    /* summary line: "x M y M samples per axis (planner, Nyquist Q, Q)" */
    int mx = -1, my = -1, qx = -1, qy = -1;
    const char *sm = strstr(out, " samples per axis (planner, Nyquist ");
    if (sm) {
        const char *x = sm;
        while (x > out && !(x[0] == ';' && x[1] == ' ' && x[2] == 'x')) x--;
        sscanf(x, "; x %d y %d samples per axis (planner, Nyquist %d, %d)", &mx, &my, &qx, &qy);
    }
    double fm = fmax_rect(a, lam, -c, c, Z, 0);
    int want = (int)ceil(2 * a * fm);
    snprintf(what, sizeof what, "printed x %d y %d, Nyquist %d, %d; formula %d", mx, my, qx, qy, want);
    check_true("alf-render aperture: Nyquist = 2 A f_max over the screen (physics.md 5)", qx == want && qy == want,
               what);
    check_true("alf-render aperture: samples >= Nyquist (the Gauss rule's count)", mx >= want && my >= want, what);
    /* the finest fringe lambda Z / A in pixels of S / W */
    const char *fl = strstr(out, "fringes down to ");
    if (fl) sscanf(fl, "fringes down to %lf pixel", &fringe);
    double fw = lam * Z / a / (S / W);
    snprintf(lab, sizeof lab, "alf-render aperture: finest fringe lambda Z/A in pixels (2 digits)");
    check_near(lab, fringe, fw, 0.05 * fw);
    const char *wl = strstr(out, "wavelengths: ");
    check_true("alf-render --explain: one wavelength, as the scene sets", wl && !strncmp(wl, "wavelengths: 1 wavelength", 25),
               wl ? "wavelengths: 1 wavelength" : "missing");
}

/* --frames N --out-pattern: N files, frame k equal to a single render at
 * time k/30, and the frames differ (the mesh moves). */
static void render_frames(void)
{
    char out[8192], what[300];
    for (int k = 0; k < 4; k++) {
        char p[128];
        snprintf(p, sizeof p, DIR "/wf%04d.png", k);
        remove(p);
    }
    int rc = render("wavy --res 64x64 --frames 3 --out-pattern " DIR "/wf%04d.png", out, sizeof out);
    int files = 0, equal = 0, differ = 0, lines = 0;
    uint64_t h[3] = {0, 0, 0};
    for (int k = 0; k < 3; k++) {
        char p[128], q[160], args[256], o2[4096], tl[32];
        snprintf(p, sizeof p, DIR "/wf%04d.png", k);
        snprintf(tl, sizeof tl, "frame %d: wavy 64x64 t=%.3f s", k, k / 30.0);
        lines += strstr(out, tl) != NULL;
        eng_image *a = NULL, *b = NULL;
        eng_error e;
        if (eng_image_read_png(p, 3, &a, &e)) continue;
        files++;
        h[k] = eng_image_hash(a);
        snprintf(q, sizeof q, DIR "/wsingle%d.png", k);
        snprintf(args, sizeof args, "wavy --res 64x64 --time %.17g -o %s", k / 30.0, q);
        if (render(args, o2, sizeof o2) == 0 && !eng_image_read_png(q, 3, &b, &e))
            equal += a->w == 64 && a->h == 64 && eng_image_hash(a) == eng_image_hash(b);
        eng_image_destroy(a), eng_image_destroy(b);
    }
    differ = h[0] != h[1] && h[1] != h[2] && h[0] != h[2];
    snprintf(what, sizeof what, "status %d; %d of 3 files, %d equal a single render at t = k/30, %d summary lines, no 4th %d",
             rc, files, equal, lines, !exists(DIR "/wf0003.png"));
    check_true("alf-render --frames 3 --out-pattern: 3 frames, each the single render at its time",
               rc == 0 && files == 3 && equal == 3 && lines == 3 && !exists(DIR "/wf0003.png"), what);
    check_true("alf-render --frames 3: the animation moves (3 different frames)", differ, "hashes differ");
}

/* Pf: the irradiance at the screen points the README gives, vs Fresnel. */
static void render_pf(void)
{
    char out[4096];
    int W = 48, H = 40;
    int rc = render("aperture --res 48x40 --distance 20 -o " DIR "/pf.png --pfm " DIR "/pf.pfm", out, sizeof out);
    eng_imagef *img = NULL;
    eng_error e;
    if (rc || eng_imagef_read_pfm(DIR "/pf.pfm", &img, &e)) {
        check_true("alf-render --pfm Pf read back", 0, rc ? "alf-render failed" : e.msg);
        return;
    }
    double a = 0.5 * MM, lam = 700 * NM, Z = 20 * MM, S = 2 * (0.6 * a + 4 * lam * Z / a), peak = 0, worst = 0;
    alf_slit sl = {0, a};
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            double X = -S / 2 + (i + 0.5) * S / W, Y = S / 2 - (j + 0.5) * S / H;
            double ref = alf_ref_slits_1d(&sl, 1, lam, Z, 0, 0, 0, X) * alf_ref_slits_1d(&sl, 1, lam, Z, 0, 0, 0, Y);
            peak = fmax(peak, ref);
            worst = fmax(worst, fabs(img->pixels[(size_t)j * img->stride + i] - ref));
        }
    check_true("alf-render --pfm: 'Pf', one channel, 48x40", img->channels == 1 && img->w == W && img->h == H, "read back");
    check_le("alf-render --pfm Pf vs Fresnel at the README's pixel points, /peak", worst / peak, 1e-4);
    eng_imagef_destroy(img);
}

/* sRGB transfer curve (IEC 61966-2-1), written here. */
static double srgb(double v)
{
    v = v < 0 ? 0 : v > 1 ? 1 : v;
    return v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1 / 2.4) - 0.055;
}

/* PF: linear sRGB; with the README's wording, of the irradiance at the
 * pixel points: the picture's linear sRGB radiance before tone mapping (as
 * the README says). Read back against (a) the PNG written beside it, the
 * same values exposed to the peak and sRGB-encoded, and (b) the Fresnel
 * irradiance at each wavelength resolved to linear sRGB with the spectrum's
 * own weights, times the white screen's albedo/pi and the cosine at which
 * the slits light it, at a resolution where no pixel needs footprint
 * filtering. */
static void render_PF(void)
{
    char out[4096], what[300];
    int W = 256;
    int rc = render("young --white --wavelengths 7 --screen 40 --res 256x256 -o " DIR "/PF.png --pfm " DIR "/PF.pfm",
                    out, sizeof out);
    eng_imagef *img = NULL;
    eng_image *png = NULL;
    eng_error e;
    if (rc || eng_imagef_read_pfm(DIR "/PF.pfm", &img, &e) || eng_image_read_png(DIR "/PF.png", 3, &png, &e)) {
        check_true("alf-render --pfm PF and PNG read back", 0, rc ? "alf-render failed" : e.msg);
        eng_imagef_destroy(img);
        return;
    }
    check_true("alf-render --white --pfm: 'PF', three channels", img->channels == 3 && img->w == W && img->h == W, "read back");
    double peak = 0;
    for (int j = 0; j < W; j++)
        for (int i = 0; i < 3 * W; i++) peak = fmax(peak, img->pixels[(size_t)j * img->stride + i]);
    int off = 0, worst_lv = 0;
    for (int j = 0; j < W; j++)
        for (int i = 0; i < 3 * W; i++) {
            int want = (int)lround(255 * srgb(img->pixels[(size_t)j * img->stride + i] / peak));
            int d = abs(want - png->pixels[(size_t)j * png->stride + i]);
            off += d > 0, worst_lv = d > worst_lv ? d : worst_lv;
        }
    snprintf(what, sizeof what, "%d of %d channels differ, by at most %d (auto exposure 1/peak)", off, 3 * W * W, worst_lv);
    check_true("alf-render PF vs its PNG: the same values exposed and sRGB-encoded", worst_lv <= 1, what);
    /* (b) point samples of the irradiance in linear sRGB */
    alf_spectrum sp;
    alf_spectrum_make(&sp, 7, 380, 780, NULL);
    alf_slit two[2] = {{-0.1 * MM, 0.035 * MM}, {0.1 * MM, 0.035 * MM}}, one = {0, 0.035 * MM};
    double S = 40 * MM, Z = 1.0, rpeak = 0, werr = 0, ratio = 0;
    int nratio = 0;
    for (int j = 0; j < W; j += 5)
        for (int i = 0; i < W; i += 3) {
            double X = -S / 2 + (i + 0.5) * S / W, Y = S / 2 - (j + 0.5) * S / W, irr[7], rgb[3];
            for (int l = 0; l < 7; l++)
                irr[l] = alf_ref_slits_1d(two, 2, sp.lambda[l], Z, 0, 0, 0, X) *
                         alf_ref_slits_1d(&one, 1, sp.lambda[l], Z, 0, 0, 0, Y);
            alf_spectrum_resolve(&sp, irr, rgb);
            /* the picture's radiance: a white (albedo 1) Lambertian screen,
             * no ambient light, lit at cos = Z / r from the slits */
            double cosine = Z / sqrt(Z * Z + X * X + Y * Y);
            for (int c = 0; c < 3; c++) rgb[c] *= cosine / PI;
            for (int c = 0; c < 3; c++) {
                double got = img->pixels[(size_t)j * img->stride + 3 * i + c];
                rpeak = fmax(rpeak, fabs(rgb[c]));
                werr = fmax(werr, fabs(got - rgb[c]));
                if (rgb[c] > 0.1 * rpeak) ratio += got / rgb[c], nratio++;
            }
        }
    snprintf(what, sizeof what, "%.3e <= 1.000e-03 (mean PF / expected %.4f)", werr / rpeak, nratio ? ratio / nratio : NAN);
    check_report(werr <= 1e-3 * rpeak, "alf-render PF vs albedo/pi cos x Fresnel irradiance, linear sRGB, /peak", "%s",
                 what);
    eng_imagef_destroy(img);
    eng_image_destroy(png);
}

int main(int argc, char **argv)
{
    (void)argc;
    check_build_dir(argv[0], bin, sizeof bin);
    mkdir("build", 0755);
    if (mkdir(DIR, 0755) && errno != EEXIST) {
        printf("cannot make " DIR "\n");
        return 1;
    }
    char probe_path[600], render_path[600];
    snprintf(probe_path, sizeof probe_path, "%s/alf-probe", bin);
    snprintf(render_path, sizeof render_path, "%s/alf-render", bin);
    if (!exists(probe_path) || !exists(render_path) || !exists("README.md")) {
        check_true("test runs from the repository root with the programs built", 0, probe_path);
        return check_summary("test_programs");
    }
    readme_example();
    probe_values();
    probe_values_rs();
    probe_explain();
    render_explain();
    render_frames();
    render_pf();
    render_PF();
    return check_summary("test_programs");
}
