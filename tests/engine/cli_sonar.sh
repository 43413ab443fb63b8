#!/usr/bin/env bash
# The `sonarmap` command line on the real recording ship_short.sonar: convert writes a dataset
# of its 6 scans (and strength images), map maps the recording directly (sonar-only: no prior,
# no depth) into a mesh, bad input exits 1 with one line, a damaged copy converts with a
# warning naming the byte offset, and listen records and maps what replay sends over loopback
# (127.0.0.1 only; every step under a timeout, the listener stops by itself).
# Usage: cli_sonar.sh SONARMAP_BINARY SHIP_SHORT_SONAR
set -euo pipefail
sonarmap="$1"
ship="$2"
work="$(mktemp -d "${TMPDIR:-/tmp}/sonarmap_cli_sonar.XXXXXX")"
listener=""
cleanup() {
    if [ -n "$listener" ]; then kill "$listener" 2>/dev/null || true; fi
    rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
lines() { wc -l <"$1" | tr -d ' '; }

# convert: 6 scans, one strength image each, the recording's geometry in dataset.yaml.
timeout 60 "$sonarmap" convert "$ship" --out "$work/ds" --quiet
[ "$(lines "$work/ds/scans/index.csv")" -eq 7 ] || fail "index.csv: not 6 scans"
[ "$(ls "$work/ds/strength" | wc -l)" -eq 6 ] || fail "not 6 strength images"
grep -q "fov_horizontal_deg: 90" "$work/ds/dataset.yaml" || fail "fov not from the recording"
grep -q "range_scale_m: 0.000762939453125" "$work/ds/dataset.yaml" || fail "scale"

# Bad input: one line, exit 1.
code=0
"$sonarmap" convert "$work/missing.sonar" --out "$work/x" >"$work/out.txt" 2>"$work/err.txt" ||
    code=$?
[ "$code" -eq 1 ] || fail "missing file: exit $code"
[ "$(lines "$work/err.txt")" -eq 1 ] || fail "missing file: not one line: $(cat "$work/err.txt")"
grep -q "missing.sonar" "$work/err.txt" || fail "the error does not name the file"
head -c 5000 /dev/urandom >"$work/noise.sonar"
code=0
"$sonarmap" convert "$work/noise.sonar" --out "$work/x" --quiet >/dev/null 2>"$work/err.txt" ||
    code=$?
[ "$code" -eq 1 ] || fail "noise: exit $code"
grep -q "no RangeImage" "$work/err.txt" || fail "noise: $(cat "$work/err.txt")"

# A damaged copy (a flipped byte in the third packet, at 29233): a warning, 5 scans kept.
python3 - "$ship" "$work/damaged.sonar" <<'PY'
import sys
b = bytearray(open(sys.argv[1], 'rb').read())
b[29233 + 100] ^= 0x55
open(sys.argv[2], 'wb').write(b)
PY
timeout 60 "$sonarmap" convert "$work/damaged.sonar" --out "$work/damaged" --quiet \
    2>"$work/err.txt"
grep -q "warning: .*byte offset 29233: RIP2 CRC-32 mismatch" "$work/err.txt" ||
    fail "no warning at 29233: $(cat "$work/err.txt")"
[ "$(lines "$work/damaged/scans/index.csv")" -eq 6 ] || fail "damaged: not 5 scans"

# map FILE.sonar: the dataset in OUT/dataset, a trajectory of 6 poses and a mesh.
timeout 300 "$sonarmap" map "$ship" --out "$work/map" --quiet --no-render >/dev/null
[ -f "$work/map/dataset/dataset.yaml" ] || fail "map: no OUT/dataset"
[ "$(grep -vc '^#' "$work/map/trajectory.tum")" -eq 6 ] || fail "map: not 6 poses"
[ -s "$work/map/mesh.ply" ] || fail "map: no mesh"
grep -q '"scan_stride": 3' "$work/map/report.json" ||
    fail "map: the volume does not fuse every 3rd scan by default: $(grep scan_stride "$work/map/report.json")"
python3 - "$work/map/mesh.ply" <<'PY' || fail "map: the mesh has no faces"
import sys
with open(sys.argv[1], 'rb') as f:
    header = f.read(1000).split(b'end_header')[0].decode()
faces = [int(l.split()[2]) for l in header.splitlines() if l.startswith('element face')]
sys.exit(0 if faces and faces[0] > 100 else 1)
PY

# listen + replay on loopback: the listener picks a free port and says which.
timeout 120 "$sonarmap" listen --udp 127.0.0.1:0 --out "$work/live" --max-scans 6 \
    --idle-timeout-s 5 --quiet --no-render >"$work/listen.txt" 2>"$work/listen_err.txt" &
listener=$!
port=""
for _ in $(seq 1 100); do
    port="$(sed -n 's/^listening on 127\.0\.0\.1:\([0-9]*\).*/\1/p' "$work/listen.txt")"
    [ -n "$port" ] && break
    sleep 0.1
done
[ -n "$port" ] || fail "listen did not say its port: $(cat "$work/listen_err.txt")"
# Another device's traffic on the port first: 30 datagrams that are no RIP packet. They are
# skipped, the first 20 named, the rest counted, and the dive after them is mapped whole.
python3 - "$port" <<'PY'
import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
for i in range(30):
    s.sendto(b'not a sonar packet %d' % i, ('127.0.0.1', int(sys.argv[1])))
PY
timeout 60 "$sonarmap" replay "$ship" --udp "127.0.0.1:$port" --rate 2 --quiet
code=0
wait "$listener" || code=$?
listener=""
[ "$code" -eq 0 ] || fail "listen exit $code: $(cat "$work/listen_err.txt")"
[ -f "$work/live/recording.sonar" ] || fail "no recording.sonar"
[ ! -e "$work/live/recording.sonar.part" ] || fail "recording.sonar.part left behind"
cmp -s "$ship" "$work/live/recording.sonar" || fail "the recording differs from what was sent"
[ "$(grep -vc '^#' "$work/live/trajectory.tum")" -eq 6 ] || fail "listen: not 6 poses"
[ -s "$work/live/mesh.ply" ] || fail "listen: no mesh"
grep -q "stopped (max scans)" "$work/listen.txt" || fail "listen: $(cat "$work/listen.txt")"
grep -q "(30 bad)" "$work/listen.txt" || fail "listen: the bad datagrams: $(cat "$work/listen.txt")"
[ "$(grep -c 'skipped: datagram of' "$work/listen_err.txt")" -eq 20 ] ||
    fail "listen: not 20 bad datagrams listed: $(cat "$work/listen_err.txt")"
grep -q "datagram 20 skipped.*further bad datagrams are counted, not listed" \
    "$work/listen_err.txt" || fail "listen: the last listed one does not say so"
echo "ok"
