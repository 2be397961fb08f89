/* internal.h - helpers shared by the library's sources; not installed. */
#ifndef ALF_INTERNAL_H
#define ALF_INTERNAL_H
#include "alf.h"
#include <math.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Sets err (if any) and returns code. */
alf_result alf__fail(alf_error *err, alf_result code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Clears err (if any) and returns ALF_OK: a success that leaves no stale message. */
static inline alf_result alf__ok(alf_error *err)
{
    if (err) {
        err->code = ALF_OK;
        err->msg[0] = '\0';
    }
    return ALF_OK;
}

static inline int alf__finite_pos(double v) { return isfinite(v) && v > 0.0; }

/* The domain (alf.h): a positive length in [ALF_LENGTH_MIN,
 * ALF_LENGTH_MAX], a coordinate within +-ALF_LENGTH_MAX, or any finite
 * number; else ALF_ERR_PARAM naming `what` and its value. */
alf_result alf__length(alf_error *err, const char *what, double v);
alf_result alf__coord(alf_error *err, const char *what, double v);
alf_result alf__finite(alf_error *err, const char *what, double v);

/* A direction into out whose squared norm neither overflows nor underflows:
 * v as it is when its largest |component| m is within 1e-100..1e100 (every
 * result stays bit for bit what it was), else v / m. 0 (out untouched) for
 * a zero vector. */
static inline int alf__scaled_dir(const double v[3], double out[3])
{
    double m = fmax(fabs(v[0]), fmax(fabs(v[1]), fabs(v[2])));
    if (!(m > 0.0)) return 0;
    int scale = m < 1e-100 || m > 1e100;
    for (int i = 0; i < 3; i++) out[i] = scale ? v[i] / m : v[i];
    return 1;
}

static inline double alf__sinc(double u)
{
    double pu = M_PI * u;
    if (fabs(pu) < 1e-4) return 1.0 - pu * pu / 6.0;
    return sin(pu) / pu;
}

/* Table 1's rect row: T of rect(x/A), 0 outside |x| < A/2. */
static inline double alf__t_rect(double x, double theta, double a, double lambda)
{
    double l = a - 2.0 * fabs(x);
    if (l <= 0.0) return 0.0;
    return 2.0 * l * alf__sinc(2.0 * l * theta / lambda);
}

/* The transformer's marginal over x, P(theta) = Int T(x, theta) dx =
 * |t^(theta/lambda)|^2 with t^(f) = Int t(x) exp(-i 2 pi f x) dx (the power
 * spectrum of t; the centre's phase drops out), in closed form:
 *   slits and binary gratings (n slits of width a at pitch s):
 *     a^2 sinc^2(a theta/lambda) (sin(n pi v)/sin(pi v))^2, v = s theta/lambda;
 *   sinusoidal grating (tile W, pitch p, modulation m):
 *     W^2 [sinc(W theta/lambda)/2 + (m/4) sum_{+-} sinc(W (theta/lambda -+ 1/p))]^2.
 * has_marginal: 1 where this exists (the kinds above), else 0 and marginal
 * returns NAN. One call costs O(1), not O(slits) as an eval does. */
int alf__transformer_has_marginal(const alf_transformer *t);
double alf__transformer_marginal(const alf_transformer *t, double theta);

/* For tests: an axis's far-field table (NULL, *n = 0 if it has none), P at
 * theta0 + j dtheta for j < n; and P(theta) as the midpoint sum over the
 * gather's own samples, sum_i T(x_i, theta) w_i (how a node without a closed
 * form is filled). */
const double *alf__gather_far_table(const alf_gather *g, int axis_index, int *n, double *theta0, double *dtheta);
/* For tests: an axis's X x 1/Z table (NULL, *tn = 0 if it has none): node
 * (ix, iz) at X = x0 + ix dx, 1/Z = u0 + iz du is tab[iz tn + ix]. */
const double *alf__gather_table(const alf_gather *g, int axis_index, int *tn, int *tnz, double *x0, double *dx,
                                double *u0, double *du);
double alf__gather_far_sum(const alf_gather *g, int axis_index, double theta);

/* ------------------------------------------------------------ memory
 * The cap of alf_gather_desc.max_bytes and alf_effect_desc.max_bytes (alf.h,
 * Memory): a tracker counts what a create holds against it, each array
 * taken (sized, checked) before it is allocated and given back when freed.
 * An allocation counts its size plus what glibc's malloc may add, so that
 * the count bounds the usable bytes a counting allocator sees: a request
 * from the heap is served in 16-byte steps of at least 24 usable bytes (at
 * most 23 more), one past the mmap threshold (128 KiB at first) in whole
 * pages (up to a page more). */
#define ALF__MALLOC_SLACK 24.0
#define ALF__MMAP_MIN (128.0 * 1024)
#define ALF__PAGE_SLACK 4096.0
static inline double alf__alloc(double bytes)
{
    return bytes + (bytes < ALF__MMAP_MIN ? ALF__MALLOC_SLACK : ALF__PAGE_SLACK);
}

/* v checked (0, or > 0; NaN and negatives are ALF_ERR_PARAM naming field)
 * and resolved into *cap (0: alf_memory_default()). */
alf_result alf__max_bytes(alf_error *err, const char *field, double v, double *cap);

typedef struct alf__mem {
    double cap;             /* bytes allowed */
    double outside;         /* counted against cap, held elsewhere (a set's other gathers) */
    double held, peak;      /* this create's, and the most it held */
    double pending[4];      /* bytes the plan still expects (axis k's samples [k], its table [2 + k]):
                               guesses for a refusal's message only, never refused on */
    const char *field;      /* the desc field a refusal names */
    alf_error *err;         /* where a refusal's message goes (may be NULL) */
    int refused;
} alf__mem;

/* 0: `bytes` (alf__alloc'd by the caller) taken; 1: held + bytes would pass
 * the cap, err filled (what: the array, e.g. "x samples"), m->refused set,
 * nothing taken. */
int alf__mem_take(alf__mem *m, double bytes, const char *what);
static inline void alf__mem_give(alf__mem *m, double bytes) { m->held -= bytes; }
/* What the create path expects in all: outside, held and pending. */
double alf__mem_about(const alf__mem *m);

/* A transformer's bytes as alf__alloc counts them: the struct, its support
 * intervals and table (0 for NULL). */
double alf__transformer_bytes(const alf_transformer *t);
/* A binary mask's openings (SLITS, BIN_GRATING): n slits of width *a, centres
 * *c0 + i *s; 0 (and nothing written) for every other kind. */
int alf__transformer_openings(const alf_transformer *t, double *c0, double *s, double *a);
/* alf_gather_create counting `outside` bytes against d->max_bytes and naming
 * `field` in a refusal (the set's and the effect's caps are over all their
 * gathers). */
alf_result alf__gather_create(const alf_gather_desc *d, double outside, const char *field, alf_gather **out,
                              alf_error *err);
/* alf_gather_set_update with the cap d[0].max_bytes over `base` bytes (the
 * caller's structs) and the set's gathers, naming `field`. */
alf_result alf__gather_set_update(alf_gather_set *s, const alf_gather_desc *descs, int n, double base,
                                  const char *field, int *kept, int *planned, alf_error *err);
/* The set's own struct, as alf__alloc counts it. */
double alf__gather_set_bytes(void);

/* ------------------------------------------------------------ progress
 * progress.c: the caller's alf_progress hook behind the create paths. A
 * tracker counts one call's work in units of the caller's choosing (the
 * planner's: estimated seconds; a gather set's: gathers) against an
 * estimated total that may be revised; the fraction it reports is rebased
 * at each revision, so it never falls. With a NULL hook every function is
 * a few loads: nothing is timed, reported or cancelled. */
typedef struct alf__prog {
    const alf_progress *hook;   /* NULL: nothing to report, nothing cancels */
    int cancelled, calls;
    const char *stage;
    double t0, t_last;          /* clock at begin and at the last report */
    double done, total;         /* units done, and estimated in all */
    double f0, d0;              /* fraction and units done at the last revision */
    double f_last;              /* the last fraction reported */
    double unit_s;              /* estimated seconds a unit (0: unknown) */
} alf__prog;

/* Evaluations between two polls of a long loop: tens of microseconds. */
#define ALF__POLL_EVALS 4096

void alf__prog_begin(alf__prog *p, const alf_progress *hook, double unit_s);
/* The work left is now `rest` units (total = done + rest). */
void alf__prog_expect(alf__prog *p, double rest);
/* A new stage: reported at once on the first call, else as any report. */
int alf__prog_stage(alf__prog *p, const char *stage);
/* units more done; reports when ALF__PROG_INTERVAL has passed. All three
 * return 1 once the hook asked to stop (and go on returning it). */
int alf__prog_add(alf__prog *p, double units);
/* The last report, fraction 1. */
int alf__prog_end(alf__prog *p);
static inline int alf__prog_active(const alf__prog *p) { return p->hook != NULL; }

/* A nested call's hook reporting into the share [base, base + span] of
 * p's units (NULL when p has none, so that the nested call runs bare). */
typedef struct alf__share {
    alf_progress hook;
    alf__prog *parent;
    double base, span, t0;
} alf__share;
const alf_progress *alf__share_begin(alf__share *s, alf__prog *parent, double base, double span);

/* An OpenMP loop over count independent nodes (dynamic, chunk at a time)
 * that reports and cancels: node(ctx, q, w) computes node q and reports
 * its work through alf__worker_add(w, units) as it goes; the calling
 * thread (the team's master) reports to p, the others only see whether to
 * stop; after its last node the master reports until the others finish.
 * A node returning 1, or a cancel, stops the nodes not yet begun.
 * Returns 1 if stopped. p->done ends at its start plus the units added. */
typedef struct alf__worker alf__worker;
typedef int (*alf__node_fn)(void *ctx, long q, alf__worker *w);
int alf__prog_parallel(alf__prog *p, long count, long chunk, alf__node_fn node, void *ctx);
/* units of the node's work done (w NULL: nothing); 1: stop now. */
int alf__worker_add(alf__worker *w, double units);
/* A hook for a nested call that makes a node: the master's counts its
 * fraction as that of `units` (then alf__worker_add(w, units) when it
 * returns), the others' only poll; NULL when p has no hook. */
const alf_progress *alf__worker_hook(alf__worker *w, double units);
/* Threads an OpenMP loop started here would run on. */
int alf__team_size(void);
/* Cores `threads` busy threads get on this machine as loaded now: each of
 * the load average's runnable threads and ours a share of the processors,
 * at most a whole one. For estimates only. */
double alf__cores(int threads);

/* Seconds one evaluation of t takes on this machine: the least of a few
 * timed runs over its support and |theta| <= th; 0 for no support. */
double alf__eval_seconds(const alf_transformer *t, double th);

/* Catmull-Rom weights for fraction f in [0, 1) over nodes -1, 0, 1, 2. */
static inline void alf__cr_weights(double f, double w[4])
{
    double f2 = f * f, f3 = f2 * f;
    w[0] = 0.5 * (-f3 + 2.0 * f2 - f);
    w[1] = 0.5 * (3.0 * f3 - 5.0 * f2 + 2.0);
    w[2] = 0.5 * (-3.0 * f3 + 4.0 * f2 + f);
    w[3] = 0.5 * (f3 - f2);
}
#endif
