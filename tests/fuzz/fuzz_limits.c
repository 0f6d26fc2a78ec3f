/* limits.cfg reader: any bytes give clean, located errors or entries whose
 * limits pass ab_limit_check, with unique aliases that bones.cfg defines.
 * Inputs of odd length are checked against a small bones.cfg (the alias
 * check), even ones without it. */
#include "config/limits.h"
#include "tests/fuzz/fuzz_xml.h"

static const char fuzz_limits_bones[] =
    "<Bones><Bone name=\"a\" alias=\"L_U_ARM\"/><Bone name=\"b\" alias=\"L_L_LEG\"/>"
    "<Bone name=\"c\" alias=\"CHEST\"/><Bone name=\"d\" alias=\"HEAD\"/></Bones>";

FUZZ_TARGET(limits)
{
    ab_arena a;
    ab_arena_init(&a);
    ab_err err;
    ab_diag d;
    fuzz_xml_ctx c;
    ab_bones_cfg bones, *bp = NULL;
    if (size % 2) {
        fuzz_xml_init(&c, (const uint8_t *)fuzz_limits_bones, sizeof fuzz_limits_bones - 1, &err,
                      &d);
        FUZZ_CHECK(ab_bones_cfg_read(fuzz_limits_bones, sizeof fuzz_limits_bones - 1, "bones.cfg",
                                     &a, &bones, &d));
        bp = &bones;
    }
    fuzz_xml_init(&c, data, size, &err, &d);
    ab_limits_cfg cfg;
    bool ok = ab_limits_cfg_read((const char *)data, size, "limits.cfg", bp, &a, &cfg, &d);
    fuzz_xml_done(&c, &d, ok);
    if (ok) {
        FUZZ_CHECK(cfg.count >= 0);
        for (int i = 0; i < cfg.count; i++) {
            const ab_limit_entry *e = &cfg.entries[i];
            FUZZ_CHECK(fuzz_str(e->alias) > 0);
            FUZZ_CHECK(e->line >= 1 && e->line <= c.max_line);
            ab_err le;
            FUZZ_ERR(le);
            FUZZ_CHECK_ERR(ab_limit_check(&e->limit, i, &le), le);
            for (int j = 0; j < i; j++)
                FUZZ_CHECK(strcmp(cfg.entries[j].alias, e->alias) != 0);
            bool known = !bp;
            for (int b = 0; bp && b < bp->nbones; b++)
                known = known || strcmp(bp->bones[b].alias, e->alias) == 0;
            FUZZ_CHECK(known);
        }
    }
    ab_arena_free(&a);
    return 0;
}
