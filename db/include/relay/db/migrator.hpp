#pragma once

#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "relay/db/connection.hpp"

namespace relay::db {

// One forward-only schema file, `NNN_name.sql`.
struct Migration {
  int version = 0;
  std::string name;  // file name
  std::string sql;
};

struct AppliedMigration {
  int version = 0;
  std::string name;
  std::string checksum;
};

// The database's recorded history does not match the files: edited after being applied, or
// applied by a newer build. Nothing is changed when this is thrown.
class MigrationRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Applies schema/NNN_*.sql in order, each in its own transaction, recording version, name and
// SHA-256 checksum in `schema_migrations`. Re-running is a no-op. Concurrent migrators
// serialize on an advisory lock.
class Migrator {
 public:
  explicit Migrator(std::filesystem::path directory);

  // The directory used when none is given: the installed share directory, else the source tree.
  static std::filesystem::path default_directory();

  const std::vector<Migration>& migrations() const { return migrations_; }

  // Returns the versions applied by this call (empty when already up to date).
  std::vector<int> migrate(Connection& conn,
                           const std::function<void(const Migration&)>& on_apply = {});
  std::vector<AppliedMigration> applied(Connection& conn);

 private:
  void verify(Connection& conn, const std::vector<AppliedMigration>& applied);

  std::filesystem::path directory_;
  std::vector<Migration> migrations_;
};

}  // namespace relay::db
