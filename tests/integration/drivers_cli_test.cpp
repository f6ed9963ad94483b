// Driver modes through the offline tools as a user runs them (docs/drivers.md):
// `simulate --spec` reads the files a case names relative to the case file (whatever the
// working directory), writes the driven run's channels, and names the field of a missing
// file; `mooring-stiffness` prints the offset sweep and the stiffness matrix of a case's
// mooring, in JSON for scripts.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "engine/io/csv.hpp"
#include "tests/testing/process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace bt = basintwin::testing;

class DriversCli : public bt::TempDirTest {
 protected:
  bt::ProcessResult server(std::vector<std::string> args) {
    return bt::run_process(bt::project_binary("basintwin-server"), args);
  }
};

TEST_F(DriversCli, SimulateReadsTheMotionFileNextToTheCase) {
  const auto dir = temp_path() / "cases";
  std::filesystem::create_directories(dir / "data");
  std::ofstream(dir / "data" / "heave.csv") << "time,heave\n0,0\n1,0.02\n2,0\n3,-0.02\n4,0\n5,0\n";
  std::ofstream(dir / "forced.json") << R"({"name": "forced-heave", "wave": {"type": "still"},
      "floater": "tetrasub-1to40", "duration": 4, "output_rate_hz": 50, "gauges": ["WG9"],
      "driver": {"mode": "prescribed", "motion": {"type": "table", "file": "data/heave.csv"}}})";
  const auto out = temp_path() / "forced.csv";
  const auto r =
      server({"simulate", "--spec", (dir / "forced.json").string(), "--out", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto table = basintwin::io::read_csv(out);
  EXPECT_EQ(table.size(), 201u);
  for (const char* c : {"heave", "tension.ML1", "force.Fz", "force.Fz.hydrostatic",
                        "force.Fz.inertia", "force.Fz.added_mass", "force.Fz.drag", "mooring.Fz"}) {
    EXPECT_TRUE(table.find(c)) << c;
  }
  const auto& heave = table.columns[*table.find("heave")];
  EXPECT_NEAR(heave[50], 0.02, 1e-12);    // t = 1 s, a knot of the table
  EXPECT_NEAR(heave[150], -0.02, 1e-12);  // t = 3 s
  // Heave up: less buoyancy.
  const auto& fz = table.columns[*table.find("force.Fz.hydrostatic")];
  EXPECT_LT(fz[50], fz[0]);
}

TEST_F(DriversCli, AMissingFileNamesTheField) {
  std::ofstream(temp_path() / "bad.json") << R"({"name": "bad", "wave": {"type": "still"},
      "floater": "tetrasub-1to40", "duration": 4,
      "driver": {"mode": "prescribed", "motion": {"type": "table", "file": "nowhere.csv"}}})";
  const auto r = server({"simulate", "--spec", (temp_path() / "bad.json").string(), "--out",
                         (temp_path() / "x.csv").string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("driver.motion.file = \"nowhere.csv\" is not allowed: a readable file"),
            std::string::npos)
      << r.err;
}

TEST_F(DriversCli, MooringStiffnessOfTheCatalogueCase) {
  const auto r = server({"mooring-stiffness", "--case", "F11", "--offsets", "-0.01,0,0.01",
                         "--offsets-deg", "-1,0,1", "--output", "json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["floater"], "tetrasub-1to40");
  EXPECT_EQ(doc["lines"].size(), 4u);
  EXPECT_EQ(doc["sweep"].size(), 18u);  // 6 DoFs x 3 offsets
  const auto& k = doc["stiffness_symmetric"];
  for (int i = 0; i < 6; ++i) {
    EXPECT_GT(k[i][i].get<double>(), 0.0) << i;
    for (int j = 0; j < 6; ++j)
      EXPECT_NEAR(k[i][j].get<double>(), k[j][i].get<double>(), 1e-4) << i << "," << j;
  }
  // Surge: the restoring force at +1 cm is about -K11 * 1 cm.
  for (const auto& s : doc["sweep"]) {
    if (s["dof"] == "surge" && s["offset"].get<double>() > 0.0) {
      EXPECT_NEAR(s["restoring"]["Fx"].get<double>(), -0.01 * doc["stiffness"][0][0].get<double>(),
                  0.01 * 0.01 * doc["stiffness"][0][0].get<double>());
    }
  }
  const auto table = server({"mooring-stiffness", "--case", "F11"});
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("stiffness K"), std::string::npos);
  const auto bad = server({"mooring-stiffness", "--case", "F11", "--offsets", "0.1,abc"});
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("--offsets: \"abc\" is not a number"), std::string::npos) << bad.err;
}
