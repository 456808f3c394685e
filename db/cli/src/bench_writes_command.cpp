// relay-db bench writes: the mobile-robot paper's transfer experiment (section 6, Tables 5-7)
// against every faster way libpq offers, measured in one run.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <regex>
#include <sstream>

#include "fixed_text.hpp"
#include "relay/cli/cli.hpp"
#include "relay/db/array_text.hpp"
#include "relay/db/connection.hpp"
#include "relay/db/copy_writer.hpp"
#include "relay/db/dsn.hpp"
#include "relay/dbcli/commands.hpp"
#include "relay/dbcli/table_printer.hpp"
#include "relay/dbcli/write_bench_report.hpp"
#include "relay/dbcli/write_methods.hpp"
#include "relay/report/bar_chart.hpp"
#include "relay/summary_stats.hpp"

namespace relay::dbcli {

namespace {

using Seconds = std::chrono::duration<double>;

struct MethodRun {
  std::string name;
  std::string description;
  bool paper_rows = true;       // one laser_points row per point, as the paper stored them
  std::vector<double> seconds;  // per transmission
  SummaryStats stats;
};

// The tables are migration 007's, so that a host login (which may not create anything) can run
// the benchmark.
void check_bench_schema(db::Connection& conn) {
  const std::string schema = kBenchSchema;
  if (conn.exec("SELECT to_regclass($1) IS NOT NULL AND to_regclass($2) IS NOT NULL",
                db::Params().add(schema + ".laser_points").add(schema + ".laser_scans"))
          .text(0, 0) != "t") {
    throw std::runtime_error("the database has no " + std::string(kBenchSchema) +
                             " tables: run relay-db migrate first");
  }
}

void empty_bench_tables(db::Connection& conn) {
  conn.exec(std::string("TRUNCATE ") + kBenchSchema + ".laser_points, " + kBenchSchema +
            ".laser_scans");
}

// Fails loudly when what is stored is not exactly what was sent.
void verify_stored(db::Connection& conn, const std::string& method, bool array_row,
                   const std::vector<Transmission>& sent) {
  std::int64_t rows = 0, points = 0, data_sum = 0;
  for (const Transmission& t : sent) {
    rows += array_row ? 1 : static_cast<std::int64_t>(t.points.size());
    points += static_cast<std::int64_t>(t.points.size());
    for (const ScanPoint& p : t.points) data_sum += p.data_mm;
  }
  const std::string sql =
      array_row ? std::string(
                      "SELECT count(*), coalesce(sum(cardinality(ranges_mm)), 0), "
                      "coalesce(sum((SELECT sum(r) FROM unnest(ranges_mm) r)), 0) FROM ") +
                      kBenchSchema + ".laser_scans"
                : std::string("SELECT count(*), count(*), coalesce(sum(data), 0) FROM ") +
                      kBenchSchema + ".laser_points";
  db::Result r = conn.exec(sql);
  if (r.int64(0, 0) != rows || r.int64(0, 1) != points || r.int64(0, 2) != data_sum) {
    throw std::runtime_error(
        method + ": stored " + std::string(r.text(0, 0)) + " rows / " + std::string(r.text(0, 1)) +
        " points (data sum " + std::string(r.text(0, 2)) + ") but sent " + std::to_string(rows) +
        " / " + std::to_string(points) + " (" + std::to_string(data_sum) + ")");
  }
}

// psql's own \copy of the same rows, timed by psql's \timing, in the same run.
std::vector<double> run_psql_copy(const std::string& dsn, const std::vector<Transmission>& data,
                                  const std::filesystem::path& work) {
  std::filesystem::create_directories(work);
  std::ostringstream script;
  script << "\\set ON_ERROR_STOP 1\n\\timing on\n";
  for (std::size_t i = 0; i < data.size(); ++i) {
    const auto file = work / ("transmission-" + std::to_string(i) + ".tsv");
    std::ofstream out(file);
    for (const ScanPoint& p : data[i].points) {
      out << data[i].robot_id << '\t' << data[i].scan_seq << '\t' << p.step << '\t' << p.data_mm
          << '\t' << p.timestamp_ms << '\t' << p.time << '\n';
    }
    script << "\\copy " << kBenchSchema
           << ".laser_points (robot_id, scan_seq, step, data, \"timestamp\", \"time\") FROM '"
           << file.string() << "'\n";
  }
  const auto script_file = work / "copy.sql";
  std::ofstream(script_file) << script.str();
  // The DSN goes through the environment, not the command line, so no password shows in ps.
  const auto out_file = work / "psql.out";
  ::setenv("RELAY_BENCH_DSN", dsn.c_str(), 1);
  const std::string cmd = "psql -X -q -d \"$RELAY_BENCH_DSN\" -f '" + script_file.string() +
                          "' > '" + out_file.string() + "' 2>&1";
  const int rc = std::system(cmd.c_str());
  ::unsetenv("RELAY_BENCH_DSN");
  std::ifstream in(out_file);
  std::stringstream text;
  text << in.rdbuf();
  if (rc != 0) throw std::runtime_error("psql \\copy failed: " + db::one_line(text.str()));
  std::vector<double> seconds;
  static const std::regex kTime(R"(Time: ([0-9.]+) ms)");
  const std::string s = text.str();
  for (auto it = std::sregex_iterator(s.begin(), s.end(), kTime); it != std::sregex_iterator();
       ++it) {
    seconds.push_back(std::stod((*it)[1].str()) / 1000.0);
  }
  if (seconds.size() != data.size()) {
    throw std::runtime_error("psql printed " + std::to_string(seconds.size()) + " timings for " +
                             std::to_string(data.size()) + " \\copy commands");
  }
  return seconds;
}

// Stores the generated scans as recorded history of `robot_id`, after whatever it already has.
void record_scans(db::Connection& conn, int robot_id, const std::vector<Transmission>& data) {
  const std::int64_t last =
      conn.exec("SELECT coalesce(max(scan_seq), 0) FROM laser_scans WHERE robot_id = $1",
                db::Params().add(robot_id))
          .int64(0, 0);
  db::CopyWriter copy(conn,
                      "COPY laser_scans (robot_id, scan_seq, sensor_time_ms, host_time, "
                      "start_step, end_step, ranges_mm) FROM STDIN",
                      7);
  for (const Transmission& t : data) {
    db::ArrayText ranges;
    for (const ScanPoint& p : t.points) ranges.add(p.data_mm);
    copy.field(robot_id).field(last + t.scan_seq).field(t.sensor_time_ms).field(t.host_time);
    copy.field(t.points.front().step).field(t.points.back().step).field(ranges.str());
    copy.end_row();
  }
  copy.finish();
  std::cout << "recorded " << data.size() << " scans as robot " << robot_id << "\n";
}

}  // namespace

int bench_writes_command(const std::vector<std::string>& args) {
  namespace po = cli::po;
  std::string all;
  for (const std::string& n : write_method_names()) all += (all.empty() ? "" : ",") + n;
  po::options_description options("relay-db bench writes [options]");
  options.add_options()(
      "db", po::value<std::string>(),
      "libpq DSN of a host login (default: $RELAY_DB, then the embedded cluster's host login)")(
      "methods", po::value<std::string>()->default_value("all"),
      ("comma-separated methods, or all: " + all).c_str())(
      "transmissions", po::value<int>()->default_value(10), "transmissions per method")(
      "paper1-transmissions", po::value<int>(),
      "transmissions for paper1 alone (about 30 s each here; default: --transmissions)")(
      "record-robot", po::value<int>(),
      "afterwards store the generated scans once in laser_scans as this robot, for queries")(
      "rows", po::value<int>()->default_value(1081), "rows per transmission (one UST-10LX scan)")(
      "out", po::value<std::string>()->default_value("out/bench-writes"),
      "directory for the CSV and PNG")("psql", po::value<std::string>()->default_value("auto"),
                                       "compare with psql's \\copy: auto, on or off");
  const std::optional<po::variables_map> parsed = cli::parse_command(options, args);
  if (!parsed) return cli::kExitOk;
  const po::variables_map& vm = *parsed;
  const int transmissions = vm["transmissions"].as<int>();
  const int rows = vm["rows"].as<int>();
  if (transmissions < 1 || transmissions > 10000) {
    throw cli::UsageError("--transmissions must be between 1 and 10000");
  }
  const int paper1_transmissions =
      vm.count("paper1-transmissions") ? vm["paper1-transmissions"].as<int>() : transmissions;
  if (paper1_transmissions < 1 || paper1_transmissions > transmissions) {
    throw cli::UsageError("--paper1-transmissions must be between 1 and --transmissions");
  }
  if (rows < 1 || rows > 100000) throw cli::UsageError("--rows must be between 1 and 100000");
  std::vector<std::string> names = cli::split_list(vm["methods"].as<std::string>());
  if (names.size() == 1 && names[0] == "all") names = write_method_names();
  if (names.empty()) throw cli::UsageError("--methods: no method named");
  std::vector<std::unique_ptr<WriteMethod>> methods;
  for (const std::string& n : names) {
    auto m = make_write_method(n);
    if (!m) throw cli::UsageError("--methods: unknown method \"" + n + "\" (known: " + all + ")");
    methods.push_back(std::move(m));
  }
  const std::string psql_mode = vm["psql"].as<std::string>();
  if (psql_mode != "auto" && psql_mode != "on" && psql_mode != "off") {
    throw cli::UsageError("--psql: \"" + psql_mode + "\" is not one of auto, on, off");
  }
  const bool psql_available = std::system("command -v psql >/dev/null 2>&1") == 0;
  if (psql_mode == "on" && !psql_available) throw std::runtime_error("--psql on: psql not found");
  const bool compare_psql = psql_mode == "on" || (psql_mode == "auto" && psql_available);
  const std::filesystem::path out_dir = vm["out"].as<std::string>();
  std::filesystem::create_directories(out_dir);

  const std::string dsn =
      db::resolve_dsn(vm.count("db") ? std::optional(vm["db"].as<std::string>()) : std::nullopt,
                      db::LoginKind::kHost);
  db::Connection admin(dsn);
  check_bench_schema(admin);
  const std::string sync_commit(admin.exec("SHOW synchronous_commit").text(0, 0));
  const std::string host =
      admin.host().starts_with("/") ? "Unix socket " + admin.host() : "TCP " + admin.host();
  std::cout << "write benchmark: " << transmissions << " transmissions x " << rows
            << " rows per method, server " << admin.server_version() / 10000 << "."
            << admin.server_version() % 10000 << " via " << host
            << ", synchronous_commit=" << sync_commit << "\n";

  std::vector<Transmission> data;
  for (int i = 0; i < transmissions; ++i) data.push_back(make_transmission(1, i + 1, rows, 42));

  std::vector<MethodRun> runs;
  for (auto& method : methods) {
    empty_bench_tables(admin);
    MethodRun run{method->name(), method->description(), !method->stores_array_row(), {}, {}};
    method->open(dsn);
    const int count = run.name == "paper1" ? paper1_transmissions : transmissions;
    for (int i = 0; i < count; ++i) {
      const auto start = std::chrono::steady_clock::now();
      method->write(data[i]);
      const double s = Seconds(std::chrono::steady_clock::now() - start).count();
      run.seconds.push_back(s);
      // Slow methods take seconds per transmission: say where they are.
      if (s > 0.5) {
        spdlog::info("{}: transmission {}/{} took {:.3f} s", run.name, i + 1, count, s);
      }
    }
    method->close();
    verify_stored(admin, run.name, method->stores_array_row(),
                  {data.begin(), data.begin() + count});
    run.stats = summarize(run.seconds);
    spdlog::info("{}: median {:.3f} ms", run.name, run.stats.median * 1e3);
    runs.push_back(std::move(run));
  }
  if (compare_psql) {
    empty_bench_tables(admin);
    MethodRun run{
        "psql-copy", "psql's \\copy of the same rows (psql's own \\timing)", true, {}, {}};
    run.seconds = run_psql_copy(dsn, data, out_dir / "psql-copy");
    verify_stored(admin, run.name, false, data);
    run.stats = summarize(run.seconds);
    runs.push_back(std::move(run));
  }
  empty_bench_tables(admin);
  if (vm.count("record-robot")) record_scans(admin, vm["record-robot"].as<int>(), data);

  std::ofstream raw(out_dir / "transmissions.csv");
  raw << "method,transmission,seconds\n";
  std::vector<MethodFigures> figures;
  for (const MethodRun& r : runs) {
    for (std::size_t i = 0; i < r.seconds.size(); ++i) {
      raw << r.name << "," << i + 1 << "," << fixed(r.seconds[i], 6) << "\n";
    }
    figures.push_back({r.name, r.paper_rows, r.name == "psql-copy", r.stats});
  }
  const std::string server = "PostgreSQL " + std::to_string(admin.server_version() / 10000) + "." +
                             std::to_string(admin.server_version() % 10000) + " via " + host;
  const WriteBenchReport claims =
      write_bench_report(figures, rows, transmissions, sync_commit, server);
  print_rows(std::cout, claims.header, claims.rows, OutputFormat::kTable);
  {
    std::ofstream summary(out_dir / "summary.csv");
    print_rows(summary, claims.header, claims.rows, OutputFormat::kCsv);
  }
  for (const std::string& line : claims.lines) std::cout << line << "\n";

  std::vector<report::Bar> bars;
  for (const ChartBar& b : claims.bars) bars.push_back({b.label, b.median_ms, b.stddev_ms});
  report::write_bar_chart(out_dir / "bench-writes.png", bars,
                          {claims.chart_title, "milliseconds", true});
  std::cout << "wrote " << (out_dir / "summary.csv").string() << ", "
            << (out_dir / "transmissions.csv").string() << ", "
            << (out_dir / "bench-writes.png").string() << "\n";
  return cli::kExitOk;
}

}  // namespace relay::dbcli
