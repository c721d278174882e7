// `concal simulate` and `concal verify`: the SPH solver from the command line.
#include <fmt/format.h>

#include <fmt/ranges.h>
#include <algorithm>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "concal/analytic/errors.hpp"
#include "concal/analytic/files.hpp"
#include "concal/solver/device.hpp"
#include "concal/solver/run_loop.hpp"
#include "concal/solver/simulation.hpp"
#include "concal/virtual_rheometer/verification.hpp"

namespace concal::cli {

using nlohmann::json;

namespace {

json summary_json(const solver::RunSummary& s) {
  return {{"steps", s.steps},
          {"final_time_s", s.final_time_s},
          {"wall_s", s.wall_s},
          {"particles", s.particles},
          {"fluid_particles", s.fluid_particles},
          {"wall_particles", s.wall_particles},
          {"removed_particles", s.removed_particles},
          {"stages", s.stages},
          {"dem_sub_steps", s.dem_sub_steps},
          {"failed", s.failed},
          {"failure", s.failure},
          {"interrupted", s.interrupted},
          {"restarted_at_s", s.started_at_s > 0 ? json(s.started_at_s) : json()},
          {"particle_steps_per_s", s.particle_steps_per_s},
          {"backend", s.backend},
          {"viscosity_integration", s.viscosity_integration},
          {"picard_iterations", s.picard_iterations},
          {"cg_iterations", s.cg_iterations},
          {"max_cg_residual", s.max_cg_residual},
          {"bytes_per_particle", s.bytes_per_particle},
          {"wall_s_per_physical_s", s.wall_s_per_physical_s},
          {"steps_limited_by",
           {{"force", s.limited_by_force},
            {"acoustic", s.limited_by_acoustic},
            {"viscous", s.limited_by_viscous}}}};
}

}  // namespace

void add_simulate_command(CLI::App& app, SimulateArgs& args, std::function<int()>& run) {
  CLI::App* cmd = app.add_subcommand("simulate", "Run an SPH scene (TOML) and write VTK frames");
  cmd->add_option("scene", args.scene, "Scene file (TOML)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", args.out_dir, "Output folder for frames, run.pvd and timeseries.csv")
      ->capture_default_str();
  cmd->add_option("--backend", args.backend,
                  "auto, cpu, cuda, or cpu-float (the CPU in the GPU's float)")
      ->check(CLI::IsMember({"auto", "cpu", "cuda", "cpu-float"}))
      ->capture_default_str();
  cmd->add_option("--vtk-every-s", args.vtk_every_s, "Seconds between frames (default: scene)")
      ->check(positive_number());
  cmd->add_option("--json", args.json_out, "Write the run summary as JSON (atomically)");
  cmd->add_option("--checkpoint-every-s", args.checkpoint_every_s,
                  "Write OUT/checkpoint.bin every this many simulated seconds and at the stop "
                  "(an interrupted run too), for --restart")
      ->check(positive_number());
  cmd->add_option("--restart", args.restart,
                  "Continue the run a checkpoint holds (same scene, options, backend and build), "
                  "bit for bit; its frames and time series continue in --out")
      ->check(CLI::ExistingFile);
  cmd->add_flag("-q,--quiet", args.quiet, "Only the summary");
  cmd->callback([&run, &args] { run = [&args] { return run_simulate(args); }; });
}

int run_simulate(const SimulateArgs& args) {
  // The checkpoint is rewritten in place as the restarted run goes on: an input it may replace.
  check_paths({{"the scene", args.scene}}, {{"--json", args.json_out}}, {{"--out", args.out_dir}});
  if (args.checkpoint_every_s > 0 && args.out_dir.empty()) {
    throw InputError("--checkpoint-every-s writes OUT/checkpoint.bin: give --out");
  }
  const solver::Scene scene = solver::load_scene(args.scene);
  std::optional<solver::Checkpoint> restart;
  if (!args.restart.empty()) restart = solver::read_checkpoint(args.restart);
  solver::Simulation sim(scene, solver::choose_backend(args.backend));
  if (!args.quiet) {
    fmt::print(
        "concal simulate {}: {} particles, h = {:.4g} m, c0 = {:.4g} m/s\n  backend: {}\n  "
        "stages: {}\n  viscosity: {}\n",
        scene.source, sim.engine().size(), sim.physics().kernel.h, sim.physics().c0,
        sim.backend_description(), fmt::join(sim.stage_names(), " → "), sim.viscosity_choice());
  }
  solver::RunOptions options;
  options.out_dir = args.out_dir;
  options.vtk_every_s = args.vtk_every_s;
  options.progress = !args.quiet;
  options.checkpoint_every_s = args.checkpoint_every_s;
  options.checkpoint_path = (std::filesystem::path(args.out_dir) / "checkpoint.bin").string();
  // What the run is, for a restart to match: the build, the backend (its thread count too: the
  // CPU's reductions follow it), the frame interval and the scene file's text.
  options.run_key = fmt::format("concal {} simulate\nbackend {}\nvtk_every_s {:a}\n{}",
                                CONCAL_VERSION, sim.backend_description(), args.vtk_every_s,
                                read_file(args.scene, "the scene file"));
  options.restart = restart ? &*restart : nullptr;
  const solver::RunSummary s = sim.run(options);
  fmt::print(
      "{} {} steps to t = {:.6g} s{} in {:.2f} s wall: {:.3g} particle-steps/s, {:.3g} s per "
      "physical second; {} particles ({} fluid, {} wall), {} left the domain\n"
      "  time step limited by force {} / acoustic {} / viscous {} steps\n",
      s.failed        ? "STOPPED after"
      : s.interrupted ? "INTERRUPTED after"
                      : "done:",
      s.steps, s.final_time_s,
      s.started_at_s > 0 ? fmt::format(" (from the checkpoint at t = {:.6g} s)", s.started_at_s)
                         : "",
      s.wall_s, s.particle_steps_per_s, s.wall_s_per_physical_s, s.particles, s.fluid_particles,
      s.wall_particles, s.removed_particles, s.limited_by_force, s.limited_by_acoustic,
      s.limited_by_viscous);
  if (s.dem_sub_steps > 0) {
    fmt::print("  aggregate: {} DEM sub-steps ({:.1f} per step)\n", s.dem_sub_steps,
               double(s.dem_sub_steps) / double(std::max(1L, s.steps)));
  }
  if (!args.out_dir.empty()) fmt::print("  frames: {}/run.pvd (ParaView)\n", args.out_dir);
  if (!args.json_out.empty()) {
    json out = summary_json(s);
    out["scene"] = args.scene;
    write_file_atomically(args.json_out, out.dump(2) + "\n");
  }
  if (s.failed) {
    fmt::print(stderr, "concal: error: the run stopped: {}\n", s.failure);
    return 2;
  }
  return 0;
}

void add_verify_command(CLI::App& app, VerifyArgs& args, std::function<int()>& run) {
  CLI::App* cmd = app.add_subcommand("verify", "Run the solver's verification cases");
  std::string names;
  for (const auto& n : virtual_rheometer::verification_case_names()) names += " " + n;
  cmd->add_option("cases", args.cases, "Cases to run (default: all):" + names);
  cmd->add_option("--resolution", args.options.resolution,
                  "Particles across the channel/column (default: each case's)")
      ->check(positive_number());
  cmd->add_option("--backend", args.options.backend,
                  "auto, cpu, cuda, or cpu-float (the CPU in the GPU's float)")
      ->check(CLI::IsMember({"auto", "cpu", "cuda", "cpu-float"}))
      ->capture_default_str();
  cmd->add_option("--viscosity-integration", args.options.viscosity_integration,
                  "explicit, implicit or auto for every case (default: each case's own: explicit "
                  "for the channels, auto for the stopped block and the column collapse)")
      ->check(CLI::IsMember({"explicit", "implicit", "auto"}));
  cmd->add_option("--wall-pressure", args.options.wall_pressure,
                  "extrapolated (Adami 2012) or dynamic (DBC, the default) walls for every case")
      ->check(CLI::IsMember({"extrapolated", "dynamic"}));
  cmd->add_option("--plateau-ratio", args.options.plateau_ratio,
                  "Bingham cases: plateau viscosity over mu_p (default 41)");
  cmd->add_option("--picard-tolerance", args.options.picard_tolerance,
                  "Implicit runs: RMS velocity change that ends the Picard iterations (0: default)")
      ->check(non_negative_number());
  cmd->add_option("--picard-max-iterations", args.options.picard_max_iterations,
                  "Implicit runs: Picard iterations per step at most (0: default)")
      ->check(non_negative_number());
  cmd->add_option("--position-jitter", args.options.position_jitter,
                  "Start the fluid this fraction of dp off the lattice (fixed seed): how much a "
                  "result depends on the particle arrangement")
      ->check(CLI::Range(0.0, 0.2499));
  cmd->add_option("--force-evaluations", args.options.force_evaluations_per_step,
                  "Force evaluations per step: 1 (the predictor reuses the last step's mid-step "
                  "forces; the default) or 2 (the symplectic scheme's fresh forces)")
      ->check(CLI::IsMember({1, 2}));
  cmd->add_option("--json", args.json_out, "Write every case with its profile as JSON");
  cmd->callback([&run, &args] { run = [&args] { return run_verify(args); }; });
}

int run_verify(const VerifyArgs& args) {
  check_paths({}, {{"--json", args.json_out}});
  const auto names = args.cases.empty() ? virtual_rheometer::verification_case_names() : args.cases;
  json cases = json::array();
  bool all_passed = true;
  fmt::print("backend: {}\n", solver::to_string(solver::choose_backend(args.options.backend)));
  fmt::print("{:<32} {:>11} {:>10} {:>6} {:>8} {:>9} {:>8}\n", "case", "error", "tolerance",
             "result", "steps", "wall [s]", "res");
  for (const auto& name : names) {
    const auto r = virtual_rheometer::run_verification(name, args.options);
    all_passed = all_passed && r.passed;
    fmt::print("{:<32} {:>11.4g} {:>10.3g} {:>6} {:>8} {:>9.2f} {:>8}\n", r.name, r.error,
               r.tolerance,
               r.interrupted ? "INTERRUPTED"
               : r.passed    ? "pass"
                             : "FAIL",
               r.steps, r.wall_s, r.resolution);
    if (!r.notes.empty()) fmt::print("    {}\n", r.notes);
    json profile = json::array();
    for (const auto& p : r.profile) {
      profile.push_back({{"y_m", p.y_m}, {"u_ms", p.u_ms}, {"u_exact_ms", p.u_exact_ms}});
    }
    cases.push_back({{"name", r.name},
                     {"description", r.description},
                     {"model", r.model},
                     {"params", r.params},
                     {"profile", profile},
                     {"error", r.error},
                     {"error_measure", r.error_measure},
                     {"tolerance", r.tolerance},
                     {"passed", r.passed},
                     {"interrupted", r.interrupted},
                     {"resolution", r.resolution},
                     {"steps", r.steps},
                     {"wall_s", r.wall_s},
                     {"particles", r.particles},
                     {"stages", r.stages},
                     {"viscosity_integration", r.viscosity_integration},
                     {"backend", r.backend},
                     {"notes", r.notes}});
    // Ctrl-C or TERM: the cases after the one it stopped are not started.
    if (solver::stop_requested()) break;
  }
  if (!args.json_out.empty()) {
    write_file_atomically(args.json_out,
                          json{{"cases", cases}, {"backend", args.options.backend}}.dump(2) + "\n");
  }
  return all_passed ? 0 : 2;
}

}  // namespace concal::cli
