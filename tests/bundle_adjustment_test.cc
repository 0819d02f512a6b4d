// ASKER against IRLS and plain Ceres on a generated bundle-adjustment scene
// with 30 % gross outliers, through the same runner the example uses.
#include <string>

#include "examples/ba_runner.h"
#include "examples/bal/synthetic_scene.h"
#include "gtest/gtest.h"

namespace ceres_asker {
namespace bal {
namespace {

BalProblem Scene() {
  SyntheticSceneOptions scene;
  scene.num_cameras = 8;
  scene.num_points = 300;
  scene.outlier_fraction = 0.3;
  scene.seed = 7;
  return MakeSyntheticScene(scene, nullptr);
}

BaRunResult RunMethod(const std::string& method) {
  BaRunOptions run;
  run.method = method;
  run.num_iterations = 40;
  BalProblem bal = Scene();
  BaRunResult result;
  std::string error;
  EXPECT_TRUE(RunBundleAdjustment(run, &bal, &result, &error)) << error;
  EXPECT_TRUE(result.summary.IsSolutionUsable()) << result.summary.message;
  return result;
}

TEST(BundleAdjustment, AskerEndsClearlyBelowIrlsAndCeresWithThirtyPercentOutliers) {
  const BaRunResult asker = RunMethod("asker");
  const BaRunResult irls = RunMethod("irls");
  const BaRunResult ceres = RunMethod("ceres");
  EXPECT_EQ(asker.initial_cost, irls.initial_cost);  // the same start
  EXPECT_LT(asker.final_cost, 0.8 * irls.final_cost);
  EXPECT_LT(asker.final_cost, 0.8 * ceres.final_cost);
  // Most of the 70 % inliers are recovered (noise 0.3 px, τ = 1 px).
  EXPECT_GT(asker.final_inliers, 0.6);
  EXPECT_LT(irls.final_inliers, 0.3);
}

TEST(BundleAdjustment, RunnerRejectsUnknownNamesWithAClearMessage) {
  BaRunOptions run;
  run.method = "newton";
  BalProblem bal = Scene();
  BaRunResult result;
  std::string error;
  EXPECT_FALSE(RunBundleAdjustment(run, &bal, &result, &error));
  EXPECT_NE(error.find("unknown method 'newton'"), std::string::npos) << error;
  run.method = "asker";
  run.loss = "l3";
  EXPECT_FALSE(RunBundleAdjustment(run, &bal, &result, &error));
  EXPECT_NE(error.find("unknown loss 'l3'"), std::string::npos) << error;
}

}  // namespace
}  // namespace bal
}  // namespace ceres_asker
