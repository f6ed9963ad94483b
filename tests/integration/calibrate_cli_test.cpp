// `basintwin-server calibrate` driven as a user would: a spec file whose measurement is a CSV
// record in the same folder (written here from a run of the truth floater with
// `basintwin-server simulate`), the fit, and its three output files. Bad input ends with one
// clear message naming the spec field and exit code 1.
// Source of truth: the engine itself (a synthetic measurement); tolerance 1 % on the one
// recovered parameter, the bound.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include "engine/io/csv.hpp"
#include "server/calibration/test_floaters.hpp"
#include "tests/testing/closeness.hpp"
#include "tests/testing/process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace bt = basintwin::testing;
namespace ct = basintwin::calibration::testing;
using nlohmann::json;

namespace {

class CalibrateCli : public bt::TempDirTest {
 protected:
  bt::ProcessResult run(const std::vector<std::string>& args) {
    return bt::run_process(bt::project_binary("basintwin-server"), args);
  }
  std::string path(const std::string& name) { return (temp_path() / name).string(); }
  void write(const std::string& name, const std::string& text) {
    std::ofstream(path(name)) << text;
  }
  std::string read(const std::string& name) {
    std::ifstream in(path(name));
    return {std::istreambuf_iterator<char>(in), {}};
  }
};

TEST_F(CalibrateCli, FitsAPlateDragToAMeasuredCsvRecordAndWritesItsOutputs) {
  // The "measurement": the truth spar (plate drag 5.5) in a heave decay, simulated offline.
  json measured_case = ct::decay_case("heave-decay", {{"heave", 0.08}}, 15.0, 10.0);
  measured_case["floater"] = ct::spar(5.5);
  write("measured-case.json", measured_case.dump(2));
  const auto sim =
      run({"simulate", "--spec", path("measured-case.json"), "--out", path("heave.csv")});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;

  const json spec{
      {"name", "cli fit"},
      {"floater", ct::spar(4.0)},
      {"calibrated_id", "spar-fitted"},
      {"parameters", {{{"path", "heave_plates[plate].axial_cd"}, {"lower", 1.0}, {"upper", 12.0}}}},
      {"targets",
       {{{"name", "heave decay"},
         {"type", "record"},
         {"case", ct::decay_case("heave-decay", {{"heave", 0.08}}, 15.0, 10.0)},
         {"channels", {"heave"}},
         {"window", {0.0, 15.0}},
         {"uncertainty", 1e-3},
         {"measured", {{"csv", "heave.csv"}}}},
        {{"name", "heave period"},
         {"type", "natural_period"},
         {"case", ct::decay_case("heave-decay", {{"heave", 0.08}}, 15.0, 10.0)},
         {"channel", "heave"},
         {"uncertainty", 0.01},
         {"measured", {{"csv", "heave.csv"}}}}}}};
  write("cal.json", spec.dump(2));
  const auto r =
      run({"calibrate", "--spec", path("cal.json"), "--out", path("out"), "--threads", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("CONVERGENCE after"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("iteration   1"), std::string::npos) << r.out;

  const json result = json::parse(read("out/result.json"));
  EXPECT_EQ(result["termination"], "CONVERGENCE");
  EXPECT_EQ(result["calibrated_floater"], "spar-fitted");
  ASSERT_EQ(result["parameters"].size(), 1u);
  EXPECT_CLOSE(result["parameters"][0]["final"].get<double>(), 5.5, 0.01, 0.0);
  EXPECT_GT(result["parameters"][0]["std_dev"].get<double>(), 0.0);
  EXPECT_LT(result["final_cost"].get<double>(), result["initial_cost"].get<double>());
  ASSERT_EQ(result["targets"].size(), 2u);
  EXPECT_EQ(result["targets"][1]["type"], "natural_period");
  EXPECT_LT(result["targets"][0]["rms_after"].get<double>(),
            result["targets"][0]["rms_before"].get<double>());
  EXPECT_EQ(result["threads"], 2);

  // One history row per iteration (iteration 0 is the start).
  std::vector<std::string> lines;
  std::istringstream history(read("out/history.csv"));
  for (std::string line; std::getline(history, line);) lines.push_back(line);
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(lines[0],
            "iteration,cost,gradient_max_norm,step_norm,step_accepted,wall_s,"
            "\"heave_plates[plate].axial_cd\"");
  EXPECT_EQ(lines.size(), result["iterations"].get<std::size_t>() + 2);  // header, row 0
  EXPECT_EQ(lines[1].substr(0, 2), "0,");

  // The calibrated floater runs as an inline floater of a case.
  json check_case = ct::decay_case("check", {{"heave", 0.08}}, 5.0, 10.0);
  check_case["floater"] = json::parse(read("out/spar-fitted.json"));
  EXPECT_EQ(check_case["floater"]["id"], "spar-fitted");
  write("check.json", check_case.dump());
  const auto check = run({"simulate", "--spec", path("check.json"), "--out", path("check.csv")});
  EXPECT_EQ(check.exit_code, 0) << check.err;
}

TEST_F(CalibrateCli, FitsAPairTargetToAMeasuredCrestTroughPairOfCsvRecords) {
  // The measured pair: the truth spar (pitch linear damping 13 N m s/rad) in a focused group
  // and its trough twin (phase 180 deg), simulated offline into two CSV files.
  for (const auto& [file, phase] :
       {std::pair<const char*, double>{"crest", 0.0}, {"trough", 180.0}}) {
    json c = ct::focused_case(std::string("group-") + file, 20.0, 10.0);
    c["wave"]["phase_deg"] = phase;
    c["floater"] = ct::spar(4.0, 40.0, 13.0);
    write(std::string(file) + "-case.json", c.dump(2));
    const auto sim = run({"simulate", "--spec", path(std::string(file) + "-case.json"), "--out",
                          path(std::string(file) + ".csv")});
    ASSERT_EQ(sim.exit_code, 0) << sim.err;
  }
  const json spec{
      {"name", "pair fit"},
      {"floater", ct::spar()},
      {"parameters", {{{"path", "damping.linear[4]"}, {"lower", 0.0}, {"upper", 100.0}}}},
      {"targets",
       {{{"name", "pitch parts"},
         {"type", "pair"},
         {"case", ct::focused_case("group", 20.0, 10.0)},
         {"channels", {"pitch"}},
         {"parts", {"odd", "even_sub"}},
         {"window", {2.0, 20.0}},
         {"uncertainty", 0.01},
         {"measured", {{"crest", {{"csv", "crest.csv"}}}, {"trough", {{"csv", "trough.csv"}}}}}},
        {{"name", "pitch sub/odd"},
         {"type", "peak_ratio"},
         {"case", ct::focused_case("group", 20.0, 10.0)},
         {"channel", "pitch"},
         {"part", "even_sub"},
         {"uncertainty", 0.01},
         {"measured", {{"crest", {{"csv", "crest.csv"}}}, {"trough", {{"csv", "trough.csv"}}}}}}}}};
  write("pair.json", spec.dump(2));
  const auto r =
      run({"calibrate", "--spec", path("pair.json"), "--out", path("out"), "--threads", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("target pitch sub/odd"), std::string::npos) << r.out;
  const json result = json::parse(read("out/result.json"));
  // The CSV records hold the runs to 6 significant digits: 1 % is the bound.
  EXPECT_CLOSE(result["parameters"][0]["final"].get<double>(), 13.0, 0.01, 0.0);
  ASSERT_EQ(result["targets"].size(), 2u);
  EXPECT_EQ(result["targets"][0]["type"], "pair");
  EXPECT_EQ(result["targets"][0]["residuals"], 2 * 181);  // 2 parts x 2 .. 20 s at 10 Hz
  EXPECT_EQ(result["targets"][1]["type"], "peak_ratio");
  EXPECT_CLOSE(result["targets"][1]["after"].get<double>(),
               result["targets"][1]["measured"].get<double>(), 1e-3, 0.0);
}

TEST_F(CalibrateCli, SimulateFindsFloatersByIdInAFolder) {
  // A calibration's output folder holds <calibrated_id>.json; simulate --floaters DIR lets a
  // case name it by id, as a built-in, and runs exactly what the inline definition runs.
  std::filesystem::create_directories(path("floaters"));
  json floater = ct::spar(5.5);
  floater["id"] = "spar-fitted";
  write("floaters/spar-fitted.json", floater.dump(2));
  json by_id = ct::decay_case("check", {{"heave", 0.08}}, 5.0, 10.0);
  by_id["floater"] = "spar-fitted";
  write("by-id.json", by_id.dump());
  json inline_case = by_id;
  inline_case["floater"] = floater;
  write("inline.json", inline_case.dump());
  const auto a = run({"simulate", "--spec", path("by-id.json"), "--floaters", path("floaters"),
                      "--out", path("by-id.csv")});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const auto b = run({"simulate", "--spec", path("inline.json"), "--out", path("inline.csv")});
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(read("by-id.csv"), read("inline.csv"));  // the same run, bit for bit
  // --floater replaces a catalogue case's floater (3 s of the regular wave R14).
  const auto c = run({"simulate", "--case", "R14", "--floater", "spar-fitted", "--floaters",
                      path("floaters"), "--duration", "3", "--out", path("f11.csv")});
  EXPECT_EQ(c.exit_code, 0) << c.err;
  // Without the folder, or with an id it does not have: a message naming the ids there are.
  const auto d = run({"simulate", "--spec", path("by-id.json"), "--out", path("x.csv")});
  EXPECT_NE(d.exit_code, 0);
  by_id["floater"] = "spar-fited";
  write("typo.json", by_id.dump());
  const auto e = run({"simulate", "--spec", path("typo.json"), "--floaters", path("floaters"),
                      "--out", path("x.csv")});
  EXPECT_NE(e.exit_code, 0);
  EXPECT_NE(e.err.find("floater = \"spar-fited\" is not allowed: a built-in floater id"),
            std::string::npos)
      << e.err;
  EXPECT_NE(e.err.find("(spar-fitted)"), std::string::npos) << e.err;
  // An id of a built-in in the folder is refused, naming the file.
  json clash = ct::spar();
  clash["id"] = "tetrasub-1to40";
  write("floaters/clash.json", clash.dump());
  const auto f = run({"simulate", "--spec", path("by-id.json"), "--floaters", path("floaters"),
                      "--out", path("x.csv")});
  EXPECT_NE(f.exit_code, 0);
  EXPECT_NE(f.err.find("clash.json: id \"tetrasub-1to40\" is a built-in floater's"),
            std::string::npos)
      << f.err;
  // Two files with one id: refused, naming both.
  std::filesystem::create_directories(path("dup"));
  write("dup/a.json", floater.dump());
  write("dup/b.json", floater.dump());
  const auto g = run({"simulate", "--spec", path("by-id.json"), "--floaters", path("dup"), "--out",
                      path("x.csv")});
  EXPECT_NE(g.exit_code, 0);
  EXPECT_NE(g.err.find("b.json: id \"spar-fitted\" is also the id of"), std::string::npos) << g.err;
  EXPECT_NE(g.err.find("a.json"), std::string::npos) << g.err;
}

TEST_F(CalibrateCli, BadSpecsNameTheField) {
  json spec{{"floater", ct::spar()},
            {"parameters",
             {{{"path", "members[hull].cdd"}, {"lower", 0.0}, {"upper", 2.0}, {"initial", 1.0}}}},
            {"targets",
             {{{"type", "record"},
               {"case", ct::decay_case("d", {{"heave", 0.05}}, 5.0, 10.0)},
               {"measured", {{"csv", "missing.csv"}}}}}}};
  write("bad.json", spec.dump());
  const auto r = run({"calibrate", "--spec", path("bad.json"), "--out", path("out")});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("parameters[0].path = \"members[hull].cdd\""), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("targets[0].measured.csv = \"missing.csv\""), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(path("out")));
}

}  // namespace
