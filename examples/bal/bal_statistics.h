// The shape of a bundle adjustment problem in a few numbers: sizes, track
// lengths (observations per point), observations per camera and the extent
// of the observations in the image. They say whether a generated scene is
// of the same kind as a real BAL file (docs/PERFORMANCE.md compares them).
#ifndef CERES_ASKER_EXAMPLES_BAL_BAL_STATISTICS_H_
#define CERES_ASKER_EXAMPLES_BAL_BAL_STATISTICS_H_

#include <string>

#include "examples/bal/bal_problem.h"

namespace ceres_asker {
namespace bal {

struct BalStatistics {
  int num_cameras = 0;
  int num_points = 0;
  int num_observations = 0;
  // Over the points that have at least one observation.
  double mean_track_length = 0.0;
  int min_track_length = 0;
  int median_track_length = 0;
  int max_track_length = 0;
  // Over all cameras (a camera without observations counts as 0).
  double mean_observations_per_camera = 0.0;
  int min_observations_per_camera = 0;
  int median_observations_per_camera = 0;
  int max_observations_per_camera = 0;
  // The largest |x| and |y| of an observation, pixels.
  double max_abs_x = 0.0;
  double max_abs_y = 0.0;

  // One line: "cameras 1778, points ..., track length mean 5.03 (min/median/max ...)".
  std::string ToString() const;
};

// Linear in the size of the problem (two counting passes and two
// nth_element calls on copies of the count arrays).
BalStatistics ComputeBalStatistics(const BalProblem& problem);

}  // namespace bal
}  // namespace ceres_asker

#endif  // CERES_ASKER_EXAMPLES_BAL_BAL_STATISTICS_H_
