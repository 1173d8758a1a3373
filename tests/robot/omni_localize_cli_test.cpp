// `selfloc omni localize` and `selfloc omni tracks` end to end: a short drive rendered by
// `selfloc omni simulate`, then localized and tracked; and the errors for broken drive directories
// (empty, odometry shorter than the frames, landmarks empty or malformed): exit 1, a message naming the
// file, no output written.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "tests/robot/temp_dir.h"

namespace selfloc {
namespace {

namespace fs = std::filesystem;
const std::string kBinary = std::string(SELFLOC_BIN_DIR) + "/selfloc";

class OmniLocalizeCli : public testing::TempDirTest {
 protected:
  void SetUp() override {
    if (!fs::exists(kBinary)) GTEST_SKIP() << kBinary << " not built";
    TempDirTest::SetUp();
  }
  // Exit code of `selfloc ARGS`, stderr kept in err_.
  int run(const std::string& args) {
    const std::string e = path(".stderr");
    const int status = std::system((kBinary + " " + args + " >/dev/null 2>" + e + " </dev/null").c_str());
    std::ifstream in(e);
    err_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    return status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  // A rendered drive of `frames` frames (once per test).
  std::string drive(int frames) {
    const std::string d = path("drive");
    EXPECT_EQ(run("omni simulate --mirror cone --frames " + std::to_string(frames) + " --out " + d), 0) << err_;
    return d;
  }
  void expectError(const std::string& args, const std::string& needle) {
    const std::string out = path("out.json");
    EXPECT_EQ(run(args + " --json " + out), 1) << err_;
    EXPECT_NE(err_.find("selfloc: error: "), std::string::npos) << err_;
    EXPECT_NE(err_.find(needle), std::string::npos) << err_;
    EXPECT_FALSE(fs::exists(out));
  }
  std::string err_;
};

TEST_F(OmniLocalizeCli, LocalizesAndTracksARenderedDrive) {
  const std::string d = drive(12);
  const std::string out = path("loc.json");
  ASSERT_EQ(run("omni localize " + d + " --json " + out + " --truth " + d + "/truth.txt"), 0) << err_;
  std::ifstream in(out);
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j["poses"].size(), 12u);
  // t of every pose is odometry.txt's t; the first pose is the initial pose.
  std::ifstream odo(d + "/odometry.txt"), init(d + "/initial_pose.txt");
  std::string line;
  std::vector<double> ts;
  while (std::getline(odo, line))
    if (!line.empty() && line[0] != '#') ts.push_back(std::stod(line));
  ASSERT_EQ(ts.size(), 12u);
  for (std::size_t k = 0; k < 12; ++k) EXPECT_DOUBLE_EQ(j["poses"][k][0].get<double>(), ts[k]);
  while (std::getline(init, line) && (line.empty() || line[0] == '#')) {
  }
  double x0, y0, th0;
  ASSERT_EQ(std::sscanf(line.c_str(), "%lf %lf %lf", &x0, &y0, &th0), 3);
  EXPECT_NEAR(j["poses"][0][1].get<double>(), x0, 0.03);
  EXPECT_NEAR(j["poses"][0][2].get<double>(), y0, 0.03);
  EXPECT_GT(j["ms_per_frame"].get<double>(), 0.0);
  EXPECT_LE(j["errors"]["median_position_m"].get<double>(), 0.05);
  EXPECT_LE(j["errors"]["median_heading_deg"].get<double>(), 1.0);

  const std::string png = path("tracks.png");
  ASSERT_EQ(run("omni tracks " + d + " --out " + png + " --width 640 --height 400"), 0) << err_;
  const cv::Mat img = cv::imread(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 640);
  EXPECT_EQ(img.rows, 400);
}

TEST_F(OmniLocalizeCli, BrokenDriveDirectoriesAreClearErrors) {
  fs::create_directories(path("empty"));
  expectError("omni localize " + path("empty"), "is empty");
  // The reader fails before any image is decoded, so placeholder frames do.
  const std::string d = path("broken");
  fs::create_directories(d + "/frames");
  for (const char* f : {"/frames/000000.png", "/frames/000001.png", "/frames/000002.png", "/mirror.yaml"})
    std::ofstream(d + f) << "x";
  std::ofstream(d + "/landmarks.txt") << "1 2\n";
  std::ofstream(d + "/initial_pose.txt") << "0 0 0\n";
  {
    std::ofstream o(d + "/odometry.txt");
    o << "0 0 0 0\n0.5 0.1 0 0\n";
  }
  expectError("omni localize " + d, "odometry.txt:0: has 2 poses for 3 frames");
  {
    std::ofstream o(d + "/odometry.txt");
    o << "0 0 0 0\n0.5 0.1 0 0\n1.0 0.2 0 0\n";
    std::ofstream l(d + "/landmarks.txt");
    l << "# no edges\n";
  }
  expectError("omni localize " + d, "landmarks.txt:0: no landmarks");
  {
    std::ofstream l(d + "/landmarks.txt");
    l << "1 2\n3 four\n";
  }
  expectError("omni localize " + d, "landmarks.txt:2:");
  EXPECT_EQ(run("omni tracks " + path("empty") + " --out " + path("t.png")), 1);
  EXPECT_NE(err_.find("is empty"), std::string::npos) << err_;
  EXPECT_FALSE(fs::exists(path("t.png")));
}

}  // namespace
}  // namespace selfloc
