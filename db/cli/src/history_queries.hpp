#pragma once

// The named history queries (relay-db query) timed as an analyst runs them over the loaded
// history: the registry's SQL with its flags filled by name, median of several runs after a
// warm-up, and the server's EXPLAIN (ANALYZE, BUFFERS) kept for each.

#include <filesystem>
#include <string>
#include <vector>

#include "relay/db/connection.hpp"
#include "relay/command.hpp"

namespace relay::dbcli::history {

struct QuerySpan {
  std::string name;  // "1min", "1h", "all"
  TimePoint from{}, to{};
  std::string note;  // e.g. "less than 1 h loaded: the whole range"
};

struct QueryTiming {
  std::string query;
  std::string span;
  bool ok = false;
  bool time_bounded = true;  // false: no from/to/at flag, so every span reads all of the robot
  std::string note;          // why it was not timed, or what its span means for it
  double median_ms = 0, min_ms = 0, max_ms = 0;
  int rows = 0;
  std::filesystem::path explain_file;
};

// Times every named query over every span on `conn`. Flags are filled by name: robot ->
// `robot_id`, from/to -> the span, at -> the span's middle, within -> 500 mm, window -> 2000 ms;
// a query with a flag of another name is reported, not run.
std::vector<QueryTiming> time_named_queries(db::Connection& conn, std::int32_t robot_id,
                                            const std::vector<QuerySpan>& spans, int runs,
                                            const std::filesystem::path& explain_dir);

}  // namespace relay::dbcli::history
