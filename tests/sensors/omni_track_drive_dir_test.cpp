// Reading the drive directory of `omni localize` (sensors/omni/drive_dir.h): the layout of CAMERA.md
// section 2 and the errors for what breaks it.
#include "sensors/omni/drive_dir.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "engine/error.h"
#include "tests/robot/temp_dir.h"

namespace selfloc::omni {
namespace {

class OmniDriveDir : public selfloc::testing::TempDirTest {
 protected:
  // A well-formed drive of `n` frames (the PNGs need only exist: nothing here decodes them).
  void makeDrive(int n) {
    std::filesystem::create_directories(dir_ / "frames");
    write("mirror.yaml", "model: cone\n");
    std::string odo = "# t x y theta\n";
    for (int i = 0; i < n; ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "frames/%06d.png", i);
      write(name, "png");
      odo += std::to_string(0.5 * i) + " " + std::to_string(0.1 * i) + " 0 0\n";
    }
    write("odometry.txt", odo);
    write("landmarks.txt", "# x y\n1 2\n\n3.5 -1   # a door frame\n");
    write("initial_pose.txt", "# x y theta\n1.0 1.0 0.12\n");
  }
  std::string dir() const { return dir_.string(); }
};

template <class E, class F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "<no " + std::string(typeid(E).name()) + ">";
}

TEST_F(OmniDriveDir, ReadsAWellFormedDrive) {
  makeDrive(3);
  const DriveDir d = readDriveDir(dir());
  ASSERT_EQ(d.frames.size(), 3u);
  EXPECT_NE(d.frames[2].find("000002.png"), std::string::npos);
  ASSERT_EQ(d.odometry.size(), 3u);
  EXPECT_DOUBLE_EQ(d.odometry[2].t, 1.0);
  EXPECT_DOUBLE_EQ(d.odometry[2].pose.x, 0.2);
  ASSERT_EQ(d.landmarks.size(), 2u);
  EXPECT_DOUBLE_EQ(d.landmarks[1].x(), 3.5);
  EXPECT_DOUBLE_EQ(d.initial_pose.theta, 0.12);
  EXPECT_NE(d.mirror_path.find("mirror.yaml"), std::string::npos);
}

TEST_F(OmniDriveDir, EmptyDirectorySaysWhatItShouldHold) {
  const std::string m = errorOf<IoError>([&] { readDriveDir(dir()); });
  EXPECT_NE(m.find("is empty"), std::string::npos) << m;
  EXPECT_NE(m.find("odometry.txt"), std::string::npos) << m;
  EXPECT_NE(errorOf<IoError>([&] { readDriveDir(dir() + "/nope"); }).find("does not exist"), std::string::npos);
}

TEST_F(OmniDriveDir, OdometryWithFewerLinesThanFramesNamesTheFile) {
  makeDrive(4);
  write("odometry.txt", "0 0 0 0\n0.5 0.1 0 0\n");
  const std::string m = errorOf<ParseError>([&] { readDriveDir(dir()); });
  EXPECT_NE(m.find("odometry.txt"), std::string::npos) << m;
  EXPECT_NE(m.find("2 poses for 4 frames"), std::string::npos) << m;
}

TEST_F(OmniDriveDir, MalformedLinesNameFileAndLine) {
  makeDrive(2);
  write("odometry.txt", "0 0 0 0\n0.5 0.1 zero 0\n");
  EXPECT_NE(errorOf<ParseError>([&] { readDriveDir(dir()); }).find("odometry.txt:2:"), std::string::npos);
  write("odometry.txt", "0 0 0 0\n0.5 0.1 0\n");
  EXPECT_NE(errorOf<ParseError>([&] { readDriveDir(dir()); }).find("odometry.txt:2: expected 4"), std::string::npos);
  write("odometry.txt", "1 0 0 0\n0.5 0.1 0 0\n");
  EXPECT_NE(errorOf<ParseError>([&] { readDriveDir(dir()); }).find("odometry.txt:2: time"), std::string::npos);
  makeDrive(2);
  write("landmarks.txt", "# nothing here\n\n");
  EXPECT_NE(errorOf<ParseError>([&] { readDriveDir(dir()); }).find("landmarks.txt:0: no landmarks"), std::string::npos);
  write("landmarks.txt", "1 2\n3 4 5\n");
  EXPECT_NE(errorOf<ParseError>([&] { readDriveDir(dir()); }).find("landmarks.txt:2:"), std::string::npos);
  write("landmarks.txt", "1 2\ninf 4\n");
  EXPECT_NE(errorOf<ParseError>([&] { readDriveDir(dir()); }).find("landmarks.txt:2:"), std::string::npos);
  makeDrive(2);
  write("initial_pose.txt", "1 2 0\n1 2 0\n");
  EXPECT_NE(errorOf<ParseError>([&] { readDriveDir(dir()); }).find("initial_pose.txt:2:"), std::string::npos);
  write("initial_pose.txt", "");
  EXPECT_NE(errorOf<ParseError>([&] { readDriveDir(dir()); }).find("initial_pose.txt:0:"), std::string::npos);
}

TEST_F(OmniDriveDir, MissingFilesAndFrameGaps) {
  makeDrive(3);
  std::filesystem::remove(dir_ / "frames/000001.png");
  EXPECT_NE(errorOf<IoError>([&] { readDriveDir(dir()); }).find("000001.png is missing"), std::string::npos);
  makeDrive(3);
  std::filesystem::remove(dir_ / "landmarks.txt");
  EXPECT_NE(errorOf<IoError>([&] { readDriveDir(dir()); }).find("has no landmarks.txt"), std::string::npos);
  makeDrive(3);
  std::filesystem::remove_all(dir_ / "frames");
  std::filesystem::create_directories(dir_ / "frames");
  EXPECT_NE(errorOf<IoError>([&] { readDriveDir(dir()); }).find("holds no frames"), std::string::npos);
}

}  // namespace
}  // namespace selfloc::omni
