// History storage (schema/010): compact scans that read back bit for bit, the same bytes from the
// C++ writer and from SQL, time partitions that the named queries prune to, retention, and a
// migration that moves a database's rows without loss or not at all.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <future>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "process.hpp"
#include "relay/db/copy_writer.hpp"
#include "relay/db/error.hpp"
#include "relay/db/migrator.hpp"
#include "relay/scan_packing.hpp"
#include "relay/scan_summary.hpp"
#include "test_database.hpp"

namespace relay {
namespace {

namespace fs = std::filesystem;

std::string int_array(const std::vector<std::int32_t>& values) {
  std::string out = "{";
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) out += ',';
    out += std::to_string(values[i]);
  }
  return out + "}";
}

std::string hex(const std::vector<std::uint8_t>& bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  for (std::uint8_t b : bytes) {
    out += kDigits[b >> 4];
    out += kDigits[b & 15];
  }
  return out;
}

// A room seen by a UST-10LX: walls at a few metres with millimetre noise, edges where the beam
// passes from one surface to another, and the sensor's error codes (below 20 mm) here and there.
std::vector<std::int32_t> realistic_scan(std::mt19937& rng, int points = 1081) {
  std::normal_distribution<double> noise(0.0, 8.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<std::int32_t> ranges;
  double base = 1500.0 + 2000.0 * unit(rng);
  for (int i = 0; i < points; ++i) {
    if (unit(rng) < 0.01) base = 400.0 + 5000.0 * unit(rng);  // an edge
    base += 3.0 * std::sin(i / 40.0);
    if (unit(rng) < 0.02) {
      ranges.push_back(static_cast<std::int32_t>(unit(rng) * 19));
    } else {
      ranges.push_back(static_cast<std::int32_t>(std::lround(base + noise(rng))));
    }
  }
  return ranges;
}

// Values a hand-made row may hold: anything an int32 can, so both tags are exercised.
std::vector<std::int32_t> arbitrary_values(std::mt19937& rng) {
  std::uniform_int_distribution<int> length(0, 40);
  std::uniform_int_distribution<std::int32_t> any(std::numeric_limits<std::int32_t>::min(),
                                                  std::numeric_limits<std::int32_t>::max());
  std::uniform_int_distribution<std::int32_t> small(-40000, 40000);
  std::vector<std::int32_t> values(static_cast<std::size_t>(length(rng)));
  const bool wide = rng() % 3 == 0;
  for (auto& v : values) v = wide ? any(rng) : small(rng);
  return values;
}

std::int64_t count(db::Connection& conn, const std::string& sql,
                   const db::Params& params = db::Params()) {
  return conn.exec(sql, params).int64(0, 0);
}

// A database migrated up to (not including) `first_left_out`.
void migrate_before(db::Connection& conn, const std::string& first_left_out) {
  const fs::path before = fs::temp_directory_path() / ("relay_schema_" + testing::unique_suffix());
  fs::create_directories(before);
  for (const auto& entry : fs::directory_iterator(RELAY_SCHEMA_DIR_FOR_TESTS)) {
    const std::string name = entry.path().filename().string();
    if (name.size() > 4 && name.substr(0, 3) < first_left_out)
      fs::copy(entry.path(), before / name);
  }
  db::Migrator(before).migrate(conn);
  fs::remove_all(before);
}

std::int64_t schema_version(db::Connection& conn) {
  return count(conn, "SELECT max(version) FROM schema_migrations");
}

TEST(HistoryStorage, SqlPacksTheSameBytesAsTheWriterAndBothReadBack) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  std::mt19937 rng(7);
  std::vector<std::vector<std::int32_t>> cases = {
      {},
      {20, 25, 18},
      {0, 40000},
      {std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max()},
      {32767, -1},
      {32768}};
  for (int i = 0; i < 40; ++i) cases.push_back(realistic_scan(rng));
  for (int i = 0; i < 200; ++i) cases.push_back(arbitrary_values(rng));
  int tag2 = 0;
  for (const auto& values : cases) {
    const std::vector<std::uint8_t> packed = pack_scan_values(values);
    if (packed.front() == 2) ++tag2;
    db::Params p;
    p.add(int_array(values));
    EXPECT_EQ(conn.exec("SELECT encode(laser_values_pack($1::integer[]), 'hex')", p).text(0, 0),
              hex(packed))
        << int_array(values);
    db::Params q;
    q.add("\\x" + hex(packed));
    EXPECT_EQ(conn.exec("SELECT laser_values_unpack($1::bytea)::text", q).text(0, 0),
              int_array(values));
  }
  EXPECT_GT(tag2, 20);  // both encodings were exercised
}

// The writer's fast path: packed and summarized in C++, COPYed into laser_scan_data; the view
// gives every range back and SQL's own summary of those ranges agrees with the stored one.
TEST(HistoryStorage, ScansStoredPackedReadBackBitExactWithTheirSummaries) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  std::mt19937 rng(11);
  std::vector<std::vector<std::int32_t>> scans;
  {
    db::CopyWriter copy(conn,
                        "COPY laser_scan_data (robot_id, scan_seq, host_time, sensor_time_ms, "
                        "start_step, end_step, angle_min_rad, angle_step_rad, points, "
                        "valid_points, nearest_mm, nearest_step, nearest_angle_rad, "
                        "ranges_packed, intensities_packed) FROM STDIN",
                        15);
    for (int i = 0; i < 300; ++i) {
      std::vector<std::int32_t> ranges = realistic_scan(rng, 1081);
      if (i % 50 == 0) ranges.assign(1081, 3);  // nothing in range: all error codes
      const ScanSummary s = summarize_scan(ranges, 0, -2.356194490192345, 0.004363323129985824);
      copy.field(2).field(std::int64_t{i + 1}).field("2026-12-17 10:00:00+00");
      copy.field(i * 25).field(0).field(1080).field(-2.356194490192345).field(0.004363323129985824);
      copy.field(s.points).field(s.valid_points);
      if (s.has_nearest) {
        copy.field(s.nearest_mm).field(s.nearest_step).field(s.nearest_angle_rad);
      } else {
        copy.null().null().null();
      }
      copy.field("\\x" + hex(pack_scan_values(ranges)));
      if (i % 2) {
        copy.field("\\x" + hex(pack_scan_values(ranges)));  // intensities: same format
      } else {
        copy.null();
      }
      copy.end_row();
      scans.push_back(std::move(ranges));
    }
    EXPECT_EQ(copy.finish(), 300);
  }
  db::Result r = conn.exec(
      "SELECT ranges_mm::text, intensities::text FROM laser_scans WHERE robot_id = 2 "
      "ORDER BY scan_seq");
  ASSERT_EQ(r.rows(), 300);
  for (int i = 0; i < 300; ++i) {
    EXPECT_EQ(r.text(i, 0), int_array(scans[static_cast<std::size_t>(i)]));
    if (i % 2) {
      EXPECT_EQ(r.text(i, 1), int_array(scans[static_cast<std::size_t>(i)]));
    } else {
      EXPECT_TRUE(r.is_null(i, 1));
    }
  }
  EXPECT_EQ(count(conn,
                  "SELECT count(*) FROM laser_scans s, laser_scan_summaries m, "
                  "laser_scan_summary(s.ranges_mm, s.start_step, s.angle_min_rad, "
                  "s.angle_step_rad) f WHERE m.robot_id = s.robot_id AND m.scan_seq = s.scan_seq "
                  "AND (f.points, f.valid_points, f.nearest_mm, f.nearest_step, "
                  "f.nearest_angle_rad) IS NOT DISTINCT FROM (m.points, m.valid_points, "
                  "m.nearest_mm, m.nearest_step, m.nearest_angle_rad)"),
            300);
  EXPECT_EQ(count(conn, "SELECT count(*) FROM laser_scan_summaries WHERE nearest_mm IS NULL"), 6);
}

// Bytes no view could read back are refused by the row checks, whoever writes them.
TEST(HistoryStorage, MalformedPackedRowsAreRefused) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  const std::string insert =
      "INSERT INTO laser_scan_data VALUES (1, 1, '2026-12-17', 0, 0, 2, 0, 0.1, $1::integer, "
      "$2::integer, $3::integer, $4::integer, $5::double precision, $6::bytea, NULL)";
  auto refused = [&](db::Params p) {
    try {
      conn.exec(insert, p);
      return false;
    } catch (const db::DbError& e) {
      return e.sqlstate() == "23514";
    }
  };
  // Three ranges packed as two; an unknown tag; a nearest below the valid floor.
  EXPECT_TRUE(refused(db::Params().add(3).add(3).add(20).add(0).add(0.0).add("\\x010000140a")));
  EXPECT_TRUE(refused(db::Params().add(3).add(3).add(20).add(0).add(0.0).add("\\x07000000000000")));
  EXPECT_TRUE(refused(db::Params().add(3).add(3).add(5).add(0).add(0.0).add(
      "\\x" + hex(pack_scan_values(std::vector<std::int32_t>{5, 30, 40})))));
  EXPECT_EQ(count(conn, "SELECT count(*) FROM laser_scan_data"), 0);
}

TEST(HistoryStorage, RealisticScansTakeLessThanHalfTheirRawSizeOnDisk) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  std::mt19937 rng(3);
  constexpr int kScans = 800;
  {
    db::CopyWriter copy(conn,
                        "COPY laser_scans (robot_id, scan_seq, sensor_time_ms, host_time, "
                        "ranges_mm) FROM STDIN",
                        5);
    for (int i = 0; i < kScans; ++i) {
      copy.field(3).field(std::int64_t{i + 1}).field(i * 25).field("now");
      copy.field(int_array(realistic_scan(rng)));
      copy.end_row();
    }
    copy.finish();
  }
  // Today's partition, made by the migration, holds them all.
  const std::string partition(
      conn.exec("SELECT partition::text FROM history_partitions WHERE table_name = "
                "'laser_scan_data'::regclass AND now() >= from_time AND now() < to_time")
          .text(0, 0));
  conn.exec("VACUUM " + partition);
  EXPECT_EQ(count(conn, "SELECT count(*) FROM " + partition), kScans);
  const double heap_bytes_per_scan =
      static_cast<double>(count(conn, "SELECT pg_table_size('" + partition + "')")) / kScans;
  // Half of 1081 ranges as 4-byte integers.
  EXPECT_LE(heap_bytes_per_scan, 2200.0);
  EXPECT_LT(count(conn, "SELECT avg(pg_column_size(ranges_packed))::bigint FROM laser_scan_data"),
            1600);
}

// Written through the view, a scan keeps the key the table had: an exact repeat is skipped, a
// different row under the same robot and seq is refused.
TEST(HistoryStorage, TheViewsKeepTheirKeys) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  const std::string scan =
      "INSERT INTO laser_scans (robot_id, scan_seq, sensor_time_ms, host_time, start_step, "
      "end_step, ranges_mm) VALUES (1, 1, 0, $1::timestamptz, 0, 2, $2::integer[])";
  EXPECT_EQ(
      conn.exec(scan, db::Params().add("2026-12-17 10:00:00+00").add("{30,40,50}")).affected_rows(),
      1);
  EXPECT_EQ(
      conn.exec(scan, db::Params().add("2026-12-17 10:00:00+00").add("{30,40,50}")).affected_rows(),
      0);
  for (const char* other : {"{30,40,51}", "{30,40,50}"}) {
    const std::string at =
        std::string(other) == "{30,40,50}" ? "2026-12-17 10:00:01+00" : "2026-12-17 10:00:00+00";
    try {
      conn.exec(scan, db::Params().add(at).add(other));
      ADD_FAILURE() << "a second scan 1 was stored: " << other << " at " << at;
    } catch (const db::DbError& e) {
      EXPECT_EQ(e.sqlstate(), "23505") << e.what();
    }
  }
  const std::string point =
      "INSERT INTO laser_points (robot_id, scan_seq, step, data, \"timestamp\", \"time\") "
      "VALUES (1, 1, 0, $1::integer, 0, 't')";
  EXPECT_EQ(conn.exec(point, db::Params().add(30)).affected_rows(), 1);
  EXPECT_EQ(conn.exec(point, db::Params().add(30)).affected_rows(), 0);
  try {
    conn.exec(point, db::Params().add(31));
    ADD_FAILURE() << "a second point 0 of scan 1 was stored";
  } catch (const db::DbError& e) {
    EXPECT_EQ(e.sqlstate(), "23505") << e.what();
  }
  // A point takes its scan's time, whatever its text says.
  EXPECT_EQ(conn.exec("SELECT host_time = '2026-12-17 10:00:00+00' FROM laser_points").text(0, 0),
            "t");
  // NULL elements, which no scan has, are refused rather than packed.
  try {
    conn.exec(scan, db::Params().add("2026-12-17 11:00:00+00").add("{30,NULL,50}"));
    ADD_FAILURE() << "a NULL range was stored";
  } catch (const db::DbError& e) {
    EXPECT_EQ(e.sqlstate(), "23502") << e.what();
  }
}

// Rows of one day in each history table, keyed by `day` (0 = today), for the partition tests.
void store_day(db::Connection& conn, int day_offset, int robot_id, int scans) {
  db::Params p;
  p.add(day_offset).add(robot_id).add(scans);
  conn.exec(
      "INSERT INTO laser_scans (robot_id, scan_seq, sensor_time_ms, host_time, start_step, "
      "end_step, ranges_mm) SELECT $2::integer, $1::integer * 100000 + 50000 + g, g, "
      "date_trunc('day', now() AT TIME ZONE 'UTC') AT TIME ZONE 'UTC' "
      "+ $1::integer * interval '1 day' + interval '6 hours' + g * interval '25 ms', 0, 9, "
      "ARRAY[500 + g, 19, 600, 700, 800, 900, 1000, 1100, 1200, 400 + (g % 7)] "
      "FROM generate_series(1, $3::integer) g",
      p);
  conn.exec(
      "INSERT INTO odometry SELECT $2::integer, date_trunc('day', now() AT TIME ZONE 'UTC') "
      "AT TIME ZONE 'UTC' + $1::integer * interval '1 day' + interval '6 hours' "
      "+ g * interval '50 ms', g * 0.01, 0, 0, 0.2, 0, 0 FROM generate_series(1, $3::integer) g",
      p);
}

// The distinct partitions of a table a plan reads (its indexes' names begin the same way).
std::size_t partitions_named(const std::string& plan, const std::string& prefix) {
  std::set<std::string> names;
  for (std::size_t at = plan.find(" on " + prefix); at != std::string::npos;
       at = plan.find(" on " + prefix, at + 1)) {
    // <table>_pYYYYMMDD_HHMM, whether the line names the partition or one of its indexes.
    names.insert(plan.substr(at + 4, prefix.size() + 13));
  }
  return names.size();
}

TEST(HistoryStorage, NamedQueriesReadOnlyThePartitionsTheyAskAbout) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  for (int day : {-2, -1, 0, 1}) store_day(conn, day, 1, 200);
  conn.exec("SELECT * FROM relay_history_maintain(30)");  // the past days' partitions
  ASSERT_GE(count(conn,
                  "SELECT count(*) FROM history_partitions WHERE table_name = "
                  "'laser_scan_data'::regclass"),
            4);
  const std::string day_start(
      conn.exec("SELECT (date_trunc('day', now() AT TIME ZONE 'UTC') AT TIME ZONE 'UTC' "
                "- interval '1 day')::text")
          .text(0, 0));
  const std::string yesterday_partition(
      conn.exec("SELECT partition::text FROM history_partitions WHERE table_name = "
                "'laser_scan_data'::regclass AND from_time = $1::timestamptz",
                db::Params().add(day_start))
          .text(0, 0));
  auto plan = [&](const std::string& sql) {
    std::string text;
    db::Result r = conn.exec("EXPLAIN " + sql, db::Params().add(day_start));
    for (int i = 0; i < r.rows(); ++i) text += std::string(r.text(i, 0)) + "\n";
    return text;
  };
  // A minute of yesterday: only yesterday's partition of the scans is read.
  const std::string nearest = plan(
      "SELECT * FROM nearest_obstacle_per_second(1, $1::timestamptz + interval '6 hours', "
      "$1::timestamptz + interval '6 hours 1 minute')");
  EXPECT_NE(nearest.find(yesterday_partition), std::string::npos) << nearest;
  EXPECT_EQ(nearest.find("laser_scan_data_default"), std::string::npos) << nearest;
  EXPECT_EQ(partitions_named(nearest, "laser_scan_data_p"), 1u) << nearest;
  EXPECT_EQ(partitions_named(nearest, "laser_scan_seconds_p"), 1u) << nearest;
  // The answer is yesterday's scans, each second with its nearest range.
  EXPECT_EQ(count(conn,
                  "SELECT sum(scans) FROM nearest_obstacle_per_second(1, "
                  "$1::timestamptz, $1::timestamptz + interval '1 day')",
                  db::Params().add(day_start)),
            200);
  // Time-bounded reads of the other tables prune the same way.
  const std::string odometry = plan(
      "SELECT * FROM odometry WHERE robot_id = 1 AND \"time\" >= $1::timestamptz "
      "AND \"time\" < $1::timestamptz + interval '1 hour'");
  EXPECT_EQ(odometry.find("odometry_default"), std::string::npos) << odometry;
  EXPECT_EQ(partitions_named(odometry, "odometry_p"), 1u) << odometry;
}

TEST(HistoryStorage, RetentionDropsOldDaysMakesDaysAheadAndKeepsTheRest) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  for (int day : {-10, -5, -2, -1, 0}) store_day(conn, day, 1, 50);
  // A robot whose clock ran far ahead: kept in the default partition until its day comes.
  store_day(conn, 400, 1, 5);
  const std::int64_t scans_before = count(conn, "SELECT count(*) FROM laser_scans");
  ASSERT_EQ(scans_before, 255);
  EXPECT_GT(count(conn, "SELECT count(*) FROM laser_scan_data_default"), 0);

  db::Result actions = conn.exec("SELECT * FROM relay_history_maintain(3, 2)");
  int dropped = 0, created = 0, filled = 0;
  for (int i = 0; i < actions.rows(); ++i) {
    const std::string action(actions.text(i, 2));
    dropped += action == "dropped";
    created += action == "created";
    filled += action == "filled";
  }
  // Days -10 and -5 of every history table sat in the default partition (no partition was made
  // for them), so they are deleted there, not dropped; days -2 and -1 get partitions.
  EXPECT_GT(created, 0);
  EXPECT_EQ(count(conn, "SELECT count(*) FROM laser_scans"), 150 + 5);
  EXPECT_EQ(count(conn, "SELECT count(*) FROM odometry"), 150 + 5);
  EXPECT_EQ(count(conn, "SELECT count(*) FROM laser_scan_data_default"), 5);
  EXPECT_EQ(
      count(conn, "SELECT count(*) FROM laser_scans WHERE host_time < now() - interval '3 days'"),
      0);
  // Partitions for today and the two days ahead exist; day -2's rows left the default.
  EXPECT_EQ(count(conn,
                  "SELECT count(*) FROM history_partitions WHERE table_name = "
                  "'laser_scan_data'::regclass AND from_time <= now() + interval '2 days' "
                  "AND to_time > now() + interval '2 days'"),
            1);
  // Run again three days later (simulated by keeping one day): whole partitions are dropped.
  db::Result later = conn.exec("SELECT * FROM relay_history_maintain(1, 2)");
  for (int i = 0; i < later.rows(); ++i) dropped += later.text(i, 2) == "dropped";
  EXPECT_GT(dropped, 0);
  // Whole partitions go: yesterday's, which still holds rows younger than a day, stays.
  EXPECT_EQ(count(conn,
                  "SELECT count(*) FROM laser_scans WHERE host_time < date_trunc('day', now() "
                  "AT TIME ZONE 'UTC') AT TIME ZONE 'UTC' - interval '1 day'"),
            0);
  EXPECT_EQ(count(conn, "SELECT count(*) FROM laser_scans"), 50 + 50 + 5);
  EXPECT_EQ(count(conn, "SELECT count(*) FROM odometry"), 50 + 50 + 5);
  EXPECT_EQ(count(conn,
                  "SELECT count(*) FROM pg_class WHERE relname LIKE 'laser_scan_data_p%' "
                  "AND relkind = 'r' AND oid NOT IN (SELECT partition FROM history_partitions)"),
            0);
  // A second run the same day changes nothing.
  db::Result again = conn.exec("SELECT * FROM relay_history_maintain(1, 2)");
  EXPECT_EQ(again.rows(), 0);

  for (const char* bad : {"0", "-3"}) {
    try {
      conn.exec("SELECT * FROM relay_history_maintain($1::integer)", db::Params().add(bad));
      ADD_FAILURE() << "retention of " << bad << " days accepted";
    } catch (const db::DbError& e) {
      EXPECT_EQ(e.sqlstate(), "22023") << e.what();
    }
  }
  EXPECT_EQ(count(conn, "SELECT count(*) FROM laser_scans"), 50 + 50 + 5);
}

TEST(HistoryStorage, RelayDbRetentionRunsMaintenanceAndRefusesBadInput) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  store_day(conn, -9, 1, 10);
  store_day(conn, 0, 1, 10);
  const std::string db = " --db '" + database.dsn() + "'";
  for (const char* bad : {"--keep-days 0", "--keep-days -1", "", "--keep-days 3 --period '1 mon'",
                          "--keep-days 3 --ahead-days 400"}) {
    const testing::ProcessResult r =
        testing::run_process(std::string(RELAY_DB_BINARY) + " retention " + bad + db + " 2>&1");
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  }
  EXPECT_EQ(count(conn, "SELECT count(*) FROM laser_scans"), 20);  // nothing was removed
  {
    // A table a long query reads: making its partitions for days 4 to 6 ahead needs it alone,
    // so retention gives up within its lock timeout (exit 1) rather than queueing every writer
    // behind it, and changes nothing.
    db::Connection holder = database.connect();
    holder.exec("BEGIN");
    holder.exec("LOCK TABLE odometry IN ACCESS SHARE MODE");
    const testing::ProcessResult blocked = testing::run_process(
        std::string(RELAY_DB_BINARY) +
        " retention --keep-days 3 --ahead-days 6 --lock-timeout-ms 300" + db + " 2>&1");
    EXPECT_EQ(blocked.exit_code, 1) << blocked.output;
    EXPECT_NE(blocked.output.find("lock timeout"), std::string::npos) << blocked.output;
    holder.exec("ROLLBACK");
  }
  EXPECT_EQ(count(conn, "SELECT count(*) FROM laser_scans"), 20);
  const testing::ProcessResult ok = testing::run_process(
      std::string(RELAY_DB_BINARY) + " retention --keep-days 3 --format csv" + db + " 2>&1");
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find("table_name,partition,action,rows"), std::string::npos) << ok.output;
  EXPECT_NE(ok.output.find("laser_scan_data,laser_scan_data_default,deleted,10"), std::string::npos)
      << ok.output;
  EXPECT_EQ(count(conn, "SELECT count(*) FROM laser_scans"), 10);
}

// Everything a database at 009 held, checked across the migration: row counts, value sums and
// every range bit for bit.
constexpr const char* kFingerprintSql = R"(
    SELECT (SELECT count(*) || ':' || coalesce(sum(scan_seq), 0) || ':' ||
                   md5(coalesce(string_agg(robot_id || '/' || scan_seq || '/' || host_time || '/' ||
                                           ranges_mm::text || '/' || coalesce(intensities::text, '-'),
                                           ';' ORDER BY robot_id, scan_seq), ''))
            FROM laser_scans) || ' ' ||
           (SELECT count(*) || ':' || coalesce(sum(data), 0) || ':' ||
                   md5(coalesce(string_agg(robot_id || '/' || scan_seq || '/' || step || '/' ||
                                           "time", ';' ORDER BY robot_id, scan_seq, step), ''))
            FROM laser_points) || ' ' ||
           (SELECT count(*) || ':' || coalesce(sum(frame_seq), 0) FROM detections) || ' ' ||
           (SELECT count(*) || ':' || coalesce(sum(velocity_rpm::numeric), 0) FROM motor_feedback) || ' ' ||
           (SELECT count(*) || ':' || coalesce(sum(x_m::numeric), 0) FROM odometry) || ' ' ||
           (SELECT count(*) || ':' || coalesce(string_agg(detail, ',' ORDER BY "time", detail), '')
            FROM robot_events) || ' ' ||
           (SELECT count(*) || ':' || coalesce(sum(nearest_mm), 0) || ':' || coalesce(sum(valid_points), 0)
            FROM laser_scan_summaries)
)";

void store_history_at_009(db::Connection& conn) {
  conn.exec(
      "INSERT INTO laser_scans (robot_id, scan_seq, sensor_time_ms, host_time, ranges_mm, "
      "intensities) SELECT r, s, s * 25, timestamptz '2026-12-10 00:00:00+00' + s * "
      "interval '25 ms' + r * interval '1 day', (SELECT array_agg(CASE WHEN (i * s) % 29 = 0 "
      "THEN (i % 19) ELSE 1000 + (500 * sin(i / 50.0))::int + (i * s) % 23 END) FROM "
      "generate_series(0, 1080) i WHERE s > 0), CASE WHEN s % 2 = 0 THEN (SELECT "
      "array_agg((i * 7919 * s) % 3001) FROM generate_series(0, 1080) i WHERE s > 0) END "
      "FROM generate_series(1, 2) r, generate_series(1, 150) s");
  // Rows a 16-bit delta cannot hold, an empty-return scan, and a time no partition takes.
  conn.exec(
      "INSERT INTO laser_scans (robot_id, scan_seq, sensor_time_ms, host_time, start_step, "
      "end_step, ranges_mm, intensities) VALUES "
      "(3, 1, 0, '2026-12-11 00:00:00+00', 0, 2, '{-5,2147483647,-2147483648}', '{1,2,3}'), "
      "(3, 2, 0, '2026-12-11 00:00:01+00', 0, 2, '{1,2,3}', NULL), "
      "(3, 3, 0, 'infinity', 0, 0, '{70000}', NULL)");
  conn.exec(
      "INSERT INTO laser_points SELECT 1, s, i, 1000 + i, s, (timestamptz '2026-12-11 "
      "00:00:00+00' + s * interval '25 ms')::text FROM generate_series(1, 3) s, "
      "generate_series(0, 1080) i");
  conn.exec(
      "INSERT INTO laser_points VALUES (5, 1, 1, 1, 1, 'not a time'), "
      "(5, 1, 2, 2, 1, '2026-13-45 99:00')");
  conn.exec(
      "INSERT INTO odometry SELECT 1, timestamptz '2026-12-10 00:00:00+00' + s * interval "
      "'50 ms', s * 0.01, 0, 0, 0.2, 0, 0 FROM generate_series(1, 3000) s");
  conn.exec(
      "INSERT INTO motor_feedback SELECT 1, timestamptz '2026-12-12 23:59:00+00' + s * "
      "interval '50 ms', w, s * 0.5, 10, 0, 0, '' FROM generate_series(1, 2000) s, "
      "generate_series(1, 4) w");
  conn.exec(
      "INSERT INTO robot_events VALUES (1, '2026-12-11', 'started', 'a'), "
      "(1, 'infinity', 'stopped', 'b'), (1, '2026-12-11', 'stopped', 'c')");
  conn.exec(
      "INSERT INTO detections (robot_id, frame_seq, kind, \"time\", corners) VALUES "
      "(1, 1, 'target', '2026-12-12', '{1,2,3,4,5,6,7,8}'), "
      "(1, 2, 'moving', '2026-12-13', NULL)");
}

TEST(HistoryStorage, TheMigrationMovesEveryRowOfADatabaseWithoutLoss) {
  testing::TestDatabase database(false);
  db::Connection conn = database.connect();
  migrate_before(conn, "010");
  ASSERT_EQ(schema_version(conn), 9);
  store_history_at_009(conn);
  const std::string before(conn.exec(kFingerprintSql).text(0, 0));
  db::Migrator(RELAY_SCHEMA_DIR_FOR_TESTS).migrate(conn);
  EXPECT_GE(schema_version(conn), 10);
  EXPECT_EQ(conn.exec(kFingerprintSql).text(0, 0), before);
  EXPECT_EQ(
      conn.exec("SELECT relkind FROM pg_class WHERE oid = 'laser_scans'::regclass").text(0, 0),
      "v");
  EXPECT_EQ(conn.exec("SELECT relkind FROM pg_class WHERE oid = 'odometry'::regclass").text(0, 0),
            "p");
  // The infinite times stayed, in the default partitions; the rest sit in their days.
  EXPECT_EQ(count(conn, "SELECT count(*) FROM laser_scan_data_default"), 1);
  EXPECT_EQ(count(conn, "SELECT count(*) FROM robot_events_default"), 1);
  EXPECT_EQ(count(conn, "SELECT count(*) FROM motor_feedback_default"), 0);
  EXPECT_EQ(count(conn,
                  "SELECT count(DISTINCT partition) FROM history_partitions WHERE table_name = "
                  "'motor_feedback'::regclass AND from_time < '2026-12-14'"),
            2);  // the feedback crossed midnight
  // Points take their scan's time when it is stored, else their text's, else the migration's.
  EXPECT_EQ(count(conn,
                  "SELECT count(*) FROM laser_points p JOIN laser_scans s USING (robot_id, "
                  "scan_seq) WHERE p.host_time = s.host_time"),
            3 * 1081);
  EXPECT_EQ(count(conn, "SELECT count(*) FROM laser_points WHERE robot_id = 5"), 2);
}

TEST(HistoryStorage, AMigrationThatFailsMidwayLeavesTheDatabaseAsItWas) {
  testing::TestDatabase database(false);
  db::Connection conn = database.connect();
  migrate_before(conn, "010");
  store_history_at_009(conn);
  // A scan no compact form can hold (a NULL range) makes 010 stop after it began moving rows.
  conn.exec(
      "INSERT INTO laser_scans (robot_id, scan_seq, sensor_time_ms, host_time, start_step, "
      "end_step, ranges_mm) VALUES (9, 1, 0, '2026-12-11', 0, 1, '{30,NULL}')");
  const std::string before(conn.exec(kFingerprintSql).text(0, 0));
  try {
    db::Migrator(RELAY_SCHEMA_DIR_FOR_TESTS).migrate(conn);
    ADD_FAILURE() << "010 applied over a NULL range";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("NULL elements"), std::string::npos) << e.what();
  }
  EXPECT_EQ(schema_version(conn), 9);
  EXPECT_EQ(conn.exec("SELECT to_regclass('laser_scan_data') IS NULL").text(0, 0), "t");
  EXPECT_EQ(conn.exec(kFingerprintSql).text(0, 0), before);
  // At 009 a scan's summary stays when the scan is deleted; 010 keeps them in one row.
  conn.exec("DELETE FROM laser_scans WHERE robot_id = 9");
  conn.exec("DELETE FROM laser_scan_summaries WHERE robot_id = 9");
  const std::string repaired(conn.exec(kFingerprintSql).text(0, 0));
  db::Migrator(RELAY_SCHEMA_DIR_FOR_TESTS).migrate(conn);
  EXPECT_EQ(conn.exec(kFingerprintSql).text(0, 0), repaired);
}

// The migrating session killed while 010 is halfway (blocked on a table another session holds):
// nothing of 010 remains, and the next run applies it whole.
TEST(HistoryStorage, AMigrationInterruptedHalfwayIsNotAppliedAtAll) {
  testing::TestDatabase database(false);
  db::Connection conn = database.connect();
  migrate_before(conn, "010");
  store_history_at_009(conn);
  const std::string before(conn.exec(kFingerprintSql).text(0, 0));
  db::Connection holder = database.connect();
  holder.exec("BEGIN");
  holder.exec("LOCK TABLE robot_events IN ACCESS SHARE MODE");
  std::future<std::string> migration = std::async(std::launch::async, [&] {
    try {
      db::Connection migrating = database.connect();
      migrating.exec("SET application_name = 'interrupted_migration'");
      db::Migrator(RELAY_SCHEMA_DIR_FOR_TESTS).migrate(migrating);
      return std::string("applied");
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
  });
  db::Connection watcher = database.connect();
  bool waiting = false;
  for (int i = 0; i < 600 && !waiting; ++i) {
    waiting = count(watcher,
                    "SELECT count(*) FROM pg_stat_activity WHERE application_name = "
                    "'interrupted_migration' AND wait_event_type = 'Lock'") == 1;
    if (!waiting) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_TRUE(waiting) << "the migration never reached robot_events";
  // By now it has moved the scans, the points, the detections, the feedback and the odometry.
  EXPECT_EQ(watcher
                .exec("SELECT pg_terminate_backend(pid) FROM pg_stat_activity "
                      "WHERE application_name = 'interrupted_migration'")
                .text(0, 0),
            "t");
  const std::string outcome = migration.get();
  EXPECT_NE(outcome, "applied");
  holder.exec("ROLLBACK");
  EXPECT_EQ(schema_version(conn), 9);
  EXPECT_EQ(conn.exec("SELECT to_regclass('laser_scan_data') IS NULL").text(0, 0), "t");
  EXPECT_EQ(conn.exec(kFingerprintSql).text(0, 0), before);
  db::Migrator(RELAY_SCHEMA_DIR_FOR_TESTS).migrate(conn);
  EXPECT_GE(schema_version(conn), 10);
  EXPECT_EQ(conn.exec(kFingerprintSql).text(0, 0), before);
}

}  // namespace
}  // namespace relay

namespace relay {
namespace {

// nearest_obstacle_per_second computed straight from the scans' summaries, as 010 did, for the
// rollup (012) to be checked against; rows that differ either way (0 when they agree).
constexpr const char* kRollupMismatchSql = R"(
    WITH direct AS (
        SELECT g.second, g.m[1]::integer AS nearest_mm, g.m[2]::integer AS step,
               degrees(g.m[3]) AS angle_deg, g.scans
        FROM (SELECT date_trunc('second', s.host_time) AS second,
                     min(ARRAY[s.nearest_mm, s.nearest_step, s.nearest_angle_rad])
                         FILTER (WHERE s.nearest_mm IS NOT NULL) AS m,
                     count(*) AS scans
              FROM laser_scan_summaries s
              WHERE s.robot_id = $1 AND s.host_time >= $2::timestamptz AND s.host_time < $3::timestamptz
              GROUP BY 1) g
        WHERE g.m IS NOT NULL),
    rolled AS (SELECT * FROM nearest_obstacle_per_second($1, $2::timestamptz, $3::timestamptz))
    SELECT (SELECT count(*) FROM (SELECT * FROM direct EXCEPT ALL SELECT * FROM rolled) a) +
           (SELECT count(*) FROM (SELECT * FROM rolled EXCEPT ALL SELECT * FROM direct) b)
)";

// closest_approach_per_minute as 011 computed it from the summaries, against the rollup's.
constexpr const char* kClosestMismatchSql = R"(
    WITH direct AS (
        SELECT d.minute, d.nearest_mm, d.host_time, d.scan_seq, d.nearest_step AS step,
               degrees(d.nearest_angle_rad) AS angle_deg, d.scans
        FROM (SELECT DISTINCT ON (date_trunc('minute', s.host_time))
                     date_trunc('minute', s.host_time) AS minute, s.nearest_mm, s.host_time,
                     s.scan_seq, s.nearest_step, s.nearest_angle_rad, count(*) OVER w AS scans
              FROM laser_scan_summaries s
              WHERE s.robot_id = $1 AND s.host_time >= $2::timestamptz AND s.host_time < $3::timestamptz
              WINDOW w AS (PARTITION BY date_trunc('minute', s.host_time)
                           ORDER BY s.nearest_mm NULLS LAST, s.host_time, s.scan_seq
                           ROWS BETWEEN UNBOUNDED PRECEDING AND UNBOUNDED FOLLOWING)
              ORDER BY date_trunc('minute', s.host_time), s.nearest_mm NULLS LAST, s.host_time,
                       s.scan_seq) d
        WHERE d.nearest_mm IS NOT NULL),
    rolled AS (SELECT * FROM closest_approach_per_minute($1, $2::timestamptz, $3::timestamptz))
    SELECT (SELECT count(*) FROM (SELECT * FROM direct EXCEPT ALL SELECT * FROM rolled) a) +
           (SELECT count(*) FROM (SELECT * FROM rolled EXCEPT ALL SELECT * FROM direct) b)
)";

// scans_per_minute_between (014) against a count of the scans themselves.
constexpr const char* kPerMinuteMismatchSql = R"(
    WITH direct AS (
        SELECT date_trunc('minute', host_time) AS minute, count(*) AS scans,
               sum(points)::bigint AS points, min(host_time) AS first_scan,
               max(host_time) AS last_scan
        FROM laser_scan_summaries
        WHERE robot_id = $1 AND host_time >= $2::timestamptz AND host_time < $3::timestamptz
        GROUP BY 1),
    rolled AS (SELECT * FROM scans_per_minute_between($1, $2::timestamptz, $3::timestamptz))
    SELECT (SELECT count(*) FROM (SELECT * FROM direct EXCEPT ALL SELECT * FROM rolled) a) +
           (SELECT count(*) FROM (SELECT * FROM rolled EXCEPT ALL SELECT * FROM direct) b)
)";

// Scans of robot 4 in one second-aligned stretch, written in batches that share seconds, some
// with no valid return, so the rollup merges rows of one second from several statements.
void store_batches(db::Connection& conn, int first_seq, int scans, int batch) {
  for (int start = first_seq; start < first_seq + scans; start += batch) {
    db::Params p;
    p.add(start).add(std::min(start + batch, first_seq + scans) - 1);
    conn.exec(
        "INSERT INTO laser_scans (robot_id, scan_seq, sensor_time_ms, host_time, start_step, "
        "end_step, ranges_mm) SELECT 4, g, g, timestamptz '2026-12-17 08:00:00+00' + g * "
        "interval '25 ms', 0, 4, CASE WHEN g % 9 = 0 THEN ARRAY[1, 2, 3, 4, 5] ELSE "
        "ARRAY[900 - (g * 37) % 400, 19, 700 + g % 5, (g * 53) % 1000 + 20, 600] END "
        "FROM generate_series($1::integer, $2::integer) g",
        p);
  }
}

TEST(ScanSeconds, TheRollupGivesTheAnswersOfTheScansThemselves) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  store_batches(conn, 1, 1200, 7);      // 30 s of scans in batches that split seconds
  store_batches(conn, 3000, 2400, 13);  // and a minute and more, to split minutes
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"-infinity", "infinity"},
           {"2026-12-17 08:00:05+00", "2026-12-17 08:00:17+00"},
           {"2026-12-17 08:00:05.3+00", "2026-12-17 08:00:17.61+00"},
           {"2026-12-17 08:00:09.1+00", "2026-12-17 08:00:09.7+00"},
           {"2026-12-17 08:00:09.5+00", "2026-12-17 08:00:10+00"},
           {"2026-12-17 08:00:29.9+00", "infinity"},
           {"2026-12-17 08:01:30.3+00", "2026-12-17 08:02:41.7+00"}}) {
    EXPECT_EQ(count(conn, kRollupMismatchSql, db::Params().add(4).add(from).add(to)), 0)
        << from << " to " << to;
    EXPECT_EQ(count(conn, kClosestMismatchSql, db::Params().add(4).add(from).add(to)), 0)
        << from << " to " << to;
    EXPECT_EQ(count(conn, kPerMinuteMismatchSql, db::Params().add(4).add(from).add(to)), 0)
        << from << " to " << to;
  }
  EXPECT_EQ(count(conn, "SELECT sum(scans) FROM laser_scan_seconds WHERE robot_id = 4"), 3600);
  EXPECT_EQ(count(conn, "SELECT sum(scans) FROM scans_per_minute WHERE robot_id = 4"), 3600);
  EXPECT_EQ(count(conn, "SELECT sum(points) FROM scans_per_minute WHERE robot_id = 4"), 3600 * 5);
  // Over the whole history, the windowed form is the view.
  EXPECT_EQ(count(conn,
                  "SELECT count(*) FROM ((SELECT minute, scans, points, first_scan, last_scan "
                  "FROM scans_per_minute WHERE robot_id = 4) EXCEPT ALL (SELECT * FROM "
                  "scans_per_minute_between(4, '-infinity', 'infinity'))) d"),
            0);
}

// A retried batch (ON CONFLICT DO NOTHING) and rows moved out of the default partition are not
// counted twice.
TEST(ScanSeconds, RetriesAndPartitionMovesAreCountedOnce) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  conn.exec("CREATE TEMP TABLE staged (LIKE laser_scan_data)");
  conn.exec(
      "INSERT INTO staged SELECT 5, g, now() - interval '2 days' + g * interval '25 ms', g, 0, 0, "
      "0, 0.1, 1, 1, 500 + g, 0, 0, laser_values_pack(ARRAY[500 + g]), NULL "
      "FROM generate_series(1, 100) g");
  for (int attempt = 0; attempt < 2; ++attempt) {
    conn.exec("INSERT INTO laser_scan_data SELECT * FROM staged ON CONFLICT DO NOTHING");
  }
  EXPECT_EQ(count(conn, "SELECT sum(scans) FROM laser_scan_seconds WHERE robot_id = 5"), 100);
  // Two days ago has no partition yet: the rows wait in the default ones until maintenance.
  EXPECT_EQ(count(conn, "SELECT count(*) FROM laser_scan_seconds_default"),
            count(conn,
                  "SELECT count(DISTINCT date_trunc('second', host_time)) FROM "
                  "laser_scan_data_default"));
  conn.exec("SELECT * FROM relay_history_maintain(30)");
  EXPECT_EQ(count(conn, "SELECT count(*) FROM laser_scan_seconds_default"), 0);
  EXPECT_EQ(count(conn, "SELECT count(*) FROM laser_scan_data_default"), 0);
  EXPECT_EQ(count(conn, "SELECT sum(scans) FROM laser_scan_seconds WHERE robot_id = 5"), 100);
  EXPECT_EQ(count(conn, kRollupMismatchSql, db::Params().add(5).add("-infinity").add("infinity")),
            0);
}

}  // namespace
}  // namespace relay
