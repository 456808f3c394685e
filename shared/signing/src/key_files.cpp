#include "relay/signing/key_files.hpp"

#include <fcntl.h>
#include <sodium.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "base64.hpp"
#include "sodium_init.hpp"

namespace relay::signing {

namespace fs = std::filesystem;

namespace {

// A key file is one short line; anything much larger is not one, and is not read into memory.
constexpr std::size_t kMaxKeyFileBytes = 4096;

[[noreturn]] void fail(const fs::path& file, const std::string& problem) {
  throw std::runtime_error(file.string() + ": " + problem);
}

std::string errno_text(int error) {
  return std::generic_category().message(error);
}

void wipe(std::string& s) {
  sodium_memzero(s.data(), s.size());
}
void wipe(std::vector<std::uint8_t>& v) {
  sodium_memzero(v.data(), v.size());
}

// Text that may hold a secret key, wiped when it goes away.
struct SecretText {
  std::string text;
  ~SecretText() { wipe(text); }
};

class FileDescriptor {
 public:
  explicit FileDescriptor(int fd) : fd_(fd) {}
  FileDescriptor(FileDescriptor&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  FileDescriptor& operator=(FileDescriptor&&) = delete;
  ~FileDescriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const { return fd_; }
  // Closes now, so that a failing close (data not written) is reported rather than ignored.
  int close() { return ::close(std::exchange(fd_, -1)); }

 private:
  int fd_;
};

void read_key_file(const fs::path& file, bool secret, SecretText& out) {
  const FileDescriptor fd(::open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY));
  if (fd.get() < 0) fail(file, "cannot open: " + errno_text(errno));
  // fstat on the open descriptor: the mode checked is the mode of the file read.
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) fail(file, "cannot stat: " + errno_text(errno));
  if (!S_ISREG(st.st_mode)) fail(file, "not a regular file");
  if (secret && (st.st_mode & (S_IRWXG | S_IRWXO)) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    fail(file, std::string("secret key file is accessible to group or others (mode ") + mode +
                   "); run chmod 600 " + file.string());
  }
  out.text.assign(kMaxKeyFileBytes + 1, '\0');
  std::size_t size = 0;
  while (size < out.text.size()) {
    const ssize_t n = ::read(fd.get(), out.text.data() + size, out.text.size() - size);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail(file, "cannot read: " + errno_text(errno));
    if (n == 0) break;
    size += static_cast<std::size_t>(n);
  }
  if (size > kMaxKeyFileBytes) fail(file, "too large to be a key file");
  out.text.resize(size);  // shrinks in place: no copy of the secret is left behind
}

struct ParsedKey {
  std::string key_id;
  std::vector<std::uint8_t> bytes;
  ~ParsedKey() { wipe(bytes); }
};

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
  return fields;
}

void parse_key_line(const fs::path& file, std::string_view content, std::string_view header,
                    std::string_view other_header, std::size_t expected_bytes, ParsedKey& out) {
  std::string_view line = content;
  if (line.ends_with('\n')) line.remove_suffix(1);
  if (line.ends_with('\r')) line.remove_suffix(1);
  if (line.find_first_of("\r\n") != std::string_view::npos) {
    fail(file, "expected one line \"" + std::string(header) + " KEY_ID BASE64\"");
  }
  const std::vector<std::string_view> fields = split_fields(line);
  if (fields.empty()) fail(file, "empty key file");
  if (fields[0] == other_header) {
    fail(file, "wrong header \"" + std::string(other_header) + "\" (expected \"" +
                   std::string(header) + "\"): the other half of the key pair");
  }
  // The unexpected header is not echoed: in a damaged file it could be part of a secret.
  if (fields[0] != header) fail(file, "wrong header (expected \"" + std::string(header) + "\")");
  if (fields.size() != 3) {
    fail(file, "expected one line \"" + std::string(header) + " KEY_ID BASE64\"");
  }
  if (!is_valid_key_id(fields[1])) {
    fail(file, "invalid key id (expected 1-64 characters of [A-Za-z0-9._-])");
  }
  out.key_id = std::string(fields[1]);
  std::optional<std::vector<std::uint8_t>> bytes = detail::decode_base64(fields[2]);
  if (!bytes) fail(file, "key is not valid base64");
  out.bytes = std::move(*bytes);
  if (out.bytes.size() != expected_bytes) {
    fail(file, "wrong key length: " + std::to_string(out.bytes.size()) + " bytes, expected " +
                   std::to_string(expected_bytes));
  }
}

void validate_key_id(const std::string& key_id) {
  if (!is_valid_key_id(key_id)) {
    throw std::invalid_argument("key id \"" + key_id +
                                "\" is not 1-64 characters of [A-Za-z0-9._-]");
  }
}

// Creates `file` exclusively with exactly `mode`: open() applies the mode atomically at
// creation (the umask can only narrow it), so a secret is never readable by others, not even
// between creating and writing.
FileDescriptor create_exclusive(const fs::path& file, mode_t mode) {
  FileDescriptor fd(
      ::open(file.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, mode));
  if (fd.get() < 0) {
    if (errno == EEXIST) fail(file, "already exists; refusing to overwrite it");
    fail(file, "cannot create: " + errno_text(errno));
  }
  return fd;
}

void write_all(const fs::path& file, FileDescriptor& fd, mode_t mode, std::string_view text) {
  // fchmod undoes a restrictive umask, so the public file is readable by the robots' users.
  if (::fchmod(fd.get(), mode) != 0) fail(file, "cannot set mode: " + errno_text(errno));
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd.get(), text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail(file, "cannot write: " + errno_text(errno));
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd.get()) != 0) fail(file, "cannot sync: " + errno_text(errno));
  if (fd.close() != 0) fail(file, "cannot close: " + errno_text(errno));
}

}  // namespace

KeyPair::~KeyPair() {
  sodium_memzero(secret_key.data(), secret_key.size());
}

KeyPair generate_key_pair(const std::string& key_id) {
  validate_key_id(key_id);
  detail::ensure_sodium();
  KeyPair pair;
  pair.key_id = key_id;
  crypto_sign_keypair(pair.public_key.data(), pair.secret_key.data());
  return pair;
}

void write_key_pair(const KeyPair& pair, const fs::path& directory) {
  validate_key_id(pair.key_id);
  std::error_code error;
  fs::create_directories(directory, error);
  if (error) fail(directory, "cannot create directory: " + error.message());
  const fs::path secret_file = directory / (pair.key_id + ".secret");
  const fs::path public_file = directory / (pair.key_id + ".pub");

  SecretText secret_line;
  secret_line.text = std::string(kSecretKeyFileHeader) + " " + pair.key_id + " ";
  {
    std::string encoded = to_base64(pair.secret_key);
    secret_line.text += encoded + "\n";
    wipe(encoded);
  }
  const std::string public_line = std::string(kPublicKeyFileHeader) + " " + pair.key_id + " " +
                                  to_base64(pair.public_key) + "\n";

  // Both files are claimed before either is written, so a refusal leaves nothing behind.
  FileDescriptor secret_fd = create_exclusive(secret_file, 0600);
  try {
    FileDescriptor public_fd = create_exclusive(public_file, 0644);
    try {
      write_all(secret_file, secret_fd, 0600, secret_line.text);
      write_all(public_file, public_fd, 0644, public_line);
    } catch (...) {
      ::unlink(public_file.c_str());
      throw;
    }
  } catch (...) {
    ::unlink(secret_file.c_str());
    throw;
  }
}

CommandSigner load_signer(const fs::path& secret_key_file) {
  SecretText content;
  read_key_file(secret_key_file, true, content);
  ParsedKey parsed;
  parse_key_line(secret_key_file, content.text, kSecretKeyFileHeader, kPublicKeyFileHeader,
                 kSecretKeyBytes, parsed);
  SecretKey secret_key{};
  std::copy(parsed.bytes.begin(), parsed.bytes.end(), secret_key.begin());

  // libsodium's secret key is seed + public key; a damaged or hand-edited file whose halves
  // disagree would sign with one key while announcing another.
  detail::ensure_sodium();
  PublicKey derived_public{};
  SecretKey derived_secret{};
  crypto_sign_seed_keypair(derived_public.data(), derived_secret.data(), secret_key.data());
  sodium_memzero(derived_secret.data(), derived_secret.size());
  const bool consistent =
      sodium_memcmp(derived_public.data(), secret_key.data() + crypto_sign_SEEDBYTES,
                    kPublicKeyBytes) == 0;
  if (!consistent) {
    sodium_memzero(secret_key.data(), secret_key.size());
    fail(secret_key_file, "damaged secret key: its public half does not match its seed");
  }
  CommandSigner signer(parsed.key_id, secret_key);
  sodium_memzero(secret_key.data(), secret_key.size());
  return signer;
}

std::pair<std::string, PublicKey> load_public_key(const fs::path& public_key_file) {
  SecretText content;
  read_key_file(public_key_file, false, content);
  ParsedKey parsed;
  parse_key_line(public_key_file, content.text, kPublicKeyFileHeader, kSecretKeyFileHeader,
                 kPublicKeyBytes, parsed);
  PublicKey public_key{};
  std::copy(parsed.bytes.begin(), parsed.bytes.end(), public_key.begin());
  return {parsed.key_id, public_key};
}

}  // namespace relay::signing
