/* test_viewexact.c - alf-view picks the model by cost (issue 14): where
 * the planner's exact model fits the frame budget it shows the exact frame
 * every frame, headless deciding by the plan's estimated cost so that frame
 * k of a headless run equals alf-render's frame k byte for byte; where it
 * does not fit, it refines progressively and says why. The programs are
 * those of this test's own build. */
#include "check.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static char bin[512];

static long file_bytes(const char *path, unsigned char **data)
{
    FILE *f = fopen(path, "rb");
    if (!f) return -1;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    *data = malloc((size_t)n + 1);
    if (!*data || fread(*data, 1, (size_t)n, f) != (size_t)n) n = -1;
    fclose(f);
    return n;
}

static int same_file(const char *a, const char *b)
{
    unsigned char *x = NULL, *y = NULL;
    long na = file_bytes(a, &x), nb = file_bytes(b, &y);
    int same = na > 0 && na == nb && !memcmp(x, y, (size_t)na);
    free(x), free(y);
    return same;
}

/* How many of the log's frame lines hold `what`. */
static int lines_with(const char *log, const char *what)
{
    FILE *f = fopen(log, "r");
    char line[4096];
    int n = 0;
    while (f && fgets(line, sizeof line, f)) n += !strncmp(line, "frame ", 6) && strstr(line, what) != NULL;
    if (f) fclose(f);
    return n;
}

#define N 8

static void wavy_exact(void)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd,
             "rm -rf build/tve && mkdir -p build/tve && SDL_VIDEODRIVER=dummy %s/alf-view wavy --headless --frames %d "
             "--dump-dir build/tve/view > build/tve/view.log && %s/alf-render wavy --res 256x256 --frames %d "
             "--out-pattern 'build/tve/r%%04d.png' --quiet > build/tve/render.log",
             bin, N, bin, N);
    int rc = system(cmd);
    int same = 0;
    for (int k = 0; k < N; k++) {
        char a[128], b[128];
        snprintf(a, sizeof a, "build/tve/view/frame%04d.png", k);
        snprintf(b, sizeof b, "build/tve/r%04d.png", k);
        same += same_file(a, b);
    }
    char what[160];
    snprintf(what, sizeof what, "%d of %d frames byte-identical (exit %d)", same, N, rc);
    check_true("wavy headless frame k == alf-render frame k (256^2)", rc == 0 && same == N, what);
    int exact = lines_with("build/tve/view.log", "EXACT: the planner's model, x far field, y far field");
    snprintf(what, sizeof what, "%d of %d status lines", exact, N);
    check_true("wavy: the overlay names the exact model (far field)", exact == N, what);
}

/* A budget the exact frame cannot meet: progressive, with the reason. */
static void over_budget(void)
{
    char cmd[1024];
    FILE *f = fopen("build/tve/wider.txt", "w");
    if (f) fputs("1 key '\n", f), fclose(f); /* the separation one step wider at frame 1 */
    snprintf(cmd, sizeof cmd,
             "SDL_VIDEODRIVER=dummy %s/alf-view young --white --wavelengths 31 --budget-ms 1 --headless --frames 4 "
             "--script build/tve/wider.txt > build/tve/young.log",
             bin);
    int rc = system(cmd);
    int once = lines_with("build/tve/young.log", "> budget 1: changes refine progressively");
    int why = lines_with("build/tve/young.log", "progressive: the exact frame takes");
    int levels = lines_with("build/tve/young.log", "level ");
    char what[160];
    snprintf(what, sizeof what, "exit %d; frame 0 exact once (%d), then %d lines refine (%d give the reason)", rc, once,
             levels, why);
    check_true("young white over a 1 ms budget: a change refines, says why", rc == 0 && once == 1 && why == 3 &&
               levels == 3, what);
    snprintf(cmd, sizeof cmd,
             "SDL_VIDEODRIVER=dummy %s/alf-view young --white --wavelengths 31 --headless --frames 2 > build/tve/young2.log",
             bin);
    rc = system(cmd);
    int exact = lines_with("build/tve/young2.log", "EXACT");
    snprintf(what, sizeof what, "exit %d; %d of 2 lines exact", rc, exact);
    check_true("young white at the default 33 ms budget: exact", rc == 0 && exact == 2, what);
}

int main(int argc, char **argv)
{
    (void)argc;
    check_build_dir(argv[0], bin, sizeof bin);
    wavy_exact();
    over_budget();
    return check_summary("test_viewexact");
}
