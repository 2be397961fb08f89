/* test_view.c - alf-view: a scripted headless session (dumps deterministic
 * across runs and thread counts; fringe period lambda Z / d after the script
 * changes the separation and the wavelength), an empty script converging to
 * alf-render's one-shot separable frame byte for byte, the real window under
 * xvfb-run showing fringes in its screenshot, --record replaying the same
 * frames, bad flags or script lines rejected with exit 2, a key whose plan
 * passes the memory cap rejected like any other, and a window (SDL's dummy
 * driver) refining key changes where the exact frame does not fit, with the
 * box's inset kept out of the sample budget.
 * Runs the programs with system() from the repository root. */
#include "check.h"
#include "eng.h"
#include "eng_scene.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>

#define OUT "build/test_view"
/* The programs of the build this test runs from (build/san for make
 * sanitize): main puts its directory into $TEST_BIN for the shell. */
#define VIEW "\"$TEST_BIN\"/alf-view"
#define RENDER "\"$TEST_BIN\"/alf-render"
/* young at 128x128 on a 20 mm screen: 0.156 mm pixels, fringes 12-18 pixels */
#define YOUNG "young --res 128x128 --screen 20"
#define W 128
#define SCREEN_MM 20.0
#define FRAMES 24

static int run(const char *cmd, const char *err_file)
{
    char full[2048];
    snprintf(full, sizeof full, "( %s ) >/dev/null 2>%s", cmd, err_file ? err_file : "/dev/null");
    int st = system(full);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static int exists(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0;
}

static int file_has(const char *path, const char *needle)
{
    char buf[4096];
    FILE *f = fopen(path, "r");
    if (!f) return 0;
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = 0;
    return strstr(buf, needle) != NULL;
}

static eng_image *load(const char *path)
{
    eng_image *img;
    eng_error e;
    if (eng_image_read_png(path, 3, &img, &e)) {
        printf("     %s\n", e.msg);
        return NULL;
    }
    return img;
}

static eng_image *dump(const char *dir, int k)
{
    char p[512];
    snprintf(p, sizeof p, "%s/frame%04d.png", dir, k);
    return load(p);
}

/* Frames k of two dump directories with equal decoded pixels, counted. */
static int same_dumps(const char *a, const char *b, int n)
{
    int same = 0;
    for (int k = 0; k < n; k++) {
        eng_image *x = dump(a, k), *y = dump(b, k);
        if (x && y && eng_image_hash(x) == eng_image_hash(y)) same++;
        eng_image_destroy(x);
        eng_image_destroy(y);
    }
    return same;
}

static double srgb_decode(double c) { return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4); }

/* Fringe period in pixels along row j: dark fringes (local minima of the
 * linear green channel below a fifth of the nearby peak) within `half` pixels
 * of the centre, placed to sub-pixel by a parabola through three pixels. */
static double fringe_period(const eng_image *img, int j, int half, int *count)
{
    int w = img->w;
    double *v = malloc(sizeof *v * (size_t)w), first = 0, last = 0;
    int n = 0;
    for (int i = 0; i < w; i++) v[i] = srgb_decode(img->pixels[(size_t)j * img->stride + 3 * (size_t)i + 1] / 255.0);
    for (int i = 1; i + 1 < w; i++) {
        if (fabs(i + 0.5 - w / 2.0) > half || !(v[i] < v[i - 1] && v[i] <= v[i + 1])) continue;
        double peak = 0;
        for (int q = i - 10; q <= i + 10; q++)
            if (q >= 0 && q < w && v[q] > peak) peak = v[q];
        if (v[i] > 0.2 * peak) continue;
        double den = v[i - 1] - 2 * v[i] + v[i + 1];
        double x = i + 0.5 + (den > 0 ? 0.5 * (v[i - 1] - v[i + 1]) / den : 0);
        if (n == 0) first = x;
        last = x, n++;
    }
    free(v);
    *count = n;
    return n > 1 ? (last - first) / (n - 1) : NAN;
}

/* The "level L/L ... converged" status of frame k on alf-view's stdout. */
static int converged_at(const char *log, int k)
{
    char line[2048], tag[32];
    snprintf(tag, sizeof tag, "frame %04d:", k);
    FILE *f = fopen(log, "r");
    int c = 0;
    while (f && fgets(line, sizeof line, f))
        if (!strncmp(line, tag, strlen(tag))) c = strstr(line, " converged") != NULL;
    if (f) fclose(f);
    return c;
}

static void scripted(void)
{
    const char *dirs[3] = {OUT "/a1", OUT "/a2", OUT "/a3"};
    const char *env[3] = {"OMP_NUM_THREADS=2", "OMP_NUM_THREADS=2", "OMP_NUM_THREADS=1"};
    int ok = 1;
    for (int r = 0; r < 3; r++) {
        char cmd[1024];
        snprintf(cmd, sizeof cmd,
                 "rm -rf %s && %s " VIEW " " YOUNG " --headless --frames %d --script assets/scripts/young-fringes.txt "
                 "--dump-dir %s > %s.log",
                 dirs[r], env[r], FRAMES, dirs[r], dirs[r]);
        int st = system(cmd);
        if (!WIFEXITED(st) || WEXITSTATUS(st)) printf("     %s: status %d\n", cmd, st), ok = 0;
    }
    check_true("scripted session runs (3 times)", ok, "exit status 0");
    int n = 0;
    for (int k = 0; k < FRAMES + 1; k++) {
        char p[256];
        snprintf(p, sizeof p, "%s/frame%04d.png", dirs[0], k);
        n += exists(p);
    }
    char what[128];
    snprintf(what, sizeof what, "%d dumps for --frames %d", n, FRAMES);
    check_true("scripted session dumps one PNG per frame", n == FRAMES, what);
    int s12 = same_dumps(dirs[0], dirs[1], FRAMES), s13 = same_dumps(dirs[0], dirs[2], FRAMES);
    snprintf(what, sizeof what, "%d of %d frames identical", s12, FRAMES);
    check_true("scripted dumps: run twice, identical pixels", s12 == FRAMES, what);
    snprintf(what, sizeof what, "%d of %d frames identical", s13, FRAMES);
    check_true("scripted dumps: OMP_NUM_THREADS 1 vs 2 identical", s13 == FRAMES, what);

    /* The script: separation 0.2 mm x 1.1^4 at frame 8, 550 + 3 x 10 nm at 16. */
    const struct { int frame; double lambda_nm, d_mm; const char *name; } m[3] = {
        {7, 550, 0.2, "fringe period, d 0.2 mm, 550 nm (frame 7)"},
        {15, 550, 0.2 * 1.1 * 1.1 * 1.1 * 1.1, "fringe period after d x 1.1^4 (frame 15)"},
        {23, 580, 0.2 * 1.1 * 1.1 * 1.1 * 1.1, "fringe period after 580 nm (frame 23)"},
    };
    char log[256];
    snprintf(log, sizeof log, "%s.log", dirs[0]);
    for (int i = 0; i < 3; i++) {
        eng_image *img = dump(dirs[0], m[i].frame);
        double want = m[i].lambda_nm * 1e-6 * 1000.0 / m[i].d_mm / (SCREEN_MM / W), got = NAN;
        int count = 0;
        if (img) got = fringe_period(img, W / 2, 40, &count);
        eng_image_destroy(img);
        check_true("  (frame converged before measuring)", converged_at(log, m[i].frame), "status line says converged");
        printf("     %d dark fringes, period %.3f px, lambda Z / d = %.3f px\n", count, got, want);
        check_le(m[i].name, fabs(got / want - 1), 0.02);
    }
}

/* Mean |difference| per channel, in 1/255. */
static double mean_diff(const eng_image *a, const eng_image *b)
{
    if (!a || !b || a->w != b->w || a->h != b->h) return INFINITY;
    double s = 0;
    for (int j = 0; j < a->h; j++)
        for (int i = 0; i < 3 * a->w; i++)
            s += abs(a->pixels[(size_t)j * a->stride + i] - b->pixels[(size_t)j * b->stride + i]);
    return s / (3.0 * a->w * a->h);
}

static void converges(void)
{
    FILE *f = fopen(OUT "/empty.txt", "w");
    if (f) fputs("0 # nothing happens: a static scene\n", f), fclose(f);
    int rc = run("rm -rf " OUT "/b && " VIEW " " YOUNG " --progressive --headless --frames 10 --script " OUT "/empty.txt --dump-dir " OUT
                 "/b",
                 NULL);
    int rc2 = run(RENDER " " YOUNG " --method separable --levels 4 -o " OUT "/full.png", NULL);
    check_true("empty script and alf-render run", rc == 0 && rc2 == 0, "exit status 0");
    eng_image *full = load(OUT "/full.png"), *last = dump(OUT "/b", 9);
    printf("     error against the full render by frame (mean |d| in 1/255):");
    double prev = INFINITY;
    int monotone = 1;
    for (int k = 0; k < 10; k++) {
        eng_image *img = dump(OUT "/b", k);
        double d = mean_diff(img, full);
        printf(" %.3g", d);
        if (d > prev) monotone = 0;
        prev = d;
        eng_image_destroy(img);
    }
    printf("\n");
    check_true("empty script: error never grows from frame to frame", monotone, "mean |d| non-increasing");
    long differ = -1;
    if (full && last && full->w == last->w && full->h == last->h) {
        differ = 0;
        for (int j = 0; j < full->h; j++)
            for (int i = 0; i < 3 * full->w; i++)
                differ += full->pixels[(size_t)j * full->stride + i] != last->pixels[(size_t)j * last->stride + i];
    }
    char what[160];
    unsigned long long hl = last ? eng_image_hash(last) : 0, hf = full ? eng_image_hash(full) : 0;
    snprintf(what, sizeof what, "%ld channel values differ (hash %016llx vs %016llx)", differ, hl, hf);
    check_true("empty script: last frame == alf-render --method separable --levels 4", differ == 0, what);
    eng_image_destroy(full);
    eng_image_destroy(last);

    /* the same for a 3D scene: wavy paused at t = 0.5 s (a script's time
     * event: exact, unlike 15 steps of 1/30 s) */
    f = fopen(OUT "/still.txt", "w");
    if (f) fputs("0 time 0.5\n0 key Space\n", f), fclose(f);
    rc = run("rm -rf " OUT "/bw && " VIEW " wavy --res 64x48 --progressive --headless --frames 8 --script " OUT "/still.txt --dump-dir " OUT
             "/bw > " OUT "/bw.log",
             NULL);
    rc2 = run(RENDER " wavy --res 64x48 --time 0.5 --method separable --levels 4 -o " OUT "/full_wavy.png", NULL);
    full = load(OUT "/full_wavy.png"), last = dump(OUT "/bw", 7);
    double d = mean_diff(full, last);
    snprintf(what, sizeof what, "status %d %d, converged %d, mean |d| %.3g / 255, hashes %s", rc, rc2,
             converged_at(OUT "/bw.log", 7), d,
             full && last && eng_image_hash(full) == eng_image_hash(last) ? "equal" : "differ");
    check_true("paused wavy converges to alf-render --time 0.5", rc == 0 && rc2 == 0 && full && last &&
               eng_image_hash(full) == eng_image_hash(last), what);
    eng_image_destroy(full);
    eng_image_destroy(last);
}

/* Dark/bright alternations along row j within `half` pixels of the centre,
 * with hysteresis against the nearby peak, and the smallest contrast
 * (max - min) / (max + min) between neighbouring extremes. */
static int alternations(const eng_image *img, int j, int half, double *min_contrast)
{
    int w = img->w, c0 = w / 2, state = 0, n = 0;
    double ext = -1, prev_ext = -1, worst = INFINITY;
    for (int i = c0 - half; i < c0 + half; i++) {
        if (i < 0 || i >= w) continue;
        double v = img->pixels[(size_t)j * img->stride + 3 * (size_t)i + 1], peak = 0;
        for (int q = i - 24; q <= i + 24; q++)
            if (q >= 0 && q < w) peak = fmax(peak, img->pixels[(size_t)j * img->stride + 3 * (size_t)q + 1]);
        int s = v > 0.6 * peak ? 1 : v < 0.3 * peak ? -1 : 0;
        if (s && s != state) {
            if (state) {
                n++;
                if (prev_ext >= 0) {
                    double hi = fmax(ext, prev_ext), lo = fmin(ext, prev_ext);
                    worst = fmin(worst, hi + lo > 0 ? (hi - lo) / (hi + lo) : 0);
                }
                prev_ext = ext;
            }
            state = s, ext = v;
        } else if (s && s == state) {
            ext = s > 0 ? fmax(ext, v) : fmin(ext, v);
        }
    }
    *min_contrast = worst;
    return n;
}

static void window(void)
{
    int have = system("command -v xvfb-run >/dev/null 2>&1") == 0;
    check_true("xvfb-run is installed (Makefile PKGS: xvfb)", have, have ? "found" : "missing: apt-get install xvfb xauth");
    if (!have) return;
    remove(OUT "/shot.png");
    /* 256x256 shown at 2x: separation 0.4 mm puts fringes 17.6 window pixels apart */
    int rc = run("xvfb-run -a " VIEW " young --res 256x256 --screen 40 --separation 0.4 --screenshot " OUT
                 "/shot.png --screenshot-after 8",
                 OUT "/shot_err.txt");
    check_true("window under xvfb-run: screenshot written", rc == 0 && exists(OUT "/shot.png"), rc ? "exit status != 0" : "exit 0");
    eng_image *img = load(OUT "/shot.png");
    if (!img) return;
    double contrast;
    int n = alternations(img, img->h / 2, 120, &contrast);
    char what[128];
    snprintf(what, sizeof what, "%d alternations on the centre row, +-120 px (want >= 10)", n);
    check_true("screenshot shows fringes", n >= 10, what);
    check_le("screenshot fringe contrast: 0.5 <= smallest", 0.5, contrast);
    /* the overlay: light text on a dark panel at the top left */
    long text = 0;
    for (int j = 0; j < 60 && j < img->h; j++)
        for (int i = 0; i < 300 && i < img->w; i++) text += img->pixels[(size_t)j * img->stride + 3 * (size_t)i] > 200;
    snprintf(what, sizeof what, "%ld text pixels in the top-left 300x60", text);
    check_true("screenshot shows the overlay", text > 200, what);
    eng_image_destroy(img);

    /* --record: the window replays a script and records it; the recording
     * replayed headless gives the original script's frames. */
    rc = run("xvfb-run -a " VIEW " box --res 64x64 --frames 30 --budget-samples 0 --script assets/scripts/box-orbit.txt "
             "--record " OUT "/rec.txt",
             OUT "/rec_err.txt");
    int rc2 = run("rm -rf " OUT "/r1 " OUT "/r2 && " VIEW " box --res 64x64 --headless --frames 30 --script "
                  "assets/scripts/box-orbit.txt --dump-dir " OUT "/r1 && " VIEW " box --res 64x64 --headless --frames 30 "
                  "--script " OUT "/rec.txt --dump-dir " OUT "/r2",
                  NULL);
    int same = rc == 0 && rc2 == 0 ? same_dumps(OUT "/r1", OUT "/r2", 30) : 0;
    snprintf(what, sizeof what, "%d of 30 frames identical", same);
    check_true("--record in a window replays to the same frames", same == 30, what);
}

static void bad_input(void)
{
    const struct { const char *args, *needle; } bad[] = {
        {"young --res 0x10 --headless --frames 1", "--res"},
        {"young --res 12 --headless --frames 1", "--res"},
        {"young --budget-ms abc", "--budget-ms"},
        {"young --budget-ms -5", "--budget-ms"},
        {"young --budget-samples 1.5 --headless --frames 1", "--budget-samples"},
        {"young --method fast", "--method"},
        {"young --bogus", "--bogus"},
        {"young --headless", "--frames"},
        {"young --headless --frames 0", "--frames"},
        {"nosuch --headless --frames 1", "nosuch"},
        {"young --separation -1 --headless --frames 1", "--separation"},
        {"young --headless --frames 1 --script build/test_view/nosuch.txt", "nosuch.txt"},
        {"young --headless --frames 1 --screenshot x.png", "--screenshot"},
        {"young --screenshot x.jpg", "x.jpg"},
        {"young --dump-dir " OUT "/bad", "--dump-dir"},
        {"young --screenshot-after 3", "--screenshot-after"},
        {"young --record x.txt --headless --frames 1", "--record"},
        {"assets/scenes/young.json --separation 0.3", "young.json"},
    };
    int n = (int)(sizeof bad / sizeof bad[0]), good = 0;
    for (int i = 0; i < n; i++) {
        char cmd[512];
        snprintf(cmd, sizeof cmd, VIEW " %s", bad[i].args);
        int rc = run(cmd, OUT "/err.txt");
        if (rc == 2 && file_has(OUT "/err.txt", bad[i].needle)) good++;
        else printf("     %s: status %d, message %s '%s'\n", cmd, rc, "lacks", bad[i].needle);
    }
    char what[96];
    snprintf(what, sizeof what, "%d of %d: exit 2, message names the flag", good, n);
    check_true("alf-view rejects bad flags", good == n, what);

    const struct { const char *line, *needle; } lines[] = {
        {"3 kye w", "unknown event kind"},     {"3 key Foo", "unknown key name"}, {"x key w", "FRAME"},
        {"-1 key w", "FRAME"},                 {"3 key", "key needs"},            {"3 drag 1", "drag needs"},
        {"3 drag 1 z", "'z'"},                 {"3 wheel 1.5", "wheel"},          {"3 time nan", "time"},
        {"3 key w w", "unexpected text"},      {"3 key F1", "does nothing"},
    };
    n = (int)(sizeof lines / sizeof lines[0]), good = 0;
    for (int i = 0; i < n; i++) {
        FILE *f = fopen(OUT "/bad.txt", "w");
        if (!f) break;
        fprintf(f, "# a good line first\n0 key w\n%s\n", lines[i].line);
        fclose(f);
        int rc = run("rm -rf " OUT "/bad && " VIEW " young --res 16x16 --headless --frames 2 --script " OUT
                     "/bad.txt --dump-dir " OUT "/bad",
                     OUT "/err.txt");
        if (rc == 2 && file_has(OUT "/err.txt", "bad.txt:3:") && file_has(OUT "/err.txt", lines[i].needle) &&
            !exists(OUT "/bad"))
            good++;
        else printf("     script line '%s': status %d (want 2, 'bad.txt:3:', '%s', no dumps)\n", lines[i].line, rc, lines[i].needle);
    }
    snprintf(what, sizeof what, "%d of %d: exit 2 naming FILE:LINE, nothing dumped", good, n);
    check_true("alf-view rejects bad script lines", good == n, what);
    int rc = run(VIEW " --help", NULL);
    check_true("alf-view --help", rc == 0 && system(VIEW " --help | grep -q 'FRAME key NAME'") == 0, "exit 0, documents the script");
}

/* Line k of alf-view's stdout that starts with "frame K:" into buf, and the
 * line after it (--verbose: the step's times) into next; 0 if none. */
static int frame_line(const char *log, int k, char *buf, char *next, size_t n)
{
    char tag[32];
    snprintf(tag, sizeof tag, "frame %04d:", k);
    FILE *f = fopen(log, "r");
    int found = 0;
    while (f && !found && fgets(buf, (int)n, f))
        if (!strncmp(buf, tag, strlen(tag))) found = 1;
    if (found && next && !fgets(next, (int)n, f)) next[0] = 0;
    if (f) fclose(f);
    return found;
}

/* The number after the first `key` in line, NAN if none. */
static double number_after(const char *line, const char *key)
{
    const char *p = strstr(line, key);
    return p ? strtod(p + strlen(key), NULL) : NAN;
}

/* Keys that change the separation until its table passes a 1.4 MB cap: the
 * refused key leaves the view as it was (the previous frame's pixels, its
 * separation) and says why; the run goes on to exit 0. */
static void memory_refusal(void)
{
    FILE *f = fopen(OUT "/sep.txt", "w");
    if (f) fputs("1 key '\n2 key '\n3 key '\n4 key '\n5 key '\n6 key '\n", f), fclose(f);
    int rc = run("rm -rf " OUT "/m && " VIEW " young --res 64x64 --headless --frames 8 --max-memory 1.4 --script " OUT
                 "/sep.txt --dump-dir " OUT "/m > " OUT "/m.log",
                 OUT "/m_err.txt");
    char line[4096], prev[4096], what[256];
    int k = 1;
    while (k < 8 && frame_line(OUT "/m.log", k, line, NULL, sizeof line) && !strstr(line, "rejected:")) k++;
    int refused = k < 8 && strstr(line, "over the memory cap") != NULL;
    snprintf(what, sizeof what, "exit %d, first refusal at frame %d of 1-7", rc, refused ? k : -1);
    check_true("a key over the memory cap: rejected, the run goes on (exit 0)", rc == 0 && refused, what);
    if (!refused) return;
    frame_line(OUT "/m.log", k - 1, prev, NULL, sizeof prev);
    double d0 = number_after(prev, "sep "), d1 = number_after(line, "sep ");
    eng_image *a = dump(OUT "/m", k - 1), *b = dump(OUT "/m", k);
    int same = a && b && a->w == b->w && a->h == b->h && !memcmp(a->pixels, b->pixels, (size_t)a->stride * a->h);
    snprintf(what, sizeof what, "sep %.4g mm before, %.4g mm after; frames %d and %d %s", d0, d1, k - 1, k,
             same ? "identical" : "differ");
    check_true("the refused key: the view and its pixels stay as they were", same && d0 == d1 && d0 > 0, what);
    eng_image_destroy(a);
    eng_image_destroy(b);
}

/* The buffers' refusal gives its numbers to 4 digits: 1.088 MB against a
 * cap of 1, not "1 MB, over the memory cap of 1 MB". */
static void memory_digits(void)
{
    char what[256];
    int rc = run(VIEW " young --res 64x64 --headless --frames 1 --max-memory 1", OUT "/m_err.txt");
    char *msg = check_slurp(OUT "/m_err.txt", NULL);
    eng_scene_overrides ov;
    eng_scene_overrides_init(&ov);
    eng_scene sc;
    eng_error e;
    double want = NAN, need = msg ? number_after(msg, "needs about ") : NAN, cap = msg ? number_after(msg, "cap of ") : NAN;
    if (!eng_scene_builtin("young", &ov, &sc, &e)) {
        sc.render.w = sc.render.h = 64;
        want = (eng_scene_bytes(&sc) + eng_accum_bytes(&sc)) / 1048576.0;
    }
    snprintf(what, sizeof what, "exit %d: needs %.6g MB (the engine's estimate %.6g), cap %.6g MB", rc, need, want, cap);
    check_true("the buffers' refusal: exit 2, its numbers to 4 digits", rc == 2 && fabs(need / want - 1) < 5e-4 &&
               cap == 1.0 && need > cap, what);
    free(msg);
}

/* A window (SDL's dummy driver) on young 512x512 with a 1 ms budget, which
 * neither the exact frame nor a refining step fits: the first frame is the
 * exact one, judged without its planning (less than the step that made it),
 * and the key after it refines progressively. Later keys may keep the exact
 * frame only where a refining step was measured to cost as much. */
static void window_refines(void)
{
    FILE *f = fopen(OUT "/sep5.txt", "w");
    if (f) fputs("3 key '\n6 key '\n9 key '\n12 key '\n15 key '\n", f), fclose(f);
    int rc = run("SDL_VIDEODRIVER=dummy " VIEW " young --res 512x512 --budget-ms 1 --verbose --frames 18 --script " OUT
                 "/sep5.txt > " OUT "/wr.log",
                 OUT "/wr_err.txt");
    char line[4096], next[4096], what[256];
    int have = frame_line(OUT "/wr.log", 0, line, next, sizeof line);
    double ex = number_after(line, "the exact frame, "), step = number_after(next, "step ");
    snprintf(what, sizeof what, "exit %d; frame 0: exact %.1f ms measured, its step %.1f ms", rc, ex, step);
    check_true("window, 1 ms budget: frame 0 exact, judged without its planning", rc == 0 && have &&
               strstr(line, "EXACT") && strstr(line, "changes refine progressively") && ex > 1 && ex < step, what);
    int refined = 0, justified = 1;
    for (int k = 3; k <= 15; k += 3) {
        if (!frame_line(OUT "/wr.log", k, line, NULL, sizeof line)) justified = 0;
        else if (strstr(line, "refining") && strstr(line, "progressive: the exact frame takes")) refined++;
        else if (k == 3 || !strstr(line, "but <= a refining step's") ||
                 !(number_after(line, "the exact frame every frame, ") <= number_after(line, "a refining step's ")))
            justified = 0;
    }
    snprintf(what, sizeof what, "%d of 5 keys refined; the first refined, any exact one after a step as slow: %s", refined,
             justified ? "yes" : "no");
    check_true("window, 1 ms budget: key changes refine progressively", justified && refined >= 1, what);
}

/* The box refining in a window: its first step renders the inset, timed
 * apart, and the next budget follows budget_update's rule from the step
 * without it (the G-buffer a fixed cost, the rest per sample done). */
static void inset_budget(void)
{
    int rc = run("SDL_VIDEODRIVER=dummy " VIEW " box --progressive --verbose --budget-ms 100 --frames 1 > " OUT "/ib.log",
                 OUT "/ib_err.txt");
    char line[4096], next[4096], what[320];
    int have = frame_line(OUT "/ib.log", 0, line, next, sizeof line);
    double target = number_after(line, "target "), budget = number_after(line, "budget "), did = number_after(line, "did ");
    const char *sp = strstr(line, "  samples ");
    double total = sp && strchr(sp, '/') ? strtod(strchr(sp, '/') + 1, NULL) : NAN;
    double step = number_after(next, "step "), gb = number_after(next, "G-buffer "), inset = number_after(next, "inset ");
    double g = gb > 0 && gb < step ? gb : 0, want[2];
    for (int i = 0; i < 2; i++) {
        double per = (step + (i ? inset : 0) - g) / did, w = (target - g) / per;
        w = fmin(w, fmin(2 * did, total));
        want[i] = w < 1 ? 1 : floor(w);
    }
    snprintf(what, sizeof what, "exit %d: step %.1f ms (G-buffer %.1f), inset %.1f ms, did %.0f: budget %.0f; the rule "
             "gives %.0f without the inset, %.0f with it", rc, step, gb, inset, did, budget, want[0], want[1]);
    check_true("box refining: the inset's time stays out of the budget", rc == 0 && have && inset > 0 && budget > 1 &&
               fabs(budget - want[0]) <= 1, what);
}

static void animated(void)
{
    /* wavy moves every frame: fixed samples and dt = 1/30 s make the dumps
     * independent of the machine and of the thread count */
    int rc = run("rm -rf " OUT "/w1 " OUT "/w2 && OMP_NUM_THREADS=1 " VIEW " wavy --res 64x48 --headless --frames 8 --dump-dir "
                 OUT "/w1 && OMP_NUM_THREADS=2 " VIEW " wavy --res 64x48 --headless --frames 8 --dump-dir " OUT "/w2",
                 NULL);
    int same = rc == 0 ? same_dumps(OUT "/w1", OUT "/w2", 8) : 0;
    eng_image *a = dump(OUT "/w1", 0), *b = dump(OUT "/w1", 7);
    double moved = mean_diff(a, b);
    eng_image_destroy(a);
    eng_image_destroy(b);
    char what[96];
    snprintf(what, sizeof what, "%d of 8 frames identical", same);
    check_true("wavy animation dumps: OMP_NUM_THREADS 1 vs 2", same == 8, what);
    snprintf(what, sizeof what, "frame 0 vs 7: mean |d| %.2f / 255", moved);
    check_true("wavy animates in headless mode", moved > 0.5 && isfinite(moved), what);
}

/* Key c frames the lit spot (issue 14, item 3): after it, the box's
 * near-zone square fills the view, centred - the pixels above half the
 * frame's peak cover 15 to 60 % of it (21 % at level 2 of 4; the room
 * without the key: 87 %, its walls bright) and their centroid is near the
 * middle - and the status line says so. */
static void frame_spot(void)
{
    FILE *f = fopen(OUT "/c.txt", "w");
    if (f) fputs("1 key c\n", f), fclose(f);
    int rc = run("rm -rf " OUT "/c && " VIEW " box --res 64x64 --headless --frames 3 --script " OUT "/c.txt --dump-dir "
                 OUT "/c > " OUT "/c.log",
                 NULL);
    eng_image *img = rc == 0 ? dump(OUT "/c", 2) : NULL;
    double frac = 0, off = 1;
    if (img) {
        int peak = 0;
        for (int j = 0; j < img->h; j++)
            for (int i = 0; i < img->w; i++) peak = fmax(peak, img->pixels[(size_t)j * img->stride + 3 * i + 1]);
        double n = 0, cx = 0, cy = 0;
        for (int j = 0; j < img->h; j++)
            for (int i = 0; i < img->w; i++)
                if (2 * img->pixels[(size_t)j * img->stride + 3 * i + 1] > peak) n++, cx += i + 0.5, cy += j + 0.5;
        frac = n / (img->w * img->h);
        if (n > 0) off = hypot(cx / n - 0.5 * img->w, cy / n - 0.5 * img->h) / img->w;
    }
    char what[200];
    snprintf(what, sizeof what, "exit %d; above half the peak: %.0f %% of the frame, centroid %.3f of the width off "
             "centre", rc, 100 * frac, off);
    check_true("key c frames the lit spot: it fills the view, centred",
               img && frac > 0.15 && frac < 0.6 && off < 0.1 && file_has(OUT "/c.log", "framed the lit spot"), what);
    eng_image_destroy(img);
}

int main(int argc, char **argv)
{
    (void)argc;
    char bin[512], view[600];
    check_build_dir(argv[0], bin, sizeof bin);
    setenv("TEST_BIN", bin, 1);
    snprintf(view, sizeof view, "%s/alf-view", bin);
    if (system("mkdir -p " OUT) != 0) return 1;
    if (!exists(view)) {
        check_true("alf-view exists", 0, view);
        return check_summary("test_view");
    }
    scripted();
    converges();
    window();
    bad_input();
    memory_refusal();
    memory_digits();
    window_refines();
    inset_budget();
    frame_spot();
    animated();
    return check_summary("test_view");
}
