/* core.c - result codes and parameter checks shared by the library. */
#include "internal.h"
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

const char *alf_result_str(alf_result r)
{
    switch (r) {
    case ALF_OK: return "ok";
    case ALF_ERR_PARAM: return "invalid parameter";
    case ALF_ERR_GEOMETRY: return "invalid geometry";
    case ALF_ERR_ALLOC: return "out of memory or table too large";
    case ALF_ERR_UNSUPPORTED: return "unsupported";
    case ALF_ERR_CANCELLED: return "cancelled";
    }
    return "unknown result";
}

alf_result alf__fail(alf_error *err, alf_result code, const char *fmt, ...)
{
    if (err) {
        va_list ap;
        err->code = code;
        va_start(ap, fmt);
        vsnprintf(err->msg, sizeof err->msg, fmt, ap);
        va_end(ap);
    }
    return code;
}

alf_result alf__finite(alf_error *err, const char *what, double v)
{
    if (!isfinite(v)) return alf__fail(err, ALF_ERR_PARAM, "%s = %g is not a finite number", what, v);
    return ALF_OK;
}

alf_result alf__length(alf_error *err, const char *what, double v)
{
    if (!(v >= ALF_LENGTH_MIN && v <= ALF_LENGTH_MAX))
        return alf__fail(err, ALF_ERR_PARAM, "%s = %g m must be in [%g, %g] m", what, v, ALF_LENGTH_MIN, ALF_LENGTH_MAX);
    return ALF_OK;
}

alf_result alf__coord(alf_error *err, const char *what, double v)
{
    if (!(fabs(v) <= ALF_LENGTH_MAX))
        return alf__fail(err, ALF_ERR_PARAM, "%s = %g m must be finite, within +-%g m", what, v, ALF_LENGTH_MAX);
    return ALF_OK;
}

char *alf_bound_text(double bound, char *buf, size_t n)
{
    if (!buf || n == 0) return buf;
    if (bound >= ALF_NO_BOUND) snprintf(buf, n, "none (the error could reach the peak)");
    else snprintf(buf, n, "%.2g of peak", bound);
    return buf;
}

const char *alf_model_name(alf_model m)
{
    switch (m) {
    case ALF_MODEL_PARAXIAL: return "paraxial";
    case ALF_MODEL_AUTO: return "auto";
    case ALF_MODEL_EXACT: return "exact";
    }
    return "?";
}

const char *alf_method_name(alf_method m)
{
    switch (m) {
    case ALF_METHOD_AUTO: return "auto";
    case ALF_METHOD_BRUTE: return "brute";
    case ALF_METHOD_SEPARABLE: return "separable";
    case ALF_METHOD_TABLE: return "table";
    }
    return "?";
}

int alf_method_parse(const char *s)
{
    if (!s) return -1;
    if (!strcmp(s, "auto")) return ALF_METHOD_AUTO;
    if (!strcmp(s, "brute")) return ALF_METHOD_BRUTE;
    if (!strcmp(s, "separable")) return ALF_METHOD_SEPARABLE;
    if (!strcmp(s, "table")) return ALF_METHOD_TABLE;
    return -1;
}

void alf_box_settle(alf_box *b)
{
    if (!b) return;
    double *lo = b->lo, *hi = b->hi, in[2][3];
    memcpy(in[0], lo, sizeof in[0]), memcpy(in[1], hi, sizeof in[1]);
    for (int c = 0; c < 3; c++) {
        double m = 0.125 * (hi[c] - lo[c]) + 0.01 * fmax(fabs(lo[c]), fabs(hi[c]));
        lo[c] = c == 2 ? fmax(lo[c] - m, 0.5 * lo[c]) : lo[c] - m;
        hi[c] += m;
    }
    for (int c = 0; c < 3; c++) {
        double e = hi[c] - lo[c], q = e / 8;
        if (c == 2) q = fmin(q, 0.25 * lo[c]);
        if (!(q > 0)) continue;
        q = exp2(floor(log2(q)));
        lo[c] = floor(lo[c] / q) * q;
        hi[c] = ceil(hi[c] / q) * q;
    }
    /* the padding stops at the domain's edges, so a gather takes the box
     * whenever it took the receivers */
    for (int c = 0; c < 3; c++) {
        if (c == 2 ? in[0][c] >= ALF_LENGTH_MIN : in[0][c] >= -ALF_LENGTH_MAX)
            lo[c] = fmax(lo[c], c == 2 ? ALF_LENGTH_MIN : -ALF_LENGTH_MAX);
        if (in[1][c] <= ALF_LENGTH_MAX) hi[c] = fmin(hi[c], ALF_LENGTH_MAX);
    }
}

double alf_memory_default(void)
{
    long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
    return pages > 0 && size > 0 ? 0.5 * (double)pages * (double)size : 4.0 * 1024 * 1024 * 1024;
}

alf_result alf__max_bytes(alf_error *err, const char *field, double v, double *cap)
{
    if (!(v >= 0.0))
        return alf__fail(err, ALF_ERR_PARAM, "%s = %g must be >= 0 bytes (0: half the machine's memory)", field, v);
    *cap = v > 0.0 ? v : alf_memory_default();
    return ALF_OK;
}

#define MB (1024.0 * 1024.0)

double alf__mem_about(const alf__mem *m)
{
    double p = 0.0;
    for (int i = 0; i < 4; i++) p += m->pending[i];
    return m->outside + m->held + p;
}

int alf__mem_take(alf__mem *m, double bytes, const char *what)
{
    if (m->outside + m->held + bytes <= m->cap) {
        m->held += bytes;
        if (m->held > m->peak) m->peak = m->held;
        return 0;
    }
    m->refused = 1;
    alf__fail(m->err, ALF_ERR_ALLOC, "gather: about %.4g MB needed (%s: %.4g MB on %.4g MB held), over the memory cap "
              "of %.4g MB (%s)", (alf__mem_about(m) + bytes) / MB, what, bytes / MB, (m->outside + m->held) / MB,
              m->cap / MB, m->field);
    return 1;
}
