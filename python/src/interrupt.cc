#include "interrupt.h"

namespace ceres_asker_python {

std::unique_ptr<py::error_already_set> PendingSignal() {
  py::gil_scoped_acquire gil;
  if (PyErr_CheckSignals() == 0) return nullptr;
  return std::make_unique<py::error_already_set>();
}

ceres::CallbackReturnType InterruptCheck::Check() {
  if (error_ == nullptr) error_ = PendingSignal();
  return error_ != nullptr ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
}

ceres::CallbackReturnType InterruptCheck::operator()(
    const ceres_asker::IterationRecord&) {
  return Check();
}

ceres::CallbackReturnType InterruptCheck::operator()(
    const ceres::IterationSummary&) {
  return Check();
}

bool InterruptCheck::interrupted() const {
  return error_ != nullptr && error_->matches(PyExc_KeyboardInterrupt);
}

void InterruptCheck::Rethrow() { throw py::error_already_set(*error_); }

}  // namespace ceres_asker_python
