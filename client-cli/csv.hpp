// Time series as CSV (docs/conventions.md): a header row, the first column `time` [s], one
// column per channel. Values are written in the shortest form that reads back to the same
// double, so a downloaded file holds exactly what the server stored.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "client-cli/client.hpp"

namespace basintwin::cli {

// Shortest round-trip decimal form of a double ("0.1", "1e-05", "-2.5").
std::string round_trip(double value);

// Writes the channels side by side. They must share a time grid (start and dt); otherwise
// CliError(kInvalidArgument) names the two channels that differ.
void write_csv(std::ostream& out, const std::vector<Series>& series);

// Writes to a file, or to stdout for "-". Throws CliError(kError) when the file cannot be
// written.
void write_csv_file(const std::string& path, const std::vector<Series>& series, std::ostream& out);

// Reads a CSV with a `time` column and uniformly sampled rows (relative deviation of each
// step below 1e-6 of the mean step). Throws CliError(kInvalidArgument) naming the file, the
// line and what is wrong.
std::vector<Series> read_csv(const std::filesystem::path& path);
std::vector<Series> parse_csv(const std::string& text, const std::string& name);

}  // namespace basintwin::cli
