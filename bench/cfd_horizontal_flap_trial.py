#!/usr/bin/env python3
"""Trial (docs/cfd.md, "A flap whose mesh points move only horizontally"): a 2D moving-flap
tank whose flap and mesh points move only in x. Not a generator option: the checkerboard
next to the flap was the rotating flap's.

    bench/cfd_horizontal_flap_trial.py CASE END RATE

CASE is a 2D tank written with the moving flap (`basintwin-server tank --case F14 --mesh
M150H4 --flap moving --out CASE`) on which blockMesh has run (the flap's points are read
from CASE/constant/polyMesh/points). The script rewrites it in place:
- the flap hinged at z = l with angle theta(t) lies, at every instant, on the line
  x = (z - l) tan theta; each flap point moves horizontally onto it,
  dx = (z - l) tan theta(t), dz = 0, theta from the rotating flap's own table
  (constant/paddle6DoF.dat, linear in time). The wall's surface, and its normal speed at
  every height, are the rotating flap's; only where the points sit along it differs;
- 0/pointDisplacementx (a point scalar field) replaces 0/pointDisplacement: on the flap
  `timeVaryingMappedFixedValue` from constant/boundaryData/flap/points and
  <t>/pointDisplacementx, RATE samples per second from 0 to END s, linear in time between;
  the fixed walls 0, the bed and the top next to the flap `slip`;
- constant/dynamicMeshDict: `displacementComponentLaplacian` (component x, the same
  `inverseDistance (flap)` diffusivity), so the interior points move only in x too and the
  horizontal faces never turn. v1912's solver otherwise requires a 0/pointLocation field
  (the whole mesh's points): `applyPointLocation false` turns that off.
U keeps `movingWallVelocity`. Then run `interIsoFoam` as run-tank.sh does.
"""
import math
import os
import re
import sys

NUM = r'[-0-9.eE+]+'


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    case, end, rate = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
    old = open(os.path.join(case, '0/pointDisplacement')).read()
    m = re.search(r'CofG\s+\(0 0 (' + NUM + r')\)', old)
    if not m:
        sys.exit(f'{case}/0/pointDisplacement: no CofG (0 0 l): not a 2D moving-flap tank')
    hinge = float(m.group(1))
    text = open(os.path.join(case, 'constant/polyMesh/points')).read()
    points = [tuple(map(float, p.groups()))
              for p in re.finditer(r'\((' + NUM + ') (' + NUM + ') (' + NUM + r')\)', text)]
    flap = [p for p in points if abs(p[0]) < 1e-9 and p[2] >= hinge - 1e-9]
    if not flap:
        sys.exit(f'{case}: no mesh points on x = 0 above the hinge (run blockMesh first)')
    rows = []
    for line in open(os.path.join(case, 'constant/paddle6DoF.dat')):
        r = re.match(r'\((' + NUM + r') \(\(0 0 0\) \(0 (' + NUM + r') 0\)\)\)', line.strip())
        if r:
            rows.append((float(r.group(1)), math.radians(float(r.group(2)))))
    step = rows[1][0] - rows[0][0]

    def theta(t):
        u = (t - rows[0][0]) / step
        i = max(0, min(int(u), len(rows) - 2))
        w = u - i
        return (1 - w) * rows[i][1] + w * rows[i + 1][1]

    data = os.path.join(case, 'constant/boundaryData/flap')
    os.makedirs(data, exist_ok=True)
    with open(os.path.join(data, 'points'), 'w') as f:
        f.write('%d\n(\n' % len(flap) + ''.join('(%.10g %.10g %.10g)\n' % p for p in flap) + ')\n')
    for i in range(int(math.ceil(end * rate)) + 2):
        t = i / rate
        tan = math.tan(theta(t))
        d = os.path.join(data, '%.10g' % t)
        os.makedirs(d, exist_ok=True)
        with open(os.path.join(d, 'pointDisplacementx'), 'w') as f:
            f.write('%d\n(\n' % len(flap) +
                    ''.join('%.10g\n' % ((p[2] - hinge) * tan) for p in flap) + ')\n')
    head = old[:old.index('boundaryField')]
    head = head.replace('pointVectorField', 'pointScalarField')
    head = head.replace('pointDisplacement;', 'pointDisplacementx;').replace('(0 0 0)', '0')
    field = head + '''boundaryField
{
    flap
    {
        type            timeVaryingMappedFixedValue;
        mapMethod       nearest;
        setAverage      off;
        offset          0;
        value           uniform 0;
    }
    "(flapBase|outlet|bottomFar|atmosphereFar)"
    {
        type            fixedValue;
        value           uniform 0;
    }
    "(bottom|atmosphere)"
    {
        type            slip;
    }
    frontAndBack
    {
        type            empty;
    }
}
'''
    open(os.path.join(case, '0/pointDisplacementx'), 'w').write(field)
    os.remove(os.path.join(case, '0/pointDisplacement'))
    path = os.path.join(case, 'constant/dynamicMeshDict')
    mesh = open(path).read()
    mesh = mesh.replace('motionSolver    displacementLaplacian;',
                        'motionSolver    displacementComponentLaplacian;')
    mesh = mesh.replace('displacementLaplacianCoeffs\n{\n',
                        'displacementComponentLaplacianCoeffs\n{\n    component       x;\n'
                        '    applyPointLocation false;\n')
    open(path, 'w').write(mesh)
    print(f'{case}: {len(flap)} flap points (hinge at z = {hinge} m), '
          f'{int(math.ceil(end * rate)) + 2} samples of their x displacement')


if __name__ == '__main__':
    main()
