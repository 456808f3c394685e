#include <iostream>

#include "relay/cli/cli.hpp"
#include "relay/db/connection.hpp"
#include "relay/db/dsn.hpp"
#include "relay/db/session_options.hpp"
#include "relay/db/transaction.hpp"
#include "relay/dbcli/commands.hpp"
#include "relay/dbcli/table_printer.hpp"

namespace relay::dbcli {

// relay-db retention --keep-days N: runs relay_history_maintain (schema/010) as the owner, in
// one transaction, so a failure leaves every partition as it was.
int retention_command(const std::vector<std::string>& args) {
  namespace po = cli::po;
  po::options_description options("relay-db retention --keep-days N [options]");
  options.add_options()("keep-days", po::value<int>(),
                        "days of history to keep: partitions wholly older are dropped (>= 1)")(
      "ahead-days", po::value<int>()->default_value(3),
      "days ahead to create partitions for (0-366)")(
      "period", po::value<std::string>(),
      "set the partition period for partitions made from now on (e.g. '1 day', '6 hours'; "
      "default as stored, initially 1 day)")(
      "lock-timeout-ms", po::value<int>()->default_value(10000),
      "give up when a partition's lock is not granted within this (ms, 1-600000): while "
      "retention waits for it, the writers of that table wait behind retention")(
      "db", po::value<std::string>(),
      "libpq DSN (default: $RELAY_DB, then the embedded cluster's owner login)")(
      "format", po::value<std::string>()->default_value("table"), "table or csv");
  cli::add_common_options(options);
  const po::variables_map vm = cli::parse(options, args);
  if (vm.count("help")) {
    std::cout << options;
    return cli::kExitOk;
  }
  cli::apply_log_level(vm);
  if (!vm.count("keep-days")) throw cli::UsageError("retention: --keep-days N is required");
  const int keep_days = vm["keep-days"].as<int>();
  if (keep_days < 1) {
    throw cli::UsageError("retention: --keep-days must be at least 1 (got " +
                          std::to_string(keep_days) + ")");
  }
  const int ahead_days = vm["ahead-days"].as<int>();
  if (ahead_days < 0 || ahead_days > 366) {
    throw cli::UsageError("retention: --ahead-days must be 0 to 366 (got " +
                          std::to_string(ahead_days) + ")");
  }
  const int lock_timeout_ms = vm["lock-timeout-ms"].as<int>();
  if (lock_timeout_ms < 1 || lock_timeout_ms > 600000) {
    throw cli::UsageError("retention: --lock-timeout-ms must be 1 to 600000 (got " +
                          std::to_string(lock_timeout_ms) + ")");
  }
  const OutputFormat format = parse_output_format(vm["format"].as<std::string>());
  const std::optional<std::string> dsn_flag =
      vm.count("db") ? std::optional(vm["db"].as<std::string>()) : std::nullopt;
  // Run unattended from a timer: a database that went away must end the run, not hang it.
  // Moving rows out of a default partition may take long, so no statement timeout.
  db::SessionOptions session;
  session.connect_timeout = std::chrono::seconds(10);
  session.statement_timeout = std::chrono::milliseconds(0);
  session.application_name = "relay-db retention";
  db::Connection conn(db::resolve_dsn(dsn_flag, db::LoginKind::kOwner), session);
  conn.exec("SELECT set_config('lock_timeout', $1, false)",
            db::Params().add(std::to_string(lock_timeout_ms) + "ms"));
  db::Result actions;
  try {
    db::Transaction tx(conn);
    if (vm.count("period")) {
      conn.exec("UPDATE history_settings SET partition_period = $1::interval",
                db::Params().add(vm["period"].as<std::string>()));
    }
    actions = conn.exec(
        "SELECT table_name::text AS table_name, partition, action, rows "
        "FROM relay_history_maintain($1::integer, $2::integer)",
        db::Params().add(keep_days).add(ahead_days));
    tx.commit();
  } catch (const db::DbError& e) {
    // 22023/22007/22P02/23514: a period or day count the server refuses is the user's input.
    const std::string state = e.sqlstate();
    if (state == "22023" || state == "22007" || state == "22P02" || state == "23514" ||
        state == "22015") {
      throw cli::UsageError(std::string("retention: ") + e.what());
    }
    throw;
  }
  print_result(std::cout, actions, format);
  return cli::kExitOk;
}

}  // namespace relay::dbcli
