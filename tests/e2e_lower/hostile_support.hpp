#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "relay/db/connection.hpp"
#include "relay/command.hpp"
#include "relay/signing/key_files.hpp"

namespace relay::e2e {

// A tampered database: the CHECK constraints of schema/006 dropped, so rows the schema refuses
// (infinite times, NaN speeds, 10 kB of text) can be stored, as an owner could.
void drop_command_checks(db::Connection& owner);

// `command` (robot id and seq set) in stored form, signed with `key`.
Command signed_with(const signing::KeyPair& key, Command command);

// What the robot answered for a set of rows.
struct AckTally {
  std::int64_t rows = 0;
  std::int64_t rejected = 0;
  std::int64_t superseded = 0;
  std::int64_t expired = 0;
  std::int64_t executed = 0;
  std::int64_t without_exactly_one_ack = 0;
};
AckTally tally_acks(db::Connection& conn, std::int32_t robot_id,
                    const std::vector<std::int64_t>& seqs);

// True once every row of `seqs` has an ack; false after `limit`.
bool wait_until_acked(db::Connection& conn, std::int32_t robot_id,
                      const std::vector<std::int64_t>& seqs, std::chrono::milliseconds limit);

// "{1,2,3}": a bigint[] parameter.
std::string bigint_array(const std::vector<std::int64_t>& values);

std::int64_t wall_us();

// `attempts` connections as `dsn`, from 8 threads at once; the ones that succeed stay open in
// `held` (the caller closes them by clearing it). Returns how many were refused.
int flood_connections(const std::string& dsn, int attempts, std::vector<db::Connection>& held);

}  // namespace relay::e2e
