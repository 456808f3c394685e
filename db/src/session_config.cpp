#include "relay/db/session_config.hpp"

namespace relay::db {

SessionOptions read_session_options(cli::JsonConfig& section, SessionOptions o) {
  o.connect_timeout = std::chrono::seconds(
      section.get_int("connect_timeout_s", static_cast<int>(o.connect_timeout.count()), 2, 600));
  o.keepalives_idle = std::chrono::seconds(
      section.get_int("keepalives_idle_s", static_cast<int>(o.keepalives_idle.count()), 1, 7200));
  o.keepalives_interval = std::chrono::seconds(section.get_int(
      "keepalives_interval_s", static_cast<int>(o.keepalives_interval.count()), 1, 600));
  o.keepalives_count = section.get_int("keepalives_count", o.keepalives_count, 1, 100);
  o.tcp_user_timeout = std::chrono::milliseconds(section.get_int(
      "tcp_user_timeout_ms", static_cast<int>(o.tcp_user_timeout.count()), 100, 600000));
  o.statement_timeout = std::chrono::milliseconds(section.get_int(
      "statement_timeout_ms", static_cast<int>(o.statement_timeout.count()), 0, 3600000));
  return o;
}

}  // namespace relay::db
