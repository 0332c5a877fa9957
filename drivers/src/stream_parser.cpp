#include "standcal/drivers/stream_parser.hpp"

#include "line_regex.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <string_view>

namespace standcal::drivers {

namespace {
constexpr size_t kChunk = 1024;

// Longest proper prefix of `pattern` that ends `data[from, len)`.
size_t PartialSuffix(const uint8_t* data, size_t from, size_t len, const uint8_t* pattern, size_t plen) {
  for (size_t k = std::min(plen - 1, len - from); k > 0; --k)
    if (std::memcmp(data + len - k, pattern, k) == 0) return k;
  return 0;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}
bool ParseDouble(std::string_view s, double& v) {
  s = Trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty() || s.front() == '+') return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(v);
}
bool ParseUnsigned(std::string_view s, uint64_t& v) {
  s = Trim(s);
  int base = 10;
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
    s.remove_prefix(2);
    base = 16;
  }
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v, base);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}
int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}
}  // namespace

uint64_t DecodeUnsigned(const uint8_t* p, size_t bytes, ByteOrder order) {
  uint64_t v = 0;
  for (size_t i = 0; i < bytes; ++i) {
    const uint8_t b = order == ByteOrder::kLittle ? p[bytes - 1 - i] : p[i];
    v = (v << 8) | b;
  }
  return v;
}

double DecodeField(const uint8_t* p, FieldType type, ByteOrder order) {
  const size_t n = FieldBytes(type);
  const uint64_t u = DecodeUnsigned(p, n, order);
  switch (type) {
    case FieldType::kFloat32: {
      const auto bits = static_cast<uint32_t>(u);
      float f;
      std::memcpy(&f, &bits, sizeof f);
      return f;
    }
    case FieldType::kFloat64: {
      double d;
      std::memcpy(&d, &u, sizeof d);
      return d;
    }
    default:
      break;
  }
  if (!IsSigned(type)) return static_cast<double>(u);
  const uint64_t sign = uint64_t{1} << (8 * n - 1);
  return static_cast<double>(static_cast<int64_t>((u ^ sign) - sign));  // sign extension
}

StreamParser::StreamParser(BlockFormat format, double nominal_rate_hz, double confirm_s)
    : f_(std::move(format)), gaps_(nominal_rate_hz > 0 ? nominal_rate_hz : 1, confirm_s > 0 ? confirm_s : 0.5) {
  const ChecksumSpec& spec = f_.encoding == BlockFormat::Encoding::kBinary ? f_.checksum.spec : f_.line_checksum.spec;
  checksum_ = Checksum(spec);
  max_frame_ = std::max<size_t>(f_.MaxFrameBytes(), 1);
  buf_.resize(max_frame_ + kChunk);
  detect_gaps_ = !f_.HasCounter() && nominal_rate_hz > 0;
  // A regex that does not compile (Validate() refuses it at load) leaves
  // every line malformed.
  if (f_.encoding == BlockFormat::Encoding::kLines && !f_.regex.empty())
    regex_ = std::make_shared<const detail::LineRegex>(f_.regex);
}

void StreamParser::Reset(bool forget_counter) {
  len_ = 0;
  hunting_line_ = true;
  if (forget_counter) {
    have_last_ = false;
    gaps_.Reset();
    at_last_sample_ = stats_;  // a new sequence: nothing before it is a loss of its
  }
}

void StreamParser::Feed(const uint8_t* data, size_t size, std::vector<StreamSample>& out, double arrival_s) {
  arrived_ = 0;
  while (size > 0) {
    const size_t n = std::min(size, buf_.size() - len_);
    std::memcpy(buf_.data() + len_, data, n);
    len_ += n;
    data += n;
    size -= n;
    if (f_.encoding == BlockFormat::Encoding::kBinary)
      ProcessBinary(out);
    else
      ProcessLines(out);
  }
  if (detect_gaps_ && arrived_ > 0) {
    const uint64_t missing = gaps_.Arrived(arrival_s, arrived_);
    stats_.samples_missing += missing;
    stats_.counter_gaps += missing > 0;
    next_index_ += static_cast<uint32_t>(missing);
  }
}

void StreamParser::Accept(StreamSample s, bool has_counter_value, uint64_t raw, uint64_t status,
                          std::vector<StreamSample>& out) {
  ++arrived_;
  if (has_counter_value) {
    const int bits = f_.counter_bits;
    const uint64_t mask = bits >= 64 ? ~uint64_t{0} : (uint64_t{1} << bits) - 1;
    raw &= mask;
    if (have_last_) {
      const uint64_t diff = (raw - last_counter_) & mask;  // wraps modulo 2^bits
      const uint64_t half = uint64_t{1} << (bits - 1);
      if (diff >= 1 && diff < half) {
        stats_.samples_missing += diff - 1;
        stats_.counter_gaps += diff > 1;
        extended_ += static_cast<uint32_t>(diff);
      } else if (diff != 0) {
        ++stats_.counter_resets;
        extended_ = bits == 32 ? static_cast<uint32_t>(raw) : extended_ + 1;
      }
    } else {
      extended_ = static_cast<uint32_t>(raw);
    }
    have_last_ = true;
    last_counter_ = raw;
    s.counter = extended_;
  } else {
    s.counter = next_index_++;
  }
  if (f_.validity.present && (status & f_.validity.mask) != f_.validity.value) {
    ++stats_.samples_invalid;
    return;
  }
  ++stats_.frames_ok;
  auto delta = [](uint64_t now, uint64_t then) {
    return static_cast<uint32_t>(std::min<uint64_t>(now - then, UINT32_MAX));
  };
  s.losses.bad_frames = delta(stats_.frames_bad_crc, at_last_sample_.frames_bad_crc);
  s.losses.invalid = delta(stats_.samples_invalid, at_last_sample_.samples_invalid);
  s.losses.garbage_bytes = delta(stats_.garbage_bytes, at_last_sample_.garbage_bytes);
  at_last_sample_ = stats_;
  out.push_back(s);
}

void StreamParser::ProcessBinary(std::vector<StreamSample>& out) {
  const uint8_t* sync = f_.sync.data();
  const size_t L = f_.sync.size();
  size_t pos = 0;
  while (true) {
    // Hunt for the sync bytes.
    size_t start = pos;
    while (start + L <= len_ && std::memcmp(&buf_[start], sync, L) != 0) ++start;
    if (start + L > len_) {
      // No sync; keep a trailing partial sync, it may be completed next time.
      const size_t keep = PartialSuffix(buf_.data(), pos, len_, sync, L);
      stats_.garbage_bytes += (len_ - pos) - keep;
      pos = len_ - keep;
      break;
    }
    stats_.garbage_bytes += start - pos;
    pos = start;
    size_t fsize = f_.size;
    if (f_.length.present) {
      const size_t lend = f_.length.offset + FieldBytes(f_.length.type);
      if (len_ - pos < lend) break;  // the length field has not arrived yet
      const auto v = static_cast<long long>(
          DecodeUnsigned(&buf_[pos + f_.length.offset], FieldBytes(f_.length.type), f_.length.order));
      const long long total = v * f_.length.unit + f_.length.adds;
      if (total < static_cast<long long>(f_.min_size) || total > static_cast<long long>(f_.max_size)) {
        ++stats_.frames_bad_crc;  // an impossible length: a false sync or a corrupted frame
        ++stats_.garbage_bytes;
        ++pos;  // resync from the next byte
        continue;
      }
      fsize = static_cast<size_t>(total);
    }
    if (len_ - pos < fsize) break;  // partial frame: wait for more bytes
    const uint8_t* p = &buf_[pos];
    const auto& c = f_.checksum;
    if (c.spec.kind != ChecksumSpec::Kind::kNone) {
      auto at = [&](long x) { return static_cast<size_t>(x < 0 ? static_cast<long>(fsize) + x : x); };
      const size_t from = at(c.from), to = at(c.to);
      const uint32_t want = static_cast<uint32_t>(DecodeUnsigned(p + at(c.at), c.spec.Bytes(), c.order));
      if (checksum_.Compute(p + from, to - from) != want) {
        ++stats_.frames_bad_crc;
        ++stats_.garbage_bytes;  // the false sync's first byte; the rest is hunted again
        ++pos;
        continue;
      }
    }
    StreamSample s;
    for (int k = 0; k < 3; ++k) {
      const FieldSpec& fs = f_.fields[k];
      s.counts[k] = DecodeField(p + fs.offset, fs.type, fs.order) * fs.scale + fs.offset_value;
    }
    const FieldSpec& t = f_.field(SampleField::kTemperature);
    if (t.present) {
      s.temperature_c = DecodeField(p + t.offset, t.type, t.order) * t.scale + t.offset_value;
      s.has_temperature = true;
    }
    const FieldSpec& cf = f_.field(SampleField::kCounter);
    const FieldSpec& sf = f_.field(SampleField::kStatus);
    const uint64_t counter = cf.present ? DecodeUnsigned(p + cf.offset, FieldBytes(cf.type), cf.order) : 0;
    const uint64_t status = sf.present ? DecodeUnsigned(p + sf.offset, FieldBytes(sf.type), sf.order) : 0;
    stats_.bytes_framed += fsize;
    pos += fsize;
    Accept(s, cf.present, counter, status, out);
  }
  if (pos > 0) {
    std::memmove(buf_.data(), buf_.data() + pos, len_ - pos);
    len_ -= pos;
  }
}

StreamParser::LineResult StreamParser::ParseLine(const char* line, size_t n, StreamSample& s, uint64_t& counter,
                                                 uint64_t& status) const {
  std::string_view text(line, n);
  if (f_.terminator == "\n" && !text.empty() && text.back() == '\r') text.remove_suffix(1);
  if (f_.line_checksum.spec.kind != ChecksumSpec::Kind::kNone) {
    const auto& lc = f_.line_checksum;
    const size_t sep = text.rfind(lc.separator);
    if (sep == std::string_view::npos || sep < lc.from) return LineResult::kMalformed;
    const std::string_view digits = text.substr(sep + lc.separator.size());
    if (digits.size() != 2 * lc.spec.Bytes()) return LineResult::kMalformed;
    uint32_t want = 0;
    for (char ch : digits) {
      const int d = HexDigit(ch);
      if (d < 0) return LineResult::kMalformed;
      want = (want << 4) | static_cast<uint32_t>(d);
    }
    const auto* b = reinterpret_cast<const uint8_t*>(text.data());
    if (checksum_.Compute(b + lc.from, sep - lc.from) != want) return LineResult::kBadChecksum;
    text = text.substr(0, sep);
  }
  if (!f_.prefix.empty()) {
    if (text.substr(0, f_.prefix.size()) != f_.prefix) return LineResult::kMalformed;
    text.remove_prefix(f_.prefix.size());
  }
  std::array<std::string_view, 65> cols;  // cols[c] = column c (1-based)
  int count = 0;
  if (regex_) {
    std::vector<std::string_view> groups;
    if (!regex_->Match(text, groups)) return LineResult::kMalformed;
    count = std::min<int>(static_cast<int>(groups.size()), 64);
    for (int c = 1; c <= count; ++c) cols[static_cast<size_t>(c)] = groups[static_cast<size_t>(c - 1)];
  } else {
    size_t at = 0;
    while (true) {
      if (count == 64) return LineResult::kMalformed;
      const size_t d = text.find(f_.delimiter, at);
      cols[static_cast<size_t>(++count)] =
          text.substr(at, d == std::string_view::npos ? std::string_view::npos : d - at);
      if (d == std::string_view::npos) break;
      at = d + f_.delimiter.size();
    }
  }
  if (f_.columns > 0 && count != f_.columns) return LineResult::kMalformed;
  for (size_t i = 0; i < kSampleFields; ++i) {
    const FieldSpec& fs = f_.fields[i];
    if (!fs.present) continue;
    if (fs.column > count) return LineResult::kMalformed;
    const std::string_view col = cols[static_cast<size_t>(fs.column)];
    const auto which = static_cast<SampleField>(i);
    if (which == SampleField::kCounter || which == SampleField::kStatus) {
      uint64_t v;
      if (!ParseUnsigned(col, v)) return LineResult::kMalformed;
      (which == SampleField::kCounter ? counter : status) = v;
      continue;
    }
    double v;
    if (!ParseDouble(col, v)) return LineResult::kMalformed;
    v = v * fs.scale + fs.offset_value;
    if (which == SampleField::kTemperature) {
      s.temperature_c = v;
      s.has_temperature = true;
    } else {
      s.counts[i] = v;
    }
  }
  return LineResult::kOk;
}

void StreamParser::ProcessLines(std::vector<StreamSample>& out) {
  const auto* term = reinterpret_cast<const uint8_t*>(f_.terminator.data());
  const size_t T = f_.terminator.size();
  size_t pos = 0;
  while (true) {
    // The next terminator at or after pos.
    size_t end = pos;
    while (end + T <= len_ && std::memcmp(&buf_[end], term, T) != 0) ++end;
    if (end + T > len_) {
      const size_t keep = PartialSuffix(buf_.data(), pos, len_, term, T);
      if (hunting_line_ || len_ - pos > f_.max_line + T - 1) {
        // Skipping to a line start, or a line longer than max_line: garbage
        // up to the next terminator.
        stats_.garbage_bytes += (len_ - pos) - keep;
        pos = len_ - keep;
        hunting_line_ = true;
      }
      break;
    }
    const size_t next = end + T;
    const size_t n = end - pos;
    if (hunting_line_ || n > f_.max_line) {
      stats_.garbage_bytes += next - pos;
      hunting_line_ = false;
      pos = next;
      continue;
    }
    StreamSample s;
    uint64_t counter = 0, status = 0;
    const LineResult r = ParseLine(reinterpret_cast<const char*>(&buf_[pos]), n, s, counter, status);
    if (r == LineResult::kOk) {
      stats_.bytes_framed += next - pos;
      Accept(s, f_.field(SampleField::kCounter).present, counter, status, out);
    } else {
      if (r == LineResult::kBadChecksum) ++stats_.frames_bad_crc;
      stats_.garbage_bytes += next - pos;
    }
    pos = next;
  }
  if (pos > 0) {
    std::memmove(buf_.data(), buf_.data() + pos, len_ - pos);
    len_ -= pos;
  }
}

}  // namespace standcal::drivers
