// The decomposition summary a researcher quotes (DESIGN.md section 5; the paper's Figs. 8
// and 10 discussion): per channel, the peak of each harmonic part relative to the peak of
// the odd (linear) part. Computed by the CLI from the parts the server streams, so it does
// not depend on the layout of the server's summary_json.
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
  // Peak of each part, max |x| over the record [channel unit], by part name ("odd", ...).
  std::map<std::string, double> peaks;
  // Each part's peak over the reference part's peak [-] (absent when that peak is 0).
  std::map<std::string, double> relative;
};

// The part names a decomposition produces, in display order.
const std::vector<std::string>& part_order();

// Groups "<channel>.<part>" series by channel (channels in first-seen order). Series whose
// name ends in no known part are ignored.
std::vector<ChannelSummary> summarize_parts(const std::vector<Series>& parts);

nlohmann::json to_json(const std::vector<ChannelSummary>& summary);
void print_summary_table(std::ostream& out, const std::vector<ChannelSummary>& summary);

}  // namespace basintwin::cli
