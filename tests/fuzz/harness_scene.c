/* harness_scene.c - scene files (engine/eng_scenefile.c) from any bytes.
 * There is no parse-from-memory entry point, so the input goes to a file in
 * the scratch directory and through eng_scene_load, as a user's file would.
 * Properties: a rejected file gives a known error code and a message that
 * names the file; an accepted scene passes eng_scene_check. */
#include "fuzz.h"
#include "eng_scene.h"
#include <limits.h>
#include <stdlib.h>
#include <string.h>

int fuzz_scene(const uint8_t *data, size_t size)
{
    char path[PATH_MAX];
    if (fuzz_write_scratch("fuzz.json", data, size, path)) return fuzz_fail("scene", "cannot write the scratch file");
    eng_scene *s = malloc(sizeof *s);
    if (!s) return 0;
    eng_error e;
    memset(&e, 0, sizeof e);
    eng_result r = eng_scene_load(path, s, &e);
    int bad = 0;
    if (r) {
        if (r != ENG_ERR_PARSE && r != ENG_ERR_PARAM && r != ENG_ERR_IO && r != ENG_ERR_ALLOC)
            bad = fuzz_fail("scene", "rejected with unknown code %d", (int)r);
        else if (!e.msg[0] || !strstr(e.msg, "fuzz.json"))
            bad = fuzz_fail("scene", "rejected (%s) without a message naming the file: '%s'", eng_result_str(r), e.msg);
    } else if ((r = eng_scene_check(s, &e))) {
        bad = fuzz_fail("scene", "loaded, but eng_scene_check says: %s", e.msg);
    }
    free(s);
    return bad;
}
