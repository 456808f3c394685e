#include "relay/expected.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <string>

namespace relay {
namespace {

enum class ParseError { kEmpty, kBadDigit };

Expected<int, ParseError> parse_digit(const std::string& text) {
  if (text.empty()) return Unexpected(ParseError::kEmpty);
  if (text[0] < '0' || text[0] > '9') return Unexpected(ParseError::kBadDigit);
  return text[0] - '0';
}

TEST(Expected, HoldsTheValueOrTheError) {
  const auto seven = parse_digit("7");
  ASSERT_TRUE(seven.has_value());
  EXPECT_TRUE(static_cast<bool>(seven));
  EXPECT_EQ(seven.value(), 7);
  EXPECT_EQ(*seven, 7);

  const auto empty = parse_digit("");
  EXPECT_FALSE(empty.has_value());
  EXPECT_EQ(empty.error(), ParseError::kEmpty);
  EXPECT_EQ(parse_digit("x").error(), ParseError::kBadDigit);
  EXPECT_EQ(parse_digit("x").value_or(-1), -1);
  EXPECT_EQ(parse_digit("3").value_or(-1), 3);
}

TEST(Expected, ReadingTheValueOfAnErrorThrowsInsteadOfReadingGarbage) {
  const auto bad = parse_digit("");
  EXPECT_THROW((void)bad.value(), BadExpectedAccess);
  EXPECT_THROW((void)*bad, BadExpectedAccess);
}

TEST(Expected, MovesOnlyTypesAndErrorsThatCarryText) {
  Expected<std::unique_ptr<int>, std::string> owned = std::make_unique<int>(5);
  ASSERT_TRUE(owned);
  std::unique_ptr<int> taken = std::move(owned).value();
  EXPECT_EQ(*taken, 5);

  Expected<std::unique_ptr<int>, std::string> failed = Unexpected(std::string("line 3: bad sum"));
  EXPECT_EQ(failed.error(), "line 3: bad sum");
  Expected<std::string, std::string> same_types = Unexpected(std::string("why"));
  EXPECT_FALSE(same_types);
  EXPECT_EQ(same_types.error(), "why");
  Expected<std::string, std::string> value = std::string("what");
  EXPECT_EQ(value->size(), 4u);
}

}  // namespace
}  // namespace relay
