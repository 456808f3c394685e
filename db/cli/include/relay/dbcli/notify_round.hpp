#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

namespace relay::dbcli {

// The floor under relay-lower's commit-to-CAN latency, measured with bare libpq: one
// connection inserts a command and commits; a second connection, LISTENing on the channel the
// commands trigger NOTIFYs, wakes on the notification and fetches the row with the same query
// relay-lower runs. Returns, per command, milliseconds from the writer's COMMIT returning to
// the listener holding the row. The rows go to `robot_id`, which no robot should serve.
struct NotifyRoundOptions {
  std::int32_t robot_id = 0;
  int count = 500;
  std::chrono::milliseconds ttl{2000};
  std::chrono::milliseconds fetch_timeout{2000};
};
std::vector<double> measure_notify_rounds(const std::string& dsn,
                                          const NotifyRoundOptions& options);

}  // namespace relay::dbcli
