#include "standcal/drivers/sample_encoder.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace standcal::drivers {

namespace {
size_t EncodedSize(const BlockFormat& f) { return f.length.present ? f.min_size : f.size; }
std::string Number(double v, int decimals, bool plus) {
  return plus ? fmt::format("{:+.{}f}", v, decimals) : fmt::format("{:.{}f}", v, decimals);
}
}  // namespace

void EncodeUnsigned(uint64_t v, size_t bytes, ByteOrder order, uint8_t* p) {
  for (size_t i = 0; i < bytes; ++i) {
    const auto b = static_cast<uint8_t>(v >> (8 * i));
    p[order == ByteOrder::kLittle ? i : bytes - 1 - i] = b;
  }
}

void EncodeField(double raw, FieldType type, ByteOrder order, uint8_t* p) {
  double lo, hi;
  FieldRange(type, lo, hi);
  if (!std::isfinite(raw)) raw = 0;
  if (type == FieldType::kFloat32) {
    const float f = static_cast<float>(std::clamp(raw, lo, hi));
    uint32_t bits;
    std::memcpy(&bits, &f, sizeof bits);
    EncodeUnsigned(bits, 4, order, p);
    return;
  }
  if (type == FieldType::kFloat64) {
    uint64_t bits;
    std::memcpy(&bits, &raw, sizeof bits);
    EncodeUnsigned(bits, 8, order, p);
    return;
  }
  const double v = std::clamp(std::round(raw), lo, hi);
  const auto i = static_cast<int64_t>(v);
  EncodeUnsigned(static_cast<uint64_t>(i), FieldBytes(type), order, p);
}

std::string EncodeProblem(const BlockFormat& f) {
  if (f.encoding == BlockFormat::Encoding::kLines)
    return f.regex.empty() ? "" : "a line format given by a regex cannot be written (use a delimiter)";
  if (f.length.present) {
    const long n = static_cast<long>(f.min_size) - f.length.adds;
    if (n < 0 || n % f.length.unit != 0)
      return "length.min " + std::to_string(f.min_size) + " is not length * unit + adds for any length";
  }
  return "";
}

SampleEncoder::SampleEncoder(BlockFormat format)
    : f_(std::move(format)),
      checksum_(f_.encoding == BlockFormat::Encoding::kBinary ? f_.checksum.spec : f_.line_checksum.spec) {}

void SampleEncoder::Encode(const SampleValues& v, std::vector<uint8_t>& out) const {
  const uint64_t mask = f_.counter_bits >= 64 ? ~uint64_t{0}
                        : f_.counter_bits > 0 ? (uint64_t{1} << f_.counter_bits) - 1
                                              : 0;
  auto value = [&](size_t i) -> double {
    const FieldSpec& fs = f_.fields[i];
    switch (static_cast<SampleField>(i)) {
      case SampleField::kCounter:
        return static_cast<double>(v.counter & mask);
      case SampleField::kStatus:
        return static_cast<double>(v.status);
      case SampleField::kTemperature:
        return (v.temperature_c - fs.offset_value) / fs.scale;
      default:
        return (v.counts[i] - fs.offset_value) / fs.scale;
    }
  };
  if (f_.encoding == BlockFormat::Encoding::kBinary) {
    const size_t n = EncodedSize(f_);
    const size_t at = out.size();
    out.resize(at + n, 0);
    uint8_t* p = &out[at];
    std::copy(f_.sync.begin(), f_.sync.end(), p);
    if (f_.length.present)
      EncodeUnsigned(static_cast<uint64_t>((static_cast<long>(n) - f_.length.adds) / f_.length.unit),
                     FieldBytes(f_.length.type), f_.length.order, p + f_.length.offset);
    for (size_t i = 0; i < kSampleFields; ++i) {
      const FieldSpec& fs = f_.fields[i];
      if (!fs.present) continue;
      const auto which = static_cast<SampleField>(i);
      if (which == SampleField::kCounter || which == SampleField::kStatus)
        EncodeUnsigned(static_cast<uint64_t>(value(i)), FieldBytes(fs.type), fs.order, p + fs.offset);
      else
        EncodeField(value(i), fs.type, fs.order, p + fs.offset);
    }
    const auto& c = f_.checksum;
    if (c.spec.kind != ChecksumSpec::Kind::kNone) {
      auto pos = [&](long x) { return static_cast<size_t>(x < 0 ? static_cast<long>(n) + x : x); };
      const uint32_t sum = checksum_.Compute(p + pos(c.from), pos(c.to) - pos(c.from));
      EncodeUnsigned(sum, c.spec.Bytes(), c.order, p + pos(c.at));
    }
    return;
  }
  int columns = f_.columns;
  for (const auto& fs : f_.fields)
    if (fs.present) columns = std::max(columns, fs.column);
  std::string line = f_.prefix;
  for (int col = 1; col <= columns; ++col) {
    if (col > 1) line += f_.delimiter;
    std::string text = "0";
    for (size_t i = 0; i < kSampleFields; ++i) {
      if (!f_.fields[i].present || f_.fields[i].column != col) continue;
      const auto which = static_cast<SampleField>(i);
      if (which == SampleField::kCounter || which == SampleField::kStatus)
        text = std::to_string(static_cast<uint64_t>(value(i)));
      else
        text = Number(value(i), f_.decimals, f_.plus_sign);
    }
    line += text;
  }
  const auto& lc = f_.line_checksum;
  if (lc.spec.kind != ChecksumSpec::Kind::kNone) {
    const size_t from = std::min(lc.from, line.size());
    const uint32_t sum = checksum_.Compute(reinterpret_cast<const uint8_t*>(line.data()) + from, line.size() - from);
    line += lc.separator + fmt::format("{:0{}X}", sum, static_cast<int>(2 * lc.spec.Bytes()));
  }
  line += f_.terminator;
  out.insert(out.end(), line.begin(), line.end());
}

void SampleEncoder::Corrupt(uint8_t* frame, size_t size) const {
  if (size == 0) return;
  if (f_.encoding == BlockFormat::Encoding::kBinary) {
    if (f_.checksum.spec.kind != ChecksumSpec::Kind::kNone) {
      const long at = f_.checksum.at < 0 ? static_cast<long>(size) + f_.checksum.at : f_.checksum.at;
      frame[at] ^= 0xFF;  // a stored checksum byte: the frame fails its check
    } else {
      frame[f_.fields[0].offset] ^= 0x01;  // undetectable: the value changes
    }
    return;
  }
  // Lines: the last checksum digit becomes another hex digit; without a
  // checksum a digit of the line changes (undetectable).
  const size_t body = size - f_.terminator.size();
  for (size_t i = body; i-- > 0;) {
    const char c = static_cast<char>(frame[i]);
    if ((c >= '0' && c <= '9') || (c >= 'A' && c <= 'F') || (c >= 'a' && c <= 'f')) {
      frame[i] = static_cast<uint8_t>(c == '0' ? '1' : '0');
      return;
    }
  }
}

}  // namespace standcal::drivers
