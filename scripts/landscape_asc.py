#!/usr/bin/env python3
"""Writes tests/fixtures/landscape.asc: a 24 m x 24 m ESRI ASCII grid (0.25 m cells) of rolling
ground made independently of vtt's generators: a tilted plane, a sum of random-phase sine
waves of 6-24 m wavelength and Gaussian bumps of 4-8 m radius of curvature, scaled so the
steepest cell slope is about 22 degrees (mostly 5-20). Deterministic (fixed seed).

Usage: python3 scripts/landscape_asc.py [OUT]
"""
import math
import random
import sys

N, CELL = 97, 0.25  # 97 x 97 samples: 24 m square


def heights():
    rng = random.Random(20261213)
    waves = [(rng.uniform(6, 24), rng.uniform(0, math.tau), rng.uniform(0, math.tau),
              rng.uniform(0.3, 1.0)) for _ in range(8)]
    bumps = [(rng.uniform(0, 24), rng.uniform(0, 24), rng.uniform(4, 8), rng.choice([-1, 1]))
             for _ in range(10)]

    def z(x, y):
        h = 0.04 * x + 0.02 * y
        for wl, direction, phase, amp in waves:
            k = math.tau / wl
            h += amp * wl / 24 * math.sin(k * (x * math.cos(direction) + y * math.sin(direction)) + phase)
        for cx, cy, r, sign in bumps:
            # A Gaussian of height a and width s has curvature a / s^2 at its top: r = s^2 / a.
            s = 1.5
            a = s * s / r
            h += sign * a * math.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * s * s))
        return h

    grid = [[z(i * CELL, j * CELL) for i in range(N)] for j in range(N)]
    steepest = 0.0
    for j in range(N - 1):
        for i in range(N - 1):
            gx = (grid[j][i + 1] - grid[j][i]) / CELL
            gy = (grid[j + 1][i] - grid[j][i]) / CELL
            steepest = max(steepest, math.hypot(gx, gy))
    scale = math.tan(math.radians(22)) / steepest
    return [[h * scale for h in row] for row in grid]


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "tests/fixtures/landscape.asc"
    grid = heights()
    with open(out, "w") as f:
        f.write(f"ncols {N}\nnrows {N}\nxllcorner 0.0\nyllcorner 0.0\ncellsize {CELL}\nNODATA_value -9999\n")
        # ESRI rows run from north (largest y) to south.
        for row in reversed(grid):
            f.write(" ".join(f"{h:.4f}" for h in row) + "\n")


if __name__ == "__main__":
    main()
