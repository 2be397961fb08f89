/* plan.c - the sampling planner (physics.md section 5): samples per axis
 * from the receivers' box - Gauss-Legendre panels between the kinks of T
 * to an a-priori bound where the pattern is known (quadrature.c), else the
 * midpoint rule checked at probe receivers - each axis's share of tol, and
 * the X x 1/Z tables of ALF_METHOD_TABLE. */
#include "gather_impl.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The criterion's margin over Nyquist, for tolerances down to MARGIN_TOL: the
 * midpoint rule's error falls as 1/M^2, and 2 holds about 1e-5 of peak in
 * the near zone; tighter tolerances scale it by sqrt(MARGIN_TOL / tol). */
#define NYQUIST_MARGIN 2.0
#define MARGIN_TOL 1e-4
/* The a-posteriori check: PROBE_X receivers across X on PROBE_Z planes (the
 * nearest, middle and farthest Z): enough to catch a fringe's worst phase
 * on a few lobes without costing more than the gather it checks. */
#define PROBE_X 17
#define PROBE_Z 3
#define PROBE_RECEIVERS (PROBE_X * PROBE_Z)
/* Each probe receiver sums M and PROBE_REFINE M samples: M + 3M = 4M
 * evaluations. The rule errs as 1/M^2, so e(M) = (9/8) |I_M - I_3M|. */
#define PROBE_REFINE 3
#define PROBE_EVALS_PER_SAMPLE 4.0
/* Probing is skipped where it would cost more than this many transformer
 * evaluations (about a second): there the criterion's count is trusted. */
#define PROBE_BUDGET 4e8
/* At most this many refinement rounds, by at most PROBE_MAX_STEP a round,
 * aiming PROBE_OVERSHOOT above the count the 1/M^2 law asks for so that the
 * next round passes. The estimate may rise before it falls (a kink beating
 * against the cells: a 27-slit grating read 1.3e-3 at M = 144 and 2.9e-3 at
 * 240), so a round that does not fall does not stop the refinement: only
 * the goal, the rounds or the probes' budget do (the plan then says the
 * probes' estimate, over the goal). */
#define PROBE_ROUNDS 8
#define PROBE_MAX_STEP 4.0
#define PROBE_OVERSHOOT 1.05
/* The rule's share of an axis's tol: the rest is for its table's
 * interpolation, or the far field's approximation and interpolation
 * (FAR_TOL_SHARE each). */
#define RULE_TOL_SHARE 0.5
/* The Gauss rule's bound is sought relative to the peak over the probes,
 * which it first has to find: a first rule to GAUSS_FIRST of the
 * integral's scale (2 S a W: the tents' largest weight times their width
 * over the support), then to the goal of what that showed, and again
 * until the bound holds; a bound past GAUSS_FLOOR of the scale is below
 * the sums' rounding and is not sought. */
#define GAUSS_FIRST 1e-3
#define GAUSS_FLOOR 1e-13
#define GAUSS_PASSES 8
/* Samples per axis past this fail with ALF_ERR_ALLOC: 50M samples are
 * 800 MB of positions and weights, and a gather per receiver of 1e8
 * evaluations is no longer a renderer's. */
#define MAX_SAMPLES_PER_AXIS 50000000
/* A table step along X where the pattern has no span (one point term):
 * an eighth of the box, or this (m) for a box of zero width. */
#define TABLE_FLAT_STEPS 8.0
#define TABLE_MIN_STEP 1e-6
/* Receivers within this relative spread of Z are on one plane (positions
 * rounded through float): the table then has one row in 1/Z. */
#define ONE_PLANE_REL 1e-9
/* alf_paraxial_limit bisects angles in [0, PARAXIAL_MAX_ANGLE] rad (beyond a
 * radian the error model is meaningless) PARAXIAL_BISECTIONS times, far past
 * double precision. */
#define PARAXIAL_MAX_ANGLE 1.0
#define PARAXIAL_BISECTIONS 100

/* The far zone's floor of samples per interval: there the oscillation is
 * slow and the rule's endpoint and kink terms are left, (h^2/24) [T'] ~
 * 1/(3 M^2) of peak per interval (measured 1.7e-3 at M = 25), so M >= 1/sqrt(tol). */
static int kink_floor(double tol)
{
    /* In double first: a subnormal tolerance gave 1e161, and converting it
     * to int was undefined (fuzz_gather, UBSan). Past the per-axis limit
     * the plan fails with a message anyway. */
    double m = ceil(1.0 / sqrt(tol));
    if (!(m <= MAX_SAMPLES_PER_AXIS)) m = MAX_SAMPLES_PER_AXIS + 1.0;
    return m < MIN_SAMPLES_PER_INTERVAL ? MIN_SAMPLES_PER_INTERVAL : (int)m;
}


/* An axis's share of tol. I = Ix Iy: with errors ex, ey relative to each
 * axis's peak, I errs by ex + ey + ex ey of the product of the peaks; an
 * open axis is exact (ey = 0) and leaves its share to the other. */
static double axis_tol(const alf_gather_desc *d, int k, double tol)
{
    const alf_transformer *other = k ? d->tx : d->ty;
    alf_tx_kind ko = other ? alf_transformer_kind(other) : (k ? d->occ.x.kind : d->occ.y.kind);
    return ko == ALF_TX_OPEN ? tol : 0.5 * tol;
}

double alf__table_tol(const alf_axis_plan *p) { return (1.0 - RULE_TOL_SHARE) * p->tol; }

int alf_plan_samples(const alf_transformer *t, double lambda, double fmax, double margin)
{
    (void)lambda;
    const alf_interval *iv;
    int niv = alf_transformer_support(t, &iv), total = 0;   /* 0 for NULL */
    for (int k = 0; k < niv; k++) {
        int m = (int)ceil(margin * 2.0 * (iv[k].hi - iv[k].lo) * fmax);
        total += m > MIN_SAMPLES_PER_INTERVAL ? m : MIN_SAMPLES_PER_INTERVAL;
    }
    return total;
}

/* Paraxial error model, fitted to nothing: against Rayleigh-Sommerfeld the
 * paraxial amplitude 1/Z stands for Z/r^2, so irradiance is off by
 * 1 - cos^4 ~ 2 angle^2 of itself; and the dropped phase k Z rho^4 / 8
 * differs between two points of the occluder by up to pi D angle^3 / lambda,
 * shifting fringes, of which about half shows in irradiance. Both scale with
 * the pattern's local irradiance, which outside the geometric beam falls
 * under the envelope (lambda / (pi a angle))^2 of its narrowest opening a. */
double alf_paraxial_error_model(double span, double feature, double lambda, double angle, double outside)
{
    double a = fabs(angle), o = fabs(outside);
    double env = 1.0;
    if (feature > 0.0 && o > 0.0) {
        double q = lambda / (M_PI * feature * o);
        env = q * q < 1.0 ? q * q : 1.0;
    }
    return (2.0 * a * a + 0.5 * M_PI * span / lambda * a * a * a) * env;
}

double alf_paraxial_limit(double span, double feature, double lambda, double tol)
{
    double lo = 0.0, hi = PARAXIAL_MAX_ANGLE;
    if (alf_paraxial_error_model(span, feature, lambda, hi, hi) <= tol) return hi;
    for (int it = 0; it < PARAXIAL_BISECTIONS; it++) {
        double mid = 0.5 * (lo + hi);
        if (alf_paraxial_error_model(span, feature, lambda, mid, mid) <= tol) lo = mid; else hi = mid;
    }
    return lo;
}

/* Largest |theta2 - theta1| over the receivers and the occluder: the
 * argument is linear in x, X and 1/Z, so its extremes are at the corners. */
static double theta_extreme(const axis *a, double xlo, double xhi, double Xlo, double Xhi, double Zlo, double Zhi)
{
    double m = 0.0, xv[2] = {xlo, xhi}, Xv[2] = {Xlo, Xhi}, Zv[2] = {Zlo, Zhi};
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++)
            for (int k = 0; k < 2; k++) {
                double th = fabs((Xv[j] - xv[i]) / Zv[k] - theta1(a, xv[i]));
                if (th > m) m = th;
            }
    return m;
}

/* Midpoint samples, m[i] in interval i, stored level by level: fine sample
 * j of an interval joins level l when it is the midpoint of a cell
 * 3^(L-1-l) samples wide, j mod s = (s - 1)/2; midpoints of thirds nest, so
 * each level's union is a midpoint grid. */
static int fill_samples(axis *a, const alf_gather *g, const alf_interval *iv, int niv, const int *m, int total)
{
    free(a->x);
    free(a->w);
    a->x = malloc(sizeof *a->x * (size_t)(total > 0 ? total : 1));
    a->w = malloc(sizeof *a->w * (size_t)(total > 0 ? total : 1));
    if (!a->x || !a->w) return 1;
    int c = 0, L = g->levels;
    a->levels = L;
    for (int l = 0; l < L; l++) {
        long sl = 1;
        for (int q = 0; q < L - 1 - l; q++) sl *= 3;
        a->lscale[l] = (double)sl;
        a->lstart[l] = c;
        for (int i = 0; i < niv; i++) {
            double h = (iv[i].hi - iv[i].lo) / m[i];
            for (int j = 0; j < m[i]; j++) {
                int lev = 0;
                for (long s2 = (long)(g->lmul); s2 >= 1; s2 /= 3, lev++)
                    if (j % s2 == (s2 - 1) / 2) break;
                if (lev != l) continue;
                a->x[c] = iv[i].lo + (j + 0.5) * h;
                a->w[c] = h;
                c++;
            }
        }
    }
    a->lstart[L] = c;
    a->n = total;
    return 0;
}

/* Midpoint sum of the distributed part with m[i] cells per interval,
 * reporting its evaluations to run as it goes; NAN once cancelled. */
static double midpoint_sum(const axis *a, const alf_interval *iv, int niv, const int *m, int mult, double X, double Z,
                           plan_run *run, int k)
{
    double s = 0.0, uz = 1.0 / Z;
    for (int i = 0; i < niv; i++) {
        int n = m[i] * mult;
        double h = (iv[i].hi - iv[i].lo) / n;
        for (int j0 = 0; j0 < n; j0 += ALF__POLL_EVALS) {
            int j1 = n - j0 > ALF__POLL_EVALS ? j0 + ALF__POLL_EVALS : n;
            for (int j = j0; j < j1; j++) {
                double x = iv[i].lo + (j + 0.5) * h;
                s += alf_transformer_eval(a->t, x, (X - x) * uz - theta1(a, x)) * h;
            }
            if (alf__prog_add(&run->pr, (j1 - j0) * run->eval_s[k] / run->cores1)) return NAN;
        }
    }
    return s * uz;
}

/* Estimated error of the rule with m samples, relative to the axis's peak
 * over the probes: PROBE_X receivers across X at the nearest, middle and
 * farthest Z (point terms are exact and cancel). NAN once cancelled. */
static double probe_error(const axis *a, const alf_interval *iv, int niv, const int *m, double Xlo, double Xhi,
                          double Zlo, double Zhi, plan_run *run, int k)
{
    double worst = 0.0, peak = 0.0;
    double zs[PROBE_Z] = {Zlo, 0.5 * (Zlo + Zhi), Zhi};
    for (int kz = 0; kz < (Zhi > Zlo ? PROBE_Z : 1); kz++)
        for (int kx = 0; kx < PROBE_X; kx++) {
            double X = Xlo + (Xhi - Xlo) * kx / (double)(PROBE_X - 1);
            double coarse = midpoint_sum(a, iv, niv, m, 1, X, zs[kz], run, k);
            double fine = midpoint_sum(a, iv, niv, m, PROBE_REFINE, X, zs[kz], run, k);
            if (run->pr.cancelled) return NAN;
            worst = fmax(worst, fabs(coarse - fine) * 9.0 / 8.0);
            peak = fmax(peak, fabs(fine));
        }
    return peak > 0.0 ? worst / peak : 0.0;
}

/* The largest |Ix| (distributed part, without 1/lambda) over the probe
 * receivers by the axis's own samples: the peak the rule's bound is
 * relative to. */
static double probe_peak(const axis *a, double Xlo, double Xhi, double Zlo, double Zhi, plan_run *run, int k)
{
    double peak = 0.0, zs[PROBE_Z] = {Zlo, 0.5 * (Zlo + Zhi), Zhi};
    int nz = Zhi > Zlo ? PROBE_Z : 1;
    /* announced before it runs, reported as it goes and stopped when the
     * hook says so: with millions of samples it takes minutes (fuzz_effect:
     * a sinusoidal grating seen 45 degrees off, 5 min with no report) */
    run->probe_left[k] = (double)nz * PROBE_X * a->n;
    alf__plan_expect(run);
    for (int kz = 0; kz < nz; kz++) {
        double uz = 1.0 / zs[kz];
        for (int kx = 0; kx < PROBE_X; kx++) {
            double X = Xlo + (Xhi - Xlo) * kx / (double)(PROBE_X - 1), s = 0.0;
            for (int i0 = 0; i0 < a->n; i0 += ALF__POLL_EVALS) {
                int i1 = a->n - i0 > ALF__POLL_EVALS ? i0 + ALF__POLL_EVALS : a->n;
                for (int i = i0; i < i1; i++)
                    s += alf_transformer_eval(a->t, a->x[i], (X - a->x[i]) * uz - theta1(a, a->x[i])) * a->w[i];
                run->probe_left[k] -= i1 - i0;
                if (alf__prog_add(&run->pr, (i1 - i0) * run->eval_s[k] / run->cores1)) return NAN;
            }
            peak = fmax(peak, fabs(s * uz));
        }
    }
    run->probe_left[k] = 0.0;
    return peak;
}

/* The Gauss rule (quadrature.c) where the axis's shape is known: 1 when it
 * planned the axis, 0 where it does not apply (the midpoint rule then),
 * else an error. Its bound holds at every receiver of the box: Ix errs by
 * at most bound / (lambda Z) <= bound / (lambda Zlo), which it makes <=
 * goal times the peak over the probes less that error (a lower bound of
 * the box's peak). */
static int plan_gauss(const alf_gather *g, axis *a, alf_axis_plan *p, const alf_gather_desc *d, int k,
                      const alf_interval *iv, int niv, double th, double slope, double goal, plan_run *run,
                      alf_error *err)
{
    const alf_tx_desc *td = k ? &d->occ.y : &d->occ.x;
    alf__tents t;
    int r = alf__tents_of(a, td, &t);
    if (r <= 0) return r < 0 ? -(int)alf__fail(err, ALF_ERR_ALLOC, "gather: out of memory") : 0;
    /* the kinks (at most MAX_PIECES doubles, 1.6 MB) are counted as made;
     * the pieces before */
    double kb = alf__alloc((double)t.nkinks * sizeof *t.kinks), pb = alf__alloc((double)(niv + t.nkinks) * sizeof *iv);
    if (alf__mem_take(&run->mem, kb, "Gauss rule's kinks")) {
        alf__tents_free(&t);
        return -(int)ALF_ERR_ALLOC;
    }
    alf_interval *pv;
    int np = alf__mem_take(&run->mem, pb, "Gauss rule's pieces") ? -2 : alf__pieces_of(iv, niv, &t, &pv);
    if (np < 0) {
        alf__tents_free(&t);
        return -(int)(np == -2 ? ALF_ERR_ALLOC : alf__fail(err, ALF_ERR_ALLOC, "gather: out of memory"));
    }
    double Xlo = d->receivers.lo[k], Xhi = d->receivers.hi[k], Zlo = d->receivers.lo[2], Zhi = d->receivers.hi[2];
    alf__gauss_in in = {.t = a->t, .theta_max = th, .slope = slope, .lambda = g->lambda, .s0 = t.s0,
                        .width = t.width, .dtheta = slope + (td->kind == ALF_TX_LENS ? 1.0 / fabs(td->focal) : 0.0)};
    double W = 0.0;
    for (int i = 0; i < np; i++) W += pv[i].hi - pv[i].lo;
    double scale = 2.0 * t.s0 * t.width * W, B = GAUSS_FIRST * scale, lower = 0.0;
    alf__tents_free(&t);
    alf__mem_give(&run->mem, kb);
    alf__gauss_rule rule = {0}, next;
    int res = 1;
    for (int pass = 0; pass < GAUSS_PASSES; pass++) {
        if (alf__gauss_choose(&in, pv, np, B, &next)) break;   /* the last rule that met a bound stays */
        rule = next;
        if (rule.nodes > MAX_SAMPLES_PER_AXIS) {
            res = -(int)alf__fail(err, ALF_ERR_ALLOC,
                                  "gather: %ld samples per axis requested (Gauss-Legendre, fmax %.3g /m); limit is %d",
                                  rule.nodes, p->fmax, MAX_SAMPLES_PER_AXIS);
            break;
        }
        /* the fill frees the last pass's samples before it allocates */
        alf__mem_give(&run->mem, a->x ? alf__sample_bytes(a->n) : 0.0);
        run->mem.pending[k] = 0.0;
        if (alf__mem_take(&run->mem, alf__sample_bytes((double)alf__gauss_count(pv, np, rule.order, rule.panel)),
                          k ? "y samples" : "x samples")) {
            res = -(int)ALF_ERR_ALLOC;
            break;
        }
        if (alf__gauss_fill(a, pv, np, &rule)) {
            res = -(int)alf__fail(err, ALF_ERR_ALLOC, "gather: out of memory for %ld samples", rule.nodes);
            break;
        }
        double pk = probe_peak(a, Xlo, Xhi, Zlo, Zhi, run, k);
        if (isnan(pk) && run->pr.cancelled) {
            res = -(int)alf__fail(err, ALF_ERR_CANCELLED, "gather: cancelled by the progress hook while probing "
                                  "the Gauss rule's peak");
            break;
        }
        lower = pk - rule.bound / Zlo;
        double need = goal * lower * Zlo;
        if (lower > 0.0 && rule.bound <= need) break;
        double nb = lower > 0.0 ? need : 1e-3 * rule.bound;
        if (!(B > GAUSS_FLOOR * scale)) break;
        B = fmax(nb, GAUSS_FLOOR * scale);
    }
    free(pv);
    alf__mem_give(&run->mem, pb);
    if (res < 0) return res;
    if (!rule.order) return 0;   /* no rule met even the first bound: the midpoint rule */
    p->gauss_order = rule.order;
    p->pieces = np;
    p->probe_error = lower > 0.0 ? rule.bound / Zlo / lower : INFINITY;
    p->samples = a->n;
    return 1;
}

alf_result alf__plan_axis_size(alf_gather *g, axis *a, alf_axis_plan *p, const alf_gather_desc *d, int k, double tol,
                               axis_size *sz, alf__mem *mem, alf_error *err)
{
    double Xlo = d->receivers.lo[k], Xhi = d->receivers.hi[k];
    double Zlo = d->receivers.lo[2], Zhi = d->receivers.hi[2];
    memset(sz, 0, sizeof *sz);
    const alf_interval *iv;
    int niv = alf_transformer_support(a->t, &iv);
    a->npt = alf_transformer_points(a->t, &a->pt);
    a->open = alf_transformer_kind(a->t) == ALF_TX_OPEN;
    memset(p, 0, sizeof *p);
    p->tol = axis_tol(d, k, tol);
    p->intervals = niv;
    p->points = a->npt;
    a->levels = g->levels;
    for (int l = 0; l <= g->levels; l++) a->lstart[l] = 0;
    for (int l = 0; l < g->levels; l++) a->lscale[l] = 1.0;
    sz->iv = iv;
    sz->niv = niv;
    if (niv == 0) return ALF_OK;

    /* The box's corners bound the angles; a caller that knows its receivers
     * (a beam along a tilted source) may know a tighter bound. */
    double th = theta_extreme(a, iv[0].lo, iv[niv - 1].hi, Xlo, Xhi, Zlo, Zhi);
    if (d->theta_max[k] > 0.0 && d->theta_max[k] < th) th = d->theta_max[k];
    sz->theta = th;
    double slope = 1.0 / Zlo + (a->psrc ? 1.0 / a->zs : 0.0);
    p->fmax = alf_transformer_local_freq(a->t, th, slope);
    double goal = RULE_TOL_SHARE * p->tol;
    double margin = NYQUIST_MARGIN * (goal < MARGIN_TOL / 2 ? sqrt(MARGIN_TOL / 2 / goal) : 1.0);
    int floor_m = kink_floor(2 * goal);
    double width = 0.0;
    for (int i = 0; i < niv; i++) width += iv[i].hi - iv[i].lo;
    double mb = alf__alloc(sizeof(int) * (double)niv);
    if (alf__mem_take(mem, mb, k ? "y intervals' counts" : "x intervals' counts")) return ALF_ERR_ALLOC;
    int *m = malloc(sizeof *m * (size_t)(niv > 0 ? niv : 1));
    if (!m) return alf__fail(err, ALF_ERR_ALLOC, "gather: out of memory");
    sz->m_bytes = mb;
    int total = 0, nyq = 0, under = 0;
    for (int i = 0; i < niv; i++) {
        double w = iv[i].hi - iv[i].lo;
        /* Counts in double first: 2 w fmax passes INT_MAX for a wide pattern
         * close to the occluder, and converting it to int was undefined
         * (found by fuzzing, issue 13). Nyquist saturates at 1e9; a planned
         * count past the limit fails here as it would below. */
        double qd = ceil(2.0 * w * p->fmax);
        int q = qd >= 1.0 ? (qd < 5e8 ? (int)qd : 500000000) : 1;
        nyq = (double)nyq + q < 1e9 ? nyq + q : 1000000000;
        if (d->samples > 0) {
            m[i] = (int)lround(d->samples * w / width);
            if (m[i] < 1) m[i] = 1;
        } else {
            /* the floor counts towards the limit too: floors of a tiny
             * tolerance summed past INT_MAX */
            double md = fmax(ceil(margin * 2.0 * w * p->fmax), (double)floor_m);
            if (!((double)total + md <= (double)MAX_SAMPLES_PER_AXIS)) {
                free(m);
                sz->m_bytes = 0.0;
                alf__mem_give(mem, mb);
                return alf__fail(err, ALF_ERR_ALLOC, "gather: %.3g samples per axis requested (fmax %.3g /m); limit is %d",
                                 (double)total + md, p->fmax, MAX_SAMPLES_PER_AXIS);
            }
            m[i] = (int)md;
        }
        if (m[i] % g->lmul) m[i] += g->lmul - m[i] % g->lmul;
        if (m[i] < q) under = 1;
        total += m[i];
    }
    sz->m = m;
    sz->total = total, sz->nyq = nyq, sz->under = under;
    mem->pending[k] = alf__sample_bytes(total); /* the criterion's count: the rule's may differ */
    /* Probing costs PROBE_RECEIVERS receivers at M and 3M: skip it where that
     * is more than the criterion's own count can be trusted to need (and fail
     * fast on counts past the limit). */
    sz->probe = d->samples == 0 && total <= MAX_SAMPLES_PER_AXIS &&
                (double)total * PROBE_EVALS_PER_SAMPLE * PROBE_RECEIVERS <= PROBE_BUDGET;
    sz->probe_z = Zhi > Zlo ? PROBE_Z : 1;
    return ALF_OK;
}

/* Evaluations of one probe round at `total` samples. */
static double probe_evals(const axis_size *sz, int total)
{
    return (double)sz->probe_z * PROBE_X * PROBE_EVALS_PER_SAMPLE * total;
}

void alf__plan_expect(plan_run *r)
{
    if (!alf__prog_active(&r->pr)) return;
    double rest = 0.0;
    for (int k = 0; k < 2; k++)
        rest += r->eval_s[k] *
                (r->probe_left[k] / r->cores1 + (r->far_left[k] + r->table_nodes[k] * r->per_node[k]) / r->cores);
    alf__prog_expect(&r->pr, rest);
}

void alf__plan_begin(plan_run *r, const alf_gather *g, const alf_gather_desc *d, double tol, const axis_size sz[2])
{
    if (!alf__prog_active(&r->pr)) return;
    r->cores1 = alf__cores(1);
    r->cores = alf__cores(alf__team_size());
    for (int k = 0; k < 2; k++) {
        const axis *a = &g->ax[k];
        r->eval_s[k] = alf__eval_seconds(a->t, sz[k].theta);
        r->probe_left[k] = sz[k].probe ? probe_evals(&sz[k], sz[k].total) : 0.0;
        r->per_node[k] = (double)sz[k].total + a->npt;
        r->table_nodes[k] = r->far_left[k] = 0.0;
        /* The table, if it will be built (the far field may take its place
         * for less): its size does not depend on the samples. */
        if (g->method == ALF_METHOD_TABLE && (sz[k].total > 0 || a->npt > 0)) {
            table_dims td;
            alf__table_size(g, a, d, k, tol, &td);
            double nodes = (double)td.tn * (double)td.tnz;
            if (nodes <= (double)TABLE_MAX_NODES && (d->receiver_count <= 0 || nodes <= (double)d->receiver_count))
                r->table_nodes[k] = nodes;
        }
    }
    alf__plan_expect(r);
}

alf_result alf__plan_axis_sample(alf_gather *g, axis *a, alf_axis_plan *p, const alf_gather_desc *d, int k,
                                 double tol, axis_size *sz, plan_run *run, alf_error *err)
{
    double Xlo = d->receivers.lo[k], Xhi = d->receivers.hi[k];
    double Zlo = d->receivers.lo[2], Zhi = d->receivers.hi[2];
    const alf_interval *iv = sz->iv;
    int niv = sz->niv, *m = sz->m, total = sz->total;
    (void)tol; /* the axis's own share, p->tol (alf__plan_axis_size set it), is what it holds */
    sz->m = NULL;
    if (niv == 0) return ALF_OK;
    /* m is freed on every way out below: its bytes are given back now */
    alf__mem_give(&run->mem, sz->m_bytes);
    sz->m_bytes = 0.0;
    /* The criterion is a bound from the integrand's frequency; the rule's
     * actual error depends on more (kinks, endpoints, the zone). So check it:
     * at probe receivers compare M samples with 3M (error ~ 1/M^2, so
     * e(M) ~ 9/8 |I_M - I_3M|) and refine until each axis holds tol / 2. */
    p->nyquist = sz->nyq;
    g->plan.undersampled |= sz->under;
    double goal = RULE_TOL_SHARE * p->tol;
    /* The Gauss rule where the axis's shape is known (issue 12 item 4): an
     * a-priori bound at every receiver, no probes */
    if (d->samples == 0 && g->levels == 1) {
        double slope = 1.0 / Zlo + (a->psrc ? 1.0 / a->zs : 0.0);
        int r = plan_gauss(g, a, p, d, k, iv, niv, sz->theta, slope, goal, run, err);
        if (r) {
            free(m);
            run->probe_left[k] = 0.0;
            run->per_node[k] = (double)a->n + a->npt;
            return r < 0 ? (alf_result)(-r) : ALF_OK;
        }
    }
    /* The midpoint rule (forced counts, progressive levels, transformers the
     * planner does not know), checked at the probes until the axis holds its
     * goal. The estimate may rise before it falls (a kink beating against
     * the cells), so only the goal, the rounds or the probes' budget stop it. */
    if (sz->probe) {
        for (int it = 0;; it++) {
            run->probe_left[k] = probe_evals(sz, total);
            alf__plan_expect(run);
            double e = probe_error(a, iv, niv, m, Xlo, Xhi, Zlo, Zhi, run, k);
            if (run->pr.cancelled) {
                free(m);
                return alf__fail(err, ALF_ERR_CANCELLED, "gather: cancelled by the progress hook while probing the %s "
                                 "axis's %d samples", k ? "y" : "x", total);
            }
            p->probe_error = e;
            if (!(e > goal) || it + 1 >= PROBE_ROUNDS ||
                (double)total * PROBE_EVALS_PER_SAMPLE * PROBE_RECEIVERS > PROBE_BUDGET)
                break;
            double f = fmin(PROBE_MAX_STEP, PROBE_OVERSHOOT * sqrt(e / goal));
            total = 0;
            for (int i = 0; i < niv; i++) {
                m[i] = (int)ceil(m[i] * f);
                if (m[i] % g->lmul) m[i] += g->lmul - m[i] % g->lmul;
                total += m[i];
            }
            run->per_node[k] = (double)total + a->npt;
            if (total > MAX_SAMPLES_PER_AXIS) break;
        }
        run->probe_left[k] = 0.0;
        alf__plan_expect(run);
    }
    if (total > MAX_SAMPLES_PER_AXIS) {
        free(m);
        return alf__fail(err, ALF_ERR_ALLOC, "gather: %d samples per axis requested (fmax %.3g /m); limit is %d",
                         total, p->fmax, MAX_SAMPLES_PER_AXIS);
    }
    alf__mem_give(&run->mem, a->x ? alf__sample_bytes(a->n) : 0.0);
    run->mem.pending[k] = 0.0;
    if (alf__mem_take(&run->mem, alf__sample_bytes(total), k ? "y samples" : "x samples")) {
        free(m);
        return ALF_ERR_ALLOC;
    }
    if (fill_samples(a, g, iv, niv, m, total)) {
        free(m);
        return alf__fail(err, ALF_ERR_ALLOC, "gather: out of memory for %d samples", total);
    }
    free(m);
    p->samples = total;
    return ALF_OK;
}

/* Catmull-Rom on a sinusoid of period P sampled every h errs by about
 * (2 pi h / P)^3 / 12 of its amplitude: nodes per period for a tolerance. */
double alf__nodes_per_period(double tol)
{
    return 2.0 * M_PI / cbrt(12.0 * tol);
}

/* Nodes along one table axis for `steps` steps, with the guards. Saturated
 * in double before converting to long: 4.7e290 steps (a huge box's 1/Z
 * range) and NaN were converted (fuzz_gather, UBSan); any count this large
 * is over TABLE_MAX_NODES, so the table is not built either way. */
static long table_count(double steps)
{
    double n = steps + 2 * TABLE_GUARD_NODES + 1;
    return n < 1e15 ? (long)n : (long)1e15;
}

void alf__table_size(const alf_gather *g, const axis *a, const alf_gather_desc *d, int k, double tol,
                       table_dims *t)
{
    double l = g->lambda, Xlo = d->receivers.lo[k], Xhi = d->receivers.hi[k];
    double Zlo = d->receivers.lo[2], Zhi = d->receivers.hi[2];
    double span = alf_transformer_span(a->t);
    double ppp = alf__nodes_per_period(tol);
    /* |Ix|'s band limit in X is span / (lambda Z); in u = 1/Z the phase
     * difference of two occluder points varies at span max|X - x| / lambda. */
    double fX = span / (l * Zlo);
    double h = fX > 0.0 ? 1.0 / (fX * ppp) : (Xhi - Xlo) / TABLE_FLAT_STEPS;
    if (!(h > 0.0)) h = TABLE_MIN_STEP;
    long tn = table_count(ceil((Xhi - Xlo) / h));
    long tnz = 1;
    double du = 0.0, ulo = 1.0 / Zhi, uhi = 1.0 / Zlo;
    /* receivers on one plane, up to rounding of their positions */
    if (Zhi - Zlo <= ONE_PLANE_REL * Zlo) Zhi = Zlo;
    if (Zhi > Zlo) {
        const alf_interval *iv;
        int niv = alf_transformer_support(a->t, &iv);
        double xc = niv ? 0.5 * (iv[0].lo + iv[niv - 1].hi) : 0.0;
        double reach = fmax(fabs(Xlo - xc), fabs(Xhi - xc)) + span;
        double fu = span * reach / l + 1.0;
        du = 1.0 / (fu * ppp);
        tnz = table_count(ceil((uhi - ulo) / du));
    }
    *t = (table_dims){tn, tnz, h, du, ulo, ppp};
}

/* alf__axis_direct (gather.c) with a poll every ALF__POLL_EVALS entries:
 * the same sums in the same order, so the same bits (tests/test_progress.c
 * holds the table's nodes to the direct gather's). 1: told to stop. */
static int axis_direct_run(const axis *a, double lambda, double X, double Z, alf__worker *w, double unit, double *out)
{
    double uz = 1.0 / Z, acc = 0.0, pts = 0.0;
    for (int l = 0; l < a->levels; l++) {
        double s = 0.0;
        for (int i0 = a->lstart[l]; i0 < a->lstart[l + 1]; i0 += ALF__POLL_EVALS) {
            int i1 = a->lstart[l + 1] - i0 > ALF__POLL_EVALS ? i0 + ALF__POLL_EVALS : a->lstart[l + 1];
            for (int i = i0; i < i1; i++) s += axis_entry(a, lambda, i, X, uz);
            if (alf__worker_add(w, (i1 - i0) * unit)) return 1;
        }
        acc += s;
    }
    for (int i = a->n; i < axis_entries(a); i++) pts += axis_entry(a, lambda, i, X, uz);
    *out = (acc * a->lscale[a->levels - 1] + pts) * uz / lambda;
    return 0;
}

typedef struct table_fill {
    axis *a;
    double lambda, unit;    /* unit: the work of one evaluation */
} table_fill;

/* Node q of the table; each is independent: the split over threads cannot
 * change a value. */
static int table_node(void *ctx, long q, alf__worker *w)
{
    const table_fill *f = ctx;
    axis *a = f->a;
    long iz = q / a->tn, ix = q % a->tn;
    double Z = 1.0 / (a->tu0 + (double)iz * a->tdu);
    return axis_direct_run(a, f->lambda, a->tx0 + (double)ix * a->tdx, Z, w, f->unit, &a->tab[q]);
}

alf_result alf__build_table(alf_gather *g, axis *a, alf_axis_plan *p, const alf_gather_desc *d, int k, double tol,
                            plan_run *run)
{
    double l = g->lambda, Xlo = d->receivers.lo[k];
    run->table_nodes[k] = 0.0;
    run->mem.pending[2 + k] = 0.0;
    if (a->n == 0 && a->npt == 0) {
        p->table = ALF_TABLE_OPEN;
        return ALF_OK;
    }
    (void)tol;   /* the axis's share: its table's interpolation errs by at most alf__table_tol(p) */
    table_dims td;
    alf__table_size(g, a, d, k, alf__table_tol(p), &td);
    long tn = td.tn, tnz = td.tnz;
    double h = td.h, du = td.du, ulo = td.ulo;
    p->table_need_n = tn;
    p->table_need_nz = tnz;
    if ((double)tn * (double)tnz > (double)TABLE_MAX_NODES) {
        p->table = ALF_TABLE_OVER_CAP;
        return ALF_OK;
    }
    /* A node costs what a receiver costs: more nodes than receivers is more
     * work than gathering at the receivers themselves. */
    if (d->receiver_count > 0 && (double)tn * (double)tnz > (double)d->receiver_count) {
        p->table = ALF_TABLE_DEARER;
        return ALF_OK;
    }
    if (alf__mem_take(&run->mem, alf__alloc((double)tn * (double)tnz * sizeof *a->tab),
                      k ? "y X x 1/Z table" : "x X x 1/Z table"))
        return ALF_ERR_ALLOC;
    a->tab = malloc(sizeof *a->tab * (size_t)tn * (size_t)tnz);
    if (!a->tab) return ALF_ERR_ALLOC;
    a->tn = (int)tn;
    a->tnz = (int)tnz;
    a->tdx = h;
    a->tx0 = Xlo - TABLE_GUARD_NODES * h;
    a->tdu = du;
    a->tu0 = tnz > 1 ? ulo - TABLE_GUARD_NODES * du : ulo;
    /* the size is known now: the estimate before the fill */
    double per_node = (double)a->n + a->npt;
    run->table_nodes[k] = (double)tn * (double)tnz;
    run->per_node[k] = per_node;
    alf__plan_expect(run);
    if (alf__prog_stage(&run->pr, "X x 1/Z table")) return ALF_ERR_CANCELLED;
    table_fill f = {a, l, run->eval_s[k] / run->cores};
    /* a dispatch of nodes costs tens of thousands of evaluations */
    long chunk = (long)fmax(1.0, 16.0 * ALF__POLL_EVALS / fmax(per_node, 1.0));
    int stopped = alf__prog_parallel(&run->pr, tn * tnz, chunk, table_node, &f);
    run->table_nodes[k] = 0.0;
    if (stopped) return ALF_ERR_CANCELLED;
    p->table_n = a->tn;
    p->table_nz = a->tnz;
    p->table = ALF_TABLE_BUILT;
    return ALF_OK;
}

const double *alf__gather_table(const alf_gather *g, int axis_index, int *tn, int *tnz, double *x0, double *dx,
                                double *u0, double *du)
{
    const axis *a = &g->ax[axis_index ? 1 : 0];
    *tn = a->tab ? a->tn : 0;
    *tnz = a->tab ? a->tnz : 0;
    *x0 = a->tx0, *dx = a->tdx, *u0 = a->tu0, *du = a->tdu;
    return a->tab;
}
