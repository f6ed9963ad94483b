#include "client-cli/csv.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <ostream>
#include <sstream>

#include "client-cli/exit_codes.hpp"

namespace basintwin::cli {

namespace {

// Two channels share a time grid when their start times and steps agree to this fraction
// of the step: far below one sample, far above the rounding of a stored double.
constexpr double kGridTolerance = 1e-9;
// An uploaded record is uniform when every step is within this fraction of the mean step:
// looser than double rounding of times written with 6 to 9 significant digits.
constexpr double kUniformStepTolerance = 1e-6;

}  // namespace

std::string round_trip(double value) {
  char text[64];
  const auto result = std::to_chars(text, text + sizeof text, value);
  return std::string(text, result.ptr);
}

void write_csv(std::ostream& out, const std::vector<Series>& series) {
  if (series.empty()) {
    out << "time\n";
    return;
  }
  const Series& first = series.front();
  std::size_t rows = 0;
  for (const Series& s : series) {
    const double step = first.dt_s > 0.0 ? first.dt_s : 1.0;
    if (std::abs(s.dt_s - first.dt_s) > kGridTolerance * step ||
        std::abs(s.start_time_s - first.start_time_s) > kGridTolerance * step) {
      throw CliError(ExitCode::kInvalidArgument,
                     "channels " + first.name + " (start " + round_trip(first.start_time_s) +
                         " s, dt " + round_trip(first.dt_s) + " s) and " + s.name + " (start " +
                         round_trip(s.start_time_s) + " s, dt " + round_trip(s.dt_s) +
                         " s) do not share a time grid; download them separately with "
                         "--channels.");
    }
    rows = std::max(rows, s.values.size());
  }
  out << "time";
  for (const Series& s : series) out << "," << s.name;
  out << "\n";
  std::string line;
  for (std::size_t i = 0; i < rows; ++i) {
    line = round_trip(first.start_time_s + static_cast<double>(i) * first.dt_s);
    for (const Series& s : series) {
      line += ',';
      if (i < s.values.size()) line += round_trip(s.values[i]);
    }
    line += '\n';
    out << line;
  }
}

void write_csv_file(const std::string& path, const std::vector<Series>& series, std::ostream& out) {
  if (path == "-") {
    write_csv(out, series);
    return;
  }
  std::ofstream file(path);
  if (!file) throw CliError(ExitCode::kError, "cannot write " + path + ".");
  write_csv(file, series);
  file.close();
  if (!file) throw CliError(ExitCode::kError, "writing " + path + " failed (disk full?).");
}

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::stringstream stream(line);
  while (std::getline(stream, cell, ',')) {
    const auto first = cell.find_first_not_of(" \t\r");
    const auto last = cell.find_last_not_of(" \t\r");
    cells.push_back(first == std::string::npos ? "" : cell.substr(first, last - first + 1));
  }
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

}  // namespace

std::vector<Series> parse_csv(const std::string& text, const std::string& name) {
  std::stringstream stream(text);
  std::string line;
  int line_number = 0;
  auto bad = [&](const std::string& what) {
    return CliError(ExitCode::kInvalidArgument,
                    name + " line " + std::to_string(line_number) + ": " + what);
  };
  std::vector<std::string> header;
  while (std::getline(stream, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    header = split(line);
    break;
  }
  if (header.empty()) throw bad("the file is empty; it needs a header row time,<channel>,...");
  if (header.front() != "time") {
    throw bad("the first column is \"" + header.front() + "\"; it must be time [s]");
  }
  if (header.size() < 2) throw bad("the header names no channel after time");
  std::vector<double> times;
  std::vector<Series> series(header.size() - 1);
  for (std::size_t c = 1; c < header.size(); ++c) {
    if (header[c].empty()) throw bad("column " + std::to_string(c + 1) + " has no name");
    series[c - 1].name = header[c];
  }
  while (std::getline(stream, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto cells = split(line);
    if (cells.size() != header.size()) {
      throw bad(std::to_string(cells.size()) + " cells where the header has " +
                std::to_string(header.size()));
    }
    for (std::size_t c = 0; c < cells.size(); ++c) {
      double value = 0.0;
      const auto& cell = cells[c];
      const auto [end, error] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
      if (cell.empty() || error != std::errc() || end != cell.data() + cell.size() ||
          !std::isfinite(value)) {
        throw bad("column " + header[c] + " = \"" + cell + "\": must be a finite number");
      }
      if (c == 0) {
        times.push_back(value);
      } else {
        series[c - 1].values.push_back(value);
      }
    }
  }
  if (times.size() < 2) throw bad("the file needs at least two rows of samples");
  const double dt = (times.back() - times.front()) / static_cast<double>(times.size() - 1);
  if (!(dt > 0.0)) throw bad("time must increase");
  for (std::size_t i = 1; i < times.size(); ++i) {
    if (std::abs(times[i] - times[i - 1] - dt) > kUniformStepTolerance * dt) {
      line_number = static_cast<int>(i) + 2;
      throw CliError(ExitCode::kInvalidArgument, name + ": time is not uniformly sampled (step " +
                                                     round_trip(times[i] - times[i - 1]) +
                                                     " s after row " + std::to_string(i) +
                                                     " where the mean step is " + round_trip(dt) +
                                                     " s); resample the record first");
    }
  }
  for (Series& s : series) {
    s.start_time_s = times.front();
    s.dt_s = dt;
  }
  return series;
}

std::vector<Series> read_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw invalid_input("FILE", path.string(), "cannot read the file");
  std::stringstream text;
  text << in.rdbuf();
  return parse_csv(text.str(), path.string());
}

}  // namespace basintwin::cli
