// Preconditioned conjugate gradients for a symmetric positive definite system
// A x = b given only as products, with the termination rules of Ceres'
// conjugate gradients as its Levenberg–Marquardt strategy uses them, so
// that ceres_asker's inexact steps are as inexact as Ceres' own:
//
// - x starts at 0;
// - the quadratic-model rule of Nash's truncated Newton methods: with
//   Q(x) = xᵀA x − 2 bᵀx, stop at iteration i ≥ min_num_iterations when
//   i (Q(x_i) − Q(x_{i−1})) / Q(x_i) < q_tolerance (Ceres' LM passes
//   Solver::Options::eta here);
// - a residual rule ‖b − A x‖ ≤ r_tolerance ‖b‖, off when r_tolerance < 0
//   (LM turns it off);
// - at most max_num_iterations iterations (then the step is still used,
//   as Ceres uses a step whose solve did not converge);
// - the recursively updated residual is recomputed as b − A x every
//   residual_reset_period iterations, against drift.
//
// A breakdown (ρ = rᵀz zero or not finite, pᵀA p ≤ 0) is reported; the
// caller treats it as a failed linear solve, as Ceres does. All work
// vectors are allocated by the constructor: Solve() allocates nothing.
#ifndef CERES_ASKER_INTERNAL_CONJUGATE_GRADIENTS_H_
#define CERES_ASKER_INTERNAL_CONJUGATE_GRADIENTS_H_

#include <functional>
#include <string>

#include "Eigen/Core"

namespace ceres_asker {
namespace internal {

struct ConjugateGradientsOptions {
  int min_num_iterations = 0;
  int max_num_iterations = 500;
  double q_tolerance = 0.1;
  double r_tolerance = -1.0;
  int residual_reset_period = 10;
};

enum class ConjugateGradientsTermination {
  // One of the tolerances was met (or b = 0).
  kConverged,
  // max_num_iterations reached first; x is the last iterate.
  kMaxIterations,
  // A breakdown: the matrix or the preconditioner is not positive definite,
  // or the arithmetic overflowed. x is not a usable step.
  kFailure,
};

class ConjugateGradients {
 public:
  // y = A x and y = M⁻¹ x (the preconditioner; null for none). Each writes
  // all of y.
  using Product = std::function<void(const double* x, double* y)>;

  explicit ConjugateGradients(int size);

  // Solves into x (size()). Returns how it ended; num_iterations() and,
  // for kFailure, message() say more.
  ConjugateGradientsTermination Solve(const ConjugateGradientsOptions& options,
                                      const Product& apply_a,
                                      const Product& apply_preconditioner,
                                      const double* b, double* x);

  int size() const { return static_cast<int>(r_.size()); }
  int num_iterations() const { return num_iterations_; }
  const std::string& message() const { return message_; }

 private:
  Eigen::VectorXd r_, z_, p_, q_;
  int num_iterations_ = 0;
  std::string message_;
};

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_CONJUGATE_GRADIENTS_H_
