// `concal simulate-vane`: the virtual vane rheometer, writing a log `concal fit` reads back.
#include <fmt/format.h>
#include <cmath>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "concal/analytic/files.hpp"
#include "concal/plot/render.hpp"
#include "concal/solver/device.hpp"
#include "concal/virtual_rheometer/vane.hpp"
#include "plots.hpp"
#include "report.hpp"

namespace concal::cli {

using nlohmann::json;

void add_vane_command(CLI::App& app, VaneArgs& a, std::function<int()>& run) {
  CLI::App* cmd = app.add_subcommand(
      "simulate-vane",
      "Virtual vane rheometer: the speed programme in the SPH solver, logged as an instrument "
      "does (time_s,speed_rps,torque_Nm) for `concal fit`");
  add_geometry_options(*cmd, a.geometry);
  add_law_options(cmd, a.law);
  auto& p = a.spec.programme;
  cmd->add_option("--speeds-rps", p.speeds_rps,
                  "The programme's speeds [rev/s], comma separated, the first also the breakdown's")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--breakdown-s", p.breakdown_s, "The breakdown at the first speed [s]")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_option("--step-s", p.step_s, "Each speed held for [s]")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--sample-hz", a.spec.sample_hz, "Torque samples per second of the log")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--dp-m", a.spec.dp_m, "Particle spacing [m] (default: the scene's, 0.01)")
      ->check(positive_number());
  cmd->add_option("--max-wall-s", a.spec.max_wall_s,
                  "End the run after this much wall time [s] and report it (0: no limit)")
      ->check(non_negative_number());
  cmd->add_option("--backend", a.backend,
                  "auto, cpu, cuda, or cpu-float (the CPU in the GPU's float)")
      ->check(CLI::IsMember({"auto", "cpu", "cuda", "cpu-float"}))
      ->capture_default_str();
  cmd->add_option("--log", a.log_out, "Write the simulated instrument log (CSV, atomically)");
  cmd->add_option("--json", a.json_out, "Write the result as JSON (atomically)");
  cmd->add_option("--plot", a.plot_out,
                  "Draw the log, the steps against the models and the turning profiles "
                  "(.svg, .png or .pdf)");
  cmd->add_option("--out", a.spec.out_dir, "Folder for VTK frames (with --vtk-every-s)");
  cmd->add_option("--vtk-every-s", a.spec.vtk_every_s, "Seconds between VTK frames (with --out)")
      ->check(positive_number());
  cmd->add_option("--blades", a.spec.blades,
                  "The vane's blades (default 4, the seed's); 16 thick blades make a ribbed bob");
  cmd->add_flag("--weightless", a.spec.weightless,
                "No gravity: c0 from the blade tip instead of the fill's hydrostatic speed, ~10× "
                "fewer steps; the torque of the laws (none depends on pressure) is the same");
  cmd->add_flag("--periodic", a.spec.periodic,
                "The infinite vane: blades spanning a slab periodic along the axis, no ends, no "
                "base, no free surface (the Couette analogy; read back with --conversion "
                "reiner-riwlin)");
  cmd->add_flag("-q,--quiet", a.quiet, "Only the summary");
  cmd->add_flag("--profile", a.spec.profile,
                "Time each phase of the step and print the breakdown (synchronises the GPU)");
  cmd->callback([&run, &a] { run = [&a] { return run_vane(a); }; });
}

namespace {

json vane_json(const virtual_rheometer::VaneResult& r) {
  const auto& g = r.geometry;
  const json law = law_json(r.law, r.law_note);
  json steps = json::array();
  for (const auto& s : r.steps) {
    json profile = json::array();
    for (const auto& ring : s.profile) {
      if (ring.particles == 0) continue;
      profile.push_back({{"radius_m", ring.radius_m},
                         {"turning_over_tip_speed", ring.turning},
                         {"shear_rate_s", ring.shear_rate_s},
                         {"particles", ring.particles}});
    }
    steps.push_back({{"speed_rps", s.speed_rps},
                     {"window_s", {s.from_s, s.to_s}},
                     {"torque_Nm", s.torque_Nm},
                     {"torque_sd_Nm", s.torque_sd_Nm},
                     {"samples", s.samples},
                     {"six_region_torque_Nm", s.six_region_torque_Nm},
                     {"reiner_riwlin_torque_Nm", s.reiner_riwlin_torque_Nm},
                     {"sheared_radius_m", s.sheared_radius_m},
                     {"reiner_riwlin_sheared_radius_m",
                      s.reiner_riwlin_sheared_radius_m ? json(*s.reiner_riwlin_sheared_radius_m)
                                                       : json(nullptr)},
                     {"profile", profile}});
  }
  json out = {{"concal_version", CONCAL_VERSION},
              {"law", law},
              {"density_kgm3", r.density_kgm3},
              {"geometry",
               {{"vane_diameter_m", g.vane_diameter_m},
                {"vane_height_m", g.vane_height_m},
                {"depth_below_m", g.depth_below_m},
                {"depth_above_m", g.depth_above_m},
                {"container_diameter_m", g.container_diameter_m},
                {"blades", r.blades},
                {"blade_thickness_m", r.blade_thickness_m},
                {"periodic", r.periodic}}},
              // The periodic vane's yield torque is its blades' cylinder's (no ends).
              {r.periodic ? "cylinder_yield_torque_Nm" : "nguyen_boger_yield_torque_Nm",
               r.nguyen_boger_yield_torque_Nm},
              {"six_region_yield_torque_Nm", r.six_region_yield_torque_Nm},
              {"steps", steps}};
  out.update(scene_run_json(r));
  return out;
}

}  // namespace

int run_vane(const VaneArgs& a) {
  check_paths({{"--rheology", a.law.rheology_json}, {"--geometry", a.geometry.file}},
              {{"--log", a.log_out}, {"--json", a.json_out}, {"--plot", a.plot_out}},
              {{"--out", a.spec.out_dir}});
  if (!a.plot_out.empty()) plot::check_plot_path("--plot", a.plot_out);
  virtual_rheometer::VaneSpec spec = a.spec;
  spec.geometry = resolve_geometry(a.geometry);
  set_law(a.law, &spec);
  spec.progress = !a.quiet;
  const solver::Backend backend = solver::choose_backend(a.backend);
  const auto prepared = virtual_rheometer::prepare_vane(spec);
  if (!a.quiet) {
    fmt::print("concal simulate-vane: {} ({}); density {:.4g} kg/m³, dp = {:.4g} m, {:.4g} s\n",
               analytic::to_string(prepared.scene.material.law.kind), prepared.law_note,
               prepared.scene.material.density_kgm3, prepared.scene.particle_spacing_m,
               prepared.scene.end_time_s);
  }
  const auto r = virtual_rheometer::run_vane(spec, backend);
  fmt::print(
      "{}: {} particles, {} steps, {:.1f} s wall on {}; {}\n"
      "  {}\n"
      "  speed_rps  torque_Nm (sd)       six-region  Reiner-Riwlin  sheared_radius_mm (RR)\n",
      scene_run_status(r), r.particles, r.steps_taken, r.wall_s, r.backend, r.stop_reason,
      r.periodic
          ? fmt::format("yield torque of the blades' cylinder (2 pi R^2 h tau_y): {:.4f} N·m",
                        r.nguyen_boger_yield_torque_Nm)
          : fmt::format("yield torque: Nguyen-Boger {:.4f} N·m, six-region A·tau_y {:.4f} N·m",
                        r.nguyen_boger_yield_torque_Nm, r.six_region_yield_torque_Nm));
  for (const auto& s : r.steps) {
    const auto six_region = std::isnan(s.six_region_torque_Nm)
                                ? std::string("-")
                                : fmt::format("{:.4f}", s.six_region_torque_Nm);
    fmt::print("  {:9.3f}  {:9.4f} ({:.4f})  {:>10}  {:13.4f}  {:6.1f} ({})\n", s.speed_rps,
               s.torque_Nm, s.torque_sd_Nm, six_region, s.reiner_riwlin_torque_Nm,
               1e3 * s.sheared_radius_m,
               s.reiner_riwlin_sheared_radius_m
                   ? fmt::format("{:.1f}", 1e3 * *s.reiner_riwlin_sheared_radius_m)
                   : std::string("-"));
  }
  print_scene_run_tail(r);
  if (!a.log_out.empty()) write_file_atomically(a.log_out, virtual_rheometer::vane_log_csv(r));
  if (!a.json_out.empty()) write_file_atomically(a.json_out, vane_json(r).dump(2) + "\n");
  if (!a.plot_out.empty()) {
    plot::render(vane_figure(fmt::format("concal simulate-vane: {} ({}), dp {:.3g} mm",
                                         analytic::to_string(r.law.kind), r.law_note, 1e3 * r.dp_m),
                             r),
                 a.plot_out);
  }
  return scene_run_exit(r);
}

}  // namespace concal::cli
