// The front ends' sections of the one configuration (robot/config/frontends.h): every knob survives
// the file, a misspelt key or an out-of-range value is an error naming it, and --config FILE changes
// floorcam analyze, omni edges, plan and serve exactly as the same command-line option does, which in
// turn overrides the file.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "engine/error.h"
#include "robot/cli/plan_command.h"
#include "robot/cli/serve_command.h"
#include "robot/config/frontend_fields.h"
#include "robot/service/localization_session.h"
#include "sensors/floorcam/calibration_io.h"
#include "sensors/omni/mirror_model.h"
#include "sensors/omni/radial_edges.h"
#include "sensors/sim/floorcam_render.h"
#include "service_fixture.h"
#include "temp_dir.h"

namespace selfloc::config {
namespace {

namespace fs = std::filesystem;
const std::string kBinary = std::string(SELFLOC_BIN_DIR) + "/selfloc";

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string errorOf(const std::string& yaml) {
  try {
    parseConfiguration(yaml, "test.yaml");
  } catch (const ParseError& e) {
    return e.what();
  }
  return "";
}

// Moves every knob of a section off its default, staying valid: doubles shrink by a third of a
// permille (not a short decimal; fractions stay below 1; 0 becomes 1/3000), whole numbers grow by 2
// (odd stays odd),
// flags flip.
struct Perturb {
  template <class T> void field(const char*, T& v, const char*) {
    if constexpr (std::is_same_v<T, bool>) v = !v;
    else if constexpr (std::is_same_v<T, double>) v = v == 0 ? 1.0 / 3000.0 : v * (1.0 - 1.0 / 3000.0);
    else if constexpr (std::is_integral_v<T>) v = static_cast<T>(v + 2);
    else if constexpr (std::is_same_v<T, LocalizerDecision>)
      v = v == LocalizerDecision::Likelihood ? LocalizerDecision::SegmentVote : LocalizerDecision::Likelihood;
    else static_assert(sizeof(T) == 0, "a knob of a type the test does not move");
  }
  template <class T> void section(const char*, T& s) { fields(*this, s); }
};

// Every knob as "path=value" (the value's exact bits for doubles), in the lists' order.
struct Collect {
  std::vector<std::string> out;
  std::string prefix;
  template <class T> void field(const char* key, T& v, const char*) {
    std::ostringstream s;
    s << prefix << key << "=";
    if constexpr (std::is_same_v<T, double>) s << std::hexfloat << v;
    else if constexpr (std::is_enum_v<T>) s << static_cast<int>(v);
    else s << +v;
    out.push_back(s.str());
  }
  template <class T> void section(const char* key, T& s) {
    const std::string saved = prefix;
    prefix += std::string(key) + ".";
    fields(*this, s);
    prefix = saved;
  }
};

template <class T> std::vector<std::string> knobs(T& section) {
  Collect c;
  fields(c, section);
  return c.out;
}

// Each new section, every knob moved, written and read back: the same values.
template <class Get> void expectRoundTrip(const char* name, Get get) {
  Configuration c = defaultConfiguration();
  Perturb p;
  fields(p, get(c));
  Configuration defaults = defaultConfiguration();
  const auto moved = knobs(get(c));
  ASSERT_GE(moved.size(), 2u) << name;
  const auto before = knobs(get(defaults));
  for (std::size_t i = 0; i < moved.size(); ++i) EXPECT_NE(moved[i], before[i]) << name << ": not moved";
  Configuration back = parseConfiguration(configurationYaml(c), "round-trip");
  EXPECT_EQ(knobs(get(back)), moved) << name;
  EXPECT_EQ(configurationYaml(back), configurationYaml(c)) << name;
}

TEST(ConfigurationFrontEnds, EverySectionRoundTrips) {
  expectRoundTrip("floorcam", [](Configuration& c) -> FloorcamSection& { return frontEnds(c).floorcam; });
  expectRoundTrip("omni", [](Configuration& c) -> OmniSection& { return frontEnds(c).omni; });
  expectRoundTrip("planning", [](Configuration& c) -> PlanningSection& { return frontEnds(c).planning; });
  expectRoundTrip("coop", [](Configuration& c) -> CoopSection& { return frontEnds(c).coop; });
  expectRoundTrip("service", [](Configuration& c) -> ServiceSection& { return frontEnds(c).service; });
}

TEST(ConfigurationFrontEnds, CopiesAreDeep) {
  Configuration a = defaultConfiguration();
  Configuration b = a;
  frontEnds(b).planning.grow.robot_width_m = 0.9;
  EXPECT_EQ(frontEnds(a).planning.grow.robot_width_m, 0.5);
  a = b;
  EXPECT_EQ(frontEnds(a).planning.grow.robot_width_m, 0.9);
  frontEnds(b).planning.grow.robot_width_m = 0.1;
  EXPECT_EQ(frontEnds(a).planning.grow.robot_width_m, 0.9);
}

TEST(ConfigurationFrontEnds, UnknownKeysNameTheKeyAndLine) {
  EXPECT_EQ(errorOf("floorcam:\n  analysis:\n    threshold:\n      l_statik: 0.1\n"),
            "test.yaml:4: unknown key 'floorcam.analysis.threshold.l_statik'");
  EXPECT_EQ(errorOf("threads: 1\nomni:\n  edges:\n    panorama:\n      azimuth_step: 0.5\n"),
            "test.yaml:5: unknown key 'omni.edges.panorama.azimuth_step'");
  EXPECT_EQ(errorOf("planning:\n  grow:\n    robot_width: 0.5\n"), "test.yaml:3: unknown key 'planning.grow.robot_width'");
  EXPECT_EQ(errorOf("coop:\n  filter:\n    grain: 10\n    thread: 2\n"), "test.yaml:4: unknown key 'coop.filter.thread'");
  EXPECT_EQ(errorOf("service:\n  tracker:\n    match:\n      iteration: 3\n"),
            "test.yaml:4: unknown key 'service.tracker.match.iteration'");
  EXPECT_EQ(errorOf("planing: {}\n"), "test.yaml:1: unknown key 'planing'");
}

TEST(ConfigurationFrontEnds, OutOfRangeValuesAreRefused) {
  // validate() of each section, reported with the file's name.
  EXPECT_NE(errorOf("floorcam:\n  analysis:\n    moments:\n      window_px: 8\n").find("test.yaml"), std::string::npos);
  EXPECT_NE(errorOf("floorcam:\n  analysis:\n    moments:\n      window_px: 8\n"), "");
  EXPECT_NE(errorOf("floorcam:\n  calibration:\n    square_side_m: -0.2\n"), "");
  EXPECT_NE(errorOf("floorcam:\n  mapping:\n    column_step_px: 0\n"), "");
  EXPECT_NE(errorOf("omni:\n  edges:\n    panorama:\n      radius_step_px: 0\n"), "");
  EXPECT_NE(errorOf("omni:\n  localizer:\n    tracker:\n      gate_probability: 1.5\n"), "");
  EXPECT_NE(errorOf("planning:\n  grow:\n    robot_width_m: -1\n").find("robot_width"), std::string::npos);
  EXPECT_NE(errorOf("coop:\n  filter:\n    grain: 0\n").find("grain"), std::string::npos);
  EXPECT_NE(errorOf("planning:\n  grid_planner:\n    max_expansions: -5\n").find("out of range"), std::string::npos);
  // The service's checks live in robot/service: `selfloc serve` runs them on the file's section.
  Configuration c = parseConfiguration("service:\n  tracker:\n    min_inliers: 2\n", "test.yaml");
  EXPECT_THROW(validateServiceSection(frontEnds(c).service), InvalidArgument);
  EXPECT_NO_THROW(validateServiceSection(frontEnds(defaultConfiguration()).service));
}

// ---- the commands ----

class FrontEndCommands : public selfloc::testing::TempDirTest {
 protected:
  int runBinary(const std::string& args, std::string* err = nullptr) const {
    const std::string e = path(".err");
    const int status = std::system((kBinary + " " + args + " >/dev/null 2>" + e).c_str());
    if (err) *err = readAll(e);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  bool haveBinary() const { return fs::exists(kBinary); }
};

// A 4 m x 3 m map at 5 cm, a wall across x = 2 from the bottom, and an unknown strip that closes the
// passage above it unless unknown cells count as free.
std::string writePlanMap(const fs::path& dir) {
  const int W = 80, H = 60;
  std::vector<unsigned char> px(W * H, 254);
  const auto set = [&](int x, int y, unsigned char v) { px[static_cast<std::size_t>((H - 1 - y) * W + x)] = v; };
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (x < 2 || y < 2 || x >= W - 2 || y >= H - 2) set(x, y, 0);
      if (x >= 38 && x < 42 && y < 40) set(x, y, 0);
      if (x >= 60 && x < 62 && y >= 2 && y < 58) set(x, y, 205);  // unknown
    }
  std::ofstream pgm(dir / "map.pgm", std::ios::binary);
  pgm << "P5\n" << W << " " << H << "\n255\n";
  pgm.write(reinterpret_cast<const char*>(px.data()), static_cast<std::streamsize>(px.size()));
  std::ofstream yaml(dir / "map.yaml");
  yaml << "image: map.pgm\nmode: trinary\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
          "occupied_thresh: 0.65\nfree_thresh: 0.196\n";
  return (dir / "map.yaml").string();
}

int runPlan(std::vector<std::string> args) {
  args.insert(args.begin(), "plan");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return cli::runPlanCommand(static_cast<int>(argv.size()), argv.data());
}

// The path of a plan's JSON (times left out).
std::string planPath(const std::string& json_path) {
  const auto j = nlohmann::json::parse(readAll(json_path));
  return j.at("path").dump() + " found=" + j.at("found").dump() + " width=" + j.at("robot_width_m").dump();
}

TEST_F(FrontEndCommands, PlanTakesTheRobotWidthAndObstaclesFromTheFile) {
  const std::string map = writePlanMap(dir_);
  const std::vector<std::string> ends = {map, "--from", "1,1", "--to", "3.5,1"};
  auto plan = [&](const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> a = ends;
    a.insert(a.end(), extra.begin(), extra.end());
    a.push_back("--json");
    a.push_back(path(name + ".json"));
    runPlan(a);  // 0 or 3 (no path): both write the JSON
    return planPath(path(name + ".json"));
  };
  const std::string cfg = write("wide.yaml", "planning:\n  grow:\n    robot_width_m: 0.6\n"
                                             "  obstacles:\n    unknown_is_obstacle: false\n");
  const std::string by_cli = plan("cli", {"--robot-width", "0.6", "--unknown", "free"});
  const std::string by_file = plan("file", {"--config", cfg});
  EXPECT_EQ(by_file, by_cli);
  EXPECT_NE(by_file.find("found=true"), std::string::npos) << by_file;
  EXPECT_NE(by_file.find("width=0.6"), std::string::npos) << by_file;
  // The resolved configuration beside the JSON, and it reads back as the file's.
  const Configuration beside = loadConfiguration(path("file.config.yaml"));
  EXPECT_EQ(frontEnds(beside).planning.grow.robot_width_m, 0.6);
  EXPECT_FALSE(frontEnds(beside).planning.obstacles.unknown_is_obstacle);
  // The command line overrides the file: back to the defaults' unknown cells, which block the way.
  const std::string overridden = plan("override", {"--config", cfg, "--robot-width", "0.4", "--unknown", "obstacle"});
  EXPECT_EQ(overridden, plan("plain", {"--robot-width", "0.4"}));
  EXPECT_NE(overridden, by_cli);
  EXPECT_NE(overridden.find("found=false"), std::string::npos) << overridden;
  EXPECT_EQ(frontEnds(loadConfiguration(path("override.config.yaml"))).planning.grow.robot_width_m, 0.4);
  // Without a file the width is still required; a bad file is an error naming it.
  EXPECT_THROW(runPlan(ends), InvalidArgument);
  const std::string bad = write("bad.yaml", "planning:\n  grow:\n    robot_widht_m: 0.6\n");
  try {
    runPlan({map, "--from", "1,1", "--to", "3.5,1", "--config", bad});
    ADD_FAILURE() << "no error";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml:3: unknown key 'planning.grow.robot_widht_m'"), std::string::npos)
        << e.what();
  }
}

TEST_F(FrontEndCommands, FloorcamAnalyzeTakesTheMomentWindowFromTheFile) {
  if (!haveBinary()) GTEST_SKIP() << kBinary << " not built";
  sim::FloorCameraModel cam;
  cam.width = 384;
  cam.height = 288;
  cam.fx_px = cam.fy_px = 280;
  cam.cx_px = 191.5;
  cam.cy_px = 143.5;
  const std::string calib = write("calib.yaml", floorcam::formatCalibrationYaml(sim::makeCalibrationSequence(cam).truth));
  sim::FloorScene scene;
  scene.boxes = {{Vec2(1.5, 0.3), 0.2, 0.2, 0.3}};
  sim::FloorRenderOptions ro;
  ro.supersampling = 1;
  cv::imwrite(path("frame.png"), sim::renderFloorCamera(scene, Pose2(), cam, ro).image);
  auto analyze = [&](const std::string& out, const std::string& extra) {
    EXPECT_EQ(runBinary("floorcam analyze " + path("frame.png") + " --calib " + calib + " --threads 1 --out " +
                        path(out) + " " + extra),
              0)
        << extra;
    const auto j = nlohmann::json::parse(readAll(path(out + "/analysis.json")));
    return readAll(path(out + "/mask.png")) + j.at("polygon_px").dump() + j.at("free_fraction").dump();
  };
  const std::string cfg = write("w.yaml", "floorcam:\n  analysis:\n    moments:\n      window_px: 15\n"
                                          "      grid_step_px: 1\n");
  const std::string by_cli = analyze("cli", "--window 15 --grid-step 1");
  const std::string by_file = analyze("file", "--config " + cfg);
  const std::string plain = analyze("plain", "");
  EXPECT_EQ(by_file, by_cli);
  EXPECT_NE(by_file, plain) << "the window and the grid must change the analysis";
  EXPECT_EQ(analyze("override", "--config " + cfg + " --window 7 --grid-step 4"), plain);
  const Configuration beside = loadConfiguration(path("file/config.yaml"));
  EXPECT_EQ(frontEnds(beside).floorcam.analysis.moments.window_px, 15);
  EXPECT_EQ(frontEnds(beside).floorcam.analysis.moments.threads, 1);  // the command line's
  // A value out of range in the file: an error naming the file, nothing written.
  const std::string bad = write("bad.yaml", "floorcam:\n  analysis:\n    moments:\n      window_px: 8\n");
  std::string err;
  EXPECT_EQ(runBinary("floorcam analyze " + path("frame.png") + " --calib " + calib + " --out " + path("bad") +
                          " --config " + bad,
                      &err),
            1);
  EXPECT_NE(err.find("bad.yaml"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(path("bad")));
}

TEST_F(FrontEndCommands, OmniEdgesTakeTheDetectorFromTheFile) {
  if (!haveBinary()) GTEST_SKIP() << kBinary << " not built";
  const std::string drive = path("drive");
  ASSERT_EQ(runBinary("omni simulate --mirror cone --frames 2 --supersample 1 --out " + drive), 0);
  const std::string image = drive + "/frames/000000.png", mirror = drive + "/mirror.yaml";
  auto edges = [&](const std::string& name, const std::string& extra) {
    EXPECT_EQ(runBinary("omni edges " + image + " --mirror " + mirror + " --json " + path(name + ".json") + " " + extra), 0);
    auto j = nlohmann::json::parse(readAll(path(name + ".json")));
    return j.at("edges");
  };
  // The omni edges command has no detector options of its own: the file's must act as the same
  // options handed to the detector in process.
  const std::string cfg = write("e.yaml", "omni:\n  edges:\n    noise_factor: 8.0\n    min_contrast: 40.0\n");
  const auto by_file = edges("file", "--config " + cfg);
  const auto plain = edges("plain", "");
  omni::RadialEdgeOptions o;
  o.noise_factor = 8.0;
  o.min_contrast = 40.0;
  const auto direct = omni::RadialEdgeDetector(omni::readMirrorYaml(mirror), o).detect(cv::imread(image, cv::IMREAD_COLOR));
  ASSERT_EQ(by_file.size(), direct.size());
  for (std::size_t i = 0; i < direct.size(); ++i)
    EXPECT_EQ(by_file[i].at("strength").get<double>(), direct[i].strength) << i;
  EXPECT_LT(by_file.size(), plain.size()) << "a stricter detector must find fewer edges";
  EXPECT_EQ(frontEnds(loadConfiguration(path("file.config.yaml"))).omni.edges.noise_factor, 8.0);
  std::string err;
  const std::string bad = write("bad.yaml", "omni:\n  edges:\n    noise_factr: 8\n");
  EXPECT_EQ(runBinary("omni edges " + image + " --mirror " + mirror + " --json " + path("bad.json") + " --config " + bad, &err), 1);
  EXPECT_NE(err.find("bad.yaml:3: unknown key 'omni.edges.noise_factr'"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(path("bad.json")));
}

cli::ServeArguments serveArgs(std::vector<std::string> args) {
  args.insert(args.begin(), "serve");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  cli::ServeArguments out;
  EXPECT_EQ(cli::parseServeArguments(static_cast<int>(argv.size()), argv.data(), out), -1);
  return out;
}

std::vector<service::EstimateKind> firstKinds(const service::TrackerOptions& o) {
  const auto& log = selfloc::testing::officeLog();
  service::LocalizationSession session(selfloc::testing::officeMap(), o);
  std::vector<service::EstimateKind> kinds;
  for (std::size_t k = 0; k < 4; ++k) {
    service::SessionFrame f;
    f.scan = log.scans[k].scan;
    f.odometry = log.scans[k].odom;
    kinds.push_back(session.process(f).kind);
  }
  return kinds;
}

TEST_F(FrontEndCommands, ServeTakesTheTrackingFromTheFile) {
  const std::string cfg = write("s.yaml", "service:\n  tracker:\n    relocalize_min_scans: 1\n"
                                          "    relocalize_min_confidence: 0.0\n    min_inliers: 0.4\n");
  const auto by_file = serveArgs({"--map", "m.yaml", "--config", cfg});
  const auto by_cli = serveArgs({"--map", "m.yaml", "--relocalize-min-scans", "1", "--relocalize-min-confidence", "0",
                                 "--track-min-inliers", "0.4"});
  const auto plain = serveArgs({"--map", "m.yaml"});
  auto tracker = [](const cli::ServeArguments& a) {
    service::TrackerOptions t = a.options.tracker;
    return knobs(t);
  };
  EXPECT_EQ(tracker(by_file), tracker(by_cli));
  EXPECT_NE(tracker(by_file), tracker(plain));
  EXPECT_EQ(by_file.options.tracker.relocalize_min_scans, 1u);
  // The same tracking: the first frames are answered alike, and not as with the defaults (which wait
  // for three frames before the first relocalization).
  const auto kinds = firstKinds(by_file.options.tracker);
  EXPECT_EQ(kinds, firstKinds(by_cli.options.tracker));
  EXPECT_NE(kinds, firstKinds(plain.options.tracker));
  // The command line overrides the file.
  const auto over = serveArgs({"--map", "m.yaml", "--config", cfg, "--relocalize-min-scans", "3",
                               "--track-min-inliers", "0.5", "--relocalize-min-confidence", "0.1"});
  EXPECT_EQ(tracker(over), tracker(plain));
  // The service's own checks on the file's section name the file.
  const std::string bad = write("bad.yaml", "service:\n  tracker:\n    min_inliers: 2\n");
  std::string a0 = "serve", a1 = "--map", a2 = "m.yaml", a3 = "--config", a4 = bad;
  char* argv[] = {a0.data(), a1.data(), a2.data(), a3.data(), a4.data()};
  cli::ServeArguments out;
  try {
    cli::parseServeArguments(5, argv, out);
    ADD_FAILURE() << "no error";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("min_inliers"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace selfloc::config
