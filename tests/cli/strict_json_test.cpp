// cli::parse_strict_json and cli::JsonConfig, under every configuration loader: what nlohmann
// accepts silently (a key given twice) or answers oddly (1e400, 18446744073709551615 read as -1)
// is one UsageError naming the key.
#include "relay/cli/strict_json.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "relay/cli/input_file.hpp"
#include "relay/cli/json_config.hpp"

namespace relay::cli {
namespace {

// The message parse_strict_json gives `text`, or "(accepted)".
std::string parse_error(const std::string& text) {
  try {
    parse_strict_json(text, "config x.json");
  } catch (const JsonTextError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(StrictJson, ADuplicateKeyIsRefusedWithItsPathWhereverItIs) {
  EXPECT_EQ(parse_error(R"({"a": 1, "a": 1})"),
            R"(config x.json: duplicate key "a" (a key may appear once in an object))");
  EXPECT_NE(parse_error(R"({"limits": {"max_speed_mps": 1, "max_speed_mps": 2}})")
                .find(R"("limits.max_speed_mps")"),
            std::string::npos);
  EXPECT_NE(parse_error(R"({"walls": [{"to_m": 1}, {"from_m": 1, "from_m": 2}]})")
                .find(R"("walls[1].from_m")"),
            std::string::npos)
      << parse_error(R"({"walls": [{"to_m": 1}, {"from_m": 1, "from_m": 2}]})");
  // One key in two objects is no duplicate.
  EXPECT_EQ(parse_error(R"({"a": {"k": 1}, "b": {"k": 2}, "c": [{"k": 1}, {"k": 2}]})"),
            "(accepted)");
}

TEST(StrictJson, ANumberBeyondADoubleIsRefusedNamingItsKey) {
  const std::string top = parse_error(R"({"db_timeout_ms": 1e400})");
  EXPECT_EQ(top.rfind(R"(config x.json: "db_timeout_ms": 1e400 is out of range)", 0), 0u) << top;
  EXPECT_NE(parse_error(R"({"p": {"x": -1e999}})").find(R"("p.x": -1e999 is out of range)"),
            std::string::npos);
  EXPECT_NE(parse_error(R"({"w": [1, 2, 1e400]})").find(R"("w[2]")"), std::string::npos)
      << parse_error(R"({"w": [1, 2, 1e400]})");
  EXPECT_EQ(parse_error(R"({"x": 1.7976931348623157e308, "y": 1e-400})"), "(accepted)");
}

TEST(StrictJson, MalformedOrTooDeepTextIsOneLine) {
  for (const std::string& text :
       {std::string(R"({"a": 1,)"), std::string("{} x"), std::string("\"\xff\""), std::string(""),
        std::string(65, '[') + std::string(65, ']')}) {
    const std::string message = parse_error(text);
    EXPECT_EQ(message.rfind("config x.json: ", 0), 0u) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
  EXPECT_EQ(parse_error(std::string(64, '[') + std::string(64, ']')), "(accepted)");
  // A key with a newline or ESC in it is shown escaped: the message stays one line.
  const std::string escaped = parse_error("{\"a\\n\\u001b[31m\": 1, \"a\\n\\u001b[31m\": 2}");
  EXPECT_NE(escaped.find(R"("a\n\x1b[31m")"), std::string::npos) << escaped;
}

std::string config_error(const std::string& text, const std::string& key) {
  try {
    JsonConfig j = JsonConfig::from_text(text, "config x.json");
    j.get_int(key, 0, 1, 127);
  } catch (const UsageError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(JsonConfig, IntegersOutOfRangeOrWithAFractionNameTheKey) {
  EXPECT_EQ(config_error(R"({"n": 99999999999})", "n"),
            R"(config key "n": 99999999999 is outside 1..127)");
  EXPECT_EQ(config_error(R"({"n": 18446744073709551615})", "n"),
            R"(config key "n": 18446744073709551615 is outside 1..127)");
  EXPECT_EQ(config_error(R"({"n": -1})", "n"), R"(config key "n": -1 is outside 1..127)");
  // Unsigned in nlohmann's eyes, and still below the minimum (found by fuzz_lower_config).
  EXPECT_EQ(config_error(R"({"n": 0})", "n"), R"(config key "n": 0 is outside 1..127)");
  EXPECT_EQ(config_error(R"({"n": 1.5})", "n"), R"(config key "n": 1.5 is not an integer)");
  EXPECT_EQ(config_error(R"({"n": 1e30})", "n"), R"(config key "n": 1e+30 is outside 1..127)");
  EXPECT_EQ(config_error(R"({"n": 127})", "n"), "(accepted)");
  EXPECT_EQ(config_error(R"({"n": 1})", "n"), "(accepted)");
}

TEST(InputFile, ADirectoryOrAMissingFileIsOneLineNamingIt) {
  const auto dir = std::filesystem::temp_directory_path() / ("input_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  try {
    read_input_file(dir, "config");
    ADD_FAILURE() << "read a directory";
  } catch (const UsageError& e) {
    EXPECT_EQ(std::string(e.what()), "config " + dir.string() + ": is a directory");
  }
  EXPECT_THROW(read_input_file(dir / "missing.json", "config"), UsageError);
  std::ofstream(dir / "c.json") << "{}";
  EXPECT_EQ(read_input_file(dir / "c.json", "config"), "{}");
  EXPECT_THROW(check_output_file(dir, "--summary-json"), UsageError);
  EXPECT_THROW(check_output_file(dir / "no" / "s.json", "--summary-json"), UsageError);
  EXPECT_NO_THROW(check_output_file(dir / "s.json", "--summary-json"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace relay::cli
