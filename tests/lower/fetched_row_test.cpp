// Poison rows (issue 10, defect 2): whatever a row's columns hold, converting it never throws
// and yields either the command or why it cannot be one, with its seq, so it is acked.
#include "relay/lower/fetched_row.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace relay::lower {
namespace {

CommandRowText good_row() {
  CommandRowText t;
  t.seq = 12;
  t.issued_at_us = "1800000000000000";
  t.expires_at_us = "1800000000500000";
  t.kind = "mode";
  t.mode = "forward";
  t.speed_mps = "0.2";
  t.rule = "paper.d1_clear";
  return t;
}

TEST(FetchedRow, ConvertsATextRowExactly) {
  CommandRowText t = good_row();
  t.key_id = "host-a";
  const std::string signature(128, 'a');
  t.signature_hex = signature;
  const FetchedRow row = convert_command_row(7, t);
  ASSERT_EQ(row.unreadable, "");
  EXPECT_EQ(row.command.robot_id, 7);
  EXPECT_EQ(row.command.seq, 12);
  EXPECT_EQ(row.command.issued_at.time_since_epoch().count(), 1800000000000000);
  EXPECT_EQ(row.command.expires_at.time_since_epoch().count(), 1800000000500000);
  EXPECT_EQ(row.command.speed_mps, 0.2);
  EXPECT_TRUE(std::isnan(row.command.twist.vx_mps));  // NULL is not zero
  EXPECT_EQ(row.command.key_id, "host-a");
  EXPECT_EQ(row.command.signature, std::vector<std::uint8_t>(64, 0xaa));
}

TEST(FetchedRow, TimesBeyondInt64OrInfiniteMakeTheRowUnreadableWithItsSeq) {
  struct Case {
    const char* issued;
    const char* expires;
    const char* reason;
  };
  for (const Case& c : std::vector<Case>{
           {"1800000000000000", "Infinity", "expires_at is not a representable time"},
           {"-Infinity", "1800000000500000", "issued_at is not a representable time"},
           {"1800000000000000", "9224317929600000000", "expires_at is not a representable time"},
           {"1800000000000000.5", "1800000000500000", "issued_at is not a representable time"},
           {"", "1800000000500000", "issued_at is not a representable time"},
       }) {
    CommandRowText t = good_row();
    t.issued_at_us = c.issued;
    t.expires_at_us = c.expires;
    const FetchedRow row = convert_command_row(7, t);
    EXPECT_EQ(row.command.seq, 12);
    EXPECT_NE(row.unreadable.find(c.reason), std::string::npos) << row.unreadable;
  }
}

TEST(FetchedRow, NonFiniteNumbersConvertForTheValidatorToRejectAndGarbageIsUnreadable) {
  CommandRowText t = good_row();
  t.speed_mps = "NaN";
  t.vx_mps = "Infinity";
  t.wz_radps = "-Infinity";
  FetchedRow row = convert_command_row(7, t);
  EXPECT_EQ(row.unreadable, "");
  EXPECT_TRUE(std::isnan(*row.command.speed_mps));
  EXPECT_TRUE(std::isinf(row.command.twist.vx_mps));

  t = good_row();
  t.speed_mps = "fast";
  EXPECT_NE(convert_command_row(7, t).unreadable.find("speed_mps is not a number"),
            std::string::npos);
  t = good_row();
  t.signature_hex = "zz";
  EXPECT_EQ(convert_command_row(7, t).unreadable, "signature is not hex");
}

// Found by fuzz_command_validator (regressions/command_validator/nan_twist_column_*): a mode
// row whose vx_mps held 'NaN' read exactly like one whose twist columns are NULL, and ran.
TEST(FetchedRow, AStoredNaNInATwistColumnIsUnreadableBecauseItReadsAsNull) {
  for (const char* column : {"vx_mps", "vy_mps", "wz_radps"}) {
    CommandRowText t = good_row();
    const std::string_view name(column);
    (name == "vx_mps" ? t.vx_mps : name == "vy_mps" ? t.vy_mps : t.wz_radps) = "NaN";
    const FetchedRow row = convert_command_row(7, t);
    EXPECT_EQ(row.unreadable, std::string(column) + " is NaN, which cannot be told from NULL");
    EXPECT_EQ(row.command.seq, 12);
  }
  CommandRowText t = good_row();  // NULL twist columns stay readable (and NaN inside)
  EXPECT_EQ(convert_command_row(7, t).unreadable, "");
}

}  // namespace
}  // namespace relay::lower
