/* anim-bake diff A.png B.png / A.exr B.exr: image comparison with
 * thresholds, for holding renders against goldens. */
#include "cmd/diff_image.h"

#include <getopt.h>
#include <math.h>
#include <string.h>
#include <strings.h>

#include "cmd/cli.h"
#include "core/arena.h"
#include "core/jsonw.h"
#include "render/image.h"
#include "render/imgdiff.h"

#define TROUBLE 2

static void usage(FILE *f)
{
    fprintf(f,
            "usage: anim-bake diff A.png B.png [--max N] [--psnr DB] [--percent P]\n"
            "                      [--heatmap OUT.png] [--json] [-q]\n"
            "       anim-bake diff A.exr B.exr [--abs X] [--psnr DB] [--percent P] ...\n"
            "\n"
            "Compares two PNG (8- or 16-bit) or two EXR images pixel by pixel (EXR channels\n"
            "by name). Exit 0 when every threshold given holds (with none, the images\n"
            "must be identical), 1 when they differ (also different sizes or channel\n"
            "names), 2 on trouble (unreadable file, usage error).\n"
            "\n"
            "  --max N, --abs X   largest allowed difference of any channel (0..255 for\n"
            "                     PNG, image units for EXR)\n"
            "  --psnr DB          smallest allowed PSNR in dB (peak 255 for PNG, 1 for EXR)\n"
            "  --percent P        largest allowed percentage of pixels that differ at all\n"
            "  --heatmap OUT.png  write a picture of where the images differ\n"
            "  --json             print the result as JSON\n"
            "  -q, --quiet        no warnings\n"
            "  -h, --help         this help\n");
}

typedef struct {
    bool has_max, has_psnr, has_percent;
    double max, psnr, percent;
    const char *max_option; /* "max" or "abs", as it was given */
} limits;

/* An 8-bit channel differs by at most 255, so a larger --max on PNG images
 * is a mistake (a threshold meant for another scale), not a loose limit.
 * The kind of the images is known only once they are read. */
#define PNG_MAX_DIFFERENCE 255

typedef struct {
    bool png;
    ab_image8 a8, b8;
    ab_image af, bf;
} pair;

static void pair_free(pair *p)
{
    ab_image8_free(&p->a8);
    ab_image8_free(&p->b8);
    ab_image_free(&p->af);
    ab_image_free(&p->bf);
}

/* Whether path's name ends in ext (".png"), in any case. */
static bool ext_is(const char *path, const char *ext)
{
    size_t n = strlen(path), k = strlen(ext);
    return n >= k && strcasecmp(path + n - k, ext) == 0;
}

/* Reads both files; the kind comes from the first file's signature. */
static bool load(const char *pa, const char *pb, pair *p, ab_err *err)
{
    memset(p, 0, sizeof *p);
    char *ba = NULL, *bb = NULL;
    size_t la = 0, lb = 0;
    bool ok = ab_file_read(pa, AB_IO_MAX_FILE, &ba, &la, err) &&
              ab_file_read(pb, AB_IO_MAX_FILE, &bb, &lb, err);
    if (ok) {
        bool pa_png = ab_image_is_png(ba, la), pb_png = ab_image_is_png(bb, lb);
        bool pa_exr = ab_image_is_exr(ba, la), pb_exr = ab_image_is_exr(bb, lb);
        if (!pa_png && !pa_exr)
            ok = ab_err_set(err, AB_E_SYNTAX, pa, 0, 0, "neither a PNG nor an EXR file");
        else if (!pb_png && !pb_exr)
            ok = ab_err_set(err, AB_E_SYNTAX, pb, 0, 0, "neither a PNG nor an EXR file");
        else if (pa_png != pb_png) {
            /* name the file whose content its name belies, if one does */
            bool a_belied = ext_is(pa, pa_png ? ".exr" : ".png");
            ok = ab_err_set(err, AB_E_MISMATCH, a_belied ? pa : pb, 0, 0,
                            "cannot compare %s (%s) with %s (%s)", pa, pa_png ? "a PNG" : "an EXR",
                            pb, pb_png ? "a PNG" : "an EXR");
        }
        else if ((p->png = pa_png))
            ok = ab_png_read(ba, la, pa, &p->a8, err) && ab_png_read(bb, lb, pb, &p->b8, err);
        else
            ok = ab_exr_read(ba, la, pa, &p->af, err) && ab_exr_read(bb, lb, pb, &p->bf, err);
    }
    ab_mem_free(ba);
    ab_mem_free(bb);
    if (!ok)
        pair_free(p);
    return ok;
}

static const char *channel_name(const pair *p, const ab_imgdiff *d)
{
    if (!p->png)
        return d->max_channel < p->af.nchannels ? p->af.ch[d->max_channel].name : "?";
    static const char *const grey[] = {"Y", "A"}, *const rgb[] = {"R", "G", "B", "A"};
    return d->channels <= 2 ? grey[d->max_channel & 1] : rgb[d->max_channel & 3];
}

static bool write_heatmap(const char *path, const ab_image8 *hm, ab_err *err)
{
    ab_out o;
    if (!ab_out_open(&o, path, err))
        return false;
    if (!ab_png_write(&o, hm, err)) {
        ab_out_abort(&o);
        return false;
    }
    return ab_out_commit(&o, err);
}

static void json_limit(ab_jsonw *w, const char *key, bool has, double v)
{
    ab_jsonw_key(w, key);
    if (has)
        ab_jsonw_num(w, v);
    else
        ab_jsonw_null(w);
}

static bool print_json(const char *pa, const char *pb, const pair *p, const ab_imgdiff *d,
                       const char *mismatch, const limits *lim, bool pass, ab_err *err)
{
    ab_out o;
    ab_jsonw w;
    if (!ab_out_open(&o, "-", err) || !ab_jsonw_init(&w, &o, err))
        return false;
    ab_jsonw_obj_begin(&w);
    ab_jsonw_key(&w, "a");
    ab_jsonw_str(&w, pa);
    ab_jsonw_key(&w, "b");
    ab_jsonw_str(&w, pb);
    ab_jsonw_key(&w, "format");
    ab_jsonw_str(&w, p->png ? "png" : "exr");
    ab_jsonw_key(&w, "pass");
    ab_jsonw_bool(&w, pass);
    if (mismatch) {
        ab_jsonw_key(&w, "mismatch");
        ab_jsonw_str(&w, mismatch);
    } else {
        ab_jsonw_key(&w, "width");
        ab_jsonw_int(&w, d->width);
        ab_jsonw_key(&w, "height");
        ab_jsonw_int(&w, d->height);
        ab_jsonw_key(&w, "channels");
        ab_jsonw_int(&w, d->channels);
        ab_jsonw_key(&w, "max_abs");
        ab_jsonw_num(&w, d->max_abs);
        ab_jsonw_key(&w, "max_at");
        ab_jsonw_obj_begin(&w);
        ab_jsonw_key(&w, "x");
        ab_jsonw_int(&w, d->max_x);
        ab_jsonw_key(&w, "y");
        ab_jsonw_int(&w, d->max_y);
        ab_jsonw_key(&w, "channel");
        ab_jsonw_str(&w, channel_name(p, d));
        ab_jsonw_obj_end(&w);
        ab_jsonw_key(&w, "mse");
        ab_jsonw_num(&w, d->mse);
        /* Identical images have an infinite PSNR: null in JSON. */
        ab_jsonw_key(&w, "psnr");
        if (isfinite(d->psnr))
            ab_jsonw_num(&w, d->psnr);
        else
            ab_jsonw_null(&w);
        ab_jsonw_key(&w, "differing_pixels");
        ab_jsonw_int(&w, d->differing);
        ab_jsonw_key(&w, "percent");
        ab_jsonw_num(&w, d->percent);
    }
    ab_jsonw_key(&w, "limits");
    ab_jsonw_obj_begin(&w);
    json_limit(&w, "max", lim->has_max, lim->max);
    json_limit(&w, "psnr", lim->has_psnr, lim->psnr);
    json_limit(&w, "percent", lim->has_percent, lim->percent);
    ab_jsonw_obj_end(&w);
    ab_jsonw_obj_end(&w);
    ab_jsonw_newline(&w);
    if (!ab_jsonw_end(&w, err)) {
        ab_out_abort(&o);
        return false;
    }
    return ab_out_commit(&o, err);
}

static void print_text(const char *pa, const char *pb, const pair *p, const ab_imgdiff *d,
                       const limits *lim, bool pass)
{
    const char *ok = "ok", *bad = "FAILS";
    if (d->differing == 0) {
        printf("%s %s: identical (%dx%d, %d channels)\n", pa, pb, d->width, d->height,
               d->channels);
        return;
    }
    printf("%s %s: %s\n", pa, pb, pass ? "within tolerance" : "differ");
    printf("  max difference  %.9g at pixel (%d, %d) channel %s", d->max_abs, d->max_x, d->max_y,
           channel_name(p, d));
    if (lim->has_max)
        printf("  [limit %g: %s]", lim->max, d->max_abs <= lim->max ? ok : bad);
    printf("\n  PSNR            ");
    if (isfinite(d->psnr))
        printf("%.4f dB", d->psnr);
    else
        printf("%s", d->psnr > 0 ? "inf" : "-inf");
    if (lim->has_psnr)
        printf("  [limit %g: %s]", lim->psnr, d->psnr >= lim->psnr ? ok : bad);
    printf("\n  differing       %ld of %ld pixels (%.4f%%)", d->differing,
           (long)d->width * d->height, d->percent);
    if (lim->has_percent)
        printf("  [limit %g%%: %s]", lim->percent, d->percent <= lim->percent ? ok : bad);
    printf("\n");
}

int ab_cmd_diff_images(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"max", required_argument, NULL, 'm'},     {"abs", required_argument, NULL, 'a'},
        {"psnr", required_argument, NULL, 'p'},    {"percent", required_argument, NULL, 'c'},
        {"heatmap", required_argument, NULL, 'H'}, {"json", no_argument, NULL, 'j'},
        {"quiet", no_argument, NULL, 'q'},         {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0}};
    limits lim;
    memset(&lim, 0, sizeof lim);
    const char *heatmap = NULL;
    bool json = false;
    int c;
    optind = 1;
    opterr = 0;
    while ((c = getopt_long(argc, argv, ":qh", longopts, NULL)) != -1) {
        switch (c) {
        case 'm':
        case 'a':
            lim.max_option = c == 'm' ? "max" : "abs";
            if (!ab_cli_double(optarg, 0, INFINITY, &lim.max))
                return ab_cli_usage_error("diff", "--%s must be a number >= 0", lim.max_option);
            lim.has_max = true;
            break;
        case 'p':
            if (!ab_cli_double(optarg, -1e6, 1e6, &lim.psnr))
                return ab_cli_usage_error("diff", "--psnr must be a number of dB in -1e6..1e6");
            lim.has_psnr = true;
            break;
        case 'c':
            if (!ab_cli_double(optarg, 0, 100, &lim.percent))
                return ab_cli_usage_error("diff", "--percent must be a number in 0..100");
            lim.has_percent = true;
            break;
        case 'H':
            heatmap = optarg;
            break;
        case 'j':
            json = true;
            break;
        case 'q':
            ab_cli_quiet = true;
            break;
        case 'h':
            usage(stdout);
            return AB_EXIT_OK;
        case ':':
            return ab_cli_usage_error("diff", "option '%s' needs a value", argv[optind - 1]);
        default:
            return ab_cli_usage_error("diff", "unknown option '%s'", argv[optind - 1]);
        }
    }
    if (argc - optind != 2)
        return ab_cli_usage_error("diff", "two images are needed");
    const char *pa = argv[optind], *pb = argv[optind + 1];
    if (strcmp(pa, "-") == 0 && strcmp(pb, "-") == 0)
        return ab_cli_usage_error("diff", "only one of the images can be standard input");
    if (!lim.has_max && !lim.has_psnr && !lim.has_percent) {
        /* No threshold: the images must be identical. */
        lim.has_max = true;
        lim.max = 0;
    }
    ab_err err;
    ab_cli_err_init(&err);
    pair p;
    if (!load(pa, pb, &p, &err)) {
        ab_cli_fail(&err);
        return TROUBLE;
    }
    if (p.png && lim.max_option && lim.max > PNG_MAX_DIFFERENCE) {
        pair_free(&p);
        return ab_cli_usage_error("diff", "--%s must be a number in 0..%d for PNG images",
                                  lim.max_option, PNG_MAX_DIFFERENCE);
    }
    ab_imgdiff d;
    ab_image8 hm;
    memset(&hm, 0, sizeof hm);
    bool ok = p.png ? ab_imgdiff8(&p.a8, &p.b8, &d, heatmap ? &hm : NULL, &err)
                    : ab_imgdiff_float(&p.af, &p.bf, &d, heatmap ? &hm : NULL, &err);
    int rc;
    if (!ok && err.code != AB_E_MISMATCH) {
        ab_cli_fail(&err);
        rc = TROUBLE;
    } else if (!ok) {
        /* Different sizes or channels: the images differ. */
        if (json && !print_json(pa, pb, &p, &d, err.msg, &lim, false, &err)) {
            ab_cli_fail(&err);
            rc = TROUBLE;
        } else {
            if (!json)
                printf("%s %s: differ: %s\n", pa, pb, err.msg);
            rc = AB_EXIT_FAIL;
        }
    } else {
        bool pass = (!lim.has_max || d.max_abs <= lim.max) &&
                    (!lim.has_psnr || d.psnr >= lim.psnr) &&
                    (!lim.has_percent || d.percent <= lim.percent);
        rc = pass ? AB_EXIT_OK : AB_EXIT_FAIL;
        ab_err werr;
        ab_cli_err_init(&werr);
        if (heatmap && !write_heatmap(heatmap, &hm, &werr)) {
            ab_cli_fail(&werr);
            rc = TROUBLE;
        } else if (json) {
            if (!print_json(pa, pb, &p, &d, NULL, &lim, pass, &werr)) {
                ab_cli_fail(&werr);
                rc = TROUBLE;
            }
        } else {
            print_text(pa, pb, &p, &d, &lim, pass);
        }
    }
    if (fflush(stdout) != 0 && rc != TROUBLE) {
        fprintf(stderr, "anim-bake diff: write error on standard output\n");
        rc = TROUBLE;
    }
    ab_image8_free(&hm);
    pair_free(&p);
    return rc;
}
