// Unit tests of what the CLI prints and reads: the stable JSON form (docs/cli.md), tables,
// the progress bar, CSV written exactly and read strictly, chunk assembly, and the
// decomposition summary (peaks relative to the odd peak).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "client-cli/commands.hpp"
#include "client-cli/csv.hpp"
#include "client-cli/exit_codes.hpp"
#include "client-cli/output.hpp"
#include "client-cli/progress.hpp"
#include "client-cli/summary.hpp"
#include "tests/testing/closeness.hpp"

namespace basintwin::cli {
namespace {

TEST(CliJson, RunUsesProtoFieldNamesNumbersAndLowercaseEnums) {
  v1::Run run;
  run.set_id(9007199254740993);  // above 2^53: must stay an exact integer, not a string
  run.set_batch_id(3);
  run.set_case_name("F11");
  run.set_phase_deg(180.0);
  run.set_state(v1::RUN_STATE_SUCCEEDED);
  run.set_source(v1::RUN_SOURCE_MEASURED);
  run.set_progress(1.0);
  run.set_spec_json(R"({"name":"F11","wave":{"phase_deg":180}})");
  const auto json = to_json(run, true);
  EXPECT_TRUE(json["id"].is_number_integer());
  EXPECT_EQ(json["id"].get<std::int64_t>(), 9007199254740993);
  EXPECT_EQ(json["batch_id"], 3);
  EXPECT_EQ(json["case_name"], "F11");
  EXPECT_EQ(json["state"], "succeeded");
  EXPECT_EQ(json["source"], "measured");
  EXPECT_EQ(json["spec"]["wave"]["phase_deg"], 180);
  for (const char* key :
       {"group_index", "progress", "error", "spec_hash", "engine_version", "created_at_unix_ms",
        "started_at_unix_ms", "finished_at_unix_ms", "reused_from_run_id", "attempts", "worker",
        "executor_job"}) {
    EXPECT_TRUE(json.contains(key)) << key;
  }
  EXPECT_FALSE(to_json(run).contains("spec"));
}

TEST(CliJson, BatchKindsAndStatesAreWords) {
  v1::Batch batch;
  batch.set_id(4);
  batch.set_kind(v1::BATCH_KIND_FOUR_PHASE);
  batch.set_state(v1::RUN_STATE_CANCELLED);
  for (const double p : {0.0, 90.0, 180.0, 270.0}) batch.add_phases_deg(p);
  batch.add_run_ids(10);
  batch.add_run_ids(11);
  const auto json = to_json(batch);
  EXPECT_EQ(json["kind"], "four_phase");
  EXPECT_EQ(json["state"], "cancelled");
  EXPECT_EQ(json["phases_deg"], nlohmann::json({0.0, 90.0, 180.0, 270.0}));
  EXPECT_EQ(json["run_ids"], nlohmann::json({10, 11}));
}

TEST(CliJson, ServerTextThatIsNotJsonStaysAString) {
  EXPECT_EQ(parse_or_string("{\"a\":1}")["a"], 1);
  EXPECT_EQ(parse_or_string("not json"), "not json");
  EXPECT_TRUE(parse_or_string("").is_object());
}

TEST(CliTable, PadsColumnsAndRightAlignsNumbers) {
  Table table({"RUN", "CASE"}, {true, false});
  table.add_row({"5", "F11"});
  table.add_row({"123", "m1F11si"});
  std::ostringstream out;
  table.print(out);
  EXPECT_EQ(out.str(),
            "RUN  CASE\n"
            "  5  F11\n"
            "123  m1F11si\n");
}

TEST(CliFormat, PercentTimesAndBar) {
  EXPECT_EQ(percent(0.456), "45%");
  EXPECT_EQ(percent(1.0), "100%");
  EXPECT_EQ(percent(-1.0), "0%");
  EXPECT_EQ(utc_time(0), "-");
  EXPECT_EQ(utc_time(86400000), "1970-01-02 00:00:00Z");
  EXPECT_EQ(ProgressDisplay::bar(0.5, 10), "[#####     ]  50%");
  EXPECT_EQ(ProgressDisplay::bar(std::numeric_limits<double>::quiet_NaN(), 4), "[    ]   0%");
}

TEST(CliProgress, PlainLinesOnlyOnStateChangeOrNextTenth) {
  std::ostringstream out;
  std::ostringstream err;
  Io io{out, err, false, false};
  {
    ProgressDisplay display(io, "run 5");
    display.update(v1::RUN_STATE_QUEUED, 0.0);
    display.update(v1::RUN_STATE_RUNNING, 0.01);
    display.update(v1::RUN_STATE_RUNNING, 0.05);  // same tenth: no line
    display.update(v1::RUN_STATE_RUNNING, 0.12);
    display.update(v1::RUN_STATE_SUCCEEDED, 1.0);
  }
  EXPECT_EQ(err.str(),
            "run 5: queued 0%\n"
            "run 5: running 1%\n"
            "run 5: running 12%\n"
            "run 5: succeeded 100%\n");
  EXPECT_EQ(out.str(), "");
}

TEST(CliProgress, TerminalRedrawsInPlaceAndColoursOnlyWhenAsked) {
  std::ostringstream out;
  std::ostringstream err;
  Io io{out, err, true, false};
  {
    ProgressDisplay display(io, "batch 2");
    display.update(v1::RUN_STATE_RUNNING, 0.5);
    display.update(v1::RUN_STATE_SUCCEEDED, 1.0);
  }
  EXPECT_NE(err.str().find("\r"), std::string::npos);
  EXPECT_EQ(err.str().find("\033[32m"), std::string::npos);  // no colour (NO_COLOR)
  EXPECT_EQ(err.str().back(), '\n');
  EXPECT_EQ(state_word(v1::RUN_STATE_FAILED, true), "\033[31mfailed\033[0m");
  EXPECT_EQ(state_word(v1::RUN_STATE_FAILED, false), "failed");
}

TEST(CliCsv, WritesValuesThatReadBackBitForBit) {
  Series a{"eta.WG1", 0.0, 0.005, {0.1, -1e-17, std::numbers::pi, 12345.678901234567}};
  Series b{"surge", 0.0, 0.005, {1.0, 2.0, 3.0, 4.0}};
  std::ostringstream out;
  write_csv(out, {a, b});
  const std::string text = out.str();
  EXPECT_EQ(text.substr(0, text.find('\n')), "time,eta.WG1,surge");
  const auto back = parse_csv(text, "memory.csv");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].name, "eta.WG1");
  EXPECT_EQ(back[0].values, a.values);  // exact: shortest round-trip form
  EXPECT_EQ(back[1].values, b.values);
  // The step is recovered from the written times; 1e-15 s is double rounding of 3 * 0.005.
  EXPECT_CLOSE(back[0].dt_s, 0.005, 0.0, 1e-15);
}

TEST(CliCsv, RefusesChannelsOnDifferentGrids) {
  Series a{"eta.WG1", 0.0, 0.005, {1.0}};
  Series b{"surge", 0.0, 0.01, {1.0}};
  std::ostringstream out;
  try {
    write_csv(out, {a, b});
    FAIL() << "expected CliError";
  } catch (const CliError& e) {
    EXPECT_EQ(e.code(), ExitCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("surge"), std::string::npos);
  }
}

TEST(CliCsv, ParseErrorsNameTheFileLineAndColumn) {
  auto message_of = [](const std::string& text) {
    try {
      parse_csv(text, "rec.csv");
    } catch (const CliError& e) {
      EXPECT_EQ(e.code(), ExitCode::kInvalidArgument);
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message_of("t,eta.WG1\n0,1\n").find("must be time"), std::string::npos);
  EXPECT_NE(message_of("time,eta.WG1\n0,1\n0.1,abc\n").find("rec.csv line 3: column eta.WG1"),
            std::string::npos);
  EXPECT_NE(message_of("time,eta.WG1\n0,1\n0.1\n").find("line 3"), std::string::npos);
  EXPECT_NE(message_of("time,eta.WG1\n0,1\n0.1,2\n0.3,3\n").find("not uniformly sampled"),
            std::string::npos);
  EXPECT_NE(message_of("").find("empty"), std::string::npos);
}

v1::SeriesChunk chunk(const std::string& name, std::int64_t first, std::vector<double> values) {
  v1::SeriesChunk c;
  c.set_channel(name);
  c.set_start_time_s(1.0);
  c.set_dt_s(0.5);
  c.set_first_index(first);
  for (double v : values) c.add_values(v);
  return c;
}

TEST(CliChunks, AssembleChannelsInOrderAndRejectGaps) {
  std::vector<Series> series;
  append_chunk(series, chunk("a", 0, {1, 2}));
  append_chunk(series, chunk("a", 2, {3}));
  append_chunk(series, chunk("b", 0, {4}));
  ASSERT_EQ(series.size(), 2u);
  EXPECT_EQ(series[0].values, (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(series[0].start_time_s, 1.0);
  EXPECT_EQ(series[1].values, (std::vector<double>{4}));
  EXPECT_THROW(append_chunk(series, chunk("b", 5, {1})), CliError);
  EXPECT_THROW(append_chunk(series, chunk("c", 3, {1})), CliError);
}

TEST(CliSummary, PeaksRelativeToTheOddPeakPerChannel) {
  // odd = 2 cos, even = -0.5 at its extreme: |even| / |odd| = 0.25 exactly.
  const std::vector<Series> parts{{"eta.WG9.odd", 0, 0.1, {0.0, 2.0, -1.0}},
                                  {"eta.WG9.even", 0, 0.1, {0.1, -0.5, 0.2}},
                                  {"surge.odd", 0, 0.1, {0.0, 0.0}},
                                  {"surge.even", 0, 0.1, {0.3, 0.0}},
                                  {"unrelated", 0, 0.1, {9.0}}};
  const auto summary = summarize_parts(parts);
  ASSERT_EQ(summary.size(), 2u);
  EXPECT_EQ(summary[0].channel, "eta.WG9");
  EXPECT_EQ(summary[0].reference, "odd");
  EXPECT_EQ(summary[0].peaks.at("odd"), 2.0);
  EXPECT_EQ(summary[0].relative.at("even"), 0.25);
  EXPECT_EQ(summary[0].relative.at("odd"), 1.0);
  // A zero odd peak gives no ratio rather than inf.
  EXPECT_TRUE(summary[1].relative.empty());
  std::ostringstream out;
  print_summary_table(out, summary);
  EXPECT_NE(out.str().find("eta.WG9  odd"), std::string::npos);
  EXPECT_NE(out.str().find("0.250"), std::string::npos);
  EXPECT_EQ(to_json(summary)[0]["relative"]["even"], 0.25);
}

TEST(CliSummary, MeanCarryingPartsAreMeasuredFromTheServersBaseline) {
  // A line tension with 66.7 N pretension: the even part sits at 66.7 + up to 2 N of drift.
  const std::vector<Series> parts{{"tension.ML1.odd", 0, 0.1, {0.0, 8.0, -4.0}},
                                  {"tension.ML1.even", 0, 0.1, {66.7, 68.7, 66.9}},
                                  {"tension.ML1.even_super", 0, 0.1, {0.0, 0.4, -0.2}}};
  const auto server = nlohmann::json::parse(
      R"({"channels": [{"channel": "tension.ML1", "baseline": 66.7}]})");
  const auto summary = summarize_parts(parts, server);
  ASSERT_EQ(summary.size(), 1u);
  EXPECT_EQ(summary[0].baseline, 66.7);
  EXPECT_NEAR(summary[0].peaks.at("even"), 2.0, 1e-12);  // not 68.7
  EXPECT_EQ(summary[0].peaks.at("even_super"), 0.4);    // zero-mean parts from 0
  EXPECT_NEAR(summary[0].relative.at("even"), 0.25, 1e-12);
  // No summary from the server (or an unreadable one): measured from 0.
  EXPECT_EQ(summarize_parts(parts, nlohmann::json())[0].peaks.at("even"), 68.7);
  EXPECT_EQ(to_json(summary)[0]["baseline"], 66.7);
}

TEST(CliSummary, RoundOffChannelsTheServerFlagsGetNoRatios) {
  // The server's summary says sway is round-off beside surge (engine/analysis summarize:
  // ChannelSummary::negligible), and that heave's odd part is round-off (a null ratio).
  const std::vector<Series> parts{{"surge.odd", 0, 0.1, {0.0, 0.08}},
                                  {"surge.even", 0, 0.1, {0.0, 0.03}},
                                  {"sway.odd", 0, 0.1, {0.0, 9e-16}},
                                  {"sway.even", 0, 0.1, {0.0, 1.8e-15}},
                                  {"heave.odd", 0, 0.1, {0.0, 1e-19}},
                                  {"heave.even", 0, 0.1, {0.0, 0.01}}};
  const auto server = nlohmann::json::parse(R"({"channels": [
      {"channel": "surge", "baseline": 0, "negligible": false, "unit": "m",
       "parts": {"odd": {"peak": 0.08, "ratio_to_odd": 1.0}}},
      {"channel": "sway", "baseline": 0, "negligible": true,
       "parts": {"odd": {"peak": 9e-16, "ratio_to_odd": null}}},
      {"channel": "heave", "baseline": 0, "negligible": false,
       "parts": {"odd": {"peak": 1e-19, "ratio_to_odd": null}}}]})");
  const auto summary = summarize_parts(parts, server);
  ASSERT_EQ(summary.size(), 3u);
  EXPECT_FALSE(summary[0].negligible);
  EXPECT_NEAR(summary[0].relative.at("even"), 0.375, 1e-12);
  EXPECT_TRUE(summary[1].negligible);
  EXPECT_TRUE(summary[1].relative.empty());
  EXPECT_EQ(summary[1].peaks.at("even"), 1.8e-15);  // the peaks are still shown
  EXPECT_FALSE(summary[2].negligible);
  EXPECT_TRUE(summary[2].no_ratios);
  EXPECT_TRUE(summary[2].relative.empty());
  std::ostringstream out;
  print_summary_table(out, summary);
  EXPECT_NE(out.str().find("sway     round-off"), std::string::npos) << out.str();
  EXPECT_EQ(out.str().find("2.000"), std::string::npos) << out.str();  // no 200 % of round-off
  EXPECT_EQ(to_json(summary)[1]["negligible"], true);
  // The reference peak carries the server's unit (rows of m, deg, N and N m share a column).
  EXPECT_NE(out.str().find("0.08 m"), std::string::npos) << out.str();
  EXPECT_EQ(to_json(summary)[0]["unit"], "m");
  EXPECT_EQ(to_json(summary)[1]["unit"], "");  // the server named none
}

TEST(CliCompare, UnitsAreShownAndRoundOffChannelsGetNoRatios) {
  // A unidirectional case: the sway of both runs is round-off (the server's negligible), so
  // its NRMSE of 0.39 is a ratio of round-off and must not read as a misfit.
  v1::CompareRunsResponse response;
  auto* surge = response.add_comparisons();
  surge->set_channel("surge");
  surge->set_unit("m");
  surge->set_samples(100);
  surge->set_peak_a(0.08);
  surge->set_peak_b(0.081);
  surge->set_peak_ratio(1.0125);
  surge->set_nrmse(0.05);
  surge->set_correlation(0.999);
  auto* sway = response.add_comparisons();
  sway->set_channel("sway");
  sway->set_unit("m");
  sway->set_samples(100);
  sway->set_peak_a(1e-17);
  sway->set_peak_b(2e-17);
  sway->set_nrmse(0.39);
  sway->set_negligible(true);
  std::ostringstream out;
  print_comparison_table(out, response);
  const std::string text = out.str();
  EXPECT_NE(text.find("UNIT"), std::string::npos) << text;
  EXPECT_NE(text.find("round-off"), std::string::npos) << text;
  EXPECT_EQ(text.find("0.390"), std::string::npos) << text;  // sway's NRMSE is not shown
  EXPECT_NE(text.find("0.050"), std::string::npos) << text;  // surge's is
}

TEST(CliSummary, FourPhaseSetsAreRelativeToH1) {
  const std::vector<Series> parts{
      {"x.h0", 0, 1, {0.1}}, {"x.h1", 0, 1, {-4.0}}, {"x.h2", 0, 1, {1.0}}, {"x.h3", 0, 1, {0.2}}};
  const auto summary = summarize_parts(parts);
  ASSERT_EQ(summary.size(), 1u);
  EXPECT_EQ(summary[0].reference, "h1");
  EXPECT_EQ(summary[0].relative.at("h2"), 0.25);
}

}  // namespace
}  // namespace basintwin::cli
