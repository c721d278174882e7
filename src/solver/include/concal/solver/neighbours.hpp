// Cell-linked neighbour search with particles sorted by cell index (the algorithm the GPU uses):
// cells of at least the support 2h (stencil 3×3×3), of half of it (5×5×5: 0.58 of the
// candidates, more cells to visit) or of a third (7×7×7), a start/end range per cell, and each
// stencil row trimmed to the cells within reach. Periodic axes wrap the stencil and use the
// minimum-image displacement.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "concal/analytic/hd.hpp"
#include "concal/solver/lanes.hpp"
#include "concal/solver/particles.hpp"

namespace concal::solver {

template <class Real>
struct GridView {
  Real origin[3];
  Real cell_size[3];
  Real length[3];  // domain length per axis (used for periodic wrap)
  int cells[3];
  bool periodic[3];
  int reach = 1;  // stencil half-width in cells: 1 for cells ≥ support, 2 for cells ≥ support/2
  const std::int32_t* cell_start = nullptr;  // first particle of each cell
  const std::int32_t* cell_end = nullptr;    // one past the last
  // 1 where a cell holds fluid; null: not known (every cell may). Lets wall particles with no
  // fluid in their stencil skip the neighbour loop (most of a base plate, far from the paste).
  const std::uint8_t* cell_has_fluid = nullptr;
  // 1 where a cell's stencil holds fluid (cell_has_fluid spread over the stencil once per sort,
  // stencil_fluid_kernel); null: fluid_in_stencil scans the stencil's flags itself. A wall far
  // from the paste asked that in every pass, 125 flags each with cells of h.
  const std::uint8_t* stencil_has_fluid = nullptr;
  // A neighbour list holding every pair within the support at the current positions, and with
  // a skin a few more (build_neighbour_list below); null: scan the cells. Entry k of particle i
  // sits at list[i·particle_stride + k·entry_stride]: neighbour-major on the GPU (entry_stride =
  // particle count, so a warp's consecutive particles read one cache line per entry),
  // particle-major on the CPU (a core writes and reads its particle's entries in one run of
  // memory). Why: a pass's cost is the scan over 3–4× as many candidates as pairs
  // (docs/performance.md, "What each optimisation gave"), and one scan per list then serves every
  // pass of the step, or of several steps with a skin.
  const std::int32_t* list = nullptr;
  const std::int32_t* list_count = nullptr;
  long list_particle_stride = 0, list_entry_stride = 0;

  CONCAL_HD int cell_coordinate(Real value, int axis) const {
    int c = static_cast<int>((value - origin[axis]) / cell_size[axis]);
    if (c < 0) c = 0;
    if (c >= cells[axis]) c = cells[axis] - 1;
    return c;
  }
  CONCAL_HD int cell_index(int cx, int cy, int cz) const {
    return (cz * cells[1] + cy) * cells[0] + cx;
  }
  CONCAL_HD_INLINE Real minimum_image(Real d, int axis) const {
    if (!periodic[axis]) return d;
    const Real half = Real(0.5) * length[axis];
    if (d > half) return d - length[axis];
    if (d < -half) return d + length[axis];
    return d;
  }

  // The stencil's cell offsets along each axis: ±reach, or 0 along a one-cell (2-D) axis.
  CONCAL_HD void stencil_offsets(int lo[3], int hi[3]) const {
    for (int a = 0; a < 3; ++a) {
      lo[a] = cells[a] == 1 ? 0 : -reach;
      hi[a] = cells[a] == 1 ? 0 : reach;
    }
  }
  // Cell coordinate n along axis a, wrapped on a periodic axis; false when it lies outside a
  // bounded one.
  CONCAL_HD bool wrap_cell(int& n, int a) const {
    if (n >= 0 && n < cells[a]) return true;
    if (!periodic[a]) return false;
    n = (n + cells[a]) % cells[a];
    return true;
  }

  // Whether any cell of particle i's stencil holds fluid (a superset of "fluid within the
  // support", so a particle for which this is false has no fluid neighbour).
  CONCAL_HD bool fluid_in_stencil(const ParticleView<Real>& p, int i) const {
    if (!cell_has_fluid) return true;
    const int c[3] = {cell_coordinate(p.x[i], 0), cell_coordinate(p.y[i], 1),
                      cell_coordinate(p.z[i], 2)};
    if (stencil_has_fluid) return stencil_has_fluid[cell_index(c[0], c[1], c[2])] != 0;
    return fluid_in_cell_stencil(c);
  }
  // Whether any cell of cell c's stencil holds fluid.
  CONCAL_HD bool fluid_in_cell_stencil(const int c[3]) const {
    int lo[3], hi[3];
    stencil_offsets(lo, hi);
    for (int oz = lo[2]; oz <= hi[2]; ++oz) {
      for (int oy = lo[1]; oy <= hi[1]; ++oy) {
        for (int ox = lo[0]; ox <= hi[0]; ++ox) {
          int n[3] = {c[0] + ox, c[1] + oy, c[2] + oz};
          const bool inside = wrap_cell(n[0], 0) && wrap_cell(n[1], 1) && wrap_cell(n[2], 2);
          if (inside && cell_has_fluid[cell_index(n[0], n[1], n[2])]) return true;
        }
      }
    }
    return false;
  }

  // Distance from coordinate v to the interval of cell n (unwrapped) along axis a; 0 inside it.
  CONCAL_HD Real distance_to_cell(Real v, int n, int a) const {
    const Real lo = origin[a] + static_cast<Real>(n) * cell_size[a];
    const Real hi = lo + cell_size[a];
    return v < lo ? lo - v : (v > hi ? v - hi : Real(0));
  }
  // The (unwrapped, unclamped) cell coordinate of v along axis a.
  CONCAL_HD int cell_floor(Real v, int a) const {
    using std::floor;
    return static_cast<int>(floor((v - origin[a]) / cell_size[a]));
  }

  // scan(first, last) for every range of candidates j of particle i's stencil (sorted order)
  // that can hold a particle within `support`.
  template <class Scan>
  CONCAL_HD void for_each_candidate_range(const ParticleView<Real>& p, int i, Real support,
                                          Scan&& scan) const {
    const Real pos[3] = {p.x[i], p.y[i], p.z[i]};
    const int c[3] = {cell_coordinate(pos[0], 0), cell_coordinate(pos[1], 1),
                      cell_coordinate(pos[2], 2)};
    // Cells x0..x1 of one row are consecutive in the sorted order (x is the fastest index), so
    // their particles are one range: one loop per row instead of one per cell (same candidates,
    // same order). Empty cells have start = end = 0 and are passed over.
    auto scan_row = [&](int row, int x0, int x1) {
      int first = 0, last = 0;
      bool any = false;
      for (int cx = x0; cx <= x1; ++cx) {
        const int cell = row + cx;
        if (cell_end[cell] <= cell_start[cell]) continue;
        if (!any) first = cell_start[cell];
        last = cell_end[cell];
        any = true;
      }
      if (any) scan(first, last);
    };
    int lo[3], hi[3];
    stencil_offsets(lo, hi);
    // A row whose nearest point (in y and z) is d away holds neighbours only within
    // √(support² − d²) of x_i along x: rows out of reach are skipped and the others trimmed to
    // the cells that reach (cells of h: 84 of the 125 stencil cells on average, 0.67 of the
    // candidates; docs/performance.md). The margin keeps the trim conservative
    // under rounding (a pair at the support edge has ∇W = 0 anyway).
    const Real reach2 = support * support * Real(1.0001);
    for (int oz = lo[2]; oz <= hi[2]; ++oz) {
      const Real dz = distance_to_cell(pos[2], c[2] + oz, 2);
      for (int oy = lo[1]; oy <= hi[1]; ++oy) {
        const Real dy = distance_to_cell(pos[1], c[1] + oy, 1);
        const Real left = reach2 - dy * dy - dz * dz;
        if (left <= Real(0)) continue;
        int n[3] = {0, c[1] + oy, c[2] + oz};
        if (!wrap_cell(n[1], 1) || !wrap_cell(n[2], 2)) continue;
        const int row = cell_index(0, n[1], n[2]);
        using std::sqrt;
        const Real w = sqrt(left);
        int x_lo = cell_floor(pos[0] - w, 0), x_hi = cell_floor(pos[0] + w, 0);
        if (x_lo < c[0] + lo[0]) x_lo = c[0] + lo[0];
        if (x_hi > c[0] + hi[0]) x_hi = c[0] + hi[0];
        if (x_lo > x_hi) continue;
        // The part of the x range inside the grid is one range; a periodic x axis adds the
        // wrapped cells at the far end as a range of their own.
        scan_row(row, x_lo < 0 ? 0 : x_lo, x_hi >= cells[0] ? cells[0] - 1 : x_hi);
        if (periodic[0] && x_lo < 0) scan_row(row, cells[0] + x_lo, cells[0] - 1);
        if (periodic[0] && x_hi >= cells[0]) scan_row(row, 0, x_hi - cells[0]);
      }
    }
  }

  // x_i − x_j (minimum image) and its square.
  CONCAL_HD_INLINE Real separation(const ParticleView<Real>& p, Real xi, Real yi, Real zi, int j,
                                   Real d[3]) const {
    if (p.packed.position) {  // one 16-byte load instead of three (neighbour_data.hpp)
      const Packed4<Real> r = p.packed.position[j];
      d[0] = minimum_image(xi - r.a, 0);
      d[1] = minimum_image(yi - r.b, 1);
      d[2] = minimum_image(zi - r.c, 2);
    } else {
      d[0] = minimum_image(xi - p.x[j], 0);
      d[1] = minimum_image(yi - p.y[j], 1);
      d[2] = minimum_image(zi - p.z[j], 2);
    }
    return d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  }

  // fn(j, dx, dy, dz, r²) for every particle j ≠ i within `support` of particle i, where
  // (dx, dy, dz) = x_i − x_j (minimum image), in the sorted order of j. With several lanes
  // (lanes.hpp) each lane visits its share of the candidates; the caller combines the shares.
  template <class Fn>
  CONCAL_HD void for_each_neighbour(const ParticleView<Real>& p, int i, Real support, Fn&& fn,
                                    Lanes lanes = {}) const {
    for_each_neighbour_if(
        p, i, support, [](int) { return true; }, fn, lanes);
  }

  // for_each_neighbour over the j that accept(j) takes, asked before j's position is read: a
  // pass that wants one kind of neighbour (the no-slip walls' fluid) skips the others' loads.
  template <class Accept, class Fn>
  CONCAL_HD void for_each_neighbour_if(const ParticleView<Real>& p, int i, Real support,
                                       Accept&& accept, Fn&& fn, Lanes lanes = {}) const {
    const Real support2 = support * support;
    const Real xi = p.x[i], yi = p.y[i], zi = p.z[i];
    if (list) {
      // The list holds every pair within the support (in the scan's order when just built); with
      // a skin it holds pairs a little farther too, which this test leaves out.
      const int count = list_count[i];
      for (int k = lanes.index; k < count; k += lanes.count) {
        const int j = list[i * list_particle_stride + k * list_entry_stride];
        if (!accept(j)) continue;
        Real d[3];
        const Real r2 = separation(p, xi, yi, zi, j, d);
        if (r2 < support2) fn(j, d[0], d[1], d[2], r2);
      }
      return;
    }
    for_each_candidate_range(p, i, support, [&](int first, int last) {
      for (int j = first + lanes.index; j < last; j += lanes.count) {
        if (j == i || !accept(j)) continue;
        Real d[3];
        const Real r2 = separation(p, xi, yi, zi, j, d);
        if (r2 < support2) fn(j, d[0], d[1], d[2], r2);
      }
    });
  }

  // With a list only: fn(slot, j, r², inside) for every entry of particle i (this lane's share),
  // in for_each_neighbour's order; `slot` is the entry's index in the list, `inside` whether j is
  // within `support` (the skin's extra entries are not). Lets a pass store a per-pair value that
  // a later pass reads back by slot (stages/implicit_viscosity.hpp).
  template <class Fn>
  CONCAL_HD void for_each_list_entry(const ParticleView<Real>& p, int i, Real support, Fn&& fn,
                                     Lanes lanes = {}) const {
    const Real support2 = support * support;
    const Real xi = p.x[i], yi = p.y[i], zi = p.z[i];
    const int count = list_count[i];
    for (int k = lanes.index; k < count; k += lanes.count) {
      const long slot = i * list_particle_stride + k * list_entry_stride;
      const int j = list[slot];
      Real d[3];
      const Real r2 = separation(p, xi, yi, zi, j, d);
      fn(slot, j, r2, r2 < support2);
    }
  }
};

// Particle i's neighbours within `support`, found by the cell scan (`grid` without a list), into
// entries 0, 1, … of its column of `list` while they fit in `capacity`, in the scan's order;
// returns their count (also beyond the capacity, so the caller can grow it). Walls with no fluid
// in their stencil get none: every stage skips them before its neighbour loop. One thread per
// particle (the list is built once per several steps with a skin, so its cost is spread).
template <class Real>
CONCAL_HD int build_neighbour_list(int i, const ParticleView<Real>& p, const GridView<Real>& grid,
                                   Real support, std::int32_t* list, int capacity,
                                   long particle_stride, long entry_stride,
                                   std::int32_t* count_out) {
  int count = 0;
  if (p.is_fluid(i) || grid.fluid_in_stencil(p, i)) {
    grid.for_each_neighbour(p, i, support, [&](int j, Real, Real, Real, Real) {
      if (count < capacity) list[i * particle_stride + count * entry_stride] = j;
      ++count;
    });
  }
  count_out[i] = count;
  return count;
}

// fn(j, f, dx, dy, dz, r²) for every neighbour j of i within the kernel's support, where
// ∇_i W_ij = f·(dx, dy, dz): the loop of every stage that sums over the kernel gradient.
// for_each_gradient_if: only over the j that accept(j) takes (GridView::for_each_neighbour_if).
template <class Real, class Kernel, class Accept, class Fn>
CONCAL_HD void for_each_gradient_if(const GridView<Real>& grid, const ParticleView<Real>& p, int i,
                                    const Kernel& kernel, Accept&& accept, Fn&& fn,
                                    Lanes lanes = {}) {
  grid.for_each_neighbour_if(
      p, i, kernel.support(), accept,
      [&](int j, Real dx, Real dy, Real dz, Real r2) {
        using std::sqrt;
        fn(j, kernel.gradient_factor(sqrt(r2)), dx, dy, dz, r2);
      },
      lanes);
}
template <class Real, class Kernel, class Fn>
CONCAL_HD void for_each_gradient(const GridView<Real>& grid, const ParticleView<Real>& p, int i,
                                 const Kernel& kernel, Fn&& fn, Lanes lanes = {}) {
  for_each_gradient_if(
      grid, p, i, kernel, [](int) { return true; }, fn, lanes);
}

// The grid's shape (no cell tables yet): cells of at least support/cells_per_support (1, 2, 3)
// along each axis of [lo, hi]; a degenerate axis (2-D) is one cell. A periodic axis needs a
// stencil that does not meet itself (2·reach + 1 cells); a shorter one falls back to cells of the
// whole support, and its caller must have made it at least 3 supports long.
template <class Real>
GridView<Real> make_grid_shape(const Real lo[3], const Real hi[3], const bool periodic[3],
                               Real support, int cells_per_support = 1) {
  GridView<Real> g{};
  g.reach = cells_per_support;
  for (int a = 0; a < 3; ++a) {
    if (periodic[a] &&
        hi[a] - lo[a] < Real(2 * cells_per_support + 1) * support / Real(cells_per_support)) {
      g.reach = 1;
    }
  }
  const Real cell = support / Real(g.reach);
  for (int a = 0; a < 3; ++a) {
    g.origin[a] = lo[a];
    g.length[a] = hi[a] - lo[a];
    g.periodic[a] = periodic[a];
    int n = g.length[a] > 0 ? static_cast<int>(g.length[a] / cell) : 1;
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
  CellGrid(const Real lo[3], const Real hi[3], const bool periodic[3], Real support,
           int cells_per_support = 1)
      : shape_(make_grid_shape(lo, hi, periodic, support, cells_per_support)) {}

  // Sorts the particles by cell (permuting every array) and fills the cell ranges.
  void build(ParticleArrays<Real>& particles);

  GridView<Real> view() const {
    GridView<Real> v = shape_;
    v.cell_start = cell_start_.data();
    v.cell_end = cell_end_.data();
    v.cell_has_fluid = cell_has_fluid_.data();
    return v;
  }

 private:
  GridView<Real> shape_{};
  std::vector<std::int32_t> cell_start_, cell_end_;
  std::vector<std::uint8_t> cell_has_fluid_;
};

}  // namespace concal::solver
