// Fuzz target: the decomposition and its summary, as run on every stored pair and on every
// measured upload (engine/analysis). The bytes choose the number of members (2 or 4), record
// lengths, sampling steps and start times (good and bad), channel sets, options, and sample
// values (tame numbers, or raw bit patterns: NaN, infinities, huge and subnormal values).
// Properties: decompose either succeeds or throws std::invalid_argument or io::CsvError (for
// non-uniform sampling, as decomposition.hpp documents; never another exception, never a crash); on
// success every part has the trimmed length, odd + even gives the crest record back for finite,
// moderate samples, a complete channel has finite spectral parts when its inputs are finite and
// moderate, and summarize does not throw on the result.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/analysis/decomposition.hpp"
#include "engine/analysis/metrics.hpp"
#include "engine/io/csv.hpp"
#include "fuzz/fuzz_support.hpp"

namespace ba = basintwin::analysis;
namespace bio = basintwin::io;
using basintwin::fuzz::ByteReader;
using basintwin::fuzz::fail;
using basintwin::fuzz::require;

namespace {

constexpr double kModerate = 1e100;

bool moderate(double v) { return std::isfinite(v) && std::abs(v) < kModerate; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ByteReader in(data, size);
  const std::size_t members = in.flag() ? 4 : 2;
  const std::size_t channels = in.range(1, 3);
  const bool raw_values = in.flag();
  const double steps[] = {0.005, 0.01, 0.05, 0.0, -0.01, 1e-300};
  std::vector<bio::TimeSeriesTable> tables(members);
  for (std::size_t m = 0; m < members; ++m) {
    auto& t = tables[m];
    const std::size_t n = in.range(1, 400);
    const double dt = steps[in.range(0, 5)];
    const double start = in.flag() ? 0.0 : dt * static_cast<double>(in.range(0, 5)) + in.tame(1e-3);
    for (std::size_t j = 0; j < n; ++j) t.time.push_back(start + dt * static_cast<double>(j));
    if (in.byte() == 7 && n > 2) t.time[n / 2] += dt * 0.5;  // a non-uniform step
    for (std::size_t c = 0; c < channels; ++c) {
      // Mostly the same names in every member; sometimes one differs.
      t.channels.push_back(in.byte() == 3 ? "other"
                                          : (c == 0 ? "eta.WG1" : "ch" + std::to_string(c)));
      std::vector<double> v(n);
      for (auto& x : v) x = raw_values ? in.raw_double() : in.tame(2.0);
      t.columns.push_back(std::move(v));
    }
  }
  ba::DecomposeOptions options;
  options.align = in.flag();
  options.threads = static_cast<int>(in.range(1, 2));
  switch (in.range(0, 3)) {
    case 0:
      options.split.cutoff_hz = in.tame(50.0);
      break;  // may be <= 0 or above Nyquist
    case 1:
      options.split.peak_frequency_hz = in.tame(10.0);
      break;
    case 2:
      options.split.transition_fraction = in.tame(3.0);
      break;
    default:
      break;
  }
  if (in.flag()) options.reference_channel = in.flag() ? "eta.WG1" : "missing";
  std::vector<ba::PhaseMember> list;
  for (std::size_t m = 0; m < members; ++m) list.push_back({"m" + std::to_string(m), &tables[m]});

  ba::Decomposition d;
  try {
    d = ba::decompose(list, options);
  } catch (const std::invalid_argument&) {
    return 0;
  } catch (const bio::CsvError&) {
    return 0;
  } catch (const std::exception& e) {
    fail(std::string("decompose threw something other than invalid_argument or CsvError: ") +
         e.what());
  }
  const std::size_t length = d.time.size();
  require(length > 0, "an empty decomposition was returned");
  const std::size_t crest_offset = d.members.at(0).trimmed_start;
  for (const auto& c : d.channels) {
    for (const auto* part : {&c.odd, &c.even, &c.even_sub, &c.even_super}) {
      require(part->size() == length, "a part of " + c.channel + " has the wrong length");
    }
    const auto& crest = tables[0].columns[*tables[0].find(c.channel)];
    bool all_moderate = true;
    for (std::size_t m = 0; m < members; ++m) {
      const auto& col = tables[m].columns[*tables[m].find(c.channel)];
      const std::size_t off = d.members.at(m).trimmed_start;
      for (std::size_t j = 0; j < length; ++j)
        all_moderate = all_moderate && moderate(col[off + j]);
    }
    for (std::size_t j = 0; j < length; ++j) {
      const double a = crest[crest_offset + j];
      if (!moderate(a) || !moderate(c.odd[j]) || !moderate(c.even[j])) continue;
      const double scale = std::max({std::abs(a), std::abs(c.odd[j]), std::abs(c.even[j])});
      // Relative round-off, plus a few of the smallest subnormal for values near zero, where
      // 0.5 * (a - b) keeps only absolute precision (denorm_min = 4.9e-324).
      require(
          std::abs(c.odd[j] + c.even[j] - a) <= 8 * std::numeric_limits<double>::epsilon() * scale +
                                                    4 * std::numeric_limits<double>::denorm_min(),
          "odd + even is not the crest record in " + c.channel);
    }
    if (c.complete && all_moderate) {
      for (std::size_t j = 0; j < length; ++j) {
        require(
            std::isfinite(c.even_sub[j]) && std::isfinite(c.even_super[j]),
            "a complete channel with finite inputs has a non-finite spectral part: " + c.channel);
      }
    }
  }
  try {
    (void)ba::summarize(d);
  } catch (const std::invalid_argument&) {
    // A summary may refuse a record too short for its windows; it must say so, not crash.
  } catch (const std::exception& e) {
    fail(std::string("summarize threw something other than invalid_argument: ") + e.what());
  }
  return 0;
}
