/* white.c - Young's slits in white light. Model size in wavelengths: n
 * wavelengths over 380-780 nm, resolved to linear sRGB, against the Fresnel
 * reference at 61 wavelengths; alf-table and the OPD table at tol 1e-3. */
#include "bench.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NREF 61

/* The colour reference (3 per receiver, linear sRGB) at sref's wavelengths; returns its peak. */
static double white_reference(const bench_scene *s, const alf_spectrum *sref, double *ref)
{
    int w = s->w;
    double *rx = xcalloc((size_t)NREF * w, sizeof *rx), *ry = xcalloc((size_t)NREF * w, sizeof *ry), peak = 0;
    for (int l = 0; l < NREF; l++) {
        bench_scene sl = *s;
        sl.lambda = sref->lambda[l];
        scene_axis_refs(&sl, rx + l * w, ry + l * w);
    }
#pragma omp parallel for schedule(static)
    for (long k = 0; k < s->n; k++) {
        double irr[ALF_MAX_WAVELENGTHS];
        for (int l = 0; l < NREF; l++) irr[l] = rx[l * w + k % w] * ry[l * w + k / w];
        alf_spectrum_resolve(sref, irr, ref + 3 * k);
    }
    free(rx), free(ry);
    for (long k = 0; k < 3 * s->n; k++) peak = fmax(peak, ref[k]);
    return peak;
}

/* alf-table and the OPD table (mopd samples) at each wavelength count nl[i];
 * levels holds the count for this sweep. Returns the number made. */
static int white_cfgs(const int *nl, int nn, int mopd, cfg *c)
{
    int nc = 0;
    for (int i = 0; i < nn; i++) {
        cfg a = mk(BM_ALF_TABLE, 0, 0, 1e-3, 0), o = mk(BM_OPD, ALF_METHOD_TABLE, mopd, 1e-3, 0);
        cfg *x[2] = {&a, &o};
        for (int m = 0; m < 2; m++) {
            x[m]->variant = m == 1 ? ALF_METHOD_TABLE : 0;
            x[m]->levels = nl[i];
            char p[64];
            snprintf(p, sizeof p, "n=%d %.50s", nl[i], x[m]->param);
            snprintf(x[m]->param, sizeof x[m]->param, "%s", p);
            c[nc++] = *x[m];
        }
    }
    return nc;
}

/* One timed run of c over S's wavelengths into rgb (the sum of weighted
 * monochrome runs); first: the sample counts of the first wavelength.
 * Returns 0 or -1 (a wavelength failed). */
static int white_run(const bench_scene *s, const alf_spectrum *S, cfg *c, int first, double *I, double *rgb)
{
    double t0 = now(), build = 0;
    memset(rgb, 0, 3 * sizeof *rgb * (size_t)s->n);
    int fail = 0;
    for (int l = 0; l < S->n && !fail; l++) {
        bench_scene sl = *s;
        sl.lambda = sl.light.lambda = S->lambda[l];
        cfg once = *c;
        once.levels = 0, once.nt = 0, once.noerr = 1;
        fail = run_cfg(&sl, &once, I);
        build += once.build_ms;
        if (l == 0 && first) c->sx = once.sx, c->sy = once.sy, c->nodes = once.nodes;
        const double *wl = S->weight[l];
#pragma omp parallel for schedule(static)
        for (long k = 0; k < s->n; k++)
            for (int q = 0; q < 3; q++) rgb[3 * k + q] += wl[q] * I[k];
    }
    if (fail) return -1;
    if (c->nt < MAXREP) {
        c->t[c->nt] = 1e3 * (now() - t0);
        c->bt[c->nt++] = build;
    }
    return 0;
}

/* The colour errors of the first run: max over the subset and everywhere,
 * and the mean Delta E 76 over the subset, in the note. */
static void white_score(const bench_scene *s, cfg *c, const double *rgb, const double *ref, double peak)
{
    double em = 0, ef = 0, de = 0;
    for (long k = 0; k < s->n; k++)
        for (int q = 0; q < 3; q++) ef = fmax(ef, fabs(rgb[3 * k + q] - ref[3 * k + q]));
    for (long m = 0; m < s->nsub; m++) {
        long k = s->sub[m];
        double a[3], b[3];
        for (int q = 0; q < 3; q++) {
            em = fmax(em, fabs(rgb[3 * k + q] - ref[3 * k + q]));
            a[q] = rgb[3 * k + q] / peak, b[q] = ref[3 * k + q] / peak;
        }
        de += alf_delta_e76(a, b);
    }
    c->err = em / peak, c->err_full = ef / peak;
    c->timed = s->n;
    snprintf(c->note, sizeof c->note, "mean dE76 %.3g over the subset (rgb / peak); reference %d wavelengths",
             de / s->nsub, NREF);
    say("    %-16s %-28s %10.3f ms  err %.2e (full %.2e)  %s\n", c->vname, c->param, c->t[0], c->err, c->err_full,
        c->note);
}

/* young-white.csv and its rows in all; mono: young's monochrome sweep, which
 * sizes the OPD tables. Leaves the 7-wavelength alf-table numbers in bc. */
void young_white(bench_ctx *bc, FILE *all, const result_set *mono)
{
    static const int full_n[] = {3, 5, 7, 11, 15, 31};
    static const int quick_n[] = {3, 7};
    int quick = bc->opt.quick;
    const int *nl = quick ? quick_n : full_n;
    int nn = quick ? 2 : 6, w = quick ? 128 : 512;
    bench_scene s;
    if (scene_planar(&s, "young-white", "young", NULL, w, 550e-9)) return;
    scene_subsets(&s, 512, 0);
    scene_reference(&s); /* 550 nm: the box and subsets; the colour reference below */
    alf_spectrum sref, sp[8];
    alf_error e;
    alf_spectrum_make(&sref, NREF, 380, 780, &e);
    double *ref = xcalloc(3 * (size_t)s.n, sizeof *ref), peak = white_reference(&s, &sref, ref);
    for (int i = 0; i < nn; i++) alf_spectrum_make(&sp[i], nl[i], 380, 780, &e);
    cfg c[2 * 8];
    int nc = white_cfgs(nl, nn, opd_samples_for(mono->c, mono->n, 1e-3), c);
    int reps = bc->opt.reps < 3 ? bc->opt.reps : 3;
    say("young-white: %d configurations (wavelengths x method), %d repeats, reference %d wavelengths\n", nc, reps,
        NREF);
    double *I = xcalloc((size_t)s.n, sizeof *I), *rgb = xcalloc(3 * (size_t)s.n, sizeof *rgb);
    for (int r = 0; r < reps; r++) {
        for (int i = 0; i < nc; i++) {
            int si = 0;
            while (nl[si] != c[i].levels) si++;
            if (white_run(&s, &sp[si], &c[i], r == 0, I, rgb)) {
                c[i].failed = 1;
                continue;
            }
            if (r == 0) white_score(&s, &c[i], rgb, ref, peak);
        }
        say("  young-white: repeat %d of %d done\n", r + 1, reps);
    }
    result_set *rs = result_new(bc, s.name);
    rs->n = nc;
    memcpy(rs->c, c, sizeof *c * (size_t)nc);
    FILE *f = csv_open(bc, "young-white.csv", SWEEP_HEADER);
    for (int i = 0; i < nc; i++) {
        if (c[i].failed) continue;
        csv_row(f, &s, &c[i]);
        csv_row(all, &s, &c[i]);
        if (c[i].levels == 7 && c[i].method == BM_ALF_TABLE && c[i].tol == 1e-3)
            bc->white_ms7 = median(c[i].t, c[i].nt), bc->white_err7 = c[i].err,
            bc->white_build7 = median(c[i].bt, c[i].nt);
    }
    fclose(f);
    free(I), free(rgb), free(ref);
    scene_free(&s);
}
