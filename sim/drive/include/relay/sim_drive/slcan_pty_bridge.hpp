#pragma once

#include <boost/asio/io_context.hpp>
#include <memory>
#include <string>

#include "relay/sim_drive/drive_simulator.hpp"
#include "relay/sim_drive/pty_link.hpp"
#include "relay/sim_drive/slcan_adapter.hpp"

namespace relay::sim_drive {

// The simulated drives behind an emulated SLCAN USB-CAN adapter on a pseudo-terminal: a host
// program opens slave_path() (or the symlink) exactly as it would open /dev/ttyACM0.
class SlcanPtyBridge {
 public:
  // Takes over the simulator's output. Throws std::runtime_error when the pty or the symlink
  // cannot be created.
  SlcanPtyBridge(boost::asio::io_context& io, DriveSimulator& simulator, std::string link_path,
                 SlcanAdapterConfig config = {});
  // Detaches from the simulator, which may outlive the bridge.
  ~SlcanPtyBridge();
  SlcanPtyBridge(const SlcanPtyBridge&) = delete;
  SlcanPtyBridge& operator=(const SlcanPtyBridge&) = delete;

  const std::string& slave_path() const { return link_.slave_path(); }
  const SlcanAdapter& adapter() const { return adapter_; }
  void close() { link_.close(); }

 private:
  boost::asio::io_context& io_;
  DriveSimulator& simulator_;
  PtyLink link_;
  SlcanAdapter adapter_;
  std::shared_ptr<int> alive_;
};

}  // namespace relay::sim_drive
