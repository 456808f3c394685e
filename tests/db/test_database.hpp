#pragma once

#include <string>

#include "relay/db/connection.hpp"

namespace relay::testing {

// The embedded cluster's admin DSN ($RELAY_TEST_ADMIN_DSN overrides it).
std::string admin_dsn();
// `dsn` with dbname replaced.
std::string with_database(const std::string& dsn, const std::string& dbname);

// A database of its own for one test, created empty (optionally migrated) and dropped at the end.
class TestDatabase {
 public:
  explicit TestDatabase(bool migrated = true);
  TestDatabase(const TestDatabase&) = delete;
  TestDatabase& operator=(const TestDatabase&) = delete;
  ~TestDatabase();

  const std::string& dsn() const { return dsn_; }
  const std::string& name() const { return name_; }
  db::Connection connect() const { return db::Connection(dsn_); }

 private:
  std::string name_;
  std::string dsn_;
};

// A PostgreSQL cluster of the test's own (deploy/pg-local with a private RELAY_PG_DIR), so that
// stopping or restarting it cannot disturb other tests. Removed with all its files at the end.
class PrivateCluster {
 public:
  PrivateCluster();
  PrivateCluster(const PrivateCluster&) = delete;
  PrivateCluster& operator=(const PrivateCluster&) = delete;
  ~PrivateCluster();

  // Runs deploy/pg-local VERB for this cluster; returns its last output line.
  int run(const std::string& verb) const;
  const std::string& dsn() const { return dsn_; }

 private:
  std::string dir_;
  std::string dsn_;
};

// A unique lowercase suffix for names that must not collide across tests and runs.
std::string unique_suffix();

}  // namespace relay::testing
