#include "concal/analytic/thin_layer.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace concal::analytic {

namespace {

// The Liu & Mei flux per unit width for a layer of height h and slope magnitude |∂h/∂x|.
double bingham_layer_flux(const ThinLayerRelease& r, double h, double slope) {
  const double stress_gradient = r.density_kgm3 * r.g_ms2 * slope;  // ρ g |∂h/∂x|
  if (!(stress_gradient > 0) || !(h > 0)) return 0.0;
  const double yielded = h - r.tau_y_Pa / stress_gradient;
  if (yielded <= 0) return 0.0;
  return stress_gradient * yielded * yielded * (3 * h - yielded) / (6 * r.mu_p_Pas);
}

void check(const ThinLayerRelease& r, std::span<const double> times_s) {
  if (!(r.mu_p_Pas > 0) || !(r.density_kgm3 > 0) || !(r.g_ms2 > 0) || !(r.tau_y_Pa >= 0)) {
    throw std::invalid_argument("thin_layer_spread: needs μp, ρ, g > 0 and τy ≥ 0");
  }
  if (!(r.height_m > 0) || !(r.base_half_width_m > 0) ||
      !(r.top_half_width_m > 0 && r.top_half_width_m <= r.base_half_width_m) ||
      !(r.plate_m > r.base_half_width_m) || r.cells < 10) {
    throw std::invalid_argument(
        "thin_layer_spread: needs 0 < top ≤ base half-width < plate, height > 0, ≥ 10 cells");
  }
  if (!std::is_sorted(times_s.begin(), times_s.end()) || (!times_s.empty() && times_s[0] < 0)) {
    throw std::invalid_argument("thin_layer_spread: times must be ascending and ≥ 0");
  }
}

}  // namespace

ThinLayerSpread thin_layer_spread(const ThinLayerRelease& r, std::span<const double> times_s) {
  check(r, times_s);
  const int n = r.cells;
  const double dx = r.plate_m / n;
  const bool axisymmetric = r.geometry == LayerGeometry::axisymmetric;
  std::vector<double> h(n), flux(n + 1, 0.0);  // flux[i]: through face i (× its radius)
  for (int i = 0; i < n; ++i) {
    const double x = (i + 0.5) * dx;
    if (x <= r.top_half_width_m) {
      h[i] = r.height_m;
    } else if (x < r.base_half_width_m) {
      h[i] = r.height_m * (r.base_half_width_m - x) / (r.base_half_width_m - r.top_half_width_m);
    }
  }
  const double threshold_m = 1e-3 * r.height_m;
  auto front = [&] {
    for (int i = n - 1; i >= 0; --i) {
      if (h[i] > threshold_m) return (i + 1) * dx;
    }
    return 0.0;
  };
  ThinLayerSpread out;
  double t = 0;
  for (const double until : times_s) {
    while (t < until) {
      double diffusivity = 0;  // largest ρ g h³/(3 μp) over the faces
      for (int i = 0; i + 1 < n; ++i) {
        const double hf = 0.5 * (h[i] + h[i + 1]);
        const double q = bingham_layer_flux(r, hf, std::abs(h[i + 1] - h[i]) / dx);
        const double face_weight = axisymmetric ? (i + 1) * dx : 1.0;
        flux[i + 1] = (h[i] >= h[i + 1] ? q : -q) * face_weight;
        diffusivity = std::max(diffusivity, r.density_kgm3 * r.g_ms2 * hf * hf * hf);
      }
      diffusivity /= 3 * r.mu_p_Pas;
      const double dt = std::min(until - t, diffusivity > 0 ? 0.4 * dx * dx / diffusivity : until);
      for (int i = 0; i < n; ++i) {
        const double cell_weight = axisymmetric ? (i + 0.5) * dx : 1.0;
        h[i] -= dt * (flux[i + 1] - flux[i]) / (dx * cell_weight);
      }
      t += dt;
      if (h[n - 1] > threshold_m) {
        throw std::invalid_argument("thin_layer_spread: the layer reached the plate's end");
      }
    }
    out.front_m.push_back(front());
  }
  out.x_m.resize(n);
  for (int i = 0; i < n; ++i) out.x_m[i] = (i + 0.5) * dx;
  out.height_m = h;
  return out;
}

}  // namespace concal::analytic
