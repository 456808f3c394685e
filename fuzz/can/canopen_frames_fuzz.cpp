// The CANopen side of the bus on hostile frames: every CiA 301/402 decoder, the master's
// per-drive state machine (Cia402StateMachine: SDO client, NMT, heartbeat, TPDO1, EMCY) and the
// drive simulator's SDO server and mapped RPDO (SimulatedDrive), plus the SocketCAN frame
// conversion.
//
// Input: a sequence of operations, each one byte then its operands (ByteReader: values are raw
// bytes, doubles included, so NaN and extremes occur):
//   0 any frame (id, flags, dlc 0..255, 8 data bytes) to every decoder, the master and the sim
//   1 a reply to the SDO request the master sent last (command byte and data from the input)
//   2 heartbeat, 3 TPDO1, 4 EMCY of the drive's node, with fields from the input
//   5 a master command: bring_up, fault_reset, set_target_rpm(raw double), stop, quick_stop
//   6 the simulator's clock advances (ms from the input)
//   7 the master's queued frames go to the simulator and the simulator's back to the master,
//     so that cooperating and hostile traffic mix
//   8 a kernel struct can_frame (can_id, len, data) through from_socketcan_frame
//   9 the master's clock advances (0..7 ms from the input): its 1 ms SDO/state timeouts and
//     2 ms heartbeat timeout fire (fake time, as for the simulator: no sleeping)
// Asserted: no crash, decoders round-trip through their encoders, the master only ever sends
// well-formed frames of its own node, targets are refused unless enabled and finite, every
// completion runs at most once, nothing the master waits for is overdue after its tick, the
// simulator's mapping stays within a PDO.

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <deque>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "relay/can/can_transport.hpp"
#include "relay/can/socketcan_frame.hpp"
#include "relay/canopen/cia402.hpp"
#include "relay/canopen/cia402_state_machine.hpp"
#include "relay/canopen/cob_id.hpp"
#include "relay/canopen/emcy.hpp"
#include "relay/canopen/nmt.hpp"
#include "relay/canopen/pdo.hpp"
#include "relay/canopen/sdo.hpp"
#include "relay/fuzz/byte_reader.hpp"
#include "relay/fuzz/check.hpp"
#include "relay/sim_drive/simulated_drive.hpp"

namespace co = relay::canopen;
using relay::can::CanFrame;
using relay::fuzz::ByteReader;

namespace {

constexpr std::uint8_t kNode = 1;

class RecordingTransport final : public relay::can::CanTransport {
 public:
  void open(FrameHandler, ErrorHandler) override {}
  void send(const CanFrame& frame) override { sent.push_back(frame); }
  void close() override {}
  std::string name() const override { return "fuzz"; }

  std::deque<CanFrame> sent;
};

bool well_formed(const CanFrame& frame) {
  return !frame.extended && frame.id <= CanFrame::kMaxStandardId && frame.dlc <= 8;
}

// The first `dlc` data bytes, as far as the frame has them; the rest is not on the wire.
bool same_on_wire(const CanFrame& a, const CanFrame& b) {
  if (a.id != b.id || a.extended != b.extended || a.remote != b.remote || a.dlc != b.dlc) {
    return false;
  }
  for (std::size_t i = 0; i < a.dlc && i < a.data.size(); ++i) {
    if (a.data[i] != b.data[i]) return false;
  }
  return true;
}

CanFrame take_frame(ByteReader& in) {
  CanFrame frame;
  const auto flags = in.take<std::uint8_t>();
  frame.extended = (flags & 0x01) != 0;
  frame.remote = (flags & 0x02) != 0;
  const auto id = in.take<std::uint32_t>();
  // Mostly ids of the predefined connection set; sometimes anything, out of range included.
  frame.id = (flags & 0x04) != 0 ? id : (id & 0x7FF);
  frame.dlc = in.take<std::uint8_t>();
  if ((flags & 0x08) == 0) frame.dlc %= 9;
  for (auto& byte : frame.data) byte = in.take<std::uint8_t>();
  return frame;
}

void check_sdo_round_trips(const CanFrame& frame) {
  if (const auto r = co::parse_sdo_response(frame)) {
    RELAY_FUZZ_CHECK(co::is_valid_node_id(r->node_id));
    RELAY_FUZZ_CHECK(r->size_bytes >= 1 && r->size_bytes <= 4);
    RELAY_FUZZ_CHECK(!co::sdo_abort_description(r->abort_code).empty());
    std::optional<CanFrame> again;
    switch (r->kind) {
      case co::SdoResponse::Kind::kDownloadAck:
        again = co::make_sdo_download_ack(r->node_id, r->index, r->subindex);
        break;
      case co::SdoResponse::Kind::kUploadExpedited:
        if (r->size_bytes < 4) RELAY_FUZZ_CHECK((r->value >> (8 * r->size_bytes)) == 0);
        again = co::make_sdo_upload_response(r->node_id, r->index, r->subindex, r->value,
                                             r->size_bytes);
        break;
      case co::SdoResponse::Kind::kUploadSegmented:
        break;  // no encoder: the client aborts segmented transfers
      case co::SdoResponse::Kind::kAbort:
        again = co::make_sdo_server_abort(r->node_id, r->index, r->subindex, r->abort_code);
        break;
    }
    if (again) {
      const auto reparsed = co::parse_sdo_response(*again);
      RELAY_FUZZ_CHECK(reparsed.has_value());
      RELAY_FUZZ_CHECK(reparsed->kind == r->kind && reparsed->node_id == r->node_id &&
                       reparsed->index == r->index && reparsed->subindex == r->subindex &&
                       reparsed->value == r->value && reparsed->abort_code == r->abort_code);
      if (r->kind == co::SdoResponse::Kind::kUploadExpedited) {
        RELAY_FUZZ_CHECK(reparsed->size_bytes == r->size_bytes);
      }
    }
  }
  if (const auto q = co::parse_sdo_request(frame)) {
    RELAY_FUZZ_CHECK(co::is_valid_node_id(q->node_id));
    RELAY_FUZZ_CHECK(q->size_bytes >= 1 && q->size_bytes <= 4);
    std::optional<CanFrame> again;
    switch (q->kind) {
      case co::SdoRequest::Kind::kDownloadExpedited:
        again = co::make_sdo_download(q->node_id, q->index, q->subindex, q->value, q->size_bytes);
        break;
      case co::SdoRequest::Kind::kUpload:
        again = co::make_sdo_upload_request(q->node_id, q->index, q->subindex);
        break;
      case co::SdoRequest::Kind::kAbort:
        again = co::make_sdo_client_abort(q->node_id, q->index, q->subindex, q->abort_code);
        break;
      case co::SdoRequest::Kind::kDownloadSegmented:
      case co::SdoRequest::Kind::kUnsupported:
        break;
    }
    if (again) {
      const auto reparsed = co::parse_sdo_request(*again);
      RELAY_FUZZ_CHECK(reparsed.has_value());
      RELAY_FUZZ_CHECK(reparsed->kind == q->kind && reparsed->node_id == q->node_id &&
                       reparsed->index == q->index && reparsed->subindex == q->subindex &&
                       reparsed->value == q->value && reparsed->abort_code == q->abort_code);
      if (q->kind == co::SdoRequest::Kind::kDownloadExpedited) {
        RELAY_FUZZ_CHECK(reparsed->size_bytes == q->size_bytes);
      }
    }
  }
}

// Every stateless decoder on one frame, with the encoder round trip where there is one.
void check_decoders(const CanFrame& frame) {
  (void)relay::can::to_string(frame);
  if (const auto nmt = co::parse_nmt(frame)) {
    RELAY_FUZZ_CHECK(nmt->node_id <= co::kMaxNodeId);
    RELAY_FUZZ_CHECK(same_on_wire(co::make_nmt(nmt->command, nmt->node_id), frame));
    (void)co::to_string(nmt->command);
  }
  if (const auto hb = co::parse_heartbeat(frame)) {
    RELAY_FUZZ_CHECK(co::is_valid_node_id(hb->node_id));
    CanFrame toggled = co::make_heartbeat(hb->node_id, hb->state);
    toggled.data[0] |= frame.data[0] & 0x80;  // the old node-guarding toggle bit is ignored
    RELAY_FUZZ_CHECK(same_on_wire(toggled, frame));
    (void)co::to_string(hb->state);
  }
  if (const auto emcy = co::parse_emcy(frame)) {
    RELAY_FUZZ_CHECK(co::is_valid_node_id(emcy->node_id));
    RELAY_FUZZ_CHECK(same_on_wire(co::make_emcy(*emcy), frame));
    RELAY_FUZZ_CHECK(!co::emcy_error_description(emcy->error_code).empty());
  }
  if (const auto rpdo = co::parse_rpdo1(frame)) {
    const auto node = co::node_of(frame.id, co::cob::kRpdo1);
    RELAY_FUZZ_CHECK(node.has_value());
    RELAY_FUZZ_CHECK(same_on_wire(co::make_rpdo1(*node, *rpdo), frame));
  }
  if (const auto tpdo = co::parse_tpdo1(frame)) {
    const auto node = co::node_of(frame.id, co::cob::kTpdo1);
    RELAY_FUZZ_CHECK(node.has_value());
    RELAY_FUZZ_CHECK(same_on_wire(co::make_tpdo1(*node, *tpdo), frame));
  }
  check_sdo_round_trips(frame);

  std::uint32_t raw = 0;
  std::memcpy(&raw, frame.data.data(), sizeof raw);
  const auto entry = co::PdoMappingEntry::decode(raw);
  RELAY_FUZZ_CHECK(entry.encode() == raw);
  if (const auto consumer = co::ConsumerHeartbeatEntry::decode(raw)) {
    RELAY_FUZZ_CHECK(consumer->encode() == raw);
  }
  const auto word = static_cast<std::uint16_t>(raw);
  if (const auto state = co::decode_statusword(word)) {
    RELAY_FUZZ_CHECK(co::decode_statusword(co::statusword_bits(*state)) == state);
    (void)co::to_string(*state);
  }
  (void)co::to_string(co::decode_controlword(word));
}

void check_socketcan(ByteReader& in) {
  ::can_frame kernel{};
  kernel.can_id = in.take<std::uint32_t>();
  kernel.len = in.take<std::uint8_t>();
  for (auto& byte : kernel.data) byte = in.take<std::uint8_t>();
  const auto received = relay::can::from_socketcan_frame(kernel);
  using Kind = relay::can::SocketCanReceived::Kind;
  if (received.kind == Kind::kErrorFrame) {
    RELAY_FUZZ_CHECK(!relay::can::describe_error_frame(kernel).empty());
    return;
  }
  if (received.kind == Kind::kInvalid) {
    RELAY_FUZZ_CHECK(kernel.len > 8);
    return;
  }
  const CanFrame& frame = received.frame;
  RELAY_FUZZ_CHECK(frame.dlc <= 8);
  RELAY_FUZZ_CHECK(frame.id <=
                   (frame.extended ? CanFrame::kMaxExtendedId : CanFrame::kMaxStandardId));
  const auto back = relay::can::from_socketcan_frame(relay::can::to_socketcan_frame(frame));
  RELAY_FUZZ_CHECK(back.kind == Kind::kFrame && back.frame == frame);
  check_decoders(frame);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);  // every malformed frame is logged
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ByteReader in(data, size);
  RecordingTransport transport;
  co::DriveConfig config;
  config.sdo_timeout = std::chrono::milliseconds(1);
  config.state_timeout = std::chrono::milliseconds(1);
  config.sdo_retries = in.take_in_range<int>(0, 2);
  config.state_retries = in.take_in_range<int>(0, 2);
  config.heartbeat_producer_ms = in.take_bool() ? 1 : 0;
  config.heartbeat_timeout = std::chrono::milliseconds(2);
  config.reset_communication = in.take_bool();
  config.invert_direction = in.take_bool();
  config.heartbeat_consumer_node_id = in.take_bool() ? 127 : 0;
  co::Cia402StateMachine drive(kNode, config,
                               [&transport](const CanFrame& frame) { transport.send(frame); });
  auto now = std::chrono::steady_clock::time_point{} + std::chrono::hours(2);

  // Per call of bring_up/fault_reset: how often its completion ran.
  std::vector<std::shared_ptr<int>> completions;
  auto completion = [&completions]() {
    auto count = std::make_shared<int>(0);
    completions.push_back(count);
    return [count](const std::optional<co::DriveFault>&) { ++*count; };
  };

  std::deque<CanFrame> sim_out;
  relay::sim_drive::SimulatedDrive sim(kNode,
                                       [&sim_out](const CanFrame& f) { sim_out.push_back(f); });
  auto sim_now = std::chrono::steady_clock::time_point{} + std::chrono::hours(1);
  sim.power_on(sim_now);

  std::optional<CanFrame> last_request;  // the master's last SDO request
  std::size_t checked_sent = 0;
  const auto deliver_to_master = [&](const CanFrame& frame) {
    const bool ours = drive.handle_frame(frame, now);
    if (ours) RELAY_FUZZ_CHECK(!frame.extended);
  };

  while (!in.empty()) {
    const auto op = static_cast<std::uint8_t>(in.take<std::uint8_t>() % 10);
    switch (op) {
      case 0: {
        const CanFrame frame = take_frame(in);
        check_decoders(frame);
        deliver_to_master(frame);
        sim.receive(frame, sim_now);
        break;
      }
      case 1: {
        CanFrame reply;
        reply.id = co::cob::kSdoTx + kNode;
        reply.dlc = 8;
        if (last_request) reply.data = last_request->data;
        reply.data[0] = in.take<std::uint8_t>();
        const auto value = in.take<std::uint32_t>();
        std::memcpy(reply.data.data() + 4, &value, sizeof value);
        check_decoders(reply);
        deliver_to_master(reply);
        break;
      }
      case 2: {
        CanFrame hb = co::make_heartbeat(kNode, co::NmtState::kBootUp);
        hb.data[0] = in.take<std::uint8_t>();
        check_decoders(hb);
        deliver_to_master(hb);
        break;
      }
      case 3: {
        co::Tpdo1 pdo;
        pdo.statusword = in.take<std::uint16_t>();
        pdo.velocity_actual = in.take<std::int32_t>();
        const CanFrame frame = co::make_tpdo1(kNode, pdo);
        check_decoders(frame);
        deliver_to_master(frame);
        if (drive.feedback()) RELAY_FUZZ_CHECK(std::isfinite(drive.feedback()->actual_rpm));
        break;
      }
      case 4: {
        co::EmcyMessage emcy;
        emcy.node_id = kNode;
        emcy.error_code = in.take<std::uint16_t>();
        emcy.error_register = in.take<std::uint8_t>();
        const CanFrame frame = co::make_emcy(emcy);
        check_decoders(frame);
        const co::DrivePhase before = drive.phase();
        deliver_to_master(frame);
        if (emcy.error_code != 0 && before != co::DrivePhase::kBringingUp) {
          // A real emergency outside the bring-up's boot-up wait always stops the targets.
          RELAY_FUZZ_CHECK(drive.phase() != co::DrivePhase::kEnabled);
        }
        break;
      }
      case 5: {
        const auto command = in.take<std::uint8_t>() % 5;
        if (command == 0) drive.bring_up(now, completion());
        if (command == 1) drive.fault_reset(now, completion());
        if (command == 2) {
          const auto rpm = in.take<double>();
          const bool enabled = drive.phase() == co::DrivePhase::kEnabled;
          const std::size_t before = transport.sent.size();
          const bool accepted = drive.set_target_rpm(rpm);
          RELAY_FUZZ_CHECK(accepted == (enabled && std::isfinite(rpm)));
          if (accepted) {
            RELAY_FUZZ_CHECK(transport.sent.size() == before + 1);
            const auto pdo = co::parse_rpdo1(transport.sent.back());
            RELAY_FUZZ_CHECK(pdo.has_value());
            RELAY_FUZZ_CHECK(pdo->controlword == co::controlword::kEnableOperation);
            const double units = std::round((config.invert_direction ? -rpm : rpm));
            if (units >= 2147483647.0) RELAY_FUZZ_CHECK(pdo->target_velocity == 2147483647);
            if (units <= -2147483648.0) RELAY_FUZZ_CHECK(pdo->target_velocity == -2147483647 - 1);
          } else {
            RELAY_FUZZ_CHECK(transport.sent.size() == before);
          }
        }
        if (command == 3) drive.stop();
        if (command == 4) drive.quick_stop();
        break;
      }
      case 6:
        sim_now += std::chrono::milliseconds(in.take<std::uint16_t>());
        sim.tick(sim_now);
        break;
      case 7: {
        std::deque<CanFrame> to_sim;
        to_sim.swap(transport.sent);
        checked_sent = 0;
        for (const CanFrame& frame : to_sim) {
          RELAY_FUZZ_CHECK(well_formed(frame));
          sim.receive(frame, sim_now);
        }
        std::deque<CanFrame> to_master;
        to_master.swap(sim_out);
        for (const CanFrame& frame : to_master) deliver_to_master(frame);
        break;
      }
      case 8:
        check_socketcan(in);
        break;
      case 9: {
        now += std::chrono::milliseconds(in.take<std::uint8_t>() % 8);
        drive.tick(now);
        const auto next = drive.deadline();
        RELAY_FUZZ_CHECK(!next || *next > now);
        break;
      }
    }

    // What the master sent since the last look: its own node's NMT, SDO requests, RPDO1.
    for (; checked_sent < transport.sent.size(); ++checked_sent) {
      const CanFrame& frame = transport.sent[checked_sent];
      RELAY_FUZZ_CHECK(well_formed(frame));
      if (frame.id == co::cob::kSdoRx + kNode) {
        RELAY_FUZZ_CHECK(frame.dlc == 8);
        last_request = frame;
      } else if (frame.id == co::cob::kNmt) {
        const auto nmt = co::parse_nmt(frame);
        RELAY_FUZZ_CHECK(nmt.has_value() && nmt->node_id == kNode);
      } else {
        RELAY_FUZZ_CHECK(frame.id == co::cob::kRpdo1 + kNode);
        RELAY_FUZZ_CHECK(co::parse_rpdo1(frame).has_value());
      }
    }
    if (transport.sent.size() > 4096) {
      transport.sent.clear();
      checked_sent = 0;
    }
    // What the simulated drive sent is well formed (a hostile master may move its TPDO1 onto
    // any identifier, so the identifier says nothing about the content).
    for (const CanFrame& frame : sim_out) RELAY_FUZZ_CHECK(well_formed(frame));
    if (sim_out.size() > 4096) sim_out.clear();
    for (const auto& mapping : {sim.rpdo1_mapping(), sim.tpdo1_mapping()}) {
      RELAY_FUZZ_CHECK(mapping.size() <= 8);
      unsigned bits = 0;
      for (const auto& entry : mapping) bits += entry.bit_length;
      RELAY_FUZZ_CHECK(bits <= 64);
    }
    RELAY_FUZZ_CHECK(std::isfinite(sim.actual_rpm()));
    for (const auto& count : completions) RELAY_FUZZ_CHECK(*count <= 1);
  }
  return 0;
}
