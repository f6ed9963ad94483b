#include "engine/cfd/tank.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <set>
#include <stdexcept>

namespace basintwin::cfd {
namespace {

// The uniform free-surface band reaches this many Hs above and below the still water level:
// the F14 group's crest (0.26 m) and trough stay inside it with a margin of a quarter of Hs.
constexpr double kBandHalfHeightHs = 1.5;
// Air above the still water level: 3 Hs, at least a fifth of the depth.
constexpr double kAirHeightHs = 3.0;
constexpr double kMinAirHeightDepth = 0.2;
// The beach mesh grows from dx to this many dx at the end wall (coarse cells damp too).
constexpr double kBeachCellGrowth = 4.0;
// Largest time step: this fraction of the peak period (and the Courant limits).
constexpr double kMaxDeltaTPeriods = 0.01;
// Forchheimer coefficients of the beach's porous zones, flap side first [1/m]: graded so that
// a wave meets a gentle rise of resistance (issue 17's measurement on this machine: reflection
// 3-7 % with such zones and the outlet's shallow-water absorption, 10-20 % without the zones;
// not measured again for this tank).
constexpr double kBeachResistance[] = {2.0, 5.4, 14.7, 40.0};
// Emulated flap: the inlet velocity is given at this rate [Hz] (linear in time in between).
constexpr double kEmulatedRateHz = 20.0;
// The y thickness of the one-cell 2D mesh [m] (tank revision 4; before it, one
// working-section cell, dx). Nothing physical depends on it (the front and back are `empty`),
// but OpenFOAM v1912's interFoam-family solvers do: on a slab one dx thick they cannot hold
// still water on cells sheared as the moving flap shears them (at M150, dx = 0.052 m, 1.5-2
// degrees diverge within steps), the moving flap's checkerboard and its divergence at M150H4
// (18.5 s for F14) come from it; on a 3 m slab the same mesh sheared by 9.5 degrees, F14's
// largest flap angle, holds (docs/cfd.md, "The 2D slab's thickness").
constexpr double kSlabThickness2d = 3.0;
// Moving flap: the mesh deforms between the flap and this many flap arms (h - l) from it; the
// bed and the top beyond are fixed for the mesh motion, so the working section, its gauge
// columns and the beach stand still (a mesh translating with the flap would carry the gauges
// back and forth with the stroke, by up to a tenth of a metre at WG9 for F14).
constexpr double kMovingZoneArms = 1.0;

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string header(std::string_view cls, std::string_view object, std::string_view location = {}) {
  std::string out =
      "/* BasinTwin numerical wave tank (docs/cfd.md); written by the tank generator. */\n"
      "FoamFile\n{\n    version     2.0;\n    format      ascii;\n    class       ";
  out += cls;
  out += ";\n";
  if (!location.empty()) {
    out += "    location    \"";
    out += location;
    out += "\";\n";
  }
  out += "    object      ";
  out += object;
  out += ";\n}\n\n";
  return out;
}

[[noreturn]] void bad(const std::string& field, double value, const std::string& allowed) {
  throw std::invalid_argument(field + " = " + num(value) + " is not allowed: " + allowed);
}

// Cells of a segment of length len whose sizes grow geometrically from `fine` at one end
// toward at most `coarse` at the other, neighbours differing by at most kMaxGrowth; returns
// the cell count and the exact end sizes (fine end first): the fewest cells that satisfy
// both limits.
constexpr double kMaxGrowth = 1.2;
struct Graded {
  int cells = 1;
  double fine = 0.0, coarse = 0.0;
};
Graded graded(double len, double fine, double coarse) {
  Graded g;
  const auto uniform = [&] {
    g.cells = std::max(1, static_cast<int>(std::lround(len / fine)));
    g.fine = g.coarse = len / g.cells;
    return g;
  };
  if (len <= fine * 1.5 || coarse <= fine * 1.05) return uniform();
  for (int n = 2; n < 100000; ++n) {
    if (n * fine >= len) return uniform();  // no growth needed any more
    // Ratio r > 1 with fine (r^n - 1) / (r - 1) = len, by bisection (increasing in r).
    double lo = 1.0, hi = 4.0;
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (lo + hi);
      const double covered = fine * (std::pow(mid, n) - 1.0) / (mid - 1.0);
      (covered < len ? lo : hi) = mid;
    }
    const double r = 0.5 * (lo + hi);
    const double last = fine * std::pow(r, n - 1);
    if (r <= kMaxGrowth && last <= coarse * (1.0 + 1e-9)) {
      g.cells = n;
      g.fine = fine;
      g.coarse = last;
      return g;
    }
  }
  return uniform();
}

void add_block(Axis& axis, double to, int cells, double first, double last) {
  axis.edges.push_back(to);
  axis.cells.push_back(cells);
  axis.first.push_back(first);
  axis.last.push_back(last);
}

double wall_height(const TankInput& in) {
  return in.depth + std::max(kAirHeightHs * in.hs, kMinAirHeightDepth * in.depth);
}

// z index of the first block above the hinge (0 when the flap is hinged at the bed).
int first_flap_block(const TankInput& in) { return in.hinge_height > 0.0 ? 1 : 0; }

std::string block_mesh_dict(const TankInput& in, const TankLayout& lay) {
  const auto& xe = lay.x.edges;
  const auto& ze = lay.z.edges;
  const int nx = static_cast<int>(xe.size());  // vertices along x
  const int nz = static_cast<int>(ze.size());
  const auto vid = [&](int i, int k, int j) { return j * nx * nz + k * nx + i; };
  std::string s = header("dictionary", "blockMeshDict");
  s += lay.dimensions == 3
           ? "// x from the flap's mean position to the end wall, y across the basin, z from the "
             "bed.\n"
           : "// x from the flap's mean position to the end wall, z from the bed; one cell in y "
             "(2D).\n";
  s += "scale 1;\n\nvertices\n(\n";
  for (int j = 0; j < 2; ++j) {
    for (int k = 0; k < nz; ++k) {
      for (int i = 0; i < nx; ++i) {
        s += "    (" + num(xe[i]) + " " + num(j * lay.width) + " " + num(ze[k]) + ")\n";
      }
    }
  }
  s += ");\n\nblocks\n(\n";
  for (int k = 0; k + 1 < nz; ++k) {
    for (int i = 0; i + 1 < nx; ++i) {
      s += "    hex (" + std::to_string(vid(i, k, 0)) + " " + std::to_string(vid(i + 1, k, 0)) +
           " " + std::to_string(vid(i + 1, k, 1)) + " " + std::to_string(vid(i, k, 1)) + " " +
           std::to_string(vid(i, k + 1, 0)) + " " + std::to_string(vid(i + 1, k + 1, 0)) + " " +
           std::to_string(vid(i + 1, k + 1, 1)) + " " + std::to_string(vid(i, k + 1, 1)) + ") (" +
           std::to_string(lay.x.cells[i]) + " " + std::to_string(lay.ny) + " " +
           std::to_string(lay.z.cells[k]) + ") simpleGrading (" +
           num(lay.x.last[i] / lay.x.first[i]) + " 1 " + num(lay.z.last[k] / lay.z.first[k]) +
           ")\n";
    }
  }
  s += ");\n\nedges ();\n\nboundary\n(\n";
  const auto xface = [&](int i, int k) {  // the face at x index i between z k and k + 1
    return "        (" + std::to_string(vid(i, k, 0)) + " " + std::to_string(vid(i, k + 1, 0)) +
           " " + std::to_string(vid(i, k + 1, 1)) + " " + std::to_string(vid(i, k, 1)) + ")\n";
  };
  const auto zface = [&](int k, int i) {
    return "        (" + std::to_string(vid(i, k, 0)) + " " + std::to_string(vid(i, k, 1)) + " " +
           std::to_string(vid(i + 1, k, 1)) + " " + std::to_string(vid(i + 1, k, 0)) + ")\n";
  };
  const int flap0 = first_flap_block(in);
  s += "    flap\n    {\n        type wall;\n        faces\n        (\n";
  for (int k = flap0; k + 1 < nz; ++k) s += xface(0, k);
  s += "        );\n    }\n";
  if (flap0 > 0) {
    s += "    flapBase\n    {\n        type wall;\n        faces\n        (\n";
    s += xface(0, 0);
    s += "        );\n    }\n";
  }
  s += "    outlet\n    {\n        type patch;\n        faces\n        (\n";
  for (int k = 0; k + 1 < nz; ++k) s += xface(nx - 1, k);
  s += "        );\n    }\n";
  // With the moving flap the first x block is the deforming zone: its bed and top are
  // `bottom` and `atmosphere` (the mesh's points slide along them), the rest `bottomFar` and
  // `atmosphereFar` (the points stay put).
  const int near_blocks = lay.moving_zone_end > 0.0 ? 1 : nx - 1;
  const auto zpatch = [&](const std::string& name, const char* type, int k, int from, int to) {
    if (from >= to) return;
    s += "    " + name + "\n    {\n        type " + type + ";\n        faces\n        (\n";
    for (int i = from; i < to; ++i) s += zface(k, i);
    s += "        );\n    }\n";
  };
  zpatch("bottom", "wall", 0, 0, near_blocks);
  zpatch("bottomFar", "wall", 0, near_blocks, nx - 1);
  zpatch("atmosphere", "patch", nz - 1, 0, near_blocks);
  zpatch("atmosphereFar", "patch", nz - 1, near_blocks, nx - 1);
  // The faces at y = 0 and y = width: the 2D slab's empty front and back, or the 3D basin's
  // side walls (`sides` along the deforming zone, where the mesh's points slide along them,
  // `sidesFar` beyond).
  const auto yfaces = [&](const std::string& name, const char* type, int from, int to) {
    if (from >= to) return;
    s += "    " + name + "\n    {\n        type " + type + ";\n        faces\n        (\n";
    for (int k = 0; k + 1 < nz; ++k) {
      for (int i = from; i < to; ++i) {
        s += "        (" + std::to_string(vid(i, k, 0)) + " " + std::to_string(vid(i, k + 1, 0)) +
             " " + std::to_string(vid(i + 1, k + 1, 0)) + " " + std::to_string(vid(i + 1, k, 0)) +
             ")\n";
        s += "        (" + std::to_string(vid(i, k, 1)) + " " + std::to_string(vid(i + 1, k, 1)) +
             " " + std::to_string(vid(i + 1, k + 1, 1)) + " " + std::to_string(vid(i, k + 1, 1)) +
             ")\n";
      }
    }
    s += "        );\n    }\n";
  };
  if (lay.dimensions == 3) {
    yfaces("sides", "wall", 0, near_blocks);
    yfaces("sidesFar", "wall", near_blocks, nx - 1);
  } else {
    yfaces("frontAndBack", "empty", 0, nx - 1);
  }
  s += ");\n\nmergePatchPairs ();\n";
  return s;
}

std::string box(double x0, double x1, double y0, double y1, double z0, double z1) {
  return "(" + num(x0) + " " + num(y0) + " " + num(z0) + ") (" + num(x1) + " " + num(y1) + " " +
         num(z1) + ")";
}

// A gauge column's indices from its zone name: "col_<i>" (2D) or "col_<i>_<j>" (3D).
std::pair<int, int> column_indices(const std::string& zone) {
  const auto sep = zone.find('_', 4);
  const int i = std::stoi(zone.substr(4, sep == std::string::npos ? std::string::npos : sep - 4));
  const int j = sep == std::string::npos ? 0 : std::stoi(zone.substr(sep + 1));
  return {i, j};
}

std::string column_name(const TankLayout& lay, int i, int j) {
  return "col_" + std::to_string(i) + (lay.dimensions == 3 ? "_" + std::to_string(j) : "");
}

std::string topo_set_dict(const TankInput& in, const TankLayout& lay) {
  std::string s = header("dictionary", "topoSetDict");
  s += "// One-column cell zones for the gauges and the beach's porous zones.\nactions\n(\n";
  const double zlo = -1.0, zhi = lay.top + 1.0;
  const double ylo = -1.0, yhi = lay.width + 1.0;
  for (const auto& zone : lay.zones) {
    const auto [i, j] = column_indices(zone);
    const double xc = (i + 0.5) * lay.dx;
    const double yc = (j + 0.5) * lay.dy;
    const double y0 = lay.dimensions == 3 ? yc - 0.25 * lay.dy : ylo;
    const double y1 = lay.dimensions == 3 ? yc + 0.25 * lay.dy : yhi;
    s += "    {\n        name " + zone +
         ";\n        type cellZoneSet;\n        action new;\n        source boxToCell;\n"
         "        box " +
         box(xc - 0.25 * lay.dx, xc + 0.25 * lay.dx, y0, y1, zlo, zhi) + ";\n    }\n";
  }
  const double x0 = in.length - in.beach_length;
  const std::size_t nb = lay.beach_resistance.size();
  for (std::size_t b = 0; b < nb; ++b) {
    const double a = x0 + in.beach_length * static_cast<double>(b) / static_cast<double>(nb);
    const double e =
        b + 1 == nb ? in.length + 1.0
                    : x0 + in.beach_length * static_cast<double>(b + 1) / static_cast<double>(nb);
    s += "    {\n        name beach" + std::to_string(b) +
         ";\n        type cellZoneSet;\n        action new;\n        source boxToCell;\n"
         "        box " +
         box(a, e, ylo, yhi, zlo, zhi) + ";\n    }\n";
  }
  s += ");\n";
  return s;
}

std::string fv_options(const TankLayout& lay) {
  std::string s = header("dictionary", "fvOptions", "constant");
  s += "// The beach: Darcy-Forchheimer resistance (d = 0, f graded) in the last beach_length.\n";
  for (std::size_t b = 0; b < lay.beach_resistance.size(); ++b) {
    const std::string f = num(lay.beach_resistance[b]);
    s += "beach" + std::to_string(b) +
         "\n{\n    type            explicitPorositySource;\n    explicitPorositySourceCoeffs\n"
         "    {\n        selectionMode   cellZone;\n        cellZone        beach" +
         std::to_string(b) +
         ";\n        type            DarcyForchheimer;\n        d   (0 0 0);\n        f   (" + f +
         " " + f + " " + f +
         ");\n        coordinateSystem\n        {\n            origin  (0 0 0);\n"
         "            e1      (1 0 0);\n            e3      (0 0 1);\n        }\n    }\n}\n";
  }
  return s;
}

std::string control_dict(const TankInput& in, const TankLayout& lay) {
  std::string s = header("dictionary", "controlDict");
  s += "application     interIsoFoam;\nstartFrom       startTime;\nstartTime       0;\n"
       "stopAt          endTime;\nendTime         " +
       num(in.duration) + ";\ndeltaT          " + num(std::min(1e-3, lay.max_delta_t)) +
       ";\nwriteControl    adjustableRunTime;\nwriteInterval   " + num(in.duration) +
       ";\npurgeWrite      0;\nwriteFormat     ascii;\nwritePrecision  8;\n"
       "writeCompression off;\ntimeFormat      general;\ntimePrecision   10;\n"
       "runTimeModifiable no;\nadjustTimeStep  yes;\nmaxCo           " +
       num(in.max_courant) + ";\nmaxAlphaCo      " + num(in.max_courant) + ";\nmaxDeltaT       " +
       num(lay.max_delta_t) +
       ";\n\n// The gauges: water fraction of each one-column zone at every time step.\n"
       "functions\n{\n";
  for (const auto& zone : lay.zones) {
    s += "    " + zone +
         "\n    {\n        type            volFieldValue;\n        libs            "
         "(\"libfieldFunctionObjects.so\");\n        log             false;\n"
         "        writeControl    timeStep;\n        writeInterval   1;\n"
         "        writeFields     false;\n        regionType      cellZone;\n        name          "
         "  " +
         zone +
         ";\n        operation       volAverage;\n        fields          (alpha.water);\n    }\n";
  }
  s += "}\n";
  return s;
}

// The gradients normal to faces without the explicit non-orthogonal correction. The mesh is
// orthogonal at rest (blockMesh hexahedra), so this changes nothing on a static mesh; the
// moving flap tilts the cells near it by up to the flap's angle, and there the corrections of
// the pressure gradient and of the gravity term (g.x grad rho, large across the free surface)
// do not balance: the imbalance accelerated the air in the first row of cells above the water
// (1.4 m/s at 11 s at M150H4 with the water at 3 cm/s; docs/cfd.md, "Stability of the moving
// flap"). Uncorrected, both terms see the same face geometry: the air there stayed at the
// static mesh's 0.1-0.2 m/s to 12 s.
std::string fv_schemes() {
  std::string s = header("dictionary", "fvSchemes");
  s += "ddtSchemes\n{\n    default         Euler;\n}\n\n"
       "gradSchemes\n{\n    default         Gauss linear;\n}\n\n"
       "divSchemes\n{\n    div(rhoPhi,U)   Gauss linearUpwind grad(U);\n"
       "    div(phi,alpha)  Gauss vanLeer;\n    div(phirb,alpha) Gauss linear;\n"
       "    div(((rho*nuEff)*dev2(T(grad(U))))) Gauss linear;\n}\n\n"
       "laplacianSchemes\n{\n    default         Gauss linear uncorrected;\n}\n\n"
       "interpolationSchemes\n{\n    default         linear;\n}\n\n"
       "snGradSchemes\n{\n    default         uncorrected;\n}\n";
  return s;
}

std::string fv_solution(const TankInput& in) {
  const bool moving = in.flap == FlapMotion::kMoving;
  std::string s = header("dictionary", "fvSolution");
  s += "solvers\n{\n    \"alpha.water.*\"\n    {\n        isoFaceTol      1e-8;\n"
       "        surfCellTol     1e-8;\n        nAlphaBounds    3;\n        snapTol         1e-12;\n"
       "        clip            true;\n        nAlphaSubCycles 1;\n        cAlpha          1;\n    "
       "}\n\n"
       "    \"pcorr.*\"\n    {\n        solver          PCG;\n        preconditioner  DIC;\n"
       "        tolerance       1e-5;\n        relTol          0;\n    }\n\n"
       "    p_rgh\n    {\n        solver          PCG;\n        preconditioner  DIC;\n"
       "        tolerance       1e-7;\n        relTol          0.05;\n    }\n\n"
       "    p_rghFinal\n    {\n        $p_rgh;\n        relTol          0;\n    }\n\n"
       "    \"U.*\"\n    {\n        solver          smoothSolver;\n        smoother        "
       "symGaussSeidel;\n"
       "        tolerance       1e-7;\n        relTol          0;\n    }\n";
  if (moving) {
    // The mesh motion's Laplace equation, solved for real each step: its normalised residual
    // is below any tolerance after one iteration (1e-15 measured), so without a minimum the
    // solver stopped there, and the displacement crept out from the flap over many steps,
    // lagging it (at 16 s of F14, +1.6 mm at 1 m from a flap at -24 mm: the cells near the
    // surface squeezed and stretched out of phase with the flap; docs/cfd.md). Eight GAMG
    // cycles give the converged field (to 1e-4 m of 300 PCG iterations).
    s += "\n    \"cellDisplacement.*\"\n    {\n        solver          GAMG;\n"
         "        smoother        GaussSeidel;\n        tolerance       1e-8;\n"
         "        relTol          0;\n        minIter         8;\n    }\n";
  }
  s +=
      "}\n\nPIMPLE\n{\n    momentumPredictor no;\n    nOuterCorrectors 1;\n    nCorrectors     3;\n"
      "    nNonOrthogonalCorrectors 0;\n";
  if (moving) s += "    correctPhi      yes;\n    moveMeshOuterCorrectors no;\n";
  s += "}\n\nrelaxationFactors\n{\n    equations\n    {\n        \".*\" 1;\n    }\n}\n";
  return s;
}

std::string u_field(const TankInput& in) {
  std::string s = header("volVectorField", "U", "0");
  s +=
      "dimensions      [0 1 -1 0 0 0 0];\n\ninternalField   uniform (0 0 0);\n\nboundaryField\n{\n";
  if (in.flap == FlapMotion::kMoving) {
    s += "    flap\n    {\n        type            movingWallVelocity;\n        value           "
         "uniform (0 0 0);\n    }\n";
  } else {
    s += "    flap\n    {\n        type            timeVaryingMappedFixedValue;\n"
         "        mapMethod       nearest;\n        offset          (0 0 0);\n"
         "        setAverage      off;\n        value           uniform (0 0 0);\n    }\n";
  }
  if (first_flap_block(in) > 0) {
    s += "    flapBase\n    {\n        type            noSlip;\n    }\n";
  }
  s += "    outlet\n    {\n        type            waveVelocity;\n        value           uniform "
       "(0 0 0);\n    }\n"
       "    \"bottom.*\"\n    {\n        type            noSlip;\n    }\n"
       "    \"atmosphere.*\"\n    {\n        type            pressureInletOutletVelocity;\n"
       "        value           uniform (0 0 0);\n    }\n";
  // The basin's side walls (3D): free slip, as the walls of a wide basin are for the waves.
  s += in.dimensions == 3 ? "    \"sides.*\"\n    {\n        type            slip;\n    }\n}\n"
                          : "    frontAndBack\n    {\n        type            empty;\n    }\n}\n";
  return s;
}

std::string p_rgh_field(const TankInput& in) {
  std::string s = header("volScalarField", "p_rgh", "0");
  s +=
      "dimensions      [1 -1 -2 0 0 0 0];\n\ninternalField   uniform 0;\n\nboundaryField\n{\n"
      "    \"(flap|flapBase|outlet|bottom.*|sides.*)\"\n    {\n        type            "
      "fixedFluxPressure;\n"
      "        value           uniform 0;\n    }\n"
      "    \"atmosphere.*\"\n    {\n        type            totalPressure;\n        p0             "
      " "
      "uniform 0;\n"
      "    }\n";
  if (in.dimensions != 3) s += "    frontAndBack\n    {\n        type            empty;\n    }\n";
  s += "}\n";
  return s;
}

std::string alpha_field(const TankInput& in) {
  std::string s = header("volScalarField", "alpha.water", "0");
  s += "dimensions      [0 0 0 0 0 0 0];\n\ninternalField   uniform 0;\n\nboundaryField\n{\n"
       "    \"(flap|flapBase|outlet|bottom.*|sides.*)\"\n    {\n        type            "
       "zeroGradient;\n    }\n"
       "    \"atmosphere.*\"\n    {\n        type            inletOutlet;\n        inletValue      "
       "uniform 0;\n"
       "        value           uniform 0;\n    }\n";
  if (in.dimensions != 3) s += "    frontAndBack\n    {\n        type            empty;\n    }\n";
  s += "}\n";
  return s;
}

std::string point_displacement(const TankInput& in) {
  std::string s = header("pointVectorField", "pointDisplacement", "0");
  s += "dimensions      [0 1 0 0 0 0 0];\n\ninternalField   uniform (0 0 0);\n\nboundaryField\n{\n";
  if (in.dimensions == 3) {
    // The snake: each of the flap's point columns rotates about the hinge by its own angle
    // atan(X_j / (h - l)) (constant/boundaryData/flap: the points and their displacement at
    // kEmulatedRateHz, linear in time in between).
    s += "    flap\n    {\n        type            timeVaryingMappedFixedValue;\n"
         "        mapMethod       nearest;\n        setAverage      off;\n"
         "        value           uniform (0 0 0);\n    }\n";
  } else {
    s += "    // The flap rotates about its hinge by atan(X / (h - l)) "
         "(constant/paddle6DoF.dat).\n"
         "    flap\n    {\n        type            solidBodyMotionDisplacement;\n"
         "        solidBodyMotionFunction tabulated6DoFMotion;\n        CofG            (0 0 " +
         num(in.hinge_height) +
         ");\n        timeDataFileName \"<constant>/paddle6DoF.dat\";\n"
         "        value           uniform (0 0 0);\n    }\n";
  }
  if (first_flap_block(in) > 0) {
    s += "    flapBase\n    {\n        type            fixedValue;\n        value           "
         "uniform (0 0 0);\n    }\n";
  }
  // Within the deforming zone the points slide along the bed and the top; beyond it, and at
  // the end wall, they stay put.
  if (in.dimensions == 3) {
    s += "    \"(outlet|bottomFar|atmosphereFar|sidesFar)\"\n    {\n        type            "
         "fixedValue;\n        value           uniform (0 0 0);\n    }\n"
         "    \"(bottom|atmosphere|sides)\"\n    {\n        type            slip;\n    }\n}\n";
  } else {
    s += "    \"(outlet|bottomFar|atmosphereFar)\"\n    {\n        type            fixedValue;\n"
         "        value           uniform (0 0 0);\n    }\n"
         "    \"(bottom|atmosphere)\"\n    {\n        type            slip;\n    }\n"
         "    frontAndBack\n    {\n        type            empty;\n    }\n}\n";
  }
  return s;
}

// A stroke series at time t, linear between samples (the first or last sample outside).
double series_at(const TankInput& in, const std::vector<double>& stroke, double t) {
  const double u = (t - in.stroke_t0) / in.stroke_dt;
  if (u <= 0.0) return stroke.front();
  const auto n = stroke.size();
  if (u >= static_cast<double>(n - 1)) return stroke.back();
  const auto i = static_cast<std::size_t>(u);
  const double w = u - static_cast<double>(i);
  return (1.0 - w) * stroke[i] + w * stroke[i + 1];
}

// The flap's speed dX/dt at t from a stroke series (central difference over a sample).
double speed_at(const TankInput& in, const std::vector<double>& stroke, double t) {
  const double h = 0.5 * in.stroke_dt;
  return (series_at(in, stroke, t + h) - series_at(in, stroke, t - h)) / (2.0 * h);
}

// The z of the flap's point rows (hinge to top) and of its face centres.
void flap_levels(const TankInput& in, const TankLayout& lay, std::vector<double>* points,
                 std::vector<double>* centres) {
  for (std::size_t k = static_cast<std::size_t>(first_flap_block(in)); k < lay.z.cells.size();
       ++k) {
    const int n = lay.z.cells[k];
    const double a = lay.z.edges[k], b = lay.z.edges[k + 1];
    const double ratio = lay.z.last[k] / lay.z.first[k];
    const double r = n > 1 ? std::pow(ratio, 1.0 / (n - 1)) : 1.0;
    double size =
        std::abs(r - 1.0) < 1e-12 ? (b - a) / n : (b - a) * (r - 1.0) / (std::pow(r, n) - 1.0);
    double z = a;
    for (int c = 0; c < n; ++c) {
      if (points && (points->empty() || std::abs(points->back() - z) > 1e-12)) points->push_back(z);
      if (centres) centres->push_back(z + 0.5 * size);
      z += size;
      size *= r;
    }
    if (points) points->push_back(b);
  }
}

// The boundary data's last sample index: samples i / kEmulatedRateHz from t = 0 to past the
// run's end.
int boundary_samples(const TankInput& in) {
  return static_cast<int>(std::ceil(in.duration / (1.0 / kEmulatedRateHz))) + 1;
}

// 3D moving flap: every point of the flap (y_j = j dy, z from the hinge to the top) and its
// displacement by the rotation of its column about the hinge, theta_j = atan(X_j / (h - l)):
// ((z - l) sin theta, 0, (z - l)(cos theta - 1)).
void snake_displacement(const TankInput& in, const TankLayout& lay, std::vector<TankFile>& files) {
  std::vector<double> zp;
  flap_levels(in, lay, &zp, nullptr);
  std::string pts = "// flap points: y along the wavemaker, z from the hinge to the top\n" +
                    std::to_string(zp.size() * static_cast<std::size_t>(lay.ny + 1)) + "\n(\n";
  for (int j = 0; j <= lay.ny; ++j) {
    for (double z : zp) pts += "(0 " + num(j * lay.dy) + " " + num(z) + ")\n";
  }
  pts += ")\n";
  files.push_back({"constant/boundaryData/flap/points", pts});
  const double arm = in.depth - in.hinge_height;
  for (int i = 0; i <= boundary_samples(in); ++i) {
    const double t = i * (1.0 / kEmulatedRateHz);
    std::string d = "// pointDisplacement at t = " + num(t) +
                    " s: each column rotated about the hinge by atan(X_j / (h - l))\n" +
                    std::to_string(zp.size() * static_cast<std::size_t>(lay.ny + 1)) + "\n(\n";
    for (int j = 0; j <= lay.ny; ++j) {
      const double theta =
          std::atan(series_at(in, in.segment_strokes[static_cast<std::size_t>(j)], t) / arm);
      const double sn = std::sin(theta), cs = std::cos(theta);
      for (double z : zp) {
        d += '(';
        d += num((z - in.hinge_height) * sn);
        d += " 0 ";
        d += num((z - in.hinge_height) * (cs - 1.0));
        d += ")\n";
      }
    }
    d += ")\n";
    files.push_back({"constant/boundaryData/flap/" + num(t) + "/pointDisplacement", d});
  }
}

std::string paddle_table(const TankInput& in) {
  std::string s =
      "// Flap rotation about its hinge, one row per time t [s]: the translation (zero) and the\n"
      "// rotation about y, theta = atan(X / (h - l)) [deg], X the paddle stroke at the still "
      "water\n"
      "// level [m]; a positive theta tips the top toward the beach.\n";
  s += std::to_string(in.stroke.size()) + "\n(\n";
  const double arm = in.depth - in.hinge_height;
  for (std::size_t i = 0; i < in.stroke.size(); ++i) {
    const double t = in.stroke_t0 + static_cast<double>(i) * in.stroke_dt;
    const double theta = std::atan(in.stroke[i] / arm) * 180.0 / std::numbers::pi;
    s += "(" + num(t) + " ((0 0 0) (0 " + num(theta) + " 0)))\n";
  }
  s += ")\n";
  return s;
}

// Emulated flap: the face centres of the flap patch and the velocity there at kEmulatedRateHz
// (3D: each face column, a segment of the snake dy wide, with the mean speed of its two edges).
void emulated_inlet(const TankInput& in, const TankLayout& lay, std::vector<TankFile>& files) {
  std::vector<double> zc;
  flap_levels(in, lay, nullptr, &zc);
  const std::size_t faces = zc.size() * static_cast<std::size_t>(lay.ny);
  std::string pts = "// flap face centres\n" + std::to_string(faces) + "\n(\n";
  for (int j = 0; j < lay.ny; ++j) {
    for (double z : zc) pts += "(0 " + num((j + 0.5) * lay.dy) + " " + num(z) + ")\n";
  }
  pts += ")\n";
  files.push_back({"constant/boundaryData/flap/points", pts});
  const double arm = in.depth - in.hinge_height;
  for (int i = 0; i <= boundary_samples(in); ++i) {
    const double t = i * (1.0 / kEmulatedRateHz);
    std::string u = "// U at t = " + num(t) + " s: dX/dt (z - l) / (h - l) above the hinge\n" +
                    std::to_string(faces) + "\n(\n";
    for (int j = 0; j < lay.ny; ++j) {
      const double speed =
          in.dimensions == 3
              ? 0.5 * (speed_at(in, in.segment_strokes[static_cast<std::size_t>(j)], t) +
                       speed_at(in, in.segment_strokes[static_cast<std::size_t>(j) + 1], t))
              : speed_at(in, in.stroke, t);
      for (double z : zc) {
        u += '(';
        u += num(speed * (z - in.hinge_height) / arm);
        u += " 0 0)\n";
      }
    }
    u += ")\n";
    files.push_back({"constant/boundaryData/flap/" + num(t) + "/U", u});
  }
}

std::string run_script(const TankInput& in, const TankLayout& lay) {
  std::string s =
      "#!/bin/sh\n"
      "# Runs this tank with OpenFOAM v1912 (Debian package openfoam), as the server does.\n"
      "# OpenFOAM needs only WM_PROJECT_DIR (do not source its etc/bashrc).\n"
      "set -e\ncd \"$(dirname \"$0\")\"\n"
      ": \"${WM_PROJECT_DIR:=/usr/share/openfoam}\"\nexport WM_PROJECT_DIR\n"
      "blockMesh > log.blockMesh 2>&1\n"
      "topoSet > log.topoSet 2>&1\n"
      "setFields > log.setFields 2>&1\n";
  if (in.ranks > 1 && !lay.solver_subdir.empty()) {
    s += "decomposePar -force > log.decomposePar 2>&1\n"
         "# From " +
         lay.solver_subdir +
         ": OpenFOAM v1912 reads the flap's point boundary data from ../constant relative to\n"
         "# the working directory in parallel (docs/cfd.md, \"The 3D tank\").\n"
         "(cd " +
         lay.solver_subdir + " && mpirun ${MPIRUN_FLAGS:---allow-run-as-root} -np " +
         std::to_string(in.ranks) +
         " interIsoFoam -parallel -case .. > ../log.interIsoFoam 2>&1)\n";
  } else if (in.ranks > 1) {
    s += "decomposePar -force > log.decomposePar 2>&1\n"
         "mpirun ${MPIRUN_FLAGS:---allow-run-as-root} -np " +
         std::to_string(in.ranks) + " interIsoFoam -parallel > log.interIsoFoam 2>&1\n";
  } else {
    s += "interIsoFoam > log.interIsoFoam 2>&1\n";
  }
  s += "# The gauge histories: postProcessing/col_*/0/volFieldValue.dat\n";
  return s;
}

// The working section's columns and cell length (the same for every dimension and flap).
int work_cells(const TankInput& in) {
  return std::max(
      1, static_cast<int>(std::lround((in.length - in.beach_length) * in.mesh.cells_per_wavelength /
                                      in.peak_wavelength)));
}

// 3D: cells across the width (the fields it reads validated by the caller).
int y_cells(const TankInput& in) {
  const double dx = (in.length - in.beach_length) / work_cells(in);
  return std::max(1, static_cast<int>(std::lround(in.width / (in.aspect * dx))));
}

}  // namespace

std::optional<MeshResolution> parse_mesh_name(std::string_view name) {
  const auto h = name.find('H');
  if (name.size() < 4 || name.front() != 'M' || h == std::string_view::npos || h < 2 ||
      h + 1 >= name.size()) {
    return std::nullopt;
  }
  MeshResolution m;
  const auto a = name.substr(1, h - 1), b = name.substr(h + 1);
  const auto ra = std::from_chars(a.data(), a.data() + a.size(), m.cells_per_wavelength);
  const auto rb = std::from_chars(b.data(), b.data() + b.size(), m.cells_per_hs);
  if (ra.ec != std::errc() || ra.ptr != a.data() + a.size() || rb.ec != std::errc() ||
      rb.ptr != b.data() + b.size()) {
    return std::nullopt;
  }
  if (m.cells_per_wavelength < kMinCellsPerWavelength ||
      m.cells_per_wavelength > kMaxCellsPerWavelength || m.cells_per_hs < kMinCellsPerHs ||
      m.cells_per_hs > kMaxCellsPerHs) {
    return std::nullopt;
  }
  return m;
}

std::string mesh_name(const MeshResolution& mesh) {
  return "M" + std::to_string(mesh.cells_per_wavelength) + "H" + std::to_string(mesh.cells_per_hs);
}

std::string_view to_string(FlapMotion motion) {
  return motion == FlapMotion::kMoving ? "moving" : "emulated";
}

int Axis::total_cells() const {
  int n = 0;
  for (int c : cells) n += c;
  return n;
}

void validate(const TankInput& in) {
  const auto finite_positive = [](const char* field, double v) {
    if (!(std::isfinite(v) && v > 0.0)) bad(field, v, "must be finite and > 0");
  };
  finite_positive("length", in.length);
  finite_positive("depth", in.depth);
  finite_positive("hs", in.hs);
  finite_positive("peak_wavelength", in.peak_wavelength);
  finite_positive("peak_period", in.peak_period);
  finite_positive("duration", in.duration);
  finite_positive("stroke_dt", in.stroke_dt);
  if (!(in.hinge_height >= 0.0 && in.hinge_height < in.depth)) {
    bad("hinge_height", in.hinge_height, "0 <= hinge_height < depth (" + num(in.depth) + " m)");
  }
  if (!(in.beach_length > 0.0 && in.beach_length < in.length)) {
    bad("beach_length", in.beach_length, "0 < beach_length < length (" + num(in.length) + " m)");
  }
  if (in.mesh.cells_per_wavelength < kMinCellsPerWavelength ||
      in.mesh.cells_per_wavelength > kMaxCellsPerWavelength) {
    bad("mesh.cells_per_wavelength", in.mesh.cells_per_wavelength,
        std::to_string(kMinCellsPerWavelength) + ".." + std::to_string(kMaxCellsPerWavelength));
  }
  if (in.mesh.cells_per_hs < kMinCellsPerHs || in.mesh.cells_per_hs > kMaxCellsPerHs) {
    bad("mesh.cells_per_hs", in.mesh.cells_per_hs,
        std::to_string(kMinCellsPerHs) + ".." + std::to_string(kMaxCellsPerHs));
  }
  if (in.ranks < 1 || in.ranks > 64) bad("ranks", in.ranks, "1..64");
  if (!(in.max_courant > 0.0 && in.max_courant <= 1.0)) {
    bad("max_courant", in.max_courant, "0 < max_courant <= 1");
  }
  if (!std::isfinite(in.stroke_t0) || in.stroke_t0 > 0.0) {
    bad("stroke_t0", in.stroke_t0, "finite and <= 0 s: the stroke must cover the run from t = 0");
  }
  if (in.stroke.size() < 2)
    bad("stroke", static_cast<double>(in.stroke.size()), "at least 2 samples");
  const double end = in.stroke_t0 + static_cast<double>(in.stroke.size() - 1) * in.stroke_dt;
  if (end < in.duration * (1.0 - 1e-9)) {
    bad("stroke", end,
        "the stroke's last sample time must reach the duration (" + num(in.duration) + " s)");
  }
  for (std::size_t i = 0; i < in.stroke.size(); ++i) {
    if (!std::isfinite(in.stroke[i]) || std::abs(in.stroke[i]) >= in.depth - in.hinge_height) {
      bad("stroke[" + std::to_string(i) + "]", in.stroke[i],
          "finite and |X| < h - l (" + num(in.depth - in.hinge_height) + " m)");
    }
  }
  for (std::size_t g = 0; g < in.gauges.size(); ++g) {
    if (!std::isfinite(in.gauges[g].x))
      bad("gauges[" + std::to_string(g) + "].x", in.gauges[g].x, "finite");
  }
  if (in.dimensions != 2 && in.dimensions != 3) {
    bad("dimensions", in.dimensions, "2 (a flume one cell thick) or 3 (the basin's width)");
  }
  if (in.dimensions != 3) return;
  finite_positive("width", in.width);
  if (!(in.aspect >= kMinAspect && in.aspect <= kMaxAspect)) {
    bad("aspect", in.aspect, num(kMinAspect) + " <= aspect (dy / dx) <= " + num(kMaxAspect));
  }
  const int ny = y_cells(in);
  if (in.segment_strokes.size() != static_cast<std::size_t>(ny) + 1) {
    bad("segment_strokes", static_cast<double>(in.segment_strokes.size()),
        "one stroke series per point column of the flap: ny + 1 = " + std::to_string(ny + 1));
  }
  for (std::size_t j = 0; j < in.segment_strokes.size(); ++j) {
    const auto& x = in.segment_strokes[j];
    if (x.size() != in.stroke.size()) {
      bad("segment_strokes[" + std::to_string(j) + "]", static_cast<double>(x.size()),
          "as many samples as stroke (" + std::to_string(in.stroke.size()) + ")");
    }
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (!std::isfinite(x[i]) || std::abs(x[i]) >= in.depth - in.hinge_height) {
        bad("segment_strokes[" + std::to_string(j) + "][" + std::to_string(i) + "]", x[i],
            "finite and |X| < h - l (" + num(in.depth - in.hinge_height) + " m)");
      }
    }
  }
  for (std::size_t g = 0; g < in.gauges.size(); ++g) {
    const double y = in.gauges[g].y;
    if (!(std::isfinite(y) && y >= 0.0 && y <= in.width)) {
      bad("gauges[" + std::to_string(g) + "].y (" + in.gauges[g].name + ")", y,
          "inside the basin: 0 <= y <= width (" + num(in.width) + " m)");
    }
  }
}

int tank_y_cells(const TankInput& in) {
  if (in.dimensions != 3) return 1;
  // The fields it reads (validate checks the rest).
  for (const auto& [field, v] : {std::pair<const char*, double>{"length", in.length},
                                 {"beach_length", in.beach_length},
                                 {"peak_wavelength", in.peak_wavelength},
                                 {"width", in.width}}) {
    if (!(std::isfinite(v) && v > 0.0)) bad(field, v, "must be finite and > 0");
  }
  if (!(in.beach_length < in.length)) {
    bad("beach_length", in.beach_length, "0 < beach_length < length (" + num(in.length) + " m)");
  }
  if (!(in.aspect >= kMinAspect && in.aspect <= kMaxAspect)) {
    bad("aspect", in.aspect, num(kMinAspect) + " <= aspect (dy / dx) <= " + num(kMaxAspect));
  }
  if (in.mesh.cells_per_wavelength < kMinCellsPerWavelength ||
      in.mesh.cells_per_wavelength > kMaxCellsPerWavelength) {
    bad("mesh.cells_per_wavelength", in.mesh.cells_per_wavelength,
        std::to_string(kMinCellsPerWavelength) + ".." + std::to_string(kMaxCellsPerWavelength));
  }
  return y_cells(in);
}

void taper_start(std::vector<double>& stroke, double t0, double dt, double taper) {
  if (!(std::isfinite(dt) && dt > 0.0)) bad("stroke_dt", dt, "finite and > 0");
  if (!(std::isfinite(taper) && taper >= 0.0)) bad("taper", taper, "finite and >= 0 s");
  if (!std::isfinite(t0)) bad("stroke_t0", t0, "finite");
  for (std::size_t i = 0; i < stroke.size(); ++i) {
    const double t = t0 + static_cast<double>(i) * dt;
    if (t >= taper) break;
    stroke[i] *= t <= 0.0 ? 0.0 : 0.5 * (1.0 - std::cos(std::numbers::pi * t / taper));
  }
}

TankLayout tank_layout(const TankInput& in) {
  validate(in);
  TankLayout lay;
  const double x_beach = in.length - in.beach_length;
  const int nx_work = work_cells(in);
  lay.dx = x_beach / nx_work;
  lay.dimensions = in.dimensions;
  if (in.dimensions == 3) {
    lay.ny = y_cells(in);
    lay.width = in.width;
    lay.dy = in.width / lay.ny;
  } else {
    lay.ny = 1;
    lay.width = kSlabThickness2d;
    lay.dy = lay.width;
  }
  lay.x.edges.push_back(0.0);
  if (in.flap == FlapMotion::kMoving) {
    const int n_zone = std::clamp(
        static_cast<int>(std::lround(kMovingZoneArms * (in.depth - in.hinge_height) / lay.dx)), 1,
        nx_work - 1);
    lay.moving_zone_end = n_zone * lay.dx;
    add_block(lay.x, lay.moving_zone_end, n_zone, lay.dx, lay.dx);
    add_block(lay.x, x_beach, nx_work - n_zone, lay.dx, lay.dx);
  } else {
    add_block(lay.x, x_beach, nx_work, lay.dx, lay.dx);
  }
  const Graded beach = graded(in.beach_length, lay.dx, kBeachCellGrowth * lay.dx);
  add_block(lay.x, in.length, beach.cells, beach.fine, beach.coarse);

  lay.dz = in.hs / in.mesh.cells_per_hs;
  const int n_half = static_cast<int>(std::ceil(kBandHalfHeightHs * in.mesh.cells_per_hs));
  lay.band_half_height = n_half * lay.dz;
  lay.top = wall_height(in);
  lay.depth = in.depth;
  const double band_lo = in.depth - lay.band_half_height;
  const double band_hi = in.depth + lay.band_half_height;
  if (band_lo <= in.hinge_height + lay.dz || band_hi >= lay.top) {
    throw std::invalid_argument("hs = " + num(in.hs) + " m is not allowed with depth " +
                                num(in.depth) + " m and hinge " + num(in.hinge_height) +
                                " m: the tank's free-surface band (+/- " +
                                num(lay.band_half_height) + " m) must lie above the hinge");
  }
  const double coarse = std::max(lay.dx, lay.dz);
  lay.z.edges.push_back(0.0);
  if (in.hinge_height > 0.0) {
    // Bed to hinge: the size at the hinge continues the segment above (coarse), uniform.
    const Graded g = graded(in.hinge_height, coarse, coarse);
    add_block(lay.z, in.hinge_height, g.cells, g.fine, g.coarse);
  }
  const Graded below = graded(band_lo - in.hinge_height, lay.dz, coarse);
  add_block(lay.z, band_lo, below.cells, below.coarse, below.fine);  // fine end at the top
  add_block(lay.z, in.depth, n_half, lay.dz, lay.dz);
  add_block(lay.z, band_hi, n_half, lay.dz, lay.dz);
  const Graded above = graded(lay.top - band_hi, lay.dz, coarse);
  add_block(lay.z, lay.top, above.cells, above.fine, above.coarse);

  lay.cells = lay.x.total_cells() * lay.ny * lay.z.total_cells();
  lay.max_delta_t = kMaxDeltaTPeriods * in.peak_period;
  lay.beach_resistance.assign(std::begin(kBeachResistance), std::end(kBeachResistance));

  std::set<std::string> zones;
  for (std::size_t g = 0; g < in.gauges.size(); ++g) {
    const TankGauge& gauge = in.gauges[g];
    const double u = gauge.x / lay.dx - 0.5;  // column centres at (i + 0.5) dx
    if (!(u >= 0.0 && u + 1.0 <= nx_work - 1)) {
      bad("gauges[" + std::to_string(g) + "].x (" + gauge.name + ")", gauge.x,
          "inside the tank's working section, " + num(1.5 * lay.dx) + " to " +
              num(x_beach - 1.5 * lay.dx) + " m from the flap (the beach starts at " +
              num(x_beach) + " m)");
    }
    const int i = static_cast<int>(std::floor(u));
    if (lay.moving_zone_end > 0.0 && i * lay.dx < lay.moving_zone_end) {
      bad("gauges[" + std::to_string(g) + "].x (" + gauge.name + ")", gauge.x,
          "at least " + num(lay.moving_zone_end + 0.5 * lay.dx) +
              " m from the flap with the moving flap (its mesh deforms up to " +
              num(lay.moving_zone_end) + " m, and a gauge's cells must stand still)");
    }
    GaugeColumns c;
    c.name = gauge.name;
    c.x = gauge.x;
    const double wx = u - i;
    if (lay.dimensions == 3) {
      // Bilinear between the four columns around it; a gauge within half a cell of a side
      // wall takes the wall's column row (no extrapolation).
      c.y = gauge.y;
      const double v = std::clamp(gauge.y / lay.dy - 0.5, 0.0, std::max(0.0, lay.ny - 1.0));
      const int j = std::min(static_cast<int>(std::floor(v)), std::max(0, lay.ny - 2));
      const double wy = lay.ny > 1 ? v - j : 0.0;
      for (int dj = 0; dj < (lay.ny > 1 ? 2 : 1); ++dj) {
        for (int di = 0; di < 2; ++di) {
          c.zones.push_back(column_name(lay, i + di, j + dj));
          c.weights.push_back((di ? wx : 1.0 - wx) * (lay.ny > 1 ? (dj ? wy : 1.0 - wy) : 1.0));
        }
      }
    } else {
      c.zones = {column_name(lay, i, 0), column_name(lay, i + 1, 0)};
      c.weights = {1.0 - wx, wx};
    }
    zones.insert(c.zones.begin(), c.zones.end());
    lay.gauges.push_back(c);
  }
  lay.zones.assign(zones.begin(), zones.end());
  if (in.dimensions == 3 && in.flap == FlapMotion::kMoving && in.ranks > 1) {
    lay.solver_subdir = "processor0";
  }
  return lay;
}

Tank generate_tank(const TankInput& in) {
  Tank tank;
  tank.layout = tank_layout(in);
  const TankLayout& lay = tank.layout;
  const double y0 = -1.0, y1 = lay.width + 1.0;
  auto& f = tank.files;
  f.push_back({"system/controlDict", control_dict(in, lay)});
  f.push_back({"system/fvSchemes", fv_schemes()});
  f.push_back({"system/fvSolution", fv_solution(in)});
  f.push_back({"system/blockMeshDict", block_mesh_dict(in, lay)});
  f.push_back({"system/topoSetDict", topo_set_dict(in, lay)});
  f.push_back(
      {"system/setFieldsDict",
       header("dictionary", "setFieldsDict") +
           "// Still water below z = h.\ndefaultFieldValues\n(\n    volScalarFieldValue "
           "alpha.water 0\n);\n\n"
           "regions\n(\n    boxToCell\n    {\n        box " +
           box(-1.0, in.length + 1.0, y0, y1, -1.0, in.depth) +
           ";\n        fieldValues\n        (\n            volScalarFieldValue alpha.water 1\n"
           "        );\n    }\n);\n"});
  f.push_back(
      {"system/decomposeParDict",
       header("dictionary", "decomposeParDict") + "numberOfSubdomains " + std::to_string(in.ranks) +
           ";\n\n// Slabs along x (the Debian package has no scotch).\nmethod          simple;\n\n"
           "simpleCoeffs\n{\n    n               (" +
           std::to_string(in.ranks) + " 1 1);\n    delta           0.001;\n}\n"});
  f.push_back({"constant/transportProperties",
               header("dictionary", "transportProperties", "constant") +
                   "phases          (water air);\n\nwater\n{\n    transportModel  Newtonian;\n"
                   "    nu              1e-06;\n    rho             1000;\n}\n\nair\n{\n"
                   "    transportModel  Newtonian;\n    nu              1.48e-05;\n    rho         "
                   "    1;\n}\n\n"
                   "sigma           0.07;\n"});
  f.push_back(
      {"constant/g", header("uniformDimensionedVectorField", "g", "constant") +
                         "dimensions      [0 1 -2 0 0 0 0];\nvalue           (0 0 -9.81);\n"});
  f.push_back(
      {"constant/turbulenceProperties",
       header("dictionary", "turbulenceProperties", "constant") + "simulationType  laminar;\n"});
  f.push_back({"constant/waveProperties",
               header("dictionary", "waveProperties", "constant") +
                   "// Active absorption at the end wall (shallow-water theory).\noutlet\n{\n"
                   "    alpha           alpha.water;\n    waveModel       shallowWaterAbsorption;\n"
                   "    nPaddle         1;\n}\n"});
  f.push_back({"constant/fvOptions", fv_options(lay)});
  if (in.flap == FlapMotion::kMoving) {
    f.push_back({"constant/dynamicMeshDict",
                 header("dictionary", "dynamicMeshDict", "constant") +
                     "dynamicFvMesh   dynamicMotionSolverFvMesh;\nmotionSolverLibs "
                     "(\"libfvMotionSolvers.so\");\n"
                     "motionSolver    displacementLaplacian;\n\ndisplacementLaplacianCoeffs\n{\n"
                     "    diffusivity     inverseDistance (flap);\n}\n"});
    if (in.dimensions == 3) {
      snake_displacement(in, lay, f);
    } else {
      f.push_back({"constant/paddle6DoF.dat", paddle_table(in)});
    }
    f.push_back({"0/pointDisplacement", point_displacement(in)});
  } else {
    f.push_back({"constant/dynamicMeshDict", header("dictionary", "dynamicMeshDict", "constant") +
                                                 "dynamicFvMesh   staticFvMesh;\n"});
    emulated_inlet(in, lay, f);
  }
  f.push_back({"0/U", u_field(in)});
  f.push_back({"0/p_rgh", p_rgh_field(in)});
  f.push_back({"0/alpha.water", alpha_field(in)});
  f.push_back({"run-tank.sh", run_script(in, lay), true});
  return tank;
}

ZoneHistory parse_volfieldvalue(std::string_view text, std::string_view source) {
  ZoneHistory h;
  std::size_t pos = 0;
  int line_no = 0;
  while (pos < text.size()) {
    auto end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string_view::npos || line[first] == '#') continue;
    line = line.substr(first);
    double v[2];
    const char* p = line.data();
    const char* e = line.data() + line.size();
    bool ok = true;
    for (double& value : v) {
      while (p < e && (*p == ' ' || *p == '\t')) ++p;
      const auto r = std::from_chars(p, e, value);
      if (r.ec != std::errc() || !std::isfinite(value)) {
        ok = false;
        break;
      }
      p = r.ptr;
    }
    if (!ok) {
      throw std::invalid_argument(std::string(source) + " line " + std::to_string(line_no) + ": '" +
                                  std::string(line.substr(0, 80)) +
                                  "' is not a time and a finite volume average");
    }
    // A restarted or repeated time step writes the same time again: the later row wins.
    while (!h.time.empty() && h.time.back() >= v[0]) {
      h.time.pop_back();
      h.value.pop_back();
    }
    h.time.push_back(v[0]);
    h.value.push_back(v[1]);
  }
  return h;
}

namespace {
std::vector<double> resample(const ZoneHistory& h, const std::string& zone, double t0, double dt,
                             std::size_t n) {
  if (h.time.empty()) throw std::invalid_argument("gauge zone " + zone + ": no rows");
  const double t_end = t0 + static_cast<double>(n - 1) * dt;
  // The last solver step lands on endTime up to its time precision.
  if (h.time.back() < t_end - 1e-6 * std::max(1.0, t_end)) {
    throw std::invalid_argument(
        "gauge zone " + zone + ": the history ends at t = " + num(h.time.back()) +
        " s, before the run's end " + num(t_end) + " s (the solver stopped early)");
  }
  std::vector<double> out(n);
  std::size_t j = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = t0 + static_cast<double>(i) * dt;
    while (j + 1 < h.time.size() && h.time[j + 1] < t) ++j;
    if (t <= h.time.front()) {
      out[i] = h.value.front();
    } else if (j + 1 >= h.time.size()) {
      out[i] = h.value.back();
    } else {
      const double w = (t - h.time[j]) / (h.time[j + 1] - h.time[j]);
      out[i] = (1.0 - w) * h.value[j] + w * h.value[j + 1];
    }
  }
  return out;
}
}  // namespace

std::vector<double> gauge_elevation(const TankLayout& layout, const GaugeColumns& gauge,
                                    const std::map<std::string, ZoneHistory>& histories, double t0,
                                    double dt, std::size_t n) {
  // The column spans the bed to the atmosphere patch: water height = top * fraction.
  std::vector<double> fraction(n, 0.0);
  for (std::size_t c = 0; c < gauge.zones.size(); ++c) {
    const auto h = histories.find(gauge.zones[c]);
    if (h == histories.end()) {
      throw std::invalid_argument("gauge zone " + gauge.zones[c] + ": no history (gauge " +
                                  gauge.name + ")");
    }
    const auto v = resample(h->second, gauge.zones[c], t0, dt, n);
    for (std::size_t i = 0; i < n; ++i) fraction[i] += gauge.weights[c] * v[i];
  }
  std::vector<double> eta(n);
  for (std::size_t i = 0; i < n; ++i) eta[i] = layout.top * fraction[i] - layout.depth;
  return eta;
}

void SolverLogScanner::feed(std::string_view text) {
  partial_.append(text);
  std::size_t pos = 0;
  while (true) {
    const auto end = partial_.find('\n', pos);
    if (end == std::string::npos) break;
    line(std::string_view(partial_).substr(pos, end - pos));
    pos = end + 1;
  }
  partial_.erase(0, pos);
}

void SolverLogScanner::line(std::string_view l) {
  if (state_.fatal) {
    if (fatal_lines_ < 40 && state_.fatal_text.size() < 2000) {
      state_.fatal_text += "\n";
      state_.fatal_text += l;
      ++fatal_lines_;
    }
    return;
  }
  // (A floating point exception kills the solver with SIGFPE: its exit status says so.)
  if (l.find("FOAM FATAL") != std::string_view::npos) {
    state_.fatal = true;
    state_.fatal_text = std::string(l);
    return;
  }
  const auto parse_after = [&](std::string_view prefix, double& out) {
    if (l.substr(0, prefix.size()) != prefix) return;
    auto rest = l.substr(prefix.size());
    const auto r = std::from_chars(rest.data(), rest.data() + rest.size(), out);
    (void)r;
  };
  parse_after("Time = ", state_.time);
  parse_after("deltaT = ", state_.delta_t);
}

}  // namespace basintwin::cfd
