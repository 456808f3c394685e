#include "relay/sim_drive/pty_link.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <boost/asio/write.hpp>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace relay::sim_drive {
namespace {

constexpr std::chrono::milliseconds kHostPollPeriod{10};

[[noreturn]] void throw_errno(const std::string& what) {
  throw std::runtime_error("pty: " + what + ": " + std::strerror(errno));
}

int open_master() {
  const int fd = ::posix_openpt(O_RDWR | O_NOCTTY);
  if (fd < 0) throw_errno("posix_openpt");
  if (::grantpt(fd) != 0 || ::unlockpt(fd) != 0) {
    const int saved = errno;
    ::close(fd);
    errno = saved;
    throw_errno("grantpt/unlockpt");
  }
  return fd;
}

}  // namespace

PtyLink::PtyLink(boost::asio::io_context& io, std::string link_path)
    : master_(io),
      host_poll_timer_(io),
      link_path_(std::move(link_path)),
      alive_(std::make_shared<int>(0)) {
  const int master_fd = open_master();
  master_.assign(master_fd);

  std::array<char, 128> name{};
  if (::ptsname_r(master_fd, name.data(), name.size()) != 0) throw_errno("ptsname_r");
  slave_path_ = name.data();

  const int slave_fd = ::open(slave_path_.c_str(), O_RDWR | O_NOCTTY);
  if (slave_fd < 0) throw_errno("open " + slave_path_);
  termios attributes{};
  const bool configured =
      ::tcgetattr(slave_fd, &attributes) == 0 &&
      (::cfmakeraw(&attributes), ::tcsetattr(slave_fd, TCSANOW, &attributes) == 0);
  const int saved = errno;
  ::close(slave_fd);
  if (!configured) {
    errno = saved;
    throw_errno("raw mode on " + slave_path_);
  }

  if (!link_path_.empty()) {
    struct stat existing {};
    if (::lstat(link_path_.c_str(), &existing) == 0) {
      if (!S_ISLNK(existing.st_mode)) {
        throw std::runtime_error("pty: " + link_path_ +
                                 " exists and is not a symlink; refusing to replace it");
      }
      if (::unlink(link_path_.c_str()) != 0) throw_errno("unlink " + link_path_);
    }
    if (::symlink(slave_path_.c_str(), link_path_.c_str()) != 0) {
      throw_errno("symlink " + link_path_ + " -> " + slave_path_);
    }
  }
}

PtyLink::~PtyLink() {
  alive_.reset();
  close();
  if (!link_path_.empty()) {
    // Remove the link only if it still points at our slave; another instance may own it now.
    std::array<char, 256> target{};
    const ssize_t length = ::readlink(link_path_.c_str(), target.data(), target.size() - 1);
    if (length > 0 && std::string(target.data(), static_cast<std::size_t>(length)) == slave_path_) {
      ::unlink(link_path_.c_str());
    }
  }
}

void PtyLink::close() {
  boost::system::error_code ignored;
  host_poll_timer_.cancel();
  master_.cancel(ignored);
  master_.close(ignored);
  host_attached_ = false;
  outbox_.clear();
}

void PtyLink::start(BytesHandler on_bytes) {
  on_bytes_ = std::move(on_bytes);
  wait_for_host();
}

void PtyLink::wait_for_host() {
  if (!master_.is_open()) return;
  // Without a slave open the master reports POLLHUP; it clears when the host opens the port.
  pollfd descriptor{master_.native_handle(), POLLIN, 0};
  if (::poll(&descriptor, 1, 0) >= 0 && (descriptor.revents & POLLHUP) == 0) {
    host_attached_ = true;
    spdlog::debug("pty {}: host attached", slave_path_);
    read_more();
    write_more();
    return;
  }
  host_poll_timer_.expires_after(kHostPollPeriod);
  host_poll_timer_.async_wait(
      [this, alive = std::weak_ptr<int>(alive_)](const boost::system::error_code& ec) {
        if (!ec && !alive.expired()) wait_for_host();
      });
}

void PtyLink::host_detached() {
  if (!host_attached_) return;
  host_attached_ = false;
  spdlog::debug("pty {}: host detached", slave_path_);
  // Drop what the host left unread: open the slave for a moment and flush its input queue.
  const int slave_fd = ::open(slave_path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  if (slave_fd >= 0) {
    ::tcflush(slave_fd, TCIFLUSH);
    ::close(slave_fd);
  }
  if (outbox_.size() > (writing_ ? 1u : 0u)) outbox_.resize(writing_ ? 1 : 0);
  wait_for_host();
}

void PtyLink::read_more() {
  master_.async_read_some(boost::asio::buffer(buffer_),
                          [this, alive = std::weak_ptr<int>(alive_)](
                              const boost::system::error_code& ec, std::size_t count) {
                            if (alive.expired() || ec == boost::asio::error::operation_aborted)
                              return;
                            if (ec) {
                              // EIO: the last slave descriptor was closed, i.e. the host let go of
                              // the port.
                              if (ec.value() != EIO) {
                                spdlog::error("pty {}: read failed: {}", slave_path_, ec.message());
                              }
                              host_detached();
                              return;
                            }
                            if (on_bytes_) on_bytes_(std::string_view(buffer_.data(), count));
                            read_more();
                          });
}

void PtyLink::write(std::string bytes) {
  if (bytes.empty() || !master_.is_open() || !host_attached_) return;
  outbox_.push_back(std::move(bytes));
  if (!writing_) write_more();
}

void PtyLink::write_more() {
  if (outbox_.empty() || !host_attached_) {
    writing_ = false;
    return;
  }
  writing_ = true;
  boost::asio::async_write(
      master_, boost::asio::buffer(outbox_.front()),
      [this, alive = std::weak_ptr<int>(alive_)](const boost::system::error_code& ec, std::size_t) {
        if (alive.expired() || ec == boost::asio::error::operation_aborted) return;
        writing_ = false;
        if (!outbox_.empty()) outbox_.pop_front();
        if (ec) {
          if (ec.value() != EIO) {
            spdlog::error("pty {}: write failed: {}", slave_path_, ec.message());
          }
          return;  // the read side notices the detach and flushes
        }
        write_more();
      });
}

}  // namespace relay::sim_drive
