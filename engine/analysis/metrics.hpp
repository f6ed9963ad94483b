// The figures a researcher quotes from a decomposition (docs/analysis.md; the reference
// paper sections 5, 7-10): the peak of every part and its ratio to the odd peak, the arrival
// of the free (spurious) superharmonic packet, the collapse of a steepness series, and the
// comparison of two series (experiment against simulation).
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "engine/analysis/decomposition.hpp"

namespace basintwin::analysis {

// Largest |x - reference| of a part. NaN samples are skipped (and counted).
struct PartPeak {
  bool valid = false;         // false when every sample is NaN (or the part is empty)
  double reference = 0.0;     // the level the peak is measured from [unit of the channel]
  double peak = 0.0;          // max |x - reference| [unit of the channel]
  double value = 0.0;         // the signed sample there
  double time = 0.0;          // its time [s]
  std::size_t index = 0;      // its sample index
  std::size_t nan_count = 0;  // NaN samples skipped
  // peak / peak of the odd part [-]; NaN when the ratio means nothing: the channel is
  // negligible (ChannelSummary) or its odd part is round-off beside its other parts.
  double ratio_to_odd = 0.0;
};
PartPeak find_peak(std::span<const double> x, std::span<const double> time, double reference = 0.0);

struct FreePacketOptions {
  // The group ends where the odd envelope, after its peak, first drops below this fraction of
  // its peak [-]; the free packet is searched after that. Must be in (0, 1).
  double group_end_fraction = 0.5;
  // A hump counts only if its envelope exceeds this fraction of the largest even_super
  // envelope (which is usually the bound part at the group) [-], so that ripples of the
  // envelope's tail are not reported as a packet. Must be in [0, 1).
  double min_relative_height = 0.02;
  // ... and this fraction of the odd envelope's peak [-]: an even_super at round-off level
  // (a purely linear record, such as a first-order paddle signal) has no packet. [0, 1).
  double min_relative_to_odd = 1e-6;
  void validate() const;
};

// The free superharmonic packet: the largest local maximum of the envelope of even_super
// after the group (after the odd envelope's peak, once it has fallen below
// group_end_fraction of it). The bound superharmonics ride with the group; a spurious free
// packet from a first-order paddle travels at the group speed of the double frequency and
// shows up as a second, later hump of the even_super envelope (about 5 s after the group at
// the paper's floater).
struct FreePacket {
  bool found = false;
  double arrival_time = 0.0;   // time of the envelope maximum [s]
  double envelope_peak = 0.0;  // envelope there [unit of the channel]
  double group_time = 0.0;     // time of the odd envelope peak [s]
  double search_from = 0.0;    // start of the search window [s]
};
FreePacket free_superharmonic_packet(std::span<const double> odd,
                                     std::span<const double> even_super,
                                     std::span<const double> time,
                                     const FreePacketOptions& options = {});

struct NamedPeak {
  std::string part;  // "odd", "even", "even_sub", "even_super", "h0" .. "h3"
  PartPeak peak;
};
struct ChannelSummary {
  std::string channel;
  bool complete = true;
  // The static level of the record: the median of the even part over the baseline window
  // (SummaryOptions). The parts that carry the mean (even, even_sub, h0) have their peaks
  // measured from it, so a line's pretension or a measured offset does not count as response;
  // the zero-mean parts (odd, even_super, h1..h3) from 0. [unit of the channel]
  double baseline = 0.0;
  std::string message;           // the NaN report when incomplete
  std::vector<NamedPeak> parts;  // in the order above
  // True when the channel is round-off: its largest part peak is at most
  // SummaryOptions::negligible_fraction of the largest part peak of the channels with the same
  // unit (io::channel_unit), or 0. Sway, roll and yaw (and Fy, Mx, Mz) of a unidirectional
  // case are such channels: 1e-15 m beside a surge of 0.08 m. Their ratios are NaN and no
  // free packet is searched, since both would be ratios of round-off.
  bool negligible = false;
  FreePacket free_packet;  // not searched for an incomplete or negligible channel
};
struct SummaryOptions {
  FreePacketOptions free_packet;
  // Length of the quiet start of the record whose even part gives the baseline [s]; at most
  // a tenth of the record is used. 0: no baseline (peaks of every part from 0). >= 0.
  double baseline_window_s = 2.0;
  // A channel is negligible when its largest part peak is at most this fraction of the
  // largest part peak among the channels of its unit (see ChannelSummary::negligible); a part
  // ratio is NaN when the odd peak is at most this fraction of the channel's largest part
  // peak. Double round-off is ~1e-16 relative, real responses are > 1e-6: 1e-9 sits between.
  // In [0, 1).
  double negligible_fraction = 1e-9;
  void validate() const;
};
// Which channels of a set are round-off beside the others of their unit: channel i is
// negligible when peaks[i] is 0 or at most `fraction` of the largest peak among the channels
// of its unit (io::channel_unit; a channel of no known unit is compared with itself only).
// The rule summarize() applies to each channel's largest part peak, and the server's
// comparison to each compared channel's reference peak. names and peaks have one entry per
// channel; fraction in [0, 1) (SummaryOptions::negligible_fraction).
std::vector<bool> negligible_channels(std::span<const std::string> names,
                                      std::span<const double> peaks, double fraction);
std::vector<ChannelSummary> summarize(const Decomposition& d, const SummaryOptions& options);
std::vector<ChannelSummary> summarize(const Decomposition& d,
                                      const FreePacketOptions& options = {});

// Steepness series (docs/analysis.md): runs at focus amplitudes A_j; odd parts scaled by
// 1/A, even parts by 1/A^2 should collapse onto one curve if the response is weakly nonlinear.
struct ScalingRun {
  double focus_amplitude = 0.0;  // A [m], > 0
  std::span<const double> odd;   // odd part of the run
  std::span<const double> even;  // even part (or even_sub / even_super) of the run
};
struct ScalingResult {
  std::vector<double> odd_peak_scaled;   // max|odd| / A per run
  std::vector<double> even_peak_scaled;  // max|even| / A^2 per run
  std::vector<double> odd_mean_scaled;   // mean curve of odd / A
  std::vector<double> even_mean_scaled;  // mean curve of even / A^2
  // Collapse measure: RMS over runs and samples of (scaled_j - mean) divided by the RMS of the
  // mean curve [-]. 0 is a perfect collapse; 0.1 is a 10 % spread.
  double odd_collapse = 0.0;
  double even_collapse = 0.0;
};
// Throws std::invalid_argument for fewer than 2 runs, A <= 0, unequal lengths or NaN.
ScalingResult steepness_scaling(std::span<const ScalingRun> runs);

struct ComparisonOptions {
  // Largest lag searched [s]; 0: a quarter of the record.
  double max_lag_s = 0.0;
  void validate() const;
};
// Simulation against a reference (experiment), same sampling.
struct Comparison {
  double nrmse = 0.0;        // rms(sim - ref) / rms(ref) [-], at zero lag
  double correlation = 0.0;  // Pearson correlation at zero lag [-]
  double peak_ratio = 0.0;   // max|sim| / max|ref| [-]
  double lag_s = 0.0;  // lag of best correlation [s]; > 0 when sim is late: sim(t) ~ ref(t - lag)
  double correlation_at_lag = 0.0;  // Pearson correlation of the overlap at that lag [-]
};
// Throws std::invalid_argument for unequal lengths, dt <= 0, NaN or a reference of zero RMS.
Comparison compare_series(std::span<const double> simulated, std::span<const double> reference,
                          double dt, const ComparisonOptions& options = {});

}  // namespace basintwin::analysis
