/// \file
/// The smooth truncated kernel of Le & Zach (CVPR 2020), eq. 3, as a Ceres loss.
#ifndef CERES_ASKER_SMOOTH_TRUNCATED_LOSS_H_
#define CERES_ASKER_SMOOTH_TRUNCATED_LOSS_H_

#include "ceres/loss_function.h"

namespace ceres_asker {

/// With t = ||r|| and τ the inlier threshold, the paper's kernel is
///
///   ψ(t) = ½ t² (1 − t² / (2τ²))   for t ≤ τ,      τ² / 4 beyond.
///
/// Ceres' cost is ½ ρ(s) with s = t², so as a loss function
///
///   ρ(s) = s − s² / (2τ²)   for s ≤ τ²,             τ² / 2 beyond,
///
/// which is C¹ at s = τ² (ρ' → 0 from both sides) and constant past it, so a
/// residual beyond τ carries no weight at all. ψ is convex only for
/// t < τ/√3 ≈ 0.577 τ: the paper's "inlier" fraction counts those residuals.
class SmoothTruncatedLoss final : public ceres::LossFunction {
 public:
  /// τ must be positive and finite; the constructor CHECKs it.
  explicit SmoothTruncatedLoss(double tau);
  void Evaluate(double s, double rho[3]) const override;
  double tau() const { return tau_; }

 private:
  double tau_;
  double tau_squared_;
};

}  // namespace ceres_asker

#endif  // CERES_ASKER_SMOOTH_TRUNCATED_LOSS_H_
