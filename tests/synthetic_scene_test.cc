// Tests of the synthetic bundle adjustment scenes.
#include "examples/bal/synthetic_scene.h"

#include <algorithm>
#include <memory>
#include <cmath>
#include <vector>

#include "ceres/problem.h"
#include "ceres/rotation.h"
#include "ceres/solver.h"
#include "examples/bal/bal_problem.h"
#include "examples/bal/camera_models.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace ceres_asker {
namespace bal {
namespace {

void ExpectIdentical(const BalProblem& a, const BalProblem& b) {
  EXPECT_EQ(a.camera_index(), b.camera_index());
  EXPECT_EQ(a.point_index(), b.point_index());
  EXPECT_EQ(a.observations(), b.observations());
  EXPECT_EQ(a.cameras(), b.cameras());
  EXPECT_EQ(a.points(), b.points());
}

// P_z of the point of observation k in its camera's frame.
double Depth(const BalProblem& bal, int k) {
  const double* camera = bal.camera_for_observation(k);
  double P[3];
  ceres::AngleAxisRotatePoint(camera, bal.point_for_observation(k), P);
  return P[2] + camera[5];
}

TEST(SyntheticScene, Deterministic) {
  SyntheticSceneOptions options;
  BalProblem truth_a, truth_b;
  std::vector<bool> outliers_a, outliers_b;
  const BalProblem a = MakeSyntheticScene(options, &truth_a, &outliers_a);
  const BalProblem b = MakeSyntheticScene(options, &truth_b, &outliers_b);
  ExpectIdentical(a, b);
  ExpectIdentical(truth_a, truth_b);
  EXPECT_EQ(outliers_a, outliers_b);
  // Without the optional outputs: the same scene.
  ExpectIdentical(MakeSyntheticScene(options, nullptr), a);

  options.seed = 43;
  const BalProblem c = MakeSyntheticScene(options, nullptr);
  EXPECT_NE(c.points(), a.points());
}

TEST(SyntheticScene, Sizes) {
  SyntheticSceneOptions options;
  BalProblem truth;
  const BalProblem initial = MakeSyntheticScene(options, &truth);
  EXPECT_EQ(initial.num_cameras(), options.num_cameras);
  EXPECT_EQ(initial.num_points(), options.num_points);
  EXPECT_EQ(truth.num_cameras(), options.num_cameras);
  EXPECT_EQ(truth.num_points(), options.num_points);
  // The same observations in both.
  EXPECT_EQ(initial.camera_index(), truth.camera_index());
  EXPECT_EQ(initial.point_index(), truth.point_index());
  EXPECT_EQ(initial.observations(), truth.observations());

  const double expected = options.num_cameras * options.num_points *
                          options.observation_probability;
  EXPECT_NEAR(initial.num_observations(), expected, 0.1 * expected);

  // Every point is seen by at least 2 distinct cameras, every camera is used.
  std::vector<std::vector<int>> cameras_of_point(options.num_points);
  std::vector<int> observations_of_camera(options.num_cameras, 0);
  for (int k = 0; k < initial.num_observations(); ++k) {
    cameras_of_point[initial.point_index()[k]].push_back(initial.camera_index()[k]);
    ++observations_of_camera[initial.camera_index()[k]];
  }
  for (auto& cameras : cameras_of_point) {
    std::sort(cameras.begin(), cameras.end());
    EXPECT_GE(cameras.size(), 2u);
    EXPECT_EQ(std::adjacent_find(cameras.begin(), cameras.end()), cameras.end())
        << "a camera sees a point twice";
  }
  for (int count : observations_of_camera) EXPECT_GT(count, 0);
}

TEST(SyntheticScene, AtLeastTwoCamerasEvenWhenRarelyVisible) {
  SyntheticSceneOptions options;
  options.observation_probability = 0.0;
  options.num_points = 100;
  const BalProblem bal = MakeSyntheticScene(options, nullptr);
  EXPECT_EQ(bal.num_observations(), 2 * options.num_points);
}

TEST(SyntheticScene, GroundTruthFitsInliersAndOutliersAreGross) {
  SyntheticSceneOptions options;
  BalProblem truth;
  std::vector<bool> is_outlier;
  const BalProblem initial = MakeSyntheticScene(options, &truth, &is_outlier);
  ASSERT_EQ(is_outlier.size(), static_cast<size_t>(truth.num_observations()));

  std::vector<double> norms;
  ComputeResidualNorms(CameraModel::kBal, truth, &norms);
  double inlier_sum2 = 0.0;
  int inliers = 0, outliers = 0;
  double max_inlier = 0.0, min_outlier = 1e300;
  for (size_t k = 0; k < norms.size(); ++k) {
    if (is_outlier[k]) {
      ++outliers;
      min_outlier = std::min(min_outlier, norms[k]);
    } else {
      ++inliers;
      inlier_sum2 += norms[k] * norms[k];
      max_inlier = std::max(max_inlier, norms[k]);
    }
  }
  // Inliers: Gaussian noise of 0.3 px per coordinate, so E||r||^2 = 2 sigma^2.
  const double rms = std::sqrt(inlier_sum2 / inliers);
  EXPECT_NEAR(rms, options.pixel_noise * std::sqrt(2.0), 0.05 * options.pixel_noise);
  EXPECT_LT(max_inlier, 6.0 * options.pixel_noise);
  EXPECT_GE(min_outlier, options.min_outlier_offset - 6.0 * options.pixel_noise);

  // The requested fraction of outliers, both by the flags and by the norms.
  const double fraction = static_cast<double>(outliers) / norms.size();
  EXPECT_NEAR(fraction, options.outlier_fraction, 1.0 / norms.size());
  EXPECT_NEAR(InlierFraction(norms, 5.0), 1.0 - options.outlier_fraction, 1.0 / norms.size());

  // The initial guess is off: its inliers have clearly larger errors.
  std::vector<double> initial_norms;
  ComputeResidualNorms(CameraModel::kBal, initial, &initial_norms);
  EXPECT_LT(InlierFraction(initial_norms, 5.0), 0.5 * (1.0 - options.outlier_fraction));
}

TEST(SyntheticScene, ExactWithoutNoise) {
  SyntheticSceneOptions options;
  options.pixel_noise = 0.0;
  options.outlier_fraction = 0.0;
  BalProblem truth;
  MakeSyntheticScene(options, &truth);
  std::vector<double> norms;
  ComputeResidualNorms(CameraModel::kBal, truth, &norms);
  EXPECT_LT(*std::max_element(norms.begin(), norms.end()), 1e-9);
  // And the SSBA model agrees (k1 = k2 = 0).
  ComputeResidualNorms(CameraModel::kSsba, truth, &norms);
  EXPECT_LT(*std::max_element(norms.begin(), norms.end()), 1e-9);
}

TEST(SyntheticScene, PointsInFrontOfObservingCameras) {
  SyntheticSceneOptions options;
  options.num_cameras = 24;
  BalProblem truth;
  const BalProblem initial = MakeSyntheticScene(options, &truth);
  for (int k = 0; k < truth.num_observations(); ++k) {
    ASSERT_LT(Depth(truth, k), -1.0) << "observation " << k;
    ASSERT_LT(Depth(initial, k), -1.0) << "observation " << k;
  }
  // The inliers land in a plausible image (about +-250 px for f = 500).
  for (int k = 0; k < truth.num_observations(); ++k) {
    double projection[2];
    ASSERT_TRUE(BalReprojectionError::Residual(truth.camera_for_observation(k),
                                               truth.point_for_observation(k), 0.0, 0.0,
                                               projection));
    EXPECT_LT(std::abs(projection[0]), 400.0);
    EXPECT_LT(std::abs(projection[1]), 400.0);
  }
}

TEST(SyntheticScene, PerturbationMagnitudes) {
  SyntheticSceneOptions options;
  BalProblem truth;
  const BalProblem initial = MakeSyntheticScene(options, &truth);
  double point_sum2 = 0.0;
  for (size_t i = 0; i < truth.points().size(); ++i) {
    const double d = initial.points()[i] - truth.points()[i];
    point_sum2 += d * d;
  }
  EXPECT_NEAR(std::sqrt(point_sum2 / truth.points().size()), options.point_perturbation,
              0.1 * options.point_perturbation);
  for (int i = 0; i < truth.num_cameras(); ++i) {
    // Intrinsics are not perturbed.
    for (int c = 6; c < 9; ++c) EXPECT_EQ(initial.camera(i)[c], truth.camera(i)[c]);
    EXPECT_EQ(truth.camera(i)[6], options.focal);
    // The relative rotation is small.
    double Ra[9], Rb[9];
    ceres::AngleAxisToRotationMatrix(initial.camera(i), Ra);
    ceres::AngleAxisToRotationMatrix(truth.camera(i), Rb);
    double trace = 0.0;  // trace(Ra^T Rb)
    for (int e = 0; e < 9; ++e) trace += Ra[e] * Rb[e];
    const double angle = std::acos(std::min(1.0, std::max(-1.0, (trace - 1.0) / 2.0)));
    EXPECT_LT(angle, 6.0 * options.camera_rotation_perturbation);
  }
}

TEST(SyntheticScene, SolvesBackWithoutOutliers) {
  SyntheticSceneOptions options;
  options.num_cameras = 6;
  options.num_points = 150;
  options.outlier_fraction = 0.0;
  BalProblem bal = MakeSyntheticScene(options, nullptr);
  // An extra camera and point that nothing observes must not get in the way.
  const double unused_camera[9] = {0.1, 0.2, 0.3, 1, 2, 3, 500, 0, 0};
  bal.mutable_cameras()->insert(bal.mutable_cameras()->end(), unused_camera, unused_camera + 9);
  bal.mutable_points()->insert(bal.mutable_points()->end(), {7.0, 8.0, 9.0});
  ceres::Problem problem;
  BuildProblem(CameraModel::kSsba, &bal, nullptr, &problem);
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_SCHUR;
  solver_options.linear_solver_ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (int j = 0; j < bal.num_points(); ++j) {
    solver_options.linear_solver_ordering->AddElementToGroup(bal.mutable_point(j), 0);
  }
  for (int i = 0; i < bal.num_cameras(); ++i) {
    solver_options.linear_solver_ordering->AddElementToGroup(bal.mutable_camera(i), 1);
  }
  solver_options.max_num_iterations = 50;
  solver_options.num_threads = 2;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  std::vector<double> norms;
  ComputeResidualNorms(CameraModel::kSsba, bal, &norms);
  double sum2 = 0.0;
  for (double n : norms) sum2 += n * n;
  // Down to the noise level (a little below: the fit absorbs some noise).
  EXPECT_LT(std::sqrt(sum2 / norms.size()), 1.05 * options.pixel_noise * std::sqrt(2.0));
  EXPECT_EQ(bal.point(bal.num_points() - 1)[2], 9.0);
  EXPECT_EQ(bal.camera(bal.num_cameras() - 1)[5], 3.0);
}

TEST(SyntheticScene, ScalesToAMillionObservations) {
  SyntheticSceneOptions options;
  options.num_cameras = 50;
  options.num_points = 34000;
  // (Its time is benchmarks/io_benchmark's SyntheticScene.)
  BalProblem truth;
  const BalProblem bal = MakeSyntheticScene(options, &truth);
  EXPECT_GT(bal.num_observations(), 1000000);
}

}  // namespace
}  // namespace bal
}  // namespace ceres_asker
