#include "serial_line.hpp"

#include <termios.h>

#include <cerrno>
#include <system_error>

namespace relay::firmata::detail {
namespace {

std::string errno_text() {
  return std::error_code(errno, std::system_category()).message();
}

}  // namespace

std::string open_serial_line(boost::asio::serial_port& port, const std::string& device,
                             std::uint32_t baud_rate) {
  boost::system::error_code ec;
  port.open(device, ec);
  if (ec) return "cannot open " + device + ": " + ec.message();

  const auto failed = [&port](std::string why) {
    boost::system::error_code ignored;
    port.close(ignored);
    return why;
  };
  const int fd = port.native_handle();
  termios attributes{};
  if (::tcgetattr(fd, &attributes) != 0) {
    return failed(device + " is not a serial line (tcgetattr: " + errno_text() + ")");
  }
  // Raw: no echo, no line editing, no CR/LF translation, no signals from bytes such as 0x03;
  // Firmata is binary, and StandardFirmata sends every byte value.
  ::cfmakeraw(&attributes);
  attributes.c_cflag |= CLOCAL | CREAD;
  attributes.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS | CSTOPB | PARENB);
  if (::tcsetattr(fd, TCSANOW, &attributes) != 0) {
    return failed("cannot set raw mode on " + device + ": " + errno_text());
  }
  using boost::asio::serial_port_base;
  port.set_option(serial_port_base::baud_rate(baud_rate), ec);
  if (ec) {
    return failed("cannot set " + std::to_string(baud_rate) + " baud on " + device + ": " +
                  ec.message());
  }
  port.set_option(serial_port_base::character_size(8), ec);
  if (!ec) port.set_option(serial_port_base::parity(serial_port_base::parity::none), ec);
  if (!ec) port.set_option(serial_port_base::stop_bits(serial_port_base::stop_bits::one), ec);
  if (!ec) {
    port.set_option(serial_port_base::flow_control(serial_port_base::flow_control::none), ec);
  }
  if (ec) return failed("cannot set 8N1 without flow control on " + device + ": " + ec.message());
  // Bytes from before the open belong to no reply of this session.
  ::tcflush(fd, TCIFLUSH);
  return {};
}

}  // namespace relay::firmata::detail
