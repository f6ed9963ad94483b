#include "client-cli/summary.hpp"

#include <algorithm>
#include <cmath>

#include "client-cli/output.hpp"

namespace basintwin::cli {

const std::vector<std::string>& part_order() {
  static const std::vector<std::string> order{"odd", "even", "even_sub", "even_super",
                                              "h1",  "h0",   "h2",       "h3"};
  return order;
}

bool carries_mean(const std::string& part) {
  return part == "even" || part == "even_sub" || part == "h0";
}

namespace {

// The server's summary of the channel (summary_json.channels[]), or null.
const nlohmann::json* server_channel(const nlohmann::json& server_summary,
                                     const std::string& channel) {
  if (!server_summary.is_object() || !server_summary.contains("channels")) return nullptr;
  const auto& channels = server_summary.at("channels");
  if (!channels.is_array()) return nullptr;
  for (const auto& c : channels) {
    if (c.is_object() && c.value("channel", std::string()) == channel) return &c;
  }
  return nullptr;
}

double server_baseline(const nlohmann::json* c) {
  return c != nullptr && c->contains("baseline") && c->at("baseline").is_number()
             ? c->at("baseline").get<double>()
             : 0.0;
}

// False when the server says the channel's ratios mean nothing: the channel is round-off
// beside the others of its unit ("negligible"), or its odd part is (a null ratio_to_odd of
// an odd part that has a peak).
bool server_ratios_meaningful(const nlohmann::json* c) {
  if (c == nullptr) return true;
  if (c->value("negligible", false)) return false;
  if (!c->contains("parts") || !c->at("parts").is_object()) return true;
  const auto& parts = c->at("parts");
  if (!parts.contains("odd") || !parts.at("odd").is_object()) return true;
  const auto& odd = parts.at("odd");
  return !(odd.contains("peak") && odd.at("peak").is_number() && odd.contains("ratio_to_odd") &&
           odd.at("ratio_to_odd").is_null());
}

}  // namespace

std::vector<ChannelSummary> summarize_parts(const std::vector<Series>& parts,
                                            const nlohmann::json& server_summary) {
  std::vector<ChannelSummary> summary;
  for (const Series& series : parts) {
    const auto dot = series.name.rfind('.');
    if (dot == std::string::npos) continue;
    const std::string part = series.name.substr(dot + 1);
    const auto& order = part_order();
    if (std::find(order.begin(), order.end(), part) == order.end()) continue;
    const std::string channel = series.name.substr(0, dot);
    auto it = std::find_if(summary.begin(), summary.end(),
                           [&](const ChannelSummary& s) { return s.channel == channel; });
    if (it == summary.end()) {
      const nlohmann::json* on_server = server_channel(server_summary, channel);
      summary.push_back(ChannelSummary{channel, "",
                                       on_server != nullptr ? on_server->value("unit", std::string())
                                                            : std::string(),
                                       server_baseline(on_server),
                                       on_server != nullptr && on_server->value("negligible", false),
                                       !server_ratios_meaningful(on_server), {}, {}});
      it = summary.end() - 1;
    }
    const double from = carries_mean(part) ? it->baseline : 0.0;
    double peak = 0.0;
    for (const double v : series.values) peak = std::max(peak, std::abs(v - from));
    it->peaks[part] = peak;
  }
  for (ChannelSummary& s : summary) {
    s.reference = s.peaks.count("odd") != 0 ? "odd" : (s.peaks.count("h1") != 0 ? "h1" : "");
    if (s.reference.empty() || s.no_ratios) continue;
    const double reference = s.peaks.at(s.reference);
    if (!(reference > 0.0)) continue;
    for (const auto& [part, peak] : s.peaks) s.relative[part] = peak / reference;
  }
  return summary;
}

nlohmann::json to_json(const std::vector<ChannelSummary>& summary) {
  nlohmann::json rows = nlohmann::json::array();
  for (const ChannelSummary& s : summary) {
    rows.push_back({{"channel", s.channel},
                    {"reference", s.reference},
                    {"unit", s.unit},
                    {"baseline", s.baseline},
                    {"negligible", s.negligible},
                    {"peaks", s.peaks},
                    {"relative", s.relative}});
  }
  return rows;
}

void print_summary_table(std::ostream& out, const std::vector<ChannelSummary>& summary) {
  // Columns: the parts present in any channel, reference first.
  std::vector<std::string> parts;
  for (const auto& part : part_order()) {
    for (const auto& s : summary) {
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
  for (const auto& s : summary) {
    // The peak with its unit: a table of m, deg, N and N m rows says which is which.
    std::vector<std::string> row{
        s.channel, s.negligible ? "round-off" : s.reference,
        s.reference.empty() ? "-"
                            : general(s.peaks.at(s.reference)) + (s.unit.empty() ? "" : " " + s.unit)};
    for (const auto& part : parts) {
      const auto it = s.relative.find(part);
      row.push_back(it == s.relative.end() ? "-" : fixed(it->second, 3));
    }
    table.add_row(row);
  }
  table.print(out);
}

}  // namespace basintwin::cli
