#pragma once

#include <memory>
#include <string>

#include "relay/sim_firmata/uno_board_model.hpp"

namespace boost::asio {
class io_context;
}

namespace relay::sim_firmata {

// The simulated UNO behind a pseudo-terminal: a host opens slave_path() (or the symlink) as it
// would open /dev/ttyACM0. Like the real board's USB serial chip, opening the port resets the
// board, which then announces itself; closing it leaves the board as it is. Model time is the
// steady clock at the moment bytes arrive.
class FirmataPtyBoard {
 public:
  // Throws std::runtime_error when the pty or the symlink cannot be made, std::invalid_argument
  // for a bad config.
  FirmataPtyBoard(boost::asio::io_context& io, UnoBoardConfig config = {},
                  std::string link_path = {});
  ~FirmataPtyBoard();
  FirmataPtyBoard(const FirmataPtyBoard&) = delete;
  FirmataPtyBoard& operator=(const FirmataPtyBoard&) = delete;

  const std::string& slave_path() const;
  const UnoBoardModel& model() const;
  // Whether the board has seen a host open the port (and not close it since): the open is
  // noticed by polling, so this follows the host's open and close by a few milliseconds.
  bool host_attached() const;
  // Pulls the cable: the device side closes, the host's next read sees end of file, and the
  // board answers nothing more. The model keeps its state for inspection.
  void unplug();
  bool unplugged() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace relay::sim_firmata
