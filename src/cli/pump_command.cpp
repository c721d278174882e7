// `concal simulate-pump`: the seed's pumping test, a piston pushing paste along a pipe, its
// pressure beside the steady pipe flow of the same law.
#include <fmt/format.h>
#include <cmath>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "concal/analytic/files.hpp"
#include "concal/plot/render.hpp"
#include "concal/solver/device.hpp"
#include "concal/virtual_rheometer/pump.hpp"
#include "plots.hpp"
#include "report.hpp"

namespace concal::cli {

using nlohmann::json;

void add_pump_command(CLI::App& app, PumpArgs& a, std::function<int()>& run) {
  CLI::App* cmd = app.add_subcommand(
      "simulate-pump",
      "The pumping test: a piston pushes the paste along a pipe and out of its open end; the "
      "pressure on the piston over the stroke against steady pipe flow (Buckingham-Reiner)");
  add_law_options(cmd, a.law);
  auto& s = a.spec;
  cmd->add_option("--piston-speed-ms", s.piston_speed_ms, "The piston's speed [m/s] (the seed's)")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--stroke-m", s.stroke_m, "The piston's stroke [m] (the seed's)")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--ramp-s", s.ramp_s, "The piston from rest to its speed over [s]")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--pipe-diameter-m", s.pipe_diameter_m,
                  "The pipe's inner diameter [m] (not in the seed: a 125 mm line)")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--pipe-length-m", s.pipe_length_m,
                  "The pipe's length [m] (default: the stroke + 2 diameters)")
      ->check(positive_number());
  cmd->add_option("--wall", a.wall,
                  "The pipe's wall: no-slip, slip (free slip) or lubrication (a paste-rich layer "
                  "the paste slides on, with --lubrication-viscosity-Pas)")
      ->check(CLI::IsMember({"no-slip", "slip", "lubrication"}))
      ->capture_default_str();
  cmd->add_option("--lubrication-layer-m", s.lubrication.thickness_m,
                  "With --wall lubrication: the layer's thickness [m] (pumping tests find about "
                  "2 mm)")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--lubrication-viscosity-Pas", s.lubrication.viscosity_Pas,
                  "With --wall lubrication: the layer's viscosity [Pa·s] (a tribometer's viscous "
                  "constant times the layer's thickness)")
      ->check(positive_number());
  add_aggregate_options(cmd, s.aggregate, "the pipe");
  cmd->add_option("--sample-hz", s.sample_hz, "Pressure samples per second")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--dp-m", s.dp_m, "Particle spacing [m] (default: the scene's, 0.0125)")
      ->check(positive_number());
  cmd->add_option("--max-wall-s", s.max_wall_s,
                  "End the run after this much wall time [s] and report it (0: no limit)")
      ->check(non_negative_number());
  cmd->add_option("--backend", a.backend,
                  "auto, cpu, cuda, or cpu-float (the CPU in the GPU's float)")
      ->check(CLI::IsMember({"auto", "cpu", "cuda", "cpu-float"}))
      ->capture_default_str();
  cmd->add_option("--series", a.series_out,
                  "Write the pressure over the stroke (CSV, atomically): time_s, piston_travel_m, "
                  "column_m, pressure_Pa, paste_gradient_Pa_m (and with aggregate "
                  "pieces_in_column, piece_radial_position)");
  cmd->add_option("--json", a.json_out, "Write the result as JSON (atomically)");
  cmd->add_option("--plot", a.plot_out,
                  "Draw the piston's pressure over the stroke and the speed across the pipe, "
                  "beside the steady flow's (.svg, .png or .pdf)");
  cmd->add_option("--out", s.out_dir, "Folder for VTK frames (with --vtk-every-s)");
  cmd->add_option("--vtk-every-s", s.vtk_every_s, "Seconds between VTK frames (with --out)")
      ->check(positive_number());
  cmd->add_flag("-q,--quiet", a.quiet, "Only the summary");
  cmd->add_flag("--profile", s.profile,
                "Time each phase of the step and print the breakdown (synchronises the GPU)");
  cmd->callback([&run, &a] { run = [&a] { return run_pump(a); }; });
}

namespace {

json optional_number(const std::optional<double>& v) {
  return v ? json(*v) : json(nullptr);
}

json finite_or_null(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

json pump_json(const virtual_rheometer::PumpResult& r, const virtual_rheometer::PumpSpec& spec) {
  const json law = law_json(r.law, r.law_note);
  json profile = json::array();
  for (const auto& ring : r.profile) {
    if (ring.particles == 0) continue;
    profile.push_back({{"radius_m", ring.radius_m},
                       {"speed_over_piston", ring.speed_over_piston},
                       {"reference_speed_over_piston", ring.reference_speed_over_piston},
                       {"shear_rate_s", ring.shear_rate_s},
                       {"particles", ring.particles}});
  }
  json series = json::array();
  for (const auto& s : r.series) {
    series.push_back({{"time_s", s.time_s},
                      {"piston_travel_m", s.piston_travel_m},
                      {"column_m", s.column_m},
                      {"pressure_Pa", s.pressure_Pa},
                      {"paste_gradient_Pa_m", finite_or_null(s.paste_gradient_Pa_m)},
                      {"pieces_in_column", s.pieces_in_column},
                      {"piece_radial_position", finite_or_null(s.piece_radial_position)}});
  }
  json aggregate = nullptr;
  if (!r.pieces.empty()) {
    json pieces = json::array();
    for (const auto& p : r.pieces) {
      pieces.push_back({{"radius_m", p.radius_m},
                        {"start_r_m", p.start_r_m},
                        {"start_z_m", p.start_z_m},
                        {"end_r_m", p.end_r_m},
                        {"end_z_m", p.end_z_m},
                        {"left_at_s", p.left_at_s >= 0 ? json(p.left_at_s) : json(nullptr)},
                        {"steady_samples", p.steady_samples},
                        {"mean_r_m", p.mean_r_m},
                        {"speed_over_piston", p.speed_over_piston},
                        {"reference_speed_over_piston", p.reference_speed_over_piston}});
    }
    aggregate = {
        {"placement", r.placement ? placement_json(*r.placement, spec.aggregate) : json(nullptr)},
        {"pieces_left", r.pieces_left},
        {"radial_position_start", finite_or_null(r.piece_radial_position_start)},
        {"radial_position_steady", finite_or_null(r.piece_radial_position_steady)},
        {"pieces", pieces}};
  }
  json out = {
      {"concal_version", CONCAL_VERSION},
      {"law", law},
      {"density_kgm3", r.density_kgm3},
      {"pipe",
       {{"diameter_m", r.pipe_diameter_m},
        {"length_m", r.pipe_length_m},
        {"wall", virtual_rheometer::to_string(r.wall)},
        {"lubrication_layer_m",
         r.lubrication.present() ? json(r.lubrication.thickness_m) : json(nullptr)},
        {"lubrication_viscosity_Pas",
         r.lubrication.present() ? json(r.lubrication.viscosity_Pas) : json(nullptr)}}},
      {"piston", {{"speed_ms", r.piston_speed_ms}, {"stroke_m", r.stroke_m}, {"ramp_s", r.ramp_s}}},
      {"flow_m3s", r.flow_m3s},
      {"peak_pressure_Pa", r.peak_pressure_Pa},
      {"peak_time_s", r.peak_time_s},
      {"final_pressure_Pa", r.final_pressure_Pa},
      {"steady",
       {{"from_s", r.steady_from_s},
        {"samples", r.steady_samples},
        {"piston_gradient_Pa_m", finite_or_null(r.piston_gradient_Pa_m)},
        {"piston_end_pressure_Pa", finite_or_null(r.piston_end_pressure_Pa)},
        {"piston_pressure_over_steady_flow", finite_or_null(r.piston_pressure_over_steady_flow)},
        {"paste_gradient_Pa_m", finite_or_null(r.paste_gradient_Pa_m)},
        {"plug_radius_m", r.plug_radius_m}}},
      {"reference",
       {{"gradient_Pa_m", r.reference_gradient_Pa_m},
        {"wall_stress_Pa", r.reference_wall_stress_Pa},
        {"plug_radius_m", r.reference_plug_radius_m},
        {"plug_edge_m", r.reference_plug_edge_m},
        {"slip_speed_ms", r.reference_slip_speed_ms},
        {"buckingham_reiner_gradient_Pa_m", optional_number(r.buckingham_reiner_gradient_Pa_m)}}},
      {"profile", profile},
      {"series", series},
      {"removed_particles", r.removed_particles},
      {"aggregate", aggregate},
      {"warnings", r.warnings},
      {"command", command_line()}};
  out.update(scene_run_json(r));
  return out;
}

// "+3.1 %" of a simulated value against its reference; "-" where either is missing.
std::string relative(double value, double reference) {
  if (!std::isfinite(value) || !(reference != 0)) return "-";
  return fmt::format("{:+.1f} %", 100 * (value / reference - 1));
}

}  // namespace

int run_pump(const PumpArgs& a) {
  check_paths({{"--rheology", a.law.rheology_json}},
              {{"--series", a.series_out}, {"--json", a.json_out}, {"--plot", a.plot_out}},
              {{"--out", a.spec.out_dir}});
  if (!a.plot_out.empty()) plot::check_plot_path("--plot", a.plot_out);
  virtual_rheometer::PumpSpec spec = a.spec;
  set_law(a.law, &spec);
  read_aggregate_choice(&spec.aggregate);
  spec.wall = a.wall == "slip"          ? virtual_rheometer::PipeWall::slip
              : a.wall == "lubrication" ? virtual_rheometer::PipeWall::lubrication
                                        : virtual_rheometer::PipeWall::no_slip;
  spec.progress = !a.quiet;
  const solver::Backend backend = solver::choose_backend(a.backend);
  const auto prepared = virtual_rheometer::prepare_pump(spec);
  if (!a.quiet) {
    fmt::print(
        "concal simulate-pump: {} ({}); density {:.4g} kg/m³, pipe {:.4g} m × {:.4g} m, piston "
        "{:.4g} m/s over {:.4g} m, dp = {:.4g} m\n",
        analytic::to_string(prepared.scene.material.law.kind), prepared.law_note,
        prepared.scene.material.density_kgm3, spec.pipe_diameter_m, spec.pipe_length_or_default_m(),
        spec.piston_speed_ms, spec.stroke_m, prepared.scene.particle_spacing_m);
    if (prepared.aggregate) print_placement(*prepared.aggregate, spec.aggregate, "the pipe");
  }
  const auto r = virtual_rheometer::run_pump(spec, backend);
  fmt::print(
      "{}: {} particles ({} left by the open end), {} steps, {:.1f} s wall on {}; {}\n"
      "  flow {:.4g} m³/h; piston pressure: peak {:.2f} kPa at {:.2f} s, {:.2f} kPa at the end\n",
      scene_run_status(r), r.particles, r.removed_particles, r.steps_taken, r.wall_s, r.backend,
      r.stop_reason, 3600 * r.flow_m3s, 1e-3 * r.peak_pressure_Pa, r.peak_time_s,
      1e-3 * r.final_pressure_Pa);
  if (r.steady_samples > 0) {
    fmt::print(
        "  steady from {:.2f} s ({} samples):\n"
        "    piston's pressure / (G L)            {:9.3f}       (G: the steady flow's, L: the "
        "column)\n"
        "    gradient from the piston's pressure  {:9.1f} Pa/m  ({} of the steady flow's)\n"
        "    gradient of the paste's pressure     {:9.1f} Pa/m  ({})\n",
        r.steady_from_s, r.steady_samples, r.piston_pressure_over_steady_flow,
        r.piston_gradient_Pa_m, relative(r.piston_gradient_Pa_m, r.reference_gradient_Pa_m),
        r.paste_gradient_Pa_m, relative(r.paste_gradient_Pa_m, r.reference_gradient_Pa_m));
  } else {
    fmt::print("  no steady part: the run ended before {:.2f} s, where it starts\n",
               r.steady_from_s);
  }
  fmt::print("    steady pipe flow of the law          {:9.1f} Pa/m  (wall stress {:.1f} Pa)\n",
             r.reference_gradient_Pa_m, r.reference_wall_stress_Pa);
  if (r.lubrication.present()) {
    fmt::print(
        "    on a {:.3g} mm layer of {:.3g} Pa·s: slip speed {:.4g} m/s ({:.0f} % of the "
        "piston's)\n",
        1e3 * r.lubrication.thickness_m, r.lubrication.viscosity_Pas, r.reference_slip_speed_ms,
        100 * r.reference_slip_speed_ms / r.piston_speed_ms);
  }
  if (r.buckingham_reiner_gradient_Pa_m) {
    fmt::print("    {}      {:9.1f} Pa/m\n",
               r.lubrication.present() ? "two layers (tau_y, mu_p; mu_l)  "
                                       : "Buckingham-Reiner (tau_y, mu_p)",
               *r.buckingham_reiner_gradient_Pa_m);
  }
  if (analytic::yield_stress_Pa(r.law) > 0) {
    fmt::print("  plug (within 2 % of the axis' speed): {:.1f} mm, steady flow {:.1f} mm\n",
               1e3 * r.plug_radius_m, 1e3 * r.reference_plug_edge_m);
  }
  if (!r.pieces.empty()) {
    // The pieces in the steady part: how fast they travel against the steady flow at the
    // distance from the axis they keep, and whether they gather towards it (seed Fig. 31).
    double speed = 0, reference = 0;
    int tracked = 0;
    for (const auto& p : r.pieces) {
      if (p.steady_samples == 0) continue;
      speed += p.speed_over_piston;
      reference += p.reference_speed_over_piston;
      ++tracked;
    }
    fmt::print(
        "  aggregate: {} pieces, {} left by the open end; r/(R − a) {:.3f} at the start, "
        "{:.3f} over the steady part (2/3: spread evenly)\n",
        r.pieces.size(), r.pieces_left, r.piece_radial_position_start,
        r.piece_radial_position_steady);
    if (tracked > 0) {
      fmt::print(
          "    mean axial speed {:.3f} of the piston's, the steady flow's at their radii "
          "{:.3f} ({} pieces)\n",
          speed / tracked, reference / tracked, tracked);
    }
  }
  for (const std::string& w : r.warnings) fmt::print("  warning: {}\n", w);
  print_scene_run_tail(r);
  if (!a.series_out.empty())
    write_file_atomically(a.series_out, virtual_rheometer::pump_series_csv(r));
  if (!a.json_out.empty()) write_file_atomically(a.json_out, pump_json(r, spec).dump(2) + "\n");
  if (!a.plot_out.empty()) {
    plot::render(
        pump_figure(fmt::format("concal simulate-pump: {} ({}), {:.3g} mm pipe, dp {:.3g} mm",
                                analytic::to_string(r.law.kind), r.law_note,
                                1e3 * r.pipe_diameter_m, 1e3 * r.dp_m),
                    r),
        a.plot_out);
  }
  return scene_run_exit(r);
}

}  // namespace concal::cli
