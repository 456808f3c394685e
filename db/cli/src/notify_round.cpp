#include "relay/dbcli/notify_round.hpp"

#include <poll.h>

#include <atomic>
#include <condition_variable>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>

#include "relay/db/connection.hpp"
#include "relay/db/transaction.hpp"
#include "relay/dbcli/latency_probe.hpp"

namespace relay::dbcli {

namespace {

// What the listener saw: the wall-clock moment each seq was in its hands.
struct Fetched {
  std::mutex mutex;
  std::condition_variable changed;
  std::map<std::int64_t, std::int64_t> at_us;
  std::optional<std::string> error;
};

void listen_and_fetch(const std::string& dsn, std::int32_t robot_id, std::int64_t after_seq,
                      const std::atomic<bool>& stop, std::atomic<bool>& listening,
                      Fetched& fetched) {
  try {
    db::Connection conn(dsn);
    conn.prepare("bare_fetch", kLowerFetchSql);
    conn.listen(kCommandsChannel);
    listening = true;
    const std::string ours = std::to_string(robot_id);
    std::int64_t last_seq = after_seq;
    while (!stop) {
      pollfd fd{conn.socket(), POLLIN, 0};
      if (::poll(&fd, 1, 50) < 0) continue;
      bool wake = false;
      while (auto n = conn.next_notification()) wake = wake || n->payload == ours;
      if (!wake) continue;
      db::Result r =
          conn.exec_prepared("bare_fetch", db::Params().add(robot_id).add(last_seq).add(64));
      const std::int64_t now = wall_clock_us();
      std::lock_guard lock(fetched.mutex);
      for (int i = 0; i < r.rows(); ++i) {
        const std::int64_t seq = r.int64(i, 0);
        fetched.at_us.emplace(seq, now);
        last_seq = std::max(last_seq, seq);
      }
      fetched.changed.notify_all();
    }
  } catch (const std::exception& e) {
    std::lock_guard lock(fetched.mutex);
    fetched.error = e.what();
    fetched.changed.notify_all();
  }
}

}  // namespace

std::vector<double> measure_notify_rounds(const std::string& dsn, const NotifyRoundOptions& o) {
  if (o.count < 1) throw std::invalid_argument("measure_notify_rounds: count must be >= 1");
  db::Connection writer(dsn);
  const std::int64_t first_seq = next_free_seq(writer, o.robot_id);

  Fetched fetched;
  std::atomic<bool> stop = false;
  std::atomic<bool> listening = false;
  std::thread listener(listen_and_fetch, dsn, o.robot_id, first_seq - 1, std::cref(stop),
                       std::ref(listening), std::ref(fetched));
  struct Join {
    std::thread& t;
    std::atomic<bool>& stop;
    ~Join() {
      stop = true;
      t.join();
    }
  } join{listener, stop};

  while (!listening) {
    std::unique_lock lock(fetched.mutex);
    if (fetched.error) throw std::runtime_error("bare round listener: " + *fetched.error);
    fetched.changed.wait_for(lock, std::chrono::milliseconds(10));
  }
  std::vector<double> samples;
  for (int i = 0; i < o.count; ++i) {
    const std::int64_t seq = first_seq + i;
    const std::int64_t commit_us = insert_probe_command(writer, o.robot_id, seq, i, o.ttl);
    std::unique_lock lock(fetched.mutex);
    if (!fetched.changed.wait_for(lock, o.fetch_timeout, [&] {
          return fetched.error.has_value() || fetched.at_us.contains(seq);
        })) {
      throw std::runtime_error("bare round: no notification for seq " + std::to_string(seq) +
                               " within " + std::to_string(o.fetch_timeout.count()) + " ms");
    }
    if (fetched.error) throw std::runtime_error("bare round listener: " + *fetched.error);
    samples.push_back(static_cast<double>(fetched.at_us.at(seq) - commit_us) / 1000.0);
  }
  return samples;
}

}  // namespace relay::dbcli
