// The decomposition summary a researcher quotes (docs/analysis.md; the paper's Figs. 8
// and 10 discussion): per channel, the peak of each harmonic part relative to the peak of
// the odd (linear) part. Computed by the CLI from the parts the server streams; the one
// thing it takes from the server's summary_json is each channel's baseline (the record's
// static level, e.g. a line's pretension), from which the parts that carry the mean (even,
// even_sub, h0) are measured, as the server's own summary does (docs/analysis.md).
#pragma once

#include <nlohmann/json.hpp>

#include <iosfwd>
#include <map>
#include <string>
#include <vector>

#include "client-cli/client.hpp"

namespace basintwin::cli {

struct ChannelSummary {
  std::string channel;    // "eta.WG9", "surge"
  std::string reference;  // "odd"; "h1" for a set that has h-parts but no odd part
  // The channel's unit as the server names it ("m", "deg", "N", "N m"); "" when unknown.
  std::string unit;
  // The server's baseline of the channel [channel unit]; 0 when it gives none.
  double baseline = 0.0;
  // The server's verdict that the channel is round-off beside the other channels of its unit
  // (sway, roll, yaw of a unidirectional case): its ratios are not given.
  bool negligible = false;
  // The server gives no ratios for this channel (negligible, or its odd part is round-off).
  bool no_ratios = false;
  // Peak of each part over the record [channel unit], by part name ("odd", ...): max |x|, or
  // max |x - baseline| for the parts that carry the mean (see carries_mean).
  std::map<std::string, double> peaks;
  // Each part's peak over the reference part's peak [-] (absent when that peak is 0 or the
  // server gives no ratios).
  std::map<std::string, double> relative;
};

// The part names a decomposition produces, in display order.
const std::vector<std::string>& part_order();

// True for the parts that carry the record's mean: even, even_sub, h0.
bool carries_mean(const std::string& part);

// Groups "<channel>.<part>" series by channel (channels in first-seen order). Series whose
// name ends in no known part are ignored. server_summary: the decomposition's summary_json
// (its channels[].unit, baseline and negligible and whether parts.odd.ratio_to_odd is null are
// used; anything else, or null, gives baseline 0 and ratios for every channel).
std::vector<ChannelSummary> summarize_parts(const std::vector<Series>& parts,
                                            const nlohmann::json& server_summary = nullptr);

nlohmann::json to_json(const std::vector<ChannelSummary>& summary);
void print_summary_table(std::ostream& out, const std::vector<ChannelSummary>& summary);

}  // namespace basintwin::cli
