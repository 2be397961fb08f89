/* eng_shade.h - the shading interface between a frame and the receivers it
 * shades; private to the engine.
 *
 * A frame runs in a fixed order (eng_frame.c): the renderer's G-buffer,
 * then one shader - ALF surfaces (eng_shade_surface.c), the lens's edge
 * response (eng_shade_lens.c) or the fabric's far field
 * (eng_shade_fabric.c) - then the resolve. A shader has one signature for
 * its work per tile: `prepare` plans, serially, from the scene and the
 * G-buffer (optics through alf/, which keeps what is unchanged), then the
 * frame calls `tile` for every tile of the G-buffer from one OpenMP
 * parallel-for; a tile writes only its own pixels of f->rgb and f->irr and
 * its own stats, so the frame's bytes do not depend on the thread count.
 * Accumulation (eng_accum.c) fills the surface shader's irradiance itself
 * and shades through the same tile function.
 */
#ifndef ENG_SHADE_H
#define ENG_SHADE_H

#include "eng_internal.h"
#include "eng_scene.h"
#include "alf_effect.h"

/* Shadow map: 1024^2 from the occluder's centre, depth from 10 um to 100 m,
 * and the depth bias its test allows (world metres). */
#define ENG_SHADOW_SIZE 1024
#define ENG_SHADOW_NEAR 1e-5
#define ENG_SHADOW_FAR 100.0
#define ENG_SHADOW_BIAS 2e-5
/* Its field of view: the beam's widest angle each side plus a margin, at
 * most 170 degrees (a perspective camera's limit in practice). */
#define ENG_SHADOW_FOV_MARGIN 0.2
#define ENG_SHADOW_FOV_MAX_DEG 170.0
/* An axis without an opening has no diffraction spread: the map covers
 * atan(4), 76 degrees, that way. */
#define ENG_SHADOW_OPEN_SPREAD 4.0

/* What a tile reports; the frame sums them in tile order. */
typedef struct eng_shade_stats {
    long lit, filtered;
    int points[2];
    double fringe;
    long line_points, line_filters; /* lit pixels whose point, and whose footprint filter, the lines gave */
} eng_shade_stats;

typedef struct eng_shader {
    const char *name;
    eng_result (*prepare)(eng_renderer *r, const eng_scene *s, eng_frame *f, eng_error *err);
    void (*tile)(const eng_renderer *r, const eng_scene *s, eng_frame *f, eng_rect rect, eng_shade_stats *st);
} eng_shader;

extern const eng_shader eng_shader_surface, eng_shader_lens, eng_shader_fabric;

/* The ALF surfaces' state: the occluder's effect, its shadow map and the
 * per-pixel masks, kept across frames by the renderer. */
typedef struct eng_surface {
    alf_effect *fx;
    int planned;                /* fx holds a plan for this frame (0: no occluder) */
    eng_shadow *shadow;         /* with the key it was rendered for */
    eng_shadow_desc sd;
    int shadow_nm;
    eng_mesh_spec shadow_meshes[ENG_SCENE_MAX_MESHES];
    double shadow_time;
    unsigned char *recv, *lit;  /* per pixel: a surface the shadow map lets light reach; lit by the plan */
    size_t npix;
    const unsigned char *prefilled; /* accumulation: pixels whose f->irr it filled (2: converged), else NULL */
    struct eng_lines *cols, *rows;  /* head-on views: per-line gathers (buffers kept) */
    int lines;                  /* cols and rows hold this frame's lines */
    double lambda_min;
    int has_spot;               /* spot holds this plan's lit spot (eng_frame.spot) */
    alf_box spot;
} eng_surface;

struct eng_renderer {
    int nm;
    int inset_have;                  /* inset_key is the scene the frame's inset was last rendered from */
    eng_scene inset_key;
    eng_mesh *meshes[ENG_SCENE_MAX_MESHES];
    eng_mesh_spec specs[ENG_SCENE_MAX_MESHES];  /* what each mesh was made from */
    double times[ENG_SCENE_MAX_MESHES];
    eng_raster *ras;
    eng_raster_desc rd;
    eng_gbuffer *gb;
    eng_surface surface;
    alf_gather_set *lens, *fabric;
    alf_gather_desc lens_desc[ALF_MAX_WAVELENGTHS];
    double *fabric_fx, *fabric_fy;  /* the fabric's F per light, wavelength and column or row */
    size_t fabric_nx, fabric_ny;     /* their capacities, in doubles */
    eng_shade_stats *stats;          /* per tile, summed after the parallel pass */
    size_t nstats;
    const alf_progress *progress;    /* the hook the optics report through while a frame prepares (NULL: none) */
};

/* Surface shading, for accumulation: plan (levels, keep_inside) and shade. */
eng_result eng_surface_prepare(eng_renderer *r, const eng_scene *s, alf_method method, int levels, int keep_inside,
                               eng_error *err);
void eng_surface_release(eng_surface *sf);
/* The fabric's gather desc at one wavelength, and its receivers' distance. */
eng_result eng_fabric_desc(const eng_scene *s, int w, int h, double lam, alf_gather_desc *d, double *Z, eng_error *err);
/* The lens's colour test over its sensor columns (progress: alf_spectrum_choose_probes's). */
eng_result eng_lens_choose(const eng_scene *s, double lo, double hi, double max_de, const alf_progress *progress,
                           alf_spectrum_choice *c, eng_error *err);

/* Runs shader tile over every tile of the G-buffer, one OpenMP task each,
 * and sums the tiles' stats in tile order into f; reports progress. */
/* ENG_ERR_CANCELLED when the frame's progress callback asked to stop. */
eng_result eng_shade_tiles(const eng_shader *sh, eng_renderer *r, const eng_scene *s, eng_frame *f);
/* Spectrum to linear sRGB to the tone-mapped 8-bit image; the summary line. */
void eng_frame_resolve(const eng_scene *s, eng_frame *f);
void eng_frame_summarise(const eng_scene *s, eng_frame *f);
/* Keeps an alf error's code and message (codes coincide, see eng.h; and
 * ALF_ERR_CANCELLED is ENG_ERR_CANCELLED). */
eng_result eng_fail_alf(eng_error *err, const alf_error *ae, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
#endif
