// End-to-end tests of the `basintwin` CLI: the real binary against the real
// `basintwin-server serve` (real engine, real SQLite store in a TempDir) on a free loopback
// port, driven as a user or a script drives it. Checked: the catalogue, a paired F11 run
// followed to its end, run listings, a series download checked sample for sample against
// the server's stored checksum (FNV-1a 64 of the float64 samples, runs.proto ChannelInfo),
// the decomposition summary checked against the parts and against the two member series,
// a measured upload pairing like the simulation, the paper matrix as pairs, a steepness
// sweep against second-order scaling, cancellation, a token server, and the error paths
// with their exit codes (docs/cli.md).
#include <gtest/gtest.h>

#include <sqlite3.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <future>
#include <memory>
#include <set>
#include <string>
#include <thread>

#include "engine/io/csv.hpp"
#include "tests/testing/closeness.hpp"
#include "tests/testing/process.hpp"
#include "tests/testing/server_process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace bt = basintwin::testing;
using nlohmann::json;

namespace {

// Exit codes of docs/cli.md.
constexpr int kExitInvalidArgument = 3;
constexpr int kExitNotFound = 4;
constexpr int kExitUnavailable = 5;
constexpr int kExitCancelled = 7;
constexpr int kExitNotReady = 8;
constexpr int kExitUnauthenticated = 9;

// The odd part of a pair is (X_0 - X_180) / 2 (docs/analysis.md). The server computes
// it from the same stored doubles the CLI downloads, so only the rounding of one
// subtraction and one halving separates the two: 1e-12 of the channel's range.
constexpr double kOddPartRangeTolerance = 1e-12;

// FNV-1a 64 of the samples as float64 little-endian, 16 lowercase hex digits: the checksum
// runs.proto documents for ChannelInfo.
std::string fnv1a64(const std::vector<double>& values) {
  std::uint64_t state = 0xcbf29ce484222325ULL;
  for (const double v : values) {
    const auto bits = std::bit_cast<std::uint64_t>(v);
    for (int b = 0; b < 8; ++b) {
      state ^= (bits >> (8 * b)) & 0xFF;
      state *= 0x100000001b3ULL;
    }
  }
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string hex(16, '0');
  for (int i = 0; i < 16; ++i) hex[15 - i] = kDigits[(state >> (4 * i)) & 0xF];
  return hex;
}

class CliEndToEnd : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new bt::TempDir("basintwin-cli-e2e");
    server_ = new bt::ServerProcess(bt::project_binary("basintwin-server"),
                                    {"serve", "--data-dir", (dir_->path() / "data").string(),
                                     "--grpc-listen", "127.0.0.1:{port}", "--workers", "2"},
                                    dir_->path() / "server.log");
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
    delete dir_;
    dir_ = nullptr;
  }
  void TearDown() override {
    if (HasFailure()) std::cerr << "--- server log ---\n" << server_->log() << "\n";
  }

  // Runs `basintwin --server <the test server> args...`.
  static bt::ProcessResult cli(std::vector<std::string> args) {
    args.insert(args.begin(), {"--server", server_->address()});
    return bt::run_process(bt::project_binary("basintwin"), args);
  }
  static json cli_json(std::vector<std::string> args) {
    args.insert(args.begin(), {"--output", "json"});
    const auto result = cli(args);
    EXPECT_EQ(result.exit_code, 0) << result.err;
    return json::parse(result.out);
  }
  static std::filesystem::path path(const std::string& name) { return dir_->path() / name; }

  // Cancels what a test submitted only to read back its resolved spec (`target` is a run id
  // or `--batch ID`): the engine may have finished it before the cancel arrives (60 s of F11
  // is under a second of CPU), so "nothing left to cancel" is accepted as well as a cancel;
  // any other outcome fails.
  static void cancel_unless_finished(std::vector<std::string> target) {
    target.insert(target.begin(), "cancel");
    const auto result = cli(target);
    if (result.exit_code == 0) return;
    EXPECT_EQ(result.exit_code, kExitNotReady) << result.err;
    EXPECT_TRUE(result.err.find("has no QUEUED or RUNNING run") != std::string::npos ||
                result.err.find("only QUEUED or RUNNING runs can be cancelled") !=
                    std::string::npos)
        << result.err;
  }

  // A spread F14s spec lengthened to `duration` seconds: its frequency count grows with the
  // duration (docs/cases.md) and its setup's pair sums with the square of the component
  // count, so 180 s (4845 components) keeps a worker busy in setup for seconds (the server's
  // admission estimate: about 10 s of CPU, against about 1 s for 60 s); a cancel stops it
  // there (the engine polls for cancellation during setup). For tests that need a run still
  // queued or running a few CLI calls after its submission, whatever the engine's speed.
  static json long_f14s_spec(const std::string& name, double duration = 180.0) {
    json spec = cli_json({"cases", "F14s"})["spec"];
    EXPECT_TRUE(spec.is_object());
    spec["name"] = name;
    spec["duration"] = duration;
    spec["wave"].erase("n_frequencies");
    return spec;
  }

  // The F11 pair, submitted once for the suite and followed to its end.
  static const json& f11_pair() {
    static const json pair = [] {
      const auto result = cli({"--output", "json", "submit", "F11", "--paired", "--wait"});
      EXPECT_EQ(result.exit_code, 0) << result.err;
      // Progress goes to stderr as plain lines (stderr is not a terminal here).
      EXPECT_NE(result.err.find(": succeeded 100%"), std::string::npos) << result.err;
      return json::parse(result.out);
    }();
    return pair;
  }

  static bt::TempDir* dir_;
  static bt::ServerProcess* server_;
};

bt::TempDir* CliEndToEnd::dir_ = nullptr;
bt::ServerProcess* CliEndToEnd::server_ = nullptr;

TEST_F(CliEndToEnd, CasesListsThePaperMatrixWithDerivedColumns) {
  const json cases = cli_json({"cases"});
  ASSERT_TRUE(cases.is_array());
  auto find = [&](const std::string& name) {
    const auto it =
        std::find_if(cases.begin(), cases.end(), [&](const json& c) { return c["name"] == name; });
    EXPECT_NE(it, cases.end()) << name;
    return it == cases.end() ? json() : *it;
  };
  const json f11 = find("F11");
  const json f11i = find("F11i");
  EXPECT_EQ(f11["phase_deg"], 0.0);
  EXPECT_EQ(f11i["phase_deg"], 180.0);
  // kp = (2 pi / Tp)^2 / g, the column's definition (docs/cases.md): recomputed here.
  const double tp = f11["tp_s"].get<double>();
  EXPECT_CLOSE(f11["kp_deep_rad_per_m"].get<double>(), std::pow(2 * M_PI / tp, 2) / 9.81, 1e-12,
               0.0);
  const auto table = cli({"cases"});
  EXPECT_EQ(table.exit_code, 0);
  EXPECT_NE(table.out.find("F14si"), std::string::npos);
  EXPECT_NE(table.out.find("KP*ETA"), std::string::npos);
}

TEST_F(CliEndToEnd, SubmitPairedWaitEndsWithBothTwinsSucceeded) {
  const json& pair = f11_pair();
  EXPECT_EQ(pair["batch"]["kind"], "pair");
  EXPECT_EQ(pair["batch"]["state"], "succeeded");
  ASSERT_EQ(pair["runs"].size(), 2u);
  EXPECT_EQ(pair["runs"][0]["phase_deg"], 0.0);
  EXPECT_EQ(pair["runs"][1]["phase_deg"], 180.0);
  for (const auto& run : pair["runs"]) {
    EXPECT_EQ(run["state"], "succeeded");
    EXPECT_EQ(run["case_name"], "F11");
  }
  // `runs --batch` lists the same two, and `--state` filters.
  const auto batch_id = std::to_string(pair["batch"]["id"].get<std::int64_t>());
  const json listed = cli_json({"runs", "--batch", batch_id});
  ASSERT_EQ(listed.size(), 2u);
  EXPECT_EQ(listed[0]["id"], pair["runs"][0]["id"]);
  const json failed = cli_json({"runs", "--batch", batch_id, "--state", "failed"});
  EXPECT_TRUE(failed.empty());
  const auto table = cli({"runs", "--batch", batch_id});
  EXPECT_EQ(table.exit_code, 0);
  EXPECT_NE(table.out.find("succeeded"), std::string::npos);
}

TEST_F(CliEndToEnd, RunsNewestFirstWithLimitAndBeforePagesOnTheServer) {
  const json& pair = f11_pair();
  const auto crest = pair["runs"][0]["id"].get<std::int64_t>();
  const auto trough = pair["runs"][1]["id"].get<std::int64_t>();
  // Every run, oldest first (the default), then newest first: the same ids reversed.
  const json all = cli_json({"runs"});
  ASSERT_GE(all.size(), 2u);
  const json newest = cli_json({"runs", "--newest-first"});
  ASSERT_EQ(newest.size(), all.size());
  for (std::size_t i = 0; i < all.size(); ++i) {
    EXPECT_EQ(newest[i]["id"], all[all.size() - 1 - i]["id"]);
  }
  // --limit keeps the first N of the order; --before keeps ids below it.
  const json one = cli_json({"runs", "--newest-first", "--limit", "1"});
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0]["id"], newest[0]["id"]);
  const json below = cli_json({"runs", "--newest-first", "--before", std::to_string(trough),
                               "--batch", std::to_string(pair["batch"]["id"].get<std::int64_t>())});
  ASSERT_EQ(below.size(), 1u);
  EXPECT_EQ(below[0]["id"], crest);
  const auto bad = cli({"runs", "--limit", "0"});
  EXPECT_EQ(bad.exit_code, kExitInvalidArgument) << bad.err;
  EXPECT_NE(bad.err.find("basintwin: error: --limit = \"0\""), std::string::npos) << bad.err;
}

TEST_F(CliEndToEnd, SeriesCsvHoldsExactlyWhatTheServerStored) {
  const json& pair = f11_pair();
  const auto run_id = std::to_string(pair["runs"][0]["id"].get<std::int64_t>());
  const json shown = cli_json({"show", run_id});
  ASSERT_FALSE(shown["channels"].empty());
  EXPECT_EQ(shown["spec"]["name"], "F11");

  const auto csv = path("f11-crest.csv");
  const auto result = cli({"series", run_id, "--out", csv.string()});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_TRUE(result.out.empty());  // the data went to the file; the message to stderr
  EXPECT_NE(result.err.find("wrote"), std::string::npos);
  const auto table = basintwin::io::read_csv(csv);
  ASSERT_EQ(table.channels.size(), shown["channels"].size());
  for (const auto& info : shown["channels"]) {
    const auto column = table.find(info["name"].get<std::string>());
    ASSERT_TRUE(column) << info["name"];
    const auto& values = table.columns[*column];
    EXPECT_EQ(static_cast<std::int64_t>(values.size()), info["sample_count"].get<std::int64_t>());
    EXPECT_EQ(fnv1a64(values), info["checksum"].get<std::string>()) << info["name"];
    EXPECT_EQ(table.time.front(), info["start_time_s"].get<double>());
  }
  // A window and a channel list: only that channel, only those times.
  const auto window = path("window.csv");
  ASSERT_EQ(cli({"series", run_id, "--channels", table.channels.front(), "--from", "25", "--to",
                 "35", "--out", window.string()})
                .exit_code,
            0);
  const auto part = basintwin::io::read_csv(window);
  ASSERT_EQ(part.channels.size(), 1u);
  EXPECT_GE(part.time.front(), 25.0 - 1e-9);
  EXPECT_LE(part.time.back(), 35.0 + 1e-9);
  // A window past the record's end holds nothing: refused (exit 3) naming the record's span,
  // not a header-only CSV with exit 0.
  const auto empty = path("empty.csv");
  const auto beyond =
      cli({"series", run_id, "--from", "1000", "--to", "2000", "--out", empty.string()});
  EXPECT_EQ(beyond.exit_code, kExitInvalidArgument) << beyond.err;
  EXPECT_NE(beyond.err.find("start_time = 1000: the window [1000, 2000] s holds no sample"),
            std::string::npos)
      << beyond.err;
  EXPECT_FALSE(std::filesystem::exists(empty));
}

TEST_F(CliEndToEnd, DecompositionSummaryMatchesThePartsAndTheMemberSeries) {
  const json& pair = f11_pair();
  const auto batch_id = std::to_string(pair["batch"]["id"].get<std::int64_t>());
  const json info = cli_json({"decomposition", batch_id});
  EXPECT_EQ(info["state"], "succeeded");
  ASSERT_FALSE(info["parts"].empty());

  const json summary = cli_json({"decomposition", batch_id, "--summary"});
  ASSERT_FALSE(summary["channels"].empty());
  const auto parts_csv = path("parts.csv");
  ASSERT_EQ(cli({"decomposition", batch_id, "--out", parts_csv.string()}).exit_code, 0);
  const auto parts = basintwin::io::read_csv(parts_csv);
  std::set<std::string> negligible;
  for (const auto& row : summary["channels"]) {
    const std::string channel = row["channel"];
    EXPECT_EQ(row["reference"], "odd");
    if (row["negligible"].get<bool>()) {
      negligible.insert(channel);
      EXPECT_TRUE(row["relative"].empty()) << channel << ": ratios of round-off";
    } else {
      EXPECT_EQ(row["relative"]["odd"], 1.0) << channel;
    }
    // Each peak is max |x| of the downloaded part, measured from the channel's baseline (its
    // static level) for the parts that carry the mean.
    const double baseline = row["baseline"].get<double>();
    for (const auto& [part, peak] : row["peaks"].items()) {
      const auto column = parts.find(channel + "." + part);
      ASSERT_TRUE(column) << channel << "." << part;
      const bool mean_part = part == "even" || part == "even_sub" || part == "h0";
      const double from = mean_part ? baseline : 0.0;
      double max_abs = 0.0;
      for (const double v : parts.columns[*column]) max_abs = std::max(max_abs, std::abs(v - from));
      EXPECT_EQ(peak.get<double>(), max_abs) << channel << "." << part;
    }
  }
  // F11 is unidirectional and symmetric about the floater's x-z plane: exactly the
  // out-of-plane channels are round-off (1e-12 N, 1e-13 deg), flagged by the server's summary.
  EXPECT_EQ(negligible,
            (std::set<std::string>{"sway", "roll", "yaw", "force.Fy", "force.Mx", "force.Mz"}));
  // The odd part of a wave gauge is half the difference of the crest and trough records.
  const auto crest = path("crest.csv");
  const auto trough = path("trough.csv");
  ASSERT_EQ(cli({"series", std::to_string(pair["runs"][0]["id"].get<std::int64_t>()), "--out",
                 crest.string()})
                .exit_code,
            0);
  ASSERT_EQ(cli({"series", std::to_string(pair["runs"][1]["id"].get<std::int64_t>()), "--out",
                 trough.string()})
                .exit_code,
            0);
  const auto x0 = basintwin::io::read_csv(crest);
  const auto x180 = basintwin::io::read_csv(trough);
  const std::string gauge = x0.channels.front();
  const auto odd_column = parts.find(gauge + ".odd");
  ASSERT_TRUE(odd_column) << gauge;
  const auto& odd = parts.columns[*odd_column];
  const auto& a = x0.columns[0];
  const auto& b = x180.columns[*x180.find(gauge)];
  ASSERT_EQ(odd.size(), a.size());
  std::vector<double> half_difference(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) half_difference[i] = 0.5 * (a[i] - b[i]);
  EXPECT_TRUE(bt::ArraysClose(odd, half_difference, {0.0, 0.0, kOddPartRangeTolerance}));
  // The table form names the reference and the ratio columns.
  const auto table = cli({"decomposition", batch_id, "--summary"});
  EXPECT_EQ(table.exit_code, 0);
  EXPECT_NE(table.out.find("even/ref"), std::string::npos) << table.out;
}

// The summary stored in the server's database (summaries.summary_json), read with SQLite
// read-only beside the running server (WAL: a reader sees the last commit).
json stored_summary(const std::filesystem::path& database, std::int64_t batch_id) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2(database.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* statement = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db,
                               "SELECT s.summary_json FROM summaries s JOIN decompositions d "
                               "ON d.id = s.decomposition_id WHERE d.batch_id = ? AND "
                               "d.group_index = 0",
                               -1, &statement, nullptr),
            SQLITE_OK)
      << sqlite3_errmsg(db);
  sqlite3_bind_int64(statement, 1, batch_id);
  std::string text;
  if (sqlite3_step(statement) == SQLITE_ROW) {
    text = reinterpret_cast<const char*>(sqlite3_column_text(statement, 0));
  }
  sqlite3_finalize(statement);
  sqlite3_close(db);
  return text.empty() ? json() : json::parse(text);
}

TEST_F(CliEndToEnd, SummaryIsTheSummaryTheServerStored) {
  // `decomposition --summary` prints the server's typed summary (runs.proto
  // DecompositionSummary), read from the summary the server stored when it decomposed the
  // pair: every number equal, none recomputed by the CLI.
  const json& pair = f11_pair();
  const std::int64_t batch = pair["batch"]["id"].get<std::int64_t>();
  const json stored = stored_summary(dir_->path() / "data" / "basintwin.db", batch);
  ASSERT_TRUE(stored.is_object());
  ASSERT_FALSE(stored["channels"].empty());
  const auto batch_id = std::to_string(batch);
  // The whole summary, as JSON: the typed message in the stored shape, field for field.
  EXPECT_EQ(cli_json({"decomposition", batch_id})["summary"], stored);
  const json summary = cli_json({"decomposition", batch_id, "--summary"});
  EXPECT_EQ(summary["server_summary"], stored);
  ASSERT_EQ(summary["channels"].size(), stored["channels"].size());
  for (std::size_t c = 0; c < stored["channels"].size(); ++c) {
    const json& want = stored["channels"][c];
    const json& row = summary["channels"][c];
    const std::string channel = want["channel"];
    EXPECT_EQ(row["channel"], channel);
    EXPECT_EQ(row["unit"], want["unit"]) << channel;
    EXPECT_EQ(row["baseline"], want["baseline"]) << channel;
    EXPECT_EQ(row["negligible"], want["negligible"]) << channel;
    for (const auto& [part, p] : want["parts"].items()) {
      ASSERT_TRUE(p.is_object()) << channel << "." << part;
      EXPECT_EQ(row["peaks"][part], p["peak"]) << channel << "." << part;
      if (p["ratio_to_odd"].is_null()) {
        EXPECT_FALSE(row["relative"].contains(part)) << channel << "." << part;
      } else {
        EXPECT_EQ(row["relative"][part], p["ratio_to_odd"]) << channel << "." << part;
      }
    }
  }
  // --channels keeps the rows and columns of the parts named, with the server's numbers.
  const json picked =
      cli_json({"decomposition", batch_id, "--summary", "--channels", "surge.even_sub"});
  ASSERT_EQ(picked["channels"].size(), 1u);
  const auto surge = std::find_if(stored["channels"].begin(), stored["channels"].end(),
                                  [](const json& c) { return c["channel"] == "surge"; });
  ASSERT_NE(surge, stored["channels"].end());
  EXPECT_EQ(picked["channels"][0]["peaks"],
            json({{"even_sub", (*surge)["parts"]["even_sub"]["peak"]}}));
  EXPECT_EQ(picked["channels"][0]["relative"]["even_sub"],
            (*surge)["parts"]["even_sub"]["ratio_to_odd"]);
}

TEST_F(CliEndToEnd, UploadedTwinsPairAndCompareEqualToTheSimulation) {
  // The simulated F11 pair, downloaded and uploaded again as a "measured" pair: the server
  // must decompose it like the simulation, and compare must find no difference.
  const json& pair = f11_pair();
  const auto crest_id = std::to_string(pair["runs"][0]["id"].get<std::int64_t>());
  const auto trough_id = std::to_string(pair["runs"][1]["id"].get<std::int64_t>());
  const auto crest = path("measured-crest.csv");
  const auto trough = path("measured-trough.csv");
  ASSERT_EQ(cli({"series", crest_id, "--out", crest.string()}).exit_code, 0);
  ASSERT_EQ(cli({"series", trough_id, "--out", trough.string()}).exit_code, 0);

  const json first =
      cli_json({"upload", crest.string(), "--phase", "0", "--label", "F11-basin-e2e"});
  EXPECT_EQ(first["run"]["source"], "measured");
  EXPECT_EQ(first["batch"]["kind"], "pair");
  const auto measured_crest = std::to_string(first["run"]["id"].get<std::int64_t>());
  const json second = cli_json({"upload", trough.string(), "--phase", "180", "--label",
                                "F11-basin-e2e", "--pair-with", measured_crest});
  EXPECT_EQ(second["batch"]["id"], first["batch"]["id"]);
  const auto batch_id = std::to_string(second["batch"]["id"].get<std::int64_t>());

  // The decomposition is computed after the second upload; wait for the batch to end.
  const auto watched = cli({"watch", "--batch", batch_id});
  ASSERT_EQ(watched.exit_code, 0) << watched.err;
  const json measured = cli_json({"decomposition", batch_id, "--summary"});
  const json simulated = cli_json(
      {"decomposition", std::to_string(pair["batch"]["id"].get<std::int64_t>()), "--summary"});
  ASSERT_EQ(measured["channels"].size(), simulated["channels"].size());
  for (std::size_t i = 0; i < measured["channels"].size(); ++i) {
    for (const auto& [part, peak] : simulated["channels"][i]["peaks"].items()) {
      // Same samples in, same analysis: equal but for the uniform-step estimate of the
      // upload (1e-16 s), far below the 1e-12 allowed here.
      EXPECT_CLOSE(measured["channels"][i]["peaks"][part].get<double>(), peak.get<double>(), 1e-12,
                   0.0);
    }
  }

  const json compared = cli_json({"compare", crest_id, measured_crest});
  ASSERT_FALSE(compared["channels"].empty());
  for (const auto& c : compared["channels"]) {
    EXPECT_EQ(c["rms_diff"].get<double>(), 0.0) << c["channel"];
    EXPECT_EQ(c["peak_ratio"].get<double>(), 1.0) << c["channel"];
    // Pearson correlation of a record with itself, up to the rounding of its sums.
    EXPECT_CLOSE(c["correlation"].get<double>(), 1.0, 1e-12, 0.0) << c["channel"];
    EXPECT_EQ(c["lag_s"].get<double>(), 0.0) << c["channel"];  // not the FFT's round-off
  }

  // A measured trough cannot join the simulated pair (the user wants the two side by side,
  // not one batch): the CLI says what --pair-with takes and how to compare (exit 3, not the
  // phase conflict's exit 8), and the server refuses it too for clients that send batch_id.
  const auto joined = cli({"upload", trough.string(), "--phase", "180", "--label", "F11-basin-e2e",
                           "--pair-with", crest_id});
  EXPECT_EQ(joined.exit_code, kExitInvalidArgument) << joined.err;
  EXPECT_NE(joined.err.find("--pair-with = " + crest_id + ": run " + crest_id + " is a simulation"),
            std::string::npos)
      << joined.err;
  EXPECT_NE(joined.err.find("basintwin compare <measured run> " + crest_id), std::string::npos)
      << joined.err;

  // The measured pair beside the simulated one, part by part: the same samples give the
  // same parts, so every part agrees exactly (the upload's grid equals the simulation's to
  // 1e-16 s, which the comparison takes sample for sample).
  const auto sim_batch = std::to_string(pair["batch"]["id"].get<std::int64_t>());
  const json parts = cli_json({"compare", "--decompositions", batch_id, sim_batch + ":0"});
  ASSERT_FALSE(parts["parts"].empty());
  EXPECT_EQ(parts["a"]["batch_id"].get<std::int64_t>(), std::stoll(batch_id));
  bool saw_odd_surge = false;
  for (const auto& p : parts["parts"]) {
    EXPECT_EQ(p["rms_diff"].get<double>(), 0.0) << p["part"];
    saw_odd_surge = saw_odd_surge || p["part"] == "surge.odd";
    if (p["part"] == "surge.odd") {
      EXPECT_EQ(p["unit"], "m");
      EXPECT_EQ(p["peak_ratio"].get<double>(), 1.0);
    }
  }
  EXPECT_TRUE(saw_odd_surge);
  const json with_series = cli_json({"compare", "--decompositions", batch_id, sim_batch, "--parts",
                                     "surge.odd", "--series", "--decimation", "100"});
  ASSERT_EQ(with_series["parts"].size(), 1u);
  const auto& series = with_series["parts"][0]["series"];
  EXPECT_EQ(series["a"].size(), series["difference"].size());
  EXPECT_EQ(series["a"], series["b"]);
  const auto table =
      cli({"compare", "--decompositions", batch_id, sim_batch, "--parts", "surge.odd,sway.odd"});
  EXPECT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("surge.odd"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("round-off"), std::string::npos) << "sway of unidirectional F11\n"
                                                            << table.out;
  const auto bad_ref = cli({"compare", "--decompositions", batch_id + ":x", sim_batch});
  EXPECT_EQ(bad_ref.exit_code, kExitInvalidArgument) << bad_ref.err;

  // Retention: the measured pair goes whole, never one twin alone; a dry run first.
  const json dry = cli_json({"delete", "--batch", batch_id, "--dry-run"});
  EXPECT_TRUE(dry["dry_run"].get<bool>());
  EXPECT_EQ(dry["run_ids"].size(), 2u);
  EXPECT_EQ(dry["decompositions"], 1);
  EXPECT_GT(dry["sample_bytes"].get<std::int64_t>(), 1000000) << "two records and their parts";
  const auto split = cli({"delete", measured_crest});
  EXPECT_EQ(split.exit_code, 8) << split.err;
  EXPECT_NE(split.err.find("is one of the 2 runs of batch " + batch_id), std::string::npos)
      << split.err;
  const auto deleted = cli({"delete", "--batch", batch_id});
  EXPECT_EQ(deleted.exit_code, 0) << deleted.err;
  EXPECT_NE(deleted.out.find("deleted 1 batch(es) (" + batch_id + ")"), std::string::npos)
      << deleted.out;
  EXPECT_EQ(cli({"show", "--batch", batch_id}).exit_code, 4);
  EXPECT_EQ(cli({"prune"}).exit_code, kExitInvalidArgument);
  EXPECT_EQ(cli({"prune", "--state", "running"}).exit_code, kExitInvalidArgument);
  const json none = cli_json({"prune", "--older-than", "30d", "--dry-run"});
  EXPECT_TRUE(none["batch_ids"].empty()) << "nothing here is 30 days old";
}

TEST_F(CliEndToEnd, PaperMatrixIsEveryCrestCaseAsAPairAndCancelBatchStopsIt) {
  std::vector<std::string> crest_cases;
  for (const auto& c : cli_json({"cases"})) {
    if (c["phase_deg"] == 0.0 && c["wave_type"] != "still") crest_cases.push_back(c["name"]);
  }
  ASSERT_FALSE(crest_cases.empty());
  const json submitted = cli_json({"batch", "--matrix", "paper", "--fresh"});
  EXPECT_EQ(submitted["batch"]["kind"], "pair");
  EXPECT_EQ(submitted["batch"]["label"], "paper-matrix");
  EXPECT_EQ(submitted["batch"]["group_count"].get<std::size_t>(), crest_cases.size());
  ASSERT_EQ(submitted["runs"].size(), 2 * crest_cases.size());
  for (std::size_t g = 0; g < crest_cases.size(); ++g) {
    const auto& crest = submitted["runs"][2 * g];
    const auto& trough = submitted["runs"][2 * g + 1];
    EXPECT_EQ(crest["case_name"], crest_cases[g]);
    EXPECT_EQ(trough["case_name"], crest_cases[g]);
    EXPECT_EQ(crest["phase_deg"], 0.0);
    EXPECT_EQ(trough["phase_deg"], 180.0);
  }
  const auto batch_id = std::to_string(submitted["batch"]["id"].get<std::int64_t>());
  const auto cancelled = cli({"cancel", "--batch", batch_id});
  ASSERT_EQ(cancelled.exit_code, 0) << cancelled.err;
  const auto watched = cli({"watch", "--batch", batch_id});
  EXPECT_EQ(watched.exit_code, kExitCancelled) << watched.err;
}

TEST_F(CliEndToEnd, SteepnessSweepScalesOddPartsWithAAndEvenPartsWithASquared) {
  // Second-order wave theory (Sharma & Dean 1981; docs/analysis.md, scaling checks): the
  // odd (linear) part of an elevation record is proportional to the focus amplitude A and
  // the even part (bound and spurious free second-order waves) to A^2. Wave-only runs have
  // no third-order term and the engine truncates tiny free waves relative to the largest
  // (docs/waves.md), which scales with A as well: the ratios are exact but for rounding
  // (3e-15 measured on 2026-12-13), so 1e-12 leaves room without hiding a real error.
  constexpr double kScalingTolerance = 1e-12;
  const auto file = path("sweep.json");
  std::ofstream(file) << R"({"label": "f11-steepness", "cases": ["F11"]})";
  const auto result = cli({"--output", "json", "batch", "--file", file.string(), "--sweep",
                           "steepness=1,1.2", "--wait"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const json sweep = json::parse(result.out);
  EXPECT_EQ(sweep["batch"]["kind"], "sweep");
  ASSERT_EQ(sweep["batch"]["group_count"], 2);
  const auto batch_id = std::to_string(sweep["batch"]["id"].get<std::int64_t>());
  const json base = cli_json({"decomposition", batch_id, "--group", "0", "--summary"});
  const json steeper = cli_json({"decomposition", batch_id, "--group", "1", "--summary"});
  ASSERT_EQ(base["channels"].size(), steeper["channels"].size());
  int gauges = 0;
  for (std::size_t i = 0; i < base["channels"].size(); ++i) {
    const auto& a = base["channels"][i];
    const auto& b = steeper["channels"][i];
    if (!a["channel"].get<std::string>().starts_with("eta.")) continue;
    ++gauges;
    EXPECT_CLOSE(b["peaks"]["odd"].get<double>() / a["peaks"]["odd"].get<double>(), 1.2,
                 kScalingTolerance, 0.0)
        << a["channel"];
    EXPECT_CLOSE(b["peaks"]["even"].get<double>() / a["peaks"]["even"].get<double>(), 1.44,
                 kScalingTolerance, 0.0)
        << a["channel"];
  }
  EXPECT_GT(gauges, 0);

  // Every view of a multi-group batch names the group and its case. The --wait hint lists
  // one command per group; a view without --group says it shows group 0 and how to pick;
  // a group past the last is refused naming the groups.
  EXPECT_NE(result.err.find("  basintwin decomposition " + batch_id +
                            " --group 1 --summary    # F11[steepness_scale=1.2]"),
            std::string::npos)
      << result.err;
  EXPECT_EQ(base["group_count"], 2);
  EXPECT_EQ(steeper["case_name"], "F11[steepness_scale=1.2]");  // a sweep names its axes
  const auto unpicked = cli({"decomposition", batch_id, "--summary"});
  ASSERT_EQ(unpicked.exit_code, 0) << unpicked.err;
  EXPECT_NE(
      unpicked.err.find("batch " + batch_id +
                        " has 2 groups (0 F11[steepness_scale=1], 1 "
                        "F11[steepness_scale=1.2]); showing group 0 (F11[steepness_scale=1]). "
                        "Pick another with --group N."),
      std::string::npos)
      << unpicked.err;
  EXPECT_NE(unpicked.out.find("batch " + batch_id +
                              " group 0 of 2 (F11[steepness_scale=1]): peak of each part"),
            std::string::npos)
      << unpicked.out;
  const auto beyond = cli({"decomposition", batch_id, "--group", "5"});
  EXPECT_EQ(beyond.exit_code, kExitInvalidArgument) << beyond.err;
  EXPECT_NE(beyond.err.find("--group = 5: batch " + batch_id + " has groups 0 to 1 (0 F11"),
            std::string::npos)
      << beyond.err;
}

TEST_F(CliEndToEnd, TheDocsSweepExampleRunsWithTheDirectionCountOfEachSpreading) {
  // docs/cli.md's own example (issue 22, item 1: it exited 3 over wave.n_directions = 1
  // when spreading_deg > 0). The schema's rule (docs/cases.md): 15 directions when spread,
  // 1 when long-crested; the steepness scales the focus amplitude.
  const auto file = path("f14.json");
  std::ofstream(file) << R"({"cases": ["F14"]})";
  const auto result = cli({"--output", "json", "batch", "--file", file.string(), "--sweep",
                           "steepness=1,1.2,1.44", "--sweep", "spreading=0,20", "--wait"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const json sweep = json::parse(result.out);
  ASSERT_EQ(sweep["batch"]["group_count"], 6);
  EXPECT_EQ(sweep["batch"]["state"], "succeeded");
  const double base_amplitude =
      cli_json({"cases", "F14"})["spec"]["wave"]["focus_amplitude"].get<double>();
  ASSERT_EQ(sweep["runs"].size(), 12u);
  for (const auto& run : sweep["runs"]) {
    EXPECT_EQ(run["state"], "succeeded") << run["case_name"];
    const json shown = cli_json({"show", std::to_string(run["id"].get<std::int64_t>())});
    const json& wave = shown["spec"]["wave"];
    const double spreading = wave["spreading_deg"].get<double>();
    EXPECT_EQ(wave["n_directions"], spreading > 0.0 ? 15 : 1) << run["case_name"];
    const double scale = wave["focus_amplitude"].get<double>() / base_amplitude;
    EXPECT_TRUE(std::abs(scale - 1.0) < 1e-12 || std::abs(scale - 1.2) < 1e-12 ||
                std::abs(scale - 1.44) < 1e-12)
        << run["case_name"] << ": " << scale;
  }
}

TEST_F(CliEndToEnd, ATpSweepGetsTheBandOfTheSweptTpAndAConflictNamesBothFields) {
  // F11 swept to Tp 1.6 s: band [0.5, 2.5] / 1.6 = [0.3125, 1.5625] Hz and
  // ceil(1.25 Hz x 120 s) + 1 = 151 components (docs/cases.md; the issue's own figures).
  const auto file = path("f11-tp.json");
  std::ofstream(file) << R"({"cases": ["F11"]})";
  const json submitted =
      cli_json({"batch", "--file", file.string(), "--sweep", "tp=1.6", "--fresh"});
  const auto batch_id = std::to_string(submitted["batch"]["id"].get<std::int64_t>());
  cancel_unless_finished({"--batch", batch_id});
  const json shown =
      cli_json({"show", std::to_string(submitted["runs"][0]["id"].get<std::int64_t>())});
  EXPECT_EQ(shown["spec"]["wave"]["tp"], 1.6);
  EXPECT_DOUBLE_EQ(shown["spec"]["wave"]["f_min_hz"].get<double>(), 0.3125);
  EXPECT_DOUBLE_EQ(shown["spec"]["wave"]["f_max_hz"].get<double>(), 1.5625);
  EXPECT_EQ(shown["spec"]["wave"]["n_frequencies"], 151);

  // A direction count the user fixed stays fixed; sweeping to long-crested then conflicts
  // with it, and the message names the fixed field and the sweep's.
  json spec = cli_json({"cases", "F14s"})["spec"];
  spec["name"] = "nine-directions";
  spec["wave"]["n_directions"] = 9;
  const auto conflict_file = path("conflict.json");
  std::ofstream(conflict_file) << json{{"cases", json::array({spec})}}.dump();
  const auto refused =
      cli({"batch", "--file", conflict_file.string(), "--sweep", "spreading=0,20"});
  EXPECT_EQ(refused.exit_code, kExitInvalidArgument) << refused.err;
  EXPECT_NE(refused.err.find("wave.n_directions = 9"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("wave.spreading_deg = 0"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("spreading_deg[0]"), std::string::npos) << refused.err;
}

TEST_F(CliEndToEnd, TheExplicitSpecOfACatalogueCaseTakesAnEditedDuration) {
  // The catalogue's own fields (`cases F14`'s explicit_spec) with the duration set to 200 s:
  // the count follows (ceil(band x 400 s) + 1), the paper's focus time of 30 s stays.
  json spec = cli_json({"cases", "F14"})["explicit_spec"];
  ASSERT_TRUE(spec.is_object());
  EXPECT_FALSE(spec["wave"].contains("n_frequencies"));
  spec["duration"] = 200;
  spec["name"] = "F14-200s";
  const auto file = path("f14-200.json");
  std::ofstream(file) << spec.dump();
  const json submitted = cli_json({"submit", "--spec", file.string(), "--fresh"});
  const auto run_id = std::to_string(submitted["runs"][0]["id"].get<std::int64_t>());
  cancel_unless_finished({run_id});
  const json wave = cli_json({"show", run_id})["spec"]["wave"];
  const double band = wave["f_max_hz"].get<double>() - wave["f_min_hz"].get<double>();
  EXPECT_EQ(wave["n_frequencies"], static_cast<int>(std::ceil(band * 400.0 - 1e-9)) + 1);
  EXPECT_EQ(wave["focus_time"], 30.0);
}

TEST_F(CliEndToEnd, FourPhaseSetsSummarizeEveryHarmonicRelativeToTheOddPeak) {
  const auto result = cli({"--output", "json", "submit", "F14", "--four-phase", "--wait"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const json set = json::parse(result.out);
  EXPECT_EQ(set["batch"]["kind"], "four_phase");
  ASSERT_EQ(set["runs"].size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(set["runs"][i]["phase_deg"], 90.0 * i);
  const auto batch_id = std::to_string(set["batch"]["id"].get<std::int64_t>());
  const json summary = cli_json({"decomposition", batch_id, "--summary"});
  ASSERT_FALSE(summary["channels"].empty());
  for (const auto& row : summary["channels"]) {
    // The server stores the two-phase parts of the 0/180 twins beside h0..h3, so the
    // reference stays the odd part, as for pairs.
    EXPECT_EQ(row["reference"], "odd") << row["channel"];
    for (const char* part : {"h0", "h1", "h2", "h3"}) {
      EXPECT_TRUE(row["peaks"].contains(part)) << row["channel"] << " " << part;
    }
  }
}

TEST_F(CliEndToEnd, ResultsOfAnUnfinishedPairAreNotReady) {
  const auto spec_file = path("unfinished.json");
  std::ofstream(spec_file) << long_f14s_spec("F14s-unfinished").dump();
  const json submitted = cli_json({"submit", "--spec", spec_file.string(), "--paired", "--fresh"});
  const auto batch_id = std::to_string(submitted["batch"]["id"].get<std::int64_t>());
  const auto run_id = std::to_string(submitted["runs"][0]["id"].get<std::int64_t>());
  const auto decomposition = cli({"decomposition", batch_id, "--summary"});
  EXPECT_EQ(decomposition.exit_code, kExitNotReady) << decomposition.err;
  const auto series = cli({"series", run_id});
  EXPECT_EQ(series.exit_code, kExitNotReady) << series.err;
  EXPECT_TRUE(series.out.empty());
  EXPECT_EQ(cli({"cancel", "--batch", batch_id}).exit_code, 0);
}

TEST_F(CliEndToEnd, CancelStopsALongRunAndWatchReportsIt) {
  // A long F14s (long_f14s_spec; --fresh so that no stored result answers it) is still
  // queued or running when the cancel arrives a few milliseconds after the submission.
  const auto spec_file = path("long.json");
  std::ofstream(spec_file) << long_f14s_spec("F14s-cancel").dump();
  const json submitted = cli_json({"submit", "--spec", spec_file.string(), "--fresh"});
  const auto run_id = std::to_string(submitted["runs"][0]["id"].get<std::int64_t>());
  const auto cancelled = cli({"--output", "json", "cancel", run_id});
  ASSERT_EQ(cancelled.exit_code, 0) << cancelled.err;
  EXPECT_EQ(json::parse(cancelled.out)["state"], "cancelled");
  const auto watched = cli({"watch", run_id});
  EXPECT_EQ(watched.exit_code, kExitCancelled) << watched.err;
  // Cancelling again: the run already ended.
  const auto again = cli({"cancel", run_id});
  EXPECT_EQ(again.exit_code, kExitNotReady) << again.err;
  EXPECT_NE(again.err.find("cancelled"), std::string::npos);
  // A cancelled run has no series.
  EXPECT_EQ(cli({"series", run_id, "--out", path("none.csv").string()}).exit_code, kExitNotReady);
}

TEST_F(CliEndToEnd, AnInvalidSpecNamesTheField) {
  const auto spec_file = path("bad.json");
  std::ofstream(spec_file) << R"({"name": "bad", "wave": {"type": "focused", "hs": 0.1,
                                  "tp": -1, "focus_amplitude": 0.05}})";
  const auto result = cli({"submit", "--spec", spec_file.string()});
  EXPECT_EQ(result.exit_code, kExitInvalidArgument) << result.err;
  EXPECT_NE(result.err.find("tp"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("-1"), std::string::npos) << result.err;
  EXPECT_TRUE(result.out.empty());
  // Not JSON at all is caught before it is sent, naming the file.
  const auto garbage = path("garbage.json");
  std::ofstream(garbage) << "{ not json";
  const auto local = cli({"submit", "--spec", garbage.string()});
  EXPECT_EQ(local.exit_code, kExitInvalidArgument);
  EXPECT_NE(local.err.find(garbage.string()), std::string::npos);
}

TEST_F(CliEndToEnd, UnknownIdsAndCasesAreNotFound) {
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"show", "987654"},
        {"watch", "987654"},
        {"cancel", "987654"},
        {"series", "987654", "--out", path("x.csv").string()},
        {"show", "--batch", "987654"},
        {"decomposition", "987654"},
        {"runs", "--batch", "987654"},
        {"submit", "F99"}}) {
    const auto result = cli(args);
    EXPECT_EQ(result.exit_code, kExitNotFound) << args[0] << ": " << result.err;
    EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
  }
}

TEST_F(CliEndToEnd, TlsAgainstAPlaintextServerIsOneSentence) {
  // The test server speaks plaintext gRPC; any CA bundle makes the CLI try TLS. The
  // message is the CLI's one sentence, with none of gRPC's own log lines.
  const std::filesystem::path bundle = "/etc/ssl/certs/ca-certificates.crt";
  if (!std::filesystem::exists(bundle)) GTEST_SKIP() << "no CA bundle at " << bundle;
  const auto result = cli({"--tls-ca", bundle.string(), "runs"});
  EXPECT_EQ(result.exit_code, kExitUnavailable);
  EXPECT_EQ(result.err, "basintwin: error: the TLS handshake with " + server_->address() +
                            " failed (check --tls-ca and that the server speaks TLS).\n");
}

TEST(CliWithToken, ATokenServerRefusesCallsWithoutTheToken) {
  bt::TempDir dir("basintwin-cli-token");
  const std::string token = "0123456789abcdef-cli-e2e";
  std::ofstream(dir / "token") << token << "\n";
  bt::ServerProcess server(bt::project_binary("basintwin-server"),
                           {"serve", "--data-dir", (dir / "data").string(), "--grpc-listen",
                            "127.0.0.1:{port}", "--auth-token-file", (dir / "token").string()},
                           dir / "server.log");
  const auto cli = bt::project_binary("basintwin");
  const auto refused = bt::run_process(cli, {"--server", server.address(), "runs"});
  EXPECT_EQ(refused.exit_code, kExitUnauthenticated) << refused.err;
  EXPECT_NE(refused.err.find("needs a valid token"), std::string::npos) << refused.err;
  const auto accepted = bt::run_process(
      cli, {"--server", server.address(), "--token-file", (dir / "token").string(), "runs"});
  EXPECT_EQ(accepted.exit_code, 0) << accepted.err << server.log();
}

TEST(CliReconnect, WaitFollowsARunAcrossAServerKillAndRestart) {
  // The testbed server (the real serve code over the sine test engine) runs a 2 s spec at
  // 25 ms of wall time per step: about 5 s, long enough to kill -9 the server in the middle.
  // The restarted server (same data dir, same port) queues the interrupted run again and
  // finishes it; the watching CLI reconnects and exits with the run's outcome.
  bt::TempDir dir("basintwin-cli-reconnect");
  const std::vector<std::string> serve{
      "serve",   "--data-dir", (dir / "data").string(), "--grpc-listen", "127.0.0.1:{port}",
      "--grace", "0.5"};
  const auto testbed = bt::project_binary("basintwin-server-testbed");
  auto server = std::make_unique<bt::ServerProcess>(testbed, serve, dir / "first.log");
  const int port = server->port();
  const std::string address = server->address();
  std::ofstream(dir / "slow.json")
      << R"({"name":"F11","wave":{"type":"focused","focus_amplitude":0.01,"tp":1.0},)"
         R"("duration":2.0,"dt":0.01,"step_sleep_us":25000})";
  auto waiting = std::async(std::launch::async, [&] {
    return bt::run_process(bt::project_binary("basintwin"),
                           {"--server", address, "--output", "json", "submit", "--spec",
                            (dir / "slow.json").string(), "--wait"});
  });
  ASSERT_TRUE(server->wait_for_log(") RUNNING", std::chrono::seconds(60))) << server->log();
  server->kill_now();
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  server = std::make_unique<bt::ServerProcess>(testbed, serve, dir / "second.log",
                                               std::chrono::seconds(60), port);
  const auto result = waiting.get();
  EXPECT_EQ(result.exit_code, 0) << result.err << "\n--- second server ---\n" << server->log();
  EXPECT_NE(result.err.find("went away while watching batch 1; reconnecting for up to 120 s"),
            std::string::npos)
      << result.err;
  EXPECT_NE(result.err.find("reconnected to " + address), std::string::npos) << result.err;
  EXPECT_EQ(json::parse(result.out)["runs"][0]["state"], "succeeded") << result.out;

  // With --reconnect 0 the watch fails at once when the server goes away (exit 5).
  std::ofstream(dir / "slower.json")
      << R"({"name":"F11","wave":{"type":"focused","focus_amplitude":0.02,"tp":1.0},)"
         R"("duration":2.0,"dt":0.01,"step_sleep_us":25000})";
  auto impatient = std::async(std::launch::async, [&] {
    return bt::run_process(bt::project_binary("basintwin"),
                           {"--server", address, "--reconnect", "0", "submit", "--spec",
                            (dir / "slower.json").string(), "--wait"});
  });
  ASSERT_TRUE(
      server->wait_for_log("run 2 (F11, phase 0, batch 2) RUNNING", std::chrono::seconds(60)))
      << server->log();
  server->kill_now();
  const auto gave_up = impatient.get();
  EXPECT_EQ(gave_up.exit_code, kExitUnavailable) << gave_up.err;
  EXPECT_EQ(gave_up.err.find("reconnecting"), std::string::npos) << gave_up.err;
}

TEST(CliWithoutServer, ANotRunningServerIsOneClearSentence) {
  // A port that was free a moment ago: nothing listens there.
  const std::string address = "127.0.0.1:" + std::to_string(bt::free_loopback_port());
  for (const std::vector<std::string>& args : {std::vector<std::string>{"cases"},
                                               {"runs"},
                                               {"submit", "F11", "--paired", "--wait"},
                                               {"watch", "3"},
                                               {"series", "3"}}) {
    std::vector<std::string> full{"--server", address};
    full.insert(full.end(), args.begin(), args.end());
    const auto result = bt::run_process(bt::project_binary("basintwin"), full);
    EXPECT_EQ(result.exit_code, kExitUnavailable) << args[0] << ": " << result.err;
    EXPECT_TRUE(result.out.empty());
    EXPECT_EQ(result.err, "basintwin: error: no BasinTwin server is answering at " + address +
                              " (start one with `basintwin-server serve`, or point --server or "
                              "BASINTWIN_SERVER at a running one).\n");
  }
}

}  // namespace
