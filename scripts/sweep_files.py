#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Files for scripts/fault_sweep.sh: a sphere in every PCD/PLY body kind and coordinate type, and
the check that a mesh came back where the shape is (a misread file - zeros, swapped bytes or
axes, a wrong type - gives a mesh elsewhere or none). The shape is an ellipsoid with a different
semi-axis and centre on each axis, so that swapped or negated axes are seen too.

  sweep_files.py sphere FILE.{pcd,ply} BODY TYPE [OFFSET]
      BODY: pcd ascii|binary|binary_compressed, ply ascii|binary_little_endian|binary_big_endian;
      TYPE: pcd F4 F8 I1 U1 I2 U2 I4 U4 I8 U8, ply char uchar short ushort int uint float double.
      A Fibonacci ellipsoid of 600 points with normals, semi-axes 100 80 60 (integers round
      them), centre (0 10 20) (unsigned types: 127 plus that) plus OFFSET on x (default 0).
      Prints "CX CY CZ".
  sweep_files.py check MESH.ply CX CY CZ
      Exit 0 when the mesh's bounding box is the ellipsoid's within 5 % of 100 (centre and size).
"""
import math
import os
import struct
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "test", "fuzz"))
from make_seeds import lzf_literals  # noqa: E402  (the LZF stream of the seeds' compressed PCDs)

N = 600
R = 100.0

PCD = {"F4": ("F", 4, "f"), "F8": ("F", 8, "d"), "I1": ("I", 1, "b"), "U1": ("U", 1, "B"),
       "I2": ("I", 2, "h"), "U2": ("U", 2, "H"), "I4": ("I", 4, "i"), "U4": ("U", 4, "I"),
       "I8": ("I", 8, "q"), "U8": ("U", 8, "Q")}
PLY = {"float": "f", "double": "d", "char": "b", "uchar": "B", "short": "h", "ushort": "H",
       "int": "i", "uint": "I"}


AXES = (100.0, 80.0, 60.0)
CENTRE = (0.0, 10.0, 20.0)


def sphere(centre, integral):
    """The ellipsoid's points and outward normals."""
    g = math.pi * (3 - math.sqrt(5))
    out = []
    for i in range(N):
        z = 1 - 2 * (i + 0.5) / N
        r = math.sqrt(1 - z * z)
        u = (r * math.cos(g * i), r * math.sin(g * i), z)
        p = [centre[k] + AXES[k] * u[k] for k in range(3)]
        n = [u[k] / AXES[k] for k in range(3)]
        length = math.sqrt(sum(c * c for c in n))
        n = [c / length for c in n]
        if integral:
            p = [round(v) for v in p]
        out.append((p, n))
    return out


def write_pcd(path, body, ctype, centre):
    t, s, code = PCD[ctype]
    pts = sphere(centre, t != "F")
    head = ("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z normal_x normal_y normal_z\nSIZE %d %d %d 4 4 4\n"
            "TYPE %s %s %s F F F\nCOUNT 1 1 1 1 1 1\nWIDTH %d\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\n"
            "DATA %s\n") % (s, s, s, t, t, t, N, N, body)
    rows = [p + list(n) for p, n in pts]
    codes = code * 3 + "fff"
    if body == "ascii":
        data = (head + "".join(" ".join(repr(v) for v in r) + "\n" for r in rows)).encode()
    elif body == "binary":
        data = head.encode() + b"".join(struct.pack("<" + codes, *r) for r in rows)
    else:  # fields one after the other, LZF
        raw = b"".join(struct.pack("<" + codes[k] * N, *[r[k] for r in rows]) for k in range(6))
        lzf = lzf_literals(raw)
        data = head.encode() + struct.pack("<II", len(lzf), len(raw)) + lzf
    with open(path, "wb") as f:
        f.write(data)


def write_ply(path, body, ctype, centre):
    pts = sphere(centre, ctype not in ("float", "double"))
    head = "ply\nformat %s 1.0\nelement vertex %d\n" % (body, N)
    head += "".join("property %s %s\n" % (ctype, a) for a in "xyz")
    head += "property float nx\nproperty float ny\nproperty float nz\nproperty uchar red\nproperty uchar green\n"
    head += "property uchar blue\nend_header\n"
    rows = [p + list(n) + [200, 10, 99] for p, n in pts]
    if body == "ascii":
        data = (head + "".join(" ".join(repr(v) for v in r) + "\n" for r in rows)).encode()
    else:
        e = "<" if body == "binary_little_endian" else ">"
        data = head.encode() + b"".join(struct.pack(e + PLY[ctype] * 3 + "fffBBB", *r) for r in rows)
    with open(path, "wb") as f:
        f.write(data)


def read_ply_vertices(path):
    """x y z of a PLY mesh written by pcl_ext (binary or ascii; float or double x y z first)."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    lines = data[:end].decode("ascii", "replace").splitlines()
    fmt = next(l.split()[1] for l in lines if l.startswith("format"))
    count, props, in_vertex = 0, [], False
    for l in lines:
        w = l.split()
        if w[:1] == ["element"]:
            in_vertex = w[1] == "vertex"
            if in_vertex:
                count = int(w[2])
        elif w[:1] == ["property"] and in_vertex:
            props.append(w[1])
    if fmt == "ascii":
        rows = data[end:].decode().split("\n")[:count]
        return [tuple(float(v) for v in r.split()[:3]) for r in rows]
    sizes = {"float": 4, "float32": 4, "double": 8, "float64": 8, "uchar": 1, "uint8": 1, "char": 1,
             "int8": 1, "short": 2, "ushort": 2, "int16": 2, "uint16": 2, "int": 4, "uint": 4,
             "int32": 4, "uint32": 4}
    codes = {"float": "f", "float32": "f", "double": "d", "float64": "d", "uchar": "B", "uint8": "B",
             "char": "b", "int8": "b", "short": "h", "int16": "h", "ushort": "H", "uint16": "H",
             "int": "i", "int32": "i", "uint": "I", "uint32": "I"}
    e = "<" if fmt == "binary_little_endian" else ">"
    rec = e + "".join(codes[p] for p in props)
    step = sum(sizes[p] for p in props)
    return [struct.unpack_from(rec, data, end + i * step)[:3] for i in range(count)]


def main():
    if sys.argv[1] == "sphere":
        path, body, ctype = sys.argv[2:5]
        offset = float(sys.argv[5]) if len(sys.argv) > 5 else 0.0
        unsigned = ctype.startswith("U") or ctype.startswith("u")
        centre = [(127.0 if unsigned else 0.0) + CENTRE[k] for k in range(3)]
        centre[0] += offset
        (write_pcd if path.endswith(".pcd") else write_ply)(path, body, ctype, centre)
        print("%r %r %r" % tuple(centre))
        return 0
    if sys.argv[1] == "check":
        path = sys.argv[2]
        cx, cy, cz = map(float, sys.argv[3:6])
        r = R
        v = read_ply_vertices(path)
        if not v:
            print("no vertices")
            return 1
        lo = [min(p[k] for p in v) for k in range(3)]
        hi = [max(p[k] for p in v) for k in range(3)]
        centre = [(lo[k] + hi[k]) / 2 for k in range(3)]
        size = [(hi[k] - lo[k]) / 2 for k in range(3)]
        err = max(max(abs(centre[k] - c) for k, c in enumerate((cx, cy, cz))),
                  max(abs(size[k] - AXES[k]) for k in range(3)))
        print("bounding box within %.2g of the ellipsoid's (%.2g %% of 100)" % (err, 100 * err / r))
        return 0 if err <= 0.05 * r else 1
    return 2


if __name__ == "__main__":
    sys.exit(main())
