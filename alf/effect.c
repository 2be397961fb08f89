/* effect.c - the engine plugin (alf_effect.h): one gather per wavelength,
 * planned from the receivers inside the occluder's beam, shaded read-only. */
#include "alf_effect.h"
#include "internal.h"
#include <float.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Evaluations a receiver costs per plan: one point and its footprint
 * filter (one shot), or a few hundred frames of an accumulating viewer. */
#define EFFECT_MAX_LEVELS 8
/* The beam reaches the tenth side lobe of the narrowest opening, where
 * sinc^2 is below 1e-3 of the peak. */
#define EFFECT_BEAM_LOBES 10.0
/* In the near zone the light past a straight edge falls as the Fresnel
 * integrals' tail, I = lambda Z / (4 pi^2 x^2) of the incident at a
 * distance x into the shadow: 5e-4 at x = 7 sqrt(lambda Z), which leaves
 * the second edge's ripple and the other axis's overshoot (up to 1.37)
 * below 1e-3 of the peak. */
#define EFFECT_EDGE_REACH 7.0
#define EFFECT_EVALS_ONE_SHOT 16
#define EFFECT_EVALS_PROGRESSIVE 256
/* Moving receivers: a quarter more angle than seen. */
#define EFFECT_ANGLE_ROOM 1.25
/* Footprint filter: midpoints per finest fringe, and the most per axis
 * with a table (O(1) a point) and without (a whole gather a point). */
#define EFFECT_FILTER_PER_FRINGE 4
#define EFFECT_FILTER_CAP_TABLE 64
#define EFFECT_FILTER_CAP_DIRECT 4

struct alf_effect {
    alf_gather_desc gd;          /* occluder, source, method, samples, tol, levels; lambda and box per plan */
    alf_spectrum spec;
    double org[3], u[3], v[3], n[3];
    /* The beam per axis: cull[k] = 0 for an axis without an opening. A
     * point (X, Y, Z) is inside when X - th0 Z lies in
     * [xlo grow - Z spread, xhi grow + Z spread], grow = 1 + Z / zs for a
     * point source zs before the occluder, 1 for a plane wave. */
    alf_beam beam;
    int two_sided, fixed, keep_inside;
    /* The plan. */
    int planned, dark;
    size_t plan_points, plan_lit;
    int kept;                    /* the last plan kept the gathers it had */
    int gathers_kept, gathers_planned;
    alf_box box;
    alf_gather_set *set;
    alf_effect_desc desc;        /* as given, progress NULL: alf_effect_update compares it */
    const alf_progress *progress; /* desc.progress: every plan's hook */
    double theta_max[2];         /* the last plan's hints */
    long receiver_count;
    double cap, bytes;           /* desc.max_bytes resolved; the memory of the last plan (info.bytes) */
};

/* The effect's structs, as alf__alloc counts them: what its gathers' cap
 * is counted on top of. */
static double effect_base(void) { return alf__alloc(sizeof(alf_effect)) + alf__gather_set_bytes(); }

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void to_local(const alf_effect *e, const double p[3], double loc[3])
{
    double d[3] = {p[0] - e->org[0], p[1] - e->org[1], p[2] - e->org[2]};
    loc[0] = dot3(d, e->u), loc[1] = dot3(d, e->v), loc[2] = dot3(d, e->n);
}

double alf_beam_widening(const alf_beam *b, int k, double Z)
{
    /* the far zone's lobes, or the near zone's edge waves, whichever reach further */
    return fmax(Z * b->spread[k], b->edge * sqrt(Z));
}

int alf_beam_contains(const alf_beam *b, const double p[3])
{
    /* the gathers' domain (alf.h): a surface within a picometre of the
     * occluder, or a million kilometres off, gets no diffracted light */
    if (!(fabs(p[0]) <= ALF_LENGTH_MAX && fabs(p[1]) <= ALF_LENGTH_MAX && p[2] >= ALF_LENGTH_MIN &&
          p[2] <= ALF_LENGTH_MAX))
        return 0;
    for (int k = 0; k < 2; k++) {
        if (!b->cull[k]) continue;
        double grow = b->zs > 0.0 ? 1.0 + p[2] / b->zs : 1.0, c = p[k] - b->th0[k] * p[2];
        double wide = alf_beam_widening(b, k, p[2]);
        if (c < b->xlo[k] * grow - wide || c > b->xhi[k] * grow + wide) return 0;
    }
    return 1;
}

static int in_beam(const alf_effect *e, const double p[3]) { return alf_beam_contains(&e->beam, p); }

void alf_effect_destroy(alf_effect *e)
{
    if (!e) return;
    alf_gather_set_destroy(e->set);
    free(e);
}

static alf_result check_spectrum(const alf_spectrum *s, alf_error *err)
{
    if (s->n > ALF_MAX_WAVELENGTHS)
        return alf__fail(err, ALF_ERR_PARAM, "effect: desc.spectrum.n = %d is out of range [1, %d]", s->n,
                         ALF_MAX_WAVELENGTHS);
    for (int l = 0; l < s->n; l++) {
        if (!(s->lambda[l] >= ALF_LENGTH_MIN && s->lambda[l] <= ALF_LENGTH_MAX))
            return alf__fail(err, ALF_ERR_PARAM, "effect: desc.spectrum.lambda[%d] = %g m must be a wavelength in [%g, %g] m",
                             l, s->lambda[l], ALF_LENGTH_MIN, ALF_LENGTH_MAX);
        for (int c = 0; c < 3; c++)
            if (!isfinite(s->weight[l][c]))
                return alf__fail(err, ALF_ERR_PARAM, "effect: desc.spectrum.weight[%d][%d] = %g is not finite", l, c,
                                 s->weight[l][c]);
    }
    return ALF_OK;
}

/* The source in the occluder frame, checked as alf_gather_create will. */
static alf_result setup_source(alf_effect *e, const alf_occluder *occ, const alf_source *s, alf_error *err)
{
    alf_source_local sl;
    alf_error se;
    alf_result r = alf_source_local_make(occ, s, &sl, &se);
    if (r && s->kind != ALF_SOURCE_PLANE && s->kind != ALF_SOURCE_POINT)
        return alf__fail(err, r, "effect: desc.src.kind = %d is unknown", (int)s->kind);
    if (r) return alf__fail(err, r, "effect: desc.src.%s: %s", s->kind == ALF_SOURCE_PLANE ? "dir" : "pos", se.msg);
    e->beam.th0[0] = sl.th0[0], e->beam.th0[1] = sl.th0[1];
    e->beam.zs = sl.zs;
    return ALF_OK;
}

/* Beam of one axis: the pattern's extent, and its spread from the narrowest
 * opening (and a lens's bending). Also checks the axis's desc. */
static alf_result setup_axis(alf_effect *e, int k, const alf_tx_desc *td, double lmax, double lobes, alf_error *err)
{
    alf_transformer *t;
    alf_error te;
    alf_result r = alf_transformer_create(td, lmax, &t, &te);
    if (r) return alf__fail(err, r, "effect: desc.occ.%c: %s", k ? 'y' : 'x', te.msg);
    const alf_interval *iv;
    const alf_point_term *pt;
    int niv = alf_transformer_support(t, &iv), npt = alf_transformer_points(t, &pt);
    double lo = INFINITY, hi = -INFINITY;
    if (niv > 0) lo = iv[0].lo, hi = iv[niv - 1].hi;
    for (int i = 0; i < npt; i++) lo = fmin(lo, pt[i].x), hi = fmax(hi, pt[i].x);
    double feat = alf_transformer_feature(t);
    alf_beam *b = &e->beam;
    b->cull[k] = feat > 0.0 && lo <= hi;
    b->xlo[k] = lo, b->xhi[k] = hi;
    b->spread[k] = feat > 0.0 ? lobes * lmax / feat : 0.0;
    b->edge = EFFECT_EDGE_REACH * sqrt(lmax);
    b->span[k] = alf_transformer_span(t);
    /* a lens bends the ray through x by (x - centre) / f: at most half its aperture over f */
    if (td->kind == ALF_TX_LENS && td->focal != 0.0 && lo <= hi) b->spread[k] += 0.5 * (hi - lo) / fabs(td->focal);
    alf_transformer_destroy(t);
    return ALF_OK;
}

/* Everything an effect takes from its desc, checked, into the zeroed *e
 * (its gathers and plan excepted). */
static alf_result configure(alf_effect *e, const alf_effect_desc *d, alf_error *err)
{
    alf_result r;
    if ((int)d->method < 0 || d->method > ALF_METHOD_TABLE)
        return alf__fail(err, ALF_ERR_PARAM, "effect: desc.method = %d is unknown", (int)d->method);
    if (d->samples < 0)
        return alf__fail(err, ALF_ERR_PARAM, "effect: desc.samples = %d must be >= 0 (0: planner)", d->samples);
    if (!isfinite(d->tol) || d->tol < 0.0 || d->tol >= 1.0)
        return alf__fail(err, ALF_ERR_PARAM, "effect: desc.tol = %g must be in [0, 1) (0: 1e-4)", d->tol);
    if (d->levels < 0 || d->levels > EFFECT_MAX_LEVELS)
        return alf__fail(err, ALF_ERR_PARAM, "effect: desc.levels = %d must be in [0, %d]", d->levels,
                         EFFECT_MAX_LEVELS);
    if ((r = alf__max_bytes(err, "effect: desc.max_bytes", d->max_bytes, &e->cap))) return r;
    if (!isfinite(d->beam_lobes) || d->beam_lobes < 0.0)
        return alf__fail(err, ALF_ERR_PARAM, "effect: desc.beam_lobes = %g must be finite and >= 0 (0: 10)",
                         d->beam_lobes);
    for (int i = 0; i < 3; i++)
        if (!isfinite(d->occ.origin[i]))
            return alf__fail(err, ALF_ERR_PARAM, "effect: desc.occ.origin[%d] = %g is not finite", i, d->occ.origin[i]);
    if (d->spectrum.n > 0) {
        if ((r = check_spectrum(&d->spectrum, err))) return r;
        e->spec = d->spectrum;
    } else {
        alf_error se;
        if (d->spectrum.n < 0)
            return alf__fail(err, ALF_ERR_PARAM, "effect: desc.spectrum.n = %d must be >= 0 (0: use desc.nwavelengths)",
                             d->spectrum.n);
        if (d->nwavelengths < 1 || d->nwavelengths > ALF_MAX_WAVELENGTHS)
            return alf__fail(err, ALF_ERR_PARAM,
                             "effect: desc.nwavelengths = %d is out of range [1, %d] (and desc.spectrum.n is 0)",
                             d->nwavelengths, ALF_MAX_WAVELENGTHS);
        if ((r = alf_spectrum_make(&e->spec, d->nwavelengths, d->lo_nm, d->hi_nm, &se)))
            return alf__fail(err, r, "effect: desc.nwavelengths, lo_nm, hi_nm: %s", se.msg);
    }
    alf_error fe;
    if ((r = alf_occluder_frame(&d->occ, e->u, e->v, e->n, &fe))) return alf__fail(err, r, "effect: desc.occ: %s", fe.msg);
    memcpy(e->org, d->occ.origin, sizeof e->org);
    if ((r = setup_source(e, &d->occ, &d->src, err))) return r;
    double lmax = 0.0, lobes = d->beam_lobes > 0.0 ? d->beam_lobes : EFFECT_BEAM_LOBES;
    for (int l = 0; l < e->spec.n; l++) lmax = fmax(lmax, e->spec.lambda[l]);
    for (int k = 0; k < 2; k++)
        if ((r = setup_axis(e, k, k ? &d->occ.y : &d->occ.x, lmax, lobes, err))) return r;
    if (d->shade_all) e->beam.cull[0] = e->beam.cull[1] = 0;
    e->two_sided = d->two_sided != 0;
    e->fixed = d->fixed_receivers != 0;
    e->keep_inside = d->keep_inside != 0;
    e->gd.occ = d->occ;
    e->gd.src = d->src;
    e->gd.method = d->method;
    e->gd.samples = d->samples;
    e->gd.tol = d->tol;
    e->gd.levels = d->levels;
    e->gd.max_bytes = e->cap; /* over all the wavelengths' gathers together (install_plan) */
    e->bytes = effect_base();
    memcpy(&e->desc, d, sizeof e->desc);
    e->desc.progress = NULL;
    e->progress = d->progress;
    return ALF_OK;
}

alf_result alf_effect_create(const alf_effect_desc *d, alf_effect **out, alf_error *err)
{
    alf_result r;
    if (!out) return alf__fail(err, ALF_ERR_PARAM, "effect: out (alf_effect **) is NULL");
    *out = NULL;
    if (!d) return alf__fail(err, ALF_ERR_PARAM, "effect: desc is NULL");
    alf_effect *e = calloc(1, sizeof *e);
    if (!e || alf_gather_set_create(&e->set, NULL)) {
        free(e);
        return alf__fail(err, ALF_ERR_ALLOC, "effect: out of memory");
    }
    if ((r = configure(e, d, err)) || (d->has_receivers && (r = alf_effect_plan_box(e, &d->receivers, err)))) {
        alf_effect_destroy(e);
        return r;
    }
    *out = e;
    return ALF_OK;
}

alf_result alf_effect_update(alf_effect *e, const alf_effect_desc *d, alf_error *err)
{
    if (!e || !d) return alf__fail(err, ALF_ERR_PARAM, "effect update: %s is NULL", e ? "desc" : "effect");
    alf_effect_desc key;
    memcpy(&key, d, sizeof key); /* padding too */
    key.progress = NULL;
    if (!memcmp(&e->desc, &key, sizeof key)) {
        e->progress = d->progress;
        return ALF_OK;
    }
    alf_effect *c = calloc(1, sizeof *c);
    if (!c) return alf__fail(err, ALF_ERR_ALLOC, "effect update: out of memory");
    alf_result r = configure(c, d, err);
    if (!r) {
        /* the new configuration, with the old gathers: a plan keeps any that
         * still serve, and a plan that fails (or is cancelled) leaves the set
         * as it was, so the effect is swapped only on success */
        c->set = e->set;
        if (d->has_receivers) r = alf_effect_plan_box(c, &d->receivers, err);
        /* unplanned, the set still holds the old gathers until a plan
         * drops or keeps them: info.bytes counts them */
        for (int l = 0; !r && !d->has_receivers && l < alf_gather_set_count(c->set); l++)
            c->bytes += alf_gather_get_plan(alf_gather_set_get(c->set, l))->bytes;
        if (!r) *e = *c;
    }
    free(c);
    return r;
}

/* Gathers for the box `b` (occluder frame; NULL: dark) with the planner's
 * hints, swapped in only when every wavelength's gather was made; a gather
 * whose desc is unchanged is kept (alf_gather_set: bit for bit what a new
 * plan would give, for free). */
static alf_result install_plan(alf_effect *e, const alf_box *b, const double theta_max[2], long receiver_count,
                               size_t points, size_t lit, alf_error *err)
{
    int kept = 0, planned = 0;
    if (b) {
        alf_gather_desc d[ALF_MAX_WAVELENGTHS];
        for (int l = 0; l < e->spec.n; l++) {
            memcpy(&d[l], &e->gd, sizeof d[l]); /* compared byte for byte: padding too */
            d[l].lambda = e->spec.lambda[l];
            d[l].receivers = *b;
            d[l].theta_max[0] = theta_max[0], d[l].theta_max[1] = theta_max[1];
            d[l].receiver_count = receiver_count;
            d[l].progress = e->progress; /* the set keys descs without it */
        }
        alf_error ge;
        alf_result r = alf__gather_set_update(e->set, d, e->spec.n, effect_base(), "alf_effect_desc.max_bytes", &kept,
                                              &planned, &ge);
        if (r) return alf__fail(err, r, "effect plan: %s", ge.msg); /* the plan before stays, counts too */
    } else {
        alf_gather_set_clear(e->set);
    }
    e->bytes = effect_base();
    for (int l = 0; l < alf_gather_set_count(e->set); l++)
        e->bytes += alf_gather_get_plan(alf_gather_set_get(e->set, l))->bytes;
    e->gathers_kept = kept, e->gathers_planned = planned;
    e->kept = b && e->gathers_planned == 0;
    e->theta_max[0] = b ? theta_max[0] : 0, e->theta_max[1] = b ? theta_max[1] : 0;
    e->receiver_count = b ? receiver_count : 0;
    e->planned = 1;
    e->dark = b == NULL;
    e->plan_points = points;
    e->plan_lit = lit;
    if (b) e->box = *b;
    else memset(&e->box, 0, sizeof e->box);
    return ALF_OK;
}

/* What a plan from points reads of them, in one parallel pass. */
typedef struct plan_scan {
    double lo[3], hi[3], th[2];
    size_t lit, outside;         /* lit points; of them, outside the planned box */
} plan_scan;

static int inside(const alf_box *b, const double p[3])
{
    for (int c = 0; c < 3; c++)
        if (p[c] < b->lo[c] || p[c] > b->hi[c]) return 0;
    return 1;
}

static void scan_points(const alf_effect *e, const double *pos, const unsigned char *receivers, size_t count,
                        unsigned char *lit_out, plan_scan *sc)
{
    const alf_beam *bm = &e->beam;
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, th[2] = {0, 0};
    size_t lit = 0, outside = 0;
    int check = e->planned && !e->dark;
#pragma omp parallel for schedule(static) reduction(min : lo[:3]) reduction(max : hi[:3], th[:2]) \
    reduction(+ : lit, outside)
    for (size_t i = 0; i < count; i++) {
        double p[3];
        int ok = !receivers || receivers[i];
        if (ok) {
            to_local(e, pos + 3 * i, p);
            ok = in_beam(e, p);
        }
        if (lit_out) lit_out[i] = (unsigned char)ok;
        if (!ok) continue;
        for (int c = 0; c < 3; c++) lo[c] = fmin(lo[c], p[c]), hi[c] = fmax(hi[c], p[c]);
        /* theta2 - theta1 at the occluder's edges: the angles this point needs */
        for (int c = 0; c < 2; c++)
            for (int s = 0; s < 2; s++) {
                double x = s ? bm->xhi[c] : bm->xlo[c];
                double t1 = bm->zs > 0 ? (x + bm->th0[c] * bm->zs) / bm->zs : bm->th0[c];
                double a = fabs((p[c] - x) / p[2] - t1); /* finite: p[2] > 0 in the beam */
                if (a > th[c]) th[c] = a;
            }
        lit++;
        if (check && !inside(&e->box, p)) outside++;
    }
    for (int c = 0; c < 3; c++) sc->lo[c] = lo[c], sc->hi[c] = hi[c];
    sc->th[0] = th[0], sc->th[1] = th[1];
    sc->lit = lit, sc->outside = outside;
}

alf_result alf_effect_plan_masked(alf_effect *e, const double *pos, const unsigned char *receivers, size_t count,
                                  unsigned char *lit, alf_error *err)
{
    if (!e) return alf__fail(err, ALF_ERR_PARAM, "effect plan: effect is NULL");
    if (count > 0 && !pos) return alf__fail(err, ALF_ERR_PARAM, "effect plan: positions is NULL with count = %zu", count);
    plan_scan sc;
    scan_points(e, pos, receivers, count, lit, &sc);
    if (sc.lit == 0) return install_plan(e, NULL, NULL, 0, count, 0, err);
    /* An accumulator keeps its plan while every receiver is inside it. */
    if (e->keep_inside && e->planned && !e->dark && sc.outside == 0) {
        e->kept = 1;
        e->gathers_kept = e->spec.n, e->gathers_planned = 0;
        e->plan_points = count, e->plan_lit = sc.lit;
        return ALF_OK;
    }
    alf_box b;
    memcpy(b.lo, sc.lo, sizeof b.lo), memcpy(b.hi, sc.hi, sizeof b.hi);
    double th[2] = {0, 0};
    /* every receiver once, plus its footprint filter: a table larger than
     * that costs more than it saves (an accumulating viewer re-plans seldom,
     * so allow it a few hundred frames) */
    long rc = (long)sc.lit * (e->gd.levels > 1 ? EFFECT_EVALS_PROGRESSIVE : EFFECT_EVALS_ONE_SHOT);
    if (!e->fixed) {
        /* Room for moving receivers: a plan that still holds when they move a
         * little keeps its gathers (and an accumulator its history). Angles
         * snap to quarter octaves, with a quarter more for the motion. */
        alf_box_settle(&b);
        for (int c = 0; c < 2; c++)
            if (sc.th[c] > 0) th[c] = EFFECT_ANGLE_ROOM * exp2(ceil(4 * log2(sc.th[c])) / 4);
        rc = 1L << (int)ceil(log2((double)rc));
    }
    return install_plan(e, &b, th, rc, count, sc.lit, err);
}

alf_result alf_effect_plan(alf_effect *e, const double *pos, size_t count, alf_error *err)
{
    return alf_effect_plan_masked(e, pos, NULL, count, NULL, err);
}

alf_result alf_effect_plan_box(alf_effect *e, const alf_box *w, alf_error *err)
{
    if (!e) return alf__fail(err, ALF_ERR_PARAM, "effect plan_box: effect is NULL");
    if (!w) return alf__fail(err, ALF_ERR_PARAM, "effect plan_box: box is NULL");
    for (int c = 0; c < 3; c++)
        if (!isfinite(w->lo[c]) || !isfinite(w->hi[c]) || w->lo[c] > w->hi[c])
            return alf__fail(err, ALF_ERR_PARAM, "effect: receivers box axis %d = [%g, %g] is empty or not finite", c,
                             w->lo[c], w->hi[c]);
    alf_box b;
    for (int c = 0; c < 3; c++) b.lo[c] = INFINITY, b.hi[c] = -INFINITY;
    for (int q = 0; q < 8; q++) {
        double corner[3] = {q & 1 ? w->hi[0] : w->lo[0], q & 2 ? w->hi[1] : w->lo[1], q & 4 ? w->hi[2] : w->lo[2]}, p[3];
        to_local(e, corner, p);
        if (!(p[2] >= ALF_LENGTH_MIN))
            return alf__fail(err, ALF_ERR_GEOMETRY,
                             "effect: receivers box corner (%g, %g, %g) is at Z = %g m, not behind the occluder "
                             "(Z must be >= %g m; plan from points instead)",
                             corner[0], corner[1], corner[2], p[2], ALF_LENGTH_MIN);
        for (int c = 0; c < 3; c++) b.lo[c] = fmin(b.lo[c], p[c]), b.hi[c] = fmax(b.hi[c], p[c]);
    }
    /* Clip to the beam: its edges are linear in Z, so their extremes over
     * [Zlo, Zhi] are at the ends. */
    for (int k = 0; k < 2; k++) {
        const alf_beam *bm = &e->beam;
        if (!bm->cull[k]) continue;
        double lo = INFINITY, hi = -INFINITY;
        for (int s = 0; s < 2; s++) {
            double Z = s ? b.hi[2] : b.lo[2], grow = bm->zs > 0.0 ? 1.0 + Z / bm->zs : 1.0;
            /* the widening grows with Z: its largest, at the far end, bounds both ends */
            double wide = alf_beam_widening(bm, k, b.hi[2]);
            lo = fmin(lo, bm->xlo[k] * grow + bm->th0[k] * Z - wide);
            hi = fmax(hi, bm->xhi[k] * grow + bm->th0[k] * Z + wide);
        }
        b.lo[k] = fmax(b.lo[k], lo);
        b.hi[k] = fmin(b.hi[k], hi);
        if (b.lo[k] > b.hi[k]) return install_plan(e, NULL, NULL, 0, 0, 0, err);
    }
    const double th[2] = {0, 0};
    return install_plan(e, &b, th, 0, 0, 0, err);
}

static alf_result check_shade(const alf_effect *e, const double *pos, size_t count, const void *out,
                              const char *what, alf_error *err)
{
    if (!e) return alf__fail(err, ALF_ERR_PARAM, "effect shade: effect is NULL");
    if (count == 0) return ALF_OK;
    if (!pos) return alf__fail(err, ALF_ERR_PARAM, "effect shade: pos is NULL with count = %zu", count);
    if (!out) return alf__fail(err, ALF_ERR_PARAM, "effect shade: %s is NULL with count = %zu", what, count);
    if (!e->planned)
        return alf__fail(err, ALF_ERR_PARAM,
                         "effect shade: the effect has no plan (call alf_effect_plan or alf_effect_plan_box first, "
                         "or create it with desc.has_receivers)");
    return ALF_OK;
}

/* Irradiance of point p at every wavelength into irr; 0 if it gets no gather. */
static void point_irr(const alf_effect *e, const double p[3], double *irr)
{
    int nl = e->spec.n;
    double loc[3];
    if (e->dark || (to_local(e, p, loc), !in_beam(e, loc))) {
        for (int l = 0; l < nl; l++) irr[l] = 0.0;
        return;
    }
    /* The gather's own frame, so that values equal alf_gather_irradiance's. */
    alf_gather_to_local(alf_gather_set_get(e->set, 0), p, loc);
    for (int l = 0; l < nl; l++) irr[l] = alf_gather_irradiance_local(alf_gather_set_get(e->set, l), loc[0], loc[1], loc[2]);
}

/* The surface factor of the gathers' one rule (alf_gather_surface_factor);
 * 0 for the back face (unless two-sided) and for a zero or non-finite
 * normal. */
static double cosine(const alf_effect *e, const double p[3], const float *nf)
{
    double n[3] = {nf[0], nf[1], nf[2]};
    return alf_gather_surface_factor(alf_gather_set_get(e->set, 0), p, n, e->two_sided);
}

/* Output as float, saturated: a finite double beyond FLT_MAX (a given
 * spectrum weight of 1e300, found by fuzzing, issue 13) became inf, and such
 * a conversion is undefined; weights of +-DBL_MAX can sum to NaN, shown as 0.
 * NaN and inf never leave shade. */
static float out_float(double x)
{
    return x > FLT_MAX ? FLT_MAX : x < -FLT_MAX ? -FLT_MAX : x == x ? (float)x : 0.0f;
}

alf_result alf_effect_shade(const alf_effect *e, const double *pos, const float *normal, size_t count,
                            float *irradiance, alf_error *err)
{
    alf_result r = check_shade(e, pos, count, irradiance, "irradiance", err);
    if (r || count == 0) return r;
    int nl = e->spec.n;
    for (size_t i = 0; i < count; i++) {
        double irr[ALF_MAX_WAVELENGTHS];
        const double *p = pos + 3 * i;
        point_irr(e, p, irr);
        double c = normal ? cosine(e, p, normal + 3 * i) : 1.0;
        float *o = irradiance + i * (size_t)nl;
        for (int l = 0; l < nl; l++) o[l] = out_float(irr[l] * c);
    }
    return ALF_OK;
}

alf_result alf_effect_shade_rgb(const alf_effect *e, const double *pos, const float *normal, size_t count,
                                float *rgb, alf_error *err)
{
    alf_result r = check_shade(e, pos, count, rgb, "rgb", err);
    if (r || count == 0) return r;
    for (size_t i = 0; i < count; i++) {
        double irr[ALF_MAX_WAVELENGTHS], c3[3];
        const double *p = pos + 3 * i;
        point_irr(e, p, irr);
        alf_spectrum_resolve(&e->spec, irr, c3);
        double c = normal ? cosine(e, p, normal + 3 * i) : 1.0;
        for (int q = 0; q < 3; q++) rgb[3 * i + q] = out_float(c3[q] * c);
    }
    return ALF_OK;
}

void alf_effect_get_info(const alf_effect *e, alf_effect_info *dest)
{
    if (!dest) return;
    memset(dest, 0, sizeof *dest);
    if (!e) return;
    dest->nwavelengths = e->spec.n;
    dest->planned = e->planned;
    dest->dark = e->dark;
    dest->plan_points = e->plan_points;
    dest->plan_lit = e->plan_lit;
    dest->kept = e->kept;
    dest->gathers_kept = e->gathers_kept;
    dest->gathers_planned = e->gathers_planned;
    dest->box = e->box;
    dest->theta_max[0] = e->theta_max[0], dest->theta_max[1] = e->theta_max[1];
    dest->receiver_count = e->receiver_count;
    const alf_gather *g = alf_gather_set_get(e->set, 0);
    if (g) dest->plan = *alf_gather_get_plan(g);
    dest->bytes = e->bytes;
    dest->max_bytes = e->cap;
}

int alf_effect_get_nwavelengths(const alf_effect *e) { return e ? e->spec.n : 0; }

const alf_spectrum *alf_effect_get_spectrum(const alf_effect *e) { return e ? &e->spec : NULL; }

const alf_gather *alf_effect_get_gather(const alf_effect *e, int l)
{
    if (!e || l < 0 || l >= e->spec.n) return NULL;
    return alf_gather_set_get(e->set, l);
}

int alf_effect_in_beam(const alf_effect *e, const double world[3])
{
    if (!e || !world) return 0;
    double p[3];
    to_local(e, world, p);
    return in_beam(e, p);
}

void alf_effect_to_local(const alf_effect *e, const double world[3], double local[3])
{
    if (e && world && local) to_local(e, world, local);
}

void alf_effect_get_beam(const alf_effect *e, alf_beam *dest)
{
    if (!dest) return;
    if (e) *dest = e->beam;
    else memset(dest, 0, sizeof *dest);
}

/* ------------------------------------------------- footprints and motion */

/* The finest fringe frequency at Z along axis c: the pattern's span over
 * lambda Z (alf_fringe_frequency), the span being the beam's extent at the
 * occluder, as the filter has always read it. */
static double fringe_freq(const alf_effect *e, int c, double lambda, double Z)
{
    return alf_fringe_frequency(2 * (0.5 * (e->beam.xhi[c] - e->beam.xlo[c])), lambda, Z);
}

int alf_effect_footprint_needed(const alf_effect *e, double lambda, const double loc[3], const double half[2])
{
    if (!e || !loc || !half) return 0;
    for (int c = 0; c < 2; c++)
        if (ceil(2 * half[c] * fringe_freq(e, c, lambda, loc[2]) * EFFECT_FILTER_PER_FRINGE) > 1) return 1;
    return 0;
}

/* The midpoint rule's points along axis c for half width `half` at Z (4
 * per finest fringe, capped), and the finest fringe period in footprints
 * folded into *fringe_px. */
static int footprint_points(const alf_effect *e, const alf_gather *g, int l, int c, double Z, double half,
                            double *fringe_px)
{
    const alf_plan *pl = alf_gather_get_plan(g);
    /* with a table a point costs O(1); without, a whole gather: then a few
     * points only, which still take the edge off the aliasing */
    int cap = (c ? pl->y.table_n : pl->x.table_n) > 0 ? EFFECT_FILTER_CAP_TABLE : EFFECT_FILTER_CAP_DIRECT;
    double f = fringe_freq(e, c, e->spec.lambda[l], Z);
    double want = ceil(2 * half * f * EFFECT_FILTER_PER_FRINGE);
    if (half > 0) *fringe_px = fmin(*fringe_px, 1.0 / (2 * half * f));
    return want > cap ? cap : (int)want;
}

double alf_effect_footprint_axis(const alf_effect *e, int l, int c, const double loc[3], double half, int *n,
                                 double *fringe_px)
{
    const alf_gather *g = alf_effect_get_gather(e, l);
    *fringe_px = INFINITY;
    *n = 0;
    if (!g || (c != 0 && c != 1)) return 0;
    *n = footprint_points(e, g, l, c, loc[2], half, fringe_px);
    if (*n <= 1) return alf_gather_axis(g, c, loc[c], loc[2]);
    double acc = 0;
    for (int q = 0; q < *n; q++) acc += alf_gather_axis(g, c, loc[c] - half + (q + 0.5) * 2 * half / *n, loc[2]);
    return acc / *n;
}

double alf_effect_footprint(const alf_effect *e, int l, const double loc[3], const double half[2], double point,
                            int n[2], double *fringe_px)
{
    const alf_gather *g = alf_effect_get_gather(e, l);
    *fringe_px = INFINITY;
    n[0] = n[1] = 0;
    if (!g) return point;
    for (int c = 0; c < 2; c++) n[c] = footprint_points(e, g, l, c, loc[2], half[c], fringe_px);
    /* the point sample where the pixel resolves the fringes: no axis gathers */
    if (n[0] <= 1 && n[1] <= 1) return point;
    double m[2], fr;
    int nc;
    for (int c = 0; c < 2; c++) m[c] = alf_effect_footprint_axis(e, l, c, loc, half[c], &nc, &fr);
    return m[0] * m[1];
}

double alf_effect_pattern_shift(const alf_effect *e, double lambda, const double p[3], const double q[3])
{
    double worst = 0;
    for (int c = 0; c < 2; c++) {
        double spacing = lambda * p[2] / fmax(2 * (0.5 * (e->beam.xhi[c] - e->beam.xlo[c])), 1e-12);
        double d = fabs(p[c] - q[c]) + fabs(p[2] - q[2]) * fabs(p[c]) / p[2];
        worst = fmax(worst, d / spacing);
    }
    return worst;
}

alf_result alf_effect_choose_wavelengths(const alf_effect *e, double lo_nm, double hi_nm, double max_delta_e,
                                         alf_spectrum_choice *out, alf_error *err)
{
    if (!e || !out) return alf__fail(err, ALF_ERR_PARAM, "effect choose wavelengths: %s is NULL", e ? "out" : "effect");
    if (!e->planned || e->dark)
        return alf__fail(err, ALF_ERR_PARAM, "effect choose wavelengths: the effect has %s",
                         e->planned ? "no receiver in its beam" : "no plan (plan it first)");
    alf_gather_desc d;
    memcpy(&d, &e->gd, sizeof d);
    d.method = ALF_METHOD_SEPARABLE;
    d.levels = 1;
    d.receivers = e->box;
    d.theta_max[0] = e->theta_max[0], d.theta_max[1] = e->theta_max[1];
    d.receiver_count = e->receiver_count;
    d.progress = e->progress;
    return alf_spectrum_choose(&d, lo_nm, hi_nm, max_delta_e, out, err);
}
