#include "relay/dbcli/latency_probe.hpp"

#include <fcntl.h>
#include <sched.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "relay/db/transaction.hpp"
#include "relay/dbcli/command_issue.hpp"

namespace relay::dbcli {

namespace {

constexpr double kProbeSpeedMps = 0.1;

}  // namespace

std::int64_t wall_clock_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void enter_network_namespace(const std::string& name) {
  const std::string path = "/run/netns/" + name;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    throw std::runtime_error("network namespace " + name + ": cannot open " + path + ": " +
                             std::strerror(errno));
  }
  const int rc = ::setns(fd, CLONE_NEWNET);
  const int error = errno;
  ::close(fd);
  if (rc != 0) {
    throw std::runtime_error("network namespace " + name + ": setns: " + std::strerror(error) +
                             (error == EPERM ? " (needs root)" : ""));
  }
}

std::int64_t last_stored_seq(db::Connection& conn, std::int32_t robot_id) {
  return conn
      .exec("SELECT coalesce(max(seq), 0) FROM commands WHERE robot_id = $1",
            db::Params().add(robot_id))
      .int64(0, 0);
}

ProbeCommit issue_probe_command(db::Connection& conn, const signing::CommandSigner& signer,
                                std::int32_t robot_id, int index, std::chrono::milliseconds ttl) {
  db::Transaction tx(conn);
  const std::int64_t seq = db::reserve_command_seqs(conn, robot_id, 1);
  Command c;
  c.robot_id = robot_id;
  c.issued_at = database_now(conn);
  c.expires_at = c.issued_at + std::chrono::duration_cast<std::chrono::microseconds>(ttl);
  c.kind = std::string(kCommandKindMode);
  c.mode_text = index % 2 == 0 ? "forward" : "backward";
  c.speed_mps = kProbeSpeedMps;
  c.rule = kProbeRule;
  std::vector<Command> rows{std::move(c)};
  issue_commands(conn, rows, seq, &signer);
  tx.commit();
  return {seq, wall_clock_us()};
}

}  // namespace relay::dbcli
