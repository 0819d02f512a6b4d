// What NormalEquationsSolver's passes share between its source files
// (normal_equations_structure.cc, normal_equations_solver.cc,
// normal_equations_implicit_product.cc, normal_equations_subset.cc): the
// per-thread scratch and the block-pattern lookup.
#ifndef CERES_ASKER_INTERNAL_NORMAL_EQUATIONS_SCRATCH_H_
#define CERES_ASKER_INTERNAL_NORMAL_EQUATIONS_SCRATCH_H_

#include <algorithm>
#include <cmath>
#include <vector>

#include "ceres_asker/internal/dense_block_inverse.h"
#include "ceres_asker/internal/normal_equations_solver.h"

namespace ceres_asker {
namespace internal {

// Where block row a starts in block column b of a CSR-by-column block
// pattern (a must be present): the reduced matrix's and the SUBSET
// preconditioner's.
inline int BlockRowOffset(const std::vector<int>& col_start, const std::vector<int>& rows,
                          const std::vector<int>& row_offset, int a, int b) {
  const int* first = rows.data() + col_start[b];
  const int* last = rows.data() + col_start[b + 1];
  return row_offset[std::lower_bound(first, last, a) - rows.data()];
}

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
  // The reduced system's accumulators: values (thread 0's are the
  // ReducedSystemSolver's own array, where the threads' sum lands),
  // gradient, column norms and the Schur correction of the right-hand side.
  std::vector<double> own_values;
  double* values = nullptr;
  std::vector<double> gradient, column_norms, schur_rhs;
  // The iterative path: this thread's part of S x, and the rows' J_F x of
  // the current eliminated block.
  std::vector<double> product, row_products;
  // A free row's x and Ãᵀ Ã x, gathered (2 × the widest row's columns).
  std::vector<double> gather;
  double gradient_max = 0.0;
  int failed_block = -1;
};

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_NORMAL_EQUATIONS_SCRATCH_H_
