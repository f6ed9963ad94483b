// Results: the stored channels of SUCCEEDED runs, the decompositions of complete groups and
// their parts, windowed and decimated reads, and amplitude spectra of whole channels. Every
// read names what is missing (the run's state, the group's members, the channels there are).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "server/core/interfaces.hpp"
#include "server/storage/store.hpp"

namespace basintwin::server {

// A time window [s] and a decimation factor for reading a channel.
struct ChannelWindow {
  std::optional<double> start_time = {};
  std::optional<double> end_time = {};
  // Keep every n-th sample, n in [1, 1000000].
  int decimation = 1;
};
inline constexpr int kMaxDecimation = 1000000;

// Amplitude spectra of channels of a run (run_id > 0) or of the parts of a decomposed group
// (batch_id > 0, group_index); exactly one of the two ids.
struct SpectraRequest {
  std::int64_t batch_id = 0;
  int group_index = 0;
  std::int64_t run_id = 0;
  // Empty: every channel (or part).
  std::vector<std::string> channels = {};
  // Highest frequency returned [Hz], >= 0; 0: up to Nyquist.
  double max_frequency_hz = 0.0;
};

// Response size limits of spectra(): bins per spectrum and over all spectra of a request.
inline constexpr std::int64_t kMaxSpectrumBins = 32768;
inline constexpr std::int64_t kMaxSpectraBins = 262144;

// The samples of a uniform record (start [s], dt [s], count samples) whose times lie in
// [from, to] (an unset end: the record's), to 1e-9 of a step: indices first .. last
// inclusive, last < first when none.
struct SampleSpan {
  std::int64_t first = 0;
  std::int64_t last = -1;
};
SampleSpan samples_within(double start, double dt, std::int64_t count,
                          const std::optional<double>& from, const std::optional<double>& to);

// "eta.WG1, surge" (the names, comma separated), or "none".
std::string names_or_none(const std::vector<ChannelInfo>& channels);

class Results {
 public:
  Results(Store& store, const SeriesAnalyzer* series) : store_(store), series_(series) {}

  // The stored channels of a SUCCEEDED run (FAILED_PRECONDITION otherwise).
  std::vector<ChannelInfo> run_channels(std::int64_t run_id);
  // One channel of a SUCCEEDED run, windowed and decimated.
  Channel read_run_channel(std::int64_t run_id, const std::string& name,
                           const ChannelWindow& window = {});

  // The decomposition of group group_index of a pair, four-phase or sweep batch.
  // FAILED_PRECONDITION while a member is unfinished or failed, or when the analysis failed.
  DecompositionRecord get_decomposition(std::int64_t batch_id, int group_index);
  // The same, but a FAILED decomposition is returned (state kFailed, its error) rather than
  // thrown; FAILED_PRECONDITION only while the group is incomplete or being computed.
  DecompositionRecord decomposition_record(std::int64_t batch_id, int group_index);
  std::vector<ChannelInfo> decomposition_parts(std::int64_t batch_id, int group_index);
  Channel read_decomposition_part(std::int64_t batch_id, int group_index, const std::string& name,
                                  const ChannelWindow& window = {});

  // Whole channels as their stored bytes, for a stream that sends them as they are (the
  // fetch path): the channels `names` (every channel when empty) of a SUCCEEDED run, or the
  // parts of a decomposed group, read in one store snapshot, each one's little-endian
  // float64 bytes copied once to where sink.place() says (Store::ChannelBytesSink),
  // verified by hash, and handed to sink.verified one by one. The same checks and errors as
  // read_run_channel / read_decomposition_part (NOT_FOUND naming the first missing name and listing
  // the channels there are).
  std::vector<ChannelInfo> read_whole_run_channels(std::int64_t run_id,
                                                   const std::vector<std::string>& names,
                                                   const Store::ChannelBytesSink& sink);
  std::vector<ChannelInfo> read_whole_decomposition_parts(std::int64_t batch_id, int group_index,
                                                          const std::vector<std::string>& names,
                                                          const Store::ChannelBytesSink& sink);

  // Amplitude spectra (SeriesAnalyzer) of whole stored channels, in request order. At most
  // kMaxSpectrumBins bins per spectrum and kMaxSpectraBins in all (INVALID_ARGUMENT naming
  // max_frequency_hz or channels, with what would fit).
  std::vector<SpectrumOutput> spectra(const SpectraRequest& request);

 private:
  // The owner of a SUCCEEDED run's channels (the run it reuses, if any).
  ChannelOwner run_owner(std::int64_t run_id);
  std::vector<ChannelInfo> read_whole(ChannelOwner owner, const std::vector<std::string>& names,
                                      const Store::ChannelBytesSink& sink, const std::string& what);
  Channel read_window(ChannelOwner owner, const std::string& name, const ChannelWindow& window,
                      const std::string& what);

  Store& store_;
  const SeriesAnalyzer* series_;
};

}  // namespace basintwin::server
