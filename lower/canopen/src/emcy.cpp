#include "relay/canopen/emcy.hpp"

#include <stdexcept>
#include <string>

#include "byte_order.hpp"
#include "frame_checks.hpp"
#include "relay/canopen/cob_id.hpp"

namespace relay::canopen {

can::CanFrame make_emcy(const EmcyMessage& message) {
  if (!is_valid_node_id(message.node_id)) {
    throw std::invalid_argument("make_emcy: node id " + std::to_string(message.node_id) +
                                " is outside 1..127");
  }
  can::CanFrame frame;
  frame.id = cob::kEmcy + message.node_id;
  frame.dlc = 8;
  detail::put_le(frame.data, 0, message.error_code, 2);
  frame.data[2] = message.error_register;
  for (std::size_t i = 0; i < message.manufacturer.size(); ++i) {
    frame.data[3 + i] = message.manufacturer[i];
  }
  return frame;
}

FrameResult<EmcyMessage> parse_emcy(const can::CanFrame& frame) {
  const FrameResult<std::uint8_t> node = detail::node_of_data_frame(frame, cob::kEmcy, 8);
  if (!node) return Unexpected(node.error());
  EmcyMessage message;
  message.node_id = *node;
  message.error_code = static_cast<std::uint16_t>(detail::get_le(frame.data, 0, 2));
  message.error_register = frame.data[2];
  for (std::size_t i = 0; i < message.manufacturer.size(); ++i) {
    message.manufacturer[i] = frame.data[3 + i];
  }
  return message;
}

std::string_view emcy_error_description(std::uint16_t error_code) {
  switch (error_code) {
    case 0x0000:
      return "error reset or no error";
    case 0x1000:
      return "generic error";
    case 0x2310:
      return "continuous over-current";
    case 0x2320:
      return "short circuit or earth leakage";
    case 0x3210:
      return "DC link over-voltage";
    case 0x3220:
      return "DC link under-voltage";
    case 0x7121:
      return "motor blocked";
    case 0x7305:
      return "incremental sensor 1 fault";
    case 0x8110:
      return "CAN overrun (objects lost)";
    case 0x8120:
      return "CAN in error passive mode";
    case 0x8130:
      return "life guard error or heartbeat error";
    case 0x8140:
      return "recovered from bus off";
    case 0x8150:
      return "CAN-ID collision";
    case 0x8210:
      return "PDO not processed due to length error";
    case 0x8220:
      return "PDO length exceeded";
    case 0x8250:
      return "RPDO timeout";
    case 0x8611:
      return "following error";
    default:
      break;
  }
  // CiA 301 groups the codes by their leading hex digit(s).
  switch (error_code & 0xFF00) {
    case 0x2100:
      return "current, device input side";
    case 0x2200:
      return "current inside the device";
    case 0x2300:
      return "current, device output side";
    case 0x3100:
      return "mains voltage";
    case 0x3200:
      return "voltage inside the device";
    case 0x3300:
      return "output voltage";
    case 0x4100:
      return "ambient temperature";
    case 0x4200:
      return "device temperature";
    case 0x6100:
      return "internal software";
    case 0x6200:
      return "user software";
    case 0x6300:
      return "data set";
    case 0x8100:
      return "communication";
    case 0x8200:
      return "protocol error";
    case 0xFF00:
      return "device specific";
    default:
      break;
  }
  switch (error_code & 0xF000) {
    case 0x1000:
      return "generic error";
    case 0x2000:
      return "current";
    case 0x3000:
      return "voltage";
    case 0x4000:
      return "temperature";
    case 0x5000:
      return "device hardware";
    case 0x6000:
      return "device software";
    case 0x7000:
      return "additional modules";
    case 0x8000:
      return "monitoring";
    case 0x9000:
      return "external error";
    case 0xF000:
      return "additional functions";
    default:
      break;
  }
  return "unknown error code";
}

}  // namespace relay::canopen
