/* cli.c - see cli.h. */
#include "cli.h"
#include "eng_scene.h"
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

int cli_fail(const char *prog, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "%s: ", prog);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    return 2;
}

/* strtod over the whole string: a finite number or nothing. */
static int read_real(const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = s ? strtod(s, &end) : NAN;
    if (!s || errno || end == s || *end || !isfinite(v)) return 0;
    *out = v;
    return 1;
}

/* The message names the range as the flag's check has it; an unbounded one
 * reads "> 0", not "(0, inf]". */
static int real_in(const char *prog, const char *flag, const char *s, double lo, double hi, int lo_open, double *out)
{
    double v;
    if (read_real(s, &v) && (lo_open ? v > lo : v >= lo) && v <= hi) {
        *out = v;
        return 1;
    }
    const char *got = s ? s : "(nothing)";
    if (isinf(hi)) cli_fail(prog, "%s needs a number %s %g, got '%s'", flag, lo_open ? ">" : ">=", lo, got);
    else cli_fail(prog, "%s needs a number in %c%g, %g], got '%s'", flag, lo_open ? '(' : '[', lo, hi, got);
    return 0;
}

int cli_num(const char *prog, const char *flag, const char *s, double lo, double hi, double *out)
{
    return real_in(prog, flag, s, lo, hi, 0, out);
}

int cli_num_above(const char *prog, const char *flag, const char *s, double lo, double hi, double *out)
{
    return real_in(prog, flag, s, lo, hi, 1, out);
}

int cli_pair(const char *prog, const char *flag, const char *s, const char *const names[2], const char *unit,
             const double lo[2], const double hi[2], const int hi_open[2], double out[2])
{
    char a[128], b[128];
    const char *comma = s ? strchr(s, ',') : NULL;
    size_t na = comma ? (size_t)(comma - s) : 0;
    double v[2];
    if (!comma || na >= sizeof a || strlen(comma + 1) >= sizeof b) {
        cli_fail(prog, "%s needs two numbers %s,%s (%s) separated by a comma, got '%s'", flag, names[0], names[1], unit,
                 s ? s : "(nothing)");
        return 0;
    }
    memcpy(a, s, na);
    a[na] = 0;
    snprintf(b, sizeof b, "%s", comma + 1);
    const char *part[2] = {a, b};
    for (int k = 0; k < 2; k++) {
        if (!read_real(part[k], &v[k])) {
            cli_fail(prog, "%s needs two numbers %s,%s (%s) separated by a comma, got '%s'", flag, names[0], names[1],
                     unit, s);
            return 0;
        }
        if (!(v[k] >= lo[k] && (hi_open[k] ? v[k] < hi[k] : v[k] <= hi[k]))) {
            cli_fail(prog, "%s: %s = %g %s must be in [%g, %g%c (got '%s')", flag, names[k], v[k], unit, lo[k], hi[k],
                     hi_open[k] ? ')' : ']', s);
            return 0;
        }
    }
    out[0] = v[0];
    out[1] = v[1];
    return 1;
}

int cli_whole(const char *prog, const char *flag, const char *s, long lo, long hi, long *out)
{
    double v;
    if (read_real(s, &v) && v >= (double)lo && v <= (double)hi && v == floor(v)) {
        *out = (long)v;
        return 1;
    }
    cli_fail(prog, "%s needs a whole number in %ld..%ld, got '%s'", flag, lo, hi, s ? s : "(nothing)");
    return 0;
}

int cli_long(const char *s, long lo, long hi, long *out)
{
    char *end;
    errno = 0;
    long x = s ? strtol(s, &end, 10) : 0;
    if (!s || errno || end == s || *end || x < lo || x > hi) return 0;
    *out = x;
    return 1;
}

int cli_res(const char *prog, const char *s, int max, int *w, int *h)
{
    char extra;
    if (sscanf(s, "%dx%d%c", w, h, &extra) == 2 && *w >= 1 && *h >= 1 && *w <= max && *h <= max) return 1;
    cli_fail(prog, "--res must be WxH with each side in 1..%d, got '%s'", max, s);
    return 0;
}

int cli_method(const char *prog, const char *s, int *out)
{
    int m = alf_method_parse(s);
    if (m < 0) {
        cli_fail(prog, "--method must be auto, brute, separable or table, got '%s'", s);
        return 0;
    }
    *out = m;
    return 1;
}

int cli_ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && !strcmp(s + n - m, suffix);
}

/* ------------------------------------------------------ scene overrides */

typedef enum {
    OV_REAL,      /* double in [lo, hi] */
    OV_ABOVE,     /* double in (lo, hi] */
    OV_COUNT,     /* int, a whole number in lo..hi */
    OV_SWITCH,    /* int set to 1; takes no value */
    OV_DIRECTION, /* double[2] "POLAR,AZIMUTH", |POLAR| < hi */
} ov_kind;

typedef struct ov_flag {
    const char *name, *arg; /* arg: the value as --help names it; NULL for a switch */
    ov_kind kind;
    double lo, hi;
    size_t field; /* offsetof the destination in eng_scene_overrides */
    int have;     /* offsetof an int set to 1 once the flag is given, or -1 */
    const char *help; /* a '\n' starts a line in the help column */
} ov_flag;

#define OV(f) offsetof(eng_scene_overrides, f)
#define NO_HAVE (-1)

/* The ranges are the programs' own bounds against typing slips; the scene's
 * check (eng_scene_check) still rejects what does not fit its geometry. */
static const ov_flag ov_flags[] = {
    {"--slit-width", "MM", OV_REAL, 1e-6, 1e3, OV(slit_width_mm), NO_HAVE, "young, wavy: slit width (two slits along x)"},
    {"--separation", "MM", OV_REAL, 1e-6, 1e3, OV(separation_mm), NO_HAVE, "young, wavy: slits' centre-to-centre distance"},
    {"--distance", "MM", OV_REAL, 1e-3, 1e8, OV(distance_mm), NO_HAVE, "young, aperture, wavy: occluder to screen"},
    {"--wavelength", "NM", OV_REAL, 100, 3000, OV(wavelength_nm), NO_HAVE, "monochrome wavelength"},
    {"--white", NULL, OV_SWITCH, 0, 0, OV(white), NO_HAVE,
     "white light over 380-780 nm; the planner picks the count\n(colour test against 31 wavelengths, dE <= 2.3)"},
    {"--wavelengths", "N", OV_COUNT, 2, ALF_MAX_WAVELENGTHS, OV(wavelengths), NO_HAVE, "fix the count for white light"},
    {"--screen", "MM", OV_REAL, 1e-6, 1e6, OV(screen_mm), NO_HAVE,
     "young, aperture: side of the square screen; lens: sensor width"},
    {"--width", "MM", OV_REAL, 1e-6, 1e3, OV(width_mm), NO_HAVE, "aperture, box: aperture width"},
    {"--fnumber", "N", OV_REAL, 0.5, 1000, OV(fnumber), NO_HAVE, "lens (f = 18 mm)"},
    {"--pitch", "MM", OV_REAL, 1e-5, 100, OV(pitch_mm), NO_HAVE, "fabric: grating pitch"},
    {"--duty", "D", OV_ABOVE, 0, 1, OV(duty), NO_HAVE, "fabric: duty cycle"},
    {"--light", "POLAR,AZIMUTH", OV_DIRECTION, -80, 80, OV(light_deg), (int)OV(have_light),
     "box: the distant source's direction"},
    {"--time", "S", OV_REAL, -1e6, 1e6, OV(time), (int)OV(have_time), "wavy: animation time"},
};

static const ov_flag *ov_find(const char *name)
{
    for (size_t i = 0; i < sizeof ov_flags / sizeof *ov_flags; i++)
        if (!strcmp(name, ov_flags[i].name)) return &ov_flags[i];
    return NULL;
}

/* Parses `val` into the flag's field of the overrides at `base`. */
static int ov_value(const char *prog, const ov_flag *o, const char *val, char *base)
{
    void *dest = base + o->field;
    switch (o->kind) {
    case OV_REAL: return cli_num(prog, o->name, val, o->lo, o->hi, dest);
    case OV_ABOVE: return cli_num_above(prog, o->name, val, o->lo, o->hi, dest);
    case OV_COUNT: {
        long n;
        if (!cli_whole(prog, o->name, val, (long)o->lo, (long)o->hi, &n)) return 0;
        *(int *)dest = (int)n;
        return 1;
    }
    case OV_DIRECTION: {
        double *deg = dest;
        char extra;
        if (sscanf(val, "%lf,%lf%c", &deg[0], &deg[1], &extra) == 2 && isfinite(deg[0]) && isfinite(deg[1]) &&
            fabs(deg[0]) < o->hi)
            return 1;
        cli_fail(prog, "%s must be %s in degrees with |POLAR| < %g, got '%s'", o->name, o->arg, o->hi, val);
        return 0;
    }
    case OV_SWITCH: break;
    }
    return 0;
}

int cli_override_parse(const char *prog, const char *flag, const char *val, eng_scene_overrides *ov)
{
    const ov_flag *o = ov_find(flag);
    if (!o) return 0;
    char *base = (char *)ov;
    if (o->kind == OV_SWITCH) {
        *(int *)(base + o->field) = 1;
        return 1;
    }
    if (!val) {
        cli_fail(prog, "%s needs a value (see --help)", flag);
        return -1;
    }
    if (!ov_value(prog, o, val, base)) return -1;
    if (o->have != NO_HAVE) *(int *)(base + o->have) = 1;
    return 2;
}

/* The bound of a count or of an open range is part of what a user must know
 * to type a value; it comes from the table so that it cannot drift. */
static void ov_range(FILE *f, const ov_flag *o)
{
    if (o->kind == OV_COUNT) fprintf(f, " (%g..%g)", o->lo, o->hi);
    else if (o->kind == OV_ABOVE) fprintf(f, ", in (%g, %g]", o->lo, o->hi);
}

void cli_override_help(FILE *f)
{
    for (size_t i = 0; i < sizeof ov_flags / sizeof *ov_flags; i++) {
        const ov_flag *o = &ov_flags[i];
        char head[64];
        snprintf(head, sizeof head, "%s%s%s", o->name, o->arg ? " " : "", o->arg ? o->arg : "");
        fprintf(f, "  %-23s ", head);
        for (const char *h = o->help;;) {
            size_t n = strcspn(h, "\n");
            fprintf(f, "%.*s", (int)n, h);
            if (!h[n]) break;
            h += n + 1;
            fprintf(f, "\n%26s", "");
        }
        ov_range(f, o);
        fputc('\n', f);
    }
}

/* --------------------------------------------------------------- argv */

int cli_args(const cli_spec *spec, int argc, char **argv)
{
    for (int i = 1; i < argc; i++) {
        const char *f = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(f, "--help") || !strcmp(f, "-h")) {
            spec->usage(stdout);
            return 0;
        }
        if (spec->scene && f[0] != '-') {
            if (*spec->scene) return cli_fail(spec->prog, "more than one scene given ('%s')", f);
            *spec->scene = f;
            continue;
        }
        int used = spec->ov ? cli_override_parse(spec->prog, f, val, spec->ov) : 0;
        if (used < 0) return 2;
        if (used) {
            *spec->scene_flags = 1;
            i += used - 1;
            continue;
        }
        if (spec->toggle(spec->ctx, f)) continue;
        if (!val) return cli_fail(spec->prog, "%s needs a value (see --help)", f);
        i++;
        if (!spec->flag(spec->ctx, f, val)) return 2;
    }
    return -1;
}

/* ---------------------------------------------------- long work, stopping */

/* The one piece of process state a signal handler may touch. */
static volatile sig_atomic_t caught_signal;

static void on_signal(int sig) { caught_signal = sig; }

void cli_signals_catch(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

int cli_signal_caught(void) { return caught_signal != 0; }

int cli_signal_status(void) { return 128 + (caught_signal ? (int)caught_signal : SIGINT); }

int cli_max_memory(const char *prog, const char *flag, const char *s, double *mb)
{
    return cli_num(prog, flag, s, 1, 1e9, mb);
}

double cli_memory_cap(double mb) { return mb > 0 ? mb * 1048576.0 : alf_memory_default(); }

const char *cli_memory_why(double mb)
{
    return mb > 0 ? " (--max-memory)" : " (half this machine's memory; --max-memory to change it)";
}

static double wall(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

void cli_progress_begin(cli_progress *p, const char *prog, int quiet)
{
    memset(p, 0, sizeof *p);
    p->prog = prog;
    p->quiet = quiet;
    p->tty = isatty(2);
    p->t0 = p->last = wall();
    p->last_decile = -1;
}

/* A duration as people read it: 4.2 s, 35 s, 12 min, 3.1 h, 27 days. */
static void duration(char *buf, size_t n, double s)
{
    if (s < 10) snprintf(buf, n, "%.1f s", s);
    else if (s < 120) snprintf(buf, n, "%.0f s", s);
    else if (s < 7200) snprintf(buf, n, "%.0f min", s / 60);
    else if (s < 172800) snprintf(buf, n, "%.1f h", s / 3600);
    else snprintf(buf, n, "%.3g days", s / 86400);
}

/* "PROG: planning: estimated 12 s (X x 1/Z table)": the label's head
 * before its first ": ", its detail after. */
static void estimate_line(cli_progress *p, double total)
{
    const char *w = p->what ? p->what : "", *colon = strstr(w, ": ");
    char d[32];
    duration(d, sizeof d, total);
    if (p->shown && p->tty) fputs("\r\033[K", stderr);
    if (colon) fprintf(stderr, "%s: %.*s: estimated %s (%s)\n", p->prog, (int)(colon - w), w, d, colon + 2);
    else fprintf(stderr, "%s: %s%sestimated %s\n", p->prog, w, w[0] ? ": " : "", d);
    p->estimated = total;
    p->last = 0; /* the bar again at once */
}

/* Shown once the work is half a second old and not nearly done: the first
 * update of anything that takes over a second comes within one. */
int cli_progress_update(cli_progress *p, double fraction, double eta_s)
{
    if (caught_signal) return 1;
    if (p->quiet) return 0;
    double now = wall(), el = now - p->t0;
    if (eta_s >= 0 && el + eta_s > 1.0 && (p->estimated <= 0 || el + eta_s > 2 * p->estimated))
        estimate_line(p, el + eta_s);
    if (!p->shown && (el < 0.5 || fraction >= 0.999)) return 0;
    double eta = eta_s >= 0 ? eta_s : fraction > 0 ? el * (1 - fraction) / fraction : NAN;
    int decile = (int)floor(10 * fraction);
    char e[32];
    duration(e, sizeof e, isfinite(eta) ? eta : 0.0);
    if (p->tty) {
        if (p->shown && now - p->last < 0.1 && fraction < 1) return 0;
        int bar = (int)(30 * fraction);
        fprintf(stderr, "\r%s: %s [%.*s%*s] %3.0f%%  %.1f s, ETA %s\033[K", p->prog, p->what ? p->what : "", bar,
                "##############################", 30 - bar, "", 100 * fraction, el, e);
    } else {
        if (decile <= p->last_decile) return 0;
        fprintf(stderr, "%s: %s %d%% after %.1f s, ETA %s\n", p->prog, p->what ? p->what : "", 10 * decile, el, e);
        p->last_decile = decile;
    }
    p->shown = 1;
    p->last = now;
    return 0;
}

double cli_progress_elapsed(const cli_progress *p) { return wall() - p->t0; }

void cli_progress_end(cli_progress *p)
{
    if (p->shown && p->tty && !p->quiet) fputc('\n', stderr);
    p->shown = 0;
}
