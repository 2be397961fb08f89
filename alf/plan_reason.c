/* plan_reason.c - alf_plan.reason, the planner's choices in one line of
 * prose, written from the plan's fields alone: whatever the line says, a
 * caller can read from the fields (alf.h) without parsing it. */
#include "gather_impl.h"
#include <stdarg.h>
#include <stdio.h>

/* An appending writer into a fixed buffer; output past its end is dropped. */
typedef struct prose {
    char *buf;
    size_t cap, len;
} prose;

__attribute__((format(printf, 2, 3))) static void put(prose *w, const char *fmt, ...)
{
    if (w->len + 1 >= w->cap) return;
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(w->buf + w->len, w->cap - w->len, fmt, ap);
    va_end(ap);
    if (n > 0) w->len = w->len + (size_t)n < w->cap ? w->len + (size_t)n : w->cap - 1;
}

/* The axis's rule: its samples' error, relative to the axis's peak, and
 * the axis's share of tol where it is not all of it. */
static void rule_prose(prose *w, const alf_plan *pl, const alf_axis_plan *p)
{
    if (p->samples == 0) return;
    if (p->gauss_order)
        put(w, ", Gauss-Legendre %d a panel on %d kink-free pieces, bound %.2g of peak", p->gauss_order, p->pieces,
            p->probe_error);
    else if (!pl->samples_forced)
        put(w, ", midpoint rule, %.2g of peak at the probes", p->probe_error);
    if (p->tol < pl->tol) put(w, ", its share of tol %.2g", p->tol);
}

/* The X x 1/Z table's fate, after the axis's samples (TABLE only). */
static void table_prose(prose *w, const alf_plan *pl, const alf_axis_plan *p)
{
    switch (p->table) {
    case ALF_TABLE_NOT_ASKED:
    case ALF_TABLE_FAR_FIELD: return;
    case ALF_TABLE_OPEN: put(w, ", open: exact, no table"); return;
    case ALF_TABLE_OVER_CAP:
        put(w, ", table would need %ld x %ld nodes (> %ld): separable gather used", p->table_need_n,
            p->table_need_nz, TABLE_MAX_NODES);
        return;
    case ALF_TABLE_DEARER:
        put(w, ", table of %ld x %ld nodes exceeds the %ld receivers: separable gather used", p->table_need_n,
            p->table_need_nz, pl->receiver_count);
        return;
    case ALF_TABLE_BUILT:
        put(w, ", table %d x %d (%.0f nodes per fringe of span/(lambda Z))", p->table_n, p->table_nz,
            alf__nodes_per_period(alf__table_tol(p)));
        return;
    }
}

static const char *far_excluded_prose(alf_far_why why)
{
    switch (why) {
    case ALF_FAR_WHY_OFF: return "off by request";
    case ALF_FAR_WHY_BRUTE: return "not with the brute method (the paper's loop, the reference)";
    case ALF_FAR_WHY_LEVELS: return "not with progressive levels";
    case ALF_FAR_WHY_POINT_SOURCE: return "not for a point source (plane waves only)";
    default: return "n/a";
    }
}

/* Why a far-field table that was sized is not used, for its cost. */
static void far_cost_prose(prose *w, const alf_plan *pl, const alf_axis_plan *p)
{
    switch (p->far_why) {
    case ALF_FAR_WHY_OVER_CAP: put(w, "its table would need %.0f nodes (> %ld)", p->far_nodes, TABLE_MAX_NODES); return;
    case ALF_FAR_WHY_DEARER:
        put(w, "its table of %.0f nodes costs more than the %ld receivers", p->far_nodes, pl->receiver_count);
        return;
    case ALF_FAR_WHY_DEARER_UNCOUNTED:
        put(w, "its table of %.0f nodes costs more than the %ld receivers' gathers a separable gather spends "
               "on an unknown receiver count", p->far_nodes, FAR_NODES_UNCOUNTED);
        return;
    case ALF_FAR_WHY_TABLE_CHEAPER:
        put(w, "the exact X x 1/Z table (%ld x %ld) costs no more than its %.0f nodes", p->table_need_n,
            p->table_need_nz, p->far_nodes);
        return;
    default: return;
    }
}

/* The far field's fate on one axis. */
static void far_prose(prose *w, const alf_plan *pl, const alf_axis_plan *p, const char *an)
{
    double ftol = FAR_TOL_SHARE * p->tol, flimit = pl->tol > MODEL_TOL_FLOOR ? pl->tol : MODEL_TOL_FLOOR;
    const char *ltag = p->far_lens_form ? " (the lens's aperture at 1/Z - 1/f)" : "";
    const char *forced = pl->far_field_forced ? " (forced)" : "";
    if (p->far == ALF_FAR_NOT_APPLICABLE) {
        if (p->far_why == ALF_FAR_WHY_NO_DISTRIBUTED)
            put(w, "%s far field n/a (no distributed part)", an);
        else if (pl->point_source)
            put(w, "%s far field %s: N_F %.3g", an, far_excluded_prose(p->far_why), p->fresnel_number);
        else
            put(w, "%s far field %s: N_F %.3g, bound %.2g", an, far_excluded_prose(p->far_why), p->fresnel_number,
                p->far_field_error);
        return;
    }
    if (p->far == ALF_FAR_DECLINED) {
        if (p->far_why == ALF_FAR_WHY_BOUND)
            put(w, "%s near/intermediate zone: N_F=%.3g%s, bound %.2g > its tol/4 = %.2g", an, p->fresnel_number, ltag,
                p->far_field_error, ftol);
        else if (p->far_why == ALF_FAR_WHY_BOUND_UNKNOWN)
            put(w, "%s near/intermediate zone: N_F=%.3g, far-field bound unknown (t not known here)", an,
                p->fresnel_number);
        else if (p->far_why == ALF_FAR_WHY_BOUND_AT_PEAK)
            put(w, "%s near/intermediate zone: N_F=%.3g%s, bound %.2g (of the receivers' peak) > its tol/4 = %.2g", an,
                p->fresnel_number, ltag, p->far_field_error, ftol);
        else {
            put(w, "%s far field%s not used: N_F %.3g%s, bound %.2g, but ", an, forced, p->fresnel_number, ltag,
                p->far_field_error);
            far_cost_prose(w, pl, p);
        }
        return;
    }
    int beyond = p->far == ALF_FAR_FORCED_BEYOND, ranged = beyond || pl->far_field_forced;
    put(w, "%s far field%s: N_F %.3g%s, bound %.2g %s %s %.2g: 1D table of %d nodes over theta [%.4g, %.4g] "
           "(%.0f per lambda/D, %s)",
        an, beyond ? " FORCED BEYOND ITS RANGE" : forced, p->fresnel_number, ltag, p->far_field_error,
        beyond ? ">" : "<=", ranged ? "max(tol, 1e-3)" : "its tol/4", ranged ? flimit : ftol, p->table_n,
        p->far_theta_lo, p->far_theta_hi, alf__nodes_per_period(ftol),
        p->far_closed_form ? "closed form" : "summed over the samples");
}

void alf__plan_reason(alf_plan *pl)
{
    prose w = {pl->reason, sizeof pl->reason, 0};
    pl->reason[0] = '\0';
    const alf_axis_plan *x = &pl->x, *y = &pl->y;
    double ptol = pl->tol > MODEL_TOL_FLOOR ? pl->tol : MODEL_TOL_FLOOR;
    put(&w, "%s%s%s: x %d samples (Nyquist %d, fmax %.3g/m, %d intervals, %d point terms)",
        alf_method_name(pl->requested), pl->requested != pl->method ? " as " : "",
        pl->requested != pl->method ? alf_method_name(pl->method) : "", x->samples, x->nyquist, x->fmax, x->intervals,
        x->points);
    rule_prose(&w, pl, x);
    table_prose(&w, pl, x);
    put(&w, "; y %d samples (Nyquist %d, fmax %.3g/m)", y->samples, y->nyquist, y->fmax);
    rule_prose(&w, pl, y);
    table_prose(&w, pl, y);
    put(&w, "; %s; ", pl->samples_forced ? (pl->undersampled ? "FORCED BELOW NYQUIST: expect aliasing" : "forced count")
                                          : "planner's count");
    /* the numbers the flag is computed from, so that the words agree with
     * them: the bound at the receivers against the tolerance it is held to */
    char bt[64];
    if (pl->model_requested == ALF_MODEL_AUTO)
        put(&w, "model auto: %s, the paraxial bound %s (%s) %s its share of tol %.2g%s; exact's brute sum %.2g evaluations; ",
            alf_model_name(pl->model), alf_bound_text(pl->paraxial_error, bt, sizeof bt),
            pl->paraxial_derived ? "derived" : "angle model",
            pl->paraxial_error <= pl->auto_paraxial_tol ? "within" : "over", pl->auto_paraxial_tol,
            pl->model == ALF_MODEL_PARAXIAL && pl->paraxial_error > pl->auto_paraxial_tol
                ? (pl->x.points || pl->y.points || !pl->x.samples || !pl->y.samples
                       ? " (exact rays need every axis closed and no pinholes: paraxial kept)"
                       : pl->receiver_count <= 0 ? " (no receiver count told, so exact rays' cost is unknown: paraxial kept)"
                       : " (exact rays' brute sum would pass its cap of evaluations: paraxial kept)")
                : "", pl->auto_exact_work);
    if (pl->model == ALF_MODEL_EXACT)
        put(&w, "exact rays: the cubic path term (corrected to first order) <= %.2g rad, max angle %.2f deg%s; ",
            pl->exact_bound, pl->max_angle * 180.0 / M_PI,
            pl->exact_beyond ? " (past its first-order correction: its square over 2, a loose bound on what that leaves, passes the model's tol)" : "");
    else
        put(&w, "paraxial: max angle %.2f deg, the model's error bound there %s (%s) against %.0e%s; ",
            pl->max_angle * 180.0 / M_PI, alf_bound_text(pl->paraxial_error, bt, sizeof bt),
            pl->paraxial_derived ? "derived" : "angle model", ptol,
            pl->beyond_paraxial ? " (BEYOND PARAXIAL RANGE)" : "");
    far_prose(&w, pl, x, "x");
    put(&w, "; ");
    far_prose(&w, pl, y, "y");
}
