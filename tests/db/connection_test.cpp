#include <gtest/gtest.h>

#include <filesystem>
#include <thread>

#include "process.hpp"
#include "relay/db/dsn.hpp"
#include "relay/db/transaction.hpp"
#include "test_database.hpp"

namespace relay {
namespace {

TEST(Connection, UnreachableServerGivesClearErrorWithoutPassword) {
  try {
    db::Connection conn(
        "host=127.0.0.1 port=1 dbname=relay user=robot password=hunter2 "
        "connect_timeout=2");
    FAIL() << "connected to port 1";
  } catch (const db::ConnectionError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("cannot connect to"), std::string::npos) << what;
    EXPECT_NE(what.find("port=1"), std::string::npos) << what;
    EXPECT_EQ(what.find("hunter2"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "error spans lines: " << what;
  }
}

TEST(Connection, RedactsPasswordsInEveryDsnForm) {
  EXPECT_EQ(db::redact_dsn("host=h password=s3cret dbname=d").find("s3cret"), std::string::npos);
  EXPECT_EQ(db::redact_dsn("postgresql://u:s3cret@h/d").find("s3cret"), std::string::npos);
  EXPECT_EQ(db::redact_dsn("host='unterminated password=s3cret"), "<unparseable DSN>");
}

TEST(Connection, ServerErrorsCarrySqlstateAndContext) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  try {
    conn.exec("SELECT * FROM no_such_table");
    FAIL();
  } catch (const db::DbError& e) {
    EXPECT_EQ(e.sqlstate(), "42P01");
    EXPECT_NE(std::string(e.what()).find("no_such_table"), std::string::npos);
  }
  EXPECT_THROW(conn.exec_prepared("never_prepared", {}), db::DbError);
}

TEST(Connection, ParametersAreNeverSplicedIntoSql) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  const std::string hostile = "x'); DROP TABLE commands; --";
  db::Result r = conn.exec("SELECT $1::text", db::Params().add(hostile));
  EXPECT_EQ(r.text(0, 0), hostile);
  EXPECT_EQ(conn.exec("SELECT to_regclass('commands') IS NOT NULL").text(0, 0), "t");
}

TEST(Connection, NotificationArrivesAfterCommitOnly) {
  testing::TestDatabase database;
  db::Connection listener = database.connect();
  listener.listen("relay_commands");
  db::Connection writer = database.connect();
  db::Transaction tx(writer);
  writer.exec(
      "INSERT INTO commands (robot_id, seq, expires_at, kind, mode) "
      "VALUES (7, 1, now() + interval '1 s', 'mode', 'forward')");
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(listener.next_notification().has_value());
  tx.commit();
  std::optional<db::Notification> n;
  for (int i = 0; i < 100 && !n; ++i) {
    n = listener.next_notification();
    if (!n) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(n.has_value());
  EXPECT_EQ(n->channel, "relay_commands");
  EXPECT_EQ(n->payload, "7");
}

TEST(Connection, RecoversAfterServerRestart) {
  testing::PrivateCluster cluster;
  db::Connection conn(cluster.dsn());
  conn.prepare("two", "SELECT 1 + $1::int");
  conn.listen("relay_commands");
  EXPECT_EQ(conn.exec_prepared("two", db::Params().add(1)).int64(0, 0), 2);

  ASSERT_EQ(cluster.run("restart"), 0);

  EXPECT_THROW(conn.exec_prepared("two", db::Params().add(1)), db::ConnectionError);
  EXPECT_FALSE(conn.ok());
  int retries = 0;
  conn.reconnect({std::chrono::milliseconds(50), std::chrono::milliseconds(500), 2.0, 40},
                 [&](int, const std::string&) { ++retries; });
  EXPECT_TRUE(conn.ok());
  // The prepared statement and the LISTEN come back with the session.
  EXPECT_EQ(conn.exec_prepared("two", db::Params().add(2)).int64(0, 0), 3);
  db::Connection other(cluster.dsn());
  other.exec("NOTIFY relay_commands, 'after-restart'");
  std::optional<db::Notification> n;
  for (int i = 0; i < 100 && !n; ++i) {
    n = conn.next_notification();
    if (!n) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(n.has_value());
  EXPECT_EQ(n->payload, "after-restart");
}

TEST(Connection, ConnectWithRetryGivesUpAfterItsAttempts) {
  int retries = 0;
  EXPECT_THROW(
      db::connect_with_retry("host=127.0.0.1 port=1 connect_timeout=1",
                             {std::chrono::milliseconds(1), std::chrono::milliseconds(2), 2.0, 3},
                             [&](int, const std::string&) { ++retries; }),
      db::ConnectionError);
  EXPECT_EQ(retries, 2);
}

}  // namespace
}  // namespace relay
