// relay-keys: makes and inspects the Ed25519 key files the host signs commands with and the
// robots verify them against.
#include <iostream>

#include "relay/cli/cli.hpp"
#include "relay/signing/key_files.hpp"

namespace {

using namespace relay;
namespace po = cli::po;

constexpr const char* kUsage =
    "usage: relay-keys COMMAND [options]\n"
    "  generate --id KEY_ID [--out DIR]  write DIR/KEY_ID.secret (mode 0600) and DIR/KEY_ID.pub\n"
    "  show FILE                         print the key id and public key of a .pub or .secret "
    "file\n"
    "every command takes --log-level and --help\n";

int generate_command(const std::vector<std::string>& args) {
  po::options_description options("relay-keys generate --id KEY_ID [options]");
  options.add_options()("id", po::value<std::string>(),
                        "key id: 1-64 characters of [A-Za-z0-9._-]")(
      "out", po::value<std::string>()->default_value("."), "directory for the two key files");
  const std::optional<po::variables_map> parsed = cli::parse_command(options, args);
  if (!parsed) return cli::kExitOk;
  const po::variables_map& vm = *parsed;
  if (!vm.count("id")) throw cli::UsageError("generate: --id KEY_ID is required");
  const std::string key_id = vm["id"].as<std::string>();
  if (!signing::is_valid_key_id(key_id)) {
    throw cli::UsageError("--id: \"" + key_id + "\" is not 1-64 characters of [A-Za-z0-9._-]");
  }
  const std::filesystem::path out = vm["out"].as<std::string>();
  const signing::KeyPair pair = signing::generate_key_pair(key_id);
  signing::write_key_pair(pair, out);
  std::cout << "secret key: " << (out / (key_id + ".secret")).string()
            << " (mode 0600; keep it on the host)\n"
            << "public key: " << (out / (key_id + ".pub")).string() << "\n"
            << signing::kPublicKeyFileHeader << " " << key_id << " "
            << signing::to_base64(pair.public_key) << "\n";
  return cli::kExitOk;
}

int show_command(const std::vector<std::string>& args) {
  po::options_description options("relay-keys show FILE [options]");
  options.add_options()("file", po::value<std::string>(), "a .pub or .secret key file");
  cli::add_common_options(options);
  po::positional_options_description positional;
  positional.add("file", 1);
  const po::variables_map vm = cli::parse(options, args, positional);
  if (vm.count("help")) {
    std::cout << options << "\n";
    return cli::kExitOk;
  }
  cli::apply_log_level(vm);
  if (!vm.count("file")) throw cli::UsageError("show: name a .pub or .secret file");
  const std::filesystem::path file = vm["file"].as<std::string>();
  std::pair<std::string, signing::PublicKey> key;
  if (file.extension() == ".secret") {
    const signing::CommandSigner signer = signing::load_signer(file);
    key = {signer.key_id(), signer.public_key()};
  } else if (file.extension() == ".pub") {
    key = signing::load_public_key(file);
  } else {
    throw cli::UsageError("show: " + file.string() + " is neither a .pub nor a .secret file");
  }
  std::cout << "key id: " << key.first << "\n"
            << "public key: " << signing::to_base64(key.second) << "\n";
  return cli::kExitOk;
}

int dispatch(const std::vector<std::string>& args) {
  if (args.empty()) throw cli::UsageError("no command given (relay-keys --help)");
  const std::string& command = args[0];
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  if (command == "--help" || command == "-h" || command == "help") {
    std::cout << kUsage;
    return cli::kExitOk;
  }
  if (command == "generate") return generate_command(rest);
  if (command == "show") return show_command(rest);
  throw cli::UsageError("unknown command \"" + command + "\" (relay-keys --help)");
}

}  // namespace

int main(int argc, char** argv) {
  return relay::cli::run_main(
      "relay-keys", [&] { return dispatch(std::vector<std::string>(argv + 1, argv + argc)); });
}
