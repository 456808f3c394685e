#include "relay/dbcli/write_bench_report.hpp"

#include <iomanip>
#include <sstream>

#include "fixed_text.hpp"

namespace relay::dbcli {

namespace {

const MethodFigures* find(const std::vector<MethodFigures>& runs, const std::string& name) {
  for (const MethodFigures& r : runs) {
    if (r.name == name) return &r;
  }
  return nullptr;
}

std::string ms(double seconds) {
  return fixed(seconds * 1e3, 3) + " ms";
}

}  // namespace

WriteBenchReport write_bench_report(const std::vector<MethodFigures>& runs,
                                    int rows_per_transmission, int transmissions,
                                    const std::string& synchronous_commit,
                                    const std::string& server) {
  WriteBenchReport report;
  // Methods are compared with each other only within this run, and only against one that
  // stores what the paper stored: a compact row per scan is less data, not a faster write.
  const MethodFigures* best = nullptr;
  for (const MethodFigures& r : runs) {
    if (r.paper_rows && !r.reference && (best == nullptr || r.stats.median < best->stats.median)) {
      best = &r;
    }
  }

  // The paper's Table 7 columns first (mean and variance in seconds), then robust figures.
  // Earlier versions had a column vs_paper_method2 here, printed as a speed-up ("N.Nx"); it is
  // the same quotient, named for what it is.
  report.header = {"method",
                   "n",
                   "mean_s",
                   "variance_s2",
                   "median_ms",
                   "p90_ms",
                   "min_ms",
                   "rows_per_s",
                   "stores",
                   "median_over_best_paper_rows",
                   "paper_time_over_ours"};
  for (const MethodFigures& r : runs) {
    report.rows.push_back(
        {r.name, std::to_string(r.stats.count), fixed(r.stats.mean, 6), fixed(r.stats.variance, 9),
         fixed(r.stats.median * 1e3, 3), fixed(r.stats.p90 * 1e3, 3), fixed(r.stats.min * 1e3, 3),
         fixed(rows_per_transmission / r.stats.median, 0), r.paper_rows ? "paper-rows" : "compact",
         best != nullptr ? fixed(r.stats.median / best->stats.median, 2) : "",
         fixed(kPaperMethod2MeanS / r.stats.median, 1)});
  }

  report.lines.push_back("paper_time_over_ours: the paper's method-2 mean (" +
                         fixed(kPaperMethod2MeanS, 3) +
                         " s, SQL Server across a network, 2018) over our median (" + server +
                         "); different hardware, network and server: not a speed-up");
  report.lines.push_back(
      "median_over_best_paper_rows: each method's median over the median of the fastest method "
      "that stores the paper's rows, in this run");
  if (best != nullptr) {
    report.lines.push_back(
        "best method (stores the paper's rows: one per point with its timestamp and time): " +
        best->name + ", median " + ms(best->stats.median) + " per " +
        std::to_string(rows_per_transmission) + "-row transmission (" +
        fixed(rows_per_transmission / best->stats.median, 0) + " rows/s)");
  } else {
    report.lines.push_back(
        "best method: none of the methods run stores the paper's rows (one per point with its "
        "timestamp and time)");
  }
  std::string compact;
  for (const MethodFigures& r : runs) {
    if (r.paper_rows) continue;
    compact += (compact.empty() ? "" : ", ") + r.name + " median " + ms(r.stats.median);
    if (best != nullptr) {
      compact += " (" + fixed(r.stats.median / best->stats.median, 2) + " x " + best->name + ")";
    }
  }
  if (!compact.empty()) {
    report.lines.push_back("the compact form, " + std::string(kCompactFormStores) +
                           "; it leaves out " + kCompactFormLeavesOut + ": " + compact);
  }
  const MethodFigures* paper2 = find(runs, "paper2");
  report.lines.push_back(
      "the paper's method 2 took " + fixed(kPaperMethod2MeanS, 3) +
      " s per transmission on its own hardware, network and server" +
      (paper2 != nullptr ? "; paper2 here: median " + ms(paper2->stats.median) : std::string()));
  const MethodFigures* psql = find(runs, "psql-copy");
  const MethodFigures* copy = find(runs, "copy");
  const MethodFigures* copy_binary = find(runs, "copy-binary");
  if (copy != nullptr && psql != nullptr) {
    report.lines.push_back(
        "copy vs psql \\copy: " + fixed(copy->stats.median / psql->stats.median, 2) +
        "x psql's median (" + ms(copy->stats.median) + " vs " + ms(psql->stats.median) + ")");
  }
  if (copy_binary != nullptr && psql != nullptr) {
    report.lines.push_back(
        "copy-binary vs psql \\copy: " + fixed(psql->stats.median / copy_binary->stats.median, 2) +
        "x psql's speed (" + ms(copy_binary->stats.median) + " vs " + ms(psql->stats.median) + ")");
  }

  for (const MethodFigures& r : runs) {
    report.bars.push_back(
        {r.paper_rows ? r.name : r.name + " (compact: 1 row/scan, no point times)",
         r.stats.median * 1e3, r.stats.stddev * 1e3});
  }
  report.bars.push_back(
      {"paper method 2 (2018, SQL Server over a network)", kPaperMethod2MeanS * 1e3, 0.0});
  report.chart_title = "Storing one " + std::to_string(rows_per_transmission) +
                       "-row transmission (median of " + std::to_string(transmissions) +
                       ", synchronous_commit=" + synchronous_commit + ")";
  return report;
}

}  // namespace relay::dbcli
