#include "standcal/sim/stand.hpp"

#include <algorithm>
#include <cmath>

namespace standcal::sim {

AxisParams MakeAxisParams(double speed, double accel, double overshoot, double settle_time_s) {
  AxisParams p;
  p.speed_deg_s = speed;
  p.accel_deg_s2 = accel;
  const double l = std::log(overshoot);
  p.zeta = -l / std::sqrt(M_PI * M_PI + l * l);
  p.omega_n = 4.0 / (p.zeta * settle_time_s);
  return p;
}

Axis::Axis(AxisParams p, double initial_deg) : p_(p), pos_(initial_deg), ref_(initial_deg), goal_(initial_deg) {}

void Axis::Plan(double p, double v, double goal) {
  const double a = p_.accel_deg_s2, vmax = p_.speed_deg_s;
  const double d = goal - p;
  const double stop_dist = v * v / (2 * a);
  if (v != 0 && (v * d < 0 || stop_dist > std::abs(d) + 1e-12)) {
    // Moving away from the goal, or too fast to stop before it: stop first.
    const double s = v > 0 ? 1 : -1;
    phases_.push_back({std::abs(v) / a, -s * a});
    Plan(p + s * stop_dist, 0, goal);
    return;
  }
  const double D = std::abs(d);
  if (D < 1e-12) return;
  const double s = d > 0 ? 1 : -1;
  const double u = std::min(std::abs(v), vmax);
  const double vp = std::min(vmax, std::sqrt(a * D + u * u / 2));
  const double d1 = (vp * vp - u * u) / (2 * a), d3 = vp * vp / (2 * a);
  const double d2 = std::max(0.0, D - d1 - d3);
  phases_.push_back({(vp - u) / a, s * a});
  if (d2 > 0) phases_.push_back({d2 / vp, 0});
  phases_.push_back({vp / a, -s * a});
}

void Axis::MoveTo(double target_deg) {
  goal_ = target_deg;
  phases_.clear();
  phase_ = 0;
  phase_t_ = 0;
  Plan(ref_, ref_vel_, goal_);
  profiling_ = true;
}

void Axis::Decelerate() {
  if (!profiling_) return;
  // Come to rest at the acceleration limit from the current reference velocity.
  const double v = ref_vel_, a = p_.accel_deg_s2;
  phases_.clear();
  phase_ = 0;
  phase_t_ = 0;
  if (v != 0) phases_.push_back({std::abs(v) / a, v > 0 ? -a : a});
  goal_ = ref_ + (v >= 0 ? 1 : -1) * v * v / (2 * a);
}

void Axis::Halt() {
  ref_ = pos_;
  ref_vel_ = 0;
  goal_ = ref_;
  profiling_ = false;
  phases_.clear();
}

void Axis::Creep(double delta_deg) {
  pos_ += delta_deg;
  ref_ += delta_deg;
  if (!profiling_) goal_ = ref_;
}

void Axis::Step(double dt) {
  if (profiling_) {
    // Exact integration of the constant-acceleration phases over this step.
    double left = dt;
    while (left > 0 && phase_ < phases_.size()) {
      const Phase& ph = phases_[phase_];
      const double h = std::min(left, ph.duration - phase_t_);
      ref_ += ref_vel_ * h + 0.5 * ph.accel * h * h;
      ref_vel_ += ph.accel * h;
      phase_t_ += h;
      left -= h;
      if (phase_t_ >= ph.duration - 1e-12) {
        ++phase_;
        phase_t_ = 0;
      }
    }
    if (phase_ >= phases_.size()) {
      ref_ = goal_;  // remove rounding residue
      ref_vel_ = 0;
      profiling_ = false;
      phases_.clear();
      phase_ = 0;
    }
  }
  // Position loop with velocity feed-forward: the tracking error obeys
  // e'' + 2ζω e' + ω² e = ref'', so the axis lags while accelerating, runs
  // ahead while decelerating and overshoots the target when the profile ends.
  const double w = p_.omega_n, z = p_.zeta;
  const int n = std::max(1, static_cast<int>(std::ceil(w * dt / 0.02)));
  const double h = dt / n;
  for (int i = 0; i < n; ++i) {
    const double acc = w * w * (ref_ - pos_) + 2 * z * w * (ref_vel_ - vel_);
    vel_ += acc * h;
    pos_ += vel_ * h;
  }
}

Stand::Stand(const StandOptions& o, uint64_t seed)
    : o_(o),
      axes_{Axis(MakeAxisParams(o.speed_deg_s[0], o.accel_deg_s2[0], o.overshoot, o.settle_time_s), o.initial_deg[0]),
            Axis(MakeAxisParams(o.speed_deg_s[1], o.accel_deg_s2[1], o.overshoot, o.settle_time_s), o.initial_deg[1])},
      rng_(seed) {
  for (int i = 0; i < 2; ++i) {
    target_counts_[i] = static_cast<int32_t>(std::llround(o.initial_deg[i] * kCountsPerDegree));
    effective_target_[i] = o.initial_deg[i];
  }
}

void Stand::StartMove(double a_deg, double b_deg) {
  const std::array<double, 2> t{a_deg, b_deg};
  for (int i = 0; i < 2; ++i) {
    double eff = t[i];
    if (i == stall_axis_ && stall_mdeg_ > 0) {
      const double from = axes_[i].position();
      const double short_by = stall_mdeg_ / 1000.0;
      if (std::abs(t[i] - from) <= short_by)
        eff = from;
      else
        eff = t[i] - (t[i] > from ? short_by : -short_by);
    }
    effective_target_[i] = eff;
    axes_[i].MoveTo(eff);
  }
  move_active_ = true;
  stopped_ = false;
  in_position_ = false;
  in_window_time_ = 0;
}

void Stand::StopAll(bool hard) {
  for (auto& a : axes_) hard ? a.Halt() : a.Decelerate();
  for (int i = 0; i < 2; ++i) effective_target_[i] = axes_[i].goal();
  if (move_active_) ++moves_completed_;
  move_active_ = false;
  stopped_ = true;
  homing_ = false;
}

void Stand::TripEstop() {
  estop_ = true;
  fault_code_ = fault_codes::kEstop;
  enabled_ = false;
  StopAll(true);
}

void Stand::TripDriveFault() {
  fault_ = true;
  if (fault_code_ == fault_codes::kNone) fault_code_ = fault_codes::kDrive;
  enabled_ = false;
  StopAll(true);
}

void Stand::Restart() {
  StopAll(true);
  enabled_ = false;
  in_position_ = false;
  for (int i = 0; i < 2; ++i)
    target_counts_[i] = static_cast<int32_t>(std::llround(axes_[i].position() * kCountsPerDegree));
}

std::string Stand::Command(uint16_t c) {
  using namespace commands;
  switch (c) {
    case kNone:
      return "";
    case kEnable:
      if (estop_) return "enable rejected: e-stop active (command 5 resets it)";
      if (fault_) return "enable rejected: fault active (command 7 resets it)";
      enabled_ = true;
      return "";
    case kDisable:
      StopAll(false);
      enabled_ = false;
      return "";
    case kMove:
    case kHome: {
      if (estop_) return "move rejected: e-stop active";
      if (fault_) return "move rejected: fault active";
      if (!enabled_) return "move rejected: drive not enabled (command 1)";
      if (c == kHome) {
        target_counts_ = {0, 0};
        homing_ = true;
      } else {
        homing_ = false;
        for (int i = 0; i < 2; ++i)
          if (target_counts_[i] < 0 || target_counts_[i] > 3600000) {
            fault_ = true;
            limit_ = true;
            fault_code_ = fault_codes::kLimit;
            enabled_ = false;
            StopAll(true);
            return std::string("move rejected: ") + (i == 0 ? "alpha" : "beta") + " target " +
                   std::to_string(target_counts_[i]) + " counts outside [0, 3600000]";
          }
      }
      StartMove(target_counts_[0] / kCountsPerDegree, target_counts_[1] / kCountsPerDegree);
      return "";
    }
    case kStop:
      StopAll(false);
      return "";
    case kEstopReset:
      estop_ = false;
      if (fault_code_ == fault_codes::kEstop) fault_code_ = fault_ ? fault_codes::kDrive : fault_codes::kNone;
      return "";
    case kFaultReset:
      fault_ = false;
      limit_ = false;
      if (fault_code_ != fault_codes::kEstop) fault_code_ = fault_codes::kNone;
      return "";
    default:
      return "unknown command " + std::to_string(c) + " (allowed 0..7)";
  }
}

void Stand::Step(double dt) {
  if (!move_active_ && enabled_ && creep_mdeg_s_ != 0) {
    for (auto& a : axes_)
      if (!a.profiling()) a.Creep(creep_mdeg_s_ * 1e-3 * dt);
  }
  for (auto& a : axes_) a.Step(dt);
  const double win = o_.controller_window_deg;
  bool in_window = true;
  for (int i = 0; i < 2; ++i) {
    const bool axis_in = !axes_[i].profiling() && std::abs(axes_[i].position() - effective_target_[i]) <= win;
    axis_in_window_time_[i] = axis_in ? axis_in_window_time_[i] + dt : 0;
    if (!axis_in) in_window = false;
  }
  if (in_window)
    in_window_time_ += dt;
  else
    in_window_time_ = 0;
  if (move_active_) {
    if (in_window && in_window_time_ >= o_.in_position_time_s - 1e-12) {
      move_active_ = false;
      ++moves_completed_;
      if (homing_) {
        homed_ = true;
        homing_ = false;
      }
    }
    in_position_ = false;
  } else {
    in_position_ = in_window && !stopped_ && !estop_ && !fault_;
  }
}

int32_t Stand::ReadEncoderCounts(int axis) {
  double deg = axes_[axis].position();
  if (o_.encoder_noise_deg > 0) deg += o_.encoder_noise_deg * normal_(rng_);
  if (o_.encoder_resolution_deg > 0) deg = std::round(deg / o_.encoder_resolution_deg) * o_.encoder_resolution_deg;
  return static_cast<int32_t>(std::llround(deg * kCountsPerDegree));
}

// Per axis as the whole stand: an axis's move has ended once it has stayed
// inside the controller window for in_position_time_s (it may still
// overshoot out of the window before that).
bool Stand::AxisMoving(int i) const {
  const auto k = static_cast<size_t>(i);
  return axes_[k].profiling() || (move_active_ && axis_in_window_time_[k] < o_.in_position_time_s - 1e-12);
}

bool Stand::AxisInPosition(int i) const {
  const auto k = static_cast<size_t>(i);
  return !AxisMoving(i) && std::abs(axes_[k].position() - effective_target_[k]) <= o_.controller_window_deg &&
         !stopped_ && !estop_ && !fault_;
}

uint16_t Stand::StatusWord() const {
  using namespace status_bits;
  uint16_t s = 0;
  if (enabled_) s |= kEnabled;
  if (move_active_ || axes_[0].profiling() || axes_[1].profiling()) s |= kMoving;
  if (in_position_) s |= kInPosition;
  if (fault_) s |= kFault;
  if (estop_) s |= kEstop;
  if (limit_) s |= kLimit;
  if (homed_) s |= kHomed;
  return s;
}

}  // namespace standcal::sim
