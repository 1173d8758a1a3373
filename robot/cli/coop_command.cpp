#include "robot/cli/coop_command.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>
#include <thread>

#include "engine/cooperative/centralized_filter.h"
#include "engine/cooperative/distributed_filter.h"
#include "engine/error.h"
#include "robot/config/frontends.h"
#include "robot/io/atomic_file.h"
#include "robot/coop/coop_plot.h"
#include "robot/coop/dds_robot.h"
#include "robot/coop/hall_scenario.h"
#include "sensors/sim/floor_plan.h"
#include "sensors/sim/laser_sim.h"

namespace selfloc {
namespace {

using namespace coop;
using Clock = std::chrono::steady_clock;
using json = nlohmann::ordered_json;

const Bgr kPalette[] = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44}, {40, 39, 214}, {189, 103, 148},
                        {75, 86, 140},  {194, 119, 227}, {127, 127, 127}, {34, 189, 188}, {207, 190, 23}};

std::string machine() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto c = line.find(':');
      if (c != std::string::npos) return line.substr(c + 2) + ", " + std::to_string(std::thread::hardware_concurrency()) + " cores";
    }
  return std::to_string(std::thread::hardware_concurrency()) + " cores";
}

void writeJson(const std::string& path, const json& j) {
  writeFileAtomically(path, j.dump(2) + "\n");
  std::printf("wrote %s\n", path.c_str());
}

json matrixJson(const Mat3& m) {
  json a = json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a.push_back(m(r, c));
  return a;
}

// Least-squares slope of log y against log x: the exponent of y ~ x^e.
double fittedExponent(const std::vector<double>& x, const std::vector<double>& y) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double m = static_cast<double>(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double lx = std::log(x[k]), ly = std::log(y[k]);
    sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly;
  }
  return (m * sxy - sx * sy) / (m * sxx - sx * sx);
}

double positionRmse(const std::vector<PoseVec>& est, const std::vector<PoseVec>& truth) {
  double s = 0;
  for (std::size_t k = 0; k < est.size(); ++k) s += (est[k] - truth[k]).head<2>().squaredNorm();
  return std::sqrt(s / static_cast<double>(est.size()));
}

void addHallOptions(CLI::App* c, HallOptions& h, bool robots_required, int max_robots) {
  auto* r = c->add_option("--robots", h.robots, "number of robots n")->check(CLI::Range(1, max_robots));
  if (robots_required) r->required();
  c->add_option("--steps", h.steps, "steps of the simulation (each: every robot moves, some measure)")->check(CLI::Range(1, 10000000))->capture_default_str();
  c->add_option("--seed", h.seed, "seed of the simulated world (the same in every robot process)")->capture_default_str();
  c->add_option("--measure-probability", h.measure_probability, "chance that a robot measures something in a step")->check(CLI::Range(0.0, 1.0))->capture_default_str();
}

// ---- coop robot ----
int runRobot(const CoopRobotOptions& o, const std::string& out, const std::string& config_file, bool quiet) {
  CoopRobotOptions opt = o;
  if (!config_file.empty()) {
    std::ifstream in(config_file, std::ios::binary);
    if (!in) throw IoError("cannot read the DDS configuration " + config_file);
    opt.dds_config.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const CoopRobotResult r = runCoopRobot(opt, [&](const std::string& line) {
    if (!quiet) std::fprintf(stderr, "%s\r", line.c_str());
  });
  if (!quiet) std::fprintf(stderr, "\n");
  std::printf("robot %d of %d: x=%.4f m  y=%.4f m  theta=%.3f deg  sigma_xy=%.4f m\n", o.id, o.hall.robots,
              r.state.pose.x(), r.state.pose.y(), radToDeg(r.state.pose.z()),
              std::sqrt(0.5 * (r.state.covariance(0, 0) + r.state.covariance(1, 1))));
  std::printf("  %d measurements applied (%d of mine skipped), %llu messages sent, %llu received, %.2f us per update, %.2f s\n",
              r.applied, r.skipped, static_cast<unsigned long long>(r.sent), static_cast<unsigned long long>(r.received),
              r.update_us, r.seconds);
  if (!out.empty()) {
    json j;
    j["robot"] = o.id;
    j["robots"] = o.hall.robots;
    j["steps"] = o.hall.steps;
    j["seed"] = o.hall.seed;
    j["pose"] = {r.state.pose.x(), r.state.pose.y(), r.state.pose.z()};
    j["covariance"] = matrixJson(r.state.covariance);
    json cross = json::array();
    for (const Mat3& m : r.cross_covariance) cross.push_back(matrixJson(m));
    j["cross_covariances"] = cross;
    j["measurements_applied"] = r.applied;
    j["measurements_skipped"] = r.skipped;
    j["messages_sent"] = r.sent;
    j["messages_received"] = r.received;
    j["us_per_update"] = r.update_us;
    j["seconds"] = r.seconds;
    writeJson(out, j);
  }
  return 0;
}

// ---- coop simulate ----
int runSimulate(const HallOptions& h, const DistributedFilterOptions& fo, const std::string& json_path,
                const std::string& png_path) {
  fo.validate();
  const HallScenario s = makeHallScenario(h);
  std::fprintf(stderr, "coop simulate: %d robots, %d steps: centralized filter...\n", h.robots, h.steps);
  CentralizedFilter central(s.initial_estimate, s.initial_covariance);
  const CentralizedRun cr = runCentralized(s, central);
  std::fprintf(stderr, "coop simulate: distributed filter...\n");
  DistributedFleet fleet(s.initial_estimate, s.initial_covariance, fo);
  const DistributedRun dr = runDistributed(s, fleet);
  // Dead reckoning: the same odometry, no measurement.
  CentralizedFilter dead(s.initial_estimate, s.initial_covariance);
  for (std::size_t t = 1; t < s.steps.size(); ++t)
    for (int k = 0; k < h.robots; ++k) dead.predict(k, s.steps[t].odometry[static_cast<std::size_t>(k)]);
  std::vector<PoseVec> dead_end;
  for (int k = 0; k < h.robots; ++k) dead_end.push_back(dead.pose(k));
  const double diff = maxRelativeDifference(fleet.jointState(), fleet.jointCovariance(), central.state(), central.covariance());
  const double rmse = positionRmse(dr.estimates.back(), s.truth.back());
  const double dead_rmse = positionRmse(dead_end, s.truth.back());
  std::printf("robots %d, steps %d, measurements %d applied, %d skipped (undefined at the estimate)\n", h.robots, h.steps,
              dr.applied, dr.skipped);
  std::printf("distributed vs centralized: max relative difference %.3g (every element of state and covariance)\n", diff);
  std::printf("time per measurement: distributed %.2f us per robot, centralized %.2f us\n", dr.us_per_update_per_robot,
              cr.us_per_update);
  std::printf("memory: distributed %zu bytes per robot, centralized %zu bytes\n", fleet.robot(0).bytes(), central.bytes());
  std::printf("final position RMSE: %.3f m cooperative, %.3f m dead reckoning\n", rmse, dead_rmse);
  if (cr.applied != dr.applied) throw Error("the two filters applied different measurements: " + std::to_string(cr.applied) + " vs " + std::to_string(dr.applied));
  if (!json_path.empty()) {
    json j;
    j["robots"] = h.robots;
    j["steps"] = h.steps;
    j["seed"] = h.seed;
    j["measurements_applied"] = dr.applied;
    j["measurements_skipped"] = dr.skipped;
    j["max_rel_diff_vs_centralized"] = diff;
    j["distributed_us_per_update"] = dr.us_per_update_per_robot;
    j["centralized_us_per_update"] = cr.us_per_update;
    j["distributed_bytes_per_robot"] = fleet.robot(0).bytes();
    j["centralized_bytes"] = central.bytes();
    j["final_position_rmse_m"] = rmse;
    j["dead_reckoning_position_rmse_m"] = dead_rmse;
    j["threads"] = fleet.robot(0).threads();
    j["machine"] = machine();
    writeJson(json_path, j);
  }
  if (!png_path.empty()) {
    std::vector<PlotTrack> tracks;
    std::vector<PlotEllipse> ellipses;
    for (int k = 0; k < h.robots; ++k) {
      PlotTrack truth{{}, {200, 200, 200}, 1}, est{{}, kPalette[k % 10], 2};
      for (std::size_t t = 0; t < s.truth.size(); ++t) {
        truth.points.push_back(s.truth[t][static_cast<std::size_t>(k)].head<2>());
        est.points.push_back(dr.estimates[t][static_cast<std::size_t>(k)].head<2>());
      }
      tracks.push_back(truth);
      tracks.push_back(est);
      ellipses.push_back({fleet.robot(k).pose().head<2>(), fleet.robot(k).covariance().topLeftCorner<2, 2>(), kPalette[k % 10]});
    }
    writeFileAtomically(png_path, hallPng(s.walls, s.landmarks, tracks, ellipses));
    std::printf("wrote %s (grey: true tracks; colours: estimates, 2-sigma ellipses at the end)\n", png_path.c_str());
  }
  return 0;
}

// ---- coop scaling ----
struct ScalingPoint {
  int n = 0;
  double dist_us = 0, dist_warm_us = 0, cent_us = 0, diff = 0;
  std::size_t dist_bytes = 0, cent_bytes = 0;
};

ScalingPoint measureScaling(int n, std::uint32_t seed, const DistributedFilterOptions& fo) {
  std::mt19937_64 rng(seed + static_cast<std::uint32_t>(n));
  std::uniform_real_distribution<double> ux(0, 40), ut(-3, 3);
  std::normal_distribution<double> g(0, 1);
  std::vector<PoseVec> truth, init;
  std::vector<Mat3> covs;
  for (int k = 0; k < n; ++k) {
    truth.emplace_back(ux(rng), ux(rng), ut(rng));
    init.push_back(truth.back() + PoseVec(0.2 * g(rng), 0.2 * g(rng), 0.05 * g(rng)));
    covs.push_back(Eigen::Vector3d(0.04, 0.04, 0.0025).asDiagonal());
  }
  std::uniform_int_distribution<int> pick(0, n - 1);
  auto nextMeasurement = [&](int k) {
    const int i = pick(rng);
    if (n == 1 || k % 3 == 0) {
      const Vec2 lm(ux(rng), ux(rng));
      Measurement m = landmarkRangeBearing(i, lm, 0, 0, 0.05, 0.03);
      m.z = predictReading(m, truth[static_cast<std::size_t>(i)], PoseVec::Zero());
      m.z(0) += 0.05 * g(rng);
      return m;
    }
    int j = pick(rng);
    if (j == i) j = (i + 1) % n;
    Measurement m = relativePose(i, j, Pose2(), Eigen::Vector3d(0.01, 0.01, 0.001).asDiagonal());
    m.z = predictReading(m, truth[static_cast<std::size_t>(i)], truth[static_cast<std::size_t>(j)]);
    return m;
  };
  CentralizedFilter central(init, covs);
  // The robots of the distributed form, each timed on its own share of every measurement: the
  // measuring robot's broadcast, every robot's column and update (what one robot does, O(n)).
  std::vector<DistributedRobot> robots;
  robots.reserve(static_cast<std::size_t>(n));
  for (int r = 0; r < n; ++r) robots.emplace_back(r, n, init[static_cast<std::size_t>(r)], covs[static_cast<std::size_t>(r)], fo);
  std::vector<ColumnTerm> cols(static_cast<std::size_t>(n));
  std::vector<double> robot_us(static_cast<std::size_t>(n), 0.0);
  BroadcastTerms last_b;
  auto since = [](Clock::time_point t0) { return std::chrono::duration<double, std::micro>(Clock::now() - t0).count(); };
  auto distributedUpdate = [&](const Measurement& m) {
    const RobotState obs = m.robot_j == kNoRobot ? RobotState{} : robots[static_cast<std::size_t>(m.robot_j)].state();
    auto t0 = Clock::now();
    last_b = robots[static_cast<std::size_t>(m.robot_i)].broadcast(m, &obs);
    robot_us[static_cast<std::size_t>(m.robot_i)] += since(t0);
    for (std::size_t l = 0; l < robots.size(); ++l) {
      t0 = Clock::now();
      cols[l] = robots[l].column(last_b);
      robot_us[l] += since(t0);
    }
    for (std::size_t l = 0; l < robots.size(); ++l) {
      t0 = Clock::now();
      robots[l].update(last_b, cols);
      robot_us[l] += since(t0);
    }
  };
  int k = 0;
  for (; k < 10; ++k) {  // warm-up: correlate the robots
    const Measurement m = nextMeasurement(k);
    central.update(m);
    distributedUpdate(m);
  }
  std::fill(robot_us.begin(), robot_us.end(), 0.0);
  const int dist_reps = std::max(5, 20000 / n), cent_reps = std::max(2, static_cast<int>(2e7 / (9.0 * n * n)));
  std::vector<Measurement> ms;  // both filters get the same ones, to be compared afterwards
  for (int q = 0; q < dist_reps + 3 * cent_reps; ++q) ms.push_back(nextMeasurement(k++));
  std::size_t dq = 0, cq = 0;
  ScalingPoint p;
  p.n = n;
  for (; dq < static_cast<std::size_t>(dist_reps); ++dq) distributedUpdate(ms[dq]);
  double sum = 0.0;
  for (const double u : robot_us) sum += u;
  p.dist_us = sum / n / dist_reps;
  // One robot alone with its data in its cache, as on a robot of its own (the fleet's n rows of a
  // process do not fit): the same terms applied again to a fresh robot, best of 3 batches.
  {
    DistributedRobot alone(n / 2, n, init[static_cast<std::size_t>(n / 2)], covs[static_cast<std::size_t>(n / 2)], fo);
    double best = 1e300;
    for (int batch = 0; batch < 3; ++batch) {
      const auto t0 = Clock::now();
      for (int q = 0; q < dist_reps; ++q) {
        cols[static_cast<std::size_t>(n / 2)] = alone.column(last_b);
        alone.update(last_b, cols);
      }
      best = std::min(best, since(t0) / dist_reps);
    }
    p.dist_warm_us = best;
  }
  double best = 1e300;
  for (int batch = 0; batch < 3; ++batch) {
    const auto t0 = Clock::now();
    for (int q = 0; q < cent_reps; ++q) central.update(ms[cq++]);
    best = std::min(best, since(t0) / cent_reps);
  }
  p.cent_us = best;
  // Bring both to the same measurements and compare every element.
  while (cq < dq) central.update(ms[cq++]);
  while (dq < cq) distributedUpdate(ms[dq++]);
  Eigen::VectorXd x(3 * n);
  Eigen::MatrixXd L(3 * n, 3 * n);
  for (int a = 0; a < n; ++a) {
    x.segment<3>(3 * a) = robots[static_cast<std::size_t>(a)].pose();
    for (int c = 0; c < n; ++c)
      L.block<3, 3>(3 * a, 3 * c) = robots[static_cast<std::size_t>(a)].crossCovariance(c, robots[static_cast<std::size_t>(c)].factor());
  }
  p.diff = maxRelativeDifference(x, L, central.state(), central.covariance());
  p.dist_bytes = robots[0].bytes();
  p.cent_bytes = central.bytes();
  return p;
}

int runScaling(const std::vector<int>& ns, std::uint32_t seed, const DistributedFilterOptions& fo, const std::string& json_path,
               const std::string& png_path) {
  fo.validate();
  if (ns.size() < 2) throw InvalidArgument("--robots-list needs at least two values of n to fit an exponent");
  std::vector<ScalingPoint> pts;
  std::printf("%6s %12s %12s %12s %12s %14s %9s\n", "n", "dist us", "dist warm us", "central us", "dist bytes",
              "central bytes", "max diff");
  for (const int n : ns) {
    if (n < 1 || n > 5000) throw InvalidArgument("--robots-list: n must be in [1, 5000], got " + std::to_string(n));
    std::fprintf(stderr, "coop scaling: n = %d...\n", n);
    pts.push_back(measureScaling(n, seed, fo));
    const auto& p = pts.back();
    std::printf("%6d %12.3f %12.3f %12.1f %12zu %14zu %9.2g\n", p.n, p.dist_us, p.dist_warm_us, p.cent_us, p.dist_bytes,
                p.cent_bytes, p.diff);
  }
  std::vector<double> x, dt, wt, ct, dm, cm;
  for (const auto& p : pts) {
    x.push_back(p.n);
    dt.push_back(p.dist_us);
    wt.push_back(p.dist_warm_us);
    ct.push_back(p.cent_us);
    dm.push_back(static_cast<double>(p.dist_bytes));
    cm.push_back(static_cast<double>(p.cent_bytes));
  }
  const double we = fittedExponent(x, wt);
  const double de = fittedExponent(x, dt), ce = fittedExponent(x, ct), dme = fittedExponent(x, dm), cme = fittedExponent(x, cm);
  std::printf("fitted exponents (n = %d..%d): time distributed %.3f (one robot alone %.3f), centralized %.3f; memory "
              "distributed %.3f, centralized %.3f\n", ns.front(), ns.back(), de, we, ce, dme, cme);
  std::printf("machine: %s; %d thread(s) per robot\n", machine().c_str(), fo.threads);
  if (!json_path.empty()) {
    json j;
    json arr = json::array();
    for (const auto& p : pts)
      arr.push_back({{"n", p.n}, {"distributed_us_per_update", p.dist_us}, {"distributed_warm_us_per_update", p.dist_warm_us}, {"centralized_us_per_update", p.cent_us},
                     {"distributed_bytes_per_robot", p.dist_bytes}, {"centralized_bytes", p.cent_bytes},
                     {"max_rel_diff_vs_centralized", p.diff}});
    j["points"] = arr;
    j["distributed_exponent"] = de;
    j["distributed_warm_exponent"] = we;
    j["centralized_exponent"] = ce;
    j["distributed_memory_exponent"] = dme;
    j["centralized_memory_exponent"] = cme;
    j["distributed_us_at_largest_n"] = pts.back().dist_us;
    j["distributed_warm_us_at_largest_n"] = pts.back().dist_warm_us;
    j["threads"] = fo.threads;
    j["machine"] = machine();
    writeJson(json_path, j);
  }
  if (!png_path.empty()) {
    writeFileAtomically(png_path, logLogPng("time per measurement (selfloc coop scaling)", "microseconds", x,
                                            {{"distributed, one robot of a fleet in one process", dt, {180, 119, 31}},
                                             {"distributed, one robot alone (data in cache)", wt, {44, 160, 44}},
                                             {"centralized (eq. 21)", ct, {40, 39, 214}}}));
    std::printf("wrote %s\n", png_path.c_str());
  }
  return 0;
}

// ---- coop paper ----
int runPaper(int steps, std::uint32_t seed, int range_every, const std::string& json_path, const std::string& png_path) {
  const double W = 20, H = 12, radius = 0.3;
  HallOptions ho;
  ho.robots = 2;
  ho.steps = 1;
  ho.seed = seed;
  const HallScenario hall = makeHallScenario(ho);  // walls and pillars
  sim::FloorPlan plan;
  plan.walls = hall.walls;
  for (const Vec2& l : hall.landmarks)
    if (l.x() > 0 && l.x() < W && l.y() > 0 && l.y() < H) plan.boxes.push_back({l, 0.1, 0.1, 0.0});
  const std::vector<Segment> world = plan.obstacles({});
  sim::LaserSimOptions lo;
  lo.range_noise = 0.01;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  const Vec2 centre(W / 2, H / 2);
  // Robot 2 (index 1) drives a circle of 4 m radius; robot 1 (index 0) a circle of 1 m, facing robot 2.
  auto truthAt = [&](int t, int k) {
    if (k == 1) {
      const double a = 0.02 * t;
      return PoseVec(centre.x() + 4 * std::cos(a), centre.y() + 4 * std::sin(a), wrapAngle(a + M_PI / 2));
    }
    const double a = -0.03 * t;
    const Vec2 p(centre.x() + 1 * std::cos(a), centre.y() + 1 * std::sin(a));
    const double b = 0.02 * t;
    const Vec2 q(centre.x() + 4 * std::cos(b), centre.y() + 4 * std::sin(b));
    return PoseVec(p.x(), p.y(), std::atan2(q.y() - p.y(), q.x() - p.x()));
  };
  const std::vector<PoseVec> init = {truthAt(0, 0) + PoseVec(0.05, -0.05, 0.01), truthAt(0, 1) + PoseVec(0.1, 0.1, 0.02)};
  const std::vector<Mat3> covs = {Eigen::Vector3d(0.0025, 0.0025, 0.0004).asDiagonal(), Eigen::Vector3d(0.01, 0.01, 0.001).asDiagonal()};
  // The readings, drawn once so both runs see the same ones.
  struct StepData {
    Odometry u[2];
    std::vector<Measurement> landmark, range;
  };
  std::vector<StepData> data(static_cast<std::size_t>(steps));
  std::vector<std::vector<PoseVec>> truth;
  int scans = 0, body_hits = 0;
  for (int t = 0; t < steps; ++t) {
    StepData& d = data[static_cast<std::size_t>(t)];
    if (t > 0)
      for (int k = 0; k < 2; ++k) {
        const Pose2 inc = relativePose(toPose(truthAt(t - 1, k)), toPose(truthAt(t, k)));
        const double dist = std::hypot(inc.x, inc.y);
        const double st = 0.05 * dist + 0.002, sr = 0.05 * std::abs(inc.theta) + 0.003;
        d.u[k].increment = Pose2(inc.x + st * g(rng), inc.y + st * g(rng), inc.theta + sr * g(rng));
        d.u[k].covariance = Eigen::Vector3d(st * st, st * st, sr * sr).asDiagonal();
      }
    const PoseVec p0 = truthAt(t, 0), p1 = truthAt(t, 1);
    truth.push_back({p0, p1});
    // Robot 1 sees the nearest pillar (its map localization).
    int best = 0;
    for (std::size_t l = 0; l < hall.landmarks.size(); ++l)
      if ((hall.landmarks[l] - p0.head<2>()).norm() < (hall.landmarks[static_cast<std::size_t>(best)] - p0.head<2>()).norm()) best = static_cast<int>(l);
    Measurement lm = landmarkRangeBearing(0, hall.landmarks[static_cast<std::size_t>(best)], 0, 0, 0.05, 0.03);
    lm.z = predictReading(lm, p0, PoseVec::Zero());
    lm.z(0) += 0.05 * g(rng);
    lm.z(1) = wrapAngle(lm.z(1) + 0.03 * g(rng));
    d.landmark.push_back(lm);
    if (t % range_every != 0) continue;
    // Robot 1's laser scan of the hall with robot 2's body in it (a 48-gon of the body's radius).
    std::vector<Segment> with_body = world;
    for (int e = 0; e < 48; ++e) {
      const double a0 = 2 * M_PI * e / 48, a1 = 2 * M_PI * (e + 1) / 48;
      with_body.push_back({p1.head<2>() + radius * Vec2(std::cos(a0), std::sin(a0)), p1.head<2>() + radius * Vec2(std::cos(a1), std::sin(a1))});
    }
    const laser::LaserScan scan = sim::castScan(with_body, toPose(p0), lo, static_cast<std::uint32_t>(seed * 7919 + t));
    sim::LaserSimOptions clean = lo;
    clean.range_noise = 0.0;
    const laser::LaserScan bare = sim::castScan(world, toPose(p0), clean, 0);
    ++scans;
    std::vector<std::size_t> hits;
    for (std::size_t r = 0; r < scan.size(); ++r)
      if (scan.valid(r) && scan.ranges[r] < bare.ranges[r] - 0.1) hits.push_back(r);
    if (hits.empty()) continue;
    ++body_hits;
    const std::size_t ray = hits[hits.size() / 2];  // the middle of the body's rays
    d.range.push_back(rangeToBody(0, 1, scan.ranges[ray], 0.02, Pose2(), scan.angle(ray), radius));
  }
  struct Run {
    std::vector<std::vector<PoseVec>> est;
    int ranges = 0, skipped = 0;
    Mat3 p1 = Mat3::Zero(), p0 = Mat3::Zero();
    double diff = 0;
  };
  auto run = [&](bool cooperate) {
    Run r;
    DistributedFleet fleet(init, covs);
    CentralizedFilter central(init, covs);
    for (int t = 0; t < steps; ++t) {
      const StepData& d = data[static_cast<std::size_t>(t)];
      if (t > 0)
        for (int k = 0; k < 2; ++k) fleet.predict(k, d.u[k]), central.predict(k, d.u[k]);
      for (const auto& m : d.landmark) fleet.update(m), central.update(m);
      if (cooperate)
        for (const auto& m : d.range) {
          try {
            fleet.update(m);
            central.update(m);
            ++r.ranges;
          } catch (const InvalidArgument&) {
            ++r.skipped;
          }
        }
      r.est.push_back({fleet.robot(0).pose(), fleet.robot(1).pose()});
    }
    r.p0 = fleet.robot(0).covariance();
    r.p1 = fleet.robot(1).covariance();
    r.diff = maxRelativeDifference(fleet.jointState(), fleet.jointCovariance(), central.state(), central.covariance());
    return r;
  };
  const Run coop_run = run(true), alone = run(false);
  auto errors = [&](const Run& r, int k) {
    double sum = 0, fin = 0;
    for (int t = 0; t < steps; ++t) {
      fin = (r.est[static_cast<std::size_t>(t)][static_cast<std::size_t>(k)] - truth[static_cast<std::size_t>(t)][static_cast<std::size_t>(k)]).head<2>().norm();
      sum += fin * fin;
    }
    return std::pair{std::sqrt(sum / steps), fin};
  };
  const auto [c2_rmse, c2_final] = errors(coop_run, 1);
  const auto [a2_rmse, a2_final] = errors(alone, 1);
  const auto [c1_rmse, c1_final] = errors(coop_run, 0);
  std::printf("the paper's experiment: robot 1 with the laser (and its map's pillars), robot 2 with odometry only, %d steps\n", steps);
  std::printf("  %d scans of robot 1, %d saw robot 2's body; %d range measurements applied, %d undefined at the estimate\n",
              scans, body_hits, coop_run.ranges, coop_run.skipped);
  std::printf("  robot 2 position error   cooperative: RMSE %.3f m, final %.3f m, final sigma %.3f m\n", c2_rmse, c2_final,
              std::sqrt(0.5 * coop_run.p1.topLeftCorner<2, 2>().trace()));
  std::printf("                           odometry only: RMSE %.3f m, final %.3f m, final sigma %.3f m\n", a2_rmse, a2_final,
              std::sqrt(0.5 * alone.p1.topLeftCorner<2, 2>().trace()));
  std::printf("  robot 1 position error   RMSE %.3f m, final %.3f m\n", c1_rmse, c1_final);
  std::printf("  distributed vs centralized: max relative difference %.3g\n", coop_run.diff);
  if (!json_path.empty()) {
    json j;
    j["steps"] = steps;
    j["seed"] = seed;
    j["scans"] = scans;
    j["scans_seeing_robot_2"] = body_hits;
    j["range_measurements_applied"] = coop_run.ranges;
    j["range_measurements_skipped"] = coop_run.skipped;
    j["robot2_rmse_m_cooperative"] = c2_rmse;
    j["robot2_final_error_m_cooperative"] = c2_final;
    j["robot2_rmse_m_odometry_only"] = a2_rmse;
    j["robot2_final_error_m_odometry_only"] = a2_final;
    j["robot2_final_sigma_m_cooperative"] = std::sqrt(0.5 * coop_run.p1.topLeftCorner<2, 2>().trace());
    j["robot2_final_sigma_m_odometry_only"] = std::sqrt(0.5 * alone.p1.topLeftCorner<2, 2>().trace());
    j["robot1_rmse_m"] = c1_rmse;
    j["max_rel_diff_vs_centralized"] = coop_run.diff;
    writeJson(json_path, j);
  }
  if (!png_path.empty()) {
    PlotTrack t1{{}, {200, 200, 200}, 1}, t2{{}, {200, 200, 200}, 1}, e1{{}, {44, 160, 44}, 2}, c2{{}, {180, 119, 31}, 2},
        a2{{}, {40, 39, 214}, 2};
    for (int t = 0; t < steps; ++t) {
      t1.points.push_back(truth[static_cast<std::size_t>(t)][0].head<2>());
      t2.points.push_back(truth[static_cast<std::size_t>(t)][1].head<2>());
      e1.points.push_back(coop_run.est[static_cast<std::size_t>(t)][0].head<2>());
      c2.points.push_back(coop_run.est[static_cast<std::size_t>(t)][1].head<2>());
      a2.points.push_back(alone.est[static_cast<std::size_t>(t)][1].head<2>());
    }
    const std::vector<PlotEllipse> ell = {{coop_run.est.back()[0].head<2>(), coop_run.p0.topLeftCorner<2, 2>(), {44, 160, 44}},
                                          {coop_run.est.back()[1].head<2>(), coop_run.p1.topLeftCorner<2, 2>(), {180, 119, 31}},
                                          {alone.est.back()[1].head<2>(), alone.p1.topLeftCorner<2, 2>(), {40, 39, 214}}};
    writeFileAtomically(png_path, hallPng(hall.walls, hall.landmarks, {t1, t2, e1, a2, c2}, ell));
    std::printf("wrote %s (grey: truth; green: robot 1; blue: robot 2 cooperative; red: robot 2 odometry only; 2-sigma ellipses)\n",
                png_path.c_str());
  }
  return 0;
}

}  // namespace

int runCoopCommand(int argc, char** argv) {
  CLI::App app{
      "Cooperative localization of n robots (paper section 5): the distributed Kalman update (eqs. 22-25),\n"
      "each robot keeping O(n) data and doing O(n) work per measurement, against the centralized one\n"
      "(eq. 21). See docs/cooperative.md.",
      "selfloc coop"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "help of every coop command");

  CoopRobotOptions ro;
  std::string robot_out, dds_file;
  bool quiet = false;
  auto* robot = app.add_subcommand(
      "robot",
      "One robot of the distributed filter as its own process, talking to the others over Cyclone DDS.\n"
      "Start N of them (--id 0..N-1) with the same --robots, --steps, --seed and --domain. Each builds\n"
      "the same simulated hall, reads only its own odometry and measurements, publishes its state and\n"
      "its measurements' broadcast terms, answers the others' with its column term, and prints its\n"
      "final estimate. A lost message (a gap in a robot's sequence numbers) or a wait longer than\n"
      "--timeout ends the run with an error.");
  robot->add_option("--id", ro.id, "this robot's index, 0..N-1")->required();
  addHallOptions(robot, ro.hall, true, 100000);
  robot->add_option("--domain", ro.domain, "DDS domain id (0..200); give each run its own")->capture_default_str();
  robot->add_option("--dds-config", dds_file, "Cyclone DDS XML configuration (default: robot/coop/cyclonedds.xml, built in: loopback, no multicast)");
  robot->add_option("--timeout", ro.timeout_s, "seconds to wait for any message, and for the others to appear")->capture_default_str();
  CLI::Option* robot_threads = robot->add_option("--threads", ro.filter.threads, "threads of the cross-correlation update (0: all cores)")->capture_default_str();
  std::string robot_config, sim_config, sc_config;
  const char* config_help =
      "YAML configuration (section coop.filter; robot/config/defaults.yaml lists every key); --threads "
      "given here overrides it. The resolved configuration is written beside the JSON (FILE.config.yaml)";
  robot->add_option("--config", robot_config, config_help);
  robot->add_option("--out", robot_out, "write the final pose, covariance, cross-covariances (true coordinates) and counts as JSON");
  robot->add_option("--drop-seq", ro.drop_seq, "testing: never send this robot's message number N (the others must notice)");
  robot->add_flag("--quiet", quiet, "no progress on stderr");

  HallOptions sh;
  DistributedFilterOptions sfo;
  std::string sim_json, sim_png;
  auto* simulate = app.add_subcommand(
      "simulate",
      "N simulated robots in a hall (as the paper's Figure 13) run through the distributed filter and the\n"
      "centralized one in one process: prints their largest difference over every element of the joint\n"
      "state and covariance (relative to its scale), the time per measurement of each, memory, and the\n"
      "position error against the truth and against dead reckoning.");
  addHallOptions(simulate, sh, true, 2000);  // the centralized reference holds (3n)^2 doubles
  CLI::Option* sim_threads = simulate->add_option("--threads", sfo.threads, "threads of each robot's cross-correlation update (0: all cores)")->capture_default_str();
  simulate->add_option("--config", sim_config, config_help);
  simulate->add_option("--json", sim_json, "write robots, steps, max_rel_diff_vs_centralized, distributed_us_per_update, centralized_us_per_update, ... as JSON");
  simulate->add_option("--png", sim_png, "draw the hall, the true tracks, the estimates and their 2-sigma ellipses (PNG)");

  std::string ns_text = "10,20,50,100,200,500,1000", sc_json, sc_png;
  std::uint32_t sc_seed = 1;
  DistributedFilterOptions cfo;
  auto* scaling = app.add_subcommand(
      "scaling",
      "Time and memory per measurement against n: one robot's work in the distributed update (its\n"
      "broadcast when it measures, its column and its update, timed robot by robot in a fleet of n in\n"
      "one process: the mean; and one robot alone with its data in cache, as on its own computer)\n"
      "and the centralized update (eq. 21, best of 3 batches); the fitted exponents of t ~ n^e and of\n"
      "the memory (least squares on log-log), on the fleet's mean.");
  scaling->add_option("--robots-list", ns_text, "the values of n, comma-separated")->capture_default_str();
  scaling->add_option("--seed", sc_seed, "seed of the random robots and measurements")->capture_default_str();
  CLI::Option* sc_threads = scaling->add_option("--threads", cfo.threads, "threads of each robot's cross-correlation update")->capture_default_str();
  scaling->add_option("--config", sc_config, config_help);
  scaling->add_option("--json", sc_json, "write points [n, both times, both memories, difference] and distributed_exponent, centralized_exponent as JSON");
  scaling->add_option("--png", sc_png, "log-log plot of both times against n (PNG)");

  int paper_steps = 300, range_every = 5;
  std::uint32_t paper_seed = 1;
  std::string paper_json, paper_png;
  auto* paper = app.add_subcommand(
      "paper",
      "The paper's experiment: two simulated robots in the hall; robot 1 localizes on the map's pillars\n"
      "and scans with the laser simulator (sensors/sim/laser_sim.h), taking the range along the middle\n"
      "ray that hits robot 2's circular body; robot 2 has odometry only. Prints robot 2's error with and\n"
      "without the cooperative update.");
  paper->add_option("--steps", paper_steps, "steps")->check(CLI::Range(2, 1000000))->capture_default_str();
  paper->add_option("--seed", paper_seed, "seed of the noise")->capture_default_str();
  paper->add_option("--range-every", range_every, "robot 1 scans for robot 2 every N steps")->check(CLI::Range(1, 1000000))->capture_default_str();
  paper->add_option("--json", paper_json, "write the errors with and without cooperation as JSON");
  paper->add_option("--png", paper_png, "draw the tracks and final 2-sigma ellipses (PNG)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    throw InvalidArgument(std::string(e.what()) + " (see selfloc coop --help)");
  }
  // The file's coop.filter is the base, --threads (when given) wins; the resolved configuration goes
  // beside the JSON once the run has written it.
  const auto resolveFilter = [](const std::string& path, const CLI::Option* threads, DistributedFilterOptions& parsed) {
    config::Configuration cfg = config::configurationOrDefaults(path);
    DistributedFilterOptions& f = config::frontEnds(cfg).coop.filter;
    if (threads->count()) f.threads = parsed.threads;
    parsed = f;
    return cfg;
  };
  const auto withConfig = [](int rc, const std::string& json_path, const config::Configuration& cfg) {
    if (rc == 0 && !json_path.empty()) config::writeConfigurationBeside(json_path, cfg);
    return rc;
  };
  if (robot->parsed()) {
    const config::Configuration cfg = resolveFilter(robot_config, robot_threads, ro.filter);
    return withConfig(runRobot(ro, robot_out, dds_file, quiet), robot_out, cfg);
  }
  if (simulate->parsed()) {
    const config::Configuration cfg = resolveFilter(sim_config, sim_threads, sfo);
    return withConfig(runSimulate(sh, sfo, sim_json, sim_png), sim_json, cfg);
  }
  if (scaling->parsed()) {
    std::vector<int> ns;
    std::stringstream ss(ns_text);
    std::string item;
    while (std::getline(ss, item, ',')) {
      try {
        std::size_t used = 0;
        ns.push_back(std::stoi(item, &used));
        if (used != item.size()) throw std::invalid_argument(item);
      } catch (const std::exception&) {
        throw InvalidArgument("--robots-list: '" + item + "' is not a whole number");
      }
    }
    const config::Configuration cfg = resolveFilter(sc_config, sc_threads, cfo);
    return withConfig(runScaling(ns, sc_seed, cfo, sc_json, sc_png), sc_json, cfg);
  }
  if (paper->parsed()) return runPaper(paper_steps, paper_seed, range_every, paper_json, paper_png);
  return 1;
}

}  // namespace selfloc
