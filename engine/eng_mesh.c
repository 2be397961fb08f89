/* eng_mesh.c - indexed triangle meshes and their generators: plane, box,
 * room and the animated wavy surface. */
#include "eng_internal.h"

#include <stdlib.h>
#include <string.h>

/* |u x v| below this (unit u, v): parallel, no plane to span. */
#define PARALLEL_EPS 1e-9
/* The wavy surface's defaults (eng.h): a 20 cm square of 2 mm quads, 22 of
 * them across the shortest default wave (4.5 cm). */
#define WAVY_SIZE_M 0.2
#define WAVY_RES 100
/* Below this res the wavy fill stays on one thread: too little work to share
 * (each vertex is the same either way). */
#define WAVY_PARALLEL_MIN_RES 64

eng_result eng_mesh_create(int nv, int nt, eng_mesh **out, eng_error *err)
{
    if (!out)
        return eng_fail(err, ENG_ERR_PARAM, "eng_mesh_create: out is NULL");
    *out = NULL;
    if (nv < 0 || nv > ENG_MESH_MAX_ELEMS)
        return eng_fail(err, ENG_ERR_PARAM, "vertex count %d outside [0, %d]", nv, ENG_MESH_MAX_ELEMS);
    if (nt < 0 || nt > ENG_MESH_MAX_ELEMS)
        return eng_fail(err, ENG_ERR_PARAM, "triangle count %d outside [0, %d]", nt, ENG_MESH_MAX_ELEMS);
    eng_mesh *m = calloc(1, sizeof *m);
    if (!m)
        return eng_fail(err, ENG_ERR_ALLOC, "out of memory for a mesh");
    /* +1: a zero-sized calloc may return NULL, which would read as failure. */
    m->pos = calloc((size_t)nv * 3 + 1, sizeof *m->pos);
    m->normal = calloc((size_t)nv * 3 + 1, sizeof *m->normal);
    m->idx = calloc((size_t)nt * 3 + 1, sizeof *m->idx);
    if (!m->pos || !m->normal || !m->idx) {
        eng_mesh_destroy(m);
        return eng_fail(err, ENG_ERR_ALLOC, "out of memory for a mesh of %d vertices, %d triangles",
                        nv, nt);
    }
    m->nv = nv;
    m->nt = nt;
    m->albedo[0] = m->albedo[1] = m->albedo[2] = (float)ENG_DEFAULT_ALBEDO;
    m->id = 0;
    *out = m;
    return ENG_OK;
}

void eng_mesh_destroy(eng_mesh *m)
{
    if (!m)
        return;
    free(m->pos);
    free(m->normal);
    free(m->idx);
    free(m);
}

eng_result eng_mesh_validate(const eng_mesh *m, eng_error *err)
{
    if (!m)
        return eng_fail(err, ENG_ERR_PARAM, "mesh is NULL");
    if (m->nv < 0 || m->nt < 0 || (m->nt > 0 && (!m->pos || !m->normal || !m->idx)))
        return eng_fail(err, ENG_ERR_PARAM, "mesh %d: bad counts (%d vertices, %d triangles) or NULL arrays",
                        m->id, m->nv, m->nt);
    if (m->id < 0)
        return eng_fail(err, ENG_ERR_PARAM, "mesh id %d is negative (-1 marks empty pixels)", m->id);
    for (int k = 0; k < 3; k++)
        if (!isfinite(m->albedo[k]))
            return eng_fail(err, ENG_ERR_PARAM, "mesh %d: albedo[%d] is not finite", m->id, k);
    for (long i = 0; i < 3L * m->nt; i++)
        if (m->idx[i] >= (uint32_t)m->nv)
            return eng_fail(err, ENG_ERR_PARAM, "mesh %d: triangle %ld uses vertex %u of %d",
                            m->id, i / 3, m->idx[i], m->nv);
    for (long i = 0; i < m->nv; i++)
        if (!eng_finite3(m->pos + 3 * i) || !eng_finite3(m->normal + 3 * i))
            return eng_fail(err, ENG_ERR_PARAM, "mesh %d: vertex %ld has a non-finite position or normal",
                            m->id, i);
    return ENG_OK;
}

void eng_mesh_compute_normals(eng_mesh *m)
{
    if (!m)
        return;
    memset(m->normal, 0, sizeof *m->normal * 3 * (size_t)m->nv);
    for (int t = 0; t < m->nt; t++) {
        const uint32_t *ix = m->idx + 3 * t;
        if (ix[0] >= (uint32_t)m->nv || ix[1] >= (uint32_t)m->nv || ix[2] >= (uint32_t)m->nv)
            continue;
        double e1[3], e2[3], n[3];
        eng_sub3(m->pos + 3 * ix[1], m->pos + 3 * ix[0], e1);
        eng_sub3(m->pos + 3 * ix[2], m->pos + 3 * ix[0], e2);
        eng_cross3(e1, e2, n);      /* length = twice the area: area weighting for free */
        if (!eng_finite3(n))
            continue;
        for (int c = 0; c < 3; c++)
            for (int k = 0; k < 3; k++)
                m->normal[3 * ix[c] + k] += n[k];
    }
    for (int i = 0; i < m->nv; i++) {
        double *n = m->normal + 3 * i;
        if (eng_normalize3(n, n) == 0 || !eng_finite3(n))
            n[0] = 0, n[1] = 0, n[2] = 1;
    }
}

/* A (du+1) x (dv+1) vertex grid at centre + off, spanning su along u and sv
 * along v, triangles counter-clockwise seen from u x v. Written as
 * c + off + fu su u + fv sv v with fu in {-1/2 .. 1/2} so that, for axis-aligned
 * u, v and off, each coordinate is c plus one exact term: two faces of a box
 * then produce bit-identical vertices along their common edge. */
static void fill_grid(eng_mesh *m, int v0, int t0, const double c[3], const double off[3],
                      const double u[3], const double v[3], double su, double sv,
                      int du, int dv, const double n[3])
{
    for (int b = 0; b <= dv; b++) {
        double fv = (double)b / dv - 0.5;
        for (int a = 0; a <= du; a++) {
            double fu = (double)a / du - 0.5;
            double *p = m->pos + 3 * (size_t)(v0 + b * (du + 1) + a);
            double *q = m->normal + 3 * (size_t)(v0 + b * (du + 1) + a);
            for (int k = 0; k < 3; k++) {
                p[k] = c[k] + off[k] + (fu * su) * u[k] + (fv * sv) * v[k];
                q[k] = n[k];
            }
        }
    }
    uint32_t *ix = m->idx + 3 * (size_t)t0;
    for (int b = 0; b < dv; b++)
        for (int a = 0; a < du; a++) {
            uint32_t p00 = (uint32_t)(v0 + b * (du + 1) + a), p10 = p00 + 1;
            uint32_t p01 = p00 + (uint32_t)(du + 1), p11 = p01 + 1;
            *ix++ = p00; *ix++ = p10; *ix++ = p11;
            *ix++ = p00; *ix++ = p11; *ix++ = p01;
        }
}

eng_result eng_mesh_plane_create(const eng_plane_desc *d, eng_mesh **out, eng_error *err)
{
    if (!d || !out)
        return eng_fail(err, ENG_ERR_PARAM, "eng_mesh_plane_create: desc or out is NULL");
    *out = NULL;
    double u[3] = { 1, 0, 0 }, v[3] = { 0, 1, 0 }, n[3];
    if (d->u[0] || d->u[1] || d->u[2])
        memcpy(u, d->u, sizeof u);
    if (d->v[0] || d->v[1] || d->v[2])
        memcpy(v, d->v, sizeof v);
    int du = d->div_u ? d->div_u : 1, dv = d->div_v ? d->div_v : 1;
    if (!eng_finite3(d->centre) || !eng_finite3(u) || !eng_finite3(v))
        return eng_fail(err, ENG_ERR_PARAM, "plane: centre, u or v is not finite");
    if (!(d->size_u > 0 && d->size_u < INFINITY) || !(d->size_v > 0 && d->size_v < INFINITY))
        return eng_fail(err, ENG_ERR_PARAM, "plane: size %g x %g must be positive and finite",
                        d->size_u, d->size_v);
    if (du < 1 || du > ENG_MESH_MAX_DIV || dv < 1 || dv > ENG_MESH_MAX_DIV)
        return eng_fail(err, ENG_ERR_PARAM, "plane: divisions %d x %d outside [1, %d]", du, dv, ENG_MESH_MAX_DIV);
    eng_normalize3(u, u);
    eng_normalize3(v, v);
    eng_cross3(u, v, n);
    if (eng_normalize3(n, n) < PARALLEL_EPS)
        return eng_fail(err, ENG_ERR_PARAM, "plane: u and v are parallel");
    eng_result r = eng_mesh_create((du + 1) * (dv + 1), 2 * du * dv, out, err);
    if (r)
        return r;
    static const double zero[3] = { 0, 0, 0 };
    fill_grid(*out, 0, 0, d->centre, zero, u, v, d->size_u, d->size_v, du, dv, n);
    return ENG_OK;
}

eng_result eng_mesh_box_create(const eng_box_desc *d, eng_mesh **out, eng_error *err)
{
    if (!d || !out)
        return eng_fail(err, ENG_ERR_PARAM, "eng_mesh_box_create: desc or out is NULL");
    *out = NULL;
    int div = d->div ? d->div : 1;
    if (!eng_finite3(d->centre))
        return eng_fail(err, ENG_ERR_PARAM, "box: centre is not finite");
    for (int k = 0; k < 3; k++)
        if (!(d->size[k] > 0 && d->size[k] < INFINITY))
            return eng_fail(err, ENG_ERR_PARAM, "box: size[%d] = %g must be positive and finite",
                            k, d->size[k]);
    if (div < 1 || div > ENG_MESH_MAX_DIV)
        return eng_fail(err, ENG_ERR_PARAM, "box: div %d outside [1, %d]", div, ENG_MESH_MAX_DIV);
    int nvf = (div + 1) * (div + 1), ntf = 2 * div * div;
    eng_result r = eng_mesh_create(6 * nvf, 6 * ntf, out, err);
    if (r)
        return r;
    /* Outward faces: normal axis and sign, and in-plane axes with u x v = sign e_axis. */
    static const int face[6][4] = {
        { 0, +1, 1, 2 }, { 0, -1, 2, 1 }, { 1, +1, 2, 0 },
        { 1, -1, 0, 2 }, { 2, +1, 0, 1 }, { 2, -1, 1, 0 },
    };
    for (int f = 0; f < 6; f++) {
        int ax = face[f][0], sg = face[f][1];
        int au = face[f][2], av = face[f][3];
        if (d->inward) {    /* swapped axes: the same quad, wound and facing the other way */
            int t = au; au = av; av = t;
        }
        double u[3] = { 0, 0, 0 }, v[3] = { 0, 0, 0 }, n[3] = { 0, 0, 0 }, off[3] = { 0, 0, 0 };
        u[au] = 1;
        v[av] = 1;
        n[ax] = d->inward ? -sg : sg;
        off[ax] = (0.5 * d->size[ax]) * sg;
        fill_grid(*out, f * nvf, f * ntf, d->centre, off, u, v, d->size[au], d->size[av], div, div, n);
    }
    return ENG_OK;
}

/* ------------------------------------------------------------- wavy mesh */

typedef struct wavy {
    eng_wavy_desc d;        /* with defaults filled in */
    double u[3], v[3], n[3];
} wavy;

static eng_result wavy_resolve(const eng_wavy_desc *in, wavy *w, eng_error *err)
{
    if (!in)
        return eng_fail(err, ENG_ERR_PARAM, "wavy: desc is NULL");
    w->d = *in;
    eng_wavy_desc *d = &w->d;
    if (d->size_u == 0) d->size_u = WAVY_SIZE_M;
    if (d->size_v == 0) d->size_v = WAVY_SIZE_M;
    if (d->res == 0) d->res = WAVY_RES;
    if (d->nwaves == 0) {
        /* Three travelling waves in different directions, long compared with
         * their amplitude so the surface stays gently sloped (|grad h| < 0.5). */
        static const double wl[3] = { 0.100, 0.070, 0.045 }, dir[3] = { 0.0, 1.05, 2.6 };
        static const double amp[3] = { 0.004, 0.003, 0.002 }, hz[3] = { 0.5, 0.7, 1.1 };
        d->nwaves = 3;
        for (int k = 0; k < 3; k++) {
            double kk = 2 * ENG_PI / wl[k];
            d->waves[k] = (eng_wave){ amp[k], kk * cos(dir[k]), kk * sin(dir[k]), 2 * ENG_PI * hz[k], k };
        }
    }
    if (!eng_finite3(d->centre) || !eng_finite3(d->u) || !eng_finite3(d->v))
        return eng_fail(err, ENG_ERR_PARAM, "wavy: centre, u or v is not finite");
    if (!(d->size_u > 0 && d->size_u < INFINITY) || !(d->size_v > 0 && d->size_v < INFINITY))
        return eng_fail(err, ENG_ERR_PARAM, "wavy: size %g x %g must be positive and finite",
                        d->size_u, d->size_v);
    if (d->res < 1 || d->res > ENG_MESH_MAX_DIV)
        return eng_fail(err, ENG_ERR_PARAM, "wavy: res %d outside [1, %d]", d->res, ENG_MESH_MAX_DIV);
    if (d->nwaves < 0 || d->nwaves > ENG_WAVY_MAX_WAVES)
        return eng_fail(err, ENG_ERR_PARAM, "wavy: nwaves %d outside [0, %d]", d->nwaves,
                        ENG_WAVY_MAX_WAVES);
    for (int k = 0; k < d->nwaves; k++) {
        const eng_wave *q = &d->waves[k];
        if (!isfinite(q->amp) || !isfinite(q->kx) || !isfinite(q->ky) || !isfinite(q->omega) ||
            !isfinite(q->phase))
            return eng_fail(err, ENG_ERR_PARAM, "wavy: wave %d has a non-finite parameter", k);
    }
    double u[3] = { 1, 0, 0 }, v[3] = { 0, 1, 0 };
    if (d->u[0] || d->u[1] || d->u[2]) memcpy(u, d->u, sizeof u);
    if (d->v[0] || d->v[1] || d->v[2]) memcpy(v, d->v, sizeof v);
    if (eng_normalize3(u, w->u) == 0)
        return eng_fail(err, ENG_ERR_PARAM, "wavy: u is zero");
    /* The analytic normal -h_x u - h_y v + n assumes an orthonormal frame. */
    double uv = eng_dot3(v, w->u);
    for (int k = 0; k < 3; k++)
        v[k] -= uv * w->u[k];
    if (eng_normalize3(v, w->v) < PARALLEL_EPS)
        return eng_fail(err, ENG_ERR_PARAM, "wavy: u and v are parallel");
    eng_cross3(w->u, w->v, w->n);
    return ENG_OK;
}

static double wavy_h(const eng_wavy_desc *d, double x, double y, double t, double *hx, double *hy)
{
    double h = 0, gx = 0, gy = 0;
    for (int k = 0; k < d->nwaves; k++) {
        const eng_wave *q = &d->waves[k];
        double ph = q->kx * x + q->ky * y - q->omega * t + q->phase;
        double s = sin(ph), c = cos(ph);
        h += q->amp * s;
        gx += q->amp * q->kx * c;
        gy += q->amp * q->ky * c;
    }
    *hx = gx;
    *hy = gy;
    return h;
}

double eng_wavy_height(const eng_wavy_desc *d, double x, double y, double t, double grad[2])
{
    wavy w;
    if (wavy_resolve(d, &w, NULL) != ENG_OK)
        return NAN;
    double gx, gy, h = wavy_h(&w.d, x, y, t, &gx, &gy);
    if (grad)
        grad[0] = gx, grad[1] = gy;
    return h;
}

static void wavy_fill(eng_mesh *m, const wavy *w, double t)
{
    const eng_wavy_desc *d = &w->d;
    int res = d->res;
    /* Each vertex is a pure function of (a, b, t): any split gives the same bits. */
    #pragma omp parallel for schedule(static) if (res >= WAVY_PARALLEL_MIN_RES)
    for (int b = 0; b <= res; b++) {
        double y = ((double)b / res - 0.5) * d->size_v;
        for (int a = 0; a <= res; a++) {
            double x = ((double)a / res - 0.5) * d->size_u, hx, hy;
            double h = wavy_h(d, x, y, t, &hx, &hy);
            double *p = m->pos + 3 * ((size_t)b * (res + 1) + a);
            double *q = m->normal + 3 * ((size_t)b * (res + 1) + a);
            double nn[3];
            for (int k = 0; k < 3; k++) {
                p[k] = d->centre[k] + x * w->u[k] + y * w->v[k] + h * w->n[k];
                nn[k] = -hx * w->u[k] - hy * w->v[k] + w->n[k];
            }
            eng_normalize3(nn, q);
        }
    }
}

eng_result eng_mesh_wavy_create(const eng_wavy_desc *d, double t, eng_mesh **out, eng_error *err)
{
    if (!out)
        return eng_fail(err, ENG_ERR_PARAM, "eng_mesh_wavy_create: out is NULL");
    *out = NULL;
    wavy w;
    eng_result r = wavy_resolve(d, &w, err);
    if (r)
        return r;
    if (!isfinite(t))
        return eng_fail(err, ENG_ERR_PARAM, "wavy: time t = %g is not finite", t);
    int res = w.d.res;
    r = eng_mesh_create((res + 1) * (res + 1), 2 * res * res, out, err);
    if (r)
        return r;
    static const double zero[3] = { 0, 0, 0 };
    /* Topology from the flat grid, then the heights. */
    fill_grid(*out, 0, 0, w.d.centre, zero, w.u, w.v, w.d.size_u, w.d.size_v, res, res, w.n);
    wavy_fill(*out, &w, t);
    return ENG_OK;
}

eng_result eng_mesh_wavy_update(eng_mesh *m, const eng_wavy_desc *d, double t, eng_error *err)
{
    wavy w;
    eng_result r = wavy_resolve(d, &w, err);
    if (r)
        return r;
    if (!m)
        return eng_fail(err, ENG_ERR_PARAM, "wavy update: mesh is NULL");
    if (!isfinite(t))
        return eng_fail(err, ENG_ERR_PARAM, "wavy: time t = %g is not finite", t);
    int res = w.d.res;
    if (m->nv != (res + 1) * (res + 1) || m->nt != 2 * res * res)
        return eng_fail(err, ENG_ERR_PARAM,
                        "wavy update: mesh has %d vertices, desc res %d needs %d", m->nv, res,
                        (res + 1) * (res + 1));
    wavy_fill(m, &w, t);
    return ENG_OK;
}
