#include "relay/lower/lower_config.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "relay/cli/cli.hpp"
#include "relay/signing/key_files.hpp"
#include "test_database.hpp"

namespace relay::lower {
namespace {

std::filesystem::path write_config(const std::string& json) {
  const auto path =
      std::filesystem::temp_directory_path() / ("lower_" + testing::unique_suffix() + ".json");
  std::ofstream(path) << json;
  return path;
}

TEST(LowerConfig, ReadsEveryFieldAndKeepsDefaultsForTheRest) {
  const auto path = write_config(R"({"robot_id": 7, "poll_period_ms": 50, "notify": false,
      "can": "slcan:/tmp/x", "node_ids": [5, 6, 7, 8],
      "limits": {"max_speed_mps": 0.3, "clock_skew_ms": 100},
      "platform": {"wheel_diameter_mm": 100}})");
  const LowerConfig c = load_lower_config(path);
  EXPECT_EQ(c.robot_id, 7);
  EXPECT_EQ(c.poll_period.count(), 50);
  EXPECT_FALSE(c.notify);
  EXPECT_EQ(c.can, "slcan:/tmp/x");
  EXPECT_EQ(c.node_ids[3], 8);
  EXPECT_DOUBLE_EQ(c.limits.max_speed_mps, 0.3);
  EXPECT_EQ(c.limits.clock_skew_allowance.count(), 100);
  EXPECT_DOUBLE_EQ(c.platform.wheel_diameter_m, 0.1);
  EXPECT_DOUBLE_EQ(c.platform.gear_ratio, 16.0);
  EXPECT_EQ(c.db_timeout.count(), 500);
  std::filesystem::remove(path);
}

TEST(LowerConfig, RejectsUnknownKeysAndBadValuesNamingTheKey) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {R"({"robot_idd": 1})", "robot_idd"},
      {R"({"limits": {"max_sped_mps": 1}})", "limits.max_sped_mps"},
      {R"({"poll_period_ms": 0})", "poll_period_ms"},
      {R"({"poll_period_ms": "fast"})", "poll_period_ms"},
      {R"({"notify": 1})", "notify"},
      {R"({"node_ids": [1, 2, 3]})", "node_ids"},
      {R"({"node_ids": [1, 2, 3, 300]})", "node_ids"},
      {R"({"limits": {"max_speed_mps": -1}})", "limits.max_speed_mps"},
      {R"({"platform": 5})", "platform"},
      {R"([1, 2])", "object"},
      {R"({"robot_id": 1,)", "JSON"},
      // Strictness of the text and of the numbers: each names its key.
      {R"({"db_timeout_ms": 1e400})", "\"db_timeout_ms\": 1e400 is out of range"},
      {R"({"db_timeout_ms": 500, "db_timeout_ms": 600})", "duplicate key \"db_timeout_ms\""},
      {R"({"limits": {"clock_skew_ms": 1, "clock_skew_ms": 2}})", "\"limits.clock_skew_ms\""},
      {R"({"db_timeout_ms": 99999999999})", "db_timeout_ms"},
      {R"({"robot_id": 18446744073709551615})", "robot_id"},
      {R"({"robot_id": -1})", "robot_id"},
      {R"({"poll_period_ms": 1.5})", "\"poll_period_ms\": 1.5 is not an integer"},
      {R"({"node_ids": [1, 2, 3, 4.5]})", "node_ids"},
      {R"({"node_ids": [-1, 2, 3, 4]})", "node_ids"},
      {R"({"node_ids": [1, 2, 2, 4]})", "node id 2 is listed twice"},
      {R"({"node_ids": [7, 7, 7, 7]})", "node id 7 is listed twice"},
      {R"({"drive_heartbeat_timeout_ms": 149})", "drive_heartbeat_timeout_ms"},
      {R"({"database": {"connect_timeout_s": 1}})", "database.connect_timeout_s"},
  };
  for (const auto& [json, key] : bad) {
    const auto path = write_config(json);
    try {
      load_lower_config(path);
      ADD_FAILURE() << "accepted " << json;
    } catch (const cli::UsageError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << json << ": " << e.what();
    }
    std::filesystem::remove(path);
  }
  EXPECT_THROW(load_lower_config("/nonexistent/lower.json"), cli::UsageError);
}

TEST(LowerConfig, ADirectoryAsTheConfigIsOneLineSayingSo) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("lower_dir_" + testing::unique_suffix());
  std::filesystem::create_directories(dir);
  try {
    load_lower_config(dir);
    ADD_FAILURE() << "accepted a directory";
  } catch (const cli::UsageError& e) {
    EXPECT_EQ(std::string(e.what()), "config " + dir.string() + ": is a directory");
  }
  std::filesystem::remove_all(dir);
}

// The text overload (the fuzz target's) reads no file: its key files are only resolved.
TEST(LowerConfig, TheTextOverloadResolvesKeyFilesWithoutReadingThem) {
  const LowerConfig c = parse_lower_config(
      R"({"node_ids": [4, 3, 2, 1], "signing": {"trusted_keys": ["keys/missing.pub"]}})",
      "config test", "/etc/relay");
  ASSERT_EQ(c.signing.trusted_keys.size(), 1u);
  EXPECT_EQ(c.signing.trusted_keys[0], std::filesystem::path("/etc/relay/keys/missing.pub"));
  EXPECT_EQ(c.node_ids, (std::vector<std::uint8_t>{4, 3, 2, 1}));
}

// A directory of its own with a config file and key files beside it.
class SigningConfigTest : public ::testing::Test {
 protected:
  SigningConfigTest()
      : dir_(std::filesystem::temp_directory_path() / ("lower_keys_" + testing::unique_suffix())) {
    std::filesystem::create_directories(dir_ / "keys");
    signing::write_key_pair(signing::generate_key_pair("host-2025"), dir_ / "keys");
    signing::write_key_pair(signing::generate_key_pair("operator"), dir_ / "keys");
  }
  ~SigningConfigTest() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path config(const std::string& json) {
    const auto path = dir_ / "lower.json";
    std::ofstream(path) << json;
    return path;
  }
  std::string usage_error(const std::string& json) {
    try {
      load_signing_policy(load_lower_config(config(json)).signing);
    } catch (const cli::UsageError& e) {
      return e.what();
    }
    return "(accepted)";
  }
  std::filesystem::path dir_;
};

TEST_F(SigningConfigTest, TrustedKeysAreReadRelativeToTheConfigFile) {
  const LowerConfig c = load_lower_config(config(R"({"signing": {
      "trusted_keys": ["keys/host-2025.pub", "keys/operator.pub"],
      "allow_unsigned_stop": true}})"));
  EXPECT_TRUE(c.signing.require_signatures);
  EXPECT_TRUE(c.signing.allow_unsigned_stop);
  ASSERT_EQ(c.signing.trusted_keys.size(), 2u);
  EXPECT_EQ(c.signing.trusted_keys[0], dir_ / "keys/host-2025.pub");
  const SigningPolicy policy = load_signing_policy(c.signing);
  EXPECT_EQ(policy.verifier.size(), 2u);
  EXPECT_TRUE(policy.require_signatures);
  // An absolute path is taken as it is.
  const LowerConfig absolute = load_lower_config(config(
      R"({"signing": {"trusted_keys": [")" + (dir_ / "keys/operator.pub").string() + R"("]}})"));
  EXPECT_EQ(load_signing_policy(absolute.signing).verifier.size(), 1u);
}

TEST_F(SigningConfigTest, SignaturesAreRequiredByDefaultAndNeedAKey) {
  const LowerConfig defaults = load_lower_config(config("{}"));
  EXPECT_TRUE(defaults.signing.require_signatures);
  EXPECT_FALSE(defaults.signing.allow_unsigned_stop);
  EXPECT_EQ(usage_error("{}").rfind("signing.trusted_keys is empty", 0), 0u) << usage_error("{}");
  const LowerConfig built_in;
  EXPECT_THROW(load_signing_policy(built_in.signing), cli::UsageError);
  // Explicitly unsigned: no key needed.
  const SigningPolicy lax = load_signing_policy(
      load_lower_config(config(R"({"signing": {"require_signatures": false}})")).signing);
  EXPECT_FALSE(lax.require_signatures);
  EXPECT_TRUE(lax.verifier.empty());
}

TEST_F(SigningConfigTest, BadSigningValuesNameTheKey) {
  std::ofstream(dir_ / "keys/garbage.pub") << "not a key\n";
  const std::vector<std::pair<std::string, std::string>> bad = {
      {R"({"signing": {"trusted_key": []}})", "signing.trusted_key"},
      {R"({"signing": {"trusted_keys": "keys/host-2025.pub"}})", "signing.trusted_keys"},
      {R"({"signing": {"trusted_keys": [1]}})", "signing.trusted_keys"},
      {R"({"signing": {"trusted_keys": ["keys/missing.pub"]}})", "missing.pub"},
      {R"({"signing": {"trusted_keys": ["keys/garbage.pub"]}})", "garbage.pub"},
      // A secret key where a public one belongs.
      {R"({"signing": {"trusted_keys": ["keys/host-2025.secret"]}})", "signing.trusted_keys"},
      {R"({"signing": {"require_signatures": "yes"}})", "signing.require_signatures"},
      {R"({"signing": {"allow_unsigned_stop": 1}})", "signing.allow_unsigned_stop"},
      {R"({"signing": []})", "signing"},
  };
  for (const auto& [json, key] : bad) {
    const std::string error = usage_error(json);
    EXPECT_NE(error.find(key), std::string::npos) << json << ": " << error;
  }
}

}  // namespace
}  // namespace relay::lower
