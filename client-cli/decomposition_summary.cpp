#include "client-cli/decomposition_summary.hpp"

#include <algorithm>
#include <cmath>

#include "client-cli/output.hpp"

namespace basintwin::cli {

const std::vector<std::string>& part_order() {
  static const std::vector<std::string> order{"odd", "even", "even_sub", "even_super",
                                              "h1",  "h0",   "h2",       "h3"};
  return order;
}

std::vector<SummaryRow> summary_rows(const v1::DecompositionSummary& summary,
                                     const std::vector<std::string>& selected) {
  std::vector<SummaryRow> rows;
  for (const auto& c : summary.channels()) {
    SummaryRow row;
    row.channel = c.channel();
    row.unit = c.unit();
    row.baseline = c.baseline();
    row.negligible = c.negligible();
    for (const auto& p : c.parts()) {
      if (p.part() == "odd") {
        row.reference = "odd";
        row.reference_peak = p.valid() ? p.peak() : 0.0;
      }
      const std::string name = c.channel() + "." + p.part();
      if (!selected.empty() && std::find(selected.begin(), selected.end(), name) == selected.end())
        continue;
      if (!p.valid()) continue;
      row.peaks[p.part()] = p.peak();
      if (p.has_ratio_to_odd() && std::isfinite(p.ratio_to_odd())) {
        row.relative[p.part()] = p.ratio_to_odd();
      }
    }
    if (!selected.empty() && row.peaks.empty()) continue;
    rows.push_back(std::move(row));
  }
  return rows;
}

nlohmann::json to_json(const std::vector<SummaryRow>& rows) {
  nlohmann::json out = nlohmann::json::array();
  for (const SummaryRow& s : rows) {
    out.push_back({{"channel", s.channel},
                   {"reference", s.reference},
                   {"unit", s.unit},
                   {"baseline", s.baseline},
                   {"negligible", s.negligible},
                   {"peaks", s.peaks},
                   {"relative", s.relative}});
  }
  return out;
}

void print_summary_table(std::ostream& out, const std::vector<SummaryRow>& rows) {
  // Columns: the parts present in any channel, reference first.
  std::vector<std::string> parts;
  for (const auto& part : part_order()) {
    for (const auto& s : rows) {
      if (s.peaks.count(part) != 0) {
        parts.push_back(part);
        break;
      }
    }
  }
  std::vector<std::string> header{"CHANNEL", "REF", "REF PEAK"};
  for (const auto& part : parts) header.push_back(part + "/ref");
  std::vector<bool> right(header.size(), true);
  right[0] = right[1] = false;
  Table table(header, right);
  for (const auto& s : rows) {
    // The peak with its unit: a table of m, deg, N and N m rows says which is which.
    std::vector<std::string> row{
        s.channel, s.negligible ? "round-off" : s.reference,
        s.reference.empty() ? "-"
                            : general(s.reference_peak) + (s.unit.empty() ? "" : " " + s.unit)};
    for (const auto& part : parts) {
      const auto it = s.relative.find(part);
      row.push_back(it == s.relative.end() ? "-" : fixed(it->second, 3));
    }
    table.add_row(row);
  }
  table.print(out);
}

namespace {

// JSON has no NaN: the stored summary writes null for it.
nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

}  // namespace

nlohmann::json summary_object(const v1::DecompositionSummary& s) {
  nlohmann::json j;
  j["four_phase"] = s.four_phase();
  j["dt_s"] = number(s.dt_s());
  j["samples"] = s.samples();
  j["start_time_s"] = number(s.start_time_s());
  const auto& f = s.filter();
  j["filter"] = {{"cutoff_hz", number(f.cutoff_hz())},
                 {"transition_width_hz", number(f.transition_width_hz())},
                 {"peak_frequency_hz", number(f.peak_frequency_hz())},
                 {"peak_frequency_source", f.peak_frequency_source()},
                 {"kind", f.kind()}};
  nlohmann::json members = nlohmann::json::array();
  for (const auto& m : s.members()) {
    members.push_back({{"name", m.name()},
                       {"start_time_s", number(m.start_time_s())},
                       {"samples", m.samples()},
                       {"trimmed_start", m.trimmed_start()},
                       {"trimmed_end", m.trimmed_end()}});
  }
  j["members"] = members;
  nlohmann::json channels = nlohmann::json::array();
  for (const auto& c : s.channels()) {
    nlohmann::json ch;
    ch["channel"] = c.channel();
    ch["complete"] = c.complete();
    ch["baseline"] = number(c.baseline());
    ch["negligible"] = c.negligible();
    ch["unit"] = c.unit();
    if (!c.complete()) ch["message"] = c.message();
    nlohmann::json nans = nlohmann::json::array();
    for (const auto& n : c.nans()) {
      nans.push_back({{"member", n.member()},
                      {"count", n.count()},
                      {"first_index", n.first_index()},
                      {"first_time_s", number(n.first_time_s())}});
    }
    ch["nans"] = nans;
    nlohmann::json parts = nlohmann::json::object();
    for (const auto& p : c.parts()) {
      if (!p.valid()) {
        parts[p.part()] = nullptr;
        continue;
      }
      parts[p.part()] = {
          {"peak", number(p.peak())},
          {"reference", number(p.reference())},
          {"value_at_peak", number(p.value_at_peak())},
          {"time_s", number(p.time_s())},
          {"ratio_to_odd", p.has_ratio_to_odd() ? number(p.ratio_to_odd()) : nlohmann::json()},
          {"nan_count", p.nan_count()}};
    }
    ch["parts"] = parts;
    const auto& packet = c.free_superharmonic_packet();
    auto optional = [](bool has, double v) { return has ? number(v) : nlohmann::json(); };
    ch["free_superharmonic_packet"] = {
        {"found", packet.found()},
        {"arrival_time_s", optional(packet.has_arrival_time_s(), packet.arrival_time_s())},
        {"envelope_peak", optional(packet.has_envelope_peak(), packet.envelope_peak())},
        {"group_time_s", number(packet.group_time_s())},
        {"delay_after_group_s",
         optional(packet.has_delay_after_group_s(), packet.delay_after_group_s())}};
    channels.push_back(ch);
  }
  j["channels"] = channels;
  j["skipped_channels"] =
      std::vector<std::string>(s.skipped_channels().begin(), s.skipped_channels().end());
  return j;
}

}  // namespace basintwin::cli
