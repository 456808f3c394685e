#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace relay::canopen {

// Objects of the CiA 402 drive profile and the CiA 301 communication area used here.
namespace od {
inline constexpr std::uint16_t kDeviceType = 0x1000;
inline constexpr std::uint16_t kErrorRegister = 0x1001;
inline constexpr std::uint16_t kConsumerHeartbeatTime = 0x1016;  // u32 array, see nmt.hpp
inline constexpr std::uint16_t kHeartbeatProducerTime = 0x1017;  // u16, ms, 0 = off
inline constexpr std::uint16_t kIdentity = 0x1018;
inline constexpr std::uint16_t kRpdo1Communication = 0x1400;
inline constexpr std::uint16_t kRpdo1Mapping = 0x1600;
inline constexpr std::uint16_t kTpdo1Communication = 0x1800;
inline constexpr std::uint16_t kTpdo1Mapping = 0x1A00;
inline constexpr std::uint16_t kErrorCode = 0x603F;                // u16, last drive error
inline constexpr std::uint16_t kControlword = 0x6040;              // u16
inline constexpr std::uint16_t kStatusword = 0x6041;               // u16
inline constexpr std::uint16_t kModesOfOperation = 0x6060;         // i8
inline constexpr std::uint16_t kModesOfOperationDisplay = 0x6061;  // i8
inline constexpr std::uint16_t kVelocityActualValue = 0x606C;      // i32
inline constexpr std::uint16_t kProfileAcceleration = 0x6083;      // u32
inline constexpr std::uint16_t kProfileDeceleration = 0x6084;      // u32
inline constexpr std::uint16_t kQuickStopDeceleration = 0x6085;    // u32
inline constexpr std::uint16_t kTargetVelocity = 0x60FF;           // i32
}  // namespace od

inline constexpr std::int8_t kModeProfileVelocity = 3;

// Controlword commands (CiA 402 device control). Fault reset acts on the rising edge of bit 7.
namespace controlword {
inline constexpr std::uint16_t kDisableVoltage = 0x0000;
inline constexpr std::uint16_t kQuickStop = 0x0002;
inline constexpr std::uint16_t kShutdown = 0x0006;
inline constexpr std::uint16_t kSwitchOn = 0x0007;
inline constexpr std::uint16_t kDisableOperation = 0x0007;
inline constexpr std::uint16_t kEnableOperation = 0x000F;
inline constexpr std::uint16_t kFaultReset = 0x0080;
inline constexpr std::uint16_t kFaultResetBit = 0x0080;
inline constexpr std::uint16_t kHaltBit = 0x0100;
}  // namespace controlword

// The command a controlword encodes, by the masks of the CiA 402 command table (bits 0-3 and
// 7; other bits are mode specific). kNone: a pattern the table does not define.
enum class Cia402Command : std::uint8_t {
  kNone,
  kShutdown,
  kSwitchOn,         // also "disable operation" when coming from operation enabled
  kEnableOperation,  // switch on + enable operation
  kDisableVoltage,
  kQuickStop,
  kFaultReset,  // bit 7 set; only its rising edge counts
};
Cia402Command decode_controlword(std::uint16_t controlword);

// The power state machine of a CiA 402 drive.
enum class Cia402State : std::uint8_t {
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
};
std::string_view to_string(Cia402State state);
std::string_view to_string(Cia402Command command);

// Decodes bits 0-3, 5, 6 of 0x6041 with the standard masks; nullopt for a combination the
// profile does not define.
std::optional<Cia402State> decode_statusword(std::uint16_t statusword);

// The state bits (0-3, 5, 6) of a statusword in the given state, for drive emulation.
std::uint16_t statusword_bits(Cia402State state);

namespace statusword {
inline constexpr std::uint16_t kVoltageEnabled = 0x0010;  // bit 4
inline constexpr std::uint16_t kWarning = 0x0080;         // bit 7
inline constexpr std::uint16_t kRemote = 0x0200;          // bit 9
inline constexpr std::uint16_t kTargetReached = 0x0400;   // bit 10
inline constexpr std::uint16_t kSpeedZero = 0x1000;       // bit 12 in profile velocity mode
}  // namespace statusword

}  // namespace relay::canopen
