#include "examples/bal/camera_models.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "glog/logging.h"

namespace ceres_asker {
namespace bal {
namespace {

// Below this rotation angle the first-order rotation R = I + [w]x is used,
// for the value and (consistently) for the Jacobian.
constexpr double kSmallAngle = 1e-8;

// The projection shared by both models, with the distortion written as a
// polynomial 1 + c1 |p|^2 + c2 |p|^4 in the normalised radius.
//
// camera: w[3], t[3]. Outputs residual[2]; if jacobian_camera is not null it
// receives the 2 x camera_columns row-major Jacobian, of which the first 6
// columns (w, t) are written here; if intrinsics is not null (kBal) columns
// 6..8 get d/df, d/dk1, d/dk2 with c1 = k1, c2 = k2. jacobian_point, if not
// null, gets the 2 x 3 row-major Jacobian with respect to the point.
// Returns false if P_z == 0 or a result is not finite.
inline bool Project(const double* camera, const double* X, double f, double c1, double c2,
                    double observed_x, double observed_y, double* residual,
                    double* jacobian_camera, int camera_columns, bool intrinsics,
                    double* jacobian_point) {
  const double* w = camera;
  const double* t = camera + 3;
  const double theta2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
  const bool small_angle = theta2 < kSmallAngle * kSmallAngle;

  // R (row-major) and, for the Jacobian, the right Jacobian of SO(3)
  //   Jr = (sin θ/θ) I + (1 - sin θ/θ) k k^T - ((1 - cos θ)/θ) [k]x,
  // with which d(R X)/dw = -R [X]x Jr.
  double R[9];
  double Jr[9] = {0.0};
  if (!small_angle) {
    const double theta = std::sqrt(theta2);
    const double k[3] = {w[0] / theta, w[1] / theta, w[2] / theta};
    const double c = std::cos(theta);
    const double s = std::sin(theta);
    const double half_sin = std::sin(0.5 * theta);
    const double one_minus_c = 2.0 * half_sin * half_sin;
    R[0] = c + one_minus_c * k[0] * k[0];
    R[1] = one_minus_c * k[0] * k[1] - s * k[2];
    R[2] = one_minus_c * k[0] * k[2] + s * k[1];
    R[3] = one_minus_c * k[1] * k[0] + s * k[2];
    R[4] = c + one_minus_c * k[1] * k[1];
    R[5] = one_minus_c * k[1] * k[2] - s * k[0];
    R[6] = one_minus_c * k[2] * k[0] - s * k[1];
    R[7] = one_minus_c * k[2] * k[1] + s * k[0];
    R[8] = c + one_minus_c * k[2] * k[2];
    if (jacobian_camera != nullptr) {
      const double a = s / theta;
      // 1 - sin θ / θ loses precision for small θ: use its series there.
      const double b = theta < 1e-3 ? theta2 / 6.0 * (1.0 - theta2 / 20.0) : 1.0 - a;
      const double e = one_minus_c / theta;
      Jr[0] = a + b * k[0] * k[0];
      Jr[1] = b * k[0] * k[1] + e * k[2];
      Jr[2] = b * k[0] * k[2] - e * k[1];
      Jr[3] = b * k[1] * k[0] - e * k[2];
      Jr[4] = a + b * k[1] * k[1];
      Jr[5] = b * k[1] * k[2] + e * k[0];
      Jr[6] = b * k[2] * k[0] + e * k[1];
      Jr[7] = b * k[2] * k[1] - e * k[0];
      Jr[8] = a + b * k[2] * k[2];
    }
  } else {
    // R = I + [w]x.
    R[0] = 1.0;
    R[1] = -w[2];
    R[2] = w[1];
    R[3] = w[2];
    R[4] = 1.0;
    R[5] = -w[0];
    R[6] = -w[1];
    R[7] = w[0];
    R[8] = 1.0;
  }

  const double P[3] = {R[0] * X[0] + R[1] * X[1] + R[2] * X[2] + t[0],
                       R[3] * X[0] + R[4] * X[1] + R[5] * X[2] + t[1],
                       R[6] * X[0] + R[7] * X[1] + R[8] * X[2] + t[2]};
  if (P[2] == 0.0) return false;
  const double inv_z = 1.0 / P[2];
  const double px = -P[0] * inv_z;
  const double py = -P[1] * inv_z;
  const double r2 = px * px + py * py;
  const double distortion = 1.0 + r2 * (c1 + c2 * r2);
  residual[0] = f * distortion * px - observed_x;
  residual[1] = f * distortion * py - observed_y;
  if (!std::isfinite(residual[0]) || !std::isfinite(residual[1])) return false;

  if (jacobian_camera == nullptr && jacobian_point == nullptr) return true;

  // dx/dp = f (d I + 2 (c1 + 2 c2 r2) p p^T), dp/dP = (-1/Pz) [1 0 px; 0 1 py],
  // G = dx/dP.
  const double q = 2.0 * (c1 + 2.0 * c2 * r2);
  const double A00 = f * (distortion + q * px * px);
  const double A01 = f * q * px * py;
  const double A11 = f * (distortion + q * py * py);
  const double m = -inv_z;
  const double G[6] = {m * A00, m * A01, m * (A00 * px + A01 * py),
                       m * A01, m * A11, m * (A01 * px + A11 * py)};

  // H = G R = dr/dX.
  double H[6];
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 3; ++j) {
      H[3 * i + j] = G[3 * i] * R[j] + G[3 * i + 1] * R[3 + j] + G[3 * i + 2] * R[6 + j];
    }
  }
  if (jacobian_point != nullptr) {
    for (int i = 0; i < 6; ++i) jacobian_point[i] = H[i];
  }
  if (jacobian_camera != nullptr) {
    // dr/dw = -H [X]x Jr, or -G [X]x for the first-order rotation.
    const double* B = small_angle ? G : H;
    double BX[6];  // B [X]x
    for (int i = 0; i < 2; ++i) {
      const double b0 = B[3 * i], b1 = B[3 * i + 1], b2 = B[3 * i + 2];
      BX[3 * i + 0] = b1 * X[2] - b2 * X[1];
      BX[3 * i + 1] = b2 * X[0] - b0 * X[2];
      BX[3 * i + 2] = b0 * X[1] - b1 * X[0];
    }
    for (int i = 0; i < 2; ++i) {
      double* row = jacobian_camera + camera_columns * i;
      if (small_angle) {
        row[0] = -BX[3 * i];
        row[1] = -BX[3 * i + 1];
        row[2] = -BX[3 * i + 2];
      } else {
        for (int j = 0; j < 3; ++j) {
          row[j] = -(BX[3 * i] * Jr[j] + BX[3 * i + 1] * Jr[3 + j] + BX[3 * i + 2] * Jr[6 + j]);
        }
      }
      row[3] = G[3 * i];
      row[4] = G[3 * i + 1];
      row[5] = G[3 * i + 2];
      if (intrinsics) {
        const double p_i = i == 0 ? px : py;
        row[6] = distortion * p_i;
        row[7] = f * r2 * p_i;
        row[8] = f * r2 * r2 * p_i;
      }
    }
  }
  return true;
}

}  // namespace

const char* CameraModelToString(CameraModel model) {
  switch (model) {
    case CameraModel::kBal:
      return "bal";
    case CameraModel::kSsba:
      return "ssba";
  }
  return "unknown";
}

bool StringToCameraModel(const std::string& name, CameraModel* model) {
  if (name == "bal") {
    *model = CameraModel::kBal;
    return true;
  }
  if (name == "ssba") {
    *model = CameraModel::kSsba;
    return true;
  }
  return false;
}

int CameraBlockSize(CameraModel model) { return model == CameraModel::kBal ? 9 : 6; }

bool BalReprojectionError::Evaluate(double const* const* parameters, double* residuals,
                                    double** jacobians) const {
  const double* camera = parameters[0];
  return Project(camera, parameters[1], camera[6], camera[7], camera[8], observed_x_,
                 observed_y_, residuals, jacobians != nullptr ? jacobians[0] : nullptr, 9,
                 /*intrinsics=*/true, jacobians != nullptr ? jacobians[1] : nullptr);
}

bool BalReprojectionError::Residual(const double* camera9, const double* point,
                                    double observed_x, double observed_y,
                                    double residual[2]) {
  return Project(camera9, point, camera9[6], camera9[7], camera9[8], observed_x, observed_y,
                 residual, nullptr, 9, false, nullptr);
}

SsbaReprojectionError::SsbaReprojectionError(double focal, double k1, double k2,
                                             double observed_x, double observed_y)
    : focal_(focal),
      k1_(k1),
      k2_(k2),
      k1_scaled_(k1 * focal * focal),
      k2_scaled_(k2 * focal * focal * focal * focal),
      observed_x_(observed_x),
      observed_y_(observed_y) {}

bool SsbaReprojectionError::Evaluate(double const* const* parameters, double* residuals,
                                     double** jacobians) const {
  return Project(parameters[0], parameters[1], focal_, k1_scaled_, k2_scaled_, observed_x_,
                 observed_y_, residuals, jacobians != nullptr ? jacobians[0] : nullptr, 6,
                 /*intrinsics=*/false, jacobians != nullptr ? jacobians[1] : nullptr);
}

bool SsbaReprojectionError::Residual(const double* camera9, const double* point,
                                     double observed_x, double observed_y,
                                     double residual[2]) {
  const double f = camera9[6];
  const double f2 = f * f;
  return Project(camera9, point, f, camera9[7] * f2, camera9[8] * f2 * f2, observed_x,
                 observed_y, residual, nullptr, 6, false, nullptr);
}

ceres::CostFunction* NewReprojectionCost(CameraModel model, const double* camera9,
                                         double observed_x, double observed_y) {
  switch (model) {
    case CameraModel::kBal:
      return new BalReprojectionError(observed_x, observed_y);
    case CameraModel::kSsba:
      return new SsbaReprojectionError(camera9[6], camera9[7], camera9[8], observed_x,
                                       observed_y);
  }
  LOG(FATAL) << "unknown camera model";
  return nullptr;
}

void BuildProblem(CameraModel model, BalProblem* bal, const ceres::LossFunction* loss,
                  ceres::Problem* problem) {
  CHECK(bal != nullptr);
  CHECK(problem != nullptr);
  const int camera_size = CameraBlockSize(model);
  // Ceres' API takes a non-const loss; it is only ever evaluated.
  ceres::LossFunction* shared_loss = const_cast<ceres::LossFunction*>(loss);
  // Every camera and point gets its block, observed or not, so that callers
  // can address all of them (orderings, manifolds, constant blocks).
  for (int i = 0; i < bal->num_cameras(); ++i) {
    problem->AddParameterBlock(bal->mutable_camera(i), camera_size);
  }
  for (int j = 0; j < bal->num_points(); ++j) {
    problem->AddParameterBlock(bal->mutable_point(j), BalProblem::kPointSize);
  }
  for (int k = 0; k < bal->num_observations(); ++k) {
    double* camera = bal->mutable_camera_for_observation(k);
    double* point = bal->mutable_point_for_observation(k);
    ceres::CostFunction* cost =
        NewReprojectionCost(model, camera, bal->observed_x(k), bal->observed_y(k));
    problem->AddResidualBlock(cost, shared_loss, camera, point);
  }
}

bool ObservationResidual(CameraModel model, const BalProblem& bal, int k, double residual[2]) {
  const double* camera = bal.camera_for_observation(k);
  const double* point = bal.point_for_observation(k);
  if (model == CameraModel::kBal) {
    return BalReprojectionError::Residual(camera, point, bal.observed_x(k), bal.observed_y(k),
                                          residual);
  }
  return SsbaReprojectionError::Residual(camera, point, bal.observed_x(k), bal.observed_y(k),
                                         residual);
}

void ComputeResidualNorms(CameraModel model, const BalProblem& bal, std::vector<double>* norms) {
  CHECK(norms != nullptr);
  norms->resize(bal.num_observations());
  for (int k = 0; k < bal.num_observations(); ++k) {
    double r[2];
    (*norms)[k] = ObservationResidual(model, bal, k, r)
                      ? std::sqrt(r[0] * r[0] + r[1] * r[1])
                      : std::numeric_limits<double>::infinity();
  }
}

double InlierFraction(const std::vector<double>& norms, double threshold) {
  if (norms.empty()) return 0.0;
  size_t inliers = 0;
  for (double n : norms) {
    if (n <= threshold) ++inliers;
  }
  return static_cast<double>(inliers) / static_cast<double>(norms.size());
}

double EvaluateCost(CameraModel model, const BalProblem& bal, const ceres::LossFunction* loss) {
  double cost = 0.0;
  for (int k = 0; k < bal.num_observations(); ++k) {
    double r[2];
    if (!ObservationResidual(model, bal, k, r)) return std::numeric_limits<double>::infinity();
    const double s = r[0] * r[0] + r[1] * r[1];
    if (loss == nullptr) {
      cost += 0.5 * s;
    } else {
      double rho[3];
      loss->Evaluate(s, rho);
      cost += 0.5 * rho[0];
    }
  }
  return cost;
}

}  // namespace bal
}  // namespace ceres_asker
