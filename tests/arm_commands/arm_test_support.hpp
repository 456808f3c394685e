#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "relay/db/connection.hpp"
#include "relay/db/params.hpp"
#include "relay/signing/arm_command.hpp"

namespace relay::arm_test {

using std::chrono::microseconds;
using std::chrono::milliseconds;

// The statement's SQLSTATE and message when `sql` fails; a test failure (and an empty message)
// when it is accepted or fails with another SQLSTATE.
std::string expect_sqlstate(db::Connection& conn, const std::string& sql, const db::Params& params,
                            const std::string& state);
inline std::string expect_sqlstate(db::Connection& conn, const std::string& sql,
                                   const std::string& state) {
  return expect_sqlstate(conn, sql, db::Params(), state);
}
// insufficient_privilege: a privilege missing, or a row outside the login's row security.
inline std::string expect_refused(db::Connection& conn, const std::string& sql,
                                  const db::Params& params = db::Params()) {
  return expect_sqlstate(conn, sql, params, "42501");
}

// The database's clock, whole microseconds.
TimePoint database_now(db::Connection& conn);
std::int64_t us_of(TimePoint t);

// A pick for `arm_id` due `lead` after the database's clock, with a lease `lease` from now:
// the targets of the paper's Tables 3 and 4 (base 86.79, shoulder 41.70, elbow 32.01 degrees).
signing::ArmCommand pick_command(db::Connection& clock, std::int32_t arm_id, std::int64_t part_id,
                                 milliseconds lead = milliseconds(3000),
                                 milliseconds lease = milliseconds(8000));

// arm_sql::kIssueArmCommandSql's parameters for `command` (its seq: 0 means NULL, the next).
db::Params issue_params(const signing::ArmCommand& command,
                        std::optional<std::int64_t> host_run = std::nullopt,
                        std::optional<std::int64_t> host_ref = std::nullopt);
// Issues it (one transaction of its own) and returns the seq it is stored at.
std::int64_t issue(db::Connection& conn, const signing::ArmCommand& command,
                   std::optional<std::int64_t> host_run = std::nullopt,
                   std::optional<std::int64_t> host_ref = std::nullopt);

// Row `row` of an arm_sql::kArmFetchSql result as the arm reads it.
signing::ArmCommand fetched_command(const db::Result& fetched, int row, std::int32_t arm_id);

// The next notification `conn` receives, or nothing once a generous deadline has passed.
std::optional<db::Notification> wait_for_notification(db::Connection& conn,
                                                      milliseconds deadline = milliseconds(20000));

}  // namespace relay::arm_test
