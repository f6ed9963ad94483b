// `basintwin-server decompose` driven as a user would: CSV records in, parts CSV and summary
// JSON out, and one clear error line (file, line, column) for bad input.
// Source of the records: the known-answer weakly nonlinear group of
// engine/analysis/test_signals.hpp, X = L + 0.3 L^2 (+ a free 1 Hz packet 8 s after the group
// in the even part, clear of the bound part's envelope), so odd = L exactly (to the 17 digits the
// CSV keeps).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <iterator>
#include <numbers>
#include <string>

#include "engine/analysis/test_signals.hpp"
#include "engine/io/csv.hpp"
#include "tests/testing/closeness.hpp"
#include "tests/testing/process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace bat = basintwin::analysis::testing;
namespace bio = basintwin::io;
namespace bt = basintwin::testing;

namespace {

constexpr std::size_t kN = 12000;  // 60 s at 200 Hz
constexpr double kDt = 0.005;

// Records at phase psi: eta.WG9 and surge.
bio::TimeSeriesTable record(double psi) {
  const auto g = bat::gaussian_group(0.5, 0.05, 0.3, 0.7, 1.0 / 240.0, 0.05, 30.0);
  const auto z = bat::analytic_record(g, psi, kN, kDt);
  bio::TimeSeriesTable t;
  t.channels = {"eta.WG9", "surge"};
  for (std::size_t j = 0; j < kN; ++j) t.time.push_back(j * kDt);
  auto eta = bat::weakly_nonlinear(z, 0.0, 0.3, 0.0);
  auto surge = bat::weakly_nonlinear(z, 0.0, -1.0, 0.0);
  for (std::size_t j = 0; j < kN; ++j) {
    // Free superharmonic packet: a 1 Hz group of 2e-4 m at 38 s, even in psi (2 psi).
    const double t0 = j * kDt - 38.0;
    eta[j] += 2e-4 * std::exp(-0.5 * t0 * t0 / 4.0) *
              std::cos(2 * std::numbers::pi * 1.0 * t0 + 2 * psi * std::numbers::pi / 180);
  }
  t.columns = {eta, surge};
  return t;
}

class DecomposeCli : public bt::TempDirTest {
 protected:
  bt::ProcessResult run(const std::vector<std::string>& args) {
    return bt::run_process(bt::project_binary("basintwin-server"), args);
  }
  std::string path(const std::string& name) { return (temp_path() / name).string(); }
  void write(const std::string& name, const std::string& text) {
    std::ofstream(path(name)) << text;
  }
};

}  // namespace

TEST_F(DecomposeCli, PairGoodPath) {
  const auto crest = record(0.0), trough = record(180.0);
  bio::write_csv(path("A.csv"), crest);
  bio::write_csv(path("B.csv"), trough);
  const auto r = run({"decompose", "--crest", path("A.csv"), "--trough", path("B.csv"), "--out",
                      path("parts.csv"), "--summary", path("summary.json"), "--print-summary"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto parts = bio::read_csv(path("parts.csv"));
  ASSERT_EQ(parts.channels.size(), 8u);
  ASSERT_TRUE(parts.find("surge.even_super").has_value());
  const auto& odd = parts.columns[*parts.find("eta.WG9.odd")];
  std::vector<double> expected(kN);
  for (std::size_t j = 0; j < kN; ++j)
    expected[j] = 0.5 * (crest.columns[0][j] - trough.columns[0][j]);
  EXPECT_TRUE(bt::ArraysClose(odd, expected, {0.0, 0.0, 1e-15}));

  std::ifstream in(path("summary.json"));
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["samples"], kN);
  ASSERT_EQ(j["channels"].size(), 2u);
  const auto& eta = j["channels"][0];
  EXPECT_EQ(eta["channel"], "eta.WG9");
  EXPECT_NEAR(eta["parts"]["odd"]["time_s"].get<double>(), 30.0, 0.05);
  EXPECT_EQ(eta["parts"]["odd"]["ratio_to_odd"].get<double>(), 1.0);
  // The free packet placed at 38 s; the bound envelope there is 2e-3 of the packet's, so the
  // maximum moves by well under 0.1 s.
  ASSERT_TRUE(eta["free_superharmonic_packet"]["found"].get<bool>()) << eta.dump();
  EXPECT_NEAR(eta["free_superharmonic_packet"]["arrival_time_s"].get<double>(), 38.0, 0.1);
  EXPECT_NEAR(j["filter"]["cutoff_hz"].get<double>(), 0.5, 1.0 / 60.0);  // fp to one bin
  EXPECT_NE(r.out.find("even_super"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("free superharmonic packet at"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("% odd"), std::string::npos) << r.out;
}

TEST_F(DecomposeCli, ThreadsWriteTheSameParts) {
  bio::write_csv(path("A.csv"), record(0.0));
  bio::write_csv(path("B.csv"), record(180.0));
  auto r = run(
      {"decompose", "--crest", path("A.csv"), "--trough", path("B.csv"), "--out", path("one.csv")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run({"decompose", "--crest", path("A.csv"), "--trough", path("B.csv"), "--threads", "2",
           "--out", path("two.csv")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream one(path("one.csv")), two(path("two.csv"));
  const std::string a((std::istreambuf_iterator<char>(one)), std::istreambuf_iterator<char>());
  const std::string b((std::istreambuf_iterator<char>(two)), std::istreambuf_iterator<char>());
  EXPECT_GT(a.size(), 100000u);
  EXPECT_EQ(a, b);  // byte for byte
  r = run({"decompose", "--crest", path("A.csv"), "--trough", path("B.csv"), "--threads", "0",
           "--out", path("zero.csv")});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--threads"), std::string::npos) << r.err;
}

TEST_F(DecomposeCli, FourPhaseWritesHarmonics) {
  bio::write_csv(path("p0.csv"), record(0.0));
  bio::write_csv(path("p90.csv"), record(90.0));
  bio::write_csv(path("p180.csv"), record(180.0));
  bio::write_csv(path("p270.csv"), record(270.0));
  const auto r = run({"decompose", "--crest", path("p0.csv"), "--trough", path("p180.csv"),
                      "--phase90", path("p90.csv"), "--phase270", path("p270.csv"), "--channels",
                      "eta.WG9", "--cutoff-hz", "0.5", "--out", path("parts.csv")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto parts = bio::read_csv(path("parts.csv"));
  EXPECT_EQ(parts.channels,
            (std::vector<std::string>{"eta.WG9.odd", "eta.WG9.even", "eta.WG9.even_sub",
                                      "eta.WG9.even_super", "eta.WG9.h0", "eta.WG9.h1",
                                      "eta.WG9.h2", "eta.WG9.h3"}));
  // No cubic term in the records, so h3 is only the FFT Hilbert transform's end error: the
  // group's spectrum is cut at 4 sigma, leaving sidelobes of about 3e-4 of the peak at the
  // record ends, which is not periodic over the record. Measured: 3e-6 of the h1 peak; the
  // bound 1e-5 still fails for a wrong sign of the H terms (h3 would then be the whole L).
  double h1 = 0.0, h3 = 0.0;
  for (double v : parts.columns[5]) h1 = std::max(h1, std::abs(v));
  for (double v : parts.columns[7]) h3 = std::max(h3, std::abs(v));
  EXPECT_GT(h1, 0.04);
  EXPECT_LT(h3, 1e-5 * h1);
}

TEST_F(DecomposeCli, BadCellNamesFileLineColumn) {
  bio::write_csv(path("B.csv"), record(180.0));
  write("A.csv", "time,eta.WG9,surge\n0,0.1,0.2\n0.005,0.1,oops\n");
  const auto r = run({"decompose", "--crest", path("A.csv"), "--trough", path("B.csv"), "--out",
                      path("parts.csv")});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("A.csv:3: column 3"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("'oops'"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(path("parts.csv")));
}

TEST_F(DecomposeCli, MissingTimeColumnAndNonUniformSampling) {
  bio::write_csv(path("B.csv"), record(180.0));
  write("A.csv", "t,eta.WG9,surge\n0,0.1,0.2\n");
  auto r = run({"decompose", "--crest", path("A.csv"), "--trough", path("B.csv"), "--out",
                path("parts.csv")});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("A.csv:1: column 1: missing time column"), std::string::npos) << r.err;
  write("A.csv", "time,eta.WG9,surge\n0,0.1,0.2\n0.005,0.1,0.2\n0.011,0.1,0.2\n0.015,0,0\n");
  r = run({"decompose", "--crest", path("A.csv"), "--trough", path("B.csv"), "--out",
           path("parts.csv")});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("A.csv:4: column 1: non-uniform sampling"), std::string::npos) << r.err;
}

TEST_F(DecomposeCli, DifferentChannelSetsNameTheChannels) {
  bio::write_csv(path("A.csv"), record(0.0));
  auto other = record(180.0);
  other.channels[1] = "pitch";
  bio::write_csv(path("B.csv"), other);
  const auto r = run({"decompose", "--crest", path("A.csv"), "--trough", path("B.csv"), "--out",
                      path("parts.csv")});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("'surge' only in"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("'pitch' only in"), std::string::npos) << r.err;
  EXPECT_NE(r.exit_code, 128 + 11) << "crashed";
}

TEST_F(DecomposeCli, LengthMismatchUnlessAligned) {
  bio::write_csv(path("A.csv"), record(0.0));
  auto shorter = record(180.0);
  shorter.time.resize(kN - 100);
  for (auto& c : shorter.columns) c.resize(kN - 100);
  bio::write_csv(path("B.csv"), shorter);
  auto r = run({"decompose", "--crest", path("A.csv"), "--trough", path("B.csv"), "--out",
                path("parts.csv")});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("length differs"), std::string::npos) << r.err;
  r = run({"decompose", "--crest", path("A.csv"), "--trough", path("B.csv"), "--align",
           "--cutoff-hz", "0.5", "--out", path("parts.csv")});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("trimmed 0 samples at the start and 100 at the end"), std::string::npos)
      << r.err;
  EXPECT_EQ(bio::read_csv(path("parts.csv")).size(), kN - 100);
}
