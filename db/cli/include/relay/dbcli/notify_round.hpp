#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "relay/db/connection.hpp"
#include "relay/signing/command_signature.hpp"

namespace relay::dbcli {

// The floor under relay-lower's commit-to-CAN latency, measured with bare libpq: one
// connection (a host login) issues a signed command and commits; a second connection (the robot
// login of `robot_id`), LISTENing on the channel the commands trigger NOTIFYs, wakes on the
// notification and fetches the row with the same query relay-lower runs. The rows go to
// `robot_id`, which no robot should serve. With `listener_netns`, the listener connects from
// that network namespace (the robot's machine of a lab) and the writer from the caller's.
class NotifyRound {
 public:
  // Connects both ends and starts the listener thread; throws db::DbError on failure.
  NotifyRound(const std::string& writer_dsn, const std::string& listener_dsn, std::int32_t robot_id,
              const signing::CommandSigner& signer,
              std::chrono::milliseconds ttl = std::chrono::milliseconds(2000),
              const std::string& listener_netns = "");
  ~NotifyRound();
  NotifyRound(const NotifyRound&) = delete;
  NotifyRound& operator=(const NotifyRound&) = delete;

  // One round: milliseconds from the writer's COMMIT returning to the listener holding the
  // row. Throws std::runtime_error when no notification comes within `limit`.
  double measure_one(std::chrono::milliseconds limit = std::chrono::milliseconds(2000));

 private:
  void listen(std::int64_t after_seq);

  std::string listener_dsn_;
  std::string listener_netns_;
  std::int32_t robot_id_;
  signing::CommandSigner signer_;
  std::chrono::milliseconds ttl_;
  db::Connection writer_;
  int index_ = 0;

  std::mutex mutex_;
  std::condition_variable changed_;
  std::map<std::int64_t, std::int64_t> fetched_at_us_;
  std::optional<std::string> error_;
  bool listening_ = false;
  std::atomic<bool> stop_ = false;
  std::thread listener_;
};

}  // namespace relay::dbcli
