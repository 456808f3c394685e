#include "relay/can/socketcan_frame.hpp"

#include <linux/can/error.h>

#include <cstring>
#include <stdexcept>

namespace relay::can {

::can_frame to_socketcan_frame(const CanFrame& frame) {
  const std::uint32_t max_id = frame.extended ? CanFrame::kMaxExtendedId : CanFrame::kMaxStandardId;
  if (frame.id > max_id || frame.dlc > CAN_MAX_DLEN) {
    throw std::invalid_argument("socketcan: cannot send frame " + to_string(frame) +
                                ": identifier or dlc out of range");
  }
  ::can_frame kernel_frame;
  std::memset(&kernel_frame, 0, sizeof(kernel_frame));
  kernel_frame.can_id = frame.id;
  if (frame.extended) kernel_frame.can_id |= CAN_EFF_FLAG;
  if (frame.remote) kernel_frame.can_id |= CAN_RTR_FLAG;
  kernel_frame.len = frame.dlc;
  if (!frame.remote) std::memcpy(kernel_frame.data, frame.data.data(), frame.dlc);
  return kernel_frame;
}

SocketCanReceived from_socketcan_frame(const ::can_frame& kernel_frame) {
  SocketCanReceived received;
  if (kernel_frame.can_id & CAN_ERR_FLAG) {
    received.kind = SocketCanReceived::Kind::kErrorFrame;
    received.error_class = kernel_frame.can_id & CAN_ERR_MASK;
    return received;
  }
  if (kernel_frame.len > CAN_MAX_DLEN) {
    received.kind = SocketCanReceived::Kind::kInvalid;
    return received;
  }
  CanFrame& frame = received.frame;
  frame.extended = (kernel_frame.can_id & CAN_EFF_FLAG) != 0;
  frame.remote = (kernel_frame.can_id & CAN_RTR_FLAG) != 0;
  frame.id = kernel_frame.can_id & (frame.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  frame.dlc = kernel_frame.len;
  if (!frame.remote) std::memcpy(frame.data.data(), kernel_frame.data, frame.dlc);
  return received;
}

std::string describe_error_frame(const ::can_frame& kernel_frame) {
  const std::uint32_t error_class = kernel_frame.can_id & CAN_ERR_MASK;
  std::string text;
  const auto add = [&text](const char* what) {
    if (!text.empty()) text += ", ";
    text += what;
  };
  if (error_class & CAN_ERR_TX_TIMEOUT) add("tx timeout");
  if (error_class & CAN_ERR_LOSTARB) add("lost arbitration");
  if (error_class & CAN_ERR_CRTL) {
    const std::uint8_t detail = kernel_frame.data[1];
    if (detail & CAN_ERR_CRTL_RX_OVERFLOW) add("controller problem (rx overflow)");
    if (detail & CAN_ERR_CRTL_TX_OVERFLOW) add("controller problem (tx overflow)");
    if (detail & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) add("error warning level");
    if (detail & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) add("error passive");
    if (detail & CAN_ERR_CRTL_ACTIVE) add("back to error active");
    if ((detail & 0x7F) == 0) add("controller problem");
  }
  if (error_class & CAN_ERR_PROT) add("protocol violation");
  if (error_class & CAN_ERR_TRX) add("transceiver problem");
  if (error_class & CAN_ERR_ACK) add("no ack on transmission (is any other node on the bus?)");
  if (error_class & CAN_ERR_BUSOFF) add("bus-off");
  if (error_class & CAN_ERR_BUSERROR) add("bus error");
  if (error_class & CAN_ERR_RESTARTED) add("controller restarted");
  if (text.empty()) text = "unspecified error frame";
  return text;
}

}  // namespace relay::can
