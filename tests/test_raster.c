/* test_raster.c - the engine's geometry and raster half against independent
 * values: exact coverage counts, analytic ray-plane intersections, the
 * head-on screen mapping, cglm's matrices, byte-level file layouts, finite
 * differences, and the same bytes for any thread count or tile size. */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif
#include "check.h"
#include "eng.h"

#include <cglm/cglm.h>
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#define PI 3.14159265358979323846

static char tmpdir[256];

static void die(const char *what, const eng_error *e)
{
    printf("FATAL %s: %s\n", what, e ? e->msg : "");
    exit(2);
}

static void set_threads(int n)
{
#ifdef _OPENMP
    omp_set_num_threads(n);
#else
    (void)n;
#endif
}

static double now(void)
{
#ifdef _OPENMP
    return omp_get_wtime();
#else
    return (double)clock() / CLOCKS_PER_SEC;
#endif
}

/* Deterministic test randomness (xorshift64*). */
static uint64_t rng_state = 0x9e3779b97f4a7c15ull;
static double rnd(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (double)((rng_state * 2685821657736338717ull) >> 11) / 9007199254740992.0;
}

static void v3(double d[3], double x, double y, double z) { d[0] = x; d[1] = y; d[2] = z; }
static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void cross3(const double a[3], const double b[3], double d[3])
{
    double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
    v3(d, x, y, z);
}
static void norm3(double a[3])
{
    double l = sqrt(dot3(a, a));
    a[0] /= l; a[1] /= l; a[2] /= l;
}

static eng_raster *mk_raster(int w, int h, int tile, eng_cull cull)
{
    eng_raster *r;
    eng_error e;
    eng_raster_desc d = { .w = w, .h = h, .tile = tile, .cull = cull };
    if (eng_raster_create(&d, &r, &e))
        die("raster", &e);
    return r;
}

/* A camera whose world z = 0 plane maps 1:1 onto pixels: world (X, Y) is
 * pixel (X + W/2, H/2 - Y). */
static eng_camera pixel_camera(int w, int h)
{
    double eye[3] = { 0, 0, 10 }, at[3] = { 0, 0, 0 }, up[3] = { 0, 1, 0 };
    return eng_camera_ortho(eye, at, up, w, h, 1, 20);
}

/* Triangles given in pixel coordinates, at world height z. */
static eng_mesh *screen_mesh(int w, int h, const double (*p)[2], int np, const int *tri, int nt,
                             double z, int id)
{
    eng_mesh *m;
    eng_error e;
    if (eng_mesh_create(np, nt, &m, &e))
        die("mesh", &e);
    for (int i = 0; i < np; i++) {
        v3(m->pos + 3 * i, p[i][0] - w / 2.0, h / 2.0 - p[i][1], z);
        v3(m->normal + 3 * i, 0, 0, 1);
    }
    for (int i = 0; i < 3 * nt; i++)
        m->idx[i] = (uint32_t)tri[i];
    m->id = id;
    return m;
}

static void coverage_of(eng_raster *r, const eng_camera *cam, eng_mesh *const *m, int n, uint32_t *count)
{
    eng_error e;
    if (eng_raster_begin(r, cam, &e))
        die("begin", &e);
    for (int i = 0; i < n; i++)
        if (eng_raster_draw(r, m[i], &e))
            die("draw", &e);
    if (eng_raster_coverage(r, count, &e))
        die("coverage", &e);
}

/* Signed distance (pixels) from pixel centre to the nearest edge of a convex
 * polygon given in either winding: > 0 inside. */
static double poly_inside(const double (*q)[2], int n, double x, double y)
{
    double area = 0, dmin = INFINITY;
    for (int k = 0; k < n; k++) {
        const double *a = q[k], *b = q[(k + 1) % n];
        area += a[0] * b[1] - b[0] * a[1];
    }
    for (int k = 0; k < n; k++) {
        const double *a = q[k], *b = q[(k + 1) % n];
        double ex = b[0] - a[0], ey = b[1] - a[1], l = sqrt(ex * ex + ey * ey);
        double d = (ex * (y - a[1]) - ey * (x - a[0])) / l;
        if (area < 0) d = -d;
        if (d < dmin) dmin = d;
    }
    return dmin;
}

/* Pixels counted twice or more, pixels inside the outline (by > margin) not
 * counted once, pixels outside it (by > margin) counted at all. */
static void coverage_report(const char *name, const uint32_t *count, int w, int h,
                            const double (*q)[2], int nq, double margin)
{
    long dbl = 0, gaps = 0, stray = 0, inside = 0;
    uint32_t mx = 0;
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            uint32_t c = count[j * w + i];
            double d = poly_inside(q, nq, i + 0.5, j + 0.5);
            if (c > mx) mx = c;
            if (c > 1) dbl++;
            if (d > margin) {
                inside++;
                if (c != 1) gaps++;
            } else if (d < -margin && c != 0) {
                stray++;
            }
        }
    char buf[128];
    snprintf(buf, sizeof buf, "%s: pixels hit twice (max hits %u)", name, mx);
    check_le(buf, (double)dbl, 0);
    snprintf(buf, sizeof buf, "%s: gaps among %ld inside", name, inside);
    check_le(buf, (double)gaps, 0);
    snprintf(buf, sizeof buf, "%s: hits outside", name);
    check_le(buf, (double)stray, 0);
}

/* ---------------------------------------------------------- 1. fill rule */

static void test_fill_rule(void)
{
    enum { W = 96, H = 80 };
    eng_raster *r = mk_raster(W, H, 32, ENG_CULL_NONE);
    eng_camera cam = pixel_camera(W, H);
    uint32_t *count = malloc(sizeof *count * W * H);

    /* Two triangles sharing a diagonal, all vertices off the pixel grid. */
    {
        double p[4][2] = { { 3.3, 2.7 }, { 80.6, 5.1 }, { 77.2, 74.9 }, { 1.9, 68.4 } };
        int t[6] = { 0, 1, 2, 0, 2, 3 };
        eng_mesh *m = screen_mesh(W, H, (const double (*)[2])p, 4, t, 2, 0, 1);
        coverage_of(r, &cam, &m, 1, count);
        coverage_report("1a shared diagonal", count, W, H, (const double (*)[2])p, 4, 0.01);
        eng_mesh_destroy(m);
    }
    /* Fans around a vertex at a pixel centre and around an off-grid vertex;
     * some rim vertices at pixel centres too, so horizontal, vertical and
     * diagonal edges run exactly through pixel centres. */
    for (int variant = 0; variant < 2; variant++) {
        enum { N = 16 };
        double p[N + 1][2], rim[N][2];
        double cx = variant ? 47.3 : 47.5, cy = variant ? 40.7 : 40.5;
        p[0][0] = cx, p[0][1] = cy;
        for (int k = 0; k < N; k++) {
            double a = 2 * PI * k / N, rr = 30;
            p[k + 1][0] = cx + rr * cos(a);
            p[k + 1][1] = cy + rr * sin(a);
            if (k % 4 == 0) {   /* on the axes through the centre, at pixel centres */
                p[k + 1][0] = cx + floor(rr * cos(a) + 0.5);
                p[k + 1][1] = cy + floor(rr * sin(a) + 0.5);
            }
            if (k == 2)         /* exactly diagonal from a pixel centre (radius 29.7: still convex) */
                p[k + 1][0] = cx + 21, p[k + 1][1] = cy + 21;
            rim[k][0] = p[k + 1][0];
            rim[k][1] = p[k + 1][1];
        }
        int t[3 * N];
        for (int k = 0; k < N; k++)
            t[3 * k] = 0, t[3 * k + 1] = 1 + k, t[3 * k + 2] = 1 + (k + 1) % N;
        eng_mesh *m = screen_mesh(W, H, (const double (*)[2])p, N + 1, t, N, 0, 1);
        coverage_of(r, &cam, &m, 1, count);
        coverage_report(variant ? "1c fan, off-grid centre" : "1b fan, centre on pixel centre",
                        count, W, H, (const double (*)[2])rim, N, 0.01);
        if (!variant)
            check_near("1b the shared vertex's pixel is hit once", count[40 * W + 47], 1, 0);
        eng_mesh_destroy(m);
    }
    /* A jittered grid: many shared edges at random slopes, a quarter of the
     * interior vertices moved onto pixel centres. Seen head-on, then in
     * perspective (the union is the projected outline in both). */
    {
        enum { G = 12 };
        double p[(G + 1) * (G + 1)][2];
        int t[6 * G * G];
        double x0 = 6.37, y0 = 5.61, cell = 6.6;
        for (int b = 0; b <= G; b++)
            for (int a = 0; a <= G; a++) {
                double *q = p[b * (G + 1) + a];
                q[0] = x0 + a * cell;
                q[1] = y0 + b * cell;
                if (a > 0 && a < G && b > 0 && b < G) {
                    q[0] += (rnd() - 0.5) * 0.3 * cell;
                    q[1] += (rnd() - 0.5) * 0.3 * cell;
                    if (rnd() < 0.25)
                        q[0] = floor(q[0]) + 0.5, q[1] = floor(q[1]) + 0.5;
                }
            }
        int nt = 0;
        for (int b = 0; b < G; b++)
            for (int a = 0; a < G; a++) {
                int p00 = b * (G + 1) + a, p10 = p00 + 1, p01 = p00 + G + 1, p11 = p01 + 1;
                int flip = (a + b) & 1;     /* both diagonal directions */
                int q[6] = { p00, p10, flip ? p01 : p11, flip ? p10 : p00, p11, p01 };
                memcpy(t + 6 * nt, q, sizeof q);
                nt++;
            }
        long flipped = 0;   /* the test's own premise: a valid, unfolded mesh */
        for (int k = 0; k < 2 * G * G; k++) {
            const double *a = p[t[3 * k]], *b = p[t[3 * k + 1]], *c = p[t[3 * k + 2]];
            if ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]) <= 0) flipped++;
        }
        if (flipped) {      /* set-up, not a check: the grid below needs it */
            printf("1d test grid: %ld folded triangles; the jitter is too large\n", flipped);
            exit(1);
        }
        double outline[4][2] = { { x0, y0 }, { x0 + G * cell, y0 }, { x0 + G * cell, y0 + G * cell },
                                 { x0, y0 + G * cell } };
        eng_mesh *m = screen_mesh(W, H, (const double (*)[2])p, (G + 1) * (G + 1), t, 2 * G * G, 0, 1);
        coverage_of(r, &cam, &m, 1, count);
        coverage_report("1d jittered grid, head-on", count, W, H, (const double (*)[2])outline, 4, 0.01);

        /* Tilt the grid out of the z = 0 plane and look at it in perspective. */
        double eye[3] = { 5, -8, 60 }, at[3] = { 0, 0, 0 }, up[3] = { 0, 1, 0 };
        eng_camera pc = eng_camera_look_at(eye, at, up, 70 * PI / 180, 1, 200);
        for (int i = 0; i < m->nv; i++) {
            double *q = m->pos + 3 * i;
            double y = q[1];
            q[1] = y * cos(0.9);
            q[2] = y * sin(0.9) + 0.3 * q[0];
        }
        double out2[4][2];
        int corner[4] = { 0, G, (G + 1) * (G + 1) - 1, G * (G + 1) };
        for (int k = 0; k < 4; k++) {
            /* Independent projection: camera basis and pinhole by hand. */
            double f[3], s[3], u[3], d[3];
            for (int c = 0; c < 3; c++) f[c] = at[c] - eye[c], d[c] = m->pos[3 * corner[k] + c] - eye[c];
            norm3(f);
            cross3(f, up, s);
            norm3(s);
            cross3(s, f, u);
            double tn = tan(35 * PI / 180), Z = dot3(d, f);
            out2[k][0] = (dot3(d, s) / (Z * tn * W / H) * 0.5 + 0.5) * W;
            out2[k][1] = (0.5 - dot3(d, u) / (Z * tn) * 0.5) * H;
        }
        coverage_of(r, &pc, &m, 1, count);
        coverage_report("1e jittered grid, perspective", count, W, H, (const double (*)[2])out2, 4, 0.01);
        eng_mesh_destroy(m);
    }
    free(count);
    eng_raster_destroy(r);
}

/* -------------------------------------------------------- 2. depth order */

static void render_gb(eng_raster *r, const eng_camera *cam, eng_mesh *const *m, int n, eng_gbuffer *gb)
{
    eng_error e;
    if (eng_raster_begin(r, cam, &e))
        die("begin", &e);
    for (int i = 0; i < n; i++)
        if (eng_raster_draw(r, m[i], &e))
            die("draw", &e);
    if (eng_raster_gbuffer(r, gb, &e))
        die("gbuffer", &e);
}

static void test_depth_order(void)
{
    enum { W = 64, H = 48 };
    eng_raster *r = mk_raster(W, H, 32, ENG_CULL_NONE);
    eng_camera cam = pixel_camera(W, H);
    eng_gbuffer *g1, *g2;
    eng_error e;
    if (eng_gbuffer_create(W, H, &g1, &e) || eng_gbuffer_create(W, H, &g2, &e))
        die("gbuffer", &e);
    double pa[3][2] = { { 4, 4 }, { 50, 10 }, { 20, 44 } }, pb[3][2] = { { 60, 40 }, { 10, 30 }, { 40, 2 } };
    int t[3] = { 0, 1, 2 };
    eng_mesh *far = screen_mesh(W, H, (const double (*)[2])pa, 3, t, 1, 0.0, 1);
    eng_mesh *near = screen_mesh(W, H, (const double (*)[2])pb, 3, t, 1, 1.0, 2);
    eng_mesh *order1[2] = { far, near }, *order2[2] = { near, far };
    render_gb(r, &cam, order1, 2, g1);
    render_gb(r, &cam, order2, 2, g2);
    long differ = 0, overlap = 0, wrong = 0, depth_bad = 0;
    for (int k = 0; k < W * H; k++) {
        int i = k % W, j = k / W;
        double a = poly_inside((const double (*)[2])pa, 3, i + 0.5, j + 0.5);
        double b = poly_inside((const double (*)[2])pb, 3, i + 0.5, j + 0.5);
        if (g1->id[k] != g2->id[k]) differ++;
        if (a > 0.01 && b > 0.01) {
            overlap++;
            if (g1->id[k] != 2) wrong++;
        }
        if (g1->id[k] == 2 && fabs(g1->depth[k] - 9.0) > 1e-6) depth_bad++;
        if (g1->id[k] == 1 && fabs(g1->depth[k] - 10.0) > 1e-6) depth_bad++;
    }
    check_le("2 ids differ between draw orders", (double)differ, 0);
    char buf[96];
    snprintf(buf, sizeof buf, "2 overlap pixels (%ld) not won by the near one", overlap);
    check_le(buf, (double)wrong, 0);
    if (overlap <= 100) {   /* set-up: the triangles were drawn to overlap */
        printf("2 the test's triangles overlap on %ld pixels only\n", overlap);
        exit(1);
    }
    check_le("2 depths off 9 m / 10 m", (double)depth_bad, 0);

    /* Two slanted triangles crossing along X = 0: per-pixel depth decides. */
    eng_mesh_destroy(far);
    eng_mesh_destroy(near);
    double pc[4][2] = { { 2, 2 }, { 62, 2 }, { 62, 46 }, { 2, 46 } };
    int tq[6] = { 0, 1, 2, 0, 2, 3 };
    eng_mesh *up = screen_mesh(W, H, (const double (*)[2])pc, 4, tq, 2, 0, 3);
    eng_mesh *dn = screen_mesh(W, H, (const double (*)[2])pc, 4, tq, 2, 0, 4);
    for (int i = 0; i < 4; i++) {
        up->pos[3 * i + 2] = 0.1 * up->pos[3 * i];
        dn->pos[3 * i + 2] = -0.1 * dn->pos[3 * i];
    }
    eng_mesh *o3[2] = { up, dn }, *o4[2] = { dn, up };
    long bad = 0, tested = 0;
    for (int pass = 0; pass < 2; pass++) {
        render_gb(r, &cam, pass ? o4 : o3, 2, g1);
        for (int j = 3; j < 45; j++)
            for (int i = 3; i < 61; i++) {
                double X = i + 0.5 - W / 2.0;
                if (fabs(X) < 0.01)
                    continue;
                tested++;
                if (g1->id[j * W + i] != (X > 0 ? 3 : 4)) bad++;
            }
    }
    snprintf(buf, sizeof buf, "2 crossing planes: wrong winner of %ld", tested);
    check_le(buf, (double)bad, 0);
    eng_mesh_destroy(up);
    eng_mesh_destroy(dn);
    eng_gbuffer_destroy(g1);
    eng_gbuffer_destroy(g2);
    eng_raster_destroy(r);
}

/* ------------------------------------------- 3. near clipping, in a room */

/* The ray through pixel centre (i, j) of a perspective camera, built from
 * the camera's definition (not from its matrices). */
static void pixel_ray(const eng_camera *c, int w, int h, int i, int j, double dir[3])
{
    double f[3], s[3], u[3];
    for (int k = 0; k < 3; k++) f[k] = c->target[k] - c->eye[k];
    norm3(f);
    cross3(f, c->up, s);
    norm3(s);
    cross3(s, f, u);
    double t = tan(0.5 * c->fovy), aspect = c->aspect > 0 ? c->aspect : (double)w / h;
    double nx = (2.0 * (i + 0.5) / w - 1) * t * aspect, ny = (1 - 2.0 * (j + 0.5) / h) * t;
    for (int k = 0; k < 3; k++) dir[k] = f[k] + nx * s[k] + ny * u[k];
}

static void test_room_clipping(void)
{
    enum { W = 256, H = 192 };
    eng_error e;
    eng_box_desc rd = { .centre = { 0, 0, 0 }, .size = { 0.04, 0.04, 0.04 }, .div = 3, .inward = 1 };
    eng_mesh *room;
    if (eng_mesh_box_create(&rd, &room, &e))
        die("room", &e);
    room->id = 7;
    uint32_t *count = malloc(sizeof *count * W * H);
    /* 4 mm from a wall, wide-angle: walls pass beside and behind the eye, so
     * triangles cross the near plane, yet every visible point lies beyond it. */
    double eye[3] = { 0.016, -0.012, 0.013 }, at[3] = { -0.02, 0.004, -0.01 }, up[3] = { 0, 1, 0 };
    eng_camera cam = eng_camera_look_at(eye, at, up, 110 * PI / 180, 0.002, 1.0);
    const char *names[3] = { "3 room, cull none", "3 room, cull back", "3 room, cull front" };
    for (int cull = 0; cull < 3; cull++) {
        eng_raster *r = mk_raster(W, H, 64, (eng_cull)cull);
        coverage_of(r, &cam, &room, 1, count);
        long not_once = 0, hit = 0;
        for (int k = 0; k < W * H; k++) {
            if (count[k] != (cull == ENG_CULL_FRONT ? 0u : 1u)) not_once++;
            hit += count[k];
        }
        char buf[96];
        eng_raster_stats st = eng_raster_get_stats(r);
        snprintf(buf, sizeof buf, "%s: pixels not covered %s", names[cull],
                 cull == ENG_CULL_FRONT ? "zero times" : "exactly once");
        check_le(buf, (double)not_once, 0);
        if (cull == ENG_CULL_BACK) {
            snprintf(buf, sizeof buf, "3 triangles clipped at the near plane (of %ld, -> %ld set up)",
                     st.tris_in, st.tris_setup);
            check_true(buf, st.tris_clipped >= 4, "at least 4");
        }
        eng_raster_destroy(r);
    }
    /* Clipped triangles keep perspective-correct attributes: each pixel's
     * position lies on a wall and on the pixel's own ray. */
    eng_raster *r = mk_raster(W, H, 64, ENG_CULL_BACK);
    eng_gbuffer *gb;
    char buf[128];
    if (eng_gbuffer_create(W, H, &gb, &e))
        die("gbuffer", &e);
    render_gb(r, &cam, &room, 1, gb);
    double plane = 0, wall = 0, ray = 0, facing = 0, dmin = INFINITY;
    long empty = 0;
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            int k = j * W + i;
            if (gb->id[k] != 7) { empty++; continue; }
            dmin = fmin(dmin, gb->depth[k]);
            const double *p = gb->pos + 3 * k;
            double m = fmax(fabs(p[0]), fmax(fabs(p[1]), fabs(p[2])));
            wall = fmax(wall, fabs(m - 0.02) / 0.02);
            /* On the plane of the wall its normal names (inward: -n points at it). */
            double nw[3] = { gb->normal[3 * k], gb->normal[3 * k + 1], gb->normal[3 * k + 2] };
            plane = fmax(plane, fabs(-dot3(p, nw) - 0.02) / 0.02);
            double d[3], q[3], c[3];
            pixel_ray(&cam, W, H, i, j, d);
            for (int t = 0; t < 3; t++) q[t] = p[t] - eye[t];
            cross3(d, q, c);
            ray = fmax(ray, sqrt(dot3(c, c) / (dot3(d, d) * dot3(q, q))));
            double n[3] = { gb->normal[3 * k], gb->normal[3 * k + 1], gb->normal[3 * k + 2] };
            if (dot3(n, q) >= 0) facing++;
        }
    check_le("3 pixels without the room", (double)empty, 0);
    check_le("3 max |distance to its wall's plane - 20 mm| / 20 mm", plane, 1e-9);
    /* Coverage uses snapped vertices, attributes the exact planes: a centre
     * within 1/512 px of a corner may take the neighbour wall, extrapolated
     * (still on the ray). At grazing angles 1/512 px is micrometres. */
    check_le("3 max overshoot past a wall's edge / 20 mm (snapping)", wall, 1e-3);
    check_le("3 max sin(angle between position and pixel ray)", ray, 1e-9);
    check_le("3 normals not facing the eye (inward room)", facing, 0);
    check_true("3 nearest visible depth >= znear = 2 mm", dmin >= cam.znear * (1 - 1e-6), "");

    /* 1.5 mm from a wall, looking along it: the near plane cuts visible wall
     * away. A pixel is covered iff its ray leaves the room at depth >= znear. */
    double eye2[3] = { 0.0185, -0.012, 0.013 }, at2[3] = { 0.012, -0.008, -0.02 };
    eng_camera cam2 = eng_camera_look_at(eye2, at2, up, 110 * PI / 180, 0.002, 1.0);
    render_gb(r, &cam2, &room, 1, gb);
    long mismatch = 0, holes = 0, near_edge = 0;
    dmin = INFINITY;
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            double d[3], t = INFINITY;
            pixel_ray(&cam2, W, H, i, j, d);    /* d . forward = 1: t is the depth */
            for (int q = 0; q < 3; q++)
                if (d[q] != 0) t = fmin(t, ((d[q] > 0 ? 0.02 : -0.02) - eye2[q]) / d[q]);
            int k = j * W + i, covered = gb->id[k] == 7;
            if (fabs(t - cam2.znear) < 1e-3 * cam2.znear) { near_edge++; continue; }
            if (covered != (t >= cam2.znear)) mismatch++;
            if (!covered) holes++;
            if (covered) dmin = fmin(dmin, gb->depth[k]);
        }
    snprintf(buf, sizeof buf, "3 grazing: coverage vs analytic depth >= znear (%ld cut, %ld on the edge)",
             holes, near_edge);
    check_le(buf, (double)mismatch, 0);
    check_true("3 grazing: nearest visible depth >= znear", dmin >= cam2.znear * (1 - 1e-6), "");
    check_true("3 grazing: the near plane does cut visible wall", holes > 1000, "> 1000 pixels");
    eng_gbuffer_destroy(gb);
    eng_raster_destroy(r);
    eng_mesh_destroy(room);
    free(count);
}

/* ------------------------------- 4. perspective-correct interpolation */

static void test_perspective_correct(void)
{
    enum { W = 320, H = 240 };
    eng_error e;
    /* One big quad (two triangles) tilted 60 degrees from the view axis, with
     * a different normal at each corner so that the normal is a varying attribute. */
    double c[3] = { 0.1, -0.05, -2.0 }, n[3] = { sin(60 * PI / 180), 0.2, cos(60 * PI / 180) };
    norm3(n);
    double a[3] = { 0, 1, 0 }, u[3], v[3];
    cross3(a, n, u);
    norm3(u);
    cross3(n, u, v);
    eng_mesh *m;
    if (eng_mesh_create(4, 2, &m, &e))
        die("mesh", &e);
    double su = 6, sv = 3;
    double cn[4][3] = { { 1, 0, 0.3 }, { 0, 1, 0.5 }, { -0.4, 0.2, 1 }, { 0.3, -0.6, 0.8 } };
    for (int k = 0; k < 4; k++) {
        double fu = (k == 1 || k == 2) ? 0.5 : -0.5, fv = k >= 2 ? 0.5 : -0.5;
        for (int t = 0; t < 3; t++) {
            m->pos[3 * k + t] = c[t] + fu * su * u[t] + fv * sv * v[t];
            m->normal[3 * k + t] = cn[k][t] / sqrt(dot3(cn[k], cn[k]));
        }
    }
    uint32_t idx[6] = { 0, 1, 2, 0, 2, 3 };
    memcpy(m->idx, idx, sizeof idx);
    double eye[3] = { 0, 0, 0 }, at[3] = { 0, 0, -1 }, up[3] = { 0, 1, 0 };
    eng_camera cam = eng_camera_look_at(eye, at, up, 60 * PI / 180, 0.1, 100);
    eng_raster *r = mk_raster(W, H, 64, ENG_CULL_NONE);
    eng_gbuffer *gb;
    if (eng_gbuffer_create(W, H, &gb, &e))
        die("gbuffer", &e);
    render_gb(r, &cam, &m, 1, gb);

    double pos_err = 0, depth_err = 0, nrm_err = 0, affine_err = 0;
    long covered = 0;
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            int k = j * W + i;
            if (gb->id[k] < 0) continue;
            covered++;
            double d[3], P[3];
            pixel_ray(&cam, W, H, i, j, d);
            double t = dot3(c, n) / dot3(d, n);     /* eye at the origin */
            for (int q = 0; q < 3; q++) P[q] = t * d[q];
            double diff[3] = { gb->pos[3 * k] - P[0], gb->pos[3 * k + 1] - P[1], gb->pos[3 * k + 2] - P[2] };
            pos_err = fmax(pos_err, sqrt(dot3(diff, diff) / dot3(P, P)));
            depth_err = fmax(depth_err, fabs(gb->depth[k] - t) / t);    /* |d . fwd| = 1 */
            /* The analytic normal: world-space barycentrics of P in its triangle. */
            double lu = dot3(P, u) - dot3(c, u), lv = dot3(P, v) - dot3(c, v);
            double s = lu / su + 0.5, tt = lv / sv + 0.5;   /* quad coords in [0, 1] */
            const int *tri = (s >= tt) ? (const int[3]){ 0, 1, 2 } : (const int[3]){ 0, 2, 3 };
            double uv[4][2] = { { 0, 0 }, { 1, 0 }, { 1, 1 }, { 0, 1 } };
            double *A = uv[tri[0]], *B = uv[tri[1]], *C = uv[tri[2]];
            double den = (B[0] - A[0]) * (C[1] - A[1]) - (C[0] - A[0]) * (B[1] - A[1]);
            double b1 = ((s - A[0]) * (C[1] - A[1]) - (C[0] - A[0]) * (tt - A[1])) / den;
            double b2 = ((B[0] - A[0]) * (tt - A[1]) - (s - A[0]) * (B[1] - A[1])) / den;
            double b0 = 1 - b1 - b2, nn[3];
            for (int q = 0; q < 3; q++)
                nn[q] = b0 * m->normal[3 * tri[0] + q] + b1 * m->normal[3 * tri[1] + q] +
                        b2 * m->normal[3 * tri[2] + q];
            norm3(nn);
            double dn[3] = { gb->normal[3 * k] - nn[0], gb->normal[3 * k + 1] - nn[1], gb->normal[3 * k + 2] - nn[2] };
            nrm_err = fmax(nrm_err, sqrt(dot3(dn, dn)));
            /* What screen-affine interpolation would have given, for the sensitivity check. */
            double sp[3][2];
            for (int q = 0; q < 3; q++) {
                const double *X = m->pos + 3 * tri[q];
                double Z = -X[2], tn = tan(30 * PI / 180);
                sp[q][0] = (X[0] / (Z * tn * W / H) * 0.5 + 0.5) * W;
                sp[q][1] = (0.5 - X[1] / (Z * tn) * 0.5) * H;
            }
            double px = i + 0.5, py = j + 0.5;
            double D = (sp[1][0] - sp[0][0]) * (sp[2][1] - sp[0][1]) - (sp[2][0] - sp[0][0]) * (sp[1][1] - sp[0][1]);
            double l1 = ((px - sp[0][0]) * (sp[2][1] - sp[0][1]) - (sp[2][0] - sp[0][0]) * (py - sp[0][1])) / D;
            double l2 = ((sp[1][0] - sp[0][0]) * (py - sp[0][1]) - (px - sp[0][0]) * (sp[1][1] - sp[0][1])) / D;
            double Q[3];
            for (int q = 0; q < 3; q++)
                Q[q] = (1 - l1 - l2) * m->pos[3 * tri[0] + q] + l1 * m->pos[3 * tri[1] + q] + l2 * m->pos[3 * tri[2] + q];
            double dq[3] = { Q[0] - P[0], Q[1] - P[1], Q[2] - P[2] };
            affine_err = fmax(affine_err, sqrt(dot3(dq, dq) / dot3(P, P)));
        }
    char buf[96];
    snprintf(buf, sizeof buf, "4 slanted plane: max rel. position error (%ld px)", covered);
    check_le(buf, pos_err, 1e-4);
    check_le("4 slanted plane: max rel. depth error", depth_err, 1e-4);
    check_le("4 slanted plane: max normal error (float storage)", nrm_err, 1e-5);
    snprintf(buf, sizeof buf, "4 affine interpolation would err by %.2e", affine_err);
    check_true(buf, affine_err > 100 * 1e-4, "> 100 x the tolerance: the test can tell");
    eng_gbuffer_destroy(gb);
    eng_raster_destroy(r);
    eng_mesh_destroy(m);
}

/* ------------------------------------------------------ 5. image files */

static long files_in(const char *dir)
{
    DIR *d = opendir(dir);
    long n = 0;
    if (!d) return -1;
    for (struct dirent *de; (de = readdir(d));)
        if (strcmp(de->d_name, ".") && strcmp(de->d_name, ".."))
            n++;
    closedir(d);
    return n;
}

static float le_float(const unsigned char *b)
{
    uint32_t u = (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
    float f;
    memcpy(&f, &u, 4);
    return f;
}

static void test_images(void)
{
    eng_error e;
    char dir[300], path[400];
    snprintf(dir, sizeof dir, "%s/img", tmpdir);
    if (mkdir(dir, 0700)) die("mkdir", NULL);

    /* 5 x 3 RGB, padded rows: top-left red, top-right green, bottom-left blue,
     * everything else a gradient with R != B, so flips and swaps show. */
    enum { W = 5, H = 3, STRIDE = W * 3 + 7 };
    uint8_t px[H * STRIDE];
    memset(px, 0xee, sizeof px);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            uint8_t *p = px + y * STRIDE + 3 * x;
            p[0] = (uint8_t)(20 + 40 * x); p[1] = (uint8_t)(30 + 70 * y); p[2] = (uint8_t)(5 + 10 * x + 3 * y);
        }
    memcpy(px, (uint8_t[3]){ 255, 0, 0 }, 3);
    memcpy(px + 3 * (W - 1), (uint8_t[3]){ 0, 255, 0 }, 3);
    memcpy(px + (H - 1) * STRIDE, (uint8_t[3]){ 0, 0, 255 }, 3);
    eng_image img = { W, H, STRIDE, 3, px };
    snprintf(path, sizeof path, "%s/asym.png", dir);
    if (eng_image_write_png(&img, path, &e)) die("write png", &e);
    eng_image *back;
    if (eng_image_read_png(path, 0, &back, &e)) die("read png", &e);
    long bad = 0;
    for (int y = 0; y < H; y++)
        if (memcmp(back->pixels + y * back->stride, px + y * STRIDE, W * 3)) bad++;
    check_true("5 PNG read back: 5 x 3 x 3", back->w == W && back->h == H && back->channels == 3, "size");
    check_le("5 PNG rows differing after write/read", (double)bad, 0);
    check_true("5 PNG top-left is red, bottom-left blue (no flip, no R/B swap)",
               back->pixels[0] == 255 && back->pixels[2] == 0 &&
               back->pixels[(H - 1) * back->stride + 2] == 255 && back->pixels[(H - 1) * back->stride] == 0,
               "corner pixels");
    check_true("5 hash of decoded pixels ignores row padding",
               eng_image_hash(back) == eng_image_hash(&img), "equal hashes");
    back->pixels[7] ^= 1;
    check_true("5 hash changes with one bit", eng_image_hash(back) != eng_image_hash(&img), "differs");
    eng_image_destroy(back);
    /* Independent value: FNV-1a 64 of w=2, h=1, c=3 (LE u32s) then 01 02 03 04 05 06,
     * computed separately with Python. */
    uint8_t tiny[6] = { 1, 2, 3, 4, 5, 6 };
    eng_image ti = { 2, 1, 6, 3, tiny };
    char hx[64];
    snprintf(hx, sizeof hx, "got %016llx", (unsigned long long)eng_image_hash(&ti));
    check_true("5 FNV-1a 64 golden value of a 2 x 1 image", eng_image_hash(&ti) == 0xbd31623a1c8a6b6aull, hx);

    /* RGBA round trip. */
    uint8_t rgba[2 * 2 * 4] = { 255, 0, 0, 255, 0, 255, 0, 128, 0, 0, 255, 64, 10, 20, 30, 0 };
    eng_image im4 = { 2, 2, 8, 4, rgba };
    snprintf(path, sizeof path, "%s/rgba.png", dir);
    if (eng_image_write_png(&im4, path, &e)) die("write rgba", &e);
    if (eng_image_read_png(path, 4, &back, &e)) die("read rgba", &e);
    check_true("5 RGBA PNG round trip exact", !memcmp(back->pixels, rgba, sizeof rgba), "bytes equal");
    eng_image_destroy(back);

    /* Failures leave nothing behind. */
    snprintf(path, sizeof path, "%s/no/such/dir.png", dir);
    eng_result rr = eng_image_write_png(&img, path, &e);
    check_true("5 PNG into a missing directory fails with ENG_ERR_IO", rr == ENG_ERR_IO, e.msg);
    eng_image badimg = { W, H, 2, 3, px };  /* stride too small */
    snprintf(path, sizeof path, "%s/bad.png", dir);
    rr = eng_image_write_png(&badimg, path, &e);
    check_true("5 bad stride rejected", rr == ENG_ERR_PARAM, e.msg);
    check_near("5 files in the output directory (no temporaries, no partial file)", (double)files_in(dir), 2, 0);

    /* PFM: exact round trip, and the file's first row is the image's bottom row. */
    enum { FW = 3, FH = 2 };
    float rgb[FH * FW * 3];
    for (int k = 0; k < FH * FW * 3; k++)
        rgb[k] = (float)((k + 1) * 0.1 - 0.35) * (k % 4 == 0 ? 1e-38f : 1.0f);
    rgb[4] = INFINITY;
    eng_imagef fim = { FW, FH, FW * 3, 3, rgb };
    snprintf(path, sizeof path, "%s/rgb.pfm", dir);
    if (eng_imagef_write_pfm(&fim, path, &e)) die("write pfm", &e);
    eng_imagef *fb;
    if (eng_imagef_read_pfm(path, &fb, &e)) die("read pfm", &e);
    check_true("5 PFM RGB round trip bit-exact", fb->w == FW && fb->h == FH && fb->channels == 3 &&
               !memcmp(fb->pixels, rgb, sizeof rgb), "memcmp");
    check_true("5 PFM float hash equal after round trip", eng_imagef_hash(fb) == eng_imagef_hash(&fim), "hash");
    eng_imagef_destroy(fb);
    FILE *fp = fopen(path, "rb");
    unsigned char raw[256];
    size_t n = fp ? fread(raw, 1, sizeof raw, fp) : 0;
    if (fp) fclose(fp);
    const char *hdr = "PF\n3 2\n-1\n";
    size_t hl = strlen(hdr);
    int hdr_ok = n == hl + sizeof rgb && !memcmp(raw, hdr, hl);
    check_true("5 PFM header 'PF\\n3 2\\n-1\\n' and size", hdr_ok, "header");
    long rowbad = 0;
    for (int x = 0; x < FW * 3 && hdr_ok; x++) {
        float first = le_float(raw + hl + 4 * x), second = le_float(raw + hl + 4 * (FW * 3 + x));
        if (memcmp(&first, &rgb[(FH - 1) * FW * 3 + x], 4)) rowbad++;     /* bottom row first */
        if (memcmp(&second, &rgb[x], 4)) rowbad++;
    }
    check_le("5 PFM file rows not bottom-to-top", (double)rowbad, 0);

    /* Grey 'Pf', and a big-endian file written by hand. */
    float grey[4] = { 1.5f, -2.25f, 3.0f, 0.125f };
    eng_imagef gim = { 2, 2, 2, 1, grey };
    snprintf(path, sizeof path, "%s/grey.pfm", dir);
    if (eng_imagef_write_pfm(&gim, path, &e)) die("write grey", &e);
    if (eng_imagef_read_pfm(path, &fb, &e)) die("read grey", &e);
    check_true("5 PFM grey round trip", fb->channels == 1 && !memcmp(fb->pixels, grey, sizeof grey), "memcmp");
    eng_imagef_destroy(fb);
    snprintf(path, sizeof path, "%s/be.pfm", dir);
    fp = fopen(path, "wb");
    fputs("Pf\n2 1\n1.0\n", fp);
    unsigned char be[8] = { 0x3f, 0xc0, 0, 0, 0xc0, 0x10, 0, 0 };  /* 1.5, -2.25 */
    fwrite(be, 1, 8, fp);
    fclose(fp);
    if (eng_imagef_read_pfm(path, &fb, &e)) die("read be", &e);
    check_true("5 PFM big-endian read", fb->pixels[0] == 1.5f && fb->pixels[1] == -2.25f, "1.5, -2.25");
    eng_imagef_destroy(fb);
    fp = fopen(path, "wb");
    fputs("PF\n4 4\n-1\n", fp);
    fwrite(be, 1, 8, fp);
    fclose(fp);
    rr = eng_imagef_read_pfm(path, &fb, &e);
    check_true("5 truncated PFM rejected", rr == ENG_ERR_PARSE && fb == NULL, e.msg);
}

/* ------------------------------------------- 6. head-on screen mapping */

static void test_screen_mapping(void)
{
    enum { W = 96, H = 64 };
    eng_error e;
    double c[3] = { 0.1, -0.05, 1.0 }, n[3] = { 0.3, 0.2, 1 }, up0[3] = { 0.1, 1, 0 }, u[3], v[3];
    norm3(n);
    double sx = 0.2, sy = 0.15;
    /* Screen axes: v = up made orthogonal to n, u = v x n (the camera's right). */
    double un = dot3(up0, n);
    for (int k = 0; k < 3; k++) v[k] = up0[k] - un * n[k];
    norm3(v);
    cross3(v, n, u);
    eng_plane_desc pd = { .size_u = sx, .size_v = sy, .div_u = 3, .div_v = 2 };
    memcpy(pd.centre, c, sizeof c);
    memcpy(pd.u, u, sizeof u);
    memcpy(pd.v, v, sizeof v);
    eng_mesh *m;
    if (eng_mesh_plane_create(&pd, &m, &e)) die("plane", &e);
    eng_camera cam = eng_camera_screen(c, n, v, sx, sy);
    eng_raster *r = mk_raster(W, H, 32, ENG_CULL_BACK);
    eng_gbuffer *gb;
    if (eng_gbuffer_create(W, H, &gb, &e)) die("gbuffer", &e);
    render_gb(r, &cam, &m, 1, gb);
    double corner = 0, all = 0;
    long empty = 0;
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            int k = j * W + i;
            if (gb->id[k] < 0) { empty++; continue; }
            double X = -sx / 2 + (i + 0.5) * sx / W, Y = sy / 2 - (j + 0.5) * sy / H, d[3];
            for (int q = 0; q < 3; q++) d[q] = gb->pos[3 * k + q] - (c[q] + X * u[q] + Y * v[q]);
            double err = sqrt(dot3(d, d));
            all = fmax(all, err);
            if ((i == 0 || i == W - 1) && (j == 0 || j == H - 1)) {
                char buf[80];
                snprintf(buf, sizeof buf, "6 pixel (%d, %d): |pos - mapping| m", i, j);
                check_le(buf, err, 1e-12);
                corner = fmax(corner, err);
            }
        }
    check_le("6 screen fills the frame: empty pixels", (double)empty, 0);
    check_le("6 every pixel: max |pos - mapping| m", all, 1e-12);
    double dd = 0;
    for (int k = 0; k < W * H; k++) dd = fmax(dd, fabs(gb->depth[k] - fmax(sx, sy)));
    check_le("6 depth = eye distance d = max(Sx, Sy)", dd, 1e-6);
    eng_gbuffer_destroy(gb);
    eng_raster_destroy(r);
    eng_mesh_destroy(m);
}

/* ------------------------------------------------------ 7. determinism */

typedef struct scene {
    eng_mesh *m[3];
    eng_camera cam;
} scene;

/* The box-in-a-room set-up of the paper's Fig. 12 (room 40 mm, box 20 mm),
 * plus a wavy sheet inside, seen from within the room. */
static scene make_scene(void)
{
    scene s;
    eng_error e;
    eng_box_desc room = { .size = { 0.04, 0.04, 0.04 }, .div = 4, .inward = 1 };
    eng_box_desc box = { .centre = { 0.004, -0.01, -0.006 }, .size = { 0.02, 0.02, 0.02 } };
    eng_wavy_desc wd = { .centre = { -0.005, 0.012, -0.004 }, .size_u = 0.03, .size_v = 0.02, .res = 60,
                         .u = { 1, 0, 0.3 }, .v = { 0, 0.4, 1 } };
    if (eng_mesh_box_create(&room, &s.m[0], &e) || eng_mesh_box_create(&box, &s.m[1], &e) ||
        eng_mesh_wavy_create(&wd, 0.25, &s.m[2], &e))
        die("scene", &e);
    s.m[0]->id = 0, s.m[1]->id = 1, s.m[2]->id = 2;
    s.m[1]->albedo[0] = 0.9f, s.m[1]->albedo[1] = 0.3f, s.m[1]->albedo[2] = 0.2f;
    double eye[3] = { 0.015, 0.01, 0.018 }, at[3] = { -0.002, -0.006, -0.008 }, up[3] = { 0, 1, 0 };
    s.cam = eng_camera_look_at(eye, at, up, 75 * PI / 180, 0.001, 0.2);
    return s;
}

static void free_scene(scene *s)
{
    for (int i = 0; i < 3; i++) eng_mesh_destroy(s->m[i]);
}

static int gb_equal(const eng_gbuffer *a, const eng_gbuffer *b)
{
    size_t n = (size_t)a->w * a->h;
    return !memcmp(a->pos, b->pos, 3 * n * sizeof *a->pos) &&
           !memcmp(a->normal, b->normal, 3 * n * sizeof *a->normal) &&
           !memcmp(a->albedo, b->albedo, 3 * n * sizeof *a->albedo) &&
           !memcmp(a->id, b->id, n * sizeof *a->id) && !memcmp(a->depth, b->depth, n * sizeof *a->depth);
}

static void test_determinism(void)
{
    enum { W = 384, H = 256 };
    eng_error e;
    scene s = make_scene();
    eng_gbuffer *ref, *gb;
    if (eng_gbuffer_create(W, H, &ref, &e) || eng_gbuffer_create(W, H, &gb, &e)) die("gbuffer", &e);
    eng_raster *r64 = mk_raster(W, H, 64, ENG_CULL_BACK), *r32 = mk_raster(W, H, 32, ENG_CULL_BACK);
    set_threads(1);
    render_gb(r64, &s.cam, s.m, 3, ref);
    long ids[3] = { 0, 0, 0 }, empty = 0;
    for (int k = 0; k < W * H; k++) {
        if (ref->id[k] < 0) empty++;
        else ids[ref->id[k]]++;
    }
    char buf[128];
    snprintf(buf, sizeof buf, "7 scene sees room %ld, box %ld, wave %ld px", ids[0], ids[1], ids[2]);
    check_true(buf, ids[0] > 1000 && ids[1] > 1000 && ids[2] > 1000 && empty == 0, "all three, no holes");
    int threads[3] = { 1, 2, 4 };
    for (int t = 0; t < 3; t++)
        for (int tile = 0; tile < 2; tile++) {
            set_threads(threads[t]);
            render_gb(tile ? r32 : r64, &s.cam, s.m, 3, gb);
            snprintf(buf, sizeof buf, "7 G-buffer bytes, %d threads, tile %d, hash %016llx", threads[t],
                     tile ? 32 : 64, (unsigned long long)eng_gbuffer_hash(gb));
            check_true(buf, gb_equal(gb, ref) && eng_gbuffer_hash(gb) == eng_gbuffer_hash(ref),
                       "identical to 1 thread, tile 64");
        }
    /* A picture for the record (not asserted). */
    eng_image *img;
    if (!eng_image_create(W, H, 3, &img, &e)) {
        char path[400];
        snprintf(path, sizeof path, "%s/scene_normals.png", tmpdir);
        if (!eng_gbuffer_to_image(ref, ENG_VIEW_NORMAL, img, &e))
            eng_image_write_png(img, path, &e);
        eng_image_destroy(img);
    }
    set_threads(2);
    eng_gbuffer_destroy(ref);
    eng_gbuffer_destroy(gb);
    eng_raster_destroy(r64);
    eng_raster_destroy(r32);
    free_scene(&s);
}

/* ---------------------------------------------------------- 8. OBJ loader */

static void write_file(const char *path, const char *text)
{
    FILE *fp = fopen(path, "wb");
    if (!fp) die(path, NULL);
    fputs(text, fp);
    fclose(fp);
}

static void test_obj(void)
{
    eng_error e;
    char path[400];
    eng_mesh *m;
    /* A square as one polygon (fanned), no normals: computed. */
    snprintf(path, sizeof path, "%s/square.obj", tmpdir);
    write_file(path, "# square\r\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\ng quad\nf 1 2 3 4\n");
    eng_result r = eng_mesh_load_obj(path, &m, &e);
    check_true("8 square.obj loads", r == ENG_OK, r ? e.msg : "ok");
    if (!r) {
        double nz = 0;
        for (int i = 0; i < m->nv; i++) nz = fmax(nz, fabs(m->normal[3 * i + 2] - 1));
        check_true("8 square: 4 vertices, polygon fanned into 2 triangles", m->nv == 4 && m->nt == 2, "counts");
        check_le("8 square: computed normals are +z", nz, 1e-12);
        eng_mesh_destroy(m);
    }
    /* v//vn and v/vt/vn, negative indices, a normal to normalise. */
    const char *good =
        "v 0 0 0\nv 2 0 0\nv 0 2 0\nv 2 2 0.5\nvt 0 0\nvt 1 0\nvn 0 0 2\nvn 0 0.6 0.8\n"
        "f 1//1 2//1 3//1\nf -3/1/1 -1/2/-1 -2/1/1\n";
    r = eng_mesh_parse_obj(good, strlen(good), "good.obj", &m, &e);
    check_true("8 good.obj (v//vn, v/vt/vn, negative indices) loads", r == ENG_OK, r ? e.msg : "ok");
    if (!r) {
        check_true("8 good: 4 distinct (v, vn) pairs, 2 triangles", m->nv == 4 && m->nt == 2, "counts");
        check_near("8 good: normal 1 normalised", m->normal[2], 1.0, 1e-15);
        check_true("8 good: passes eng_mesh_validate", eng_mesh_validate(m, NULL) == ENG_OK, "valid");
        eng_mesh_destroy(m);
    }
    /* The bad file of the brief: an index past the end on line 3. */
    snprintf(path, sizeof path, "%s/bad.obj", tmpdir);
    write_file(path, "v 0 0 0\nv 1 0 0\nf 1 2 9\nv 0 1 0\n");
    r = eng_mesh_load_obj(path, &m, &e);
    check_true("8 bad.obj rejected with ENG_ERR_PARSE", r == ENG_ERR_PARSE && m == NULL, e.msg);
    check_true("8 bad.obj message names 'bad.obj:3'", strstr(e.msg, "bad.obj:3:") != NULL, e.msg);

    static const struct { const char *text; int line; } cases[] = {
        { "v 1 2\n", 1 }, { "v 0 0 0\nv 1 nan 0\n", 2 }, { "v 0 0 0\nv 1 0 0\nf 1 2\n", 3 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", 4 }, { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n", 4 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2//1 3//1\n", 4 }, { "v 0 0 0\n\n\nfoo 1 2 3\n", 4 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf a b c\n", 4 }, { "v 1e999 0 0\n", 1 }, { "vn 0 0 0\n", 1 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/ 2 3\n", 4 }, { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1/1 2 3\n", 4 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 2 3\n", 4 }, { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999\n", 4 },
        { "# nothing\n", 0 }, { "", 0 },     /* line 0: "no faces" */
    };
    long wrong = 0;
    for (size_t k = 0; k < sizeof cases / sizeof *cases; k++) {
        char want[32];
        snprintf(want, sizeof want, "case.obj:%d:", cases[k].line);
        r = eng_mesh_parse_obj(cases[k].text, strlen(cases[k].text), "case.obj", &m, &e);
        int ok = r == ENG_ERR_PARSE && m == NULL &&
                 strstr(e.msg, cases[k].line ? want : "case.obj: no faces") != NULL;
        if (!ok) {
            wrong++;
            printf("     case %zu: result %d, message: %s\n", k, (int)r, e.msg);
        }
    }
    char buf[96];
    snprintf(buf, sizeof buf, "8 %zu bad inputs not rejected at the right line",
             sizeof cases / sizeof *cases);
    check_le(buf, (double)wrong, 0);
    char nul[] = "v 0 0 0\nv 1\0 0 0\n";
    r = eng_mesh_parse_obj(nul, sizeof nul - 1, "nul.obj", &m, &e);
    check_true("8 NUL byte rejected at line 2", r == ENG_ERR_PARSE && strstr(e.msg, "nul.obj:2:"), e.msg);
    snprintf(path, sizeof path, "%s/missing.obj", tmpdir);
    r = eng_mesh_load_obj(path, &m, &e);
    check_true("8 missing file: ENG_ERR_IO", r == ENG_ERR_IO, e.msg);

    /* Mutations of the good file: whatever comes back must be an error with a
     * message or a valid mesh (memory errors would show under ASan). */
    static const char alphabet[] = " \n/-0123456789.ef#vn\t\r";
    long okc = 0, errc = 0, bad = 0;
    size_t gl = strlen(good);
    char *buf2 = malloc(gl + 64);
    for (int it = 0; it < 3000; it++) {
        memcpy(buf2, good, gl);
        size_t len = gl;
        int muts = 1 + (int)(rnd() * 4);
        for (int q = 0; q < muts; q++) {
            size_t at = (size_t)(rnd() * len);
            double op = rnd();
            char ch = rnd() < 0.1 ? (char)(unsigned char)(rnd() * 256) : alphabet[(int)(rnd() * (sizeof alphabet - 1))];
            if (op < 0.4) buf2[at] = ch;
            else if (op < 0.7 && len < gl + 60) { memmove(buf2 + at + 1, buf2 + at, len - at); buf2[at] = ch; len++; }
            else if (len > 1) { memmove(buf2 + at, buf2 + at + 1, len - at - 1); len--; }
        }
        e.msg[0] = 0;
        r = eng_mesh_parse_obj(buf2, len, "fuzz.obj", &m, &e);
        if (r == ENG_OK) {
            okc++;
            if (eng_mesh_validate(m, NULL) != ENG_OK) bad++;
            eng_mesh_destroy(m);
        } else {
            errc++;
            if (!strstr(e.msg, "fuzz.obj") || m != NULL) bad++;
        }
    }
    free(buf2);
    snprintf(buf, sizeof buf, "8 3000 mutated files (%ld loaded, %ld rejected): bad outcomes", okc, errc);
    check_le(buf, (double)bad, 0);
}

/* ----------------------------------------------------------- 9. shadows */

/* Does the segment a -> b (excluding a neighbourhood of b) pass through the box? */
static int seg_hits_box(const double a[3], const double b[3], const double lo[3], const double hi[3])
{
    double t0 = 0, t1 = 1 - 1e-9;
    for (int k = 0; k < 3; k++) {
        double d = b[k] - a[k];
        if (fabs(d) < 1e-300) {
            if (a[k] < lo[k] || a[k] > hi[k]) return 0;
            continue;
        }
        double u = (lo[k] - a[k]) / d, v = (hi[k] - a[k]) / d;
        if (u > v) { double t = u; u = v; v = t; }
        if (u > t0) t0 = u;
        if (v < t1) t1 = v;
        if (t0 > t1) return 0;
    }
    return 1;
}

static void shadow_case(const char *name, const double eye[3], const double at[3], double fovy, double bias)
{
    eng_error e;
    eng_plane_desc fd = { .u = { 1, 0, 0 }, .v = { 0, 0, -1 }, .size_u = 4, .size_v = 4, .div_u = 4, .div_v = 4 };
    double bc[3] = { 0.05, 0.5, -0.03 }, hs = 0.1;
    eng_box_desc bd = { .centre = { bc[0], bc[1], bc[2] }, .size = { 2 * hs, 2 * hs, 2 * hs } };
    eng_mesh *floor_m, *box;
    if (eng_mesh_plane_create(&fd, &floor_m, &e) || eng_mesh_box_create(&bd, &box, &e)) die("shadow scene", &e);
    eng_shadow_desc sd = { .camera = eng_camera_look_at(eye, at, NULL, fovy, 0.01, 10), .w = 256, .h = 256 };
    eng_shadow *sm;
    if (eng_shadow_create(&sd, &sm, &e)) die("shadow", &e);
    const eng_mesh *ms[2] = { floor_m, box };
    if (eng_shadow_render(sm, ms, 2, &e)) die("shadow render", &e);
    long tested = 0, skipped = 0, outside = 0, wrong = 0, shadowed = 0, frustum_bad = 0;
    double f[3], sv[3], uv[3];    /* the viewpoint's frame, by hand, for an independent frustum test */
    for (int k = 0; k < 3; k++) f[k] = at[k] - eye[k];
    norm3(f);
    double up0[3] = { 0, fabs(f[1]) > 0.99 ? 0 : 1, fabs(f[1]) > 0.99 ? 1 : 0 };
    cross3(f, up0, sv);
    norm3(sv);
    cross3(sv, f, uv);
    for (int it = 0; it < 4000; it++) {
        double P[3] = { -0.9 + 1.8 * rnd(), 0, -0.9 + 1.8 * rnd() };
        /* Skip points within 8 mm (a few texels) of the shadow's edge. */
        double lo[3], hi[3], lo2[3], hi2[3];
        for (int k = 0; k < 3; k++) {
            lo[k] = bc[k] - hs - 0.008, hi[k] = bc[k] + hs + 0.008;
            lo2[k] = bc[k] - hs + 0.008, hi2[k] = bc[k] + hs - 0.008;
        }
        int big = seg_hits_box(eye, P, lo, hi), small = seg_hits_box(eye, P, lo2, hi2);
        if (big != small) { skipped++; continue; }
        eng_shadow_hit h = eng_shadow_query(sm, P, bias);
        double q[3] = { P[0] - eye[0], P[1] - eye[1], P[2] - eye[2] }, tn = tan(0.5 * fovy);
        double fx = fabs(dot3(q, sv) / dot3(q, f)) / tn, fy = fabs(dot3(q, uv) / dot3(q, f)) / tn;
        double edge = fmax(fx, fy);     /* 1 on the frustum's side planes */
        if (fabs(edge - 1) < 0.01) { skipped++; continue; }
        if ((h == ENG_SHADOW_OUTSIDE) != (edge > 1)) frustum_bad++;
        if (h == ENG_SHADOW_OUTSIDE) { outside++; continue; }
        tested++;
        shadowed += small;
        if ((h == ENG_SHADOW_OCCLUDED) != small) wrong++;
    }
    char buf[128];
    snprintf(buf, sizeof buf, "9 %s: wrong of %ld floor points (%ld shadowed, %ld near edges)", name, tested,
             shadowed, skipped);
    check_le(buf, (double)wrong, 0);
    check_true("9   ... both lit and shadowed points tested", shadowed > 50 && tested - shadowed > 500,
               "> 50 and > 500");
    snprintf(buf, sizeof buf, "9   ... OUTSIDE answers against the frustum (%ld outside)", outside);
    check_le(buf, (double)frustum_bad, 0);
    /* The box's own faces: the top is seen, the bottom hidden behind it. */
    long fb = 0;
    for (int it = 0; it < 200; it++) {
        double x = bc[0] + (rnd() - 0.5) * 1.6 * hs, z = bc[2] + (rnd() - 0.5) * 1.6 * hs;
        double top[3] = { x, bc[1] + hs, z }, bot[3] = { x, bc[1] - hs, z };
        if (!eng_shadow_visible(sm, top, bias)) fb++;
        if (eng_shadow_visible(sm, bot, bias)) fb++;
    }
    check_le("9   ... box top faces seen, bottom faces hidden: wrong of 400", (double)fb, 0);
    double behind[3] = { 2 * eye[0] - at[0], 2 * eye[1] - at[1], 2 * eye[2] - at[2] };
    check_true("9   ... a point behind the viewpoint is OUTSIDE",
               eng_shadow_query(sm, behind, bias) == ENG_SHADOW_OUTSIDE, "outside");
    eng_shadow_destroy(sm);
    eng_mesh_destroy(floor_m);
    eng_mesh_destroy(box);
}

static void test_shadow(void)
{
    double e1[3] = { 0, 1, 0 }, a1[3] = { 0, 0, 0 };
    shadow_case("straight down", e1, a1, 90 * PI / 180, 1e-3);
    double e2[3] = { 0.4, 1.0, 0.25 }, a2[3] = { 0.0, 0.0, -0.05 };
    shadow_case("oblique", e2, a2, 110 * PI / 180, 1e-2);
}

/* ------------------------------------------------------ 10. wavy normals */

static void test_wavy(void)
{
    eng_error e;
    eng_wavy_desc wd = { .centre = { 0.01, 0.02, -0.3 }, .u = { 1, 0, 0.2 }, .v = { 0.1, 1, 0 }, .res = 50 };
    eng_mesh *m;
    double t0 = 0.37;
    if (eng_mesh_wavy_create(&wd, t0, &m, &e)) die("wavy", &e);
    /* The frame the header documents: u normalised, v made orthogonal to it. */
    double u[3] = { 1, 0, 0.2 }, v[3] = { 0.1, 1, 0 }, n[3];
    norm3(u);
    double uv = dot3(u, v);
    for (int k = 0; k < 3; k++) v[k] -= uv * u[k];
    norm3(v);
    cross3(u, v, n);
    double *before = malloc(sizeof *before * 3 * m->nv);
    for (int pass = 0; pass < 2; pass++) {
        double t = pass ? 1.3 : t0;
        if (pass) {
            memcpy(before, m->pos, sizeof *before * 3 * m->nv);
            if (eng_mesh_wavy_update(m, &wd, t, &e)) die("wavy update", &e);
        }
        double herr = 0, nerr = 0, xmin = 1, xmax = -1, hmax = 0, slope = 0;
        for (int i = 0; i < m->nv; i++) {
            double d[3];
            for (int k = 0; k < 3; k++) d[k] = m->pos[3 * i + k] - wd.centre[k];
            double x = dot3(d, u), y = dot3(d, v), hz = dot3(d, n), del = 1e-6;
            double h = eng_wavy_height(&wd, x, y, t, NULL);
            herr = fmax(herr, fabs(hz - h));
            hmax = fmax(hmax, fabs(h));
            xmin = fmin(xmin, x), xmax = fmax(xmax, x);
            double gx = (eng_wavy_height(&wd, x + del, y, t, NULL) - eng_wavy_height(&wd, x - del, y, t, NULL)) / (2 * del);
            double gy = (eng_wavy_height(&wd, x, y + del, t, NULL) - eng_wavy_height(&wd, x, y - del, t, NULL)) / (2 * del);
            slope = fmax(slope, sqrt(gx * gx + gy * gy));
            double fdn[3];
            for (int k = 0; k < 3; k++) fdn[k] = -gx * u[k] - gy * v[k] + n[k];
            norm3(fdn);
            double dn[3] = { m->normal[3 * i] - fdn[0], m->normal[3 * i + 1] - fdn[1], m->normal[3 * i + 2] - fdn[2] };
            nerr = fmax(nerr, sqrt(dot3(dn, dn)));
        }
        char buf[128];
        snprintf(buf, sizeof buf, "10 t = %.2f: max |height - h(x, y, t)| m (max |h| %.1f mm)", t, 1e3 * hmax);
        check_le(buf, herr, 1e-12);
        snprintf(buf, sizeof buf, "10 t = %.2f: max |normal - finite-difference normal| (max slope %.2f)", t, slope);
        check_le(buf, nerr, 1e-7);
        if (!pass) {
            check_near("10 surface spans 200 mm: min x", xmin, -0.1, 1e-12);
            check_near("10 surface spans 200 mm: max x", xmax, 0.1, 1e-12);
        } else {
            double moved = 0;
            for (int i = 0; i < 3 * m->nv; i++) moved = fmax(moved, fabs(m->pos[i] - before[i]));
            check_true("10 update moved the surface (> 1 mm somewhere)", moved > 1e-3, "moved");
        }
    }
    free(before);
    eng_mesh_destroy(m);
    /* A second, discrete estimate: area-weighted normals of the triangles at
     * interior vertices approach the analytic ones as the grid refines. */
    double gap[2];
    for (int level = 0; level < 2; level++) {
        eng_wavy_desc w2 = wd;
        w2.res = level ? 200 : 100;
        if (eng_mesh_wavy_create(&w2, t0, &m, &e)) die("wavy", &e);
        double *an = malloc(sizeof *an * 3 * m->nv);
        memcpy(an, m->normal, sizeof *an * 3 * m->nv);
        eng_mesh_compute_normals(m);
        gap[level] = 0;
        for (int i = 0; i < m->nv; i++) {
            double d[3];
            for (int k = 0; k < 3; k++) d[k] = m->pos[3 * i + k] - wd.centre[k];
            if (fabs(dot3(d, u)) > 0.0999 || fabs(dot3(d, v)) > 0.0999) continue;    /* rim: one-sided */
            double dn[3] = { an[3 * i] - m->normal[3 * i], an[3 * i + 1] - m->normal[3 * i + 1], an[3 * i + 2] - m->normal[3 * i + 2] };
            gap[level] = fmax(gap[level], sqrt(dot3(dn, dn)));
        }
        free(an);
        eng_mesh_destroy(m);
    }
    char buf[128];
    snprintf(buf, sizeof buf, "10 triangle-averaged normals converge: gap %.1e at res 100, %.1e at 200", gap[0], gap[1]);
    check_true(buf, gap[1] < 0.01 && gap[0] / gap[1] > 3, "second order: ratio > 3");
    eng_result r = eng_mesh_wavy_update(m = NULL, &wd, 0, &e);
    check_true("10 update of a NULL mesh is ENG_ERR_PARAM", r == ENG_ERR_PARAM, e.msg);
}

/* ------------------------------------------------- camera against cglm */

static void test_camera(void)
{
    double eye[3] = { 1, 2, 3 }, at[3] = { -1, 0.5, 0 }, up[3] = { 0, 1, 0 };
    eng_camera c = eng_camera_look_at(eye, at, up, 0.9, 0.1, 50);
    mat4 v, p, gv, gp;
    eng_camera_matrices(&c, 640, 480, v, p);
    vec3 fe = { 1, 2, 3 }, fa = { -1, 0.5f, 0 }, fu = { 0, 1, 0 };
    glm_lookat(fe, fa, fu, gv);
    glm_perspective(0.9f, 640.0f / 480.0f, 0.1f, 50.0f, gp);
    double dv = 0, dp = 0;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            dv = fmax(dv, fabs(v[i][j] - gv[i][j]));
            dp = fmax(dp, fabs(p[i][j] - gp[i][j]) / fmax(1, fabs(gp[i][j])));
        }
    check_le("cam view matrix vs glm_lookat", dv, 1e-6);
    check_le("cam projection vs glm_perspective", dp, 1e-6);
    eng_camera o = eng_camera_ortho(eye, at, up, 0.3, 0.2, 0.5, 9);
    eng_camera_matrices(&o, 640, 480, v, p);
    glm_ortho(-0.15f, 0.15f, -0.1f, 0.1f, 0.5f, 9.0f, gp);
    dp = 0;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) dp = fmax(dp, fabs(p[i][j] - gp[i][j]) / fmax(1, fabs(gp[i][j])));
    check_le("cam ortho projection vs glm_ortho", dp, 1e-6);
    /* Projecting a point on a pixel's ray lands on that pixel's centre. */
    double worst = 0;
    for (int k = 0; k < 50; k++) {
        int i = (int)(rnd() * 640), j = (int)(rnd() * 480);
        double d[3], P[3], px[2], depth;
        pixel_ray(&c, 640, 480, i, j, d);
        for (int q = 0; q < 3; q++) P[q] = eye[q] + 3 * d[q];
        if (!eng_camera_project(&c, 640, 480, P, px, &depth)) worst = INFINITY;
        worst = fmax(worst, fmax(fabs(px[0] - (i + 0.5)), fabs(px[1] - (j + 0.5))));
    }
    check_le("cam project(pixel ray) - pixel centre, px", worst, 1e-9);
    eng_error e;
    eng_camera bad = c;
    bad.znear = 0;
    check_true("cam perspective znear 0 rejected", eng_camera_check(&bad, &e) == ENG_ERR_PARAM, e.msg);
    bad = c;
    memcpy(bad.up, (double[3]){ -2, -1.5, -3 }, sizeof bad.up);
    check_true("cam up parallel to the view rejected", eng_camera_check(&bad, &e) == ENG_ERR_PARAM, e.msg);
}

/* ------------------------------------------------------------- timing */

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Not asserted: the number the brief asks for, printed for the record. */
static void time_room(void)
{
    enum { W = 512, H = 512, RUNS = 9 };
    eng_error e;
    scene s = make_scene();
    eng_gbuffer *gb;
    if (eng_gbuffer_create(W, H, &gb, &e)) die("gbuffer", &e);
    int tiles[2] = { 32, 64 };
    for (int ti = 0; ti < 2; ti++) {
        eng_raster *r = mk_raster(W, H, tiles[ti], ENG_CULL_BACK);
        for (int th = 1; th <= 2; th++) {
            set_threads(th);
            for (int with_wave = 0; with_wave < 2; with_wave++) {
                double t[RUNS];
                for (int k = 0; k < RUNS; k++) {
                    double t0 = now();
                    render_gb(r, &s.cam, s.m, with_wave ? 3 : 2, gb);
                    t[k] = now() - t0;
                }
                qsort(t, RUNS, sizeof *t, cmp_d);
                eng_raster_stats st = eng_raster_get_stats(r);
                printf("TIME 512x512 G-buffer, %s, tile %d, %d thread%s: median %.2f ms (min %.2f) [%ld tris set up]\n",
                       with_wave ? "room + box + wavy 60x60" : "room + box", tiles[ti], th, th > 1 ? "s" : "",
                       1e3 * t[RUNS / 2], 1e3 * t[0], st.tris_setup);
            }
        }
        eng_raster_destroy(r);
    }
    set_threads(2);
    eng_gbuffer_destroy(gb);
    free_scene(&s);
}

/* ---------------------------------------------------------------- main */

static void remove_tree(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return;
    char path[600];
    for (struct dirent *de; (de = readdir(d));) {
        if (!strcmp(de->d_name, ".") || !strcmp(de->d_name, "..")) continue;
        snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
        if (unlink(path)) remove_tree(path);
    }
    closedir(d);
    rmdir(dir);
}

int main(int argc, char **argv)
{
    int keep = argc > 1 && !strcmp(argv[1], "--keep");
    snprintf(tmpdir, sizeof tmpdir, "/tmp/test_raster.XXXXXX");
    if (!mkdtemp(tmpdir)) die("mkdtemp", NULL);
    double t0 = now();
    test_fill_rule();
    test_depth_order();
    test_room_clipping();
    test_perspective_correct();
    test_images();
    test_screen_mapping();
    test_determinism();
    test_obj();
    test_shadow();
    test_wavy();
    test_camera();
    if (!getenv("TEST_RASTER_NO_TIMING"))
        time_room();
    printf("total %.2f s%s%s\n", now() - t0, keep ? ", files kept in " : "", keep ? tmpdir : "");
    if (!keep) remove_tree(tmpdir);
    return check_summary("test_raster");
}
