// What the CLI prints on stdout: the stable JSON form of the API's messages (docs/cli.md,
// "JSON output") and aligned plain-text tables.
//
// JSON: the proto field names, int64 ids as JSON numbers (not the strings of the proto3
// JSON mapping), enums as lowercase words ("succeeded", "pair", "measured"), spec_json parsed
// and the decomposition summary as objects ("spec", "summary"). New fields may be added; existing
// ones keep their name, type and meaning.
#pragma once

#include <nlohmann/json.hpp>

#include <iosfwd>
#include <string>
#include <vector>

#include "basintwin/v1/catalog.pb.h"
#include "basintwin/v1/runs.pb.h"
#include "client-cli/options.hpp"

namespace basintwin::cli {

nlohmann::json to_json(const v1::Run& run, bool with_spec = false);
nlohmann::json to_json(const v1::Batch& batch);
nlohmann::json to_json(const v1::CaseSummary& summary);
nlohmann::json to_json(const v1::ChannelInfo& channel);
nlohmann::json to_json(const v1::Decomposition& decomposition);
// The decomposition's summary as a JSON object: the typed summary in the stored summary's
// shape (decomposition_summary.hpp), or, from a server without one, its summary_json parsed.
nlohmann::json summary_of(const v1::Decomposition& decomposition);

// Parses JSON text from the server; text that is not JSON stays a string.
nlohmann::json parse_or_string(const std::string& text);

// Writes json indented by two spaces and a newline.
void print_json(std::ostream& out, const nlohmann::json& json);

// A plain-text table: columns padded to their widest cell, two spaces apart; numeric
// columns right-aligned.
class Table {
 public:
  explicit Table(std::vector<std::string> header, std::vector<bool> right_aligned = {});
  void add_row(std::vector<std::string> row);
  void print(std::ostream& out) const;
  std::size_t rows() const { return rows_.size(); }

 private:
  std::vector<std::string> header_;
  std::vector<bool> right_;
  std::vector<std::vector<std::string>> rows_;
};

// printf-style "%.Nf" and "%g" helpers for table cells.
std::string fixed(double value, int decimals);
std::string general(double value);
// Unix ms -> "2026-12-13 08:26:15Z" (UTC); "-" for 0.
std::string utc_time(std::int64_t unix_ms);
// 0.456 -> "46%".
std::string percent(double fraction);

// The runs table of `runs`, `submit` and `show`.
void print_runs_table(std::ostream& out, const std::vector<v1::Run>& runs);
// One line about a batch: "batch 3  pair  F11  1 group(s)  runs 5 6  running 40%".
std::string batch_line(const v1::Batch& batch);

// A state word, coloured when colour is on (green succeeded, red failed, yellow cancelled).
std::string state_word(v1::RunState state, bool color);

}  // namespace basintwin::cli
