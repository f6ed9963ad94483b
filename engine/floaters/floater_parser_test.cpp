// The floater reader: the built-ins parse and round-trip through their canonical JSON; mass
// components combine by the parallel-axis theorem; a prototype-scale definition is Froude-
// scaled (lengths 1/lambda, masses and forces (rho_m / rho_p) / lambda^3, inertias
// (rho_m / rho_p) / lambda^5, spring stiffness (rho_m / rho_p) / lambda^2: Chakrabarti 1994,
// Offshore Structure Modeling, chapter 3); bad input names the field, value and rule.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/floaters/catalog.hpp"
#include "engine/floaters/floater_parser.hpp"
#include "tests/testing/closeness.hpp"

namespace bf = basintwin::floaters;
using nlohmann::json;

namespace {

json minimal() {
  return json::parse(
      R"({"id": "box", "mass": {"mass": 10, "cog": [0, 0, -0.1], "inertia": [1, 1, 1]},
    "reference_point": [0, 0, 0.1],
    "members": [{"name": "hull", "a": [0, 0, -0.5], "b": [0, 0, 0.2], "diameter": 0.2}],
    "mooring": {"lines": [{"name": "ML1", "anchor": [-3, 0], "fairlead": [-0.1, 0, -0.2],
                           "length": 3.2, "spring_stiffness": 50, "spring_length": 0.2}]}})");
}

bool mentions(const bf::FloaterParseResult& r, const std::string& text) {
  return r.message().find(text) != std::string::npos;
}

}  // namespace

TEST(FloaterParser, BuiltinsParseAndRoundTrip) {
  ASSERT_EQ(bf::builtin_floaters().size(), 2u);
  for (const char* id : {"tetrasub-1to40", "oc4-deepcwind-1to50"}) {
    const bf::FloaterSpec* f = bf::find_builtin_floater(id);
    ASSERT_NE(f, nullptr) << id;
    const json canonical = bf::to_json(*f);
    const auto again = bf::parse_floater(canonical);
    ASSERT_TRUE(again.ok()) << again.message();
    EXPECT_EQ(bf::to_json(*again.value).dump(), canonical.dump()) << id;
  }
  EXPECT_EQ(bf::find_builtin_floater("nope"), nullptr);
  EXPECT_NE(bf::builtin_floater_ids().find("tetrasub-1to40"), std::string::npos);
}

TEST(FloaterParser, TetrasubHasThePapersPublishedFacts) {
  const bf::FloaterSpec& f = *bf::find_builtin_floater("tetrasub-1to40");
  EXPECT_NEAR(f.body.mass, 150.0, 1e-9);  // "a total system mass of around 150 kg"
  ASSERT_EQ(f.lines.size(), 4u);
  EXPECT_EQ(f.lines[0].fairlead, f.lines[1].fairlead);  // ML1 and ML2 share the front fairlead
  EXPECT_NE(f.lines[2].fairlead, f.lines[3].fairlead);
  EXPECT_DOUBLE_EQ(f.lines[0].line.length, 4.5);
  EXPECT_DOUBLE_EQ(f.lines[2].line.length, 3.5);
  for (const auto& l : f.lines) {
    EXPECT_DOUBLE_EQ(l.line.diameter, 0.002);
    EXPECT_DOUBLE_EQ(l.line.mass_per_length, 0.00625);
    EXPECT_GT(l.line.spring_stiffness, 0.0);
  }
  EXPECT_EQ(f.plates.size(), 3u);
  int braces = 0;
  for (const auto& m : f.members) braces += m.name.find("brace") != std::string::npos;
  EXPECT_EQ(braces, 5);
}

TEST(FloaterParser, MassComponentsCombineByTheParallelAxisTheorem) {
  json doc = minimal();
  doc["mass"] = json::parse(R"({"components": [
      {"name": "a", "mass": 2, "cog": [1, 0, 0], "inertia": [0.1, 0.2, 0.3]},
      {"name": "b", "mass": 2, "cog": [-1, 0, 0]}]})");
  const auto r = bf::parse_floater(doc);
  ASSERT_TRUE(r.ok()) << r.message();
  const auto& b = r.value->body;
  EXPECT_DOUBLE_EQ(b.mass, 4.0);
  EXPECT_NEAR(b.cog.norm(), 0.0, 1e-15);
  EXPECT_NEAR(b.inertia(0, 0), 0.1, 1e-12);              // on the x axis: no arm
  EXPECT_NEAR(b.inertia(1, 1), 0.2 + 4.0 * 1.0, 1e-12);  // m d^2 for both
  EXPECT_NEAR(b.inertia(2, 2), 0.3 + 4.0 * 1.0, 1e-12);
}

TEST(FloaterParser, PrototypeScaleIsFroudeScaled) {
  json doc = minimal();
  doc["scale"] = {{"lambda", 50.0}, {"prototype_water_density", 1025.0}};
  const auto r = bf::parse_floater(doc);
  ASSERT_TRUE(r.ok()) << r.message();
  const bf::FloaterSpec& f = *r.value;
  const double ratio = 1000.0 / 1025.0;
  constexpr double kRel = 1e-12;  // pure arithmetic
  EXPECT_CLOSE(f.body.mass, 10.0 * ratio / std::pow(50.0, 3), kRel, 0.0);
  EXPECT_CLOSE(f.body.inertia(0, 0), 1.0 * ratio / std::pow(50.0, 5), kRel, 0.0);
  EXPECT_CLOSE(f.members[0].diameter, 0.2 / 50.0, kRel, 0.0);
  EXPECT_CLOSE(f.lines[0].line.length, 3.2 / 50.0, kRel, 0.0);
  EXPECT_CLOSE(f.lines[0].anchor_offset.x(), -3.0 / 50.0, kRel, 0.0);
  EXPECT_CLOSE(f.lines[0].line.spring_stiffness, 50.0 * ratio / 2500.0, kRel, 0.0);
  // Untouched defaults stay at model scale (they are not prototype numbers).
  EXPECT_DOUBLE_EQ(f.lines[0].line.axial_stiffness,
                   basintwin::mooring::LineParams{}.axial_stiffness);
  // OC4: 1.3473e7 + 249718 + 350000 kg at full scale.
  const bf::FloaterSpec& oc4 = *bf::find_builtin_floater("oc4-deepcwind-1to50");
  EXPECT_CLOSE(oc4.body.mass, (1.3473e7 + 249718.0 + 350000.0) * ratio / 125000.0, kRel, 0.0);
  EXPECT_CLOSE(oc4.lines[0].line.axial_stiffness, 7.536e8 * ratio / 125000.0, kRel, 0.0);
  EXPECT_CLOSE(oc4.design_depth, 4.0, kRel, 0.0);
}

TEST(FloaterParser, BadInputNamesTheField) {
  json doc = minimal();
  doc["members"][0]["diameter"] = -1;
  auto r = bf::parse_floater(doc);
  EXPECT_TRUE(mentions(r, "floater.members[0].diameter = -1 is not allowed: must be > 0 m"))
      << r.message();
  doc = minimal();
  doc["members"][0]["colour"] = "red";
  r = bf::parse_floater(doc);
  EXPECT_TRUE(mentions(r, "floater.members[0].colour = \"red\" is not allowed: unknown field"))
      << r.message();
  doc = minimal();
  doc["mooring"]["lines"].push_back(doc["mooring"]["lines"][0]);
  r = bf::parse_floater(doc);
  EXPECT_TRUE(mentions(r, "floater.mooring.lines[1].name = \"ML1\"")) << r.message();
  doc = minimal();
  doc.erase("mass");
  r = bf::parse_floater(doc);
  EXPECT_TRUE(mentions(r, "floater.mass is missing")) << r.message();
  doc = minimal();
  doc["mass"]["inertia"] = {1, -1, 1};
  r = bf::parse_floater(doc);
  EXPECT_TRUE(mentions(r, "body.inertia")) << r.message();
  doc = minimal();
  doc["mooring"]["lines"][0]["segments"] = 0;
  r = bf::parse_floater(doc);
  EXPECT_TRUE(mentions(r, "floater.mooring.lines[0].segments = 0")) << r.message();
}

// Every error of a definition is reported at once, each on its field: a read error does not
// hide the whole-body rules (inertia positive definite), and those rules name where the
// numbers are (issue 21).
TEST(FloaterParser, ReadErrorsAndBodyRulesAreReportedTogether) {
  json doc = minimal();
  doc["members"][0]["diameter"] = "wide";
  doc["mass"]["inertia"] = {1, -1, 1};
  doc["mooring"]["lines"][0]["segments"] = 0;
  const auto r = bf::parse_floater(doc);
  ASSERT_FALSE(r.ok());
  std::vector<std::string> fields;
  for (const auto& e : r.errors) fields.push_back(e.field);
  EXPECT_EQ(fields,
            (std::vector<std::string>{"floater.members[0].diameter",
                                      "floater.mooring.lines[0].segments", "floater.mass.inertia"}))
      << r.message();
  EXPECT_TRUE(mentions(r, "smallest principal moment")) << r.message();
}
