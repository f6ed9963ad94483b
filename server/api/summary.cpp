#include "server/api/summary.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <limits>
#include <optional>
#include <string>

namespace basintwin::server {
namespace {

using nlohmann::json;

const json* member(const json& object, const char* key) {
  if (!object.is_object()) return nullptr;
  const auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

// A number; null (how the summary writes NaN and infinities) is NaN; missing is 0.
double number(const json& object, const char* key) {
  const json* v = member(object, key);
  if (v == nullptr) return 0.0;
  if (v->is_number()) return v->get<double>();
  return v->is_null() ? std::numeric_limits<double>::quiet_NaN() : 0.0;
}

// A number that may be absent: std::nullopt for null or missing.
std::optional<double> optional_number(const json& object, const char* key) {
  const json* v = member(object, key);
  if (v == nullptr || !v->is_number()) return std::nullopt;
  return v->get<double>();
}

std::int64_t integer(const json& object, const char* key) {
  const json* v = member(object, key);
  if (v == nullptr || !v->is_number()) return 0;
  return v->is_number_integer() ? v->get<std::int64_t>()
                                : static_cast<std::int64_t>(v->get<double>());
}

bool boolean(const json& object, const char* key, bool otherwise = false) {
  const json* v = member(object, key);
  return v != nullptr && v->is_boolean() ? v->get<bool>() : otherwise;
}

std::string text(const json& object, const char* key) {
  const json* v = member(object, key);
  return v != nullptr && v->is_string() ? v->get<std::string>() : std::string();
}

const json& array(const json& object, const char* key) {
  static const json kEmpty = json::array();
  const json* v = member(object, key);
  return v != nullptr && v->is_array() ? *v : kEmpty;
}

void part_from_json(const std::string& name, const json& p, v1::PartPeak* out) {
  out->set_part(name);
  out->set_valid(p.is_object());  // null: every sample was NaN
  if (!p.is_object()) return;
  out->set_peak(number(p, "peak"));
  out->set_reference(number(p, "reference"));
  out->set_value_at_peak(number(p, "value_at_peak"));
  out->set_time_s(number(p, "time_s"));
  if (const auto ratio = optional_number(p, "ratio_to_odd")) out->set_ratio_to_odd(*ratio);
  out->set_nan_count(integer(p, "nan_count"));
}

void channel_from_json(const json& c, v1::ChannelSummary* out) {
  out->set_channel(text(c, "channel"));
  out->set_unit(text(c, "unit"));
  out->set_complete(boolean(c, "complete", true));
  out->set_message(text(c, "message"));
  out->set_baseline(number(c, "baseline"));
  out->set_negligible(boolean(c, "negligible"));
  for (const auto& n : array(c, "nans")) {
    auto* nan = out->add_nans();
    nan->set_member(text(n, "member"));
    nan->set_count(integer(n, "count"));
    nan->set_first_index(integer(n, "first_index"));
    nan->set_first_time_s(number(n, "first_time_s"));
  }
  // The summary writes the parts as an object in the analysis's order (odd, even, even_sub,
  // even_super, h0..h3); nlohmann's object keeps its keys sorted, so the order is restored
  // here and any other key follows.
  if (const json* parts = member(c, "parts"); parts != nullptr && parts->is_object()) {
    static const char* const kOrder[] = {"odd", "even", "even_sub", "even_super",
                                         "h0",  "h1",   "h2",       "h3"};
    for (const char* name : kOrder) {
      if (const auto it = parts->find(name); it != parts->end()) {
        part_from_json(name, *it, out->add_parts());
      }
    }
    for (const auto& [name, p] : parts->items()) {
      bool known = false;
      for (const char* k : kOrder) known = known || name == k;
      if (!known) part_from_json(name, p, out->add_parts());
    }
  }
  if (const json* f = member(c, "free_superharmonic_packet"); f != nullptr && f->is_object()) {
    auto* packet = out->mutable_free_superharmonic_packet();
    packet->set_found(boolean(*f, "found"));
    if (const auto v = optional_number(*f, "arrival_time_s")) packet->set_arrival_time_s(*v);
    if (const auto v = optional_number(*f, "envelope_peak")) packet->set_envelope_peak(*v);
    if (const auto v = optional_number(*f, "delay_after_group_s")) {
      packet->set_delay_after_group_s(*v);
    }
    packet->set_group_time_s(number(*f, "group_time_s"));
  }
}

}  // namespace

void summary_from_json(const std::string& text_in, v1::DecompositionSummary* out) {
  out->Clear();
  const json j = json::parse(text_in, nullptr, false);
  if (!j.is_object() || !j.contains("channels")) return;
  out->set_four_phase(boolean(j, "four_phase"));
  out->set_dt_s(number(j, "dt_s"));
  out->set_samples(integer(j, "samples"));
  out->set_start_time_s(number(j, "start_time_s"));
  if (const json* f = member(j, "filter"); f != nullptr && f->is_object()) {
    auto* filter = out->mutable_filter();
    filter->set_cutoff_hz(number(*f, "cutoff_hz"));
    filter->set_transition_width_hz(number(*f, "transition_width_hz"));
    filter->set_peak_frequency_hz(number(*f, "peak_frequency_hz"));
    filter->set_peak_frequency_source(text(*f, "peak_frequency_source"));
    filter->set_kind(text(*f, "kind"));
  }
  for (const auto& m : array(j, "members")) {
    auto* member_out = out->add_members();
    member_out->set_name(text(m, "name"));
    member_out->set_start_time_s(number(m, "start_time_s"));
    member_out->set_samples(integer(m, "samples"));
    member_out->set_trimmed_start(integer(m, "trimmed_start"));
    member_out->set_trimmed_end(integer(m, "trimmed_end"));
  }
  for (const auto& c : array(j, "channels")) channel_from_json(c, out->add_channels());
  for (const auto& s : array(j, "skipped_channels")) {
    if (s.is_string()) out->add_skipped_channels(s.get<std::string>());
  }
}

}  // namespace basintwin::server
