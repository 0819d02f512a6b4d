// Time of the example readers, writers and generators on large inputs: the
// measurements the tests only check for correctness (the machines that run
// the tests are shared and noisy, so no test asserts a time).
//
//   io_benchmark [google benchmark flags, e.g. --benchmark_repetitions=5]
//
// - ColmapWrite / ColmapRead: a generated COLMAP model of about 100 000
//   observations (9 000 points), text and binary (the COLMAP issue's target:
//   1 s each; tests/colmap_model_io_test.cc checks the round trip).
// - SyntheticScene: a generated BAL scene of more than a million
//   observations (50 cameras, 34 000 points; tests/synthetic_scene_test.cc
//   checks its size).
// - BalHugeHeader: a BAL file whose header claims 2 000 000 000
//   observations and holds one, text and bzip2 (tests/bal_problem_test.cc
//   checks the error and the memory; this says it fails fast).
//
// Files go to a fresh folder under $TMPDIR (or /tmp), removed at the end.
#include <bzlib.h>
#include <stdlib.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "benchmark/benchmark.h"
#include "examples/bal/bal_problem.h"
#include "examples/bal/synthetic_scene.h"
#include "examples/colmap/model_io.h"
#include "examples/colmap/synthetic_model.h"

namespace {

using ceres_asker::bal::BalProblem;
namespace colmap = ceres_asker::colmap;

// The process's scratch folder, created on first use.
const std::string& ScratchDir() {
  static const std::string dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp != nullptr ? tmp : "/tmp") + "/io_benchmark.XXXXXX";
    if (::mkdtemp(pattern.data()) == nullptr) {
      std::fprintf(stderr, "io_benchmark: cannot create %s\n", pattern.c_str());
      std::exit(1);
    }
    return pattern;
  }();
  return dir;
}

const colmap::Model& LargeModel() {
  static const colmap::Model model = [] {
    colmap::SyntheticModelOptions options;
    options.num_points = 9000;
    return colmap::MakeSyntheticModel(options);
  }();
  return model;
}

colmap::ModelFormat FormatOf(const benchmark::State& state) {
  return state.range(0) == 0 ? colmap::ModelFormat::kText : colmap::ModelFormat::kBinary;
}

void ColmapWrite(benchmark::State& state) {
  const colmap::ModelFormat format = FormatOf(state);
  const std::string dir = ScratchDir() + "/write_" + colmap::ModelFormatToString(format);
  std::filesystem::create_directories(dir);
  LargeModel();  // generated once, outside the timed loop
  std::string error;
  for (auto _ : state) {
    if (!colmap::WriteModel(LargeModel(), dir, format, /*overwrite=*/true, &error)) {
      state.SkipWithError(error.c_str());
      break;
    }
  }
  state.SetLabel(colmap::ModelFormatToString(format));
  int observations = 0;
  for (const colmap::Point3D& point : LargeModel().points) {
    observations += static_cast<int>(point.track.size());
  }
  state.counters["observations"] = observations;
}

void ColmapRead(benchmark::State& state) {
  const colmap::ModelFormat format = FormatOf(state);
  const std::string dir = ScratchDir() + "/read_" + colmap::ModelFormatToString(format);
  std::filesystem::create_directories(dir);
  std::string error;
  if (!colmap::WriteModel(LargeModel(), dir, format, /*overwrite=*/true, &error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  for (auto _ : state) {
    colmap::Model read;
    if (!colmap::ReadModel(dir, format, &read, &error)) {
      state.SkipWithError(error.c_str());
      break;
    }
    benchmark::DoNotOptimize(read);
  }
  state.SetLabel(colmap::ModelFormatToString(format));
}

void SyntheticScene(benchmark::State& state) {
  ceres_asker::bal::SyntheticSceneOptions options;
  options.num_cameras = 50;
  options.num_points = 34000;
  int observations = 0;
  for (auto _ : state) {
    BalProblem truth;
    const BalProblem scene = ceres_asker::bal::MakeSyntheticScene(options, &truth);
    observations = scene.num_observations();
  }
  state.counters["observations"] = observations;
}

void BalHugeHeader(benchmark::State& state) {
  const bool bz2 = state.range(0) == 1;
  const std::string text = "3 4 2000000000\n0 0 1 1\n";
  const std::string path = ScratchDir() + (bz2 ? "/huge.txt.bz2" : "/huge.txt");
  if (bz2) {
    FILE* file = std::fopen(path.c_str(), "wb");
    int status = BZ_OK;
    BZFILE* out = BZ2_bzWriteOpen(&status, file, 9, 0, 0);
    BZ2_bzWrite(&status, out, const_cast<char*>(text.data()), static_cast<int>(text.size()));
    BZ2_bzWriteClose(&status, out, 0, nullptr, nullptr);
    std::fclose(file);
  } else {
    std::ofstream(path) << text;
  }
  for (auto _ : state) {
    BalProblem problem;
    std::string error;
    if (BalProblem::Load(path, &problem, &error)) {
      state.SkipWithError("the file was accepted");
      break;
    }
  }
  state.SetLabel(bz2 ? "bz2" : "text");
}

BENCHMARK(ColmapWrite)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(ColmapRead)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(SyntheticScene)->Unit(benchmark::kMillisecond);
BENCHMARK(BalHugeHeader)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::error_code ignored;
  std::filesystem::remove_all(ScratchDir(), ignored);
  return 0;
}
