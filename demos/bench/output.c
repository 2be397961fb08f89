/* output.c - what the bench writes: the CSVs' rows, the speed ratios at
 * equal error (from each method's fastest-for-its-error frontier) on stdout
 * and in ratios.csv, and the targets table's rows. */
#include "bench.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* bc's --out/file, opened for writing with its header line; exits on failure. */
FILE *csv_open(const bench_ctx *bc, const char *file, const char *header)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", bc->opt.out, file);
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "alf-bench: cannot write %s: %s\n", path, strerror(errno));
        exit(1);
    }
    fprintf(f, "%s\n", header);
    return f;
}

/* A free-text cell: no separators, no quotes (the CSVs have no quoting). */
void clean(char *s)
{
    for (; *s; s++)
        if (*s == ',' || *s == '\n' || *s == '"') *s = ';';
}

/* One SWEEP_HEADER row; says in c's note how a subset-timed run was scaled. */
void csv_row(FILE *f, const bench_scene *s, cfg *c)
{
    if (c->timed < s->n && !strstr(c->note, "scaled"))
        snprintf(c->note + strlen(c->note), sizeof c->note - strlen(c->note),
                 " %s; repeats timed on %ld receivers and scaled to %ld;",
                 cfg_brute(c) ? "error and first timing on the error subset" : "first run over every receiver",
                 c->timed, s->n);
    clean(c->note);
    fprintf(f, "%s,%s,%s,%s,%.6g,%.6g,%.6g,%.6g,%ld,%ld,%d,%d,%ld,%d,%s\n", s->name, bm_name[c->method], c->vname,
            c->param, median(c->t, c->nt), c->err, c->err_full, c->err_rs, s->n, c->timed, c->sx, c->sy, c->nodes,
            c->nt, c->note);
}

/* ------------------------------------------------------------------ ratios */

typedef struct frontier { int n; double t[MAXCFG], e[MAXCFG]; } frontier;

static int in_method(const cfg *c, const char *m)
{
    if (!strcmp(m, "alf-table")) return c->method == BM_ALF_TABLE && !c->variant && !c->samples;
    if (!strcmp(m, "opd-table")) return c->method == BM_OPD && c->variant == ALF_METHOD_TABLE;
    return !strcmp(bm_name[c->method], m);
}

/* The fastest time for each error: points sorted by time, each kept if it
 * is more accurate than every faster one. */
static void frontier_of(const result_set *rs, const char *m, frontier *fr)
{
    int idx[MAXCFG], n = 0;
    for (int i = 0; i < rs->n; i++) {
        const cfg *c = &rs->c[i];
        if (c->failed || !in_method(c, m) || !(c->err >= 0)) continue;
        idx[n++] = i;
    }
    for (int i = 1; i < n; i++)
        for (int j = i; j > 0 && median(rs->c[idx[j]].t, rs->c[idx[j]].nt) <
                                     median(rs->c[idx[j - 1]].t, rs->c[idx[j - 1]].nt);
             j--) {
            int t = idx[j];
            idx[j] = idx[j - 1], idx[j - 1] = t;
        }
    fr->n = 0;
    double best = INFINITY;
    for (int i = 0; i < n; i++) {
        const cfg *c = &rs->c[idx[i]];
        double e = fmax(c->err, 1e-16);
        if (e < best) {
            fr->t[fr->n] = median(c->t, c->nt), fr->e[fr->n] = e;
            fr->n++;
            best = e;
        }
    }
}

/* Time to reach error e, log-log between frontier points. *bound = 1 when
 * even the fastest configuration is more accurate than e (then the time is
 * an upper bound). NaN when e is never reached. */
static double time_at(const frontier *fr, double e, int *bound)
{
    *bound = 0;
    if (fr->n == 0 || e < fr->e[fr->n - 1] * (1 - 1e-12)) return NAN;
    if (e >= fr->e[0]) {
        *bound = 1;
        return fr->t[0];
    }
    for (int i = 0; i + 1 < fr->n; i++)
        if (fr->e[i] >= e && e >= fr->e[i + 1]) {
            double a = log(fr->e[i]), b = log(fr->e[i + 1]), u = (log(e) - a) / (b - a);
            return exp(log(fr->t[i]) + u * (log(fr->t[i + 1]) - log(fr->t[i])));
        }
    return fr->t[fr->n - 1];
}

/* How a ratio other / table relates to the truth when either time is a bound. */
static const char *bound_rel(int table_bound, int other_bound)
{
    if (table_bound != other_bound) return table_bound ? ">=" : "<=";
    return table_bound ? "~" : "";
}

/* alf-table (frontier ft) against one other method of rs, at the tightest
 * error both reach and at 1e-2, 1e-3, 1e-4 where both reach them. Keeps
 * young's alf-brute ratio for the targets. */
static void ratios_against(bench_ctx *bc, FILE *f, const result_set *rs, const frontier *ft, const char *other)
{
    frontier fo;
    frontier_of(rs, other, &fo);
    if (!fo.n) return;
    double tight = fmax(ft->e[ft->n - 1], fo.e[fo.n - 1]);
    double lv[4] = {tight, 1e-2, 1e-3, 1e-4};
    for (int l = 0; l < 4; l++) {
        if (l > 0 && (lv[l] < tight * (1 + 1e-9) || lv[l] > fmax(ft->e[0], fo.e[0]))) continue;
        int bt, bo;
        double tt = time_at(ft, lv[l], &bt), to = time_at(&fo, lv[l], &bo);
        if (isnan(tt) || isnan(to)) continue;
        double ratio = to / tt;
        const char *rel = bound_rel(bt, bo);
        char note[160];
        snprintf(note, sizeof note, "%s%s", bt ? "alf-table time is an upper bound; " : "",
                 bo ? "other time is an upper bound" : "");
        fprintf(f, "%s,alf-table,%s,%.3g,%s,%.6g,%.6g,%.6g,%s%s\n", rs->scene, other, lv[l],
                l ? "fixed" : "tightest common", tt, to, ratio, rel[0] ? rel : "", note);
        printf("| %s | %s | %.2g%s | %.4g | %.4g | %s%.3g |\n", rs->scene, other, lv[l], l ? "" : " (tightest common)",
               tt, to, rel, ratio);
        if (l == 0 && !strcmp(rs->scene, "young") && !strcmp(other, "alf-brute")) {
            bc->t1_ratio = ratio, bc->t1_err = lv[l];
            snprintf(bc->t1_note, sizeof bc->t1_note, "at %.2g of peak: alf-table %.4g ms; alf-brute %.4g ms%s", lv[l],
                     tt, to, bo ? " (brute's cheapest point, an upper bound)" : "");
        }
    }
}

/* The best peer: the fastest of OPD and ASM at the tightest error that
 * alf-table and at least one of them reach, and at 1e-3. */
static void ratios_best_peer(FILE *f, const result_set *rs, const frontier *ft)
{
    frontier fp[2];
    frontier_of(rs, "opd", &fp[0]);
    frontier_of(rs, "angular-spectrum", &fp[1]);
    double pmin = INFINITY;
    for (int k = 0; k < 2; k++)
        if (fp[k].n) pmin = fmin(pmin, fp[k].e[fp[k].n - 1]);
    double lv2[2] = {fmax(ft->e[ft->n - 1], pmin), 1e-3};
    const char *best_peer = NULL;
    for (int l = 0; l < 2 && isfinite(pmin); l++) {
        int bt, bo, bb = 0;
        double tt = time_at(ft, lv2[l], &bt), best = NAN;
        for (int k = 0; k < 2; k++) {
            double to = fp[k].n ? time_at(&fp[k], lv2[l], &bo) : NAN;
            if (!isnan(to) && (isnan(best) || to < best))
                best = to, best_peer = k ? "angular-spectrum" : "opd", bb = bo;
        }
        if (isnan(tt) || isnan(best)) continue;
        if (l == 1 && lv2[1] < lv2[0]) continue;
        double best_peer_t = best / tt, best_peer_e = lv2[l];
        const char *rel = bound_rel(bt, bb);
        printf("| %s | best peer (%s) | %.2g%s | %.4g | %.4g | %s%.3g |\n", rs->scene, best_peer, best_peer_e,
               l ? "" : " (tightest a peer reaches)", tt, best, rel, best_peer_t);
        fprintf(f, "%s,alf-table,best-peer:%s,%.3g,%s,%.6g,%.6g,%.6g,%s\n", rs->scene, best_peer, best_peer_e,
                l ? "fixed" : "tightest a peer reaches", tt, best, best_peer_t, rel);
    }
}

void ratios(bench_ctx *bc)
{
    static const char *const others[] = {"alf-brute", "alf-separable", "alf-progressive", "opd", "angular-spectrum"};
    FILE *f =
        csv_open(bc, "ratios.csv", "scene,table_method,other,error_level,level_kind,ms_table,ms_other,ratio,note");
    printf("\nSpeed ratios at equal error (time of the other method / time of alf-table, interpolated\n"
           "log-log on each method's fastest-for-its-error curve; '<=' or '>=' where one side's\n"
           "cheapest configuration was already more accurate than the level, so its time is a bound)\n\n");
    printf("| scene | against | error (of peak) | alf-table ms | other ms | ratio |\n|---|---|---|---|---|---|\n");
    for (int r = 0; r < bc->nresults; r++) {
        const result_set *rs = &bc->results[r];
        frontier ft;
        frontier_of(rs, "alf-table", &ft);
        if (!ft.n) continue;
        for (int o = 0; o < N(others); o++) ratios_against(bc, f, rs, &ft, others[o]);
        ratios_best_peer(f, rs, &ft);
    }
    fclose(f);
}

/* ---------------------------------------------------------------- targets */

/* One target: a row of the table on stdout and of targets.csv (tf). */
void target(FILE *tf, const char *name, const char *scene, double measured, double bound, const char *unit,
            int higher_is_better, const char *note)
{
    int pass = higher_is_better ? measured >= bound : measured <= bound;
    char by[96] = "";
    if (!isnan(measured) && !pass)
        snprintf(by, sizeof by, "missed by %.3gx", higher_is_better ? bound / measured : measured / bound);
    const char *st = isnan(measured) ? "N/A" : pass ? "PASS" : "MISS";
    printf("| %s | %.4g %s | %s %.4g %s | %s%s%s | %s |\n", name, measured, unit, higher_is_better ? ">=" : "<=", bound,
           unit, st, by[0] ? ", " : "", by, note);
    char n2[400], n1[160];
    snprintf(n2, sizeof n2, "%s%s%s", by, by[0] ? "; " : "", note);
    snprintf(n1, sizeof n1, "%s", name);
    clean(n2);
    clean(n1);
    /* margin: how far inside its bound a target is (> 1 passes), for the chart */
    double margin = higher_is_better ? measured / bound : bound / measured;
    fprintf(tf, "%s,%s,%.6g,%.6g,%s,%s,%.6g,%s\n", n1, scene, measured, bound, unit, st, margin, n2);
}
