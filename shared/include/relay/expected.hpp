#pragma once

#include <stdexcept>
#include <type_traits>
#include <utility>
#include <variant>

namespace relay {

// The error half of an Expected, spelled the way std::unexpected is so that code moves to
// std::expected unchanged once every supported compiler has it (GCC 12 does; clang 14, which the
// sanitizer and fuzz builds use, does not).
template <typename E>
class Unexpected {
 public:
  explicit Unexpected(E error) : error_(std::move(error)) {}
  const E& error() const& { return error_; }
  E&& error() && { return std::move(error_); }

 private:
  E error_;
};

template <typename E>
Unexpected(E) -> Unexpected<E>;

class BadExpectedAccess : public std::logic_error {
 public:
  BadExpectedAccess() : std::logic_error("Expected: value() of a result that holds an error") {}
};

// A value or the reason there is none: what every decoder fed from outside returns, because a
// malformed frame, line or reply is an expected event on a real link and the hot paths that meet
// it (the CAN loop, the 40 Hz scan reader) must not throw. A subset of std::expected's interface.
template <typename T, typename E>
class Expected {
 public:
  using value_type = T;
  using error_type = E;

  Expected(const T& value) : state_(std::in_place_index<0>, value) {}        // NOLINT
  Expected(T&& value) : state_(std::in_place_index<0>, std::move(value)) {}  // NOLINT
  template <typename G>
  Expected(const Unexpected<G>& error)  // NOLINT(google-explicit-constructor)
      : state_(std::in_place_index<1>, error.error()) {}
  template <typename G>
  Expected(Unexpected<G>&& error)  // NOLINT(google-explicit-constructor)
      : state_(std::in_place_index<1>, std::move(error).error()) {}

  bool has_value() const { return state_.index() == 0; }
  explicit operator bool() const { return has_value(); }

  const T& value() const& {
    check();
    return std::get<0>(state_);
  }
  T& value() & {
    check();
    return std::get<0>(state_);
  }
  T&& value() && {
    check();
    return std::get<0>(std::move(state_));
  }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

  template <typename U>
  T value_or(U&& fallback) const& {
    return has_value() ? std::get<0>(state_) : static_cast<T>(std::forward<U>(fallback));
  }

  // Precondition: !has_value(); like std::expected, reading the error of a value is a bug.
  const E& error() const& { return std::get<1>(state_); }
  E& error() & { return std::get<1>(state_); }

 private:
  void check() const {
    if (!has_value()) throw BadExpectedAccess();
  }

  std::variant<T, E> state_;
};

}  // namespace relay
