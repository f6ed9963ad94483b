#!/usr/bin/env python3
"""The moving flap's checkerboard (docs/cfd.md, "The checkerboard next to the flap").

    bench/cfd_checkerboard.py CASE_DIR TIME [TIME ...]

For each written time of an OpenFOAM tank case (ascii fields, as the tank generator writes
them), prints the mean of (-1)^(i+k) u_z and of (-1)^(i+k) p_rgh over the cells next to the
flap (x < 0.6 m, 2.2 m < z < 2.9 m of the mesh at rest), i and k being the cell's column and
row in the mesh at rest: the part of the field that alternates from cell to cell in both
directions. A smooth field gives almost nothing (its alternating sums cancel); the
checkerboard gives its amplitude.

The cells' column and row come from the cell centres of the mesh at rest: CASE_DIR/0/C,
written by `postProcess -func writeCellCentres -time 0` (run here when missing; it needs
OpenFOAM and WM_PROJECT_DIR=/usr/share/openfoam for the Debian package). A case restarted
from another's fields has no 0/ directory: give the original case's with --rest DIR.
"""
import argparse
import os
import re
import subprocess
import sys

X_MAX, Z_LO, Z_HI = 0.6, 2.2, 2.9


def internal_field(path, vector):
    text = open(path).read()
    m = re.search(r'internalField\s+nonuniform\s+List<\w+>\s*\n?(\d+)\s*\n?\(', text)
    if not m:
        sys.exit(f"{path}: no nonuniform internalField")
    count, body = int(m.group(1)), text[m.end():]
    if not vector:
        return [float(v) for v in body.split(None, count)[:count]]
    out = []
    for mm in re.finditer(r'\(([^()]*)\)', body):
        out.append(tuple(float(v) for v in mm.group(1).split()))
        if len(out) == count:
            break
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('case')
    ap.add_argument('times', nargs='+')
    ap.add_argument('--rest', help='case whose 0/C holds the cell centres at rest (default: CASE)')
    a = ap.parse_args()
    rest = a.rest or a.case
    centres = os.path.join(rest, '0', 'C')
    if not os.path.exists(centres):
        env = dict(os.environ)
        env.setdefault('WM_PROJECT_DIR', '/usr/share/openfoam')
        subprocess.run(['postProcess', '-func', 'writeCellCentres', '-time', '0'], cwd=rest,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, check=True)
    c = internal_field(centres, True)
    xs = {x: i for i, x in enumerate(sorted(set(round(p[0], 4) for p in c)))}
    zs = {z: k for k, z in enumerate(sorted(set(round(p[2], 4) for p in c)))}
    sign = [(-1) ** (xs[round(p[0], 4)] + zs[round(p[2], 4)]) for p in c]
    cells = [n for n, p in enumerate(c) if p[0] < X_MAX and Z_LO < p[2] < Z_HI]
    if not cells:
        sys.exit('no cells next to the flap in the window')
    print('time [s]  checkerboard of u_z [m/s]  of p_rgh [Pa]')
    for t in a.times:
        u = internal_field(os.path.join(a.case, t, 'U'), True)
        p = internal_field(os.path.join(a.case, t, 'p_rgh'), False)
        cu = sum(sign[n] * u[n][2] for n in cells) / len(cells)
        cp = sum(sign[n] * p[n] for n in cells) / len(cells)
        print(f'{t:>8}  {cu:26.3e}  {cp:13.3e}')


if __name__ == '__main__':
    main()
