// relay-db bench history: loads N robots x H hours of synthetic sensor history into the history
// tables of migration 010 three ways (text COPY, binary COPY, psql's \copy), measures what it
// takes on disk, and times the named history queries over it.
#include <spdlog/spdlog.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

#include "history_figures.hpp"
#include "history_generator.hpp"
#include "history_loader.hpp"
#include "history_queries.hpp"
#include "relay/cli/cli.hpp"
#include "relay/db/connection.hpp"
#include "relay/db/dsn.hpp"
#include "relay/db/migrator.hpp"
#include "relay/dbcli/commands.hpp"
#include "relay/dbcli/named_queries.hpp"
#include "relay/time_text.hpp"

namespace relay::dbcli {

namespace {

using namespace history;
using Seconds = std::chrono::duration<double>;

// Before anything is loaded the size is not known yet: a conservative 2.5 KB per scan for the
// scan rows and 0.3 KB for everything recorded with it.
constexpr double kEstimatedBytesPerScan = 2500 + 300;
constexpr double kMaxShareOfFreeSpace = 0.8;
constexpr std::int64_t kAckHorizonUs = 29LL * 24 * 3600 * 1000000;
constexpr std::int32_t kQueryRobot = 1;

// `dsn` pointing at another database, for key=value and URI DSNs alike.
std::string with_dbname(const std::string& dsn, const std::string& dbname) {
  std::map<std::string, std::string> keywords = db::dsn_keywords(dsn);
  keywords["dbname"] = dbname;
  std::string out;
  for (const auto& [key, value] : keywords) {
    std::string quoted;
    for (char c : value) {
      if (c == '\'' || c == '\\') quoted += '\\';
      quoted += c;
    }
    out += (out.empty() ? "" : " ") + key + "='" + quoted + "'";
  }
  return out;
}

bool local_host(const std::string& host) {
  return host.empty() || host.starts_with("/") || host.starts_with("@") || host == "localhost" ||
         host == "127.0.0.1" || host == "::1";
}

// Refuses (throws, one line) when the load would not fit; returns what it found, for the report.
std::string check_free_space(db::Connection& conn, std::int64_t scans) {
  const double data_bytes = static_cast<double>(scans) * kEstimatedBytesPerScan;
  // WAL for the load, until checkpoints recycle it: up to max_wal_size on top.
  const double wal_bytes =
      std::min(data_bytes,
               static_cast<double>(
                   conn.exec("SELECT pg_size_bytes(current_setting('max_wal_size'))").int64(0, 0)));
  const double needed = data_bytes + wal_bytes;
  auto gb = [](double b) {
    std::ostringstream o;
    o.precision(3);
    o << b / 1e9 << " GB";
    return o.str();
  };
  if (local_host(conn.host())) {
    std::string data_dir;
    try {
      data_dir = std::string(conn.exec("SHOW data_directory").text(0, 0));
    } catch (const db::DbError&) {
      // Only superusers and pg_read_all_settings see it; fall through to the remote estimate.
    }
    struct statvfs fs {};
    if (!data_dir.empty() && ::statvfs(data_dir.c_str(), &fs) == 0) {
      const double free_bytes = static_cast<double>(fs.f_bavail) * fs.f_frsize;
      if (needed > kMaxShareOfFreeSpace * free_bytes) {
        throw std::runtime_error("refusing to load " + std::to_string(scans) + " scans: about " +
                                 gb(needed) + " (at " +
                                 std::to_string(static_cast<int>(kEstimatedBytesPerScan)) +
                                 " bytes per scan, with WAL) exceed 80% of the " + gb(free_bytes) +
                                 " free under " + data_dir);
      }
      return "free space: about " + gb(needed) + " needed, " + gb(free_bytes) + " free under " +
             data_dir;
    }
  }
  // A remote server's free space cannot be seen from here; what it holds already can.
  const double held = static_cast<double>(
      conn.exec("SELECT sum(pg_database_size(oid)) FROM pg_database").int64(0, 0));
  spdlog::warn(
      "cannot see the server's free space: the load needs about {} next to the {} its "
      "databases hold",
      gb(needed), gb(held));
  return "free space: unknown (remote server); about " + gb(needed) + " needed, " + gb(held) +
         " held already";
}

// A database of the benchmark's own, dropped however the benchmark ends.
class ScratchDatabase {
 public:
  ScratchDatabase(const std::string& admin_dsn, bool keep) : admin_dsn_(admin_dsn), keep_(keep) {
    name_ = "relay_bench_history_" + std::to_string(::getpid()) + "_" +
            std::to_string(std::chrono::system_clock::now().time_since_epoch().count() % 1000000);
    db::Connection admin(admin_dsn_);
    // CREATE DATABASE takes an identifier, not a parameter; the name is made here.
    admin.exec("CREATE DATABASE " + name_);
    dsn_ = with_dbname(admin_dsn_, name_);
  }
  ScratchDatabase(const ScratchDatabase&) = delete;
  ScratchDatabase& operator=(const ScratchDatabase&) = delete;
  ~ScratchDatabase() {
    if (keep_) {
      spdlog::info("kept database {}", name_);
      return;
    }
    try {
      db::Connection admin(admin_dsn_);
      admin.exec("DROP DATABASE IF EXISTS " + name_ + " WITH (FORCE)");
    } catch (const std::exception& e) {
      spdlog::warn("could not drop database {}: {}", name_, db::one_line(e.what()));
    }
  }
  const std::string& dsn() const { return dsn_; }
  const std::string& name() const { return name_; }

 private:
  std::string admin_dsn_;
  std::string name_;
  std::string dsn_;
  bool keep_;
};

// Sum over a table's partitions; pg_partition_tree lists no leaf for a plain table, which is
// counted itself (a partitioned parent has no storage of its own, so adding it changes nothing).
TableSize table_size(db::Connection& conn, const std::string& table) {
  db::Result r = conn.exec(
      "WITH leaves AS (SELECT relid FROM pg_partition_tree($1::regclass) WHERE isleaf "
      "UNION SELECT $1::regclass) "
      "SELECT coalesce(sum(pg_table_size(relid)), 0), coalesce(sum(pg_indexes_size(relid)), 0) "
      "FROM leaves",
      db::Params().add(table));
  TableSize s;
  s.table = table;
  s.table_bytes = r.int64(0, 0);
  s.index_bytes = r.int64(0, 1);
  return s;
}

std::int64_t count_rows(db::Connection& conn, const std::string& table) {
  // A table name cannot be a parameter; these are the benchmark's own constants.
  return conn.exec("SELECT count(*) FROM " + table).int64(0, 0);
}

// Stores `scans` alone in laser_scan_data and reports what they take beyond the empty table.
ScanSample measure_scan_sample(db::Connection& conn, const std::string& generator,
                               const std::vector<std::vector<std::int32_t>>& ranges,
                               TimePoint start) {
  truncate_loaded_tables(conn);
  const TableSize before = table_size(conn, "laser_scan_data");
  std::vector<ScanRow> rows;
  rows.reserve(ranges.size());
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    rows.push_back(make_scan_row(kQueryRobot, static_cast<std::int64_t>(i) + 1,
                                 start + std::chrono::microseconds(25000 * i), ranges[i]));
    rows.back().sensor_time_ms = static_cast<std::int32_t>(25 * i);
  }
  copy_scans_binary(conn, rows);
  conn.exec("VACUUM (ANALYZE) laser_scan_data");
  const TableSize after = table_size(conn, "laser_scan_data");
  const double ranges_bytes =
      conn.exec("SELECT avg(pg_column_size(ranges_packed))::float8 FROM laser_scan_data")
          .float64(0, 0);
  truncate_loaded_tables(conn);
  ScanSample s{generator, "laser_scan_data", static_cast<std::int64_t>(rows.size()), 0, 0};
  const double n = static_cast<double>(rows.size());
  s.table_bytes_per_scan = (after.table_bytes - before.table_bytes) / n;
  s.index_bytes_per_scan = (after.index_bytes - before.index_bytes) / n;
  s.ranges_bytes = ranges_bytes;
  spdlog::info("{}: {:.1f} bytes per scan, ranges {:.1f} ({} scans)", generator, s.bytes_per_scan(),
               ranges_bytes, rows.size());
  return s;
}

ScanSample measure_point_sample(db::Connection& conn,
                                const std::vector<std::vector<std::int32_t>>& ranges,
                                TimePoint start) {
  truncate_loaded_tables(conn);
  const TableSize before = table_size(conn, "laser_point_data");
  std::vector<ScanRow> rows;
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    rows.push_back(make_scan_row(kQueryRobot, static_cast<std::int64_t>(i) + 1,
                                 start + std::chrono::microseconds(25000 * i), ranges[i]));
    rows.back().sensor_time_ms = static_cast<std::int32_t>(25 * i);
  }
  copy_points_binary(conn, rows, ranges);
  conn.exec("VACUUM (ANALYZE) laser_point_data");
  const TableSize after = table_size(conn, "laser_point_data");
  truncate_loaded_tables(conn);
  ScanSample s{"rooms", "laser_point_data (paper rows)", static_cast<std::int64_t>(rows.size()), 0,
               0};
  const double n = static_cast<double>(rows.size());
  s.table_bytes_per_scan = (after.table_bytes - before.table_bytes) / n;
  s.index_bytes_per_scan = (after.index_bytes - before.index_bytes) / n;
  spdlog::info("paper per-point rows: {:.1f} bytes per scan ({} scans)", s.bytes_per_scan(),
               rows.size());
  return s;
}

void verify_load(db::Connection& conn, const LoadResult& load) {
  for (std::size_t t = 0; t < kLoadedTables.size(); ++t) {
    const std::int64_t stored = count_rows(conn, kLoadedTables[t]);
    if (stored != load.rows[t]) {
      throw std::runtime_error(load.method + ": " + kLoadedTables[t] + " holds " +
                               std::to_string(stored) + " rows but " +
                               std::to_string(load.rows[t]) + " were generated");
    }
  }
}

// What was stored, down to every scan's bytes, so that the three methods can be seen to have
// stored the same history. Sums of floats go through numeric, which adds exactly in any order.
std::string stored_fingerprint(db::Connection& conn, const std::vector<std::string>& others) {
  std::string derived;
  for (const std::string& table : others) {
    derived += " " + table + ":" + std::to_string(count_rows(conn, table));
  }
  return derived +
         std::string(
             conn.exec(
                     "SELECT concat_ws(' ', "
                     "(SELECT concat_ws('/', count(*), sum(nearest_mm), sum(nearest_step), "
                     "sum(valid_points), sum(sensor_time_ms), "
                     "sum(('x' || substr(md5(ranges_packed), 1, 8))::bit(32)::integer::bigint), "
                     "sum(extract(epoch FROM host_time)), sum(nearest_angle_rad::numeric)) "
                     "FROM laser_scan_data), "
                     "(SELECT concat_ws('/', count(*), sum(x_m::numeric), sum(theta_rad::numeric), "
                     "sum(wz_radps::numeric), sum(extract(epoch FROM \"time\"))) FROM odometry), "
                     "(SELECT concat_ws('/', count(*), sum(velocity_rpm::numeric), "
                     "sum(statusword), "
                     "count(fault_code), sum(wheel)) FROM motor_feedback), "
                     "(SELECT concat_ws('/', count(*), sum(box_x + box_y + box_w + box_h), "
                     "sum(score::numeric), count(corners), sum(inliers), sum(frame_seq)) FROM "
                     "detections), "
                     "(SELECT concat_ws('/', count(*), string_agg(event || detail, ',' ORDER BY "
                     "\"time\")) "
                     "FROM robot_events), "
                     "(SELECT concat_ws('/', count(*), sum(seq), sum(vx_mps::numeric), "
                     "sum(extract(epoch FROM expires_at))) FROM commands), "
                     "(SELECT concat_ws('/', count(*), count(executed_at), "
                     "sum(extract(epoch FROM received_at)), string_agg(DISTINCT status, ',')) "
                     "FROM command_acks))")
                 .text(0, 0));
}

}  // namespace

int bench_history_command(const std::vector<std::string>& args) {
  namespace po = cli::po;
  po::options_description options("relay-db bench history [options]");
  options.add_options()(
      "db", po::value<std::string>(),
      "libpq DSN of a database owner to load into; its history tables must be empty and keep "
      "the loaded rows (default: a database of its own on the embedded cluster, dropped at the "
      "end)")("robots", po::value<int>()->default_value(1), "robots recorded at once")(
      "hours", po::value<double>()->default_value(1.0), "hours of history per robot")(
      "connections", po::value<int>()->default_value(2),
      "COPY connections, robots split across them")("runs", po::value<int>()->default_value(5),
                                                    "timed runs per query (after one warm-up)")(
      "methods", po::value<std::string>()->default_value("all"),
      "load methods, comma-separated or all: psql, text, binary (binary last keeps its rows)")(
      "sample-scans", po::value<int>()->default_value(2400),
      "scans per generator for the bytes-per-scan comparison")(
      "seed", po::value<int>()->default_value(1), "seed of the synthetic rooms")(
      "out", po::value<std::string>()->default_value("out/history-bench"),
      "directory for history_bench.csv, summary.json, the PNGs and explain/")(
      "schema-dir", po::value<std::string>(), "directory of NNN_name.sql migrations")(
      "keep-db", "keep the benchmark's own database afterwards (its name is logged)");
  const std::optional<po::variables_map> parsed = cli::parse_command(options, args);
  if (!parsed) return cli::kExitOk;
  const po::variables_map& vm = *parsed;
  const int robots = vm["robots"].as<int>();
  const double hours = vm["hours"].as<double>();
  const int connections = vm["connections"].as<int>();
  const int runs = vm["runs"].as<int>();
  const int sample_scans = vm["sample-scans"].as<int>();
  if (robots < 1 || robots > 100000) throw cli::UsageError("--robots must be between 1 and 100000");
  if (!std::isfinite(hours) || hours <= 0) throw cli::UsageError("--hours must be positive");
  // The chunking counts in microseconds; beyond this the count itself overflows.
  if (hours > 1e9) throw cli::UsageError("--hours must be at most 1e9");
  if (connections < 1 || connections > 64) {
    throw cli::UsageError("--connections must be between 1 and 64");
  }
  if (runs < 1 || runs > 1000) throw cli::UsageError("--runs must be between 1 and 1000");
  if (sample_scans < 1 || sample_scans > 100000) {
    throw cli::UsageError("--sample-scans must be between 1 and 100000");
  }
  bool use_psql = false, use_text = false, use_binary = false;
  for (const std::string& m : cli::split_list(vm["methods"].as<std::string>())) {
    if (m == "all") {
      use_psql = use_text = use_binary = true;
    } else if (m == "psql") {
      use_psql = true;
    } else if (m == "text") {
      use_text = true;
    } else if (m == "binary") {
      use_binary = true;
    } else {
      throw cli::UsageError("--methods: unknown method \"" + m + "\" (psql, text, binary, all)");
    }
  }
  if (!use_psql && !use_text && !use_binary) throw cli::UsageError("--methods: no method named");
  const std::filesystem::path out_dir = vm["out"].as<std::string>();

  const std::int64_t duration_us = std::llround(hours * 3600e6);
  const std::int64_t scans_per_robot = rows_in(duration_us, 25000);
  const std::int64_t scans = scans_per_robot * robots;
  if (scans_per_robot < 1) throw cli::UsageError("--hours is shorter than one scan");

  const bool own_database = vm.count("db") == 0;
  const std::string given_dsn =
      db::resolve_dsn(own_database ? std::nullopt : std::optional(vm["db"].as<std::string>()),
                      db::LoginKind::kOwner);
  std::string free_space_note;
  {
    db::Connection conn(given_dsn);
    free_space_note = check_free_space(conn, scans);
  }
  std::optional<ScratchDatabase> scratch;
  if (own_database) scratch.emplace(given_dsn, vm.count("keep-db") > 0);
  const std::string dsn = own_database ? scratch->dsn() : given_dsn;
  if (own_database) spdlog::info("working in database {} of its own", scratch->name());

  db::Connection conn(dsn);
  db::Migrator migrator(vm.count("schema-dir")
                            ? std::filesystem::path(vm["schema-dir"].as<std::string>())
                            : db::Migrator::default_directory());
  migrator.migrate(conn, [](const db::Migration& m) { spdlog::debug("applying {}", m.name); });
  if (conn.exec("SELECT to_regclass('laser_scan_data') IS NOT NULL AND "
                "to_regclass('history_tables') IS NOT NULL")
          .text(0, 0) != "t") {
    throw std::runtime_error("the schema has no laser_scan_data: migration 010 is missing");
  }
  std::vector<std::string> every_table(kLoadedTables.begin(), kLoadedTables.end());
  const std::vector<std::string> other_tables = other_history_tables(conn);
  every_table.insert(every_table.end(), other_tables.begin(), other_tables.end());
  if (!own_database) {
    for (const std::string& table : every_table) {
      if (conn.exec("SELECT EXISTS (SELECT FROM " + table + ")").text(0, 0) == "t") {
        std::cerr << "relay-db: refused: " << table
                  << " already holds rows; bench history loads only into empty history tables "
                     "(or omit --db for a database of its own)\n";
        return cli::kExitRefused;
      }
    }
  }

  HistoryReport report;
  report.robots = robots;
  report.hours = hours;
  report.connections = connections;
  report.runs = runs;
  report.free_space_note = free_space_note;
  report.server =
      "server " + std::to_string(conn.server_version() / 10000) + "." +
      std::to_string(conn.server_version() % 10000) + " via " +
      (conn.host().starts_with("/") ? "Unix socket " : "TCP ") + conn.host() +
      ", synchronous_commit=" + std::string(conn.exec("SHOW synchronous_commit").text(0, 0));

  // The history ends now, so acks stay inside the window their trigger accepts.
  const TimePoint end = std::chrono::time_point_cast<std::chrono::seconds>(now_us());
  const TimePoint start = end - std::chrono::microseconds(duration_us);
  {
    // Partitions for every period of the loaded range, as relay-db retention makes them ahead.
    db::Result made = conn.exec(
        "SELECT count(*) FILTER (WHERE (p).created) FROM history_tables t, "
        "generate_series($1::timestamptz, $2::timestamptz + (SELECT partition_period FROM "
        "history_settings), (SELECT partition_period FROM history_settings)) g(at), "
        "LATERAL relay_history_create_partition(t.table_name, g.at) p",
        db::Params().add(to_timestamptz(start)).add(to_timestamptz(end)));
    spdlog::info("{} partitions created for [{}, {})", made.text(0, 0), to_timestamptz(start),
                 to_timestamptz(end));
  }

  LoadPlan plan;
  for (int r = 1; r <= robots; ++r) {
    plan.robots.emplace_back(r, start, static_cast<std::uint64_t>(vm["seed"].as<int>()));
  }
  plan.duration_us = duration_us;
  plan.connections = std::min(connections, robots);
  plan.commands_from_us = std::max<std::int64_t>(0, duration_us - kAckHorizonUs);
  plan.dsn = dsn;
  plan.work_dir = out_dir / "psql-work";
  report.commands_loaded = true;
  report.commands_note =
      "commands (10 Hz) and acks loaded by COPY into commands/command_acks (their row triggers "
      "run)";
  if (plan.commands_from_us > 0) {
    report.commands_note +=
        "; only for the last 29 days: the ack trigger refuses acks received over 30 days before "
        "they are stored";
  }
  if (plan.connections < connections) {
    spdlog::info("{} robot(s): {} connection(s) used", robots, plan.connections);
  }
  report.connections = plan.connections;

  // Bytes per scan from three sources, each stored alone while the tables are still empty.
  {
    const RobotHistory& robot = plan.robots.front();
    std::vector<std::vector<std::int32_t>> ranges(sample_scans);
    for (int i = 0; i < sample_scans; ++i) robot.scan_ranges(i, ranges[i]);
    report.samples.push_back(measure_scan_sample(conn, "rooms", ranges, start));
    ranges.resize(std::min(sample_scans, 400));
    report.samples.push_back(measure_point_sample(conn, ranges, start));
    ranges.assign(sample_scans, {});
    for (int i = 0; i < sample_scans; ++i) smooth_noise_ranges(i, 7, ranges[i]);
    report.samples.push_back(measure_scan_sample(conn, "smooth-plus-noise", ranges, start));
    ranges = simulator_scans(sample_scans);
    if (ranges.empty()) {
      spdlog::warn("the laser simulator's scenario files are not here: no simulator sample");
    } else {
      report.samples.push_back(measure_scan_sample(conn, "sim-world corridor", ranges, start));
    }
  }

  const bool psql_available = std::system("command -v psql >/dev/null 2>&1") == 0;
  if (use_psql && !psql_available) {
    spdlog::warn("psql not found: no psql \\copy comparison");
    use_psql = false;
  }
  std::vector<LoadMethod> methods;
  if (use_psql) methods.push_back(LoadMethod::kPsqlCopy);
  if (use_text) methods.push_back(LoadMethod::kTextCopy);
  if (use_binary) methods.push_back(LoadMethod::kBinaryCopy);  // last: its rows stay
  std::string fingerprint;
  for (LoadMethod method : methods) {
    truncate_loaded_tables(conn);
    spdlog::info("{}: loading {} scans of {} robot(s) over {} connection(s)", method_name(method),
                 scans, robots, plan.connections);
    if (method == LoadMethod::kPsqlCopy) ::setenv("RELAY_BENCH_DSN", dsn.c_str(), 1);
    LoadResult result;
    try {
      result = load_history(method, plan);
    } catch (...) {
      ::unsetenv("RELAY_BENCH_DSN");
      throw;
    }
    ::unsetenv("RELAY_BENCH_DSN");
    verify_load(conn, result);
    const std::string stored = stored_fingerprint(conn, other_tables);
    if (fingerprint.empty()) {
      fingerprint = stored;
    } else if (stored != fingerprint) {
      throw std::runtime_error(result.method + " stored other values than " +
                               report.loads.front().method + " did");
    }
    spdlog::info("{}: {} scans ({} rows) in {:.3f} s: {:.0f} scans/s", result.method, result.scans,
                 result.total_rows(), result.copy_seconds, scans_per_s(result));
    report.loads.push_back(result);
  }
  report.scans_generated = report.loads.back().scans;
  report.scans_in_database = count_rows(conn, "laser_scan_data");
  report.ranges_bytes_per_scan =
      conn.exec(
              "SELECT coalesce(avg(pg_column_size(ranges_packed)), 0)::float8 FROM "
              "laser_scan_data")
          .float64(0, 0);

  {
    spdlog::info("VACUUM (ANALYZE) of the loaded tables");
    const auto t0 = std::chrono::steady_clock::now();
    std::string sql = "VACUUM (ANALYZE) ";
    for (std::size_t t = 0; t < every_table.size(); ++t) sql += (t ? ", " : "") + every_table[t];
    conn.exec(sql);
    report.vacuum_seconds = Seconds(std::chrono::steady_clock::now() - t0).count();
  }
  for (const std::string& table : every_table) {
    TableSize s = table_size(conn, table);
    s.rows = count_rows(conn, table);
    // What the database derives from the loaded rows costs space too; an empty table (the
    // paper's per-point rows, measured on a sample above) says nothing.
    if (s.rows > 0 ||
        std::find(kLoadedTables.begin(), kLoadedTables.end(), table) != kLoadedTables.end()) {
      report.sizes.push_back(s);
    }
  }

  // The analyst's spans: a minute in the middle, the first hour, everything.
  const auto minute = std::chrono::microseconds(60LL * 1000000);
  const auto hour = std::chrono::microseconds(3600LL * 1000000);
  const TimePoint middle = start + (end - start) / 2;
  if (end - start >= minute) {
    report.spans.push_back({"1min", middle - minute / 2, middle + minute / 2, ""});
  } else {
    report.spans.push_back({"1min", start, end, "less than 1 min loaded: the whole range"});
  }
  if (end - start >= hour) {
    report.spans.push_back({"1h", start, start + hour, ""});
  } else {
    report.spans.push_back({"1h", start, end, "less than 1 h loaded: the whole range"});
  }
  report.spans.push_back({"all", start, end, ""});
  {
    db::Connection analyst(dsn);
    try {
      analyst.exec("SET ROLE relay_analyst");
    } catch (const db::DbError& e) {
      spdlog::warn("queries run as {}, not relay_analyst: {}", analyst.user(),
                   db::one_line(e.what()));
    }
    spdlog::info("timing {} named queries over {} spans", named_queries().size(),
                 report.spans.size());
    report.queries =
        time_named_queries(analyst, kQueryRobot, report.spans, runs, out_dir / "explain");
  }

  write_report(report, out_dir, std::cout);
  return cli::kExitOk;
}

}  // namespace relay::dbcli
