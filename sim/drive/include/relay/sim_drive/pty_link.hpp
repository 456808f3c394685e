#pragma once

#include <array>
#include <boost/asio/io_context.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

namespace relay::sim_drive {

// The device end of a pseudo-terminal: the slave side is what a host program opens as its
// serial port (/dev/pts/N, optionally reached through a symlink such as
// /tmp/relay-slcan.link).
//
// It behaves like the USB side of an adapter: bytes only flow while a host has the port
// open. The slave is set to raw mode once at creation (the setting persists), so the line
// discipline neither echoes nor rewrites '\r'. The slave is not kept open here, so that a
// host closing the port shows up as EIO on the master; whatever the host left unread is then
// discarded, as a USB adapter's buffers are lost with the port, instead of being served to
// the next session as if it were a reply to its commands. While no host is attached, writes
// are dropped and the master is polled for the host to come back.
class PtyLink {
 public:
  using BytesHandler = std::function<void(std::string_view bytes)>;

  // Creates the pty and, when link_path is not empty, the symlink to its slave (replacing an
  // existing symlink, refusing any other file). Throws std::runtime_error with the failing
  // call and errno text.
  PtyLink(boost::asio::io_context& io, std::string link_path);
  ~PtyLink();
  PtyLink(const PtyLink&) = delete;
  PtyLink& operator=(const PtyLink&) = delete;

  const std::string& slave_path() const { return slave_path_; }
  const std::string& link_path() const { return link_path_; }
  bool host_attached() const { return host_attached_; }

  void start(BytesHandler on_bytes);
  // Queues bytes for the host; written in order. Dropped while no host has the port open.
  void write(std::string bytes);
  void close();

 private:
  void wait_for_host();
  void read_more();
  void write_more();
  void host_detached();

  boost::asio::posix::stream_descriptor master_;
  boost::asio::steady_timer host_poll_timer_;
  std::string slave_path_;
  std::string link_path_;
  BytesHandler on_bytes_;
  std::array<char, 512> buffer_{};
  std::deque<std::string> outbox_;
  bool writing_ = false;
  bool host_attached_ = false;
  std::shared_ptr<int> alive_;
};

}  // namespace relay::sim_drive
