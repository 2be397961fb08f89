/* scene.c - the bench's scenes: receivers in the occluder frame, the
 * Fresnel-integral reference at each (for the lens the exact paraxial
 * focal-plane pattern, Fraunhofer sinc^2), Rayleigh-Sommerfeld on a subset,
 * and the strided error subset that is the same for every method of a scene. */
#include "bench.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void scene_free(bench_scene *s)
{
    free(s->p), free(s->ref), free(s->sub), free(s->rs), free(s->ref_rs);
    memset(s, 0, sizeof *s);
}

int axis_from_tx(const alf_tx_desc *t, axis_desc *a)
{
    memset(a, 0, sizeof *a);
    if (t->kind == ALF_TX_SLITS) {
        int c = t->count > 0 ? t->count : 1;
        if (c > 8) return -1;
        a->nsl = c;
        for (int i = 0; i < c; i++) {
            a->sl[i].center = t->center + (i - 0.5 * (c - 1)) * t->separation;
            a->sl[i].width = t->width;
        }
        a->lo = a->sl[0].center - 0.5 * t->width;
        a->hi = a->sl[c - 1].center + 0.5 * t->width;
        return 0;
    }
    if (t->kind == ALF_TX_LENS) {
        a->lens = 1;
        a->a = t->width;
        a->f = t->focal;
        a->lo = t->center - 0.5 * t->width;
        a->hi = t->center + 0.5 * t->width;
        return 0;
    }
    return -1;
}

static double sinc(double u) { return fabs(u) < 1e-8 ? 1.0 : sin(M_PI * u) / (M_PI * u); }

/* The reference along one axis: Fresnel integrals; for a lens (receivers in
 * its focal plane) the exact paraxial pattern A^2/(lambda f) sinc^2. */
double ref_axis(const bench_scene *s, int k, double X, double Z)
{
    const axis_desc *a = &s->ax[k];
    const alf_peer_light *L = &s->light;
    if (a->lens) {
        double u = a->a * X / (s->lambda * a->f);
        return a->a * a->a / (s->lambda * a->f) * sinc(u) * sinc(u);
    }
    if (L->kind == ALF_SOURCE_POINT)
        return alf_ref_slits_1d(a->sl, a->nsl, s->lambda, Z, k ? L->ys : L->xs, L->zs, 0, X);
    return alf_ref_slits_1d(a->sl, a->nsl, s->lambda, Z, 0, 0, k ? L->phi0 : L->theta0, X);
}

double ref_rs_at(const bench_scene *s, const double *p)
{
    if (s->ax[0].lens || s->ax[1].lens) return NAN;
    if (s->light.kind == ALF_SOURCE_PLANE && (s->light.theta0 != 0 || s->light.phi0 != 0)) return NAN;
    alf_rect2 r[64];
    int n = 0;
    for (int i = 0; i < s->ax[0].nsl; i++)
        for (int j = 0; j < s->ax[1].nsl; j++)
            r[n++] = (alf_rect2){s->ax[0].sl[i].center, s->ax[1].sl[j].center, s->ax[0].sl[i].width,
                                 s->ax[1].sl[j].width};
    const alf_peer_light *L = &s->light;
    if (L->kind == ALF_SOURCE_POINT) return alf_ref_rs(r, n, s->lambda, L->xs, L->ys, L->zs, p[0], p[1], p[2], 0);
    return alf_ref_rs(r, n, s->lambda, 0, 0, 0, p[0], p[1], p[2], 0);
}

/* Occluder, source and light in the occluder frame from an engine scene. */
int scene_optics(const eng_scene *es, bench_scene *s, double lambda)
{
    alf_source_local sl;
    alf_error ae;
    if (alf_source_local_make(&es->occluder, &es->source, &sl, &ae)) {
        fprintf(stderr, "alf-bench: %s: %s\n", es->name, ae.msg);
        return -1;
    }
    s->occ = es->occluder;
    s->src = es->source;
    s->lambda = lambda;
    if (axis_from_tx(&es->occluder.x, &s->ax[0]) || axis_from_tx(&es->occluder.y, &s->ax[1])) {
        fprintf(stderr, "alf-bench: %s: occluder kind not benchmarked\n", es->name);
        return -1;
    }
    memset(&s->light, 0, sizeof s->light);
    s->light.lambda = lambda;
    if (!sl.point) {
        s->light.kind = ALF_SOURCE_PLANE;
        s->light.theta0 = sl.th0[0];
        s->light.phi0 = sl.th0[1];
    } else {
        s->light.kind = ALF_SOURCE_POINT;
        s->light.xs = sl.xs[0];
        s->light.ys = sl.xs[1];
        s->light.zs = sl.zs;
    }
    return 0;
}

/* The error subset (about `want` receivers, strided) and the RS subset. */
void scene_subsets(bench_scene *s, long want, long want_rs)
{
    if (s->planar) {
        int st = (int)fmax(1, floor(sqrt((double)s->w * s->h / want)));
        long c = 0;
        s->sub = xcalloc((size_t)(s->w / st + 2) * (s->h / st + 2) + 1, sizeof *s->sub);
        for (int j = st / 2; j < s->h; j += st)
            for (int i = st / 2; i < s->w; i += st) s->sub[c++] = (long)j * s->w + i;
        s->sub[c++] = (long)(s->h / 2) * s->w + s->w / 2; /* the centre, where the peak is */
        s->nsub = c;
    } else {
        long st = s->n / want > 1 ? s->n / want : 1, c = 0;
        s->sub = xcalloc((size_t)(s->n / st + 1), sizeof *s->sub);
        for (long k = st / 2; k < s->n; k += st) s->sub[c++] = k;
        s->nsub = c;
    }
    if (want_rs <= 0) {
        s->rs = xcalloc(1, sizeof *s->rs);
        s->nrs = 0;
        return;
    }
    long st = s->nsub / want_rs > 1 ? s->nsub / want_rs : 1, c = 0;
    s->rs = xcalloc((size_t)(s->nsub / st + 1), sizeof *s->rs);
    for (long k = 0; k < s->nsub && c < want_rs; k += st) s->rs[c++] = s->sub[k];
    s->nrs = c;
}

/* A planar scene's reference along each axis at its pixel centres: rx[w], ry[h]. */
void scene_axis_refs(const bench_scene *s, double *rx, double *ry)
{
    for (int i = 0; i < s->w; i++) rx[i] = ref_axis(s, 0, s->x0 + i * s->dxp, s->Z);
    for (int j = 0; j < s->h; j++) ry[j] = ref_axis(s, 1, s->y0 + j * s->dyp, s->Z);
}

/* The reference's peak and the receivers' box. */
void scene_bounds(bench_scene *s)
{
    s->peak = 0;
    for (int c = 0; c < 3; c++) s->box.lo[c] = INFINITY, s->box.hi[c] = -INFINITY;
    for (long k = 0; k < s->n; k++) {
        s->peak = fmax(s->peak, s->ref[k]);
        for (int c = 0; c < 3; c++) {
            s->box.lo[c] = fmin(s->box.lo[c], s->p[3 * k + c]);
            s->box.hi[c] = fmax(s->box.hi[c], s->p[3 * k + c]);
        }
    }
}

/* Reference at every receiver, the peak, the receivers' box, RS subset. */
void scene_reference(bench_scene *s)
{
    s->ref = xcalloc((size_t)s->n, sizeof *s->ref);
    if (s->planar) {
        double *rx = xcalloc((size_t)s->w, sizeof *rx), *ry = xcalloc((size_t)s->h, sizeof *ry);
        scene_axis_refs(s, rx, ry);
#pragma omp parallel for schedule(static)
        for (long k = 0; k < s->n; k++) s->ref[k] = rx[k % s->w] * ry[k / s->w];
        free(rx), free(ry);
    } else {
#pragma omp parallel for schedule(dynamic, 256)
        for (long k = 0; k < s->n; k++) {
            const double *p = s->p + 3 * k;
            s->ref[k] = ref_axis(s, 0, p[0], p[2]) * ref_axis(s, 1, p[1], p[2]);
        }
    }
    scene_bounds(s);
    s->ref_rs = xcalloc((size_t)s->nrs, sizeof *s->ref_rs);
    double t0 = now();
#pragma omp parallel for schedule(dynamic, 1)
    for (long k = 0; k < s->nrs; k++) s->ref_rs[k] = ref_rs_at(s, s->p + 3 * s->rs[k]);
    s->model_rs = 0;
    for (long k = 0; k < s->nrs; k++) s->model_rs = fmax(s->model_rs, fabs(s->ref[s->rs[k]] - s->ref_rs[k]) / s->peak);
    say("  %s: %ld receivers (%.1f%% of %dx%d), peak %.4g, error subset %ld, RS subset %ld (%.1f s); "
        "Fresnel reference vs RS: %.2e of peak\n",
        s->name, s->n, 100 * s->lit_fraction, s->w, s->h, s->peak, s->nsub, s->nrs, now() - t0, s->model_rs);
}

/* A built-in engine scene for bench scene s, named label; 0 or -1. */
static int scene_begin(bench_scene *s, const char *label, const char *builtin, const eng_scene_overrides *ov,
                       eng_scene *es)
{
    eng_error ee;
    memset(s, 0, sizeof *s);
    if (eng_scene_builtin(builtin, ov, es, &ee)) {
        fprintf(stderr, "alf-bench: %s\n", ee.msg);
        return -1;
    }
    snprintf(s->name, sizeof s->name, "%s", label);
    return 0;
}

/* A planar screen parallel to the occluder (young, aperture, lens), pixel
 * centres as eng_frame_render's planar screens have them. */
int scene_planar(bench_scene *s, const char *label, const char *builtin, const eng_scene_overrides *ov, int w,
                 double lambda_override)
{
    eng_scene es;
    if (scene_begin(s, label, builtin, ov, &es)) return -1;
    double lam = lambda_override > 0 ? lambda_override : es.spectrum.lambda[0];
    if (scene_optics(&es, s, lam)) return -1;
    s->w = s->h = w;
    s->planar = 1;
    s->Z = es.meshes[0].plane.centre[2] - es.occluder.origin[2];
    s->dxp = es.screen[0] / w;
    s->dyp = -es.screen[1] / w;
    s->x0 = -0.5 * es.screen[0] + 0.5 * s->dxp;
    s->y0 = 0.5 * es.screen[1] + 0.5 * s->dyp;
    s->n = (long)w * w;
    s->lit_fraction = 1;
    s->p = xcalloc((size_t)s->n * 3, sizeof *s->p);
    for (int j = 0; j < w; j++)
        for (int i = 0; i < w; i++) {
            double *p = s->p + 3 * ((long)j * w + i);
            p[0] = s->x0 + i * s->dxp, p[1] = s->y0 + j * s->dyp, p[2] = s->Z;
        }
    return 0;
}

/* A 3D scene (box, wavy): receivers are the visible pixels in the beam. */
int scene_surface(bench_scene *s, const char *label, const char *builtin, int w)
{
    eng_scene es;
    if (scene_begin(s, label, builtin, NULL, &es)) return -1;
    if (scene_optics(&es, s, es.spectrum.lambda[0])) return -1;
    s->w = s->h = w;
    eng_renderer *r = glue_renderer();
    const eng_gbuffer *gb = glue_gbuffer(r, &es, w, w, es.time);
    if (!gb) {
        eng_renderer_destroy(r);
        return -1;
    }
    beam b;
    glue_beam_make(&es, &b);
    s->p = xcalloc((size_t)w * w * 3, sizeof *s->p);
    long c = 0;
    for (long k = 0; k < (long)w * w; k++) {
        if (gb->id[k] < 0) continue;
        double p[3];
        if (!glue_beam_test(&b, gb->pos + 3 * k, p)) continue;
        memcpy(s->p + 3 * c, p, sizeof p);
        c++;
    }
    glue_beam_free(&b);
    eng_renderer_destroy(r);
    s->n = c;
    s->lit_fraction = (double)c / ((double)w * w);
    return c > 0 ? 0 : -1;
}
