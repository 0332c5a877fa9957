#pragma once
// TcpTransport: a byte stream over a TCP connection (a controller's Ethernet
// port, a serial device server, the simulator's command-set endpoint), behind
// the same ByteTransport interface as the serial lines.
#include <string>

#include "standcal/drivers/serial_transport.hpp"

namespace standcal::drivers {

class TcpTransport final : public ByteTransport {
 public:
  TcpTransport(std::string host, int port, std::chrono::milliseconds connect_timeout);
  ~TcpTransport() override;
  TcpTransport(const TcpTransport&) = delete;
  TcpTransport& operator=(const TcpTransport&) = delete;
  // Resolves the host and connects within connect_timeout (kNotConnected
  // when refused or unreachable, kTimeout when it takes longer).
  Status Open() override;
  void Close() override;
  bool IsOpen() const override { return fd_ >= 0; }
  // The peer closing the connection is kIo (and the transport closes itself).
  Result<size_t> Read(uint8_t* buf, size_t size, std::chrono::milliseconds timeout) override;
  Status Write(const uint8_t* buf, size_t size, std::chrono::milliseconds timeout) override;
  // Discards whatever has arrived and not been read.
  Status Flush() override;
  std::string Describe() const override { return "tcp " + host_ + ":" + std::to_string(port_); }
  std::string OpenedPath() const override { return fd_ >= 0 ? host_ + ":" + std::to_string(port_) : ""; }

 private:
  std::string host_;
  int port_;
  std::chrono::milliseconds connect_timeout_;
  int fd_ = -1;
};

}  // namespace standcal::drivers
