#pragma once

#include <linux/can.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>
#include <chrono>
#include <deque>
#include <memory>
#include <string>

#include "relay/can/can_transport.hpp"

namespace relay::can {

// A CAN_RAW socket bound to one network interface (can0, vcan0, ...). Bus error frames are
// requested from the kernel and reported through on_error without closing the socket.
class SocketCanTransport final : public CanTransport {
 public:
  SocketCanTransport(boost::asio::io_context& io, std::string interface_name);
  ~SocketCanTransport() override;

  SocketCanTransport(const SocketCanTransport&) = delete;
  SocketCanTransport& operator=(const SocketCanTransport&) = delete;

  // Throws std::runtime_error naming the interface when the kernel has no SocketCAN
  // (EAFNOSUPPORT), the interface does not exist, or bind fails.
  void open(FrameHandler on_frame, ErrorHandler on_error) override;
  void send(const CanFrame& frame) override;
  using CanTransport::send;  // a batch is one write per frame: CAN_RAW takes one frame a write
  // Hands the frames still queued to the kernel (for at most 100 ms, so a bus where nothing
  // leaves cannot hold it up), then closes the socket.
  void close() override;
  std::string name() const override { return "socketcan:" + interface_name_; }

 private:
  void start_read();
  void start_write();
  void flush_blocking(std::chrono::milliseconds limit);
  // A per-frame problem: reported, reception goes on.
  void report(const std::error_code& ec, const std::string& what);
  // A device problem: reported, the transport closes itself.
  void fail(const std::error_code& ec, const std::string& what);

  std::string interface_name_;
  boost::asio::posix::stream_descriptor socket_;
  FrameHandler on_frame_;
  ErrorHandler on_error_;
  ::can_frame read_buffer_{};
  std::deque<::can_frame> write_queue_;
  bool writing_ = false;
  // Completion handlers hold a weak_ptr to this so that none touches a destroyed transport.
  std::shared_ptr<int> lifetime_ = std::make_shared<int>(0);
};

}  // namespace relay::can
