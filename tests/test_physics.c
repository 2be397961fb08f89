/* test_physics.c - every scene's frame against physics written in this file.
 *
 * test_render compares the planar screens (young, aperture) with Fresnel
 * integrals pixel by pixel; this does the same for the other four, from the
 * raw irradiance eng_frame.irr (what the PFM holds), each against a value
 * computed here, apart from the gather:
 *   - lens: the edge response at the focal plane is the running integral of
 *     the line spread function, the square pupil's sinc^2; its integral is
 *     1/2 + Si(2 pi u)/pi - sin^2(pi u)/(pi^2 u), Si by a Gauss-Legendre
 *     quadrature written here;
 *   - fabric: the curtain's Fraunhofer pattern |t^(theta/lambda)|^2, the
 *     binary grating's orders at q lambda/p with weights sinc^2(duty q), in
 *     closed form at each pixel's direction;
 *   - box: the lit spot against the Fresnel-integral reference of a point
 *     source 50 m away through the 1 mm square, at each pixel's world point;
 *   - wavy: each pixel of the moving mesh against the Fresnel-integral
 *     reference of the two slits at the pixel's own world point.
 * World points come from a G-buffer rendered here through the public
 * rasteriser (eng.h), from the scene's own mesh descriptions. The scenes'
 * physical parameters are checked against physics.md section 8 first, so a
 * changed scene cannot pass as a changed reference.
 * Bounds: the planner's target tol, 1e-4 of the peak (the fabric's gather is
 * planned at 1e-3), or test_render's 1e-3 for raw frames where a check says
 * so. Checks marked KNOWN fail today because the engine is wrong there. */
#include "check.h"
#include "eng_scene.h"
#include "frames.h"
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846
#define MM 1e-3
#define NM 1e-9

static void render(const eng_scene *s, eng_frame *f)
{
    eng_error e;
    if (eng_frame_render(s, f, &e)) {
        printf("render %s: %s\n", s->name, e.msg);
        exit(1);
    }
}

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* ------------------------------------------------ the tests' own numerics */

/* Gauss-Legendre nodes on [-1, 1] by Newton on the recurrence. */
typedef struct gl_rule { int n; double x[24], w[24]; } gl_rule;

static void gl_make(gl_rule *g, int n)
{
    g->n = n;
    for (int i = 0; i < n; i++) {
        double x = cos(PI * (i + 0.75) / (n + 0.5)), dp = 1;
        for (int it = 0; it < 100; it++) {
            double p0 = 1, p1 = x;
            for (int k = 2; k <= n; k++) {
                double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
                p0 = p1, p1 = p2;
            }
            dp = n * (x * p1 - p0) / (x * x - 1);
            double dx = p1 / dp;
            x -= dx;
            if (fabs(dx) < 1e-16) break;
        }
        g->x[i] = x, g->w[i] = 2 / ((1 - x * x) * dp * dp);
    }
}

static gl_rule GL;

/* Si(x) = int_0^x sin(t)/t dt, panels of at most 1 rad, 16 points each. */
static double si(double x)
{
    if (x < 0) return -si(-x);
    int m = (int)ceil(x) + 1;
    double h = x / m, s = 0;
    for (int p = 0; p < m; p++)
        for (int i = 0; i < GL.n; i++) {
            double t = (p + 0.5 + 0.5 * GL.x[i]) * h;
            s += 0.5 * h * GL.w[i] * sin(t) / t;
        }
    return s;
}

/* int_{-inf}^u sinc^2(t) dt, sinc(t) = sin(pi t)/(pi t): by parts,
 * int_0^u sinc^2 = Si(2 pi u)/pi - sin^2(pi u)/(pi^2 u), and the whole is 1. */
static double sinc2_cdf(double u)
{
    if (u == 0) return 0.5;
    double s = sin(PI * u);
    return 0.5 + si(2 * PI * u) / PI - s * s / (PI * PI * u);
}

static double sinc(double u) { return u == 0 ? 1 : sin(PI * u) / (PI * u); }

/* |t^(f)|^2 of n slits of width w at pitch p, centred: w^2 sinc^2(w f)
 * (sin(n pi p f)/sin(pi p f))^2, the array factor taken at its limit n^2
 * where sin(pi p f) vanishes. */
static double slits_power(int n, double w, double p, double f)
{
    double env = w * sinc(w * f), v = p * f, d = sin(PI * v), af;
    if (fabs(d) < 1e-9) af = (double)n * n;
    else {
        af = sin(n * PI * v) / d;
        af *= af;
    }
    return env * env * af;
}

/* ------------------------------------------------------- world points */

/* The G-buffer of the scene's own meshes and camera, drawn here with the
 * public rasteriser: the world point behind each pixel. */
static eng_gbuffer *gbuffer_of(const eng_scene *s)
{
    eng_error e;
    eng_raster *r;
    eng_gbuffer *gb;
    eng_raster_desc rd = {.w = s->render.w, .h = s->render.h, .tile = s->render.tile, .cull = ENG_CULL_BACK};
    if (eng_raster_create(&rd, &r, &e) || eng_gbuffer_create(s->render.w, s->render.h, &gb, &e) ||
        eng_raster_begin(r, &s->camera, &e)) {
        printf("gbuffer: %s\n", e.msg);
        exit(1);
    }
    for (int i = 0; i < s->nmeshes; i++) {
        const eng_mesh_spec *m = &s->meshes[i];
        eng_mesh *mesh = NULL;
        eng_result rr;
        if (m->kind == ENG_MESH_PLANE) rr = eng_mesh_plane_create(&m->plane, &mesh, &e);
        else if (m->kind == ENG_MESH_WAVY) rr = eng_mesh_wavy_create(&m->wavy, s->time, &mesh, &e);
        else {
            eng_box_desc b = m->box;
            b.inward = m->kind == ENG_MESH_ROOM;
            rr = eng_mesh_box_create(&b, &mesh, &e);
        }
        if (rr) {
            printf("mesh %d: %s\n", i, e.msg);
            exit(1);
        }
        mesh->id = i;
        memcpy(mesh->albedo, m->albedo, sizeof mesh->albedo);
        if (eng_raster_draw(r, mesh, &e)) {
            printf("draw: %s\n", e.msg);
            exit(1);
        }
        eng_mesh_destroy(mesh);
    }
    if (eng_raster_gbuffer(r, gb, &e)) {
        printf("gbuffer: %s\n", e.msg);
        exit(1);
    }
    eng_raster_destroy(r);
    return gb;
}

/* The occluder's frame, by its definition in alf.h: u, v made orthonormal, n = u x v. */
typedef struct frame3 { double o[3], u[3], v[3], n[3]; } frame3;

static frame3 occluder_frame(const alf_occluder *oc)
{
    frame3 f;
    memcpy(f.o, oc->origin, sizeof f.o);
    double nu = sqrt(dot3(oc->u, oc->u));
    for (int k = 0; k < 3; k++) f.u[k] = oc->u[k] / nu;
    double pv = dot3(oc->v, f.u);
    for (int k = 0; k < 3; k++) f.v[k] = oc->v[k] - pv * f.u[k];
    double nv = sqrt(dot3(f.v, f.v));
    for (int k = 0; k < 3; k++) f.v[k] /= nv;
    f.n[0] = f.u[1] * f.v[2] - f.u[2] * f.v[1];
    f.n[1] = f.u[2] * f.v[0] - f.u[0] * f.v[2];
    f.n[2] = f.u[0] * f.v[1] - f.u[1] * f.v[0];
    return f;
}

static void to_frame(const frame3 *f, const double p[3], double q[3])
{
    double d[3] = {p[0] - f->o[0], p[1] - f->o[1], p[2] - f->o[2]};
    q[0] = dot3(d, f->u), q[1] = dot3(d, f->v), q[2] = dot3(d, f->n);
}

/* ------------------------------------------------------------ scenes */

/* physics.md section 8 and the README, written down: the scene must be the
 * one the references below describe. */
static void parameters(void)
{
    eng_scene s = scene("lens", NULL, 16, 16);
    check_near("lens: f = 18 mm (physics.md Fig. 14)", s.focal, 18 * MM, 1e-15);
    check_near("lens: square pupil f/5.6 (F/5.6)", s.occluder.x.width, 18 * MM / 5.6, 1e-15);
    check_true("lens: pupil square, lens on both axes, sensor at the focal plane",
               s.occluder.y.width == s.occluder.x.width && s.occluder.x.kind == ALF_TX_LENS &&
                   s.occluder.y.kind == ALF_TX_LENS && s.planar_screen &&
                   fabs(s.meshes[0].plane.centre[2] - 18 * MM) < 1e-15,
               "kind, width, sensor Z");
    s = scene("fabric", NULL, 16, 16);
    check_true("fabric: binary grating pitch 0.1 mm, duty 0.5, tile 2 mm, both axes",
               s.occluder.x.kind == ALF_TX_BIN_GRATING && s.occluder.y.kind == ALF_TX_BIN_GRATING &&
                   fabs(s.occluder.x.pitch - 0.1 * MM) < 1e-18 && fabs(s.occluder.y.pitch - 0.1 * MM) < 1e-18 &&
                   s.occluder.x.duty == 0.5 && s.occluder.y.duty == 0.5 && fabs(s.occluder.x.width - 2 * MM) < 1e-18,
               "pitch, duty, width");
    s = scene("box", NULL, 16, 16);
    double d[3] = {s.source.pos[0] - s.occluder.origin[0], s.source.pos[1] - s.occluder.origin[1],
                   s.source.pos[2] - s.occluder.origin[2]};
    check_true("box: 1 x 1 mm aperture, room 40 mm, box 20 mm, point source 50 m away",
               s.occluder.x.kind == ALF_TX_SLITS && fabs(s.occluder.x.width - 1 * MM) < 1e-18 &&
                   fabs(s.occluder.y.width - 1 * MM) < 1e-18 && s.source.kind == ALF_SOURCE_POINT &&
                   fabs(sqrt(dot3(d, d)) - 50) < 1e-9 && fabs(s.meshes[0].box.size[0] - 40 * MM) < 1e-15 &&
                   fabs(s.meshes[1].box.size[0] - 20 * MM) < 1e-15,
               "aperture, source distance, room and box sizes");
    s = scene("wavy", NULL, 16, 16);
    check_true("wavy: 200 x 200 mm surface, slits 1000 mm above it, plane wave down",
               fabs(s.meshes[0].wavy.size_u - 0.2) < 1e-15 && fabs(s.meshes[0].wavy.size_v - 0.2) < 1e-15 &&
                   fabs(s.occluder.origin[1] - 1.0) < 1e-15 && s.source.kind == ALF_SOURCE_PLANE &&
                   s.source.dir[1] < 0 && s.occluder.x.count == 2,
               "surface, distance, source");
}

/* Lens: the sensor row at each wavelength against the integral of sinc^2,
 * E(X) = C(a X/(lambda f)), the edge response of a square pupil of side a at
 * focus, point-sampled at the pixel centres like every raw frame. The bound
 * is test_render's for raw frames, 1e-3 of the peak (E's is 1).
 * KNOWN FAILING (issue 16 report): the engine integrates the line spread
 * function by the trapezoid rule on nodes lambda f/(8 a) apart over
 * [-80, 80] lambda f/a and reads the sensor by linear interpolation between
 * those nodes, 3 sensor pixels apart at F/5.6: that interpolation errs by up
 * to 5e-3 near the edge, and the truncated tails add 1/(2 pi^2 80) = 6.3e-4
 * everywhere. The second check guards that present state (2x its 5.0e-3)
 * until the engine is fixed, so that a planted fault still shows. */
static void lens(double fnumber, int w)
{
    eng_scene_overrides o;
    eng_scene_overrides_init(&o);
    if (fnumber > 0) o.fnumber = fnumber;
    eng_scene s = scene("lens", &o, w, 4);
    eng_frame *f = frame_for(&s);
    render(&s, f);
    double a = s.occluder.x.width, fl = s.focal, sx = s.screen[0], worst = 0;
    int nl = s.spectrum.n, rows_same = 1;
    for (int l = 0; l < nl; l++) {
        double lam = s.spectrum.lambda[l];
        for (int i = 0; i < w; i++) {
            double X = -0.5 * sx + (i + 0.5) * sx / w, want = sinc2_cdf(a * X / (lam * fl));
            double got = f->irr[(size_t)i * nl + l];
            worst = fmax(worst, fabs(got - want));
            for (int j = 1; j < 4; j++) rows_same &= f->irr[((size_t)j * w + i) * nl + l] == got;
        }
    }
    double fn = fl / a;
    char lab[128];
    snprintf(lab, sizeof lab, "lens F/%.3g %d px x %d wavelengths: edge response vs int sinc^2", fn, w, nl);
    check_report(worst <= 1e-3, lab, "%.3e <= 1.000e-03%s", worst,
                 worst <= 1e-3 ? "" : "  [KNOWN: engine edge_row interpolation, see README Tests]");
    snprintf(lab, sizeof lab, "lens F/%.3g: the same, regression guard at 2x today's 5.0e-3", fn);
    check_le(lab, worst, 1e-2);
    snprintf(lab, sizeof lab, "lens F/%.3g: every sensor row the same", fn);
    check_true(lab, rows_same, "4 rows");
    eng_frame_destroy(f);
}

/* Fabric, one light on a pixel's axis, one wavelength chosen so that the
 * orders q lambda/p fall on pixel centres 32 pixels apart: the row through
 * the light holds the x pattern times one y value, so the orders' ratios to
 * the zeroth are the grating's sinc^2(duty q) (|t^|^2 at q/p is
 * (N duty p sinc(duty q))^2), each a local maximum. */
static void fabric_orders(double duty)
{
    eng_scene_overrides o;
    eng_scene_overrides_init(&o);
    o.duty = duty;
    int w = 512, h = 512, step = 32;
    eng_scene s = scene("fabric", &o, w, h);
    double tx = tan(0.5 * s.camera.fovy) * w / h, px = 2 * tx / w, p = s.occluder.x.pitch;
    alf_error ae;
    alf_spectrum_make(&s.spectrum, 1, p * step * px / NM, 0, &ae);
    s.spectrum_auto = 0;
    /* one light, on the centre of pixel (w/2, h/2) */
    s.nlights = 1;
    double right[3], up[3], fwd[3];
    eng_camera_basis(&s.camera, right, up, fwd);
    double sxl = (2.0 * (w / 2 + 0.5) / w - 1) * tx, syl = (1 - 2.0 * (h / 2 + 0.5) / h) * tan(0.5 * s.camera.fovy);
    for (int k = 0; k < 3; k++) s.lights[0].pos[k] = s.camera.eye[k] + 9.9 * (fwd[k] + sxl * right[k] + syl * up[k]);
    eng_frame *f = frame_for(&s);
    render(&s, f);
    const float *row = f->irr + (size_t)(h / 2) * w;
    double i0 = row[w / 2], worst = 0;
    int maxima = 1, orders = 0;
    for (int q = -7; q <= 7; q++) {
        int i = w / 2 + q * step;
        if (q == 0 || i < 1 || i >= w - 1) continue;
        double want = sinc(duty * q) * sinc(duty * q), got = row[i] / i0;
        worst = fmax(worst, fabs(got - want));
        if (want > 1e-3) maxima &= row[i] > row[i - 1] && row[i] > row[i + 1];
        orders++;
    }
    char lab[128], what[128];
    snprintf(lab, sizeof lab, "fabric duty %.2g, %d orders: I_q / I_0 vs sinc^2(duty q)", duty, orders);
    check_le(lab, worst, 1e-3);
    snprintf(lab, sizeof lab, "fabric duty %.2g: the orders at q lambda/p are local maxima", duty);
    snprintf(what, sizeof what, "%d orders, %.4g nm", orders, s.spectrum.lambda[0] / NM);
    check_true(lab, maxima && orders >= 10, what);
    eng_frame_destroy(f);
}

/* Fabric as built (4 lights, 7 wavelengths): every pixel against the sum
 * over lights of the curtain's Fraunhofer radiance E |t^(theta/lambda)|^2 /
 * (lambda^2 A), E = 1/r^2 the light's irradiance at the curtain, A the tile's
 * area, theta the pixel's direction less the light's (paraxial slopes in the
 * camera frame; the curtain's y runs down the image). */
static void fabric_frame(int w)
{
    eng_scene s = scene("fabric", NULL, w, w);
    eng_frame *f = frame_for(&s);
    render(&s, f);
    double right[3], up[3], fwd[3];
    eng_camera_basis(&s.camera, right, up, fwd);
    double ty = tan(0.5 * s.camera.fovy), tx = ty * (s.camera.aspect > 0 ? s.camera.aspect : 1.0);
    const alf_tx_desc *g = &s.occluder.x;
    int n = (int)floor(g->width / g->pitch + 1e-9), nl = s.spectrum.n;
    double A = s.occluder.x.width * s.occluder.y.width, peak = 0, worst = 0;
    double *ref = calloc((size_t)w * w * nl, sizeof *ref);
    for (int L = 0; L < s.nlights; L++) {
        double dl[3];
        for (int k = 0; k < 3; k++) dl[k] = s.lights[L].pos[k] - s.camera.eye[k];
        double dz = dot3(dl, fwd), lx = dot3(dl, right) / dz, ly = -dot3(dl, up) / dz, E = 1 / dot3(dl, dl);
        for (int l = 0; l < nl; l++) {
            double lam = s.spectrum.lambda[l];
            for (int j = 0; j < w; j++) {
                double thy = -(1 - 2.0 * (j + 0.5) / w) * ty - ly;
                double py = slits_power(n, g->duty * g->pitch, g->pitch, thy / lam);
                for (int i = 0; i < w; i++) {
                    double thx = (2.0 * (i + 0.5) / w - 1) * tx - lx;
                    double px = slits_power(n, g->duty * g->pitch, g->pitch, thx / lam);
                    ref[((size_t)j * w + i) * nl + l] += E * px * py / (lam * lam * A);
                }
            }
        }
    }
    for (size_t k = 0; k < (size_t)w * w * nl; k++) peak = fmax(peak, ref[k]);
    for (size_t k = 0; k < (size_t)w * w * nl; k++) worst = fmax(worst, fabs(f->irr[k] - ref[k]));
    char lab[128];
    snprintf(lab, sizeof lab, "fabric %dx%d, %d lights x %d wavelengths vs Fraunhofer, /peak", w, w, s.nlights, nl);
    check_le(lab, worst / peak, 1e-3);
    free(ref);
    eng_frame_destroy(f);
}

/* Surface scenes: the frame's lit pixels against a Fresnel-integral
 * reference at each pixel's world point, in the occluder frame. */
typedef struct surface_result { long lit, compared, dropped; double peak, worst, dropped_max; } surface_result;

static surface_result surface(const eng_scene *s, const eng_frame *f, const alf_slit *sx, int nx, const alf_slit *sy,
                              int ny, int (*open_path)(const eng_scene *, const double *))
{
    surface_result r = {0};
    eng_gbuffer *gb = gbuffer_of(s);
    frame3 fr = occluder_frame(&s->occluder);
    double xs = 0, ys = 0, zs = 0, th[2] = {0, 0};
    if (s->source.kind == ALF_SOURCE_POINT) {
        double q[3];
        to_frame(&fr, s->source.pos, q);
        xs = q[0], ys = q[1], zs = -q[2];
    } else {
        double dz = dot3(s->source.dir, fr.n);
        th[0] = dot3(s->source.dir, fr.u) / dz, th[1] = dot3(s->source.dir, fr.v) / dz;
    }
    double lam = s->spectrum.lambda[0];
    long np = (long)f->w * f->h;
    double *ref = malloc(sizeof *ref * (size_t)np);
#pragma omp parallel for schedule(dynamic, 64)
    for (long k = 0; k < np; k++) {
        ref[k] = 0;
        if (gb->id[k] < 0) continue;
        double q[3];
        to_frame(&fr, gb->pos + 3 * k, q);
        if (!(q[2] > 0)) continue;
        ref[k] = alf_ref_slits_1d(sx, nx, lam, q[2], xs, zs, th[0], q[0]) *
                 alf_ref_slits_1d(sy, ny, lam, q[2], ys, zs, th[1], q[1]);
    }
    for (long k = 0; k < np; k++) {
        if (f->irr[(size_t)k * f->nl] != 0) r.lit++;
        r.peak = fmax(r.peak, ref[k]);
    }
    for (long k = 0; k < np; k++) {
        double got = f->irr[(size_t)k * f->nl];
        if (got != 0) {
            r.compared++;
            r.worst = fmax(r.worst, fabs(got - ref[k]));
        } else if (gb->id[k] >= 0 && open_path && open_path(s, gb->pos + 3 * k) && ref[k] > 1e-3 * r.peak) {
            r.dropped++;
            r.dropped_max = fmax(r.dropped_max, ref[k]);
        }
    }
    free(ref);
    eng_gbuffer_destroy(gb);
    return r;
}

/* Points on the box's top face: nothing stands between them and the ceiling
 * aperture above, so the light there is not shadowed. */
static int on_box_top(const eng_scene *s, const double *p)
{
    const eng_box_desc *b = &s->meshes[1].box;
    return fabs(p[1] - (b->centre[1] + 0.5 * b->size[1])) < 1e-9 && fabs(p[0] - b->centre[0]) < 0.5 * b->size[0] &&
           fabs(p[2] - b->centre[2]) < 0.5 * b->size[2];
}

static void box(const char *label, const eng_scene_overrides *o, int res)
{
    eng_scene s = scene("box", o, res, res);
    eng_frame *f = frame_for(&s);
    render(&s, f);
    alf_slit sx = {s.occluder.x.center, s.occluder.x.width}, sy = {s.occluder.y.center, s.occluder.y.width};
    surface_result r = surface(&s, f, &sx, 1, &sy, 1, on_box_top);
    char lab[128], what[160];
    snprintf(lab, sizeof lab, "box %s %dx%d: lit spot pixels", label, res, res);
    check_report(r.lit >= 300 && r.lit == f->lit, lab, "%ld >= 300 (frame says %ld)", r.lit, f->lit);
    /* the planner's target, tol = 1e-4 of the peak */
    snprintf(lab, sizeof lab, "box %s: lit pixels vs Fresnel point source, /peak", label);
    check_le(lab, r.worst / r.peak, 1e-4);
    /* The beam stops at the tenth side lobe of the far zone, 10 lambda/a past
     * the geometric edge; this spot is in the near zone (N_F = 23), where the
     * edge's Fresnel tail is still 1/(2 pi^2 w^2) ~ 2 % of the open light there. */
    snprintf(lab, sizeof lab, "box %s: unshadowed light the frame drops, /peak", label);
    snprintf(what, sizeof what, "%.3e <= 1.000e-03 over %ld dark pixels of the box top", r.dropped_max / r.peak,
             r.dropped);
    check_report(r.dropped_max <= 1e-3 * r.peak, lab, "%s%s", what,
                 r.dropped_max <= 1e-3 * r.peak ? "" : "  [KNOWN: engine beam cut-off, see README Tests]");
    eng_frame_destroy(f);
}

static int anywhere(const eng_scene *s, const double *p)
{
    (void)s, (void)p;
    return 1;
}

static void wavy(double t, int res)
{
    eng_scene_overrides o;
    eng_scene_overrides_init(&o);
    o.time = t, o.have_time = 1;
    eng_scene s = scene("wavy", &o, res, res);
    eng_frame *f = frame_for(&s);
    render(&s, f);
    const alf_tx_desc *x = &s.occluder.x;
    alf_slit sx[2] = {{x->center - 0.5 * x->separation, x->width}, {x->center + 0.5 * x->separation, x->width}};
    alf_slit sy = {s.occluder.y.center, s.occluder.y.width};
    /* no shadows here, and the beam (10 lambda/a past the slits) is wider
     * than the surface: every visible point receives the light */
    surface_result r = surface(&s, f, sx, 2, &sy, 1, anywhere);
    char lab[128];
    snprintf(lab, sizeof lab, "wavy t = %.3g s %dx%d: lit pixels", t, res, res);
    check_report(r.lit >= 300 && r.lit == f->lit, lab, "%ld >= 300 (frame says %ld)", r.lit, f->lit);
    snprintf(lab, sizeof lab, "wavy t = %.3g s: each pixel vs Fresnel at its world point, /peak", t);
    check_le(lab, r.worst / r.peak, 1e-4);
    snprintf(lab, sizeof lab, "wavy t = %.3g s: light the frame drops, /peak", t);
    check_report(r.dropped_max <= 1e-4 * r.peak, lab, "%.3e <= 1.000e-04 (%ld visible pixels dark)",
                 r.dropped_max / r.peak, r.dropped);
    eng_frame_destroy(f);
}

/* Whether a pixel's footprint, half the distance to its same-surface
 * neighbours along X and Y in the occluder frame, holds more than a quarter
 * of the finest fringe lambda Z / span: the README's rule for footprint
 * filtering ("4 points per finest fringe"). */
static int needs_filter(const eng_gbuffer *gb, const frame3 *fr, long k, double lam, const double span[2])
{
    int i = (int)(k % gb->w), j = (int)(k / gb->w);
    const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
    double p[3], half[2] = {0, 0};
    to_frame(fr, gb->pos + 3 * k, p);
    for (int q = 0; q < 4; q++) {
        int ii = i + di[q], jj = j + dj[q];
        if (ii < 0 || jj < 0 || ii >= gb->w || jj >= gb->h) continue;
        long kk = (long)jj * gb->w + ii;
        if (gb->id[kk] != gb->id[k]) continue;
        double nb[3];
        to_frame(fr, gb->pos + 3 * kk, nb);
        for (int c = 0; c < 2; c++) half[c] = fmax(half[c], 0.5 * fabs(nb[c] - p[c]));
    }
    for (int c = 0; c < 2; c++)
        if (2 * half[c] * 4 > lam * p[2] / span[c]) return 1;
    return 0;
}

/* The wavy mesh's picture: a diffuse surface reflects albedo/pi times its
 * irradiance, the diffracted light's I max(0, n . d) / (n_occ . d) with d
 * the unit direction between the surface point and the occluder (the value
 * is the irradiance on planes parallel to the occluder, physics.md 9),
 * plus the room's ambient light. At 512x512 only the grazing far edge's
 * pixels need footprint filtering; the others show the point-sampled
 * irradiance. */
static void wavy_picture(void)
{
    int res = 512;
    eng_scene s = scene("wavy", NULL, res, res);
    eng_frame *f = frame_for(&s);
    render(&s, f);
    eng_gbuffer *gb = gbuffer_of(&s);
    frame3 fr = occluder_frame(&s.occluder);
    const alf_tx_desc *x = &s.occluder.x;
    alf_slit sx[2] = {{x->center - 0.5 * x->separation, x->width}, {x->center + 0.5 * x->separation, x->width}};
    alf_slit sy = {s.occluder.y.center, s.occluder.y.width};
    double lam = s.spectrum.lambda[0], peak = 0, worst = 0;
    double span[2] = {x->separation + x->width, s.occluder.y.width};
    long n = (long)res * res, covered = 0, tilted = 0, filtered = 0;
    float *want = calloc((size_t)n * 3, sizeof *want);
    unsigned char *skip = calloc((size_t)n, 1);
#pragma omp parallel for schedule(dynamic, 256) reduction(+ : covered, tilted, filtered)
    for (long k = 0; k < n; k++) {
        if (gb->id[k] < 0) continue;
        covered++;
        if (needs_filter(gb, &fr, k, lam, span)) {
            skip[k] = 1, filtered++;
            continue;
        }
        const double *p = gb->pos + 3 * k;
        double q[3], d[3] = {s.occluder.origin[0] - p[0], s.occluder.origin[1] - p[1], s.occluder.origin[2] - p[2]};
        double nrm[3] = {gb->normal[3 * k], gb->normal[3 * k + 1], gb->normal[3 * k + 2]};
        to_frame(&fr, p, q);
        double I = alf_ref_slits_1d(sx, 2, lam, q[2], 0, 0, 0, q[0]) * alf_ref_slits_1d(&sy, 1, lam, q[2], 0, 0, 0, q[1]);
        /* the surface takes cos(n, d) / cos(n_occ, d) of the value on planes
         * parallel to the occluder (physics.md 9); |d| cancels */
        double c = dot3(d, nrm) / q[2];
        if (dot3(d, nrm) / sqrt(dot3(d, d)) < 0.995) tilted++;
        for (int ch = 0; ch < 3; ch++)
            want[3 * k + ch] = (float)(gb->albedo[3 * k + ch] / PI *
                                       (s.ambient[ch] + s.source_scale * (c > 0 ? c : 0) * I));
    }
    for (long k = 0; k < 3 * n; k++) peak = fmax(peak, want[k]);
    for (long k = 0; k < 3 * n; k++)
        if (!skip[k / 3]) worst = fmax(worst, fabs(f->rgb[k] - want[k]));
    char what[160];
    snprintf(what, sizeof what, "frame %ld, the README's rule %ld, of %ld covered; %ld with n . d < 0.995", f->filtered,
             filtered, covered, tilted);
    check_true("wavy 512x512: filtered pixels as the README's rule says, few; the surface tilts",
               f->filtered == filtered && filtered < covered / 100 && tilted > covered / 4, what);
    snprintf(what, sizeof what, "wavy 512x512 picture vs albedo/pi (ambient + I n.d/n_occ.d), %ld pixels, /peak", covered - filtered);
    check_le(what, worst / peak, 1e-4);
    free(want), free(skip);
    eng_gbuffer_destroy(gb);
    eng_frame_destroy(f);
}

/* The README's numbers about these frames ("A model no larger than the
 * scene needs"), at the digits it prints. */
static void readme_numbers(void)
{
    eng_scene s = scene("box", NULL, 512, 512);
    /* with its inset (f->lit and the filter's numbers are the main view's) */
    eng_frame *f = frame_for(&s);
    render(&s, f);
    char what[200];
    check_near("README: the box room's lit spot is 440 pixels at 512x512", (double)f->lit, 440, 0);
    check_near("README: the box spot's fringes of 0.065 pixel", f->fringe_pixels, 0.065, 0.0005);
    snprintf(what, sizeof what, "up to %d x %d points", f->filter_points[0], f->filter_points[1]);
    check_true("README: the box spot's filter capped at 4 x 4", f->filter_points[0] == 4 && f->filter_points[1] == 4,
               what);
    snprintf(what, sizeof what, "x: %ld x %ld nodes, status %d (over the cap %d)", (long)f->plan.x.table_need_n,
             (long)f->plan.x.table_need_nz, (int)f->plan.x.table, (int)ALF_TABLE_OVER_CAP);
    check_true("README: the box room's table would need 29501 x 1447 nodes", f->plan.x.table == ALF_TABLE_OVER_CAP &&
               f->plan.x.table_need_n == 29501 && f->plan.x.table_need_nz == 1447, what);
    eng_frame_destroy(f);
    s = scene("wavy", NULL, 512, 512);
    f = frame_for(&s);
    render(&s, f);
    snprintf(what, sizeof what, "far field x %d y %d, N_F %.3g and %.3g", f->plan.x.far_field, f->plan.y.far_field,
             f->plan.x.fresnel_number, f->plan.y.fresnel_number);
    check_true("README: the wavy mesh takes the far field on both axes, N_F 5.6e-3 and 4.7e-5",
               f->plan.x.far_field && f->plan.y.far_field && fabs(f->plan.x.fresnel_number - 5.6e-3) < 0.05e-3 &&
                   fabs(f->plan.y.fresnel_number - 4.7e-5) < 0.05e-5,
               what);
    eng_frame_destroy(f);
}

int main(void)
{
    omp_set_num_threads(2);
    gl_make(&GL, 16);
    /* the tests' own integral first: int sinc^2 over the line is 1, and
     * C(1/2) from a 2000-panel midpoint sum of sinc^2 */
    {
        double mid = 0, h = 0.5 / 2000;
        for (int i = 0; i < 2000; i++) mid += sinc((i + 0.5) * h) * sinc((i + 0.5) * h) * h;
        check_near("int_0^1/2 sinc^2: Si form vs midpoint sum", sinc2_cdf(0.5) - 0.5, mid, 1e-8);
        check_near("int sinc^2 to u = 1e4 (tail 1/(2 pi^2 u))", sinc2_cdf(1e4), 1 - 1 / (2 * PI * PI * 1e4), 1e-8);
    }
    parameters();
    lens(0, 512);
    lens(16, 256);
    fabric_orders(0.3);
    fabric_orders(0.5);
    fabric_frame(128);
    eng_scene_overrides o;
    eng_scene_overrides_init(&o);
    box("light 15,30", &o, 1024);
    o.light_deg[0] = 5, o.light_deg[1] = 200, o.have_light = 1;
    box("light 5,200", &o, 1024);
    wavy(0, 128);
    wavy(0.7, 128);
    wavy_picture();
    readme_numbers();
    return check_summary("test_physics");
}
