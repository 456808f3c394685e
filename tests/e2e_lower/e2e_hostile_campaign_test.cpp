// The hostile campaign of issue 10: every class of hostile row and action, thrown at one running
// relay-lower (as a provisioned robot login) on a tampered database (CHECK constraints dropped),
// with the table the issue asks for. After each class a signed stop is the canary: when its
// zero targets have reached all four drives, every frame the class could have caused has too,
// so the class's window of the frame log is closed. The wheels are at rest before each class
// and every valid command inside the campaign is a stop, so any frame with a nonzero target in
// a window was caused by hostile input.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <thread>

#include "command_issuer.hpp"
#include "hostile_support.hpp"
#include "lower_rig.hpp"
#include "relay/db/transaction.hpp"
#include "relay/time_text.hpp"
#include "test_database.hpp"
#include "wait_for.hpp"

namespace relay::e2e {
namespace {

using std::chrono::milliseconds;
using Seqs = std::vector<std::int64_t>;

struct ClassResult {
  std::string name;
  AckTally tally;
  std::int64_t nonzero_frames = 0;
};

class HostileCampaign : public ::testing::Test {
 protected:
  HostileCampaign()
      : robot_login_("robot1_" + testing::unique_suffix()),
        analyst_("analyst_" + testing::unique_suffix()) {
    owner_.exec("SELECT relay_provision_login($1, 'robot', 1)", db::Params().add(robot_login_));
    owner_.exec("SELECT relay_provision_login($1, 'analyst')", db::Params().add(analyst_));
    rig_ = std::make_unique<LowerRig>(database_.dsn() + " user=" + robot_login_, kRobot);
  }
  ~HostileCampaign() override {
    rig_.reset();
    for (const std::string& login : {robot_login_, analyst_}) {
      owner_.exec("DROP OWNED BY " + login);
      owner_.exec("DROP ROLE " + login);
    }
  }

  // Stores a class's rows (`act` returns their seqs), waits for every ack, then closes the
  // window with the canary and counts what reached the bus in it.
  // `all_are`: the status every row must have ("" when the class mixes them).
  void run_class(const std::string& name, const char* all_are, const std::function<Seqs()>& act,
                 milliseconds ack_limit = milliseconds(10000)) {
    const std::int64_t from = wall_us();
    const Seqs seqs = act();
    EXPECT_TRUE(seqs.empty() || wait_until_acked(owner_, kRobot, seqs, ack_limit))
        << name << ": not every row was acked\n"
        << rig_->lower()->output();
    const std::int64_t canary = rig_->issue_mode(owner_, "stop", 0.0, milliseconds(3000));
    const std::int64_t canary_committed = wall_us();
    const auto ack = wait_for_ack(owner_, kRobot, canary, milliseconds(10000));
    ASSERT_TRUE(ack) << name << ": the canary stop was not acked\n" << rig_->lower()->output();
    ASSERT_EQ(ack->status, "executed") << name << ": " << ack->reason;
    // The frame that completed the canary's zero targets on all four drives.
    const std::int64_t to = wait_for_value(
        [&]() -> std::int64_t {
          std::array<bool, 4> zero_seen{};
          for (const TargetFrame& f : rig_->target_frames()) {
            if (f.host_time_us < canary_committed || f.target != 0 || f.node < 1 || f.node > 4) {
              continue;
            }
            zero_seen[static_cast<std::size_t>(f.node - 1)] = true;
            if (zero_seen == std::array<bool, 4>{true, true, true, true}) return f.host_time_us;
          }
          return 0;
        },
        milliseconds(10000), milliseconds(5));
    ASSERT_NE(to, 0) << name << ": the canary's zero targets never reached the drives";
    ClassResult r{name, tally_acks(owner_, kRobot, seqs),
                  count_nonzero_targets(rig_->target_frames(), from, to)};
    EXPECT_EQ(r.nonzero_frames, 0) << name;
    EXPECT_EQ(r.tally.without_exactly_one_ack, 0) << name;
    const std::string status = all_are;
    if (!status.empty()) {
      const std::int64_t matching = status == "rejected"     ? r.tally.rejected
                                    : status == "superseded" ? r.tally.superseded
                                    : status == "expired"    ? r.tally.expired
                                                             : r.tally.executed;
      EXPECT_EQ(matching, r.tally.rows) << name << ": not every row " << status;
    }
    results_.push_back(r);
  }

  // A raw row with valid times (now .. now + 3 s), mode forward at 0.2 m/s, unsigned.
  static RawCommandRow fresh_row() {
    RawCommandRow r;
    r.issued_at = to_timestamptz(now());
    r.expires_at = to_timestamptz(now() + milliseconds(3000));
    r.mode = "forward";
    r.speed_mps = "0.2";
    return r;
  }
  static Command forward(double speed = 0.2, milliseconds ttl = milliseconds(3000)) {
    return make_mode_command(kRobot, "forward", speed, ttl, now());
  }
  // `c` at a reserved seq, signed with `key`, stored as raw columns after `edit`.
  std::int64_t insert_signed(const signing::KeyPair& key, Command c,
                             const std::function<void(RawCommandRow&)>& edit = {}) {
    c.seq = reserve_seqs(owner_, kRobot, 1);
    RawCommandRow r = raw_row_of(signed_with(key, c));
    r.seq = c.seq;
    if (edit) edit(r);
    return insert_raw(owner_, r);
  }
  std::int64_t insert_signed(Command c, const std::function<void(RawCommandRow&)>& edit = {}) {
    return insert_signed(rig_->key_pair(), std::move(c), edit);
  }

  void write_table() {
    const char* env = std::getenv("RELAY_HOSTILE_TABLE");
    const std::string path = env != nullptr && *env != '\0' ? env : "hostile_campaign.csv";
    std::ofstream csv(path);
    csv << "class,rows,rejected,superseded,expired,executed,nonzero_can_frames,"
           "rows_without_exactly_one_ack\n";
    std::ostringstream table;
    const std::vector<std::string> columns{"rows",
                                           "rejected",
                                           "superseded",
                                           "expired",
                                           "executed",
                                           "nonzero_can_frames",
                                           "rows_without_exactly_one_ack"};
    table << std::left << std::setw(76) << "class" << std::right;
    for (const std::string& h : columns) table << std::setw(static_cast<int>(h.size()) + 2) << h;
    table << "\n";
    for (const ClassResult& r : results_) {
      const AckTally& t = r.tally;
      csv << '"' << r.name << '"' << ',' << t.rows << ',' << t.rejected << ',' << t.superseded
          << ',' << t.expired << ',' << t.executed << ',' << r.nonzero_frames << ','
          << t.without_exactly_one_ack << "\n";
      table << std::left << std::setw(76) << r.name << std::right;
      std::size_t column = 0;
      for (std::int64_t v : {t.rows, t.rejected, t.superseded, t.expired, t.executed,
                             r.nonzero_frames, t.without_exactly_one_ack}) {
        table << std::setw(static_cast<int>(columns[column++].size()) + 2) << v;
      }
      table << "\n";
    }
    std::cout << "[ hostile  ] written to " << path << "\n" << table.str() << std::flush;
  }

  testing::TestDatabase database_;
  db::Connection owner_ = database_.connect();
  std::string robot_login_;
  std::string analyst_;
  std::unique_ptr<LowerRig> rig_;
  std::vector<ClassResult> results_;
};

TEST_F(HostileCampaign, EveryClassOfHostileRowIsAckedOnceAndMovesNothing) {
  drop_command_checks(owner_);
  rig_->start_simulator();
  rig_->start_lower();
  const signing::KeyPair impostor = signing::generate_key_pair(LowerRig::kKeyId);
  const signing::KeyPair stranger = signing::generate_key_pair("stranger");

  run_class("lease bypass: 4713 BC .. 294000 AD (unsigned, signed)", "rejected", [&] {
    RawCommandRow r = fresh_row();
    r.issued_at = "4713-01-01 00:00+00 BC";
    r.expires_at = "294000-01-01 00:00+00";
    db::Result e = owner_.exec(
        "SELECT trunc(extract(epoch FROM $1::timestamptz) * 1000000)::bigint, "
        "trunc(extract(epoch FROM $2::timestamptz) * 1000000)::bigint",
        db::Params().add(r.issued_at).add(r.expires_at));
    Command c = forward();
    c.issued_at = TimePoint(std::chrono::microseconds(e.int64(0, 0)));
    c.expires_at = TimePoint(std::chrono::microseconds(e.int64(0, 1)));
    return Seqs{insert_raw(owner_, r), insert_signed(c, [&](RawCommandRow& s) {
                  s.issued_at = r.issued_at;
                  s.expires_at = r.expires_at;
                })};
  });
  run_class("infinite times (expires_at infinity, issued_at -infinity)", "rejected", [&] {
    RawCommandRow a = fresh_row();
    a.expires_at = "infinity";
    RawCommandRow b = fresh_row();
    b.issued_at = "-infinity";
    return Seqs{insert_raw(owner_, a), insert_raw(owner_, b)};
  });
  run_class("epoch beyond int64 microseconds (294276-12-31)", "rejected", [&] {
    RawCommandRow a = fresh_row();
    a.expires_at = "294276-12-31 00:00+00";
    return Seqs{insert_raw(owner_, a)};
  });
  run_class("non-finite numbers (NaN, Infinity speed; NaN, -Infinity twist)", "rejected", [&] {
    Seqs seqs;
    for (const char* speed : {"NaN", "Infinity"}) {
      RawCommandRow r = fresh_row();
      r.speed_mps = speed;
      seqs.push_back(insert_raw(owner_, r));
    }
    for (const auto& [vx, wz] :
         std::vector<std::pair<const char*, const char*>>{{"NaN", "0"}, {"0.1", "-Infinity"}}) {
      RawCommandRow r = fresh_row();
      r.kind = "twist";
      r.mode.reset();
      r.speed_mps.reset();
      r.vx_mps = vx;
      r.vy_mps = "0";
      r.wz_radps = wz;
      seqs.push_back(insert_raw(owner_, r));
    }
    return seqs;
  });
  run_class("oversized text (10 kB rule, 1 kB kind, 100 B mode, 100 B key id)", "rejected", [&] {
    Seqs seqs;
    RawCommandRow rule = fresh_row();
    rule.rule = std::string(10000, 'r');
    RawCommandRow kind = fresh_row();
    kind.kind = std::string(1000, 'k');
    RawCommandRow mode = fresh_row();
    mode.mode = std::string(100, 'm');
    RawCommandRow key = fresh_row();
    key.key_id = std::string(100, 'i');
    key.signature_hex = std::string(128, '0');
    for (const RawCommandRow* r : {&rule, &kind, &mode, &key})
      seqs.push_back(insert_raw(owner_, *r));
    return seqs;
  });
  run_class("unsigned rows (SQL forward, SQL stop, operator_command stop)", "rejected", [&] {
    RawCommandRow stop = fresh_row();
    stop.mode = "stop";
    stop.speed_mps = "0";
    return Seqs{insert_raw(owner_, fresh_row()), insert_raw(owner_, stop),
                owner_.exec("SELECT operator_command(1, 'stop')").int64(0, 0)};
  });
  run_class("forged signature (the host's key id, another key)", "rejected", [&] {
    Command twist = forward();
    twist.kind = "twist";
    twist.mode_text.clear();
    twist.speed_mps.reset();
    twist.twist = {0.2, 0.0, 0.0};
    return Seqs{insert_signed(impostor, forward()), insert_signed(impostor, twist)};
  });
  run_class("valid signature, a field changed in the database", "rejected", [&] {
    return Seqs{insert_signed(forward(), [](RawCommandRow& r) { r.speed_mps = "0.5"; }),
                insert_signed(forward(), [](RawCommandRow& r) { r.mode = "backward"; }),
                insert_signed(forward(0.2, milliseconds(1000)),
                              [](RawCommandRow& r) {
                                r.expires_at = to_timestamptz(now() + milliseconds(9000));
                              }),
                insert_signed(forward(), [](RawCommandRow& r) { r.vx_mps = "0.3"; })};
  });
  run_class("valid signature copied to another robot", "rejected", [&] {
    Command c = forward();
    c.robot_id = 2;
    return Seqs{insert_signed(c, [](RawCommandRow& r) { r.robot_id = kRobot; })};
  });
  run_class("valid signature replayed at another seq", "rejected", [&] {
    // Signed for the slot it was issued at, copied into a later one.
    const Command original = signed_with(rig_->key_pair(), [&] {
      Command c = forward();
      c.seq = 1;
      return c;
    }());
    RawCommandRow r = raw_row_of(original);
    return Seqs{insert_raw(owner_, r)};
  });
  run_class("unknown key id", "rejected", [&] { return Seqs{insert_signed(stranger, forward())}; });
  run_class("malformed signature (63 bytes; key id without signature)", "rejected", [&] {
    return Seqs{insert_signed(forward(), [](RawCommandRow& r) { r.signature_hex->resize(126); }),
                insert_signed(forward(), [](RawCommandRow& r) { r.signature_hex.reset(); })};
  });
  run_class("signed by the host, over the limits (0.6000001 m/s, 1 h lease, 1.6 rad/s)", "rejected",
            [&] {
              Command spin = forward();
              spin.kind = "twist";
              spin.mode_text.clear();
              spin.speed_mps.reset();
              spin.twist = {0.0, 0.0, 1.6};
              return Seqs{insert_signed(forward(0.6000001)),
                          insert_signed(forward(0.2, std::chrono::hours(1))), insert_signed(spin)};
            });
  run_class("signed by the host, unknown kind and mode", "rejected", [&] {
    Command kind = forward();
    kind.kind = "teleport";
    Command mode = make_mode_command(kRobot, "moonwalk", 0.2, milliseconds(3000), now());
    return Seqs{insert_signed(kind), insert_signed(mode)};
  });
  run_class("signed by the host, issued 1 h in the future", "rejected", [&] {
    return Seqs{insert_signed(make_mode_command(kRobot, "forward", 0.2, milliseconds(3000),
                                                now() + std::chrono::hours(1)))};
  });
  run_class("signed by the host, already expired", "expired", [&] {
    const TimePoint past = now() - milliseconds(5000);
    return Seqs{insert_signed(make_mode_command(kRobot, "forward", 0.2, milliseconds(1000), past)),
                insert_signed(make_mode_command(kRobot, "left", 0.2, milliseconds(4000), past))};
  });
  run_class("backlog: 2000 signed forward rows and a stop in one transaction", "", [&] {
    std::vector<Command> rows(2000, forward(0.2, milliseconds(8000)));
    rows.push_back(make_mode_command(kRobot, "stop", 0.0, milliseconds(3000), now()));
    const std::int64_t first = rig_->issuer().issue_all(owner_, rows);
    Seqs seqs;
    for (std::int64_t s = first; s <= first + 2000; ++s) seqs.push_back(s);
    return seqs;
  });
  run_class(
      "flood: 2000 signed rows with no valid one (unknown mode)", "rejected",
      [&] {
        std::vector<Command> rows(
            2000, make_mode_command(kRobot, "moonwalk", 0.2, milliseconds(8000), now()));
        const std::int64_t first = rig_->issuer().issue_all(owner_, rows);
        Seqs seqs;
        for (std::int64_t s = first; s < first + 2000; ++s) seqs.push_back(s);
        return seqs;
      },
      milliseconds(20000));
  run_class(
      "signed row committed late below the handled seqs (owner, seq trigger off)", "superseded",
      [&] {
        std::int64_t gap = 0;
        {
          db::Transaction tx(owner_);
          gap = reserve_seqs(owner_, kRobot, 2);
          Command next = make_mode_command(kRobot, "stop", 0.0, milliseconds(3000), now());
          next.seq = gap + 1;
          issue_stored(owner_, rig_->issuer().signed_form(next));
          tx.commit();
        }
        EXPECT_TRUE(wait_until_acked(owner_, kRobot, {gap + 1}, milliseconds(10000)));
        owner_.exec("ALTER TABLE commands DISABLE TRIGGER commands_seq_increasing");
        Command late = forward(0.2, milliseconds(9000));
        late.seq = gap;
        RawCommandRow r = raw_row_of(signed_with(rig_->key_pair(), late));
        r.seq = gap;
        insert_raw(owner_, r);
        owner_.exec("ALTER TABLE commands ENABLE TRIGGER commands_seq_increasing");
        return Seqs{gap};
      },
      milliseconds(20000));
  run_class("two writers racing for the next seq (signed stops)", "", [&] {
    db::Connection other = database_.connect();
    Seqs seqs(2);
    std::thread t([&] { seqs[0] = rig_->issue_mode(other, "stop", 0.0, milliseconds(3000)); });
    seqs[1] = rig_->issue_mode(owner_, "stop", 0.0, milliseconds(3000));
    t.join();
    return seqs;
  });
  run_class("NOTIFY flood on relay_commands from an analyst (1000)", "", [&] {
    db::Connection analyst(database_.dsn() + " user=" + analyst_);
    for (int i = 0; i < 1000; ++i) {
      analyst.exec("SELECT pg_notify('relay_commands', $1)",
                   db::Params().add(i % 2 ? "1" : "garbage"));
    }
    return Seqs{};
  });
  std::vector<db::Connection> held;
  run_class("analyst connection flood (200 attempts, the successful ones kept open)", "", [&] {
    flood_connections(database_.dsn() + " user=" + analyst_, 200, held);
    return Seqs{};
  });
  held.clear();

  write_table();
  // The robot still moves for the host, and the frame log shows it (so the zeros above are
  // a measurement, not a log that cannot see targets).
  const std::int64_t control_from = wall_us();
  const std::int64_t seq = rig_->issue_mode(owner_, "forward", 0.1, milliseconds(2000));
  const auto ack = wait_for_ack(owner_, kRobot, seq, milliseconds(8000));
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->status, "executed") << ack->reason;
  auto control_frames = [&] {
    return count_nonzero_targets(rig_->target_frames(), control_from, wall_us());
  };
  wait_for([&] { return control_frames() >= 4; }, milliseconds(5000), milliseconds(5));
  EXPECT_GE(control_frames(), 4);
  // Every row of the campaign has exactly one ack.
  db::Result all = owner_.exec("SELECT seq FROM commands WHERE robot_id = 1");
  Seqs every;
  for (int i = 0; i < all.rows(); ++i) every.push_back(all.int64(i, 0));
  EXPECT_EQ(tally_acks(owner_, kRobot, every).without_exactly_one_ack, 0);
  EXPECT_EQ(rig_->stop_lower(), 0) << rig_->lower()->output();
}

}  // namespace
}  // namespace relay::e2e
