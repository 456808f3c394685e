#include "relay/db/tls_policy.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string_view>
#include <vector>

#include "relay/db/dsn.hpp"

namespace relay::db {

namespace {

std::vector<std::string> split(const std::string& list) {
  std::vector<std::string> out;
  std::string::size_type start = 0;
  while (start <= list.size()) {
    const auto comma = list.find(',', start);
    const auto end = comma == std::string::npos ? list.size() : comma;
    out.push_back(list.substr(start, end - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

bool is_local(const std::string& host) {
  return host.empty() || host.front() == '/' || host.front() == '@' || host == "localhost" ||
         host == "::1" || host.rfind("127.", 0) == 0;
}

std::optional<std::string> unreadable(const std::string& what, const std::string& path) {
  if (::access(path.c_str(), R_OK) != 0) {
    return what + " \"" + path + "\" cannot be read: " + std::strerror(errno);
  }
  return std::nullopt;
}

std::optional<std::string> key_problem(const std::string& path) {
  if (auto p = unreadable("sslkey", path)) return p;
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "sslkey \"" + path + "\": " + std::strerror(errno);
  // libpq's own rule: 0600 or less for the owner's key, 0640 or less for one root owns.
  const mode_t loose = st.st_uid == 0 && ::geteuid() != 0 ? 0037 : 0077;
  if ((st.st_mode & loose) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    return "sslkey \"" + path + "\" is accessible by others (mode " + mode + "): chmod 600 it";
  }
  return std::nullopt;
}

bool contains(const std::string& text, std::string_view needle) {
  return text.find(needle) != std::string::npos;
}

}  // namespace

std::optional<std::string> tls_configuration_problem(const std::string& dsn) {
  const std::map<std::string, std::string> kv = dsn_keywords(dsn, true);
  auto get = [&kv](const char* key) {
    const auto it = kv.find(key);
    return it == kv.end() ? std::string() : it->second;
  };
  std::string remote;
  for (const std::string& h : split(get("host"))) {
    if (!is_local(h)) remote = h;
  }
  for (const std::string& a : split(get("hostaddr"))) {
    if (!is_local(a)) remote = remote.empty() ? a : remote;
  }
  const std::string mode = get("sslmode").empty() ? "prefer" : get("sslmode");
  if (!remote.empty() && mode != "verify-full") {
    return "the database at " + remote + " is remote but sslmode is " + mode +
           ": use sslmode=verify-full with sslrootcert=CA_FILE (and sslcert=/sslkey= for the "
           "login's certificate)";
  }
  if (mode == "verify-full" || mode == "verify-ca") {
    std::string root = get("sslrootcert");
    if (root.empty()) {
      const char* home = std::getenv("HOME");
      root = std::string(home != nullptr ? home : "") + "/.postgresql/root.crt";
    }
    if (auto p = unreadable("sslrootcert", root)) return p;
  }
  if (const std::string cert = get("sslcert"); !cert.empty()) {
    if (auto p = unreadable("sslcert", cert)) return p;
    if (get("sslkey").empty()) {
      return "sslcert \"" + cert + "\" is given without sslkey=: name the login's key file";
    }
  }
  if (const std::string key = get("sslkey"); !key.empty()) {
    if (auto p = key_problem(key)) return p;
  }
  return std::nullopt;
}

ConnectFailure classify_connect_failure(const std::string& message) {
  // What this side is set up wrong for: the files, the server's identity, the DSN itself.
  static constexpr std::array<std::string_view, 13> kConfiguration{
      "could not open certificate file",
      "could not read certificate file",
      "could not load private key file",
      "has group or world access",
      "certificate present, but not private key",
      "root certificate file",
      "does not match host name",
      "certificate verify failed",
      "invalid sslmode value",
      "invalid connection option",
      "missing \"=\" after",
      "invalid integer value",
      "server does not support SSL, but SSL was required",
  };
  // What the server said no to: the login, its certificate, its rights.
  static constexpr std::array<std::string_view, 12> kRefused{
      "password authentication failed",
      "no pg_hba.conf entry",
      "pg_hba.conf rejects connection",
      "certificate authentication failed",
      "alert unknown ca",
      "alert certificate expired",
      "alert bad certificate",
      "alert certificate revoked",
      "alert certificate required",
      "does not exist",  // role or database
      "permission denied for database",
      "connection requires a valid client certificate",
  };
  for (std::string_view s : kConfiguration) {
    if (contains(message, s)) return ConnectFailure::kConfiguration;
  }
  for (std::string_view s : kRefused) {
    if (contains(message, s)) return ConnectFailure::kRefused;
  }
  return ConnectFailure::kTransient;
}

}  // namespace relay::db
