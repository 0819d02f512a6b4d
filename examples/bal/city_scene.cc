#include "examples/bal/city_scene.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "ceres/rotation.h"
#include "examples/bal/camera_models.h"
#include "examples/random.h"
#include "glog/logging.h"

namespace ceres_asker {
namespace bal {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegree = kPi / 180.0;
// A camera sees nothing closer than this in front of it (metres).
constexpr double kMinDepth = 1.0;
constexpr double kCameraHeightJitter = 0.3;  // metres, each way
constexpr double kHeadingJitter = 10.0 * kDegree;
constexpr double kMaxTilt = 15.0 * kDegree;
// True projections stay this far inside the image, so that the round-off
// between the generator's rotation matrices and the BAL angle-axis cannot
// put one on the wrong side of the border.
constexpr double kImageMargin = 1.0;
// Rays of the anchor camera tried per point before the point settles for
// fewer cameras than its drawn track length.
constexpr int kRayAttempts = 8;
constexpr int kMaxTrackLength = 64;
// Blocks are shrunk by this (metres) in the occlusion test, so that a point
// on a facade is not hidden by its own building.
constexpr double kFacadeEpsilon = 1e-3;

// Independent random streams, one per stage (see CitySceneOptions::seed).
enum Stream : uint64_t { kLayoutStream = 1, kTrackStream, kNoiseStream, kPerturbationStream };

uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

unsigned StreamSeed(unsigned seed, Stream stream) {
  return static_cast<unsigned>(SplitMix64((static_cast<uint64_t>(seed) << 8) ^ stream) >> 32);
}

double Dot(const double a[3], const double b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

void Cross(const double a[3], const double b[3], double out[3]) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

void Normalize(double v[3]) {
  const double n = std::sqrt(Dot(v, v));
  for (int i = 0; i < 3; ++i) v[i] /= n;
}

// The entry parameter and axis of the ray o + t d into the box [lo, hi] for
// t in [t0, t1]; false if it misses. axis is -1 if o is inside the box.
bool RayBox(const double o[3], const double d[3], const double lo[3], const double hi[3],
            double t0, double t1, double* t_enter, int* axis) {
  double enter = t0, exit = t1;
  int enter_axis = -1;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    double near = (lo[a] - o[a]) / d[a];
    double far = (hi[a] - o[a]) / d[a];
    if (near > far) std::swap(near, far);
    if (near > enter) {
      enter = near;
      enter_axis = a;
    }
    exit = std::min(exit, far);
    if (enter > exit) return false;
  }
  *t_enter = enter;
  *axis = enter_axis;
  return true;
}

// The unbounded grid of building blocks. With pitch P = block_size +
// street_width, block (i, j) is the box
//   [i P + w/2, (i+1) P - w/2] x [j P + w/2, (j+1) P - w/2] x [0, height(i, j)]
// (w = street_width) and the street centre lines are x = i P and y = j P.
// Heights come from a hash of (seed, i, j): nothing is stored per block.
class City {
 public:
  City(const CitySceneOptions& options, unsigned seed)
      : pitch_(options.block_size + options.street_width),
        half_street_(0.5 * options.street_width),
        min_height_(options.min_building_height),
        max_height_(options.max_building_height),
        seed_(seed) {}

  double pitch() const { return pitch_; }

  // The first surface (facade, roof or ground) the ray c + t d, |d| = 1,
  // meets for 0 < t <= max_t: its distance t and outward normal.
  bool CastRay(const double c[3], const double d[3], double max_t, double* t,
               double normal[3]) const {
    double best = max_t;
    int best_axis = -1;
    double best_sign = 0.0;
    if (d[2] < 0.0) {
      const double ground = -c[2] / d[2];
      if (ground > 0.0 && ground <= best) {
        best = ground;
        best_axis = 2;
        best_sign = 1.0;
      }
    }
    ForBlocksAlong(c, d, max_t, 0.0, [&](const double lo[3], const double hi[3]) {
      double enter = 0.0;
      int axis = -1;
      if (RayBox(c, d, lo, hi, 0.0, best, &enter, &axis) && axis >= 0 && enter > 0.0 &&
          enter <= best) {
        best = enter;
        best_axis = axis;
        best_sign = d[axis] > 0.0 ? -1.0 : 1.0;
      }
    });
    if (best_axis < 0) return false;
    *t = best;
    normal[0] = normal[1] = normal[2] = 0.0;
    normal[best_axis] = best_sign;
    return true;
  }

  // Whether a building stands between a and b.
  bool Occluded(const double a[3], const double b[3]) const {
    const double d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    bool hit = false;
    ForBlocksAlong(a, d, 1.0, kFacadeEpsilon, [&](const double lo[3], const double hi[3]) {
      double enter = 0.0;
      int axis = -1;
      if (!hit && RayBox(a, d, lo, hi, 0.0, 1.0, &enter, &axis)) hit = true;
    });
    return hit;
  }

 private:
  // Calls visit(lo, hi) for every block (shrunk by `shrink`) whose grid cell
  // meets the bounding box of the segment o + t d, 0 <= t <= max_t.
  template <typename Visit>
  void ForBlocksAlong(const double o[3], const double d[3], double max_t, double shrink,
                      const Visit& visit) const {
    const double end[2] = {o[0] + max_t * d[0], o[1] + max_t * d[1]};
    const int64_t i0 = static_cast<int64_t>(std::floor(std::min(o[0], end[0]) / pitch_));
    const int64_t i1 = static_cast<int64_t>(std::floor(std::max(o[0], end[0]) / pitch_));
    const int64_t j0 = static_cast<int64_t>(std::floor(std::min(o[1], end[1]) / pitch_));
    const int64_t j1 = static_cast<int64_t>(std::floor(std::max(o[1], end[1]) / pitch_));
    for (int64_t i = i0; i <= i1; ++i) {
      for (int64_t j = j0; j <= j1; ++j) {
        const double lo[3] = {i * pitch_ + half_street_ + shrink,
                              j * pitch_ + half_street_ + shrink, 0.0};
        const double hi[3] = {(i + 1) * pitch_ - half_street_ - shrink,
                              (j + 1) * pitch_ - half_street_ - shrink,
                              Height(i, j) - shrink};
        visit(lo, hi);
      }
    }
  }

  double Height(int64_t i, int64_t j) const {
    const uint64_t h = SplitMix64(SplitMix64(SplitMix64(seed_) ^ static_cast<uint64_t>(i)) ^
                                  static_cast<uint64_t>(j));
    const double u = static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
    return min_height_ + (max_height_ - min_height_) * u;
  }

  double pitch_;
  double half_street_;
  double min_height_;
  double max_height_;
  uint64_t seed_;
};

// A camera as the generator uses it: world-to-camera rotation rows, centre
// and focal length.
struct CameraFrame {
  double R[9];
  double c[3];
  double focal;
};

// Street segments between two neighbouring intersections: horizontal ones
// run from (i P, j P) to ((i+1) P, j P), vertical ones to (i P, (j+1) P).
struct Segment {
  bool horizontal;
  int i, j;
};

// The first `count` segments, block by block in growing squares from block
// (0, 0), so that every prefix is one connected street network: each new
// block touches the ones before it, and its four sides are taken in order
// around it.
std::vector<Segment> SegmentsInGrowthOrder(int count) {
  std::vector<Segment> segments;
  std::set<std::tuple<bool, int, int>> taken;
  auto add = [&](bool horizontal, int i, int j) {
    if (static_cast<int>(segments.size()) < count && taken.emplace(horizontal, i, j).second) {
      segments.push_back({horizontal, i, j});
    }
  };
  for (int k = 0; static_cast<int>(segments.size()) < count; ++k) {
    std::vector<std::pair<int, int>> shell;
    for (int j = 0; j <= k; ++j) shell.emplace_back(k, j);
    for (int i = 0; i < k; ++i) shell.emplace_back(i, k);
    for (const auto& [i, j] : shell) {
      add(true, i, j);
      add(false, i + 1, j);
      add(true, i, j + 1);
      add(false, i, j);
    }
  }
  return segments;
}

// A camera at centre c looking along heading (yaw, tilt), y up in the image,
// as a BAL camera (looking down its -z axis) and as a frame.
void MakeCamera(const double c[3], double yaw, double tilt, double focal, double camera[9],
                CameraFrame* frame) {
  const double forward[3] = {std::cos(tilt) * std::cos(yaw), std::cos(tilt) * std::sin(yaw),
                             std::sin(tilt)};
  const double z[3] = {-forward[0], -forward[1], -forward[2]};
  const double up[3] = {0.0, 0.0, 1.0};
  double x[3], y[3];
  Cross(up, z, x);
  Normalize(x);
  Cross(z, x, y);
  double* R = frame->R;
  for (int k = 0; k < 3; ++k) {
    R[k] = x[k];
    R[3 + k] = y[k];
    R[6 + k] = z[k];
    frame->c[k] = c[k];
  }
  frame->focal = focal;
  const double* const_R = R;
  ceres::RotationMatrixToAngleAxis(ceres::RowMajorAdapter3x3(const_R), camera);
  for (int k = 0; k < 3; ++k) camera[3 + k] = -Dot(R + 3 * k, c);
  camera[6] = focal;
  camera[7] = 0.0;
  camera[8] = 0.0;
}

// camera's rotation <- R(delta) * R(camera).
void ComposeRotation(const double delta[3], double camera[9]) {
  double D[9], R[9], out[9];
  ceres::AngleAxisToRotationMatrix(delta, ceres::RowMajorAdapter3x3(D));
  ceres::AngleAxisToRotationMatrix(camera, ceres::RowMajorAdapter3x3(R));
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      out[3 * i + j] = D[3 * i] * R[j] + D[3 * i + 1] * R[3 + j] + D[3 * i + 2] * R[6 + j];
    }
  }
  const double* const_out = out;
  ceres::RotationMatrixToAngleAxis(ceres::RowMajorAdapter3x3(const_out), camera);
}

// The cameras in a uniform grid of square cells (CSR layout), to find the
// ones near a point in constant time.
class CameraGrid {
 public:
  CameraGrid(const std::vector<CameraFrame>& frames, double cell) : cell_(cell) {
    lo_[0] = lo_[1] = 1e300;
    double hi[2] = {-1e300, -1e300};
    for (const CameraFrame& f : frames) {
      for (int a = 0; a < 2; ++a) {
        lo_[a] = std::min(lo_[a], f.c[a]);
        hi[a] = std::max(hi[a], f.c[a]);
      }
    }
    nx_ = static_cast<int>((hi[0] - lo_[0]) / cell_) + 1;
    ny_ = static_cast<int>((hi[1] - lo_[1]) / cell_) + 1;
    start_.assign(static_cast<size_t>(nx_) * ny_ + 1, 0);
    for (const CameraFrame& f : frames) ++start_[Cell(f.c) + 1];
    for (size_t k = 1; k < start_.size(); ++k) start_[k] += start_[k - 1];
    cameras_.resize(frames.size());
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (size_t i = 0; i < frames.size(); ++i) {
      cameras_[fill[Cell(frames[i].c)]++] = static_cast<int>(i);
    }
  }

  // Calls visit(camera) for every camera within `cell` (in x and y) of p,
  // and some further away.
  template <typename Visit>
  void ForCamerasNear(const double p[3], const Visit& visit) const {
    const int cx = static_cast<int>(std::floor((p[0] - lo_[0]) / cell_));
    const int cy = static_cast<int>(std::floor((p[1] - lo_[1]) / cell_));
    for (int x = std::max(0, cx - 1); x <= std::min(nx_ - 1, cx + 1); ++x) {
      for (int y = std::max(0, cy - 1); y <= std::min(ny_ - 1, cy + 1); ++y) {
        const size_t c = static_cast<size_t>(x) * ny_ + y;
        for (int k = start_[c]; k < start_[c + 1]; ++k) visit(cameras_[k]);
      }
    }
  }

 private:
  size_t Cell(const double p[3]) const {
    const int x = std::min(nx_ - 1, static_cast<int>((p[0] - lo_[0]) / cell_));
    const int y = std::min(ny_ - 1, static_cast<int>((p[1] - lo_[1]) / cell_));
    return static_cast<size_t>(x) * ny_ + y;
  }

  double cell_;
  double lo_[2];
  int nx_ = 0, ny_ = 0;
  std::vector<int> start_;
  std::vector<int> cameras_;
};

int NumCameras(const CitySceneOptions& o) {
  return static_cast<int>(std::lround(o.num_observations / o.observations_per_camera));
}

// Appends "field = value must be constraint" to *error and returns false.
bool Invalid(const char* field, double value, const std::string& constraint,
             std::string* error) {
  std::ostringstream out;
  out << "CitySceneOptions::" << field << " = " << value << " must be " << constraint;
  if (error != nullptr) *error = out.str();
  return false;
}

}  // namespace

bool CitySceneOptions::IsValid(std::string* error) const {
  // Written as !(value in range) so that NaN fails every check.
  if (!(observations_per_camera > 0.0 && std::isfinite(observations_per_camera))) {
    return Invalid("observations_per_camera", observations_per_camera, "> 0", error);
  }
  if (!(num_observations >= 1 && num_observations <= 1000000000)) {
    return Invalid("num_observations", num_observations, "in [1, 1e9]", error);
  }
  if (NumCameras(*this) < 2) {
    std::ostringstream constraint;
    constraint << ">= 2 * observations_per_camera = " << 2 * observations_per_camera
               << " (num_observations / observations_per_camera, rounded, is the number of "
                  "cameras, and there must be at least 2)";
    return Invalid("num_observations", num_observations, constraint.str(), error);
  }
  if (!(mean_track_length >= 2.0 && mean_track_length <= 20.0)) {
    return Invalid("mean_track_length", mean_track_length, "in [2, 20]", error);
  }
  if (!(block_size > 0.0 && std::isfinite(block_size))) {
    return Invalid("block_size", block_size, "> 0", error);
  }
  if (!(street_width > 0.0 && std::isfinite(street_width))) {
    return Invalid("street_width", street_width, "> 0", error);
  }
  if (!(min_building_height > 0.0)) {
    return Invalid("min_building_height", min_building_height, "> 0", error);
  }
  if (!(max_building_height >= min_building_height && std::isfinite(max_building_height))) {
    return Invalid("max_building_height", max_building_height,
                   ">= min_building_height = " + std::to_string(min_building_height), error);
  }
  if (!(camera_spacing > 0.0 && camera_spacing <= block_size + street_width)) {
    return Invalid("camera_spacing", camera_spacing,
                   "in (0, block_size + street_width], one street segment", error);
  }
  if (!(camera_height > kCameraHeightJitter && std::isfinite(camera_height))) {
    return Invalid("camera_height", camera_height,
                   "> 0.3 (the height jitter: cameras stay above the ground)", error);
  }
  if (!(sideways_fraction >= 0.0 && sideways_fraction <= 1.0)) {
    return Invalid("sideways_fraction", sideways_fraction, "in [0, 1]", error);
  }
  if (!(max_viewing_distance >= camera_spacing && std::isfinite(max_viewing_distance))) {
    return Invalid("max_viewing_distance", max_viewing_distance,
                   ">= camera_spacing = " + std::to_string(camera_spacing) +
                       " (else no two cameras share a point)",
                   error);
  }
  if (!(max_incidence_angle_deg > 0.0 && max_incidence_angle_deg < 90.0)) {
    return Invalid("max_incidence_angle_deg", max_incidence_angle_deg, "in (0, 90)", error);
  }
  if (!(focal > 0.0 && std::isfinite(focal))) return Invalid("focal", focal, "> 0", error);
  if (!(focal_jitter >= 0.0 && focal_jitter < 1.0)) {
    return Invalid("focal_jitter", focal_jitter, "in [0, 1)", error);
  }
  if (!(image_width >= 16.0 && std::isfinite(image_width))) {
    return Invalid("image_width", image_width, ">= 16 pixels", error);
  }
  if (!(image_height >= 16.0 && std::isfinite(image_height))) {
    return Invalid("image_height", image_height, ">= 16 pixels", error);
  }
  if (!(pixel_noise >= 0.0 && std::isfinite(pixel_noise))) {
    return Invalid("pixel_noise", pixel_noise, ">= 0", error);
  }
  if (!(outlier_fraction >= 0.0 && outlier_fraction <= 1.0)) {
    return Invalid("outlier_fraction", outlier_fraction, "in [0, 1]", error);
  }
  if (!(outlier_magnitude > 0.0 && std::isfinite(outlier_magnitude))) {
    return Invalid("outlier_magnitude", outlier_magnitude, "> 0", error);
  }
  // With this bound at least about 5 % of the offset square is long enough
  // and keeps the outlier inside the image, from any true projection.
  const double max_offset =
      0.5 * std::min({outlier_magnitude, 0.5 * image_width, 0.5 * image_height});
  if (!(min_outlier_offset >= 0.0 && min_outlier_offset <= max_offset)) {
    return Invalid("min_outlier_offset", min_outlier_offset,
                   "in [0, min(outlier_magnitude, image_width / 2, image_height / 2) / 2 = " +
                       std::to_string(max_offset) + "]",
                   error);
  }
  if (!(camera_rotation_perturbation >= 0.0 && std::isfinite(camera_rotation_perturbation))) {
    return Invalid("camera_rotation_perturbation", camera_rotation_perturbation, ">= 0", error);
  }
  if (!(camera_translation_perturbation >= 0.0 &&
        std::isfinite(camera_translation_perturbation))) {
    return Invalid("camera_translation_perturbation", camera_translation_perturbation, ">= 0",
                   error);
  }
  if (!(point_perturbation >= 0.0 && std::isfinite(point_perturbation))) {
    return Invalid("point_perturbation", point_perturbation, ">= 0", error);
  }
  return true;
}

bool MakeCityScene(const CitySceneOptions& options, BalProblem* initial,
                   BalProblem* ground_truth, std::vector<bool>* is_outlier,
                   std::string* error) {
  if (!options.IsValid(error)) return false;
  if (initial == nullptr) {
    if (error != nullptr) *error = "MakeCityScene: no output problem given";
    return false;
  }
  const int num_cameras = NumCameras(options);
  const City city(options, StreamSeed(options.seed, kLayoutStream));

  // Cameras along the streets, a whole number per segment.
  Random layout(StreamSeed(options.seed, kLayoutStream));
  const double pitch = city.pitch();
  const int per_segment = std::max(1, static_cast<int>(std::lround(pitch / options.camera_spacing)));
  const double spacing = pitch / per_segment;
  const std::vector<Segment> segments =
      SegmentsInGrowthOrder((num_cameras + per_segment - 1) / per_segment);
  BalProblem truth(num_cameras, 0);
  std::vector<CameraFrame> frames(num_cameras);
  for (int i = 0; i < num_cameras; ++i) {
    const Segment& s = segments[i / per_segment];
    const double along[2] = {s.horizontal ? 1.0 : 0.0, s.horizontal ? 0.0 : 1.0};
    const double side[2] = {-along[1], along[0]};
    const double u = (i % per_segment + 0.5) * spacing;
    const double lateral = layout.Uniform(-0.25, 0.25) * options.street_width;
    const double c[3] = {s.i * pitch + u * along[0] + lateral * side[0],
                         s.j * pitch + u * along[1] + lateral * side[1],
                         options.camera_height +
                             layout.Uniform(-kCameraHeightJitter, kCameraHeightJitter)};
    const bool sideways = layout.Uniform() < options.sideways_fraction;
    const bool flip = layout.Uniform() < 0.5;
    const double* heading = sideways ? side : along;
    const double yaw = std::atan2(heading[1], heading[0]) + (flip ? kPi : 0.0) +
                       layout.Uniform(-kHeadingJitter, kHeadingJitter);
    const double tilt = layout.Uniform(0.0, kMaxTilt);
    const double focal =
        options.focal * (1.0 + layout.Uniform(-options.focal_jitter, options.focal_jitter));
    MakeCamera(c, yaw, tilt, focal, truth.mutable_camera(i), &frames[i]);
  }

  // Whether camera k sees the point X on a surface with normal n (the
  // class comment of the header lists the conditions).
  const double max_distance2 = options.max_viewing_distance * options.max_viewing_distance;
  const double min_cos_incidence = std::cos(options.max_incidence_angle_deg * kDegree);
  const double half_width = 0.5 * options.image_width - kImageMargin;
  const double half_height = 0.5 * options.image_height - kImageMargin;
  auto sees = [&](int k, const double X[3], const double n[3]) {
    const CameraFrame& f = frames[k];
    const double v[3] = {X[0] - f.c[0], X[1] - f.c[1], X[2] - f.c[2]};
    const double distance2 = Dot(v, v);
    if (distance2 > max_distance2) return false;
    if (-Dot(v, n) < min_cos_incidence * std::sqrt(distance2)) return false;
    const double depth = Dot(f.R + 6, v);  // P_z, negative in front
    if (depth > -kMinDepth) return false;
    if (std::abs(f.focal * Dot(f.R, v) / depth) > half_width) return false;
    if (std::abs(f.focal * Dot(f.R + 3, v) / depth) > half_height) return false;
    return !city.Occluded(f.c, X);
  };

  // Points and tracks.
  Random tracks(StreamSeed(options.seed, kTrackStream));
  const CameraGrid grid(frames, options.max_viewing_distance);
  // Track length 2 + k, k geometric with mean mean_track_length - 2.
  const double extra_mean = options.mean_track_length - 2.0;
  const double log_keep = extra_mean > 0.0 ? std::log(extra_mean / (extra_mean + 1.0)) : 0.0;
  auto draw_track_length = [&]() {
    if (extra_mean <= 0.0) return 2;
    const double extra = std::floor(std::log(1.0 - tracks.Uniform()) / log_keep);
    return static_cast<int>(std::min<double>(kMaxTrackLength, 2.0 + extra));
  };
  const long long target = options.num_observations;
  truth.ReserveObservations(static_cast<int>(target + 1));
  truth.mutable_points()->reserve(
      3 * static_cast<size_t>(1.02 * target / options.mean_track_length + 64));
  std::vector<int> visible, best;
  int carry = 0;          // observations earlier points could not take
  int next_anchor = 0;
  long long failures_in_a_row = 0;
  const long long max_failures_in_a_row = 100LL * num_cameras + 1000;
  while (truth.num_observations() < target) {
    const int anchor = next_anchor;
    next_anchor = (next_anchor + 1) % num_cameras;
    const long long remaining = target - truth.num_observations();
    const int wanted = static_cast<int>(std::min<long long>(
        std::min(kMaxTrackLength, draw_track_length() + carry), std::max(2LL, remaining)));
    const CameraFrame& a = frames[anchor];
    best.clear();
    double best_X[3] = {0.0, 0.0, 0.0};
    for (int attempt = 0; attempt < kRayAttempts && static_cast<int>(best.size()) < wanted;
         ++attempt) {
      // The ray of a random pixel: camera-frame direction (x/f, y/f, -1).
      const double px = tracks.Uniform(-half_width, half_width) / a.focal;
      const double py = tracks.Uniform(-half_height, half_height) / a.focal;
      double d[3];
      for (int k = 0; k < 3; ++k) d[k] = a.R[k] * px + a.R[3 + k] * py - a.R[6 + k];
      Normalize(d);
      double t = 0.0, normal[3];
      if (!city.CastRay(a.c, d, options.max_viewing_distance, &t, normal)) continue;
      const double X[3] = {a.c[0] + t * d[0], a.c[1] + t * d[1], a.c[2] + t * d[2]};
      if (!sees(anchor, X, normal)) continue;
      visible.clear();
      grid.ForCamerasNear(X, [&](int k) {
        if (sees(k, X, normal)) visible.push_back(k);
      });
      if (visible.size() > best.size()) {
        best.swap(visible);
        std::copy(X, X + 3, best_X);
      }
    }
    if (best.size() < 2) {
      if (++failures_in_a_row > max_failures_in_a_row) {
        if (error != nullptr) {
          *error = "MakeCityScene: " + std::to_string(failures_in_a_row) +
                   " points in a row were seen by fewer than 2 cameras; the layout "
                   "options leave the cameras without common views";
        }
        return false;
      }
      continue;
    }
    failures_in_a_row = 0;
    const int length = std::min<int>(wanted, static_cast<int>(best.size()));
    carry = wanted - length;
    // The anchor and length - 1 others, uniformly (partial Fisher-Yates).
    std::swap(*std::find(best.begin(), best.end(), anchor), best[0]);
    for (int k = 1; k < length; ++k) {
      std::swap(best[k], best[k + tracks.UniformInt(static_cast<int>(best.size()) - k)]);
    }
    std::sort(best.begin(), best.begin() + length);
    const int point = truth.num_points();
    truth.mutable_points()->insert(truth.mutable_points()->end(), best_X, best_X + 3);
    for (int k = 0; k < length; ++k) {
      double projection[2];
      CHECK(BalReprojectionError::Residual(truth.camera(best[k]), truth.point(point), 0.0, 0.0,
                                           projection));
      truth.AddObservation(best[k], point, projection[0], projection[1]);
    }
  }

  // Outliers (selection sampling: exactly the rounded count, uniformly, in
  // one pass) and pixel noise.
  Random noise(StreamSeed(options.seed, kNoiseStream));
  const int num_observations = truth.num_observations();
  long long outliers_left = std::min<long long>(
      num_observations, std::llround(options.outlier_fraction * num_observations));
  std::vector<bool> outlier(num_observations, false);
  const double min_offset2 = options.min_outlier_offset * options.min_outlier_offset;
  for (int k = 0; k < num_observations; ++k) {
    double* xy = truth.mutable_observation(k);
    if (noise.Uniform() * (num_observations - k) < outliers_left) {
      --outliers_left;
      outlier[k] = true;
      double dx = 0.0, dy = 0.0;
      do {
        dx = noise.Uniform(-options.outlier_magnitude, options.outlier_magnitude);
        dy = noise.Uniform(-options.outlier_magnitude, options.outlier_magnitude);
      } while (dx * dx + dy * dy < min_offset2 ||
               !(std::abs(xy[0] + dx) < 0.5 * options.image_width &&
                 std::abs(xy[1] + dy) < 0.5 * options.image_height));
      xy[0] += dx;
      xy[1] += dy;
    } else {
      xy[0] += options.pixel_noise * noise.Normal();
      xy[1] += options.pixel_noise * noise.Normal();
    }
  }

  if (ground_truth != nullptr) *ground_truth = truth;
  // The initial guess: perturbed cameras and points, in place.
  Random perturbation(StreamSeed(options.seed, kPerturbationStream));
  for (int i = 0; i < num_cameras; ++i) {
    double* camera = truth.mutable_camera(i);
    const double delta[3] = {options.camera_rotation_perturbation * perturbation.Normal(),
                             options.camera_rotation_perturbation * perturbation.Normal(),
                             options.camera_rotation_perturbation * perturbation.Normal()};
    ComposeRotation(delta, camera);
    for (int c = 3; c < 6; ++c) {
      camera[c] += options.camera_translation_perturbation * perturbation.Normal();
    }
  }
  for (double& v : *truth.mutable_points()) {
    v += options.point_perturbation * perturbation.Normal();
  }
  *initial = std::move(truth);
  if (is_outlier != nullptr) *is_outlier = std::move(outlier);
  return true;
}

}  // namespace bal
}  // namespace ceres_asker
