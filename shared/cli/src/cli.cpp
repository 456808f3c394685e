#include "relay/cli/cli.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <iostream>

namespace relay::cli {

po::variables_map parse(const po::options_description& options,
                        const std::vector<std::string>& args,
                        const po::positional_options_description& positional) {
  po::variables_map vm;
  try {
    po::store(po::command_line_parser(args).options(options).positional(positional).run(), vm);
    po::notify(vm);
  } catch (const po::error& e) {
    throw UsageError(e.what());
  }
  return vm;
}

void add_common_options(po::options_description& options) {
  options.add_options()("help,h", "show this help")("log-level",
                                                    po::value<std::string>()->default_value("info"),
                                                    "trace, debug, info, warn, error or off");
}

std::optional<po::variables_map> parse_command(po::options_description& options,
                                               const std::vector<std::string>& args) {
  add_common_options(options);
  po::variables_map vm = parse(options, args);
  if (vm.count("help")) {
    std::cout << options << "\n";
    return std::nullopt;
  }
  apply_log_level(vm);
  return vm;
}

void apply_log_level(const po::variables_map& vm) {
  const std::string level = vm["log-level"].as<std::string>();
  const auto parsed = spdlog::level::from_str(level);
  // from_str maps anything it does not know to "off"; only an explicit "off" means off.
  if (parsed == spdlog::level::off && level != "off") {
    throw UsageError("--log-level: unknown level \"" + level +
                     "\" (trace, debug, info, warn, error, off)");
  }
  spdlog::set_level(parsed);
}

int run_main(const std::string& program, const std::function<int()>& body) {
  // Logs go to stderr so that tables and CSV on stdout stay clean for pipes.
  spdlog::set_default_logger(spdlog::stderr_color_mt(program));
  try {
    return body();
  } catch (const UsageError& e) {
    std::cerr << program << ": error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << program << ": error: " << e.what() << "\n";
    return kExitFailure;
  }
}

std::vector<std::string> split_list(const std::string& text, char separator) {
  std::vector<std::string> out;
  std::string current;
  for (char c : text) {
    if (c == separator) {
      if (!current.empty()) out.push_back(current);
      current.clear();
    } else {
      current.push_back(c);
    }
  }
  if (!current.empty()) out.push_back(current);
  return out;
}

}  // namespace relay::cli
