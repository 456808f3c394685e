#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "process.hpp"
#include "test_database.hpp"

namespace relay {
namespace {

testing::ProcessResult relay_db(const std::string& args) {
  return testing::run_process(std::string(RELAY_DB_BINARY) + " " + args);
}

std::string quoted(const std::string& s) {
  return "'" + s + "'";
}

int line_count(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

TEST(RelayDbCli, RejectsUnknownFlagsAndBadValuesWithOneLineAndExit2) {
  for (const std::string& args :
       {std::string("migrate --frobnicate"), std::string("query --nope"),
        std::string("query no-such-query"), std::string("bench writes --transmissions 0"),
        std::string("bench writes --transmissions many"),
        std::string("bench writes --methods bogus"), std::string("bench writes --psql maybe"),
        std::string("bench writes --transmissions 2 --paper1-transmissions 3"),
        std::string("bench reads"), std::string("query command-latency --format xml"),
        std::string("bench latency --count 0"), std::string("bench latency --count lots"),
        std::string("bench latency --modes warp"), std::string("bench latency --robot-id 0"),
        std::string("bench latency --frobnicate"), std::string("migrate --log-level loud"),
        std::string("query command-latency --robot seven"), std::string("nonsense"),
        std::string("")}) {
    const auto r = relay_db(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.output;
    EXPECT_EQ(line_count(r.output), 1) << args << ": " << r.output;
    EXPECT_EQ(r.output.rfind("relay-db: error: ", 0), 0u) << args << ": " << r.output;
  }
}

TEST(RelayDbCli, UnreachableDatabaseFailsWithExit1AndNoPassword) {
  const auto r =
      relay_db("migrate --db 'host=127.0.0.1 port=1 password=topsecret connect_timeout=2'");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(line_count(r.output), 1) << r.output;
  EXPECT_EQ(r.output.find("topsecret"), std::string::npos) << r.output;
}

TEST(RelayDbCli, MigrateThenQueryAsTableAndCsv) {
  testing::TestDatabase database(false);
  auto r = relay_db("migrate --db " + quoted(database.dsn()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = relay_db("migrate --db " + quoted(database.dsn()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("up to date"), std::string::npos) << r.output;

  db::Connection conn = database.connect();
  conn.exec(
      "INSERT INTO laser_scans (robot_id, scan_seq, sensor_time_ms, host_time, start_step, "
      "end_step, ranges_mm) VALUES (4, 1, 0, '2026-05-01 10:00:00+00', 0, 2, '{900,400,19}')");
  r = relay_db("query nearest-obstacle --robot 4 --format csv --db " + quoted(database.dsn()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("second,nearest_mm,step,angle_deg,scans"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(",400,1,"), std::string::npos) << r.output;
  r = relay_db("query scans-per-minute --robot 4 --db " + quoted(database.dsn()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("(1 row)"), std::string::npos) << r.output;
}

TEST(RelayDbCli, MigrateRefusesTamperedHistoryWithExit3) {
  testing::TestDatabase database;
  database.connect().exec("UPDATE schema_migrations SET checksum = 'x' WHERE version = 1");
  const auto r = relay_db("migrate --db " + quoted(database.dsn()));
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("001_core.sql"), std::string::npos) << r.output;
}

TEST(RelayDbCli, BenchWritesStoresEveryRowAndWritesCsvAndPng) {
  testing::TestDatabase database;
  const auto out =
      std::filesystem::temp_directory_path() / ("relay_bench_" + testing::unique_suffix());
  const auto r = relay_db(
      "bench writes --transmissions 2 --paper1-transmissions 1 --rows 60 --methods all "
      "--record-robot 5 --out " +
      quoted(out.string()) + " --db " + quoted(database.dsn()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("synchronous_commit="), std::string::npos);
  for (const char* method : {"paper1", "paper2", "copy", "pipeline", "array-row", "psql-copy"}) {
    const std::string needle = std::string(" ").append(method).append(" ");
    EXPECT_NE(r.output.find(needle), std::string::npos) << method << "\n" << r.output;
  }
  std::ifstream raw(out / "transmissions.csv");
  std::string line;
  int lines = 0;
  while (std::getline(raw, line)) ++lines;
  EXPECT_EQ(lines, 1 + 1 + 2 * 9);  // header, paper1 once, 2 x (8 other methods + psql)
  EXPECT_GT(std::filesystem::file_size(out / "bench-writes.png"), 1000u);
  // The benchmark works in its own schema and leaves the recorded history alone, apart from the
  // scans it was asked to record.
  db::Connection conn = database.connect();
  EXPECT_EQ(conn.exec("SELECT count(*) FROM public.laser_points").int64(0, 0), 0);
  EXPECT_EQ(conn.exec("SELECT count(*), min(cardinality(ranges_mm)) FROM laser_scans WHERE "
                      "robot_id = 5")
                .text(0, 0),
            "2");
  EXPECT_EQ(conn.exec("SELECT count(*) FROM relay_bench.laser_points").int64(0, 0), 0);
  std::filesystem::remove_all(out);
}

}  // namespace
}  // namespace relay
