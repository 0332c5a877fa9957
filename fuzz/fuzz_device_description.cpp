// libFuzzer target: the device description loaders (docs/protocols.md §4, §5).
//
// Random YAML text goes through config::Section::LoadString and then both
// loaders: BlockFormat::FromYaml (a block stream description) and
// CommandSet::FromYaml (a turntable command set). config::ConfigError is the
// only exception a loader may throw, and it must name the file; anything
// else aborts. A description that loads must pass its own Validate(), and
// using it must be safe:
//  - a block format: Describe(); when EncodeProblem() is empty, three
//    written samples parse back; for a binary format exactly three intact
//    frames with no garbage (a binary description that cannot read its own
//    frames is a validation gap); for any format every byte is accounted for;
//  - a command set: every operation's command formats (or refuses a value)
//    and its reply template reads its own formatted text without crashing.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "fuzz_check.hpp"
#include "standcal/config/section.hpp"
#include "standcal/drivers/block_format.hpp"
#include "standcal/drivers/command_set.hpp"
#include "standcal/drivers/sample_encoder.hpp"
#include "standcal/drivers/stream_parser.hpp"

using standcal::config::ConfigError;
using standcal::config::Section;
using namespace standcal::drivers;

namespace {

using fuzzcheck::Guarded;

void UseBlockFormat(const BlockFormat& f) {
  CHECK(f.Validate().ok());
  CHECK(!f.Describe().empty());
  CHECK(f.MaxFrameBytes() >= 1 && f.MaxFrameBytes() <= 4096 + 4);
  if (!EncodeProblem(f).empty()) return;
  const SampleEncoder e(f);
  std::vector<uint8_t> bytes;
  if (f.encoding == BlockFormat::Encoding::kLines) bytes.assign(f.terminator.begin(), f.terminator.end());
  for (uint64_t k = 0; k < 3; ++k) {
    SampleValues v;
    v.counter = k;
    v.counts = {1000.0 * static_cast<double>(k) - 5, -12.25, 98.0};
    v.temperature_c = 24.5;
    v.status = f.validity.value;
    e.Encode(v, bytes);
  }
  StreamParser p(f);
  std::vector<StreamSample> out;
  p.Feed(bytes.data(), bytes.size(), out);
  const ParserStats& s = p.stats();
  CHECK(bytes.size() == s.bytes_framed + s.garbage_bytes + p.Buffered());
  CHECK(out.size() == s.frames_ok);
  if (f.encoding == BlockFormat::Encoding::kBinary) {
    CHECK(out.size() == 3);
    CHECK(s.garbage_bytes == 0 && s.frames_bad_crc == 0 && p.Buffered() == 0);
    if (f.HasCounter()) CHECK(out[2].counter - out[0].counter == 2);
  }
}

void UseCommandSet(const CommandSet& c) {
  CHECK(c.Validate().ok());
  CHECK(!c.Describe().empty());
  TemplateValues v;
  v.Set(TemplateValue::kAddress, c.address ? static_cast<double>(*c.address) : 1.0);
  v.Set(TemplateValue::kAlpha, 12.5);
  v.Set(TemplateValue::kBeta, 359.75);
  v.Set(TemplateValue::kStatus, 5);
  v.Set(TemplateValue::kFaultCode, 2);
  v.Set(TemplateValue::kCode, 3);
  v.text = "text";
  for (const CommandOperation& op : c.ops) {
    if (!op.present) continue;
    for (const CommandExchange& e : op.exchanges) {
      std::vector<const CommandTemplate*> templates{&e.send};
      for (const CommandTemplate& r : e.reply) templates.push_back(&r);
      for (const CommandTemplate* t : templates) {
        auto text = t->Format(v);
        if (!text.ok()) continue;
        TemplateValues back;
        std::string why;
        (void)t->Match(*text, back, &why);
        for (size_t i = 0; i < kTemplateValues; ++i)
          if (back.has[i]) CHECK(std::isfinite(back.number[i]));
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<Section> roots;
  Guarded("LoadString", [&] { roots.push_back(Section::LoadString(text, "fuzz.yaml")); });
  if (roots.empty()) return 0;
  const Section& root = roots.front();
  if (!root.IsDefined() || !root.node().IsMap()) return 0;
  // The key that says which loader the file is for also picks the loader
  // here (both run when it is absent), as LoadDescriptionFile would.
  const std::string kind = root.Has("kind") && root.node()["kind"].IsScalar() ? root.node()["kind"].Scalar() : "";
  if (kind != "turntable-command-set") Guarded("BlockFormat", [&] { UseBlockFormat(BlockFormat::FromYaml(root)); });
  if (kind != "block-stream") Guarded("CommandSet", [&] { UseCommandSet(CommandSet::FromYaml(root)); });
  return 0;
}
