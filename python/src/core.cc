// ceres_asker._core: the compiled half of the Python package. The Python
// half (python/ceres_asker/_least_squares.py) checks the arguments, wraps
// fun / jac (args, kwargs, finite differences, sparse Jacobians) and builds
// the OptimizeResult; this file builds the ceres::Problem, runs
// ceres_asker::Solve without the GIL and returns plain arrays.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "ceres/ceres.h"
#include "ceres_asker/ceres_asker.h"
#include "interrupt.h"
#include "least_squares.h"
#include "results.h"

namespace py = pybind11;

namespace ceres_asker_python {

void RegisterBal(py::module_& m);
void RegisterColmap(py::module_& m);
void RegisterPoseGraph(py::module_& m);

namespace {

/// Component i of f(x), with x the problem's one parameter block. Made in
/// an array (ceres::CostFunction cannot be moved), then bound to its i.
class ComponentCost final : public ceres::CostFunction {
 public:
  ComponentCost() { set_num_residuals(1); }
  void Bind(SharedEvaluation* evaluation, int i, int n) {
    evaluation_ = evaluation;
    i_ = i;
    mutable_parameter_block_sizes()->assign(1, n);
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    return evaluation_->Component(parameters[0], i_, residuals,
                                  jacobians != nullptr ? jacobians[0] : nullptr);
  }

 private:
  SharedEvaluation* evaluation_ = nullptr;  // not owned
  int i_ = 0;
};

/// Component i of f(x) in the sparse form: its parameter blocks are the
/// groups of columns its row of the sparsity pattern touches. The Jacobian
/// values come from the pattern's values at the point: slots[k][c] is the
/// position of block k's column c in them (−1: not in the row, 0).
///
/// The point is read whole from z (the problem's storage of every block):
/// ceres_asker evaluates cost functions with the problem's own parameter
/// arrays, and plain ceres::Solve copies each point into them before
/// evaluating because the problem has an EvaluationCallback. That the
/// blocks passed in hold the same values is checked.
class SparseComponentCost final : public ceres::CostFunction {
 public:
  SparseComponentCost(SharedEvaluation* evaluation, int i, const double* z,
                      std::vector<int> offsets, std::vector<int> sizes,
                      std::vector<std::vector<int>> slots)
      : evaluation_(evaluation),
        i_(i),
        z_(z),
        offsets_(std::move(offsets)),
        slots_(std::move(slots)) {
    set_num_residuals(1);
    *mutable_parameter_block_sizes() = sizes;
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    for (size_t k = 0; k < offsets_.size(); ++k) {
      const double* held = z_ + offsets_[k];
      if (parameters[k] != held &&
          std::memcmp(parameters[k], held, sizeof(double) * slots_[k].size()) != 0) {
        evaluation_->Fail(
            "internal: ceres_asker.least_squares (jac_sparsity) was evaluated "
            "at a point that is not in the problem's parameter arrays");
        return false;
      }
    }
    return evaluation_->SparseComponent(
        z_, i_, residuals, jacobians != nullptr, [&](const double* values) {
          for (size_t k = 0; k < slots_.size(); ++k) {
            if (jacobians[k] == nullptr) continue;
            for (size_t c = 0; c < slots_[k].size(); ++c) {
              const int slot = slots_[k][c];
              jacobians[k][c] = slot < 0 ? 0.0 : values[slot];
            }
          }
        });
  }

 private:
  SharedEvaluation* evaluation_;  // not owned
  int i_;
  const double* z_;  // not owned
  std::vector<int> offsets_;
  std::vector<std::vector<int>> slots_;
};

/// After every iteration: stop on a pending error, on Ctrl-C (the signal
/// handler only sets a flag; PyErr_CheckSignals runs it and raises
/// KeyboardInterrupt), or when the user's callback asks to.
class PythonIterationCallback final : public ceres_asker::IterationCallback {
 public:
  PythonIterationCallback(SharedEvaluation* evaluation, py::object callback)
      : evaluation_(evaluation), callback_(std::move(callback)) {}

  ceres::CallbackReturnType operator()(
      const ceres_asker::IterationRecord& r) override {
    if (evaluation_->failed()) return ceres::SOLVER_ABORT;
    py::gil_scoped_acquire gil;
    if (std::unique_ptr<py::error_already_set> signal = PendingSignal()) {
      evaluation_->SetError(std::move(*signal));
      return ceres::SOLVER_ABORT;
    }
    if (callback_.is_none()) return ceres::SOLVER_CONTINUE;
    std::unique_ptr<py::error_already_set> error;
    const ceres::CallbackReturnType result =
        CallUserCallback(callback_, IterationInfo(r), &stopped_by_callback_, &error);
    if (error != nullptr) evaluation_->SetError(std::move(*error));
    return result;
  }
  bool stopped_by_callback() const { return stopped_by_callback_; }

 private:
  SharedEvaluation* evaluation_;
  py::object callback_;
  bool stopped_by_callback_ = false;
};

/// A Python callable as the loss, in SciPy's convention: loss(z) returns
/// the (3, k) array ρ(z), ρ'(z), ρ''(z) at the array z = (f / c)², and the
/// cost is ½ Σ c² ρ(z_i). As a VectorizedLossFunction it is called once per
/// batch: ceres_asker evaluates every component's kernel in one call
/// wherever it evaluates them all (k = m), with the GIL taken; a single
/// block's kernel (k = 1) only where the solver needs one alone. With
/// method='ceres' (Ceres calls a loss per block) BatchedBlockLosses below
/// batches it, and 'mhq' solves the liftings of all blocks in rounds of
/// one call each (half_quadratic.h). What the callable raises, or a wrong
/// shape, is kept by the shared evaluation (the solve stops, least_squares
/// re-raises it) and ρ is NaN, which the minimiser refuses.
class PythonLoss final : public ceres_asker::VectorizedLossFunction {
 public:
  PythonLoss(py::object loss, double f_scale)
      : loss_(std::move(loss)), c2_(f_scale * f_scale) {}
  // The evaluation that keeps an error; set before the solve.
  void set_evaluation(SharedEvaluation* evaluation) { evaluation_ = evaluation; }

  void EvaluateMany(int count, const double* s, double* rho) const override {
    if (count <= 0) return;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    std::fill(rho, rho + 3 * static_cast<size_t>(count), nan);
    if (evaluation_ != nullptr && evaluation_->failed()) return;
    py::gil_scoped_acquire gil;
    try {
      py::array_t<double> z(count);
      double* zp = z.mutable_data();
      for (int k = 0; k < count; ++k) zp[k] = s[k] / c2_;
      using Out = py::array_t<double, py::array::c_style | py::array::forcecast>;
      const Out out = py::cast<Out>(loss_(z));
      if (out.ndim() != 2 || out.shape(0) != 3 || out.shape(1) != count) {
        PyErr_SetString(PyExc_ValueError,
                        "The return value of `loss` callable has wrong shape: "
                        "expected (3, m) for z of shape (m,).");
        throw py::error_already_set();
      }
      const double* r = out.data();  // rows ρ, ρ', ρ''
      for (int k = 0; k < count; ++k) {
        rho[3 * k] = c2_ * r[k];
        rho[3 * k + 1] = r[count + k];
        rho[3 * k + 2] = r[2 * count + k] / c2_;
      }
    } catch (py::error_already_set& error) {
      Keep(std::move(error));
    } catch (const std::exception& e) {  // py::cast_error and the like
      PyErr_SetString(PyExc_ValueError,
                      (std::string("`loss` callable: ") + e.what()).c_str());
      Keep(py::error_already_set());
    }
  }

 private:
  // (The evaluation is set before the solve evaluates anything.)
  void Keep(py::error_already_set&& error) const {
    if (evaluation_ != nullptr) evaluation_->SetError(std::move(error));
  }
  py::object loss_;
  const double c2_;
  SharedEvaluation* evaluation_ = nullptr;
};

/// method='ceres' with a callable loss. Ceres evaluates a block's loss
/// inside that block's evaluation, one argument per call: a callable so
/// called costs a Python call per residual and evaluation (about 100x the
/// named kernel, docs/PYTHON.md). Instead each block gets a BlockLoss of
/// its own, and before every evaluation (PrepareForEvaluation) the
/// arguments Ceres is about to pass, the squared components at the point
/// (the shared evaluation's: fun is called once), are evaluated in one
/// call. A block's loss hands back its value when its argument is that
/// one, bit for bit, and calls the callable for its own otherwise.
class BatchedBlockLosses {
 public:
  class BlockLoss final : public ceres::LossFunction {
   public:
    void Evaluate(double s, double rho[3]) const override {
      const BatchedBlockLosses& b = *owner_;
      if (b.valid_ && std::memcmp(&s, &b.arguments_[i_], sizeof(double)) == 0) {
        std::copy(&b.rho_[3 * i_], &b.rho_[3 * i_] + 3, rho);
        return;
      }
      b.loss_->Evaluate(s, rho);
    }

   private:
    friend class BatchedBlockLosses;
    const BatchedBlockLosses* owner_ = nullptr;
    size_t i_ = 0;
  };

  BatchedBlockLosses(const PythonLoss* loss, int m)
      : loss_(loss), arguments_(m), rho_(3 * static_cast<size_t>(m)), blocks_(new BlockLoss[m]) {
    for (int i = 0; i < m; ++i) {
      blocks_[i].owner_ = this;
      blocks_[i].i_ = static_cast<size_t>(i);
    }
  }
  ceres::LossFunction* block_loss(int i) { return &blocks_[i]; }

  // The point Ceres evaluates next is `point` (the problem's parameter
  // arrays hold it): the components there, squared, and the loss at them.
  void Prepare(const double* point, SharedEvaluation* evaluation, bool new_point) {
    if (valid_ && !new_point) return;
    valid_ = false;
    if (!evaluation->Residuals(point, arguments_.data())) return;  // raised
    for (double& a : arguments_) a = a * a;  // as Ceres squares a 1-vector
    loss_->EvaluateMany(static_cast<int>(arguments_.size()), arguments_.data(),
                        rho_.data());
    valid_ = !evaluation->failed();
  }

 private:
  const PythonLoss* loss_;
  bool valid_ = false;
  std::vector<double> arguments_;
  std::vector<double> rho_;
  std::unique_ptr<BlockLoss[]> blocks_;
};

/// The problem's EvaluationCallback where it needs one. Its presence makes
/// ceres::Solve copy every point it evaluates into the problem's parameter
/// arrays first (SparseComponentCost reads the point from them); with
/// batched block losses it hands them the point.
class PointCallback final : public ceres::EvaluationCallback {
 public:
  void Set(const double* point, SharedEvaluation* evaluation,
           BatchedBlockLosses* batched) {
    point_ = point;
    evaluation_ = evaluation;
    batched_ = batched;
  }
  void PrepareForEvaluation(bool, bool new_point) override {
    if (batched_ != nullptr) batched_->Prepare(point_, evaluation_, new_point);
  }

 private:
  const double* point_ = nullptr;
  SharedEvaluation* evaluation_ = nullptr;
  BatchedBlockLosses* batched_ = nullptr;
};

std::unique_ptr<ceres::LossFunction> MakeLoss(const std::string& loss,
                                              double f_scale) {
  // scipy.optimize.least_squares: cost = ½ Σ c² ρ((f_i / c)²), c = f_scale.
  // Ceres' loss with parameter a is a² ρ(s / a²) for Huber, soft-L1 and
  // Cauchy (a = c); ArctanLoss(a) is a·atan(s / a) (a = c²); the smooth
  // truncated kernel with τ = c is c² ρ₁(s / c²), ρ₁ its τ = 1 form.
  const double c = f_scale;
  if (loss == "linear") return nullptr;
  if (loss == "huber") return std::make_unique<ceres::HuberLoss>(c);
  if (loss == "soft_l1") return std::make_unique<ceres::SoftLOneLoss>(c);
  if (loss == "cauchy") return std::make_unique<ceres::CauchyLoss>(c);
  if (loss == "arctan") return std::make_unique<ceres::ArctanLoss>(c * c);
  if (loss == "smooth_truncated") {
    return std::make_unique<ceres_asker::SmoothTruncatedLoss>(c);
  }
  throw py::value_error("unknown loss '" + loss + "'");
}

// The ceres_asker::Options fields settable from Python's `options` dict.
void ApplyOptions(const py::dict& extra, ceres_asker::Options* o) {
  using O = ceres_asker::Options;
  static const std::unordered_map<std::string, double O::*> doubles = {
      {"initial_scale", &O::initial_scale},
      {"initial_weight_floor", &O::initial_weight_floor},
      {"mu_f", &O::mu_f},
      {"mu_h", &O::mu_h},
      {"filter_margin", &O::filter_margin},
      {"initial_lambda", &O::initial_lambda},
      {"min_lambda", &O::min_lambda},
      {"lambda_decrease", &O::lambda_decrease},
      {"lambda_increase", &O::lambda_increase},
      {"final_lambda_decrease", &O::final_lambda_decrease},
      {"initial_lambda_h", &O::initial_lambda_h},
      {"lambda_h_decrease", &O::lambda_h_decrease},
      {"graduation_stationary_tolerance", &O::graduation_stationary_tolerance},
      {"restoration_max_gamma", &O::restoration_max_gamma},
      {"constraint_tolerance", &O::constraint_tolerance},
      {"max_relative_block_step", &O::max_relative_block_step},
      {"relative_damping_floor", &O::relative_damping_floor},
      {"irls_initial_lambda", &O::irls_initial_lambda},
      {"irls_min_lambda", &O::irls_min_lambda},
      {"moo_cosine_threshold", &O::moo_cosine_threshold},
  };
  static const std::unordered_map<std::string, int O::*> ints = {
      {"final_irls_iterations", &O::final_irls_iterations},
      {"final_scale_halvings", &O::final_scale_halvings},
      {"restoration_grid_size", &O::restoration_grid_size},
      {"max_linear_solver_failures", &O::max_linear_solver_failures},
      {"gnc_levels", &O::gnc_levels},
  };
  static const std::unordered_map<std::string, bool O::*> bools = {
      {"half_h_in_step", &O::half_h_in_step},
      {"final_phase_from_best_iterate", &O::final_phase_from_best_iterate},
  };
  for (const auto& item : extra) {
    const std::string key = py::cast<std::string>(item.first);
    const py::handle value = item.second;
    if (auto d = doubles.find(key); d != doubles.end()) {
      o->*(d->second) = py::cast<double>(value);
    } else if (auto i = ints.find(key); i != ints.end()) {
      o->*(i->second) = py::cast<int>(value);
    } else if (auto b = bools.find(key); b != bools.end()) {
      o->*(b->second) = py::cast<bool>(value);
    } else if (key == "damping_scaling") {
      const std::string name = py::cast<std::string>(value);
      if (!ceres_asker::StringToDampingScaling(name, &o->damping_scaling)) {
        throw py::value_error("options['damping_scaling'] = '" + name +
                              "': must be 'identity' or 'jacobian_column_norms'.");
      }
    } else if (key == "linear_solver_type") {
      const std::string name = py::cast<std::string>(value);
      if (!ceres::StringToLinearSolverType(name,
                                           &o->solver_options.linear_solver_type)) {
        throw py::value_error("options['linear_solver_type'] = '" + name +
                              "': not a Ceres linear solver type (e.g. "
                              "'DENSE_QR', 'DENSE_NORMAL_CHOLESKY').");
      }
    } else {
      throw py::value_error("options: unknown key '" + key +
                            "' (see help(ceres_asker.least_squares)).");
    }
  }
}

// Returns a dict; least_squares turns it into an OptimizeResult.
py::dict SolveLeastSquares(py::object fun, py::object jac,
                           py::array_t<double, py::array::c_style |
                                                   py::array::forcecast> x0,
                           py::array_t<double, py::array::c_style |
                                                   py::array::forcecast> f0,
                           py::array_t<double, py::array::c_style |
                                                   py::array::forcecast> lower,
                           py::array_t<double, py::array::c_style |
                                                   py::array::forcecast> upper,
                           py::object loss, double f_scale,
                           const std::string& method, int max_iterations,
                           double max_time, double ftol, double xtol,
                           double gtol, int verbose, int num_threads,
                           py::dict options, py::object callback,
                           py::object sparsity, py::object j0,
                           py::object limit_error) {
  const int n = static_cast<int>(x0.size());
  const int m = static_cast<int>(f0.size());
  const bool sparse = !sparsity.is_none();
  if (x0.ndim() != 1 || f0.ndim() != 1 || lower.size() != n ||
      upper.size() != n || n == 0 || m == 0) {
    throw py::value_error("_core.solve: inconsistent sizes");
  }

  ceres_asker::Options o;
  if (!ceres_asker::StringToMethod(method, &o.method)) {
    throw py::value_error("unknown method '" + method + "'");
  }
  o.max_num_iterations = max_iterations;
  o.max_solver_time_in_seconds = max_time;
  o.minimizer_progress_to_stdout = verbose >= 2;
  // Small dense problems: one parameter block, the normal equations are
  // n x n. The native step solver covers DENSE_NORMAL_CHOLESKY; plain Ceres
  // (method 'ceres') gets QR, its most accurate dense solver.
  o.solver_options.linear_solver_type = o.method == ceres_asker::Method::kCeres
                                            ? ceres::DENSE_QR
                                            : ceres::DENSE_NORMAL_CHOLESKY;
  // Large sparse problems (jac_sparsity): CHOLMOD on the normal equations.
  if (sparse) o.solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  o.solver_options.num_threads = num_threads;
  o.solver_options.logging_type = ceres::SILENT;
  if (std::isfinite(ftol)) {
    o.function_tolerance = ftol;
    o.solver_options.function_tolerance = ftol;
  }
  if (std::isfinite(xtol)) o.solver_options.parameter_tolerance = xtol;
  if (std::isfinite(gtol)) o.solver_options.gradient_tolerance = gtol;
  ApplyOptions(options, &o);
  std::string error;
  if (!o.IsValid(&error)) throw py::value_error(error);

  // x lives in the array that is returned: no copy at the end (the sparse
  // form keeps its blocks' columns together in z and copies back once).
  py::array_t<double> x(n);
  std::copy(x0.data(), x0.data() + n, x.mutable_data());
  double* xp = x.mutable_data();

  // A name, or a Python callable (SciPy's callable loss).
  PythonLoss* python_loss = nullptr;
  std::unique_ptr<ceres::LossFunction> loss_function;
  if (py::isinstance<py::str>(loss)) {
    loss_function = MakeLoss(py::cast<std::string>(loss), f_scale);
  } else {
    auto owned = std::make_unique<PythonLoss>(loss, f_scale);
    python_loss = owned.get();
    loss_function = std::move(owned);
  }
  PointCallback point_callback;
  std::unique_ptr<BatchedBlockLosses> batched_losses;
  if (python_loss != nullptr && o.method == ceres_asker::Method::kCeres) {
    batched_losses = std::make_unique<BatchedBlockLosses>(python_loss, m);
  }
  // Block i's loss.
  auto block_loss = [&](int i) {
    return batched_losses != nullptr ? batched_losses->block_loss(i) : loss_function.get();
  };
  // The dense form's m cost functions in one array, declared before the
  // problem so that they outlive it: one allocation instead of m (a
  // 2000-residual call spent a fifth of its fixed cost building and
  // freeing the problem). Its blocks are built right by construction (one
  // parameter block of size n), so Ceres' per-block safety checks are off.
  std::unique_ptr<ComponentCost[]> component_costs;
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  if (sparse || batched_losses != nullptr) {
    problem_options.evaluation_callback = &point_callback;
  }
  if (!sparse) {
    problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_options.disable_all_safety_checks = true;
  }
  ceres::Problem problem(problem_options);
  std::vector<ceres::ResidualBlockId> ids(m);
  std::unique_ptr<SharedEvaluation> evaluation_holder;
  std::vector<double> z;
  std::vector<int> permutation;
  double* zp = xp;
  const double* lo = lower.data();
  const double* hi = upper.data();
  // f and (if computed by the caller) the Jacobian at x0.
  using Values = py::array_t<double, py::array::c_style | py::array::forcecast>;
  auto seed = [&](const double* point, int jacobian_size) {
    if (j0.is_none()) {
      evaluation_holder->Seed(point, f0.data());
      return;
    }
    const Values values = py::cast<Values>(j0);
    if (values.size() != jacobian_size) {
      throw py::value_error("_core.solve: j0 has the wrong size");
    }
    evaluation_holder->Seed(point, f0.data(), values.data());
  };
  if (!sparse) {
    evaluation_holder = std::make_unique<SharedEvaluation>(fun, jac, n, m);
    evaluation_holder->set_serial(num_threads == 1);
    seed(xp, m * n);
    component_costs.reset(new ComponentCost[m]);
    for (int i = 0; i < m; ++i) {
      component_costs[i].Bind(evaluation_holder.get(), i, n);
      ids[i] = problem.AddResidualBlock(&component_costs[i], block_loss(i), xp);
    }
    for (int j = 0; j < n; ++j) {
      if (std::isfinite(lo[j])) problem.SetParameterLowerBound(xp, j, lo[j]);
      if (std::isfinite(hi[j])) problem.SetParameterUpperBound(xp, j, hi[j]);
    }
  } else {
    // The pattern (CSR, sorted columns per row), the column order of z and
    // the blocks of z: block b is z[block_start[b], block_start[b + 1]).
    using IntArray = py::array_t<int, py::array::c_style | py::array::forcecast>;
    const py::dict sp = sparsity;
    const IntArray row_ptr = py::cast<IntArray>(sp["row_ptr"]);
    const IntArray cols = py::cast<IntArray>(sp["cols"]);
    const IntArray perm = py::cast<IntArray>(sp["permutation"]);
    const IntArray starts = py::cast<IntArray>(sp["block_start"]);
    const int nnz = static_cast<int>(cols.size());
    const int num_blocks = static_cast<int>(starts.size()) - 1;
    if (row_ptr.size() != m + 1 || perm.size() != n || num_blocks < 1 ||
        starts.data()[0] != 0 || starts.data()[num_blocks] != n ||
        row_ptr.data()[0] != 0 || row_ptr.data()[m] != nnz) {
      throw py::value_error("_core.solve: inconsistent sparsity");
    }
    permutation.assign(perm.data(), perm.data() + n);
    std::vector<int> position(n, -1), block_of(n);
    for (int k = 0; k < n; ++k) {
      if (permutation[k] < 0 || permutation[k] >= n || position[permutation[k]] >= 0) {
        throw py::value_error("_core.solve: the permutation is not one");
      }
      position[permutation[k]] = k;
    }
    for (int b = 0; b < num_blocks; ++b) {
      for (int k = starts.data()[b]; k < starts.data()[b + 1]; ++k) block_of[k] = b;
    }
    z.resize(n);
    for (int k = 0; k < n; ++k) z[k] = x0.data()[permutation[k]];
    zp = z.data();
    evaluation_holder = std::make_unique<SharedEvaluation>(fun, jac, n, m,
                                                           permutation, nnz);
    evaluation_holder->set_serial(num_threads == 1);
    seed(zp, nnz);
    for (int b = 0; b < num_blocks; ++b) {
      problem.AddParameterBlock(zp + starts.data()[b],
                                starts.data()[b + 1] - starts.data()[b]);
    }
    const int* rp = row_ptr.data();
    const int* cp = cols.data();
    for (int i = 0; i < m; ++i) {
      std::vector<int> blocks;
      for (int s = rp[i]; s < rp[i + 1]; ++s) {
        if (cp[s] < 0 || cp[s] >= n) throw py::value_error("_core.solve: bad column");
        blocks.push_back(block_of[position[cp[s]]]);
      }
      if (blocks.empty()) blocks.push_back(0);  // f_i is constant
      std::sort(blocks.begin(), blocks.end());
      blocks.erase(std::unique(blocks.begin(), blocks.end()), blocks.end());
      std::vector<int> offsets, sizes;
      std::vector<std::vector<int>> slots;
      std::vector<double*> pointers;
      for (int b : blocks) {
        const int start = starts.data()[b], size = starts.data()[b + 1] - start;
        offsets.push_back(start);
        sizes.push_back(size);
        pointers.push_back(zp + start);
        std::vector<int> block_slots(size);
        for (int c = 0; c < size; ++c) {
          const int column = permutation[start + c];
          const int* found = std::lower_bound(cp + rp[i], cp + rp[i + 1], column);
          block_slots[c] = found != cp + rp[i + 1] && *found == column
                               ? static_cast<int>(found - cp)
                               : -1;
        }
        slots.push_back(std::move(block_slots));
      }
      ids[i] = problem.AddResidualBlock(
          new SparseComponentCost(evaluation_holder.get(), i, zp, offsets, sizes,
                                  std::move(slots)),
          block_loss(i), pointers);
    }
    for (int k = 0; k < n; ++k) {
      const int j = permutation[k];
      double* block = zp + starts.data()[block_of[k]];
      const int index = k - starts.data()[block_of[k]];
      if (std::isfinite(lo[j])) problem.SetParameterLowerBound(block, index, lo[j]);
      if (std::isfinite(hi[j])) problem.SetParameterUpperBound(block, index, hi[j]);
    }
  }
  SharedEvaluation& evaluation = *evaluation_holder;
  if (python_loss != nullptr) python_loss->set_evaluation(&evaluation);
  point_callback.Set(zp, &evaluation, batched_losses.get());

  PythonIterationCallback iteration_callback(&evaluation, callback);
  o.callbacks.push_back(&iteration_callback);

  ceres_asker::Summary summary;
  {
    py::gil_scoped_release release;
    ceres_asker::Solve(o, &problem, &summary);
  }

  // The residuals and weights at the returned x (the best iterate).
  std::vector<double> f(m);
  const bool have_f = evaluation.Residuals(zp, f.data());
  if (sparse) {
    for (int k = 0; k < n; ++k) xp[permutation[k]] = z[k];
  }
  const bool interrupted =
      evaluation.failed() && evaluation.error_is(PyExc_KeyboardInterrupt);
  // fun_wrapped raises limit_error instead of exceeding max_nfev: a stop
  // with the best iterate, as Ctrl-C is, not an error.
  const bool evaluation_limit = evaluation.failed() && !limit_error.is_none() &&
                                evaluation.error_is(limit_error.ptr());
  // Anything else that failed the evaluation reaches the caller.
  auto rethrow_errors = [&] {
    if (evaluation.failed() && !interrupted && !evaluation_limit) evaluation.Rethrow();
  };
  rethrow_errors();

  std::vector<double> weights(m, 1.0), scales(m, 0.0);
  // The block states come in the problem's order, which is ids' when every
  // block is robust; a map only if that does not hold.
  std::unordered_map<ceres::ResidualBlockId, int> index;
  for (size_t k = 0; k < summary.robust_blocks.size(); ++k) {
    const ceres_asker::RobustBlockState& b = summary.robust_blocks[k];
    int i = k < ids.size() && ids[k] == b.residual_block_id ? static_cast<int>(k) : -1;
    if (i < 0) {
      if (index.empty()) {
        for (int j = 0; j < m; ++j) index[ids[j]] = j;
      }
      auto it = index.find(b.residual_block_id);
      if (it == index.end()) continue;
      i = it->second;
    }
    weights[i] = b.weight;
    scales[i] = b.scale;
  }
  if (loss_function != nullptr && summary.robust_blocks.empty()) {
    // Baselines that report no block states (plain Ceres): ρ'(f_i²), a
    // callable loss in one call.
    std::vector<double> z(m), rho(3 * static_cast<size_t>(m));
    for (int i = 0; i < m; ++i) z[i] = f[i] * f[i];
    if (python_loss != nullptr) {
      python_loss->EvaluateMany(m, z.data(), rho.data());
    } else {
      for (int i = 0; i < m; ++i) loss_function->Evaluate(z[i], &rho[3 * i]);
    }
    for (int i = 0; i < m; ++i) weights[i] = std::max(0.0, rho[3 * i + 1]);
    rethrow_errors();  // (a callable loss may raise here too)
  }

  const size_t k = summary.iterations.size();
  py::dict trace = TraceDict(summary);
  trace["iteration"] = trace["iteration"].attr("astype")("int64");

  py::dict out;
  out["x"] = x;
  out["fun"] = have_f ? py::object(Copy(f)) : py::object(py::none());
  out["cost"] = summary.final_cost;
  out["initial_cost"] = summary.initial_cost;
  out["weights"] = Copy(weights);
  out["scales"] = Copy(scales);
  out["trace"] = trace;
  out["termination"] = ceres::TerminationTypeToString(summary.termination_type);
  out["message"] = summary.message;
  out["usable"] = summary.IsSolutionUsable();
  out["stopped_by_callback"] = iteration_callback.stopped_by_callback();
  out["nfev"] = evaluation.num_function_calls();
  out["njev"] = evaluation.num_jacobian_calls();
  out["nit"] = static_cast<int>(k) - 1;
  out["num_cooperative_steps"] = summary.num_cooperative_steps;
  out["num_restoration_steps"] = summary.num_restoration_steps;
  out["graduation_end_iteration"] = summary.graduation_end_iteration;
  out["final_phase_start_iteration"] = summary.final_phase_start_iteration;
  out["brief_report"] = summary.BriefReport();
  out["full_report"] = summary.FullReport();
  out["time"] = summary.total_time_in_seconds;
  // Ctrl-C: the Python side raises KeyboardInterrupt with this result.
  out["interrupted"] = interrupted;
  out["evaluation_limit"] = evaluation_limit;
  return out;
}

// ½ Σ ρ(f_i²) with the loss least_squares uses, and the weights ρ'(f_i²)
// clamped to ≥ 0: for a result whose solve could not evaluate them.
py::tuple RobustCost(
    py::array_t<double, py::array::c_style | py::array::forcecast> f,
    const std::string& loss, double f_scale) {
  std::unique_ptr<ceres::LossFunction> loss_function = MakeLoss(loss, f_scale);
  const double* fp = f.data();
  py::array_t<double> weights(f.size());
  double* w = weights.mutable_data();
  double cost = 0.0;
  for (py::ssize_t i = 0; i < f.size(); ++i) {
    double rho[3] = {fp[i] * fp[i], 1.0, 0.0};
    if (loss_function != nullptr) loss_function->Evaluate(fp[i] * fp[i], rho);
    cost += 0.5 * rho[0];
    w[i] = std::max(0.0, rho[1]);
  }
  return py::make_tuple(cost, weights);
}

}  // namespace
}  // namespace ceres_asker_python

PYBIND11_MODULE(_core, m) {
  m.doc() =
      "Compiled core of ceres_asker (ASKER, Le & Zach CVPR 2020, on Ceres). "
      "Use ceres_asker.least_squares; this module's API is private.";
  m.attr("__version__") = ceres_asker::VersionString();
  m.attr("ceres_version") = CERES_VERSION_STRING;
  m.def("solve", &ceres_asker_python::SolveLeastSquares, py::arg("fun"),
        py::arg("jac"), py::arg("x0"), py::arg("f0"), py::arg("lower"),
        py::arg("upper"), py::arg("loss"), py::arg("f_scale"),
        py::arg("method"), py::arg("max_iterations"), py::arg("max_time"),
        py::arg("ftol"), py::arg("xtol"), py::arg("gtol"), py::arg("verbose"),
        py::arg("num_threads"), py::arg("options"), py::arg("callback"),
        py::arg("sparsity") = py::none(), py::arg("j0") = py::none(),
        py::arg("limit_error") = py::none(),
        "Builds the problem (one residual block per component of fun, all "
        "sharing one cached evaluation) and runs ceres_asker::Solve without "
        "the GIL. Returns a dict of arrays. Private: use least_squares.");
  m.def("robust_cost", &ceres_asker_python::RobustCost, py::arg("f"),
        py::arg("loss"), py::arg("f_scale"),
        "(cost, weights) of residuals f: ½ Σ ρ(f_i²) and max(0, ρ'(f_i²)).");
  // The problem families (bal.cc, colmap.cc, pose_graph.cc); the package's
  // Python functions check the arguments and call these.
  ceres_asker_python::RegisterBal(m);
  ceres_asker_python::RegisterColmap(m);
  ceres_asker_python::RegisterPoseGraph(m);
}
