// relay-host: the host computer. Laser scans and camera frames in; command rows and sensor rows
// out, through the outbox, into PostgreSQL.
#include <malloc.h>
#include <spdlog/spdlog.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "relay/bench/perception_bench.hpp"
#include "relay/cli/cli.hpp"
#include "relay/cli/input_file.hpp"
#include "relay/cli/shutdown_trigger.hpp"
#include "relay/db/dsn.hpp"
#include "relay/db/tls_policy.hpp"
#include "relay/host/camera_pipeline.hpp"
#include "relay/host/host_config.hpp"
#include "relay/host/host_daemon.hpp"
#include "relay/outbox/host_run.hpp"
#include "relay/signing/key_files.hpp"

namespace {

using namespace relay;

constexpr const char* kUsage =
    "usage: relay-host COMMAND [options]\n"
    "  run                 the host daemon: laser + decisions -> command and sensor rows\n"
    "  bench perception    detect/describe/match timings, matching accuracy, pipeline fps\n";

// The signer of signing.key_file; a file that cannot be used is a configuration error (exit 2).
std::shared_ptr<const signing::CommandSigner> load_command_signer(
    const std::optional<std::filesystem::path>& key_file) {
  if (!key_file) {
    spdlog::warn(
        "commands are unsigned (no signing.key_file in the config): robots that require "
        "signatures, relay-lower's default, reject every one of them");
    return nullptr;
  }
  try {
    return std::make_shared<const signing::CommandSigner>(signing::load_signer(*key_file));
  } catch (const std::exception& e) {
    throw cli::UsageError(std::string("config key \"signing.key_file\": ") + e.what());
  }
}

// The first session, before anything is read from the laser: an unreachable database is waited
// for (a host may boot before it), for as long as it takes or, in a run of --duration-s, for that
// long (then exit 1); a setup that cannot work is not retried: a TLS or DSN mistake is exit 2,
// a server that refuses this login exit 1.
db::Connection connect_at_start(const std::string& dsn, const db::SessionOptions& session,
                                std::optional<std::chrono::steady_clock::time_point> give_up_at) {
  auto delay = std::chrono::milliseconds(200);
  for (int attempt = 1;; ++attempt) {
    try {
      return db::Connection(dsn, session);
    } catch (const db::ConnectionError& e) {
      switch (db::classify_connect_failure(e.what())) {
        case db::ConnectFailure::kConfiguration:
          throw cli::UsageError(db::one_line(e.what()));
        case db::ConnectFailure::kRefused:
          throw std::runtime_error(db::one_line(e.what()));
        case db::ConnectFailure::kTransient:
          if (give_up_at && std::chrono::steady_clock::now() + delay >= *give_up_at) {
            throw std::runtime_error("no database within the run's --duration-s: " +
                                     db::one_line(e.what()));
          }
          spdlog::warn("database not reachable yet (attempt {}): {}", attempt, e.what());
          break;
      }
    }
    std::this_thread::sleep_for(delay);
    delay = std::min(delay * 2, std::chrono::milliseconds(2000));
  }
}

int run_daemon(const std::vector<std::string>& args) {
  namespace po = cli::po;
  po::options_description options("relay-host run [options]");
  options.add_options()("config", po::value<std::string>(), "JSON configuration file")(
      "db", po::value<std::string>(), "libpq DSN (default $RELAY_DB, then the embedded cluster)")(
      "robot-id", po::value<int>(), "robot id (overrides the config)")(
      "laser", po::value<std::string>(), "laser address HOST:PORT (overrides the config)")(
      "policy", po::value<std::string>(), "paper or corridor (overrides the config)")(
      "duration-s", po::value<double>(),
      "stop after this many seconds; exit 1 if no laser scan came in that time")(
      "camera", po::value<std::string>(),
      "camera: synth, a video file, an image pattern or /dev/videoN (overrides the config)")(
      "summary-json", po::value<std::string>(), "write the final counters as JSON here");
  const std::optional<po::variables_map> parsed = cli::parse_command(options, args);
  if (!parsed) return cli::kExitOk;
  const po::variables_map& vm = *parsed;
  if (vm.count("summary-json")) {
    cli::check_output_file(vm["summary-json"].as<std::string>(), "--summary-json");
  }
  if (vm.count("duration-s")) {
    const double d = vm["duration-s"].as<double>();
    // NaN or a huge value would overflow the timer's duration.
    if (!std::isfinite(d) || d < 0.0 || d > 1e9) {
      throw cli::UsageError("--duration-s: " + std::to_string(d) + " is not in 0..1e9 seconds");
    }
  }
  host::HostConfig config = vm.count("config")
                                ? host::load_host_config(vm["config"].as<std::string>())
                                : host::HostConfig{};
  if (vm.count("db")) config.db = vm["db"].as<std::string>();
  if (vm.count("robot-id")) config.daemon.robot_id = vm["robot-id"].as<int>();
  if (vm.count("laser")) {
    const std::string laser = vm["laser"].as<std::string>();
    const auto colon = laser.rfind(':');
    int port = 0;
    try {
      port = colon == std::string::npos ? 0 : std::stoi(laser.substr(colon + 1));
    } catch (const std::exception&) {
      port = 0;
    }
    if (colon == std::string::npos || port < 1 || port > 65535) {
      throw cli::UsageError("--laser: \"" + laser + "\" is not HOST:PORT");
    }
    config.daemon.laser.address = laser.substr(0, colon);
    config.daemon.laser.port = static_cast<std::uint16_t>(port);
  }
  if (vm.count("policy")) {
    const std::string p = vm["policy"].as<std::string>();
    if (p == "paper") {
      config.daemon.policy = decision::PolicyKind::kPaper;
    } else if (p == "corridor") {
      config.daemon.policy = decision::PolicyKind::kCorridor;
    } else {
      throw cli::UsageError("--policy: \"" + p + "\" is not paper or corridor");
    }
  }
  if (vm.count("camera")) config.camera.source = vm["camera"].as<std::string>();
  host::check_host_config(config);
  config.daemon.commands.robot_id = config.daemon.robot_id;
  config.outbox.signer = load_command_signer(config.signing_key_file);
  config.outbox.dsn = db::resolve_dsn(config.db, db::LoginKind::kHost);
  if (const std::optional<std::string> problem = db::tls_configuration_problem(config.outbox.dsn)) {
    throw cli::UsageError("database: " + *problem);
  }
  config.session.application_name = "relay-host robot " + std::to_string(config.daemon.robot_id);
  config.outbox.session = config.session;

  std::int64_t last_frame_seq = 0;
  {
    // A relay_writer login is enough for everything here. The run's scan seqs start after every
    // one an earlier run stored or assigned; command seqs are the database's to assign.
    std::optional<std::chrono::steady_clock::time_point> give_up_at;
    if (vm.count("duration-s")) {
      give_up_at = std::chrono::steady_clock::now() +
                   std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                       std::chrono::duration<double>(vm["duration-s"].as<double>()));
    }
    db::Connection conn = connect_at_start(config.outbox.dsn, config.session, give_up_at);
    config.outbox.run = outbox::start_host_run(conn, config.daemon.robot_id);
    config.daemon.first_scan_seq = config.outbox.run->first_scan_seq;
    last_frame_seq = conn.exec(
                             "SELECT coalesce(max(frame_seq), 0) FROM detections "
                             "WHERE robot_id = $1",
                             db::Params().add(config.daemon.robot_id))
                         .int64(0, 0);
  }

  outbox::Outbox outbox(config.outbox);
  outbox.start();
  boost::asio::io_context io;
  host::HostDaemon daemon(io, config.daemon, outbox);
  std::unique_ptr<host::CameraPipeline> camera;
  if (!config.camera.source.empty()) {
    camera = std::make_unique<host::CameraPipeline>(config.camera, config.daemon.robot_id,
                                                    last_frame_seq, outbox);
    daemon.set_decision_filter([&camera](const decision::Decision& obstacle) {
      const fusion::ApproachDecision d = camera->fuse(obstacle);
      return host::FusedDecision{d.decision, d.text};
    });
    camera->start();
  }
  daemon.start();
  spdlog::info("robot {}: host run {}, scan seq from {}, laser {}:{}, policy {}, commands {}",
               config.daemon.robot_id, config.outbox.run->run_id, config.daemon.first_scan_seq,
               config.daemon.laser.address, config.daemon.laser.port,
               config.daemon.policy == decision::PolicyKind::kPaper ? "paper" : "corridor",
               config.outbox.signer ? "signed with key " + config.outbox.signer->key_id()
                                    : std::string("unsigned"));

  boost::asio::steady_timer progress(io);
  const cli::ShutdownTrigger trigger(
      io, vm.count("duration-s") ? std::optional(vm["duration-s"].as<double>()) : std::nullopt,
      [&] {
        daemon.stop();
        progress.cancel();
        io.stop();
      });
  std::function<void()> report = [&] {
    progress.expires_after(std::chrono::seconds(5));
    progress.async_wait([&](const boost::system::error_code& ec) {
      if (ec) return;
      const auto c = outbox.counters();
      spdlog::info("scans {}, commands {}, stored scans {}, detections {}, queued {}",
                   daemon.counters().scans, daemon.commands().issued(), c.scans_written,
                   c.detections_written, c.queued);
      report();
    });
  };
  report();
  io.run();
  if (camera) camera->stop();
  outbox.stop(std::chrono::milliseconds(5000));

  const outbox::OutboxCounters oc = outbox.counters();
  nlohmann::json summary = {
      {"host_run", config.outbox.run->run_id},
      {"signed", config.outbox.signer != nullptr},
      {"scans", daemon.counters().scans},
      {"laser_errors", daemon.counters().laser_errors},
      {"commands_issued", daemon.commands().issued()},
      {"commands_by_rule", daemon.commands().by_rule()},
      {"outbox",
       {{"commands_written", oc.commands_written},
        {"scans_written", oc.scans_written},
        {"points_written", oc.points_written},
        {"detections_written", oc.detections_written},
        {"dropped_scans", oc.dropped_scans},
        {"dropped_commands", oc.dropped_commands},
        {"rejected_rows", oc.rejected_rows},
        {"duplicates_skipped", oc.duplicates_skipped},
        {"not_written", oc.queued},
        {"run_stopped", oc.run_stopped}}},
  };
  if (camera) {
    const host::CameraCounters cc = camera->counters();
    summary["camera"] = {{"frames", cc.frames},
                         {"recognized", cc.recognized},
                         {"fps", cc.fps},
                         {"target_decisions", cc.target_decisions}};
  }
  std::cout << "relay-host: " << summary.dump() << "\n";
  if (vm.count("summary-json")) {
    const std::string file = vm["summary-json"].as<std::string>();
    std::ofstream out(file);
    out << summary.dump(2);
    if (!out) throw std::runtime_error("--summary-json " + file + ": cannot be written");
  }
  // A bounded run (a demo, a test, a lab step) that never got a scan did not do its job, which
  // its caller must see; one that got scans and then lost the laser did, and reports the loss
  // in laser_errors. A run ended by a signal is a service stopping: it exits 0 either way.
  if (vm.count("duration-s") && daemon.counters().scans == 0) {
    throw std::runtime_error(
        "laser " + config.daemon.laser.address + ":" + std::to_string(config.daemon.laser.port) +
        " sent no scan during the run (" + std::to_string(daemon.counters().laser_errors) +
        " laser errors): it was never reachable");
  }
  return cli::kExitOk;
}

// glibc hands freed memory back to the kernel (heap trimming, and munmap of every block above the
// mmap threshold), and on these virtual machines faulting it in again costs more than the work: a
// reference run spent 7.5 s instead of 0.4 s in the kernel until it stopped returning memory. A
// process-wide setting, so it is this executable's to make, once before the benchmark starts:
// every method runs under the same one, and the benchmark prints it and writes it to every CSV.
std::string apply_malloc_mode(const std::string& mode) {
  if (mode == "default") return "glibc default (trim and mmap thresholds dynamic)";
  // 32 MiB is glibc's ceiling for M_MMAP_THRESHOLD on 64-bit; frames and pyramids stay below it.
  constexpr int kMmapThreshold = 32 * 1024 * 1024;
  constexpr int kTrimThreshold = 1024 * 1024 * 1024;
  if (mallopt(M_MMAP_THRESHOLD, kMmapThreshold) != 1 ||
      mallopt(M_TRIM_THRESHOLD, kTrimThreshold) != 1) {
    // An allocator other than glibc's (a sanitizer's, or one preloaded) takes no mallopt: the
    // run still measures, under that allocator's own behaviour, and says so in every CSV.
    spdlog::warn("bench perception: the allocator refused mallopt; running with its defaults");
    return "refused: the allocator takes no mallopt (its own defaults)";
  }
  return "keep: mallopt M_MMAP_THRESHOLD=32MiB M_TRIM_THRESHOLD=1GiB";
}

int bench_perception(const std::vector<std::string>& args) {
  const std::optional<bench::PerceptionBenchOptions> options =
      bench::parse_perception_bench_options(args);
  if (!options) return cli::kExitOk;
  return bench::run_perception_bench(*options, apply_malloc_mode(options->malloc_mode));
}

int dispatch(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) throw cli::UsageError("no command given (relay-host --help)");
  if (args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::cout << kUsage;
    return cli::kExitOk;
  }
  if (args[0] == "run") return run_daemon({args.begin() + 1, args.end()});
  if (args[0] == "bench") {
    if (args.size() < 2 || args[1] != "perception") {
      throw cli::UsageError("bench: the benchmark is \"bench perception\"");
    }
    return bench_perception({args.begin() + 2, args.end()});
  }
  throw cli::UsageError("unknown command \"" + args[0] + "\" (relay-host --help)");
}

}  // namespace

int main(int argc, char** argv) {
  return relay::cli::run_main("relay-host", [&] { return dispatch(argc, argv); });
}
