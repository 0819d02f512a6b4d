// The direct reduced solve (SPARSE_SCHUR, and SPARSE_NORMAL_CHOLESKY with
// nothing eliminated): the reduced matrix, assembled in full into CHOLMOD's
// own array, factored by CHOLMOD. The pattern is fixed for the problem's
// life, so its symbolic analysis (ordering, supernodes) is done once here
// and every Solve() is a numeric factorisation and two triangular solves.
#include <algorithm>
#include <sstream>

#include "ceres_asker/internal/reduced_system_solver.h"
#include "cholmod.h"

namespace ceres_asker {
namespace internal {
namespace {

class CholmodReducedSolver : public ReducedSystemSolver {
 public:
  explicit CholmodReducedSolver(const ReducedSystemStructure& structure)
      : size_(structure.num_scalars()) {
    cholmod_start(&common_);
    // Failures are reported through Solve()'s message, not printed.
    common_.print = 0;
    // One fill-reducing ordering, always the same: the analysis is done
    // once and the factorisation must not depend on a heuristic's mood.
    common_.nmethods = 1;
    common_.method[0].ordering = CHOLMOD_AMD;
    common_.postorder = 1;
  }
  ~CholmodReducedSolver() override {
    cholmod_free_dense(&work_e_, &common_);
    cholmod_free_dense(&work_y_, &common_);
    cholmod_free_dense(&solution_, &common_);
    cholmod_free_dense(&rhs_, &common_);
    cholmod_free_factor(&factor_, &common_);
    cholmod_free_sparse(&matrix_, &common_);
    cholmod_finish(&common_);
  }
  CholmodReducedSolver(const CholmodReducedSolver&) = delete;
  CholmodReducedSolver& operator=(const CholmodReducedSolver&) = delete;

  // The pattern, its analysis, the right-hand side. False with *error.
  bool Analyse(const ReducedSystemStructure& structure, std::string* error);

  double* values() override { return static_cast<double*>(matrix_->x); }
  double* rhs() override { return static_cast<double*>(rhs_->x); }
  bool Solve(std::string* message) override;
  const double* solution() const override {
    return static_cast<const double*>(solution_->x);
  }
  int num_iterations() const override { return num_iterations_; }

 private:
  const int size_;
  cholmod_common common_;
  cholmod_sparse* matrix_ = nullptr;
  cholmod_factor* factor_ = nullptr;
  cholmod_dense* rhs_ = nullptr;
  // Allocated by the first cholmod_solve2 and reused by the next ones.
  cholmod_dense* solution_ = nullptr;
  cholmod_dense* work_y_ = nullptr;
  cholmod_dense* work_e_ = nullptr;
  int num_iterations_ = 0;
};

bool CholmodReducedSolver::Analyse(const ReducedSystemStructure& structure,
                                   std::string* error) {
  const int nnz = structure.num_values();
  matrix_ = cholmod_allocate_sparse(size_, size_, nnz,
                                    /*sorted=*/1, /*packed=*/1,
                                    /*stype=*/1, CHOLMOD_REAL, &common_);
  if (matrix_ == nullptr) {
    *error = "CHOLMOD could not allocate the reduced matrix";
    return false;
  }
  int* p = static_cast<int*>(matrix_->p);
  int* rows = static_cast<int*>(matrix_->i);
  std::copy(structure.colptr.begin(), structure.colptr.end(), p);
  const int num_blocks = static_cast<int>(structure.size.size());
  for (int b = 0; b < num_blocks; ++b) {
    for (int c = 0; c < structure.size[b]; ++c) {
      int* out = rows + structure.colptr[structure.offset[b] + c];
      for (int k = structure.block_col_start[b];
           k < structure.block_col_start[b + 1]; ++k) {
        const int a = structure.block_rows[k];
        for (int r = 0; r < structure.size[a]; ++r) {
          *out++ = structure.offset[a] + r;
        }
      }
    }
  }
  std::fill_n(static_cast<double*>(matrix_->x), nnz, 0.0);
  factor_ = cholmod_analyze(matrix_, &common_);
  rhs_ = cholmod_zeros(size_, 1, CHOLMOD_REAL, &common_);
  if (factor_ == nullptr || rhs_ == nullptr) {
    *error = "CHOLMOD could not analyse the reduced matrix";
    return false;
  }
  return true;
}

bool CholmodReducedSolver::Solve(std::string* message) {
  cholmod_common* cc = &common_;
  cholmod_factorize(matrix_, factor_, cc);
  cholmod_factor* L = factor_;
  size_t minor = L->minor;
  if (!L->is_super && !L->is_ll && cc->status == CHOLMOD_OK) {
    // A simplicial LDLᵀ stops only at an exactly zero pivot; a matrix
    // that is not positive definite must not pass for one whose step is
    // merely inaccurate (Ceres' Cholesky solvers report it too).
    const int* p = static_cast<const int*>(L->p);
    const double* x = static_cast<const double*>(L->x);
    for (size_t j = 0; j < L->n && minor == L->n; ++j) {
      if (!(x[p[j]] > 0.0)) minor = j;
    }
  }
  if (cc->status == CHOLMOD_NOT_POSDEF || minor < L->n) {
    if (message != nullptr) {
      std::ostringstream out;
      out << "CHOLMOD: the reduced matrix (" << size_
          << " unknowns) is not positive definite at column " << minor;
      *message = out.str();
    }
    return false;
  }
  if (cc->status != CHOLMOD_OK ||
      !cholmod_solve2(CHOLMOD_A, factor_, rhs_, nullptr, &solution_, nullptr,
                      &work_y_, &work_e_, cc)) {
    if (message != nullptr) {
      *message = "CHOLMOD failed with status " + std::to_string(cc->status);
    }
    return false;
  }
  num_iterations_ = 1;
  return true;
}

}  // namespace

std::unique_ptr<ReducedSystemSolver> CreateCholmodReducedSolver(
    const ReducedSystemStructure& structure, std::string* error) {
  auto solver = std::make_unique<CholmodReducedSolver>(structure);
  if (!solver->Analyse(structure, error)) return nullptr;
  return solver;
}

}  // namespace internal
}  // namespace ceres_asker
