#!/usr/bin/env python3
"""gltf_positions.py MODEL.glb|MODEL.gltf CLIP FPS OUT.json

Joint positions of one glTF animation, straight from the file's node tree
and the glTF 2.0 rules (no Assimp, no anim-bake): a node the animation does
not target keeps its own translation, rotation and scale; samplers are LINEAR
(lerp, slerp for rotations) or STEP and hold their first and last keys
outside them. Positions are in the space of the skeleton root's parent (the
lowest common ancestor of the skins' joints), which is the space anim-bake
convert writes without --file-axes. Frame f is at min(f / FPS, the clip's
end). Output: the crosscheck JSON shape {"frames": {"f": {"joint": [x,y,z]}}}.
"""
import json
import math
import os
import struct
import sys

COMPONENTS = {'SCALAR': 1, 'VEC3': 3, 'VEC4': 4, 'MAT4': 16}


def load(path):
    data = open(path, 'rb').read()
    if data[:4] == b'glTF':
        jlen = struct.unpack('<I', data[12:16])[0]
        doc = json.loads(data[20:20 + jlen])
        rest = data[20 + jlen:]
        blob = rest[8:8 + struct.unpack('<I', rest[:4])[0]] if rest else b''
        buffers = [blob if 'uri' not in b else None for b in doc.get('buffers', [])]
    else:
        doc = json.loads(data)
        buffers = [None] * len(doc.get('buffers', []))
    for i, b in enumerate(doc.get('buffers', [])):
        if buffers[i] is None:
            buffers[i] = open(os.path.join(os.path.dirname(path), b['uri']), 'rb').read()
    return doc, buffers


def accessor(doc, buffers, index):
    acc = doc['accessors'][index]
    if acc['componentType'] != 5126:
        sys.exit('accessor %d is not float' % index)
    view = doc['bufferViews'][acc['bufferView']]
    n = COMPONENTS[acc['type']]
    stride = view.get('byteStride', 4 * n)
    base = view.get('byteOffset', 0) + acc.get('byteOffset', 0)
    buf = buffers[view['buffer']]
    return [struct.unpack_from('<%df' % n, buf, base + k * stride) for k in range(acc['count'])]


def slerp(a, b, u):
    d = sum(x * y for x, y in zip(a, b))
    if d < 0:
        b, d = [-x for x in b], -d
    if d > 0.9995:
        q = [x + (y - x) * u for x, y in zip(a, b)]
    else:
        th = math.acos(d)
        s = math.sin(th)
        wa, wb = math.sin((1 - u) * th) / s, math.sin(u * th) / s
        q = [wa * x + wb * y for x, y in zip(a, b)]
    n = math.sqrt(sum(x * x for x in q))
    return [x / n for x in q]


def sample(times, values, mode, path, t):
    if t <= times[0]:
        return list(values[0])
    if t >= times[-1]:
        return list(values[-1])
    k = max(i for i in range(len(times)) if times[i] <= t)
    if mode == 'STEP':
        return list(values[k])
    u = (t - times[k]) / (times[k + 1] - times[k])
    if path == 'rotation':
        return slerp(values[k], values[k + 1], u)
    return [x + (y - x) * u for x, y in zip(values[k], values[k + 1])]


def matrix(t, r, s):
    x, y, z, w = r
    rot = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
           [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
           [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    return [[rot[i][0] * s[0], rot[i][1] * s[1], rot[i][2] * s[2], t[i]] for i in range(3)] + \
        [[0, 0, 0, 1]]


def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def node_matrix(node, pose):
    if 'matrix' in node:
        m = node['matrix']
        return [[m[c * 4 + r] for c in range(4)] for r in range(4)]
    return matrix(pose.get('translation', node.get('translation', [0, 0, 0])),
                  pose.get('rotation', node.get('rotation', [0, 0, 0, 1])),
                  pose.get('scale', node.get('scale', [1, 1, 1])))


def main():
    path, clip, fps, out = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
    doc, buffers = load(path)
    nodes = doc['nodes']
    parent = {c: i for i, n in enumerate(nodes) for c in n.get('children', [])}
    anim = [a for a in doc.get('animations', []) if a.get('name') == clip]
    if len(anim) != 1:
        sys.exit('%s: %d animations are called %r' % (path, len(anim), clip))
    tracks = []
    for ch in anim[0]['channels']:
        target = ch['target']
        if target.get('path') not in ('translation', 'rotation', 'scale'):
            continue
        smp = anim[0]['samplers'][ch['sampler']]
        times = [v[0] for v in accessor(doc, buffers, smp['input'])]
        tracks.append((target['node'], target['path'], times,
                       accessor(doc, buffers, smp['output']), smp.get('interpolation', 'LINEAR')))
    end = max(tr[2][-1] for tr in tracks)
    joints = sorted({j for s in doc.get('skins', []) for j in s['joints']})

    def ancestors(i):
        chain = [i]
        while chain[-1] in parent:
            chain.append(parent[chain[-1]])
        return chain

    common = set(ancestors(joints[0]))
    for j in joints[1:]:
        common &= set(ancestors(j))
    root = min(common, key=lambda i: -len(ancestors(i)))
    frames = {}
    for f in range(int(round(end * fps)) + 1):
        t = min(f / fps, end)
        pose = {}
        for node, what, times, values, mode in tracks:
            pose.setdefault(node, {})[what] = sample(times, values, mode, what, t)
        positions = {}
        for j in joints:
            m = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
            i = j
            while True:
                m = mul(node_matrix(nodes[i], pose.get(i, {})), m)
                if i == root:
                    break
                i = parent[i]
            name = ''.join('_' if c.isspace() else c for c in nodes[j].get('name', ''))
            positions[name] = [m[0][3], m[1][3], m[2][3]]
        frames[str(f)] = positions
    json.dump({'tool': 'gltf_positions.py', 'file': path, 'clip': clip, 'frames': frames},
              open(out, 'w'))


main()
