// Tests of the dense stereo example (examples/stereo): PNG I/O, the census
// matching cost and its candidates, the eq. 16 problem, and the four robust
// methods on a small synthetic pair.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ceres/loss_function.h"
#include "ceres/problem.h"
#include "ceres_asker/options.h"
#include "ceres_asker/smooth_truncated_loss.h"
#include "ceres_asker/solve.h"
#include "ceres_asker/summary.h"
#include "examples/stereo/png_io.h"
#include "examples/stereo/stereo_problem.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "scoped_temp_dir.h"

namespace ceres_asker {
namespace stereo {
namespace {

using ::testing::HasSubstr;

// ASKER's bad-pixel rate on the synthetic pair after 50 iterations from
// d = 0 (τ_data = τ_reg = 2 px) must stay below this. Measured: 49.6 %
// (GNC 40.8 %, LM-MOO 52.7 %, IRLS 93.6 %: it barely leaves d = 0). The
// best-candidate start has 4.2 %: eq. 16 weighs the K candidates equally,
// and from an uninformed start every method picks many wrong ones.
constexpr double kAskerBadPixelBound = 0.65;

// A file of this name in the program's own temporary folder, removed at exit.
std::string TempPath(const std::string& name) {
  return testing_util::ProgramTempDir("stereo_test").Sub(name);
}

Image TestImage(int w, int h, int channels) {
  Image image(w, h, channels);
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    image.pixels[i] = static_cast<uint8_t>((i * 37 + i / 7) % 256);
  }
  return image;
}

TEST(PngIo, GrayAndRgbRoundTrip) {
  for (int channels : {1, 3}) {
    const Image image = TestImage(37, 23, channels);
    const std::string path = TempPath("round_trip_" + std::to_string(channels) + ".png");
    std::string error;
    ASSERT_TRUE(WritePng(path, image, &error)) << error;
    Image read;
    ASSERT_TRUE(ReadPng(path, &read, &error)) << error;
    EXPECT_EQ(read.width, 37);
    EXPECT_EQ(read.height, 23);
    EXPECT_EQ(read.channels, channels);
    EXPECT_EQ(read.pixels, image.pixels);
    std::remove(path.c_str());
  }
}

TEST(PngIo, ForcedChannels) {
  const Image gray = TestImage(9, 5, 1);
  const std::string path = TempPath("forced.png");
  std::string error;
  ASSERT_TRUE(WritePng(path, gray, &error)) << error;
  Image rgb;
  ASSERT_TRUE(ReadPng(path, &rgb, &error, 3)) << error;
  ASSERT_EQ(rgb.channels, 3);
  for (int y = 0; y < 5; ++y) {
    for (int x = 0; x < 9; ++x) {
      for (int c = 0; c < 3; ++c) EXPECT_EQ(rgb.at(x, y, c), gray.at(x, y));
    }
  }
  Image back;
  ASSERT_TRUE(ReadPng(path, &back, &error, 1)) << error;
  EXPECT_EQ(back.pixels, gray.pixels);
  EXPECT_EQ(ToGray(rgb).pixels, gray.pixels);
  std::remove(path.c_str());
}

TEST(PngIo, MalformedFilesGiveErrorsNamingTheFile) {
  std::string error;
  Image image;
  const std::string missing = TempPath("does_not_exist.png");
  EXPECT_FALSE(ReadPng(missing, &image, &error));
  EXPECT_THAT(error, HasSubstr(missing));

  const std::string garbage = TempPath("garbage.png");
  { std::ofstream(garbage) << "this is not a PNG file at all"; }
  error.clear();
  EXPECT_FALSE(ReadPng(garbage, &image, &error));
  EXPECT_THAT(error, HasSubstr(garbage));

  // A real PNG cut in half: the header reads, the pixel data does not.
  const std::string good = TempPath("good.png");
  ASSERT_TRUE(WritePng(good, TestImage(64, 64, 3), &error)) << error;
  std::string bytes;
  {
    std::ifstream in(good, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  ASSERT_GT(bytes.size(), 100u);
  const std::string truncated = TempPath("truncated.png");
  {
    std::ofstream out(truncated, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  }
  error.clear();
  EXPECT_FALSE(ReadPng(truncated, &image, &error));
  EXPECT_THAT(error, HasSubstr(truncated));

  // A flipped byte in the image data breaks its CRC / zlib stream.
  std::string corrupt_bytes = bytes;
  corrupt_bytes[corrupt_bytes.size() / 2] ^= 0x5a;
  const std::string corrupt = TempPath("corrupt.png");
  {
    std::ofstream out(corrupt, std::ios::binary);
    out.write(corrupt_bytes.data(), static_cast<std::streamsize>(corrupt_bytes.size()));
  }
  error.clear();
  EXPECT_FALSE(ReadPng(corrupt, &image, &error));
  EXPECT_THAT(error, HasSubstr(corrupt));

  error.clear();
  EXPECT_FALSE(WritePng(TempPath("no_such_dir/x.png"), TestImage(4, 4, 1), &error));
  EXPECT_THAT(error, HasSubstr("no_such_dir/x.png"));

  StereoScene scene;
  error.clear();
  EXPECT_FALSE(LoadMiddleburyScene(TempPath("no_scene"), 60, &scene, &error));
  EXPECT_THAT(error, HasSubstr("no_scene/im2.png"));
  for (const std::string& p : {garbage, good, truncated, corrupt}) std::remove(p.c_str());
}

TEST(SmoothTruncatedPsi, MatchesTheKernel) {
  const double tau = 1.5;
  SmoothTruncatedLoss loss(tau);
  for (double t : {0.0, 0.3, -0.9, 1.2, 1.5, -2.0, 7.0}) {
    double rho[3];
    loss.Evaluate(t * t, rho);
    EXPECT_NEAR(SmoothTruncatedPsi(t, tau), 0.5 * rho[0], 1e-15) << t;
  }
  EXPECT_DOUBLE_EQ(SmoothTruncatedPsi(10.0, tau), tau * tau / 4);
}

TEST(Candidates, LocalMinimaSortedAndRepeated) {
  CostVolume volume;
  volume.width = 2;
  volume.height = 1;
  volume.num_disparities = 8;
  const float inf = std::numeric_limits<float>::infinity();
  // Pixel x = 0 only has d = 0; pixel 1 has d ≤ 1 valid too, but we give it a
  // full curve to test the minima: minima at 1 (cost 2), 4 (cost 1), 7 (end, 3).
  volume.cost = {5, inf, inf, inf, inf, inf, inf, inf,
                 4, 2, 6, 5, 1, 5, 6, 3};
  CandidateOptions options;
  options.num_candidates = 3;
  options.subpixel = false;
  Candidates c = ExtractCandidates(volume, options);
  EXPECT_EQ(c.at(0, 0), 0.0);
  EXPECT_EQ(c.at(0, 1), 0.0);  // fewer minima than K: the best repeated
  EXPECT_EQ(c.at(0, 2), 0.0);
  EXPECT_EQ(c.at(1, 0), 4.0);
  EXPECT_EQ(c.at(1, 1), 1.0);
  EXPECT_EQ(c.at(1, 2), 7.0);
  options.subpixel = true;
  c = ExtractCandidates(volume, options);
  // Parabola through (3, 5), (4, 1), (5, 5): vertex at 4; through (0, 4),
  // (1, 2), (2, 6): 1 + 0.5·(4 − 6)/(4 − 4 + 6) = 1 − 1/6.
  EXPECT_DOUBLE_EQ(c.at(1, 0), 4.0);
  EXPECT_NEAR(c.at(1, 1), 1.0 - 1.0 / 6.0, 1e-12);
  EXPECT_EQ(c.at(1, 2), 7.0);  // an end of the range is not refined
}

TEST(Middlebury, LoadsTeddyWhenTheDataIsThere) {
  const std::string dir = std::string(CERES_ASKER_SHARED_DATA_DIR) + "/middlebury/teddy";
  std::ifstream probe(dir + "/im2.png");
  if (!probe) GTEST_SKIP() << dir << " is not there";
  StereoScene scene;
  std::string error;
  ASSERT_TRUE(LoadMiddleburyScene(dir, 60, &scene, &error)) << error;
  EXPECT_EQ(scene.name, "teddy");
  EXPECT_EQ(scene.width(), 450);
  EXPECT_EQ(scene.height(), 375);
  EXPECT_EQ(scene.left.channels, 3);
  EXPECT_EQ(scene.right.channels, 3);
  int masked = 0;
  double largest = 0.0;
  for (int p = 0; p < scene.num_pixels(); ++p) {
    largest = std::max(largest, scene.ground_truth[p]);
    if (!scene.mask[p]) continue;
    ++masked;
    EXPECT_GT(scene.ground_truth[p], 0.0) << p;
  }
  EXPECT_DOUBLE_EQ(largest, 52.75);  // README: largest disp2 value 211
  // nonocc.png is a 1-bit palette PNG; expanded, most pixels are 255.
  EXPECT_GT(masked, 0.7 * scene.num_pixels());
  EXPECT_LT(masked, 0.95 * scene.num_pixels());
}

// The synthetic pair and its candidates, shared by the tests below (they
// take a fraction of a second; ctest runs every test in its own process).
class SyntheticStereo : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new StereoScene(MakeSyntheticScene(SyntheticStereoOptions()));
    MatchingCostOptions cost;
    cost.num_disparities = scene_->num_disparities;
    candidates_ = new Candidates(ExtractCandidates(
        ComputeCensusCostVolume(scene_->left, scene_->right, cost), CandidateOptions()));
  }
  static void TearDownTestSuite() {
    delete candidates_;
    delete scene_;
  }

  static StereoScene* scene_;
  static Candidates* candidates_;
};

StereoScene* SyntheticStereo::scene_ = nullptr;
Candidates* SyntheticStereo::candidates_ = nullptr;

TEST_F(SyntheticStereo, SceneIsDeterministicAndSane) {
  const StereoScene again = MakeSyntheticScene(SyntheticStereoOptions());
  EXPECT_EQ(again.left.pixels, scene_->left.pixels);
  EXPECT_EQ(again.right.pixels, scene_->right.pixels);
  EXPECT_EQ(scene_->width(), 120);
  EXPECT_EQ(scene_->height(), 90);
  EXPECT_EQ(scene_->left.channels, 3);
  double lo = 1e9, hi = -1e9;
  int masked = 0;
  for (int p = 0; p < scene_->num_pixels(); ++p) {
    lo = std::min(lo, scene_->ground_truth[p]);
    hi = std::max(hi, scene_->ground_truth[p]);
    masked += scene_->mask[p];
  }
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, scene_->num_disparities - 1.0);
  EXPECT_GT(masked, 0.8 * scene_->num_pixels());
}

TEST_F(SyntheticStereo, PngRoundTripOfTheScene) {
  const std::string path = TempPath("synthetic_left.png");
  std::string error;
  ASSERT_TRUE(WritePng(path, scene_->left, &error)) << error;
  Image read;
  ASSERT_TRUE(ReadPng(path, &read, &error)) << error;
  EXPECT_EQ(read.pixels, scene_->left.pixels);
  std::remove(path.c_str());
  const Image gt = DisparityToImage(scene_->ground_truth, scene_->width(), scene_->height());
  ASSERT_TRUE(WritePng(path, gt, &error)) << error;
  ASSERT_TRUE(ReadPng(path, &read, &error)) << error;
  EXPECT_EQ(read.pixels, gt.pixels);
  std::remove(path.c_str());
}

// Textured: the 5×5 standard deviation of the left gray image is at least
// 8 gray levels. Away from edges: the ground truth varies by < 1 px within
// the 9×9 support of the cost (5×5 census, 5×5 aggregation).
TEST_F(SyntheticStereo, BestCandidateIsRightOnMostTexturedPixels) {
  const Image gray = ToGray(scene_->left);
  const int w = scene_->width(), h = scene_->height();
  int considered = 0, right = 0;
  for (int y = 4; y < h - 4; ++y) {
    for (int x = 4; x < w - 4; ++x) {
      const int p = y * w + x;
      if (!scene_->mask[p]) continue;
      double s = 0, s2 = 0, dlo = 1e9, dhi = -1e9;
      for (int dy = -4; dy <= 4; ++dy) {
        for (int dx = -4; dx <= 4; ++dx) {
          const double g = scene_->ground_truth[(y + dy) * w + x + dx];
          dlo = std::min(dlo, g);
          dhi = std::max(dhi, g);
          if (std::abs(dx) <= 2 && std::abs(dy) <= 2) {
            const double v = gray.at(x + dx, y + dy);
            s += v;
            s2 += v * v;
          }
        }
      }
      const double variance = s2 / 25 - (s / 25) * (s / 25);
      if (variance < 64.0 || dhi - dlo >= 1.0) continue;
      ++considered;
      if (std::abs(candidates_->at(p, 0) - scene_->ground_truth[p]) <= 1.0) ++right;
    }
  }
  ASSERT_GT(considered, 0.3 * w * h);
  EXPECT_GT(static_cast<double>(right) / considered, 0.95)
      << right << " of " << considered;
}

TEST_F(SyntheticStereo, ProblemCostIsEquation16) {
  for (double eta : {4.0, 1.0}) {
    for (double weight : {1.0, 2.0}) {
      StereoEnergyOptions options;
      options.eta = eta;
      options.smoothness_weight = weight;
      options.tau_reg = 2.0;
      StereoEnergy energy(*candidates_, options);
      const int w = energy.width(), h = energy.height();
      EXPECT_EQ(energy.problem()->NumParameterBlocks(), w * h);
      EXPECT_EQ(energy.problem()->NumResidualBlocks(),
                3 * w * h + (w - 1) * h + w * (h - 1));
      // Move off the candidates so that both kernels' branches are used.
      for (int p = 0; p < w * h; ++p) energy.disparities()[p] += 0.37 * std::sin(p);
      double cost = 0.0;
      energy.problem()->Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr,
                                 nullptr, nullptr);
      EXPECT_NEAR(cost, energy.Objective(), 1e-9 * energy.Objective());
    }
  }
}

// ASKER and the baselines weigh a ScaledLoss(ρ, η) as η·ρ: with η = 4 one
// residual behaves exactly like four copies of it with the plain ρ.
TEST(ScaledLossData, IrlsSeesEtaTimesTheKernel) {
  auto run = [](bool scaled) {
    double x[2] = {0.2, 1.7};
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    SmoothTruncatedLoss plain(1.0);
    ceres::ScaledLoss eta4(new SmoothTruncatedLoss(1.0), 4.0, ceres::TAKE_OWNERSHIP);
    SmoothTruncatedLoss reg(2.0);
    DataResidual d0(0.0), d1(1.1), d2(2.0);
    SmoothnessResidual s;
    for (int i = 0; i < 2; ++i) {
      for (DataResidual* d : {&d0, &d1, &d2}) {
        if (scaled) {
          problem.AddResidualBlock(d, &eta4, &x[i]);
        } else {
          for (int c = 0; c < 4; ++c) problem.AddResidualBlock(d, &plain, &x[i]);
        }
      }
    }
    problem.AddResidualBlock(&s, &reg, &x[0], &x[1]);
    Options options;
    options.method = Method::kIrls;
    options.max_num_iterations = 20;
    options.solver_options.linear_solver_type = ceres::DENSE_QR;
    Summary summary;
    Solve(options, &problem, &summary);
    EXPECT_TRUE(summary.IsSolutionUsable()) << summary.message;
    return std::vector<double>{summary.initial_cost, summary.final_cost, x[0], x[1]};
  };
  const std::vector<double> a = run(true), b = run(false);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(a[i], b[i], 1e-9) << i;
  EXPECT_LT(a[1], a[0]);
}

// The four robust methods, 50 iterations each, in one test (one process:
// the runs take about 10 s together).
TEST_F(SyntheticStereo, MethodsFromTheUninformedStart) {
  constexpr int kIterations = 50;
  struct Result {
    Summary summary;
    std::vector<double> disparities;
    double objective = 0.0;  // eq. 16 evaluated directly at the result
    double bad_pixel_rate = 0.0;
  };
  std::map<Method, Result> results;
  for (Method method : {Method::kAsker, Method::kIrls, Method::kGnc, Method::kLmMoo}) {
    StereoEnergy energy(*candidates_, StereoEnergyOptions());
    // The uninformed start d = 0 (stereo_demo --init=constant). From the
    // best-candidate start ASKER and GNC return that start on this pair
    // (their graduated iterates never get below it; docs/STEREO.md), so
    // "final < initial" could not hold for them there.
    std::fill(energy.disparities().begin(), energy.disparities().end(), 0.0);
    Options options;
    options.method = method;
    options.gnc_levels = 5;
    options.max_num_iterations = kIterations;
    options.solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    options.solver_options.num_threads = 2;
    Result& r = results[method];
    Solve(options, energy.problem(), &r.summary);
    r.disparities = energy.disparities();
    r.objective = energy.Objective();
    r.bad_pixel_rate = BadPixelRate(r.disparities, *scene_);
  }

  // Every method decreases the objective and leaves its best iterate.
  for (const auto& [method, r] : results) {
    SCOPED_TRACE(MethodToString(method));
    EXPECT_TRUE(r.summary.IsSolutionUsable()) << r.summary.message;
    EXPECT_LT(r.summary.final_cost, r.summary.initial_cost);
    EXPECT_NEAR(r.summary.final_cost, r.objective, 1e-9 * r.objective);
    EXPECT_LE(static_cast<int>(r.summary.iterations.size()) - 1, kIterations);
  }

  // ASKER ends no higher than IRLS.
  const Result& asker = results.at(Method::kAsker);
  const Result& irls = results.at(Method::kIrls);
  EXPECT_LE(asker.summary.final_cost, irls.summary.final_cost * (1 + 1e-9));

  // ASKER's bad-pixel rate.
  const double initial = BadPixelRate(std::vector<double>(scene_->num_pixels(), 0.0), *scene_);
  std::printf("objective: asker %.1f, irls %.1f, gnc %.1f, moo %.1f\n",
              asker.summary.final_cost, irls.summary.final_cost,
              results.at(Method::kGnc).summary.final_cost,
              results.at(Method::kLmMoo).summary.final_cost);
  std::printf("bad pixels: start %.2f%%, asker %.2f%%, irls %.2f%%, gnc %.2f%%, moo %.2f%%\n",
              100 * initial, 100 * asker.bad_pixel_rate, 100 * irls.bad_pixel_rate,
              100 * results.at(Method::kGnc).bad_pixel_rate,
              100 * results.at(Method::kLmMoo).bad_pixel_rate);
  EXPECT_GT(initial, 0.99);  // d = 0 is wrong everywhere
  EXPECT_LT(asker.bad_pixel_rate, kAskerBadPixelBound);
  EXPECT_LT(asker.bad_pixel_rate, irls.bad_pixel_rate);
}

}  // namespace
}  // namespace stereo
}  // namespace ceres_asker
