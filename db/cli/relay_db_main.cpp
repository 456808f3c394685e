#include <iostream>

#include "relay/cli/cli.hpp"
#include "relay/dbcli/commands.hpp"

namespace {

constexpr const char* kUsage =
    "usage: relay-db COMMAND [options]\n"
    "  migrate           apply schema/NNN_*.sql migrations (--status lists them)\n"
    "  query NAME        run a named history query (query --list)\n"
    "  command VERB      stop or fault-reset a robot (--robot N), signed with --key FILE\n"
    "  add-login KIND NAME  provision a host, robot, analyst or operator login (as the owner)\n"
    "  bench writes      batch vs per-row write benchmark (the paper's Tables 5-7 and the compact "
    "form)\n"
    "  bench latency     commit-to-CAN latency through relay-lower, NOTIFY vs polling\n"
    "  bench history     sensor-history ingest and named-query times over synthetic robot-hours\n"
    "  fault-report      figures of a fault injected into a running relay (the lab's tests)\n"
    "  retention         create history partitions ahead, drop those past --keep-days\n"
    "every command takes --db DSN (else $RELAY_DB, else the embedded cluster's login for it: "
    "owner for migrate, add-login and retention, analyst for query, operator for command, host "
    "for the benchmarks), --log-level, --help\n";

int dispatch(const std::vector<std::string>& args) {
  using namespace relay;
  if (args.empty()) throw cli::UsageError("no command given (relay-db --help)");
  const std::string& command = args[0];
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  if (command == "--help" || command == "-h" || command == "help") {
    std::cout << kUsage;
    return cli::kExitOk;
  }
  if (command == "migrate") return dbcli::migrate_command(rest);
  if (command == "query") return dbcli::query_command(rest);
  if (command == "command") return dbcli::operator_command(rest);
  if (command == "add-login") return dbcli::add_login_command(rest);
  if (command == "fault-report") return dbcli::fault_report_command(rest);
  if (command == "retention") return dbcli::retention_command(rest);
  if (command == "bench") {
    const std::vector<std::string> flags =
        rest.empty() ? rest : std::vector<std::string>(rest.begin() + 1, rest.end());
    if (!rest.empty() && rest[0] == "writes") return dbcli::bench_writes_command(flags);
    if (!rest.empty() && rest[0] == "latency") return dbcli::bench_latency_command(flags);
    if (!rest.empty() && rest[0] == "history") return dbcli::bench_history_command(flags);
    throw cli::UsageError(
        "bench: the benchmarks are \"bench writes\", \"bench latency\" and \"bench history\"");
  }
  throw cli::UsageError("unknown command \"" + command + "\" (relay-db --help)");
}

}  // namespace

int main(int argc, char** argv) {
  return relay::cli::run_main(
      "relay-db", [&] { return dispatch(std::vector<std::string>(argv + 1, argv + argc)); });
}
