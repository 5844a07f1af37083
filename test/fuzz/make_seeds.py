#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Writes the fuzzers' seed corpus test/fuzz/seeds/{pcd,ply,xyz,off}/: small valid files of every
property type and body kind the readers accept (run once by a developer; the files are committed,
so CI needs no Python). Eight points of a box with normals, values exact in every type."""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
P = [((3 if i & 1 else -2), (5 if i & 2 else -1), (7 if i & 4 else -4)) for i in range(8)]
N = [tuple((1 if c > 0 else -1) / 3 ** 0.5 for c in p) for p in P]


def out(fmt, name, data):
    d = os.path.join(HERE, "seeds", fmt)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def lzf_literals(b):
    """LZF stream of literal runs only (control byte = run length - 1, runs of at most 32)."""
    o = bytearray()
    for i in range(0, len(b), 32):
        chunk = b[i:i + 32]
        o.append(len(chunk) - 1)
        o += chunk
    return bytes(o)


PCD_TYPES = {"F4": ("F", 4, "f"), "F8": ("F", 8, "d"), "I1": ("I", 1, "b"), "U1": ("U", 1, "B"),
             "I2": ("I", 2, "h"), "U2": ("U", 2, "H"), "I4": ("I", 4, "i"), "U4": ("U", 4, "I")}


def pcd(kind, ctype, normals):
    t, s, code = PCD_TYPES[ctype]
    fields = ["x", "y", "z"] + (["normal_x", "normal_y", "normal_z"] if normals else [])
    types = [t] * 3 + (["F"] * 3 if normals else [])
    sizes = [s] * 3 + ([4] * 3 if normals else [])
    codes = [code] * 3 + (["f"] * 3 if normals else [])
    head = ("# .PCD v0.7\nVERSION 0.7\nFIELDS %s\nSIZE %s\nTYPE %s\nCOUNT %s\nWIDTH 8\nHEIGHT 1\n"
            "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 8\nDATA %s\n") % (
        " ".join(fields), " ".join(map(str, sizes)), " ".join(types), " ".join(["1"] * len(fields)), kind)
    shift = 10 if t == "U" else 0  # unsigned coordinates: the box moved to positive values
    rows = [[c + shift for c in p] + (list(n) if normals else []) for p, n in zip(P, N)]
    if kind == "ascii":
        return head + "".join(" ".join(repr(v) for v in r) + "\n" for r in rows)
    if kind == "binary":
        return head.encode() + b"".join(struct.pack("<" + "".join(codes), *r) for r in rows)
    # binary_compressed: PCL stores the fields one after another (all x, then all y, ...).
    raw = b"".join(struct.pack("<" + codes[k] * 8, *[r[k] for r in rows]) for k in range(len(fields)))
    body = lzf_literals(raw)
    return head.encode() + struct.pack("<II", len(body), len(raw)) + body


PLY_TYPES = {"float": "f", "double": "d", "char": "b", "uchar": "B", "short": "h", "ushort": "H",
             "int": "i", "uint": "I"}


def ply(fmt, ctype, normals, faces):
    head = "ply\nformat %s 1.0\ncomment seed\nelement vertex 8\n" % fmt
    head += "".join("property %s %s\n" % (ctype, a) for a in "xyz")
    if normals:
        head += "".join("property float n%s\n" % a for a in "xyz")
    head += "property uchar red\nproperty uchar green\nproperty uchar blue\n"
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    if faces:
        head += "element face 6\nproperty list uchar int vertex_indices\n"
    head += "end_header\n"
    shift = 10 if ctype.startswith("u") else 0  # unsigned coordinates: the box moved to positive values
    rows = [[c + shift for c in p] + (list(n) if normals else []) + [200, 10, 99] for p, n in zip(P, N)]
    if fmt == "ascii":
        body = "".join(" ".join(repr(v) for v in r) + "\n" for r in rows)
        if faces:
            body += "".join("4 %d %d %d %d\n" % q for q in quads)
        return head + body
    e = "<" if fmt == "binary_little_endian" else ">"
    codes = PLY_TYPES[ctype] * 3 + ("fff" if normals else "") + "BBB"
    body = b"".join(struct.pack(e + codes, *r) for r in rows)
    if faces:
        body += b"".join(struct.pack(e + "Biiii", 4, *q) for q in quads)
    return head.encode() + body


def main():
    for kind in ("ascii", "binary", "binary_compressed"):
        for ctype in PCD_TYPES:
            for normals in (False, True):
                out("pcd", "%s_%s%s.pcd" % (kind, ctype, "_n" if normals else ""), pcd(kind, ctype, normals))
    for fmt in ("ascii", "binary_little_endian", "binary_big_endian"):
        for ctype in PLY_TYPES:
            for normals in (False, True):
                out("ply", "%s_%s%s.ply" % (fmt, ctype, "_n" if normals else ""), ply(fmt, ctype, normals, False))
        out("ply", "%s_mesh.ply" % fmt, ply(fmt, "float", True, True))
    out("xyz", "xyz.xyz", "".join("%r %r %r\n" % p for p in P))
    out("xyz", "xyzn.xyz", "".join("%r %r %r %r %r %r\n" % (p + n) for p, n in zip(P, N)))
    out("xyz", "comments.xyz", "# a comment\n" + "".join("%r, %r, %r\n\n" % p for p in P))
    out("off", "box.off", "OFF\n# box\n8 6 0\n" + "".join("%d %d %d\n" % p for p in P) +
        "".join("4 %d %d %d %d\n" % q for q in [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]))
    out("off", "coff.off", "COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n3 0 1 2\n")


if __name__ == "__main__":
    main()
