// The damped normal equations of the per-block linear model (step_solver.h),
// solved without a second copy of the problem: straight from the
// ProblemData's residuals and Jacobians.
//
// With Ã_i = α_i (I − β_i r_i r_iᵀ/‖r_i‖²) J_i P_i (P the Plus-Jacobian of
// manifold blocks) and ẽ_i = ε_i r_i, the step δ solves
//
//   (Σ_i Ã_iᵀ Ã_i + D) δ = −Σ_i Ã_iᵀ ẽ_i,   D_kk = max(λ, η (Σ_i Ã_iᵀ Ã_i)_kk),
//
// which is the system Ceres' Levenberg–Marquardt solves for the same model
// with the StepSolver's damping settings. An independent set of parameter
// blocks (no residual block touches two of them: the points, in bundle
// adjustment) is eliminated in closed form, one small dense block at a
// time, as Ceres' Schur solvers do; the reduced system over the other
// blocks is solved by a ReducedSystemSolver (reduced_system_solver.h):
// factored by CHOLMOD, whose symbolic analysis is done once.
//
// With IterativeOptions the reduced system is not formed: preconditioned
// conjugate gradients solve it with products through the eliminated blocks,
// S x = (Ãᵀ_F Ã_F + D_F) x − Ãᵀ_F Ã_E (Ãᵀ_E Ã_E + D_E)⁻¹ Ãᵀ_E Ã_F x,
// recomputed from the raw Jacobians each time as Ceres' implicit Schur
// complement does (ITERATIVE_SCHUR), or, with nothing eliminated, on the
// whole system (CGNR). The rows that touch no eliminated block (every row
// in CGNR) are the exception: their Ã is kept from the step's assembly, one
// copy of their part of J in the tangent space, so that a product is two
// small dense ones per row. Only the diagonal blocks of the reduced matrix
// are accumulated: with the Schur correction they are the SCHUR_JACOBI
// preconditioner, without it JACOBI's; SUBSET factors the normal matrix of
// the rows it names (normal_equations_subset.cc).
//
// Files, one idea each: normal_equations_structure.cc (the elimination
// ordering, the reduced pattern, the sizing), normal_equations_solver.cc
// (a step: model, elimination, assembly, back-substitution),
// normal_equations_implicit_product.cc (S x for conjugate gradients);
// normal_equations_subset.cc (the SUBSET preconditioner);
// reduced_system_cholmod.cc and reduced_system_conjugate_gradients.cc (the
// two ReducedSystemSolvers).
//
// Everything is sized in the constructor; Solve() allocates nothing. The
// per-block work runs in parallel with one accumulator of the reduced
// system per thread, summed in a fixed order, so that the bits do not
// depend on thread timing.
#ifndef CERES_ASKER_INTERNAL_NORMAL_EQUATIONS_SOLVER_H_
#define CERES_ASKER_INTERNAL_NORMAL_EQUATIONS_SOLVER_H_

#include <memory>
#include <string>
#include <vector>

#include "ceres/ordered_groups.h"
#include "ceres/types.h"
#include "ceres_asker/internal/block_model.h"
#include "ceres_asker/internal/problem_data.h"
#include "ceres_asker/internal/reduced_system_solver.h"

namespace ceres_asker {
namespace internal {

class NormalEquationsSolver {
 public:
  // The inexact step (see above), with the meaning of the same fields of
  // ceres::Solver::Options. preconditioner: IDENTITY, JACOBI or
  // SCHUR_JACOBI (with nothing eliminated the last two are the same), or,
  // with nothing eliminated (CGNR), SUBSET: the damped normal matrix of the
  // residual blocks subset_rows alone, Σ_{i∈subset} Ã_iᵀ Ã_i + D, factored
  // by CHOLMOD once per step (normal_equations_subset.cc), as Ceres' CGNR
  // uses residual_blocks_for_subset_preconditioner.
  struct IterativeOptions {
    ceres::PreconditionerType preconditioner = ceres::SCHUR_JACOBI;
    // SUBSET's residual blocks (ProblemData indices); the others ignore it.
    std::vector<int> subset_rows;
    double eta = 1e-1;
    int min_num_iterations = 0;
    int max_num_iterations = 500;
    // Off (< 0) in Ceres' Levenberg–Marquardt step; the tests use it to
    // solve to round-off.
    double r_tolerance = -1.0;
    // The products use one thread per this many residual blocks (at most
    // the problem's threads): below it a fork and join, which on a loaded
    // machine can cost a scheduler time slice, costs more than it saves.
    int min_blocks_per_product_thread = 4096;
    // The products' fast path for bundle adjustment's shape (ProductRow
    // below) where it applies; false keeps the general path, which the
    // tests compare it with.
    bool product_rows = true;
  };

  // data is not owned and must outlive the solver. With eliminate, the
  // parameter blocks of the first group of `ordering` (if it is not null
  // and has at least two groups) are eliminated, or else a maximal
  // independent set chosen greedily by increasing degree, as Ceres chooses
  // its Schur ordering. Check ok() afterwards.
  // With iterative (not null; copied) the steps are solved by conjugate
  // gradients.
  NormalEquationsSolver(const ProblemData& data, bool eliminate,
                        const ceres::ParameterBlockOrdering* ordering,
                        const IterativeOptions* iterative = nullptr);
  ~NormalEquationsSolver();
  NormalEquationsSolver(const NormalEquationsSolver&) = delete;
  NormalEquationsSolver& operator=(const NormalEquationsSolver&) = delete;

  // False if the structure cannot be handled (then error() says why, e.g. the
  // ordering's first group is not an independent set).
  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }

  // Solves for the tangent step at the ProblemData's linearisation (whose
  // Jacobians must be valid) into tangent_delta (tangent_size, constant
  // blocks untouched). With a modeler, (*models)[i] is first computed for
  // every block; otherwise *models is read. *gradient_max_norm receives
  // max |Σ Ãᵀẽ|. Returns false, with *message, if a matrix to factor is not
  // positive definite.
  bool Solve(const BlockModeler* modeler, std::vector<BlockModel>* models,
             double lambda, double relative_damping_floor,
             double* tangent_delta, double* gradient_max_norm,
             std::string* message);

  // From the next Solve() on, coordinate k is damped by max(λ·d_k,
  // relative_damping_floor·c_k) instead of max(λ, …), where c_k is the
  // squared norm of column k of the model Jacobian and d_k the largest c_k
  // of this and the earlier Solve() calls (1 where the first c_k was 0):
  // Options::DampingScaling::kJacobianColumnNorms. (A first Solve() that
  // fails in the elimination does not count as the first: the next one,
  // at the same linearisation, starts the history.)
  void ScaleDampingByColumnNorms();

  int num_eliminated_blocks() const { return static_cast<int>(e_size_.size()); }
  // The size of the system CHOLMOD factors (or conjugate gradients solve).
  int reduced_size() const { return reduced_size_; }
  bool iterative() const { return iterative_; }
  // Conjugate-gradient iterations of the last Solve() (1 for a direct
  // solve, as Ceres counts them).
  int last_linear_solver_iterations() const { return last_iterations_; }
  // Whether the iterative products take the fast path (ProductRow).
  bool uses_product_rows() const { return !product_rows_.empty(); }
  // The scalar rows' fast path (ScalarRow below): on by default; the tests
  // turn it off to compare it with the general path. How many free rows
  // take it.
  void set_scalar_rows(bool on) { scalar_rows_enabled_ = on; }
  int num_scalar_rows() const { return num_scalar_rows_; }

 private:
  struct ThreadScratch;
  enum Role : char { kConstant, kEliminated, kReduced };
  // Residual, eliminated and reduced block sizes compiled into the kernels.
  enum class Kernel { kGeneral, k2x3x6, k2x3x9 };
  Kernel ChooseKernel() const;

  void BuildStructure(bool eliminate,
                      const ceres::ParameterBlockOrdering* ordering);
  void ChooseEliminated(bool eliminate,
                        const ceres::ParameterBlockOrdering* ordering,
                        std::vector<char>* eliminated);
  // Ã_i and ẽ_i of block i into the thread's scratch; returns the total
  // number of tangent columns.
  template <int kP>
  int ModelJacobian(int block, const BlockModel& model,
                    ThreadScratch* scratch) const;
  // The reduced-matrix accumulation of one residual block (its F-F pairs,
  // its F gradient and column norms); A as ModelJacobian wrote it. kP, kF
  // (and kE below): sizes known at compile time, 0 = read at run time.
  template <int kP, int kF>
  void AccumulateReduced(int block, ThreadScratch* scratch) const;
  // Accumulates E, g and the couplings of eliminated block e from its rows,
  // inverts the damped E and subtracts the block's Schur correction from
  // the thread's reduced system. False if E is not positive definite.
  template <int kP, int kE, int kF>
  bool EliminateBlock(int e, double lambda, double floor,
                      ThreadScratch* scratch);
  bool Eliminate(int e, double lambda, double floor, ThreadScratch* scratch);
  // δ_e from the reduced blocks' δ and the rows' raw Jacobians.
  void BackSubstitute(int e, double* tangent_delta, ThreadScratch* scratch) const;
  template <int kP, int kE>
  void BackSubstitute(int e, double* tangent_delta, ThreadScratch* scratch) const;
  // Where block (a, b), a ≤ b, starts in block column b.
  int PairOffset(int a, int b) const;

  // The SUBSET preconditioner (normal_equations_subset.cc): its block
  // pattern and CHOLMOD solver (in the constructor), the assembly of its
  // matrix from the subset's rows and the damping, and y = M⁻¹ x.
  void BuildSubsetStructure();
  // Adds the pairs of reduced blocks of residual block b to the sorted,
  // unique block rows of each block column (the upper triangle).
  void AddRowPairs(const ResidualBlock& b, std::vector<std::vector<int>>* column_rows) const;
  // The sorted block rows of each reduced block column (diagonal last; the
  // lists are released) into the CSR-by-column block pattern, each block's
  // row offset in its column and the scalar CSC column pointers: the layout
  // of ReducedSystemStructure.
  void CompressBlockPattern(std::vector<std::vector<int>>* column_rows,
                            std::vector<int>* col_start, std::vector<int>* rows,
                            std::vector<int>* row_offset, std::vector<int>* colptr) const;
  bool FactorSubset(std::string* message);
  void ApplySubset(const double* x, double* y);

  // The implicit product of the iterative path
  // (normal_equations_implicit_product.cc), which the conjugate-gradient
  // ReducedSystemSolver calls: y = S x over the reduced unknowns.
  void ApplyReduced(const double* x, double* y);
  template <int kP, int kE, int kF>
  void ApplyEliminated(int e, const double* x, ThreadScratch* s) const;
  // Free row k (of free_rows_): Ã_kᵀ Ã_k x from its stored Ã_k.
  void ApplyFree(int k, const double* x, ThreadScratch* s) const;
  // Stores free row k's Ã (scratch a, as ModelJacobian wrote it).
  void StoreFreeJacobian(int k, const ThreadScratch& s);
  // q += Σ_F J_F P_F x_F over block b's reduced parameter blocks, and
  // product_F += P_Fᵀ J_Fᵀ t; out = α² M² u (the block's model weight).
  template <int kF>
  void AddReducedProduct(const ResidualBlock& b, int p, const double* x,
                         double* ambient, double* q) const;
  template <int kF>
  void AddReducedTransposedProduct(const ResidualBlock& b, int p, const double* t,
                                   double* ambient, double* product) const;
  void WeighRow(int block, const double* u, int p, double* out) const;
  void WeighTwoRows(int block, const double* u, double* out) const;
  // The products' fast path, for bundle adjustment's shape (every row of an
  // eliminated block has two residuals and at most one reduced block, and
  // neither block has a manifold): per row of e_rows_, where its Jacobians
  // are and where its reduced block sits in x, fixed for the ProblemData's
  // life. Without it every row of every product walks its residual block's
  // parameter list through role_, index_ and f_offset_ to find them, and
  // that pointer chasing was a third of a step's time on the city scenes.
  // 16 bytes a row: the table is paid for by the parameter-array pointers
  // ProblemData no longer keeps per block (24 bytes a block). The
  // arithmetic is the general path's, in the same order: the bits do not
  // change.
  struct ProductRow {
    const double* je = nullptr;  // J_E (2 × 3, row-major)
    int jf_delta = 0;            // J_F (2 × f) = je + jf_delta (contiguous)
    int f_offset = -1;           // of the reduced block in x; −1: none
  };
  static_assert(sizeof(void*) != 8 || sizeof(ProductRow) == 16,
                "ProductRow is stored once per observation");
  bool UseProductRows() const;
  template <int kF>
  void ApplyEliminatedRows(int e, const double* x, ThreadScratch* s) const;
  // A free row with one residual on one reduced, manifold-free parameter
  // block (curve fitting, ceres_asker.least_squares' m components on x):
  // its model Jacobian and its share of the reduced system in one pass,
  // without the general path's walk over the block's parameter slots, with
  // the same arithmetic in the same order (the same bits). slot < 0: the
  // row takes the general path.
  struct ScalarRow {
    int slot = -1;      // of the parameter block in the residual block
    int fx = -1;        // its index among the reduced blocks
    int diagonal = -1;  // PairOffset(fx, fx), looked up once
  };
  void AccumulateScalarRow(int block, const ScalarRow& row, const BlockModel& model,
                           ThreadScratch* scratch) const;

  const ProblemData& data_;
  std::string error_;
  const std::vector<BlockModel>* models_ = nullptr;  // during Solve()

  // Per parameter block (ProblemData order).
  std::vector<Role> role_;
  std::vector<int> index_;  // among its role's blocks

  // Eliminated blocks: sizes, the residual blocks of each (CSR), the
  // distinct reduced blocks they couple (the "chunk", CSR, sorted), and
  // storage offsets of E⁻¹ (e×e) and g (e), and the offsets of the
  // couplings C_ja = Σ A_jᵀ A_a (e × f_a) within their chunk.
  std::vector<int> e_param_;
  std::vector<int> e_size_;
  std::vector<int> e_rows_start_, e_rows_;
  std::vector<int> chunk_start_, chunk_;
  std::vector<int> e_matrix_offset_, e_vector_offset_, coupling_offset_;
  std::vector<double> e_matrices_, e_vectors_;
  // Residual blocks that touch no eliminated block.
  std::vector<int> free_rows_;
  // The iterative path: every free row's model Jacobian Ã (p × columns,
  // row-major, columns in slot order), stored by the step's accumulation
  // pass so that each conjugate-gradient product is two small dense
  // products per row; without them every product re-derived Ã from J, the
  // Plus-Jacobians and the model (two thirds of a CGNR step on the pose
  // graphs). Per free row: where its Ã starts and its reduced blocks
  // (indices among them, CSR), in column order.
  std::vector<double> free_jacobians_;
  std::vector<size_t> free_jacobian_start_;
  std::vector<int> free_slot_start_, free_slot_block_;
  // Per free row, per column of its Ã: the coordinate of x it multiplies
  // (CSR; row k has FreeColumns(k) columns).
  std::vector<int> free_column_start_, free_column_index_;
  int FreeColumns(int k) const { return free_column_start_[k + 1] - free_column_start_[k]; }
  // Per free row (empty when none is scalar).
  std::vector<ScalarRow> scalar_rows_;
  int num_scalar_rows_ = 0;
  bool scalar_rows_enabled_ = true;
  // Per residual block: for each of its parameter slots the chunk slot
  // (reduced blocks of rows of an eliminated block).
  std::vector<int> slot_start_, chunk_slot_;

  // Reduced blocks: scalar offsets and sizes; the upper-triangular block
  // pattern of the reduced matrix in CSC form.
  std::vector<int> f_param_, f_offset_, f_size_;
  int reduced_size_ = 0;
  // Block column b holds row blocks block_rows_[block_col_start_[b] ..],
  // sorted, all ≤ b, each starting block_row_offset_ rows into the column.
  std::vector<int> block_col_start_, block_rows_, block_row_offset_;
  // Dense (a, b ≥ a) → row offset, when it is small; else empty.
  std::vector<int> pair_table_;
  std::vector<int> colptr_;

  // Sizes of the per-thread scratch.
  int max_residuals_ = 0, max_columns_ = 0, max_ambient_ = 0;
  int max_chunk_coupling_ = 0;
  int num_threads_ = 1;
  Kernel kernel_ = Kernel::kGeneral;

  // The iterative path: the diagonal blocks only, with or without their
  // Schur correction; the damping D_F of the reduced system (for the
  // products).
  bool iterative_ = false;
  IterativeOptions iterative_options_;
  bool diagonal_schur_correction_ = true;
  std::vector<double> damping_;
  // ScaleDampingByColumnNorms: d_k of the reduced coordinates and of the
  // eliminated blocks' (in e_vectors_' layout), and whether a Solve() has
  // set them yet.
  bool scale_damping_ = false;
  bool damping_scales_set_ = false;
  std::vector<double> reduced_damping_scale_, eliminated_damping_scale_;
  // d_k from the column's squared norm c (see ScaleDampingByColumnNorms).
  double UpdateDampingScale(double c, double* d) const {
    *d = damping_scales_set_ ? std::max(*d, c) : (c > 0.0 ? c : 1.0);
    return *d;
  }
  int max_rows_per_eliminated_ = 0;
  // Threads of the products (see IterativeOptions).
  int product_threads_ = 1;
  std::vector<ProductRow> product_rows_;  // empty: the general path
  int last_iterations_ = 0;
  // SUBSET: the subset's free rows (indices into free_rows_), the upper block pattern of their
  // normal matrix (every diagonal block included; the same layout as the
  // direct path's), and where its diagonal entries are.
  std::vector<int> subset_rows_;
  std::vector<int> subset_block_col_start_, subset_block_rows_, subset_block_row_offset_;
  std::vector<int> subset_colptr_;
  std::unique_ptr<FactoredReducedSystem> subset_solver_;
  bool subset_failed_ = false;  // a solve with the factor failed this step
  std::vector<std::unique_ptr<ThreadScratch>> scratch_;
  // Null when nothing is reduced. Declared last: its conjugate-gradient
  // version calls ApplyReduced, which reads the members above.
  std::unique_ptr<ReducedSystemSolver> reduced_solver_;
};

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_NORMAL_EQUATIONS_SOLVER_H_
