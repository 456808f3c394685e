#include "relay/dbcli/login_names.hpp"

#include <libpq-fe.h>

#include <stdexcept>

namespace relay::dbcli {

namespace {

// A conninfo value: quoted when it holds anything but plain characters.
std::string conninfo_value(const std::string& value) {
  bool plain = !value.empty();
  for (const char c : value) plain = plain && c != ' ' && c != '\'' && c != '\\';
  if (plain) return value;
  std::string out = "'";
  for (const char c : value) {
    if (c == '\'' || c == '\\') out += '\\';
    out += c;
  }
  return out + "'";
}

}  // namespace

std::string robot_login(std::int32_t robot_id) {
  return "relay_robot_" + std::to_string(robot_id) + "_login";
}

std::string dsn_for_user(const std::string& dsn, const std::string& user) {
  char* error = nullptr;
  PQconninfoOption* options = PQconninfoParse(dsn.c_str(), &error);
  if (options == nullptr) {
    if (error != nullptr) PQfreemem(error);
    throw std::runtime_error("cannot parse the database DSN to derive the login of " + user);
  }
  std::string out;
  for (PQconninfoOption* o = options; o->keyword != nullptr; ++o) {
    const std::string keyword = o->keyword;
    if (o->val == nullptr || *o->val == '\0' || keyword == "user" || keyword == "password") {
      continue;
    }
    out += keyword + "=" + conninfo_value(o->val) + " ";
  }
  PQconninfoFree(options);
  return out + "user=" + conninfo_value(user);
}

}  // namespace relay::dbcli
