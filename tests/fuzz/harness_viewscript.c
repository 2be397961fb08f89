/* harness_viewscript.c - alf-view's script parser (script_load in
 * demos/alf-view.c) from any bytes. The parser is static in the program and
 * tied to its key table, so this file includes the program whole, its main
 * renamed, rather than moving code out of it; the input goes to a file in
 * the scratch directory, as a user's --script would. Properties: a rejected
 * script exits 2 with a message on stderr naming the file; an accepted one
 * gives events sorted by frame, each of a known kind, a key alf-view handles,
 * and arguments in the documented ranges. */
#define main alf_view_main_unused
#include "../../demos/alf-view.c"
#undef main
#include "fuzz.h"
#include <limits.h>

static script_event *events;
static int nevents;

static int load_main(int argc, char **argv)
{
    (void)argc;
    events = NULL, nevents = 0;
    return script_load(argv[1], &events, &nevents);
}

int fuzz_viewscript(const uint8_t *data, size_t size)
{
    char path[PATH_MAX];
    if (fuzz_write_scratch("fuzz.txt", data, size, path)) return fuzz_fail("viewscript", "cannot write the scratch file");
    /* key names resolve through SDL's keyboard state: alf-view initialises
     * SDL before it reads a script */
    if (!SDL_WasInit(SDL_INIT_VIDEO)) {
        SDL_setenv("SDL_VIDEODRIVER", "dummy", 1);
        if (SDL_Init(SDL_INIT_VIDEO)) return fuzz_fail("viewscript", "SDL_Init: %s", SDL_GetError());
    }
    fuzz_argv a = {0};
    a.argc = 2;
    a.argv[0] = "alf-view", a.argv[1] = path, a.argv[2] = NULL;
    fuzz_run r;
    fuzz_run_main(load_main, &a, NULL, 0, &r);
    int bad = 0;
    if (r.rc == 2) {
        if (!strstr(r.err, "fuzz.txt:")) bad = fuzz_fail("viewscript", "rejected without a message naming the file: '%s'", r.err);
    } else if (r.rc != 0) {
        bad = fuzz_fail("viewscript", "script_load returned %d", r.rc);
    } else {
        if (r.err_bytes) bad = fuzz_fail("viewscript", "accepted, but wrote to stderr: '%s'", r.err);
        for (int i = 0; i < nevents && !bad; i++) {
            const script_event *e = &events[i];
            if (i && (e->frame < e[-1].frame || (e->frame == e[-1].frame && e->line < e[-1].line)))
                bad = fuzz_fail("viewscript", "event %d out of order", i);
            else if (e->frame < 0 || e->frame > 100000000 || e->line < 1)
                bad = fuzz_fail("viewscript", "event %d: frame %ld line %d", i, e->frame, e->line);
            else if (e->kind == EV_KEY && !key_known(e->key))
                bad = fuzz_fail("viewscript", "event %d: key %d is not one alf-view handles", i, (int)e->key);
            else if (e->kind == EV_DRAG && (abs(e->dx) > 100000 || abs(e->dy) > 100000))
                bad = fuzz_fail("viewscript", "event %d: drag %d %d", i, e->dx, e->dy);
            else if (e->kind == EV_WHEEL && abs(e->dy) > 1000)
                bad = fuzz_fail("viewscript", "event %d: wheel %d", i, e->dy);
            else if (e->kind == EV_TIME && !(fabs(e->t) <= 1e6))
                bad = fuzz_fail("viewscript", "event %d: time %g", i, e->t);
            else if (e->kind != EV_KEY && e->kind != EV_DRAG && e->kind != EV_WHEEL && e->kind != EV_TIME)
                bad = fuzz_fail("viewscript", "event %d: kind %d", i, (int)e->kind);
        }
    }
    free(events);
    events = NULL;
    return bad;
}
