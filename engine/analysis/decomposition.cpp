#include "engine/analysis/decomposition.hpp"

#include "engine/analysis/fft_detail.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace basintwin::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) {
    if (!out.empty()) out += ", ";
    out += "'" + n + "'";
  }
  return out;
}

const char* phase_label(std::size_t i, bool four) {
  static const char* two[] = {"phase 0 (crest)", "phase 180 (trough)"};
  static const char* four_labels[] = {"phase 0", "phase 90", "phase 180", "phase 270"};
  return four ? four_labels[i] : two[i];
}

std::vector<std::string> select_channels(std::span<const PhaseMember> members,
                                         const DecomposeOptions& options) {
  if (!options.channels.empty()) {
    for (const auto& m : members) {
      std::vector<std::string> missing;
      for (const auto& c : options.channels) {
        if (!m.table->find(c)) missing.push_back(c);
      }
      if (!missing.empty()) {
        throw std::invalid_argument(m.name + ": no channel " + join(missing) +
                                    " (requested); it has " + join(m.table->channels));
      }
    }
    return options.channels;
  }
  const auto& first = *members[0].table;
  for (std::size_t i = 1; i < members.size(); ++i) {
    const auto& other = *members[i].table;
    std::vector<std::string> only_first, only_other;
    for (const auto& c : first.channels) {
      if (!other.find(c)) only_first.push_back(c);
    }
    for (const auto& c : other.channels) {
      if (!first.find(c)) only_other.push_back(c);
    }
    if (!only_first.empty() || !only_other.empty()) {
      std::string msg = "different channel sets: ";
      if (!only_first.empty()) {
        msg += join(only_first) + " only in " + members[0].name;
      }
      if (!only_other.empty()) {
        if (!only_first.empty()) msg += "; ";
        msg += join(only_other) + " only in " + members[i].name;
      }
      throw std::invalid_argument(msg + " (select common channels to decompose a subset)");
    }
  }
  if (first.channels.empty()) {
    throw std::invalid_argument(members[0].name + ": no channels to decompose (only 'time')");
  }
  return first.channels;
}

// f(i) for i < count on `workers` threads (the calling thread is one of them), indices taken
// in turn from a shared counter; the first exception stops the others and is rethrown here.
template <typename F>
void for_each_index(std::size_t count, std::size_t workers, const F& f) {
  if (workers <= 1) {
    for (std::size_t i = 0; i < count; ++i) f(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&] {
    for (std::size_t i = next++; i < count && !failed; i = next++) {
      try {
        f(i);
      } catch (...) {
        const std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
    }
  };
  {
    std::vector<std::jthread> pool;
    for (std::size_t t = 1; t < workers; ++t) pool.emplace_back(work);
    work();
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace

void DecomposeOptions::validate() const {
  split.validate();
  if (!(start_time_tolerance > 0.0 && start_time_tolerance < 0.5)) {
    throw std::invalid_argument("DecomposeOptions.start_time_tolerance = " +
                                num(start_time_tolerance) + "; must be in (0, 0.5) (of dt)");
  }
  if (!(threads >= 1 && threads <= 64)) {
    throw std::invalid_argument("DecomposeOptions.threads = " + std::to_string(threads) +
                                "; must be 1 to 64");
  }
  for (std::size_t i = 0; i < channels.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (channels[i] == channels[j]) {
        throw std::invalid_argument("DecomposeOptions.channels: '" + channels[i] +
                                    "' is listed twice");
      }
    }
  }
}

namespace {
// The parts of d as table columns, copied (Parts = const Decomposition) or moved.
template <typename Parts>
io::TimeSeriesTable make_parts_table(Parts& d) {
  io::TimeSeriesTable t;
  t.time = std::move(d.time);  // a copy when d is const
  for (auto& c : d.channels) {
    auto add = [&](const char* suffix, auto& v) {
      t.channels.push_back(c.channel + suffix);
      t.columns.push_back(std::move(v));
    };
    add(".odd", c.odd);
    add(".even", c.even);
    add(".even_sub", c.even_sub);
    add(".even_super", c.even_super);
    if (d.four_phase) {
      add(".h0", c.h0);
      add(".h1", c.h1);
      add(".h2", c.h2);
      add(".h3", c.h3);
    }
  }
  return t;
}
}  // namespace

io::TimeSeriesTable Decomposition::parts_table() const& { return make_parts_table(*this); }
io::TimeSeriesTable Decomposition::parts_table() && { return make_parts_table(*this); }

Decomposition decompose(std::span<const PhaseMember> members, const DecomposeOptions& options) {
  options.validate();
  if (members.size() != 2 && members.size() != 4) {
    throw std::invalid_argument("decompose: " + std::to_string(members.size()) +
                                " records; expected 2 (phases 0, 180) or 4 (0, 90, 180, 270)");
  }
  const bool four = members.size() == 4;
  for (std::size_t i = 0; i < members.size(); ++i) {
    if (members[i].table == nullptr) {
      throw std::invalid_argument(std::string("decompose: no table for ") + phase_label(i, four));
    }
  }

  // Sampling: uniform, the same step, and the same window unless aligning.
  Decomposition out;
  out.four_phase = four;
  std::vector<double> steps;
  for (const auto& m : members) steps.push_back(io::uniform_step(*m.table, m.name));
  const double dt = steps[0];
  for (std::size_t i = 1; i < members.size(); ++i) {
    if (std::abs(steps[i] - dt) > io::kUniformStepTolerance * dt) {
      throw std::invalid_argument("sampling rate differs: " + members[0].name +
                                  " has dt = " + num(dt) + " s (" + num(1.0 / dt) + " Hz), " +
                                  members[i].name + " has dt = " + num(steps[i]) + " s (" +
                                  num(1.0 / steps[i]) + " Hz); resample one of them first");
    }
  }
  const double tol = options.start_time_tolerance * dt;
  std::vector<std::size_t> offset(members.size(), 0);
  std::size_t length = members[0].table->size();
  if (!options.align) {
    for (std::size_t i = 1; i < members.size(); ++i) {
      const auto& a = *members[0].table;
      const auto& b = *members[i].table;
      if (std::abs(b.time.front() - a.time.front()) > tol) {
        throw std::invalid_argument("start time differs: " + members[0].name + " starts at " +
                                    num(a.time.front()) + " s, " + members[i].name + " at " +
                                    num(b.time.front()) +
                                    " s (ask to align to trim to the common window)");
      }
      if (a.size() != b.size()) {
        throw std::invalid_argument("length differs: " + members[0].name + " has " +
                                    std::to_string(a.size()) + " samples, " + members[i].name +
                                    " has " + std::to_string(b.size()) +
                                    " (ask to align to trim to the common window)");
      }
    }
  } else {
    double start = -std::numeric_limits<double>::infinity();
    double end = std::numeric_limits<double>::infinity();
    for (const auto& m : members) {
      start = std::max(start, m.table->time.front());
      end = std::min(end, m.table->time.back());
    }
    for (std::size_t i = 0; i < members.size(); ++i) {
      const double shift = (start - members[i].table->time.front()) / dt;
      const double whole = std::round(shift);
      if (std::abs(shift - whole) * dt > tol) {
        throw std::invalid_argument(
            "cannot align: " + members[i].name + " starts " + num(shift - whole) +
            " samples off the common grid (start times must differ by whole samples of dt = " +
            num(dt) + " s; there is no resampling)");
      }
      offset[i] = static_cast<std::size_t>(whole);
    }
    if (!(end - start >= dt * (1.0 - io::kUniformStepTolerance))) {
      throw std::invalid_argument("cannot align: the records share no time window (common window " +
                                  num(start) + " s to " + num(end) + " s)");
    }
    length = static_cast<std::size_t>(std::floor((end - start) / dt + 1e-6)) + 1;
    for (std::size_t i = 0; i < members.size(); ++i) {
      length = std::min(length, members[i].table->size() - offset[i]);
    }
  }
  for (std::size_t i = 0; i < members.size(); ++i) {
    const auto& t = *members[i].table;
    out.members.push_back(
        {members[i].name, t.time.front(), t.size(), offset[i], t.size() - offset[i] - length});
  }
  out.dt = dt;
  out.time.assign(members[0].table->time.begin() + static_cast<std::ptrdiff_t>(offset[0]),
                  members[0].table->time.begin() + static_cast<std::ptrdiff_t>(offset[0] + length));

  const auto names = select_channels(members, options);
  auto column = [&](std::size_t member, const std::string& name) {
    const auto& t = *members[member].table;
    const auto& c = t.columns[*t.find(name)];
    return std::span<const double>(c).subspan(offset[member], length);
  };
  const std::size_t i0 = 0, i180 = four ? 2 : 1;

  // Pass 1, per channel: odd and even with the NaN check in the same loop (the per-member NaN
  // report only when there is one), and h0..h3 for four phases. All of a channel's parts are
  // allocated here, next to each other: with glibc they then lie below the decomposition's
  // later small allocations and are kept for reuse when freed, instead of being handed back
  // to the kernel and faulted in again by the next call (1,424 -> 95 page faults a call for
  // 30 channels of 12,001 samples; bench/RESULTS.md).
  out.channels.resize(names.size());
  auto first_pass = [&](std::size_t i) {
    ChannelDecomposition& cd = out.channels[i];
    cd.channel = names[i];
    const auto crest = column(i0, names[i]), trough = column(i180, names[i]);
    for (auto* v : {&cd.odd, &cd.even, &cd.even_sub, &cd.even_super}) v->resize(length);
    if (four) {
      for (auto* v : {&cd.h0, &cd.h1, &cd.h2, &cd.h3}) v->resize(length);
    }
    bool nan = false;
    for (std::size_t j = 0; j < length; ++j) {
      const double a = crest[j], b = trough[j];
      nan |= (a != a) | (b != b);
      cd.odd[j] = 0.5 * (a - b);
      cd.even[j] = 0.5 * (a + b);
    }
    if (four) {
      for (const std::size_t m : {std::size_t{1}, std::size_t{3}}) {
        for (const double v : column(m, names[i])) nan |= v != v;
      }
    }
    if (nan) {
      for (std::size_t m = 0; m < members.size(); ++m) {
        NanReport r{members[m].name, 0, 0, 0.0};
        const auto x = column(m, names[i]);
        for (std::size_t j = 0; j < x.size(); ++j) {
          if (std::isnan(x[j]) && r.count++ == 0) {
            r.first_index = j;
            r.first_time = out.time[j];
          }
        }
        if (r.count > 0) cd.nans.push_back(r);
      }
      cd.complete = false;
      cd.message = "NaN samples (";
      for (std::size_t k = 0; k < cd.nans.size(); ++k) {
        const auto& r = cd.nans[k];
        if (k > 0) cd.message += "; ";
        cd.message += std::to_string(r.count) + " in " + r.member +
                      ", first at t = " + num(r.first_time) + " s";
      }
      cd.message +=
          "): odd and even are NaN where an input is, the spectral parts are not computed";
      for (auto* v : {&cd.even_sub, &cd.even_super}) std::fill(v->begin(), v->end(), kNaN);
      if (four) {
        for (auto* v : {&cd.h0, &cd.h1, &cd.h2, &cd.h3}) std::fill(v->begin(), v->end(), kNaN);
      }
    } else if (four) {
      detail::separate_four_phase_into(column(0, names[i]), column(1, names[i]),
                                       column(2, names[i]), column(3, names[i]), cd.h0, cd.h1,
                                       cd.h2, cd.h3);
    }
  };
  const std::size_t workers =
      std::min<std::size_t>(static_cast<std::size_t>(options.threads), names.size());
  for_each_index(names.size(), workers, first_pass);

  // The cut-off, from the reference channel's odd part unless given.
  const auto& split = options.split;
  auto index_of = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
  };
  if (split.cutoff_hz > 0.0) {
    out.peak_frequency_source = "cutoff_hz option";
  } else if (split.peak_frequency_hz > 0.0) {
    out.peak_frequency_hz = split.peak_frequency_hz;
    out.peak_frequency_source = "peak_frequency_hz option";
  } else {
    std::string reference = options.reference_channel;
    if (!reference.empty()) {
      if (index_of(reference) == names.size()) {
        throw std::invalid_argument("DecomposeOptions.reference_channel = '" + reference +
                                    "' is not among the decomposed channels " + join(names));
      }
      if (!out.channels[index_of(reference)].complete) {
        throw std::invalid_argument("DecomposeOptions.reference_channel = '" + reference +
                                    "' has NaN samples; choose another or give the cut-off");
      }
    } else {
      for (int pass = 0; pass < 2 && reference.empty(); ++pass) {
        for (std::size_t i = 0; i < names.size(); ++i) {
          if ((pass == 1 || names[i].rfind("eta.", 0) == 0) && out.channels[i].complete) {
            reference = names[i];
            break;
          }
        }
      }
      if (reference.empty()) {
        throw std::invalid_argument(
            "no channel free of NaN to estimate the peak frequency from; give the cut-off "
            "(cutoff_hz) or the peak frequency (peak_frequency_hz)");
      }
    }
    out.peak_frequency_hz = detail::peak_frequency_of(out.channels[index_of(reference)].odd, dt);
    out.peak_frequency_source = "odd part of " + reference;
  }
  out.filter = resolve_split_filter(split, out.peak_frequency_hz);

  // Pass 2: the sub/super split, one filter for every channel (and every thread).
  const LowPassGain gain = out.filter.gain();
  const detail::RealGainFilter filter(length, dt, gain, gain.support_hz());
  auto second_pass = [&](std::size_t i) {
    ChannelDecomposition& cd = out.channels[i];
    if (!cd.complete) return;
    filter.apply(cd.even, cd.even_sub, cd.even_super.data());
  };
  for_each_index(names.size(), workers, second_pass);
  return out;
}

Decomposition decompose_pair(const PhaseMember& crest, const PhaseMember& trough,
                             const DecomposeOptions& options) {
  const PhaseMember m[] = {crest, trough};
  return decompose(m, options);
}

Decomposition decompose_four_phase(const PhaseMember& x0, const PhaseMember& x90,
                                   const PhaseMember& x180, const PhaseMember& x270,
                                   const DecomposeOptions& options) {
  const PhaseMember m[] = {x0, x90, x180, x270};
  return decompose(m, options);
}

}  // namespace basintwin::analysis
