// `selfloc floorcam calibrate` and `simulate` end to end: each bad input is a clear error that writes
// nothing; a drawn square seen at known poses calibrates.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "robot/atomic_file.h"
#include "sensors/floorcam/calibration_io.h"
#include "sensors/sim/floorcam_render.h"
#include "temp_dir.h"

namespace selfloc {
namespace {

namespace fs = std::filesystem;
const std::string kBinary = std::string(SELFLOC_BIN_DIR) + "/selfloc";

struct CliRun {
  int code = -1;
  std::string out;  // stdout and stderr
};

CliRun run(const std::string& args) {
  CliRun r;
  const std::string cmd = kBinary + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

class FloorcamCli : public testing::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    if (!fs::exists(kBinary)) GTEST_SKIP() << kBinary << " is not built";
  }
  // A white square on a dark floor, its vertices the true image of a 0.21 m square at each pose.
  std::vector<std::string> writeViews(const std::vector<Pose2>& poses, int w = 768, int h = 576) {
    const sim::FloorCameraModel cam = sim::floorCameraPreset("default");
    const Eigen::Matrix3d G = sim::robotFloorHomography(cam);
    sim::CalibrationSquare sq;
    sq.center_world = Vec2(1.0, 0.0);
    sq.yaw_rad = 0.3;
    std::vector<std::string> names;
    std::vector<floorcam::PoseLine> lines;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      cv::Mat img(h, w, CV_8UC3, cv::Scalar(60, 70, 80));
      std::vector<cv::Point> poly;
      for (const Vec2& v : sq.vertices()) {
        const Vec2 r = poses[i].inverse().apply(v);
        const Eigen::Vector3d q = G * Eigen::Vector3d(r.x(), r.y(), 1);
        poly.emplace_back(static_cast<int>(std::lround(q.x() / q.z() * 16)), static_cast<int>(std::lround(q.y() / q.z() * 16)));
      }
      cv::fillConvexPoly(img, poly, cv::Scalar(240, 240, 240), cv::LINE_AA, 4);
      names.push_back("v" + std::to_string(i) + ".png");
      cv::imwrite(path(names.back()), img);
      lines.push_back({names.back(), poses[i], 0});
    }
    write("POSES.txt", floorcam::formatPosesText(lines));
    return names;
  }
  std::string images(const std::vector<std::string>& names) {
    std::string s;
    for (const auto& n : names) s += " " + path(n);
    return s;
  }
  std::string calibrate(const std::string& imgs) {
    return "floorcam calibrate" + imgs + " --poses " + path("POSES.txt") + " --out " + path("CALIB.yaml");
  }
  const std::vector<Pose2> good_{{0, 0, 0}, {-0.1, 0, 0}, {0, 0, 0.2}, {0.05, 0.05, -0.15}, {-0.05, -0.05, 0.1}};
};

TEST_F(FloorcamCli, CalibratesDrawnSquares) {
  const auto names = writeViews(good_);
  const CliRun r = run(calibrate(images(names)));
  ASSERT_EQ(r.code, 0) << r.out;
  const auto c = floorcam::readCalibrationYaml(path("CALIB.yaml"));
  EXPECT_EQ(c.image_width, 768);
  EXPECT_EQ(c.M(2, 3), 1.0);
  EXPECT_NE(r.out.find("reprojection rms"), std::string::npos);
  EXPECT_EQ(run("floorcam --help").code, 0);
  EXPECT_NE(run("floorcam calibrate --help").out.find("--poses"), std::string::npos);
}

TEST_F(FloorcamCli, EachBadInputIsAClearErrorAndWritesNothing) {
  auto names = writeViews(good_);
  auto expectError = [&](const std::string& args, const std::string& needle) {
    const CliRun r = run(args);
    EXPECT_EQ(r.code, 1) << args << "\n" << r.out;
    EXPECT_NE(r.out.find("selfloc: error: "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(needle), std::string::npos) << "expected '" << needle << "' in: " << r.out;
    EXPECT_FALSE(fs::exists(path("CALIB.yaml")));
  };
  expectError(calibrate(images({names[0], names[1], names[2]})), "at least 4 images");
  // An image without a line in POSES.txt.
  fs::copy_file(path(names[0]), path("extra.png"));
  expectError(calibrate(images(names) + " " + path("extra.png")), "extra.png has no line in");
  // The square not found: a plain grey image.
  cv::imwrite(path(names[2]), cv::Mat(576, 768, CV_8UC3, cv::Scalar(90, 90, 90)));
  expectError(calibrate(images(names)), "no calibration square found in image " + path(names[2]));
  // Images of different sizes.
  names = writeViews(good_);
  cv::Mat small = cv::imread(path(names[3]));
  cv::imwrite(path(names[3]), small(cv::Rect(0, 0, 700, 576)).clone());
  expectError(calibrate(images(names)), "must have one size");
  // Unreadable, empty and truncated images.
  names = writeViews(good_);
  write(names[1], "");
  expectError(calibrate(images(names)), "empty");
  names = writeViews(good_);
  std::ifstream in(path(names[1]), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  write(names[1], bytes.substr(0, bytes.size() / 2));
  expectError(calibrate(images(names)), "truncated");
  write(names[1], "not an image");
  expectError(calibrate(images(names)), "not a readable image");
  // Poses that cannot determine T.
  names = writeViews({{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}});
  expectError(calibrate(images(names)), "cannot determine T");
  // Bad options.
  names = writeViews(good_);
  expectError(calibrate(images(names)) + " --square -0.2", "--square");
  expectError("floorcam calibrate" + images(names) + " --poses " + path("missing.txt") + " --out " + path("CALIB.yaml"),
              "missing.txt");
  expectError("floorcam nosuch", "floorcam");
}

TEST_F(FloorcamCli, SimulateWritesADriveThatCalibrates) {
  write("plan.txt", "wall -1 -2 6 -2\nwall -1 2 6 2\nbox 2.5 0.3 0.3 0.3 20\nwaypoint 0 0\nwaypoint 3 0\n");
  const CliRun s = run("floorcam simulate " + path("plan.txt") + " --out " + path("drive") +
                    " --frames 2 --supersampling 1 --camera wide --texture wood");
  ASSERT_EQ(s.code, 0) << s.out;
  for (const char* f : {"frames/000000.png", "frames/000001.png", "masks/000001.png", "POSES.txt",
                        "calibration/POSES.txt", "calibration/calib_00.png", "calib_truth.yaml", "camera.yaml"})
    EXPECT_TRUE(fs::exists(path("drive") + "/" + f)) << f;
  EXPECT_FALSE(fs::exists(path("drive.partial")));
  const cv::Mat mask = cv::imread(path("drive") + "/masks/000001.png", cv::IMREAD_UNCHANGED);
  EXPECT_EQ(mask.type(), CV_8UC1);
  EXPECT_EQ(mask.cols, 768);
  std::string imgs;
  for (const auto& e : fs::directory_iterator(path("drive") + "/calibration"))
    if (e.path().extension() == ".png") imgs += " " + e.path().string();
  const CliRun c = run("floorcam calibrate" + imgs + " --poses " + path("drive") + "/calibration/POSES.txt --out " +
                    path("CALIB.yaml"));
  ASSERT_EQ(c.code, 0) << c.out;
  EXPECT_TRUE(fs::exists(path("CALIB.yaml")));
  // An existing non-empty output is refused.
  const CliRun again = run("floorcam simulate " + path("plan.txt") + " --out " + path("drive") + " --frames 1");
  EXPECT_EQ(again.code, 1);
  EXPECT_NE(again.out.find("exists"), std::string::npos);
}

}  // namespace
}  // namespace selfloc
