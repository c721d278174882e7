// The pumping test (`concal simulate-pump`): the built-in pump scene (data/scenes/pump.toml), a
// piston pushing paste along a straight pipe and out of its open end, with the user's pipe, paste
// and stroke. The piston's pressure comes from the device's per-body reduction of the paste's force
// on it; the paste's own pressure along the pipe gives the gradient away from the ends. Both are
// put beside the steady pipe flow of the same law at the piston's flow rate
// (analytic/pipe_flow.hpp: Rabinowitsch–Mooney, Buckingham–Reiner for the ideal Bingham paste).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "concal/analytic/lubrication.hpp"
#include "concal/analytic/rheology.hpp"
#include "concal/solver/engine.hpp"
#include "concal/solver/scene.hpp"
#include "concal/virtual_rheometer/aggregate_grading.hpp"
#include "concal/virtual_rheometer/law_choice.hpp"
#include "concal/virtual_rheometer/scene_run.hpp"

namespace concal::virtual_rheometer {

// The built-in scene: data/scenes/pump.toml, embedded at build time.
solver::Scene pump_scene();
const char* pump_scene_toml();

// The pipe's wall: no slip, free slip, or a lubrication layer (analytic/lubrication.hpp: the
// paste-rich film of pumping practice, about 2 mm thick; its traction μ_l u_s/δ).
enum class PipeWall { no_slip, slip, lubrication };

const char* to_string(PipeWall wall);

struct PumpSpec {
  // The paste's law when not the scene's (the seed's E1 bi-viscosity paste): a fit read back
  // and/or another model with parameters, as for the slump and the vane (law_choice.hpp).
  std::optional<analytic::RheologyLaw<double>> law;
  std::string law_source;
  std::string model;
  LawInputs inputs;
  std::optional<double> density_kgm3, dp_m;
  // The seed's pumping platform: the piston at 73.6 mm/s over a 1.04 m stroke. The pipe's
  // diameter is not in the paper: 125 mm, the usual delivery line. The pipe is 2 diameters longer
  // than the stroke unless set, so that a column of paste is left at the stroke's end.
  double piston_speed_ms = 0.0736;
  double stroke_m = 1.04;
  double ramp_s = 0.1;  // the piston from rest to its speed, linearly
  double pipe_diameter_m = 0.125;
  std::optional<double> pipe_length_m;
  PipeWall wall = PipeWall::no_slip;
  // With PipeWall::lubrication: the layer. 2 mm is the thickness pumping tests and their
  // simulations find (Choi et al. 2013; Jo et al. 2012; Deng et al. 2024: 1.2–2.6 mm); its
  // viscosity has no default (it is the mix's: Kaplan's viscous constant μ_l/δ, from a tribometer).
  analytic::LubricationLayer lubrication{0.002, 0};
  // Coarse aggregate from a grading curve placed at random in the pipe's paste (--aggregates;
  // aggregate_grading.hpp), and pieces placed by the caller beside it (solver::Aggregate: centre
  // on the pipe's axis frame, z from the piston's face).
  AggregateChoice aggregate;
  std::vector<solver::Aggregate> pieces;
  double sample_hz = 20;   // samples of the piston's pressure and the paste's per second
  std::string out_dir;     // VTK frames; empty: none
  double vtk_every_s = 0;  // 0: no frames
  bool progress = false;
  bool profile = false;   // time each phase of the step (synchronising the GPU after each)
  double max_wall_s = 0;  // > 0: end the run after this much wall time (the result says so)

  double pipe_length_or_default_m() const;
};

struct PreparedPump {
  solver::Scene scene;
  std::string law_note;
  std::optional<Placement> aggregate;  // the grading's placed stones
};

// The spec's scene: the built-in one with the pipe's shapes, the piston's motion and the run's
// end at the stroke's, the law, density and spacing, and c0 from the pressure the column needs;
// validated. Throws InputError naming the option at fault (a pipe narrower than 6 spacings, a
// stroke that leaves less than a diameter of paste).
PreparedPump prepare_pump(const PumpSpec& spec);

struct PumpSample {
  double time_s = 0;
  double piston_travel_m = 0;  // the piston's face from where it started
  double column_m = 0;     // the paste's length ahead of the piston: the pipe's end − the face
  double pressure_Pa = 0;  // the paste's force on the piston over the pipe's section
  // The paste's pressure gradient along the pipe away from its ends (a least-squares line through
  // the mean pressure of slices one spacing thick, a diameter from the piston and from the end);
  // NaN where that leaves fewer than 4 slices.
  double paste_gradient_Pa_m = 0;
  // With aggregate: the pieces in the column (between the piston's face and the pipe's end) and
  // their mean distance from the axis over the farthest they can be, r/(R − a): 0 on the axis, 1
  // touching the wall, 2/3 for pieces spread evenly over the section they can reach (NaN: none).
  int pieces_in_column = 0;
  double piece_radial_position = 0;
};

// One piece of aggregate over the stroke: where it started and ended (or left the pipe), and its
// mean axial speed over the steady part while in the column, against the steady flow's at the
// mean distance from the axis it kept.
struct PumpPiece {
  double radius_m = 0;
  double start_r_m = 0, start_z_m = 0;  // distance from the axis; along it from the piston's start
  double end_r_m = 0, end_z_m = 0;      // at the end, or where it left the domain
  double left_at_s = -1;                // when it left by the open end (−1: it stayed)
  int steady_samples = 0;
  double mean_r_m = 0;  // over those samples
  double speed_over_piston = 0;
  double reference_speed_over_piston = 0;  // the steady flow's at mean_r_m
};

// The paste across the pipe half way along its column, in rings of one spacing: the mean axial
// speed as a fraction of the piston's and the mean shear rate; the steady flow's speed beside.
struct PumpRing {
  double radius_m = 0;
  double speed_over_piston = 0;
  double reference_speed_over_piston = 0;
  double shear_rate_s = 0;
  int particles = 0;
};

struct PumpResult : SceneRun {
  std::vector<PumpSample> series;
  analytic::RheologyLaw<double> law;  // as simulated (regularised)
  std::string law_note;
  double density_kgm3 = 0;
  double pipe_diameter_m = 0, pipe_length_m = 0, stroke_m = 0, piston_speed_ms = 0, ramp_s = 0;
  PipeWall wall = PipeWall::no_slip;
  analytic::LubricationLayer lubrication;  // none unless the wall is lubricated
  double flow_m3s = 0;                     // the piston's: its speed × the pipe's section
  // The start-up's highest piston pressure and when.
  double peak_pressure_Pa = 0, peak_time_s = 0;
  double final_pressure_Pa = 0;  // at the stroke's end
  // The steady part (from `steady_from_s` on, past the ramp and a diffusion time of the pipe):
  // the piston's pressure against the column's length is a line whose slope is the gradient and
  // whose intercept the end effects; and the paste's own gradient, averaged.
  double steady_from_s = 0;
  int steady_samples = 0;
  double piston_gradient_Pa_m = 0;
  double piston_end_pressure_Pa = 0;  // the line's intercept
  // The piston's pressure over the steady flow's G·L for the column's length L at that moment,
  // averaged: 1 + the end effects over G·L + the resolution's error. The slope needs a long
  // stroke to beat the pressure's acoustic noise; this ratio does not.
  double piston_pressure_over_steady_flow = 0;
  double paste_gradient_Pa_m = 0;
  // Steady pipe flow of the law as simulated at the piston's flow rate, and its wall stress and
  // plug; Buckingham–Reiner for the ideal Bingham paste (τy, μp) where the law has both.
  double reference_gradient_Pa_m = 0;
  double reference_wall_stress_Pa = 0;
  double reference_plug_radius_m = 0;
  double reference_slip_speed_ms = 0;  // the layer's slip at that wall stress (0: no layer)
  // The ideal Bingham paste's: Buckingham–Reiner, or on a lubrication layer the two-layer
  // solution (a Bingham core on a Newtonian annulus of the layer's thickness; pipe_flow.hpp).
  std::optional<double> buckingham_reiner_gradient_Pa_m;
  // Where the paste moves within 2 % of the axis' speed, in the simulation (the profile at the
  // stroke's end) and in the steady flow by the same rule.
  double plug_radius_m = 0;
  double reference_plug_edge_m = 0;
  std::vector<PumpRing> profile;
  int removed_particles = 0;  // the paste that left by the pipe's open end
  // With aggregate: the placement (with a grading), each piece's track, how many left by the open
  // end, and the pieces' radial position (PumpSample) at the start and averaged over the
  // steady part.
  std::optional<Placement> placement;
  std::vector<PumpPiece> pieces;
  int pieces_left = 0;
  double piece_radial_position_start = 0, piece_radial_position_steady = 0;
  std::vector<std::string> warnings;  // what the numbers above cannot be trusted for, and why
};

PumpResult run_pump(const PumpSpec& spec, solver::Backend backend);

// The series as CSV: time_s,piston_travel_m,column_m,pressure_Pa,paste_gradient_Pa_m, and with
// aggregate pieces_in_column,piece_radial_position (r/(R − a), dimensionless).
std::string pump_series_csv(const PumpResult& r);

}  // namespace concal::virtual_rheometer
