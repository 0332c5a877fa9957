// `standcal apply --calibration FILE [--in CSV] [--out CSV]`: compensate raw
// readings with a calibration file (docs/calibration.md §4).
#include <unistd.h>

#include <fmt/format.h>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "cli.hpp"
#include "command_line.hpp"
#include "standcal/calibration/calibration_file.hpp"
#include "standcal/calibration/compensation.hpp"
#include "standcal/common/atomic_file.hpp"

namespace standcal::cli {

namespace {

// One CSV line split into fields, each kept as written (quotes included) for
// copying, and unquoted for reading (RFC 4180; no line breaks inside fields).
struct CsvLine {
  std::vector<std::string> raw, text;
};

std::optional<CsvLine> SplitCsv(const std::string& line, std::string& error) {
  CsvLine out;
  std::size_t i = 0;
  while (true) {
    const std::size_t start = i;
    std::string text;
    if (i < line.size() && line[i] == '"') {
      ++i;
      while (true) {
        if (i >= line.size()) {
          error = "a quoted field is not closed";
          return std::nullopt;
        }
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            text += '"';
            i += 2;
            continue;
          }
          ++i;
          break;
        }
        text += line[i++];
      }
      if (i < line.size() && line[i] != ',') {
        error = "text after a closing quote";
        return std::nullopt;
      }
    } else {
      while (i < line.size() && line[i] != ',') text += line[i++];
    }
    out.raw.push_back(line.substr(start, i - start));
    out.text.push_back(text);
    if (i >= line.size()) break;
    ++i;  // the comma
  }
  return out;
}

std::optional<double> ParseNumber(const std::string& s) {
  const char* b = s.c_str();
  while (*b == ' ' || *b == '\t') ++b;
  if (*b == '\0') return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(b, &end);
  while (*end == ' ' || *end == '\t') ++end;
  if (*end != '\0' || errno == ERANGE || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::string Full(double v) { return fmt::format("{:.17g}", v); }

std::string Short(double v) { return fmt::format("{:.3g}", v); }

int Fail(const std::string& message) {
  std::fprintf(stderr, "standcal apply: %s\n", message.c_str());
  return run::kExitFailed;
}

}  // namespace

int ApplyCommand(const ApplyArgs& args) {
  const std::string &cal_file = args.calibration, &in_file = args.in, &out_file = args.out;
  if (cal_file.empty()) return UsageError("apply", "--calibration FILE is required");
  const calibration::CalibrationResult loaded = calibration::LoadCalibrationFile(cal_file);
  if (!loaded.ok()) {
    std::fprintf(stderr, "standcal apply: %s\n", loaded.error.c_str());
    return run::kExitUsage;
  }
  const calibration::Calibration& cal = *loaded.calibration;

  std::ifstream in_stream;
  if (!in_file.empty()) {
    in_stream.open(in_file, std::ios::binary);
    if (!in_stream) return Fail(in_file + ": cannot open for reading: " + std::strerror(errno));
  }
  std::istream& in = in_file.empty() ? std::cin : in_stream;
  const std::string in_name = in_file.empty() ? "standard input" : in_file;
  // The output goes to a temporary file beside OUT and is renamed over it at
  // the end (standcal/common/atomic_file.hpp): a failure half-way leaves no
  // partial file under the name asked for (and an earlier one intact); the
  // temporary file goes with `out` on every return before the commit.
  std::optional<AtomicFile> out;
  if (!out_file.empty()) {
    Result<AtomicFile> created = AtomicFile::Create(out_file);
    if (!created) return Fail(created.error().message);
    out.emplace(std::move(created).value());
  }
  auto emit = [&](const std::string& text) -> Status {
    if (out) return out->Write(text);
    std::fwrite(text.data(), 1, text.size(), stdout);  // a failure shows at the fflush at the end
    return OkStatus();
  };
  auto abandon = [&](const std::string& message) { return Fail(message); };

  std::string line;
  long line_no = 0;
  int col[3] = {-1, -1, -1};
  bool counts = false;
  std::size_t columns = 0;
  long samples = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::string error;
    const std::optional<CsvLine> fields = SplitCsv(line, error);
    if (!fields) return abandon(in_name + " line " + std::to_string(line_no) + ": " + error);
    if (line_no == 1) {
      const char* sets[3][3] = {
          {"a1", "a2", "a3"}, {"a1_counts", "a2_counts", "a3_counts"}, {"a1_mean", "a2_mean", "a3_mean"}};
      int found_set = -1;
      for (int s = 0; s < 3; ++s) {
        int found[3] = {-1, -1, -1};
        for (std::size_t c = 0; c < fields->text.size(); ++c)
          for (int p = 0; p < 3; ++p)
            if (fields->text[c] == sets[s][p]) found[p] = static_cast<int>(c);
        if (found[0] < 0 || found[1] < 0 || found[2] < 0) continue;
        if (found_set >= 0)
          return abandon(in_name + " line 1: both " + sets[found_set][0] + ".. and " + sets[s][0] +
                         ".. columns; give one set of readings");
        found_set = s;
        std::copy(found, found + 3, col);
      }
      if (found_set < 0)
        return abandon(in_name + " line 1: the header must name the readings: a1,a2,a3 (" + cal.metadata.reading_unit +
                       ") or a1_counts,a2_counts,a3_counts (raw counts) or a1_mean,a2_mean,a3_mean; got '" + line +
                       "'");
      counts = found_set == 1;
      columns = fields->text.size();
      if (Status s = emit(line + ",f1,f2,f3,f1_bound,f2_bound,f3_bound\n"); !s) return abandon(s.error().message);
      continue;
    }
    if (line.empty()) continue;
    if (fields->text.size() != columns)
      return abandon(in_name + " line " + std::to_string(line_no) + ": " + std::to_string(fields->text.size()) +
                     " fields, the header has " + std::to_string(columns));
    Eigen::Vector3d r;
    int empty = 0;
    for (int p = 0; p < 3; ++p) {
      const std::string& field = fields->text[col[p]];
      if (field.find_first_not_of(" \t") == std::string::npos) {
        ++empty;
        continue;
      }
      const std::optional<double> v = ParseNumber(field);
      if (!v)
        return abandon(in_name + " line " + std::to_string(line_no) + " column " + std::to_string(col[p] + 1) + ": '" +
                       field + "' is not a finite number");
      r(p) = *v;
    }
    std::string tail;
    if (empty == 3) {
      tail = ",,,,,,";  // a row without readings (e.g. a position not measured) stays a row
    } else if (empty > 0) {
      return abandon(in_name + " line " + std::to_string(line_no) + ": some readings are empty, others not");
    } else {
      if (counts) r = calibration::ReadingFromCounts(cal, r);
      const calibration::CompensatedSample s = calibration::CompensateWithBound(cal, r);
      tail = "," + Full(s.force(0)) + "," + Full(s.force(1)) + "," + Full(s.force(2)) + "," + Short(s.bound(0)) + "," +
             Short(s.bound(1)) + "," + Short(s.bound(2));
      ++samples;
    }
    std::string row;
    for (std::size_t c = 0; c < fields->raw.size(); ++c) row += (c ? "," : "") + fields->raw[c];
    if (Status s = emit(row + tail + "\n"); !s) return abandon(s.error().message);
  }
  if (in.bad()) return abandon(in_name + ": read error");
  if (line_no == 0) return abandon(in_name + ": empty; expected a CSV header line and readings");
  if (!out) {
    if (std::fflush(stdout) != 0) return Fail(std::string("standard output: ") + std::strerror(errno));
  } else if (Status s = out->Commit(); !s) {
    return Fail(s.error().message);
  }
  std::fprintf(stderr, "standcal apply: %ld sample%s compensated with %s (block %s, run %s)\n", samples,
               samples == 1 ? "" : "s", cal_file.c_str(), cal.metadata.block_serial.c_str(),
               cal.metadata.run_id.c_str());
  return run::kExitOk;
}

}  // namespace standcal::cli
