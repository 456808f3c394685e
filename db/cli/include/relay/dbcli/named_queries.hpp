#pragma once

#include <string>
#include <vector>

namespace relay::dbcli {

// A history query defined in the schema (003_history_queries.sql) and the flags it takes.
struct NamedQuery {
  std::string name;
  std::string description;
  std::string sql;                 // parameters $1.. in the order of `flags`
  std::vector<std::string> flags;  // e.g. {"robot", "from", "to"}
};

const std::vector<NamedQuery>& named_queries();
const NamedQuery* find_named_query(const std::string& name);

}  // namespace relay::dbcli
