#include "relay/db/session_options.hpp"

#include <map>
#include <stdexcept>

#include "relay/db/dsn.hpp"

namespace relay::db {

std::vector<std::pair<std::string, std::string>> session_keywords(const SessionOptions& options,
                                                                  const std::string& dsn) {
  if (options.connect_timeout.count() < 2) {
    throw std::invalid_argument("connect_timeout must be at least 2 s (libpq rounds lower up)");
  }
  if (options.keepalives_idle.count() < 1 || options.keepalives_interval.count() < 1 ||
      options.keepalives_count < 1) {
    throw std::invalid_argument("TCP keepalive idle, interval and count must be positive");
  }
  if (options.tcp_user_timeout.count() < 1) {
    throw std::invalid_argument("tcp_user_timeout must be positive");
  }
  if (options.statement_timeout.count() < 0) {
    throw std::invalid_argument("statement_timeout must not be negative");
  }
  std::vector<std::pair<std::string, std::string>> wanted{
      {"connect_timeout", std::to_string(options.connect_timeout.count())},
      {"keepalives", "1"},
      {"keepalives_idle", std::to_string(options.keepalives_idle.count())},
      {"keepalives_interval", std::to_string(options.keepalives_interval.count())},
      {"keepalives_count", std::to_string(options.keepalives_count)},
      {"tcp_user_timeout", std::to_string(options.tcp_user_timeout.count())},
  };
  if (!options.application_name.empty()) {
    wanted.emplace_back("application_name", options.application_name);
  }
  const std::map<std::string, std::string> given = dsn_keywords(dsn);
  std::vector<std::pair<std::string, std::string>> out;
  for (auto& kv : wanted) {
    if (given.count(kv.first) == 0) out.push_back(std::move(kv));
  }
  return out;
}

}  // namespace relay::db
