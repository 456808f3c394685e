#pragma once

#include <cstdint>
#include <string_view>

#include "relay/can/can_frame.hpp"
#include "relay/canopen/frame_error.hpp"

namespace relay::canopen {

// Expedited SDO transfers (CiA 301 section 7.2.4): up to four data bytes in one frame each
// way, which covers every object this system touches. Segmented and block transfers are not
// implemented; a segmented response is reported as such so the caller can abort it.

namespace sdo_abort {
inline constexpr std::uint32_t kToggleBit = 0x05030000;
inline constexpr std::uint32_t kTimeout = 0x05040000;
inline constexpr std::uint32_t kUnknownCommand = 0x05040001;
inline constexpr std::uint32_t kOutOfMemory = 0x05040005;
inline constexpr std::uint32_t kUnsupportedAccess = 0x06010000;
inline constexpr std::uint32_t kWriteOnly = 0x06010001;
inline constexpr std::uint32_t kReadOnly = 0x06010002;
inline constexpr std::uint32_t kObjectDoesNotExist = 0x06020000;
inline constexpr std::uint32_t kNotMappable = 0x06040041;
inline constexpr std::uint32_t kPdoLengthExceeded = 0x06040042;
inline constexpr std::uint32_t kParameterIncompatible = 0x06040043;
inline constexpr std::uint32_t kInternalIncompatible = 0x06040047;
inline constexpr std::uint32_t kHardwareError = 0x06060000;
inline constexpr std::uint32_t kLengthMismatch = 0x06070010;
inline constexpr std::uint32_t kLengthTooHigh = 0x06070012;
inline constexpr std::uint32_t kLengthTooLow = 0x06070013;
inline constexpr std::uint32_t kSubIndexDoesNotExist = 0x06090011;
inline constexpr std::uint32_t kInvalidValue = 0x06090030;
inline constexpr std::uint32_t kValueTooHigh = 0x06090031;
inline constexpr std::uint32_t kValueTooLow = 0x06090032;
inline constexpr std::uint32_t kGeneralError = 0x08000000;
inline constexpr std::uint32_t kCannotStore = 0x08000020;
inline constexpr std::uint32_t kCannotStoreLocalControl = 0x08000021;
inline constexpr std::uint32_t kCannotStoreDeviceState = 0x08000022;
inline constexpr std::uint32_t kNoObjectDictionary = 0x08000023;
inline constexpr std::uint32_t kNoData = 0x08000024;
}  // namespace sdo_abort

// "object does not exist in the object dictionary" etc.; "unknown abort code" otherwise.
std::string_view sdo_abort_description(std::uint32_t abort_code);

// ---- Client (our side) -> server (drive), COB-ID 0x600 + node ------------------------------

// Expedited download of size_bytes (1..4) little-endian bytes of value. Throws
// std::invalid_argument for a bad node id or size.
can::CanFrame make_sdo_download(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex,
                                std::uint32_t value, std::uint8_t size_bytes);
can::CanFrame make_sdo_upload_request(std::uint8_t node_id, std::uint16_t index,
                                      std::uint8_t subindex);
// An abort sent by the client (e.g. to cancel a segmented upload we do not support).
can::CanFrame make_sdo_client_abort(std::uint8_t node_id, std::uint16_t index,
                                    std::uint8_t subindex, std::uint32_t abort_code);

// ---- Server (drive) -> client, COB-ID 0x580 + node ------------------------------------------

struct SdoResponse {
  enum class Kind : std::uint8_t {
    kDownloadAck,      // scs 3: the write was accepted
    kUploadExpedited,  // scs 2, e = 1: value holds the data (size_bytes valid bytes)
    kUploadSegmented,  // scs 2, e = 0: value holds the announced size when s = 1
    kAbort,            // cs 0x80: abort_code set
  };
  Kind kind = Kind::kDownloadAck;
  std::uint8_t node_id = 0;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint32_t value = 0;      // little-endian bytes 4..7, bytes past size_bytes zeroed
  std::uint8_t size_bytes = 4;  // 1..4; 4 when the size is not indicated (s = 0)
  std::uint32_t abort_code = 0;
};

// An error for frames that are not a server SDO response: wrong COB-ID range, dlc != 8, remote
// frame, or a server command specifier this client does not know (segment/block traffic,
// kBadCommand).
FrameResult<SdoResponse> parse_sdo_response(const can::CanFrame& frame);

// ---- Server side helpers (drive simulator, tests) --------------------------------------------

struct SdoRequest {
  enum class Kind : std::uint8_t {
    kDownloadExpedited,  // value/size_bytes set
    kDownloadSegmented,  // initiate of a segmented download (not supported by the simulator)
    kUpload,
    kAbort,
    kUnsupported,  // any other client command specifier; answer with kUnknownCommand
  };
  Kind kind = Kind::kUpload;
  std::uint8_t node_id = 0;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint32_t value = 0;
  std::uint8_t size_bytes = 4;  // 4 when the client did not indicate the size
  bool size_indicated = false;
  std::uint32_t abort_code = 0;
};

// An error unless COB-ID 0x601..0x67F, dlc 8, data frame (an unknown command is kUnsupported,
// which the server answers, not an error).
FrameResult<SdoRequest> parse_sdo_request(const can::CanFrame& frame);

can::CanFrame make_sdo_download_ack(std::uint8_t node_id, std::uint16_t index,
                                    std::uint8_t subindex);
can::CanFrame make_sdo_upload_response(std::uint8_t node_id, std::uint16_t index,
                                       std::uint8_t subindex, std::uint32_t value,
                                       std::uint8_t size_bytes);
can::CanFrame make_sdo_server_abort(std::uint8_t node_id, std::uint16_t index,
                                    std::uint8_t subindex, std::uint32_t abort_code);

}  // namespace relay::canopen
