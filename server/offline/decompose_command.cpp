// `basintwin-server decompose`: reads the project's CSV records of a crest/trough pair (and
// optionally the 90/270 phases), writes the parts as CSV columns CH.odd, CH.even,
// CH.even_sub, CH.even_super (CH.h0 .. CH.h3 for four phases) and a JSON summary per channel.
#include "server/offline/decompose_command.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/analysis/decomposition.hpp"
#include "engine/analysis/metrics.hpp"
#include "engine/io/csv.hpp"
#include "server/bridge/summary_json.hpp"

namespace basintwin::server {
namespace {

struct DecomposeCliOptions {
  std::string crest, trough, phase90, phase270;
  double cutoff_hz = 0.0;
  double peak_frequency_hz = 0.0;
  double transition_fraction = analysis::SplitOptions{}.transition_fraction;
  std::vector<std::string> channels;
  std::string reference_channel;
  bool align = false;
  int threads = 1;
  std::string out;
  std::string summary;
  bool print_summary = false;
};

void print_summary(const analysis::Decomposition& d,
                   const std::vector<analysis::ChannelSummary>& summaries) {
  std::printf(
      "sub/super cut-off %.4g Hz (transition %.4g Hz; fp %.4g Hz from %s), dt %.6g s, "
      "%zu samples\n",
      d.filter.cutoff_hz, d.filter.transition_width_hz, d.peak_frequency_hz,
      d.peak_frequency_source.c_str(), d.dt, d.time.size());
  std::printf("%-16s %-11s %12s %10s %8s\n", "channel", "part", "peak", "t_peak[s]", "% odd");
  for (const auto& s : summaries) {
    for (const auto& p : s.parts) {
      if (!p.peak.valid) {
        std::printf("%-16s %-11s %12s %10s %8s\n", s.channel.c_str(), p.part.c_str(), "-", "-",
                    "-");
        continue;
      }
      if (std::isnan(p.peak.ratio_to_odd)) {
        std::printf("%-16s %-11s %12.5g %10.3f %8s\n", s.channel.c_str(), p.part.c_str(),
                    p.peak.peak, p.peak.time, "-");
      } else {
        std::printf("%-16s %-11s %12.5g %10.3f %7.1f%%\n", s.channel.c_str(), p.part.c_str(),
                    p.peak.peak, p.peak.time, 100.0 * p.peak.ratio_to_odd);
      }
    }
    const auto& f = s.free_packet;
    if (s.negligible) {
      std::printf(
          "%-16s round-off: negligible beside the other channels of its unit (no ratios, "
          "no packet)\n",
          s.channel.c_str());
    } else if (!s.complete) {
      std::printf("%-16s incomplete: %s\n", s.channel.c_str(), s.message.c_str());
    } else if (f.found) {
      std::printf("%-16s free superharmonic packet at %.2f s (%.2f s after the group at %.2f s)\n",
                  s.channel.c_str(), f.arrival_time, f.arrival_time - f.group_time, f.group_time);
    } else {
      std::printf("%-16s no free superharmonic packet after the group at %.2f s\n",
                  s.channel.c_str(), f.group_time);
    }
  }
}

void run(const DecomposeCliOptions& o) {
  const bool four = !o.phase90.empty();
  std::vector<std::string> files = {o.crest};
  if (four)
    files.insert(files.end(), {o.phase90, o.trough, o.phase270});
  else
    files.push_back(o.trough);
  std::vector<io::TimeSeriesTable> tables;
  for (const auto& f : files) tables.push_back(io::read_csv(f));
  std::vector<analysis::PhaseMember> members;
  for (std::size_t i = 0; i < files.size(); ++i) members.push_back({files[i], &tables[i]});

  analysis::DecomposeOptions options;
  options.split.cutoff_hz = o.cutoff_hz;
  options.split.peak_frequency_hz = o.peak_frequency_hz;
  options.split.transition_fraction = o.transition_fraction;
  options.channels = o.channels;
  options.reference_channel = o.reference_channel;
  options.align = o.align;
  options.threads = o.threads;
  const auto d = analysis::decompose(members, options);
  for (const auto& m : d.members) {
    if (m.trimmed_start + m.trimmed_end > 0) {
      std::cerr << "basintwin-server: note: aligned " << m.name << ": trimmed " << m.trimmed_start
                << " samples at the start and " << m.trimmed_end << " at the end\n";
    }
  }
  for (const auto& c : d.channels) {
    if (!c.complete)
      std::cerr << "basintwin-server: warning: " << c.channel << ": " << c.message << "\n";
  }
  io::write_csv(o.out, d.parts_table());
  const auto summaries = analysis::summarize(d);
  if (!o.summary.empty()) {
    std::ofstream out(o.summary);
    if (!out) throw std::runtime_error(o.summary + ": cannot open the summary file for writing");
    out << summary_json(d, summaries).dump(2) << "\n";
    if (!out) throw std::runtime_error(o.summary + ": write error");
  }
  if (o.print_summary) print_summary(d, summaries);
}

}  // namespace

void register_decompose_command(CLI::App& app) {
  auto o = std::make_shared<DecomposeCliOptions>();
  auto* cmd = app.add_subcommand(
      "decompose", "Harmonic decomposition of crest/trough (or four-phase) CSV records");
  cmd->footer(
      "Parts: CH.odd = (X0 - X180)/2, CH.even = (X0 + X180)/2, split by a zero-phase low-pass\n"
      "into CH.even_sub and CH.even_super (cut-off: fp of the wave gauge's odd part unless\n"
      "--cutoff-hz); with --phase90/--phase270 also CH.h0 .. CH.h3. See docs/analysis.md.\n"
      "Example:\n"
      "  basintwin-server decompose --crest F11_0.csv --trough F11_180.csv --out parts.csv \\\n"
      "      --summary summary.json --print-summary");
  cmd->add_option("--crest", o->crest, "Crest-focused record (phase 0), CSV")->required();
  cmd->add_option("--trough", o->trough, "Trough-focused record (phase 180), CSV")->required();
  auto* p90 = cmd->add_option("--phase90", o->phase90, "Phase-90 record, CSV (four-phase set)");
  auto* p270 = cmd->add_option("--phase270", o->phase270, "Phase-270 record, CSV (four-phase set)");
  p90->needs(p270);
  p270->needs(p90);
  cmd->add_option("--cutoff-hz", o->cutoff_hz,
                  "Sub/super cut-off [Hz]; 0: fp of the reference channel's odd part")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--peak-frequency-hz", o->peak_frequency_hz,
                  "Peak frequency fp [Hz] for the default cut-off (0: estimate)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--transition-fraction", o->transition_fraction,
                  "Raised-cosine transition width as a fraction of the cut-off (0: sharp)")
      ->capture_default_str();
  cmd->add_option("--channels", o->channels, "Channels to decompose (comma-separated)")
      ->delimiter(',');
  cmd->add_option("--reference-channel", o->reference_channel,
                  "Channel whose odd part gives fp (default: first eta.* channel)");
  cmd->add_flag("--align", o->align, "Trim the records to their common time window");
  cmd->add_option("--threads", o->threads,
                  "Threads that decompose channels side by side (same result for any count)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Parts CSV to write")->required();
  cmd->add_option("--summary", o->summary, "Summary JSON to write");
  cmd->add_flag("--print-summary", o->print_summary, "Print the summary table on stdout");
  cmd->callback([o] { run(*o); });
}

}  // namespace basintwin::server
