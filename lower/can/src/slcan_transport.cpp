#include "relay/can/slcan_transport.hpp"

#include <poll.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <boost/asio/buffer.hpp>
#include <boost/asio/write.hpp>
#include <cerrno>
#include <stdexcept>

#include "errno_text.hpp"

namespace relay::can {
namespace {

using Clock = std::chrono::steady_clock;

// "t60182B..." without the terminator, for messages.
std::string printable(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return std::string(line);
}

std::error_code to_std(const boost::system::error_code& ec) {
  if (ec == boost::asio::error::eof) return std::make_error_code(std::errc::io_error);
  return std::error_code(ec.value(), std::system_category());
}

int remaining_ms(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  return left.count() > 0 ? static_cast<int>(left.count()) : 0;
}

}  // namespace

SlcanTransport::SlcanTransport(boost::asio::io_context& io, std::string device,
                               SlcanOptions options)
    : device_(std::move(device)), options_(options), port_(io), reply_timer_(io) {
  if (!slcan::bitrate_index(options_.bitrate_bps)) {
    throw std::invalid_argument(name() + ": bitrate " + std::to_string(options_.bitrate_bps) +
                                " is not one of 10k,20k,50k,100k,125k,250k,500k,800k,1M");
  }
}

SlcanTransport::~SlcanTransport() {
  close();
}

std::string SlcanTransport::name() const {
  return "slcan:" + device_ + "@" + std::to_string(options_.bitrate_bps);
}

void SlcanTransport::open(FrameHandler on_frame, ErrorHandler on_error) {
  if (port_.is_open()) throw std::logic_error(name() + ": already open");
  boost::system::error_code ec;
  port_.open(device_, ec);
  if (ec) throw std::runtime_error(name() + ": cannot open " + device_ + ": " + ec.message());
  // The line settings matter only for real UARTs; USB CDC adapters ignore them.
  using boost::asio::serial_port_base;
  const auto set = [this](const auto& option, const char* what) {
    boost::system::error_code option_ec;
    port_.set_option(option, option_ec);
    if (option_ec) spdlog::warn("{}: cannot set {}: {}", name(), what, option_ec.message());
  };
  set(serial_port_base::baud_rate(115200), "baud rate");
  set(serial_port_base::character_size(8), "character size");
  set(serial_port_base::parity(serial_port_base::parity::none), "parity");
  set(serial_port_base::stop_bits(serial_port_base::stop_bits::one), "stop bits");
  set(serial_port_base::flow_control(serial_port_base::flow_control::none), "flow control");

  try {
    // A channel left open by a previous run would reject S<n>; C fails harmlessly when closed.
    command_blocking(slcan::kCloseCommand, false);
    command_blocking(slcan::bitrate_command(options_.bitrate_bps), true);
    if (options_.disable_timestamps) command_blocking(slcan::timestamps_command(false), false);
    command_blocking(slcan::kOpenCommand, true);
  } catch (...) {
    port_.close(ec);
    receiver_.reset();
    throw;
  }

  on_frame_ = std::move(on_frame);
  on_error_ = std::move(on_error);
  spdlog::info("{}: open", name());
  start_read();
  pump();
}

// Runs before the port is handed to asio's reactor, so plain poll/read/write are safe here.
void SlcanTransport::command_blocking(std::string_view command, bool error_is_fatal) {
  const int fd = port_.native_handle();
  const auto deadline = Clock::now() + options_.reply_timeout;
  const std::string shown = printable(command);

  std::size_t written = 0;
  while (written < command.size()) {
    ::pollfd pfd{fd, POLLOUT, 0};
    if (::poll(&pfd, 1, remaining_ms(deadline)) <= 0) {
      throw std::runtime_error(name() + ": cannot write '" + shown + "' within " +
                               std::to_string(options_.reply_timeout.count()) + " ms");
    }
    const ssize_t n = ::write(fd, command.data() + written, command.size() - written);
    if (n < 0 && errno != EAGAIN && errno != EINTR) {
      throw std::runtime_error(name() + ": writing '" + shown + "' failed: " + errno_text(errno));
    }
    if (n > 0) written += static_cast<std::size_t>(n);
  }
  if (!options_.adapter_replies) return;

  receiver_.expect_reply(std::string(command));
  for (;;) {
    ::pollfd pfd{fd, POLLIN, 0};
    const int ready = ::poll(&pfd, 1, remaining_ms(deadline));
    if (ready == 0) {
      throw std::runtime_error(name() + ": adapter did not answer '" + shown + "' within " +
                               std::to_string(options_.reply_timeout.count()) +
                               " ms (is this an SLCAN adapter, and is it powered?)");
    }
    char c = 0;
    // One byte at a time: nothing after the reply may be consumed before asio takes over.
    const ssize_t n = ready > 0 ? ::read(fd, &c, 1) : -1;
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) {
      throw std::runtime_error(name() + ": reading the reply to '" + shown +
                               "' failed: " + (n == 0 ? "end of file" : errno_text(errno)));
    }
    if (n < 0) continue;
    using Kind = slcan::ReceiverEvent::Kind;
    for (const auto& event : receiver_.feed(std::string_view(&c, 1))) {
      switch (event.kind) {
        case Kind::kMalformed:
          spdlog::warn("{}: ignoring malformed line while sending '{}': {}", name(), shown,
                       event.description);
          continue;
        case Kind::kFrame:
          spdlog::debug("{}: discarding {} received before the channel was opened", name(),
                        to_string(event.frame));
          continue;
        case Kind::kRejected:
          if (error_is_fatal) {
            throw std::runtime_error(name() + ": adapter rejected '" + shown + "' (BEL reply)");
          }
          spdlog::debug("{}: adapter rejected '{}' (BEL), ignored", name(), shown);
          return;
        case Kind::kAccepted:
          return;
        case Kind::kUnsolicitedReply:
        case Kind::kUnsolicitedError:
          continue;  // cannot happen: this command awaits its reply
      }
    }
  }
}

void SlcanTransport::send(const CanFrame& frame) {
  if (!port_.is_open()) throw std::logic_error(name() + ": send on a closed transport");
  queue_.push_back(slcan::encode_frame(frame));
  pump();
}

void SlcanTransport::send(std::span<const CanFrame> frames) {
  if (!port_.is_open()) throw std::logic_error(name() + ": send on a closed transport");
  for (const CanFrame& frame : frames) queue_.push_back(slcan::encode_frame(frame));
  pump();
}

void SlcanTransport::close() {
  if (!port_.is_open()) return;
  bool cut_short = writing_;
  if (!queue_.empty()) cut_short = !drain_blocking(Clock::now() + options_.reply_timeout);
  // Best effort: leave the adapter off the bus so it does not keep acknowledging frames. If a line
  // was cut short mid-write, '\r' first ends it as garbage rather than letting "C" complete it.
  const std::string_view bye = cut_short ? std::string_view("\rC\r") : slcan::kCloseCommand;
  [[maybe_unused]] const ssize_t ignored_result =
      ::write(port_.native_handle(), bye.data(), bye.size());
  boost::system::error_code ignored;
  reply_timer_.cancel();
  port_.close(ignored);
  queue_.clear();
  writing_ = false;
  write_buffer_.clear();
  receiver_.reset();
  spdlog::info("{}: closed", name());
}

// Frames that send() accepted still go out on close: the last frames before a shutdown are
// typically zero velocities, and dropping them would leave motors turning. The lines go back to
// back and their replies are awaited (so "C" cannot close the channel under them), all within
// one deadline so that a dead adapter cannot hold up the close. Received frames are dropped.
bool SlcanTransport::drain_blocking(Clock::time_point deadline) {
  const int fd = port_.native_handle();
  // asio writes speculatively, so an in-flight line whose handler has not run yet is complete.
  std::string out;
  for (const std::string& line : queue_) out += line;
  const std::size_t queued = queue_.size();
  if (options_.adapter_replies) {
    for (std::string& line : queue_) receiver_.expect_reply(std::move(line));
  }
  queue_.clear();

  std::size_t written = 0;
  while (written < out.size()) {
    ::pollfd pfd{fd, POLLOUT, 0};
    if (::poll(&pfd, 1, remaining_ms(deadline)) <= 0) break;
    const ssize_t n = ::write(fd, out.data() + written, out.size() - written);
    if (n < 0 && errno != EAGAIN && errno != EINTR) break;
    if (n > 0) written += static_cast<std::size_t>(n);
  }
  if (written < out.size()) {
    spdlog::warn("{}: closing with {} of {} queued bytes unsent", name(), out.size() - written,
                 out.size());
    return false;
  }
  if (!options_.adapter_replies) return true;

  char buffer[256];
  while (!receiver_.awaiting().empty()) {
    ::pollfd pfd{fd, POLLIN, 0};
    if (::poll(&pfd, 1, remaining_ms(deadline)) <= 0) break;
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) break;
    if (n < 0) continue;
    // Only the attribution matters now: received frames and rejections are dropped.
    receiver_.feed(std::string_view(buffer, static_cast<std::size_t>(n)));
  }
  if (!receiver_.awaiting().empty()) {
    spdlog::warn("{}: closing without the adapter's reply to {} line(s) ({} were queued)", name(),
                 receiver_.awaiting().size(), queued);
  }
  return true;
}

void SlcanTransport::pump() {
  // One async_write at a time; it carries every queued line the in-flight window allows.
  if (writing_ || queue_.empty() || !port_.is_open()) return;
  const std::size_t window = std::max<std::size_t>(options_.max_in_flight, 1);
  if (options_.adapter_replies && receiver_.awaiting().size() >= window) return;
  write_buffer_.clear();
  while (!queue_.empty() && (!options_.adapter_replies || receiver_.awaiting().size() < window)) {
    write_buffer_ += queue_.front();
    last_sent_ = queue_.front();
    if (options_.adapter_replies) receiver_.expect_reply(std::move(queue_.front()));
    queue_.pop_front();
  }
  writing_ = true;
  // The timer covers write and reply: a reply can be read before the write handler runs.
  if (options_.adapter_replies && receiver_.awaiting().size() == 1) arm_reply_timer();

  boost::asio::async_write(port_, boost::asio::buffer(write_buffer_),
                           [this, alive = std::weak_ptr<int>(lifetime_)](
                               const boost::system::error_code& ec, std::size_t) {
                             if (alive.expired() || ec == boost::asio::error::operation_aborted)
                               return;
                             writing_ = false;
                             if (ec) {
                               fail(to_std(ec),
                                    name() + ": serial port write failed: " + ec.message());
                               return;
                             }
                             pump();
                           });
}

// Runs for the oldest line awaiting its reply; each reply re-arms it for the next one.
void SlcanTransport::arm_reply_timer() {
  const std::uint64_t sequence = ++reply_sequence_;
  reply_timer_.expires_after(options_.reply_timeout);
  reply_timer_.async_wait(
      [this, alive = std::weak_ptr<int>(lifetime_), sequence](const boost::system::error_code& ec) {
        if (alive.expired() || ec || receiver_.awaiting().empty() || sequence != reply_sequence_)
          return;
        // A reply that never came makes every later one unattributable: all lines awaiting a
        // reply are reported, and the replies that may still arrive count as unsolicited.
        const std::deque<std::string> unanswered = receiver_.take_awaiting();
        for (const std::string& line : unanswered) {
          report(std::make_error_code(std::errc::timed_out),
                 name() + ": no reply to '" + printable(line) + "' within " +
                     std::to_string(options_.reply_timeout.count()) + " ms");
          if (!port_.is_open()) return;  // a handler closed the transport
        }
        pump();
      });
}

void SlcanTransport::start_read() {
  port_.async_read_some(
      boost::asio::buffer(read_buffer_),
      [this, alive = std::weak_ptr<int>(lifetime_)](const boost::system::error_code& ec,
                                                    std::size_t bytes) {
        if (alive.expired() || ec == boost::asio::error::operation_aborted) return;
        if (ec) {
          fail(to_std(ec),
               name() + ": serial port read failed: " + ec.message() + " (adapter unplugged?)");
          return;
        }
        for (const auto& event : receiver_.feed(std::string_view(read_buffer_.data(), bytes))) {
          handle_event(event);
          if (!port_.is_open()) return;  // a handler closed the transport
        }
        start_read();
      });
}

void SlcanTransport::handle_event(const slcan::ReceiverEvent& event) {
  using Kind = slcan::ReceiverEvent::Kind;
  switch (event.kind) {
    case Kind::kFrame:
      if (on_frame_) on_frame_(event.frame);
      return;
    case Kind::kMalformed:
      report(std::make_error_code(std::errc::bad_message),
             name() + ": malformed line from adapter: " + event.description);
      return;
    case Kind::kUnsolicitedError:
      // Without replies expected, a BEL cannot be matched to the line it rejects.
      report(std::make_error_code(std::errc::protocol_error),
             name() + ": unsolicited error (BEL) from adapter" +
                 (last_sent_.empty() ? std::string()
                                     : " (last line sent: '" + printable(last_sent_) + "')"));
      return;
    case Kind::kUnsolicitedReply:
      spdlog::debug("{}: unsolicited reply '{}' from adapter", name(), event.line);
      return;
    case Kind::kAccepted:
    case Kind::kRejected:
      on_reply(event.kind == Kind::kRejected, event.line);
      return;
  }
}

void SlcanTransport::on_reply(bool rejected, const std::string& line) {
  if (receiver_.awaiting().empty()) {
    ++reply_sequence_;
    reply_timer_.cancel();
  } else {
    arm_reply_timer();
  }
  if (rejected) {
    report(std::make_error_code(std::errc::protocol_error),
           name() + ": adapter rejected '" + printable(line) +
               "' (BEL reply: bus off, tx buffer full, or channel closed)");
    if (!port_.is_open()) return;
  }
  pump();
}

void SlcanTransport::report(const std::error_code& ec, const std::string& what) {
  spdlog::warn("{}", what);
  if (on_error_) on_error_(ec, what);
}

void SlcanTransport::fail(const std::error_code& ec, const std::string& what) {
  spdlog::error("{}", what);
  close();
  if (on_error_) on_error_(ec, what);
}

}  // namespace relay::can
