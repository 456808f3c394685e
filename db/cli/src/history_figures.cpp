#include "history_figures.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "fixed_text.hpp"
#include "relay/dbcli/table_printer.hpp"
#include "relay/report/bar_chart.hpp"
#include "relay/time_text.hpp"

namespace relay::dbcli::history {

namespace {

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

class Csv {
 public:
  explicit Csv(const std::filesystem::path& file) : out_(file) {
    if (!out_) throw std::runtime_error("cannot write " + file.string());
    out_ << "measurement,subject,span,value,unit,note\n";
  }
  void row(const std::string& measurement, const std::string& subject, const std::string& span,
           double value, const std::string& unit, const std::string& note = "") {
    out_ << measurement << ',' << csv_field(subject) << ',' << span << ',' << std::setprecision(10)
         << value << ',' << unit << ',' << csv_field(note) << '\n';
  }

 private:
  std::ofstream out_;
};

const QueryTiming* find_timing(const HistoryReport& r, const std::string& query,
                               const std::string& span) {
  for (const QueryTiming& t : r.queries) {
    if (t.query == query && t.span == span) return &t;
  }
  return nullptr;
}

nlohmann::json ms_or_null(const QueryTiming* t) {
  return t != nullptr && t->ok ? nlohmann::json(t->median_ms) : nlohmann::json(nullptr);
}

}  // namespace

double scans_per_s(const LoadResult& load) {
  return load.copy_seconds > 0 ? static_cast<double>(load.scans) / load.copy_seconds : 0.0;
}

double HistoryReport::bytes_per_scan() const {
  for (const TableSize& s : sizes) {
    if (s.table == "laser_scan_data" && scans_in_database > 0) {
      return static_cast<double>(s.total_bytes()) / static_cast<double>(scans_in_database);
    }
  }
  return 0.0;
}

const LoadResult* HistoryReport::best_load() const {
  const LoadResult* best = nullptr;
  for (const LoadResult& l : loads) {
    if (best == nullptr || scans_per_s(l) > scans_per_s(*best)) best = &l;
  }
  return best;
}

const LoadResult* HistoryReport::load(const std::string& method) const {
  for (const LoadResult& l : loads) {
    if (l.method == method) return &l;
  }
  return nullptr;
}

void write_report(const HistoryReport& r, const std::filesystem::path& out_dir,
                  std::ostream& console) {
  std::filesystem::create_directories(out_dir);
  Csv csv(out_dir / "history_bench.csv");
  nlohmann::json summary;
  const double robot_hours = r.robot_hours();

  console << "\nhistory benchmark: " << r.robots << " robot(s) x " << r.hours
          << " h = " << robot_hours << " robot-hours, " << r.scans_generated << " scans per load, "
          << r.connections << " connection(s), " << r.server << "\n";
  if (!r.free_space_note.empty()) console << r.free_space_note << "\n";
  if (!r.commands_note.empty()) console << r.commands_note << "\n";

  // Ingest.
  std::vector<std::vector<std::string>> rows;
  nlohmann::json ingest = nlohmann::json::object();
  std::vector<report::Bar> ingest_bars;
  for (const LoadResult& l : r.loads) {
    const double rate = scans_per_s(l);
    const double rows_per_s = l.copy_seconds > 0 ? l.total_rows() / l.copy_seconds : 0.0;
    rows.push_back({l.method, std::to_string(l.scans), std::to_string(l.total_rows()),
                    fixed(l.copy_seconds, 3), fixed(rate, 0), fixed(rows_per_s, 0),
                    fixed(rate / kRobotScansPerS, 1) + "x", fixed(l.generate_seconds, 3)});
    csv.row("ingest", l.method, "all", rate, "scans/s", "all tables of the history, per scan");
    csv.row("ingest_realtime", l.method, "all", rate / kRobotScansPerS, "robots",
            "multiple of one robot's real time (40 scans/s)");
    csv.row("ingest_rows", l.method, "all", rows_per_s, "rows/s");
    csv.row("ingest_seconds", l.method, "all", l.copy_seconds, "s");
    ingest[l.method] = {{"scans_per_s", rate},       {"rows_per_s", rows_per_s},
                        {"seconds", l.copy_seconds}, {"realtime_robots", rate / kRobotScansPerS},
                        {"scans", l.scans},          {"rows", l.total_rows()}};
    ingest_bars.push_back({l.method, rate, 0.0});
  }
  console << "\ningest (COPY over " << r.connections
          << " connection(s); time while rows travel, generation excluded)\n";
  print_rows(console,
             {"method", "scans", "rows", "seconds", "scans_per_s", "rows_per_s", "x_realtime",
              "generate_s"},
             rows, OutputFormat::kTable);
  const LoadResult* best = r.best_load();
  const LoadResult* binary = r.load("copy-binary");
  const LoadResult* text = r.load("copy-text");
  const LoadResult* psql = r.load("psql-copy");
  if (binary != nullptr && psql != nullptr && scans_per_s(*psql) > 0) {
    const double ratio = scans_per_s(*binary) / scans_per_s(*psql);
    console << "binary COPY vs psql \\copy: " << fixed(ratio, 2) << "x psql's rate\n";
    csv.row("ratio_binary_vs_psql", "copy-binary/psql-copy", "all", ratio, "ratio");
    summary["ratio_binary_vs_psql"] = ratio;
  } else {
    summary["ratio_binary_vs_psql"] = nullptr;
  }
  if (text != nullptr && psql != nullptr && scans_per_s(*psql) > 0) {
    const double ratio = scans_per_s(*text) / scans_per_s(*psql);
    console << "text COPY vs psql \\copy: " << fixed(ratio, 2) << "x psql's rate\n";
    csv.row("ratio_text_vs_psql", "copy-text/psql-copy", "all", ratio, "ratio");
    summary["ratio_text_vs_psql"] = ratio;
  }
  console << "VACUUM (ANALYZE) of the loaded tables took " << fixed(r.vacuum_seconds, 2)
          << " s: it sets the visibility map, without which the (robot_id, host_time) INCLUDE "
             "index cannot answer from the index alone (index-only scans), and gives the "
             "planner statistics\n";
  csv.row("vacuum_analyze_seconds", "loaded tables", "all", r.vacuum_seconds, "s");
  ingest_bars.push_back({"target: 100 robots in real time", kTargetIngestScansPerS, 0.0});
  report::write_bar_chart(
      out_dir / "ingest.png", ingest_bars,
      {"History ingest, " + fixed(robot_hours, 3) + " robot-hours over " +
           std::to_string(r.connections) + " connection(s)",
       "laser scans per second (with odometry, wheels, detections, events)", false});

  // Sizes.
  rows.clear();
  nlohmann::json per_robot_hour = nlohmann::json::object();
  for (const TableSize& s : r.sizes) {
    const double prh = robot_hours > 0 ? s.total_bytes() / robot_hours : 0.0;
    rows.push_back({s.table, std::to_string(s.rows), std::to_string(s.table_bytes),
                    std::to_string(s.index_bytes), std::to_string(s.total_bytes()),
                    fixed(prh / 1e6, 3)});
    csv.row("table_bytes", s.table, "table", static_cast<double>(s.table_bytes), "bytes");
    csv.row("table_bytes", s.table, "index", static_cast<double>(s.index_bytes), "bytes");
    csv.row("table_bytes", s.table, "total", static_cast<double>(s.total_bytes()), "bytes");
    csv.row("table_rows", s.table, "all", static_cast<double>(s.rows), "rows");
    csv.row("bytes_per_robot_hour", s.table, "total", prh, "bytes");
    per_robot_hour[s.table] = {{"table_bytes", robot_hours > 0 ? s.table_bytes / robot_hours : 0},
                               {"index_bytes", robot_hours > 0 ? s.index_bytes / robot_hours : 0},
                               {"total_bytes", prh},
                               {"rows", robot_hours > 0 ? s.rows / robot_hours : 0}};
  }
  console << "\nstorage after the last load (all partitions)\n";
  print_rows(console,
             {"table", "rows", "table_bytes", "index_bytes", "total_bytes", "MB_per_robot_hour"},
             rows, OutputFormat::kTable);
  double scan_table = 0, scan_index = 0;
  for (const TableSize& s : r.sizes) {
    if (s.table == "laser_scan_data" && r.scans_in_database > 0) {
      scan_table = static_cast<double>(s.table_bytes) / r.scans_in_database;
      scan_index = static_cast<double>(s.index_bytes) / r.scans_in_database;
    }
  }
  console << "bytes per scan (laser_scan_data, loaded history): " << fixed(r.bytes_per_scan(), 1)
          << " (table " << fixed(scan_table, 1) << " + indexes " << fixed(scan_index, 1)
          << "); the packed ranges take " << fixed(r.ranges_bytes_per_scan, 1)
          << " bytes of it after lz4 (2163 before)\n";
  for (const TableSize& s : r.sizes) {
    if (s.table == "laser_scan_seconds" && r.scans_in_database > 0) {
      const double rollup = static_cast<double>(s.total_bytes()) / r.scans_in_database;
      console << "the per-second rollup the database keeps adds " << fixed(rollup, 1)
              << " bytes per scan (" << fixed(r.bytes_per_scan() + rollup, 1) << " together)\n";
      csv.row("bytes_per_scan", "laser_scan_seconds", "total", rollup, "bytes",
              "derived per-second rollup, per loaded scan");
      summary["bytes_per_scan_with_rollup"] = r.bytes_per_scan() + rollup;
    }
  }
  csv.row("bytes_per_scan", "laser_scan_data", "total", r.bytes_per_scan(), "bytes");
  csv.row("bytes_per_scan", "laser_scan_data", "table", scan_table, "bytes");
  csv.row("bytes_per_scan", "laser_scan_data", "index", scan_index, "bytes");
  csv.row("bytes_per_scan", "laser_scan_data", "ranges_packed", r.ranges_bytes_per_scan, "bytes");

  rows.clear();
  std::vector<report::Bar> size_bars;
  nlohmann::json samples = nlohmann::json::object();
  size_bars.push_back({"loaded history (rooms)", r.bytes_per_scan(), 0.0});
  for (const ScanSample& s : r.samples) {
    rows.push_back({s.generator, s.storage, std::to_string(s.scans),
                    fixed(s.table_bytes_per_scan, 1), fixed(s.index_bytes_per_scan, 1),
                    fixed(s.bytes_per_scan(), 1),
                    s.ranges_bytes > 0 ? fixed(s.ranges_bytes, 1) : "-"});
    csv.row("sample_bytes_per_scan", s.generator, s.storage, s.bytes_per_scan(), "bytes",
            std::to_string(s.scans) + " scans");
    samples[s.generator + " / " + s.storage] = {{"bytes_per_scan", s.bytes_per_scan()},
                                                {"table_bytes_per_scan", s.table_bytes_per_scan},
                                                {"index_bytes_per_scan", s.index_bytes_per_scan},
                                                {"ranges_packed_bytes", s.ranges_bytes},
                                                {"scans", s.scans}};
    size_bars.push_back({s.generator + " (" + s.storage + ")", s.bytes_per_scan(), 0.0});
  }
  console << "\nbytes per scan by scan source (samples stored alone)\n";
  print_rows(console,
             {"generator", "storage", "scans", "table_per_scan", "index_per_scan", "per_scan",
              "ranges_packed"},
             rows, OutputFormat::kTable);
  report::write_bar_chart(out_dir / "bytes_per_scan.png", size_bars,
                          {"Bytes per stored UST-10LX scan (1081 ranges), by source",
                           "bytes per scan, table + indexes", true});

  // Queries.
  rows.clear();
  std::vector<report::Bar> query_bars;
  nlohmann::json queries = nlohmann::json::object();
  for (const QueryTiming& t : r.queries) {
    rows.push_back({t.query, t.span, t.ok ? fixed(t.median_ms, 3) : "-",
                    t.ok ? fixed(t.min_ms, 3) : "-", t.ok ? fixed(t.max_ms, 3) : "-",
                    std::to_string(t.rows), t.note});
    if (t.ok) {
      csv.row("query_ms", t.query, t.span, t.median_ms, "ms", t.note);
      csv.row("query_rows", t.query, t.span, t.rows, "rows");
      query_bars.push_back({t.query + " " + t.span, std::max(t.median_ms, 1e-3), 0.0});
    }
    auto& q = queries[t.query];
    if (q.is_null()) q = nlohmann::json::object();
    q[t.span + "_ms"] = t.ok ? nlohmann::json(t.median_ms) : nlohmann::json(nullptr);
    q["rows_" + t.span] = t.rows;
    if (!t.note.empty()) q["note_" + t.span] = t.note;
  }
  // The summary's fixed keys.
  for (auto& [name, q] : queries.items()) {
    if (!q.contains("1min_ms")) q["1min_ms"] = ms_or_null(find_timing(r, name, "1min"));
    if (!q.contains("1h_ms")) q["1h_ms"] = ms_or_null(find_timing(r, name, "1h"));
  }
  console << "\nnamed queries, robot 1, median of " << r.runs << " run(s) after one warm-up\n";
  for (const QuerySpan& s : r.spans) {
    console << "  " << s.name << ": [" << to_timestamptz(s.from) << ", " << to_timestamptz(s.to)
            << ")" << (s.note.empty() ? "" : "  (" + s.note + ")") << "\n";
  }
  print_rows(console, {"query", "span", "median_ms", "min_ms", "max_ms", "rows", "note"}, rows,
             OutputFormat::kTable);
  if (!query_bars.empty()) {
    report::write_bar_chart(
        out_dir / "queries.png", query_bars,
        {"Named history queries, robot 1 (median of " + std::to_string(r.runs) + ")",
         "milliseconds", true});
  }

  // Targets.
  const double best_rate = best != nullptr ? scans_per_s(*best) : 0.0;
  const bool ingest_met = best_rate >= kTargetIngestScansPerS;
  bool hour_met = true, minute_met = true;
  std::vector<std::string> misses, not_applicable;
  for (const QueryTiming& t : r.queries) {
    const double limit = t.span == "1h"     ? kTargetOneHourMs
                         : t.span == "1min" ? kTargetOneMinuteMs
                                            : -1;
    if (limit < 0) continue;
    // A query without time flags reads the robot's whole history: that is "over 1 h" only when
    // no more than an hour is loaded, and never "over 1 min".
    if (!t.time_bounded && (t.span == "1min" || r.hours > 1.0 + 1e-9)) {
      not_applicable.push_back(t.query + " over " + t.span);
      continue;
    }
    if (!t.ok || t.median_ms > limit) {
      (t.span == "1h" ? hour_met : minute_met) = false;
      misses.push_back(t.query + " over " + t.span + ": " +
                       (t.ok ? fixed(t.median_ms, 3) + " ms > " + fixed(limit, 0) + " ms"
                             : "not timed (" + t.note + ")"));
    }
  }
  console << "\ntargets\n  ingest >= " << kTargetIngestScansPerS
          << " scans/s (100 robots in real time): " << (ingest_met ? "met" : "NOT met") << " ("
          << fixed(best_rate, 0) << " scans/s, " << (best ? best->method : "-") << ")\n"
          << "  every named query over 1 h of one robot <= " << kTargetOneHourMs
          << " ms: " << (hour_met ? "met" : "NOT met") << "\n"
          << "  every named query over 1 min <= " << kTargetOneMinuteMs
          << " ms: " << (minute_met ? "met" : "NOT met") << "\n";
  for (const std::string& m : misses) console << "    not met: " << m << "\n";
  for (const std::string& m : not_applicable) {
    console << "    n/a: " << m << " (no time flags: it reads the robot's whole history)\n";
  }

  summary["bytes_per_scan"] = r.bytes_per_scan();
  summary["bytes_per_scan_table"] = scan_table;
  summary["bytes_per_scan_index"] = scan_index;
  summary["ranges_packed_bytes_per_scan"] = r.ranges_bytes_per_scan;
  summary["ingest_scans_per_s"] = best_rate;
  summary["ingest_best_method"] = best != nullptr ? best->method : "";
  summary["ingest_realtime_robots"] = best_rate / kRobotScansPerS;
  summary["ingest"] = ingest;
  summary["robot_hours_loaded"] = robot_hours;
  summary["robots"] = r.robots;
  summary["hours"] = r.hours;
  summary["connections"] = r.connections;
  summary["runs"] = r.runs;
  summary["scans_generated"] = r.scans_generated;
  summary["scans_in_database"] = r.scans_in_database;
  summary["commands_loaded"] = r.commands_loaded;
  summary["vacuum_analyze_seconds"] = r.vacuum_seconds;
  summary["bytes_per_robot_hour"] = per_robot_hour;
  summary["bytes_per_scan_samples"] = samples;
  summary["queries"] = queries;
  nlohmann::json spans = nlohmann::json::object();
  for (const QuerySpan& s : r.spans) {
    spans[s.name] = {
        {"from", to_timestamptz(s.from)}, {"to", to_timestamptz(s.to)}, {"note", s.note}};
  }
  summary["spans"] = spans;
  summary["targets"] = {{"ingest_scans_per_s", kTargetIngestScansPerS},
                        {"ingest_met", ingest_met},
                        {"query_1h_ms", kTargetOneHourMs},
                        {"query_1h_met", hour_met},
                        {"query_1min_ms", kTargetOneMinuteMs},
                        {"query_1min_met", minute_met},
                        {"not_met", misses},
                        {"not_applicable", not_applicable}};
  std::ofstream(out_dir / "summary.json") << summary.dump(2) << "\n";
  console << "\nwrote " << (out_dir / "history_bench.csv").string() << ", "
          << (out_dir / "summary.json").string() << ", ingest.png, bytes_per_scan.png"
          << (query_bars.empty() ? "" : ", queries.png") << ", explain/*.txt\n";
}

}  // namespace relay::dbcli::history
