/* gather_impl.h - the gather's private state, shared by gather.c (evaluation
 * and creation), plan.c (the sampling planner and the X x 1/Z tables) and
 * farfield.c (the Fraunhofer shortcut); not installed. */
#ifndef ALF_GATHER_IMPL_H
#define ALF_GATHER_IMPL_H
#include "internal.h"

/* A table larger than this (nodes per axis: X x 1/Z, or the far field's
 * theta) is not built: the planner falls back to the separable gather and
 * says so. 4M doubles are 32 MiB an axis, and a node costs what a receiver's
 * gather costs, so a bigger table outweighs a 2k x 2k frame gathered
 * directly. */
#define TABLE_MAX_NODES (4L * 1024 * 1024)
/* A far-field node summed over the samples costs one receiver's gather (a
 * closed-form node, lens, slits or grating, one evaluation): a separable
 * gather that does not know how many receivers it serves (receiver_count 0)
 * spends no more on a far-field table than this many gathers, the receivers
 * of a few frame rows. */
#define FAR_NODES_UNCOUNTED 8192L
/* A support interval gets at least this many midpoint samples whatever its
 * frequency: fewer cannot follow the interval's own shape (Table 1's rect
 * row is a tent in x), and 4 is where 1/sqrt(tol) lands at tol = 1/16. */
#define MIN_SAMPLES_PER_INTERVAL 4
/* Progressive levels refine by 3: at 8 every interval's count is a multiple
 * of 3^7 = 2187, more than any preview needs. */
#define MAX_LEVELS 8
/* alf_gather_desc.tol = 0: 1e-4 of peak, well under one step of an 8-bit
 * frame (1/255 = 3.9e-3). */
#define DEFAULT_TOL 1e-4
/* Model errors (the paraxial approximation, a forced far field) are flagged
 * against max(tol, this), not tol: sampling can meet any tol, a model's own
 * error cannot be tuned away, and 1e-3 of peak is what the validation
 * tests accept against Fresnel and Rayleigh-Sommerfeld (README). */
#define MODEL_TOL_FLOOR 1e-3
/* ALF_MODEL_AUTO's split of tol: this share to the samples, the rest to the
 * model's own error, so that the two together stay within tol (the
 * paraxial model where its derived bound fits its share; the floor above
 * is for a model asked by name, whose error no choice can remove). */
#define AUTO_SAMPLE_SHARE 0.5
/* AUTO takes the exact model (brute, M_x M_y samples a receiver, each ~0.7
 * us with T's derivatives) only up to this many sample evaluations over
 * desc.receiver_count receivers (1 where that is 0): ~35 s on one core. Past
 * it the paraxial model stays, flagged: a 5 mm square 10 mm away has 2e5
 * samples an axis, 4e10 a receiver. */
#define AUTO_EXACT_WORK 5e7
/* The far field's share of an axis's tol (alf_axis_plan.tol) for its
 * approximation (its bound), and again for the Catmull-Rom interpolation of
 * P: with the rule's half (plan.c), where P is summed over the samples, a
 * far-field axis errs by at most its tol. */
#define FAR_TOL_SHARE 0.25
/* Nodes beyond each end of a table's range: Catmull-Rom reads nodes -1 .. 2
 * about a cell, so a receiver on the range's last cell still has both
 * neighbours. A table of a range r at step h has ceil(r/h) + 2 guards + 1
 * nodes. */
#define TABLE_GUARD_NODES 2

typedef struct axis {
    alf_transformer *own;
    const alf_transformer *t;
    int open;
    int n;
    double *x, *w;
    /* Progressive levels: samples are stored level by level, level l is
     * [lstart[l], lstart[l + 1]); after levels 0..k the sum times lscale[k]
     * is the midpoint rule on a grid 3^(L-1-k) times coarser. */
    int levels;
    int lstart[MAX_LEVELS + 1];
    double lscale[MAX_LEVELS];
    int npt;
    const alf_point_term *pt;
    int psrc;              /* point source along this axis */
    double xs, zs, th0;
    int tn, tnz;           /* table nodes along X and along u = 1/Z */
    double tx0, tdx, tu0, tdu;
    double *tab;
    /* Far field: P(theta) = sum_i T(x_i, theta) w_i at fth0 + j fdth,
     * j < fn, read at theta = (X - fc)/Z - th0. */
    int fn;
    double fc, fth0, fdth;
    double *ftab;
} axis;

struct alf_gather {
    double lambda;
    alf_method method;
    alf_model model;
    /* EXACT: the incident direction cosines of a plane wave, and a point
     * source's distance to the origin (its intensity there is the unit) */
    double dcos[2], rho0;
    double dth;             /* EXACT: the theta step of T's derivatives, lambda / (32 D) */
    int levels, lmul;       /* progressive levels; lmul = 3^(levels - 1) */
    double o[3], u[3], v[3], n[3];
    axis ax[2];
    alf_plan plan;
};

static inline double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static inline double theta1(const axis *a, double x) { return a->psrc ? (x - a->xs) / a->zs : a->th0; }

/* One entry of the axis sum, unnormalised: entry i of n distributed
 * samples, then npt point terms, then the open-space delta. */
static inline double axis_entry(const axis *a, double lambda, int i, double X, double uz)
{
    if (i < a->n) {
        double x = a->x[i];
        return alf_transformer_eval(a->t, x, (X - x) * uz - theta1(a, x)) * a->w[i];
    }
    i -= a->n;
    if (i < a->npt) {
        const alf_point_term *p = &a->pt[i];
        return p->freq == 0.0 ? p->amp : p->amp * cos(2.0 * M_PI * p->freq * ((X - p->x) * uz - theta1(a, p->x)));
    }
    return lambda / (uz + (a->psrc ? 1.0 / a->zs : 0.0));
}

static inline int axis_entries(const axis *a) { return a->n + a->npt + (a->open ? 1 : 0); }

/* The derived bound on the paraxial model's error against Rayleigh-
 * Sommerfeld over the receivers, relative to peak (paraxial.c): 1 and
 * *bound set, or 0 where it does not apply (masks other than slits and
 * binary gratings, point terms, or a mask whose bound would cost past
 * ~20 ms: more than ~100 openings x times y). */
int alf__paraxial_bound(const alf_gather *g, const alf_gather_desc *d, double *bound);

/* Ix(X, Z) by the axis's own sums (gather.c). */
double alf__axis_direct(const axis *a, double lambda, double X, double Z);
/* P(theta) = Int T(x, theta) dx by the axis's midpoint samples (farfield.c);
 * _run polls w every ALF__POLL_EVALS samples (NULL: never), each sample
 * `unit` of work, and returns 1 if told to stop. */
double alf__far_sum(const axis *a, double theta);
int alf__far_sum_run(const axis *a, double theta, alf__worker *w, double unit, double *out);

/* The create path's progress (alf_progress): the caller's hook through a
 * tracker in estimated seconds, and the work left, from which each step
 * revises the estimate (alf__plan_expect) before it starts. */
typedef struct plan_run {
    alf__prog pr;
    double eval_s[2];       /* seconds an evaluation of each axis's transformer takes (measured; 0 without a hook) */
    double probe_left[2];   /* evaluations of each axis's next probe round (0: none) */
    double per_node[2];     /* evaluations a table node of each axis costs: its samples and point terms */
    double table_nodes[2];  /* X x 1/Z nodes each axis may still fill (a guess until the table is sized) */
    double far_left[2];     /* evaluations of each axis's far-field table still to fill */
    double cores1, cores;   /* cores the probes (one thread) and the tables' loops (alf__team_size) get */
    alf__mem mem;           /* desc.max_bytes: every array taken here before it is allocated */
} plan_run;
/* Bytes of n samples (positions and weights), as the tracker counts them. */
static inline double alf__sample_bytes(double n) { return 2.0 * alf__alloc(n * sizeof(double)); }
void alf__plan_expect(plan_run *r);

/* The planner (plan.c), one axis in two steps: the criterion's counts
 * (cheap: what the estimate starts from), then the probes that check them
 * and the samples. The table's size and the table (ALF_METHOD_TABLE). */
typedef struct axis_size {
    int *m;                 /* samples per support interval (owned: the second step frees it) */
    double m_bytes;         /* m's, as the tracker took them */
    const alf_interval *iv;
    int niv, total, nyq, under;
    int probe;              /* the probes will run */
    int probe_z;            /* Z planes they run on */
    double theta;           /* largest |theta| the receivers need */
} axis_size;
alf_result alf__plan_axis_size(alf_gather *g, axis *a, alf_axis_plan *p, const alf_gather_desc *d, int k, double tol,
                               axis_size *sz, alf__mem *mem, alf_error *err);
/* The estimate of the whole create from both axes' sizes (measures the
 * evaluations' speed when there is a hook). */
void alf__plan_begin(plan_run *r, const alf_gather *g, const alf_gather_desc *d, double tol, const axis_size sz[2]);
alf_result alf__plan_axis_sample(alf_gather *g, axis *a, alf_axis_plan *p, const alf_gather_desc *d, int k,
                                 double tol, axis_size *sz, plan_run *run, alf_error *err);
double alf__nodes_per_period(double tol);
/* The tol an axis's table (or the far field) may spend: what its rule
 * leaves of its share, p->tol. */
double alf__table_tol(const alf_axis_plan *p);
/* Nodes of the X x 1/Z table: along X and along u = 1/Z, their steps and
 * the first u. */
typedef struct table_dims {
    long tn, tnz;
    double h, du, ulo, ppp;
} table_dims;
void alf__table_size(const alf_gather *g, const axis *a, const alf_gather_desc *d, int k, double tol, table_dims *t);
alf_result alf__build_table(alf_gather *g, axis *a, alf_axis_plan *p, const alf_gather_desc *d, int k, double tol,
                            plan_run *run);

/* The Gauss-Legendre rule and its bound (quadrature.c). The tents of T
 * (Table 1's rect row) a desc makes: count slits of width `width` whose
 * tents sit at c0 + j step, j < 2 count - 1 (one tent for a rect, the
 * sinusoidal grating's tile, the lens); their kinks (apexes and ends),
 * sorted; s0 the largest sum of their weight bounds over one point (set by
 * alf__pieces_of). */
typedef struct alf__tents {
    int known, count, nkinks;
    double c0, step, width, s0;
    double *kinks;
} alf__tents;
/* 1 and *out filled where the axis's transformer was made from td and its
 * shape is known, 0 where not (nothing to free), -1 out of memory. */
int alf__tents_of(const axis *a, const alf_tx_desc *td, alf__tents *out);
void alf__tents_free(alf__tents *t);
/* The intervals cut at the kinks inside them: the count, *pv malloc'd;
 * -1 out of memory. Sets t->s0. */
int alf__pieces_of(const alf_interval *iv, int niv, alf__tents *t, alf_interval **pv);
/* What the bound needs: the transformer (its local frequency), the largest
 * |theta2 - theta1| over the box and the support, d theta / dx along the
 * integration line (slope 1/Z + 1/zs; the lens adds 1/|f| to the sinc's
 * angle: dtheta), lambda, and the tents' s0 and width. */
typedef struct alf__gauss_in {
    const alf_transformer *t;
    double theta_max, slope, dtheta, lambda, s0, width;
} alf__gauss_in;
/* A rule: order-point panels no wider than `panel` on every piece, `nodes`
 * in all, erring by at most `bound` (in units of Int T dx) at every
 * receiver of the box. */
typedef struct alf__gauss_rule {
    int order;
    double panel, bound;
    long nodes;
} alf__gauss_rule;
/* The rule with the fewest nodes whose bound is <= bound; 1 if none is
 * (the bound below what panels of 1e-12 of the widest piece reach). */
int alf__gauss_choose(const alf__gauss_in *in, const alf_interval *pv, int np, double bound, alf__gauss_rule *r);
/* K(H, p): the bound per unit width of panels of width H at order p. */
double alf__gauss_k(const alf__gauss_in *in, double H, int p);
long alf__gauss_count(const alf_interval *pv, int np, int p, double H);
/* The axis's samples: the rule's nodes and weights, one level; -1 out of memory. */
int alf__gauss_fill(axis *a, const alf_interval *pv, int np, const alf__gauss_rule *r);

/* The far-field shortcut for one axis (farfield.c). */
alf_result alf__plan_far(alf_gather *g, axis *a, alf_axis_plan *p, const alf_gather_desc *d, int k, double tol,
                         plan_run *run);

/* Writes p->reason, one line of prose, from p's fields alone (plan_reason.c). */
void alf__plan_reason(alf_plan *p);
#endif
