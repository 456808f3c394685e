#pragma once

#include "relay/signing/command_signature.hpp"

namespace relay::lower {

// Which commands the robot obeys: those signed by a key it lists. A stolen writer login or a
// tampered database can then store rows, but not rows that move the robot.
struct SigningPolicy {
  // false: unsigned rows run too (logged as a warning at start); a row signed with a listed key
  // is still verified, and a bad signature is always rejected.
  bool require_signatures = true;
  // An unsigned mode=stop may run even when signatures are required: stopping is always safe.
  bool allow_unsigned_stop = false;
  signing::SignatureVerifier verifier;
};

}  // namespace relay::lower
