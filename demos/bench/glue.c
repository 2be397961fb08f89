/* glue.c - what the bench takes from the engine, through its public API
 * only: a scene's G-buffer (eng_renderer) and its beam (the alf_effect a
 * frame plans with, eng_scene_effect_desc), so the bench measures the
 * receivers the renderer shades. */
#include "bench.h"

#include <stdio.h>
#include <stdlib.h>

eng_renderer *glue_renderer(void)
{
    eng_renderer *r;
    eng_error ee;
    if (eng_renderer_create(&r, &ee)) {
        fprintf(stderr, "alf-bench: %s\n", ee.msg);
        exit(1);
    }
    return r;
}

/* G-buffer of an engine scene at w x h and the given time; borrowed from r
 * until its next call. */
const eng_gbuffer *glue_gbuffer(eng_renderer *r, eng_scene *es, int w, int h, double time)
{
    const eng_gbuffer *gb;
    eng_error ee;
    es->render.w = w, es->render.h = h, es->time = time;
    if (eng_renderer_gbuffer(r, es, &gb, &ee)) {
        fprintf(stderr, "alf-bench: %s: %s\n", es->name, ee.msg);
        return NULL;
    }
    return gb;
}

void glue_beam_make(const eng_scene *es, beam *b)
{
    alf_effect_desc d;
    alf_error ae;
    eng_scene_effect_desc(es, es->render.method, 1, 0, &d);
    if (alf_effect_create(&d, &b->fx, &ae)) {
        fprintf(stderr, "alf-bench: %s: %s\n", es->name, ae.msg);
        exit(1);
    }
}

void glue_beam_free(beam *b)
{
    alf_effect_destroy(b->fx);
    b->fx = NULL;
}

/* 1 when world point w is inside the beam; local gets it in the occluder
 * frame either way (the bench's gathers take local coordinates). */
int glue_beam_test(const beam *b, const double w[3], double local[3])
{
    alf_effect_to_local(b->fx, w, local);
    return alf_effect_in_beam(b->fx, w);
}
