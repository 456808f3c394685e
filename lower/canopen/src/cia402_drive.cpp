#include "relay/canopen/cia402_drive.hpp"

namespace relay::canopen {

Cia402Drive::Cia402Drive(boost::asio::io_context& io, can::CanTransport& transport,
                         std::uint8_t node_id, DriveConfig config)
    : timer_(io),
      machine_(node_id, config,
               [&transport](const can::CanFrame& frame) { transport.send(frame); }),
      alive_(std::make_shared<int>(0)) {}

Cia402Drive::~Cia402Drive() {
  alive_.reset();
  timer_.cancel();
}

void Cia402Drive::arm() {
  const std::optional<SteadyTime> next = machine_.deadline();
  if (next == armed_) return;
  armed_ = next;
  if (!next) {
    timer_.cancel();
    return;
  }
  timer_.expires_at(*next);
  timer_.async_wait(
      [this, alive = std::weak_ptr<int>(alive_)](const boost::system::error_code& ec) {
        if (ec || alive.expired()) return;
        armed_.reset();
        machine_.tick(std::chrono::steady_clock::now());
        if (!alive.expired()) arm();
      });
}

bool Cia402Drive::handle_frame(const can::CanFrame& frame) {
  const std::weak_ptr<int> alive = alive_;
  const bool ours = machine_.handle_frame(frame, std::chrono::steady_clock::now());
  if (ours && !alive.expired()) arm();
  return ours;
}

void Cia402Drive::bring_up(Completion done) {
  const std::weak_ptr<int> alive = alive_;
  machine_.bring_up(std::chrono::steady_clock::now(), std::move(done));
  if (!alive.expired()) arm();
}

void Cia402Drive::fault_reset(Completion done) {
  const std::weak_ptr<int> alive = alive_;
  machine_.fault_reset(std::chrono::steady_clock::now(), std::move(done));
  if (!alive.expired()) arm();
}

}  // namespace relay::canopen
