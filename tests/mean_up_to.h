// r = x − v where x ≤ 1.5, and no value beyond (the cost function fails):
// with data that pull x towards 3 every trial past 1.5 is refused, and
// ASKER follows with a restoration (restoration_test,
// vectorized_loss_function_test).
#ifndef CERES_ASKER_TESTS_MEAN_UP_TO_H_
#define CERES_ASKER_TESTS_MEAN_UP_TO_H_

#include "ceres/sized_cost_function.h"

namespace ceres_asker {
namespace testing_util {

class MeanUpTo : public ceres::SizedCostFunction<1, 1> {
 public:
  explicit MeanUpTo(double v) : v_(v) {}
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    if (p[0][0] > 1.5) return false;
    r[0] = p[0][0] - v_;
    if (J != nullptr && J[0] != nullptr) J[0][0] = 1.0;
    return true;
  }

 private:
  double v_;
};

}  // namespace testing_util
}  // namespace ceres_asker

#endif  // CERES_ASKER_TESTS_MEAN_UP_TO_H_
