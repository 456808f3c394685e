#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include "relay/can/can_frame.hpp"
#include "relay/can/slcan_codec.hpp"

namespace relay::sim_drive {

struct SlcanAdapterConfig {
  std::uint8_t hardware_version = 0x10;
  std::uint8_t software_version = 0x13;
  std::string serial_number = "SIM1";
  // Lawicel CANUSB acknowledges a transmitted frame with "z\r" (t/r) or "Z\r" (T/R); some
  // clones send a bare "\r". Off = bare "\r".
  bool transmit_ack_z = true;
  std::uint32_t default_bitrate_bps = 500'000;  // in effect until an Sn command
};

// What a Lawicel-protocol USB-CAN adapter does with the serial line, without the serial line:
// bytes from the host in, reply bytes out, frames to transmit handed to on_transmit, and
// frames from the bus rendered as lines for the host while the channel is open.
// The line syntax is relay::can::slcan's (shared with SlcanTransport).
class SlcanAdapter {
 public:
  using TransmitHandler = std::function<void(const can::CanFrame&)>;

  explicit SlcanAdapter(TransmitHandler on_transmit, SlcanAdapterConfig config = {});

  // Bytes as read from the serial line (any chunking). Returns the bytes to write back:
  // '\r' ok, '\a' error, "z\r"/"Z\r" after a transmit, "Vhhss\r", "Nxxxx\r", "Fxx\r".
  std::string feed(std::string_view bytes);
  // A frame on the bus, as the line for the host; nullopt while the channel is closed.
  std::optional<std::string> frame_to_host(const can::CanFrame& frame) const;

  bool is_open() const { return open_; }
  bool listen_only() const { return listen_only_; }
  std::uint32_t bitrate_bps() const { return bitrate_bps_; }
  bool timestamps() const { return timestamps_; }

 private:
  std::string handle_line(const can::slcan::Line& line);

  TransmitHandler on_transmit_;
  SlcanAdapterConfig config_;
  can::slcan::LineSplitter splitter_;
  bool open_ = false;
  bool listen_only_ = false;
  bool timestamps_ = false;
  std::uint32_t bitrate_bps_;
};

}  // namespace relay::sim_drive
