// COLMAP sparse models with NumPy arrays: read_colmap and write_colmap over
// the example library examples/colmap (its text and binary readers and
// writers, which refuse malformed input with the file and line or byte).
//
// A model travels as three dicts (cameras, images, points) of arrays, the
// variable-length parts (an image's 2-d points, a point's track) flattened
// with offsets: image i's 2-d points are rows offsets[i]:offsets[i + 1].
// Every field COLMAP writes is kept, so read → write gives the same files.
//
// colmap_bundle_adjust runs colmap::RunAdjustment (what colmap_adjuster
// runs) on the model the arrays describe, with the interrupt check among its
// callbacks, and returns the adjusted model in the same arrays.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "examples/colmap/adjuster.h"
#include "examples/colmap/camera_models.h"
#include "examples/colmap/corruption.h"
#include "examples/colmap/model.h"
#include "examples/colmap/model_io.h"
#include "examples/colmap/synthetic_model.h"
#include "interrupt.h"
#include "results.h"

namespace ceres_asker_python {
namespace {

namespace colmap = ceres_asker::colmap;
template <typename T>
using Array = py::array_t<T, py::array::c_style | py::array::forcecast>;

template <typename T>
py::array_t<T> Matrix(const std::vector<T>& v, py::ssize_t columns) {
  py::array_t<T> a({static_cast<py::ssize_t>(v.size()) / columns, columns});
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

py::dict ModelDict(const colmap::Model& model) {
  py::dict cameras;
  {
    std::vector<uint32_t> id;
    std::vector<uint64_t> width, height;
    py::list names, params;
    for (const colmap::Camera& c : model.cameras) {
      id.push_back(c.camera_id);
      width.push_back(c.width);
      height.push_back(c.height);
      names.append(colmap::CameraModelName(c.model));
      params.append(Copy(c.params));
    }
    cameras["camera_id"] = Copy(id);
    cameras["model"] = names;
    cameras["width"] = Copy(width);
    cameras["height"] = Copy(height);
    cameras["params"] = params;
  }
  py::dict images;
  {
    std::vector<uint32_t> id, camera_id;
    std::vector<double> q, t, xy;
    std::vector<uint64_t> point3D_id;
    std::vector<int64_t> offsets{0};
    py::list names;
    for (const colmap::Image& im : model.images) {
      id.push_back(im.image_id);
      camera_id.push_back(im.camera_id);
      q.insert(q.end(), im.qvec, im.qvec + 4);
      t.insert(t.end(), im.tvec, im.tvec + 3);
      names.append(py::str(im.name));
      for (const colmap::Point2D& p : im.points2D) {
        xy.push_back(p.x);
        xy.push_back(p.y);
        point3D_id.push_back(p.point3D_id);
      }
      offsets.push_back(static_cast<int64_t>(point3D_id.size()));
    }
    images["image_id"] = Copy(id);
    images["qvec"] = Matrix(q, 4);
    images["tvec"] = Matrix(t, 3);
    images["camera_id"] = Copy(camera_id);
    images["name"] = names;
    images["points2D_offsets"] = Copy(offsets);
    images["points2D_xy"] = Matrix(xy, 2);
    images["points2D_point3D_id"] = Copy(point3D_id);
  }
  py::dict points;
  {
    std::vector<uint64_t> id;
    std::vector<double> xyz, error;
    std::vector<uint8_t> rgb;
    std::vector<uint32_t> image_id, point2D_idx;
    std::vector<int64_t> offsets{0};
    for (const colmap::Point3D& p : model.points) {
      id.push_back(p.point3D_id);
      xyz.insert(xyz.end(), p.xyz, p.xyz + 3);
      rgb.insert(rgb.end(), p.rgb, p.rgb + 3);
      error.push_back(p.error);
      for (const colmap::TrackElement& e : p.track) {
        image_id.push_back(e.image_id);
        point2D_idx.push_back(e.point2D_idx);
      }
      offsets.push_back(static_cast<int64_t>(image_id.size()));
    }
    points["point3D_id"] = Copy(id);
    points["xyz"] = Matrix(xyz, 3);
    points["rgb"] = Matrix(rgb, 3);
    points["error"] = Copy(error);
    points["track_offsets"] = Copy(offsets);
    points["track_image_id"] = Copy(image_id);
    points["track_point2D_idx"] = Copy(point2D_idx);
  }
  py::dict out;
  out["cameras"] = cameras;
  out["images"] = images;
  out["points"] = points;
  return out;
}

template <typename T>
Array<T> Get(const py::dict& d, const char* group, const char* key,
             int ndim, py::ssize_t rows, py::ssize_t columns = -1) {
  Array<T> a = py::cast<Array<T>>(d[key]);
  const bool ok = a.ndim() == ndim && (rows < 0 || a.shape(0) == rows) &&
                  (ndim == 1 || a.shape(1) == columns);
  if (!ok) {
    ThrowValueError(std::string("model.") + group + "." + key +
                    ": wrong shape (expected " +
                    (rows < 0 ? std::string("k") : std::to_string(rows)) +
                    (ndim == 2 ? " x " + std::to_string(columns) : "") + ")");
  }
  return a;
}

// Offsets 0 = o[0] <= o[1] <= ... <= o[n] = total.
void CheckOffsets(const Array<int64_t>& o, py::ssize_t total, const char* what) {
  bool ok = o.data()[0] == 0 && o.data()[o.size() - 1] == total;
  for (py::ssize_t i = 1; ok && i < o.size(); ++i) ok = o.data()[i] >= o.data()[i - 1];
  if (!ok) {
    ThrowValueError(std::string("model.") + what +
                    ": offsets must rise from 0 to the number of rows");
  }
}

colmap::Model ModelFromDict(const py::dict& d) {
  colmap::Model model;
  const py::dict cameras = d["cameras"], images = d["images"], points = d["points"];
  {
    const auto id = Get<uint32_t>(cameras, "cameras", "camera_id", 1, -1);
    const py::ssize_t n = id.size();
    const auto width = Get<uint64_t>(cameras, "cameras", "width", 1, n);
    const auto height = Get<uint64_t>(cameras, "cameras", "height", 1, n);
    const auto names = py::cast<std::vector<std::string>>(cameras["model"]);
    const py::list params = cameras["params"];
    if (static_cast<py::ssize_t>(names.size()) != n ||
        static_cast<py::ssize_t>(params.size()) != n) {
      ThrowValueError("model.cameras: model and params need one entry per camera");
    }
    for (py::ssize_t i = 0; i < n; ++i) {
      colmap::Camera c;
      c.camera_id = id.data()[i];
      if (!colmap::CameraModelFromName(names[i], &c.model)) {
        ThrowValueError("model.cameras.model[" + std::to_string(i) + "] = '" +
                        names[i] + "': not a supported COLMAP camera model");
      }
      c.width = width.data()[i];
      c.height = height.data()[i];
      const auto p = py::cast<Array<double>>(params[i]);
      c.params.assign(p.data(), p.data() + p.size());
      model.cameras.push_back(std::move(c));
    }
  }
  {
    const auto id = Get<uint32_t>(images, "images", "image_id", 1, -1);
    const py::ssize_t n = id.size();
    const auto q = Get<double>(images, "images", "qvec", 2, n, 4);
    const auto t = Get<double>(images, "images", "tvec", 2, n, 3);
    const auto camera_id = Get<uint32_t>(images, "images", "camera_id", 1, n);
    const auto names = py::cast<std::vector<std::string>>(images["name"]);
    const auto offsets = Get<int64_t>(images, "images", "points2D_offsets", 1, n + 1);
    const auto point3D_id = Get<uint64_t>(images, "images", "points2D_point3D_id", 1, -1);
    const auto xy = Get<double>(images, "images", "points2D_xy", 2, point3D_id.size(), 2);
    CheckOffsets(offsets, point3D_id.size(), "images.points2D_offsets");
    if (static_cast<py::ssize_t>(names.size()) != n) {
      ThrowValueError("model.images.name needs one entry per image");
    }
    for (py::ssize_t i = 0; i < n; ++i) {
      colmap::Image im;
      im.image_id = id.data()[i];
      std::copy(q.data() + 4 * i, q.data() + 4 * i + 4, im.qvec);
      std::copy(t.data() + 3 * i, t.data() + 3 * i + 3, im.tvec);
      im.camera_id = camera_id.data()[i];
      im.name = names[i];
      for (int64_t k = offsets.data()[i]; k < offsets.data()[i + 1]; ++k) {
        colmap::Point2D p;
        p.x = xy.data()[2 * k];
        p.y = xy.data()[2 * k + 1];
        p.point3D_id = point3D_id.data()[k];
        im.points2D.push_back(p);
      }
      model.images.push_back(std::move(im));
    }
  }
  {
    const auto id = Get<uint64_t>(points, "points", "point3D_id", 1, -1);
    const py::ssize_t n = id.size();
    const auto xyz = Get<double>(points, "points", "xyz", 2, n, 3);
    const auto rgb = Get<uint8_t>(points, "points", "rgb", 2, n, 3);
    const auto error = Get<double>(points, "points", "error", 1, n);
    const auto offsets = Get<int64_t>(points, "points", "track_offsets", 1, n + 1);
    const auto image_id = Get<uint32_t>(points, "points", "track_image_id", 1, -1);
    const auto idx = Get<uint32_t>(points, "points", "track_point2D_idx", 1, image_id.size());
    CheckOffsets(offsets, image_id.size(), "points.track_offsets");
    for (py::ssize_t i = 0; i < n; ++i) {
      colmap::Point3D p;
      p.point3D_id = id.data()[i];
      std::copy(xyz.data() + 3 * i, xyz.data() + 3 * i + 3, p.xyz);
      std::copy(rgb.data() + 3 * i, rgb.data() + 3 * i + 3, p.rgb);
      p.error = error.data()[i];
      for (int64_t k = offsets.data()[i]; k < offsets.data()[i + 1]; ++k) {
        p.track.push_back({image_id.data()[k], idx.data()[k]});
      }
      model.points.push_back(std::move(p));
    }
  }
  return model;
}

py::dict ReadColmap(const std::string& dir, const std::string& format_name) {
  colmap::Model model;
  std::string error;
  bool ok;
  colmap::ModelFormat format{};
  if (!format_name.empty() && !colmap::StringToModelFormat(format_name, &format)) {
    ThrowValueError("`format` must be 'txt' or 'bin'; got '" + format_name + "'");
  }
  {
    py::gil_scoped_release release;
    ok = (!format_name.empty() || colmap::DetectModelFormat(dir, &format, &error)) &&
         colmap::ReadModel(dir, format, &model, &error);
  }
  if (!ok) ThrowValueError(error);
  py::dict out = ModelDict(model);
  out["format"] = colmap::ModelFormatToString(format);
  return out;
}

void WriteColmap(const std::string& dir, const py::dict& model_dict,
                 const std::string& format_name, bool overwrite) {
  colmap::ModelFormat format;
  if (!colmap::StringToModelFormat(format_name, &format)) {
    ThrowValueError("`format` must be 'txt' or 'bin'; got '" + format_name + "'");
  }
  const colmap::Model model = ModelFromDict(model_dict);
  std::string error;
  bool ok;
  {
    py::gil_scoped_release release;
    ok = colmap::WriteModel(model, dir, format, overwrite, &error);
  }
  if (!ok) ThrowValueError(error);
}

// For the tests: the generated model, written by the C++ writer.
void WriteSyntheticModel(const std::string& dir, const std::string& format_name,
                         int num_points, unsigned seed) {
  colmap::SyntheticModelOptions o;
  o.num_points = num_points;
  o.seed = seed;
  colmap::ModelFormat format;
  if (!colmap::StringToModelFormat(format_name, &format)) {
    ThrowValueError("`format` must be 'txt' or 'bin'");
  }
  std::string error;
  if (!colmap::WriteModel(colmap::MakeSyntheticModel(o), dir, format, false, &error)) {
    ThrowValueError(error);
  }
}

// The generated model (synthetic_model.h) as arrays.
py::dict SyntheticModel(int num_points, double pixel_noise, unsigned seed) {
  if (num_points < 1 || !(pixel_noise >= 0.0)) {
    ThrowValueError("synthetic_colmap_model: need num_points >= 1 and pixel_noise >= 0");
  }
  colmap::SyntheticModelOptions o;
  o.num_points = num_points;
  o.pixel_noise = pixel_noise;
  o.seed = seed;
  return ModelDict(colmap::MakeSyntheticModel(o));
}

// For the tests: the two folders hold the same model, field for field
// (colmap::operator==), as the C++ readers see them.
bool ModelsEqual(const std::string& a, const std::string& b) {
  colmap::Model ma, mb;
  std::string error;
  if (!colmap::ReadModel(a, &ma, &error) || !colmap::ReadModel(b, &mb, &error)) {
    ThrowValueError(error);
  }
  return ma == mb;
}

// colmap::RunAdjustment with the interrupt check among its callbacks.
bool RunInterruptible(const colmap::AdjusterOptions& options, colmap::Model* model,
                      InterruptCheck* check, colmap::AdjusterResult* result,
                      std::string* error) {
  colmap::AdjusterOptions with_check = options;
  with_check.callbacks.push_back(check);
  with_check.ceres_callbacks.push_back(check);
  return colmap::RunAdjustment(with_check, model, result, error);
}

// reference = true runs colmap::RunAdjustment itself (no interrupt check):
// what the tests compare against. Every option is checked by
// ValidateAdjusterOptions, whose message the ValueError carries.
py::dict BundleAdjust(const py::dict& model_dict, const std::string& method, double tau,
                      double soft_l1_scale, int max_iterations, double initial_scale,
                      int num_threads, bool refine_focal_length,
                      bool refine_principal_point, bool refine_extra_params,
                      bool refine_extrinsics, bool fix_gauge, bool progress,
                      bool reference, bool filter_outliers, py::object callback,
                      const std::string& linear_solver,
                      const std::string& preconditioner) {
  colmap::AdjusterOptions options;
  options.method = method;
  options.tau = tau;
  options.soft_l1_scale = soft_l1_scale;
  options.max_num_iterations = max_iterations;
  options.initial_scale = initial_scale;
  options.num_threads = num_threads;
  options.linear_solver =
      LinearSolverTypeFromName(linear_solver, "'SPARSE_SCHUR', 'ITERATIVE_SCHUR'");
  options.preconditioner = PreconditionerTypeFromName(preconditioner, "'SCHUR_JACOBI', 'JACOBI'");
  options.progress = progress;
  options.problem.refine_focal_length = refine_focal_length;
  options.problem.refine_principal_point = refine_principal_point;
  options.problem.refine_extra_params = refine_extra_params;
  options.problem.refine_extrinsics = refine_extrinsics;
  options.problem.fix_gauge = fix_gauge;
  std::string error;
  if (!colmap::ValidateAdjusterOptions(options, &error)) ThrowValueError(error);
  colmap::Model model = ModelFromDict(model_dict);

  InterruptCheck check(std::move(callback));
  colmap::AdjusterResult result;
  bool ok;
  {
    py::gil_scoped_release release;
    ok = reference ? colmap::RunAdjustment(options, &model, &result, &error)
                   : RunInterruptible(options, &model, &check, &result, &error);
  }
  if (check.raised() && !check.interrupted()) check.Rethrow();
  if (!ok) ThrowValueError(error);

  // Which observation each per-observation entry is (IndexModel order, as
  // colmap_adjuster's inlier_report.csv lists them).
  colmap::ModelIndex index;
  if (!colmap::IndexModel(model, &index, &error)) ThrowValueError(error);
  std::vector<uint32_t> image_id, point2D_idx;
  std::vector<uint64_t> point3D_id;
  for (const colmap::Observation& o : index.observations) {
    image_id.push_back(model.images[o.image_index].image_id);
    point2D_idx.push_back(static_cast<uint32_t>(o.point2D_index));
    point3D_id.push_back(model.points[o.point_index].point3D_id);
  }
  // colmap_adjuster --filter_outliers: the per-observation arrays above
  // stay those of the adjusted model before the removal.
  int num_observations_removed = 0, num_points_removed = 0;
  if (filter_outliers) {
    num_observations_removed =
        colmap::FilterObservations(result.is_flagged, &model, &num_points_removed);
  }
  py::dict out = ModelDict(model);
  out["num_observations_removed"] = num_observations_removed;
  out["num_points_removed"] = num_points_removed;
  out["residual_norms"] = Copy(result.residual_norms);
  out["weights"] = Copy(result.weights);
  out["outliers"] = CopyBools(result.is_flagged);
  out["observation_image_id"] = Copy(image_id);
  out["observation_point2D_idx"] = Copy(point2D_idx);
  out["observation_point3D_id"] = Copy(point3D_id);
  out["cost"] = result.final_cost;
  out["initial_cost"] = result.initial_cost;
  out["num_iterations"] = result.num_iterations;
  out["termination"] = result.termination;
  out["time"] = result.seconds;
  out["summary"] = colmap::IsPlainCeresMethod(method) ? SummaryDict(result.ceres_summary)
                                                      : SummaryDict(result.summary);
  out["interrupted"] = check.interrupted();
  out["stopped_by_callback"] = check.stopped_by_callback();
  return out;
}

// The benchmark's corruption (examples/colmap/corruption.h) of a model:
// returns the corrupted model and the injected-outlier mask, per
// observation in IndexModel order.
py::tuple Corrupt(const py::dict& model_dict, double outlier_fraction,
                  double outlier_magnitude, double min_outlier_offset,
                  double rotation_perturbation, double translation_perturbation,
                  double point_perturbation, unsigned seed) {
  colmap::CorruptionOptions o;
  o.outlier_fraction = outlier_fraction;
  o.outlier_magnitude = outlier_magnitude;
  o.min_outlier_offset = min_outlier_offset;
  o.rotation_perturbation = rotation_perturbation;
  o.translation_perturbation = translation_perturbation;
  o.point_perturbation = point_perturbation;
  o.seed = seed;
  std::string error;
  if (!colmap::ValidateCorruptionOptions(o, &error)) ThrowValueError(error);
  colmap::Model model = ModelFromDict(model_dict);
  std::vector<bool> is_outlier;
  if (!colmap::CorruptModel(o, &model, &is_outlier, &error)) ThrowValueError(error);
  return py::make_tuple(ModelDict(model), CopyBools(is_outlier));
}

}  // namespace

void RegisterColmap(py::module_& m) {
  m.def("read_colmap", &ReadColmap, py::arg("dir"), py::arg("format"));
  m.def("write_colmap", &WriteColmap, py::arg("dir"), py::arg("model"),
        py::arg("format"), py::arg("overwrite"));
  m.def("write_synthetic_colmap_model", &WriteSyntheticModel, py::arg("dir"),
        py::arg("format"), py::arg("num_points"), py::arg("seed"));
  m.def("colmap_models_equal", &ModelsEqual, py::arg("a"), py::arg("b"));
  m.def("synthetic_colmap_model", &SyntheticModel, py::arg("num_points"),
        py::arg("pixel_noise"), py::arg("seed"));
  m.def("colmap_bundle_adjust", &BundleAdjust, py::arg("model"), py::arg("method"),
        py::arg("tau"), py::arg("soft_l1_scale"), py::arg("max_iterations"),
        py::arg("initial_scale"), py::arg("num_threads"), py::arg("refine_focal_length"),
        py::arg("refine_principal_point"), py::arg("refine_extra_params"),
        py::arg("refine_extrinsics"), py::arg("fix_gauge"), py::arg("progress"),
        py::arg("reference"), py::arg("filter_outliers") = false,
        py::arg("callback") = py::none(), py::arg("linear_solver") = "SPARSE_SCHUR",
        py::arg("preconditioner") = "SCHUR_JACOBI");
  m.def("corrupt_colmap_model", &Corrupt, py::arg("model"), py::arg("outlier_fraction"),
        py::arg("outlier_magnitude"), py::arg("min_outlier_offset"),
        py::arg("rotation_perturbation"), py::arg("translation_perturbation"),
        py::arg("point_perturbation"), py::arg("seed"));
}

}  // namespace ceres_asker_python
