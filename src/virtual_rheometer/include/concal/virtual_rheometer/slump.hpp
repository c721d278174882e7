// The virtual slump test: the Abrams cone scene, the slump and spread measurements, and
// the run loop that stops when the material has come to rest.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "concal/analytic/arrest.hpp"
#include "concal/analytic/rheology.hpp"
#include "concal/solver/checkpoint.hpp"
#include "concal/solver/particles.hpp"
#include "concal/solver/scene.hpp"
#include "concal/solver/simulation.hpp"

namespace concal::virtual_rheometer {

inline constexpr double kConeHeight_m = 0.3;  // EN 12350-2 / ASTM C143

// The built-in scene: data/scenes/slump.toml, embedded at build time.
solver::Scene slump_scene();
const char* slump_scene_toml();

// The built-in cone's lift speed: clear of a stiff paste in 2.5 s (the standard's 2–5 s).
inline constexpr double kStandardLiftSpeed_ms = 0.12;

// The end time of a run judged at arrest (`simulate-slump --to-arrest`, the validation suite's
// band and monotony cases): by 40 s the extrapolation to arrest has settled to ~1 mm (τy = 400
// Pa at dp 15 mm: ≥ 225.1 mm from a 40 s run, ≥ 226.0 mm from a 100 s one; docs/slump.md,
// "When a run ends"), where at 5 s the paste is still 7–15 mm short of it.
inline constexpr double kArrestEndTime_s = 40;

// A regularised law holds τy only as a zero-rate viscosity η0, so near τy the paste creeps at up
// to γ̇ = τy/η0 (analytic::creep_shear_rate_at_yield_s) and its top sinks by up to γ̇ × H × T over
// the cone's height H in a run of T seconds. The least η0 [Pa·s] that keeps that bound within
// kHeldCreep_m over max(T, the seed's 5 s): a default plateau no weaker than this holds τy for
// the slump. 1.5 mm is the bound of the seed's paste at its plateau of 1e4 μp (τy 400 Pa, μp
// 40 Pa·s, 4e5 Pa·s), where a 10× stronger plateau moved the slump by 0.1 mm (docs/slump.md,
// "The law and its plateau"); the floor therefore lifts the default only where τy/μp > 10 1/s.
inline constexpr double kHeldCreep_m = 1.5e-3;
double plateau_viscosity_holding_yield_Pas(double tau_y_Pa, double end_time_s);

// Sets the upward speed of the scene's lifted walls (translating walls removed once clear: the
// cone) [m/s].
void set_lift_speed(solver::Scene& scene, double lift_speed_ms);

// The base plate: the scene's first plane wall (the built-in scene's `base`); -1 if it has none.
int base_plate_index(const solver::Scene& scene);

// Sets the base plate's wall condition: free slip (the paste slides on the plate) or no-slip (the
// built-in default, a damp steel plate that holds the paste's foot). Throws InputError when the
// scene has no plane wall to be the plate.
void set_plate_slip(solver::Scene& scene, bool slip);

// "slip" or "no-slip": the base plate's condition as the output states it ("none" without one).
const char* plate_condition(const solver::Scene& scene);

// One measurement of the material (fluid particles) at a time.
struct SlumpMeasure {
  double time_s = 0;
  double slump_mm = 0;        // cone height − height of the highest point at the centre
  double spread_x_mm = 0;     // diameter along x (through the centre)
  double spread_y_mm = 0;     // diameter along y
  double spread_mm = 0;       // mean of the two (the seed's s_af)
  double spread_area_mm = 0;  // diameter of the circle of the covered plan area
  double max_speed_ms = 0;
  double lowest_mm = 0;      // lowest paste particle centre above the paste's base (the plate)
  long paste_particles = 0;  // paste still in the computation (leaves only off the domain)
  // Run totals up to this sample (set by run_slump): differences between samples show where the
  // implicit solve's cost goes over the run.
  long steps = 0;
  long picard_iterations = 0;
  long cg_iterations = 0;
  // What the paste pushes the walls with [N] (set by run_slump, measure_slump_forces): the
  // plate's load, downward (the paste's weight once at rest); the cone's vertical force (> 0: the
  // paste lifts it, which is why the standard's mould has foot pieces to stand on while it is
  // filled); and on the cone's slanted face above its bottom row, the paste's push along the
  // face's outward normal and the drag: the force the rising face exerts on the paste up along
  // the face, near 0 for the moistened (free-slip) cone.
  double plate_load_N = 0;
  double cone_force_z_N = 0;
  double cone_face_normal_N = 0;
  double cone_face_drag_N = 0;
};

// Half-angle of the sector about each axis direction whose farthest particle is that side's edge
// of the spread (measure_slump).
inline constexpr double kEdgeSector_rad = 10.0 * 3.14159265358979323846 / 180.0;

// Where the paste stands: the centre of its base on the plate [m]. Heights, the centre column and
// the diameters are measured from it.
struct PasteBase {
  double x_m = 0, y_m = 0, z_m = 0;
};

// The base of the scene's (first) paste shape: a cone's or cylinder's axis at its z_min, a box's
// centre at its floor.
PasteBase paste_base(const solver::Scene& scene);

// Whether the scene's paste is the Abrams cone of EN 12350-2 / ASTM C143 (top 100, bottom 200,
// height 300 mm, to 1 mm): the slump correlations hold for that mould only.
bool paste_is_abrams_cone(const solver::Scene& scene);

// The volume of the scene's paste as its shapes give it [m³] (the Roussel–Coussot pancake's Ω).
double paste_volume_m3(const solver::Scene& scene);

// Pure function of the particle state: the centre column is r ≤ max(2 dp, 20 mm) around the
// paste's axis; each diameter the sum of the farthest distances from the axis within ±10° of its
// two directions; the plan area from the cells of size dp the material covers. The slump is
// counted from `initial_height_m` above the base (a run passes the height it measured at t = 0,
// so the lattice's rounding of the cone's 300 mm, up to dp/2, does not show as slump).
SlumpMeasure measure_slump(const solver::ParticleArrays<double>& particles, double dp_m,
                           double time_s, double max_speed_ms,
                           double initial_height_m = kConeHeight_m, PasteBase base = {});

// The heap's height against the radius from the paste's axis: for each ring of width dp (from
// r = 0) holding paste, the highest particle's top (its centre + dp/2) above the base.
struct ProfilePoint {
  double radius_mm = 0;  // the ring's middle
  double height_mm = 0;
};
std::vector<ProfilePoint> height_profile(const solver::ParticleArrays<double>& particles,
                                         double dp_m, PasteBase base = {});

// Where the coarse aggregate ended up in the heap, the segregation measure of docs/dem.md: the
// stones' share of the material (stones' volume over stones' and paste's) in the centre, within
// half the front's radius of the paste's axis, and in the rim beyond; their ratio (1: as even as
// the pieces are; below 1 the rim is short of stones); and the paste halo, the ring from the
// outermost stone's edge to the front. A stone counts where its centre is; a paste particle is the
// volume m/ρ.
struct Stone {
  double center_m[3] = {0, 0, 0};
  double radius_m = 0;  // the reach from its centre (a clump's bounding radius)
  double volume_m3 = 0;
};
struct AggregateSpread {
  int stones = 0;               // present at the end
  double centre_radius_mm = 0;  // half the front's radius: the centre within, the rim beyond
  double centre_fraction = 0;
  double rim_fraction = 0;
  double rim_over_centre = 0;  // 0 when the centre holds no stone
  double halo_mm = 0;          // front radius − the outermost stone's outer edge
};
AggregateSpread aggregate_spread(const solver::ParticleArrays<double>& particles,
                                 const std::vector<Stone>& stones, double front_radius_m,
                                 PasteBase base = {});

// The wall-force fields of `m`, from per-body reductions on the device (Simulation::
// measure_body_loads): the plate is the scene's plane wall, the cone its cone wall (all zero once
// it has been taken out). The face is the cone's particles higher than 1.5 dp above its lowest
// ones; its normal and tangent are the frustum's.
void measure_slump_forces(solver::Simulation& sim, SlumpMeasure* m);

struct SlumpSettings {
  double rest_speed_ms = 1e-3;  // at rest: the fastest particle below this ...
  double rest_hold_s = 0.25;    // ... for this long, after the cone has left
  std::string out_dir;          // VTK frames and slump_timeseries.csv; empty: none
  double vtk_every_s = 0;       // 0: no frames
  bool progress = false;
  bool profile = false;   // time each phase of the step (synchronising the GPU after each)
  double max_wall_s = 0;  // > 0: end the run after this much wall time (the result says so)
  // A checkpoint (solver/checkpoint.hpp) every this much simulated time and at the stop, as
  // out_dir/checkpoint.bin; 0: none. run_key says what the run is (its command and spec, for a
  // restart to match); the backend's description is added to it.
  double checkpoint_every_s = 0;
  std::string run_key;
};

struct SlumpResult {
  SlumpMeasure final;
  std::vector<SlumpMeasure> series;
  bool stopped = false;  // came to rest (else: the end time)
  std::string stop_reason;
  double final_time_s = 0;
  long steps = 0;
  double wall_s = 0;
  // Implicit viscosity totals over the run (0 when explicit): what the time is spent on.
  long picard_iterations = 0;
  long cg_iterations = 0;
  long dem_sub_steps = 0;  // with aggregate: the DEM's sub-steps over the run (docs/dem.md)
  std::map<std::string, double> phase_seconds;  // with SlumpSettings::profile
  int particles = 0;
  double dp_m = 0;
  double cfl = 0;  // the time step's CFL number
  std::string backend;
  std::string viscosity_integration;
  std::vector<std::string> stages;
  std::vector<std::string> events;
  double cone_clear_s = -1;  // when the cone left the computation
  // EN 12350-8's T500: the time from the start of the lift (t = 0) until the spread (the mean of
  // the two diameters) first reaches 500 mm, interpolated between samples; none if it never did.
  std::optional<double> t500_s;
  // Change over the last second of the run (a regularised fluid creeps: report it).
  double last_second_slump_change_mm = 0;
  double last_second_spread_change_mm = 0;
  // A run stopped at rest: when the rest began and the change from the first sample at rest to
  // the end, what the rest rule saw (the last second of a run that stops soon after the cone
  // has left holds the collapse itself). -1 and 0 when the run did not stop at rest.
  double rest_since_s = -1;
  double at_rest_slump_change_mm = 0;
  double at_rest_spread_change_mm = 0;
  // A run that ended still moving (not at rest, a yield stress, the cone gone): the slump and
  // two-diameter spread its samples over the last half of the run after the cone left
  // extrapolate to at arrest (analytic::extrapolate_to_arrest, 1/tⁿ): a lower estimate of the
  // arrested values, the final ones the other bound. Not valid otherwise.
  analytic::ArrestExtrapolation arrest_slump_mm;
  analytic::ArrestExtrapolation arrest_spread_mm;
  // Paste particles lost (left the domain) and whether any went below the plate surface by more
  // than dp/2 (a leak through the plate).
  long paste_lost = 0;
  bool leaked_through_plate = false;
  // The fastest paste over the run (sampled at the output interval) and its Mach number against
  // the scene's c0: weakly compressible SPH keeps density errors near (v/c0)², 1 % at 0.1; above
  // it the run warns (`events`).
  double max_speed_ms = 0;
  double max_mach = 0;
  std::vector<ProfilePoint> final_profile;         // the last state's height_profile
  std::optional<AggregateSpread> final_aggregate;  // with aggregate: the last state's spread
  bool failed = false;
  std::string failure;
  bool interrupted = false;        // stopped by SIGINT/SIGTERM: a partial run, not a measurement
  bool wall_time_limited = false;  // SlumpSettings::max_wall_s ended it: partial too
  double started_at_s = 0;  // 0, or the checkpoint's time for a restarted run (wall_s is since)
};

// Runs the slump; with `restart`, continues the run that checkpoint holds (written by a run of the
// same scene, settings and backend: its run key must match) and returns the whole run's result,
// its series from t = 0, its frames and time series continued in out_dir.
SlumpResult run_slump(const solver::Scene& scene, solver::Backend backend,
                      const SlumpSettings& settings, const solver::Checkpoint* restart = nullptr);

// The spread the slump-flow test reads its time at (EN 12350-8) [mm].
inline constexpr double kT500Spread_mm = 500;

// When a series of measurements first reaches `spread_mm` (the mean diameter), linear between the
// two samples that straddle it; none if it never does.
std::optional<double> time_to_spread_s(const std::vector<SlumpMeasure>& series, double spread_mm);

// The measures a slump is judged by at arrest: the run's extrapolation to arrest where it has
// one (a run that ended still moving), else its final value.
double slump_at_arrest_mm(const SlumpResult& r);
double spread_at_arrest_mm(const SlumpResult& r);

}  // namespace concal::virtual_rheometer
