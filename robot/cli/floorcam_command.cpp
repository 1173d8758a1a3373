#include "robot/cli/floorcam_command.h"

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "engine/error.h"
#include "robot/config/frontends.h"
#include "robot/io/atomic_file.h"
#include "robot/cli/progress.h"
#include "engine/vision/floor_calibration_error.h"
#include "sensors/floorcam/calibrate_images.h"
#include "sensors/floorcam/calibration.h"
#include "sensors/floorcam/calibration_io.h"
#include "sensors/floorcam/image_io.h"
#include "sensors/floorcam/square_detection.h"
#include "sensors/sim/floor_plan.h"
#include "sensors/sim/floorcam_render.h"

namespace selfloc::cli {

namespace fs = std::filesystem;

namespace {

// The group's subcommands. floorana: uncomment the second line when floorcam_analysis_command.cpp is
// in robot/CMakeLists.txt.
const FloorcamRegistrar kFloorcamSubcommands[] = {
    addFloorcamCalibrationCommands,
    addFloorcamAnalysisCommands,
};

std::string fmtNum(double v, int digits = 4) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

// ---- calibrate ----
struct CalibrateArgs {
  std::vector<std::string> images;
  std::string poses, out;
  double square_m = 0.21;
  std::string config;
  CLI::Option* square_opt = nullptr;
};

int runCalibrate(const CalibrateArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  // The file's floorcam.calibration and floorcam.square are the base; --square, when given, wins.
  config::Configuration cfg = config::configurationOrDefaults(a.config);
  config::FloorcamSection& sec = config::frontEnds(cfg).floorcam;
  if (a.square_opt && a.square_opt->count()) sec.calibration.square_side_m = a.square_m;
  const floorcam::CalibrationOptions opt = sec.calibration;
  opt.validate();
  if (static_cast<int>(a.images.size()) < opt.min_images)
    throw InvalidArgument("calibrate needs at least " + std::to_string(opt.min_images) + " images, got " +
                          std::to_string(a.images.size()));
  const auto lines = floorcam::readPosesFile(a.poses);
  std::vector<floorcam::CalibrationImage> images;
  for (const auto& p : a.images) {
    const std::string base = fs::path(p).filename().string();
    bool listed = false;
    for (const auto& l : lines) listed = listed || l.image_name == base;
    if (!listed) throw InvalidArgument("image " + p + " has no line in " + a.poses);
    images.push_back({p, floorcam::readColorImage(p)});
  }
  const double read_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const floorcam::ImageCalibration ic = floorcam::calibrateFromImages(images, lines, a.poses, opt, sec.square);
  const floorcam::CalibrationResult& r = ic.result;
  writeFileAtomically(a.out, floorcam::formatCalibrationYaml(
                                 r.calibration, {"selfloc floorcam calibrate: " + std::to_string(ic.views.size()) +
                                                 " images, square " + fmtNum(opt.square_side_m, 3) + " m",
                                                 "reprojection rms " + fmtNum(r.rms_reprojection_px) + " px, max " +
                                                     fmtNum(r.max_reprojection_px) + " px"}));
  std::printf("images       %zu (frame S from %s), %d x %d\n", ic.views.size(), ic.views[0].name.c_str(),
              r.calibration.image_width, r.calibration.image_height);
  std::printf("M            phase 1 rms %.4f px on the first image\n", r.phase1_rms_px);
  std::printf("T            alpha %.5f rad  dx %.5f m  dy %.5f m  (phase 2 floor rms %.5f m, pose information %.4f)\n",
              r.calibration.T.alpha_rad, r.calibration.T.dx_m, r.calibration.T.dy_m, r.phase2_rms_m,
              r.pose_information);
  std::printf("reprojection rms %.4f px, max %.4f px over all vertices of all images\n", r.rms_reprojection_px,
              r.max_reprojection_px);
  const double cpu_ms = 1e3 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  std::printf("time         %.1f ms reading, %.1f ms square detection, %.2f ms estimation (wall); %.1f ms CPU in all\n",
              read_ms, ic.detect_ms, ic.estimate_ms, cpu_ms);
  config::writeConfigurationBeside(a.out, cfg);  // CALIB.yaml -> CALIB.config.yaml
  std::printf("wrote        %s\n", a.out.c_str());
  return 0;
}

// ---- compare ----
struct CompareArgs {
  std::string calib, truth;
  double range_m = 2.0;
};

int runCompare(const CompareArgs& a) {
  const auto est = floorcam::readCalibrationYaml(a.calib);
  const auto truth = floorcam::readCalibrationYaml(a.truth);
  vision::FloorErrorOptions o;
  o.range_m = a.range_m;
  const vision::FloorError e = vision::floorCalibrationError(truth, est, o);
  std::printf("floor error  max %.5f m  mean %.5f m  over %zu floor points within %.2f m ahead and in view\n", e.max_m,
              e.mean_m, e.points, a.range_m);
  return 0;
}

// ---- simulate ----
struct SimulateArgs {
  std::string plan, out, texture = "tiles", camera = "default";
  int frames = 20;
  double step_m = 0.3;
  unsigned seed = 1;
  int supersampling = 3;
};

std::string pngBytes(const cv::Mat& m, const std::string& what) {
  std::vector<unsigned char> buf;
  if (!cv::imencode(".png", m, buf)) throw IoError("cannot encode " + what + " as PNG");
  return std::string(buf.begin(), buf.end());
}

// Poses along the plan's waypoints every step_m, heading along the path; at each waypoint the robot
// turns on the spot in steps of at most 20 deg.
std::vector<Pose2> drivePoses(const sim::FloorPlan& plan, double step_m, int max_frames) {
  if (plan.waypoints.size() < 2) throw InvalidArgument("the floor plan has fewer than 2 waypoints: nothing to drive");
  std::vector<Pose2> out;
  double heading = std::atan2((plan.waypoints[1] - plan.waypoints[0]).y(), (plan.waypoints[1] - plan.waypoints[0]).x());
  for (std::size_t k = 0; k + 1 < plan.waypoints.size(); ++k) {
    const Vec2 a = plan.waypoints[k], b = plan.waypoints[k + 1];
    const double h = std::atan2((b - a).y(), (b - a).x());
    const double turn = wrapAngle(h - heading);
    const int turns = static_cast<int>(std::ceil(std::abs(turn) / degToRad(20.0)));
    for (int i = 1; i < turns; ++i) out.emplace_back(a.x(), a.y(), heading + turn * i / turns);
    heading = h;
    const double len = (b - a).norm();
    for (double s = 0; s < len - 1e-9; s += step_m) {
      const Vec2 p = a + (b - a) * (s / len);
      out.emplace_back(p.x(), p.y(), h);
    }
  }
  out.emplace_back(plan.waypoints.back().x(), plan.waypoints.back().y(), heading);
  if (static_cast<int>(out.size()) > max_frames) out.resize(max_frames);
  return out;
}

std::string cameraYaml(const sim::FloorCameraModel& c, const sim::FloorRenderOptions& o, const std::string& preset) {
  std::ostringstream s;
  s.precision(17);
  s << "# The rendered camera (selfloc floorcam simulate); not read by selfloc.\n"
    << "preset: " << preset << "\nwidth: " << c.width << "\nheight: " << c.height << "\nfx_px: " << c.fx_px
    << "\nfy_px: " << c.fy_px << "\ncx_px: " << c.cx_px << "\ncy_px: " << c.cy_px << "\nskew: " << c.skew
    << "\nx_m: " << c.x_m << "\ny_m: " << c.y_m << "\nz_m: " << c.z_m << "\nyaw_rad: " << c.yaw_rad
    << "\npitch_rad: " << c.pitch_rad << "\nroll_rad: " << c.roll_rad << "\ntexture: " << sim::floorTextureName(o.texture)
    << "\ntexture_seed: " << o.texture_seed << "\nsupersampling: " << o.supersampling << "\n";
  return s.str();
}

int runSimulate(const SimulateArgs& a) {
  sim::FloorCameraModel cam = sim::floorCameraPreset(a.camera);
  sim::FloorRenderOptions ro;
  ro.texture = sim::parseFloorTexture(a.texture);
  ro.texture_seed = a.seed;
  ro.supersampling = a.supersampling;
  ro.validate();
  if (a.frames < 1) throw InvalidArgument("--frames must be >= 1");
  if (!(a.step_m > 0.0)) throw InvalidArgument("--step must be > 0");
  const sim::FloorPlan plan = sim::readFloorPlan(a.plan);
  const std::vector<Pose2> poses = drivePoses(plan, a.step_m, a.frames);
  const sim::CalibrationSequence calib = sim::makeCalibrationSequence(cam);

  const fs::path out(a.out);
  if (fs::exists(out) && !(fs::is_directory(out) && fs::is_empty(out)))
    throw InvalidArgument("--out " + a.out + " exists and is not an empty directory");
  // Everything goes to OUT.partial first and is renamed at the end: no half-written drive.
  const fs::path tmp = out.string() + ".partial";
  fs::remove_all(tmp);
  fs::create_directories(tmp / "frames");
  fs::create_directories(tmp / "masks");
  fs::create_directories(tmp / "calibration");
  try {
    const sim::FloorScene scene = sim::FloorScene::fromPlan(plan);
    ProgressBar bar("rendering", poses.size() + calib.robot_poses_world.size());
    std::vector<floorcam::PoseLine> lines;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      ro.noise_seed = static_cast<unsigned>(1000 + i + 7919 * a.seed);
      const auto f = sim::renderFloorCamera(scene, poses[i], cam, ro);
      char name[32];
      std::snprintf(name, sizeof name, "%06zu.png", i);
      writeFileAtomically((tmp / "frames" / name).string(), pngBytes(f.image, name));
      writeFileAtomically((tmp / "masks" / name).string(), pngBytes(f.free_mask, name));
      lines.push_back({name, poses[i], 0});
      bar.update(i + 1);
    }
    writeFileAtomically((tmp / "POSES.txt").string(),
                        floorcam::formatPosesText(lines, "frame x y theta: the robot's true pose in the plan's frame "
                                                         "(m, m, rad)\nmasks/NAME: the true free floor (255)"));
    sim::FloorScene calib_scene;  // an empty room: only the floor and the square
    calib_scene.square = calib.square;
    std::vector<floorcam::PoseLine> clines;
    for (std::size_t i = 0; i < calib.robot_poses_world.size(); ++i) {
      ro.noise_seed = static_cast<unsigned>(50 + i + 7919 * a.seed);
      const auto f = sim::renderFloorCamera(calib_scene, calib.robot_poses_world[i], cam, ro);
      char name[32];
      std::snprintf(name, sizeof name, "calib_%02zu.png", i);
      writeFileAtomically((tmp / "calibration" / name).string(), pngBytes(f.image, name));
      clines.push_back({name, calib.robot_poses_world[i], 0});
      bar.update(poses.size() + i + 1);
    }
    bar.finish();
    writeFileAtomically((tmp / "calibration" / "POSES.txt").string(),
                        floorcam::formatPosesText(clines, "image x y theta: the robot's pose in the frame of the "
                                                          "robot at the first image (CAMERA.md)"));
    writeFileAtomically((tmp / "calib_truth.yaml").string(),
                        floorcam::formatCalibrationYaml(calib.truth, {"the TRUE calibration of the rendered camera "
                                                                      "(frame S of calibration/" +
                                                                      clines.front().image_name + ")"}));
    writeFileAtomically((tmp / "camera.yaml").string(), cameraYaml(cam, ro, a.camera));
    if (fs::exists(out)) fs::remove(out);  // empty, checked above
    fs::rename(tmp, out);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
  std::printf("wrote %s: %zu frames (%s, camera %s), %zu calibration images, true masks, calib_truth.yaml\n",
              a.out.c_str(), poses.size(), a.texture.c_str(), a.camera.c_str(), calib.robot_poses_world.size());
  return 0;
}

}  // namespace

void addFloorcamCalibrationCommands(CLI::App& group, FloorcamAction& action) {
  auto ca = std::make_shared<CalibrateArgs>();
  CLI::App* c = group.add_subcommand(
      "calibrate", "Calibrates the floor camera from images of the white square (paper 2.1, eqs. 4-5).");
  c->footer(
      "Finds the square's vertices in each image (sub-pixel), estimates M (eq. 4: least squares, then\n"
      "Levenberg-Marquardt on the reprojection error) from the image on POSES.txt's first line, then T\n"
      "(eq. 5) from the robot poses, then refines M and T together on every image. Writes CALIB.yaml\n"
      "(CAMERA.md: image_width, image_height, M with m12 = 1, T {alpha_rad, dx_m, dy_m}) and prints the\n"
      "reprojection error and the time. POSES.txt: one line 'image_name x y theta' per image (basename;\n"
      "metres, radians; in the frame of the robot at the first line's image); '#' comments.\n"
      "Errors: fewer than 4 images, an image without a line, images of different sizes, an unreadable\n"
      "image, no square found in an image, poses that cannot determine T (they need a turn and another\n"
      "motion).");
  c->add_option("IMAGES", ca->images, "calibration images (PNG or JPEG), at least 4")->required();
  c->add_option("--poses", ca->poses, "POSES.txt: the robot pose of each image")->required();
  ca->square_opt = c->add_option("--square", ca->square_m, "side of the white square, metres")->capture_default_str();
  c->add_option("--out", ca->out, "the calibration file to write (CALIB.yaml; the configuration beside it: CALIB.config.yaml)")->required();
  c->add_option("--config", ca->config,
                "YAML configuration (sections floorcam.calibration, floorcam.square; robot/config/defaults.yaml "
                "lists every key); --square given here overrides it");
  c->callback([ca, &action] { action = [ca] { return runCalibrate(*ca); }; });

  auto cm = std::make_shared<CompareArgs>();
  CLI::App* m = group.add_subcommand(
      "compare", "Floor error of a calibration against the true one (CAMERA.md's acceptance figure).");
  m->footer(
      "Random floor points within --range of the robot origin, ahead of it (x > 0) and in view of TRUTH, are\n"
      "mapped to their true pixel and back to the floor through CALIB; prints the largest and the mean\n"
      "distance (CAMERA.md: the largest must be below 0.01 m within 2 m).");
  m->add_option("CALIB", cm->calib, "the calibration to score (CALIB.yaml)")->required();
  m->add_option("TRUTH", cm->truth, "the true calibration (e.g. calib_truth.yaml of floorcam simulate)")->required();
  m->add_option("--range", cm->range_m, "metres from the robot origin")->capture_default_str();
  m->callback([cm, &action] { action = [cm] { return runCompare(*cm); }; });

  auto sa = std::make_shared<SimulateArgs>();
  CLI::App* s = group.add_subcommand(
      "simulate", "Renders a floor-camera drive through a floor plan, with a calibration sequence and the truth.");
  s->footer(
      "DIR/frames/NNNNNN.png   the camera's frames along the plan's waypoints (768 x 576, BGR PNG; doors\n"
      "                        open, walls 2.5 m and boxes 0.8 m high)\n"
      "DIR/masks/NNNNNN.png    the true free floor (255: the ray through the pixel centre meets the\n"
      "                        floor before any obstacle; 0 otherwise)\n"
      "DIR/POSES.txt           'NNNNNN.png x y theta', the true robot pose in the plan's frame\n"
      "DIR/calibration/        calib_NN.png images of a 0.21 m white square at several robot poses, and\n"
      "                        their POSES.txt (relative to the first image, CAMERA.md)\n"
      "DIR/calib_truth.yaml    the true CALIB.yaml of the camera (frame S of calib_00.png)\n"
      "DIR/camera.yaml         the camera and texture that were rendered (for information)\n"
      "DIR must not exist or be empty; everything is written to DIR.partial and renamed at the end.");
  s->add_option("PLAN", sa->plan, "floor plan (walls, doors, boxes, waypoints: sensors/sim/floor_plan.h)")
      ->required();
  s->add_option("--out", sa->out, "output directory")->required();
  s->add_option("--texture", sa->texture, "floor: tiles, wood, carpet, noise or speckle")->capture_default_str();
  s->add_option("--camera", sa->camera, "camera preset: default, wide or tele")->capture_default_str();
  s->add_option("--frames", sa->frames, "at most this many frames")->capture_default_str();
  s->add_option("--step", sa->step_m, "distance between frames along the path, metres")->capture_default_str();
  s->add_option("--seed", sa->seed, "texture and noise seed")->capture_default_str();
  s->add_option("--supersampling", sa->supersampling, "rays per pixel along each axis (anti-aliasing)")
      ->capture_default_str();
  s->callback([sa, &action] { action = [sa] { return runSimulate(*sa); }; });
}

int runFloorcamCommand(int argc, char** argv) {
  CLI::App app("The floor camera (paper section 2, CAMERA.md section 1).", "selfloc floorcam");
  app.require_subcommand(1);
  FloorcamAction action;
  for (FloorcamRegistrar add : kFloorcamSubcommands) add(app, action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    throw InvalidArgument(std::string("floorcam: ") + e.what() + " (see selfloc floorcam --help)");
  }
  if (!action) throw InvalidArgument("floorcam: no subcommand (see selfloc floorcam --help)");
  return action();
}

}  // namespace selfloc::cli
