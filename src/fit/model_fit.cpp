#include "concal/fit/model_fit.hpp"

#include <ceres/ceres.h>
#include <fmt/format.h>
#include <glog/logging.h>
#include <Eigen/Dense>
#include <algorithm>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <numbers>
#include <numeric>

#include "concal/analytic/errors.hpp"

namespace concal::fit {

using analytic::ModelKind;
using analytic::RheologyLaw;

std::string_view to_string(Conversion c) {
  return c == Conversion::six_region ? "six-region" : "reiner-riwlin";
}

std::optional<Conversion> conversion_from_string(std::string_view name) {
  if (name == "six-region") return Conversion::six_region;
  if (name == "reiner-riwlin") return Conversion::reiner_riwlin;
  return std::nullopt;
}

std::vector<ModelKind> fittable_models() {
  return {ModelKind::bingham, ModelKind::herschel_bulkley, ModelKind::modified_bingham,
          ModelKind::hbp, ModelKind::bi_viscosity};
}

double student_t_975(int dof) {
  return boost::math::quantile(boost::math::students_t(static_cast<double>(dof)), 0.975);
}

double nominal_shear_rate_s(const FitSetup& setup, double speed_rps) {
  if (setup.conversion == Conversion::six_region) {
    return analytic::annulus_shear_rate_s(setup.geometry, speed_rps);
  }
  return analytic::rr_newtonian_inner_shear_rate_s(analytic::coaxial_from_vane(setup.geometry),
                                                   2.0 * std::numbers::pi * speed_rps);
}

double predicted_torque_Nm(const FitSetup& setup, const RheologyLaw<double>& law,
                           double speed_rps) {
  if (setup.conversion == Conversion::six_region) {
    return analytic::vane_torque_Nm(setup.geometry, law, speed_rps);
  }
  return analytic::rr_torque_Nm(analytic::coaxial_from_vane(setup.geometry), law,
                                2.0 * std::numbers::pi * speed_rps);
}

namespace {

// Choices held fixed during a fit (the regularisation of HBP and bi-viscosity).
struct FixedChoices {
  double m_s = 0;
  double critical_rate_s = 0;
};

struct FreeParameter {
  const char* key;
  double lower;
  double upper;
};

constexpr double kInf = std::numeric_limits<double>::infinity();

// Free parameters of each fitted model, in the order of the parameter vector, with their bounds
// (τy ≥ 0, viscosities > 0, 0.1 ≤ n ≤ 3, c ≥ 0).
std::vector<FreeParameter> free_parameters(ModelKind kind) {
  switch (kind) {
    case ModelKind::newtonian:  // not fitted: a vane log of a yield-stress material
      return {};
    case ModelKind::bingham:
      return {{"tau_y_Pa", 0, kInf}, {"mu_p_Pas", 1e-12, kInf}};
    case ModelKind::herschel_bulkley:
      return {{"tau_y_Pa", 0, kInf}, {"K_Pasn", 1e-12, kInf}, {"n", 0.1, 3.0}};
    case ModelKind::modified_bingham:
      return {{"tau_y_Pa", 0, kInf}, {"mu_p_Pas", 1e-12, kInf}, {"c_Pas2", 0, kInf}};
    case ModelKind::hbp:
      return {{"tau_y_Pa", 0, kInf}, {"mu_Pasn", 1e-12, kInf}, {"n", 0.1, 3.0}};
    case ModelKind::bi_viscosity:
      return {{"tau_y_Pa", 0, kInf}, {"mu_p_Pas", 1e-12, kInf}};
  }
  return {};
}

// The law from a free-parameter vector. For bi-viscosity μ_max = μp + τy/γ̇_c keeps the critical
// rate at the chosen γ̇_c; the 1e-9 Pa keeps μ_max > μp at τy = 0.
// N is the length of p (2 or 3); a third parameter is read only where there is one.
template <int N, class T>
RheologyLaw<T> law_from(ModelKind kind, const T* p, const FixedChoices& fixed) {
  static_assert(N == 2 || N == 3);
  RheologyLaw<T> law;
  law.kind = kind;
  law.tau_y_Pa = p[0];
  law.mu = p[1];
  if constexpr (N == 3) {
    if (kind == ModelKind::herschel_bulkley || kind == ModelKind::hbp) law.n = p[2];
    if (kind == ModelKind::modified_bingham) law.c_Pas2 = p[2];
  }
  if (kind == ModelKind::hbp) law.m_s = T(fixed.m_s);
  if (kind == ModelKind::bi_viscosity) {
    law.mu_max_Pas = p[1] + (p[0] + T(1e-9)) / T(fixed.critical_rate_s);
  }
  return law;
}

// One plateau's residual through the six-region forward model (automatic derivatives).
template <int N>
struct VaneTorqueResidual {
  VaneTorqueResidual(const analytic::VaneGeometry& geometry, ModelKind kind, FixedChoices fixed,
                     double speed_rps, double torque_Nm)
      : geometry_(geometry),
        kind_(kind),
        fixed_(fixed),
        speed_rps_(speed_rps),
        torque_Nm_(torque_Nm) {}

  template <class T>
  bool operator()(const T* const p, T* residual) const {
    residual[0] = analytic::vane_torque_Nm(geometry_, law_from<N>(kind_, p, fixed_), speed_rps_) -
                  T(torque_Nm_);
    return true;
  }

 private:
  const analytic::VaneGeometry geometry_;
  const ModelKind kind_;
  const FixedChoices fixed_;
  const double speed_rps_;
  const double torque_Nm_;
};

// One plateau's residual through Reiner–Riwlin. T(ω) is a root search, so its derivatives come
// from the implicit function theorem (analytic::rr_torque_derivative) rather than through the
// search, with ∂τ/∂θ from the law's stress template in Jets: one root search and one quadrature of
// all N derivatives per evaluation.
template <int N>
class CoaxialTorqueCost : public ceres::SizedCostFunction<1, N> {
 public:
  CoaxialTorqueCost(const analytic::CoaxialGeometry& geometry, ModelKind kind, FixedChoices fixed,
                    double speed_rps, double torque_Nm)
      : geometry_(geometry),
        kind_(kind),
        fixed_(fixed),
        omega_rad_s_(2.0 * std::numbers::pi * speed_rps),
        torque_Nm_(torque_Nm) {}

  // A trial step can reach parameters for which no torque turns the vane at the speed (the
  // root search gives up): that step is reported as invalid, and LM shortens it.
  bool Evaluate(double const* const* p, double* residual, double** jacobians) const override {
    const auto law = law_from<N>(kind_, p[0], fixed_);
    double torque = 0;
    try {
      torque = analytic::rr_torque_Nm(geometry_, law, omega_rad_s_, last_root_Nm_);
    } catch (const InvalidParameter&) {
      return false;
    }
    residual[0] = torque - torque_Nm_;
    if (!std::isfinite(residual[0])) return false;
    last_root_Nm_ = torque;
    if (!jacobians || !jacobians[0]) return true;
    // All N derivatives in one quadrature: ∂τ/∂θ at a node is one Jet evaluation of the law.
    using J = ceres::Jet<double, N>;
    using Gradient = Eigen::Matrix<double, N, 1>;
    std::array<J, N> q;
    for (int i = 0; i < N; ++i) q[i] = J(p[0][i], i);
    const auto jet_law = law_from<N>(kind_, q.data(), fixed_);
    const Gradient gradient = analytic::rr_torque_derivative(
        geometry_, law, torque,
        [&](double rate) -> Gradient { return stress(jet_law, J(rate)).v; });
    for (int i = 0; i < N; ++i) {
      jacobians[0][i] = gradient[i];
      if (!std::isfinite(jacobians[0][i])) return false;  // nothing sheared: T does not move
    }
    return true;
  }

 private:
  const analytic::CoaxialGeometry geometry_;
  const ModelKind kind_;
  const FixedChoices fixed_;
  const double omega_rad_s_;
  const double torque_Nm_;
  // The root of the last evaluation, where the next root search starts: LM's steps are small,
  // so Newton needs one or two quadratures instead of four or five from the measured torque.
  // Ceres evaluates one residual block from one thread at a time.
  mutable double last_root_Nm_ = torque_Nm_;
};

template <int N>
ceres::CostFunction* make_cost(const FitSetup& setup, ModelKind kind, const FixedChoices& fixed,
                               const PlateauPoint& point) {
  if (setup.conversion == Conversion::six_region) {
    return new ceres::AutoDiffCostFunction<VaneTorqueResidual<N>, 1, N>(
        new VaneTorqueResidual<N>(setup.geometry, kind, fixed, point.speed_rps, point.torque_Nm));
  }
  return new CoaxialTorqueCost<N>(analytic::coaxial_from_vane(setup.geometry), kind, fixed,
                                  point.speed_rps, point.torque_Nm);
}

// A solve's iterations in all, and in each pass between which parameters on a bound are held or
// released (solve_from).
constexpr int kMaxIterations = 500;
constexpr int kPassIterations = 10;

// Which parameters sit on one of their bounds.
std::vector<int> on_a_bound(const std::vector<double>& p,
                            const std::vector<FreeParameter>& bounds) {
  std::vector<int> out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p[i] <= bounds[i].lower || p[i] >= bounds[i].upper) out.push_back(static_cast<int>(i));
  }
  return out;
}

// Whether the cost's gradient points out of the box at each held parameter: moving it off its
// bound would raise the cost, so the bound is where it belongs.
bool held_by_the_gradient(ceres::Problem& problem, const std::vector<double>& p,
                          const std::vector<int>& held, const std::vector<FreeParameter>& bounds) {
  double cost = 0;
  std::vector<double> gradient;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, &gradient, nullptr);
  for (int i : held) {
    const bool at_lower = p[i] <= bounds[i].lower;
    if (at_lower ? gradient[i] < 0 : gradient[i] > 0) return false;
  }
  return true;
}

struct Attempt {
  std::unique_ptr<ceres::Problem> problem;
  std::vector<double> p;  // owned storage of the parameter block
  ceres::Solver::Summary summary;
};

// One Levenberg–Marquardt solve from a starting point. `p` must outlive the problem.
std::unique_ptr<Attempt> solve_from(const std::vector<PlateauPoint>& points, const FitSetup& setup,
                                    ModelKind kind, const FixedChoices& fixed,
                                    std::vector<double> start, double robust_scale) {
  auto attempt = std::make_unique<Attempt>();
  attempt->p = std::move(start);
  attempt->problem = std::make_unique<ceres::Problem>();
  double* p = attempt->p.data();
  const int n = static_cast<int>(attempt->p.size());
  for (const PlateauPoint& point : points) {
    ceres::CostFunction* cost =
        n == 2 ? make_cost<2>(setup, kind, fixed, point) : make_cost<3>(setup, kind, fixed, point);
    ceres::LossFunction* loss = setup.robust_loss ? new ceres::CauchyLoss(robust_scale) : nullptr;
    attempt->problem->AddResidualBlock(cost, loss, p);
  }
  const auto bounds = free_parameters(kind);
  for (int i = 0; i < n; ++i) {
    attempt->problem->SetParameterLowerBound(p, i, bounds[i].lower);
    if (std::isfinite(bounds[i].upper))
      attempt->problem->SetParameterUpperBound(p, i, bounds[i].upper);
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  // Automatic derivatives are exact, so LM may run to 1e-14. Reiner–Riwlin's fits stop at 1e-10:
  // on the bench log they print the same parameters as at 1e-14, which takes twice as long (each
  // evaluation is a root search).
  const bool root_search = setup.conversion == Conversion::reiner_riwlin;
  options.function_tolerance = root_search ? 1e-10 : 1e-14;
  options.parameter_tolerance = root_search ? 1e-10 : 1e-14;
  options.gradient_tolerance = root_search ? 1e-12 : 1e-16;
  options.num_threads = 1;
  // Levenberg–Marquardt projects each step onto the bounds, so a fit whose optimum lies on one
  // (n at 3, c or μp at 0: the bench log's Herschel–Bulkley, HBP and modified Bingham) crawls along
  // it, each step a fraction of what the model predicts. The solve runs in passes: parameters
  // that start on a bound, or sit on one after a pass that has not converged, are held there for
  // the next pass while the rest converge; a converged pass releases them unless the gradient
  // holds them on the bound (the optimum's condition there), and the next pass runs with all of
  // them free. Each pass starts from the trust region the last one ended with.
  auto on_bound = [&] {
    std::vector<int> out = on_a_bound(attempt->p, bounds);
    if (static_cast<int>(out.size()) == n) out.clear();
    return out;
  };
  std::vector<int> held = on_bound();
  options.max_num_iterations = kPassIterations;
  for (int pass = 0; pass < kMaxIterations / kPassIterations; ++pass) {
    attempt->problem->SetManifold(p, held.empty() ? nullptr : new ceres::SubsetManifold(n, held));
    ceres::Solve(options, attempt->problem.get(), &attempt->summary);
    attempt->problem->SetManifold(p, nullptr);
    if (!attempt->summary.iterations.empty()) {
      options.initial_trust_region_radius = attempt->summary.iterations.back().trust_region_radius;
    }
    if (attempt->summary.termination_type == ceres::NO_CONVERGENCE) {
      held = on_bound();
      continue;
    }
    if (attempt->summary.termination_type != ceres::CONVERGENCE || held.empty() ||
        held_by_the_gradient(*attempt->problem, attempt->p, held, bounds)) {
      break;
    }
    held.clear();
  }
  return attempt;
}

// Linear least squares y = a + b x.
std::pair<double, double> linear_fit(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / n;
  const double my = std::accumulate(y.begin(), y.end(), 0.0) / n;
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  const double b = sxx > 0 ? sxy / sxx : 0.0;
  return {my - b * mx, b};
}

struct BinghamGuess {
  double tau_y_Pa;
  double mu_p_Pas;
  double residual_scale_Nm;  // robust scale of the linear fit's residuals
};

// A Bingham estimate from a straight line through T(N): exact for the six-region model (T is
// linear in τy, μp), the fully-sheared formula for Reiner–Riwlin.
BinghamGuess initial_bingham(const std::vector<PlateauPoint>& points, const FitSetup& setup) {
  std::vector<double> speed, torque;
  for (const auto& p : points) {
    speed.push_back(p.speed_rps);
    torque.push_back(p.torque_Nm);
  }
  const auto [a, b] = linear_fit(speed, torque);
  const double mean_torque =
      std::accumulate(torque.begin(), torque.end(), 0.0) / static_cast<double>(torque.size());
  const double intercept = std::max(a, 0.05 * mean_torque);
  const double slope = std::max(b, 1e-3 * mean_torque);
  BinghamGuess guess{};
  if (setup.conversion == Conversion::six_region) {
    guess.tau_y_Pa = intercept / analytic::yield_torque_coefficient_m3(setup.geometry);
    guess.mu_p_Pas = slope / (2.0 * std::numbers::pi *
                              analytic::consistency_torque_coefficient(setup.geometry, 1.0));
  } else {
    const auto g = analytic::coaxial_from_vane(setup.geometry);
    const double alpha = (1.0 / (g.inner_radius_m * g.inner_radius_m) -
                          1.0 / (g.outer_radius_m * g.outer_radius_m)) /
                         (4.0 * std::numbers::pi * g.height_m);
    const double beta = std::log(g.outer_radius_m / g.inner_radius_m);
    guess.mu_p_Pas = slope / (2.0 * std::numbers::pi) * alpha;
    guess.tau_y_Pa = intercept * alpha / beta;
  }
  std::vector<double> abs_residual;
  for (std::size_t i = 0; i < speed.size(); ++i)
    abs_residual.push_back(std::abs(torque[i] - a - b * speed[i]));
  std::sort(abs_residual.begin(), abs_residual.end());
  guess.residual_scale_Nm =
      std::max(1.4826 * abs_residual[abs_residual.size() / 2], 1e-6 * mean_torque);
  return guess;
}

// Starting points: the Bingham line, and for power laws several n with K matched at the median
// nominal shear rate so that every start passes near the data.
std::vector<std::vector<double>> starting_points(ModelKind kind, const BinghamGuess& g,
                                                 double median_rate_s) {
  switch (kind) {
    case ModelKind::newtonian:
      return {};
    case ModelKind::bingham:
    case ModelKind::bi_viscosity:
      return {{g.tau_y_Pa, g.mu_p_Pas}, {0.5 * g.tau_y_Pa, 1.5 * g.mu_p_Pas}};
    case ModelKind::modified_bingham:
      return {{g.tau_y_Pa, g.mu_p_Pas, 0.0},
              {g.tau_y_Pa, 0.5 * g.mu_p_Pas, 0.5 * g.mu_p_Pas / median_rate_s}};
    case ModelKind::herschel_bulkley:
    case ModelKind::hbp: {
      std::vector<std::vector<double>> starts;
      for (double n : {1.0, 0.6, 1.8}) {
        starts.push_back({g.tau_y_Pa, g.mu_p_Pas * std::pow(median_rate_s, 1.0 - n), n});
      }
      return starts;
    }
  }
  return {};
}

// Which parameters a (column-scaled) Jacobian cannot determine: the large components of its
// right singular vectors whose singular value is below 1e-8 of the largest.
std::vector<int> null_space_parameters(const Eigen::MatrixXd& jacobian, bool force_smallest) {
  Eigen::MatrixXd scaled = jacobian;
  for (Eigen::Index j = 0; j < scaled.cols(); ++j) {
    const double norm = scaled.col(j).norm();
    if (norm > 0) scaled.col(j) /= norm;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(scaled, Eigen::ComputeFullV);
  const auto& s = svd.singularValues();
  std::vector<int> out;
  const Eigen::Index cols = scaled.cols();
  for (Eigen::Index k = 0; k < cols; ++k) {
    const double sigma = k < s.size() ? s(k) : 0.0;
    const bool null_direction = sigma < 1e-8 * s(0) || (force_smallest && k == cols - 1);
    if (!null_direction) continue;
    for (Eigen::Index j = 0; j < cols; ++j) {
      if (std::abs(svd.matrixV()(j, k)) > 0.1 &&
          std::find(out.begin(), out.end(), static_cast<int>(j)) == out.end()) {
        out.push_back(static_cast<int>(j));
      }
    }
  }
  // Columns that are identically zero are not identifiable either.
  for (Eigen::Index j = 0; j < cols; ++j) {
    if (!(jacobian.col(j).norm() > 0) &&
        std::find(out.begin(), out.end(), static_cast<int>(j)) == out.end()) {
      out.push_back(static_cast<int>(j));
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

Eigen::MatrixXd jacobian_of(ceres::Problem& problem) {
  double cost = 0;
  ceres::CRSMatrix crs;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, &crs);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) J(r, crs.cols[k]) = crs.values[k];
  }
  return J;
}

double minimum_nominal_rate(const std::vector<PlateauPoint>& points, const FitSetup& setup) {
  double slowest = points.front().speed_rps;
  for (const auto& p : points) slowest = std::min(slowest, p.speed_rps);
  return nominal_shear_rate_s(setup, slowest);
}

// Rounds up to two significant digits, so the automatic choice prints as a plain number.
double round_up_2sig(double x) {
  const double scale = std::pow(10.0, std::floor(std::log10(x)) - 1.0);
  return std::ceil(x / scale - 1e-9) * scale;
}

double slowest_speed(const std::vector<PlateauPoint>& points) {
  double slowest = points.front().speed_rps;
  for (const auto& p : points) slowest = std::min(slowest, p.speed_rps);
  return slowest;
}

// |T_regularised − T_ideal| / T_ideal at the slowest plateau.
double regularisation_error(const std::vector<PlateauPoint>& points, const FitSetup& setup,
                            const RheologyLaw<double>& regularised,
                            const RheologyLaw<double>& ideal) {
  const double speed = slowest_speed(points);
  const double ideal_torque = predicted_torque_Nm(setup, ideal, speed);
  return std::abs(predicted_torque_Nm(setup, regularised, speed) - ideal_torque) / ideal_torque;
}

// The smallest m (×1.5 steps from ln(100)/γ̇_min) whose torque error is below 1 %. In the vane's
// end layers the shear rate falls linearly to 0, so the error decays only like 1/(m·γ̇): m must be
// about 100/γ̇_min, not the 5/γ̇_min that a single shear rate would need.
double automatic_m_s(const std::vector<PlateauPoint>& points, const FitSetup& setup,
                     const BinghamGuess& guess) {
  RheologyLaw<double> ideal;
  ideal.kind = ModelKind::herschel_bulkley;
  ideal.tau_y_Pa = guess.tau_y_Pa;
  ideal.mu = guess.mu_p_Pas;
  RheologyLaw<double> regularised = ideal;
  regularised.kind = ModelKind::hbp;
  regularised.m_s = std::log(100.0) / minimum_nominal_rate(points, setup);
  while (regularisation_error(points, setup, regularised, ideal) > 0.01 && regularised.m_s < 1e7) {
    regularised.m_s *= 1.5;
  }
  return round_up_2sig(regularised.m_s);
}

// The largest γ̇_c (halving from γ̇_min/100) whose torque error against Bingham is below 1 %.
double automatic_critical_rate_s(const std::vector<PlateauPoint>& points, const FitSetup& setup,
                                 const BinghamGuess& guess) {
  RheologyLaw<double> ideal;
  ideal.kind = ModelKind::bingham;
  ideal.tau_y_Pa = guess.tau_y_Pa;
  ideal.mu = guess.mu_p_Pas;
  double rate = 0.01 * minimum_nominal_rate(points, setup);
  for (int i = 0; i < 60; ++i) {
    RheologyLaw<double> regularised = ideal;
    regularised.kind = ModelKind::bi_viscosity;
    regularised.mu_max_Pas = ideal.mu + (ideal.tau_y_Pa + 1e-9) / rate;
    if (regularisation_error(points, setup, regularised, ideal) <= 0.01) break;
    rate *= 0.5;
  }
  return rate;
}

// `herschel_bulkley`: that law's fit of the same log where there is one, HBP's one start (below).
ModelFit fit_one(const std::vector<PlateauPoint>& points, ModelKind kind, const FitSetup& setup,
                 const BinghamGuess& guess, const ModelFit* herschel_bulkley) {
  ModelFit fit;
  fit.model = kind;
  fit.points = static_cast<int>(points.size());
  const auto bounds = free_parameters(kind);
  fit.free_params = static_cast<int>(bounds.size());

  FixedChoices fixed;
  const double slowest_rate = minimum_nominal_rate(points, setup);
  if (kind == ModelKind::hbp) {
    fixed.m_s = setup.hbp_m_s > 0 ? setup.hbp_m_s : automatic_m_s(points, setup, guess);
    fit.notes.push_back(fmt::format(
        "m_s = {:.4g} s held fixed ({}); e^(-m·γ̇) = {:.2g} at the slowest plateau's nominal rate "
        "{:.4g} 1/s",
        fixed.m_s,
        setup.hbp_m_s > 0 ? "given"
                          : "automatic: the regularised torque at the slowest plateau is within "
                            "1 % of Herschel-Bulkley's for the first Bingham estimate",
        std::exp(-fixed.m_s * slowest_rate), slowest_rate));
  }
  if (kind == ModelKind::bi_viscosity) {
    fixed.critical_rate_s = setup.bi_viscosity_critical_rate_s > 0
                                ? setup.bi_viscosity_critical_rate_s
                                : automatic_critical_rate_s(points, setup, guess);
    fit.notes.push_back(fmt::format(
        "critical shear rate {:.4g} 1/s held fixed ({}); mu_max_Pas = mu_p + tau_y/rate follows",
        fixed.critical_rate_s,
        setup.bi_viscosity_critical_rate_s > 0
            ? "given"
            : "automatic: the torque at the slowest plateau is within 1 % of Bingham's"));
  }

  std::vector<double> rates;
  for (const auto& p : points) rates.push_back(nominal_shear_rate_s(setup, p.speed_rps));
  std::sort(rates.begin(), rates.end());
  const double median_rate = rates[rates.size() / 2];

  std::vector<std::vector<double>> starts = starting_points(kind, guess, median_rate);
  if (kind == ModelKind::hbp && herschel_bulkley) {
    // HBP is Herschel–Bulkley with a regularisation held within 1 % of it at the slowest plateau
    // (automatic_m_s), so the Herschel–Bulkley optimum is a start next to HBP's: one solve instead
    // of three starts (whose Papanastasiou torques cost an exponential and a power per node).
    starts = {{herschel_bulkley->params[0].value, herschel_bulkley->params[1].value,
               herschel_bulkley->params[2].value}};
  }
  for (auto& start : starts) {
    for (std::size_t i = 0; i < start.size(); ++i) {
      start[i] = std::clamp(start[i], bounds[i].lower, bounds[i].upper);
    }
  }
  if (setup.conversion == Conversion::reiner_riwlin && starts.size() > 1) {
    // The starts compete under the six-region conversion, whose torque is closed-form, and the
    // Reiner–Riwlin solve, a root search of quadratures per residual, runs once from the winner:
    // the two conversions share the law and differ by the gap's shape, so the winner lies near
    // the Reiner–Riwlin optimum (on the bench log the five fits land on the answers of a
    // Reiner–Riwlin solve from every start within 2e-6 of each parameter, in 13 % of the time).
    FitSetup six = setup;
    six.conversion = Conversion::six_region;
    std::unique_ptr<Attempt> six_best;
    for (const auto& start : starts) {
      auto attempt = solve_from(points, six, kind, fixed, start, guess.residual_scale_Nm);
      if (!attempt->summary.IsSolutionUsable()) continue;
      if (!six_best || attempt->summary.final_cost < six_best->summary.final_cost) {
        six_best = std::move(attempt);
      }
    }
    if (six_best) {
      std::vector<double> p = six_best->p;
      for (std::size_t i = 0; i < p.size(); ++i) {
        p[i] = std::clamp(p[i], bounds[i].lower, bounds[i].upper);
      }
      starts = {p};
    }
  }
  std::unique_ptr<Attempt> best;
  for (auto start : starts) {
    auto attempt = solve_from(points, setup, kind, fixed, start, guess.residual_scale_Nm);
    if (!attempt->summary.IsSolutionUsable()) continue;
    if (!best || attempt->summary.final_cost < best->summary.final_cost) best = std::move(attempt);
  }
  if (!best) {
    fit.converged = false;
    fit.message = "no starting point gave a usable solution";
    return fit;
  }
  fit.converged = best->summary.termination_type == ceres::CONVERGENCE;
  fit.message = best->summary.message;
  const std::vector<double>& p = best->p;
  fit.law = fit.free_params == 2 ? law_from<2>(kind, p.data(), fixed)
                                 : law_from<3>(kind, p.data(), fixed);

  double ssr = 0, mean = 0;
  for (const auto& point : points) mean += point.torque_Nm;
  mean /= static_cast<double>(points.size());
  double sst = 0;
  for (const auto& point : points) {
    const double predicted = predicted_torque_Nm(setup, fit.law, point.speed_rps);
    fit.predicted_torque_Nm.push_back(predicted);
    ssr += (predicted - point.torque_Nm) * (predicted - point.torque_Nm);
    sst += (point.torque_Nm - mean) * (point.torque_Nm - mean);
  }
  const double n = static_cast<double>(points.size());
  const double k = static_cast<double>(fit.free_params);
  fit.rmse_Nm = std::sqrt(ssr / n);
  fit.r2 = sst > 0 ? 1.0 - ssr / sst : 0.0;
  // A perfect fit has SSR = 0 and AIC = −∞: floor SSR at the rounding level of the torques.
  const double ssr_floor = std::max(ssr, n * std::pow(1e-12 * std::max(mean, 1e-300), 2));
  fit.aic = n * std::log(ssr_floor / n) + 2.0 * k;
  if (n - k - 1.0 > 0) fit.aicc = fit.aic + 2.0 * k * (k + 1.0) / (n - k - 1.0);

  // Covariance of the parameters, scaled by the residual variance.
  const int dof = fit.points - fit.free_params;
  const Eigen::MatrixXd J = jacobian_of(*best->problem);
  ceres::Covariance::Options cov_options;
  cov_options.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance covariance(cov_options);
  std::vector<std::pair<const double*, const double*>> blocks = {{p.data(), p.data()}};
  const bool have_covariance = covariance.Compute(blocks, best->problem.get());
  std::vector<int> null_params = null_space_parameters(J, false);
  if (!have_covariance && null_params.empty()) null_params = null_space_parameters(J, true);
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(fit.free_params, fit.free_params);
  if (have_covariance) covariance.GetCovarianceBlock(p.data(), p.data(), C.data());
  // Ceres' covariance assumes unit-variance residuals; the robust loss already reweights them.
  const double s2 = dof > 0 ? ssr / dof : 0.0;
  const double t = dof > 0 ? student_t_975(dof) : 0.0;

  for (int i = 0; i < fit.free_params; ++i) {
    FittedParameter param;
    param.key = bounds[i].key;
    param.value = p[i];
    param.at_bound = p[i] <= bounds[i].lower * (1 + 1e-9) + 1e-300 ||
                     (std::isfinite(bounds[i].upper) && p[i] >= bounds[i].upper * (1 - 1e-9));
    param.identifiable = std::find(null_params.begin(), null_params.end(), i) == null_params.end();
    if (param.identifiable && have_covariance && dof > 0 && C(i, i) >= 0) {
      const double half = t * std::sqrt(s2 * C(i, i));
      param.ci95 = std::array<double, 2>{std::max(p[i] - half, bounds[i].lower),
                                         std::min(p[i] + half, bounds[i].upper)};
    }
    if (!param.identifiable) fit.unidentifiable.push_back(param.key);
    fit.params.push_back(param);
  }
  if (have_covariance && dof > 0 && fit.unidentifiable.empty()) {
    for (int i = 0; i < fit.free_params; ++i) {
      for (int j = 0; j < fit.free_params; ++j) fit.covariance.push_back(s2 * C(i, j));
    }
  }
  if (dof <= 0) {
    fit.notes.push_back(fmt::format(
        "{} points for {} parameters: no degrees of freedom left, so no confidence intervals",
        fit.points, fit.free_params));
  }
  if (!fit.unidentifiable.empty()) {
    std::string keys;
    for (const auto& key : fit.unidentifiable) keys += (keys.empty() ? "" : ", ") + key;
    fit.notes.push_back(fmt::format(
        "rank-deficient fit: the data cannot determine {} (their intervals are not reported)",
        keys));
  }
  if (kind == ModelKind::hbp) {
    fit.params.push_back({"m_s", fixed.m_s, std::nullopt, true, false, false, true});
    // What the regularisation costs at the slowest plateau: HBP vs Herschel–Bulkley with the same
    // τy, μ, n.
    RheologyLaw<double> hb = fit.law;
    hb.kind = ModelKind::herschel_bulkley;
    fit.notes.push_back(fmt::format(
        "with the fitted parameters the regularisation changes the torque at the slowest plateau "
        "by {:.3g} % against Herschel-Bulkley",
        100.0 * regularisation_error(points, setup, fit.law, hb)));
  }
  if (kind == ModelKind::bi_viscosity) {
    fit.params.push_back(
        {"mu_max_Pas", fit.law.mu_max_Pas, std::nullopt, false, true, false, true});
    fit.params.push_back(
        {"critical_shear_rate_s", fixed.critical_rate_s, std::nullopt, true, false, false, true});
  }
  return fit;
}

const ModelFit* find_fit(const std::vector<ModelFit>& fits, ModelKind kind) {
  for (const auto& f : fits) {
    if (f.model == kind && f.converged) return &f;
  }
  return nullptr;
}

bool interval_contains(const ModelFit& fit, const std::string& key, double value) {
  for (const auto& p : fit.params) {
    if (p.key == key) return p.ci95 && (*p.ci95)[0] <= value && value <= (*p.ci95)[1];
  }
  return false;
}

// Recommendation: among the ideal laws (Bingham, Herschel–Bulkley, modified Bingham; the
// regularised HBP and bi-viscosity are simulation forms of these), Bingham is preferred when the
// extra parameter of a richer law is not significant (n's interval contains 1, c's contains 0);
// otherwise the lowest AICc (AIC when AICc is undefined). With only regularised fits, the best AIC.
void recommend(FitReport& report) {
  const ModelFit* bingham = find_fit(report.fits, ModelKind::bingham);
  std::vector<const ModelFit*> candidates;
  std::vector<std::string> reasons;
  for (ModelKind kind :
       {ModelKind::bingham, ModelKind::herschel_bulkley, ModelKind::modified_bingham}) {
    const ModelFit* f = find_fit(report.fits, kind);
    if (!f) continue;
    if (bingham && kind == ModelKind::herschel_bulkley && interval_contains(*f, "n", 1.0)) {
      reasons.push_back("the 95 % interval of n contains 1");
      continue;
    }
    if (bingham && kind == ModelKind::modified_bingham && interval_contains(*f, "c_Pas2", 0.0)) {
      reasons.push_back("the 95 % interval of c contains 0");
      continue;
    }
    candidates.push_back(f);
  }
  if (candidates.empty()) {
    for (const auto& f : report.fits) {
      if (f.converged) candidates.push_back(&f);
    }
  }
  if (candidates.empty()) return;
  auto score = [](const ModelFit* f) { return f->aicc ? *f->aicc : f->aic; };
  const ModelFit* best =
      *std::min_element(candidates.begin(), candidates.end(),
                        [&](const ModelFit* a, const ModelFit* b) { return score(a) < score(b); });
  report.recommended = best->model;
  std::string because;
  for (const auto& r : reasons) because += (because.empty() ? "" : "; ") + r;
  report.recommendation_reason = fmt::format(
      "{}: lowest {} among the {} candidate law(s){}", analytic::to_string(best->model),
      best->aicc ? "AICc" : "AIC", candidates.size(),
      because.empty() ? "" : fmt::format(" (Bingham kept over richer laws because {})", because));
}

// τ = τ0 + K·Nⁿ on the converted stresses (seed Eq. 42).
struct ApparentPowerResidual {
  ApparentPowerResidual(double speed, double stress) : speed_(speed), stress_(stress) {}
  template <class T>
  bool operator()(const T* const p, T* residual) const {
    using std::pow;
    residual[0] = p[0] + p[1] * pow(T(speed_), p[2]) - T(stress_);
    return true;
  }

 private:
  const double speed_;
  const double stress_;
};

ApparentParameters apparent_parameters(const std::vector<PlateauPoint>& points,
                                       const FitSetup& setup) {
  const analytic::VaneConversion conv = setup.paper_constants
                                            ? analytic::paper_conversion()
                                            : analytic::six_region_conversion(setup.geometry);
  ApparentParameters out;
  out.paper_constants = conv.paper_constants;
  out.stress_per_torque_Pa_per_Nm = conv.stress_per_torque_Pa_per_Nm;
  out.bingham_rate_per_speed_s = conv.bingham_rate_per_speed_s;
  std::vector<double> rate, stress;
  for (const auto& p : points) {
    rate.push_back(conv.bingham_rate_per_speed_s * p.speed_rps);
    stress.push_back(conv.stress_per_torque_Pa_per_Nm * p.torque_Nm);
  }
  const auto [tau0, mu] = linear_fit(rate, stress);
  out.bingham_tau0_Pa = tau0;
  out.bingham_mu_Pas = mu;
  double p[3] = {std::max(tau0, 0.0), std::max(mu * conv.bingham_rate_per_speed_s, 1e-9), 1.0};
  ceres::Problem problem;
  for (std::size_t i = 0; i < points.size(); ++i) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ApparentPowerResidual, 1, 3>(
                                 new ApparentPowerResidual(points[i].speed_rps, stress[i])),
                             nullptr, p);
  }
  problem.SetParameterLowerBound(p, 0, 0.0);
  problem.SetParameterLowerBound(p, 1, 1e-12);
  problem.SetParameterLowerBound(p, 2, 0.1);
  problem.SetParameterUpperBound(p, 2, 3.0);
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 500;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  out.tau0_Pa = p[0];
  out.K_app_Pa_per_rpsn = p[1];
  out.n = p[2];
  out.valid = summary.IsSolutionUsable();
  return out;
}

}  // namespace

int free_parameter_count(ModelKind model) {
  return static_cast<int>(free_parameters(model).size());
}

namespace {
// Ceres logs through glog; a rank-deficient covariance is an expected outcome here (reported in
// the fit), not something to print to the user's terminal.
void quiet_solver_logging() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (!google::IsGoogleLoggingInitialized()) google::InitGoogleLogging("concal");
    FLAGS_minloglevel = google::GLOG_FATAL;
  });
}
}  // namespace

FitReport fit_models(const std::vector<PlateauPoint>& points, const std::vector<ModelKind>& models,
                     const FitSetup& setup) {
  quiet_solver_logging();
  analytic::validate(setup.geometry);
  FitReport report;
  for (ModelKind kind : models) {
    if (free_parameter_count(kind) == 0) {
      throw InvalidParameter(
          fmt::format("{} is not a model concal fits to vane logs", analytic::to_string(kind)));
    }
  }
  int fewest_needed = std::numeric_limits<int>::max();
  for (ModelKind kind : models)
    fewest_needed = std::min(fewest_needed, free_parameter_count(kind) + 1);
  if (static_cast<int>(points.size()) < fewest_needed) {
    throw InputError(fmt::format(
        "{} plateau point(s) found, but the simplest requested model needs at least {} (one more "
        "than its parameters, to estimate the noise); record more speed steps",
        points.size(), fewest_needed));
  }
  BinghamGuess guess = initial_bingham(points, setup);
  if (setup.conversion == Conversion::reiner_riwlin) {
    // The straight-line guess assumes a fully sheared gap, which a wide gap at low speed is not
    // (Reiner & Riwlin 1927; τy −35 % on an ICAR-like gap). A two-parameter Reiner–Riwlin Bingham
    // fit is cheap and starts the richer laws close to the data.
    auto refined = solve_from(points, setup, ModelKind::bingham, FixedChoices{},
                              {guess.tau_y_Pa, guess.mu_p_Pas}, guess.residual_scale_Nm);
    if (refined->summary.IsSolutionUsable()) {
      guess.tau_y_Pa = std::max(refined->p[0], 1e-6);
      guess.mu_p_Pas = std::max(refined->p[1], 1e-6);
    }
  }
  for (ModelKind kind : models) {
    const int needed = free_parameter_count(kind) + 1;
    if (static_cast<int>(points.size()) < needed) {
      report.warnings.push_back(
          fmt::format("{} not fitted: it needs at least {} plateau points, "
                      "the log has {}",
                      analytic::to_string(kind), needed, points.size()));
      continue;
    }
    report.fits.push_back(
        fit_one(points, kind, setup, guess, find_fit(report.fits, ModelKind::herschel_bulkley)));
    if (!report.fits.back().converged) {
      report.warnings.push_back(fmt::format("{} fit did not converge: {}",
                                            analytic::to_string(kind), report.fits.back().message));
    }
  }
  recommend(report);
  if (setup.conversion == Conversion::six_region)
    report.apparent = apparent_parameters(points, setup);
  return report;
}

std::optional<std::array<double, 2>> torque_band95_Nm(const FitSetup& setup, const ModelFit& fit,
                                                      double speed_rps) {
  const int p = fit.free_params;
  const int dof = fit.points - p;
  if (fit.covariance.size() != static_cast<std::size_t>(p * p) || p < 2 || dof <= 0) {
    return std::nullopt;
  }
  FixedChoices fixed;
  fixed.m_s = fit.law.m_s;
  for (const auto& param : fit.params) {
    if (param.key == "critical_shear_rate_s") fixed.critical_rate_s = param.value;
  }
  std::vector<double> theta;
  for (int i = 0; i < p; ++i) theta.push_back(fit.params[i].value);
  auto torque = [&](const std::vector<double>& q) {
    const auto law =
        p == 2 ? law_from<2>(fit.model, q.data(), fixed) : law_from<3>(fit.model, q.data(), fixed);
    return predicted_torque_Nm(setup, law, speed_rps);
  };
  const double centre = torque(theta);
  // Central differences with a step of 1e-5 of each parameter's standard error: well inside the
  // curve's curvature and far above the forward model's round-off.
  Eigen::VectorXd g(p);
  for (int i = 0; i < p; ++i) {
    const double h = 1e-5 * std::max(std::sqrt(fit.covariance[i * p + i]), 1e-12);
    std::vector<double> up = theta, down = theta;
    up[i] += h;
    down[i] = std::max(down[i] - h, 0.0);
    g(i) = (torque(up) - torque(down)) / (up[i] - down[i]);
  }
  const Eigen::Map<const Eigen::MatrixXd> C(fit.covariance.data(), p, p);
  const double variance = g.dot(C * g);
  if (!(variance >= 0)) return std::nullopt;
  const double half = student_t_975(dof) * std::sqrt(variance);
  return std::array<double, 2>{centre - half, centre + half};
}

}  // namespace concal::fit
