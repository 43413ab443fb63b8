#!/usr/bin/env bash
# `sonarmap mesh`: a saved map meshed again, into each format and with other gates; bad input
# exits 1 with one line on stderr.
# Usage: cli_mesh.sh SONARMAP_BINARY
# A 2 s simulated cave (10 scans) is integrated from its ground truth. With the default gates
# `mesh` must give the run's own mesh.ply byte for byte; .obj and .stl must hold the same
# triangles; a stricter gate must keep fewer; a damaged map.vdb must be refused.
set -euo pipefail
sonarmap="$1"
work="$(mktemp -d "${TMPDIR:-/tmp}/sonarmap_cli_mesh.XXXXXX")"
trap 'rm -rf "$work"' EXIT
# fail, expect_bad_input
source "$(dirname "$0")/cli_lib.sh"
# Triangles in a mesh file, by its own header or records.
triangles() {
    case "$1" in
        *.ply) grep -a -m1 '^element face' "$1" | awk '{print $3}' ;;
        *.obj) grep -c '^f ' "$1" ;;
        *.stl) python3 -c "import struct, sys; print(struct.unpack('<I', open(sys.argv[1], 'rb').read()[80:84])[0])" "$1" ;;
    esac
}

ds="$work/ds"
"$sonarmap" simulate --scene cave_loop --seed 1 --duration-s 2 --out "$ds" --quiet >/dev/null
run="$work/run"
"$sonarmap" integrate "$ds" --poses "$ds/groundtruth.tum" --out "$run" --quiet >/dev/null
map="$run/map.vdb"
tail -c 24 "$map" | grep -q '^SONARMAP-CRC32:[0-9a-f]\{8\}$' || fail "no checksum line at the end"

"$sonarmap" mesh "$map" --out "$work/same.ply" >"$work/said.txt"
cmp -s "$run/mesh.ply" "$work/same.ply" || fail "default gates: not the run's mesh.ply"
grep -q "triangles -> $work/same.ply" "$work/said.txt" || fail "summary line: $(cat "$work/said.txt")"
n="$(triangles "$run/mesh.ply")"
[ "$n" -gt 100 ] || fail "the run's mesh has only $n triangles"
for ext in obj stl; do
    "$sonarmap" mesh "$map" --out "$work/m.$ext" --quiet >"$work/said.txt"
    [ ! -s "$work/said.txt" ] || fail "--quiet printed: $(cat "$work/said.txt")"
    [ "$(triangles "$work/m.$ext")" = "$n" ] || fail ".$ext: $(triangles "$work/m.$ext") of $n"
done
"$sonarmap" mesh "$map" --out "$work/strict.ply" --min-weight 5 --quiet
strict="$(triangles "$work/strict.ply")"
[ "$strict" -gt 0 ] && [ "$strict" -lt "$n" ] || fail "--min-weight 5 kept $strict of $n"
"$sonarmap" mesh "$map" --out "$work/ungated.ply" --no-occupancy-gate --quiet
[ "$(triangles "$work/ungated.ply")" -ge "$n" ] || fail "--no-occupancy-gate kept fewer"
# An empty result is written, but said.
"$sonarmap" mesh "$map" --out "$work/none.ply" --min-weight 1e9 --quiet 2>"$work/err.txt"
[ "$(triangles "$work/none.ply")" = "0" ] || fail "--min-weight 1e9 kept triangles"
grep -q "warning: no surface passes the gates" "$work/err.txt" || fail "empty mesh unsaid"
# Georeferencing: the sidecar with --origin; a stale one removed without.
"$sonarmap" mesh "$map" --out "$work/geo.ply" --origin=-33.85,151.21,-2.5 --quiet
python3 -c "import json, sys; assert json.load(open(sys.argv[1]))['origin']['latitude_deg'] == -33.85" \
    "$work/geo.georef.json" || fail "no sidecar with --origin"
"$sonarmap" mesh "$map" --out "$work/geo.ply" --quiet
[ ! -e "$work/geo.georef.json" ] || fail "stale sidecar kept"

# Bad input: one line, exit 1, nothing written.
expect_bad_input "unknown mesh format" mesh "$map" --out "$work/m.txt"
[ ! -e "$work/m.txt" ] || fail "a file of an unknown format was written"
expect_bad_input "no such file" mesh "$work/missing.vdb" --out "$work/m.ply"
expect_bad_input "expected a finite weight >= 0" mesh "$map" --out "$work/m.ply" --min-weight -1
expect_bad_input "expected a finite weight >= 0" mesh "$map" --out "$work/m.ply" --min-weight nan
expect_bad_input "must be finite" mesh "$map" --out "$work/m.ply" --min-log-odds inf
expect_bad_input "latitude" mesh "$map" --out "$work/m.ply" --origin 95,0,0
expect_bad_input "mesh: " mesh "$map"
head -c 2000 "$map" >"$work/cut.vdb"
expect_bad_input "cut.vdb: no sonarmap checksum at its end: the file was cut short" \
    mesh "$work/cut.vdb" --out "$work/cut.ply"
python3 -c "
import sys
b = bytearray(open(sys.argv[1], 'rb').read()); b[len(b) // 2] ^= 0x40
open(sys.argv[2], 'wb').write(b)" "$map" "$work/flipped.vdb"
expect_bad_input "flipped.vdb: damaged: the checksum" mesh "$work/flipped.vdb" --out "$work/f.ply"
[ ! -e "$work/cut.ply" ] && [ ! -e "$work/f.ply" ] || fail "a damaged map wrote a mesh"
echo "cli_mesh: ok"
