// Multi-channel decomposition of tables: the parts equal the single-channel separation, the
// default cut-off follows the wave gauge's peak frequency, sampling mismatches are errors
// that say which, align-and-trim reports what it cut, NaNs are reported per member.
// Source of the signals: the weakly nonlinear known-answer records of separation_test.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "engine/analysis/decomposition.hpp"
#include "engine/analysis/test_signals.hpp"
#include "tests/testing/closeness.hpp"

namespace ba = basintwin::analysis;
namespace bat = basintwin::analysis::testing;
namespace bio = basintwin::io;
namespace bt = basintwin::testing;

namespace {

constexpr std::size_t kN = 2048;
constexpr double kDt = 0.05;

// eta.WG9 = L + 0.3 L^2, surge = 0.5 L - 0.2 L^2 + 0.1 L^3 for phase psi.
bio::TimeSeriesTable member(double psi, double t_start = 0.0, std::size_t n = kN) {
  const double df = 1.0 / (kN * kDt);
  const auto g =
      bat::gaussian_group(36 * df * 1.0 + 15 * df, 0.08, 36 * df, 66 * df, df, 1.0, 50.0);
  const auto z = bat::analytic_record(g, psi, n, kDt, t_start);
  bio::TimeSeriesTable t;
  t.channels = {"eta.WG9", "surge"};
  for (std::size_t j = 0; j < n; ++j) t.time.push_back(t_start + j * kDt);
  t.columns.push_back(bat::weakly_nonlinear(z, 0.0, 0.3, 0.0));
  auto surge = bat::weakly_nonlinear(z, 0.0, -0.4, 0.2);
  for (auto& v : surge) v *= 0.5;
  t.columns.push_back(surge);
  return t;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(Decomposition, DefaultOptionsAreValid) { EXPECT_NO_THROW(ba::DecomposeOptions{}.validate()); }

TEST(Decomposition, PairMatchesSingleChannelSeparation) {
  const auto crest = member(0.0), trough = member(180.0);
  const auto d = ba::decompose_pair({"A.csv", &crest}, {"B.csv", &trough});
  EXPECT_FALSE(d.four_phase);
  EXPECT_EQ(d.peak_frequency_source, "odd part of eta.WG9");
  // The group's spectrum peaks at bin 51 of the 102.4 s record.
  EXPECT_CLOSE(d.peak_frequency_hz, 51.0 / (kN * kDt), 1e-12, 0.0);
  EXPECT_CLOSE(d.filter.cutoff_hz, d.peak_frequency_hz, 1e-15, 0.0);
  ASSERT_EQ(d.channels.size(), 2u);
  for (std::size_t c = 0; c < 2; ++c) {
    const auto expected =
        ba::separate_two_phase(crest.columns[c], trough.columns[c], kDt, d.filter);
    EXPECT_TRUE(d.channels[c].complete);
    EXPECT_EQ(d.channels[c].odd, expected.odd);
    EXPECT_EQ(d.channels[c].even_sub, expected.even_sub);
    EXPECT_EQ(d.channels[c].even_super, expected.even_super);
  }
  const auto table = d.parts_table();
  EXPECT_EQ(table.channels,
            (std::vector<std::string>{"eta.WG9.odd", "eta.WG9.even", "eta.WG9.even_sub",
                                      "eta.WG9.even_super", "surge.odd", "surge.even",
                                      "surge.even_sub", "surge.even_super"}));
  EXPECT_NO_THROW(bio::validate_table(table));
}

TEST(Decomposition, ExplicitCutoffAndChannelSubset) {
  const auto crest = member(0.0), trough = member(180.0);
  ba::DecomposeOptions o;
  o.split.cutoff_hz = 0.55;
  o.channels = {"surge"};
  const auto d = ba::decompose_pair({"A", &crest}, {"B", &trough}, o);
  EXPECT_EQ(d.filter.cutoff_hz, 0.55);
  EXPECT_EQ(d.peak_frequency_source, "cutoff_hz option");
  ASSERT_EQ(d.channels.size(), 1u);
  EXPECT_EQ(d.channels[0].channel, "surge");
  o.channels = {"heave"};
  const auto msg = error_of([&] { ba::decompose_pair({"A.csv", &crest}, {"B.csv", &trough}, o); });
  EXPECT_NE(msg.find("A.csv: no channel 'heave'"), std::string::npos) << msg;
}

TEST(Decomposition, DifferentChannelSetsNameTheChannels) {
  const auto crest = member(0.0);
  auto trough = member(180.0);
  trough.channels[1] = "pitch";
  const auto msg = error_of([&] { ba::decompose_pair({"A.csv", &crest}, {"B.csv", &trough}); });
  EXPECT_NE(msg.find("'surge' only in A.csv"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'pitch' only in B.csv"), std::string::npos) << msg;
}

TEST(Decomposition, SamplingMismatchesSayWhich) {
  const auto crest = member(0.0);
  const auto shorter = member(180.0, 0.0, kN - 10);
  const auto later = member(180.0, 0.5);
  auto msg = error_of([&] { ba::decompose_pair({"A.csv", &crest}, {"B.csv", &shorter}); });
  EXPECT_NE(msg.find("length differs"), std::string::npos) << msg;
  EXPECT_NE(msg.find("2038"), std::string::npos) << msg;
  msg = error_of([&] { ba::decompose_pair({"A.csv", &crest}, {"B.csv", &later}); });
  EXPECT_NE(msg.find("start time differs"), std::string::npos) << msg;
  EXPECT_NE(msg.find("0.5 s"), std::string::npos) << msg;
  auto coarse = crest;
  for (auto& t : coarse.time) t *= 2.0;
  msg = error_of([&] { ba::decompose_pair({"A.csv", &crest}, {"B.csv", &coarse}); });
  EXPECT_NE(msg.find("sampling rate differs"), std::string::npos) << msg;
  EXPECT_NE(msg.find("20 Hz"), std::string::npos) << msg;
  auto jitter = crest;
  jitter.time[100] += 0.01;
  msg = error_of([&] { ba::decompose_pair({"A.csv", &jitter}, {"B.csv", &crest}); });
  EXPECT_NE(msg.find("A.csv:102"), std::string::npos) << msg;  // sample 100 is on line 102
}

TEST(Decomposition, AlignTrimsToTheCommonWindow) {
  // B starts 10 samples later and is 30 samples shorter: the common window is A[10 .. 2017].
  const auto a = member(0.0);
  const auto b = member(180.0, 10 * kDt, kN - 30);
  ba::DecomposeOptions o;
  o.align = true;
  o.split.cutoff_hz = 0.5;
  const auto d = ba::decompose_pair({"A", &a}, {"B", &b}, o);
  ASSERT_EQ(d.time.size(), kN - 30u);
  EXPECT_EQ(d.members[0].trimmed_start, 10u);
  EXPECT_EQ(d.members[0].trimmed_end, 20u);
  EXPECT_EQ(d.members[1].trimmed_start, 0u);
  EXPECT_EQ(d.members[1].trimmed_end, 0u);
  EXPECT_CLOSE(d.time.front(), 10 * kDt, 1e-12, 0.0);
  // Odd is pointwise: the trimmed pair must equal the untrimmed odd part sample by sample.
  const auto b_full = member(180.0);
  const auto full = ba::separate_odd_even(a.columns[0], b_full.columns[0]);
  for (std::size_t j = 0; j < d.time.size(); ++j) {
    EXPECT_CLOSE(d.channels[0].odd[j], full.odd[j + 10], 1e-9, 1e-12) << j;
  }
  auto off_grid = b;
  for (auto& t : off_grid.time) t += 0.3 * kDt;
  const auto msg = error_of([&] { ba::decompose_pair({"A", &a}, {"B", &off_grid}, o); });
  EXPECT_NE(msg.find("cannot align"), std::string::npos) << msg;
}

TEST(Decomposition, NanChannelsAreReportedNotPropagated) {
  auto crest = member(0.0);
  const auto trough = member(180.0);
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  crest.columns[1][300] = kNaN;
  crest.columns[1][301] = kNaN;
  const auto d = ba::decompose_pair({"A.csv", &crest}, {"B.csv", &trough});
  EXPECT_TRUE(d.channels[0].complete);
  const auto& surge = d.channels[1];
  EXPECT_FALSE(surge.complete);
  ASSERT_EQ(surge.nans.size(), 1u);
  EXPECT_EQ(surge.nans[0].member, "A.csv");
  EXPECT_EQ(surge.nans[0].count, 2u);
  EXPECT_EQ(surge.nans[0].first_index, 300u);
  EXPECT_CLOSE(surge.nans[0].first_time, 15.0, 1e-12, 0.0);
  EXPECT_NE(surge.message.find("2 in A.csv"), std::string::npos) << surge.message;
  EXPECT_TRUE(std::isnan(surge.odd[300]));
  EXPECT_FALSE(std::isnan(surge.odd[299]));
  EXPECT_TRUE(std::isnan(surge.even_sub[0]));
  // The clean wave gauge is unaffected by the NaNs of another channel.
  const auto intact = member(0.0);
  const auto clean = ba::decompose_pair({"A.csv", &intact}, {"B.csv", &trough});
  EXPECT_EQ(d.channels[0].odd, clean.channels[0].odd);
  EXPECT_EQ(d.channels[0].even_sub, clean.channels[0].even_sub);
  EXPECT_EQ(d.channels[0].even_super, clean.channels[0].even_super);
}

TEST(Decomposition, ThreadsGiveTheSameResultBitForBit) {
  // 12 channels (copies of the two with scalings), so that several threads share the work.
  auto widen = [](bio::TimeSeriesTable t) {
    const auto base = t.columns;
    t.channels.clear();
    t.columns.clear();
    for (int k = 0; k < 6; ++k) {
      for (std::size_t c = 0; c < base.size(); ++c) {
        t.channels.push_back("ch" + std::to_string(k) + "_" + std::to_string(c));
        auto col = base[c];
        for (auto& v : col) v *= 1.0 + 0.1 * k;
        t.columns.push_back(col);
      }
    }
    return t;
  };
  auto crest = widen(member(0.0));
  const auto trough = widen(member(180.0));
  crest.columns[5][100] = std::numeric_limits<double>::quiet_NaN();  // one incomplete channel
  ba::DecomposeOptions serial, parallel;
  parallel.threads = 3;
  const auto a = ba::decompose_pair({"A", &crest}, {"B", &trough}, serial);
  const auto b = ba::decompose_pair({"A", &crest}, {"B", &trough}, parallel);
  ASSERT_EQ(a.channels.size(), b.channels.size());
  for (std::size_t c = 0; c < a.channels.size(); ++c) {
    SCOPED_TRACE(a.channels[c].channel);
    EXPECT_EQ(a.channels[c].channel, b.channels[c].channel);
    EXPECT_EQ(a.channels[c].complete, b.channels[c].complete);
    if (a.channels[c].complete) {  // (NaN != NaN: the incomplete one is checked below)
      EXPECT_EQ(a.channels[c].even, b.channels[c].even);
      EXPECT_EQ(a.channels[c].even_sub, b.channels[c].even_sub);
      EXPECT_EQ(a.channels[c].even_super, b.channels[c].even_super);
    }
  }
  EXPECT_FALSE(b.channels[5].complete);
  EXPECT_TRUE(std::isnan(b.channels[5].even[100]));
  EXPECT_EQ(b.channels[5].even[99], a.channels[5].even[99]);
  parallel.threads = 0;
  EXPECT_NE(error_of([&] {
              ba::decompose_pair({"A", &crest}, {"B", &trough}, parallel);
            }).find("DecomposeOptions.threads = 0"),
            std::string::npos);
}

TEST(Decomposition, FourPhaseTables) {
  const auto x0 = member(0.0), x90 = member(90.0), x180 = member(180.0), x270 = member(270.0);
  const auto d = ba::decompose_four_phase({"0", &x0}, {"90", &x90}, {"180", &x180}, {"270", &x270});
  EXPECT_TRUE(d.four_phase);
  for (std::size_t c = 0; c < 2; ++c) {
    const auto p =
        ba::separate_four_phase(x0.columns[c], x90.columns[c], x180.columns[c], x270.columns[c]);
    EXPECT_EQ(d.channels[c].h1, p.h1);
    EXPECT_EQ(d.channels[c].h2, p.h2);
  }
  EXPECT_EQ(d.parts_table().channels.size(), 16u);
  EXPECT_EQ(d.parts_table().channels[4], "eta.WG9.h0");
}

TEST(Decomposition, MovedPartsTableEqualsTheCopy) {
  const auto x0 = member(0.0), x90 = member(90.0), x180 = member(180.0), x270 = member(270.0);
  for (const bool four : {false, true}) {
    auto d =
        four ? ba::decompose_four_phase({"0", &x0}, {"90", &x90}, {"180", &x180}, {"270", &x270})
             : ba::decompose_pair({"0", &x0}, {"180", &x180});
    const auto copied = d.parts_table();
    const auto moved = std::move(d).parts_table();
    EXPECT_EQ(moved.time, copied.time);
    EXPECT_EQ(moved.channels, copied.channels);
    EXPECT_EQ(moved.columns, copied.columns);
    EXPECT_EQ(moved.channels.size(), four ? 16u : 8u);
  }
}

TEST(Decomposition, ThreadsGiveTheSameResultAtTheRealRecordLength) {
  // 12001 samples (60 s at 200 Hz with both ends): the padded split and the any-length fp
  // estimate, on 1 and 3 threads, bit for bit.
  const double dt = 0.005;
  const std::size_t n = 12001;
  const auto g = bat::gaussian_group(0.5, 0.05, 0.3, 0.7, 1.0 / 240.0, 0.05, 30.0);
  bio::TimeSeriesTable a, b;
  for (auto* t : {&a, &b}) {
    for (std::size_t j = 0; j < n; ++j) t->time.push_back(j * dt);
  }
  for (int c = 0; c < 5; ++c) {
    const std::string name = c == 0 ? "eta.WG9" : "ch" + std::to_string(c);
    a.channels.push_back(name);
    b.channels.push_back(name);
    a.columns.push_back(
        bat::weakly_nonlinear(bat::analytic_record(g, 0.0, n, dt), 0.0, 0.1 * c, 0.05));
    b.columns.push_back(
        bat::weakly_nonlinear(bat::analytic_record(g, 180.0, n, dt), 0.0, 0.1 * c, 0.05));
  }
  ba::DecomposeOptions three;
  three.threads = 3;
  const auto d1 = ba::decompose_pair({"A", &a}, {"B", &b});
  const auto d3 = ba::decompose_pair({"A", &a}, {"B", &b}, three);
  EXPECT_EQ(d1.peak_frequency_hz, d3.peak_frequency_hz);
  EXPECT_EQ(d1.parts_table().columns, d3.parts_table().columns);
  // The split against the single-channel path, and exact complementarity.
  for (std::size_t c = 0; c < d1.channels.size(); ++c) {
    const auto expected = ba::separate_two_phase(a.columns[c], b.columns[c], dt, d1.filter);
    EXPECT_EQ(d1.channels[c].even_sub, expected.even_sub);
    for (std::size_t j = 0; j < n; ++j) {
      ASSERT_EQ(d1.channels[c].even_super[j], d1.channels[c].even[j] - d1.channels[c].even_sub[j]);
    }
  }
}
