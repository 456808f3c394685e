#pragma once

#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <memory>
#include <string>

#include "relay/can/can_transport.hpp"

namespace relay::sim_robot::testing {

// One in-memory CAN bus with two ends: what one end sends reaches the other end's handler,
// posted on the io_context (in order, never re-entrant), as two nodes on a wire see it.
class LoopbackCan {
 public:
  class End final : public can::CanTransport {
   public:
    End(LoopbackCan& bus, std::string name) : bus_(bus), name_(std::move(name)) {}
    void open(FrameHandler on_frame, ErrorHandler on_error) override {
      on_frame_ = std::move(on_frame);
      on_error_ = std::move(on_error);
      open_ = true;
    }
    void send(const can::CanFrame& frame) override { bus_.carry(*this, frame); }
    void close() override { open_ = false; }
    std::string name() const override { return name_; }

   private:
    friend class LoopbackCan;
    LoopbackCan& bus_;
    std::string name_;
    bool open_ = false;
    FrameHandler on_frame_;
    ErrorHandler on_error_;
  };

  explicit LoopbackCan(boost::asio::io_context& io)
      : io_(io), master_(*this, "loopback:master"), devices_(*this, "loopback:drives") {}
  End& master() { return master_; }
  End& devices() { return devices_; }

 private:
  void carry(End& from, const can::CanFrame& frame) {
    End& to = &from == &master_ ? devices_ : master_;
    boost::asio::post(io_, [&to, frame, alive = std::weak_ptr<int>(alive_)] {
      if (!alive.expired() && to.open_ && to.on_frame_) to.on_frame_(frame);
    });
  }

  boost::asio::io_context& io_;
  End master_;
  End devices_;
  std::shared_ptr<int> alive_ = std::make_shared<int>(0);
};

}  // namespace relay::sim_robot::testing
