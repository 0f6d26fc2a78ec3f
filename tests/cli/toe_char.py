#!/usr/bin/env python3
"""Writes a character folder like a rig's with toes: the default character
(SRC, config/default) with a toe joint under each foot, without an alias, as
Mixamo-like rigs have them: the ankle 9 cm over the floor, the toe joint on
it 10 cm ahead, the toes 8 cm long, the hips raised to match. Every keyframe
gets the toe joints' three rotation channels, at zero.

    toe_char.py SRC DST
"""
import os, re, sys, shutil
src, dst = sys.argv[1], sys.argv[2]
os.makedirs(dst + "/keyframes", exist_ok=True)
LIFT = 0.04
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
    open(dst + "/keyframes/" + f, "w").write(convert(t))
for f in ("actions.cfg", "bones.cfg", "limits.cfg"):
    shutil.copy(src + "/" + f, dst + "/" + f)
