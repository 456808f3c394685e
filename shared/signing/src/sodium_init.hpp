#pragma once

namespace relay::signing::detail {

// Initializes libsodium once per process; every entry point that touches libsodium calls it
// first. Throws std::runtime_error when libsodium cannot initialize (no entropy source).
void ensure_sodium();

}  // namespace relay::signing::detail
