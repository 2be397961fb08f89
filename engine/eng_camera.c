/* eng_camera.c - look-at cameras, perspective and orthographic.
 *
 * The matrices follow cglm's glm_lookat / glm_perspective / glm_ortho (RH, clip
 * z in [-w, w]) term by term, but in double: cglm is float-only, and G-buffer
 * positions are compared pixel by pixel with Fourier optics, where float's 1e-7
 * would be the largest error in the chain. eng_camera_matrices hands the same
 * matrices to cglm users, and the tests check both against cglm. */
#include "eng_internal.h"

#include <cglm/cglm.h>
#include <string.h>

/* Zero up: a view within acos(0.99), about 8 degrees, of the y axis takes +z
 * as up instead of +y, which would be nearly parallel to it. */
#define UP_FALLBACK_COS 0.99
/* |view x up| below this (both unit): up along the view, no image plane. */
#define PARALLEL_EPS 1e-6

static eng_camera camera_place(eng_camera c, const double eye[3], const double target[3], const double up[3])
{
    memcpy(c.eye, eye, sizeof c.eye);
    memcpy(c.target, target, sizeof c.target);
    if (up)
        memcpy(c.up, up, sizeof c.up);
    return c;
}

eng_camera eng_camera_look_at(const double eye[3], const double target[3], const double up[3],
                              double fovy, double znear, double zfar)
{
    eng_camera c = { .proj = ENG_PROJ_PERSPECTIVE, .fovy = fovy, .znear = znear, .zfar = zfar };
    return camera_place(c, eye, target, up);
}

eng_camera eng_camera_ortho(const double eye[3], const double target[3], const double up[3],
                            double sx, double sy, double znear, double zfar)
{
    eng_camera c = { .proj = ENG_PROJ_ORTHO, .sx = sx, .sy = sy, .znear = znear, .zfar = zfar };
    return camera_place(c, eye, target, up);
}

eng_camera eng_camera_screen(const double centre[3], const double normal[3], const double up[3],
                             double sx, double sy)
{
    /* The eye one screen size away along the normal, the screen midway
     * between the near and far planes. */
    double n[3], d = sx > sy ? sx : sy, eye[3];
    eng_normalize3(normal, n);
    for (int k = 0; k < 3; k++)
        eye[k] = centre[k] + d * n[k];
    return eng_camera_ortho(eye, centre, up, sx, sy, 0.5 * d, 1.5 * d);
}

/* Zero up means "whatever is not along the view": +y, else +z. */
static void camera_up(const eng_camera *c, const double f[3], double up[3])
{
    if (c->up[0] || c->up[1] || c->up[2]) {
        memcpy(up, c->up, 3 * sizeof *up);
        return;
    }
    up[0] = 0, up[1] = 1, up[2] = 0;
    if (fabs(f[1]) > UP_FALLBACK_COS)
        up[1] = 0, up[2] = 1;
}

void eng_camera_basis(const eng_camera *c, double right[3], double up[3], double fwd[3])
{
    double f[3], s[3], u[3], upv[3];
    eng_sub3(c->target, c->eye, f);
    eng_normalize3(f, f);
    camera_up(c, f, upv);
    eng_cross3(f, upv, s);
    eng_normalize3(s, s);
    eng_cross3(s, f, u);
    if (right) memcpy(right, s, sizeof s);
    if (up) memcpy(up, u, sizeof u);
    if (fwd) memcpy(fwd, f, sizeof f);
}

eng_result eng_camera_check(const eng_camera *c, eng_error *err)
{
    if (!c)
        return eng_fail(err, ENG_ERR_PARAM, "camera is NULL");
    if (!eng_finite3(c->eye) || !eng_finite3(c->target) || !eng_finite3(c->up))
        return eng_fail(err, ENG_ERR_PARAM, "camera: eye, target or up is not finite");
    double f[3], up[3], s[3];
    eng_sub3(c->target, c->eye, f);
    if (eng_normalize3(f, f) == 0)
        return eng_fail(err, ENG_ERR_PARAM, "camera: eye equals target (%g, %g, %g)",
                        c->eye[0], c->eye[1], c->eye[2]);
    camera_up(c, f, up);
    eng_normalize3(up, up);
    eng_cross3(f, up, s);
    if (sqrt(eng_dot3(s, s)) < PARALLEL_EPS)
        return eng_fail(err, ENG_ERR_PARAM, "camera: up (%g, %g, %g) is parallel to the view direction",
                        c->up[0], c->up[1], c->up[2]);
    if (!(c->zfar > c->znear) || !isfinite(c->znear) || !isfinite(c->zfar))
        return eng_fail(err, ENG_ERR_PARAM, "camera: need znear < zfar, finite (znear %g, zfar %g)",
                        c->znear, c->zfar);
    if (c->proj == ENG_PROJ_PERSPECTIVE) {
        if (!(c->znear > 0))
            return eng_fail(err, ENG_ERR_PARAM, "camera: perspective znear %g must be > 0", c->znear);
        if (!(c->fovy > 0 && c->fovy < ENG_PI))
            return eng_fail(err, ENG_ERR_PARAM, "camera: fovy %g rad outside (0, pi)", c->fovy);
        if (!(c->aspect >= 0 && c->aspect < INFINITY))
            return eng_fail(err, ENG_ERR_PARAM, "camera: aspect %g must be >= 0 (0: from the image)",
                            c->aspect);
    } else if (c->proj == ENG_PROJ_ORTHO) {
        if (!(c->sx > 0 && c->sx < INFINITY) || !(c->sy > 0 && c->sy < INFINITY))
            return eng_fail(err, ENG_ERR_PARAM, "camera: ortho size %g x %g must be positive",
                            c->sx, c->sy);
    } else {
        return eng_fail(err, ENG_ERR_PARAM, "camera: unknown projection %d", (int)c->proj);
    }
    return ENG_OK;
}

static void camera_view(const eng_camera *c, double m[4][4])
{
    double s[3], u[3], f[3];
    eng_camera_basis(c, s, u, f);
    memset(m, 0, 16 * sizeof **m);
    for (int k = 0; k < 3; k++) {
        m[k][0] = s[k];
        m[k][1] = u[k];
        m[k][2] = -f[k];
    }
    m[3][0] = -eng_dot3(s, c->eye);
    m[3][1] = -eng_dot3(u, c->eye);
    m[3][2] = eng_dot3(f, c->eye);
    m[3][3] = 1;
}

static void camera_proj(const eng_camera *c, int w, int h, double m[4][4])
{
    double n = c->znear, fa = c->zfar;
    memset(m, 0, 16 * sizeof **m);
    if (c->proj == ENG_PROJ_ORTHO) {
        m[0][0] = 2 / c->sx;
        m[1][1] = 2 / c->sy;
        m[2][2] = -2 / (fa - n);
        m[3][2] = -(fa + n) / (fa - n);
        m[3][3] = 1;
    } else {
        double aspect = c->aspect > 0 ? c->aspect : (double)w / h;
        double f = 1 / tan(0.5 * c->fovy), fn = 1 / (n - fa);
        m[0][0] = f / aspect;
        m[1][1] = f;
        m[2][2] = (n + fa) * fn;
        m[2][3] = -1;
        m[3][2] = 2 * n * fa * fn;
    }
}

void eng_camera_view_proj(const eng_camera *c, int w, int h, double vp[4][4])
{
    double v[4][4], p[4][4];
    camera_view(c, v);
    camera_proj(c, w, h, p);
    for (int col = 0; col < 4; col++)
        for (int row = 0; row < 4; row++) {
            double s = 0;
            for (int k = 0; k < 4; k++)
                s += p[k][row] * v[col][k];
            vp[col][row] = s;
        }
}

void eng_camera_matrices(const eng_camera *c, int w, int h, mat4 view, mat4 proj)
{
    double v[4][4], p[4][4];
    camera_view(c, v);
    camera_proj(c, w, h, p);
    for (int col = 0; col < 4; col++)
        for (int row = 0; row < 4; row++) {
            view[col][row] = (float)v[col][row];
            proj[col][row] = (float)p[col][row];
        }
}

int eng_camera_project(const eng_camera *c, int w, int h, const double p[3],
                       double px[2], double *depth)
{
    if (!c || !p || !px || w < 1 || h < 1)
        return 0;
    double s[3], u[3], f[3], d[3];
    eng_camera_basis(c, s, u, f);
    eng_sub3(p, c->eye, d);
    double X = eng_dot3(s, d), Y = eng_dot3(u, d), Z = eng_dot3(f, d), nx, ny;
    if (depth)
        *depth = Z;
    if (c->proj == ENG_PROJ_ORTHO) {
        nx = 2 * X / c->sx;
        ny = 2 * Y / c->sy;
    } else {
        if (!(Z > 0))
            return 0;
        double aspect = c->aspect > 0 ? c->aspect : (double)w / h;
        double t = tan(0.5 * c->fovy);
        nx = X / (Z * t * aspect);
        ny = Y / (Z * t);
    }
    px[0] = (nx * 0.5 + 0.5) * w;
    px[1] = (0.5 - ny * 0.5) * h;
    return Z >= c->znear && Z <= c->zfar;
}

eng_result eng_camera_frame_box(const eng_camera *c, const double (*pts)[3], int n, int w, int h, eng_camera *out,
                                eng_error *err)
{
    eng_result r = eng_camera_check(c, err);
    if (r) return r;
    if (!pts || n < 1 || w < 1 || h < 1 || !out)
        return eng_fail(err, ENG_ERR_PARAM, "frame box: %d points for a %dx%d image (need points and a size)", n, w, h);
    double ctr[3] = {0, 0, 0}, s[3], u[3], f[3];
    for (int i = 0; i < n; i++) {
        if (!eng_finite3(pts[i])) return eng_fail(err, ENG_ERR_PARAM, "frame box: point %d is not finite", i);
        for (int k = 0; k < 3; k++) ctr[k] += pts[i][k] / n;
    }
    eng_camera_basis(c, s, u, f);
    double aspect = c->aspect > 0 ? c->aspect : (double)w / h, ty = tan(0.5 * c->fovy), tx = ty * aspect;
    /* Perspective: a point at (x, y, z) from the centre (right, up,
     * forward) is in view at eye distance D when |x| <= (D + z) tx and
     * |y| <= (D + z) ty; the nearest D that holds for every point touches
     * the frustum with one of them. Ortho: the extents, the eye kept. */
    double d = -INFINITY, ex = 0, ey = 0, zmin = INFINITY, zmax = -INFINITY;
    for (int i = 0; i < n; i++) {
        double p[3];
        eng_sub3(pts[i], ctr, p);
        double x = fabs(eng_dot3(p, s)), y = fabs(eng_dot3(p, u)), z = eng_dot3(p, f);
        d = fmax(d, fmax(x / tx, y / ty) - z);
        ex = fmax(ex, x), ey = fmax(ey, y);
        zmin = fmin(zmin, z), zmax = fmax(zmax, z);
    }
    *out = *c;
    memcpy(out->target, ctr, sizeof ctr);
    if (c->proj == ENG_PROJ_ORTHO) {
        if (!(ex > 0 || ey > 0)) return eng_fail(err, ENG_ERR_PARAM, "frame box: the points have no extent across the view");
        double sy = fmax(2 * ey, 2 * ex / aspect), back[3];
        eng_sub3(c->eye, c->target, back);
        out->sy = sy, out->sx = sy * aspect;
        /* the camera's own distance, or far enough that every point is in front */
        d = fmax(sqrt(eng_dot3(back, back)), sy - 2 * zmin);
    } else if (!(d > -zmin) || !isfinite(d)) {
        return eng_fail(err, ENG_ERR_PARAM, "frame box: the points have no extent across the view");
    }
    for (int k = 0; k < 3; k++) out->eye[k] = ctr[k] - d * f[k];
    /* near and far around the points' depths, far no nearer than the
     * camera's own (what lies behind them stays in the picture) */
    out->znear = 0.5 * (d + zmin);
    out->zfar = fmax(c->zfar, 2 * (d + zmax));
    return eng_camera_check(out, err);
}
