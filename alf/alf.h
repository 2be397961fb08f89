/* alf.h - Augmented Light Field optics: transformers, gather, sampling planner,
 * spectrum and Fourier-optics reference. No SDL, no engine.
 *
 * Manual
 * ------
 * Units: SI metres and radians everywhere in this API (the programs take mm
 * and nm on their command lines and convert). Paraxial angles theta = dx/dz.
 *
 * An occluder is a thin plane with a pose (origin, in-plane axes u and v,
 * light travelling along n = u x v) and a separable transmittance
 * t(x, y) = tx(x) ty(y). Each factor is an alf_transformer: the Wigner
 * distribution T(x, theta) of Eq. 3 in ../shared/design/physics.md, either in
 * closed form (slits, pinholes, gratings, lens) or tabulated from samples of
 * t(x) (alf_transformer_create_sampled). A transformer is built for one
 * wavelength.
 *
 * An alf_gather binds an occluder, a source, a wavelength, a method and the
 * receivers' bounding box. At creation the sampling planner chooses samples
 * per axis (and table sizes for ALF_METHOD_TABLE) from that box; what it
 * chose, and why, is data in the alf_plan of alf_gather_get_plan() (its
 * `reason` says the same in prose, for people). Evaluation is then read-only.
 *
 * Usage: Young's slits, irradiance on a screen 1 m away.
 *
 *     alf_gather_desc d = {0};   // method 0: ALF_METHOD_AUTO, the planner's
 *     d.occ = (alf_occluder){.u = {1, 0, 0}, .v = {0, 1, 0},
 *         .x = {.kind = ALF_TX_SLITS, .width = 35e-6, .count = 2, .separation = 0.2e-3},
 *         .y = {.kind = ALF_TX_SLITS, .width = 35e-6}};
 *     d.src = (alf_source){.kind = ALF_SOURCE_PLANE, .dir = {0, 0, 1}};
 *     d.lambda = 550e-9;
 *     d.receivers = (alf_box){{-0.01, -0.01, 1.0}, {0.01, 0.01, 1.0}};
 *     alf_gather *g;
 *     alf_error err;
 *     if (alf_gather_create(&d, &g, &err)) return fprintf(stderr, "%s\n", err.msg), 1;
 *     double I = alf_gather_irradiance_local(g, 1e-3, 0.0, 1.0);   // X = 1 mm
 *     alf_gather_destroy(g);
 *
 * Build: cc app.c -lalf -lfftw3 -lm -fopenmp, or after `make install`
 * (#include <alf/alf.h>) cc app.c $(pkg-config --cflags --libs alf).
 *
 * Irradiance is relative to the illumination's irradiance at the occluder:
 * 1 everywhere for a plane wave and no occluder; (zs/(zs+Z))^2 for a point
 * source zs before the occluder.
 *
 * Ownership: *_create returns an object the caller owns and frees with the
 * matching *_destroy (NULL is accepted). Pointers passed in descs are borrowed
 * for the duration of the call only; objects copy what they keep. Pointers an
 * accessor returns stay owned by the object and valid until it is destroyed.
 *
 * Errors: functions that can fail return alf_result and, when err is not
 * NULL, fill err->msg with a sentence naming the bad parameter and its value;
 * a NULL pointer where an object or a result is needed is ALF_ERR_PARAM.
 * ALF_ERR_CANCELLED is no error of the input: a progress hook said stop.
 * Accessors and evaluations that cannot return a code take a NULL object as
 * an empty one and return 0 (or NULL). There is no global error state.
 *
 * Domain: every length a desc holds is in metres, a length that must be
 * positive (a wavelength; a width, separation, pitch or focal length; a
 * receiver's Z; a point source's distance before the occluder) in
 * [ALF_LENGTH_MIN, ALF_LENGTH_MAX], every coordinate (an origin, a position,
 * a centre, a receiver's X and Y) within +-ALF_LENGTH_MAX, and a plane wave
 * no nearer grazing the occluder than n . dir / |dir| = ALF_GRAZING_MIN.
 * Inside it the model's phases and weights stay far from the range of
 * double, so whatever a desc inside it asks (forced samples, any
 * tolerance), the numbers are finite; outside it a create refuses with
 * ALF_ERR_PARAM naming the value (tests/test_extremes.c drives both ends).
 *
 * Names: module_object_verb. An accessor that returns or fills a view of an
 * object's state is _get_ (alf_gather_get_plan, alf_effect_get_info, as
 * eng_raster_get_stats and eng_accum_get_status in the engine); a function
 * of a transformer's inputs is named by what it computes
 * (alf_transformer_span, alf_transformer_support).
 *
 * Threading: no function here keeps global state of its own (FFTW's
 * planner, below, is the exception), and each entry says whether it is
 * thread-safe (peers.h says the same of its own):
 *   - "Thread-safe": any number of threads may call it at once, on the same
 *     objects (it only reads them) - every evaluation of a gather or a
 *     transformer, every accessor, the Fourier-optics reference.
 *   - "Thread-safe on distinct ...": it writes its object or result, so two
 *     threads must not pass the same one (creation, alf_box_settle, the
 *     colour conversions' outputs).
 *   - A destroy must not run while another thread still uses the object.
 *   - alf_transformer_create_sampled is NOT thread-safe: it calls FFTW's
 *     planner (fftw_plan_dft_1d, fftw_destroy_plan), which is not. Do not
 *     create sampled transformers from several threads at once, nor while
 *     other code plans FFTW (alf_asm_create/destroy of peers.h, or yours).
 * OpenMP runs inside alf_gather_create (a parallel loop over the nodes of
 * each X x 1/Z table and of each far-field table) and alf_spectrum_choose
 * (a parallel loop over wavelengths, each creating gathers); nothing else
 * here starts threads. Called from inside a parallel region, these nested
 * loops run on the calling thread unless nesting is enabled. Results never
 * depend on the number of threads: each value is computed by one thread.
 *
 * Progress and cancellation: planning can take long (the planner's probes
 * and tables grow as 1/tol; `--tol 1e-12` on Young's slits is days). A
 * desc's `progress` (alf_progress, below) is called from the calling
 * thread at once with the planner's estimate of the time it will take,
 * then about every 0.05 s with the fraction done, and can cancel: the call
 * then returns ALF_ERR_CANCELLED, *out NULL, nothing leaked, nothing kept
 * half-changed. It is borrowed, takes no part in the plan (alf_gather_set
 * and alf_effect_update compare descs without it) and changes no value:
 * with or without it, for any number of threads, a gather is the same to
 * the bit. Its workers poll a flag in OpenMP loops; only the calling
 * thread calls the hook.
 */
#ifndef ALF_H
#define ALF_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---------------------------------------------------------------- results */

typedef enum alf_result {
    ALF_OK = 0,
    ALF_ERR_PARAM,       /* a parameter out of range, NaN or infinite */
    ALF_ERR_GEOMETRY,    /* e.g. a receiver behind the occluder */
    ALF_ERR_ALLOC,       /* out of memory, or a table larger than allowed */
    ALF_ERR_UNSUPPORTED, /* a combination this library does not model */
    ALF_ERR_CANCELLED    /* the caller's progress hook asked to stop (alf_progress): nothing made */
} alf_result;

typedef struct alf_error {
    alf_result code;
    char msg[256];
} alf_error;

/* A static string for r ("ok", "invalid parameter", ...). Thread-safe. */
const char *alf_result_str(alf_result r);

/* ---------------------------------------------------------------- progress */

/* A progress and cancellation hook for long work: the planner's probes and
 * tables in alf_gather_create, the gathers an alf_gather_set_update or an
 * effect's plan makes, the colour test of alf_spectrum_choose.
 * fn(user, fraction, eta_s, stage) is called from the thread that made the
 * call (never from a worker, never two at once): first at once with
 * fraction 0 and the cost model's estimate, then about every 0.05 s of
 * work, last with fraction exactly 1 on success.
 * fraction: of the whole call's work, non-decreasing. eta_s: estimated
 * seconds left, from the planner's sample counts and table sizes (known
 * before it fills them; revised as the probes add samples and once a
 * table is sized), the speed of this machine's evaluations, measured, and
 * the cores free under its load average; after half a second the speed
 * seen; negative while unknown. A call with nothing to plan (an effect
 * plan that is dark, or kept whole) may not call it. stage: a static
 * string, "probing samples", "far-field table", "X x 1/Z table" (a
 * gather), "planning" (a set), "colour test".
 * A non-zero return cancels: the call returns ALF_ERR_CANCELLED as soon as
 * its workers have seen it (every 4096 evaluations; the colour test's
 * between two gather sums), frees what it made and leaves its *out as on
 * any error. A hook never changes a result: every value is computed the
 * same with it, without it and for any number of threads. Borrowed for
 * the call (alf_effect_desc.progress: see there). */
typedef struct alf_progress {
    int (*fn)(void *user, double fraction, double eta_s, const char *stage);
    void *user;
} alf_progress;

/* The domain above: lengths in metres, and the smallest cosine between a
 * plane wave and the occluder's normal. From a picometre to a million
 * kilometres, the largest phase a gather forms, about L^2 / (lambda Z) =
 * (2e12)^2 / 1e-24 = 4e48 rad, and its largest weights stay far below
 * double's 1.8e308; a grazing plane wave's tilt (1 / ALF_GRAZING_MIN at
 * most) adds as little. */
#define ALF_LENGTH_MIN 1e-12
#define ALF_LENGTH_MAX 1e12
#define ALF_GRAZING_MIN 1e-12

/* ----------------------------------------------------------- transformers */

typedef enum alf_tx_kind {
    ALF_TX_OPEN = 0,      /* no occluder along this axis: T = lambda delta(theta) */
    ALF_TX_SLITS,         /* count slits of width `width`, centres `separation` apart (count 1: a rect aperture) */
    ALF_TX_PINHOLES,      /* two ideal pinholes at +-separation/2: point projectors */
    ALF_TX_SIN_GRATING,   /* rect(x/width) (1/2 + modulation/2 cos(2 pi x/pitch)) */
    ALF_TX_BIN_GRATING,   /* slits of width duty*pitch at pitch `pitch` filling a tile of width `width` */
    ALF_TX_LENS,          /* thin lens of focal length `focal` behind a rect aperture of width `width` */
    ALF_TX_SAMPLED        /* made by alf_transformer_create_sampled only */
} alf_tx_kind;

/* count 0 means 1; every other field is taken as given. */
typedef struct alf_tx_desc {
    alf_tx_kind kind;
    double width;       /* m */
    double separation;  /* m, SLITS (count > 1) and PINHOLES */
    int count;          /* SLITS */
    double pitch;       /* m, gratings */
    double duty;        /* (0, 1], BIN_GRATING */
    double modulation;  /* [0, 1], SIN_GRATING */
    double focal;       /* m, LENS */
    double center;      /* m, offset of the whole pattern along the axis */
} alf_tx_desc;

/* A sampled transmittance: t[i] (complex, interleaved re, im) is the value on
 * the cell [x0 + i dx, x0 + (i + 1) dx). The transformer is the exact Wigner
 * distribution of that step function, tabulated at the cell centres over a
 * theta range [theta_lo, theta_hi] (what the receivers subtend, plus the
 * source's spread) with a step that resolves the narrowest lobe,
 * lambda / (2 n dx), `margin` times (0: 8). */
typedef struct alf_sampled_desc {
    const double *t;    /* 2 n doubles: re, im; borrowed */
    int n;
    double x0, dx;      /* m */
    double theta_lo, theta_hi;
    double margin;
} alf_sampled_desc;

/* What a sampled transformer chose, and why. */
typedef struct alf_table_info {
    int nx, ntheta;
    double x0, dx;              /* first node and node spacing */
    double theta_lo, theta_step;
    char reason[256];
} alf_table_info;

typedef struct alf_interval { double lo, hi; } alf_interval;

/* A point term delta(x - x) * amp * cos(2 pi freq theta): evaluated directly. */
typedef struct alf_point_term { double x, amp, freq; } alf_point_term;

typedef struct alf_transformer alf_transformer;

/* A closed-form transformer for one wavelength (m). *out is NULL on an
 * error. Thread-safe on distinct out. */
alf_result alf_transformer_create(const alf_tx_desc *desc, double lambda,
                                  alf_transformer **out, alf_error *err);
/* The tabulated transformer of a sampled t (alf_sampled_desc). NOT
 * thread-safe: it plans its FFT with FFTW, whose planner is not (see
 * Threading above). */
alf_result alf_transformer_create_sampled(const alf_sampled_desc *desc, double lambda,
                                          alf_transformer **out, alf_error *err);
/* NULL accepted. Not while another thread uses t. */
void alf_transformer_destroy(alf_transformer *t);

/* Distributed part T(x, theta) (units of length); point terms excluded.
 * NULL t: 0. Thread-safe. */
double alf_transformer_eval(const alf_transformer *t, double x, double theta);
/* NULL t: ALF_TX_OPEN. Thread-safe. */
alf_tx_kind alf_transformer_kind(const alf_transformer *t);
/* Disjoint sorted intervals outside which the distributed part is zero: their
 * count, *iv (if iv is not NULL) pointing at them, owned by t. NULL t: 0 and
 * *iv = NULL. Thread-safe. */
int alf_transformer_support(const alf_transformer *t, const alf_interval **iv);
/* The point terms, the same way. Thread-safe. */
int alf_transformer_points(const alf_transformer *t, const alf_point_term **pt);
/* Fills info for ALF_TX_SAMPLED; ALF_ERR_PARAM for other kinds or a NULL
 * argument. Thread-safe. */
alf_result alf_transformer_get_table_info(const alf_transformer *t, alf_table_info *info);
/* Upper bound of the local frequency (cycles per metre) along x of
 * T(x, theta(x)) where |theta| <= theta_max and dtheta/dx = slope. NULL t: 0.
 * Thread-safe. */
double alf_transformer_local_freq(const alf_transformer *t, double theta_max, double slope);
/* Span of the whole pattern (m): distance between the outermost edges.
 * NULL t: 0. Thread-safe. */
double alf_transformer_span(const alf_transformer *t);

/* ---------------------------------------------------------------- sources */

typedef enum alf_source_kind { ALF_SOURCE_PLANE = 0, ALF_SOURCE_POINT } alf_source_kind;

typedef struct alf_source {
    alf_source_kind kind;
    double dir[3];   /* PLANE: propagation direction (world), need not be unit */
    double pos[3];   /* POINT: position (world) */
} alf_source;

/* ---------------------------------------------------------------- gather */

/* How a gather evaluates. 0 is the planner's choice, so that a zeroed desc
 * never runs the O(M^2) loop. */
typedef enum alf_method {
    ALF_METHOD_AUTO = 0,    /* the planner's choice: runs as TABLE, which already uses direct sums on an
                               axis whose table is over the cap or dearer than its receivers, and the
                               far field where that applies; alf_plan.method says TABLE */
    ALF_METHOD_BRUTE,       /* the paper's 2D loop over all occluder samples, O(Mx My) a receiver */
    ALF_METHOD_SEPARABLE,   /* Ix(X, Z) Iy(Y, Z), each an O(M) sum (or the far field's table) */
    ALF_METHOD_TABLE        /* Ix, Iy tabulated over the receivers' X, Y and Z (or the far field's table) */
} alf_method;

/* "auto", "brute", "separable", "table"; "?" for a value out of range.
 * Thread-safe. */
const char *alf_method_name(alf_method m);
/* Parses "auto", "brute", "separable", "table"; returns -1 if unknown or NULL.
 * Thread-safe. */
int alf_method_parse(const char *s);

/* The geometry of the rays a gather sums (physics.md section 9, "Exact
 * rays"). 0 is the paraxial model of the paper: tangents as angles, 1/Z
 * weights, the Fresnel integrals' physics. EXACT gives every ray its exact
 * geometry: the transformer's angle argument is the difference of the
 * direction cosines of the outgoing ray (X - x)/r and the incident one at x
 * (a plane wave's own direction cosines; a point source's ray (x - xs)/rho),
 * the weight 1/(lambda Z)^2 becomes Z^2/(lambda^2 r^4) times the incident
 * intensity at x relative to the origin's, (rho0/rho)^2: Rayleigh-Sommerfeld
 * in the Wigner form, with the O(s^3) term of the path difference of two
 * points s apart (alf_plan.exact_bound) and the amplitude's O(s^2) term
 * corrected to first order through T's theta derivatives. Its value is the intensity
 * |U|^2 relative to the incident wave's at the origin, which in the beam is
 * the paraxial model's value (the irradiance on planes parallel to the
 * occluder in units of the occluder plane's), so alf_gather_surface_factor
 * serves both. For now EXACT runs only as the brute method (an O(Mx My) sum
 * a receiver, no tables, no far field) over distributed parts (no open axis,
 * no pinholes): the planner's exact separable path is still to come
 * (issue 12). */
typedef enum alf_model { ALF_MODEL_PARAXIAL = 0, ALF_MODEL_EXACT, ALF_MODEL_AUTO } alf_model;
/* AUTO: the planner chooses. It samples to half of tol, and keeps the
 * paraxial model where its bound against Rayleigh-Sommerfeld
 * (alf_plan.paraxial_error) is within the other half; else it takes EXACT
 * (as the brute method, whatever desc.method asks) where EXACT applies (no
 * open axis, no pinholes) and its O(M_x M_y) sum over desc.receiver_count
 * receivers stays under ~5e7 sample evaluations (alf_plan.auto_exact_work,
 * ~35 s; receiver_count 0, an unknown count, never takes EXACT), and
 * otherwise stays paraxial with beyond_paraxial set.
 * alf_plan.model is the model chosen, alf_plan.model_requested AUTO, and
 * the reason says which and why. */
/* "paraxial", "exact", "auto"; "?" out of range. Thread-safe. */
const char *alf_model_name(alf_model m);
/* A bound relative to peak at or past this says nothing (the error could
 * reach the peak itself): alf_plan.paraxial_error takes it where the
 * derived bound is 1 or more of the paraxial peak. */
#define ALF_NO_BOUND 1e6
/* An error bound relative to peak as people read it: "%.2g of peak", or
 * "none (the error could reach the peak)" at ALF_NO_BOUND and past it.
 * Writes at most n bytes into buf (n >= 1) and returns buf. Thread-safe. */
char *alf_bound_text(double bound, char *buf, size_t n);

typedef struct alf_occluder {
    double origin[3];
    double u[3], v[3];      /* in-plane axes, orthonormal; n = u x v */
    alf_tx_desc x, y;       /* the separable factors */
} alf_occluder;

/* The occluder's orthonormal frame: u normalised, v made orthogonal to it,
 * n = u x v (the way light travels through it). Thread-safe on distinct
 * u, v, n. */
alf_result alf_occluder_frame(const alf_occluder *occ, double u[3], double v[3], double n[3], alf_error *err);

/* Axis-aligned box in the occluder frame (X, Y, Z), Z > 0 downstream. */
typedef struct alf_box { double lo[3], hi[3]; } alf_box;

/* Pads a receivers box (occluder frame, lo[2] > 0) by an eighth of its
 * extent plus 1% of its distance per axis, Z kept above half of lo, and
 * snaps it outward to a grid of a power of two near an eighth of the extent
 * (a quarter of lo for Z): receivers that move a little give the same box,
 * so a plan made for the box before still serves (a renderer can keep it, and
 * the result does not depend on whether it did). A box inside the domain
 * (see Domain above) stays inside it. NULL: nothing. Thread-safe
 * on distinct boxes. */
void alf_box_settle(alf_box *b);

/* The smallest tolerance a gather takes: below it double precision cannot
 * deliver, and the planner's counts overflow. */
#define ALF_TOL_MIN 1e-15
/* The wavelengths a gather takes, m (gamma rays to microwaves). */
#define ALF_LAMBDA_MIN 1e-12
#define ALF_LAMBDA_MAX 1.0

typedef struct alf_gather_desc {
    alf_occluder occ;
    alf_source src;
    double lambda;          /* m, in [ALF_LAMBDA_MIN, ALF_LAMBDA_MAX] */
    alf_method method;      /* 0 (ALF_METHOD_AUTO): the planner's */
    int samples;            /* per axis, forced; 0: the planner's choice */
    double tol;             /* target error relative to peak; 0: 1e-4; else in [ALF_TOL_MIN, 1) */
    alf_box receivers;      /* where irradiance will be asked for */
    const alf_transformer *tx, *ty;  /* optional, borrowed: use these instead of occ.x, occ.y */
    int levels;             /* progressive levels, 0 or 1: none; at most 8 (samples rounded up to 3^(levels-1)) */
    double theta_max[2];    /* per axis, largest |theta2 - theta1| any receiver needs, if known
                               (0: from the box's corners, which overestimate tilted beams) */
    long receiver_count;    /* how many receivers will be asked, if known (0: unknown): a table
                               costing more than their direct gathers is not built (unknown: a
                               separable gather spends on a far-field table at most 8192 receivers'
                               gathers, 8192 nodes; closed-form nodes - lens, slits, gratings -
                               cost one evaluation) */
    alf_model model;        /* 0 (ALF_MODEL_PARAXIAL): the paper's; ALF_MODEL_EXACT: exact rays (needs
                               method ALF_METHOD_BRUTE) */
    int far_field;          /* Fraunhofer shortcut per axis (see alf_axis_plan.far_field):
                               0: the planner's choice, 1: forced (even past its bound; the
                               plan says so), -1: never */
    const alf_progress *progress; /* optional, borrowed: progress and cancellation (alf_progress);
                               not part of the plan: alf_gather_set_update compares descs
                               without it, and the gather is the same with or without it */
    double max_bytes;       /* memory cap in bytes (Memory, below); 0: alf_memory_default(), half the
                               machine's physical memory read at run time; INFINITY: none. Not part
                               of the plan either: a gather that fits is the same under any cap */
} alf_gather_desc;

/* How an axis's X x 1/Z table was decided (alf_axis_plan.table). */
typedef enum alf_table_status {
    ALF_TABLE_NOT_ASKED = 0,  /* the method run is BRUTE or SEPARABLE: no table considered */
    ALF_TABLE_BUILT,          /* built, table_n x table_nz nodes, read by Catmull-Rom */
    ALF_TABLE_OPEN,           /* nothing to tabulate (an open axis: no distributed part and no point
                                 terms): the factor is exact */
    ALF_TABLE_OVER_CAP,       /* table_need_n x table_need_nz is over the node cap (4M = 4 * 1024 * 1024
                                 nodes an axis): direct sums used */
    ALF_TABLE_DEARER,         /* more nodes than receiver_count receivers (a node costs one receiver's
                                 gather): direct sums used */
    ALF_TABLE_FAR_FIELD       /* the axis uses the far field instead (far is TAKEN or FORCED_BEYOND) */
} alf_table_status;

/* Whether an axis uses the far-field shortcut (alf_axis_plan.far); why not
 * is in alf_axis_plan.far_why. */
typedef enum alf_far_status {
    ALF_FAR_NOT_APPLICABLE = 0, /* not for this gather or axis: brute method, levels, point source,
                                   no distributed part, or desc.far_field = -1 */
    ALF_FAR_DECLINED,           /* weighed and not used: its bound > tol/4 (or unknown), its table
                                   over the cap (forced or not), or dearer than the alternative */
    ALF_FAR_TAKEN,              /* used, within its range: bound <= tol/4, or forced and bound
                                   <= max(tol, 1e-3) */
    ALF_FAR_FORCED_BEYOND       /* used because forced (desc.far_field = 1) although its bound
                                   > max(tol, 1e-3); alf_plan.far_field_beyond is set */
} alf_far_status;

/* Why an axis does not use the far field; ALF_FAR_WHY_NONE where it does. */
typedef enum alf_far_why {
    ALF_FAR_WHY_NONE = 0,
    /* NOT_APPLICABLE, in the order the planner tests them (the first that holds): */
    ALF_FAR_WHY_NO_DISTRIBUTED,   /* no distributed part to tabulate (open axis, pinholes) */
    ALF_FAR_WHY_OFF,              /* desc.far_field < 0 */
    ALF_FAR_WHY_BRUTE,            /* the brute method: the paper's loop, kept as the reference */
    ALF_FAR_WHY_LEVELS,           /* progressive levels (desc.levels > 1) */
    ALF_FAR_WHY_POINT_SOURCE,     /* a point source: the shortcut is for plane waves */
    /* DECLINED, by its error (never when forced): */
    ALF_FAR_WHY_BOUND,            /* far_field_error > tol/4 */
    ALF_FAR_WHY_BOUND_UNKNOWN,    /* t is not known to the planner (far_field_error INFINITY) */
    ALF_FAR_WHY_BOUND_AT_PEAK,    /* within tol/4 relative to M0^2 = (Int |t|)^2, but > tol/4 relative
                                     to the peak of P over the receivers, which the table (built, then
                                     dropped) showed: receivers off the beam */
    /* DECLINED, by its cost (far_nodes; all but OVER_CAP only when not forced): */
    ALF_FAR_WHY_OVER_CAP,         /* far_nodes over the node cap (4M) */
    ALF_FAR_WHY_DEARER,           /* its nodes cost more than receiver_count receivers' gathers */
    ALF_FAR_WHY_DEARER_UNCOUNTED, /* separable, receiver_count 0: more than 8192 receivers' gathers */
    ALF_FAR_WHY_TABLE_CHEAPER     /* TABLE: the X x 1/Z table (table_need_n x table_need_nz) costs no more */
} alf_far_why;

/* The planner's choice for one axis. */
typedef struct alf_axis_plan {
    int samples;            /* occluder samples used along this axis */
    int nyquist;            /* minimum the criterion asks for */
    double fmax;            /* estimated local frequency, cycles per metre */
    int intervals;          /* support intervals sampled */
    int points;             /* point terms evaluated directly */
    double probe_error;     /* the rule's error relative to peak (planner's count): with gauss_order, its a-priori
                               bound, which holds at every receiver of the box; else estimated at probe receivers */
    int gauss_order;        /* the rule: 0 the midpoint rule over the support's intervals (forced counts,
                               progressive levels, transformers the planner does not know); n: Gauss-Legendre,
                               n nodes a panel, on `pieces` pieces of the support cut where T has kinks */
    int pieces;             /* the Gauss rule's pieces (0 with the midpoint rule) */
    double tol;             /* this axis's share of alf_plan.tol: all of it where the other axis is open (exact),
                               else half (I = Ix Iy errs by the sum); the rule takes half of it, the X x 1/Z
                               table's interpolation or the far field the other half */
    alf_table_status table; /* the X x 1/Z table's fate (NOT_ASKED unless the method is TABLE) */
    int table_n, table_nz;  /* nodes read at evaluation: the X x 1/Z table's along X (or Y) and along
                               1/Z (table BUILT); the far field's along theta, and 1 (far TAKEN or
                               FORCED_BEYOND); else 0 */
    long table_need_n, table_need_nz; /* the X x 1/Z table the planner sized, built or not (the sizes
                               OVER_CAP, DEARER and FAR_WHY_TABLE_CHEAPER compare); 0 where none was sized */
    /* Far field (Fraunhofer): with a plane wave at theta0, Ix = P((X - c)/Z - theta0) / (lambda Z),
     * P(theta) = Int T(x, theta) dx (the power spectrum of t) tabulated once over the receivers'
     * angles, O(1) a receiver. Chosen where far_field_error <= tol/4, for the separable and
     * table methods (never brute), one level, plane waves, axes with a distributed part.
     * Slits and gratings fill P in closed form (their power spectrum, exact: far_closed_form),
     * other transformers by the midpoint sum over the axis's samples.
     * Behind a lens (where it bounds lower) the lens's chirp cancels against propagation's:
     * P is the bare aperture's a^2 sinc^2(a theta/lambda), 1/Z becomes 1/Z - 1/f, and at the
     * focal plane Z = f it is exact (bound 0): far_lens_form. */
    alf_far_status far;
    alf_far_why far_why;
    int far_field;          /* 1: this axis uses it (far is TAKEN or FORCED_BEYOND) */
    int far_closed_form;    /* 1: P's nodes are (or would be) filled in closed form - the lens's aperture,
                               or slits' and gratings' power spectrum - one evaluation a node; 0: summed
                               over the samples, a receiver's gather a node. Set wherever far_field_error
                               is computed (not for far_why NO_DISTRIBUTED, nor a point source), else 0 */
    int far_lens_form;      /* 1: the lens's aperture form at 1/Z - 1/f bounds lower and is used
                               (fresnel_number and far_field_error are its); set like far_closed_form */
    double far_nodes;       /* nodes P's table needs over the receivers' angles (2 guards each end), sized
                               once the bound passed or the shortcut was forced (the cost decisions weigh
                               it); else 0 */
    double far_theta_lo, far_theta_hi; /* rad: the receivers' range of theta (the box's corners within
                               desc.theta_max) that P's table covers; set with far_nodes */
    double fresnel_number;  /* N_F = (D/2)^2 / (lambda Zmin), D the pattern's span about its centre c;
                               a lens's aperture form: (D/2)^2 max |1/Z - 1/f| / lambda over the box.
                               0 where there is no distributed part */
    double far_field_error; /* bound on the shortcut's error at the worst Z, relative to the peak over the
                               receivers (plane waves; INFINITY where t is not known to the planner,
                               a sampled or borrowed transformer; 0 for a point source or no
                               distributed part, where it is not computed) */
} alf_axis_plan;

typedef struct alf_plan {
    alf_axis_plan x, y;
    alf_method method;      /* the method the gather runs: desc.method, AUTO resolved to TABLE (never AUTO) */
    alf_method requested;   /* desc.method as given (may be AUTO) */
    double tol;             /* the target used: desc.tol, or 1e-4 where that is 0 */
    int samples_forced;     /* 1: desc.samples fixed the counts (undersampled says whether below the
                               criterion); 0: the planner's, Nyquist x margin checked at probe receivers */
    int undersampled;       /* a forced sample count below the criterion */
    int far_field_forced;   /* desc.far_field > 0: the shortcut wherever it applies, its bound aside
                               (the cap on its table still holds) */
    int point_source;       /* lit by a point source: no far field (fresnel_number still set) */
    long receiver_count;    /* desc.receiver_count (0: unknown), what table costs were weighed against */
    double max_angle;       /* rad, largest receiver angle from the occluder's axis */
    double paraxial_limit;  /* rad, angle beyond which the paraxial model errs more than max(tol, 1e-3) */
    double paraxial_error;  /* bound on the paraxial model's error against Rayleigh-Sommerfeld over the
                               receivers, /peak: derived from the integrands (paraxial_derived 1: slits,
                               rects and binary gratings, any source), else the angle model's estimate */
    int paraxial_derived;   /* 1: paraxial_error is the derived bound (alf/paraxial.c) */
    int beyond_paraxial;    /* paraxial_error > max(tol, 1e-3); with AUTO also > auto_paraxial_tol where
                               the paraxial model stayed (exact rays did not apply or passed their cap) */
    alf_model model;        /* the model the gather runs: desc.model, AUTO resolved (never AUTO) */
    alf_model model_requested; /* desc.model as given (may be AUTO) */
    double auto_paraxial_tol; /* AUTO: the share of tol the paraxial bound had to meet (0 otherwise) */
    double auto_exact_work;   /* AUTO: the exact model's brute sum, sample evaluations over all receivers
                                 (desc.receiver_count, 1 where 0); past the cap (~35 s) paraxial stays */
    double exact_bound;     /* EXACT: bound on the phase (rad) of the O(s^3) term of the path difference,
                               k s^3 |d3r/ds3| / 24 over the occluder's pairs and the receivers, which the
                               model corrects to first order: what it drops is about its square over 2, and
                               O(s^4) terms (0 for the paraxial model, which keeps only quadratic terms) */
    int exact_beyond;       /* EXACT: exact_bound^2 / 2, a loose bound on what its first-order correction
                               leaves (measured 25 to 4000 times under it where tests/test_auto compares),
                               is over the model's share of tol (AUTO) or max(tol, 1e-3) (asked by name):
                               tol is not promised there; every miss test_auto's wide scan found was flagged */
    int far_field_beyond;   /* a forced far field whose far_field_error > max(tol, 1e-3) (an axis's far
                               is ALF_FAR_FORCED_BEYOND) */
    double bytes;           /* the most the gather holds at once while it is made (more than it keeps:
                               a far-field table built and dropped, the intervals, the Gauss rule's kinks
                               and pieces, and earlier Gauss passes' samples count while they are held):
                               its structs, transformers, samples, far-field and X x 1/Z tables and
                               planning scratch, each sized before it is allocated (Memory, below) */
    double max_bytes;       /* the cap it was made under (desc.max_bytes, 0 resolved) */
    char reason[1024];      /* one line of prose, written from the fields above: what was chosen and why.
                               For people; test the fields */
} alf_plan;

typedef struct alf_gather alf_gather;

/* Memory. The planner sizes every array a gather allocates before it
 * allocates it (samples per axis from the rule it chose, the far-field and
 * X x 1/Z tables from their node counts, the transformers' intervals and
 * the Gauss rule's scratch) and counts it, with malloc's rounding, against
 * desc.max_bytes; past the cap the create returns ALF_ERR_ALLOC, *out NULL,
 * nothing kept, with a message giving the estimate (what is held, what is
 * about to be allocated, and what the plan still expects: the other axis's
 * samples, the tables) and the cap in MB, naming the desc field. The cap
 * never changes a choice: a gather under it is the same to the bit as
 * without it, and alf_plan.bytes says what it took, so a create with
 * max_bytes = plan.bytes succeeds and one byte less refuses.
 * Half the machine's physical memory (sysconf _SC_PHYS_PAGES times
 * _SC_PAGE_SIZE, over 2), read at each call; 4 GiB where the system does
 * not say. The default cap of every desc here and of the programs'
 * --max-memory. Thread-safe. */
double alf_memory_default(void);

/* Plans and builds a gather (tables included: the expensive part). *out is
 * NULL on an error. Thread-safe on distinct out (alf_spectrum_choose creates
 * gathers from several threads at once); runs OpenMP loops over table nodes. */
alf_result alf_gather_create(const alf_gather_desc *desc, alf_gather **out, alf_error *err);
/* NULL accepted. Not while another thread uses g. */
void alf_gather_destroy(alf_gather *g);
/* The plan, owned by g (NULL for a NULL g). Thread-safe. */
const alf_plan *alf_gather_get_plan(const alf_gather *g);

/* Irradiance at a point in the occluder frame; 0 for Z <= 0 or a NULL g.
 * Thread-safe. */
double alf_gather_irradiance_local(const alf_gather *g, double X, double Y, double Z);
/* The same at a world position; 0 for a NULL g or pos. Thread-safe. */
double alf_gather_irradiance(const alf_gather *g, const double pos[3]);
/* Checked: rejects NaN and Z <= 0 (receiver behind the occluder), and a NULL
 * g or out. Thread-safe on distinct out. */
alf_result alf_gather_eval_local(const alf_gather *g, double X, double Y, double Z,
                                 double *out, alf_error *err);
/* World point -> occluder frame; (0, 0, 0) for a NULL g or pos, nothing for
 * a NULL local. Thread-safe on distinct local. */
void alf_gather_to_local(const alf_gather *g, const double pos[3], double local[3]);
/* Flatland factors: Ix(X, Z) and Iy(Y, Z), so that I = Ix Iy (axis 0: x,
 * else y); 0 for a NULL g. Thread-safe. */
double alf_gather_axis(const alf_gather *g, int axis, double X, double Z);

/* Progressive refinement, per axis. The distributed samples fall into
 * levels 0 .. levels-1; level 0 is a coarse midpoint grid, each next level
 * refines every cell by 3. A caller accumulates acc += alf_gather_axis_level
 * for levels 0, 1, ... k-1 in that order (in double) and the point terms once;
 * alf_gather_axis_partial(k, acc, points) is then the midpoint-rule gather on
 * the level-(k-1) grid, and for k = levels it equals alf_gather_axis to the
 * bit (separable method). All five return 0 for a NULL g. Thread-safe like
 * every evaluation. */
int alf_gather_levels(const alf_gather *g);
int alf_gather_level_samples(const alf_gather *g, int axis, int level);
double alf_gather_axis_level(const alf_gather *g, int axis, int level, double X, double Z);
double alf_gather_axis_points(const alf_gather *g, int axis, double X, double Z);
double alf_gather_axis_partial(const alf_gather *g, int axis, int levels_done, double acc, double points, double Z);

/* Samples per axis that the criterion of physics.md section 5 asks for; 0
 * for a NULL t. Thread-safe. */
int alf_plan_samples(const alf_transformer *t, double lambda, double fmax, double margin);
/* The planner's model of the paraxial model's error against
 * Rayleigh-Sommerfeld, relative to peak, for an occluder of span D whose
 * narrowest opening is `feature` (0: none), at `angle` (rad) between the
 * receiver and the occluder, of which `outside` lies outside the geometric
 * beam (in the far zone both are the receiver's angle); and its inverse, the
 * far-zone limit angle for a tolerance. Thread-safe. */
double alf_paraxial_error_model(double span, double feature, double lambda, double angle, double outside);
double alf_paraxial_limit(double span, double feature, double lambda, double tol);
/* Narrowest opening of a transformer's pattern (m), 0 if none or t is NULL.
 * Thread-safe. */
double alf_transformer_feature(const alf_transformer *t);

/* --------------------------------------------------------------- spectrum */

#define ALF_MAX_WAVELENGTHS 64

/* Wavelengths and their weights into linear sRGB; I = 1 at every wavelength
 * resolves to (1, 1, 1) (white balanced to the equal-energy source). */
typedef struct alf_spectrum {
    int n;
    double lambda[ALF_MAX_WAVELENGTHS];        /* m */
    double weight[ALF_MAX_WAVELENGTHS][3];     /* linear sRGB per unit irradiance */
} alf_spectrum;

/* n == 1: one wavelength lo_nm (hi_nm ignored), grey weights.
 * n > 1: n wavelengths at the centres of equal bins over [lo_nm, hi_nm].
 * A NULL s is ALF_ERR_PARAM. Thread-safe on distinct s. */
alf_result alf_spectrum_make(alf_spectrum *s, int n, double lo_nm, double hi_nm, alf_error *err);
/* rgb = sum_i weight[i] irradiance[i] (s->n irradiances). The colour
 * functions here take no NULL: every array must be given. Thread-safe on
 * distinct rgb. */
void alf_spectrum_resolve(const alf_spectrum *s, const double *irradiance, double rgb[3]);
/* CIE 1931 2-degree colour matching functions, Wyman-Sloan-Shirley fit.
 * Thread-safe on distinct xyz. */
void alf_cie_xyz(double lambda_nm, double xyz[3]);
/* CIE XYZ <-> linear sRGB (D65). Thread-safe on distinct outputs. */
void alf_xyz_to_linear_srgb(const double xyz[3], double rgb[3]);
void alf_linear_srgb_to_xyz(const double rgb[3], double xyz[3]);
/* sRGB transfer curve, linear [0, 1] -> encoded [0, 1]. Thread-safe. */
double alf_srgb_encode(double linear);
/* CIE 1976 L*a*b* colour difference of two linear sRGB colours (D65 white).
 * Thread-safe. */
double alf_delta_e76(const double rgb_a[3], const double rgb_b[3]);

/* How many wavelengths white light needs at some receivers: the colour
 * convergence test of physics.md section 7. Each count tried (tried[],
 * ascending from 3) renders probe receivers with the separable gather at
 * every wavelength of alf_spectrum_make(count, lo_nm, hi_nm) and is compared
 * with alf_spectrum_make(reference_n = 31, ...) by CIE76 Delta E, every
 * colour scaled by the reference's brightest channel over the probes (as
 * auto exposure scales a frame) and clamped below at 0. The choice is the
 * smallest count whose worst Delta E is <= max_delta_e; when none below 31
 * is, 31, and the reason also gives 31 against 61. Counts that cannot be
 * white-balanced over the range are skipped and named in the reason.
 * Probes: a grid over the box at its nearest, middle and farthest Z (once if
 * they coincide), 4 points per finest fringe period lambda Z / span along X
 * and Y (the shortest wavelength, the nearest Z), 17 to 513 points per axis,
 * odd, ends included; a capped axis is said in the reason (coarser probes
 * miss the worst colours: at 2 a period Young's 7-count Delta E reads 30 %
 * low). */
typedef struct alf_spectrum_choice {
    int n;                          /* the count chosen */
    int reference_n;                /* 31 */
    int ntried;
    int tried[12];                  /* counts tested, ascending */
    double delta_e[12];             /* worst CIE76 Delta E over the probe receivers of each count against the reference */
    double delta_e_7;               /* 7 against 31, always reported (NaN if 7 cannot be white-balanced) */
    double delta_e_check;           /* when no count below 31 passes: 31 against 61 (else NaN) */
    double max_delta_e;             /* the threshold used */
    int probes;                     /* probe receivers evaluated */
    char reason[256];               /* one line: chose n because ... */
} alf_spectrum_choice;

/* d: occluder, source, receivers box, tol, samples and theta_max as for a
 * gather; d->lambda, method and levels are ignored; d->tx and d->ty must be
 * NULL (transformers are per wavelength). max_delta_e <= 0: 2.3, one
 * just-noticeable difference. On an error *out is left as it was; a NULL d
 * or out is ALF_ERR_PARAM. Costs 137 separable gathers (198 when 31 is
 * chosen), each at the probes' X and Y: Young's 200 mm screen about 1 s.
 * d->progress reports and cancels it (a gather a unit; the count checked
 * between a gather's evaluations, so a cancel waits for one whole gather
 * sum at most). Runs an OpenMP loop over wavelengths. Thread-safe on
 * distinct out. */
alf_result alf_spectrum_choose(const alf_gather_desc *d, double lo_nm, double hi_nm, double max_delta_e,
                               alf_spectrum_choice *out, alf_error *err);

/* The same colour test on any receivers: p->colours fills 3 p->n doubles,
 * the linear sRGB of each probe under spectrum s (alf_spectrum_resolve of
 * its irradiance at every wavelength of s), for s with the counts tried,
 * 31 and, when no count passes, 61. Colours are scaled by the reference's
 * brightest channel and clamped at 0 as above. A lens's sensor line, a set
 * of pixels, anything whose colour depends on the wavelength count. */
typedef alf_result (*alf_colours_fn)(void *user, const alf_spectrum *s, double *rgb, alf_error *err);
typedef struct alf_colour_probes {
    size_t n;                   /* probes */
    alf_colours_fn colours;
    void *user;                 /* passed to colours, borrowed */
    const alf_progress *progress; /* optional, borrowed: reported after each colours call, a wavelength
                                   of s a unit; a colours call that returns ALF_ERR_CANCELLED
                                   cancels too */
} alf_colour_probes;
alf_result alf_spectrum_choose_probes(const alf_colour_probes *p, double lo_nm, double hi_nm, double max_delta_e,
                                      alf_spectrum_choice *out, alf_error *err);

/* ------------------------------------------------- shared optical rules
 * One home for each rule the engine, the plugin and the bench all apply. */

/* The source as seen from the occluder frame (u, v, n of alf_occluder_frame):
 * a plane wave's tangents th0 = (d.u, d.v) / d.n, or a point source's offset
 * xs and distance zs > 0 before the plane, with th0 the slope of its ray
 * through the occluder's origin, -xs / zs. ALF_ERR_GEOMETRY when the light
 * does not travel through the occluder. Thread-safe (pure). */
typedef struct alf_source_local {
    int point;          /* 1: a point source at (xs, -zs) */
    double th0[2];      /* slope of the central ray per axis */
    double xs[2];       /* POINT: position in the occluder plane's axes, m */
    double zs;          /* POINT: distance before the occluder, m; 0 for a plane wave */
} alf_source_local;
alf_result alf_source_local_make(const alf_occluder *occ, const alf_source *src, alf_source_local *dest,
                                 alf_error *err);

/* Finest fringe frequency (cycles per metre) that intensity behind a
 * pattern of span D can hold at distance Z: D / (lambda Z), the frequency of
 * the interference between its outermost edges. Pure. */
double alf_fringe_frequency(double span, double lambda, double Z);
/* A distance at which an opening of width W is in its far zone for
 * practical purposes: 100 W^2 / lambda, Fresnel number 1/400. Pure. */
double alf_fraunhofer_distance(double width, double lambda);

/* Irradiance of a surface from a gather's value there: the factor a value of
 * g at world point p is multiplied by for a surface with normal nrm (any
 * length). The gather's value is the irradiance on a plane parallel to the
 * occluder, in units of the illumination's irradiance on the occluder
 * (physics.md section 9, "Exact rays"): a surface gets (n . d)/(n_occ . d),
 * d the direction from the occluder's origin to p (the local direction of the
 * diffracted light), n_occ the occluder's normal, n the unit normal. A
 * surface facing away from the occluder gets 0, or |factor| if two_sided (a
 * screen seen from behind); a point not behind the occluder, a zero or
 * non-finite normal, or a NULL argument gives 0. Under a beam 15 degrees off
 * the normal a floor parallel to the occluder gets 1 (the irradiance the beam
 * brings to every plane parallel to the occluder), not cos 15 deg. Thread-safe. */
double alf_gather_surface_factor(const alf_gather *g, const double p[3], const double nrm[3], int two_sided);

/* Kept gathers: the one way a plan is kept between frames. A set holds one
 * gather per slot; alf_gather_set_update makes the gathers for n descs and
 * keeps, instead of re-planning, any gather whose desc equals byte for byte
 * one the set made before (build descs from zeroed structs: padding is
 * compared; `progress` and `max_bytes` are not: they are no part of a plan), so what it returns
 * is what a fresh set would make. descs[0].progress reports the whole
 * update, a gather made a share (the others' hooks are not called), and
 * descs[0].max_bytes caps the set's gathers together (the set and every
 * gather it returns, kept or made; the gathers it drops are freed only
 * after, so an update that replaces all holds both for a moment). All
 * or nothing: on failure or cancel the set keeps what it had. kept and
 * planned (may be NULL) count this update's gathers. Not thread-safe: one thread updates,
 * while nobody reads; alf_gather_set_get is then safe from any thread. */
#define ALF_GATHER_SET_MAX (2 * ALF_MAX_WAVELENGTHS)
typedef struct alf_gather_set alf_gather_set;
alf_result alf_gather_set_create(alf_gather_set **out, alf_error *err);
void alf_gather_set_destroy(alf_gather_set *s);
alf_result alf_gather_set_update(alf_gather_set *s, const alf_gather_desc *descs, int n, int *kept, int *planned,
                                 alf_error *err);
/* Gather of slot i, NULL if i is out of range; borrowed until the next update. */
const alf_gather *alf_gather_set_get(const alf_gather_set *s, int i);
int alf_gather_set_count(const alf_gather_set *s);
void alf_gather_set_clear(alf_gather_set *s);

/* Edge response of a lens: a step edge imaged through the lens onto a
 * sensor at distance Z behind it, E(X) = int_{-inf}^X LSF / int LSF, the
 * line spread function LSF(X) = Ix(X, Z) of the gather along the lens's x
 * axis. alf_edge_desc fills a gather desc for it (occ.y made open, a
 * separable gather on the line Z over +-R, R = max(sensor / 2 + 40 z0,
 * 80 z0), z0 = lambda Z / a the PSF's first zero at the focal plane, a the
 * aperture occ.x.width); alf_edge_response integrates that gather's LSF by
 * the trapezoid rule on a grid of z0 / 8 and reads it at the centres of w
 * columns across the sensor (width sensor_width, centred on the axis).
 * d is the desc alf_edge_desc made and g a gather made from it. Pure and
 * thread-safe; alf_edge_response runs an OpenMP loop inside. */
alf_result alf_edge_desc(const alf_occluder *occ, const alf_source *src, double lambda, double Z, double sensor_width,
                         int samples, double tol, alf_gather_desc *dest, alf_error *err);
alf_result alf_edge_response(const alf_gather_desc *d, const alf_gather *g, double sensor_width, int w, double *row,
                             alf_error *err);

/* -------------------------------------------------- Fourier-optics reference
 * Written independently of the ALF path, to validate it. */

/* Fresnel integrals C(x) = int_0^x cos(pi t^2/2) dt, S likewise; |error| <= 1e-9.
 * A NULL c or s is not written. Thread-safe on distinct c, s. */
void alf_fresnel(double x, double *c, double *s);

typedef struct alf_slit { double center, width; } alf_slit;   /* m */

/* Paraxial irradiance along one axis behind a set of slits, by Fresnel
 * integrals (physics.md section 6). zs <= 0 means a plane wave with angle
 * theta0; otherwise a point source at (xs, -zs). 0 for NULL slits.
 * Thread-safe. */
double alf_ref_slits_1d(const alf_slit *slits, int n, double lambda, double Z,
                        double xs, double zs, double theta0, double X);

/* Rayleigh-Sommerfeld by direct quadrature over rectangular openings
 * (centre cx, cy; sizes wx, wy), lit by a plane wave at normal incidence
 * (zs <= 0) or a point source at (xs, ys, -zs) with unit irradiance at the
 * occluder. Returns |U|^2 at (X, Y, Z). `per_rad` quadrature nodes per radian
 * of phase change (0: 4); the nodes are Gauss-Legendre within sub-cells.
 * 0 for NULL rects. Thread-safe. */
typedef struct alf_rect2 { double cx, cy, wx, wy; } alf_rect2;
double alf_ref_rs(const alf_rect2 *rects, int n, double lambda,
                  double xs, double ys, double zs,
                  double X, double Y, double Z, double per_rad);

#ifdef __cplusplus
}
#endif
#endif
