/* Joint positions as JSON, in the shape anim-bake-positions(1) documents and
 * ../shared/tools/crosscheck reads: a header (tool, version, file, frame
 * time, frame counts, axes, joint names), then one object per frame mapping
 * every joint to [x, y, z]. Both `positions` (a BVH's FK) and `convert
 * --positions` (a model's own FK) write through these calls, so the two
 * files have one shape.
 *
 * Call ab_posjson_begin, ab_posjson_frame for each frame, ab_posjson_end,
 * then ab_jsonw_end as for any ab_jsonw output. */
#ifndef AB_POSJSON_H
#define AB_POSJSON_H

#include "core/jsonw.h"
#include "core/skel.h"
#include "core/vecmath.h"

typedef struct ab_posjson_head {
    const char *path;     /* the input; "file" is its base name */
    const char *clip;     /* a model clip's name ("clip"), or NULL for no such key */
    const char *axes;     /* the space of the positions: "bvh", "model" or "file" */
    double frame_time;    /* seconds */
    long frames_declared; /* the count the file declares */
    long frames_loaded;   /* the frames there are to select from */
    const ab_skel *skel;  /* the joints, End Sites included, in file order */
} ab_posjson_head;

void ab_posjson_begin(ab_jsonw *w, const ab_posjson_head *h);
/* Frame `frame`: pos holds h->skel->count positions, in skeleton order. */
void ab_posjson_frame(ab_jsonw *w, const ab_posjson_head *h, long frame, const ab_v3 *pos);
void ab_posjson_end(ab_jsonw *w);

#endif
