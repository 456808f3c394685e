// relay-lower: the robot's daemon. Polls its commands in PostgreSQL, validates and acks every
// row, and drives the four Mecanum wheels through CiA 402 drives on SocketCAN or SLCAN.
#include <spdlog/spdlog.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <iostream>

#include "relay/can/transport_factory.hpp"
#include "relay/canopen/drive_bus.hpp"
#include "relay/cli/cli.hpp"
#include "relay/cli/shutdown_trigger.hpp"
#include "relay/db/dsn.hpp"
#include "relay/db/tls_policy.hpp"
#include "relay/lower/drive_bus_output.hpp"
#include "relay/lower/lower_config.hpp"
#include "relay/lower/lower_daemon.hpp"

namespace {

using namespace relay;

int run(int argc, char** argv) {
  namespace po = cli::po;
  po::options_description options("relay-lower [options]");
  options.add_options()("config", po::value<std::string>(), "JSON configuration file")(
      "db", po::value<std::string>(),
      "libpq DSN (overrides the config; default $RELAY_DB, then "
      "the embedded cluster)")("robot-id", po::value<int>(), "robot id (overrides the config)")(
      "can", po::value<std::string>(), "CAN bus: socketcan:IFACE or slcan:DEVICE[@BITRATE]")(
      "poll-ms", po::value<int>(), "poll period in ms (overrides the config)")(
      "no-notify", "poll only, as the paper does (no LISTEN)")(
      "trusted-key", po::value<std::vector<std::string>>()->composing(),
      "a public key file (KEY_ID.pub) whose signatures the robot obeys, besides "
      "signing.trusted_keys (repeatable)")(
      "no-signatures", "run unsigned commands too (signing.require_signatures false)")(
      "duration-s", po::value<double>(), "stop after this many seconds (demos, tests)");
  const std::optional<po::variables_map> parsed =
      cli::parse_command(options, std::vector<std::string>(argv + 1, argv + argc));
  if (!parsed) return cli::kExitOk;
  const po::variables_map& vm = *parsed;

  lower::LowerConfig config;
  if (vm.count("config")) config = lower::load_lower_config(vm["config"].as<std::string>());
  if (vm.count("db")) config.db = vm["db"].as<std::string>();
  if (vm.count("robot-id")) config.robot_id = vm["robot-id"].as<int>();
  if (vm.count("can")) config.can = vm["can"].as<std::string>();
  if (vm.count("poll-ms")) {
    const int ms = vm["poll-ms"].as<int>();
    if (ms < 1 || ms > 60000) throw cli::UsageError("--poll-ms must be between 1 and 60000");
    config.poll_period = std::chrono::milliseconds(ms);
  }
  if (vm.count("no-notify")) config.notify = false;
  if (vm.count("trusted-key")) {
    for (const std::string& file : vm["trusted-key"].as<std::vector<std::string>>()) {
      config.signing.trusted_keys.emplace_back(file);
    }
  }
  if (vm.count("no-signatures")) config.signing.require_signatures = false;
  lower::SigningPolicy signing = lower::load_signing_policy(config.signing);
  if (!signing.require_signatures) {
    spdlog::warn(
        "signatures are not required (signing.require_signatures false): unsigned command rows "
        "move this robot, so anyone who can write to the database can drive it");
  }

  boost::asio::io_context io;
  std::unique_ptr<can::CanTransport> transport;
  try {
    transport = can::make_transport(config.can, io);
  } catch (const std::invalid_argument& e) {
    throw cli::UsageError(e.what());
  }
  canopen::DriveBusConfig bus_config;
  bus_config.node_ids = config.node_ids;
  bus_config.drive.profile_acceleration_rpm_per_s = config.profile_acceleration_rpm_per_s;
  bus_config.drive.profile_deceleration_rpm_per_s = config.profile_acceleration_rpm_per_s;
  bus_config.drive.heartbeat_consumer_timeout_ms =
      static_cast<std::uint16_t>(config.drive_heartbeat_timeout_ms);
  canopen::DriveBus bus(io, *transport, bus_config);
  lower::DriveBusOutput output(bus);

  lower::LowerDaemonOptions daemon_options;
  daemon_options.robot_id = config.robot_id;
  daemon_options.dsn = db::resolve_dsn(config.db, db::LoginKind::kRobot, config.robot_id);
  daemon_options.poll_period = config.poll_period;
  daemon_options.notify = config.notify;
  daemon_options.db_timeout = config.db_timeout;
  daemon_options.feedback_period = config.feedback_period;
  daemon_options.session = config.session;
  daemon_options.session.application_name = "relay-lower robot " + std::to_string(config.robot_id);
  daemon_options.reply_limit = config.reply_limit;
  if (const std::optional<std::string> problem =
          db::tls_configuration_problem(daemon_options.dsn)) {
    throw cli::UsageError("database: " + *problem);
  }
  lower::LowerDaemon daemon(
      io, daemon_options,
      lower::CommandValidator(config.robot_id, config.limits,
                              mecanum::MecanumKinematics(config.platform), std::move(signing)),
      output);

  auto wheel_of = [&](std::uint8_t node) {
    for (std::size_t i = 0; i < config.node_ids.size(); ++i) {
      if (config.node_ids[i] == node) return static_cast<int>(i) + 1;
    }
    return 0;
  };
  bus.set_feedback_handler([&](std::uint8_t node, const canopen::DriveFeedback& fb) {
    const int wheel = wheel_of(node);
    const auto status = bus.status();
    const double target = wheel > 0 ? status[wheel - 1].target_rpm : 0.0;
    daemon.record_feedback(wheel, fb.actual_rpm, target, fb.statusword, std::nullopt, "");
  });
  bus.set_fault_handler([&](const canopen::DriveFault& fault) {
    spdlog::error("drive {}: {} ({}): all wheels stopped", fault.node_id, to_string(fault.kind),
                  fault.description);
    daemon.record_event("drive_fault", std::string(to_string(fault.kind)) + ": " +
                                           fault.description + ": all wheels stopped");
    daemon.record_feedback(std::max(1, wheel_of(fault.node_id)), 0.0, std::nullopt, std::nullopt,
                           fault.error_code != 0 ? fault.error_code : 0xFFFF,
                           std::string(to_string(fault.kind)) + ": " + fault.description);
  });

  bus.open();  // throws with the transport's reason (e.g. a kernel without SocketCAN)
  spdlog::info("robot {} on {}: bringing up drives {}", config.robot_id, transport->name(),
               fmt::join(config.node_ids, ","));
  bus.bring_up([&](const std::vector<canopen::DriveFault>& failures) {
    if (failures.empty()) {
      spdlog::info("drives enabled");
    } else {
      for (const auto& f : failures) {
        spdlog::error("drive {} bring-up failed: {}", f.node_id, f.description);
      }
    }
  });
  daemon.start();

  const cli::ShutdownTrigger trigger(
      io, vm.count("duration-s") ? std::optional(vm["duration-s"].as<double>()) : std::nullopt,
      [&] {
        daemon.stop();
        bus.stop();
        // close() drains the transport's queue, so the zero-velocity frames reach every drive.
        boost::asio::post(io, [&] {
          bus.close();
          io.stop();
        });
      });
  io.run();
  const lower::LowerCounters c = daemon.counters();
  std::cout << "relay-lower: polls " << c.polls << ", notifications " << c.notifications
            << ", executed " << c.executed << ", rejected " << c.rejected << ", superseded "
            << c.superseded << ", expired " << c.expired << ", watchdog stops " << c.watchdog_stops
            << "\n";
  return cli::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  return relay::cli::run_main("relay-lower", [&] { return run(argc, argv); });
}
