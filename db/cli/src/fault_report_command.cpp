// relay-db fault-report: the figures of one fault injected into a running relay (a link cut, a
// database restart, a daemon killed), from what the simulated drives received (their frame log),
// what the database stored and what relay-lower logged. The lab's fault tests and the lab demo
// write these; the targets they are checked against are the tests' business.
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "relay/cli/cli.hpp"
#include "relay/cli/strict_json.hpp"
#include "relay/db/connection.hpp"
#include "relay/db/dsn.hpp"
#include "relay/dbcli/commands.hpp"
#include "relay/dbcli/fault_figures.hpp"

namespace relay::dbcli {

namespace {

// Commands issued since the run started, their acks, and executions past their lease.
constexpr const char* kCommandFiguresSql =
    "SELECT count(*), count(a.seq), count(*) FILTER (WHERE a.status = 'executed'), "
    "count(*) FILTER (WHERE a.status = 'executed' AND a.executed_at > c.expires_at) "
    "FROM commands c LEFT JOIN command_acks a USING (robot_id, seq) "
    "WHERE c.robot_id = $1 AND c.issued_at >= 'epoch'::timestamptz + $2::bigint * interval '1 us'";
constexpr const char* kFirstExecutionAfterSql =
    "SELECT trunc(extract(epoch FROM min(executed_at)) * 1000000)::bigint FROM command_acks "
    "WHERE robot_id = $1 AND status = 'executed' "
    "AND executed_at > 'epoch'::timestamptz + $2::bigint * interval '1 us'";
// A scan stored twice (a batch written again under other seqs) repeats its sensor time.
constexpr const char* kScanFiguresSql =
    "SELECT count(*), count(*) - count(DISTINCT sensor_time_ms) FROM laser_scans "
    "WHERE robot_id = $1 AND host_time >= 'epoch'::timestamptz + $2::bigint * interval '1 us'";

std::string read_text(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw cli::UsageError("cannot read " + file);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// A summary another program wrote: refused in one line naming the file when it is not JSON, or
// holds a key twice (which of the two would count is anyone's guess).
nlohmann::json read_json(const std::string& file) {
  return cli::parse_strict_json(read_text(file), file);
}

nlohmann::json ms_or_null(const std::optional<std::int64_t>& us) {
  if (!us) return nullptr;
  return static_cast<double>(*us) / 1000.0;
}

const std::vector<std::string> kCsvColumns{"fault",
                                           "cut_ms",
                                           "cut_to_wheels_zero_ms",
                                           "moving_at_cut",
                                           "max_heartbeat_gap_ms",
                                           "recovery_to_command_ms",
                                           "scans_produced",
                                           "scans_served",
                                           "scans_stored",
                                           "scans_duplicated",
                                           "commands_issued",
                                           "commands_acked",
                                           "commands_executed",
                                           "commands_executed_twice",
                                           "commands_executed_after_expiry"};

std::string csv_cell(const nlohmann::json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  std::ostringstream out;
  if (v.is_number_float()) {
    out.precision(1);
    out << std::fixed << v.get<double>();
  } else {
    out << v.dump();
  }
  return out.str();
}

void append_csv(const std::string& file, const nlohmann::json& figures) {
  const bool fresh = !std::ifstream(file).good();
  std::ofstream out(file, std::ios::app);
  if (!out) throw std::runtime_error("cannot write " + file);
  if (fresh) {
    for (std::size_t i = 0; i < kCsvColumns.size(); ++i) out << (i ? "," : "") << kCsvColumns[i];
    out << "\n";
  }
  for (std::size_t i = 0; i < kCsvColumns.size(); ++i) {
    out << (i ? "," : "") << csv_cell(figures.value(kCsvColumns[i], nlohmann::json()));
  }
  out << "\n";
}

}  // namespace

int fault_report_command(const std::vector<std::string>& args) {
  namespace po = cli::po;
  po::options_description options("relay-db fault-report [options]");
  options.add_options()("db", po::value<std::string>(),
                        "libpq DSN that can read commands, acks and scans (default: $RELAY_DB, "
                        "then the embedded cluster's analyst login)")(
      "robot", po::value<int>()->default_value(1), "robot id")(
      "fault", po::value<std::string>()->default_value("fault"), "the fault's name (a label)")(
      "since-us", po::value<std::int64_t>(),
      "start of the run, wall clock in microseconds since the epoch (required)")(
      "cut-us", po::value<std::int64_t>(), "when the fault began (µs since the epoch)")(
      "heal-us", po::value<std::int64_t>(), "when it ended (µs since the epoch)")(
      "frame-log", po::value<std::string>(), "the simulated drives' frame log (required)")(
      "lower-log", po::value<std::vector<std::string>>()->composing(),
      "relay-lower's output at --log-level debug (repeatable: every run of it)")(
      "host-summary", po::value<std::vector<std::string>>()->composing(),
      "relay-host's --summary-json (repeatable): scans it produced")(
      "sim-summary", po::value<std::string>(), "relay-sim-robot's --summary-json: scans served")(
      "json", po::value<std::string>(), "write the figures as JSON here")(
      "csv", po::value<std::string>(), "append them as a CSV row here (header when new)");
  const std::optional<po::variables_map> parsed = cli::parse_command(options, args);
  if (!parsed) return cli::kExitOk;
  const po::variables_map& vm = *parsed;
  if (!vm.count("since-us")) throw cli::UsageError("fault-report: --since-us is required");
  if (!vm.count("frame-log")) throw cli::UsageError("fault-report: --frame-log is required");
  const std::int32_t robot = vm["robot"].as<int>();
  const std::int64_t since_us = vm["since-us"].as<std::int64_t>();
  // Flags and values, not optionals: GCC 12 warns about optionals read under a condition.
  const bool has_cut = vm.count("cut-us") != 0;
  const bool has_heal = vm.count("heal-us") != 0;
  const std::int64_t cut_us = has_cut ? vm["cut-us"].as<std::int64_t>() : 0;
  const std::int64_t heal_us = has_heal ? vm["heal-us"].as<std::int64_t>() : 0;
  if (has_cut && has_heal && heal_us < cut_us) {
    throw cli::UsageError("fault-report: --heal-us is before --cut-us");
  }

  std::vector<LoggedFrame> frames;
  try {
    frames = read_can_frame_log(vm["frame-log"].as<std::string>());
  } catch (const std::runtime_error& e) {
    throw cli::UsageError(e.what());
  }
  nlohmann::json figures;
  figures["fault"] = vm["fault"].as<std::string>();
  figures["cut_ms"] = has_cut && has_heal ? ms_or_null(heal_us - cut_us) : nlohmann::json();
  figures["cut_to_wheels_zero_ms"] = nullptr;
  figures["moving_at_cut"] = nullptr;
  if (has_cut) {
    const WheelsZero zero = wheels_zero_after(frames, cut_us);
    figures["moving_at_cut"] = zero.moving_at_after;
    if (zero.all_zero_us) figures["cut_to_wheels_zero_ms"] = ms_or_null(*zero.all_zero_us - cut_us);
  }
  const std::int64_t window_from = has_cut ? cut_us : since_us;
  const std::int64_t window_to =
      has_heal ? heal_us : (frames.empty() ? window_from : frames.back().host_time_us);
  figures["max_heartbeat_gap_ms"] =
      ms_or_null(max_gap_us(frames, kMasterHeartbeatCobId, window_from, window_to));
  figures["max_heartbeat_gap_run_ms"] =
      ms_or_null(max_gap_us(frames, kMasterHeartbeatCobId, since_us,
                            frames.empty() ? since_us : frames.back().host_time_us));

  std::vector<std::string> lower_logs;
  if (vm.count("lower-log")) {
    for (const std::string& f : vm["lower-log"].as<std::vector<std::string>>()) {
      lower_logs.push_back(read_text(f));
    }
  }
  const std::map<std::int64_t, int> executions = executions_in_logs(lower_logs);
  std::int64_t twice = 0;
  for (const auto& [seq, n] : executions) twice += n > 1 ? 1 : 0;
  figures["commands_executed_twice"] =
      lower_logs.empty() ? nlohmann::json() : nlohmann::json(twice);

  nlohmann::json produced = nullptr;
  if (vm.count("host-summary")) {
    std::int64_t scans = 0;
    for (const std::string& f : vm["host-summary"].as<std::vector<std::string>>()) {
      scans += read_json(f).value("scans", std::int64_t{0});
    }
    produced = scans;
  }
  figures["scans_produced"] = produced;
  figures["scans_served"] =
      vm.count("sim-summary")
          ? read_json(vm["sim-summary"].as<std::string>()).value("scans_served", nlohmann::json())
          : nlohmann::json();

  db::Connection conn(
      db::resolve_dsn(vm.count("db") ? std::optional(vm["db"].as<std::string>()) : std::nullopt,
                      db::LoginKind::kAnalyst));
  const db::Params window = db::Params().add(robot).add(since_us);
  const db::Result c = conn.exec(kCommandFiguresSql, window);
  figures["commands_issued"] = c.int64(0, 0);
  figures["commands_acked"] = c.int64(0, 1);
  figures["commands_executed"] = c.int64(0, 2);
  figures["commands_executed_after_expiry"] = c.int64(0, 3);
  const db::Result s = conn.exec(kScanFiguresSql, window);
  figures["scans_stored"] = s.int64(0, 0);
  figures["scans_duplicated"] = s.int64(0, 1);
  figures["recovery_to_command_ms"] = nullptr;
  if (has_heal) {
    const db::Result r = conn.exec(kFirstExecutionAfterSql, db::Params().add(robot).add(heal_us));
    if (!r.is_null(0, 0)) figures["recovery_to_command_ms"] = ms_or_null(r.int64(0, 0) - heal_us);
  }

  if (vm.count("json")) {
    std::ofstream out(vm["json"].as<std::string>());
    if (!out) throw std::runtime_error("cannot write " + vm["json"].as<std::string>());
    out << figures.dump(2) << "\n";
  }
  if (vm.count("csv")) append_csv(vm["csv"].as<std::string>(), figures);
  std::cout << figures.dump() << "\n";
  return cli::kExitOk;
}

}  // namespace relay::dbcli
