"""Checks for tests/cli/test_ik.sh on anim-bake outputs (positions JSON,
BVH files, ik --stats JSON). Each subcommand exits 0 when the check holds and
prints why not otherwise.

  near POS.json FRAME JOINT X Y Z TOL          the joint is within TOL of X,Y,Z
  same POS_A.json POS_B.json TOL [JOINT...]    the joints (default all) agree on every
                                               frame both files have (frame keys may
                                               differ by an offset: see --shift)
  csv POS_OUT.json CSV TOL FIRST               every CSV row's joint reached its
                                               target (output frame = row frame - FIRST)
  hinge OUT.bvh JOINT AX AY AZ MIN MAX TOL     the joint's rotation is about the axis
                                               by an angle in [MIN, MAX] degrees
  cone OUT.bvh JOINT CHILD MAXDEG TOL          the joint turns its bone (toward CHILD)
                                               by at most MAXDEG from the rest pose
  side POS.json A B C PX PY PZ SIGN            B lies on the SIGN (+1/-1) side of line
                                               A-C as seen toward the point P
  orient OUT.bvh JOINT QX QY QZ QW TOL         the joint's model rotation is the quaternion
  motion_same A.bvh B.bvh TOL                  the MOTION values agree to TOL
  stats STATS.json NFRAMES NEFF                the stats file has the documented shape
  follow POS.json CSV FIRST FACTOR JOINT...    no joint moves more from one frame to the next
                                               than FACTOR times the CSV's target does
                                               (output frame = row frame - FIRST)
"""
import json
import math
import sys


def load(path):
    with open(path) as f:
        return json.load(f)


def fail(msg):
    print(msg)
    sys.exit(1)


def dist(a, b):
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))


def parse_bvh(path):
    names, chans, off, parent, stack, last = [], {}, {}, {}, [], None
    with open(path) as f:
        lines = f.read().split("\n")
    for i, line in enumerate(lines):
        s = line.strip()
        if s.startswith(("ROOT", "JOINT")):
            last = s.split(None, 1)[1]
            names.append(last)
            parent[last] = stack[-1] if stack else None
        elif s.startswith("End Site"):
            last = last + ".End"
            names.append(last)
            parent[last] = stack[-1]
            chans[last] = []
        elif s == "{":
            stack.append(last)
        elif s == "}":
            stack.pop()
        elif s.startswith("OFFSET"):
            off[last] = [float(x) for x in s.split()[1:]]
        elif s.startswith("CHANNELS"):
            chans[last] = s.split()[2:]
        elif s == "MOTION":
            frames = [[float(x) for x in l.split()] for l in lines[i + 3:] if l.strip()]
            return names, chans, off, parent, frames
    fail("%s: no MOTION" % path)


def rot(axis, deg):
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    if axis == "X":
        return [[1, 0, 0], [0, c, -s], [0, s, c]]
    if axis == "Y":
        return [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    return [[c, -s, 0], [s, c, 0], [0, 0, 1]]


def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def local_rot(path, joint, frame=0):
    names, chans, off, parent, frames = parse_bvh(path)
    k = 0
    for n in names:
        ch = chans.get(n, [])
        if n == joint:
            r = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
            for c, v in zip(ch, frames[frame][k:k + len(ch)]):
                if c.lower().endswith("rotation"):
                    r = mul(r, rot(c[0].upper(), v))
            return r, off
        k += len(ch)
    fail("%s: no joint %s" % (path, joint))


def main():
    cmd, a = sys.argv[1], sys.argv[2:]
    if cmd == "near":
        pos = load(a[0])["frames"][a[1]][a[2]]
        want = [float(x) for x in a[3:6]]
        d = dist(pos, want)
        if not d <= float(a[6]):
            fail("%s at %s is %g from %s" % (a[2], pos, d, want))
    elif cmd == "same":
        fa, fb = load(a[0])["frames"], load(a[1])["frames"]
        tol, joints = float(a[2]), a[3:]
        shift = 0
        if joints and joints[0].startswith("--shift="):
            shift = int(joints[0][8:])
            joints = joints[1:]
        n = 0
        for key, fr in fb.items():
            src = fa.get(str(int(key) + shift))
            if src is None:
                continue
            for j in joints or fr.keys():
                d = dist(src[j], fr[j])
                if not d <= tol:
                    fail("frame %s joint %s differs by %g" % (key, j, d))
            n += 1
        if n == 0:
            fail("no frame in common")
    elif cmd == "csv":
        frames, tol, first = load(a[0])["frames"], float(a[2]), int(a[3])
        n = 0
        with open(a[1]) as f:
            rows = [l.strip().split(",") for l in f if l.strip()][1:]
        for r in rows:
            key = str(int(r[0]) - first)
            if key not in frames:
                continue
            d = dist(frames[key][r[1]], [float(x) for x in r[2:5]])
            if not d <= tol:
                fail("frame %s: %s is %g from its target" % (r[0], r[1], d))
            n += 1
        if n == 0:
            fail("no row checked")
    elif cmd == "hinge":
        r, _ = local_rot(a[0], a[1])
        axis = [float(x) for x in a[2:5]]
        n = math.sqrt(sum(x * x for x in axis))
        axis = [x / n for x in axis]
        lo, hi, tol = float(a[5]), float(a[6]), float(a[7])
        tr = r[0][0] + r[1][1] + r[2][2]
        ang = math.degrees(math.acos(max(-1.0, min(1.0, (tr - 1) / 2))))
        v = [r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]]
        vn = math.sqrt(sum(x * x for x in v))
        if ang > 1e-6:
            cos = sum(x * y for x, y in zip(v, axis)) / vn if vn > 0 else 1.0
            if abs(abs(cos) - 1) > tol:
                fail("%s turns about %s, not about the hinge axis" % (a[1], v))
            ang = math.copysign(ang, cos)
        if not (lo - tol <= ang <= hi + tol):
            fail("%s hinge angle %g outside [%g, %g]" % (a[1], ang, lo, hi))

    elif cmd == "cone":
        r, off = local_rot(a[0], a[1])
        b = off[a[2]]
        v = [sum(r[i][j] * b[j] for j in range(3)) for i in range(3)]
        c = sum(x * y for x, y in zip(v, b)) / (math.sqrt(sum(x * x for x in v)) *
                                               math.sqrt(sum(x * x for x in b)))
        ang = math.degrees(math.acos(max(-1.0, min(1.0, c))))
        if not ang <= float(a[3]) + float(a[4]):
            fail("%s swings %g deg, more than %s" % (a[1], ang, a[3]))

    elif cmd == "side":
        fr = load(a[0])["frames"]["0"]
        pa, pb, pc = fr[a[1]], fr[a[2]], fr[a[3]]
        pole = [float(x) for x in a[4:7]]
        ac = [y - x for x, y in zip(pa, pc)]
        n2 = sum(x * x for x in ac)

        def off_line(p):
            t = sum((y - x) * d for x, y, d in zip(pa, p, ac)) / n2
            return [y - (x + t * d) for x, y, d in zip(pa, p, ac)]

        ob, op = off_line(pb), off_line(pole)
        s = sum(x * y for x, y in zip(ob, op))
        if not s * float(a[7]) > 0:
            fail("%s is on the wrong side (dot %g)" % (a[2], s))
    elif cmd == "orient":
        names, chans, off, parent, frames = parse_bvh(a[0])
        chain, j = [], a[1]
        while j:
            chain.append(j)
            j = parent[j]
        w = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
        for n in reversed(chain):
            w = mul(w, local_rot(a[0], n)[0])
        x, y, z, q = (float(v) for v in a[2:6])
        n = math.sqrt(x * x + y * y + z * z + q * q)
        x, y, z, q = x / n, y / n, z / n, q / n
        want = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * q), 2 * (x * z + y * q)],
                [2 * (x * y + z * q), 1 - 2 * (x * x + z * z), 2 * (y * z - x * q)],
                [2 * (x * z - y * q), 2 * (y * z + x * q), 1 - 2 * (x * x + y * y)]]
        d = max(abs(w[i][k] - want[i][k]) for i in range(3) for k in range(3))
        if not d <= float(a[6]):
            fail("%s model rotation %s, wanted %s" % (a[1], w, want))
    elif cmd == "motion_same":
        fa, fb = parse_bvh(a[0])[4], parse_bvh(a[1])[4]
        if len(fa) != len(fb):
            fail("%d frames vs %d" % (len(fa), len(fb)))
        for i, (x, y) in enumerate(zip(fa, fb)):
            d = max(abs(p - q) for p, q in zip(x, y))
            if not d <= float(a[2]):
                fail("frame %d differs by %g" % (i, d))
    elif cmd == "stats":
        s = load(a[0])
        nframes, neff = int(a[1]), int(a[2])
        for k in ("tool", "command", "input", "output", "limits", "iterations_cap",
                  "tolerance", "effectors", "poles", "frames", "summary"):
            if k not in s:
                fail("no %s" % k)
        if s["command"] != "ik" or len(s["effectors"]) != neff or len(s["frames"]) != nframes:
            fail("command %s, %d effectors, %d frames" % (s["command"], len(s["effectors"]),
                                                           len(s["frames"])))
        for i, fr in enumerate(s["frames"]):
            if fr["out_frame"] != i or not isinstance(fr["reached"], bool):
                fail("frame %d: %s" % (i, fr))
            if not 0 <= fr["iterations"] <= s["iterations_cap"]:
                fail("frame %d: %d iterations" % (i, fr["iterations"]))
            if len(fr["effectors"]) != neff:
                fail("frame %d: %d effectors" % (i, len(fr["effectors"])))
            errs = [e["error"] for e in fr["effectors"]]
            if abs(max(errs) - fr["max_error"]) > 1e-12:
                fail("frame %d: max_error %g, effectors %s" % (i, fr["max_error"], errs))
            for e, spec in zip(fr["effectors"], s["effectors"]):
                if e["name"] != spec["name"] or len(e["target"]) != 3:
                    fail("frame %d: %s" % (i, e))
                if e["reached"] != (e["error"] <= s["tolerance"]):
                    fail("frame %d: reached %s with error %g" % (i, e["reached"], e["error"]))
            if fr["reached"] != all(e["reached"] for e in fr["effectors"]):
                fail("frame %d: reached flag" % i)
        sm = s["summary"]
        if sm["frames"] != nframes or sm["frames_reached"] != sum(f["reached"] for f in s["frames"]):
            fail("summary %s" % sm)
        if sm["max_iterations"] != max(f["iterations"] for f in s["frames"]):
            fail("summary %s" % sm)
    elif cmd == "follow":
        d = load(a[0])["frames"]
        first, factor = int(a[2]), float(a[3])
        with open(a[1]) as f:
            rows = [l.strip().split(",") for l in f.read().splitlines()[1:] if l.strip()]
        target = {int(r[0]) - first: [float(x) for x in r[2:5]] for r in rows}
        frames = sorted(k for k in target if str(k) in d and str(k + 1) in d and k + 1 in target)
        if not frames:
            fail("no consecutive frames with targets")
        limit = factor * max(dist(target[k], target[k + 1]) for k in frames)
        for k in frames:
            for j in a[4:]:
                m = dist(d[str(k)][j], d[str(k + 1)][j])
                if m > limit:
                    fail("%s moves %g from frame %d to %d, more than %g" % (j, m, k, k + 1, limit))
    else:
        fail("unknown check %s" % cmd)


main()
