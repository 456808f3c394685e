#pragma once

#include <optional>
#include <string>

namespace relay::db {

// The DSN a tool uses: --db, else $RELAY_DB, else the embedded cluster started by
// `deploy/pg-local start` (its metadata directory is $RELAY_PG_DIR or the build's default).
// Throws std::runtime_error telling the user the three ways when none is available.
std::string resolve_dsn(const std::optional<std::string>& from_flag);

// The DSN with any password removed, safe for logs and error messages. A DSN libpq cannot
// parse is shown as "<unparseable DSN>" rather than echoed, since it may hold a password.
std::string redact_dsn(const std::string& dsn);

}  // namespace relay::db
