// The virtual vane rheometer (`concal simulate-vane`): the built-in vane scene
// (data/scenes/vane.toml) with the user's geometry, paste and speed programme. The torque on the
// vane comes from the device's per-body reduction and is sampled as an instrument logs it (time,
// speed, torque), a log `concal fit` reads back. Per step of the programme the result puts the
// simulated torque beside the six-region and Reiner–Riwlin models of the same law and geometry,
// and gives the radial profile of the paste's turning speed and shear rate at the vane's height,
// with the radius where the sheared zone ends.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "concal/analytic/rheology.hpp"
#include "concal/analytic/vane.hpp"
#include "concal/solver/engine.hpp"
#include "concal/solver/scene.hpp"
#include "concal/virtual_rheometer/law_choice.hpp"
#include "concal/virtual_rheometer/scene_run.hpp"

namespace concal::virtual_rheometer {

// The built-in scene: data/scenes/vane.toml, embedded at build time.
solver::Scene vane_scene();
const char* vane_scene_toml();

// The speed programme: the first speed held for breakdown_s (the pre-shear) and then for its own
// step, then each further speed for step_s; between speeds (and from rest at t = 0) the drive
// changes speed linearly over ramp_s. The seed's protocol by default: 0.55 rev/s, then down in
// steps of 0.075 rev/s to 0.175.
struct VaneProgramme {
  std::vector<double> speeds_rps{0.55, 0.475, 0.40, 0.325, 0.25, 0.175};
  double breakdown_s = 10;
  double step_s = 5;
  double ramp_s = 0.1;

  double duration_s() const;
  // When step k (its speed speeds_rps[k]) ends; step 0 ends breakdown_s + step_s after the start.
  double step_end_s(int k) const;
  // The vane's angular speed over time as a motion table, rows [t_s, omega_rads].
  std::vector<solver::MotionSample> motion_table() const;
};

// Throws InputError naming the option (--speeds-rps, --breakdown-s, --step-s) at fault.
void validate(const VaneProgramme& p);

struct VaneSpec {
  analytic::VaneGeometry geometry = analytic::seed_vane_geometry();
  // The paste's law when not the scene's (the seed's bi-viscosity paste): a fit read back and/or
  // another model with parameters, as for the slump (law_choice.hpp).
  std::optional<analytic::RheologyLaw<double>> law;
  std::string law_source;
  std::string model;
  LawInputs inputs;
  std::optional<double> density_kgm3, dp_m;
  // The vane's blades (the scene's 4 unless set): vanes with 6 or 8 exist, and many thick blades
  // make a ribbed bob, the inner cylinder of Reiner–Riwlin's Couette geometry.
  std::optional<int> blades;
  // Without gravity the paste has no hydrostatic pressure to hold to 1 % compression, so c0 follows
  // the blade tip alone: ~10× fewer steps on the seed's vane. The laws have no pressure in them,
  // so the torque is the same (docs/vane.md).
  bool weightless = false;
  // The infinite vane (the Couette analogy): the blades span a slab of paste periodic along the
  // axis, with no ends, no base and no free surface, weightless. Reiner–Riwlin's geometry exactly
  // (inner radius D/2, outer Dt/2); the torque is that of a height h of it.
  bool periodic = false;
  VaneProgramme programme;
  double sample_hz = 50;   // torque samples per second of the log
  std::string out_dir;     // VTK frames; empty: none
  double vtk_every_s = 0;  // 0: no frames
  bool progress = false;
  bool profile = false;   // time each phase of the step (synchronising the GPU after each)
  double max_wall_s = 0;  // > 0: end the run after this much wall time (the result says so)
};

struct PreparedVane {
  solver::Scene scene;
  std::string law_note;
  // The torque on the simulated vane × this is the log's: h over the slab's height for the
  // periodic vane, else 1.
  double torque_scale = 1;
};

// The spec's scene: the built-in one with the geometry's shapes, the programme's motion and end,
// the law, density and spacing; validated. Throws InputError naming the input at fault (a vane or
// gap narrower than 3 spacings is not resolved).
PreparedVane prepare_vane(const VaneSpec& spec);

// One line of the instrument's log: the speed the drive held and the torque it needed (the
// paste's resisting torque about the vane's axis, positive).
struct VaneSample {
  double time_s = 0;
  double speed_rps = 0;
  double torque_Nm = 0;
};

// The paste around the vane at mid-height of the blades, in rings of one spacing: the mean
// azimuthal speed as a fraction of the blade tip's and the mean shear rate.
struct VaneRing {
  double radius_m = 0;
  double turning = 0;  // u_θ / (ω r_tip)
  double shear_rate_s = 0;
  int particles = 0;
};

struct VaneStep {
  double speed_rps = 0;
  double from_s = 0, to_s = 0;  // the averaging window: the step's second half
  double torque_Nm = 0;         // mean over the window
  double torque_sd_Nm = 0;      // the samples' standard deviation in it
  int samples = 0;
  // The same law and geometry through the models `concal fit` inverts.
  double six_region_torque_Nm = 0;
  double reiner_riwlin_torque_Nm = 0;
  // Where the sheared zone ends: the first ring outside the blades whose paste turns at less than
  // 1 % of the blade tip's speed (the container's radius if none does). Reiner–Riwlin's plug
  // radius √(T/(2πhτy)) for the simulated torque beside it (none without a yield stress).
  double sheared_radius_m = 0;
  std::optional<double> reiner_riwlin_sheared_radius_m;
  std::vector<VaneRing> profile;  // at the window's end
};

struct VaneResult : SceneRun {
  std::vector<VaneSample> log;
  std::vector<VaneStep> steps;
  analytic::VaneGeometry geometry;
  analytic::RheologyLaw<double> law;  // as simulated (regularised)
  std::string law_note;
  double density_kgm3 = 0;
  int blades = 0;
  double blade_thickness_m = 0;
  bool periodic = false;
  double nguyen_boger_yield_torque_Nm = 0;
  double six_region_yield_torque_Nm = 0;  // A·τy
};

VaneResult run_vane(const VaneSpec& spec, solver::Backend backend);

// The log as an instrument writes it: `#` lines saying what made it (law, geometry, spacing),
// then time_s,speed_rps,torque_Nm, one row per sample.
std::string vane_log_csv(const VaneResult& r);

}  // namespace concal::virtual_rheometer
