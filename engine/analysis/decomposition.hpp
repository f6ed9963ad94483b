// Multi-channel harmonic decomposition of a crest/trough pair or a four-phase set of records
// (io::TimeSeriesTable), with the sampling checks, the optional align-and-trim, the choice of
// the sub/super cut-off and per-channel NaN reports. The single-channel maths is in
// separation.hpp.
//
// Sampling: every member must be uniformly sampled (io::uniform_step; a CsvError names the
// line where sampling breaks) with the same step. Different lengths or start times are an
// error saying which, unless DecomposeOptions::align is set: then every member is trimmed to
// the common time window (start offsets must be whole numbers of samples; there is no
// resampling) and Decomposition::members reports what was cut.
//
// NaN: odd and even are computed sample by sample (NaN where an input is NaN); a channel with
// any NaN in any member gets no spectral parts (even_sub, even_super, h0..h3 are all NaN),
// complete = false and a message, and its NaNs are listed per member (count, first index and
// time). Nothing is interpolated.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/analysis/separation.hpp"
#include "engine/io/csv.hpp"

namespace basintwin::analysis {

struct DecomposeOptions {
  // The sub/super split (cut-off, transition, peak frequency).
  SplitOptions split;

  // Channels to decompose, in this order. Empty: every channel, which then must be the same
  // set in every member (an error names the channels that differ).
  std::vector<std::string> channels;

  // Channel whose odd part gives the peak frequency fp for the default cut-off. Empty: the
  // first selected channel called eta.* without NaN, else the first selected channel without
  // NaN (a wave gauge is the right reference: a surge record's odd spectrum can peak at the
  // surge resonance instead of the wave peak). Unused when split.cutoff_hz or
  // split.peak_frequency_hz is set.
  std::string reference_channel;

  // Trim every member to the common time window instead of refusing different lengths or
  // start times.
  bool align = false;

  // Start times agree (and offsets are whole samples) within this fraction of dt [-].
  double start_time_tolerance = 1e-3;

  // Threads that decompose channels side by side, 1 to 64 (the calling thread is one of
  // them). Channels are independent, so the result is bit-for-bit the same for any count;
  // the default 1 keeps the library from adding threads behind a caller that runs its own
  // pool (the server's workers).
  int threads = 1;

  void validate() const;
};

// A record to decompose and the name used for it in messages (e.g. its file).
struct PhaseMember {
  std::string name;
  const io::TimeSeriesTable* table = nullptr;
};

// Sampling of one member and what align-and-trim removed from it.
struct MemberSampling {
  std::string name;
  double start_time = 0.0;        // first sample [s], before trimming
  std::size_t samples = 0;        // before trimming
  std::size_t trimmed_start = 0;  // samples cut at the start
  std::size_t trimmed_end = 0;    // samples cut at the end
};

struct NanReport {
  std::string member;           // which member
  std::size_t count = 0;        // NaN samples in the channel of that member
  std::size_t first_index = 0;  // first NaN, index in the (trimmed) common window
  double first_time = 0.0;      // its time [s]
};

struct ChannelDecomposition {
  std::string channel;
  std::vector<double> odd, even, even_sub, even_super;  // from phases 0 and 180
  std::vector<double> h0, h1, h2, h3;                   // four-phase sets only
  bool complete = true;         // false when NaNs prevented the spectral parts
  std::vector<NanReport> nans;  // one per member with NaNs
  std::string message;          // why incomplete
};

struct Decomposition {
  bool four_phase = false;
  std::vector<double> time;        // common time axis [s]
  double dt = 0.0;                 // [s]
  SplitFilter filter;              // the sub/super cut-off used
  double peak_frequency_hz = 0.0;  // fp behind a default cut-off (0 when cutoff_hz given)
  std::string
      peak_frequency_source;  // "cutoff_hz option", "peak_frequency_hz option" or the channel
  std::vector<MemberSampling> members;
  std::vector<ChannelDecomposition> channels;

  // Parts as a table: columns CH.odd, CH.even, CH.even_sub, CH.even_super (and CH.h0 .. CH.h3
  // for four phases) for every channel, in order. The rvalue form moves the parts (and the
  // time axis) out instead of copying them: 11.5 MB for 30 channels of 12,001 samples.
  io::TimeSeriesTable parts_table() const&;
  io::TimeSeriesTable parts_table() &&;
};

// members: {0, 180} or {0, 90, 180, 270} in this order. Throws std::invalid_argument (or
// io::CsvError for non-uniform sampling) with a message naming the member and the problem.
Decomposition decompose(std::span<const PhaseMember> members, const DecomposeOptions& options);
Decomposition decompose_pair(const PhaseMember& crest, const PhaseMember& trough,
                             const DecomposeOptions& options = {});
Decomposition decompose_four_phase(const PhaseMember& x0, const PhaseMember& x90,
                                   const PhaseMember& x180, const PhaseMember& x270,
                                   const DecomposeOptions& options = {});

}  // namespace basintwin::analysis
