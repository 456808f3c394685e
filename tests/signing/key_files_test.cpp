#include "relay/signing/key_files.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>

#include "signing_test_support.hpp"

namespace relay::signing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

unsigned mode_of(const fs::path& file) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) throw std::runtime_error("stat " + file.string());
  return st.st_mode & 07777;
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void write_text(const fs::path& file, const std::string& text, mode_t mode) {
  { std::ofstream(file) << text; }
  ::chmod(file.c_str(), mode);
}

// The message a call throws, or "" when it does not throw.
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

class KeyFilesTest : public ::testing::Test {
 protected:
  test::TempDir dir_;
};

TEST_F(KeyFilesTest, RoundTripSignsAndVerifiesThroughTheFiles) {
  const KeyPair pair = generate_key_pair("host-1");
  write_key_pair(pair, dir_.path());

  const CommandSigner signer = load_signer(dir_.path() / "host-1.secret");
  const auto [key_id, public_key] = load_public_key(dir_.path() / "host-1.pub");
  EXPECT_EQ(signer.key_id(), "host-1");
  EXPECT_EQ(key_id, "host-1");
  EXPECT_EQ(public_key, pair.public_key);
  EXPECT_EQ(signer.public_key(), pair.public_key);

  SignatureVerifier verifier;
  verifier.add_key(key_id, public_key);
  Command c = test::sample_mode_command();
  signer.sign_in_place(c);
  EXPECT_EQ(verifier.verify(c), Verification::kValid);
  // The file signer and the in-memory key are the same key.
  EXPECT_EQ(c.signature, [&] {
    const Signature s = CommandSigner(pair.key_id, pair.secret_key).sign(c);
    return std::vector<std::uint8_t>(s.begin(), s.end());
  }());
}

TEST_F(KeyFilesTest, FilesAreOneDocumentedLine) {
  const KeyPair pair = generate_key_pair("k");
  write_key_pair(pair, dir_.path());
  EXPECT_EQ(read_text(dir_.path() / "k.pub"),
            "relay-ed25519-public-v1 k " + to_base64(pair.public_key) + "\n");
  EXPECT_EQ(read_text(dir_.path() / "k.secret"),
            "relay-ed25519-secret-v1 k " + to_base64(pair.secret_key) + "\n");
}

TEST_F(KeyFilesTest, ModesAreExactWhateverTheUmask) {
  for (mode_t mask : {mode_t{0}, mode_t{022}, mode_t{077}}) {
    SCOPED_TRACE(mask);
    const mode_t previous = ::umask(mask);
    const std::string id = "umask-" + std::to_string(mask);
    write_key_pair(generate_key_pair(id), dir_.path());
    ::umask(previous);
    EXPECT_EQ(mode_of(dir_.path() / (id + ".secret")), 0600u);
    EXPECT_EQ(mode_of(dir_.path() / (id + ".pub")), 0644u);
  }
}

TEST_F(KeyFilesTest, CreatesAMissingDirectory) {
  const fs::path nested = dir_.path() / "a" / "b";
  write_key_pair(generate_key_pair("k"), nested);
  EXPECT_TRUE(fs::exists(nested / "k.secret"));
  EXPECT_EQ(load_signer(nested / "k.secret").key_id(), "k");
}

TEST_F(KeyFilesTest, RefusesToOverwriteAndKeepsTheFirstKey) {
  const KeyPair first = generate_key_pair("host");
  write_key_pair(first, dir_.path());
  const std::string message =
      error_of([&] { write_key_pair(generate_key_pair("host"), dir_.path()); });
  EXPECT_THAT(message, HasSubstr((dir_.path() / "host.secret").string()));
  EXPECT_THAT(message, HasSubstr("refusing to overwrite"));
  EXPECT_EQ(load_public_key(dir_.path() / "host.pub").second, first.public_key);
  EXPECT_EQ(load_signer(dir_.path() / "host.secret").public_key(), first.public_key);
}

TEST_F(KeyFilesTest, AnExistingPublicFileLeavesNoSecretBehind) {
  write_text(dir_.path() / "lonely.pub", "anything\n", 0644);
  const std::string message =
      error_of([&] { write_key_pair(generate_key_pair("lonely"), dir_.path()); });
  EXPECT_THAT(message, HasSubstr((dir_.path() / "lonely.pub").string()));
  EXPECT_THAT(message, HasSubstr("refusing to overwrite"));
  EXPECT_FALSE(fs::exists(dir_.path() / "lonely.secret"));
  EXPECT_EQ(read_text(dir_.path() / "lonely.pub"), "anything\n");
}

TEST_F(KeyFilesTest, LoadSignerRefusesASecretOthersCanRead) {
  write_key_pair(generate_key_pair("open"), dir_.path());
  const fs::path file = dir_.path() / "open.secret";
  ::chmod(file.c_str(), 0644);
  const std::string message = error_of([&] { load_signer(file); });
  EXPECT_THAT(message, HasSubstr(file.string()));
  EXPECT_THAT(message, HasSubstr("0644"));
  EXPECT_THAT(message, HasSubstr("chmod 600"));
  ::chmod(file.c_str(), 0640);
  EXPECT_THAT(error_of([&] { load_signer(file); }), HasSubstr("chmod 600"));
  ::chmod(file.c_str(), 0600);
  EXPECT_EQ(load_signer(file).key_id(), "open");
  ::chmod(file.c_str(), 0400);  // read-only for the owner is fine too
  EXPECT_EQ(load_signer(file).key_id(), "open");
}

TEST_F(KeyFilesTest, LoadSignerNamesTheFileAndTheProblem) {
  const KeyPair pair = generate_key_pair("k");
  const std::string secret64 = to_base64(pair.secret_key);
  const std::string bytes32 = to_base64(pair.public_key);
  struct Case {
    const char* name;
    std::string content;
    const char* problem;
  };
  const std::vector<Case> cases = {
      {"wrong header", "relay-ed25519-secret-v2 k " + secret64 + "\n", "wrong header"},
      {"public header", "relay-ed25519-public-v1 k " + secret64 + "\n", "wrong header"},
      {"bad base64", "relay-ed25519-secret-v1 k !!!not*base64!!!\n", "not valid base64"},
      {"truncated base64", "relay-ed25519-secret-v1 k " + secret64.substr(1) + "\n",
       "not valid base64"},
      {"wrong length", "relay-ed25519-secret-v1 k " + bytes32 + "\n",
       "wrong key length: 32 bytes, expected 64"},
      {"bad key id", "relay-ed25519-secret-v1 k/x " + secret64 + "\n", "invalid key id"},
      {"missing field", "relay-ed25519-secret-v1 " + secret64 + "\n", "expected one line"},
      {"two lines", "relay-ed25519-secret-v1 k " + secret64 + "\nmore\n", "expected one line"},
      {"empty", "", "empty key file"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path file = dir_.path() / (std::string(c.name) + ".secret");
    write_text(file, c.content, 0600);
    const std::string message = error_of([&] { load_signer(file); });
    EXPECT_THAT(message, HasSubstr(file.string() + ": "));
    EXPECT_THAT(message, HasSubstr(c.problem));
    EXPECT_EQ(message.find('\n'), std::string::npos) << "one line";
    // The secret never appears in an error message.
    EXPECT_EQ(message.find(secret64.substr(0, 16)), std::string::npos);
  }
}

TEST_F(KeyFilesTest, LoadSignerRefusesASecretWhosePublicHalfWasChanged) {
  KeyPair pair = generate_key_pair("k");
  pair.secret_key[40] ^= 0x01;
  const fs::path file = dir_.path() / "damaged.secret";
  write_text(file, "relay-ed25519-secret-v1 k " + to_base64(pair.secret_key) + "\n", 0600);
  EXPECT_THAT(error_of([&] { load_signer(file); }), HasSubstr("does not match its seed"));
}

TEST_F(KeyFilesTest, MissingFilesAreNamed) {
  const fs::path secret = dir_.path() / "nope.secret";
  const fs::path pub = dir_.path() / "nope.pub";
  EXPECT_EQ(error_of([&] { load_signer(secret); }),
            secret.string() + ": cannot open: No such file or directory");
  EXPECT_EQ(error_of([&] { load_public_key(pub); }),
            pub.string() + ": cannot open: No such file or directory");
  EXPECT_EQ(error_of([&] { load_public_key(dir_.path()); }),
            dir_.path().string() + ": not a regular file");
}

TEST_F(KeyFilesTest, LoadPublicKeyChecksHeaderAndLength) {
  const KeyPair pair = generate_key_pair("k");
  const fs::path file = dir_.path() / "k.pub";
  write_text(file, "relay-ed25519-secret-v1 k " + to_base64(pair.secret_key) + "\n", 0644);
  EXPECT_THAT(error_of([&] { load_public_key(file); }), HasSubstr("wrong header"));
  write_text(file, "relay-ed25519-public-v1 k " + to_base64(pair.secret_key) + "\n", 0644);
  EXPECT_THAT(error_of([&] { load_public_key(file); }),
              HasSubstr("wrong key length: 64 bytes, expected 32"));
  // A public file may be world-readable, and CRLF line ends are tolerated.
  write_text(file, "relay-ed25519-public-v1 k " + to_base64(pair.public_key) + "\r\n", 0644);
  EXPECT_EQ(load_public_key(file).second, pair.public_key);
}

TEST(GenerateKeyPair, ValidatesTheKeyIdAndMakesDistinctKeys) {
  for (const std::string& bad : {std::string(), std::string(65, 'a'), std::string("a b"),
                                 std::string("../x"), std::string("caf\xc3\xa9")}) {
    SCOPED_TRACE(bad);
    EXPECT_THROW(generate_key_pair(bad), std::invalid_argument);
  }
  const KeyPair a = generate_key_pair("same");
  const KeyPair b = generate_key_pair("same");
  EXPECT_NE(a.public_key, b.public_key);
  EXPECT_NE(a.secret_key, b.secret_key);
  EXPECT_EQ(a.key_id, "same");
}

TEST(Base64, RoundTripsAndRejectsWrongLengthOrJunk) {
  const std::vector<std::uint8_t> bytes = {0x00, 0xff, 0x10, 0x20, 0x30};
  const std::string text = to_base64(bytes);
  EXPECT_EQ(text, "AP8QIDA=");
  EXPECT_EQ(from_base64(text, bytes.size()), bytes);
  EXPECT_FALSE(from_base64(text, bytes.size() + 1));
  EXPECT_FALSE(from_base64(text, bytes.size() - 1));
  EXPECT_FALSE(from_base64("AP8QIDA", bytes.size()));    // padding is required
  EXPECT_FALSE(from_base64("AP8QIDA=x", bytes.size()));  // trailing junk
  EXPECT_FALSE(from_base64("AP8Q IDA=", bytes.size()));  // no ignored characters
  EXPECT_FALSE(from_base64("AP8QIDB=", bytes.size()));   // non-canonical trailing bits
  EXPECT_EQ(to_base64({}), "");
}

}  // namespace
}  // namespace relay::signing
