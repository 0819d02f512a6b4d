#include "ceres_asker/options.h"

#include <cmath>
#include <sstream>

#include "ceres_asker/internal/preconditioner_check.h"

namespace ceres_asker {
namespace {

// Each check names the field, its value and the violated constraint, in the
// style of ceres::Solver::Options::IsValid.
class Validator {
 public:
  explicit Validator(std::string* error) : error_(error) {}
  bool ok() const { return ok_; }

  template <typename T>
  void Check(bool condition, const char* field, T value,
             const char* constraint) {
    if (!ok_ || condition) return;
    ok_ = false;
    if (error_ != nullptr) {
      std::ostringstream out;
      out << "Options::" << field << " = " << value << ": must be "
          << constraint << ".";
      *error_ = out.str();
    }
  }

 private:
  std::string* error_;
  bool ok_ = true;
};

bool Finite(double x) { return std::isfinite(x); }

}  // namespace

const char* MethodToString(Method method) {
  switch (method) {
    case Method::kAsker: return "asker";
    case Method::kIrls: return "irls";
    case Method::kGnc: return "gnc";
    case Method::kLmMoo: return "moo";
    case Method::kMhq: return "mhq";
    case Method::kCeres: return "ceres";
  }
  return "unknown";
}

const char* DampingScalingToString(DampingScaling scaling) {
  switch (scaling) {
    case DampingScaling::kIdentity: return "identity";
    case DampingScaling::kJacobianColumnNorms: return "jacobian_column_norms";
  }
  return "unknown";
}

bool StringToDampingScaling(const std::string& name, DampingScaling* scaling) {
  for (DampingScaling s : {DampingScaling::kIdentity, DampingScaling::kJacobianColumnNorms}) {
    if (name == DampingScalingToString(s)) {
      *scaling = s;
      return true;
    }
  }
  return false;
}

const char* StepLinearSolverToString(StepLinearSolver type) {
  switch (type) {
    case StepLinearSolver::kNative: return "native";
    case StepLinearSolver::kCeres: return "ceres";
  }
  return "unknown";
}

bool StringToMethod(const std::string& name, Method* method) {
  if (name == "asker") *method = Method::kAsker;
  else if (name == "irls") *method = Method::kIrls;
  else if (name == "gnc") *method = Method::kGnc;
  else if (name == "moo" || name == "lm_moo") *method = Method::kLmMoo;
  else if (name == "mhq") *method = Method::kMhq;
  else if (name == "ceres") *method = Method::kCeres;
  else return false;
  return true;
}

// solver_options keeps Ceres' own defaults: the inner solves use whatever
// a plain ceres::Solve on the same problem would.
Options::Options() = default;

Options Options::Paper() {
  Options options;
  options.initial_lambda = 0.5;
  options.final_lambda_decrease = options.lambda_decrease;
  options.half_h_in_step = false;
  options.final_irls_iterations = 0;
  options.final_scale_halvings = 0;
  options.graduation_stationary_tolerance = 0.0;
  options.initial_weight_floor = 0.0;
  options.final_phase_from_best_iterate = false;
  return options;
}

Options Options::Reference() {
  // The paper's switches, with the two conventions where the authors' code
  // differs from its text.
  Options options = Paper();
  options.initial_lambda = 0.1;
  options.half_h_in_step = true;
  return options;
}

bool Options::IsValid(std::string* error) const {
  Validator v(error);
  v.Check(max_num_iterations >= 0, "max_num_iterations", max_num_iterations,
          ">= 0");
  v.Check(max_solver_time_in_seconds >= 0.0, "max_solver_time_in_seconds",
          max_solver_time_in_seconds, ">= 0");
  v.Check(Finite(initial_scale) && initial_scale >= 0.0, "initial_scale",
          initial_scale, "finite and >= 0");
  v.Check(Finite(initial_weight_floor) && initial_weight_floor >= 0.0 &&
              initial_weight_floor < 1.0,
          "initial_weight_floor", initial_weight_floor, "in [0, 1)");
  v.Check(Finite(mu_f) && mu_f > 0.0, "mu_f", mu_f, "finite and > 0");
  v.Check(Finite(mu_h) && mu_h > 0.0, "mu_h", mu_h, "finite and > 0");
  v.Check(Finite(filter_margin) && filter_margin >= 0.0 && filter_margin < 1.0,
          "filter_margin", filter_margin, "in [0, 1)");
  v.Check(Finite(initial_lambda) && initial_lambda > 0.0, "initial_lambda",
          initial_lambda, "finite and > 0");
  v.Check(Finite(min_lambda) && min_lambda > 0.0 && min_lambda <= initial_lambda,
          "min_lambda", min_lambda, "> 0 and <= initial_lambda");
  v.Check(Finite(lambda_decrease) && lambda_decrease >= 1.0, "lambda_decrease",
          lambda_decrease, ">= 1");
  v.Check(Finite(lambda_increase) && lambda_increase > 1.0, "lambda_increase",
          lambda_increase, "> 1");
  v.Check(Finite(final_lambda_decrease) && final_lambda_decrease >= 1.0,
          "final_lambda_decrease", final_lambda_decrease, ">= 1");
  v.Check(Finite(initial_lambda_h) && initial_lambda_h >= 0.0,
          "initial_lambda_h", initial_lambda_h, "finite and >= 0");
  v.Check(Finite(lambda_h_decrease) && lambda_h_decrease > 0.0 &&
              lambda_h_decrease <= 1.0,
          "lambda_h_decrease", lambda_h_decrease, "in (0, 1]");
  v.Check(final_irls_iterations >= 0, "final_irls_iterations",
          final_irls_iterations, ">= 0");
  v.Check(final_scale_halvings >= 0, "final_scale_halvings", final_scale_halvings, ">= 0");
  v.Check(restoration_grid_size >= 2, "restoration_grid_size",
          restoration_grid_size, ">= 2");
  v.Check(Finite(restoration_max_gamma) && restoration_max_gamma > 0.0 &&
              restoration_max_gamma <= 1.0,
          "restoration_max_gamma", restoration_max_gamma, "in (0, 1]");
  v.Check(Finite(constraint_tolerance) && constraint_tolerance >= 0.0,
          "constraint_tolerance", constraint_tolerance, "finite and >= 0");
  v.Check(Finite(function_tolerance) && function_tolerance >= 0.0,
          "function_tolerance", function_tolerance, "finite and >= 0");
  v.Check(Finite(graduation_stationary_tolerance) &&
              graduation_stationary_tolerance >= 0.0,
          "graduation_stationary_tolerance", graduation_stationary_tolerance,
          "finite and >= 0");
  v.Check(max_relative_block_step >= 0.0, "max_relative_block_step",
          max_relative_block_step, ">= 0 (0 disables the guard)");
  v.Check(Finite(relative_damping_floor) && relative_damping_floor >= 0.0 &&
              relative_damping_floor < 1.0,
          "relative_damping_floor", relative_damping_floor, "in [0, 1)");
  v.Check(max_linear_solver_failures >= 0, "max_linear_solver_failures",
          max_linear_solver_failures, ">= 0");
  v.Check(Finite(irls_initial_lambda) && irls_initial_lambda > 0.0,
          "irls_initial_lambda", irls_initial_lambda, "finite and > 0");
  v.Check(Finite(irls_min_lambda) && irls_min_lambda > 0.0 &&
              irls_min_lambda <= irls_initial_lambda,
          "irls_min_lambda", irls_min_lambda,
          "> 0 and <= irls_initial_lambda");
  v.Check(gnc_levels >= 1 && gnc_levels <= 30, "gnc_levels", gnc_levels,
          "in [1, 30]");
  v.Check(Finite(moo_cosine_threshold) && moo_cosine_threshold >= -1.0 &&
              moo_cosine_threshold <= 1.0,
          "moo_cosine_threshold", moo_cosine_threshold, "in [-1, 1]");
  for (size_t k = 0; k < callbacks.size(); ++k) {
    v.Check(callbacks[k] != nullptr, "callbacks", "[null entry]", "non-null");
  }
  if (damping_scaling == DampingScaling::kJacobianColumnNorms) {
    // Ceres' linear solvers damp by their own rule (Method::kCeres: its
    // Levenberg–Marquardt's diag(JᵀJ); the shadow problem: this one's λ).
    v.Check(method != Method::kCeres, "damping_scaling",
            DampingScalingToString(damping_scaling),
            "kIdentity with Method::kCeres (Ceres damps by its own rule: "
            "solver_options.jacobi_scaling)");
    v.Check(step_linear_solver == StepLinearSolver::kNative, "damping_scaling",
            DampingScalingToString(damping_scaling),
            "kIdentity unless step_linear_solver = kNative");
    v.Check(method != Method::kAsker ||
                scale_handling == ScaleHandling::kEliminated,
            "damping_scaling", DampingScalingToString(damping_scaling),
            "kIdentity with ScaleHandling::kExplicitBlocks (whose steps Ceres solves)");
  }
  if (!v.ok()) return false;
  std::string ceres_error;
  if (!solver_options.IsValid(&ceres_error)) {
    if (error != nullptr) {
      *error = "Options::solver_options is invalid: " + ceres_error;
    }
    return false;
  }
  std::string mismatch;
  if (!internal::PreconditionerFitsLinearSolver(solver_options.linear_solver_type,
                                                solver_options.preconditioner_type,
                                                /*subset_allowed=*/true, &mismatch)) {
    if (error != nullptr) {
      *error = "Options::solver_options is invalid: preconditioner_type " + mismatch;
    }
    return false;
  }
  return true;
}

}  // namespace ceres_asker
