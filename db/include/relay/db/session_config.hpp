#pragma once

#include "relay/cli/json_config.hpp"
#include "relay/db/session_options.hpp"

namespace relay::db {

// A daemon's "database" config section (README: "database" keys): connect_timeout_s,
// keepalives_idle_s, keepalives_interval_s, keepalives_count, tcp_user_timeout_ms,
// statement_timeout_ms. Values out of range are cli::UsageError naming the key; the caller
// reads its own keys from the same section and then calls finish().
SessionOptions read_session_options(cli::JsonConfig& section, SessionOptions defaults = {});

}  // namespace relay::db
