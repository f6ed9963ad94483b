#include "server/core/results.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "server/core/errors.hpp"
#include "server/core/listing.hpp"

namespace basintwin::server {

SampleSpan samples_within(double start, double dt, std::int64_t count,
                          const std::optional<double>& from, const std::optional<double>& to) {
  SampleSpan span{0, count - 1};
  if (from) {
    span.first = std::max<std::int64_t>(
        0, static_cast<std::int64_t>(std::ceil((*from - start) / dt - 1e-9)));
  }
  if (to) {
    span.last = std::min<std::int64_t>(
        span.last, static_cast<std::int64_t>(std::floor((*to - start) / dt + 1e-9)));
  }
  return span;
}

std::string names_or_none(const std::vector<ChannelInfo>& channels) {
  std::string names;
  for (const auto& info : channels) names += (names.empty() ? "" : ", ") + info.name;
  return names.empty() ? "none" : names;
}

ChannelOwner Results::run_owner(std::int64_t run_id) {
  const RunRecord run = existing_run(store_, run_id);
  if (run.state != RunState::kSucceeded) {
    throw failed_precondition("run " + std::to_string(run_id) + " is " +
                              std::string(to_string(run.state)) +
                              "; its channels exist once it has SUCCEEDED");
  }
  return {ChannelOwnerKind::kRun, run.reused_from.value_or(run.id)};
}

std::vector<ChannelInfo> Results::run_channels(std::int64_t run_id) {
  return store_.list_channels(run_owner(run_id));
}

Channel Results::read_run_channel(std::int64_t run_id, const std::string& name,
                                  const ChannelWindow& window) {
  return read_window(run_owner(run_id), name, window, "run " + std::to_string(run_id));
}

std::vector<ChannelInfo> Results::read_whole_run_channels(std::int64_t run_id,
                                                          const std::vector<std::string>& names,
                                                          const Store::ChannelBytesSink& sink) {
  return read_whole(run_owner(run_id), names, sink, "run " + std::to_string(run_id));
}

std::vector<ChannelInfo> Results::read_whole_decomposition_parts(
    std::int64_t batch_id, int group_index, const std::vector<std::string>& names,
    const Store::ChannelBytesSink& sink) {
  const auto record = get_decomposition(batch_id, group_index);
  return read_whole({ChannelOwnerKind::kDecomposition, record.id}, names, sink,
                    "the decomposition of batch " + std::to_string(batch_id) + " group " +
                        std::to_string(group_index));
}

std::vector<ChannelInfo> Results::read_whole(ChannelOwner owner,
                                             const std::vector<std::string>& names,
                                             const Store::ChannelBytesSink& sink,
                                             const std::string& what) {
  Store::ChannelBytesRead read = store_.read_channels_bytes(owner, names, sink);
  if (read.missing) {
    throw ServiceError(ErrorCode::kNotFound, "channel = '" + *read.missing + "': " + what +
                                                 " has no such channel; it has " +
                                                 names_or_none(read.channels));
  }
  return std::move(read.channels);
}

Channel Results::read_window(ChannelOwner owner, const std::string& name,
                             const ChannelWindow& window, const std::string& what) {
  if (window.decimation < 1 || window.decimation > kMaxDecimation) {
    throw invalid_argument("decimation", std::to_string(window.decimation),
                           "must be in [1, " + std::to_string(kMaxDecimation) + "]");
  }
  for (const auto& [field, value] :
       {std::pair{"start_time", window.start_time}, std::pair{"end_time", window.end_time}}) {
    if (value && !std::isfinite(*value)) {
      throw invalid_argument(field, format_number(*value), "must be a finite time [s]");
    }
  }
  if (window.start_time && window.end_time && *window.end_time < *window.start_time) {
    throw invalid_argument("end_time", format_number(*window.end_time),
                           "must be >= start_time = " + format_number(*window.start_time));
  }
  const auto missing = [&] {
    return ServiceError(ErrorCode::kNotFound, "channel = '" + name + "': " + what +
                                                  " has no such channel; it has " +
                                                  names_or_none(store_.list_channels(owner)));
  };
  if (window.decimation == 1 && !window.start_time && !window.end_time) {
    // The whole channel: one read (checksum verified), no separate lookup first.
    if (auto whole = store_.read_channel(owner, name)) return std::move(*whole);
    throw missing();
  }
  const auto info = store_.find_channel(owner, name);
  if (!info) throw missing();
  const auto [first, last] = samples_within(info->start_time, info->dt, info->sample_count,
                                            window.start_time, window.end_time);
  Channel channel{info->name,
                  info->start_time + static_cast<double>(first) * info->dt,
                  info->dt * window.decimation,
                  {}};
  if (last < first && info->sample_count > 0) {
    // A window that holds no sample is a request error, not an empty answer: a script
    // would otherwise write a header-only CSV and carry on.
    const double record_end =
        info->start_time + static_cast<double>(info->sample_count - 1) * info->dt;
    const bool starts_after_end = window.start_time && *window.start_time > record_end;
    throw invalid_argument(
        starts_after_end ? "start_time" : "end_time",
        format_number(starts_after_end ? *window.start_time : window.end_time.value_or(0.0)),
        "the window [" + (window.start_time ? format_number(*window.start_time) : "start") + ", " +
            (window.end_time ? format_number(*window.end_time) : "end") +
            "] s holds no sample of " + what + "'s " + name + ", which has samples from " +
            format_number(info->start_time) + " to " + format_number(record_end) + " s every " +
            format_number(info->dt) + " s");
  }
  if (last < first) return channel;
  const auto samples = store_.read_samples(info->id, first, last - first + 1);
  for (std::size_t i = 0; i < samples.size(); i += static_cast<std::size_t>(window.decimation)) {
    channel.values.push_back(samples[i]);
  }
  return channel;
}

DecompositionRecord Results::get_decomposition(std::int64_t batch_id, int group_index) {
  const DecompositionRecord record = decomposition_record(batch_id, group_index);
  if (record.state == DecompositionState::kFailed) {
    throw failed_precondition("the decomposition of batch " + std::to_string(batch_id) + " group " +
                              std::to_string(group_index) + " failed: " + record.error);
  }
  return record;
}

DecompositionRecord Results::decomposition_record(std::int64_t batch_id, int group_index) {
  const BatchRecord batch = existing_batch(store_, batch_id);
  if (batch.kind == BatchKind::kSingle) {
    throw failed_precondition("batch " + std::to_string(batch_id) +
                              " is a single run; only pair, four_phase and sweep batches have "
                              "decompositions");
  }
  if (group_index < 0 || group_index >= batch.group_count) {
    throw invalid_argument("group_index", std::to_string(group_index),
                           "batch " + std::to_string(batch_id) + " has groups 0 to " +
                               std::to_string(batch.group_count - 1));
  }
  const auto record = store_.get_decomposition(batch_id, group_index);
  if (record && (record->state == DecompositionState::kSucceeded ||
                 record->state == DecompositionState::kFailed)) {
    return *record;
  }
  std::string members;
  const auto runs = store_.group_runs(batch_id, group_index);
  for (const auto& run : runs) {
    members += (members.empty() ? "" : ", ") + std::string("run ") + std::to_string(run.id) +
               " (phase " + format_number(run.phase_deg) + ") is " +
               std::string(to_string(run.state));
  }
  if (runs.size() < batch.phases_deg.size()) {
    members += (members.empty() ? "" : ", ") +
               std::to_string(batch.phases_deg.size() - runs.size()) +
               " member(s) not uploaded yet";
  }
  throw failed_precondition("batch " + std::to_string(batch_id) + " group " +
                            std::to_string(group_index) + " is incomplete: " + members +
                            (record ? "; the decomposition is being computed" : ""));
}

std::vector<ChannelInfo> Results::decomposition_parts(std::int64_t batch_id, int group_index) {
  const auto record = get_decomposition(batch_id, group_index);
  return store_.list_channels({ChannelOwnerKind::kDecomposition, record.id});
}

Channel Results::read_decomposition_part(std::int64_t batch_id, int group_index,
                                         const std::string& name, const ChannelWindow& window) {
  const auto record = get_decomposition(batch_id, group_index);
  return read_window({ChannelOwnerKind::kDecomposition, record.id}, name, window,
                     "the decomposition of batch " + std::to_string(batch_id) + " group " +
                         std::to_string(group_index));
}

std::vector<SpectrumOutput> Results::spectra(const SpectraRequest& request) {
  if ((request.run_id > 0) == (request.batch_id > 0)) {
    throw invalid_argument("run_id, batch_id",
                           std::to_string(request.run_id) + ", " + std::to_string(request.batch_id),
                           "give exactly one: run_id for a run's channels, batch_id (with "
                           "group_index) for a decomposition's parts");
  }
  if (request.run_id < 0 || request.batch_id < 0) {
    throw invalid_argument(request.run_id < 0 ? "run_id" : "batch_id",
                           std::to_string(std::min(request.run_id, request.batch_id)),
                           "ids are > 0");
  }
  if (!(request.max_frequency_hz >= 0.0) || !std::isfinite(request.max_frequency_hz)) {
    throw invalid_argument("max_frequency_hz", format_number(request.max_frequency_hz),
                           "must be a finite frequency >= 0 Hz (0: up to Nyquist)");
  }
  // The owner of the channels and what to call it in messages; the checks of the record
  // (SUCCEEDED run, complete group) come from the same calls as series reads.
  ChannelOwner owner;
  std::string what;
  if (request.run_id > 0) {
    owner = run_owner(request.run_id);
    what = "run " + std::to_string(request.run_id);
  } else {
    const DecompositionRecord record = get_decomposition(request.batch_id, request.group_index);
    owner = {ChannelOwnerKind::kDecomposition, record.id};
    what = "the decomposition of batch " + std::to_string(request.batch_id) + " group " +
           std::to_string(request.group_index);
  }
  const std::vector<ChannelInfo> stored = store_.list_channels(owner);
  std::vector<ChannelInfo> selected;
  if (request.channels.empty()) {
    selected = stored;
  } else {
    for (const auto& name : request.channels) {
      const auto it = std::find_if(stored.begin(), stored.end(),
                                   [&](const ChannelInfo& info) { return info.name == name; });
      if (it == stored.end()) {
        throw ServiceError(ErrorCode::kNotFound,
                           "channel = '" + name + "': " + what + " has no such channel; it has " +
                               names_or_none(stored),
                           "channels");
      }
      selected.push_back(*it);
    }
  }
  if (series_ == nullptr) throw internal_error("this server has no series analyzer");
  // Bins per channel before reading anything: k = 0 .. floor(fmax / df), capped by Nyquist.
  std::int64_t total_bins = 0;
  double tightest_fmax = std::numeric_limits<double>::infinity();
  for (const auto& info : selected) {
    const std::int64_t n = series_->spectrum_samples(info.sample_count);
    const std::int64_t nyquist_bins = n / 2 + 1;
    const double df = 1.0 / (static_cast<double>(n) * info.dt);
    std::int64_t bins = nyquist_bins;
    if (request.max_frequency_hz > 0.0) {
      bins = std::min<std::int64_t>(
          nyquist_bins,
          static_cast<std::int64_t>(std::floor(request.max_frequency_hz / df + 1e-9)) + 1);
    }
    if (bins > kMaxSpectrumBins) {
      tightest_fmax = std::min(tightest_fmax, static_cast<double>(kMaxSpectrumBins - 1) * df);
      throw invalid_argument(
          "max_frequency_hz", format_number(request.max_frequency_hz),
          "channel " + info.name + " of " + what + " would have " + std::to_string(bins) +
              " bins (df = " + format_number(df) + " Hz); at most " +
              std::to_string(kMaxSpectrumBins) +
              " per spectrum: ask for max_frequency_hz <= " + format_number(tightest_fmax));
    }
    total_bins += bins;
  }
  if (total_bins > kMaxSpectraBins) {
    throw invalid_argument("channels", std::to_string(selected.size()) + " channels",
                           "their spectra would have " + std::to_string(total_bins) +
                               " bins; at most " + std::to_string(kMaxSpectraBins) +
                               " per request: name fewer channels or lower max_frequency_hz");
  }
  std::vector<SpectrumOutput> out;
  for (const auto& info : selected) {
    const auto channel = store_.read_channel(owner, info.name);  // checksum verified
    if (!channel) throw internal_error("channel " + info.name + " of " + what + " vanished");
    try {
      out.push_back(series_->spectrum(*channel, request.max_frequency_hz));
    } catch (const std::invalid_argument& e) {
      throw failed_precondition("the spectrum of channel " + info.name + " of " + what +
                                " cannot be computed: " + e.what());
    }
  }
  return out;
}

}  // namespace basintwin::server
