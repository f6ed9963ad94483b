// `basintwin-server simulate` as a user runs it: the CSV has `time` first and the channels
// of docs/conventions.md; the phase override inverts the linear field; bad input is one
// clear error naming the option or field.
#include <gtest/gtest.h>

#include <fstream>

#include "engine/io/csv.hpp"
#include "tests/testing/process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace bt = basintwin::testing;

class SimulateCli : public bt::TempDirTest {
 protected:
  bt::ProcessResult simulate(std::vector<std::string> args) {
    args.insert(args.begin(), "simulate");
    return bt::run_process(bt::project_binary("basintwin-server"), args);
  }
};

TEST_F(SimulateCli, WritesTheCaseChannelsAsCsv) {
  const auto out = temp_path() / "F11.csv";
  const auto r = simulate({"--case", "F11", "--duration", "40", "--out", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto table = basintwin::io::read_csv(out);
  EXPECT_EQ(table.size(), 8001u);  // 40 s at 200 Hz, both ends
  EXPECT_DOUBLE_EQ(basintwin::io::uniform_step(table, out.string()), 0.005);
  EXPECT_TRUE(table.find("eta.WG9"));
  EXPECT_TRUE(table.find("eta.WG11"));
  EXPECT_FALSE(table.find("eta.WG5"));  // no published position
  EXPECT_TRUE(table.find("paddle.stroke"));
}

TEST_F(SimulateCli, CatalogueCasesCarryTheFloaterAndNoFloaterDropsIt) {
  const auto coupled = temp_path() / "coupled.csv";
  const auto waves = temp_path() / "waves.csv";
  ASSERT_EQ(simulate({"--case", "F11", "--duration", "40", "--out", coupled.string()}).exit_code,
            0);
  ASSERT_EQ(simulate({"--case", "F11", "--duration", "40", "--no-floater", "--out", waves.string()})
                .exit_code,
            0);
  const auto a = basintwin::io::read_csv(coupled);
  const auto b = basintwin::io::read_csv(waves);
  for (const char* name : {"surge", "pitch", "tension.ML1", "tension.ML4", "force.Fx"}) {
    EXPECT_TRUE(a.find(name)) << name;
    EXPECT_FALSE(b.find(name)) << name;
  }
  // The gauges see the same incident waves either way (no diffraction in the model).
  const auto ia = *a.find("eta.WG9");
  const auto ib = *b.find("eta.WG9");
  for (std::size_t i = 0; i < a.size(); i += 97) EXPECT_EQ(a.columns[ia][i], b.columns[ib][i]);
}

TEST_F(SimulateCli, PhaseOverrideAndChannelSelection) {
  const auto crest = temp_path() / "c.csv";
  const auto trough = temp_path() / "t.csv";
  // Linear only (ideal generation, second order off) through a user spec file.
  const auto spec = temp_path() / "spec.json";
  std::ofstream(spec) << R"({"name": "lin", "wave": {"type": "focused", "hs": 0.165, "tp": 2.024,
      "focus_amplitude": 0.196, "generation": "ideal", "second_order": false}})";
  ASSERT_EQ(simulate({"--spec", spec.string(), "--channels", "eta.WG9", "--out", crest.string()})
                .exit_code,
            0);
  ASSERT_EQ(simulate({"--spec", spec.string(), "--phase", "180", "--channels", "eta.WG9", "--out",
                      trough.string()})
                .exit_code,
            0);
  const auto a = basintwin::io::read_csv(crest);
  const auto b = basintwin::io::read_csv(trough);
  ASSERT_EQ(a.channels, std::vector<std::string>{"eta.WG9"});
  double peak = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(a.columns[0][i], -b.columns[0][i], 1e-12);
    peak = std::max(peak, std::abs(a.columns[0][i]));
  }
  EXPECT_GT(peak, 0.05);
}

TEST_F(SimulateCli, BadInputIsOneClearError) {
  const auto out = (temp_path() / "x.csv").string();
  auto r = simulate({"--case", "F99", "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("F99"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("F14si"), std::string::npos) << r.err;  // lists the known cases

  r = simulate({"--case", "F14", "--duration", "20", "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("wave.focus_time = 30"), std::string::npos) << r.err;

  // Wave-only runs have no motions.
  r = simulate({"--case", "F14", "--no-floater", "--channels", "surge", "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("surge"), std::string::npos) << r.err;

  const auto spec = temp_path() / "bad.json";
  std::ofstream(spec)
      << R"({"name": "b", "wave": {"type": "focused", "hs": 0.1, "tp": 2, "focus_amplitude": 0.1, "sigma": 20}})";
  r = simulate({"--spec", spec.string(), "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("wave.sigma"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("unknown field"), std::string::npos) << r.err;

  r = simulate({"--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--case"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}
