#!/usr/bin/env python3
"""arthro joint adapt: speed and accuracy on patients of known truth, and the second patient.

Known truth: the sample's three bones (samples/elbow/truth, full resolution) placed at the
sample's poses, deformed as one arm (scaled 0.85 / 1.2 / 1.05 along X / Y / Z, bent 0.35 (y +
150)^2 / 1000 mm anteriorly and 4 sin(pi (y + 150) / 300) mm medio-laterally), each bone then
turned and moved as its own scan; the left arm is the same mirrored (Z reversed) first. The
template (samples/elbow/joint.yaml) is adapted to each RUNS times; the table gives the median
wall time, the registration residuals, and how far the carried points land from the truth.

Second patient: samples/patient2 (another model's bones), adapted once, then the passive sweep
in both models and `arthro analyze`, beside the sample's own sweep.

Usage: bench/joint_adapt.py [BUILD_DIR] [RUNS]   (default build/, 3 runs; about 2 min)
Plain Python 3, no packages.
"""
import json
import math
import os
import statistics
import struct
import subprocess
import sys
import tempfile
import time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
build = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, 'build')
runs = int(sys.argv[2]) if len(sys.argv) > 2 else 3
arthro = os.path.join(build, 'pipeline', 'arthro')
template = os.path.join(root, 'samples', 'elbow', 'joint.yaml')
BONES = ['humerus', 'ulna', 'radius']
POSITION = {'humerus': (0.0, 0.0, 0.0), 'ulna': (7.1, -289.4, -12.3), 'radius': (6.1, -290.4, -12.3)}  # joint.yaml


def rotation(axis, angle):
    n = math.sqrt(sum(c * c for c in axis))
    x, y, z = (c / n for c in axis)
    c, s, C = math.cos(angle), math.sin(angle), 1 - math.cos(angle)
    return [[c + x * x * C, x * y * C - z * s, x * z * C + y * s], [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
            [z * x * C - y * s, z * y * C + x * s, c + z * z * C]]


SCAN = {'humerus': (rotation((1, 2, -0.5), 0.7), (120, -50, 30)), 'ulna': (rotation((0.3, -1, 0.2), 1.9), (-40, 80, 10)),
        'radius': (rotation((1, 0, 1), -2.4), (5, 5, 300))}


def truth(bone, p, left):
    """Where the template's point p (bone frame, mm) is in the patient's scan of that bone."""
    x, y, z = (p[i] + POSITION[bone][i] for i in range(3))
    if left:
        z = -z
    dy = y + 150.0
    q = [0.85 * x + 0.35e-3 * dy * dy, 1.2 * y, 1.05 * z + 4.0 * math.sin(math.pi * dy / 300.0)]
    R, t = SCAN[bone]
    return [sum(R[i][k] * q[k] for k in range(3)) + t[i] for i in range(3)]


def read_stl(path):
    data = open(path, 'rb').read()
    n = struct.unpack('<I', data[80:84])[0]
    return [struct.unpack('<12f', data[84 + 50 * i:84 + 50 * i + 48])[3:] for i in range(n)]


def write_patient(folder, left):
    args = []
    for bone in BONES:
        out = bytearray(b'patient of known truth'.ljust(80, b' '))
        tris = read_stl(os.path.join(root, 'samples', 'elbow', 'truth', bone + '_truth.stl'))
        out += struct.pack('<I', len(tris))
        for t in tris:
            v = [truth(bone, t[3 * k:3 * k + 3], left) for k in range(3)]
            if left:
                v = [v[0], v[2], v[1]]
            out += struct.pack('<3f', 0, 0, 0) + b''.join(struct.pack('<3f', *c) for c in v) + b'\0\0'
        path = os.path.join(folder, bone + '.stl')
        open(path, 'wb').write(out)
        args += ['--bone', '%s=%s' % (bone, path)]
    return args


def run(args):
    subprocess.run([arthro] + args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def errors(report, left):
    on_surface, anywhere = 0.0, 0.0
    for bone in BONES:
        b = report['bones'][bone]
        R, t = b['body_frame_in_input']['rotation'], b['body_frame_in_input']['translation_mm']
        for p in b['points']:
            c = p['patient_mm']
            there = [sum(R[i][k] * c[k] for k in range(3)) + t[i] for i in range(3)]
            e = math.dist(there, truth(bone, p['template_mm'], left))
            anywhere = max(anywhere, e)
            if abs(p['off_surface_mm']) <= 2.0:
                on_surface = max(on_surface, e)
    return on_surface, anywhere


with tempfile.TemporaryDirectory() as scratch:
    print('| patient | wall s (median of %d) | residual mean / p95 / max mm (worst bone) | worst point on a surface mm | worst point anywhere mm | side |' % runs)
    print('|---|---|---|---|---|---|')
    for name, left in (('right arm', False), ('left arm', True)):
        folder = os.path.join(scratch, name.replace(' ', '_'))
        os.makedirs(folder)
        bones = write_patient(folder, left)
        walls = []
        for i in range(runs):
            start = time.monotonic()
            run(['joint', 'adapt', template] + bones + ['--out', os.path.join(folder, 'patient.yaml'), '--json', os.path.join(folder, 'adapt.json'), '-q'])
            walls.append(time.monotonic() - start)
        report = json.load(open(os.path.join(folder, 'adapt.json')))
        worst = max(BONES, key=lambda b: report['bones'][b]['residuals_mm']['template_to_patient']['p95'])
        r = report['bones'][worst]['residuals_mm']['template_to_patient']
        on, anywhere = errors(report, left)
        print('| %s | %.2f | %.3f / %.3f / %.3f (%s) | %.3f | %.3f | %s%s |' % (name, statistics.median(walls), r['mean'], r['p95'], r['max'], worst, on, anywhere,
                                                                            report['side']['patient'], ' (template mirrored)' if report['side']['mirrored'] else ''))

    folder = os.path.join(scratch, 'patient2')
    os.makedirs(folder)
    bones = []
    for bone in BONES:
        bones += ['--bone', '%s=%s' % (bone, os.path.join(root, 'samples', 'patient2', 'truth', bone + '_truth.stl'))]
    start = time.monotonic()
    run(['joint', 'adapt', template] + bones + ['--out', os.path.join(folder, 'patient2.yaml'), '--json', os.path.join(folder, 'adapt.json'), '-q'])
    wall = time.monotonic() - start
    report = json.load(open(os.path.join(folder, 'adapt.json')))
    print('\nsamples/patient2 adapted in %.2f s:\n' % wall)
    print('| bone | scale | residuals template to patient mean / p95 / max mm | patient to template mean / p95 / max mm | seat: articular gaps from the template\'s, RMS mm (carried, seated) |')
    print('|---|---|---|---|---|')
    for bone in BONES:
        b = report['bones'][bone]
        a, p = b['residuals_mm']['template_to_patient'], b['residuals_mm']['patient_to_template']
        seat = b.get('seat')
        print('| %s | %.3f | %.3f / %.3f / %.3f | %.3f / %.3f / %.3f | %s |' % (bone, b['scale'], a['mean'], a['p95'], a['max'], p['mean'], p['p95'], p['max'],
                                                                      '%.3f, %.3f' % (seat['gap_rms_mm']['carried'], seat['gap_rms_mm']['seated']) if seat else 'fixed'))
    print('\n| joint | model | ROM deg | COR range mm | axis translation mm, rotation deg | valgus-varus range deg | carrying angle deg |')
    print('|---|---|---|---|---|---|---|')
    for joint, spec in (('sample', template), ('patient2', os.path.join(folder, 'patient2.yaml'))):
        for model in ('equilibrium', 'dynamic'):
            rec = os.path.join(folder, '%s-%s' % (joint, model))
            done = subprocess.run([arthro, 'simulate', spec, '--model', model, '--out', rec, '-q'], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            if done.returncode != 0:
                print('| %s | %s | %s | | | | |' % (joint, model, done.stderr.strip().replace('\n', ' ')[:200]))
                continue
            run(['analyze', rec, '--json', rec + '.json', '--no-plots', '-q'])
            k = json.load(open(rec + '.json'))
            print('| %s | %s | %.1f to %.1f | %.1f | %.1f, %.1f | %.1f | %.1f |' % (joint, model, k['rom_deg']['extension'], k['rom_deg']['flexion'], k['cor_path_range_mm'],
                                                                              k['flexion_axis_translation_mm'], k['flexion_axis_rotation_deg'], k['valgus_varus_range_deg'],
                                                                              k['carrying_angle_deg']))
