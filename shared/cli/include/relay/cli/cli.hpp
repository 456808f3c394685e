#pragma once

#include <boost/program_options.hpp>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace relay::cli {

// Exit codes shared by every executable (documented in the README).
enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,  // runtime failure: database unreachable, server error, device error
  kExitUsage = 2,    // unknown flag, bad value, bad input file
  kExitRefused = 3,  // refused to act: e.g. schema history does not match the files
};

// Bad command line or configuration: reported as one line, exit 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace po = boost::program_options;

// Parses `args` strictly: unknown flags, missing values and positional arguments not declared in
// `positional` raise UsageError with the flag's name.
po::variables_map parse(const po::options_description& options,
                        const std::vector<std::string>& args,
                        const po::positional_options_description& positional = {});

// Adds --help and --log-level to `options`.
void add_common_options(po::options_description& options);

// The start every command shares: parse() (with the options add_common_options() adds), then
// --help prints the options and yields nullopt (the command returns kExitOk), else
// --log-level is applied and the values are returned.
std::optional<po::variables_map> parse_command(po::options_description& options,
                                               const std::vector<std::string>& args);
// Applies --log-level (trace|debug|info|warn|error|off); a bad level is a UsageError.
void apply_log_level(const po::variables_map& vm);

// Runs `body`, turning exceptions into "<program>: error: <message>" and the documented exit
// code. Every main() of the product is this call.
int run_main(const std::string& program, const std::function<int()>& body);

// Splits "a,b,c" into its non-empty parts.
std::vector<std::string> split_list(const std::string& text, char separator = ',');

}  // namespace relay::cli
