/* fuzz_common.c - what the fuzz harnesses share: the scratch directory,
 * command lines from bytes, running a program's main in-process, and
 * numbers from bytes. See fuzz.h. */
#ifndef _XOPEN_SOURCE
#define _XOPEN_SOURCE 700   /* nftw */
#endif
#include "fuzz.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <float.h>
#include <ftw.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int fuzz_fail(const char *name, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "fuzz %s: ", name);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    return 1;
}

/* ------------------------------------------------------------ scratch */

static char scratch[PATH_MAX];
static pid_t scratch_pid;

static int rm_entry(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    (void)st, (void)flag, (void)ftw;
    return remove(path) && errno != ENOENT ? -1 : 0;
}

static void scratch_remove(void)
{
    /* only the process that made it (a forked child inherits atexit) */
    if (scratch[0] && getpid() == scratch_pid) nftw(scratch, rm_entry, 16, FTW_DEPTH | FTW_PHYS);
}

const char *fuzz_scratch(void)
{
    if (scratch[0]) return scratch;
    /* a file is written per input: tmpfs if there is one (rewriting a small
     * file on this machine's ext4 /tmp took 3.7 ms, on /dev/shm 30 us) */
    struct stat st;
    const char *tmp = getenv("TMPDIR");
    if (!stat("/dev/shm", &st) && S_ISDIR(st.st_mode) && !access("/dev/shm", W_OK)) tmp = "/dev/shm";
    else if (!tmp || !*tmp) tmp = "/tmp";
    char t[PATH_MAX];
    snprintf(t, sizeof t, "%s/alf-fuzz-XXXXXX", tmp);
    if (!mkdtemp(t)) return NULL;
    snprintf(scratch, sizeof scratch, "%s", t);
    scratch_pid = getpid();
    atexit(scratch_remove);
    return scratch;
}

int fuzz_write_scratch(const char *name, const uint8_t *data, size_t size, char *path)
{
    const char *d = fuzz_scratch();
    if (!d) return -1;
    snprintf(path, PATH_MAX, "%s/%s", d, name);
    FILE *f = fopen(path, "wb");
    if (!f) return -1;
    size_t w = size ? fwrite(data, 1, size, f) : 0;
    return fclose(f) || w != size ? -1 : 0;
}

int fuzz_scratch_clean(void)
{
    const char *d = fuzz_scratch();
    if (!d) return 0;
    DIR *dir = opendir(d);
    if (!dir) return 0;
    int n = 0;
    struct dirent *e;
    char p[PATH_MAX + 256];
    while ((e = readdir(dir))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
        n++;
        snprintf(p, sizeof p, "%s/%s", d, e->d_name);
        nftw(p, rm_entry, 16, FTW_DEPTH | FTW_PHYS);
    }
    closedir(dir);
    return n;
}

/* ----------------------------------------------------------- command lines */

static void set_arg(fuzz_argv *a, int i, const char *s, size_t n)
{
    if (n >= FUZZ_MAX_ARG) n = FUZZ_MAX_ARG - 1;
    memcpy(a->buf[i], s, n);
    a->buf[i][n] = 0;
    a->argv[i] = a->buf[i];
}

void fuzz_split_argv(const uint8_t *data, size_t size, const char *prog, fuzz_argv *a)
{
    a->argc = 0;
    set_arg(a, a->argc++, prog, strlen(prog));
    size_t i = 0;
    a->rest = data + size, a->nrest = 0;
    while (i < size) {
        const uint8_t *nl = memchr(data + i, '\n', size - i);
        size_t end = nl ? (size_t)(nl - data) : size, len = end - i;
        if (len && data[end - 1] == '\r') len--;
        if (len == 0) {  /* an empty line: the input follows (none after a last "\r") */
            if (nl) a->rest = data + end + 1, a->nrest = size - end - 1;
            break;
        }
        if (a->argc < FUZZ_MAX_ARGS + 1) {
            /* a NUL ends a C string: the argument is what comes before it */
            const uint8_t *z = memchr(data + i, 0, len);
            set_arg(a, a->argc++, (const char *)data + i, z ? (size_t)(z - (data + i)) : len);
            char *s = a->argv[a->argc - 1];
            if (strchr(s, '/') && (s[0] == '/' || strstr(s, "..")))
                for (char *c = s; *c; c++)
                    if (*c == '/') *c = '_';
        }
        if (!nl) break;
        i = end + 1;
    }
    a->argv[a->argc] = NULL;
}

void fuzz_cap_override(const char *flag, char *value)
{
    char *end;
    double x = strtod(value, &end);
    /* valid values only (the flag's range starts at 0.5): a rejected one
     * keeps its text */
    if (!strcmp(flag, "--fnumber") && end != value && !*end && x >= 0.5 && x < 5.6)
        snprintf(value, FUZZ_MAX_ARG, "5.6");
    /* an aperture's width costs its square in samples: the box at 60 mm
     * asks 6.3M an axis and ran 65 s at 8x8 (a timeout of the 22 Dec run);
     * valid widths (up to the flag's 1000 mm) past 5 mm become 5 (0.25 s) */
    if (!strcmp(flag, "--width") && end != value && !*end && x > 5.0 && x <= 1e3)
        snprintf(value, FUZZ_MAX_ARG, "5");
}

void fuzz_argv_insert(fuzz_argv *a, int at, const char *arg)
{
    if (a->argc >= FUZZ_MAX_ARGS + 7 || at < 1 || at > a->argc) return;
    /* buffers stay where they are; only the pointers move */
    int slot = a->argc;
    set_arg(a, slot, arg, strlen(arg));
    char *p = a->argv[slot];
    memmove(&a->argv[at + 1], &a->argv[at], sizeof *a->argv * (size_t)(a->argc - at));
    a->argv[at] = p;
    a->argc++;
    a->argv[a->argc] = NULL;
}

int fuzz_argv_find(const fuzz_argv *a, const char *s)
{
    for (int i = 1; i < a->argc; i++)
        if (!strcmp(a->argv[i], s)) return i;
    return 0;
}

/* ------------------------------------------------------------- programs */

static volatile int in_main;

static void exit_guard(void)
{
    if (in_main) {
        static const char m[] = "fuzz: exit() called inside a program's main: it must return\n";
        if (write(2, m, sizeof m - 1) < 0) {}
        abort();
    }
}

/* stdout and stderr of the program: the FILE variables are swapped (glibc
 * lets a program assign stdin, stdout and stderr), so the sanitisers' and
 * libFuzzer's own reports, written to descriptor 2, still reach the
 * terminal. */
static FILE *cap_out, *cap_err;

/* An anonymous file beside the scratch directory (tmpfile() would use /tmp). */
static FILE *scratch_tmpfile(void)
{
    char p[PATH_MAX + 16];
    snprintf(p, sizeof p, "%s.capXXXXXX", scratch);
    int fd = mkstemp(p);
    if (fd < 0) return NULL;
    unlink(p);
    return fdopen(fd, "w+");
}

void fuzz_run_main(int (*main_fn)(int, char **), fuzz_argv *a, const uint8_t *in, size_t n, fuzz_run *r)
{
    static int cwd_fd = -1, guarded;
    memset(r, 0, sizeof *r);
    r->rc = -1;
    const char *d = fuzz_scratch();
    if (!d) return;
    if (!guarded) atexit(exit_guard), guarded = 1;
    if (cwd_fd < 0) cwd_fd = open(".", O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (!cap_out) cap_out = scratch_tmpfile();
    if (!cap_err) cap_err = scratch_tmpfile();
    if (cwd_fd < 0 || !cap_out || !cap_err) return;
    if (ftruncate(fileno(cap_out), 0) || ftruncate(fileno(cap_err), 0)) return;
    rewind(cap_out), rewind(cap_err);
    FILE *fin = n ? fmemopen((void *)in, n, "r") : fopen("/dev/null", "r");
    if (!fin) return;
    if (chdir(d)) {
        fclose(fin);
        return;
    }
    fflush(stdout), fflush(stderr);
    FILE *si = stdin, *so = stdout, *se = stderr;
    stdin = fin, stdout = cap_out, stderr = cap_err;
    in_main = 1;
    r->rc = main_fn(a->argc, a->argv);
    in_main = 0;
    fflush(stdout), fflush(stderr);
    stdin = si, stdout = so, stderr = se;
    fclose(fin);
    if (fchdir(cwd_fd)) {}
    r->out_bytes = ftell(cap_out);
    r->err_bytes = ftell(cap_err);
    rewind(cap_err);
    size_t got = fread(r->err, 1, sizeof r->err - 1, cap_err);
    r->err[got] = 0;
}

/* ------------------------------------------------------- structured input */

uint32_t fuzz_u32(fuzz_bytes *b)
{
    uint32_t v = 0;
    for (int k = 0; k < 4; k++, b->i++)
        if (b->i < b->n) v |= (uint32_t)b->p[b->i] << (8 * k);
    return v;
}

static uint8_t u8(fuzz_bytes *b)
{
    return b->i < b->n ? b->p[b->i++] : (b->i++, 0);
}

int fuzz_int(fuzz_bytes *b, int lo, int hi)
{
    uint64_t span = (uint64_t)((int64_t)hi - lo) + 1;
    return (int)((int64_t)lo + (int64_t)(fuzz_u32(b) % span));
}

static double spread(fuzz_bytes *b, double lo, double hi)
{
    double u = fuzz_u32(b) / 4294967295.0;
    if (lo > 0 && hi > lo) return exp(log(lo) + u * (log(hi) - log(lo)));
    return lo + u * (hi - lo);
}

double fuzz_double(fuzz_bytes *b, double lo, double hi)
{
    uint8_t sel = u8(b);
    if (sel < 16) {
        static const double edge[] = {0.0, -1.0, 0.0, 0.0, NAN, INFINITY, -INFINITY, DBL_MAX, 4.9e-324, 1e300};
        double e = edge[sel % 10];
        if (sel % 10 == 2) e = lo;
        if (sel % 10 == 3) e = hi;
        return e;
    }
    return spread(b, lo, hi);
}

double fuzz_range(fuzz_bytes *b, double lo, double hi)
{
    uint8_t sel = u8(b);
    if (sel < 8) return sel & 1 ? hi : lo;
    return spread(b, lo, hi);
}
