#!/usr/bin/python3
"""loop_wobble: how much of each accepted loop's error is the odometry's own local error.

A measurement tool (never a test). For a `sonarmap map` output folder of a simulated dataset:

    bench/loop_wobble.py OUT_DIR DATASET [--window W]

For each accepted loop of OUT_DIR/loops.csv it prints the loop's error against the truth (as
`sonarmap eval` scores it: T_target_query against the true relative pose of the two scans) and,
from OUT_DIR/odometry.tum (the odometry before loops), how far the odometry placed the
keyframes of each side's submap relative to that side's own keyframe:

    offset(c) = mean over k of rotvec(R_c_k(odometry) R_c_k(true)^T), in c's frame

over the target's submap (t-W .. t+W) and the query's reverse submap (q-W .. q), W the loop
closure's submap_window (default 10). A scan-to-submap match places the query against the
submap's keyframes, not against t itself, so t's offset from its neighbours enters the loop
whole; the reverse match does the same with q's. The last lines fit

    loop roll error = a offset_x(t) + b offset_x(q) + c

(x: the sonar's boresight, the roll about a tunnel's axis) by least squares and print the
residual: what is left of the loops' roll error once the odometry's local roll is taken out.
The translation spread of each submap (the keyframes' placement error relative to its anchor,
mean and worst) is printed beside every loop.

Needs python3-numpy (Debian). Reads TUM files with a header line starting with '#'.
"""
import argparse
import csv
import math
import os
import sys

import numpy as np


def quat_to_matrix(q):
    x, y, z, w = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def rotvec(R):
    """Rotation vector (rad) of a rotation matrix."""
    cos = max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0))
    angle = math.acos(cos)
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-9:
        return 0.5 * axis
    return angle / (2.0 * math.sin(angle)) * axis


def load_tum(path):
    try:
        rows = np.loadtxt(path, comments="#", ndmin=2)
    except (OSError, ValueError) as e:
        sys.exit(f"{path}: not a TUM file (t tx ty tz qx qy qz qw a line): {e}")
    if rows.shape[0] < 2 or rows.shape[1] != 8:
        sys.exit(f"{path}: at least 2 lines of 8 numbers (t tx ty tz qx qy qz qw) expected")
    if not np.all(np.isfinite(rows)):
        line = int(np.argmax(~np.all(np.isfinite(rows), axis=1)))
        sys.exit(f"{path}: pose {line + 1} is not finite")
    if np.any(np.diff(rows[:, 0]) <= 0):
        sys.exit(f"{path}: stamps must increase")
    return rows


def read_csv(path, columns):
    """The rows of a CSV file with these columns, or a clear exit."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        sys.exit(f"{path}: cannot be read: {e}")
    if not rows:
        return rows
    missing = [c for c in columns if c not in rows[0]]
    if missing:
        sys.exit(f"{path}: no column {', '.join(missing)}")
    return rows


def number(path, line, row, column):
    try:
        value = float(row[column])
    except (TypeError, ValueError):
        sys.exit(f"{path}: line {line}: {column} '{row[column]}' is not a number")
    if not math.isfinite(value):
        sys.exit(f"{path}: line {line}: {column} is not finite")
    return value


def pose_at(table, stamp, path):
    """T_world_sonar at `stamp`, interpolated (normalised linear quaternion blend)."""
    if not table[0, 0] <= stamp <= table[-1, 0]:
        sys.exit(f"{path}: no pose at {stamp:.6f} s (it spans {table[0, 0]:.6f}-{table[-1, 0]:.6f} s)")
    i = int(np.searchsorted(table[:, 0], stamp))
    i = min(max(i, 1), len(table) - 1)
    a, b = table[i - 1], table[i]
    w = (stamp - a[0]) / (b[0] - a[0])
    qa, qb = a[4:8], b[4:8]
    if np.dot(qa, qb) < 0:
        qb = -qb
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix((1 - w) * qa + w * qb)
    T[:3, 3] = (1 - w) * a[1:4] + w * b[1:4]
    return T


def relative(T_a, T_b):
    return np.linalg.inv(T_a) @ T_b


def submap_offsets(estimate, truth, c, keys):
    """Mean rotation error (deg, rotvec in c's frame) and translation error (m: mean, worst)
    of keyframes `keys` placed in keyframe c's frame by the estimate."""
    rot, trans = [], []
    for k in keys:
        if k == c or k < 0 or k >= len(estimate):
            continue
        E, G = relative(estimate[c], estimate[k]), relative(truth[c], truth[k])
        rot.append(rotvec(E[:3, :3] @ G[:3, :3].T))
        trans.append(np.linalg.norm(E[:3, 3] - G[:3, 3]))
    if not rot:
        return np.zeros(3), 0.0, 0.0
    return np.degrees(np.mean(rot, axis=0)), float(np.mean(trans)), float(np.max(trans))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("out_dir")
    parser.add_argument("dataset")
    parser.add_argument("--window", type=int, default=10)
    args = parser.parse_args()

    for path in ("loops.csv", "keyframes.csv", "odometry.tum"):
        if not os.path.isfile(os.path.join(args.out_dir, path)):
            sys.exit(f"{args.out_dir}: no {path} (a `sonarmap map` output folder expected)")
    truth_path = os.path.join(args.dataset, "groundtruth.tum")
    odometry_path = os.path.join(args.out_dir, "odometry.tum")
    keyframes_path = os.path.join(args.out_dir, "keyframes.csv")
    loops_path = os.path.join(args.out_dir, "loops.csv")
    if args.window < 1:
        sys.exit("--window must be at least 1")
    truth_table = load_tum(truth_path)
    odometry = load_tum(odometry_path)
    stamps = [number(keyframes_path, n, row, "timestamp_s")
              for n, row in enumerate(read_csv(keyframes_path, ["timestamp_s"]), start=2)]
    estimate = [pose_at(odometry, s, odometry_path) for s in stamps]
    truth = [pose_at(truth_table, s, truth_path) for s in stamps]

    roll, t_off, q_off = [], [], []
    pose_columns = ("tx", "ty", "tz", "qx", "qy", "qz", "qw")
    rows = read_csv(loops_path, ("query", "target", "accepted") + pose_columns)
    for n, row in enumerate(rows, start=2):
        if row["accepted"] != "1":
            continue
        q, t = (int(number(loops_path, n, row, c)) for c in ("query", "target"))
        if not (0 <= q < len(stamps) and 0 <= t < len(stamps)):
            sys.exit(f"{loops_path}: line {n} names a keyframe not in keyframes.csv")
        v = [number(loops_path, n, row, c) for c in pose_columns]
        if not 0.5 < np.linalg.norm(v[3:]) < 2.0:
            sys.exit(f"{loops_path}: line {n}: the quaternion is not a rotation")
        T = np.eye(4)
        T[:3, :3] = quat_to_matrix(np.array(v[3:]))
        T[:3, 3] = v[:3]
        error = relative(relative(truth[t], truth[q]), T)
        e_rot = np.degrees(rotvec(error[:3, :3]))
        e_m = float(np.linalg.norm(error[:3, 3]))
        ot, mt, wt = submap_offsets(estimate, truth, t, range(t - args.window, t + args.window + 1))
        oq, mq, wq = submap_offsets(estimate, truth, q, range(q - args.window, q + 1))
        false = e_m > 0.5 or np.linalg.norm(e_rot) > 2.0
        print(f"q{q:>5} t{t:>5}  error {e_m:.3f} m {np.linalg.norm(e_rot):.2f} deg "
              f"(roll {e_rot[0]:+.2f})  roll offset t {ot[0]:+.2f} q {oq[0]:+.2f} deg  "
              f"submap spread t {mt:.2f}/{wt:.2f} m q {mq:.2f}/{wq:.2f} m"
              f"{'  FALSE' if false else ''}")
        roll.append(e_rot[0])
        t_off.append(ot[0])
        q_off.append(oq[0])
    if len(roll) < 4:
        print(f"{len(roll)} accepted loops: too few to fit")
        return
    y = np.array(roll)
    A = np.c_[t_off, q_off, np.ones(len(y))]
    coef = np.linalg.lstsq(A, y, rcond=None)[0]
    residual = y - A @ coef
    rms = lambda v: float(np.sqrt(np.mean(np.square(v))))
    print(f"{len(y)} loops: roll error rms {rms(y):.2f} deg; roll offset rms t {rms(t_off):.2f}, "
          f"q {rms(q_off):.2f} deg")
    print(f"fit: roll error = {coef[0]:+.2f} offset(t) {coef[1]:+.2f} offset(q) {coef[2]:+.2f}; "
          f"residual rms {rms(residual):.2f} deg, worst {np.max(np.abs(residual)):.2f} deg")


if __name__ == "__main__":
    main()
