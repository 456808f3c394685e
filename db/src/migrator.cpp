#include "relay/db/migrator.hpp"

#include <algorithm>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "relay/db/transaction.hpp"

namespace relay::db {

namespace {

// An arbitrary constant: every migrator of this product takes the same advisory lock.
constexpr std::int64_t kMigrationLockKey = 7305123001;

const char* const kCreateHistory =
    "CREATE TABLE IF NOT EXISTS schema_migrations ("
    " version integer PRIMARY KEY,"
    " name text NOT NULL,"
    " checksum text NOT NULL,"
    " applied_at timestamptz NOT NULL DEFAULT now())";

std::string checksum_of(Connection& conn, const std::string& sql) {
  Params p;
  p.add(sql);
  return std::string(
      conn.exec("SELECT encode(sha256(convert_to($1, 'UTF8')), 'hex')", p).text(0, 0));
}

// Releases the advisory lock on every exit path.
class AdvisoryLock {
 public:
  explicit AdvisoryLock(Connection& conn) : conn_(conn) {
    conn_.exec("SELECT pg_advisory_lock($1)", Params().add(kMigrationLockKey));
  }
  ~AdvisoryLock() {
    try {
      if (conn_.ok()) conn_.exec("SELECT pg_advisory_unlock($1)", Params().add(kMigrationLockKey));
    } catch (const DbError&) {
      // Session-level locks end with the session.
    }
  }

 private:
  Connection& conn_;
};

}  // namespace

std::filesystem::path Migrator::default_directory() {
  if (const char* env = std::getenv("RELAY_SCHEMA_DIR"); env != nullptr && *env != '\0') {
    return env;
  }
  if (std::filesystem::is_directory(RELAY_SCHEMA_DIR_INSTALLED)) return RELAY_SCHEMA_DIR_INSTALLED;
  return RELAY_SCHEMA_DIR_SOURCE;
}

Migrator::Migrator(std::filesystem::path directory) : directory_(std::move(directory)) {
  if (!std::filesystem::is_directory(directory_)) {
    throw std::runtime_error("schema directory " + directory_.string() + " does not exist");
  }
  static const std::regex kName(R"(^(\d{3,})_[a-z0-9_]+\.sql$)");
  std::map<int, Migration> by_version;
  for (const auto& entry : std::filesystem::directory_iterator(directory_)) {
    const std::string file = entry.path().filename().string();
    if (entry.path().extension() != ".sql") continue;
    std::smatch m;
    if (!std::regex_match(file, m, kName)) {
      throw std::runtime_error("schema file " + file + " is not named NNN_name.sql");
    }
    const int version = std::stoi(m[1].str());
    std::ifstream in(entry.path(), std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    if (!by_version.emplace(version, Migration{version, file, text.str()}).second) {
      throw std::runtime_error("two schema files have version " + std::to_string(version));
    }
  }
  for (auto& [version, migration] : by_version) migrations_.push_back(std::move(migration));
}

std::vector<AppliedMigration> Migrator::applied(Connection& conn) {
  std::vector<AppliedMigration> out;
  Result exists = conn.exec("SELECT to_regclass('schema_migrations') IS NOT NULL");
  if (exists.text(0, 0) != "t") return out;
  Result r = conn.exec("SELECT version, name, checksum FROM schema_migrations ORDER BY version");
  for (int i = 0; i < r.rows(); ++i) {
    out.push_back(
        {static_cast<int>(r.int64(i, 0)), std::string(r.text(i, 1)), std::string(r.text(i, 2))});
  }
  return out;
}

void Migrator::verify(Connection& conn, const std::vector<AppliedMigration>& applied) {
  for (const AppliedMigration& a : applied) {
    const auto it = std::find_if(migrations_.begin(), migrations_.end(),
                                 [&](const Migration& m) { return m.version == a.version; });
    if (it == migrations_.end()) {
      throw MigrationRefused("database has migration " + a.name + " that " + directory_.string() +
                             " does not contain: it was migrated by a newer or different build");
    }
    const std::string now = checksum_of(conn, it->sql);
    if (now != a.checksum) {
      throw MigrationRefused("migration " + a.name + " was applied with checksum " +
                             a.checksum.substr(0, 12) + " but the file now has " +
                             now.substr(0, 12) +
                             ": schema files must not change once applied; restore the file "
                             "and add a new migration instead");
    }
  }
}

std::vector<int> Migrator::migrate(Connection& conn,
                                   const std::function<void(const Migration&)>& on_apply) {
  AdvisoryLock lock(conn);
  conn.exec(kCreateHistory);
  const std::vector<AppliedMigration> done = applied(conn);
  verify(conn, done);
  std::vector<int> versions;
  for (const Migration& m : migrations_) {
    const bool is_applied = std::any_of(done.begin(), done.end(), [&](const AppliedMigration& a) {
      return a.version == m.version;
    });
    if (is_applied) continue;
    if (on_apply) on_apply(m);
    Transaction tx(conn);
    try {
      conn.exec(m.sql);
    } catch (const DbError& e) {
      throw DbError("migration " + m.name + ": " + e.what(), e.sqlstate());
    }
    Params p;
    p.add(static_cast<std::int64_t>(m.version)).add(m.name).add(m.sql);
    conn.exec(
        "INSERT INTO schema_migrations (version, name, checksum) "
        "VALUES ($1, $2, encode(sha256(convert_to($3, 'UTF8')), 'hex'))",
        p);
    tx.commit();
    versions.push_back(m.version);
  }
  return versions;
}

}  // namespace relay::db
