#include "server/core/comparisons.hpp"

#include <algorithm>
#include <cmath>

#include "server/core/errors.hpp"

namespace basintwin::server {

namespace {

std::string span_text(const Channel& channel) {
  const double end =
      channel.start_time +
      static_cast<double>(channel.values.empty() ? 0 : channel.values.size() - 1) * channel.dt;
  return "[" + format_number(channel.start_time) + ", " + format_number(end) + "] s";
}

double last_time(const Channel& channel) {
  return channel.start_time + static_cast<double>(channel.values.size() - 1) * channel.dt;
}

// The span both comparisons take: optional finite times, to_s after from_s.
void check_compare_span(const std::optional<double>& from_s, const std::optional<double>& to_s) {
  for (const auto& [field, value] : {std::pair{"from_s", from_s}, std::pair{"to_s", to_s}}) {
    if (value && !std::isfinite(*value)) {
      throw invalid_argument(field, format_number(*value), "must be a finite time [s]");
    }
  }
  if (from_s && to_s && *to_s <= *from_s) {
    throw invalid_argument("to_s", format_number(*to_s),
                           "must be > from_s = " + format_number(*from_s));
  }
}

// One side of a comparison: what messages call it and the channels (or parts) it has.
struct Side {
  const std::string& name;
  const std::vector<ChannelInfo>& channels;
  bool has(const std::string& channel) const {
    return std::any_of(channels.begin(), channels.end(),
                       [&](const ChannelInfo& info) { return info.name == channel; });
  }
};

// The names compared: every requested one, which both sides must have (NOT_FOUND naming
// `field`: "channel = 'x': run 3 has no such channel; it has ..."), or, when none is
// requested, every one both have in a's order (FAILED_PRECONDITION when they share none).
// `label` is how the message names the request field, `noun` what the sides hold.
std::vector<std::string> compared_names(const Side& a, const Side& b,
                                        const std::vector<std::string>& requested,
                                        const std::string& field, const std::string& label,
                                        const std::string& noun) {
  if (requested.empty()) {
    std::vector<std::string> names;
    for (const auto& info : a.channels) {
      if (b.has(info.name)) names.push_back(info.name);
    }
    if (names.empty()) throw failed_precondition(a.name + " and " + b.name + " share no " + noun);
    return names;
  }
  for (const auto& name : requested) {
    for (const Side* side : {&a, &b}) {
      if (!side->has(name)) {
        throw ServiceError(ErrorCode::kNotFound,
                           label + " = '" + name + "': " + side->name + " has no such " + noun +
                               "; it has " + names_or_none(side->channels),
                           field);
      }
    }
  }
  return requested;
}

}  // namespace

Comparisons::ComparedSeries Comparisons::compare_channel(
    const Channel& a, const Channel& b, const std::string& name, const std::string& a_name,
    const std::string& b_name, const std::optional<double>& from_s,
    const std::optional<double>& to_s, bool keep_series) const {
  if (a.values.size() < 2 || b.values.size() < 2) {
    throw failed_precondition("channel " + name + ": " + (a.values.size() < 2 ? a_name : b_name) +
                              " has fewer than 2 samples; nothing to compare");
  }
  double from = std::max(a.start_time, b.start_time);
  double to = std::min(last_time(a), last_time(b));
  if (from_s) from = std::max(from, *from_s);
  if (to_s) to = std::min(to, *to_s);
  // a's samples in [from, to].
  const auto [first, last] =
      samples_within(a.start_time, a.dt, static_cast<std::int64_t>(a.values.size()), from, to);
  if (to < from || last - first + 1 < 2) {
    const std::string window =
        from_s || to_s
            ? " within the window [" + (from_s ? format_number(*from_s) : std::string("-inf")) +
                  ", " + (to_s ? format_number(*to_s) : std::string("inf")) + "] s"
            : "";
    throw failed_precondition("channel " + name + ": " + a_name + " spans " + span_text(a) +
                              " and " + b_name + " spans " + span_text(b) +
                              "; they share no time span (of 2 samples or more)" + window);
  }
  ComparedSeries out;
  const double start = a.start_time + static_cast<double>(first) * a.dt;
  out.reference.assign(a.values.begin() + first, a.values.begin() + last + 1);
  out.other = series_->resample(b, start, a.dt, last - first + 1);
  ChannelComparison& comparison = out.comparison;
  comparison.channel = name;
  comparison.samples = last - first + 1;
  comparison.start_time_s = start;
  comparison.end_time_s = a.start_time + static_cast<double>(last) * a.dt;
  out.dt = a.dt;
  try {
    comparison.metrics = series_->compare(out.other, out.reference, a.dt);
  } catch (const std::invalid_argument& e) {
    throw failed_precondition("channel " + name + " of " + b_name + " against " + a_name +
                              " cannot be compared: " + e.what());
  }
  comparison.unit = series_->unit(name);
  if (!keep_series) {
    out.reference = {};
    out.other = {};
  }
  return out;
}

void Comparisons::mark_negligible(const std::vector<std::string>& names,
                                  std::vector<ChannelComparison*> comparisons) const {
  std::vector<double> peaks;
  for (const auto* c : comparisons) {
    peaks.push_back(std::max(c->metrics.reference_peak, c->metrics.other_peak));
  }
  const std::vector<bool> negligible = series_->negligible(names, peaks);
  for (std::size_t i = 0; i < comparisons.size(); ++i) comparisons[i]->negligible = negligible[i];
}

std::vector<ChannelComparison> Comparisons::compare_runs(const CompareRequest& request) {
  check_compare_span(request.from_s, request.to_s);
  const std::vector<ChannelInfo> channels_a = results_.run_channels(request.run_a);
  const std::vector<ChannelInfo> channels_b = results_.run_channels(request.run_b);
  const std::string a_name = "run " + std::to_string(request.run_a);
  const std::string b_name = "run " + std::to_string(request.run_b);
  const std::vector<std::string> names =
      compared_names({a_name, channels_a}, {b_name, channels_b}, request.channels, "channels",
                     "channel", "channel");
  if (series_ == nullptr) throw internal_error("this server has no series analyzer");
  std::vector<ChannelComparison> out;
  for (const auto& name : names) {
    const Channel a = results_.read_run_channel(request.run_a, name);
    const Channel b = results_.read_run_channel(request.run_b, name);
    out.push_back(compare_channel(a, b, name, a_name, b_name, request.from_s, request.to_s, false)
                      .comparison);
  }
  std::vector<ChannelComparison*> marked;
  for (auto& c : out) marked.push_back(&c);
  mark_negligible(names, marked);
  return out;
}

std::vector<PartComparison> Comparisons::compare_decompositions(
    const DecompositionCompareRequest& request) {
  check_compare_span(request.from_s, request.to_s);
  if (request.decimation < 1 || request.decimation > kMaxDecimation) {
    throw invalid_argument("decimation", std::to_string(request.decimation),
                           "must be in [1, " + std::to_string(kMaxDecimation) + "] (0: 1)");
  }
  const std::string a_name = "the decomposition of batch " + std::to_string(request.batch_a) +
                             " group " + std::to_string(request.group_a);
  const std::string b_name = "the decomposition of batch " + std::to_string(request.batch_b) +
                             " group " + std::to_string(request.group_b);
  const std::vector<ChannelInfo> parts_a =
      results_.decomposition_parts(request.batch_a, request.group_a);
  const std::vector<ChannelInfo> parts_b =
      results_.decomposition_parts(request.batch_b, request.group_b);
  const std::vector<std::string> names =
      compared_names({a_name, parts_a}, {b_name, parts_b}, request.parts, "parts", "parts", "part");
  if (series_ == nullptr) throw internal_error("this server has no series analyzer");
  std::vector<PartComparison> out;
  std::int64_t series_samples = 0;
  for (const auto& name : names) {
    const Channel a = results_.read_decomposition_part(request.batch_a, request.group_a, name);
    const Channel b = results_.read_decomposition_part(request.batch_b, request.group_b, name);
    ComparedSeries compared = compare_channel(a, b, name, a_name, b_name, request.from_s,
                                              request.to_s, request.include_series);
    PartComparison part;
    part.part = name;
    const auto dot = name.rfind('.');
    part.channel = dot == std::string::npos ? name : name.substr(0, dot);
    part.kind = dot == std::string::npos ? "" : name.substr(dot + 1);
    part.start_time_s = compared.comparison.start_time_s;
    part.dt_s = compared.dt * request.decimation;
    if (request.include_series) {
      const auto step = static_cast<std::size_t>(request.decimation);
      for (std::size_t i = 0; i < compared.reference.size(); i += step) {
        part.a.push_back(compared.reference[i]);
        part.b.push_back(compared.other[i]);
        part.difference.push_back(compared.other[i] - compared.reference[i]);
      }
      series_samples += 3 * static_cast<std::int64_t>(part.a.size());
    }
    part.comparison = std::move(compared.comparison);
    out.push_back(std::move(part));
  }
  if (series_samples > kMaxComparisonSeriesSamples) {
    const auto fits = (series_samples * request.decimation + kMaxComparisonSeriesSamples - 1) /
                      kMaxComparisonSeriesSamples;
    throw invalid_argument("decimation", std::to_string(request.decimation),
                           "the series of " + std::to_string(names.size()) + " parts would be " +
                               std::to_string(series_samples) +
                               " samples (a, b and b - a); at "
                               "most " +
                               std::to_string(kMaxComparisonSeriesSamples) +
                               " per request: ask for decimation >= " + std::to_string(fits) +
                               ", name fewer parts, or leave out the series");
  }
  std::vector<ChannelComparison*> marked;
  for (auto& p : out) marked.push_back(&p.comparison);
  mark_negligible(names, marked);
  return out;
}

}  // namespace basintwin::server
