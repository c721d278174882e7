// The slow spreading of a thin Bingham layer on a no-slip plate, by lubrication theory (Liu & Mei
// 1989, J. Fluid Mech. 207:505; the planar dam break: Matson & Hogg 2007, J. Non-Newtonian Fluid
// Mech. 142:79, and Balmforth et al. 2007, ibid. 142:63; docs/references.md, "Slump and spread").
// Where the layer is thin against its length, the stress at the plate is ρ g h |∂h/∂x|; the paste
// shears in the bottom Y = h − τy/(ρ g |∂h/∂x|) and rides as a plug above, so the flux is
//   q = ρ g |∂h/∂x| Y² (3h − Y)/(6 μp)      (Y > 0; no flow where Y ≤ 0),
// and the layer evolves by ∂h/∂t + ∂q/∂x = 0 (planar) or ∂h/∂t + (1/r) ∂(r q)/∂r = 0
// (axisymmetric). It reduces to the Newtonian gravity current for τy = 0 (Huppert 1982) and comes
// to rest in the static pancake (planar_pancake_length_m, Roussel–Coussot), approached as 1/t
// (Matson & Hogg 2007). This is what a released column does on a no-slip plate over time: the
// time-resolved reference for a simulated spread, where the static lengths are only its limit.
// Inertia, the column's early non-thin collapse and a lifting mould are outside it.
#pragma once

#include <span>
#include <vector>

#include "concal/analytic/slump.hpp"

namespace concal::analytic {

enum class LayerGeometry { planar, axisymmetric };

// A column released at t = 0 against a symmetry plane (planar: x ≥ 0, per unit width) or about an
// axis (axisymmetric: a frustum, as the Abrams cone's paste). Its height is `height_m` up to
// `top_half_width_m` and falls linearly to 0 at `base_half_width_m` (a rectangle when the two are
// equal).
struct ThinLayerRelease {
  LayerGeometry geometry = LayerGeometry::planar;
  double tau_y_Pa = 0;
  double mu_p_Pas = 1;
  double density_kgm3 = 2400;
  double g_ms2 = kStandardGravity_ms2;
  double base_half_width_m = 0.1;
  double top_half_width_m = 0.1;
  double height_m = 0.2;
  double plate_m = 1.0;  // the plate's extent from the plane or axis
  int cells = 500;       // finite volumes over the plate
};

struct ThinLayerSpread {
  std::vector<double> front_m;  // at each requested time
  // The layer at the last requested time: cell centres and heights.
  std::vector<double> x_m, height_m;
};

// The front (distance from the plane or axis of the last cell holding more than 1e-3 of the
// initial height) at each time of `times_s` (ascending, ≥ 0). Explicit finite volumes, the time
// step 0.4 Δx²/D with D = ρ g h³/(3 μp) the flux's largest diffusivity (the Newtonian bound); the
// front is resolved to one cell. Throws std::invalid_argument for a non-positive viscosity,
// density, size or cell count, a negative yield stress, times out of order, or a layer that
// reaches the plate's end.
ThinLayerSpread thin_layer_spread(const ThinLayerRelease& release, std::span<const double> times_s);

}  // namespace concal::analytic
