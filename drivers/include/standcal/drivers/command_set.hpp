#pragma once
// A turntable command-set description (`turntable.command.description`,
// docs/protocols.md §5): the ASCII commands and replies of a vendor's
// controller, written as templates with format converters, in the manner of
// an EPICS StreamDevice protocol file. An operation (move, read_status, ...)
// is a sequence of exchanges: a command and its reply lines, or a command
// with no reply (a SCPI set command); an exchange may be written once for
// both axes (`each_axis`). Status flags are expressions over named bits of
// the status words the replies read; error replies and an error queue
// (SCPI `SYST:ERR?`) are classified transient, refused or fatal. Pure data,
// loaded and checked at start-up.
#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "standcal/common/result.hpp"
#include "standcal/drivers/command_template.hpp"
#include "standcal/drivers/status_bits.hpp"
#include "standcal/drivers/status_expression.hpp"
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
  kReadState,  // optional: status and both encoders in one operation
  kFaultReset,
  kEstopReset,
  kHome,
};
inline constexpr size_t kCommandOps = 10;
const char* ToString(CommandOp op);  // "enable", "move", "read_encoders", ...

// What an error from the controller means (errors[].class, error_queue.class,
// per code): asked again after a back-off, the operation failed with the
// controller's text, the run stops; or no error at all (e.g. PI GCS's
// "controller was stopped by command" after a stop).
enum class ErrorClass { kTransient, kRefused, kFatal, kIgnore };
const char* ToString(ErrorClass c);  // "transient", "refused", "fatal", "ignore"

// A code's text and, when it differs from its error's, its class.
struct ErrorCodeInfo {
  std::string text;
  std::optional<ErrorClass> error_class;
};

// One exchange of an operation, after `each_axis` expansion.
struct CommandExchange {
  CommandTemplate send;
  std::vector<CommandTemplate> reply;  // the reply's lines, in order; empty for a silent command
  bool silent = false;                 // no reply: silence is success, and it is never re-sent blindly
  bool terminate = true;               // false: sent without the send terminator (a single-character command)
  bool await_motion = false;           // the reply comes when the axes have stopped (SCPI *OPC? after a move)
  bool check_errors = false;           // the error queue is read after it
  int timeout_ms = 0;                  // its reply timeout; 0: the description's reply_timeout_ms
  int axis = -1;                       // each_axis: 0 alpha, 1 beta; -1 for both
  std::string key;                     // where it is written: "operations.move[2]"

  std::string Where() const;  // the key, with the axis of an each_axis exchange: "operations.move[2] (beta)"
  bool Sends(TemplateValue v) const { return send.Uses(v); }
  bool Reads(TemplateValue v) const;
  const ValueConverter* ReadConverterOf(TemplateValue v) const;
};

struct CommandOperation {
  bool present = false;
  std::vector<CommandExchange> exchanges;

  bool Sends(TemplateValue v) const;
  bool Reads(TemplateValue v) const;
  const ValueConverter* SendConverterOf(TemplateValue v) const;
  const ValueConverter* ReadConverterOf(TemplateValue v) const;
  // The status words its replies read, with their converters.
  std::map<std::string, const ValueConverter*> WordsRead() const;
  bool AwaitsMotion() const;
};

// A reply that means "error": a NAK, `ER nn TEXT`. `codes` names codes read
// with {code}; `error_class` is the class of every code not listed with its own.
struct ErrorReply {
  CommandTemplate reply;
  std::string text = "error reply";
  ErrorClass error_class = ErrorClass::kRefused;
  std::map<long, ErrorCodeInfo> codes;
  std::string key;  // "errors[1]"
  ErrorClass ClassOf(std::optional<long> code) const;
  std::string TextOf(std::optional<long> code) const;  // "NAK code 3 (refused)"
};

// Errors not answered inline but read with a query after the exchanges
// that set check_errors (SCPI SYST:ERR?, PI GCS ERR?), until it answers
// the code that means "no error".
struct ErrorQueue {
  bool present = false;
  CommandTemplate send;
  CommandTemplate reply;
  long empty_code = 0;  // the "no error" code
  std::string text = "error queue";
  ErrorClass error_class = ErrorClass::kRefused;
  std::map<long, ErrorCodeInfo> codes;
  int max_reads = 16;  // queue entries read per check
  ErrorClass ClassOf(long code) const;
  std::string TextOf(long code) const;
};

// The back-off for transient errors: the exchange is sent again after
// initial_ms, doubling up to max_ms, `attempts` times in all.
struct TransientRetry {
  int attempts = 4;
  int initial_ms = 100;
  int max_ms = 1000;
};

struct CommandSet {
  std::string name;
  std::string source = "inline";  // the file it came from
  std::string send_terminator = "\r\n";
  std::string reply_terminator = "\r\n";
  int reply_timeout_ms = 500;       // per request
  int retries = 1;                  // re-sends of a request that got no reply or a garbled one
  size_t max_reply_bytes = 256;     // a longer reply is a protocol error
  int drain_ms = 20;                // after a lost or garbled reply (serial): discard input until quiet this long
  std::optional<long> address;      // the description's default value of {address}
  std::array<std::string, 2> axes;  // the value of {axis} for alpha and beta (each_axis exchanges)
  std::map<std::string, ValueConverter> converters;
  StatusBits status_bits;                   // a status word's bits (a tokens status maps flags by name)
  std::map<std::string, StatusAtom> bits;   // named bits (`bits:`)
  StatusFlagExpressions status_flags;       // `status_flags:`; when any is set, status_bits is not used
  std::map<long, std::string> fault_codes;  // texts of {fault_code}
  std::array<CommandOperation, kCommandOps> ops{};
  std::vector<ErrorReply> errors;
  ErrorQueue error_queue;
  TransientRetry transient;

  const CommandOperation& op(CommandOp o) const { return ops[static_cast<size_t>(o)]; }
  bool Has(CommandOp o) const { return op(o).present; }
  bool UsesAddress() const;
  bool HasStatusFlags() const;  // status_flags: rather than status_bits / tokens
  // The converter the move command writes angles with.
  const ValueConverter* TargetConverter() const;
  // The status flags the status reply can show.
  bool StatusHasFlag(const std::string& flag) const;
  // Ok, or the first problem: a missing operation, a template missing a
  // needed value, a converter that cannot hold [0, 360] degrees, ...
  [[nodiscard]] Status Validate() const;
  std::string Describe() const;  // "name (file): 9 operations, reply timeout 500 ms, ..."

  // A description mapping (a file's top level or an inline mapping).
  // Throws config::ConfigError naming file, key and what is allowed.
  static CommandSet FromYaml(const config::Section& section);
  // `parent.key`: a path to a description file (kind: turntable-command-set,
  // relative to the config file's folder) or an inline mapping.
  static CommandSet FromConfig(const config::Section& parent, const std::string& key);
};

}  // namespace standcal::drivers
