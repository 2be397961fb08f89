/* eng.h - the engine's geometry and raster half: meshes, cameras, clipping,
 * tile binning, a fixed-point tile rasteriser, G-buffer, shadow maps and
 * image files. It knows triangles and pixels and nothing of optics (alf/).
 *
 * Manual
 * ------
 * Units: SI metres and radians. Right-handed world; a camera looks from eye
 * to target with cglm's conventions (RH, clip z in [-w, w]). Pixel (i, j) is
 * column i from the left, row j from the top (row 0 at the top); it spans
 * [i, i+1) x [j, j+1) in pixel coordinates and is sampled at its centre
 * (i + 1/2, j + 1/2). Images store row 0 first (top-down); PFM files are
 * written bottom-up as that format requires.
 *
 * A frame (llvmpipe's split: setup fills per-tile bins, rast consumes them):
 *
 *     eng_raster_begin(r, &camera, err);   // camera for this frame, bins emptied
 *     eng_raster_draw(r, mesh, err);       // transform, clip, cull, set up (serial)
 *     ...
 *     eng_raster_gbuffer(r, gb, err);      // bin, then one OpenMP task per tile
 *
 * The frame stays set up until the next begin, so it can be rendered again to
 * another output (eng_raster_depth, eng_raster_coverage).
 *
 * Rasterisation rules. Vertices snap to 1/256 pixel (ENG_SUBPIXEL_BITS);
 * coverage is decided by exact integer half-space edge functions at pixel
 * centres with a top-left fill rule, so triangles sharing an edge cover each
 * pixel along it exactly once, with no gaps. Triangles are clipped in
 * homogeneous space against the near plane (z >= -w, i.e. distance >= znear:
 * the camera may stand inside a room; a triangle may become two or more), the
 * far plane, and a guard band far outside the screen that keeps the fixed-point
 * arithmetic in range. Back faces are culled if asked (eng_cull); front faces
 * are counter-clockwise seen from the camera. The depth test keeps the nearest
 * fragment; on exact ties, the triangle drawn first. Attributes (world position,
 * normal, depth) are interpolated perspective-correctly in double precision from
 * the unsnapped vertex positions, evaluated at the pixel centre, so a pixel's
 * position lies on its own viewing ray to double rounding: on a head-on
 * orthographic screen (eng_camera_screen) pixel (i, j) sees exactly
 * X = -Sx/2 + (i + 1/2) Sx/W, Y = Sy/2 - (j + 1/2) Sy/H. (Coverage, decided on
 * snapped vertices, may give a centre within 1/512 pixel of an edge to the
 * triangle across it; that triangle's plane is then extrapolated, still on the ray.)
 * Normals are interpolated and renormalised, never flipped towards the viewer.
 *
 * Ownership. *_create returns an object the caller owns and frees with the
 * matching *_destroy (NULL accepted). Pointer parameters are borrowed for the
 * duration of the call; the raster copies what it keeps from a drawn mesh, so a
 * mesh may change or be freed right after eng_raster_draw. Plain structs
 * (eng_mesh, eng_gbuffer, eng_image, eng_imagef) have public fields; those made
 * by *_create own their arrays, but a caller may also fill one in over its own
 * memory and pass it to functions that only read or write pixels.
 *
 * Threading. An eng_raster or eng_shadow is used by one thread at a time; its
 * render calls parallelise internally with OpenMP over tiles (one thread owns a
 * tile, no atomics). Read-only calls (eng_shadow_query, the image and mesh
 * readers) are safe from any number of threads. There is no global state
 * (stb's few globals are left at their defaults).
 *
 * Determinism. A pixel's value depends only on the frame's inputs: never on the
 * thread count, the tile order or the tile size. G-buffers are byte-identical
 * for any OMP_NUM_THREADS and for tiles of 32 or 64 within one build; another
 * compiler or flags that fuse multiply-adds (-ffp-contract=fast) change low bits.
 *
 * Errors. Functions that can fail return eng_result and, when err is not NULL,
 * fill err->msg with a sentence naming the bad parameter or the file and line.
 * Bad input (an OBJ or PFM file, NaN coordinates) never crashes, and a failed
 * write never leaves a partial file: output goes to a temporary file in the
 * same directory, renamed over the destination on success.
 *
 * Shading pass: iterate the tiles the raster used, one OpenMP task per tile:
 *
 *     #pragma omp parallel for schedule(dynamic, 1)
 *     for (int t = 0; t < gb->grid.count; t++) {
 *         eng_rect R = eng_tile_grid_rect(&gb->grid, t);
 *         for (int y = R.y0; y < R.y1; y++)
 *             for (int x = R.x0; x < R.x1; x++) {
 *                 size_t k = (size_t)y * gb->w + x;
 *                 if (gb->id[k] < 0) continue;              // nothing visible
 *                 shade(gb->pos + 3 * k, gb->normal + 3 * k, gb->albedo + 3 * k);
 *             }
 *     }
 */
#ifndef ENG_H
#define ENG_H

#include <stddef.h>
#include <stdint.h>
#include <cglm/types.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---------------------------------------------------------------- results */

/* The first five codes equal alf_result's (alf.h), so an optics failure
 * passes through the engine with its own code and message; the optics'
 * ALF_ERR_CANCELLED (a progress hook said stop) becomes ENG_ERR_CANCELLED. */
typedef enum eng_result {
    ENG_OK = 0,
    ENG_ERR_PARAM,      /* a parameter out of range, NaN or infinite (ALF_ERR_PARAM) */
    ENG_ERR_GEOMETRY,   /* e.g. a receiver behind the occluder (ALF_ERR_GEOMETRY) */
    ENG_ERR_ALLOC,      /* out of memory, or a size larger than allowed (ALF_ERR_ALLOC) */
    ENG_ERR_UNSUPPORTED,/* a combination the optics do not model (ALF_ERR_UNSUPPORTED) */
    ENG_ERR_IO,         /* a file could not be opened, read, written or renamed */
    ENG_ERR_PARSE,      /* a malformed input file; msg names the file and line */
    ENG_ERR_CANCELLED   /* a progress callback asked to stop (eng_frame_set_progress, ALF_ERR_CANCELLED) */
} eng_result;

typedef struct eng_error {
    eng_result code;
    char msg[256];
} eng_error;

const char *eng_result_str(eng_result r);

#define ENG_MAX_DIM 16384        /* largest image or raster width and height */
#define ENG_SUBPIXEL_BITS 8      /* fixed: the guard band's integer range assumes it */

/* ----------------------------------------------------------------- meshes */

/* An indexed triangle mesh in world coordinates. Invariants checked by
 * eng_mesh_validate (and so by eng_raster_draw): idx[k] < nv, positions finite. */
typedef struct eng_mesh {
    int nv, nt;
    double *pos;        /* 3 nv: world position, m */
    double *normal;     /* 3 nv: unit normal */
    uint32_t *idx;      /* 3 nt: vertex indices, counter-clockwise seen from the front */
    float albedo[3];    /* linear rgb, default 0.8 */
    int32_t id;         /* object id written to the G-buffer, >= 0; default 0 */
} eng_mesh;

/* Allocates nv vertices and nt triangles, contents zero. */
eng_result eng_mesh_create(int nv, int nt, eng_mesh **out, eng_error *err);
void eng_mesh_destroy(eng_mesh *m);
eng_result eng_mesh_validate(const eng_mesh *m, eng_error *err);
/* Area-weighted vertex normals from the triangles; (0, 0, 1) where a vertex
 * touches only degenerate triangles. */
void eng_mesh_compute_normals(eng_mesh *m);

/* A rectangle centred at `centre` spanning size_u along u and size_v along v,
 * facing n = u x v, in div_u x div_v quads. Zero means default: u = +x,
 * v = +y, div 1. u and v are normalised here and must not be parallel. */
typedef struct eng_plane_desc {
    double centre[3];
    double u[3], v[3];
    double size_u, size_v;  /* m, > 0 */
    int div_u, div_v;       /* 1..4096 */
} eng_plane_desc;

/* An axis-aligned box of full sizes size[3] at `centre`, each face in div x div
 * quads (0: 1), flat normals. inward = 0: a solid box facing out; inward = 1:
 * a room facing in, to be seen from inside. Faces meet bit-exactly along the
 * box's edges, so the box is watertight under the fill rule. */
typedef struct eng_box_desc {
    double centre[3];
    double size[3];         /* m, > 0 */
    int div;
    int inward;
} eng_box_desc;

eng_result eng_mesh_plane_create(const eng_plane_desc *d, eng_mesh **out, eng_error *err);
eng_result eng_mesh_box_create(const eng_box_desc *d, eng_mesh **out, eng_error *err);

/* Wavy surface: height h(x, y, t) = sum_k amp_k sin(kx_k x + ky_k y - omega_k t + phase_k)
 * along n = u x v over local coordinates x in [-size_u/2, size_u/2] along u,
 * y likewise along v. Normals are analytic: (-dh/dx u - dh/dy v + n), normalised. */
#define ENG_WAVY_MAX_WAVES 8
typedef struct eng_wave {
    double amp;             /* m */
    double kx, ky;          /* rad/m */
    double omega;           /* rad/s */
    double phase;           /* rad */
} eng_wave;

/* Zero means default: centre 0, u = +x, v = +y (v is made orthogonal to u),
 * 0.2 x 0.2 m, res 100 quads per side, and three waves of 2-4 mm amplitude
 * and 45-100 mm wavelength when nwaves is 0. */
typedef struct eng_wavy_desc {
    double centre[3];
    double u[3], v[3];
    double size_u, size_v;  /* m */
    int res;                /* quads per side, 1..4096: (res + 1)^2 vertices */
    int nwaves;             /* 0..ENG_WAVY_MAX_WAVES */
    eng_wave waves[ENG_WAVY_MAX_WAVES];
} eng_wavy_desc;

eng_result eng_mesh_wavy_create(const eng_wavy_desc *d, double t, eng_mesh **out, eng_error *err);
/* Moves the vertices of a mesh made by eng_mesh_wavy_create with the same
 * desc to time t (positions and normals; topology unchanged). */
eng_result eng_mesh_wavy_update(eng_mesh *m, const eng_wavy_desc *d, double t, eng_error *err);
/* h(x, y, t) at local coordinates; grad (may be NULL) gets dh/dx, dh/dy. */
double eng_wavy_height(const eng_wavy_desc *d, double x, double y, double t, double grad[2]);

/* Wavefront OBJ: v, vn, f with v, v/vt, v//vn, v/vt/vn corners (negative
 * indices relative), polygons fanned from their first corner; vt is checked
 * and ignored; o, g, s, usemtl, mtllib and other known statements ignored.
 * Normals come from vn when every face corner names one, else they are
 * computed (eng_mesh_compute_normals). Errors name "file:line". */
eng_result eng_mesh_load_obj(const char *path, eng_mesh **out, eng_error *err);
/* The same from memory (text need not be NUL-terminated); name is for messages. */
eng_result eng_mesh_parse_obj(const char *text, size_t len, const char *name,
                              eng_mesh **out, eng_error *err);

/* ---------------------------------------------------------------- cameras */

typedef enum eng_projection { ENG_PROJ_PERSPECTIVE = 0, ENG_PROJ_ORTHO } eng_projection;

/* Plain data; build with the helpers below or with designated initialisers. */
typedef struct eng_camera {
    eng_projection proj;
    double eye[3], target[3];
    double up[3];           /* need not be unit or orthogonal; zero: +y, or +z when viewing along y */
    double fovy;            /* rad, perspective: full vertical field of view, (0, pi) */
    double aspect;          /* perspective: width / height; 0: the target's w / h */
    double sx, sy;          /* m, ortho: width and height of the view volume */
    double znear, zfar;     /* m, distances along the view axis; perspective znear > 0 */
} eng_camera;

eng_camera eng_camera_look_at(const double eye[3], const double target[3], const double up[3],
                              double fovy, double znear, double zfar);
eng_camera eng_camera_ortho(const double eye[3], const double target[3], const double up[3],
                            double sx, double sy, double znear, double zfar);
/* Head-on orthographic view of a planar screen of size sx x sy centred at
 * `centre`, facing `normal` (towards the viewer), `up` along its +Y: the
 * screen fills the frame exactly, screen X = right = up x normal. The eye
 * stands at distance d = max(sx, sy) with znear = d/2, zfar = 3d/2. */
eng_camera eng_camera_screen(const double centre[3], const double normal[3], const double up[3],
                             double sx, double sy);

/* ENG_ERR_PARAM for NaN, eye == target, up parallel to the view, a bad fovy,
 * znear or zfar, or non-positive sx, sy. */
eng_result eng_camera_check(const eng_camera *c, eng_error *err);
/* Unit right, up and forward (eye to target) vectors. */
void eng_camera_basis(const eng_camera *c, double right[3], double up[3], double fwd[3]);
/* World to clip for a w x h target, column-major m[col][row] like cglm. */
void eng_camera_view_proj(const eng_camera *c, int w, int h, double vp[4][4]);
/* The same as cglm float matrices, for code that draws with cglm. */
void eng_camera_matrices(const eng_camera *c, int w, int h, mat4 view, mat4 proj);
/* World point to pixel coordinates (px[0] right, px[1] down, continuous) and
 * depth along the view axis. Returns 1 when znear <= depth <= zfar (px may
 * still lie outside the image), else 0; px is unset behind a perspective eye. */
int eng_camera_project(const eng_camera *c, int w, int h, const double p[3],
                       double px[2], double *depth);
/* The framing rule: camera c moved to look at the n points pts (world) in a
 * w x h image. Its view direction, up and lens are kept; the target goes to
 * the points' mean and the eye back along the view to the nearest distance
 * at which every point lies inside the frustum (one touches its side): a
 * point at (x, y, z) from the mean along (right, up, forward) is in view at
 * distance D when |x| <= (D + z) tan(fovy/2) aspect and |y| <= (D + z)
 * tan(fovy/2). znear becomes half the nearest point's depth, zfar at least
 * twice the farthest one's (and no nearer than c's). Orthographic: the view
 * volume's size fits the points instead, the eye distance kept unless the
 * nearest point would then lie behind the eye (it moves back to sy - 2 zmin). ENG_ERR_PARAM
 * for a bad camera, no points, or points with no extent across the view. */
eng_result eng_camera_frame_box(const eng_camera *c, const double (*pts)[3], int n, int w, int h, eng_camera *out,
                                eng_error *err);

/* ------------------------------------------------------------ tile grid */

typedef struct eng_rect { int x0, y0, x1, y1; } eng_rect;  /* half-open */

/* Tiles of size x size pixels, row-major; the last row and column may be partial. */
typedef struct eng_tile_grid { int w, h, size, nx, ny, count; } eng_tile_grid;

eng_tile_grid eng_tile_grid_make(int w, int h, int size);
eng_rect eng_tile_grid_rect(const eng_tile_grid *g, int tile);

/* --------------------------------------------------------------- G-buffer */

/* Pixel (i, j) is element k = j w + i of each array. */
typedef struct eng_gbuffer {
    int w, h;
    eng_tile_grid grid;     /* set by eng_raster_gbuffer: the tiles it used */
    double *pos;            /* 3 per pixel: world position, m; 0 where empty */
    float *normal;          /* 3 per pixel: unit, interpolated mesh normal; 0 where empty */
    float *albedo;          /* 3 per pixel; 0 where empty */
    int32_t *id;            /* mesh id; -1 where empty */
    float *depth;           /* m along the view axis; +inf where empty */
} eng_gbuffer;

eng_result eng_gbuffer_create(int w, int h, eng_gbuffer **out, eng_error *err);
void eng_gbuffer_destroy(eng_gbuffer *gb);
/* FNV-1a over w, h and every plane's bytes: the determinism and golden hash. */
uint64_t eng_gbuffer_hash(const eng_gbuffer *gb);

/* --------------------------------------------------------------- raster */

typedef enum eng_cull { ENG_CULL_NONE = 0, ENG_CULL_BACK, ENG_CULL_FRONT } eng_cull;

typedef struct eng_raster_desc {
    int w, h;               /* 1..ENG_MAX_DIM */
    int tile;               /* tile size in pixels, 8..256; 0: 64 */
    eng_cull cull;
} eng_raster_desc;

/* Counts since the last begin. */
typedef struct eng_raster_stats {
    long tris_in;           /* drawn */
    long tris_rejected;     /* wholly outside a clip plane, non-finite, or lost to rounding in clipping */
    long tris_clipped;      /* crossed a clip plane and were clipped */
    long tris_culled;       /* back (or front) faces, and zero-area after snapping */
    long tris_empty;        /* covering no pixel centre on screen */
    long tris_setup;        /* triangles set up for rasterisation (after clipping) */
    long bin_entries;       /* triangle-tile pairs */
} eng_raster_stats;

typedef struct eng_raster eng_raster;

eng_result eng_raster_create(const eng_raster_desc *d, eng_raster **out, eng_error *err);
void eng_raster_destroy(eng_raster *r);
eng_result eng_raster_begin(eng_raster *r, const eng_camera *cam, eng_error *err);
eng_result eng_raster_draw(eng_raster *r, const eng_mesh *m, eng_error *err);
/* Visibility, then attributes of the visible triangle at each pixel centre.
 * gb must be r's size. */
eng_result eng_raster_gbuffer(eng_raster *r, eng_gbuffer *gb, eng_error *err);
/* Depth along the view axis of the nearest surface, w h floats; +inf where empty. */
eng_result eng_raster_depth(eng_raster *r, float *depth, eng_error *err);
/* Fragments per pixel with no depth test (w h counts): 1 everywhere on a
 * closed surface seen from inside, for testing the fill rule. */
eng_result eng_raster_coverage(eng_raster *r, uint32_t *count, eng_error *err);
eng_tile_grid eng_raster_get_grid(const eng_raster *r);
eng_raster_stats eng_raster_get_stats(const eng_raster *r);

/* ------------------------------------------------------------ shadow maps */

/* A depth map rendered from a viewpoint with the same rasteriser, e.g. a
 * perspective camera at an occluder's centre looking along its normal. */
typedef struct eng_shadow_desc {
    eng_camera camera;      /* aspect 0: w / h */
    int w, h;               /* map size */
    int tile;               /* 0: 64 */
    eng_cull cull;          /* default none: both sides of open meshes cast shadows */
} eng_shadow_desc;

typedef enum eng_shadow_hit {
    ENG_SHADOW_OCCLUDED = 0,    /* a surface lies nearer than the point, beyond the bias */
    ENG_SHADOW_VISIBLE = 1,     /* nothing nearer in the point's map texel */
    ENG_SHADOW_OUTSIDE = 2      /* behind the viewpoint, outside the map or beyond zfar */
} eng_shadow_hit;

typedef struct eng_shadow eng_shadow;

eng_result eng_shadow_create(const eng_shadow_desc *d, eng_shadow **out, eng_error *err);
void eng_shadow_destroy(eng_shadow *s);
eng_result eng_shadow_render(eng_shadow *s, const eng_mesh *const *meshes, int n, eng_error *err);
/* Compares the point's depth with the map texel it projects into: occluded when
 * depth > map + bias (bias in m, absorbs the receiver's own surface). Thread-safe. */
eng_shadow_hit eng_shadow_query(const eng_shadow *s, const double p[3], double bias);
/* 1 unless ENG_SHADOW_OCCLUDED: outside the map nothing is known to block. */
int eng_shadow_visible(const eng_shadow *s, const double p[3], double bias);
/* The map (row 0 at the top), borrowed from s; valid until the next render. */
const float *eng_shadow_get_depth(const eng_shadow *s, int *w, int *h);
const eng_camera *eng_shadow_get_camera(const eng_shadow *s);

/* ---------------------------------------------------------------- images */

/* 8-bit, channels 1 (grey), 3 (RGB) or 4 (RGBA), interleaved; stride in bytes. */
typedef struct eng_image {
    int w, h, stride, channels;
    uint8_t *pixels;
} eng_image;

/* 32-bit float, channels 1 or 3; stride in floats. */
typedef struct eng_imagef {
    int w, h, stride, channels;
    float *pixels;
} eng_imagef;

eng_result eng_image_create(int w, int h, int channels, eng_image **out, eng_error *err);
void eng_image_destroy(eng_image *img);
eng_result eng_image_write_png(const eng_image *img, const char *path, eng_error *err);
/* Decodes PNG (or PNM) with stb_image; channels 0: as stored, else converted. */
eng_result eng_image_read_png(const char *path, int channels, eng_image **out, eng_error *err);

eng_result eng_imagef_create(int w, int h, int channels, eng_imagef **out, eng_error *err);
void eng_imagef_destroy(eng_imagef *img);
/* 'Pf' (grey) or 'PF' (RGB), scale -1 (little-endian), rows bottom to top. */
eng_result eng_imagef_write_pfm(const eng_imagef *img, const char *path, eng_error *err);
/* Reads either endianness; returns rows top to bottom like every eng image. */
eng_result eng_imagef_read_pfm(const char *path, eng_imagef **out, eng_error *err);

/* 64-bit FNV-1a over w, h, channels (each as 4 little-endian bytes) and the
 * pixel bytes row by row, padding excluded: a hash of decoded pixels. */
#define ENG_FNV1A64_INIT 0xcbf29ce484222325ull
uint64_t eng_fnv1a64(uint64_t h, const void *data, size_t n);
uint64_t eng_image_hash(const eng_image *img);
uint64_t eng_imagef_hash(const eng_imagef *img);

/* G-buffer pictures for debugging and golden frames. */
typedef enum eng_gbuffer_view {
    ENG_VIEW_NORMAL = 0,    /* n * 0.5 + 0.5 */
    ENG_VIEW_ALBEDO,        /* sRGB-encoded */
    ENG_VIEW_ID,            /* a fixed colour per id, black where empty */
    ENG_VIEW_DEPTH          /* near white to far black over the frame's range */
} eng_gbuffer_view;
/* dst: gb's size, 3 or 4 channels (alpha 255 where covered, 0 where empty). */
eng_result eng_gbuffer_to_image(const eng_gbuffer *gb, eng_gbuffer_view view,
                                eng_image *dst, eng_error *err);

#ifdef __cplusplus
}
#endif
#endif
