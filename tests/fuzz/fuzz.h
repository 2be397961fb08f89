/* fuzz.h - the fuzz harnesses' entry points and what they share.
 *
 * Each harness tests/fuzz/harness_NAME.c defines
 *     int fuzz_NAME(const uint8_t *data, size_t size);
 * which feeds one input to one part of the project and returns 0 when every
 * property it checks held (an input may well be rejected: that is fine as
 * long as the rejection says why), or nonzero after printing the broken
 * property to stderr. A crash, a sanitiser report or a hang is a failure too.
 * The same functions run under libFuzzer (tests/fuzz/libfuzzer.c, `make
 * fuzz`, clang) and under the plain replay test (tests/test_fuzz_replay.c,
 * `make test`, any C compiler), which feeds them every file in
 * tests/fuzz/corpus/NAME/ and tests/fuzz/regress/NAME/.
 *
 * Harnesses that run a program's main (render_cli, probe_cli, view_cli) or
 * write files do so inside a private scratch directory (fuzz_scratch), never
 * in the caller's working directory; see fuzz_run_main. */
#ifndef FUZZ_H
#define FUZZ_H
#include <stddef.h>
#include <stdint.h>

int fuzz_scene(const uint8_t *data, size_t size);
int fuzz_obj(const uint8_t *data, size_t size);
int fuzz_viewscript(const uint8_t *data, size_t size);
int fuzz_render_cli(const uint8_t *data, size_t size);
int fuzz_probe_cli(const uint8_t *data, size_t size);
int fuzz_view_cli(const uint8_t *data, size_t size);
int fuzz_gather(const uint8_t *data, size_t size);
int fuzz_effect(const uint8_t *data, size_t size);

/* Prints "fuzz NAME: ..." to stderr and returns 1. */
int fuzz_fail(const char *name, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* The scratch directory (absolute, created on first use with a copy of
 * assets/scenes/ *.json in its subdirectory s/, removed at exit). NULL if it
 * cannot be made. */
const char *fuzz_scratch(void);
/* Writes data to the file `name` in the scratch directory; its full path into
 * path (PATH_MAX bytes). 0 on success. */
int fuzz_write_scratch(const char *name, const uint8_t *data, size_t size, char *path);
/* Removes from the scratch directory whatever is not the s/ copy: files a
 * program wrote. Returns how many entries there were to remove. */
int fuzz_scratch_clean(void);

/* ---------------------------------------------------------- programs */

/* Command lines: one argument per line (a trailing '\r' dropped), up to the
 * first empty line; the bytes after it are the program's input (stdin for
 * alf-probe, a file for the others). At most FUZZ_MAX_ARGS arguments of at
 * most FUZZ_MAX_ARG bytes; longer inputs are cut there. An argument
 * containing '/' is kept only when it starts with "s/" and holds no "..";
 * otherwise its slashes become '_': whatever the fuzzer writes, a program
 * run by a harness reads and writes inside the scratch directory alone. */
/* The frames harness_render_cli.c and harness_view_cli.c ask for: --res
 * FUZZ_RES x FUZZ_RES goes first and a larger --res is lowered to it. A
 * pixel costs a gather: young at 12x12 (the first harnesses' size, capped
 * at 16x16) took 3 times the CPU of 8x8, and the mean of a long run. Both
 * are one tile of the renderer's 64 either way. */
#define FUZZ_RES 8
#define FUZZ_RES_ARG "8x8"
#define FUZZ_MAX_ARGS 48
#define FUZZ_MAX_ARG 512
typedef struct fuzz_argv {
    int argc;
    char *argv[FUZZ_MAX_ARGS + 8];  /* room for what a harness prepends */
    char buf[FUZZ_MAX_ARGS + 8][FUZZ_MAX_ARG];
    const uint8_t *rest;
    size_t nrest;
} fuzz_argv;

void fuzz_split_argv(const uint8_t *data, size_t size, const char *prog, fuzz_argv *a);
/* Lowers the cost of a scene override both programs take (demos/cli.c),
 * in place: an f-number below 5.6 (the lens scene's default) becomes 5.6,
 * as the lens's pupil is f / N wide and at f/1 its chirp planned for 11 s;
 * a --width past 5 mm becomes 5 (samples grow with its square: the box at
 * 60 mm planned 65 s at 8x8). */
void fuzz_cap_override(const char *flag, char *value);
/* Inserts `arg` at position `at` (1: right after the program name). */
void fuzz_argv_insert(fuzz_argv *a, int at, const char *arg);
/* Index of the first argument equal to s, or 0. */
int fuzz_argv_find(const fuzz_argv *a, const char *s);

/* What a program run by fuzz_run_main did. */
typedef struct fuzz_run {
    int rc;
    long out_bytes, err_bytes;   /* written to stdout and stderr */
    char err[512];               /* the start of stderr */
    int new_files;               /* entries it left in the scratch directory */
} fuzz_run;

/* Runs main_fn(argc, argv) with the scratch directory as working
 * directory, stdin from `in` (size n, may be NULL), stdout and stderr into
 * temporary files, and restores all of it afterwards. An exit() called
 * during main_fn aborts (the programs must return from main). */
void fuzz_run_main(int (*main_fn)(int, char **), fuzz_argv *a, const uint8_t *in, size_t n, fuzz_run *r);

/* ---------------------------------------------------- structured input */

/* Reads numbers out of the fuzz bytes; past the end everything is 0. */
typedef struct fuzz_bytes {
    const uint8_t *p;
    size_t n, i;
} fuzz_bytes;

uint32_t fuzz_u32(fuzz_bytes *b);
/* An integer in [lo, hi]. */
int fuzz_int(fuzz_bytes *b, int lo, int hi);
/* A double in [lo, hi], spread log-uniformly when lo > 0, else uniformly;
 * with 1/16 chance one of the edge cases 0, -1, lo, hi, NaN, +-Inf, DBL_MAX,
 * the smallest subnormal: what a careless caller passes. */
double fuzz_double(fuzz_bytes *b, double lo, double hi);
/* Like fuzz_double, but never an edge case outside [lo, hi]. */
double fuzz_range(fuzz_bytes *b, double lo, double hi);
#endif
