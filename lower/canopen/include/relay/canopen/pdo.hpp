#pragma once

#include <cstdint>
#include <vector>

#include "relay/can/can_frame.hpp"
#include "relay/canopen/frame_error.hpp"

namespace relay::canopen {

// One PDO mapping entry as stored in 0x16xx / 0x1Axx: index << 16 | subindex << 8 | bits.
struct PdoMappingEntry {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint8_t bit_length = 0;

  std::uint32_t encode() const;
  static PdoMappingEntry decode(std::uint32_t raw);
  bool operator==(const PdoMappingEntry&) const = default;
};

// Bit 31 of a PDO COB-ID entry (sub 1 of 0x14xx/0x18xx): set = PDO not valid (disabled).
inline constexpr std::uint32_t kPdoInvalidBit = 0x80000000;
// Transmission type 255: event-driven (manufacturer/profile specific events, event timer).
inline constexpr std::uint8_t kTransmissionTypeEvent = 255;

// The mapping this system uses, the same on every drive:
//   RPDO1 (0x200 + node) = controlword 0x6040 (u16) + target velocity 0x60FF (i32), 6 bytes;
//   TPDO1 (0x180 + node) = statusword 0x6041 (u16) + velocity actual value 0x606C (i32).
const std::vector<PdoMappingEntry>& rpdo1_mapping();
const std::vector<PdoMappingEntry>& tpdo1_mapping();

struct Rpdo1 {
  std::uint16_t controlword = 0;
  std::int32_t target_velocity = 0;  // drive velocity units
};
struct Tpdo1 {
  std::uint16_t statusword = 0;
  std::int32_t velocity_actual = 0;  // drive velocity units
};

can::CanFrame make_rpdo1(std::uint8_t node_id, const Rpdo1& pdo);
can::CanFrame make_tpdo1(std::uint8_t node_id, const Tpdo1& pdo);
// An error unless the COB-ID is 0x201..0x27F (resp. 0x181..0x1FF) and dlc is 6.
FrameResult<Rpdo1> parse_rpdo1(const can::CanFrame& frame);
FrameResult<Tpdo1> parse_tpdo1(const can::CanFrame& frame);

// One expedited SDO download of a configuration step.
struct SdoWrite {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint32_t value = 0;
  std::uint8_t size_bytes = 4;
  bool operator==(const SdoWrite&) const = default;
};

// The CiA 301 procedure to (re)map a PDO: invalidate it (COB-ID bit 31), set the number of
// mapped objects to 0, write the entries, write their number, set the transmission type (and
// the event timer in ms for TPDOs when non-zero), then write the COB-ID without bit 31.
// communication_index is 0x14xx/0x18xx, mapping_index 0x16xx/0x1Axx.
std::vector<SdoWrite> pdo_mapping_writes(std::uint16_t communication_index,
                                         std::uint16_t mapping_index, std::uint32_t cob_id,
                                         const std::vector<PdoMappingEntry>& entries,
                                         std::uint8_t transmission_type,
                                         std::uint16_t event_timer_ms = 0);

}  // namespace relay::canopen
