/* fuzz_alf.h - descs of the optics library from fuzz bytes, shared by
 * harness_gather.c and harness_effect.c (see the ranges there). */
#ifndef FUZZ_ALF_H
#define FUZZ_ALF_H
#include "alf.h"
#include "fuzz.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MM 1e-3

static inline void tx_desc(fuzz_bytes *b, alf_tx_desc *t)
{
    memset(t, 0, sizeof *t);
    int k = fuzz_int(b, 0, 15);
    t->kind = k < 12 ? (alf_tx_kind)(k % 6) : k == 12 ? ALF_TX_SAMPLED : k == 13 ? (alf_tx_kind)-1 : ALF_TX_SLITS;
    t->width = fuzz_double(b, 1e-6 * MM, 1e3 * MM);
    t->separation = fuzz_double(b, 1e-6 * MM, 1e3 * MM);
    int c = fuzz_int(b, 0, 15);
    t->count = c < 12 ? c % 9 : c == 12 ? fuzz_int(b, 0, 8) : c == 13 ? -1 : c == 14 ? 100001 : 2;
    t->pitch = fuzz_double(b, 1e-5 * MM, 100 * MM);
    /* at most 8 slits, 64 periods: each evaluation of N slits sums O(N)
     * cosines, which the planner's probe budget does not count (README
     * "Robustness") */
    if (t->kind == ALF_TX_BIN_GRATING && t->width > 0 && t->pitch > 0 && t->width / t->pitch > 8 && isfinite(t->width))
        t->pitch = t->width / 8;
    if (t->kind == ALF_TX_SIN_GRATING && t->width > 0 && t->pitch > 0 && t->width / t->pitch > 64 && isfinite(t->width))
        t->pitch = t->width / 64;
    t->duty = fuzz_double(b, 0, 1);
    t->modulation = fuzz_double(b, 0, 1);
    t->focal = fuzz_double(b, 1e-3 * MM, 1e4 * MM);
    t->center = fuzz_int(b, 0, 3) ? 0 : fuzz_double(b, -10 * MM, 10 * MM);
}

/* The planner's cost grows with the pattern's Fresnel number D^2/(lambda Z)
 * and its angular count D theta/lambda: within the programs' ranges they
 * reach 1e12 and the probe that checks the sample count takes minutes
 * (README "Robustness"). The harnesses keep both below FUZZ_NF_MAX by
 * moving finite distances out to zmin and finite angles in to amax; edge
 * cases (NaN, infinities, zero, negative) pass untouched, to be rejected. */
#define FUZZ_NF_MAX 300.0

static inline double tx_span(const alf_tx_desc *t)
{
    switch (t->kind) {
    case ALF_TX_SLITS: return t->count > 1 ? (t->count - 1) * t->separation + t->width : t->width;
    case ALF_TX_PINHOLES: return t->separation;
    case ALF_TX_SIN_GRATING:
    case ALF_TX_BIN_GRATING:
    case ALF_TX_LENS: return t->width;
    default: return 0;
    }
}

static inline void fuzz_limits(alf_occluder *o, double lambda, double *zmin, double *amax)
{
    double D = fmax(tx_span(&o->x), tx_span(&o->y));
    *zmin = 0, *amax = INFINITY;
    if (!(D > 0 && isfinite(D) && lambda > 0 && isfinite(lambda))) return;
    *zmin = D * D / (4 * lambda * FUZZ_NF_MAX);
    *amax = fmin(FUZZ_NF_MAX * lambda / D, 1.0);  /* and paraxial: at most 1 rad */
    /* a lens's chirp is a Fresnel number of its own */
    alf_tx_desc *t[2] = {&o->x, &o->y};
    for (int k = 0; k < 2; k++)
        if (t[k]->kind == ALF_TX_LENS && t[k]->focal > 0 && t[k]->focal < *zmin) t[k]->focal = *zmin;
}

/* A positive finite distance below zmin moves out to it. */
static inline double far_enough(double z, double zmin)
{
    return z > 0 && z < zmin ? zmin : z;
}

/* A source's angle to the occluder's normal beyond amax turns in to it
 * (a plane wave's direction; a point source's offset from the axis through
 * the origin). The normal goes into n: (0, 0, 1) if the pose is unusable. */
static inline double aim_within(const alf_occluder *o, alf_source *s, double amax, double n[3])
{
    double u[3], v[3];
    n[0] = n[1] = 0, n[2] = 1;
    if (alf_occluder_frame(o, u, v, n, NULL)) {
        n[0] = n[1] = 0, n[2] = 1;
        return 0;
    }
    double *p = s->kind == ALF_SOURCE_POINT ? s->pos : s->dir, q[3], l[3];
    for (int k = 0; k < 3; k++) q[k] = s->kind == ALF_SOURCE_POINT ? o->origin[k] - p[k] : p[k];
    l[0] = q[0] * u[0] + q[1] * u[1] + q[2] * u[2];
    l[1] = q[0] * v[0] + q[1] * v[1] + q[2] * v[2];
    l[2] = q[0] * n[0] + q[1] * n[1] + q[2] * n[2];
    double t = hypot(l[0], l[1]) / l[2];
    if (!(l[2] > 0 && isfinite(t) && t > amax)) return t;
    double f = amax / t;
    for (int k = 0; k < 3; k++) {
        double w = f * (l[0] * u[k] + l[1] * v[k]) + l[2] * n[k];
        p[k] = s->kind == ALF_SOURCE_POINT ? o->origin[k] - w : w;
    }
    return amax;
}

/* Pair terms in one evaluation of a factor (alf/transformer.c): N slits sum
 * O(N) cosines, a sinusoidal grating 9 rect terms. */
static inline double eval_cost(const alf_tx_desc *td)
{
    return td->kind == ALF_TX_SLITS         ? fmax(1, td->count)
           : td->kind == ALF_TX_BIN_GRATING ? fmax(1, floor(td->width / td->pitch))
           : td->kind == ALF_TX_SIN_GRATING ? 9
                                            : 1;
}

/* What alf_gather_create will spend on one axis, in transformer pair
 * terms, estimated the way its planner counts samples (gather.c,
 * plan_axis): the error probe evaluates every sample 51 x 4 times, up to 6
 * rounds, and an evaluation of N slits sums O(N) cosines. X, Zlo: the
 * receivers' range and nearest distance; tilt: the source's angle to the
 * axis; zs: a point source's distance (0: plane wave). 0 if the axis's desc
 * is rejected anyway. */
static inline double plan_work(const alf_tx_desc *td, const alf_transformer *given, double lambda, double Xlo,
                               double Xhi, double Zlo, double tilt, double zs, double tol, double *samples)
{
    if (samples) *samples = 0;
    alf_transformer *own = NULL;
    const alf_transformer *t = given;
    if (!t && alf_transformer_create(td, lambda, &own, NULL)) return 0;
    if (!t) t = own;
    const alf_interval *iv;
    int niv = alf_transformer_support(t, &iv);
    double work = 0;
    if (niv > 0 && Zlo > 0) {
        double xlo = iv[0].lo, xhi = iv[niv - 1].hi, D = xhi - xlo;
        /* a point source sees the pattern's far edge, which need not be
         * near the origin (a grating centred 1 cm off a source 25 um away
         * was estimated at 1e6 and planned for minutes) */
        double th = fmax(fabs(Xhi - xlo), fabs(Xlo - xhi)) / Zlo + fabs(tilt) +
                    (zs > 0 ? fmax(D, 2 * fmax(fabs(xlo), fabs(xhi))) / zs : 0);
        double f = alf_transformer_local_freq(t, th, 1 / Zlo + (zs > 0 ? 1 / zs : 0));
        if (tol <= 0) tol = 1e-4;
        double margin = 2.0 * (tol < 1e-4 ? sqrt(1e-4 / tol) : 1.0), floor_m = fmax(4, ceil(1 / sqrt(tol))), total = 0;
        for (int i = 0; i < niv; i++) total += fmax(margin * 2 * (iv[i].hi - iv[i].lo) * f, floor_m);
        /* rounds refine the count up to 16 times */
        work = !(total <= 5e7) ? 0 : total * 204 <= 4e8 ? total * 204 * 6 * 16 * eval_cost(td) : total;
        if (samples) *samples = total;
    }
    alf_transformer_destroy(own);
    return work;
}

/* What filling the X x 1/Z table of one axis costs (TABLE and AUTO), in
 * pair terms: its nodes as alf/plan.c sizes them (alf__table_size; none past
 * its cap of 4M, where direct sums are used, unless `upto`: then the cap),
 * each a gather of `samples` and the point terms. alf_effect_plan_box tells the planner of no
 * receiver count, so nothing else bounds it: a box 800 m deep, 32
 * wavelengths from 114 nm, filled tables for minutes. */
static inline double table_work(const alf_tx_desc *td, double lambda, double Xlo, double Xhi, double Zlo,
                                double Zhi, double tol, double samples, int upto)
{
    alf_transformer *t = NULL;
    if (!(Zlo > 0) || !(Zhi >= Zlo) || alf_transformer_create(td, lambda, &t, NULL)) return 0;
    double span = alf_transformer_span(t);
    const alf_interval *iv;
    int niv = alf_transformer_support(t, &iv);
    double xc = niv ? 0.5 * (iv[0].lo + iv[niv - 1].hi) : 0.0;
    /* a node sums the samples and the point terms (pinholes: 3 a node,
     * 4M nodes of them filled for 9 s) */
    const alf_point_term *pts;
    double terms = samples * eval_cost(td) + alf_transformer_points(t, &pts) + 1;
    alf_transformer_destroy(t);
    if (tol <= 0) tol = 1e-4;
    double ppp = 6.283185307179586 / cbrt(12 * tol), fX = span / (lambda * Zlo);
    double tn = fX > 0 ? (Xhi - Xlo) * fX * ppp + 5 : 13, tnz = 1;
    if (Zhi > Zlo * (1 + 1e-9)) {
        double reach = fmax(fabs(Xlo - xc), fabs(Xhi - xc)) + span;
        tnz = (1 / Zlo - 1 / Zhi) * (span * reach / lambda + 1) * ppp + 5;
    }
    double nodes = tn * tnz, cap = 4.0 * 1024 * 1024;
    return (nodes <= cap ? nodes : upto ? cap : 0) * terms;
}

/* What one input may cost, in transformer pair terms (about 1e7 a second
 * under ASan and UBSan): a desc whose plan_work exceeds FUZZ_WORK_MAX is not
 * created, and fewer points are evaluated where FUZZ_EVAL_MAX would be
 * passed. Both were 30 and 10 to 100 times larger: a second or more an
 * input, 40 to 75 inputs a second, so 10^6 executions took hours. A few
 * such inputs made the mean, while the code they reach is that of the
 * cheaper ones with other numbers; replaying the corpus of a first run took
 * 15 to 18 times less CPU with these. -D on the compiler's command line
 * changes them. */
#ifndef FUZZ_WORK_MAX
#define FUZZ_WORK_MAX 1e6
#endif
#ifndef FUZZ_EVAL_MAX
#define FUZZ_EVAL_MAX 1e6
#endif
/* What plan_work cannot see (a forced far field's table over a lens's
 * nodes, 4M nodes times the forced samples: 1.9 s under ASan) the library's
 * own estimate does: every create and plan gets this hook, which cancels
 * once the estimate passes FUZZ_ETA_MAX seconds (0.05: replaying a corpus
 * of 1439 inputs took 6.6 s against 25.6 s at 0.5, with 1256 edges against
 * 1265). A cancelled call is a
 * property of its own (ALF_ERR_CANCELLED with a message, nothing made).
 * The estimate is timed, so an input near the bound may plan in one run
 * and be cancelled in another; either outcome is checked. */
#ifndef FUZZ_ETA_MAX
#define FUZZ_ETA_MAX 0.05
#endif
static inline int fuzz_eta_cap(void *user, double fraction, double eta_s, const char *stage)
{
    (void)fraction, (void)stage;
    int *fired = user;
    *fired |= eta_s > FUZZ_ETA_MAX;
    return *fired; /* once asked, every later report too */
}

/* What the input's last byte sets beside its fields (so that the fields'
 * decoding is that of the corpus before): the ETA hook with its own flag,
 * half the time a memory cap from 4 KiB to 128 MiB (2^(12+k)), which
 * reaches the planner's refusals and their clean-up under ASan, a quarter
 * of the time the exact-ray model (issue 12: brute only, distributed parts
 * only; anything else must be refused with a message) and a quarter the
 * planner's choice of model (AUTO: the derived paraxial bound, then exact
 * rays where it is over and their cost cap allows). */
typedef struct fuzz_caps {
    alf_progress hook;
    int fired;
    double max_bytes; /* 0: the default */
    alf_model model;  /* a quarter of the inputs: exact rays, a quarter AUTO (gather only) */
} fuzz_caps;

static inline void fuzz_caps_init(fuzz_caps *l, const uint8_t *data, size_t size)
{
    unsigned v = size ? data[size - 1] : 0;
    l->fired = 0;
    l->hook = (alf_progress){fuzz_eta_cap, &l->fired};
    l->max_bytes = v & 1 ? ldexp(1.0, 12 + (int)((v >> 1) % 16)) : 0.0;
    l->model = ((v >> 5) & 3) == 3 ? ALF_MODEL_EXACT : ((v >> 5) & 3) == 2 ? ALF_MODEL_AUTO : ALF_MODEL_PARAXIAL;
}


/* A brute gather's term (one sample pair of the two axes) costs about five
 * of a separable axis's (measured: 2e6 a second against 1e7). */
#define FUZZ_BRUTE_TERM 5.0
#define FUZZ_EXACT_TERM 8.0

static inline void vec(fuzz_bytes *b, double v[3], double a, double bb, double c, double spread)
{
    v[0] = a, v[1] = bb, v[2] = c;
    if (fuzz_int(b, 0, 3)) return;
    for (int i = 0; i < 3; i++) v[i] += fuzz_double(b, -spread, spread);
}

static inline int known(alf_result r)
{
    return r == ALF_ERR_PARAM || r == ALF_ERR_GEOMETRY || r == ALF_ERR_ALLOC || r == ALF_ERR_UNSUPPORTED;
}

/* FUZZ_DEBUG=1 in the environment: what the bytes made, to reproduce a
 * finding. */
static inline void dump_desc(const alf_occluder *o, const alf_source *src, double lambda, int method, int samples,
                             double tol, const alf_box *box)
{
    if (!getenv("FUZZ_DEBUG")) return;
    const alf_tx_desc *t[2] = {&o->x, &o->y};
    for (int k = 0; k < 2; k++)
        fprintf(stderr, "%c: kind %d width %g sep %g count %d pitch %g duty %g mod %g focal %g center %g\n", "xy"[k],
                t[k]->kind, t[k]->width, t[k]->separation, t[k]->count, t[k]->pitch, t[k]->duty, t[k]->modulation,
                t[k]->focal, t[k]->center);
    fprintf(stderr, "origin %g %g %g u %g %g %g v %g %g %g\n", o->origin[0], o->origin[1], o->origin[2], o->u[0],
            o->u[1], o->u[2], o->v[0], o->v[1], o->v[2]);
    fprintf(stderr, "src kind %d dir %g %g %g pos %g %g %g lambda %g method %d samples %d tol %g\n", src->kind,
            src->dir[0], src->dir[1], src->dir[2], src->pos[0], src->pos[1], src->pos[2], lambda, method, samples, tol);
    fprintf(stderr, "box %g..%g %g..%g %g..%g\n", box->lo[0], box->hi[0], box->lo[1], box->hi[1], box->lo[2], box->hi[2]);
}

#endif
