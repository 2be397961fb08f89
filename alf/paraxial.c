/* paraxial.c - a bound on the paraxial model's own error against
 * Rayleigh-Sommerfeld, derived from the two integrands (issue 12): not a
 * fit, and so tight where the old angle model (plan.c's
 * alf_paraxial_error_model, kept for masks this does not cover) was about
 * 36 times pessimistic, and valid under tilted and point sources, where
 * that model never looked at the curvature.
 *
 * Both fields are integrals over the openings with the same stationary
 * point q*, where the ray from the source to the receiver P crosses the
 * occluder (a plane wave's slope is its tangent, so the paraxial ray lands
 * where the exact one does). Paraxially U = N_p Int t e^{i psi}, psi the
 * quadratic phase (|q - P|^2 / 2Z plus the source's), N_p = 1/(i lambda Z);
 * exactly U = (1/(i lambda)) Int t A e^{i Phi}, A = Z/r^2 times the incident
 * amplitude, Phi = k (r + the source's path). Relative to q*,
 *     U_ex = nu e^{ic} N_p Int t e^{i psi} (1 + h),   h(q*) = 0,
 * nu = Z A(q*), h = A/A(q*) e^{i (Phi - Phi* - psi + psi*)} - 1. With J the
 * paraxial integral and H = Int t e^{i psi} h,
 *     |I_ex - I_par| <= |nu^2 - 1| I_par + nu^2 (2 sqrt(I_par) |N_p H| + |N_p H|^2).
 *
 * H by integration by parts, which is where the bound gets its tightness:
 * the stationary point, where most of the light is, contributes nothing
 * since h vanishes there; what is left are the openings' edges, weighted by
 * how far their rays are from paraxial. Along one axis (psi' = k c u, u
 * = q - q*, c = 1/Z + 1/zs), with f = h / psi', for an opening [a, b]:
 *     |Int_a^b h e^{i psi}| <= |f(a)| + |f(b)| + Int_a^b |f'|,
 * f smooth through u = 0 because h vanishes there. In 2D, h = hx + hy + m
 * (hx = h along the x line through q*, m vanishing on both lines): the hx
 * and hy parts are the 1D bound times the other axis's paraxial |U|, and m,
 * with F = m / (psi_x' psi_y'), is bounded by F's corners, its variation
 * along the opening's four edges and its mixed variation inside (the same
 * parts twice). An open axis is integrated exactly by stationary phase for
 * each point of the other (its own O(1/kr) left out), so h becomes that 1D
 * ratio and nu takes the curvature ratio sqrt(psi''/Phi'') of the open axis.
 *
 * The variations are summed over PB_STEPS samples a side, which for the
 * smooth f and F here converges from below; the tests hold the bound over
 * the measured error on random set-ups (tests/test_paraxial_bound.c). The
 * paraxial |U| per axis and the peak come from the gather's own axis sums
 * at PB_PEAK_PROBES receivers a line; the bound's receivers a PB_LAT x
 * PB_LAT lattice over the box at its nearest and farthest Z (f and F grow
 * with |u|, the envelope of |U| falls away from the beam: the lattice
 * follows both). Its cost is a few ms a gather (Young's: ~3 ms of 24). */
#include "gather_impl.h"
#include <complex.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
/* samples per side of an opening for the variations of f (16) and F (8 a
 * side; 2 where the masks have many openings: the corners then carry the
 * bound) */
#define PB_STEPS 16
#define PB_CELL_STEPS 8
#define PB_STEPS_MANY 2
#define PB_MANY_PAIRS 16
/* receivers a side of the lattice, and the fewer for a costly mask */
#define PB_LAT 5
#define PB_LAT_FEW 3
/* The bound's work, in evaluations of h, past which it thins (the lattice
 * to PB_LAT_FEW) and then gives way to the angle model: 1e5 is ~5 ms.
 * A fabric's grating of 64 x 64 openings asked 2e7 on the full lattice,
 * 31 wavelengths a frame. */
#define PB_WORK_MAX 1e5
#define PB_PEAK_PROBES 33
/* the probes' work, in transformer evaluations an axis, past which they
 * thin out (to 3 a line at the least): 2e5 is ~6 ms (at 4e6 they were a
 * third of fuzz_render_cli's time, 1.2 s a gather under ASan) */
#define PB_PEAK_WORK 2e5
/* Newton steps for an open axis's stationary point: quadratic convergence
 * from the paraxial one, whose error is O(angle^3) */
#define PB_NEWTON 6

typedef struct pb {
    double k, lambda, X, Y, Z;
    int point;
    double xs, ys, zs;      /* point source at (xs, ys, -zs) */
    double sl[2], dc[2];    /* plane wave: slopes and direction sines */
    double q0[2];           /* stationary point */
    double d20, r0, s20, rs0;
    double c;               /* paraxial curvature 1/Z (+ 1/zs) */
    int open[2];
    int line;               /* pb_h's mode: -1 both axes closed, else the closed axis */
    double complex base;    /* 1 + h at the reference point, relative to q* */
    double complex ibase;   /* 1 / base */
    double g0;              /* line mode: Phi'' along the open axis at q* */
} pb;

/* |z| without hypot's care for overflow (the values here are O(1)) */
static inline double pb_abs(double complex z) { return sqrt(creal(z) * creal(z) + cimag(z) * cimag(z)); }

/* Exact and paraxial phases at q = (x, y) relative to q*, and A/A(q*).
 * Differences of distances as (d^2 - d0^2)/(r + r0): full relative
 * precision where r (~1 m) itself would leave ~1e-9 rad in k r. */
static void pb_eval(const pb *p, double x, double y, double *phi, double *psi, double *amp)
{
    double dx = x - p->X, dy = y - p->Y, d2 = dx * dx + dy * dy, r = sqrt(d2 + p->Z * p->Z);
    double ux = x - p->q0[0], uy = y - p->q0[1];
    *phi = p->k * (d2 - p->d20) / (r + p->r0);
    *psi = p->k * (d2 - p->d20) / (2.0 * p->Z);
    *amp = (p->r0 * p->r0) / (r * r);
    if (p->point) {
        double sx = x - p->xs, sy = y - p->ys, s2 = sx * sx + sy * sy, rs = sqrt(s2 + p->zs * p->zs);
        *phi += p->k * (s2 - p->s20) / (rs + p->rs0);
        *psi += p->k * (s2 - p->s20) / (2.0 * p->zs);
        *amp *= p->rs0 / rs;
    } else {
        *phi += p->k * (p->dc[0] * ux + p->dc[1] * uy);
        *psi += p->k * (p->sl[0] * ux + p->sl[1] * uy);
    }
}

/* d Phi / d q_j and d2 Phi / d q_j^2 at (x, y) */
static void pb_grad(const pb *p, double x, double y, int j, double *g1, double *g2)
{
    double dx = x - p->X, dy = y - p->Y, r2 = dx * dx + dy * dy + p->Z * p->Z, r = sqrt(r2), dj = j ? dy : dx;
    *g1 = p->k * dj / r;
    *g2 = p->k * (r2 - dj * dj) / (r2 * r);
    if (p->point) {
        double sx = x - p->xs, sy = y - p->ys, s2 = sx * sx + sy * sy + p->zs * p->zs, rs = sqrt(s2), sj = j ? sy : sx;
        *g1 += p->k * sj / rs;
        *g2 += p->k * (s2 - sj * sj) / (s2 * rs);
    } else {
        *g1 += p->k * p->dc[j];
    }
}

/* The open axis j's stationary point for the other coordinate fixed, and
 * Phi'' there. */
static double pb_open_point(const pb *p, double x, double y, int j, double *g2)
{
    double q[2] = {x, y}, g1;
    for (int it = 0; it < PB_NEWTON; it++) {
        pb_grad(p, q[0], q[1], j, &g1, g2);
        if (!(*g2 > 0.0)) break;
        q[j] -= g1 / *g2;
    }
    pb_grad(p, q[0], q[1], j, &g1, g2);
    return q[j];
}

/* h at q* + (ux, uy) with both axes closed (line -1); with axis `line`
 * closed and the other open, the 1D ratio after the open axis's
 * stationary-phase integral at the point (u along `line`, the other u 0):
 * A at the exact stationary point of the open axis, times the curvature
 * ratio sqrt(Phi''(q*) / Phi''(there)), against psi on the line itself
 * (psi is separable: its stationary point on the open axis stays q*'s). */
static double complex pb_hstar(const pb *p, double ux, double uy, int line)
{
    double x = p->q0[0] + ux, y = p->q0[1] + uy, phi, psi, amp;
    pb_eval(p, x, y, &phi, &psi, &amp);
    if (line < 0) return amp * cexp(I * (phi - psi)) - 1.0;
    int j = 1 - line;
    double g2, q[2] = {x, y};
    q[j] = pb_open_point(p, x, y, j, &g2);
    double psi_line = psi;
    pb_eval(p, q[0], q[1], &phi, &psi, &amp);
    return amp * sqrt(p->g0 / g2) * cexp(I * (phi - psi_line)) - 1.0;
}

/* h relative to the reference point (p->base): the integrand's ratio
 * normalised there instead of at q* (u still about q*). */
static double complex pb_h(const pb *p, double ux, double uy, int line)
{
    return (1.0 + pb_hstar(p, ux, uy, line)) * p->ibase - 1.0;
}

/* The 1D bound of one opening [a, b] (u about q*) along axis `ax` (the
 * other through the reference point; line mode as pb_h): the smaller of
 * integration by parts, |f(a)| + |f(b)| + the arc length of f, and the
 * triangle inequality, Int |h| du. The first is the near zone's (many
 * Fresnel zones across the opening, whose ends then carry the error); the
 * second the far zone's, where psi hardly turns over the opening and the
 * two ends' terms cancel, which the first cannot see. */
static double pb_edge(const pb *p, int ax, const double qr[2], double a, double b, int steps)
{
    double kc = p->k * p->c, tiny = 0.25 * (b - a) / steps, du = (b - a) / steps, ibp = 0.0, direct = 0.0, habs = 0.0;
    double complex f[PB_STEPS + 1];
    double us[PB_STEPS + 1];
    for (int i = 0; i <= steps; i++) {
        double u = a + du * i;
        if (fabs(u) < tiny) u = u < 0 ? -tiny : tiny; /* f is smooth through u = 0 */
        double complex h = ax ? pb_h(p, qr[0] - p->q0[0], u, p->line) : pb_h(p, u, qr[1] - p->q0[1], p->line);
        f[i] = h * (1.0 / (kc * u)), us[i] = u;
        double ha = pb_abs(h);
        if (i == 0 || i == steps) ibp += pb_abs(f[i]);
        if (i) ibp += pb_abs(f[i] - f[i - 1]), direct += 0.5 * du * (habs + ha);
        habs = ha;
    }
    double best = fmin(ibp, direct);
    /* An opening clear of q* (psi' never 0 on it) takes a second
     * integration by parts, Int f' e^{i psi} = [g e^{i psi}] - Int g' e^{i psi}
     * with g = f' / (i psi'): out in the tails, where psi' is large, the
     * variation of f gives way to the much smaller ends and variation of g. */
    if (a * b > 0.0) {
        double complex g[PB_STEPS];
        double ibp2 = pb_abs(f[0]) + pb_abs(f[steps]);
        for (int i = 0; i < steps; i++) {
            double um = 0.5 * (us[i] + us[i + 1]);
            g[i] = (f[i + 1] - f[i]) * (1.0 / ((us[i + 1] - us[i]) * kc * um));
            if (i) ibp2 += pb_abs(g[i] - g[i - 1]);
        }
        ibp2 += pb_abs(g[0]) + pb_abs(g[steps - 1]);
        best = fmin(best, ibp2);
    }
    return best;
}

/* The mixed part's bound over one pair of openings [a, b] x [c, d]: the
 * smallest of integration by parts along both axes (F = m / (psi_x'
 * psi_y'): its corners, its variation along the four edges and its mixed
 * variation inside), along one axis with the triangle inequality along the
 * other (either way round), and the triangle inequality along both. */
static double pb_cell(const pb *p, const double qr[2], double a, double b, double c, double d, int steps)
{
    if (steps > PB_CELL_STEPS) steps = PB_CELL_STEPS;
    double kc = p->k * p->c, tx = 0.25 * (b - a) / steps, ty = 0.25 * (d - c) / steps;
    double dx = (b - a) / steps, dy = (d - c) / steps;
    double complex F[PB_CELL_STEPS + 1][PB_CELL_STEPS + 1], Fx[PB_CELL_STEPS + 1][PB_CELL_STEPS + 1],
        Fy[PB_CELL_STEPS + 1][PB_CELL_STEPS + 1], hy[PB_CELL_STEPS + 1];
    double M[PB_CELL_STEPS + 1][PB_CELL_STEPS + 1], uys[PB_CELL_STEPS + 1];
    for (int j = 0; j <= steps; j++) {
        double uy = c + dy * j;
        if (fabs(uy) < ty) uy = uy < 0 ? -ty : ty;
        uys[j] = uy, hy[j] = pb_h(p, qr[0] - p->q0[0], uy, -1);
    }
    for (int i = 0; i <= steps; i++) {
        double ux = a + dx * i;
        if (fabs(ux) < tx) ux = ux < 0 ? -tx : tx;
        double complex hx = pb_h(p, ux, qr[1] - p->q0[1], -1);
        for (int j = 0; j <= steps; j++) {
            double uy = uys[j];
            double complex m = pb_h(p, ux, uy, -1) - hx - hy[j];
            M[i][j] = pb_abs(m);
            Fx[i][j] = m * (1.0 / (kc * ux));
            Fy[i][j] = m * (1.0 / (kc * uy));
            F[i][j] = m * (1.0 / (kc * kc * ux * uy));
        }
    }
    double both = pb_abs(F[0][0]) + pb_abs(F[0][steps]) + pb_abs(F[steps][0]) + pb_abs(F[steps][steps]);
    for (int i = 0; i < steps; i++) {
        both += pb_abs(F[i + 1][0] - F[i][0]) + pb_abs(F[i + 1][steps] - F[i][steps]);
        both += pb_abs(F[0][i + 1] - F[0][i]) + pb_abs(F[steps][i + 1] - F[steps][i]);
        for (int j = 0; j < steps; j++) both += pb_abs(F[i + 1][j + 1] - F[i + 1][j] - F[i][j + 1] + F[i][j]);
    }
    /* the line bounds (by parts along one axis) at each node of the other,
     * then the trapezoid over that other axis */
    double xline[PB_CELL_STEPS + 1], yline[PB_CELL_STEPS + 1], direct = 0.0, alongx = 0.0, alongy = 0.0;
    for (int j = 0; j <= steps; j++) {
        xline[j] = pb_abs(Fx[0][j]) + pb_abs(Fx[steps][j]);
        for (int i = 0; i < steps; i++) xline[j] += pb_abs(Fx[i + 1][j] - Fx[i][j]);
    }
    for (int i = 0; i <= steps; i++) {
        yline[i] = pb_abs(Fy[i][0]) + pb_abs(Fy[i][steps]);
        for (int j = 0; j < steps; j++) yline[i] += pb_abs(Fy[i][j + 1] - Fy[i][j]);
    }
    for (int i = 0; i < steps; i++) {
        alongx += 0.5 * dy * (xline[i] + xline[i + 1]);
        alongy += 0.5 * dx * (yline[i] + yline[i + 1]);
        for (int j = 0; j < steps; j++)
            direct += 0.25 * dx * dy * (M[i][j] + M[i + 1][j] + M[i][j + 1] + M[i + 1][j + 1]);
    }
    return fmin(fmin(both, direct), fmin(alongx, alongy));
}

static void pb_place(pb *p, const alf_gather *g, double X, double Y, double Z)
{
    const axis *ax = &g->ax[0], *ay = &g->ax[1];
    p->X = X, p->Y = Y, p->Z = Z;
    if (p->point) {
        double w = Z / (Z + p->zs);
        p->q0[0] = X + w * (p->xs - X), p->q0[1] = Y + w * (p->ys - Y);
        p->c = 1.0 / Z + 1.0 / p->zs;
    } else {
        p->q0[0] = X - Z * ax->th0, p->q0[1] = Y - Z * ay->th0;
        p->c = 1.0 / Z;
    }
    double dx = p->q0[0] - X, dy = p->q0[1] - Y;
    p->d20 = dx * dx + dy * dy;
    p->r0 = sqrt(p->d20 + Z * Z);
    if (p->point) {
        double sx = p->q0[0] - p->xs, sy = p->q0[1] - p->ys;
        p->s20 = sx * sx + sy * sy;
        p->rs0 = sqrt(p->s20 + p->zs * p->zs);
    }
    if (p->line >= 0) {
        double g1;
        pb_grad(p, p->q0[0], p->q0[1], 1 - p->line, &g1, &p->g0);
    }
}

/* nu (and the open axes' curvature ratios) at the receiver placed. */
static double pb_nu(const pb *p, const alf_gather *g)
{
    double nu = p->Z * p->Z / (p->r0 * p->r0);
    if (p->point) nu *= g->rho0 / p->rs0;
    double kc = p->k * p->c;
    if (p->open[0] && p->open[1]) {
        /* both open: the 2D curvature ratio, Phi's Hessian at q* */
        double dx = p->q0[0] - p->X, dy = p->q0[1] - p->Y, r = p->r0;
        double hxx = p->k * (r * r - dx * dx) / (r * r * r), hyy = p->k * (r * r - dy * dy) / (r * r * r),
               hxy = -p->k * dx * dy / (r * r * r);
        if (p->point) {
            double sx = p->q0[0] - p->xs, sy = p->q0[1] - p->ys, rs = p->rs0, rs3 = rs * rs * rs;
            hxx += p->k * (rs * rs - sx * sx) / rs3, hyy += p->k * (rs * rs - sy * sy) / rs3;
            hxy -= p->k * sx * sy / rs3;
        }
        nu *= kc / sqrt(hxx * hyy - hxy * hxy);
    } else {
        for (int j = 0; j < 2; j++) {
            if (!p->open[j]) continue;
            double g1, g2;
            pb_grad(p, p->q0[0], p->q0[1], j, &g1, &g2);
            nu *= sqrt(kc / g2);
        }
    }
    return nu;
}

typedef struct pb_mask { int n; double c0, s, a; } pb_mask;

/* Whether q*'s coordinate k lies in one of the axis's openings. */
static int pb_inside(const pb_mask *m, double q)
{
    if (m->n <= 0) return 1; /* open: the whole line */
    double i = m->s > 0.0 ? floor((q - m->c0) / m->s + 0.5) : 0.0;
    if (i < 0) i = 0;
    if (i > m->n - 1) i = m->n - 1;
    return fabs(q - (m->c0 + i * m->s)) <= 0.5 * m->a;
}

/* An upper bound of the paraxial |U| along axis k at the placed receiver
 * (normalised, 1 for the unobstructed plane wave): the triangle inequality
 * over the openings, sum a / sqrt(lambda Z), or the geometric wave (1 where
 * q* is in an opening) plus each edge's wave, whose Fresnel tail is at most
 * 1/(pi w) and 1/2 (w the edge's Fresnel parameter, |u| sqrt(2/lambda
 * Z_eff)), whichever is smaller; times sqrt(Z_eff/Z) for a point source. */
static double pb_envelope(const pb *p, const pb_mask *m, int k)
{
    double zeff = 1.0 / p->c, gain = sqrt(zeff / p->Z);
    if (m->n <= 0) return gain;
    double tri = m->n * m->a / sqrt(p->lambda * p->Z), edges = pb_inside(m, p->q0[k]) ? 1.0 : 0.0;
    double fz = sqrt(p->lambda * zeff) / (2.0 * M_PI);
    for (int i = 0; i < m->n; i++) {
        double cen = m->c0 + i * m->s - p->q0[k];
        for (int e = -1; e <= 1; e += 2) {
            double u = fabs(cen + 0.5 * e * m->a);
            edges += u > 2.0 * fz ? fz / u : 0.5;
        }
    }
    return fmin(tri, gain * edges);
}

/* The bound at the placed receiver with the reference point qr: |I_ex -
 * I_par| over pk (the header's inequality). */
static double pb_at(pb *p, const pb_mask m[2], const double qr[2], double nu_star, const double env[2], double pk,
                    int steps, int with_mixed)
{
    p->base = 1.0 + pb_hstar(p, qr[0] - p->q0[0], qr[1] - p->q0[1], p->line);
    p->ibase = 1.0 / p->base;
    double nu = nu_star * pb_abs(p->base), del[2] = {0.0, 0.0}, mixed = 0.0, norm = sqrt(p->lambda * p->Z);
    for (int k = 0; k < 2; k++) {
        if (p->open[k]) continue;
        for (int i = 0; i < m[k].n; i++) {
            double cen = m[k].c0 + i * m[k].s - p->q0[k];
            del[k] += pb_edge(p, k, qr, cen - 0.5 * m[k].a, cen + 0.5 * m[k].a, steps);
        }
        del[k] /= norm;
    }
    if (with_mixed && !p->open[0] && !p->open[1]) {
        for (int i = 0; i < m[0].n; i++)
            for (int j = 0; j < m[1].n; j++) {
                double cx = m[0].c0 + i * m[0].s - p->q0[0], cy = m[1].c0 + j * m[1].s - p->q0[1];
                mixed += pb_cell(p, qr, cx - 0.5 * m[0].a, cx + 0.5 * m[0].a, cy - 0.5 * m[1].a, cy + 0.5 * m[1].a,
                                 steps);
            }
        mixed /= norm * norm;
    }
    double nh = del[0] * env[1] + env[0] * del[1] + mixed, u = env[0] * env[1];
    return (fabs(nu * nu - 1.0) * u * u + nu * nu * (2.0 * u * nh + nh * nh)) / pk;
}

int alf__paraxial_bound(const alf_gather *g, const alf_gather_desc *d, double *bound)
{
    pb p;
    memset(&p, 0, sizeof p);
    pb_mask m[2];
    for (int k = 0; k < 2; k++) {
        const axis *a = &g->ax[k];
        p.open[k] = a->open && a->n == 0 && a->npt == 0;
        m[k].n = p.open[k] ? 0 : alf__transformer_openings(a->t, &m[k].c0, &m[k].s, &m[k].a);
        if (!p.open[k] && (m[k].n <= 0 || a->npt > 0)) return 0;
    }
    double pairs = (double)(m[0].n ? m[0].n : 1) * (m[1].n ? m[1].n : 1);
    int steps = pairs > PB_MANY_PAIRS ? PB_STEPS_MANY : PB_STEPS, cs = steps < PB_CELL_STEPS ? steps : PB_CELL_STEPS;
    /* per receiver and reference point: the openings' edges, and the pairs'
     * cells (three evaluations a node) where both axes are closed */
    /* per receiver: the edges for each of up to 4 reference points, the
     * cells for the one kept */
    double per = 5.0 * (m[0].n + m[1].n) * (steps + 1.0) + (m[0].n && m[1].n ? 3.0 * pairs * (cs + 1.0) * (cs + 1.0) : 0.0);
    int nzl = d->receivers.hi[2] > d->receivers.lo[2] ? 2 : 1, lat = PB_LAT;
    if (nzl * lat * lat * per > PB_WORK_MAX) lat = PB_LAT_FEW;
    if (nzl * lat * lat * per > PB_WORK_MAX) return 0;
    p.line = p.open[0] == p.open[1] ? -1 : p.open[0] ? 1 : 0;
    p.lambda = d->lambda, p.k = 2.0 * M_PI / d->lambda;
    p.point = g->ax[0].psrc;
    if (p.point) {
        p.xs = g->ax[0].xs, p.ys = g->ax[1].xs, p.zs = g->ax[0].zs;
    } else {
        p.sl[0] = g->ax[0].th0, p.sl[1] = g->ax[1].th0;
        p.dc[0] = g->dcos[0], p.dc[1] = g->dcos[1];
    }
    const double *lo = d->receivers.lo, *hi = d->receivers.hi;
    int nz = hi[2] > lo[2] ? 2 : 1;
    /* the paraxial |U|^2 per axis, largest over the box at each Z */
    double imax[2][2];
    for (int iz = 0; iz < nz; iz++) {
        double Z = iz ? hi[2] : lo[2];
        for (int k = 0; k < 2; k++) {
            int np = hi[k] > lo[k] ? PB_PEAK_PROBES : 1;
            double per = (double)axis_entries(&g->ax[k]) + 1.0;
            if (np > 1 && np * per > PB_PEAK_WORK) np = (int)fmax(3.0, PB_PEAK_WORK / per);
            imax[iz][k] = 0.0;
            for (int i = 0; i < np; i++) {
                double X = np > 1 ? lo[k] + (hi[k] - lo[k]) * i / (np - 1) : lo[k];
                imax[iz][k] = fmax(imax[iz][k], alf__axis_direct(&g->ax[k], d->lambda, X, Z));
            }
        }
    }
    double pk = 0.0;
    for (int iz = 0; iz < nz; iz++) pk = fmax(pk, imax[iz][0] * imax[iz][1]);
    if (!(pk > 0.0)) return 0;
    double worst = 0.0;
    for (int iz = 0; iz < nz; iz++)
        for (int ix = 0; ix < lat; ix++)
            for (int iy = 0; iy < lat; iy++) {
                double X = lo[0] + (hi[0] - lo[0]) * ix / (lat - 1), Y = lo[1] + (hi[1] - lo[1]) * iy / (lat - 1);
                pb_place(&p, g, X, Y, iz ? hi[2] : lo[2]);
                double nu_star = pb_nu(&p, g), env[2] = {pb_envelope(&p, &m[0], 0), pb_envelope(&p, &m[1], 1)};
                /* reference points per axis: q* itself where it lies in an
                 * opening (h must vanish there), else also the nearest
                 * opening's centre, where the phase error common to the
                 * mask drops out */
                double cand[2][2];
                int nc[2];
                for (int k = 0; k < 2; k++) {
                    cand[k][0] = p.q0[k], nc[k] = 1;
                    if (pb_inside(&m[k], p.q0[k])) continue;
                    double i = m[k].s > 0.0 ? floor((p.q0[k] - m[k].c0) / m[k].s + 0.5) : 0.0;
                    i = fmin(fmax(i, 0.0), m[k].n - 1.0);
                    cand[k][nc[k]++] = m[k].c0 + i * m[k].s;
                }
                /* the reference point by the edges' terms alone, then the
                 * mixed part for it only: any one point's whole bound is a
                 * bound, and the mixed part is most of the work */
                double best = INFINITY, qbest[2] = {cand[0][0], cand[1][0]};
                for (int a = 0; a < nc[0]; a++)
                    for (int b = 0; b < nc[1]; b++) {
                        double qr[2] = {cand[0][a], cand[1][b]};
                        double e = nc[0] * nc[1] > 1 ? pb_at(&p, m, qr, nu_star, env, pk, steps, 0) : 0.0;
                        if (e < best) best = e, qbest[0] = qr[0], qbest[1] = qr[1];
                    }
                double e = pb_at(&p, m, qbest, nu_star, env, pk, steps, 1);
                worst = isfinite(e) ? fmax(worst, e) : INFINITY; /* fmax would drop a NaN: no bound */
            }
    /* relative to the peak of the exact field, which is at least the
     * paraxial peak less the error: b / (1 - b) (past b = 1 the exact peak
     * could be 0; ALF_NO_BOUND stands for no bound) */
    *bound = worst < 1.0 ? fmin(worst / (1.0 - worst), ALF_NO_BOUND) : ALF_NO_BOUND;
    return 1;
}
