#pragma once

// Helpers of the firmata tests: byte streams through the stream decoders, results compared.

#include <gtest/gtest.h>

#include <cstdint>
#include <span>
#include <vector>

#include "relay/firmata/stream_decoder.hpp"

namespace relay::firmata::test {

template <typename Result>
bool same_result(const Result& a, const Result& b) {
  if (a.has_value() != b.has_value()) return false;
  return a.has_value() ? *a == *b : a.error() == b.error();
}

template <typename Decoder>
std::vector<typename Decoder::Result> decode_all(const Bytes& bytes) {
  Decoder decoder;
  return decoder.feed(bytes);
}

template <typename Decoder>
std::vector<typename Decoder::Result> decode_in_chunks(const Bytes& bytes,
                                                       const std::vector<std::size_t>& cuts) {
  Decoder decoder;
  std::vector<typename Decoder::Result> results;
  std::size_t from = 0;
  const auto take = [&](std::size_t to) {
    auto more = decoder.feed(std::span(bytes).subspan(from, to - from));
    results.insert(results.end(), more.begin(), more.end());
    from = to;
  };
  for (const std::size_t cut : cuts) take(cut);
  take(bytes.size());
  return results;
}

template <typename Result>
::testing::AssertionResult same_results(const std::vector<Result>& actual,
                                        const std::vector<Result>& expected) {
  if (actual.size() != expected.size()) {
    return ::testing::AssertionFailure()
           << actual.size() << " results, expected " << expected.size();
  }
  for (std::size_t i = 0; i < actual.size(); ++i) {
    if (!same_result(actual[i], expected[i])) {
      return ::testing::AssertionFailure() << "result " << i << " differs";
    }
  }
  return ::testing::AssertionSuccess();
}

// The one message `bytes` decode to; fails the test when they are not exactly one message.
inline BoardMessage one_board_message(const Bytes& bytes) {
  const auto results = decode_all<BoardStreamDecoder>(bytes);
  EXPECT_EQ(results.size(), 1u);
  if (results.size() != 1 || !results[0].has_value()) {
    ADD_FAILURE() << "not one valid board message"
                  << (results.size() == 1 ? ": " + describe(results[0].error()) : "");
    return UnknownSysex{};
  }
  return *results[0];
}

inline HostMessage one_host_message(const Bytes& bytes) {
  const auto results = decode_all<HostStreamDecoder>(bytes);
  EXPECT_EQ(results.size(), 1u);
  if (results.size() != 1 || !results[0].has_value()) {
    ADD_FAILURE() << "not one valid host message"
                  << (results.size() == 1 ? ": " + describe(results[0].error()) : "");
    return UnknownSysex{};
  }
  return *results[0];
}

template <typename Decoder>
DecodeError one_error(const Bytes& bytes) {
  const auto results = decode_all<Decoder>(bytes);
  EXPECT_EQ(results.size(), 1u);
  if (results.size() != 1 || results[0].has_value()) {
    ADD_FAILURE() << "not exactly one decode error";
    return {};
  }
  return results[0].error();
}

}  // namespace relay::firmata::test
