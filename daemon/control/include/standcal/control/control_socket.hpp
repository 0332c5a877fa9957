#pragma once
// The daemon's control socket: a Unix-domain stream socket through which the
// `standcal` CLI (or socat) asks for status and pauses, resumes, aborts a run or
// asks for a report. Wire format: control_protocol.hpp.
//
// Threads: ControlServer runs its own poll loop thread. It never touches the
// run's state directly: it reads copies of the StatusBoard the run loop
// publishes, and hands pause/resume/abort/report to the run loop through the
// CommandQueue, which the run loop drains at its own checkpoints. Abort also
// raises a flag (CommandQueue::abort_requested) that long operations can poll
// between steps without draining the queue.
//
// Access: the socket file is mode 0660, group `control.group`; every connection's
// peer credentials (SO_PEERCRED / SO_PEERGROUPS) are checked as well, so a
// wrongly-permissioned socket path still admits only root, the daemon's own
// user, and members of that group.
#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "standcal/common/result.hpp"
#include "standcal/control/control_protocol.hpp"
#include "standcal/settings/control_options.hpp"

namespace standcal::control {

// The run loop's published status. Thread-safe; copies in and out.
class StatusBoard {
 public:
  StatusSnapshot Get() const;
  void Set(StatusSnapshot snapshot);
  // Modifies the snapshot in place under the lock (keep `change` short).
  void Update(const std::function<void(StatusSnapshot&)>& change);

 private:
  mutable std::mutex mutex_;
  StatusSnapshot snapshot_;
};

struct ControlCommand {
  ControlCommandKind kind = ControlCommandKind::kStatus;
  std::string reason;
  uid_t peer_uid = 0;
  pid_t peer_pid = 0;
  std::chrono::steady_clock::time_point received;
};

// Commands from the control socket to the run loop. Thread-safe, bounded
// (a client flooding commands gets "busy" replies, the daemon's memory is safe).
class CommandQueue {
 public:
  explicit CommandQueue(std::size_t capacity = 64) : capacity_(capacity) {}
  // False when full.
  bool Push(ControlCommand command);
  std::optional<ControlCommand> TryPop();
  // Waits up to `timeout` for a command (the run loop may use this as its
  // interruptible sleep while paused).
  std::optional<ControlCommand> WaitPop(std::chrono::milliseconds timeout);
  std::size_t size() const;
  // Set by Push of an abort; cleared only by ClearAbort (the run loop, once it
  // has acted on it).
  bool abort_requested() const { return abort_requested_.load(); }
  // The reason given with the first abort (`abort --reason TEXT`), "" if none.
  std::string abort_reason() const;
  void ClearAbort() { abort_requested_.store(false); }

 private:
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<ControlCommand> queue_;
  std::size_t capacity_;
  std::atomic<bool> abort_requested_{false};
  std::string abort_reason_;  // guarded by mutex_
};

struct PeerCredentials {
  pid_t pid = 0;
  uid_t uid = 0;
  gid_t gid = 0;
  std::vector<gid_t> groups;  // supplementary groups, when the kernel reports them
};

// Whether the system knows group `name` (the service's group is made by
// systemd/standcal.sysusers; a machine without the package has none).
bool GroupExists(const std::string& name);

// Who may use the socket: root, the daemon's user, or a member of `group`
// (primary or supplementary). Pure, for tests.
bool IsPeerAuthorised(const PeerCredentials& peer, uid_t daemon_uid, std::optional<gid_t> group);

// What the daemon adds to the run's own commands: its run queue
// (queue_requests.hpp). The server thread calls it with every parsed request
// before the run's handling; it returns a reply line, or nullopt to let the
// request go to the run (status from the board, the others queued). It keeps
// the queue's logic out of the socket code. Called from the server's thread.
class ControlRequestHandler {
 public:
  virtual ~ControlRequestHandler() = default;
  virtual std::optional<std::string> Handle(const ControlRequest& request, const PeerCredentials& peer) = 0;
};

// Handles one request line: parses it, offers it to `handler` (if any),
// answers status from `status`, queues other commands. Always returns one
// reply line (without newline). Queue commands without a handler (a
// foreground `standcal run`) get an error reply. This is what the server
// calls per line; separate so it is testable without sockets.
std::string HandleControlLine(std::string_view line, const StatusSnapshot& status, CommandQueue& commands,
                              const PeerCredentials& peer, std::size_t max_request_bytes,
                              ControlRequestHandler* handler = nullptr);

class ControlServer {
 public:
  struct Stats {
    uint64_t connections = 0;
    uint64_t requests = 0;
    uint64_t rejected_peers = 0;
    uint64_t malformed = 0;     // error replies to unparsable requests
    uint64_t oversized = 0;     // lines over max_request_bytes
    uint64_t refused_busy = 0;  // over max_clients
  };

  // `handler` (optional, outlives the server): the daemon's queue requests.
  ControlServer(settings::ControlSocketOptions options, StatusBoard& status, CommandQueue& commands,
                ControlRequestHandler* handler = nullptr);
  ~ControlServer();  // Stop()
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  // Resolves the group, binds the socket (removing a stale socket file left by
  // a crashed daemon, refusing if another daemon answers on it or the path is
  // not a socket), sets 0660 + group, starts the thread.
  Status Start();
  // Stops the thread, closes connections, removes the socket file. Idempotent.
  void Stop();
  bool running() const { return thread_.joinable(); }
  Stats stats() const;
  const settings::ControlSocketOptions& options() const { return options_; }

 private:
  void Loop();
  settings::ControlSocketOptions options_;
  StatusBoard& status_;
  CommandQueue& commands_;
  ControlRequestHandler* handler_;
  std::optional<gid_t> group_gid_;
  int listen_fd_ = -1;
  int wake_fd_ = -1;  // eventfd: Stop() wakes the poll loop
  std::thread thread_;
  mutable std::mutex stats_mutex_;
  Stats stats_;
};

// Client side (the CLI): connects, sends `request_line` plus a newline, returns
// the reply line without its newline. kNotConnected when nothing listens,
// kTimeout when no full reply arrives within `timeout`.
Result<std::string> SendControlRequest(const std::string& socket_path, const std::string& request_line,
                                       std::chrono::milliseconds timeout = std::chrono::seconds(5));

}  // namespace standcal::control
