#!/usr/bin/env python3
"""compare_trajectories.py A.tum B.tum TOLERANCE_M: same stamps, positions within tolerance."""
import sys


def read(path):
    return [[float(v) for v in line.split()] for line in open(path)
            if line.strip() and not line.startswith("#")]


a, b, tolerance = read(sys.argv[1]), read(sys.argv[2]), float(sys.argv[3])
if len(a) != len(b) or not a:
    sys.exit("%d poses against %d" % (len(a), len(b)))
worst = max(max(abs(x - y) for x, y in zip(pa[1:4], pb[1:4])) for pa, pb in zip(a, b))
stamps = max(abs(pa[0] - pb[0]) for pa, pb in zip(a, b))
print("%d poses, largest position difference %.3g m, stamps %.3g s" % (len(a), worst, stamps))
sys.exit(0 if worst <= tolerance and stamps <= 1e-9 else 1)
