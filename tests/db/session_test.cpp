// Daemon sessions: timeouts and keepalives that a DSN can override, a statement_timeout set as a
// parameter, waits that a descriptor interrupts, and replies that must come within a limit.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <map>
#include <thread>

#include "relay/db/connection.hpp"
#include "relay/db/session_options.hpp"
#include "test_database.hpp"

namespace relay::db {
namespace {

using std::chrono::milliseconds;
using SteadyClock = std::chrono::steady_clock;

std::map<std::string, std::string> as_map(
    const std::vector<std::pair<std::string, std::string>>& v) {
  return {v.begin(), v.end()};
}

TEST(SessionOptions, EveryTimeoutAndKeepaliveGoesToLibpqUnlessTheDsnSetsIt) {
  SessionOptions o;
  o.application_name = "relay-lower robot 1";
  const auto all = as_map(session_keywords(o, "host=db.example dbname=relay"));
  EXPECT_EQ(all.at("connect_timeout"), "3");
  EXPECT_EQ(all.at("keepalives"), "1");
  EXPECT_EQ(all.at("keepalives_idle"), "2");
  EXPECT_EQ(all.at("keepalives_interval"), "1");
  EXPECT_EQ(all.at("keepalives_count"), "3");
  EXPECT_EQ(all.at("tcp_user_timeout"), "3000");
  EXPECT_EQ(all.at("application_name"), "relay-lower robot 1");
  const auto some = as_map(
      session_keywords(o, "postgresql://db.example/relay?connect_timeout=10&tcp_user_timeout=9"));
  EXPECT_EQ(some.count("connect_timeout"), 0u);
  EXPECT_EQ(some.count("tcp_user_timeout"), 0u);
  EXPECT_EQ(some.at("keepalives_idle"), "2");
}

TEST(SessionOptions, ValuesLibpqWouldMisreadAreRefused) {
  SessionOptions o;
  o.connect_timeout = std::chrono::seconds(1);
  EXPECT_THROW(session_keywords(o, ""), std::invalid_argument);
  o = {};
  o.keepalives_count = 0;
  EXPECT_THROW(session_keywords(o, ""), std::invalid_argument);
  o = {};
  o.tcp_user_timeout = milliseconds(0);
  EXPECT_THROW(session_keywords(o, ""), std::invalid_argument);
}

TEST(SessionOptions, TheSessionGetsItsStatementTimeout) {
  testing::TestDatabase database;
  SessionOptions o;
  o.statement_timeout = milliseconds(250);
  Connection conn(database.dsn(), o);
  EXPECT_EQ(conn.exec("SHOW statement_timeout").text(0, 0), "250ms");
  try {
    conn.exec("SELECT pg_sleep(2)");
    FAIL() << "the statement ran past its timeout";
  } catch (const DbError& e) {
    EXPECT_EQ(e.sqlstate(), "57014") << e.what();  // query_canceled
  }
  // The same through the interruptible path.
  const int stop_fd = ::eventfd(0, EFD_CLOEXEC);
  Connection async(database.dsn(), o, stop_fd);
  EXPECT_EQ(async.exec("SHOW statement_timeout").text(0, 0), "250ms");
  EXPECT_THROW(async.exec("SELECT pg_sleep(2)"), DbError);
  EXPECT_EQ(async.exec("SELECT 1 + $1::int", Params().add(41)).int64(0, 0), 42);
  ::close(stop_fd);
}

TEST(InterruptibleConnection, AReplyThatDoesNotComeInTimeClosesTheConnection) {
  testing::TestDatabase database;
  SessionOptions o;
  o.statement_timeout = milliseconds(0);  // the server would wait; the client may not
  const int stop_fd = ::eventfd(0, EFD_CLOEXEC);
  Connection conn(database.dsn(), o, stop_fd);
  conn.set_reply_limit(milliseconds(200));
  const auto t0 = SteadyClock::now();
  try {
    conn.exec("SELECT pg_sleep(5)");
    FAIL() << "no limit";
  } catch (const Interrupted&) {
    FAIL() << "nobody interrupted";
  } catch (const ConnectionError& e) {
    EXPECT_NE(std::string(e.what()).find("no reply within 200 ms"), std::string::npos) << e.what();
  }
  EXPECT_LT(SteadyClock::now() - t0, milliseconds(4000));
  EXPECT_FALSE(conn.ok());
  ::close(stop_fd);
}

TEST(InterruptibleConnection, TheStopDescriptorEndsAWaitAtOnce) {
  testing::TestDatabase database;
  SessionOptions o;
  o.statement_timeout = milliseconds(0);
  const int stop_fd = ::eventfd(0, EFD_CLOEXEC);
  Connection conn(database.dsn(), o, stop_fd);
  std::thread stopper([stop_fd] {
    std::this_thread::sleep_for(milliseconds(200));
    const std::uint64_t one = 1;
    EXPECT_EQ(::write(stop_fd, &one, sizeof one), static_cast<ssize_t>(sizeof one));
  });
  const auto t0 = SteadyClock::now();
  EXPECT_THROW(conn.exec("SELECT pg_sleep(10)"), Interrupted);
  stopper.join();
  EXPECT_LT(SteadyClock::now() - t0, milliseconds(5000));
  ::close(stop_fd);
}

// A server that accepts TCP but never answers: the connect gives up after connect_timeout
// (enforced by us on the non-blocking path, where libpq does not) or when told to stop.
TEST(InterruptibleConnection, AConnectToASilentServerEndsAtItsTimeoutOrWhenStopped) {
  const int listener = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(listener, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(listener, 4), 0);
  socklen_t len = sizeof addr;
  ASSERT_EQ(::getsockname(listener, reinterpret_cast<sockaddr*>(&addr), &len), 0);
  const std::string dsn = "host=127.0.0.1 port=" + std::to_string(ntohs(addr.sin_port)) +
                          " dbname=relay user=nobody sslmode=disable";
  SessionOptions o;
  o.connect_timeout = std::chrono::seconds(2);
  const int stop_fd = ::eventfd(0, EFD_CLOEXEC);
  auto t0 = SteadyClock::now();
  try {
    Connection conn(dsn, o, stop_fd);
    FAIL() << "connected to a server that never answers";
  } catch (const Interrupted&) {
    FAIL() << "nobody interrupted";
  } catch (const ConnectionError& e) {
    EXPECT_NE(std::string(e.what()).find("no answer within 2 s"), std::string::npos) << e.what();
  }
  const auto took = SteadyClock::now() - t0;
  EXPECT_GE(took, milliseconds(1900));
  EXPECT_LT(took, milliseconds(6000));

  std::thread stopper([stop_fd] {
    std::this_thread::sleep_for(milliseconds(200));
    const std::uint64_t one = 1;
    EXPECT_EQ(::write(stop_fd, &one, sizeof one), static_cast<ssize_t>(sizeof one));
  });
  t0 = SteadyClock::now();
  EXPECT_THROW(Connection(dsn, o, stop_fd), Interrupted);
  EXPECT_LT(SteadyClock::now() - t0, milliseconds(1900));
  stopper.join();
  ::close(stop_fd);
  ::close(listener);
}

}  // namespace
}  // namespace relay::db
