#include "ceres_asker/internal/conjugate_gradients.h"

#include <cmath>
#include <sstream>

namespace ceres_asker {
namespace internal {
namespace {

bool ZeroOrNotFinite(double x) { return x == 0.0 || !std::isfinite(x); }

}  // namespace

ConjugateGradients::ConjugateGradients(int size)
    : r_(size), z_(size), p_(size), q_(size) {}

ConjugateGradientsTermination ConjugateGradients::Solve(
    const ConjugateGradientsOptions& options, const Product& apply_a,
    const Product& apply_preconditioner, const double* b_data, double* x_data) {
  const int n = size();
  Eigen::Map<const Eigen::VectorXd> b(b_data, n);
  Eigen::Map<Eigen::VectorXd> x(x_data, n);
  x.setZero();
  num_iterations_ = 0;
  message_.clear();
  const double norm_b = b.norm();
  if (norm_b == 0.0) return ConjugateGradientsTermination::kConverged;
  const double tol_r = options.r_tolerance * norm_b;

  r_ = b;  // b − A·0
  if (options.min_num_iterations == 0 && r_.norm() <= tol_r) {
    return ConjugateGradientsTermination::kConverged;
  }
  double rho = 1.0;
  double q0 = -x.dot(b + r_);  // Q(0) = 0
  auto fail = [&](const char* what, double value) {
    std::ostringstream out;
    out << "conjugate gradients broke down at iteration " << num_iterations_
        << ": " << what << " = " << value;
    message_ = out.str();
    return ConjugateGradientsTermination::kFailure;
  };
  for (num_iterations_ = 1;; ++num_iterations_) {
    if (apply_preconditioner) {
      apply_preconditioner(r_.data(), z_.data());
    } else {
      z_ = r_;
    }
    const double last_rho = rho;
    rho = r_.dot(z_);
    if (ZeroOrNotFinite(rho)) return fail("r'z", rho);
    if (num_iterations_ == 1) {
      p_ = z_;
    } else {
      const double beta = rho / last_rho;
      if (ZeroOrNotFinite(beta)) return fail("beta", beta);
      p_ = z_ + beta * p_;
    }
    apply_a(p_.data(), q_.data());
    const double pq = p_.dot(q_);
    if (!(pq > 0.0) || std::isinf(pq)) return fail("p'Ap", pq);
    const double alpha = rho / pq;
    if (!std::isfinite(alpha)) return fail("alpha", alpha);
    x += alpha * p_;
    if (options.residual_reset_period > 0 &&
        num_iterations_ % options.residual_reset_period == 0) {
      apply_a(x.data(), q_.data());
      r_ = b - q_;
    } else {
      r_ -= alpha * q_;
    }
    const double q1 = -x.dot(b + r_);
    const double zeta = num_iterations_ * (q1 - q0) / q1;
    if (zeta < options.q_tolerance &&
        num_iterations_ >= options.min_num_iterations) {
      return ConjugateGradientsTermination::kConverged;
    }
    q0 = q1;
    if (r_.norm() <= tol_r && num_iterations_ >= options.min_num_iterations) {
      return ConjugateGradientsTermination::kConverged;
    }
    if (num_iterations_ >= options.max_num_iterations) {
      return ConjugateGradientsTermination::kMaxIterations;
    }
  }
}

}  // namespace internal
}  // namespace ceres_asker
