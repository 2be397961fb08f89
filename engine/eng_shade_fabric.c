/* eng_shade_fabric.c - the fabric: a distant light seen through the curtain
 * spreads into the curtain's far-field pattern around its direction. The
 * pattern depends on angle only (the rendered point's pattern applied to the
 * whole scene): per axis F(theta) = Z Ix(theta Z, Z) at a Fraunhofer
 * distance Z (alf_fraunhofer_distance), so that F(theta_x) F(theta_y) is
 * irradiance times Z^2, per steradian. */
#include "eng_shade.h"
#include <stdlib.h>
#include <string.h>

/* The receivers reach 2.2 times the half field of view: every light the
 * camera sees, plus the pattern around it to the frame's far edge. */
#define FABRIC_REACH 2.2
/* The fabric's default tolerance: a picture, not a measurement. */
#define FABRIC_TOL 1e-3

eng_result eng_fabric_desc(const eng_scene *s, int w, int h, double lam, alf_gather_desc *d, double *Z, eng_error *err)
{
    double ty = tan(0.5 * s->camera.fovy), asp = s->camera.aspect > 0 ? s->camera.aspect : (double)w / h;
    double tx = ty * asp, W = fmax(s->occluder.x.width, s->occluder.y.width);
    *Z = alf_fraunhofer_distance(W, lam);
    memset(d, 0, sizeof *d); /* a key for alf_gather_set */
    memcpy(&d->occ, &s->occluder, sizeof d->occ);
    double fu[3], fv[3];
    d->src.kind = ALF_SOURCE_PLANE;
    alf_error fe;
    if (alf_occluder_frame(&d->occ, fu, fv, d->src.dir, &fe)) return eng_fail_alf(err, &fe, "%s", s->name);
    d->lambda = lam;
    d->method = ALF_METHOD_SEPARABLE;
    d->samples = s->render.samples;
    d->tol = s->render.tol > 0 ? s->render.tol : FABRIC_TOL;
    d->max_bytes = s->render.max_bytes;
    double reach = FABRIC_REACH * fmax(tx, ty);
    d->receivers.lo[0] = d->receivers.lo[1] = -reach * *Z;
    d->receivers.hi[0] = d->receivers.hi[1] = reach * *Z;
    d->receivers.lo[2] = d->receivers.hi[2] = *Z;
    return ENG_OK;
}

/* Per light and wavelength, F along the frame's columns and rows into the
 * renderer's fabric_fx[(L nl + l) w + i] and fabric_fy[(L nl + l) h + j]. */
static eng_result fabric_prepare(eng_renderer *r, const eng_scene *s, eng_frame *f, eng_error *err)
{
    int w = f->w, h = f->h, nl = s->spectrum.n, nL = s->nlights;
    double right[3], up[3], fwd[3], Z[ALF_MAX_WAVELENGTHS];
    eng_camera_basis(&s->camera, right, up, fwd);
    double ty = tan(0.5 * s->camera.fovy), asp = s->camera.aspect > 0 ? s->camera.aspect : (double)w / h;
    double tx = ty * asp;
    alf_gather_desc d[ALF_MAX_WAVELENGTHS];
    for (int l = 0; l < nl; l++) {
        eng_result e = eng_fabric_desc(s, w, h, s->spectrum.lambda[l], &d[l], &Z[l], err);
        if (e) return e;
        d[l].progress = r->progress; /* the set keys descs without it */
    }
    alf_error ae;
    if (alf_gather_set_update(r->fabric, d, nl, &f->gathers_reused, &f->gathers_planned, &ae))
        return eng_fail_alf(err, &ae, "%s", s->name);
    f->plan = *alf_gather_get_plan(alf_gather_set_get(r->fabric, 0));
    size_t per = (size_t)nL * nl;
    if (!eng_grow((void **)&r->fabric_fx, &r->fabric_nx, per * (size_t)w, sizeof *r->fabric_fx) ||
        !eng_grow((void **)&r->fabric_fy, &r->fabric_ny, per * (size_t)h, sizeof *r->fabric_fy))
        return eng_fail(err, ENG_ERR_ALLOC, "fabric: out of memory");
    for (int l = 0; l < nl; l++) {
        const alf_gather *g = alf_gather_set_get(r->fabric, l);
        double z = Z[l];
        for (int L = 0; L < nL; L++) {
            double dl[3];
            for (int k = 0; k < 3; k++) dl[k] = s->lights[L].pos[k] - s->camera.eye[k];
            double dz = eng_dot3(dl, fwd);
            /* occluder frame: x = camera right, y = camera down */
            double ox = eng_dot3(dl, right) / dz, oy = -eng_dot3(dl, up) / dz;
            double *cx = r->fabric_fx + ((size_t)L * nl + l) * (size_t)w, *cy = r->fabric_fy + ((size_t)L * nl + l) * (size_t)h;
#pragma omp parallel for schedule(static)
            for (int i = 0; i < w; i++) {
                double th = (2.0 * (i + 0.5) / w - 1) * tx - ox;
                cx[i] = z * alf_gather_axis(g, 0, th * z, z);
            }
#pragma omp parallel for schedule(static)
            for (int j = 0; j < h; j++) {
                double th = -(1 - 2.0 * (j + 0.5) / h) * ty - oy;
                cy[j] = z * alf_gather_axis(g, 1, th * z, z);
            }
        }
    }
    return ENG_OK;
}

/* Power per steradian E I Z^2 over the pupil (the tile) is the radiance a
 * pixel sees: E F(theta_x) F(theta_y) / (Wx Wy). */
static void fabric_tile(const eng_renderer *r, const eng_scene *s, eng_frame *f, eng_rect rect, eng_shade_stats *st)
{
    (void)st;
    const eng_gbuffer *gb = r->gb;
    int w = f->w, h = f->h, nl = s->spectrum.n, nL = s->nlights;
    double pupil = 1.0 / (s->occluder.x.width * s->occluder.y.width);
    for (int j = rect.y0; j < rect.y1; j++)
        for (int i = rect.x0; i < rect.x1; i++) {
            size_t k = (size_t)j * w + i;
            double irr[ALF_MAX_WAVELENGTHS] = {0}, rgb[3] = {0, 0, 0};
            for (int l = 0; l < nl; l++) f->irr[k * nl + l] = 0;
            for (int L = 0; L < nL; L++) {
                double dl[3], lr[3];
                for (int c = 0; c < 3; c++) dl[c] = s->lights[L].pos[c] - s->camera.eye[c];
                double e = pupil / eng_dot3(dl, dl);
                for (int l = 0; l < nl; l++)
                    irr[l] = r->fabric_fx[((size_t)L * nl + l) * w + i] * r->fabric_fy[((size_t)L * nl + l) * h + j] * e;
                alf_spectrum_resolve(&s->spectrum, irr, lr);
                for (int c = 0; c < 3; c++) rgb[c] += lr[c] * s->lights[L].power[c];
                /* in double, rounded once: the float sum's value, saturated */
                for (int l = 0; l < nl; l++) f->irr[k * nl + l] = eng_float((double)f->irr[k * nl + l] + eng_float(irr[l]));
            }
            if (gb->id[k] >= 0)
                for (int c = 0; c < 3; c++) rgb[c] += gb->albedo[3 * k + c] / ENG_PI * s->ambient[c];
            for (int c = 0; c < 3; c++) f->rgb[3 * k + c] = eng_float(rgb[c]);
        }
}

const eng_shader eng_shader_fabric = {"fabric", fabric_prepare, fabric_tile};
