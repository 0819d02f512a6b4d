#include "examples/bal/synthetic_scene.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>
#include <vector>

#include "ceres/rotation.h"
#include "examples/bal/camera_models.h"
#include "examples/bal/scene_geometry.h"
#include "examples/random.h"
#include "glog/logging.h"

namespace ceres_asker {
namespace bal {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRingRadius = 6.0;
constexpr double kRingHeight = 0.5;    // camera heights are uniform in ±this
constexpr double kCloudHalfSize = 1.5;  // points are uniform in ±this cube

// A BAL camera at centre c looking at the origin (down its -z axis), with
// the world y axis as "up".
void LookAtOrigin(const double c[3], double focal, double camera[9]) {
  double z[3] = {c[0], c[1], c[2]};  // the camera's +z points away from the scene
  Normalize(z);
  const double up[3] = {0.0, 1.0, 0.0};
  double x[3];
  Cross(up, z, x);
  Normalize(x);
  double y[3];
  Cross(z, x, y);
  const double R[9] = {x[0], x[1], x[2], y[0], y[1], y[2], z[0], z[1], z[2]};  // rows
  ceres::RotationMatrixToAngleAxis(ceres::RowMajorAdapter3x3(R), camera);
  for (int i = 0; i < 3; ++i) {
    camera[3 + i] = -(R[3 * i] * c[0] + R[3 * i + 1] * c[1] + R[3 * i + 2] * c[2]);
  }
  camera[6] = focal;
  camera[7] = 0.0;
  camera[8] = 0.0;
}

}  // namespace

BalProblem MakeSyntheticScene(const SyntheticSceneOptions& options, BalProblem* ground_truth,
                              std::vector<bool>* is_outlier) {
  CHECK_GE(options.num_cameras, 2);
  CHECK_GE(options.num_points, 1);
  CHECK(options.observation_probability >= 0.0 && options.observation_probability <= 1.0);
  CHECK(options.outlier_fraction >= 0.0 && options.outlier_fraction <= 1.0);
  CHECK_GE(options.outlier_magnitude, 0.0);
  CHECK_LT(options.min_outlier_offset, options.outlier_magnitude * std::sqrt(2.0))
      << "no offset in the square is long enough";
  CHECK_GT(options.focal, 0.0);

  Random random(options.seed);
  const int num_cameras = options.num_cameras;
  const int num_points = options.num_points;

  // Ground truth cameras on the ring and points in the cube.
  BalProblem truth(num_cameras, num_points);
  const double phase = random.Uniform(0.0, 2.0 * kPi);
  for (int i = 0; i < num_cameras; ++i) {
    const double angle = phase + 2.0 * kPi * i / num_cameras;
    const double centre[3] = {kRingRadius * std::cos(angle),
                              random.Uniform(-kRingHeight, kRingHeight),
                              kRingRadius * std::sin(angle)};
    LookAtOrigin(centre, options.focal, truth.mutable_camera(i));
  }
  for (int j = 0; j < num_points; ++j) {
    double* X = truth.mutable_point(j);
    for (int c = 0; c < 3; ++c) X[c] = random.Uniform(-kCloudHalfSize, kCloudHalfSize);
  }

  // Visibility and exact projections.
  std::vector<char> seen(num_cameras, 0);
  for (int j = 0; j < num_points; ++j) {
    std::fill(seen.begin(), seen.end(), 0);
    int count = 0;
    for (int i = 0; i < num_cameras; ++i) {
      if (random.Uniform() < options.observation_probability) {
        seen[i] = 1;
        ++count;
      }
    }
    while (count < 2) {
      const int i = random.UniformInt(num_cameras);
      if (!seen[i]) {
        seen[i] = 1;
        ++count;
      }
    }
    for (int i = 0; i < num_cameras; ++i) {
      if (!seen[i]) continue;
      double projection[2];
      CHECK(BalReprojectionError::Residual(truth.camera(i), truth.point(j), 0.0, 0.0,
                                           projection));
      truth.AddObservation(i, j, projection[0], projection[1]);
    }
  }

  // Choose the outliers (partial Fisher-Yates shuffle), then add the noise.
  const int num_observations = truth.num_observations();
  const int num_outliers = static_cast<int>(std::min<double>(
      num_observations, std::floor(options.outlier_fraction * num_observations + 0.5)));
  std::vector<bool> outlier(num_observations, false);
  {
    std::vector<int> order(num_observations);
    std::iota(order.begin(), order.end(), 0);
    for (int i = 0; i < num_outliers; ++i) {
      const int pick = i + random.UniformInt(num_observations - i);
      std::swap(order[i], order[pick]);
      outlier[order[i]] = true;
    }
  }
  const double min_offset2 = options.min_outlier_offset * options.min_outlier_offset;
  for (int k = 0; k < num_observations; ++k) {
    double* xy = truth.mutable_observation(k);
    if (outlier[k]) {
      double dx = 0.0, dy = 0.0;
      do {
        dx = random.Uniform(-options.outlier_magnitude, options.outlier_magnitude);
        dy = random.Uniform(-options.outlier_magnitude, options.outlier_magnitude);
      } while (dx * dx + dy * dy < min_offset2);
      xy[0] += dx;
      xy[1] += dy;
    } else {
      xy[0] += options.pixel_noise * random.Normal();
      xy[1] += options.pixel_noise * random.Normal();
    }
  }

  // The initial guess: perturbed cameras and points.
  BalProblem initial = truth;
  for (int i = 0; i < num_cameras; ++i) {
    double* camera = initial.mutable_camera(i);
    const double delta[3] = {options.camera_rotation_perturbation * random.Normal(),
                             options.camera_rotation_perturbation * random.Normal(),
                             options.camera_rotation_perturbation * random.Normal()};
    ComposeRotation(delta, camera);
    for (int c = 3; c < 6; ++c) {
      camera[c] += options.camera_translation_perturbation * random.Normal();
    }
  }
  for (int j = 0; j < num_points; ++j) {
    double* X = initial.mutable_point(j);
    for (int c = 0; c < 3; ++c) X[c] += options.point_perturbation * random.Normal();
  }

  if (ground_truth != nullptr) *ground_truth = std::move(truth);
  if (is_outlier != nullptr) *is_outlier = std::move(outlier);
  return initial;
}

}  // namespace bal
}  // namespace ceres_asker
