#include <spdlog/spdlog.h>

#include <iostream>

#include "relay/cli/cli.hpp"
#include "relay/db/connection.hpp"
#include "relay/db/dsn.hpp"
#include "relay/db/migrator.hpp"
#include "relay/dbcli/commands.hpp"

namespace relay::dbcli {

int migrate_command(const std::vector<std::string>& args) {
  namespace po = cli::po;
  po::options_description options("relay-db migrate [options]");
  options.add_options()(
      "db", po::value<std::string>(),
      "libpq DSN of the database owner (default: $RELAY_DB, then the embedded cluster)")(
      "schema-dir", po::value<std::string>(), "directory of NNN_name.sql migrations")(
      "status", "list applied and pending migrations, change nothing");
  const std::optional<po::variables_map> parsed = cli::parse_command(options, args);
  if (!parsed) return cli::kExitOk;
  const po::variables_map& vm = *parsed;
  const std::optional<std::string> flag =
      vm.count("db") ? std::optional(vm["db"].as<std::string>()) : std::nullopt;
  db::Migrator migrator(vm.count("schema-dir")
                            ? std::filesystem::path(vm["schema-dir"].as<std::string>())
                            : db::Migrator::default_directory());
  db::Connection conn(db::resolve_dsn(flag, db::LoginKind::kOwner));
  if (vm.count("status")) {
    const auto applied = migrator.applied(conn);
    for (const db::Migration& m : migrator.migrations()) {
      bool done = false;
      for (const auto& a : applied) done = done || a.version == m.version;
      std::cout << (done ? "applied  " : "pending  ") << m.name << "\n";
    }
    return cli::kExitOk;
  }
  try {
    const std::vector<int> versions =
        migrator.migrate(conn, [](const db::Migration& m) { spdlog::info("applying {}", m.name); });
    if (versions.empty()) {
      std::cout << "schema up to date (" << migrator.migrations().size() << " migrations)\n";
    } else {
      std::cout << "applied " << versions.size() << " migration(s); schema at version "
                << versions.back() << "\n";
    }
  } catch (const db::MigrationRefused& e) {
    std::cerr << "relay-db: refused: " << e.what() << "\n";
    return cli::kExitRefused;
  }
  return cli::kExitOk;
}

}  // namespace relay::dbcli
