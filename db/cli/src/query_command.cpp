#include <iostream>

#include "relay/cli/cli.hpp"
#include "relay/db/connection.hpp"
#include "relay/db/dsn.hpp"
#include "relay/dbcli/commands.hpp"
#include "relay/dbcli/named_queries.hpp"
#include "relay/dbcli/table_printer.hpp"

namespace relay::dbcli {

namespace {

std::string list_queries() {
  std::string out;
  for (const NamedQuery& q : named_queries()) {
    out += "  " + q.name + std::string(q.name.size() < 20 ? 20 - q.name.size() : 1, ' ') +
           q.description + "\n";
  }
  return out;
}

}  // namespace

int query_command(const std::vector<std::string>& args) {
  namespace po = cli::po;
  po::options_description options("relay-db query NAME [options]");
  options.add_options()("name", po::value<std::string>(), "query name")(
      "db", po::value<std::string>(),
      "libpq DSN (default: $RELAY_DB, then the embedded cluster's analyst login)")(
      "robot", po::value<int>()->default_value(1), "robot id")(
      "cell", po::value<int>()->default_value(1), "pick cell id")(
      "arm", po::value<int>()->default_value(1), "arm id")(
      "from", po::value<std::string>()->default_value("-infinity"), "start time (timestamptz)")(
      "to", po::value<std::string>()->default_value("infinity"), "end time (timestamptz)")(
      "at", po::value<std::string>()->default_value("now"), "time to look near (timestamptz)")(
      "within", po::value<int>()->default_value(500), "obstacle distance (mm)")(
      "window", po::value<int>()->default_value(2000), "time either side of --at (ms)")(
      "bucket-s", po::value<int>()->default_value(60), "bucket of a time series (s)")(
      "format", po::value<std::string>()->default_value("table"), "table or csv")(
      "list", "list the named queries");
  cli::add_common_options(options);
  po::positional_options_description positional;
  positional.add("name", 1);
  const po::variables_map vm = cli::parse(options, args, positional);
  if (vm.count("help") || vm.count("list")) {
    std::cout << options << "\nqueries:\n" << list_queries();
    return cli::kExitOk;
  }
  cli::apply_log_level(vm);
  if (!vm.count("name")) throw cli::UsageError("query: name a query (relay-db query --list)");
  const NamedQuery* query = find_named_query(vm["name"].as<std::string>());
  if (query == nullptr) {
    throw cli::UsageError("query: unknown query \"" + vm["name"].as<std::string>() +
                          "\" (relay-db query --list)");
  }
  const OutputFormat format = parse_output_format(vm["format"].as<std::string>());
  db::Params params;
  for (const std::string& flag : query->flags) {
    if (flag == "robot" || flag == "cell" || flag == "arm" || flag == "within" ||
        flag == "window" || flag == "bucket-s") {
      params.add(static_cast<std::int64_t>(vm[flag].as<int>()));
    } else {
      params.add(vm[flag].as<std::string>());
    }
  }
  const std::optional<std::string> dsn_flag =
      vm.count("db") ? std::optional(vm["db"].as<std::string>()) : std::nullopt;
  db::Connection conn(db::resolve_dsn(dsn_flag, db::LoginKind::kAnalyst));
  db::Result result;
  try {
    result = conn.exec(query->sql, params);
  } catch (const db::DbError& e) {
    // 22007/22008: a --from/--to/--at the server cannot read as a time is the user's input;
    // 22023: a value the query refuses (a negative --window, a --bucket-s of 0).
    if (e.sqlstate() == "22007" || e.sqlstate() == "22008" || e.sqlstate() == "22023") {
      throw cli::UsageError(e.what());
    }
    throw;
  }
  print_result(std::cout, result, format);
  return cli::kExitOk;
}

}  // namespace relay::dbcli
