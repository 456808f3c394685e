// relay-db bench latency: commit-to-CAN latency of the whole robot side. The benchmark issues
// signed command rows as the host does, as a host login, relay-lower (started here, as the
// robot's login, trusting the benchmark's key) picks them up by NOTIFY or by its 100 ms poll,
// and relay-sim-drive (started here, the USB-CAN adapter on a pseudo-terminal) stamps each CAN
// frame as it arrives. Beside it, the bare libpq round that is the floor; with --backlog, a stop
// behind a backlog (bench_backlog.cpp).
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <thread>

#include "relay/cli/child_process.hpp"
#include "relay/cli/cli.hpp"
#include "relay/db/connection.hpp"
#include "relay/db/dsn.hpp"
#include "relay/dbcli/bench_backlog.hpp"
#include "relay/dbcli/can_frame_log.hpp"
#include "relay/dbcli/commands.hpp"
#include "relay/dbcli/latency_probe.hpp"
#include "relay/dbcli/login_names.hpp"
#include "relay/dbcli/notify_round.hpp"
#include "relay/dbcli/robot_rig.hpp"
#include "relay/dbcli/table_printer.hpp"
#include "relay/report/bar_chart.hpp"
#include "relay/report/histogram.hpp"
#include "relay/shared/summary_stats.hpp"
#include "relay/signing/key_files.hpp"

namespace relay::dbcli {

namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;

constexpr int kBacklogRounds = 5;
constexpr milliseconds kAckLimit{3000};
constexpr milliseconds kProbeTtl{2000};
constexpr milliseconds kFirstAckLook{5};
constexpr milliseconds kAckLookPeriod{5};

struct ModeRun {
  std::string mode;  // notify, poll, bare
  std::string description;
  std::vector<double> latency_ms;  // to the frame at the adapter (bare: to the row fetched)
  SummaryStats stats;
  // Robot modes: to the moment relay-lower had written the frame (its executed_at, taken right
  // after the write, on the same host's clock): the frame leaving relay-lower.
  std::vector<double> sent_ms;
  SummaryStats sent_stats;
};

struct ProbeRecord {
  std::int64_t seq = 0;
  std::int64_t start_us = 0;
  std::int64_t commit_us = 0;
  std::string status;
};

std::string fixed(double v, int digits) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}

bool is_executable(const fs::path& p) {
  return !p.empty() && fs::is_regular_file(p) && ::access(p.c_str(), X_OK) == 0;
}

// An explicit path must be right; otherwise next to relay-db (installed), then where the
// build tree puts it, then $PATH.
fs::path find_program(const std::string& name, const std::optional<std::string>& given,
                      const fs::path& build_tree_relative) {
  if (given) {
    if (!is_executable(*given)) throw std::runtime_error(*given + " is not an executable");
    return *given;
  }
  std::error_code ec;
  const fs::path self_dir = fs::read_symlink("/proc/self/exe", ec).parent_path();
  if (!ec) {
    if (is_executable(self_dir / name)) return self_dir / name;
    const fs::path built = (self_dir / build_tree_relative).lexically_normal();
    if (is_executable(built)) return built;
  }
  if (const char* path = std::getenv("PATH")) {
    for (const std::string& dir : cli::split_list(path, ':')) {
      if (is_executable(fs::path(dir) / name)) return fs::path(dir) / name;
    }
  }
  throw std::runtime_error(name + " not found next to relay-db, in the build tree or on PATH (" +
                           "give --" + (name == "relay-lower" ? "lower-bin" : "sim-drive-bin") +
                           ")");
}

std::optional<std::string> ack_status(db::Connection& conn, std::int32_t robot, std::int64_t seq) {
  db::Result r = conn.exec("SELECT status FROM command_acks WHERE robot_id = $1 AND seq = $2",
                           db::Params().add(robot).add(seq));
  if (r.rows() == 0) return std::nullopt;
  return std::string(r.text(0, 0));
}

// The logins and the key the benchmark runs with.
struct BenchSetup {
  std::string writer_dsn;                              // a host login
  std::function<std::string(std::int32_t)> robot_dsn;  // each robot id's own login
  std::optional<signing::CommandSigner> signer;
  fs::path public_key;
  fs::path lower_bin, sim_bin;
};

// One mode against a freshly started relay-lower and simulator: commands one at a time, each
// after the previous one's ack and a random pause, so commits fall at every phase of the poll.
// With `bare_ms`, a bare NOTIFY round goes before every command, so the floor is measured under
// the same load: relay-lower and the simulated adapter running, a notification for another
// robot waking relay-lower too, as it would with several robots on one database.
ModeRun run_robot_mode(const BenchSetup& setup, bool notify, int count, std::int32_t robot,
                       const fs::path& work, std::ostream& samples_csv,
                       std::vector<double>* bare_ms) {
  // The server signals the listeners of a channel in the order their sessions started, and the
  // first one signalled is woken first: against one bare listener connected before it,
  // relay-lower's p50 came out 1.2-1.9x the bare one here, against one connected after it 1.1x.
  // So the bare rounds take turns on two listeners, one connected before relay-lower and one
  // after.
  std::optional<NotifyRound> bare_before;
  if (bare_ms != nullptr) {
    bare_before.emplace(setup.writer_dsn, setup.robot_dsn(robot + 1), robot + 1, *setup.signer);
  }
  const std::string mode = notify ? "notify" : "poll";
  RobotRig rig({setup.lower_bin, setup.sim_bin, work, mode, robot, setup.robot_dsn(robot),
                setup.public_key, notify});

  std::optional<NotifyRound> bare_after;
  if (bare_ms != nullptr) {
    bare_after.emplace(setup.writer_dsn, setup.robot_dsn(robot + 2), robot + 2, *setup.signer);
  }
  db::Connection writer(setup.writer_dsn);
  std::mt19937 random(static_cast<unsigned>(last_stored_seq(writer, robot)));
  // Poll mode: a pause spread over one whole poll period; NOTIFY: a short one.
  std::uniform_int_distribution<int> pause_us(0, notify ? 10'000 : 100'000);
  std::vector<ProbeRecord> probes;
  for (int i = 0; i < count; ++i) {
    std::this_thread::sleep_for(std::chrono::microseconds(pause_us(random)));
    if (bare_ms != nullptr) {
      bare_ms->push_back((i % 2 == 0 ? *bare_before : *bare_after).measure_one());
      std::this_thread::sleep_for(kAckLookPeriod);
    }
    ProbeRecord p;
    p.start_us = wall_clock_us();
    const ProbeCommit commit = issue_probe_command(writer, *setup.signer, robot, i, kProbeTtl);
    p.seq = commit.seq;
    p.commit_us = commit.commit_us;
    // The ack is looked for gently: a query every few hundred microseconds would compete with
    // relay-lower's own fetch for the server and these two cores, and be measured as latency.
    const auto deadline = std::chrono::steady_clock::now() + kAckLimit;
    std::optional<std::string> status;
    std::this_thread::sleep_for(kFirstAckLook);
    while (!(status = ack_status(writer, robot, p.seq)) &&
           std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(kAckLookPeriod);
    }
    if (!status) {
      throw std::runtime_error(mode + ": no ack for seq " + std::to_string(p.seq) + " within " +
                               std::to_string(kAckLimit.count()) + " ms (see " +
                               rig.lower_log().string() + ")");
    }
    if (*status != "executed") {
      throw std::runtime_error(mode + ": seq " + std::to_string(p.seq) + " was acked " + *status +
                               ", not executed (see " + rig.lower_log().string() + ")");
    }
    p.status = *status;
    probes.push_back(p);
    if ((i + 1) % 100 == 0 || i + 1 == count) {
      spdlog::info("{}: {}/{} commands", mode, i + 1, count);
    }
  }
  rig.stop();
  const fs::path frames_file = rig.frame_log();

  // Each probe changes every wheel's target, and nothing else does until the shutdown's stop:
  // the i-th burst of new targets on the bus is the i-th command's.
  const std::vector<TargetBurst> bursts = target_bursts(read_can_frame_log(frames_file));
  if (bursts.size() != probes.size()) {
    throw std::runtime_error(mode + ": " + std::to_string(probes.size()) + " commands but " +
                             std::to_string(bursts.size()) +
                             " bursts of new wheel targets on the bus (frame log " +
                             frames_file.string() + ")");
  }
  ModeRun run{mode,
              notify ? "relay-lower woken by NOTIFY, 100 ms poll as the fallback"
                     : "relay-lower polling every 100 ms (--no-notify, the paper's way)",
              {},
              {},
              {},
              {}};
  db::Result sent = writer.exec(
      "SELECT seq, (extract(epoch FROM executed_at) * 1000000)::bigint FROM command_acks "
      "WHERE robot_id = $1 AND seq BETWEEN $2 AND $3 ORDER BY seq",
      db::Params().add(robot).add(probes.front().seq).add(probes.back().seq));
  std::map<std::int64_t, std::int64_t> sent_us;
  for (int i = 0; i < sent.rows(); ++i) sent_us[sent.int64(i, 0)] = sent.int64(i, 1);
  for (std::size_t i = 0; i < probes.size(); ++i) {
    const std::int64_t arrived_us = bursts[i].first_us;
    if (arrived_us < probes[i].start_us) {
      throw std::runtime_error(mode + ": the targets for seq " + std::to_string(probes[i].seq) +
                               " arrived before its insert began: the frame log does not match "
                               "the commands (" +
                               frames_file.string() + ")");
    }
    const double ms = static_cast<double>(arrived_us - probes[i].commit_us) / 1000.0;
    const double sent_ms =
        static_cast<double>(sent_us.at(probes[i].seq) - probes[i].commit_us) / 1000.0;
    run.latency_ms.push_back(ms);
    run.sent_ms.push_back(sent_ms);
    samples_csv << mode << "," << probes[i].seq << "," << probes[i].commit_us << ","
                << sent_us.at(probes[i].seq) << "," << fixed(sent_ms, 3) << "," << arrived_us << ","
                << fixed(ms, 3) << "\n";
  }
  run.stats = summarize(run.latency_ms);
  run.sent_stats = summarize(run.sent_ms);
  return run;
}

// Every login the run needs, tried before anything starts, so a missing one is one clear line.
void check_logins(const BenchSetup& setup, const std::vector<std::int32_t>& robots) {
  std::string ids;
  for (const std::int32_t id : robots) ids += " " + std::to_string(id);
  const std::string hint = " (provision the benchmark's logins: deploy/pg-local logins" + ids +
                           ", or relay-db add-login robot relay_robot_ID_login --robot ID)";
  try {
    db::Connection writer(setup.writer_dsn);
    for (const std::int32_t id : robots) db::Connection robot(setup.robot_dsn(id));
  } catch (const std::exception& e) {
    throw std::runtime_error(db::one_line(e.what()) + hint);
  }
}

// The benchmark's own signing key, made once in its output directory and kept across runs; the
// relay-lower it starts trusts this key and no other.
fs::path bench_key(const fs::path& dir, std::optional<signing::CommandSigner>& signer) {
  const std::string id = "bench-latency";
  const fs::path secret = dir / (id + ".secret");
  if (!fs::exists(secret)) signing::write_key_pair(signing::generate_key_pair(id), dir);
  signer.emplace(signing::load_signer(secret));
  return dir / (id + ".pub");
}

}  // namespace

int bench_latency_command(const std::vector<std::string>& args) {
  namespace po = cli::po;
  po::options_description options("relay-db bench latency [options]");
  options.add_options()("db", po::value<std::string>(),
                        "libpq DSN of a host login (default: $RELAY_DB, then the embedded "
                        "cluster's host login); the robots use relay_robot_<id>_login")(
      "count", po::value<int>()->default_value(500),
      "commands per mode (with --backlog: rounds, default 5)")(
      "modes", po::value<std::string>()->default_value("all"),
      "comma-separated: notify, poll, bare (bare libpq NOTIFY round; with notify, measured "
      "between its commands), or all")(
      "backlog", po::value<int>(),
      "instead of the modes: N pending signed forward rows committed at once, then a stop; "
      "stop to the wheels and every row acked")(
      "robot-id", po::value<int>()->default_value(9000),
      "robot id of the probe commands; the bare rounds use the next two ids")(
      "out", po::value<std::string>()->default_value("out/bench-latency"),
      "directory for the CSV, the PNGs, the key pair and the daemons' logs")(
      "lower-bin", po::value<std::string>(), "relay-lower to run (default: found automatically)")(
      "sim-drive-bin", po::value<std::string>(),
      "relay-sim-drive to run (default: found automatically)");
  const std::optional<po::variables_map> parsed = cli::parse_command(options, args);
  if (!parsed) return cli::kExitOk;
  const po::variables_map& vm = *parsed;
  // 0: no backlog run (an optional here trips GCC's -Wmaybe-uninitialized).
  const int backlog = vm.count("backlog") ? vm["backlog"].as<int>() : 0;
  if (vm.count("backlog") && (backlog < 1 || backlog > 100000)) {
    throw cli::UsageError("--backlog must be between 1 and 100000");
  }
  if (backlog > 0 && !vm["modes"].defaulted()) {
    throw cli::UsageError("--backlog runs on its own: leave out --modes");
  }
  const int count = backlog > 0 && vm["count"].defaulted() ? kBacklogRounds : vm["count"].as<int>();
  if (count < 1 || count > 100000) throw cli::UsageError("--count must be between 1 and 100000");
  const int robot = vm["robot-id"].as<int>();
  if (robot < 1 || robot > std::numeric_limits<int>::max() - 2) {
    throw cli::UsageError("--robot-id must be between 1 and 2147483645");
  }
  std::vector<std::string> modes = cli::split_list(vm["modes"].as<std::string>());
  if (modes.size() == 1 && modes[0] == "all") modes = {"notify", "poll", "bare"};
  if (modes.empty()) throw cli::UsageError("--modes: no mode named");
  for (const std::string& m : modes) {
    if (m != "notify" && m != "poll" && m != "bare") {
      throw cli::UsageError("--modes: unknown mode \"" + m + "\" (known: notify, poll, bare)");
    }
  }
  if (backlog > 0) modes = {"backlog"};
  const bool needs_robot = std::find_if(modes.begin(), modes.end(), [](const std::string& m) {
                             return m != "bare";
                           }) != modes.end();
  auto optional_flag = [&vm](const char* name) {
    return vm.count(name) ? std::optional(vm[name].as<std::string>()) : std::nullopt;
  };
  BenchSetup setup;
  if (needs_robot) {
    setup.lower_bin =
        find_program("relay-lower", optional_flag("lower-bin"), "../../lower/relay-lower");
    setup.sim_bin = find_program("relay-sim-drive", optional_flag("sim-drive-bin"),
                                 "../../sim/drive/relay-sim-drive");
  }
  const fs::path out_dir = vm["out"].as<std::string>();
  const fs::path work = out_dir / "run";
  fs::create_directories(work);

  // Least privilege, as in production: the commands come from a host login, each robot reads
  // them as its own login. Given one DSN, the robots' logins are the ones `deploy/pg-local
  // logins` names, on the same server.
  setup.writer_dsn = db::resolve_dsn(optional_flag("db"), db::LoginKind::kHost);
  const char* env = std::getenv("RELAY_DB");
  const bool one_dsn_given = vm.count("db") || (env != nullptr && *env != '\0');
  setup.robot_dsn = [one_dsn_given, writer = setup.writer_dsn](std::int32_t id) {
    return one_dsn_given ? dsn_for_user(writer, robot_login(id))
                         : db::resolve_dsn(std::nullopt, db::LoginKind::kRobot, id);
  };
  auto has = [&modes](const char* m) {
    return std::find(modes.begin(), modes.end(), m) != modes.end();
  };
  std::vector<std::int32_t> robots;
  if (needs_robot) robots.push_back(robot);
  if (has("bare")) robots.push_back(robot + 1);
  if (has("bare") && has("notify")) robots.push_back(robot + 2);  // the second bare listener
  check_logins(setup, robots);
  {
    db::Connection check(setup.writer_dsn);
    if (check.exec("SELECT to_regclass('public.command_sequences') IS NOT NULL").text(0, 0) !=
        "t") {
      throw std::runtime_error(
          "the database has no command_sequences table: run relay-db migrate first");
    }
    const std::string host =
        check.host().starts_with("/") ? "Unix socket " + check.host() : "TCP " + check.host();
    std::cout << "latency benchmark: "
              << (backlog > 0 ? std::to_string(count) + " rounds of a backlog of " +
                                    std::to_string(backlog) + " rows"
                              : std::to_string(count) + " commands per mode")
              << ", server " << check.server_version() / 10000 << " via " << host << " as "
              << check.user()
              << ", synchronous_commit=" << check.exec("SHOW synchronous_commit").text(0, 0)
              << "\n";
  }
  setup.public_key = bench_key(out_dir / "keys", setup.signer);

  if (backlog > 0) {
    BacklogOptions o;
    o.backlog = backlog;
    o.rounds = count;
    o.writer_dsn = setup.writer_dsn;
    o.signer = &*setup.signer;
    o.rig = {setup.lower_bin,        setup.sim_bin,    work, "backlog", robot,
             setup.robot_dsn(robot), setup.public_key, true};
    o.out_dir = out_dir;
    run_backlog_bench(o);
    return cli::kExitOk;
  }

  std::ofstream samples_csv(out_dir / "samples.csv");
  samples_csv << "mode,seq,commit_us,sent_us,sent_ms,arrived_us,arrived_ms\n";
  std::vector<ModeRun> runs;
  const bool interleave_bare = has("bare") && has("notify");
  if (interleave_bare) {
    // Measured during the notify commands: reported after them.
    std::erase(modes, "bare");
    modes.push_back("bare");
  }
  std::vector<double> bare_ms;
  for (const std::string& m : modes) {
    if (m == "bare") {
      if (!interleave_bare) {
        NotifyRound round(setup.writer_dsn, setup.robot_dsn(robot + 1), robot + 1, *setup.signer);
        for (int i = 0; i < count; ++i) {
          bare_ms.push_back(round.measure_one());
          std::this_thread::sleep_for(kAckLookPeriod);
        }
      }
      ModeRun run{
          "bare",  "bare libpq: COMMIT on one connection, NOTIFY wakes a second, which fetches",
          bare_ms, {},
          {},      {}};
      for (std::size_t i = 0; i < run.latency_ms.size(); ++i) {
        samples_csv << "bare," << i + 1 << ",,,,," << fixed(run.latency_ms[i], 3) << "\n";
      }
      run.stats = summarize(run.latency_ms);
      spdlog::info("bare: {} rounds{}", run.latency_ms.size(),
                   interleave_bare ? ", interleaved with the notify commands" : "");
      runs.push_back(std::move(run));
    } else {
      runs.push_back(run_robot_mode(setup, m == "notify", count, robot, work, samples_csv,
                                    m == "notify" && interleave_bare ? &bare_ms : nullptr));
    }
  }
  std::vector<std::string> header = {"mode", "to", "n", "p50_ms", "p90_ms", "p99_ms", "max_ms"};
  std::vector<std::vector<std::string>> table;
  auto add_row = [&table](const std::string& mode, const std::string& to, const SummaryStats& st) {
    table.push_back({mode, to, std::to_string(st.count), fixed(st.median, 3), fixed(st.p90, 3),
                     fixed(st.p99, 3), fixed(st.max, 3)});
  };
  for (const ModeRun& r : runs) {
    if (r.mode == "bare") {
      add_row(r.mode, "row fetched", r.stats);
    } else {
      add_row(r.mode, "frame sent", r.sent_stats);
      add_row(r.mode, "frame at adapter", r.stats);
    }
  }
  std::cout << "commit-to-CAN latency, from the writer's COMMIT returning: to relay-lower having "
               "written the frame with the new wheel target (sent), and to that frame arriving "
               "at the USB-CAN adapter; bare: to the listener holding the row\n";
  for (const ModeRun& r : runs) std::cout << "  " << r.mode << ": " << r.description << "\n";
  print_rows(std::cout, header, table, OutputFormat::kTable);
  {
    std::ofstream summary(out_dir / "summary.csv");
    print_rows(summary, header, table, OutputFormat::kCsv);
  }
  const ModeRun* notify = nullptr;
  const ModeRun* bare = nullptr;
  for (const ModeRun& r : runs) {
    if (r.mode == "notify") notify = &r;
    if (r.mode == "bare") bare = &r;
  }
  if (notify != nullptr) {
    const SummaryStats& st = notify->sent_stats;
    std::cout << "notify, frame leaving relay-lower: p50 " << fixed(st.median, 3)
              << " ms (target <= 1 ms: " << (st.median <= 1.0 ? "met" : "missed") << "), p99 "
              << fixed(st.p99, 3) << " ms (target <= 5 ms: " << (st.p99 <= 5.0 ? "met" : "missed")
              << ")";
    if (bare != nullptr) {
      const double ratio = st.median / bare->stats.median;
      std::cout << ", " << fixed(ratio, 2) << "x the bare round's p50 of "
                << fixed(bare->stats.median, 3)
                << " ms (target <= 1.5x: " << (ratio <= 1.5 ? "met" : "missed") << ")";
      if (interleave_bare && bare->latency_ms.size() >= 2) {
        // The rounds took turns: even ones on the listener connected before relay-lower.
        std::vector<double> before, after;
        for (std::size_t i = 0; i < bare->latency_ms.size(); ++i) {
          (i % 2 == 0 ? before : after).push_back(bare->latency_ms[i]);
        }
        std::cout << " [bare p50 " << fixed(summarize(before).median, 3)
                  << " ms on the listener connected before relay-lower, "
                  << fixed(summarize(after).median, 3) << " ms on the one after]";
      }
    }
    std::cout << "; at the adapter p50 " << fixed(notify->stats.median, 3) << " ms, p99 "
              << fixed(notify->stats.p99, 3) << " ms; the paper's robot waited up to 100 ms\n";
  }

  std::vector<report::Bar> bars;
  for (const ModeRun& r : runs) {
    report::write_histogram(out_dir / ("latency-" + r.mode + ".png"), r.latency_ms,
                            {"Commit-to-adapter latency, " + r.description +
                                 " (n=" + std::to_string(r.stats.count) + ")",
                             "milliseconds", 50, 1000, 500});
    if (r.mode != "bare") {
      bars.push_back({r.mode + " sent p50", r.sent_stats.median, 0.0});
      bars.push_back({r.mode + " sent p99", r.sent_stats.p99, 0.0});
    }
    const std::string at = r.mode == "bare" ? " fetched" : " at adapter";
    bars.push_back({r.mode + at + " p50", r.stats.median, 0.0});
    bars.push_back({r.mode + at + " p99", r.stats.p99, 0.0});
  }
  report::write_bar_chart(out_dir / "latency.png", bars,
                          {"Commit-to-CAN latency, median and 99th percentile of " +
                               std::to_string(count) + " commands",
                           "milliseconds", true});
  std::cout << "wrote " << (out_dir / "summary.csv").string() << ", "
            << (out_dir / "samples.csv").string() << ", latency-*.png and latency.png in "
            << out_dir.string() << "\n";
  return cli::kExitOk;
}

}  // namespace relay::dbcli
