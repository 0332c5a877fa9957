#pragma once
// Byte transports for serial lines, apart from any protocol.
//  - TermiosTransport: POSIX termios on any tty path, including pseudo-terminals.
//  - LibSerialPortTransport: libserialport, for real (USB) ports; can resolve the
//    port by USB VID/PID/serial number on every Open() so a run survives
//    /dev/ttyUSBn renumbering. libserialport 0.1.1 cannot open ptys.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "standcal/common/result.hpp"

namespace standcal::config {
class Section;
}

namespace standcal::drivers {

struct SerialSettings {
  std::string device;  // a path (/dev/ttyUSB0, /dev/pts/3) or a usb: match (see ParseUsbMatch)
  int baud = 115200;
  char parity = 'N';  // N, E, O
  int data_bits = 8;  // 5..8
  int stop_bits = 1;  // 1, 2
  [[nodiscard]] Status Validate() const;
  std::string Framing() const;  // "115200 8N1"
};

class ByteTransport {
 public:
  virtual ~ByteTransport() = default;
  virtual Status Open() = 0;
  virtual void Close() = 0;
  virtual bool IsOpen() const = 0;
  // Waits at most `timeout` for the first byte, then returns what is available
  // (up to `size`) without waiting more. 0 bytes = nothing arrived (not an error).
  // Hang-up / vanished device / read error: kIo, and the transport closes itself.
  virtual Result<size_t> Read(uint8_t* buf, size_t size, std::chrono::milliseconds timeout) = 0;
  // Writes all bytes or fails (kTimeout if the line would not take them in time).
  virtual Status Write(const uint8_t* buf, size_t size, std::chrono::milliseconds timeout) = 0;
  // Discards bytes received but not yet read.
  virtual Status Flush() = 0;
  virtual std::string Describe() const = 0;
  // The device path actually opened (after USB resolution), "" when closed.
  virtual std::string OpenedPath() const = 0;
};

class TermiosTransport final : public ByteTransport {
 public:
  explicit TermiosTransport(SerialSettings settings);
  ~TermiosTransport() override;
  TermiosTransport(const TermiosTransport&) = delete;
  TermiosTransport& operator=(const TermiosTransport&) = delete;
  Status Open() override;
  void Close() override;
  bool IsOpen() const override { return fd_ >= 0; }
  Result<size_t> Read(uint8_t* buf, size_t size, std::chrono::milliseconds timeout) override;
  Status Write(const uint8_t* buf, size_t size, std::chrono::milliseconds timeout) override;
  Status Flush() override;
  std::string Describe() const override;
  std::string OpenedPath() const override { return fd_ >= 0 ? opened_path_ : ""; }

 private:
  SerialSettings settings_;
  int fd_ = -1;
  std::string opened_path_;
};

class LibSerialPortTransport final : public ByteTransport {
 public:
  explicit LibSerialPortTransport(SerialSettings settings);
  ~LibSerialPortTransport() override;
  LibSerialPortTransport(const LibSerialPortTransport&) = delete;
  LibSerialPortTransport& operator=(const LibSerialPortTransport&) = delete;
  Status Open() override;
  void Close() override;
  bool IsOpen() const override { return port_ != nullptr; }
  Result<size_t> Read(uint8_t* buf, size_t size, std::chrono::milliseconds timeout) override;
  Status Write(const uint8_t* buf, size_t size, std::chrono::milliseconds timeout) override;
  Status Flush() override;
  std::string Describe() const override;
  std::string OpenedPath() const override { return port_ ? opened_path_ : ""; }

 private:
  SerialSettings settings_;
  struct sp_port* port_ = nullptr;
  int fd_ = -1;
  std::string opened_path_;
};

// USB discovery. Spec syntax: "usb:VID:PID" or "usb:VID:PID:SERIAL", VID/PID in hex
// (e.g. "usb:0403:6001:A50285BI").
struct UsbMatch {
  uint16_t vid = 0;
  uint16_t pid = 0;
  std::string serial;  // empty: any (then exactly one port must match)
  std::string ToString() const;
};
bool IsUsbSpec(const std::string& device);
Result<UsbMatch> ParseUsbMatch(const std::string& spec);

struct PortInfo {
  std::string path;
  std::string description;
  bool usb = false;
  uint16_t vid = 0, pid = 0;
  std::string serial;
};
// All ports libserialport sees (sp_list_ports); an error value if listing fails.
Result<std::vector<PortInfo>> ListPorts();
// The one port matching `match`; kNotConnected naming the USB ports seen if none
// matches, kInvalidArgument if several match and no serial number was given.
Result<std::string> FindUsbPort(const UsbMatch& match);

enum class TransportKind { kAuto, kTermios, kLibSerialPort };
// auto: libserialport for a usb: match, termios for a path.
std::unique_ptr<ByteTransport> MakeTransport(TransportKind kind, const SerialSettings& settings);

// A `serial:` mapping {device (required), transport: auto|termios|libserialport,
// baud, parity: N|E|O, data_bits, stop_bits}. Throws config::ConfigError.
void SerialFromYaml(const config::Section& section, SerialSettings& out, TransportKind& kind,
                    int default_baud = 115200);

}  // namespace standcal::drivers
