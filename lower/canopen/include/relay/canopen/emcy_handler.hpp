#pragma once

#include <cstdint>
#include <string>

#include "relay/canopen/emcy.hpp"

namespace relay::canopen {

// What an emergency message of the supervised node means for the master.
struct EmcyReport {
  enum class Kind : std::uint8_t {
    kErrorReset,  // error code 0: the node left its error state
    kFault,       // an error to report: description says which
    kStale,       // sent before the node's reset took effect; nothing to report (see .cpp)
  };
  Kind kind = Kind::kFault;
  std::uint16_t error_code = 0;
  std::uint8_t error_register = 0;
  std::string description;  // "EMCY 0x2310 continuous over-current (error register 0x01)"
};

// The EMCY consumer of one node: classifies its emergency messages and counts them.
class EmcyHandler {
 public:
  explicit EmcyHandler(std::uint8_t node_id) : node_id_(node_id) {}

  // before_boot_up: the master has reset the node and its boot-up message is not in yet.
  EmcyReport handle(const EmcyMessage& message, bool before_boot_up);

  std::uint64_t faults() const { return faults_; }
  std::uint64_t error_resets() const { return error_resets_; }

 private:
  std::uint8_t node_id_;
  std::uint64_t faults_ = 0;
  std::uint64_t error_resets_ = 0;
};

}  // namespace relay::canopen
