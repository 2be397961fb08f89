/* harness_effect.c - the engine plugin (alf/alf_effect.h) from fuzz bytes:
 * an alf_effect_desc (occluder and source as in harness_gather.c, the
 * wavelengths as a count over a range or as a given spectrum, method,
 * samples, tolerance, an optional world box, beam widening, culling and
 * sidedness), alf_effect_create, a plan from up to 24 fuzzed points (some
 * non-finite, some in front of the occluder) or from a fuzzed world box,
 * then alf_effect_shade and alf_effect_shade_rgb of up to 24 fuzzed points
 * with or without normals. Wavelength counts are kept to 8 but for 1 in 16
 * inputs (up to 64), as the engines' frames use them; the ranges and the
 * caps on cost are harness_gather.c's, and fewer points are shaded where
 * the plan makes a point costly.
 * Properties: rejections carry a message and write nothing; every shaded
 * value is finite and >= 0 where the plan is dark or the point is culled
 * (0 exactly: documented), shading in two slices gives the bytes of one
 * call, and a point in front of the occluder shades to 0. */
#include "fuzz_alf.h"
#include "alf_effect.h"
#include <math.h>
#include <string.h>

#define NP 24

/* table_work (fuzz_alf.h) of a world box, for every wavelength at the
 * shortest (where a table is largest: past the cap there, a longer
 * wavelength's may be just within it); the box in the occluder's frame
 * from its corners. */
static double box_table_work(const alf_effect_desc *d, const alf_box *w, double lmin, int nw, const double samples[2])
{
    if (d->method != ALF_METHOD_AUTO && d->method != ALF_METHOD_TABLE) return 0;
    double u[3], v[3], n[3], lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    if (alf_occluder_frame(&d->occ, u, v, n, NULL)) return 0;
    for (int c = 0; c < 8; c++) {
        double p[3], l[3] = {0, 0, 0};
        for (int k = 0; k < 3; k++) p[k] = (c >> k & 1 ? w->hi[k] : w->lo[k]) - d->occ.origin[k];
        for (int k = 0; k < 3; k++) l[0] += p[k] * u[k], l[1] += p[k] * v[k], l[2] += p[k] * n[k];
        for (int k = 0; k < 3; k++) lo[k] = fmin(lo[k], l[k]), hi[k] = fmax(hi[k], l[k]);
    }
    double work = 0;
    for (int k = 0; k < 2; k++)
        work += table_work(k ? &d->occ.y : &d->occ.x, lmin, lo[k], hi[k], lo[2], hi[2], d->tol, samples[k], nw > 1);
    return work * (nw > 1 ? nw : 1);
}

static double coord(fuzz_bytes *b, double lo, double hi)
{
    return fuzz_int(b, 0, 15) ? fuzz_range(b, lo, hi) : fuzz_double(b, lo, hi);
}

int fuzz_effect(const uint8_t *data, size_t size)
{
    fuzz_bytes b = {data, size, 0};
    alf_effect_desc d;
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
    if (fuzz_int(&b, 0, 7) == 0) {
        d.spectrum.n = fuzz_int(&b, 0, 15) ? fuzz_int(&b, 1, 8) : fuzz_int(&b, -1, ALF_MAX_WAVELENGTHS + 1);
        int n = d.spectrum.n < 0 ? 0 : d.spectrum.n > ALF_MAX_WAVELENGTHS ? ALF_MAX_WAVELENGTHS : d.spectrum.n;
        for (int l = 0; l < n; l++) {
            d.spectrum.lambda[l] = fuzz_double(&b, 100e-9, 3000e-9);
            for (int c = 0; c < 3; c++) d.spectrum.weight[l][c] = fuzz_double(&b, -1, 2);
        }
    } else {
        d.nwavelengths = fuzz_int(&b, 0, 15) ? fuzz_int(&b, 1, 8) : fuzz_int(&b, -1, ALF_MAX_WAVELENGTHS + 1);
        d.lo_nm = fuzz_double(&b, 100, 3000);
        d.hi_nm = fuzz_double(&b, 100, 3000);
    }
    int m = fuzz_int(&b, 0, 12);
    d.method = m < 12 ? (alf_method)(m % 3) : (alf_method)fuzz_int(&b, -3, 6);
    int s = fuzz_int(&b, 0, 7);
    d.samples = s < 5 ? 0 : s < 7 ? fuzz_int(&b, 1, 512) : fuzz_int(&b, -2, 0);
    int t = fuzz_int(&b, 0, 3);
    d.tol = t < 2 ? 0 : t < 3 ? fuzz_range(&b, 1e-5, 0.5) : fuzz_double(&b, 1e-5, 0.5);
    /* receivers: around a screen at distance z behind the occluder's origin */
    double z = fuzz_range(&b, 1e-3 * MM, 1e8 * MM), side = fuzz_range(&b, 1e-6 * MM, 1e6 * MM);
    double depth = fuzz_int(&b, 0, 1) ? 0 : fuzz_range(&b, 0, z);
    double zmin, amax;
    /* the shortest wavelength (one wavelength: lo_nm alone) */
    double lmin = d.spectrum.n > 0 ? d.spectrum.lambda[0] : (d.nwavelengths == 1 ? d.lo_nm : fmin(d.lo_nm, d.hi_nm)) * 1e-9;
    for (int l = 1; l < d.spectrum.n && l < ALF_MAX_WAVELENGTHS; l++) lmin = fmin(lmin, d.spectrum.lambda[l]);
    /* a range's wavelengths are alf_spectrum_make's, inside it: from
     * lo_nm = 5e-324 they start near 58 nm, and the estimates below made
     * at 5e-324 nm let a 56 s plan through */
    alf_spectrum made;
    if (d.spectrum.n <= 0 && !alf_spectrum_make(&made, d.nwavelengths, d.lo_nm, d.hi_nm, NULL))
        for (int l = 0; l < made.n; l++) lmin = l ? fmin(lmin, made.lambda[l]) : made.lambda[l];
    fuzz_limits(&d.occ, lmin, &zmin, &amax);
    z = far_enough(z, zmin);
    double n[3];
    if (d.src.kind == ALF_SOURCE_POINT) {
        aim_within(&d.occ, &d.src, INFINITY, n);
        double zs = 0;
        for (int k = 0; k < 3; k++) zs += (d.occ.origin[k] - d.src.pos[k]) * n[k];
        double z2 = far_enough(zs, zmin);
        for (int k = 0; k < 3; k++) d.src.pos[k] -= (z2 - zs) * n[k];
    }
    double tilt = aim_within(&d.occ, &d.src, amax, n);
    if (isfinite(z * amax) && side / 2 > z * amax) side = 2 * z * amax;
    /* the receivers' centre: z along the occluder's normal */
    double ctr[3];
    for (int k = 0; k < 3; k++) ctr[k] = d.occ.origin[k] + z * n[k];
    d.has_receivers = fuzz_int(&b, 0, 3) == 0;
    for (int k = 0; k < 3; k++) {
        double c = ctr[k], h = fmax(fabs(n[k]) * depth / 2, side / 2);
        d.receivers.lo[k] = c - h * coord(&b, 0.5, 1.5);
        d.receivers.hi[k] = c + h * coord(&b, 0.5, 1.5);
    }
    int bl = fuzz_int(&b, 0, 3);
    d.beam_lobes = bl < 2 ? 0 : fuzz_double(&b, 1e-3, 1e3);
    d.shade_all = fuzz_int(&b, 0, 3) == 0;
    d.two_sided = fuzz_int(&b, 0, 3) == 0;

    dump_desc(&d.occ, &d.src, d.lo_nm * 1e-9, d.method, d.samples, d.tol, &d.receivers);
    if (getenv("FUZZ_DEBUG"))
        fprintf(stderr, "spectrum n %d nwavelengths %d %g..%g nm has_receivers %d lobes %g all %d two %d\n", d.spectrum.n,
                d.nwavelengths, d.lo_nm, d.hi_nm, d.has_receivers, d.beam_lobes, d.shade_all, d.two_sided);
    if (getenv("FUZZ_DEBUG"))
        for (int l = 0; l < d.spectrum.n && l < ALF_MAX_WAVELENGTHS; l++)
            fprintf(stderr, "  lambda %g weight %g %g %g\n", d.spectrum.lambda[l], d.spectrum.weight[l][0],
                    d.spectrum.weight[l][1], d.spectrum.weight[l][2]);
    /* the planner's work at the shortest wavelength, times the count */
    double zs = 0;
    int nw = d.spectrum.n > 0 ? d.spectrum.n : d.nwavelengths;
    if (d.src.kind == ALF_SOURCE_POINT)
        for (int k = 0; k < 3; k++) zs += (d.occ.origin[k] - d.src.pos[k]) * n[k];
    double work = 0, samples[2] = {d.samples, d.samples};
    if (d.samples == 0)
        for (int k = 0; k < 2; k++) {
            work += plan_work(k ? &d.occ.y : &d.occ.x, NULL, lmin, -side, side, fmax(z - depth, z / 2), tilt, zs, d.tol,
                              &samples[k]);
            samples[k] *= 4;  /* the probe's rounds refine it */
        }
    if (!(work * (nw > 1 ? nw : 1) <= FUZZ_WORK_MAX)) return 0;
    /* the tables of a plan from the desc's box (and below, from a box) */
    if (d.has_receivers && !(box_table_work(&d, &d.receivers, lmin, nw, samples) <= FUZZ_WORK_MAX)) return 0;
    fuzz_caps lim;
    fuzz_caps_init(&lim, data, size);
    d.progress = &lim.hook;
    d.max_bytes = lim.max_bytes;
    alf_effect *fx = (alf_effect *)&d;  /* must be overwritten */
    alf_error e;
    memset(&e, 0, sizeof e);
    alf_result r = alf_effect_create(&d, &fx, &e);
    if (r) {
        int bad = 0;
        if (!(known(r) || (r == ALF_ERR_CANCELLED && lim.fired)) || !e.msg[0])
            bad = fuzz_fail("effect", "create rejected (code %d) without a message", r);
        if (fx) bad = fuzz_fail("effect", "create rejected (%s), but *out is not NULL", e.msg);
        return bad;
    }
    if (!fx) return fuzz_fail("effect", "create accepted without an effect");

    /* points: around the screen, a few anywhere, NaN or in front */
    double pos[3 * NP];
    float nrm[3 * NP];
    int np = fuzz_int(&b, 0, NP);
    for (int i = 0; i < np; i++) {
        for (int k = 0; k < 3; k++) {
            double c = ctr[k], h = fmax(fabs(n[k]) * (depth / 2 + z / 4), side);
            pos[3 * i + k] = c + h * coord(&b, -1, 1);
            nrm[3 * i + k] = (float)(fuzz_int(&b, 0, 7) ? (k == 2 ? -1.0 : 0.0) : fuzz_double(&b, -1, 1));
        }
    }
    int bad = 0, planned = d.has_receivers;
    int how = fuzz_int(&b, 0, 3);
    memset(&e, 0, sizeof e);
    if (how == 0) {
        alf_box wb;
        for (int k = 0; k < 3; k++) {
            double c = ctr[k], h = fmax(fabs(n[k]) * depth / 2, side / 2);
            wb.lo[k] = c - h * coord(&b, 0.5, 1.5);
            wb.hi[k] = c + h * coord(&b, 0.5, 1.5);
        }
        if (!(box_table_work(&d, &wb, lmin, nw, samples) <= FUZZ_WORK_MAX)) {
            alf_effect_destroy(fx);
            return bad;
        }
        r = alf_effect_plan_box(fx, &wb, &e);
    } else if (how < 3) {
        r = alf_effect_plan(fx, np ? pos : NULL, (size_t)np, &e);
    } else {
        r = ALF_OK;  /* no new plan: shade what create planned, or be refused */
    }
    if (r) {
        if (!(known(r) || (r == ALF_ERR_CANCELLED && lim.fired)) || !e.msg[0])
            bad = fuzz_fail("effect", "plan rejected (code %d) without a message", r);
    } else if (how < 3) {
        planned = 1;
    }
    alf_effect_info info;
    alf_effect_get_info(fx, &info);
    int nl = alf_effect_get_nwavelengths(fx);
    if (nl < 1 || nl > ALF_MAX_WAVELENGTHS || info.nwavelengths != nl) bad = fuzz_fail("effect", "%d wavelengths", nl);
    if (planned && !info.planned) bad = fuzz_fail("effect", "a plan succeeded but the effect is not planned");

    /* shading costs samples (times slits: the pair sum) per axis per
     * wavelength per point, three times over: keep it to FUZZ_EVAL_MAX */
    if (info.planned && !info.dark) {
        /* point terms (pinholes) cost as much as samples: without them a
         * brute gather of pinholes by a grating looked free (2 s inputs) */
        double cx = (info.plan.x.samples + info.plan.x.points) * eval_cost(&d.occ.x);
        double cy = (info.plan.y.samples + info.plan.y.points) * eval_cost(&d.occ.y);
        double cost = 3.0 * nl * (d.method == ALF_METHOD_BRUTE ? FUZZ_BRUTE_TERM * cx * cy : cx + cy);
        if (info.plan.x.table_n > 0 && info.plan.y.table_n > 0) cost = 3.0 * nl;
        while (np > 0 && np * cost > FUZZ_EVAL_MAX) np /= 2;
    }
    static float irr[NP * ALF_MAX_WAVELENGTHS], irr2[NP * ALF_MAX_WAVELENGTHS], rgb[3 * NP];
    const float *nn = fuzz_int(&b, 0, 1) ? nrm : NULL;
    size_t nv = (size_t)np * (size_t)nl;
    for (size_t i = 0; i < nv; i++) irr[i] = 12345.0f;
    memset(&e, 0, sizeof e);
    r = bad ? ALF_OK : alf_effect_shade(fx, np ? pos : NULL, nn, (size_t)np, np ? irr : NULL, &e);
    if (bad) {
    } else if (r) {
        if (!e.msg[0]) bad = fuzz_fail("effect", "shade rejected without a message");
        for (size_t i = 0; i < nv && !bad; i++)
            if (irr[i] != 12345.0f) bad = fuzz_fail("effect", "a rejected shade wrote value %zu (%s)", i, e.msg);
        if (info.planned && !bad) bad = fuzz_fail("effect", "shade of a planned effect rejected: %s", e.msg);
    } else {
        for (size_t i = 0; i < nv && !bad; i++)
            if (!isfinite(irr[i])) bad = fuzz_fail("effect", "irradiance %g at point %zu, wavelength %zu", irr[i], i / nl, i % nl);
        for (int i = 0; i < np && !bad; i++) {
            double loc[3] = {0, 0, 0};
            const alf_gather *g = alf_effect_get_gather(fx, 0);
            if (!g) break;
            alf_gather_to_local(g, pos + 3 * i, loc);
            if (!(loc[2] > 0))
                for (int l = 0; l < nl; l++)
                    if (irr[i * nl + l] != 0) bad = fuzz_fail("effect", "point %d in front of the occluder shades to %g", i, irr[i * nl + l]);
        }
        /* two slices, the same bytes */
        int cut = np ? fuzz_int(&b, 0, np) : 0;
        if (!bad && np &&
            (alf_effect_shade(fx, pos, nn, (size_t)cut, irr2, &e) ||
             alf_effect_shade(fx, pos + 3 * cut, nn ? nn + 3 * cut : NULL, (size_t)(np - cut), irr2 + (size_t)cut * nl, &e)))
            bad = fuzz_fail("effect", "a slice is rejected where the whole was not: %s", e.msg);
        if (!bad && np && memcmp(irr, irr2, nv * sizeof *irr))
            bad = fuzz_fail("effect", "two slices (cut at %d of %d) differ from one call", cut, np);
        memset(&e, 0, sizeof e);
        if (!bad && alf_effect_shade_rgb(fx, np ? pos : NULL, nn, (size_t)np, np ? rgb : NULL, &e))
            bad = fuzz_fail("effect", "shade_rgb rejected where shade was not: %s", e.msg);
        for (int i = 0; i < 3 * np && !bad; i++)
            if (!isfinite(rgb[i]))
                bad = fuzz_fail("effect", "rgb %g at point %d (irradiance %g)", rgb[i], i / 3, irr[(i / 3) * nl]);
    }
    alf_effect_destroy(fx);
    return bad;
}
