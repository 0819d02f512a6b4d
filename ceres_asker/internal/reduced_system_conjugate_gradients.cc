// The inexact reduced solve (ITERATIVE_SCHUR; CGNR when nothing is
// eliminated): preconditioned conjugate gradients (conjugate_gradients.h)
// on S x = b, with the products S x supplied by the caller, which computes
// them through the eliminated blocks from the raw Jacobians
// (normal_equations_implicit_product.cc) as Ceres' ImplicitSchurComplement
// does. Only the diagonal blocks of S are assembled: inverted in place they
// are the preconditioner (SCHUR_JACOBI with their Schur correction, JACOBI
// without; which one is the assembly's business). SUBSET's preconditioner
// is the caller's (normal_equations_subset.cc).
#include <algorithm>
#include <sstream>
#include <vector>

#include "ceres_asker/internal/dense_block_inverse.h"
#include "ceres_asker/internal/reduced_system_solver.h"

namespace ceres_asker {
namespace internal {
namespace {

class ConjugateGradientsReducedSolver : public ReducedSystemSolver {
 public:
  ConjugateGradientsReducedSolver(const ReducedSystemStructure& structure,
                                  const IterativeReducedSolverOptions& options)
      : structure_(structure),
        options_(options),
        values_(structure.num_values(), 0.0),
        rhs_(structure.num_scalars(), 0.0),
        solution_(structure.num_scalars(), 0.0),
        cg_(structure.num_scalars()),
        apply_preconditioner_([this](const double* x, double* y) {
          ApplyPreconditioner(x, y);
        }) {
    int max_size = 0;
    for (int n : structure.size) max_size = std::max(max_size, n);
    const int chunks = std::max(1, options.num_threads);
    failed_block_.assign(chunks, -1);
    inverse_work_.resize(chunks);
    for (auto& work : inverse_work_) {
      work.assign(static_cast<size_t>(max_size) * max_size, 0.0);
    }
  }

  double* values() override { return values_.data(); }
  double* rhs() override { return rhs_.data(); }
  bool Solve(std::string* message) override;
  const double* solution() const override { return solution_.data(); }
  int num_iterations() const override { return num_iterations_; }

 private:
  // The damped diagonal blocks (full and symmetric) are inverted in place:
  // they are the preconditioner's blocks from here on. False, with
  // *message, if one is not positive definite.
  bool InvertDiagonalBlocks(std::string* message);
  // y = M⁻¹ x with the inverted diagonal blocks.
  void ApplyPreconditioner(const double* x, double* y) const;

  const ReducedSystemStructure structure_;
  const IterativeReducedSolverOptions options_;
  std::vector<double> values_, rhs_, solution_;
  ConjugateGradients cg_;
  const ConjugateGradients::Product apply_preconditioner_;
  const ConjugateGradients::Product no_preconditioner_;
  // Per chunk of the inversion: the first block that failed (−1: none),
  // and the inversion's work area.
  std::vector<int> failed_block_;
  std::vector<std::vector<double>> inverse_work_;
  int num_iterations_ = 0;
};

bool ConjugateGradientsReducedSolver::InvertDiagonalBlocks(
    std::string* message) {
  const int num_blocks = static_cast<int>(structure_.size.size());
  std::fill(failed_block_.begin(), failed_block_.end(), -1);
  ParallelFor(options_.pool, num_blocks, [&](int c, int b) {
    double* block = values_.data() + structure_.colptr[structure_.offset[b]];
    if (failed_block_[c] < 0 &&
        !InvertPositiveDefinite<0>(block, structure_.size[b],
                                   inverse_work_[c].data())) {
      failed_block_[c] = b;
    }
  });
  int failed = -1;
  for (int block : failed_block_) {
    if (failed < 0) failed = block;
  }
  if (failed < 0) return true;
  if (message != nullptr) {
    std::ostringstream out;
    out << "the preconditioner's block of parameter block "
        << structure_.param[failed] << " is not positive definite";
    *message = out.str();
  }
  return false;
}

bool ConjugateGradientsReducedSolver::Solve(std::string* message) {
  const bool subset = options_.preconditioner == ceres::SUBSET;
  const bool block_diagonal = !subset && options_.preconditioner != ceres::IDENTITY;
  if (block_diagonal && !InvertDiagonalBlocks(message)) {
    num_iterations_ = 0;
    return false;
  }
  const ConjugateGradientsTermination termination = cg_.Solve(
      options_.conjugate_gradients, options_.apply_reduced,
      subset ? options_.apply_preconditioner
             : (block_diagonal ? apply_preconditioner_ : no_preconditioner_),
      rhs_.data(), solution_.data());
  num_iterations_ = cg_.num_iterations();
  if (termination == ConjugateGradientsTermination::kFailure) {
    if (message != nullptr) *message = cg_.message();
    return false;
  }
  return true;
}

void ConjugateGradientsReducedSolver::ApplyPreconditioner(const double* x,
                                                          double* y) const {
  const int num_blocks = static_cast<int>(structure_.size.size());
  for (int b = 0; b < num_blocks; ++b) {
    const int n = structure_.size[b];
    const int offset = structure_.offset[b];
    const double* m = values_.data() + structure_.colptr[offset];
    const double* xb = x + offset;
    double* yb = y + offset;
    for (int r = 0; r < n; ++r) {
      double sum = 0.0;
      for (int c = 0; c < n; ++c) sum += m[r * n + c] * xb[c];
      yb[r] = sum;
    }
  }
}

}  // namespace

std::unique_ptr<ReducedSystemSolver> CreateConjugateGradientsReducedSolver(
    const ReducedSystemStructure& structure,
    const IterativeReducedSolverOptions& options) {
  return std::make_unique<ConjugateGradientsReducedSolver>(structure, options);
}

}  // namespace internal
}  // namespace ceres_asker
