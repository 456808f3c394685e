#include "relay/scan_packing.hpp"

#include <algorithm>
#include <limits>

namespace relay {
namespace {

constexpr std::uint8_t kTagDelta16 = 1;
constexpr std::uint8_t kTagRaw32 = 2;

// Two int32 values can be 2^32 - 1 apart, so deltas and their zigzag codes live in 64 bits;
// int32 arithmetic here would overflow (undefined) exactly on the inputs that need tag 2.
std::uint64_t zigzag(std::int64_t delta) {
  return delta >= 0 ? static_cast<std::uint64_t>(delta) * 2
                    : static_cast<std::uint64_t>(-delta) * 2 - 1;
}

std::int64_t unzigzag(std::uint32_t code) {
  const auto half = static_cast<std::int64_t>(code >> 1);
  return (code & 1U) != 0 ? -half - 1 : half;
}

bool fits_int32(std::int64_t value) {
  return value >= std::numeric_limits<std::int32_t>::min() &&
         value <= std::numeric_limits<std::int32_t>::max();
}

}  // namespace

std::vector<std::uint8_t> pack_scan_values(std::span<const std::int32_t> values) {
  const std::size_t n = values.size();
  std::vector<std::uint64_t> codes(n);
  std::int64_t previous = 0;
  for (std::size_t i = 0; i < n; ++i) {
    codes[i] = zigzag(static_cast<std::int64_t>(values[i]) - previous);
    previous = values[i];
  }

  std::vector<std::uint8_t> out;
  if (std::all_of(codes.begin(), codes.end(), [](std::uint64_t z) { return z < 65536; })) {
    out.resize(1 + 2 * n);
    out[0] = kTagDelta16;
    for (std::size_t i = 0; i < n; ++i) {
      out[1 + i] = static_cast<std::uint8_t>(codes[i] >> 8);
      out[1 + n + i] = static_cast<std::uint8_t>(codes[i] & 0xFFU);
    }
    return out;
  }

  out.resize(1 + 4 * n);
  out[0] = kTagRaw32;
  for (std::size_t i = 0; i < n; ++i) {
    // Two's complement through uint32 is well defined, whatever the sign.
    const auto bits = static_cast<std::uint32_t>(values[i]);
    out[1 + 4 * i] = static_cast<std::uint8_t>(bits >> 24);
    out[2 + 4 * i] = static_cast<std::uint8_t>(bits >> 16);
    out[3 + 4 * i] = static_cast<std::uint8_t>(bits >> 8);
    out[4 + 4 * i] = static_cast<std::uint8_t>(bits);
  }
  return out;
}

std::optional<std::vector<std::int32_t>> unpack_scan_values(std::span<const std::uint8_t> bytes) {
  if (bytes.empty()) return std::nullopt;
  const std::size_t payload = bytes.size() - 1;

  if (bytes[0] == kTagDelta16) {
    if (payload % 2 != 0) return std::nullopt;
    const std::size_t n = payload / 2;
    std::vector<std::int32_t> values(n);
    std::int64_t sum = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const auto code = static_cast<std::uint32_t>(bytes[1 + i]) << 8 | bytes[1 + n + i];
      // A packer never writes a sum outside int32; such bytes are corrupt, not a value to wrap.
      sum += unzigzag(code);
      if (!fits_int32(sum)) return std::nullopt;
      values[i] = static_cast<std::int32_t>(sum);
    }
    return values;
  }

  if (bytes[0] == kTagRaw32) {
    if (payload % 4 != 0) return std::nullopt;
    const std::size_t n = payload / 4;
    std::vector<std::int32_t> values(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t bits = static_cast<std::uint32_t>(bytes[1 + 4 * i]) << 24 |
                                 static_cast<std::uint32_t>(bytes[2 + 4 * i]) << 16 |
                                 static_cast<std::uint32_t>(bytes[3 + 4 * i]) << 8 |
                                 static_cast<std::uint32_t>(bytes[4 + 4 * i]);
      // uint32 -> int32 is modular since C++20, the inverse of the packer's cast.
      values[i] = static_cast<std::int32_t>(bits);
    }
    return values;
  }

  return std::nullopt;
}

}  // namespace relay
