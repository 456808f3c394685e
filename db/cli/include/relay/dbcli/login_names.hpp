#pragma once

#include <cstdint>
#include <string>

namespace relay::dbcli {

// The logins `deploy/pg-local logins` provisions in the embedded cluster; benchmarks that are
// given one DSN derive the others from it with these names.
inline constexpr const char* kHostLogin = "relay_host_login";
inline constexpr const char* kAnalystLogin = "relay_analyst_login";
inline constexpr const char* kOperatorLogin = "relay_operator_login";
std::string robot_login(std::int32_t robot_id);  // relay_robot_<id>_login

// `dsn` (keyword=value or URI) with its user replaced, as keyword=value; passwords are dropped,
// since they belong to the other user (libpq finds the new one's in ~/.pgpass). Throws
// std::runtime_error when libpq cannot parse `dsn`.
std::string dsn_for_user(const std::string& dsn, const std::string& user);

}  // namespace relay::dbcli
