/* The follow and orbit cameras' paths: one shot (eye, target, near plane)
 * for every frame of the clip, planned over the whole clip before any frame
 * is drawn, so a frame's picture is the same whichever frames are rendered.
 *
 * The follow camera (ab_follow_plan):
 *   1. target: the middle of the character's bounds (its mesh as the
 *      renderer skins it, ab_mesh_skinned_bounds), eased over time by a
 *      Gaussian reaching AB_FOLLOW_EASE seconds either side (sigma a third
 *      of that; the clip's ends mirrored, so steady motion has no lag);
 *   2. direction: the preferred one (`dir`, ab_camera_follow_dir) unless
 *      the static geometry is in the way; then another of the candidates
 *      round the figure (AB_FOLLOW_AZIMUTHS): over the clip, the sequence
 *      of candidates that costs least (AB_FOLLOW_BLOCKED, AB_FOLLOW_CRAMPED,
 *      AB_FOLLOW_TURN), found exactly by dynamic programming, eased by the
 *      same Gaussian;
 *   3. fit: the distance at which the character's bounds fill at most
 *      AB_CAMERA_FOLLOW_FILL of the view's half-width and half-height
 *      (both fields of view: any aspect ratio), then the largest fit within
 *      2 AB_FOLLOW_EASE either side, eased (the Gaussian of the smallest of
 *      those within AB_FOLLOW_EASE, each at least the frame's own fit): the
 *      camera holds the distance a gait needs instead of breathing with it;
 *   then steps 4 and 5.
 * The orbit camera (ab_follow_keep_clear): ab_camera_orbit's eye and target
 * at each frame, then steps 4 and 5. Both start from the subject, the
 * middle of the character's bounds eased as in step 1 (the follow camera's
 * target), and bring the shot in toward it, the eye along its line from
 * the subject, keeping the angle the eye is seen at from the character:
 *   4. collision: a sphere of AB_FOLLOW_RADIUS figure heights swept from
 *      the subject toward the eye against the static geometry; the part of
 *      the way it goes before it first touches;
 *   5. distance: the Gaussian of the smallest part of step 4 within
 *      AB_FOLLOW_EASE either side, k; the eye at subject + k (eye -
 *      subject), but at least the room: where the ray from the subject
 *      leaves the character's bounds at that frame, grown by the sphere's
 *      radius on every side. With k the part of the way the eye then
 *      comes, the target comes to subject + k^2 (target - subject): an
 *      orbit come in close looks at the character, not at the middle of
 *      the whole motion (the follow camera's target is the subject and
 *      stays).
 * Each easing takes only values that bound it from the side that matters:
 * the eye is never beyond a frame's collision distance, unless that is less
 * than the room (below), so the camera stays out of walls; and when nothing
 * is in the way within 2 AB_FOLLOW_EASE the shot is the one wanted (for the
 * follow camera at least the frame's fit: nothing is cut off), while the
 * distance still changes smoothly: the camera comes in before a wall passes
 * behind it and eases out after. The near plane (shot znear) lies inside
 * the collision sphere, so it cannot cut a wall either.
 *
 * A wall nearer the subject than the room (nearer the character's middle
 * than the side of its bounds, say with a hand on it) leaves no place for
 * the eye on that side outside the bounds and in front of the wall at
 * once. The follow camera looks from another side: a direction that will
 * be that cramped within AB_FOLLOW_EASE costs more than any other
 * (AB_FOLLOW_CRAMPED). Where every side is that cramped, while the camera
 * turns past one, and for the orbit, which keeps its angle, the eye comes
 * in front of the wall all the same where that keeps its sphere out of the
 * character's own surface (surface_exit: the mesh as drawn). Where the
 * surface is in the way too (the character against the wall), or is not
 * known, the eye keeps that room, in or behind the wall, and the near plane
 * moves out to the last point the sphere reached: the wall is cut away
 * rather than the eye sitting in the figure. Everything is deterministic
 * double arithmetic. */
#ifndef AB_RENDER_FOLLOW_H
#define AB_RENDER_FOLLOW_H

#include "render/camera.h"
#include "render/figure.h"
#include "render/sweep.h"

/* Seconds: how far in time the camera looks to ease its moves. */
#define AB_FOLLOW_EASE 0.5
/* The camera's collision sphere, in figure heights. */
#define AB_FOLLOW_RADIUS 0.05
/* The candidate directions: this many azimuths round the figure (the first
 * the preferred one), each at the preferred elevation, 12 degrees lower and
 * 18 higher. */
#define AB_FOLLOW_AZIMUTHS 12
/* What a direction costs a second: AB_FOLLOW_BLOCKED times the square of
 * the part of its fit distance the scene takes away, plus the square of its
 * angle (radians) from the preferred direction, plus AB_FOLLOW_CRAMPED when
 * the scene leaves it less than its room (both at the worst frame within
 * AB_FOLLOW_EASE); and what turning from one to another costs, per radian.
 * AB_FOLLOW_CRAMPED is more than any other direction can cost a second
 * (AB_FOLLOW_BLOCKED + pi^2): any side with room comes before one without. */
#define AB_FOLLOW_BLOCKED 10.0
#define AB_FOLLOW_CRAMPED 100.0
#define AB_FOLLOW_TURN 1.0

typedef struct ab_follow_input {
    long frames;                  /* >= 1 */
    double frame_time;            /* seconds a frame, > 0 */
    const ab_box *bounds;         /* the character at each frame, world */
    ab_v3 dir;                    /* unit, from the target toward the eye */
    double fov_deg;               /* vertical */
    int width, height;            /* the picture, pixels */
    double scale;                 /* the figure's standing height, > 0 */
    const ab_sweep_tree *statics; /* what the camera must stay out of; may be NULL */
    /* The character's own surface, when known (NULL: its bounds stand for
     * it): *exit = how far the ray from `from` along the unit `dir` goes
     * until it leaves the figure at `frame`, grown by `radius`, for good
     * (0..len; 0 when it misses it). False only when memory runs out. */
    bool (*surface_exit)(void *ctx, long frame, ab_v3 from, ab_v3 dir, double len, double radius,
                         double *exit, ab_err *err);
    void *surface_ctx;
} ab_follow_input;

/* The follow camera: fills shots[0 .. frames-1]. False (NOMEM) only when
 * memory runs out. */
bool ab_follow_plan(const ab_follow_input *in, ab_camera_shot *shots, ab_err *err);

/* Steps 4 and 5 for any path: shots[i] holds frame i's target and the eye
 * wanted there (the orbit's); each shot comes in toward the character's
 * middle as the scene requires, the eye along its line from that middle,
 * and gets its near plane (in->dir is the line of a shot whose eye is that
 * middle). False (NOMEM) only when memory runs out. */
bool ab_follow_keep_clear(const ab_follow_input *in, ab_camera_shot *shots, ab_err *err);

/* The path of camera `spec` for a figure: poses it at every frame of its
 * clip for its bounds, and plans the follow camera, or keeps the orbit
 * clear, against the static mesh `statics` (world space, may be NULL).
 * *out (clip frames shots) is from ab_mem_alloc; NULL for a fixed camera,
 * which stays where it is given. */
bool ab_camera_plan(ab_figure *fig, const ab_mesh *statics, const ab_camera_spec *spec, int width,
                    int height, ab_camera_shot **out, ab_err *err);

#endif
