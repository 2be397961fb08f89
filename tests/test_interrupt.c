/* test_interrupt.c - long work as a user meets it (issue 13): alf-render
 * refuses a render over its memory cap before allocating it, reports a
 * write error with the path, shows progress on long frames (and not with
 * --quiet), and stops on SIGINT and SIGTERM with 130 and 143 and no
 * partial file - also while the planner plans, where it first says how
 * long the plan would take. The programs are those of the build this test
 * is in (build/tests/.. or build/san/tests/..). The one time asserted is
 * how soon a signalled program stops (a second, as the README promises);
 * no speed is. */
#include "check.h"
#include <dirent.h>
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

static char bin[512];

static int exists(const char *p)
{
    struct stat st;
    return lstat(p, &st) == 0;
}

/* Runs a shell command; its exit status, stderr into err (the last
 * 4 KiB). */
static int run(const char *cmd, char *err, size_t n)
{
    char full[2048];
    snprintf(full, sizeof full, "%s 2> build/test_interrupt.err > build/test_interrupt.out", cmd);
    int rc = system(full);
    FILE *f = fopen("build/test_interrupt.err", "r");
    size_t got = f ? fread(err, 1, n - 1, f) : 0;
    err[got] = 0;
    if (f) fclose(f);
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128 + WTERMSIG(rc);
}

static void memory_cap(void)
{
    char cmd[1024], err[4096];
    remove("build/ti_big.png");
    snprintf(cmd, sizeof cmd, "%s/alf-render young --res 4096x4096 --max-memory 10 -o build/ti_big.png", bin);
    int rc = run(cmd, err, sizeof err);
    /* the estimate: 4096^2 pixels of 1 wavelength, about 74 bytes a pixel */
    double mb = 0, cap = 0;
    const char *at = strstr(err, "needs about ");
    if (at) sscanf(at, "needs about %lf MB, over the memory cap of %lf MB", &mb, &cap);
    char what[256];
    snprintf(what, sizeof what, "exit %d, estimate %.0f MB, cap %.0f MB, file %s", rc, mb, cap,
             exists("build/ti_big.png") ? "WRITTEN" : "absent");
    check_true("--max-memory 10 at 4096x4096: refused before allocating", rc == 2 && cap == 10 &&
               mb > 1000 && mb < 1500 && !exists("build/ti_big.png"), what);
    snprintf(cmd, sizeof cmd, "%s/alf-render young --res 64x64 --max-memory 0 -o build/ti_big.png", bin);
    rc = run(cmd, err, sizeof err);
    check_true("--max-memory 0: bad value, named", rc == 2 && strstr(err, "--max-memory") && !exists("build/ti_big.png"),
               err);
}

static void write_error(void)
{
    char cmd[1024], err[4096];
    remove("build/ti_full.png");
    if (symlink("/dev/full", "build/ti_full.png")) {
        check_true("symlink to /dev/full", 0, strerror(errno));
        return;
    }
    snprintf(cmd, sizeof cmd, "%s/alf-render young --res 32x32 -o build/ti_full.png", bin);
    int rc = run(cmd, err, sizeof err);
    check_true("a full disk (/dev/full): exit 1, the path named", rc == 1 && strstr(err, "build/ti_full.png") &&
               strstr(err, "No space left"), err);
    remove("build/ti_full.png");
    /* a link to a regular file: the file is replaced, the link kept */
    FILE *f = fopen("build/ti_real.png", "w");
    if (f) fputs("old", f), fclose(f);
    remove("build/ti_link.png");
    int ok = !symlink("ti_real.png", "build/ti_link.png");
    snprintf(cmd, sizeof cmd, "%s/alf-render young --res 32x32 -o build/ti_link.png", bin);
    rc = ok ? run(cmd, err, sizeof err) : -1;
    struct stat lst, st;
    ok = ok && rc == 0 && !lstat("build/ti_link.png", &lst) && S_ISLNK(lst.st_mode) && !stat("build/ti_real.png", &st) &&
         st.st_size > 100;
    check_true("a link to a file: the file rewritten, the link kept", ok, ok ? "link kept, file a PNG" : err);
    remove("build/ti_link.png"), remove("build/ti_real.png");
}

/* The 2048^2 box room: a few seconds, long enough for progress. */
static void progress(void)
{
    char cmd[1024], err[8192];
    snprintf(cmd, sizeof cmd, "%s/alf-render box --res 2048x2048 -o build/ti_box.png", bin);
    int rc = run(cmd, err, sizeof err);
    int lines = 0;
    for (const char *p = err; (p = strstr(p, "% after ")); p++) {
        /* the rendering's lines, not a planning stage's */
        const char *bol = p;
        while (bol > err && bol[-1] != '\n') bol--;
        lines += !strncmp(bol, "alf-render: rendering ", 22);
    }
    char what[128];
    snprintf(what, sizeof what, "exit %d, %d progress lines (one per tenth, at most 11)", rc, lines);
    check_true("a long frame, stderr not a terminal: progress by tenths", rc == 0 && lines >= 2 && lines <= 11 &&
               strstr(err, "100%"), what);
    snprintf(cmd, sizeof cmd, "%s/alf-render box --res 2048x2048 --quiet -o build/ti_box.png", bin);
    rc = run(cmd, err, sizeof err);
    check_true("--quiet: nothing on stderr", rc == 0 && err[0] == 0, err[0] ? err : "empty");
    remove("build/ti_box.png");
}

/* Starts a long render, signals it once its progress shows it rendering,
 * and returns its exit status. */
static int interrupted(int sig, const char *out)
{
    char cmd[1024];
    remove(out);
    snprintf(cmd, sizeof cmd, "exec %s/alf-render box --res 4096x4096 --frames 3 --out-pattern '%s' 2> build/ti_sig.err",
             bin, out);
    pid_t pid = fork();
    if (pid == 0) {
        execl("/bin/sh", "sh", "-c", cmd, (char *)NULL);
        _exit(127);
    }
    /* wait for the first progress line: the render is under way */
    for (int i = 0; i < 6000; i++) {
        FILE *f = fopen("build/ti_sig.err", "r");
        char buf[512] = "";
        size_t got = f ? fread(buf, 1, sizeof buf - 1, f) : 0;
        buf[got] = 0;
        if (f) fclose(f);
        if (strstr(buf, "% after")) break;
        struct timespec ts = {0, 10000000};
        nanosleep(&ts, NULL);
    }
    kill(pid, sig);
    int st;
    waitpid(pid, &st, 0);
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

static void signals(void)
{
    static const struct { int sig, want; const char *name; } cases[] = {{SIGINT, 130, "SIGINT"}, {SIGTERM, 143, "SIGTERM"}};
    for (int q = 0; q < 2; q++) {
        int rc = interrupted(cases[q].sig, "build/ti_sig%d.png");
        int partial = exists("build/ti_sig0.png.tmp") || exists("build/ti_sig0.png") || exists("build/ti_sig1.png");
        char name[96], what[128];
        snprintf(name, sizeof name, "%s during a long frame: exit %d, no file", cases[q].name, cases[q].want);
        snprintf(what, sizeof what, "exit %d, %s", rc, partial ? "a frame file exists" : "no frame file");
        check_true(name, rc == cases[q].want && !partial, what);
        remove("build/ti_sig0.png"), remove("build/ti_sig1.png"), remove("build/ti_sig2.png");
    }
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static void read_file(const char *path, char *buf, size_t n)
{
    FILE *f = fopen(path, "r");
    size_t got = f ? fread(buf, 1, n - 1, f) : 0;
    buf[got] = 0;
    if (f) fclose(f);
}

/* Any file in build/ named `prefix`...: the output or its temporary. */
static int any_file(const char *prefix)
{
    DIR *d = opendir("build");
    struct dirent *e;
    int found = 0;
    while (d && (e = readdir(d)))
        found |= !strncmp(e->d_name, prefix, strlen(prefix));
    if (d) closedir(d);
    return found;
}

/* "estimated 17.9 h" and the like, in seconds (cli.c's units); -1 if none. */
static double estimate_s(const char *err)
{
    const char *at = strstr(err, "planning: estimated ");
    double v;
    char unit[8];
    if (!at || sscanf(at, "planning: estimated %lf %7s", &v, unit) != 2) return -1;
    return !strcmp(unit, "s") ? v : !strcmp(unit, "min") ? 60 * v : !strcmp(unit, "h") ? 3600 * v
           : !strcmp(unit, "days") ? 86400 * v : -1;
}

/* `young --tol 1e-12` plans for a minute or more (its X x 1/Z table; days
 * with the midpoint rule before the Gauss rule): the estimate comes at once and the
 * first progress line within a second (stderr a file: one line a tenth);
 * a signal a second in stops the planner within a second, no file. */
static void planning_interrupted(void)
{
    static const struct { int sig, want; const char *name; } cases[] = {{SIGINT, 130, "SIGINT"}, {SIGTERM, 143, "SIGTERM"}};
    for (int q = 0; q < 2; q++) {
        char cmd[1024], err[8192];
        remove("build/ti_plan.png");
        remove("build/ti_plan.err");
        snprintf(cmd, sizeof cmd, "exec %s/alf-render young --tol 1e-12 -o build/ti_plan.png 2> build/ti_plan.err", bin);
        double t0 = now_s();
        pid_t pid = fork();
        if (pid == 0) {
            execl("/bin/sh", "sh", "-c", cmd, (char *)NULL);
            _exit(127);
        }
        /* a second in, once the first progress line is out (10 s at most) */
        int seen = 0;
        while (now_s() - t0 < 10 && !(seen && now_s() - t0 >= 1.0)) {
            read_file("build/ti_plan.err", err, sizeof err);
            seen = strstr(err, "% after ") != NULL;
            struct timespec ts = {0, 10000000};
            nanosleep(&ts, NULL);
        }
        double t_sig = now_s();
        read_file("build/ti_plan.err", err, sizeof err);
        kill(pid, cases[q].sig);
        int st = 0;
        pid_t w = 0;
        while ((w = waitpid(pid, &st, WNOHANG)) == 0 && now_s() - t_sig < 30) {
            struct timespec ts = {0, 5000000};
            nanosleep(&ts, NULL);
        }
        double stop = now_s() - t_sig;
        if (w == 0) kill(pid, SIGKILL), waitpid(pid, &st, 0);
        int rc = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
        double est = estimate_s(err);
        char name[96], what[512];
        snprintf(name, sizeof name, "planning: the estimate and a progress line before %s", cases[q].name);
        snprintf(what, sizeof what, "estimate %.3g s, progress line %s, signal %.2f s in; stderr: %.200s", est,
                 seen ? "seen" : "NOT SEEN", t_sig - t0, err);
        /* at least twice the second before the signal (9 s on a quiet
         * machine, 20 s under load): the plan is still running when it
         * comes, and the estimate says so up front */
        check_true(name, seen && est > 2, what);
        snprintf(name, sizeof name, "planning: %s stops it within a second, %d", cases[q].name, cases[q].want);
        snprintf(what, sizeof what, "exit %d %.3f s after the signal, %s", rc, stop,
                 any_file("ti_plan.png") ? "A FILE WRITTEN" : "no file");
        check_true(name, rc == cases[q].want && stop <= 1.0 && !any_file("ti_plan.png"), what);
        remove("build/ti_plan.err");
    }
}

/* alf-probe: its points' evaluation past a second shows progress by
 * tenths (stderr not a terminal), --quiet silences it, and SIGINT during
 * it exits 130 with nothing on stdout. The case: a 0.8 x 0.3 mm rect 25 mm
 * before receivers within 3 deg, where the planner takes exact rays (the
 * paraxial bound 3.3e-3 is over half of tol 1e-4), about 30 ms a point. */
static void probe_points(const char *path, int n)
{
    FILE *f = fopen(path, "w");
    for (int i = 0; f && i < n; i++) fprintf(f, "%.6f 0.1 25\n", -1.31 + 2.62 * i / (n - 1));
    if (f) fclose(f);
}

static void probe_progress(void)
{
    char cmd[1024], err[8192];
    probe_points("build/ti_probe.txt", 160);
    const char *args = "--aperture rect --width 0.8 --height 0.3 --wavelength 633 < build/ti_probe.txt";
    snprintf(cmd, sizeof cmd, "%s/alf-probe %s", bin, args);
    int rc = run(cmd, err, sizeof err), lines = 0, out = 0;
    for (const char *p = err; (p = strstr(p, "alf-probe: evaluating ")); p++) lines++;
    FILE *f = fopen("build/test_interrupt.out", "r");
    for (int c; f && (c = fgetc(f)) != EOF;) out += c == '\n';
    if (f) fclose(f);
    char what[160];
    snprintf(what, sizeof what, "exit %d, %d progress lines (one per tenth, at most 11), %d of 160 points out", rc,
             lines, out);
    check_true("alf-probe, a batch past a second: progress by tenths", rc == 0 && lines >= 2 && lines <= 11 &&
               strstr(err, "100%") && out == 160, what);
    snprintf(cmd, sizeof cmd, "%s/alf-probe %s --quiet", bin, args);
    rc = run(cmd, err, sizeof err);
    check_true("alf-probe --quiet: nothing on stderr", rc == 0 && err[0] == 0, err[0] ? err : "empty");
    /* SIGINT once the evaluation shows: 1000 points, about 30 s of exact
     * rays (under the cap of 5e7 evaluations a batch, past which the
     * planner would keep the paraxial model and end at once) */
    probe_points("build/ti_probe.txt", 1000);
    snprintf(cmd, sizeof cmd, "exec %s/alf-probe %s > build/ti_probe.out 2> build/ti_probe.err", bin, args);
    pid_t pid = fork();
    if (pid == 0) {
        execl("/bin/sh", "sh", "-c", cmd, (char *)NULL);
        _exit(127);
    }
    for (int i = 0; i < 6000; i++) {
        read_file("build/ti_probe.err", err, sizeof err);
        if (strstr(err, "evaluating")) break;
        struct timespec ts = {0, 10000000};
        nanosleep(&ts, NULL);
    }
    double t0 = now_s();
    kill(pid, SIGINT);
    int st;
    waitpid(pid, &st, 0);
    double dt = now_s() - t0;
    rc = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    read_file("build/ti_probe.err", err, sizeof err);
    f = fopen("build/ti_probe.out", "r");
    long bytes = 0;
    if (f) fseek(f, 0, SEEK_END), bytes = ftell(f), fclose(f);
    snprintf(what, sizeof what, "exit %d after %.2f s, stdout %ld bytes, %s", rc, dt, bytes,
             strstr(err, "nothing written") ? "said" : "not said");
    check_true("alf-probe: SIGINT while evaluating: exit 130 within a second, stdout empty",
               rc == 130 && bytes == 0 && dt < 1.0 && strstr(err, "nothing written"), what);
    remove("build/ti_probe.txt"), remove("build/ti_probe.out"), remove("build/ti_probe.err");
}

int main(int argc, char **argv)
{
    (void)argc;
    check_build_dir(argv[0], bin, sizeof bin);
    memory_cap();
    write_error();
    progress();
    signals();
    planning_interrupted();
    probe_progress();
    return check_summary("test_interrupt");
}
