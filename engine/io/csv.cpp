#include "engine/io/csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <unordered_set>

namespace basintwin::io {

namespace {

std::string compose_message(const std::string& source, std::size_t line, std::size_t column,
                            const std::string& message) {
  // Appends piece by piece (operator+ on a temporary trips a GCC 12 -Wrestrict false positive).
  std::string out = source;
  if (line > 0) {
    out.append(":");
    out.append(std::to_string(line));
  }
  out.append(": ");
  if (column > 0) {
    out.append("column ");
    out.append(std::to_string(column));
    out.append(": ");
  }
  out.append(message);
  return out;
}

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

// Header cells may be quoted ("eta.WG9"); data cells are plain numbers.
std::string_view unquote(std::string_view s) {
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') return s.substr(1, s.size() - 2);
  return s;
}

bool equals_nan(std::string_view s) {
  if (!s.empty() && (s.front() == '-' || s.front() == '+')) s.remove_prefix(1);
  return s.size() == 3 && (s[0] == 'n' || s[0] == 'N') && (s[1] == 'a' || s[1] == 'A') &&
         (s[2] == 'n' || s[2] == 'N');
}

// Parses a whole cell as a double; false when it is not a number.
bool parse_number(std::string_view cell, double& value) {
  const char* first = cell.data();
  const char* last = cell.data() + cell.size();
  if (first != last && *first == '+') ++first;  // from_chars refuses a leading '+'
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec == std::errc::result_out_of_range) {
    // Over- or underflow: keep strtod's behaviour (+-inf or 0) rather than refusing a number.
    value = std::strtod(std::string(cell).c_str(), nullptr);
    return ptr == last;
  }
  return ec == std::errc() && ptr == last;
}

std::string quoted_cell(std::string_view cell) {
  constexpr std::size_t kMaxShown = 40;
  std::string s(cell.substr(0, kMaxShown));
  if (cell.size() > kMaxShown) s += "...";
  return "'" + s + "'";
}

void append_double(std::string& out, double v) {
  if (std::isnan(v)) {
    out += "nan";
    return;
  }
  char buf[32];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, ptr);
}

}  // namespace

CsvError::CsvError(std::string source, std::size_t line, std::size_t column,
                   const std::string& message)
    : std::runtime_error(compose_message(source, line, column, message)),
      source_(std::move(source)),
      line_(line),
      column_(column) {}

std::optional<std::size_t> TimeSeriesTable::find(std::string_view name) const {
  for (std::size_t i = 0; i < channels.size(); ++i) {
    if (channels[i] == name) return i;
  }
  return std::nullopt;
}

namespace {

// The CSV reader of both formats: with time_first, the project's format (a first column
// `time`, gaps in channels allowed); without, a table of named columns where every cell is a
// finite number (table.time stays empty).
TimeSeriesTable parse_table(std::string_view text, std::string_view source_name, bool time_first) {
  const std::string source(source_name);
  const std::string expected_header =
      time_first ? "expected a header row starting with 'time'" : "expected a header row of names";
  if (text.size() >= 3 && std::memcmp(text.data(), "\xEF\xBB\xBF", 3) == 0) text.remove_prefix(3);

  // Lines, without their '\n'.
  std::size_t pos = 0;
  auto next_line = [&](std::string_view& line) {
    if (pos >= text.size()) return false;
    const std::size_t end = text.find('\n', pos);
    const std::size_t stop = end == std::string_view::npos ? text.size() : end;
    line = text.substr(pos, stop - pos);
    pos = end == std::string_view::npos ? text.size() : end + 1;
    return true;
  };

  if (text.find_first_not_of(" \t\r\n") == std::string_view::npos) {
    throw CsvError(source, 0, 0, "empty file: " + expected_header);
  }
  std::string_view line;
  if (!next_line(line) || trim(line).empty()) {
    throw CsvError(source, 1, 0, "empty header row: " + expected_header);
  }

  TimeSeriesTable table;
  {
    std::size_t column = 0;
    std::unordered_set<std::string> seen;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      const std::string_view raw = line.substr(
          start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
      const std::string name(unquote(trim(raw)));
      ++column;
      if (column == 1 && time_first) {
        if (name != "time") {
          throw CsvError(source, 1, 1,
                         "missing time column: the first header cell is " + quoted_cell(name) +
                             ", expected 'time' (seconds)");
        }
      } else {
        if (name.empty()) throw CsvError(source, 1, column, "empty channel name in the header");
        // The rule validate_table applies, so that a parsed table is always a valid one.
        if (name.find_first_of(",\"\n\r") != std::string::npos || trim(name) != name) {
          throw CsvError(source, 1, column,
                         "channel name " + quoted_cell(name) +
                             " contains a quote, a carriage return or an edge blank inside "
                             "its quotes; a name is printable text without those");
        }
        if (name == "time" && time_first) {
          throw CsvError(source, 1, column,
                         "a second 'time' column; 'time' must appear once, first");
        }
        if (!seen.insert(name).second) {
          const auto first = std::find(table.channels.begin(), table.channels.end(), name);
          throw CsvError(source, 1, column,
                         "duplicate channel name " + quoted_cell(name) + " (also column " +
                             std::to_string(first - table.channels.begin() + (time_first ? 2 : 1)) +
                             ")");
        }
        table.channels.push_back(name);
      }
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
  }

  const std::size_t n_channels = table.channels.size();
  const std::size_t first_channel = time_first ? 2 : 1;  // the column of channels[0]
  const std::size_t n_columns = n_channels + first_channel - 1;
  const std::size_t expected_rows =
      static_cast<std::size_t>(std::count(text.begin() + pos, text.end(), '\n')) + 1;
  table.time.reserve(expected_rows);
  table.columns.resize(n_channels);
  for (auto& c : table.columns) c.reserve(expected_rows);
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  auto column_label = [&](std::size_t column) {
    return column < first_channel ? std::string("'time'")
                                  : quoted_cell(table.channels[column - first_channel]);
  };

  std::size_t line_number = 1;
  std::size_t first_blank_line = 0;  // a blank line is fine only if nothing follows it
  while (next_line(line)) {
    ++line_number;
    if (trim(line).empty()) {
      if (first_blank_line == 0) first_blank_line = line_number;
      continue;
    }
    if (first_blank_line != 0) {
      throw CsvError(source, first_blank_line, 0,
                     "blank line between data rows (rows continue on line " +
                         std::to_string(line_number) + ")");
    }
    std::size_t start = 0;
    std::size_t column = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      const std::size_t stop = comma == std::string_view::npos ? line.size() : comma;
      ++column;
      if (column > n_columns) {
        const std::size_t found =
            n_columns + 1 +
            static_cast<std::size_t>(std::count(line.begin() + stop, line.end(), ','));
        throw CsvError(source, line_number, column,
                       "ragged row: " + std::to_string(found) + " cells, the header has " +
                           std::to_string(n_columns));
      }
      const std::string_view cell = trim(line.substr(start, stop - start));
      double value = kNaN;
      if (!time_first && (cell.empty() || !parse_number(cell, value) || !std::isfinite(value))) {
        throw CsvError(source, line_number, column,
                       (cell.empty() ? std::string("empty cell") : "cell " + quoted_cell(cell)) +
                           " in " + column_label(column) +
                           " is not a finite number (every cell of this table must be one)");
      }
      if (!cell.empty() && !parse_number(cell, value)) {
        if (column > 1 && equals_nan(cell)) {
          value = kNaN;
        } else {
          throw CsvError(source, line_number, column,
                         "non-numeric cell " + quoted_cell(cell) + " in " + column_label(column));
        }
      }
      if (column < first_channel) {
        if (!std::isfinite(value)) {
          throw CsvError(source, line_number, 1,
                         "time cell " + quoted_cell(cell) +
                             " is not a finite number; every row needs a time [s]");
        }
        table.time.push_back(value);
      } else {
        table.columns[column - first_channel].push_back(value);
      }
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (column < n_columns) {
      throw CsvError(source, line_number, column + 1,
                     "ragged row: " + std::to_string(column) + " cells, the header has " +
                         std::to_string(n_columns) + " (missing " + column_label(column + 1) + ")");
    }
  }
  return table;
}

}  // namespace

TimeSeriesTable parse_csv(std::string_view text, std::string_view source_name) {
  return parse_table(text, source_name, true);
}

NumericTable parse_numeric_csv(std::string_view text, std::string_view source_name) {
  TimeSeriesTable t = parse_table(text, source_name, false);
  NumericTable out;
  out.columns = std::move(t.channels);
  out.values = std::move(t.columns);
  return out;
}

std::optional<std::size_t> NumericTable::find(std::string_view name) const {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return i;
  }
  return std::nullopt;
}

TimeSeriesTable read_csv(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw CsvError(file.string(), 0, 0, "cannot open the file for reading");
  std::string text;
  in.seekg(0, std::ios::end);
  const auto size = in.tellg();
  if (size > 0) {
    text.resize(static_cast<std::size_t>(size));
    in.seekg(0, std::ios::beg);
    in.read(text.data(), size);
  }
  if (!in) throw CsvError(file.string(), 0, 0, "read error");
  return parse_csv(text, file.string());
}

void validate_table(const TimeSeriesTable& table) {
  if (table.columns.size() != table.channels.size()) {
    throw std::invalid_argument("TimeSeriesTable: " + std::to_string(table.columns.size()) +
                                " columns for " + std::to_string(table.channels.size()) +
                                " channel names; they must match");
  }
  std::unordered_set<std::string_view> seen;
  for (std::size_t i = 0; i < table.channels.size(); ++i) {
    const std::string& name = table.channels[i];
    if (name.empty()) {
      throw std::invalid_argument("TimeSeriesTable: channel " + std::to_string(i) +
                                  " has an empty name");
    }
    if (name == "time") {
      throw std::invalid_argument("TimeSeriesTable: channel " + std::to_string(i) +
                                  " is called 'time', which is reserved for the time column");
    }
    if (name.find_first_of(",\"\n\r") != std::string::npos || trim(name) != name) {
      throw std::invalid_argument("TimeSeriesTable: channel name '" + name +
                                  "' contains a comma, quote, line break or edge blank");
    }
    if (!seen.insert(name).second) {
      throw std::invalid_argument("TimeSeriesTable: duplicate channel name '" + name + "'");
    }
    if (table.columns[i].size() != table.time.size()) {
      throw std::invalid_argument("TimeSeriesTable: channel '" + name + "' has " +
                                  std::to_string(table.columns[i].size()) + " samples, time has " +
                                  std::to_string(table.time.size()));
    }
  }
}

std::string format_csv(const TimeSeriesTable& table) {
  validate_table(table);
  std::string out;
  out.reserve(table.time.size() * (table.channels.size() + 1) * 12 + 64);
  out += "time";
  for (const auto& name : table.channels) {
    out += ',';
    out += name;
  }
  out += '\n';
  for (std::size_t r = 0; r < table.time.size(); ++r) {
    append_double(out, table.time[r]);
    for (const auto& column : table.columns) {
      out += ',';
      append_double(out, column[r]);
    }
    out += '\n';
  }
  return out;
}

void write_csv(const std::filesystem::path& file, const TimeSeriesTable& table) {
  const std::string text = format_csv(table);
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) throw CsvError(file.string(), 0, 0, "cannot open the file for writing");
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) throw CsvError(file.string(), 0, 0, "write error");
}

double uniform_step(const TimeSeriesTable& table, std::string_view source_name) {
  const std::string source(source_name);
  const std::size_t n = table.time.size();
  if (n < 2) {
    throw CsvError(source, 0, 1,
                   "uniform sampling needs at least 2 samples, the table has " + std::to_string(n));
  }
  const double dt = (table.time[n - 1] - table.time[0]) / static_cast<double>(n - 1);
  if (!(dt > 0.0)) {
    throw CsvError(source, 0, 1,
                   "time does not increase (first " + std::to_string(table.time[0]) + " s, last " +
                       std::to_string(table.time[n - 1]) + " s)");
  }
  const double tol = kUniformStepTolerance * dt;
  for (std::size_t i = 1; i < n; ++i) {
    const double step = table.time[i] - table.time[i - 1];
    if (std::abs(step - dt) > tol) {
      std::ostringstream msg;
      msg.precision(10);
      msg << "non-uniform sampling: time step " << step << " s from " << table.time[i - 1]
          << " s to " << table.time[i] << " s differs from the mean step " << dt
          << " s by more than " << kUniformStepTolerance << " relative";
      throw CsvError(source, i + 2, 1, msg.str());
    }
  }
  return dt;
}

}  // namespace basintwin::io
