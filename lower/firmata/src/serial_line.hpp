#pragma once

#include <boost/asio/serial_port.hpp>
#include <cstdint>
#include <string>

namespace relay::firmata::detail {

// Opens `device` on `port` as a raw 8N1 line at `baud_rate`, without flow control, with whatever
// the kernel buffered before the open dropped. Returns an empty string on success, else the one
// line saying which step failed and why (the port is closed again then).
std::string open_serial_line(boost::asio::serial_port& port, const std::string& device,
                             std::uint32_t baud_rate);

}  // namespace relay::firmata::detail
