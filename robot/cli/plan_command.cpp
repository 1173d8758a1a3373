// `selfloc plan MAP.yaml --from X,Y --to X,Y --robot-width W`, `selfloc plan explore PLAN --out DIR`
// and `selfloc plan bench`.
#include "robot/cli/plan_command.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "engine/error.h"
#include "engine/planning/grid_planner.h"
#include "engine/planning/planning_map.h"
#include "engine/planning/visibility_planner.h"
#include "robot/config/frontends.h"
#include "robot/io/atomic_file.h"
#include "robot/exploration/explorer.h"
#include "robot/exploration/generated_map.h"
#include "robot/exploration/plan_picture.h"
#include "robot/io/map_io.h"
#include "sensors/sim/floor_plan.h"

namespace selfloc::cli {
namespace {

using namespace selfloc::planning;
using Clock = std::chrono::steady_clock;
using json = nlohmann::json;

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

Vec2 parsePoint(const std::string& text, const std::string& option) {
  const auto comma = text.find(',');
  try {
    if (comma == std::string::npos) throw std::invalid_argument("no comma");
    std::size_t used1 = 0, used2 = 0;
    const std::string a = text.substr(0, comma), b = text.substr(comma + 1);
    const double x = std::stod(a, &used1), y = std::stod(b, &used2);
    if (used1 != a.size() || used2 != b.size() || !std::isfinite(x) || !std::isfinite(y)) throw std::invalid_argument("junk");
    return Vec2(x, y);
  } catch (const std::exception&) {
    throw InvalidArgument(option + " must be X,Y in metres (e.g. 1.5,-2), got '" + text + "'");
  }
}

std::vector<double> splitBox(const std::string& text) {
  std::vector<double> v;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const auto next = text.find(',', pos);
    const std::string part = text.substr(pos, next == std::string::npos ? std::string::npos : next - pos);
    try {
      std::size_t used = 0;
      v.push_back(std::stod(part, &used));
      if (used != part.size() || !std::isfinite(v.back())) throw std::invalid_argument("junk");
    } catch (const std::exception&) {
      throw InvalidArgument("--appear must be X,Y,HALF_W,HALF_H[@D] in metres, got '" + text + "'");
    }
    if (next == std::string::npos) break;
    pos = next + 1;
  }
  if (v.size() != 4 || !(v[2] > 0) || !(v[3] > 0))
    throw InvalidArgument("--appear must be X,Y,HALF_W,HALF_H[@D] with positive half sizes, got '" + text + "'");
  return v;
}

json pathJson(const std::vector<Vec2>& path) {
  json p = json::array();
  for (const Vec2& q : path) p.push_back({q.x(), q.y()});
  return p;
}

std::string machine() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown CPU";
}

// Parses with CLI11, printing help or the parse error; returns -1 to go on, else the exit code.
int parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return -1;
}

// The obstacle options a command line gave, to lay over the configuration's (see resolve()).
struct ObstacleCli {
  CLI::Option *unknown = nullptr, *closing = nullptr, *min_obstacle = nullptr, *min_hole = nullptr,
              *smoothing = nullptr;
};

ObstacleCli addObstacleOptions(CLI::App& app, ObstacleOptions& o, std::string& unknown) {
  ObstacleCli c;
  c.unknown = app.add_option("--unknown", unknown, "unknown cells count as: obstacle (nothing is known there) or free")
      ->check(CLI::IsMember({"obstacle", "free"}))
      ->capture_default_str();
  c.closing = app.add_option("--closing", o.closing_cells, "closing (cells): joins wall fragments up to twice this many cells apart")
      ->capture_default_str();
  c.min_obstacle = app.add_option("--min-obstacle", o.min_obstacle_area_m2, "specks: obstacle components smaller than this (m^2) are dropped")
      ->capture_default_str();
  c.min_hole = app.add_option("--min-hole", o.min_hole_area_m2, "enclosed free pockets smaller than this (m^2) are filled")
      ->capture_default_str();
  c.smoothing = app.add_option("--smoothing", o.smoothing_m, "notches of the cell outlines up to this deep (m) are filled")
      ->capture_default_str();
  return c;
}

CLI::Option* addConfigOption(CLI::App& app, std::string& path) {
  return app.add_option("--config", path,
                        "YAML configuration (section planning; robot/config/defaults.yaml lists every key); "
                        "the options given here override it");
}

// The configuration's obstacle options with those the command line gave laid over them.
ObstacleOptions resolve(const ObstacleCli& c, const ObstacleOptions& parsed, const std::string& unknown,
                        ObstacleOptions base) {
  if (c.unknown->count()) base.unknown_is_obstacle = unknown == "obstacle";
  if (c.closing->count()) base.closing_cells = parsed.closing_cells;
  if (c.min_obstacle->count()) base.min_obstacle_area_m2 = parsed.min_obstacle_area_m2;
  if (c.min_hole->count()) base.min_hole_area_m2 = parsed.min_hole_area_m2;
  if (c.smoothing->count()) base.smoothing_m = parsed.smoothing_m;
  return base;
}

// ---- plan MAP --from --to ----
int runPlan(int argc, char** argv) {
  CLI::App app{
      "Plans the shortest path for a robot of the given width on a map (paper section 2.3): the map's\n"
      "obstacle cells (unknown ones too, by default) become polygons (specks dropped, dotted walls\n"
      "closed, staircases smoothed), grown by half the robot's width; A* on the visibility graph of the\n"
      "grown obstacles' vertices gives the path.\n"
      "Prints the path (x y per vertex), its length, the planning time. Exit status: 0 a path was found,\n"
      "1 bad input (start or goal off the map or in an obstacle, an unreadable map), 3 no path: the goal\n"
      "cannot be reached.\n"
      "Outputs: --json FILE {found, length_m, vertices, plan_ms, path: [[x, y], ...], build_ms,\n"
      "graph_vertices, graph_edges, robot_width_m, from, to, map}; --png FILE: the map, the grown\n"
      "obstacles (red) and the path (blue, start green, goal red).\n"
      "Subcommands: `selfloc plan explore --help`, `selfloc plan bench --help`.",
      "selfloc plan"};
  std::string map_path, from_s, to_s, json_path, png_path, unknown = "obstacle", config_path;
  GrowOptions parsed_grow;
  ObstacleOptions parsed_obst;
  int threads = 1;
  app.add_option("MAP", map_path, "ROS map_server YAML (its PGM beside it)")->required();
  app.add_option("--from", from_s, "start X,Y (metres, map frame)")->required();
  app.add_option("--to", to_s, "goal X,Y (metres, map frame)")->required();
  CLI::Option* width_opt = app.add_option("--robot-width", parsed_grow.robot_width_m,
                                          "robot width (m); obstacles grow by half of it (required without "
                                          "--config; with it, the file's planning.grow.robot_width_m is the "
                                          "default, 0.5 when the file does not set it)");
  app.add_option("--json", json_path, "write the result as JSON (and the configuration beside it: FILE.config.yaml)");
  app.add_option("--png", png_path, "draw the map, grown obstacles and path (PNG)");
  app.add_option("--threads", threads, "threads building the visibility graph (0: all cores)")->capture_default_str();
  const ObstacleCli obst_cli = addObstacleOptions(app, parsed_obst, unknown);
  addConfigOption(app, config_path);
  if (const int rc = parse(app, argc, argv); rc >= 0) return rc;
  // Without a file the width must be given: there is no robot of a default width.
  if (config_path.empty() && !width_opt->count()) throw InvalidArgument("--robot-width is required (or --config FILE)");
  config::Configuration cfg = config::configurationOrDefaults(config_path);
  config::PlanningSection& planning = config::frontEnds(cfg).planning;
  if (width_opt->count()) planning.grow.robot_width_m = parsed_grow.robot_width_m;
  planning.obstacles = resolve(obst_cli, parsed_obst, unknown, planning.obstacles);
  const GrowOptions grow = planning.grow;
  const ObstacleOptions obst = planning.obstacles;
  const Vec2 from = parsePoint(from_s, "--from"), to = parsePoint(to_s, "--to");
  grow.validate();
  obst.validate();
  if (threads < 0) throw InvalidArgument("--threads must be >= 0");
  const OccupancyGrid grid = readMapServer(map_path);
  const auto t0 = Clock::now();
  const PlanningMap pm = buildPlanningMap(grid, obst, grow);
  const VisibilityPlanner planner(pm.grown, planning.visibility, threads);
  const double build_ms = msSince(t0);
  const auto pointFree = [&](const Vec2& p) { return planner.pointFree(p); };
  checkEndpoint(pm, from, "start", pointFree);
  checkEndpoint(pm, to, "goal", pointFree);
  const auto t1 = Clock::now();
  const PlanResult r = planner.plan(from, to);
  const double plan_ms = msSince(t1);
  std::printf("map         %s: %ld x %ld cells of %.3f m; %zu obstacle rings, %zu vertices (%zu traced), %zu specks dropped\n",
              map_path.c_str(), grid.width, grid.height, grid.resolution, pm.stats.rings, pm.stats.vertices,
              pm.stats.vertices_traced, pm.stats.specks_dropped);
  std::printf("graph       %zu vertices, %zu edges, built in %.1f ms (%d thread(s))\n", planner.vertexCount(),
              planner.edgeCount(), build_ms, planner.threads());
  if (r.found) {
    std::printf("path        %zu vertices, %.3f m, planned in %.3f ms\n", r.path.size(), r.length_m, plan_ms);
    for (const Vec2& p : r.path) std::printf("  %.3f %.3f\n", p.x(), p.y());
  }
  if (!json_path.empty()) {
    json j = {{"found", r.found},           {"length_m", r.found ? r.length_m : 0.0},
              {"vertices", r.path.size()},  {"plan_ms", plan_ms},
              {"path", pathJson(r.path)},   {"build_ms", build_ms},
              {"graph_vertices", planner.vertexCount()}, {"graph_edges", planner.edgeCount()},
              {"robot_width_m", grow.robot_width_m}, {"from", {from.x(), from.y()}},
              {"to", {to.x(), to.y()}},     {"map", map_path}};
    writeFileAtomically(json_path, j.dump(2) + "\n");
    config::writeConfigurationBeside(json_path, cfg);
    std::printf("wrote %s\n", json_path.c_str());
  }
  if (!png_path.empty()) {
    exploration::Polyline line;
    line.points = r.found ? r.path : std::vector<Vec2>{from, to};
    exploration::writePlanPicture(png_path, grid, &pm.grown, {line});
    std::printf("wrote %s\n", png_path.c_str());
  }
  if (!r.found) {
    std::fprintf(stderr, "selfloc: no path: the goal %s cannot be reached from the start %s by a robot %.3f m wide\n",
                 formatPoint(to).c_str(), formatPoint(from).c_str(), grow.robot_width_m);
    return 3;
  }
  return 0;
}

// ---- plan explore PLAN --out DIR ----
int runExplore(int argc, char** argv) {
  CLI::App app{
      "Explores a simulated floor plan (sensors/sim/floor_plan.h) until no frontier it can reach is left\n"
      "(paper section 2.3): simulated laser, noisy odometry, scan-to-map localization, vote-grid\n"
      "mapping, frontier targets, visibility-graph paths re-planned as the map grows, a stop and a new\n"
      "path when a return appears in front of the robot.\n"
      "Outputs in DIR: map.yaml + map.pgm (map_server), path.json (the driven trajectory, true and\n"
      "estimated, and the last planned path), map.png (map, driven path in blue, last plan in orange),\n"
      "report.json {coverage, seconds, distance_m, coverage_over_time: [[seconds, distance_m,\n"
      "coverage], ...], scans, plans, stops, ended, min_clearance_m, max_pose_error_m, ...}.",
      "selfloc plan explore"};
  std::string plan_path, out_dir = "explore", start_s, appear_s;
  exploration::ExplorationOptions o;
  bool no_loc = false;
  app.add_option("PLAN", plan_path, "floor plan (e.g. data/office.plan)")->required();
  app.add_option("--out", out_dir, "output folder")->capture_default_str();
  app.add_option("--start", start_s, "start X,Y (default: the plan's first waypoint), facing +x");
  app.add_option("--robot-width", o.robot_width_m, "robot width (m)")->capture_default_str();
  app.add_option("--resolution", o.resolution_m, "map cells (m)")->capture_default_str();
  app.add_option("--range", o.sensor_range_m, "laser range (m)")->capture_default_str();
  app.add_option("--rays", o.rays, "laser rays over 180 degrees")->capture_default_str();
  app.add_option("--step", o.step_m, "metres driven between scans")->capture_default_str();
  app.add_option("--max-distance", o.max_distance_m, "stop after driving this far (m)")->capture_default_str();
  app.add_option("--seed", o.seed, "random seed (noise)")->capture_default_str();
  app.add_option("--appear", appear_s, "a box X,Y,HALF_W,HALF_H that appears once the robot has driven D m: X,Y,HW,HH@D");
  app.add_flag("--no-localization", no_loc, "dead reckoning only (no scan matching)");
  std::string texture = sim::floorTextureName(o.floor_render.texture);
  std::vector<std::string> low_s;
  app.add_flag("--floor-camera", o.floor_camera,
               "also the floor camera (section 2): calibrated at the start from rendered views of the white\n"
               "square, its masks voted into floor_map.yaml; the planner avoids what either sensor sees");
  app.add_option("--floor-camera-preset", o.floor_camera_preset, "camera: default, wide or tele")->capture_default_str();
  app.add_option("--floor-texture", texture, "floor: tiles, wood, carpet, noise or speckle")->capture_default_str();
  app.add_option("--floor-every", o.floor_camera_every_scans, "a camera frame every N scans")->capture_default_str();
  app.add_option("--low-box", low_s, "a box X,Y,HALF_W,HALF_H below the laser's plane (only the floor camera sees it); repeatable");
  if (const int rc = parse(app, argc, argv); rc >= 0) return rc;
  o.localize = !no_loc;
  o.floor_render.texture = sim::parseFloorTexture(texture);
  for (const std::string& b : low_s) {
    const auto parts = splitBox(b);
    sim::Box box;
    box.center = Vec2(parts[0], parts[1]);
    box.half_w = parts[2];
    box.half_h = parts[3];
    o.low_boxes.push_back(box);
  }
  const sim::FloorPlan plan = sim::readFloorPlan(plan_path);
  Vec2 start;
  if (!start_s.empty())
    start = parsePoint(start_s, "--start");
  else if (!plan.waypoints.empty())
    start = plan.waypoints.front();
  else
    throw InvalidArgument(plan_path + ": the plan has no waypoint; give --start X,Y");
  if (!appear_s.empty()) {
    const auto at = appear_s.find('@');
    const auto parts = splitBox(appear_s.substr(0, at));
    exploration::AppearingBox a;
    a.box.center = Vec2(parts[0], parts[1]);
    a.box.half_w = parts[2];
    a.box.half_h = parts[3];
    a.after_m = at == std::string::npos ? 0.0 : std::stod(appear_s.substr(at + 1));
    o.appearing.push_back(a);
  }
  o.validate();
  std::filesystem::create_directories(out_dir);
  const auto t0 = Clock::now();
  const exploration::ExplorationResult r = exploration::explore(plan, Pose2(start.x(), start.y(), 0), o,
                                                                [](std::size_t scans, double cov) {
                                                                  std::fprintf(stderr, "\rexplore: %zu scans, coverage %.1f%%   ", scans, 100 * cov);
                                                                });
  std::fprintf(stderr, "\n");
  const double wall_s = msSince(t0) / 1000;
  const std::string dir = out_dir + "/";
  writeMapServer(r.map, dir + "map.yaml", dir + "map.pgm");
  if (o.floor_camera) writeMapServer(r.floor_map, dir + "floor_map.yaml", dir + "floor_map.pgm");
  std::vector<Vec2> driven, believed;
  for (const Pose2& p : r.truth) driven.push_back(p.translation());
  for (const Pose2& p : r.estimate) believed.push_back(p.translation());
  json pj = {{"truth", pathJson(driven)}, {"estimate", pathJson(believed)}, {"last_plan", pathJson(r.last_path)}};
  writeFileAtomically(dir + "path.json", pj.dump() + "\n");
  const OccupancyGrid grid = exploration::fusedOccupancy(r.map, o.floor_camera ? &r.floor_map : nullptr);
  exploration::Polyline a, b;
  a.points = believed;
  a.rgb = {30, 90, 230};
  a.thickness_px = 1;
  b.points = r.last_path;
  b.rgb = {240, 140, 0};
  exploration::writePlanPicture(dir + "map.png", grid, nullptr, {a, b});
  {
    exploration::Polyline t, u;
    t.points = driven;
    t.rgb = {30, 90, 230};
    t.thickness_px = 1;
    for (const Vec2& p : r.unseen) {
      u.points.push_back(p);
    }
    u.rgb = {230, 0, 0};
    u.thickness_px = 2;
    u.dots = true;
    exploration::writePlanPicture(dir + "seen.png", occupancyOf(r.seen), nullptr, {t, u});
  }
  json cov = json::array();
  for (const auto& s : r.coverage_over_time) cov.push_back({s.seconds, s.distance_m, s.coverage});
  json rep = {{"coverage", r.coverage},
              {"seconds", r.seconds},
              {"distance_m", r.distance_m},
              {"coverage_over_time", cov},
              {"coverage_over_time_columns", {"seconds", "distance_m", "coverage"}},
              {"scans", r.scans},
              {"plans", r.plans},
              {"stops", r.stops},
              {"targets", r.targets},
              {"ended", r.ended},
              {"reachable_cells", r.reachable_cells},
              {"map_free_iou", r.map_free_iou},
              {"min_clearance_m", r.min_clearance_m},
              {"max_pose_error_m", r.max_pose_error_m},
              {"final_pose_error_m", r.final_pose_error_m},
              {"plan_ms_median", r.plan_ms_median},
              {"incremental_replan_ms_median", r.incremental_ms_median},
              {"wall_seconds", wall_s},
              {"robot_width_m", o.robot_width_m},
              {"resolution_m", o.resolution_m},
              {"localization", o.localize},
              {"plan", plan_path},
              {"floor_camera", o.floor_camera}};
  if (o.floor_camera) {
    rep["floor_frames"] = r.floor_frames;
    rep["floor_calib_err_m"] = r.floor_calib_err_m;
  }
  if (!o.low_boxes.empty()) rep["min_low_box_clearance_m"] = r.min_low_box_clearance_m;
  writeFileAtomically(dir + "report.json", rep.dump(2) + "\n");
  std::printf("explored %s: coverage %.1f%% of the reachable area, %.1f m driven, %.0f s simulated (%.1f s wall), %zu scans, "
              "%zu plans, %zu stops; ended: %s\n",
              plan_path.c_str(), 100 * r.coverage, r.distance_m, r.seconds, wall_s, r.scans, r.plans, r.stops, r.ended.c_str());
  std::printf("pose error  max %.3f m, final %.3f m; map free-cell IoU against the true-pose map %.3f; closest approach "
              "to an obstacle %.3f m\n",
              r.max_pose_error_m, r.final_pose_error_m, r.map_free_iou, r.min_clearance_m);
  if (o.floor_camera)
    std::printf("floor camera: %zu frames, calibration floor error within 2 m %.4f m%s\n", r.floor_frames,
                r.floor_calib_err_m, o.low_boxes.empty() ? "" : "");
  if (!o.low_boxes.empty()) std::printf("closest approach to a low box %.3f m\n", r.min_low_box_clearance_m);
  std::printf("wrote %s{map.yaml, map.pgm, map.png, path.json, report.json%s}\n", dir.c_str(),
              o.floor_camera ? ", floor_map.yaml, floor_map.pgm" : "");
  return 0;
}

// ---- plan bench ----
struct Quantiles {
  double median = 0, p99 = 0;
};
Quantiles quantiles(std::vector<double> v) {
  Quantiles q;
  if (v.empty()) return q;
  std::sort(v.begin(), v.end());
  q.median = v[v.size() / 2];
  q.p99 = v[std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(v.size()))) - 1)];
  return q;
}

json benchMap(const std::string& name, const OccupancyGrid& grid, const GrowOptions& grow, const ObstacleOptions& obst,
              int pairs, std::uint32_t seed, bool incremental) {
  std::fprintf(stderr, "bench %s: building ...\n", name.c_str());
  const auto t0 = Clock::now();
  const PlanningMap pm = buildPlanningMap(grid, obst, grow);
  const double obstacles_ms = msSince(t0);
  const auto t1 = Clock::now();
  const VisibilityPlanner vis(pm.grown, {}, 1);
  const double graph_ms = msSince(t1);
  const auto t2 = Clock::now();
  const GridPlanner gridp(pm.grown, grid.origin, grid.resolution, grid.width, grid.height);
  const double grid_build_ms = msSince(t2);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  const Vec2 size = grid.resolution * Vec2(static_cast<double>(grid.width), static_cast<double>(grid.height));
  const auto sample = [&]() -> Vec2 {
    for (int tries = 0; tries < 100000; ++tries) {
      const Vec2 p = grid.origin + Vec2(U(rng) * size.x(), U(rng) * size.y());
      if (!gridp.pointInFreeCell(p) || !vis.pointFree(p)) continue;
      try {
        checkEndpointCells(pm, p, "point");
      } catch (const InvalidArgument&) {
        continue;
      }
      return p;
    }
    throw InvalidArgument(name + ": no free place found to plan from");
  };
  std::vector<double> vis_ms, grid_ms, ratio, time_ratio, bent_vis_ms, bent_ratio;
  int unreachable = 0, grid_failed = 0, vis_longer = 0, vis_failed = 0;
  for (int k = 0; k < pairs; ++k) {
    const Vec2 s = sample(), t = sample();
    const auto a = Clock::now();
    const PlanResult rv = vis.plan(s, t);
    const double va = msSince(a);
    const auto b = Clock::now();
    const PlanResult rg = gridp.plan(s, t);
    const double gb = msSince(b);
    std::fprintf(stderr, "\rbench %s: pair %d / %d   ", name.c_str(), k + 1, pairs);
    if (!rv.found && !rg.found) {
      ++unreachable;
      continue;
    }
    if (!rg.found) {
      ++grid_failed;  // a passage the grid's whole free cells do not fit through
      continue;
    }
    if (!rv.found) {
      ++vis_failed;
      continue;
    }
    vis_ms.push_back(va);
    grid_ms.push_back(gb);
    ratio.push_back(rv.length_m / rg.length_m);
    time_ratio.push_back(gb / va);
    if (rv.length_m > rg.length_m + 1e-9) ++vis_longer;
    if (rv.path.size() > 2) {  // the straight line is blocked: the graph is searched
      bent_vis_ms.push_back(va);
      bent_ratio.push_back(rv.length_m / rg.length_m);
    }
  }
  std::fprintf(stderr, "\n");
  const Quantiles qv = quantiles(vis_ms), qg = quantiles(grid_ms), qr = quantiles(ratio), qt = quantiles(time_ratio);
  json j = {{"map", name},
            {"cells", {grid.width, grid.height}},
            {"resolution_m", grid.resolution},
            {"size_m", {size.x(), size.y()}},
            {"obstacle_rings", pm.stats.rings},
            {"obstacle_vertices", pm.stats.vertices},
            {"obstacle_vertices_traced", pm.stats.vertices_traced},
            {"specks_dropped", pm.stats.specks_dropped},
            {"grown_pieces", pm.grown.pieces.size()},
            {"graph_vertices", vis.vertexCount()},
            {"graph_edges", vis.edgeCount()},
            {"obstacles_ms", obstacles_ms},
            {"graph_build_ms", graph_ms},
            {"grid_build_ms", grid_build_ms},
            {"pairs", pairs},
            {"compared", ratio.size()},
            {"unreachable", unreachable},
            {"grid_failed", grid_failed},
            {"visibility_failed", vis_failed},
            {"visibility_longer_than_grid", vis_longer},
            {"visibility_plan_ms", {{"median", qv.median}, {"p99", qv.p99}}},
            {"grid_plan_ms", {{"median", qg.median}, {"p99", qg.p99}}},
            {"length_ratio_visibility_over_grid",
             {{"median", qr.median}, {"min", ratio.empty() ? 0.0 : *std::min_element(ratio.begin(), ratio.end())},
              {"max", ratio.empty() ? 0.0 : *std::max_element(ratio.begin(), ratio.end())}}},
            {"time_ratio_grid_over_visibility", {{"median", qt.median}}},
            {"bent_pairs", bent_vis_ms.size()},
            {"bent_visibility_plan_ms", {{"median", quantiles(bent_vis_ms).median}, {"p99", quantiles(bent_vis_ms).p99}}},
            {"bent_length_ratio_median", quantiles(bent_ratio).median}};
  std::printf("%s: %ld x %ld cells, %zu graph vertices, %zu edges (obstacles %.0f ms, graph %.0f ms, grid %.0f ms)\n",
              name.c_str(), grid.width, grid.height, vis.vertexCount(), vis.edgeCount(), obstacles_ms, graph_ms,
              grid_build_ms);
  std::printf("  %zu pairs compared (%d unreachable, %d grid-only failures): visibility %.3f / %.3f ms, grid A* %.2f / "
              "%.2f ms (median / p99)\n",
              ratio.size(), unreachable, grid_failed, qv.median, qv.p99, qg.median, qg.p99);
  std::printf("  length visibility / grid: median %.4f (%.1f%% shorter), min %.4f, max %.4f; never longer: %s; time "
              "grid / visibility: %.1fx\n",
              qr.median, 100 * (1 - qr.median), ratio.empty() ? 0.0 : *std::min_element(ratio.begin(), ratio.end()),
              ratio.empty() ? 0.0 : *std::max_element(ratio.begin(), ratio.end()), vis_longer == 0 ? "yes" : "NO",
              qt.median);
  std::printf("  %zu pairs whose straight line is blocked: visibility %.3f / %.3f ms (median / p99), length ratio median "
              "%.4f\n",
              bent_vis_ms.size(), quantiles(bent_vis_ms).median, quantiles(bent_vis_ms).p99, quantiles(bent_ratio).median);
  if (incremental) {
    // One new obstacle on the path: a box across its longest segment, added to a planner built
    // without it, then the path re-planned; against a planner built from scratch with it.
    std::vector<double> inc_ms, scratch_ms;
    int same = 0, trials = 0;
    for (int k = 0; k < 20; ++k) {
      const Vec2 s = sample(), t = sample();
      VisibilityPlanner p(pm.grown, {}, 1);
      const PlanResult before = p.plan(s, t);
      if (!before.found || before.path.size() < 2) continue;
      std::size_t longest = 1;
      for (std::size_t i = 1; i < before.path.size(); ++i)
        if ((before.path[i] - before.path[i - 1]).norm() > (before.path[longest] - before.path[longest - 1]).norm()) longest = i;
      const Vec2 mid = 0.5 * (before.path[longest] + before.path[longest - 1]);
      if ((before.path[longest] - before.path[longest - 1]).norm() < 4 * grow.robot_width_m) continue;
      const Ring box{{mid + Vec2(-0.3, -0.3), mid + Vec2(0.3, -0.3), mid + Vec2(0.3, 0.3), mid + Vec2(-0.3, 0.3)}};
      const GrownObstacles g = growObstacles({box}, grow);
      const auto a = Clock::now();
      p.addObstacles(g);
      const PlanResult after = p.plan(s, t);
      inc_ms.push_back(msSince(a));
      GrownObstacles all = pm.grown;
      append(all, g);
      const auto b = Clock::now();
      const VisibilityPlanner fresh(all, {}, 1);
      const PlanResult again = fresh.plan(s, t);
      scratch_ms.push_back(msSince(b));
      ++trials;
      if (after.found == again.found && std::abs(after.length_m - again.length_m) < 1e-9) ++same;
    }
    const Quantiles qi = quantiles(inc_ms), qs = quantiles(scratch_ms);
    j["incremental"] = {{"trials", trials},
                        {"same_as_from_scratch", same},
                        {"add_obstacle_and_replan_ms", {{"median", qi.median}, {"p99", qi.p99}}},
                        {"rebuild_and_replan_ms", {{"median", qs.median}, {"p99", qs.p99}}}};
    std::printf("  one new obstacle on the path: add + re-plan %.3f ms median (p99 %.3f), rebuild + plan %.1f ms; same path "
                "as from scratch in %d of %d\n",
                qi.median, qi.p99, qs.median, same, trials);
  }
  return j;
}

int runBench(int argc, char** argv) {
  CLI::App app{
      "The planning benchmark (selfloc bench plan): on each map, random start/goal pairs planned by the\n"
      "visibility graph and by an 8-connected grid A* on the same grown map (cells free when no grown\n"
      "obstacle touches them), in the same run, one thread: plan_ms median and p99, the length ratio\n"
      "(the visibility path is never longer) and the time ratio. Maps: --map YAML (e.g. the map\n"
      "`selfloc integrate` makes of a real log), a generated 50 m x 50 m map (the 20 ms and the 5 ms\n"
      "incremental targets) and a generated 100 m x 100 m map with a few thousand vertices.",
      "selfloc plan bench"};
  std::vector<std::string> maps;
  std::string json_path;
  GrowOptions grow;
  ObstacleOptions obst;
  std::string unknown = "obstacle";
  int pairs = 100;
  std::uint32_t seed = 1;
  bool no_generated = false;
  app.add_option("--map", maps, "map_server YAML to benchmark on (repeatable)");
  app.add_option("--pairs", pairs, "random start/goal pairs per map")->capture_default_str();
  app.add_option("--robot-width", grow.robot_width_m, "robot width (m)")->capture_default_str();
  app.add_option("--seed", seed, "random seed of the pairs and maps")->capture_default_str();
  app.add_option("--json", json_path, "write the figures as JSON");
  app.add_flag("--no-generated", no_generated, "only the --map maps");
  addObstacleOptions(app, obst, unknown);
  if (const int rc = parse(app, argc, argv); rc >= 0) return rc;
  obst.unknown_is_obstacle = unknown == "obstacle";
  if (pairs < 1 || pairs > 100000) throw InvalidArgument("--pairs must be in [1, 100000]");
  grow.validate();
  json out = {{"machine", machine()}, {"hardware_threads", std::thread::hardware_concurrency()}, {"threads", 1},
              {"robot_width_m", grow.robot_width_m}, {"maps", json::array()}};
  std::printf("machine: %s, %u hardware threads; one thread; robot %.2f m wide\n", machine().c_str(),
              std::thread::hardware_concurrency(), grow.robot_width_m);
  for (const std::string& m : maps) out["maps"].push_back(benchMap(m, readMapServer(m), grow, obst, pairs, seed, true));
  if (!no_generated) {
    exploration::GeneratedMapOptions g50;
    g50.size_m = 50;
    g50.boxes = 30;
    g50.seed = seed;
    out["maps"].push_back(benchMap("generated-50m", exploration::generatedMap(g50), grow, obst, pairs, seed, true));
    exploration::GeneratedMapOptions g100;
    g100.size_m = 100;
    g100.boxes = 250;
    g100.seed = seed;
    out["maps"].push_back(benchMap("generated-100m", exploration::generatedMap(g100), grow, obst, pairs, seed, false));
  }
  if (!json_path.empty()) {
    writeFileAtomically(json_path, out.dump(2) + "\n");
    std::printf("wrote %s\n", json_path.c_str());
  }
  return 0;
}

}  // namespace

int runPlanCommand(int argc, char** argv) {
  if (argc >= 2 && std::string(argv[1]) == "explore") return runExplore(argc - 1, argv + 1);
  if (argc >= 2 && std::string(argv[1]) == "bench") return runBench(argc - 1, argv + 1);
  return runPlan(argc, argv);
}

}  // namespace selfloc::cli
