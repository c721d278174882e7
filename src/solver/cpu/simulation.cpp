#include "concal/solver/simulation.hpp"

#include <fmt/format.h>
#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "concal/analytic/errors.hpp"
#include "concal/solver/exec.hpp"
#include "concal/solver/stages/continuity.hpp"
#include "concal/solver/stages/implicit_viscosity.hpp"
#include "concal/solver/stages/momentum.hpp"
#include "concal/solver/stages/no_slip.hpp"
#include "concal/solver/stages/rheology.hpp"

namespace concal::solver {

namespace {

// Lattice points of spacing dp filling [lo, hi] (cell-centred, so periodic lengths that are a
// multiple of dp tile without gaps). A flat axis (2-D y) holds the single value lo.
template <class Fn>
void lattice(const Vec& lo, const Vec& hi, double dp, int dimension, Fn&& fn) {
  int n[3];
  for (int a = 0; a < 3; ++a) {
    n[a] = (dimension == 2 && a == 1)
               ? 1
               : std::max(0, static_cast<int>(std::lround((hi[a] - lo[a]) / dp)));
  }
  for (int k = 0; k < n[2]; ++k) {
    for (int j = 0; j < n[1]; ++j) {
      for (int i = 0; i < n[0]; ++i) {
        const double y = dimension == 2 ? 0.0 : lo[1] + (j + 0.5) * dp;
        fn(Vec{lo[0] + (i + 0.5) * dp, y, lo[2] + (k + 0.5) * dp});
      }
    }
  }
}

double horizontal_distance(const Vec& p, const Shape& s, int dimension) {
  const double dx = p[0] - s.center_m[0];
  const double dy = dimension == 2 ? 0.0 : p[1] - s.center_m[1];
  return std::sqrt(dx * dx + dy * dy);
}

bool inside_solid(const Vec& p, const Shape& s, int dimension) {
  if (s.kind == ShapeKind::box) {
    for (int a = 0; a < 3; ++a) {
      if (dimension == 2 && a == 1) continue;
      if (p[a] < s.min_m[a] || p[a] > s.max_m[a]) return false;
    }
    return true;
  }
  return p[2] >= s.z_min_m && p[2] <= s.z_max_m &&
         horizontal_distance(p, s, dimension) < s.radius_at(p[2]);
}

// A wall shell: `layers` particle layers just outside the radius.
bool inside_shell(const Vec& p, const Shape& s, int dimension, double dp) {
  if (p[2] < s.z_min_m || p[2] > s.z_max_m) return false;
  const double r = horizontal_distance(p, s, dimension), inner = s.radius_at(p[2]);
  return r >= inner && r < inner + s.layers * dp;
}

// A plane wall: `layers` particle layers behind the plane (opposite to its normal).
bool inside_plane_layers(const Vec& p, const Shape& s, double dp) {
  const double d = (p[0] - s.point_m[0]) * s.normal[0] + (p[1] - s.point_m[1]) * s.normal[1] +
                   (p[2] - s.point_m[2]) * s.normal[2];
  return d < 0 && d >= -s.layers * dp;
}

bool inside_wall(const Vec& p, const Shape& s, int dimension, double dp) {
  switch (s.kind) {
    case ShapeKind::box:
      return inside_solid(p, s, dimension);
    case ShapeKind::plane:
      return inside_plane_layers(p, s, dp);
    default:
      return inside_shell(p, s, dimension, dp);
  }
}

// Bounding box of a shape (shells grown by their layers) for lattice generation.
void bounds(const Shape& s, double dp, bool wall, Vec* lo, Vec* hi) {
  if (s.kind == ShapeKind::box) {
    *lo = s.min_m;
    *hi = s.max_m;
    return;
  }
  const double r = std::max(s.radius_bottom_m, s.radius_top_m) + (wall ? s.layers * dp : 0.0);
  *lo = {s.center_m[0] - r, s.center_m[1] - r, s.z_min_m};
  *hi = {s.center_m[0] + r, s.center_m[1] + r, s.z_max_m};
}

// Rotates p about the axis through `point` with unit direction `axis` by `angle` (Rodrigues).
Vec rotate(const Vec& p, const Vec& point, const Vec& axis, double angle) {
  const Vec v{p[0] - point[0], p[1] - point[1], p[2] - point[2]};
  const double c = std::cos(angle), s = std::sin(angle);
  const double k_dot_v = axis[0] * v[0] + axis[1] * v[1] + axis[2] * v[2];
  const Vec k_cross_v{axis[1] * v[2] - axis[2] * v[1], axis[2] * v[0] - axis[0] * v[2],
                      axis[0] * v[1] - axis[1] * v[0]};
  Vec out{};
  for (int a = 0; a < 3; ++a) {
    out[a] = point[a] + v[a] * c + k_cross_v[a] * s + axis[a] * k_dot_v * (1 - c);
  }
  return out;
}

// Active time of a motion within [from, from + dt].
double active_time(const Motion& m, double from, double dt) {
  const double a = std::max(from, m.start_s), b = std::min(from + dt, m.stop_s);
  return std::max(0.0, b - a);
}

}  // namespace

Simulation::Simulation(const Scene& scene) : scene_(scene) {
  validate(scene_);
  const double h = scene_.smoothing_length_m();
  physics_.dimension = scene_.dimension;
  physics_.kernel = WendlandC2<Real>::make(scene_.dimension, h);
  physics_.rho0 = scene_.material.density_kgm3;
  physics_.c0 = scene_.material.sound_speed_ms;
  physics_.tait_gamma = 7;
  physics_.tait_b = physics_.c0 * physics_.c0 * physics_.rho0 / physics_.tait_gamma;
  physics_.eta2 = 0.01 * h * h;
  for (int a = 0; a < 3; ++a) {
    const auto k = static_cast<std::size_t>(a);
    physics_.gravity[a] = scene_.gravity_ms2[k];
    physics_.hydrostatic_gravity[a] = scene_.periodic[k] ? 0.0 : scene_.gravity_ms2[k];
  }
  physics_.density_diffusion = scene_.material.density_diffusion;
  physics_.artificial_viscosity = scene_.material.artificial_viscosity;
  physics_.laminar_viscosity = !scene_.material.inviscid;
  physics_.law = scene_.material.law;
  for (const Wall& w : scene_.walls) any_moving_wall_ = any_moving_wall_ || w.motion.moves();
  build_particles();
  Real lo[3], hi[3];
  bool periodic[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = scene_.domain_min_m[static_cast<std::size_t>(a)];
    hi[a] = scene_.domain_max_m[static_cast<std::size_t>(a)];
    periodic[a] = scene_.periodic[static_cast<std::size_t>(a)];
  }
  if (scene_.dimension == 2) lo[1] = hi[1] = 0;
  grid_ = std::make_unique<CellGrid<Real>>(lo, hi, periodic, physics_.kernel.support());
  choose_viscosity_integration();
  build_stages();
}

void Simulation::choose_viscosity_integration() {
  if (!physics_.laminar_viscosity) {
    viscosity_choice_ = "none (inviscid)";
    return;
  }
  // The explicit limit at the law's plateau viscosity (γ̇ → 0) against the acoustic limit.
  const double h = physics_.kernel.h;
  const double eta_plateau = analytic::apparent_viscosity(physics_.law, 0.0);
  const double dt_viscous = 0.125 * h * h * physics_.rho0 / eta_plateau;
  const double dt_acoustic = scene_.cfl * h / physics_.c0;
  const double ratio = dt_acoustic / dt_viscous;
  // An implicit step costs tens of neighbour passes (Picard × CG); it pays when explicit
  // viscosity would need more than ~50 times as many steps.
  constexpr double kImplicitWhenRatioAbove = 50.0;
  switch (scene_.viscosity_integration) {
    case ViscosityIntegration::explicit_euler:
      physics_.implicit_viscosity = false;
      viscosity_choice_ =
          fmt::format("explicit (as the scene asks; acoustic/viscous dt = {:.3g})", ratio);
      break;
    case ViscosityIntegration::implicit:
      physics_.implicit_viscosity = true;
      viscosity_choice_ =
          fmt::format("implicit (as the scene asks; acoustic/viscous dt = {:.3g})", ratio);
      break;
    case ViscosityIntegration::automatic:
      physics_.implicit_viscosity = ratio > kImplicitWhenRatioAbove;
      viscosity_choice_ = fmt::format(
          "{} (auto: the explicit viscous limit {:.3g} s is {:.3g}x below the acoustic {:.3g} s "
          "at the plateau viscosity {:.4g} Pa·s; implicit above {:.0f}x)",
          physics_.implicit_viscosity ? "implicit" : "explicit", dt_viscous, ratio, dt_acoustic,
          eta_plateau, kImplicitWhenRatioAbove);
      break;
  }
}

void Simulation::build_particles() {
  const double dp = scene_.particle_spacing_m;
  const double volume = std::pow(dp, scene_.dimension);
  const double rho0 = physics_.rho0;
  // Walls first, so fluid lattice points inside a wall are left out.
  std::vector<Vec> wall_points;
  std::vector<int> wall_of;
  for (std::size_t w = 0; w < scene_.walls.size(); ++w) {
    const Shape& s = scene_.walls[w].shape;
    Vec lo, hi;
    if (s.kind == ShapeKind::plane) {
      // A plane spans the domain; its lattice is aligned with the plane's point.
      for (int a = 0; a < 3; ++a) {
        const double span = scene_.domain_max_m[a] - scene_.domain_min_m[a];
        const double cells = std::ceil((s.point_m[a] - scene_.domain_min_m[a]) / dp);
        lo[a] = s.point_m[a] - cells * dp;
        hi[a] = lo[a] + std::ceil(span / dp + 1) * dp;
      }
    } else {
      bounds(s, dp, true, &lo, &hi);
    }
    lattice(lo, hi, dp, scene_.dimension, [&](const Vec& p) {
      if (inside_wall(p, s, scene_.dimension, dp)) {
        wall_points.push_back(p);
        wall_of.push_back(static_cast<int>(w));
      }
    });
  }
  std::vector<Vec> fluid_points;
  double fluid_top = -std::numeric_limits<double>::infinity();
  for (const Shape& s : scene_.fluid) {
    Vec lo, hi;
    bounds(s, dp, false, &lo, &hi);
    lattice(lo, hi, dp, scene_.dimension, [&](const Vec& p) {
      if (!inside_solid(p, s, scene_.dimension)) return;
      for (const Wall& w : scene_.walls) {
        if (inside_wall(p, w.shape, scene_.dimension, dp)) return;
      }
      fluid_points.push_back(p);
      fluid_top = std::max(fluid_top, p[2] + 0.5 * dp);
    });
  }
  // Hydrostatic initial density under gravity along −z (Tait inverted), so a column starts at
  // rest instead of ringing: ρ = ρ0 (1 + ρ0 g d / b)^{1/γ}.
  const double g = -scene_.gravity_ms2[2];
  auto density_at = [&](double z) {
    const double depth = std::max(0.0, fluid_top - z);
    if (!(g > 0)) return rho0;
    return rho0 * std::pow(1.0 + rho0 * g * depth / physics_.tait_b, 1.0 / physics_.tait_gamma);
  };
  for (std::size_t k = 0; k < wall_points.size(); ++k) {
    const Vec& p = wall_points[k];
    particles_.add(ParticleKind::wall, {p[0], p[1], p[2]}, density_at(p[2]), rho0 * volume,
                   wall_of[k]);
  }
  for (const Vec& p : fluid_points) {
    particles_.add(ParticleKind::fluid, {p[0], p[1], p[2]}, density_at(p[2]), rho0 * volume);
  }
  if (fluid_points.empty()) throw InputError("the fluid regions hold no particle at this spacing");
  const double eta0 =
      physics_.laminar_viscosity ? analytic::apparent_viscosity(physics_.law, 0.0) : 0.0;
  for (int i = 0; i < particles_.size(); ++i) particles_.eta[i] = eta0;
}

void Simulation::build_stages() {
  // Each stage is built only when the scene calls for it (DEVELOPERS.md: no pass for an effect
  // the scene does not have).
  auto* self = this;
  stages_.push_back(
      {"neighbour-search (cell list, sorted)", [self] { self->grid_->build(self->particles_); }});
  stages_.push_back({"equation-of-state (Tait)", [self] {
                       auto p = self->particles_.view();
                       const auto phys = self->physics_;
                       parallel_for(p.count,
                                    [=](int i) { p.pressure[i] = tait_pressure(phys, p.rho[i]); });
                     }});
  no_slip_stage_ = {"no-slip walls (Adami 2012 ghost velocity)", [self] {
                      auto p = self->particles_.view();
                      const auto grid = self->grid_->view();
                      const auto phys = self->physics_;
                      parallel_for(p.count, [=](int i) { no_slip_kernel(i, p, grid, phys); });
                    }};
  rheology_stage_ = {fmt::format("rheology ({})", analytic::to_string(physics_.law.kind)), [self] {
                       auto p = self->particles_.view();
                       const auto grid = self->grid_->view();
                       const auto phys = self->physics_;
                       parallel_for(p.count, [=](int i) { rheology_kernel(i, p, grid, phys); });
                     }};
  // Explicit viscosity: ghost velocities and η before the forces. Implicit: inside the solve.
  if (physics_.laminar_viscosity && !physics_.implicit_viscosity) {
    if (!scene_.walls.empty()) stages_.push_back(no_slip_stage_);
    stages_.push_back(rheology_stage_);
  }
  stages_.push_back({physics_.density_diffusion > 0
                         ? "continuity + density diffusion (Fourtakas 2019)"
                         : "continuity",
                     [self] {
                       auto p = self->particles_.view();
                       const auto grid = self->grid_->view();
                       const auto phys = self->physics_;
                       parallel_for(p.count, [=](int i) { continuity_kernel(i, p, grid, phys); });
                     }});
  std::string momentum = "momentum (pressure";
  const bool gravity =
      scene_.gravity_ms2[0] != 0 || scene_.gravity_ms2[1] != 0 || scene_.gravity_ms2[2] != 0;
  if (gravity) momentum += ", body force";
  if (physics_.laminar_viscosity && !physics_.implicit_viscosity) momentum += ", laminar viscosity";
  if (physics_.artificial_viscosity > 0) momentum += ", artificial viscosity";
  momentum += ")";
  stages_.push_back({momentum, [self] {
                       auto p = self->particles_.view();
                       const auto grid = self->grid_->view();
                       const auto phys = self->physics_;
                       parallel_for(p.count, [=](int i) { momentum_kernel(i, p, grid, phys); });
                     }});
  for (const auto& s : stages_) stage_names_.push_back(s.name);
  if (physics_.implicit_viscosity) {
    stage_names_.push_back(fmt::format("implicit viscosity ({}, Picard + Jacobi-PCG, Weiler 2018)",
                                       rheology_stage_.name));
  }
  if (any_moving_wall_) stage_names_.push_back("wall-motion (prescribed)");
  if (scene_.periodic[0] || scene_.periodic[1] || scene_.periodic[2]) {
    stage_names_.push_back("periodic-wrap");
  }
  stage_names_.push_back("symplectic-integration (variable dt)");
}

void Simulation::interact() {
  for (const Stage& s : stages_) s.run();
}

void Simulation::move_walls(double from_s, double dt_s) {
  if (!any_moving_wall_) return;
  auto& P = particles_;
  for (int i = 0; i < P.size(); ++i) {
    if (P.kind[i] != std::uint8_t(ParticleKind::wall)) continue;
    const Motion& m = scene_.walls[static_cast<std::size_t>(P.wall_id[i])].motion;
    if (!m.moves()) continue;
    const double active = active_time(m, from_s, dt_s);
    const bool moving_now = from_s + dt_s >= m.start_s && from_s + dt_s < m.stop_s;
    if (m.kind == MotionKind::translate) {
      const Vec d = m.displacement(from_s, dt_s);
      const Vec v = m.velocity_at(from_s + dt_s);
      P.x[i] += d[0];
      P.y[i] += d[1];
      P.z[i] += d[2];
      P.vx[i] = v[0];
      P.vy[i] = v[1];
      P.vz[i] = v[2];
    } else {
      const Vec moved =
          rotate({P.x[i], P.y[i], P.z[i]}, m.axis_point_m, m.axis, m.omega_rads * active);
      P.x[i] = moved[0];
      P.y[i] = moved[1];
      P.z[i] = moved[2];
      const Vec r{moved[0] - m.axis_point_m[0], moved[1] - m.axis_point_m[1],
                  moved[2] - m.axis_point_m[2]};
      const double w = moving_now ? m.omega_rads : 0.0;
      P.vx[i] = w * (m.axis[1] * r[2] - m.axis[2] * r[1]);
      P.vy[i] = w * (m.axis[2] * r[0] - m.axis[0] * r[2]);
      P.vz[i] = w * (m.axis[0] * r[1] - m.axis[1] * r[0]);
    }
  }
}

void Simulation::wrap_and_remove() {
  auto& P = particles_;
  std::vector<int> keep;
  keep.reserve(static_cast<std::size_t>(P.size()));
  for (int i = 0; i < P.size(); ++i) {
    bool inside = true;
    Real* coordinate[3] = {&P.x[i], &P.y[i], &P.z[i]};
    for (int a = 0; a < 3; ++a) {
      if (scene_.dimension == 2 && a == 1) continue;
      const double lo = scene_.domain_min_m[static_cast<std::size_t>(a)];
      const double hi = scene_.domain_max_m[static_cast<std::size_t>(a)];
      Real& c = *coordinate[a];
      if (scene_.periodic[static_cast<std::size_t>(a)]) {
        const double length = hi - lo;
        while (c < lo) c += length;
        while (c >= hi) c -= length;
      } else if (c < lo || c > hi) {
        inside = P.kind[i] != std::uint8_t(ParticleKind::fluid);  // walls may leave (a lifted cone)
      }
    }
    if (inside) keep.push_back(i);
  }
  if (static_cast<int>(keep.size()) != P.size()) {
    removed_ += P.size() - static_cast<int>(keep.size());
    P.permute(keep);
  }
}

bool Simulation::check_state() {
  const auto& P = particles_;
  // A runaway: faster than the sound speed, which a weakly compressible model cannot represent.
  const double limit = 1.0 * physics_.c0;
  for (int i = 0; i < P.size(); ++i) {
    if (P.kind[i] != std::uint8_t(ParticleKind::fluid)) continue;
    const double values[] = {P.x[i], P.y[i], P.z[i], P.vx[i], P.vy[i], P.vz[i], P.rho[i]};
    const char* names[] = {"x", "y", "z", "vx", "vy", "vz", "density"};
    for (int k = 0; k < 7; ++k) {
      if (!std::isfinite(values[k])) {
        failure_ = fmt::format(
            "step {}, t = {:.6g} s: particle {} at ({:.4g}, {:.4g}, {:.4g}) has "
            "{} = {}",
            steps_, time_s_, i, P.x_pre[i], P.y_pre[i], P.z_pre[i], names[k], values[k]);
        return false;
      }
    }
    const double speed = std::sqrt(P.vx[i] * P.vx[i] + P.vy[i] * P.vy[i] + P.vz[i] * P.vz[i]);
    if (speed > limit) {
      failure_ = fmt::format(
          "step {}, t = {:.6g} s: particle {} runs away: speed {:.4g} m/s "
          "exceeds the sound speed {:.4g} m/s (raise sound_speed_ms or lower "
          "the time step with cfl)",
          steps_, time_s_, i, speed, physics_.c0);
      return false;
    }
  }
  return true;
}

StepInfo Simulation::step() {
  auto& P = particles_;
  const int n = P.size();
  // Predictor forces at the start of the step; they also set dt.
  interact();
  const double h = physics_.kernel.h;
  double max_accel = 0, max_signal = 0, max_eta = 0;
  for (int i = 0; i < n; ++i) {
    if (P.kind[i] != std::uint8_t(ParticleKind::fluid)) continue;
    max_accel =
        std::max(max_accel, std::sqrt(P.ax[i] * P.ax[i] + P.ay[i] * P.ay[i] + P.az[i] * P.az[i]));
    max_signal = std::max(max_signal, static_cast<double>(P.signal[i]));
    max_eta = std::max(max_eta, static_cast<double>(P.eta[i]));
  }
  // DualSPHysics' limits: force √(h/|a|), acoustic h/(c0 + max|h v·x/(r²+η²)|), and for explicit
  // viscosity 0.125 h² ρ0/η_max (the diffusion limit), all times the CFL number.
  StepInfo info;
  const double dt_force =
      max_accel > 0 ? std::sqrt(h / max_accel) : std::numeric_limits<double>::infinity();
  const double dt_acoustic = h / (physics_.c0 + max_signal);
  const double dt_viscous =
      physics_.laminar_viscosity && !physics_.implicit_viscosity && max_eta > 0
          ? 0.125 * h * h * physics_.rho0 / max_eta / scene_.cfl
          : std::numeric_limits<double>::infinity();
  double dt = std::min({dt_force, dt_acoustic, dt_viscous});
  info.limit = dt == dt_viscous ? "viscous" : dt == dt_force ? "force" : "acoustic";
  dt *= scene_.cfl;
  dt = std::min(dt, scene_.end_time_s - time_s_ + 1e-15);
  info.dt_s = dt;

  // Symplectic (DualSPHysics): the predictor moves half a step with the start-of-step forces,
  // the corrector evaluates forces there and completes the step from the saved start state.
  P.save_step_start();
  const double half = 0.5 * dt;
  for (int i = 0; i < n; ++i) {
    P.rho[i] += half * P.drho[i];
    if (P.kind[i] != std::uint8_t(ParticleKind::fluid)) continue;
    P.x[i] += half * P.vx[i];
    P.y[i] += half * P.vy[i];
    P.z[i] += half * P.vz[i];
    P.vx[i] += half * P.ax[i];
    P.vy[i] += half * P.ay[i];
    P.vz[i] += half * P.az[i];
  }
  move_walls(time_s_, half);
  wrap_and_remove();
  interact();  // re-sorts; the _pre arrays travel with their particles
  const int m = P.size();
  for (int i = 0; i < m; ++i) {
    // ρ^{n+1} = ρ^n (2 − ε)/(2 + ε), ε = −(dρ/dt / ρ)^{n+½} dt: DualSPHysics' density update.
    const double eps = -P.drho[i] / P.rho[i] * dt;
    P.rho[i] = P.rho_pre[i] * (2.0 - eps) / (2.0 + eps);
    if (P.kind[i] != std::uint8_t(ParticleKind::fluid)) continue;
    P.vx[i] = P.vx_pre[i] + dt * P.ax[i];
    P.vy[i] = P.vy_pre[i] + dt * P.ay[i];
    P.vz[i] = P.vz_pre[i] + dt * P.az[i];
  }
  // Implicit viscosity acts on v* at the half-step positions the neighbour lists were built for
  // (first-order splitting: pressure and body force explicit, viscosity backward Euler).
  if (physics_.implicit_viscosity && !solve_implicit_viscosity(dt, &info)) {
    P.restore_step_start();
    info.limit = "failed";
    return info;
  }
  for (int i = 0; i < m; ++i) {
    if (P.kind[i] != std::uint8_t(ParticleKind::fluid)) continue;
    // x^{n+1} = x^{n+½} + ½dt v^{n+1}.
    P.x[i] += half * P.vx[i];
    P.y[i] += half * P.vy[i];
    P.z[i] += half * P.vz[i];
  }
  move_walls(time_s_ + half, half);
  if (scene_.dimension == 2) {
    std::fill(P.y.begin(), P.y.end(), 0.0);
    std::fill(P.vy.begin(), P.vy.end(), 0.0);
  }
  wrap_and_remove();
  time_s_ += dt;
  ++steps_;
  if (!check_state()) {
    // Back to the state at the start of this step, the last good one, for the final frame.
    P.restore_step_start();
    time_s_ -= dt;
    info.limit = "failed";
  }
  return info;
}

bool Simulation::solve_implicit_viscosity(double dt, StepInfo* info) {
  auto& P = particles_;
  const int n = P.size();
  const auto grid = grid_->view();
  const auto phys = physics_;
  const Real step = dt;
  // v* stays fixed; the iterate lives in P.vx/vy/vz (it starts at v*).
  std::vector<Real> sx = P.vx, sy = P.vy, sz = P.vz;
  std::vector<Real> bx(n), by(n), bz(n), rx(n), ry(n), rz(n), zx(n), zy(n), zz(n), qx(n), qy(n),
      qz(n), dx(n), dy(n), dz(n), diagonal(n);
  auto dot = [n](const std::vector<Real>& ax, const std::vector<Real>& ay,
                 const std::vector<Real>& az, const std::vector<Real>& cx,
                 const std::vector<Real>& cy, const std::vector<Real>& cz) {
    double sum = 0;
#pragma omp parallel for reduction(+ : sum) schedule(static)
    for (int i = 0; i < n; ++i) sum += ax[i] * cx[i] + ay[i] * cy[i] + az[i] * cz[i];
    return sum;
  };
  const Vec3View<Real> star{sx.data(), sy.data(), sz.data()};
  const Vec3View<Real> b{bx.data(), by.data(), bz.data()};
  const Vec3View<Real> r{rx.data(), ry.data(), rz.data()};
  const Vec3View<Real> d{dx.data(), dy.data(), dz.data()};
  const Vec3View<Real> q{qx.data(), qy.data(), qz.data()};
  Real* diag = diagonal.data();
  for (int picard = 1; picard <= scene_.implicit.picard_max_iterations; ++picard) {
    // η and the wall ghost velocities from the current iterate.
    if (!scene_.walls.empty()) no_slip_stage_.run();
    rheology_stage_.run();
    const auto p = P.view();
    parallel_for(n, [=](int i) { implicit_viscosity_rhs(i, p, grid, phys, step, star, b, diag); });
    const std::vector<Real> old_x = P.vx, old_y = P.vy, old_z = P.vz;
    const Vec3View<Real> v{P.vx.data(), P.vy.data(), P.vz.data()};
    // Jacobi-preconditioned CG on M A v = b, from the current iterate.
    parallel_for(n, [=](int i) { implicit_viscosity_apply(i, p, grid, phys, step, v, r); });
    for (int i = 0; i < n; ++i) {
      rx[i] = bx[i] - rx[i];
      ry[i] = by[i] - ry[i];
      rz[i] = bz[i] - rz[i];
      dx[i] = zx[i] = rx[i] / diagonal[i];
      dy[i] = zy[i] = ry[i] / diagonal[i];
      dz[i] = zz[i] = rz[i] / diagonal[i];
    }
    const double b_norm = std::sqrt(dot(bx, by, bz, bx, by, bz));
    double rz_dot = dot(rx, ry, rz, zx, zy, zz);
    double residual = b_norm > 0 ? std::sqrt(dot(rx, ry, rz, rx, ry, rz)) / b_norm : 0.0;
    int iterations = 0;
    while (residual > scene_.implicit.cg_tolerance &&
           iterations < scene_.implicit.cg_max_iterations) {
      parallel_for(n, [=](int i) { implicit_viscosity_apply(i, p, grid, phys, step, d, q); });
      const double alpha = rz_dot / dot(dx, dy, dz, qx, qy, qz);
      for (int i = 0; i < n; ++i) {
        P.vx[i] += alpha * dx[i];
        P.vy[i] += alpha * dy[i];
        P.vz[i] += alpha * dz[i];
        rx[i] -= alpha * qx[i];
        ry[i] -= alpha * qy[i];
        rz[i] -= alpha * qz[i];
        zx[i] = rx[i] / diagonal[i];
        zy[i] = ry[i] / diagonal[i];
        zz[i] = rz[i] / diagonal[i];
      }
      const double next = dot(rx, ry, rz, zx, zy, zz);
      const double beta = next / rz_dot;
      rz_dot = next;
      for (int i = 0; i < n; ++i) {
        dx[i] = zx[i] + beta * dx[i];
        dy[i] = zy[i] + beta * dy[i];
        dz[i] = zz[i] + beta * dz[i];
      }
      residual = std::sqrt(dot(rx, ry, rz, rx, ry, rz)) / b_norm;
      ++iterations;
    }
    info->cg_iterations += iterations;
    info->cg_residual = residual;
    info->picard_iterations = picard;
    if (residual > scene_.implicit.cg_tolerance) {
      failure_ = fmt::format(
          "step {}, t = {:.6g} s: the implicit viscosity solver did not converge: relative "
          "residual {:.3g} after {} CG iterations (tolerance {:.3g}); lower cfl or the plateau "
          "viscosity",
          steps_, time_s_, residual, iterations, scene_.implicit.cg_tolerance);
      return false;
    }
    // Picard convergence: RMS change of the fluid velocity relative to its RMS. Even a Newtonian
    // fluid iterates when there are walls: their ghost velocities follow the fluid's.
    double change = 0, size = 0;
    for (int i = 0; i < n; ++i) {
      if (P.kind[i] != std::uint8_t(ParticleKind::fluid)) continue;
      change += std::pow(P.vx[i] - old_x[i], 2) + std::pow(P.vy[i] - old_y[i], 2) +
                std::pow(P.vz[i] - old_z[i], 2);
      size += P.vx[i] * P.vx[i] + P.vy[i] * P.vy[i] + P.vz[i] * P.vz[i];
    }
    const double tolerance = scene_.implicit.picard_tolerance;
    const bool settled = change <= tolerance * tolerance * std::max(size, 1e-300);
    if (settled || (law_is_newtonian() && scene_.walls.empty())) return true;
  }
  // Picard did not settle: the last iterate is kept (a backward-Euler step for the η it used);
  // the negative count marks the step in the time series.
  info->picard_iterations = -scene_.implicit.picard_max_iterations;
  return true;
}

double Simulation::max_fluid_speed_ms() const {
  double v = 0;
  for (int i = 0; i < particles_.size(); ++i) {
    if (particles_.kind[i] != std::uint8_t(ParticleKind::fluid)) continue;
    v = std::max(
        v, std::sqrt(particles_.vx[i] * particles_.vx[i] + particles_.vy[i] * particles_.vy[i] +
                     particles_.vz[i] * particles_.vz[i]));
  }
  return v;
}

double Simulation::kinetic_energy_J() const {
  double e = 0;
  for (int i = 0; i < particles_.size(); ++i) {
    if (particles_.kind[i] != std::uint8_t(ParticleKind::fluid)) continue;
    e += 0.5 * particles_.mass[i] *
         (particles_.vx[i] * particles_.vx[i] + particles_.vy[i] * particles_.vy[i] +
          particles_.vz[i] * particles_.vz[i]);
  }
  return e;
}

}  // namespace concal::solver
