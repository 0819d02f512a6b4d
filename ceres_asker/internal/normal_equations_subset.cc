// NormalEquationsSolver's SUBSET preconditioner (CGNR): M = Σ_{i∈S} Ã_iᵀ Ã_i
// + D over the residual blocks S the caller names, with the step's own
// model Jacobians Ã_i and damping D, factored by CHOLMOD once per step and
// applied as M⁻¹ in every conjugate-gradient iteration. This is what
// Ceres' CGNR does with residual_blocks_for_subset_preconditioner.
//
// Why it is worth a factorisation: in a pose graph the odometry edges form
// a spanning chain whose normal matrix is block tridiagonal and factors
// without fill, so M costs O(n) to factor and to apply, and it carries the
// chain's long-wavelength modes (the drift), which a block-diagonal
// preconditioner does not. The loop closures, outliers included, reach the
// solve only through the products with Ã, so the time per step does not
// follow the fill a sparse Cholesky of the whole graph suffers
// (docs/POSE_GRAPH.md, "Linear solver for large graphs").
//
// The pattern and CHOLMOD's symbolic analysis are built once, in the
// constructor; a step assembles, factors and solves without allocating
// (CHOLMOD's supernodal factorisation aside, see reduced_system_cholmod.cc).
#include <algorithm>
#include <vector>

#include "ceres_asker/internal/normal_equations_scratch.h"
#include "ceres_asker/internal/normal_equations_solver.h"

namespace ceres_asker {
namespace internal {
void NormalEquationsSolver::BuildSubsetStructure() {
  if (!e_size_.empty()) {
    error_ = "the SUBSET preconditioner takes CGNR (no eliminated parameter blocks)";
    return;
  }
  const std::vector<ResidualBlock>& blocks = data_.residual_blocks();
  const int num_blocks = static_cast<int>(blocks.size());
  const int num_f = static_cast<int>(f_param_.size());
  // The subset's rows that reach a reduced block, in increasing order
  // (duplicates named twice count once).
  std::vector<char> in_subset(num_blocks, 0);
  for (int i : iterative_options_.subset_rows) {
    if (i >= 0 && i < num_blocks) in_subset[i] = 1;
  }
  subset_rows_.clear();
  for (int k = 0; k < static_cast<int>(free_rows_.size()); ++k) {
    if (in_subset[free_rows_[k]]) subset_rows_.push_back(k);
  }
  std::vector<std::vector<int>> column_rows(num_f);
  for (int f = 0; f < num_f; ++f) column_rows[f].push_back(f);
  for (int k : subset_rows_) AddRowPairs(blocks[free_rows_[k]], &column_rows);
  CompressBlockPattern(&column_rows, &subset_block_col_start_, &subset_block_rows_,
                       &subset_block_row_offset_, &subset_colptr_);
  const ReducedSystemStructure structure{f_param_,       f_offset_,
                                         f_size_,        subset_colptr_,
                                         subset_block_col_start_, subset_block_rows_};
  subset_solver_ = CreateCholmodReducedSolver(structure, num_threads_, &error_);
}

bool NormalEquationsSolver::FactorSubset(std::string* message) {
  double* values = subset_solver_->values();
  std::fill(values, values + subset_colptr_[reduced_size_], 0.0);
  // One pass over the subset's rows, from the Ã the step's accumulation
  // pass stored: the odometry of a pose graph is one row per pose, a small
  // part of a step's work.
  const std::vector<ResidualBlock>& blocks = data_.residual_blocks();
  for (int k : subset_rows_) {
    const ResidualBlock& b = blocks[free_rows_[k]];
    const int columns = FreeColumns(k);
    const double* a = free_jacobians_.data() + free_jacobian_start_[k];
    const int p = b.num_residuals;
    const int first = free_slot_start_[k], last = free_slot_start_[k + 1];
    for (int x = first, row0 = 0; x < last; row0 += f_size_[free_slot_block_[x]], ++x) {
      for (int y = first, col0 = 0; y < last; col0 += f_size_[free_slot_block_[y]], ++y) {
        const int fr = free_slot_block_[x], fc = free_slot_block_[y];
        if (fr > fc) continue;  // the upper triangle: block (fr ≤ fc)
        const int offset = BlockRowOffset(subset_block_col_start_, subset_block_rows_,
                                          subset_block_row_offset_, fr, fc);
        for (int c = 0; c < f_size_[fc]; ++c) {
          double* column = values + subset_colptr_[f_offset_[fc] + c] + offset;
          for (int r = 0; r < f_size_[fr]; ++r) {
            double v = 0.0;
            for (int row = 0; row < p; ++row) {
              v += a[row * columns + row0 + r] * a[row * columns + col0 + c];
            }
            column[r] += v;
          }
        }
      }
    }
  }
  // The step's damping D on the diagonal: the diagonal block is the last
  // of its column.
  for (int b = 0; b < static_cast<int>(f_size_.size()); ++b) {
    for (int c = 0; c < f_size_[b]; ++c) {
      const int k = f_offset_[b] + c;
      values[subset_colptr_[k + 1] - f_size_[b] + c] += damping_[k];
    }
  }
  subset_failed_ = false;
  std::string error;
  if (!subset_solver_->Factor(&error)) {
    if (message != nullptr) *message = "the SUBSET preconditioner: " + error;
    return false;
  }
  return true;
}

void NormalEquationsSolver::ApplySubset(const double* x, double* y) {
  std::copy(x, x + reduced_size_, subset_solver_->rhs());
  if (!subset_solver_->SolveFactored(nullptr)) {
    // Not expected after a successful Factor(). A preconditioner that
    // changes within a run is not conjugate gradients any more, so the
    // iteration goes on with the identity only to end, and Solve() reports
    // the step as failed (subset_failed_).
    subset_failed_ = true;
    std::copy(x, x + reduced_size_, y);
    return;
  }
  const double* z = subset_solver_->solution();
  std::copy(z, z + reduced_size_, y);
}

}  // namespace internal
}  // namespace ceres_asker
