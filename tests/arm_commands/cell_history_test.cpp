// The pick cell's history (schema/017): parts the camera saw, the belt's speed, and the arm's
// picks, each asked of generated rows whose answers the test works out itself, as the analyst.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "arm_sql.hpp"
#include "arm_test_support.hpp"
#include "relay/db/array_text.hpp"
#include "relay/db/error.hpp"
#include "test_database.hpp"
#include "test_login.hpp"

namespace relay {
namespace {

using arm_test::expect_sqlstate;

// Observations and estimates are placed at whole milliseconds after this minute boundary.
constexpr const char* kBase = "2026-12-17 10:00:00+00";
constexpr std::int64_t kMinuteMs = 60'000;
constexpr double kPxPerMm = 1.36;  // the paper's calibration at 700 mm

std::string ms_after_base(const std::string& column) {
  return "((extract(epoch FROM " + column +
         ") - extract(epoch FROM $1::timestamptz)) * 1000)"
         "::bigint";
}

struct Observation {
  int cell = 1;
  std::int64_t part = 0;
  std::int64_t t_ms = 0;
  double x_mm = 0.0;
  double y_mm = 0.0;
};

void store_observations(db::Connection& conn, const std::vector<Observation>& rows,
                        bool retry = false) {
  db::ArrayText cells, parts, times, xs_px, ys_px, xs_mm, ys_mm;
  for (const Observation& o : rows) {
    cells.add(o.cell);
    parts.add(o.part);
    times.add(o.t_ms);
    xs_px.add(o.x_mm * kPxPerMm);
    ys_px.add(o.y_mm * kPxPerMm);
    xs_mm.add(o.x_mm);
    ys_mm.add(o.y_mm);
  }
  conn.exec(
      "INSERT INTO part_observations (cell_id, part_id, \"time\", x_px, y_px, x_mm, y_mm) "
      "SELECT c, p, $1::timestamptz + t * interval '1 ms', xp, yp, xm, ym FROM "
      "unnest($2::integer[], "
      "$3::bigint[], $4::bigint[], $5::float8[], $6::float8[], $7::float8[], $8::float8[]) AS "
      "u(c, p, t, xp, yp, xm, ym)" +
          std::string(retry ? " ON CONFLICT DO NOTHING" : ""),
      db::Params()
          .add(kBase)
          .add(cells.str())
          .add(parts.str())
          .add(times.str())
          .add(xs_px.str())
          .add(ys_px.str())
          .add(xs_mm.str())
          .add(ys_mm.str()));
}

// Parts riding a 17 mm/s belt past the camera, each seen every 150-250 ms for 15-45 s, their
// first sightings spread over five minutes so that many cross a minute boundary.
std::vector<Observation> belt_of_parts(std::mt19937& rng, int cell, int parts,
                                       std::int64_t offset_ms) {
  std::vector<Observation> out;
  std::uniform_int_distribution<std::int64_t> start_jitter(0, 3000), step(150, 250),
      duration(15'000, 45'000);
  std::uniform_real_distribution<double> wobble(-0.4, 0.4);
  for (int p = 1; p <= parts; ++p) {
    const std::int64_t first = offset_ms + (p - 1) * 23'000 + start_jitter(rng);
    const std::int64_t last = first + duration(rng);
    const double y_mm = 60.0 + 3.0 * p;
    for (std::int64_t t = first; t <= last; t += step(rng)) {
      out.push_back({cell, p, t, 5.0 + 17.0 * static_cast<double>(t - first) / 1000.0 + wobble(rng),
                     y_mm + wobble(rng)});
    }
  }
  return out;
}

TEST(CellHistory, PartsSeenPerMinuteAndEachPartsFirstAndLastSighting) {
  testing::TestDatabase database;
  testing::TestLogin host(database, "host");
  testing::TestLogin analyst(database, "analyst");
  std::mt19937 rng(20261217);
  std::vector<Observation> rows = belt_of_parts(rng, 1, 12, 0);
  const std::vector<Observation> other_cell = belt_of_parts(rng, 2, 4, 5'000);
  // Two statements of interleaved rows (each part's sightings split between them, out of time
  // order), then the first repeated as a writer's retry: nothing is counted twice.
  std::shuffle(rows.begin(), rows.end(), rng);
  const std::vector<Observation> first(rows.begin(), rows.begin() + rows.size() / 2);
  const std::vector<Observation> second(rows.begin() + rows.size() / 2, rows.end());
  db::Connection writer = host.connect();
  store_observations(writer, second);
  store_observations(writer, first);
  store_observations(writer, first, true);
  store_observations(writer, other_cell);

  // Each part's summary, worked out from the rows.
  struct Summary {
    Observation first{}, last{};
    std::int64_t count = 0;
  };
  std::map<std::int64_t, Summary> parts;
  for (const Observation& o : rows) {
    auto [it, inserted] = parts.try_emplace(o.part, Summary{o, o, 0});
    Summary& s = it->second;
    if (o.t_ms < s.first.t_ms) s.first = o;
    if (o.t_ms > s.last.t_ms) s.last = o;
    ++s.count;
  }
  db::Connection reader = analyst.connect();
  db::Result summary = reader.exec(
      "SELECT part_id, " + ms_after_base("first_seen_at") + ", " + ms_after_base("last_seen_at") +
          ", observations, first_x_mm, first_y_mm, last_x_mm, last_y_mm FROM cell_parts "
          "WHERE cell_id = 1 ORDER BY part_id",
      db::Params().add(kBase));
  ASSERT_EQ(summary.rows(), static_cast<int>(parts.size()));
  int row = 0;
  for (const auto& [part, s] : parts) {
    SCOPED_TRACE(part);
    EXPECT_EQ(summary.int64(row, 0), part);
    EXPECT_EQ(summary.int64(row, 1), s.first.t_ms);
    EXPECT_EQ(summary.int64(row, 2), s.last.t_ms);
    EXPECT_EQ(summary.int64(row, 3), s.count);
    EXPECT_EQ(summary.float64(row, 4), s.first.x_mm);
    EXPECT_EQ(summary.float64(row, 5), s.first.y_mm);
    EXPECT_EQ(summary.float64(row, 6), s.last.x_mm);
    EXPECT_EQ(summary.float64(row, 7), s.last.y_mm);
    ++row;
  }

  // A window that starts and ends inside minutes, and after some parts were first seen.
  const std::int64_t from_ms = 20'500, to_ms = 200'000;
  struct Minute {
    std::set<std::int64_t> seen;
    std::int64_t fresh = 0, observations = 0;
  };
  std::map<std::int64_t, Minute> minutes;
  for (const Observation& o : rows) {
    if (o.t_ms < from_ms || o.t_ms >= to_ms) continue;
    Minute& m = minutes[o.t_ms / kMinuteMs];
    m.seen.insert(o.part);
    ++m.observations;
  }
  for (const auto& [part, s] : parts) {
    if (s.first.t_ms >= from_ms && s.first.t_ms < to_ms) ++minutes[s.first.t_ms / kMinuteMs].fresh;
  }
  db::Result answer = reader.exec(
      "SELECT " + ms_after_base("minute") +
          ", parts_seen, parts_new, observations FROM parts_seen_per_minute(1, $1::timestamptz + "
          "$2::bigint * interval '1 ms', $1::timestamptz + $3::bigint * interval '1 ms')",
      db::Params().add(kBase).add(from_ms).add(to_ms));
  ASSERT_EQ(answer.rows(), static_cast<int>(minutes.size()));
  row = 0;
  for (const auto& [minute, m] : minutes) {
    SCOPED_TRACE(minute);
    EXPECT_EQ(answer.int64(row, 0), minute * kMinuteMs);
    EXPECT_EQ(answer.int64(row, 1), static_cast<std::int64_t>(m.seen.size()));
    EXPECT_EQ(answer.int64(row, 2), m.fresh);
    EXPECT_EQ(answer.int64(row, 3), m.observations);
    ++row;
  }
  // The other cell's parts are its own.
  EXPECT_EQ(reader
                .exec("SELECT sum(parts_new) FROM parts_seen_per_minute(2, '-infinity', "
                      "'infinity')")
                .int64(0, 0),
            4);
}

TEST(CellHistory, BadObservationsAndEstimatesAreRefused) {
  testing::TestDatabase database;
  testing::TestLogin host(database, "host");
  db::Connection writer = host.connect();
  const std::string observation =
      "INSERT INTO part_observations (cell_id, part_id, \"time\", x_px, y_px, x_mm, y_mm) VALUES ";
  // A row breaking two constraints is reported by the first the server evaluates.
  struct Case {
    std::string sql;
    std::string constraint;
    std::string or_constraint = "-";
  };
  const std::vector<Case> cases = {
      {observation + "(1, 1, now(), 'NaN', 10, 1, 1)", "part_observations_numbers_finite",
       "part_observations_in_range"},
      {observation + "(1, 1, now(), 10, 10, 'Infinity', 1)", "part_observations_numbers_finite",
       "part_observations_in_range"},
      {observation + "(1, 1, now(), -1, 10, 1, 1)", "part_observations_in_range"},
      {observation + "(1, 1, now(), 10, 65536, 1, 1)", "part_observations_in_range"},
      {observation + "(1, 1, now(), 10, 10, 1, 100001)", "part_observations_in_range"},
      {observation + "(1, 1, '1999-12-31', 10, 10, 1, 1)", "part_observations_time_plausible"},
      {observation + "(1, 1, 'infinity', 10, 10, 1, 1)", "part_observations_time_plausible"},
      {observation + "(1, 0, now(), 10, 10, 1, 1)", "part_observations_part_id_check"},
      {"INSERT INTO belt_speed_estimates VALUES (1, now(), 'NaN', NULL)",
       "belt_speed_estimates_speed_finite"},
      {"INSERT INTO belt_speed_estimates VALUES (1, now(), 10000.5, NULL)",
       "belt_speed_estimates_speed_finite"},
      {"INSERT INTO belt_speed_estimates VALUES (1, '-infinity', 17, NULL)",
       "belt_speed_estimates_time_plausible"},
  };
  for (const Case& c : cases) {
    const std::string message = expect_sqlstate(writer, c.sql, "23514");
    EXPECT_TRUE(message.find(c.constraint) != std::string::npos ||
                message.find(c.or_constraint) != std::string::npos)
        << c.sql << ": " << message;
  }
  EXPECT_EQ(writer.exec("SELECT count(*) FROM part_observations").int64(0, 0), 0);
  EXPECT_EQ(writer.exec("SELECT count(*) FROM cell_parts").int64(0, 0), 0);
  // The writer reads the summary but cannot write it; the analyst writes nothing.
  arm_test::expect_refused(writer,
                           "INSERT INTO cell_parts VALUES (1, 1, now(), now(), 1, 0, 0, "
                           "0, 0)");
  testing::TestLogin analyst(database, "analyst");
  db::Connection reader = analyst.connect();
  reader.exec("SET SESSION CHARACTERISTICS AS TRANSACTION READ WRITE");
  arm_test::expect_refused(reader, observation + "(1, 1, now(), 10, 10, 1, 1)");
  arm_test::expect_refused(reader, "INSERT INTO belt_speed_estimates VALUES (1, now(), 17, NULL)");
}

TEST(CellHistory, BeltSpeedOverTimeInBucketsAlignedToTheEpoch) {
  testing::TestDatabase database;
  testing::TestLogin host(database, "host");
  testing::TestLogin analyst(database, "analyst");
  db::Connection writer = host.connect();
  std::mt19937 rng(17);
  std::normal_distribution<double> noise(0.0, 0.4);
  std::uniform_int_distribution<std::int64_t> gap(400, 1000);
  struct Estimate {
    int cell;
    std::int64_t t_ms;
    double speed_mm_s;
  };
  std::vector<Estimate> estimates;
  for (std::int64_t t = 0; t < 5 * kMinuteMs; t += gap(rng)) {
    // The belt slows from 17 to 15 mm/s in the third minute.
    estimates.push_back({1, t, (t < 2 * kMinuteMs ? 17.0 : 15.0) + noise(rng)});
    if (t % 3 == 0) estimates.push_back({2, t, 40.0 + noise(rng)});
  }
  db::ArrayText cells, times, speeds;
  for (const Estimate& e : estimates) {
    cells.add(e.cell);
    times.add(e.t_ms);
    speeds.add(e.speed_mm_s);
  }
  writer.exec(
      "INSERT INTO belt_speed_estimates (cell_id, \"time\", speed_mm_s) SELECT c, "
      "$1::timestamptz + t * interval '1 ms', s FROM unnest($2::integer[], $3::bigint[], "
      "$4::float8[]) AS u(c, t, s)",
      db::Params().add(kBase).add(cells.str()).add(times.str()).add(speeds.str()));

  db::Connection reader = analyst.connect();
  const std::int64_t base_epoch_ms =
      reader
          .exec("SELECT (extract(epoch FROM $1::timestamptz) * 1000)::bigint",
                db::Params().add(kBase))
          .int64(0, 0);
  const std::int64_t from_ms = 10'250, to_ms = 250'000;
  for (const std::int64_t bucket_s : {std::int64_t{60}, std::int64_t{7}}) {
    SCOPED_TRACE(bucket_s);
    struct Bucket {
      std::int64_t n = 0;
      double sum = 0.0, lo = 0.0, hi = 0.0;
    };
    std::map<std::int64_t, Bucket> buckets;  // by start, epoch ms
    for (const Estimate& e : estimates) {
      if (e.cell != 1 || e.t_ms < from_ms || e.t_ms >= to_ms) continue;
      const std::int64_t at = base_epoch_ms + e.t_ms;
      Bucket& b = buckets[at - at % (bucket_s * 1000)];
      b.lo = b.n == 0 ? e.speed_mm_s : std::min(b.lo, e.speed_mm_s);
      b.hi = b.n == 0 ? e.speed_mm_s : std::max(b.hi, e.speed_mm_s);
      b.sum += e.speed_mm_s;
      ++b.n;
    }
    db::Result answer = reader.exec(
        "SELECT (extract(epoch FROM bucket) * 1000)::bigint, estimates, mean_mm_s, min_mm_s, "
        "max_mm_s FROM belt_speed_over_time(1, $1::timestamptz + $2::bigint * interval '1 ms', "
        "$1::timestamptz + $3::bigint * interval '1 ms', $4::integer)",
        db::Params().add(kBase).add(from_ms).add(to_ms).add(bucket_s));
    ASSERT_EQ(answer.rows(), static_cast<int>(buckets.size()));
    int row = 0;
    for (const auto& [start, b] : buckets) {
      EXPECT_EQ(answer.int64(row, 0), start);
      EXPECT_EQ(answer.int64(row, 1), b.n);
      EXPECT_NEAR(answer.float64(row, 2), b.sum / static_cast<double>(b.n), 1e-9);
      EXPECT_EQ(answer.float64(row, 3), b.lo);
      EXPECT_EQ(answer.float64(row, 4), b.hi);
      ++row;
    }
  }
  for (const char* bucket : {"0", "-60", "86401"}) {
    const std::string message = expect_sqlstate(
        reader, "SELECT * FROM belt_speed_over_time(1, '-infinity', 'infinity', $1::integer)",
        db::Params().add(bucket), "22023");
    EXPECT_NE(message.find("is not in 1..86400"), std::string::npos) << message;
  }
  expect_sqlstate(reader, "SELECT * FROM belt_speed_over_time(1, '-infinity', 'infinity', NULL)",
                  "22023");
}

// Picks per arm over a window of pick times: generated commands (picks, places, moves without a
// part) with every kind of ack and none, counted by the test.
TEST(CellHistory, PicksAttemptedAndSucceededPerArm) {
  testing::TestDatabase database;
  testing::TestLogin host(database, "host");
  testing::TestLogin analyst(database, "analyst");
  testing::TestLogin arm3(database, "arm", 3);
  testing::TestLogin arm4(database, "arm", 4);
  db::Connection writer = host.connect();
  db::Connection arms[] = {arm3.connect(), arm4.connect()};
  std::mt19937 rng(3);
  std::uniform_int_distribution<std::int64_t> pick_offset_ms(10'000, 300'000);
  std::uniform_int_distribution<int> kind(0, 2), outcome(0, 6);
  const TimePoint base = arm_test::database_now(writer);
  struct Counts {
    std::int64_t commands = 0, attempted = 0, picked = 0, missed = 0;
  };
  const std::int64_t from_ms = 60'000, to_ms = 240'000;
  std::map<int, Counts> expected;
  for (int i = 0; i < 120; ++i) {
    const int arm_index = i % 2;
    const std::int32_t arm_id = 3 + arm_index;
    signing::ArmCommand c = arm_test::pick_command(writer, arm_id, 100 + i);
    // Issued together at `base`: every pick time lies inside its lease, and every lease is
    // still running when the loop stores it.
    c.issued_at = base;
    c.at_pick_time = base + std::chrono::milliseconds(pick_offset_ms(rng));
    c.expires_at = c.at_pick_time + std::chrono::seconds(30);
    const int k = kind(rng);  // 0: pick, 1: place (open), 2: move without a part
    if (k == 1) c.gripper = std::string(signing::kGripperOpen);
    if (k == 2) c.part_id.reset();
    const std::int64_t seq = arm_test::issue(writer, c);
    const bool is_pick = k == 0;
    // 0-2: executed with picked, missed, unknown; 3: rejected; 4: expired; 5: superseded;
    // 6: never acked.
    const int o = outcome(rng);
    std::optional<std::string> pick;
    if (is_pick && o == 0) pick = "picked";
    if (is_pick && o == 1) pick = "missed";
    const char* status = o <= 2   ? "executed"
                         : o == 3 ? "rejected"
                         : o == 4 ? "expired"
                                  : "superseded";
    if (o != 6) {
      arms[arm_index].exec(arm_sql::kArmAckSql,
                           db::Params()
                               .add(arm_id)
                               .add(seq)
                               .add(status)
                               .add(o == 3 ? "out of reach" : "")
                               .add(pick)
                               .add("now")
                               .add(o <= 2 ? std::optional<std::string>("now") : std::nullopt));
    }
    const std::int64_t at_ms =
        std::chrono::duration_cast<std::chrono::milliseconds>(c.at_pick_time - base).count();
    if (!is_pick || at_ms < from_ms || at_ms >= to_ms) continue;
    Counts& n = expected[arm_id];
    ++n.commands;
    n.attempted += o <= 2;
    n.picked += o == 0;
    n.missed += o == 1;
  }
  ASSERT_EQ(expected.size(), 2u);

  db::Connection reader = analyst.connect();
  const std::string window =
      "'epoch'::timestamptz + $1::bigint * interval '1 microsecond', "
      "'epoch'::timestamptz + $2::bigint * interval '1 microsecond'";
  const db::Params bounds = db::Params()
                                .add(arm_test::us_of(base + std::chrono::milliseconds(from_ms)))
                                .add(arm_test::us_of(base + std::chrono::milliseconds(to_ms)));
  db::Result all = reader.exec("SELECT * FROM arm_picks_between(NULL, " + window + ")", bounds);
  ASSERT_EQ(all.rows(), 2);
  int row = 0;
  for (const auto& [arm_id, n] : expected) {
    SCOPED_TRACE(arm_id);
    EXPECT_EQ(all.int64(row, 0), arm_id);
    EXPECT_EQ(all.int64(row, 1), n.commands);
    EXPECT_EQ(all.int64(row, 2), n.attempted);
    EXPECT_EQ(all.int64(row, 3), n.picked);
    EXPECT_EQ(all.int64(row, 4), n.missed);
    ASSERT_GT(n.attempted, 0);
    EXPECT_DOUBLE_EQ(all.float64(row, 5),
                     static_cast<double>(n.picked) / static_cast<double>(n.attempted));
    ++row;
  }
  db::Result one = reader.exec("SELECT * FROM arm_picks_between(4, " + window + ")", bounds);
  ASSERT_EQ(one.rows(), 1);
  EXPECT_EQ(one.int64(0, 1), expected[4].commands);
  // An arm with no picks in the window has no row; its ratio would be NULL, never 0/0.
  EXPECT_EQ(reader.exec("SELECT * FROM arm_picks_between(9, " + window + ")", bounds).rows(), 0);
}

// arm_command_latency: how long the arm took to see and to execute each command, and how late
// it was at the pick point, as the arm itself may ask.
TEST(CellHistory, ArmCommandLatencyAndPickLateness) {
  testing::TestDatabase database;
  testing::TestLogin host(database, "host");
  testing::TestLogin arm3(database, "arm", 3);
  db::Connection writer = host.connect();
  db::Connection arm = arm3.connect();
  struct Case {
    std::int64_t lead_ms, receive_ms, lateness_ms;
  };
  const Case cases[] = {{2000, 20, -50}, {2500, 35, 0}, {3000, 5, 120}};
  std::vector<std::int64_t> seqs;
  for (const Case& k : cases) {
    const signing::ArmCommand c =
        arm_test::pick_command(writer, 3, 1, std::chrono::milliseconds(k.lead_ms));
    const std::int64_t seq = arm_test::issue(writer, c);
    seqs.push_back(seq);
    arm.exec(
        "INSERT INTO arm_command_acks (arm_id, seq, status, pick_outcome, received_at, "
        "executed_at) VALUES (3, $1::bigint, 'executed', 'picked', "
        "'epoch'::timestamptz + $2::bigint * interval '1 microsecond', "
        "'epoch'::timestamptz + $3::bigint * interval '1 microsecond')",
        db::Params()
            .add(seq)
            .add(arm_test::us_of(c.issued_at + std::chrono::milliseconds(k.receive_ms)))
            .add(arm_test::us_of(c.at_pick_time + std::chrono::milliseconds(k.lateness_ms))));
  }
  // And one not acked yet: its latencies are NULL.
  const std::int64_t pending = arm_test::issue(writer, arm_test::pick_command(writer, 3, 2));
  db::Result r = arm.exec(
      "SELECT seq, receive_latency_ms, execute_latency_ms, pick_lateness_ms, status "
      "FROM arm_command_latency ORDER BY seq");
  ASSERT_EQ(r.rows(), 4);
  for (int i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(r.int64(i, 0), seqs[static_cast<std::size_t>(i)]);
    EXPECT_NEAR(r.float64(i, 1), static_cast<double>(cases[i].receive_ms), 1e-6);
    EXPECT_NEAR(r.float64(i, 2), static_cast<double>(cases[i].lead_ms + cases[i].lateness_ms),
                1e-6);
    EXPECT_NEAR(r.float64(i, 3), static_cast<double>(cases[i].lateness_ms), 1e-6);
  }
  EXPECT_EQ(r.int64(3, 0), pending);
  EXPECT_TRUE(r.is_null(3, 1));
  EXPECT_TRUE(r.is_null(3, 4));
}

}  // namespace
}  // namespace relay
