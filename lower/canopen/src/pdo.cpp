#include "relay/canopen/pdo.hpp"

#include <stdexcept>
#include <string>

#include "byte_order.hpp"
#include "frame_checks.hpp"
#include "relay/canopen/cia402.hpp"
#include "relay/canopen/cob_id.hpp"

namespace relay::canopen {
namespace {

can::CanFrame make_word_plus_velocity(std::uint32_t cob_id, std::uint16_t word,
                                      std::int32_t velocity) {
  can::CanFrame frame;
  frame.id = cob_id;
  frame.dlc = 6;
  detail::put_le(frame.data, 0, word, 2);
  detail::put_le(frame.data, 2, static_cast<std::uint32_t>(velocity), 4);
  return frame;
}

// Both PDOs of our mapping are a 16-bit word followed by a 32-bit velocity.
template <typename Pdo>
FrameResult<Pdo> parse_word_plus_velocity(const can::CanFrame& frame, std::uint32_t function_code) {
  const FrameResult<std::uint8_t> node = detail::node_of_data_frame(frame, function_code, 6);
  if (!node) return Unexpected(node.error());
  return Pdo{static_cast<std::uint16_t>(detail::get_le(frame.data, 0, 2)),
             static_cast<std::int32_t>(detail::get_le(frame.data, 2, 4))};
}

}  // namespace

std::uint32_t PdoMappingEntry::encode() const {
  return (static_cast<std::uint32_t>(index) << 16) | (static_cast<std::uint32_t>(subindex) << 8) |
         bit_length;
}

PdoMappingEntry PdoMappingEntry::decode(std::uint32_t raw) {
  return PdoMappingEntry{static_cast<std::uint16_t>(raw >> 16),
                         static_cast<std::uint8_t>((raw >> 8) & 0xFF),
                         static_cast<std::uint8_t>(raw & 0xFF)};
}

const std::vector<PdoMappingEntry>& rpdo1_mapping() {
  static const std::vector<PdoMappingEntry> mapping = {{od::kControlword, 0, 16},
                                                       {od::kTargetVelocity, 0, 32}};
  return mapping;
}

const std::vector<PdoMappingEntry>& tpdo1_mapping() {
  static const std::vector<PdoMappingEntry> mapping = {{od::kStatusword, 0, 16},
                                                       {od::kVelocityActualValue, 0, 32}};
  return mapping;
}

can::CanFrame make_rpdo1(std::uint8_t node_id, const Rpdo1& pdo) {
  detail::require_node(node_id, "make_rpdo1");
  return make_word_plus_velocity(cob::kRpdo1 + node_id, pdo.controlword, pdo.target_velocity);
}

can::CanFrame make_tpdo1(std::uint8_t node_id, const Tpdo1& pdo) {
  detail::require_node(node_id, "make_tpdo1");
  return make_word_plus_velocity(cob::kTpdo1 + node_id, pdo.statusword, pdo.velocity_actual);
}

FrameResult<Rpdo1> parse_rpdo1(const can::CanFrame& frame) {
  return parse_word_plus_velocity<Rpdo1>(frame, cob::kRpdo1);
}

FrameResult<Tpdo1> parse_tpdo1(const can::CanFrame& frame) {
  return parse_word_plus_velocity<Tpdo1>(frame, cob::kTpdo1);
}

std::vector<SdoWrite> pdo_mapping_writes(std::uint16_t communication_index,
                                         std::uint16_t mapping_index, std::uint32_t cob_id,
                                         const std::vector<PdoMappingEntry>& entries,
                                         std::uint8_t transmission_type,
                                         std::uint16_t event_timer_ms) {
  if (entries.size() > 8) {
    throw std::invalid_argument("pdo_mapping_writes: " + std::to_string(entries.size()) +
                                " entries, a PDO holds at most 8");
  }
  std::vector<SdoWrite> writes;
  writes.push_back({communication_index, 1, cob_id | kPdoInvalidBit, 4});
  writes.push_back({mapping_index, 0, 0, 1});
  for (std::size_t i = 0; i < entries.size(); ++i) {
    writes.push_back({mapping_index, static_cast<std::uint8_t>(i + 1), entries[i].encode(), 4});
  }
  writes.push_back({mapping_index, 0, static_cast<std::uint32_t>(entries.size()), 1});
  writes.push_back({communication_index, 2, transmission_type, 1});
  if (event_timer_ms != 0) writes.push_back({communication_index, 5, event_timer_ms, 2});
  writes.push_back({communication_index, 1, cob_id & ~kPdoInvalidBit, 4});
  return writes;
}

}  // namespace relay::canopen
