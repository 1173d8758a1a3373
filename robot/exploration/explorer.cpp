#include "robot/exploration/explorer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <random>

#include "engine/error.h"
#include "engine/geometry/free_space.h"
#include "engine/grid/occupancy_grid.h"
#include "engine/planning/grid_planner.h"
#include "engine/planning/planning_map.h"
#include "engine/planning/visibility_planner.h"
#include "engine/points/point_map.h"
#include "robot/exploration/coverage.h"
#include "robot/exploration/frontiers.h"
#include "engine/vision/floor_calibration_error.h"
#include "sensors/floorcam/calibration.h"
#include "sensors/floorcam/floor_analysis.h"
#include "sensors/floorcam/floor_mapping.h"
#include "sensors/floorcam/square_detection.h"
#include "sensors/sim/laser_sim.h"

namespace selfloc::exploration {
namespace {

using planning::GrownObstacles;
using planning::Ring;

double pointSegment(const Vec2& p, const Segment& s) {
  const Vec2 d = s.b - s.a;
  const double l2 = d.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - s.a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (s.a + t * d - p).norm();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Counter-clockwise convex hull (monotone chain) of the points.
std::vector<Vec2> convexHull(std::vector<Vec2> p) {
  std::sort(p.begin(), p.end(), [](const Vec2& a, const Vec2& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  if (p.size() < 3) return p;
  std::vector<Vec2> h(2 * p.size());
  std::size_t k = 0;
  const auto cross = [](const Vec2& o, const Vec2& a, const Vec2& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

// The floor camera of a run: its model, the calibration estimated from rendered views of the white
// square (CAMERA.md), its error against the true one, and the analyzer that keeps its buffers between frames.
struct FloorCamera {
  sim::FloorCameraModel model;
  vision::FloorCalibration calibration;
  floorcam::FloorAnalyzer analyzer;
  sim::FloorScene scene;  // the plan's walls and boxes
  double calib_err_m = 0;
};

std::unique_ptr<FloorCamera> setUpFloorCamera(const sim::FloorPlan& plan, const ExplorationOptions& o) {
  auto cam = std::make_unique<FloorCamera>();
  cam->model = sim::floorCameraPreset(o.floor_camera_preset);
  const sim::CalibrationSequence seq = sim::makeCalibrationSequence(cam->model);
  sim::FloorScene square;
  square.square = seq.square;
  sim::FloorRenderOptions ro = o.floor_render;
  std::vector<floorcam::CalibrationView> views;
  for (std::size_t i = 0; i < seq.robot_poses_world.size(); ++i) {
    ro.noise_seed = o.floor_render.noise_seed + static_cast<unsigned>(i);
    const sim::RenderedFloorFrame f = sim::renderFloorCamera(square, seq.robot_poses_world[i], cam->model, ro);
    const auto sq = floorcam::detectSquare(f.image);
    if (!sq) throw Error("explore: the floor camera's calibration square was not found in view " + std::to_string(i));
    views.push_back({"view " + std::to_string(i), sq->vertices_px, seq.robot_poses_world[i]});
  }
  cam->calibration = floorcam::calibrateFloorCamera(views, cam->model.width, cam->model.height).calibration;
  cam->calib_err_m = vision::floorCalibrationError(seq.truth, cam->calibration).max_m;  // CAMERA.md's acceptance
  cam->scene = sim::FloorScene::fromPlan(plan);
  return cam;
}

}  // namespace

OccupancyGrid fusedOccupancy(const VoteGrid& laser, const VoteGrid* floor) {
  OccupancyGrid g = occupancyOf(laser);
  if (!floor || floor->empty() || g.empty()) return g;
  const CellIndex first = laser.firstCell();
  for (long y = 0; y < g.height; ++y)
    for (long x = 0; x < g.width; ++x) {
      CellState& c = g.cells[static_cast<std::size_t>(y * g.width + x)];
      const CellState f = floor->state(first.x + x, first.y + y);
      if (f == CellState::Obstacle || (f == CellState::Free && c == CellState::Unknown)) c = f;
    }
  return g;
}

namespace {

class Run {
 public:
  Run(const sim::FloorPlan& plan, const Pose2& start, const ExplorationOptions& o)
      : plan_(plan), o_(o), truth_(start), est_(start), rng_(o.seed) {
    VoteGridOptions vg = o.vote_grid;
    vg.resolution = o.resolution_m;
    result_.map = VoteGrid(vg);
    seen_ = VoteGrid(vg);
    laser_.rays = o.rays;
    laser_.max_range = o.sensor_range_m;
    laser_.range_noise = o.range_noise_m;
    grow_.robot_width_m = o.robot_width_m;
    result_.floor_map = VoteGrid(vg);
    if (o.floor_camera) {
      camera_ = setUpFloorCamera(plan, o);
      result_.floor_calib_err_m = camera_->calib_err_m;
    }
    area_ = reachableArea(world(), start.translation(), o.robot_width_m, o.resolution_m);
    result_.reachable_cells = area_.count;
    clearance_ = low_clearance_ = std::numeric_limits<double>::infinity();
  }

  ExplorationResult run(const std::function<void(std::size_t, double)>& progress) {
    progress_ = progress;
    scan();
    spin();
    std::vector<Vec2> avoid;
    while (!budgetSpent()) {
      // Re-plan from the map as it is now: obstacles, growth, graph, and the obstacles the range
      // check found (kept: the map may not hold them yet).
      const auto t0 = std::chrono::steady_clock::now();
      const OccupancyGrid grid = fusedOccupancy(result_.map, camera_ ? &result_.floor_map : nullptr);
      planning::PlanningMap pm = planning::buildPlanningMap(grid, o_.obstacles, grow_);
      planning::append(pm.grown, seen_obstacles_);
      planner_ = std::make_unique<planning::VisibilityPlanner>(pm.grown);
      const planning::GridPlanner reach(pm.grown, grid.origin, grid.resolution, grid.width, grid.height);
      const FrontierTarget target = nearestFrontier(grid, reach, est_.translation(), o_.robot_width_m / 2 + o_.frontier_reach_m,
                                                    o_.min_frontier_cells, avoid, 0.5);
      if (!target.found) {
        result_.ended = "explored";
        break;
      }
      ++result_.targets;
      std::vector<Vec2> path = planFrom(target.point);
      plan_ms_.push_back(msSince(t0));
      ++result_.plans;
      if (path.empty()) {
        avoid.push_back(target.point);
        continue;
      }
      result_.last_path = path;
      const int outcome = follow(path, target.point);
      if (outcome == kArrived) {
        spin();
        avoid.push_back(target.point);
      } else if (outcome == kGiveUp) {
        avoid.push_back(target.point);
      }
    }
    if (result_.ended.empty()) result_.ended = result_.distance_m >= o_.max_distance_m ? "distance budget" : "scan budget";
    result_.coverage = coverage(area_, seen_);
    result_.map_free_iou = freeCellIoU(result_.map, seen_);
    result_.seen = seen_;
    result_.unseen.clear();
    {
      const long ox = static_cast<long>(std::lround(area_.origin.x() / area_.resolution));
      const long oy = static_cast<long>(std::lround(area_.origin.y() / area_.resolution));
      for (long y = 0; y < area_.height; ++y)
        for (long x = 0; x < area_.width; ++x)
          if (area_.cells[static_cast<std::size_t>(y * area_.width + x)] && seen_.state(ox + x, oy + y) != CellState::Free)
            result_.unseen.push_back(seen_.cellCenter({ox + x, oy + y}));
    }
    sample(true);
    result_.min_clearance_m = clearance_;
    result_.min_low_box_clearance_m = low_clearance_;
    result_.final_pose_error_m = (est_.translation() - truth_.translation()).norm();
    result_.plan_ms_median = median(plan_ms_);
    result_.incremental_ms_median = median(incremental_ms_);
    return std::move(result_);
  }

 private:
  static constexpr int kArrived = 0, kReplan = 1, kGiveUp = 2;

  bool budgetSpent() const { return result_.distance_m >= o_.max_distance_m || result_.scans >= o_.max_scans; }

  std::vector<Segment> world() const {
    std::vector<Segment> w = plan_.obstacles({});
    for (std::size_t k = 0; k < o_.appearing.size(); ++k) {
      const AppearingBox& a = o_.appearing[k];
      if (a.in_front_m > 0) {
        if (placed_[k])
          for (const Segment& s : sim::boxSides(*placed_[k])) w.push_back(s);
      } else if (result_.distance_m >= a.after_m) {
        for (const Segment& s : sim::boxSides(a.box)) w.push_back(s);
      }
    }
    return w;
  }

  // Plans from the believed position; when the robot stands inside the grown obstacles (an obstacle
  // seen since, or a pose correction), from the nearest free point within half a metre.
  std::vector<Vec2> planFrom(const Vec2& goal) {
    Vec2 s = est_.translation();
    std::vector<Vec2> prefix;
    if (!planner_->pointFree(s)) {
      bool found = false;
      for (double rad = 0.05; rad <= 0.5 && !found; rad += 0.05)
        for (int k = 0; k < 16 && !found; ++k) {
          const Vec2 q = s + rad * Vec2(std::cos(k * M_PI / 8), std::sin(k * M_PI / 8));
          if (planner_->pointFree(q)) {
            prefix.push_back(s);
            s = q;
            found = true;
          }
        }
      if (!found) return {};
    }
    const planning::PlanResult r = planner_->plan(s, goal);
    if (!r.found) return {};
    prefix.insert(prefix.end(), r.path.begin(), r.path.end());
    return prefix;
  }

  // Drives along the path. Returns kArrived at its end, kReplan when the map has grown enough to
  // re-plan, kGiveUp when a stop left no path to the target.
  int follow(std::vector<Vec2> path, const Vec2& goal) {
    std::size_t since_plan = 0;
    std::size_t i = 1;
    while (i < path.size()) {
      if (budgetSpent()) return kGiveUp;
      const Vec2 to = path[i];
      const Vec2 d = to - est_.translation();
      const double dist = d.norm();
      if (dist < 0.02) {
        ++i;
        continue;
      }
      const double heading = std::atan2(d.y(), d.x());
      const double turn = wrapAngle(heading - est_.theta);
      if (std::abs(turn) > 0.05) {
        const int steps = static_cast<int>(std::ceil(std::abs(turn) / o_.turn_step_rad));
        for (int k = 0; k < steps; ++k) {
          move(0.0, turn / steps);
          ++since_plan;
        }
        continue;  // re-aim from the corrected pose
      }
      if (blockedAhead(std::min(o_.stop_distance_m, dist + o_.robot_width_m / 2))) {
        ++result_.stops;
        const auto t0 = std::chrono::steady_clock::now();
        addSeenObstacle();
        std::vector<Vec2> p = planFrom(goal);
        incremental_ms_.push_back(msSince(t0));
        if (p.empty()) return kGiveUp;
        path = std::move(p);
        result_.last_path = path;
        i = 1;
        continue;
      }
      move(std::min(o_.step_m, dist), 0.0);
      if (++since_plan >= o_.replan_every_scans) return kReplan;
    }
    return kArrived;
  }

  void spin() {
    const int steps = static_cast<int>(std::ceil(2 * M_PI / o_.turn_step_rad));
    for (int k = 0; k < steps && !budgetSpent(); ++k) move(0.0, 2 * M_PI / steps);
  }

  // The true robot moves as commanded; the odometry reads it with noise.
  void move(double drive, double turn) {
    std::normal_distribution<double> N(0.0, 1.0);
    if (turn != 0.0) {
      truth_ = truth_ * Pose2(0, 0, turn);
      const double read = turn + o_.odom_rot_noise * std::abs(turn) * N(rng_);
      est_ = est_ * Pose2(0, 0, read);
      result_.seconds += std::abs(turn) / o_.turn_rate_radps;
    }
    if (drive != 0.0) {
      truth_ = truth_ * Pose2(drive, 0, 0);
      const double read = drive * (1 + o_.odom_trans_noise * N(rng_));
      est_ = est_ * Pose2(read, 0, o_.odom_heading_drift * drive);
      result_.seconds += drive / o_.speed_mps;
      result_.distance_m += drive;
      for (std::size_t k = 0; k < o_.appearing.size(); ++k) {
        const AppearingBox& a = o_.appearing[k];
        if (a.in_front_m <= 0 || placed_[k] || result_.distance_m < a.after_m) continue;
        sim::Box b = a.box;
        b.center = truth_.apply(Vec2(a.in_front_m + b.half_w, 0));
        b.yaw = truth_.theta;
        placed_[k] = b;
      }
    }
    scan();
  }

  void scan() {
    const std::vector<Segment> w = world();
    last_scan_ = sim::castScan(w, truth_, laser_, o_.seed * 2654435761u + static_cast<std::uint32_t>(result_.scans));
    std::vector<float> ranges(last_scan_.size());
    for (std::size_t k = 0; k < ranges.size(); ++k)
      ranges[k] = last_scan_.valid(k) ? static_cast<float>(last_scan_.ranges[k]) : 0.0f;
    FreeSpace fs;
    fs.angle_min = last_scan_.angle_min;
    fs.angle_increment = last_scan_.angle_increment;
    fs.range = ranges;
    const ScanPoints pts = scanPoints(fs);
    if (o_.localize && !keyframes_.empty() && pts.size() >= 10) {
      const PointMap local(std::vector<ScanPoints>(keyframes_.begin(), keyframes_.end()));
      const PointMatchResult m = matchScanToMap(local, pts, est_, {}, PosePrior{est_, 0.1, 0.1});
      if (m.ok && m.inlier_fraction >= o_.min_inlier_fraction) est_ = m.T_map_scan;
    }
    result_.map.addScan(est_, last_scan_.angle_min, last_scan_.angle_increment, ranges, o_.sensor_range_m);
    seen_.addScan(truth_, last_scan_.angle_min, last_scan_.angle_increment, ranges, o_.sensor_range_m);
    const bool key = keyframes_.empty() || (est_.translation() - key_pose_.translation()).norm() >= o_.keyframe_spacing_m ||
                     std::abs(wrapAngle(est_.theta - key_pose_.theta)) >= o_.keyframe_turn_rad;
    if (key) {
      keyframes_.push_back(pts.transformed(est_));
      if (keyframes_.size() > o_.keyframes) keyframes_.pop_front();
      key_pose_ = est_;
    }
    if (camera_ && result_.scans % o_.floor_camera_every_scans == 0) seeFloor();
    for (const sim::Box& b : o_.low_boxes)
      for (const Segment& s : sim::boxSides(b)) low_clearance_ = std::min(low_clearance_, pointSegment(truth_.translation(), s));
    ++result_.scans;
    result_.estimate.push_back(est_);
    result_.truth.push_back(truth_);
    for (const Segment& s : w) clearance_ = std::min(clearance_, pointSegment(truth_.translation(), s));
    result_.max_pose_error_m = std::max(result_.max_pose_error_m, (est_.translation() - truth_.translation()).norm());
    if (result_.scans % 4 == 0) sample(false);
  }

  // The floor camera's view at the true pose, analyzed, voted at the believed one.
  void seeFloor() {
    sim::FloorScene scene = camera_->scene;
    for (std::size_t k = 0; k < o_.appearing.size(); ++k) {
      const AppearingBox& a = o_.appearing[k];
      if (a.in_front_m > 0) {
        if (placed_[k]) scene.boxes.push_back(*placed_[k]);
      } else if (result_.distance_m >= a.after_m) {
        scene.boxes.push_back(a.box);
      }
    }
    scene.boxes.insert(scene.boxes.end(), o_.low_boxes.begin(), o_.low_boxes.end());
    sim::FloorRenderOptions ro = o_.floor_render;
    ro.noise_seed = o_.floor_render.noise_seed + 1000u + static_cast<unsigned>(result_.scans);
    const sim::RenderedFloorFrame frame = sim::renderFloorCamera(scene, truth_, camera_->model, ro);
    const floorcam::FloorAnalysis a = camera_->analyzer.analyze(frame.image);
    const floorcam::FloorMappingStats st =
        floorcam::voteFloorMask(result_.floor_map, a.mask, camera_->calibration, est_, o_.floor_mapping);
    // Kept in the map's frame for the check ahead, as the laser's last scan is.
    floor_contacts_.clear();
    for (const Vec2& c : st.contacts) floor_contacts_.push_back(est_.apply(c));
    ++result_.floor_frames;
  }

  void sample(bool last) {
    const double c = coverage(area_, seen_);
    result_.coverage_over_time.push_back({result_.seconds, result_.distance_m, c});
    if (progress_ && (last || result_.scans % 20 == 0)) progress_(result_.scans, c);
  }

  // A return in front of the robot, within its width, nearer than `reach`; or an obstacle contact the
  // floor camera saw there in its last frame.
  bool blockedAhead(double reach) const {
    const double half = o_.robot_width_m / 2 - 0.03;
    const auto ahead = [&](const Vec2& p) { return p.x() > 0.02 && p.x() < reach && std::abs(p.y()) < half; };
    for (std::size_t k = 0; k < last_scan_.size(); ++k)
      if (last_scan_.valid(k) && ahead(last_scan_.point(k))) return true;
    const Pose2 to_robot = est_.inverse();
    for (const Vec2& c : floor_contacts_)
      if (ahead(to_robot.apply(c))) return true;
    return false;
  }

  // The surface in front: the returns linked (consecutive, < 0.15 m apart) to those that stopped the
  // robot, up to 1.5 m from it, as one convex obstacle added to the planner incrementally.
  void addSeenObstacle() {
    const double half = o_.robot_width_m / 2 - 0.03;
    std::vector<bool> take(last_scan_.size(), false);
    for (std::size_t k = 0; k < last_scan_.size(); ++k) {
      if (!last_scan_.valid(k)) continue;
      const Vec2 p = last_scan_.point(k);
      take[k] = p.x() > 0.02 && p.x() < o_.stop_distance_m + o_.robot_width_m && std::abs(p.y()) < half;
    }
    for (int pass = 0; pass < 2; ++pass)
      for (std::size_t k = 1; k < last_scan_.size(); ++k) {
        const std::size_t a = pass == 0 ? k - 1 : last_scan_.size() - k, b = pass == 0 ? k : a - 1;
        if (!take[a] || take[b] || !last_scan_.valid(b)) continue;
        const Vec2 pa = last_scan_.point(a), pb = last_scan_.point(b);
        if ((pa - pb).norm() < 0.15 && pb.norm() < 1.5) take[b] = true;
      }
    std::vector<Vec2> pts;
    for (std::size_t k = 0; k < last_scan_.size(); ++k)
      if (take[k]) pts.push_back(est_.apply(last_scan_.point(k)));
    // The floor camera's contacts ahead, within the same reach: a low obstacle only it sees.
    const Pose2 to_robot = est_.inverse();
    for (const Vec2& c : floor_contacts_) {
      const Vec2 p = to_robot.apply(c);
      if (p.x() > 0.02 && p.x() < o_.stop_distance_m + o_.robot_width_m && std::abs(p.y()) < o_.robot_width_m) pts.push_back(c);
    }
    if (pts.empty()) return;
    // A thin surface has no area: thicken it by a cell on each side of every return.
    std::vector<Vec2> thick;
    const double c = o_.resolution_m / 2;
    for (const Vec2& p : pts)
      for (const Vec2& d : {Vec2(c, c), Vec2(-c, c), Vec2(c, -c), Vec2(-c, -c)}) thick.push_back(p + d);
    Ring ring{convexHull(thick)};
    if (ring.points.size() < 3) return;
    const GrownObstacles g = planning::growObstacles({ring}, grow_);
    planning::append(seen_obstacles_, g);
    planner_->addObstacles(g);
  }

  const sim::FloorPlan& plan_;
  ExplorationOptions o_;
  sim::LaserSimOptions laser_;
  planning::GrowOptions grow_;
  Pose2 truth_, est_, key_pose_;
  std::mt19937 rng_;
  ReachableArea area_;
  ExplorationResult result_;
  std::vector<std::optional<sim::Box>> placed_ = std::vector<std::optional<sim::Box>>(o_.appearing.size());
  VoteGrid seen_;  // the same scans voted at the true poses: what the robot has seen, in the world's frame
  laser::LaserScan last_scan_;
  std::deque<ScanPoints> keyframes_;
  GrownObstacles seen_obstacles_;
  std::unique_ptr<planning::VisibilityPlanner> planner_;
  std::vector<double> plan_ms_, incremental_ms_;
  double clearance_ = 0.0, low_clearance_ = 0.0;
  std::unique_ptr<FloorCamera> camera_;
  std::vector<Vec2> floor_contacts_;  // the floor camera's last obstacle contacts, map frame
  std::function<void(std::size_t, double)> progress_;
};

}  // namespace

void ExplorationOptions::validate() const {
  const auto require = [](bool ok, const char* what) {
    if (!ok) throw InvalidArgument(std::string("ExplorationOptions: ") + what);
  };
  require(std::isfinite(robot_width_m) && robot_width_m > 0 && robot_width_m < 10, "robot_width_m must be in (0, 10)");
  require(std::isfinite(resolution_m) && resolution_m >= 0.01 && resolution_m <= 1, "resolution_m must be in [0.01, 1]");
  require(rays >= 3 && rays <= 10000, "rays must be in [3, 10000]");
  require(std::isfinite(sensor_range_m) && sensor_range_m > 0.5, "sensor_range_m must be > 0.5");
  require(std::isfinite(range_noise_m) && range_noise_m >= 0, "range_noise_m must be >= 0");
  require(std::isfinite(step_m) && step_m > 0 && step_m <= 2, "step_m must be in (0, 2]");
  require(std::isfinite(turn_step_rad) && turn_step_rad > 0.01 && turn_step_rad <= M_PI, "turn_step_rad must be in (0.01, pi]");
  require(speed_mps > 0 && turn_rate_radps > 0, "speed_mps and turn_rate_radps must be > 0");
  require(odom_trans_noise >= 0 && odom_rot_noise >= 0 && std::isfinite(odom_heading_drift), "odometry noise must be >= 0");
  require(keyframes >= 1 && keyframe_spacing_m > 0 && keyframe_turn_rad > 0, "keyframes must be >= 1, spacing > 0");
  require(replan_every_scans >= 1, "replan_every_scans must be >= 1");
  require(std::isfinite(stop_distance_m) && stop_distance_m > 0, "stop_distance_m must be > 0");
  require(std::isfinite(frontier_reach_m) && frontier_reach_m >= 0, "frontier_reach_m must be >= 0");
  require(std::isfinite(max_distance_m) && max_distance_m > 0 && max_scans > 0, "budgets must be > 0");
  obstacles.validate();
  require(floor_camera_every_scans >= 1, "floor_camera_every_scans must be >= 1");
  floor_render.validate();
  floor_mapping.validate();
  for (const sim::Box& b : low_boxes)
    require(b.center.allFinite() && std::isfinite(b.yaw) && b.half_w > 0 && b.half_h > 0, "low_boxes must be finite with positive sizes");
}

ExplorationResult explore(const sim::FloorPlan& plan, const Pose2& start, const ExplorationOptions& options,
                          const std::function<void(std::size_t, double)>& progress) {
  options.validate();
  if (!start.translation().allFinite() || !std::isfinite(start.theta)) throw InvalidArgument("explore: the start must be finite");
  Run run(plan, start, options);
  return run.run(progress);
}

}  // namespace selfloc::exploration
