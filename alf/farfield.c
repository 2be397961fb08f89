/* farfield.c - the gather's far-field (Fraunhofer) shortcut: its error
 * bound, the decision per axis and the table of P(theta). */
#include "gather_impl.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------- far field
 *
 * Per axis, plane wave at theta0, pattern centred at c, y = x - c: the
 * paraxial field is U(X) = A Int t(x) exp(-i kappa y) exp(i q(y)) dx with
 * |A|^2 = 1/(lambda Z), kappa = 2 pi ((X - c)/Z - theta0)/lambda and
 * q = pi y^2/(lambda Z) (the tilt is linear in x, so q does not depend on
 * it). Dropping q leaves I_F = P(theta)/(lambda Z) with
 * P(theta) = |Int t exp(-i 2 pi theta x/lambda) dx|^2 = Int T(x, theta) dx
 * (integrate Eq. 3 over x), one function of theta = (X - c)/Z - theta0.
 *
 * The error. |U|^2 does not change when U is multiplied by exp(-i q0), so
 * take q~ = q - q0 with q0 = <q>, the mean under |t|, instead of q. Write
 * U/A = u_F + i V + R with u_F = Int t e^{-i kappa y}, V = Int t q~ e^{-i kappa y},
 * |R| <= Int |t| q~^2 / 2 (from |e^{iq} - 1 - iq| <= q^2/2). With
 * M0 = Int |t|, var = <q~^2> and dev = <|q~|> (means under |t|):
 *  - t real and even about c (slits of equal widths placed symmetrically,
 *    gratings, a rect): u_F and V are real, so the first-order term
 *    2 Re(u_F* i V) vanishes and
 *    |I - I_F| lambda Z <= 2 |u_F||R| + (|V| + |R|)^2 <= M0^2 [var + (dev + var/2)^2];
 *  - any other t: |U/A - u_F| <= M0 dev, so
 *    |I - I_F| lambda Z <= M0^2 (2 dev + dev^2).
 * Relative to the peak Pk of P over the receivers' angles, both carry the
 * factor M0^2 / Pk (1 for t >= 0 when theta = 0 is among them). With
 * phi = pi (D/2)^2/(lambda Zmin), q = phi (y/(D/2))^2: a single rect has
 * var = 4 phi^2/45 and dev = 4 phi/(9 sqrt 3) = 0.2566 phi, so the bound is
 * 0.155 phi^2 + O(phi^3) (without the constant phase, (1/9 + 1/5) phi^2);
 * two narrow slits far apart have q nearly constant over t, var and dev
 * near 0, as they must: their far-field error is a common phase. Asymmetric
 * or complex t: 2 dev ~ 0.51 phi for a rect, first order.
 *
 * Behind a lens, t = rect(y/a) exp(-i pi y^2/(lambda f)), the lens's chirp
 * and q partly cancel: U/A = Int rect(y/a) e^{-i kappa y} e^{i q_L} dy with
 * q_L = pi y^2 (1/Z - 1/f)/lambda, the same kappa. Dropping q_L (not q)
 * leaves I_F = P_a(theta)/(lambda Z) at the same theta = (X - c)/Z - theta0,
 * with P_a(theta) = |Int rect(y/a) e^{-i 2 pi theta y/lambda} dy|^2
 * = a^2 sinc^2(a theta/lambda) the bare aperture's power spectrum. In
 * Wigner terms T_lens(x, th) = T_rect(y, th + y/f), so the gather's
 * argument (X - x)/Z - theta0 + y/f = theta - y (1/Z - 1/f): at Z = f the
 * gather is Int T_rect(y, theta) dy = P_a(theta) exactly (the focus of a
 * tilted wave at X = c + f theta0), and P_a(theta) = Int T_lens(x, theta - y/f) dx
 * is the marginal of the unsheared rect. The residual integrand rect e^{i q_L}
 * is the real even case above with 1/Z replaced by 1/Z - 1/f (whose sign is
 * immaterial: only q~^2 and |q~| enter), so the second-order bound holds with
 * phi = pi (a/2)^2 max |1/Z - 1/f| / lambda over the receivers' [Zmin, Zmax]
 * (1/Z - 1/f is monotone: an end), 0 at the focal plane. The planner takes
 * whichever form bounds lower, this one or the plain one (the lens's chirp
 * kept in t, first order in pi (a/2)^2/(lambda Zmin), for Z >> f); P_a is
 * tabulated in closed form, one value a node instead of a sum over samples.
 *
 * Slits and gratings have one too: P(theta) = Int T(x, theta) dx is the power
 * spectrum |t^(theta/lambda)|^2, t^(f) = Int t(x) exp(-i 2 pi f x) dx, with
 * no other factor (Eq. 3 integrated over x is the autocorrelation's Fourier
 * transform), so n slits of width a at pitch s give a^2 sinc^2(a theta/lambda)
 * (sin(n pi v)/sin(pi v))^2, v = s theta/lambda, and the sinusoidal grating
 * its three shifted sincs squared (alf__transformer_marginal): O(1) a node,
 * where the sum over samples is O(samples x slits), and exact, where the sum
 * carries the midpoint rule's error (sized to tol/2 at the probe receivers;
 * at the nodes, Z = infinity, measured up to 1.3 tol/2).
 * tests/test_farfield.c measures both against the Fresnel integrals, the
 * closed forms against the sums at every node. */

/* Moments of |t| about c in units of phi: var and dev of y^2 - <y^2>,
 * y = (x - c)/(D/2), and M0 = Int |t| dx. known = 0: t is not known here
 * (a sampled or borrowed transformer). */
typedef struct far_moments {
    int known, real_even;
    double m0, var, dev;
} far_moments;

/* Int_l^r |y^2 - mu| dy, mu >= 0: pieces split where the sign turns. */
static double abs_dev_piece(double l, double r, double mu)
{
    double cut[4] = {l, -sqrt(mu), sqrt(mu), r}, s = 0.0;
    for (int i = 0; i < 3; i++) {
        double p = fmax(l, cut[i]), q = fmin(r, cut[i + 1]);
        if (q > p) s += fabs((q * q * q - p * p * p) / 3.0 - mu * (q - p));
    }
    return s;
}

/* n rects of width w at centres c0 + j s, uniform |t| = 1 on them. */
static void rects_moments(int n, double w, double c0, double s, double c, double half, far_moments *mo)
{
    double len = 0.0, m2 = 0.0, m4 = 0.0, dev = 0.0;
    for (int j = 0; j < n; j++) {
        double l = (c0 + j * s - 0.5 * w - c) / half, r = (c0 + j * s + 0.5 * w - c) / half;
        len += r - l;
        m2 += (r * r * r - l * l * l) / 3.0;
        m4 += (pow(r, 5) - pow(l, 5)) / 5.0;
    }
    double s1 = m2 / len;
    for (int j = 0; j < n; j++) {
        double l = (c0 + j * s - 0.5 * w - c) / half, r = (c0 + j * s + 0.5 * w - c) / half;
        dev += abs_dev_piece(l, r, s1);
    }
    mo->known = 1;
    mo->m0 = n * w;
    mo->var = fmax(0.0, m4 / len - s1 * s1);
    mo->dev = dev / len;
}

/* The moments from the desc the axis's transformer was made from; the
 * sinusoidal grating's weight 1/2 + (m/2) cos by the gather's own samples,
 * which resolve its pitch. */
static void far_moments_of(const axis *a, const alf_tx_desc *td, double c, double half, far_moments *mo)
{
    memset(mo, 0, sizeof *mo);
    if (!a->own || !(half > 0.0)) return;
    switch (td->kind) {
    case ALF_TX_SLITS: {
        int n = td->count > 1 ? td->count : 1;
        double s = n > 1 ? td->separation : 0.0;
        rects_moments(n, td->width, td->center - 0.5 * (n - 1) * s, s, c, half, mo);
        mo->real_even = 1;
        return;
    }
    case ALF_TX_BIN_GRATING: {
        /* the transformer's slits: floor(W/p) of width duty p at pitch p,
         * counted as transformer.c counts them (the 1e-9 keeps W = k p at k) */
        int n = (int)floor(td->width / td->pitch + 1e-9);
        rects_moments(n, td->duty * td->pitch, td->center - 0.5 * (n - 1) * td->pitch, td->pitch, c, half, mo);
        mo->real_even = 1;
        return;
    }
    case ALF_TX_LENS:
        rects_moments(1, td->width, td->center, 0.0, c, half, mo);
        return;
    case ALF_TX_SIN_GRATING: {
        double m0 = 0.0, m2 = 0.0, m4 = 0.0, dev = 0.0;
        for (int pass = 0; pass < 2; pass++)
            for (int i = 0; i < a->n; i++) {
                double wt = (0.5 + 0.5 * td->modulation * cos(2.0 * M_PI * (a->x[i] - td->center) / td->pitch)) * a->w[i];
                double y2 = (a->x[i] - c) * (a->x[i] - c) / (half * half);
                if (pass == 0) {
                    m0 += wt;
                    m2 += wt * y2;
                    m4 += wt * y2 * y2;
                } else {
                    dev += wt * fabs(y2 - m2 / m0);
                }
            }
        if (!(m0 > 0.0)) return;
        mo->known = 1;
        mo->real_even = 1;
        mo->m0 = m0;
        mo->var = fmax(0.0, m4 / m0 - (m2 / m0) * (m2 / m0));
        mo->dev = dev / m0;
        return;
    }
    default: return;
    }
}

/* The bound above at phase phi, times ratio = M0^2 / Pk. */
static double far_bound(const far_moments *mo, double phi, double ratio)
{
    if (!mo->known || !(ratio < INFINITY)) return INFINITY;
    double v = phi * phi * mo->var, e = phi * mo->dev;
    double b = mo->real_even ? v + (e + 0.5 * v) * (e + 0.5 * v) : e * (2.0 + e);
    return b * ratio;
}

/* The far field's inputs for one axis, as the decision builds them. */
typedef struct far_ctx {
    double c, half;         /* the pattern's centre and half span */
    double phi;             /* pi N_F of the form used */
    double dth, ppp;        /* P's node step and nodes per lambda/D */
    far_moments mo;         /* of the form used */
} far_ctx;

/* The first reason that rules the shortcut out for this gather and axis,
 * before any bound (ALF_FAR_WHY_NONE: it may apply). */
static alf_far_why far_excluded(const alf_gather *g, const axis *a, const alf_gather_desc *d)
{
    if (d->far_field < 0) return ALF_FAR_WHY_OFF;
    if (g->method == ALF_METHOD_BRUTE) return ALF_FAR_WHY_BRUTE;
    if (g->levels > 1) return ALF_FAR_WHY_LEVELS;
    if (a->psrc) return ALF_FAR_WHY_POINT_SOURCE;
    return ALF_FAR_WHY_NONE;
}

/* The bound's form: t's own, or a lens's bare aperture at the worst
 * 1/Z - 1/f (real and even) where that bounds lower than the lens's chirp
 * kept in t. Sets fresnel_number, far_lens_form, far_closed_form and the
 * bound before the table shows the receivers' peak (M0^2 >= Pk: the bound
 * can only grow once it does). */
static void far_form(const axis *a, const alf_tx_desc *txd, double l, double Zlo, double Zhi, alf_axis_plan *p,
                     far_ctx *f)
{
    f->phi = M_PI * p->fresnel_number;
    far_moments_of(a, txd, f->c, f->half, &f->mo);
    if (f->mo.known && txd->kind == ALF_TX_LENS) {
        double fl = txd->focal;
        double nl = f->half * f->half * fmax(fabs(1.0 / Zlo - 1.0 / fl), fabs(1.0 / Zhi - 1.0 / fl)) / l;
        far_moments ml = f->mo;
        ml.real_even = 1;
        if (far_bound(&ml, M_PI * nl, 1.0) <= far_bound(&f->mo, f->phi, 1.0)) {
            p->far_lens_form = 1;
            f->mo = ml;
            p->fresnel_number = nl;
            f->phi = M_PI * nl;
        }
    }
    /* P in closed form: the lens's aperture form, or t's own power spectrum */
    p->far_closed_form = p->far_lens_form || alf__transformer_has_marginal(a->t);
    p->far_field_error = far_bound(&f->mo, f->phi, 1.0);
}

/* The receivers' theta = (X - c)/Z - theta0 over the box's corners, within
 * the caller's theta_max, and the nodes P needs there. */
static void far_range(const axis *a, const alf_gather_desc *d, int k, double l, double tol, alf_axis_plan *p,
                      far_ctx *f)
{
    double tlo = INFINITY, thi = -INFINITY;
    double Xv[2] = {d->receivers.lo[k], d->receivers.hi[k]}, Zv[2] = {d->receivers.lo[2], d->receivers.hi[2]};
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) {
            double th = (Xv[i] - f->c) / Zv[j] - a->th0;
            tlo = fmin(tlo, th);
            thi = fmax(thi, th);
        }
    double hint = d->theta_max[k];
    if (hint > 0.0 && fmax(tlo, -hint) <= fmin(thi, hint)) {
        tlo = fmax(tlo, -hint);
        thi = fmin(thi, hint);
    }
    f->ppp = alf__nodes_per_period(FAR_TOL_SHARE * tol);
    f->dth = l / (2.0 * f->half) / f->ppp;
    p->far_theta_lo = tlo;
    p->far_theta_hi = thi;
    p->far_nodes = ceil((thi - tlo) / f->dth) + (2 * TABLE_GUARD_NODES + 1);
}

/* Whether P's table costs more than the alternative, in transformer
 * evaluations: a node of P costs a sum over the axis's samples, as a
 * receiver's gather does, or one evaluation in closed form. */
static alf_far_why far_cost(const alf_gather *g, const axis *a, const alf_gather_desc *d, int k, double tol,
                            alf_axis_plan *p)
{
    double nodes = p->far_nodes, ncost = p->far_closed_form ? 1.0 : (double)a->n, rcost = (double)a->n;
    int force = d->far_field > 0;
    /* NaN too (a sampled pattern's angular range of no width, forced far
     * field: fuzz_gather, UBSan converting it to long below) */
    if (!(nodes <= (double)TABLE_MAX_NODES)) return ALF_FAR_WHY_OVER_CAP;
    if (force) return ALF_FAR_WHY_NONE;
    if (d->receiver_count > 0 && nodes * ncost > (double)d->receiver_count * rcost) return ALF_FAR_WHY_DEARER;
    if (d->receiver_count <= 0 && g->method == ALF_METHOD_SEPARABLE &&
        nodes * ncost > (double)FAR_NODES_UNCOUNTED * rcost)
        return ALF_FAR_WHY_DEARER_UNCOUNTED;
    if (g->method == ALF_METHOD_TABLE) {
        table_dims td;
        (void)tol;
        alf__table_size(g, a, d, k, alf__table_tol(p), &td);
        p->table_need_n = td.tn;
        p->table_need_nz = td.tnz;
        if ((double)td.tn * (double)td.tnz * rcost <= nodes * ncost) return ALF_FAR_WHY_TABLE_CHEAPER;
    }
    return ALF_FAR_WHY_NONE;
}

int alf__far_sum_run(const axis *a, double theta, alf__worker *w, double unit, double *out)
{
    double s = 0.0;
    for (int i0 = 0; i0 < a->n; i0 += ALF__POLL_EVALS) {
        int i1 = a->n - i0 > ALF__POLL_EVALS ? i0 + ALF__POLL_EVALS : a->n;
        for (int i = i0; i < i1; i++) s += alf_transformer_eval(a->t, a->x[i], theta) * a->w[i];
        if (alf__worker_add(w, (i1 - i0) * unit)) return 1;
    }
    *out = s;
    return 0;
}

double alf__far_sum(const axis *a, double theta)
{
    double s = 0.0;
    alf__far_sum_run(a, theta, NULL, 0.0, &s);
    return s;
}

typedef struct far_fill_ctx {
    const axis *a;
    double *tab;
    int lens, marg;         /* the lens's aperture form; t's own power spectrum; else the sum */
    double l, aw, th0, dth;
    double unit;            /* the work of one evaluation */
} far_fill_ctx;

static int far_node(void *ctx, long j, alf__worker *w)
{
    const far_fill_ctx *f = ctx;
    double th = f->th0 + (double)j * f->dth, s = 0.0;
    if (f->lens) {
        s = f->aw * alf__sinc(f->aw * th / f->l);
        s *= s;
    } else if (f->marg) {
        s = alf__transformer_marginal(f->a->t, th);
    } else if (alf__far_sum_run(f->a, th, w, f->unit, &s)) {
        return 1;
    }
    f->tab[j] = s;
    return f->lens || f->marg ? alf__worker_add(w, f->unit) : 0;
}

/* P at th0 + j dth, j < fn; Z = infinity: theta no longer depends on x (the
 * lens's form: P_a in closed form; slits and gratings: their power
 * spectrum); each node independent. NULL: out of memory (*stopped 0) or
 * cancelled (*stopped 1). */
static double *far_fill(const axis *a, const alf_axis_plan *p, double l, double aw, long fn, double th0, double dth,
                        plan_run *run, int k, int *stopped)
{
    *stopped = 0;
    if (alf__mem_take(&run->mem, alf__alloc((double)fn * sizeof(double)), k ? "y far-field table" : "x far-field table"))
        return NULL;
    double *tab = malloc(sizeof *tab * (size_t)fn);
    if (!tab) return NULL;
    int lens = p->far_lens_form, marg = p->far_closed_form && !lens;
    far_fill_ctx f = {a, tab, lens, marg, l, aw, th0, dth, run->eval_s[k] / run->cores};
    double per_node = lens || marg ? 1.0 : fmax((double)a->n, 1.0);
    long chunk = (long)fmax(1.0, 16.0 * ALF__POLL_EVALS / per_node);
    if (alf__prog_stage(&run->pr, "far-field table") || alf__prog_parallel(&run->pr, fn, chunk, far_node, &f)) {
        free(tab);
        *stopped = 1;
        return NULL;
    }
    return tab;
}

/* Decides the far-field shortcut for one axis and builds its table of P
 * over the receivers' theta = (X - c)/Z - theta0 (the box's corners, within
 * the caller's theta_max). The error budget: the approximation tol/4, the
 * planner's rule tol/2, Catmull-Rom tol/4 at the finest period of P,
 * lambda/D (the autocorrelation of t reaches |s| <= D). The decision is
 * left in p (far, far_why and the numbers behind them). */
alf_result alf__plan_far(alf_gather *g, axis *a, alf_axis_plan *p, const alf_gather_desc *d, int k, double tol,
                         plan_run *run)
{
    const alf_interval *iv;
    int niv = alf_transformer_support(a->t, &iv);
    p->far = ALF_FAR_NOT_APPLICABLE;
    if (niv == 0 || a->n == 0) {
        p->far_why = ALF_FAR_WHY_NO_DISTRIBUTED;
        return ALF_OK;
    }
    double l = g->lambda, Zlo = d->receivers.lo[2], Zhi = d->receivers.hi[2];
    /* the approximation and P's interpolation each a quarter of the axis's
     * share of tol (p->tol, set by the planner), the rule (P summed over
     * the samples) its half */
    double ftol = FAR_TOL_SHARE * p->tol, flimit = tol > MODEL_TOL_FLOOR ? tol : MODEL_TOL_FLOOR;
    far_ctx f = {.c = 0.5 * (iv[0].lo + iv[niv - 1].hi), .half = 0.5 * (iv[niv - 1].hi - iv[0].lo)};
    p->fresnel_number = f.half * f.half / (l * Zlo);
    p->far_why = far_excluded(g, a, d);
    if (a->psrc) return ALF_OK;
    const alf_tx_desc *txd = k ? &d->occ.y : &d->occ.x;
    far_form(a, txd, l, Zlo, Zhi, p, &f);
    if (p->far_why != ALF_FAR_WHY_NONE) return ALF_OK;
    p->far = ALF_FAR_DECLINED;
    int force = d->far_field > 0;
    if (!force && !(p->far_field_error <= ftol)) {
        p->far_why = f.mo.known ? ALF_FAR_WHY_BOUND : ALF_FAR_WHY_BOUND_UNKNOWN;
        return ALF_OK;
    }
    far_range(a, d, k, l, p->tol, p, &f);
    if ((p->far_why = far_cost(g, a, d, k, tol, p)) != ALF_FAR_WHY_NONE) return ALF_OK;
    long fn = (long)p->far_nodes;
    double th0 = p->far_theta_lo - TABLE_GUARD_NODES * f.dth;
    /* the estimate before the fill: this table, in place of the X x 1/Z one
     * (back if the receivers' peak rules it out) */
    double table_guess = run->table_nodes[k], table_bytes = run->mem.pending[2 + k];
    int stopped;
    run->mem.pending[2 + k] = 0.0;
    run->far_left[k] = (double)fn * (p->far_closed_form ? 1.0 : (double)a->n);
    run->table_nodes[k] = 0.0;
    alf__plan_expect(run);
    double *tab = far_fill(a, p, l, txd->width, fn, th0, f.dth, run, k, &stopped);
    run->far_left[k] = 0.0;
    if (!tab) return stopped ? ALF_ERR_CANCELLED : ALF_ERR_ALLOC;
    double pk = 0.0;
    for (long j = TABLE_GUARD_NODES; j < fn - TABLE_GUARD_NODES; j++) pk = fmax(pk, tab[j]);
    p->far_field_error = far_bound(&f.mo, f.phi, pk > 0.0 ? f.mo.m0 * f.mo.m0 / pk : INFINITY);
    if (!force && !(p->far_field_error <= ftol)) {
        free(tab);
        alf__mem_give(&run->mem, alf__alloc((double)fn * sizeof(double)));
        run->mem.pending[2 + k] = table_bytes;
        p->far_why = ALF_FAR_WHY_BOUND_AT_PEAK;
        run->table_nodes[k] = table_guess;
        alf__plan_expect(run);
        return ALF_OK;
    }
    a->ftab = tab;
    a->fn = (int)fn;
    a->fc = f.c;
    a->fth0 = th0;
    a->fdth = f.dth;
    p->far_field = 1;
    p->table_n = a->fn;
    p->table_nz = 1;
    p->far = p->far_field_error <= flimit ? ALF_FAR_TAKEN : ALF_FAR_FORCED_BEYOND;
    if (p->far == ALF_FAR_FORCED_BEYOND) g->plan.far_field_beyond = 1;
    return ALF_OK;
}
