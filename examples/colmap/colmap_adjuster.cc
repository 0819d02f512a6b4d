// Robust bundle adjustment of a COLMAP sparse model, in COLMAP's own format,
// with ASKER (the default) or any method of ceres_asker, or plain Ceres as
// COLMAP runs it. Flags follow `colmap bundle_adjuster`'s names.
//
//   colmap_adjuster --input_path=sparse/0 --output_path=sparse/0_asker
//   colmap_adjuster --input_path=sparse/0 --output_path=out --method=ceres_trivial
//   colmap_adjuster --input_path=sparse/0 --output_path=out --filter_outliers
//
// For benchmarks, --inject_outliers corrupts the input first (and
// --corrupted_path saves the corrupted model with the injected outliers'
// labels, e.g. to run `colmap bundle_adjuster` on the very same input).
//
// Writes the adjusted model (same format as the input unless --output_type),
// DIR/inlier_report.csv (one row per observation: residual, weight, inlier
// flag) and prints one line per iteration and the method's FullReport().
// The output never overwrites the input or an existing model unless
// --overwrite is given.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include "ceres_asker/options.h"
#include "examples/colmap/adjuster.h"
#include "examples/colmap/corruption.h"
#include "examples/colmap/model_io.h"
#include "gflags/gflags.h"
#include "glog/logging.h"

DEFINE_string(input_path, "", "Folder of the COLMAP model to adjust.");
DEFINE_string(input_type, "auto", "auto (bin if present, else txt), txt or bin.");
DEFINE_string(output_path, "", "Folder for the adjusted model (created if missing).");
DEFINE_string(output_type, "", "txt or bin (default: the input's).");
DEFINE_bool(overwrite, false, "Allow writing over an existing model, the input's included.");
DEFINE_bool(refine_focal_length, true, "Refine focal lengths (COLMAP's default).");
DEFINE_bool(refine_principal_point, false, "Refine principal points (COLMAP's default: no).");
DEFINE_bool(refine_extra_params, true, "Refine distortion parameters (COLMAP's default).");
DEFINE_bool(refine_extrinsics, true, "Refine the image poses.");
DEFINE_int32(max_num_iterations, 100, "Outer iterations (ASKER) or Ceres iterations.");
DEFINE_string(method, "asker",
              "asker, irls, gnc, moo, ceres (ceres::Solve with the smooth truncated kernel), "
              "ceres_trivial (COLMAP bundle_adjuster's default loss) or ceres_soft_l1.");
DEFINE_double(tau, 8.0,
              "Threshold of the smooth truncated kernel, pixels. 8: its convex part (tau/sqrt(3) "
              "= 4.6 px) holds every observation COLMAP's 4 px filter kept.");
DEFINE_double(soft_l1_scale, 1.0, "ceres_soft_l1: scale of SoftLOneLoss (COLMAP's default 1).");
DEFINE_double(initial_scale, -1.0,
              "ASKER's initial kernel scale s0 (-1: the library's default, 5).");
DEFINE_double(initial_weight_floor, -1.0,
              "ASKER's Options::initial_weight_floor (< 0: the library's default).");
DEFINE_bool(final_phase_from_best, ceres_asker::Options().final_phase_from_best_iterate,
            "ASKER's Options::final_phase_from_best_iterate (default: the library's).");
DEFINE_int32(num_threads, 1, "Threads for evaluation and linear algebra.");
DEFINE_string(linear_solver, "sparse_schur",
              "Ceres linear solver of every method's steps (sparse_schur, dense_schur, "
              "iterative_schur, sparse_normal_cholesky, cgnr, ...); Schur solvers eliminate "
              "the points first.");
DEFINE_string(preconditioner, "schur_jacobi",
              "Ceres preconditioner for iterative_schur (identity, jacobi, schur_jacobi, "
              "cluster_jacobi, cluster_tridiagonal) or cgnr (identity, jacobi).");
DEFINE_bool(progress, true, "Print one line per iteration.");
DEFINE_string(inlier_report, "",
              "Per-observation CSV (default: OUTPUT_PATH/inlier_report.csv; 'none' to skip).");
DEFINE_bool(filter_outliers, false,
            "Remove the observations that end with zero weight (residual >= tau), and the "
            "points left with fewer than two, from the written model.");
DEFINE_double(inject_outliers, 0.0, "Benchmark: make this fraction of observations outliers.");
DEFINE_double(outlier_magnitude, 300.0, "Benchmark: outlier offsets in [-this, this]^2 px.");
DEFINE_double(min_outlier_offset, 20.0, "Benchmark: shortest outlier offset, px.");
DEFINE_double(perturb_rotation, 0.0, "Benchmark: rotation noise per axis, radians.");
DEFINE_double(perturb_translation, 0.0, "Benchmark: translation noise, fraction of the scene.");
DEFINE_double(perturb_points, 0.0, "Benchmark: point noise, fraction of the scene.");
DEFINE_int32(seed, 42, "Benchmark: random seed of the corruption.");
DEFINE_string(corrupted_path, "",
              "Benchmark: write the corrupted model here, with injected_outliers.csv.");
DEFINE_string(oracle_path, "",
              "Benchmark: write the corrupted model without its injected outliers here (what "
              "an estimator that knew them would adjust).");
DEFINE_bool(corrupt_only, false, "Benchmark: stop after writing --corrupted_path.");

namespace {

using namespace ceres_asker::colmap;  // NOLINT: a tool's main file

int Fail(const std::string& message) {
  std::fprintf(stderr, "colmap_adjuster: %s\n", message.c_str());
  return 1;
}

bool SamePath(const std::string& a, const std::string& b) {
  std::error_code ec;
  return std::filesystem::exists(a, ec) && std::filesystem::exists(b, ec) &&
         std::filesystem::equivalent(a, b, ec);
}

// One row per observation of the model, in IndexModel order.
bool WriteObservationCsv(const std::string& path, const Model& model, const std::string& header,
                         const std::vector<std::string>& rows, std::string* error) {
  ModelIndex index;
  if (!IndexModel(model, &index, error)) return false;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "w"),
                                                      &std::fclose);
  if (file == nullptr) {
    *error = "cannot open '" + path + "' for writing";
    return false;
  }
  std::fprintf(file.get(), "image_id,point2D_idx,point3D_id,%s\n", header.c_str());
  for (size_t k = 0; k < index.observations.size(); ++k) {
    const Observation& o = index.observations[k];
    std::fprintf(file.get(), "%u,%d,%llu,%s\n", model.images[o.image_index].image_id,
                 o.point2D_index,
                 static_cast<unsigned long long>(model.points[o.point_index].point3D_id),
                 rows[k].c_str());
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  gflags::SetUsageMessage("Robust bundle adjustment of a COLMAP model (ASKER and baselines).");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  google::InitGoogleLogging(argv[0]);

  if (FLAGS_input_path.empty()) return Fail("give --input_path=DIR");
  if (FLAGS_output_path.empty() && !FLAGS_corrupt_only) return Fail("give --output_path=DIR");
  AdjusterOptions options;
  options.method = FLAGS_method;
  options.tau = FLAGS_tau;
  options.soft_l1_scale = FLAGS_soft_l1_scale;
  options.max_num_iterations = FLAGS_max_num_iterations;
  options.num_threads = FLAGS_num_threads;
  if (!ceres::StringToLinearSolverType(FLAGS_linear_solver, &options.linear_solver)) {
    return Fail("--linear_solver: unknown Ceres linear solver '" + FLAGS_linear_solver + "'");
  }
  if (!ceres::StringToPreconditionerType(FLAGS_preconditioner, &options.preconditioner)) {
    return Fail("--preconditioner: unknown Ceres preconditioner '" + FLAGS_preconditioner + "'");
  }
  options.initial_scale = FLAGS_initial_scale;
  options.initial_weight_floor = FLAGS_initial_weight_floor;
  options.final_phase_from_best = FLAGS_final_phase_from_best;
  options.progress = FLAGS_progress;
  options.problem.refine_focal_length = FLAGS_refine_focal_length;
  options.problem.refine_principal_point = FLAGS_refine_principal_point;
  options.problem.refine_extra_params = FLAGS_refine_extra_params;
  options.problem.refine_extrinsics = FLAGS_refine_extrinsics;
  std::string error;
  if (!ValidateAdjusterOptions(options, &error)) return Fail("--" + error);
  CorruptionOptions corruption;
  corruption.outlier_fraction = FLAGS_inject_outliers;
  corruption.outlier_magnitude = FLAGS_outlier_magnitude;
  corruption.min_outlier_offset = FLAGS_min_outlier_offset;
  corruption.rotation_perturbation = FLAGS_perturb_rotation;
  corruption.translation_perturbation = FLAGS_perturb_translation;
  corruption.point_perturbation = FLAGS_perturb_points;
  corruption.seed = static_cast<unsigned>(FLAGS_seed);
  if (!ValidateCorruptionOptions(corruption, &error)) return Fail(error);

  ModelFormat input_format;
  if (FLAGS_input_type == "auto") {
    if (!DetectModelFormat(FLAGS_input_path, &input_format, &error)) return Fail(error);
  } else if (!StringToModelFormat(FLAGS_input_type, &input_format)) {
    return Fail("unknown --input_type '" + FLAGS_input_type + "' (auto, txt or bin)");
  }
  ModelFormat output_format = input_format;
  if (!FLAGS_output_type.empty() && !StringToModelFormat(FLAGS_output_type, &output_format)) {
    return Fail("unknown --output_type '" + FLAGS_output_type + "' (txt or bin)");
  }
  if (!FLAGS_overwrite && !FLAGS_output_path.empty() &&
      SamePath(FLAGS_input_path, FLAGS_output_path)) {
    return Fail("--output_path is the input folder; give --overwrite to replace the input");
  }

  Model model;
  if (!ReadModel(FLAGS_input_path, input_format, &model, &error)) return Fail(error);
  ModelIndex index;
  IndexModel(model, &index, &error);
  std::printf("%s (%s): %zu cameras, %zu images, %zu points, %zu observations\n",
              FLAGS_input_path.c_str(), ModelFormatToString(input_format), model.cameras.size(),
              model.images.size(), model.points.size(), index.observations.size());

  const bool corrupt = FLAGS_inject_outliers > 0.0 || FLAGS_perturb_rotation > 0.0 ||
                       FLAGS_perturb_translation > 0.0 || FLAGS_perturb_points > 0.0;
  if (corrupt) {
    std::vector<bool> is_outlier;
    if (!CorruptModel(corruption, &model, &is_outlier, &error)) return Fail(error);
    size_t n = 0;
    for (bool b : is_outlier) n += b;
    std::printf("injected %zu gross outliers (%.1f %%), seed %d\n", n,
                100.0 * n / std::max<size_t>(1, is_outlier.size()), FLAGS_seed);
    if (!FLAGS_corrupted_path.empty()) {
      if (!WriteModel(model, FLAGS_corrupted_path, output_format, FLAGS_overwrite, &error)) {
        return Fail(error);
      }
      std::vector<std::string> rows;
      for (bool b : is_outlier) rows.push_back(b ? "1" : "0");
      if (!WriteObservationCsv(FLAGS_corrupted_path + "/injected_outliers.csv", model,
                               "is_outlier", rows, &error)) {
        return Fail(error);
      }
      std::printf("corrupted model written to %s\n", FLAGS_corrupted_path.c_str());
    }
    if (!FLAGS_oracle_path.empty()) {
      Model oracle = model;
      int points_removed = 0;
      FilterObservations(is_outlier, &oracle, &points_removed);
      if (!WriteModel(oracle, FLAGS_oracle_path, output_format, FLAGS_overwrite, &error)) {
        return Fail(error);
      }
    }
  } else if (FLAGS_corrupt_only || !FLAGS_corrupted_path.empty() || !FLAGS_oracle_path.empty()) {
    return Fail("--corrupted_path and --corrupt_only need --inject_outliers or --perturb_*");
  }
  if (FLAGS_corrupt_only) return 0;

  AdjusterResult result;
  if (!RunAdjustment(options, &model, &result, &error)) return Fail(error);
  std::printf("%s", result.report.c_str());
  size_t flagged = 0;
  for (bool b : result.is_flagged) flagged += b;
  std::printf("method %s: initial cost %.10g, final cost %.10g, %d iterations, solve_seconds=%.3f, "
              "%zu of %zu observations flagged (residual >= %g px)\n%s\n",
              options.method.c_str(), result.initial_cost, result.final_cost,
              result.num_iterations, result.seconds, flagged, result.is_flagged.size(),
              options.tau, result.termination.c_str());

  const std::string report = FLAGS_inlier_report.empty()
                                 ? FLAGS_output_path + "/inlier_report.csv"
                                 : FLAGS_inlier_report;
  if (report != "none") {
    std::error_code ec;
    std::filesystem::create_directories(FLAGS_output_path, ec);
    std::vector<std::string> rows;
    for (size_t k = 0; k < result.residual_norms.size(); ++k) {
      char row[96];
      std::snprintf(row, sizeof(row), "%.6g,%.6g,%d", result.residual_norms[k],
                    result.weights[k], result.is_flagged[k] ? 0 : 1);
      rows.push_back(row);
    }
    if (!WriteObservationCsv(report, model, "residual_px,weight,inlier", rows, &error)) {
      return Fail(error);
    }
  }
  if (FLAGS_filter_outliers) {
    int points_removed = 0;
    const int removed = FilterObservations(result.is_flagged, &model, &points_removed);
    std::printf("filter_outliers: removed %d observations and %d points\n", removed,
                points_removed);
  }
  if (!WriteModel(model, FLAGS_output_path, output_format, FLAGS_overwrite, &error)) {
    return Fail(error);
  }
  std::printf("adjusted model written to %s (%s)\n", FLAGS_output_path.c_str(),
              ModelFormatToString(output_format));
  return 0;
}
