// Tests of the city-sized synthetic bundle adjustment scenes and of writing
// them as (.bz2) BAL files.
#include "examples/bal/city_scene.h"

#include <bzlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include "ceres/rotation.h"
#include "examples/bal/bal_problem.h"
#include "examples/bal/bal_statistics.h"
#include "examples/bal/camera_models.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "scoped_temp_dir.h"

namespace ceres_asker {
namespace bal {
namespace {

using ::testing::HasSubstr;

// Small enough for the whole suite to run in about a second: 40 cameras.
CitySceneOptions SmallOptions() {
  CitySceneOptions options;
  options.num_observations = 20000;
  options.observations_per_camera = 500.0;
  return options;
}

struct Scene {
  BalProblem initial;
  BalProblem truth;
  std::vector<bool> is_outlier;
};

Scene Make(const CitySceneOptions& options) {
  Scene scene;
  std::string error;
  EXPECT_TRUE(MakeCityScene(options, &scene.initial, &scene.truth, &scene.is_outlier, &error))
      << error;
  return scene;
}

void ExpectIdentical(const BalProblem& a, const BalProblem& b) {
  EXPECT_EQ(a.camera_index(), b.camera_index());
  EXPECT_EQ(a.point_index(), b.point_index());
  EXPECT_EQ(a.observations(), b.observations());
  EXPECT_EQ(a.cameras(), b.cameras());
  EXPECT_EQ(a.points(), b.points());
}

// P_z of the point of observation k in its camera's frame (BAL cameras look
// down -z: negative in front).
double Depth(const BalProblem& bal, int k) {
  const double* camera = bal.camera_for_observation(k);
  double P[3];
  ceres::AngleAxisRotatePoint(camera, bal.point_for_observation(k), P);
  return P[2] + camera[5];
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The whole decompressed text of a single-stream .bz2 file ("" on error).
std::string Bunzip2(const std::string& path) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) return "";
  int bzerror = BZ_OK;
  BZFILE* bz = BZ2_bzReadOpen(&bzerror, file, 0, 0, nullptr, 0);
  std::string text;
  char buffer[1 << 14];
  while (bzerror == BZ_OK) {
    const int got = BZ2_bzRead(&bzerror, bz, buffer, sizeof(buffer));
    if (bzerror == BZ_OK || bzerror == BZ_STREAM_END) text.append(buffer, got);
  }
  const bool ok = bzerror == BZ_STREAM_END;
  BZ2_bzReadClose(&bzerror, bz);
  std::fclose(file);
  return ok ? text : "";
}

TEST(CityScene, DefaultOptionsAreValid) {
  std::string error;
  EXPECT_TRUE(CitySceneOptions().IsValid(&error)) << error;
  EXPECT_TRUE(SmallOptions().IsValid(&error)) << error;
}

TEST(CityScene, SameSeedGivesIdenticalBytesAndAnotherSeedDifferentOnes) {
  testing_util::ScopedTempDir dir("city_scene_test");
  const CitySceneOptions options = SmallOptions();
  const Scene a = Make(options);
  const Scene b = Make(options);
  ExpectIdentical(a.initial, b.initial);
  ExpectIdentical(a.truth, b.truth);
  EXPECT_EQ(a.is_outlier, b.is_outlier);
  // Without the optional outputs: the same scene.
  BalProblem alone;
  std::string error;
  ASSERT_TRUE(MakeCityScene(options, &alone, nullptr, nullptr, &error)) << error;
  ExpectIdentical(alone, a.initial);

  ASSERT_TRUE(a.initial.WriteBal(dir.Sub("a.txt"), &error)) << error;
  ASSERT_TRUE(b.initial.WriteBal(dir.Sub("b.txt"), &error)) << error;
  const std::string bytes = ReadBytes(dir.Sub("a.txt"));
  EXPECT_GT(bytes.size(), 100000u);
  EXPECT_EQ(bytes, ReadBytes(dir.Sub("b.txt")));

  CitySceneOptions other = options;
  other.seed = options.seed + 1;
  const Scene c = Make(other);
  ASSERT_TRUE(c.initial.WriteBal(dir.Sub("c.txt"), &error)) << error;
  EXPECT_NE(bytes, ReadBytes(dir.Sub("c.txt")));
  EXPECT_NE(c.truth.cameras(), a.truth.cameras());
  EXPECT_NE(c.truth.points(), a.truth.points());
}

TEST(CityScene, OutlierFractionChangesOnlyTheObservedValues) {
  CitySceneOptions options = SmallOptions();
  const Scene a = Make(options);
  options.outlier_fraction = 0.1;
  options.pixel_noise = 1.0;
  const Scene b = Make(options);
  EXPECT_EQ(a.truth.cameras(), b.truth.cameras());
  EXPECT_EQ(a.truth.points(), b.truth.points());
  EXPECT_EQ(a.truth.camera_index(), b.truth.camera_index());
  EXPECT_EQ(a.truth.point_index(), b.truth.point_index());
  EXPECT_EQ(a.initial.cameras(), b.initial.cameras());
  EXPECT_NE(a.truth.observations(), b.truth.observations());
}

TEST(CityScene, HasTheRequestedFractionOfGrossOutliers) {
  for (const double fraction : {0.1, 0.25, 0.4}) {
    CitySceneOptions options = SmallOptions();
    options.outlier_fraction = fraction;
    const Scene scene = Make(options);
    const int n = scene.truth.num_observations();
    ASSERT_EQ(scene.is_outlier.size(), static_cast<size_t>(n));
    const long outliers = std::count(scene.is_outlier.begin(), scene.is_outlier.end(), true);
    EXPECT_EQ(outliers, std::lround(fraction * n)) << "fraction " << fraction;
    // Spread over the whole scene, not bunched at one end.
    const long first_half =
        std::count(scene.is_outlier.begin(), scene.is_outlier.begin() + n / 2, true);
    EXPECT_NEAR(static_cast<double>(first_half) / outliers, 0.5, 0.05);
  }
}

TEST(CityScene, InliersAreTheTrueProjectionsWithinTheNoiseAndOutliersAreGross) {
  const CitySceneOptions options = SmallOptions();
  const Scene scene = Make(options);
  std::vector<double> norms;
  ComputeResidualNorms(CameraModel::kBal, scene.truth, &norms);
  ASSERT_EQ(norms.size(), scene.is_outlier.size());
  double inlier_sum2 = 0.0;
  int inliers = 0;
  double max_inlier = 0.0, min_outlier = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < norms.size(); ++k) {
    if (scene.is_outlier[k]) {
      min_outlier = std::min(min_outlier, norms[k]);
    } else {
      ++inliers;
      inlier_sum2 += norms[k] * norms[k];
      max_inlier = std::max(max_inlier, norms[k]);
    }
  }
  // Gaussian noise of sigma per coordinate: E||r||^2 = 2 sigma^2; 14 k
  // inliers stay well within 6 sigma.
  EXPECT_NEAR(std::sqrt(inlier_sum2 / inliers), options.pixel_noise * std::sqrt(2.0),
              0.03 * options.pixel_noise);
  EXPECT_LT(max_inlier, 6.0 * options.pixel_noise);
  EXPECT_GE(min_outlier, options.min_outlier_offset);
  // The initial guess is off: few of its residuals are within 2 px.
  ComputeResidualNorms(CameraModel::kBal, scene.initial, &norms);
  EXPECT_LT(InlierFraction(norms, 2.0), 0.2);
}

TEST(CityScene, ExactWithoutNoiseInBothCameraModels) {
  CitySceneOptions options = SmallOptions();
  options.pixel_noise = 0.0;
  options.outlier_fraction = 0.0;
  const Scene scene = Make(options);
  std::vector<double> norms;
  ComputeResidualNorms(CameraModel::kBal, scene.truth, &norms);
  EXPECT_LT(*std::max_element(norms.begin(), norms.end()), 1e-9);
  // k1 = k2 = 0, so the ssba model agrees.
  ComputeResidualNorms(CameraModel::kSsba, scene.truth, &norms);
  EXPECT_LT(*std::max_element(norms.begin(), norms.end()), 1e-9);
}

TEST(CityScene, PointsAreInFrontOfTheirCamerasAndInsideTheImage) {
  const CitySceneOptions options = SmallOptions();
  const Scene scene = Make(options);
  const double half_width = 0.5 * options.image_width;
  const double half_height = 0.5 * options.image_height;
  const double noise_margin = 6.0 * options.pixel_noise;
  for (int k = 0; k < scene.truth.num_observations(); ++k) {
    ASSERT_LE(Depth(scene.truth, k), -1.0) << "observation " << k;
    ASSERT_LT(Depth(scene.initial, k), 0.0) << "observation " << k;
    double projection[2];
    ASSERT_TRUE(BalReprojectionError::Residual(scene.truth.camera_for_observation(k),
                                               scene.truth.point_for_observation(k), 0.0,
                                               0.0, projection));
    ASSERT_LT(std::abs(projection[0]), half_width) << "observation " << k;
    ASSERT_LT(std::abs(projection[1]), half_height) << "observation " << k;
    // Outliers are kept in the image, inliers within their noise of it.
    ASSERT_LT(std::abs(scene.truth.observed_x(k)), half_width + noise_margin);
    ASSERT_LT(std::abs(scene.truth.observed_y(k)), half_height + noise_margin);
  }
  // The focal lengths are as asked.
  for (int i = 0; i < scene.truth.num_cameras(); ++i) {
    const double f = scene.truth.camera(i)[6];
    EXPECT_GE(f, options.focal * (1.0 - options.focal_jitter));
    EXPECT_LE(f, options.focal * (1.0 + options.focal_jitter));
    EXPECT_EQ(scene.truth.camera(i)[7], 0.0);
    EXPECT_EQ(scene.truth.camera(i)[8], 0.0);
  }
}

TEST(CityScene, PointsLieOnFacadesOrTheGroundNearTheirCameras) {
  const CitySceneOptions options = SmallOptions();
  const Scene scene = Make(options);
  const double pitch = options.block_size + options.street_width;
  const double half_street = 0.5 * options.street_width;
  auto on_facade_line = [&](double v) {
    const double r = v - pitch * std::floor(v / pitch);
    return std::abs(r - half_street) < 1e-6 || std::abs(r - (pitch - half_street)) < 1e-6;
  };
  int ground = 0;
  for (int j = 0; j < scene.truth.num_points(); ++j) {
    const double* X = scene.truth.point(j);
    if (std::abs(X[2]) < 1e-9) {
      ++ground;
    } else {
      ASSERT_TRUE(on_facade_line(X[0]) || on_facade_line(X[1]))
          << "point " << j << " at " << X[0] << " " << X[1] << " " << X[2];
      ASSERT_GT(X[2], 0.0);
      ASSERT_LE(X[2], options.max_building_height);
    }
  }
  const double ground_fraction = static_cast<double>(ground) / scene.truth.num_points();
  // Few: the ground is seen only at steep angles (max_incidence_angle_deg),
  // so only from cameras within a few metres.
  EXPECT_GT(ground_fraction, 0.005);
  EXPECT_LT(ground_fraction, 0.2);
  for (int k = 0; k < scene.truth.num_observations(); ++k) {
    double c[3];
    scene.truth.CameraCenter(scene.truth.camera_index()[k], c);
    const double* X = scene.truth.point_for_observation(k);
    const double d2 = (X[0] - c[0]) * (X[0] - c[0]) + (X[1] - c[1]) * (X[1] - c[1]) +
                      (X[2] - c[2]) * (X[2] - c[2]);
    ASSERT_LE(std::sqrt(d2), options.max_viewing_distance + 1e-9) << "observation " << k;
  }
}

TEST(CityScene, MeanTrackLengthIsTheRequestedOne) {
  for (const double mean : {2.0, 4.0, 5.0, 6.0}) {
    CitySceneOptions options = SmallOptions();
    options.mean_track_length = mean;
    const Scene scene = Make(options);
    const BalStatistics s = ComputeBalStatistics(scene.truth);
    EXPECT_NEAR(s.mean_track_length, mean, 0.05 * mean) << "mean " << mean;
    EXPECT_EQ(s.min_track_length, 2);
    if (mean > 2.0) EXPECT_GT(s.max_track_length, mean);
    // Every point is observed; no camera sees a point twice, and within a
    // track the cameras are sorted, as in BAL files.
    EXPECT_EQ(s.num_points, scene.truth.num_points());
    for (int k = 1; k < scene.truth.num_observations(); ++k) {
      if (scene.truth.point_index()[k] == scene.truth.point_index()[k - 1]) {
        ASSERT_LT(scene.truth.camera_index()[k - 1], scene.truth.camera_index()[k]);
      } else {
        ASSERT_EQ(scene.truth.point_index()[k], scene.truth.point_index()[k - 1] + 1);
      }
    }
  }
}

TEST(CityScene, SizeFollowsTheRequestedObservations) {
  // 51 cameras fill a segment: 51500 observations make 103 cameras, the
  // last one alone on the third street segment (the top of the first
  // block), which must still share views with the others.
  for (const int n : {10000, 51500, 120000}) {
    CitySceneOptions options = SmallOptions();
    options.num_observations = n;
    const Scene scene = Make(options);
    const BalStatistics s = ComputeBalStatistics(scene.initial);
    // Exactly n, or n + 1 when the last track would have been a single
    // observation.
    EXPECT_GE(s.num_observations, n);
    EXPECT_LE(s.num_observations, n + 1);
    EXPECT_EQ(s.num_cameras, std::lround(n / options.observations_per_camera));
    EXPECT_NEAR(s.num_points, n / options.mean_track_length, 0.05 * n / options.mean_track_length);
    EXPECT_GT(s.min_observations_per_camera, 0) << "a camera sees nothing";
  }
}

TEST(CityScene, IsOneConnectedPiece) {
  CitySceneOptions options = SmallOptions();
  options.num_observations = 60000;  // 120 cameras: several blocks of streets
  const Scene scene = Make(options);
  const BalProblem& bal = scene.truth;
  // Union-find over cameras (0..C-1) and points (C..C+P-1).
  std::vector<int> parent(bal.num_cameras() + bal.num_points());
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> find = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (int k = 0; k < bal.num_observations(); ++k) {
    parent[find(bal.camera_index()[k])] = find(bal.num_cameras() + bal.point_index()[k]);
  }
  const int root = find(0);
  for (size_t v = 0; v < parent.size(); ++v) ASSERT_EQ(find(static_cast<int>(v)), root) << v;
  // And the cameras span more than one street: x and y both vary by more
  // than a block.
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (int i = 0; i < bal.num_cameras(); ++i) {
    double c[3];
    bal.CameraCenter(i, c);
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], c[a]);
      hi[a] = std::max(hi[a], c[a]);
    }
  }
  EXPECT_GT(hi[0] - lo[0], options.block_size);
  EXPECT_GT(hi[1] - lo[1], options.block_size);
}

TEST(CityScene, Bz2WriteRoundTripsLikeThePlainFile) {
  testing_util::ScopedTempDir dir("city_scene_test");
  const Scene scene = Make(SmallOptions());
  std::string error;
  ASSERT_TRUE(scene.initial.WriteBal(dir.Sub("city.txt"), &error)) << error;
  ASSERT_TRUE(scene.initial.WriteBal(dir.Sub("city.txt.bz2"), &error)) << error;
  const std::string plain = ReadBytes(dir.Sub("city.txt"));
  const std::string compressed = ReadBytes(dir.Sub("city.txt.bz2"));
  ASSERT_GE(compressed.size(), 4u);
  EXPECT_EQ(compressed.substr(0, 3), "BZh");
  EXPECT_LT(compressed.size(), plain.size() / 2);
  EXPECT_EQ(Bunzip2(dir.Sub("city.txt.bz2")), plain);

  BalProblem from_plain, from_bz2;
  ASSERT_TRUE(BalProblem::Load(dir.Sub("city.txt"), &from_plain, &error)) << error;
  ASSERT_TRUE(BalProblem::Load(dir.Sub("city.txt.bz2"), &from_bz2, &error)) << error;
  ExpectIdentical(from_plain, scene.initial);
  ExpectIdentical(from_bz2, scene.initial);
}

TEST(CityScene, Bz2WriteReportsAnUnwritablePath) {
  testing_util::ScopedTempDir dir("city_scene_test");
  BalProblem problem(1, 1);
  problem.AddObservation(0, 0, 1.0, 2.0);
  std::string error;
  EXPECT_FALSE(problem.WriteBal(dir.Sub("no_such_dir/out.txt.bz2"), &error));
  EXPECT_THAT(error, HasSubstr("out.txt.bz2"));
}

TEST(CityScene, WritesReportAFullDisk) {
  // /dev/full accepts the open and fails every write with ENOSPC: the error
  // must surface whether it comes from fwrite, BZ2_bzWrite or the close.
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full here";
  testing_util::ScopedTempDir dir("city_scene_test");
  const Scene scene = Make(SmallOptions());
  for (const std::string name : {"full.txt", "full.txt.bz2"}) {
    std::error_code ec;
    std::filesystem::create_symlink("/dev/full", dir.Sub(name), ec);
    ASSERT_FALSE(ec) << ec.message();
    std::string error;
    EXPECT_FALSE(scene.initial.WriteBal(dir.Sub(name), &error)) << name;
    EXPECT_THAT(error, HasSubstr(name));
    EXPECT_THAT(error, HasSubstr("No space left on device"));
  }
}

TEST(CityScene, RejectsBadOptionsWithAMessageNamingTheField) {
  struct Case {
    const char* field;
    std::function<void(CitySceneOptions*)> set;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Case> cases = {
      {"num_observations", [](CitySceneOptions* o) { o->num_observations = 0; }},
      {"num_observations", [](CitySceneOptions* o) { o->num_observations = 700; }},  // 1 camera
      {"observations_per_camera", [](CitySceneOptions* o) { o->observations_per_camera = 0; }},
      {"mean_track_length", [](CitySceneOptions* o) { o->mean_track_length = 1.5; }},
      {"mean_track_length", [=](CitySceneOptions* o) { o->mean_track_length = nan; }},
      {"block_size", [](CitySceneOptions* o) { o->block_size = -1; }},
      {"max_building_height", [](CitySceneOptions* o) { o->max_building_height = 5; }},
      {"camera_spacing", [](CitySceneOptions* o) { o->camera_spacing = 0; }},
      {"camera_height", [](CitySceneOptions* o) { o->camera_height = 0.1; }},
      {"sideways_fraction", [](CitySceneOptions* o) { o->sideways_fraction = 1.1; }},
      {"max_viewing_distance", [](CitySceneOptions* o) { o->max_viewing_distance = 1.0; }},
      {"max_incidence_angle_deg", [](CitySceneOptions* o) { o->max_incidence_angle_deg = 90; }},
      {"focal", [=](CitySceneOptions* o) { o->focal = nan; }},
      {"focal_jitter", [](CitySceneOptions* o) { o->focal_jitter = 1.0; }},
      {"image_width", [](CitySceneOptions* o) { o->image_width = 0; }},
      {"pixel_noise", [](CitySceneOptions* o) { o->pixel_noise = -0.1; }},
      {"outlier_fraction", [](CitySceneOptions* o) { o->outlier_fraction = 1.5; }},
      {"min_outlier_offset", [](CitySceneOptions* o) { o->min_outlier_offset = 200; }},
      {"point_perturbation", [](CitySceneOptions* o) { o->point_perturbation = -1; }},
  };
  for (const Case& c : cases) {
    CitySceneOptions options = SmallOptions();
    c.set(&options);
    std::string error;
    EXPECT_FALSE(options.IsValid(&error)) << c.field;
    EXPECT_THAT(error, HasSubstr(std::string("CitySceneOptions::") + c.field));
    // MakeCityScene refuses the same way and leaves its outputs alone.
    BalProblem initial(3, 4), truth(5, 6);
    std::vector<bool> is_outlier(7, true);
    std::string make_error;
    EXPECT_FALSE(MakeCityScene(options, &initial, &truth, &is_outlier, &make_error));
    EXPECT_EQ(make_error, error);
    EXPECT_EQ(initial.num_cameras(), 3);
    EXPECT_EQ(truth.num_points(), 6);
    EXPECT_EQ(is_outlier.size(), 7u);
  }
}

TEST(CityScene, FailsWithAMessageWhenNoTwoCamerasShareAView) {
  // Valid options, but a ray must hit a surface within a millidegree of its
  // normal to make a point: none does, and the generator gives up.
  CitySceneOptions options = SmallOptions();
  options.max_incidence_angle_deg = 1e-3;
  BalProblem initial;
  std::string error;
  EXPECT_FALSE(MakeCityScene(options, &initial, nullptr, nullptr, &error));
  EXPECT_THAT(error, HasSubstr("fewer than 2 cameras"));
  EXPECT_EQ(initial.num_cameras(), 0);
}

}  // namespace
}  // namespace bal
}  // namespace ceres_asker
