#include "relay/canopen/emcy_handler.hpp"

#include <spdlog/spdlog.h>

#include "hex.hpp"

namespace relay::canopen {

EmcyReport EmcyHandler::handle(const EmcyMessage& message, bool before_boot_up) {
  EmcyReport report;
  report.error_code = message.error_code;
  report.error_register = message.error_register;
  if (message.is_error_reset()) {
    ++error_resets_;
    report.kind = EmcyReport::Kind::kErrorReset;
    spdlog::info("node {}: EMCY error reset (error register {})", node_id_,
                 detail::hex(message.error_register, 2));
    return report;
  }
  if (before_boot_up) {
    // A node sends in order, so an emergency that arrives before its boot-up message was
    // sent before the reset: it describes the state the reset and the bring-up's fault-reset
    // edge are about to clear. Failing the bring-up on it would make recovery from a fault
    // that stopped all four drives depend on how fast the bus drained their EMCYs.
    report.kind = EmcyReport::Kind::kStale;
    spdlog::warn("node {}: EMCY {} {} sent before the reset, ignored by the bring-up", node_id_,
                 detail::hex(message.error_code, 4), emcy_error_description(message.error_code));
    return report;
  }
  ++faults_;
  report.kind = EmcyReport::Kind::kFault;
  report.description = "EMCY " + detail::hex(message.error_code, 4) + " " +
                       std::string(emcy_error_description(message.error_code)) +
                       " (error register " + detail::hex(message.error_register, 2) + ")";
  return report;
}

}  // namespace relay::canopen
