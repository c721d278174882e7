// Wendland C2 smoothing kernel, 2-D and 3-D (seed Eq. 6, normalised as docs/references.md says):
//   W(r, h) = α_D (1 − q/2)⁴ (2q + 1),  q = r/h ∈ [0, 2],  α_D = 7/(4πh²) (2-D), 21/(16πh³) (3-D).
// The paper prints (2 − q)⁴(1 + 2q) with the same α_D, which integrates to 16, not 1.
#pragma once

#include "concal/analytic/hd.hpp"

namespace concal::solver {

// The constants 1/h and −5α/h² are computed once at make(), so a pair's kernel costs
// multiplications only: r/h and the division by h² were two IEEE divisions per pair on the GPU,
// each a Newton sequence with a slow-path branch.
template <class Real>
struct WendlandC2 {
  Real h;                     // smoothing length [m]
  Real alpha;                 // α_D [1/m^dim]
  Real inv_h;                 // 1/h [1/m]
  Real gradient_coefficient;  // −5 α / h² [1/m^(dim+2)]

  CONCAL_HD static WendlandC2 make(int dimension, Real smoothing_length) {
    const Real pi = Real(3.14159265358979323846);
    const Real a =
        dimension == 2
            ? Real(7) / (Real(4) * pi * smoothing_length * smoothing_length)
            : Real(21) / (Real(16) * pi * smoothing_length * smoothing_length * smoothing_length);
    return {smoothing_length, a, Real(1) / smoothing_length,
            Real(-5) * a / (smoothing_length * smoothing_length)};
  }

  CONCAL_HD Real support() const { return Real(2) * h; }

  CONCAL_HD Real value(Real r) const {
    const Real q = r * inv_h;
    if (q >= Real(2)) return Real(0);
    const Real s = Real(1) - Real(0.5) * q;
    const Real s2 = s * s;
    return alpha * s2 * s2 * (Real(2) * q + Real(1));
  }

  // F(r) with ∇_a W_ab = F(r)·(x_a − x_b): dW/dr / r = −5 α q (1 − q/2)³ / h² (finite at r = 0).
  CONCAL_HD Real gradient_factor(Real r) const {
    const Real q = r * inv_h;
    if (q >= Real(2)) return Real(0);
    const Real s = Real(1) - Real(0.5) * q;
    return gradient_coefficient * s * s * s;
  }
};

}  // namespace concal::solver
