/* gen_scenes.c - writes each built-in scene (eng_scene_builtin) as a complete
 * scene file, assets/scenes/NAME.json, in the format eng_scene_load reads
 * (assets/scenes/README.md). Run it whenever engine/eng_scene.c's built-ins
 * change; tests/test_scenefile.c checks that the files still load to scenes
 * equal to the built-ins.
 *
 *   make gen-scenes                 builds build/gen_scenes, writes build/scenes/NAME.json
 *                                   and names each that differs from assets/scenes
 *   build/gen_scenes [OUTDIR]       (default assets/scenes)
 *
 * Numbers are written in file units (mm, nm, degrees) with the fewest digits
 * that convert back to the built-in's double within 1e-15 relative, so 0.035
 * reads as 0.035 and not 0.035000000000000003. Fields whose zero means
 * "default" are left out when zero, as the loader reads a missing key as zero. */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif
#include "eng_scene.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846

/* Units as the loader converts them: SI = file * scale (degrees: * PI / 180). */
typedef enum unit { U_ONE, U_MM, U_DEG, U_K, U_UM } unit;

static double to_si(double x, unit u)
{
    switch (u) {
    case U_ONE: return x;
    case U_MM: return x * 1e-3;
    case U_DEG: return x * PI / 180;
    case U_K: return x * 1e3;
    case U_UM: return x * 1e-6;
    }
    return x;
}

static double from_si(double x, unit u)
{
    switch (u) {
    case U_ONE: return x;
    case U_MM: return x / 1e-3;
    case U_DEG: return x * 180 / PI;
    case U_K: return x / 1e3;
    case U_UM: return x / 1e-6;
    }
    return x;
}

static int warnings;

static void warn(const char *scene, const char *fmt, const char *what)
{
    fprintf(stderr, "gen_scenes: %s: ", scene);
    fprintf(stderr, fmt, what);
    fprintf(stderr, "\n");
    warnings++;
}

/* The shortest decimal of the file value whose conversion is within rel of
 * si: plain digits where they fit (1000, not 1e+03), else %g. */
static void fmt_num(char *buf, size_t n, double si, unit u, double rel)
{
    if (si == 0) {
        snprintf(buf, n, "0");
        return;
    }
    double x = from_si(si, u);
    if (fabs(x) >= 1e-4 && fabs(x) < 1e15)
        for (int d = 0; d <= 17; d++) {
            snprintf(buf, n, "%.*f", d, x);
            if (fabs(to_si(strtod(buf, NULL), u) - si) <= rel * fabs(si)) return;
        }
    for (int p = 1; p <= 17; p++) {
        snprintf(buf, n, "%.*g", p, x);
        if (fabs(to_si(strtod(buf, NULL), u) - si) <= rel * fabs(si)) return;
    }
    snprintf(buf, n, "%.17g", x);
}

static void fmt_float(char *buf, size_t n, float v)
{
    for (int p = 1; p <= 9; p++) {
        snprintf(buf, n, "%.*g", p, (double)v);
        if ((float)strtod(buf, NULL) == v) return;
    }
    snprintf(buf, n, "%.9g", (double)v);
}

/* ------------------------------------------------------------- emitter */

typedef struct em {
    FILE *fp;
    int depth;
    int count[16];
    int flat[16];
} em;

static void em_sep(em *e)
{
    int d = e->depth;
    if (e->count[d]++) fputc(',', e->fp);
    if (e->flat[d]) {
        if (e->count[d] > 1) fputc(' ', e->fp);
    } else {
        fprintf(e->fp, "\n%*s", 2 * d, "");
    }
}

static void em_key(em *e, const char *k)
{
    em_sep(e);
    fprintf(e->fp, "\"%s\": ", k);
}

static void em_open(em *e, const char *key, char c, int flat)
{
    if (key) em_key(e, key);
    else if (e->depth) em_sep(e);
    fputc(c, e->fp);
    e->depth++;
    e->count[e->depth] = 0;
    e->flat[e->depth] = flat || e->flat[e->depth - 1];
}

static void em_close(em *e, char c)
{
    int d = e->depth--;
    if (!e->flat[d] && e->count[d]) fprintf(e->fp, "\n%*s", 2 * e->depth, "");
    fputc(c, e->fp);
}

static void em_num(em *e, const char *key, double si, unit u)
{
    char b[40];
    fmt_num(b, sizeof b, si, u, 1e-15);
    em_key(e, key);
    fputs(b, e->fp);
}

static void em_vec(em *e, const char *key, const double *v, int n, unit u)
{
    char b[40];
    em_key(e, key);
    fputc('[', e->fp);
    for (int i = 0; i < n; i++) {
        fmt_num(b, sizeof b, v[i], u, 1e-15);
        fprintf(e->fp, "%s%s", i ? ", " : "", b);
    }
    fputc(']', e->fp);
}

static void em_fvec(em *e, const char *key, const float *v, int n)
{
    char b[40];
    em_key(e, key);
    fputc('[', e->fp);
    for (int i = 0; i < n; i++) {
        fmt_float(b, sizeof b, v[i]);
        fprintf(e->fp, "%s%s", i ? ", " : "", b);
    }
    fputc(']', e->fp);
}

static void em_int(em *e, const char *key, long v)
{
    em_key(e, key);
    fprintf(e->fp, "%ld", v);
}

static void em_str(em *e, const char *key, const char *s)
{
    em_key(e, key);
    fputc('"', e->fp);
    for (; *s; s++) {
        if (*s == '"' || *s == '\\') fprintf(e->fp, "\\%c", *s);
        else if ((unsigned char)*s < 0x20) fprintf(e->fp, "\\u%04x", (unsigned char)*s);
        else fputc(*s, e->fp);
    }
    fputc('"', e->fp);
}

static void em_bool(em *e, const char *key, int v)
{
    em_key(e, key);
    fputs(v ? "true" : "false", e->fp);
}

static int nonzero(const double *v, int n)
{
    for (int i = 0; i < n; i++)
        if (v[i] != 0) return 1;
    return 0;
}

/* ------------------------------------------------------------ sections */

static const char *const mesh_type[] = { "plane", "box", "room", "wavy", "obj" };
static const char *const tx_type[] = { "open", "slits", "pinholes", "sin_grating", "bin_grating", "lens", "sampled" };
static const char *const shade_type[] = { "surface", "lens_edge", "fabric" };
static const char *const tone_type[] = { "exposure", "log" };

static int same_camera(const eng_camera *a, const eng_camera *b)
{
    for (int k = 0; k < 3; k++)
        if (a->eye[k] != b->eye[k] || a->target[k] != b->target[k] || a->up[k] != b->up[k]) return 0;
    return a->proj == b->proj && a->fovy == b->fovy && a->aspect == b->aspect && a->sx == b->sx &&
           a->sy == b->sy && a->znear == b->znear && a->zfar == b->zfar;
}

static void write_view(em *e, const eng_scene *s)
{
    const eng_camera *c = &s->camera;
    if (s->planar_screen) {
        double n[3], l = 0;
        for (int k = 0; k < 3; k++) n[k] = c->eye[k] - c->target[k], l += n[k] * n[k];
        for (int k = 0; k < 3; k++) n[k] /= sqrt(l);
        eng_camera again = eng_camera_screen(c->target, n, c->up, s->screen[0], s->screen[1]);
        if (!same_camera(&again, c))
            warn(s->name, "%s", "the planar screen's camera is not eng_camera_screen(target, normal, up, screen)");
        em_open(e, "screen", '{', 1);
        em_vec(e, "size_mm", s->screen, 2, U_MM);
        em_vec(e, "centre_mm", c->target, 3, U_MM);
        em_vec(e, "normal", n, 3, U_ONE);
        if (nonzero(c->up, 3)) em_vec(e, "up", c->up, 3, U_ONE);
        em_close(e, '}');
        return;
    }
    em_open(e, "camera", '{', 0);
    em_str(e, "projection", c->proj == ENG_PROJ_ORTHO ? "ortho" : "perspective");
    em_vec(e, "eye_mm", c->eye, 3, U_MM);
    em_vec(e, "target_mm", c->target, 3, U_MM);
    if (nonzero(c->up, 3)) em_vec(e, "up", c->up, 3, U_ONE);
    if (c->proj == ENG_PROJ_ORTHO) {
        double sz[2] = { c->sx, c->sy };
        em_vec(e, "size_mm", sz, 2, U_MM);
        if (c->fovy || c->aspect) warn(s->name, "%s", "ortho camera's fovy and aspect are not written");
    } else {
        em_num(e, "fovy_deg", c->fovy, U_DEG);
        if (c->aspect) em_num(e, "aspect", c->aspect, U_ONE);
        if (c->sx || c->sy) warn(s->name, "%s", "perspective camera's sx, sy are not written");
    }
    em_num(e, "znear_mm", c->znear, U_MM);
    em_num(e, "zfar_mm", c->zfar, U_MM);
    em_close(e, '}');
}

static void write_mesh(em *e, const char *scene, const eng_mesh_spec *m)
{
    em_open(e, NULL, '{', 0);
    em_str(e, "type", mesh_type[m->kind]);
    switch (m->kind) {
    case ENG_MESH_PLANE: {
        const eng_plane_desc *d = &m->plane;
        double sz[2] = { d->size_u, d->size_v };
        em_vec(e, "centre_mm", d->centre, 3, U_MM);
        if (nonzero(d->u, 3)) em_vec(e, "u", d->u, 3, U_ONE);
        if (nonzero(d->v, 3)) em_vec(e, "v", d->v, 3, U_ONE);
        em_vec(e, "size_mm", sz, 2, U_MM);
        if (d->div_u || d->div_v) {
            em_key(e, "div");
            fprintf(e->fp, "[%d, %d]", d->div_u ? d->div_u : 1, d->div_v ? d->div_v : 1);
        }
        break;
    }
    case ENG_MESH_BOX:
    case ENG_MESH_ROOM:
        em_vec(e, "centre_mm", m->box.centre, 3, U_MM);
        em_vec(e, "size_mm", m->box.size, 3, U_MM);
        if (m->box.div) em_int(e, "div", m->box.div);
        if (m->box.inward) warn(scene, "%s", "box.inward is set; the loader leaves it 0 (the kind decides)");
        break;
    case ENG_MESH_WAVY: {
        const eng_wavy_desc *d = &m->wavy;
        double sz[2] = { d->size_u, d->size_v };
        if (nonzero(d->centre, 3)) em_vec(e, "centre_mm", d->centre, 3, U_MM);
        if (nonzero(d->u, 3)) em_vec(e, "u", d->u, 3, U_ONE);
        if (nonzero(d->v, 3)) em_vec(e, "v", d->v, 3, U_ONE);
        if (nonzero(sz, 2)) em_vec(e, "size_mm", sz, 2, U_MM);
        if (d->res) em_int(e, "res", d->res);
        if (d->nwaves > 0) {
            em_open(e, "waves", '[', 0);
            for (int k = 0; k < d->nwaves && k < ENG_WAVY_MAX_WAVES; k++) {
                const eng_wave *w = &d->waves[k];
                double kk[2] = { w->kx, w->ky };
                em_open(e, NULL, '{', 1);
                em_num(e, "amp_mm", w->amp, U_MM);
                em_vec(e, "k_rad_per_mm", kk, 2, U_K);
                if (w->omega) em_num(e, "omega", w->omega, U_ONE);
                if (w->phase) em_num(e, "phase_deg", w->phase, U_DEG);
                em_close(e, '}');
            }
            em_close(e, ']');
        }
        break;
    }
    case ENG_MESH_OBJ:
        em_str(e, "path", m->obj_path);
        if (m->obj_path[0] != '/')
            warn(scene, "%s", "a relative OBJ path is read relative to the scene file's directory");
        if (m->obj_scale) em_num(e, "scale_mm", m->obj_scale, U_MM);
        if (nonzero(m->obj_offset, 3)) em_vec(e, "offset_mm", m->obj_offset, 3, U_MM);
        break;
    }
    em_fvec(e, "albedo", m->albedo, 3);
    em_close(e, '}');
}

static void write_axis(em *e, const char *scene, const char *key, const alf_tx_desc *d)
{
    em_open(e, key, '{', 1);
    em_str(e, "type", tx_type[d->kind]);
    if (d->center) em_num(e, "center_mm", d->center, U_MM);
    int used_w = 0, used_s = 0, used_c = 0, used_p = 0, used_d = 0, used_m = 0, used_f = 0;
    switch (d->kind) {
    case ALF_TX_OPEN: break;
    case ALF_TX_SLITS:
        used_w = used_c = used_s = 1;
        em_num(e, "width_mm", d->width, U_MM);
        if (d->count) em_int(e, "count", d->count);
        if (d->separation) em_num(e, "separation_mm", d->separation, U_MM);
        break;
    case ALF_TX_PINHOLES:
        used_s = 1;
        em_num(e, "separation_mm", d->separation, U_MM);
        break;
    case ALF_TX_SIN_GRATING:
        used_w = used_p = used_m = 1;
        em_num(e, "width_mm", d->width, U_MM);
        em_num(e, "pitch_mm", d->pitch, U_MM);
        em_num(e, "modulation", d->modulation, U_ONE);
        break;
    case ALF_TX_BIN_GRATING:
        used_w = used_p = used_d = 1;
        em_num(e, "width_mm", d->width, U_MM);
        em_num(e, "pitch_mm", d->pitch, U_MM);
        em_num(e, "duty", d->duty, U_ONE);
        break;
    case ALF_TX_LENS:
        used_w = used_f = 1;
        em_num(e, "width_mm", d->width, U_MM);
        em_num(e, "focal_mm", d->focal, U_MM);
        break;
    case ALF_TX_SAMPLED:
        warn(scene, "%s", "a sampled transformer has no scene-file form");
        break;
    }
    if ((!used_w && d->width) || (!used_s && d->separation) || (!used_c && d->count) || (!used_p && d->pitch) ||
        (!used_d && d->duty) || (!used_m && d->modulation) || (!used_f && d->focal))
        warn(scene, "occluder %s axis has fields its type does not use; they are not written", key);
    em_close(e, '}');
}

/* The band [lo, hi] that alf_spectrum_make turned into these wavelengths. */
static void write_wavelengths(em *e, const eng_scene *s)
{
    const alf_spectrum *sp = &s->spectrum;
    char lo_s[40], hi_s[40];
    em_open(e, "wavelengths", '{', 1);
    if (sp->n == 1) {
        fmt_num(lo_s, sizeof lo_s, sp->lambda[0] * 1e9, U_ONE, 1e-15);
        em_key(e, "nm");
        fputs(lo_s, e->fp);
        em_close(e, '}');
        return;
    }
    double bin = (sp->lambda[sp->n - 1] - sp->lambda[0]) * 1e9 / (sp->n - 1);
    double lo = sp->lambda[0] * 1e9 - 0.5 * bin, hi = sp->lambda[sp->n - 1] * 1e9 + 0.5 * bin;
    /* The recovered ends carry rounding; prefer round numbers that rebuild the same set. */
    for (int pass = 0; pass < 2; pass++) {
        fmt_num(lo_s, sizeof lo_s, lo, U_ONE, pass ? 0 : 1e-11);
        fmt_num(hi_s, sizeof hi_s, hi, U_ONE, pass ? 0 : 1e-11);
        alf_spectrum t;
        if (alf_spectrum_make(&t, sp->n, strtod(lo_s, NULL), strtod(hi_s, NULL), NULL)) continue;
        int same = 1;
        for (int i = 0; i < sp->n; i++) {
            same &= fabs(t.lambda[i] - sp->lambda[i]) <= 1e-14 * sp->lambda[i];
            for (int c = 0; c < 3; c++)
                same &= fabs(t.weight[i][c] - sp->weight[i][c]) <= 1e-13 * (fabs(sp->weight[i][c]) + 1e-3);
        }
        if (same) break;
        if (pass) warn(s->name, "%s", "the spectrum is not one alf_spectrum_make rebuilds");
    }
    if (s->spectrum_auto) em_str(e, "count", "auto"); /* the planner's count, as the built-in */
    else em_int(e, "count", sp->n);
    em_key(e, "from_nm");
    fputs(lo_s, e->fp);
    em_key(e, "to_nm");
    fputs(hi_s, e->fp);
    em_close(e, '}');
}

static void write_scene(FILE *fp, const eng_scene *s)
{
    em e = { .fp = fp };
    em_open(&e, NULL, '{', 0);
    em_str(&e, "name", s->name);
    write_view(&e, s);

    em_open(&e, "meshes", '[', 0);
    for (int i = 0; i < s->nmeshes; i++) write_mesh(&e, s->name, &s->meshes[i]);
    em_close(&e, ']');

    em_open(&e, "lights", '[', 0);
    for (int i = 0; i < s->nlights; i++) {
        em_open(&e, NULL, '{', 1);
        em_vec(&e, "position_mm", s->lights[i].pos, 3, U_MM);
        em_vec(&e, "power", s->lights[i].power, 3, U_ONE);
        em_bool(&e, "visible", s->lights[i].visible);
        em_close(&e, '}');
    }
    em_close(&e, ']');
    em_vec(&e, "ambient", s->ambient, 3, U_ONE);

    if (s->has_occluder) {
        em_open(&e, "occluder", '{', 0);
        em_vec(&e, "origin_mm", s->occluder.origin, 3, U_MM);
        em_vec(&e, "u", s->occluder.u, 3, U_ONE);
        em_vec(&e, "v", s->occluder.v, 3, U_ONE);
        write_axis(&e, s->name, "x", &s->occluder.x);
        write_axis(&e, s->name, "y", &s->occluder.y);
        em_close(&e, '}');

        em_open(&e, "source", '{', 1);
        if (s->source.kind == ALF_SOURCE_POINT) {
            em_str(&e, "type", "point");
            em_vec(&e, "position_mm", s->source.pos, 3, U_MM);
        } else {
            em_str(&e, "type", "plane");
            em_vec(&e, "direction", s->source.dir, 3, U_ONE);
        }
        em_num(&e, "scale", s->source_scale, U_ONE);
        em_close(&e, '}');
    }
    write_wavelengths(&e, s);

    if (s->shading == ENG_SHADE_SURFACE && !s->focal && !s->pixel_pitch) {
        em_str(&e, "shading", "surface");
    } else {
        em_open(&e, "shading", '{', 1);
        em_str(&e, "type", shade_type[s->shading]);
        if (s->focal) em_num(&e, "focal_mm", s->focal, U_MM);
        if (s->pixel_pitch) em_num(&e, "pixel_pitch_um", s->pixel_pitch, U_UM);
        em_close(&e, '}');
    }
    em_num(&e, "time", s->time, U_ONE);
    em_bool(&e, "shadows", s->shadows);

    const eng_render_settings *r = &s->render;
    em_open(&e, "render", '{', 1);
    em_int(&e, "width", r->w);
    em_int(&e, "height", r->h);
    em_str(&e, "method", alf_method_name(r->method));
    if (r->samples) em_int(&e, "samples", r->samples);
    else em_str(&e, "samples", "auto");
    if (r->tol) em_num(&e, "tol", r->tol, U_ONE);
    if (r->exposure) em_num(&e, "exposure", r->exposure, U_ONE);
    else em_str(&e, "exposure", "auto");
    em_str(&e, "tonemap", tone_type[r->tonemap]);
    if (r->log_range) em_num(&e, "log_range", r->log_range, U_ONE);
    if (r->tile) em_int(&e, "tile", r->tile);
    if (r->inset) em_bool(&e, "inset", r->inset);
    em_close(&e, '}');
    em_close(&e, '}');
    fputc('\n', fp);
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : "assets/scenes";
    for (int i = 0; eng_scene_names[i]; i++) {
        eng_scene s;
        eng_error err;
        char path[512], tmp[520];
        if (eng_scene_builtin(eng_scene_names[i], NULL, &s, &err)) {
            fprintf(stderr, "gen_scenes: %s: %s\n", eng_scene_names[i], err.msg);
            return 1;
        }
        snprintf(path, sizeof path, "%s/%s.json", dir, eng_scene_names[i]);
        snprintf(tmp, sizeof tmp, "%s.tmp", path);
        FILE *fp = fopen(tmp, "w");
        if (!fp) {
            perror(tmp);
            return 1;
        }
        write_scene(fp, &s);
        if (fclose(fp) || rename(tmp, path)) {
            perror(path);
            remove(tmp);
            return 1;
        }
        /* The file must read back: a writer and a reader that disagree show here first. */
        eng_scene back;
        if (eng_scene_load(path, &back, &err)) {
            fprintf(stderr, "gen_scenes: %s does not load: %s\n", path, err.msg);
            return 1;
        }
        printf("wrote %s\n", path);
    }
    return warnings ? 1 : 0;
}
