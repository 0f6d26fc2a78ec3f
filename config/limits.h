/* Joint limits of a character: limits.cfg, keyed by bone alias.
 *
 *   <Limits>
 *     <Ball  alias="L_U_ARM" up="100" down="100" side="110" other="60"
 *            [cone="A"] [axis="x y z"] [up_dir="x y z"] [twist_min="-90"] [twist_max="90"]/>
 *     <Hinge alias="L_L_LEG" axis="1 0 0" [min="0"] [max="150"]/>
 *   </Limits>
 *
 * One element per limited bone; bones the file does not name are free.
 * Angles are in degrees in the file (radians in ab_joint_limit, see
 * core/limits.h for what they mean). Vectors are three numbers separated by
 * white space or commas, in the frame the joint's OFFSET is written in (its
 * parent's frame; for a BVH whose rest pose is the all-zero frame, the
 * file's own axes turned by the parent's rotation), any length but not zero.
 *
 *   Ball   a cone about `axis` (default: the bone's rest direction, toward
 *          the joint's first child) with one half-angle per quadrant: `up`
 *          toward up_dir, `down` away from it, `side` toward axis x up_dir,
 *          `other` away from that. `cone` gives the four at once (each of
 *          up/down/side/other overrides it). Default: 180 (that direction
 *          free). up_dir defaults to some direction perpendicular to the
 *          axis (ab_v3_any_perp) and must not be parallel to it. A joint
 *          with several children (a chest) should give axis=: the solver
 *          centres a missing axis on the child its chain runs through,
 *          which need not be the first. twist_min /
 *          twist_max limit the twist about the axis; giving either turns
 *          the twist limit on and the other defaults to -180 / 180.
 *   Hinge  a rotation about `axis` (required) only, by an angle in
 *          [min, max] (right-hand rule, 0 at rest). Defaults: -180, 180.
 *
 * Every element, attribute, type, range and default is in the table that
 * ab_limits_schema returns (`anim-bake config reference` prints it; the
 * reader validates against exactly that table).
 *
 * Errors, each at path:line:col of the offending element or attribute (the
 * reader keeps going and reports every problem through ab_diag):
 *   AB_E_SYNTAX     malformed XML; a missing alias= or Hinge axis=; text
 *                   inside an element; a vector that is not three numbers
 *   AB_E_UNKNOWN    an unknown element or attribute; an alias that
 *                   bones.cfg does not define; (ab_limits_map) an alias
 *                   whose bone the skeleton lacks
 *   AB_E_NUMBER     a number that is not one ("abc", "nan")
 *   AB_E_RANGE      a number out of range (a cone angle outside [0, 180], a
 *                   twist or hinge angle outside [-180, 180], "1e999"); min
 *                   above max, twist_min above twist_max; a zero axis or
 *                   up_dir, an up_dir parallel to the axis; (ab_limits_map)
 *                   a Ball without axis= on a joint with no bone to centre
 *                   its cone on
 *   AB_E_DUPLICATE  an alias limited twice; a repeated attribute
 *   AB_E_UNSUPPORTED a <!DOCTYPE>
 *
 * The reference engine's joints.cfg (another schema, never read by it) is
 * not this file and is never loaded. */
#ifndef AB_CONFIG_LIMITS_H
#define AB_CONFIG_LIMITS_H

#include "config/config.h"
#include "core/limits.h"

#define AB_LIMITS_FILE "limits.cfg"

typedef struct ab_limit_entry {
    const char *alias;
    ab_joint_limit limit; /* radians; axis/up zero where the file leaves them out */
    int line, col;        /* the element */
    int alias_line, alias_col;
    int up_line, up_col; /* up_dir= (the element's location when absent) */
} ab_limit_entry;

typedef struct ab_limits_cfg {
    const char *path; /* for diagnostics */
    int count;
    ab_limit_entry *entries; /* document order */
} ab_limits_cfg;

/* The table of limits.cfg. */
const ab_xs_schema *ab_limits_schema(void);

/* Reads limits.cfg from bytes (path for diagnostics). `bones` (may be NULL:
 * no alias check) holds the aliases that exist. Everything lives in arena
 * a. False when there was any error (each one through d). */
bool ab_limits_cfg_read(const char *bytes, size_t len, const char *path, const ab_bones_cfg *bones,
                        ab_arena *a, ab_limits_cfg *out, ab_diag *d);

/* Reads the limits of a character: the file `path` when it is not NULL (a
 * missing file is an error), else limits.cfg in the character's folder, or
 * for the embedded default character its embedded config/default/limits.cfg.
 * With path NULL and no such file (or no folder), the character has no
 * limits: true with *found false and an empty cfg. Aliases are checked
 * against the character's bones.cfg when it was read without an error
 * (ch->bones_complete); otherwise the file is read for its own errors only.
 * ch need not have loaded: config check reads the limits of a character
 * with errors. */
bool ab_limits_load_for_character(const ab_character *ch, const char *path, ab_arena *a,
                                  ab_limits_cfg *out, bool *found, ab_diag *d);

/* Puts the limits on skeleton s (which need not be the character's rest
 * skeleton: each alias names a bone of the rest skeleton, found in s by
 * joint name): out[0 .. s->count-1], AB_LIMIT_NONE where the file says
 * nothing. Each limit is checked (ab_limit_check) and prepared against its
 * bone in s (ab_limit_prepare, bone = rest_rot * first child's OFFSET), so
 * what the solver would refuse is reported at the element here. */
bool ab_limits_map(const ab_limits_cfg *cfg, const ab_character *ch, const ab_skel *s,
                   ab_joint_limit *out, ab_diag *d);

#endif
