// Unit tests of what the CLI prints and reads: the stable JSON form (docs/cli.md), tables,
// the progress bar, CSV written exactly and read strictly, chunk assembly, and the
// decomposition summary (peaks relative to the odd peak).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>

#include "client-cli/commands.hpp"
#include "client-cli/csv.hpp"
#include "client-cli/decomposition_summary.hpp"
#include "client-cli/exit_codes.hpp"
#include "client-cli/output.hpp"
#include "client-cli/progress.hpp"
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
  for (const char* key : {"group_index", "progress", "error", "spec_hash", "engine_version",
                          "created_at_unix_ms", "started_at_unix_ms", "finished_at_unix_ms",
                          "reused_from_run_id", "attempts", "worker", "executor_job", "version"}) {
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

// A typed summary as the server sends it (DecompositionSummary): the numbers are the server's
// and the CLI shows them as they are.
v1::PartPeak* add_part(v1::ChannelSummary* c, const std::string& part, double peak,
                       std::optional<double> ratio) {
  auto* p = c->add_parts();
  p->set_part(part);
  p->set_valid(true);
  p->set_peak(peak);
  if (ratio) p->set_ratio_to_odd(*ratio);
  return p;
}

TEST(CliSummary, RowsAreTheServersPeaksAndRatios) {
  v1::DecompositionSummary summary;
  auto* wg9 = summary.add_channels();
  wg9->set_channel("eta.WG9");
  wg9->set_unit("m");
  wg9->set_complete(true);
  add_part(wg9, "odd", 2.0, 1.0);
  add_part(wg9, "even", 0.5, 0.25);
  auto* surge = summary.add_channels();
  surge->set_channel("surge");
  surge->set_complete(true);
  add_part(surge, "odd", 0.0, std::nullopt);  // a zero odd peak: the server gives no ratio
  add_part(surge, "even", 0.3, std::nullopt);
  const auto rows = summary_rows(summary);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].channel, "eta.WG9");
  EXPECT_EQ(rows[0].reference, "odd");
  EXPECT_EQ(rows[0].peaks.at("odd"), 2.0);
  EXPECT_EQ(rows[0].relative.at("even"), 0.25);
  EXPECT_EQ(rows[0].relative.at("odd"), 1.0);
  EXPECT_TRUE(rows[1].relative.empty());
  std::ostringstream out;
  print_summary_table(out, rows);
  EXPECT_NE(out.str().find("eta.WG9  odd"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("0.250"), std::string::npos);
  EXPECT_NE(out.str().find("2 m"), std::string::npos) << out.str();
  EXPECT_EQ(to_json(rows)[0]["relative"]["even"], 0.25);
  // --channels surge.even keeps that part and its channel; the reference peak is still the
  // odd peak the ratios are relative to.
  const auto picked = summary_rows(summary, {"eta.WG9.even"});
  ASSERT_EQ(picked.size(), 1u);
  EXPECT_EQ(picked[0].peaks.size(), 1u);
  EXPECT_EQ(picked[0].relative.at("even"), 0.25);
  EXPECT_EQ(picked[0].reference_peak, 2.0);
}

TEST(CliSummary, RoundOffChannelsTheServerFlagsGetNoRatios) {
  // The server says sway is round-off beside surge (engine/analysis summarize:
  // ChannelSummary::negligible): no ratios, the peaks still shown.
  v1::DecompositionSummary summary;
  auto* surge = summary.add_channels();
  surge->set_channel("surge");
  surge->set_unit("m");
  add_part(surge, "odd", 0.08, 1.0);
  add_part(surge, "even", 0.03, 0.375);
  auto* sway = summary.add_channels();
  sway->set_channel("sway");
  sway->set_negligible(true);
  add_part(sway, "odd", 9e-16, std::nullopt);
  add_part(sway, "even", 1.8e-15, std::nullopt);
  auto* tension = summary.add_channels();
  tension->set_channel("tension.ML1");
  tension->set_baseline(66.7);
  add_part(tension, "odd", 8.0, 1.0);
  add_part(tension, "even", 2.0, 0.25)->set_reference(66.7);
  auto* empty = tension->add_parts();  // every sample NaN: no peak
  empty->set_part("even_super");
  const auto rows = summary_rows(summary);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_TRUE(rows[1].negligible);
  EXPECT_TRUE(rows[1].relative.empty());
  EXPECT_EQ(rows[1].peaks.at("even"), 1.8e-15);
  EXPECT_EQ(rows[2].baseline, 66.7);
  EXPECT_EQ(rows[2].peaks.count("even_super"), 0u);
  std::ostringstream out;
  print_summary_table(out, rows);
  EXPECT_NE(out.str().find("sway         round-off"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("0.08 m"), std::string::npos) << out.str();
  EXPECT_EQ(to_json(rows)[1]["negligible"], true);
  EXPECT_EQ(to_json(rows)[1]["unit"], "");  // the server named none
}

TEST(CliSummary, TheTypedSummaryPrintsInTheStoredShape) {
  // The stored summary's shape (server/bridge/summary_json.cpp): parts by name, null for a
  // part with no peak and for numbers that are NaN or absent.
  v1::DecompositionSummary summary;
  summary.set_dt_s(0.005);
  summary.set_samples(12001);
  summary.mutable_filter()->set_cutoff_hz(std::nan(""));
  auto* c = summary.add_channels();
  c->set_channel("surge");
  c->set_complete(false);
  c->set_message("NaN in run 3");
  add_part(c, "odd", 0.08, 1.0);
  c->add_parts()->set_part("even");
  c->mutable_free_superharmonic_packet()->set_group_time_s(30.0);
  const auto j = summary_object(summary);
  EXPECT_EQ(j["samples"], 12001);
  EXPECT_TRUE(j["filter"]["cutoff_hz"].is_null());
  const auto& ch = j["channels"][0];
  EXPECT_EQ(ch["message"], "NaN in run 3");
  EXPECT_EQ(ch["parts"]["odd"]["ratio_to_odd"], 1.0);
  EXPECT_TRUE(ch["parts"]["even"].is_null());
  EXPECT_TRUE(ch["free_superharmonic_packet"]["arrival_time_s"].is_null());
  EXPECT_EQ(ch["free_superharmonic_packet"]["group_time_s"], 30.0);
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

}  // namespace
}  // namespace basintwin::cli
