// relay-db add-login: provisions one login of the product (schema/006 relay_provision_login) as
// the database owner, so that every login gets its group role and a connection limit.
#include <iostream>

#include "relay/cli/cli.hpp"
#include "relay/db/connection.hpp"
#include "relay/db/dsn.hpp"
#include "relay/dbcli/commands.hpp"

namespace relay::dbcli {

namespace {

// Plain identifiers only: the name goes into DSNs (user=NAME) and psql commands unquoted.
bool is_plain_login_name(const std::string& name) {
  if (name.empty() || name.size() > 63) return false;
  for (std::size_t i = 0; i < name.size(); ++i) {
    const char c = name[i];
    const bool letter = (c >= 'a' && c <= 'z') || c == '_';
    const bool digit = c >= '0' && c <= '9';
    if (!(letter || (digit && i > 0))) return false;
  }
  return true;
}

}  // namespace

int add_login_command(const std::vector<std::string>& args) {
  namespace po = cli::po;
  po::options_description options("relay-db add-login KIND NAME [options]");
  options.add_options()("kind", po::value<std::string>(), "host, robot, arm, analyst or operator")(
      "name", po::value<std::string>(), "login name: lowercase letters, digits and _")(
      "robot", po::value<int>(), "the robot a robot login speaks for")(
      "arm", po::value<int>(), "the arm an arm login speaks for")(
      "connection-limit", po::value<int>(),
      "most sessions at once (default host 8, robot 4, arm 4, analyst 10, operator 4)")(
      "db", po::value<std::string>(),
      "libpq DSN of the database owner (default: $RELAY_DB, then the embedded cluster)");
  cli::add_common_options(options);
  po::positional_options_description positional;
  positional.add("kind", 1).add("name", 1);
  const po::variables_map vm = cli::parse(options, args, positional);
  if (vm.count("help")) {
    std::cout << options;
    return cli::kExitOk;
  }
  cli::apply_log_level(vm);
  if (!vm.count("kind") || !vm.count("name")) {
    throw cli::UsageError(
        "add-login: give KIND and NAME (relay-db add-login robot robot7 --robot 7)");
  }
  const std::string kind = vm["kind"].as<std::string>();
  const std::string name = vm["name"].as<std::string>();
  if (kind != "host" && kind != "robot" && kind != "arm" && kind != "analyst" &&
      kind != "operator") {
    throw cli::UsageError("add-login: kind \"" + kind +
                          "\" is not host, robot, arm, analyst or operator");
  }
  if (!is_plain_login_name(name)) {
    throw cli::UsageError(
        "add-login: login name \"" + name +
        "\" is not 1-63 lowercase letters, digits and _ (not starting with a digit)");
  }
  if (kind == "robot" && !vm.count("robot"))
    throw cli::UsageError("add-login: a robot login needs --robot N");
  if (kind != "robot" && vm.count("robot")) {
    throw cli::UsageError("add-login: --robot is only for robot logins");
  }
  if (vm.count("robot") && vm["robot"].as<int>() < 1)
    throw cli::UsageError("--robot must be positive");
  if (kind == "arm" && !vm.count("arm"))
    throw cli::UsageError("add-login: an arm login needs --arm N");
  if (kind != "arm" && vm.count("arm")) {
    throw cli::UsageError("add-login: --arm is only for arm logins");
  }
  if (vm.count("arm") && vm["arm"].as<int>() < 1) throw cli::UsageError("--arm must be positive");
  if (vm.count("connection-limit") && vm["connection-limit"].as<int>() < 1) {
    throw cli::UsageError("--connection-limit must be at least 1");
  }
  db::Params params;
  params.add(name).add(kind);
  // relay_provision_login's third argument is the robot of a robot login, the arm of an arm's.
  if (vm.count("robot")) {
    params.add(static_cast<std::int64_t>(vm["robot"].as<int>()));
  } else if (vm.count("arm")) {
    params.add(static_cast<std::int64_t>(vm["arm"].as<int>()));
  } else {
    params.add_null();
  }
  if (vm.count("connection-limit")) {
    params.add(static_cast<std::int64_t>(vm["connection-limit"].as<int>()));
  } else {
    params.add_null();
  }
  const std::optional<std::string> flag =
      vm.count("db") ? std::optional(vm["db"].as<std::string>()) : std::nullopt;
  db::Connection conn(db::resolve_dsn(flag, db::LoginKind::kOwner));
  try {
    conn.exec("SELECT relay_provision_login($1, $2, $3::integer, $4::integer)", params);
  } catch (const db::DbError& e) {
    if (e.sqlstate() == "42883") {
      throw std::runtime_error(
          "the database has no relay_provision_login: run relay-db migrate first");
    }
    throw;
  }
  db::Result made = conn.exec(
      "SELECT r.rolconnlimit, (SELECT string_agg(g.rolname, ',' ORDER BY g.rolname) FROM "
      "pg_auth_members m JOIN pg_roles g ON g.oid = m.roleid WHERE m.member = r.oid AND "
      "g.rolname LIKE 'relay\\_%'), (SELECT string_agg(s, ', ') FROM pg_db_role_setting d, "
      "unnest(d.setconfig) s WHERE d.setrole = r.oid AND d.setdatabase = (SELECT oid FROM "
      "pg_database WHERE datname = current_database())) "
      "FROM pg_roles r WHERE r.rolname = $1",
      db::Params().add(name));
  std::cout << kind << " login " << name << " in " << made.text(0, 1);
  if (vm.count("robot")) std::cout << " for robot " << vm["robot"].as<int>();
  if (vm.count("arm")) std::cout << " for arm " << vm["arm"].as<int>();
  std::cout << ", connection limit " << made.text(0, 0);
  if (!made.is_null(0, 2)) std::cout << "; " << made.text(0, 2);
  std::cout << "\n";
  // Passwords never travel on command lines; the owner sets one where TCP logins need it.
  std::cout << "set its password in psql if it logs in over TCP: \\password " << name << "\n";
  return cli::kExitOk;
}

}  // namespace relay::dbcli
