/* test_memory.c - the memory cap (issue 13 item 3): alf_memory_default
 * against /proc/meminfo; the planner's estimate (alf_plan.bytes,
 * alf_effect_info.bytes) against what a counting allocator sees the
 * library allocate, over random plans; a cap equal to the estimate passes
 * with the same bits, one byte less refuses with ALF_ERR_ALLOC, the
 * message giving the estimate and the cap, *out NULL, nothing leaked; and
 * each program's --max-memory refusal: exit 2, nothing on stdout, no file.
 *
 * The counting allocator: this program is linked with malloc, calloc,
 * realloc and free wrapped (the Makefile's -Wl,--wrap), which reroutes
 * every call from this program and the static libalf and libeng into the
 * __wrap_ functions below; each counts malloc_usable_size, what the block
 * really holds, independent of how the planner sizes it. Shared libraries
 * (libgomp, FFTW, libc itself) are not rerouted and not counted. */
#include "alf_effect.h"
#include "check.h"
#include <malloc.h>
#include <stdint.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#define MB (1024.0 * 1024.0)
#define DIR "build/test_memory"

/* ------------------------------------------------------ counting allocator
 * Process-wide by nature: the library's own calls are what it counts. */
static long long live_bytes, peak_bytes;

void *__real_malloc(size_t n);
void *__real_calloc(size_t n, size_t size);
void *__real_realloc(void *p, size_t n);
void __real_free(void *p);

static void count(long long d)
{
    long long v = __atomic_add_fetch(&live_bytes, d, __ATOMIC_RELAXED);
    long long p = __atomic_load_n(&peak_bytes, __ATOMIC_RELAXED);
    while (v > p && !__atomic_compare_exchange_n(&peak_bytes, &p, v, 1, __ATOMIC_RELAXED, __ATOMIC_RELAXED)) {
    }
}

void *__wrap_malloc(size_t n)
{
    void *p = __real_malloc(n);
    if (p) count((long long)malloc_usable_size(p));
    return p;
}

void *__wrap_calloc(size_t n, size_t size)
{
    void *p = __real_calloc(n, size);
    if (p) count((long long)malloc_usable_size(p));
    return p;
}

void *__wrap_realloc(void *q, size_t n)
{
    long long old = q ? (long long)malloc_usable_size(q) : 0;
    void *p = __real_realloc(q, n);
    if (p) count((long long)malloc_usable_size(p) - old);
    else if (n == 0) count(-old);
    return p;
}

void __wrap_free(void *p)
{
    if (p) count(-(long long)malloc_usable_size(p));
    __real_free(p);
}

/* The peak is reset to what is live now: measure from here. */
static long long meter_start(void)
{
    long long l = __atomic_load_n(&live_bytes, __ATOMIC_RELAXED);
    __atomic_store_n(&peak_bytes, l, __ATOMIC_RELAXED);
    return l;
}

static double meter_peak(long long base) { return (double)(__atomic_load_n(&peak_bytes, __ATOMIC_RELAXED) - base); }
static double meter_live(long long base) { return (double)(__atomic_load_n(&live_bytes, __ATOMIC_RELAXED) - base); }

/* ------------------------------------------------------------ the default */

static void default_cap(void)
{
    FILE *f = fopen("/proc/meminfo", "r");
    char line[256];
    double kb = -1;
    while (f && fgets(line, sizeof line, f))
        if (sscanf(line, "MemTotal: %lf kB", &kb) == 1) break;
    if (f) fclose(f);
    double want = kb * 1024.0 / 2.0, page = (double)sysconf(_SC_PAGE_SIZE);
    check_near("alf_memory_default = MemTotal / 2 (within a page)", alf_memory_default(), want, page);
}

/* ------------------------------------------------------------ random plans */

static uint64_t rng = 0x9e3779b97f4a7c15ull;
static double uni(void)
{
    rng = rng * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(rng >> 11) / 9007199254740992.0;
}
static double between(double lo, double hi) { return lo + (hi - lo) * uni(); }
static double log_between(double lo, double hi) { return lo * pow(hi / lo, uni()); }

static alf_tx_desc random_tx(void)
{
    alf_tx_desc t = {0};
    double u = uni();
    if (u < 0.35) {
        t.kind = ALF_TX_SLITS;
        t.width = log_between(10e-6, 200e-6);
        t.count = 1 + (int)(uni() * 6);
        t.separation = t.width * between(2, 6);
    } else if (u < 0.5) {
        t.kind = ALF_TX_BIN_GRATING;
        t.pitch = log_between(20e-6, 100e-6);
        t.duty = between(0.3, 0.7);
        t.width = t.pitch * (4 + (int)(uni() * 12));
    } else if (u < 0.65) {
        t.kind = ALF_TX_SIN_GRATING;
        t.pitch = log_between(20e-6, 100e-6);
        t.modulation = between(0.2, 1);
        t.width = t.pitch * between(4, 16);
    } else if (u < 0.8) {
        t.kind = ALF_TX_LENS;
        t.width = log_between(0.5e-3, 3e-3);
        t.focal = log_between(0.05, 0.5);
    } else {
        t.kind = ALF_TX_OPEN;
    }
    return t;
}

static alf_gather_desc random_desc(void)
{
    alf_gather_desc d = {0};
    d.occ.u[0] = 1, d.occ.v[1] = 1;
    d.occ.x = random_tx();
    d.occ.y = uni() < 0.5 ? random_tx() : (alf_tx_desc){.kind = ALF_TX_SLITS, .width = log_between(20e-6, 1e-3)};
    if (d.occ.x.kind == ALF_TX_OPEN && d.occ.y.kind == ALF_TX_OPEN) d.occ.x = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = 50e-6};
    d.lambda = between(400e-9, 700e-9);
    double z = log_between(0.05, 2.0), X = log_between(1e-3, 20e-3), Y = log_between(1e-3, 20e-3);
    d.receivers = (alf_box){{-X, -Y, z}, {X, Y, uni() < 0.5 ? z : z * between(1.1, 2)}};
    const alf_method m[4] = {ALF_METHOD_AUTO, ALF_METHOD_SEPARABLE, ALF_METHOD_TABLE, ALF_METHOD_BRUTE};
    d.method = m[(int)(uni() * 4)];
    d.tol = pow(10, -between(3, 5));
    if (uni() < 0.2) d.levels = 3;
    double f = uni();
    d.far_field = f < 0.15 ? -1 : f < 0.25 ? 1 : 0;
    /* tables of at most 1e5 nodes: the test stays seconds */
    d.receiver_count = (long)log_between(1e3, 1e5);
    if (uni() < 0.2) d.src = (alf_source){.kind = ALF_SOURCE_POINT, .pos = {0, 0, -0.5}};
    else d.src = (alf_source){.kind = ALF_SOURCE_PLANE, .dir = {between(-0.05, 0.05), 0, 1}};
    return d;
}

typedef struct ratios {
    int n;
    double lo, hi;
} ratios;

static void ratio_add(ratios *r, double q)
{
    r->lo = r->n ? fmin(r->lo, q) : q;
    r->hi = r->n ? fmax(r->hi, q) : q;
    r->n++;
}

static void random_gathers(int count)
{
    ratios r = {0};
    int bad = 0, made = 0;
    char worst[256] = "";
    for (int i = 0; i < count; i++) {
        alf_gather_desc d = random_desc();
        alf_gather *g;
        alf_error e;
        long long base = meter_start();
        alf_result res = alf_gather_create(&d, &g, &e);
        double peak = meter_peak(base), held = meter_live(base);
        if (res) continue; /* a plan the library declines (the sample limit, the exact model's cases) */
        made++;
        double est = alf_gather_get_plan(g)->bytes, q = est / peak;
        ratio_add(&r, q);
        if (!(peak <= est && est <= 2 * peak && held <= peak)) {
            bad++;
            snprintf(worst, sizeof worst, "plan %d (%s, x kind %d, y kind %d): estimate %.0f, peak %.0f, held %.0f", i,
                     alf_method_name(d.method), d.occ.x.kind, d.occ.y.kind, est, peak, held);
        }
        alf_gather_destroy(g);
    }
    char what[400];
    snprintf(what, sizeof what, "%d of %d made, estimate / counted peak in [%.3f, %.3f]; %d outside [1, 2]%s%s", made,
             count, r.lo, r.hi, bad, bad ? ": " : "", worst);
    check_true("gathers: counted peak <= alf_plan.bytes <= 2 x peak", made >= count / 2 && bad == 0, what);
}

static alf_effect_desc effect_desc(int nl, alf_method method)
{
    alf_effect_desc d = {0};
    d.occ.u[0] = 1, d.occ.v[1] = 1;
    d.occ.x = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = 35e-6, .count = 2, .separation = 0.2e-3};
    d.occ.y = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = 35e-6};
    d.src = (alf_source){.kind = ALF_SOURCE_PLANE, .dir = {0, 0, 1}};
    d.nwavelengths = nl;
    d.lo_nm = 400, d.hi_nm = 700;
    d.method = method;
    d.has_receivers = 1;
    d.receivers = (alf_box){{-0.01, -0.01, 0.9}, {0.01, 0.01, 1.1}};
    return d;
}

static void random_effects(void)
{
    ratios r = {0};
    int bad = 0;
    char worst[300] = "";
    const alf_method m[3] = {ALF_METHOD_AUTO, ALF_METHOD_SEPARABLE, ALF_METHOD_TABLE};
    for (int i = 0; i < 6; i++) {
        alf_effect_desc d = effect_desc(3 + (int)(uni() * 6), m[i % 3]); /* 2 cannot be white-balanced */
        d.occ.x.width = log_between(20e-6, 100e-6);
        d.occ.x.count = 1 + (int)(uni() * 4);
        d.receivers.lo[2] = log_between(0.1, 1.0);
        /* a screen: the effect's box plans weigh no receiver count, and a
         * deep box's X x 1/Z tables take seconds */
        d.receivers.hi[2] = d.receivers.lo[2];
        alf_effect *fx;
        alf_error e;
        long long base = meter_start();
        alf_result res = alf_effect_create(&d, &fx, &e);
        double peak = meter_peak(base);
        if (res) {
            bad++;
            snprintf(worst, sizeof worst, "effect %d: %s", i, e.msg);
            continue;
        }
        alf_effect_info info;
        alf_effect_get_info(fx, &info);
        double q = info.bytes / peak;
        ratio_add(&r, q);
        if (!(peak <= info.bytes && info.bytes <= 2 * peak)) {
            bad++;
            snprintf(worst, sizeof worst, "effect %d (%d wavelengths): estimate %.0f, peak %.0f", i, d.nwavelengths,
                     info.bytes, peak);
        }
        alf_effect_destroy(fx);
    }
    char what[400];
    snprintf(what, sizeof what, "6 effects, estimate / counted peak in [%.3f, %.3f]; %d outside [1, 2]%s%s", r.lo, r.hi,
             bad, bad ? ": " : "", worst);
    check_true("effects: counted peak <= alf_effect_info.bytes <= 2 x peak", bad == 0 && r.n == 6, what);
}

/* ------------------------------------------------------------- the refusal */

/* The message's two numbers: "about X MB needed ... over the memory cap of Y MB". */
static int message_numbers(const char *msg, double *about, double *cap)
{
    const char *a = strstr(msg, "about "), *c = strstr(msg, "over the memory cap of ");
    return a && c && sscanf(a, "about %lf MB", about) == 1 && sscanf(c, "over the memory cap of %lf MB", cap) == 1;
}

/* A refusal under `cap`: code, out, the message's numbers and field, and
 * nothing left allocated. */
static void refusal(const char *name, alf_result res, const void *out, const char *msg, double cap, const char *field,
                    double leaked)
{
    double about = 0, got_cap = 0;
    int nums = message_numbers(msg, &about, &got_cap);
    char what[800];
    snprintf(what, sizeof what, "code %d, out %s, leaked %.0f bytes, message numbers %s (about %.6g >= cap %.6g, want "
             "cap %.4g MB): %s", (int)res, out ? "SET" : "NULL", leaked, nums ? "read" : "MISSING", about, got_cap,
             cap / MB, msg);
    check_true(name, res == ALF_ERR_ALLOC && !out && leaked == 0 && nums && about >= got_cap &&
                         fabs(got_cap - cap / MB) <= 5e-4 * cap / MB && strstr(msg, field), what);
}

/* A create under a cap equal to its estimate: made, and n values the same
 * to the bit as without the cap. */
static void made_report(const char *name, double est, alf_result res, const char *msg, int same, int n)
{
    char what[300];
    snprintf(what, sizeof what, "estimate %.0f bytes: %s%d values %s", est, res ? msg : "made, ", n,
             same ? "bit for bit" : "DIFFERENT");
    check_true(name, !res && same, what);
}

static alf_gather_desc young_table(void)
{
    alf_gather_desc d = {0};
    d.occ.u[0] = 1, d.occ.v[1] = 1;
    d.occ.x = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = 35e-6, .count = 2, .separation = 0.2e-3};
    d.occ.y = (alf_tx_desc){.kind = ALF_TX_SLITS, .width = 35e-6};
    d.src = (alf_source){.kind = ALF_SOURCE_PLANE, .dir = {0, 0, 1}};
    d.lambda = 550e-9;
    d.method = ALF_METHOD_TABLE;
    d.receivers = (alf_box){{-0.01, -0.01, 0.9}, {0.01, 0.01, 1.1}};
    return d;
}

static void gather_caps(void)
{
    alf_gather_desc d = young_table();
    alf_gather *g0, *g;
    alf_error e;
    if (alf_gather_create(&d, &g0, &e)) {
        check_true("Young's table gather", 0, e.msg);
        return;
    }
    double B = alf_gather_get_plan(g0)->bytes;
    /* a small cap: 64 KiB */
    d.max_bytes = 65536;
    g = (alf_gather *)&d; /* not NULL: the create must set it */
    long long base = meter_start();
    alf_result res = alf_gather_create(&d, &g, &e);
    refusal("gather: 64 KiB cap refused", res, g, e.msg, d.max_bytes, "alf_gather_desc.max_bytes", meter_live(base));
    /* the cap at the estimate: made, the same bits; a byte less: refused */
    d.max_bytes = B;
    res = alf_gather_create(&d, &g, &e);
    int same = !res;
    for (int i = 0; i < 41 && same; i++) {
        double X = -0.01 + 0.0005 * i, Z = 0.9 + 0.005 * i;
        double a = alf_gather_irradiance_local(g0, X, 0.001, Z), b = alf_gather_irradiance_local(g, X, 0.001, Z);
        same = !memcmp(&a, &b, sizeof a);
    }
    alf_gather_destroy(g);
    made_report("gather: cap = alf_plan.bytes is made, the same to the bit", B, res, e.msg, same, 41);
    d.max_bytes = B - 1;
    base = meter_start();
    res = alf_gather_create(&d, &g, &e);
    refusal("gather: cap = alf_plan.bytes - 1 refused", res, g, e.msg, d.max_bytes, "alf_gather_desc.max_bytes",
            meter_live(base));
    d.max_bytes = -1;
    res = alf_gather_create(&d, &g, &e);
    check_true("gather: max_bytes = -1 is ALF_ERR_PARAM, named", res == ALF_ERR_PARAM && !g && strstr(e.msg, "max_bytes"),
               e.msg);
    alf_gather_destroy(g0);
}

static void effect_caps(void)
{
    alf_effect_desc d = effect_desc(4, ALF_METHOD_AUTO);
    alf_effect *f0, *f;
    alf_error e;
    if (alf_effect_create(&d, &f0, &e)) {
        check_true("Young's effect", 0, e.msg);
        return;
    }
    alf_effect_info info;
    alf_effect_get_info(f0, &info);
    double E = info.bytes;
    d.max_bytes = 65536;
    long long base = meter_start();
    alf_result res = alf_effect_create(&d, &f, &e);
    refusal("effect: 64 KiB cap refused", res, f, e.msg, d.max_bytes, "alf_effect_desc.max_bytes", meter_live(base));
    d.max_bytes = E;
    res = alf_effect_create(&d, &f, &e);
    double pos[3 * 21];
    float a[4 * 21], b[4 * 21];
    for (int i = 0; i < 21; i++) pos[3 * i] = -0.01 + 0.001 * i, pos[3 * i + 1] = 0.0005, pos[3 * i + 2] = 1.0;
    int same = !res && !alf_effect_shade(f0, pos, NULL, 21, a, &e) && !alf_effect_shade(f, pos, NULL, 21, b, &e) &&
               !memcmp(a, b, sizeof a);
    made_report("effect: cap = alf_effect_info.bytes is made, the same to the bit (4 wavelengths)", E, res, e.msg, same,
                84);
    alf_effect_destroy(f);
    d.max_bytes = E - 1;
    base = meter_start();
    res = alf_effect_create(&d, &f, &e);
    refusal("effect: cap = alf_effect_info.bytes - 1 refused", res, f, e.msg, d.max_bytes, "alf_effect_desc.max_bytes",
            meter_live(base));
    /* a plan over the cap leaves the plan before: update to a smaller cap */
    d.max_bytes = E - 1;
    res = alf_effect_update(f0, &d, &e);
    alf_effect_get_info(f0, &info);
    char what[400];
    snprintf(what, sizeof what, "code %d, planned %d, bytes %.0f (was %.0f): %s", (int)res, info.planned, info.bytes, E,
             e.msg);
    check_true("effect update under a byte less: ALF_ERR_ALLOC, the plan before stays",
               res == ALF_ERR_ALLOC && info.planned && info.bytes == E, what);
    /* an update without receivers unplans the effect, but its set still
     * holds the gathers until the next plan: info.bytes counts them */
    d.max_bytes = 0;
    d.has_receivers = 0;
    d.tol *= 2;
    res = alf_effect_update(f0, &d, &e);
    alf_effect_get_info(f0, &info);
    snprintf(what, sizeof what, "code %d, planned %d, bytes %.0f (the plan held %.0f)", (int)res, info.planned,
             info.bytes, E);
    check_true("effect update without receivers: the gathers still held are counted", !res && info.bytes >= E, what);
    alf_effect_destroy(f0);
}

/* ------------------------------------------------------------- programs */

static char bin[512];

static int sh(const char *cmd)
{
    int st = system(cmd);
    return st == -1 ? -1 : WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

static long file_size(const char *p)
{
    struct stat st;
    return stat(p, &st) ? -1 : (long)st.st_size;
}

/* Runs cmd (stdout and stderr into DIR/out, DIR/err); the program refused
 * when it exits 2 with nothing on stdout, the message's numbers on stderr
 * and `file` (if any) not written. */
static void program_refusal(const char *name, const char *cmd, const char *file)
{
    char full[2048];
    if (file) remove(file);
    snprintf(full, sizeof full, "%s > " DIR "/out 2> " DIR "/err", cmd);
    int rc = sh(full);
    char *err = check_slurp(DIR "/err", NULL);
    double about = 0, cap = 0;
    int nums = err && message_numbers(err, &about, &cap);
    long out = file_size(DIR "/out"), written = file ? file_size(file) : -1;
    char what[900];
    snprintf(what, sizeof what, "exit %d, stdout %ld bytes, file %s, about %.4g MB over cap %.4g MB: %.600s", rc, out,
             written >= 0 ? "WRITTEN" : "absent", about, cap, err ? err : "");
    check_true(name, rc == 2 && out == 0 && written < 0 && nums && about > cap, what);
    free(err);
}

/* The same command without the cap succeeds: the cap is what refused. */
static void program_runs(const char *name, const char *cmd, const char *file)
{
    char full[2048];
    snprintf(full, sizeof full, "%s > " DIR "/out 2> " DIR "/err", cmd);
    int rc = sh(full);
    char what[200];
    snprintf(what, sizeof what, "exit %d, stdout %ld bytes, file %ld bytes", rc, file_size(DIR "/out"),
             file ? file_size(file) : 0);
    check_true(name, rc == 0 && (!file || file_size(file) > 0), what);
}

/* PROG ARGS REFUSED is refused (program_refusal) and PROG ARGS OK runs
 * (program_runs): the cap is what refused. */
static void refused_then_runs(const char *name, const char *prog, const char *args, const char *refused,
                              const char *ok, const char *file)
{
    char cmd[1024], label[256];
    snprintf(cmd, sizeof cmd, "%s/%s %s %s", bin, prog, args, refused);
    snprintf(label, sizeof label, "%s: exit 2, stdout empty", name);
    program_refusal(label, cmd, file);
    snprintf(cmd, sizeof cmd, "%s/%s %s %s", bin, prog, args, ok);
    snprintf(label, sizeof label, "%s: without it (%s) exit 0", name, *ok ? ok : "no cap");
    program_runs(label, cmd, file);
}

static void programs(void)
{
    char cmd[1024];
    FILE *f = fopen(DIR "/points.txt", "w");
    for (int i = 0; f && i < 9; i++) fprintf(f, "%g 0 10\n", -4.0 + i);
    if (f) fclose(f);
    /* a 5 mm square 10 mm before the points: 2e5 Gauss samples an axis, 3 MB each */
    const char *probe = "--aperture rect --width 5 --wavelength 500 < " DIR "/points.txt";
    refused_then_runs("alf-probe --max-memory 1", "alf-probe", probe, "--max-memory 1", "", NULL);
    /* 300000 points: the array that holds them (doubling, both copies while
     * it moves) is refused before stdin is read into it */
    f = fopen(DIR "/many.txt", "w");
    for (int i = 0; f && i < 300000; i++) fputs("0 0 10\n", f);
    if (f) fclose(f);
    const char *many = "--aperture rect --width 0.5 --wavelength 500 < " DIR "/many.txt";
    refused_then_runs("alf-probe: 300000 points over --max-memory 5 refused while reading", "alf-probe", many,
                      "--max-memory 5", "--max-memory 50", NULL);
    /* the fabric's gathers at 8 wavelengths: 0.9 MB each, the frame 1 MB */
    const char *fabric = "fabric --res 64x64 --white --wavelengths 8";
    refused_then_runs("alf-render --max-memory 3: the gathers refused", "alf-render", fabric,
                      "--quiet --max-memory 3 -o " DIR "/fabric.png", "--quiet -o " DIR "/fabric.png", DIR "/fabric.png");
    snprintf(cmd, sizeof cmd, "%s/alf-view %s --headless --frames 2 --dump-dir " DIR " --max-memory 6", bin, fabric);
    program_refusal("alf-view --headless --max-memory 6: the plan refused", cmd, DIR "/frame0000.png");
    snprintf(cmd, sizeof cmd, "%s/alf-view young --res 2048x2048 --headless --frames 2 --dump-dir " DIR
             " --max-memory 100", bin);
    program_refusal("alf-view --headless 2048x2048 --max-memory 100: the buffers refused", cmd, DIR "/frame0000.png");
    snprintf(cmd, sizeof cmd, "%s/alf-view %s --headless --frames 2 --dump-dir " DIR, bin, fabric);
    program_runs("alf-view --headless without the cap: exit 0, a frame", cmd, DIR "/frame0000.png");
    if (sh("command -v xvfb-run >/dev/null 2>&1") == 0) {
        snprintf(cmd, sizeof cmd, "xvfb-run -a %s/alf-view %s --max-memory 6 --screenshot " DIR "/shot.png "
                 "--screenshot-after 2", bin, fabric);
        program_refusal("alf-view window --max-memory 6: refused, no screenshot", cmd, DIR "/shot.png");
    } else {
        check_true("xvfb-run is installed (Makefile PKGS: xvfb)", 0, "missing");
    }
}

int main(int argc, char **argv)
{
    (void)argc;
    check_build_dir(argv[0], bin, sizeof bin);
    mkdir("build", 0777);
    mkdir(DIR, 0777);
    default_cap();
    random_gathers(40);
    random_effects();
    gather_caps();
    effect_caps();
    programs();
    return check_summary("test_memory");
}
