// What the problem-family wrappers (bal.cc, colmap.cc, pose_graph.cc) share:
// NumPy arrays that view C++ storage without copying it, and the solver's
// Summary as a dict of plain values and arrays (ceres_asker.Summary wraps it).
#ifndef CERES_ASKER_PYTHON_RESULTS_H_
#define CERES_ASKER_PYTHON_RESULTS_H_

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>
#include <vector>

#include "ceres/solver.h"
#include "ceres_asker/options.h"
#include "ceres_asker/summary.h"

namespace ceres_asker_python {

namespace py = pybind11;

/// An array of `shape` over data, which `owner` keeps alive: no copy. The
/// array is writable and holds a reference to owner until it is freed.
template <typename T>
py::array_t<T> View(const std::shared_ptr<void>& owner, const T* data,
                    std::vector<py::ssize_t> shape) {
  auto* keep = new std::shared_ptr<void>(owner);
  py::capsule base(keep, [](void* p) {
    delete static_cast<std::shared_ptr<void>*>(p);
  });
  return py::array_t<T>(std::move(shape), data, base);
}

/// A new array holding a copy of v.
template <typename T>
py::array_t<T> Copy(const std::vector<T>& v) {
  py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}
py::array_t<bool> CopyBools(const std::vector<bool>& v);

/// The Summary's fields: termination, message, usable, initial_cost,
/// final_cost, num_iterations, brief_report, full_report, time, method,
/// counts of steps, and the per-iteration trace as arrays (iteration, cost,
/// best_cost, f, h, lambda, time, step_kind).
py::dict SummaryDict(const ceres_asker::Summary& summary);
/// Just that trace: a dict of arrays iteration, cost, best_cost, f, h,
/// lambda, time, and the list step_kind, one entry per iteration.
py::dict TraceDict(const ceres_asker::Summary& summary);
/// The same keys from plain Ceres (f = cost, h = 0, step_kind 'step' for a
/// successful step, 'rejected' otherwise).
py::dict SummaryDict(const ceres::Solver::Summary& summary);

/// "native" or "ceres" (Options::step_linear_solver); ValueError otherwise.
ceres_asker::StepLinearSolver StepLinearSolverFromName(const std::string& name);

/// The Ceres enum of a `linear_solver` / `preconditioner` argument (Ceres'
/// names, case-insensitive); a ValueError naming the argument, with the
/// family's own examples ("'SPARSE_SCHUR', 'DENSE_SCHUR'"), otherwise.
ceres::LinearSolverType LinearSolverTypeFromName(const std::string& name,
                                                 const std::string& examples);
ceres::PreconditionerType PreconditionerTypeFromName(const std::string& name,
                                                     const std::string& examples);

/// ValueError unless the iterative linear solvers (CGNR, ITERATIVE_SCHUR)
/// get a preconditioner they take (SUBSET only if `subset`). Ceres' own
/// Solver::Options::IsValid lets e.g. CGNR with SCHUR_JACOBI through and
/// then CHECK-fails, which would end the Python process (the decision is the
/// library's, internal/preconditioner_check.h). The direct solvers
/// ignore the preconditioner.
void CheckPreconditioner(ceres::LinearSolverType solver,
                         ceres::PreconditionerType preconditioner, bool subset);

/// Raises ValueError(message) (the reader's "path:line: ..." text).
[[noreturn]] void ThrowValueError(const std::string& message);

}  // namespace ceres_asker_python

#endif  // CERES_ASKER_PYTHON_RESULTS_H_
