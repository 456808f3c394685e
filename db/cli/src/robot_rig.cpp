#include "relay/dbcli/robot_rig.hpp"

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "relay/db/error.hpp"

namespace relay::dbcli {

namespace {

constexpr std::chrono::milliseconds kStartLimit{15000};

}  // namespace

RobotRig::RobotRig(const RobotRigOptions& o) {
  namespace fs = std::filesystem;
  const fs::path pty = o.work / ("slcan-" + o.name);
  frame_log_ = o.work / ("frames-" + o.name + ".csv");
  std::error_code ignored;
  fs::remove(pty, ignored);
  auto wrapped = [&o](std::vector<std::string> argv) {
    argv.insert(argv.begin(), o.wrapper.begin(), o.wrapper.end());
    return argv;
  };
  sim_.emplace(wrapped({o.sim_bin.string(), "--pty", pty.string(), "--frame-log",
                        frame_log_.string(), "--log-level", "warn"}),
               o.work / ("relay-sim-drive-" + o.name + ".log"));
  if (!sim_->wait_for_output("SLCAN adapter on", kStartLimit)) {
    throw std::runtime_error("relay-sim-drive did not start: " + db::one_line(sim_->output()));
  }
  // The robot obeys signed commands only, as in production: the benchmark's key is its one
  // trusted key.
  const fs::path config = o.work / ("relay-lower-" + o.name + ".json");
  // The DSN goes in the file (readable by us only), not on a command line every user can see.
  nlohmann::json j = {
      {"robot_id", o.robot_id},
      {"db", o.robot_dsn},
      {"signing",
       {{"require_signatures", true}, {"trusted_keys", {fs::absolute(o.trusted_key).string()}}}}};
  fs::remove(config, ignored);
  std::ofstream(config).close();
  fs::permissions(config, fs::perms::owner_read | fs::perms::owner_write);
  std::ofstream(config) << j.dump(2) << "\n";
  std::vector<std::string> argv{o.lower_bin.string(), "--config", config.string(), "--can",
                                "slcan:" + pty.string()};
  if (!o.notify) argv.push_back("--no-notify");
  lower_.emplace(wrapped(std::move(argv)), o.work / ("relay-lower-" + o.name + ".log"));
  if (!lower_->wait_for_output("drives enabled", kStartLimit) ||
      !lower_->wait_for_output("last handled seq", kStartLimit)) {
    throw std::runtime_error("relay-lower did not come up (see " + lower_->log_file().string() +
                             "): " + db::one_line(lower_->output()));
  }
}

void RobotRig::stop() {
  const int rc = lower_->terminate();
  sim_->terminate();
  if (rc != 0) {
    throw std::runtime_error("relay-lower exited " + std::to_string(rc) + " (see " +
                             lower_->log_file().string() + ")");
  }
}

}  // namespace relay::dbcli
