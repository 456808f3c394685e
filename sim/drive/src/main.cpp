// relay-sim-drive: four (or any number of) simulated CiA 402 drives, reachable through an
// emulated SLCAN USB-CAN adapter on a pseudo-terminal or through a relay::can transport.
#include <spdlog/spdlog.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/program_options.hpp>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "relay/can/transport_factory.hpp"
#include "relay/sim_drive/drive_simulator.hpp"
#include "relay/sim_drive/frame_log.hpp"
#include "relay/sim_drive/sim_drive_options.hpp"
#include "relay/sim_drive/slcan_pty_bridge.hpp"

namespace po = boost::program_options;
using namespace relay;
using namespace relay::sim_drive;

namespace {

constexpr const char* kName = "relay-sim-drive";

int usage_error(const std::string& message) {
  std::cerr << kName << ": error: " << message << '\n';
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string nodes_text;
  std::string pty_path;
  std::string can_uri;
  unsigned heartbeat_ms = 0;
  unsigned accel_rpm_per_s = 0;
  std::vector<std::string> emcy_texts;
  std::vector<std::string> silent_texts;
  std::vector<std::string> sdo_abort_texts;
  std::string tx_ack;
  std::string frame_log_path;
  std::string log_level;

  po::options_description options("relay-sim-drive options");
  options.add_options()("help,h", "print this help and exit")(
      "nodes", po::value(&nodes_text)->default_value("1,2,3,4"), "CANopen node ids to simulate")(
      "pty", po::value(&pty_path),
      "emulate an SLCAN USB-CAN adapter on a new pseudo-terminal and symlink its slave here")(
      "can", po::value(&can_uri), "sit on a CAN transport instead, e.g. socketcan:vcan0")(
      "heartbeat-ms", po::value(&heartbeat_ms)->default_value(100),
      "power-on heartbeat producer time (0x1017), 0 = off")(
      "accel-rpm-per-s", po::value(&accel_rpm_per_s)->default_value(4000),
      "power-on profile acceleration and deceleration (0x6083/0x6084)")(
      "fault-emcy", po::value(&emcy_texts)->composing(),
      "NODE:CODE@SECONDS: raise EMCY CODE (hex) on NODE at that time (repeatable)")(
      "silent", po::value(&silent_texts)->composing(),
      "NODE@SECONDS: NODE stops sending anything at that time (repeatable)")(
      "sdo-abort", po::value(&sdo_abort_texts)->composing(),
      "NODE:INDEX:SUB:CODE (hex): abort every SDO access to that object (repeatable)")(
      "tx-ack", po::value(&tx_ack)->default_value("z"),
      "adapter reply to a transmitted frame: z (Lawicel z/Z) or cr (bare carriage return)")(
      "frame-log", po::value(&frame_log_path),
      "append every frame the drives receive to this CSV, stamped with the wall clock in us")(
      "log-level", po::value(&log_level)->default_value("info"), "trace|debug|info|warn|error");

  po::variables_map vm;
  DriveSimulatorConfig config;
  std::vector<EmcyFaultSpec> emcy_faults;
  std::vector<SilentSpec> silences;
  std::vector<SdoAbortSpec> sdo_aborts;
  try {
    po::store(po::parse_command_line(argc, argv, options), vm);
    po::notify(vm);
    if (vm.count("help")) {
      std::cout << "usage: " << kName << " (--pty PATH | --can URI) [options]\n" << options;
      return 0;
    }
    const auto level = spdlog::level::from_str(log_level);
    if (level == spdlog::level::off && log_level != "off") {
      return usage_error("--log-level: \"" + log_level + "\" is not trace|debug|info|warn|error");
    }
    spdlog::set_level(level);
    if (vm.count("pty") == vm.count("can")) {
      return usage_error("give exactly one of --pty PATH or --can URI");
    }
    if (vm.count("pty") && pty_path.empty()) return usage_error("--pty needs a path");
    if (heartbeat_ms > 0xFFFF) return usage_error("--heartbeat-ms must be 0..65535");
    if (accel_rpm_per_s == 0) return usage_error("--accel-rpm-per-s must be > 0");
    if (tx_ack != "z" && tx_ack != "cr") return usage_error("--tx-ack must be z or cr");
    if (vm.count("frame-log") && frame_log_path.empty()) {
      return usage_error("--frame-log needs a path");
    }
    config.node_ids = sim_drive::parse_node_list(nodes_text);
    config.drive.heartbeat_ms = static_cast<std::uint16_t>(heartbeat_ms);
    config.drive.profile_acceleration = accel_rpm_per_s;
    config.drive.profile_deceleration = accel_rpm_per_s;
    for (const auto& text : emcy_texts) emcy_faults.push_back(sim_drive::parse_emcy_fault(text));
    for (const auto& text : silent_texts) silences.push_back(sim_drive::parse_silent(text));
    for (const auto& text : sdo_abort_texts) sdo_aborts.push_back(sim_drive::parse_sdo_abort(text));
  } catch (const po::error& error) {
    return usage_error(error.what());
  } catch (const std::invalid_argument& error) {
    return usage_error(error.what());
  }

  boost::asio::io_context io;
  try {
    sim_drive::DriveSimulator simulator(io, config);
    std::optional<sim_drive::FrameLog> frame_log;
    if (!frame_log_path.empty()) {
      frame_log.emplace(frame_log_path);
      simulator.set_receive_tap(
          [&frame_log](const can::CanFrame& frame) { frame_log->write(frame); });
    }
    auto check_node = [&config](std::uint8_t node, const char* flag) {
      for (std::uint8_t known : config.node_ids) {
        if (known == node) return;
      }
      throw std::invalid_argument(std::string(flag) + ": node " + std::to_string(node) +
                                  " is not in --nodes");
    };
    for (const auto& spec : emcy_faults) check_node(spec.node_id, "--fault-emcy");
    for (const auto& spec : silences) check_node(spec.node_id, "--silent");
    for (const auto& spec : sdo_aborts) check_node(spec.node_id, "--sdo-abort");

    std::unique_ptr<sim_drive::SlcanPtyBridge> bridge;
    std::unique_ptr<can::CanTransport> transport;
    if (!pty_path.empty()) {
      sim_drive::SlcanAdapterConfig adapter;
      adapter.transmit_ack_z = tx_ack == "z";
      bridge = std::make_unique<sim_drive::SlcanPtyBridge>(io, simulator, pty_path, adapter);
      // Scripts wait for this line to know the device exists.
      std::cout << kName << ": SLCAN adapter on " << bridge->slave_path() << " (link " << pty_path
                << ")" << std::endl;
    } else {
      transport = can::make_transport(can_uri, io);
      simulator.attach(*transport);
      std::cout << kName << ": on " << transport->name() << std::endl;
    }

    for (const auto& spec : sdo_aborts) {
      simulator.inject_sdo_abort(spec.node_id, spec.index, spec.subindex, spec.abort_code);
    }
    simulator.start();
    for (const auto& spec : emcy_faults) {
      simulator.inject_emcy(spec.node_id, spec.error_code, spec.at);
    }
    for (const auto& spec : silences) simulator.set_silent(spec.node_id, true, spec.at);

    boost::asio::signal_set signals(io, SIGINT, SIGTERM);
    signals.async_wait([&](const boost::system::error_code& ec, int signal_number) {
      if (ec) return;
      spdlog::info("signal {}: shutting down", signal_number);
      simulator.stop();
      if (bridge) bridge->close();
      if (transport) transport->close();
      io.stop();
    });
    spdlog::info("simulating {} drive(s)", config.node_ids.size());
    io.run();
  } catch (const std::invalid_argument& error) {
    return usage_error(error.what());
  } catch (const std::exception& error) {
    std::cerr << kName << ": error: " << error.what() << '\n';
    return 1;
  }
  return 0;
}
