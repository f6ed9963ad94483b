// The decomposition summary as the CLI prints it: the server's typed summary
// (basintwin.v1.DecompositionSummary, computed once by the server when it decomposed the
// pair: engine/analysis summarize, docs/analysis.md) as a table of each part's peak relative
// to the odd peak, and as JSON. Nothing is recomputed here: the peaks, the baseline, the
// round-off verdict and the ratios are the server's numbers.
#pragma once

#include <nlohmann/json.hpp>

#include <iosfwd>
#include <map>
#include <string>
#include <vector>

#include "basintwin/v1/runs.pb.h"

namespace basintwin::cli {

struct SummaryRow {
  std::string channel;    // "eta.WG9", "surge"
  std::string reference;  // "odd" (what the server's ratios are relative to); "" without one
  // The channel's unit as the server names it ("m", "deg", "N", "N m"); "" when unknown.
  std::string unit;
  // The server's baseline of the channel [channel unit]: the level the parts that carry the
  // mean (even, even_sub, h0) are measured from.
  double baseline = 0.0;
  // The server's verdict that the channel is round-off beside the other channels of its unit
  // (sway, roll, yaw of a unidirectional case): its ratios are not given.
  bool negligible = false;
  // The server's peak of each part [channel unit], by part name ("odd", ...); parts with no
  // peak (every sample NaN) are left out.
  std::map<std::string, double> peaks;
  // Each part's peak over the odd peak [-], where the server gives one.
  std::map<std::string, double> relative;
  // The odd part's peak [channel unit], selected or not; 0 without an odd part.
  double reference_peak = 0.0;
};

// The part names a decomposition produces, in display order.
const std::vector<std::string>& part_order();

// One row per channel of the server's summary. selected: part names ("surge.odd") that
// keep only those parts (and the channels that have one); empty: every part.
std::vector<SummaryRow> summary_rows(const v1::DecompositionSummary& summary,
                                     const std::vector<std::string>& selected = {});

nlohmann::json to_json(const std::vector<SummaryRow>& rows);
void print_summary_table(std::ostream& out, const std::vector<SummaryRow>& rows);

// The typed summary as the JSON object the server stores (and the deprecated summary_json
// carries): snake_case keys, parts as an object by name (null for a part with no peak), NaN
// and absent numbers as null. `basintwin decomposition --output json` prints it as "summary".
nlohmann::json summary_object(const v1::DecompositionSummary& summary);

}  // namespace basintwin::cli
