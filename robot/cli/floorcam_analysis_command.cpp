#include "robot/cli/floorcam_analysis_command.h"

#include <memory>
#include <random>

#include "robot/cli/floorcam_command.h"
#include "robot/cli/progress.h"
#include "sensors/floorcam/calibration.h"
#include "sensors/floorcam/square_detection.h"
#include "sensors/sim/floorcam_render.h"

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "engine/error.h"
#include "engine/vision/floor_projection.h"
#include "engine/grid/vote_grid.h"
#include "robot/config/frontends.h"
#include "robot/io/atomic_file.h"
#include "robot/io/map_io.h"
#include "sensors/floorcam/calibration_io.h"
#include "sensors/floorcam/floor_analysis.h"
#include "sensors/floorcam/floor_mapping.h"
#include "sensors/floorcam/free_floor_polygon.h"

namespace selfloc::cli {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// The analysis options a command line gave, to lay over the configuration's (resolveAnalysis).
struct AnalysisCli {
  CLI::Option *window = nullptr, *grid_step = nullptr, *threads = nullptr, *dense = nullptr;
  std::string config;  // --config FILE
};

void addAnalysisOptions(CLI::App& app, floorcam::FloorAnalysisOptions& o, bool& dense, AnalysisCli& c) {
  c.window = app.add_option("--window", o.moments.window_px, "moment window side in pixels (odd, 1..15)")->capture_default_str();
  c.grid_step = app.add_option("--grid-step", o.moments.grid_step_px, "sparse moments: grid spacing in pixels")->capture_default_str();
  c.threads = app.add_option("--threads", o.moments.threads, "threads of the moment kernel (0: all cores)")->capture_default_str();
  c.dense = app.add_flag("--dense", dense, "moments at every pixel instead of the sparse grid");
  app.add_option("--config", c.config,
                 "YAML configuration (section floorcam; robot/config/defaults.yaml lists every key); the options "
                 "given here override it. The resolved configuration is written to DIR/config.yaml");
}

// The configuration (--config FILE or the defaults) with the analysis options the command line gave
// laid over its floorcam.analysis.
config::Configuration resolveAnalysis(const AnalysisCli& c, const floorcam::FloorAnalysisOptions& parsed, bool dense) {
  config::Configuration cfg = config::configurationOrDefaults(c.config);
  floorcam::FloorAnalysisOptions& o = config::frontEnds(cfg).floorcam.analysis;
  if (c.window->count()) o.moments.window_px = parsed.moments.window_px;
  if (c.grid_step->count()) o.moments.grid_step_px = parsed.moments.grid_step_px;
  if (c.threads->count()) o.moments.threads = parsed.moments.threads;
  if (c.dense->count()) o.sparse_moments = !dense;
  o.validate();
  return cfg;
}

json polygonJson(const std::vector<Vec2>& poly) {
  json a = json::array();
  for (const Vec2& p : poly) a.push_back({p.x(), p.y()});
  return a;
}


// The frame to analyze: exactly an 8-bit 3-channel colour image. Unlike the calibration's reader, a grey
// or 16-bit image is refused (the analysis is of colour: H and S), and so is a file that is missing,
// empty, not an image or truncated (a PNG without its IEND chunk, a JPEG without its end marker, which
// OpenCV would decode in part).
cv::Mat readFrameImage(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open image " + path);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.empty()) throw ParseError(path, 0, "empty file (0 bytes), not an image");
  const bool png = bytes.size() >= 8 && bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0;
  const bool jpeg = bytes.size() >= 3 && static_cast<unsigned char>(bytes[0]) == 0xFF &&
                    static_cast<unsigned char>(bytes[1]) == 0xD8;
  if (png && (bytes.size() < 20 || bytes.find("IEND", bytes.size() - 12) == std::string::npos))
    throw ParseError(path, 0, "truncated PNG (no IEND chunk at its end)");
  if (jpeg && (static_cast<unsigned char>(bytes[bytes.size() - 2]) != 0xFF ||
               static_cast<unsigned char>(bytes.back()) != 0xD9))
    throw ParseError(path, 0, "truncated JPEG (no end-of-image marker)");
  cv::Mat raw;
  try {
    raw = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, bytes.data()), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw ParseError(path, 0, std::string("not a decodable image: ") + e.what());
  }
  if (raw.empty()) throw ParseError(path, 0, "not a decodable image");
  if (raw.depth() != CV_8U)
    throw ParseError(path, 0, "the floor analysis needs 8-bit samples, this image has " +
                                  std::to_string(8 * static_cast<int>(raw.elemSize1())) + "-bit samples");
  if (raw.channels() == 1) throw ParseError(path, 0, "a grey (single-channel) image; the floor analysis needs colour");
  if (raw.channels() == 4) {
    cv::Mat bgr;
    cv::cvtColor(raw, bgr, cv::COLOR_BGRA2BGR);
    return bgr;
  }
  if (raw.channels() != 3)
    throw ParseError(path, 0, "an image of " + std::to_string(raw.channels()) + " channels; 3 (colour) needed");
  return raw;
}

void checkFrameSize(const cv::Mat& image, const vision::FloorCalibration& calib, const std::string& path) {
  if (image.cols != calib.image_width || image.rows != calib.image_height)
    throw InvalidArgument("image " + path + " is " + std::to_string(image.cols) + " x " + std::to_string(image.rows) +
                          " pixels but the calibration is for " + std::to_string(calib.image_width) + " x " +
                          std::to_string(calib.image_height));
}

void writePng(const fs::path& path, const cv::Mat& image) {
  std::vector<unsigned char> buf;
  if (!cv::imencode(".png", image, buf)) throw IoError("cannot encode " + path.string());
  writeFileAtomically(path.string(), std::string(buf.begin(), buf.end()));
}

json analysisJson(const floorcam::FloorAnalysis& a, const std::vector<Vec2>& polygon) {
  json px = json::array();
  for (const cv::Point& p : a.polygon_px) px.push_back({p.x, p.y});
  const floorcam::FloorSample& s = a.sample;
  return {{"free_fraction", a.free_fraction},
          {"analyze_ms", a.analyze_ms},
          {"free_floor_polygon", polygonJson(polygon)},
          {"polygon_px", px},
          {"floor_sample",
           {{"l", s.l}, {"s", s.s}, {"h_deg", s.h_deg}, {"l_spread", s.l_spread}, {"s_spread", s.s_spread},
            {"h_spread_deg", s.h_spread_deg}, {"has_hue", s.has_hue},
            {"moment_max_bgr", {s.moment_max[0], s.moment_max[1], s.moment_max[2]}}}}};
}



struct AnalyzeArgs {
  std::string image, calib, out;
  floorcam::FloorAnalysisOptions options;
  bool dense = false;
  int reps = 1;
  AnalysisCli cli;
};

int runAnalyze(AnalyzeArgs& a) {
  const config::Configuration cfg = resolveAnalysis(a.cli, a.options, a.dense);
  a.options = config::frontEnds(cfg).floorcam.analysis;
  // Every input is read and checked before anything is written.
  const vision::FloorCalibration calib = floorcam::readCalibrationYaml(a.calib);
  const cv::Mat image = readFrameImage(a.image);
  checkFrameSize(image, calib, a.image);
  floorcam::FloorAnalyzer analyzer(a.options);
  // The first analysis sizes the workspace and starts the kernel's threads; the next --reps runs are the
  // cost of analyzing a frame: analyze_ms and stage_ms are their fastest (a shared machine steals whole
  // milliseconds from single runs; every run gives the same result). first_analyze_ms: the cold first run.
  const floorcam::FloorAnalysis first = analyzer.analyze(image);
  floorcam::FloorAnalysis r = analyzer.analyze(image);
  for (int rep = 1; rep < a.reps; ++rep) {
    const floorcam::FloorAnalysis again = analyzer.analyze(image);
    r.analyze_ms = std::min(r.analyze_ms, again.analyze_ms);
    r.stage_ms.moments = std::min(r.stage_ms.moments, again.stage_ms.moments);
    r.stage_ms.hsl = std::min(r.stage_ms.hsl, again.stage_ms.hsl);
    r.stage_ms.threshold = std::min(r.stage_ms.threshold, again.stage_ms.threshold);
    r.stage_ms.filtering = std::min(r.stage_ms.filtering, again.stage_ms.filtering);
    r.stage_ms.polygon = std::min(r.stage_ms.polygon, again.stage_ms.polygon);
  }
  const double first_ms = first.analyze_ms;
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Vec2> polygon = floorcam::polygonToFloor(r.polygon_px, calib, a.options.polygon_max_range_m);
  const double polygon_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  json j = analysisJson(r, polygon);
  j["analyze_ms"] = r.analyze_ms + polygon_ms;
  j["first_analyze_ms"] = first_ms + polygon_ms;
  j["stage_ms"] = {{"moments", r.stage_ms.moments}, {"hsl", r.stage_ms.hsl}, {"threshold", r.stage_ms.threshold},
                   {"filtering", r.stage_ms.filtering}, {"polygon_px", r.stage_ms.polygon}, {"polygon_floor", polygon_ms}};
  j["first_stage_ms"] = {{"moments", first.stage_ms.moments}, {"hsl", first.stage_ms.hsl},
                         {"threshold", first.stage_ms.threshold}, {"filtering", first.stage_ms.filtering},
                         {"polygon_px", first.stage_ms.polygon}};
  j["reps"] = a.reps;
  j["threads"] = analyzer.threads();
  j["image"] = a.image;
  j["calib"] = a.calib;
  j["moments"] = a.options.sparse_moments ? "sparse" : "dense";
  fs::create_directories(a.out);
  writePng(fs::path(a.out) / "mask.png", r.mask);
  writePng(fs::path(a.out) / "moments.png", floorcam::momentPicture(analyzer.moments()));
  writePng(fs::path(a.out) / "overlay.png", floorcam::maskOverlay(image, r));
  writeFileAtomically((fs::path(a.out) / "analysis.json").string(), j.dump(2) + "\n");
  writeFileAtomically((fs::path(a.out) / "config.yaml").string(), config::configurationYaml(cfg));
  std::printf("free_fraction %.4f, %zu polygon vertices, analyze %.2f ms -> %s\n", r.free_fraction, polygon.size(),
              r.analyze_ms + polygon_ms, a.out.c_str());
  return 0;
}

struct MapArgs {
  std::string frames, calib, poses, out;
  floorcam::FloorAnalysisOptions options;
  floorcam::FloorMappingOptions mapping;
  VoteGridOptions grid;
  bool dense = false;
  int scale = 4;
  AnalysisCli cli;
  CLI::Option *resolution = nullptr, *column_step = nullptr, *max_range = nullptr;
};

int runMap(MapArgs& a) {
  config::Configuration cfg = resolveAnalysis(a.cli, a.options, a.dense);
  a.options = config::frontEnds(cfg).floorcam.analysis;
  floorcam::FloorMappingOptions& mapping = config::frontEnds(cfg).floorcam.mapping;
  if (a.column_step->count()) mapping.column_step_px = a.mapping.column_step_px;
  if (a.max_range->count()) mapping.max_range_m = a.mapping.max_range_m;
  if (a.resolution->count()) cfg.vote_grid.resolution = a.grid.resolution;
  a.mapping = mapping;
  a.grid = cfg.vote_grid;
  a.grid.validate();
  a.mapping.validate();
  const vision::FloorCalibration calib = floorcam::readCalibrationYaml(a.calib);
  const auto poses = floorcam::readPosesFile(a.poses);
  if (poses.empty()) throw ParseError(a.poses, 0, "no poses");
  floorcam::FloorAnalyzer analyzer(a.options);
  VoteGrid grid(a.grid);
  std::vector<Pose2> path;
  json frames = json::array();
  std::size_t rays = 0, hits = 0;
  double ms_sum = 0;
  ProgressBar bar("mapping", poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const std::string img = (fs::path(a.frames) / poses[i].image_name).string();
    const cv::Mat image = readFrameImage(img);
    checkFrameSize(image, calib, img);
    const floorcam::FloorAnalysis r = analyzer.analyze(image);
    const auto st = floorcam::voteFloorMask(grid, r.mask, calib, poses[i].pose, a.mapping);
    rays += st.rays;
    hits += st.hits;
    ms_sum += r.analyze_ms;
    path.push_back(poses[i].pose);
    frames.push_back({{"image", poses[i].image_name}, {"free_fraction", r.free_fraction},
                      {"analyze_ms", r.analyze_ms}, {"rays", st.rays}, {"hits", st.hits}});
    bar.update(i + 1);
  }
  bar.finish();
  json report = {{"frames", poses.size()},
                 {"rays", rays},
                 {"hits", hits},
                 {"resolution_m", grid.resolution()},
                 {"origin", {grid.origin().x(), grid.origin().y()}},
                 {"width_cells", grid.width()},
                 {"height_cells", grid.height()},
                 {"free_cells", grid.count(CellState::Free)},
                 {"obstacle_cells", grid.count(CellState::Obstacle)},
                 {"unknown_cells", grid.count(CellState::Unknown)},
                 {"analyze_ms_mean", ms_sum / static_cast<double>(poses.size())},
                 {"per_frame", frames}};
  fs::create_directories(a.out);
  writeMapServer(grid, (fs::path(a.out) / "map.yaml").string(), "map.pgm");
  writeMapPng(grid, path, (fs::path(a.out) / "map.png").string(), a.scale);
  writeFileAtomically((fs::path(a.out) / "report.json").string(), report.dump(2) + "\n");
  writeFileAtomically((fs::path(a.out) / "config.yaml").string(), config::configurationYaml(cfg));
  std::printf("%zu frames, %zu free / %zu obstacle cells -> %s\n", poses.size(), grid.count(CellState::Free),
              grid.count(CellState::Obstacle), a.out.c_str());
  return 0;
}

double maskIoU(const cv::Mat& a, const cv::Mat& b) {
  const double inter = cv::countNonZero(a & b), uni = cv::countNonZero(a | b);
  return uni > 0 ? inter / uni : 1.0;
}

// The true free region holding the floor sample square, holes filled (CAMERA.md's polygon truth).
cv::Mat sampleRegionFilled(const cv::Mat& free_mask) {
  cv::Mat labels;
  const int n = cv::connectedComponents(free_mask, labels, 8, CV_32S);
  const cv::Rect r = floorcam::floorSampleRect(free_mask.cols, free_mask.rows);
  std::vector<int> count(static_cast<std::size_t>(n), 0);
  for (int v = r.y; v < r.y + r.height; ++v)
    for (int u = r.x; u < r.x + r.width; ++u) ++count[static_cast<std::size_t>(labels.at<int>(v, u))];
  int best = 0;
  for (int i = 1; i < n; ++i)
    if (count[static_cast<std::size_t>(i)] > (best ? count[static_cast<std::size_t>(best)] : 0)) best = i;
  cv::Mat out(free_mask.size(), CV_8U, cv::Scalar(0));
  if (!best) return out;
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(labels == best, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  cv::drawContours(out, contours, -1, cv::Scalar(255), cv::FILLED);
  return out;
}

struct EvaluateArgs {
  std::string json_path;
  int frames_per_texture = 4;
  int threads = 1;  // of the moment kernel; the analysis target (< 5 ms) is for one thread
  int reps = 3;     // analyses per frame, the fastest timed (every one gives the same result)
  unsigned seed = 1;
  std::string camera = "default";
};

// Boxes scattered ahead of a robot at the origin, in view of the camera.
std::vector<sim::Box> randomBoxes(std::mt19937& rng) {
  std::uniform_real_distribution<double> x(0.9, 3.0), y(-1.2, 1.2), half(0.08, 0.25), yaw(-1.5, 1.5);
  std::vector<sim::Box> boxes;
  for (int i = 0; i < 3; ++i) boxes.push_back({Vec2(x(rng), y(rng)), half(rng), half(rng), yaw(rng)});
  return boxes;
}

int runEvaluate(const EvaluateArgs& a) {
  if (a.frames_per_texture < 1) throw InvalidArgument("--frames must be >= 1");
  if (a.threads < 0) throw InvalidArgument("--threads must be >= 0");
  if (a.reps < 1) throw InvalidArgument("--reps must be >= 1");
  // One analyzer for every frame (they are all of the camera's size): its first analysis is the cold
  // one (workspace and output pages touched for the first time), reported as first_analyze_ms.
  floorcam::FloorAnalysisOptions analysis_options;
  analysis_options.moments.threads = a.threads;
  floorcam::FloorAnalyzer analyzer(analysis_options);
  double first_ms = -1.0, stage_sum[5] = {0, 0, 0, 0, 0};
  const sim::FloorCameraModel cam = sim::floorCameraPreset(a.camera);
  json per_texture = json::array();
  double mask_sum = 0, poly_sum = 0, ms_sum = 0, ff_err_max = 0, calib_err_max = 0, grid_sum = 0;
  std::size_t n = 0, n_tex = 0;
  const auto textures = sim::allFloorTextures();
  ProgressBar bar("evaluating", textures.size());
  for (const sim::FloorTexture texture : textures) {
    sim::FloorRenderOptions ro;
    ro.texture = texture;
    ro.texture_seed = a.seed + static_cast<unsigned>(n_tex);
    // 1. Calibration from a rendered square sequence.
    const sim::CalibrationSequence seq = sim::makeCalibrationSequence(cam);
    sim::FloorScene calib_scene;
    calib_scene.square = seq.square;
    std::vector<floorcam::CalibrationView> views;
    for (std::size_t i = 0; i < seq.robot_poses_world.size(); ++i) {
      ro.noise_seed = static_cast<unsigned>(50 + i);
      const auto f = sim::renderFloorCamera(calib_scene, seq.robot_poses_world[i], cam, ro);
      const auto sq = floorcam::detectSquare(f.image);
      if (!sq) throw Error("evaluate: the square was not found in calibration image " + std::to_string(i) + " (" +
                           sim::floorTextureName(texture) + ")");
      views.push_back({"calib_" + std::to_string(i), sq->vertices_px, seq.robot_poses_world[i]});
    }
    const vision::FloorCalibration calib = floorcam::calibrateFloorCamera(views, cam.width, cam.height).calibration;
    // CAMERA.md's acceptance: true pixels of random floor points within 2 m ahead, back to the floor.
    std::mt19937 rng(a.seed * 31u + static_cast<unsigned>(n_tex));
    std::uniform_real_distribution<double> ux(0.0, 2.0), uy(-2.0, 2.0);
    double calib_err = 0;
    for (int k = 0, tries = 0; k < 300 && tries < 100000; ++tries) {
      const Vec2 p(ux(rng), uy(rng));
      if (p.norm() > 2.0) continue;
      const auto px = vision::projectToPixel(seq.truth, p);
      if (!px || px->x() < 0 || px->y() < 0 || px->x() > cam.width - 1 || px->y() > cam.height - 1) continue;
      const auto back = vision::pixelToFloor(calib, *px);
      calib_err = std::max(calib_err, back ? (*back - p).norm() : 1e9);
      ++k;
    }
    calib_err_max = std::max(calib_err_max, calib_err);
    // 2. Frames with boxes: masks, polygons; 3. the same frames mapped with the estimated and the true masks.
    VoteGrid grid_est, grid_true;
    double tex_mask = 0, tex_poly = 0;
    for (int f = 0; f < a.frames_per_texture; ++f) {
      sim::FloorScene scene;
      scene.boxes = randomBoxes(rng);
      const Pose2 pose(0.25 * f, 0.0, 0.0);
      for (auto& b : scene.boxes) b.center = pose.apply(b.center);
      ro.noise_seed = static_cast<unsigned>(1000 + f);
      const auto frame = sim::renderFloorCamera(scene, pose, cam, ro);
      floorcam::FloorAnalysis r = analyzer.analyze(frame.image);
      if (first_ms < 0) {
        first_ms = r.analyze_ms;
        r = analyzer.analyze(frame.image);
      }
      double stages[5] = {r.stage_ms.moments, r.stage_ms.hsl, r.stage_ms.threshold, r.stage_ms.filtering,
                          r.stage_ms.polygon};
      for (int rep = 1; rep < a.reps; ++rep) {
        const floorcam::FloorAnalysis again = analyzer.analyze(frame.image);
        r.analyze_ms = std::min(r.analyze_ms, again.analyze_ms);
        const double st[5] = {again.stage_ms.moments, again.stage_ms.hsl, again.stage_ms.threshold,
                              again.stage_ms.filtering, again.stage_ms.polygon};
        for (int k = 0; k < 5; ++k) stages[k] = std::min(stages[k], st[k]);
      }
      for (int k = 0; k < 5; ++k) stage_sum[k] += stages[k];
      const std::vector<Vec2> poly = floorcam::polygonToFloor(r.polygon_px, calib);
      const double mi = maskIoU(r.mask, frame.free_mask);
      const double pi = maskIoU(floorcam::polygonMask(poly, seq.truth), sampleRegionFilled(frame.free_mask));
      tex_mask += mi;
      tex_poly += pi;
      ms_sum += r.analyze_ms;
      ff_err_max = std::max(ff_err_max, std::abs(r.free_fraction - cv::countNonZero(r.mask) / double(r.mask.total())));
      floorcam::voteFloorMask(grid_est, r.mask, calib, pose);
      floorcam::voteFloorMask(grid_true, frame.free_mask, seq.truth, pose);
      ++n;
    }
    const double gi = freeCellIoU(grid_est, grid_true);
    grid_sum += gi;
    mask_sum += tex_mask;
    poly_sum += tex_poly;
    per_texture.push_back({{"texture", sim::floorTextureName(texture)},
                           {"calib_floor_err_m", calib_err},
                           {"mask_iou", tex_mask / a.frames_per_texture},
                           {"polygon_iou", tex_poly / a.frames_per_texture},
                           {"grid_iou", gi}});
    bar.update(++n_tex);
  }
  bar.finish();
  json j = {{"calib_floor_err_m", calib_err_max},
            {"mask_iou", mask_sum / static_cast<double>(n)},
            {"polygon_iou", poly_sum / static_cast<double>(n)},
            {"grid_iou", grid_sum / static_cast<double>(n_tex)},
            {"analyze_ms", ms_sum / static_cast<double>(n)},
            {"first_analyze_ms", first_ms},
            {"analyze_threads", analyzer.threads()},
            {"analyze_reps", a.reps},
            {"stage_ms",
             {{"moments", stage_sum[0] / static_cast<double>(n)}, {"hsl", stage_sum[1] / static_cast<double>(n)},
              {"threshold", stage_sum[2] / static_cast<double>(n)}, {"filtering", stage_sum[3] / static_cast<double>(n)},
              {"polygon_px", stage_sum[4] / static_cast<double>(n)}}},
            {"free_fraction_max_err", ff_err_max},
            {"frames", n},
            {"camera", a.camera},
            {"per_texture", per_texture},
            {"targets", {{"calib_floor_err_m", "< 0.01"}, {"mask_iou", ">= 0.95"}, {"polygon_iou", ">= 0.80"},
                         {"analyze_ms", "< 5 (one thread)"}}}};
  const std::string text = j.dump(2) + "\n";
  std::fputs(text.c_str(), stdout);
  if (!a.json_path.empty()) writeFileAtomically(a.json_path, text);
  return 0;
}

}  // namespace

void addFloorcamAnalysisCommands(CLI::App& group, FloorcamAction& action) {
  auto aa = std::make_shared<AnalyzeArgs>();
  CLI::App* an = group.add_subcommand("analyze", "Finds the free floor in one image (paper 2.2).");
  an->footer(
      "Moment image (eq. 9), HSL of the new image (the window means), dynamic threshold from the floor\n"
      "sample square (64 x 64 px at the bottom centre) with the filter of eq. 10, filtering, the free\n"
      "region holding the sample and its outline mapped to the floor (eqs. 7-8). Outputs in DIR:\n"
      "  mask.png       8-bit, 255 = free floor, 0 = anything else, the image's size\n"
      "  analysis.json  free_fraction, analyze_ms (moments, HSL, threshold, polygon; no file I/O; the\n"
      "                 image analyzed a second time with the workspace sized: first_analyze_ms is\n"
      "                 the cold first run), stage_ms, free_floor_polygon (robot frame, metres; rays\n"
      "                 clipped to 10 m), polygon_px, floor_sample (the threshold's statistics)\n"
      "  moments.png    the sum of the 4th moments, log scale\n"
      "  overlay.png    the image, free floor tinted green, the polygon red, the sample square blue\n"
      "Errors (nothing written): an unreadable, empty, truncated, grey or 16-bit image, an image of\n"
      "another size than the calibration, a calibration file with a missing or non-numeric key.");
  an->add_option("IMAGE", aa->image, "8-bit colour image (PNG, JPEG), the calibration's size")->required();
  an->add_option("--calib", aa->calib, "CALIB.yaml (CAMERA.md section 1)")->required();
  an->add_option("--out", aa->out, "output directory (created)")->required();
  an->add_option("--reps", aa->reps, "timed analyses after the cold first one (analyze_ms: the fastest)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  addAnalysisOptions(*an, aa->options, aa->dense, aa->cli);
  an->callback([aa, &action] { action = [aa] { return runAnalyze(*aa); }; });

  auto ma = std::make_shared<MapArgs>();
  CLI::App* mp = group.add_subcommand("map", "Builds the vote grid (paper 2.3) from a drive of frames.");
  mp->footer(
      "Each frame's free-floor mask (as analyze) projected on the floor at its pose: every sampled image\n"
      "column is a ray voted free up to its first obstacle pixel, whose floor point (the obstacle's\n"
      "contact with the floor) is voted occupied.\n"
      "POSES.txt: one 'image_name x y theta' line per frame (the robot pose in the map frame; m, m, rad;\n"
      "'#' comments), image_name relative to FRAMES_DIR.\n"
      "Outputs in DIR: map.yaml + map.pgm (ROS map_server), map.png (the map with the path),\n"
      "report.json (frames, rays, hits, cell counts, per-frame free_fraction and analyze_ms).");
  mp->add_option("FRAMES_DIR", ma->frames, "directory of the frames named in POSES.txt")->required();
  mp->add_option("--calib", ma->calib, "CALIB.yaml")->required();
  mp->add_option("--poses", ma->poses, "POSES.txt")->required();
  mp->add_option("--out", ma->out, "output directory (created)")->required();
  ma->resolution = mp->add_option("--resolution", ma->grid.resolution, "cell side, metres (vote_grid.resolution)")->capture_default_str();
  ma->column_step = mp->add_option("--column-step", ma->mapping.column_step_px, "every n-th image column is a ray")->capture_default_str();
  ma->max_range = mp->add_option("--max-range", ma->mapping.max_range_m, "floor farther than this (m) is not mapped")
      ->capture_default_str();
  mp->add_option("--png-scale", ma->scale, "map.png pixels per cell")->capture_default_str();
  addAnalysisOptions(*mp, ma->options, ma->dense, ma->cli);
  mp->callback([ma, &action] { action = [ma] { return runMap(*ma); }; });

  auto ea = std::make_shared<EvaluateArgs>();
  CLI::App* ev = group.add_subcommand("evaluate", "Renders, calibrates, analyzes and maps; scores against the truth.");
  ev->footer(
      "For each of the renderer's five floor textures: a calibration sequence of the white square is\n"
      "rendered, the square detected and the camera calibrated (calib_floor_err_m: the largest floor\n"
      "error of CAMERA.md's acceptance, floor points within 2 m ahead); frames with three random boxes are\n"
      "analyzed (mask_iou against the true free floor; polygon_iou: the polygon drawn through the true\n"
      "calibration against the true region holding the sample, holes filled) and mapped with the\n"
      "estimated and with the true masks (grid_iou: free cells of the two vote grids). analyze_ms: the\n"
      "mean over frames of each frame's fastest of --reps analyses at --threads (stage_ms: its parts);\n"
      "first_analyze_ms: the cold first analysis. Prints JSON with the means (and per texture); --json\n"
      "also writes it.");
  ev->add_option("--json", ea->json_path, "also write the JSON here");
  ev->add_option("--frames", ea->frames_per_texture, "frames per texture")->capture_default_str();
  ev->add_option("--seed", ea->seed, "texture and box seed")->capture_default_str();
  ev->add_option("--threads", ea->threads, "threads of the moment kernel (0: all cores)")->capture_default_str();
  ev->add_option("--reps", ea->reps, "analyses per frame; analyze_ms is the mean of each frame's fastest")
      ->capture_default_str();
  ev->add_option("--camera", ea->camera, "camera preset: default, wide or tele")->capture_default_str();
  ev->callback([ea, &action] { action = [ea] { return runEvaluate(*ea); }; });
}

}  // namespace selfloc::cli
