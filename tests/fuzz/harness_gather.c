/* harness_gather.c - the public gather API (alf/alf.h): an alf_gather_desc
 * whose every field comes from the fuzz bytes, alf_gather_create, then a few
 * evaluations inside and around the receivers' box.
 *
 * Values: each number is either an edge case a careless caller passes (0,
 * -1, NaN, +-Inf, DBL_MAX, 1e300, the smallest subnormal: fuzz_double),
 * which the library must reject or survive quickly, or a finite value in the
 * range the programs allow (demos/alf-render.c, alf-probe.c: widths and
 * separations 1e-6..1e3 mm, wavelengths 100..3000 nm, distances 1e-3..1e8
 * mm, screens up to 1e6 mm, levels up to 8). Where those ranges and the
 * API's own limits admit minutes of work in alf_gather_create (README
 * "Robustness"), the harness bounds it further: Fresnel numbers and angular
 * counts <= 300, angles <= 1 rad (fuzz_alf.h), tolerances >= 1e-5 (the
 * programs allow 1e-12), table gathers (TABLE, and AUTO which runs as
 * TABLE) told of at most 256 receivers (the API's receiver_count: no table
 * of more nodes), forced samples <= 512, at most 8 slits (alf-probe allows
 * 100000; a gather's cost grows with samples times slits), sampled
 * transmittances of <= 64 cells of <= 10 um; and a desc whose planning the
 * harness estimates (plan_work) at more than FUZZ_WORK_MAX pair terms
 * (fuzz_alf.h: about 0.1 s) is not created.
 *
 * Properties: a rejected desc gives a known code and a message; an accepted
 * one gives a plan with a reason, finite irradiance at every point asked
 * (the checked evaluation rejects NaN and Z <= 0 with a message), finite
 * flatland factors, and for the separable method the progressive levels
 * summed in order equal alf_gather_axis to the bit (alf.h). Fewer points
 * are evaluated (1, or none) where the plan's cost per point (brute: the
 * product of the two sample counts) would pass FUZZ_EVAL_MAX. */
#include "fuzz_alf.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

/* An optional sampled transmittance for one axis. */
static alf_result sampled(fuzz_bytes *b, double lambda, alf_transformer **out, alf_error *e)
{
    double t[128];
    alf_sampled_desc s = {.t = t};
    s.n = fuzz_int(b, 0, 64);
    for (int i = 0; i < 2 * s.n; i++) t[i] = fuzz_int(b, 0, 31) ? fuzz_range(b, -1, 1) : fuzz_double(b, -1, 1);
    s.x0 = fuzz_double(b, -1 * MM, 1 * MM);
    s.dx = fuzz_double(b, 1e-6 * MM, 1e-2 * MM);
    s.theta_lo = -fuzz_double(b, 1e-6, 0.1);
    s.theta_hi = fuzz_double(b, 1e-6, 0.1);
    s.margin = fuzz_int(b, 0, 3) ? 0 : fuzz_double(b, 0, 16);
    return alf_transformer_create_sampled(&s, lambda, out, e);
}


int fuzz_gather(const uint8_t *data, size_t size)
{
    fuzz_bytes b = {data, size, 0};
    alf_gather_desc d;
    memset(&d, 0, sizeof d);
    vec(&b, d.occ.origin, 0, 0, 0, 1);
    vec(&b, d.occ.u, 1, 0, 0, 1);
    vec(&b, d.occ.v, 0, 1, 0, 1);
    tx_desc(&b, &d.occ.x);
    tx_desc(&b, &d.occ.y);
    int sk = fuzz_int(&b, 0, 7);
    d.src.kind = sk < 4 ? ALF_SOURCE_PLANE : sk < 7 ? ALF_SOURCE_POINT : (alf_source_kind)fuzz_int(&b, 2, 1000);
    vec(&b, d.src.dir, 0, 0, 1, 0.5);
    vec(&b, d.src.pos, 0, 0, -fuzz_range(&b, 1e-3 * MM, 1e8 * MM), 0.1);
    d.lambda = fuzz_double(&b, 100e-9, 3000e-9);
    int m = fuzz_int(&b, 0, 12);
    d.method = m < 12 ? (alf_method)(m % 3) : (alf_method)fuzz_int(&b, -3, 6);
    int s = fuzz_int(&b, 0, 7);
    d.samples = s < 5 ? 0 : s < 7 ? fuzz_int(&b, 1, 512) : fuzz_int(&b, -2, 0);
    int t = fuzz_int(&b, 0, 3);
    d.tol = t < 2 ? 0 : t < 3 ? fuzz_range(&b, 1e-5, 0.5) : fuzz_double(&b, 1e-5, 0.5);
    double zlo = fuzz_double(&b, 1e-3 * MM, 1e8 * MM), depth = fuzz_int(&b, 0, 1) ? 0 : fuzz_double(&b, 1e-6 * MM, 1e8 * MM);
    double side = fuzz_double(&b, 1e-6 * MM, 1e6 * MM), cx = fuzz_int(&b, 0, 3) ? 0 : fuzz_double(&b, -1e6 * MM, 1e6 * MM);
    double aspect = fuzz_range(&b, 1e-3, 1e3);
    double zmin, amax;
    fuzz_limits(&d.occ, d.lambda, &zmin, &amax);
    zlo = far_enough(zlo, zmin);
    double n[3];
    if (d.src.kind == ALF_SOURCE_POINT) {
        /* the source's distance before the occluder, along its normal */
        aim_within(&d.occ, &d.src, INFINITY, n);
        double zs = 0;
        for (int k = 0; k < 3; k++) zs += (d.occ.origin[k] - d.src.pos[k]) * n[k];
        double z2 = far_enough(zs, zmin);
        for (int k = 0; k < 3; k++) d.src.pos[k] -= (z2 - zs) * n[k];
    }
    double tilt = aim_within(&d.occ, &d.src, amax, n);
    double reach = zlo * amax;  /* receivers within amax of the axis */
    if (isfinite(reach) && isfinite(side) && isfinite(cx) && fabs(cx) + side / 2 > reach) {
        double f = reach / (fabs(cx) + side / 2);
        cx *= f, side *= f;
    }
    if (isfinite(reach) && side * aspect / 2 > reach) aspect = 2 * reach / side;
    d.receivers = (alf_box){{cx - side / 2, -side * aspect / 2, zlo}, {cx + side / 2, side * aspect / 2, zlo + depth}};
    d.levels = fuzz_int(&b, 0, 11) < 8 ? 0 : fuzz_int(&b, -1, 9);
    for (int k = 0; k < 2; k++) d.theta_max[k] = fuzz_int(&b, 0, 3) ? 0 : fuzz_double(&b, 1e-6, 1);
    d.receiver_count = fuzz_int(&b, 0, 1) ? 0 : fuzz_int(&b, -1, 1 << 20);
    /* AUTO runs as TABLE (alf.h): unknown receivers let it build a table of
     * up to 4M nodes of 512 samples each, 40 s (the first long fuzz run); a
     * node costs a receiver's gather (up to 512 samples of 8 slits), so at
     * most 256 keep a table within FUZZ_EVAL_MAX */
    if (d.method == ALF_METHOD_TABLE || d.method == ALF_METHOD_AUTO) d.receiver_count = fuzz_int(&b, 1, 256);
    d.far_field = fuzz_int(&b, 0, 3) ? 0 : fuzz_int(&b, -2, 2);

    alf_transformer *tx = NULL, *ty = NULL;
    alf_error e;
    memset(&e, 0, sizeof e);
    int bad = 0;
    for (int k = 0; k < 2 && !bad; k++) {
        if ((k ? d.occ.y.kind : d.occ.x.kind) != ALF_TX_SAMPLED) continue;
        alf_transformer **tt = k ? &ty : &tx;
        alf_result r = sampled(&b, d.lambda, tt, &e);
        if (r && (!known(r) || !e.msg[0])) bad = fuzz_fail("gather", "sampled transformer rejected (%d) without a message", r);
        if (r && *tt) bad = fuzz_fail("gather", "sampled transformer rejected, but returned");
        if (!r && !*tt) bad = fuzz_fail("gather", "sampled transformer accepted without a transformer");
        if (k) d.ty = ty;
        else d.tx = tx;
    }

    /* the planner's work, estimated: beyond about a second, not created */
    double zs = 0;
    if (d.src.kind == ALF_SOURCE_POINT)
        for (int k = 0; k < 3; k++) zs += (d.occ.origin[k] - d.src.pos[k]) * n[k];
    double work = 0;
    if (!bad && d.samples == 0)
        for (int k = 0; k < 2; k++)
            work += plan_work(k ? &d.occ.y : &d.occ.x, k ? d.ty : d.tx, d.lambda, d.receivers.lo[k], d.receivers.hi[k],
                              d.receivers.lo[2], tilt, zs, d.tol, NULL);
    if (!(work <= FUZZ_WORK_MAX)) {
        alf_transformer_destroy(tx);
        alf_transformer_destroy(ty);
        return 0;
    }
    dump_desc(&d.occ, &d.src, d.lambda, d.method, d.samples, d.tol, &d.receivers);
    if (getenv("FUZZ_DEBUG"))
        fprintf(stderr, "levels %d theta_max %g %g receivers %ld far %d\n", d.levels, d.theta_max[0], d.theta_max[1],
                d.receiver_count, d.far_field);
    fuzz_caps lim;
    fuzz_caps_init(&lim, data, size);
    d.progress = &lim.hook;
    d.max_bytes = lim.max_bytes;
    d.model = lim.model;
    alf_gather *g = (alf_gather *)&d;  /* must be overwritten */
    alf_result r = bad ? ALF_OK : alf_gather_create(&d, &g, &e);
    if (bad) {
        g = NULL;
    } else if (r) {
        if (!(known(r) || (r == ALF_ERR_CANCELLED && lim.fired)) || !e.msg[0])
            bad = fuzz_fail("gather", "rejected (code %d) without a message: '%s'", r, e.msg);
        if (g) bad = fuzz_fail("gather", "rejected (%s), but *out is not NULL", e.msg);
        g = NULL;
    } else if (!g) {
        bad = fuzz_fail("gather", "accepted without a gather");
    }
    if (g) {
        const alf_plan *p = alf_gather_get_plan(g);
        if (!p->reason[0]) bad = fuzz_fail("gather", "a plan without a reason");
        if (p->x.samples < 0 || p->y.samples < 0) bad = fuzz_fail("gather", "plan samples %d, %d", p->x.samples, p->y.samples);
        /* a point costs its samples' pair terms (brute: their product) */
        /* with point terms (pinholes), which cost as much as samples */
        double cx = (p->x.samples + p->x.points) * (d.tx ? 1 : eval_cost(&d.occ.x));
        double cy = (p->y.samples + p->y.points) * (d.ty ? 1 : eval_cost(&d.occ.y));
        /* an exact pair term: direction cosines, r^4 and T's theta-derivatives
         * by central differences, about FUZZ_EXACT_TERM brute terms */
        /* the method and model the plan runs (AUTO resolved) */
        double cost = 4 * (p->method == ALF_METHOD_BRUTE ? FUZZ_BRUTE_TERM * cx * cy : cx + cy) *
                      (p->model == ALF_MODEL_EXACT ? FUZZ_EXACT_TERM : 1.0);
        if (p->model == ALF_MODEL_AUTO || p->model_requested != d.model)
            bad = fuzz_fail("gather", "plan model %d (asked %d, recorded %d)", p->model, d.model, p->model_requested);
        if (p->x.table_n > 0 && p->y.table_n > 0) cost = 1;
        int npts = cost > FUZZ_EVAL_MAX ? 0 : 8 * cost > FUZZ_EVAL_MAX ? 1 : 8;
        for (int i = 0; i < npts && !bad; i++) {
            double u[3] = {fuzz_range(&b, -0.2, 1.2), fuzz_range(&b, -0.2, 1.2), fuzz_range(&b, 0, 1)};
            double X = d.receivers.lo[0] + u[0] * (d.receivers.hi[0] - d.receivers.lo[0]);
            double Y = d.receivers.lo[1] + u[1] * (d.receivers.hi[1] - d.receivers.lo[1]);
            double Z = d.receivers.lo[2] + u[2] * (d.receivers.hi[2] - d.receivers.lo[2]);
            /* a box wider than a double reaches (-1e308..1e308) puts such a
             * point at infinity, which is no receiver of it */
            if (!isfinite(X) || !isfinite(Y) || !isfinite(Z)) continue;
            double I = alf_gather_irradiance_local(g, X, Y, Z), J = NAN;
            if (!isfinite(I)) bad = fuzz_fail("gather", "irradiance %g at (%g, %g, %g): %s", I, X, Y, Z, p->reason);
            if (!bad && alf_gather_eval_local(g, X, Y, Z, &J, &e))
                bad = fuzz_fail("gather", "checked evaluation rejects a point in the box: %s", e.msg);
            double ax = alf_gather_axis(g, 0, X, Z), ay = alf_gather_axis(g, 1, Y, Z);
            if (!bad && (!isfinite(ax) || !isfinite(ay)))
                bad = fuzz_fail("gather", "flatland factors %g, %g at (%g, %g, %g)", ax, ay, X, Y, Z);
            /* the occluder's origin: Z = 0, irradiance 0 */
            if (!bad && alf_gather_irradiance(g, d.occ.origin) != 0)
                bad = fuzz_fail("gather", "irradiance at the occluder's origin is not 0");
            /* progressive levels (separable): summed in order, equal to the whole to the bit */
            if (!bad && d.method == ALF_METHOD_SEPARABLE && !p->x.far_field) {
                int L = alf_gather_levels(g);
                double acc = 0;
                for (int l = 0; l < L; l++) acc += alf_gather_axis_level(g, 0, l, X, Z);
                double whole = alf_gather_axis(g, 0, X, Z);
                double part = alf_gather_axis_partial(g, 0, L, acc, alf_gather_axis_points(g, 0, X, Z), Z);
                if (memcmp(&part, &whole, sizeof part))
                    bad = fuzz_fail("gather", "levels summed %.17g != alf_gather_axis %.17g (%d levels)", part, whole, L);
            }
        }
        if (!bad) {
            double J = 0;
            memset(&e, 0, sizeof e);
            if (!alf_gather_eval_local(g, NAN, 0, 1, &J, &e) || !e.msg[0])
                bad = fuzz_fail("gather", "checked evaluation accepts NaN or rejects it without a message");
            else if (!alf_gather_eval_local(g, 0, 0, -1, &J, &e) || !e.msg[0])
                bad = fuzz_fail("gather", "checked evaluation accepts Z < 0 or rejects it without a message");
        }
    }
    alf_gather_destroy(g);
    alf_transformer_destroy(tx);
    alf_transformer_destroy(ty);
    return bad;
}
