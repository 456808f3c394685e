#pragma once

#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <system_error>

#include "relay/can/can_frame.hpp"

namespace relay::can {

// A CAN bus as seen by the drive layer: frames in, frames out, on the caller's io_context.
// Implementations: SocketCAN (CAN_RAW) and SLCAN over a serial port. All callbacks run on the
// io_context thread that the transport was constructed with; no method is thread-safe.
class CanTransport {
 public:
  using FrameHandler = std::function<void(const CanFrame&)>;
  // Every transport error, with the offending frame or line in `what`. Two kinds:
  //  - per-frame problems (adapter BEL reply, reply timeout, malformed line, bus error frame,
  //    tx queue full): reported, the transport stays open and reception continues;
  //  - device problems (port or socket read/write failure, e.g. adapter unplugged): the
  //    transport has closed itself before the handler runs; ec carries the OS error.
  using ErrorHandler = std::function<void(const std::error_code&, std::string_view what)>;

  virtual ~CanTransport() = default;

  // Opens the device and starts reading; throws std::runtime_error with context on failure.
  virtual void open(FrameHandler on_frame, ErrorHandler on_error) = 0;
  // Queues one frame for transmission; frames go out in the order they were queued.
  virtual void send(const CanFrame& frame) = 0;
  // Frames that belong to one moment, e.g. the four wheels' targets of one command: a transport
  // that can put several frames into one write does, so none of them waits for the others'
  // completion. Same order and error reporting as one send() per frame, which is the default.
  virtual void send(std::span<const CanFrame> frames) {
    for (const CanFrame& frame : frames) send(frame);
  }
  virtual void close() = 0;
  // Human-readable name of the bus, e.g. "socketcan:can0" or "slcan:/dev/ttyACM0@500k".
  virtual std::string name() const = 0;
};

}  // namespace relay::can
