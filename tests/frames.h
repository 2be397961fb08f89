/* frames.h - the engine tests' way to get a built-in scene and a frame for
 * it; a failure here is the test's set-up failing, so it exits. */
#ifndef FRAMES_H
#define FRAMES_H
#include "eng_scene.h"
#include <stdio.h>
#include <stdlib.h>

static inline eng_scene scene(const char *name, const eng_scene_overrides *o, int w, int h)
{
    eng_scene s;
    eng_error e;
    if (eng_scene_builtin(name, o, &s, &e)) {
        printf("%s: %s\n", name, e.msg);
        exit(1);
    }
    s.render.w = w, s.render.h = h;
    return s;
}

static inline eng_frame *frame_for(const eng_scene *s)
{
    eng_frame *f;
    eng_error e;
    if (eng_frame_create(s->render.w, s->render.h, s->spectrum.n, &f, &e)) {
        printf("frame %dx%d x %d: %s\n", s->render.w, s->render.h, s->spectrum.n, e.msg);
        exit(1);
    }
    return f;
}
#endif
