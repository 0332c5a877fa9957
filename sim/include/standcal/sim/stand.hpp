#pragma once
// The simulated two-axis stand: per axis a trapezoidal reference profile
// (speed and acceleration limits) followed by a damped second-order position
// loop (overshoot and settling), encoder noise and quantisation; and the
// controller logic behind the Modbus command register (docs/protocols.md).
//
// Everything is in *encoder* degrees (what the controller controls and the
// driver reads): the physical angle turned is α = α̃ − Δα + α*, β = β̃ − Δβ
// (MODEL.md §8), see PhysicalAlphaRad()/PhysicalBetaRad(). Pure computation,
// stepped by the caller at a fixed sim-time step; not thread-safe.
#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "standcal/sim/options.hpp"

namespace standcal::sim {

struct AxisParams {
  double speed_deg_s = 20;
  double accel_deg_s2 = 40;
  double zeta = 0.6;      // damping ratio of the position loop
  double omega_n = 13.0;  // natural frequency, rad/s
};

// Damping and natural frequency from the step-response overshoot fraction and
// the 2 % settling time (t_s = 4 / (ζ ω_n)).
AxisParams MakeAxisParams(double speed, double accel, double overshoot, double settle_time_s);

class Axis {
 public:
  Axis(AxisParams p, double initial_deg);
  // Starts a trapezoidal move of the reference to `target_deg`.
  void MoveTo(double target_deg);
  // Decelerates the reference to rest at the acceleration limit (stop command).
  void Decelerate();
  // Freezes the reference where the axis is now (e-stop / drive fault).
  void Halt();
  // Moves the axis and its reference together (creep: the loop does not resist).
  void Creep(double delta_deg);
  void Step(double dt);

  double position() const { return pos_; }  // true encoder-frame angle, deg
  double velocity() const { return vel_; }  // deg/s
  double reference() const { return ref_; }
  double reference_velocity() const { return ref_vel_; }
  bool profiling() const { return profiling_; }  // the reference is still moving
  double goal() const { return goal_; }          // where the reference is going / went
  const AxisParams& params() const { return p_; }

 private:
  struct Phase {
    double duration;  // s
    double accel;     // deg/s²
  };
  // Appends the time-optimal phases from (p, v) to rest at `goal`.
  void Plan(double p, double v, double goal);

  AxisParams p_;
  double pos_, vel_ = 0;      // actual
  double ref_, ref_vel_ = 0;  // trapezoidal reference
  double goal_;
  bool profiling_ = false;
  std::vector<Phase> phases_;  // constant-acceleration phases still to run
  size_t phase_ = 0;
  double phase_t_ = 0;
};

// Status register bits (docs/protocols.md).
namespace status_bits {
inline constexpr uint16_t kEnabled = 1 << 0, kMoving = 1 << 1, kInPosition = 1 << 2, kFault = 1 << 3, kEstop = 1 << 4,
                          kLimit = 1 << 5, kHomed = 1 << 6;
}
namespace fault_codes {
inline constexpr uint16_t kNone = 0, kFollowing = 1, kEstop = 2, kLimit = 3, kDrive = 4;
}
namespace commands {
inline constexpr uint16_t kNone = 0, kEnable = 1, kDisable = 2, kMove = 3, kStop = 4, kEstopReset = 5, kHome = 6,
                          kFaultReset = 7;
}

inline constexpr double kCountsPerDegree = 10000.0;

class Stand {
 public:
  Stand(const StandOptions& options, uint64_t seed);

  // Executes a command; returns "" or why it was rejected (not enabled, fault…).
  std::string Command(uint16_t command);
  void SetTargetCounts(int axis, int32_t counts) { target_counts_[axis] = counts; }
  int32_t TargetCounts(int axis) const { return target_counts_[axis]; }

  void Step(double dt);

  // Encoder reading as the controller reports it (noise, quantisation), counts.
  // Draws new noise on every call.
  int32_t ReadEncoderCounts(int axis);
  double EncoderTrueDeg(int axis) const { return axes_[axis].position(); }
  uint16_t StatusWord() const;
  uint16_t FaultCode() const { return fault_code_; }
  bool Moving() const { return move_active_; }
  // One axis: still going (its reference, or a move whose window it has not
  // reached), and resting inside the controller window of its target.
  bool AxisMoving(int axis) const;
  bool AxisInPosition(int axis) const;
  const Axis& axis(int i) const { return axes_[i]; }
  const StandOptions& options() const { return o_; }
  // Counts how many moves have ended (moving cleared) since start.
  uint64_t MovesCompleted() const { return moves_completed_; }

  // Fault knobs.
  void SetStall(int axis, double mdeg) {
    stall_axis_ = axis;
    stall_mdeg_ = mdeg;
  }
  void SetCreep(double mdeg_per_s) { creep_mdeg_s_ = mdeg_per_s; }
  void TripEstop();
  void TripDriveFault();
  // The controller restarted: the axes stop where they are (hard), the
  // drive is not enabled, the targets are the positions now. Not a fault.
  void Restart();

 private:
  void StartMove(double a_deg, double b_deg);
  void StopAll(bool hard);

  StandOptions o_;
  std::array<Axis, 2> axes_;
  std::array<int32_t, 2> target_counts_{0, 0};
  std::array<double, 2> effective_target_{0, 0};
  bool enabled_ = false, move_active_ = false, homing_ = false, homed_ = false;
  bool in_position_ = false, stopped_ = false, estop_ = false, fault_ = false, limit_ = false;
  uint16_t fault_code_ = fault_codes::kNone;
  double in_window_time_ = 0;
  std::array<double, 2> axis_in_window_time_{0, 0};  // per axis, for AxisMoving / AxisInPosition
  int stall_axis_ = 0;
  double stall_mdeg_ = 0;
  double creep_mdeg_s_ = 0;
  uint64_t moves_completed_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace standcal::sim
