#include "concal/virtual_rheometer/slump.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numbers>
#include <set>
#include <type_traits>
#include <utility>
#include <vector>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/files.hpp"
#include "concal/analytic/slump.hpp"
#include "concal/solver/run_loop.hpp"
#include "embedded_scenes.hpp"

namespace concal::virtual_rheometer {

const char* slump_scene_toml() {
  return embedded::kSlumpToml;
}

solver::Scene slump_scene() {
  return solver::parse_scene(embedded::kSlumpToml, "built-in slump scene");
}

void set_lift_speed(solver::Scene& scene, double lift_speed_ms) {
  for (auto& w : scene.walls) {
    if (w.remove_when_clear && w.motion.kind == solver::MotionKind::translate) {
      w.motion.velocity_ms = {0, 0, lift_speed_ms};
    }
  }
}

double plateau_viscosity_holding_yield_Pas(double tau_y_Pa, double end_time_s) {
  constexpr double kSeedEndTime_s = 5.0;
  return std::max(tau_y_Pa, 0.0) * kConeHeight_m * std::max(end_time_s, kSeedEndTime_s) /
         kHeldCreep_m;
}

int base_plate_index(const solver::Scene& scene) {
  for (std::size_t w = 0; w < scene.walls.size(); ++w) {
    if (scene.walls[w].shape.kind == solver::ShapeKind::plane) return static_cast<int>(w);
  }
  return -1;
}

void set_plate_slip(solver::Scene& scene, bool slip) {
  const int plate = base_plate_index(scene);
  if (plate < 0) {
    throw InputError(
        "--plate: the scene has no plane wall to be the base plate (add a [[wall]] with shape = "
        "\"plane\")");
  }
  scene.walls[static_cast<std::size_t>(plate)].slip = slip;
}

const char* plate_condition(const solver::Scene& scene) {
  const int plate = base_plate_index(scene);
  if (plate < 0) return "none";
  return scene.walls[static_cast<std::size_t>(plate)].slip ? "slip" : "no-slip";
}

PasteBase paste_base(const solver::Scene& scene) {
  if (scene.fluid.empty()) return {};
  const auto& f = scene.fluid.front();
  if (f.kind == solver::ShapeKind::box) {
    return {0.5 * (f.min_m[0] + f.max_m[0]), 0.5 * (f.min_m[1] + f.max_m[1]), f.min_m[2]};
  }
  return {f.center_m[0], f.center_m[1], f.z_min_m};
}

bool paste_is_abrams_cone(const solver::Scene& scene) {
  if (scene.fluid.size() != 1 || scene.fluid.front().kind != solver::ShapeKind::cone) return false;
  const auto& f = scene.fluid.front();
  const analytic::AbramsCone standard;
  const auto near = [](double a, double b) { return std::abs(a - b) <= 1e-3; };
  return near(f.radius_top_m, standard.radius_top_m) &&
         near(f.radius_bottom_m, standard.radius_bottom_m) &&
         near(f.z_max_m - f.z_min_m, standard.height_m);
}

double paste_volume_m3(const solver::Scene& scene) {
  double volume = 0;
  for (const auto& f : scene.fluid) {
    const double height = f.z_max_m - f.z_min_m;
    if (f.kind == solver::ShapeKind::box) {
      volume += (f.max_m[0] - f.min_m[0]) * (f.max_m[1] - f.min_m[1]) * (f.max_m[2] - f.min_m[2]);
    } else {
      volume += analytic::frustum_volume_m3(f.radius_bottom_m, f.radius_top_m, height);
    }
  }
  return volume;
}

SlumpMeasure measure_slump(const solver::ParticleArrays<double>& P, double dp, double time_s,
                           double max_speed_ms, double initial_height_m, PasteBase base) {
  SlumpMeasure m;
  m.time_s = time_s;
  m.max_speed_ms = max_speed_ms;
  const double centre_radius = std::max(2 * dp, 0.02);
  // The edge in each of the four axis directions (+x, +y, −x, −y): the farthest particle within
  // kEdgeSector_rad of it. A strip of ±dp about the axis read a rim one
  // particle thick through whichever particle sat in the strip, so a rim particle drifting out of
  // it moved a diameter by up to ~2 dp (36 mm at dp 20 mm); at ±10° the arc holds several rim
  // particles at any spacing, and the distance from the axis (not the projection) keeps a
  // circle's radius unbiased.
  const double cos_sector = std::cos(kEdgeSector_rad);
  double top = -1e9, lowest = 1e9;
  double edge[4] = {-1, -1, -1, -1};
  std::set<std::pair<long, long>> cells;
  for (int i = 0; i < P.size(); ++i) {
    if (P.kind[i] != std::uint8_t(solver::ParticleKind::fluid)) continue;
    const double x = P.x[i] - base.x_m, y = P.y[i] - base.y_m, z = P.z[i] - base.z_m;
    ++m.paste_particles;
    lowest = std::min(lowest, z);
    const double r = std::hypot(x, y);
    if (r <= centre_radius) top = std::max(top, z);
    const double along[4] = {x, y, -x, -y};
    for (int k = 0; k < 4; ++k) {
      if (along[k] >= cos_sector * r) edge[k] = std::max(edge[k], r);
    }
    cells.insert({std::lround(std::floor(x / dp)), std::lround(std::floor(y / dp))});
  }
  // A particle stands for a cube of side dp: the material reaches dp/2 beyond its centre.
  const double height = top > -1e8 ? top + 0.5 * dp : 0.0;
  m.slump_mm = 1e3 * (initial_height_m - height);
  const auto diameter_mm = [&](double a, double b) {
    return a >= 0 && b >= 0 ? 1e3 * (a + b + dp) : 0.0;
  };
  m.spread_x_mm = diameter_mm(edge[0], edge[2]);
  m.spread_y_mm = diameter_mm(edge[1], edge[3]);
  m.spread_mm = 0.5 * (m.spread_x_mm + m.spread_y_mm);
  const double area = static_cast<double>(cells.size()) * dp * dp;
  m.spread_area_mm = 1e3 * std::sqrt(4 * area / 3.14159265358979323846);
  m.lowest_mm = m.paste_particles > 0 ? 1e3 * lowest : 0.0;
  return m;
}

AggregateSpread aggregate_spread(const solver::ParticleArrays<double>& P,
                                 const std::vector<Stone>& stones, double front_radius_m,
                                 PasteBase base) {
  AggregateSpread a;
  a.stones = static_cast<int>(stones.size());
  const double inner = 0.5 * front_radius_m;
  a.centre_radius_mm = 1e3 * inner;
  double paste[2] = {0, 0}, stone[2] = {0, 0};  // centre, rim
  for (int i = 0; i < P.size(); ++i) {
    if (P.kind[i] != std::uint8_t(solver::ParticleKind::fluid)) continue;
    const double r = std::hypot(P.x[i] - base.x_m, P.y[i] - base.y_m);
    paste[r < inner ? 0 : 1] += P.mass[i] / P.rho[i];
  }
  double outermost = 0;
  for (const Stone& s : stones) {
    const double r = std::hypot(s.center_m[0] - base.x_m, s.center_m[1] - base.y_m);
    stone[r < inner ? 0 : 1] += s.volume_m3;
    outermost = std::max(outermost, r + s.radius_m);
  }
  auto share = [](double s, double p) { return s + p > 0 ? s / (s + p) : 0.0; };
  a.centre_fraction = share(stone[0], paste[0]);
  a.rim_fraction = share(stone[1], paste[1]);
  a.rim_over_centre = a.centre_fraction > 0 ? a.rim_fraction / a.centre_fraction : 0.0;
  a.halo_mm = stones.empty() ? 0.0 : 1e3 * (front_radius_m - outermost);
  return a;
}

std::vector<ProfilePoint> height_profile(const solver::ParticleArrays<double>& P, double dp,
                                         PasteBase base) {
  std::map<long, double> top;  // ring index → highest centre
  for (int i = 0; i < P.size(); ++i) {
    if (P.kind[i] != std::uint8_t(solver::ParticleKind::fluid)) continue;
    const double r = std::hypot(P.x[i] - base.x_m, P.y[i] - base.y_m);
    const long ring = std::lround(std::floor(r / dp));
    const double z = P.z[i] - base.z_m;
    auto [it, fresh] = top.emplace(ring, z);
    if (!fresh) it->second = std::max(it->second, z);
  }
  std::vector<ProfilePoint> profile;
  for (const auto& [ring, z] : top) {
    profile.push_back({1e3 * (static_cast<double>(ring) + 0.5) * dp, 1e3 * (z + 0.5 * dp)});
  }
  return profile;
}

void measure_slump_forces(solver::Simulation& sim, SlumpMeasure* m) {
  const solver::Scene& scene = sim.scene();
  const int plate = base_plate_index(scene);
  int cone = -1;
  for (std::size_t w = 0; w < scene.walls.size() && cone < 0; ++w) {
    if (scene.walls[w].shape.kind == solver::ShapeKind::cone) cone = static_cast<int>(w);
  }
  m->plate_load_N = m->cone_force_z_N = m->cone_face_normal_N = m->cone_face_drag_N = 0;
  auto frames = sim.body_frames();
  const auto loads = sim.measure_body_loads(frames);
  if (plate >= 0) m->plate_load_N = -loads[static_cast<std::size_t>(plate)].force_N[2];
  if (cone < 0) return;
  const auto c = static_cast<std::size_t>(cone);
  m->cone_force_z_N = loads[c].force_N[2];
  // The face: the cone's particles more than 1.5 dp above its lowest ones (none once it has been
  // taken out), with the radial force about its axis. The frustum's half-angle α: outward normal
  // (cos α r̂, sin α), upward tangent (−sin α r̂, cos α).
  frames[c].axial_from_m =
      sim.engine().body_bottom_m(cone) + 1.5 * scene.particle_spacing_m - frames[c].point_m[2];
  const solver::BodyLoad face = sim.measure_body_loads(frames)[c];
  const auto& shape = scene.walls[c].shape;
  const double alpha =
      std::atan2(shape.radius_bottom_m - shape.radius_top_m, shape.z_max_m - shape.z_min_m);
  m->cone_face_normal_N = face.radial_N * std::cos(alpha) + face.force_N[2] * std::sin(alpha);
  // The paste's force on the face along it, with the sign turned: the face's on the paste.
  m->cone_face_drag_N = -(-face.radial_N * std::sin(alpha) + face.force_N[2] * std::cos(alpha));
}

namespace {

// The narrowest width of the paste as placed (the cone's top diameter in the standard scene).
double paste_width_m(const solver::Scene& scene) {
  double width = 1e300;
  for (const auto& f : scene.fluid) {
    if (f.kind == solver::ShapeKind::box) {
      for (int a = 0; a < 3; ++a) {
        if (scene.dimension == 3 || a != 1) width = std::min(width, f.max_m[a] - f.min_m[a]);
      }
    } else {
      width = std::min({width, 2 * f.radius_bottom_m, 2 * f.radius_top_m, f.z_max_m - f.z_min_m});
    }
  }
  return width;
}

// The slump's record: the measures (measure_slump and the wall loads, with the run's totals so
// far) at the start, every output interval and at the stop, and when the cone cleared. Its saved
// state is the series so far, so that a restarted run's result is the whole run's.
class SlumpRecorder : public solver::Sampler {
 public:
  SlumpRecorder(double interval_s, PasteBase base, const solver::StepTotals& totals,
                SlumpResult& result)
      : Sampler(interval_s, [this](solver::Simulation& s) { sample(s); }),
        base_(base),
        totals_(totals),
        r_(result) {}
  SlumpRecorder(const SlumpRecorder&) = delete;  // its sampling function holds `this`
  SlumpRecorder& operator=(const SlumpRecorder&) = delete;

  std::optional<solver::StopReason> on_step(solver::Simulation& s,
                                            const solver::StepInfo& info) override {
    if (r_.cone_clear_s < 0 && !s.walls_pending_removal() && !s.wall_events().empty()) {
      r_.cone_clear_s = s.time_s();
    }
    return Sampler::on_step(s, info);
  }
  std::string saved_state() const override {
    if (!before_stop_.empty()) return before_stop_;
    static_assert(std::is_trivially_copyable_v<SlumpMeasure>);
    solver::StateWriter w;
    save_schedule(w);
    w.put(initial_height_m_);
    w.put(r_.cone_clear_s);
    w.put_array(r_.series);
    return w.bytes();
  }
  void restore(solver::Simulation&, const std::string& state) override {
    solver::StateReader in(state, "the checkpoint");
    restore_schedule(in);
    initial_height_m_ = in.real();
    r_.cone_clear_s = in.real();
    r_.series = in.array<SlumpMeasure>();
  }
  double initial_height_m() const { return initial_height_m_; }

 private:
  void sample(solver::Simulation& s) {
    SlumpMeasure forces;
    measure_slump_forces(s, &forces);
    SlumpMeasure m = measure_slump(s.snapshot(), s.scene().particle_spacing_m, s.time_s(),
                                   s.max_fluid_speed_ms(), initial_height_m_, base_);
    // The slump is counted from the height measured at t = 0 (the lattice rounds the cone's
    // 300 mm by up to dp/2).
    if (r_.series.empty()) {
      initial_height_m_ -= 1e-3 * m.slump_mm;
      m.slump_mm = 0;
    }
    m.plate_load_N = forces.plate_load_N;
    m.cone_force_z_N = forces.cone_force_z_N;
    m.cone_face_normal_N = forces.cone_face_normal_N;
    m.cone_face_drag_N = forces.cone_face_drag_N;
    m.steps = s.steps();
    m.picard_iterations = totals_.picard_iterations;
    m.cg_iterations = totals_.cg_iterations;
    r_.series.push_back(m);
  }

  PasteBase base_;
  const solver::StepTotals& totals_;
  SlumpResult& r_;
  double initial_height_m_ = kConeHeight_m;
};

// The checkpoint file a run with `settings` writes.
std::string slump_checkpoint_path(const SlumpSettings& settings) {
  return (std::filesystem::path(settings.out_dir) / "checkpoint.bin").string();
}

}  // namespace

SlumpResult run_slump(const solver::Scene& scene, solver::Backend backend,
                      const SlumpSettings& settings, const solver::Checkpoint* restart) {
  namespace fs = std::filesystem;
  // Fewer than 2 particles across the cone's top leave no cone to lift (at dp = 0.3 m the
  // "spread" was 0 and the "slump" 150 mm): refuse. Below 5 the run still shows stability and
  // trends, and says it is not a measurement.
  const double width_m = paste_width_m(scene);
  const double across = width_m / scene.particle_spacing_m;
  if (across < 2) {
    throw InputError(fmt::format(
        "dp = {} m puts {:.2g} particles across the paste's narrowest width ({:.0f} mm): the "
        "mould is not resolved; use dp <= {:.3g} m (0.005-0.015 m to measure the Abrams cone)",
        scene.particle_spacing_m, across, 1e3 * width_m, width_m / 2));
  }
  solver::Simulation sim(scene, backend);
  sim.set_profiling(settings.profile);
  SlumpResult r;
  r.dp_m = scene.particle_spacing_m;
  r.cfl = scene.cfl;
  r.backend = sim.backend_description();
  r.viscosity_integration = sim.viscosity_choice();
  r.stages = sim.stage_names();
  r.particles = sim.engine().size();
  const bool files = !settings.out_dir.empty();
  // A restart that cannot go on is refused before anything is written.
  const bool checkpointed = settings.checkpoint_every_s > 0 || restart;
  const std::string run_key = settings.run_key + "\nbackend " + r.backend;
  if (checkpointed && !files) {
    throw InputError("--checkpoint-every-s and --restart keep OUT/checkpoint.bin: give --out");
  }
  if (restart) solver::require_run(*restart, run_key);
  if (files) fs::create_directories(settings.out_dir);
  const PasteBase base = paste_base(scene);
  solver::StepTotals totals;
  SlumpRecorder record(scene.output_interval_s, base, totals, r);
  solver::RestRule rest(settings.rest_speed_ms, settings.rest_hold_s,
                        [](solver::Simulation& s) { return !s.walls_pending_removal(); });
  solver::WallTimeLimit wall_limit(settings.max_wall_s);
  solver::ProgressReporter progress(settings.progress, [&](solver::Simulation& s,
                                                           const solver::StepInfo& info) {
    const auto& last = r.series.back();
    return fmt::format("t = {:.3f} s  step {}  dt {:.2g} s ({})  slump {:.0f} mm  spread {:.0f} mm",
                       s.time_s(), s.steps(), info.dt_s, info.limit, last.slump_mm, last.spread_mm);
  });
  std::vector<solver::Observer*> observers{&totals, &record};
  std::optional<solver::FrameWriter> frames;
  if (files && settings.vtk_every_s > 0) {
    frames.emplace(settings.out_dir, settings.vtk_every_s, "slump.pvd");
    observers.push_back(&*frames);
  }
  for (solver::Observer* o :
       std::initializer_list<solver::Observer*>{&rest, &wall_limit, &progress}) {
    observers.push_back(o);
  }
  // Last: it saves what the others made of the step (run_loop.hpp). A restarted run keeps
  // writing checkpoints, at the interval it continues when given none.
  std::optional<solver::CheckpointWriter> checkpoints;
  if (checkpointed) {
    checkpoints.emplace(slump_checkpoint_path(settings), settings.checkpoint_every_s, run_key,
                        &observers);
    observers.push_back(&*checkpoints);
  }
  const solver::RunLoopResult loop = solver::run_loop(sim, observers, restart);
  r.started_at_s = restart ? restart->time_s : 0.0;
  r.picard_iterations = totals.picard_iterations;
  r.cg_iterations = totals.cg_iterations;
  r.dem_sub_steps = sim.dem_sub_steps();
  switch (loop.stop.kind) {
    case solver::StopKind::at_rest:
      r.stopped = true;
      r.rest_since_s = rest.rest_since_s();
      r.stop_reason = loop.stop.message;
      break;
    case solver::StopKind::failed:
      r.failed = true;
      r.failure = loop.stop.message;
      r.stop_reason = "failed: " + r.failure;
      break;
    case solver::StopKind::interrupted:
      r.stop_reason = loop.stop.message + " (not at rest)";
      r.interrupted = true;
      break;
    case solver::StopKind::wall_time:
      r.stop_reason = loop.stop.message + " (not at rest)";
      r.wall_time_limited = true;
      break;
    default:
      r.stop_reason = fmt::format("end time {:.3g} s reached (not yet at rest)", scene.end_time_s);
  }
  r.final = r.series.back();
  r.final_profile = height_profile(sim.snapshot(), r.dp_m, base);
  if (!scene.aggregates.empty()) {
    std::vector<Stone> stones;
    const auto& bodies = sim.aggregates();
    for (std::size_t k = 0; k < bodies.size(); ++k) {
      if (!bodies[k].present) continue;
      Stone s;
      for (int a = 0; a < 3; ++a) s.center_m[a] = bodies[k].position_m[a];
      s.radius_m = scene.aggregates[k].radius_m;
      s.volume_m3 = scene.aggregates[k].volume_m3();
      stones.push_back(s);
    }
    r.final_aggregate = aggregate_spread(sim.snapshot(), stones, 0.5e-3 * r.final.spread_mm, base);
  }
  r.paste_lost = r.series.front().paste_particles - r.final.paste_particles;
  for (const auto& m : r.series) {
    r.leaked_through_plate = r.leaked_through_plate || m.lowest_mm < -500 * r.dp_m;
    r.max_speed_ms = std::max(r.max_speed_ms, m.max_speed_ms);
  }
  r.max_mach = r.max_speed_ms / scene.material.sound_speed_ms;
  r.final_time_s = sim.time_s();
  r.steps = sim.steps();
  r.wall_s = loop.wall_s;
  r.events = sim.wall_events();
  // Measured on seven slump cases at dp 20 mm (docs/slump.md, "The numerics the scene sets"): 0.4
  // as 0.2 to 0.8 mm, 0.5 lopsided fast flows, 0.6 a blow-up.
  if (scene.cfl > 0.4) {
    r.events.push_back(fmt::format(
        "WARNING: cfl {} is above 0.4, the largest measured to give the slump of cfl 0.2; fast "
        "flows go lopsided at 0.5 and unstable at 0.6",
        scene.cfl));
  }
  if (across < 5) {
    r.events.push_back(fmt::format(
        "WARNING: dp = {} m puts only {:.2g} particles across the paste's narrowest width: a "
        "check of "
        "stability and trends, not a measurement (docs/slump.md: the slump has converged "
        "to ~1 mm at dp = 0.015 m)",
        scene.particle_spacing_m, across));
  }
  if (r.max_mach > 0.1) {
    r.events.push_back(fmt::format(
        "WARNING: the paste reached {:.3g} m/s = {:.2f} c0 (above 0.1 c0 density errors exceed "
        "1 %): raise the scene's reference_speed_ms or sound_speed_ms",
        r.max_speed_ms, r.max_mach));
  }
  // A weak regularisation does not hold the yield stress: near τy the paste creeps at up to γ̇·H
  // with γ̇ = τy/η0 (analytic::creep_shear_rate_at_yield_s), an upper bound since not all of it
  // stands at τy. On the built-in scene at dp 30 mm (`concal study slump --dp-list-m 0.03
  // --plateau-ratios 10,100,1000,100000`, docs/slump.md "The law and its plateau") plateaus of
  // 1e5 / 1e4 / 1e3 / 1e2 / 10 μp slump −0.1 / 0 / +4.4 / +20.8 / +46.2 mm beyond the default
  // 1e4, against bounds over 5 s of 0.15 / 1.5 / 15 / 150 / 1500 mm. Warning from a 10 mm bound
  // flags 1e3 μp and weaker, whose excess is already 4× the ~1 mm the slump moves with dp from
  // 15 mm on, and leaves the default alone.
  constexpr double kWarnCreepOverRun_m = 0.010;
  const double creep_rate_s = analytic::creep_shear_rate_at_yield_s(scene.material.law);
  const double creep_speed_ms = creep_rate_s * record.initial_height_m();
  if (creep_speed_ms * scene.end_time_s > kWarnCreepOverRun_m) {
    r.events.push_back(fmt::format(
        "WARNING: the {} law holds tau_y = {:.4g} Pa only as a viscosity of {:.3g} Pa·s at rest: "
        "near the yield stress the paste shears at up to ~{:.3g} 1/s and creeps at up to ~{:.3g} "
        "mm/s, ~{:.0f} mm over {:.3g} s, so the slump measures the regularisation as well as "
        "tau_y (raise mu_max_Pas, or tau_y × m_s, to {:.3g} Pa·s to hold it to a creep of {:.3g} "
        "mm)",
        analytic::to_string(scene.material.law.kind), scene.material.law.tau_y_Pa,
        analytic::apparent_viscosity(scene.material.law, 0.0), creep_rate_s, 1e3 * creep_speed_ms,
        1e3 * creep_speed_ms * scene.end_time_s, scene.end_time_s,
        plateau_viscosity_holding_yield_Pas(scene.material.law.tau_y_Pa, scene.end_time_s),
        1e3 * kHeldCreep_m));
  }
  r.phase_seconds = sim.phase_seconds();
  // The sample one second before the end (or the first one).
  const SlumpMeasure* earlier = &r.series.front();
  for (const auto& s : r.series) {
    if (s.time_s <= r.final_time_s - 1.0 + 1e-9) earlier = &s;
  }
  r.last_second_slump_change_mm = r.final.slump_mm - earlier->slump_mm;
  r.last_second_spread_change_mm = r.final.spread_mm - earlier->spread_mm;
  if (r.stopped) {
    const auto at_rest = std::find_if(r.series.begin(), r.series.end(), [&](const auto& s) {
      return s.time_s >= r.rest_since_s - 1e-12;
    });
    r.at_rest_slump_change_mm = r.final.slump_mm - at_rest->slump_mm;
    r.at_rest_spread_change_mm = r.final.spread_mm - at_rest->spread_mm;
  }
  const auto& law = scene.material.law;
  if (!r.stopped && law.tau_y_Pa > 0 && r.cone_clear_s >= 0) {
    const bool power_law =
        law.kind == analytic::ModelKind::herschel_bulkley || law.kind == analytic::ModelKind::hbp;
    std::vector<double> t, slump, spread;
    for (const auto& s : r.series) {
      t.push_back(s.time_s);
      slump.push_back(s.slump_mm);
      spread.push_back(s.spread_mm);
    }
    const double from_s = std::max(r.cone_clear_s, 0.5 * r.final_time_s);
    const double n = power_law ? law.n : 1.0;
    r.arrest_slump_mm = analytic::extrapolate_to_arrest(t, slump, n, from_s);
    r.arrest_spread_mm = analytic::extrapolate_to_arrest(t, spread, n, from_s);
  }
  r.t500_s = time_to_spread_s(r.series, kT500Spread_mm);
  if (files) {
    std::string csv =
        "time_s,slump_mm,spread_mm,spread_x_mm,spread_y_mm,spread_area_mm,max_speed_ms,steps,"
        "picard_iterations,cg_iterations,plate_load_N,cone_force_z_N,cone_face_normal_N,"
        "cone_face_drag_N\n";
    for (const auto& s : r.series) {
      csv += fmt::format(
          "{:.6g},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.6g},{},{},{},{:.4f},{:.4f},{:.4f},{:.4f}\n",
          s.time_s, s.slump_mm, s.spread_mm, s.spread_x_mm, s.spread_y_mm, s.spread_area_mm,
          s.max_speed_ms, s.steps, s.picard_iterations, s.cg_iterations, s.plate_load_N,
          s.cone_force_z_N, s.cone_face_normal_N, s.cone_face_drag_N);
    }
    write_file_atomically((fs::path(settings.out_dir) / "slump_timeseries.csv").string(), csv);
  }
  return r;
}

std::optional<double> time_to_spread_s(const std::vector<SlumpMeasure>& series, double spread_mm) {
  for (std::size_t k = 0; k < series.size(); ++k) {
    if (series[k].spread_mm < spread_mm) continue;
    if (k == 0) return series[0].time_s;
    const SlumpMeasure &a = series[k - 1], &b = series[k];
    return a.time_s +
           (b.time_s - a.time_s) * (spread_mm - a.spread_mm) / (b.spread_mm - a.spread_mm);
  }
  return std::nullopt;
}

double slump_at_arrest_mm(const SlumpResult& r) {
  return r.arrest_slump_mm.valid ? r.arrest_slump_mm.arrested : r.final.slump_mm;
}

double spread_at_arrest_mm(const SlumpResult& r) {
  return r.arrest_spread_mm.valid ? r.arrest_spread_mm.arrested : r.final.spread_mm;
}

}  // namespace concal::virtual_rheometer
