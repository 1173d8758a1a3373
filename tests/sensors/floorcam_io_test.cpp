// CALIB.yaml and POSES.txt (CAMERA.md) and image reading: round trips and a clear error for each kind of
// bad input.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "engine/error.h"
#include "sensors/floorcam/calibration_io.h"
#include "sensors/floorcam/image_io.h"
#include "sensors/sim/floorcam_render.h"

namespace selfloc::floorcam {
namespace {

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

vision::FloorCalibration someCalibration() {
  sim::CalibrationSquare sq;
  sq.center_world = Vec2(0.9, 0.1);
  sq.yaw_rad = 0.4;
  return sim::trueFloorCalibration(sim::floorCameraPreset("default"), sq, Pose2());
}

TEST(FloorcamIo, CalibrationRoundTripsExactly) {
  const auto c = someCalibration();
  const std::string text = formatCalibrationYaml(c, {"a comment"});
  const auto r = parseCalibrationYaml(text, "CALIB.yaml");
  EXPECT_EQ(r.image_width, 768);
  EXPECT_EQ(r.image_height, 576);
  EXPECT_EQ(r.M, c.M);  // shortest round-trip numbers
  EXPECT_EQ(r.T.alpha_rad, c.T.alpha_rad);
  EXPECT_EQ(r.T.dx_m, c.T.dx_m);
  EXPECT_EQ(r.T.dy_m, c.T.dy_m);
  EXPECT_EQ(r.M(2, 3), 1.0);
  // Unknown keys are ignored; an M with another positive m12 is rescaled.
  std::string scaled = "extra: 3\nimage_width: 10\nimage_height: 8\nM: [2, 0, 0, 4, 0, 2, 0, 6, 0, 0, 0, 2]\n"
                       "T: {alpha_rad: 0.5, dx_m: 1, dy_m: -1, note: x}\n";
  const auto s = parseCalibrationYaml(scaled, "s.yaml");
  EXPECT_EQ(s.M(0, 3), 2.0);
  EXPECT_EQ(s.M(2, 3), 1.0);
}

TEST(FloorcamIo, CalibrationErrorsNameTheKey) {
  const std::string good = formatCalibrationYaml(someCalibration());
  auto without = [&](const std::string& key) {
    std::string t;
    std::istringstream in(good);
    for (std::string l; std::getline(in, l);)
      if (l.rfind(key + ":", 0) != 0) t += l + "\n";
    return t;
  };
  EXPECT_NE(errorOf([&] { parseCalibrationYaml(without("M"), "c.yaml"); }).find("missing key 'M'"), std::string::npos);
  EXPECT_NE(errorOf([&] { parseCalibrationYaml(without("T"), "c.yaml"); }).find("missing key 'T'"), std::string::npos);
  EXPECT_NE(errorOf([&] { parseCalibrationYaml(without("image_width"), "c.yaml"); }).find("image_width"),
            std::string::npos);
  const std::string base = "image_width: 768\nimage_height: 576\nM: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 1]\n";
  EXPECT_NE(errorOf([&] { parseCalibrationYaml(base + "T: {alpha_rad: 0, dx_m: abc, dy_m: 0}\n", "c.yaml"); })
                .find("'T.dx_m' is not a number"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { parseCalibrationYaml(base + "T: {alpha_rad: 0, dx_m: 0}\n", "c.yaml"); }).find("T.dy_m"),
            std::string::npos);
  EXPECT_NE(errorOf([&] {
              parseCalibrationYaml("image_width: 768\nimage_height: 576\nM: [1, 0, 0, 0, 0, x, 0, 0, 0, 0, 0, 1]\n"
                                   "T: {alpha_rad: 0, dx_m: 0, dy_m: 0}\n",
                                   "c.yaml");
            }).find("m6"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { parseCalibrationYaml("image_width: 768\nimage_height: 576\nM: [1, 2]\nT: {}\n", "c.yaml"); })
                .find("12 numbers"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { parseCalibrationYaml("image_width: [1\n", "c.yaml"); }).find("c.yaml"), std::string::npos);
  EXPECT_NE(errorOf([&] { parseCalibrationYaml(base + "T: {alpha_rad: .nan, dx_m: 0, dy_m: 0}\n", "c.yaml"); })
                .find("not finite"),
            std::string::npos);
  EXPECT_THROW(readCalibrationYaml("/nonexistent/CALIB.yaml"), IoError);
}

TEST(FloorcamIo, PosesFile) {
  const auto p = parsePosesText("# header\n\na.png 0 0 0\n  b.png 0.1 -0.2 0.3\r\n", "POSES.txt");
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[1].image_name, "b.png");
  EXPECT_DOUBLE_EQ(p[1].pose.y, -0.2);
  EXPECT_EQ(p[1].line, 4u);
  EXPECT_EQ(parsePosesText(formatPosesText(p, "h"), "x").size(), 2u);
  EXPECT_NE(errorOf([] { parsePosesText("a.png 0 0\n", "P.txt"); }).find("P.txt:1"), std::string::npos);
  EXPECT_NE(errorOf([] { parsePosesText("a.png 0 0 0 9\n", "P.txt"); }).find("P.txt:1"), std::string::npos);
  EXPECT_NE(errorOf([] { parsePosesText("a.png 0 0 0\nb.png 0 1x 0\n", "P.txt"); }).find("P.txt:2"), std::string::npos);
  EXPECT_NE(errorOf([] { parsePosesText("a.png 0 0 0\na.png 0 0 0\n", "P.txt"); }).find("more than one line"),
            std::string::npos);
  EXPECT_NE(errorOf([] { parsePosesText("a.png nan 0 0\n", "P.txt"); }).find("finite"), std::string::npos);
}

TEST(FloorcamIo, BadImagesAreClearErrors) {
  cv::Mat img(40, 60, CV_8UC3, cv::Scalar(10, 20, 30));
  std::vector<unsigned char> png, jpg;
  cv::imencode(".png", img, png);
  cv::imencode(".jpg", img, jpg);
  const std::string p(png.begin(), png.end()), j(jpg.begin(), jpg.end());
  const cv::Mat ok = decodeColorImage(p, "ok.png");
  EXPECT_EQ(ok.cols, 60);
  EXPECT_EQ(ok.type(), CV_8UC3);
  EXPECT_EQ(decodeColorImage(j, "ok.jpg").rows, 40);
  EXPECT_NE(errorOf([] { decodeColorImage("", "empty.png"); }).find("empty.png"), std::string::npos);
  EXPECT_NE(errorOf([&] { decodeColorImage(p.substr(0, p.size() / 2), "cut.png"); }).find("truncated"), std::string::npos);
  EXPECT_NE(errorOf([&] { decodeColorImage(j.substr(0, j.size() - 10), "cut.jpg"); }).find("truncated"), std::string::npos);
  EXPECT_NE(errorOf([] { decodeColorImage("this is not an image at all", "text.png"); }).find("not a readable image"),
            std::string::npos);
  EXPECT_THROW(readColorImage("/nonexistent/frame.png"), IoError);
  cv::Mat grey(5, 7, CV_8UC1, cv::Scalar(9));
  cv::imencode(".png", grey, png);
  EXPECT_EQ(decodeColorImage(std::string(png.begin(), png.end()), "g.png").channels(), 3);
}

}  // namespace
}  // namespace selfloc::floorcam
