#include "client-cli/output.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <ostream>

#include "client-cli/decomposition_summary.hpp"

namespace basintwin::cli {

nlohmann::json parse_or_string(const std::string& text) {
  if (text.empty()) return nlohmann::json::object();
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {
    return text;
  }
}

nlohmann::json to_json(const v1::Run& run, bool with_spec) {
  nlohmann::json json = {{"id", run.id()},
                         {"batch_id", run.batch_id()},
                         {"group_index", run.group_index()},
                         {"case_name", run.case_name()},
                         {"phase_deg", run.phase_deg()},
                         {"source", source_name(run.source())},
                         {"state", state_name(run.state())},
                         {"progress", run.progress()},
                         {"error", run.error()},
                         {"spec_hash", run.spec_hash()},
                         {"engine_version", run.engine_version()},
                         {"created_at_unix_ms", run.created_at_unix_ms()},
                         {"started_at_unix_ms", run.started_at_unix_ms()},
                         {"finished_at_unix_ms", run.finished_at_unix_ms()},
                         {"reused_from_run_id", run.reused_from_run_id()},
                         {"attempts", run.attempts()},
                         {"worker", run.worker()},
                         {"executor_job", run.executor_job()},
                         {"version", run.version()}};
  if (with_spec) json["spec"] = parse_or_string(run.spec_json());
  return json;
}

nlohmann::json to_json(const v1::Batch& batch) {
  return {{"id", batch.id()},
          {"kind", kind_name(batch.kind())},
          {"label", batch.label()},
          {"phases_deg", std::vector<double>(batch.phases_deg().begin(), batch.phases_deg().end())},
          {"group_count", batch.group_count()},
          {"state", state_name(batch.state())},
          {"progress", batch.progress()},
          {"created_at_unix_ms", batch.created_at_unix_ms()},
          {"finished_at_unix_ms", batch.finished_at_unix_ms()},
          {"run_ids", std::vector<std::int64_t>(batch.run_ids().begin(), batch.run_ids().end())}};
}

nlohmann::json to_json(const v1::CaseSummary& c) {
  return {{"name", c.name()},
          {"family", c.family()},
          {"wave_type", c.wave_type()},
          {"hs_m", c.hs_m()},
          {"eta_peak_m", c.eta_peak_m()},
          {"tp_s", c.tp_s()},
          {"phase_deg", c.phase_deg()},
          {"spreading_deg", c.spreading_deg()},
          {"kp_deep_rad_per_m", c.kp_deep_rad_per_m()},
          {"kp_finite_rad_per_m", c.kp_finite_rad_per_m()},
          {"kp_eta_peak", c.kp_eta_peak()},
          {"kp_h", c.kp_h()},
          {"steepness", c.steepness()},
          {"depth_m", c.depth_m()},
          {"focus_time_s", c.focus_time_s()}};
}

nlohmann::json to_json(const v1::ChannelInfo& channel) {
  return {{"name", channel.name()},
          {"start_time_s", channel.start_time_s()},
          {"dt_s", channel.dt_s()},
          {"sample_count", channel.sample_count()},
          {"checksum", channel.checksum()}};
}

namespace {
std::string decomposition_state_name(v1::DecompositionState state) {
  switch (state) {
    case v1::DECOMPOSITION_STATE_PENDING:
      return "pending";
    case v1::DECOMPOSITION_STATE_SUCCEEDED:
      return "succeeded";
    case v1::DECOMPOSITION_STATE_FAILED:
      return "failed";
    default:
      return "unknown";
  }
}
}  // namespace

nlohmann::json summary_of(const v1::Decomposition& d) {
  if (d.summary().channels_size() > 0) return summary_object(d.summary());
    // A server whose analyzer writes a summary of another shape (or none) has no typed one;
    // its JSON is shown as it is. summary_json is deprecated (runs.proto).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
  return parse_or_string(d.summary_json());
#pragma GCC diagnostic pop
}

nlohmann::json to_json(const v1::Decomposition& d) {
  nlohmann::json parts = nlohmann::json::array();
  for (const auto& part : d.parts()) parts.push_back(to_json(part));
  return {{"batch_id", d.batch_id()},
          {"group_index", d.group_index()},
          {"state", decomposition_state_name(d.state())},
          {"run_ids", std::vector<std::int64_t>(d.run_ids().begin(), d.run_ids().end())},
          {"phases_deg", std::vector<double>(d.phases_deg().begin(), d.phases_deg().end())},
          {"analyzer_version", d.analyzer_version()},
          {"summary", summary_of(d)},
          {"parts", parts},
          {"finished_at_unix_ms", d.finished_at_unix_ms()}};
}

void print_json(std::ostream& out, const nlohmann::json& json) { out << json.dump(2) << "\n"; }

Table::Table(std::vector<std::string> header, std::vector<bool> right_aligned)
    : header_(std::move(header)), right_(std::move(right_aligned)) {
  right_.resize(header_.size(), false);
}

void Table::add_row(std::vector<std::string> row) {
  row.resize(header_.size());
  rows_.push_back(std::move(row));
}

void Table::print(std::ostream& out) const {
  std::vector<std::size_t> width(header_.size(), 0);
  for (std::size_t c = 0; c < header_.size(); ++c) width[c] = header_[c].size();
  for (const auto& row : rows_) {
    for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  }
  auto print_row = [&](const std::vector<std::string>& row) {
    std::string line;
    for (std::size_t c = 0; c < row.size(); ++c) {
      const std::string pad(width[c] - row[c].size(), ' ');
      const bool last = c + 1 == row.size();
      if (right_[c]) {
        line += pad + row[c];
      } else {
        line += row[c] + (last ? "" : pad);
      }
      if (!last) line += "  ";
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out << line << "\n";
  };
  print_row(header_);
  for (const auto& row : rows_) print_row(row);
}

std::string fixed(double value, int decimals) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return text;
}

std::string general(double value) {
  char text[64];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

std::string utc_time(std::int64_t unix_ms) {
  if (unix_ms <= 0) return "-";
  const std::time_t seconds = static_cast<std::time_t>(unix_ms / 1000);
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%SZ", &tm);
  return text;
}

std::string percent(double fraction) {
  return std::to_string(static_cast<int>(std::floor(std::clamp(fraction, 0.0, 1.0) * 100.0))) + "%";
}

void print_runs_table(std::ostream& out, const std::vector<v1::Run>& runs) {
  Table table({"RUN", "BATCH", "GROUP", "CASE", "PHASE", "SOURCE", "STATE", "PROGRESS", "CREATED"},
              {true, true, true, false, true, false, false, true, false});
  for (const auto& run : runs) {
    table.add_row({std::to_string(run.id()), std::to_string(run.batch_id()),
                   std::to_string(run.group_index()), run.case_name(), general(run.phase_deg()),
                   source_name(run.source()), state_name(run.state()), percent(run.progress()),
                   utc_time(run.created_at_unix_ms())});
  }
  table.print(out);
}

std::string batch_line(const v1::Batch& batch) {
  std::string line = "batch " + std::to_string(batch.id()) + "  " + kind_name(batch.kind()) + "  " +
                     batch.label() + "  " + std::to_string(batch.group_count()) + " group(s)  runs";
  for (const auto id : batch.run_ids()) line += " " + std::to_string(id);
  line += "  " + state_name(batch.state()) + " " + percent(batch.progress());
  return line;
}

std::string state_word(v1::RunState state, bool color) {
  const std::string word = state_name(state);
  if (!color) return word;
  switch (state) {
    case v1::RUN_STATE_SUCCEEDED:
      return "\033[32m" + word + "\033[0m";
    case v1::RUN_STATE_FAILED:
      return "\033[31m" + word + "\033[0m";
    case v1::RUN_STATE_CANCELLED:
      return "\033[33m" + word + "\033[0m";
    default:
      return word;
  }
}

}  // namespace basintwin::cli
