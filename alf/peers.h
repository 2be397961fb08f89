/* peers.h - the methods the ALF gather is benchmarked against: the
 * optical-path-difference (OPD) phasor sum and the band-limited angular
 * spectrum method (ASM). Independent of the gather code; shares only the
 * result codes and small types of alf.h.
 *
 * Manual
 * ------
 * What. OPD (alf_peer_*): the paraxial Huygens-Fresnel sum of
 * ../shared/design/physics.md section 6, per axis,
 *
 *     U(X) = 1/sqrt(i lambda Z) Sum_j t_j exp(i pi (x_j - xs)^2/(lambda zs))
 *                                     exp(i pi (X - x_j)^2/(lambda Z)) dx_j
 *
 * (plane wave: the source phase is replaced by the tilt exp(i 2 pi theta0 x_j/lambda)),
 * over an occluder's sample set (alf_peer_samples). Irradiance is relative to
 * the illumination at the occluder, as for the gather: with no occluder it is 1
 * for a plane wave and zs/(zs + Z) per axis for a point source. Three
 * evaluators, chosen by alf_peer_opd_desc.method (the alf_method of alf.h;
 * ALF_METHOD_AUTO, 0, is TABLE, as for the gather):
 *   ALF_METHOD_BRUTE      |Sum_i Sum_j ...|^2 over all Mx*My sample pairs, one
 *                         complex exponential per pair: the cost the paper's
 *                         comparison implies;
 *   ALF_METHOD_SEPARABLE  |Ux(X)|^2 |Uy(Y)|^2, O(Mx + My);
 *   ALF_METHOD_TABLE      |Ux|^2 and |Uy|^2 tabulated at creation over the
 *                         receivers' box in (X/Z, 1/Z) and read back with
 *                         Catmull-Rom interpolation, O(1) a receiver: the same
 *                         speed-up the gather's table gets, so comparisons are fair.
 * ASM (alf_asm_*): Matsushima & Shimobaba, Opt. Express 17(22) 19662 (2009).
 * A mask t(x, y) on an nx x ny grid, lit by a unit plane wave at normal
 * incidence, zero-padded 2x, propagated to a parallel plane at distance Z with
 * the exact transfer function exp(i 2 pi Z sqrt(1/lambda^2 - fx^2 - fy^2))
 * band-limited to |fx| <= 1/(lambda sqrt((2 du Z)^2 + 1)), du = 1/(2 nx dx)
 * (same in y); evanescent waves dropped. Output on the input grid. A separable
 * variant runs one 1D ASM per axis (exact in the paraxial limit; see
 * alf_asm_propagate_separable).
 *
 * Units. SI metres and radians throughout; irradiance is dimensionless.
 * Phases. Fields are given without the carrier exp(i 2 pi Z/lambda). The OPD
 * sums drop the receiver's constant phase pi X^2/(lambda Z) inside the loop
 * (it cancels in |U|^2 and costs digits: 6e4 rad at the edge of the Young's
 * screen) and alf_peer_opd_field puts it back once.
 * Accuracy. Midpoint samples err as 1/M^2 (Euler-Maclaurin, edge terms):
 * 0.5 mm square, 700 nm, 10 mm: 3.7e-4 of peak at M = 500 per axis, 9e-5 at
 * 1000; Young's (physics.md section 8): 5.6e-4 at 50 samples across the
 * pair, 1.3e-4 at 100. The ASM's error is set by its grid: 0.5 mm square at
 * 10 mm on 512^2 cells of 2.5 um: 7.6e-3 of peak; the same grid fails
 * beyond ~0.2 m (the pattern outgrows the window; 3.4 of peak at 3 m).
 *
 * Ownership. *_create returns an object the caller owns and frees with the
 * matching *_destroy (NULL accepted). Arrays and descs passed in are borrowed
 * for the call only; objects copy what they keep. Pointers returned by
 * accessors stay owned by the object and valid until it is changed or destroyed.
 *
 * Threading. alf_peer_samples and alf_peer_opd are immutable after creation:
 * evaluate from any number of threads. Creating a TABLE opd runs an OpenMP
 * loop over table nodes. An alf_asm is not thread-safe while it propagates
 * (it owns its buffers; the spectrum product is an OpenMP loop over rows,
 * the FFTs run in the calling thread); after that, alf_asm_sample is read-only.
 * alf_asm_create and alf_asm_destroy call FFTW's planner, which is not
 * thread-safe: do not call them concurrently with other FFTW planning.
 * Results do not depend on the number of threads: every sum runs in a fixed
 * order inside one thread.
 *
 * Errors. Functions that can fail return alf_result and, when err is not NULL,
 * fill err->msg with a sentence naming the bad parameter and its value, e.g.
 * "opd: light.lambda = -1 m must be > 0". No global error state; nothing is
 * half-built on failure (*out is set to NULL).
 */
#ifndef ALF_PEERS_H
#define ALF_PEERS_H

#include "alf.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------- OPD sample sets */

/* One occluder sample: position x (m), complex transmittance (re, im) and
 * the length it stands for, w = dx_j (m, > 0). */
typedef struct alf_peer_sample { double x, re, im, w; } alf_peer_sample;

typedef struct alf_peer_samples alf_peer_samples;

/* Open slits: midpoint samples of width/m each. Either `per_slit` samples in
 * every slit, or (per_slit == 0) `samples` in all, split in proportion to the
 * widths (at least one a slit). Overlapping slits add their fields, as in
 * alf_ref_slits_1d. */
typedef struct alf_peer_slits_desc {
    const alf_slit *slits;  /* borrowed */
    int count;
    int samples;            /* total, when per_slit == 0 */
    int per_slit;
} alf_peer_slits_desc;

alf_result alf_peer_samples_create_slits(const alf_peer_slits_desc *desc,
                                         alf_peer_samples **out, alf_error *err);

/* A sampled transmittance: t[i] (re, im interleaved) is the value on the cell
 * [x0 + i dx, x0 + (i + 1) dx), the convention of alf_sampled_desc. Each cell
 * becomes `oversample` midpoint samples (0: 1); cells with t == 0 are skipped
 * (they add exact zeros). */
alf_result alf_peer_samples_create_sampled(const double *t, int n, double x0, double dx,
                                           int oversample, alf_peer_samples **out,
                                           alf_error *err);

/* Any samples, copied (ideal pinholes: one sample each, w = its strength). */
alf_result alf_peer_samples_create(const alf_peer_sample *s, int n,
                                   alf_peer_samples **out, alf_error *err);
void alf_peer_samples_destroy(alf_peer_samples *s);
int alf_peer_samples_count(const alf_peer_samples *s);
/* The samples, in summation order; owned by s. */
const alf_peer_sample *alf_peer_samples_data(const alf_peer_samples *s);

/* ------------------------------------------------------------ OPD method */

typedef struct alf_peer_light {
    alf_source_kind kind;   /* ALF_SOURCE_PLANE (0) or ALF_SOURCE_POINT */
    double lambda;          /* m, > 0 */
    double theta0, phi0;    /* PLANE: paraxial tilt along x and y (rad) */
    double xs, ys, zs;      /* POINT: source at (xs, ys, -zs), zs > 0 (m) */
} alf_peer_light;

/* Zero means default where one is given. */
typedef struct alf_peer_opd_desc {
    const alf_peer_samples *x, *y;  /* borrowed, copied; NULL: no occluder along that axis */
    alf_peer_light light;
    alf_method method;      /* BRUTE, SEPARABLE or TABLE; 0 (AUTO): TABLE, which needs `receivers` */
    alf_box receivers;      /* TABLE: the box (occluder frame, Z > 0) to tabulate over */
    double tol;             /* TABLE: max interpolation error / peak of I = Ix Iy; 0: 1e-4 */
    int max_nodes;          /* TABLE: cap on nodes per axis table; 0: 1 << 22 */
} alf_peer_opd_desc;

/* What a table chose, and why. The table lives on theta = X/Z and u = 1/Z,
 * in which |U|^2 is band-limited: its frequencies are at most (max x_j -
 * min x_j)/lambda cycles per radian and (max x_j^2 - min x_j^2)/(2 lambda)
 * per unit of 1/Z. The steps start at 1/8 of the finest periods; then the
 * Catmull-Rom error is measured against the direct sum in every cell, at
 * t = 1/2 -+ 1/(2 sqrt 3) where its leading h^3 term peaks (it vanishes at
 * the midpoint), and the steps are shrunk by the cube root of the excess
 * until each axis is within tol/2 of its peak, so that I = Ix Iy is within
 * tol. The build costs 2 (one plane) or 3 direct sums per node and pass,
 * two passes typically. A box with lo[2] == hi[2] makes a one-plane table (n_u == 1)
 * that serves receivers within 1e-12 (relative) of that Z. */
typedef struct alf_peer_table_info {
    int n_theta, n_u;           /* nodes inside the range (n_u == 1: one plane) */
    double theta_lo, theta_step;
    double u_lo, u_step;        /* 1/m */
    double peak;                /* largest tabulated |U|^2 along this axis */
    double err_est;             /* measured interpolation error / peak (sum over theta and u) */
    char reason[256];
} alf_peer_table_info;

typedef struct alf_peer_opd alf_peer_opd;

alf_result alf_peer_opd_create(const alf_peer_opd_desc *desc, alf_peer_opd **out,
                               alf_error *err);
void alf_peer_opd_destroy(alf_peer_opd *o);

/* I(X, Y, Z) by the method chosen at creation; 0 for Z <= 0 or NaN input.
 * TABLE outside its box falls back to the direct sum (exact, O(M)). */
double alf_peer_opd_irradiance(const alf_peer_opd *o, double X, double Y, double Z);
/* The same, checked: rejects NaN or infinite X, Y, Z and Z <= 0. */
alf_result alf_peer_opd_eval(const alf_peer_opd *o, double X, double Y, double Z,
                             double *out, alf_error *err);
/* One axis' factor |U|^2 by the direct O(M) sum (axis 0: x, 1: y), whatever
 * the method; the analytic 1 or zs/(zs + Z) for an open axis. */
double alf_peer_opd_axis(const alf_peer_opd *o, int axis, double X, double Z);
/* One axis' factor from the table (the direct sum outside it or for non-TABLE). */
double alf_peer_opd_axis_table(const alf_peer_opd *o, int axis, double X, double Z);
/* The paraxial field U along one axis (re, im), the formula above with all its
 * phases; dest = {0, 0} for Z <= 0. An open axis gives the unobstructed field. */
void alf_peer_opd_field(const alf_peer_opd *o, int axis, double X, double Z, double dest[2]);
/* ALF_METHOD_TABLE (or AUTO) only (else ALF_ERR_UNSUPPORTED); axis 0 or 1. An open axis
 * reports n_theta = 0. */
alf_result alf_peer_opd_get_table_info(const alf_peer_opd *o, int axis, alf_peer_table_info *info);

/* ----------------------------------------------------------------- ASM */

typedef enum alf_asm_transfer {
    ALF_ASM_EXACT = 0,  /* exp(i 2 pi Z (sqrt(1/lambda^2 - f^2) - 1/lambda)) */
    ALF_ASM_FRESNEL     /* its paraxial form exp(-i pi lambda Z f^2): compares with
                         * the Fresnel-integral reference to sampling error only;
                         * band limit |f| <= 1/(2 du lambda Z) */
} alf_asm_transfer;

typedef struct alf_asm_desc {
    int nx, ny;             /* grid, >= 2 each; FFTs are 2 nx by 2 ny */
    double dx, dy;          /* m, > 0 */
    double x0, y0;          /* m, position of sample (0, 0); sample (i, j) at (x0 + i dx, y0 + j dy) */
    double lambda;          /* m, > 0 */
    alf_asm_transfer transfer;
    int separable;          /* 1: only alf_asm_propagate_separable (no 2D buffers or plan) */
    int no_band_limit;      /* 1: plain ASM, to show the aliasing the band limit removes */
} alf_asm_desc;

/* What the last propagation used. */
typedef struct alf_asm_info {
    int px, py;             /* padded FFT sizes */
    double z;               /* m, 0 before the first propagation */
    double fx_limit, fy_limit;  /* 1/m, band limits applied (the grid's Nyquist if none) */
    double kept;            /* fraction of the padded spectrum's bins kept (2D; 1D: x * y) */
    int aliased;            /* bit 1: too far (band limit keeps < 1 %, the field wraps);
                               bit 2: too near (the field's chirp passes the grid's Nyquist) */
} alf_asm_info;

typedef struct alf_asm alf_asm;

alf_result alf_asm_create(const alf_asm_desc *desc, alf_asm **out, alf_error *err);
void alf_asm_destroy(alf_asm *a);

/* t: nx * ny complex values (re, im interleaved), row-major with x fastest
 * (t[2 (j nx + i)] at (x0 + i dx, y0 + j dy)); borrowed. Z > 0.
 * Not for an object created with separable = 1 (ALF_ERR_UNSUPPORTED). */
alf_result alf_asm_propagate(alf_asm *a, const double *t, double z, alf_error *err);
/* A separable mask t(x, y) = tx(x) ty(y): tx nx complex, ty ny complex.
 * U = Ux(x) Uy(y), each by a 1D ASM with the 1D transfer function; for the
 * exact transfer function this differs from the 2D ASM by the phase
 * 2 pi Z lambda^3 fx^2 fy^2 / 4 + O(lambda^5), for the Fresnel one not at all. */
alf_result alf_asm_propagate_separable(alf_asm *a, const double *tx, const double *ty,
                                       double z, alf_error *err);
/* Field (nx * ny complex, layout of t) and irradiance |U|^2 (nx * ny) of the
 * last propagation; zeros before the first. Owned by a. */
const double *alf_asm_field(const alf_asm *a);
const double *alf_asm_irradiance(const alf_asm *a);
/* Irradiance at (X, Y), bilinear between grid samples; NaN outside the grid
 * (the method knows nothing there). */
double alf_asm_sample(const alf_asm *a, double X, double Y);
void alf_asm_get_info(const alf_asm *a, alf_asm_info *info);

#ifdef __cplusplus
}
#endif
#endif
