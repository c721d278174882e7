#include "concal/virtual_rheometer/pump.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/pipe_flow.hpp"
#include "concal/solver/bodies.hpp"
#include "concal/solver/run_loop.hpp"
#include "embedded_scenes.hpp"

namespace concal::virtual_rheometer {

namespace {

constexpr double kPi = std::numbers::pi;

// Spacings across the pipe's radius below which the sheared layer at the wall is not resolved.
constexpr double kLeastSpacingsAcrossRadius = 3;

// The piston's pressure over the steady flow's G·L above which it is not read as the flow's: the
// no-slip and stiff-layer runs read 0.90–1.19 (docs/pump.md).
constexpr double kPistonPressureTrusted = 1.5;
// The paste moves as a plug where its speed is within this fraction of the axis'.
constexpr double kPlugSpeedFraction = 0.02;

// Slices for the paste's gradient keep this many pipe diameters from the piston and the open end,
// where the flow turns from the piston's plug and into the free jet.
constexpr double kEndClearanceDiameters = 1;

// The piston's motion as the body table evaluates it, for its travel over time.
solver::BodyMotion piston_motion(const solver::Wall& piston) {
  solver::BodyMotion m;
  m.kind = solver::MotionKind::translate;
  m.table_count = static_cast<int>(piston.motion.table.size());
  m.start_s = piston.motion.start_s;
  m.stop_s = piston.motion.stop_s;
  return m;
}

double piston_travel_m(const solver::Wall& piston, double t) {
  double d[3];
  solver::motion_integral(piston_motion(piston), piston.motion.table.data(), 0.0, t, d);
  return d[2];
}

// The least-squares slope and intercept of y against x; NaN with fewer than two distinct x.
struct Line {
  double slope = std::numeric_limits<double>::quiet_NaN();
  double intercept = std::numeric_limits<double>::quiet_NaN();
};
Line fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  if (x.size() < 2) return {};
  double sx = 0, sy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
  }
  const double mx = sx / n, my = sy / n;
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  if (!(sxx > 0)) return {};
  Line line;
  line.slope = sxy / sxx;
  line.intercept = my - line.slope * mx;
  return line;
}

// The paste's gradient along the pipe between `from_m` and `to_m` (z): slices one spacing thick,
// each its particles' mean pressure, and the line through them. Returns −dp/dz (the gradient that
// drives the flow, positive), NaN with fewer than 4 slices.
double paste_gradient_Pa_m(const solver::ParticleArrays<double>& p, double from_m, double to_m,
                           double dp) {
  const int slices = static_cast<int>(std::floor((to_m - from_m) / dp));
  if (slices < 4) return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> sum(static_cast<std::size_t>(slices), 0.0);
  std::vector<int> count(static_cast<std::size_t>(slices), 0);
  for (int i = 0; i < p.size(); ++i) {
    if (p.kind[i] != static_cast<std::uint8_t>(solver::ParticleKind::fluid)) continue;
    if (p.z[i] < from_m || p.z[i] >= from_m + slices * dp) continue;
    const auto k = static_cast<std::size_t>((p.z[i] - from_m) / dp);
    sum[k] += p.pressure[i];
    ++count[k];
  }
  std::vector<double> z, mean;
  for (std::size_t k = 0; k < sum.size(); ++k) {
    if (count[k] == 0) continue;
    z.push_back(from_m + (static_cast<double>(k) + 0.5) * dp);
    mean.push_back(sum[k] / count[k]);
  }
  if (z.size() < 4) return std::numeric_limits<double>::quiet_NaN();
  return -fit_line(z, mean).slope;
}

// Rings of one spacing about the pipe's axis over one diameter of the column centred at z_mid.
std::vector<PumpRing> speed_profile(const solver::ParticleArrays<double>& p, double radius_m,
                                    double z_mid, double diameter_m, double dp,
                                    double piston_speed_ms) {
  const int rings = static_cast<int>(std::ceil(radius_m / dp));
  std::vector<PumpRing> out(static_cast<std::size_t>(rings));
  std::vector<double> speed(out.size(), 0.0), rate(out.size(), 0.0);
  for (int i = 0; i < p.size(); ++i) {
    if (p.kind[i] != static_cast<std::uint8_t>(solver::ParticleKind::fluid)) continue;
    if (std::abs(p.z[i] - z_mid) > 0.5 * diameter_m) continue;
    const double r = std::hypot(p.x[i], p.y[i]);
    const auto k = static_cast<std::size_t>(std::min(rings - 1, static_cast<int>(r / dp)));
    speed[k] += p.vz[i];
    rate[k] += p.shear_rate[i];
    ++out[k].particles;
  }
  for (std::size_t k = 0; k < out.size(); ++k) {
    out[k].radius_m = (static_cast<double>(k) + 0.5) * dp;
    if (out[k].particles == 0) continue;
    out[k].speed_over_piston = speed[k] / out[k].particles / piston_speed_ms;
    out[k].shear_rate_s = rate[k] / out[k].particles;
  }
  return out;
}

// A piece's track while the run samples it: its PumpPiece and the steady part's sums.
struct PieceTrack {
  PumpPiece piece;
  double r_sum_m = 0, speed_sum_ms = 0;
};

// The pieces at a sample: each present one's place (and, in the steady part while in the column,
// its distance from the axis and axial speed summed), when each left, and the column's count and
// mean r/(R − a) into the sample.
void track_pieces(const solver::Simulation& s, const double axis[3], double R, double L,
                  PumpSample& sample, bool steady, std::vector<PieceTrack>* tracks) {
  const std::vector<solver::DemBody>& bodies = s.aggregates();
  const double face_m = sample.piston_travel_m;
  double position_sum = 0;
  int in_column = 0;
  for (std::size_t k = 0; k < bodies.size(); ++k) {
    PieceTrack& t = (*tracks)[k];
    const solver::DemBody& b = bodies[k];
    if (!b.present) {
      if (t.piece.left_at_s < 0) t.piece.left_at_s = sample.time_s;
      continue;
    }
    const double r = std::hypot(b.position_m[0] - axis[0], b.position_m[1] - axis[1]);
    t.piece.end_r_m = r;
    t.piece.end_z_m = b.position_m[2];
    if (b.position_m[2] < face_m || b.position_m[2] > L) continue;
    ++in_column;
    position_sum += r / (R - t.piece.radius_m);
    if (steady) {
      ++t.piece.steady_samples;
      t.r_sum_m += r;
      t.speed_sum_ms += b.velocity_ms[2];
    }
  }
  sample.pieces_in_column = in_column;
  sample.piece_radial_position =
      in_column > 0 ? position_sum / in_column : std::numeric_limits<double>::quiet_NaN();
}

// The outer edge of the first rings that move within kPlugSpeedFraction of the innermost's speed.
double plug_edge_m(const std::vector<PumpRing>& profile, double dp) {
  const PumpRing* axis = nullptr;
  for (const PumpRing& ring : profile) {
    if (ring.particles > 0) {
      axis = &ring;
      break;
    }
  }
  if (!axis) return 0.0;
  double edge = 0;
  for (const PumpRing& ring : profile) {
    if (ring.particles == 0) continue;
    if (ring.speed_over_piston < (1 - kPlugSpeedFraction) * axis->speed_over_piston) break;
    edge = ring.radius_m + 0.5 * dp;
  }
  return edge;
}

}  // namespace

const char* pump_scene_toml() {
  return embedded::kPumpToml;
}

solver::Scene pump_scene() {
  return solver::parse_scene(embedded::kPumpToml, "built-in pump scene");
}

double PumpSpec::pipe_length_or_default_m() const {
  return pipe_length_m ? *pipe_length_m : stroke_m + 2 * pipe_diameter_m;
}

PreparedPump prepare_pump(const PumpSpec& spec) {
  PreparedPump out;
  solver::Scene& scene = out.scene;
  scene = pump_scene();
  out.law_note = set_paste(spec, &scene);
  auto positive = [](double value, const char* option, const char* unit) {
    if (!(std::isfinite(value) && value > 0)) {
      throw InputError(fmt::format("{}: {} {} must be > 0", option, value, unit));
    }
  };
  positive(spec.piston_speed_ms, "--piston-speed-ms", "m/s");
  positive(spec.stroke_m, "--stroke-m", "m");
  positive(spec.pipe_diameter_m, "--pipe-diameter-m", "m");
  positive(spec.sample_hz, "--sample-hz", "Hz");
  positive(spec.ramp_s, "--ramp-s", "s");
  const double D = spec.pipe_diameter_m, R = 0.5 * D, L = spec.pipe_length_or_default_m();
  positive(L, "--pipe-length-m", "m");
  // A piston pushing paste 5 m/s is a jet, not pumping (a pump's piston moves at ~0.1 m/s).
  if (spec.piston_speed_ms > 5) {
    throw InputError(
        fmt::format("--piston-speed-ms: {} m/s must be at most 5", spec.piston_speed_ms));
  }
  if (spec.stroke_m > L - D) {
    throw InputError(fmt::format(
        "--stroke-m: a {} m stroke leaves {:.3g} m of paste in a {} m pipe; the column must stay "
        "at least a diameter ({} m) long: use --stroke-m <= {:.3g} or a longer --pipe-length-m",
        spec.stroke_m, L - spec.stroke_m, L, D, L - D));
  }
  const double dp = scene.particle_spacing_m;
  if (R / dp < kLeastSpacingsAcrossRadius) {
    throw InputError(fmt::format(
        "--dp-m {} m puts {:.2g} particles across the pipe's radius ({:.0f} mm): the flow is not "
        "resolved; use --dp-m <= {:.3g} m",
        dp, R / dp, 1e3 * R, R / kLeastSpacingsAcrossRadius));
  }
  solver::Shape& paste = scene.fluid.at(0);
  paste.radius_bottom_m = paste.radius_top_m = R;
  paste.z_min_m = 0;
  paste.z_max_m = L;
  solver::Wall& pipe = scene.walls[wall_index(scene, "pipe")];
  const int layers = pipe.shape.layers;
  solver::Wall& piston = scene.walls[wall_index(scene, "piston")];
  piston.shape.radius_bottom_m = piston.shape.radius_top_m = R;
  piston.shape.z_min_m = -layers * dp;
  piston.shape.z_max_m = 0;
  pipe.shape.radius_bottom_m = pipe.shape.radius_top_m = R;
  pipe.shape.z_min_m = piston.shape.z_min_m;
  pipe.shape.z_max_m = L;
  pipe.slip = spec.wall == PipeWall::slip;
  if (spec.wall != PipeWall::lubrication && spec.lubrication.viscosity_Pas > 0) {
    throw InputError(fmt::format(
        "--lubrication-viscosity-Pas applies to a lubricated wall only, and the wall is {}: add "
        "--wall lubrication or leave it out",
        to_string(spec.wall)));
  }
  if (spec.wall == PipeWall::lubrication) {
    if (!(spec.lubrication.thickness_m > 0)) {
      throw InputError(fmt::format(
          "--lubrication-layer-m {} m: a lubrication layer needs a thickness > 0 (about 0.002)",
          spec.lubrication.thickness_m));
    }
    if (!(spec.lubrication.viscosity_Pas > 0)) {
      throw InputError(
          "--wall lubrication needs --lubrication-viscosity-Pas, the layer's viscosity (> 0; "
          "Kaplan's viscous constant k = μ_l/δ from a tribometer times the layer's thickness)");
    }
    pipe.lubrication = spec.lubrication;
  }
  // The piston from rest to its speed over the ramp, held until the stroke is done: the run ends
  // there, after ramp/2 + stroke/V.
  const double V = spec.piston_speed_ms;
  scene.end_time_s = 0.5 * spec.ramp_s + spec.stroke_m / V;
  solver::MotionSample rest, moving, end;
  rest.time_s = 0;
  moving.time_s = spec.ramp_s;
  moving.value[2] = V;
  end.time_s = scene.end_time_s + spec.ramp_s;
  end.value[2] = V;
  piston.motion.kind = solver::MotionKind::translate;
  piston.motion.table = {rest, moving, end};
  const double half_m = R + (layers + 2) * dp;
  scene.domain_min_m = {-half_m, -half_m, piston.shape.z_min_m - 2 * dp};
  // The open end: paste past it leaves the domain a spacing later and is removed.
  scene.domain_max_m = {half_m, half_m, L + dp};
  // Aggregate fills the pipe's paste as it fills the line (a spacing from the wall and the
  // piston); pieces leaving by the open end leave the computation as the paste does.
  out.aggregate = place_in_scene(spec.aggregate, scene, paste);
  if (out.aggregate) scene.aggregates = out.aggregate->pieces;
  scene.aggregates.insert(scene.aggregates.end(), spec.pieces.begin(), spec.pieces.end());
  // c0 from the largest pressure the column needs, its compression p/(ρc0²) at 1 % (c0² = 100
  // p/ρ): the steady flow's gradient over the whole pipe, or the force that accelerates the column
  // to the piston's speed over the ramp, ρ L V/t_ramp (a plug sliding on a lubrication layer
  // needs little of the first and all of the second: with c0 from G·L alone its start-up
  // compressed it by 3.5 % and pressed paste into the pipe's wall); and at least 10× the fastest
  // paste (twice the piston's, a Newtonian's axis).
  const double flow = V * kPi * R * R;
  const double gradient =
      analytic::pressure_gradient_for_flow_Pa_m(scene.material.law, R, flow, pipe.lubrication);
  const double rho = scene.material.density_kgm3;
  const double start_up_Pa = std::max(gradient * L, rho * L * V / spec.ramp_s);
  const double pressure_speed_ms =
      std::sqrt(100 * start_up_Pa / rho) / scene.material.sound_speed_factor;
  scene.material.reference_speed_ms = std::max(pressure_speed_ms, 2 * V);
  scene.material.sound_speed_ms =
      scene.material.sound_speed_factor * scene.material.reference_speed_ms;
  solver::validate(scene);
  return out;
}

const char* to_string(PipeWall wall) {
  switch (wall) {
    case PipeWall::slip:
      return "slip";
    case PipeWall::lubrication:
      return "lubrication";
    default:
      return "no-slip";
  }
}

PumpResult run_pump(const PumpSpec& spec, solver::Backend backend) {
  const PreparedPump prepared = prepare_pump(spec);
  const solver::Scene& scene = prepared.scene;
  solver::Simulation sim(scene, backend);
  sim.set_profiling(spec.profile);
  PumpResult r;
  r.law = scene.material.law;
  r.law_note = prepared.law_note;
  r.density_kgm3 = scene.material.density_kgm3;
  r.pipe_diameter_m = spec.pipe_diameter_m;
  r.pipe_length_m = spec.pipe_length_or_default_m();
  r.stroke_m = spec.stroke_m;
  r.piston_speed_ms = spec.piston_speed_ms;
  r.ramp_s = spec.ramp_s;
  r.wall = spec.wall;
  r.lubrication = scene.walls[wall_index(scene, "pipe")].lubrication;
  record_setup(sim, &r);
  const double D = r.pipe_diameter_m, R = 0.5 * D, L = r.pipe_length_m;
  const double area = kPi * R * R;
  r.flow_m3s = r.piston_speed_ms * area;

  // The steady pipe flow of the law as simulated, at the piston's flow rate.
  const analytic::LubricationLayer& layer = r.lubrication;
  r.reference_gradient_Pa_m =
      analytic::pressure_gradient_for_flow_Pa_m(r.law, R, r.flow_m3s, layer);
  r.reference_wall_stress_Pa = 0.5 * r.reference_gradient_Pa_m * R;
  r.reference_slip_speed_ms = analytic::slip_speed_ms(layer, r.reference_wall_stress_Pa);
  const double tau_y = analytic::yield_stress_Pa(r.law);
  r.reference_plug_radius_m = std::min(R, 2 * tau_y / r.reference_gradient_Pa_m);
  if (tau_y > 0 && (r.law.kind == analytic::ModelKind::bingham ||
                    r.law.kind == analytic::ModelKind::bi_viscosity)) {
    analytic::PipeBingham ideal;
    ideal.radius_m = R;
    ideal.tau_y_Pa = tau_y;
    ideal.mu_p_Pas = r.law.mu;
    ideal.layer_thickness_m = layer.thickness_m;
    ideal.layer_viscosity_Pas = layer.viscosity_Pas;
    r.buckingham_reiner_gradient_Pa_m =
        analytic::pressure_gradient_for_flow_Pa_m(ideal, r.flow_m3s);
  }

  // Steady from the ramp's end plus the time the pipe's shear takes to cross its radius,
  // ρR²/μ with μ the law's apparent viscosity at the wall's stress, and at least a tenth of the
  // stroke's time.
  const double wall_rate = analytic::shear_rate_at_stress_s(r.law, r.reference_wall_stress_Pa);
  const double wall_viscosity = wall_rate > 0 ? r.reference_wall_stress_Pa / wall_rate
                                              : analytic::apparent_viscosity(r.law, 0.0);
  const double diffusion_s = r.density_kgm3 * R * R / wall_viscosity;
  r.steady_from_s = r.ramp_s + std::max(diffusion_s, 0.1 * r.stroke_m / r.piston_speed_ms);
  const std::size_t piston = wall_index(scene, "piston");
  const solver::Wall& piston_wall = scene.walls[piston];
  const auto frames = sim.body_frames();
  const double* axis = scene.walls[wall_index(scene, "pipe")].shape.center_m.data();
  std::vector<PieceTrack> tracks(scene.aggregates.size());
  for (std::size_t k = 0; k < tracks.size(); ++k) {
    PumpPiece& p = tracks[k].piece;
    const solver::Aggregate& a = scene.aggregates[k];
    p.radius_m = a.radius_m;
    p.start_r_m = p.end_r_m = std::hypot(a.center_m[0] - axis[0], a.center_m[1] - axis[1]);
    p.start_z_m = p.end_z_m = a.center_m[2];
  }
  solver::Sampler sampler(1.0 / spec.sample_hz, [&](solver::Simulation& s) {
    const auto loads = s.measure_body_loads(frames);
    PumpSample sample;
    sample.time_s = s.time_s();
    sample.piston_travel_m = piston_travel_m(piston_wall, sample.time_s);
    sample.column_m = L - sample.piston_travel_m;
    // The paste pushes the piston back (−z): the pressure the drive supplies is its opposite.
    sample.pressure_Pa = -loads[piston].force_N[2] / area;
    const double clearance = kEndClearanceDiameters * D;
    sample.paste_gradient_Pa_m = paste_gradient_Pa_m(
        s.snapshot(), sample.piston_travel_m + clearance, L - clearance, r.dp_m);
    track_pieces(s, axis, R, L, sample, sample.time_s >= r.steady_from_s, &tracks);
    r.series.push_back(sample);
  });
  SceneRunOptions options = scene_run_options(spec, "pump.pvd");
  options.detail = [&](solver::Simulation& s, const solver::StepInfo& info) {
    const PumpSample& last = r.series.back();
    return fmt::format("t = {:.2f} s  step {}  dt {:.2g} s  travel {:.3f} m  {:.2f} kPa",
                       s.time_s(), s.steps(), info.dt_s, last.piston_travel_m,
                       1e-3 * last.pressure_Pa);
  };
  solver::StepTotals totals;
  const solver::RunLoopResult loop = run_scene(sim, sampler, options, &totals);
  record_stop(sim, loop, totals, "the stroke is not finished",
              fmt::format("the stroke's end, {:.3g} m at {:.3g} s", r.stroke_m, scene.end_time_s),
              &r);
  r.removed_particles = sim.removed_particles();
  r.placement = prepared.aggregate;
  r.pieces_left = sim.departed_aggregates();
  for (std::size_t k = 0; k < tracks.size(); ++k) {
    PumpPiece& p = tracks[k].piece;
    const PieceTrack& t = tracks[k];
    // One that left after the last sample left by the run's end.
    if (!sim.aggregates()[k].present && p.left_at_s < 0) p.left_at_s = r.final_time_s;
    if (p.steady_samples > 0) {
      p.mean_r_m = t.r_sum_m / p.steady_samples;
      p.speed_over_piston = t.speed_sum_ms / p.steady_samples / r.piston_speed_ms;
      p.reference_speed_over_piston =
          analytic::pipe_speed_ms(r.law, R, r.reference_gradient_Pa_m, p.mean_r_m, layer) /
          r.piston_speed_ms;
    }
    r.pieces.push_back(p);
  }
  if (!tracks.empty()) {
    r.piece_radial_position_start = r.series.empty() ? std::numeric_limits<double>::quiet_NaN()
                                                     : r.series.front().piece_radial_position;
    double sum = 0;
    int count = 0;
    for (const PumpSample& sample : r.series) {
      if (sample.time_s < r.steady_from_s || !std::isfinite(sample.piece_radial_position)) continue;
      sum += sample.piece_radial_position;
      ++count;
    }
    r.piece_radial_position_steady =
        count > 0 ? sum / count : std::numeric_limits<double>::quiet_NaN();
  }

  for (const PumpSample& s : r.series) {
    if (s.pressure_Pa > r.peak_pressure_Pa) {
      r.peak_pressure_Pa = s.pressure_Pa;
      r.peak_time_s = s.time_s;
    }
  }
  if (!r.series.empty()) r.final_pressure_Pa = r.series.back().pressure_Pa;
  std::vector<double> column, pressure;
  double gradient_sum = 0, ratio_sum = 0;
  int gradient_count = 0;
  for (const PumpSample& s : r.series) {
    if (s.time_s < r.steady_from_s) continue;
    column.push_back(s.column_m);
    pressure.push_back(s.pressure_Pa);
    ratio_sum += s.pressure_Pa / (r.reference_gradient_Pa_m * s.column_m);
    if (std::isfinite(s.paste_gradient_Pa_m)) {
      gradient_sum += s.paste_gradient_Pa_m;
      ++gradient_count;
    }
  }
  r.steady_samples = static_cast<int>(column.size());
  r.piston_pressure_over_steady_flow = column.empty()
                                           ? std::numeric_limits<double>::quiet_NaN()
                                           : ratio_sum / static_cast<double>(column.size());
  const Line line = fit_line(column, pressure);
  r.piston_gradient_Pa_m = line.slope;
  r.piston_end_pressure_Pa = line.intercept;
  r.paste_gradient_Pa_m =
      gradient_count > 0 ? gradient_sum / gradient_count : std::numeric_limits<double>::quiet_NaN();
  // Where the piston's pressure is well above what the steady flow needs over the column, what
  // else it carries (the ends' cost, the start-up's ringing) outweighs the flow, and it does not
  // measure it: on the seed's pipe on 0.1 and 1 Pa·s layers it read 20× and 2.6× (docs/pump.md).
  if (r.piston_pressure_over_steady_flow > kPistonPressureTrusted) {
    double column_sum = 0;
    for (double c : column) column_sum += c;
    const double flow_Pa =
        r.reference_gradient_Pa_m * column_sum / static_cast<double>(column.size());
    r.warnings.push_back(fmt::format(
        "the piston's pressure is {:.3g}× what the steady flow needs over the column ({:.3g} kPa "
        "on average): what else it carries (the ends' cost, the start-up's ringing) outweighs the "
        "flow, so it does not measure the flow or the wall (docs/pump.md)",
        r.piston_pressure_over_steady_flow, 1e-3 * flow_Pa));
  }

  // The profile half way along the column at the run's end, beside the steady flow's.
  const double travel = piston_travel_m(piston_wall, r.final_time_s);
  r.profile = speed_profile(sim.snapshot(), R, 0.5 * (travel + L), D, r.dp_m, r.piston_speed_ms);
  for (PumpRing& ring : r.profile) {
    ring.reference_speed_over_piston =
        analytic::pipe_speed_ms(r.law, R, r.reference_gradient_Pa_m, ring.radius_m, layer) /
        r.piston_speed_ms;
  }
  r.plug_radius_m = plug_edge_m(r.profile, r.dp_m);
  // The steady flow's plug edge by the same rule, on a fine grid of radii.
  const double axis_speed =
      analytic::pipe_speed_ms(r.law, R, r.reference_gradient_Pa_m, 0.0, layer);
  constexpr int kGrid = 1000;
  for (int k = 0; k <= kGrid; ++k) {
    const double radius = R * k / kGrid;
    if (analytic::pipe_speed_ms(r.law, R, r.reference_gradient_Pa_m, radius, layer) <
        (1 - kPlugSpeedFraction) * axis_speed) {
      break;
    }
    r.reference_plug_edge_m = radius;
  }
  return r;
}

std::string pump_series_csv(const PumpResult& r) {
  const bool aggregate = !r.pieces.empty();
  auto number = [](double v) {
    return std::isfinite(v) ? fmt::format("{:.6g}", v) : std::string();
  };
  std::string csv = "time_s,piston_travel_m,column_m,pressure_Pa,paste_gradient_Pa_m";
  csv += aggregate ? ",pieces_in_column,piece_radial_position\n" : "\n";
  for (const PumpSample& s : r.series) {
    csv += fmt::format("{:.4f},{:.5f},{:.5f},{:.6g},{}", s.time_s, s.piston_travel_m, s.column_m,
                       s.pressure_Pa, number(s.paste_gradient_Pa_m));
    csv += aggregate ? fmt::format(",{},{}\n", s.pieces_in_column, number(s.piece_radial_position))
                     : "\n";
  }
  return csv;
}

}  // namespace concal::virtual_rheometer
