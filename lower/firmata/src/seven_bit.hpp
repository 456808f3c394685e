#pragma once

// Firmata's ways of carrying values in 7-bit data bytes.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "relay/firmata/protocol.hpp"

namespace relay::firmata::detail {

// A value that fits one data byte (the high bit is what marks a command byte).
inline bool is_data_byte(std::uint32_t value) {
  return value <= 0x7F;
}

inline void put_14bit(Bytes& out, std::uint32_t value) {
  out.push_back(static_cast<std::uint8_t>(value & 0x7F));
  out.push_back(static_cast<std::uint8_t>((value >> 7) & 0x7F));
}

inline std::uint16_t get_14bit(std::uint8_t lsb, std::uint8_t msb) {
  return static_cast<std::uint16_t>(lsb | (msb << 7));
}

// Little-endian 7-bit groups: at least `min_groups`, more while bits remain.
inline void put_7bit_groups(Bytes& out, std::uint32_t value, std::size_t min_groups) {
  std::size_t groups = 0;
  do {
    out.push_back(static_cast<std::uint8_t>(value & 0x7F));
    value >>= 7;
    ++groups;
  } while (value != 0 || groups < min_groups);
}

inline std::uint32_t get_7bit_groups(std::span<const std::uint8_t> groups) {
  std::uint32_t value = 0;
  for (std::size_t i = groups.size(); i-- > 0;) value = (value << 7) | groups[i];
  return value;
}

// Text as STRING_DATA and REPORT_FIRMWARE carry it: each byte as an LSB/MSB pair.
inline void put_text(Bytes& out, std::string_view text) {
  for (const char c : text) put_14bit(out, static_cast<unsigned char>(c));
}

enum class TextError : std::uint8_t { kNone, kHalfPair, kBeyondByte };

inline TextError get_text(std::span<const std::uint8_t> pairs, std::string& text) {
  if (pairs.size() % 2 != 0) return TextError::kHalfPair;
  text.clear();
  text.reserve(pairs.size() / 2);
  for (std::size_t i = 0; i < pairs.size(); i += 2) {
    const std::uint16_t value = get_14bit(pairs[i], pairs[i + 1]);
    if (value > 0xFF) return TextError::kBeyondByte;
    text.push_back(static_cast<char>(value));
  }
  return TextError::kNone;
}

// A STRING_DATA payload, either direction: empty when the text was read, else what is wrong.
inline std::string_view get_string_data(std::span<const std::uint8_t> payload, std::string& text) {
  switch (get_text(payload, text)) {
    case TextError::kHalfPair:
      return "string ends in half a 7-bit pair";
    case TextError::kBeyondByte:
      return "string character beyond 8 bits";
    case TextError::kNone:
      break;
  }
  return {};
}

inline bool all_data_bytes(std::span<const std::uint8_t> bytes) {
  for (const std::uint8_t b : bytes) {
    if (b > 0x7F) return false;
  }
  return true;
}

inline void put_sysex(Bytes& out, std::uint8_t id) {
  out.push_back(kStartSysex);
  out.push_back(id);
}

// A whole sysex around a payload of data bytes. Byte by byte into reserved space: GCC 12 at -O3
// reports a range insert after the two header bytes as out of bounds (a false positive).
inline void put_whole_sysex(Bytes& out, std::uint8_t id, std::span<const std::uint8_t> payload) {
  out.reserve(out.size() + payload.size() + 3);
  put_sysex(out, id);
  for (const std::uint8_t byte : payload) out.push_back(byte);
  out.push_back(kEndSysex);
}

// Visitor from lambdas.
template <class... Fs>
struct Overloaded : Fs... {
  using Fs::operator()...;
};
template <class... Fs>
Overloaded(Fs...) -> Overloaded<Fs...>;

}  // namespace relay::firmata::detail
