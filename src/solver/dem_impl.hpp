// The DEM engine, written once over the exec seam (exec.hpp) like the SPH engine: CpuExec in
// cpu/dem.cpp, CudaExec in cuda/dem.cu. Per SPH step: the spheres placed from their bodies'
// poses, sorted into a grid of their own (cells of the largest diameter, a 3×3×3 stencil), and
// each sphere's candidates listed, the spheres and walls it can reach within the step. A sub-step:
// every contact of a sphere among its candidates computed by that sphere (each pair twice, once
// from each side: no atomics, and the two halves are equal and opposite to round-off), each body's
// loads summed over its spheres, and the bodies moved.
#pragma once

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "concal/analytic/errors.hpp"
#include "concal/solver/dem.hpp"
#include "concal/solver/exec.hpp"
#include "concal/solver/stages/dem_contact.hpp"
#include "concal/solver/stages/rigid_motion.hpp"

namespace concal::solver {

// The search grid: cells of at least the largest sphere's diameter over the setup's box.
struct DemGrid {
  double origin[3];
  double cell_m;
  int cells[3];

  CONCAL_HD int coordinate(double v, int a) const {
    int c = static_cast<int>((v - origin[a]) / cell_m);
    return c < 0 ? 0 : (c >= cells[a] ? cells[a] - 1 : c);
  }
  CONCAL_HD int index(int cx, int cy, int cz) const { return (cz * cells[1] + cy) * cells[0] + cx; }
};

// A body's pose and velocities as rigid_motion's state, and back.
CONCAL_HD inline RigidState rigid_state_of(const DemBody& body) {
  RigidState state;
  for (int a = 0; a < 3; ++a) {
    state.position_m[a] = body.position_m[a];
    state.velocity_ms[a] = body.velocity_ms[a];
    state.angular_velocity_rads[a] = body.angular_velocity_rads[a];
  }
  for (int a = 0; a < 4; ++a) state.orientation[a] = body.orientation[a];
  return state;
}
CONCAL_HD inline void store_rigid_state(const RigidState& state, DemBody& body) {
  for (int a = 0; a < 3; ++a) {
    body.position_m[a] = state.position_m[a];
    body.velocity_ms[a] = state.velocity_ms[a];
    body.angular_velocity_rads[a] = state.angular_velocity_rads[a];
  }
  for (int a = 0; a < 4; ++a) body.orientation[a] = state.orientation[a];
}

// A sphere's centre from its body's pose (seed Eq. 19's x = c + R·x_body).
CONCAL_HD inline void sphere_centre(const DemBody& body, const DemSphere& sphere, double* x) {
  double r[3];
  quaternion_rotate(body.orientation, sphere.offset_m, r);
  for (int a = 0; a < 3; ++a) x[a] = body.position_m[a] + r[a];
}

// fn(j) for every sphere j in the 3×3×3 cells around position xi (sorted order, so j itself too).
template <class Fn>
CONCAL_HD void for_each_nearby(const DemGrid& grid, const std::int32_t* cell_start,
                               const std::int32_t* cell_end, const std::int32_t* order,
                               const double* xi, Fn&& fn) {
  const int c[3] = {grid.coordinate(xi[0], 0), grid.coordinate(xi[1], 1),
                    grid.coordinate(xi[2], 2)};
  for (int oz = -1; oz <= 1; ++oz) {
    for (int oy = -1; oy <= 1; ++oy) {
      for (int ox = -1; ox <= 1; ++ox) {
        const int cx = c[0] + ox, cy = c[1] + oy, cz = c[2] + oz;
        if (cx < 0 || cy < 0 || cz < 0 || cx >= grid.cells[0] || cy >= grid.cells[1] ||
            cz >= grid.cells[2]) {
          continue;
        }
        const int cell = grid.index(cx, cy, cz);
        for (int k = cell_start[cell]; k < cell_end[cell]; ++k) fn(order[k]);
      }
    }
  }
}

// Spheres and walls one sphere may list as the partners it can reach within an SPH step: twice
// its history slots, as a gap of up to the step's reach counts (more is an error, kept apart from
// the slots' so the message names which).
inline constexpr int kDemCandidates = 2 * kDemContactSlots;

// The contact history of one sphere: partner (a sphere index, or sphere count + plane index; −1
// empty) and the tangential spring.
struct DemSlot {
  int partner;
  double spring_m[3];
};

template <class Exec>
class DemImpl final : public DemEngine {
 public:
  explicit DemImpl(const DemSetup& setup) {
    n_spheres_ = static_cast<int>(setup.spheres.size());
    n_bodies_ = static_cast<int>(setup.bodies.size());
    n_walls_ = static_cast<int>(setup.walls.size());
    n_materials_ = static_cast<int>(setup.materials.size());
    std::vector<DemPairLaw> laws(static_cast<std::size_t>(n_materials_ * n_materials_));
    for (int a = 0; a < n_materials_; ++a) {
      for (int b = 0; b < n_materials_; ++b) {
        const DemMaterial& ma = setup.materials[a];
        const DemMaterial& mb = setup.materials[b];
        DemPairLaw& law = laws[static_cast<std::size_t>(a * n_materials_ + b)];
        law.effective_modulus_Pa = analytic::effective_modulus_Pa(ma.solid, mb.solid);
        // Two materials meet with the mean of their restitutions and frictions (seed Eq. 11's
        // "average elastic collision coefficient of the two materials").
        law.damping_factor =
            analytic::hertz_damping_for_restitution(0.5 * (ma.restitution + mb.restitution));
        law.friction = 0.5 * (ma.friction + mb.friction);
        law.rolling_friction = 0.5 * (ma.rolling_friction + mb.rolling_friction);
      }
    }
    // The sub-step: a fraction of the Rayleigh time of each sphere, which for a sphere stands
    // for its contact's duration (t_c ∝ m*^{2/5} R*^{-1/5}: ∝ R for a sphere). A clump's sphere
    // carries its body's mass, so its contacts last at least as long as those of a sphere of
    // half the body's radius (an eighth of its mass, below the quarter a lever arm leaves of a
    // stone of aspect up to 3 struck at its end; its own smaller radius lengthens them): the
    // larger of the two radii sets its step, and a stone's smallest spheres do not shorten it.
    double r_max = 0, dt = INFINITY;
    for (const DemSphere& s : setup.spheres) {
      r_max = std::max(r_max, s.radius_m);
      const DemMaterial& m = setup.materials[static_cast<std::size_t>(s.material)];
      const DemBody& body = setup.bodies[static_cast<std::size_t>(s.body)];
      const double body_radius =
          std::cbrt(3 * body.mass_kg / (4 * 3.141592653589793 * m.density_kgm3));
      const double radius =
          body.sphere_count > 1 ? std::max(s.radius_m, 0.5 * body_radius) : s.radius_m;
      dt = std::min(
          dt, setup.rayleigh_fraction * analytic::rayleigh_time_s(radius, m.density_kgm3, m.solid));
    }
    dt_ = dt;
    // Cells of 1.5 largest diameters, fewer (larger) where the box would need more than 2^24: a
    // sphere outside a sphere's 27 cells is then at least r_max away (the contact-free test).
    grid_.cell_m = 3 * r_max;
    r_max_ = r_max;
    for (;;) {
      long total = 1;
      for (int a = 0; a < 3; ++a) {
        grid_.origin[a] = setup.domain_min_m[a];
        const double length = setup.domain_max_m[a] - setup.domain_min_m[a];
        grid_.cells[a] = std::max(1, static_cast<int>(std::ceil(length / grid_.cell_m)));
        total *= grid_.cells[a];
      }
      if (total <= (1L << 24)) break;
      grid_.cell_m *= 1.5;
    }
    n_cells_ = grid_.cells[0] * grid_.cells[1] * grid_.cells[2];
    for (int a = 0; a < 3; ++a) gravity_[a] = setup.gravity_ms2[a];
    wall_speed_ms_ = fastest(setup.walls);
    exec_.upload(laws_, laws);
    exec_.upload(bodies_, setup.bodies);
    exec_.upload(spheres_, setup.spheres);
    exec_.upload(walls_, setup.walls);
    const auto n = static_cast<std::size_t>(n_spheres_);
    positions_.resize(3 * n);
    keys_.resize(n);
    sorted_keys_.resize(n);
    order_.resize(n);
    cell_start_.resize(static_cast<std::size_t>(n_cells_));
    cell_end_.resize(static_cast<std::size_t>(n_cells_));
    sphere_loads_.resize(6 * n);
    counts_.resize(n);
    candidates_.resize(n * kDemCandidates);
    candidate_counts_.resize(n);
    exec_.fill(candidate_counts_, 0);
    const std::vector<DemSlot> empty(n * kDemContactSlots, DemSlot{-1, {0, 0, 0}});
    exec_.upload(slots_, empty);
    exec_.upload(next_slots_, empty);
    exec_.fill(counts_, 0);
    exec_.fill(sphere_loads_, 0.0);
    body_loads_.resize(6 * static_cast<std::size_t>(std::max(1, n_bodies_)));
    extra_loads_.resize(6 * static_cast<std::size_t>(std::max(1, n_bodies_)));
    exec_.fill(body_loads_, 0.0);
    overflow_.resize(1);
  }

  double sub_step_s() const override { return dt_; }
  double time_s() const override { return time_s_; }
  Backend backend() const override { return Exec::kBackend; }

  int advance(double duration_s, const std::vector<double>& body_loads) override {
    if (!(duration_s > 0)) return 0;
    int steps = static_cast<int>(std::ceil(duration_s / dt_ * (1 - 1e-12)));
    const double dt = duration_s / steps;
    if (!body_loads.empty() && body_loads.size() != 6 * static_cast<std::size_t>(n_bodies_)) {
      throw InvalidParameter(
          fmt::format("DEM loads: {} values for {} bodies (6 each)", body_loads.size(), n_bodies_));
    }
    if (body_loads.empty()) {
      exec_.fill(extra_loads_, 0.0);
    } else {
      exec_.upload(extra_loads_, body_loads);
    }
    exec_.fill(overflow_, 0);
    // Where no contact can begin within the duration, one sub-step of all of it: the bodies fly
    // under their loads and gravity alone (in paste, most SPH steps of most pieces). Otherwise the
    // sub-steps keep the first one's sorting into cells while the fastest surface's travel over
    // the duration stays below r_max/4: a contact needs two centres within 2 r_max and the cells
    // are at least 3 r_max, so a sphere's 27 cells hold every partner it can touch while each has
    // moved less than r_max from where it was sorted (the margin of 4 covers a sphere that the
    // contacts within the duration throw at up to twice the fastest speed there was).
    // The kept sub-steps list each sphere's candidates once: the partners within the gap that two
    // surfaces can close over the duration (both at twice the fastest speed, as above), at least
    // 5 % of r_max for round-off, at most r_max (all of them within the 27 cells).
    double reach_m = INFINITY, closing_m = INFINITY;
    if (steps > 1 && contact_free(duration_s, &reach_m, &closing_m)) {
      sub_step(duration_s, true);
      steps = 1;
    } else {
      if (steps > 1 && reach_m < 0.25 * r_max_) {
        // on the cells contact_free sorted them into
        list_candidates(std::min(r_max_, std::max(2 * closing_m, 0.05 * r_max_)));
        sub_steps(dt, steps);
      } else {
        for (int k = 0; k < steps; ++k) sub_step(dt, k == 0 && steps > 1);
      }
    }
    std::vector<int> overflow;
    exec_.download(overflow_, 1, &overflow);
    if (overflow[0] != 0) {
      throw InputError(fmt::format(
          "DEM: a sphere {} more than {} others at once near t = {:.6g} s (spheres packed "
          "far inside each other: check the aggregate placement, or use fewer, larger spheres "
          "per clump)",
          overflow[0] == 1 ? "touched" : "came within a step's reach of",
          overflow[0] == 1 ? kDemContactSlots : kDemCandidates, time_s_));
    }
    return steps;
  }

  void kick(const std::vector<double>& velocity_change, double drift_s) override {
    if (velocity_change.size() != 6 * static_cast<std::size_t>(n_bodies_)) {
      throw InvalidParameter(fmt::format("DEM kick: {} values for {} bodies (6 each)",
                                         velocity_change.size(), n_bodies_));
    }
    exec_.upload(kicks_, velocity_change);
    DemBody* bodies = bodies_.data();
    const double* dv = kicks_.data();
    exec_.label("dem kick");
    exec_.for_each(
        n_bodies_, CONCAL_LAMBDA(int b) {
          DemBody& body = bodies[b];
          if (!body.free) return;
          RigidState state = rigid_state_of(body);
          rigid_body_kick(state, dv + 6 * b, drift_s);
          store_rigid_state(state, body);
        });
  }

  void retire(int body) override {
    if (body < 0 || body >= n_bodies_) {
      throw InvalidParameter(fmt::format("DEM: no body {} to retire ({} bodies)", body, n_bodies_));
    }
    std::vector<DemBody> all;
    exec_.download(bodies_, n_bodies_, &all);
    DemBody& b = all[static_cast<std::size_t>(body)];
    b.free = false;
    b.present = false;
    for (int a = 0; a < 3; ++a) b.velocity_ms[a] = b.angular_velocity_rads[a] = 0;
    exec_.upload(bodies_, all);
  }

  void set_walls(const std::vector<DemWall>& walls) override {
    if (static_cast<int>(walls.size()) != n_walls_) {
      throw InvalidParameter(
          fmt::format("DEM walls: {} given for the setup's {}", walls.size(), n_walls_));
    }
    exec_.upload(walls_, walls);
    wall_speed_ms_ = fastest(walls);
  }

  void save_state() override {
    copy(bodies_, saved_bodies_, n_bodies_);
    copy(slots_, saved_slots_, n_spheres_ * kDemContactSlots);
    saved_time_s_ = time_s_;
  }
  void restore_state() override {
    copy(saved_bodies_, bodies_, n_bodies_);
    copy(saved_slots_, slots_, n_spheres_ * kDemContactSlots);
    time_s_ = saved_time_s_;
  }

  DemState state() const override {
    DemState s;
    s.time_s = time_s_;
    exec_.download(bodies_, n_bodies_, &s.bodies);
    std::vector<DemSlot> slots;
    exec_.download(slots_, n_spheres_ * kDemContactSlots, &slots);
    for (const DemSlot& slot : slots) {
      s.slot_partners.push_back(slot.partner);
      s.slot_springs_m.insert(s.slot_springs_m.end(), slot.spring_m, slot.spring_m + 3);
    }
    return s;
  }
  void resume(const DemState& s) override {
    const auto slots = static_cast<std::size_t>(n_spheres_ * kDemContactSlots);
    if (s.bodies.size() != static_cast<std::size_t>(n_bodies_) || s.slot_partners.size() != slots ||
        s.slot_springs_m.size() != 3 * slots) {
      throw InputError(fmt::format(
          "the checkpoint's aggregate holds {} bodies and {} contact slots, the scene's {} and {}",
          s.bodies.size(), s.slot_partners.size(), n_bodies_, slots));
    }
    std::vector<DemSlot> all(slots);
    for (std::size_t k = 0; k < slots; ++k) {
      all[k].partner = s.slot_partners[k];
      for (int a = 0; a < 3; ++a) all[k].spring_m[a] = s.slot_springs_m[3 * k + a];
    }
    exec_.upload(bodies_, s.bodies);
    exec_.upload(slots_, all);
    time_s_ = s.time_s;
  }

  std::vector<double> contact_loads() const override {
    std::vector<double> out;
    exec_.download(body_loads_, 6 * n_bodies_, &out);
    return out;
  }
  std::vector<DemBody> bodies() const override {
    std::vector<DemBody> out;
    exec_.download(bodies_, n_bodies_, &out);
    return out;
  }
  DemStepStats stats() const override {
    DemStepStats s;
    const DemSlot* slots = slots_.data();
    const int* counts = counts_.data();
    const int n = n_spheres_;
    // A sphere pair is held by both spheres (½ each), a plane contact by its sphere.
    const double pairs = exec_.sum(
        n, CONCAL_LAMBDA(int i) {
          double c = 0;
          for (int k = 0; k < counts[i]; ++k) {
            c += slots[i * kDemContactSlots + k].partner < n ? 0.5 : 1.0;
          }
          return c;
        });
    // (float: the GPU's maxima are float; a count of at most kDemContactSlots is exact in it)
    const auto most = exec_.template maxima<1, float>(
        n, CONCAL_LAMBDA(int i, float* out) { out[0] = static_cast<float>(counts[i]); });
    s.contacts = static_cast<int>(std::lround(pairs));
    s.most_per_sphere = static_cast<int>(most[0]);
    return s;
  }

  // The spheres from their bodies' poses (seed Eq. 19's x = c + R·x_body), sorted into cells.
  // (Public for nvcc, as every function here with a device lambda: an extended lambda's enclosing
  // function may not be private.)
  void place_and_sort() {
    const int n = n_spheres_;
    const DemGrid grid = grid_;
    const DemBody* bodies = bodies_.data();
    const DemSphere* spheres = spheres_.data();
    double* x = positions_.data();
    std::uint32_t* keys = keys_.data();
    exec_.label("dem place");
    exec_.for_each(
        n, CONCAL_LAMBDA(int i) {
          sphere_centre(bodies[spheres[i].body], spheres[i], x + 3 * i);
          keys[i] = static_cast<std::uint32_t>(grid.index(grid.coordinate(x[3 * i], 0),
                                                          grid.coordinate(x[3 * i + 1], 1),
                                                          grid.coordinate(x[3 * i + 2], 2)));
        });
    const std::uint32_t* sorted_keys = sorted_keys_.data();
    std::int32_t* cell_start = cell_start_.data();
    std::int32_t* cell_end = cell_end_.data();
    int key_bits = 1;
    while ((1L << key_bits) < n_cells_) ++key_bits;
    exec_.sort_pairs(n, keys_.data(), sorted_keys_.data(), order_.data(), key_bits);
    exec_.fill(cell_start_, 0);
    exec_.fill(cell_end_, 0);
    exec_.label("dem cells");
    exec_.for_each(
        n, CONCAL_LAMBDA(int k) {
          const std::uint32_t c = sorted_keys[k];
          if (k == 0 || sorted_keys[k - 1] != c) cell_start[c] = k;
          if (k == n - 1 || sorted_keys[k + 1] != c) cell_end[c] = k + 1;
        });
  }

  // Whether no two spheres of different bodies, nor a sphere and a plane, can meet within the
  // duration: the smallest gap against twice the fastest surface's travel under its loads, with a
  // margin of 1.5. Sets *reach_m to that travel of the fastest surface (a bound on how far any
  // sphere moves) and *closing_m to the gap two surfaces can close at that speed, and leaves the
  // spheres placed and sorted.
  bool contact_free(double duration_s, double* reach_m, double* closing_m) {
    place_and_sort();
    const int n = n_spheres_, nw = n_walls_;
    const DemGrid grid = grid_;
    const DemBody* bodies = bodies_.data();
    const DemSphere* spheres = spheres_.data();
    const DemWall* walls = walls_.data();
    const double* x = positions_.data();
    const std::int32_t* order = order_.data();
    const std::int32_t* cell_start = cell_start_.data();
    const std::int32_t* cell_end = cell_end_.data();
    const double* extra = extra_loads_.data();
    const double g[3] = {gravity_[0], gravity_[1], gravity_[2]};
    const double far = r_max_;  // the gap to anything outside the 27 cells is at least this
    const double D = duration_s;
    exec_.label("dem clearance");
    // Per sphere: how far its gap falls below `far` (2 far when touching), and its surface's
    // fastest speed over the duration.
    const auto m = exec_.template maxima<2, float>(
        n, CONCAL_LAMBDA(int i, float* out) {
          using std::sqrt;
          const DemSphere& si = spheres[i];
          if (!bodies[si.body].present) return;
          const double* xi = x + 3 * i;
          double gap = far;
          for_each_nearby(grid, cell_start, cell_end, order, xi, [&](int j) {
            if (spheres[j].body == si.body || !bodies[spheres[j].body].present) return;
            const double d[3] = {x[3 * j] - xi[0], x[3 * j + 1] - xi[1], x[3 * j + 2] - xi[2]};
            const double between =
                sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) - si.radius_m - spheres[j].radius_m;
            if (between < gap) gap = between;
          });
          for (int k = 0; k < nw; ++k) {
            if (!walls[k].active) continue;
            double normal[3];
            const double height = -dem_wall_overlap(walls[k], xi, si.radius_m, normal);
            if (height < gap) gap = height;
          }
          const int b = si.body;
          const DemBody& body = bodies[b];
          const double arm =
              sqrt(si.offset_m[0] * si.offset_m[0] + si.offset_m[1] * si.offset_m[1] +
                   si.offset_m[2] * si.offset_m[2]) +
              si.radius_m;
          const double* v = body.velocity_ms;
          const double* w = body.angular_velocity_rads;
          double speed = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) +
                         sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) * arm;
          if (body.free) {
            double a[3];
            for (int c = 0; c < 3; ++c) a[c] = extra[6 * b + c] / body.mass_kg + g[c];
            const double* t = extra + 6 * b + 3;
            double least = body.inertia_kgm2[0];
            if (body.inertia_kgm2[1] < least) least = body.inertia_kgm2[1];
            if (body.inertia_kgm2[2] < least) least = body.inertia_kgm2[2];
            const double accel = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]) +
                                 sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]) / least * arm;
            speed += accel * D;  // the speed it may reach by the end
          }
          out[0] = static_cast<float>(gap <= 0 ? 2 * far : far - gap);
          out[1] = static_cast<float>(speed);
        });
    const double smallest_gap = far - m[0];
    const double travel = 2 * (m[1] + wall_speed_ms_) * D;
    *reach_m = m[1] * D;
    *closing_m = travel;
    return smallest_gap > 1.5 * travel;
  }

  // Each sphere's candidates (placed and sorted): the spheres of other bodies and the active
  // walls within a gap of margin_m (at most r_max: the 27 cells hold them all), in the order a
  // scan of the cells and then the walls meets them.
  void list_candidates(double margin_m) {
    const int n = n_spheres_, nw = n_walls_;
    const DemGrid grid = grid_;
    const DemBody* bodies = bodies_.data();
    const DemSphere* spheres = spheres_.data();
    const DemWall* walls = walls_.data();
    const double* x = positions_.data();
    const std::int32_t* order = order_.data();
    const std::int32_t* cell_start = cell_start_.data();
    const std::int32_t* cell_end = cell_end_.data();
    std::int32_t* candidates = candidates_.data();
    int* candidate_counts = candidate_counts_.data();
    int* overflow = overflow_.data();
    exec_.label("dem candidates");
    exec_.for_each(
        n, CONCAL_LAMBDA(int i) {
          const DemSphere& si = spheres[i];
          int count = 0;
          auto keep = [&](int partner) {
            if (count < kDemCandidates) {
              candidates[i * kDemCandidates + count] = partner;
            } else {
              overflow[0] = 2;
            }
            ++count;
          };
          if (bodies[si.body].present) {
            const double* xi = x + 3 * i;
            for_each_nearby(grid, cell_start, cell_end, order, xi, [&](int j) {
              const DemSphere& sj = spheres[j];
              if (sj.body == si.body || !bodies[sj.body].present) return;
              const double d[3] = {x[3 * j] - xi[0], x[3 * j + 1] - xi[1], x[3 * j + 2] - xi[2]};
              const double reach = si.radius_m + sj.radius_m + margin_m;
              if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < reach * reach) keep(j);
            });
            for (int k = 0; k < nw; ++k) {
              if (!walls[k].active) continue;
              double normal[3];
              if (dem_wall_overlap(walls[k], xi, si.radius_m, normal) > -margin_m) keep(n + k);
            }
          }
          candidate_counts[i] = count < kDemCandidates ? count : kDemCandidates;
        });
  }

  // One sub-step of dt from the spheres' positions: sorted, listed with the contacts they have now.
  void sub_step(double dt, bool placed = false) {
    if (!placed) place_and_sort();
    list_candidates(0);
    sub_steps(dt, 1);
  }

  // `repeats` sub-steps of dt on the spheres' candidates (list_candidates): per sub-step the
  // contacts, then the bodies, which place their spheres for the next; one launch on the GPU for
  // all of them where the spheres and bodies fit one thread block (exec repeat_phases). The
  // contact histories alternate between the two slot buffers from sub-step to sub-step.
  void sub_steps(double dt, int repeats) {
    const int n = n_spheres_, nb = n_bodies_, nm = n_materials_;
    DemBody* bodies = bodies_.data();
    const DemSphere* spheres = spheres_.data();
    const DemWall* walls = walls_.data();
    const DemPairLaw* laws = laws_.data();
    const double* x = positions_.data();
    const std::int32_t* candidates = candidates_.data();
    const int* candidate_counts = candidate_counts_.data();
    double* loads = sphere_loads_.data();
    int* counts = counts_.data();
    DemSlot* slots_now = slots_.data();
    DemSlot* slots_next = next_slots_.data();
    int* overflow = overflow_.data();
    // Every contact of sphere i: its force and torque about its body's centre, and the history.
    const auto contacts = CONCAL_LAMBDA(int i, int r) {
      const DemSlot* old_slots = r % 2 == 0 ? slots_now : slots_next;
      DemSlot* new_slots = r % 2 == 0 ? slots_next : slots_now;
      const DemSphere& si = spheres[i];
      const DemBody& bi = bodies[si.body];
      const double* xi = x + 3 * i;
      double force[3] = {0, 0, 0}, torque[3] = {0, 0, 0};
      int count = 0;
      if (!bi.present) {
        for (int k = 0; k < kDemContactSlots; ++k) new_slots[i * kDemContactSlots + k].partner = -1;
        counts[i] = 0;
        for (int a = 0; a < 6; ++a) loads[6 * i + a] = 0;
        return;
      }
      // The pair's force on i at the contact point xc, from the surface point velocities.
      auto add = [&](int partner, const double normal[3], double overlap, double radius,
                     double mass, const double other_velocity[3], int other_material,
                     const double other_spin[3], double inertia) {
        double xc[3], arm[3];
        for (int a = 0; a < 3; ++a) {
          xc[a] = xi[a] + (si.radius_m - 0.5 * overlap) * normal[a];
          arm[a] = xc[a] - bi.position_m[a];
        }
        DemPair pair;
        for (int a = 0; a < 3; ++a) pair.normal[a] = normal[a];
        rigid_point_velocity(bi.velocity_ms, bi.angular_velocity_rads, arm, pair.relative_velocity);
        for (int a = 0; a < 3; ++a) pair.relative_velocity[a] -= other_velocity[a];
        pair.overlap_m = overlap;
        pair.effective_radius_m = radius;
        pair.effective_mass_kg = mass;
        pair.law = laws[si.material * nm + other_material];
        double spring[3] = {0, 0, 0};
        for (int k = 0; k < kDemContactSlots; ++k) {
          const DemSlot& old = old_slots[i * kDemContactSlots + k];
          if (old.partner < 0) break;
          if (old.partner == partner) {
            for (int a = 0; a < 3; ++a) spring[a] = old.spring_m[a];
            break;
          }
        }
        double f[3];
        const double f_n = dem_contact_force(pair, dt, spring, f);
        for (int a = 0; a < 3; ++a) force[a] += f[a];
        torque[0] += arm[1] * f[2] - arm[2] * f[1];
        torque[1] += arm[2] * f[0] - arm[0] * f[2];
        torque[2] += arm[0] * f[1] - arm[1] * f[0];
        const double relative_spin[3] = {bi.angular_velocity_rads[0] - other_spin[0],
                                         bi.angular_velocity_rads[1] - other_spin[1],
                                         bi.angular_velocity_rads[2] - other_spin[2]};
        dem_rolling_torque(pair.law.rolling_friction, radius, f_n, relative_spin, inertia, dt,
                           torque);
        if (count < kDemContactSlots) {
          DemSlot& slot = new_slots[i * kDemContactSlots + count];
          slot.partner = partner;
          for (int a = 0; a < 3; ++a) slot.spring_m[a] = spring[a];
        } else {
          overflow[0] = 1;
        }
        ++count;
      };
      const double inv_mi = bi.free ? 1.0 / bi.mass_kg : 0.0;
      // The smallest principal moment: the rolling torque's limit (dem_rolling_torque).
      auto inverse_inertia = [](const DemBody& b) {
        using std::fmin;
        return b.free ? 1.0 / fmin(b.inertia_kgm2[0], fmin(b.inertia_kgm2[1], b.inertia_kgm2[2]))
                      : 0.0;
      };
      const double inv_ii = inverse_inertia(bi);
      // A sphere of another body (its candidates are only those) touching i.
      auto touch_sphere = [&](int j) {
        const DemSphere& sj = spheres[j];
        const double d[3] = {x[3 * j] - xi[0], x[3 * j + 1] - xi[1], x[3 * j + 2] - xi[2]};
        const double dist2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        const double reach = si.radius_m + sj.radius_m;
        if (dist2 >= reach * reach || dist2 == 0) return;
        using std::sqrt;
        const double dist = sqrt(dist2);
        const double normal[3] = {d[0] / dist, d[1] / dist, d[2] / dist};
        const DemBody& bj = bodies[sj.body];
        // j's surface velocity at the contact point.
        double arm[3], vj[3];
        for (int a = 0; a < 3; ++a) {
          arm[a] = xi[a] + (si.radius_m - 0.5 * (reach - dist)) * normal[a] - bj.position_m[a];
        }
        rigid_point_velocity(bj.velocity_ms, bj.angular_velocity_rads, arm, vj);
        const double inv_mj = bj.free ? 1.0 / bj.mass_kg : 0.0;
        const double mass = 1.0 / (inv_mi + inv_mj);
        add(j, normal, reach - dist, analytic::effective_radius_m(si.radius_m, sj.radius_m), mass,
            vj, sj.material, bj.angular_velocity_rads, 1.0 / (inv_ii + inverse_inertia(bj)));
      };
      auto touch_wall = [&](int k) {
        const DemWall& w = walls[k];
        double normal[3];
        const double overlap = dem_wall_overlap(w, xi, si.radius_m, normal);
        if (overlap <= 0) return;
        // A wall is flat or curves more gently than the sphere: R* is the sphere's.
        const double still[3] = {0, 0, 0};  // walls translate
        add(n + k, normal, overlap, si.radius_m, 1.0 / inv_mi, w.velocity_ms, w.material, still,
            1.0 / inv_ii);
      };
      for (int c = 0; c < candidate_counts[i]; ++c) {
        const int partner = candidates[i * kDemCandidates + c];
        if (partner < n) {
          touch_sphere(partner);
        } else {
          touch_wall(partner - n);
        }
      }
      for (int k = count; k < kDemContactSlots; ++k) {
        new_slots[i * kDemContactSlots + k].partner = -1;
      }
      counts[i] = count < kDemContactSlots ? count : kDemContactSlots;
      for (int a = 0; a < 3; ++a) {
        loads[6 * i + a] = force[a];
        loads[6 * i + 3 + a] = torque[a];
      }
    };
    // Each body: its spheres' loads, the caller's, gravity; then Newton–Euler, and its spheres
    // placed from the new pose for the next sub-step.
    const double g[3] = {gravity_[0], gravity_[1], gravity_[2]};
    double* body_loads = body_loads_.data();
    const double* extra = extra_loads_.data();
    double* placed_x = positions_.data();
    const auto move = CONCAL_LAMBDA(int b, int) {
      DemBody& body = bodies[b];
      double f[3] = {0, 0, 0}, t[3] = {0, 0, 0};
      for (int s = body.sphere_begin; s < body.sphere_begin + body.sphere_count; ++s) {
        for (int a = 0; a < 3; ++a) {
          f[a] += loads[6 * s + a];
          t[a] += loads[6 * s + 3 + a];
        }
      }
      for (int a = 0; a < 3; ++a) {
        body_loads[6 * b + a] = f[a];
        body_loads[6 * b + 3 + a] = t[a];
      }
      if (!body.free) return;
      for (int a = 0; a < 3; ++a) {
        f[a] += extra[6 * b + a] + body.mass_kg * g[a];
        t[a] += extra[6 * b + 3 + a];
      }
      RigidState state = rigid_state_of(body);
      rigid_body_step(state, body.mass_kg, body.inertia_kgm2, f, t, dt);
      store_rigid_state(state, body);
      for (int s = body.sphere_begin; s < body.sphere_begin + body.sphere_count; ++s) {
        sphere_centre(body, spheres[s], placed_x + 3 * s);
      }
    };
    exec_.label("dem sub-steps");
    exec_.repeat_phases(n, nb, repeats, contacts, move);
    if (repeats % 2 == 1) std::swap(slots_, next_slots_);
    time_s_ += repeats * dt;
  }

  template <class T>
  void copy(const typename Exec::template Buffer<T>& from, typename Exec::template Buffer<T>& to,
            int n) {
    if (to.size() < static_cast<std::size_t>(n)) to.resize(static_cast<std::size_t>(n));
    const T* src = from.data();
    T* dst = to.data();
    exec_.for_each(
        n, CONCAL_LAMBDA(int i) { dst[i] = src[i]; });
  }

 private:
  static double fastest(const std::vector<DemWall>& walls) {
    double most = 0;
    for (const DemWall& w : walls) {
      if (w.active) {
        most = std::max(most, std::hypot(w.velocity_ms[0], w.velocity_ms[1], w.velocity_ms[2]));
      }
    }
    return most;
  }

  mutable Exec exec_;
  int n_spheres_ = 0, n_bodies_ = 0, n_walls_ = 0, n_materials_ = 0, n_cells_ = 0;
  double dt_ = 0, time_s_ = 0, saved_time_s_ = 0, r_max_ = 0;
  double wall_speed_ms_ = 0;  // the fastest wall's
  double gravity_[3] = {0, 0, 0};
  DemGrid grid_{};
  typename Exec::template Buffer<DemPairLaw> laws_;
  typename Exec::template Buffer<DemBody> bodies_;
  typename Exec::template Buffer<DemSphere> spheres_;
  typename Exec::template Buffer<DemWall> walls_;
  typename Exec::template Buffer<double> positions_;
  typename Exec::template Buffer<std::uint32_t> keys_, sorted_keys_;
  typename Exec::template Buffer<std::int32_t> order_, cell_start_, cell_end_;
  typename Exec::template Buffer<double> sphere_loads_, body_loads_, extra_loads_, kicks_;
  typename Exec::template Buffer<std::int32_t> candidates_;
  typename Exec::template Buffer<int> counts_, candidate_counts_, overflow_;
  typename Exec::template Buffer<DemSlot> slots_, next_slots_, saved_slots_;
  typename Exec::template Buffer<DemBody> saved_bodies_;
};

}  // namespace concal::solver
