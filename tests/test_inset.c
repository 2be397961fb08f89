/* test_inset.c - the box room's inset (issue 14 item 3): at the scene's
 * defaults the PNG's corner shows the lit spot seen head-on by a second
 * camera, and its fringes are there to see. The inset's raw irradiance is
 * compared with the near-zone pattern of a square aperture written here
 * from the Fresnel integrals (the scene's 1 mm hole, 550 nm, point source
 * 50 m away 15 deg off the normal at azimuth 30 deg, box top 19.99 mm below)
 * at the points the inset's pixels see, found by intersecting each pixel's
 * ray (pinhole geometry written here too) with the box's top. Then the
 * fringes' contrast, the spot's share of the inset, pixels per fringe, the
 * framing rule, the line gathers of a head-on view against the same frames
 * gathered per pixel, determinism, reuse, the raw frame left alone, and
 * alf-render's flags. */
#include "check.h"
#include "eng_scene.h"
#include "frames.h"
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>

#define MM 1e-3
#define DEG (3.14159265358979323846 / 180)
#define PI 3.14159265358979323846

/* The box scene's set-up (eng_scene.c's box), as numbers of its own. */
#define HOLE (1.0 * MM)
#define LAMBDA 550e-9
#define OCC_Y (39.99 * MM)      /* the ceiling hole, facing down: u = +x, v = +z, n = -y */
#define TOP_Y (20.0 * MM)       /* the box's top face */
#define SRC_DIST 50.0
#define POLAR (15 * DEG)
#define AZIMUTH (30 * DEG)

/* Integral of exp(i pi t^2 / 2) from a to b: composite Simpson with steps
 * of at most 1e-3 phase-rate units (pi |t| dt <= 0.05 rad at |t| <= 16). */
static void fresnel(double a, double b, double *re, double *im)
{
    int n = 2 * (int)ceil(fabs(b - a) / 2e-3 / 2 + 1);
    double h = (b - a) / n, sr = 0, si = 0;
    for (int k = 0; k <= n; k++) {
        double t = a + k * h, w = k == 0 || k == n ? 1 : k % 2 ? 4 : 2;
        sr += w * cos(0.5 * PI * t * t), si += w * sin(0.5 * PI * t * t);
    }
    *re = sr * h / 3, *im = si * h / 3;
}

/* The source in the hole's frame: (xs, ys) across, zs before it. */
static void source_local(double *xs, double *ys, double *zs)
{
    *xs = -SRC_DIST * sin(POLAR) * cos(AZIMUTH);
    *ys = -SRC_DIST * sin(POLAR) * sin(AZIMUTH);
    *zs = SRC_DIST * cos(POLAR);
}

/* One axis of the Fresnel pattern of a slit [-A/2, A/2] lit by a point
 * source (xs, -zs), at (X, Z): zs/(zs+Z) * |G(w2) - G(w1)|^2 / 2, w the
 * slit's edges from the stationary point x0 in units of
 * sqrt(lambda zs Z / (2 (zs + Z))). The open aperture gives zs/(zs+Z). */
static double fresnel_axis(double X, double Z, double xs, double zs)
{
    double x0 = (X * zs + xs * Z) / (zs + Z), k = sqrt(2 * (zs + Z) / (LAMBDA * zs * Z)), re, im;
    fresnel(k * (-0.5 * HOLE - x0), k * (0.5 * HOLE - x0), &re, &im);
    return zs / (zs + Z) * 0.5 * (re * re + im * im);
}

static double fresnel_square(double X, double Y, double Z)
{
    double xs, ys, zs;
    source_local(&xs, &ys, &zs);
    return fresnel_axis(X, Z, xs, zs) * fresnel_axis(Y, Z, ys, zs);
}

/* The point of the box's top that pixel centre (px, py) of camera c sees
 * (a w x h image), in the hole's frame: pinhole rays from eye, target, up
 * and fovy. */
static void pixel_point(const eng_camera *c, int w, int h, double px, double py, double loc[3])
{
    double f[3], r[3], u[3], d[3], l = 0;
    for (int k = 0; k < 3; k++) f[k] = c->target[k] - c->eye[k], l += f[k] * f[k];
    for (int k = 0; k < 3; k++) f[k] /= sqrt(l);
    r[0] = f[1] * c->up[2] - f[2] * c->up[1], r[1] = f[2] * c->up[0] - f[0] * c->up[2], r[2] = f[0] * c->up[1] - f[1] * c->up[0];
    l = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    for (int k = 0; k < 3; k++) r[k] /= l;
    u[0] = r[1] * f[2] - r[2] * f[1], u[1] = r[2] * f[0] - r[0] * f[2], u[2] = r[0] * f[1] - r[1] * f[0];
    double ty = tan(0.5 * c->fovy), tx = ty * (c->aspect > 0 ? c->aspect : (double)w / h);
    double sx = (2 * px / w - 1) * tx, sy = (1 - 2 * py / h) * ty;
    for (int k = 0; k < 3; k++) d[k] = f[k] + sx * r[k] + sy * u[k];
    double t = (TOP_Y - c->eye[1]) / d[1], p[3];
    for (int k = 0; k < 3; k++) p[k] = c->eye[k] + t * d[k];
    loc[0] = p[0], loc[1] = p[2], loc[2] = OCC_Y - p[1];
}

/* Fresnel's pattern along a line of the inset over pixel coordinates
 * [t0, t1), at 16 points a pixel: its finest max-to-max spacing in pixels,
 * its maxima, and the rms share of its variation at periods under 2 pixels
 * (a direct DFT), what pixel samples cannot resolve. */
typedef struct fine_line {
    double px_per_fringe, unresolved;
    int maxima;
} fine_line;

static fine_line fine_stats(const eng_camera *c, int w, int h, int axis, int at, int t0, int t1)
{
    fine_line r = {INFINITY, 0, 0};
    int m = 16 * (t1 - t0);
    double *y = malloc(sizeof *y * m), mean = 0, last_max = NAN;
    for (int s = 0; s < m; s++) {
        double t = t0 + (s + 0.5) / 16.0, loc[3];
        pixel_point(c, w, h, axis ? at + 0.5 : t, axis ? t : at + 0.5, loc);
        y[s] = fresnel_square(loc[0], loc[1], loc[2]);
        mean += y[s] / m;
        if (s >= 2 && y[s - 1] > y[s - 2] && y[s - 1] >= y[s]) {
            r.maxima++;
            if (!isnan(last_max)) r.px_per_fringe = fmin(r.px_per_fringe, t - 1.0 / 16 - last_max);
            last_max = t - 1.0 / 16;
        }
    }
    double all = 0, fine = 0;
    for (int k = 1; k <= m / 2; k++) {
        double re = 0, im = 0;
        for (int s = 0; s < m; s++) re += (y[s] - mean) * cos(2 * PI * k * s / m), im -= (y[s] - mean) * sin(2 * PI * k * s / m);
        double pw = (re * re + im * im) * (k == m / 2 ? 1 : 2);
        all += pw;
        if (16.0 * k / m > 0.5) fine += pw; /* k cycles over m / 16 pixels: more than half a cycle a pixel */
    }
    r.unresolved = all > 0 ? sqrt(fine / all) : 0;
    free(y);
    return r;
}

typedef struct profile {
    int n, first, last; /* pixels on the line inside the lit square, the first and last */
    double err, peak;   /* worst |inset - Fresnel|, and the Fresnel peak, over the line */
    double cmax, cmin;  /* inset's extremes inside the square */
    double fmax, fmin;  /* Fresnel's at the same pixels */
    int png_lo, png_hi; /* the picture's green levels there */
    int span;           /* pixels whose irradiance exceeds half the open aperture's */
    fine_line square;   /* Fresnel's finer profile over the lit square */
} profile;

/* Along row (axis 0) or column (axis 1) `at` of the inset through the spot. */
static profile line_profile(const eng_frame *f, int axis, int at)
{
    const eng_frame *in = f->inset;
    const eng_camera *c = &f->inset_camera;
    int n = axis ? in->h : in->w;
    profile p = {0, -1, -1, 0, 0, -INFINITY, INFINITY, -INFINITY, INFINITY, 255, 0, 0, {0, 0, 0}};
    double xs, ys, zs;
    source_local(&xs, &ys, &zs);
    double *v = malloc(sizeof *v * n);
    for (int q = 0; q < n; q++) {
        int i = axis ? at : q, j = axis ? q : at;
        double loc[3];
        pixel_point(c, in->w, in->h, i + 0.5, j + 0.5, loc);
        /* the geometric square: the hole seen from the source, on the top */
        double g = (zs + loc[2]) / zs, cx = -xs * loc[2] / zs, cy = -ys * loc[2] / zs;
        double want = fresnel_square(loc[0], loc[1], loc[2]), got = in->irr[(size_t)j * in->w + i];
        double open = zs / (zs + loc[2]) * zs / (zs + loc[2]);
        v[q] = got;
        p.peak = fmax(p.peak, want);
        p.err = fmax(p.err, fabs(got - want));
        p.span += got > 0.5 * open;
        if (fabs(loc[0] - cx) < 0.5 * HOLE * g && fabs(loc[1] - cy) < 0.5 * HOLE * g) {
            p.n++;
            if (p.first < 0) p.first = q;
            p.last = q;
            p.cmax = fmax(p.cmax, got), p.cmin = fmin(p.cmin, got);
            p.fmax = fmax(p.fmax, want), p.fmin = fmin(p.fmin, want);
            const uint8_t *px = f->png->pixels + (size_t)(f->inset_rect.y0 + j) * f->png->stride +
                                3 * (size_t)(f->inset_rect.x0 + i);
            p.png_lo = px[1] < p.png_lo ? px[1] : p.png_lo, p.png_hi = px[1] > p.png_hi ? px[1] : p.png_hi;
        }
    }
    if (p.n >= 8) p.square = fine_stats(c, in->w, in->h, axis, at, p.first, p.last + 1);
    free(v);
    return p;
}

static eng_frame *render_box(int w, int h, int inset)
{
    eng_scene s = scene("box", NULL, w, h);
    s.render.inset = inset;
    eng_frame *f = frame_for(&s);
    eng_error e;
    if (eng_frame_render(&s, f, &e)) {
        printf("render box %dx%d: %s\n", w, h, e.msg);
        exit(1);
    }
    return f;
}

static void defaults(void)
{
    eng_scene s = scene("box", NULL, 512, 512);
    check_true("box: the inset is on by default", s.render.inset == 1, "render.inset 1");
    double t0 = omp_get_wtime();
    eng_frame *f = render_box(512, 512, 1);
    printf("     box 512x512 with its inset: %.2f s (%s)\n", omp_get_wtime() - t0, f->summary);
    if (!f->inset_shown) {
        check_true("box: the inset is drawn", 0, "no inset");
        eng_frame_destroy(f);
        return;
    }
    const eng_frame *in = f->inset;
    char what[256];
    snprintf(what, sizeof what, "%dx%d at (%d, %d) of 512x512", in->w, in->h, f->inset_rect.x0, f->inset_rect.y0);
    check_true("box: inset a third of the picture", in->w == 512 / 3 && in->h == 512 / 3, what);
    /* the row and column through the spot's centre */
    double c[3], px[2];
    eng_scene_spot_centre(&s, &f->spot, c);
    eng_camera_project(&f->inset_camera, in->w, in->h, c, px, NULL);
    for (int axis = 0; axis < 2; axis++) {
        profile p = line_profile(f, axis, (int)px[1 - axis]);
        const char *ax = axis ? "column" : "row";
        double contrast = (p.cmax - p.cmin) / (p.cmax + p.cmin), want = (p.fmax - p.fmin) / (p.fmax + p.fmin);
        printf("     %s %d: %d pixels in the lit square; |inset - Fresnel| <= %.2e of peak %.3f; contrast %.3f "
               "(Fresnel %.3f); PNG green %d..%d; %d of %d px above half the open irradiance\n",
               ax, (int)px[1 - axis], p.n, p.err / p.peak, p.peak, contrast, want, p.png_lo, p.png_hi, p.span,
               axis ? in->h : in->w);
        printf("     %s: Fresnel's finest fringe in the square %.2f px, %d maxima; rms share at periods under 2 px "
               "%.3f\n", ax, p.square.px_per_fringe, p.square.maxima, p.square.unresolved);
        char name[96];
        /* the planner's tolerance is 1e-4 of the peak; floats add 6e-8 */
        snprintf(name, sizeof name, "inset %s vs Fresnel square aperture, /peak", ax);
        check_le(name, p.err / p.peak, 1e-4);
        snprintf(name, sizeof name, "inset %s: Michelson contrast in the lit square", ax);
        check_report(contrast > 0.3 && fabs(contrast - want) <= 1e-3, name, "%.4f > 0.3, Fresnel %.4f", contrast, want);
        snprintf(name, sizeof name, "inset %s: the fringes show in the PNG", ax);
        check_report(p.png_hi - p.png_lo >= 64, name, "green %d..%d, >= 64 levels apart", p.png_lo, p.png_hi);
        snprintf(name, sizeof name, "inset %s: the spot spans > 30%% of it", ax);
        check_report(p.span > 0.3 * (axis ? in->h : in->w), name, "%d of %d pixels", p.span, axis ? in->h : in->w);
        /* Every ripple at 2 pixels or more would take 2 a^2/(lambda Z), 182
         * pixels across the square, where the inset gives it 118: the far
         * edge's faint waves (11-22 um) are finer. They carry a few per cent
         * of the variance; the picture's footprint filter averages them. */
        snprintf(name, sizeof name, "inset %s: fringes resolved (variance at >= 2 px)", ax);
        double share = p.square.unresolved * p.square.unresolved;
        check_report(p.n >= 8 && share <= 0.05, name, "%.1f %% of the square's variance under 2 px <= 5 %%", 100 * share);
    }
    eng_frame_destroy(f);
}

/* The framing rule: every corner in view, one on the edge. */
static void framing(void)
{
    eng_scene s = scene("box", NULL, 96, 64);
    alf_box b = {{3.9 * MM, 1.9 * MM, 19.5 * MM}, {5.4 * MM, 3.4 * MM, 19.99 * MM}};
    eng_camera c;
    eng_error e;
    int ok = !eng_scene_spot_camera(&s, &b, &s.camera, 96, 64, &c, &e);
    double worst = 0, edge = INFINITY;
    for (int q = 0; ok && q < 8; q++) {
        double loc[3] = {q & 1 ? b.hi[0] : b.lo[0], q & 2 ? b.hi[1] : b.lo[1], q & 4 ? b.hi[2] : b.lo[2]};
        double p[3] = {loc[0], OCC_Y - loc[2], loc[1]}, px[2], depth;
        ok &= eng_camera_project(&c, 96, 64, p, px, &depth);
        double out = fmax(fmax(-px[0], px[0] - 96), fmax(-px[1], px[1] - 64));
        worst = fmax(worst, out);
        edge = fmin(edge, fabs(out));
    }
    char what[128];
    snprintf(what, sizeof what, "corners at most %.2e px outside, nearest edge %.2e px", worst, edge);
    check_true("framing rule: the box's corners fill the view", ok && worst <= 1e-9 && edge <= 1e-9, what);
    eng_camera bad = s.camera;
    bad.fovy = -1;
    check_true("framing rule: a bad camera is refused", eng_camera_frame_box(&bad, NULL, 0, 8, 8, &c, &e) == ENG_ERR_PARAM,
               e.msg);
}

/* Threads, reuse, and the raw frame: all at 96x96 (a 32x32 inset). */

/* Counts the progress reports of the inset's own frame ("inset: <stage>"). */
static int count_inset_stages(void *user, double fraction, double eta_s, const char *stage)
{
    (void)fraction, (void)eta_s;
    if (!strncmp(stage, "inset:", 6)) ++*(int *)user;
    return 0;
}

static void determinism(void)
{
    omp_set_num_threads(1);
    eng_frame *a = render_box(96, 96, 1);
    omp_set_num_threads(2);
    eng_frame *b = render_box(96, 96, 1);
    eng_frame *off = render_box(96, 96, 0);
    size_t n = 96 * 96, ni = (size_t)32 * 32;
    int same = a->inset_shown && b->inset_shown && !memcmp(a->png->pixels, b->png->pixels, (size_t)a->png->stride * 96) &&
               !memcmp(a->inset->irr, b->inset->irr, sizeof *a->irr * ni);
    char lw[96];
    snprintf(lw, sizeof lw, "PNG and the inset's irradiance; %ld of its %ld lit pixels from lines",
             a->inset_shown ? a->inset->line_points : 0, a->inset_shown ? a->inset->lit : 0);
    check_true("inset: same bytes at 1 and 2 threads", same && a->inset->line_points > 0, lw);
    check_true("inset: the raw frame is the main view's",
               !memcmp(a->irr, off->irr, sizeof *a->irr * n) && !memcmp(a->rgb, off->rgb, sizeof *a->rgb * n * 3),
               "irradiance and rgb equal the frame without it");
    long outside = 0, inside = 0;
    eng_rect r = a->inset_rect;
    for (int j = 0; j < 96; j++)
        for (int i = 0; i < 96 * 3; i++) {
            int in = i / 3 >= r.x0 - 2 && i / 3 < r.x1 + 2 && j >= r.y0 - 2 && j < r.y1 + 2;
            int d = a->png->pixels[(size_t)j * a->png->stride + i] != off->png->pixels[(size_t)j * off->png->stride + i];
            if (in) inside += d;
            else outside += d;
        }
    char what[96];
    snprintf(what, sizeof what, "%ld bytes differ outside, %ld inside", outside, inside);
    check_true("inset: the PNG changes only inside the inset", outside == 0 && inside > 0, what);
    /* A second render of the same scene into b keeps b's inset: no stage of
     * the inset's own frame runs ("inset: ..." progress), and its bytes are
     * a fresh frame's (a's). */
    eng_scene s = scene("box", NULL, 96, 96);
    eng_error e;
    int inset_stages = 0;
    eng_frame_set_progress(b, count_inset_stages, &inset_stages);
    int ok = !eng_frame_render(&s, b, &e);
    eng_frame_set_progress(b, NULL, NULL);
    snprintf(what, sizeof what, "%d stages of the inset's frame ran", inset_stages);
    check_true("inset: a second render keeps the inset's frame and bytes",
               ok && b->inset_shown && !memcmp(a->png->pixels, b->png->pixels, (size_t)a->png->stride * 96) &&
                   inset_stages == 0,
               what);
    /* and a changed scene does render it again (the count can see it) */
    eng_scene moved = s;
    moved.occluder.x.width *= 1.01;
    inset_stages = 0;
    eng_frame_set_progress(b, count_inset_stages, &inset_stages);
    ok = !eng_frame_render(&moved, b, &e);
    eng_frame_set_progress(b, NULL, NULL);
    snprintf(what, sizeof what, "%d stages of the inset's frame ran", inset_stages);
    check_true("inset: a changed aperture renders the inset again", ok && inset_stages > 0, what);
    eng_frame_destroy(a), eng_frame_destroy(b), eng_frame_destroy(off);
}

static eng_frame *render_scene(const eng_scene *s)
{
    eng_frame *f = frame_for(s);
    eng_error e;
    if (eng_frame_render(s, f, &e)) {
        printf("render %s: %s\n", s->name, e.msg);
        exit(1);
    }
    return f;
}

/* Worst |a - b| of two frames' raw irradiance and linear rgb over each's
 * peak (b's). */
static void frame_diff(const eng_frame *a, const eng_frame *b, double *irr, double *rgb)
{
    size_t n = (size_t)a->w * a->h;
    double pi = 0, pr = 0, di = 0, dr = 0;
    for (size_t k = 0; k < n * a->nl; k++) pi = fmax(pi, b->irr[k]), di = fmax(di, fabs(a->irr[k] - b->irr[k]));
    for (size_t k = 0; k < 3 * n; k++) pr = fmax(pr, b->rgb[k]), dr = fmax(dr, fabs(a->rgb[k] - b->rgb[k]));
    *irr = pi > 0 ? di / pi : INFINITY, *rgb = pr > 0 ? dr / pr : INFINITY;
}

/* A head-on view shares one gather (and one footprint filter) per column and
 * row: the same frame gathered pixel by pixel (render.per_pixel) must agree
 * to 1e-9 of its peak. Then a view where the lines' rule for the filter
 * matters: the box moved so that its top's edge crosses the spot, seen
 * head-on from beside it, so that the side face, the same mesh, widens the
 * footprints of the top's last pixels along X without moving them. */
static void compare_lines(const char *what, const eng_scene *s, const eng_frame *a, const eng_frame *b)
{
    double di, dr;
    frame_diff(a, b, &di, &dr);
    printf("     %s: %ld lit, %ld filtered; lines gave %ld points, %ld filters; per pixel %ld, %ld\n", what, a->lit,
           a->filtered, a->line_points, a->line_filters, b->line_points, b->line_filters);
    char name[128], msg[256];
    snprintf(name, sizeof name, "%s: lines vs per pixel", what);
    snprintf(msg, sizeof msg, "irradiance %.2e, rgb %.2e of peak <= 1e-9", di, dr);
    check_report(di <= 1e-9 && dr <= 1e-9, name, "%s", msg);
    snprintf(name, sizeof name, "%s: the lines serve the lit pixels", what);
    check_report(a->line_points >= 0.5 * a->lit && a->line_filters > 0 && a->filtered > 0 && !b->line_points, name,
                 "%ld of %ld points, %ld filters from lines; none with per_pixel (%s)", a->line_points, a->lit,
                 a->line_filters, s->name);
}

static void lines(void)
{
    eng_scene s = scene("box", NULL, 192, 192);
    eng_frame *a = render_scene(&s);
    s.render.per_pixel = 1;
    eng_frame *b = render_scene(&s);
    if (a->inset_shown && b->inset_shown) compare_lines("box 192x192's inset", &s, a->inset, b->inset);
    else check_true("box 192x192: inset drawn", 0, "no inset");
    check_true("box 192x192: the main view takes no lines", !a->line_points, "its camera is not head-on");
    eng_frame_destroy(a), eng_frame_destroy(b);

    s = scene("box", NULL, 96, 96);
    s.render.inset = 0;
    double d = OCC_Y - TOP_Y, xc = d * tan(POLAR) * cos(AZIMUTH), zc = d * tan(POLAR) * sin(AZIMUTH);
    s.meshes[1].box.centre[2] = zc - 0.5 * s.meshes[1].box.size[2];
    double eye[3] = {xc - 5 * MM, TOP_Y + 10 * MM, zc + 0.5 * MM}, tgt[3] = {eye[0], 0, eye[2]}, up[3] = {0, 0, -1};
    s.camera = eng_camera_look_at(eye, tgt, up, 66 * DEG, 1 * MM, 200 * MM);
    a = render_scene(&s);
    s.render.per_pixel = 1;
    b = render_scene(&s);
    compare_lines("box's edge head-on 96x96", &s, a, b);
    /* every lit pixel filtered: those whose point but not filter came from
     * the lines are the ones the side face widened */
    check_report(a->filtered == a->lit && a->line_filters < a->line_points, "box's edge: footprints widened on a line",
                 "%ld of %ld pixels on their lines keep a filter of their own", a->line_points - a->line_filters,
                 a->line_points);
    eng_frame_destroy(a), eng_frame_destroy(b);
}

static char bin[512];

static int run(const char *args) { return check_run(bin, "alf-render", args, "build/test_inset_err.txt"); }

static int exists(const char *p) { return check_exists(p); }

static void cli(void)
{
    static const struct { const char *args, *says; } bad[] = {
        {"box --res 48x48 --inset maybe -o build/ti.png", "'maybe'"},
        {"box --res 48x48 --inset off --inset-pfm build/ti.pfm -o build/ti.png", "--inset off"},
        {"young --res 48x48 --inset-pfm build/ti.pfm -o build/ti.png", "no inset"},
        {"box --res 48x48 --inset-pfm build/ti.txt -o build/ti.png", "build/ti.txt"},
        {"box --res 48x48 --pfm build/ti.pfm --inset-pfm build/ti.pfm -o build/ti.png", "both name 'build/ti.pfm'"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        remove("build/ti.png"), remove("build/ti.pfm");
        int rc = run(bad[k].args);
        char *msg = check_slurp("build/test_inset_err.txt", NULL);
        char name[128], what[512];
        snprintf(name, sizeof name, "alf-render %.60s", bad[k].args);
        snprintf(what, sizeof what, "status %d, says %s: %.200s", rc, bad[k].says, msg ? msg : "");
        check_true(name, rc == 2 && msg && strstr(msg, bad[k].says) && !exists("build/ti.png") && !exists("build/ti.pfm"),
                   what);
        free(msg);
    }
    remove("build/ti.pfm");
    int rc = run("box --res 48x48 -o build/ti.png --inset-pfm build/ti.pfm");
    eng_imagef *img = NULL;
    eng_error e;
    int ok = rc == 0 && !eng_imagef_read_pfm("build/ti.pfm", &img, &e) && img->w == 16 && img->h == 16;
    check_true("alf-render --inset-pfm writes the inset's raw frame", ok, "16x16 for a 48x48 box");
    eng_imagef_destroy(img);
    remove("build/ti.png"), remove("build/ti.pfm");
}

/* 1 when the box at 96x96 renders under an optics cap of cap bytes. */
static int fits(int inset, double cap)
{
    eng_scene s = scene("box", NULL, 96, 96);
    s.render.inset = inset;
    s.render.max_bytes = cap;
    eng_frame *f = NULL;
    eng_error e;
    int ok = !eng_frame_create(96, 96, s.spectrum.n, &f, &e) && !eng_frame_render(&s, f, &e);
    eng_frame_destroy(f);
    return ok;
}

/* The smallest cap (to 1 %) at which the box renders, by bisection. */
static double least_cap(int inset)
{
    double lo = 1e3, hi = 1e9;
    while (hi > 1.01 * lo) {
        double mid = sqrt(lo * hi);
        if (fits(inset, mid)) hi = mid;
        else lo = mid;
    }
    return hi;
}

/* One memory cap bounds both views' optics: the inset's gathers get what
 * the main view's leave, so the inset needs a larger cap than the main
 * view alone (it used to be given the whole cap again). */
static void memory(void)
{
    double main_only = least_cap(0), both = least_cap(1);
    char what[128];
    snprintf(what, sizeof what, "main view alone from %.4g MB, with its inset from %.4g MB", main_only / 1048576,
             both / 1048576);
    check_true("inset: the main view and its inset share one memory cap", both > 1.05 * main_only, what);
    check_true("inset: under the main view's own least cap the inset is refused", !fits(1, main_only), what);
}

int main(int argc, char **argv)
{
    (void)argc;
    check_build_dir(argv[0], bin, sizeof bin);
    framing();
    lines();
    determinism();
    cli();
    defaults();
    memory();
    return check_summary("test_inset");
}
