#!/usr/bin/env python3
"""Trial (docs/cfd.md, "Still water on a tilted mesh"): does the tank hold still water on a
static mesh whose cells next to the flap are sheared as the moving flap shears them?

    bench/cfd_tilt_trial.py SERVER MESH DEG OUT [--end T] [--zone XEND] [--zlo Z] [--zhi Z]
                            [--shape linear|sine] [--app interIsoFoam] [--set FILE:ENTRY=VALUE]

SERVER is build/bin/basintwin-server. The script writes the F14 tank with the emulated flap
(a static mesh: `basintwin-server tank --case F14 --mesh MESH --flap emulated --out OUT`),
runs blockMesh, then moves every mesh point with x < XEND (default 1.55 m, the moving flap's
deforming zone for F14) and z > ZLO (default: the hinge, 1.5 m) horizontally by
    dx = tan(DEG) (min(z, ZHI) - ZLO) w(x),  w = 1 - x / XEND (linear) or sin(pi x / XEND),
so the wall stands at the angle DEG a flap at stroke (h - l) tan(DEG) has, and the cells
between it and x = XEND are sheared as the moving flap's are (no motion: the mesh stays so).
--zhi limits the shear to z < ZHI (above it the columns are shifted rigidly); --zlo -10
--zhi -10+s shifts the whole zone rigidly by s tan(DEG) (cells compressed, not sheared: the
control). Then topoSet, setFields and the solver from rest to --end (default 1 s), the fields
every 0.25 s; --set applies `foamDictionary -entry ENTRY -set VALUE` to FILE first (for
example system/controlDict:maxDeltaT=0.0056). A run whose time step falls below 1e-6 s is
stopped (diverged). Prints, per written time, the largest speed in the water
(alpha > 0.5) and the three largest speeds with their cells, then the time reached and the
solver's ExecutionTime. OpenFOAM needs WM_PROJECT_DIR (/usr/share/openfoam is set when
missing).
"""
import argparse
import math
import os
import re
import signal
import subprocess
import sys
import time

NUM = r'([-0-9.eE+]+)'


def internal(path, vector):
    text = open(path).read()
    m = re.search(r'internalField\s+nonuniform\s+List<\w+>\s*\n?(\d+)\s*\n?\(', text)
    n, body = int(m.group(1)), text[m.end():]
    if vector:
        return [tuple(map(float, v.split())) for v in re.findall(r'\(([^()]*)\)', body)[:n]]
    return [float(v) for v in body.split(None, n)[:n]]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('server')
    ap.add_argument('mesh')
    ap.add_argument('deg', type=float)
    ap.add_argument('out')
    ap.add_argument('--end', type=float, default=1.0)
    ap.add_argument('--zone', type=float, default=1.55)
    ap.add_argument('--zlo', type=float, default=1.5)
    ap.add_argument('--zhi', type=float, default=1e9)
    ap.add_argument('--shape', choices=['linear', 'sine'], default='linear')
    ap.add_argument('--app', default='interIsoFoam')
    ap.add_argument('--set', action='append', default=[])
    a = ap.parse_args()
    env = dict(os.environ)
    env.setdefault('WM_PROJECT_DIR', '/usr/share/openfoam')

    def run(*cmd, log):
        with open(os.path.join(a.out, log), 'w') as f:
            subprocess.run(cmd, cwd=a.out, stdout=f, stderr=subprocess.STDOUT, env=env, check=True)

    subprocess.run([a.server, 'tank', '--case', 'F14', '--mesh', a.mesh, '--ranks', '1', '--flap',
                    'emulated', '--duration', '60', '--out', a.out], check=True,
                   stdout=subprocess.DEVNULL)
    run('blockMesh', log='log.blockMesh')
    path = os.path.join(a.out, 'constant/polyMesh/points')
    tan = math.tan(math.radians(a.deg))

    def move(m):
        x, y, z = map(float, m.groups())
        if z > a.zlo and x < a.zone:
            w = 1 - x / a.zone if a.shape == 'linear' else math.sin(math.pi * x / a.zone)
            x += tan * (min(z, a.zhi) - a.zlo) * w
        return '(%.12g %.12g %.12g)' % (x, y, z)

    text = open(path).read()
    open(path, 'w').write(re.sub(r'\(' + NUM + ' ' + NUM + ' ' + NUM + r'\)', move, text))
    run('topoSet', log='log.topoSet')
    run('setFields', log='log.setFields')
    run('postProcess', '-func', 'writeCellCentres', '-time', '0', log='log.cellCentres')
    sets = ['system/controlDict:endTime=%g' % a.end, 'system/controlDict:writeInterval=0.25']
    for s in sets + a.set:
        file, entry = s.split(':', 1)
        key, value = entry.split('=', 1)
        run('foamDictionary', '-entry', key, '-set', value, file, log='log.foamDictionary')
    log = os.path.join(a.out, 'log.solver')
    with open(log, 'w') as f:
        p = subprocess.Popen([a.app], cwd=a.out, stdout=f, stderr=subprocess.STDOUT, env=env,
                             start_new_session=True)
    diverged = False
    while p.poll() is None:
        time.sleep(2)
        steps = re.findall(r'^deltaT = ' + NUM, open(log).read()[-4000:], re.M)
        if steps and float(steps[-1]) < 1e-6:
            os.killpg(p.pid, signal.SIGTERM)
            p.wait()
            diverged = True
    centres = internal(os.path.join(a.out, '0/C'), True)
    times = sorted((d for d in os.listdir(a.out) if re.fullmatch(r'[0-9.]+', d) and d != '0'),
                   key=float)
    for t in times:
        u = internal(os.path.join(a.out, t, 'U'), True)
        alpha = internal(os.path.join(a.out, t, 'alpha.water'), False)
        speed = [math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2) for v in u]
        water = max(s for s, al in zip(speed, alpha) if al > 0.5)
        top = sorted(range(len(u)), key=lambda i: -speed[i])[:3]
        cells = ', '.join('%.3f m/s at (%.3f, %.3f) alpha %.2f' %
                          (speed[i], centres[i][0], centres[i][2], alpha[i]) for i in top)
        print(f'{t:>6} s: water at most {water:.4f} m/s; {cells}')
    text = open(log).read()
    reached = re.findall(r'^Time = ' + NUM, text, re.M)
    cpu = re.findall(r'ExecutionTime = ' + NUM, text)
    print(f'{a.mesh} tilted {a.deg} deg: reached t = {reached[-1] if reached else 0} s'
          f'{" (diverged: the step fell below 1e-6 s)" if diverged else ""}, '
          f'{cpu[-1] if cpu else "?"} s of CPU')
    return 1 if diverged else 0


if __name__ == '__main__':
    sys.exit(main())
