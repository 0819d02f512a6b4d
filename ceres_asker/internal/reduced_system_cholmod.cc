// The direct reduced solve (SPARSE_SCHUR, and SPARSE_NORMAL_CHOLESKY with
// nothing eliminated): the reduced matrix, assembled in full into CHOLMOD's
// own array, factored by CHOLMOD. The pattern is fixed for the problem's
// life, so its symbolic analysis (ordering, supernodes) is done once here
// and every Solve() is a numeric factorisation and two triangular solves.
//
// CHOLMOD copies a matrix it is to factor in a fill-reducing order: every
// cholmod_factorize of it allocates PAPᵀ (two transposes for a simplicial
// factor) and frees it again, page faults included (perf on a 400-pose 3-D
// graph: cholmod_transpose_sym and its faults, 14 % of the process's
// samples). So the analysis here also builds PAPᵀ itself, once,
// in the layout CHOLMOD factors without a copy (lower for a supernodal
// factor, upper for a simplicial one), with a map from its entries to the
// caller's values, and factors it in the natural order with the same
// supernodes; a Solve() then gathers the values into it (no allocation of
// ours; CHOLMOD's supernodal factorisation still allocates its own update
// workspace per call) and permutes the right-hand side and solution. The arithmetic is CHOLMOD's
// own on the same matrix, so the step is the same to the last bit
// (tests/reduced_system_cholmod_test.cc). The copy now lives as long as the
// solver: 16 bytes per stored entry (values, row index, source index),
// where CHOLMOD's own copy (12, twice for a simplicial factor) lived during
// every factorisation.
#include <algorithm>
#include <numeric>
#include <sstream>
#include <utility>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "ceres_asker/internal/reduced_system_solver.h"
#include "cholmod.h"

namespace ceres_asker {
namespace internal {
namespace {

class CholmodReducedSolver : public FactoredReducedSystem {
 public:
  CholmodReducedSolver(const ReducedSystemStructure& structure, int num_threads)
      : size_(structure.num_scalars()), num_threads_(std::max(1, num_threads)) {
    cholmod_start(&common_);
    // Failures are reported through Solve()'s message, not printed.
    common_.print = 0;
    // One fill-reducing ordering at a time, chosen by a fixed rule
    // (ConsiderNestedDissection): the analysis is done once and the
    // factorisation must not depend on a heuristic's mood.
    common_.nmethods = 1;
    common_.method[0].ordering = CHOLMOD_AMD;
    common_.postorder = 1;
    common_.supernodal_switch = kCholmodSupernodalSwitch;
  }
  ~CholmodReducedSolver() override {
    cholmod_free_dense(&work_e_, &common_);
    cholmod_free_dense(&work_y_, &common_);
    cholmod_free_dense(&solution_, &common_);
    cholmod_free_dense(&rhs_, &common_);
    cholmod_free_dense(&permuted_rhs_, &common_);
    cholmod_free_factor(&factor_, &common_);
    cholmod_free_sparse(&permuted_, &common_);
    cholmod_free_sparse(&matrix_, &common_);
    cholmod_finish(&common_);
  }
  CholmodReducedSolver(const CholmodReducedSolver&) = delete;
  CholmodReducedSolver& operator=(const CholmodReducedSolver&) = delete;

  // The pattern, its analysis, the right-hand side. False with *error.
  bool Analyse(const ReducedSystemStructure& structure, std::string* error);

  double* values() override { return static_cast<double*>(matrix_->x); }
  double* rhs() override { return static_cast<double*>(rhs_->x); }
  bool Factor(std::string* message) override;
  bool SolveFactored(std::string* message) override;
  const double* solution() const override {
    return permuted_ != nullptr ? solution_values_.data()
                                : static_cast<const double*>(solution_->x);
  }
  int num_iterations() const override { return num_iterations_; }
  bool factors_own_copy() const { return permuted_ != nullptr; }
  bool supernodal() const { return factor_ != nullptr && factor_->is_super; }

 private:
  // Replaces the AMD analysis by METIS's nested dissection where that
  // needs fewer flops and the factorisation's work is large (see the .cc).
  void ConsiderNestedDissection();
  // Builds PAPᵀ for the analysed factor_ and replaces factor_ by the
  // natural-order analysis of it. Leaves everything as it was (Solve() then
  // lets CHOLMOD permute) if that analysis does not give the same factor.
  void FactorWithoutCopy();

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
  // Whether factor_ holds a valid numeric factor of the values given to the
  // last Factor() (the caller may have assembled new ones since).
  bool factored_ = false;

  // PAPᵀ (null: CHOLMOD permutes matrix_ itself in every factorisation),
  // which of matrix_'s values its value k is (source_[k]), and the order:
  // row and column k of PAPᵀ are row and column perm_[k] of the caller's.
  cholmod_sparse* permuted_ = nullptr;
  std::vector<int> source_;
  std::vector<int> perm_;
  cholmod_dense* permuted_rhs_ = nullptr;
  std::vector<double> solution_values_;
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
  ConsiderNestedDissection();
  FactorWithoutCopy();
  return true;
}

// AMD orders the matrix, as in Ceres 2.1. Where the factorisation's work
// per entry of L is large, METIS's nested dissection is analysed too (the
// thresholds of CHOLMOD's own test for trying METIS, flops ≥ 500 nnz(L) and
// nnz(L) ≥ 5 nnz(A), applied to the AMD analysis' exact counts) and kept if
// it needs at most 0.9 of AMD's flops. Measured on
// pose graphs with added outliers (docs/POSE_GRAPH.md, "Orderings"):
// 0.62–0.97× AMD's flops; at 0.78–0.79× (sphere2500 at 10 %, M3500 at
// 30 %) the runs took 0.78× and 0.84× the time, at 0.96× and 0.97× (intel
// at 50 %, parking-garage at 10 %) 1.07× and 0.99×, hence the margin; and
// below the test (M3500 at 10 %: 0.62× the flops) 0.97×. The smaller pose graphs
// and the BAL files' reduced camera matrices stay below the test and keep
// AMD and their bits. Both orderings are deterministic. Without METIS in
// CHOLMOD the AMD analysis stays.
constexpr double kNestedDissectionGain = 0.9;

void CholmodReducedSolver::ConsiderNestedDissection() {
  const double amd_flops = common_.fl, amd_lnz = common_.lnz;
  if (!(amd_flops >= 500.0 * amd_lnz && amd_lnz >= 5.0 * common_.anz)) return;
  common_.method[0].ordering = CHOLMOD_METIS;
  cholmod_factor* metis = cholmod_analyze(matrix_, &common_);
  const bool better = metis != nullptr && common_.status == CHOLMOD_OK &&
                      common_.fl <= kNestedDissectionGain * amd_flops;
  common_.method[0].ordering = CHOLMOD_AMD;
  common_.status = CHOLMOD_OK;
  if (!better) {
    cholmod_free_factor(&metis, &common_);
    return;
  }
  cholmod_free_factor(&factor_, &common_);
  factor_ = metis;
}

void CholmodReducedSolver::FactorWithoutCopy() {
  const int n = size_;
  if (factor_->Perm == nullptr) return;
  const int* perm = static_cast<const int*>(factor_->Perm);
  std::vector<int> order(perm, perm + n);
  std::vector<int> position(n);
  for (int k = 0; k < n; ++k) position[order[k]] = k;
  // cholmod_super_numeric reads the lower triangle by columns, the
  // simplicial cholmod_rowfac the upper one: the forms CHOLMOD itself would
  // make of a permuted matrix, and the ones it factors as they are.
  const bool lower = factor_->is_super;
  const int* p = static_cast<const int*>(matrix_->p);
  const int* rows = static_cast<const int*>(matrix_->i);
  // The caller's diagonal blocks are stored in full; CHOLMOD reads their
  // upper triangle only, and so does the copy (the rest maps nowhere).
  std::vector<std::pair<int, int>> entries;  // (new column, new row)
  std::vector<int> from;                     // the caller's value index
  std::vector<int> colptr(n + 1, 0);
  for (int j = 0; j < n; ++j) {
    for (int k = p[j]; k < p[j + 1]; ++k) {
      if (rows[k] > j) continue;
      const int a = position[rows[k]];
      const int b = position[j];
      entries.push_back(lower ? std::make_pair(std::min(a, b), std::max(a, b))
                              : std::make_pair(std::max(a, b), std::min(a, b)));
      from.push_back(k);
      ++colptr[entries.back().first + 1];
    }
  }
  std::partial_sum(colptr.begin(), colptr.end(), colptr.begin());
  const int stored = static_cast<int>(entries.size());
  // Within a column, rows ascending (CHOLMOD's sorted form).
  std::vector<int> by_place(stored);
  std::iota(by_place.begin(), by_place.end(), 0);
  std::sort(by_place.begin(), by_place.end(),
            [&](int u, int v) { return entries[u] < entries[v]; });
  cholmod_sparse* permuted = cholmod_allocate_sparse(
      n, n, stored, /*sorted=*/1, /*packed=*/1, lower ? -1 : 1, CHOLMOD_REAL, &common_);
  if (permuted == nullptr) return;
  std::copy(colptr.begin(), colptr.end(), static_cast<int*>(permuted->p));
  int* new_rows = static_cast<int*>(permuted->i);
  std::vector<int> source(stored);
  for (int place = 0; place < stored; ++place) {
    new_rows[place] = entries[by_place[place]].second;
    source[place] = from[by_place[place]];
  }
  std::fill_n(static_cast<double*>(permuted->x), stored, 0.0);

  // The same elimination tree and supernodes, in the natural order: no
  // ordering and no postorder (the order is already postordered).
  const int saved_ordering = common_.method[0].ordering;
  const int saved_postorder = common_.postorder;
  common_.method[0].ordering = CHOLMOD_NATURAL;
  common_.postorder = 0;
  cholmod_factor* natural = cholmod_analyze(permuted, &common_);
  common_.method[0].ordering = saved_ordering;
  common_.postorder = saved_postorder;
  cholmod_dense* permuted_rhs = cholmod_zeros(n, 1, CHOLMOD_REAL, &common_);
  bool same = natural != nullptr && permuted_rhs != nullptr &&
              natural->ordering == CHOLMOD_NATURAL &&
              natural->is_super == factor_->is_super;
  if (same && natural->is_super) {
    same = natural->nsuper == factor_->nsuper && natural->xsize == factor_->xsize &&
           std::equal(static_cast<const int*>(factor_->super),
                      static_cast<const int*>(factor_->super) + factor_->nsuper + 1,
                      static_cast<const int*>(natural->super));
  } else if (same) {
    same = std::equal(static_cast<const int*>(factor_->ColCount),
                      static_cast<const int*>(factor_->ColCount) + n,
                      static_cast<const int*>(natural->ColCount));
  }
  if (!same) {
    cholmod_free_factor(&natural, &common_);
    cholmod_free_dense(&permuted_rhs, &common_);
    cholmod_free_sparse(&permuted, &common_);
    return;
  }
  cholmod_free_factor(&factor_, &common_);
  factor_ = natural;
  permuted_ = permuted;
  permuted_rhs_ = permuted_rhs;
  source_ = std::move(source);
  perm_ = std::move(order);
  solution_values_.assign(n, 0.0);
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

bool CholmodReducedSolver::Factor(std::string* message) {
  cholmod_common* cc = &common_;
  cholmod_sparse* matrix = matrix_;
  factored_ = false;
  if (permuted_ != nullptr) {
    const double* from = static_cast<const double*>(matrix_->x);
    double* to = static_cast<double*>(permuted_->x);
    for (size_t k = 0; k < source_.size(); ++k) to[k] = from[source_[k]];
    matrix = permuted_;
  }
  WithThreadLimit(num_threads_, [&] { cholmod_factorize(matrix, factor_, cc); });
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
  if (cc->status != CHOLMOD_OK) {
    if (message != nullptr) {
      *message = "CHOLMOD failed with status " + std::to_string(cc->status);
    }
    return false;
  }
  factored_ = true;
  return true;
}

bool CholmodReducedSolver::SolveFactored(std::string* message) {
  if (!factored_) {
    if (message != nullptr) *message = "CHOLMOD: no factorisation to solve with";
    return false;
  }
  cholmod_common* cc = &common_;
  cholmod_dense* rhs = rhs_;
  if (permuted_ != nullptr) {
    const double* b = static_cast<const double*>(rhs_->x);
    double* pb = static_cast<double*>(permuted_rhs_->x);
    for (int k = 0; k < size_; ++k) pb[k] = b[perm_[k]];
    rhs = permuted_rhs_;
  }
  if (!cholmod_solve2(CHOLMOD_A, factor_, rhs, nullptr, &solution_, nullptr,
                      &work_y_, &work_e_, cc)) {
    if (message != nullptr) {
      *message = "CHOLMOD failed with status " + std::to_string(cc->status);
    }
    return false;
  }
  if (permuted_ != nullptr) {
    const double* y = static_cast<const double*>(solution_->x);
    for (int k = 0; k < size_; ++k) solution_values_[perm_[k]] = y[k];
  }
  num_iterations_ = 1;
  return true;
}

}  // namespace

bool CholmodFactorsItsOwnPermutedCopy(const ReducedSystemSolver& solver) {
  const auto* cholmod = dynamic_cast<const CholmodReducedSolver*>(&solver);
  return cholmod != nullptr && cholmod->factors_own_copy();
}

bool CholmodFactorIsSupernodal(const ReducedSystemSolver& solver) {
  const auto* cholmod = dynamic_cast<const CholmodReducedSolver*>(&solver);
  return cholmod != nullptr && cholmod->supernodal();
}

std::unique_ptr<FactoredReducedSystem> CreateCholmodReducedSolver(
    const ReducedSystemStructure& structure, int num_threads, std::string* error) {
  auto solver = std::make_unique<CholmodReducedSolver>(structure, num_threads);
  if (!solver->Analyse(structure, error)) return nullptr;
  return solver;
}

}  // namespace internal
}  // namespace ceres_asker
