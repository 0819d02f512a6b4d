#include "ceres_asker/internal/weight_threshold.h"

namespace ceres_asker {
namespace internal {

double LargestArgumentWithWeight(const ceres::LossFunction& loss, double target) {
  auto weight = [&](double z) { return KernelWeight(loss, z); };
  // A bracket [lo, hi = 2 lo] with weight(lo) ≥ target > weight(hi).
  double lo = 1.0;
  if (weight(lo) >= target) {
    while (lo < 1e300 && weight(2.0 * lo) >= target) lo *= 2.0;
    if (lo >= 1e300) return 1e300;
  } else {
    do {
      lo *= 0.5;
    } while (lo > 1e-300 && weight(lo) < target);
    if (lo <= 1e-300) return 1e-300;
  }
  double hi = 2.0 * lo;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (weight(mid) >= target ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace internal
}  // namespace ceres_asker
