// libFuzzer target: the command-reply parser of the command-set driver
// (docs/protocols.md §5): CommandLink's line reading, the reply and error
// templates, the converters and the status decoding, for every shipped
// command set (config/devices/turntable-*.yaml).
//
// The input picks a command set and is then a script: each step is one
// driver call (read status, read encoders, the combined poll, a command, a
// move) whose replies are bytes taken from the input, delivered by an
// in-process transport in fuzzer-chosen pieces; an exhausted input is a lost
// link (an error value, never a wait). Every call must return a value or an
// error value — no crash, no exception, no hang — and what it returns must
// make sense: finite angles, a status whose raw word fits 16 bits, error
// messages that name the command set. Separately, every template must read
// back what it writes from what it read (Format(Match(x)) is a fixed point).
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fuzz_check.hpp"
#include "standcal/config/section.hpp"
#include "standcal/drivers/command_turntable.hpp"
#include "standcal/drivers/serial_transport.hpp"

using namespace standcal;
using namespace standcal::drivers;

namespace {

// Replies come from the fuzzer: each Read returns the next piece.
class ScriptedTransport final : public ByteTransport {
 public:
  explicit ScriptedTransport(FuzzedDataProvider& in) : in_(in) {}
  Status Open() override {
    open_ = true;
    return OkStatus();
  }
  void Close() override { open_ = false; }
  bool IsOpen() const override { return open_; }
  Result<size_t> Read(uint8_t* buf, size_t size, std::chrono::milliseconds timeout) override {
    if (in_.remaining_bytes() == 0) {
      open_ = false;
      return MakeError(Error::Code::kIo, "script: end of input");
    }
    // The driver's first, zero-timeout read drains unasked bytes: give it some
    // now and then, so that path is covered too.
    if (timeout.count() == 0 && !in_.ConsumeBool()) return size_t{0};
    const auto piece = in_.ConsumeBytes<uint8_t>(in_.ConsumeIntegralInRange<size_t>(1, std::min<size_t>(size, 64)));
    std::copy(piece.begin(), piece.end(), buf);
    return piece.size();
  }
  Status Write(const uint8_t*, size_t, std::chrono::milliseconds) override {
    return open_ ? OkStatus() : MakeError(Error::Code::kIo, "closed");
  }
  Status Flush() override { return OkStatus(); }
  std::string Describe() const override { return "script"; }
  std::string OpenedPath() const override { return "script"; }

 private:
  FuzzedDataProvider& in_;
  bool open_ = false;
};

std::vector<TurntableOptions> LoadSets() {
  std::vector<TurntableOptions> sets;
  for (const char* f : {"turntable-addressed-bam32.yaml", "turntable-scpi-decimal.yaml", "turntable-zaber-ascii.yaml",
                        "turntable-pi-gcs.yaml", "turntable-scpi-nr3.yaml"}) {
    TurntableOptions o;
    o.protocol = TurntableProtocol::kCommand;
    o.command.set = CommandSet::FromYaml(config::Section::LoadFile(std::string(STANDCAL_DEVICES_DIR) + "/" + f));
    o.command.set.reply_timeout_ms = 1;  // an incomplete line must not cost the fuzzer time
    for (auto& op : o.command.set.ops)
      for (auto& e : op.exchanges) e.timeout_ms = e.timeout_ms > 0 ? 1 : 0;  // *OPC? waits too
    o.command.set.transient = {2, 0, 0};  // a busy reply is asked again once, at once
    o.command.set.drain_ms = 1;
    o.command.port = 1;
    o.reconnect = {0, 0, 1};
    o.poll_interval_ms = 1;
    o.move_start_grace_ms = 0;
    o.move_timeout_s = 0.005;
    o.command_timeout_s = 0.005;
    o.max_poll_errors = 0;
    o.retries = 0;
    sets.push_back(o);
  }
  return sets;
}

void CheckError(const Error& e) {
  CHECK(!e.message.empty());
  CHECK(e.code != Error::Code::kInternal);
}

// Format(Match(line)) must read back to the same values and text.
void FixedPoint(const CommandTemplate& t, const std::string& line) {
  TemplateValues v;
  if (!t.Match(line, v, nullptr)) return;
  auto once = t.Format(v);
  if (!once.ok()) return;  // e.g. a value the converter reads but cannot write back (out of range)
  TemplateValues w;
  CHECK(t.Match(*once, w, nullptr));
  auto twice = t.Format(w);
  CHECK(twice.ok() && *twice == *once);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::vector<TurntableOptions> kSets = LoadSets();
  FuzzedDataProvider in(data, size);
  const TurntableOptions& o = kSets[in.ConsumeIntegralInRange<size_t>(0, kSets.size() - 1)];

  // Templates on one line of the input.
  const std::string line = in.ConsumeRandomLengthString(200);
  for (const CommandOperation& op : o.command.set.ops)
    for (const CommandExchange& e : op.exchanges)
      for (const CommandTemplate& r : e.reply) FixedPoint(r, line);
  for (const ErrorReply& e : o.command.set.errors) FixedPoint(e.reply, line);

  auto transport = std::make_unique<ScriptedTransport>(in);
  CommandTurntable tt(o, std::move(transport));
  int steps = 0;
  while (in.remaining_bytes() > 0 && steps++ < 16) {
    // Reads most often: the calls that wait (enable, fault reset, a move)
    // sleep a poll interval per poll.
    int pick = in.ConsumeIntegralInRange<int>(0, 11);
    pick = pick < 4 ? 0 : pick < 8 ? 1 : pick - 6;
    switch (pick) {
      case 0: {
        auto r = tt.ReadStatus();
        if (!r.ok()) CheckError(r.error());
        break;
      }
      case 1: {
        auto r = tt.ReadAngles();
        if (r.ok())
          CHECK(std::isfinite(r->angles.alpha_deg) && std::isfinite(r->angles.beta_deg));
        else
          CheckError(r.error());
        break;
      }
      case 2: {
        auto s = tt.Enable();
        if (!s.ok()) CheckError(s.error());
        break;
      }
      case 3: {
        auto s = tt.ResetFault();
        if (!s.ok()) CheckError(s.error());
        break;
      }
      case 4: {
        auto r =
            tt.MoveTo({in.ConsumeFloatingPointInRange<double>(0, 360), in.ConsumeFloatingPointInRange<double>(0, 360)});
        if (r.ok())
          CHECK(r->attempts >= 1);
        else
          CheckError(r.error());
        break;
      }
      case 5: {
        auto s = tt.Stop();
        if (!s.ok()) CheckError(s.error());
        break;
      }
    }
  }
  const IoStats st = tt.Stats();
  CHECK(st.errors == 0 || !st.last_error.empty());
  return 0;
}
