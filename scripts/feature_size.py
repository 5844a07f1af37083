#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Feature sizes of a closed ground-truth mesh (.off), in voxels of a resolution.

For every face, a ray from its centroid along the inward normal measures the local thickness
(distance to the next face hit), and along the outward normal the gap to another part of the
surface. Prints the minimum and area-weighted quantiles of both, in units of diagonal / RESOLUTION (the
solvers' voxel is longest side / RESOLUTION, a little smaller).
Parts thinner, or gaps narrower, than about a voxel cannot be resolved by a grid of that size.

usage: scripts/feature_size.py MESH.off [RESOLUTION]   (needs python3-numpy; O(faces^2): for the
       corpus meshes of up to ~20 000 faces, seconds to a minute)
"""
import sys

import numpy as np


def read_off(path):
    tokens = [t for line in open(path) for t in line.split('#')[0].split()]
    i = 1 if tokens[0] == 'OFF' else 0
    nv, nf = int(tokens[i]), int(tokens[i + 1])
    i += 3
    vertices = np.array(tokens[i:i + 3 * nv], float).reshape(nv, 3)
    i += 3 * nv
    faces = []
    for _ in range(nf):
        n = int(tokens[i])
        f = [int(x) for x in tokens[i + 1:i + 1 + n]]
        faces.extend([f[0], f[k], f[k + 1]] for k in range(1, n - 1))
        i += 1 + n
    return vertices, np.array(faces)


def ray_lengths(vertices, faces, direction_sign):
    a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    normal = np.cross(b - a, c - a)
    area = np.linalg.norm(normal, axis=1)
    normal /= area[:, None] + 1e-300
    centroid = (a + b + c) / 3
    e1, e2 = b - a, c - a
    diagonal = np.linalg.norm(vertices.max(0) - vertices.min(0))
    out = np.full(len(faces), np.inf)
    for k in range(len(faces)):  # Moller-Trumbore against every face
        d = direction_sign * normal[k]
        o = centroid[k] + 1e-7 * diagonal * d
        p = np.cross(d, e2)
        det = (e1 * p).sum(1)
        ok = np.abs(det) > 1e-20
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = o - a
        u = (s * p).sum(1) * inv
        q = np.cross(s, e1)
        v = (d * q).sum(1) * inv
        t = (e2 * q).sum(1) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-9 * diagonal)
        hit[k] = False
        if hit.any():
            out[k] = t[hit].min()
    return out / diagonal, area


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    resolution = float(sys.argv[2]) if len(sys.argv) == 3 else 256.0
    vertices, faces = read_off(sys.argv[1])
    for name, sign in (('thickness', -1.0), ('gap', 1.0)):
        length, area = ray_lengths(vertices, faces, sign)
        order = np.argsort(length)
        cumulative = np.cumsum(area[order]) / area.sum()
        row = [f"min: {length.min() * resolution:.2f}"]
        for quantile in (0.01, 0.05, 0.25, 0.5):
            value = length[order][min(len(order) - 1, np.searchsorted(cumulative, quantile))]
            row.append(f"{quantile:.0%}: {value * resolution:.2f}")
        print(f"{name:9s} (voxels at {resolution:.0f} along the diagonal), area quantiles  " + ",  ".join(row))


if __name__ == '__main__':
    main()
