#!/usr/bin/env python3
"""Checks a bake report (JSON Lines from `anim-bake bake --report`) against the
assertions of the bake: lengths relative to the character's standing height H.

    bake_check.py REPORT.jsonl CHECK...

Checks (each prints one TAP line; the exit status is 1 if any fails):
    head        the head never enters an obstacle it ducks under (head_gap >= 0)
    ducked      the character ducked at least once (duck > 0.05 H)
    touch       a touching hand ends within 0.005 H of its wall; left hand only
    touch-any   some hand touched a wall for at least 0.5 s
    touch-clear while a hand lies on its wall (weight 1), nothing of the body
                penetrates static geometry by more than 0.01 H (the arm stays
                on the near side)
    penetrate   no body part penetrates static geometry by more than 0.01 H
    feet        planted feet stay within 0.005 H of the ground (the lower of heel
                and ball: flat or pivoting, the sole keeps an edge on it)
    skirt[:XMIN,XMAX,YMIN,YMAX]  skirt joints within the limits (+0.02 rad, Z locked) and out of the legs
    skirt-gap:MAX[:XMIN,XMAX,YMIN,YMAX]  the skirt overlaps the legs only at its limits: no
                frame has skirt_leg_gap below -MAX H while every skirt angle is more than
                0.002 rad inside the limits (default: the reference's)
    runblend    the walk/run factor grows with speed
    limits:BVH[:XMIN,XMAX,YMIN,YMAX]  the skirt honours its limits (default: the
                reference's) and still swings: every reported joint angle is inside
                them (Z locked), each skirt bone's turn in the baked BVH away from its
                first frame is the one its reported angles make (within 0.002 rad)
                and no larger than the limits allow, and some bone that is not at a
                limit in most frames swings by 0.1 rad or more
    smooth      no procedural weight jumps by more than 0.25 from one frame to the next
    landed      a landing happened (prints its factor and crouch)
    hips:MAX    the hips never drop or rise by more than MAX H from one frame to the next
    duck-rise   each duck comes in without letting go on the way: from where it
                starts to its deepest, the duck never falls by more than 0.01 H
    hold:DRIFT:STEP[:TURN]  no planted foot skates: over each stretch of frames a foot
                stays planted, the edge of its sole that holds (the one of heel and ball
                that moves less from frame to frame) travels at most DRIFT H along the
                ground in all, and at most STEP H in any one frame; with TURN, the foot's
                heading (from its heel to its ball, along the ground) turns at most TURN
                degrees from where it was at the stretch's first frame (a foot swivelling
                on its heel moves its toe, not its heel) (names the worst stretches)
    skid:GAP:MAX[:RUN]  a foot comes down onto its ground point and lifts off it
                without sliding: next to each stretch of frames a foot stays planted, over
                the frames before it and after it in which the foot is not planted but its
                sole (the lower of heel and ball) is within GAP H of the ground, the edge
                that moves less travels at most MAX H along the ground (names the worst);
                with RUN, only plants made at a run factor of RUN or more
    run-planted:MIN  a steady full run (run factor 0.99 or more, grounded) has a foot
                planted on at least MIN of its frames (its contact is 0.6 of each
                step, a flight between)
    skate:MAX   planted feet hold where they came down: the mean speed along the
                ground of the edge of the sole that holds (the slower of its heel
                and its ball: a foot turning on one of them moves the other), over
                frames where a foot stays planted, is at most MAX H per second
    stride:TOL  the cycle matches the speed: over frames where it leads fully
                (cycle weight 0.99 or more), on the ground at 0.5 H/s or more, the
                body's travel in a step (speed / step_rate) is the cycle's stride
                within TOL of it in the mean (the legs' rate limits allow a little)
    pops:FILE:MAX  no joint jumps: in FILE (`anim-bake positions --frames all` of the
                baked BVH, in the report's units), no joint's acceleration (second
                difference of its position over the frame time squared) exceeds
                MAX H per second squared
    motion:POS:OTHER:OTHER_POS  the same motion as another bake of the same scene (at
                another output rate): at every instant both sample, every joint within
                0.005 H (POS and OTHER_POS: `anim-bake positions --frames all` of this
                bake's BVH and of the other's) and the weights of the report (run_factor,
                cycle_weight, crouch, duck, hips_drop, both hands') within 0.01 of the
                other report OTHER's; the bakes end within a frame of each other and share
                at least two instants per second
    jerk:FILE:MAX:JOINT,...  no joint jumps from one frame to the next: in FILE
                (`anim-bake positions --frames all`), each named joint's move over a
                frame differs from its move over the frame before by at most MAX H (a
                foot standing still that leaps, or one that turns back at once); names
                the worst
    turns:BVH:MAX[:JOINT,...]  no joint turns by more than MAX degrees from one frame
                of the baked BVH to the next (its local rotation; every joint with
                rotation channels, or those named); names the worst
    joints:BVH:CHARDIR[:ALIAS,...]  every bone that CHARDIR's limits.cfg limits, but
                the aliases listed, within its limit in every frame of the baked BVH
                (a Ball's swing within the quarter ellipse of its tilt and its twist in
                range, a Hinge's turn about its axis only and in range; 0.01 degrees of
                slack); names the worst and counts each bone's frames past its limit
"""
import math
import json
import sys


def load(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def tap(n, ok, name, detail):
    print("%s %d - %s%s" % ("ok" if ok else "not ok", n, name, (" # " + detail) if detail else ""))
    return ok


def z_up(rows):
    """Whether the scene's up axis is Z: the axis along which every planted
    foot's target stands its reported height above its ground (one frame
    alone can be fooled: a target at z = 0 over ground at 0 in a Y-up scene
    looks Z up, and its skate was measured across and up, not along the walk)."""
    off = {1: 0.0, 2: 0.0}
    for r in rows:
        for s in ("left", "right"):
            f = r["feet"][s]
            if f["planted"] and f["ground"] is not None and f["height"] is not None:
                for axis in off:
                    off[axis] += abs(f["target"][axis] - f["ground"] - f["height"])
    return off[2] < off[1]


def positions(path):
    """Frames of a positions file, in order, and its frame time."""
    with open(path) as f:
        pos = json.load(f)
    return [pos["frames"][k] for k in sorted(pos["frames"], key=int)], pos["frame_time"]


WEIGHTS = ("run_factor", "cycle_weight", "crouch", "duck", "hips_drop")


def weights(r):
    return [(w, r[w]) for w in WEIGHTS] + [(s + " hand", r["hands"][s]["weight"]) for s in ("left", "right")]


def same_motion(rows, pos_path, other_path, other_pos_path, H):
    """The motion check: worst joint and weight differences at shared instants."""
    other = load(other_path)
    pa, dt_a = positions(pos_path)
    pb, dt_b = positions(other_pos_path)
    shared, joint, weight = 0, (0.0, "-"), (0.0, "-")
    for i, r in enumerate(rows):
        j = round(r["time"] / dt_b)
        if j >= len(other) or abs(j * dt_b - r["time"]) > 1e-6:
            continue
        shared += 1
        for name, p in pa[i].items():
            d = math.dist(p, pb[j][name])
            if d > joint[0]:
                joint = (d, (r["time"], name))
        for (name, x), (_, y) in zip(weights(r), weights(other[j])):
            if abs(x - y) > weight[0]:
                weight = (abs(x - y), (r["time"], name))
    ends = (rows[-1]["time"], other[-1]["time"])
    ok = (joint[0] <= 0.005 * H and weight[0] <= 0.01 and abs(ends[0] - ends[1]) <= max(dt_a, dt_b) + 1e-9
          and shared >= 2 * min(ends))
    detail = "%d shared instants, ends %.4f s and %.4f s; worst joint %.5f (%.5f H) at %s, worst weight %.5f at %s" % (
        shared, ends[0], ends[1], joint[0], joint[0] / H, joint[1], weight[0], weight[1])
    return ok, detail


def quat_mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def quat_axis(axis, angle):
    v = [0.0, 0.0, 0.0]
    v[axis] = math.sin(angle / 2)
    return (math.cos(angle / 2), v[0], v[1], v[2])


def turn_angle(q):
    """The angle of the rotation a unit quaternion makes, in [0, pi]."""
    return 2 * math.acos(min(1.0, abs(q[0])))


def bvh_rotations(path, names):
    """Each named joint's local rotation (a quaternion) in every frame of a BVH file."""
    with open(path) as f:
        tok = f.read().split()
    chans, joint, i, total = {}, None, 0, 0
    while tok[i] != "MOTION":
        if tok[i] in ("ROOT", "JOINT"):
            joint = tok[i + 1]
        elif tok[i] == "CHANNELS":
            n = int(tok[i + 1])
            chans[joint] = [(total + k, tok[i + 2 + k]) for k in range(n)]
            total += n
        i += 1
    frames = int(tok[i + 2])
    values = [float(x) for x in tok[i + 6:]]
    out = {}
    for name in names:
        rots = [(k, "XYZ".index(c[0])) for k, c in chans[name] if c.endswith("rotation")]
        out[name] = []
        for f in range(frames):
            q = (1.0, 0.0, 0.0, 0.0)
            for k, axis in rots:  # BVH: the channels' turns in the order listed
                q = quat_mul(q, quat_axis(axis, math.radians(values[f * total + k])))
            out[name].append(q)
    return out


def skirt_limits(rows, spec):
    """The limits check: the report inside the limits, the BVH turning as the report says."""
    bvh, _, lim = spec.partition(":")
    lim = [float(x) for x in lim.split(",")] if lim else [-0.5, 0.35, -0.1, 0.1]
    lo, hi = (lim[0], lim[2], 0.0), (lim[1], lim[3], 0.0)
    # The largest turn inside the limits: Bullet's XYZ angles with Z at 0
    # turn by 2 acos(cos(x/2) cos(y/2)), largest at the farthest corner.
    widest = 2 * math.acos(math.cos(max(-lo[0], hi[0]) / 2) * math.cos(max(-lo[1], hi[1]) / 2))
    names = sorted(rows[0]["skirt"])
    rot = bvh_rotations(bvh, names)
    none = (-1, "")  # (frame, joint) before any
    outside, worst_out, mismatch, too_far, swing = 0, (0.0, none), (0.0, none), (-math.inf, none), (0.0, "")
    resting, largest = {}, {}
    for name in names:
        first = rot[name][0]
        inverse = (first[0], -first[1], -first[2], -first[3])
        at_limit = 0
        for r, q in zip(rows, rot[name]):
            a = r["skirt"][name]
            past = max(max(lo[k] - a[k], a[k] - hi[k]) for k in range(3))
            if past > 1e-4:
                outside += 1
                worst_out = max(worst_out, (past, (r["frame"], name)))
            at_limit += any(abs(a[k] - lo[k]) < 1e-3 or abs(a[k] - hi[k]) < 1e-3 for k in range(2))
            reported = turn_angle(quat_mul(quat_mul(quat_axis(0, a[0]), quat_axis(1, a[1])), quat_axis(2, a[2])))
            written = turn_angle(quat_mul(inverse, q))
            mismatch = max(mismatch, (abs(written - reported), (r["frame"], name)))
            too_far = max(too_far, (written - widest, (r["frame"], name)))
            largest[name] = max(largest.get(name, 0.0), written)
        resting[name] = at_limit / len(rows)
        # The bone that swings farthest without resting at a limit in most frames.
        if resting[name] <= 0.5:
            swing = max(swing, (largest[name], name))
    ok = (len(rot[names[0]]) == len(rows) and outside == 0 and mismatch[0] <= 2e-3 and too_far[0] <= 2e-3
          and swing[0] >= 0.1)
    far = max((v, k) for k, v in largest.items())
    detail = ("%d samples past the limits (worst %.4f at %s); BVH turns: largest %.4f of %.4f allowed (%s, at a "
              "limit in %.0f%% of frames), largest of a bone mostly off its limits %.4f (%s), worst difference "
              "from the report %.5f at %s, worst excess %.5f at %s") % (
        outside, worst_out[0], worst_out[1], far[0], widest, far[1], 100 * resting[far[1]], swing[0], swing[1],
        mismatch[0], mismatch[1], too_far[0], too_far[1])
    return ok, detail


def bvh_hierarchy(path):
    """Each joint's OFFSET and its first child, from a BVH file's hierarchy."""
    with open(path) as f:
        tok = f.read().split()
    offsets, first_child, stack, i = {}, {}, [], 0
    name = None
    while tok[i] != "MOTION":
        if tok[i] in ("ROOT", "JOINT"):
            name = tok[i + 1]
            if stack:
                first_child.setdefault(stack[-1], name)
        elif tok[i] == "End":
            name = (stack[-1] if stack else "") + ".End"
            first_child.setdefault(stack[-1], name)
        elif tok[i] == "{":
            stack.append(name)
        elif tok[i] == "}":
            stack.pop()
        elif tok[i] == "OFFSET":
            offsets[stack[-1]] = [float(x) for x in tok[i + 1:i + 4]]
        i += 1
    return offsets, first_child


def unit(v):
    n = math.sqrt(sum(x * x for x in v))
    return [x / n for x in v]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def any_perp(a):
    """core/vecmath.h's ab_v3_any_perp: the default up_dir of a Ball."""
    return unit(cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0]))


def ball_frame(e, axis):
    """A Ball's cone as core/limits.c reads it: its up and side directions
    (side = axis x up) and its half-angles toward +up, +side, -up, -side
    (radians)."""
    up = [float(x) for x in e.get("up_dir").replace(",", " ").split()] if e.get("up_dir") else None
    if up:
        up = [u - a * dot(up, axis) for u, a in zip(up, axis)]
    up = unit(up) if up and math.sqrt(dot(up, up)) > 1e-9 else any_perp(axis)
    cone = float(e.get("cone", 180))
    half = [math.radians(min(180.0, float(e.get(k, cone)))) for k in ("up", "side", "down", "other")]
    return up, cross(axis, up), half


def swing_past(q, axis, up, side, half):
    """How far (radians) the swing of unit q (w, x, y, z) about `axis` lies
    beyond its cone in the direction it tilts the axis: one quarter ellipse
    per quadrant of (side, up), as core/limits.h defines it."""
    w, v = q[0], q[1:]
    p = dot(v, axis)
    n = math.sqrt(p * p + w * w)
    if n < 1e-12:  # a half turn off the axis: the axis points straight back
        return math.pi - min(half)
    # the swing s = q conj(t), t the twist (w, p axis) / n
    s = quat_mul(q, (w / n, -p * axis[0] / n, -p * axis[1] / n, -p * axis[2] / n))
    sv = s[1:]
    sl = math.sqrt(dot(sv, sv))
    if sl < 1e-15:
        return 0.0
    phi = 2 * math.atan2(sl, s[0])
    tilt = [c / sl for c in cross(sv, axis)]
    ex, ey = dot(tilt, side), dot(tilt, up)
    cx = half[1] if ex >= 0 else half[3]
    cy = half[0] if ey >= 0 else half[2]
    if (cx <= 0 and abs(ex) > 1e-12) or (cy <= 0 and abs(ey) > 1e-12):
        return phi
    k = (ex / cx) ** 2 if cx > 0 else 0.0
    k += (ey / cy) ** 2 if cy > 0 else 0.0
    return phi - (1 / math.sqrt(k) if k > 0 else math.pi)


def joint_limits(spec):
    """joints:BVH:CHARDIR[:ALIAS,...]: every frame's rotation of every bone
    that CHARDIR's limits.cfg limits, but the aliases listed, within its
    limit: a Ball's swing within its cone (the quarter ellipse of the
    direction it tilts the bone) and its twist within range, a Hinge's turn
    about its axis only, within range. Degrees, 0.01 of slack."""
    import xml.etree.ElementTree as ET
    parts = spec.split(":")
    bvh, chardir = parts[0], parts[1]
    skip = {a.upper() for a in parts[2].split(",")} if len(parts) > 2 and parts[2] else set()
    bone = {b.get("alias").upper(): b.get("name") for b in ET.parse(chardir + "/bones.cfg").getroot()
            if b.get("alias")}
    limits = [e for e in ET.parse(chardir + "/limits.cfg").getroot() if e.get("alias").upper() not in skip]
    offsets, first_child = bvh_hierarchy(bvh)
    names = [bone[e.get("alias").upper()] for e in limits]
    rot = bvh_rotations(bvh, names)
    vec = lambda t: unit([float(x) for x in t.replace(",", " ").split()])
    worst = (-math.inf, None)
    past_frames = {}  # bone -> frames past its limit
    for e, name in zip(limits, names):
        ball = e.tag.lower() == "ball"
        if ball:
            axis = vec(e.get("axis")) if e.get("axis") else unit(offsets[first_child[name]])
            up, side, half = ball_frame(e, axis)
            tlo, thi = float(e.get("twist_min", -180)), float(e.get("twist_max", 180))
        else:
            axis = vec(e.get("axis"))
            tlo, thi = float(e.get("min", -180)), float(e.get("max", 180))
        for f, q in enumerate(rot[name]):
            w, v = q[0], q[1:]
            if w < 0:
                w, v = -w, [-x for x in v]
            p = sum(a * b for a, b in zip(v, axis))
            twist = math.degrees(2 * math.atan2(p, w))
            if ball:
                swing = math.degrees(swing_past((w, *v), axis, up, side, half))
            else:  # the rotation with the twist about the axis taken off
                swing = math.degrees(2 * math.acos(min(1.0, math.sqrt(p * p + w * w))))
            past = max(swing, tlo - twist, twist - thi)
            if past > 0.01:
                past_frames[name] = past_frames.get(name, 0) + 1
            worst = max(worst, (past, (f, name)))
    ok = worst[0] <= 0.01
    frames = ", ".join("%s %d" % kv for kv in sorted(past_frames.items()))
    return ok, "%d limited bones; worst %.3f degrees past a limit at %s; frames past: %s" % (
        len(names), worst[0], worst[1], frames or "none")


def frame_turns(spec):
    """turns:BVH:MAX[:JOINT,...]: the largest turn of a joint's local
    rotation between two frames in a row, in degrees, at most MAX."""
    parts = spec.split(":")
    bvh, limit = parts[0], float(parts[1])
    with open(bvh) as f:
        tok = f.read().split()
    names, i = [], 0
    while tok[i] != "MOTION":
        if tok[i] in ("ROOT", "JOINT"):
            name = tok[i + 1]
        elif tok[i] == "CHANNELS" and any(c.endswith("rotation") for c in tok[i + 2:i + 2 + int(tok[i + 1])]):
            names.append(name)
        i += 1
    if len(parts) > 2 and parts[2]:
        names = parts[2].split(",")
    rot = bvh_rotations(bvh, names)
    worst = (0.0, None)
    for name in names:
        q = rot[name]
        for f in range(1, len(q)):
            a = q[f - 1]
            turn = math.degrees(turn_angle(quat_mul((a[0], -a[1], -a[2], -a[3]), q[f])))
            if turn > worst[0]:
                worst = (turn, (f, name))
    ok = worst[0] <= limit
    return ok, "%d joints; largest turn in one frame %.2f degrees at %s" % (len(names), worst[0], worst[1])


def sole_heading(f, up):
    """The heading of a foot's sole, from its heel to its ball along the ground
    (radians about the up axis)."""
    across = [i for i in range(3) if i != up]
    d = [f["ball"][i] - f["heel"][i] for i in across]
    return math.atan2(d[0], d[1])


def planted_hold(rows, drift_max, step_max, turn_max=None):
    """How far the holding edge of each planted foot travels over each stretch
    of frames it stays planted: in all and in one frame, in H; and how far its
    heading turns from the stretch's first frame, in degrees."""
    H = rows[0]["height"]
    up = 2 if z_up(rows) else 1
    flat = lambda fa, fb, at: math.hypot(*[fb[at][i] - fa[at][i] for i in range(3) if i != up])
    worst_drift, worst_step, worst_turn = (0.0, None), (0.0, None), (0.0, None)
    pairs = 0
    for s in ("left", "right"):
        start, drift, first = None, 0.0, None
        for a, b in zip(rows, rows[1:]):
            fa, fb = a["feet"][s], b["feet"][s]
            if not (fa["planted"] and fb["planted"]):
                start, drift = None, 0.0
                continue
            if start is None:
                start, first = a["frame"], sole_heading(fa, up)
            move = min(flat(fa, fb, "heel"), flat(fa, fb, "ball"))
            turn = abs(math.degrees(math.remainder(sole_heading(fb, up) - first, 2 * math.pi)))
            pairs += 1
            drift += move
            if drift > worst_drift[0]:
                worst_drift = (drift, (s, start, b["frame"]))
            if move > worst_step[0]:
                worst_step = (move, (s, b["frame"]))
            if turn > worst_turn[0]:
                worst_turn = (turn, (s, start, b["frame"]))
    ok = pairs > 0 and worst_drift[0] <= drift_max * H and worst_step[0] <= step_max * H
    if turn_max is not None:
        ok = ok and worst_turn[0] <= turn_max
    detail = "%d planted pairs, largest drift %.4f H (%s foot, planted from frame %s to %s), " % (
        pairs, worst_drift[0] / H, *(worst_drift[1] or (None, None, None)))
    detail += "largest step %.4f H (%s foot, frame %s)" % (worst_step[0] / H, *(worst_step[1] or (None, None)))
    detail += ", largest turn %.1f degrees (%s foot, planted from frame %s to %s)" % (
        worst_turn[0], *(worst_turn[1] or (None, None, None)))
    return ok, detail


def skid(rows, gap_max, travel_max, run=0.0):
    """How far each foot slides along the ground, not planted but within
    gap_max H of it, as it comes down to a plant and as it lifts off one
    (plants at a run factor of `run` or more)."""
    H = rows[0]["height"]
    up = 2 if z_up(rows) else 1
    flat = lambda fa, fb, at: math.hypot(*[fb[at][i] - fa[at][i] for i in range(3) if i != up])
    def low(f):
        return f["ground_gap"] is not None and not f["planted"] and f["ground_gap"] <= gap_max * H
    worst, where, plants = 0.0, None, 0
    for s in ("left", "right"):
        feet = [r["feet"][s] for r in rows]
        for i in range(len(feet)):
            if not feet[i]["planted"] or rows[i]["run_factor"] < run:
                continue
            # each end of a stretch of planted frames: walk away from it
            for step, label in ((-1, "coming down to"), (1, "lifting off")):
                if 0 <= i + step < len(feet) and feet[i + step]["planted"]:
                    continue
                plants += step == -1
                j, travel = i, 0.0
                while 0 <= j + step < len(feet) and low(feet[j + step]):
                    a, b = feet[j], feet[j + step]
                    travel += min(flat(a, b, "heel"), flat(a, b, "ball"))
                    j += step
                if travel > worst:
                    worst, where = travel, (s, label, rows[i]["frame"])
    ok = plants > 0 and worst <= travel_max * H
    detail = "%d plants, largest slide %.4f H" % (plants, worst / H)
    if where:
        detail += " (%s foot, %s the plant at frame %s)" % where
    return ok, detail


def main():
    rows = load(sys.argv[1])
    checks = sys.argv[2:]
    H = rows[0]["height"]
    ok_all = True
    for n, c in enumerate(checks, 1):
        ok, detail = True, ""
        if c == "head":
            gaps = [r["head_gap"] for r in rows if r["head_gap"] is not None]
            worst = min(gaps) if gaps else float("inf")
            ok, detail = worst >= 0, "smallest gap above the head %.4f" % worst
        elif c == "ducked":
            d = max(r["duck"] for r in rows)
            ok, detail = d > 0.05 * H, "deepest duck %.3f (%.2f H)" % (d, d / H)
        elif c in ("touch", "touch-any"):
            side_frames = {s: [r for r in rows if r["hands"][s]["weight"] > 0.999] for s in ("left", "right")}
            frames = side_frames["left"] + side_frames["right"]
            gaps = [abs(r["hands"][s]["gap"]) for s in ("left", "right") for r in side_frames[s]
                    if r["hands"][s]["gap"] is not None]
            worst = max(gaps) if gaps else float("inf")
            dt = rows[1]["time"] - rows[0]["time"] if len(rows) > 1 else 0
            ok = len(frames) * dt >= 0.5 and worst <= 0.005 * H
            if c == "touch":
                ok = ok and not side_frames["right"] and max(r["hands"]["right"]["weight"] for r in rows) == 0
            detail = "%d touching frames, worst gap %.4f (%.4f H), right-hand frames %d" % (
                len(frames), worst, worst / H, len(side_frames["right"]))
        elif c == "penetrate":
            worst = max(rows, key=lambda r: r["penetration"])
            ok = worst["penetration"] <= 0.01 * H
            detail = "deepest %.4f (%.4f H) by %s at frame %d" % (
                worst["penetration"], worst["penetration"] / H, worst["penetration_part"], worst["frame"])
        elif c == "touch-clear":
            held = [r for r in rows if any(r["hands"][s]["weight"] >= 0.999 for s in ("left", "right"))]
            worst = max(held, key=lambda r: r["penetration"], default=None)
            ok = bool(held) and worst["penetration"] <= 0.01 * H
            detail = ("%d frames with a hand on its wall, deepest %.4f (%.4f H) by %s at frame %d"
                      % (len(held), worst["penetration"], worst["penetration"] / H,
                         worst["penetration_part"], worst["frame"]) if held else "no hand on a wall")
        elif c == "feet":
            worst, where = 0.0, None
            count = 0
            for r in rows:
                for s in ("left", "right"):
                    f = r["feet"][s]
                    if f["planted"] and f["ground_gap"] is not None:
                        count += 1
                        if abs(f["ground_gap"]) > worst:
                            worst, where = abs(f["ground_gap"]), (r["frame"], s)
            ok = count > 0 and worst <= 0.005 * H
            detail = "%d planted foot-frames, worst %.4f (%.4f H) at %s" % (count, worst, worst / H, where)
        elif c.startswith("skirt-gap:"):
            most, _, lim = c[len("skirt-gap:"):].partition(":")
            lim = [float(x) for x in lim.split(",")] if lim else [-0.5, 0.35, -0.1, 0.1]
            near = lambda a, k: abs(a[k] - lim[2 * k]) < 2e-3 or abs(a[k] - lim[2 * k + 1]) < 2e-3 or \
                not lim[2 * k] < a[k] < lim[2 * k + 1]
            free = [r for r in rows if r["skirt_leg_gap"] is not None and r["skirt_leg_gap"] < -float(most) * H
                    and not any(near(a, k) for a in r["skirt"].values() for k in (0, 1))]
            worst = min(free, key=lambda r: r["skirt_leg_gap"], default=None)
            ok = not free
            detail = "%d frames overlap the legs by more than %s H inside the limits%s" % (
                len(free), most, " (worst %.4f H at frame %d)" % (-worst["skirt_leg_gap"] / H, worst["frame"])
                if worst else "")
        elif c.startswith("skirt"):
            # skirt[:XMIN,XMAX,YMIN,YMAX]: the scene's limits (default: the reference's)
            lim = [float(x) for x in c.split(":")[1].split(",")] if ":" in c else [-0.5, 0.35, -0.1, 0.1]
            lo = (lim[0] - 0.02, lim[2] - 0.02)
            hi = (lim[1] + 0.02, lim[3] + 0.02)
            bad = [(r["frame"], k, a) for r in rows for k, a in r["skirt"].items()
                   if not (lo[0] <= a[0] <= hi[0] and lo[1] <= a[1] <= hi[1] and abs(a[2]) <= 0.02)]
            gap = min(r["skirt_leg_gap"] for r in rows if r["skirt_leg_gap"] is not None)
            # A leg holding a skirt body at its limit may sink into it by a
            # little, never through it.
            ok = not bad and gap >= -0.015 * H
            detail = "%d out-of-limit samples %s, deepest leg overlap %.4f (%.4f H)" % (
                len(bad), bad[:2], -gap, -gap / H)
        elif c == "runblend":
            moving = [r for r in rows if r["grounded"] and r["speed"] > 0.5]
            moving.sort(key=lambda r: r["speed"])
            part = max(1, len(moving) // 10)
            slow = sum(r["run_factor"] for r in moving[:part]) / part
            fast = sum(r["run_factor"] for r in moving[-part:]) / part
            ok = fast > slow + 0.3
            detail = "mean run factor %.3f at the slowest tenth, %.3f at the fastest" % (slow, fast)
        elif c == "smooth":
            worst, where = 0.0, None
            for a, b in zip(rows, rows[1:]):
                pairs = [(a["cycle_weight"], b["cycle_weight"], "cycle"), (a["crouch"], b["crouch"], "crouch")]
                pairs += [(a["hands"][s]["weight"], b["hands"][s]["weight"], s + " hand") for s in ("left", "right")]
                for x, y, name in pairs:
                    if abs(y - x) > worst:
                        worst, where = abs(y - x), (b["frame"], name)
            ok = worst <= 0.25
            detail = "largest frame-to-frame change %.3f at %s" % (worst, where)
        elif c == "landed":
            f = max(r["landing_factor"] for r in rows)
            cr = max(r["crouch"] for r in rows)
            ok = f > 0
            detail = "landing factor %.3f, crouch weight %.3f" % (f, cr)
        elif c.startswith("hips:"):
            limit = float(c.split(":")[1])
            steps = [(abs(b["hips_drop"] - a["hips_drop"]), b["frame"]) for a, b in zip(rows, rows[1:])]
            worst = max(steps) if steps else (0.0, None)
            ok = worst[0] <= limit * H
            detail = "largest change of the hips' drop %.4f H at frame %s" % (worst[0] / H, worst[1])
        elif c == "duck-rise":
            # within each stretch of ducking, a fall of the duck that a deeper
            # duck follows: the duck let go on its way in
            later = [0.0] * (len(rows) + 1)  # deepest duck from each frame on, in its stretch
            for i in range(len(rows) - 1, -1, -1):
                d = rows[i]["duck"]
                later[i] = max(d, later[i + 1]) if d > 0.01 * H else 0.0
            worst, where, top, ducks = 0.0, None, 0.0, 0
            for i, r in enumerate(rows):
                d = r["duck"]
                top = max(top, d) if d > 0.01 * H else 0.0
                ducks += d > 0.01 * H
                if later[i + 1] > d + 0.01 * H and top - d > worst:
                    worst, where = top - d, r["frame"]
            ok = ducks > 0 and worst <= 0.01 * H
            detail = "largest fall before a deeper duck %.4f H at frame %s" % (worst / H, where)
        elif c.startswith("joints:"):
            ok, detail = joint_limits(c[len("joints:"):])
        elif c.startswith("turns:"):
            ok, detail = frame_turns(c[len("turns:"):])
        elif c.startswith("hold:"):
            ok, detail = planted_hold(rows, *[float(x) for x in c.split(":")[1:]])
        elif c.startswith("skid:"):
            ok, detail = skid(rows, *[float(x) for x in c.split(":")[1:]])
        elif c.startswith("run-planted:"):
            least = float(c.split(":")[1])
            steady = [r for r in rows if r["run_factor"] >= 0.99 and r["grounded"]]
            down = sum(1 for r in steady if any(r["feet"][s]["planted"] for s in ("left", "right")))
            share = down / len(steady) if steady else 0.0
            ok = bool(steady) and share >= least
            detail = "%d frames of a full run, a foot planted on %d (%.3f)" % (len(steady), down, share)
        elif c.startswith("skate:"):
            limit = float(c.split(":")[1])
            dt = rows[1]["time"] - rows[0]["time"]
            up = 2 if z_up(rows) else 1
            speeds = []
            flat = lambda fa, fb, at: math.hypot(*[fb[at][i] - fa[at][i] for i in range(3) if i != up])
            for a, b in zip(rows, rows[1:]):
                for s in ("left", "right"):
                    fa, fb = a["feet"][s], b["feet"][s]
                    if fa["planted"] and fb["planted"]:
                        # the edge it stands on (or turns on) holds: its heel or its ball
                        speeds.append(min(flat(fa, fb, "heel"), flat(fa, fb, "ball")) / dt)
            mean = sum(speeds) / len(speeds) if speeds else float("inf")
            ok = mean <= limit * H
            detail = "%d planted pairs, mean %.4f H/s, fastest %.3f H/s" % (
                len(speeds), mean / H, max(speeds) / H if speeds else 0)
        elif c.startswith("stride:"):
            tol = float(c.split(":")[1])
            steady = [r for r in rows if r["cycle_weight"] >= 0.99 and r["grounded"] and r["speed"] >= 0.5 * H]
            if not steady or "stride" not in steady[0]:
                ok, detail = False, "no steady cycle with a stride in the report"
            else:
                off = [(abs(r["speed"] / r["step_rate"] - r["stride"]) / r["stride"], r["frame"]) for r in steady]
                mean = sum(e for e, _ in off) / len(off)
                ok = mean <= tol
                detail = "%d frames, mean mismatch %.4f of the stride, worst %.4f at frame %d" % (
                    len(off), mean, *max(off))
        elif c.startswith("limits:"):
            ok, detail = skirt_limits(rows, c[len("limits:"):])
        elif c.startswith("pops:"):
            _, path, limit = c.split(":")
            with open(path) as f:
                pos = json.load(f)
            dt = pos["frame_time"]
            frames = [pos["frames"][k] for k in sorted(pos["frames"], key=int)]
            worst, where = 0.0, None
            for i in range(1, len(frames) - 1):
                for j, p1 in frames[i].items():
                    p0, p2 = frames[i - 1][j], frames[i + 1][j]
                    acc = math.sqrt(sum((p2[t] - 2 * p1[t] + p0[t]) ** 2 for t in range(3))) / dt / dt
                    if acc > worst:
                        worst, where = acc, (i, j)
            ok = worst <= float(limit) * H
            detail = "largest joint acceleration %.1f H/s^2 at %s" % (worst / H, where)
        elif c.startswith("jerk:"):
            _, path, limit, names = c.split(":")
            frames, _ = positions(path)
            worst, where = 0.0, None
            for i in range(2, len(frames)):
                for j in names.split(","):
                    a, b, p = frames[i - 2][j], frames[i - 1][j], frames[i][j]
                    change = math.sqrt(sum((p[t] - 2 * b[t] + a[t]) ** 2 for t in range(3)))
                    if change > worst:
                        worst, where = change, (i, j)
            ok = worst <= float(limit) * H
            detail = "largest change of a frame's move %.4f (%.4f H) at %s" % (worst, worst / H, where)
        elif c.startswith("motion:"):
            _, pos_path, other, other_pos = c.split(":")
            ok, detail = same_motion(rows, pos_path, other, other_pos, H)
        else:
            ok, detail = False, "unknown check"
        ok_all &= tap(n, ok, c, detail)
    return 0 if ok_all else 1


if __name__ == "__main__":
    sys.exit(main())
