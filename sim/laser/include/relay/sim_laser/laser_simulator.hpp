#pragma once

#include <boost/asio/io_context.hpp>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "relay/sim_laser/scip_responder.hpp"
#include "relay/sim_world/world.hpp"

namespace relay::sim_laser {

struct LaserSimulatorOptions {
  std::string address = "127.0.0.1";
  std::chrono::milliseconds scan_period{25};  // 2400 rpm
  // Fault injection for tests of the client.
  std::optional<std::uint32_t> drop_after_scans;  // close each connection after N streamed scans
  bool mute = false;                              // accept, read, never answer
  // Every Nth streamed scan gets one data character altered with its line sum left as it was,
  // so the client must notice the checksum mismatch and drop that scan.
  std::optional<std::uint32_t> corrupt_every_scans;
  SensorIdentity identity;
};

// A Hokuyo UST-10LX on TCP, answering SCIP 2.0 from the world's ray caster (or a scan source), on
// the caller's io_context. Several clients may connect; each has its own laser/stream state (the
// real sensor has one, but independent sessions keep tests from interfering). The world is read,
// never stepped: whoever owns the clock (the executable, a co-simulation) advances it.
class LaserSimulator {
 public:
  // Binds and listens at once; port 0 picks a free port, see port(). Throws std::runtime_error
  // naming the address when the bind fails.
  LaserSimulator(boost::asio::io_context& io, relay::sim_world::World& world, std::uint16_t port,
                 LaserSimulatorOptions options = {});
  // Serves whatever `source` returns (full scans, steps AMIN..AMAX), e.g. recorded scans.
  // Throws std::invalid_argument for an empty source.
  LaserSimulator(boost::asio::io_context& io, ScanSource source, std::uint16_t port,
                 LaserSimulatorOptions options = {});
  ~LaserSimulator();
  LaserSimulator(const LaserSimulator&) = delete;
  LaserSimulator& operator=(const LaserSimulator&) = delete;

  std::uint16_t port() const;
  // Closes the listener and every session. Idempotent.
  void stop();

  std::size_t session_count() const;
  std::uint64_t connections_accepted() const;
  std::uint64_t scans_sent() const;
  std::uint64_t commands_received(std::string_view symbol) const;

  struct Impl;  // shared with the per-connection sessions in the implementation file

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace relay::sim_laser
