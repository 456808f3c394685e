#pragma once

#include <string>
#include <vector>

namespace relay::dbcli {

// The subcommands of relay-db. Each takes the arguments after its name and returns an exit code
// from relay::cli::ExitCode; usage errors are thrown as cli::UsageError.
int migrate_command(const std::vector<std::string>& args);
int query_command(const std::vector<std::string>& args);
int add_login_command(const std::vector<std::string>& args);
// relay-db command stop|fault-reset
int operator_command(const std::vector<std::string>& args);
int bench_writes_command(const std::vector<std::string>& args);
int bench_latency_command(const std::vector<std::string>& args);
int fault_report_command(const std::vector<std::string>& args);
// relay-db bench history: loads synthetic sensor history and times the named queries over it.
int bench_history_command(const std::vector<std::string>& args);
// relay-db retention: creates partitions ahead and drops those past the retention period.
int retention_command(const std::vector<std::string>& args);

}  // namespace relay::dbcli
