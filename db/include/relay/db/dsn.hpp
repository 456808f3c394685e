#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>

namespace relay::db {

// Which login of the embedded cluster a tool uses when it is given no DSN. Only migrations and
// provisioning connect as the owner; everything else uses the least-privileged login of its
// kind, which `deploy/pg-local logins` provisions.
enum class LoginKind { kOwner, kHost, kRobot, kAnalyst, kOperator };

// The DSN a tool uses: --db, else $RELAY_DB, else the embedded cluster started by
// `deploy/pg-local start` (its metadata directory is $RELAY_PG_DIR or the build's default):
// `dsn` for the owner, `dsn-host`, `dsn-robot-<robot_id>`, `dsn-analyst`, `dsn-operator` for
// the others. Throws std::runtime_error saying what to run when none is available.
std::string resolve_dsn(const std::optional<std::string>& from_flag,
                        LoginKind kind = LoginKind::kOwner, std::int32_t robot_id = 0);

// The DSN with any password removed, safe for logs and error messages. A DSN libpq cannot
// parse is shown as "<unparseable DSN>" rather than echoed, since it may hold a password.
std::string redact_dsn(const std::string& dsn);

// The keywords a DSN gives a value (key=value or URI form); with `with_environment`, also those
// libpq would take from its environment (PGHOST, PGSSLMODE, ...) where the DSN is silent. An
// unparseable DSN gives none: connecting reports what is wrong with it.
std::map<std::string, std::string> dsn_keywords(const std::string& dsn,
                                                bool with_environment = false);

}  // namespace relay::db
