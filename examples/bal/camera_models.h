// Reprojection error cost functions for BAL problems, with analytic Jacobians.
//
// Both models project a world point X with a camera (angle-axis w,
// translation t) as
//
//   P = R(w) X + t,     p = -P_xy / P_z       (BAL cameras look down -z)
//
// and differ in the radial distortion:
//
//   kBal  (BAL / Bundler / Ceres' simple_bundle_adjuster):
//           x = f (1 + k1 |p|^2 + k2 |p|^4) p,
//         f, k1, k2 are optimised with the camera (a 9-parameter block);
//   kSsba (the SSBA convention used by the ASKER reference code):
//           x = f (1 + k1 rho^2 + k2 rho^4) p   with rho = f |p|
//         (the polynomial is in the pixel radius), and f, k1, k2 are held
//         fixed: the camera block is only the 6 extrinsics (w, t), which are
//         the first 6 of the BAL camera's 9 numbers.
//
// The residual is x - observed, in pixels.
#ifndef CERES_ASKER_EXAMPLES_BAL_CAMERA_MODELS_H_
#define CERES_ASKER_EXAMPLES_BAL_CAMERA_MODELS_H_

#include <string>
#include <vector>

#include "ceres/cost_function.h"
#include "ceres/loss_function.h"
#include "ceres/problem.h"
#include "ceres/sized_cost_function.h"
#include "examples/bal/bal_problem.h"

namespace ceres_asker {
namespace bal {

enum class CameraModel { kBal, kSsba };

// "bal" / "ssba".
const char* CameraModelToString(CameraModel model);
// Accepts "bal" and "ssba" (exactly, lower case). Returns false otherwise and
// leaves *model unchanged.
bool StringToCameraModel(const std::string& name, CameraModel* model);

// The size of the camera parameter block of a model: 9 (kBal) or 6 (kSsba).
int CameraBlockSize(CameraModel model);

// BAL model. Parameter blocks: camera (w[3], t[3], f, k1, k2), point (3).
class BalReprojectionError final : public ceres::SizedCostFunction<2, 9, 3> {
 public:
  BalReprojectionError(double observed_x, double observed_y)
      : observed_x_(observed_x), observed_y_(observed_y) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  // The residual alone, without a cost function object.
  static bool Residual(const double* camera9, const double* point, double observed_x,
                       double observed_y, double residual[2]);

 private:
  double observed_x_;
  double observed_y_;
};

// SSBA model. Parameter blocks: camera extrinsics (w[3], t[3]), point (3);
// focal, k1 and k2 are constants.
class SsbaReprojectionError final : public ceres::SizedCostFunction<2, 6, 3> {
 public:
  SsbaReprojectionError(double focal, double k1, double k2, double observed_x,
                        double observed_y);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  // The residual alone; camera9 is a full BAL camera (f, k1, k2 at 6..8).
  static bool Residual(const double* camera9, const double* point, double observed_x,
                       double observed_y, double residual[2]);

  double focal() const { return focal_; }
  double k1() const { return k1_; }
  double k2() const { return k2_; }

 private:
  double focal_, k1_, k2_;
  // The coefficients of the polynomial in |p|^2: k1 f^2 and k2 f^4.
  double k1_scaled_, k2_scaled_;
  double observed_x_, observed_y_;
};

// A new cost function (the caller owns it) for one observation. For kSsba
// the intrinsics f, k1, k2 are read now from camera9[6..8].
ceres::CostFunction* NewReprojectionCost(CameraModel model, const double* camera9,
                                         double observed_x, double observed_y);

// Adds one residual block per observation of *bal to *problem:
//  - the camera parameter block is bal->mutable_camera(i), of size 9 (kBal)
//    or 6 (kSsba: the extrinsics only, the intrinsics are baked into the
//    cost functions), the point block is bal->mutable_point(j), of size 3;
//  - every camera and every point gets its parameter block, even one that no
//    observation uses (Ceres leaves such a block alone when solving), so
//    NumParameterBlocks() == num_cameras + num_points; no block is held
//    constant and no manifold is set;
//  - every residual block uses `loss` (may be null = squared loss). The loss
//    is not owned and is shared by all residual blocks, so a non-null loss
//    requires the Problem to be created with
//      ceres::Problem::Options::loss_function_ownership = DO_NOT_TAKE_OWNERSHIP
//    and the loss must outlive the Problem. The cost functions are new'd and
//    must be owned by the Problem (cost_function_ownership = TAKE_OWNERSHIP,
//    the default).
// *bal must outlive *problem (the problem points into its storage).
void BuildProblem(CameraModel model, BalProblem* bal, const ceres::LossFunction* loss,
                  ceres::Problem* problem);

// The residual of observation k of bal under the model. Returns false if the
// point lies exactly in the camera's focal plane (P_z = 0).
bool ObservationResidual(CameraModel model, const BalProblem& bal, int k,
                         double residual[2]);

// norms->at(k) = ||r_k|| (pixels) for every observation k. A residual that
// cannot be evaluated gets +infinity.
void ComputeResidualNorms(CameraModel model, const BalProblem& bal,
                          std::vector<double>* norms);

// The fraction of norms that are <= threshold (0 for an empty vector).
double InlierFraction(const std::vector<double>& norms, double threshold);

// The Ceres cost 1/2 sum_k rho(||r_k||^2) at the problem's current parameters
// (rho(s) = s if loss is null).
double EvaluateCost(CameraModel model, const BalProblem& bal,
                    const ceres::LossFunction* loss);

}  // namespace bal
}  // namespace ceres_asker

#endif  // CERES_ASKER_EXAMPLES_BAL_CAMERA_MODELS_H_
