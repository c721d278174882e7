#include "concal/solver/neighbours.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace concal::solver {

template <class Real>
CellGrid<Real>::CellGrid(const Real lo[3], const Real hi[3], const bool periodic[3], Real support) {
  for (int a = 0; a < 3; ++a) {
    shape_.origin[a] = lo[a];
    shape_.length[a] = hi[a] - lo[a];
    shape_.periodic[a] = periodic[a];
    const int n =
        shape_.length[a] > 0 ? static_cast<int>(std::floor(shape_.length[a] / support)) : 1;
    shape_.cells[a] = std::max(n, 1);
    shape_.cell_size[a] =
        shape_.length[a] > 0 ? shape_.length[a] / static_cast<Real>(shape_.cells[a]) : Real(1);
  }
  const int total = shape_.cells[0] * shape_.cells[1] * shape_.cells[2];
  cell_start_.assign(static_cast<std::size_t>(total), 0);
  cell_end_.assign(static_cast<std::size_t>(total), 0);
}

template <class Real>
void CellGrid<Real>::build(ParticleArrays<Real>& particles) {
  const int n = particles.size();
  cell_of_.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    cell_of_[i] = shape_.cell_index(shape_.cell_coordinate(particles.x[i], 0),
                                    shape_.cell_coordinate(particles.y[i], 1),
                                    shape_.cell_coordinate(particles.z[i], 2));
  }
  order_.resize(static_cast<std::size_t>(n));
  std::iota(order_.begin(), order_.end(), 0);
  std::stable_sort(order_.begin(), order_.end(),
                   [&](int a, int b) { return cell_of_[a] < cell_of_[b]; });
  particles.permute(order_);
  std::fill(cell_start_.begin(), cell_start_.end(), 0);
  std::fill(cell_end_.begin(), cell_end_.end(), 0);
  for (int k = 0; k < n; ++k) {
    const int cell = cell_of_[order_[k]];
    if (k == 0 || cell != cell_of_[order_[k - 1]]) cell_start_[cell] = k;
    cell_end_[cell] = k + 1;
  }
}

template <class Real>
GridView<Real> CellGrid<Real>::view() const {
  GridView<Real> v = shape_;
  v.cell_start = cell_start_.data();
  v.cell_end = cell_end_.data();
  return v;
}

template class CellGrid<double>;
template class CellGrid<float>;

}  // namespace concal::solver
