#include "lower_rig.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "wait_for.hpp"

namespace relay::e2e {

namespace {

constexpr std::chrono::milliseconds kStartLimit{15000};
constexpr std::chrono::milliseconds kPollStep{20};

std::filesystem::path make_private_dir() {
  std::string pattern =
      (std::filesystem::temp_directory_path() / "relay_e2e_lower_XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) {
    throw std::system_error(errno, std::generic_category(), "mkdtemp " + pattern);
  }
  return pattern;
}

TimePoint from_epoch_us(std::int64_t us) {
  return TimePoint(std::chrono::microseconds(us));
}

std::int64_t epoch_us(TimePoint t) {
  return t.time_since_epoch().count();
}

std::unique_ptr<signing::KeyPair> make_keys(const std::filesystem::path& dir) {
  auto pair = std::make_unique<signing::KeyPair>(signing::generate_key_pair(LowerRig::kKeyId));
  std::filesystem::create_directories(dir / "keys");
  signing::write_key_pair(*pair, dir / "keys");
  return pair;
}

}  // namespace

TimePoint now() {
  return std::chrono::time_point_cast<std::chrono::microseconds>(Clock::now());
}

LowerRig::LowerRig(std::string dsn, std::int32_t robot_id)
    : dsn_(std::move(dsn)),
      robot_id_(robot_id),
      dir_(make_private_dir()),
      key_pair_(make_keys(dir_)),
      issuer_(signing::CommandSigner(key_pair_->key_id, key_pair_->secret_key)) {
  set_config(std::string(R"({"signing": {"trusted_keys": ["keys/)") + kKeyId + R"(.pub"]}})");
}

void LowerRig::set_config(const std::string& json) {
  std::ofstream(config_path()) << json;
}

LowerRig::~LowerRig() {
  // relay-lower first, so its last frames reach a simulator that is still there.
  lower_.reset();
  simulator_.reset();
  std::error_code ignored;
  std::filesystem::remove_all(dir_, ignored);
}

ChildProcess& LowerRig::start_simulator(const std::vector<std::string>& extra_args) {
  std::vector<std::string> argv{RELAY_SIM_DRIVE_BINARY, "--pty", slcan_path().string(),
                                "--frame-log", frame_log().string()};
  argv.insert(argv.end(), extra_args.begin(), extra_args.end());
  simulator_ = std::make_unique<ChildProcess>(argv, dir_ / "sim-drive.log");
  if (!simulator_->wait_for_output("SLCAN adapter on", kStartLimit) ||
      !std::filesystem::exists(slcan_path())) {
    throw std::runtime_error("relay-sim-drive did not create " + slcan_path().string() + ":\n" +
                             simulator_->output());
  }
  return *simulator_;
}

ChildProcess& LowerRig::start_lower(const std::vector<std::string>& extra_args) {
  std::vector<std::string> argv{RELAY_LOWER_BINARY,
                                "--config",
                                config_path().string(),
                                "--can",
                                "slcan:" + slcan_path().string(),
                                "--db",
                                dsn_,
                                "--robot-id",
                                std::to_string(robot_id_)};
  argv.insert(argv.end(), extra_args.begin(), extra_args.end());
  lower_.reset();
  lower_ = std::make_unique<ChildProcess>(
      argv, dir_ / ("relay-lower-" + std::to_string(++lower_runs_) + ".log"));
  if (!lower_->wait_for_output("drives enabled", kStartLimit) ||
      !lower_->wait_for_output("last handled seq", kStartLimit)) {
    throw std::runtime_error("relay-lower did not come up:\n" + lower_->output());
  }
  return *lower_;
}

int LowerRig::stop_lower() {
  if (!lower_) throw std::logic_error("stop_lower: relay-lower was not started");
  return lower_->terminate();
}

std::optional<AckView> ack_of(db::Connection& conn, std::int32_t robot_id, std::int64_t seq) {
  db::Result r =
      conn.exec("SELECT status, reason FROM command_acks WHERE robot_id = $1 AND seq = $2",
                db::Params().add(robot_id).add(seq));
  if (r.rows() == 0) return std::nullopt;
  return AckView{std::string(r.text(0, 0)), std::string(r.text(0, 1))};
}

std::optional<AckView> wait_for_ack(db::Connection& conn, std::int32_t robot_id, std::int64_t seq,
                                    std::chrono::milliseconds limit) {
  return wait_for_value([&] { return ack_of(conn, robot_id, seq); }, limit, kPollStep);
}

WheelState latest_feedback(db::Connection& conn, std::int32_t robot_id, TimePoint since) {
  db::Result r = conn.exec(
      "SELECT DISTINCT ON (wheel) wheel, velocity_rpm, target_rpm, "
      "(extract(epoch FROM \"time\") * 1000000)::bigint FROM motor_feedback "
      "WHERE robot_id = $1 AND fault_code IS NULL AND \"time\" >= to_timestamp($2 / 1e6) "
      "ORDER BY wheel, \"time\" DESC",
      db::Params().add(robot_id).add(epoch_us(since)));
  WheelState state;
  for (int i = 0; i < r.rows(); ++i) {
    const std::int64_t wheel = r.int64(i, 0);
    if (wheel < 1 || wheel > 4) continue;
    WheelFeedback f;
    f.velocity_rpm = r.float64(i, 1);
    if (!r.is_null(i, 2)) f.target_rpm = r.float64(i, 2);
    f.time = from_epoch_us(r.int64(i, 3));
    state[static_cast<std::size_t>(wheel - 1)] = f;
  }
  return state;
}

std::string WheelWait::describe() const {
  std::ostringstream out;
  for (std::size_t i = 0; i < last.size(); ++i) {
    out << "wheel " << i + 1 << ": ";
    if (last[i]) {
      out << last[i]->velocity_rpm << " rpm";
    } else {
      out << "no feedback";
    }
    out << (i + 1 < last.size() ? ", " : "");
  }
  return out.str();
}

WheelWait wait_for_wheels(db::Connection& conn, std::int32_t robot_id,
                          const std::array<double, 4>& expected_rpm, double tolerance_rpm,
                          TimePoint since, std::chrono::milliseconds limit,
                          const std::vector<int>& wheels) {
  WheelWait result;
  result.reached = wait_for(
      [&] {
        result.last = latest_feedback(conn, robot_id, since);
        return std::all_of(wheels.begin(), wheels.end(), [&](int wheel) {
          const auto i = static_cast<std::size_t>(wheel - 1);
          const auto& f = result.last.at(i);
          return f && std::fabs(f->velocity_rpm - expected_rpm[i]) <= tolerance_rpm;
        });
      },
      limit, kPollStep * 2);
  return result;
}

}  // namespace relay::e2e
