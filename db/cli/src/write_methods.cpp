#include "relay/dbcli/write_methods.hpp"

#include <chrono>
#include <cstdio>
#include <optional>
#include <stdexcept>

#include "relay/db/array_text.hpp"
#include "relay/db/binary_copy_writer.hpp"
#include "relay/db/connection.hpp"
#include "relay/db/copy_writer.hpp"
#include "relay/db/pipeline.hpp"
#include "relay/db/transaction.hpp"

namespace relay::dbcli {

namespace {

const std::string kPoints = std::string(kBenchSchema) + ".laser_points";
const std::string kScans = std::string(kBenchSchema) + ".laser_scans";
const std::string kInsertPoint = "INSERT INTO " + kPoints +
                                 " (robot_id, scan_seq, step, data, \"timestamp\", \"time\") "
                                 "VALUES ($1, $2, $3, $4, $5, $6)";

db::Params point_params(const Transmission& t, const ScanPoint& p) {
  db::Params params;
  params.add(t.robot_id).add(t.scan_seq).add(p.step).add(p.data_mm).add(p.timestamp_ms).add(p.time);
  return params;
}

// Base for methods that keep one connection across transmissions.
class PersistentMethod : public WriteMethod {
 public:
  void open(const std::string& dsn) override { conn_.emplace(dsn); }
  void close() override { conn_.reset(); }

 protected:
  db::Connection& conn() { return *conn_; }

 private:
  std::optional<db::Connection> conn_;
};

// Paper method 1: open, write one row, close, for every row.
class PaperMethod1 final : public WriteMethod {
 public:
  std::string name() const override { return "paper1"; }
  std::string description() const override {
    return "paper method 1: connect, INSERT, disconnect per row";
  }
  void open(const std::string& dsn) override { dsn_ = dsn; }
  void write(const Transmission& t) override {
    for (const ScanPoint& p : t.points) {
      db::Connection conn(dsn_);
      conn.exec(kInsertPoint, point_params(t, p));
    }
  }
  void close() override {}

 private:
  std::string dsn_;
};

// Paper method 2: one connection per transmission, the rows written one after another.
class PaperMethod2 final : public WriteMethod {
 public:
  std::string name() const override { return "paper2"; }
  std::string description() const override {
    return "paper method 2: connect once per transmission, INSERT per row";
  }
  void open(const std::string& dsn) override { dsn_ = dsn; }
  void write(const Transmission& t) override {
    db::Connection conn(dsn_);
    for (const ScanPoint& p : t.points) conn.exec(kInsertPoint, point_params(t, p));
  }
  void close() override {}

 private:
  std::string dsn_;
};

class PerRowAutocommit final : public PersistentMethod {
 public:
  std::string name() const override { return "row-autocommit"; }
  std::string description() const override {
    return "prepared INSERT per row, each its own transaction";
  }
  void open(const std::string& dsn) override {
    PersistentMethod::open(dsn);
    conn().prepare("insert_point", kInsertPoint);
  }
  void write(const Transmission& t) override {
    for (const ScanPoint& p : t.points) conn().exec_prepared("insert_point", point_params(t, p));
  }
};

class PerRowTransaction final : public PersistentMethod {
 public:
  std::string name() const override { return "row-transaction"; }
  std::string description() const override {
    return "prepared INSERT per row inside one transaction";
  }
  void open(const std::string& dsn) override {
    PersistentMethod::open(dsn);
    conn().prepare("insert_point", kInsertPoint);
  }
  void write(const Transmission& t) override {
    db::Transaction tx(conn());
    for (const ScanPoint& p : t.points) conn().exec_prepared("insert_point", point_params(t, p));
    tx.commit();
  }
};

class MultiRowInsert final : public PersistentMethod {
 public:
  std::string name() const override { return "multi-row-insert"; }
  std::string description() const override {
    return "one INSERT ... VALUES (...), (...) with 6 parameters per row";
  }
  void write(const Transmission& t) override {
    const std::string statement = "insert_" + std::to_string(t.points.size());
    if (prepared_rows_ != t.points.size()) {
      std::string sql = "INSERT INTO " + kPoints +
                        " (robot_id, scan_seq, step, data, \"timestamp\", \"time\") VALUES ";
      for (std::size_t i = 0; i < t.points.size(); ++i) {
        const std::size_t b = i * 6;
        sql += (i ? ",(" : "(");
        for (int k = 1; k <= 6; ++k) sql += "$" + std::to_string(b + k) + (k < 6 ? "," : ")");
      }
      conn().prepare(statement, sql);
      prepared_rows_ = t.points.size();
    }
    db::Params params;
    for (const ScanPoint& p : t.points) {
      params.add(t.robot_id)
          .add(t.scan_seq)
          .add(p.step)
          .add(p.data_mm)
          .add(p.timestamp_ms)
          .add(p.time);
    }
    conn().exec_prepared(statement, params);
  }

 private:
  std::size_t prepared_rows_ = 0;
};

// One member of every point as array text, e.g. the ranges as "{900,400,19}".
template <typename Field>
std::string point_array(const std::vector<ScanPoint>& points, Field ScanPoint::*field) {
  db::ArrayText out;
  for (const ScanPoint& p : points) out.add(p.*field);
  return out.str();
}

class UnnestArrays final : public PersistentMethod {
 public:
  std::string name() const override { return "unnest-insert"; }
  std::string description() const override {
    return "one INSERT ... SELECT FROM unnest() of four array parameters";
  }
  void open(const std::string& dsn) override {
    PersistentMethod::open(dsn);
    conn().prepare("insert_unnest",
                   "INSERT INTO " + kPoints +
                       " (robot_id, scan_seq, step, data, \"timestamp\", \"time\") "
                       "SELECT $1, $2, u.s, u.d, u.ts, u.t FROM unnest($3::integer[], "
                       "$4::integer[], $5::integer[], $6::varchar(50)[]) AS u(s, d, ts, t)");
  }
  void write(const Transmission& t) override {
    db::Params params;
    params.add(t.robot_id).add(t.scan_seq).add(point_array(t.points, &ScanPoint::step));
    params.add(point_array(t.points, &ScanPoint::data_mm));
    params.add(point_array(t.points, &ScanPoint::timestamp_ms));
    params.add(point_array(t.points, &ScanPoint::time));
    conn().exec_prepared("insert_unnest", params);
  }
};

class PipelineInsert final : public PersistentMethod {
 public:
  std::string name() const override { return "pipeline"; }
  std::string description() const override {
    return "prepared INSERT per row in libpq pipeline mode, one transaction, one sync";
  }
  void open(const std::string& dsn) override {
    PersistentMethod::open(dsn);
    conn().prepare("insert_point", kInsertPoint);
  }
  void write(const Transmission& t) override {
    db::Pipeline pipeline(conn());
    pipeline.send("BEGIN");
    for (const ScanPoint& p : t.points) pipeline.send_prepared("insert_point", point_params(t, p));
    pipeline.send("COMMIT");
    pipeline.sync();
  }
};

class CopyText final : public PersistentMethod {
 public:
  std::string name() const override { return "copy"; }
  std::string description() const override { return "COPY FROM STDIN, text format"; }
  void write(const Transmission& t) override {
    db::CopyWriter copy(
        conn(),
        "COPY " + kPoints + " (robot_id, scan_seq, step, data, \"timestamp\", \"time\") FROM STDIN",
        6);
    for (const ScanPoint& p : t.points) {
      copy.field(t.robot_id).field(t.scan_seq).field(p.step).field(p.data_mm);
      copy.field(p.timestamp_ms).field(p.time);
      copy.end_row();
    }
    copy.finish();
  }
};

// The same rows as CopyText, sent as binary COPY: the server reads integers and the text column
// as they are instead of parsing every field of 1081 rows.
class CopyBinary final : public PersistentMethod {
 public:
  std::string name() const override { return "copy-binary"; }
  std::string description() const override { return "COPY FROM STDIN, binary format"; }
  void write(const Transmission& t) override {
    db::BinaryCopyWriter copy(conn(),
                              "COPY " + kPoints +
                                  " (robot_id, scan_seq, step, data, \"timestamp\", \"time\") "
                                  "FROM STDIN (FORMAT binary)",
                              6);
    for (const ScanPoint& p : t.points) {
      copy.int4(t.robot_id).int8(t.scan_seq).int4(p.step).int4(p.data_mm);
      copy.int4(p.timestamp_ms).text(p.time);
      copy.end_row();
    }
    copy.finish();
  }
};

// Binary COPY carries timestamptz as microseconds, so the transmission's text time (what the
// text methods send) is read back into a time point: "YYYY-MM-DD HH:MM:SS.ffffff+00".
TimePoint parse_utc_time(const std::string& text) {
  int year = 0, month = 0, day = 0, hour = 0, minute = 0, second = 0, fraction = 0;
  if (std::sscanf(text.c_str(), "%d-%d-%d %d:%d:%d.%6d+00", &year, &month, &day, &hour, &minute,
                  &second, &fraction) != 7) {
    throw std::runtime_error("host time \"" + text + "\" is not UTC timestamptz text");
  }
  using namespace std::chrono;
  const sys_days date =
      year_month_day{std::chrono::year(year), std::chrono::month(month), std::chrono::day(day)};
  return TimePoint(duration_cast<microseconds>(date.time_since_epoch()) + hours(hour) +
                   minutes(minute) + seconds(second) + microseconds(fraction));
}

// One laser_scans row per transmission, by binary COPY: the ranges travel as a binary int4[]
// the server takes without parsing an array literal.
class CopyBinaryArray final : public PersistentMethod {
 public:
  std::string name() const override { return "copy-binary-array"; }
  std::string description() const override {
    return "the whole scan as one laser_scans row, binary COPY of an int4[]";
  }
  bool stores_array_row() const override { return true; }
  void write(const Transmission& t) override {
    ranges_.clear();
    for (const ScanPoint& p : t.points) ranges_.push_back(p.data_mm);
    db::BinaryCopyWriter copy(conn(),
                              "COPY " + kScans +
                                  " (robot_id, scan_seq, sensor_time_ms, host_time, start_step, "
                                  "end_step, ranges_mm) FROM STDIN (FORMAT binary)",
                              7);
    copy.int4(t.robot_id).int8(t.scan_seq).int4(t.sensor_time_ms);
    copy.timestamptz(parse_utc_time(t.host_time));
    copy.int4(t.points.front().step).int4(t.points.back().step).int4_array(ranges_);
    copy.end_row();
    copy.finish();
  }

 private:
  std::vector<std::int32_t> ranges_;
};

class ArrayRow final : public PersistentMethod {
 public:
  std::string name() const override { return "array-row"; }
  std::string description() const override {
    return "the whole scan as one laser_scans row, ranges as integer[]";
  }
  bool stores_array_row() const override { return true; }
  void open(const std::string& dsn) override {
    PersistentMethod::open(dsn);
    conn().prepare("insert_scan", "INSERT INTO " + kScans +
                                      " (robot_id, scan_seq, sensor_time_ms, host_time, "
                                      "start_step, end_step, ranges_mm) "
                                      "VALUES ($1, $2, $3, $4, $5, $6, $7::integer[])");
  }
  void write(const Transmission& t) override {
    db::Params params;
    params.add(t.robot_id).add(t.scan_seq).add(t.sensor_time_ms).add(t.host_time);
    params.add(t.points.front().step).add(t.points.back().step);
    params.add(point_array(t.points, &ScanPoint::data_mm));
    conn().exec_prepared("insert_scan", params);
  }
};

}  // namespace

std::vector<std::string> write_method_names() {
  return {"paper1",        "paper2",   "row-autocommit", "row-transaction", "multi-row-insert",
          "unnest-insert", "pipeline", "copy",           "copy-binary",     "copy-binary-array",
          "array-row"};
}

std::unique_ptr<WriteMethod> make_write_method(const std::string& name) {
  if (name == "paper1") return std::make_unique<PaperMethod1>();
  if (name == "paper2") return std::make_unique<PaperMethod2>();
  if (name == "row-autocommit") return std::make_unique<PerRowAutocommit>();
  if (name == "row-transaction") return std::make_unique<PerRowTransaction>();
  if (name == "multi-row-insert") return std::make_unique<MultiRowInsert>();
  if (name == "unnest-insert") return std::make_unique<UnnestArrays>();
  if (name == "pipeline") return std::make_unique<PipelineInsert>();
  if (name == "copy") return std::make_unique<CopyText>();
  if (name == "copy-binary") return std::make_unique<CopyBinary>();
  if (name == "copy-binary-array") return std::make_unique<CopyBinaryArray>();
  if (name == "array-row") return std::make_unique<ArrayRow>();
  return nullptr;
}

}  // namespace relay::dbcli
