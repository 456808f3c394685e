#include "relay/sim_drive/slcan_pty_bridge.hpp"

#include <boost/asio/post.hpp>

namespace relay::sim_drive {

SlcanPtyBridge::SlcanPtyBridge(boost::asio::io_context& io, DriveSimulator& simulator,
                               std::string link_path, SlcanAdapterConfig config)
    : io_(io),
      simulator_(simulator),
      link_(io, std::move(link_path)),
      adapter_(
          [this](const can::CanFrame& frame) {
            // Deliver after the acknowledgement has been queued, as a real adapter answers
            // the serial command before anything comes back from the bus.
            boost::asio::post(io_, [this, frame, alive = std::weak_ptr<int>(alive_)] {
              if (!alive.expired()) simulator_.receive(frame);
            });
          },
          std::move(config)),
      alive_(std::make_shared<int>(0)) {
  simulator_.set_output([this](const can::CanFrame& frame) {
    if (auto line = adapter_.frame_to_host(frame)) link_.write(std::move(*line));
  });
  link_.start([this](std::string_view bytes) { link_.write(adapter_.feed(bytes)); });
}

SlcanPtyBridge::~SlcanPtyBridge() {
  alive_.reset();
  simulator_.set_output(nullptr);
  link_.close();
}

}  // namespace relay::sim_drive
