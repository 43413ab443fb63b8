#!/usr/bin/env python3
"""Mutation fuzzing of the sonarmap command line's readers (a measurement tool, not a test).

Each trial copies a small simulated dataset (or the real ship_short.sonar recording), damages
one or two of its files the way a disk, a cable or a hand edit would (a cut, flipped bytes, a
number swapped for nan / inf / 1e308 / -1, lines swapped, doubled or dropped, an empty file, a
scan image of the wrong size), then runs one command on it:

  map        sonarmap map DS --no-volume (sonar or fusion, depth on or off)
  odometry   sonarmap odometry DS (prior none or vio, depth on or off)
  integrate  sonarmap integrate DS --poses DS/groundtruth.tum --voxel-m 0.2
  sonar      sonarmap convert / map on a damaged copy of a .sonar recording
  config     sonarmap map DS --config FILE --graph-config FILE, one of the two files damaged
             (the odometry config and the pose graph's, as a run writes them)
  vdb        sonarmap mesh MAP.vdb --out FILE (.ply, .obj or .stl) on a damaged copy of the
             map.vdb an integrate of the dataset writes
  vdb_resigned
             the same, with the map's checksum line computed again after the damage: a file
             changed on purpose, which only the reading in a child process (core/isolated.hpp)
             keeps from crashing or hanging sonarmap

A trial fails when the command crashes (a signal), hangs (--timeout), exits non-zero without a
message, exits 0 with a non-finite pose in its trajectory, or, when --binary is a sanitizer
build (SANITIZE_TARGETS=sonarmap scripts/sanitize.sh; run it with ASAN_OPTIONS=abort_on_error=1),
prints a sanitizer report of its own process (a report from the child process that reads a
map.vdb, where OpenVDB's reader runs fenced off, is what that child is for). Everything else - a
clear error,
or a run that the damage does not touch (a file the mode does not read) - passes. Failing
inputs are kept under WORK for a rerun.

  scripts/fuzz_inputs.py --binary build/release/bin/sonarmap --target map --trials 300

Exits 1 if any trial failed. docs/dataset.md, "Damaged input", lists what the last runs found.
"""
import argparse
import json
import os
import random
import re
import shutil
import struct
import subprocess
import sys
import zlib

TEXT_FILES = ['dataset.yaml', 'depth.csv', 'gyro.csv', 'prior_odometry.tum',
              'groundtruth.tum', 'scans/index.csv']
TOKENS = ['nan', '.nan', 'inf', '-inf', '-1', '0', '1e308', '-1e308', '', 'x',
          '99999999999999999999', '1e-320', '-0', '3.5']


def png16(width, height):
    """A valid 16-bit grey PNG of the given size (all zero): a scan of the wrong size."""
    raw = b''.join(b'\x00' + b'\x00\x00' * width for _ in range(height))

    def chunk(kind, data):
        return (struct.pack('>I', len(data)) + kind + data +
                struct.pack('>I', zlib.crc32(kind + data) & 0xffffffff))
    header = struct.pack('>IIBBBBB', width, height, 16, 0, 0, 0, 0)
    return (b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', header) + chunk(b'IDAT', zlib.compress(raw)) +
            chunk(b'IEND', b''))


def mutate_text(rng, data):
    lines = data.split(b'\n')
    kind = rng.randrange(9)
    if kind == 0:
        return data[:rng.randrange(len(data) + 1)], 'cut'
    if kind == 1:
        b = bytearray(data)
        for _ in range(rng.randint(1, 5)):
            if b:
                b[rng.randrange(len(b))] = rng.randrange(256)
        return bytes(b), 'bytes flipped'
    if kind in (2, 3, 4):
        spans = [(m.start(), m.end()) for m in re.finditer(rb'[-+0-9.eE]+|[A-Za-z_]+', data)]
        if not spans:
            return data, 'unchanged'
        start, end = rng.choice(spans)
        token = rng.choice(TOKENS).encode()
        return data[:start] + token + data[end:], 'token %r -> %r' % (data[start:end][:20], token)
    if kind == 5 and len(lines) > 3:
        i, j = rng.randrange(1, len(lines)), rng.randrange(1, len(lines))
        lines[i], lines[j] = lines[j], lines[i]
        return b'\n'.join(lines), 'lines %d and %d swapped' % (i + 1, j + 1)
    if kind == 6 and len(lines) > 2:
        i = rng.randrange(len(lines))
        lines.insert(i, lines[i])
        return b'\n'.join(lines), 'line %d doubled' % (i + 1)
    if kind == 7 and len(lines) > 2:
        i = rng.randrange(len(lines))
        del lines[i]
        return b'\n'.join(lines), 'line %d dropped' % (i + 1)
    if kind == 8:
        return b'', 'emptied'
    return data + b'\ngarbage,,,\n', 'garbage line appended'


def mutate_bytes(rng, data):
    b = bytearray(data)
    kind = rng.randrange(5)
    if kind == 0:
        for _ in range(rng.randint(1, 50)):
            b[rng.randrange(len(b))] = rng.randrange(256)
        return bytes(b), 'bytes flipped'
    if kind == 1:
        return bytes(b[:rng.randrange(len(b))]), 'cut'
    i = rng.randrange(len(b))
    j = min(len(b), i + rng.randrange(1, 5000))
    if kind == 2:
        return bytes(b[:i] + b[j:]), 'bytes %d-%d dropped' % (i, j)
    if kind == 3:
        return bytes(b[:j] + b[i:j] + b[j:]), 'bytes %d-%d doubled' % (i, j)
    i = rng.randrange(max(1, len(b) - 8))
    for q in range(4):
        b[i + q] = rng.choice([0, 255, 0x7f, 0x80])
    return bytes(b), 'an int at %d' % i


def damage_dataset(rng, folder, scan_count):
    done = []
    for _ in range(rng.choice([1, 1, 1, 2])):
        if rng.random() < 0.8:
            name = rng.choice(TEXT_FILES)
            path = os.path.join(folder, name)
            data, how = mutate_text(rng, open(path, 'rb').read())
        else:
            name = 'scans/%06d.png' % rng.randrange(scan_count)
            path = os.path.join(folder, name)
            if rng.random() < 0.3:
                data, how = png16(10, 10), 'a 10 x 10 image'
            else:
                data, how = mutate_bytes(rng, open(path, 'rb').read())
        with open(path, 'wb') as out:
            out.write(data)
        done.append('%s: %s' % (name, how))
    return '; '.join(done)


def non_finite_pose(out):
    for name in ('trajectory.tum', 'odometry.tum'):
        path = os.path.join(out, name)
        if os.path.exists(path) and re.search(r'\b(nan|inf)\b', open(path).read(), re.I):
            return True
    return False


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--binary', default='build/release/bin/sonarmap')
    parser.add_argument('--target', choices=['map', 'odometry', 'integrate', 'sonar', 'config',
                                             'vdb', 'vdb_resigned'],
                        default='map')
    parser.add_argument('--trials', type=int, default=200)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--timeout', type=float, default=120.0, help='seconds a trial may take')
    parser.add_argument('--work', default='/tmp/sonarmap_fuzz')
    parser.add_argument('--recording', default='tests/data/ship_short.sonar')
    args = parser.parse_args()
    binary = os.path.abspath(args.binary)
    rng = random.Random(args.seed)
    os.makedirs(args.work, exist_ok=True)
    clean = os.path.join(args.work, 'clean')
    if args.target != 'sonar' and not os.path.isdir(clean):
        # 8 s of the cavern: 40 scans, every optional file, a second to map.
        subprocess.run([binary, 'simulate', '--scene', 'cavern', '--seed', '7', '--duration-s',
                        '8', '--out', clean, '--quiet'], check=True, stdout=subprocess.DEVNULL)
    configs = os.path.join(args.work, 'configs')
    if args.target == 'config' and not os.path.isdir(configs):
        # The configs a run writes: every key at its default.
        subprocess.run([binary, 'map', clean, '--out', configs, '--no-volume', '--no-render',
                        '--quiet'], check=True, stdout=subprocess.DEVNULL)
        graph = json.load(open(os.path.join(configs, 'report.json')))['config']['graph']
        with open(os.path.join(configs, 'graph.yaml'), 'w') as f:
            json.dump(graph, f, indent=2)
        shutil.copy(os.path.join(configs, 'odometry_config.yaml'),
                    os.path.join(configs, 'odometry.yaml'))
    mapped = os.path.join(args.work, 'mapped')
    if args.target.startswith('vdb') and not os.path.isdir(mapped):
        subprocess.run([binary, 'integrate', clean, '--poses',
                        os.path.join(clean, 'groundtruth.tum'), '--out', mapped, '--voxel-m',
                        '0.2', '--quiet'], check=True, stdout=subprocess.DEVNULL)
    failed = 0
    for trial in range(args.trials):
        case = os.path.join(args.work, 'case')
        out = os.path.join(args.work, 'out')
        shutil.rmtree(case, ignore_errors=True)
        shutil.rmtree(out, ignore_errors=True)
        if args.target == 'config':
            os.makedirs(case)
            damaged = rng.choice(['odometry.yaml', 'graph.yaml'])
            for name in ('odometry.yaml', 'graph.yaml'):
                data = open(os.path.join(configs, name), 'rb').read()
                if name == damaged:
                    data, how = mutate_text(rng, data)
                    how = name + ': ' + how
                with open(os.path.join(case, name), 'wb') as f:
                    f.write(data)
            command = [binary, 'map', clean, '--out', out, '--no-volume', '--no-render',
                       '--quiet', '--mode', rng.choice(['sonar', 'fusion']),
                       '--config', os.path.join(case, 'odometry.yaml'),
                       '--graph-config', os.path.join(case, 'graph.yaml')]
        elif args.target.startswith('vdb'):
            os.makedirs(case)
            source = os.path.join(case, 'map.vdb')
            data = open(os.path.join(mapped, 'map.vdb'), 'rb').read()
            if args.target == 'vdb_resigned':
                # The last line is b'SONARMAP-CRC32:xxxxxxxx\n' (24 bytes, volume/vdb_io.cpp).
                data, how = mutate_bytes(rng, data[:-24])
                data += b'SONARMAP-CRC32:%08x\n' % (zlib.crc32(data) & 0xffffffff)
                how += ', checksum recomputed'
            else:
                data, how = mutate_bytes(rng, data)
            with open(source, 'wb') as f:
                f.write(data)
            os.makedirs(out)
            command = [binary, 'mesh', source, '--quiet', '--out',
                       os.path.join(out, 'mesh' + rng.choice(['.ply', '.obj', '.stl']))]
            if rng.random() < 0.3:
                command.append('--no-occupancy-gate')
        elif args.target == 'sonar':
            os.makedirs(case)
            source = os.path.join(case, 'in.sonar')
            data, how = mutate_bytes(rng, open(args.recording, 'rb').read())
            with open(source, 'wb') as f:
                f.write(data)
            command = [binary, rng.choice(['convert', 'map']), source, '--out', out, '--quiet']
            if command[1] == 'map':
                command += ['--no-volume', '--no-render']
        else:
            shutil.copytree(clean, case, ignore=shutil.ignore_patterns('labels',
                                                                        'groundtruth_mesh.ply'))
            for name in ('labels', 'groundtruth_mesh.ply'):
                os.symlink(os.path.join(clean, name), os.path.join(case, name))
            scans = len(os.listdir(os.path.join(case, 'scans'))) - 1
            how = damage_dataset(rng, case, scans)
            if args.target == 'map':
                command = [binary, 'map', case, '--out', out, '--no-volume', '--no-render',
                           '--quiet', '--mode', rng.choice(['sonar', 'fusion']),
                           '--depth', rng.choice(['on', 'off'])]
            elif args.target == 'odometry':
                command = [binary, 'odometry', case, '--out', out, '--quiet',
                           '--prior', rng.choice(['none', 'vio']),
                           '--depth', rng.choice(['on', 'off'])]
            else:
                command = [binary, 'integrate', case, '--poses',
                           os.path.join(case, 'groundtruth.tum'), '--out', out, '--quiet',
                           '--voxel-m', '0.2']
        pid = None
        try:
            with subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE) as run:
                pid = run.pid
                try:
                    _, err = run.communicate(timeout=args.timeout)
                    code = run.returncode
                    said = err.decode(errors='replace').strip().splitlines()
                except subprocess.TimeoutExpired:
                    run.kill()
                    run.communicate()
                    code, said = None, []
        except OSError as e:
            code, said = -1, [str(e)]
        stderr_text = '\n'.join(said)
        # AddressSanitizer names the process it caught ("==PID==ERROR"). OpenVDB's reader runs in
        # a child of sonarmap (core/isolated.hpp), where a report is what the child is for: it
        # dies and sonarmap says the map is damaged. A report of sonarmap's own process, or one
        # without a process id (UBSan's "runtime error:"), is a finding.
        own_report = [m for m in re.findall(r'==(\d+)==ERROR: (?:Address|Leak)Sanitizer',
                                            stderr_text) if int(m) == pid]
        if code is None:
            verdict = 'HANG'
        elif own_report or re.search(r'runtime error:|UndefinedBehaviorSanitizer', stderr_text):
            verdict = 'SANITIZER'  # an instrumented --binary (scripts/sanitize.sh) found a bug
        elif code < 0 or code >= 128:
            verdict = 'CRASH'
        elif code != 0 and not said:
            verdict = 'SILENT'
        elif code == 0 and non_finite_pose(out):
            verdict = 'NON-FINITE POSE'
        else:
            verdict = 'ok'
        if verdict != 'ok':
            failed += 1
            shutil.copytree(case, os.path.join(args.work, 'failed_%d_%d' % (args.seed, trial)),
                            symlinks=True)
        print('%-15s exit %-4s %s | %s | %s' % (verdict, code, ' '.join(command[1:2]), how,
                                                (said[-1] if said else '')[:160]), flush=True)
    print('%d of %d trials failed' % (failed, args.trials))
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
