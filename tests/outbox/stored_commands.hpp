#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "relay/db/connection.hpp"
#include "relay/command.hpp"

namespace relay::testing {

// The stored commands of one robot, in seq order, built the way the robot builds them from its
// fetch: a NULL twist column is NaN, a NULL speed is absent, NULL text is empty, times are the
// epoch in microseconds. Signatures are checked against exactly this.
inline std::vector<Command> read_commands(db::Connection& conn, std::int32_t robot) {
  db::Result r = conn.exec(
      "SELECT seq, trunc(extract(epoch FROM issued_at) * 1000000)::bigint, "
      "trunc(extract(epoch FROM expires_at) * 1000000)::bigint, kind, coalesce(mode, ''), "
      "speed_mps, vx_mps, vy_mps, wz_radps, coalesce(rule, ''), coalesce(key_id, ''), "
      "encode(signature, 'hex') FROM commands WHERE robot_id = $1 ORDER BY seq",
      db::Params().add(robot));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto number = [&](int row, int column) {
    return r.is_null(row, column) ? nan : r.float64(row, column);
  };
  std::vector<Command> out;
  for (int i = 0; i < r.rows(); ++i) {
    Command c;
    c.robot_id = robot;
    c.seq = r.int64(i, 0);
    c.issued_at = TimePoint(std::chrono::microseconds(r.int64(i, 1)));
    c.expires_at = TimePoint(std::chrono::microseconds(r.int64(i, 2)));
    c.kind = std::string(r.text(i, 3));
    c.mode_text = std::string(r.text(i, 4));
    if (!r.is_null(i, 5)) c.speed_mps = r.float64(i, 5);
    c.twist = {number(i, 6), number(i, 7), number(i, 8)};
    c.rule = std::string(r.text(i, 9));
    c.key_id = std::string(r.text(i, 10));
    const std::string_view hex = r.text(i, 11);
    for (std::size_t k = 0; k + 1 < hex.size(); k += 2) {
      c.signature.push_back(
          static_cast<std::uint8_t>(std::stoi(std::string(hex.substr(k, 2)), nullptr, 16)));
    }
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace relay::testing
