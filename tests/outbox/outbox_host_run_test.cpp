// Host runs: the counters the outbox records agree with what is stored, and a run that ends
// without a clean stop leaves its lost scans visible and its seqs unused by the next run.
#include <gtest/gtest.h>

#include <memory>

#include "outbox_test_support.hpp"
#include "relay/outbox/outbox.hpp"
#include "test_database.hpp"
#include "test_login.hpp"

namespace relay::outbox {
namespace {

using test::command;
using test::count;
using test::scan;
using test::wait_for;

// Each test: a migrated database of its own, the host login the outbox writes as, the owner.
class OutboxHostRun : public test::OutboxDatabase {};

struct RunRow {
  bool clean = false;
  std::int64_t assigned = 0, stored = 0, missing = 0, written = 0, dropped = -1;
};

RunRow run_row(db::Connection& conn, const HostRun& run) {
  db::Result r = conn.exec(
      "SELECT clean, scans_assigned, scans_stored, scans_missing, scans_written, "
      "coalesce(scans_dropped, -1) FROM host_run_scans WHERE robot_id = $1 AND run_id = $2",
      db::Params().add(run.robot_id).add(run.run_id));
  EXPECT_EQ(r.rows(), 1);
  if (r.rows() != 1) return {};
  return {r.text(0, 0) == "t", r.int64(0, 1), r.int64(0, 2),
          r.int64(0, 3),       r.int64(0, 4), r.int64(0, 5)};
}

// A constraint trigger checked at COMMIT, so the failure comes after every statement of the
// transaction succeeded: `condition` decides which scan row fails and how.
void fail_scans_at_commit(db::Connection& owner, const std::string& condition,
                          const std::string& errcode) {
  // Both strings are fixed text from the tests below.
  owner.exec(
      "CREATE SEQUENCE scan_commits; GRANT USAGE ON SEQUENCE scan_commits TO PUBLIC;"
      "CREATE FUNCTION fail_scan_commit() RETURNS trigger LANGUAGE plpgsql SECURITY DEFINER AS "
      "$$ BEGIN IF " +
      condition +
      " THEN RAISE EXCEPTION 'simulated failure at commit' "
      "USING ERRCODE = '" +
      errcode +
      "'; END IF; RETURN NULL; END $$;"
      "CREATE CONSTRAINT TRIGGER fail_scan_commit AFTER INSERT ON laser_scan_data DEFERRABLE "
      "INITIALLY DEFERRED FOR EACH ROW EXECUTE FUNCTION fail_scan_commit()");
}

TEST_F(OutboxHostRun, ACleanStopRecordsCountersThatAgreeWithTheStoredScans) {
  OutboxOptions options = writer_options();
  options.max_sensor_rows = 300;
  options.run = start_host_run(owner, 2);
  Outbox outbox(options);
  // 2000 scans queued before the writer runs: the oldest 1700 are displaced by the bound.
  for (int i = 0; i < 2000; ++i) outbox.push(scan(options.run->first_scan_seq + i, 10, 2));
  outbox.push(command("a", 2));
  outbox.push(command("b", 2));
  outbox.start();
  outbox.stop();
  const OutboxCounters c = outbox.counters();
  EXPECT_TRUE(c.run_stopped);
  EXPECT_EQ(c.scans_written, 300);
  EXPECT_EQ(c.dropped_scans, 1700);
  const RunRow row = run_row(owner, *options.run);
  EXPECT_TRUE(row.clean);
  EXPECT_EQ(row.assigned, 2000);
  EXPECT_EQ(row.stored, 300);
  EXPECT_EQ(row.written, 300);
  EXPECT_EQ(row.written, count(owner, "laser_scans"));
  EXPECT_EQ(row.dropped, 1700);
  EXPECT_EQ(row.missing, row.dropped);
  EXPECT_EQ(owner
                .exec("SELECT commands_written FROM host_runs WHERE run_id = $1",
                      db::Params().add(options.run->run_id))
                .int64(0, 0),
            2);
}

TEST_F(OutboxHostRun, ACommitThatFailsIsRetriedAndItsScansCountedOnce) {
  fail_scans_at_commit(owner, "nextval('scan_commits') = 1", "connection_failure");
  OutboxOptions options = writer_options();
  options.reconnect.initial = std::chrono::milliseconds(10);
  options.run = start_host_run(owner, 1);
  Outbox outbox(options);
  for (int i = 0; i < 5; ++i) outbox.push(scan(options.run->first_scan_seq + i, 10));
  outbox.start();
  ASSERT_TRUE(wait_for([&] { return outbox.counters().queued == 0; }));
  outbox.stop();
  EXPECT_GE(owner.exec("SELECT last_value FROM scan_commits").int64(0, 0), 2);
  EXPECT_EQ(count(owner, "laser_scans"), 5);
  EXPECT_EQ(outbox.counters().scans_written, 5);
  const RunRow row = run_row(owner, *options.run);
  EXPECT_EQ(row.written, 5);
  EXPECT_EQ(row.missing, 0);
  EXPECT_TRUE(row.clean);
}

TEST_F(OutboxHostRun, AScanRefusedAtCommitIsLostAloneAndCountedAsDropped) {
  OutboxOptions options = writer_options();
  options.run = start_host_run(owner, 1);
  const std::int64_t bad = options.run->first_scan_seq + 2;
  fail_scans_at_commit(owner, "NEW.scan_seq = " + std::to_string(bad), "check_violation");
  Outbox outbox(options);
  for (int i = 0; i < 5; ++i) outbox.push(scan(options.run->first_scan_seq + i, 10));
  outbox.start();
  outbox.stop();
  EXPECT_EQ(count(owner, "laser_scans"), 4);
  EXPECT_EQ(outbox.counters().scans_written, 4);
  EXPECT_EQ(outbox.counters().rejected_scans, 1);
  const RunRow row = run_row(owner, *options.run);
  EXPECT_TRUE(row.clean);
  EXPECT_EQ(row.written, 4);
  EXPECT_EQ(row.missing, 1);
  EXPECT_EQ(row.dropped, 1);
}

TEST_F(OutboxHostRun, AnOutboxAbandonedWithItsDatabaseGoneLeavesAnUncleanRunTheNextStartsAfter) {
  OutboxOptions options = writer_options();
  options.flush_period = std::chrono::seconds(60);  // one sensor transaction, then none
  options.run = start_host_run(owner, 1);
  auto outbox = std::make_unique<Outbox>(options);
  for (int i = 0; i < 1000; ++i) outbox->push(scan(options.run->first_scan_seq + i, 10));
  outbox->start();
  // The first transaction stores one batch (400 rows) and records all 1000 as assigned.
  ASSERT_TRUE(wait_for([&] { return outbox->counters().scans_written == 400; }));
  // The database goes away for this host: its session ends and it cannot log in again.
  owner.exec("ALTER ROLE " + writer.name() + " NOLOGIN");
  owner.exec("SELECT pg_terminate_backend(pid) FROM pg_stat_activity WHERE usename = $1",
             db::Params().add(writer.name()));
  outbox.reset();

  const RunRow row = run_row(owner, *options.run);
  EXPECT_FALSE(row.clean);
  EXPECT_EQ(row.assigned, 1000);
  EXPECT_EQ(row.stored, 400);
  EXPECT_EQ(row.written, 400);
  EXPECT_EQ(row.missing, 600);
  const HostRun next = start_host_run(owner, 1);
  EXPECT_EQ(next.run_id, options.run->run_id + 1);
  EXPECT_EQ(next.first_scan_seq, options.run->first_scan_seq + 1000);
}

}  // namespace
}  // namespace relay::outbox
