// Tests of the BAL and SSBA reprojection costs: analytic Jacobians against
// automatic differentiation of independently written functors, the problem
// builder, and regression values of the initial costs of real BAL files.
#include "examples/bal/camera_models.h"

#include <cmath>
#include <fstream>
#include <memory>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "ceres/autodiff_cost_function.h"
#include "ceres/numeric_diff_cost_function.h"
#include "ceres/problem.h"
#include "ceres/rotation.h"
#include "ceres_asker/smooth_truncated_loss.h"
#include "examples/bal/bal_problem.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace ceres_asker {
namespace bal {
namespace {

// The models written directly from their definitions, for AutoDiff.
struct BalFunctor {
  BalFunctor(double x, double y) : observed_x(x), observed_y(y) {}
  template <typename T>
  bool operator()(const T* camera, const T* point, T* residual) const {
    T P[3];
    ceres::AngleAxisRotatePoint(camera, point, P);
    for (int i = 0; i < 3; ++i) P[i] += camera[3 + i];
    const T px = -P[0] / P[2];
    const T py = -P[1] / P[2];
    const T r2 = px * px + py * py;
    const T factor = T(1.0) + camera[7] * r2 + camera[8] * r2 * r2;
    residual[0] = camera[6] * factor * px - observed_x;
    residual[1] = camera[6] * factor * py - observed_y;
    return true;
  }
  double observed_x, observed_y;
};

struct SsbaFunctor {
  SsbaFunctor(double f, double k1, double k2, double x, double y)
      : f(f), k1(k1), k2(k2), observed_x(x), observed_y(y) {}
  template <typename T>
  bool operator()(const T* camera, const T* point, T* residual) const {
    T P[3];
    ceres::AngleAxisRotatePoint(camera, point, P);
    for (int i = 0; i < 3; ++i) P[i] += camera[3 + i];
    const T px = -P[0] / P[2];
    const T py = -P[1] / P[2];
    const T rho2 = f * f * (px * px + py * py);  // pixel radius squared
    const T factor = T(1.0) + k1 * rho2 + k2 * rho2 * rho2;
    residual[0] = f * factor * px - observed_x;
    residual[1] = f * factor * py - observed_y;
    return true;
  }
  double f, k1, k2, observed_x, observed_y;
};

struct Jacobians {
  double residual[2];
  std::vector<double> camera;
  std::vector<double> point;
};

Jacobians EvaluateCost(const ceres::CostFunction& cost, const double* camera,
                       const double* point, int camera_size) {
  Jacobians out;
  out.camera.assign(2 * camera_size, 0.0);
  out.point.assign(6, 0.0);
  const double* parameters[2] = {camera, point};
  double* jacobians[2] = {out.camera.data(), out.point.data()};
  EXPECT_TRUE(cost.Evaluate(parameters, out.residual, jacobians));
  return out;
}

double MaxAbs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

// Residuals agree to 1e-10 relative; each Jacobian to `tolerance` relative
// to its largest entry (the columns differ by orders of magnitude: d/dk2 is
// tiny next to d/df).
::testing::AssertionResult Close(const Jacobians& analytic, const Jacobians& reference,
                                 double tolerance, const std::string& what) {
  for (int i = 0; i < 2; ++i) {
    if (std::abs(analytic.residual[i] - reference.residual[i]) >
        1e-10 * std::max(1.0, std::abs(reference.residual[i]))) {
      return ::testing::AssertionFailure() << what << " residual " << i << ": "
                                           << analytic.residual[i] << " vs "
                                           << reference.residual[i];
    }
  }
  const double camera_scale = std::max(1.0, MaxAbs(reference.camera));
  for (size_t i = 0; i < reference.camera.size(); ++i) {
    if (std::abs(analytic.camera[i] - reference.camera[i]) > tolerance * camera_scale) {
      return ::testing::AssertionFailure() << what << " camera Jacobian entry " << i << ": "
                                           << analytic.camera[i] << " vs " << reference.camera[i];
    }
  }
  const double point_scale = std::max(1.0, MaxAbs(reference.point));
  for (size_t i = 0; i < reference.point.size(); ++i) {
    if (std::abs(analytic.point[i] - reference.point[i]) > tolerance * point_scale) {
      return ::testing::AssertionFailure() << what << " point Jacobian entry " << i << ": "
                                           << analytic.point[i] << " vs " << reference.point[i];
    }
  }
  return ::testing::AssertionSuccess();
}

// A random camera (with a chosen rotation) and a point in front of it.
void RandomCameraAndPoint(std::mt19937* rng, const double rotation[3], double camera[9],
                          double point[3]) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 3; ++i) camera[i] = rotation[i];
  for (int i = 0; i < 3; ++i) point[i] = 2.0 * u(*rng);
  double rotated[3];
  ceres::AngleAxisRotatePoint(camera, point, rotated);
  // P_z between -3 and -7, lateral offsets up to about 0.3 * |P_z|.
  const double depth = 5.0 + 2.0 * u(*rng);
  camera[3] = -rotated[0] + 1.5 * u(*rng);
  camera[4] = -rotated[1] + 1.5 * u(*rng);
  camera[5] = -rotated[2] - depth;
  camera[6] = 600.0 + 200.0 * u(*rng);
}

std::vector<std::vector<double>> TestRotations(std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::vector<double>> rotations = {
      {0.0, 0.0, 0.0},           // exactly zero
      {1e-9, -2e-9, 5e-10},      // below the first-order threshold
      {3e-8, 1e-8, -2e-8},       // just above it
      {1e-5, -2e-5, 3e-5},       // small
      {0.0, 0.0, 3.0},           // near pi
      {2.0, -1.5, 1.0},          // beyond pi
  };
  for (int i = 0; i < 6; ++i) rotations.push_back({u(*rng), u(*rng), u(*rng)});
  return rotations;
}

TEST(BalReprojectionError, JacobiansMatchAutoDiff) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const auto& rotation : TestRotations(&rng)) {
    double camera[9], point[3];
    RandomCameraAndPoint(&rng, rotation.data(), camera, point);
    camera[7] = 0.1 * u(rng);
    camera[8] = 0.05 * u(rng);
    const double ox = 100.0 * u(rng), oy = 100.0 * u(rng);
    BalReprojectionError analytic(ox, oy);
    ceres::AutoDiffCostFunction<BalFunctor, 2, 9, 3> autodiff(new BalFunctor(ox, oy));
    EXPECT_TRUE(Close(EvaluateCost(analytic, camera, point, 9), EvaluateCost(autodiff, camera, point, 9),
                1e-9, "rotation " + std::to_string(rotation[0])));
  }
}

TEST(SsbaReprojectionError, JacobiansMatchAutoDiff) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const auto& rotation : TestRotations(&rng)) {
    double camera[9], point[3];
    RandomCameraAndPoint(&rng, rotation.data(), camera, point);
    // Distortion in the pixel radius: k1 rho^2 is a few percent at 200 px.
    const double k1 = 1e-6 * u(rng), k2 = 1e-12 * u(rng);
    const double ox = 100.0 * u(rng), oy = 100.0 * u(rng);
    SsbaReprojectionError analytic(camera[6], k1, k2, ox, oy);
    ceres::AutoDiffCostFunction<SsbaFunctor, 2, 6, 3> autodiff(
        new SsbaFunctor(camera[6], k1, k2, ox, oy));
    EXPECT_TRUE(Close(EvaluateCost(analytic, camera, point, 6), EvaluateCost(autodiff, camera, point, 6),
                1e-9, "rotation " + std::to_string(rotation[0])));
  }
}

TEST(BalReprojectionError, JacobiansMatchNumericDiff) {
  // An independent check of the functor-free formula with central
  // differences (looser tolerance).
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double rotation[3] = {0.3, -0.2, 0.5};
  double camera[9], point[3];
  RandomCameraAndPoint(&rng, rotation, camera, point);
  camera[7] = -0.05;
  camera[8] = 0.01;
  BalReprojectionError analytic(10.0, -20.0);
  ceres::NumericDiffCostFunction<BalFunctor, ceres::CENTRAL, 2, 9, 3> numeric(
      new BalFunctor(10.0, -20.0));
  EXPECT_TRUE(Close(EvaluateCost(analytic, camera, point, 9), EvaluateCost(numeric, camera, point, 9),
              1e-6, "numeric"));
}

TEST(BalReprojectionError, PartialJacobianRequests) {
  std::mt19937 rng(5);
  const double rotation[3] = {0.1, 0.2, 0.3};
  double camera[9], point[3];
  RandomCameraAndPoint(&rng, rotation, camera, point);
  BalReprojectionError cost(1.0, 2.0);
  const Jacobians full = EvaluateCost(cost, camera, point, 9);
  const double* parameters[2] = {camera, point};
  double residual[2];
  std::vector<double> point_jacobian(6);
  double* only_point[2] = {nullptr, point_jacobian.data()};
  ASSERT_TRUE(cost.Evaluate(parameters, residual, only_point));
  EXPECT_EQ(point_jacobian, full.point);
  std::vector<double> camera_jacobian(18);
  double* only_camera[2] = {camera_jacobian.data(), nullptr};
  ASSERT_TRUE(cost.Evaluate(parameters, residual, only_camera));
  EXPECT_EQ(camera_jacobian, full.camera);
  ASSERT_TRUE(cost.Evaluate(parameters, residual, nullptr));
  EXPECT_EQ(residual[0], full.residual[0]);
  EXPECT_EQ(residual[1], full.residual[1]);
}

TEST(CameraModels, ResidualMatchesCostFunction) {
  std::mt19937 rng(9);
  const double rotation[3] = {-0.4, 0.1, 0.2};
  double camera[9], point[3];
  RandomCameraAndPoint(&rng, rotation, camera, point);
  camera[7] = 1e-7;
  camera[8] = -1e-13;
  for (CameraModel model : {CameraModel::kBal, CameraModel::kSsba}) {
    std::unique_ptr<ceres::CostFunction> cost(NewReprojectionCost(model, camera, 3.0, 4.0));
    const double* parameters[2] = {camera, point};
    double expected[2], actual[2];
    ASSERT_TRUE(cost->Evaluate(parameters, expected, nullptr));
    if (model == CameraModel::kBal) {
      EXPECT_EQ(cost->parameter_block_sizes(), std::vector<int32_t>({9, 3}));
      ASSERT_TRUE(BalReprojectionError::Residual(camera, point, 3.0, 4.0, actual));
    } else {
      EXPECT_EQ(cost->parameter_block_sizes(), std::vector<int32_t>({6, 3}));
      ASSERT_TRUE(SsbaReprojectionError::Residual(camera, point, 3.0, 4.0, actual));
    }
    EXPECT_EQ(actual[0], expected[0]);
    EXPECT_EQ(actual[1], expected[1]);
  }
  // The models agree when there is no distortion.
  camera[7] = camera[8] = 0.0;
  double bal[2], ssba[2];
  ASSERT_TRUE(BalReprojectionError::Residual(camera, point, 0.0, 0.0, bal));
  ASSERT_TRUE(SsbaReprojectionError::Residual(camera, point, 0.0, 0.0, ssba));
  EXPECT_DOUBLE_EQ(bal[0], ssba[0]);
  EXPECT_DOUBLE_EQ(bal[1], ssba[1]);
}

TEST(CameraModels, PointInTheFocalPlaneFailsCleanly) {
  const double camera[9] = {0, 0, 0, 0, 0, 0, 500, 0, 0};
  const double point[3] = {1.0, 2.0, 0.0};
  double residual[2];
  EXPECT_FALSE(BalReprojectionError::Residual(camera, point, 0, 0, residual));
  EXPECT_FALSE(SsbaReprojectionError::Residual(camera, point, 0, 0, residual));
}

TEST(CameraModels, Names) {
  EXPECT_STREQ(CameraModelToString(CameraModel::kBal), "bal");
  EXPECT_STREQ(CameraModelToString(CameraModel::kSsba), "ssba");
  CameraModel model = CameraModel::kBal;
  EXPECT_TRUE(StringToCameraModel("ssba", &model));
  EXPECT_EQ(model, CameraModel::kSsba);
  EXPECT_TRUE(StringToCameraModel("bal", &model));
  EXPECT_EQ(model, CameraModel::kBal);
  EXPECT_FALSE(StringToCameraModel("snavely", &model));
  EXPECT_FALSE(StringToCameraModel("", &model));
  EXPECT_EQ(model, CameraModel::kBal);
  EXPECT_EQ(CameraBlockSize(CameraModel::kBal), 9);
  EXPECT_EQ(CameraBlockSize(CameraModel::kSsba), 6);
}

TEST(CameraModels, InlierFraction) {
  EXPECT_EQ(InlierFraction({}, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(InlierFraction({0.5, 1.0, 1.5, 3.0}, 1.0), 0.5);
  EXPECT_DOUBLE_EQ(InlierFraction({0.5, 1.0, 1.5, 3.0}, 10.0), 1.0);
}

// 3 cameras (camera 2 unobserved), 4 points (point 3 unobserved).
BalProblem SmallProblem() {
  BalProblem bal(3, 4);
  std::mt19937 rng(1);
  for (int i = 0; i < 3; ++i) {
    const double rotation[3] = {0.1 * i, -0.05, 0.02};
    double point[3];
    RandomCameraAndPoint(&rng, rotation, bal.mutable_camera(i), point);
    bal.mutable_camera(i)[5] -= 3.0;
  }
  for (int j = 0; j < 4; ++j) {
    bal.mutable_point(j)[0] = 0.1 * j;
    bal.mutable_point(j)[1] = -0.2 * j;
    bal.mutable_point(j)[2] = 0.3;
  }
  bal.AddObservation(0, 0, 1.0, 2.0);
  bal.AddObservation(0, 1, -3.0, 4.0);
  bal.AddObservation(1, 1, 5.0, -6.0);
  bal.AddObservation(1, 2, 7.0, 8.0);
  bal.AddObservation(0, 2, -9.0, 10.0);
  return bal;
}

TEST(BuildProblem, BlocksForEachModel) {
  for (CameraModel model : {CameraModel::kBal, CameraModel::kSsba}) {
    BalProblem bal = SmallProblem();
    ceres::Problem problem;
    BuildProblem(model, &bal, nullptr, &problem);
    EXPECT_EQ(problem.NumResidualBlocks(), 5);
    EXPECT_EQ(problem.NumResiduals(), 10);
    EXPECT_EQ(problem.NumParameterBlocks(), 3 + 4) << "all cameras + all points";
    const int camera_size = model == CameraModel::kBal ? 9 : 6;
    EXPECT_EQ(problem.NumParameters(), 3 * camera_size + 4 * 3);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(problem.ParameterBlockSize(bal.mutable_camera(i)), camera_size);
      EXPECT_FALSE(problem.IsParameterBlockConstant(bal.mutable_camera(i)));
    }
    for (int j = 0; j < 4; ++j) {
      EXPECT_EQ(problem.ParameterBlockSize(bal.mutable_point(j)), 3);
      EXPECT_FALSE(problem.IsParameterBlockConstant(bal.mutable_point(j)));
    }
    // The unobserved camera 2 and point 3 have no residual blocks.
    std::vector<ceres::ResidualBlockId> blocks;
    problem.GetResidualBlocksForParameterBlock(bal.mutable_camera(2), &blocks);
    EXPECT_TRUE(blocks.empty());
    problem.GetResidualBlocksForParameterBlock(bal.mutable_point(3), &blocks);
    EXPECT_TRUE(blocks.empty());
    problem.GetResidualBlocksForParameterBlock(bal.mutable_camera(0), &blocks);
    EXPECT_EQ(blocks.size(), 3u);
    double cost = 0.0;
    ASSERT_TRUE(problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr,
                                 nullptr));
    EXPECT_NEAR(cost, EvaluateCost(model, bal, nullptr), 1e-9 * cost);
  }
}

TEST(BuildProblem, SharedLossIsNotOwned) {
  const SmoothTruncatedLoss loss(2.0);
  BalProblem bal = SmallProblem();
  {
    ceres::Problem::Options options;
    options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(options);
    BuildProblem(CameraModel::kSsba, &bal, &loss, &problem);
    std::vector<ceres::ResidualBlockId> blocks;
    problem.GetResidualBlocks(&blocks);
    ASSERT_EQ(blocks.size(), 5u);
    for (ceres::ResidualBlockId block : blocks) {
      EXPECT_EQ(problem.GetLossFunctionForResidualBlock(block), &loss);
    }
    double cost = 0.0;
    ASSERT_TRUE(problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr,
                                 nullptr));
    EXPECT_NEAR(cost, EvaluateCost(CameraModel::kSsba, bal, &loss), 1e-12 * (1.0 + cost));
  }
  // The loss survives the problem.
  double rho[3];
  loss.Evaluate(1.0, rho);
  EXPECT_GT(rho[0], 0.0);
}

TEST(ComputeResidualNorms, OnePerObservation) {
  BalProblem bal = SmallProblem();
  std::vector<double> norms;
  ComputeResidualNorms(CameraModel::kBal, bal, &norms);
  ASSERT_EQ(norms.size(), 5u);
  for (int k = 0; k < 5; ++k) {
    double r[2];
    ASSERT_TRUE(ObservationResidual(CameraModel::kBal, bal, k, r));
    EXPECT_DOUBLE_EQ(norms[k], std::hypot(r[0], r[1]));
  }
}

// ---- real BAL files (skipped when the shared data is absent) -----------------

struct Dataset {
  const char* name;
  const char* path;  // relative to the shared data folder
  int cameras, points, observations;
  double bal_cost;   // 1/2 sum ||r||^2, BAL model, no loss
  double ssba_psi0;  // 1/2 sum rho(||r||^2), SSBA model, smooth truncated tau = 1
};

const Dataset kDatasets[] = {
    {"Ladybug-49", "bal/ladybug/problem-49-7776-pre.txt.bz2", 49, 7776, 31843, 8.509124607e+05,
     2860.115},
    {"Trafalgar-21", "bal/trafalgar/problem-21-11315-pre.txt.bz2", 21, 11315, 36455,
     4.413239314e+06, 6078.214},
    {"Trafalgar-39", "bal/trafalgar/problem-39-18060-pre.txt.bz2", 39, 18060, 63551,
     8.408808599e+06, 11167.791},
};

void PrintTo(const Dataset& data, std::ostream* os) { *os << data.name; }

class RealData : public ::testing::TestWithParam<Dataset> {};

TEST_P(RealData, InitialCosts) {
  const Dataset& data = GetParam();
  const std::string path = std::string(CERES_ASKER_SHARED_DATA_DIR) + "/" + data.path;
  if (!std::ifstream(path).good()) GTEST_SKIP() << path << " is not available";
  BalProblem bal;
  std::string error;
  ASSERT_TRUE(BalProblem::Load(path, &bal, &error)) << error;
  EXPECT_EQ(bal.num_cameras(), data.cameras);
  EXPECT_EQ(bal.num_points(), data.points);
  EXPECT_EQ(bal.num_observations(), data.observations);

  const double bal_cost = EvaluateCost(CameraModel::kBal, bal, nullptr);
  EXPECT_NEAR(bal_cost, data.bal_cost, 1e-6 * data.bal_cost) << data.name;

  const SmoothTruncatedLoss loss(1.0);
  const double psi0 = EvaluateCost(CameraModel::kSsba, bal, &loss);
  EXPECT_NEAR(psi0, data.ssba_psi0, 1e-6 * data.ssba_psi0) << data.name;
  std::printf("%s: BAL cost %.10e, SSBA psi0 %.6f\n", data.name, bal_cost, psi0);

  // The same through Ceres (the cost functions and Problem::Evaluate).
  ceres::Problem::Options options;
  options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(options);
  BuildProblem(CameraModel::kSsba, &bal, &loss, &problem);
  EXPECT_EQ(problem.NumParameterBlocks(), data.cameras + data.points);
  double ceres_cost = 0.0;
  ceres::Problem::EvaluateOptions evaluate_options;
  evaluate_options.num_threads = 2;
  ASSERT_TRUE(problem.Evaluate(evaluate_options, &ceres_cost, nullptr, nullptr, nullptr));
  EXPECT_NEAR(ceres_cost, data.ssba_psi0, 1e-6 * data.ssba_psi0) << data.name;
}

INSTANTIATE_TEST_SUITE_P(Bal, RealData, ::testing::ValuesIn(kDatasets),
                         [](const ::testing::TestParamInfo<Dataset>& info) {
                           std::string name = info.param.name;
                           for (char& c : name) {
                             if (c == '-') c = '_';
                           }
                           return name;
                         });

}  // namespace
}  // namespace bal
}  // namespace ceres_asker
