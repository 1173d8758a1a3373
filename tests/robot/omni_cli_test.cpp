// `selfloc omni simulate` and `selfloc omni edges` run as separate processes: the drive directory's
// layout (CAMERA.md section 2), the edges JSON against the drive's own truth, and bad input as a clean
// error that writes nothing.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "temp_dir.h"

namespace {

namespace fs = std::filesystem;
const std::string kBinary = std::string(SELFLOC_BIN_DIR) + "/selfloc";

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

class OmniCli : public selfloc::testing::TempDirTest {
 protected:
  void SetUp() override {
    if (!fs::exists(kBinary)) GTEST_SKIP() << kBinary << " not built";
    TempDirTest::SetUp();
  }
  int run(const std::string& args, std::string* err = nullptr) const {
    const std::string e = path(".stderr");
    const int status = std::system((kBinary + " " + args + " >/dev/null 2>" + e + " </dev/null").c_str());
    if (err) *err = readFile(e);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
};

TEST_F(OmniCli, SimulateWritesTheDriveLayoutAndEdgesFindItsEdges) {
  const std::string drive = path("drive");
  ASSERT_EQ(run("omni simulate --mirror multipart --frames 2 --out " + drive), 0);
  for (const char* f : {"mirror.yaml", "frames/000000.png", "frames/000001.png", "odometry.txt", "landmarks.txt",
                        "initial_pose.txt", "truth.txt", "edges_truth.txt"})
    EXPECT_TRUE(fs::exists(fs::path(drive) / f)) << f;
  EXPECT_FALSE(fs::exists(fs::path(drive) / "frames/000002.png"));
  std::istringstream odo(readFile(fs::path(drive) / "odometry.txt"));
  std::string line;
  std::getline(odo, line);
  ASSERT_EQ(line[0], '#');
  std::getline(odo, line);
  double t, x, y, th;
  std::istringstream(line) >> t >> x >> y >> th;
  EXPECT_EQ(x, 0.0);
  EXPECT_EQ(y, 0.0);
  EXPECT_EQ(th, 0.0);

  const std::string out = path("edges.json");
  ASSERT_EQ(run("omni edges " + drive + "/frames/000000.png --mirror " + drive + "/mirror.yaml --json " + out), 0);
  const auto j = nlohmann::json::parse(readFile(out));
  ASSERT_TRUE(j.contains("ms"));
  EXPECT_GE(j["ms"].get<double>(), 0.0);
  ASSERT_TRUE(j["edges"].is_array());
  std::vector<double> azimuths;
  for (const auto& e : j["edges"]) {
    const double a = e["azimuth_deg"].get<double>();
    EXPECT_GT(a, -180.0);
    EXPECT_LE(a, 180.0);
    EXPECT_TRUE(e["distance_m"].is_null() || e["distance_m"].get<double>() > 0.0);
    EXPECT_GT(e["strength"].get<double>(), 0.0);
    azimuths.push_back(a);
  }
  // Every eligible true edge of frame 0 has a reported edge within 1.5 deg.
  std::istringstream truth(readFile(fs::path(drive) / "edges_truth.txt"));
  int eligible = 0, found = 0;
  while (std::getline(truth, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    int frame, landmark, contact, elig;
    double az, dist, contrast, r0, r1, len, rc;
    ls >> frame >> landmark >> az >> dist >> contrast >> r0 >> r1 >> len >> contact >> rc >> elig;
    if (frame != 0 || !elig) continue;
    ++eligible;
    for (double a : azimuths)
      if (std::abs(std::remainder(a - az, 360.0)) <= 1.5) {
        ++found;
        break;
      }
  }
  EXPECT_GT(eligible, 3);
  EXPECT_EQ(found, eligible);
}

TEST_F(OmniCli, BadInputIsACleanErrorThatWritesNothing) {
  const std::string drive = path("drive");
  ASSERT_EQ(run("omni simulate --mirror cone --frames 2 --supersample 1 --out " + drive), 0);
  const std::string out = path("edges.json");
  std::string err;
  // An image of the wrong size for the mirror file.
  const std::string small = path("small.png");
  cv::imwrite(small, cv::Mat(240, 320, CV_8UC3, cv::Scalar::all(80)));
  EXPECT_EQ(run("omni edges " + small + " --mirror " + drive + "/mirror.yaml --json " + out, &err), 1);
  EXPECT_NE(err.find("selfloc: error: "), std::string::npos) << err;
  EXPECT_NE(err.find("small.png"), std::string::npos) << err;
  // A mirror file without its focal length.
  std::string yaml = readFile(fs::path(drive) / "mirror.yaml");
  yaml.erase(yaml.find("  focal_px"), yaml.find('\n', yaml.find("  focal_px")) - yaml.find("  focal_px") + 1);
  const std::string bad = write("bad.yaml", yaml);
  EXPECT_EQ(run("omni edges " + drive + "/frames/000000.png --mirror " + bad + " --json " + out, &err), 1);
  EXPECT_NE(err.find("camera.focal_px"), std::string::npos) << err;
  // A missing image.
  EXPECT_EQ(run("omni edges " + path("none.png") + " --mirror " + drive + "/mirror.yaml --json " + out, &err), 1);
  EXPECT_FALSE(fs::exists(out));
  // A usage error.
  EXPECT_NE(run("omni edges", &err), 0);
}

}  // namespace
