// The emulated USB-CAN adapter (sim_drive::SlcanAdapter) on arbitrary host bytes.
//
// Input: chunks, each a length byte then that many host->adapter bytes; after each chunk a
// frame from the bus may be offered to the host (the low bit of the length byte says so, the
// frame then follows as id/flags/dlc/data bytes).
// Asserted: every unit the host ends ('\r' or BEL) gets at most one reply, every reply the
// adapter writes is a valid SLCAN reply the host-side codec decodes, frames handed to the bus
// are the ones the host asked for, and frames for the host decode back to themselves.

#include <spdlog/spdlog.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "relay/can/slcan_codec.hpp"
#include "relay/fuzz/byte_reader.hpp"
#include "relay/fuzz/check.hpp"
#include "relay/sim_drive/slcan_adapter.hpp"

namespace slcan = relay::can::slcan;
using relay::can::CanFrame;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);  // the adapter logs every bad command
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  relay::fuzz::ByteReader in(data, size);
  std::vector<CanFrame> transmitted;
  relay::sim_drive::SlcanAdapterConfig config;
  config.transmit_ack_z = in.take_bool();
  relay::sim_drive::SlcanAdapter adapter(
      [&transmitted](const CanFrame& frame) { transmitted.push_back(frame); }, config);

  slcan::LineSplitter host_side;    // what the host would read
  slcan::LineSplitter mirror;       // the host's bytes as the adapter frames them
  std::size_t transmits_asked = 0;  // well-formed transmit lines the adapter may have taken
  while (!in.empty()) {
    const auto header = in.take<std::uint8_t>();
    const std::string chunk = in.take_bytes(header >> 1);
    const std::string reply = adapter.feed(chunk);

    std::size_t units = 0;
    for (const slcan::Line& line : mirror.feed(chunk)) {
      ++units;
      if (line.terminator != slcan::kOk || line.too_long) continue;
      const auto command = slcan::parse_adapter_command(line.text);
      if (command && command->kind == slcan::AdapterCommand::Kind::kTransmit) {
        ++transmits_asked;
      }
    }
    const auto replies = host_side.feed(reply);
    RELAY_FUZZ_CHECK(replies.size() <= units);
    RELAY_FUZZ_CHECK(host_side.pending().empty());  // replies are whole lines
    for (const slcan::Line& line : replies) {
      const auto parsed = slcan::parse_adapter_reply(line, slcan::TimestampMode::kAbsent);
      RELAY_FUZZ_CHECK(parsed.has_value());
      RELAY_FUZZ_CHECK(parsed->kind != slcan::AdapterReply::Kind::kFrame);
    }
    RELAY_FUZZ_CHECK(transmitted.size() <= transmits_asked);
    for (const CanFrame& frame : transmitted) RELAY_FUZZ_CHECK(slcan::is_encodable(frame));

    if ((header & 1) != 0) {
      CanFrame frame;
      frame.id = in.take<std::uint32_t>();
      const auto flags = in.take<std::uint8_t>();
      frame.extended = (flags & 1) != 0;
      frame.remote = (flags & 2) != 0;
      frame.id &= frame.extended ? CanFrame::kMaxExtendedId : CanFrame::kMaxStandardId;
      frame.dlc = static_cast<std::uint8_t>(in.take<std::uint8_t>() % 9);
      for (std::size_t i = 0; i < frame.dlc && !frame.remote; ++i) {
        frame.data[i] = in.take<std::uint8_t>();
      }
      const auto line = adapter.frame_to_host(frame);
      RELAY_FUZZ_CHECK(line.has_value() == adapter.is_open());
      if (line) {
        const auto decoded =
            slcan::decode_frame(*line, adapter.timestamps() ? slcan::TimestampMode::kRequired
                                                            : slcan::TimestampMode::kAbsent);
        RELAY_FUZZ_CHECK(decoded.has_value());
        RELAY_FUZZ_CHECK(decoded->frame == frame);
      }
    }
  }
  return 0;
}
