#include "relay/db/migrator.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "test_database.hpp"

namespace relay {
namespace {

namespace fs = std::filesystem;

// A private copy of the schema directory that a test may edit.
class SchemaCopy {
 public:
  SchemaCopy() : dir_(fs::temp_directory_path() / ("relay_schema_" + testing::unique_suffix())) {
    fs::create_directories(dir_);
    for (const auto& e : fs::directory_iterator(RELAY_SCHEMA_DIR_FOR_TESTS)) {
      fs::copy_file(e.path(), dir_ / e.path().filename());
    }
  }
  ~SchemaCopy() { fs::remove_all(dir_); }
  const fs::path& dir() const { return dir_; }
  void write(const std::string& file, const std::string& sql) const {
    std::ofstream(dir_ / file) << sql;
  }
  void append(const std::string& file, const std::string& sql) const {
    std::ofstream(dir_ / file, std::ios::app) << sql;
  }

 private:
  fs::path dir_;
};

TEST(Migrator, FreshDatabaseGetsEveryMigrationThenRerunIsNoOp) {
  testing::TestDatabase database(/*migrated=*/false);
  db::Connection conn = database.connect();
  db::Migrator migrator(RELAY_SCHEMA_DIR_FOR_TESTS);
  ASSERT_GE(migrator.migrations().size(), 3u);

  const std::vector<int> first = migrator.migrate(conn);
  EXPECT_EQ(first.size(), migrator.migrations().size());
  EXPECT_EQ(first.front(), 1);
  const auto applied = migrator.applied(conn);
  ASSERT_EQ(applied.size(), migrator.migrations().size());
  EXPECT_EQ(applied[0].name, "001_core.sql");
  EXPECT_EQ(applied[0].checksum.size(), 64u);  // hex SHA-256

  EXPECT_TRUE(migrator.migrate(conn).empty());
  EXPECT_EQ(conn.exec("SELECT count(*) FROM schema_migrations").int64(0, 0),
            static_cast<std::int64_t>(migrator.migrations().size()));
}

TEST(Migrator, EditedFileIsRefusedAndNothingChanges) {
  testing::TestDatabase database(false);
  db::Connection conn = database.connect();
  SchemaCopy schema;
  db::Migrator(schema.dir()).migrate(conn);

  schema.append("001_core.sql", "\n-- edited after being applied\n");
  schema.write("099_later.sql", "CREATE TABLE should_not_exist (x int);");
  try {
    db::Migrator(schema.dir()).migrate(conn);
    FAIL() << "an edited migration was accepted";
  } catch (const db::MigrationRefused& e) {
    EXPECT_NE(std::string(e.what()).find("001_core.sql"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("checksum"), std::string::npos) << e.what();
  }
  EXPECT_EQ(conn.exec("SELECT to_regclass('should_not_exist') IS NULL").text(0, 0), "t");
}

TEST(Migrator, TamperedRecordedChecksumIsRefused) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  conn.exec("UPDATE schema_migrations SET checksum = 'feedface' WHERE version = 2");
  EXPECT_THROW(db::Migrator(RELAY_SCHEMA_DIR_FOR_TESTS).migrate(conn), db::MigrationRefused);
}

TEST(Migrator, MigrationFromANewerBuildIsRefused) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  conn.exec(
      "INSERT INTO schema_migrations (version, name, checksum) VALUES (900, '900_x.sql', 'x')");
  EXPECT_THROW(db::Migrator(RELAY_SCHEMA_DIR_FOR_TESTS).migrate(conn), db::MigrationRefused);
}

TEST(Migrator, FailingMigrationLeavesNoTraceAndNamesTheFile) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  SchemaCopy schema;
  // Past any real migration, so it runs last.
  schema.write("900_broken.sql", "CREATE TABLE half_done (x int);\nSELECT no_such_function();\n");
  try {
    db::Migrator(schema.dir()).migrate(conn);
    FAIL() << "a broken migration was applied";
  } catch (const db::DbError& e) {
    EXPECT_NE(std::string(e.what()).find("900_broken.sql"), std::string::npos) << e.what();
    EXPECT_EQ(e.sqlstate(), "42883");
  }
  EXPECT_EQ(conn.exec("SELECT to_regclass('half_done') IS NULL").text(0, 0), "t");
  EXPECT_EQ(conn.exec("SELECT count(*) FROM schema_migrations WHERE version = 900").int64(0, 0), 0);
}

TEST(Migrator, BadlyNamedFileIsRejected) {
  SchemaCopy schema;
  schema.write("4-oops.sql", "SELECT 1;");
  EXPECT_THROW(db::Migrator{schema.dir()}, std::runtime_error);
  EXPECT_THROW(db::Migrator{"/nonexistent/schema"}, std::runtime_error);
}

}  // namespace
}  // namespace relay
