#include "relay/dbcli/bench_backlog.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <thread>

#include "fixed_text.hpp"
#include "relay/db/connection.hpp"
#include "relay/db/transaction.hpp"
#include "relay/dbcli/can_frame_log.hpp"
#include "relay/dbcli/command_issue.hpp"
#include "relay/dbcli/latency_probe.hpp"
#include "relay/dbcli/table_printer.hpp"
#include "relay/report/bar_chart.hpp"
#include "relay/summary_stats.hpp"

namespace relay::dbcli {

namespace {

using std::chrono::milliseconds;

constexpr double kStopTargetMs = 150.0;
constexpr double kAcksTargetMs = 2000.0;
constexpr int kTargetBacklog = 10000;
// Long enough that the backlog is still valid when its transaction has committed (issuing
// 10,000 signed rows takes a second or more), within relay-lower's default 10 s limit.
constexpr milliseconds kForwardLease{8000};
constexpr milliseconds kStopLease{1000};
// After the stop's lease has run out (relay-lower stops the wheels again then, zero targets that
// must not be taken for the next round's stop).
constexpr milliseconds kRoundGap{300};
constexpr milliseconds kBacklogAckLimit{30000};
// The acks are counted gently: a count every few milliseconds over 10,000 rows would compete
// with relay-lower for the server and these cores.
constexpr milliseconds kBacklogAckLookPeriod{25};
constexpr double kForwardSpeedMps = 0.1;

struct Round {
  std::int64_t start_us = 0;  // before the backlog transaction began
  std::int64_t first_seq = 0;
  std::int64_t stop_seq = 0;
  double backlog_commit_ms = 0;    // how long issuing and committing the backlog took
  std::int64_t stop_start_us = 0;  // before the stop's transaction began
  std::int64_t stop_commit_us = 0;
  double stop_sent_ms = 0;        // to relay-lower having written the stop (its executed_at)
  double stop_at_adapter_ms = 0;  // to every drive having received a zero target
  double all_acked_ms = 0;        // to the count of acks reaching N + 1 (polled)
  double last_ack_stored_ms = 0;  // to the last ack's stored_at (the database's clock)
  std::map<std::string, std::int64_t> statuses;
};

double ms_between(std::int64_t from_us, std::int64_t to_us) {
  return static_cast<double>(to_us - from_us) / 1000.0;
}

Command row(std::int32_t robot, TimePoint now, milliseconds lease, bool stop) {
  Command c;
  c.robot_id = robot;
  c.issued_at = now;
  c.expires_at = now + std::chrono::duration_cast<std::chrono::microseconds>(lease);
  c.kind = std::string(kCommandKindMode);
  c.mode_text = stop ? "stop" : "forward";
  c.speed_mps = stop ? 0.0 : kForwardSpeedMps;
  c.rule = kProbeRule;
  return c;
}

// One transaction: a block of seqs, the rows signed and issued, COMMIT. Returns the first seq.
std::int64_t commit_rows(db::Connection& conn, const signing::CommandSigner& signer,
                         std::int32_t robot, int count, milliseconds lease, bool stop) {
  db::Transaction tx(conn);
  const std::int64_t first = db::reserve_command_seqs(conn, robot, count);
  const TimePoint now = database_now(conn);
  std::vector<Command> rows(static_cast<std::size_t>(count), row(robot, now, lease, stop));
  issue_commands(conn, rows, first, &signer);
  tx.commit();
  return first;
}

Round run_round(db::Connection& writer, const BacklogOptions& o, int index) {
  const std::int32_t robot = o.rig.robot_id;
  Round r;
  r.start_us = wall_clock_us();
  r.first_seq = commit_rows(writer, *o.signer, robot, o.backlog, kForwardLease, false);
  const std::int64_t backlog_commit_us = wall_clock_us();
  r.backlog_commit_ms = ms_between(r.start_us, backlog_commit_us);
  r.stop_start_us = wall_clock_us();
  r.stop_seq = commit_rows(writer, *o.signer, robot, 1, kStopLease, true);
  r.stop_commit_us = wall_clock_us();

  const auto deadline = std::chrono::steady_clock::now() + kBacklogAckLimit;
  const std::int64_t expected = static_cast<std::int64_t>(o.backlog) + 1;
  for (;;) {
    std::this_thread::sleep_for(kBacklogAckLookPeriod);
    db::Result acks = writer.exec(
        "SELECT count(*), trunc(extract(epoch FROM max(stored_at)) * 1000000)::bigint "
        "FROM command_acks WHERE robot_id = $1 AND seq BETWEEN $2 AND $3",
        db::Params().add(robot).add(r.first_seq).add(r.stop_seq));
    if (acks.int64(0, 0) == expected) {
      r.all_acked_ms = ms_between(r.stop_commit_us, wall_clock_us());
      r.last_ack_stored_ms = ms_between(r.stop_commit_us, acks.int64(0, 1));
      break;
    }
    if (std::chrono::steady_clock::now() >= deadline) {
      throw std::runtime_error("backlog round " + std::to_string(index + 1) + ": " +
                               std::string(acks.text(0, 0)) + " of " + std::to_string(expected) +
                               " rows acked after " + std::to_string(kBacklogAckLimit.count()) +
                               " ms (see " + o.rig.work.string() + ")");
    }
  }
  db::Result statuses = writer.exec(
      "SELECT status, count(*) FROM command_acks WHERE robot_id = $1 AND seq BETWEEN $2 AND $3 "
      "GROUP BY status",
      db::Params().add(robot).add(r.first_seq).add(r.stop_seq - 1));
  for (int i = 0; i < statuses.rows(); ++i) {
    r.statuses[std::string(statuses.text(i, 0))] = statuses.int64(i, 1);
  }
  db::Result stop = writer.exec(
      "SELECT status, reason, trunc(extract(epoch FROM executed_at) * 1000000)::bigint "
      "FROM command_acks WHERE robot_id = $1 AND seq = $2",
      db::Params().add(robot).add(r.stop_seq));
  if (stop.text(0, 0) != "executed") {
    throw std::runtime_error("backlog round " + std::to_string(index + 1) + ": the stop (seq " +
                             std::to_string(r.stop_seq) + ") was acked " +
                             std::string(stop.text(0, 0)) + ": " + std::string(stop.text(0, 1)));
  }
  r.stop_sent_ms = ms_between(r.stop_commit_us, stop.int64(0, 2));
  spdlog::info("backlog round {}/{}: stop sent after {:.1f} ms, all {} acked after {:.0f} ms",
               index + 1, o.rounds, r.stop_sent_ms, expected, r.all_acked_ms);
  // The next round starts once this stop's lease has run out and its second set of zero
  // targets (the lease stop) is on the bus.
  std::this_thread::sleep_until(std::chrono::system_clock::time_point(
      std::chrono::microseconds(r.stop_commit_us) + kStopLease + kRoundGap));
  return r;
}

}  // namespace

void run_backlog_bench(const BacklogOptions& o) {
  db::Connection writer(o.writer_dsn);
  RobotRig rig(o.rig);
  std::vector<Round> rounds;
  for (int i = 0; i < o.rounds; ++i) rounds.push_back(run_round(writer, o, i));
  rig.stop();

  const std::vector<LoggedFrame> frames = read_can_frame_log(rig.frame_log());
  for (std::size_t i = 0; i < rounds.size(); ++i) {
    Round& r = rounds[i];
    const std::int64_t until =
        i + 1 < rounds.size() ? rounds[i + 1].start_us : std::numeric_limits<std::int64_t>::max();
    // Searched from the stop's transaction start: woken by the commit's NOTIFY, the robot can
    // act before our COMMIT call has returned (the figure is then slightly negative), and no
    // zero target comes between the two otherwise (the newest forward row drives).
    const StopOnBus bus = stop_on_bus(frames, r.stop_start_us, until);
    if (!bus.all_zero_us) {
      throw std::runtime_error("backlog round " + std::to_string(i + 1) +
                               ": no zero targets reached every drive after the stop (frame log " +
                               rig.frame_log().string() + ")");
    }
    if (bus.nonzero_after > 0) {
      throw std::runtime_error(
          "backlog round " + std::to_string(i + 1) + ": " + std::to_string(bus.nonzero_after) +
          " nonzero wheel targets after the stop (frame log " + rig.frame_log().string() + ")");
    }
    r.stop_at_adapter_ms = ms_between(r.stop_commit_us, *bus.all_zero_us);
  }

  std::ofstream csv(o.out_dir / "backlog.csv");
  csv << "round,backlog,first_seq,stop_seq,backlog_commit_ms,stop_sent_ms,stop_at_adapter_ms,"
         "all_acked_ms,last_ack_stored_ms,executed,superseded,expired,rejected\n";
  std::vector<double> stop_ms, acked_ms, sent_ms;
  for (std::size_t i = 0; i < rounds.size(); ++i) {
    const Round& r = rounds[i];
    auto n = [&r](const char* status) {
      const auto it = r.statuses.find(status);
      return it == r.statuses.end() ? std::int64_t{0} : it->second;
    };
    csv << i + 1 << "," << o.backlog << "," << r.first_seq << "," << r.stop_seq << ","
        << fixed(r.backlog_commit_ms, 1) << "," << fixed(r.stop_sent_ms, 3) << ","
        << fixed(r.stop_at_adapter_ms, 3) << "," << fixed(r.all_acked_ms, 1) << ","
        << fixed(r.last_ack_stored_ms, 1) << "," << n("executed") << "," << n("superseded") << ","
        << n("expired") << "," << n("rejected") << "\n";
    stop_ms.push_back(r.stop_at_adapter_ms);
    sent_ms.push_back(r.stop_sent_ms);
    acked_ms.push_back(r.all_acked_ms);
  }
  const SummaryStats stop = summarize(stop_ms);
  const SummaryStats sent = summarize(sent_ms);
  const SummaryStats acked = summarize(acked_ms);
  std::vector<std::vector<std::string>> table = {
      {"stop commit -> relay-lower wrote the stop", fixed(sent.median, 1), fixed(sent.max, 1), ""},
      {"stop commit -> zero targets at the adapter", fixed(stop.median, 1), fixed(stop.max, 1),
       fixed(kStopTargetMs, 0)},
      {"stop commit -> all " + std::to_string(o.backlog + 1) + " rows acked",
       fixed(acked.median, 1), fixed(acked.max, 1), fixed(kAcksTargetMs, 0)}};
  std::cout << "backlog of " << o.backlog << " signed forward rows committed at once, then a "
            << "signed stop; " << rounds.size() << " rounds\n";
  print_rows(std::cout, {"from -> to", "p50_ms", "max_ms", "target_ms"}, table,
             OutputFormat::kTable);
  std::cout << "targets (issue 10, for a backlog of " << kTargetBacklog << ", every round): stop "
            << (stop.max <= kStopTargetMs ? "met" : "missed") << ", all acks "
            << (acked.max <= kAcksTargetMs ? "met" : "missed")
            << (o.backlog == kTargetBacklog ? "" : " (this run's backlog differs)") << "\n";
  report::write_bar_chart(o.out_dir / "backlog.png",
                          {{"stop to adapter p50", stop.median, 0.0},
                           {"stop to adapter max", stop.max, 0.0},
                           {"stop target", kStopTargetMs, 0.0},
                           {"all acked p50", acked.median, 0.0},
                           {"all acked max", acked.max, 0.0},
                           {"all acked target", kAcksTargetMs, 0.0}},
                          {"A stop behind " + std::to_string(o.backlog) + " pending rows (" +
                               std::to_string(rounds.size()) + " rounds)",
                           "milliseconds after the stop's COMMIT", true});
  std::cout << "wrote " << (o.out_dir / "backlog.csv").string() << " and "
            << (o.out_dir / "backlog.png").string() << "\n";
}

}  // namespace relay::dbcli
