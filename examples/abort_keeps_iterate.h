// ceres::Solve with the caller's callbacks, ending at Ceres' best iterate
// even when one of them aborts.
//
// On SOLVER_ABORT Ceres leaves the parameter blocks where its solve started
// (USER_FAILURE, "not usable"); ceres_asker's methods leave the best
// iterate. To end the example programs' plain-Ceres runs the same way, the
// caller's callbacks run through this one, which tells Ceres to stop
// successfully (Ceres then writes back its best iterate) and remembers that
// a callback asked to abort; Report() then makes the summary say so.
#ifndef CERES_ASKER_EXAMPLES_ABORT_KEEPS_ITERATE_H_
#define CERES_ASKER_EXAMPLES_ABORT_KEEPS_ITERATE_H_

#include <vector>

#include "ceres/iteration_callback.h"
#include "ceres/solver.h"

namespace ceres_asker {
namespace examples {

class AbortKeepsIterate final : public ceres::IterationCallback {
 public:
  explicit AbortKeepsIterate(const std::vector<ceres::IterationCallback*>& callbacks)
      : callbacks_(callbacks) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    for (ceres::IterationCallback* callback : callbacks_) {
      const ceres::CallbackReturnType r = (*callback)(summary);
      if (r == ceres::SOLVER_ABORT) aborted_ = true;
      if (r != ceres::SOLVER_CONTINUE) return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }
  // After the solve: an abort is reported as Ceres reports one, while the
  // problem holds the iterate.
  void Report(ceres::Solver::Summary* summary) const {
    if (!aborted_) return;
    summary->termination_type = ceres::USER_FAILURE;
    summary->message = "User callback returned SOLVER_ABORT.";
  }

 private:
  const std::vector<ceres::IterationCallback*>& callbacks_;
  bool aborted_ = false;
};

}  // namespace examples
}  // namespace ceres_asker

#endif  // CERES_ASKER_EXAMPLES_ABORT_KEEPS_ITERATE_H_
