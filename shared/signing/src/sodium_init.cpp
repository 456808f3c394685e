#include "sodium_init.hpp"

#include <sodium.h>

#include <stdexcept>

namespace relay::signing::detail {

void ensure_sodium() {
  // A function-local static makes the first call race-free; later calls only read the result.
  static const int result = sodium_init();
  if (result < 0) throw std::runtime_error("libsodium failed to initialize");
}

}  // namespace relay::signing::detail
