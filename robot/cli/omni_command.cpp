#include "robot/cli/omni_command.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "engine/error.h"
#include "robot/config/frontends.h"
#include "robot/io/atomic_file.h"
#include "sensors/omni/edge_scoring.h"
#include "sensors/omni/mirror_model.h"
#include "sensors/omni/radial_edges.h"
#include "sensors/sim/omni_drive.h"
#include "sensors/sim/omni_plan.h"
#include "sensors/sim/omni_render.h"

namespace selfloc::cli {

// `omni tracks` and `omni localize` are registered by registerOmniLocalizeCommands, defined in
// robot/cli/omni_localize_command.cpp. (A weak default here was dropped: in a static library it satisfied
// the reference, so the linker never pulled the real definition in.)

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

cv::Mat readImage(const std::string& path) {
  cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
  if (img.empty()) throw IoError("cannot read image " + path);
  return img;
}

// `cone` / `multipart`: CAMERA.md's example sensors; anything else is a MIRROR.yaml.
omni::OmniSensor sensorOf(const std::string& mirror) {
  if (mirror == "cone") return omni::exampleConeSensor();
  if (mirror == "multipart") return omni::exampleMultipartSensor();
  return omni::readMirrorYaml(mirror);
}

double wrapDeg(double rad) {
  double d = radToDeg(wrapAngle(rad));
  return d <= -180.0 ? d + 360.0 : d;
}

std::string edgesJson(const std::vector<omni::RadialEdge>& edges, double ms) {
  nlohmann::json j;
  j["edges"] = nlohmann::json::array();
  for (const auto& e : edges) {
    nlohmann::json o;
    o["azimuth_deg"] = wrapDeg(e.azimuth_rad);
    o["distance_m"] = e.distance_m ? nlohmann::json(*e.distance_m) : nlohmann::json(nullptr);
    o["strength"] = e.strength;
    o["contact_rho_px"] = e.contact_rho_px;
    j["edges"].push_back(o);
  }
  j["ms"] = ms;
  return j.dump(1) + "\n";
}

int runEdges(const std::string& image_path, const std::string& mirror_path, const std::string& out,
             const std::string& config_path) {
  const config::Configuration cfg = config::configurationOrDefaults(config_path);
  const omni::OmniSensor sensor = omni::readMirrorYaml(mirror_path);
  const cv::Mat image = readImage(image_path);
  omni::checkImageSize(sensor, image.cols, image.rows, image_path);
  const omni::RadialEdgeDetector detector(sensor, config::frontEnds(cfg).omni.edges);
  const auto t0 = Clock::now();
  const auto edges = detector.detect(image);
  const double ms = msSince(t0);
  writeFileAtomically(out, edgesJson(edges, ms));
  config::writeConfigurationBeside(out, cfg);
  return 0;
}

struct SimulateArgs {
  std::string plan, mirror = "cone", out;
  sim::OmniDriveOptions drive;
  sim::OmniRenderOptions render;
};

std::string poseLine(double t, const Pose2& p) { return fmt::format("{:.3f} {:.6f} {:.6f} {:.6f}\n", t, p.x, p.y, p.theta); }

int runSimulate(const SimulateArgs& a) {
  const sim::OmniPlan plan = a.plan.empty() ? sim::twoRoomOmniPlan() : sim::readOmniPlan(a.plan);
  const omni::OmniSensor sensor = sensorOf(a.mirror);
  sensor.validate();
  const sim::OmniDrive drive = sim::planOmniDrive(plan, a.drive);
  // Everything goes to a sibling temporary directory, renamed over DIR at the end.
  const fs::path out(a.out);
  const fs::path tmp = out.string() + ".tmp";
  std::error_code ec;
  fs::remove_all(tmp, ec);
  if (!fs::create_directories(tmp / "frames", ec) && ec) throw IoError("cannot create " + (tmp / "frames").string());
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream f(tmp / name);
    f << text;
    if (!f) throw IoError("cannot write " + (tmp / name).string());
  };
  write("mirror.yaml", omni::formatMirrorYaml(sensor));
  write("plan.txt", sim::formatOmniPlan(plan));
  std::string odo = "# t x y theta: dead-reckoned, odometry frame (noisy increments)\n";
  std::string truth = "# t x y theta: true pose, map frame (not an input of omni localize)\n";
  for (std::size_t k = 0; k < drive.truth.size(); ++k) {
    odo += poseLine(drive.t_s[k], drive.odometry[k]);
    truth += poseLine(drive.t_s[k], drive.truth[k]);
  }
  write("odometry.txt", odo);
  write("truth.txt", truth);
  write("initial_pose.txt", fmt::format("# x y theta: true pose at the first frame, map frame\n{:.6f} {:.6f} {:.6f}\n",
                                        drive.truth[0].x, drive.truth[0].y, drive.truth[0].theta));
  std::string lm = "# x y: every vertical edge of the environment, map frame\n";
  for (const auto& e : plan.verticalEdges()) lm += fmt::format("{:.6f} {:.6f}\n", e.xy.x(), e.xy.y());
  write("landmarks.txt", lm);
  std::string et =
      "# frame landmark azimuth_deg distance_m contrast rho_min_px rho_max_px imaged_px contact_imaged "
      "contact_rho_px eligible x y\n";
  for (std::size_t k = 0; k < drive.truth.size(); ++k) {
    const sim::OmniFrame f = sim::renderOmniFrame(plan, sensor, drive.truth[k], a.render, a.drive.seed * 100003 + k);
    const fs::path png = tmp / "frames" / fmt::format("{:06d}.png", k);
    if (!cv::imwrite(png.string(), f.image)) throw IoError("cannot write " + png.string());
    const auto eligible = sim::eligibleEdges(f.edges);
    for (std::size_t i = 0; i < f.edges.size(); ++i) {
      const auto& e = f.edges[i];
      et += fmt::format("{} {} {:.5f} {:.5f} {:.2f} {:.3f} {:.3f} {:.2f} {} {:.4f} {} {:.6f} {:.6f}\n", k, e.landmark,
                        wrapDeg(e.azimuth_rad), e.distance_m, e.contrast, e.rho_min_px, e.rho_max_px,
                        e.imaged_length_px, e.contact_imaged ? 1 : 0, e.contact_rho_px, eligible[i] ? 1 : 0,
                        e.world_xy.x(), e.world_xy.y());
    }
    std::fprintf(stderr, "\romni simulate: frame %zu/%zu", k + 1, drive.truth.size());
  }
  std::fprintf(stderr, "\n");
  write("edges_truth.txt", et);
  if (fs::exists(out)) fs::remove_all(out);
  fs::rename(tmp, out, ec);
  if (ec) throw IoError("cannot rename " + tmp.string() + " to " + out.string() + ": " + ec.message());
  return 0;
}

struct BenchArgs {
  std::string plan, mirror = "cone", json, details;
  int frames = 10;
  std::uint64_t seed = 1;
  sim::OmniRenderOptions render;
};

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

int runBench(const BenchArgs& a) {
  if (a.frames < 1) throw InvalidArgument("--frames must be >= 1");
  cv::setNumThreads(1);  // the figure is per frame on one thread
  const sim::OmniPlan plan = a.plan.empty() ? sim::twoRoomOmniPlan() : sim::readOmniPlan(a.plan);
  const omni::OmniSensor sensor = sensorOf(a.mirror);
  const omni::RadialEdgeDetector detector(sensor);
  const auto poses = sim::randomFreePoses(plan, a.frames, a.seed);
  omni::EdgeScore total;
  std::vector<double> ms;
  std::string details =
      "# frame landmark eligible contrast true_azimuth_deg azimuth_error_deg true_distance_m distance_m "
      "rel_error true_contact_rho_px contact_rho_px strength (matched edges whose contact is imaged within 2 m)\n";
  for (int k = 0; k < a.frames; ++k) {
    const sim::OmniFrame f = sim::renderOmniFrame(plan, sensor, poses[k], a.render, a.seed * 7919 + k);
    std::vector<omni::RadialEdge> edges;
    double best = 1e300;
    for (int rep = 0; rep < 5; ++rep) {  // the fastest of 5: the host is shared
      const auto t0 = Clock::now();
      edges = detector.detect(f.image);
      best = std::min(best, msSince(t0));
    }
    ms.push_back(best);
    const omni::EdgeScore score = omni::scoreEdges(edges, f.edges);
    const auto eligible = sim::eligibleEdges(f.edges);
    for (const auto& m : score.matches) {
      const auto& t = f.edges[static_cast<std::size_t>(m.truth)];
      const auto& e = edges[static_cast<std::size_t>(m.reported)];
      if (!t.contact_imaged || t.distance_m > 2.0) continue;
      details += fmt::format("{} {} {} {:.1f} {:.3f} {:.4f} {:.4f} {} {} {:.3f} {:.3f} {:.1f}\n", k, t.landmark,
                             eligible[static_cast<std::size_t>(m.truth)] ? 1 : 0, t.contrast, wrapDeg(t.azimuth_rad),
                             radToDeg(wrapAngle(e.azimuth_rad - t.azimuth_rad)), t.distance_m,
                             e.distance_m ? fmt::format("{:.4f}", *e.distance_m) : std::string("null"),
                             e.distance_m ? fmt::format("{:.4f}", (*e.distance_m - t.distance_m) / t.distance_m)
                                          : std::string("inf"),
                             t.contact_rho_px, e.contact_rho_px, e.strength);
    }
    total.add(score);
    std::fprintf(stderr, "\romni bench: frame %d/%d", k + 1, a.frames);
  }
  std::fprintf(stderr, "\n");
  nlohmann::json j;
  j["mirror"] = a.mirror;
  j["frames"] = a.frames;
  j["eligible"] = total.eligible;
  j["reported"] = total.reported;
  j["recall"] = total.recall();
  j["precision"] = total.precision();
  j["median_azimuth_error_deg"] = total.medianAzimuthErrorDeg();
  j["median_distance_error_within_2m"] = total.medianDistanceRelError();
  j["distance_errors_within_2m"] = total.distance_rel_errors.size();
  j["median_distance_error_within_2m_eligible"] = total.medianEligibleDistanceRelError();
  j["detect_ms_median"] = median(ms);
  j["detect_ms_max"] = *std::max_element(ms.begin(), ms.end());
  j["threads"] = 1;
  std::printf("%s\n", j.dump(1).c_str());
  if (!a.json.empty()) writeFileAtomically(a.json, j.dump(1) + "\n");
  if (!a.details.empty()) writeFileAtomically(a.details, details);
  return 0;
}

void addRenderOptions(CLI::App* c, sim::OmniRenderOptions& r) {
  c->add_option("--noise", r.noise_sigma, "image noise, grey levels (Gaussian, per channel)")->capture_default_str();
  c->add_option("--supersample", r.supersample, "n x n samples in pixels that straddle surfaces")->capture_default_str();
  c->add_option("--texture", r.texture_amplitude, "texture amplitude of walls and floor, grey levels")->capture_default_str();
  c->add_option("--robot-radius", r.robot_radius_m, "radius of the robot's top plate under the mirror, m")->capture_default_str();
}

}  // namespace

int runOmniCommand(int argc, char** argv) {
  CLI::App app{"The omnidirectional camera (paper section 3; interface: CAMERA.md section 2)", "selfloc omni"};
  app.require_subcommand(1);

  std::string image, mirror, json, edges_config;
  auto* edges = app.add_subcommand("edges",
      "Vertical edges of one image as radial lines. Writes OUT: {\"edges\": [{\"azimuth_deg\" (robot frame, "
      "counter-clockwise from forward, (-180, 180]), \"distance_m\" (from the mirror axis to the edge's floor "
      "contact, null when the contact is not imaged), \"strength\", \"contact_rho_px\"}], \"ms\" (detection "
      "wall time, without file I/O)}");
  edges->add_option("IMAGE", image, "8-bit colour image of the mirror file's size")->required();
  edges->add_option("--mirror", mirror, "MIRROR.yaml (CAMERA.md section 2)")->required();
  edges->add_option("--json", json, "output JSON file (and the configuration beside it: FILE.config.yaml)")->required();
  edges->add_option("--config", edges_config,
                    "YAML configuration (section omni.edges; robot/config/defaults.yaml lists every key)");

  SimulateArgs sa;
  auto* simulate = app.add_subcommand("simulate",
      "Render a drive through PLAN (default: two rooms joined by two doors) into DIR: mirror.yaml, "
      "frames/NNNNNN.png, odometry.txt (t x y theta, noisy), landmarks.txt (x y), initial_pose.txt (x y theta), "
      "and the truth apart: truth.txt (t x y theta), edges_truth.txt (every visible vertical edge per frame), "
      "plan.txt");
  simulate->add_option("PLAN", sa.plan, "omni plan file (sensors/sim/omni_plan.h); default: the built-in two rooms");
  simulate->add_option("--mirror", sa.mirror, "cone | multipart (CAMERA.md's example sensors) | a MIRROR.yaml")->capture_default_str();
  simulate->add_option("--out", sa.out, "output directory (replaced)")->required();
  simulate->add_option("--frames", sa.drive.frames, "frames along the waypoints")->capture_default_str();
  simulate->add_option("--period", sa.drive.frame_period_s, "seconds between frames")->capture_default_str();
  simulate->add_option("--odometry-scale-error", sa.drive.odometry_scale_error, "relative error of travelled lengths")->capture_default_str();
  simulate->add_option("--odometry-yaw-drift", sa.drive.odometry_yaw_drift_rad_per_m, "heading drift, rad per metre")->capture_default_str();
  simulate->add_option("--seed", sa.drive.seed, "seed of the odometry and image noise")->capture_default_str();
  simulate->add_option("--carried-at", sa.drive.carried_at,
                       "kidnap: before this frame the robot is carried ahead along the route, unseen by the odometry "
                       "(0: never)")->capture_default_str();
  simulate->add_option("--carried-frames", sa.drive.carried_frames, "how far it is carried, in frames of the route")
      ->capture_default_str();
  addRenderOptions(simulate, sa.render);

  BenchArgs ba;
  auto* bench = app.add_subcommand("bench",
      "CAMERA.md's acceptance of `omni edges` on FRAMES rendered frames at random poses in PLAN: recall of "
      "eligible edges, precision, median azimuth error, median distance error within 2 m, and the detection "
      "time per frame on one thread (fastest of 5 runs). Prints JSON.");
  bench->add_option("PLAN", ba.plan, "omni plan file; default: the built-in two rooms");
  bench->add_option("--mirror", ba.mirror, "cone | multipart | a MIRROR.yaml")->capture_default_str();
  bench->add_option("--frames", ba.frames, "rendered frames")->capture_default_str();
  bench->add_option("--seed", ba.seed, "seed of the poses and noise")->capture_default_str();
  bench->add_option("--json", ba.json, "also write the figures here");
  bench->add_option("--details", ba.details,
                    "write one line per matched edge whose floor contact is imaged within 2 m: its true and detected "
                    "azimuth, distance and contact radius");
  addRenderOptions(bench, ba.render);

  // ---- ROOM FOR omniloc: `omni tracks`, `omni localize` ----
  const std::vector<OmniSubcommand> extra = registerOmniLocalizeCommands(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (edges->parsed()) return runEdges(image, mirror, json, edges_config);
  if (simulate->parsed()) return runSimulate(sa);
  if (bench->parsed()) return runBench(ba);
  for (const auto& x : extra)
    if (x.app->parsed()) return x.run();
  return 2;
}

}  // namespace selfloc::cli
