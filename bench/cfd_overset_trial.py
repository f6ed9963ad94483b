#!/usr/bin/env python3
"""Trial (docs/cfd.md, "An overset flap: trials"): the 2D tank with the flap as an overset
component for OpenFOAM v1912's overInterDyMFoam. Not a generator option: it did not run.

    bench/cfd_overset_trial.py BASE MOVING OUT [BELOW [FINE]]

BASE is a 2D tank written with the emulated flap and MOVING the same case with the moving
flap (`basintwin-server tank --case F14 --mesh M150H4 --flap emulated|moving --out ...`): the
script takes BASE's mesh lines, fields and dictionaries and MOVING's flap table
(constant/paddle6DoF.dat) and writes OUT:
- the background: the tank extended 10 dx behind the flap over the full depth (a wall `back`
  at x = -10 dx), with a notch of 2 cells (x in [-2 dx, 0]) from the bed to 2 cells below the
  hinge removed: the static wall `flapBase`;
- the component (cell zone flapZone, zoneID 1): 12 dx wide (x in [-7 dx, 5 dx]) from 5 cells
  below the hinge to the top, its outer faces an `overset` patch, the plate (x in [-2 dx, 0],
  3 cells below the hinge to 3 cells below the top) removed: the wall `flap`; the zone
  rotates rigidly about the hinge (multiSolidBodyMotionSolver, tabulated6DoFMotion);
- OUT/run.sh: blockMesh, the two cuts (topoSet, subsetMesh), topoSet, setFields,
  overInterDyMFoam (MULES: the overset solver of v1912 has no isoAdvector).
The overset interpolation is cellVolumeWeight with a fine search box (inverseDistance marked
the whole background as holes here). BELOW (default 5, trials O3 and O4) is how many cells
the component reaches below the hinge; 2 puts its bottom on the notch's top (trial O5). FINE
(default 1; 2 in trial O7) divides each of the component's cells into FINE x FINE (its graded
blocks keep their grading). O6: `oversetAdjustPhi true;` added to PIMPLE. O4's
fixed step: `foamDictionary -entry adjustTimeStep -set no system/controlDict` and deltaT.
"""
import re, sys, os, shutil
base, mov, out = sys.argv[1], sys.argv[2], sys.argv[3]
bm = open(base + '/system/blockMeshDict').read()
verts = [tuple(map(float, v)) for v in re.findall(r'\n    \(([-0-9.e+]+) [-0-9.e+]+ ([-0-9.e+]+)\)', bm)]
xs = sorted(set(v[0] for v in verts)); zs = sorted(set(v[1] for v in verts))
hexes = re.findall(r'hex \(([0-9 ]+)\) \((\d+) 1 (\d+)\) simpleGrading \(([-0-9.e+]+) 1 ([-0-9.e+]+)\)', bm)
nxb = len(xs) - 1
xcells = [int(h[1]) for h in hexes[:nxb]]; xgrad = [h[3] for h in hexes[:nxb]]
zcells = [int(hexes[k * nxb][2]) for k in range(len(zs) - 1)]; zgrad = [hexes[k * nxb][4] for k in range(len(zs) - 1)]
dx = (xs[1] - xs[0]) / xcells[0]
thick = dx
l = zs[1]; top = zs[-1]
print('x', xs, xcells, 'z', zs, zcells, 'dx', dx)
NB, TF, W = 10, 2, 5
xb = [-NB * dx] + xs; xbc = [NB] + xcells; xbg = ['1'] + xgrad
V = []
VI = {}
CUR = [0]
def vid(p):
    key = (CUR[0], round(p[0], 9), round(p[1], 9), round(p[2], 9))
    if key not in VI:
        V.append(p); VI[key] = len(V) - 1
    return VI[key]
blocks = []; patches = {k: [] for k in ['back', 'backBottom', 'flapBase', 'bottom', 'atmosphere', 'outlet', 'frontAndBack', 'oversetPatch']}
def block(x0, x1, z0, z1, nx, nz, gx, gz, zone=''):
    a = [vid((x0, 0, z0)), vid((x1, 0, z0)), vid((x1, thick, z0)), vid((x0, thick, z0)),
         vid((x0, 0, z1)), vid((x1, 0, z1)), vid((x1, thick, z1)), vid((x0, thick, z1))]
    blocks.append('    hex (%s) %s (%d 1 %d) simpleGrading (%s 1 %s)' % (' '.join(map(str, a)), zone, nx, nz, gx, gz))
    return a
def face(a, side):
    # faces of a hex by side (outward)
    f = {'xmin': (0, 4, 7, 3), 'xmax': (1, 2, 6, 5), 'zmin': (0, 3, 2, 1), 'zmax': (4, 5, 6, 7), 'ymin': (0, 1, 5, 4), 'ymax': (3, 7, 6, 2)}[side]
    return '(%s)' % ' '.join(str(a[i]) for i in f)
for k in range(len(zs) - 1):
    for i in range(len(xb) - 1):
        a = block(xb[i], xb[i + 1], zs[k], zs[k + 1], xbc[i], zcells[k], xbg[i], zgrad[k])
        patches['frontAndBack'] += [face(a, 'ymin'), face(a, 'ymax')]
        if i == 0: patches['back'].append(face(a, 'xmin'))
        if k == 0: patches['bottom'].append(face(a, 'zmin'))
        if k == len(zs) - 2: patches['atmosphere'].append(face(a, 'zmax'))
        if i == len(xb) - 2: patches['outlet'].append(face(a, 'xmax'))
# component: x from -(TF + W) dx to W dx, z from the hinge to the top, the background's z cells
cx0, cx1 = -(TF + W) * dx, W * dx
CUR[0] = 1
dzb = (zs[1] - zs[0]) / zcells[0]
NBELOW = int(sys.argv[4]) if len(sys.argv) > 4 else 5  # component cells below the hinge
FINE = int(sys.argv[5]) if len(sys.argv) > 5 else 1  # component cells per background cell (each way)
zc = [(l - NBELOW * dzb, l, NBELOW, '1')] + [(zs[k], zs[k + 1], zcells[k], zgrad[k]) for k in range(1, len(zs) - 1)]
for n, (z0, z1, nz, gz) in enumerate(zc):
    a = block(cx0, cx1, z0, z1, FINE * (2 * W + TF), FINE * nz, '1', gz, 'flapZone')
    patches['frontAndBack'] += [face(a, 'ymin'), face(a, 'ymax')]
    patches['oversetPatch'] += [face(a, 'xmin'), face(a, 'xmax')]
    if n == 0: patches['oversetPatch'].append(face(a, 'zmin'))
    if n == len(zc) - 1: patches['oversetPatch'].append(face(a, 'zmax'))
dztop = (zs[-1] - zs[-2]) / zcells[-1]
types = {'back': 'wall', 'backBottom': 'wall', 'flapBase': 'wall', 'bottom': 'wall', 'atmosphere': 'patch', 'outlet': 'patch', 'frontAndBack': 'empty', 'oversetPatch': 'overset'}
hdr = open(base + '/system/blockMeshDict').read().split('scale')[0]
s = hdr + 'scale 1;\n\nvertices\n(\n' + ''.join('    (%.10g %.10g %.10g)\n' % p for p in V) + ');\n\nblocks\n(\n' + '\n'.join(blocks) + '\n);\n\nedges ();\n\nboundary\n(\n'
for name in ['oversetPatch', 'flap', 'flapBase', 'back', 'bottom', 'atmosphere', 'outlet', 'frontAndBack']:
    s += '    %s\n    {\n        type %s;\n        faces\n        (\n' % (name, types.get(name, 'wall'))
    for f in patches.get(name, []): s += '            %s\n' % f
    s += '        );\n    }\n'
s += ');\n\nmergePatchPairs ();\n'
if os.path.exists(out): shutil.rmtree(out)
shutil.copytree(base, out)
open(out + '/system/blockMeshDict', 'w').write(s)
shutil.copy(mov + '/constant/paddle6DoF.dat', out + '/constant/paddle6DoF.dat')
shutil.rmtree(out + '/constant/boundaryData', ignore_errors=True)
# topoSet: the gauge columns and beach (from the base) plus the plate cells to remove
ts = open(base + '/system/topoSetDict').read()
plate = '''    {
        name notch;
        type cellSet;
        action new;
        source zoneToCell;
        zone flapZone;
    }
    {
        name notch;
        type cellSet;
        action invert;
    }
    {
        name notch;
        type cellSet;
        action subset;
        source boxToCell;
        box (NOTCHBOX);
    }
    {
        name plate;
        type cellSet;
        action new;
        source zoneToCell;
        zone flapZone;
    }
    {
        name plate;
        type cellSet;
        action subset;
        source boxToCell;
        box (%.10g -1 %.10g) (%.10g 1 %.10g);
    }
    {
        name keep;
        type cellSet;
        action new;
        source cellToCell;
        set plate;
    }
    {
        name keep;
        type cellSet;
        action add;
        source cellToCell;
        set notch;
    }
    {
        name keep;
        type cellSet;
        action invert;
    }
''' % (-TF * dx, l - 3 * dzb, 0.0, top - 3 * dztop)
plate = plate.replace('NOTCHBOX', '%.10g -1 -1) (%.10g 1 %.10g' % (-TF * dx, 0.0, l - 2 * dzb))
# two passes: the notch (the static wall below the hinge, patch flapBase), then the plate (flap)
notch_only = plate.split('    {\n        name plate;')[0] + '''    {
        name keep;
        type cellSet;
        action new;
        source cellToCell;
        set notch;
    }
    {
        name keep;
        type cellSet;
        action invert;
    }
'''
plate_only = '    {\n        name plate;' + plate.split('    {\n        name plate;', 1)[1]
plate_only = plate_only.replace('''    {
        name keep;
        type cellSet;
        action add;
        source cellToCell;
        set notch;
    }
''', '')
open(out + '/system/topoSetDict.notch', 'w').write(ts.split('actions')[0] + 'actions\n(\n' + notch_only + ');\n')
open(out + '/system/topoSetDict.plate', 'w').write(ts.split('actions')[0] + 'actions\n(\n' + plate_only + ');\n')
# the zoneID and fields
sf = open(base + '/system/setFieldsDict').read()
sf = sf.replace('volScalarFieldValue alpha.water 0\n', 'volScalarFieldValue alpha.water 0\n    volScalarFieldValue zoneID 0\n')
sf = sf.replace('regions\n(\n', 'regions\n(\n    zoneToCell\n    {\n        zone flapZone;\n        fieldValues\n        (\n            volScalarFieldValue zoneID 1\n        );\n    }\n')
open(out + '/system/setFieldsDict', 'w').write(sf)
H = lambda cls, obj: '/* trial */\nFoamFile\n{\n    version 2.0;\n    format ascii;\n    class %s;\n    object %s;\n}\n\n' % (cls, obj)
open(out + '/0/zoneID', 'w').write(H('volScalarField', 'zoneID') + 'dimensions [0 0 0 0 0 0 0];\ninternalField uniform 0;\nboundaryField\n{\n    oversetPatch { type overset; }\n    frontAndBack { type empty; }\n    ".*" { type zeroGradient; }\n}\n')
open(out + '/0/pointDisplacement', 'w').write(H('pointVectorField', 'pointDisplacement') + 'dimensions [0 1 0 0 0 0 0];\ninternalField uniform (0 0 0);\nboundaryField\n{\n    ".*" { type uniformFixedValue; uniformValue (0 0 0); }\n    flap { type zeroGradient; }\n    oversetPatch { patchType overset; type zeroGradient; }\n    frontAndBack { type empty; }\n}\n')
U = H('volVectorField', 'U') + '''dimensions [0 1 -1 0 0 0 0];
internalField uniform (0 0 0);
boundaryField
{
    oversetPatch { type overset; }
    flap { type movingWallVelocity; value uniform (0 0 0); }
    "(back|bottom|flapBase)" { type noSlip; }
    outlet { type waveVelocity; value uniform (0 0 0); }
    atmosphere { type pressureInletOutletVelocity; value uniform (0 0 0); }
    frontAndBack { type empty; }
}
'''
open(out + '/0/U', 'w').write(U)
open(out + '/0/p_rgh', 'w').write(H('volScalarField', 'p_rgh') + '''dimensions [1 -1 -2 0 0 0 0];
internalField uniform 0;
boundaryField
{
    oversetPatch { type overset; }
    "(flap|flapBase|back|bottom|outlet)" { type fixedFluxPressure; value uniform 0; }
    atmosphere { type totalPressure; p0 uniform 0; }
    frontAndBack { type empty; }
}
''')
open(out + '/0/alpha.water', 'w').write(H('volScalarField', 'alpha.water') + '''dimensions [0 0 0 0 0 0 0];
internalField uniform 0;
boundaryField
{
    oversetPatch { type overset; }
    "(flap|flapBase|back|bottom|outlet)" { type zeroGradient; }
    atmosphere { type inletOutlet; inletValue uniform 0; value uniform 0; }
    frontAndBack { type empty; }
}
''')
open(out + '/constant/dynamicMeshDict', 'w').write(H('dictionary', 'dynamicMeshDict') + '''dynamicFvMesh dynamicOversetFvMesh;
solver multiSolidBodyMotionSolver;
multiSolidBodyMotionSolverCoeffs
{
    flapZone
    {
        solidBodyMotionFunction tabulated6DoFMotion;
        tabulated6DoFMotionCoeffs
        {
            CofG (0 0 %.10g);
            timeDataFileName "<constant>/paddle6DoF.dat";
        }
    }
}
''' % l)
cd = open(base + '/system/controlDict').read()
cd = cd.replace('application     interIsoFoam;', 'application     overInterDyMFoam;\nlibs            (overset fvMotionSolvers);')
open(out + '/system/controlDict', 'w').write(cd)
fs = open(base + '/system/fvSchemes').read()
box = '    searchBox       (%.6g -0.1 -0.1) (%.6g %.6g %.6g);\n    searchBoxDivisions (%d 1 %d);\n' % (-NB * dx - 0.1, xs[-1] + 0.1, thick + 0.1, top + 0.1, round((xs[-1] + NB * dx) / 0.01), round(top / 0.01))
fs = fs.replace('snGradSchemes', 'oversetInterpolation\n{\n    method          cellVolumeWeight;\n' + box + '}\n\nfluxRequired\n{\n    default         no;\n    pcorr           ;\n    p_rgh           ;\n}\n\noversetInterpolationSuppressed\n{\n    grad(p_rgh);\n    surfaceIntegrate(phiHbyA);\n}\n\nsnGradSchemes')
open(out + '/system/fvSchemes', 'w').write(fs)
open(out + '/system/fvSolution', 'w').write(H('dictionary', 'fvSolution') + '''solvers
{
    "alpha.water.*"
    {
        nAlphaCorr      2;
        nAlphaSubCycles 1;
        cAlpha          1;
        MULESCorr       yes;
        nLimiterIter    5;
        solver          smoothSolver;
        smoother        symGaussSeidel;
        tolerance       1e-8;
        relTol          0;
    }
    "pcorr.*" { solver PBiCGStab; preconditioner DILU; tolerance 1e-5; relTol 0; }
    p_rgh { solver PBiCGStab; preconditioner DILU; tolerance 1e-7; relTol 0.05; maxIter 500; }
    p_rghFinal { $p_rgh; relTol 0; }
    "U.*" { solver smoothSolver; smoother symGaussSeidel; tolerance 1e-7; relTol 0; }
}
PIMPLE
{
    momentumPredictor no;
    correctPhi      no;
    nOuterCorrectors 1;
    nCorrectors     3;
    nNonOrthogonalCorrectors 0;
    ddtCorr         true;
}
relaxationFactors { equations { ".*" 1; } }
''')
open(out + '/run.sh', 'w').write('''#!/bin/sh
set -e
cd "$(dirname "$0")"
export WM_PROJECT_DIR=/usr/share/openfoam
blockMesh > log.blockMesh 2>&1
topoSet -dict system/topoSetDict.notch > log.topoSet.notch 2>&1
subsetMesh keep -patch flapBase -overwrite > log.subsetMesh.notch 2>&1
topoSet -dict system/topoSetDict.plate > log.topoSet.plate 2>&1
subsetMesh keep -patch flap -overwrite > log.subsetMesh 2>&1
topoSet > log.topoSet 2>&1
setFields > log.setFields 2>&1
overInterDyMFoam > log.overInterDyMFoam 2>&1
''')
os.chmod(out + '/run.sh', 0o755)
