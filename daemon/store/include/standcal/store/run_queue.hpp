#pragma once
// The daemon's run queue: DATA_DIR/queue.sqlite (docs/daemon.md §7).
//
// Contract (the same durability as the run store, run_store.hpp):
// - SQLite in WAL mode with synchronous=FULL; every change (a submission of N
//   repeats, a state change, the paused flag) is one transaction, so after a
//   power cut or SIGKILL the file holds every change whose call returned ok
//   and none half-made.
// - Items move pending → running → completed | failed | aborted, or
//   pending → cancelled. At most one item is running (a unique index says so);
//   an item found running when the queue is opened is the one whose process
//   died: the daemon resumes it (its run continues from the run store), it is
//   never marked anything by Open.
// - Items run in id order (submission order; the repeats of one submission
//   are consecutive ids).
// - Nothing here throws; every operation returns a Status or Result. A file
//   that is not a standcal queue, of another schema version or damaged is an
//   error naming the file, never replaced.
// One connection per RunQueue; it is not thread-safe (the daemon serialises
// its calls, queue_daemon.cpp).
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "standcal/common/result.hpp"

struct sqlite3;

namespace standcal::store {

enum class QueueItemState { kPending, kRunning, kCompleted, kFailed, kAborted, kCancelled };
const char* ToString(QueueItemState state);  // "pending", "running", …
std::optional<QueueItemState> QueueItemStateFromString(const std::string& text);
inline bool IsFinished(QueueItemState s) { return s != QueueItemState::kPending && s != QueueItemState::kRunning; }

struct QueueItem {
  int64_t id = 0;
  std::string config_path;  // absolute
  std::string submitted_utc;
  int repeat_index = 1;  // 1-based, of repeat_total
  int repeat_total = 1;
  QueueItemState state = QueueItemState::kPending;
  std::string run_id;  // once its run exists (DATA_DIR/<run-id>/)
  std::string started_utc, ended_utc;
  std::string reason;  // why it ended as it did (failed, aborted, cancelled)
};

struct QueueFlags {
  bool paused = false;
  std::string pause_reason;  // "" when the operator paused it; else why the daemon did
};

inline constexpr int kMaxRepeat = 100;
inline constexpr const char* kQueueFileName = "queue.sqlite";

class RunQueue {
 public:
  // Opens DATA_DIR/queue.sqlite, creating it (and DATA_DIR) when missing.
  static Result<RunQueue> Open(const std::string& data_dir, int busy_timeout_ms = 5000);

  const std::string& file() const { return file_; }

  // `repeat` items (1 ≤ repeat ≤ kMaxRepeat) for an absolute config path, in
  // one transaction; their ids in order.
  Result<std::vector<int64_t>> Submit(const std::string& config_path, int repeat);
  // Every item, id order.
  Result<std::vector<QueueItem>> List() const;
  Result<std::optional<QueueItem>> Get(int64_t id) const;
  Result<std::optional<QueueItem>> Running() const;
  Result<std::optional<QueueItem>> NextPending() const;
  Result<int> PendingCount() const;

  // pending → running (started now). Fails if another item is running.
  Status Start(int64_t id);
  // Records the run directory's id of the running item.
  Status SetRunId(int64_t id, const std::string& run_id);
  // running → completed | failed | aborted, with the reason.
  Status Finish(int64_t id, QueueItemState end, const std::string& reason);
  // pending → cancelled. An item that is running is left as it is (the
  // daemon aborts its run, then Finish); the state found is returned either way.
  // A finished or unknown item is an error saying so.
  Result<QueueItemState> Cancel(int64_t id, const std::string& reason);

  Result<QueueFlags> Flags() const;
  Status SetPaused(bool paused, const std::string& reason = "");

 private:
  struct Closer {
    void operator()(sqlite3* db) const;
  };
  RunQueue(sqlite3* db, std::string file);
  Result<std::optional<QueueItem>> QueryOne(const char* where, int64_t id, const std::string& what) const;
  Status Transition(int64_t id, const char* from, QueueItemState to, const std::string& reason,
                    const std::string& what);
  sqlite3* db() const { return handle_.get(); }
  std::unique_ptr<sqlite3, Closer> handle_;
  std::string file_;
};

}  // namespace standcal::store
