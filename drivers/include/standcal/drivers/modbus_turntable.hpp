#pragma once
// ModbusTurntable: the two-axis turntable over Modbus TCP or RTU (libmodbus),
// with the register map from the config (docs/protocols.md §1).
#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "standcal/drivers/register_map.hpp"
#include "standcal/drivers/turntable.hpp"

typedef struct _modbus modbus_t;

namespace standcal::config {
class Section;
}

namespace standcal::drivers {

enum class ModbusTransport { kTcp, kRtu };

struct ModbusTcpOptions {
  std::string host = "127.0.0.1";
  int port = 502;
  int unit_id = 1;
};

struct ModbusRtuOptions {
  std::string device;  // required for rtu
  int baud = 115200;
  char parity = 'N';  // N, E, O
  int data_bits = 8;
  int stop_bits = 1;
  int slave_id = 1;
  bool rs485 = false;  // modbus_rtu_set_serial_mode(RS485); fails on a pty
};

struct ReconnectOptions {
  int initial_ms = 200;  // first back-off delay, doubled per attempt
  int max_ms = 5000;     // back-off cap
  int attempts = 5;      // connection attempts per operation before giving up
};

// The `turntable:` section of the config. See docs/protocols.md "Configuration".
struct TurntableOptions {
  ModbusTransport transport = ModbusTransport::kTcp;
  ModbusTcpOptions tcp;
  ModbusRtuOptions rtu;
  double response_timeout_s = 2.0;  // whole reply (libmodbus default 0.5 s is too short for slow controllers)
  double byte_timeout_s = 0.5;      // between bytes of a reply
  double deadband_deg = 0.001;      // RDBD: both encoders within this of the target (modulo 360)
  int retries = 2;                  // RTRY: re-commands of a move that ended outside the deadband
  double move_timeout_s = 120;      // per move attempt
  double command_timeout_s = 5;     // enable / fault reset must show in the status within this
  int poll_interval_ms = 50;        // status+encoder polling during a move
  int move_start_grace_ms = 250;    // a move not seen moving within this is judged on the encoders
  int max_poll_errors = 3;          // consecutive failed polls during a move before it fails
  ReconnectOptions reconnect;
  RegisterMap registers;

  std::string Validate() const;
  // `section` is the `turntable:` mapping (e.g. root.Child("turntable")).
  // Throws config::ConfigError (file, key, allowed values) at start-up only.
  static TurntableOptions FromYaml(const config::Section& section);
};

class ModbusTurntable final : public Turntable {
 public:
  explicit ModbusTurntable(TurntableOptions options);
  ~ModbusTurntable() override;
  ModbusTurntable(const ModbusTurntable&) = delete;
  ModbusTurntable& operator=(const ModbusTurntable&) = delete;

  Status Connect() override;
  Status Enable() override;
  Result<MoveReport> MoveTo(AnglePair target) override;
  Result<EncoderReading> ReadAngles() override;
  Result<TurntableStatus> ReadStatus() override;
  // Writes the stop command. Safe to call from another thread during MoveTo,
  // which then ends with kCancelled.
  Status Stop() override;
  // Clears e-stop (command estop_reset) and fault (fault_reset), then checks the bits cleared.
  Status ResetFault() override;
  IoStats Stats() const override;
  std::string Describe() const override;

  Status Disable();
  Status Home();  // command home; waits for the homed bit (move_timeout_s)
  void Disconnect();
  bool IsConnected() const;

  // Polled during MoveTo/Home/Enable/ResetFault waits and the reconnect back-off.
  void SetAbortCheck(std::function<bool()> should_abort) override;

  // Raw holding-register access (diagnostics, simulator knobs). Same error
  // handling, statistics and reconnects as the other operations. WriteRegisters
  // always uses 0x10 (also for one register), WriteRegister 0x06.
  Result<std::vector<uint16_t>> ReadRegisters(uint16_t address, uint16_t count);
  Status WriteRegisters(uint16_t address, const std::vector<uint16_t>& values);
  Status WriteRegister(uint16_t address, uint16_t value);

  const TurntableOptions& options() const { return options_; }

 private:
  struct Poll {
    TurntableStatus status;
    EncoderReading reading;
  };
  Status EnsureConnected();
  Status ConnectOnce();
  void DropConnection();
  Error Fail(const std::string& what, int err);
  void RecordOk(bool write, std::chrono::steady_clock::time_point start);
  void RecordError(const Error& e);
  Status Read(uint16_t address, uint16_t count, uint16_t* out, std::chrono::steady_clock::time_point* when);
  // One register: 0x06 unless `multiple`; more: 0x10.
  Status Write(uint16_t address, const uint16_t* values, uint16_t count, bool multiple = false);
  void DrainIfDirty();
  Status Command(uint16_t code, const char* name);
  Result<Poll> PollState();
  Result<TurntableStatus> WaitStatus(const char* what, const std::function<bool(const TurntableStatus&)>& done,
                                     double timeout_s);
  bool Aborted(uint64_t stop_epoch) const;
  std::string Where() const;

  TurntableOptions options_;
  mutable std::mutex io_mutex_;  // the libmodbus context: one request at a time
  modbus_t* ctx_ = nullptr;
  bool dirty_ = false;           // an RTU request failed: drain stale bytes before the next
  bool ever_connected_ = false;
  std::function<bool()> should_abort_;
  std::atomic<uint64_t> stop_epoch_{0};
  mutable std::mutex stats_mutex_;
  IoStats stats_;
};

}  // namespace standcal::drivers
