#pragma once
// Pseudo-terminals for the simulator's serial endpoints, and an in-process
// "socat" that relays bytes between two pty masters (for Modbus RTU: libmodbus
// opens one slave, the client the other).
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>

namespace standcal::sim {

// One pty pair. The simulator keeps its own slave fd open so the pty never
// hangs up when a client closes it, and so the raw termios settings persist.
class Pty {
 public:
  Pty() = default;
  ~Pty();
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;

  // Opens the pair; raw mode (cfmakeraw) on the slave at `baud`; master
  // non-blocking. Returns "" or an error message.
  std::string Open(int baud = 115200);
  void Close();
  int master() const { return master_; }
  const std::string& slave_path() const { return slave_path_; }

  // Writes to the master without blocking; returns bytes written (a full
  // buffer drops the rest, as an unread serial line would).
  size_t WriteSome(const uint8_t* data, size_t size);
  // Bytes waiting in the slave's line discipline for its reader (TIOCINQ):
  // near kLineDisciplineBytes, the reader has stopped reading.
  size_t SlaveQueued() const;
  static constexpr size_t kLineDisciplineBytes = 4096;  // N_TTY_BUF_SIZE

 private:
  int master_ = -1;
  int slave_ = -1;
  std::string slave_path_;
};

// Relays bytes between the masters of two ptys in its own thread. Bytes from
// `server` are gathered into frames delimited by `gap_s` of silence (the RTU
// inter-frame gap) and handed on whole; `corrupt_next()` is asked once per
// frame and, when it returns true, the frame's last byte (the CRC's high byte)
// is inverted. Bytes from `client` are forwarded at once.
class PtyRelay {
 public:
  PtyRelay(Pty& server, Pty& client, double gap_s, std::function<bool()> corrupt_next);
  ~PtyRelay();
  void Start();
  void Stop();
  uint64_t frames_to_client() const { return frames_to_client_; }

 private:
  void Run();
  Pty& server_;
  Pty& client_;
  double gap_s_;
  std::function<bool()> corrupt_next_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> frames_to_client_{0};
  std::thread thread_;
};

}  // namespace standcal::sim
