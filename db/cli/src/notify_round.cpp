#include "relay/dbcli/notify_round.hpp"

#include <poll.h>

#include <stdexcept>

#include "relay/dbcli/latency_probe.hpp"

namespace relay::dbcli {

NotifyRound::NotifyRound(const std::string& writer_dsn, const std::string& listener_dsn,
                         std::int32_t robot_id, const signing::CommandSigner& signer,
                         std::chrono::milliseconds ttl, const std::string& listener_netns)
    : listener_dsn_(listener_dsn),
      listener_netns_(listener_netns),
      robot_id_(robot_id),
      signer_(signer),
      ttl_(ttl),
      writer_(writer_dsn) {
  listener_ = std::thread([this, after = last_stored_seq(writer_, robot_id)] { listen(after); });
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [this] { return listening_ || error_.has_value(); });
  if (error_) {
    lock.unlock();
    stop_ = true;
    listener_.join();
    throw std::runtime_error("bare round listener: " + *error_);
  }
}

NotifyRound::~NotifyRound() {
  stop_ = true;
  listener_.join();
}

void NotifyRound::listen(std::int64_t after_seq) {
  try {
    if (!listener_netns_.empty()) enter_network_namespace(listener_netns_);
    db::Connection conn(listener_dsn_);
    conn.prepare("bare_fetch", kLowerFetchSql);
    conn.listen(kCommandsChannel);
    {
      std::lock_guard lock(mutex_);
      listening_ = true;
    }
    changed_.notify_all();
    const std::string ours = std::to_string(robot_id_);
    std::int64_t last_seq = after_seq;
    while (!stop_) {
      pollfd fd{conn.socket(), POLLIN, 0};
      if (::poll(&fd, 1, 50) <= 0) continue;
      bool wake = false;
      while (auto n = conn.next_notification()) wake = wake || n->payload == ours;
      if (!wake) continue;
      // relay-lower's query as relay-lower runs it in the steady state: nothing handled above
      // last_seq, so the handled ranges ($4, $5) are empty.
      db::Result r = conn.exec_prepared(
          "bare_fetch", db::Params().add(robot_id_).add(last_seq).add(64).add("{}").add("{}"));
      const std::int64_t now = wall_clock_us();
      {
        std::lock_guard lock(mutex_);
        for (int i = 0; i < r.rows(); ++i) {
          const std::int64_t seq = r.int64(i, 0);
          fetched_at_us_.emplace(seq, now);
          last_seq = std::max(last_seq, seq);
        }
      }
      changed_.notify_all();
    }
  } catch (const std::exception& e) {
    {
      std::lock_guard lock(mutex_);
      error_ = e.what();
    }
    changed_.notify_all();
  }
}

double NotifyRound::measure_one(std::chrono::milliseconds limit) {
  const ProbeCommit probe = issue_probe_command(writer_, signer_, robot_id_, index_++, ttl_);
  const std::int64_t seq = probe.seq;
  const std::int64_t commit_us = probe.commit_us;
  std::unique_lock lock(mutex_);
  if (!changed_.wait_for(lock, limit,
                         [&] { return error_.has_value() || fetched_at_us_.contains(seq); })) {
    throw std::runtime_error("bare round: no notification for seq " + std::to_string(seq) +
                             " within " + std::to_string(limit.count()) + " ms");
  }
  if (error_) throw std::runtime_error("bare round listener: " + *error_);
  const std::int64_t fetched = fetched_at_us_.at(seq);
  fetched_at_us_.erase(seq);
  return static_cast<double>(fetched - commit_us) / 1000.0;
}

}  // namespace relay::dbcli
