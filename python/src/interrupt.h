// Ctrl-C during a solve that runs without the GIL, and the user's callback.
//
// Python's SIGINT handler only sets a flag; the KeyboardInterrupt is raised
// when the interpreter next runs signal handlers. A solve that has released
// the GIL never gets there, so after every iteration these callbacks take the
// GIL and call PyErr_CheckSignals. If a handler raised, the exception is kept
// and the solve is aborted; ceres_asker and Ceres both leave the best iterate
// seen in the problem, which the caller returns with the exception.
// The same check calls the user's callback (the problem families'
// `callback=` argument), with the GIL, as least_squares does its own.
#ifndef CERES_ASKER_PYTHON_INTERRUPT_H_
#define CERES_ASKER_PYTHON_INTERRUPT_H_

#include <pybind11/pybind11.h>

#include <memory>

#include "ceres/iteration_callback.h"
#include "ceres_asker/options.h"

namespace ceres_asker_python {

namespace py = pybind11;

/// Takes the GIL and runs the pending signal handlers. Returns the exception
/// one of them raised (KeyboardInterrupt for Ctrl-C), or null.
std::unique_ptr<py::error_already_set> PendingSignal();

/// The user's per-iteration callback: info is what ceres_asker's methods
/// report of an iteration (iteration, cost, best_cost, f, h, step_kind).
py::dict IterationInfo(const ceres_asker::IterationRecord& record);

/// Calls callback(info), with the GIL held: SOLVER_TERMINATE_SUCCESSFULLY
/// (and *stopped = true) if it returned True or raised StopIteration,
/// SOLVER_ABORT with *error set to what it raised otherwise, else
/// SOLVER_CONTINUE. least_squares' callback and InterruptCheck share it.
ceres::CallbackReturnType CallUserCallback(const py::object& callback, const py::dict& info,
                                           bool* stopped,
                                           std::unique_ptr<py::error_already_set>* error);

/// The signal check as a ceres_asker iteration callback (ceres_asker::Solve
/// and every method it runs, plain Ceres included) and as a Ceres one
/// (ceres::Solve). Not copyable; one per solve.
class InterruptCheck final : public ceres_asker::IterationCallback,
                             public ceres::IterationCallback {
 public:
  InterruptCheck() = default;
  /// With the user's callback (None: none), called after every iteration
  /// with a dict (iteration, cost; from ceres_asker's methods also
  /// best_cost, f, h and step_kind; from Ceres' step_is_successful).
  /// Returning True or raising StopIteration stops the solve
  /// (stopped_by_callback()); any other exception aborts it and is what
  /// Rethrow raises. Construct and destroy it with the GIL held.
  explicit InterruptCheck(py::object callback) : callback_(std::move(callback)) {}
  InterruptCheck(const InterruptCheck&) = delete;
  InterruptCheck& operator=(const InterruptCheck&) = delete;

  ceres::CallbackReturnType operator()(
      const ceres_asker::IterationRecord& record) override;
  ceres::CallbackReturnType operator()(
      const ceres::IterationSummary& summary) override;

  /// A signal handler (or the callback) raised during the solve.
  bool raised() const { return error_ != nullptr; }
  /// The callback returned True or raised StopIteration.
  bool stopped_by_callback() const { return stopped_by_callback_; }
  /// It raised KeyboardInterrupt (Ctrl-C).
  bool interrupted() const;
  /// Raises what the handler raised. Call with the GIL held, if raised().
  [[noreturn]] void Rethrow();

 private:
  // make_info gives the callback's dict (called with the GIL, only if there
  // is a callback).
  template <typename MakeInfo>
  ceres::CallbackReturnType Check(MakeInfo make_info);
  py::object callback_ = py::none();
  bool stopped_by_callback_ = false;
  std::unique_ptr<py::error_already_set> error_;
};

}  // namespace ceres_asker_python

#endif  // CERES_ASKER_PYTHON_INTERRUPT_H_
