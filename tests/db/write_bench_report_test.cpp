// What relay-db bench writes claims about its figures: the best method stores the paper's rows,
// the compact form is reported apart with what it leaves out, and the paper's figure is never
// called a speed-up.
#include "relay/dbcli/write_bench_report.hpp"

#include <gtest/gtest.h>

#include <algorithm>

namespace relay::dbcli {
namespace {

MethodFigures method(const std::string& name, double median_s, bool paper_rows = true,
                     bool reference = false) {
  MethodFigures m;
  m.name = name;
  m.paper_rows = paper_rows;
  m.reference = reference;
  m.stats.count = 3;
  m.stats.mean = median_s;
  m.stats.median = median_s;
  m.stats.p90 = median_s;
  m.stats.min = median_s;
  return m;
}

std::string line_starting(const WriteBenchReport& r, const std::string& start) {
  for (const std::string& line : r.lines) {
    if (line.rfind(start, 0) == 0) return line;
  }
  return "";
}

std::size_t column(const WriteBenchReport& r, const std::string& name) {
  return static_cast<std::size_t>(std::find(r.header.begin(), r.header.end(), name) -
                                  r.header.begin());
}

// Runs where a compact method and psql are faster than every paper-row method of ours.
std::vector<MethodFigures> typical_run() {
  return {method("paper2", 0.400),
          method("copy", 0.004),
          method("copy-binary", 0.002),
          method("array-row", 0.001, false),
          method("copy-binary-array", 0.0005, false),
          method("psql-copy", 0.0015, true, true)};
}

TEST(WriteBenchReport, BestMethodIsTheFastestThatStoresThePapersRows) {
  const WriteBenchReport r = write_bench_report(typical_run(), 1081, 3, "on", "PostgreSQL 16.2");
  const std::string best = line_starting(r, "best method");
  EXPECT_EQ(best.rfind("best method (stores the paper's rows: one per point with its timestamp "
                       "and time): copy-binary, median 2.000 ms per 1081-row transmission",
                       0),
            0u)
      << best;
  EXPECT_EQ(best.find("array-row"), std::string::npos) << best;
  EXPECT_EQ(best.find("psql"), std::string::npos) << best;
}

TEST(WriteBenchReport, CompactFormIsReportedApartWithWhatItLeavesOut) {
  const WriteBenchReport r = write_bench_report(typical_run(), 1081, 3, "on", "PostgreSQL 16.2");
  const std::string compact = line_starting(r, "the compact form");
  EXPECT_NE(compact.find("one laser_scans row per scan"), std::string::npos) << compact;
  EXPECT_NE(compact.find("it leaves out the per-point \"timestamp\" and \"time\" columns"),
            std::string::npos)
      << compact;
  EXPECT_NE(compact.find("array-row median 1.000 ms (0.50 x copy-binary)"), std::string::npos)
      << compact;
  EXPECT_NE(compact.find("copy-binary-array median 0.500 ms (0.25 x copy-binary)"),
            std::string::npos)
      << compact;
  // In the table: what each method stores.
  const std::size_t stores = column(r, "stores");
  ASSERT_LT(stores, r.header.size());
  EXPECT_EQ(r.rows[3][0], "array-row");
  EXPECT_EQ(r.rows[3][stores], "compact");
  EXPECT_EQ(r.rows[2][stores], "paper-rows");
  EXPECT_EQ(r.rows[5][stores], "paper-rows");  // psql's \copy stores the paper's rows too
}

TEST(WriteBenchReport, PaperFigureIsLabelledForWhatItIsAndMethodsCompareWithinTheRun) {
  const WriteBenchReport r = write_bench_report(typical_run(), 1081, 3, "on", "PostgreSQL 16.2");
  EXPECT_EQ(std::find(r.header.begin(), r.header.end(), "vs_paper_method2"), r.header.end());
  const std::size_t paper = column(r, "paper_time_over_ours");
  const std::size_t within = column(r, "median_over_best_paper_rows");
  ASSERT_LT(paper, r.header.size());
  ASSERT_LT(within, r.header.size());
  EXPECT_EQ(r.rows[0][paper], "2.9");  // 1.160 s over paper2's 0.400 s: a quotient, no "x"
  EXPECT_EQ(r.rows[0][within], "200.00");
  EXPECT_EQ(r.rows[2][within], "1.00");
  EXPECT_EQ(r.rows[4][within], "0.25");
  const std::string note = line_starting(r, "paper_time_over_ours:");
  EXPECT_NE(note.find("SQL Server across a network, 2018"), std::string::npos) << note;
  EXPECT_NE(note.find("PostgreSQL 16.2"), std::string::npos) << note;
  EXPECT_NE(note.find("different hardware, network and server: not a speed-up"), std::string::npos)
      << note;
  for (const std::string& line : r.lines) {
    EXPECT_EQ(line.find("speed-up over"), std::string::npos) << line;
  }
}

TEST(WriteBenchReport, ChartMarksTheCompactFormAndThePapersConditions) {
  const WriteBenchReport r = write_bench_report(typical_run(), 1081, 3, "off", "PostgreSQL 16.2");
  ASSERT_EQ(r.bars.size(), 7u);
  EXPECT_EQ(r.bars[2].label, "copy-binary");
  EXPECT_DOUBLE_EQ(r.bars[2].median_ms, 2.0);
  EXPECT_EQ(r.bars[3].label, "array-row (compact: 1 row/scan, no point times)");
  EXPECT_EQ(r.bars[4].label, "copy-binary-array (compact: 1 row/scan, no point times)");
  EXPECT_EQ(r.bars.back().label, "paper method 2 (2018, SQL Server over a network)");
  EXPECT_DOUBLE_EQ(r.bars.back().median_ms, 1160.0);
  EXPECT_EQ(r.chart_title,
            "Storing one 1081-row transmission (median of 3, synchronous_commit=off)");
}

TEST(WriteBenchReport, OnlyCompactMethodsRunNamesNoBestMethod) {
  const WriteBenchReport r =
      write_bench_report({method("array-row", 0.001, false)}, 60, 2, "on", "PostgreSQL 16.2");
  EXPECT_EQ(line_starting(r, "best method"),
            "best method: none of the methods run stores the paper's rows (one per point with "
            "its timestamp and time)");
  EXPECT_EQ(r.rows[0][column(r, "median_over_best_paper_rows")], "");
  EXPECT_NE(line_starting(r, "the compact form").find("array-row median 1.000 ms"),
            std::string::npos);
}

}  // namespace
}  // namespace relay::dbcli
