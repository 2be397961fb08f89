/* rules.c - optical rules shared by the engine, the plugin and the bench:
 * the source in the occluder frame, fringe frequency, Fraunhofer distance,
 * a lens's edge response, and the set of kept gathers. */
#include "internal.h"
#include <omp.h>
#include <stdlib.h>
#include <string.h>

/* The far zone for a renderer's purposes: Fresnel number (W/2)^2/(lambda Z)
 * = 1/400 leaves the Fresnel phase across the opening under 0.8 percent of a
 * cycle. */
#define FRAUNHOFER_FACTOR 100.0
/* Edge response: the LSF's line reaches 40 first zeros past the sensor's
 * edge and at least 80 from the axis, sampled at 8 points per zero spacing;
 * what lies beyond (1/(2 pi^2 k) of the energy past the k-th zero of sinc^2)
 * is added from the LSF's 1/X^2 fall (edge_tail). */
#define EDGE_MARGIN_ZEROS 40.0
#define EDGE_MIN_ZEROS 80.0
#define EDGE_STEPS_PER_ZERO 8.0
/* The tails beyond the line are read off its last two zero spacings. */
#define EDGE_TAIL_ZEROS 2.0

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

alf_result alf_source_local_make(const alf_occluder *occ, const alf_source *src, alf_source_local *dest,
                                 alf_error *err)
{
    if (!occ || !src || !dest)
        return alf__fail(err, ALF_ERR_PARAM, "source frame: %s is NULL", !occ ? "occ" : !src ? "src" : "dest");
    double u[3], v[3], n[3];
    alf_result r = alf_occluder_frame(occ, u, v, n, err);
    if (r) return r;
    memset(dest, 0, sizeof *dest);
    if (src->kind == ALF_SOURCE_PLANE) {
        for (int i = 0; i < 3; i++)
            if ((r = alf__finite(err, "source direction", src->dir[i]))) return r;
        double dir[3];
        if (!alf__scaled_dir(src->dir, dir)) return alf__fail(err, ALF_ERR_PARAM, "plane wave direction is zero");
        double dz = dot3(dir, n);
        if (!(dz > 0.0))
            return alf__fail(err, ALF_ERR_GEOMETRY,
                             "plane wave direction (%g, %g, %g) does not travel through the occluder (n . dir = %g <= 0)",
                             src->dir[0], src->dir[1], src->dir[2], dz);
        /* the tilt, 1 / cos at most: the domain's bound (alf.h) */
        if (!(dz >= ALF_GRAZING_MIN * sqrt(dot3(dir, dir))))
            return alf__fail(err, ALF_ERR_PARAM,
                             "plane wave direction (%g, %g, %g) grazes the occluder (n . dir / |dir| = %g, below %g)",
                             src->dir[0], src->dir[1], src->dir[2], dz / sqrt(dot3(dir, dir)), ALF_GRAZING_MIN);
        dest->th0[0] = dot3(dir, u) / dz;
        dest->th0[1] = dot3(dir, v) / dz;
        return ALF_OK;
    }
    if (src->kind != ALF_SOURCE_POINT) return alf__fail(err, ALF_ERR_PARAM, "source kind = %d is unknown", (int)src->kind);
    for (int i = 0; i < 3; i++)
        if ((r = alf__coord(err, "source position", src->pos[i])) || (r = alf__coord(err, "occluder origin", occ->origin[i])))
            return r;
    double d[3] = {src->pos[0] - occ->origin[0], src->pos[1] - occ->origin[1], src->pos[2] - occ->origin[2]};
    double z = dot3(d, n);
    if (!(z < 0.0))
        return alf__fail(err, ALF_ERR_GEOMETRY, "point source is not in front of the occluder (its Z = %g m must be < 0)",
                         z);
    if ((r = alf__length(err, "point source's distance before the occluder", -z))) return r;
    dest->point = 1;
    dest->zs = -z;
    dest->xs[0] = dot3(d, u);
    dest->xs[1] = dot3(d, v);
    /* the ray from the source through the occluder's origin */
    dest->th0[0] = -dest->xs[0] / dest->zs;
    dest->th0[1] = -dest->xs[1] / dest->zs;
    return ALF_OK;
}

double alf_fringe_frequency(double span, double lambda, double Z) { return span / (lambda * Z); }

double alf_fraunhofer_distance(double width, double lambda) { return FRAUNHOFER_FACTOR * width * width / lambda; }

/* ------------------------------------------------------------ edge response */

alf_result alf_edge_desc(const alf_occluder *occ, const alf_source *src, double lambda, double Z, double sensor_width,
                         int samples, double tol, alf_gather_desc *dest, alf_error *err)
{
    alf_result r;
    if (!occ || !src || !dest)
        return alf__fail(err, ALF_ERR_PARAM, "edge response: %s is NULL", !occ ? "occ" : !src ? "src" : "dest");
    if ((r = alf__length(err, "edge response: wavelength", lambda)) ||
        (r = alf__length(err, "edge response: sensor distance", Z)) ||
        (r = alf__length(err, "edge response: sensor width", sensor_width)) ||
        (r = alf__length(err, "edge response: aperture occ.x.width", occ->x.width)))
        return r;
    double a = occ->x.width, z0 = lambda * Z / a;
    double R = fmax(0.5 * sensor_width + EDGE_MARGIN_ZEROS * z0, EDGE_MIN_ZEROS * z0), h = z0 / EDGE_STEPS_PER_ZERO;
    memset(dest, 0, sizeof *dest); /* a key for alf_gather_set: padding too */
    memcpy(&dest->occ, occ, sizeof dest->occ);
    dest->occ.y.kind = ALF_TX_OPEN;
    memcpy(&dest->src, src, sizeof dest->src);
    dest->lambda = lambda;
    dest->method = ALF_METHOD_SEPARABLE;
    dest->samples = samples;
    dest->tol = tol;
    dest->receivers.lo[0] = -R, dest->receivers.hi[0] = R;
    dest->receivers.lo[2] = dest->receivers.hi[2] = Z;
    dest->receiver_count = (long)ceil(2 * R / h) + 1; /* the line spread function's points */
    return ALF_OK;
}

/* The LSF's tail beyond the line, int_R^inf LSF: far from the axis a
 * pupil's line spread falls as C / X^2 (its sinc^2 envelope, sin^2 averaging
 * 1/2), so the tail is C / R, with C the mean of LSF X^2 over the last
 * EDGE_TAIL_ZEROS zero spacings (sign: +1 the right end, -1 the left). */
static double edge_tail(const double *lsf, int n, double R, double h, double z0, int side)
{
    int m = (int)ceil(EDGE_TAIL_ZEROS * z0 / h);
    if (m > n / 4) m = n / 4;
    double c = 0;
    for (int q = 0; q < m; q++) {
        int i = side > 0 ? n - 1 - q : q;
        double X = -R + i * h;
        c += lsf[i] * X * X;
    }
    return m > 0 ? c / m / R : 0;
}

alf_result alf_edge_response(const alf_gather_desc *d, const alf_gather *g, double sensor_width, int w, double *row,
                             alf_error *err)
{
    if (!d || !g || !row) return alf__fail(err, ALF_ERR_PARAM, "edge response: %s is NULL", !d ? "d" : !g ? "g" : "row");
    if (w < 1) return alf__fail(err, ALF_ERR_PARAM, "edge response: w = %d columns must be >= 1", w);
    double Z = d->receivers.lo[2], R = d->receivers.hi[0], z0 = d->lambda * Z / d->occ.x.width;
    double h = z0 / EDGE_STEPS_PER_ZERO;
    int n = (int)ceil(2 * R / h) + 1;
    double *cum = malloc(sizeof *cum * (size_t)n), *lsf = malloc(sizeof *lsf * (size_t)n);
    if (!cum || !lsf) {
        free(cum), free(lsf);
        return alf__fail(err, ALF_ERR_ALLOC, "edge response: out of memory for %d points", n);
    }
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++) lsf[i] = alf_gather_axis(g, 0, -R + i * h, Z);
    /* the running integral from -infinity: the left tail, then the
     * trapezoid rule with its end correction h^2/12 (f'_k - f'_k+1), f' by
     * central differences, so the sum is fourth order like the read below */
    double left = edge_tail(lsf, n, R, h, z0, -1), right = edge_tail(lsf, n, R, h, z0, 1);
    cum[0] = left;
    for (int i = 1; i < n; i++) {
        double d0 = i >= 2 ? (lsf[i] - lsf[i - 2]) / (2 * h) : (lsf[i] - lsf[i - 1]) / h;
        double d1 = i + 1 < n ? (lsf[i + 1] - lsf[i - 1]) / (2 * h) : (lsf[i] - lsf[i - 1]) / h;
        cum[i] = cum[i - 1] + 0.5 * h * (lsf[i - 1] + lsf[i]) + h * h / 12 * (d0 - d1);
    }
    double total = cum[n - 1] + right;
    for (int i = 0; i < w; i++) {
        double X = -0.5 * sensor_width + (i + 0.5) * sensor_width / w, u = (X + R) / h;
        int k = (int)floor(u);
        double e;
        if (k < 0) e = left;
        else if (k >= n - 1) e = cum[n - 1];
        else {
            /* cubic Hermite between the nodes: E and its derivative, the LSF */
            double t = u - k, t2 = t * t, t3 = t2 * t;
            e = (2 * t3 - 3 * t2 + 1) * cum[k] + (t3 - 2 * t2 + t) * h * lsf[k] + (-2 * t3 + 3 * t2) * cum[k + 1] +
                (t3 - t2) * h * lsf[k + 1];
        }
        row[i] = e / total;
    }
    free(cum), free(lsf);
    return ALF_OK;
}

/* ------------------------------------------------------------ kept gathers */

typedef struct kept {
    alf_gather_desc d;
    alf_gather *g;
} kept;

struct alf_gather_set {
    int n;
    kept k[ALF_GATHER_SET_MAX];
};

alf_result alf_gather_set_create(alf_gather_set **out, alf_error *err)
{
    if (!out) return alf__fail(err, ALF_ERR_PARAM, "gather set: out is NULL");
    *out = calloc(1, sizeof **out);
    return *out ? ALF_OK : alf__fail(err, ALF_ERR_ALLOC, "gather set: out of memory");
}

void alf_gather_set_clear(alf_gather_set *s)
{
    if (!s) return;
    for (int i = 0; i < s->n; i++) alf_gather_destroy(s->k[i].g);
    s->n = 0;
}

void alf_gather_set_destroy(alf_gather_set *s)
{
    alf_gather_set_clear(s);
    free(s);
}

/* The desc as the set keys it: the progress hook and the memory cap are no
 * part of a plan. */
static alf_gather_desc set_key(const alf_gather_desc *d)
{
    alf_gather_desc k;
    memcpy(&k, d, sizeof k); /* padding too: the set compares bytes */
    k.progress = NULL;
    k.max_bytes = 0.0;
    return k;
}

double alf__gather_set_bytes(void) { return alf__alloc(sizeof(alf_gather_set)); }

alf_result alf_gather_set_update(alf_gather_set *s, const alf_gather_desc *descs, int n, int *kept_out,
                                 int *planned_out, alf_error *err)
{
    return alf__gather_set_update(s, descs, n, alf__gather_set_bytes(), "descs[0].max_bytes", kept_out, planned_out,
                                  err);
}

/* Bytes of the gathers in next[0 .. n) made or kept so far. */
static double set_held(const kept *next, int n)
{
    double b = 0.0;
    for (int i = 0; i < n; i++)
        if (next[i].g) b += alf_gather_get_plan(next[i].g)->bytes;
    return b;
}

alf_result alf__gather_set_update(alf_gather_set *s, const alf_gather_desc *descs, int n, double base,
                                  const char *field, int *kept_out, int *planned_out, alf_error *err)
{
    if (!s || (n > 0 && !descs))
        return alf__fail(err, ALF_ERR_PARAM, "gather set update: %s is NULL", !s ? "the set" : "descs");
    if (n < 0 || n > ALF_GATHER_SET_MAX)
        return alf__fail(err, ALF_ERR_PARAM, "gather set update: n = %d is outside [0, %d]", n, ALF_GATHER_SET_MAX);
    double cap = 0.0;
    alf_result r0 = n > 0 ? alf__max_bytes(err, field, descs[0].max_bytes, &cap) : ALF_OK;
    if (r0) return r0;
    kept next[ALF_GATHER_SET_MAX];
    int taken[ALF_GATHER_SET_MAX] = {0}, nk = 0, np = 0;
    for (int i = 0; i < n; i++) {
        next[i].d = set_key(&descs[i]);
        next[i].g = NULL;
        for (int j = 0; j < s->n; j++)
            if (!taken[j] && !memcmp(&s->k[j].d, &next[i].d, sizeof next[i].d)) {
                taken[j] = 1;
                next[i].g = s->k[j].g;
                nk++;
                break;
            }
    }
    /* the kept gathers count against the cap first (a smaller cap than they
     * were made under refuses them, as a fresh set would) */
    double held = base + set_held(next, n);
    if (n > 0 && held > cap)
        return alf__fail(err, ALF_ERR_ALLOC, "gather set update: about %.4g MB needed (its structs and %d kept "
                         "gathers), over the memory cap of %.4g MB (%s)", held / (1024.0 * 1024.0), nk,
                         cap / (1024.0 * 1024.0), field);
    /* descs[0]'s hook reports the whole update, a gather made a unit */
    alf__prog pr;
    alf__prog_begin(&pr, n > 0 ? descs[0].progress : NULL, 0.0);
    alf__prog_expect(&pr, n - nk);
    alf_result r = alf__prog_stage(&pr, "planning")
                       ? alf__fail(err, ALF_ERR_CANCELLED, "gather set update: cancelled by the progress hook at its "
                                   "first report")
                       : ALF_OK;
    for (int i = 0; i < n && !r; i++) {
        if (next[i].g) continue;
        alf_gather_desc d = next[i].d;
        alf__share sh;
        d.progress = alf__share_begin(&sh, &pr, np, 1.0);
        d.max_bytes = cap;
        alf_error ge;
        if ((r = alf__gather_create(&d, base + set_held(next, n), field, &next[i].g, &ge)))
            alf__fail(err, r, "gather %d (%.1f nm): %s", i, descs[i].lambda * 1e9, ge.msg);
        else np++;
    }
    if (!r && alf__prog_end(&pr))
        r = alf__fail(err, ALF_ERR_CANCELLED, "gather set update: cancelled by the progress hook at its last report");
    if (r) {
        /* keep what the set had: drop only what this update made */
        for (int q = 0; q < n; q++) {
            int own = 1;
            for (int j = 0; j < s->n; j++) own &= next[q].g != s->k[j].g;
            if (own) alf_gather_destroy(next[q].g);
        }
        return r;
    }
    for (int j = 0; j < s->n; j++)
        if (!taken[j]) alf_gather_destroy(s->k[j].g);
    memcpy(s->k, next, sizeof *next * (size_t)n);
    s->n = n;
    if (kept_out) *kept_out = nk;
    if (planned_out) *planned_out = np;
    return ALF_OK;
}

const alf_gather *alf_gather_set_get(const alf_gather_set *s, int i)
{
    return s && i >= 0 && i < s->n ? s->k[i].g : NULL;
}

int alf_gather_set_count(const alf_gather_set *s) { return s ? s->n : 0; }
