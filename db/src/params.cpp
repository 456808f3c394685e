#include "relay/db/params.hpp"

#include <array>
#include <charconv>

namespace relay::db {

Params& Params::add(std::string_view value) {
  values_.emplace_back(value);
  nulls_.push_back(false);
  return *this;
}

Params& Params::add(std::int64_t value) {
  std::array<char, 24> buf{};
  const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), value);
  values_.emplace_back(buf.data(), end);
  nulls_.push_back(false);
  return *this;
}

Params& Params::add(double value) {
  // Shortest text that reads back to the same double, so values round-trip exactly.
  std::array<char, 32> buf{};
  const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), value);
  values_.emplace_back(buf.data(), end);
  nulls_.push_back(false);
  return *this;
}

Params& Params::add_null() {
  values_.emplace_back();
  nulls_.push_back(true);
  return *this;
}

void Params::clear() {
  values_.clear();
  nulls_.clear();
}

const char* const* Params::values() const {
  pointers_.resize(values_.size());
  for (std::size_t i = 0; i < values_.size(); ++i) {
    pointers_[i] = nulls_[i] ? nullptr : values_[i].c_str();
  }
  return pointers_.data();
}

}  // namespace relay::db
