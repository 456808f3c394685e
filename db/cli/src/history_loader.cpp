#include "history_loader.hpp"

#include <spdlog/spdlog.h>

#include <barrier>
#include <charconv>
#include <chrono>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "relay/db/array_text.hpp"
#include "relay/db/binary_copy_writer.hpp"
#include "relay/db/copy_writer.hpp"
#include "relay/db/transaction.hpp"
#include "relay/time_text.hpp"

namespace relay::dbcli::history {

namespace {

using Seconds = std::chrono::duration<double>;

struct Columns {
  const char* table;
  const char* list;
  int count;
};

// Per kLoadedTables entry. intensities_packed stays NULL: the relay records ranges only.
constexpr std::array<Columns, kLoadedTables.size()> kColumns = {{
    {"laser_scan_data",
     "robot_id, scan_seq, host_time, sensor_time_ms, start_step, end_step, angle_min_rad, "
     "angle_step_rad, points, valid_points, nearest_mm, nearest_step, nearest_angle_rad, "
     "ranges_packed",
     14},
    {"odometry", "robot_id, \"time\", x_m, y_m, theta_rad, vx_mps, vy_mps, wz_radps", 8},
    {"motor_feedback",
     "robot_id, \"time\", wheel, velocity_rpm, target_rpm, statusword, fault_code, fault_text", 8},
    {"detections",
     "robot_id, frame_seq, kind, idx, \"time\", box_x, box_y, box_w, box_h, corners, score, "
     "inliers",
     12},
    {"robot_events", "robot_id, \"time\", event, detail", 4},
    {"commands",
     "robot_id, seq, issued_at, expires_at, kind, mode, speed_mps, vx_mps, vy_mps, wz_radps, rule",
     11},
    {"command_acks", "robot_id, seq, status, reason, received_at, executed_at", 6},
}};

std::string copy_sql(const Columns& c, bool binary) {
  return std::string("COPY ") + c.table + " (" + c.list + ") FROM STDIN" +
         (binary ? " (FORMAT binary)" : "");
}

std::string hex_bytea(const std::vector<std::uint8_t>& bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  out.resize(2 + 2 * bytes.size());
  out[0] = '\\';
  out[1] = 'x';
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    out[2 + 2 * i] = kDigits[bytes[i] >> 4];
    out[3 + 2 * i] = kDigits[bytes[i] & 15];
  }
  return out;
}

// f(value), or nothing when there is no value: for the optional columns of COPY text.
template <typename T, typename F>
auto map_optional(const std::optional<T>& value, F f) -> std::optional<decltype(f(*value))> {
  if (!value) return std::nullopt;
  return f(*value);
}

std::optional<std::string> corners_text(const std::optional<std::vector<double>>& corners) {
  return map_optional(corners, [](const std::vector<double>& c) { return db::format_array(c); });
}

// COPY text rows into a file, escaped by db::CopyWriter's own escaping, so that psql reads
// the same values the product's text COPY sends.
class TextFileSink {
 public:
  explicit TextFileSink(const std::filesystem::path& file) : out_(file, std::ios::binary) {
    if (!out_) throw std::runtime_error("cannot write " + file.string());
  }
  TextFileSink& field(std::string_view text) {
    separator();
    db::append_copy_text(buffer_, text);
    return *this;
  }
  TextFileSink& field(std::int64_t value) {
    separator();
    std::array<char, 24> buf{};
    const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), value);
    buffer_.append(buf.data(), end);
    return *this;
  }
  TextFileSink& field(std::int32_t value) { return field(static_cast<std::int64_t>(value)); }
  TextFileSink& field(double value) {
    separator();
    std::array<char, 32> buf{};
    const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), value);
    buffer_.append(buf.data(), end);
    return *this;
  }
  TextFileSink& null() {
    separator();
    buffer_ += "\\N";
    return *this;
  }
  template <typename T>
  TextFileSink& field(const std::optional<T>& value) {
    return value ? field(*value) : null();
  }
  void end_row() {
    buffer_.push_back('\n');
    fields_ = 0;
    if (buffer_.size() > (1 << 20)) flush();
  }
  void finish() {
    flush();
    out_.close();
    if (!out_) throw std::runtime_error("writing a psql COPY file failed");
  }

 private:
  void separator() {
    if (fields_++ > 0) buffer_.push_back('\t');
  }
  void flush() {
    out_.write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
    buffer_.clear();
  }
  std::ofstream out_;
  std::string buffer_;
  int fields_ = 0;
};

// One table of a chunk in COPY text format, into a CopyWriter or a file.
template <typename Sink>
void encode_text(std::size_t table, const HistoryChunk& chunk, Sink& sink) {
  switch (table) {
    case 0:
      for (const ScanRow& s : chunk.scans) {
        sink.field(s.robot_id).field(s.scan_seq).field(to_timestamptz(s.host_time));
        sink.field(s.sensor_time_ms).field(kStartStep).field(kEndStep);
        sink.field(kAngleMinRad).field(kAngleStepRad);
        sink.field(s.summary.points).field(s.summary.valid_points);
        if (s.summary.has_nearest) {
          sink.field(s.summary.nearest_mm).field(s.summary.nearest_step);
          sink.field(s.summary.nearest_angle_rad);
        } else {
          sink.null().null().null();
        }
        sink.field(hex_bytea(s.ranges_packed));
        sink.end_row();
      }
      break;
    case 1:
      for (const OdometryRow& o : chunk.odometry) {
        sink.field(o.robot_id).field(to_timestamptz(o.time)).field(o.x_m).field(o.y_m);
        sink.field(o.theta_rad).field(o.vx_mps).field(o.vy_mps).field(o.wz_radps);
        sink.end_row();
      }
      break;
    case 2:
      for (const MotorRow& m : chunk.motor) {
        sink.field(m.robot_id).field(to_timestamptz(m.time)).field(std::int32_t{m.wheel});
        sink.field(m.velocity_rpm).field(m.target_rpm).field(m.statusword);
        if (m.has_fault) {
          sink.field(m.fault_code).field(m.fault_text);
        } else {
          sink.null().null();
        }
        sink.end_row();
      }
      break;
    case 3:
      for (const DetectionRow& d : chunk.detections) {
        sink.field(d.robot_id).field(d.frame_seq).field(d.kind).field(d.idx);
        sink.field(to_timestamptz(d.time)).field(d.box_x).field(d.box_y).field(d.box_w);
        sink.field(d.box_h).field(corners_text(d.corners)).field(d.score).field(d.inliers);
        sink.end_row();
      }
      break;
    case 4:
      for (const EventRow& e : chunk.events) {
        sink.field(e.robot_id).field(to_timestamptz(e.time)).field(e.event).field(e.detail);
        sink.end_row();
      }
      break;
    case 5:
      for (const CommandRow& c : chunk.commands) {
        sink.field(c.robot_id).field(c.seq).field(to_timestamptz(c.issued_at));
        sink.field(to_timestamptz(c.expires_at)).field("twist").null().null();
        sink.field(c.vx_mps).field(c.vy_mps).field(c.wz_radps).field(c.rule);
        sink.end_row();
      }
      break;
    case 6:
      for (const AckRow& a : chunk.acks) {
        sink.field(a.robot_id).field(a.seq).field(a.status).field(a.reason);
        sink.field(to_timestamptz(a.received_at));
        sink.field(map_optional(a.executed_at, [](TimePoint t) { return to_timestamptz(t); }));
        sink.end_row();
      }
      break;
    default:
      break;
  }
}

std::size_t table_rows(std::size_t table, const HistoryChunk& chunk) {
  switch (table) {
    case 0:
      return chunk.scans.size();
    case 1:
      return chunk.odometry.size();
    case 2:
      return chunk.motor.size();
    case 3:
      return chunk.detections.size();
    case 4:
      return chunk.events.size();
    case 5:
      return chunk.commands.size();
    case 6:
      return chunk.acks.size();
    default:
      return 0;
  }
}

void write_scan_binary(db::BinaryCopyWriter& copy, const ScanRow& s) {
  copy.int4(s.robot_id).int8(s.scan_seq).timestamptz(s.host_time).int4(s.sensor_time_ms);
  copy.int4(kStartStep).int4(kEndStep).float8(kAngleMinRad).float8(kAngleStepRad);
  copy.int4(s.summary.points).int4(s.summary.valid_points);
  if (s.summary.has_nearest) {
    copy.int4(s.summary.nearest_mm).int4(s.summary.nearest_step);
    copy.float8(s.summary.nearest_angle_rad);
  } else {
    copy.null().null().null();
  }
  copy.bytea(s.ranges_packed);
  copy.end_row();
}

void encode_binary(std::size_t table, const HistoryChunk& chunk, db::BinaryCopyWriter& copy) {
  switch (table) {
    case 0:
      for (const ScanRow& s : chunk.scans) write_scan_binary(copy, s);
      break;
    case 1:
      for (const OdometryRow& o : chunk.odometry) {
        copy.int4(o.robot_id).timestamptz(o.time).float8(o.x_m).float8(o.y_m);
        copy.float8(o.theta_rad).float8(o.vx_mps).float8(o.vy_mps).float8(o.wz_radps);
        copy.end_row();
      }
      break;
    case 2:
      for (const MotorRow& m : chunk.motor) {
        copy.int4(m.robot_id).timestamptz(m.time).int2(m.wheel).float8(m.velocity_rpm);
        copy.float8(m.target_rpm).int4(m.statusword);
        if (m.has_fault) {
          copy.int4(m.fault_code).text(m.fault_text);
        } else {
          copy.null().null();
        }
        copy.end_row();
      }
      break;
    case 3:
      for (const DetectionRow& d : chunk.detections) {
        copy.int4(d.robot_id).int8(d.frame_seq).text(d.kind).int4(d.idx).timestamptz(d.time);
        copy.int4(d.box_x).int4(d.box_y).int4(d.box_w).int4(d.box_h);
        copy.value_or_null(d.corners, &db::BinaryCopyWriter::float8_array).float8(d.score);
        copy.value_or_null(d.inliers, &db::BinaryCopyWriter::int4);
        copy.end_row();
      }
      break;
    case 4:
      for (const EventRow& e : chunk.events) {
        copy.int4(e.robot_id).timestamptz(e.time).text(e.event).text(e.detail);
        copy.end_row();
      }
      break;
    case 5:
      for (const CommandRow& c : chunk.commands) {
        copy.int4(c.robot_id).int8(c.seq).timestamptz(c.issued_at).timestamptz(c.expires_at);
        copy.text("twist").null().null().float8(c.vx_mps).float8(c.vy_mps).float8(c.wz_radps);
        copy.text(c.rule);
        copy.end_row();
      }
      break;
    case 6:
      for (const AckRow& a : chunk.acks) {
        copy.int4(a.robot_id).int8(a.seq).text(a.status).text(a.reason);
        copy.timestamptz(a.received_at);
        copy.value_or_null(a.executed_at, &db::BinaryCopyWriter::timestamptz);
        copy.end_row();
      }
      break;
    default:
      break;
  }
}

void check_stored(const char* table, std::int64_t stored, std::size_t sent) {
  if (stored != static_cast<std::int64_t>(sent)) {
    throw std::runtime_error(std::string("COPY into ") + table + " stored " +
                             std::to_string(stored) + " of " + std::to_string(sent) + " rows");
  }
}

}  // namespace

std::string method_name(LoadMethod method) {
  switch (method) {
    case LoadMethod::kTextCopy:
      return "copy-text";
    case LoadMethod::kBinaryCopy:
      return "copy-binary";
    case LoadMethod::kPsqlCopy:
      return "psql-copy";
  }
  return "?";
}

std::int64_t LoadResult::total_rows() const {
  std::int64_t n = 0;
  for (std::int64_t r : rows) n += r;
  return n;
}

void copy_text(db::Connection& conn, const HistoryChunk& chunk) {
  db::Transaction tx(conn);
  for (std::size_t t = 0; t < kColumns.size(); ++t) {
    if (table_rows(t, chunk) == 0) continue;
    db::CopyWriter copy(conn, copy_sql(kColumns[t], false), kColumns[t].count);
    encode_text(t, chunk, copy);
    check_stored(kColumns[t].table, copy.finish(), table_rows(t, chunk));
  }
  tx.commit();
}

void copy_binary(db::Connection& conn, const HistoryChunk& chunk) {
  db::Transaction tx(conn);
  for (std::size_t t = 0; t < kColumns.size(); ++t) {
    if (table_rows(t, chunk) == 0) continue;
    db::BinaryCopyWriter copy(conn, copy_sql(kColumns[t], true), kColumns[t].count);
    encode_binary(t, chunk, copy);
    check_stored(kColumns[t].table, copy.finish(), table_rows(t, chunk));
  }
  tx.commit();
}

void copy_scans_binary(db::Connection& conn, const std::vector<ScanRow>& scans) {
  db::BinaryCopyWriter copy(conn, copy_sql(kColumns[0], true), kColumns[0].count);
  for (const ScanRow& s : scans) write_scan_binary(copy, s);
  check_stored(kColumns[0].table, copy.finish(), scans.size());
}

void copy_points_binary(db::Connection& conn, const std::vector<ScanRow>& scans,
                        const std::vector<std::vector<std::int32_t>>& ranges) {
  db::BinaryCopyWriter copy(conn,
                            "COPY laser_point_data (robot_id, scan_seq, step, data, "
                            "\"timestamp\", \"time\", host_time) FROM STDIN (FORMAT binary)",
                            7);
  std::size_t rows = 0;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    const ScanRow& s = scans[i];
    const std::string time = to_timestamptz(s.host_time);
    for (std::size_t k = 0; k < ranges[i].size(); ++k) {
      copy.int4(s.robot_id).int8(s.scan_seq).int4(kStartStep + static_cast<std::int32_t>(k));
      copy.int4(ranges[i][k]).int4(s.sensor_time_ms).text(time).timestamptz(s.host_time);
      copy.end_row();
      ++rows;
    }
  }
  check_stored("laser_point_data", copy.finish(), rows);
}

std::filesystem::path write_psql_job(const HistoryChunk& chunk, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  std::ostringstream script;
  script << "\\set ON_ERROR_STOP 1\nBEGIN;\n";
  for (std::size_t t = 0; t < kColumns.size(); ++t) {
    if (table_rows(t, chunk) == 0) continue;
    const std::filesystem::path file = dir / (std::string(kColumns[t].table) + ".tsv");
    if (file.string().find('\'') != std::string::npos) {
      throw std::runtime_error("psql's \\copy cannot name " + file.string() + " (a quote in it)");
    }
    TextFileSink sink(file);
    encode_text(t, chunk, sink);
    sink.finish();
    script << "\\copy " << kColumns[t].table << " (" << kColumns[t].list << ") FROM '"
           << file.string() << "'\n";
  }
  script << "COMMIT;\n";
  const std::filesystem::path file = dir / "load.sql";
  std::ofstream(file) << script.str();
  return file;
}

void run_psql_job(const std::filesystem::path& script) {
  const std::filesystem::path out = script.parent_path() / "psql.out";
  const std::string cmd = "psql -X -q -d \"$RELAY_BENCH_DSN\" -f '" + script.string() + "' > '" +
                          out.string() + "' 2>&1";
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    std::ifstream in(out);
    std::stringstream text;
    text << in.rdbuf();
    throw std::runtime_error("psql \\copy failed: " + db::one_line(text.str()));
  }
}

std::vector<std::string> other_history_tables(db::Connection& conn) {
  const std::vector<std::string> loaded(kLoadedTables.begin(), kLoadedTables.end());
  db::Result r = conn.exec(
      "SELECT table_name::text FROM history_tables WHERE NOT table_name::text = ANY ($1::text[]) "
      "ORDER BY 1",
      db::Params().add(db::format_array(loaded)));
  std::vector<std::string> out;
  for (int i = 0; i < r.rows(); ++i) out.emplace_back(r.text(i, 0));
  return out;
}

void truncate_loaded_tables(db::Connection& conn) {
  std::string sql = "TRUNCATE ";
  for (std::size_t t = 0; t < kLoadedTables.size(); ++t) {
    sql += (t ? ", " : "") + std::string(kLoadedTables[t]);
  }
  // Names as the catalog prints regclass, quoted where they need it.
  for (const std::string& table : other_history_tables(conn)) sql += ", " + table;
  conn.exec(sql);
}

LoadResult load_history(LoadMethod method, const LoadPlan& plan) {
  struct Job {
    std::size_t robot;
    std::int64_t from_us, to_us;
  };
  const int connections = plan.connections;
  std::vector<std::vector<Job>> jobs(connections);
  for (std::size_t r = 0; r < plan.robots.size(); ++r) {
    for (std::int64_t from = 0; from < plan.duration_us; from += plan.chunk_us) {
      jobs[r % connections].push_back({r, from, std::min(plan.duration_us, from + plan.chunk_us)});
    }
  }
  std::size_t rounds = 0;
  for (const auto& j : jobs) rounds = std::max(rounds, j.size());

  LoadResult result;
  result.method = method_name(method);
  std::mutex mutex;
  std::exception_ptr failure;
  std::barrier sync(connections + 1);
  std::vector<std::thread> workers;
  for (int c = 0; c < connections; ++c) {
    workers.emplace_back([&, c] {
      std::optional<db::Connection> conn;
      HistoryChunk chunk;
      bool failed = false;
      auto fail = [&] {
        std::lock_guard lock(mutex);
        if (!failure) failure = std::current_exception();
        failed = true;
      };
      try {
        if (method != LoadMethod::kPsqlCopy) conn.emplace(plan.dsn);
      } catch (...) {
        fail();
      }
      const std::filesystem::path dir = plan.work_dir / ("connection-" + std::to_string(c));
      for (std::size_t round = 0; round < rounds; ++round) {
        const bool has_job = !failed && round < jobs[c].size();
        std::filesystem::path script;
        if (has_job) {
          try {
            const Job& job = jobs[c][round];
            chunk.clear();
            plan.robots[job.robot].generate(job.from_us, job.to_us,
                                            job.from_us >= plan.commands_from_us, chunk);
            if (method == LoadMethod::kPsqlCopy) script = write_psql_job(chunk, dir);
            std::lock_guard lock(mutex);
            result.scans += static_cast<std::int64_t>(chunk.scans.size());
            for (std::size_t t = 0; t < kLoadedTables.size(); ++t) {
              result.rows[t] += static_cast<std::int64_t>(table_rows(t, chunk));
            }
          } catch (...) {
            fail();
          }
        }
        sync.arrive_and_wait();  // every chunk made: the timed phase starts
        if (has_job && !failed) {
          try {
            switch (method) {
              case LoadMethod::kTextCopy:
                copy_text(*conn, chunk);
                break;
              case LoadMethod::kBinaryCopy:
                copy_binary(*conn, chunk);
                break;
              case LoadMethod::kPsqlCopy:
                run_psql_job(script);
                break;
            }
          } catch (...) {
            fail();
          }
        }
        sync.arrive_and_wait();  // every chunk stored
      }
      if (method == LoadMethod::kPsqlCopy) {
        std::error_code ignored;
        std::filesystem::remove_all(dir, ignored);
      }
    });
  }
  const auto progress_every = std::max<std::size_t>(1, rounds / 10);
  for (std::size_t round = 0; round < rounds; ++round) {
    const auto start = std::chrono::steady_clock::now();
    sync.arrive_and_wait();
    const auto made = std::chrono::steady_clock::now();
    sync.arrive_and_wait();
    const auto stored = std::chrono::steady_clock::now();
    result.generate_seconds += Seconds(made - start).count();
    result.copy_seconds += Seconds(stored - made).count();
    if ((round + 1) % progress_every == 0 || round + 1 == rounds) {
      spdlog::info("{}: round {}/{}, {} scans stored, {:.1f} s copying", result.method, round + 1,
                   rounds, result.scans, result.copy_seconds);
    }
  }
  for (std::thread& w : workers) w.join();
  if (method == LoadMethod::kPsqlCopy) {
    std::error_code ignored;
    std::filesystem::remove_all(plan.work_dir, ignored);
  }
  if (failure) std::rethrow_exception(failure);
  return result;
}

}  // namespace relay::dbcli::history
