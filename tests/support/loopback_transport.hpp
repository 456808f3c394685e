#pragma once

#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "relay/can/can_transport.hpp"

namespace relay::test {

// Two CanTransport ends of one in-memory CAN bus: a frame sent on one end is delivered to the
// other end's handler on the io_context (posted, never re-entrant, order preserved), as two
// nodes on a real bus would see it. Every frame is also recorded for assertions.
class LoopbackBus {
 public:
  class End final : public can::CanTransport {
   public:
    End(LoopbackBus& bus, std::string name) : bus_(bus), name_(std::move(name)) {}
    void open(FrameHandler on_frame, ErrorHandler on_error) override {
      if (open_) throw std::runtime_error(name_ + ": already open");
      if (refuse_open_) throw std::runtime_error(name_ + ": no such device");
      on_frame_ = std::move(on_frame);
      on_error_ = std::move(on_error);
      open_ = true;
    }
    // As the real transports do: sending on a closed end is the caller's bug.
    void send(const can::CanFrame& frame) override {
      if (!open_) throw std::logic_error(name_ + ": send on a closed transport");
      bus_.carry(*this, frame);
    }
    // A batch is carried frame by frame, as one send() each would be, and its size recorded.
    void send(std::span<const can::CanFrame> frames) override {
      if (!open_) throw std::logic_error(name_ + ": send on a closed transport");
      if (this == &bus_.master_) bus_.master_batches_.push_back(frames.size());
      for (const can::CanFrame& frame : frames) bus_.carry(*this, frame);
    }
    void close() override { open_ = false; }
    std::string name() const override { return name_; }
    bool is_open() const { return open_; }
    void fail(const std::error_code& error, std::string_view what) {
      if (on_error_) on_error_(error, what);
    }
    // A device failure as the real transports report it: closed first, then the handler.
    void unplug(std::string_view what) {
      open_ = false;
      fail(std::make_error_code(std::errc::io_error), what);
    }
    // While set, open() fails as it does for a device that is not there.
    void refuse_open(bool refuse) { refuse_open_ = refuse; }

   private:
    friend class LoopbackBus;
    LoopbackBus& bus_;
    std::string name_;
    bool open_ = false;
    bool refuse_open_ = false;
    FrameHandler on_frame_;
    ErrorHandler on_error_;
  };

  explicit LoopbackBus(boost::asio::io_context& io)
      : io_(io), master_(*this, "loopback:master"), devices_(*this, "loopback:devices") {}

  End& master() { return master_; }
  End& devices() { return devices_; }

  struct Record {
    bool from_master;
    can::CanFrame frame;
  };
  const std::vector<Record>& log() const { return log_; }
  void clear_log() {
    log_.clear();
    master_batches_.clear();
  }
  // Sizes of the batches the master sent with send(span), in order.
  const std::vector<std::size_t>& master_batches() const { return master_batches_; }
  // Frames sent by the master with this COB-ID, in order.
  std::vector<can::CanFrame> sent_by_master(std::uint32_t id) const {
    std::vector<can::CanFrame> frames;
    for (const auto& record : log_) {
      if (record.from_master && record.frame.id == id) frames.push_back(record.frame);
    }
    return frames;
  }

 private:
  void carry(End& from, const can::CanFrame& frame) {
    log_.push_back({&from == &master_, frame});
    End& to = &from == &master_ ? devices_ : master_;
    boost::asio::post(io_, [&to, frame, alive = std::weak_ptr<int>(alive_)] {
      if (!alive.expired() && to.open_ && to.on_frame_) to.on_frame_(frame);
    });
  }

  boost::asio::io_context& io_;
  End master_;
  End devices_;
  std::vector<Record> log_;
  std::vector<std::size_t> master_batches_;
  std::shared_ptr<int> alive_ = std::make_shared<int>(0);
};

}  // namespace relay::test
