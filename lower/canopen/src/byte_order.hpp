#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

// CANopen puts every multi-byte value on the wire little-endian.
namespace relay::canopen::detail {

inline void put_le(std::array<std::uint8_t, 8>& data, std::size_t offset, std::uint32_t value,
                   std::size_t size_bytes) {
  for (std::size_t i = 0; i < size_bytes; ++i) {
    data[offset + i] = static_cast<std::uint8_t>((value >> (8 * i)) & 0xFF);
  }
}

// The bits of a value of size_bytes (1..4) bytes.
inline constexpr std::uint32_t size_mask(std::uint8_t size_bytes) {
  return size_bytes >= 4 ? 0xFFFFFFFFu : ((1u << (8 * size_bytes)) - 1u);
}

inline std::uint32_t get_le(const std::array<std::uint8_t, 8>& data, std::size_t offset,
                            std::size_t size_bytes) {
  std::uint32_t value = 0;
  for (std::size_t i = 0; i < size_bytes; ++i) {
    value |= static_cast<std::uint32_t>(data[offset + i]) << (8 * i);
  }
  return value;
}

}  // namespace relay::canopen::detail
