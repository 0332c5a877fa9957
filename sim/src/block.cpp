#include "standcal/sim/block.hpp"

#include <algorithm>
#include <cmath>

namespace standcal::sim {

namespace {
constexpr double kVibrationHz = 13.7;
}

BlockModel::BlockModel(const BlockOptions& o, const TrueErrors& e, uint64_t seed) : o_(o), e_(e), rng_(seed) {
  std::uniform_real_distribution<double> u(0, 2 * M_PI);
  vib_phase_ = Eigen::Vector3d(u(rng_), u(rng_), u(rng_));
}

void BlockModel::SetExtraDrift(double ug_per_s, double t) {
  // Keep the offset accumulated so far continuous when only the rate changes.
  if (ug_per_s == 0) {
    extra_drift_ug_s_ = 0;
    return;
  }
  if (extra_drift_ug_s_ != 0) {
    const double acc = extra_drift_ug_s_ * (t - extra_drift_t0_);
    extra_drift_t0_ = t - acc / ug_per_s;
  } else {
    extra_drift_t0_ = t;
  }
  extra_drift_ug_s_ = ug_per_s;
}

Eigen::Vector3d BlockModel::Offset(double t) const {
  Eigen::Vector3d off = o_.warmup.amplitude * std::exp(-std::max(t, 0.0) / o_.warmup.tau_s);
  if (std::isfinite(move_end_t_) && t >= move_end_t_)
    off += o_.warmup.after_move * std::exp(-(t - move_end_t_) / o_.warmup.tau_s);
  off += o_.drift * t;
  const double ug = 1e-6 * e_.g_model;
  if (extra_drift_ug_s_ != 0) off.array() += extra_drift_ug_s_ * (t - extra_drift_t0_) * ug;
  if (offset_ug_ + position_offset_ug_ != 0) off.array() += (offset_ug_ + position_offset_ug_) * ug;
  if (vibration_ug_ != 0 && (vibration_until_s_ <= 0 || t < vibration_until_s_))
    for (int p = 0; p < 3; ++p) off(p) += vibration_ug_ * ug * std::sin(2 * M_PI * kVibrationHz * t + vib_phase_(p));
  return off;
}

Eigen::Vector3d BlockModel::Reading(double t, double alpha, double beta) {
  Eigen::Vector3d f = ExactReadingFromForce(e_, TrueSpecificForce(e_, alpha, beta)) + Offset(t);
  for (int p = 0; p < 3; ++p) f(p) += o_.noise(p) * normal_(rng_);
  return f;
}

double BlockModel::TemperatureC(double t) const {
  const auto& T = o_.temperature;
  return T.initial_c + T.rise_c * (1 - std::exp(-std::max(t, 0.0) / T.tau_s));
}

std::array<int32_t, 3> BlockModel::ToCounts(const Eigen::Vector3d& f) const {
  std::array<int32_t, 3> c{};
  for (int p = 0; p < 3; ++p) {
    const double v = std::clamp(std::round(f(p) / o_.scale), -2147483648.0, 2147483647.0);
    c[p] = static_cast<int32_t>(v);
  }
  return c;
}

BlockStream::BlockStream(const BlockOptions& o, const TrueErrors& e, uint64_t seed, uint32_t first_counter)
    : o_(o), model_(o, e, seed), rng_(seed ^ 0x9e3779b97f4a7c15ULL), counter_(first_counter), encoder_(o.format) {}

double BlockStream::FreezeRemainingMs(double t) const { return freeze_until_ > t ? (freeze_until_ - t) * 1000.0 : 0.0; }

void BlockStream::SetBitErrorRate(double per_bit) {
  bit_error_rate_ = std::clamp(per_bit, 0.0, 0.5);
  bits_to_next_error_ = 0;
  if (bit_error_rate_ > 0) bits_to_next_error_ = std::geometric_distribution<uint64_t>(bit_error_rate_)(rng_);
}

void BlockStream::Advance(double t, double alpha, double beta, std::vector<uint8_t>& out) {
  const size_t first_new = out.size();
  if (garbage_rate_ > 0) garbage_budget_ += garbage_rate_ * std::max(0.0, t - last_t_);
  last_t_ = t;
  std::uniform_int_distribution<int> byte(0, 255);
  while (static_cast<double>(next_k_) / o_.sample_rate_hz <= t + 1e-12) {
    const double ts = static_cast<double>(next_k_) / o_.sample_rate_hz;
    ++next_k_;
    if (ts < freeze_until_) {
      ++stats_.frozen_samples;
      continue;
    }
    // Garbage goes between frames, as a line glitch would. A line format's
    // burst ends with the terminator: noise on the idle line that the
    // reader sees as one malformed line, costing no sample.
    const bool burst = garbage_budget_ >= 1.0;
    while (garbage_budget_ >= 1.0) {
      out.push_back(static_cast<uint8_t>(byte(rng_)));
      garbage_budget_ -= 1.0;
      ++stats_.garbage_bytes;
    }
    if (burst && o_.format.encoding == drivers::BlockFormat::Encoding::kLines)
      out.insert(out.end(), o_.format.terminator.begin(), o_.format.terminator.end());
    const Eigen::Vector3d f = model_.Reading(ts, alpha, beta);
    drivers::RawFrame frame;
    frame.counter = counter_++;
    frame.counts = model_.ToCounts(f);
    if (ts < hold_until_ && stats_.samples > 0) frame.counts = last_frame_.counts;
    if (ts < saturate_until_) frame.counts = {2147483647, 2147483647, 2147483647};
    frame.temperature_centi_c = static_cast<int16_t>(std::lround(model_.TemperatureC(ts) * 100.0));
    ++stats_.samples;
    last_frame_ = frame;
    if (drop_remaining_ > 0) {
      --drop_remaining_;
      ++stats_.frames_dropped;
      continue;
    }
    // The encoder rounds and saturates per field type; for the default
    // format that is exactly ToCounts() and the 0.01 degC temperature.
    drivers::SampleValues v;
    v.counter = frame.counter;
    // A held or saturated converter (knobs 118-119) sends the frame's counts
    // as they are (saturation: the encoder clamps to each field's limit).
    const bool stuck = (ts < hold_until_ && stats_.samples > 1) || ts < saturate_until_;
    for (int p = 0; p < 3; ++p) v.counts[p] = stuck ? double(frame.counts[p]) : f(p) / o_.scale;
    v.temperature_c = frame.temperature_centi_c * 0.01;
    v.status = o_.format.validity.present ? o_.format.validity.value : 0;
    const size_t at = out.size();
    encoder_.Encode(v, out);
    if (corrupt_remaining_ > 0) {
      --corrupt_remaining_;
      encoder_.Corrupt(&out[at], out.size() - at);
      ++stats_.frames_corrupted;
    }
    ++stats_.frames_sent;
  }
  if (garbage_rate_ == 0) garbage_budget_ = 0;
  if (bit_error_rate_ > 0) {
    // The bits of this call's bytes, in order; the gap to the next error is
    // geometric, so errors are independent whatever the batch size.
    uint64_t bits = 8 * (out.size() - first_new);
    uint64_t at = 0;  // bit index from first_new
    while (bits_to_next_error_ < bits - at) {
      at += bits_to_next_error_;
      out[first_new + at / 8] ^= static_cast<uint8_t>(1u << (at % 8));
      ++stats_.bits_flipped;
      ++at;
      bits_to_next_error_ = std::geometric_distribution<uint64_t>(bit_error_rate_)(rng_);
    }
    bits_to_next_error_ -= bits - at;
  }
}

}  // namespace standcal::sim
