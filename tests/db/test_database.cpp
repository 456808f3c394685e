#include "test_database.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "process.hpp"
#include "relay/db/migrator.hpp"

namespace relay::testing {

std::string admin_dsn() {
  if (const char* env = std::getenv("RELAY_TEST_ADMIN_DSN"); env != nullptr && *env != '\0') {
    return env;
  }
  const ProcessResult r = run_process(std::string(RELAY_PG_LOCAL_SCRIPT) + " dsn");
  if (r.exit_code != 0 || r.output.empty()) {
    throw std::runtime_error("the embedded cluster is not running (deploy/pg-local start): " +
                             r.output);
  }
  std::string dsn = r.output;
  while (!dsn.empty() && (dsn.back() == '\n' || dsn.back() == '\r')) dsn.pop_back();
  return dsn;
}

std::string with_database(const std::string& dsn, const std::string& dbname) {
  return dsn + " dbname=" + dbname;  // a later keyword wins in a libpq conninfo string
}

std::string unique_suffix() {
  static std::atomic<int> counter{0};
  const auto now = std::chrono::steady_clock::now().time_since_epoch().count();
  return std::to_string(::getpid()) + "_" + std::to_string(now % 1000000) + "_" +
         std::to_string(counter++);
}

TestDatabase::TestDatabase(bool migrated) : name_("relay_test_" + unique_suffix()) {
  const std::string admin = admin_dsn();
  db::Connection conn(admin);
  // CREATE DATABASE takes an identifier, which cannot be a parameter; the name is ours.
  conn.exec("CREATE DATABASE " + name_);
  dsn_ = with_database(admin, name_);
  if (migrated) {
    db::Connection c(dsn_);
    db::Migrator(RELAY_SCHEMA_DIR_FOR_TESTS).migrate(c);
  }
}

TestDatabase::~TestDatabase() {
  try {
    db::Connection conn(admin_dsn());
    conn.exec("DROP DATABASE IF EXISTS " + name_ + " WITH (FORCE)");
  } catch (const std::exception&) {
    // A test that broke the server leaves the database behind; the next cluster init drops it.
  }
}

}  // namespace relay::testing

namespace relay::testing {

PrivateCluster::PrivateCluster()
    : dir_(std::filesystem::temp_directory_path() / ("relay_pg_" + unique_suffix())) {
  const ProcessResult r =
      run_process("RELAY_PG_DIR='" + dir_ + "' " RELAY_PG_LOCAL_SCRIPT " start | tail -n 1");
  if (r.exit_code != 0) throw std::runtime_error("pg-local start failed: " + r.output);
  dsn_ = r.output.substr(0, r.output.find('\n'));
}

PrivateCluster::~PrivateCluster() {
  run("stop");
  const std::string location = dir_ + "/cluster-location";
  run_process("rm -rf \"$(cat '" + location + "')\" '" + dir_ + "'");
}

int PrivateCluster::run(const std::string& verb) const {
  return run_process("RELAY_PG_DIR='" + dir_ + "' " RELAY_PG_LOCAL_SCRIPT " " + verb).exit_code;
}

}  // namespace relay::testing
