// The calibration spec and parameter paths: paths resolve by number and by name, write where
// they read, and every bad input (a path the floater does not have, a field the schema does
// not know, bounds that exclude the initial value or that the floater reader refuses, a
// target channel the record does not have, a missing CSV file, a case that brings its own
// floater) is a FieldError naming the spec field, the value and what is allowed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>

#include "server/calibration/floater_folder.hpp"
#include "server/calibration/param_path.hpp"
#include "server/calibration/spec.hpp"
#include "server/calibration/test_floaters.hpp"
#include "tests/testing/temp_dir.hpp"

namespace cal = basintwin::calibration;
namespace ct = basintwin::calibration::testing;
using nlohmann::json;

namespace {

// A valid spec: one parameter, one heave decay record simulated from the truth.
json base_spec() {
  return {
      {"name", "spec test"},
      {"floater", ct::spar()},
      {"parameters", {{{"path", "heave_plates[plate].axial_cd"}, {"lower", 1.0}, {"upper", 10.0}}}},
      {"targets",
       {{{"name", "heave decay"},
         {"type", "record"},
         {"case", ct::decay_case("heave-decay", {{"heave", 0.05}}, 6.0, 5.0)},
         {"channels", {"heave"}},
         {"measured", {{"simulate", ct::spar(5.0)}}}}}}};
}

// The error on `field`, or an empty string (with the list of errors in the failure message).
std::string error_on(const cal::CalibrationSpec* ok,
                     const std::vector<basintwin::cases::FieldError>& errors,
                     const std::string& field) {
  EXPECT_EQ(ok, nullptr) << "the spec was accepted";
  std::string all;
  for (const auto& e : errors) {
    all += e.message() + "\n";
    if (e.field == field) return e.message();
  }
  ADD_FAILURE() << "no error on " << field << "; errors:\n" << all;
  return "";
}

std::string parse_error(const json& spec, const std::string& field,
                        const std::optional<std::filesystem::path>& dir = {}) {
  const auto r = cal::parse_calibration_spec(spec, dir);
  return error_on(r.ok() ? &*r.value : nullptr, r.errors, field);
}

TEST(ParameterPath, ResolvesByNumberAndByNameAndWritesWhereItReads) {
  json doc = ct::spar(4.0, 40.0, 10.0, -0.7, true);
  EXPECT_EQ(
      cal::read_parameter(doc, cal::parse_parameter_path("heave_plates[plate copy].axial_cd")),
      4.0);
  EXPECT_EQ(cal::read_parameter(doc, cal::parse_parameter_path("mass.cog[2]")), -0.7);
  EXPECT_EQ(cal::read_parameter(doc, cal::parse_parameter_path("damping.linear[4]")), 10.0);
  cal::write_parameter(doc, cal::parse_parameter_path("heave_plates[1].axial_cd"), 6.5);
  EXPECT_EQ(doc["heave_plates"][1]["axial_cd"], 6.5);
  EXPECT_EQ(doc["heave_plates"][0]["axial_cd"], 4.0);
  // A field the definition leaves to its default reads as absent and is created on write.
  EXPECT_FALSE(cal::read_parameter(doc, cal::parse_parameter_path("members[hull].ca")).has_value());
  cal::write_parameter(doc, cal::parse_parameter_path("members[hull].ca"), 0.9);
  EXPECT_EQ(doc["members"][0]["ca"], 0.9);
  // A missing damping block is zero damping: written as six numbers.
  doc.erase("damping");
  cal::write_parameter(doc, cal::parse_parameter_path("damping.quadratic[2]"), 7.0);
  EXPECT_EQ(doc["damping"]["quadratic"], json::array({0.0, 0.0, 7.0, 0.0, 0.0, 0.0}));
}

TEST(ParameterPath, BadPathsSayWhy) {
  const json doc = ct::spar();
  auto message = [&](const std::string& text) {
    try {
      cal::read_parameter(doc, cal::parse_parameter_path(text));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(message("members[").find("without its ']'"), std::string::npos);
  EXPECT_NE(message("mass..cog").find("empty field name"), std::string::npos);
  EXPECT_NE(message("members[tank].cd").find("no element named \"tank\" (names: hull)"),
            std::string::npos);
  EXPECT_NE(message("members[3].cd").find("out of range"), std::string::npos);
  EXPECT_NE(
      message("mass.components[0].mass").find("mass.components is not in the floater definition"),
      std::string::npos);
  EXPECT_NE(message("mass.cog").find("not a number"), std::string::npos);
}

TEST(CalibrationSpec, AValidSpecReads) {
  const auto r = cal::parse_calibration_spec(base_spec());
  ASSERT_TRUE(r.ok()) << r.message();
  const auto& s = *r.value;
  EXPECT_EQ(s.calibrated_id, "test-spar-cal");
  ASSERT_EQ(s.parameters.size(), 1u);
  EXPECT_EQ(s.parameters[0].initial, 4.0);  // from the definition
  EXPECT_EQ(s.parameters[0].scale, 4.0);    // |initial|
  ASSERT_EQ(s.targets.size(), 1u);
  ASSERT_EQ(s.targets[0].series.size(), 1u);
  EXPECT_EQ(s.targets[0].series[0].channel, "heave");
  EXPECT_EQ(s.targets[0].measured.front().size(), 31u);  // 0 .. 6 s at 5 Hz
}

TEST(CalibrationSpec, UnknownPathsNameTheParameter) {
  json s = base_spec();
  s["parameters"][0]["path"] = "heave_plates[plate].axial_cdd";
  const std::string e = parse_error(s, "parameters[0].path");
  EXPECT_NE(e.find("\"heave_plates[plate].axial_cdd\""), std::string::npos) << e;
  EXPECT_NE(e.find("floater.heave_plates[0].axial_cdd = "), std::string::npos) << e;
  EXPECT_NE(e.find("is not allowed: unknown field; known fields here: axial_ca, axial_cd,"),
            std::string::npos)
      << e;
  s["parameters"][0]["path"] = "heave_plates[front].axial_cd";
  EXPECT_NE(parse_error(s, "parameters[0].path").find("no element named \"front\" (names: plate)"),
            std::string::npos);
}

TEST(CalibrationSpec, BoundsMustContainTheInitialValueAndSuitTheReader) {
  json s = base_spec();
  s["parameters"][0]["lower"] = 5.0;
  const std::string e = parse_error(s, "parameters[0].lower");
  EXPECT_NE(e.find("= 4 must be within [lower, upper] = [5, 10]"), std::string::npos) << e;
  s["parameters"][0]["initial"] = 12.0;
  EXPECT_NE(
      parse_error(s, "parameters[0].initial").find("parameters[0].initial = 12 is not allowed"),
      std::string::npos);
  s = base_spec();
  s["parameters"][0]["lower"] = -1.0;  // a drag coefficient must be >= 0
  const std::string r = parse_error(s, "parameters[0].lower");
  EXPECT_NE(r.find("floater.heave_plates[0].axial_cd = -1.0 is not allowed: must be >= 0"),
            std::string::npos)
      << r;
  s = base_spec();
  s["parameters"][0]["upper"] = 0.5;
  EXPECT_NE(parse_error(s, "parameters[0].upper").find("> lower = 1"), std::string::npos);
}

TEST(CalibrationSpec, TargetsNamingMissingChannelsOrFilesAreErrors) {
  json s = base_spec();
  s["targets"][0]["channels"] = {"heave", "heavee"};
  const std::string e = parse_error(s, "targets[0].channels");
  EXPECT_NE(
      e.find("targets[0].channels = \"heavee\" is not allowed: a channel of the measured record"),
      std::string::npos)
      << e;
  EXPECT_NE(e.find("surge"), std::string::npos) << "lists the channels it has: " << e;

  basintwin::testing::TempDir dir;
  s = base_spec();
  s["targets"][0]["measured"] = {{"csv", "no-such-record.csv"}};
  const std::string f = parse_error(s, "targets[0].measured.csv", dir.path());
  EXPECT_NE(f.find("no-such-record.csv"), std::string::npos) << f;

  s = base_spec();
  s["targets"][0]["case"]["floater"] = "tetrasub-1to40";
  EXPECT_NE(parse_error(s, "targets[0].case.floater").find("candidate floater"), std::string::npos);

  s = base_spec();
  s["targets"][0]["case"]["duration"] = -1;
  parse_error(s, "targets[0].case.duration");

  s = base_spec();
  s["targets"][0]["type"] = "natural_period";
  s["targets"][0].erase("channels");
  s["targets"][0]["channel"] = "elevation";
  EXPECT_NE(parse_error(s, "targets[0].channel").find("a motion channel"), std::string::npos);
}

TEST(CalibrationSpec, UnknownFieldsAndBadSettingsAreErrors) {
  json s = base_spec();
  s["solver"] = {{"max_iterations", 0}, {"tolerance", 1}};
  parse_error(s, "solver.max_iterations");
  parse_error(s, "solver.tolerance");
  s = base_spec();
  s["calibrated_id"] = "tetrasub-1to40";
  parse_error(s, "calibrated_id");
  s = base_spec();
  s["floater"] = "no-such-floater";
  EXPECT_NE(parse_error(s, "floater").find("tetrasub-1to40"), std::string::npos);
}

TEST(CalibrationSpec, ABuiltInFloaterIsEditedInItsShippedDocument) {
  // The shipped file's component names and mass components are there to be named.
  json s = base_spec();
  s["floater"] = "tetrasub-1to40";
  s["parameters"] = {{{"path", "mass.components[2].cog[0]"}, {"lower", -0.1}, {"upper", 0.1}},
                     {{"path", "mooring.lines[ML1].anchor[0]"}, {"lower", -6.0}, {"upper", 0.0}}};
  s["targets"][0]["measured"] = {{"simulate", "tetrasub-1to40"}};
  s["targets"][0]["case"]["duration"] = 1.0;
  const auto r = cal::parse_calibration_spec(s);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value->parameters[0].initial, -0.03);
  EXPECT_EQ(r.value->calibrated_id, "tetrasub-1to40-cal");
}

}  // namespace

namespace {

// A valid pair spec: the spar in a short focused group, heave and pitch parts, measured with
// the spar itself.
json pair_spec() {
  json s = base_spec();
  s["targets"] = {{{"name", "pair"},
                   {"type", "pair"},
                   {"case", ct::focused_case("group", 20.0, 5.0)},
                   {"channels", {"heave", "pitch"}},
                   {"parts", {"odd", "even_sub"}},
                   {"window", {5.0, 15.0}},
                   {"measured", {{"simulate", ct::spar()}}}}};
  return s;
}

json ratio_target(const std::string& type) {
  return {
      {"name", type},       {"type", type},       {"case", ct::focused_case("group", 20.0, 5.0)},
      {"channel", "heave"}, {"part", "even_sub"}, {"value", 0.1},
      {"uncertainty", 0.01}};
}

}  // namespace

TEST(CalibrationSpec, PairTargetsReadTheirSeriesOnTheSimulationsTimes) {
  const auto r = cal::parse_calibration_spec(pair_spec());
  ASSERT_TRUE(r.ok()) << r.message();
  const auto& t = r.value->targets.at(0);
  EXPECT_EQ(t.type, cal::TargetType::kPair);
  ASSERT_EQ(t.series.size(), 4u);  // channels x parts
  EXPECT_EQ(t.series[1].label(), "heave.even_sub");
  EXPECT_EQ(t.series[2].label(), "pitch.odd");
  EXPECT_EQ(t.measured.front().size(), 51u);  // 5 .. 15 s at 5 Hz
  // The crest and its trough twin are two cases, run once per evaluation.
  ASSERT_EQ(r.value->cases.size(), 2u);
  EXPECT_EQ(r.value->cases[t.trough_case_index].wave.phase_deg, 180.0);
  EXPECT_EQ(r.value->cases[t.case_index].wave.phase_deg, 0.0);
}

TEST(CalibrationSpec, PairFieldErrorsNameTheField) {
  {  // a pair needs waves
    json s = pair_spec();
    s["targets"][0]["case"] = ct::decay_case("still", {{"heave", 0.05}}, 6.0, 5.0);
    const std::string e = parse_error(s, "targets[0].case.wave.type");
    EXPECT_NE(e.find("a wave"), std::string::npos) << e;
  }
  {  // parts of the decomposition or the records only
    json s = pair_spec();
    s["targets"][0]["parts"] = {"odd", "odd_sub"};
    const std::string e = parse_error(s, "targets[0].parts");
    EXPECT_NE(e.find("\"odd_sub\" is not allowed: one of odd, even, even_sub, even_super"),
              std::string::npos)
        << e;
  }
  {  // a measured pair has both records
    json s = pair_spec();
    s["targets"][0]["measured"] = {{"crest", {{"csv", "crest.csv"}}}};
    const std::string e = parse_error(s, "targets[0].measured.trough");
    EXPECT_NE(e.find("a measured pair"), std::string::npos) << e;
  }
  {  // a channel the measured pair does not have
    json s = pair_spec();
    s["targets"][0]["channels"] = {"heave", "tension.ML1"};
    const std::string e = parse_error(s, "targets[0].channels");
    EXPECT_NE(e.find("\"tension.ML1\" is not allowed: a channel of the measured pair"),
              std::string::npos)
        << e;
  }
  {  // an uncertainty for every series
    json s = pair_spec();
    s["targets"][0]["uncertainty"] = {{"heave", 1e-3}};
    const std::string e = parse_error(s, "targets[0].uncertainty");
    EXPECT_NE(e.find("pitch.odd"), std::string::npos) << "names the series without one: " << e;
  }
  {  // a catalogue case by name
    json s = pair_spec();
    s["targets"][0]["case"] = "F99";
    const std::string e = parse_error(s, "targets[0].case");
    EXPECT_NE(e.find("the name of a catalogue case (F11"), std::string::npos) << e;
  }
  {  // a catalogue case to start from, by name
    json s = pair_spec();
    s["targets"][0]["case"] = {{"catalog_case", "F12"}, {"duration", 20}};
    const std::string e = parse_error(s, "targets[0].case.catalog_case");
    EXPECT_NE(e.find("\"F12\" is not allowed: the name of a catalogue case"), std::string::npos)
        << e;
  }
  {  // a simulated pair or two records, not both
    json s = pair_spec();
    s["targets"][0]["measured"]["crest"] = {{"csv", "crest.csv"}};
    const std::string e = parse_error(s, "targets[0].measured");
    EXPECT_NE(e.find("not both"), std::string::npos) << e;
  }
  {  // the window inside the measurement and the run
    json s = pair_spec();
    s["targets"][0]["window"] = {5.0, 25.0};
    const std::string e = parse_error(s, "targets[0].window");
    EXPECT_NE(e.find("inside both the measured pair"), std::string::npos) << e;
  }
}

TEST(CalibrationSpec, PeakAndChannelRatioFieldErrorsNameTheField) {
  auto spec_with = [](const json& target) {
    json s = base_spec();
    s["targets"] = {target};
    return s;
  };
  {  // the numerator's part is required
    json t = ratio_target("peak_ratio");
    t.erase("part");
    EXPECT_NE(parse_error(spec_with(t), "targets[0].part").find("required"), std::string::npos);
  }
  {  // a raw record is not a part of the summary
    json t = ratio_target("peak_ratio");
    t["part"] = "crest";
    const std::string e = parse_error(spec_with(t), "targets[0].part");
    EXPECT_NE(e.find("\"crest\" is not allowed: one of odd, even, even_sub, even_super"),
              std::string::npos)
        << e;
  }
  {  // two different parts
    json t = ratio_target("peak_ratio");
    t["reference_part"] = "even_sub";
    EXPECT_NE(parse_error(spec_with(t), "targets[0].reference_part").find("a part other than"),
              std::string::npos);
  }
  {  // a channel the runs record (the spar has no lines)
    json t = ratio_target("peak_ratio");
    t["channel"] = "tension.ML3";
    const std::string e = parse_error(spec_with(t), "targets[0].channel");
    EXPECT_NE(e.find("a channel the case's runs record (it has: eta.WG9, surge"), std::string::npos)
        << e;
  }
  {  // channel_ratio: the denominator's channel is required, and differs
    json t = ratio_target("channel_ratio");
    EXPECT_NE(parse_error(spec_with(t), "targets[0].reference_channel").find("required"),
              std::string::npos);
    t["reference_channel"] = "heave";
    EXPECT_NE(parse_error(spec_with(t), "targets[0].reference_channel")
                  .find("a channel other than \"channel\""),
              std::string::npos);
    t["reference_channel"] = "pitch";
    t["reference_part"] = "odd";
    EXPECT_NE(parse_error(spec_with(t), "targets[0].reference_part").find("one part"),
              std::string::npos);
  }
  {  // fields of other target types
    json t = ratio_target("peak_ratio");
    t["channels"] = {"heave"};
    EXPECT_NE(parse_error(spec_with(t), "targets[0].channels").find("only for a record or pair"),
              std::string::npos);
    json d = base_spec()["targets"][0];
    d["part"] = "odd";
    EXPECT_NE(parse_error(spec_with(d), "targets[0].part").find("only for a peak_ratio"),
              std::string::npos);
  }
  {  // a feature of a still-water case has no pair
    json t = ratio_target("channel_ratio");
    t["reference_channel"] = "pitch";
    t["case"] = ct::decay_case("still", {{"heave", 0.05}}, 6.0, 5.0);
    EXPECT_NE(parse_error(spec_with(t), "targets[0].case.wave.type").find("trough twin"),
              std::string::npos);
  }
  {  // the uncertainty is a number
    json t = ratio_target("peak_ratio");
    t["uncertainty"] = {{"heave", 0.01}};
    EXPECT_NE(parse_error(spec_with(t), "targets[0].uncertainty").find("> 0"), std::string::npos);
  }
}

TEST(CalibrationSpec, TiedPathsTakeTheParametersValue) {
  json s = base_spec();
  s["floater"] = ct::spar(4.0, 40.0, 10.0, -0.7, true);
  s["parameters"][0]["tied"] = {"heave_plates[plate copy].axial_cd"};
  const auto r = cal::parse_calibration_spec(s);
  ASSERT_TRUE(r.ok()) << r.message();
  const auto c = cal::make_candidate(*r.value, {6.5});
  EXPECT_EQ(c.document["heave_plates"][0]["axial_cd"], 6.5);
  EXPECT_EQ(c.document["heave_plates"][1]["axial_cd"], 6.5);
  s["parameters"][0]["tied"] = {"heave_plates[plate copy].axial_cdd"};
  EXPECT_NE(parse_error(s, "parameters[0].tied[0]").find("unknown field; known fields here"),
            std::string::npos);
  s["parameters"][0]["tied"] = {"heave_plates[plate].axial_cd"};
  EXPECT_NE(parse_error(s, "parameters[0].tied[0]").find("a path no other parameter has"),
            std::string::npos);
}

// The shipped showcase spec and its calibrated floater stay readable (docs/calibration.md,
// "Showcase"): the spec's targets all carry values, so reading it runs nothing; the floater
// folder registers the calibrated floater by its id, with the fitted values written in.
TEST(CalibrationSpec, TheShowcaseSpecAndItsCalibratedFloaterRead) {
  const char* src = std::getenv("BASINTWIN_SOURCE_DIR");
  ASSERT_NE(src, nullptr) << "BASINTWIN_SOURCE_DIR (set by CTest)";
  const std::filesystem::path examples = std::filesystem::path(src) / "docs/examples";
  std::ifstream in(examples / "tetrasub-showcase.json");
  ASSERT_TRUE(in);
  const auto r = cal::parse_calibration_spec(json::parse(in), examples);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value->parameters.size(), 6u);
  EXPECT_EQ(r.value->targets.size(), 6u);
  EXPECT_EQ(r.value->cases.size(), 4u);  // two decays, F11 and its trough twin
  for (const auto& c : r.value->cases)
    EXPECT_NE(c.name.rfind("F14", 0), 0u) << "F14 is the hold-out";
  const auto folder = cal::read_floater_folder(examples / "floaters");
  const auto* e = folder.find("tetrasub-1to40-cal");
  ASSERT_NE(e, nullptr) << folder.ids();
  EXPECT_EQ(e->document["mooring"]["lines"][0]["spring_stiffness"],
            e->document["mooring"]["lines"][1]["spring_stiffness"]);         // tied
  EXPECT_NE(e->document["mooring"]["lines"][2]["spring_stiffness"], 300.0);  // fitted
}
