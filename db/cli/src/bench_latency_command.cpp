// relay-db bench latency: commit-to-CAN latency of the whole robot side. The benchmark issues
// signed command rows as the host does, as a host login, relay-lower (started here, as the
// robot's login, trusting the benchmark's key) picks them up by NOTIFY or by its 100 ms poll,
// and relay-sim-drive (started here, the USB-CAN adapter on a pseudo-terminal) stamps each CAN
// frame as it arrives. Beside it, the bare libpq round that is the floor; with --backlog, a stop
// behind a backlog (bench_backlog.cpp). With --lab DIR, the same modes run a second time across
// a lab of deploy/lab: the writer in the lab's host namespace, relay-lower (and the simulated
// adapter) in its robot namespace, both on TLS with verify-full, and the two runs side by side.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <sstream>
#include <thread>

#include "fixed_text.hpp"
#include "relay/cli/child_process.hpp"
#include "relay/cli/cli.hpp"
#include "relay/cli/strict_json.hpp"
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
#include "relay/signing/key_files.hpp"
#include "relay/summary_stats.hpp"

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
  // With --lab: "unix" or "tls-lab", the CSV's first column and a suffix of the daemons' files;
  // empty without --lab (the files and CSV as they always were).
  std::string network;
  std::vector<std::string> rig_wrapper;  // ip netns exec ROBOT_NS: the daemons on the robot
  std::string listener_netns;            // the bare rounds' listener: on the robot too
  // Called once relay-lower is up in a robot mode (the lab reports its sessions' TLS here).
  std::function<void(std::int32_t robot)> on_rig_up;
};

std::string csv_prefix(const BenchSetup& setup) {
  return setup.network.empty() ? "" : setup.network + ",";
}

std::string file_suffix(const BenchSetup& setup) {
  return setup.network.empty() || setup.network == "unix" ? "" : "-" + setup.network;
}

// "notify", or "tls-lab notify" in a run beside another.
std::string label(const BenchSetup& setup, const std::string& mode) {
  return setup.network.empty() ? mode : setup.network + " " + mode;
}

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
    bare_before.emplace(setup.writer_dsn, setup.robot_dsn(robot + 1), robot + 1, *setup.signer,
                        kProbeTtl, setup.listener_netns);
  }
  const std::string mode_name = notify ? "notify" : "poll";
  const std::string mode = label(setup, mode_name);
  RobotRig rig({setup.lower_bin, setup.sim_bin, work, mode_name + file_suffix(setup), robot,
                setup.robot_dsn(robot), setup.public_key, notify, setup.rig_wrapper});
  if (setup.on_rig_up) setup.on_rig_up(robot);

  std::optional<NotifyRound> bare_after;
  if (bare_ms != nullptr) {
    bare_after.emplace(setup.writer_dsn, setup.robot_dsn(robot + 2), robot + 2, *setup.signer,
                       kProbeTtl, setup.listener_netns);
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
  ModeRun run{mode_name,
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
    samples_csv << csv_prefix(setup) << mode_name << "," << probes[i].seq << ","
                << probes[i].commit_us << "," << sent_us.at(probes[i].seq) << ","
                << fixed(sent_ms, 3) << "," << arrived_us << "," << fixed(ms, 3) << "\n";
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

// What the benchmark needs of a lab of deploy/lab, from its lab.json.
struct Lab {
  fs::path dir;
  std::string name;
  std::string host_ns, robot_ns;  // the writer runs in the first, the daemons in the second
  std::string host_addr, robot_addr;
  std::string owner_dsn;  // the superuser on the cluster's Unix socket: reads pg_stat_ssl
  std::string host_dsn;
  std::map<std::int32_t, std::string> robot_dsn;  // dsn.robot_<id>
};

// Every problem with the lab is one line and exit 2: a missing or unreadable lab.json, one that
// lacks a login the run needs, namespaces that are gone.
Lab read_lab(const fs::path& dir, const std::vector<std::int32_t>& robots) {
  const fs::path file = dir / "lab.json";
  std::ifstream in(file);
  if (!in) {
    throw cli::UsageError("--lab: cannot read " + file.string() +
                          " (a directory made by deploy/lab up)");
  }
  Lab lab;
  std::string key;
  auto text = [&key](const nlohmann::json& j, const char* a, const char* b) {
    key = std::string(a) + "." + b;
    return j.at(a).at(b).get<std::string>();
  };
  try {
    std::ostringstream content;
    content << in.rdbuf();
    // Strict: a key given twice (which nlohmann would silently resolve) is refused too.
    const nlohmann::json j = cli::parse_strict_json(content.str(), "--lab: " + file.string());
    key = "dir";
    lab.dir = j.at("dir").get<std::string>();
    key = "name";
    lab.name = j.at("name").get<std::string>();
    lab.host_ns = text(j, "netns", "host");
    lab.robot_ns = text(j, "netns", "robot");
    lab.host_addr = text(j, "addr", "host");
    lab.robot_addr = text(j, "addr", "robot");
    lab.owner_dsn = text(j, "dsn", "owner");
    lab.host_dsn = text(j, "dsn", "host");
    for (const std::int32_t id : robots) {
      const std::string k = "robot_" + std::to_string(id);
      if (!j.at("dsn").contains(k)) {
        std::string ids;
        for (const std::int32_t r : robots) ids += " " + std::to_string(r);
        throw cli::UsageError(
            "--lab: " + file.string() + " has no login for robot " + std::to_string(id) + " (dsn." +
            k + "): bring the lab up with the benchmark's robots, deploy/lab up" + ids);
      }
      lab.robot_dsn[id] = text(j, "dsn", k.c_str());
    }
  } catch (const cli::UsageError&) {
    throw;
  } catch (const nlohmann::json::exception& e) {
    throw cli::UsageError("--lab: " + file.string() + " has no usable \"" + key +
                          "\": " + db::one_line(e.what()));
  }
  for (const std::string& ns : {lab.host_ns, lab.robot_ns}) {
    if (!fs::exists("/run/netns/" + ns)) {
      throw cli::UsageError("--lab: network namespace " + ns + " of lab " + lab.name +
                            " does not exist (is the lab up? deploy/lab status " + lab.name + ")");
    }
  }
  return lab;
}

// `ip`, which places the daemons in the robot's namespace.
fs::path find_ip() {
  std::vector<std::string> dirs;
  if (const char* path = std::getenv("PATH")) dirs = cli::split_list(path, ':');
  for (const char* d : {"/usr/sbin", "/sbin", "/usr/bin", "/bin"}) dirs.emplace_back(d);
  for (const std::string& dir : dirs) {
    if (is_executable(fs::path(dir) / "ip")) return fs::path(dir) / "ip";
  }
  throw cli::UsageError("--lab: ip (iproute2) not found");
}

// Runs `f` on a thread of its own that has joined network namespace `ns` first, and waits for
// it: every connection `f` opens, and every thread and process it starts, is on that machine,
// while this thread (and the rest of the process) stays where it was.
template <class F>
auto in_network_namespace(const std::string& ns, F&& f) -> decltype(f()) {
  std::optional<decltype(f())> result;
  std::exception_ptr error;
  std::thread t([&] {
    try {
      enter_network_namespace(ns);
      result.emplace(f());
    } catch (...) {
      error = std::current_exception();
    }
  });
  t.join();
  if (error) std::rethrow_exception(error);
  return std::move(*result);
}

// "server 15 via Unix socket /x as relay_host_login, synchronous_commit=on"; throws when the
// database is not migrated.
std::string describe_server(db::Connection& check) {
  if (check.exec("SELECT to_regclass('public.command_sequences') IS NOT NULL").text(0, 0) != "t") {
    throw std::runtime_error(
        "the database has no command_sequences table: run relay-db migrate first");
  }
  const std::string host =
      check.host().starts_with("/") ? "Unix socket " + check.host() : "TCP " + check.host();
  return "server " + std::to_string(check.server_version() / 10000) + " via " + host + " as " +
         check.user() +
         ", synchronous_commit=" + std::string(check.exec("SHOW synchronous_commit").text(0, 0));
}

// relay-lower's sessions as the server sees them (pg_stat_ssl, read as the lab's superuser):
// "TLSv1.3, cipher TLS_AES_256_GCM_SHA384 (2 sessions of relay_robot_9000_login from
// 10.213.1.3)".
std::string robot_session_tls(const Lab& lab, std::int32_t robot) {
  db::Connection owner(lab.owner_dsn);
  db::Result r = owner.exec(
      "SELECT CASE WHEN s.ssl THEN s.version || ', cipher ' || s.cipher || ', ' || s.bits || "
      "' bits' ELSE 'NOT TLS' END, count(*), string_agg(DISTINCT host(a.client_addr), ',') "
      "FROM pg_stat_activity a JOIN pg_stat_ssl s USING (pid) WHERE a.usename = $1 "
      "GROUP BY 1 ORDER BY 1",
      db::Params().add(robot_login(robot)));
  if (r.rows() == 0) return "no session of " + robot_login(robot) + " found in pg_stat_ssl";
  std::string line;
  for (int i = 0; i < r.rows(); ++i) {
    if (!line.empty()) line += "; ";
    line += std::string(r.text(i, 0)) + " (" + std::string(r.text(i, 1)) + " session(s) of " +
            robot_login(robot) + " from " + std::string(r.text(i, 2)) + ")";
  }
  return line;
}

// The modes, in the order given (a bare mode interleaved with notify already moved last),
// against one database.
std::vector<ModeRun> run_modes(const BenchSetup& setup, const std::vector<std::string>& modes,
                               bool interleave_bare, int count, std::int32_t robot,
                               const fs::path& work, std::ostream& samples_csv) {
  std::vector<ModeRun> runs;
  std::vector<double> bare_ms;
  for (const std::string& m : modes) {
    if (m == "bare") {
      if (!interleave_bare) {
        NotifyRound round(setup.writer_dsn, setup.robot_dsn(robot + 1), robot + 1, *setup.signer,
                          kProbeTtl, setup.listener_netns);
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
        samples_csv << csv_prefix(setup) << "bare," << i + 1 << ",,,,,"
                    << fixed(run.latency_ms[i], 3) << "\n";
      }
      run.stats = summarize(run.latency_ms);
      spdlog::info("{}: {} rounds{}", label(setup, "bare"), run.latency_ms.size(),
                   interleave_bare ? ", interleaved with the notify commands" : "");
      runs.push_back(std::move(run));
    } else {
      runs.push_back(run_robot_mode(setup, m == "notify", count, robot, work, samples_csv,
                                    m == "notify" && interleave_bare ? &bare_ms : nullptr));
    }
  }
  return runs;
}

const ModeRun* find_run(const std::vector<ModeRun>& runs, const std::string& mode) {
  for (const ModeRun& r : runs) {
    if (r.mode == mode) return &r;
  }
  return nullptr;
}

// The notify line: frame leaving relay-lower against its targets and the bare round.
void print_notify_line(const std::vector<ModeRun>& runs, bool interleave_bare,
                       const std::string& prefix) {
  const ModeRun* notify = find_run(runs, "notify");
  const ModeRun* bare = find_run(runs, "bare");
  if (notify == nullptr) return;
  const SummaryStats& st = notify->sent_stats;
  std::cout << prefix << "notify, frame leaving relay-lower: p50 " << fixed(st.median, 3)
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

// Each measured figure of a run: (mode, to, stats).
struct Figure {
  std::string mode, to;
  const SummaryStats* stats;
};

std::vector<Figure> figures(const std::vector<ModeRun>& runs) {
  std::vector<Figure> out;
  for (const ModeRun& r : runs) {
    if (r.mode == "bare") {
      out.push_back({r.mode, "row fetched", &r.stats});
    } else {
      out.push_back({r.mode, "frame sent", &r.sent_stats});
      out.push_back({r.mode, "frame at adapter", &r.stats});
    }
  }
  return out;
}

std::string pass(bool ok) {
  return ok ? "PASS" : "FAIL";
}

// Over TLS against the same run on the Unix socket: the issue's targets for the frame leaving
// relay-lower woken by NOTIFY. Benchmark figures, printed, never an exit status.
void print_lab_comparison(const std::vector<ModeRun>& unix_runs,
                          const std::vector<ModeRun>& lab_runs) {
  std::cout << "tls-lab against unix, p50 (and p99), tls-lab / unix:\n";
  const std::vector<Figure> u = figures(unix_runs);
  const std::vector<Figure> t = figures(lab_runs);
  for (std::size_t i = 0; i < u.size() && i < t.size(); ++i) {
    std::cout << "  " << t[i].mode << ", " << t[i].to << ": p50 " << fixed(t[i].stats->median, 3)
              << " ms vs " << fixed(u[i].stats->median, 3) << " ms, "
              << fixed(t[i].stats->median / u[i].stats->median, 2) << "x; p99 "
              << fixed(t[i].stats->p99, 3) << " ms vs " << fixed(u[i].stats->p99, 3) << " ms, "
              << fixed(t[i].stats->p99 / u[i].stats->p99, 2) << "x\n";
  }
  const ModeRun* tn = find_run(lab_runs, "notify");
  const ModeRun* un = find_run(unix_runs, "notify");
  if (tn == nullptr || un == nullptr) {
    std::cout << "targets over TLS: not measured (they are the notify mode's)\n";
    return;
  }
  const SummaryStats& ts = tn->sent_stats;
  const double ratio = ts.median / un->sent_stats.median;
  std::cout << "target tls-lab notify p50 <= 1 ms (frame leaving relay-lower): "
            << pass(ts.median <= 1.0) << " (" << fixed(ts.median, 3) << " ms)\n"
            << "target tls-lab notify p99 <= 5 ms (frame leaving relay-lower): "
            << pass(ts.p99 <= 5.0) << " (" << fixed(ts.p99, 3) << " ms)\n"
            << "target tls-lab notify p50 <= 2x the unix p50 of this run: " << pass(ratio <= 2.0)
            << " (" << fixed(ratio, 2) << "x: " << fixed(ts.median, 3) << " ms vs "
            << fixed(un->sent_stats.median, 3) << " ms)\n";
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
      "lab", po::value<std::string>(),
      "also run the modes across the lab in DIR (deploy/lab up; its lab.json): the writer in "
      "the lab's host namespace, relay-lower in its robot namespace, TLS with verify-full; "
      "after the run on --db, and compared with it (needs root)")(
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
  if (backlog > 0 && vm.count("lab")) {
    throw cli::UsageError("--lab runs the modes: leave out --backlog");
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
  auto has = [&modes](const char* m) {
    return std::find(modes.begin(), modes.end(), m) != modes.end();
  };
  std::vector<std::int32_t> robots;
  if (needs_robot) robots.push_back(robot);
  if (has("bare")) robots.push_back(robot + 1);
  if (has("bare") && has("notify")) robots.push_back(robot + 2);  // the second bare listener
  // The lab is checked before anything runs: a bad one is one line, exit 2.
  std::optional<Lab> lab;
  fs::path ip_bin;
  if (vm.count("lab")) {
    lab = read_lab(vm["lab"].as<std::string>(), robots);
    if (::geteuid() != 0) throw cli::UsageError("--lab needs root (network namespaces)");
    ip_bin = find_ip();
  }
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
  check_logins(setup, robots);
  {
    db::Connection check(setup.writer_dsn);
    std::cout << "latency benchmark: "
              << (backlog > 0 ? std::to_string(count) + " rounds of a backlog of " +
                                    std::to_string(backlog) + " rows"
                              : std::to_string(count) + " commands per mode")
              << ", " << describe_server(check) << "\n";
  }
  // The lab's side of the run: the same key, binaries and modes; its own logins, the writer on
  // the host machine, the daemons and the bare rounds' listeners on the robot.
  BenchSetup lab_setup = setup;
  std::string robot_tls;
  if (lab) {
    setup.network = "unix";
    lab_setup.network = "tls-lab";
    lab_setup.writer_dsn = lab->host_dsn;
    lab_setup.robot_dsn = [dsns = lab->robot_dsn](std::int32_t id) { return dsns.at(id); };
    lab_setup.rig_wrapper = {ip_bin.string(), "netns", "exec", lab->robot_ns};
    lab_setup.listener_netns = lab->robot_ns;
    lab_setup.on_rig_up = [&robot_tls, &lab](std::int32_t id) {
      if (robot_tls.empty()) robot_tls = robot_session_tls(*lab, id);
    };
    // The robot logins from the robot's machine, where relay-lower and the bare listeners
    // connect from, so that the server never sees them from anywhere else.
    in_network_namespace(lab->robot_ns, [&] {
      for (const std::int32_t id : robots) {
        try {
          db::Connection c(lab_setup.robot_dsn(id));
        } catch (const std::exception& e) {
          throw std::runtime_error(db::one_line(e.what()) + " (robot " + std::to_string(id) +
                                   "'s login of lab " + lab->name + ")");
        }
      }
      return 0;
    });
    const std::string line = in_network_namespace(lab->host_ns, [&] {
      db::Connection check(lab_setup.writer_dsn);
      const std::string tls = check.tls_protocol().empty()
                                  ? "NOT TLS"
                                  : check.tls_protocol() + ", cipher " + check.tls_cipher();
      return "across lab " + lab->name + " (writer on " + lab->host_ns + ", relay-lower on " +
             lab->robot_ns + " at " + lab->robot_addr + "): " + describe_server(check) +
             "\ntls-lab writer session: " + tls + " (" + check.user() + " from " + lab->host_addr +
             ", PQsslAttribute)";
    });
    std::cout << line << "\n";
  }
  setup.public_key = bench_key(out_dir / "keys", setup.signer);
  lab_setup.public_key = setup.public_key;
  lab_setup.signer = setup.signer;

  if (backlog > 0) {
    BacklogOptions o;
    o.backlog = backlog;
    o.rounds = count;
    o.writer_dsn = setup.writer_dsn;
    o.signer = &*setup.signer;
    o.rig = {setup.lower_bin,        setup.sim_bin,    work, "backlog", robot,
             setup.robot_dsn(robot), setup.public_key, true, {}};
    o.out_dir = out_dir;
    run_backlog_bench(o);
    return cli::kExitOk;
  }

  std::ofstream samples_csv(out_dir / "samples.csv");
  samples_csv << (lab ? "network," : "")
              << "mode,seq,commit_us,sent_us,sent_ms,arrived_us,arrived_ms\n";
  const bool interleave_bare = has("bare") && has("notify");
  if (interleave_bare) {
    // Measured during the notify commands: reported after them.
    std::erase(modes, "bare");
    modes.push_back("bare");
  }
  const std::vector<ModeRun> runs =
      run_modes(setup, modes, interleave_bare, count, robot, work, samples_csv);
  std::vector<ModeRun> lab_runs;
  if (lab) {
    lab_runs = in_network_namespace(lab->host_ns, [&] {
      return run_modes(lab_setup, modes, interleave_bare, count, robot, work, samples_csv);
    });
  }

  std::vector<std::string> header = {"mode", "to", "n", "p50_ms", "p90_ms", "p99_ms", "max_ms"};
  if (lab) {
    header.insert(header.begin(), "network");
    header.push_back("p50_vs_unix");
  }
  std::vector<std::vector<std::string>> table;
  auto add_rows = [&table, &lab](const std::string& network, const std::vector<Figure>& fs,
                                 const std::vector<Figure>* unix_fs) {
    for (std::size_t i = 0; i < fs.size(); ++i) {
      const SummaryStats& st = *fs[i].stats;
      std::vector<std::string> row = {
          fs[i].mode,       fs[i].to,         std::to_string(st.count), fixed(st.median, 3),
          fixed(st.p90, 3), fixed(st.p99, 3), fixed(st.max, 3)};
      if (lab) {
        row.insert(row.begin(), network);
        row.push_back(unix_fs == nullptr ? "1.00"
                                         : fixed(st.median / (*unix_fs)[i].stats->median, 2));
      }
      table.push_back(std::move(row));
    }
  };
  const std::vector<Figure> unix_figures = figures(runs);
  add_rows("unix", unix_figures, nullptr);
  if (lab) add_rows("tls-lab", figures(lab_runs), &unix_figures);
  std::cout << "commit-to-CAN latency, from the writer's COMMIT returning: to relay-lower having "
               "written the frame with the new wheel target (sent), and to that frame arriving "
               "at the USB-CAN adapter; bare: to the listener holding the row\n";
  for (const ModeRun& r : runs) std::cout << "  " << r.mode << ": " << r.description << "\n";
  if (lab) {
    std::cout << "  unix: on --db (the embedded cluster's Unix socket by default); tls-lab: "
                 "across the lab, TCP and TLS with verify-full between three namespaces\n";
  }
  print_rows(std::cout, header, table, OutputFormat::kTable);
  {
    std::ofstream summary(out_dir / "summary.csv");
    print_rows(summary, header, table, OutputFormat::kCsv);
  }
  print_notify_line(runs, interleave_bare, lab ? "unix: " : "");
  if (lab) {
    print_notify_line(lab_runs, interleave_bare, "tls-lab: ");
    std::cout << "tls-lab robot session: "
              << (robot_tls.empty() ? "not seen (no robot mode ran)" : robot_tls)
              << " (pg_stat_ssl of relay-lower's backends)\n";
    print_lab_comparison(runs, lab_runs);
  }

  std::vector<report::Bar> bars;
  auto draw = [&bars, &lab, &out_dir](const std::vector<ModeRun>& rs, const std::string& network) {
    const bool over_lab = network == "tls-lab";
    const std::string suffix = over_lab ? "-tls-lab" : "";
    // With --lab the network goes first: long titles are cut at the right edge.
    const std::string where = !lab ? "" : over_lab ? "TLS lab: " : "Unix socket: ";
    const std::string prefix = lab ? network + " " : "";
    for (const ModeRun& r : rs) {
      report::write_histogram(out_dir / ("latency-" + r.mode + suffix + ".png"), r.latency_ms,
                              {where + (lab ? "commit" : "Commit") + "-to-adapter latency, " +
                                   r.description + " (n=" + std::to_string(r.stats.count) + ")",
                               "milliseconds", 50, 1000, 500});
      if (r.mode != "bare") {
        bars.push_back({prefix + r.mode + " sent p50", r.sent_stats.median, 0.0});
        bars.push_back({prefix + r.mode + " sent p99", r.sent_stats.p99, 0.0});
      }
      const std::string at = r.mode == "bare" ? " fetched" : " at adapter";
      bars.push_back({prefix + r.mode + at + " p50", r.stats.median, 0.0});
      bars.push_back({prefix + r.mode + at + " p99", r.stats.p99, 0.0});
    }
  };
  draw(runs, "unix");
  if (lab) draw(lab_runs, "tls-lab");
  report::write_bar_chart(out_dir / "latency.png", bars,
                          {lab ? "Commit-to-CAN latency, p50/p99 of " + std::to_string(count) +
                                     " commands, Unix socket vs TLS lab"
                               : "Commit-to-CAN latency, median and 99th percentile of " +
                                     std::to_string(count) + " commands",
                           "milliseconds", true});
  std::cout << "wrote " << (out_dir / "summary.csv").string() << ", "
            << (out_dir / "samples.csv").string() << ", latency-*.png and latency.png in "
            << out_dir.string() << "\n";
  return cli::kExitOk;
}

}  // namespace relay::dbcli
