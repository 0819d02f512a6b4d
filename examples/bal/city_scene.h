// A city-sized synthetic bundle adjustment scene in BAL form: cameras along a
// street grid, points on building facades and on the ground, each point seen
// by a few nearby cameras, with a known ground truth and a controlled
// fraction of gross outliers.
//
// Why: the BAL files at hand have 20-50 cameras and 30-60 k observations,
// while the families that matter for large scale (Venice, Final) have
// thousands of cameras, a million points and millions of observations with
// short tracks (mean 4-6 observations per point). This generator makes
// scenes of that kind at any size from one knob, num_observations.
//
// The city (metres; x east, y north, z up, ground at z = 0) is an unbounded
// grid of square building blocks of side block_size separated by streets of
// width street_width; each block is a box of its own height. Cameras stand
// every camera_spacing metres along the street centre lines (a little off
// the centre and at about eye height), looking sideways at the facades or
// along the street, slightly upwards. The streets are filled block by block
// in growing squares from one corner, so the scene is one connected piece
// at every size. Each point is made by casting the ray of a random pixel of
// one camera (every camera in turn) into the city: it is where the ray first
// hits a facade or the ground. Its track is that camera and others, drawn at
// random among the cameras that really see the point: within
// max_viewing_distance, in front (depth >= 1 m), inside the image, facing the
// surface at no more than max_incidence_angle_deg from its normal, and with
// no building in between.
//
// The cameras are BAL cameras (camera_models.h) with k1 = k2 = 0, so the bal
// and ssba camera models agree on them, and every tool of the project reads
// the scene. The observations are the exact projections plus Gaussian pixel
// noise, with outlier_fraction of them replaced by gross outliers (the true
// projection plus a long offset, as in synthetic_scene.h, kept inside the
// image). The returned problem has the same observations as the ground
// truth, with the cameras and points perturbed (a solver's initial guess).
//
// Cost: time and memory linear in num_observations (a spatial hash of the
// cameras; no structure of size cameras x points). The returned problem is
// the only large allocation (about 24 bytes per observation and 24 per
// point), twice that if the ground truth is requested as well.
#ifndef CERES_ASKER_EXAMPLES_BAL_CITY_SCENE_H_
#define CERES_ASKER_EXAMPLES_BAL_CITY_SCENE_H_

#include <string>
#include <vector>

#include "examples/bal/bal_problem.h"

namespace ceres_asker {
namespace bal {

struct CitySceneOptions {
  // The size knob: the number of observations. The scene has exactly this
  // many, or one more when the last track would otherwise be a single
  // observation. Between 2 * observations_per_camera (2 cameras) and 10^9.
  int num_observations = 100000;
  // The mean number of observations per point, in [2, 20]. Track lengths are
  // 2 plus a geometric variable (many short tracks, a few long ones, as in
  // BAL). Where too few cameras see a point, what it cannot take is carried
  // to the next points, so the mean holds. BAL: Venice-1778 5.03,
  // Final-961 4.7, Trafalgar-21 3.2, Ladybug-49 4.1.
  double mean_track_length = 5.0;
  // The number of cameras is num_observations / observations_per_camera,
  // rounded. BAL: Venice-1778 2813, Trafalgar-21 1736, Ladybug-49 650.
  double observations_per_camera = 2800.0;

  // City layout, metres. Building heights are uniform in
  // [min_building_height, max_building_height], one per block.
  double block_size = 60.0;
  double street_width = 16.0;
  double min_building_height = 8.0;
  double max_building_height = 30.0;
  // Distance between neighbouring cameras along a street (rounded so that a
  // whole number of cameras fits one block's length of street).
  double camera_spacing = 1.5;
  // Camera heights are uniform in camera_height +- 0.3 m.
  double camera_height = 1.7;
  // This fraction of the cameras looks sideways (half to each side of the
  // street), the rest along it (half each way). Headings have +-10 degrees
  // of jitter, the view is tilted up by 0-15 degrees.
  double sideways_fraction = 0.7;
  // A camera sees a point only up to this distance and when its viewing ray
  // makes at most this angle with the surface's normal (feature matching
  // fails at grazing angles).
  double max_viewing_distance = 40.0;
  double max_incidence_angle_deg = 75.0;

  // Intrinsics: each camera's focal length (pixels) is uniform in
  // focal * (1 +- focal_jitter); the image is image_width x image_height
  // pixels centred on the principal point (BAL's coordinates), and every
  // true projection lies inside it.
  double focal = 600.0;
  double focal_jitter = 0.1;
  double image_width = 1024.0;
  double image_height = 768.0;

  // Noise and outliers, as in SyntheticSceneOptions: Gaussian noise of this
  // standard deviation on each pixel coordinate; outlier_fraction of the
  // observations (rounded to the nearest count) are the true projection plus
  // an offset uniform in [-outlier_magnitude, outlier_magnitude]^2, redrawn
  // while shorter than min_outlier_offset or outside the image.
  double pixel_noise = 0.3;
  double outlier_fraction = 0.3;
  double outlier_magnitude = 300.0;
  double min_outlier_offset = 20.0;

  // The initial guess (Gaussian standard deviations): each camera rotation
  // is composed with a random rotation of about this angle per axis (rad),
  // its translation and every point get this much noise per coordinate
  // (metres).
  double camera_rotation_perturbation = 0.01;
  double camera_translation_perturbation = 0.1;
  double point_perturbation = 0.1;

  // The layout, the tracks, the noise and the initial guess each draw from
  // their own stream derived from this seed, so that e.g. another
  // outlier_fraction changes the observations' values but not the cameras,
  // points or tracks.
  unsigned seed = 42;

  // False, with *error naming the field, its value and the constraint, if
  // the options cannot make a scene.
  bool IsValid(std::string* error) const;
};

// Builds a scene into *initial (the perturbed initial guess). If
// ground_truth is not null it receives the true cameras and points with the
// same observations; if is_outlier is not null, (*is_outlier)[k] tells
// whether observation k is a gross outlier. Observations are ordered by
// point and, within a track, by camera, as in the BAL files. Deterministic
// for given options on every platform (examples/random.h). Returns false,
// with *error set and the outputs untouched, if !options.IsValid(error).
bool MakeCityScene(const CitySceneOptions& options, BalProblem* initial,
                   BalProblem* ground_truth, std::vector<bool>* is_outlier,
                   std::string* error);

}  // namespace bal
}  // namespace ceres_asker

#endif  // CERES_ASKER_EXAMPLES_BAL_CITY_SCENE_H_
