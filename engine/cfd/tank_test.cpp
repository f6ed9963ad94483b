// The OpenFOAM tank generator (engine/cfd/tank.hpp, docs/cfd.md) against the geometry it
// must describe: the basin's dimensions, cell counts from the named resolution, grading
// that sums to each block's length, gauge columns either side of each gauge, the flap's
// angle table atan(X / (h - l)), and the gauge arithmetic (fraction x column height - h)
// on synthetic histories whose answer is known. That OpenFOAM reads the files is checked
// by the integration test tests/integration/cfd_tank_test.cpp (foamDictionary, blockMesh).
#include "engine/cfd/tank.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <regex>
#include <string>
#include <vector>

#include "engine/cases/catalog.hpp"
#include "engine/cfd/case_tank.hpp"
#include "engine/sim/wave_run.hpp"

namespace bf = basintwin::cfd;

namespace {

// Geometry is exact up to the printing of numbers (10 significant digits) and float sums.
constexpr double kGeometryTol = 1e-9;

bf::TankInput basin_input() {
  bf::TankInput in;
  in.length = 20.0;
  in.depth = 3.0;
  in.hinge_height = 1.5;
  in.beach_length = 6.0;
  in.hs = 0.218;
  in.peak_period = 2.245;
  in.peak_wavelength = 7.8;
  in.mesh = {40, 4};
  in.gauges = {{"WG9", 6.98}, {"WG8", 1.74}, {"WG4", 6.98}};
  in.duration = 10.0;
  in.stroke_dt = 0.01;
  for (int i = 0; i <= 1000; ++i) in.stroke.push_back(0.1 * std::sin(0.01 * i * 2.8));
  return in;
}

const bf::TankFile& file(const bf::Tank& t, const std::string& path) {
  for (const auto& f : t.files) {
    if (f.path == path) return f;
  }
  throw std::runtime_error("no file " + path);
}

// Length covered by a block of n cells graded geometrically from first to last.
double block_length(int n, double first, double last) {
  if (n == 1) return first;
  const double r = std::pow(last / first, 1.0 / (n - 1));
  if (std::abs(r - 1.0) < 1e-12) return n * first;
  return first * (std::pow(r, n) - 1.0) / (r - 1.0);
}

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST(MeshName, ParsesCellsPerWavelengthAndPerHs) {
  const auto m = bf::parse_mesh_name("M150H4");
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->cells_per_wavelength, 150);
  EXPECT_EQ(m->cells_per_hs, 4);
  EXPECT_EQ(bf::mesh_name(*m), "M150H4");
  for (const char* bad : {"", "M", "M40", "H4", "M40H", "MH4", "m40h4", "M40H4x", "M4H4", "M40H0",
                          "M2000H4", "M40H65", "M-40H4", "M40.5H4"}) {
    EXPECT_FALSE(bf::parse_mesh_name(bad).has_value()) << bad;
  }
}

TEST(TankLayout, BasinGeometryAndCellCountsFromTheResolution) {
  const bf::TankInput in = basin_input();
  const bf::TankLayout lay = bf::tank_layout(in);
  // x: flap at 0, the moving flap's deforming zone to about h - l = 1.5 m in whole cells
  // (round(1.5 / dx) = 8), beach from L - beach_length, end wall at L.
  ASSERT_EQ(lay.x.edges.size(), 4u);
  EXPECT_DOUBLE_EQ(lay.x.edges[0], 0.0);
  EXPECT_NEAR(lay.x.edges[1], 8 * 14.0 / 72.0, kGeometryTol);
  EXPECT_NEAR(lay.moving_zone_end, lay.x.edges[1], kGeometryTol);
  EXPECT_DOUBLE_EQ(lay.x.edges[2], 14.0);
  EXPECT_DOUBLE_EQ(lay.x.edges[3], 20.0);
  // 40 cells per 7.8 m wavelength over the 14 m working section: round(71.8) = 72.
  EXPECT_EQ(lay.x.cells[0] + lay.x.cells[1], 72);
  EXPECT_EQ(lay.x.cells[0], 8);
  EXPECT_NEAR(lay.dx, 14.0 / 72.0, kGeometryTol);
  // The emulated flap's mesh does not move: no deforming zone, the same cells.
  bf::TankInput emulated = in;
  emulated.flap = bf::FlapMotion::kEmulated;
  const bf::TankLayout still = bf::tank_layout(emulated);
  ASSERT_EQ(still.x.edges.size(), 3u);
  EXPECT_EQ(still.x.cells[0], 72);
  EXPECT_EQ(still.moving_zone_end, 0.0);
  EXPECT_EQ(still.cells, lay.cells);
  // z: edges at the hinge and at the still water level, the band of 4 cells per Hs.
  EXPECT_NEAR(lay.dz, 0.218 / 4.0, kGeometryTol);
  bool hinge = false, swl = false;
  for (double z : lay.z.edges) {
    hinge = hinge || std::abs(z - 1.5) < kGeometryTol;
    swl = swl || std::abs(z - 3.0) < kGeometryTol;
  }
  EXPECT_TRUE(hinge);
  EXPECT_TRUE(swl);
  EXPECT_NEAR(lay.z.edges.back(), lay.top, kGeometryTol);
  EXPECT_NEAR(lay.top, 3.0 + 3.0 * 0.218, kGeometryTol);  // 3 Hs of air (> h / 5)
  // The band: ceil(1.5 x 4) = 6 cells of dz either side of the still water level.
  EXPECT_NEAR(lay.band_half_height, 6 * 0.218 / 4.0, kGeometryTol);
  // Every block's graded cells add up to its length, in both directions.
  for (const bf::Axis* axis : {&lay.x, &lay.z}) {
    for (std::size_t b = 0; b < axis->cells.size(); ++b) {
      EXPECT_NEAR(block_length(axis->cells[b], axis->first[b], axis->last[b]),
                  axis->edges[b + 1] - axis->edges[b], 1e-9)
          << "block " << b;
      // Neighbouring cells differ by at most 20 % (a smooth mesh).
      if (axis->cells[b] > 1) {
        EXPECT_LT(std::pow(std::max(axis->last[b] / axis->first[b], axis->first[b] / axis->last[b]),
                           1.0 / (axis->cells[b] - 1)),
                  1.2 + 1e-9);
      }
    }
  }
  EXPECT_EQ(lay.cells, lay.x.total_cells() * lay.z.total_cells());
  // y: one cell, a 3 m slab whatever the mesh (tank revision 4; one dx until revision 3). On a
  // slab one dx thick OpenFOAM v1912's interIsoFoam could not hold still water on cells sheared
  // as the moving flap shears them: at M150 (dx = 0.052 m) 1.5-2 degrees diverged within steps,
  // on a 3 m slab 9.5 degrees (F14's largest flap angle) held (docs/cfd.md, "The 2D slab's
  // thickness").
  EXPECT_EQ(lay.ny, 1);
  EXPECT_DOUBLE_EQ(lay.width, 3.0);
  EXPECT_DOUBLE_EQ(lay.dy, 3.0);
  EXPECT_DOUBLE_EQ(still.width, 3.0);
  // Halving dx doubles the working section's columns; doubling cells per Hs halves dz.
  bf::TankInput finer = in;
  finer.mesh = {80, 8};
  const bf::TankLayout lay2 = bf::tank_layout(finer);
  EXPECT_EQ(lay2.x.cells[0] + lay2.x.cells[1], 144);
  EXPECT_NEAR(lay2.dz, lay.dz / 2.0, kGeometryTol);
  EXPECT_GT(lay2.cells, 3 * lay.cells);
  EXPECT_DOUBLE_EQ(lay2.width, 3.0);
}

TEST(TankLayout, GaugeColumnsStraddleEachGauge) {
  const bf::TankLayout lay = bf::tank_layout(basin_input());
  ASSERT_EQ(lay.gauges.size(), 3u);
  for (const auto& g : lay.gauges) {
    ASSERT_EQ(g.zones.size(), 2u);
    ASSERT_EQ(g.weights.size(), 2u);
    const int left = std::stoi(g.zones[0].substr(4));
    const int right = std::stoi(g.zones[1].substr(4));
    EXPECT_EQ(right, left + 1);
    EXPECT_LE((left + 0.5) * lay.dx, g.x + kGeometryTol) << g.name;
    EXPECT_GE((right + 0.5) * lay.dx, g.x - kGeometryTol) << g.name;
    EXPECT_NEAR(g.weights[0] + g.weights[1], 1.0, 1e-15) << g.name;
    EXPECT_NEAR((left + 0.5 + g.weights[1]) * lay.dx, g.x, kGeometryTol) << g.name;
  }
  // WG9 and WG4 share x = 6.98 m: their columns are listed once.
  EXPECT_EQ(lay.zones.size(), 4u);
}

TEST(TankLayout, TheMovingFlapRefusesAGaugeInItsDeformingMesh) {
  // The mesh deforms up to 1.556 m from the flap (8 cells): a gauge's columns must lie beyond,
  // or the gauge would ride the mesh back and forth with the stroke. The emulated flap takes it.
  bf::TankInput in = basin_input();
  in.gauges.push_back({"WG0", 1.2});
  try {
    (void)bf::tank_layout(in);
    FAIL() << "accepted a gauge in the deforming mesh";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("gauges[3].x (WG0) = 1.2"), std::string::npos) << m;
    EXPECT_NE(m.find("moving flap"), std::string::npos) << m;
  }
  in.flap = bf::FlapMotion::kEmulated;
  EXPECT_EQ(bf::tank_layout(in).gauges.size(), 4u);
}

TEST(TankLayout, RefusesAGaugeOutsideTheWorkingSectionNamingIt) {
  bf::TankInput in = basin_input();
  in.gauges.push_back({"WG99", 15.0});
  try {
    (void)bf::tank_layout(in);
    FAIL() << "accepted a gauge in the beach";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("gauges[3].x (WG99) = 15"), std::string::npos) << m;
    EXPECT_NE(m.find("the beach starts at 14"), std::string::npos) << m;
  }
}

TEST(TankInputValidation, NamesTheFieldAndTheValue) {
  const auto expect = [](bf::TankInput in, const std::string& fragment) {
    try {
      bf::validate(in);
      ADD_FAILURE() << "accepted, wanted " << fragment;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  bf::TankInput in = basin_input();
  in.hinge_height = 3.0;
  expect(in, "hinge_height = 3");
  in = basin_input();
  in.ranks = 0;
  expect(in, "ranks = 0");
  in = basin_input();
  in.stroke.resize(500);  // ends at 4.99 s of a 10 s run
  expect(in, "must reach the duration (10 s)");
  in = basin_input();
  in.stroke[7] = 1.6;  // beyond the flap's arm h - l = 1.5 m
  expect(in, "stroke[7] = 1.6");
  in = basin_input();
  in.mesh.cells_per_hs = 0;
  expect(in, "mesh.cells_per_hs = 0");
}

TEST(TankFiles, BlockMeshPatchesAndFlapTable) {
  const bf::TankInput in = basin_input();
  const bf::Tank t = bf::generate_tank(in);
  const std::string& bm = file(t, "system/blockMeshDict").text;
  const auto nxv = t.layout.x.edges.size(), nzv = t.layout.z.edges.size();
  // Vertices: every (x edge, z edge) at y = 0 and at y = thickness.
  const auto vstart = bm.find("vertices\n(\n"), vend = bm.find(");", vstart);
  EXPECT_EQ(static_cast<std::size_t>(count(bm.substr(vstart, vend - vstart), "\n    (")),
            2 * nxv * nzv);
  EXPECT_EQ(static_cast<std::size_t>(count(bm, "hex (")), (nxv - 1) * (nzv - 1));
  // The slab is 3 m thick: half the vertices at y = 3, and the still water (setFields) and
  // every gauge column and beach zone (topoSet) span it.
  EXPECT_EQ(static_cast<std::size_t>(count(bm.substr(vstart, vend - vstart), " 3 ")), nxv * nzv);
  EXPECT_NE(file(t, "system/setFieldsDict").text.find("box (-1 -1 -1) (21 4 3);"),
            std::string::npos);
  const std::string& topo = file(t, "system/topoSetDict").text;
  EXPECT_EQ(count(topo, " -1 -1) ("), count(topo, " 4 4.654)"));
  EXPECT_EQ(count(topo, "box ("), count(topo, " 4 4.654)"));
  for (const char* patch : {"flap", "flapBase", "outlet", "bottom", "bottomFar", "atmosphere",
                            "atmosphereFar", "frontAndBack"}) {
    EXPECT_NE(bm.find(std::string("    ") + patch + "\n    {"), std::string::npos) << patch;
  }
  // The mesh motion: points slide along the bed and the top in the deforming zone and stay put
  // beyond it; its Laplace equation is solved to convergence each step (a minimum of GAMG
  // cycles: one PCG iteration passed the tolerance and left the displacement lagging the flap).
  const std::string& pd = file(t, "0/pointDisplacement").text;
  EXPECT_NE(
      pd.find("\"(outlet|bottomFar|atmosphereFar)\"\n    {\n        type            fixedValue;"),
      std::string::npos)
      << pd;
  EXPECT_NE(pd.find("\"(bottom|atmosphere)\"\n    {\n        type            slip;"),
            std::string::npos)
      << pd;
  const std::string& sol = file(t, "system/fvSolution").text;
  const auto cd = sol.find("\"cellDisplacement.*\"");
  ASSERT_NE(cd, std::string::npos);
  EXPECT_NE(sol.find("solver          GAMG;", cd), std::string::npos);
  EXPECT_NE(sol.find("minIter         8;", cd), std::string::npos);
  // No explicit non-orthogonal corrections (they unbalanced gravity and pressure in the tilted
  // cells next to the moving flap).
  const std::string& schemes = file(t, "system/fvSchemes").text;
  EXPECT_NE(schemes.find("default         Gauss linear uncorrected;"), std::string::npos);
  EXPECT_NE(schemes.find("snGradSchemes\n{\n    default         uncorrected;"), std::string::npos);
  // The flap table: one row per stroke sample, theta = atan(X / (h - l)) in degrees.
  const std::string& table = file(t, "constant/paddle6DoF.dat").text;
  EXPECT_EQ(count(table, "((0 0 0) (0 "), static_cast<int>(in.stroke.size()));
  const double x = in.stroke[300];
  const double theta = std::atan(x / 1.5) * 180.0 / std::numbers::pi;
  char row[96];
  std::snprintf(row, sizeof row, "(%.10g ((0 0 0) (0 %.10g 0)))", 300 * 0.01, theta);
  EXPECT_NE(table.find(row), std::string::npos) << row;
  // The hinge is the rotation's centre; every gauge column has its function object.
  EXPECT_NE(file(t, "0/pointDisplacement").text.find("CofG            (0 0 1.5)"),
            std::string::npos);
  const std::string& control = file(t, "system/controlDict").text;
  for (const auto& zone : t.layout.zones) {
    EXPECT_NE(control.find("name            " + zone + ";"), std::string::npos) << zone;
  }
  EXPECT_NE(control.find("endTime         10;"), std::string::npos);
  EXPECT_NE(file(t, "system/decomposeParDict").text.find("numberOfSubdomains 1;"),
            std::string::npos);
}

TEST(TankFiles, EmulatedFlapVelocityIsTheFlapsAtEachFace) {
  bf::TankInput in = basin_input();
  in.flap = bf::FlapMotion::kEmulated;
  // A stroke of constant speed 0.05 m/s: u = 0.05 (z - l) / (h - l) at every face.
  for (std::size_t i = 0; i < in.stroke.size(); ++i)
    in.stroke[i] = 0.05 * 0.01 * static_cast<double>(i);
  const bf::Tank t = bf::generate_tank(in);
  const std::string& points = file(t, "constant/boundaryData/flap/points").text;
  const std::string& u = file(t, "constant/boundaryData/flap/5/U").text;
  // The first face centre above the hinge and its velocity.
  std::smatch pm, um;
  ASSERT_TRUE(std::regex_search(points, pm, std::regex(R"(\n\(0 [0-9.e-]+ ([0-9.e-]+)\)\n)")));
  ASSERT_TRUE(std::regex_search(u, um, std::regex(R"(\n\(([0-9.e-]+) 0 0\)\n)")));
  const double z = std::stod(pm[1]);
  EXPECT_GT(z, 1.5);
  EXPECT_NEAR(std::stod(um[1]), 0.05 * (z - 1.5) / 1.5, 1e-9);
  EXPECT_EQ(t.files.end(), std::find_if(t.files.begin(), t.files.end(), [](const bf::TankFile& f) {
              return f.path == "0/pointDisplacement";
            }));
}

TEST(TankGauges, ElevationFromColumnFractions) {
  const bf::TankInput in = basin_input();
  const bf::TankLayout lay = bf::tank_layout(in);
  const bf::GaugeColumns& g = lay.gauges.front();
  // Water heights h + eta_left(t) and h + eta_right(t) in the two columns: the gauge reads
  // the x interpolation, sampled in time between the rows.
  bf::ZoneHistory left, right;
  for (int i = 0; i <= 100; ++i) {
    const double t = 0.1 * i;
    left.time.push_back(t);
    right.time.push_back(t);
    left.value.push_back((3.0 + 0.01 * t) / lay.top);
    right.value.push_back((3.0 + 0.03 * t) / lay.top);
  }
  std::map<std::string, bf::ZoneHistory> h{{g.zones[0], left}, {g.zones[1], right}};
  const auto eta = bf::gauge_elevation(lay, g, h, 0.0, 0.05, 201);
  ASSERT_EQ(eta.size(), 201u);
  const double w = g.weights[1];
  for (std::size_t i = 0; i < eta.size(); i += 17) {
    const double t = 0.05 * static_cast<double>(i);
    EXPECT_NEAR(eta[i], (1.0 - w) * 0.01 * t + w * 0.03 * t, 1e-12) << t;
  }
  // A history that stops before the run's end is an error naming the zone.
  h[g.zones[0]].time.resize(50);
  h[g.zones[0]].value.resize(50);
  try {
    (void)bf::gauge_elevation(lay, g, h, 0.0, 0.05, 201);
    FAIL() << "accepted a short history";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(g.zones[0] + ": the history ends at t = 4.9 s"),
              std::string::npos)
        << e.what();
  }
}

TEST(TankGauges, ParsesVolFieldValueOutput) {
  const std::string text =
      "# Region        : cellZone col_35\n# Cells         : 34\n"
      "# Time          \tvolAverage(alpha.water)\n"
      "0.0012  \t8.21018062e-01\n0.0030\t8.2102e-01\n0.0030\t8.2103e-01\n0.005 0.8211\n";
  const bf::ZoneHistory h = bf::parse_volfieldvalue(text, "col_35");
  ASSERT_EQ(h.time.size(), 3u);  // the repeated time keeps its later row
  EXPECT_DOUBLE_EQ(h.time[1], 0.003);
  EXPECT_DOUBLE_EQ(h.value[1], 0.82103);
  try {
    (void)bf::parse_volfieldvalue("# x\n0.1 0.5\n0.2 nan\n", "f.dat");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("f.dat line 3"), std::string::npos) << e.what();
  }
}

TEST(SolverLog, TimeDeltaTAndFatalErrorsAcrossPartialLines) {
  bf::SolverLogScanner s;
  // OpenFOAM's banner line about FPE trapping is no error.
  s.feed("trapFpe: Floating point exception trapping enabled (FOAM_SIGFPE).\n");
  s.feed("Courant Number mean: 0.01 max: 0.4\ndeltaT = 0.0203\nTi");
  s.feed("me = 12.5\n\nPIMPLE: iteration 1\n");
  EXPECT_DOUBLE_EQ(s.state().time, 12.5);
  EXPECT_DOUBLE_EQ(s.state().delta_t, 0.0203);
  EXPECT_FALSE(s.state().fatal);
  s.feed("\n--> FOAM FATAL ERROR: \nMaximum number of iterations exceeded\n");
  EXPECT_TRUE(s.state().fatal);
  EXPECT_NE(s.state().fatal_text.find("Maximum number of iterations"), std::string::npos);
}

TEST(CaseTank, TheCatalogueF14AsAWaveOnlyTank) {
  const auto& catalog = basintwin::cases::Catalog::builtin();
  basintwin::cases::CaseSpec spec = *catalog.find_case("F14");
  spec.floater.reset();
  spec.solver.kind = basintwin::cases::SolverKind::kOpenFoam;
  spec.duration = 20.0;
  const bf::TankInput in = bf::tank_input(spec);
  EXPECT_DOUBLE_EQ(in.length, spec.basin.length);
  EXPECT_DOUBLE_EQ(in.depth, spec.basin.depth);
  EXPECT_DOUBLE_EQ(in.hinge_height, spec.basin.hinge_height);
  EXPECT_DOUBLE_EQ(in.hs, 0.218);
  // L_p from omega^2 = g k tanh(k h) for Tp = 2.245 s, h = 3 m: 7.749 m (deep water 7.87 m).
  EXPECT_NEAR(in.peak_wavelength, 7.749, 0.001);
  EXPECT_EQ(in.gauges.size(), spec.gauges.size());
  EXPECT_EQ(in.stroke.size(), 4001u);  // 20 s at 200 Hz
  EXPECT_NO_THROW(bf::generate_tank(in));
}

// The tank starts from rest (tank revision 3): the engine's paddle signal is a sum of periodic
// components and is not at zero stroke at t = 0 (-0.48 mm for F14), so the tank tapers in its
// first peak period. Source of the figures: the engine's own signal (paddle_stroke_series),
// against which the tank's must be identical from t = Tp on, bit for bit; the taper's shape
// (1 - cos(pi t / Tp)) / 2 starts at zero stroke with zero slope.
TEST(CaseTank, TheFlapStartsFromRestAndTheGroupIsTheEngines) {
  const auto& catalog = basintwin::cases::Catalog::builtin();
  for (const char* name : {"F14", "F11"}) {
    basintwin::cases::CaseSpec spec = *catalog.find_case(name);
    spec.floater.reset();
    spec.solver.kind = basintwin::cases::SolverKind::kOpenFoam;
    const bf::TankInput in = bf::tank_input(spec);
    const auto field = basintwin::sim::make_wave_field(spec);
    ASSERT_TRUE(field);
    const auto engine = field->paddle_stroke_series(0.0, in.stroke_dt, in.stroke.size());
    ASSERT_EQ(engine.size(), in.stroke.size());
    const double taper = bf::kStartTaperPeriods * in.peak_period;
    double largest = 0.0, changed = 0.0;
    for (double x : engine) largest = std::max(largest, std::abs(x));
    for (std::size_t i = 0; i < engine.size(); ++i) {
      const double t = static_cast<double>(i) * in.stroke_dt;
      if (t >= taper) {
        ASSERT_EQ(in.stroke[i], engine[i]) << name << " t = " << t;
      } else {
        changed = std::max(changed, std::abs(in.stroke[i] - engine[i]));
      }
    }
    // The engine's signal does not start at rest; the tank's does (zero stroke, and a speed
    // over the first sample far below the engine's step's).
    EXPECT_GT(std::abs(engine[0]), 1e-4) << name;
    EXPECT_EQ(in.stroke[0], 0.0) << name;
    EXPECT_LT(std::abs(in.stroke[1] - in.stroke[0]), 1e-3 * std::abs(engine[0])) << name;
    // What the taper changes is the signal's quiet start: below 0.5 % of the group's
    // largest stroke (0.23 % measured for F14), and the group (the largest stroke, 25 s for
    // F14) lies long after the taper's end.
    EXPECT_LT(changed, 0.005 * largest) << name;
    std::size_t peak = 0;
    for (std::size_t i = 0; i < engine.size(); ++i) {
      if (std::abs(engine[i]) > std::abs(engine[peak])) peak = i;
    }
    EXPECT_GT(static_cast<double>(peak) * in.stroke_dt, 5.0 * taper) << name;
  }
}

TEST(CaseTank, TaperStartShapeAndRefusals) {
  std::vector<double> s(11, 2.0);
  bf::taper_start(s, 0.0, 0.1, 0.5);
  EXPECT_EQ(s[0], 0.0);
  EXPECT_NEAR(s[1], 2.0 * 0.5 * (1.0 - std::cos(std::numbers::pi * 0.2)), 1e-15);
  EXPECT_NEAR(s[3], 2.0 * 0.5 * (1.0 - std::cos(std::numbers::pi * 0.6)), 1e-15);
  for (std::size_t i = 5; i < s.size(); ++i) EXPECT_EQ(s[i], 2.0) << i;
  try {
    bf::taper_start(s, 0.0, 0.1, -1.0);
    FAIL() << "accepted a negative taper";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("taper = -1"), std::string::npos) << e.what();
  }
}

namespace {

// The 3D tank of the basin (30 m wide) at a coarse resolution, with a synthetic snake: the
// stroke of point column j is 0.1 sin(2.8 t + 0.2 j).
bf::TankInput basin_input_3d() {
  bf::TankInput in = basin_input();
  in.dimensions = 3;
  in.width = 30.0;
  in.aspect = 2.0;
  in.mesh = {10, 2};
  in.gauges = {{"WG9", 6.98, 18.8}, {"WG1", 5.58, 14.94}};
  const int ny = bf::tank_y_cells(in);
  for (int j = 0; j <= ny; ++j) {
    std::vector<double> x;
    for (std::size_t i = 0; i < in.stroke.size(); ++i) {
      x.push_back(0.1 * std::sin(0.01 * static_cast<double>(i) * 2.8 + 0.2 * j));
    }
    in.segment_strokes.push_back(x);
  }
  return in;
}

}  // namespace

TEST(Tank3d, TheBasinsWidthInCellsOfTheAspect) {
  const bf::TankInput in = basin_input_3d();
  const bf::TankLayout lay = bf::tank_layout(in);
  // dx = 14 m / round(14 x 10 / 7.8) = 14 / 18; dy = 30 / round(30 / (2 dx)) = 30 / 19.
  EXPECT_NEAR(lay.dx, 14.0 / 18.0, kGeometryTol);
  EXPECT_EQ(lay.ny, 19);
  EXPECT_EQ(bf::tank_y_cells(in), 19);
  EXPECT_NEAR(lay.dy, 30.0 / 19.0, kGeometryTol);
  EXPECT_DOUBLE_EQ(lay.width, 30.0);
  EXPECT_EQ(lay.cells, lay.x.total_cells() * 19 * lay.z.total_cells());
  // 2D: one cell one dx thick, whatever the width says.
  bf::TankInput flat = in;
  flat.dimensions = 2;
  EXPECT_EQ(bf::tank_y_cells(flat), 1);
  const bf::TankLayout lay2 = bf::tank_layout(flat);
  EXPECT_EQ(lay2.ny, 1);
  EXPECT_EQ(lay2.cells * 19, lay.cells);

  const bf::Tank t = bf::generate_tank(in);
  const std::string& bm = file(t, "system/blockMeshDict").text;
  // Every block is 19 cells across.
  const std::regex cells(R"(\) \([0-9]+ 19 [0-9]+\) simpleGrading)");
  EXPECT_EQ(
      std::distance(std::sregex_iterator(bm.begin(), bm.end(), cells), std::sregex_iterator()),
      count(bm, "hex ("));
  for (const char* patch : {"flap", "flapBase", "outlet", "bottom", "bottomFar", "atmosphere",
                            "atmosphereFar", "sides", "sidesFar"}) {
    EXPECT_NE(bm.find(std::string("    ") + patch + "\n    {"), std::string::npos) << patch;
  }
  EXPECT_EQ(bm.find("frontAndBack"), std::string::npos);
  // The side walls: free slip for the water, the mesh's points sliding along them next to
  // the flap and fixed beyond; no empty patch anywhere.
  EXPECT_NE(file(t, "0/U").text.find("\"sides.*\"\n    {\n        type            slip;"),
            std::string::npos);
  const std::string& pd = file(t, "0/pointDisplacement").text;
  EXPECT_NE(pd.find("\"(bottom|atmosphere|sides)\"\n    {\n        type            slip;"),
            std::string::npos)
      << pd;
  EXPECT_NE(pd.find("sidesFar)\"\n    {\n        type            fixedValue;"), std::string::npos);
  for (const char* f : {"0/U", "0/p_rgh", "0/alpha.water", "0/pointDisplacement"}) {
    EXPECT_EQ(file(t, f).text.find("empty"), std::string::npos) << f;
  }
}

TEST(Tank3d, EachPointColumnOfTheFlapRotatesByItsOwnStroke) {
  const bf::TankInput in = basin_input_3d();
  const bf::Tank t = bf::generate_tank(in);
  const bf::TankLayout& lay = t.layout;
  const std::string& pd = file(t, "0/pointDisplacement").text;
  EXPECT_NE(pd.find("flap\n    {\n        type            timeVaryingMappedFixedValue;"),
            std::string::npos)
      << pd;
  // The points: (ny + 1) columns of the flap's point rows from the hinge to the top.
  std::vector<double> zp;
  {
    const std::string& pts = file(t, "constant/boundaryData/flap/points").text;
    std::regex row(R"(\(0 ([0-9.e-]+) ([0-9.e-]+)\))");
    std::vector<std::pair<double, double>> yz;
    for (auto it = std::sregex_iterator(pts.begin(), pts.end(), row); it != std::sregex_iterator();
         ++it) {
      yz.emplace_back(std::stod((*it)[1]), std::stod((*it)[2]));
    }
    ASSERT_EQ(yz.size() % 20, 0u);
    const std::size_t rows = yz.size() / 20;
    EXPECT_NEAR(yz.front().second, 1.5, kGeometryTol);        // the hinge
    EXPECT_NEAR(yz[rows - 1].second, lay.top, kGeometryTol);  // the top
    EXPECT_NEAR(yz.back().first, 30.0, kGeometryTol);         // the far side wall
    EXPECT_NEAR(yz[rows].first, lay.dy, kGeometryTol);        // column 1
    for (std::size_t k = 0; k < rows; ++k) zp.push_back(yz[k].second);
  }
  // At t = 5 s (a boundary-data sample) column j is rotated by atan(X_j(5) / 1.5).
  const std::string& d = file(t, "constant/boundaryData/flap/5/pointDisplacement").text;
  std::regex row(R"(\(([0-9.e-]+) 0 ([0-9.e-]+)\))");
  std::vector<std::pair<double, double>> disp;
  for (auto it = std::sregex_iterator(d.begin(), d.end(), row); it != std::sregex_iterator();
       ++it) {
    disp.emplace_back(std::stod((*it)[1]), std::stod((*it)[2]));
  }
  ASSERT_EQ(disp.size(), zp.size() * 20);
  for (int j : {0, 7, 19}) {
    const double theta = std::atan(in.segment_strokes[static_cast<std::size_t>(j)][500] / 1.5);
    for (std::size_t k = 0; k < zp.size(); k += 3) {
      const auto& [dx, dz] = disp[static_cast<std::size_t>(j) * zp.size() + k];
      EXPECT_NEAR(dx, (zp[k] - 1.5) * std::sin(theta), 1e-9) << j << " " << k;
      EXPECT_NEAR(dz, (zp[k] - 1.5) * (std::cos(theta) - 1.0), 1e-9) << j << " " << k;
    }
  }
  // At the still water level the displacement is the stroke's, tan(theta) (h - l) = X_j
  // to first order: the point moves by (h - l) sin(theta).
  // No 6DoF table in 3D.
  EXPECT_EQ(t.files.end(), std::find_if(t.files.begin(), t.files.end(), [](const bf::TankFile& f) {
              return f.path == "constant/paddle6DoF.dat";
            }));
}

// OpenFOAM v1912 opens the point boundary data of the 3D moving flap at ../constant relative to
// the working directory in parallel (measured: "file ../constant/boundaryData/flap/points does
// not exist" from the case directory): the parallel solver runs from processor0 with -case ..
TEST(Tank3d, TheParallelMovingSnakeRunsFromProcessor0) {
  bf::TankInput in = basin_input_3d();
  EXPECT_EQ(bf::tank_layout(in).solver_subdir, "");  // one rank: from the case
  in.ranks = 2;
  const bf::Tank t = bf::generate_tank(in);
  EXPECT_EQ(t.layout.solver_subdir, "processor0");
  EXPECT_NE(file(t, "run-tank.sh").text.find("(cd processor0 && mpirun"), std::string::npos);
  EXPECT_NE(file(t, "run-tank.sh").text.find("-parallel -case .. > ../log.interIsoFoam"),
            std::string::npos);
  in.flap = bf::FlapMotion::kEmulated;  // the face field's data is found from the case
  EXPECT_EQ(bf::tank_layout(in).solver_subdir, "");
  bf::TankInput flat = basin_input();
  flat.ranks = 2;
  EXPECT_EQ(bf::tank_layout(flat).solver_subdir, "");
}

TEST(Tank3d, EmulatedSegmentsGetTheMeanSpeedOfTheirEdges) {
  bf::TankInput in = basin_input_3d();
  in.flap = bf::FlapMotion::kEmulated;
  // Column j strokes at constant speed 0.001 (j + 1) m/s.
  for (std::size_t j = 0; j < in.segment_strokes.size(); ++j) {
    for (std::size_t i = 0; i < in.stroke.size(); ++i) {
      in.segment_strokes[j][i] = 0.001 * static_cast<double>(j + 1) * 0.01 * static_cast<double>(i);
    }
  }
  const bf::Tank t = bf::generate_tank(in);
  const std::string& pts = file(t, "constant/boundaryData/flap/points").text;
  const std::string& u = file(t, "constant/boundaryData/flap/5/U").text;
  std::regex prow(R"(\(0 ([0-9.e-]+) ([0-9.e-]+)\))"), urow(R"(\(([0-9.e-]+) 0 0\))");
  std::vector<std::pair<double, double>> yz;
  std::vector<double> ux;
  for (auto it = std::sregex_iterator(pts.begin(), pts.end(), prow); it != std::sregex_iterator();
       ++it) {
    yz.emplace_back(std::stod((*it)[1]), std::stod((*it)[2]));
  }
  for (auto it = std::sregex_iterator(u.begin(), u.end(), urow); it != std::sregex_iterator(); ++it)
    ux.push_back(std::stod((*it)[1]));
  ASSERT_EQ(yz.size(), ux.size());
  ASSERT_EQ(yz.size() % 19, 0u);
  for (std::size_t f = 0; f < yz.size(); f += 7) {
    const auto [y, z] = yz[f];
    const double j = y / t.layout.dy - 0.5;  // face column j between point columns j and j + 1
    const double speed = 0.001 * (j + 1.5);
    EXPECT_NEAR(ux[f], speed * (z - 1.5) / 1.5, 1e-9) << y << " " << z;
  }
}

TEST(Tank3d, GaugesReadTheFourColumnsAroundThem) {
  const bf::TankInput in = basin_input_3d();
  const bf::TankLayout lay = bf::tank_layout(in);
  ASSERT_EQ(lay.gauges.size(), 2u);
  std::map<std::string, bf::ZoneHistory> h;
  for (const auto& g : lay.gauges) {
    ASSERT_EQ(g.zones.size(), 4u);
    double sw = 0.0, sx = 0.0, sy = 0.0;
    for (std::size_t c = 0; c < 4; ++c) {
      const std::string& zone = g.zones[c];
      const auto sep = zone.find('_', 4);
      const int i = std::stoi(zone.substr(4, sep - 4)), j = std::stoi(zone.substr(sep + 1));
      EXPECT_GE(g.weights[c], 0.0);
      sw += g.weights[c];
      sx += g.weights[c] * (i + 0.5) * lay.dx;
      sy += g.weights[c] * (j + 0.5) * lay.dy;
      // A plane of water heights h + 0.01 x + 0.02 y, read back exactly by the bilinear weights.
      bf::ZoneHistory z;
      z.time = {0.0, 1.0};
      const double level = 3.0 + 0.01 * (i + 0.5) * lay.dx + 0.02 * (j + 0.5) * lay.dy;
      z.value = {level / lay.top, level / lay.top};
      h[zone] = z;
    }
    EXPECT_NEAR(sw, 1.0, 1e-12) << g.name;
    EXPECT_NEAR(sx, g.x, kGeometryTol) << g.name;
    EXPECT_NEAR(sy, g.y, kGeometryTol) << g.name;
    const auto eta = bf::gauge_elevation(lay, g, h, 0.0, 0.5, 3);
    EXPECT_NEAR(eta[1], 0.01 * g.x + 0.02 * g.y, 1e-12) << g.name;
  }
  // The zone names carry both indices; topoSet has a box for each.
  const bf::Tank t = bf::generate_tank(in);
  for (const auto& zone : lay.zones) {
    EXPECT_NE(file(t, "system/topoSetDict").text.find("name " + zone + ";"), std::string::npos);
  }
  // A gauge outside the basin's width is refused, naming it.
  bf::TankInput out = in;
  out.gauges.push_back({"WGX", 7.0, 31.0});
  try {
    (void)bf::tank_layout(out);
    FAIL() << "accepted a gauge beyond the side wall";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("gauges[2].y (WGX) = 31"), std::string::npos) << e.what();
  }
}

TEST(Tank3d, ValidationNamesTheField) {
  const auto expect = [](const bf::TankInput& in, const std::string& fragment) {
    try {
      bf::validate(in);
      ADD_FAILURE() << "accepted, wanted " << fragment;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  bf::TankInput in = basin_input_3d();
  in.segment_strokes.pop_back();
  expect(in, "segment_strokes = 19 is not allowed: one stroke series per point column");
  in = basin_input_3d();
  in.aspect = 40.0;
  expect(in, "aspect = 40");
  in = basin_input_3d();
  in.dimensions = 4;
  expect(in, "dimensions = 4");
  in = basin_input_3d();
  in.segment_strokes[3][10] = 2.0;
  expect(in, "segment_strokes[3][10] = 2");
}

// The snake's signal per segment, from the engine's components: at the centre segment it is the
// engine's own paddle.stroke (WaveField::paddle_stroke_series, the same sum made independently
// here), to round-off; across a spread sea's width it changes (each component phased by
// k sin(theta) y).
TEST(CaseTank, SnakeSignalsOfTheSpreadF14s) {
  const auto& catalog = basintwin::cases::Catalog::builtin();
  basintwin::cases::CaseSpec spec = *catalog.find_case("F14s");
  spec.floater.reset();
  spec.solver.kind = basintwin::cases::SolverKind::kOpenFoam;
  spec.solver.dimensions = 3;
  spec.solver.mesh = "M10H2";
  spec.solver.aspect = 2.0;
  spec.duration = 40.0;
  spec.gauges = {"WG9", "WG1"};  // beyond the moving flap's deforming mesh (1.56 m here)
  const auto field = basintwin::sim::make_wave_field(spec);
  ASSERT_TRUE(field);
  const std::size_t n = 8001;
  const auto centre = field->paddle_stroke_series(0.0, 0.005, n);
  const auto mine = bf::snake_stroke_series(*field, 0.5 * spec.basin.width, 0.0, 0.005, n);
  double largest = 0.0, worst = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    largest = std::max(largest, std::abs(centre[i]));
    worst = std::max(worst, std::abs(centre[i] - mine[i]));
  }
  EXPECT_GT(largest, 0.1);
  EXPECT_LT(worst, 1e-12) << "largest " << largest;
  const bf::TankInput in = bf::tank_input(spec);
  EXPECT_EQ(in.dimensions, 3);
  EXPECT_DOUBLE_EQ(in.width, 30.0);
  ASSERT_EQ(in.segment_strokes.size(), static_cast<std::size_t>(bf::tank_y_cells(in)) + 1);
  // The side wall's segment is not the centre's (20 degrees of spreading).
  double diff = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    diff = std::max(diff, std::abs(in.segment_strokes[0][i] - in.stroke[i]));
  EXPECT_GT(diff, 0.02);
  // Every segment starts from rest too.
  for (const auto& x : in.segment_strokes) EXPECT_EQ(x.front(), 0.0);
  EXPECT_NO_THROW(bf::generate_tank(in));
}
