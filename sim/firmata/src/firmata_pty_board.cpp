#include "relay/sim_firmata/firmata_pty_board.hpp"

#include <spdlog/spdlog.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>

#include "relay/sim_drive/pty_link.hpp"

namespace relay::sim_firmata {
namespace {

// How often the host side is looked at for an open or a close: PtyLink notices a host by
// polling, and the board's reset must follow the open as closely.
constexpr std::chrono::milliseconds kAttachPollPeriod{5};

std::string as_text(const firmata::Bytes& bytes) {
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace

struct FirmataPtyBoard::Impl {
  Impl(boost::asio::io_context& io, UnoBoardConfig config, std::string link_path)
      : model(std::move(config)),
        link(io, std::move(link_path)),
        attach_timer(io),
        alive(std::make_shared<int>(0)) {}

  UnoBoardModel model;
  sim_drive::PtyLink link;
  boost::asio::steady_timer attach_timer;
  bool host_seen = false;
  bool unplugged = false;
  std::shared_ptr<int> alive;

  void start() {
    link.start([this](std::string_view bytes) { on_bytes(bytes); });
    poll_host();
  }

  void on_host_attached() {
    host_seen = true;
    spdlog::info("simulated UNO on {}: port opened, board resets", link.slave_path());
    link.write(as_text(model.reset(Clock::now())));
  }

  void on_bytes(std::string_view bytes) {
    // Bytes can come before the poll has seen the open; the reset still comes first.
    if (!host_seen) on_host_attached();
    const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data());
    link.write(as_text(model.receive(std::span(data, bytes.size()), Clock::now())));
  }

  void poll_host() {
    if (unplugged) return;
    const bool attached = link.host_attached();
    if (attached && !host_seen) on_host_attached();
    if (!attached && host_seen) {
      host_seen = false;
      spdlog::info("simulated UNO on {}: port closed", link.slave_path());
    }
    attach_timer.expires_after(kAttachPollPeriod);
    attach_timer.async_wait(
        [this, token = std::weak_ptr<int>(alive)](const boost::system::error_code& ec) {
          if (!ec && !token.expired()) poll_host();
        });
  }

  void unplug() {
    if (unplugged) return;
    unplugged = true;
    attach_timer.cancel();
    link.close();
    spdlog::info("simulated UNO on {}: unplugged", link.slave_path());
  }
};

FirmataPtyBoard::FirmataPtyBoard(boost::asio::io_context& io, UnoBoardConfig config,
                                 std::string link_path)
    : impl_(std::make_unique<Impl>(io, std::move(config), std::move(link_path))) {
  impl_->start();
}

FirmataPtyBoard::~FirmataPtyBoard() {
  impl_->alive.reset();
  impl_->attach_timer.cancel();
  impl_->link.close();
}

const std::string& FirmataPtyBoard::slave_path() const {
  return impl_->link.slave_path();
}
const UnoBoardModel& FirmataPtyBoard::model() const {
  return impl_->model;
}
bool FirmataPtyBoard::host_attached() const {
  return impl_->host_seen;
}
void FirmataPtyBoard::unplug() {
  impl_->unplug();
}
bool FirmataPtyBoard::unplugged() const {
  return impl_->unplugged;
}

}  // namespace relay::sim_firmata
