#include "standcal/drivers/block_format.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "line_regex.hpp"
#include "standcal/config/section.hpp"
#include "standcal/drivers/description_file.hpp"

namespace standcal::drivers {

namespace {
constexpr size_t kMaxFrameBytes = 4096;
constexpr size_t kMaxSync = 8;
constexpr int kMaxColumns = 64;

struct TypeName {
  FieldType type;
  const char* name;
  size_t bytes;
};
constexpr TypeName kTypes[] = {
    {FieldType::kInt8, "int8", 1},       {FieldType::kUint8, "uint8", 1},   {FieldType::kInt16, "int16", 2},
    {FieldType::kUint16, "uint16", 2},   {FieldType::kInt24, "int24", 3},   {FieldType::kUint24, "uint24", 3},
    {FieldType::kInt32, "int32", 4},     {FieldType::kUint32, "uint32", 4}, {FieldType::kFloat32, "float32", 4},
    {FieldType::kFloat64, "float64", 8},
};
constexpr const char* kFieldNames[kSampleFields] = {"a1", "a2", "a3", "temperature", "counter", "status"};

std::vector<std::string> TypeNames(bool integers_only, bool unsigned_only) {
  std::vector<std::string> v;
  for (const auto& t : kTypes)
    if ((!integers_only || !IsFloat(t.type)) && (!unsigned_only || !IsSigned(t.type))) v.push_back(t.name);
  return v;
}
FieldType TypeFromName(const std::string& n) {
  for (const auto& t : kTypes)
    if (n == t.name) return t.type;
  return FieldType::kInt32;
}
std::string Range(size_t from, size_t bytes) {
  return "bytes " + std::to_string(from) + "-" + std::to_string(from + bytes - 1);
}
std::string HexBytes(const std::vector<uint8_t>& b) {
  std::string s;
  for (uint8_t x : b) s += (s.empty() ? "" : " ") + fmt::format("{:02X}", x);
  return s;
}
// Resolves a position that may count from the end (< 0) for a frame of `size` bytes.
long At(long pos, size_t size) { return pos < 0 ? static_cast<long>(size) + pos : pos; }
int FieldBits(FieldType t) { return static_cast<int>(FieldBytes(t) * 8); }

ByteOrder ReadOrder(const config::Section& s, const std::string& key, ByteOrder def) {
  return s.Choice(key, {"little", "big"}, def == ByteOrder::kBig ? "big" : "little") == "big" ? ByteOrder::kBig
                                                                                              : ByteOrder::kLittle;
}

ChecksumSpec ReadChecksumKind(const config::Section& c, bool lines) {
  ChecksumSpec spec;
  const std::string type = c.Choice("type", {"none", "crc", "sum8", "sum16", "xor8"});
  if (type == "none") return spec;
  spec.kind = type == "crc"     ? ChecksumSpec::Kind::kCrc
              : type == "sum8"  ? ChecksumSpec::Kind::kSum8
              : type == "sum16" ? ChecksumSpec::Kind::kSum16
                                : ChecksumSpec::Kind::kXor8;
  (void)lines;
  if (spec.kind != ChecksumSpec::Kind::kCrc) return spec;
  if (c.Has("preset")) {
    const std::string name = c.String("preset");
    if (!CrcPreset(name, spec)) {
      std::string list;
      for (const auto& n : CrcPresetNames()) list += (list.empty() ? "" : " | ") + n;
      c.Fail("preset",
             "unknown CRC; known: " + list + " (or give width, poly, init, reflect_in, reflect_out, xor_out)");
    }
    for (const char* k : {"width", "poly", "init", "reflect_in", "reflect_out", "xor_out"})
      if (c.Has(k)) c.Fail(k, "give either a preset or the CRC's parameters, not both");
    return spec;
  }
  spec.width = static_cast<int>(c.Integer("width", std::nullopt, 8, 32));
  const long max = spec.width == 32 ? 0xFFFFFFFFL : (1L << spec.width) - 1;
  spec.poly = static_cast<uint32_t>(c.Integer("poly", std::nullopt, 1, max));
  spec.init = static_cast<uint32_t>(c.Integer("init", 0, 0, max));
  spec.reflect_in = c.Boolean("reflect_in", false);
  spec.reflect_out = c.Boolean("reflect_out", spec.reflect_in);
  spec.xor_out = static_cast<uint32_t>(c.Integer("xor_out", 0, 0, max));
  if (Status v = spec.Validate(); !v) c.Fail("poly", v.error().message);
  return spec;
}

FieldSpec ReadBinaryField(const config::Section& parent, const std::string& key, SampleField which, ByteOrder def) {
  const config::Section f = parent.Child(key);
  const bool raw = which == SampleField::kCounter || which == SampleField::kStatus;
  if (raw)
    f.RejectUnknownKeys({"at", "type", "byte_order"});
  else
    f.RejectUnknownKeys({"at", "type", "byte_order", "scale", "offset"});
  FieldSpec s;
  s.present = true;
  s.offset = static_cast<size_t>(f.Integer("at", std::nullopt, 0, kMaxFrameBytes - 1));
  const auto names = TypeNames(raw, which == SampleField::kCounter);
  s.type = TypeFromName(f.Choice("type", names));
  s.order = ReadOrder(f, "byte_order", def);
  if (!raw) {
    s.scale = f.Number("scale", 1.0);
    if (s.scale == 0) f.Fail("scale", "must not be 0 (value = raw * scale + offset)");
    s.offset_value = f.Number("offset", 0.0);
  }
  return s;
}

FieldSpec ReadColumn(const config::Section& parent, const std::string& key, SampleField which) {
  FieldSpec s;
  s.present = true;
  const bool raw = which == SampleField::kCounter || which == SampleField::kStatus;
  if (parent.node()[key].IsScalar()) {
    s.column = static_cast<int>(parent.Integer(key, std::nullopt, 1, kMaxColumns));
    return s;
  }
  const config::Section f = parent.Child(key);
  if (raw)
    f.RejectUnknownKeys({"column"});
  else
    f.RejectUnknownKeys({"column", "scale", "offset"});
  s.column = static_cast<int>(f.Integer("column", std::nullopt, 1, kMaxColumns));
  if (!raw) {
    s.scale = f.Number("scale", 1.0);
    if (s.scale == 0) f.Fail("scale", "must not be 0 (value = column * scale + offset)");
    s.offset_value = f.Number("offset", 0.0);
  }
  return s;
}
}  // namespace

const char* ToString(FieldType t) {
  for (const auto& x : kTypes)
    if (x.type == t) return x.name;
  return "?";
}
size_t FieldBytes(FieldType t) {
  for (const auto& x : kTypes)
    if (x.type == t) return x.bytes;
  return 0;
}
bool IsFloat(FieldType t) { return t == FieldType::kFloat32 || t == FieldType::kFloat64; }
bool IsSigned(FieldType t) {
  return t == FieldType::kInt8 || t == FieldType::kInt16 || t == FieldType::kInt24 || t == FieldType::kInt32 ||
         IsFloat(t);
}
const char* ToString(SampleField f) { return kFieldNames[static_cast<size_t>(f)]; }

void FieldRange(FieldType t, double& lo, double& hi) {
  const int bits = static_cast<int>(FieldBytes(t) * 8);
  if (IsFloat(t)) {
    lo = t == FieldType::kFloat32 ? -3.4e38 : -1.7e308;
    hi = -lo;
  } else if (IsSigned(t)) {
    lo = -std::ldexp(1.0, bits - 1);
    hi = std::ldexp(1.0, bits - 1) - 1;
  } else {
    lo = 0;
    hi = std::ldexp(1.0, bits) - 1;
  }
}

double BlockFormat::ChannelLimitCounts() const {
  double limit = HUGE_VAL;
  if (encoding != Encoding::kBinary) return limit;
  for (SampleField c : {SampleField::kA1, SampleField::kA2, SampleField::kA3}) {
    const FieldSpec& f = field(c);
    if (!f.present || IsFloat(f.type)) return HUGE_VAL;
    double lo, hi;
    FieldRange(f.type, lo, hi);
    const double a = lo * f.scale + f.offset_value, b = hi * f.scale + f.offset_value;
    limit = std::min(limit, std::min(std::abs(a), std::abs(b)));
  }
  return limit;
}

size_t BlockFormat::MaxFrameBytes() const {
  if (encoding == Encoding::kLines) return max_line + terminator.size();
  return length.present ? max_size : size;
}

BlockFormat BlockFormat::Standard22() {
  BlockFormat f;
  f.name = "standcal-22";
  f.source = "built-in";
  f.encoding = Encoding::kBinary;
  f.sync = {0xA5, 0x5A};
  f.size = 22;
  auto set = [&](SampleField which, size_t at, FieldType type, double scale) {
    FieldSpec& s = f.field(which);
    s.present = true;
    s.offset = at;
    s.type = type;
    s.order = ByteOrder::kLittle;
    s.scale = scale;
  };
  set(SampleField::kCounter, 2, FieldType::kUint32, 1);
  set(SampleField::kA1, 6, FieldType::kInt32, 1);
  set(SampleField::kA2, 10, FieldType::kInt32, 1);
  set(SampleField::kA3, 14, FieldType::kInt32, 1);
  set(SampleField::kTemperature, 18, FieldType::kInt16, 0.01);
  f.counter_bits = 32;
  CrcPreset("CRC-16/CCITT-FALSE", f.checksum.spec);
  f.checksum.at = 20;
  f.checksum.from = 2;
  f.checksum.to = 20;
  f.checksum.order = ByteOrder::kLittle;
  return f;
}

Status BlockFormat::Validate() const {
  for (SampleField a : {SampleField::kA1, SampleField::kA2, SampleField::kA3})
    if (!field(a).present)
      return InvalidArgument(std::string("fields.") + ToString(a) + " is required (the three accelerometers)");
  if (validity.present && !field(SampleField::kStatus).present)
    return InvalidArgument("valid: needs a status field (fields.status) to test");
  if (field(SampleField::kCounter).present != (counter_bits > 0))
    return InvalidArgument("counter_bits must be given exactly when there is a counter field");
  for (const auto& f : fields)
    if (f.present && (!std::isfinite(f.scale) || f.scale == 0 || !std::isfinite(f.offset_value)))
      return InvalidArgument("field scales must be finite and non-zero, offsets finite");
  if (encoding == Encoding::kLines) {
    if (terminator.empty()) return InvalidArgument("terminator must not be empty");
    if (max_line < 8 || max_line > kMaxFrameBytes) return InvalidArgument("max_line must be 8..4096 bytes");
    if (regex.empty() && delimiter.empty()) return InvalidArgument("give a delimiter or a regex");
    if (delimiter.find_first_of("0123456789+-.eE") != std::string::npos)
      return InvalidArgument("delimiter '" + delimiter +
                             "' contains characters of numbers (digits, sign, point, exponent)");
    for (const std::string* t : {&delimiter, &prefix, &line_checksum.separator})
      if (!t->empty() && t->find(terminator) != std::string::npos)
        return InvalidArgument("delimiter, prefix and checksum.separator must not contain the terminator");
    if (columns < 0 || columns > kMaxColumns) return InvalidArgument("columns must be 0..64");
    std::vector<int> used;
    for (size_t i = 0; i < kSampleFields; ++i) {
      const FieldSpec& f = fields[i];
      if (!f.present) continue;
      if (f.column < 1 || f.column > kMaxColumns)
        return InvalidArgument(std::string("fields.") + kFieldNames[i] + ".column must be 1..64");
      if (columns > 0 && f.column > columns)
        return InvalidArgument(std::string("fields.") + kFieldNames[i] + " is column " + std::to_string(f.column) +
                               " but a line has only " + std::to_string(columns) + " columns");
      for (size_t j = 0; j < i; ++j)
        if (fields[j].present && fields[j].column == f.column)
          return InvalidArgument(std::string("fields.") + kFieldNames[j] + " and fields." + kFieldNames[i] +
                                 " are both column " + std::to_string(f.column));
      used.push_back(f.column);
    }
    if (counter_bits < 0 || counter_bits > 32) return InvalidArgument("counter_bits must be 1..32");
    if (line_checksum.spec.kind != ChecksumSpec::Kind::kNone) {
      if (Status v = line_checksum.spec.Validate(); !v) return InvalidArgument("checksum: " + v.error().message);
      if (line_checksum.separator.empty()) return InvalidArgument("checksum.separator must not be empty");
    }
    if (decimals < 0 || decimals > 12) return InvalidArgument("decimals must be 0..12");
    if (!regex.empty()) {
      // std::regex matches by backtracking, recursively: a bounded line keeps
      // one match's time and stack bounded.
      if (max_line > 1024) return InvalidArgument("max_line must be <= 1024 with a regex");
      const detail::LineRegex re(regex);
      if (!re.ok()) return InvalidArgument("regex does not compile: " + re.error());
      for (int c : used)
        if (c > re.groups())
          return InvalidArgument("regex has " + std::to_string(re.groups()) +
                                 " capture groups but a field uses column " + std::to_string(c));
    }
    return OkStatus();
  }
  // binary
  if (sync.empty() || sync.size() > kMaxSync) return InvalidArgument("sync must be 1..8 bytes");
  if (length.present == (size > 0))
    return InvalidArgument("give either size (fixed frames) or length (length-prefixed), not both");
  struct Span {
    std::string what;
    size_t from, bytes;
  };
  std::vector<Span> spans = {{"sync", 0, sync.size()}};
  for (size_t i = 0; i < kSampleFields; ++i)
    if (fields[i].present)
      spans.push_back({std::string("fields.") + kFieldNames[i], fields[i].offset, FieldBytes(fields[i].type)});
  const FieldSpec& counter = field(SampleField::kCounter);
  if (counter.present) {
    if (IsSigned(counter.type)) return InvalidArgument("fields.counter must be an unsigned integer type");
    if (counter_bits < 1 || counter_bits > FieldBits(counter.type))
      return InvalidArgument("counter_bits must be 1.." + std::to_string(FieldBits(counter.type)) + " for a " +
                             ToString(counter.type) + " counter, not " + std::to_string(counter_bits));
  }
  if (field(SampleField::kStatus).present && IsFloat(field(SampleField::kStatus).type))
    return InvalidArgument("fields.status must be an integer type");
  size_t smallest = size;
  if (length.present) {
    if (IsSigned(length.type)) return InvalidArgument("length.type must be an unsigned integer type");
    if (length.unit < 1 || length.unit > 64) return InvalidArgument("length.unit must be 1..64");
    if (max_size > kMaxFrameBytes) return InvalidArgument("length.max must be <= 4096");
    if (min_size < 1 || min_size > max_size) return InvalidArgument("need 1 <= length.min <= length.max");
    const double most = std::ldexp(1.0, static_cast<int>(8 * FieldBytes(length.type))) - 1;
    if ((static_cast<double>(max_size) - static_cast<double>(length.adds)) / static_cast<double>(length.unit) > most)
      return InvalidArgument("length (" + std::string(ToString(length.type)) + ") cannot hold the length of a " +
                             std::to_string(max_size) + "-byte frame (length.max): at most " +
                             std::to_string(static_cast<long>(most)) + " * unit + adds");
    spans.push_back({"length", length.offset, FieldBytes(length.type)});
    smallest = min_size;
  } else if (size > kMaxFrameBytes) {
    return InvalidArgument("size must be <= 4096 bytes");
  }
  for (const Span& s : spans)
    if (s.from + s.bytes > smallest)
      return InvalidArgument(s.what + " (" + Range(s.from, s.bytes) + ") ends past the " +
                             (length.present ? "shortest (length.min) " : "") + std::to_string(smallest) +
                             "-byte frame");
  if (checksum.spec.kind != ChecksumSpec::Kind::kNone) {
    if (Status v = checksum.spec.Validate(); !v) return InvalidArgument("checksum: " + v.error().message);
    for (size_t s : {smallest, length.present ? max_size : smallest}) {
      const long at = At(checksum.at, s), from = At(checksum.from, s), to = At(checksum.to, s);
      const long n = static_cast<long>(checksum.spec.Bytes());
      // Which key made the frame this long: sizes are whole frames, sync to checksum.
      const std::string frame = "a " + std::to_string(s) + "-byte frame (" +
                                (!length.present ? "size"
                                 : s == min_size ? "length.min"
                                                 : "length.max") +
                                ": the total frame size, sync and checksum included)";
      if (at < 0 || at + n > static_cast<long>(s))
        return InvalidArgument("checksum.at " + std::to_string(checksum.at) + " puts the " + std::to_string(n) +
                               "-byte checksum outside " + frame);
      if (from < 0 || to > static_cast<long>(s) || from >= to)
        return InvalidArgument("checksum.from/to must give a non-empty byte range inside " + frame);
      if (at < to && from < at + n) return InvalidArgument("checksum covers its own bytes (from/to overlaps at)");
    }
    // Where the checksum sits in the shortest frame, for the overlap test.
    spans.push_back({"checksum", static_cast<size_t>(At(checksum.at, smallest)), checksum.spec.Bytes()});
  }
  for (size_t i = 0; i < spans.size(); ++i)
    for (size_t j = 0; j < i; ++j) {
      const Span &a = spans[j], &b = spans[i];
      if (a.from < b.from + b.bytes && b.from < a.from + a.bytes)
        return InvalidArgument(a.what + " (" + Range(a.from, a.bytes) + ") and " + b.what + " (" +
                               Range(b.from, b.bytes) + ") overlap");
    }
  if (length.present && length.offset + FieldBytes(length.type) > min_size)
    return InvalidArgument("length field ends past length.min");
  return OkStatus();
}

std::string BlockFormat::Describe() const {
  std::string s = name + " (" + source + "): ";
  if (encoding == Encoding::kLines) {
    s += "ASCII lines, " + (regex.empty() ? "delimiter '" + delimiter + "'" : "regex") +
         (line_checksum.spec.kind != ChecksumSpec::Kind::kNone ? ", " + line_checksum.spec.Describe() : "");
  } else {
    s += "binary, " +
         (length.present ? "length-prefixed " + std::to_string(min_size) + ".." + std::to_string(max_size)
                         : std::to_string(size)) +
         "-byte frames, sync " + HexBytes(sync) + ", " + checksum.spec.Describe();
  }
  s += counter_bits > 0 ? ", " + std::to_string(counter_bits) + "-bit counter"
                        : ", no counter (gaps from arrival timing)";
  return s;
}

BlockFormat BlockFormat::FromYaml(const config::Section& s) {
  BlockFormat f;
  f.fields = {};
  f.source = s.file();
  const std::string enc = s.Choice("encoding", {"binary", "lines"});
  f.encoding = enc == "lines" ? Encoding::kLines : Encoding::kBinary;
  if (f.encoding == Encoding::kBinary)
    s.RejectUnknownKeys({"kind", "name", "description", "encoding", "sync", "size", "length", "byte_order", "fields",
                         "counter_bits", "valid", "checksum"});
  else
    s.RejectUnknownKeys({"kind", "name", "description", "encoding", "terminator", "delimiter", "regex", "prefix",
                         "columns", "max_line", "fields", "counter_bits", "valid", "checksum", "decimals",
                         "plus_sign"});
  f.name = s.String("name");
  if (f.name.empty()) s.Fail("name", "must not be empty");
  (void)s.String("description", "");
  const config::Section fs = s.Child("fields");
  fs.RejectUnknownKeys({"a1", "a2", "a3", "temperature", "counter", "status"});
  for (SampleField a : {SampleField::kA1, SampleField::kA2, SampleField::kA3})
    if (!fs.Has(ToString(a))) fs.Fail(ToString(a), "required: the three accelerometer channels a1, a2, a3");

  if (f.encoding == Encoding::kBinary) {
    const YAML::Node sync = s.Has("sync") ? s.node()["sync"] : YAML::Node();
    if (!sync.IsSequence() || sync.size() < 1 || sync.size() > kMaxSync)
      s.Fail("sync", "expected a list of 1..8 bytes, e.g. [0xA5, 0x5A]");
    for (const auto& e : sync) {
      long b = -1;
      try {
        if (e.IsScalar()) b = e.as<long>();
      } catch (const YAML::Exception&) {
      }
      if (b < 0 || b > 255)
        s.Fail("sync", "every sync byte must be an integer 0..255 (decimal or 0x..), got " +
                           (e.IsScalar() ? "'" + e.Scalar() + "'" : std::string("a list or mapping")));
      f.sync.push_back(static_cast<uint8_t>(b));
    }
    const ByteOrder order = ReadOrder(s, "byte_order", ByteOrder::kLittle);
    if (s.Has("size") == s.Has("length"))
      s.Fail("size", "give size (bytes of a fixed frame) or length (a length-prefixed frame), exactly one");
    if (s.Has("size")) {
      f.size = static_cast<size_t>(s.Integer("size", std::nullopt, 1, kMaxFrameBytes));
    } else {
      const config::Section l = s.Child("length");
      l.RejectUnknownKeys({"at", "type", "byte_order", "unit", "adds", "min", "max"});
      f.length.present = true;
      f.length.offset = static_cast<size_t>(l.Integer("at", std::nullopt, 0, kMaxFrameBytes - 1));
      f.length.type = TypeFromName(l.Choice("type", TypeNames(true, true)));
      f.length.order = ReadOrder(l, "byte_order", order);
      f.length.unit = l.Integer("unit", 1, 1, 64);
      f.length.adds = l.Integer("adds", 0, -static_cast<long>(kMaxFrameBytes), static_cast<long>(kMaxFrameBytes));
      f.min_size = static_cast<size_t>(l.Integer("min", std::nullopt, 1, kMaxFrameBytes));
      f.max_size = static_cast<size_t>(l.Integer("max", std::nullopt, 1, kMaxFrameBytes));
      if (f.max_size < f.min_size) l.Fail("max", "must be >= min (" + std::to_string(f.min_size) + ")");
    }
    for (size_t i = 0; i < kSampleFields; ++i)
      if (fs.Has(kFieldNames[i])) f.fields[i] = ReadBinaryField(fs, kFieldNames[i], static_cast<SampleField>(i), order);
    const config::Section c = s.Child("checksum");
    if (c.IsDefined()) {
      c.RejectUnknownKeys({"type", "preset", "width", "poly", "init", "reflect_in", "reflect_out", "xor_out", "at",
                           "from", "to", "byte_order"});
      f.checksum.spec = ReadChecksumKind(c, false);
      if (f.checksum.spec.kind != ChecksumSpec::Kind::kNone) {
        const long lim = static_cast<long>(kMaxFrameBytes);
        f.checksum.at = c.Integer("at", std::nullopt, -lim, lim);
        f.checksum.from = c.Integer("from", static_cast<long>(f.sync.size()), -lim, lim);
        f.checksum.to = c.Integer("to", f.checksum.at, -lim, lim);
        f.checksum.order = ReadOrder(c, "byte_order", order);
      }
    }
  } else {
    f.terminator = s.String("terminator", "\n");
    if (f.terminator.empty() || f.terminator.size() > 4) s.Fail("terminator", "must be 1..4 bytes, e.g. \"\\r\\n\"");
    if (s.Has("regex") && s.Has("delimiter")) s.Fail("regex", "give a delimiter or a regex, not both");
    f.regex = s.String("regex", "");
    f.delimiter = f.regex.empty() ? s.String("delimiter", ",") : "";
    if (f.regex.empty() && f.delimiter.empty()) s.Fail("delimiter", "must not be empty");
    if (f.delimiter.find_first_of(f.terminator) != std::string::npos)
      s.Fail("delimiter", "must not contain the terminator's bytes");
    if (!f.regex.empty() && f.regex.size() > 512) s.Fail("regex", "longer than 512 characters");
    f.prefix = s.String("prefix", "");
    f.columns = static_cast<int>(s.Integer("columns", 0, 0, kMaxColumns));
    f.max_line = static_cast<size_t>(s.Integer("max_line", 256, 8, kMaxFrameBytes));
    f.decimals = static_cast<int>(s.Integer("decimals", 6, 0, 12));
    f.plus_sign = s.Boolean("plus_sign", false);
    for (size_t i = 0; i < kSampleFields; ++i)
      if (fs.Has(kFieldNames[i])) f.fields[i] = ReadColumn(fs, kFieldNames[i], static_cast<SampleField>(i));
    const config::Section c = s.Child("checksum");
    if (c.IsDefined()) {
      c.RejectUnknownKeys(
          {"type", "preset", "width", "poly", "init", "reflect_in", "reflect_out", "xor_out", "separator", "from"});
      f.line_checksum.spec = ReadChecksumKind(c, true);
      f.line_checksum.separator = c.String("separator", "*");
      if (f.line_checksum.separator.empty()) c.Fail("separator", "must not be empty");
      f.line_checksum.from = static_cast<size_t>(c.Integer("from", 0, 0, 64));
    }
  }
  if (fs.Has("counter")) {
    const int def = f.encoding == Encoding::kBinary ? FieldBits(f.field(SampleField::kCounter).type) : 32;
    f.counter_bits = static_cast<int>(s.Integer("counter_bits", def, 1, 32));
  } else if (s.Has("counter_bits")) {
    s.Fail("counter_bits", "only with a counter field (fields.counter)");
  }
  const config::Section v = s.Child("valid");
  if (v.IsDefined()) {
    v.RejectUnknownKeys({"mask", "value"});
    if (!fs.Has("status")) v.Fail("", "needs a status field (fields.status) to test");
    f.validity.present = true;
    f.validity.mask = static_cast<uint64_t>(v.Integer("mask", std::nullopt, 1, 0xFFFFFFFFL));
    f.validity.value = static_cast<uint64_t>(v.Integer("value", static_cast<long>(f.validity.mask), 0, 0xFFFFFFFFL));
    if (f.validity.value & ~f.validity.mask) v.Fail("value", "has bits outside mask");
  }
  if (Status err = f.Validate(); !err) s.Fail("", err.error().message);
  return f;
}

BlockFormat BlockFormat::FromConfig(const config::Section& parent, const std::string& key) {
  if (!parent.Has(key)) return Standard22();
  if (parent.node()[key].IsMap()) return AtDescriptionKey(parent, key, [&] { return FromYaml(parent.Child(key)); });
  const std::string v = parent.String(key);
  if (v == "standcal-22") return Standard22();
  const config::Section file = LoadDescriptionFile(parent, key, v, "block-stream");
  return AtDescriptionKey(parent, key, [&] { return FromYaml(file); });
}

}  // namespace standcal::drivers
