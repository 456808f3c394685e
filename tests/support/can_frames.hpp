#pragma once

// CANopen frames for tests, in one place, on the plain CAN frames of can_frame_builders.hpp.
//
// Two kinds of builder live here, on purpose:
//  * relay::test::frames::*  wrap the production encoders (make_sdo_upload_response, make_emcy,
//    make_tpdo1, ...). A test that plays a drive or a master uses these, so what it sends
//    cannot drift from what the production code sends and parses.
//  * relay::test::wire::*  spell the bytes out from CiA 301 without calling any encoder. They are
//    the independent oracle for the tests OF the encoders and decoders (canopen_frames_test):
//    an encoder checked against itself would agree with any bug in it.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "can_frame_builders.hpp"
#include "relay/can/can_frame.hpp"
#include "relay/canopen/emcy.hpp"
#include "relay/canopen/nmt.hpp"
#include "relay/canopen/pdo.hpp"
#include "relay/canopen/sdo.hpp"

namespace relay::test {

// The same frame as a remote (RTR) frame.
inline can::CanFrame as_remote(can::CanFrame frame) {
  frame.remote = true;
  return frame;
}

namespace frames {

inline can::CanFrame nmt(canopen::NmtCommand command, std::uint8_t node_id) {
  return canopen::make_nmt(command, node_id);
}
inline can::CanFrame heartbeat(std::uint8_t node_id, canopen::NmtState state) {
  return canopen::make_heartbeat(node_id, state);
}
inline can::CanFrame boot_up(std::uint8_t node_id) {
  return canopen::make_heartbeat(node_id, canopen::NmtState::kBootUp);
}
inline can::CanFrame emcy(std::uint8_t node_id, std::uint16_t error_code,
                          std::uint8_t error_register) {
  canopen::EmcyMessage message;
  message.node_id = node_id;
  message.error_code = error_code;
  message.error_register = error_register;
  return canopen::make_emcy(message);
}
inline can::CanFrame emcy_error_reset(std::uint8_t node_id) {
  return emcy(node_id, 0x0000, 0x00);
}
inline can::CanFrame tpdo1(std::uint8_t node_id, std::uint16_t statusword,
                           std::int32_t velocity_actual) {
  return canopen::make_tpdo1(node_id, canopen::Tpdo1{statusword, velocity_actual});
}
inline can::CanFrame rpdo1(std::uint8_t node_id, std::uint16_t controlword,
                           std::int32_t target_velocity) {
  return canopen::make_rpdo1(node_id, canopen::Rpdo1{controlword, target_velocity});
}

// Server (drive) -> client.
inline can::CanFrame sdo_upload_reply(std::uint8_t node_id, std::uint16_t index,
                                      std::uint8_t subindex, std::uint32_t value,
                                      std::uint8_t size_bytes = 4) {
  return canopen::make_sdo_upload_response(node_id, index, subindex, value, size_bytes);
}
inline can::CanFrame sdo_download_ack(std::uint8_t node_id, std::uint16_t index,
                                      std::uint8_t subindex) {
  return canopen::make_sdo_download_ack(node_id, index, subindex);
}
inline can::CanFrame sdo_abort(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex,
                               std::uint32_t abort_code) {
  return canopen::make_sdo_server_abort(node_id, index, subindex, abort_code);
}

// Client (master) -> server.
inline can::CanFrame sdo_download(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex,
                                  std::uint32_t value, std::uint8_t size_bytes) {
  return canopen::make_sdo_download(node_id, index, subindex, value, size_bytes);
}
inline can::CanFrame sdo_upload_request(std::uint8_t node_id, std::uint16_t index,
                                        std::uint8_t subindex) {
  return canopen::make_sdo_upload_request(node_id, index, subindex);
}
inline can::CanFrame sdo_client_abort(std::uint8_t node_id, std::uint16_t index,
                                      std::uint8_t subindex, std::uint32_t abort_code) {
  return canopen::make_sdo_client_abort(node_id, index, subindex, abort_code);
}

}  // namespace frames

// The SDO client traffic to one node among `sent` (what a master put on the bus), sorted into
// requests and aborts; frames of that COB-ID that do not decode are counted as malformed.
struct SdoClientTraffic {
  std::vector<canopen::SdoRequest> requests;  // uploads and downloads
  std::vector<canopen::SdoRequest> aborts;
  std::size_t malformed = 0;
};
inline SdoClientTraffic sdo_client_traffic(const std::vector<can::CanFrame>& sent,
                                           std::uint8_t node_id) {
  SdoClientTraffic traffic;
  for (const can::CanFrame& frame : sent) {
    if (frame.extended || frame.id != 0x600u + node_id) continue;
    const auto request = canopen::parse_sdo_request(frame);
    if (!request) {
      ++traffic.malformed;
    } else if (request->kind == canopen::SdoRequest::Kind::kAbort) {
      traffic.aborts.push_back(*request);
    } else {
      traffic.requests.push_back(*request);
    }
  }
  return traffic;
}

// CiA 301 byte layouts written out by hand (see the top of this file for why).
namespace wire {

inline constexpr std::uint8_t lo(std::uint32_t v) {
  return static_cast<std::uint8_t>(v & 0xFF);
}
inline constexpr std::uint8_t b1(std::uint32_t v) {
  return static_cast<std::uint8_t>(v >> 8);
}
inline constexpr std::uint8_t b2(std::uint32_t v) {
  return static_cast<std::uint8_t>(v >> 16);
}
inline constexpr std::uint8_t b3(std::uint32_t v) {
  return static_cast<std::uint8_t>(v >> 24);
}

// COB-ID 0x000, [command specifier, node].
inline can::CanFrame nmt(std::uint8_t command_specifier, std::uint8_t node_id) {
  return data_frame(0x000, {command_specifier, node_id});
}
// COB-ID 0x700 + node, one byte of NMT state.
inline can::CanFrame heartbeat(std::uint8_t node_id, std::uint8_t state) {
  return data_frame(0x700u + node_id, {state});
}
// COB-ID 0x080 + node: error code (LE), error register, five zero manufacturer bytes.
inline can::CanFrame emcy(std::uint8_t node_id, std::uint16_t error_code,
                          std::uint8_t error_register) {
  return data_frame(0x080u + node_id,
                    {lo(error_code), b1(error_code), error_register, 0, 0, 0, 0, 0});
}
// Any 8-byte SDO frame: command byte, index (LE), sub-index, four data bytes (LE).
inline can::CanFrame sdo(std::uint32_t cob_id, std::uint8_t command, std::uint16_t index,
                         std::uint8_t subindex, std::uint32_t data) {
  return data_frame(
      cob_id, {command, lo(index), b1(index), subindex, lo(data), b1(data), b2(data), b3(data)});
}
// Server replies, COB-ID 0x580 + node: 0x60 download ack, 0x80 abort, 0x4F/0x4B/0x47/0x43
// expedited upload of 1/2/3/4 bytes (scs 2, n = 4 - size, e = 1, s = 1).
inline can::CanFrame sdo_download_ack(std::uint8_t node_id, std::uint16_t index,
                                      std::uint8_t subindex) {
  return sdo(0x580u + node_id, 0x60, index, subindex, 0);
}
inline can::CanFrame sdo_abort(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex,
                               std::uint32_t abort_code) {
  return sdo(0x580u + node_id, 0x80, index, subindex, abort_code);
}
inline can::CanFrame sdo_upload_reply(std::uint8_t node_id, std::uint16_t index,
                                      std::uint8_t subindex, std::uint32_t value,
                                      std::uint8_t size_bytes) {
  const auto command = static_cast<std::uint8_t>(0x43 | ((4 - size_bytes) << 2));
  return sdo(0x580u + node_id, command, index, subindex, value);
}
// Client requests, COB-ID 0x600 + node: 0x2F/0x2B/0x27/0x23 expedited download of 1/2/3/4
// bytes, 0x40 upload.
inline can::CanFrame sdo_download(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex,
                                  std::uint32_t value, std::uint8_t size_bytes) {
  const auto command = static_cast<std::uint8_t>(0x23 | ((4 - size_bytes) << 2));
  return sdo(0x600u + node_id, command, index, subindex, value);
}
inline can::CanFrame sdo_upload_request(std::uint8_t node_id, std::uint16_t index,
                                        std::uint8_t subindex) {
  return sdo(0x600u + node_id, 0x40, index, subindex, 0);
}
// PDO with a 16-bit word and a 32-bit velocity (our RPDO1 0x200 + node / TPDO1 0x180 + node).
inline can::CanFrame word_plus_velocity(std::uint32_t cob_id, std::uint16_t word,
                                        std::int32_t velocity) {
  const auto v = static_cast<std::uint32_t>(velocity);
  return data_frame(cob_id, {lo(word), b1(word), lo(v), b1(v), b2(v), b3(v)});
}

}  // namespace wire
}  // namespace relay::test
