#pragma once
// A turntable command-set description (`turntable.command.description`,
// docs/protocols.md §5): the short ASCII commands and replies of a vendor's
// controller, written as templates with format converters, in the manner of
// an EPICS StreamDevice protocol file (terminators, reply timeout, one
// command/reply pair per operation, error replies). Pure data, loaded and
// checked at start-up.
#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "standcal/drivers/command_template.hpp"
#include "standcal/drivers/status_bits.hpp"
#include "standcal/drivers/value_converter.hpp"

namespace standcal::config {
class Section;
}

namespace standcal::drivers {

enum class CommandOp {
  kEnable,
  kDisable,
  kMove,
  kStop,
  kReadEncoders,
  kReadStatus,
  kReadState,  // optional: status and both encoders in one request
  kFaultReset,
  kEstopReset,
  kHome,
};
inline constexpr size_t kCommandOps = 10;
const char* ToString(CommandOp op);  // "enable", "move", "read_encoders", ...

struct CommandOperation {
  bool present = false;
  CommandTemplate send;
  CommandTemplate reply;
};

// A reply that means "refused": a NAK, an error code. `codes` names codes
// read with {code}.
struct ErrorReply {
  CommandTemplate reply;
  std::string text = "error reply";
  std::map<long, std::string> codes;
};

struct CommandSet {
  std::string name;
  std::string source = "inline";  // the file it came from
  std::string send_terminator = "\r\n";
  std::string reply_terminator = "\r\n";
  int reply_timeout_ms = 500;    // per request
  int retries = 1;               // re-sends of a request that got no reply or a garbled one
  size_t max_reply_bytes = 256;  // a longer reply is a protocol error
  int drain_ms = 20;             // after a lost or garbled reply (serial): discard input until quiet this long
  std::optional<long> address;   // the description's default value of {address}
  std::map<std::string, ValueConverter> converters;
  StatusBits status_bits;                   // a status word's bits (a tokens status maps flags by name)
  std::map<long, std::string> fault_codes;  // texts of {fault_code}
  std::array<CommandOperation, kCommandOps> ops{};
  std::vector<ErrorReply> errors;

  const CommandOperation& op(CommandOp o) const { return ops[static_cast<size_t>(o)]; }
  bool Has(CommandOp o) const { return op(o).present; }
  bool UsesAddress() const;
  // The converter the move command writes angles with.
  const ValueConverter* TargetConverter() const;
  // The status flags the status reply can show.
  bool StatusHasFlag(const std::string& flag) const;
  // "" or the first problem: a missing operation, a template missing a
  // needed value, a converter that cannot hold [0, 360] degrees, ...
  std::string Validate() const;
  std::string Describe() const;  // "name (file): 9 operations, reply timeout 500 ms, ..."

  // A description mapping (a file's top level or an inline mapping).
  // Throws config::ConfigError naming file, key and what is allowed.
  static CommandSet FromYaml(const config::Section& section);
  // `parent.key`: a path to a description file (kind: turntable-command-set,
  // relative to the config file's folder) or an inline mapping.
  static CommandSet FromConfig(const config::Section& parent, const std::string& key);
};

}  // namespace standcal::drivers
