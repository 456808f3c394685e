#include "relay/sim_drive/slcan_adapter.hpp"

#include <spdlog/spdlog.h>

#include <chrono>

namespace relay::sim_drive {

namespace slcan = can::slcan;

SlcanAdapter::SlcanAdapter(TransmitHandler on_transmit, SlcanAdapterConfig config)
    : on_transmit_(std::move(on_transmit)),
      config_(std::move(config)),
      bitrate_bps_(config_.default_bitrate_bps) {}

std::string SlcanAdapter::feed(std::string_view bytes) {
  std::string replies;
  for (const slcan::Line& line : splitter_.feed(bytes)) replies += handle_line(line);
  return replies;
}

std::string SlcanAdapter::handle_line(const slcan::Line& line) {
  const std::string error(slcan::kErrorReply);
  const std::string ok(slcan::kOkReply);
  if (line.too_long || line.terminator != slcan::kOk) {
    spdlog::warn("slcan adapter: rejecting malformed input \"{}\"", line.text);
    return error;
  }
  // Hosts send bare '\r's to flush a half-typed command; an adapter stays quiet about them.
  if (line.text.empty()) return {};

  const auto command = slcan::parse_adapter_command(line.text);
  if (!command) {
    spdlog::warn("slcan adapter: {}", slcan::describe(command.error(), line.text));
    return error;
  }
  using Kind = slcan::AdapterCommand::Kind;
  switch (command->kind) {
    case Kind::kOpen:
    case Kind::kListenOnly:
      if (open_) return error;
      open_ = true;
      listen_only_ = command->kind == Kind::kListenOnly;
      spdlog::info("slcan adapter: channel open at {} bit/s{}", bitrate_bps_,
                   listen_only_ ? " (listen only)" : "");
      return ok;
    case Kind::kClose:
      if (!open_) return error;
      open_ = false;
      listen_only_ = false;
      spdlog::info("slcan adapter: channel closed");
      return ok;
    case Kind::kSetBitrate:
      if (open_) return error;  // configuration only while the channel is closed
      bitrate_bps_ = command->bitrate_bps;
      return ok;
    case Kind::kTimestamps:
      if (open_) return error;
      timestamps_ = command->timestamps_enabled;
      return ok;
    case Kind::kVersion:
      return slcan::version_reply(config_.hardware_version, config_.software_version);
    case Kind::kSerialNumber:
      return slcan::serial_number_reply(config_.serial_number);
    case Kind::kStatusFlags:
      if (!open_) return error;
      return slcan::status_flags_reply(0x00);  // the simulated bus never overruns
    case Kind::kTransmit:
      if (!open_ || listen_only_) return error;
      if (on_transmit_) on_transmit_(command->frame);
      return config_.transmit_ack_z
                 ? std::string(slcan::transmit_ack_reply(command->frame.extended))
                 : ok;
  }
  return error;
}

std::optional<std::string> SlcanAdapter::frame_to_host(const can::CanFrame& frame) const {
  if (!open_) return std::nullopt;
  if (!timestamps_) return slcan::encode_frame(frame);
  // Lawicel timestamps are milliseconds wrapping at 60000.
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                      std::chrono::steady_clock::now().time_since_epoch())
                      .count();
  return slcan::encode_frame(frame, static_cast<std::uint16_t>(ms % 60000));
}

}  // namespace relay::sim_drive
