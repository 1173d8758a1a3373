// `selfloc plan MAP.yaml --from --to --robot-width`: the JSON it writes, an unreachable goal, bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/error.h"
#include "robot/cli/plan_command.h"

namespace selfloc {
namespace {

namespace fs = std::filesystem;

// A 4 m x 3 m map at 5 cm: free inside a wall, a wall across x = 2 with a closed box on its right
// side whose inside is free (reachable only through the wall: never).
std::string writeMap(const fs::path& dir) {
  fs::create_directories(dir);
  const int W = 80, H = 60;
  std::vector<unsigned char> px(W * H, 254);
  const auto set = [&](int x, int y) { px[static_cast<std::size_t>((H - 1 - y) * W + x)] = 0; };
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (x < 2 || y < 2 || x >= W - 2 || y >= H - 2) set(x, y);
      if (x >= 38 && x < 42 && y < 40) set(x, y);                                    // wall from the bottom
      if ((x == 55 || x == 70) && y >= 20 && y <= 40) set(x, y);                     // the box's sides
      if ((y == 20 || y == 40) && x >= 55 && x <= 70) set(x, y);
    }
  std::ofstream pgm(dir / "map.pgm", std::ios::binary);
  pgm << "P5\n" << W << " " << H << "\n255\n";
  pgm.write(reinterpret_cast<const char*>(px.data()), static_cast<std::streamsize>(px.size()));
  std::ofstream yaml(dir / "map.yaml");
  yaml << "image: map.pgm\nmode: trinary\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
          "occupied_thresh: 0.65\nfree_thresh: 0.196\n";
  return (dir / "map.yaml").string();
}

int run(std::vector<std::string> args) {
  args.insert(args.begin(), "plan");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return cli::runPlanCommand(static_cast<int>(argv.size()), argv.data());
}

std::string errorOf(const std::vector<std::string>& args) {
  try {
    run(args);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ExplorationPlanCommand, WritesThePathAsJson) {
  const fs::path dir = fs::temp_directory_path() / "selfloc_plan_command_test";
  const std::string map = writeMap(dir);
  const std::string json = (dir / "path.json").string(), png = (dir / "path.png").string();
  ASSERT_EQ(run({map, "--from", "1,1", "--to", "3,0.5", "--robot-width", "0.4", "--json", json, "--png", png}), 0);
  std::ifstream in(json);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_TRUE(j.at("found").get<bool>());
  const auto path = j.at("path");
  ASSERT_GE(path.size(), 3u);  // around the end of the wall
  EXPECT_EQ(j.at("vertices").get<std::size_t>(), path.size());
  EXPECT_DOUBLE_EQ(path.front()[0].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(path.back()[0].get<double>(), 3.0);
  double len = 0;
  for (std::size_t i = 1; i < path.size(); ++i)
    len += std::hypot(path[i][0].get<double>() - path[i - 1][0].get<double>(), path[i][1].get<double>() - path[i - 1][1].get<double>());
  EXPECT_NEAR(j.at("length_m").get<double>(), len, 1e-9);
  // Over the wall's end, grown to y = 2.2 on x 1.9 .. 2.1: at least |(1, 1) (1.9, 2.2)| + 0.2 +
  // |(2.1, 2.2) (3, 0.5)| = 3.62 m.
  EXPECT_GT(len, 3.62);
  EXPECT_LT(len, 3.9);
  EXPECT_GE(j.at("plan_ms").get<double>(), 0.0);
  EXPECT_GT(fs::file_size(png), 100u);
}

TEST(ExplorationPlanCommand, UnreachableGoalExitsNonZero) {
  const std::string map = writeMap(fs::temp_directory_path() / "selfloc_plan_command_test2");
  // Inside the closed box: free, but no way in.
  EXPECT_EQ(run({map, "--from", "1,1", "--to", "3.15,1.5", "--robot-width", "0.3", "--min-hole", "0"}), 3);
}

TEST(ExplorationPlanCommand, BadInputIsAClearError) {
  const std::string map = writeMap(fs::temp_directory_path() / "selfloc_plan_command_test3");
  EXPECT_NE(errorOf({map, "--from", "1,1", "--to", "3,1", "--robot-width", "0.4"}).find("goal (3.000, 1.000) is inside an obstacle"),
            std::string::npos);  // on the face of the box's bottom side
  EXPECT_NE(errorOf({map, "--from", "1,1", "--to", "9,1", "--robot-width", "0.4"}).find("goal (9.000, 1.000) is off the map"),
            std::string::npos);
  EXPECT_NE(errorOf({map, "--from", "2.0,1", "--to", "3,1", "--robot-width", "0.4"}).find("start (2.000, 1.000) is inside an obstacle"),
            std::string::npos);
  EXPECT_NE(errorOf({map, "--from", "1,0.2", "--to", "3,1", "--robot-width", "0.4"}).find("closer than half the robot's width"),
            std::string::npos);
  EXPECT_NE(errorOf({map, "--from", "1;1", "--to", "3,1", "--robot-width", "0.4"}).find("--from must be X,Y"), std::string::npos);
  EXPECT_NE(errorOf({map, "--from", "1,1", "--to", "3,1", "--robot-width", "-2"}).find("robot width"), std::string::npos);
  EXPECT_NE(errorOf({"/nonexistent/map.yaml", "--from", "1,1", "--to", "3,1", "--robot-width", "0.4"}).find("map.yaml"),
            std::string::npos);
}

}  // namespace
}  // namespace selfloc
