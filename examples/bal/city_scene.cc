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
#include "examples/bal/scene_geometry.h"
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
// Turns as anchor without a point after which an unused camera is turned.
constexpr int kTurnAfter = 2;
constexpr int kMaxTrackLength = 64;
// Blocks are shrunk by this (metres) in the occlusion test, so that a point
// on a facade is not hidden by its own building.
constexpr double kFacadeEpsilon = 1e-3;

// Independent random streams, one per stage (see CitySceneOptions::seed).
enum Stream : uint64_t {
  kBuildingStream = 1,  // block heights (a hash, not a sequence)
  kLayoutStream,        // camera positions, headings and focal lengths
  kTrackStream,         // rays, track lengths, track members
  kNoiseStream,         // outliers and pixel noise
  kPerturbationStream   // the initial guess
};

uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

unsigned StreamSeed(unsigned seed, Stream stream) {
  return static_cast<unsigned>(SplitMix64((static_cast<uint64_t>(seed) << 8) ^ stream) >> 32);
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
// lie between (i P, j P) and ((i+1) P, j P), vertical ones between (i P, j P)
// and (i P, (j+1) P). Cameras fill a segment from its start: (i P, j P), or
// the other end if reversed.
struct Segment {
  bool horizontal;
  int i, j;
  bool reversed;
};

// The first `count` segments, block by block in growing squares from block
// (0, 0): shell k is blocks (k, 0..k), then (0..k-1, k). A block's new sides
// are taken counter-clockwise from its bottom-left corner (bottom, right,
// top reversed, left reversed), and every new side starts where a side
// taken before it ends. So the cameras of any prefix, even one that ends
// partway along a segment, form one connected chain of streets.
std::vector<Segment> SegmentsInGrowthOrder(int count) {
  std::vector<Segment> segments;
  std::set<std::tuple<bool, int, int>> taken;
  auto add = [&](bool horizontal, int i, int j, bool reversed) {
    if (static_cast<int>(segments.size()) < count && taken.emplace(horizontal, i, j).second) {
      segments.push_back({horizontal, i, j, reversed});
    }
  };
  for (int k = 0; static_cast<int>(segments.size()) < count; ++k) {
    std::vector<std::pair<int, int>> shell;
    for (int j = 0; j <= k; ++j) shell.emplace_back(k, j);
    for (int i = 0; i < k; ++i) shell.emplace_back(i, k);
    for (const auto& [i, j] : shell) {
      add(true, i, j, false);
      add(false, i + 1, j, false);
      add(true, i, j + 1, true);
      add(false, i, j, true);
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
  if (!(observations_per_camera >= 1.0 && std::isfinite(observations_per_camera))) {
    return Invalid("observations_per_camera", observations_per_camera, ">= 1", error);
  }
  if (!(num_observations >= 1 && num_observations <= 1000000000)) {
    return Invalid("num_observations", num_observations, "in [1, 1e9]", error);
  }
  if (NumCameras(*this) < 2) {
    std::ostringstream constraint;
    constraint << ">= 1.5 * observations_per_camera = " << 1.5 * observations_per_camera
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

namespace {

// The cameras as the generator sees them; yaw and tilt are kept so that a
// camera can be turned (MakePointsAndTracks).
struct CameraLayout {
  std::vector<CameraFrame> frames;
  std::vector<double> yaws;
  std::vector<double> tilts;
};

// The cameras along the streets, camera_spacing apart, segment by segment
// (SegmentsInGrowthOrder), into truth's cameras and the returned layout.
CameraLayout PlaceCameras(const CitySceneOptions& options, double pitch, BalProblem* truth) {
  const int num_cameras = truth->num_cameras();
  Random layout(StreamSeed(options.seed, kLayoutStream));
  const int per_segment =
      std::max(1, static_cast<int>(std::lround(pitch / options.camera_spacing)));
  const double spacing = pitch / per_segment;
  std::vector<Segment> segments =
      SegmentsInGrowthOrder((num_cameras + per_segment - 1) / per_segment);
  // Shift the grid by whole blocks so that the world origin is near the
  // middle of the cameras, as a reconstruction's would be: BAL's t = -R c
  // grows with the distance from the origin.
  double sum[2] = {0.0, 0.0};
  for (const Segment& s : segments) {
    sum[0] += s.i;
    sum[1] += s.j;
  }
  const int shift[2] = {static_cast<int>(std::lround(sum[0] / segments.size())),
                        static_cast<int>(std::lround(sum[1] / segments.size()))};
  for (Segment& s : segments) {
    s.i -= shift[0];
    s.j -= shift[1];
  }
  CameraLayout cameras;
  cameras.frames.resize(num_cameras);
  cameras.yaws.resize(num_cameras);
  cameras.tilts.resize(num_cameras);
  for (int i = 0; i < num_cameras; ++i) {
    const Segment& s = segments[i / per_segment];
    const double along[2] = {s.horizontal ? 1.0 : 0.0, s.horizontal ? 0.0 : 1.0};
    const double side[2] = {-along[1], along[0]};
    const double start = (i % per_segment + 0.5) * spacing;
    const double u = s.reversed ? pitch - start : start;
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
    MakeCamera(c, yaw, tilt, focal, truth->mutable_camera(i), &cameras.frames[i]);
    cameras.yaws[i] = yaw;
    cameras.tilts[i] = tilt;
  }
  return cameras;
}

// Whether a camera sees a point X on a surface with outward normal n: within
// max_viewing_distance, at most max_incidence_angle_deg from the normal, at
// least kMinDepth in front, its projection inside the image (kImageMargin
// in), and no building in between.
class Visibility {
 public:
  Visibility(const CitySceneOptions& options, const City& city,
             const std::vector<CameraFrame>& frames)
      : city_(city),
        frames_(frames),
        max_distance2_(options.max_viewing_distance * options.max_viewing_distance),
        min_cos_incidence_(std::cos(options.max_incidence_angle_deg * kDegree)),
        half_width_(0.5 * options.image_width - kImageMargin),
        half_height_(0.5 * options.image_height - kImageMargin) {}

  bool Sees(int camera, const double X[3], const double n[3]) const {
    const CameraFrame& f = frames_[camera];
    const double v[3] = {X[0] - f.c[0], X[1] - f.c[1], X[2] - f.c[2]};
    const double distance2 = Dot(v, v);
    if (distance2 > max_distance2_) return false;
    if (-Dot(v, n) < min_cos_incidence_ * std::sqrt(distance2)) return false;
    const double depth = Dot(f.R + 6, v);  // P_z, negative in front
    if (depth > -kMinDepth) return false;
    if (std::abs(f.focal * Dot(f.R, v) / depth) > half_width_) return false;
    if (std::abs(f.focal * Dot(f.R + 3, v) / depth) > half_height_) return false;
    return !city_.Occluded(f.c, X);
  }

  double half_width() const { return half_width_; }
  double half_height() const { return half_height_; }

 private:
  const City& city_;
  const std::vector<CameraFrame>& frames_;
  double max_distance2_;
  double min_cos_incidence_;
  double half_width_;
  double half_height_;
};

// Track length 2 + k, k geometric with mean mean_track_length - 2, at most
// kMaxTrackLength.
class TrackLengthDistribution {
 public:
  explicit TrackLengthDistribution(double mean)
      : extra_mean_(mean - 2.0),
        log_keep_(extra_mean_ > 0.0 ? std::log(extra_mean_ / (extra_mean_ + 1.0)) : 0.0) {}

  int Draw(Random* random) const {
    if (extra_mean_ <= 0.0) return 2;
    const double extra = std::floor(std::log(1.0 - random->Uniform()) / log_keep_);
    return static_cast<int>(std::min<double>(kMaxTrackLength, 2.0 + extra));
  }

 private:
  double extra_mean_;
  double log_keep_;  // log P(k > j + 1 | k > j)
};

// The points and their exact observations, into truth, until it has
// options.num_observations observations (or one more). Each point comes
// from a pixel ray of the next camera in turn (its anchor); the track is the
// anchor and others drawn uniformly among the cameras that see the point.
// False, with *error set, if points keep failing to be seen by 2 cameras.
bool MakePointsAndTracks(const CitySceneOptions& options, const City& city,
                         CameraLayout* cameras, BalProblem* truth, std::string* error) {
  const int num_cameras = truth->num_cameras();
  std::vector<CameraFrame>& frames = cameras->frames;
  const Visibility visibility(options, city, frames);
  const CameraGrid grid(frames, options.max_viewing_distance);
  const TrackLengthDistribution track_length(options.mean_track_length);
  Random tracks(StreamSeed(options.seed, kTrackStream));

  const long long target = options.num_observations;
  truth->ReserveObservations(static_cast<int>(target + 1));
  truth->mutable_points()->reserve(
      3 * static_cast<size_t>(1.02 * target / options.mean_track_length + 64));
  std::vector<int> visible, best;
  std::vector<int> observations_of(num_cameras, 0), anchor_failures(num_cameras, 0);
  int carry = 0;  // observations earlier points could not take
  int next_anchor = 0;
  long long failures_in_a_row = 0;
  const long long max_failures_in_a_row = 100LL * num_cameras + 1000;
  while (truth->num_observations() < target) {
    const int anchor = next_anchor;
    next_anchor = (next_anchor + 1) % num_cameras;
    const long long remaining = target - truth->num_observations();
    const int wanted = static_cast<int>(std::min<long long>(
        std::min(kMaxTrackLength, track_length.Draw(&tracks) + carry),
        std::max(2LL, remaining)));
    const CameraFrame& a = frames[anchor];
    // The point of the pixel ray, among kRayAttempts, that most cameras see.
    best.clear();
    double best_X[3] = {0.0, 0.0, 0.0};
    for (int attempt = 0; attempt < kRayAttempts && static_cast<int>(best.size()) < wanted;
         ++attempt) {
      // The ray of a random pixel: camera-frame direction (x/f, y/f, -1).
      const double px = tracks.Uniform(-visibility.half_width(), visibility.half_width()) /
                        a.focal;
      const double py = tracks.Uniform(-visibility.half_height(), visibility.half_height()) /
                        a.focal;
      double d[3];
      for (int k = 0; k < 3; ++k) d[k] = a.R[k] * px + a.R[3 + k] * py - a.R[6 + k];
      Normalize(d);
      double t = 0.0, normal[3];
      if (!city.CastRay(a.c, d, options.max_viewing_distance, &t, normal)) continue;
      const double X[3] = {a.c[0] + t * d[0], a.c[1] + t * d[1], a.c[2] + t * d[2]};
      if (!visibility.Sees(anchor, X, normal)) continue;
      visible.clear();
      grid.ForCamerasNear(X, [&](int k) {
        if (visibility.Sees(k, X, normal)) visible.push_back(k);
      });
      if (visible.size() > best.size()) {
        best.swap(visible);
        std::copy(X, X + 3, best_X);
      }
    }
    if (best.size() < 2) {
      // A camera that sees nothing another camera sees is turned by 90
      // degrees after every kTurnAfter failures, as long as no observation
      // uses it.
      if (observations_of[anchor] == 0 && ++anchor_failures[anchor] % kTurnAfter == 0) {
        cameras->yaws[anchor] += 0.5 * kPi;
        MakeCamera(frames[anchor].c, cameras->yaws[anchor], cameras->tilts[anchor],
                   frames[anchor].focal, truth->mutable_camera(anchor), &frames[anchor]);
      }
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
    const int point = truth->num_points();
    truth->mutable_points()->insert(truth->mutable_points()->end(), best_X, best_X + 3);
    for (int k = 0; k < length; ++k) {
      double projection[2];
      CHECK(BalReprojectionError::Residual(truth->camera(best[k]), truth->point(point), 0.0,
                                           0.0, projection));
      truth->AddObservation(best[k], point, projection[0], projection[1]);
      ++observations_of[best[k]];
    }
  }
  return true;
}

// Outliers (selection sampling: exactly the rounded count, uniformly, in one
// pass) and pixel noise on truth's exact observations.
void AddNoiseAndOutliers(const CitySceneOptions& options, BalProblem* truth,
                         std::vector<bool>* outlier) {
  Random noise(StreamSeed(options.seed, kNoiseStream));
  const int num_observations = truth->num_observations();
  long long outliers_left = std::min<long long>(
      num_observations, std::llround(options.outlier_fraction * num_observations));
  outlier->assign(num_observations, false);
  const double min_offset2 = options.min_outlier_offset * options.min_outlier_offset;
  for (int k = 0; k < num_observations; ++k) {
    double* xy = truth->mutable_observation(k);
    if (noise.Uniform() * (num_observations - k) < outliers_left) {
      --outliers_left;
      (*outlier)[k] = true;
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
}

// The initial guess, in place: each rotation turns about the camera centre
// and the centre moves (perturbing BAL's t = -R c instead would move the
// centre by the rotation times the distance from the world origin); the
// points move.
void PerturbInitialGuess(const CitySceneOptions& options,
                         const std::vector<CameraFrame>& frames, BalProblem* problem) {
  Random perturbation(StreamSeed(options.seed, kPerturbationStream));
  for (int i = 0; i < problem->num_cameras(); ++i) {
    double* camera = problem->mutable_camera(i);
    const double delta[3] = {options.camera_rotation_perturbation * perturbation.Normal(),
                             options.camera_rotation_perturbation * perturbation.Normal(),
                             options.camera_rotation_perturbation * perturbation.Normal()};
    double c[3];
    for (int k = 0; k < 3; ++k) {
      c[k] = frames[i].c[k] + options.camera_translation_perturbation * perturbation.Normal();
    }
    ComposeRotation(delta, camera);
    double Rc[3];
    ceres::AngleAxisRotatePoint(camera, c, Rc);
    for (int k = 0; k < 3; ++k) camera[3 + k] = -Rc[k];
  }
  for (double& v : *problem->mutable_points()) {
    v += options.point_perturbation * perturbation.Normal();
  }
}

}  // namespace

bool MakeCityScene(const CitySceneOptions& options, BalProblem* initial,
                   BalProblem* ground_truth, std::vector<bool>* is_outlier,
                   std::string* error) {
  if (!options.IsValid(error)) return false;
  if (initial == nullptr) {
    if (error != nullptr) *error = "MakeCityScene: no output problem given";
    return false;
  }
  const City city(options, StreamSeed(options.seed, kBuildingStream));
  BalProblem truth(NumCameras(options), 0);
  CameraLayout cameras = PlaceCameras(options, city.pitch(), &truth);
  if (!MakePointsAndTracks(options, city, &cameras, &truth, error)) return false;
  std::vector<bool> outlier;
  AddNoiseAndOutliers(options, &truth, &outlier);
  if (ground_truth != nullptr) *ground_truth = truth;
  PerturbInitialGuess(options, cameras.frames, &truth);
  *initial = std::move(truth);
  if (is_outlier != nullptr) *is_outlier = std::move(outlier);
  return true;
}

}  // namespace bal
}  // namespace ceres_asker
