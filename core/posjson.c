#include "core/posjson.h"

#include <stdio.h>
#include <string.h>

static const char *base_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

void ab_posjson_begin(ab_jsonw *w, const ab_posjson_head *h)
{
    ab_jsonw_obj_begin(w);
    ab_jsonw_key(w, "tool");
    ab_jsonw_str(w, "anim-bake");
    ab_jsonw_key(w, "tool_version");
    ab_jsonw_str(w, AB_VERSION);
    ab_jsonw_key(w, "file");
    ab_jsonw_str(w, base_name(h->path));
    if (h->clip) {
        ab_jsonw_key(w, "clip");
        ab_jsonw_str(w, h->clip);
    }
    ab_jsonw_key(w, "frame_time");
    ab_jsonw_num(w, h->frame_time);
    ab_jsonw_key(w, "frames_declared");
    ab_jsonw_int(w, h->frames_declared);
    ab_jsonw_key(w, "frames_loaded");
    ab_jsonw_int(w, h->frames_loaded);
    ab_jsonw_key(w, "axes");
    ab_jsonw_str(w, h->axes);
    ab_jsonw_key(w, "joints");
    ab_jsonw_arr_begin(w);
    for (int i = 0; i < h->skel->count; i++)
        ab_jsonw_str(w, h->skel->joints[i].name);
    ab_jsonw_arr_end(w);
    ab_jsonw_key(w, "frames");
    ab_jsonw_obj_begin(w);
}

void ab_posjson_frame(ab_jsonw *w, const ab_posjson_head *h, long frame, const ab_v3 *pos)
{
    char key[24];
    snprintf(key, sizeof key, "%ld", frame);
    ab_jsonw_newline(w);
    ab_jsonw_key(w, key);
    ab_jsonw_obj_begin(w);
    for (int i = 0; i < h->skel->count; i++) {
        ab_jsonw_key(w, h->skel->joints[i].name);
        ab_jsonw_arr_begin(w);
        ab_jsonw_num(w, pos[i].x);
        ab_jsonw_num(w, pos[i].y);
        ab_jsonw_num(w, pos[i].z);
        ab_jsonw_arr_end(w);
    }
    ab_jsonw_obj_end(w);
}

void ab_posjson_end(ab_jsonw *w)
{
    ab_jsonw_obj_end(w); /* frames */
    ab_jsonw_obj_end(w);
    ab_jsonw_newline(w);
}
