#include <gtest/gtest.h>

#include "relay/db/copy_writer.hpp"
#include "relay/db/pipeline.hpp"
#include "relay/db/staged_copy.hpp"
#include "relay/db/transaction.hpp"
#include "test_database.hpp"

namespace relay {
namespace {

// The db layer's tests write a plain table shaped like the paper's sensor data table, so that
// they test COPY, pipelines and transactions, not the product's history storage (schema/010).
constexpr const char* kCreatePoints =
    "CREATE TABLE paper_points (robot_id integer NOT NULL, scan_seq bigint NOT NULL, "
    "step integer NOT NULL, data integer NOT NULL, \"timestamp\" integer NOT NULL, "
    "\"time\" varchar(50) NOT NULL, PRIMARY KEY (robot_id, scan_seq, step))";

constexpr const char* kCopyPoints =
    "COPY paper_points (robot_id, scan_seq, step, data, \"timestamp\", \"time\") FROM STDIN";

std::int64_t count(db::Connection& conn, const std::string& table) {
  return conn.exec("SELECT count(*) FROM " + table).int64(0, 0);
}

// A batch sent again after its first commit went through (the reply was lost): the rows already
// stored are skipped, the new ones written, and nothing fails on the primary key.
TEST(StagedCopy, ARepeatedBatchStoresOnlyItsNewRows) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  conn.exec(kCreatePoints);
  conn.exec(db::StagedCopy::create_staging_sql("paper_points", "staged_points"));
  const char* columns = "robot_id, scan_seq, step, data, \"timestamp\", \"time\"";
  auto send = [&](std::initializer_list<int> steps) {
    db::Transaction tx(conn);
    db::StagedCopy staged(conn, "paper_points", "staged_points", columns, 6);
    for (int step : steps) {
      staged.rows().field(1).field(std::int64_t{5}).field(step).field(100 + step).field(0);
      staged.rows().field("t").end_row();
    }
    const std::int64_t inserted = staged.finish();
    tx.commit();
    return inserted;
  };
  EXPECT_EQ(send({0, 1, 2}), 3);
  EXPECT_EQ(send({1, 2, 3}), 1);
  EXPECT_EQ(
      conn.exec("SELECT string_agg(data::text, ',' ORDER BY step) FROM paper_points").text(0, 0),
      "100,101,102,103");
  // The staging table emptied itself at each commit.
  EXPECT_EQ(count(conn, "staged_points"), 0);
}

TEST(CopyWriter, RoundTripsValuesNullsAndAwkwardText) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  conn.exec(kCreatePoints);
  const std::string awkward = "tab\there\nnewline \\backslash \"quote\" é";
  {
    db::CopyWriter copy(conn,
                        "COPY detections (robot_id, frame_seq, kind, idx, \"time\", box_x, "
                        "corners, score, inliers) FROM STDIN",
                        9);
    copy.field(7)
        .field(std::int64_t{1})
        .field("target")
        .field(0)
        .field("2026-01-02 03:04:05.678+00");
    copy.field(-12).field("{1.5,2.25,3,4,5,6,7,8}").field(0.1 + 0.2).field(42);
    copy.end_row();
    copy.field(7).field(std::int64_t{1}).field("moving").field(0).field("2026-01-02 03:04:05+00");
    copy.null().null().null().null();
    copy.end_row();
    EXPECT_EQ(copy.finish(), 2);
  }
  db::Result r = conn.exec(
      "SELECT box_x, corners[2], score, inliers, box_y IS NULL FROM detections WHERE kind = "
      "'target'");
  EXPECT_EQ(r.int64(0, 0), -12);
  EXPECT_DOUBLE_EQ(r.float64(0, 1), 2.25);
  EXPECT_DOUBLE_EQ(r.float64(0, 2), 0.1 + 0.2);  // shortest round-trip text loses nothing
  EXPECT_EQ(r.int64(0, 3), 42);
  db::Result nulls = conn.exec(
      "SELECT box_x IS NULL, corners IS NULL, score IS NULL FROM detections WHERE "
      "kind = 'moving'");
  EXPECT_EQ(nulls.text(0, 0), "t");
  EXPECT_EQ(nulls.text(0, 1), "t");
  EXPECT_EQ(nulls.text(0, 2), "t");

  {
    db::CopyWriter copy(conn, kCopyPoints, 6);
    copy.field(1).field(std::int64_t{9}).field(0).field(1000).field(25).field(awkward);
    copy.end_row();
    copy.finish();
  }
  EXPECT_EQ(conn.exec("SELECT \"time\" FROM paper_points WHERE scan_seq = 9").text(0, 0), awkward);
}

TEST(CopyWriter, Varchar50BoundIsEnforcedAndTheWholeBatchIsRefused) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  conn.exec(kCreatePoints);
  {
    db::CopyWriter copy(conn, kCopyPoints, 6);
    copy.field(1).field(std::int64_t{1}).field(0).field(1).field(1).field(std::string(50, 'x'));
    copy.end_row();
    EXPECT_EQ(copy.finish(), 1);
  }
  db::CopyWriter copy(conn, kCopyPoints, 6);
  for (int step = 0; step < 100; ++step) {
    copy.field(1).field(std::int64_t{2}).field(step).field(1).field(1);
    copy.field(std::string(step == 99 ? 51 : 10, 'y'));
    copy.end_row();
  }
  try {
    copy.finish();
    FAIL() << "a 51-character time was stored in varchar(50)";
  } catch (const db::DbError& e) {
    EXPECT_EQ(e.sqlstate(), "22001") << e.what();
  }
  EXPECT_EQ(count(conn, "paper_points"), 1);
  EXPECT_EQ(conn.exec("SELECT 1").int64(0, 0), 1);  // the connection is still usable
}

TEST(CopyWriter, MalformedRowAbortsTheCopyAndStoresNothing) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  conn.exec(kCreatePoints);
  {
    db::CopyWriter copy(conn, kCopyPoints, 6);
    copy.field(1).field(std::int64_t{1}).field(0).field(1).field(1).field("ok");
    copy.end_row();
    copy.field(1).field(std::int64_t{1}).field(1).field(1);  // two fields short
    try {
      copy.end_row();
      FAIL() << "a short row was accepted";
    } catch (const db::DbError& e) {
      EXPECT_NE(std::string(e.what()).find("4 fields, expected 6"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(count(conn, "paper_points"), 0);

  {
    db::CopyWriter copy(conn, kCopyPoints, 6);
    copy.field(1).field(std::int64_t{1}).field(0).field("not a number").field(1).field("t");
    copy.end_row();
    try {
      copy.finish();
      FAIL() << "a non-integer was stored";
    } catch (const db::DbError& e) {
      EXPECT_EQ(e.sqlstate(), "22P02") << e.what();
    }
  }
  EXPECT_EQ(count(conn, "paper_points"), 0);
}

TEST(CopyWriter, DestroyedWithoutFinishStoresNothing) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  conn.exec(kCreatePoints);
  {
    db::CopyWriter copy(conn, kCopyPoints, 6);
    copy.field(1).field(std::int64_t{1}).field(0).field(1).field(1).field("t");
    copy.end_row();
  }
  EXPECT_EQ(count(conn, "paper_points"), 0);
}

TEST(Pipeline, RoundTripsInOneTransaction) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  conn.exec(kCreatePoints);
  conn.prepare("insert_point",
               "INSERT INTO paper_points (robot_id, scan_seq, step, data, \"timestamp\", \"time\") "
               "VALUES ($1, $2, $3, $4, $5, $6)");
  {
    db::Pipeline pipeline(conn);
    pipeline.send("BEGIN");
    for (int step = 0; step < 1081; ++step) {
      db::Params p;
      p.add(3).add(std::int64_t{5}).add(step).add(1000 + step).add(125).add("2026-01-01");
      pipeline.send_prepared("insert_point", p);
    }
    pipeline.send("COMMIT");
    EXPECT_EQ(pipeline.sync(), 1081);
  }
  EXPECT_EQ(conn.exec("SELECT sum(data) FROM paper_points").int64(0, 0),
            1081 * 1000 + 1080 * 1081 / 2);
}

TEST(Pipeline, ErrorMidwayRollsBackAndIsReportedWithSqlstate) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  conn.exec(kCreatePoints);
  conn.prepare("insert_point",
               "INSERT INTO paper_points (robot_id, scan_seq, step, data, \"timestamp\", \"time\") "
               "VALUES ($1, $2, $3, $4, $5, $6)");
  {
    db::Pipeline pipeline(conn);
    pipeline.send("BEGIN");
    for (int step = 0; step < 10; ++step) {
      db::Params p;
      // step 5 repeats step 4: a primary key violation in the middle of the batch
      p.add(3).add(std::int64_t{5}).add(step == 5 ? 4 : step).add(1).add(1).add("t");
      pipeline.send_prepared("insert_point", p);
    }
    pipeline.send("COMMIT");
    try {
      pipeline.sync();
      FAIL() << "duplicate key accepted";
    } catch (const db::DbError& e) {
      EXPECT_EQ(e.sqlstate(), "23505") << e.what();
    }
  }
  // The failed batch was rolled back as a unit and the connection is ready for more.
  EXPECT_EQ(count(conn, "paper_points"), 0);
}

TEST(Transaction, RollsBackWhenNotCommitted) {
  testing::TestDatabase database;
  db::Connection conn = database.connect();
  conn.exec(kCreatePoints);
  {
    db::Transaction tx(conn);
    conn.exec("INSERT INTO paper_points VALUES (1, 1, 0, 1, 1, 't')");
  }
  EXPECT_EQ(count(conn, "paper_points"), 0);
  {
    db::Transaction tx(conn);
    conn.exec("INSERT INTO paper_points VALUES (1, 1, 0, 1, 1, 't')");
    tx.commit();
  }
  EXPECT_EQ(count(conn, "paper_points"), 1);
}

}  // namespace
}  // namespace relay
