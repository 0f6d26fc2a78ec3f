/* actions.cfg reader: any bytes give clean, located errors or actions and
 * standalone keyframes with their documented properties (unique names,
 * non-negative times, one source per action). */
#include <math.h>

#include "config/config.h"
#include "tests/fuzz/fuzz_xml.h"

static void fuzz_actions_key(const ab_cfg_keyframe *k, int max_line)
{
    FUZZ_CHECK(fuzz_str(k->path) > 0);
    fuzz_str(k->name);
    FUZZ_CHECK(k->time >= 0 && !isnan(k->time));
    FUZZ_CHECK(k->line >= 1 && k->line <= max_line);
}

FUZZ_TARGET(xml_actions)
{
    ab_arena a;
    ab_arena_init(&a);
    ab_err err;
    ab_diag d;
    fuzz_xml_ctx c;
    fuzz_xml_init(&c, data, size, &err, &d);
    ab_actions_cfg cfg;
    bool ok = ab_actions_cfg_read((const char *)data, size, "actions.cfg", &a, &cfg, &d);
    fuzz_xml_done(&c, &d, ok);
    if (ok) {
        FUZZ_CHECK(cfg.nactions >= 1);
        fuzz_str(cfg.skeleton);
        fuzz_str(cfg.default_action);
        fuzz_str(cfg.first_pose);
        for (int i = 0; i < cfg.nstandalone; i++) {
            fuzz_actions_key(&cfg.standalone[i], c.max_line);
            FUZZ_CHECK(fuzz_str(cfg.standalone[i].name) > 0);
            for (int j = 0; j < i; j++)
                FUZZ_CHECK(strcmp(cfg.standalone[j].name, cfg.standalone[i].name) != 0);
        }
        for (int i = 0; i < cfg.nactions; i++) {
            const ab_cfg_action *x = &cfg.actions[i];
            FUZZ_CHECK(fuzz_str(x->name) > 0);
            FUZZ_CHECK(x->blend_in >= 0 && !isnan(x->blend_in));
            int sources = (x->nkeys > 0) + (x->path != NULL) + (x->clip != NULL);
            FUZZ_CHECK(sources == 1);
            fuzz_str(x->path);
            fuzz_str(x->clip);
            for (int k = 0; k < x->nkeys; k++)
                fuzz_actions_key(&x->keys[k], c.max_line);
            for (int j = 0; j < i; j++)
                FUZZ_CHECK(strcmp(cfg.actions[j].name, x->name) != 0);
        }
        /* Any pose file named means a first one was recorded. */
        bool poses = cfg.nstandalone > 0;
        for (int i = 0; i < cfg.nactions; i++)
            poses = poses || cfg.actions[i].nkeys > 0 || cfg.actions[i].path;
        FUZZ_CHECK(poses == (cfg.first_pose != NULL));
    }
    ab_arena_free(&a);
    return 0;
}
