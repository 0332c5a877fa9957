#include "standcal/sim/options.hpp"

#include <cmath>
#include <sstream>

#include "standcal/drivers/sample_encoder.hpp"
#include "standcal/estimator/model.hpp"

namespace standcal::sim {

using config::Section;

const char* ToString(Transport t) { return t == Transport::kTcp ? "tcp" : "rtu"; }
const char* ToString(GammaStructure s) {
  switch (s) {
    case GammaStructure::kLower:
      return "lower";
    case GammaStructure::kSymmetric:
      return "symmetric";
    case GammaStructure::kGeneral:
      return "general";
  }
  return "?";
}

namespace {
std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
bool Finite3(const Eigen::Vector3d& v) { return v.allFinite(); }

// A number (applied to all three accelerometers) or a list of three.
Eigen::Vector3d Vector3OrScalar(const Section& s, const std::string& key, const Eigen::Vector3d& def,
                                std::optional<double> min = std::nullopt) {
  if (!s.Has(key)) return def;
  Eigen::Vector3d v;
  if (s.node()[key].IsScalar()) {
    v.setConstant(s.Number(key, std::nullopt, min));
  } else {
    if (!s.node()[key].IsSequence()) s.Fail(key, "expected a number or a list of 3 numbers");
    auto l = s.Numbers(key, 3);
    v << l[0], l[1], l[2];
    for (int i = 0; i < 3; ++i)
      if (min && v(i) < *min) s.Fail(key, "element " + std::to_string(i + 1) + " must be >= " + Num(*min));
  }
  return v;
}
Eigen::Vector3d Vector3(const Section& s, const std::string& key, const Eigen::Vector3d& def) {
  auto l = s.Numbers(key, 3, std::vector<double>{def(0), def(1), def(2)});
  return Eigen::Vector3d(l[0], l[1], l[2]);
}
std::array<double, 2> Pair(const Section& s, const std::string& key, std::array<double, 2> def) {
  if (s.Has(key) && s.node()[key].IsScalar()) {
    double v = s.Number(key);
    return {v, v};
  }
  auto l = s.Numbers(key, 2, std::vector<double>{def[0], def[1]});
  return {l[0], l[1]};
}
uint16_t Knob(const Section& s, const std::string& key, uint16_t def) {
  return static_cast<uint16_t>(s.Integer(key, def, 0, 65535));
}
}  // namespace

Status ModbusOptions::Validate() const {
  if (port < 0 || port > 65535)
    return InvalidArgument("modbus.port must be in [0, 65535], got " + std::to_string(port));
  if (unit_id < 1 || unit_id > 247)
    return InvalidArgument("modbus.unit_id must be in [1, 247], got " + std::to_string(unit_id));
  if (baud < 1200 || baud > 4000000)
    return InvalidArgument("modbus.baud must be in [1200, 4000000], got " + std::to_string(baud));
  return OkStatus();
}

Status StandOptions::Validate() const {
  for (double v : {kappa, alpha_star, epsilon, dalpha, dbeta})
    if (!std::isfinite(v) || std::abs(v) > 0.1)
      return InvalidArgument(
          "stand error angles (kappa, alpha_star, epsilon, dalpha, dbeta) are radians and must be "
          "small (|x| <= 0.1), got " +
          Num(v));
  for (int i = 0; i < 2; ++i) {
    if (!(speed_deg_s[i] > 0 && speed_deg_s[i] <= 655.35))
      return InvalidArgument("stand.speed_deg_s must be in (0, 655.35] (register unit 0.01 deg/s), got " +
                             Num(speed_deg_s[i]));
    if (!(accel_deg_s2[i] > 0 && accel_deg_s2[i] <= 655.35))
      return InvalidArgument("stand.accel_deg_s2 must be in (0, 655.35] (register unit 0.01 deg/s^2), got " +
                             Num(accel_deg_s2[i]));
    if (!(initial_deg[i] >= 0 && initial_deg[i] <= 360))
      return InvalidArgument("stand.initial_deg must be in [0, 360], got " + Num(initial_deg[i]));
  }
  if (!(overshoot > 0 && overshoot < 0.9))
    return InvalidArgument("stand.overshoot must be in (0, 0.9), got " + Num(overshoot));
  if (!(settle_time_s > 0.001 && settle_time_s < 100))
    return InvalidArgument("stand.settle_time_s must be in (0.001, 100), got " + Num(settle_time_s));
  if (!(encoder_noise_deg >= 0 && encoder_noise_deg < 1))
    return InvalidArgument("stand.encoder_noise_deg must be in [0, 1), got " + Num(encoder_noise_deg));
  if (!(encoder_resolution_deg >= 0 && encoder_resolution_deg < 1))
    return InvalidArgument("stand.encoder_resolution_deg must be in [0, 1), got " + Num(encoder_resolution_deg));
  if (!(controller_window_deg > 0 && controller_window_deg < 10))
    return InvalidArgument("stand.controller_window_deg must be in (0, 10), got " + Num(controller_window_deg));
  if (!(in_position_time_s >= 0 && in_position_time_s < 100))
    return InvalidArgument("stand.in_position_time_s must be in [0, 100), got " + Num(in_position_time_s));
  return OkStatus();
}

Status WarmupOptions::Validate() const {
  if (!Finite3(amplitude) || !Finite3(after_move)) return InvalidArgument("block.warmup amplitudes must be finite");
  if (!(tau_s > 0)) return InvalidArgument("block.warmup.tau_s must be > 0, got " + Num(tau_s));
  return OkStatus();
}

Status TemperatureOptions::Validate() const {
  if (!(initial_c > -100 && initial_c < 200))
    return InvalidArgument("block.temperature.initial_c must be in (-100, 200)");
  if (std::abs(initial_c + rise_c) >= 327) return InvalidArgument("block.temperature out of the int16 0.01 degC range");
  if (!(tau_s > 0)) return InvalidArgument("block.temperature.tau_s must be > 0, got " + Num(tau_s));
  return OkStatus();
}

Status BlockOptions::Validate() const {
  if (auto err = estimator::ValidateRotation(Q); !err.empty()) return InvalidArgument("block.Q: " + err);
  for (int p = 0; p < 3; ++p) {
    if (std::abs(gamma_plus(p)) > 0.1 || std::abs(gamma_minus(p)) > 0.1)
      return InvalidArgument("block.gamma_plus / gamma_minus must be small (|x| <= 0.1)");
    for (int j = 0; j < 3; ++j)
      if (std::abs(gamma_offdiag(p, j)) > 0.1)
        return InvalidArgument("block.gamma_offdiag entries must be small (|x| <= 0.1)");
  }
  const auto& G = gamma_offdiag;
  if (gamma_structure == GammaStructure::kLower && (G(0, 1) != 0 || G(0, 2) != 0 || G(1, 2) != 0))
    return InvalidArgument(
        "block.gamma_offdiag: gamma_structure lower allows only \"21\", \"31\", \"32\" "
        "(got a non-zero upper entry)");
  if (gamma_structure == GammaStructure::kSymmetric && (G(0, 1) != G(1, 0) || G(0, 2) != G(2, 0) || G(1, 2) != G(2, 1)))
    return InvalidArgument("block.gamma_offdiag: gamma_structure symmetric needs Gamma_pj == Gamma_jp");
  if (vartheta.norm() > 0.1) return InvalidArgument("block.vartheta is radians and must be small (|x| <= 0.1)");
  if (!Finite3(bias) || bias.norm() > 10) return InvalidArgument("block.bias (m/s^2) must be finite and |bias| <= 10");
  if ((noise.array() < 0).any()) return InvalidArgument("block.noise must be >= 0");
  if (!(sample_rate_hz >= 1 && sample_rate_hz <= 4000))
    return InvalidArgument("block.sample_rate_hz must be in [1, 4000], got " + Num(sample_rate_hz));
  if (!(scale > 0)) return InvalidArgument("block.scale must be > 0 (m/s^2 per count), got " + Num(scale));
  if (30.0 / scale > 2.1e9) return InvalidArgument("block.scale too small: 3 g would overflow int32 counts");
  if (Status e = format.Validate(); !e)
    return InvalidArgument("block.format (" + format.source + "): " + e.error().message);
  if (auto e = drivers::EncodeProblem(format); !e.empty())
    return InvalidArgument("block.format " + format.name + ": " + e);
  // Every integer channel must hold 1.5 g (15 m/s^2) at this scale: the
  // readings at rest are 1 g plus the block's errors.
  for (int p = 0; p < 3; ++p) {
    const drivers::FieldSpec& f = format.fields[static_cast<size_t>(p)];
    if (format.encoding != drivers::BlockFormat::Encoding::kBinary || drivers::IsFloat(f.type)) continue;
    const double raw = 15.0 / scale / std::abs(f.scale);
    const double max =
        std::ldexp(1.0, static_cast<int>(drivers::FieldBytes(f.type) * 8) - (drivers::IsSigned(f.type) ? 1 : 0));
    if (raw >= max)
      return InvalidArgument("block.scale " + Num(scale) + " too small for block.format " + format.name +
                             ": 1.5 g is " + Num(raw) + " on a " + drivers::ToString(f.type) + " channel (at most " +
                             Num(max - 1) + ")");
  }
  if (!Finite3(drift)) return InvalidArgument("block.drift must be finite");
  if (Status s = warmup.Validate(); !s) return s;
  if (Status s = temperature.Validate(); !s) return s;
  return OkStatus();
}

Status GravityOptions::Validate() const {
  if (!(g > 9.7 && g < 9.9)) return InvalidArgument("gravity.g must be in (9.7, 9.9) m/s^2, got " + Num(g));
  if (!(g_model > 9.7 && g_model < 9.9))
    return InvalidArgument("gravity.g_model must be in (9.7, 9.9) m/s^2, got " + Num(g_model));
  return OkStatus();
}

namespace {
const std::pair<const char*, int> kKnobRegisters[] = {{"response_delay_ms", 100},
                                                      {"drop_requests", 101},
                                                      {"exception_replies", 102},
                                                      {"corrupt_crc", 103},
                                                      {"disconnect_ms", 104},
                                                      {"stall_mdeg", 105},
                                                      {"stall_axis", 106},
                                                      {"estop", 107},
                                                      {"drive_fault", 108},
                                                      {"vibration_ug", 109},
                                                      {"extra_drift_ug_s", 110},
                                                      {"garbage_bytes_s", 111},
                                                      {"drop_frames", 112},
                                                      {"freeze_ms", 113},
                                                      {"creep_mdeg_s", 114},
                                                      {"offset_ug", 115},
                                                      {"offset_next_position_ug", 116},
                                                      {"corrupt_frames", 117},
                                                      {"adc_hold_next_position_ms", 118},
                                                      {"adc_saturate_next_position_ms", 119},
                                                      {"refuse_moves", 122},
                                                      {"fatal_replies", 123},
                                                      {"bit_error_ppb", 124},
                                                      {"block_port_gone_ms", -1},
                                                      {"controller_restart_ms", -3}};
std::string KnobNames() {
  std::string all;
  for (const auto& [name, r] : kKnobRegisters) all += (all.empty() ? "" : ", ") + std::string(name);
  return all;
}
}  // namespace

int FaultKnobRegister(const std::string& key) {
  for (const auto& [name, r] : kKnobRegisters)
    if (key == name) return r;
  return -2;
}

bool FaultOptions::NeedsStableBlockPath() const {
  for (const auto& e : schedule)
    if (e.knob == "block_port_gone_ms") return true;
  return false;
}

Status FaultOptions::Validate() const {
  if (stall_axis > 1) return InvalidArgument("faults.stall_axis must be 0 (alpha) or 1 (beta)");
  for (size_t i = 0; i < schedule.size(); ++i) {
    const auto& e = schedule[i];
    if (FaultKnobRegister(e.knob) == -2)
      return InvalidArgument("faults.schedule[" + std::to_string(i) + "].knob must be one of " + KnobNames() +
                             ", got '" + e.knob + "'");
    if (!(e.at_s >= 0)) return InvalidArgument("faults.schedule[" + std::to_string(i) + "].at_s must be >= 0");
    if (i > 0 && e.at_s < schedule[i - 1].at_s) return InvalidArgument("faults.schedule must be sorted by at_s");
  }
  return OkStatus();
}

Status SimOptions::Validate() const {
  if (!(time_scale >= 0.01 && time_scale <= 10000))
    return InvalidArgument("time_scale must be in [0.01, 10000], got " + Num(time_scale));
  if (!(physics_step_s >= 1e-5 && physics_step_s <= 0.01))
    return InvalidArgument("physics_step_s must be in [1e-5, 0.01], got " + Num(physics_step_s));
  for (const Status& s :
       {modbus.Validate(), stand.Validate(), gravity.Validate(), faults.Validate(), command.Validate()})
    if (!s) return s;
  if (BlockCount() > kMaxBlocks)
    return InvalidArgument("blocks: at most " + std::to_string(kMaxBlocks) + " blocks on the fixture, got " +
                           std::to_string(BlockCount()));
  for (size_t i = 0; i < BlockCount(); ++i)
    if (Status s = Block(i).Validate(); !s)
      return BlockCount() == 1 ? s : InvalidArgument("blocks[" + std::to_string(i) + "]: " + s.error().message);
  return OkStatus();
}

uint64_t SimOptions::BlockSeed(size_t i) const {
  const uint64_t first = seed * 2 + 2;
  if (i == 0) return first;
  // SplitMix64 of (first, i): well mixed, so neighbouring seeds and indices
  // give unrelated streams; meeting the stand's seed * 2 + 1 or another
  // block's seed would take a 64-bit coincidence.
  uint64_t z = first + 0x9e3779b97f4a7c15ULL * (static_cast<uint64_t>(i) + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

Status CommandServerOptions::Validate() const {
  if (!enabled) return OkStatus();
  if (Status e = set.Validate(); !e)
    return InvalidArgument("command.description (" + set.source + "): " + e.error().message);
  if (set.UsesAddress() && Address() < 0)
    return InvalidArgument("command.address is required: the command set sends {address}");
  if (port < 0 || port > 65535) return InvalidArgument("command.port must be 0..65535");
  return OkStatus();
}

namespace {
// One block's keys (`block:` or an entry of `blocks:`).
BlockOptions LoadBlock(const Section& b) {
  b.RejectUnknownKeys({"Q", "mounting", "gamma_plus", "gamma_minus", "gamma_offdiag", "gamma_structure", "vartheta",
                       "bias", "noise", "sample_rate_hz", "scale", "warmup", "drift", "temperature", "format"});
  BlockOptions bl;
  bl.format = drivers::BlockFormat::FromConfig(b, "format");
  if (b.Has("Q") && b.Has("mounting")) b.Fail("Q", "give either Q or mounting, not both");
  if (b.Has("Q")) {
    const YAML::Node q = b.node()["Q"];
    if (!q.IsSequence() || q.size() != 3) b.Fail("Q", "expected 3 rows of 3 numbers");
    for (int r = 0; r < 3; ++r) {
      YAML::Node wrap;
      wrap["row" + std::to_string(r + 1)] = q[r];
      Section w(b.file(), b.KeyPath("Q"), wrap);
      auto l = w.Numbers("row" + std::to_string(r + 1), 3);
      for (int c = 0; c < 3; ++c) bl.Q(r, c) = l[c];
    }
    if (auto err = estimator::ValidateRotation(bl.Q); !err.empty()) b.Fail("Q", err);
  }
  if (b.Has("mounting")) {
    auto a = b.Numbers("mounting", 3);
    constexpr double kDeg = M_PI / 180.0;
    bl.Q = estimator::MountingFromAngles(a[0] * kDeg, a[1] * kDeg, a[2] * kDeg);
  }
  bl.gamma_plus = Vector3(b, "gamma_plus", bl.gamma_plus);
  bl.gamma_minus = Vector3(b, "gamma_minus", bl.gamma_minus);
  const std::string structure =
      b.Choice("gamma_structure", {"lower", "symmetric", "general"}, ToString(bl.gamma_structure));
  bl.gamma_structure = structure == "lower"       ? GammaStructure::kLower
                       : structure == "symmetric" ? GammaStructure::kSymmetric
                                                  : GammaStructure::kGeneral;
  if (b.Has("gamma_offdiag")) {
    const Section g = b.Child("gamma_offdiag");
    g.RejectUnknownKeys({"12", "13", "21", "23", "31", "32"});
    Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
    std::array<std::array<bool, 3>, 3> given{};
    for (int p = 0; p < 3; ++p)
      for (int j = 0; j < 3; ++j) {
        if (p == j) continue;
        const std::string k = std::to_string(p + 1) + std::to_string(j + 1);
        if (g.Has(k)) {
          G(p, j) = g.Number(k, std::nullopt, -0.1, 0.1);
          given[p][j] = true;
        }
      }
    if (bl.gamma_structure == GammaStructure::kLower) {
      for (auto k : {"12", "13", "23"})
        if (g.Has(k) && g.Number(k) != 0)
          g.Fail(k, "gamma_structure is lower: only \"21\", \"31\", \"32\" may be non-zero");
    } else if (bl.gamma_structure == GammaStructure::kSymmetric) {
      for (int p = 0; p < 3; ++p)
        for (int j = p + 1; j < 3; ++j) {
          const std::string kl = std::to_string(j + 1) + std::to_string(p + 1);
          const std::string ku = std::to_string(p + 1) + std::to_string(j + 1);
          if (given[p][j] && given[j][p] && G(p, j) != G(j, p))
            g.Fail(ku, "gamma_structure is symmetric: \"" + ku + "\" must equal \"" + kl + "\" (or give one)");
          const double v = given[j][p] ? G(j, p) : G(p, j);
          G(p, j) = G(j, p) = v;
        }
    }
    bl.gamma_offdiag = G;
  } else if (bl.gamma_structure == GammaStructure::kSymmetric) {
    // Default lower entries mirrored.
    for (int p = 0; p < 3; ++p)
      for (int j = p + 1; j < 3; ++j) bl.gamma_offdiag(p, j) = bl.gamma_offdiag(j, p);
  } else if (bl.gamma_structure == GammaStructure::kGeneral) {
    bl.gamma_offdiag(0, 1) = -0.6e-3;
    bl.gamma_offdiag(0, 2) = 0.4e-3;
    bl.gamma_offdiag(1, 2) = -0.8e-3;
  }
  bl.vartheta = Vector3(b, "vartheta", bl.vartheta);
  bl.bias = Vector3(b, "bias", bl.bias);
  bl.noise = Vector3OrScalar(b, "noise", bl.noise, 0.0);
  bl.sample_rate_hz = b.Number("sample_rate_hz", bl.sample_rate_hz, 1, 4000);
  bl.scale = b.Number("scale", bl.scale);
  bl.drift = Vector3OrScalar(b, "drift", bl.drift);
  const Section w = b.Child("warmup");
  w.RejectUnknownKeys({"amplitude", "after_move", "tau_s"});
  bl.warmup.amplitude = Vector3OrScalar(w, "amplitude", bl.warmup.amplitude);
  bl.warmup.after_move = Vector3OrScalar(w, "after_move", bl.warmup.after_move);
  bl.warmup.tau_s = w.Number("tau_s", bl.warmup.tau_s);
  const Section t = b.Child("temperature");
  t.RejectUnknownKeys({"initial_c", "rise_c", "tau_s"});
  bl.temperature.initial_c = t.Number("initial_c", bl.temperature.initial_c);
  bl.temperature.rise_c = t.Number("rise_c", bl.temperature.rise_c);
  bl.temperature.tau_s = t.Number("tau_s", bl.temperature.tau_s);
  if (Status v = bl.Validate(); !v) b.Fail("", v.error().message);

  return bl;
}
}  // namespace

SimOptions LoadSimOptions(const Section& root) {
  SimOptions o;
  root.RejectUnknownKeys(
      {"seed", "time_scale", "physics_step_s", "modbus", "stand", "block", "blocks", "gravity", "faults", "command"});
  o.seed = static_cast<uint64_t>(root.Integer("seed", 1, 0));
  o.time_scale = root.Number("time_scale", o.time_scale, 0.01, 10000);
  o.physics_step_s = root.Number("physics_step_s", o.physics_step_s, 1e-5, 0.01);

  const Section m = root.Child("modbus");
  m.RejectUnknownKeys({"transport", "port", "unit_id", "baud"});
  o.modbus.transport = m.Choice("transport", {"tcp", "rtu"}, "tcp") == "tcp" ? Transport::kTcp : Transport::kRtu;
  o.modbus.port = static_cast<int>(m.Integer("port", o.modbus.port, 0, 65535));
  o.modbus.unit_id = static_cast<int>(m.Integer("unit_id", o.modbus.unit_id, 1, 247));
  o.modbus.baud = static_cast<int>(m.Integer("baud", o.modbus.baud, 1200, 4000000));

  const Section s = root.Child("stand");
  s.RejectUnknownKeys({"kappa", "alpha_star", "epsilon", "dalpha", "dbeta", "speed_deg_s", "accel_deg_s2", "overshoot",
                       "settle_time_s", "encoder_noise_deg", "encoder_resolution_deg", "controller_window_deg",
                       "in_position_time_s", "initial_deg"});
  StandOptions& st = o.stand;
  st.kappa = s.Number("kappa", st.kappa, -0.1, 0.1);
  st.alpha_star = s.Number("alpha_star", st.alpha_star, -0.1, 0.1);
  st.epsilon = s.Number("epsilon", st.epsilon, -0.1, 0.1);
  st.dalpha = s.Number("dalpha", st.dalpha, -0.1, 0.1);
  st.dbeta = s.Number("dbeta", st.dbeta, -0.1, 0.1);
  st.speed_deg_s = Pair(s, "speed_deg_s", st.speed_deg_s);
  st.accel_deg_s2 = Pair(s, "accel_deg_s2", st.accel_deg_s2);
  st.overshoot = s.Number("overshoot", st.overshoot);
  st.settle_time_s = s.Number("settle_time_s", st.settle_time_s);
  st.encoder_noise_deg = s.Number("encoder_noise_deg", st.encoder_noise_deg, 0);
  st.encoder_resolution_deg = s.Number("encoder_resolution_deg", st.encoder_resolution_deg, 0);
  st.controller_window_deg = s.Number("controller_window_deg", st.controller_window_deg);
  st.in_position_time_s = s.Number("in_position_time_s", st.in_position_time_s, 0);
  st.initial_deg = Pair(s, "initial_deg", st.initial_deg);
  if (Status v = st.Validate(); !v) s.Fail("", v.error().message);

  if (root.Has("block") && root.Has("blocks"))
    root.Fail("blocks", "give either block: (one block) or blocks: (a list of 1 to " +
                            std::to_string(SimOptions::kMaxBlocks) + " blocks), not both");
  if (root.Has("blocks")) {
    const YAML::Node list = root.node()["blocks"];
    if (!list.IsSequence() || list.size() < 1 || list.size() > SimOptions::kMaxBlocks)
      root.Fail("blocks", "must be a list of 1 to " + std::to_string(SimOptions::kMaxBlocks) +
                              " blocks, each with the keys of block: (got " +
                              (list.IsSequence() ? std::to_string(list.size()) + " entries" : "no list") + ")");
    for (size_t i = 0; i < list.size(); ++i) {
      const Section e(root.file(), root.KeyPath("blocks") + "[" + std::to_string(i) + "]", list[i]);
      if (!list[i].IsMap() && !list[i].IsNull())
        root.Fail("blocks", "entry " + std::to_string(i) + " must be a mapping with the keys of block:");
      BlockOptions bl = LoadBlock(e);
      if (i == 0)
        o.block = std::move(bl);
      else
        o.more_blocks.push_back(std::move(bl));
    }
  } else {
    o.block = LoadBlock(root.Child("block"));
  }

  const Section g = root.Child("gravity");
  g.RejectUnknownKeys({"g", "g_model"});
  o.gravity.g = g.Number("g", o.gravity.g);
  o.gravity.g_model = g.Number("g_model", o.gravity.g_model);
  if (Status v = o.gravity.Validate(); !v) g.Fail("", v.error().message);

  const Section f = root.Child("faults");
  f.RejectUnknownKeys({"response_delay_ms",
                       "drop_requests",
                       "exception_replies",
                       "corrupt_crc",
                       "disconnect_ms",
                       "stall_mdeg",
                       "stall_axis",
                       "estop",
                       "drive_fault",
                       "vibration_ug",
                       "vibration_until_s",
                       "extra_drift_ug_s",
                       "garbage_bytes_s",
                       "drop_frames",
                       "freeze_ms",
                       "creep_mdeg_s",
                       "offset_ug",
                       "offset_next_position_ug",
                       "corrupt_frames",
                       "adc_hold_next_position_ms",
                       "adc_saturate_next_position_ms",
                       "refuse_moves",
                       "fatal_replies",
                       "bit_error_ppb",
                       "schedule"});
  FaultOptions& fo = o.faults;
  if (f.Has("schedule")) {
    const YAML::Node list = f.node()["schedule"];
    if (!list.IsSequence())
      f.Fail("schedule",
             "must be a list of {at_s: sim seconds, knob: NAME, value: 0..65535}, e.g. "
             "[{at_s: 30, knob: freeze_ms, value: 2000}]");
    for (size_t i = 0; i < list.size(); ++i) {
      const Section e(f.file(), f.KeyPath("schedule") + "[" + std::to_string(i) + "]", list[i]);
      if (!list[i].IsMap()) f.Fail("schedule", "entry " + std::to_string(i) + " must be a mapping {at_s, knob, value}");
      e.RejectUnknownKeys({"at_s", "knob", "value"});
      FaultOptions::Scheduled s;
      s.at_s = e.Number("at_s", std::nullopt, 0.0, 1e9);
      s.knob = e.String("knob");
      if (FaultKnobRegister(s.knob) == -2 || s.knob == "vibration_until_s")
        e.Fail("knob", "must be one of " + KnobNames() + ", got '" + s.knob + "'");
      s.value = Knob(e, "value", 0);
      if (!fo.schedule.empty() && s.at_s < fo.schedule.back().at_s)
        e.Fail("at_s",
               "entries must be sorted by at_s (the previous one is at " + Num(fo.schedule.back().at_s) + " s)");
      fo.schedule.push_back(s);
    }
  }
  fo.response_delay_ms = Knob(f, "response_delay_ms", fo.response_delay_ms);
  fo.drop_requests = Knob(f, "drop_requests", fo.drop_requests);
  fo.exception_replies = Knob(f, "exception_replies", fo.exception_replies);
  fo.corrupt_crc = Knob(f, "corrupt_crc", fo.corrupt_crc);
  fo.disconnect_ms = Knob(f, "disconnect_ms", fo.disconnect_ms);
  fo.stall_mdeg = Knob(f, "stall_mdeg", fo.stall_mdeg);
  fo.stall_axis = static_cast<uint16_t>(f.Integer("stall_axis", fo.stall_axis, 0, 1));
  fo.estop = f.Boolean("estop", fo.estop);
  fo.drive_fault = f.Boolean("drive_fault", fo.drive_fault);
  fo.vibration_ug = Knob(f, "vibration_ug", fo.vibration_ug);
  fo.vibration_until_s = f.Number("vibration_until_s", fo.vibration_until_s, 0.0, 1e9);
  fo.extra_drift_ug_s = Knob(f, "extra_drift_ug_s", fo.extra_drift_ug_s);
  fo.garbage_bytes_s = Knob(f, "garbage_bytes_s", fo.garbage_bytes_s);
  fo.drop_frames = Knob(f, "drop_frames", fo.drop_frames);
  fo.freeze_ms = Knob(f, "freeze_ms", fo.freeze_ms);
  fo.creep_mdeg_s = Knob(f, "creep_mdeg_s", fo.creep_mdeg_s);
  fo.offset_ug = Knob(f, "offset_ug", fo.offset_ug);
  fo.offset_next_position_ug = Knob(f, "offset_next_position_ug", fo.offset_next_position_ug);
  fo.corrupt_frames = Knob(f, "corrupt_frames", fo.corrupt_frames);
  fo.adc_hold_next_position_ms = Knob(f, "adc_hold_next_position_ms", fo.adc_hold_next_position_ms);
  fo.adc_saturate_next_position_ms = Knob(f, "adc_saturate_next_position_ms", fo.adc_saturate_next_position_ms);
  fo.refuse_moves = Knob(f, "refuse_moves", fo.refuse_moves);
  fo.fatal_replies = Knob(f, "fatal_replies", fo.fatal_replies);
  fo.bit_error_ppb = Knob(f, "bit_error_ppb", fo.bit_error_ppb);

  const Section c = root.Child("command");
  if (c.IsDefined()) {
    c.RejectUnknownKeys({"description", "transport", "port", "address"});
    CommandServerOptions& co = o.command;
    co.enabled = true;
    co.set = drivers::CommandSet::FromConfig(c, "description");
    co.transport = c.Choice("transport", {"tcp", "pty"}, "tcp") == "pty" ? CommandServerOptions::Transport::kPty
                                                                         : CommandServerOptions::Transport::kTcp;
    co.port = static_cast<int>(c.Integer("port", 0, 0, 65535));
    if (co.transport == CommandServerOptions::Transport::kPty && c.Has("port"))
      c.Fail("port", "only for transport tcp");
    co.address = c.Integer("address", -1, -1, 99999999);
    if (Status v = co.Validate(); !v) c.Fail("", v.error().message);
  }

  if (Status v = o.Validate(); !v) root.Fail("", v.error().message);
  return o;
}

SimOptions LoadSimOptionsFile(const std::string& file) { return LoadSimOptions(Section::LoadFile(file)); }

}  // namespace standcal::sim
