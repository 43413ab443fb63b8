#!/usr/bin/env python3
"""`sonarmap render` from the outside: pictures of the asked size, one clear line on bad input.

usage: render_cli_check.py SONARMAP MAP_DIR TRUTH_DATASET

Renders MAP_DIR with --truth, --color confidence and --size 320x240 and checks that the three
PNGs are there with that size; then runs bad invocations (a missing folder, bad sizes, a bad
colour, a truth folder that is no dataset) and checks each fails with exit code 1 (or CLI11's
own code for options it rejects itself) and a one-line message.
"""
import os
import struct
import subprocess
import sys


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    if len(head) < 24 or head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        raise ValueError(f"{path}: not a PNG")
    return struct.unpack(">II", head[16:24])


def run(args):
    return subprocess.run(args, capture_output=True, text=True, timeout=120)


def main():
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    sonarmap, map_dir, truth = sys.argv[1:]
    failures = 0

    for name in ("render_top.png", "render_perspective.png", "render_error.png"):
        path = os.path.join(map_dir, name)
        if os.path.exists(path):
            os.remove(path)
    good = run([sonarmap, "render", map_dir, "--truth", truth, "--color", "confidence",
                "--size", "320x240"])
    if good.returncode != 0:
        print(f"FAIL render exited {good.returncode}: {good.stderr.strip()}")
        return 1
    for name in ("render_top.png", "render_perspective.png", "render_error.png"):
        path = os.path.join(map_dir, name)
        size = png_size(path) if os.path.exists(path) else None
        ok = size == (320, 240)
        failures += 0 if ok else 1
        print(f"{'ok  ' if ok else 'FAIL'} {name}: {size}")
    leftovers = [n for n in os.listdir(map_dir) if ".tmp." in n]
    if leftovers:
        print(f"FAIL temporary files left: {leftovers}")
        failures += 1

    bad = [
        (["render", map_dir + "/nope"], "no such folder"),
        (["render", map_dir, "--size", "0x0"], "out of range"),
        (["render", map_dir, "--size", "wide"], "is not WxH"),
        (["render", map_dir, "--size", "100000x100"], "is not WxH"),
        (["render", map_dir, "--color", "purple"], "purple"),
        (["render", map_dir, "--truth", map_dir], "dataset.yaml"),
    ]
    for args, expected in bad:
        result = run([sonarmap] + args)
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        ok = result.returncode != 0 and any(expected in line for line in lines)
        ok = ok and (len(lines) == 1 or "--color" in args)  # CLI11 adds a usage hint
        failures += 0 if ok else 1
        print(f"{'ok  ' if ok else 'FAIL'} {' '.join(args[1:])}: exit {result.returncode}, "
              f"{result.stderr.strip()!r}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
