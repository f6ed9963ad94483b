// The case schema's solver field (docs/cfd.md, docs/cases.md): the engine is the default and
// writes no "solver" key (every engine case keeps its canonical text, the server's reuse
// key); an "openfoam" solver is read with its defaults, round-trips and changes the
// canonical text; every rule the tank imposes is an error naming the field, the value and
// what is allowed.
#include <gtest/gtest.h>

#include <string>

#include "engine/cases/catalog.hpp"
#include "tests/testing/case_expectations.hpp"

namespace bc = basintwin::cases;
using basintwin::testing::expect_case_error;
using basintwin::testing::parse_case;
using nlohmann::json;

namespace {

json tank_case(const std::string& solver_json) {
  json doc = json::parse(R"({"name": "tank", "duration": 40,
      "wave": {"type": "focused", "hs": 0.218, "tp": 2.245, "focus_amplitude": 0.245,
               "focus_x": 7.73, "focus_time": 30}})");
  doc["solver"] = json::parse(solver_json);
  return doc;
}

}  // namespace

TEST(SolverSchema, EngineIsTheDefaultAndWritesNoSolverKey) {
  json doc = tank_case(R"({"kind": "engine"})");
  const auto explicit_engine = parse_case(doc);
  ASSERT_TRUE(explicit_engine.ok()) << explicit_engine.message();
  EXPECT_EQ(explicit_engine.value->solver.kind, bc::SolverKind::kEngine);
  EXPECT_FALSE(bc::to_json(*explicit_engine.value).contains("solver"));
  doc.erase("solver");
  const auto implicit_engine = parse_case(doc);
  ASSERT_TRUE(implicit_engine.ok());
  EXPECT_EQ(bc::canonical_text(*explicit_engine.value), bc::canonical_text(*implicit_engine.value));
}

TEST(SolverSchema, OpenFoamWithDefaultsRoundTripsAndChangesTheKey) {
  const auto r = parse_case(tank_case(R"({"kind": "openfoam"})"));
  ASSERT_TRUE(r.ok()) << r.message();
  const bc::SolverSpec& s = r.value->solver;
  EXPECT_EQ(s.kind, bc::SolverKind::kOpenFoam);
  EXPECT_EQ(s.mesh, "M40H4");
  EXPECT_EQ(s.dimensions, 2);
  EXPECT_EQ(s.ranks, 1);
  EXPECT_EQ(s.flap, "moving");
  EXPECT_DOUBLE_EQ(s.max_courant, 0.5);
  // A 2D tank writes no aspect (the 3D cells' dy / dx): its canonical text is as before.
  EXPECT_FALSE(bc::to_json(*r.value)["solver"].contains("aspect"));
  const std::string text = bc::canonical_text(*r.value);
  const auto again = parse_case(json::parse(text));
  ASSERT_TRUE(again.ok()) << again.message();
  EXPECT_EQ(bc::canonical_text(*again.value), text);
  // Every setting is part of the canonical text (the reuse key).
  const auto other = parse_case(tank_case(R"({"kind": "openfoam", "mesh": "M75H4", "ranks": 2})"));
  ASSERT_TRUE(other.ok()) << other.message();
  EXPECT_NE(bc::canonical_text(*other.value), text);
  EXPECT_EQ(bc::to_json(*other.value)["solver"]["mesh"], "M75H4");
  EXPECT_EQ(bc::to_json(*other.value)["solver"]["ranks"], 2);
  const auto engine = parse_case(tank_case(R"({"kind": "engine"})"));
  EXPECT_NE(bc::canonical_text(*engine.value), text);
  // The 3D tank's aspect is part of its key.
  const auto a4 = parse_case(tank_case(R"({"kind": "openfoam", "dimensions": 3})"));
  const auto a2 = parse_case(tank_case(R"({"kind": "openfoam", "dimensions": 3, "aspect": 2})"));
  ASSERT_TRUE(a4.ok() && a2.ok()) << a4.message() << a2.message();
  EXPECT_EQ(bc::to_json(*a4.value)["solver"]["aspect"], 4.0);
  EXPECT_NE(bc::canonical_text(*a4.value), bc::canonical_text(*a2.value));
  const auto a2again = parse_case(json::parse(bc::canonical_text(*a2.value)));
  ASSERT_TRUE(a2again.ok()) << a2again.message();
  EXPECT_DOUBLE_EQ(a2again.value->solver.aspect, 2.0);
}

TEST(SolverSchema, EachRuleNamesItsField) {
  expect_case_error(tank_case(R"({"kind": "fluent"})"), "solver.kind",
                    {"\"fluent\"", "\"engine\"", "\"openfoam\""});
  expect_case_error(tank_case(R"({"mesh": "M40H4"})"), "solver.kind", {"required"});
  expect_case_error(tank_case(R"({"kind": "engine", "mesh": "M40H4"})"), "solver.mesh",
                    {"only with \"kind\": \"openfoam\""});
  expect_case_error(tank_case(R"({"kind": "openfoam", "mesh": "M40"})"), "solver.mesh",
                    {"\"M40\"", "cells per peak wavelength (8..1000)", "cells per Hs (1..64)"});
  expect_case_error(tank_case(R"({"kind": "openfoam", "dimensions": 1})"), "solver.dimensions",
                    {"= 1", "2 (a flume", "3 (the basin's width"});
  expect_case_error(tank_case(R"({"kind": "openfoam", "dimensions": 3, "aspect": 0.5})"),
                    "solver.aspect", {"= 0.5", "1 <= aspect <= 32"});
  expect_case_error(tank_case(R"({"kind": "openfoam", "aspect": 2})"), "solver.aspect",
                    {"only with \"dimensions\": 3"});
  expect_case_error(tank_case(R"({"kind": "openfoam", "ranks": 0})"), "solver.ranks",
                    {"= 0", "1..64"});
  expect_case_error(tank_case(R"({"kind": "openfoam", "flap": "piston"})"), "solver.flap",
                    {"\"piston\"", "\"moving\"", "\"emulated\""});
  expect_case_error(tank_case(R"({"kind": "openfoam", "max_courant": 2})"), "solver.max_courant",
                    {"= 2", "0 < max_courant <= 1"});
  expect_case_error(tank_case(R"({"kind": "openfoam", "colour": "blue"})"), "solver.colour", {});
  expect_case_error(tank_case(R"("openfoam")"), "solver", {"an object"});

  json floater = tank_case(R"({"kind": "openfoam"})");
  floater["floater"] = "tetrasub-1to40";
  expect_case_error(floater, "floater",
                    {"\"tetrasub-1to40\"", "with solver \"openfoam\"", "no floater"});
  json spread = tank_case(R"({"kind": "openfoam"})");
  spread["wave"]["spreading_deg"] = 20;
  spread["wave"]["n_directions"] = 15;
  expect_case_error(spread, "wave.spreading_deg", {"= 20", "dimensions 2", "\"dimensions\": 3"});
  // The 3D tank takes the spread sea.
  spread["solver"]["dimensions"] = 3;
  const auto spread3 = parse_case(spread);
  ASSERT_TRUE(spread3.ok()) << spread3.message();
  EXPECT_EQ(spread3.value->solver.dimensions, 3);
  json ideal = tank_case(R"({"kind": "openfoam"})");
  ideal["wave"]["generation"] = "ideal";
  expect_case_error(ideal, "wave.generation", {"\"ideal\"", "paddle signal"});
  json still =
      json::parse(R"({"name": "s", "wave": {"type": "still"}, "solver": {"kind": "openfoam"}})");
  expect_case_error(still, "wave.type", {"\"still\"", "made by the paddle"});
}
