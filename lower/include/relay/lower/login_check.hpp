#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "relay/db/connection.hpp"

namespace relay::lower {

// Whom the database lets this daemon speak for. Row-level security already confines a robot
// login to its own robot's rows; checking at start turns a login for another robot (or no
// robot) into one clear line instead of a stream of security errors and a robot that never
// moves.
struct LoginCheck {
  std::string login;
  std::optional<std::int32_t> mapped_robot;  // its robot_logins row, if any
  bool bypasses_rls = false;                 // superuser or BYPASSRLS: sees every robot's rows
};

LoginCheck check_login(db::Connection& conn);

// Empty when `check` may act as robot_id; else the one-line error (it names the fix).
std::optional<std::string> login_refusal(const LoginCheck& check, std::int32_t robot_id);

}  // namespace relay::lower
