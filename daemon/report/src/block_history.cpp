#include "standcal/report/block_history.hpp"

#include <fmt/format.h>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <vector>

namespace standcal::report {

namespace {

using calibration::FindParameterSpec;
using calibration::ParameterRole;
using calibration::ParameterValue;

const ParameterValue* FindParameter(const store::RegisteredRun& r, const std::string& name) {
  for (const ParameterValue& p : r.parameters)
    if (p.name == name) return &p;
  return nullptr;
}

bool SameScale(const store::RegisteredRun& a, const store::RegisteredRun& b) {
  return a.reading_unit == b.reading_unit && a.g_model == b.g_model;
}

std::string Fixed(double v, fmt::format_string<double> format) {
  if (!std::isfinite(v)) return "-";
  return fmt::vformat(format, fmt::make_format_args(v));
}

// Width in characters of UTF-8 text (± counts once).
std::size_t Chars(const std::string& s) {
  std::size_t chars = 0;
  for (unsigned char c : s) chars += (c & 0xC0) != 0x80;
  return chars;
}

std::string Pad(std::string s, std::size_t width) {
  const std::size_t chars = Chars(s);
  if (chars < width) s.append(width - chars, ' ');
  return s;
}

// 2024-05-01T10:15:30.123Z → "2024-05-01 10:15".
std::string ShortDate(const std::string& iso) {
  if (iso.size() < 16) return iso;
  return iso.substr(0, 10) + " " + iso.substr(11, 5);
}

using Json = nlohmann::ordered_json;  // members in the order written below

// Whole doubles below 2^53 as integers ("3", not "3.0", so readers that type
// JSON numbers by their spelling see integers where the value is one), -0
// kept as a double, NaN and infinities (no JSON for them) as null.
Json Number(double v) {
  if (!std::isfinite(v)) return nullptr;
  constexpr double kExactIntegers = 9007199254740992.0;  // 2^53
  if (v == std::trunc(v) && std::abs(v) < kExactIntegers && !(v == 0 && std::signbit(v)))
    return static_cast<int64_t>(v);
  return v;
}

}  // namespace

int BlockHistory::FlaggedRuns() const {
  int n = 0;
  for (const HistoryRow& r : rows) n += r.flagged();
  return n;
}

BlockHistory AnalyseBlockHistory(const std::string& block_serial, std::vector<store::RegisteredRun> runs) {
  BlockHistory h;
  h.block_serial = block_serial;
  for (store::RegisteredRun& r : runs) h.rows.push_back(HistoryRow{std::move(r), {}, {}});
  for (std::size_t i = 0; i < h.rows.size(); ++i) {
    HistoryRow& later = h.rows[i];
    for (std::size_t j = 0; j < i; ++j) {
      const store::RegisteredRun& earlier = h.rows[j].run;
      const bool same_convention = earlier.convention == later.run.convention;
      const bool same_scale = SameScale(earlier, later.run);
      if (!same_convention)
        later.notes.push_back("misalignments not compared with #" + std::to_string(j + 1) + " (convention " +
                              earlier.convention + ", this run " + later.run.convention + ")");
      if (!same_scale)
        later.notes.push_back("scale factors and biases not compared with #" + std::to_string(j + 1) +
                              " (another ĝ or reading unit)");
      RunDisagreement d;
      d.earlier = static_cast<int>(j);
      for (const ParameterValue& p : later.run.parameters) {
        const calibration::ParameterSpec* spec = FindParameterSpec(p.name);
        if (!spec || !calibration::IsBlockParameter(spec->role)) continue;
        if (spec->role == ParameterRole::kMisalignment && !same_convention) continue;
        if (spec->role != ParameterRole::kMisalignment && !same_scale) continue;
        const ParameterValue* q = FindParameter(earlier, p.name);
        if (!q) continue;
        const double diff = p.estimate - q->estimate;
        const double allowed = p.guaranteed_error + q->guaranteed_error;
        if (std::abs(diff) > allowed) {
          d.parameters.push_back({p.name, diff, allowed, false});
          continue;
        }
        if (p.a_posteriori && q->a_posteriori) {
          const double c = p.a_posteriori->estimate - q->a_posteriori->estimate;
          const double h2 = p.a_posteriori->half_width + q->a_posteriori->half_width;
          if (std::abs(c) > h2) d.parameters.push_back({p.name, c, h2, true});
        }
      }
      if (!d.parameters.empty()) later.disagreements.push_back(std::move(d));
    }
  }
  return h;
}

std::string HistoryTable(const BlockHistory& h) {
  std::vector<const calibration::ParameterSpec*> block;
  for (const auto& s : calibration::ParameterSpecs())
    if (calibration::IsBlockParameter(s.role)) block.push_back(&s);
  std::string out = "block " + h.block_serial + ": " + std::to_string(h.rows.size()) + " registered run" +
                    (h.rows.size() == 1 ? "" : "s") + ", " + std::to_string(h.FlaggedRuns()) + " flagged\n";
  out += "estimate ± guaranteed error; scale factors U and misalignments G in ppm (1e-6), biases w in µg (1e-6 ĝ)\n\n";
  // Cells first, then each column as wide as its widest cell.
  std::vector<std::vector<std::string>> cells(1);
  for (const char* head : {"#", "run", "finished (UTC)", "stand", "conv"}) cells[0].push_back(head);
  for (const auto* s : block) {
    std::string name = s->name;
    if (name.rfind("Gamma", 0) == 0) name = "G" + name.substr(5);
    if (const auto at = name.find("_plus"); at != std::string::npos) name = name.substr(0, at) + "+";
    if (const auto at = name.find("_minus"); at != std::string::npos) name = name.substr(0, at) + "-";
    cells[0].push_back(name);
  }
  cells[0].push_back("flag");
  for (std::size_t i = 0; i < h.rows.size(); ++i) {
    const HistoryRow& row = h.rows[i];
    std::vector<std::string> c = {std::to_string(i + 1), row.run.run_id, ShortDate(row.run.run_finished_utc),
                                  row.run.stand, row.run.convention};
    for (const auto* s : block) {
      const ParameterValue* p = FindParameter(row.run, s->name);
      c.push_back(p ? Fixed(p->estimate * 1e6, "{:.0f}") + "±" + Fixed(p->guaranteed_error * 1e6, "{:.0f}") : "-");
    }
    std::string flag;
    if (row.flagged()) {
      flag = "CHANGED vs";
      for (const RunDisagreement& d : row.disagreements) flag += " #" + std::to_string(d.earlier + 1);
    }
    c.push_back(flag);
    cells.push_back(std::move(c));
  }
  std::vector<std::size_t> width(cells[0].size(), 0);
  for (const auto& c : cells)
    for (std::size_t k = 0; k < c.size(); ++k) width[k] = std::max(width[k], Chars(c[k]));
  for (const auto& c : cells) {
    std::string line;
    for (std::size_t k = 0; k < c.size(); ++k) line += k + 1 < c.size() ? Pad(c[k], width[k] + 2) : c[k];
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out += line + "\n";
  }
  if (h.FlaggedRuns() > 0) {
    out += "\nflagged (" + std::string(kDisagreementMeaning) + "):\n";
    for (std::size_t i = 0; i < h.rows.size(); ++i)
      for (const RunDisagreement& d : h.rows[i].disagreements) {
        out += "  #" + std::to_string(i + 1) + " " + h.rows[i].run.run_id + " vs #" + std::to_string(d.earlier + 1) +
               " " + h.rows[d.earlier].run.run_id + ":";
        for (std::size_t k = 0; k < d.parameters.size(); ++k) {
          const ParameterDisagreement& p = d.parameters[k];
          out += std::string(k ? "," : "") + " " + p.name + " differs by " + Fixed(p.difference, "{:.3g}") + " > " +
                 Fixed(p.allowed, "{:.3g}") + (p.a_posteriori ? " (a-posteriori intervals)" : "");
        }
        out += "\n";
      }
  }
  for (std::size_t i = 0; i < h.rows.size(); ++i)
    for (const std::string& n : h.rows[i].notes) out += "  note #" + std::to_string(i + 1) + ": " + n + "\n";
  return out;
}

std::string HistoryJson(const BlockHistory& h) {
  Json runs = Json::array();
  for (const HistoryRow& row : h.rows) {
    const store::RegisteredRun& r = row.run;
    Json parameters = Json::array();
    for (const ParameterValue& p : r.parameters) {
      Json j = {{"name", p.name},
                {"unit", p.unit},
                {"estimate", Number(p.estimate)},
                {"guaranteed_error", Number(p.guaranteed_error)}};
      if (p.a_posteriori)
        j["a_posteriori"] = {{"estimate", Number(p.a_posteriori->estimate)},
                             {"half_width", Number(p.a_posteriori->half_width)}};
      parameters.push_back(std::move(j));
    }
    Json disagreements = Json::array();
    for (const RunDisagreement& d : row.disagreements) {
      Json differing = Json::array();
      for (const ParameterDisagreement& p : d.parameters)
        differing.push_back({{"name", p.name},
                             {"difference", Number(p.difference)},
                             {"allowed", Number(p.allowed)},
                             {"by", p.a_posteriori ? "a_posteriori" : "guaranteed_error"}});
      disagreements.push_back({{"earlier_run_id", h.rows[d.earlier].run.run_id}, {"parameters", std::move(differing)}});
    }
    runs.push_back({{"run_id", r.run_id},
                    {"block_serial", r.block_serial},
                    {"stand", r.stand},
                    {"run_started_utc", r.run_started_utc},
                    {"run_finished_utc", r.run_finished_utc},
                    {"registered_utc", r.registered_utc},
                    {"software_version", r.software_version},
                    {"config_hash", r.config_hash},
                    {"convention", r.convention},
                    {"sigma", Number(r.sigma.value_or(NAN))},
                    {"g_model", Number(r.g_model)},
                    {"reading_unit", r.reading_unit},
                    {"flagged", row.flagged()},
                    {"parameters", std::move(parameters)},
                    {"disagreements", std::move(disagreements)},
                    {"notes", row.notes}});
  }
  const Json doc = {{"block_serial", h.block_serial},
                    {"flagged_runs", h.FlaggedRuns()},
                    {"meaning_of_a_flag", kDisagreementMeaning},
                    {"runs", std::move(runs)}};
  // Compact, one line; text that is not valid UTF-8 (a serial read off a
  // device) becomes U+FFFD rather than an exception.
  return doc.dump(-1, ' ', /*ensure_ascii=*/false, Json::error_handler_t::replace) + "\n";
}

}  // namespace standcal::report
