#!/usr/bin/env python3
"""Writes a character folder like a rig's with toes: the default character
(SRC, config/default) with a toe joint under each foot, without an alias, as
Mixamo-like rigs have them: the ankle 9 cm over the floor, the toe joint on
it 10 cm ahead, the toes 8 cm long, the hips raised to match. Every keyframe
gets the toe joints' three rotation channels, at zero. With --floor-root the
skeleton's root is a joint on the floor, under the hips, as in rigs whose
armature root stands at the feet: it takes the hips' position channels (the
hips' height over it made its OFFSET), and the hips keep their rotations.

    toe_char.py [--floor-root] SRC DST
"""
import os, re, sys, shutil
args = sys.argv[1:]
floor_root = "--floor-root" in args
args = [a for a in args if a != "--floor-root"]
src, dst = args[0], args[1]
os.makedirs(dst + "/keyframes", exist_ok=True)
LIFT = 0.04
def floor_rooted(text):
    """The hips under a new root on the floor (see --floor-root)."""
    lines = text.split("\n")
    i = next(k for k, l in enumerate(lines) if l.startswith("ROOT"))
    name = lines[i].split()[1]
    off = [float(x) for x in lines[i + 2].split()[1:4]]
    off[1] += LIFT  # the root on the floor under the raised stand pose's hips
    chans = lines[i + 3].split()
    assert chans[1] == "6" and chans[2:5] == ["Xposition", "Yposition", "Zposition"]
    rot = chans[5:8]
    body = lines[i:]
    end = next(k for k, l in enumerate(body) if l.startswith("MOTION"))
    hier = ["\t" + l for l in body[:end]]
    hier[0] = "\tJOINT " + name
    hier[2] = "\t\tOFFSET %.6f %.6f %.6f" % tuple(off)
    hier[3] = "\t\tCHANNELS 3 " + " ".join(rot)
    out = lines[:i] + ["ROOT base", "{", "\tOFFSET 0.000000 0.000000 0.000000",
                       "\tCHANNELS 6 Xposition Yposition Zposition " + " ".join(rot)] + hier + ["}"]
    motion = body[end:end + 3]
    for fl in body[end + 3:]:
        if not fl.strip():
            continue
        v = fl.split()
        pos = [float(v[0]) - off[0], float(v[1]) - off[1], float(v[2]) - off[2]]
        v = ["%.6f" % x for x in pos] + ["0.000000"] * 3 + v[3:]
        motion.append(" ".join(v))
    return "\n".join(out + motion) + "\n"

def convert(text):
    lines = text.split("\n")
    out = []; chans = 0; insert_at = []; i = 0; cur = None
    while i < len(lines):
        l = lines[i]
        m = re.match(r"\s*(ROOT|JOINT)\s+(\S+)", l)
        if m: cur = m.group(2)
        c = re.match(r"(\s*)CHANNELS\s+(\d+)", l)
        if c:
            chans += int(c.group(2))
        if cur in ("l_foot", "r_foot") and re.match(r"\s*End Site", l):
            ind = re.match(r"(\s*)", l).group(1)
            side = cur[0]
            out += [ind + "JOINT %s_toe" % side, ind + "{",
                    ind + "\tOFFSET 0.000000 -0.090000 0.100000",
                    ind + "\tCHANNELS 3 Zrotation Xrotation Yrotation",
                    ind + "\tEnd Site", ind + "\t{", ind + "\t\tOFFSET 0.000000 0.000000 0.080000", ind + "\t}",
                    ind + "}"]
            insert_at.append(chans)
            i += 4  # End Site, {, OFFSET, }
            cur = None
            continue
        if l.startswith("MOTION"):
            out += lines[i:i + 3]
            for fl in lines[i + 3:]:
                if not fl.strip():
                    continue
                v = fl.split()
                v[1] = "%.6f" % (float(v[1]) + LIFT)
                for at in sorted(insert_at, reverse=True):
                    v[at:at] = ["0.000000"] * 3
                out.append(" ".join(v))
            out.append("")
            break
        out.append(l)
        i += 1
    return "\n".join(out)
for f in sorted(os.listdir(src + "/keyframes")):
    t = open(src + "/keyframes/" + f).read()
    t = convert(t)
    open(dst + "/keyframes/" + f, "w").write(floor_rooted(t) if floor_root else t)
for f in ("actions.cfg", "bones.cfg", "limits.cfg"):
    shutil.copy(src + "/" + f, dst + "/" + f)
