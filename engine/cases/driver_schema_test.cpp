// The case schema's driver modes and user wave components (docs/drivers.md, docs/cases.md):
// each rule gives an error naming the field, the value and what is allowed; files are read
// only through the caller's reader (a spec sent to the server must be inline); the canonical
// text of a driven case round-trips, and the catalogue's canonical texts are unchanged by
// the driver modes (the server's reuse key: engine/cases/testdata/catalog-canonical.jsonl
// holds the texts written before driver modes existed, one case a line).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

#include "engine/cases/catalog.hpp"
#include "tests/testing/case_expectations.hpp"

namespace bc = basintwin::cases;
using basintwin::testing::expect_case_error;
using basintwin::testing::parse_case;
using nlohmann::json;

namespace {

json with_floater(const std::string& driver_json) {
  json doc = json::parse(R"({"name": "drv", "wave": {"type": "still"}, "floater": "tetrasub-1to40",
                             "duration": 20})");
  doc["driver"] = json::parse(driver_json);
  return doc;
}

// Files in memory, as a caller's reader would give them.
bc::FileReader memory_files(std::map<std::string, std::string> files) {
  return [files](const std::string& path) {
    const auto it = files.find(path);
    if (it == files.end()) throw std::runtime_error("no such file " + path);
    return it->second;
  };
}

void expect_round_trip(const bc::CaseSpec& spec) {
  const std::string text = bc::canonical_text(spec);
  const auto again = bc::Catalog::builtin().parse(text);
  ASSERT_TRUE(again.ok()) << again.message() << "\n" << text;
  EXPECT_EQ(bc::canonical_text(*again.value), text);
}

}  // namespace

TEST(DriverSchema, CatalogueCanonicalTextsAreUnchanged) {
  const char* root = std::getenv("BASINTWIN_SOURCE_DIR");
  ASSERT_NE(root, nullptr) << "BASINTWIN_SOURCE_DIR is set by basintwin_add_test";
  std::ifstream in(std::string(root) + "/engine/cases/testdata/catalog-canonical.jsonl");
  ASSERT_TRUE(in) << "missing golden file";
  std::vector<std::string> golden;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) golden.push_back(line);
  }
  const auto& cases = bc::Catalog::builtin().cases();
  ASSERT_EQ(cases.size(), golden.size());
  for (std::size_t i = 0; i < cases.size(); ++i) {
    EXPECT_EQ(cases[i].driver.mode, bc::DriverMode::kFree);
    EXPECT_EQ(bc::canonical_text(cases[i]), golden[i]) << cases[i].name;
  }
}

TEST(DriverSchema, FreeIsTheDefaultAndWritesNoDriverKey) {
  const auto r = parse_case(with_floater(R"({"mode": "free"})"));
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value->driver.mode, bc::DriverMode::kFree);
  EXPECT_FALSE(bc::to_json(*r.value).contains("driver"));
}

TEST(DriverSchema, SinusoidIsReadWithDefaultsAndRoundTrips) {
  const auto r = parse_case(with_floater(
      R"({"mode": "prescribed", "motion": {"type": "sinusoid", "dof": "heave", "amplitude": 0.02, "period": 1.5}})"));
  ASSERT_TRUE(r.ok()) << r.message();
  const bc::DriverSpec& d = r.value->driver;
  EXPECT_EQ(d.mode, bc::DriverMode::kPrescribed);
  EXPECT_EQ(d.datum, bc::MotionDatum::kEquilibrium);
  EXPECT_EQ(d.motion.type, bc::MotionType::kSinusoid);
  EXPECT_EQ(d.motion.dof, 2);
  EXPECT_DOUBLE_EQ(d.motion.amplitude, 0.02);
  EXPECT_DOUBLE_EQ(d.motion.period, 1.5);
  EXPECT_DOUBLE_EQ(d.motion.phase_deg, 0.0);
  EXPECT_DOUBLE_EQ(d.motion.ramp, 0.0);
  expect_round_trip(*r.value);
  EXPECT_EQ(bc::to_json(*r.value)["driver"]["motion"]["dof"], "heave");
}

TEST(DriverSchema, InlineTableAndFileTableGiveTheSameSpec) {
  const std::string csv = "time,heave,pitch\n0,0,0\n10,0.01,1\n20,0,0\n";
  const auto from_file = parse_case(
      with_floater(R"({"mode": "prescribed", "motion": {"type": "table", "file": "m.csv"}})"),
      memory_files({{"m.csv", csv}}));
  ASSERT_TRUE(from_file.ok()) << from_file.message();
  const auto from_rows = parse_case(with_floater(
      R"({"mode": "prescribed", "motion": {"type": "table", "table": [[0,0,0,0,0,0,0],[10,0,0,0.01,0,1,0],[20,0,0,0,0,0,0]]}})"));
  ASSERT_TRUE(from_rows.ok()) << from_rows.message();
  EXPECT_EQ(bc::canonical_text(*from_file.value), bc::canonical_text(*from_rows.value));
  expect_round_trip(*from_file.value);
}

TEST(DriverSchema, AFileWithoutAReaderAsksForTheInlineForm) {
  // What the server sees: it parses with no reader.
  expect_case_error(
      with_floater(R"({"mode": "prescribed", "motion": {"type": "table", "file": "m.csv"}})"),
      "driver.motion.file", {"\"m.csv\"", "server cannot name a file", "inline"});
  expect_case_error(
      with_floater(R"({"mode": "prescribed", "motion": {"type": "table", "file": "gone.csv"}})"),
      "driver.motion.file", {"a readable file", "no such file gone.csv"}, memory_files({}));
}

TEST(DriverSchema, RulesNameFieldValueAndAllowed) {
  expect_case_error(with_floater(R"({"mode": "dance"})"), "driver.mode",
                    {"\"dance\"", "mooring_only"});
  expect_case_error(with_floater(R"({"mode": "prescribed"})"), "driver.motion", {"required"});
  expect_case_error(
      with_floater(
          R"({"mode": "fixed", "motion": {"type": "sinusoid", "dof": "heave", "amplitude": 0.01, "period": 2}})"),
      "driver.motion", {"only with driver \"prescribed\" or \"mooring_only\""});
  expect_case_error(
      with_floater(
          R"({"mode": "prescribed", "motion": {"type": "sinusoid", "dof": "twist", "amplitude": 0.01, "period": 2}})"),
      "driver.motion.dof", {"\"twist\"", "\"surge\""});
  expect_case_error(
      with_floater(
          R"({"mode": "prescribed", "motion": {"type": "sinusoid", "dof": "pitch", "amplitude": 45, "period": 2}})"),
      "driver.motion.amplitude", {"= 45", "|amplitude| <= 30 degrees"});
  expect_case_error(
      with_floater(
          R"({"mode": "prescribed", "motion": {"type": "sinusoid", "dof": "surge", "amplitude": 0.01, "period": -2}})"),
      "driver.motion.period", {"= -2", "0 < period"});
  expect_case_error(
      with_floater(
          R"({"mode": "prescribed", "motion": {"type": "sinusoid", "dof": "surge", "amplitude": 0.01, "period": 2, "ramp": 50}})"),
      "driver.motion.ramp", {"= 50", "duration (20 s)"});
  expect_case_error(
      with_floater(
          R"({"mode": "prescribed", "motion": {"type": "table", "table": [[0,0,0,0,0,0,0],[10,0,0,0,0,0,0]]}})"),
      "driver.motion.table[1].time", {"= 10", "cover the run"});
  expect_case_error(
      with_floater(
          R"({"mode": "prescribed", "motion": {"type": "table", "table": [[0,0,0,0,0,0,0],[0,0,0,0,0,0,0],[20,0,0,0,0,0,0]]}})"),
      "driver.motion.table[1].time", {"times must increase"});
  expect_case_error(
      with_floater(
          R"({"mode": "prescribed", "motion": {"type": "table", "table": [[0,0,0,0,0,0,0],[20,0,0,2,0,0,0]]}})"),
      "driver.motion.table[1].heave", {"= 2", "|heave| <= 1 m"});
  expect_case_error(
      with_floater(
          R"({"mode": "prescribed", "motion": {"type": "table", "table": [[0,0,0,0,0,0],[20,0,0,0,0,0,0]]}})"),
      "driver.motion.table[0]", {"7 finite numbers"});
  expect_case_error(with_floater(R"({"mode": "fixed", "node_positions": true})"),
                    "driver.node_positions", {"only with driver \"mooring_only\""});
  expect_case_error(with_floater(R"({"mode": "fixed", "pose": 1})"), "driver.pose",
                    {"unknown field"});
  json no_floater = with_floater(R"({"mode": "fixed"})");
  no_floater.erase("floater");
  expect_case_error(no_floater, "driver.mode", {"\"fixed\"", "needs a floater"});
  json offset = with_floater(
      R"({"mode": "prescribed", "motion": {"type": "sinusoid", "dof": "surge", "amplitude": 0.01, "period": 2}})");
  offset["initial_offset"] = {{"pitch_deg", 2}};
  expect_case_error(offset, "initial_offset", {"only with driver \"free\" or \"fixed\""});
  // A fixed body may be held at an offset.
  json fixed = with_floater(R"({"mode": "fixed", "datum": "design"})");
  fixed["initial_offset"] = {{"pitch_deg", 2}};
  const auto ok = parse_case(fixed);
  ASSERT_TRUE(ok.ok()) << ok.message();
  expect_round_trip(*ok.value);
}

namespace {
json components_case(const std::string& wave_json) {
  json doc = json::parse(R"({"name": "comp", "duration": 40})");
  doc["wave"] = json::parse(wave_json);
  return doc;
}
}  // namespace

TEST(WaveComponentsSchema, ListInHzOrRadPerSecondAndTheCsvFileAgree) {
  const double w1 = 2.0 * std::numbers::pi * 0.5, w2 = 2.0 * std::numbers::pi * 0.75;
  json rad = components_case(R"({"type": "components", "components": []})");
  rad["wave"]["components"] =
      json::array({{{"omega", w1}, {"amplitude", 0.02}, {"phase_deg", 30}},
                   {{"omega", w2}, {"amplitude", 0.01}, {"direction_deg", 10}}});
  const auto a = parse_case(rad);
  ASSERT_TRUE(a.ok()) << a.message();
  const auto b = parse_case(components_case(
      R"({"type": "components", "components": [{"frequency_hz": 0.5, "amplitude": 0.02, "phase_deg": 30},
                                              {"frequency_hz": 0.75, "amplitude": 0.01, "direction_deg": 10}]})"));
  ASSERT_TRUE(b.ok()) << b.message();
  const auto c =
      parse_case(components_case(R"({"type": "components", "components_file": "c.csv"})"),
                 memory_files({{"c.csv",
                                "frequency_hz, amplitude, direction_deg, phase_deg\n"
                                "0.5, 0.02, 0, 30\n0.75, 0.01, 10, 0\n"}}));
  ASSERT_TRUE(c.ok()) << c.message();
  for (const auto* r : {&a, &b, &c}) {
    const auto& k = r->value->wave.components;
    ASSERT_EQ(k.size(), 2u);
    EXPECT_NEAR(k[0].omega, w1, 1e-15);
    EXPECT_NEAR(k[1].omega, w2, 1e-15);
    EXPECT_DOUBLE_EQ(k[0].phase_deg, 30.0);
    EXPECT_DOUBLE_EQ(k[1].direction_deg, 10.0);
    EXPECT_TRUE(r->value->wave.second_order);  // second order on top, as for every wave
    expect_round_trip(*r->value);
  }
}

TEST(WaveComponentsSchema, RecordBecomesComponentsOnTheRecordsGrid) {
  // A 40 s record of one 0.5 Hz wave of 0.03 m at the floater, sampled at 10 Hz.
  std::ostringstream csv;
  csv << "time,eta.WG9\n";
  for (int i = 0; i < 400; ++i) {
    const double t = 0.1 * i;
    csv << t << "," << 0.03 * std::cos(2.0 * std::numbers::pi * 0.5 * t) << "\n";
  }
  const auto r = parse_case(
      components_case(
          R"({"type": "components", "record": {"file": "wg9.csv", "f_min_hz": 0.2, "f_max_hz": 1.0}})"),
      memory_files({{"wg9.csv", csv.str()}}));
  ASSERT_TRUE(r.ok()) << r.message();
  const auto& k = r.value->wave.components;
  ASSERT_EQ(k.size(), 33u);  // bins 8 .. 40 of 1/40 Hz
  double a_max = 0.0;
  for (const auto& c : k) a_max = std::max(a_max, c.amplitude);
  EXPECT_NEAR(a_max, 0.03, 1e-7);  // the CSV above is written with 6 significant digits
  expect_round_trip(*r.value);
  // Shorter than the run: its components would repeat within it.
  json longer = components_case(R"({"type": "components", "record": {"file": "wg9.csv"}})");
  longer["duration"] = 60;
  expect_case_error(longer, "wave.record", {"at least as long as the run (60 s)"},
                    memory_files({{"wg9.csv", csv.str()}}));
}

TEST(WaveComponentsSchema, RulesNameFieldValueAndAllowed) {
  expect_case_error(components_case(R"({"type": "components"})"), "wave",
                    {"exactly one of components"});
  expect_case_error(
      components_case(R"({"type": "components", "components": [{"amplitude": 0.01}]})"),
      "wave.components[0].frequency_hz", {"exactly one of frequency_hz [Hz] or omega [rad/s]"});
  expect_case_error(
      components_case(
          R"({"type": "components", "components": [{"frequency_hz": 7, "amplitude": 0.01}]})"),
      "wave.components[0].frequency_hz", {"= 7", "<= 5 Hz"});
  expect_case_error(
      components_case(
          R"({"type": "components", "components": [{"frequency_hz": 0.5, "amplitude": 0.5}]})"),
      "wave.components[0].amplitude", {"= 0.5", "below breaking"});
  expect_case_error(
      components_case(
          R"({"type": "components", "components": [{"frequency_hz": 0.5, "amplitude": 0.01, "direction_deg": 120}]})"),
      "wave.components[0].direction_deg", {"= 120", "-90 < direction_deg < 90"});
  expect_case_error(
      components_case(
          R"({"type": "components", "components": [{"frequency_hz": 0.5, "amplitude": 0.01},
                                                                         {"frequency_hz": 0.7, "amplitude": 0.01}]})"),
      "wave.components", {"integer multiples of one step df"});
  expect_case_error(components_case(R"({"type": "components", "components_file": "c.csv"})"),
                    "wave.components_file", {"server cannot name a file", "\"components\""});
  expect_case_error(components_case(R"({"type": "components", "components_file": "c.csv"})"),
                    "wave.components_file", {"header column \"freq\" is unknown"},
                    memory_files({{"c.csv", "freq,amplitude\n0.5,0.01\n"}}));
  expect_case_error(components_case(R"({"type": "components", "components_file": "c.csv"})"),
                    "wave.components_file",
                    {"c.csv:3: column 2: cell 'x' in 'amplitude' is not a finite number"},
                    memory_files({{"c.csv", "frequency_hz,amplitude\n0.5,0.01\n0.6,x\n"}}));
  expect_case_error(
      components_case(R"({"type": "components", "record": {"elevation": [0, 0.01, 0, -0.01]}})"),
      "wave.record.dt", {"dt > 0 s"});
}
