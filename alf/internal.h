/* internal.h - helpers shared by the library's sources; not installed. */
#ifndef ALF_INTERNAL_H
#define ALF_INTERNAL_H
#include "alf.h"
#include <math.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Sets err (if any) and returns code. */
alf_result alf__fail(alf_error *err, alf_result code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Finite and > 0, else ALF_ERR_PARAM naming `what` and its value. */
alf_result alf__positive(alf_error *err, const char *what, double v);
alf_result alf__finite(alf_error *err, const char *what, double v);

static inline double alf__sinc(double u)
{
    double pu = M_PI * u;
    if (fabs(pu) < 1e-4) return 1.0 - pu * pu / 6.0;
    return sin(pu) / pu;
}

/* Table 1's rect row: T of rect(x/A), 0 outside |x| < A/2. */
static inline double alf__t_rect(double x, double theta, double a, double lambda)
{
    double l = a - 2.0 * fabs(x);
    if (l <= 0.0) return 0.0;
    return 2.0 * l * alf__sinc(2.0 * l * theta / lambda);
}

/* Catmull-Rom weights for fraction f in [0, 1) over nodes -1, 0, 1, 2. */
static inline void alf__cr_weights(double f, double w[4])
{
    double f2 = f * f, f3 = f2 * f;
    w[0] = 0.5 * (-f3 + 2.0 * f2 - f);
    w[1] = 0.5 * (3.0 * f3 - 5.0 * f2 + 2.0);
    w[2] = 0.5 * (-3.0 * f3 + 4.0 * f2 + f);
    w[3] = 0.5 * (f3 - f2);
}
#endif
