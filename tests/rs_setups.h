/* rs_setups.h - random set-ups against Rayleigh-Sommerfeld, shared by
 * test_paraxial_bound.c (the derived paraxial bound) and test_auto.c (the
 * planner's choice of model): a seeded generator, one set-up (slits or a
 * rect along x, a rect along y, one of three sources, a line of receivers
 * across X), its gather desc, and its two references: the paraxial field by
 * Fresnel integrals (alf_ref_slits_1d) and Rayleigh-Sommerfeld by the dense
 * quadrature of alf/reference.c. A plane wave is, for the RS reference, a
 * point source RS_PLANE_FAR metres away along the same direction: over a
 * millimetre opening its curvature is ~1e-9 rad, and its spreading over Z
 * = 100 m 2e-7 of the intensity (at 1e5 m that spreading, 2 Z / R, was
 * 7.4e-4 at 37 m: tests then blamed the gather for the reference). */
#ifndef RS_SETUPS_H
#define RS_SETUPS_H
#include "alf.h"
#include <math.h>
#include <stdint.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define MM 1e-3
#define NM 1e-9
#define DEG (M_PI / 180)
#define RS_PLANE_FAR 1e9

/* xorshift32, seeded by the test: the same draws on every machine */
static uint32_t rs_rng;
static inline double rs_urand(void)
{
    rs_rng ^= rs_rng << 13, rs_rng ^= rs_rng >> 17, rs_rng ^= rs_rng << 5;
    return (rs_rng >> 8) * (1.0 / 16777216.0);
}
static inline double rs_lerp(double a, double b) { return a + (b - a) * rs_urand(); }
static inline double rs_logu(double a, double b) { return exp(rs_lerp(log(a), log(b))); }

typedef enum { RS_PLANE = 0, RS_TILTED, RS_POINT } rs_source;

typedef struct rs_setup {
    int nslit;                  /* x: nslit slits (1: a rect) of width w, centres sep apart */
    double w, sep, h;           /* y: a rect of height h */
    double lambda, Z, tol;
    rs_source src;
    double pol, az;             /* RS_TILTED: polar and azimuth (rad) */
    double xs, ys, zs;          /* RS_POINT: at (xs, ys, -zs) */
    double x0, x1, Y;           /* receivers: X in [x0, x1] at Y, distance Z */
} rs_setup;

static inline void rs_dir(const rs_setup *s, double dir[3])
{
    dir[0] = sin(s->pol) * cos(s->az), dir[1] = sin(s->pol) * sin(s->az), dir[2] = cos(s->pol);
}

/* The gather's desc for the set-up: model and method the caller's. */
static inline alf_gather_desc rs_desc(const rs_setup *s, alf_model model, alf_method method, long receivers)
{
    alf_gather_desc d = {0};
    d.occ.u[0] = 1, d.occ.v[1] = 1;
    d.occ.x = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = s->w, .count = s->nslit, .separation = s->sep};
    d.occ.y = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = s->h};
    double dir[3];
    rs_dir(s, dir);
    if (s->src == RS_POINT)
        d.src = (alf_source){.kind = ALF_SOURCE_POINT, .pos = {s->xs, s->ys, -s->zs}};
    else
        d.src = (alf_source){.kind = ALF_SOURCE_PLANE, .dir = {dir[0], dir[1], dir[2]}};
    d.lambda = s->lambda;
    d.tol = s->tol;
    d.model = model;
    d.method = method;
    d.receivers = (alf_box){{s->x0, s->Y, s->Z}, {s->x1, s->Y, s->Z}};
    d.receiver_count = receivers;
    return d;
}

/* The receivers' X, i of n along the line. */
static inline double rs_x(const rs_setup *s, int i, int n) { return s->x0 + (s->x1 - s->x0) * i / (n - 1); }

/* Rayleigh-Sommerfeld |U|^2 at (X, s->Y, s->Z), relative to the incident
 * intensity at the origin (the gather's unit). */
static inline double rs_ref(const rs_setup *s, double X)
{
    alf_rect2 r[8];
    int n = s->nslit < 8 ? s->nslit : 8;
    for (int i = 0; i < n; i++) r[i] = (alf_rect2){(i - 0.5 * (s->nslit - 1)) * s->sep, 0, s->w, s->h};
    double xs = s->xs, ys = s->ys, zs = s->zs;
    if (s->src != RS_POINT) {
        double dir[3];
        rs_dir(s, dir);
        xs = -RS_PLANE_FAR * dir[0], ys = -RS_PLANE_FAR * dir[1], zs = RS_PLANE_FAR * dir[2];
    }
    /* the reference's point source is 1 at its foot; the origin's is (zs/R)^2 of that */
    double norm = (xs * xs + ys * ys + zs * zs) / (zs * zs);
    return alf_ref_rs(r, n, s->lambda, xs, ys, zs, X, s->Y, s->Z, 0) * norm;
}

/* The paraxial field's |U|^2 there, by Fresnel integrals. */
static inline double rs_fresnel(const rs_setup *s, double X)
{
    alf_slit sx[8], sy = {0, s->h};
    int n = s->nslit < 8 ? s->nslit : 8;
    for (int i = 0; i < n; i++) sx[i] = (alf_slit){(i - 0.5 * (s->nslit - 1)) * s->sep, s->w};
    double dir[3];
    rs_dir(s, dir);
    int pt = s->src == RS_POINT;
    double thx = pt ? 0 : dir[0] / dir[2], thy = pt ? 0 : dir[1] / dir[2], zs = pt ? s->zs : 0;
    return alf_ref_slits_1d(sx, n, s->lambda, s->Z, s->xs, zs, thx, X) *
           alf_ref_slits_1d(&sy, 1, s->lambda, s->Z, s->ys, zs, thy, s->Y);
}

/* The centre of the geometric beam on the receivers' plane. */
static inline void rs_beam_centre(const rs_setup *s, double *cx, double *cy)
{
    *cx = *cy = 0;
    if (s->src == RS_TILTED) *cx = s->Z * tan(s->pol) * cos(s->az), *cy = s->Z * tan(s->pol) * sin(s->az);
    if (s->src == RS_POINT) *cx = -s->xs * s->Z / s->zs, *cy = -s->ys * s->Z / s->zs;
}

#endif
