// A synthetic bundle adjustment scene with a known ground truth and a
// controlled fraction of gross outliers.
//
// The cameras sit on a ring of radius 6 around the origin (with a little
// height variation) and look at the origin; the points are uniform in the
// cube [-1.5, 1.5]^3, so every point is in front of every camera. All cameras
// share the focal length, with k1 = k2 = 0. Observations are the exact BAL
// projections plus Gaussian pixel noise; a given fraction of them is then
// replaced by gross outliers. The returned problem has the same observations
// as the ground truth, with the cameras and points perturbed (the initial
// guess of a solver).
#ifndef CERES_ASKER_EXAMPLES_BAL_SYNTHETIC_SCENE_H_
#define CERES_ASKER_EXAMPLES_BAL_SYNTHETIC_SCENE_H_

#include <vector>

#include "examples/bal/bal_problem.h"

namespace ceres_asker {
namespace bal {

struct SyntheticSceneOptions {
  // At least 2.
  int num_cameras = 10;
  // At least 1.
  int num_points = 500;
  // Each point is seen by each camera with this probability; points seen by
  // fewer than 2 cameras get extra random cameras up to 2.
  double observation_probability = 0.6;
  // Standard deviation of the Gaussian noise on each pixel coordinate.
  double pixel_noise = 0.3;
  // This fraction of the observations (rounded to the nearest count) is
  // replaced by gross outliers: the true projection plus an offset uniform in
  // [-outlier_magnitude, outlier_magnitude]^2, redrawn while its length is
  // below min_outlier_offset.
  double outlier_fraction = 0.3;
  double outlier_magnitude = 300.0;
  double min_outlier_offset = 20.0;
  // Focal length in pixels (all cameras).
  double focal = 500.0;
  // Initial guess noise (Gaussian standard deviations): each camera rotation
  // is composed with a random rotation of about this angle per axis (rad),
  // its translation and every point get this much noise per coordinate
  // (world units; the scene is about 12 units across).
  double camera_rotation_perturbation = 0.02;
  double camera_translation_perturbation = 0.05;
  double point_perturbation = 0.1;
  unsigned seed = 42;
};

// Builds a scene. Returns the perturbed initial guess; if ground_truth is not
// null it receives the true cameras and points with the same observations.
// If is_outlier is not null, (*is_outlier)[k] tells whether observation k is
// a gross outlier. Deterministic for given options (own random
// distributions on std::mt19937), and linear in num_cameras * num_points.
BalProblem MakeSyntheticScene(const SyntheticSceneOptions& options, BalProblem* ground_truth,
                              std::vector<bool>* is_outlier = nullptr);

}  // namespace bal
}  // namespace ceres_asker

#endif  // CERES_ASKER_EXAMPLES_BAL_SYNTHETIC_SCENE_H_
