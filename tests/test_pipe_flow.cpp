// Pipe flow: Buckingham–Reiner and the lubricated plug against independent forms: their own
// velocity profiles integrated numerically, Hagen–Poiseuille, and the thin-layer limit.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/pipe_flow.hpp"
#include "concal/analytic/quadrature.hpp"

namespace {

using namespace concal::analytic;
constexpr double kPi = std::numbers::pi;

// A pump line: R = 62.5 mm (a 125 mm line), a paste of τy 200 Pa, μp 50 Pa·s.
PipeBingham line(double layer_m = 0, double layer_viscosity_Pas = 0) {
  PipeBingham p;
  p.radius_m = 0.0625;
  p.tau_y_Pa = 200;
  p.mu_p_Pas = 50;
  p.layer_thickness_m = layer_m;
  p.layer_viscosity_Pas = layer_viscosity_Pas;
  return p;
}

// Q = ∫ 2πr u(r) dr of the speed profile, by quadrature split at the plug's edge and the layer
// (the profile's kinks): an independent check of each closed-form flow rate.
double integrated_flow(const PipeBingham& p, double G) {
  auto flux = [&](double r) { return 2 * kPi * r * pipe_speed_ms(p, G, r); };
  const double Ri = p.radius_m - p.layer_thickness_m;
  const double rp = plug_radius_m(p, G);
  double q = 0, from = 0;
  for (double to : {rp, Ri, p.radius_m}) {
    if (to > from) q += integrate(flux, from, to);
    from = std::max(from, to);
  }
  return q;
}

TEST(PipeFlow, BuckinghamReinerIsItsOwnProfileIntegratedAndHagenPoiseuilleWithoutYield) {
  const PipeBingham p = line();
  for (double G : {8000.0, 12000.0, 40000.0}) {  // wall stress 250, 375, 1250 Pa
    const double q = pipe_flow_m3s(p, G);
    EXPECT_NEAR(q, integrated_flow(p, G), 1e-10 * q) << G;
    EXPECT_NEAR(q, buckingham_reiner_flow_m3s(p.radius_m, p.tau_y_Pa, p.mu_p_Pas, G), 1e-15);
  }
  // The plug moves as one body at the centre's speed, and the wall does not slip.
  const double G = 12000;
  EXPECT_NEAR(plug_radius_m(p, G), 2 * 200 / G, 1e-15);
  EXPECT_DOUBLE_EQ(pipe_speed_ms(p, G, 0.0), pipe_speed_ms(p, G, 0.5 * plug_radius_m(p, G)));
  EXPECT_NEAR(pipe_speed_ms(p, G, p.radius_m * (1 - 1e-12)), 0.0, 1e-12);
  // No yield stress: Hagen–Poiseuille, written out here.
  PipeBingham newtonian = p;
  newtonian.tau_y_Pa = 0;
  EXPECT_NEAR(pipe_flow_m3s(newtonian, G), kPi * std::pow(0.0625, 4) * G / (8 * 50), 1e-15);
}

TEST(PipeFlow, ABinghamPasteDoesNotFlowBelowItsYieldGradient) {
  const PipeBingham p = line();
  const double yield_gradient = 2 * p.tau_y_Pa / p.radius_m;  // τw = τy
  EXPECT_EQ(pipe_flow_m3s(p, 0.999 * yield_gradient), 0.0);
  EXPECT_GT(pipe_flow_m3s(p, 1.001 * yield_gradient), 0.0);
  // Just above it the flow rises as (1 − ξ)² (Buckingham–Reiner's expansion at ξ → 1: 2(1 − ξ)²).
  const double xi = 1 / 1.001;
  EXPECT_NEAR(pipe_flow_m3s(p, 1.001 * yield_gradient) /
                  hagen_poiseuille_flow_m3s(p.radius_m, p.mu_p_Pas, 1.001 * yield_gradient),
              2 * std::pow(1 - xi, 2), 0.01 * 2 * std::pow(1 - xi, 2));
}

TEST(PipeFlow, TheLubricatedPlugIsItsProfileIntegratedAndTheThinLayerModelInItsLimit) {
  const double G = 9000;  // wall stress 281 Pa: a plug of radius 44 mm in the 61.5 mm core
  const PipeBingham p = line(0.001, 0.5);
  const double q = pipe_flow_m3s(p, G);
  EXPECT_NEAR(q, integrated_flow(p, G), 1e-10 * q);
  // Kaplan, de Larrard & Sedran 2005: the core slides at V ≈ τw δ/μ_l; Q ≈ πR²V for a thin layer
  // carrying a mostly rigid core. The exact core speed differs from τw δ/μ_l by O(δ/R) (1.6 %).
  const double wall_stress = 0.5 * G * p.radius_m;
  const double sliding = wall_stress * p.layer_thickness_m / p.layer_viscosity_Pas;
  const double Ri = p.radius_m - p.layer_thickness_m;
  EXPECT_NEAR(pipe_speed_ms(p, G, Ri), sliding, 0.02 * sliding);
  // The layer makes the line carry far more at the same gradient than no slip does.
  EXPECT_GT(q, 20 * pipe_flow_m3s(line(), G));
  // A layer of the paste's own viscosity and no yield stress is Hagen–Poiseuille of the whole pipe.
  PipeBingham same = line(0.01, 50);
  same.tau_y_Pa = 0;
  EXPECT_NEAR(pipe_flow_m3s(same, G), hagen_poiseuille_flow_m3s(0.0625, 50, G),
              1e-12 * hagen_poiseuille_flow_m3s(0.0625, 50, G));
  // A vanishing layer: no slip, plus the section sliding at τw δ/μ_l, minus the core's δ thinner
  // radius (∂Q_BR/∂R = πGR²(R − r_p)/(2μp) at a fixed gradient, from Q_BR's polynomial in R): to
  // first order in δ; to 1e-3, the next order being δ/R = 1.6e-8.
  const double Gv = 12000, R = 0.0625, delta = 1e-9;
  const PipeBingham vanishing = line(delta, 0.5);
  const double extra = pipe_flow_m3s(vanishing, Gv) - pipe_flow_m3s(line(), Gv);
  const double rp = 2 * 200 / Gv;
  const double first_order =
      delta * (kPi * R * R * (0.5 * Gv * R) / 0.5 - kPi * Gv * R * R * (R - rp) / (2 * 50));
  EXPECT_NEAR(extra, first_order, 1e-3 * first_order);
}

TEST(PipeFlow, TheGradientForAFlowRateInvertsTheFlow) {
  for (const PipeBingham& p : {line(), line(0.002, 1.0)}) {
    for (double Q : {1e-4, 1e-3, 1e-2}) {  // 0.36, 3.6, 36 m³/h
      const double G = pressure_gradient_for_flow_Pa_m(p, Q);
      EXPECT_NEAR(pipe_flow_m3s(p, G), Q, 1e-9 * Q);
    }
  }
  EXPECT_THROW(pressure_gradient_for_flow_Pa_m(line(), 0.0), concal::InvalidParameter);
  EXPECT_THROW(validate(line(0.07, 1.0)), concal::InvalidParameter);   // thicker than the pipe
  EXPECT_THROW(validate(line(0.001, 0.0)), concal::InvalidParameter);  // a layer, no viscosity
}

}  // namespace
