#include "ceres_asker/smooth_truncated_loss.h"

#include <cmath>

#include "glog/logging.h"

namespace ceres_asker {

SmoothTruncatedLoss::SmoothTruncatedLoss(double tau)
    : tau_(tau), tau_squared_(tau * tau) {
  CHECK(std::isfinite(tau) && tau > 0.0)
      << "SmoothTruncatedLoss: tau must be positive and finite, got " << tau;
}

void SmoothTruncatedLoss::Evaluate(double s, double rho[3]) const {
  if (s <= tau_squared_) {
    rho[0] = s - s * s / (2.0 * tau_squared_);
    rho[1] = 1.0 - s / tau_squared_;
    rho[2] = -1.0 / tau_squared_;
  } else {
    rho[0] = 0.5 * tau_squared_;
    rho[1] = 0.0;
    rho[2] = 0.0;
  }
}

}  // namespace ceres_asker
