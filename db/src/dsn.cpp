#include "relay/db/dsn.hpp"

#include <libpq-fe.h>

#include <cstdlib>
#include <fstream>
#include <stdexcept>

namespace relay::db {

std::string resolve_dsn(const std::optional<std::string>& from_flag, LoginKind kind,
                        std::int32_t robot_id) {
  if (from_flag && !from_flag->empty()) return *from_flag;
  if (const char* env = std::getenv("RELAY_DB"); env != nullptr && *env != '\0') return env;
  const char* dir_env = std::getenv("RELAY_PG_DIR");
  const std::string dir = (dir_env != nullptr && *dir_env != '\0') ? dir_env : RELAY_PG_LOCAL_DIR;
  std::string file_name = "dsn";
  std::string login = "owner";
  switch (kind) {
    case LoginKind::kOwner:
      break;
    case LoginKind::kHost:
      file_name = "dsn-host";
      login = "host";
      break;
    case LoginKind::kRobot:
      file_name = "dsn-robot-" + std::to_string(robot_id);
      login = "robot " + std::to_string(robot_id);
      break;
    case LoginKind::kAnalyst:
      file_name = "dsn-analyst";
      login = "analyst";
      break;
    case LoginKind::kOperator:
      file_name = "dsn-operator";
      login = "operator";
      break;
  }
  std::ifstream file(dir + "/" + file_name);
  std::string dsn;
  if (file && std::getline(file, dsn) && !dsn.empty()) return dsn;
  if (kind != LoginKind::kOwner && std::ifstream(dir + "/dsn")) {
    const std::string ids = kind == LoginKind::kRobot ? " " + std::to_string(robot_id) : "";
    throw std::runtime_error("the embedded cluster has no " + login +
                             " login: run deploy/pg-local logins" + ids +
                             " (or pass --db DSN, or set RELAY_DB)");
  }
  throw std::runtime_error(
      "no database given: pass --db DSN, set RELAY_DB, or start the embedded cluster with "
      "deploy/pg-local start");
}

std::map<std::string, std::string> dsn_keywords(const std::string& dsn, bool with_environment) {
  std::map<std::string, std::string> out;
  char* error = nullptr;
  PQconninfoOption* parsed = PQconninfoParse(dsn.c_str(), &error);
  if (parsed == nullptr) {
    if (error != nullptr) PQfreemem(error);
    return out;
  }
  for (PQconninfoOption* o = parsed; o->keyword != nullptr; ++o) {
    if (o->val != nullptr && *o->val != '\0') {
      out[o->keyword] = o->val;
    } else if (with_environment && o->envvar != nullptr) {
      if (const char* env = std::getenv(o->envvar); env != nullptr && *env != '\0') {
        out[o->keyword] = env;
      }
    }
  }
  PQconninfoFree(parsed);
  return out;
}

std::string redact_dsn(const std::string& dsn) {
  char* error = nullptr;
  PQconninfoOption* options = PQconninfoParse(dsn.c_str(), &error);
  if (options == nullptr) {
    if (error != nullptr) PQfreemem(error);
    return "<unparseable DSN>";
  }
  std::string out;
  for (PQconninfoOption* o = options; o->keyword != nullptr; ++o) {
    if (o->val == nullptr || *o->val == '\0') continue;
    if (!out.empty()) out += ' ';
    out += o->keyword;
    out += '=';
    out += std::string(o->keyword) == "password" ? "********" : o->val;
  }
  PQconninfoFree(options);
  return out;
}

}  // namespace relay::db
