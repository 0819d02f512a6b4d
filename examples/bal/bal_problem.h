// A bundle adjustment problem in the "Bundle Adjustment in the Large" (BAL)
// format of Agarwal, Snavely, Seitz and Szeliski (ECCV 2010).
//
// A BAL file is plain text (often bzip2-compressed):
//
//   num_cameras num_points num_observations
//   camera_index point_index x y           <- num_observations lines
//   ...
//   camera parameters                      <- 9 * num_cameras numbers
//   point coordinates                      <- 3 * num_points numbers
//
// Each camera is 9 numbers: an angle-axis rotation (3), a translation (3), the
// focal length f and two radial distortion coefficients k1, k2. Each point is
// 3 numbers (world coordinates). Observations are in pixels, relative to the
// image centre. See camera_models.h for the projection.
#ifndef CERES_ASKER_EXAMPLES_BAL_BAL_PROBLEM_H_
#define CERES_ASKER_EXAMPLES_BAL_BAL_PROBLEM_H_

#include <cstddef>
#include <string>
#include <vector>

namespace ceres_asker {
namespace bal {

class BalProblem {
 public:
  static constexpr int kCameraSize = 9;
  static constexpr int kPointSize = 3;

  // An empty problem (no cameras, points or observations).
  BalProblem() = default;
  // num_cameras zero cameras and num_points zero points, no observations.
  BalProblem(int num_cameras, int num_points);

  // Reads a BAL file, plain text or bzip2-compressed (decided by the "BZh"
  // magic at the start of the file, not by the name). CRLF line endings are
  // accepted, numbers may be separated by any whitespace. On success replaces
  // *problem and returns true. On any malformed input returns false, leaves
  // *problem unchanged and, if error is not null, sets *error to a message of
  // the form "path:line: what was expected, got 'token'". Never aborts, and
  // never allocates much more memory than the input really needs.
  static bool Load(const std::string& path, BalProblem* problem,
                   std::string* error);

  // Writes the problem as a BAL file, bzip2-compressed if path ends in
  // ".bz2" and plain text otherwise (numbers printed with %.17g, so Load() of
  // the result reproduces the problem exactly; the compressed file
  // decompresses to the bytes of the plain one). The text is streamed
  // through a small buffer, never held whole in memory: a BAL file of
  // millions of observations is hundreds of megabytes of text. On failure
  // returns false with *error naming the path (a partial file may be left).
  bool WriteBal(const std::string& path, std::string* error) const;

  // Writes an ASCII PLY point cloud: the points in white and the camera
  // centres (c = -R^T t) in green.
  bool WritePly(const std::string& path, std::string* error) const;

  // Appends an observation and returns its index. The indices must be valid
  // (checked with a glog CHECK: this is for programmatic construction).
  int AddObservation(int camera_index, int point_index, double x, double y);
  // Reserves room for this many observations in all, so a generator that
  // knows its size adds them without the vectors' regrowth (which briefly
  // holds the old and the new storage).
  void ReserveObservations(int num_observations);

  int num_cameras() const { return static_cast<int>(cameras_.size() / kCameraSize); }
  int num_points() const { return static_cast<int>(points_.size() / kPointSize); }
  int num_observations() const { return static_cast<int>(camera_index_.size()); }

  // Per-observation camera and point indices.
  const std::vector<int>& camera_index() const { return camera_index_; }
  const std::vector<int>& point_index() const { return point_index_; }
  // Observed pixel coordinates, 2 per observation: x0 y0 x1 y1 ...
  const std::vector<double>& observations() const { return observations_; }
  // Camera parameters, 9 per camera, and point coordinates, 3 per point.
  const std::vector<double>& cameras() const { return cameras_; }
  const std::vector<double>& points() const { return points_; }

  double observed_x(int k) const { return observations_[2 * static_cast<size_t>(k)]; }
  double observed_y(int k) const { return observations_[2 * static_cast<size_t>(k) + 1]; }
  double* mutable_observation(int k) { return &observations_[2 * static_cast<size_t>(k)]; }
  const double* observation(int k) const { return &observations_[2 * static_cast<size_t>(k)]; }

  double* mutable_camera(int i) { return &cameras_[kCameraSize * static_cast<size_t>(i)]; }
  const double* camera(int i) const { return &cameras_[kCameraSize * static_cast<size_t>(i)]; }
  double* mutable_point(int j) { return &points_[kPointSize * static_cast<size_t>(j)]; }
  const double* point(int j) const { return &points_[kPointSize * static_cast<size_t>(j)]; }

  // The camera and point of observation k.
  double* mutable_camera_for_observation(int k) { return mutable_camera(camera_index_[k]); }
  double* mutable_point_for_observation(int k) { return mutable_point(point_index_[k]); }
  const double* camera_for_observation(int k) const { return camera(camera_index_[k]); }
  const double* point_for_observation(int k) const { return point(point_index_[k]); }

  // Direct access to the storage, e.g. for copying parameters between
  // problems of the same size.
  std::vector<double>* mutable_cameras() { return &cameras_; }
  std::vector<double>* mutable_points() { return &points_; }

  // The camera centre c = -R^T t of camera i.
  void CameraCenter(int i, double center[3]) const;

 private:
  friend class BalParser;

  std::vector<int> camera_index_;
  std::vector<int> point_index_;
  std::vector<double> observations_;
  std::vector<double> cameras_;
  std::vector<double> points_;
};

}  // namespace bal
}  // namespace ceres_asker

#endif  // CERES_ASKER_EXAMPLES_BAL_BAL_PROBLEM_H_
