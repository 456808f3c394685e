#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "process.hpp"
#include "test_database.hpp"
#include "test_login.hpp"

namespace relay {
namespace {

using testing::line_count;
using testing::relay_db;
using testing::shell_quoted;

TEST(RelayDbCli, RejectsUnknownFlagsAndBadValuesWithOneLineAndExit2) {
  for (const std::string& args :
       {std::string("migrate --frobnicate"),
        std::string("query --nope"),
        std::string("query no-such-query"),
        std::string("bench writes --transmissions 0"),
        std::string("bench writes --transmissions many"),
        std::string("bench writes --methods bogus"),
        std::string("bench writes --psql maybe"),
        std::string("bench writes --transmissions 2 --paper1-transmissions 3"),
        std::string("bench reads"),
        std::string("query command-latency --format xml"),
        std::string("bench latency --count 0"),
        std::string("bench latency --count lots"),
        std::string("bench latency --modes warp"),
        std::string("bench latency --robot-id 0"),
        std::string("bench latency --frobnicate"),
        std::string("migrate --log-level loud"),
        std::string("query command-latency --robot seven"),
        std::string("nonsense"),
        std::string("command"),
        std::string("command jump --robot 1"),
        std::string("command stop"),
        std::string("command stop --robot 1 --lifetime-ms 20000"),
        std::string("command stop --robot 1 --key /nonexistent/ops.secret"),
        std::string("add-login"),
        std::string("add-login root x1"),
        std::string("add-login robot robot7"),
        std::string("add-login analyst Bad-Name"),
        std::string("add-login analyst 7up"),
        std::string("add-login analyst a1 --robot 3"),
        std::string("add-login host h1 --connection-limit 0"),
        std::string("bench latency --backlog 0"),
        std::string("bench latency --backlog 10 --modes poll"),
        std::string("")}) {
    const auto r = relay_db(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.output;
    EXPECT_EQ(line_count(r.output), 1) << args << ": " << r.output;
    EXPECT_EQ(r.output.rfind("relay-db: error: ", 0), 0u) << args << ": " << r.output;
  }
}

// Summaries other programs wrote are read strictly: not JSON, or a key given twice, is one line
// naming the file, exit 2, before any database is asked.
TEST(RelayDbCli, FaultReportAndBenchLatencyRefuseBadJsonNamingTheFile) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("relay_strict_json_" + testing::unique_suffix());
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "frames.log") << "";
  std::ofstream(dir / "twice.json") << R"({"scans": 5, "scans": 7})";
  std::ofstream(dir / "broken.json") << R"({"scans_served": )";
  std::filesystem::create_directories(dir / "lab");
  std::ofstream(dir / "lab" / "lab.json") << R"({"dir": "x", "dir": "y"})";
  const std::string fault = "fault-report --since-us 1 --frame-log " +
                            shell_quoted((dir / "frames.log").string()) +
                            " --db 'host=127.0.0.1 port=1 connect_timeout=1' ";
  struct Case {
    std::string args;
    std::string file;     // named first in the message
    std::string problem;  // said after it
  };
  const std::string twice = (dir / "twice.json").string();
  const std::string broken = (dir / "broken.json").string();
  const std::string lab = (dir / "lab" / "lab.json").string();
  for (const Case& c : std::vector<Case>{
           {fault + "--host-summary " + shell_quoted(twice), twice, "duplicate key \"scans\""},
           {fault + "--sim-summary " + shell_quoted(broken), broken, "not valid JSON"},
           {"bench latency --modes bare --lab " + shell_quoted((dir / "lab").string()),
            "--lab: " + lab, "duplicate key \"dir\""}}) {
    const auto r = relay_db(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.output;
    EXPECT_EQ(line_count(r.output), 1) << c.args << ": " << r.output;
    EXPECT_EQ(r.output.rfind("relay-db: error: " + c.file + ": ", 0), 0u)
        << c.args << ": " << r.output;
    EXPECT_NE(r.output.find(c.problem), std::string::npos) << c.args << ": " << r.output;
  }
  std::filesystem::remove_all(dir);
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
  auto r = relay_db("migrate --db " + shell_quoted(database.dsn()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = relay_db("migrate --db " + shell_quoted(database.dsn()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("up to date"), std::string::npos) << r.output;

  db::Connection conn = database.connect();
  conn.exec(
      "INSERT INTO laser_scans (robot_id, scan_seq, sensor_time_ms, host_time, start_step, "
      "end_step, ranges_mm) VALUES (4, 1, 0, '2026-05-01 10:00:00+00', 0, 2, '{900,400,19}')");
  r = relay_db("query nearest-obstacle --robot 4 --format csv --db " +
               shell_quoted(database.dsn()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("second,nearest_mm,step,angle_deg,scans"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(",400,1,"), std::string::npos) << r.output;
  r = relay_db("query scans-per-minute --robot 4 --db " + shell_quoted(database.dsn()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("(1 row)"), std::string::npos) << r.output;
}

TEST(RelayDbCli, MigrateRefusesTamperedHistoryWithExit3) {
  testing::TestDatabase database;
  database.connect().exec("UPDATE schema_migrations SET checksum = 'x' WHERE version = 1");
  const auto r = relay_db("migrate --db " + shell_quoted(database.dsn()));
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("001_core.sql"), std::string::npos) << r.output;
}

// As a host login: the benchmark needs no owner (its tables are migration 007's).
TEST(RelayDbCli, BenchWritesStoresEveryRowAndWritesCsvAndPng) {
  testing::TestDatabase database;
  testing::TestLogin host(database, "host");
  const auto out =
      std::filesystem::temp_directory_path() / ("relay_bench_" + testing::unique_suffix());
  const auto r = relay_db(
      "bench writes --transmissions 2 --paper1-transmissions 1 --rows 60 --methods all "
      "--record-robot 5 --out " +
      shell_quoted(out.string()) + " --db " + shell_quoted(host.dsn()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("synchronous_commit="), std::string::npos);
  for (const char* method : {"paper1", "paper2", "copy", "copy-binary", "copy-binary-array",
                             "pipeline", "array-row", "psql-copy"}) {
    const std::string needle = std::string(" ").append(method).append(" ");
    EXPECT_NE(r.output.find(needle), std::string::npos) << method << "\n" << r.output;
  }
  std::ifstream raw(out / "transmissions.csv");
  std::string line;
  int lines = 0;
  while (std::getline(raw, line)) ++lines;
  EXPECT_EQ(lines, 1 + 1 + 2 * 11);  // header, paper1 once, 2 x (10 other methods + psql)

  // The best method is one that stores the paper's rows; the compact form is reported apart,
  // saying what it leaves out; the paper's figure is labelled for what it is.
  const std::string best_prefix =
      "best method (stores the paper's rows: one per point with its timestamp and time): ";
  const std::size_t best_at = r.output.find(best_prefix);
  ASSERT_NE(best_at, std::string::npos) << r.output;
  const std::string best = r.output.substr(
      best_at + best_prefix.size(),
      r.output.find(',', best_at + best_prefix.size()) - best_at - best_prefix.size());
  const std::vector<std::string> paper_row_methods = {
      "paper1",        "paper2",   "row-autocommit", "row-transaction", "multi-row-insert",
      "unnest-insert", "pipeline", "copy",           "copy-binary"};
  EXPECT_NE(std::find(paper_row_methods.begin(), paper_row_methods.end(), best),
            paper_row_methods.end())
      << "best method \"" << best << "\"\n"
      << r.output;
  const std::size_t compact_at = r.output.find("the compact form, one laser_scans row per scan");
  ASSERT_NE(compact_at, std::string::npos) << r.output;
  const std::string compact =
      r.output.substr(compact_at, r.output.find('\n', compact_at) - compact_at);
  EXPECT_NE(compact.find("it leaves out the per-point \"timestamp\" and \"time\" columns"),
            std::string::npos)
      << compact;
  EXPECT_NE(compact.find("array-row median "), std::string::npos) << compact;
  EXPECT_NE(compact.find("copy-binary-array median "), std::string::npos) << compact;
  EXPECT_NE(r.output.find("paper_time_over_ours: the paper's method-2 mean (1.160 s, SQL Server "
                          "across a network, 2018) over our median"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("not a speed-up"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("vs_paper_method2"), std::string::npos) << r.output;

  // summary.csv: the paper's column under its new name, what each method stores.
  std::ifstream summary(out / "summary.csv");
  std::string header;
  std::getline(summary, header);
  EXPECT_EQ(header,
            "method,n,mean_s,variance_s2,median_ms,p90_ms,min_ms,rows_per_s,stores,"
            "median_over_best_paper_rows,paper_time_over_ours");
  int compact_rows = 0, summary_rows = 0;
  while (std::getline(summary, line)) {
    ++summary_rows;
    const bool is_compact =
        line.starts_with("array-row,") || line.starts_with("copy-binary-array,");
    EXPECT_EQ(line.find(is_compact ? ",compact," : ",paper-rows,") != std::string::npos, true)
        << line;
    compact_rows += is_compact ? 1 : 0;
    if (line.starts_with(best + ",")) {
      EXPECT_NE(line.find(",1.00,"), std::string::npos) << line;
    }
  }
  EXPECT_EQ(summary_rows, 12);
  EXPECT_EQ(compact_rows, 2);

  // The chart is a PNG of the configured size (its bars and labels are what
  // WriteBenchReport.ChartMarksTheCompactFormAndThePapersConditions checks).
  std::ifstream png(out / "bench-writes.png", std::ios::binary);
  std::string head(24, '\0');
  png.read(head.data(), 24);
  ASSERT_EQ(head.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  const auto be32 = [&head](int at) {
    return (static_cast<unsigned>(static_cast<unsigned char>(head[at])) << 24) |
           (static_cast<unsigned>(static_cast<unsigned char>(head[at + 1])) << 16) |
           (static_cast<unsigned>(static_cast<unsigned char>(head[at + 2])) << 8) |
           static_cast<unsigned>(static_cast<unsigned char>(head[at + 3]));
  };
  EXPECT_EQ(head.substr(12, 4), "IHDR");
  EXPECT_EQ(be32(16), 1000u);  // width
  EXPECT_EQ(be32(20), 600u);   // height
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

TEST(RelayDbCli, AddLoginProvisionsAsTheOwnerAndSaysWhatItMade) {
  testing::TestDatabase database;
  const std::string name = "robot_" + testing::unique_suffix();
  auto r = relay_db("add-login robot " + name + " --robot 7 --connection-limit 3 --db " +
                    shell_quoted(database.dsn()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("robot login " + name +
                          " in relay_executor for robot 7, connection "
                          "limit 3"),
            std::string::npos)
      << r.output;
  db::Connection owner = database.connect();
  EXPECT_EQ(owner
                .exec("SELECT r.rolconnlimit || ' ' || l.robot_id FROM pg_roles r JOIN "
                      "robot_logins l ON l.role_name = r.rolname WHERE r.rolname = $1",
                      db::Params().add(name))
                .text(0, 0),
            "3 7");
  // Re-running updates the login; a login that is not the owner may not provision.
  r = relay_db("add-login robot " + name + " --robot 7 --db " + shell_quoted(database.dsn()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("connection limit 4"), std::string::npos) << r.output;
  {
    testing::TestLogin analyst(database, "analyst");
    r = relay_db("add-login host h_" + testing::unique_suffix() + " --db " +
                 shell_quoted(analyst.dsn()));
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("permission denied"), std::string::npos) << r.output;
  }
  owner.exec("DROP OWNED BY " + name);
  owner.exec("DROP ROLE " + name);
}

// Issue 10, defect 2: rows no writer can store any more (the CHECK constraints of 006 dropped
// first, as in a tampered or older database) must not break the history query.
TEST(RelayDbCli, CommandLatencyAnswersOnRowsWithInfiniteTimes) {
  testing::TestDatabase database;
  db::Connection owner = database.connect();
  owner.exec(
      "ALTER TABLE commands DROP CONSTRAINT commands_times_finite, DROP CONSTRAINT "
      "commands_lease_positive, DROP CONSTRAINT commands_lease_bounded, DROP CONSTRAINT "
      "commands_times_plausible");
  owner.exec("ALTER TABLE command_acks DISABLE TRIGGER command_acks_stamp");
  owner.exec(
      "INSERT INTO commands (robot_id, seq, issued_at, expires_at, kind, mode) VALUES "
      "(3, 1, '-infinity', 'infinity', 'mode', 'forward'), "
      "(3, 2, '4713-01-01 BC', '294000-01-01', 'mode', 'forward'), "
      "(3, 3, now(), 'infinity', 'mode', 'forward'), "
      "(3, 4, 'infinity', '-infinity', 'mode', 'forward')");
  owner.exec(
      "INSERT INTO command_acks VALUES (3, 1, 'rejected', 'times', 'infinity', NULL), "
      "(3, 2, 'rejected', 'times', now(), '-infinity'), "
      "(3, 3, 'rejected', 'times', '294000-01-01', '4713-01-01 BC')");
  testing::TestLogin analyst(database, "analyst");
  for (const std::string& format : {std::string("csv"), std::string("table")}) {
    const auto r = relay_db("query command-latency --robot 3 --format " + format + " --db " +
                            shell_quoted(analyst.dsn()));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("Infinity"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(" BC"), std::string::npos) << r.output;  // seq 2 issued 4713 BC
  }
}

// A rule or a reason is whatever a host or a robot stored: printed in a table, an ESC sequence
// must not recolour the operator's terminal nor a newline forge a row. CSV keeps the text as
// stored (RFC 4180 quotes it), for the programs that read it.
TEST(RelayDbCli, DatabaseTextInATableIsEscapedForTheTerminal) {
  testing::TestDatabase database;
  db::Connection owner = database.connect();
  const std::string rule = "\x1b[31mred\nforged | row\ttab\x7f \xc3\xa9t\xc3\xa9";
  owner.exec(
      "INSERT INTO commands (robot_id, seq, issued_at, expires_at, kind, mode, speed_mps, rule) "
      "VALUES (5, 1, clock_timestamp() - interval '2 s', clock_timestamp() - interval '1 s', "
      "'mode', 'stop', 0, $1)",
      db::Params().add(rule));
  owner.exec(
      "INSERT INTO command_acks (robot_id, seq, status, reason, received_at) "
      "VALUES (5, 1, 'expired', $1, clock_timestamp())",
      db::Params().add(std::string("late\x1b]0;owned\x07\r")));
  testing::TestLogin analyst(database, "analyst");
  const auto table = relay_db("query command-latency --robot 5 --db " +
                              shell_quoted(analyst.dsn()) + " --log-level off");
  ASSERT_EQ(table.exit_code, 0) << table.output;
  EXPECT_EQ(table.output.find('\x1b'), std::string::npos) << table.output;
  EXPECT_EQ(table.output.find('\t'), std::string::npos) << table.output;
  // UTF-8 text is kept as it is.
  EXPECT_NE(table.output.find(R"(\x1b[31mred\nforged | row\ttab\x7f )"
                              "\xc3\xa9t\xc3\xa9"),
            std::string::npos)
      << table.output;
  EXPECT_NE(table.output.find(R"(late\x1b]0;owned\x07\r)"), std::string::npos) << table.output;
  // Header, rule line, one row, the count: the newline in the rule made no row of its own.
  EXPECT_EQ(line_count(table.output), 4) << table.output;
  const auto csv = relay_db("query command-latency --robot 5 --format csv --db " +
                            shell_quoted(analyst.dsn()) + " --log-level off");
  ASSERT_EQ(csv.exit_code, 0) << csv.output;
  EXPECT_NE(csv.output.find("\"" + rule + "\""), std::string::npos) << csv.output;
}

}  // namespace
}  // namespace relay
