#pragma once

#include <cstdint>
#include <string>

#include "relay/db/connection.hpp"

namespace relay::testing {

// A robot's stored acks as "1:executed,2:superseded,...", in seq order ("" when there are none).
inline std::string acks_of(db::Connection& admin, std::int32_t robot) {
  return std::string(
      admin
          .exec("SELECT string_agg(seq || ':' || status, ',' ORDER BY seq) FROM command_acks "
                "WHERE robot_id = $1",
                db::Params().add(robot))
          .text(0, 0));
}

}  // namespace relay::testing
