#include "hostile_support.hpp"

#include <atomic>
#include <mutex>
#include <thread>

#include "wait_for.hpp"

namespace relay::e2e {

void drop_command_checks(db::Connection& owner) {
  // Constraint names are ours (schema/006), never input.
  for (const char* check :
       {"commands_times_finite", "commands_lease_positive", "commands_lease_bounded",
        "commands_times_plausible", "commands_numbers_finite", "commands_text_bounded",
        "commands_signature_shape"}) {
    owner.exec(std::string("ALTER TABLE commands DROP CONSTRAINT IF EXISTS ") + check);
  }
}

Command signed_with(const signing::KeyPair& key, Command command) {
  command = as_stored(std::move(command));
  signing::CommandSigner(key.key_id, key.secret_key).sign_in_place(command);
  return command;
}

std::string bigint_array(const std::vector<std::int64_t>& values) {
  std::string out = "{";
  for (std::size_t i = 0; i < values.size(); ++i) {
    out += (i ? "," : "") + std::to_string(values[i]);
  }
  return out + "}";
}

AckTally tally_acks(db::Connection& conn, std::int32_t robot_id,
                    const std::vector<std::int64_t>& seqs) {
  db::Result r = conn.exec(
      "SELECT c.seq, count(a.seq), coalesce(min(a.status), '') FROM commands c "
      "LEFT JOIN command_acks a USING (robot_id, seq) "
      "WHERE c.robot_id = $1 AND c.seq = ANY($2::bigint[]) GROUP BY c.seq",
      db::Params().add(robot_id).add(bigint_array(seqs)));
  AckTally t;
  t.rows = static_cast<std::int64_t>(seqs.size());
  t.without_exactly_one_ack = t.rows - r.rows();  // rows not even stored count too
  for (int i = 0; i < r.rows(); ++i) {
    if (r.int64(i, 1) != 1) ++t.without_exactly_one_ack;
    const std::string_view status = r.text(i, 2);
    if (status == "rejected") ++t.rejected;
    if (status == "superseded") ++t.superseded;
    if (status == "expired") ++t.expired;
    if (status == "executed") ++t.executed;
  }
  return t;
}

bool wait_until_acked(db::Connection& conn, std::int32_t robot_id,
                      const std::vector<std::int64_t>& seqs, std::chrono::milliseconds limit) {
  const std::string array = bigint_array(seqs);
  return wait_for(
      [&] {
        return conn.exec(
                       "SELECT count(*) FROM command_acks WHERE robot_id = $1 AND "
                       "seq = ANY($2::bigint[])",
                       db::Params().add(robot_id).add(array))
                   .int64(0, 0) >= static_cast<std::int64_t>(seqs.size());
      },
      limit);
}

std::int64_t wall_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

int flood_connections(const std::string& dsn, int attempts, std::vector<db::Connection>& held) {
  constexpr int kThreads = 8;
  std::mutex mutex;
  std::atomic<int> next{0};
  std::atomic<int> refused{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&] {
      while (next++ < attempts) {
        try {
          db::Connection c(dsn);
          std::lock_guard lock(mutex);
          held.push_back(std::move(c));
        } catch (const db::DbError&) {
          ++refused;
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  return refused.load();
}

}  // namespace relay::e2e
