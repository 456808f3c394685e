#pragma once

// The three ways `relay-db bench history` stores the same synthetic history: the product's text
// COPY (db::CopyWriter), its binary COPY (db::BinaryCopyWriter), and psql's \copy of text files,
// each over C connections in parallel, timed only while rows travel (generation is not timed).

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "history_generator.hpp"
#include "relay/db/connection.hpp"

namespace relay::dbcli::history {

enum class LoadMethod { kTextCopy, kBinaryCopy, kPsqlCopy };
std::string method_name(LoadMethod method);  // "copy-text", "copy-binary", "psql-copy"

// The tables a chunk goes into, in the order they are written (acks after their commands).
inline constexpr std::array<const char*, 7> kLoadedTables = {
    "laser_scan_data", "odometry", "motor_feedback", "detections",
    "robot_events",    "commands", "command_acks"};

// One chunk, one transaction, one COPY per table.
void copy_text(db::Connection& conn, const HistoryChunk& chunk);
void copy_binary(db::Connection& conn, const HistoryChunk& chunk);
// Scans only (for the size samples), binary COPY, one transaction.
void copy_scans_binary(db::Connection& conn, const std::vector<ScanRow>& scans);
// The paper's per-point rows of these scans (laser_point_data), binary COPY.
void copy_points_binary(db::Connection& conn, const std::vector<ScanRow>& scans,
                        const std::vector<std::vector<std::int32_t>>& ranges);

// Writes the chunk as COPY text files plus a psql script that loads them in one transaction;
// returns the script.
std::filesystem::path write_psql_job(const HistoryChunk& chunk, const std::filesystem::path& dir);
// Runs psql on the script, the DSN taken from $RELAY_BENCH_DSN (never on the command line, so
// no password shows in ps). Throws with psql's output when it fails.
void run_psql_job(const std::filesystem::path& script);

struct LoadPlan {
  std::vector<RobotHistory> robots;
  std::int64_t duration_us = 0;
  std::int64_t chunk_us = 300LL * 1000000;
  int connections = 1;
  // Commands and acks only in chunks starting at or after this (the ack trigger refuses acks
  // received more than 30 days before they are stored).
  std::int64_t commands_from_us = 0;
  std::string dsn;
  std::filesystem::path work_dir;  // psql's files
};

struct LoadResult {
  std::string method;
  double copy_seconds = 0;      // wall time while rows travel, summed over rounds
  double generate_seconds = 0;  // wall time making (and for psql writing) the rows
  std::int64_t scans = 0;
  std::array<std::int64_t, kLoadedTables.size()> rows{};  // per kLoadedTables entry
  std::int64_t total_rows() const;
};

// Loads the whole plan. Robots are split across the connections (robot i on connection
// i mod C); in each round every connection first makes its next chunk, then all of them store
// theirs at once, and only that second phase is timed.
LoadResult load_history(LoadMethod method, const LoadPlan& plan);

// Tables registered in history_tables that load_history does not write itself: rows the
// database derives from the loaded ones (the per-second scan rollup of 012) and the paper's
// per-point table.
std::vector<std::string> other_history_tables(db::Connection& conn);
// Empties every table load_history writes and every other history table with them.
void truncate_loaded_tables(db::Connection& conn);

}  // namespace relay::dbcli::history
