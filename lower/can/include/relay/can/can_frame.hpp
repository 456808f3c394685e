#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace relay::can {

// One classic CAN 2.0 frame, independent of the transport that carries it.
struct CanFrame {
  static constexpr std::uint32_t kMaxStandardId = 0x7FF;
  static constexpr std::uint32_t kMaxExtendedId = 0x1FFFFFFF;

  std::uint32_t id = 0;
  bool extended = false;  // 29-bit identifier
  bool remote = false;    // remote transmission request: no data, dlc still meaningful
  std::uint8_t dlc = 0;   // 0..8
  std::array<std::uint8_t, 8> data{};

  bool operator==(const CanFrame&) const = default;
};

// "0x601 [8] 2B 40 60 00 06 00 00 00" style rendering for logs and test failures.
std::string to_string(const CanFrame& frame);

}  // namespace relay::can
