#include "relay/db/staged_copy.hpp"

namespace relay::db {

std::string StagedCopy::create_staging_sql(std::string_view table, std::string_view staging) {
  return "CREATE TEMP TABLE IF NOT EXISTS " + std::string(staging) + " (LIKE " +
         std::string(table) + " INCLUDING DEFAULTS) ON COMMIT DELETE ROWS";
}

StagedCopy::StagedCopy(Connection& conn, std::string_view table, std::string_view staging,
                       std::string_view columns, int column_count, std::string_view keep_where)
    : conn_(conn),
      merge_sql_("INSERT INTO " + std::string(table) + " (" + std::string(columns) + ") SELECT " +
                 std::string(columns) + " FROM " + std::string(staging) + " AS staged" +
                 (keep_where.empty() ? std::string() : " WHERE " + std::string(keep_where)) +
                 " ON CONFLICT DO NOTHING"),
      copy_(conn, "COPY " + std::string(staging) + " (" + std::string(columns) + ") FROM STDIN",
            column_count) {}

std::int64_t StagedCopy::finish() {
  copy_.finish();
  return conn_.exec(merge_sql_).affected_rows();
}

}  // namespace relay::db
