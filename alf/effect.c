/* effect.c - the engine plugin (alf_effect.h): one gather per wavelength,
 * planned from the receivers inside the occluder's beam, shaded read-only. */
#include "alf_effect.h"
#include "internal.h"
#include <float.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct alf_effect {
    alf_gather_desc gd;          /* occluder, source, method, samples, tol; lambda and box per plan */
    alf_spectrum spec;
    double org[3], u[3], v[3], n[3];
    /* The beam per axis: cull[k] = 0 for an axis without an opening. A
     * point (X, Y, Z) is inside when X - th0 Z lies in
     * [xlo grow - Z spread, xhi grow + Z spread], grow = 1 + Z / zs for a
     * point source zs before the occluder, 1 for a plane wave. */
    int cull_any, cull[2];
    double xlo[2], xhi[2], th0[2], spread[2], zs;
    int two_sided;
    /* The plan. */
    int planned, dark;
    size_t plan_points, plan_lit;
    int kept;                    /* the last plan found its box unchanged and kept the gathers */
    alf_box box;
    alf_gather *g[ALF_MAX_WAVELENGTHS];
};

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void to_local(const alf_effect *e, const double p[3], double loc[3])
{
    double d[3] = {p[0] - e->org[0], p[1] - e->org[1], p[2] - e->org[2]};
    loc[0] = dot3(d, e->u), loc[1] = dot3(d, e->v), loc[2] = dot3(d, e->n);
}

static int in_beam(const alf_effect *e, const double p[3])
{
    if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2]) || !(p[2] > 0.0)) return 0;
    for (int k = 0; k < 2; k++) {
        if (!e->cull[k]) continue;
        double grow = e->zs > 0.0 ? 1.0 + p[2] / e->zs : 1.0, c = p[k] - e->th0[k] * p[2];
        if (c < e->xlo[k] * grow - p[2] * e->spread[k] || c > e->xhi[k] * grow + p[2] * e->spread[k]) return 0;
    }
    return 1;
}

static void drop_gathers(alf_gather **g, int n)
{
    for (int l = 0; l < n; l++) {
        alf_gather_destroy(g[l]);
        g[l] = NULL;
    }
}

void alf_effect_destroy(alf_effect *e)
{
    if (!e) return;
    drop_gathers(e->g, e->spec.n);
    free(e);
}

static alf_result check_spectrum(const alf_spectrum *s, alf_error *err)
{
    if (s->n > ALF_MAX_WAVELENGTHS)
        return alf__fail(err, ALF_ERR_PARAM, "effect: desc.spectrum.n = %d is out of range [1, %d]", s->n,
                         ALF_MAX_WAVELENGTHS);
    for (int l = 0; l < s->n; l++) {
        if (!isfinite(s->lambda[l]) || !(s->lambda[l] > 0.0))
            return alf__fail(err, ALF_ERR_PARAM, "effect: desc.spectrum.lambda[%d] = %g m must be a finite wavelength > 0",
                             l, s->lambda[l]);
        for (int c = 0; c < 3; c++)
            if (!isfinite(s->weight[l][c]))
                return alf__fail(err, ALF_ERR_PARAM, "effect: desc.spectrum.weight[%d][%d] = %g is not finite", l, c,
                                 s->weight[l][c]);
    }
    return ALF_OK;
}

/* The source in the occluder frame, checked as alf_gather_create will. */
static alf_result setup_source(alf_effect *e, const alf_source *s, alf_error *err)
{
    if (s->kind == ALF_SOURCE_PLANE) {
        for (int i = 0; i < 3; i++)
            if (!isfinite(s->dir[i]))
                return alf__fail(err, ALF_ERR_PARAM, "effect: desc.src.dir[%d] = %g is not finite", i, s->dir[i]);
        double dz = dot3(s->dir, e->n);
        if (!(dz > 0.0))
            return alf__fail(err, ALF_ERR_GEOMETRY,
                             "effect: desc.src.dir (%g, %g, %g) does not travel through the occluder (n . dir = %g <= 0)",
                             s->dir[0], s->dir[1], s->dir[2], dz);
        e->th0[0] = dot3(s->dir, e->u) / dz;
        e->th0[1] = dot3(s->dir, e->v) / dz;
        e->zs = 0.0;
    } else if (s->kind == ALF_SOURCE_POINT) {
        for (int i = 0; i < 3; i++)
            if (!isfinite(s->pos[i]))
                return alf__fail(err, ALF_ERR_PARAM, "effect: desc.src.pos[%d] = %g is not finite", i, s->pos[i]);
        double loc[3];
        to_local(e, s->pos, loc);
        if (!(loc[2] < 0.0))
            return alf__fail(err, ALF_ERR_GEOMETRY,
                             "effect: desc.src.pos is not in front of the occluder (its Z = %g m must be < 0)", loc[2]);
        e->zs = -loc[2];
        /* the ray from the source through the occluder's origin */
        e->th0[0] = -loc[0] / e->zs;
        e->th0[1] = -loc[1] / e->zs;
    } else {
        return alf__fail(err, ALF_ERR_PARAM, "effect: desc.src.kind = %d is unknown", (int)s->kind);
    }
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
    e->cull[k] = feat > 0.0 && lo <= hi;
    e->xlo[k] = lo, e->xhi[k] = hi;
    e->spread[k] = feat > 0.0 ? lobes * lmax / feat : 0.0;
    /* a lens bends the ray through x by (x - centre) / f: at most half its aperture over f */
    if (td->kind == ALF_TX_LENS && td->focal != 0.0 && lo <= hi) e->spread[k] += 0.5 * (hi - lo) / fabs(td->focal);
    alf_transformer_destroy(t);
    return ALF_OK;
}

alf_result alf_effect_create(const alf_effect_desc *d, alf_effect **out, alf_error *err)
{
    alf_result r;
    if (!out) return alf__fail(err, ALF_ERR_PARAM, "effect: out (alf_effect **) is NULL");
    *out = NULL;
    if (!d) return alf__fail(err, ALF_ERR_PARAM, "effect: desc is NULL");
    if (d->method < ALF_METHOD_BRUTE || d->method > ALF_METHOD_TABLE)
        return alf__fail(err, ALF_ERR_PARAM, "effect: desc.method = %d is unknown", (int)d->method);
    if (d->samples < 0)
        return alf__fail(err, ALF_ERR_PARAM, "effect: desc.samples = %d must be >= 0 (0: planner)", d->samples);
    if (!isfinite(d->tol) || d->tol < 0.0 || d->tol >= 1.0)
        return alf__fail(err, ALF_ERR_PARAM, "effect: desc.tol = %g must be in [0, 1) (0: 1e-4)", d->tol);
    if (!isfinite(d->beam_lobes) || d->beam_lobes < 0.0)
        return alf__fail(err, ALF_ERR_PARAM, "effect: desc.beam_lobes = %g must be finite and >= 0 (0: 10)",
                         d->beam_lobes);
    for (int i = 0; i < 3; i++)
        if (!isfinite(d->occ.origin[i]))
            return alf__fail(err, ALF_ERR_PARAM, "effect: desc.occ.origin[%d] = %g is not finite", i, d->occ.origin[i]);

    alf_effect *e = calloc(1, sizeof *e);
    if (!e) return alf__fail(err, ALF_ERR_ALLOC, "effect: out of memory");
    if (d->spectrum.n > 0) {
        if ((r = check_spectrum(&d->spectrum, err))) goto fail;
        e->spec = d->spectrum;
    } else {
        alf_error se;
        if (d->spectrum.n < 0) {
            r = alf__fail(err, ALF_ERR_PARAM, "effect: desc.spectrum.n = %d must be >= 0 (0: use desc.nwavelengths)",
                          d->spectrum.n);
            goto fail;
        }
        if (d->nwavelengths < 1 || d->nwavelengths > ALF_MAX_WAVELENGTHS) {
            r = alf__fail(err, ALF_ERR_PARAM,
                          "effect: desc.nwavelengths = %d is out of range [1, %d] (and desc.spectrum.n is 0)",
                          d->nwavelengths, ALF_MAX_WAVELENGTHS);
            goto fail;
        }
        if ((r = alf_spectrum_make(&e->spec, d->nwavelengths, d->lo_nm, d->hi_nm, &se))) {
            alf__fail(err, r, "effect: desc.nwavelengths, lo_nm, hi_nm: %s", se.msg);
            goto fail;
        }
    }
    {
        alf_error fe;
        if ((r = alf_occluder_frame(&d->occ, e->u, e->v, e->n, &fe))) {
            alf__fail(err, r, "effect: desc.occ: %s", fe.msg);
            goto fail;
        }
    }
    memcpy(e->org, d->occ.origin, sizeof e->org);
    if ((r = setup_source(e, &d->src, err))) goto fail;
    double lmax = 0.0, lobes = d->beam_lobes > 0.0 ? d->beam_lobes : 10.0;
    for (int l = 0; l < e->spec.n; l++) lmax = fmax(lmax, e->spec.lambda[l]);
    for (int k = 0; k < 2; k++)
        if ((r = setup_axis(e, k, k ? &d->occ.y : &d->occ.x, lmax, lobes, err))) goto fail;
    if (d->shade_all) e->cull[0] = e->cull[1] = 0;
    e->two_sided = d->two_sided != 0;

    e->gd.occ = d->occ;
    e->gd.src = d->src;
    e->gd.method = d->method;
    e->gd.samples = d->samples;
    e->gd.tol = d->tol;
    if (d->has_receivers && (r = alf_effect_plan_box(e, &d->receivers, err))) goto fail;
    *out = e;
    return ALF_OK;
fail:
    alf_effect_destroy(e);
    return r;
}

/* Gathers for the box `b` (occluder frame; NULL: dark), swapped in only when
 * every wavelength's gather was made. */
static alf_result install_plan(alf_effect *e, const alf_box *b, size_t points, size_t lit, alf_error *err)
{
    alf_gather *g[ALF_MAX_WAVELENGTHS] = {0};
    /* The same box plans the same gathers: keep them (bit for bit what a
     * new plan would give, for free). */
    if (b && e->planned && !e->dark && !memcmp(&e->box, b, sizeof *b)) {
        e->kept = 1;
        e->plan_points = points;
        e->plan_lit = lit;
        return ALF_OK;
    }
    e->kept = 0;
    if (b) {
        alf_gather_desc d = e->gd;
        d.receivers = *b;
        for (int l = 0; l < e->spec.n; l++) {
            alf_error ge;
            d.lambda = e->spec.lambda[l];
            alf_result r = alf_gather_create(&d, &g[l], &ge);
            if (r) {
                drop_gathers(g, l);
                return alf__fail(err, r, "effect plan at %.1f nm: %s", d.lambda * 1e9, ge.msg);
            }
        }
    }
    drop_gathers(e->g, e->spec.n);
    memcpy(e->g, g, sizeof g);
    e->planned = 1;
    e->dark = b == NULL;
    e->plan_points = points;
    e->plan_lit = lit;
    if (b) e->box = *b;
    else memset(&e->box, 0, sizeof e->box);
    return ALF_OK;
}

alf_result alf_effect_plan(alf_effect *e, const double *pos, size_t count, alf_error *err)
{
    if (!e) return alf__fail(err, ALF_ERR_PARAM, "effect plan: effect is NULL");
    if (count > 0 && !pos) return alf__fail(err, ALF_ERR_PARAM, "effect plan: positions is NULL with count = %zu", count);
    alf_box b;
    for (int c = 0; c < 3; c++) b.lo[c] = INFINITY, b.hi[c] = -INFINITY;
    size_t lit = 0;
    for (size_t i = 0; i < count; i++) {
        double p[3];
        to_local(e, pos + 3 * i, p);
        if (!in_beam(e, p)) continue;
        for (int c = 0; c < 3; c++) b.lo[c] = fmin(b.lo[c], p[c]), b.hi[c] = fmax(b.hi[c], p[c]);
        lit++;
    }
    /* padded and snapped: receivers that move a little keep the plan */
    if (lit) alf_box_settle(&b);
    return install_plan(e, lit ? &b : NULL, count, lit, err);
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
        if (!(p[2] > 0.0))
            return alf__fail(err, ALF_ERR_GEOMETRY,
                             "effect: receivers box corner (%g, %g, %g) is at Z = %g m, not behind the occluder "
                             "(Z must be > 0; plan from points instead)",
                             corner[0], corner[1], corner[2], p[2]);
        for (int c = 0; c < 3; c++) b.lo[c] = fmin(b.lo[c], p[c]), b.hi[c] = fmax(b.hi[c], p[c]);
    }
    /* Clip to the beam: its edges are linear in Z, so their extremes over
     * [Zlo, Zhi] are at the ends. */
    for (int k = 0; k < 2; k++) {
        if (!e->cull[k]) continue;
        double lo = INFINITY, hi = -INFINITY;
        for (int s = 0; s < 2; s++) {
            double Z = s ? b.hi[2] : b.lo[2], grow = e->zs > 0.0 ? 1.0 + Z / e->zs : 1.0;
            lo = fmin(lo, e->xlo[k] * grow + e->th0[k] * Z - Z * e->spread[k]);
            hi = fmax(hi, e->xhi[k] * grow + e->th0[k] * Z + Z * e->spread[k]);
        }
        b.lo[k] = fmax(b.lo[k], lo);
        b.hi[k] = fmin(b.hi[k], hi);
        if (b.lo[k] > b.hi[k]) return install_plan(e, NULL, 0, 0, err);
    }
    return install_plan(e, &b, 0, 0, err);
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
    alf_gather_to_local(e->g[0], p, loc);
    for (int l = 0; l < nl; l++) irr[l] = alf_gather_irradiance_local(e->g[l], loc[0], loc[1], loc[2]);
}

/* cos between the normal and the way back to the occluder; 0 for the back
 * face (unless two-sided) and for a zero or non-finite normal. */
static double cosine(const alf_effect *e, const double p[3], const float *nf)
{
    double d[3] = {e->org[0] - p[0], e->org[1] - p[1], e->org[2] - p[2]}, n[3] = {nf[0], nf[1], nf[2]};
    double c = dot3(d, n) / sqrt(dot3(d, d) * dot3(n, n));
    if (e->two_sided) c = fabs(c);
    return c > 0.0 ? c : 0.0;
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

void alf_effect_query_info(const alf_effect *e, alf_effect_info *dest)
{
    memset(dest, 0, sizeof *dest);
    if (!e) return;
    dest->nwavelengths = e->spec.n;
    dest->planned = e->planned;
    dest->dark = e->dark;
    dest->plan_points = e->plan_points;
    dest->plan_lit = e->plan_lit;
    dest->kept = e->kept;
    dest->box = e->box;
    if (e->g[0]) dest->plan = *alf_gather_plan(e->g[0]);
}

int alf_effect_nwavelengths(const alf_effect *e) { return e ? e->spec.n : 0; }

const alf_spectrum *alf_effect_spectrum(const alf_effect *e) { return e ? &e->spec : NULL; }

const alf_gather *alf_effect_gather(const alf_effect *e, int l)
{
    if (!e || l < 0 || l >= e->spec.n) return NULL;
    return e->g[l];
}
