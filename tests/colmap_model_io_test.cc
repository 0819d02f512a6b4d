// Tests of the COLMAP model reader and writer (examples/colmap/model_io.h):
// round trips of a generated model in both formats, rejection of each kind
// of malformed or inconsistent content with its file and line / byte, the
// no-overwrite rule, and the shared real models when they are present.
#include "examples/colmap/model_io.h"

#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "examples/colmap/synthetic_model.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/colmap_test_util.h"

namespace ceres_asker {
namespace colmap {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

int NumObservations(const Model& model) {
  int n = 0;
  for (const Point3D& p : model.points) n += static_cast<int>(p.track.size());
  return n;
}

TEST(ColmapSyntheticModel, HasEveryCameraModelAndIsConsistent) {
  const Model model = MakeSyntheticModel(SyntheticModelOptions());
  std::vector<int> count(5, 0);
  for (const Camera& c : model.cameras) ++count[static_cast<int>(c.model)];
  for (int c : count) EXPECT_EQ(c, 2);
  EXPECT_EQ(model.images.size(), 15u);
  ModelIndex index;
  std::string error;
  ASSERT_TRUE(IndexModel(model, &index, &error)) << error;
  EXPECT_GT(index.observations.size(), 1000u);
}

class ColmapRoundTrip : public ::testing::TestWithParam<ModelFormat> {};

TEST_P(ColmapRoundTrip, ReadOfWrittenModelIsIdenticalAndRewriteIsByteIdentical) {
  const ModelFormat format = GetParam();
  const Model model = MakeSyntheticModel(SyntheticModelOptions());
  ScopedTempDir dir;
  std::string error;
  ASSERT_TRUE(WriteModel(model, dir.Sub("a"), format, false, &error)) << error;
  Model read;
  ASSERT_TRUE(ReadModel(dir.Sub("a"), format, &read, &error)) << error;
  EXPECT_TRUE(read == model);
  ASSERT_TRUE(WriteModel(read, dir.Sub("b"), format, false, &error)) << error;
  for (const char* file : {"cameras", "images", "points3D"}) {
    const std::string name = std::string("/") + file + "." + ModelFormatToString(format);
    const std::string a = ReadFileBytes(dir.Sub("a") + name);
    EXPECT_FALSE(a.empty()) << name;
    EXPECT_TRUE(a == ReadFileBytes(dir.Sub("b") + name)) << name << " differs";
  }
}

INSTANTIATE_TEST_SUITE_P(BothFormats, ColmapRoundTrip,
                         ::testing::Values(ModelFormat::kText, ModelFormat::kBinary),
                         [](const ::testing::TestParamInfo<ModelFormat>& info) {
                           return std::string(ModelFormatToString(info.param));
                         });

TEST(ColmapModelIo, TextAndBinaryHoldTheSameModel) {
  const Model model = MakeSyntheticModel(SyntheticModelOptions());
  ScopedTempDir dir;
  std::string error;
  ASSERT_TRUE(WriteModel(model, dir.path(), ModelFormat::kText, false, &error)) << error;
  ASSERT_TRUE(WriteModel(model, dir.path(), ModelFormat::kBinary, false, &error)) << error;
  Model text, binary;
  ASSERT_TRUE(ReadModel(dir.path(), ModelFormat::kText, &text, &error)) << error;
  ASSERT_TRUE(ReadModel(dir.path(), ModelFormat::kBinary, &binary, &error)) << error;
  EXPECT_TRUE(text == binary);
  ModelFormat detected;
  ASSERT_TRUE(DetectModelFormat(dir.path(), &detected, &error)) << error;
  EXPECT_EQ(detected, ModelFormat::kBinary);  // COLMAP's preference
}

TEST(ColmapModelIo, RefusesToOverwriteUnlessAsked) {
  Model model = MakeSyntheticModel(SyntheticModelOptions());
  ScopedTempDir dir;
  std::string error;
  ASSERT_TRUE(WriteModel(model, dir.path(), ModelFormat::kText, false, &error)) << error;
  const std::string before = ReadFileBytes(dir.Sub("points3D.txt"));
  model.points[0].xyz[0] += 1.0;
  EXPECT_FALSE(WriteModel(model, dir.path(), ModelFormat::kText, false, &error));
  EXPECT_THAT(error, AllOf(HasSubstr("cameras.txt"), HasSubstr("exists")));
  EXPECT_EQ(ReadFileBytes(dir.Sub("points3D.txt")), before);
  ASSERT_TRUE(WriteModel(model, dir.path(), ModelFormat::kText, true, &error)) << error;
  EXPECT_NE(ReadFileBytes(dir.Sub("points3D.txt")), before);
  EXPECT_FALSE(std::filesystem::exists(dir.Sub("points3D.txt.tmp")));
}

TEST(ColmapModelIo, MissingModelIsNamed) {
  ScopedTempDir dir;
  Model model;
  std::string error;
  EXPECT_FALSE(ReadModel(dir.path(), &model, &error));
  EXPECT_THAT(error, AllOf(HasSubstr(dir.path()), HasSubstr("no COLMAP model")));
}

// ---------------------------------------------------------------------------
// Malformed text: a small valid model, and one edit per case.

struct TextModel {
  std::string cameras =
      "# Camera list\n"
      "1 SIMPLE_RADIAL 640 480 500 320 240 -0.05\n"
      "2 PINHOLE 640 480 500 510 320 240\n";
  std::string images =
      "# Image list\n"
      "10 1 0 0 0 0 0 5 1 a.png\n"
      "100 200 7 300 310 -1\n"
      "20 1 0 0 0 1 0 5 2 b.png\n"
      "101 201 7\n";
  std::string points =
      "# Points\n"
      "7 0.1 0.2 0.3 255 0 10 0.5 10 0 20 0\n";
};

std::string ReadTextModelError(const TextModel& text) {
  ScopedTempDir dir;
  WriteFileBytes(dir.Sub("cameras.txt"), text.cameras);
  WriteFileBytes(dir.Sub("images.txt"), text.images);
  WriteFileBytes(dir.Sub("points3D.txt"), text.points);
  Model model;
  std::string error;
  if (ReadModel(dir.path(), ModelFormat::kText, &model, &error)) return "";
  // The folder name is random: keep only what follows it.
  const size_t at = error.find(dir.path());
  if (at != std::string::npos) error.erase(at, dir.path().size() + 1);
  return error;
}

TEST(ColmapTextReader, ReadsTheValidModel) {
  EXPECT_EQ(ReadTextModelError(TextModel()), "");
  ScopedTempDir dir;
  const TextModel text;
  WriteFileBytes(dir.Sub("cameras.txt"), text.cameras);
  WriteFileBytes(dir.Sub("images.txt"), text.images);
  WriteFileBytes(dir.Sub("points3D.txt"), text.points);
  Model model;
  std::string error;
  ASSERT_TRUE(ReadModel(dir.path(), &model, &error)) << error;
  ASSERT_EQ(model.cameras.size(), 2u);
  EXPECT_EQ(model.cameras[1].model, CameraModelId::kPinhole);
  ASSERT_EQ(model.images.size(), 2u);
  EXPECT_EQ(model.images[1].tvec[0], 1.0);
  EXPECT_EQ(model.images[0].points2D[1].point3D_id, kInvalidPoint3DId);
  ASSERT_EQ(model.points.size(), 1u);
  EXPECT_EQ(model.points[0].rgb[0], 255);
  EXPECT_EQ(model.points[0].track[1].image_id, 20u);
}

TEST(ColmapTextReader, AcceptsCrlfAndAnEmptyPointsLine) {
  TextModel text;
  text.images += "30 1 0 0 0 2 0 5 2 c with space.png\r\n\r\n";
  text.cameras = "1 SIMPLE_RADIAL 640 480 500 320 240 -0.05\r\n2 PINHOLE 640 480 500 510 320 240\r\n";
  EXPECT_EQ(ReadTextModelError(text), "");
}

TEST(ColmapTextReader, RejectsUnsupportedCameraModelNamingIt) {
  TextModel text;
  text.cameras = "# c\n1 SIMPLE_RADIAL 640 480 500 320 240 -0.05\n2 FULL_OPENCV 640 480 1 2 3 4 5 6 7 8 9 10 11 12\n";
  EXPECT_THAT(ReadTextModelError(text),
              AllOf(HasSubstr("cameras.txt:3"), HasSubstr("'FULL_OPENCV' is not supported")));
}

TEST(ColmapTextReader, RejectsTooFewAndTooManyCameraParameters) {
  TextModel text;
  text.cameras = "1 SIMPLE_RADIAL 640 480 500 320 240\n2 PINHOLE 640 480 500 510 320 240\n";
  EXPECT_THAT(ReadTextModelError(text),
              AllOf(HasSubstr("cameras.txt:1"), HasSubstr("4 parameters of SIMPLE_RADIAL"),
                    HasSubstr("line ends")));
  text.cameras = "1 SIMPLE_RADIAL 640 480 500 320 240 -0.05 0.1\n2 PINHOLE 640 480 500 510 320 240\n";
  EXPECT_THAT(ReadTextModelError(text), AllOf(HasSubstr("cameras.txt:1"), HasSubstr("'0.1'")));
}

TEST(ColmapTextReader, RejectsMalformedNumbersWithWhatWasExpected) {
  TextModel text;
  text.cameras = "1 SIMPLE_RADIAL 640 480 500 3x0 240 -0.05\n";
  EXPECT_THAT(ReadTextModelError(text), AllOf(HasSubstr("cameras.txt:1"), HasSubstr("'3x0'")));
  text = TextModel();
  text.cameras = "1 SIMPLE_RADIAL -640 480 500 320 240 -0.05\n";
  EXPECT_THAT(ReadTextModelError(text),
              AllOf(HasSubstr("cameras.txt:1"), HasSubstr("WIDTH"), HasSubstr("'-640'")));
  text = TextModel();
  text.images = "# i\n10 1 0 0 nan 0 0 5 1 a.png\n100 200 7 300 310 -1\n";
  EXPECT_THAT(ReadTextModelError(text),
              AllOf(HasSubstr("images.txt:2"), HasSubstr("QZ (a finite number)")));
  text = TextModel();
  text.images = "# i\n10 1 0 0 0 0 0 5 1 a.png\n100 200 7 300 310 -2\n";
  EXPECT_THAT(ReadTextModelError(text), AllOf(HasSubstr("images.txt:3"), HasSubstr("'-2'")));
  text = TextModel();
  text.images = "# i\n10 1 0 0 0 0 0 5 1 a.png\n100 200 7 300\n";
  EXPECT_THAT(ReadTextModelError(text),
              AllOf(HasSubstr("images.txt:3"), HasSubstr("Y of a 2-d point")));
  text = TextModel();
  text.points = "7 0.1 0.2 0.3 256 0 10 0.5 10 0 20 0\n";
  EXPECT_THAT(ReadTextModelError(text),
              AllOf(HasSubstr("points3D.txt:1"), HasSubstr("R (0 to 255)"), HasSubstr("'256'")));
  text = TextModel();
  text.points = "7 0.1 0.2 0.3 255 0 10 0.5 10 0 20\n";
  EXPECT_THAT(ReadTextModelError(text),
              AllOf(HasSubstr("points3D.txt:1"), HasSubstr("POINT2D_IDX")));
}

TEST(ColmapTextReader, RejectsAnImageWithoutItsPointsLine) {
  TextModel text;
  text.images = "# i\n10 1 0 0 0 0 0 5 1 a.png\n100 200 7 300 310 -1\n20 1 0 0 0 1 0 5 2 b.png";
  EXPECT_THAT(ReadTextModelError(text),
              AllOf(HasSubstr("images.txt:4"), HasSubstr("POINTS2D line of image 20")));
}

TEST(ColmapTextReader, RejectsInconsistentReferences) {
  TextModel text;
  text.images = "# i\n10 1 0 0 0 0 0 5 3 a.png\n100 200 7 300 310 -1\n20 1 0 0 0 1 0 5 2 b.png\n101 201 7\n";
  EXPECT_THAT(ReadTextModelError(text),
              AllOf(HasSubstr("images.txt:2"), HasSubstr("camera 3, which does not exist")));
  text = TextModel();
  text.points = "7 0.1 0.2 0.3 255 0 10 0.5 10 0 30 0\n";
  EXPECT_THAT(ReadTextModelError(text),
              AllOf(HasSubstr("points3D.txt:1"), HasSubstr("(image 30, point2D 0)"),
                    HasSubstr("does not exist")));
  text = TextModel();
  text.points = "7 0.1 0.2 0.3 255 0 10 0.5 10 0 20 5\n";
  EXPECT_THAT(ReadTextModelError(text),
              AllOf(HasSubstr("points3D.txt:1"), HasSubstr("past the image's 1 2-d points")));
  text = TextModel();
  text.points = "7 0.1 0.2 0.3 255 0 10 0.5 10 1 20 0\n";
  EXPECT_THAT(ReadTextModelError(text),
              AllOf(HasSubstr("points3D.txt:1"), HasSubstr("POINT3D_ID is -1")));
  text = TextModel();
  text.points = "7 0.1 0.2 0.3 255 0 10 0.5 10 0 20 0 10 0\n";
  EXPECT_THAT(ReadTextModelError(text), AllOf(HasSubstr("points3D.txt:1"), HasSubstr("twice")));
  text = TextModel();
  text.points = "7 0.1 0.2 0.3 255 0 10 0.5 10 0\n";
  EXPECT_THAT(ReadTextModelError(text),
              AllOf(HasSubstr("images.txt:4"), HasSubstr("image 20: point2D 0"),
                    HasSubstr("does not list it")));
  text = TextModel();
  text.points = "";
  EXPECT_THAT(ReadTextModelError(text),
              AllOf(HasSubstr("images.txt:2"), HasSubstr("point 7, which does not exist")));
  text = TextModel();
  text.cameras += "1 PINHOLE 640 480 500 510 320 240\n";
  EXPECT_THAT(ReadTextModelError(text),
              AllOf(HasSubstr("cameras.txt:4"), HasSubstr("camera 1 appears twice")));
}

// ---------------------------------------------------------------------------
// Malformed binary: the generated model's files, edited.

class ColmapBinaryReader : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = MakeSyntheticModel(SyntheticModelOptions());
    std::string error;
    ASSERT_TRUE(WriteModel(model_, dir_.path(), ModelFormat::kBinary, false, &error)) << error;
  }
  std::string ErrorWith(const std::string& file, const std::string& contents) {
    WriteFileBytes(dir_.Sub(file), contents);
    Model model;
    std::string error;
    if (ReadModel(dir_.path(), ModelFormat::kBinary, &model, &error)) return "";
    return error;
  }
  Model model_;
  ScopedTempDir dir_;
};

TEST_F(ColmapBinaryReader, RejectsUnsupportedModelIdNamingItAndItsOffset) {
  std::string bytes = CamerasBinary(model_);
  // The first camera's model id is at byte 8 + 4.
  const int32_t full_opencv = 6;
  std::memcpy(&bytes[12], &full_opencv, 4);
  EXPECT_THAT(ErrorWith("cameras.bin", bytes),
              AllOf(HasSubstr("cameras.bin: byte 12"), HasSubstr("6 (FULL_OPENCV)"),
                    HasSubstr("not supported")));
}

TEST_F(ColmapBinaryReader, RejectsTruncatedFiles) {
  const std::string bytes = PointsBinary(model_);
  // Cut inside the last track: its length no longer fits.
  EXPECT_THAT(ErrorWith("points3D.bin", bytes.substr(0, bytes.size() - 3)),
              AllOf(HasSubstr("points3D.bin: byte"), HasSubstr("the track length is"),
                    HasSubstr("bytes follow")));
  WriteFileBytes(dir_.Sub("points3D.bin"), bytes);
  // Cut inside the last camera's last parameter.
  const std::string cameras = CamerasBinary(model_);
  EXPECT_THAT(ErrorWith("cameras.bin", cameras.substr(0, cameras.size() - 4)),
              AllOf(HasSubstr("cameras.bin: byte " + std::to_string(cameras.size() - 8)),
                    HasSubstr("file ends inside a camera parameter (needs 8 bytes, 4 left)")));
  WriteFileBytes(dir_.Sub("cameras.bin"), cameras);
  EXPECT_THAT(ErrorWith("points3D.bin", bytes.substr(0, 5)),
              AllOf(HasSubstr("points3D.bin: byte 0"), HasSubstr("number of points")));
}

TEST_F(ColmapBinaryReader, RejectsImpossibleCountsBeforeAllocating) {
  std::string bytes = ImagesBinary(model_);
  const uint64_t huge = uint64_t{1} << 60;
  std::memcpy(&bytes[0], &huge, 8);
  EXPECT_THAT(ErrorWith("images.bin", bytes),
              AllOf(HasSubstr("images.bin: byte 0"), HasSubstr("number of images"),
                    HasSubstr("bytes follow")));
}

TEST_F(ColmapBinaryReader, RejectsTrailingBytesAndInconsistency) {
  EXPECT_THAT(ErrorWith("cameras.bin", CamerasBinary(model_) + "xyz"),
              AllOf(HasSubstr("cameras.bin"), HasSubstr("3 unexpected bytes")));
  WriteFileBytes(dir_.Sub("cameras.bin"), CamerasBinary(model_));
  Model broken = model_;
  broken.points[0].track[0].point2D_idx = 0;  // an unmatched 2-d point
  EXPECT_THAT(ErrorWith("points3D.bin", PointsBinary(broken)),
              AllOf(HasSubstr("points3D.bin: byte 8"), HasSubstr("POINT3D_ID is -1")));
}

TEST_F(ColmapBinaryReader, RejectsNonFiniteValues) {
  std::string bytes = PointsBinary(model_);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::memcpy(&bytes[8 + 8], &nan, 8);  // the first point's X
  EXPECT_THAT(ErrorWith("points3D.bin", bytes),
              AllOf(HasSubstr("points3D.bin: byte 16"), HasSubstr("not a finite number")));
}

// ---------------------------------------------------------------------------
// Size: a model of about 100 k observations round-trips in both formats.
// (Its time is benchmarks/io_benchmark's ColmapWrite and ColmapRead.)

TEST(ColmapModelIo, LargeModelRoundTrips) {
  SyntheticModelOptions options;
  options.num_points = 9000;
  const Model model = MakeSyntheticModel(options);
  ASSERT_GT(NumObservations(model), 90000);
  ScopedTempDir dir;
  for (ModelFormat format : {ModelFormat::kText, ModelFormat::kBinary}) {
    std::string error;
    ASSERT_TRUE(WriteModel(model, dir.path(), format, false, &error)) << error;
    Model read;
    ASSERT_TRUE(ReadModel(dir.path(), format, &read, &error)) << error;
    EXPECT_TRUE(read == model) << ModelFormatToString(format);
  }
}

// ---------------------------------------------------------------------------
// The shared real models, when present.

TEST(ColmapSharedModels, StatueOfLibertyBinaryRoundTripsByteForByte) {
  const std::string shared = SharedColmapDir("statue_of_liberty");
  if (shared.empty()) GTEST_SKIP() << "shared COLMAP data not available";
  Model binary, text;
  std::string error;
  ASSERT_TRUE(ReadModel(shared, ModelFormat::kBinary, &binary, &error)) << error;
  ASSERT_TRUE(ReadModel(shared, ModelFormat::kText, &text, &error)) << error;
  EXPECT_EQ(binary.images.size(), 40u);
  EXPECT_EQ(binary.cameras.size(), 1u);
  EXPECT_EQ(NumObservations(binary), 7760);
  EXPECT_EQ(NumObservations(text), 7760);
  EXPECT_EQ(ImagesBinary(binary), ReadFileBytes(shared + "/images.bin"));
  EXPECT_EQ(CamerasBinary(binary), ReadFileBytes(shared + "/cameras.bin"));
  EXPECT_EQ(PointsBinary(binary), ReadFileBytes(shared + "/points3D.bin"));
}

TEST(ColmapSharedModels, ArFinalTryTextRoundTrips) {
  const std::string shared = SharedColmapDir("ar_final_try");
  if (shared.empty()) GTEST_SKIP() << "shared COLMAP data not available";
  Model model;
  std::string error;
  ASSERT_TRUE(ReadModel(shared, ModelFormat::kText, &model, &error)) << error;
  EXPECT_EQ(model.images.size(), 14u);
  EXPECT_EQ(model.cameras.size(), 14u);
  EXPECT_EQ(NumObservations(model), 15987);
  ScopedTempDir dir;
  ASSERT_TRUE(WriteModel(model, dir.path(), ModelFormat::kText, false, &error)) << error;
  Model again;
  ASSERT_TRUE(ReadModel(dir.path(), ModelFormat::kText, &again, &error)) << error;
  EXPECT_TRUE(again == model);
}

}  // namespace
}  // namespace colmap
}  // namespace ceres_asker
