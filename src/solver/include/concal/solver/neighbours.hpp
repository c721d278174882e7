// Cell-linked neighbour search with particles sorted by cell index (the algorithm the GPU uses):
// cells of size ≥ 2h, a start/end range per cell, and a 3×3(×3) cell stencil per particle.
// Periodic axes wrap the stencil and use the minimum-image displacement.
#pragma once

#include <cstdint>
#include <vector>

#include "concal/analytic/hd.hpp"
#include "concal/solver/particles.hpp"

namespace concal::solver {

template <class Real>
struct GridView {
  Real origin[3];
  Real cell_size[3];
  Real length[3];  // domain length per axis (used for periodic wrap)
  int cells[3];
  bool periodic[3];
  const std::int32_t* cell_start = nullptr;  // first particle of each cell
  const std::int32_t* cell_end = nullptr;    // one past the last

  CONCAL_HD int cell_coordinate(Real value, int axis) const {
    int c = static_cast<int>((value - origin[axis]) / cell_size[axis]);
    if (c < 0) c = 0;
    if (c >= cells[axis]) c = cells[axis] - 1;
    return c;
  }
  CONCAL_HD int cell_index(int cx, int cy, int cz) const {
    return (cz * cells[1] + cy) * cells[0] + cx;
  }
  CONCAL_HD Real minimum_image(Real d, int axis) const {
    if (!periodic[axis]) return d;
    const Real half = Real(0.5) * length[axis];
    if (d > half) return d - length[axis];
    if (d < -half) return d + length[axis];
    return d;
  }

  // fn(j, dx, dy, dz, r²) for every particle j ≠ i within `support` of particle i, where
  // (dx, dy, dz) = x_i − x_j (minimum image).
  template <class Fn>
  CONCAL_HD void for_each_neighbour(const ParticleView<Real>& p, int i, Real support,
                                    Fn&& fn) const {
    const int c[3] = {cell_coordinate(p.x[i], 0), cell_coordinate(p.y[i], 1),
                      cell_coordinate(p.z[i], 2)};
    const Real support2 = support * support;
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = cells[a] == 1 ? 0 : -1;
      hi[a] = cells[a] == 1 ? 0 : 1;
    }
    for (int oz = lo[2]; oz <= hi[2]; ++oz) {
      for (int oy = lo[1]; oy <= hi[1]; ++oy) {
        for (int ox = lo[0]; ox <= hi[0]; ++ox) {
          int n[3] = {c[0] + ox, c[1] + oy, c[2] + oz};
          bool outside = false;
          for (int a = 0; a < 3; ++a) {
            if (n[a] < 0 || n[a] >= cells[a]) {
              if (!periodic[a]) outside = true;
              n[a] = (n[a] + cells[a]) % cells[a];
            }
          }
          if (outside) continue;
          const int cell = cell_index(n[0], n[1], n[2]);
          for (int j = cell_start[cell]; j < cell_end[cell]; ++j) {
            if (j == i) continue;
            const Real dx = minimum_image(p.x[i] - p.x[j], 0);
            const Real dy = minimum_image(p.y[i] - p.y[j], 1);
            const Real dz = minimum_image(p.z[i] - p.z[j], 2);
            const Real r2 = dx * dx + dy * dy + dz * dz;
            if (r2 < support2) fn(j, dx, dy, dz, r2);
          }
        }
      }
    }
  }
};

// The grid's shape (no cell tables yet): cells of at least `support` along each axis of [lo, hi];
// a degenerate axis (2-D) is one cell.
template <class Real>
GridView<Real> make_grid_shape(const Real lo[3], const Real hi[3], const bool periodic[3],
                               Real support) {
  GridView<Real> g{};
  for (int a = 0; a < 3; ++a) {
    g.origin[a] = lo[a];
    g.length[a] = hi[a] - lo[a];
    g.periodic[a] = periodic[a];
    int n = g.length[a] > 0 ? static_cast<int>(g.length[a] / support) : 1;
    g.cells[a] = n < 1 ? 1 : n;
    g.cell_size[a] = g.length[a] > 0 ? g.length[a] / static_cast<Real>(g.cells[a]) : Real(1);
  }
  return g;
}

// A host-side cell grid over ParticleArrays, built with the same pieces the engines use
// (stages/integration.hpp: cell_key, cell_range_kernel); for tests and tools.
template <class Real>
class CellGrid {
 public:
  CellGrid(const Real lo[3], const Real hi[3], const bool periodic[3], Real support)
      : shape_(make_grid_shape(lo, hi, periodic, support)) {}

  // Sorts the particles by cell (permuting every array) and fills the cell ranges.
  void build(ParticleArrays<Real>& particles);

  GridView<Real> view() const {
    GridView<Real> v = shape_;
    v.cell_start = cell_start_.data();
    v.cell_end = cell_end_.data();
    return v;
  }

 private:
  GridView<Real> shape_{};
  std::vector<std::int32_t> cell_start_, cell_end_;
};

}  // namespace concal::solver
