#pragma once

#include <cstdint>
#include <optional>

namespace relay::canopen {

// CiA 301 predefined connection set: COB-ID = function code + node id (1..127).
namespace cob {
inline constexpr std::uint32_t kNmt = 0x000;
inline constexpr std::uint32_t kSync = 0x080;
inline constexpr std::uint32_t kEmcy = 0x080;  // + node; 0x080 itself is SYNC
inline constexpr std::uint32_t kTpdo1 = 0x180;
inline constexpr std::uint32_t kRpdo1 = 0x200;
inline constexpr std::uint32_t kTpdo2 = 0x280;
inline constexpr std::uint32_t kRpdo2 = 0x300;
inline constexpr std::uint32_t kSdoTx = 0x580;  // server -> client (drive replies)
inline constexpr std::uint32_t kSdoRx = 0x600;  // client -> server (our requests)
inline constexpr std::uint32_t kHeartbeat = 0x700;
}  // namespace cob

inline constexpr std::uint8_t kMinNodeId = 1;
inline constexpr std::uint8_t kMaxNodeId = 127;

constexpr bool is_valid_node_id(unsigned node_id) {
  return node_id >= kMinNodeId && node_id <= kMaxNodeId;
}

// The node id in a COB-ID of the given function code, or nullopt when the COB-ID belongs to
// another function code (or would be node 0, which only NMT/SYNC use).
constexpr std::optional<std::uint8_t> node_of(std::uint32_t cob_id, std::uint32_t function_code) {
  if (cob_id <= function_code || cob_id > function_code + kMaxNodeId) return std::nullopt;
  return static_cast<std::uint8_t>(cob_id - function_code);
}

}  // namespace relay::canopen
