// What NormalEquationsSolver's passes share between its two source files
// (normal_equations_solver.cc, normal_equations_iterative.cc): the
// per-thread scratch and the small dense inversion.
#ifndef CERES_ASKER_INTERNAL_NORMAL_EQUATIONS_SCRATCH_H_
#define CERES_ASKER_INTERNAL_NORMAL_EQUATIONS_SCRATCH_H_

#include <algorithm>
#include <cmath>
#include <vector>

#include "ceres_asker/internal/normal_equations_solver.h"

namespace ceres_asker {
namespace internal {

struct NormalEquationsSolver::ThreadScratch {
  // Ã of the current residual block (p × columns, row-major), ẽ, and its
  // ambient Jacobian before the Plus-Jacobian of a manifold block.
  std::vector<double> a, e, ambient;
  // Per parameter slot of the current block: first column in a (−1 if the
  // slot has no tangent columns) and width.
  std::vector<int> slot_column, slot_width;
  int columns = 0;
  // The current eliminated block's couplings C_x = Σ A_eᵀ A_x and
  // V_x = E⁻¹ C_x, and a work area for the inversion.
  std::vector<double> couplings, w, inverse;
  // The back-substitution's Σ_x A_x δ_x of one residual block.
  std::vector<double> step;
  // The reduced system's accumulators: values (null = CHOLMOD's own array,
  // for thread 0), gradient, column norms and the Schur correction of the
  // right-hand side.
  std::vector<double> own_values;
  double* values = nullptr;
  std::vector<double> gradient, column_norms, schur_rhs;
  // The iterative path: this thread's part of S x, and the rows' J_F x of
  // the current eliminated block.
  std::vector<double> product, row_products;
  double gradient_max = 0.0;
  int failed_block = -1;
};

// In-place Cholesky of the n × n row-major symmetric matrix m (the lower
// triangle receives L), then m ← m⁻¹ (full). False if not positive
// definite.
template <int kN>
inline bool InvertPositiveDefinite(double* m, int runtime_n, double* work) {
  const int n = kN > 0 ? kN : runtime_n;
  for (int j = 0; j < n; ++j) {
    double d = m[j * n + j];
    for (int k = 0; k < j; ++k) d -= m[j * n + k] * m[j * n + k];
    if (!(d > 0.0)) return false;
    const double l = std::sqrt(d);
    m[j * n + j] = l;
    for (int i = j + 1; i < n; ++i) {
      double s = m[i * n + j];
      for (int k = 0; k < j; ++k) s -= m[i * n + k] * m[j * n + k];
      m[i * n + j] = s / l;
    }
  }
  // work ← L⁻¹ (lower), then m ← L⁻ᵀ L⁻¹.
  std::fill(work, work + n * n, 0.0);
  for (int c = 0; c < n; ++c) {
    work[c * n + c] = 1.0 / m[c * n + c];
    for (int i = c + 1; i < n; ++i) {
      double s = 0.0;
      for (int k = c; k < i; ++k) s -= m[i * n + k] * work[k * n + c];
      work[i * n + c] = s / m[i * n + i];
    }
  }
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j) {
      double s = 0.0;
      for (int k = i; k < n; ++k) s += work[k * n + i] * work[k * n + j];
      m[i * n + j] = s;
      m[j * n + i] = s;
    }
  }
  return true;
}

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_NORMAL_EQUATIONS_SCRATCH_H_
