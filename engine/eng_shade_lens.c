/* eng_shade_lens.c - the lens: a step edge imaged through the lens onto its
 * sensor, the edge response per wavelength (alf_edge_response), the same in
 * every row; and the colour test over the sensor's columns. */
#include "eng_shade.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The edge response at every wavelength of sp over the sensor's w columns
 * into row[l w + i]; gathers kept in set (NULL: made and freed here),
 * planned under progress (NULL: none). */
static eng_result edge_rows(const eng_scene *s, const alf_spectrum *sp, alf_gather_set *set, alf_gather_desc *descs,
                            int w, double *row, int *kept, int *planned, const alf_progress *progress, eng_error *err)
{
    alf_error ae;
    for (int l = 0; l < sp->n; l++) {
        if (alf_edge_desc(&s->occluder, &s->source, sp->lambda[l], s->focal, s->screen[0], s->render.samples,
                          s->render.tol, &descs[l], &ae))
            return eng_fail_alf(err, &ae, "%s", s->name);
        descs[l].progress = progress;
        descs[l].max_bytes = s->render.max_bytes; /* the set's cap, over all its gathers */
    }
    alf_gather_set *own = NULL;
    if (!set && alf_gather_set_create(&own, &ae)) return eng_fail_alf(err, &ae, "%s", s->name);
    alf_gather_set *use = set ? set : own;
    eng_result e = ENG_OK;
    if (alf_gather_set_update(use, descs, sp->n, kept, planned, &ae)) e = eng_fail_alf(err, &ae, "%s", s->name);
    for (int l = 0; l < sp->n && !e; l++)
        if (alf_edge_response(&descs[l], alf_gather_set_get(use, l), s->screen[0], w, row + (size_t)l * w, &ae))
            e = eng_fail_alf(err, &ae, "%s", s->name);
    alf_gather_set_destroy(own);
    return e;
}

static eng_result lens_prepare(eng_renderer *r, const eng_scene *s, eng_frame *f, eng_error *err)
{
    int w = f->w, nl = s->spectrum.n;
    double *row = malloc(sizeof *row * (size_t)w * (size_t)nl);
    if (!row) return eng_fail(err, ENG_ERR_ALLOC, "lens: out of memory");
    eng_result e = edge_rows(s, &s->spectrum, r->lens, r->lens_desc, w, row, &f->gathers_reused, &f->gathers_planned,
                             r->progress, err);
    if (!e) {
        f->plan = *alf_gather_get_plan(alf_gather_set_get(r->lens, 0));
        for (int l = 0; l < nl; l++)
            for (int i = 0; i < w; i++) f->irr[(size_t)i * nl + l] = eng_float(row[(size_t)l * w + i]);
    }
    free(row);
    return e;
}

/* Every row repeats row 0 of the raw frame, which prepare filled. */
static void lens_tile(const eng_renderer *r, const eng_scene *s, eng_frame *f, eng_rect rect, eng_shade_stats *st)
{
    (void)r, (void)st;
    int nl = f->nl;
    for (int j = rect.y0; j < rect.y1; j++)
        for (int i = rect.x0; i < rect.x1; i++) {
            size_t k = (size_t)j * f->w + i;
            double irr[ALF_MAX_WAVELENGTHS], rgb[3];
            for (int l = 0; l < nl; l++) {
                irr[l] = f->irr[(size_t)i * nl + l];
                if (j) f->irr[k * nl + l] = (float)irr[l];
            }
            alf_spectrum_resolve(&s->spectrum, irr, rgb);
            for (int c = 0; c < 3; c++) f->rgb[3 * k + c] = eng_float(rgb[c]);
        }
}

const eng_shader eng_shader_lens = {"lens", lens_prepare, lens_tile};

/* ---------------------------------------------------------- colour test */

typedef struct lens_probes {
    const eng_scene *s;
    eng_error *err;
} lens_probes;

static alf_result lens_colours(void *user, const alf_spectrum *sp, double *rgb, alf_error *ae)
{
    const lens_probes *u = user;
    int w = u->s->render.w;
    alf_gather_desc descs[ALF_MAX_WAVELENGTHS];
    double *row = malloc(sizeof *row * (size_t)w * (size_t)sp->n);
    if (!row) {
        snprintf(ae->msg, sizeof ae->msg, "lens: out of memory");
        return ae->code = ALF_ERR_ALLOC;
    }
    eng_result e = edge_rows(u->s, sp, NULL, descs, w, row, NULL, NULL, NULL, u->err);
    for (int i = 0; i < w && !e; i++) {
        double irr[ALF_MAX_WAVELENGTHS];
        for (int l = 0; l < sp->n; l++) irr[l] = row[(size_t)l * w + i];
        alf_spectrum_resolve(sp, irr, rgb + 3 * i);
    }
    free(row);
    if (e) {
        snprintf(ae->msg, sizeof ae->msg, "%s", u->err->msg);
        return ae->code = e == ENG_ERR_CANCELLED ? ALF_ERR_CANCELLED
                                                 : (alf_result)(e <= ENG_ERR_UNSUPPORTED ? (int)e : ALF_ERR_PARAM);
    }
    return ALF_OK;
}

eng_result eng_lens_choose(const eng_scene *s, double lo, double hi, double max_de, const alf_progress *progress,
                           alf_spectrum_choice *c, eng_error *err)
{
    eng_error inner;
    lens_probes u = {s, &inner};
    alf_colour_probes p = {(size_t)s->render.w, lens_colours, &u, progress};
    alf_error ae;
    if (alf_spectrum_choose_probes(&p, lo, hi, max_de, c, &ae)) return eng_fail_alf(err, &ae, "%s: wavelengths", s->name);
    size_t len = strlen(c->reason);
    snprintf(c->reason + len, sizeof c->reason - len, " (sensor columns of the edge response)");
    return ENG_OK;
}
