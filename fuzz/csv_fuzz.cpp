// Fuzz target: the CSV reader used for uploads and for `decompose` (engine/io/csv.hpp).
// Properties: any input either parses or throws CsvError (never another exception, never a
// crash); a parsed table passes validate_table; formatting it and parsing the text again gives
// the same table (names and every sample, bit for bit, NaN as NaN).
#include <cmath>
#include <cstdint>
#include <string_view>

#include "engine/io/csv.hpp"
#include "fuzz/fuzz_support.hpp"

namespace bio = basintwin::io;
using basintwin::fuzz::require;

namespace {

bool same_sample(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

void require_same(const bio::TimeSeriesTable& a, const bio::TimeSeriesTable& b) {
  require(a.channels == b.channels, "channel names change in a format/parse round trip");
  require(a.time.size() == b.time.size(), "row count changes in a round trip");
  for (std::size_t i = 0; i < a.time.size(); ++i) {
    require(same_sample(a.time[i], b.time[i]), "a time value changes in a round trip");
  }
  require(a.columns.size() == b.columns.size(), "column count changes in a round trip");
  for (std::size_t c = 0; c < a.columns.size(); ++c) {
    require(a.columns[c].size() == b.columns[c].size(), "a column's length changes");
    for (std::size_t i = 0; i < a.columns[c].size(); ++i) {
      require(same_sample(a.columns[c][i], b.columns[c][i]), "a sample changes in a round trip");
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  bio::TimeSeriesTable table;
  try {
    table = bio::parse_csv(text, "fuzz.csv");
  } catch (const bio::CsvError&) {
    return 0;
  }
  try {
    bio::validate_table(table);
  } catch (const std::exception& e) {
    basintwin::fuzz::fail(std::string("parse_csv accepted a table validate_table refuses: ") +
                          e.what());
  }
  const std::string formatted = bio::format_csv(table);
  bio::TimeSeriesTable again;
  try {
    again = bio::parse_csv(formatted, "formatted.csv");
  } catch (const std::exception& e) {
    basintwin::fuzz::fail(std::string("format_csv wrote text parse_csv refuses: ") + e.what());
  }
  require_same(table, again);
  return 0;
}
