#include "relay/canopen/sdo.hpp"

#include <stdexcept>
#include <string>

#include "byte_order.hpp"
#include "frame_checks.hpp"
#include "relay/canopen/cob_id.hpp"

namespace relay::canopen {
namespace {

// Command byte layout: bits 7-5 command specifier, then n (bits 3-2, number of bytes of the
// 4-byte data field that do NOT contain data), e (bit 1, expedited), s (bit 0, size indicated).
constexpr std::uint8_t kCcsDownloadInitiate = 1;
constexpr std::uint8_t kCcsUploadInitiate = 2;
constexpr std::uint8_t kScsUploadInitiate = 2;
constexpr std::uint8_t kScsDownloadInitiate = 3;
constexpr std::uint8_t kCsAbort = 4;  // 0x80 >> 5
constexpr std::uint8_t kExpeditedBit = 0x02;
constexpr std::uint8_t kSizeBit = 0x01;

void require_size(std::uint8_t size_bytes, const char* what) {
  if (size_bytes < 1 || size_bytes > 4) {
    throw std::invalid_argument(std::string(what) + ": expedited size " +
                                std::to_string(size_bytes) + " is outside 1..4 bytes");
  }
}

can::CanFrame make_sdo_frame(std::uint32_t cob_id, std::uint8_t command, std::uint16_t index,
                             std::uint8_t subindex, std::uint32_t data) {
  can::CanFrame frame;
  frame.id = cob_id;
  frame.dlc = 8;
  frame.data[0] = command;
  detail::put_le(frame.data, 1, index, 2);
  frame.data[3] = subindex;
  detail::put_le(frame.data, 4, data, 4);
  return frame;
}

}  // namespace

std::string_view sdo_abort_description(std::uint32_t abort_code) {
  switch (abort_code) {
    case sdo_abort::kToggleBit:
      return "toggle bit not alternated";
    case sdo_abort::kTimeout:
      return "SDO protocol timed out";
    case sdo_abort::kUnknownCommand:
      return "client/server command specifier not valid or unknown";
    case 0x05040002:
      return "invalid block size";
    case 0x05040003:
      return "invalid sequence number";
    case 0x05040004:
      return "CRC error";
    case sdo_abort::kOutOfMemory:
      return "out of memory";
    case sdo_abort::kUnsupportedAccess:
      return "unsupported access to an object";
    case sdo_abort::kWriteOnly:
      return "attempt to read a write only object";
    case sdo_abort::kReadOnly:
      return "attempt to write a read only object";
    case sdo_abort::kObjectDoesNotExist:
      return "object does not exist in the object dictionary";
    case sdo_abort::kNotMappable:
      return "object cannot be mapped to the PDO";
    case sdo_abort::kPdoLengthExceeded:
      return "number and length of the objects to be mapped would exceed PDO length";
    case sdo_abort::kParameterIncompatible:
      return "general parameter incompatibility";
    case sdo_abort::kInternalIncompatible:
      return "general internal incompatibility in the device";
    case sdo_abort::kHardwareError:
      return "access failed due to a hardware error";
    case sdo_abort::kLengthMismatch:
      return "data type does not match, length of service parameter does not match";
    case sdo_abort::kLengthTooHigh:
      return "data type does not match, length of service parameter too high";
    case sdo_abort::kLengthTooLow:
      return "data type does not match, length of service parameter too low";
    case sdo_abort::kSubIndexDoesNotExist:
      return "sub-index does not exist";
    case sdo_abort::kInvalidValue:
      return "invalid value for parameter (download only)";
    case sdo_abort::kValueTooHigh:
      return "value of parameter written too high (download only)";
    case sdo_abort::kValueTooLow:
      return "value of parameter written too low (download only)";
    case 0x06090036:
      return "maximum value is less than minimum value";
    case 0x060A0023:
      return "resource not available: SDO connection";
    case sdo_abort::kGeneralError:
      return "general error";
    case sdo_abort::kCannotStore:
      return "data cannot be transferred or stored to the application";
    case sdo_abort::kCannotStoreLocalControl:
      return "data cannot be transferred or stored to the application because of local control";
    case sdo_abort::kCannotStoreDeviceState:
      return "data cannot be transferred or stored to the application because of the present "
             "device state";
    case sdo_abort::kNoObjectDictionary:
      return "object dictionary dynamic generation fails or no object dictionary is present";
    case sdo_abort::kNoData:
      return "no data available";
  }
  return "unknown abort code";
}

can::CanFrame make_sdo_download(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex,
                                std::uint32_t value, std::uint8_t size_bytes) {
  detail::require_node(node_id, "make_sdo_download");
  require_size(size_bytes, "make_sdo_download");
  const auto command = static_cast<std::uint8_t>(
      (kCcsDownloadInitiate << 5) | ((4 - size_bytes) << 2) | kExpeditedBit | kSizeBit);
  return make_sdo_frame(cob::kSdoRx + node_id, command, index, subindex,
                        value & detail::size_mask(size_bytes));
}

can::CanFrame make_sdo_upload_request(std::uint8_t node_id, std::uint16_t index,
                                      std::uint8_t subindex) {
  detail::require_node(node_id, "make_sdo_upload_request");
  return make_sdo_frame(cob::kSdoRx + node_id, kCcsUploadInitiate << 5, index, subindex, 0);
}

can::CanFrame make_sdo_client_abort(std::uint8_t node_id, std::uint16_t index,
                                    std::uint8_t subindex, std::uint32_t abort_code) {
  detail::require_node(node_id, "make_sdo_client_abort");
  return make_sdo_frame(cob::kSdoRx + node_id, kCsAbort << 5, index, subindex, abort_code);
}

FrameResult<SdoResponse> parse_sdo_response(const can::CanFrame& frame) {
  const FrameResult<std::uint8_t> node = detail::node_of_data_frame(frame, cob::kSdoTx, 8);
  if (!node) return Unexpected(node.error());

  SdoResponse response;
  response.node_id = *node;
  const std::uint8_t command = frame.data[0];
  response.index = static_cast<std::uint16_t>(detail::get_le(frame.data, 1, 2));
  response.subindex = frame.data[3];
  const std::uint32_t data = detail::get_le(frame.data, 4, 4);

  switch (command >> 5) {
    case kScsDownloadInitiate:
      response.kind = SdoResponse::Kind::kDownloadAck;
      return response;
    case kScsUploadInitiate: {
      const bool expedited = (command & kExpeditedBit) != 0;
      const bool size_indicated = (command & kSizeBit) != 0;
      if (expedited) {
        response.kind = SdoResponse::Kind::kUploadExpedited;
        response.size_bytes =
            size_indicated ? static_cast<std::uint8_t>(4 - ((command >> 2) & 0x03)) : 4;
        response.value = data & detail::size_mask(response.size_bytes);
      } else {
        response.kind = SdoResponse::Kind::kUploadSegmented;
        response.value = size_indicated ? data : 0;
      }
      return response;
    }
    case kCsAbort:
      response.kind = SdoResponse::Kind::kAbort;
      response.abort_code = data;
      return response;
    default:
      return Unexpected(FrameError::kBadCommand);
  }
}

FrameResult<SdoRequest> parse_sdo_request(const can::CanFrame& frame) {
  const FrameResult<std::uint8_t> node = detail::node_of_data_frame(frame, cob::kSdoRx, 8);
  if (!node) return Unexpected(node.error());

  SdoRequest request;
  request.node_id = *node;
  const std::uint8_t command = frame.data[0];
  request.index = static_cast<std::uint16_t>(detail::get_le(frame.data, 1, 2));
  request.subindex = frame.data[3];
  const std::uint32_t data = detail::get_le(frame.data, 4, 4);

  switch (command >> 5) {
    case kCcsDownloadInitiate:
      request.size_indicated = (command & kSizeBit) != 0;
      if ((command & kExpeditedBit) != 0) {
        request.kind = SdoRequest::Kind::kDownloadExpedited;
        request.size_bytes =
            request.size_indicated ? static_cast<std::uint8_t>(4 - ((command >> 2) & 0x03)) : 4;
        request.value = data & detail::size_mask(request.size_bytes);
      } else {
        request.kind = SdoRequest::Kind::kDownloadSegmented;
        request.value = data;
      }
      return request;
    case kCcsUploadInitiate:
      request.kind = SdoRequest::Kind::kUpload;
      return request;
    case kCsAbort:
      request.kind = SdoRequest::Kind::kAbort;
      request.abort_code = data;
      return request;
    default:
      request.kind = SdoRequest::Kind::kUnsupported;
      return request;
  }
}

can::CanFrame make_sdo_download_ack(std::uint8_t node_id, std::uint16_t index,
                                    std::uint8_t subindex) {
  detail::require_node(node_id, "make_sdo_download_ack");
  return make_sdo_frame(cob::kSdoTx + node_id, kScsDownloadInitiate << 5, index, subindex, 0);
}

can::CanFrame make_sdo_upload_response(std::uint8_t node_id, std::uint16_t index,
                                       std::uint8_t subindex, std::uint32_t value,
                                       std::uint8_t size_bytes) {
  detail::require_node(node_id, "make_sdo_upload_response");
  require_size(size_bytes, "make_sdo_upload_response");
  const auto command = static_cast<std::uint8_t>(
      (kScsUploadInitiate << 5) | ((4 - size_bytes) << 2) | kExpeditedBit | kSizeBit);
  return make_sdo_frame(cob::kSdoTx + node_id, command, index, subindex,
                        value & detail::size_mask(size_bytes));
}

can::CanFrame make_sdo_server_abort(std::uint8_t node_id, std::uint16_t index,
                                    std::uint8_t subindex, std::uint32_t abort_code) {
  detail::require_node(node_id, "make_sdo_server_abort");
  return make_sdo_frame(cob::kSdoTx + node_id, kCsAbort << 5, index, subindex, abort_code);
}

}  // namespace relay::canopen
