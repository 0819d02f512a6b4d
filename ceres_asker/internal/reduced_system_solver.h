// The solve of the reduced system, the second half of the native step
// solver's work: NormalEquationsSolver eliminates the points and assembles
// what the reduced system over the other blocks needs; a
// ReducedSystemSolver solves it, as Ceres' Schur solvers hand the reduced
// camera matrix to a dense or sparse Cholesky, or (ITERATIVE_SCHUR) solve it
// by conjugate gradients through an implicit Schur complement. One file per
// way:
//
// - reduced_system_cholmod.cc: the reduced matrix assembled in full and
//   factored by CHOLMOD (SPARSE_SCHUR, SPARSE_NORMAL_CHOLESKY), whose
//   symbolic analysis is done once, in the constructor;
// - reduced_system_conjugate_gradients.cc: preconditioned conjugate
//   gradients (ITERATIVE_SCHUR, CGNR) with the products S x computed by the
//   caller (NormalEquationsSolver::ApplyReduced, never forming S); only the
//   diagonal blocks are assembled, which are the preconditioner.
//
// The values array (values()) is laid out as the caller's column structure
// says (ReducedSystemStructure::colptr): the caller sums the reduced matrix
// (or its diagonal blocks) and the right-hand side into the solver's own
// arrays, so that nothing is copied between assembly and solve. Everything
// is sized in the constructor; Solve() allocates nothing.
#ifndef CERES_ASKER_INTERNAL_REDUCED_SYSTEM_SOLVER_H_
#define CERES_ASKER_INTERNAL_REDUCED_SYSTEM_SOLVER_H_

#include <memory>
#include <string>
#include <vector>

#include "ceres/types.h"
#include "ceres_asker/internal/conjugate_gradients.h"
#include "ceres_asker/internal/thread_pool.h"

namespace ceres_asker {
namespace internal {

// The block structure of the reduced system, owned by the caller (which
// must outlive the solver). Reduced block b has scalar offset offset[b] and
// size size[b]; it is parameter block param[b] (for messages). The values
// are stored by scalar column in CSC order: column k's entries are
// values[colptr[k] .. colptr[k + 1]). Block column b holds the row blocks
// block_rows[block_col_start[b] .. block_col_start[b + 1]), sorted, all
// ≤ b, each in full, so the diagonal block comes last (CHOLMOD reads only
// the upper triangle). With only diagonal blocks (the iterative path),
// block b is a dense size[b] × size[b] array at values + colptr[offset[b]].
struct ReducedSystemStructure {
  const std::vector<int>& param;
  const std::vector<int>& offset;
  const std::vector<int>& size;
  const std::vector<int>& colptr;
  const std::vector<int>& block_col_start;
  const std::vector<int>& block_rows;
  int num_scalars() const { return static_cast<int>(colptr.size()) - 1; }
  int num_values() const { return colptr.back(); }
};

class ReducedSystemSolver {
 public:
  virtual ~ReducedSystemSolver() = default;

  // Where the caller assembles the damped reduced matrix (num_values(),
  // in the structure's layout) and the right-hand side (num_scalars()).
  virtual double* values() = 0;
  virtual double* rhs() = 0;

  // Solves the assembled system; on success solution() holds the reduced
  // step (num_scalars()). False, with *message, if the matrix (or the
  // preconditioner) is not positive definite or the solve broke down.
  virtual bool Solve(std::string* message) = 0;
  virtual const double* solution() const = 0;

  // Linear-solver iterations of the last Solve(), as Ceres counts them
  // (1 for a direct solve).
  virtual int num_iterations() const = 0;
};

// A direct solver whose factorisation can be reused: Factor() factors the
// assembled matrix, SolveFactored() solves for whatever rhs() holds then
// (into solution()), as often as asked; Solve() is the two in turn. The
// SUBSET preconditioner applies its factor once per conjugate-gradient
// iteration this way.
class FactoredReducedSystem : public ReducedSystemSolver {
 public:
  virtual bool Factor(std::string* message) = 0;
  virtual bool SolveFactored(std::string* message) = 0;
  bool Solve(std::string* message) override {
    return Factor(message) && SolveFactored(message);
  }
};

// What the conjugate-gradient solver needs beyond the structure.
struct IterativeReducedSolverOptions {
  // IDENTITY, or JACOBI / SCHUR_JACOBI: the assembled diagonal blocks are
  // inverted and applied (with or without their Schur correction is the
  // assembly's business); SUBSET: apply_preconditioner, which the caller
  // has prepared before Solve().
  ceres::PreconditionerType preconditioner = ceres::SCHUR_JACOBI;
  ConjugateGradientsOptions conjugate_gradients;
  // y = S x over the reduced unknowns.
  ConjugateGradients::Product apply_reduced;
  // y = M⁻¹ x (SUBSET only).
  ConjugateGradients::Product apply_preconditioner;
  // For the inversion of the preconditioner's blocks (not owned; may be
  // null) and the number of chunks it is split into.
  ThreadPool* pool = nullptr;
  int num_threads = 1;
};

// The factory, as Ceres' LinearSolver::Create: with iterative null the
// direct CHOLMOD solver, otherwise conjugate gradients. num_threads bounds
// the threads of CHOLMOD's own OpenMP loops (the iterative solver takes its
// from *iterative). Returns null with *error if the solver cannot be set up
// (e.g. CHOLMOD's analysis failed).
std::unique_ptr<ReducedSystemSolver> CreateReducedSystemSolver(
    const ReducedSystemStructure& structure,
    const IterativeReducedSolverOptions* iterative, int num_threads,
    std::string* error);

// The two implementations (one file each), for the factory.
std::unique_ptr<FactoredReducedSystem> CreateCholmodReducedSolver(
    const ReducedSystemStructure& structure, int num_threads, std::string* error);
std::unique_ptr<ReducedSystemSolver> CreateConjugateGradientsReducedSolver(
    const ReducedSystemStructure& structure,
    const IterativeReducedSolverOptions& options);

// Whether solver is the direct one and factors the PAPᵀ it built after its
// analysis (reduced_system_cholmod.cc), not a copy CHOLMOD makes in every
// factorisation. For the tests.
bool CholmodFactorsItsOwnPermutedCopy(const ReducedSystemSolver& solver);
// Whether the direct solver's factor is supernodal. For the tests.
bool CholmodFactorIsSupernodal(const ReducedSystemSolver& solver);

// The factorisation's work per entry of L (CHOLMOD's flops / nnz(L) of the
// analysis) below which the direct reduced solve factors simplicially
// (CHOLMOD's supernodal_switch; its default is 40). Measured on pose graphs
// with added outliers, one thread, Debian 12's CHOLMOD and BLAS
// (docs/POSE_GRAPH.md, "Simplicial or supernodal"): between 40 and 75 the
// simplicial factorisation took the ASKER runs 0.63–1.02× the time, from
// 140 up 1.4–2.6×; supernodal factors of small supernodes (about 10 columns
// on those graphs) pay a BLAS call and an OpenMP region per supernode. The
// BAL files' reduced camera matrices (74–196, dense) stay supernodal.
inline constexpr double kCholmodSupernodalSwitch = 70.0;

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_REDUCED_SYSTEM_SOLVER_H_
