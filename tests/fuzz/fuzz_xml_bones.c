/* bones.cfg reader (XML through pugixml, the schema checks, duplicate
 * detection): any bytes give clean, located errors or a bone list whose
 * entries are complete and unique. */
#include "config/config.h"
#include "tests/fuzz/fuzz_xml.h"

FUZZ_TARGET(xml_bones)
{
    ab_arena a;
    ab_arena_init(&a);
    ab_err err;
    ab_diag d;
    fuzz_xml_ctx c;
    fuzz_xml_init(&c, data, size, &err, &d);
    ab_bones_cfg cfg;
    bool ok = ab_bones_cfg_read((const char *)data, size, "bones.cfg", &a, &cfg, &d);
    fuzz_xml_done(&c, &d, ok);
    if (ok) {
        FUZZ_CHECK(cfg.nbones >= 0);
        fuzz_str(cfg.model);
        for (int i = 0; i < cfg.nbones; i++) {
            const ab_bone_alias *b = &cfg.bones[i];
            FUZZ_CHECK(fuzz_str(b->bone) > 0 && fuzz_str(b->alias) > 0);
            FUZZ_CHECK(b->line >= 1 && b->line <= c.max_line);
            for (int j = 0; j < i; j++) {
                FUZZ_CHECK(strcmp(cfg.bones[j].bone, b->bone) != 0);
                FUZZ_CHECK(strcmp(cfg.bones[j].alias, b->alias) != 0);
            }
        }
    }
    ab_arena_free(&a);
    return 0;
}
