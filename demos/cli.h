/* cli.h - command-line pieces shared by alf-render, alf-view and alf-probe.
 *
 * What: one walk over argv (cli_args: --help, the scene, the scene
 * overrides, then the program's own flags through two callbacks); the
 * scene-override flags of the built-in scenes (--slit-width ... --time),
 * parsed and documented from one table so that alf-render and alf-view
 * accept and describe them alike; and the checks a flag's value goes
 * through (a number in a range, a whole number, WxH, a gather method).
 *
 * Errors: a check that rejects a value prints "PROG: message" naming the
 * flag and the value on stderr and returns 0 (cli_override_parse: -1); the
 * program then exits with status 2, which cli_fail returns, before it opens
 * any output. `prog` is the name the messages start with ("alf-render").
 *
 * Ownership and threads: nothing is allocated and nothing is kept between
 * calls (no file-scope state); strings are borrowed for the call, except
 * that cli_args points the scene at its argv element. */
#ifndef ALF_DEMOS_CLI_H
#define ALF_DEMOS_CLI_H

#include <stdio.h>

typedef struct eng_scene_overrides eng_scene_overrides; /* eng_scene.h; alf-probe needs no engine */

#if defined(__GNUC__)
#define CLI_PRINTF(f, a) __attribute__((format(printf, f, a)))
#else
#define CLI_PRINTF(f, a)
#endif

/* Prints "PROG: " and the formatted message on stderr; returns 2, the exit
 * status of bad input, so that `return cli_fail(...)` ends main (and
 * `return !cli_fail(...)` a check that returns 1 or 0, as those below). */
int cli_fail(const char *prog, const char *fmt, ...) CLI_PRINTF(2, 3);

/* A finite number in [lo, hi] (hi may be HUGE_VAL) into *out; s NULL counts as
 * missing. cli_num_above: in (lo, hi]. Both return 1, or 0 after a message. */
int cli_num(const char *prog, const char *flag, const char *s, double lo, double hi, double *out);
int cli_num_above(const char *prog, const char *flag, const char *s, double lo, double hi, double *out);

/* A whole number in lo..hi, written as any number strtod reads ("1e3"). */
int cli_whole(const char *prog, const char *flag, const char *s, long lo, long hi, long *out);
/* "A,B": two finite numbers, the first in [lo[0], hi[0]] and the second in
 * [lo[1], hi[1]] (hi_open[k]: hi[k] excluded); names[k] and unit say what
 * they are in messages. 1, or 0 after a message naming the flag and value. */
int cli_pair(const char *prog, const char *flag, const char *s, const char *const names[2], const char *unit,
             const double lo[2], const double hi[2], const int hi_open[2], double out[2]);

/* A decimal integer in lo..hi and nothing else (strtol); silent: the caller
 * words the message (script lines, alf-probe's integer flags). */
int cli_long(const char *s, long lo, long hi, long *out);

/* --res WxH, each side in 1..max. */
int cli_res(const char *prog, const char *s, int max, int *w, int *h);

/* --method brute|separable|table into *out (an alf_method). */
int cli_method(const char *prog, const char *s, int *out);

int cli_ends_with(const char *s, const char *suffix);

/* The walk over argv the programs share: --help and -h print usage to
 * stdout; a word that is no flag is the scene (one at most); then the scene
 * overrides; then the program's own flags, first as toggles (no value),
 * else with the value after them. The callbacks get `ctx`. */
typedef struct cli_spec {
    const char *prog;
    void (*usage)(FILE *f);
    const char **scene;      /* NULL: the program takes no scene */
    eng_scene_overrides *ov; /* NULL: it takes no scene overrides */
    int *scene_flags;        /* with ov: set to 1 once an override is given */
    int (*toggle)(void *ctx, const char *flag);                /* 1 if `flag` is one (now applied), else 0 */
    int (*flag)(void *ctx, const char *flag, const char *val); /* 1, or 0 after a message */
    void *ctx;
} cli_spec;

/* -1 when every argument is read, else the exit status: 0 after --help, 2
 * after a message. */
int cli_args(const cli_spec *spec, int argc, char **argv);

/* The scene overrides. If `flag` is one, parses it (and `val`, its value if it
 * takes one; NULL: none was given) into *ov and returns how many arguments it
 * used, 1 or 2; returns 0 for any other flag, -1 after a message. */
int cli_override_parse(const char *prog, const char *flag, const char *val, eng_scene_overrides *ov);

/* Their --help lines, one a flag (two columns, as the programs' own). */
void cli_override_help(FILE *f);

/* ---------------------------------------------------- long work, stopping
 * A progress bar with an ETA on stderr when it is a terminal, one line per
 * ten percent otherwise; silent while the work is under half a second old
 * and expected to end within a second, and with `quiet`. eta_s is the
 * work's own estimate of the seconds left (the planner's); negative: the
 * bar's, from the time so far. Given one, a line "PROG: WHAT: estimated
 * N s" comes once the work is expected to take more than a second (its
 * first update: at once), and again each time that estimate doubles.
 * cli_progress_update returns 1 once SIGINT or SIGTERM arrived
 * (cli_signals_catch), so a render can stop at its next check.
 * cli_progress_end ends the bar's line; updates after it show it again. */
typedef struct cli_progress {
    const char *prog, *what;     /* "alf-render", "frame 3 of 10", "planning: X x 1/Z table" */
    int quiet, tty, shown, last_decile;
    double t0, last;
    double estimated;            /* the last estimate printed, s (0: none) */
} cli_progress;

void cli_progress_begin(cli_progress *p, const char *prog, int quiet);
int cli_progress_update(cli_progress *p, double fraction, double eta_s);
void cli_progress_end(cli_progress *p);
/* Seconds since cli_progress_begin. */
double cli_progress_elapsed(const cli_progress *p);

/* SIGINT and SIGTERM set a flag instead of killing the process: the
 * program stops at its next check, removes nothing complete and writes
 * nothing partial, then exits with cli_signal_status (130 or 143). */
void cli_signals_catch(void);
int cli_signal_caught(void);
int cli_signal_status(void);

/* --max-memory MB, the programs' memory cap: parsed and range-checked
 * (1 to 1e9 MB; a message naming the flag and the value otherwise), its
 * help line, and the cap in bytes (0, the flag not given: half the
 * machine's memory, alf_memory_default). The refusal's tail says which. */
int cli_max_memory(const char *prog, const char *flag, const char *s, double *mb);
#define CLI_MAX_MEMORY_HELP "  --max-memory MB         refuse work needing more memory (default: half the machine's)\n"
double cli_memory_cap(double mb);
const char *cli_memory_why(double mb);

#endif
