#include "relay/can/socketcan_transport.hpp"

#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <boost/asio/buffer.hpp>
#include <boost/asio/write.hpp>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <thread>
#include <utility>

#include "errno_text.hpp"
#include "relay/can/socketcan_frame.hpp"

namespace relay::can {
namespace {

// Owns the socket until it is handed to asio, so every early throw closes it.
class FdGuard {
 public:
  explicit FdGuard(int fd) : fd_(fd) {}
  ~FdGuard() {
    if (fd_ >= 0) ::close(fd_);
  }
  FdGuard(const FdGuard&) = delete;
  FdGuard& operator=(const FdGuard&) = delete;
  int get() const { return fd_; }
  int release() { return std::exchange(fd_, -1); }

 private:
  int fd_;
};

}  // namespace

SocketCanTransport::SocketCanTransport(boost::asio::io_context& io, std::string interface_name)
    : interface_name_(std::move(interface_name)), socket_(io) {}

SocketCanTransport::~SocketCanTransport() {
  close();
}

void SocketCanTransport::open(FrameHandler on_frame, ErrorHandler on_error) {
  if (socket_.is_open()) throw std::logic_error(name() + ": already open");
  if (interface_name_.empty() || interface_name_.size() >= IFNAMSIZ) {
    throw std::runtime_error(name() + ": interface name must be 1 to " +
                             std::to_string(IFNAMSIZ - 1) + " characters");
  }

  FdGuard fd(::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW));
  if (fd.get() < 0) {
    const int error = errno;
    if (error == EAFNOSUPPORT) {
      throw std::runtime_error(
          name() + ": this kernel has no SocketCAN support (socket(PF_CAN): " + errno_text(error) +
          "); load the can/can-raw modules or use an SLCAN adapter "
          "(--can slcan:/dev/ttyACM0)");
    }
    throw std::runtime_error(name() +
                             ": socket(PF_CAN, SOCK_RAW, CAN_RAW) failed: " + errno_text(error));
  }

  ::ifreq request{};
  std::strncpy(request.ifr_name, interface_name_.c_str(), IFNAMSIZ - 1);
  if (::ioctl(fd.get(), SIOCGIFINDEX, &request) < 0) {
    const int error = errno;
    if (error == ENODEV) {
      throw std::runtime_error(name() + ": no network interface named '" + interface_name_ +
                               "' (SIOCGIFINDEX: " + errno_text(error) +
                               "); check 'ip link show', or create a virtual bus with "
                               "'ip link add dev " +
                               interface_name_ + " type vcan'");
    }
    throw std::runtime_error(name() + ": SIOCGIFINDEX failed: " + errno_text(error));
  }

  // Error frames make bus-off and missing acks visible instead of the bus just going quiet.
  const ::can_err_mask_t error_mask = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT |
                                      CAN_ERR_TRX | CAN_ERR_ACK | CAN_ERR_BUSOFF |
                                      CAN_ERR_RESTARTED;
  if (::setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &error_mask, sizeof(error_mask)) <
      0) {
    spdlog::warn("{}: cannot enable error frames: {}", name(), errno_text(errno));
  }

  ::sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = request.ifr_ifindex;
  if (::bind(fd.get(), reinterpret_cast<const ::sockaddr*>(&address), sizeof(address)) < 0) {
    throw std::runtime_error(name() + ": bind to interface index " +
                             std::to_string(request.ifr_ifindex) + " failed: " + errno_text(errno));
  }

  socket_.assign(fd.release());
  on_frame_ = std::move(on_frame);
  on_error_ = std::move(on_error);
  spdlog::info("{}: open (ifindex {})", name(), request.ifr_ifindex);
  start_read();
}

void SocketCanTransport::send(const CanFrame& frame) {
  if (!socket_.is_open()) throw std::logic_error(name() + ": send on a closed transport");
  write_queue_.push_back(to_socketcan_frame(frame));
  if (!writing_) start_write();
}

void SocketCanTransport::close() {
  if (!socket_.is_open()) return;
  if (write_queue_.size() > (writing_ ? 1u : 0u)) flush_blocking(std::chrono::milliseconds(100));
  boost::system::error_code ignored;
  socket_.close(ignored);
  write_queue_.clear();
  writing_ = false;
}

// Frames that send() accepted still go out on close: the last frames before a shutdown are
// typically zero velocities, and dropping them would leave motors turning.
void SocketCanTransport::flush_blocking(std::chrono::milliseconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  const int fd = socket_.native_handle();
  // asio writes speculatively, so the in-flight frame whose handler has not run yet is sent.
  std::size_t next = writing_ ? 1 : 0;
  while (next < write_queue_.size() && std::chrono::steady_clock::now() < deadline) {
    const ssize_t n = ::write(fd, &write_queue_[next], sizeof(::can_frame));
    const int error = n < 0 ? errno : 0;
    if (n == static_cast<ssize_t>(sizeof(::can_frame))) {
      ++next;
    } else if (error == ENOBUFS) {
      // A full interface queue reports ENOBUFS while poll still says writable: wait a little.
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    } else if (error == EAGAIN || error == EINTR) {
      ::pollfd pfd{fd, POLLOUT, 0};
      ::poll(&pfd, 1, 1);
    } else {
      break;
    }
  }
  if (next < write_queue_.size()) {
    spdlog::warn("{}: closing with {} queued frame(s) unsent", name(), write_queue_.size() - next);
  }
}

void SocketCanTransport::start_read() {
  socket_.async_read_some(
      boost::asio::buffer(&read_buffer_, sizeof(read_buffer_)),
      [this, alive = std::weak_ptr<int>(lifetime_)](const boost::system::error_code& ec,
                                                    std::size_t bytes) {
        if (alive.expired() || ec == boost::asio::error::operation_aborted) return;
        if (ec) {
          fail(ec, name() + ": read failed: " + ec.message());
          return;
        }
        if (bytes != sizeof(read_buffer_)) {
          // CAN FD frames only arrive after CAN_RAW_FD_FRAMES, which is never set.
          report(std::make_error_code(std::errc::bad_message),
                 name() + ": short read of " + std::to_string(bytes) + " bytes");
        } else {
          const auto received = from_socketcan_frame(read_buffer_);
          switch (received.kind) {
            case SocketCanReceived::Kind::kFrame:
              if (on_frame_) on_frame_(received.frame);
              break;
            case SocketCanReceived::Kind::kErrorFrame:
              report(std::make_error_code(std::errc::io_error),
                     name() + ": bus error frame: " + describe_error_frame(read_buffer_));
              break;
            case SocketCanReceived::Kind::kInvalid:
              report(
                  std::make_error_code(std::errc::bad_message),
                  name() + ": frame with len " + std::to_string(read_buffer_.len) + " > 8 dropped");
              break;
          }
        }
        if (socket_.is_open()) start_read();
      });
}

void SocketCanTransport::start_write() {
  if (write_queue_.empty() || !socket_.is_open()) {
    writing_ = false;
    return;
  }
  writing_ = true;
  boost::asio::async_write(
      socket_, boost::asio::buffer(&write_queue_.front(), sizeof(::can_frame)),
      [this, alive = std::weak_ptr<int>(lifetime_)](const boost::system::error_code& ec,
                                                    std::size_t) {
        if (alive.expired() || ec == boost::asio::error::operation_aborted) return;
        if (ec) {
          const auto frame = from_socketcan_frame(write_queue_.front()).frame;
          if (ec == boost::system::errc::no_buffer_space) {
            // The interface tx queue is full (typically: no other node acks, nothing leaves).
            // The frame is lost but the socket is still usable.
            report(std::make_error_code(std::errc::no_buffer_space),
                   name() + ": tx queue full, dropped " + to_string(frame));
          } else {
            fail(ec, name() + ": write of " + to_string(frame) + " failed: " + ec.message());
            return;
          }
        }
        write_queue_.pop_front();
        start_write();
      });
}

void SocketCanTransport::report(const std::error_code& ec, const std::string& what) {
  spdlog::warn("{}", what);
  if (on_error_) on_error_(ec, what);
}

void SocketCanTransport::fail(const std::error_code& ec, const std::string& what) {
  spdlog::error("{}", what);
  close();
  if (on_error_) on_error_(ec, what);
}

}  // namespace relay::can
