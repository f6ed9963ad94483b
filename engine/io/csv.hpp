// Time-series tables and the project's CSV format (docs/conventions.md): a header row, the
// first column `time` [s], then one column per channel; one row per sample.
//
// Reading is strict about structure and lenient about missing data: an empty cell or "nan"
// reads as NaN (measured records have gaps), but a missing `time` column, a ragged row, a
// non-numeric cell, a duplicate channel name or an empty file is a CsvError whose message
// names the file, the line and the column. Writing uses the shortest representation that
// reads back to the same double (std::to_chars), so a write/read round trip is exact.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace basintwin::io {

// A uniformly or non-uniformly sampled table: time plus named channels of equal length.
struct TimeSeriesTable {
  std::vector<double> time;           // sample times [s]
  std::vector<std::string> channels;  // names, e.g. "eta.WG9"
  std::vector<std::vector<double>>
      columns;  // columns[i] belongs to channels[i], same length as time

  // Index of the channel called name, or std::nullopt.
  std::optional<std::size_t> find(std::string_view name) const;
  // Number of samples (rows).
  std::size_t size() const { return time.size(); }
};

// A problem in a CSV file. what() reads "SOURCE:LINE: column C (NAME): problem", with the
// parts that do not apply left out; the parts are also available separately.
class CsvError : public std::runtime_error {
 public:
  CsvError(std::string source, std::size_t line, std::size_t column, const std::string& message);

  const std::string& source() const { return source_; }
  std::size_t line() const { return line_; }      // 1-based line, 0 when not about a line
  std::size_t column() const { return column_; }  // 1-based column, 0 when not about a column

 private:
  std::string source_;
  std::size_t line_;
  std::size_t column_;
};

// Reads the project's CSV format. Cells may be surrounded by blanks; a UTF-8 byte-order mark,
// CRLF line ends and trailing blank lines are accepted; a blank line between rows is not (it
// would shift every later line number). Empty cells and "nan" (any case) in channel columns
// read as NaN; every time cell must be a finite number. Throws CsvError.
TimeSeriesTable read_csv(const std::filesystem::path& file);
// The same, from text in memory; source_name stands for the file in messages.
TimeSeriesTable parse_csv(std::string_view text, std::string_view source_name);

// A table of named numeric columns without a time column (e.g. a list of wave components:
// frequency_hz, amplitude, ...): values[i] is the column columns[i], one entry per row.
struct NumericTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> values;

  std::optional<std::size_t> find(std::string_view name) const;
  std::size_t rows() const { return values.empty() ? 0 : values.front().size(); }
};

// Reads such a table with the rules of parse_csv (header of names, quotes, BOM, CRLF, ragged
// rows and blank lines between rows refused), except that there is no time column and every
// cell must be a finite number (no gaps). Throws CsvError naming the line and the column.
NumericTable parse_numeric_csv(std::string_view text, std::string_view source_name);

// Writes the table, header first, every value with round-trip precision (NaN as "nan").
// Throws std::invalid_argument for an inconsistent table (column count or length, duplicate
// or unwritable channel names) and CsvError when the file cannot be written.
void write_csv(const std::filesystem::path& file, const TimeSeriesTable& table);
std::string format_csv(const TimeSeriesTable& table);

// Relative tolerance on each time step of a uniformly sampled table [-].
inline constexpr double kUniformStepTolerance = 1e-6;

// Uniform sampling check: returns the sampling interval dt [s] (the mean step), or throws
// CsvError naming the line where a step differs from dt by more than kUniformStepTolerance * dt
// (lines counted as in a file read by read_csv: header on line 1, sample i on line i + 2).
// Fewer than two samples or non-increasing time are errors too.
double uniform_step(const TimeSeriesTable& table, std::string_view source_name);

// Throws std::invalid_argument unless the table is consistent: as many columns as channel
// names, every column as long as time, channel names unique and non-empty, none called "time".
void validate_table(const TimeSeriesTable& table);

}  // namespace basintwin::io
