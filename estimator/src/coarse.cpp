// Coarse calibration (MODEL.md §7.3, the paper's §5): before the fine,
// linearised estimation, fit per-axis scale factors s_p and biases b_p with a
// nonlinear model that ignores asymmetry and misalignment:
//     |S⁻¹(f̄_i − b)| = ĝ   at every static position i.
// The modulus of the specific force does not depend on the stand's angle
// errors nor on small rotations of the block, so this fit stays valid when the
// scale errors are too large for the linear model of §2. Solved with Ipopt
// (least squares on r_i = |S⁻¹(f̄_i − b)|²/ĝ² − 1, quasi-Newton Hessian).
#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "standcal/estimator/estimates.hpp"

namespace standcal::estimator {
namespace {

constexpr double kCoarseOutlierFloor = 0.02;  // fractions of ĝ (see FitCoarseCalibration)

using Ipopt::Index;
using Ipopt::Number;

class ModulusFit : public Ipopt::TNLP {
 public:
  ModulusFit(std::vector<Eigen::Vector3d> readings, double g) : f_(std::move(readings)), g_(g) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = 6;
    m = 0;
    nnz_jac = 0;
    nnz_h = 0;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index, Number* xl, Number* xu, Index, Number*, Number*) override {
    for (int p = 0; p < 3; ++p) {
      xl[p] = 0.5;
      xu[p] = 1.5;
      xl[3 + p] = -0.5 * g_;
      xu[3 + p] = 0.5 * g_;
    }
    return true;
  }
  bool get_starting_point(Index, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    for (int p = 0; p < 3; ++p) {
      x[p] = 1.0;
      x[3 + p] = 0.0;
    }
    return true;
  }
  double Residual(const Number* x, size_t i) const {
    double sum = 0;
    for (int p = 0; p < 3; ++p) {
      const double u = (f_[i](p) - x[3 + p]) / x[p];
      sum += u * u;
    }
    return sum / (g_ * g_) - 1.0;
  }
  bool eval_f(Index, const Number* x, bool, Number& obj) override {
    obj = 0;
    for (size_t i = 0; i < f_.size(); ++i) obj += std::pow(Residual(x, i), 2);
    return true;
  }
  bool eval_grad_f(Index, const Number* x, bool, Number* grad) override {
    for (int k = 0; k < 6; ++k) grad[k] = 0;
    for (size_t i = 0; i < f_.size(); ++i) {
      const double r = Residual(x, i);
      for (int p = 0; p < 3; ++p) {
        const double e = f_[i](p) - x[3 + p];
        grad[p] += 2 * r * (-2 * e * e / (x[p] * x[p] * x[p] * g_ * g_));
        grad[3 + p] += 2 * r * (-2 * e / (x[p] * x[p] * g_ * g_));
      }
    }
    return true;
  }
  bool eval_g(Index, const Number*, bool, Index, Number*) override { return true; }
  bool eval_jac_g(Index, const Number*, bool, Index, Index, Index*, Index*, Number*) override { return true; }
  void finalize_solution(Ipopt::SolverReturn status, Index, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
    for (int k = 0; k < 6; ++k) x_[k] = x[k];
  }

  Ipopt::SolverReturn status_ = Ipopt::INTERNAL_ERROR;
  double x_[6] = {1, 1, 1, 0, 0, 0};

 private:
  std::vector<Eigen::Vector3d> f_;
  double g_;
};

}  // namespace

CoarseCalibration FitCoarseCalibration(const std::vector<PositionMeasurement>& positions, double g_model,
                                       const CoarseOptions& options) {
  CoarseCalibration c;
  if (positions.size() < 6) {
    c.message = "coarse calibration skipped: fewer than 6 positions";
    return c;
  }
  std::vector<Eigen::Vector3d> readings;
  for (const auto& p : positions) readings.push_back(p.mean_reading);
  Ipopt::SmartPtr<ModulusFit> fit = new ModulusFit(readings, g_model);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetStringValue("hessian_approximation", "limited-memory");
  app->Options()->SetNumericValue("tol", 1e-14);
  app->Options()->SetIntegerValue("max_iter", 500);
  Ipopt::ApplicationReturnStatus status = app->Initialize();
  if (status == Ipopt::Solve_Succeeded) status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(fit));
  if (status != Ipopt::Solve_Succeeded && status != Ipopt::Solved_To_Acceptable_Level &&
      status != Ipopt::Maximum_Iterations_Exceeded) {
    c.message = "coarse calibration fit failed (Ipopt status " + std::to_string(int(status)) + ")";
    return c;
  }
  c.fitted = true;
  for (int p = 0; p < 3; ++p) {
    c.scale(p) = fit->x_[p];
    c.bias(p) = fit->x_[3 + p];
  }
  double ss = 0;
  for (size_t i = 0; i < readings.size(); ++i) {
    // |S⁻¹(f̄ − b)|/ĝ − 1 (Residual is |·|²/ĝ² − 1).
    const double r = std::sqrt(std::max(0.0, 1.0 + fit->Residual(fit->x_, i))) - 1.0;
    c.residuals.push_back(r);
    ss += r * r;
  }
  c.rms_residual = std::sqrt(ss / readings.size());
  // A gross error screen. The modulus model ignores asymmetry and the
  // symmetric part of the misalignments, which change |f| to first order —
  // up to a few 1e-3 for a block at the a-priori bounds — so a residual only
  // marks an outlier when it is 2 % of ĝ away from the median and ten robust
  // standard deviations from it. Errors below that are the exact consistency
  // test's (consistency_test.hpp).
  {
    std::vector<double> sorted = c.residuals;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted[sorted.size() / 2];
    std::vector<double> dev;
    for (double r : c.residuals) dev.push_back(std::abs(r - median));
    std::vector<double> dev_sorted = dev;
    std::sort(dev_sorted.begin(), dev_sorted.end());
    const double robust_sd = 1.4826 * dev_sorted[dev_sorted.size() / 2];
    const double limit = std::max(kCoarseOutlierFloor, 10 * robust_sd);
    for (size_t i = 0; i < dev.size(); ++i)
      if (dev[i] > limit && (c.outlier < 0 || dev[i] > std::abs(c.outlier_residual - median))) {
        c.outlier = int(i);
        c.outlier_residual = c.residuals[i];
      }
  }
  const double worst = (c.scale - Eigen::Vector3d::Ones()).cwiseAbs().maxCoeff();
  c.needed = options.force || worst > options.scale_threshold;
  c.message = fmt::format(
      "coarse calibration {}: scale errors {:.3g}, {:.3g}, {:.3g} (threshold {:.3g}), biases {:.3g}, {:.3g}, "
      "{:.3g}",
      c.needed ? "applied" : "not needed", c.scale(0) - 1, c.scale(1) - 1, c.scale(2) - 1, options.scale_threshold,
      c.bias(0) / g_model, c.bias(1) / g_model, c.bias(2) / g_model);
  return c;
}

}  // namespace standcal::estimator
