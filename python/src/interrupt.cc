#include "interrupt.h"

#include <utility>

#include "ceres_asker/summary.h"

namespace ceres_asker_python {

std::unique_ptr<py::error_already_set> PendingSignal() {
  py::gil_scoped_acquire gil;
  if (PyErr_CheckSignals() == 0) return nullptr;
  return std::make_unique<py::error_already_set>();
}

py::dict IterationInfo(const ceres_asker::IterationRecord& r) {
  py::dict info;
  info["iteration"] = r.iteration;
  info["cost"] = r.cost;
  info["best_cost"] = r.best_cost;
  info["f"] = r.f;
  info["h"] = r.h;
  info["step_kind"] = ceres_asker::StepKindToString(r.step_kind);
  return info;
}

ceres::CallbackReturnType CallUserCallback(const py::object& callback, const py::dict& info,
                                           bool* stopped,
                                           std::unique_ptr<py::error_already_set>* error) {
  try {
    if (py::bool_(callback(info))) {
      *stopped = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
  } catch (py::error_already_set& raised) {
    if (raised.matches(PyExc_StopIteration)) {
      *stopped = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    *error = std::make_unique<py::error_already_set>(std::move(raised));
    return ceres::SOLVER_ABORT;
  }
  return ceres::SOLVER_CONTINUE;
}

template <typename MakeInfo>
ceres::CallbackReturnType InterruptCheck::Check(MakeInfo make_info) {
  if (error_ == nullptr) error_ = PendingSignal();
  if (error_ != nullptr) return ceres::SOLVER_ABORT;
  if (stopped_by_callback_) return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  if (callback_.is_none()) return ceres::SOLVER_CONTINUE;
  py::gil_scoped_acquire gil;
  return CallUserCallback(callback_, make_info(), &stopped_by_callback_, &error_);
}

ceres::CallbackReturnType InterruptCheck::operator()(
    const ceres_asker::IterationRecord& r) {
  return Check([&r] { return IterationInfo(r); });
}

ceres::CallbackReturnType InterruptCheck::operator()(
    const ceres::IterationSummary& s) {
  return Check([&s] {
    py::dict info;
    info["iteration"] = s.iteration;
    info["cost"] = s.cost;
    info["step_is_successful"] = s.step_is_successful;
    return info;
  });
}

bool InterruptCheck::interrupted() const {
  return error_ != nullptr && error_->matches(PyExc_KeyboardInterrupt);
}

void InterruptCheck::Rethrow() { throw py::error_already_set(*error_); }

}  // namespace ceres_asker_python
