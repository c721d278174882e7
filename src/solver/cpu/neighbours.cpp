#include "concal/solver/neighbours.hpp"

#include "concal/solver/exec.hpp"
#include "concal/solver/stages/integration.hpp"

namespace concal::solver {

template <class Real>
void CellGrid<Real>::build(ParticleArrays<Real>& particles) {
  const int n = particles.size();
  const auto p = particles.view();
  std::vector<std::uint32_t> keys(static_cast<std::size_t>(n)), sorted(keys.size());
  std::vector<std::int32_t> order(keys.size());
  for (int i = 0; i < n; ++i) keys[i] = cell_key(i, p, shape_);
  CpuExec().sort_pairs(n, keys.data(), sorted.data(), order.data(), 32);
  particles.permute(std::vector<int>(order.begin(), order.end()));
  const int cells = shape_.cells[0] * shape_.cells[1] * shape_.cells[2];
  cell_start_.assign(static_cast<std::size_t>(cells), 0);
  cell_end_.assign(static_cast<std::size_t>(cells), 0);
  for (int k = 0; k < n; ++k) {
    cell_range_kernel(k, n, sorted.data(), cell_start_.data(), cell_end_.data(),
                      static_cast<std::uint32_t>(cells));
  }
  cell_has_fluid_.assign(static_cast<std::size_t>(cells), 0);
  for (int c = 0; c < cells; ++c) {
    cell_fluid_kernel(c, cell_start_.data(), cell_end_.data(), particles.view().kind,
                      cell_has_fluid_.data());
  }
}

template class CellGrid<double>;
template class CellGrid<float>;

}  // namespace concal::solver
