#include "relay/host/host_config.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "relay/cli/cli.hpp"
#include "test_database.hpp"

namespace relay::host {
namespace {

class HostConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("host_config_" + testing::unique_suffix());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  HostConfig load(const std::string& json) {
    const auto file = dir_ / "host.json";
    std::ofstream(file) << json;
    return load_host_config(file);
  }
  // The UsageError message, or "" when the config loaded.
  std::string error_of(const std::string& json) {
    try {
      load(json);
      return "";
    } catch (const cli::UsageError& e) {
      return e.what();
    }
  }

  std::filesystem::path dir_;
};

TEST_F(HostConfigTest, DefaultsPassTheChecks) {
  const HostConfig c = load("{}");
  EXPECT_DOUBLE_EQ(c.max_speed_mps, 0.6);
  EXPECT_FALSE(c.signing_key_file);
  EXPECT_NO_THROW(check_host_config(c));
}

TEST_F(HostConfigTest, ARefreshNotBelowTheLeaseNamesBothKeys) {
  for (const char* json : {R"({"commands": {"ttl_ms": 400, "refresh_ms": 400}})",
                           R"({"commands": {"ttl_ms": 100}})"}) {
    const std::string e = error_of(json);
    EXPECT_NE(e.find("commands.refresh_ms"), std::string::npos) << json << ": " << e;
    EXPECT_NE(e.find("commands.ttl_ms"), std::string::npos) << json << ": " << e;
  }
  EXPECT_EQ(error_of(R"({"commands": {"ttl_ms": 400, "refresh_ms": 399}})"), "");
}

TEST_F(HostConfigTest, ASpeedAboveTheRobotsLimitOrNotAboveZeroIsRefused) {
  const std::string above = error_of(R"({"platform": {"speed_mps": 0.6000001}})");
  EXPECT_NE(above.find("platform.speed_mps"), std::string::npos) << above;
  EXPECT_NE(above.find("limits.max_speed_mps"), std::string::npos) << above;
  // Enough digits that the message does not say "0.6 exceeds 0.6".
  EXPECT_NE(above.find("0.6000001"), std::string::npos) << above;
  const std::string zero = error_of(R"({"platform": {"speed_mps": 0}})");
  EXPECT_NE(zero.find("platform.speed_mps"), std::string::npos) << zero;
  const std::string limit = error_of(R"({"limits": {"max_speed_mps": 0}})");
  EXPECT_NE(limit.find("limits.max_speed_mps"), std::string::npos) << limit;
  EXPECT_NE(error_of(R"({"limits": {"max_speed": 1}})").find("limits.max_speed"),
            std::string::npos);
  // A robot configured for more takes more, when the host is told so.
  EXPECT_EQ(error_of(R"({"platform": {"speed_mps": 0.8}, "limits": {"max_speed_mps": 1.0}})"), "");
  EXPECT_EQ(error_of(R"({"platform": {"speed_mps": 0.6}})"), "");
}

TEST_F(HostConfigTest, TheKeyFileIsRelativeToTheConfigFile) {
  EXPECT_EQ(*load(R"({"signing": {"key_file": "keys/host.secret"}})").signing_key_file,
            dir_ / "keys/host.secret");
  EXPECT_EQ(*load(R"({"signing": {"key_file": "/etc/relay/host.secret"}})").signing_key_file,
            std::filesystem::path("/etc/relay/host.secret"));
  EXPECT_NE(error_of(R"({"signing": {"key_file": ""}})").find("signing.key_file"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"signing": {"key": "x"}})").find("signing.key"), std::string::npos);
}

}  // namespace
}  // namespace relay::host
