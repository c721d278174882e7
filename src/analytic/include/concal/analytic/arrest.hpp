// The approach of a yield-stress flow to its arrested state, and the arrested value a run that
// ended still moving extrapolates to. Pure functions.
//
// Matson & Hogg 2007 (J. Non-Newtonian Fluid Mech. 142:79, two-dimensional dam breaks of
// Herschel–Bulkley fluids, lubrication model): the arrested state is reached only asymptotically,
// and the perturbation to it decays algebraically as 1/tⁿ (n the power index; 1 for Bingham).
// A measured x(t) (a front, a slump) late in a run is then x∞ − A/tⁿ, and a least-squares fit of
// that line in u = 1/tⁿ over the run's late samples gives x∞.
//
// Before the 1/tⁿ regime the approach is slower than 1/tⁿ, so the fit of a window that ends too
// early falls short of x∞ and rises as the window moves on: on the 2-D column collapse on
// dynamic walls (verification case column-collapse, 10 rows, static length 596.2 mm) the fit of the
// last half of a run to 12 / 24 / 48 s gives 570 / 578 / 590 mm while the front itself stands at
// 559 / 569 / 579 mm (the samples from 40 s on: 595 mm); the slump scene at dp 15 mm (τy 400 Pa)
// fits 216.9 / 221.3 / 224.8 mm from runs to 5 / 15 / 40 s that end at 215.3 / 219.0 / 222.4 mm
// (docs/slump.md, "When a run ends"). The extrapolation is therefore reported as a lower estimate
// of the arrested value, with the final value as the other bound.
#pragma once

#include <span>

namespace concal::analytic {

struct ArrestExtrapolation {
  bool valid = false;    // enough samples in the window, and x approaches its limit as 1/tⁿ does
  double arrested = 0;   // x∞, in x's unit
  double amplitude = 0;  // A of x∞ − A/tⁿ (x's unit × sⁿ; > 0: x rises to x∞)
  int samples = 0;       // used in the fit
  double window_start_s = 0;
};

// Fits x = x∞ − A/tⁿ to the samples (t_s[k], x[k]) with t_s[k] ≥ window_start_s > 0. Valid when
// at least 3 samples fall in the window and the motion decelerates towards x∞: A has the sign
// of the window's net change, and the window's second half moves more slowly than its first and
// not back (a series running away from its fitted limit, or a flat one, is not arresting).
ArrestExtrapolation extrapolate_to_arrest(std::span<const double> t_s, std::span<const double> x,
                                          double power_index_n, double window_start_s);

}  // namespace concal::analytic
