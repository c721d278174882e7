// The pumping test (virtual_rheometer/pump.hpp): a piston pushing paste along a pipe, its pressure
// against steady pipe flow (Hagen–Poiseuille, Buckingham–Reiner) at coarse spacings.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/pipe_flow.hpp"
#include "concal/analytic/rheology.hpp"
#include "concal/virtual_rheometer/pump.hpp"

namespace {

namespace vr = concal::virtual_rheometer;
using concal::InputError;
constexpr double kPi = std::numbers::pi;

// A 100 mm pipe 0.4 m long at dp 10 mm (5 spacings across its radius), the piston at 0.1 m/s
// over 0.15 m: the column shortens from 0.4 to 0.25 m.
vr::PumpSpec small_pump(const char* model) {
  vr::PumpSpec s;
  s.model = model;
  s.inputs.mu_p_Pas = 20;
  s.density_kgm3 = 2300;
  s.dp_m = 0.01;
  s.pipe_diameter_m = 0.1;
  s.pipe_length_m = 0.4;
  s.stroke_m = 0.15;
  s.piston_speed_ms = 0.1;
  return s;
}

// Tolerances: at 5 spacings across the radius the Newtonian paste's gradient read −10.3 % of
// Hagen–Poiseuille's (−6.9 % at 7 spacings) and the piston's pressure 0.91 of G·L (1.03 at 7): a
// resolution error that shrinks with dp. 15 % fails a wall a spacing off its radius (G ∝ R⁻² at a
// given flow: ±40 %) or a piston that misses the paste's shear (its pressure is all of it).
constexpr double kTolerance = 0.15;

// Hagen–Poiseuille: G = 8μQ/(πR⁴) = 8μV/R², 6400 Pa/m for μ 20 Pa·s at 0.1 m/s in R = 50 mm.
TEST(Pump, ANewtonianPastesGradientIsHagenPoiseuilles) {
  const vr::PumpResult r = vr::run_pump(small_pump("newtonian"), concal::solver::Backend::cpu);
  ASSERT_FALSE(r.failed) << r.failure;
  const double R = 0.05, hp = 8 * 20 * 0.1 / (R * R);
  EXPECT_NEAR(r.reference_gradient_Pa_m, hp, 1e-9 * hp);
  EXPECT_NEAR(r.flow_m3s, 0.1 * kPi * R * R, 1e-12);
  EXPECT_GT(r.steady_samples, 10);
  EXPECT_GT(r.removed_particles, 0);  // the paste pushed out of the open end is gone
  std::printf("newtonian: paste %.1f Pa/m, HP %.1f Pa/m, piston / (G L) %.3f\n",
              r.paste_gradient_Pa_m, hp, r.piston_pressure_over_steady_flow);
  EXPECT_NEAR(r.paste_gradient_Pa_m, hp, kTolerance * hp);
  EXPECT_NEAR(r.piston_pressure_over_steady_flow, 1.0, kTolerance);
}

// Buckingham–Reiner: τy 100 Pa, μp 20 Pa·s at 0.1 m/s in R = 50 mm; the plug 2τy/G.
TEST(Pump, ABinghamPastesGradientIsBuckinghamReinersAndItMovesAsAPlug) {
  vr::PumpSpec spec = small_pump("bingham");
  spec.inputs.tau_y_Pa = 100;
  const vr::PumpResult r = vr::run_pump(spec, concal::solver::Backend::cpu);
  ASSERT_FALSE(r.failed) << r.failure;
  ASSERT_TRUE(r.buckingham_reiner_gradient_Pa_m);
  const double br = *r.buckingham_reiner_gradient_Pa_m;
  std::printf(
      "bingham: paste %.1f Pa/m, BR %.1f Pa/m, piston / (G L) %.3f, plug %.1f mm "
      "(steady %.1f mm)\n",
      r.paste_gradient_Pa_m, br, r.piston_pressure_over_steady_flow, 1e3 * r.plug_radius_m,
      1e3 * r.reference_plug_edge_m);
  // The regularised law (bi-viscosity, plateau 1e4 μp) flows as Bingham within μp/μmax.
  EXPECT_NEAR(r.reference_gradient_Pa_m, br, 1e-3 * br);
  EXPECT_NEAR(r.paste_gradient_Pa_m, br, kTolerance * br);
  EXPECT_NEAR(r.piston_pressure_over_steady_flow, 1.0, kTolerance);
  // The plug's edge where the steady flow's is, to a ring (a spacing).
  EXPECT_NEAR(r.plug_radius_m, r.reference_plug_edge_m, 0.01);
}

// On a lubrication layer (δ 2 mm, μ_l 4 Pa·s: β = 2000 Pa·s/m) the paste slides at the wall and
// shears inside: at the piston's 0.1 m/s the steady flow slides at 79 % of it and needs 6 332 Pa/m
// (Rabinowitsch–Mooney on the layer's slip law, analytic/pipe_flow.hpp, tested there against
// closed forms), against Buckingham–Reiner's 11 680 Pa/m with no slip. The same 15 % as the
// no-slip cases: a wall that did not slip would read +84 %, a free-slip wall −100 %.
TEST(Pump, OnALubricationLayerABinghamPasteSlidesAndShearsAsTheSlipLawSays) {
  vr::PumpSpec spec = small_pump("bingham");
  spec.inputs.tau_y_Pa = 100;
  spec.wall = vr::PipeWall::lubrication;
  spec.lubrication = {0.002, 4.0};
  const vr::PumpResult r = vr::run_pump(spec, concal::solver::Backend::cpu);
  ASSERT_FALSE(r.failed) << r.failure;
  concal::analytic::RheologyLaw<double> bingham;
  bingham.kind = concal::analytic::ModelKind::bingham;
  bingham.tau_y_Pa = 100;
  bingham.mu = 20;
  const double R = 0.05, Q = 0.1 * kPi * R * R;
  const double layered =
      concal::analytic::pressure_gradient_for_flow_Pa_m(bingham, R, Q, spec.lubrication);
  // The regularised law (bi-viscosity, plateau 1e4 μp) flows as Bingham within μp/μmax.
  EXPECT_NEAR(r.reference_gradient_Pa_m, layered, 1e-3 * layered);
  std::printf(
      "lubricated: paste %.1f Pa/m, on the layer %.1f Pa/m, piston / (G L) %.3f, slip %.3f of "
      "the piston (wall ring %.3f), plug %.1f mm (steady %.1f mm)\n",
      r.paste_gradient_Pa_m, layered, r.piston_pressure_over_steady_flow,
      r.reference_slip_speed_ms / 0.1, r.profile.back().speed_over_piston, 1e3 * r.plug_radius_m,
      1e3 * r.reference_plug_edge_m);
  EXPECT_NEAR(r.paste_gradient_Pa_m, layered, kTolerance * layered);
  EXPECT_NEAR(r.piston_pressure_over_steady_flow, 1.0, kTolerance);
  // The ring next to the wall (its centre half a spacing in) moves as the steady flow's there.
  ASSERT_FALSE(r.profile.empty());
  EXPECT_NEAR(r.profile.back().speed_over_piston, r.profile.back().reference_speed_over_piston,
              kTolerance * r.profile.back().reference_speed_over_piston);
}

TEST(Pump, AStrokeLongerThanThePipeAllowsACoarseSpacingOrALayerWithoutViscosityIsRefused) {
  vr::PumpSpec spec = small_pump("newtonian");
  spec.stroke_m = 0.35;  // leaves 50 mm, half a diameter
  try {
    vr::prepare_pump(spec);
    FAIL() << "a stroke leaving half a diameter of paste was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--stroke-m"), std::string::npos) << e.what();
  }
  spec = small_pump("newtonian");
  spec.wall = vr::PipeWall::lubrication;  // a layer without a viscosity
  try {
    vr::prepare_pump(spec);
    FAIL() << "a lubrication layer without a viscosity was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--lubrication-viscosity-Pas"), std::string::npos)
        << e.what();
  }
  spec = small_pump("newtonian");
  spec.dp_m = 0.02;  // 2.5 spacings across the radius
  try {
    vr::prepare_pump(spec);
    FAIL() << "2.5 spacings across the radius were accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--dp-m"), std::string::npos) << e.what();
  }
}

}  // namespace

// Two pieces of aggregate (R 15 mm, the paste's density) on the axis of the Bingham pipe above:
// the plug (21.8 mm) holds the first, which travels with it at the steady flow's axis speed; the
// second starts near the open end, leaves the pipe and the computation. Tolerance 10 %: at five
// spacings across the radius the paste's speed profile sits within 5 % of the steady flow's in
// the plug (measured −3.1 %); a piece carried at the mean speed (the piston's) would read 37 %
// low, one held back by the wall's shear lower still.
TEST(Pump, APieceInThePlugTravelsWithItAndOneAtTheOpenEndLeaves) {
  vr::PumpSpec spec = small_pump("bingham");
  spec.inputs.tau_y_Pa = 100;
  for (double z : {0.1, 0.33}) {
    concal::solver::Aggregate a;
    a.center_m = {0, 0, z};
    a.radius_m = 0.015;
    a.density_kgm3 = 2300;
    spec.pieces.push_back(a);
  }
  const vr::PumpResult r = vr::run_pump(spec, concal::solver::Backend::cpu);
  ASSERT_FALSE(r.failed) << r.failure;
  ASSERT_EQ(r.pieces.size(), 2u);
  const vr::PumpPiece& carried = r.pieces[0];
  const vr::PumpPiece& leaving = r.pieces[1];
  std::printf(
      "piece on the axis: %.3f of the piston's speed (steady flow %.3f), r %.1f mm; "
      "the other left at %.2f s\n",
      carried.speed_over_piston, carried.reference_speed_over_piston, 1e3 * carried.mean_r_m,
      leaving.left_at_s);
  EXPECT_EQ(r.pieces_left, 1);
  EXPECT_GT(leaving.left_at_s, 0);
  EXPECT_LT(carried.left_at_s, 0);
  EXPECT_GT(carried.steady_samples, 10);
  EXPECT_LT(carried.mean_r_m, 0.005);  // it stays on the axis
  EXPECT_NEAR(carried.speed_over_piston, carried.reference_speed_over_piston,
              0.1 * carried.reference_speed_over_piston);
  // The piston still measures the paste's flow with a piece in it.
  EXPECT_NEAR(r.piston_pressure_over_steady_flow, 1.0, kTolerance);
}
