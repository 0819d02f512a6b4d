// Robust bundle adjustment of a BAL problem with ASKER or one of the
// methods the paper compares it with, in the spirit of Ceres'
// examples/bundle_adjuster.cc.
//
//   bundle_adjuster --input=problem-21-11315-pre.txt.bz2 --method=asker
//   bundle_adjuster --synthetic --methods=asker,irls,ceres
//   bundle_adjuster --synthetic_scene=city --city_observations=1000000 \
//       --write_bal=/tmp/city-1m.txt.bz2        # write the scene, run nothing
//
// Prints each run's FullReport() and one summary line: initial and final Ψ,
// the inlier fractions at 0.577·τ (the paper's Table 1) and at τ,
// iterations and seconds.
#include <chrono>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "examples/comma_list.h"
#include "ceres/types.h"
#include "ceres_asker/options.h"
#include "examples/ba_runner.h"
#include "examples/bal/bal_statistics.h"
#include "examples/bal/city_scene.h"
#include "examples/bal/synthetic_scene.h"
#include "gflags/gflags.h"
#include "glog/logging.h"

DEFINE_string(input, "", "BAL file, plain text or .bz2.");
DEFINE_bool(synthetic, false, "Generate a scene instead of reading --input.");
DEFINE_string(synthetic_scene, "ring",
              "Which scene --synthetic generates: ring (cameras on a ring around a "
              "point cloud; --synthetic_cameras, --synthetic_points) or city (a "
              "street grid, BAL Venice-like; --city_*). --synthetic_scene=city "
              "implies --synthetic.");
DEFINE_int32(city_observations, 100000, "City scene: number of observations (its size).");
DEFINE_double(city_track_length, 5.0, "City scene: mean observations per point.");
DEFINE_double(city_observations_per_camera, 2800.0,
              "City scene: observations per camera (sets the number of cameras).");
DEFINE_double(city_camera_rotation_perturbation, 0.01,
              "City scene, initial guess: std (rad per axis) of each camera's rotation "
              "perturbation (CitySceneOptions::camera_rotation_perturbation).");
DEFINE_double(city_camera_translation_perturbation, 0.1,
              "City scene, initial guess: std (m per coordinate) of each camera centre's "
              "perturbation (CitySceneOptions::camera_translation_perturbation).");
DEFINE_double(city_point_perturbation, 0.1,
              "City scene, initial guess: std (m per coordinate) of each point's "
              "perturbation (CitySceneOptions::point_perturbation).");
DEFINE_string(write_bal, "",
              "Write the problem (generated or read, before any method runs) to this "
              "BAL file, bzip2-compressed if it ends in .bz2. Without --method or "
              "--methods nothing is run after writing.");
DEFINE_bool(print_statistics, false,
            "Print the problem's track lengths and observations per camera.");
DEFINE_int32(synthetic_cameras, 20, "Synthetic scene: cameras.");
DEFINE_int32(synthetic_points, 2000, "Synthetic scene: points.");
DEFINE_double(synthetic_outliers, 0.3, "Synthetic scene: outlier fraction.");
DEFINE_double(synthetic_noise, 0.3, "Synthetic scene: pixel noise (std).");
DEFINE_int32(seed, 42, "Synthetic scene: random seed.");
DEFINE_string(method, "asker",
              "asker, asker_paper, asker_reference, drop_in, irls, gnc, moo, mhq "
              "or ceres.");
DEFINE_string(methods, "",
              "Comma-separated methods to run one after another from the same "
              "start (overrides --method), e.g. asker,irls,ceres.");
DEFINE_int32(gnc_levels, 5, "Levels of GNC and LM-MOO.");
DEFINE_int32(num_iterations, 100, "Outer iterations.");
DEFINE_string(loss, "smooth_truncated",
              "smooth_truncated, huber, cauchy, soft_l1, arctan, tukey, none.");
DEFINE_double(tau, 1.0, "Inlier threshold of the loss, in pixels.");
DEFINE_string(camera_model, "ssba",
              "bal (Ceres/BAL model, all 9 camera parameters) or ssba (the "
              "reference's pixel-radius distortion, f, k1, k2 fixed).");
DEFINE_bool(fix_intrinsics, false, "bal model: hold f, k1, k2 constant.");
DEFINE_string(linear_solver, "sparse_schur",
              "Ceres linear solver: sparse_schur, dense_schur, iterative_schur, "
              "sparse_normal_cholesky, dense_qr, ...");
DEFINE_string(preconditioner, "schur_jacobi",
              "Preconditioner of iterative_schur / cgnr: schur_jacobi, jacobi, identity, "
              "cluster_jacobi, cluster_tridiagonal.");
DEFINE_int32(num_threads, 1, "Threads for evaluation and linear algebra.");
DEFINE_string(csv, "", "Per-iteration trace (with --methods: FILE.<method>.csv).");
DEFINE_string(summary_csv, "", "Append one summary row per method to this CSV.");
DEFINE_string(instance, "", "Instance name for --summary_csv (default: file name).");
DEFINE_string(initial_ply, "", "Write the initial reconstruction as PLY.");
DEFINE_string(final_ply, "", "Write the final reconstruction as PLY.");
DEFINE_bool(progress, false, "Print one line per iteration.");
DEFINE_int32(final_irls_iterations, -1, "ASKER: last iterations at s = 0 (-1: default).");
DEFINE_int32(half_h, -1, "ASKER: 1 = ½h in the step, 0 = h (-1: default).");
DEFINE_double(initial_lambda, -1, "ASKER: initial damping (-1: default).");
DEFINE_double(initial_weight_floor, -1,
              "ASKER: Options::initial_weight_floor (-1: default).");
DEFINE_bool(final_phase_from_best, ceres_asker::Options().final_phase_from_best_iterate,
            "ASKER: Options::final_phase_from_best_iterate (default: the library's).");
DEFINE_double(graduation_stationary_tolerance, -1,
              "ASKER: Options::graduation_stationary_tolerance (-1: default).");
DEFINE_double(function_tolerance, 0.0,
              "Stop at this relative cost change (0: run every iteration; "
              "Ceres' default is 1e-6). ASKER, drop_in and ceres.");
DEFINE_double(relative_damping_floor, 1e-8,
              "Damping of coordinate k is max(lambda, this * (J'J)_kk).");
DEFINE_string(step_linear_solver, "native",
              "What solves each step: native (ceres_asker's normal equations "
              "with CHOLMOD) or ceres (a ceres::Solve of the linear model).");

namespace {

using ceres_asker::bal::BalProblem;

int Fail(const std::string& message) {
  std::fprintf(stderr, "bundle_adjuster: %s\n", message.c_str());
  return 1;
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

int main(int argc, char** argv) {
  gflags::SetUsageMessage("Robust bundle adjustment with ASKER and its baselines.");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  google::InitGoogleLogging(argv[0]);

  ceres_asker::bal::BaRunOptions run;
  run.gnc_levels = FLAGS_gnc_levels;
  run.num_iterations = FLAGS_num_iterations;
  run.loss = FLAGS_loss;
  run.tau = FLAGS_tau;
  run.fix_intrinsics = FLAGS_fix_intrinsics;
  run.num_threads = FLAGS_num_threads;
  run.progress = FLAGS_progress;
  run.relative_damping_floor = FLAGS_relative_damping_floor;
  run.function_tolerance = FLAGS_function_tolerance;
  if (FLAGS_step_linear_solver == "native") {
    run.step_linear_solver = ceres_asker::StepLinearSolver::kNative;
  } else if (FLAGS_step_linear_solver == "ceres") {
    run.step_linear_solver = ceres_asker::StepLinearSolver::kCeres;
  } else {
    return Fail("unknown --step_linear_solver '" + FLAGS_step_linear_solver +
                "' (native or ceres)");
  }
  run.final_irls_iterations = FLAGS_final_irls_iterations;
  run.half_h = FLAGS_half_h;
  run.initial_lambda = FLAGS_initial_lambda;
  run.initial_weight_floor = FLAGS_initial_weight_floor;
  run.graduation_stationary_tolerance = FLAGS_graduation_stationary_tolerance;
  run.final_phase_from_best = FLAGS_final_phase_from_best;
  if (!ceres_asker::bal::StringToCameraModel(FLAGS_camera_model, &run.camera_model)) {
    return Fail("unknown --camera_model '" + FLAGS_camera_model + "' (bal or ssba)");
  }
  // Ceres' StringTo*Type parsers are case-insensitive (they upper-case first).
  if (!ceres::StringToLinearSolverType(FLAGS_linear_solver, &run.linear_solver)) {
    return Fail("unknown --linear_solver '" + FLAGS_linear_solver + "'");
  }
  if (!ceres::StringToPreconditionerType(FLAGS_preconditioner, &run.preconditioner)) {
    return Fail("unknown --preconditioner '" + FLAGS_preconditioner + "'");
  }
  if (FLAGS_num_iterations < 0) return Fail("--num_iterations must be >= 0");
  if (FLAGS_num_threads < 1) return Fail("--num_threads must be >= 1");

  const std::vector<std::string> methods =
      FLAGS_methods.empty() ? std::vector<std::string>{FLAGS_method} : ceres_asker::SplitCommaList(FLAGS_methods);
  for (const std::string& m : methods) {
    run.method = m;
    std::string error;
    if (!ceres_asker::bal::ValidateRunOptions(run, &error)) return Fail(error);
  }

  const bool city = FLAGS_synthetic_scene == "city";
  if (!city && FLAGS_synthetic_scene != "ring") {
    return Fail("unknown --synthetic_scene '" + FLAGS_synthetic_scene + "' (ring or city)");
  }
  // --write_bal alone only writes: a method runs if one is asked for.
  const bool run_methods =
      FLAGS_write_bal.empty() ||
      !gflags::GetCommandLineFlagInfoOrDie("method").is_default ||
      !gflags::GetCommandLineFlagInfoOrDie("methods").is_default;

  BalProblem initial;
  std::string name;
  if (city) {
    ceres_asker::bal::CitySceneOptions scene;
    scene.num_observations = FLAGS_city_observations;
    scene.mean_track_length = FLAGS_city_track_length;
    scene.observations_per_camera = FLAGS_city_observations_per_camera;
    scene.outlier_fraction = FLAGS_synthetic_outliers;
    scene.pixel_noise = FLAGS_synthetic_noise;
    scene.camera_rotation_perturbation = FLAGS_city_camera_rotation_perturbation;
    scene.camera_translation_perturbation = FLAGS_city_camera_translation_perturbation;
    scene.point_perturbation = FLAGS_city_point_perturbation;
    scene.seed = static_cast<unsigned>(FLAGS_seed);
    std::string error;
    const auto start = std::chrono::steady_clock::now();
    if (!ceres_asker::bal::MakeCityScene(scene, &initial, nullptr, nullptr, &error)) {
      return Fail(error);
    }
    // The mean track length can fall short of the request (see
    // CitySceneOptions::mean_track_length): say what was made.
    std::printf("city scene generated in %.2f s: mean track length %.2f (asked for %g)\n",
                SecondsSince(start),
                static_cast<double>(initial.num_observations()) / initial.num_points(),
                FLAGS_city_track_length);
    name = "city";
  } else if (FLAGS_synthetic) {
    ceres_asker::bal::SyntheticSceneOptions scene;
    scene.num_cameras = FLAGS_synthetic_cameras;
    scene.num_points = FLAGS_synthetic_points;
    scene.outlier_fraction = FLAGS_synthetic_outliers;
    scene.pixel_noise = FLAGS_synthetic_noise;
    scene.seed = static_cast<unsigned>(FLAGS_seed);
    initial = ceres_asker::bal::MakeSyntheticScene(scene, nullptr);
    name = "synthetic";
  } else if (!FLAGS_input.empty()) {
    std::string error;
    if (!BalProblem::Load(FLAGS_input, &initial, &error)) return Fail(error);
    name = FLAGS_input;
  } else {
    return Fail("give --input=FILE, --synthetic or --synthetic_scene=city");
  }
  std::printf("%s: %d cameras, %d points, %d observations; camera model %s, "
              "loss %s, tau %g px, %d threads\n",
              name.c_str(), initial.num_cameras(), initial.num_points(),
              initial.num_observations(), FLAGS_camera_model.c_str(),
              FLAGS_loss.c_str(), FLAGS_tau, FLAGS_num_threads);
  if (FLAGS_print_statistics) {
    std::printf("%s\n", ceres_asker::bal::ComputeBalStatistics(initial).ToString().c_str());
  }
  if (!FLAGS_initial_ply.empty()) {
    std::string error;
    if (!initial.WritePly(FLAGS_initial_ply, &error)) return Fail(error);
  }
  if (!FLAGS_write_bal.empty()) {
    std::string error;
    const auto start = std::chrono::steady_clock::now();
    if (!initial.WriteBal(FLAGS_write_bal, &error)) return Fail(error);
    std::printf("wrote %s in %.2f s\n", FLAGS_write_bal.c_str(), SecondsSince(start));
    if (!run_methods) return 0;
  }

  std::vector<std::string> lines;
  for (const std::string& m : methods) {
    run.method = m;
    BalProblem bal = initial;
    ceres_asker::bal::BaRunResult result;
    std::string error;
    if (!ceres_asker::bal::RunBundleAdjustment(run, &bal, &result, &error)) {
      return Fail(error);
    }
    std::printf("%s", result.summary.FullReport().c_str());
    const int iterations = result.summary.iterations.empty()
                               ? 0
                               : static_cast<int>(result.summary.iterations.size()) - 1;
    char line[512];
    std::snprintf(line, sizeof(line),
                  "%-16s initial cost %12.3f  final cost %12.3f  inliers "
                  "(<=0.577 tau) %6.2f%% -> %6.2f%%  (<=tau) %6.2f%% -> %6.2f%%  "
                  "%3d iterations  %7.2f s",
                  m.c_str(), result.initial_cost, result.final_cost,
                  100 * result.initial_inliers_convex, 100 * result.final_inliers_convex,
                  100 * result.initial_inliers, 100 * result.final_inliers,
                  iterations, result.seconds);
    std::printf("%s\n", line);
    lines.push_back(line);
    if (!FLAGS_csv.empty()) {
      const std::string path =
          methods.size() == 1 ? FLAGS_csv : FLAGS_csv + "." + m + ".csv";
      if (!ceres_asker::bal::WriteTraceCsv(path, result.summary, &error)) return Fail(error);
    }
    if (!FLAGS_summary_csv.empty()) {
      std::string instance = FLAGS_instance;
      if (instance.empty()) {
        instance = name.substr(name.find_last_of('/') + 1);
      }
      if (!ceres_asker::bal::AppendSummaryCsv(FLAGS_summary_csv, instance, m,
                                              FLAGS_num_threads, result, &error)) {
        return Fail(error);
      }
    }
    if (!FLAGS_final_ply.empty()) {
      const std::string path =
          methods.size() == 1 ? FLAGS_final_ply : FLAGS_final_ply + "." + m + ".ply";
      if (!bal.WritePly(path, &error)) return Fail(error);
    }
  }
  if (lines.size() > 1) {
    std::printf("\nSide by side (%s, %d threads):\n", name.c_str(), FLAGS_num_threads);
    for (const std::string& l : lines) std::printf("%s\n", l.c_str());
  }
  return 0;
}
