// relay-socketcan-probe: checks that CANopen drives answer on a CAN bus through relay::can.
//
// Node after node, sends NMT "start remote node" and an SDO upload of 0x6041:00 (statusword) and
// waits for the expedited 2-byte answer (0x580+n, first byte 0x4B), repeating both until the node
// answers or its timeout expires. Exit status 0 only when every node answered. With
// --responder it also answers those requests itself on a second socket, so the VM harness can be
// exercised without the drive simulator.

#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/program_options.hpp>
#include <chrono>
#include <cstdint>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "relay/can/socketcan_transport.hpp"
#include "relay/can/transport_factory.hpp"

namespace {

namespace po = boost::program_options;
using relay::can::CanFrame;
using relay::can::CanTransport;

constexpr std::uint16_t kStatuswordIndex = 0x6041;
constexpr std::uint8_t kSdoUploadRequest = 0x40;
constexpr std::uint8_t kSdoUploadExpedited2Bytes = 0x4B;
constexpr std::uint8_t kSdoAbort = 0x80;
constexpr std::uint8_t kNmtStartRemoteNode = 0x01;
// "Switch on disabled" with the remote bit: what a freshly started CiA 402 drive reports.
constexpr std::uint16_t kResponderStatusword = 0x0250;

CanFrame nmt_start(std::uint8_t node) {
  CanFrame frame;
  frame.id = 0x000;
  frame.dlc = 2;
  frame.data[0] = kNmtStartRemoteNode;
  frame.data[1] = node;
  return frame;
}

CanFrame statusword_upload_request(std::uint8_t node) {
  CanFrame frame;
  frame.id = 0x600u + node;
  frame.dlc = 8;
  frame.data = {
      kSdoUploadRequest, kStatuswordIndex & 0xFF, kStatuswordIndex >> 8, 0x00, 0, 0, 0, 0};
  return frame;
}

bool addresses_statusword(const CanFrame& frame) {
  return frame.data[1] == (kStatuswordIndex & 0xFF) && frame.data[2] == (kStatuswordIndex >> 8) &&
         frame.data[3] == 0x00;
}

std::vector<std::uint8_t> parse_nodes(const std::string& text) {
  std::vector<std::uint8_t> nodes;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    std::size_t used = 0;
    int node = 0;
    try {
      node = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || item.empty() || node < 1 || node > 127) {
      throw po::error("--nodes: '" + item + "' is not a node id 1..127");
    }
    nodes.push_back(static_cast<std::uint8_t>(node));
  }
  if (nodes.empty()) throw po::error("--nodes: empty list");
  return nodes;
}

// Stands in for the drives: answers NMT silently and statusword uploads with a fixed value.
class BuiltInResponder {
 public:
  BuiltInResponder(boost::asio::io_context& io, std::string interface_name,
                   std::vector<std::uint8_t> nodes)
      : transport_(io, std::move(interface_name)), nodes_(std::move(nodes)) {}

  void open() {
    transport_.open(
        [this](const CanFrame& frame) { on_frame(frame); },
        [](const std::error_code&, std::string_view what) { spdlog::warn("responder: {}", what); });
  }

 private:
  void on_frame(const CanFrame& frame) {
    if (frame.extended || frame.remote || frame.id < 0x601 || frame.id > 0x67F) return;
    const auto node = static_cast<std::uint8_t>(frame.id - 0x600);
    if (std::find(nodes_.begin(), nodes_.end(), node) == nodes_.end()) return;
    if (frame.dlc != 8 || frame.data[0] != kSdoUploadRequest || !addresses_statusword(frame))
      return;
    CanFrame reply;
    reply.id = 0x580u + node;
    reply.dlc = 8;
    reply.data = {kSdoUploadExpedited2Bytes,
                  frame.data[1],
                  frame.data[2],
                  frame.data[3],
                  kResponderStatusword & 0xFF,
                  kResponderStatusword >> 8,
                  0,
                  0};
    transport_.send(reply);
  }

  relay::can::SocketCanTransport transport_;
  std::vector<std::uint8_t> nodes_;
};

// Probes the nodes one after the other; each request is repeated until answered or timed out so
// that a simulator still starting up is not mistaken for a missing drive. Calls on_done at the end.
class StatuswordProbe {
 public:
  StatuswordProbe(boost::asio::io_context& io, CanTransport& transport,
                  std::vector<std::uint8_t> nodes, std::chrono::milliseconds timeout,
                  std::function<void()> on_done)
      : transport_(transport),
        nodes_(std::move(nodes)),
        timeout_(timeout),
        timer_(io),
        on_done_(std::move(on_done)) {
    statuswords_.resize(nodes_.size());
  }

  void start() {
    transport_.open(
        [this](const CanFrame& frame) { on_frame(frame); },
        [](const std::error_code&, std::string_view what) { spdlog::warn("probe: {}", what); });
    begin_node();
  }

  // Number of nodes that gave a well-formed statusword.
  std::size_t answered() const {
    std::size_t count = 0;
    for (const auto& s : statuswords_) count += s.has_value() ? 1 : 0;
    return count;
  }
  const std::vector<std::optional<std::uint16_t>>& statuswords() const { return statuswords_; }

 private:
  static constexpr std::chrono::milliseconds kResendPeriod{250};

  void begin_node() {
    if (current_ >= nodes_.size()) {
      transport_.close();
      if (on_done_) on_done_();
      return;
    }
    node_deadline_ = std::chrono::steady_clock::now() + timeout_;
    send_request();
  }

  // NMT start goes with every attempt: one sent before the simulator listened would be lost, and
  // repeating it to an operational node is a no-op.
  void send_request() {
    transport_.send(nmt_start(nodes_[current_]));
    transport_.send(statusword_upload_request(nodes_[current_]));
    timer_.expires_after(kResendPeriod);
    timer_.async_wait([this, index = current_](const boost::system::error_code& ec) {
      if (ec || index != current_) return;
      if (std::chrono::steady_clock::now() >= node_deadline_) {
        spdlog::error("node {}: no answer to the statusword upload within {} ms", nodes_[current_],
                      timeout_.count());
        next_node();
      } else {
        send_request();
      }
    });
  }

  void next_node() {
    ++current_;
    timer_.cancel();
    begin_node();
  }

  void on_frame(const CanFrame& frame) {
    spdlog::debug("rx {}", relay::can::to_string(frame));
    if (current_ >= nodes_.size()) return;
    const std::uint8_t node = nodes_[current_];
    if (frame.extended || frame.remote || frame.id != 0x580u + node || frame.dlc != 8) return;
    if (!addresses_statusword(frame)) return;
    if (frame.data[0] == kSdoAbort) {
      const std::uint32_t abort_code = frame.data[4] | (frame.data[5] << 8) |
                                       (frame.data[6] << 16) | (std::uint32_t{frame.data[7]} << 24);
      spdlog::error("node {}: SDO abort 0x{:08X} for 0x6041", node, abort_code);
      next_node();
      return;
    }
    if (frame.data[0] != kSdoUploadExpedited2Bytes) {
      spdlog::error("node {}: unexpected SDO reply {}", node, relay::can::to_string(frame));
      next_node();
      return;
    }
    statuswords_[current_] = static_cast<std::uint16_t>(frame.data[4] | (frame.data[5] << 8));
    next_node();
  }

  CanTransport& transport_;
  std::vector<std::uint8_t> nodes_;
  std::chrono::milliseconds timeout_;
  boost::asio::steady_timer timer_;
  std::function<void()> on_done_;
  std::size_t current_ = 0;
  std::chrono::steady_clock::time_point node_deadline_{};
  std::vector<std::optional<std::uint16_t>> statuswords_;
};

}  // namespace

int main(int argc, char** argv) {
  constexpr const char* kName = "relay-socketcan-probe";
  std::string can_uri;
  std::string nodes_text;
  std::string log_level;
  int timeout_ms = 0;
  bool responder = false;

  po::options_description options("relay-socketcan-probe options");
  options.add_options()("help", "show this help")(
      "can", po::value(&can_uri)->default_value("socketcan:vcan0"),
      "CAN bus URI: socketcan:<interface> or slcan:<device>[@<bitrate>]")(
      "nodes", po::value(&nodes_text)->default_value("1,2,3,4"), "CANopen node ids to probe")(
      "timeout-ms", po::value(&timeout_ms)->default_value(3000),
      "how long each node may take to answer")(
      "responder", po::bool_switch(&responder),
      "also answer the requests from a second SocketCAN socket (no simulator needed)")(
      "log-level", po::value(&log_level)->default_value("info"), "trace|debug|info|warn|error");

  std::vector<std::uint8_t> nodes;
  try {
    po::variables_map vm;
    po::store(po::parse_command_line(argc, argv, options), vm);
    if (vm.count("help")) {
      std::cout << options << '\n';
      return 0;
    }
    po::notify(vm);
    nodes = parse_nodes(nodes_text);
    if (timeout_ms <= 0) throw po::error("--timeout-ms must be positive");
    const auto level = spdlog::level::from_str(log_level);
    if (level == spdlog::level::off && log_level != "off") {
      throw po::error("--log-level: '" + log_level + "' is not trace|debug|info|warn|error");
    }
    spdlog::set_level(level);
  } catch (const po::error& error) {
    std::cerr << kName << ": error: " << error.what() << '\n';
    return 2;
  }

  try {
    boost::asio::io_context io;
    const auto parsed = relay::can::parse_transport_uri(can_uri);
    std::unique_ptr<BuiltInResponder> built_in;
    if (responder) {
      if (parsed.kind != relay::can::TransportUri::Kind::kSocketCan) {
        std::cerr << kName << ": error: --responder needs a socketcan: URI\n";
        return 2;
      }
      built_in = std::make_unique<BuiltInResponder>(io, parsed.device, nodes);
      built_in->open();
    }
    auto transport = relay::can::make_transport(can_uri, io);
    StatuswordProbe probe(io, *transport, nodes, std::chrono::milliseconds(timeout_ms),
                          [&io] { io.stop(); });
    probe.start();
    io.run();

    for (std::size_t i = 0; i < nodes.size(); ++i) {
      const auto& statusword = probe.statuswords()[i];
      if (statusword) {
        std::cout << "node " << int{nodes[i]} << ": statusword 0x" << std::hex << std::uppercase
                  << *statusword << std::dec << '\n';
      } else {
        std::cout << "node " << int{nodes[i]} << ": no statusword\n";
      }
    }
    const bool all = probe.answered() == nodes.size();
    std::cout << "probe " << (all ? "ok" : "failed") << ": " << probe.answered() << " of "
              << nodes.size() << " nodes answered on " << transport->name() << std::endl;
    return all ? 0 : 1;
  } catch (const std::exception& error) {
    std::cerr << kName << ": error: " << error.what() << '\n';
    return 1;
  }
}
