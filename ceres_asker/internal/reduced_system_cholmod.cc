// The direct reduced solve (SPARSE_SCHUR, and SPARSE_NORMAL_CHOLESKY with
// nothing eliminated): the reduced matrix, assembled in full into CHOLMOD's
// own array, factored by CHOLMOD. The pattern is fixed for the problem's
// life, so its symbolic analysis (ordering, supernodes) is done once here
// and every Solve() is a numeric factorisation and two triangular solves.
#include <algorithm>
#include <sstream>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "ceres_asker/internal/reduced_system_solver.h"
#include "cholmod.h"

namespace ceres_asker {
namespace internal {
namespace {

class CholmodReducedSolver : public ReducedSystemSolver {
 public:
  CholmodReducedSolver(const ReducedSystemStructure& structure, int num_threads)
      : size_(structure.num_scalars()), num_threads_(std::max(1, num_threads)) {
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
  const int num_threads_;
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

// CHOLMOD as SuiteSparse 5 builds it (Debian 12's libcholmod3) runs loops
// of its supernodal factorisation in OpenMP teams of a size fixed at its
// compile time, which OMP_NUM_THREADS does not change: with num_threads = 1
// on a 2-core machine each of those regions woke three more threads, and
// a 400-pose graph's factorisations took 1.5x as long as with one thread
// (docs/POSE_GRAPH.md, "CHOLMOD's threads"). A host teams region's
// thread_limit bounds every team started inside it, on the calling thread
// and for this call only, so the solve uses the threads it was given and the
// process's OpenMP settings are left as they are. Inside a caller's own
// parallel region (where a teams construct is not allowed) CHOLMOD's
// regions are nested ones and run as the caller's OpenMP settings say.
template <typename Call>
void WithThreadLimit(int limit, const Call& call) {
#ifdef _OPENMP
  if (omp_get_level() == 0) {
#pragma omp teams num_teams(1) thread_limit(limit)
    call();
    return;
  }
#endif
  call();
}

bool CholmodReducedSolver::Solve(std::string* message) {
  cholmod_common* cc = &common_;
  WithThreadLimit(num_threads_, [&] { cholmod_factorize(matrix_, factor_, cc); });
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
    const ReducedSystemStructure& structure, int num_threads, std::string* error) {
  auto solver = std::make_unique<CholmodReducedSolver>(structure, num_threads);
  if (!solver->Analyse(structure, error)) return nullptr;
  return solver;
}

}  // namespace internal
}  // namespace ceres_asker
