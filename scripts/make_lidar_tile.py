#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""A synthetic airborne LiDAR tile: terrain with two buildings, RGB, no normals, far from the origin.

usage: scripts/make_lidar_tile.py OUTPUT.ply [--points N] [--seed S]

A 60 m x 60 m gently rolling ground (z = 0.6 sin(x / 9) cos(y / 11)), grass-coloured with a grey
road along y, and two flat-roofed buildings (14 x 10 x 8 m, red roof; 8 x 8 x 5 m, dark roof)
whose walls are sampled too (a scan from several flight lines). Gaussian noise of 3 cm on every
coordinate. Stored as binary little-endian PLY with double x y z at (601234.5, 5432109.75, 120)
plus the local coordinates, uchar red green blue. Same arguments -> same bytes (Python's
random.Random, its Mersenne Twister is the same everywhere).
"""
import argparse
import math
import random
import struct

ORIGIN = (601234.5, 5432109.75, 120.0)
SIZE = 60.0
BUILDINGS = [  # x0, y0, width, depth, height, roof rgb
    (8.0, 10.0, 14.0, 10.0, 8.0, (170, 50, 40)),
    (36.0, 34.0, 8.0, 8.0, 5.0, (70, 70, 80)),
]
NOISE = 0.03


def ground(x, y):
    return 0.6 * math.sin(x / 9.0) * math.cos(y / 11.0)


def inside(b, x, y):
    return b[0] <= x <= b[0] + b[2] and b[1] <= y <= b[1] + b[3]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("output")
    ap.add_argument("--points", type=int, default=60000)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    rng = random.Random(a.seed)
    pts = []
    # Area of each part: ground (minus footprints), roofs, walls; points in proportion.
    footprint = sum(b[2] * b[3] for b in BUILDINGS)
    walls = sum(2.0 * (b[2] + b[3]) * b[4] for b in BUILDINGS)
    total = SIZE * SIZE - footprint + footprint + walls
    n_ground = int(a.points * (SIZE * SIZE - footprint) / total)
    n_roof = int(a.points * footprint / total)
    n_wall = a.points - n_ground - n_roof
    while len(pts) < n_ground:
        x, y = rng.uniform(0, SIZE), rng.uniform(0, SIZE)
        if any(inside(b, x, y) for b in BUILDINGS):
            continue
        road = abs(x - 30.0) < 3.0
        g = rng.randint(-12, 12)
        c = (120 + g, 120 + g, 125 + g) if road else (60 + g, 140 + g, 50 + g)
        pts.append((x, y, ground(x, y), c))
    for b in BUILDINGS:
        share = b[2] * b[3] / footprint
        base = max(ground(x, y) for x in (b[0], b[0] + b[2]) for y in (b[1], b[1] + b[3]))
        for _ in range(int(n_roof * share)):
            x, y = rng.uniform(b[0], b[0] + b[2]), rng.uniform(b[1], b[1] + b[3])
            pts.append((x, y, base + b[4], b[5]))
        wshare = 2.0 * (b[2] + b[3]) * b[4] / walls
        perim = 2.0 * (b[2] + b[3])
        for _ in range(int(n_wall * wshare)):
            s = rng.uniform(0, perim)
            if s < b[2]:
                x, y = b[0] + s, b[1]
            elif s < b[2] + b[3]:
                x, y = b[0] + b[2], b[1] + s - b[2]
            elif s < 2 * b[2] + b[3]:
                x, y = b[0] + b[2] - (s - b[2] - b[3]), b[1] + b[3]
            else:
                x, y = b[0], b[1] + b[3] - (s - 2 * b[2] - b[3])
            z0 = ground(x, y)
            z = rng.uniform(z0, base + b[4])
            pts.append((x, y, z, (200, 195, 185)))
    with open(a.output, "wb") as f:
        f.write(("ply\nformat binary_little_endian 1.0\ncomment pcl_ext synthetic LiDAR tile (scripts/make_lidar_tile.py)\n"
                 "element vertex %d\nproperty double x\nproperty double y\nproperty double z\n"
                 "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n" % len(pts)).encode())
        for x, y, z, c in pts:
            f.write(struct.pack("<dddBBB", ORIGIN[0] + x + rng.gauss(0, NOISE), ORIGIN[1] + y + rng.gauss(0, NOISE),
                                ORIGIN[2] + z + rng.gauss(0, NOISE), *c))


if __name__ == "__main__":
    main()
