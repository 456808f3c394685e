#include "relay/db/session_options.hpp"

#include <libpq-fe.h>

#include <set>
#include <stdexcept>

namespace relay::db {

namespace {

// The keywords `dsn` gives a value; an unparseable DSN gives none (the connect reports it).
std::set<std::string> keywords_set_by(const std::string& dsn) {
  std::set<std::string> out;
  char* error = nullptr;
  PQconninfoOption* parsed = PQconninfoParse(dsn.c_str(), &error);
  if (parsed == nullptr) {
    if (error != nullptr) PQfreemem(error);
    return out;
  }
  for (PQconninfoOption* o = parsed; o->keyword != nullptr; ++o) {
    if (o->val != nullptr && *o->val != '\0') out.insert(o->keyword);
  }
  PQconninfoFree(parsed);
  return out;
}

}  // namespace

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
  const std::set<std::string> given = keywords_set_by(dsn);
  std::vector<std::pair<std::string, std::string>> out;
  for (auto& kv : wanted) {
    if (given.count(kv.first) == 0) out.push_back(std::move(kv));
  }
  return out;
}

}  // namespace relay::db
