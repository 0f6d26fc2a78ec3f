#!/usr/bin/env python3
"""Writes the embedded default character's poses (config/default/keyframes/*.bvh).

The character is a 1.71 m humanoid in metres, Y up, facing +Z (its left is +X),
with an 8-bone skirt under the hips. Every pose shares one hierarchy; each pose
sets joint rotations, and the hips height is solved so the lowest point of the
feet rests on the ground (y = 0). Run from the project root:
    python3 scripts/default-character.py
"""
import math
import os

# name, parent, offset, channel order ("ZXY" = Zrotation Xrotation Yrotation)
JOINTS = [
    ("hips", None, (0, 0.95, 0), "ZXY"),
    ("spine", "hips", (0, 0.10, 0), "ZXY"),
    ("chest", "spine", (0, 0.18, 0), "ZXY"),
    ("neck", "chest", (0, 0.22, 0), "ZXY"),
    ("head", "neck", (0, 0.08, 0), "ZXY"),
    ("l_collar", "chest", (0.03, 0.19, 0), "XZY"),
    ("l_upper_arm", "l_collar", (0.14, 0, 0), "XZY"),
    ("l_forearm", "l_upper_arm", (0.28, 0, 0), "XZY"),
    ("l_hand", "l_forearm", (0.26, 0, 0), "XZY"),
    ("r_collar", "chest", (-0.03, 0.19, 0), "XZY"),
    ("r_upper_arm", "r_collar", (-0.14, 0, 0), "XZY"),
    ("r_forearm", "r_upper_arm", (-0.28, 0, 0), "XZY"),
    ("r_hand", "r_forearm", (-0.26, 0, 0), "XZY"),
    ("l_thigh", "hips", (0.09, -0.05, 0), "ZXY"),
    ("l_shin", "l_thigh", (0, -0.43, 0), "ZXY"),
    ("l_foot", "l_shin", (0, -0.42, 0), "ZXY"),
    ("r_thigh", "hips", (-0.09, -0.05, 0), "ZXY"),
    ("r_shin", "r_thigh", (0, -0.43, 0), "ZXY"),
    ("r_foot", "r_shin", (0, -0.42, 0), "ZXY"),
]
END_SITES = {
    "head": (0, 0.18, 0),
    "l_hand": (0.09, 0, 0),
    "r_hand": (-0.09, 0, 0),
    "l_foot": (0, -0.05, 0.15),
    "r_foot": (0, -0.05, 0.15),
}
# The skirt: 8 bones around the hips, each hanging 0.28 m and flaring out.
SKIRT = []
for k, (label, ang) in enumerate([("front", 0), ("front_left", 45), ("left", 90), ("back_left", 135),
                                  ("back", 180), ("back_right", 225), ("right", 270),
                                  ("front_right", 315)]):
    a = math.radians(ang)
    d = (math.sin(a), 0.0, math.cos(a))  # 0 deg = +Z (front), 90 = +X (left)
    name = "skirt_" + label
    JOINTS.append((name, "hips", (round(0.17 * d[0], 4), -0.04, round(0.17 * d[2], 4)), "ZXY"))
    END_SITES[name] = (round(0.05 * d[0], 4), -0.27, round(0.05 * d[2], 4))

ARM_DOWN = 72.0  # degrees from the T-pose to hanging arms


def pose(**rot):
    """Joint -> (a0, a1, a2) in the joint's channel order; missing joints stay at rest."""
    return rot


def arms(l_swing, r_swing, l_elbow, r_elbow):
    # Arm channels are X Z Y: Z lowers the arm from the T-pose, X then swings it
    # forward (negative) or back, Y bends the elbow forward.
    return {
        "l_upper_arm": (l_swing, -ARM_DOWN, 0),
        "r_upper_arm": (r_swing, ARM_DOWN, 0),
        "l_forearm": (0, 0, -l_elbow),
        "r_forearm": (0, 0, r_elbow),
    }


def legs(side, thigh, shin, foot):
    # Leg channels are Z X Y: X flexes the hip forward (negative), the knee back
    # (positive) and the ankle.
    return {side + "_thigh": (0, thigh, 0), side + "_shin": (0, shin, 0), side + "_foot": (0, foot, 0)}


def merge(*parts):
    out = {}
    for p in parts:
        out.update(p)
    return out


STAND = merge(arms(0, 0, 8, 8), legs("l", -4, 8, -4), legs("r", -4, 8, -4))
POSES = {
    "stand": STAND,
    "walk_right": STAND,  # rest of the walk cycle: the bake blends the speed poses over it
    "walk_left": STAND,
    "walk_slowest_right": merge(arms(-14, 16, 12, 8), legs("r", -24, 6, -4), legs("l", 18, 22, 12),
                                {"spine": (0, 2, -4)}),
    "walk_slowest_left": merge(arms(16, -14, 8, 12), legs("l", -24, 6, -4), legs("r", 18, 22, 12),
                               {"spine": (0, 2, 4)}),
    "run_fastest_right": merge(arms(-38, 40, 80, 70), legs("r", -50, 35, -10), legs("l", 32, 85, 25),
                               {"spine": (0, 10, -8), "neck": (0, -6, 0)}),
    "run_fastest_left": merge(arms(40, -38, 70, 80), legs("l", -50, 35, -10), legs("r", 32, 85, 25),
                              {"spine": (0, 10, 8), "neck": (0, -6, 0)}),
    "crouch": merge(arms(-25, -25, 40, 40), legs("l", -85, 115, -30), legs("r", -85, 115, -30),
                    {"spine": (0, 22, 0), "chest": (0, 8, 0), "neck": (0, -20, 0)}),
    "fall_absorption": merge(arms(-15, -15, 25, 25), legs("l", -50, 75, -25), legs("r", -50, 75, -25),
                             {"spine": (0, 12, 0), "neck": (0, -10, 0)}),
    "wave": merge(STAND, {"r_collar": (0, 10, 0), "r_upper_arm": (0, -60, 0), "r_forearm": (0, 0, 0),
                          "r_hand": (0, 0, 0)}),
}
POSES["fall_absorption_highest"] = STAND
POSES["fall_absorption_lowest"] = POSES["crouch"]


def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)


def qaxis(axis, deg):
    h = math.radians(deg) / 2
    v = [0.0, 0.0, 0.0]
    v["XYZ".index(axis)] = math.sin(h)
    return (v[0], v[1], v[2], math.cos(h))


def qrot(q, v):
    x, y, z, w = q
    u = (x, y, z)
    t = [2 * (u[1] * v[2] - u[2] * v[1]), 2 * (u[2] * v[0] - u[0] * v[2]), 2 * (u[0] * v[1] - u[1] * v[0])]
    c = [u[1] * t[2] - u[2] * t[1], u[2] * t[0] - u[0] * t[2], u[0] * t[1] - u[1] * t[0]]
    return tuple(v[i] + w * t[i] + c[i] for i in range(3))


def world_points(rot, hips_y):
    """Model-space positions of every joint and End Site for a pose."""
    model = {}
    pts = []
    for name, parent, off, order in JOINTS:
        off = (off[0], hips_y, off[2]) if parent is None else off
        angles = rot.get(name, (0, 0, 0))
        q = (0, 0, 0, 1)
        for axis, a in zip(order, angles):
            q = qmul(q, qaxis(axis, a))
        if parent is None:
            pos, rq = off, q
        else:
            ppos, pq = model[parent]
            d = qrot(pq, off)
            pos, rq = tuple(ppos[i] + d[i] for i in range(3)), qmul(pq, q)
        model[name] = (pos, rq)
        pts.append((name, pos))
        if name in END_SITES:
            d = qrot(rq, END_SITES[name])
            pts.append((name + ".End", tuple(pos[i] + d[i] for i in range(3))))
    return pts


def grounded_hips_height(rot):
    pts = dict(world_points(rot, 0.0))
    lowest = min(min(pts[s + "_foot"][1] - 0.05, pts[s + "_foot.End"][1]) for s in "lr")
    return round(-lowest, 6)


def fmt(v):
    s = "%.6f" % v
    return "0.000000" if s == "-0.000000" else s


def write_bvh(path, rot):
    hips_y = grounded_hips_height(rot)
    children = {}
    for name, parent, _, _ in JOINTS:
        children.setdefault(parent, []).append(name)
    info = {j[0]: j for j in JOINTS}
    lines = ["HIERARCHY"]
    values = []

    def chan_names(order):
        return " ".join(a + "rotation" for a in order)

    def emit(name, depth):
        _, parent, off, order = info[name]
        ind = "\t" * depth
        lines.append(ind + ("ROOT " if parent is None else "JOINT ") + name)
        lines.append(ind + "{")
        lines.append(ind + "\tOFFSET " + " ".join(fmt(v) for v in off))
        angles = rot.get(name, (0, 0, 0))
        if parent is None:
            lines.append(ind + "\tCHANNELS 6 Xposition Yposition Zposition " + chan_names(order))
            values.extend([0.0, hips_y, 0.0])
        else:
            lines.append(ind + "\tCHANNELS 3 " + chan_names(order))
        values.extend(angles)
        for c in children.get(name, []):
            emit(c, depth + 1)
        if name in END_SITES:
            lines.append(ind + "\tEnd Site")
            lines.append(ind + "\t{")
            lines.append(ind + "\t\tOFFSET " + " ".join(fmt(v) for v in END_SITES[name]))
            lines.append(ind + "\t}")
        lines.append(ind + "}")

    emit("hips", 0)
    lines += ["MOTION", "Frames: 1", "Frame Time: 0.016667", " ".join(fmt(v) for v in values)]
    with open(path, "w", newline="\n") as f:
        f.write("\n".join(lines) + "\n")


def main():
    out = os.path.join("config", "default", "keyframes")
    os.makedirs(out, exist_ok=True)
    for name, rot in sorted(POSES.items()):
        write_bvh(os.path.join(out, name + ".bvh"), rot)
        pts = dict(world_points(rot, grounded_hips_height(rot)))
        print("%-24s hips %.3f  head %.3f  l_hand z %+.3f  r_hand z %+.3f  l_toe z %+.3f  r_toe z %+.3f" % (
            name, pts["hips"][1], pts["head.End"][1], pts["l_hand"][2], pts["r_hand"][2],
            pts["l_foot.End"][2], pts["r_foot.End"][2]))


if __name__ == "__main__":
    main()
