// Bundle adjustment with NumPy arrays: read_bal and bundle_adjust over the
// example libraries examples/bal (BalProblem, the camera models) and
// examples/ba_runner (the methods, losses and solver set-up the
// bundle_adjuster example and the benchmarks run).
//
// BalProblem is the storage: its vectors are what the Ceres problem points
// into, and the arrays returned view them (no copy out). The only copy is
// the caller's arrays into it, which a solve must not modify.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "ceres/ceres.h"
#include "ceres_asker/ceres_asker.h"
#include "examples/ba_runner.h"
#include "examples/bal/bal_problem.h"
#include "examples/bal/camera_models.h"
#include "examples/bal/synthetic_scene.h"
#include "interrupt.h"
#include "results.h"

namespace ceres_asker_python {
namespace {

namespace bal = ceres_asker::bal;
using DoubleArray =
    py::array_t<double, py::array::c_style | py::array::forcecast>;
using IndexArray = py::array_t<int, py::array::c_style | py::array::forcecast>;

// The problem's arrays, viewing *problem (kept alive by the arrays).
py::dict Arrays(const std::shared_ptr<bal::BalProblem>& problem) {
  const std::shared_ptr<void> owner = problem;
  const py::ssize_t nc = problem->num_cameras(), np = problem->num_points(),
                    no = problem->num_observations();
  py::dict d;
  d["cameras"] = View(owner, problem->cameras().data(), {nc, 9});
  d["points"] = View(owner, problem->points().data(), {np, 3});
  d["camera_index"] = View(owner, problem->camera_index().data(), {no});
  d["point_index"] = View(owner, problem->point_index().data(), {no});
  d["observations"] = View(owner, problem->observations().data(), {no, 2});
  return d;
}

py::dict ReadBal(const std::string& path) {
  auto problem = std::make_shared<bal::BalProblem>();
  std::string error;
  bool ok;
  {
    py::gil_scoped_release release;
    ok = bal::BalProblem::Load(path, problem.get(), &error);
  }
  if (!ok) ThrowValueError(error);
  return Arrays(problem);
}

// The caller's arrays as a BalProblem; ValueError for anything
// BalProblem::AddObservation would CHECK-fail on.
std::shared_ptr<bal::BalProblem> MakeProblem(const DoubleArray& cameras,
                                             const DoubleArray& points,
                                             const IndexArray& camera_index,
                                             const IndexArray& point_index,
                                             const DoubleArray& observations) {
  if (cameras.ndim() != 2 || cameras.shape(1) != 9) {
    ThrowValueError("`cameras` must have shape (num_cameras, 9)");
  }
  if (points.ndim() != 2 || points.shape(1) != 3) {
    ThrowValueError("`points` must have shape (num_points, 3)");
  }
  const py::ssize_t no = camera_index.size();
  if (camera_index.ndim() != 1 || point_index.ndim() != 1 ||
      point_index.size() != no || observations.ndim() != 2 ||
      observations.shape(0) != no || observations.shape(1) != 2) {
    ThrowValueError(
        "`observations` must be (camera_index (k,), point_index (k,), xy (k, "
        "2)) of one length k");
  }
  const int nc = static_cast<int>(cameras.shape(0));
  const int np = static_cast<int>(points.shape(0));
  auto problem = std::make_shared<bal::BalProblem>(nc, np);
  std::copy(cameras.data(), cameras.data() + cameras.size(),
            problem->mutable_cameras()->begin());
  std::copy(points.data(), points.data() + points.size(),
            problem->mutable_points()->begin());
  const int* ci = camera_index.data();
  const int* pi = point_index.data();
  const double* xy = observations.data();
  for (py::ssize_t k = 0; k < no; ++k) {
    if (ci[k] < 0 || ci[k] >= nc || pi[k] < 0 || pi[k] >= np) {
      ThrowValueError("observation " + std::to_string(k) + ": camera " +
                      std::to_string(ci[k]) + " of " + std::to_string(nc) +
                      ", point " + std::to_string(pi[k]) + " of " +
                      std::to_string(np));
    }
    problem->AddObservation(ci[k], pi[k], xy[2 * k], xy[2 * k + 1]);
  }
  return problem;
}

// bal::RunBundleAdjustment with the interrupt check among its callbacks
// (the drop-in's are Ceres callbacks).
bool RunInterruptible(const bal::BaRunOptions& run, bal::BalProblem* problem,
                      InterruptCheck* check, bal::BaRunResult* result,
                      std::string* error) {
  bal::BaRunOptions with_check = run;
  if (run.method == "drop_in") {
    with_check.ceres_callbacks.push_back(check);
  } else {
    with_check.callbacks.push_back(check);
  }
  return bal::RunBundleAdjustment(with_check, problem, result, error);
}

// reference = true runs bal::RunBundleAdjustment itself (no interrupt check):
// what the tests compare against.
py::dict BundleAdjust(const DoubleArray& cameras, const DoubleArray& points,
                      const IndexArray& camera_index,
                      const IndexArray& point_index,
                      const DoubleArray& observations,
                      const std::string& camera_model,
                      const std::string& method, const std::string& loss,
                      double tau, int max_iterations, int num_threads,
                      const std::string& linear_solver, bool fix_intrinsics,
                      double function_tolerance, int gnc_levels,
                      double initial_weight_floor, bool reference,
                      const std::string& preconditioner,
                      const std::string& step_linear_solver,
                      int final_irls_iterations, double initial_lambda,
                      double relative_damping_floor, bool progress,
                      py::object callback, int half_h) {
  bal::BaRunOptions run;
  if (!bal::StringToCameraModel(camera_model, &run.camera_model)) {
    ThrowValueError("`camera_model` must be 'bal' or 'ssba'; got '" +
                    camera_model + "'");
  }
  run.linear_solver = LinearSolverTypeFromName(linear_solver, "'SPARSE_SCHUR', 'DENSE_SCHUR'");
  run.preconditioner = PreconditionerTypeFromName(preconditioner, "'SCHUR_JACOBI', 'JACOBI'");
  // No SUBSET: ba_runner names no subset of residual blocks for it.
  CheckPreconditioner(run.linear_solver, run.preconditioner, /*subset=*/false);
  run.step_linear_solver = StepLinearSolverFromName(step_linear_solver);
  run.final_irls_iterations = final_irls_iterations;
  run.half_h = half_h;
  run.initial_lambda = initial_lambda;
  run.relative_damping_floor = relative_damping_floor;
  run.progress = progress;
  run.method = method;
  run.loss = loss;
  run.tau = tau;
  run.num_iterations = max_iterations;
  run.num_threads = num_threads;
  run.fix_intrinsics = fix_intrinsics;
  run.function_tolerance = function_tolerance;
  run.gnc_levels = gnc_levels;
  run.initial_weight_floor = initial_weight_floor;
  std::string error;
  if (!bal::ValidateRunOptions(run, &error)) ThrowValueError(error);

  std::shared_ptr<bal::BalProblem> problem =
      MakeProblem(cameras, points, camera_index, point_index, observations);
  InterruptCheck check(std::move(callback));
  bal::BaRunResult result;
  bool ok;
  {
    py::gil_scoped_release release;
    ok = reference
             ? bal::RunBundleAdjustment(run, problem.get(), &result, &error)
             : RunInterruptible(run, problem.get(), &check, &result, &error);
  }
  if (check.raised() && !check.interrupted()) check.Rethrow();
  if (!ok) ThrowValueError(error);

  // Per observation at the result: ‖r_k‖, the IRLS weight max(0, ρ'(‖r_k‖²))
  // of the loss (1 without one), and the inlier flag ‖r_k‖ < τ (weight > 0
  // under the smooth truncated kernel; one test for every loss).
  std::vector<double> norms;
  bal::ComputeResidualNorms(run.camera_model, *problem, &norms);
  std::unique_ptr<ceres::LossFunction> loss_function =
      bal::MakeLoss(run.loss, run.tau, &error);
  std::vector<double> weights(norms.size(), 1.0);
  std::vector<bool> inliers(norms.size());
  for (size_t k = 0; k < norms.size(); ++k) {
    inliers[k] = norms[k] < run.tau;
    if (loss_function != nullptr) {
      double rho[3];
      loss_function->Evaluate(norms[k] * norms[k], rho);
      weights[k] = std::isfinite(rho[1]) ? std::max(0.0, rho[1]) : 0.0;
    }
  }
  py::dict out = Arrays(problem);
  out["residual_norms"] = Copy(norms);
  out["weights"] = Copy(weights);
  out["inliers"] = CopyBools(inliers);
  out["cost"] = result.final_cost;
  out["initial_cost"] = result.initial_cost;
  out["initial_inlier_fraction"] = result.initial_inliers;
  out["inlier_fraction"] = result.final_inliers;
  out["time"] = result.seconds;
  out["summary"] = SummaryDict(result.summary);
  out["interrupted"] = check.interrupted();
  out["stopped_by_callback"] = check.stopped_by_callback();
  return out;
}

py::tuple SyntheticScene(int num_cameras, int num_points,
                         double observation_probability, double pixel_noise,
                         double outlier_fraction, double outlier_magnitude,
                         double min_outlier_offset, double focal,
                         double camera_rotation_perturbation,
                         double camera_translation_perturbation,
                         double point_perturbation, unsigned seed) {
  if (num_cameras < 2 || num_points < 1 || !(observation_probability > 0) ||
      observation_probability > 1 || !(pixel_noise >= 0) ||
      !(outlier_fraction >= 0) || outlier_fraction > 1 ||
      !(outlier_magnitude > min_outlier_offset) || !(min_outlier_offset >= 0) ||
      !(focal > 0)) {
    ThrowValueError(
        "synthetic_bal_scene: need num_cameras >= 2, num_points >= 1, "
        "observation_probability in (0, 1], pixel_noise >= 0, "
        "outlier_fraction in [0, 1], outlier_magnitude > min_outlier_offset "
        ">= 0, focal > 0");
  }
  bal::SyntheticSceneOptions o;
  o.num_cameras = num_cameras;
  o.num_points = num_points;
  o.observation_probability = observation_probability;
  o.pixel_noise = pixel_noise;
  o.outlier_fraction = outlier_fraction;
  o.outlier_magnitude = outlier_magnitude;
  o.min_outlier_offset = min_outlier_offset;
  o.focal = focal;
  o.camera_rotation_perturbation = camera_rotation_perturbation;
  o.camera_translation_perturbation = camera_translation_perturbation;
  o.point_perturbation = point_perturbation;
  o.seed = seed;
  auto truth = std::make_shared<bal::BalProblem>();
  std::vector<bool> is_outlier;
  auto start = std::make_shared<bal::BalProblem>(
      bal::MakeSyntheticScene(o, truth.get(), &is_outlier));
  return py::make_tuple(Arrays(start), Arrays(truth), CopyBools(is_outlier));
}

py::dict WriteBal(const std::string& path, const DoubleArray& cameras,
                  const DoubleArray& points, const IndexArray& camera_index,
                  const IndexArray& point_index,
                  const DoubleArray& observations) {
  std::shared_ptr<bal::BalProblem> problem =
      MakeProblem(cameras, points, camera_index, point_index, observations);
  std::string error;
  if (!problem->WriteBal(path, &error)) ThrowValueError(error);
  return py::dict();
}

}  // namespace

void RegisterBal(py::module_& m) {
  m.def("read_bal", &ReadBal, py::arg("path"));
  m.def("write_bal", &WriteBal, py::arg("path"), py::arg("cameras"),
        py::arg("points"), py::arg("camera_index"), py::arg("point_index"),
        py::arg("observations"));
  m.def("bundle_adjust", &BundleAdjust, py::arg("cameras"), py::arg("points"),
        py::arg("camera_index"), py::arg("point_index"),
        py::arg("observations"), py::arg("camera_model"), py::arg("method"),
        py::arg("loss"), py::arg("tau"), py::arg("max_iterations"),
        py::arg("num_threads"), py::arg("linear_solver"),
        py::arg("fix_intrinsics"), py::arg("function_tolerance"),
        py::arg("gnc_levels"), py::arg("initial_weight_floor"),
        py::arg("reference"), py::arg("preconditioner") = "SCHUR_JACOBI",
        py::arg("step_linear_solver") = "native",
        py::arg("final_irls_iterations") = -1, py::arg("initial_lambda") = -1.0,
        py::arg("relative_damping_floor") = 1e-8, py::arg("progress") = false,
        py::arg("callback") = py::none(), py::arg("half_h") = -1);
  m.def("synthetic_bal_scene", &SyntheticScene, py::arg("num_cameras"),
        py::arg("num_points"), py::arg("observation_probability"),
        py::arg("pixel_noise"), py::arg("outlier_fraction"),
        py::arg("outlier_magnitude"), py::arg("min_outlier_offset"),
        py::arg("focal"), py::arg("camera_rotation_perturbation"),
        py::arg("camera_translation_perturbation"),
        py::arg("point_perturbation"), py::arg("seed"));
}

}  // namespace ceres_asker_python
