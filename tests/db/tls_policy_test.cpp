// The TLS checks a daemon makes before it connects, and how a failed connect is read.
#include "relay/db/tls_policy.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace relay::db {
namespace {

namespace fs = std::filesystem;

class TlsPolicy : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("relay-tls-policy-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    for (const char* name : {"ca.crt", "robot.crt", "robot.key"}) {
      std::ofstream(dir_ / name) << "-----BEGIN PLACEHOLDER-----\n";
    }
    fs::permissions(dir_ / "robot.key", fs::perms::owner_read | fs::perms::owner_write);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string tls_dsn(const std::string& host) const {
    return "host=" + host + " dbname=relay user=relay_robot_1_login sslmode=verify-full " +
           "sslrootcert=" + (dir_ / "ca.crt").string() +
           " sslcert=" + (dir_ / "robot.crt").string() + " sslkey=" + (dir_ / "robot.key").string();
  }

  fs::path dir_;
};

TEST_F(TlsPolicy, LocalSessionsNeedNoTls) {
  EXPECT_EQ(tls_configuration_problem("host=/tmp/socket dbname=relay"), std::nullopt);
  EXPECT_EQ(tls_configuration_problem("host=127.0.0.1 dbname=relay"), std::nullopt);
  EXPECT_EQ(tls_configuration_problem("host=localhost dbname=relay sslmode=disable"), std::nullopt);
  EXPECT_EQ(tls_configuration_problem("postgresql:///relay?host=/run/pg"), std::nullopt);
}

TEST_F(TlsPolicy, ARemoteServerNeedsVerifyFull) {
  EXPECT_EQ(tls_configuration_problem(tls_dsn("10.213.7.1")), std::nullopt);
  for (const char* mode : {"disable", "prefer", "require", "verify-ca"}) {
    const auto problem =
        tls_configuration_problem("host=db.example dbname=relay sslmode=" + std::string(mode));
    ASSERT_TRUE(problem) << mode;
    EXPECT_NE(problem->find("is remote but sslmode is " + std::string(mode)), std::string::npos)
        << *problem;
  }
  // No sslmode at all is libpq's "prefer": plaintext if the server allows it.
  ASSERT_TRUE(tls_configuration_problem("host=db.example dbname=relay"));
  // One remote entry in a host list is enough to need it.
  ASSERT_TRUE(tls_configuration_problem("host=/tmp,db.example dbname=relay sslmode=require"));
  ASSERT_TRUE(tls_configuration_problem("hostaddr=10.1.2.3 dbname=relay"));
}

TEST_F(TlsPolicy, MissingOrUnreadableFilesAreNamed) {
  fs::remove(dir_ / "ca.crt");
  auto problem = tls_configuration_problem(tls_dsn("db.example"));
  ASSERT_TRUE(problem);
  EXPECT_NE(problem->find("sslrootcert"), std::string::npos) << *problem;
  EXPECT_NE(problem->find("ca.crt"), std::string::npos) << *problem;
  std::ofstream(dir_ / "ca.crt") << "x";
  fs::remove(dir_ / "robot.crt");
  problem = tls_configuration_problem(tls_dsn("db.example"));
  ASSERT_TRUE(problem);
  EXPECT_NE(problem->find("sslcert"), std::string::npos) << *problem;
}

TEST_F(TlsPolicy, AKeyOthersCanReadIsRefused) {
  fs::permissions(dir_ / "robot.key", fs::perms::owner_read | fs::perms::owner_write |
                                          fs::perms::group_read | fs::perms::others_read);
  const auto problem = tls_configuration_problem(tls_dsn("db.example"));
  ASSERT_TRUE(problem);
  EXPECT_NE(problem->find("accessible by others (mode 0644)"), std::string::npos) << *problem;
}

TEST_F(TlsPolicy, ACertificateWithoutItsKeyIsRefused) {
  const auto problem = tls_configuration_problem(
      "host=db.example dbname=relay sslmode=verify-full sslrootcert=" + (dir_ / "ca.crt").string() +
      " sslcert=" + (dir_ / "robot.crt").string());
  ASSERT_TRUE(problem);
  EXPECT_NE(problem->find("without sslkey"), std::string::npos) << *problem;
}

TEST(ConnectFailure, TellsConfigurationFromRefusalFromAnOutage) {
  EXPECT_EQ(classify_connect_failure(
                "cannot connect to host=x: server certificate for \"db.relay-lab\" does not match "
                "host name \"wrong.name\""),
            ConnectFailure::kConfiguration);
  EXPECT_EQ(classify_connect_failure("SSL error: certificate verify failed"),
            ConnectFailure::kConfiguration);
  EXPECT_EQ(classify_connect_failure(
                "private key file \"/k\" has group or world access; file must have permissions "
                "u=rw (0600) or less if owned by the current user"),
            ConnectFailure::kConfiguration);
  EXPECT_EQ(classify_connect_failure("SSL error: tlsv1 alert unknown ca"),
            ConnectFailure::kRefused);
  EXPECT_EQ(classify_connect_failure("SSL error: sslv3 alert certificate expired"),
            ConnectFailure::kRefused);
  EXPECT_EQ(classify_connect_failure(
                "FATAL:  certificate authentication failed for user \"relay_robot_1_login\""),
            ConnectFailure::kRefused);
  EXPECT_EQ(classify_connect_failure("FATAL:  no pg_hba.conf entry for host \"10.0.0.3\""),
            ConnectFailure::kRefused);
  EXPECT_EQ(classify_connect_failure("connection to server at \"10.0.0.1\", port 5432 failed: "
                                     "Connection refused"),
            ConnectFailure::kTransient);
  EXPECT_EQ(classify_connect_failure("cannot connect to x: no answer within 3 s"),
            ConnectFailure::kTransient);
  EXPECT_EQ(classify_connect_failure("FATAL:  the database system is starting up"),
            ConnectFailure::kTransient);
}

}  // namespace
}  // namespace relay::db
