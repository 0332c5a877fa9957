#include "standcal/config/section.hpp"
#include "standcal/drivers/serial_transport.hpp"

namespace standcal::drivers {

void SerialFromYaml(const config::Section& ser, SerialSettings& out, TransportKind& kind, int default_baud) {
  ser.RejectUnknownKeys({"device", "transport", "baud", "parity", "data_bits", "stop_bits"});
  out.device = ser.String("device");
  if (out.device.empty())
    ser.Fail("device", "must not be empty: a tty path (e.g. /dev/ttyUSB0) or usb:VID:PID[:SERIAL]");
  if (IsUsbSpec(out.device) && !ParseUsbMatch(out.device).ok())
    ser.Fail("device", ParseUsbMatch(out.device).error().message);
  const std::string t = ser.Choice("transport", {"auto", "termios", "libserialport"}, "auto");
  kind = t == "termios"         ? TransportKind::kTermios
         : t == "libserialport" ? TransportKind::kLibSerialPort
                                : TransportKind::kAuto;
  out.baud = static_cast<int>(ser.Integer("baud", default_baud, 50, 4000000));
  if (Status v = SerialSettings{"x", out.baud}.Validate(); !v) ser.Fail("baud", v.error().message);
  out.parity = ser.Choice("parity", {"N", "E", "O"}, "N")[0];
  out.data_bits = static_cast<int>(ser.Integer("data_bits", 8, 5, 8));
  out.stop_bits = static_cast<int>(ser.Integer("stop_bits", 1, 1, 2));
}

}  // namespace standcal::drivers
