#include "server/bridge/summary_json.hpp"

#include <cmath>
#include <string>

#include "engine/io/channels.hpp"

namespace basintwin::server {
namespace {

// JSON number, or null for NaN/Inf (JSON has no NaN).
nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

}  // namespace

nlohmann::json summary_json(const analysis::Decomposition& d,
                            const std::vector<analysis::ChannelSummary>& summaries) {
  nlohmann::json j;
  j["four_phase"] = d.four_phase;
  j["dt_s"] = d.dt;
  j["samples"] = d.time.size();
  j["start_time_s"] = d.time.empty() ? 0.0 : d.time.front();
  j["filter"] = {{"cutoff_hz", d.filter.cutoff_hz},
                 {"transition_width_hz", d.filter.transition_width_hz},
                 {"peak_frequency_hz", d.peak_frequency_hz},
                 {"peak_frequency_source", d.peak_frequency_source},
                 {"kind", "zero-phase spectral low-pass, raised-cosine transition"}};
  nlohmann::json members = nlohmann::json::array();
  for (const auto& m : d.members) {
    members.push_back({{"name", m.name},
                       {"start_time_s", m.start_time},
                       {"samples", m.samples},
                       {"trimmed_start", m.trimmed_start},
                       {"trimmed_end", m.trimmed_end}});
  }
  j["members"] = members;
  nlohmann::json channels = nlohmann::json::array();
  for (std::size_t c = 0; c < summaries.size(); ++c) {
    const auto& s = summaries[c];
    nlohmann::json ch;
    ch["channel"] = s.channel;
    ch["complete"] = s.complete;
    ch["baseline"] = number(s.baseline);
    ch["negligible"] = s.negligible;
    ch["unit"] = std::string(io::channel_unit(s.channel));  // "" for a name of no known unit
    if (!s.complete) ch["message"] = s.message;
    nlohmann::json nans = nlohmann::json::array();
    for (const auto& r : d.channels[c].nans) {
      nans.push_back({{"member", r.member},
                      {"count", r.count},
                      {"first_index", r.first_index},
                      {"first_time_s", r.first_time}});
    }
    ch["nans"] = nans;
    nlohmann::json parts;
    for (const auto& p : s.parts) {
      if (!p.peak.valid) {
        parts[p.part] = nullptr;
        continue;
      }
      parts[p.part] = {{"peak", number(p.peak.peak)},
                       {"reference", number(p.peak.reference)},
                       {"value_at_peak", number(p.peak.value)},
                       {"time_s", number(p.peak.time)},
                       {"ratio_to_odd", number(p.peak.ratio_to_odd)},
                       {"nan_count", p.peak.nan_count}};
    }
    ch["parts"] = parts;
    const auto& f = s.free_packet;
    ch["free_superharmonic_packet"] = {
        {"found", f.found},
        {"arrival_time_s", f.found ? number(f.arrival_time) : nlohmann::json()},
        {"envelope_peak", f.found ? number(f.envelope_peak) : nlohmann::json()},
        {"group_time_s", number(f.group_time)},
        {"delay_after_group_s",
         f.found ? number(f.arrival_time - f.group_time) : nlohmann::json()}};
    channels.push_back(ch);
  }
  j["channels"] = channels;
  return j;
}

}  // namespace basintwin::server
