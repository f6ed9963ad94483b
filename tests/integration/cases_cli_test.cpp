// `basintwin-server cases` as a user runs it: the table and the JSON list the paper's test
// matrix with computed columns; a bad catalogue directory is one clear error, not a crash.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

#include "tests/testing/process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace bt = basintwin::testing;

TEST(CasesCli, TableListsEveryCase) {
  const auto r = bt::run_process(bt::project_binary("basintwin-server"), {"cases"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name : {"F11 ", "F11si", "m2F11i", "R14", "F14s "}) {
    EXPECT_NE(r.out.find(name), std::string::npos) << name;
  }
  EXPECT_NE(r.out.find("2.58%"), std::string::npos) << r.out;  // F11 Hs/Lp
}

TEST(CasesCli, JsonHasDerivedColumnsAndFullSpecs) {
  const auto r =
      bt::run_process(bt::project_binary("basintwin-server"), {"cases", "--output", "json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = nlohmann::json::parse(r.out);
  ASSERT_EQ(rows.size(), 15u);
  EXPECT_EQ(rows[11]["name"], "F14");
  EXPECT_NEAR(rows[11]["kp_h"].get<double>(), 2.397, 0.003);
  EXPECT_EQ(rows[11]["spec"]["wave"]["generation"], "flap");
  EXPECT_EQ(rows[11]["spec"]["basin"]["id"], "dhi-deep-water-basin");
}

TEST(CasesCli, UserCatalogueDirectoryAddsCasesAndReportsBadOnes) {
  bt::TempDir dir;
  std::filesystem::create_directories(dir / "cases");
  std::ofstream(dir / "cases" / "mine.json")
      << R"({"name": "mine", "wave": {"type": "focused", "hs": 0.1, "tp": 1.8, "focus_amplitude": 0.12}})";
  const auto ok = bt::run_process(bt::project_binary("basintwin-server"),
                                  {"cases", "--catalog-dir", dir.path().string()});
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(ok.out.find("mine"), std::string::npos);

  std::ofstream(dir / "cases" / "bad.json")
      << R"({"name": "bad", "wave": {"type": "focused", "hs": 0.1, "tp": -1.8, "focus_amplitude": 0.12}})";
  const auto bad = bt::run_process(bt::project_binary("basintwin-server"),
                                   {"cases", "--catalog-dir", dir.path().string()});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("bad.json"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("wave.tp = -1.8"), std::string::npos) << bad.err;
}
