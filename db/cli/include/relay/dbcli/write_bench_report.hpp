#pragma once

#include <string>
#include <vector>

#include "relay/summary_stats.hpp"

// What `relay-db bench writes` says about its figures: the table, the lines under it and the
// chart's bars, apart from the measuring so that the claims can be tested without a server.
namespace relay::dbcli {

// The paper's Table 7: its method 2, measured on SQL Server across a network in 2018.
inline constexpr double kPaperMethod2MeanS = 1.160;

// What the compact methods (WriteMethod::stores_array_row) store of a transmission and what
// they leave out of the paper's table.
inline constexpr const char* kCompactFormStores =
    "one laser_scans row per scan: the ranges as one integer[], the scan's sensor time and host "
    "time once";
inline constexpr const char* kCompactFormLeavesOut =
    "the per-point \"timestamp\" and \"time\" columns of the paper's table (and the step, "
    "implied by start_step..end_step)";

struct MethodFigures {
  std::string name;
  // True for one laser_points row per point with its timestamp and time: the paper's table.
  bool paper_rows = true;
  // Not one of the benchmark's own libpq methods (psql's \copy): shown, never named best.
  bool reference = false;
  SummaryStats stats;  // seconds per transmission
};

struct ChartBar {
  std::string label;
  double median_ms = 0.0;
  double stddev_ms = 0.0;
};

struct WriteBenchReport {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;  // one per method, in run order
  std::vector<std::string> lines;              // printed under the table
  std::vector<ChartBar> bars;                  // the methods', then the paper's method 2
  std::string chart_title;
};

// `rows_per_transmission` and `transmissions` as run; `server` e.g. "PostgreSQL 16.2 via Unix
// socket /tmp", for the note that says why the paper's figure is no speed-up of ours.
WriteBenchReport write_bench_report(const std::vector<MethodFigures>& runs,
                                    int rows_per_transmission, int transmissions,
                                    const std::string& synchronous_commit,
                                    const std::string& server);

}  // namespace relay::dbcli
