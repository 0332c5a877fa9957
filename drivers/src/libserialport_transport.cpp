#include <fcntl.h>
#include <libserialport.h>
#include <termios.h>

#include <fmt/format.h>
#include <cctype>
#include <cerrno>
#include <charconv>

#include "port_lock.hpp"
#include "serial_common.hpp"
#include "standcal/drivers/serial_transport.hpp"

namespace standcal::drivers {

namespace {
std::string SpError(const std::string& what, sp_return rc) {
  std::string msg = what + ": ";
  if (rc == SP_ERR_FAIL) {
    char* m = sp_last_error_message();
    msg += m ? m : "failed";
    if (m) sp_free_error_message(m);
  } else if (rc == SP_ERR_ARG) {
    msg += "invalid argument (not a serial port libserialport can handle?)";
  } else if (rc == SP_ERR_MEM) {
    msg += "out of memory";
  } else if (rc == SP_ERR_SUPP) {
    msg += "not supported by this port";
  } else {
    msg += "error " + std::to_string(static_cast<int>(rc));
  }
  return msg;
}
std::string Hex4(uint16_t v) { return fmt::format("{:04x}", v); }
bool ParseHex16(const std::string& s, uint16_t& out) {
  if (s.empty() || s.size() > 4) return false;
  unsigned v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v, 16);
  if (ec != std::errc() || p != s.data() + s.size()) return false;
  out = static_cast<uint16_t>(v);
  return true;
}
}  // namespace

std::string UsbMatch::ToString() const {
  return "usb:" + Hex4(vid) + ":" + Hex4(pid) + (serial.empty() ? "" : ":" + serial);
}

bool IsUsbSpec(const std::string& device) { return device.rfind("usb:", 0) == 0; }

Result<UsbMatch> ParseUsbMatch(const std::string& spec) {
  auto bad = [&] {
    return MakeError(Error::Code::kInvalidArgument,
                     "'" + spec +
                         "' is not a USB match; expected usb:VID:PID or usb:VID:PID:SERIAL "
                         "with VID/PID as 4 hex digits, e.g. usb:0403:6001:A50285BI");
  };
  if (!IsUsbSpec(spec)) return bad();
  std::string rest = spec.substr(4);
  auto c1 = rest.find(':');
  if (c1 == std::string::npos) return bad();
  auto c2 = rest.find(':', c1 + 1);
  UsbMatch m;
  if (!ParseHex16(rest.substr(0, c1), m.vid)) return bad();
  if (!ParseHex16(rest.substr(c1 + 1, c2 == std::string::npos ? std::string::npos : c2 - c1 - 1), m.pid)) return bad();
  if (c2 != std::string::npos) {
    m.serial = rest.substr(c2 + 1);
    if (m.serial.empty()) return bad();
  }
  return m;
}

Result<std::vector<PortInfo>> ListPorts() {
  sp_port** list = nullptr;
  sp_return rc = sp_list_ports(&list);
  if (rc != SP_OK) return MakeError(Error::Code::kIo, SpError("listing serial ports", rc));
  std::vector<PortInfo> out;
  for (int i = 0; list[i]; ++i) {
    PortInfo info;
    const char* name = sp_get_port_name(list[i]);
    info.path = name ? name : "";
    const char* desc = sp_get_port_description(list[i]);
    info.description = desc ? desc : "";
    if (sp_get_port_transport(list[i]) == SP_TRANSPORT_USB) {
      int vid = 0, pid = 0;
      if (sp_get_port_usb_vid_pid(list[i], &vid, &pid) == SP_OK) {
        info.usb = true;
        info.vid = static_cast<uint16_t>(vid);
        info.pid = static_cast<uint16_t>(pid);
        const char* serial = sp_get_port_usb_serial(list[i]);
        info.serial = serial ? serial : "";
      }
    }
    out.push_back(std::move(info));
  }
  sp_free_port_list(list);
  return out;
}

Result<std::string> FindUsbPort(const UsbMatch& match) {
  auto ports = ListPorts();
  if (!ports.ok()) return ports.error();
  std::vector<const PortInfo*> hits;
  std::string seen;
  for (const auto& p : *ports) {
    if (!p.usb) continue;
    seen += (seen.empty() ? "" : ", ") + p.path + " (usb:" + Hex4(p.vid) + ":" + Hex4(p.pid) +
            (p.serial.empty() ? "" : ":" + p.serial) + ")";
    if (p.vid == match.vid && p.pid == match.pid && (match.serial.empty() || p.serial == match.serial))
      hits.push_back(&p);
  }
  if (hits.empty())
    return MakeError(Error::Code::kNotConnected, "no serial port matches " + match.ToString() +
                                                     "; USB serial ports present: " + (seen.empty() ? "none" : seen));
  if (hits.size() > 1) {
    std::string list;
    for (auto* h : hits) list += (list.empty() ? "" : ", ") + h->path + " serial '" + h->serial + "'";
    return MakeError(Error::Code::kInvalidArgument, "several ports match " + match.ToString() + " (" + list +
                                                        "); add the serial number: usb:VID:PID:SERIAL");
  }
  return hits.front()->path;
}

LibSerialPortTransport::LibSerialPortTransport(SerialSettings settings) : settings_(std::move(settings)) {}
LibSerialPortTransport::~LibSerialPortTransport() { Close(); }

std::string LibSerialPortTransport::Describe() const {
  std::string s = "serial " + settings_.device;
  if (port_ && opened_path_ != settings_.device) s += " (" + opened_path_ + ")";
  return s + " " + settings_.Framing() + " (libserialport)";
}

Status LibSerialPortTransport::Open() {
  Close();
  if (Status v = settings_.Validate(); !v) return v.error();
  std::string path = settings_.device;
  if (IsUsbSpec(path)) {
    auto m = ParseUsbMatch(path);
    if (!m.ok()) return m.error();
    auto found = FindUsbPort(*m);  // resolved on every Open: survives ttyUSBn renumbering
    if (!found.ok()) return found.error();
    path = *found;
  }
  sp_port* port = nullptr;
  sp_return rc = sp_get_port_by_name(path.c_str(), &port);
  if (rc != SP_OK)
    return MakeError(Error::Code::kNotConnected,
                     SpError("libserialport: no port " + path, rc) +
                         " (libserialport 0.1.1 cannot use pseudo-terminals; use transport: termios for those)");
  rc = sp_open(port, SP_MODE_READ_WRITE);
  if (rc != SP_OK) {
    const int open_errno = errno;
    sp_free_port(port);
    if (open_errno == EBUSY) return detail::PortBusyError(path);
    return MakeError(Error::Code::kNotConnected, SpError("libserialport: cannot open " + path +
                                                             " (note: libserialport cannot open pseudo-terminals; use "
                                                             "transport: termios for those)",
                                                         rc));
  }
  const sp_parity parity = settings_.parity == 'E'   ? SP_PARITY_EVEN
                           : settings_.parity == 'O' ? SP_PARITY_ODD
                                                     : SP_PARITY_NONE;
  if ((rc = sp_set_baudrate(port, settings_.baud)) != SP_OK || (rc = sp_set_bits(port, settings_.data_bits)) != SP_OK ||
      (rc = sp_set_parity(port, parity)) != SP_OK || (rc = sp_set_stopbits(port, settings_.stop_bits)) != SP_OK ||
      (rc = sp_set_flowcontrol(port, SP_FLOWCONTROL_NONE)) != SP_OK) {
    auto e = MakeError(Error::Code::kIo, SpError("libserialport: configuring " + path + " " + settings_.Framing(), rc));
    sp_close(port);
    sp_free_port(port);
    return e;
  }
  int fd = -1;
  if ((rc = sp_get_port_handle(port, &fd)) != SP_OK || fd < 0) {
    sp_close(port);
    sp_free_port(port);
    return MakeError(Error::Code::kIo, SpError("libserialport: no handle for " + path, rc));
  }
  if (Status locked = detail::LockPort(fd, path); !locked.ok()) {
    sp_close(port);
    sp_free_port(port);
    return locked;
  }
  ::fcntl(fd, F_SETFD, FD_CLOEXEC);  // a child (standsim) must not inherit the port and its lock
  // Our reads/writes poll(); make sure the descriptor never blocks.
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
  sp_flush(port, SP_BUF_INPUT);
  port_ = port;
  fd_ = fd;
  opened_path_ = path;
  return OkStatus();
}

void LibSerialPortTransport::Close() {
  if (port_) {
    detail::UnlockPort(fd_);
    sp_close(port_);
    sp_free_port(port_);
  }
  port_ = nullptr;
  fd_ = -1;
}

Result<size_t> LibSerialPortTransport::Read(uint8_t* buf, size_t size, std::chrono::milliseconds timeout) {
  if (!port_) return MakeError(Error::Code::kNotConnected, settings_.device + " is not open");
  // sp_open leaves the descriptor non-blocking; poll it ourselves so a hang-up is seen.
  auto r = detail::PollRead(fd_, buf, size, timeout, opened_path_);
  if (!r.ok()) Close();
  return r;
}

Status LibSerialPortTransport::Write(const uint8_t* buf, size_t size, std::chrono::milliseconds timeout) {
  if (!port_) return MakeError(Error::Code::kNotConnected, settings_.device + " is not open");
  auto r = detail::PollWrite(fd_, buf, size, timeout, opened_path_);
  if (!r.ok() && r.error().code == Error::Code::kIo) Close();
  return r;
}

Status LibSerialPortTransport::Flush() {
  if (!port_) return MakeError(Error::Code::kNotConnected, settings_.device + " is not open");
  sp_return rc = sp_flush(port_, SP_BUF_INPUT);
  if (rc != SP_OK) return MakeError(Error::Code::kIo, SpError("flush " + opened_path_, rc));
  return OkStatus();
}

std::unique_ptr<ByteTransport> MakeTransport(TransportKind kind, const SerialSettings& settings) {
  if (kind == TransportKind::kAuto)
    kind = IsUsbSpec(settings.device) ? TransportKind::kLibSerialPort : TransportKind::kTermios;
  if (kind == TransportKind::kLibSerialPort) return std::make_unique<LibSerialPortTransport>(settings);
  return std::make_unique<TermiosTransport>(settings);
}

}  // namespace standcal::drivers
