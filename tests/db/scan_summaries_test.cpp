// Per-scan summaries (schema/009): computed when a scan is stored, backfilled by the migration,
// equal to what a full unnest of the ranges computes, and the named queries built on them give
// the answers they gave before.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <string>

#include "relay/db/migrator.hpp"
#include "test_database.hpp"

namespace relay {
namespace {

namespace fs = std::filesystem;

// The nearest valid return of every scan as 003's full unnest computes it, against the summary
// table: rows that differ (empty when they agree).
constexpr const char* kMismatchesSql = R"(
    WITH full_unnest AS (
        SELECT s.robot_id, s.scan_seq, s.host_time, cardinality(s.ranges_mm) AS points,
               (SELECT count(*) FROM unnest(s.ranges_mm) r WHERE r >= 20)::integer AS valid_points,
               n.range_mm AS nearest_mm, s.start_step + n.i::integer - 1 AS nearest_step,
               s.angle_min_rad + (n.i - 1) * s.angle_step_rad AS nearest_angle_rad
        FROM laser_scans s
        LEFT JOIN LATERAL (SELECT r AS range_mm, i FROM unnest(s.ranges_mm) WITH ORDINALITY u(r, i)
                           WHERE r >= 20 ORDER BY r, i LIMIT 1) n ON true)
    SELECT count(*) FROM (
        (SELECT * FROM full_unnest EXCEPT ALL
         SELECT robot_id, scan_seq, host_time, points, valid_points, nearest_mm, nearest_step,
                nearest_angle_rad FROM laser_scan_summaries)
        UNION ALL
        (SELECT robot_id, scan_seq, host_time, points, valid_points, nearest_mm, nearest_step,
                nearest_angle_rad FROM laser_scan_summaries EXCEPT ALL
         SELECT * FROM full_unnest)) d)";

// 003's nearest_obstacle_per_second, the full unnest, as a query: the reference answer (with
// the lowest angle breaking a tie between scans, which 003 left to the plan).
constexpr const char* kNearestPerSecondBeforeSql = R"(
    WITH points AS (
        SELECT date_trunc('second', s.host_time) AS second, r.range_mm,
               s.start_step + r.i::integer - 1 AS step,
               degrees(s.angle_min_rad + (r.i - 1) * s.angle_step_rad) AS angle_deg
        FROM laser_scans s, unnest(s.ranges_mm) WITH ORDINALITY AS r(range_mm, i)
        WHERE s.robot_id = $1 AND s.host_time >= $2::timestamptz AND s.host_time < $3::timestamptz
          AND r.range_mm >= 20
    ), nearest AS (
        SELECT DISTINCT ON (second) second, range_mm, step, angle_deg
        FROM points ORDER BY second, range_mm, step, angle_deg
    ), counts AS (
        SELECT date_trunc('second', host_time) AS second, count(*) AS scans
        FROM laser_scans
        WHERE robot_id = $1 AND host_time >= $2::timestamptz AND host_time < $3::timestamptz
        GROUP BY 1
    )
    SELECT n.second, n.range_mm, n.step, n.angle_deg, c.scans
    FROM nearest n JOIN counts c USING (second))";

// Scans with ties, error codes, all-invalid scans, partial step windows and odd angles.
void store_scans(db::Connection& conn, int robot, int count, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> range(0, 3000);
  std::uniform_int_distribution<int> kind(0, 9);
  for (int k = 1; k <= count; ++k) {
    const int start = k % 7 == 0 ? 100 : 0;
    const int end = k % 7 == 0 ? 300 : 1080;
    std::string ranges = "{";
    for (int i = start; i <= end; ++i) {
      int r = range(rng);
      if (k % 11 == 0) r = r % 20;            // every return an error code
      if (k % 5 == 0 && i % 97 == 3) r = 25;  // ties at the nearest range
      ranges += (i == start ? "" : ",") + std::to_string(r);
    }
    ranges += "}";
    conn.exec(
        "INSERT INTO laser_scans (robot_id, scan_seq, sensor_time_ms, host_time, start_step, "
        "end_step, angle_min_rad, ranges_mm) VALUES ($1, $2::bigint, $2::integer, "
        "'2026-12-17 10:00:00+00'::timestamptz + $2::integer * interval '25 ms', $3, $4, $5, "
        "$6)",
        db::Params()
            .add(robot)
            .add(std::int64_t{k})
            .add(start)
            .add(end)
            .add(-2.356194490192345 + 0.001 * kind(rng))
            .add(ranges));
  }
}

TEST(ScanSummaries, EveryStoredScanHasTheSummaryAFullUnnestComputes) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  store_scans(conn, 1, 300, 7);
  store_scans(conn, 2, 50, 8);
  EXPECT_EQ(conn.exec("SELECT count(*) FROM laser_scan_summaries").int64(0, 0), 350);
  EXPECT_EQ(conn.exec(kMismatchesSql).int64(0, 0), 0);
  // All-invalid scans are summarized too, with no nearest return.
  EXPECT_GT(conn.exec("SELECT count(*) FROM laser_scan_summaries WHERE nearest_mm IS NULL "
                      "AND valid_points = 0")
                .int64(0, 0),
            0);
  // A repeat that ON CONFLICT skips adds no second summary.
  conn.exec(
      "INSERT INTO laser_scans SELECT * FROM laser_scans WHERE robot_id = 1 "
      "ON CONFLICT DO NOTHING");
  EXPECT_EQ(conn.exec("SELECT count(*) FROM laser_scan_summaries").int64(0, 0), 350);
}

TEST(ScanSummaries, NearestObstaclePerSecondAnswersAsTheFullUnnestDid) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  store_scans(conn, 1, 400, 11);
  const db::Params window =
      db::Params().add(1).add("2026-12-17 10:00:00+00").add("2026-12-17 10:00:08+00");
  const std::string diff =
      std::string("SELECT count(*) FROM ((") + kNearestPerSecondBeforeSql +
      " EXCEPT ALL SELECT * FROM nearest_obstacle_per_second($1, $2::timestamptz, "
      "$3::timestamptz)) UNION ALL (SELECT * FROM nearest_obstacle_per_second($1, "
      "$2::timestamptz, $3::timestamptz) EXCEPT ALL (" +
      kNearestPerSecondBeforeSql + "))) d";
  EXPECT_EQ(conn.exec(diff, window).int64(0, 0), 0);
  EXPECT_GT(conn.exec("SELECT count(*) FROM nearest_obstacle_per_second($1, $2::timestamptz, "
                      "$3::timestamptz)",
                      window)
                .int64(0, 0),
            5);
  // scans_per_minute counts the same scans and points as the ranges themselves.
  EXPECT_EQ(
      conn.exec("SELECT sum(points)::bigint FROM scans_per_minute WHERE robot_id = 1").int64(0, 0),
      conn.exec("SELECT sum(cardinality(ranges_mm))::bigint FROM laser_scans "
                "WHERE robot_id = 1")
          .int64(0, 0));
}

TEST(ScanSummaries, TheMigrationSummarizesTheScansAlreadyStored) {
  testing::TestDatabase database(false);
  db::Connection conn = database.connect();
  const fs::path before = fs::temp_directory_path() / ("relay_schema_" + testing::unique_suffix());
  fs::create_directories(before);
  for (const auto& entry : fs::directory_iterator(RELAY_SCHEMA_DIR_FOR_TESTS)) {
    const std::string name = entry.path().filename().string();
    if (name.size() > 4 && name.substr(0, 3) < "009") fs::copy(entry.path(), before / name);
  }
  db::Migrator(before).migrate(conn);
  fs::remove_all(before);
  ASSERT_EQ(conn.exec("SELECT to_regclass('laser_scan_summaries') IS NULL").text(0, 0), "t");
  store_scans(conn, 3, 120, 5);
  const std::vector<int> applied = db::Migrator(RELAY_SCHEMA_DIR_FOR_TESTS).migrate(conn);
  ASSERT_FALSE(applied.empty());
  EXPECT_EQ(applied.front(), 9);
  EXPECT_EQ(conn.exec("SELECT count(*) FROM laser_scan_summaries WHERE robot_id = 3").int64(0, 0),
            120);
  EXPECT_EQ(conn.exec(kMismatchesSql).int64(0, 0), 0);
}

// The host's own writer path: rows COPYed into staging and moved with ON CONFLICT DO NOTHING.
TEST(ScanSummaries, ScansMovedFromStagingInOneStatementAreAllSummarized) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  conn.exec("CREATE TEMP TABLE staged (LIKE laser_scans INCLUDING DEFAULTS)");
  conn.exec(
      "INSERT INTO staged (robot_id, scan_seq, sensor_time_ms, host_time, ranges_mm) "
      "SELECT 4, g, g, '2026-12-17 11:00:00+00'::timestamptz + g * interval '25 ms', "
      "array_fill(1000 + g, ARRAY[1081]) FROM generate_series(1, 200) g");
  conn.exec("INSERT INTO laser_scans SELECT * FROM staged ON CONFLICT DO NOTHING");
  EXPECT_EQ(conn.exec("SELECT count(*), min(nearest_mm), max(nearest_mm) FROM "
                      "laser_scan_summaries WHERE robot_id = 4")
                .int64(0, 0),
            200);
  EXPECT_EQ(conn.exec("SELECT count(*) FROM laser_scan_summaries WHERE robot_id = 4 AND "
                      "nearest_mm = 1000 + scan_seq AND nearest_step = 0 AND valid_points = 1081")
                .int64(0, 0),
            200);
  EXPECT_EQ(conn.exec(kMismatchesSql).int64(0, 0), 0);
}

}  // namespace
}  // namespace relay
