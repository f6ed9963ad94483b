// The project's CSV format: exact round trips and error messages that name the file, the
// line and the column of each kind of problem. No tolerances: a round trip must be exact.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "engine/io/csv.hpp"
#include "tests/testing/temp_dir.hpp"

namespace bio = basintwin::io;

namespace {

bio::TimeSeriesTable awkward_table() {
  bio::TimeSeriesTable t;
  t.channels = {"eta.WG9", "surge", "tension.ML1"};
  t.columns.resize(3);
  const double awkward[] = {std::numbers::pi,
                            -0.0,
                            1e-310 /* subnormal */,
                            1.0 / 3.0,
                            -2.5e300,
                            0.1 + 0.2,
                            std::numeric_limits<double>::max(),
                            std::numeric_limits<double>::min(),
                            123456789.123456789,
                            -7.0};
  for (int i = 0; i < 10; ++i) {
    t.time.push_back(i * 0.005);
    t.columns[0].push_back(awkward[i]);
    t.columns[1].push_back(std::sin(i * 0.37) * 1e-3);
    t.columns[2].push_back(i == 4 ? std::numeric_limits<double>::quiet_NaN() : 37.5 + i / 7.0);
  }
  return t;
}

// Expects parse_csv(text) to throw a CsvError at line/column whose message contains every
// fragment and the location "src.csv:LINE: column COL".
void expect_error(const std::string& text, std::size_t line, std::size_t column,
                  std::initializer_list<std::string> fragments) {
  try {
    bio::parse_csv(text, "src.csv");
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const bio::CsvError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.source(), "src.csv");
    EXPECT_EQ(e.line(), line) << what;
    EXPECT_EQ(e.column(), column) << what;
    std::string location = "src.csv";
    if (line > 0) location += ":" + std::to_string(line);
    if (column > 0) location += ": column " + std::to_string(column);
    EXPECT_NE(what.find(location), std::string::npos) << what;
    for (const auto& f : fragments) EXPECT_NE(what.find(f), std::string::npos) << what;
  }
}

}  // namespace

TEST(Csv, RoundTripIsBitExact) {
  const auto table = awkward_table();
  const auto back = bio::parse_csv(bio::format_csv(table), "mem");
  ASSERT_EQ(back.channels, table.channels);
  ASSERT_EQ(back.time.size(), table.time.size());
  for (std::size_t r = 0; r < table.time.size(); ++r) {
    EXPECT_EQ(back.time[r], table.time[r]);
    for (std::size_t c = 0; c < table.channels.size(); ++c) {
      const double a = back.columns[c][r], b = table.columns[c][r];
      if (std::isnan(b)) {
        EXPECT_TRUE(std::isnan(a)) << "row " << r << " column " << c;
      } else {
        EXPECT_EQ(a, b) << "row " << r << " column " << c;
        EXPECT_EQ(std::signbit(a), std::signbit(b)) << "row " << r << " column " << c;
      }
    }
  }
}

class CsvFile : public basintwin::testing::TempDirTest {};

TEST_F(CsvFile, WriteThenReadFromDisk) {
  const auto table = awkward_table();
  const auto file = temp_path() / "run.csv";
  bio::write_csv(file, table);
  const auto back = bio::read_csv(file);
  EXPECT_EQ(back.channels, table.channels);
  EXPECT_EQ(back.time, table.time);
  EXPECT_EQ(back.columns[1], table.columns[1]);
  ASSERT_TRUE(back.find("surge").has_value());
  EXPECT_EQ(*back.find("surge"), 1u);
  EXPECT_FALSE(back.find("sway").has_value());
}

TEST_F(CsvFile, MissingFileNamesTheFile) {
  const auto file = temp_path() / "absent.csv";
  try {
    bio::read_csv(file);
    FAIL() << "no error";
  } catch (const bio::CsvError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.csv"), std::string::npos) << e.what();
  }
}

TEST(Csv, AcceptsBlanksCrlfBomQuotesEmptyCellsAndNan) {
  const std::string text =
      "\xEF\xBB\xBF"
      "time, \"eta.WG1\" ,surge\r\n"
      " 0.0 , 1.5,\r\n"
      "+0.5,nan,-NaN\r\n"
      "1.0,2e-3,  3 \r\n"
      "\r\n\n";
  const auto t = bio::parse_csv(text, "x.csv");
  ASSERT_EQ(t.channels, (std::vector<std::string>{"eta.WG1", "surge"}));
  EXPECT_EQ(t.time, (std::vector<double>{0.0, 0.5, 1.0}));
  EXPECT_EQ(t.columns[0][0], 1.5);
  EXPECT_TRUE(std::isnan(t.columns[1][0]));
  EXPECT_TRUE(std::isnan(t.columns[0][1]));
  EXPECT_TRUE(std::isnan(t.columns[1][1]));
  EXPECT_EQ(t.columns[0][2], 2e-3);
  EXPECT_EQ(t.columns[1][2], 3.0);
}

TEST(Csv, HeaderOnlyIsAnEmptyTable) {
  const auto t = bio::parse_csv("time,a,b\n", "x.csv");
  EXPECT_EQ(t.channels.size(), 2u);
  EXPECT_EQ(t.size(), 0u);
}

TEST(Csv, EmptyFile) {
  expect_error("", 0, 0, {"empty file"});
  expect_error("  \n\n", 0, 0, {"empty file"});
}

TEST(Csv, MissingTimeColumn) {
  expect_error("t,eta.WG1\n0,1\n", 1, 1, {"missing time column", "'t'"});
  expect_error("eta.WG1,time\n0,1\n", 1, 1, {"missing time column", "'eta.WG1'"});
}

TEST(Csv, DuplicateChannel) {
  expect_error("time,surge,heave,surge\n0,1,2,3\n", 1, 4,
               {"duplicate channel", "'surge'", "column 2"});
  expect_error("time,surge,time\n", 1, 3, {"second 'time'"});
  expect_error("time,surge,,heave\n", 1, 3, {"empty channel name"});
}

// Found by fuzz/csv_fuzz (fuzz/regressions/csv/header-carriage-return.csv): a lone carriage
// return inside a header cell was kept in the name, giving a table validate_table refuses.
TEST(Csv, ChannelNamesFollowTheTableRules) {
  expect_error("time,eta\r1,b\n0,1,2\n", 1, 2, {"channel name", "carriage return"});
  expect_error("time,\"a\"\"b\"\n0,1\n", 1, 2, {"channel name"});
  expect_error("time,\" a\"\n0,1\n", 1, 2, {"edge blank"});
}

TEST(Csv, RaggedRows) {
  expect_error("time,a,b\n0,1,2\n0.1,1\n", 3, 3, {"ragged row", "2 cells", "header has 3", "'b'"});
  expect_error("time,a,b\n0,1,2\n0.1,1,2,3,4\n", 3, 4, {"ragged row", "5 cells", "header has 3"});
}

TEST(Csv, NonNumericCell) {
  expect_error("time,a,b\n0,1,2\n0.1,1,2x\n", 3, 3, {"non-numeric", "'2x'", "'b'"});
  expect_error("time,a,b\n0,1,2\n0.1,1 2,3\n", 3, 2, {"non-numeric", "'1 2'", "'a'"});
  expect_error("time,a\nzero,1\n", 2, 1, {"non-numeric", "'zero'", "'time'"});
}

TEST(Csv, TimeMustBeFinite) {
  expect_error("time,a\n0,1\n,2\n", 3, 1, {"time cell", "finite"});
  expect_error("time,a\n0,1\nnan,2\n", 3, 1, {"finite"});
}

TEST(Csv, BlankLineBetweenRows) {
  expect_error("time,a\n0,1\n\n0.1,2\n", 3, 0, {"blank line", "line 4"});
}

TEST(Csv, UniformStep) {
  bio::TimeSeriesTable t;
  for (int i = 0; i < 101; ++i) t.time.push_back(10.0 + i * 0.005);
  EXPECT_DOUBLE_EQ(bio::uniform_step(t, "u.csv"), 0.005);
  t.time[57] += 1e-5;  // 0.2 % of dt: a broken step
  try {
    bio::uniform_step(t, "u.csv");
    FAIL() << "no error";
  } catch (const bio::CsvError& e) {
    EXPECT_EQ(e.line(), 57u + 2u) << e.what();  // sample 57 is on line 59
    EXPECT_NE(std::string(e.what()).find("u.csv:59: column 1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("non-uniform"), std::string::npos) << e.what();
  }
  t.time.resize(1);
  EXPECT_THROW(bio::uniform_step(t, "u.csv"), bio::CsvError);
}

TEST(Csv, WriteRejectsInconsistentTables) {
  auto t = awkward_table();
  t.columns[1].pop_back();
  EXPECT_THROW(bio::format_csv(t), std::invalid_argument);
  t = awkward_table();
  t.channels[2] = "surge";
  EXPECT_THROW(bio::format_csv(t), std::invalid_argument);
  t = awkward_table();
  t.channels[0] = "a,b";
  EXPECT_THROW(bio::format_csv(t), std::invalid_argument);
}

TEST(Csv, ParsesALargeFile) {
  // 60 s at 200 Hz, 30 channels: the size of one basin record. Correctness only here; the
  // speed is measured by bench/analysis_bench.cpp.
  bio::TimeSeriesTable t;
  for (int c = 0; c < 30; ++c) t.channels.push_back("ch" + std::to_string(c));
  t.columns.resize(30);
  for (int i = 0; i < 12000; ++i) {
    t.time.push_back(i / 200.0);
    for (int c = 0; c < 30; ++c) t.columns[c].push_back(std::sin(0.01 * i * (c + 1)));
  }
  const auto back = bio::parse_csv(bio::format_csv(t), "big.csv");
  EXPECT_EQ(back.time, t.time);
  EXPECT_EQ(back.columns[29], t.columns[29]);
  EXPECT_NEAR(bio::uniform_step(back, "big.csv"), 0.005, 1e-15);
}

// The table without a time column (a wave components file): same structure rules, every cell
// a finite number.
TEST(NumericCsv, ReadsNamedColumnsAndRefusesGaps) {
  const auto t = bio::parse_numeric_csv(
      "\xEF\xBB\xBF"
      "frequency_hz, \"amplitude\"\r\n0.5, 0.02\r\n0.75,1e-3\n\n",
      "c.csv");
  ASSERT_EQ(t.columns, (std::vector<std::string>{"frequency_hz", "amplitude"}));
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.values[0][1], 0.75);
  EXPECT_EQ(t.values[1][1], 1e-3);
  EXPECT_EQ(t.find("amplitude"), 1u);
  EXPECT_EQ(t.find("time"), std::nullopt);
  auto message = [](const std::string& text) {
    try {
      bio::parse_numeric_csv(text, "c.csv");
    } catch (const bio::CsvError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message("a,b\n1,nan\n"),
            "c.csv:2: column 2: cell 'nan' in 'b' is not a finite number (every cell of this "
            "table must be one)");
  EXPECT_EQ(message("a,b\n1,\n"),
            "c.csv:2: column 2: empty cell in 'b' is not a finite number (every cell of this "
            "table must be one)");
  EXPECT_EQ(message("a,b\n1,2,3\n"), "c.csv:2: column 3: ragged row: 3 cells, the header has 2");
  EXPECT_EQ(message("a,a\n1,2\n"), "c.csv:1: column 2: duplicate channel name 'a' (also column 1)");
  EXPECT_EQ(message("a,b\n1,2\n\n3,4\n"),
            "c.csv:3: blank line between data rows (rows continue on line 4)");
  EXPECT_EQ(message(""), "c.csv: empty file: expected a header row of names");
}
