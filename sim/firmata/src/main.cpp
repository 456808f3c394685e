// relay-sim-firmata: a simulated Arduino UNO running StandardFirmata on a pseudo-terminal, for
// running relay-arm (or any Firmata client) without the arm.
#include <spdlog/spdlog.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/program_options.hpp>
#include <csignal>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "relay/sim_firmata/firmata_pty_board.hpp"

namespace po = boost::program_options;

namespace {

constexpr const char* kName = "relay-sim-firmata";

int usage_error(const std::string& message) {
  std::cerr << kName << ": error: " << message << '\n';
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string pty_path;
  std::string log_level;
  std::vector<unsigned> pins_without_servo;
  relay::sim_firmata::UnoBoardConfig config;
  unsigned gripper_pin = 7;

  po::options_description options("relay-sim-firmata options");
  options.add_options()("help,h", "print this help and exit")(
      "pty", po::value(&pty_path)->required(),
      "make a pseudo-terminal and symlink its slave here (the device the client opens)")(
      "firmware-name", po::value(&config.firmware_name)->default_value(config.firmware_name),
      "name the board reports to REPORT_FIRMWARE")(
      "no-servo", po::value(&pins_without_servo)->composing(),
      "a pin whose SERVO capability is removed (repeatable)")(
      "servo-speed-deg-s",
      po::value(&config.servo_speed_deg_s)->default_value(config.servo_speed_deg_s),
      "how fast every servo horn turns")("gripper-pin",
                                         po::value(&gripper_pin)->default_value(gripper_pin),
                                         "the output logged as the gripper")(
      "silent", po::bool_switch(), "answer nothing (a board running another sketch)")(
      "no-announce", po::bool_switch(), "do not send the version and firmware after a reset")(
      "log-level", po::value(&log_level)->default_value("info"), "trace|debug|info|warn|error");

  po::variables_map vm;
  try {
    po::store(po::parse_command_line(argc, argv, options), vm);
    if (vm.count("help")) {
      std::cout << "usage: " << kName << " --pty PATH [options]\n" << options;
      return 0;
    }
    po::notify(vm);
    const auto level = spdlog::level::from_str(log_level);
    if (level == spdlog::level::off && log_level != "off") {
      return usage_error("--log-level: \"" + log_level + "\" is not trace|debug|info|warn|error");
    }
    spdlog::set_level(level);
    if (pty_path.empty()) return usage_error("--pty needs a path");
    for (const unsigned pin : pins_without_servo) {
      if (pin > 0xFF) return usage_error("--no-servo " + std::to_string(pin) + ": no such pin");
      config.pins_without_servo.push_back(static_cast<std::uint8_t>(pin));
    }
    if (gripper_pin > 0xFF) return usage_error("--gripper-pin: no such pin");
    config.gripper_pin = static_cast<std::uint8_t>(gripper_pin);
    config.answers_queries = !vm["silent"].as<bool>();
    config.announce_on_reset = !vm["no-announce"].as<bool>();
    relay::sim_firmata::validate(config);
  } catch (const po::error& error) {
    return usage_error(error.what());
  } catch (const std::invalid_argument& error) {
    return usage_error(error.what());
  }

  boost::asio::io_context io;
  try {
    relay::sim_firmata::FirmataPtyBoard board(io, config, pty_path);
    std::cout << pty_path << " -> " << board.slave_path() << std::endl;
    boost::asio::signal_set signals(io, SIGINT, SIGTERM);
    signals.async_wait([&io](const boost::system::error_code&, int) { io.stop(); });
    io.run();
  } catch (const std::runtime_error& error) {
    std::cerr << kName << ": " << error.what() << '\n';
    return 1;
  }
  return 0;
}
