#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "relay/db/connection.hpp"
#include "relay/db/copy_writer.hpp"

namespace relay::db {

// A COPY that a retry may send again. The rows go into a session temp table shaped like the
// target, then into the target with ON CONFLICT DO NOTHING: rows that an earlier attempt stored
// (its commit went through, the reply was lost) are skipped instead of failing the whole batch
// on the primary key. Runs inside the caller's transaction, at whose end the staging table
// empties itself. Table and column names are the program's own identifiers, never data.
class StagedCopy {
 public:
  // The staging table's DDL, run once per session before the first StagedCopy into it.
  static std::string create_staging_sql(std::string_view table, std::string_view staging);

  // `columns` is the column list, e.g. "robot_id, \"time\", x_m", with `column_count` names.
  // `keep_where`, when given, is a condition on the staged row (aliased `staged`) that it must
  // meet to be moved: for a partitioned target, whose unique keys all hold the partition key,
  // it is where a key without it (robot, seq) is kept unique.
  StagedCopy(Connection& conn, std::string_view table, std::string_view staging,
             std::string_view columns, int column_count, std::string_view keep_where = {});
  StagedCopy(const StagedCopy&) = delete;
  StagedCopy& operator=(const StagedCopy&) = delete;

  // The rows, written as to any CopyWriter.
  CopyWriter& rows() { return copy_; }
  // Ends the COPY and moves the staged rows into the target; returns how many were new.
  std::int64_t finish();

 private:
  Connection& conn_;
  std::string merge_sql_;
  CopyWriter copy_;
};

}  // namespace relay::db
