#include "relay/sim_laser/laser_simulator.hpp"

#include <spdlog/spdlog.h>

#include <boost/asio/awaitable.hpp>
#include <boost/asio/co_spawn.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/redirect_error.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/use_awaitable.hpp>
#include <boost/asio/write.hpp>
#include <deque>
#include <map>
#include <set>
#include <stdexcept>

#include "relay/laser/coroutine_errors.hpp"
#include "relay/sim_laser/scip_line_framer.hpp"

namespace relay::sim_laser {

namespace asio = boost::asio;
using asio::awaitable;
using asio::ip::tcp;

namespace {
const relay::laser::LogIfEscaped log_if_escaped{"sim-laser"};
}  // namespace

struct Session;

struct LaserSimulator::Impl : std::enable_shared_from_this<Impl> {
  Impl(asio::io_context& io_context, ScanSource s, LaserSimulatorOptions o)
      : io(io_context),
        source(std::move(s)),
        options(std::move(o)),
        acceptor(io),
        clock(power_on()) {}

  asio::io_context& io;
  ScanSource source;
  LaserSimulatorOptions options;
  tcp::acceptor acceptor;
  SensorClock clock;
  std::set<std::shared_ptr<Session>> sessions;
  bool stopped = false;
  std::uint16_t bound_port = 0;
  std::uint64_t accepted = 0;
  std::uint64_t scans = 0;
  std::uint64_t dropped = 0;
  std::uint64_t reboot_count = 0;
  std::map<std::string, std::uint64_t, std::less<>> commands;

  SensorClock power_on() const {
    return SensorClock(options.clock_start_ms, options.clock_drift_ppm, options.scan_period);
  }
  std::uint32_t timestamp_ms() const {
    return clock.timestamp_at(std::chrono::steady_clock::now());
  }

  awaitable<void> accept_loop();
  void reboot(const Session* requester);
  void stop();
};

namespace {
awaitable<void> sleep_until(const asio::any_io_executor& executor,
                            std::chrono::steady_clock::time_point when) {
  asio::steady_timer timer(executor);
  timer.expires_at(when);
  boost::system::error_code ec;
  co_await timer.async_wait(asio::redirect_error(asio::use_awaitable, ec));
}
}  // namespace

struct Session : std::enable_shared_from_this<Session> {
  // Lines received while a single scan is being answered wait here (the sensor answers in
  // order); past this many the reader stops reading, and TCP holds the rest.
  static constexpr std::size_t kMaxPendingLines = 64;

  Session(std::shared_ptr<LaserSimulator::Impl> owner, tcp::socket s)
      : sim(std::move(owner)),
        socket(std::move(s)),
        wake_writer(socket.get_executor()),
        wake_reader(socket.get_executor()),
        responder(sim->options.identity) {
    wake_writer.expires_at(std::chrono::steady_clock::time_point::max());
    wake_reader.expires_at(std::chrono::steady_clock::time_point::max());
  }

  std::shared_ptr<LaserSimulator::Impl> sim;
  tcp::socket socket;
  asio::steady_timer wake_writer;  // cancelled to signal "queue not empty"
  asio::steady_timer wake_reader;  // cancelled to signal "pending lines drained"
  std::deque<std::string> outbox;
  std::size_t queued = 0;  // bytes in outbox
  ScipLineFramer framer;
  std::deque<ReceivedLine> pending_lines;
  bool single_pending = false;
  ScipResponder responder;
  std::uint64_t stream_generation = 0;
  std::uint32_t scans_sent = 0;
  bool closed = false;

  void start() {
    auto self = shared_from_this();
    asio::co_spawn(
        socket.get_executor(), [self] { return self->reader(); }, log_if_escaped);
    asio::co_spawn(
        socket.get_executor(), [self] { return self->writer(); }, log_if_escaped);
  }

  void close() {
    if (closed) return;
    closed = true;
    ++stream_generation;
    boost::system::error_code ignored;
    socket.shutdown(tcp::socket::shutdown_both, ignored);
    socket.close(ignored);
    wake_writer.cancel();
    wake_reader.cancel();
    // The outbox stays: a write that close() aborted may still refer to its front until its
    // handler runs. The session is out of the set, so its bytes no longer count as queued.
    sim->sessions.erase(shared_from_this());
  }

  void enqueue(std::string bytes) {
    queued += bytes.size();
    outbox.push_back(std::move(bytes));
    wake_writer.cancel_one();
  }

  // A command reply: never dropped (the client asked for it), but a client that asks and never
  // reads is disconnected before its replies grow without bound.
  void send(std::string bytes) {
    if (closed || bytes.empty()) return;
    if (queued + bytes.size() > 16 * sim->options.max_queued_bytes) {
      spdlog::warn("sim-laser: client does not read its replies ({} bytes queued), closing",
                   queued);
      close();
      return;
    }
    enqueue(std::move(bytes));
  }

  // A scan block: dropped, and counted, when the client is too far behind to take it. Dropping
  // (not disconnecting) is what keeps a briefly stalled client useful: it resumes with current
  // scans, their timestamps tell it what it missed.
  bool send_scan(std::string bytes) {
    if (closed) return false;
    if (queued + bytes.size() > sim->options.max_queued_bytes) {
      ++sim->dropped;
      return false;
    }
    enqueue(std::move(bytes));
    return true;
  }

  awaitable<void> writer() {
    auto self = shared_from_this();
    while (!closed) {
      if (outbox.empty()) {
        boost::system::error_code ec;
        co_await wake_writer.async_wait(asio::redirect_error(asio::use_awaitable, ec));
        continue;
      }
      boost::system::error_code ec;
      co_await asio::async_write(socket, asio::buffer(outbox.front()),
                                 asio::redirect_error(asio::use_awaitable, ec));
      if (ec || closed) {
        close();
        co_return;
      }
      queued -= outbox.front().size();
      outbox.pop_front();
    }
  }

  awaitable<void> reader() {
    auto self = shared_from_this();
    char chunk[512];
    while (!closed) {
      if (pending_lines.size() >= kMaxPendingLines) {
        boost::system::error_code ec;
        co_await wake_reader.async_wait(asio::redirect_error(asio::use_awaitable, ec));
        continue;
      }
      boost::system::error_code ec;
      const std::size_t n = co_await socket.async_read_some(
          asio::buffer(chunk), asio::redirect_error(asio::use_awaitable, ec));
      if (ec) {
        close();
        co_return;
      }
      if (sim->options.mute) continue;
      framer.feed(std::string_view(chunk, n));
      while (auto line = framer.next_line()) pending_lines.push_back(std::move(*line));
      process();
    }
  }

  void process() {
    while (!closed && !single_pending && !pending_lines.empty()) {
      const ReceivedLine line = std::move(pending_lines.front());
      pending_lines.pop_front();
      handle(line);
    }
    if (pending_lines.size() < kMaxPendingLines) wake_reader.cancel_one();
  }

  void handle(const ReceivedLine& line) {
    // Counted by symbol; an over-long line is no command, whatever its first characters.
    if (!line.overlong)
      ++sim->commands[line.text.substr(0, std::min<std::size_t>(2, line.text.size()))];
    ScipResponder::Outcome outcome = line.overlong
                                         ? responder.handle_overlong(line.text)
                                         : responder.handle(line.text, sim->timestamp_ms());
    send(std::move(outcome.reply));
    if (closed) return;
    if (outcome.stop_stream) ++stream_generation;
    auto self = shared_from_this();
    if (outcome.reboot) {
      spdlog::info("sim-laser: RB confirmed, rebooting");
      sim->reboot(this);
      asio::co_spawn(
          socket.get_executor(), [self] { return self->flush_then_close(); }, log_if_escaped);
      return;
    }
    if (outcome.start_stream) {
      const std::uint64_t generation = ++stream_generation;
      asio::co_spawn(
          socket.get_executor(),
          [self, request = std::move(*outcome.start_stream), generation] {
            return self->stream(request, generation);
          },
          log_if_escaped);
    }
    if (outcome.single_scan) {
      single_pending = true;
      asio::co_spawn(
          socket.get_executor(),
          [self, request = std::move(*outcome.single_scan)] { return self->single(request); },
          log_if_escaped);
    }
  }

  // GD/GS/GE: the next scan that starts after the request, sent when it is complete.
  awaitable<void> single(StreamRequest request) {
    auto self = shared_from_this();
    const SensorClock clock = sim->clock;
    const std::int64_t index = clock.next_scan_after(std::chrono::steady_clock::now());
    co_await sleep_until(socket.get_executor(), clock.scan_start(index + 1));
    if (closed) co_return;
    const auto full = sim->source();
    send(responder.single_block(request, clock.timestamp_at(clock.scan_start(index)), full));
    single_pending = false;
    process();
  }

  awaitable<void> stream(StreamRequest request, std::uint64_t generation) {
    auto self = shared_from_this();
    // The sensor's schedule, not this session's: the first scan that starts after the request,
    // then every (interval + 1)th, each sent when complete and stamped with its step-0 time.
    const SensorClock clock = sim->clock;
    std::int64_t index = clock.next_scan_after(std::chrono::steady_clock::now());
    const std::int64_t stride = request.scan_interval + 1;
    int sent = 0;
    while (!closed && generation == stream_generation) {
      co_await sleep_until(socket.get_executor(), clock.scan_start(index + 1));
      if (closed || generation != stream_generation) co_return;
      const std::uint32_t stamp = clock.timestamp_at(clock.scan_start(index));
      index += stride;
      ++sent;
      const int remaining = request.number_of_scans == 0 ? 0 : request.number_of_scans - sent;
      const auto full = sim->source();
      std::string block = responder.stream_block(request, remaining, stamp, full);
      if (sim->options.corrupt_every_scans &&
          (scans_sent + 1) % *sim->options.corrupt_every_scans == 0) {
        corrupt(block);
      }
      if (send_scan(std::move(block))) ++sim->scans;
      ++scans_sent;
      if (sim->options.drop_after_scans && scans_sent >= *sim->options.drop_after_scans) {
        spdlog::info("sim-laser: dropping connection after {} scans (fault injection)", scans_sent);
        // Let the queued scan reach the client before the connection goes.
        co_await flush_then_close();
        co_return;
      }
      if (request.number_of_scans != 0 && remaining <= 0) {
        responder.stream_finished();
        co_return;
      }
    }
  }

  // Alters the first character of the first data line (the line after the timestamp).
  static void corrupt(std::string& block) {
    std::size_t line = 0;
    for (std::size_t i = 0; i < block.size(); ++i) {
      if (block[i] != '\n') continue;
      if (++line == 3 && i + 1 < block.size()) {
        char& c = block[i + 1];
        c = c == '0' ? '1' : '0';
        return;
      }
    }
  }

  awaitable<void> flush_then_close() {
    auto self = shared_from_this();
    for (int i = 0; i < 100 && !outbox.empty() && !closed; ++i) {
      asio::steady_timer pause(socket.get_executor(), std::chrono::milliseconds(1));
      boost::system::error_code ec;
      co_await pause.async_wait(asio::redirect_error(asio::use_awaitable, ec));
    }
    close();
  }
};

awaitable<void> LaserSimulator::Impl::accept_loop() {
  auto self = shared_from_this();
  while (!stopped) {
    boost::system::error_code ec;
    tcp::socket socket =
        co_await acceptor.async_accept(asio::redirect_error(asio::use_awaitable, ec));
    if (ec) {
      if (stopped) co_return;
      spdlog::warn("sim-laser: accept failed: {}", ec.message());
      continue;
    }
    ++accepted;
    boost::system::error_code ignored;
    socket.set_option(tcp::no_delay(true), ignored);
    spdlog::info("sim-laser: client connected from {}",
                 socket.remote_endpoint(ignored).address().to_string());
    auto session = std::make_shared<Session>(self, std::move(socket));
    sessions.insert(session);
    session->start();
  }
}

// The sensor restarts: every connection drops (the requester's after its "00" went out), the
// clock starts again from its power-on reading, and whoever reconnects finds the laser off.
void LaserSimulator::Impl::reboot(const Session* requester) {
  ++reboot_count;
  clock = power_on();
  const auto open = sessions;  // close() erases from the set
  for (const auto& session : open) {
    if (session.get() != requester) session->close();
  }
}

void LaserSimulator::Impl::stop() {
  if (stopped) return;
  stopped = true;
  boost::system::error_code ignored;
  acceptor.close(ignored);
  const auto open = sessions;  // close() erases from the set
  for (const auto& session : open) session->close();
}

LaserSimulator::LaserSimulator(asio::io_context& io, relay::sim_world::World& world,
                               std::uint16_t port, LaserSimulatorOptions options)
    : LaserSimulator(io, ScanSource([&world] { return world.cast_scan(); }), port,
                     std::move(options)) {}

LaserSimulator::LaserSimulator(asio::io_context& io, ScanSource source, std::uint16_t port,
                               LaserSimulatorOptions options)
    : impl_(std::make_shared<Impl>(io, std::move(source), std::move(options))) {
  if (!impl_->source) throw std::invalid_argument("sim-laser: the scan source is empty");
  const std::string where = impl_->options.address + ":" + std::to_string(port);
  try {
    const tcp::endpoint endpoint(asio::ip::make_address(impl_->options.address), port);
    impl_->acceptor.open(endpoint.protocol());
    impl_->acceptor.set_option(tcp::acceptor::reuse_address(true));
    impl_->acceptor.bind(endpoint);
    impl_->acceptor.listen();
    impl_->bound_port = impl_->acceptor.local_endpoint().port();
  } catch (const boost::system::system_error& e) {
    throw std::runtime_error("sim-laser: cannot listen on " + where + ": " + e.what());
  }
  asio::co_spawn(
      io, [impl = impl_] { return impl->accept_loop(); }, log_if_escaped);
}

LaserSimulator::~LaserSimulator() {
  impl_->stop();
}

std::uint16_t LaserSimulator::port() const {
  return impl_->bound_port;
}

void LaserSimulator::stop() {
  impl_->stop();
}
std::size_t LaserSimulator::session_count() const {
  return impl_->sessions.size();
}
std::uint64_t LaserSimulator::connections_accepted() const {
  return impl_->accepted;
}
std::uint64_t LaserSimulator::scans_sent() const {
  return impl_->scans;
}
std::uint64_t LaserSimulator::scans_dropped() const {
  return impl_->dropped;
}
std::size_t LaserSimulator::queued_bytes() const {
  std::size_t total = 0;
  for (const auto& session : impl_->sessions) total += session->queued;
  return total;
}
std::uint64_t LaserSimulator::reboots() const {
  return impl_->reboot_count;
}
const SensorClock& LaserSimulator::sensor_clock() const {
  return impl_->clock;
}
std::uint64_t LaserSimulator::commands_received(std::string_view symbol) const {
  const auto it = impl_->commands.find(symbol);
  return it == impl_->commands.end() ? 0 : it->second;
}

}  // namespace relay::sim_laser
