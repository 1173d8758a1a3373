// `selfloc floorcam analyze` end to end on a rendered frame, and its bad input: each a clear error
// ("selfloc: error: ...", exit 1) with nothing written.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sensors/floorcam/calibration_io.h"
#include "sensors/sim/floorcam_render.h"
#include "temp_dir.h"

namespace selfloc {
namespace {

namespace fs = std::filesystem;
const std::string kBinary = std::string(SELFLOC_BIN_DIR) + "/selfloc";

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

class FloorcamAnalyzeCli : public selfloc::testing::TempDirTest {
 protected:
  void SetUp() override {
    if (!fs::exists(kBinary)) GTEST_SKIP() << kBinary << " not built";
    TempDirTest::SetUp();
    sim::FloorCameraModel cam;
    cam.width = 384;
    cam.height = 288;
    cam.fx_px = cam.fy_px = 280;
    cam.cx_px = 191.5;
    cam.cy_px = 143.5;
    calib_ = write("calib.yaml", floorcam::formatCalibrationYaml(sim::makeCalibrationSequence(cam).truth));
    sim::FloorScene scene;
    scene.boxes = {{Vec2(1.5, 0.3), 0.2, 0.2, 0.3}};
    sim::FloorRenderOptions ro;
    ro.supersampling = 1;
    frame_ = sim::renderFloorCamera(scene, Pose2(), cam, ro).image;
    image_ = path("frame.png");
    cv::imwrite(image_, frame_);
  }
  int run(const std::string& args, std::string* err = nullptr) const {
    const std::string e = path(".err");
    const int status = std::system((kBinary + " floorcam " + args + " >/dev/null 2>" + e).c_str());
    if (err) *err = readAll(e);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  void expectError(const std::string& args, const std::string& needle) const {
    std::string err;
    EXPECT_EQ(run(args + " --out " + path("out"), &err), 1) << args;
    EXPECT_NE(err.find("selfloc: error: "), std::string::npos) << err;
    EXPECT_NE(err.find(needle), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(path("out"))) << args << ": something was written";
  }
  std::string calib_, image_;
  cv::Mat frame_;
};

TEST_F(FloorcamAnalyzeCli, WritesMaskAndAnalysis) {
  ASSERT_EQ(run("analyze " + image_ + " --calib " + calib_ + " --out " + path("out")), 0);
  const cv::Mat mask = cv::imread(path("out/mask.png"), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(mask.type(), CV_8UC1);
  ASSERT_EQ(mask.size(), frame_.size());
  const auto j = nlohmann::json::parse(readAll(path("out/analysis.json")));
  EXPECT_NEAR(j.at("free_fraction").get<double>(), cv::countNonZero(mask) / double(mask.total()), 0.01);
  EXPECT_GT(j.at("analyze_ms").get<double>(), 0.0);
  const auto poly = j.at("free_floor_polygon");
  ASSERT_GE(poly.size(), 3u);
  for (const auto& p : poly) {
    EXPECT_LE(std::hypot(p.at(0).get<double>(), p.at(1).get<double>()), 10.0 + 1e-6);
  }
  EXPECT_TRUE(fs::exists(path("out/moments.png")));
  EXPECT_TRUE(fs::exists(path("out/overlay.png")));
}

TEST_F(FloorcamAnalyzeCli, BadInputIsAClearErrorAndWritesNothing) {
  const std::string c = " --calib " + calib_;
  expectError("analyze " + path("missing.png") + c, "missing.png");
  expectError("analyze " + write("empty.png", "") + c, "empty");
  const std::string png = readAll(image_);
  expectError("analyze " + write("cut.png", png.substr(0, png.size() / 2)) + c, "truncated");
  expectError("analyze " + write("text.png", "not an image at all") + c, "not a decodable image");
  cv::Mat grey;
  cv::extractChannel(frame_, grey, 0);
  cv::imwrite(path("grey.png"), grey);
  expectError("analyze " + path("grey.png") + c, "grey");
  cv::Mat small;
  cv::resize(frame_, small, {200, 150});
  cv::imwrite(path("small.png"), small);
  expectError("analyze " + path("small.png") + c, "calibration is for 384 x 288");
  std::string yaml = readAll(calib_);
  const auto m = yaml.find("M:");
  ASSERT_NE(m, std::string::npos);
  const std::string no_m = yaml.substr(0, m) + yaml.substr(yaml.find('\n', m) + 1);
  expectError("analyze " + image_ + " --calib " + write("no_m.yaml", no_m), "M");
  expectError("analyze " + image_ + " --calib " + path("nope.yaml"), "nope.yaml");
}

}  // namespace
}  // namespace selfloc
