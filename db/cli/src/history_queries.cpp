#include "history_queries.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <fstream>

#include "relay/dbcli/named_queries.hpp"
#include "relay/summary_stats.hpp"
#include "relay/time_text.hpp"

namespace relay::dbcli::history {

namespace {

constexpr std::int32_t kWithinMm = 500;
constexpr std::int32_t kWindowMs = 2000;

bool takes_time(const NamedQuery& q) {
  for (const std::string& f : q.flags) {
    if (f == "from" || f == "to" || f == "at") return true;
  }
  return false;
}

// The pick cell's questions (--cell, --arm) ask of tables this benchmark does not fill.
bool asks_of_the_robot(const NamedQuery& q) {
  for (const std::string& f : q.flags) {
    if (f == "cell" || f == "arm") return false;
  }
  return true;
}

}  // namespace

std::vector<QueryTiming> time_named_queries(db::Connection& conn, std::int32_t robot_id,
                                            const std::vector<QuerySpan>& spans, int runs,
                                            const std::filesystem::path& explain_dir) {
  std::filesystem::create_directories(explain_dir);
  std::vector<QueryTiming> out;
  for (const NamedQuery& q : named_queries()) {
    if (!asks_of_the_robot(q)) continue;
    for (const QuerySpan& span : spans) {
      QueryTiming t;
      t.query = q.name;
      t.span = span.name;
      db::Params params;
      std::string unknown;
      const TimePoint middle = span.from + (span.to - span.from) / 2;
      for (const std::string& f : q.flags) {
        if (f == "robot") {
          params.add(robot_id);
        } else if (f == "from") {
          params.add(to_timestamptz(span.from));
        } else if (f == "to") {
          params.add(to_timestamptz(span.to));
        } else if (f == "at") {
          params.add(to_timestamptz(middle));
        } else if (f == "within") {
          params.add(kWithinMm);
        } else if (f == "window") {
          params.add(kWindowMs);
        } else {
          unknown = f;
        }
      }
      if (!unknown.empty()) {
        t.note = "flag --" + unknown + " has no value here: not run";
        spdlog::warn("{}: {}", q.name, t.note);
        out.push_back(std::move(t));
        continue;
      }
      t.time_bounded = takes_time(q);
      if (!t.time_bounded) {
        t.note = "no time flags: the robot's whole history whatever the span";
      } else if (!span.note.empty()) {
        t.note = span.note;
      }
      try {
        std::vector<double> ms;
        for (int i = 0; i <= runs; ++i) {  // run 0 warms the caches and is not counted
          const auto start = std::chrono::steady_clock::now();
          db::Result r = conn.exec(q.sql, params);
          const double elapsed =
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                  .count();
          if (i > 0) ms.push_back(elapsed);
          t.rows = r.rows();
        }
        const SummaryStats stats = summarize(ms);
        t.median_ms = stats.median;
        t.min_ms = stats.min;
        t.max_ms = stats.max;
        db::Result plan = conn.exec("EXPLAIN (ANALYZE, BUFFERS) " + q.sql, params);
        t.explain_file = explain_dir / (q.name + "_" + span.name + ".txt");
        std::ofstream file(t.explain_file);
        file << "-- " << q.name << " over " << span.name << " [" << to_timestamptz(span.from)
             << ", " << to_timestamptz(span.to) << ")\n-- " << q.sql << "\n";
        for (int row = 0; row < plan.rows(); ++row) file << plan.text(row, 0) << "\n";
        t.ok = true;
        spdlog::info("{} over {}: median {:.3f} ms of {} runs, {} rows", q.name, span.name,
                     t.median_ms, runs, t.rows);
      } catch (const db::DbError& e) {
        t.ok = false;
        t.note = db::one_line(e.what());
        spdlog::warn("{} over {} failed: {}", q.name, span.name, t.note);
      }
      out.push_back(std::move(t));
    }
  }
  return out;
}

}  // namespace relay::dbcli::history
