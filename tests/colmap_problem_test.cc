// Tests of the COLMAP bundle adjustment problem (examples/colmap/
// problem_builder.h) and of robust adjustment on it (adjuster.h): the
// parameter blocks and flags, the gauge (the Jacobian has exactly COLMAP's
// 7-dimensional null space without it and none with it), write-back, outlier
// filtering, and the story: with 30 % injected outliers plain Ceres loses the
// cameras and ASKER recovers them.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/SVD"
#include "ceres/crs_matrix.h"
#include "ceres/manifold.h"
#include "ceres/problem.h"
#include "examples/colmap/adjuster.h"
#include "examples/colmap/corruption.h"
#include "examples/colmap/evaluation.h"
#include "examples/colmap/problem_builder.h"
#include "examples/colmap/synthetic_model.h"
#include "gtest/gtest.h"

namespace ceres_asker {
namespace colmap {
namespace {

Model SmallModel(int num_points = 60) {
  SyntheticModelOptions options;
  options.num_points = num_points;
  return MakeSyntheticModel(options);
}

int TangentSize(ceres::Problem* problem, double* block, int ambient) {
  const ceres::Manifold* m = problem->GetManifold(block);
  return m == nullptr ? ambient : m->TangentSize();
}

TEST(ColmapProblem, HasOneResidualPerObservationAndTheBlocksCOLMAPUses) {
  const Model model = SmallModel();
  std::string error;
  auto ba = BundleAdjustmentProblem::Create(model, BundleAdjustmentOptions(), nullptr, &error);
  ASSERT_NE(ba, nullptr) << error;
  ceres::Problem* problem = ba->problem();
  EXPECT_EQ(problem->NumResidualBlocks(), static_cast<int>(ba->index().observations.size()));
  EXPECT_EQ(problem->NumParameterBlocks(),
            static_cast<int>(2 * model.images.size() + model.points.size() + model.cameras.size()));
  // Gauge: image 0 constant, image 1's t_x constant, the others free.
  EXPECT_TRUE(problem->IsParameterBlockConstant(ba->quaternion(0)));
  EXPECT_TRUE(problem->IsParameterBlockConstant(ba->translation(0)));
  EXPECT_FALSE(problem->IsParameterBlockConstant(ba->quaternion(1)));
  EXPECT_EQ(TangentSize(problem, ba->quaternion(1), 4), 3);
  EXPECT_EQ(TangentSize(problem, ba->translation(1), 3), 2);
  EXPECT_EQ(TangentSize(problem, ba->translation(2), 3), 3);
  // Intrinsics, COLMAP's defaults: the principal point held.
  for (size_t c = 0; c < model.cameras.size(); ++c) {
    const int n = NumCameraParams(model.cameras[c].model);
    EXPECT_EQ(TangentSize(problem, ba->camera(static_cast<int>(c)), n), n - 2);
  }
}

TEST(ColmapProblem, IntrinsicsFollowTheRefineFlags) {
  const Model model = SmallModel();
  std::string error;
  BundleAdjustmentOptions options;
  options.refine_principal_point = true;
  auto all = BundleAdjustmentProblem::Create(model, options, nullptr, &error);
  ASSERT_NE(all, nullptr) << error;
  EXPECT_EQ(all->problem()->GetManifold(all->camera(0)), nullptr);
  EXPECT_FALSE(all->problem()->IsParameterBlockConstant(all->camera(0)));

  options = BundleAdjustmentOptions();
  options.refine_focal_length = false;
  options.refine_extra_params = false;
  auto none = BundleAdjustmentProblem::Create(model, options, nullptr, &error);
  ASSERT_NE(none, nullptr) << error;
  for (size_t c = 0; c < model.cameras.size(); ++c) {
    EXPECT_TRUE(none->problem()->IsParameterBlockConstant(none->camera(static_cast<int>(c))));
  }

  options = BundleAdjustmentOptions();
  options.refine_extra_params = false;  // focal only
  auto focal = BundleAdjustmentProblem::Create(model, options, nullptr, &error);
  ASSERT_NE(focal, nullptr) << error;
  for (size_t c = 0; c < model.cameras.size(); ++c) {
    const CameraModelId m = model.cameras[c].model;
    EXPECT_EQ(TangentSize(focal->problem(), focal->camera(static_cast<int>(c)), NumCameraParams(m)),
              static_cast<int>(FocalLengthIndices(m).size()));
  }
}

// The dimension of the null space of the problem's Jacobian (in tangent
// coordinates), from its singular values.
int NullSpaceDimension(ceres::Problem* problem) {
  ceres::CRSMatrix crs;
  ceres::Problem::EvaluateOptions options;
  problem->Evaluate(options, nullptr, nullptr, nullptr, &crs);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) J(r, crs.cols[k]) = crs.values[k];
  }
  // Constant blocks have all-zero columns: drop them. Scale the others, so
  // that focal lengths (~500 px) and rotations compare.
  int kept = 0;
  for (int c = 0; c < J.cols(); ++c) {
    const double norm = J.col(c).norm();
    if (norm > 0) J.col(kept++) = J.col(c) / norm;
  }
  J.conservativeResize(Eigen::NoChange, kept);
  const Eigen::VectorXd s = Eigen::JacobiSVD<Eigen::MatrixXd>(J).singularValues();
  int null = 0;
  for (int i = 0; i < s.size(); ++i) null += s(i) < 1e-7 * s(0);
  return null;
}

TEST(ColmapProblem, GaugeRemovesExactlyTheSevenSimilarityDirections) {
  SyntheticModelOptions generate;
  generate.num_points = 40;
  generate.pixel_noise = 0.0;
  const Model model = MakeSyntheticModel(generate);
  std::string error;
  BundleAdjustmentOptions options;
  options.refine_focal_length = false;  // the intrinsics are not part of the gauge
  options.refine_extra_params = false;
  options.fix_gauge = false;
  auto free = BundleAdjustmentProblem::Create(model, options, nullptr, &error);
  ASSERT_NE(free, nullptr) << error;
  EXPECT_EQ(NullSpaceDimension(free->problem()), 7);
  options.fix_gauge = true;
  auto fixed = BundleAdjustmentProblem::Create(model, options, nullptr, &error);
  ASSERT_NE(fixed, nullptr) << error;
  EXPECT_EQ(NullSpaceDimension(fixed->problem()), 0);
  // COLMAP's default intrinsics add no direction of their own here.
  auto defaults = BundleAdjustmentProblem::Create(model, BundleAdjustmentOptions(), nullptr, &error);
  ASSERT_NE(defaults, nullptr) << error;
  EXPECT_EQ(NullSpaceDimension(defaults->problem()), 0);
}

TEST(ColmapProblem, UpdateModelWritesBackInColmapOrder) {
  const Model model = SmallModel();
  std::string error;
  auto ba = BundleAdjustmentProblem::Create(model, BundleAdjustmentOptions(), nullptr, &error);
  ASSERT_NE(ba, nullptr) << error;
  ba->point(3)[1] = 42.0;
  ba->camera(2)[0] = 777.0;
  ba->quaternion(4)[0] = 0.0;  // qx
  ba->quaternion(4)[1] = 0.0;  // qy
  ba->quaternion(4)[2] = 0.6;  // qz
  ba->quaternion(4)[3] = 0.8;  // qw
  Model updated = model;
  ba->UpdateModel(&updated);
  EXPECT_EQ(updated.points[3].xyz[1], 42.0);
  EXPECT_EQ(updated.cameras[2].params[0], 777.0);
  EXPECT_DOUBLE_EQ(updated.images[4].qvec[0], 0.8);
  EXPECT_DOUBLE_EQ(updated.images[4].qvec[3], 0.6);
  for (int c = 0; c < 4; ++c) EXPECT_NEAR(updated.images[1].qvec[c], model.images[1].qvec[c], 1e-15);
}

TEST(ColmapProblem, RejectsAnInconsistentModel) {
  Model model = SmallModel();
  model.points[0].track[0].image_id = 12345;
  std::string error;
  EXPECT_EQ(BundleAdjustmentProblem::Create(model, BundleAdjustmentOptions(), nullptr, &error),
            nullptr);
  EXPECT_NE(error.find("12345"), std::string::npos) << error;
}

TEST(ColmapFilter, RemovesFlaggedObservationsAndPointsLeftWithOne) {
  Model model = SmallModel(20);
  ModelIndex index;
  std::string error;
  ASSERT_TRUE(IndexModel(model, &index, &error)) << error;
  std::vector<bool> flagged(index.observations.size(), false);
  // Flag all but one observation of point 0 and one of point 1.
  int point0 = 0;
  for (size_t k = 0; k < index.observations.size(); ++k) {
    if (index.observations[k].point_index == 0 && point0++ > 0) flagged[k] = true;
    if (index.observations[k].point_index == 1 && !flagged[k]) {
      flagged[k] = true;
      break;
    }
  }
  const size_t before = model.points.size();
  const int track1 = static_cast<int>(model.points[1].track.size());
  int points_removed = 0;
  const int removed = FilterObservations(flagged, &model, &points_removed);
  EXPECT_EQ(points_removed, 1 + (track1 - 1 < 2 ? 1 : 0));
  EXPECT_EQ(model.points.size(), before - points_removed);
  ASSERT_TRUE(IndexModel(model, &index, &error)) << error;  // still consistent
  EXPECT_GE(removed, point0);
}

// ---------------------------------------------------------------------------
// The story on a generated model with 30 % gross outliers.

struct Outcome {
  PoseErrors poses;
  Classification classification;
};

Outcome Adjust(const std::string& method) {
  SyntheticModelOptions generate;
  generate.num_points = 250;
  // As with a real COLMAP model, the reference is the least-squares
  // adjustment of the clean observations; the corrupted copy starts from it.
  Model reference = MakeSyntheticModel(generate);
  AdjusterOptions clean;
  clean.method = "ceres_trivial";
  AdjusterResult clean_result;
  std::string clean_error;
  EXPECT_TRUE(RunAdjustment(clean, &reference, &clean_result, &clean_error)) << clean_error;
  Model model = reference;
  CorruptionOptions corrupt;
  corrupt.outlier_fraction = 0.3;
  corrupt.rotation_perturbation = 0.01;
  corrupt.translation_perturbation = 0.005;
  corrupt.point_perturbation = 0.005;
  std::vector<bool> is_outlier;
  std::string error;
  EXPECT_TRUE(CorruptModel(corrupt, &model, &is_outlier, &error)) << error;
  AdjusterOptions options;
  options.method = method;
  options.tau = 2.0;  // pixel noise 0.3
  AdjusterResult result;
  EXPECT_TRUE(RunAdjustment(options, &model, &result, &error)) << error;
  Outcome outcome;
  EXPECT_TRUE(ComparePoses(reference, model, SceneSize(reference), &outcome.poses, &error))
      << error;
  outcome.classification = Classify(is_outlier, result.is_flagged);
  std::printf("%s: max rotation error %.4f deg, max centre error %.5f of the scene, "
              "outlier precision %.4f recall %.4f\n",
              method.c_str(), outcome.poses.max_rotation_error_deg, outcome.poses.max_center_error,
              outcome.classification.precision(), outcome.classification.recall());
  return outcome;
}

TEST(ColmapRobustStory, TrivialLossLosesTheCamerasWithThirtyPercentOutliers) {
  const Outcome trivial = Adjust("ceres_trivial");
  EXPECT_GT(trivial.poses.max_rotation_error_deg, /*max_rotation_error_deg=*/0.1);
}

TEST(ColmapRobustStory, AskerRecoversEveryCameraWithThirtyPercentOutliers) {
  const Outcome asker = Adjust("asker");
  EXPECT_LT(asker.poses.max_rotation_error_deg, /*max_rotation_error_deg=*/0.1);
  EXPECT_LT(asker.poses.max_center_error, /*max_center_error=*/0.01);
  EXPECT_GT(asker.classification.precision(), 0.95);
  EXPECT_GT(asker.classification.recall(), 0.95);
}

// The callbacks of AdjusterOptions (the Python package's interrupt check):
// an abort ends the run with its last iterate, not with an error, for
// ceres_asker's methods and for plain Ceres alike.
class AbortAfter : public IterationCallback, public ceres::IterationCallback {
 public:
  explicit AbortAfter(int n) : n_(n) {}
  ceres::CallbackReturnType operator()(const IterationRecord&) override { return Count(); }
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return Count();
  }
  int calls = 0;

 private:
  ceres::CallbackReturnType Count() {
    return ++calls >= n_ ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }
  int n_;
};

// SmallModel() with that fraction of gross outliers and its points moved.
Model CorruptedSmallModel(double outlier_fraction, double point_perturbation) {
  Model model = SmallModel();
  CorruptionOptions corrupt;
  corrupt.outlier_fraction = outlier_fraction;
  corrupt.point_perturbation = point_perturbation;
  std::vector<bool> is_outlier;
  std::string error;
  EXPECT_TRUE(CorruptModel(corrupt, &model, &is_outlier, &error)) << error;
  return model;
}

TEST(ColmapAdjuster, ACallbackAbortEndsTheRunWithItsIterate) {
  for (const std::string method : {"asker", "ceres_trivial"}) {
    Model model = CorruptedSmallModel(0.2, 0.01);
    std::string error;
    const Model start = model;
    AbortAfter abort(10);
    AdjusterOptions options;
    options.method = method;
    options.callbacks.push_back(&abort);
    options.ceres_callbacks.push_back(&abort);
    AdjusterResult result;
    ASSERT_TRUE(RunAdjustment(options, &model, &result, &error)) << method << ": " << error;
    EXPECT_EQ(abort.calls, 10) << method;
    const ceres::TerminationType termination = method == "asker"
                                                   ? result.summary.termination_type
                                                   : result.ceres_summary.termination_type;
    EXPECT_EQ(termination, ceres::USER_FAILURE) << method;
    EXPECT_LT(result.final_cost, result.initial_cost) << method;
    // The model holds that iterate: not the start.
    EXPECT_NE(model.points[0].xyz[0], start.points[0].xyz[0]) << method;
  }
}

// AdjusterOptions::initial_weight_floor reaches ASKER: at 0 no block's
// scale is raised above s0; the default raises those the widened kernel
// gives less than half their weight (here: the gross outliers).
TEST(ColmapAdjuster, TheInitialWeightFloorReachesAsker) {
  int raised[2] = {-1, -1};
  for (int k = 0; k < 2; ++k) {
    Model model = CorruptedSmallModel(0.3, 0.0);
    std::string error;
    AdjusterOptions options;
    options.method = "asker";
    options.max_num_iterations = 2;
    options.initial_weight_floor = k == 0 ? 0.0 : -1.0;
    AdjusterResult result;
    ASSERT_TRUE(RunAdjustment(options, &model, &result, &error)) << error;
    raised[k] = result.summary.num_raised_initial_scales;
  }
  EXPECT_EQ(raised[0], 0);
  EXPECT_GT(raised[1], 0);
}

// AdjusterOptions::linear_solver reaches every method: the run reports the
// solver it was given and ends where the default SPARSE_SCHUR ends (the
// direct ones to 1e-6 of the cost; ITERATIVE_SCHUR's inexact steps take
// another path, which after 30 iterations of the trivial loss on 20 %
// outliers is 0.19 % lower: to 1e-2).
TEST(ColmapAdjuster, TheLinearSolverReachesEveryMethod) {
  const Model corrupted = CorruptedSmallModel(0.2, 0.01);
  std::string error;
  struct Case {
    ceres::LinearSolverType solver;
    ceres::PreconditionerType preconditioner;
    double tolerance;
  };
  const Case cases[] = {{ceres::SPARSE_SCHUR, ceres::SCHUR_JACOBI, 0.0},
                        {ceres::DENSE_SCHUR, ceres::SCHUR_JACOBI, 1e-6},
                        {ceres::SPARSE_NORMAL_CHOLESKY, ceres::JACOBI, 1e-6},
                        {ceres::ITERATIVE_SCHUR, ceres::SCHUR_JACOBI, 1e-2}};
  for (const std::string method : {"asker", "ceres_trivial"}) {
    double reference_cost = 0.0;
    for (const Case& c : cases) {
      SCOPED_TRACE(method + " " + ceres::LinearSolverTypeToString(c.solver));
      Model model = corrupted;
      AdjusterOptions options;
      options.method = method;
      options.tau = 2.0;
      options.max_num_iterations = 30;
      options.linear_solver = c.solver;
      options.preconditioner = c.preconditioner;
      AdjusterResult result;
      ASSERT_TRUE(RunAdjustment(options, &model, &result, &error)) << error;
      const ceres::LinearSolverType given = method == "asker"
                                                ? result.summary.linear_solver_type_given
                                                : result.ceres_summary.linear_solver_type_given;
      EXPECT_EQ(given, c.solver);
      if (c.solver == ceres::SPARSE_SCHUR) reference_cost = result.final_cost;
      EXPECT_NEAR(result.final_cost, reference_cost, c.tolerance * reference_cost);
      EXPECT_LT(result.final_cost, result.initial_cost);
    }
  }
}

TEST(ColmapAdjuster, RefusesAPreconditionerItsLinearSolverCannotTake) {
  AdjusterOptions options;
  options.linear_solver = ceres::CGNR;
  options.preconditioner = ceres::SCHUR_JACOBI;  // Ceres CHECK-fails on this pair
  std::string error;
  EXPECT_FALSE(ValidateAdjusterOptions(options, &error));
  EXPECT_NE(error.find("SCHUR_JACOBI"), std::string::npos) << error;
  EXPECT_NE(error.find("CGNR"), std::string::npos) << error;
  Model model = SmallModel();
  AdjusterResult result;
  EXPECT_FALSE(RunAdjustment(options, &model, &result, &error));
  options.preconditioner = ceres::JACOBI;
  EXPECT_TRUE(ValidateAdjusterOptions(options, &error)) << error;
}

}  // namespace
}  // namespace colmap
}  // namespace ceres_asker
