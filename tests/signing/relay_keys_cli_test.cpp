#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <cstdio>

#include "relay/signing/key_files.hpp"
#include "signing_test_support.hpp"

namespace relay::signing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

struct ToolRun {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

ToolRun relay_keys(const std::vector<std::string>& args) {
  std::string command = quote(RELAY_KEYS_BINARY);
  for (const std::string& a : args) command += " " + quote(a);
  command += " 2>&1";
  ToolRun run;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) throw std::runtime_error("popen failed");
  char buffer[512];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) run.output.append(buffer, n);
  const int status = ::pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

class RelayKeysCliTest : public ::testing::Test {
 protected:
  test::TempDir dir_;
};

TEST_F(RelayKeysCliTest, GenerateWritesUsableKeysAndShowReadsThem) {
  const ToolRun generated =
      relay_keys({"generate", "--id", "cli-key", "--out", dir_.path().string()});
  ASSERT_EQ(generated.exit_code, 0) << generated.output;
  const fs::path secret = dir_.path() / "cli-key.secret";
  const fs::path pub = dir_.path() / "cli-key.pub";
  EXPECT_THAT(generated.output, HasSubstr(secret.string()));
  EXPECT_THAT(generated.output, HasSubstr(pub.string()));

  const auto [key_id, public_key] = load_public_key(pub);
  EXPECT_EQ(key_id, "cli-key");
  const std::string b64 = to_base64(public_key);
  EXPECT_THAT(generated.output, HasSubstr("relay-ed25519-public-v1 cli-key " + b64 + "\n"));
  struct stat st {};
  ASSERT_EQ(::stat(secret.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0600u);

  // The generated pair signs and verifies.
  const CommandSigner signer = load_signer(secret);
  SignatureVerifier verifier;
  verifier.add_key(key_id, public_key);
  Command c = test::sample_twist_command();
  signer.sign_in_place(c);
  EXPECT_EQ(verifier.verify(c), Verification::kValid);

  for (const fs::path& file : {pub, secret}) {
    SCOPED_TRACE(file.string());
    const ToolRun shown = relay_keys({"show", file.string()});
    EXPECT_EQ(shown.exit_code, 0) << shown.output;
    EXPECT_EQ(shown.output, "key id: cli-key\npublic key: " + b64 + "\n");
  }
}

TEST_F(RelayKeysCliTest, GenerateRefusesToOverwriteWithExitOne) {
  ASSERT_EQ(relay_keys({"generate", "--id", "k", "--out", dir_.path().string()}).exit_code, 0);
  const ToolRun again = relay_keys({"generate", "--id", "k", "--out", dir_.path().string()});
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_THAT(again.output, HasSubstr("relay-keys: error: "));
  EXPECT_THAT(again.output, HasSubstr("refusing to overwrite"));
}

TEST_F(RelayKeysCliTest, ShowRefusesAnOpenSecretWithExitOne) {
  ASSERT_EQ(relay_keys({"generate", "--id", "k", "--out", dir_.path().string()}).exit_code, 0);
  const fs::path secret = dir_.path() / "k.secret";
  ::chmod(secret.c_str(), 0644);
  const ToolRun shown = relay_keys({"show", secret.string()});
  EXPECT_EQ(shown.exit_code, 1);
  EXPECT_THAT(shown.output, HasSubstr("chmod 600"));
  EXPECT_EQ(shown.output.find("public key:"), std::string::npos);
}

TEST_F(RelayKeysCliTest, UsageErrorsExitTwo) {
  const std::string out = dir_.path().string();
  const std::vector<std::vector<std::string>> bad = {
      {},
      {"--bogus"},
      {"rotate"},
      {"generate", "--id", "k", "--out", out, "--bogus"},
      {"generate", "--out", out},
      {"generate", "--id", "not/valid", "--out", out},
      {"generate", "--id", "k", "--out", out, "--log-level", "loud"},
      {"show", "--bogus", "x.pub"},
      {"show"},
      {"show", (dir_.path() / "k.txt").string()},
  };
  for (const auto& args : bad) {
    const ToolRun run = relay_keys(args);
    std::string joined;
    for (const auto& a : args) joined += a + " ";
    SCOPED_TRACE(joined);
    EXPECT_EQ(run.exit_code, 2) << run.output;
    EXPECT_THAT(run.output, HasSubstr("relay-keys: error: "));
  }
  // None of them wrote a key.
  EXPECT_TRUE(fs::is_empty(dir_.path()));
}

TEST_F(RelayKeysCliTest, HelpExitsZero) {
  const ToolRun top = relay_keys({"--help"});
  EXPECT_EQ(top.exit_code, 0);
  EXPECT_THAT(top.output, HasSubstr("generate --id KEY_ID"));
  const ToolRun generate = relay_keys({"generate", "--help"});
  EXPECT_EQ(generate.exit_code, 0);
  EXPECT_THAT(generate.output, HasSubstr("--out"));
  EXPECT_THAT(generate.output, HasSubstr("--log-level"));
  const ToolRun show = relay_keys({"show", "--help"});
  EXPECT_EQ(show.exit_code, 0);
  EXPECT_TRUE(fs::is_empty(dir_.path()));
}

}  // namespace
}  // namespace relay::signing
