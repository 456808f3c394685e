#include "relay/lower/login_check.hpp"

namespace relay::lower {

namespace {

constexpr const char* kInsufficientPrivilege = "42501";

}  // namespace

LoginCheck check_login(db::Connection& conn) {
  LoginCheck check;
  db::Result role = conn.exec(
      "SELECT current_user::text, rolsuper OR rolbypassrls FROM pg_roles "
      "WHERE rolname = current_user");
  check.login = std::string(role.text(0, 0));
  check.bypasses_rls = role.text(0, 1) == "t";
  try {
    db::Result mapped =
        conn.exec("SELECT robot_id FROM robot_logins WHERE role_name = current_user");
    if (mapped.rows() > 0) check.mapped_robot = static_cast<std::int32_t>(mapped.int64(0, 0));
  } catch (const db::DbError& e) {
    // A login outside the relay's roles may not even read the mapping: it is no robot login.
    if (e.sqlstate() != kInsufficientPrivilege) throw;
  }
  return check;
}

std::optional<std::string> login_refusal(const LoginCheck& check, std::int32_t robot_id) {
  if (check.mapped_robot) {
    if (*check.mapped_robot == robot_id) return std::nullopt;
    return "login " + check.login + " speaks for robot " + std::to_string(*check.mapped_robot) +
           ", not --robot-id " + std::to_string(robot_id) + ": start relay-lower with --robot-id " +
           std::to_string(*check.mapped_robot) + " or with robot " + std::to_string(robot_id) +
           "'s login";
  }
  if (check.bypasses_rls) return std::nullopt;
  return "login " + check.login + " is not a robot login: run relay-db add-login robot " +
         check.login + " --robot " + std::to_string(robot_id) +
         " as the owner, or connect as robot " + std::to_string(robot_id) + "'s login";
}

}  // namespace relay::lower
