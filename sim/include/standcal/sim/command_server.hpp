#pragma once
// The simulated stand's controller speaking a command set described in YAML
// (docs/protocols.md §5, docs/simulator.md "Command-set stands"): the same
// description the driver uses, read the other way round — each request line
// is matched against the exchanges' `send` templates and answered with their
// `reply` lines (none for a silent command), status words written from the
// status_flags expressions per axis, errors inline or in an error queue by
// class, operation-complete replies held until the axes stopped. Served on
// 127.0.0.1 TCP or on a pseudo-terminal, in its own thread.
#include <array>
#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "standcal/drivers/command_set.hpp"
#include "standcal/sim/options.hpp"
#include "standcal/sim/pty.hpp"

namespace standcal::sim {

// What the server drives (implemented by the simulator, under its lock).
class CommandPort {
 public:
  virtual ~CommandPort() = default;
  // What to do to the next request (knobs 100–103), consumed per request.
  struct Faults {
    bool drop = false;    // no reply (101)
    bool refuse = false;  // a transient ("busy") error instead of the real reply; not carried out (102)
    bool garble = false;  // one byte of the reply replaced by 0xFF (103)
    bool fatal = false;   // a fatal-class error instead of the real reply (123)
    int delay_ms = 0;     // reply delayed, wall ms (100)
  };
  virtual Faults NextRequest() = 0;
  // Knob 122: whether the move about to start is refused (a refused-class
  // error; the stand does not move). Consumed per move.
  virtual bool RefuseMove() { return false; }
  // A stand command (sim::commands values); "" or why it was rejected.
  virtual std::string Command(uint16_t command) = 0;
  virtual std::string Move(double alpha_deg, double beta_deg) = 0;
  // Per axis: moving (its reference or the axis still going), in position.
  struct AxisState {
    bool moving = false;
    bool in_position = false;
  };
  virtual std::array<AxisState, 2> Axes() { return {}; }
  // The targets the stand holds now, degrees (a move of one axis keeps the other's).
  virtual std::pair<double, double> Targets() { return Encoders(); }
  // Encoder readings (noise, quantisation), degrees.
  virtual std::pair<double, double> Encoders() = 0;
  // Status word (sim::status_bits) and fault code.
  virtual std::pair<uint16_t, uint16_t> Status() = 0;
  // Knob 104: while this returns a time in the future no connection is kept
  // or accepted; `pending` says the knob was just written (close now).
  virtual bool RefuseConnections(bool* pending) = 0;
};

struct CommandServerStats {
  uint64_t connections = 0;
  uint64_t requests = 0;
  uint64_t replies = 0;
  uint64_t error_replies = 0;  // refused commands and injected refusals
  uint64_t dropped = 0;
  uint64_t garbled = 0;
  uint64_t unknown_requests = 0;  // lines that match no operation
  uint64_t queued_errors = 0;     // errors put in the error queue (silent commands, SCPI style)
  uint64_t held_replies = 0;      // operation-complete replies held until the axes stopped
};

class CommandServer {
 public:
  CommandServer(const CommandServerOptions& options, CommandPort& port);
  ~CommandServer();
  CommandServer(const CommandServer&) = delete;
  CommandServer& operator=(const CommandServer&) = delete;

  std::string Start();  // "" or why the endpoint could not be opened
  void Stop();
  // "command-tcp 127.0.0.1:PORT" or "command-serial /dev/pts/N".
  std::string EndpointLine() const;
  CommandServerStats Stats() const;

  // The answer to one request line (without its terminator): whether there
  // is a reply, its bytes with the reply terminator, and how long to wait
  // before sending it (knob 100). Public for tests of how the server reads
  // a description.
  struct Answer {
    bool reply = false;
    std::string bytes;
    int delay_ms = 0;
    bool after_motion = false;  // sent only once the axes stopped (an operation-complete reply)
  };
  Answer Handle(const std::string& line);
  // Whether the axes are at rest (for an Answer with after_motion).
  bool AtRest();

 private:
  struct Client {
    int fd;
    std::string in;
    std::optional<Answer> held;  // an operation-complete reply waiting for the axes
  };
  // Where a request line matched: an exchange of an operation.
  struct Match {
    drivers::CommandOp op;
    size_t exchange;
    drivers::TemplateValues values;
  };
  std::optional<Match> Find(const std::string& line) const;
  // An error of `cls` (inline reply, or into the error queue for a silent
  // command / a description without inline errors); "" if no reply.
  std::string Error(drivers::ErrorClass cls, long fallback_code, const std::string& text, bool silent, bool* replied);
  std::string FormatReply(const drivers::CommandExchange& e, const drivers::TemplateValues& v);
  drivers::TemplateValues ReadValues(drivers::CommandOp op);
  void Run();
  void ServeBytes(Client& c);
  void Send(Client& c, const Answer& a);
  bool OpenListener();

  CommandServerOptions o_;
  CommandPort& port_;
  long address_;
  std::vector<std::string> raw_commands_;  // unterminated single-character commands
  // Per move exchange: carries a target, starts the motion.
  std::vector<bool> move_targets_, move_starts_;
  std::array<std::optional<double>, 2> pending_;  // targets named since the last move started
  struct QueuedError {
    long code;
    std::string text;
  };
  std::deque<QueuedError> error_queue_;
  Pty pty_;
  int listen_fd_ = -1;
  int bound_port_ = 0;
  std::vector<Client> clients_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  mutable std::mutex stats_mutex_;
  CommandServerStats stats_;
};

}  // namespace standcal::sim
