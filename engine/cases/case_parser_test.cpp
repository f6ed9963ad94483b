// Case validation: every field's rule gives an error naming the field, the value and what
// is allowed; unknown fields are errors; defaults are filled in and the canonical JSON
// round-trips.
#include <gtest/gtest.h>

#include <string>

#include "engine/cases/catalog.hpp"
#include "engine/cases/derived.hpp"
#include "tests/testing/case_expectations.hpp"

namespace bc = basintwin::cases;
using basintwin::testing::expect_case_error;
using basintwin::testing::parse_case;
using nlohmann::json;

namespace {

json minimal_focused() {
  return json::parse(R"({
    "name": "my-case",
    "wave": {"type": "focused", "hs": 0.2, "tp": 2.0, "focus_amplitude": 0.2}
  })");
}

}  // namespace

TEST(CaseParser, MinimalFocusedCaseGetsDocumentedDefaults) {
  const auto result = parse_case(minimal_focused());
  ASSERT_TRUE(result.ok()) << result.message();
  const bc::CaseSpec& c = *result.value;
  EXPECT_EQ(c.basin.id, bc::kDefaultBasinId);
  EXPECT_EQ(c.family, "my-case");
  EXPECT_DOUBLE_EQ(c.duration, 60.0);
  EXPECT_DOUBLE_EQ(c.output_rate_hz, 200.0);
  EXPECT_DOUBLE_EQ(c.wave.gamma, 3.3);
  EXPECT_DOUBLE_EQ(c.wave.focus_x, 7.73);  // the basin's floater position
  EXPECT_DOUBLE_EQ(c.wave.focus_y, 15.0);
  EXPECT_DOUBLE_EQ(c.wave.focus_time, 30.0);  // mid-run
  EXPECT_DOUBLE_EQ(c.wave.f_min_hz, 0.25);    // fp / 2
  EXPECT_DOUBLE_EQ(c.wave.f_max_hz, 1.25);    // 2.5 fp
  EXPECT_EQ(c.wave.n_frequencies, bc::minimum_frequency_count(0.25, 1.25, 120.0));
  EXPECT_EQ(c.wave.n_directions, 1);
  EXPECT_EQ(c.wave.generation, bc::Generation::kFlap);
  EXPECT_TRUE(c.wave.second_order);
  EXPECT_EQ(c.wave.stretching, bc::Stretching::kWheeler);
  EXPECT_EQ(c.gauges.size(), 10u);
}

TEST(CaseParser, CanonicalJsonRoundTripsAndNormalisesPhase) {
  json doc = minimal_focused();
  doc["wave"]["phase_deg"] = -180.0;
  const auto first = parse_case(doc);
  ASSERT_TRUE(first.ok()) << first.message();
  const std::string text = bc::canonical_text(*first.value);
  EXPECT_NE(text.find("\"phase_deg\":180.0"), std::string::npos) << text;
  const auto second = bc::Catalog::builtin().parse(text);
  ASSERT_TRUE(second.ok()) << second.message();
  EXPECT_EQ(bc::canonical_text(*second.value), text);
}

TEST(CaseParser, EveryCatalogueCaseRoundTrips) {
  for (const auto& c : bc::Catalog::builtin().cases()) {
    const auto again = bc::Catalog::builtin().parse(bc::canonical_text(c));
    ASSERT_TRUE(again.ok()) << c.name << ": " << again.message();
    EXPECT_EQ(bc::canonical_text(*again.value), bc::canonical_text(c));
    EXPECT_TRUE(bc::validate_case(c).empty()) << c.name;
  }
}

TEST(CaseParser, RangeErrorsNameFieldValueAndAllowedRange) {
  auto with = [](const std::string& key, const json& value) {
    json doc = minimal_focused();
    doc["wave"][key] = value;
    return doc;
  };
  expect_case_error(with("tp", -1.0), "wave.tp", {"-1", "0 < tp"});
  expect_case_error(with("hs", 0.0), "wave.hs", {"0 < hs"});
  expect_case_error(with("spreading_deg", 95.0), "wave.spreading_deg",
                    {"95", "0 <= spreading_deg < 90"});
  expect_case_error(with("focus_x", 25.0), "wave.focus_x", {"25", "inside the basin", "20"});
  expect_case_error(with("focus_y", -1.0), "wave.focus_y", {"inside the basin"});
  expect_case_error(with("gamma", 0.5), "wave.gamma", {"1 <= gamma"});
  expect_case_error(with("focus_amplitude", 1.0), "wave.focus_amplitude", {"breaking", "Miche"});
  expect_case_error(with("n_frequencies", 10), "wave.n_frequencies", {"10", "does not repeat"});
  expect_case_error(with("f_max_hz", 0.4), "wave.f_max_hz", {"0.4", "1/tp"});
  expect_case_error(with("generation", "piston"), "wave.generation", {"piston", "\"flap2\""});
  expect_case_error(with("focus_time", 100.0), "wave.focus_time", {"100", "duration"});
  expect_case_error(with("n_frequencies", 2.5), "wave.n_frequencies", {"integer"});
  expect_case_error(with("tp", "long"), "wave.tp", {"\"long\"", "a number"});
  {
    json doc = with("spreading_deg", 20.0);
    doc["wave"]["n_directions"] = 1;
    expect_case_error(doc, "wave.n_directions", {"3 <= n_directions"});
  }
}

TEST(CaseParser, UnknownFieldsAreErrors) {
  json doc = minimal_focused();
  doc["wave"]["spreding_deg"] = 20.0;
  expect_case_error(doc, "wave.spreding_deg", {"unknown field", "spreading_deg"});
  doc = minimal_focused();
  doc["colour"] = "blue";
  expect_case_error(doc, "colour", {"unknown field"});
}

TEST(CaseParser, MissingAndBadReferences) {
  json doc = minimal_focused();
  doc["wave"].erase("tp");
  expect_case_error(doc, "wave.tp", {"missing", "required"});
  doc = minimal_focused();
  doc["basin"] = "no-such-basin";
  expect_case_error(doc, "basin", {"no-such-basin", "dhi-deep-water-basin"});
  doc = minimal_focused();
  doc["gauges"] = json::array({"WG9", "WG5", "WG42"});
  expect_case_error(doc, "gauges[1]", {"WG5", "has none"});
  expect_case_error(doc, "gauges[2]", {"WG42", "WG9"});
  doc = minimal_focused();
  doc["name"] = "bad name!";
  expect_case_error(doc, "name", {"bad name!"});
  doc = minimal_focused();
  doc["floater"] = "no-such-floater";
  expect_case_error(doc, "floater", {"no-such-floater", "tetrasub-1to40"});
  doc = minimal_focused();
  doc["initial_offset"] = {{"pitch_deg", 3.0}};
  expect_case_error(doc, "initial_offset", {"only with a floater"});
  doc["floater"] = "tetrasub-1to40";
  doc["initial_offset"] = {{"pitch_deg", 45.0}};
  expect_case_error(doc, "initial_offset.pitch_deg", {"45", "30 degrees"});
}

TEST(CaseParser, FloaterAndInitialOffsetRoundTrip) {
  json doc = json::parse(R"({"name": "decay-pitch", "wave": {"type": "still"},
    "floater": "tetrasub-1to40", "initial_offset": {"pitch_deg": 3.0, "surge": 0.05}})");
  const auto result = parse_case(doc);
  ASSERT_TRUE(result.ok()) << result.message();
  const bc::CaseSpec& c = *result.value;
  ASSERT_TRUE(c.floater.has_value());
  EXPECT_EQ(*c.floater, "tetrasub-1to40");
  EXPECT_TRUE(c.floater_definition.empty());
  EXPECT_DOUBLE_EQ(c.initial_offset.pitch_deg, 3.0);
  EXPECT_DOUBLE_EQ(c.initial_offset.surge, 0.05);
  const auto again = bc::Catalog::builtin().parse(bc::canonical_text(c));
  ASSERT_TRUE(again.ok()) << again.message();
  EXPECT_EQ(bc::canonical_text(*again.value), bc::canonical_text(c));
  // A different offset is a different run.
  doc["initial_offset"]["pitch_deg"] = 4.0;
  EXPECT_NE(bc::canonical_text(*parse_case(doc).value), bc::canonical_text(c));
}

TEST(CaseParser, InlineFloaterIsValidatedAndRoundTrips) {
  json doc = json::parse(R"({"name": "own-floater", "wave": {"type": "still"},
    "floater": {"id": "spar", "mass": {"mass": 100, "cog": [0, 0, -0.5], "inertia": [20, 20, 2]},
                "reference_point": [0, 0, 0],
                "members": [{"name": "hull", "a": [0, 0, -1.5], "b": [0, 0, 0.3], "diameter": 0.3}]}})");
  const auto result = parse_case(doc);
  ASSERT_TRUE(result.ok()) << result.message();
  EXPECT_EQ(*result.value->floater, "spar");
  EXPECT_FALSE(result.value->floater_definition.empty());
  const auto again = bc::Catalog::builtin().parse(bc::canonical_text(*result.value));
  ASSERT_TRUE(again.ok()) << again.message();
  EXPECT_EQ(bc::canonical_text(*again.value), bc::canonical_text(*result.value));
  doc["floater"]["members"][0]["diameter"] = -0.3;
  const auto bad = parse_case(doc);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("floater.members[0].diameter = -0.3"), std::string::npos)
      << bad.message();
}

TEST(CaseParser, MalformedJsonNamesThePosition) {
  const auto result = bc::Catalog::builtin().parse("{\"name\": \"x\", \"wave\": ");
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.errors.front().field, "(document)");
  EXPECT_NE(result.message().find("valid JSON"), std::string::npos) << result.message();
}

// Found by fuzz/case_fuzz (fuzz/regressions/case/number-overflow.json): a number beyond
// double range made the parser throw instead of returning a field error. It is now an error
// on its field, and the rest of the case is still read (issue 21).
TEST(CaseParser, NonFiniteNumbersNameTheirField) {
  const auto result =
      bc::Catalog::builtin().parse(R"({"name": "x", "wave": {"type": "focused", "tp": 1e999,
          "hs": NaN, "focus_amplitude": 0.1}, "duration": -Infinity, "output_rate_hz": -5})");
  ASSERT_FALSE(result.ok());
  // One error each, on the field; nothing derived from the unknown tp (f_min_hz, n_frequencies).
  ASSERT_EQ(result.errors.size(), 4u) << result.message();
  EXPECT_EQ(result.errors[0].field, "wave.tp");
  EXPECT_NE(result.errors[0].message().find("wave.tp = 1e999 is not allowed: a finite number"),
            std::string::npos)
      << result.message();
  EXPECT_EQ(result.errors[1].field, "wave.hs");
  EXPECT_EQ(result.errors[1].value, "NaN");
  EXPECT_EQ(result.errors[2].field, "duration");
  EXPECT_EQ(result.errors[3].field, "output_rate_hz");  // a range error beside them
}

TEST(CaseParser, CollectsEveryErrorAtOnce) {
  json doc = minimal_focused();
  doc["wave"]["tp"] = -2.0;
  doc["duration"] = -5.0;
  const auto result = parse_case(doc);
  ASSERT_FALSE(result.ok());
  EXPECT_GE(result.errors.size(), 2u) << result.message();
}

// A field that fails to read (wrong type, unknown basin) no longer hides the range errors of
// the others, and rules that need the failed field stay silent (issue 21).
TEST(CaseParser, ReadErrorsAndRangeErrorsAreReportedTogether) {
  json doc = minimal_focused();
  doc["wave"]["tp"] = "long";   // a read error
  doc["duration"] = -5.0;       // a range error
  doc["wave"]["gamma"] = 50.0;  // another
  doc["wave"]["colour"] = 1;    // an unknown field
  auto result = parse_case(doc);
  ASSERT_FALSE(result.ok());
  std::vector<std::string> fields;
  for (const auto& e : result.errors) fields.push_back(e.field);
  EXPECT_EQ(fields, (std::vector<std::string>{"wave.tp", "wave.colour", "duration", "wave.gamma"}))
      << result.message();

  // An unknown basin: its rules (focus inside the basin, gauges) say nothing; others do.
  doc = minimal_focused();
  doc["basin"] = "nowhere";
  doc["wave"]["tp"] = -1.0;
  result = parse_case(doc);
  fields.clear();
  for (const auto& e : result.errors) fields.push_back(e.field);
  EXPECT_EQ(fields, (std::vector<std::string>{"basin", "wave.tp"})) << result.message();
}

TEST(CaseParser, InlineFloaterErrorsNameTheirField) {
  json doc = minimal_focused();
  doc["floater"] = json::parse(R"({"mass": {"mass": 10, "cog": [0, 0, 0], "inertia": [1, 1, 1]},
      "reference_point": [0, 0, 0],
      "members": [{"a": [0, 0, -1], "b": [0, 0, 1], "diameter": "wide"}]})");
  doc["duration"] = -5.0;
  const auto result = parse_case(doc);
  ASSERT_FALSE(result.ok());
  std::vector<std::string> fields;
  for (const auto& e : result.errors) fields.push_back(e.field);
  EXPECT_EQ(fields, (std::vector<std::string>{"floater.members[0].diameter", "duration"}))
      << result.message();

  // A NaN inside the floater and inside an array: one error each, on the element.
  std::string text = doc.dump();
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"\"wide\"", "NaN"},
                                 {"[1,1,1]", "[1,Infinity,1]"},
                                 {"-5.0", "60"}}) {
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from << " in " << text;
    text.replace(at, from.size(), to);
  }
  const auto nan = bc::Catalog::builtin().parse(text);
  fields.clear();
  for (const auto& e : nan.errors) fields.push_back(e.field);
  EXPECT_EQ(fields,
            (std::vector<std::string>{"floater.mass.inertia[1]", "floater.members[0].diameter"}))
      << nan.message();
}

TEST(CaseParser, RegularAndStillWater) {
  auto regular =
      json::parse(R"({"name": "reg", "wave": {"type": "regular", "height": 0.1, "period": 2.0}})");
  const auto r = parse_case(regular);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_DOUBLE_EQ(bc::derive(*r.value).eta_peak, 0.05);
  regular["wave"]["height"] = 2.0;
  expect_case_error(regular, "wave.height", {"breaking"});
  const auto still =
      parse_case(json::parse(R"({"name": "calm", "wave": {"type": "still"}, "duration": 10})"));
  ASSERT_TRUE(still.ok()) << still.message();
  EXPECT_EQ(bc::derive(*still.value).kp_deep, 0.0);
  // A still-water case has no wave parameters to give.
  expect_case_error(json::parse(R"({"name": "calm", "wave": {"type": "still", "tp": 2.0}})"),
                    "wave.tp", {"unknown field"});
}

TEST(CaseParser, InlineBasin) {
  json doc = minimal_focused();
  doc["basin"] = json::parse(R"({"id": "flume", "width": 1.0, "length": 40.0, "depth": 1.0,
      "gauges": [{"name": "G1", "x": 10.0, "y": 0.5}]})");
  doc["wave"]["focus_x"] = 20.0;
  doc["wave"]["focus_y"] = 0.5;
  doc["wave"]["hs"] = 0.1;
  doc["wave"]["focus_amplitude"] = 0.1;
  const auto result = parse_case(doc);
  ASSERT_TRUE(result.ok()) << result.message();
  EXPECT_EQ(result.value->gauges, std::vector<std::string>{"G1"});
  EXPECT_DOUBLE_EQ(result.value->basin.hinge_height, 0.0);
  doc["basin"]["hinge_height"] = 1.0;
  expect_case_error(doc, "basin.hinge_height", {"< depth"});
}

// One name table per enum (engine/waves/generation.hpp): case files have always written
// "extrapolation" for the linear extrapolation of the kinematics above the still water level,
// and the canonical text (the server's reuse key) keeps it; the wave model's own table used to
// call it "linear" (issue 21).
TEST(CaseParser, StretchingNamesAreTheCaseFilesNames) {
  json doc = minimal_focused();
  doc["wave"]["stretching"] = "extrapolation";
  const auto r = parse_case(doc);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value->wave.stretching, basintwin::waves::Stretching::kLinearExtrapolation);
  EXPECT_NE(bc::canonical_text(*r.value).find("\"stretching\":\"extrapolation\""),
            std::string::npos);
  EXPECT_EQ(basintwin::waves::to_string(basintwin::waves::Stretching::kLinearExtrapolation),
            "extrapolation");
  EXPECT_EQ(basintwin::waves::parse_stretching("extrapolation"),
            basintwin::waves::Stretching::kLinearExtrapolation);
  doc["wave"]["stretching"] = "linear";
  expect_case_error(doc, "wave.stretching",
                    {"\"linear\"", "one of \"wheeler\" \"vertical\" \"extrapolation\" \"none\""});
}
