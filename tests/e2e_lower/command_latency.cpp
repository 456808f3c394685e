#include "command_latency.hpp"

#include <iomanip>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <thread>

#include "relay/command.hpp"
#include "relay/db/transaction.hpp"
#include "relay/summary_stats.hpp"
#include "wait_for.hpp"

namespace relay::e2e {

namespace {

double micros_to_ms(std::int64_t us) {
  return static_cast<double>(us) / 1000.0;
}

std::int64_t now_epoch_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(Clock::now().time_since_epoch())
      .count();
}

bool acked(db::Connection& conn, std::int32_t robot, std::int64_t seq) {
  // Unnamed statements: the caller's connection may run this function more than once.
  return conn.exec("SELECT 1 FROM command_acks WHERE robot_id = $1 AND seq = $2",
                   db::Params().add(robot).add(seq))
             .rows() > 0;
}

}  // namespace

std::vector<CommandLatencySample> measure_command_latency(db::Connection& conn,
                                                          const CommandLatencyOptions& o) {
  if (o.count < 1) throw std::invalid_argument("measure_command_latency: count must be >= 1");
  if (o.issuer == nullptr) throw std::invalid_argument("measure_command_latency: no issuer");

  std::map<std::int64_t, std::int64_t> commit_us;
  std::int64_t first_seq = 0;
  std::int64_t last_seq = 0;
  for (int i = 0; i < o.count; ++i) {
    const auto started = std::chrono::steady_clock::now();
    Command c = make_mode_command(o.robot_id, i % 2 == 0 ? "forward" : "backward", o.speed_mps,
                                  o.ttl, TimePoint(std::chrono::microseconds(now_epoch_us())));
    c.rule = "latency probe";
    const std::int64_t seq = o.issuer->issue(conn, c);  // returns once COMMIT has
    commit_us[seq] = now_epoch_us();
    if (i == 0) first_seq = seq;
    last_seq = seq;
    // The pace of the probes, not a wait for an event: nothing is asserted after it.
    std::this_thread::sleep_until(started + o.period);
    // A probe without an ack has status "" in the samples, which the caller asserts on.
    wait_for([&] { return acked(conn, o.robot_id, seq); }, o.ack_timeout,
             std::chrono::milliseconds(5));
  }

  db::Result r = conn.exec(
      "SELECT seq, coalesce(status, ''), "
      "(extract(epoch FROM received_at) * 1000000)::bigint, "
      "(extract(epoch FROM executed_at) * 1000000)::bigint, execute_latency_ms "
      "FROM command_latency WHERE robot_id = $1 AND seq BETWEEN $2 AND $3 ORDER BY seq",
      db::Params().add(o.robot_id).add(first_seq).add(last_seq));
  std::vector<CommandLatencySample> samples;
  for (int i = 0; i < r.rows(); ++i) {
    CommandLatencySample s;
    s.seq = r.int64(i, 0);
    s.status = std::string(r.text(i, 1));
    const std::int64_t commit = commit_us.at(s.seq);
    if (!r.is_null(i, 2)) s.commit_to_received_ms = micros_to_ms(r.int64(i, 2) - commit);
    if (!r.is_null(i, 3)) s.commit_to_executed_ms = micros_to_ms(r.int64(i, 3) - commit);
    if (!r.is_null(i, 4)) s.issued_to_executed_ms = r.float64(i, 4);
    samples.push_back(std::move(s));
  }
  return samples;
}

std::string summarize_latency(const std::vector<CommandLatencySample>& samples) {
  std::vector<double> received;
  std::vector<double> executed;
  std::vector<double> issued;
  for (const CommandLatencySample& s : samples) {
    if (s.status.empty()) continue;
    received.push_back(s.commit_to_received_ms);
    if (s.commit_to_executed_ms) executed.push_back(*s.commit_to_executed_ms);
    if (s.issued_to_executed_ms) issued.push_back(*s.issued_to_executed_ms);
  }
  std::ostringstream out;
  out << std::fixed << std::setprecision(2);
  auto line = [&out](const char* name, const std::vector<double>& v) {
    out << name << " p50 " << percentile(v, 0.50) << " ms p99 " << percentile(v, 0.99) << " ms max "
        << percentile(v, 1.0) << " ms (n=" << v.size() << ")";
  };
  line("commit->executed", executed);
  out << "; ";
  line("commit->received", received);
  out << "; ";
  line("issued->executed (command_latency view)", issued);
  return out.str();
}

}  // namespace relay::e2e
