#include "relay/lower/record_writer.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <optional>

#include "relay/db/connection.hpp"
#include "relay/db/error.hpp"

namespace relay::lower {

namespace {

// The queues are deques (added at the back, put back at the front after a failure); a batch is a
// vector, which the store's writers take.
template <typename Row>
void append(std::deque<Row>& queue, std::vector<Row>& rows) {
  for (Row& r : rows) queue.push_back(std::move(r));
}

template <typename Row>
void put_back_in_front(std::deque<Row>& queue, std::vector<Row>& rows) {
  queue.insert(queue.begin(), std::make_move_iterator(rows.begin()),
               std::make_move_iterator(rows.end()));
}

template <typename Row>
std::vector<Row> take_all(std::deque<Row>& queue) {
  std::vector<Row> rows(std::make_move_iterator(queue.begin()),
                        std::make_move_iterator(queue.end()));
  queue.clear();
  return rows;
}

// Drops the oldest rows beyond `bound`; returns how many.
template <typename Row>
std::int64_t drop_oldest_beyond(std::deque<Row>& queue, std::size_t bound) {
  std::int64_t dropped = 0;
  for (; queue.size() > bound; ++dropped) queue.pop_front();
  return dropped;
}

void add_counts(AckCounts& total, const AckCounts& c) {
  total.acks += c.acks;
  total.superseded += c.superseded;
  total.late += c.late;
}

// After the server refused a whole batch: each item alone, so one refused ack cannot hold back
// the others. An item refused alone is stored with the database's clock (the refusal is the
// robot's times: the schema refuses acks timed far in the database's future); a sweep refused
// is left for the next one. Stored items leave `items` (and count into `counts`); a lost
// connection rethrows with the rest still there.
void store_one_by_one(CommandStore& store, std::vector<AckItem>& items, AckCounts& counts,
                      std::int64_t& clock_refused) {
  std::size_t done = 0;
  try {
    for (; done < items.size(); ++done) {
      try {
        add_counts(counts, store.write_ack(items[done], std::nullopt));
      } catch (const db::ConnectionError&) {
        throw;
      } catch (const db::DbError& e) {
        if (std::holds_alternative<LateRowSweep>(items[done])) {
          spdlog::error("records: late-row sweep refused, left for the next one: {}", e.what());
          continue;
        }
        spdlog::warn("records: ack refused, stored with the database's clock instead: {}",
                     e.what());
        add_counts(counts, store.write_ack(items[done], std::string(e.what())));
        ++clock_refused;
      }
    }
  } catch (...) {
    items.erase(items.begin(), items.begin() + static_cast<std::ptrdiff_t>(done));
    throw;
  }
  items.clear();
}

}  // namespace

RecordWriter::RecordWriter(std::string dsn, std::int32_t robot_id, RecordWriterOptions options)
    : dsn_(std::move(dsn)), robot_id_(robot_id), options_(options), thread_([this] { run(); }) {}

RecordWriter::~RecordWriter() {
  if (!flush(std::chrono::milliseconds(2000))) {
    std::lock_guard lock(mutex_);
    spdlog::warn("records: stopping with {} ack(s) and {} feedback row(s) not stored", acks_.size(),
                 feedback_.size());
  }
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void RecordWriter::add_acks(std::vector<AckItem> acks) {
  if (acks.empty()) return;
  {
    std::lock_guard lock(mutex_);
    append(acks_, acks);
  }
  wake_.notify_one();
}

void RecordWriter::add_feedback(std::vector<FeedbackRow> rows) {
  if (rows.empty()) return;
  {
    std::lock_guard lock(mutex_);
    append(feedback_, rows);
    stats_.feedback_dropped += drop_oldest_beyond(feedback_, options_.max_pending_feedback);
  }
  wake_.notify_one();
}

void RecordWriter::add_odometry(std::vector<OdometryRow> rows) {
  if (rows.empty()) return;
  {
    std::lock_guard lock(mutex_);
    append(odometry_, rows);
    stats_.feedback_dropped += drop_oldest_beyond(odometry_, options_.max_pending_feedback);
  }
  wake_.notify_one();
}

void RecordWriter::add_event(EventRow event) {
  {
    std::lock_guard lock(mutex_);
    events_.push_back(std::move(event));
    stats_.feedback_dropped += drop_oldest_beyond(events_, options_.max_pending_feedback);
  }
  wake_.notify_one();
}

bool RecordWriter::flush(std::chrono::milliseconds limit) {
  std::unique_lock lock(mutex_);
  return idle_.wait_for(lock, limit, [this] {
    return acks_.empty() && feedback_.empty() && odometry_.empty() && events_.empty() && !busy_;
  });
}

RecordWriterStats RecordWriter::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

void RecordWriter::run() {
  std::optional<db::Connection> conn;
  std::optional<CommandStore> store;
  auto retry_delay = options_.retry_initial;
  std::unique_lock lock(mutex_);
  while (true) {
    wake_.wait(lock, [this] {
      return stop_ || !acks_.empty() || !feedback_.empty() || !odometry_.empty() ||
             !events_.empty();
    });
    if (stop_) return;
    std::vector<AckItem> acks = take_all(acks_);
    std::vector<FeedbackRow> feedback = take_all(feedback_);
    std::vector<OdometryRow> odometry = take_all(odometry_);
    std::vector<EventRow> events = take_all(events_);
    busy_ = true;
    lock.unlock();

    std::optional<std::string> failure;
    AckCounts acks_stored;
    std::int64_t clock_refused = 0;
    std::int64_t feedback_stored = 0;
    std::int64_t feedback_refused = 0;
    std::int64_t odometry_stored = 0;
    std::int64_t events_stored = 0;
    try {
      if (!conn || !conn->ok()) {
        store.reset();
        if (options_.session) {
          conn.emplace(dsn_, *options_.session);
        } else {
          conn.emplace(dsn_);
        }
        store.emplace(*conn, robot_id_);
      }
      try {
        acks_stored = store->write_acks(acks);
        acks.clear();
      } catch (const db::ConnectionError&) {
        throw;
      } catch (const db::DbError& e) {
        spdlog::warn("records: {} ack item(s) refused as one batch, storing them one by one: {}",
                     acks.size(), e.what());
        store_one_by_one(*store, acks, acks_stored, clock_refused);
      }
      // History batches: one the server refuses (a constraint, privileges) would block every
      // later row if retried, and history is not safety, so that batch goes. A stored batch
      // counts into `stored`, a refused one into feedback_refused; either way it is done with.
      auto store_history = [&](auto& rows, const auto& write, const char* what,
                               std::int64_t* stored) {
        const auto count = static_cast<std::int64_t>(rows.size());
        try {
          write(rows);
          *stored = count;
        } catch (const db::ConnectionError&) {
          throw;
        } catch (const db::DbError& e) {
          spdlog::error("records: {} refused, {} row(s) dropped: {}", what, rows.size(), e.what());
          feedback_refused += count;
        }
        rows.clear();
      };
      store_history(
          events, [&](const auto& rows) { store->write_events(rows); }, "events", &events_stored);
      store_history(
          feedback, [&](const auto& rows) { store->write_feedback(rows); }, "motor feedback",
          &feedback_stored);
      store_history(
          odometry, [&](const auto& rows) { store->write_odometry(rows); }, "odometry",
          &odometry_stored);
    } catch (const db::ConnectionError& e) {
      failure = e.what();
      store.reset();
      conn.reset();
    } catch (const db::DbError& e) {
      // Even alone and with the database's clock the server refused an ack (privileges, a
      // login for another robot): retried, since the robot must not lose one, and logged every
      // time so the misconfiguration is seen.
      failure = e.what();
    }

    lock.lock();
    stats_.acks_written += acks_stored.acks;
    stats_.superseded_rows += acks_stored.superseded;
    stats_.late_rows += acks_stored.late;
    stats_.acks_clock_refused += clock_refused;
    if (acks_stored.late > 0) {
      spdlog::warn("records: {} row(s) committed below seqs already handled, acked superseded",
                   acks_stored.late);
    }
    stats_.feedback_written += feedback_stored;
    stats_.feedback_dropped += feedback_refused;
    stats_.odometry_written += odometry_stored;
    stats_.events_written += events_stored;
    busy_ = false;
    if (!failure) {
      retry_delay = options_.retry_initial;
      idle_.notify_all();
      continue;
    }
    ++stats_.errors;
    // What failed goes back in front of what arrived meanwhile, in its original order.
    put_back_in_front(acks_, acks);
    put_back_in_front(feedback_, feedback);
    put_back_in_front(odometry_, odometry);
    put_back_in_front(events_, events);
    const std::size_t bound = options_.max_pending_feedback;
    stats_.feedback_dropped += drop_oldest_beyond(feedback_, bound) +
                               drop_oldest_beyond(odometry_, bound) +
                               drop_oldest_beyond(events_, bound);
    spdlog::warn("records: {} ({} ack(s) waiting, retrying in {} ms)", *failure, acks_.size(),
                 retry_delay.count());
    idle_.notify_all();
    wake_.wait_for(lock, retry_delay, [this] { return stop_; });
    if (stop_) return;
    retry_delay = std::min(retry_delay * 2, options_.retry_max);
  }
}

}  // namespace relay::lower
