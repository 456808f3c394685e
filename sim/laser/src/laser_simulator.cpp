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

namespace relay::sim_laser {

namespace asio = boost::asio;
using asio::awaitable;
using asio::ip::tcp;

namespace {
void log_if_escaped(std::exception_ptr e) {
  if (!e) return;
  try {
    std::rethrow_exception(e);
  } catch (const std::exception& ex) {
    spdlog::error("sim-laser: coroutine ended with an unexpected exception: {}", ex.what());
  }
}
}  // namespace

struct Session;

struct LaserSimulator::Impl : std::enable_shared_from_this<Impl> {
  Impl(asio::io_context& io_context, ScanSource s, LaserSimulatorOptions o)
      : io(io_context),
        source(std::move(s)),
        options(std::move(o)),
        acceptor(io),
        started(std::chrono::steady_clock::now()) {}

  asio::io_context& io;
  ScanSource source;
  LaserSimulatorOptions options;
  tcp::acceptor acceptor;
  std::chrono::steady_clock::time_point started;
  std::set<std::shared_ptr<Session>> sessions;
  bool stopped = false;
  std::uint16_t bound_port = 0;
  std::uint64_t accepted = 0;
  std::uint64_t scans = 0;
  std::map<std::string, std::uint64_t, std::less<>> commands;

  std::uint32_t timestamp_ms() const {
    const auto elapsed = std::chrono::duration_cast<std::chrono::milliseconds>(
        std::chrono::steady_clock::now() - started);
    return static_cast<std::uint32_t>(elapsed.count() % relay::laser::kScipTimestampModulus);
  }

  awaitable<void> accept_loop();
  void stop();
};

struct Session : std::enable_shared_from_this<Session> {
  Session(std::shared_ptr<LaserSimulator::Impl> owner, tcp::socket s)
      : sim(std::move(owner)),
        socket(std::move(s)),
        wake_writer(socket.get_executor()),
        stream_timer(socket.get_executor()),
        responder(sim->options.identity) {
    wake_writer.expires_at(std::chrono::steady_clock::time_point::max());
  }

  std::shared_ptr<LaserSimulator::Impl> sim;
  tcp::socket socket;
  asio::steady_timer wake_writer;  // cancelled to signal "queue not empty"
  asio::steady_timer stream_timer;
  std::deque<std::string> outbox;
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
    stream_timer.cancel();
    sim->sessions.erase(shared_from_this());
  }

  void send(std::string bytes) {
    if (closed || bytes.empty()) return;
    outbox.push_back(std::move(bytes));
    wake_writer.cancel_one();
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
      if (ec) {
        close();
        co_return;
      }
      outbox.pop_front();
    }
  }

  awaitable<void> reader() {
    auto self = shared_from_this();
    std::string pending;
    char chunk[512];
    while (!closed) {
      boost::system::error_code ec;
      const std::size_t n = co_await socket.async_read_some(
          asio::buffer(chunk), asio::redirect_error(asio::use_awaitable, ec));
      if (ec) {
        close();
        co_return;
      }
      if (sim->options.mute) continue;
      pending.append(chunk, n);
      // A command ends with LF, CR or both.
      std::size_t end;
      while ((end = pending.find_first_of("\r\n")) != std::string::npos) {
        const std::string line = pending.substr(0, end);
        pending.erase(0, end + 1);
        if (!line.empty()) handle(line);
      }
      if (pending.size() > 1024) pending.clear();  // garbage without terminator
    }
  }

  void handle(const std::string& line) {
    ++sim->commands[line.substr(0, std::min<std::size_t>(2, line.size()))];
    ScipResponder::Outcome outcome = responder.handle(line, sim->timestamp_ms(), sim->source);
    send(std::move(outcome.reply));
    if (outcome.stop_stream) ++stream_generation;
    if (outcome.start_stream) {
      const std::uint64_t generation = ++stream_generation;
      auto self = shared_from_this();
      asio::co_spawn(
          socket.get_executor(),
          [self, request = std::move(*outcome.start_stream), generation] {
            return self->stream(request, generation);
          },
          log_if_escaped);
    }
  }

  awaitable<void> stream(StreamRequest request, std::uint64_t generation) {
    auto self = shared_from_this();
    const auto period = sim->options.scan_period * (request.scan_interval + 1);
    auto next = std::chrono::steady_clock::now() + period;
    int sent = 0;
    while (!closed && generation == stream_generation) {
      asio::steady_timer timer(socket.get_executor());
      timer.expires_at(next);
      boost::system::error_code ec;
      co_await timer.async_wait(asio::redirect_error(asio::use_awaitable, ec));
      if (closed || generation != stream_generation) co_return;
      next += period;
      ++sent;
      const int remaining = request.number_of_scans == 0 ? 0 : request.number_of_scans - sent;
      const auto full = sim->source();
      std::string block = responder.stream_block(request, remaining, sim->timestamp_ms(), full);
      if (sim->options.corrupt_every_scans &&
          (scans_sent + 1) % *sim->options.corrupt_every_scans == 0) {
        corrupt(block);
      }
      send(std::move(block));
      ++sim->scans;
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
std::uint64_t LaserSimulator::commands_received(std::string_view symbol) const {
  const auto it = impl_->commands.find(symbol);
  return it == impl_->commands.end() ? 0 : it->second;
}

}  // namespace relay::sim_laser
