#pragma once
// The simulated stand's controller speaking a command set described in YAML
// (docs/protocols.md §5, docs/simulator.md "Command-set stands"): the same
// description the driver uses, read the other way round — each request line
// is matched against the operations' `send` templates and answered with
// their `reply` templates (or the first error reply). Served on 127.0.0.1 TCP
// or on a pseudo-terminal, in its own thread.
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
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
    bool refuse = false;  // the first error reply instead of the real one (102)
    bool garble = false;  // one byte of the reply replaced by 0xFF (103)
    int delay_ms = 0;     // reply delayed, wall ms (100)
  };
  virtual Faults NextRequest() = 0;
  // A stand command (sim::commands values); "" or why it was rejected.
  virtual std::string Command(uint16_t command) = 0;
  virtual std::string Move(double alpha_deg, double beta_deg) = 0;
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
  };
  Answer Handle(const std::string& line);

 private:
  struct Client {
    int fd;
    std::string in;
  };
  void Run();
  void ServeBytes(Client& c);
  std::string ErrorReply(long code, const std::string& text) const;
  bool OpenListener();

  CommandServerOptions o_;
  CommandPort& port_;
  long address_;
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
