#pragma once

#include <optional>
#include <string>

namespace relay::db {

// What a DSN's TLS settings get wrong for a daemon that may run on another machine than the
// database, in one line; nullopt when nothing. A remote server (anything but a Unix socket or
// loopback) needs sslmode=verify-full: without it a man in the middle can read and forge the
// robot's commands and acks. Every certificate and key file the DSN names (or libpq's default
// root.crt under ~/.postgresql/ for verify-full) must be readable, and a key must not be
// group- or world-accessible. The libpq environment (PGHOST, PGSSLMODE, ...) counts where the
// DSN is silent, since libpq applies it too.
std::optional<std::string> tls_configuration_problem(const std::string& dsn);

// What a failed connect means for a daemon: retry later (the server is down, restarting or out
// of reach), a configuration to fix (exit 2), or a server that refused this login (exit 1).
enum class ConnectFailure { kTransient, kConfiguration, kRefused };
ConnectFailure classify_connect_failure(const std::string& message);

}  // namespace relay::db
