#pragma once

#include <cstdint>
#include <string>

namespace relay::canopen::detail {

// "0x" and `digits` upper-case hex digits, for object indices, codes and words in messages.
inline std::string hex(std::uint32_t value, int digits) {
  static constexpr char kDigits[] = "0123456789ABCDEF";
  std::string text = "0x";
  for (int i = digits - 1; i >= 0; --i) text += kDigits[(value >> (4 * i)) & 0xF];
  return text;
}

// "0x6060:00"
inline std::string object_name(std::uint16_t index, std::uint8_t subindex) {
  return hex(index, 4) + ":" + hex(subindex, 2).substr(2);
}

}  // namespace relay::canopen::detail
