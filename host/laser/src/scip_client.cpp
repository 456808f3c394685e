#include "relay/laser/scip_client.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <boost/asio/awaitable.hpp>
#include <boost/asio/co_spawn.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/redirect_error.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/use_awaitable.hpp>
#include <boost/asio/write.hpp>
#include <charconv>
#include <exception>
#include <numbers>
#include <stdexcept>
#include <utility>

#include "relay/laser/coroutine_errors.hpp"
#include "relay/laser/scip_codec.hpp"
#include "relay/laser/scip_reply_framer.hpp"
#include "relay/laser/sensor_clock_estimator.hpp"

namespace relay::laser {

namespace asio = boost::asio;
using asio::awaitable;
using asio::ip::tcp;

std::string_view to_string(LaserErrorKind kind) {
  switch (kind) {
    case LaserErrorKind::kConnectFailed:
      return "connect_failed";
    case LaserErrorKind::kTimeout:
      return "timeout";
    case LaserErrorKind::kConnectionLost:
      return "connection_lost";
    case LaserErrorKind::kProtocol:
      return "protocol";
    case LaserErrorKind::kSensorStatus:
      return "sensor_status";
    case LaserErrorKind::kBusy:
      return "busy";
    case LaserErrorKind::kStopped:
      return "stopped";
  }
  return "unknown";
}

namespace {

// Carries a LaserError out of the connection coroutines to the loop that decides to reconnect.
struct LaserFailure : std::runtime_error {
  explicit LaserFailure(LaserError e) : std::runtime_error(e.message), error(std::move(e)) {}
  LaserError error;
};

[[noreturn]] void fail(LaserErrorKind kind, std::string command, std::string message,
                       std::string status = {}) {
  throw LaserFailure(LaserError{kind, std::move(command), std::move(status), std::move(message)});
}

std::string without_lf(std::string command) {
  while (!command.empty() && command.back() == '\n') command.pop_back();
  return command;
}

// PP values the angle computation depends on: a missing or garbled one is a protocol error,
// not something to paper over with a default.
int required_int(const KeyValues& values, std::string_view key) {
  const auto it = values.find(key);
  if (it == values.end()) {
    fail(LaserErrorKind::kProtocol, "PP", "PP reply has no " + std::string(key));
  }
  int value = 0;
  const std::string& text = it->second;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc{} || ptr != text.data() + text.size()) {
    fail(LaserErrorKind::kProtocol, "PP",
         "PP " + std::string(key) + " '" + text + "' is not an integer");
  }
  return value;
}

std::string value_or_empty(const KeyValues& values, std::string_view key) {
  const auto it = values.find(key);
  return it == values.end() ? std::string{} : it->second;
}

double unix_ms(std::chrono::system_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(t.time_since_epoch()).count();
}

std::chrono::system_clock::time_point from_unix_ms(double ms) {
  return std::chrono::system_clock::time_point(
      std::chrono::duration_cast<std::chrono::system_clock::duration>(
          std::chrono::duration<double, std::milli>(ms)));
}

// TM1 round trips per exchange: enough that one of them is likely to be undisturbed by the
// scheduler, few enough (about 1 ms each on a LAN) to keep the handshake short.
constexpr int kTimeSamples = 10;

}  // namespace

struct ScipClient::Impl : std::enable_shared_from_this<Impl> {
  Impl(asio::io_context& io_context, ScipClientConfig cfg)
      : io(io_context), config(std::move(cfg)), socket(io), backoff_timer(io) {}

  asio::io_context& io;
  ScipClientConfig config;
  tcp::socket socket;
  asio::steady_timer backoff_timer;
  ScipReplyFramer framer;
  SensorClockEstimator clock;
  bool clock_mapped = false;  // the TM exchange of this connection succeeded
  bool warned_no_time_adjust = false;

  bool stopping = false;
  bool running = false;
  bool streaming = false;
  bool handshaken = false;
  bool busy = false;
  std::optional<SensorInfo> info;
  std::uint64_t connections = 0;
  std::uint64_t scans = 0;
  ScanHandler on_scan;
  ErrorHandler on_error;

  void close() {
    boost::system::error_code ignored;
    socket.shutdown(tcp::socket::shutdown_both, ignored);
    socket.close(ignored);
    handshaken = false;
  }

  void report(const LaserError& error) {
    spdlog::warn("laser {}:{}: {} ({}{}{})", config.address, config.port, error.message,
                 to_string(error.kind), error.command.empty() ? "" : ", command ", error.command);
    if (on_error) on_error(error);
  }

  // A timer that cancels (or closes) the socket unless disarmed first. The flag is shared with
  // the handler because an expiry may already be queued when the operation completes.
  class Deadline {
   public:
    Deadline(Impl& impl, std::chrono::milliseconds timeout, bool close_socket)
        : timer_(impl.io, timeout), state_(std::make_shared<State>()) {
      timer_.async_wait([self = impl.shared_from_this(), state = state_,
                         close_socket](const boost::system::error_code& ec) {
        if (ec || state->disarmed) return;
        state->fired = true;
        boost::system::error_code ignored;
        if (close_socket) {
          self->socket.close(ignored);
        } else {
          self->socket.cancel(ignored);
        }
      });
    }
    ~Deadline() { disarm(); }
    Deadline(const Deadline&) = delete;
    Deadline& operator=(const Deadline&) = delete;
    void disarm() {
      state_->disarmed = true;
      timer_.cancel();
    }
    bool fired() const { return state_->fired; }

   private:
    struct State {
      bool fired = false;
      bool disarmed = false;
    };
    asio::steady_timer timer_;
    std::shared_ptr<State> state_;
  };

  awaitable<void> connect() {
    close();
    // Bytes of a previous connection are meaningless on the next one. Cleared here, not in
    // close(), because close() may run while a read is still feeding the framer.
    framer.clear();
    clock_mapped = false;
    boost::system::error_code ec;
    const auto address = asio::ip::make_address(config.address, ec);
    if (ec) fail(LaserErrorKind::kConnectFailed, {}, "bad address '" + config.address + "'");
    const tcp::endpoint endpoint(address, config.port);
    Deadline deadline(*this, config.connect_timeout, true);
    co_await socket.async_connect(endpoint, asio::redirect_error(asio::use_awaitable, ec));
    deadline.disarm();
    if (deadline.fired()) {
      close();
      fail(LaserErrorKind::kTimeout, {},
           "connect did not complete within " + std::to_string(config.connect_timeout.count()) +
               " ms");
    }
    if (ec) {
      close();
      fail(LaserErrorKind::kConnectFailed, {}, "connect failed: " + ec.message());
    }
    boost::system::error_code ignored;
    socket.set_option(tcp::no_delay(true), ignored);
    ++connections;
    spdlog::info("laser: connected to {}:{}", config.address, config.port);
  }

  awaitable<void> write(const std::string& bytes, const std::string& command) {
    boost::system::error_code ec;
    co_await asio::async_write(socket, asio::buffer(bytes),
                               asio::redirect_error(asio::use_awaitable, ec));
    if (ec) fail(LaserErrorKind::kConnectionLost, command, "write failed: " + ec.message());
  }

  // One reply block, up to and including the blank line.
  awaitable<std::string> read_block(const std::string& command) {
    Deadline deadline(*this, config.reply_timeout, false);
    std::array<char, 4096> chunk{};
    while (true) {
      if (auto block = framer.next_block()) co_return std::move(*block);
      if (framer.overflowed()) {
        fail(LaserErrorKind::kProtocol, command,
             "more than " + std::to_string(framer.max_block_bytes()) +
                 " bytes without the blank line that ends a reply");
      }
      boost::system::error_code ec;
      const std::size_t n = co_await socket.async_read_some(
          asio::buffer(chunk), asio::redirect_error(asio::use_awaitable, ec));
      if (deadline.fired()) {
        fail(LaserErrorKind::kTimeout, command,
             "no complete reply within " + std::to_string(config.reply_timeout.count()) + " ms");
      }
      if (stopping) fail(LaserErrorKind::kStopped, command, "stopped");
      if (ec) {
        fail(LaserErrorKind::kConnectionLost, command, "read failed: " + ec.message());
      }
      framer.feed(std::string_view(chunk.data(), n));
    }
  }

  awaitable<ScipReply> transact(const std::string& command, ScipLineFormat format) {
    co_await write(command + "\n", command);
    const std::string block = co_await read_block(command);
    auto parsed = ScipCodec::parse_reply(block, format);
    if (!parsed) fail(LaserErrorKind::kProtocol, command, describe(parsed.error()));
    if (parsed.value().echo != command) {
      fail(LaserErrorKind::kProtocol, command,
           "echo '" + parsed.value().echo + "' does not match the command");
    }
    co_return std::move(parsed).value();
  }

  static void require_status(const ScipReply& reply, std::initializer_list<std::string_view> ok) {
    if (std::find(ok.begin(), ok.end(), reply.status) != ok.end()) return;
    const std::string symbol = reply.echo.substr(0, 2);
    fail(LaserErrorKind::kSensorStatus, reply.echo,
         "status " + reply.status + ": " + ScipCodec::describe_status(symbol, reply.status),
         reply.status);
  }

  awaitable<KeyValues> query(const std::string& command) {
    const ScipReply reply = co_await transact(command, ScipLineFormat::kKeyValue);
    require_status(reply, {"00"});
    auto values = ScipCodec::parse_key_values(reply);
    if (!values) fail(LaserErrorKind::kProtocol, command, describe(values.error()));
    co_return std::move(values).value();
  }

  awaitable<void> handshake() {
    // A UST already speaks SCIP 2.0 and answers the switch as an unknown command ("0E"); a
    // sensor still in SCIP 1.1 answers "0". Both mean the protocol is now 2.0.
    const ScipReply scip = co_await transact("SCIP2.0", ScipLineFormat::kEncoded);
    require_status(scip, {"0", "00", "0E"});

    SensorInfo sensor;
    const KeyValues vv = co_await query("VV");
    sensor.vendor = value_or_empty(vv, "VEND");
    sensor.product = value_or_empty(vv, "PROD");
    sensor.firmware = value_or_empty(vv, "FIRM");
    sensor.protocol = value_or_empty(vv, "PROT");
    sensor.serial = value_or_empty(vv, "SERI");

    const KeyValues pp = co_await query("PP");
    SensorParameters& p = sensor.parameters;
    p.model = value_or_empty(pp, "MODL");
    p.min_range_mm = static_cast<std::uint32_t>(required_int(pp, "DMIN"));
    p.max_range_mm = static_cast<std::uint32_t>(required_int(pp, "DMAX"));
    p.angular_resolution = required_int(pp, "ARES");
    p.min_step = required_int(pp, "AMIN");
    p.max_step = required_int(pp, "AMAX");
    p.front_step = required_int(pp, "AFRT");
    p.scan_rpm = required_int(pp, "SCAN");
    if (p.angular_resolution <= 0) {
      fail(LaserErrorKind::kProtocol, "PP", "ARES must be positive");
    }

    const KeyValues ii = co_await query("II");
    sensor.status_text = value_or_empty(ii, "STAT");

    // Before BM: adjust mode switches the laser off and refuses to start while measuring.
    co_await adjust_time();

    const ScipReply bm = co_await transact("BM", ScipLineFormat::kEncoded);
    require_status(bm, {"00", "02"});  // 02: laser already on
    info = std::move(sensor);
    handshaken = true;
    spdlog::info("laser: {} {} firmware {}, steps {}..{} front {} of {}", info->vendor,
                 info->parameters.model, info->firmware, p.min_step, p.max_step, p.front_step,
                 p.angular_resolution);
  }

  // TM0, TM1 x N, TM2 (C-42-03320B section 8.6). A sensor that refuses is still streamed from,
  // its scans then carry no host-clock mapping; the refusal is logged once per client.
  awaitable<void> adjust_time() {
    const ScipReply on = co_await transact("TM0", ScipLineFormat::kEncoded);
    // 02: adjust mode was already on (e.g. a previous connection died inside it).
    if (on.status != "00" && on.status != "02") {
      if (!warned_no_time_adjust) {
        warned_no_time_adjust = true;
        spdlog::warn(
            "laser {}:{}: TM0 answered {} ({}): scans carry no sensor_time on the host clock",
            config.address, config.port, on.status, ScipCodec::describe_status("TM", on.status));
      }
      co_return;
    }
    clock.begin_exchange();
    for (int i = 0; i < kTimeSamples; ++i) {
      const auto sent = std::chrono::system_clock::now();
      const ScipReply reply = co_await transact("TM1", ScipLineFormat::kEncoded);
      const auto received = std::chrono::system_clock::now();
      const auto time = ScipCodec::decode_time_reply(reply);
      if (!time) {
        fail(LaserErrorKind::kProtocol, "TM1", describe(time.error()), reply.status);
      }
      clock.add_time_sample(unix_ms(sent), unix_ms(received), time.value());
    }
    const ScipReply off = co_await transact("TM2", ScipLineFormat::kEncoded);
    require_status(off, {"00", "03"});
    clock_mapped = clock.end_exchange();
    if (clock_mapped) {
      const auto m = *clock.mapping();
      spdlog::info(
          "laser: sensor clock offset {:.1f} ms, drift {:.1f} ppm (best TM round trip {:.2f} ms)",
          m.offset_ms, m.drift_ppm, clock.last_round_trip_ms().value_or(0.0));
    }
  }

  int expected_values() const {
    const int cluster = std::max(config.cluster, 1);
    return (config.end_step - config.start_step + 1 + cluster - 1) / cluster;
  }

  // Turns a verified data reply into a scan, or explains why not.
  std::optional<LaserError> to_scan(const ScipReply& reply, const std::string& command,
                                    LaserScan& scan) {
    const ScanEncoding encoding =
        config.intensities ? ScanEncoding::kThreeCharIntensity : ScanEncoding::kThreeChar;
    auto payload = ScipCodec::decode_scan(reply, encoding);
    if (!payload) {
      return LaserError{LaserErrorKind::kProtocol, command, {}, describe(payload.error())};
    }
    if (static_cast<int>(payload.value().ranges_mm.size()) != expected_values()) {
      return LaserError{LaserErrorKind::kProtocol,
                        command,
                        {},
                        "scan has " + std::to_string(payload.value().ranges_mm.size()) +
                            " values, expected " + std::to_string(expected_values())};
    }
    const SensorParameters& p = info->parameters;
    const int cluster = std::max(config.cluster, 1);
    scan.scan_seq = scans;
    scan.sensor_timestamp_ms = payload.value().timestamp_ms;
    scan.host_time = std::chrono::system_clock::now();
    if (clock_mapped) {
      const std::int64_t s = clock.unwrap(scan.sensor_timestamp_ms);
      clock.add_scan(s, unix_ms(scan.host_time));
      const auto m = *clock.mapping();
      scan.sensor_time = from_unix_ms(m.host_ms(static_cast<double>(s)));
      scan.clock_offset_ms = m.offset_ms;
      scan.clock_drift_ppm = m.drift_ppm;
    }
    scan.start_step = config.start_step;
    scan.end_step = config.end_step;
    scan.cluster = cluster;
    // A clustered value stands for `cluster` steps; its angle is the middle of them.
    scan.angle_min_rad = p.angle_rad(config.start_step + (cluster - 1) / 2.0);
    scan.angle_increment_rad = cluster * 2.0 * std::numbers::pi / p.angular_resolution;
    scan.max_range_mm = p.max_range_mm;
    scan.ranges_mm = std::move(payload.value().ranges_mm);
    scan.intensities = std::move(payload.value().intensities);
    return std::nullopt;
  }

  awaitable<void> stream() {
    const std::string command = without_lf(ScipCodec::build_multi_scan_command(
        config.intensities ? "ME" : "MD", config.start_step, config.end_step, config.cluster,
        config.scan_interval, 0));
    const ScipReply accepted = co_await transact(command, ScipLineFormat::kEncoded);
    require_status(accepted, {"00"});
    streaming = true;
    // Data echoes carry the remaining-scan count in the last two characters; the rest is fixed.
    const std::string echo_prefix = command.substr(0, command.size() - 2);
    while (!stopping) {
      const std::string block = co_await read_block(command);
      auto parsed = ScipCodec::parse_reply(block, ScipLineFormat::kEncoded);
      if (!parsed) {
        report(LaserError{LaserErrorKind::kProtocol, command, {}, describe(parsed.error())});
        continue;
      }
      const ScipReply& reply = parsed.value();
      if (reply.echo.rfind("QT", 0) == 0) co_return;
      if (reply.echo.rfind(echo_prefix, 0) != 0) {
        report(LaserError{LaserErrorKind::kProtocol,
                          command,
                          {},
                          "unexpected echo '" + reply.echo + "' while streaming"});
        continue;
      }
      require_status(reply, {"99"});
      LaserScan scan;
      if (auto error = to_scan(reply, command, scan)) {
        report(*error);
        continue;
      }
      ++scans;
      if (on_scan) on_scan(scan);
    }
  }

  awaitable<void> run_streaming() {
    auto backoff = config.reconnect_initial_backoff;
    int failures = 0;
    while (!stopping) {
      std::optional<LaserError> error;
      try {
        co_await connect();
        co_await handshake();
        failures = 0;
        backoff = config.reconnect_initial_backoff;
        co_await stream();
      } catch (const LaserFailure& f) {
        error = f.error;
      }
      streaming = false;
      close();
      if (stopping) break;
      if (!error) {
        error = LaserError{LaserErrorKind::kConnectionLost, {}, {}, "stream ended by the sensor"};
      }
      report(*error);
      ++failures;
      if (!config.reconnect ||
          (config.max_reconnect_attempts > 0 && failures > config.max_reconnect_attempts)) {
        spdlog::error("laser: giving up after {} consecutive failures", failures);
        break;
      }
      backoff_timer.expires_after(backoff);
      boost::system::error_code ec;
      co_await backoff_timer.async_wait(asio::redirect_error(asio::use_awaitable, ec));
      backoff = std::min(backoff * 2, config.reconnect_max_backoff);
    }
    streaming = false;
    running = false;
  }

  awaitable<void> run_single(SingleScanHandler done) {
    std::optional<LaserError> error;
    std::optional<LaserScan> scan;
    try {
      if (!handshaken || !socket.is_open()) {
        co_await connect();
        co_await handshake();
      }
      const std::string command = without_lf(ScipCodec::build_single_scan_command(
          config.intensities ? "GE" : "GD", config.start_step, config.end_step, config.cluster));
      const ScipReply reply = co_await transact(command, ScipLineFormat::kEncoded);
      require_status(reply, {"00"});
      LaserScan result;
      error = to_scan(reply, command, result);
      if (!error) {
        ++scans;
        scan = std::move(result);
      }
    } catch (const LaserFailure& f) {
      error = f.error;
      close();
    }
    busy = false;
    if (error) report(*error);
    done(scan, error);
  }

  awaitable<void> send_quit() {
    // Best effort: the sensor stops measuring and turns the laser off on QT.
    try {
      co_await write("QT\n", "QT");
    } catch (const LaserFailure& f) {
      spdlog::debug("laser: QT not sent, the connection is already gone: {}", f.what());
    }
    close();
  }
};

namespace {
const LogIfEscaped log_if_escaped{"laser"};
}  // namespace

ScipClient::ScipClient(asio::io_context& io, ScipClientConfig config)
    : impl_(std::make_shared<Impl>(io, std::move(config))) {}

ScipClient::~ScipClient() {
  stop();
}

void ScipClient::start_streaming(ScanHandler on_scan, ErrorHandler on_error) {
  if (impl_->running || impl_->busy) {
    throw std::logic_error("ScipClient::start_streaming: already running");
  }
  impl_->stopping = false;
  impl_->on_scan = std::move(on_scan);
  impl_->on_error = std::move(on_error);
  impl_->running = true;
  asio::co_spawn(
      impl_->io, [self = impl_]() { return self->run_streaming(); }, log_if_escaped);
}

void ScipClient::read_single_scan(SingleScanHandler done) {
  if (impl_->running || impl_->busy) {
    LaserError error{LaserErrorKind::kBusy, "GD", {}, "a scan operation is already running"};
    asio::post(impl_->io, [done = std::move(done), error] { done(std::nullopt, error); });
    return;
  }
  impl_->stopping = false;
  impl_->busy = true;
  asio::co_spawn(
      impl_->io, [self = impl_, done = std::move(done)]() { return self->run_single(done); },
      log_if_escaped);
}

void ScipClient::stop() {
  if (impl_->stopping) return;
  impl_->stopping = true;
  impl_->backoff_timer.cancel();
  if (impl_->socket.is_open()) {
    asio::co_spawn(
        impl_->io, [self = impl_]() { return self->send_quit(); }, log_if_escaped);
  }
}

const std::optional<SensorInfo>& ScipClient::sensor_info() const {
  return impl_->info;
}
bool ScipClient::running() const {
  return impl_->running;
}
bool ScipClient::streaming() const {
  return impl_->streaming;
}
std::uint64_t ScipClient::connections_established() const {
  return impl_->connections;
}
std::uint64_t ScipClient::scans_received() const {
  return impl_->scans;
}

}  // namespace relay::laser
