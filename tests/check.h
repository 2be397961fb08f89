/* check.h - the tests' few assertions. Each check prints the number it
 * measured beside the bound it must meet, so a report is also a record.
 * A program's last line is "-- NAME: P ok, F failed"; tests/run.sh sums them. */
#ifndef CHECK_H
#define CHECK_H
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>

static int check_ok_count, check_fail_count;

static inline void check_report(int ok, const char *name, const char *fmt, ...)
{
    va_list ap;
    printf("%s %-52s ", ok ? "PASS" : "FAIL", name);
    va_start(ap, fmt);
    vprintf(fmt, ap);
    va_end(ap);
    printf("\n");
    fflush(stdout);
    if (ok) check_ok_count++; else check_fail_count++;
}

/* value <= bound (NaN fails). */
static inline void check_le(const char *name, double value, double bound)
{
    check_report(value <= bound, name, "%.3e <= %.3e", value, bound);
}

/* |got - want| <= tol (NaN fails). */
static inline void check_near(const char *name, double got, double want, double tol)
{
    check_report(fabs(got - want) <= tol, name, "got %.10g want %.10g (|d| %.2e <= %.2e)",
                 got, want, fabs(got - want), tol);
}

static inline void check_true(const char *name, int cond, const char *what)
{
    check_report(cond != 0, name, "%s", what);
}

/* The build directory a test program runs from (build/tests/NAME -> build,
 * build/san/tests/NAME -> build/san), where the programs it runs are. */
static inline void check_build_dir(const char *argv0, char *dir, size_t n)
{
    snprintf(dir, n, "%s", argv0);
    for (int q = 0; q < 2; q++) {
        char *slash = strrchr(dir, '/');
        if (!slash) {
            snprintf(dir, n, "build");
            return;
        }
        *slash = 0;
    }
}

/* A whole file, NUL-terminated, for the caller to free; NULL if it cannot be
 * read. *len (if len) gets its size. */
static inline char *check_slurp(const char *path, long *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = n >= 0 ? malloc((size_t)n + 1) : NULL;
    if (b && fread(b, 1, (size_t)n, f) != (size_t)n) n = -1;
    fclose(f);
    if (!b || n < 0) {
        free(b);
        return NULL;
    }
    b[n] = 0;
    if (len) *len = n;
    return b;
}

/* Whether a file exists. */
static inline int check_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* Runs DIR/PROG ARGS through the shell, stdout dropped and stderr into
 * err_path: its exit status, or -1 when it did not exit. */
static inline int check_run(const char *dir, const char *prog, const char *args, const char *err_path)
{
    char full[2048];
    snprintf(full, sizeof full, "%s/%s %s >/dev/null 2>%s", dir, prog, args, err_path);
    int st = system(full);
    return st != -1 && WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static inline int check_summary(const char *prog)
{
    printf("-- %s: %d ok, %d failed\n", prog, check_ok_count, check_fail_count);
    return check_fail_count ? 1 : 0;
}
#endif
