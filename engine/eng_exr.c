/* eng_exr.c - OpenEXR output of a frame's linear data, through tinyexr
 * (Debian's libtinyexr-dev): what renderers and compositors exchange. */
#include "eng_internal.h"
#include "eng_scene.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <tinyexr.h>

/* One wavelength: channel Y, the raw irradiance (as the PFM's 'Pf'); else
 * B, G, R (EXR's alphabetical order), the linear sRGB (as 'PF'). 32-bit
 * float, ZIP-compressed (lossless), top row first. */
eng_result eng_frame_write_exr(const eng_frame *f, const char *path, eng_error *err)
{
    int nch = f->nl == 1 ? 1 : 3;
    size_t np = (size_t)f->w * f->h;
    float *planes = malloc(sizeof *planes * np * (size_t)nch);
    if (!planes) return eng_fail(err, ENG_ERR_ALLOC, "'%s': out of memory for the EXR planes", path);
    unsigned char *ptr[3];
    for (int c = 0; c < nch; c++) {
        float *pl = planes + (size_t)c * np;
        ptr[c] = (unsigned char *)pl;
        for (size_t k = 0; k < np; k++) pl[k] = nch == 1 ? f->irr[k] : f->rgb[3 * k + (2 - c)];
    }
    EXRChannelInfo ch[3];
    int types[3], req[3];
    memset(ch, 0, sizeof ch);
    static const char *const names[2][3] = {{"Y", "", ""}, {"B", "G", "R"}};
    for (int c = 0; c < nch; c++) {
        snprintf(ch[c].name, sizeof ch[c].name, "%s", names[nch == 3][c]);
        types[c] = req[c] = TINYEXR_PIXELTYPE_FLOAT;
    }
    EXRHeader hd;
    EXRImage im;
    InitEXRHeader(&hd);
    InitEXRImage(&im);
    hd.num_channels = nch;
    hd.channels = ch;
    hd.pixel_types = types;
    hd.requested_pixel_types = req;
    hd.compression_type = TINYEXR_COMPRESSIONTYPE_ZIP;
    im.num_channels = nch;
    im.images = ptr;
    im.width = f->w;
    im.height = f->h;
    unsigned char *mem = NULL;
    const char *why = NULL;
    size_t n = SaveEXRImageToMemory(&im, &hd, &mem, &why);
    free(planes);
    if (n == 0) {
        eng_result r = eng_fail(err, ENG_ERR_IO, "'%s': cannot encode EXR: %s", path, why ? why : "unknown error");
        if (why) FreeEXRErrorMessage(why);
        return r;
    }
    eng_tmpfile t;
    eng_result r = eng_tmpfile_open(&t, path, err);
    if (!r) {
        int ok = fwrite(mem, 1, n, (FILE *)t.fp) == n;
        r = eng_tmpfile_close(&t, path, ok, err);
        if (r && ok == 0 && err && !err->msg[0]) eng_fail(err, ENG_ERR_IO, "cannot write '%s'", path);
    }
    free(mem);
    return r;
}
