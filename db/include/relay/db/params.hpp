#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace relay::db {

// Text-format statement parameters. Values are always sent out of band (PQexecParams and
// friends), never spliced into SQL text.
class Params {
 public:
  Params() = default;

  Params& add(std::string_view value);
  Params& add(const char* value) { return add(std::string_view(value)); }
  Params& add(std::int64_t value);
  Params& add(std::int32_t value) { return add(static_cast<std::int64_t>(value)); }
  Params& add(double value);
  Params& add_null();
  template <typename T>
  Params& add(const std::optional<T>& value) {
    return value ? add(*value) : add_null();
  }

  int size() const { return static_cast<int>(values_.size()); }
  void clear();
  // Pointer array for libpq; valid until the next modification.
  const char* const* values() const;

 private:
  std::vector<std::string> values_;
  std::vector<bool> nulls_;
  mutable std::vector<const char*> pointers_;
};

}  // namespace relay::db
