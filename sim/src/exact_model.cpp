#include "standcal/sim/exact_model.hpp"
#include "standcal/estimator/measurement_model.hpp"
#include "standcal/estimator/model.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

namespace standcal::sim {

// MODEL.md §8's frame rotations are the estimator's (one definition).
Eigen::Matrix3d Rx(double t) { return estimator::FrameRotationX(t); }
Eigen::Matrix3d Ry(double t) { return estimator::FrameRotationY(t); }
Eigen::Matrix3d Rz(double t) { return estimator::FrameRotationZ(t); }
Eigen::Matrix3d Skew(const Eigen::Vector3d& v) { return estimator::CrossMatrix(v); }
Eigen::Matrix3d ExpSkew(const Eigen::Vector3d& w) { return estimator::RotationFromVector(w); }

Eigen::Matrix3d TrueErrors::Gamma(const Eigen::Vector3d& f_z) const {
  Eigen::Matrix3d G = gamma_offdiag;
  for (int p = 0; p < 3; ++p) G(p, p) = f_z(p) > 0 ? gamma_plus(p) : gamma_minus(p);
  return G;
}
Eigen::Matrix3d TrueErrors::GammaPlus() const {
  Eigen::Matrix3d G = gamma_offdiag;
  for (int p = 0; p < 3; ++p) G(p, p) = gamma_plus(p);
  return G;
}
Eigen::Matrix3d TrueErrors::GammaMinus() const {
  Eigen::Matrix3d G = gamma_offdiag;
  for (int p = 0; p < 3; ++p) G(p, p) = gamma_minus(p);
  return G;
}

TrueErrors ErrorsFromOptions(const SimOptions& o) { return ErrorsFromOptions(o, 0); }

TrueErrors ErrorsFromOptions(const SimOptions& o, size_t block) {
  const BlockOptions& b = o.Block(block);
  TrueErrors e;
  e.kappa = o.stand.kappa;
  e.alpha_star = o.stand.alpha_star;
  e.epsilon = o.stand.epsilon;
  e.dalpha = o.stand.dalpha;
  e.dbeta = o.stand.dbeta;
  e.Q = b.Q;
  e.gamma_plus = b.gamma_plus;
  e.gamma_minus = b.gamma_minus;
  e.gamma_offdiag = b.gamma_offdiag;
  for (int p = 0; p < 3; ++p) e.gamma_offdiag(p, p) = 0;
  e.vartheta = b.vartheta;
  e.bias = b.bias;
  e.g = o.gravity.g;
  e.g_model = o.gravity.g_model;
  return e;
}

double TurnedAlpha(const TrueErrors& e, double a) { return a - e.dalpha + e.alpha_star; }
double TurnedBeta(const TrueErrors& e, double b) { return b - e.dbeta; }
double AlphaReading(const TrueErrors& e, double a) { return a + e.dalpha - e.alpha_star; }
double BetaReading(const TrueErrors& e, double b) { return b + e.dbeta; }

Eigen::Vector3d TrueSpecificForce(const TrueErrors& e, double alpha, double beta) {
  const Eigen::Vector3d up(-std::sin(e.kappa), 0.0, std::cos(e.kappa));
  const Eigen::Vector3d f_f = e.g * (Rz(beta) * Ry(e.epsilon) * Rx(alpha) * up);
  return ExpSkew(-e.vartheta) * e.Q * f_f;
}

Eigen::Vector3d ExactReadingFromForce(const TrueErrors& e, const Eigen::Vector3d& f_z) {
  return (Eigen::Matrix3d::Identity() + e.Gamma(f_z)) * f_z + e.bias;
}

Eigen::Vector3d ExactReading(const TrueErrors& e, double alpha_reading, double beta_reading) {
  return ExactReadingFromForce(e, TrueSpecificForce(e, TurnedAlpha(e, alpha_reading), TurnedBeta(e, beta_reading)));
}

Eigen::Vector3d ExactMeasurement(const TrueErrors& e, double alpha_reading, double beta_reading) {
  const Eigen::Vector3d m = estimator::NominalForce(alpha_reading, beta_reading);
  return (ExactReading(e, alpha_reading, beta_reading) - e.g_model * e.Q * m) / e.g_model;
}

estimator::Vector18 TrueParameterVector(const TrueErrors& e) {
  using estimator::OffDiagonalIndex;
  using estimator::ScaleIndex;
  estimator::Vector18 x = estimator::Vector18::Zero();
  x(0) = e.kappa;
  x(1) = e.dalpha - e.alpha_star;
  x(2) = e.epsilon;
  const double dg_rel = (e.g_model - e.g) / e.g_model;
  const Eigen::Vector3d theta = e.vartheta - e.dbeta * e.Q.col(2);
  const Eigen::Matrix3d minus_skew = -Skew(theta);
  for (int p = 0; p < 3; ++p) {
    x(ScaleIndex(p, true)) = e.gamma_plus(p) - dg_rel;
    x(ScaleIndex(p, false)) = e.gamma_minus(p) - dg_rel;
    for (int j = 0; j < 3; ++j)
      if (j != p) x(OffDiagonalIndex(p, j)) = e.gamma_offdiag(p, j) + minus_skew(p, j);
    x(estimator::BiasIndex(p)) = e.bias(p) / e.g_model;
  }
  return x;
}

// The estimator's exact parameters for these physical errors
// (estimator/measurement_model.hpp): the whole block matrix
// M± = (g/ĝ)(I + Γ±)·exp(−[ϑ]ₓ)·exp(Δβ[Qe₃]ₓ) split as (I + Γ′±)·exp(−[θ]ₓ) with
// Γ′ lower-triangular (A1: the LQ decomposition) or symmetric (A2: the polar
// decomposition). For a block whose Γ has the convention's structure this is
// exactly Γ′ = (g/ĝ)(I + Γ) − I and θ = the composite rotation; otherwise the
// convention decides how Γ's other part is read (as a rotation).
estimator::Vector18 ExactTargets(const TrueErrors& e, estimator::Convention c) {
  const double k = e.g / e.g_model;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d Rm = ExpSkew(-e.vartheta) * ExpSkew(e.dbeta * e.Q.col(2));
  const Eigen::Matrix3d M = k * (I + e.GammaPlus()) * Rm;
  Eigen::Matrix3d L, R;
  if (c == estimator::Convention::kA1) {
    // Mᵀ = Q_r R_r  ⇒  M = R_rᵀ Q_rᵀ; signs so that L has a positive diagonal.
    const Eigen::HouseholderQR<Eigen::Matrix3d> qr(M.transpose());
    const Eigen::Matrix3d Qr = qr.householderQ();
    const Eigen::Matrix3d Rr = qr.matrixQR().triangularView<Eigen::Upper>();
    Eigen::Matrix3d D = Eigen::Matrix3d::Zero();
    for (int i = 0; i < 3; ++i) D(i, i) = Rr(i, i) < 0 ? -1.0 : 1.0;
    L = Rr.transpose() * D;
    R = D * Qr.transpose();
  } else {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(M * M.transpose());
    L = es.eigenvectors() * es.eigenvalues().cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();
    R = L.inverse() * M;
  }
  estimator::ExactParameters p;
  p.v << e.kappa, e.dalpha - e.alpha_star, e.epsilon;
  for (int q = 0; q < 3; ++q) {
    p.scale_plus(q) = L(q, q) - 1.0;
    p.scale_minus(q) = L(q, q) - 1.0 + k * (e.gamma_minus(q) - e.gamma_plus(q));
    p.w(q) = e.bias(q) / e.g_model;
  }
  p.misalignment = L - Eigen::Matrix3d(L.diagonal().asDiagonal());
  if (c == estimator::Convention::kA1) p.misalignment.triangularView<Eigen::StrictlyUpper>().setZero();
  p.theta = -estimator::VectorFromRotation(R);
  return estimator::ExactMeasurementModel(c, e.Q).ToTargets(p);
}

std::optional<double> Truth::Target(estimator::Convention c, const std::string& name) const {
  const auto& list = c == estimator::Convention::kA1 ? targets_a1 : targets_a2;
  for (const auto& t : list)
    if (t.name == name) return t.value;
  return std::nullopt;
}

Truth ComputeTruth(const TrueErrors& e) {
  Truth t;
  t.errors = e;
  t.x = TrueParameterVector(e);
  const auto& names = estimator::ParameterNames();
  for (int i = 0; i < estimator::kNumParameters; ++i) t.parameters.push_back({names[i], t.x(i), ""});
  for (auto c : {estimator::Convention::kA1, estimator::Convention::kA2}) {
    auto& out = c == estimator::Convention::kA1 ? t.targets_a1 : t.targets_a2;
    auto& first = c == estimator::Convention::kA1 ? t.first_order_a1 : t.first_order_a2;
    const estimator::Vector18 exact = ExactTargets(e, c);
    const auto targets = estimator::Targets(c);
    for (size_t k = 0; k < targets.size(); ++k) {
      out.push_back({targets[k].name, exact(long(k)), targets[k].unit});
      first.push_back({targets[k].name, targets[k].a.dot(t.x), targets[k].unit});
    }
  }
  return t;
}

namespace {
std::string Num(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}
std::string Vec(const Eigen::Vector3d& v) { return "[" + Num(v(0)) + ", " + Num(v(1)) + ", " + Num(v(2)) + "]"; }
std::string Mat(const Eigen::Matrix3d& m, const std::string& indent) {
  std::string s;
  for (int r = 0; r < 3; ++r) s += "\n" + indent + "- " + Vec(m.row(r).transpose());
  return s;
}
}  // namespace

std::string TruthToYaml(const Truth& t, const std::vector<std::pair<std::string, std::string>>& header) {
  const TrueErrors& e = t.errors;
  std::ostringstream y;
  y << "# standsim truth: physical errors (angles rad, accelerations m/s^2) and the\n"
       "# matching estimator parameter vector x and targets a^T x (MODEL.md section 8).\n";
  for (const auto& [k, v] : header) y << k << ": " << v << "\n";
  y << "physical:\n";
  y << "  kappa: " << Num(e.kappa) << "\n";
  y << "  alpha_star: " << Num(e.alpha_star) << "\n";
  y << "  epsilon: " << Num(e.epsilon) << "\n";
  y << "  dalpha: " << Num(e.dalpha) << "\n";
  y << "  dbeta: " << Num(e.dbeta) << "\n";
  y << "  Q:" << Mat(e.Q, "    ") << "\n";
  y << "  Gamma:\n";
  y << "    plus:" << Mat(e.GammaPlus(), "      ") << "\n";
  y << "    minus:" << Mat(e.GammaMinus(), "      ") << "\n";
  y << "  gamma_plus: " << Vec(e.gamma_plus) << "\n";
  y << "  gamma_minus: " << Vec(e.gamma_minus) << "\n";
  y << "  vartheta: " << Vec(e.vartheta) << "\n";
  y << "  theta: " << Vec(e.vartheta - e.dbeta * e.Q.col(2)) << "  # vartheta - dbeta Q e3\n";
  y << "  bias: " << Vec(e.bias) << "  # m/s^2\n";
  y << "  bias_normalised: " << Vec(e.bias / e.g_model) << "  # / g_model\n";
  y << "  g: " << Num(e.g) << "\n";
  y << "  g_model: " << Num(e.g_model) << "\n";
  y << "  dg_over_g_model: " << Num((e.g_model - e.g) / e.g_model) << "\n";
  y << "x:\n";
  for (const auto& p : t.parameters) y << "  " << p.name << ": " << Num(p.value) << "\n";
  y << "# targets: the estimator's exact parameters (docs/simulator.md §Truth): what an\n"
       "# exact estimate is compared with. targets_first_order: a^T x, MODEL.md section 8's\n"
       "# first-order form of the same; the two differ by second-order terms.\n";
  for (const char* section : {"targets", "targets_first_order"}) {
    const bool exact = std::string(section) == "targets";
    y << section << ":\n";
    for (auto c : {estimator::Convention::kA1, estimator::Convention::kA2}) {
      y << "  " << estimator::ToString(c) << ":\n";
      const bool a1 = c == estimator::Convention::kA1;
      for (const auto& v : exact ? (a1 ? t.targets_a1 : t.targets_a2) : (a1 ? t.first_order_a1 : t.first_order_a2))
        y << "    " << v.name << ": " << Num(v.value) << "\n";
    }
  }
  y << "units:\n";
  for (const auto& v : t.targets_a1) y << "  " << v.name << ": \"" << v.unit << "\"\n";
  return y.str();
}

std::string TruthToYaml(const std::vector<Truth>& truths,
                        const std::vector<std::pair<std::string, std::string>>& header,
                        const std::vector<std::vector<std::pair<std::string, std::string>>>& block_headers) {
  if (truths.empty()) return TruthToYaml(Truth{}, header);
  std::string y = TruthToYaml(truths[0], header);
  y += "# blocks: every block on the fixture, in the order of the simulator's blocks: (blocks[0] is the\n"
       "# first block, as above): the stand's errors are shared; Q and the block's own errors are not.\n"
       "blocks:\n";
  for (size_t i = 0; i < truths.size(); ++i) {
    y += "  - index: " + std::to_string(i) + "\n";
    if (i < block_headers.size())
      for (const auto& [k, v] : block_headers[i]) y += "    " + k + ": " + v + "\n";
    std::istringstream body(TruthToYaml(truths[i]));
    for (std::string line; std::getline(body, line);)
      if (!line.empty() && line[0] != '#') y += "    " + line + "\n";
  }
  return y;
}

std::string TruthFileYaml(const SimOptions& o) {
  std::vector<Truth> truths;
  std::vector<std::vector<std::pair<std::string, std::string>>> block_headers;
  for (size_t i = 0; i < o.BlockCount(); ++i) {
    truths.push_back(ComputeTruth(ErrorsFromOptions(o, i)));
    block_headers.push_back({{"gamma_structure", ToString(o.Block(i).gamma_structure)}});
  }
  return TruthToYaml(truths, {{"seed", std::to_string(o.seed)}, {"gamma_structure", ToString(o.block.gamma_structure)}},
                     block_headers);
}

}  // namespace standcal::sim
