#pragma once

// What `relay-db bench history` measured, and how it is shown: the console tables, the CSV (one
// row per measurement), the bar charts (relay/report) and summary.json.

#include <cstdint>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "history_loader.hpp"
#include "history_queries.hpp"

namespace relay::dbcli::history {

// Real time of one robot's laser.
inline constexpr double kRobotScansPerS = 40.0;
// Targets: ingest for 100 robots in real time, and the analyst's questions interactive.
inline constexpr double kTargetIngestScansPerS = 100 * kRobotScansPerS;
inline constexpr double kTargetOneHourMs = 50.0;
inline constexpr double kTargetOneMinuteMs = 5.0;

struct TableSize {
  std::string table;
  std::int64_t rows = 0;
  std::int64_t table_bytes = 0;  // heap, TOAST, free-space and visibility maps
  std::int64_t index_bytes = 0;
  std::int64_t total_bytes() const { return table_bytes + index_bytes; }
};

// Bytes per scan of a sample of scans from one generator, stored alone.
struct ScanSample {
  std::string generator;
  std::string storage;  // "laser_scan_data" or "laser_point_data (paper rows)"
  std::int64_t scans = 0;
  double table_bytes_per_scan = 0;
  double index_bytes_per_scan = 0;
  double ranges_bytes = 0;  // the stored (compressed) ranges_packed datum, on average
  double bytes_per_scan() const { return table_bytes_per_scan + index_bytes_per_scan; }
};

struct HistoryReport {
  int robots = 0;
  double hours = 0;
  int connections = 0;
  int runs = 0;
  std::string server;
  std::int64_t scans_generated = 0;  // per load (every method loads the same)
  std::int64_t scans_in_database = 0;
  std::vector<LoadResult> loads;
  double vacuum_seconds = 0;
  std::vector<TableSize> sizes;
  double ranges_bytes_per_scan = 0;  // stored ranges_packed datum of the loaded scans, on average
  std::vector<ScanSample> samples;
  std::vector<QueryTiming> queries;
  std::vector<QuerySpan> spans;
  bool commands_loaded = false;
  std::string commands_note;
  std::string free_space_note;

  double robot_hours() const { return robots * hours; }
  double bytes_per_scan() const;
  const LoadResult* best_load() const;
  const LoadResult* load(const std::string& method) const;
};

double scans_per_s(const LoadResult& load);

// Prints the tables and the targets, writes history_bench.csv, ingest.png, queries.png,
// bytes_per_scan.png and summary.json into `out_dir`.
void write_report(const HistoryReport& report, const std::filesystem::path& out_dir,
                  std::ostream& console);

}  // namespace relay::dbcli::history
