#include "robot/cli/omni_localize_command.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <numbers>
#include <optional>

#include "engine/error.h"
#include "robot/config/frontends.h"
#include "robot/io/atomic_file.h"
#include "robot/cli/omni_command.h"
#include "robot/cli/progress.h"
#include "sensors/omni/mirror_model.h"
#include "sensors/omni/radial_edges.h"

namespace selfloc::cli {

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// The detector on the drive's frames: the mirror read once, each frame decoded and checked for size.
EdgeSource detectorSource(const omni::DriveDir& drive, const omni::RadialEdgeOptions& options) {
  auto det = std::make_shared<omni::RadialEdgeDetector>(omni::readMirrorYaml(drive.mirror_path), options);
  return [det, &drive](std::size_t k, double& detect_ms) {
    const std::string& path = drive.frames[k];
    const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
    if (img.empty()) throw IoError("cannot read image " + path);
    omni::checkImageSize(det->sensor(), img.cols, img.rows, path);
    const auto t0 = Clock::now();
    const auto edges = det->detect(img);
    detect_ms = msSince(t0);
    std::vector<omni::EdgeObservation> out;
    out.reserve(edges.size());
    for (const auto& e : edges) out.push_back({e.azimuth_rad, e.distance_m, e.strength});
    return out;
  };
}

// A bright, distinct colour per track id (golden-ratio hue steps), BGR.
cv::Scalar trackColour(int id) {
  const double h = std::fmod(0.61803398875 * id, 1.0) * 180.0;
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(h, 220, 230)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
  return {double(c[0]), double(c[1]), double(c[2])};
}

}  // namespace

OmniLocalizeRun localizeDrive(const omni::DriveDir& drive, const EdgeSource& edges,
                              const omni::OmniLocalizerOptions& options, bool progress) {
  omni::OmniLocalizer loc(drive.landmarks, drive.initial_pose, options);
  OmniLocalizeRun run;
  std::optional<ProgressBar> bar;
  if (progress) bar.emplace("omni localize", drive.frames.size());
  double detect_ms = 0.0, track_ms = 0.0;
  for (std::size_t k = 0; k < drive.frames.size(); ++k) {
    double dms = 0.0;
    const auto z = edges(k, dms);
    detect_ms += dms;
    const auto t0 = Clock::now();
    const omni::OmniFrameResult r = loc.step(drive.odometry[k].t, drive.odometry[k].pose, z);
    track_ms += msSince(t0);
    run.t.push_back(drive.odometry[k].t);
    run.poses.push_back(r.pose);
    run.frames.push_back(r);
    if (bar) bar->update(k + 1);
  }
  if (bar) bar->finish();
  const double n = static_cast<double>(std::max<std::size_t>(1, drive.frames.size()));
  run.detect_ms_per_frame = detect_ms / n;
  run.track_ms_per_frame = track_ms / n;
  return run;
}

std::string localizeJson(const OmniLocalizeRun& run) {
  nlohmann::json j;
  j["poses"] = nlohmann::json::array();
  j["frames"] = nlohmann::json::array();
  for (std::size_t k = 0; k < run.poses.size(); ++k) {
    const Pose2& p = run.poses[k];
    j["poses"].push_back({run.t[k], p.x, p.y, p.theta});
    const auto& f = run.frames[k];
    j["frames"].push_back({{"detections", f.detections}, {"tracks", f.tracks}, {"associated", f.associated},
                           {"used", f.used}, {"lost", f.lost}, {"relocalized", f.relocalized},
                           {"sigma_xy_m", std::sqrt(std::max(0.0, 0.5 * (f.cov(0, 0) + f.cov(1, 1))))},
                           {"sigma_theta_rad", std::sqrt(std::max(0.0, f.cov(2, 2)))}});
  }
  j["ms_per_frame"] = run.detect_ms_per_frame + run.track_ms_per_frame;
  j["detect_ms_per_frame"] = run.detect_ms_per_frame;
  j["track_ms_per_frame"] = run.track_ms_per_frame;
  return j.dump(1) + "\n";
}

std::vector<omni::EdgeTrack> trackDrive(const omni::DriveDir& drive, const EdgeSource& edges,
                                        const omni::EdgeTrackerOptions& options, bool progress) {
  omni::EdgeTrackerOptions o = options;
  o.keep_finished = true;
  omni::EdgeTracker tracker(o);
  std::optional<ProgressBar> bar;
  if (progress) bar.emplace("omni tracks", drive.frames.size());
  for (std::size_t k = 0; k < drive.frames.size(); ++k) {
    double dms = 0.0;
    tracker.step(k, drive.odometry[k].t, drive.odometry[k].pose, edges(k, dms));
    if (bar) bar->update(k + 1);
  }
  if (bar) bar->finish();
  std::vector<omni::EdgeTrack> out = tracker.finished();
  for (const auto& tr : tracker.tracks())
    if (tr.confirmed) out.push_back(tr);
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  return out;
}

std::vector<unsigned char> drawTracksPng(const std::vector<omni::EdgeTrack>& tracks, double t0, double t1,
                                         int width, int height) {
  if (width < 200 || height < 150) throw InvalidArgument("the tracks figure must be at least 200 x 150 px");
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 60, right = 15, top = 15, bottom = 40;
  const double span = std::max(t1 - t0, 1e-9);
  auto X = [&](double t) { return left + (t - t0) / span * (width - left - right); };
  auto Y = [&](double az_deg) { return top + (180.0 - az_deg) / 360.0 * (height - top - bottom); };
  const cv::Scalar grid(220, 220, 220), ink(40, 40, 40);
  for (int a = -180; a <= 180; a += 45) {
    const int y = static_cast<int>(std::lround(Y(a)));
    cv::line(img, {left, y}, {width - right, y}, grid, 1);
    cv::putText(img, std::to_string(a), {5, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, ink, 1, cv::LINE_AA);
  }
  const int nticks = 8;
  for (int i = 0; i <= nticks; ++i) {
    const double t = t0 + span * i / nticks;
    const int x = static_cast<int>(std::lround(X(t)));
    cv::line(img, {x, top}, {x, height - bottom}, grid, 1);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f", t);
    cv::putText(img, buf, {x - 10, height - bottom + 15}, cv::FONT_HERSHEY_SIMPLEX, 0.4, ink, 1, cv::LINE_AA);
  }
  cv::putText(img, "time (s)", {width / 2 - 25, height - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.45, ink, 1, cv::LINE_AA);
  cv::putText(img, "azimuth (deg)", {left + 5, top + 12}, cv::FONT_HERSHEY_SIMPLEX, 0.45, ink, 1, cv::LINE_AA);
  cv::rectangle(img, {left, top}, {width - right, height - bottom}, ink, 1);
  for (const auto& tr : tracks) {
    const cv::Scalar c = trackColour(tr.id);
    for (std::size_t i = 0; i < tr.history.size(); ++i) {
      const auto& h = tr.history[i];
      const cv::Point2d p(X(h.t), Y(radToDeg(h.azimuth_rad)));
      cv::circle(img, p, 2, c, cv::FILLED, cv::LINE_AA);
      if (i == 0) continue;
      const auto& g = tr.history[i - 1];
      // No line across the +-180 deg seam.
      if (std::abs(h.azimuth_rad - g.azimuth_rad) > std::numbers::pi) continue;
      cv::line(img, cv::Point2d(X(g.t), Y(radToDeg(g.azimuth_rad))), p, c, 1, cv::LINE_AA);
    }
    if (!tr.history.empty()) {
      const auto& f = tr.history.front();
      cv::putText(img, std::to_string(tr.id),
                  cv::Point(cvRound(X(f.t) + 3), cvRound(Y(radToDeg(f.azimuth_rad)) - 3)),
                  cv::FONT_HERSHEY_SIMPLEX, 0.35, c, 1, cv::LINE_AA);
    }
  }
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", img, png)) throw IoError("cannot encode the tracks figure as PNG");
  return png;
}

namespace {

struct TracksArgs {
  std::string dir, out, json;
  int width = 1200, height = 700;
  std::string config;
};

struct LocalizeArgs {
  std::string dir, out, truth;
  bool no_distance = false;
  double bearing_sigma_deg = radToDeg(omni::OmniLocalizerOptions{}.bearing_sigma_rad);
  std::string config;
  CLI::Option *no_distance_opt = nullptr, *bearing_sigma_opt = nullptr;
};

const char* kConfigHelp =
    "YAML configuration (section omni: edges and localizer; robot/config/defaults.yaml lists every key); the "
    "options given here override it";

const char* kDirHelp = "drive directory (mirror.yaml, frames/NNNNNN.png, odometry.txt, landmarks.txt, initial_pose.txt)";

CLI::App* addTracks(CLI::App& parent, TracksArgs& a) {
  auto* c = parent.add_subcommand(
      "tracks",
      "Track the radial edges of a drive over time (paper section 3.3) and draw Figure 10: the azimuth of "
      "every confirmed track against time, one colour per track, labelled with its id. Writes OUT (PNG) and "
      "with --json the tracks as [{\"id\", \"points\": [[t, azimuth_deg], ...]}].");
  c->add_option("DIR", a.dir, kDirHelp)->required();
  c->add_option("--out", a.out, "the figure, PNG")->required();
  c->add_option("--json", a.json, "also the tracks as JSON");
  c->add_option("--width", a.width, "figure width, px")->capture_default_str();
  c->add_option("--height", a.height, "figure height, px")->capture_default_str();
  c->add_option("--config", a.config, kConfigHelp);
  return c;
}

CLI::App* addLocalize(CLI::App& parent, LocalizeArgs& a) {
  auto* c = parent.add_subcommand(
      "localize",
      "Self-localization with the omnidirectional sensor (paper section 3.3): the robot's map pose at every "
      "frame of a drive, from the radial edges of each frame (tracked over time by a Kalman filter on their "
      "azimuth, associated to the map's vertical edges by bearing and distance, Mahalanobis-gated, ambiguous "
      "ones rejected) and the odometry, in a pose EKF starting at initial_pose.txt. Writes OUT (JSON): "
      "\"poses\" [[t, x, y, theta], ...] one per frame, the estimate from the frames up to and including it; "
      "\"ms_per_frame\" (detection + tracking), \"detect_ms_per_frame\", \"track_ms_per_frame\"; "
      "\"frames\" [{detections, tracks, associated, used, sigma_xy_m, sigma_theta_rad}]; with --truth also "
      "\"errors\" {median_position_m, median_heading_deg, max_position_m}.");
  c->add_option("DIR", a.dir, kDirHelp)->required();
  c->add_option("--json", a.out, "output JSON")->required();
  c->add_option("--truth", a.truth, "true poses `t x y theta` per frame (omni simulate's truth.txt): report the errors");
  a.no_distance_opt = c->add_flag("--no-distance", a.no_distance, "correct the pose with bearings only (floor distances still associate)");
  a.bearing_sigma_opt = c->add_option("--bearing-sigma-deg", a.bearing_sigma_deg, "azimuth noise of an edge in the pose update, deg")
      ->capture_default_str();
  c->add_option("--config", a.config, std::string(kConfigHelp) + " (the resolved one: OUT.config.yaml)");
  return c;
}

int doTracks(const TracksArgs& a) {
  const config::Configuration cfg = config::configurationOrDefaults(a.config);
  const config::OmniSection& sec = config::frontEnds(cfg).omni;
  const omni::DriveDir drive = omni::readDriveDir(a.dir);
  const auto tracks = trackDrive(drive, detectorSource(drive, sec.edges), sec.localizer.tracker, true);
  const auto png = drawTracksPng(tracks, drive.odometry.front().t, drive.odometry.back().t, a.width, a.height);
  if (!a.json.empty()) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& tr : tracks) {
      nlohmann::json pts = nlohmann::json::array();
      for (const auto& h : tr.history) pts.push_back({h.t, radToDeg(h.azimuth_rad)});
      j.push_back({{"id", tr.id}, {"points", pts}});
    }
    writeFileAtomically(a.json, j.dump(1) + "\n");
  }
  writeFileAtomically(a.out, std::string(png.begin(), png.end()));
  std::fprintf(stderr, "omni tracks: %zu frames, %zu confirmed tracks -> %s\n", drive.frames.size(), tracks.size(),
               a.out.c_str());
  return 0;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

int doLocalize(const LocalizeArgs& a) {
  // The file's omni section is the base; --no-distance and --bearing-sigma-deg, when given, win.
  config::Configuration cfg = config::configurationOrDefaults(a.config);
  config::OmniSection& sec = config::frontEnds(cfg).omni;
  if (a.no_distance_opt && a.no_distance_opt->count()) sec.localizer.use_distance = !a.no_distance;
  if (a.bearing_sigma_opt && a.bearing_sigma_opt->count()) sec.localizer.bearing_sigma_rad = degToRad(a.bearing_sigma_deg);
  const omni::OmniLocalizerOptions o = sec.localizer;
  o.validate();
  const omni::DriveDir drive = omni::readDriveDir(a.dir);
  std::vector<omni::OdometryRecord> truth;
  if (!a.truth.empty()) {
    truth = omni::readOdometryFile(a.truth);  // the same `t x y theta` layout
    if (truth.size() != drive.frames.size())
      throw ParseError(a.truth, 0, "has " + std::to_string(truth.size()) + " poses for " +
                                       std::to_string(drive.frames.size()) + " frames");
  }
  const OmniLocalizeRun run = localizeDrive(drive, detectorSource(drive, sec.edges), o, true);
  nlohmann::json j = nlohmann::json::parse(localizeJson(run));
  if (!truth.empty()) {
    std::vector<double> pos, rot;
    for (std::size_t k = 0; k < truth.size(); ++k) {
      const PoseError e = poseError(truth[k].pose, run.poses[k]);
      pos.push_back(e.trans);
      rot.push_back(radToDeg(e.rot));
    }
    j["errors"] = {{"median_position_m", median(pos)},
                   {"median_heading_deg", median(rot)},
                   {"max_position_m", *std::max_element(pos.begin(), pos.end())}};
    std::fprintf(stderr, "omni localize: median position error %.4f m, median heading error %.3f deg\n",
                 median(pos), median(rot));
  }
  writeFileAtomically(a.out, j.dump(1) + "\n");
  config::writeConfigurationBeside(a.out, cfg);
  std::fprintf(stderr, "omni localize: %zu frames, %.2f ms/frame (detection %.2f, tracking %.3f) -> %s\n",
               run.poses.size(), run.detect_ms_per_frame + run.track_ms_per_frame, run.detect_ms_per_frame,
               run.track_ms_per_frame, a.out.c_str());
  return 0;
}

// A subcommand on its own (argv[0] its word), for callers outside the omni group.
template <class Args, class Add, class Do>
int runAlone(int argc, char** argv, Add add, Do run) {
  CLI::App app{"selfloc omni", "selfloc omni"};
  Args a;
  CLI::App* sub = add(app, a);
  app.require_subcommand(1);
  std::vector<std::string> args;
  for (int i = argc - 1; i >= 0; --i) args.emplace_back(argv[i]);  // CLI11 takes them reversed
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return sub->parsed() ? run(a) : 2;
}

}  // namespace

std::vector<OmniSubcommand> registerOmniLocalizeCommands(CLI::App& omni) {
  auto tracks = std::make_shared<TracksArgs>();
  auto localize = std::make_shared<LocalizeArgs>();
  return {{addTracks(omni, *tracks), [tracks] { return doTracks(*tracks); }},
          {addLocalize(omni, *localize), [localize] { return doLocalize(*localize); }}};
}

int runOmniTracks(int argc, char** argv) { return runAlone<TracksArgs>(argc, argv, addTracks, doTracks); }
int runOmniLocalize(int argc, char** argv) { return runAlone<LocalizeArgs>(argc, argv, addLocalize, doLocalize); }

}  // namespace selfloc::cli
