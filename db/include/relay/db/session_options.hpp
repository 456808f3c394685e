#pragma once

#include <chrono>
#include <string>
#include <utility>
#include <vector>

namespace relay::db {

// How a long-running daemon's session behaves on a real network. Without these a silently
// dropped link leaves a query waiting until the kernel gives up on the socket (minutes); with
// them every wait ends within a bound the caller chose. libpq applies the TCP ones only to TCP
// connections, so a Unix-socket session is unaffected. A value the DSN sets itself wins.
struct SessionOptions {
  std::chrono::seconds connect_timeout{3};  // libpq counts whole seconds, at least 2
  std::chrono::seconds keepalives_idle{2};
  std::chrono::seconds keepalives_interval{1};
  int keepalives_count = 3;
  std::chrono::milliseconds tcp_user_timeout{3000};  // unacknowledged data this long: link dead
  // The session's statement_timeout (0 leaves the server's). Set after connecting through
  // set_config() as a parameter, so it composes with whatever `options` the DSN carries.
  std::chrono::milliseconds statement_timeout{2000};
  std::string application_name;  // shown in pg_stat_activity; empty leaves libpq's
};

// The libpq keywords and values `options` stands for, leaving out those `dsn` sets itself.
// Throws std::invalid_argument for values libpq would misread (negative, connect_timeout < 2).
std::vector<std::pair<std::string, std::string>> session_keywords(const SessionOptions& options,
                                                                  const std::string& dsn);

}  // namespace relay::db
