#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace relay {

// The compact scan format of `laser_scan_data.ranges_packed` / `intensities_packed`, byte for byte
// what SQL `laser_values_pack` / `laser_values_unpack` (schema/010) produce and accept, so the
// writer can pack in C++ and COPY the bytes while psql users insert arrays through the view.
//
// Byte 0 is a tag. Tag 1 ("delta16 planes"): zigzagged deltas to the previous value, all high
// bytes first, then all low bytes; neighbouring ranges of a real scan differ by little, so the
// high-byte plane is nearly all zero and the column's lz4 shrinks it to almost nothing. Tag 2
// ("raw32"): big-endian int32 values, for arrays whose neighbours are too far apart for tag 1.

// Tag 1 whenever every zigzagged delta fits 16 bits (the empty array included), tag 2 otherwise.
std::vector<std::uint8_t> pack_scan_values(std::span<const std::int32_t> values);

// nullopt for bytes no packer produces: empty input, an unknown tag, a length that is not
// 1 + 2n (tag 1) or 1 + 4n (tag 2), or tag-1 deltas whose running sum leaves int32.
std::optional<std::vector<std::int32_t>> unpack_scan_values(std::span<const std::uint8_t> bytes);

}  // namespace relay
