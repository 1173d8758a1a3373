#include "sensors/sim/floorcam_render.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "engine/error.h"

namespace selfloc::sim {

namespace {
void requireFinite(double v, const char* what) {
  if (!std::isfinite(v)) throw InvalidArgument(std::string("floor camera: ") + what + " is not finite");
}
}  // namespace

void FloorCameraModel::validate() const {
  if (width <= 0 || height <= 0) throw InvalidArgument("floor camera: width and height must be positive");
  for (auto [v, n] : {std::pair{fx_px, "fx_px"}, {fy_px, "fy_px"}, {cx_px, "cx_px"}, {cy_px, "cy_px"},
                      {skew, "skew"}, {x_m, "x_m"}, {y_m, "y_m"}, {z_m, "z_m"}, {yaw_rad, "yaw_rad"},
                      {pitch_rad, "pitch_rad"}, {roll_rad, "roll_rad"}})
    requireFinite(v, n);
  if (!(fx_px > 0.0) || !(fy_px > 0.0)) throw InvalidArgument("floor camera: fx_px and fy_px must be > 0");
  if (!(z_m > 0.0)) throw InvalidArgument("floor camera: z_m (height above the floor) must be > 0");
  if (!(pitch_rad > 0.0 && pitch_rad < std::numbers::pi / 2))
    throw InvalidArgument("floor camera: pitch_rad must be in (0, pi/2): the camera looks forward and down");
}

Eigen::Matrix3d FloorCameraModel::K() const {
  Eigen::Matrix3d k;
  k << fx_px, skew * fx_px, cx_px, 0, fy_px, cy_px, 0, 0, 1;
  return k;
}

Eigen::Matrix3d FloorCameraModel::R_robot_camera() const {
  Eigen::Matrix3d base;  // camera x right = robot -y, camera y down = robot -z, optical axis = robot x
  base.col(0) = Eigen::Vector3d(0, -1, 0);
  base.col(1) = Eigen::Vector3d(0, 0, -1);
  base.col(2) = Eigen::Vector3d(1, 0, 0);
  // A positive rotation about robot y turns the forward axis down.
  return (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()))
             .toRotationMatrix() *
         base * Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

const char* floorTextureName(FloorTexture t) {
  switch (t) {
    case FloorTexture::tiles: return "tiles";
    case FloorTexture::wood: return "wood";
    case FloorTexture::carpet: return "carpet";
    case FloorTexture::noise: return "noise";
    case FloorTexture::speckle: return "speckle";
  }
  return "?";
}

std::vector<FloorTexture> allFloorTextures() {
  return {FloorTexture::tiles, FloorTexture::wood, FloorTexture::carpet, FloorTexture::noise,
          FloorTexture::speckle};
}

FloorTexture parseFloorTexture(const std::string& name) {
  for (FloorTexture t : allFloorTextures())
    if (name == floorTextureName(t)) return t;
  throw InvalidArgument("unknown floor texture '" + name + "' (one of: tiles, wood, carpet, noise, speckle)");
}

std::vector<Vec2> CalibrationSquare::vertices() const {
  const Pose2 p(center_world.x(), center_world.y(), yaw_rad);
  const double h = 0.5 * side_m;
  return {p.apply({-h, -h}), p.apply({h, -h}), p.apply({h, h}), p.apply({-h, h})};
}

void FloorRenderOptions::validate() const {
  if (supersampling < 1 || supersampling > 16)
    throw InvalidArgument("floor render: supersampling must be in [1, 16]");
  for (auto [v, n] : {std::pair{blur_sigma_px, "blur_sigma_px"}, {gradient, "gradient"},
                      {vignetting, "vignetting"}, {noise_sigma, "noise_sigma"}})
    if (!(v >= 0.0) || !std::isfinite(v)) throw InvalidArgument(std::string("floor render: ") + n + " must be >= 0");
  if (gradient >= 1.5 || vignetting >= 0.9) throw InvalidArgument("floor render: gradient or vignetting too large");
  if (!(box_height_m > 0.0) || !(wall_height_m > 0.0))
    throw InvalidArgument("floor render: box_height_m and wall_height_m must be > 0");
  if (!(square_albedo > 0.0 && square_albedo <= 1.0))
    throw InvalidArgument("floor render: square_albedo must be in (0, 1]");
}

FloorScene FloorScene::fromPlan(const FloorPlan& plan, const std::vector<std::string>& closed_doors) {
  FloorScene s;
  s.walls = plan.walls;
  for (const auto& name : closed_doors) {
    bool found = false;
    for (const auto& d : plan.doors)
      if (d.name == name) {
        s.walls.push_back(d.leaf);
        found = true;
      }
    if (!found) throw InvalidArgument("floor plan has no door named '" + name + "'");
  }
  s.boxes = plan.boxes;
  return s;
}

Eigen::Matrix3d robotFloorHomography(const FloorCameraModel& camera) {
  camera.validate();
  const Eigen::Matrix3d Rt = camera.R_robot_camera().transpose();
  Eigen::Matrix3d A;
  A.col(0) = Eigen::Vector3d::UnitX();
  A.col(1) = Eigen::Vector3d::UnitY();
  A.col(2) = -camera.centre_robot();
  return camera.K() * Rt * A;  // robot floor (x, y, 1) -> camera frame -> pixel
}

vision::FloorCalibration trueFloorCalibration(const FloorCameraModel& camera, const CalibrationSquare& square,
                                              const Pose2& robot_pose_world_first) {
  const Eigen::Matrix3d G = robotFloorHomography(camera);
  const Pose2 world_to_robot = robot_pose_world_first.inverse();
  std::vector<Vec2> vr, px;
  for (const Vec2& w : square.vertices()) {
    vr.push_back(world_to_robot.apply(w));
    const Eigen::Vector3d q = G * Eigen::Vector3d(vr.back().x(), vr.back().y(), 1.0);
    if (!(q.z() > 0.0)) throw InvalidArgument("trueFloorCalibration: a square vertex is behind the camera");
    px.push_back(Vec2(q.x() / q.z(), q.y() / q.z()));
  }
  // CAMERA.md's frame S: the vertex with the largest v (within 1 px: the smaller u).
  std::size_t k = 0;
  for (std::size_t i = 1; i < 4; ++i) {
    const bool lower = px[i].y() > px[k].y() + 1.0 ||
                       (std::abs(px[i].y() - px[k].y()) <= 1.0 && px[i].x() < px[k].x());
    if (lower) k = i;
  }
  const Vec2 o = vr[k], e = vr[(k + 1) % 4] - vr[k];  // vertices() runs counter-clockwise from above
  vision::FloorCalibration c;
  c.image_width = camera.width;
  c.image_height = camera.height;
  c.T = vision::FloorTransform::fromPose(Pose2(o.x(), o.y(), std::atan2(e.y(), e.x())));
  const Pose2 t = c.T.pose();
  Eigen::Matrix3d Ts;
  Ts << std::cos(t.theta), -std::sin(t.theta), t.x, std::sin(t.theta), std::cos(t.theta), t.y, 0, 0, 1;
  c.M = vision::cameraMatrixFromHomography(G * Ts);
  return c;
}

namespace {

// ---- procedural floor textures: functions of the world position, so every frame sees the same floor ----
inline std::uint32_t hash3(std::int64_t x, std::int64_t y, std::uint32_t seed) {
  std::uint64_t h = static_cast<std::uint64_t>(x) * 0x9E3779B97F4A7C15ull ^
                    (static_cast<std::uint64_t>(y) + 0x632BE59BD9B4E019ull) * 0xC2B2AE3D27D4EB4Full ^
                    (static_cast<std::uint64_t>(seed) << 17);
  h ^= h >> 31;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 27;
  h *= 0x94D049BB133111EBull;
  h ^= h >> 32;
  return static_cast<std::uint32_t>(h);
}
inline double hash01(std::int64_t x, std::int64_t y, std::uint32_t seed) {
  return hash3(x, y, seed) * (1.0 / 4294967296.0);
}
// Value noise in [0, 1] on a unit lattice with smooth (Hermite) interpolation.
inline double valueNoise(double x, double y, std::uint32_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  double tx = x - fx, ty = y - fy;
  tx = tx * tx * (3 - 2 * tx);
  ty = ty * ty * (3 - 2 * ty);
  const double a = hash01(ix, iy, seed), b = hash01(ix + 1, iy, seed);
  const double c = hash01(ix, iy + 1, seed), d = hash01(ix + 1, iy + 1, seed);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}
inline double fbm(double x, double y, std::uint32_t seed, int octaves) {
  double sum = 0, amp = 0.5, norm = 0;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * valueNoise(x, y, seed + 101u * o);
    norm += amp;
    x *= 2.03;
    y *= 2.03;
    amp *= 0.5;
  }
  return sum / norm;
}

using Rgb = Eigen::Array3d;  // linear reflectance, red green blue

Rgb floorAlbedo(FloorTexture t, double x, double y, std::uint32_t seed) {
  switch (t) {
    case FloorTexture::tiles: {
      const double size = 0.30, grout = 0.006;
      const double gx = x / size, gy = y / size;
      const double fx = (gx - std::floor(gx)) * size, fy = (gy - std::floor(gy)) * size;
      if (fx < grout || fy < grout) return Rgb(0.27, 0.26, 0.25);
      const double k = 1.0 + 0.10 * (hash01(static_cast<std::int64_t>(std::floor(gx)),
                                            static_cast<std::int64_t>(std::floor(gy)), seed) - 0.5);
      const double m = 1.0 + 0.12 * (fbm(x * 18, y * 18, seed + 7, 3) - 0.5);
      return Rgb(0.56, 0.50, 0.43) * (k * m);
    }
    case FloorTexture::wood: {
      const double width = 0.12, length = 1.1;
      const double py = std::floor(y / width);
      const auto iy = static_cast<std::int64_t>(py);
      const double off = hash01(iy, 17, seed) * length;
      const double px = std::floor((x + off) / length);
      const auto ix = static_cast<std::int64_t>(px);
      const double in_y = y - py * width, in_x = x + off - px * length;
      if (in_y < 0.002 || in_x < 0.002) return Rgb(0.16, 0.10, 0.06);  // seams between planks
      const double k = 1.0 + 0.22 * (hash01(ix, iy, seed + 3) - 0.5);
      const double grain = std::sin(2 * std::numbers::pi * (in_y * 55 + 2.0 * valueNoise(x * 2.5, in_y * 8, seed + ix)));
      const double m = 1.0 + 0.10 * grain + 0.08 * (fbm(x * 6, y * 40, seed + 11, 2) - 0.5);
      return Rgb(0.50, 0.31, 0.16) * (k * m);
    }
    case FloorTexture::carpet: {
      const double fib = valueNoise(x * 450, y * 450, seed) - 0.5;
      const double tuft = fbm(x * 60, y * 60, seed + 5, 3) - 0.5;
      const double m = 1.0 + 0.45 * fib + 0.25 * tuft;
      return Rgb(0.30, 0.33, 0.44) * m;
    }
    case FloorTexture::noise: {
      const auto ix = static_cast<std::int64_t>(std::floor(x * 350)), iy = static_cast<std::int64_t>(std::floor(y * 350));
      const double g = 0.16 * (hash01(ix, iy, seed) - 0.5);
      return Rgb(0.44 + g + 0.05 * (hash01(ix, iy, seed + 1) - 0.5), 0.46 + g, 0.38 + g);
    }
    case FloorTexture::speckle: {
      const double cell = 0.012;
      Rgb base = Rgb(0.50, 0.48, 0.45) * (1.0 + 0.08 * (fbm(x * 8, y * 8, seed + 9, 2) - 0.5));
      const double cx = std::floor(x / cell), cy = std::floor(y / cell);
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const auto ix = static_cast<std::int64_t>(cx) + dx, iy = static_cast<std::int64_t>(cy) + dy;
          const double h = hash01(ix, iy, seed + 21);
          if (h > 0.6) continue;
          const double sx = (ix + hash01(ix, iy, seed + 22)) * cell, sy = (iy + hash01(ix, iy, seed + 23)) * cell;
          const double r = 0.001 + 0.003 * hash01(ix, iy, seed + 24);
          if ((x - sx) * (x - sx) + (y - sy) * (y - sy) < r * r)
            return h < 0.3 ? Rgb(0.16, 0.15, 0.15) : Rgb(0.62, 0.55, 0.40);
        }
      return base;
    }
  }
  return Rgb(0.5, 0.5, 0.5);
}

struct Panel {  // a vertical rectangle: a wall or a box side
  Vec2 a, b;
  double height;
  Rgb colour;
  Vec2 normal;  // horizontal unit normal
};
struct Top {  // a box's top
  Pose2 frame;
  double half_w, half_h, height;
  Rgb colour;
};

Rgb boxColour(std::size_t k) {
  static const Rgb palette[] = {{0.55, 0.36, 0.20}, {0.18, 0.30, 0.55}, {0.62, 0.12, 0.10},
                                {0.20, 0.45, 0.22}, {0.75, 0.70, 0.60}, {0.12, 0.12, 0.13},
                                {0.65, 0.55, 0.15}};
  return palette[k % (sizeof(palette) / sizeof(palette[0]))];
}

struct Hit {
  enum Kind { none, floor, panel, top } kind = none;
  double t = std::numeric_limits<double>::infinity();
  std::size_t index = 0;
};

class Tracer {
 public:
  Tracer(const FloorScene& scene, const FloorRenderOptions& o) : opt_(o) {
    for (const auto& w : scene.walls) {
      const Vec2 d = w.b - w.a;
      if (d.norm() <= 0) continue;
      panels_.push_back({w.a, w.b, o.wall_height_m, Rgb(0.66, 0.64, 0.60), Vec2(-d.y(), d.x()).normalized()});
    }
    for (std::size_t k = 0; k < scene.boxes.size(); ++k) {
      const Box& b = scene.boxes[k];
      for (const Segment& s : boxSides(b)) {
        const Vec2 d = s.b - s.a;
        panels_.push_back({s.a, s.b, o.box_height_m, boxColour(k), Vec2(d.y(), -d.x()).normalized()});
      }
      tops_.push_back({Pose2(b.center.x(), b.center.y(), b.yaw), b.half_w, b.half_h, o.box_height_m, boxColour(k)});
    }
    if (scene.square) {
      square_ = true;
      sq_inv_ = Pose2(scene.square->center_world.x(), scene.square->center_world.y(), scene.square->yaw_rad).inverse();
      sq_half_ = 0.5 * scene.square->side_m;
    }
  }

  Hit trace(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    Hit h;
    if (d.z() < 0.0) {
      h.kind = Hit::floor;
      h.t = -o.z() / d.z();
    }
    for (std::size_t i = 0; i < panels_.size(); ++i) {
      const Panel& p = panels_[i];
      const Vec2 e = p.b - p.a;
      const double den = d.x() * (-e.y()) + d.y() * e.x();  // det [d_xy, -e]
      if (den == 0.0) continue;
      const Vec2 r(p.a.x() - o.x(), p.a.y() - o.y());
      const double t = (r.x() * (-e.y()) + r.y() * e.x()) / den;
      const double s = (d.x() * r.y() - d.y() * r.x()) / den;
      if (!(t > 1e-9) || t >= h.t || s < 0.0 || s > 1.0) continue;
      const double z = o.z() + t * d.z();
      if (z < 0.0 || z > p.height) continue;
      h = {Hit::panel, t, i};
    }
    if (d.z() != 0.0)
      for (std::size_t i = 0; i < tops_.size(); ++i) {
        const Top& b = tops_[i];
        const double t = (b.height - o.z()) / d.z();
        if (!(t > 1e-9) || t >= h.t) continue;
        const Vec2 l = b.frame.inverse().apply(Vec2(o.x() + t * d.x(), o.y() + t * d.y()));
        if (std::abs(l.x()) <= b.half_w && std::abs(l.y()) <= b.half_h) h = {Hit::top, t, i};
      }
    return h;
  }

  Rgb shade(const Hit& h, const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    const Eigen::Vector3d p = o + h.t * d;
    switch (h.kind) {
      case Hit::floor: {
        if (square_) {
          const Vec2 l = sq_inv_.apply(Vec2(p.x(), p.y()));
          if (std::abs(l.x()) <= sq_half_ && std::abs(l.y()) <= sq_half_) return Rgb::Constant(opt_.square_albedo);
        }
        return floorAlbedo(opt_.texture, p.x(), p.y(), opt_.texture_seed);
      }
      case Hit::panel: {
        const Panel& q = panels_[h.index];
        // A light from above and one side, so faces of a box differ in brightness.
        const double lambert = 0.55 + 0.35 * std::abs(q.normal.dot(Vec2(0.6, 0.8)));
        const double n = 1.0 + 0.06 * (valueNoise((p.x() + p.y()) * 40, p.z() * 40, 5u + h.index) - 0.5);
        return q.colour * (lambert * n);
      }
      case Hit::top: return tops_[h.index].colour * 1.05;
      case Hit::none: break;
    }
    return Rgb(0.05, 0.05, 0.06);  // nothing: above the horizon with no wall
  }

 private:
  const FloorRenderOptions& opt_;
  std::vector<Panel> panels_;
  std::vector<Top> tops_;
  bool square_ = false;
  Pose2 sq_inv_;
  double sq_half_ = 0.0;
};

}  // namespace

RenderedFloorFrame renderFloorCamera(const FloorScene& scene, const Pose2& robot_pose_world,
                                     const FloorCameraModel& camera, const FloorRenderOptions& options) {
  camera.validate();
  options.validate();
  const Tracer tracer(scene, options);
  // Ray direction in the world frame as a linear function of (u, v, 1).
  const Eigen::Matrix3d Rw = Eigen::AngleAxisd(robot_pose_world.theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d A = Rw * camera.R_robot_camera() * camera.K().inverse();
  const Vec2 c_xy = robot_pose_world.apply(Vec2(camera.x_m, camera.y_m));
  const Eigen::Vector3d origin(c_xy.x(), c_xy.y(), camera.z_m);

  const int W = camera.width, H = camera.height, S = options.supersampling;
  cv::Mat linear(H, W, CV_32FC3);
  RenderedFloorFrame out;
  out.free_mask = cv::Mat(H, W, CV_8UC1);
  const double ca = std::cos(options.gradient_angle_rad), sa = std::sin(options.gradient_angle_rad);
  for (int v = 0; v < H; ++v) {
    auto* row = linear.ptr<cv::Vec3f>(v);
    auto* mrow = out.free_mask.ptr<std::uint8_t>(v);
    for (int u = 0; u < W; ++u) {
      Rgb sum = Rgb::Zero();
      for (int j = 0; j < S; ++j)
        for (int i = 0; i < S; ++i) {
          const double su = u - 0.5 + (i + 0.5) / S, sv = v - 0.5 + (j + 0.5) / S;
          const Eigen::Vector3d d = A * Eigen::Vector3d(su, sv, 1.0);
          sum += tracer.shade(tracer.trace(origin, d), origin, d);
        }
      const Eigen::Vector3d dc = A * Eigen::Vector3d(u, v, 1.0);
      mrow[u] = tracer.trace(origin, dc).kind == Hit::floor ? 255 : 0;
      // Illumination: a linear gradient across the image and vignetting towards the corners.
      const double nx = (u + 0.5) / W - 0.5, ny = (v + 0.5) / H - 0.5;
      const double gain = (1.0 + options.gradient * (nx * ca + ny * sa)) * (1.0 - options.vignetting * 2.0 * (nx * nx + ny * ny));
      const Rgb c = sum * (gain * 255.0 / (S * S));
      row[u] = cv::Vec3f(static_cast<float>(c[2]), static_cast<float>(c[1]), static_cast<float>(c[0]));  // BGR
    }
  }
  if (options.blur_sigma_px > 0.0) cv::GaussianBlur(linear, linear, cv::Size(0, 0), options.blur_sigma_px);
  if (options.noise_sigma > 0.0) {
    cv::Mat noise(H, W, CV_32FC3);
    cv::RNG rng(options.noise_seed * 2654435761u + 12345u);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, options.noise_sigma);
    linear += noise;
  }
  linear.convertTo(out.image, CV_8UC3);  // rounds and saturates to 0..255
  return out;
}

std::vector<std::string> floorCameraPresetNames() { return {"default", "wide", "tele"}; }

FloorCameraModel floorCameraPreset(const std::string& name) {
  FloorCameraModel c;
  if (name == "default") return c;
  if (name == "wide") {
    c.fx_px = c.fy_px = 380.0;
    c.z_m = 0.45;
    c.x_m = 0.10;
    c.pitch_rad = degToRad(45.0);
    c.yaw_rad = degToRad(3.0);
    c.roll_rad = degToRad(1.5);
    return c;
  }
  if (name == "tele") {
    c.fx_px = 900.0;
    c.fy_px = 905.0;
    c.cx_px = 390.2;
    c.cy_px = 281.7;
    c.z_m = 0.90;
    c.x_m = 0.25;
    c.y_m = -0.06;
    c.pitch_rad = degToRad(34.0);
    c.yaw_rad = degToRad(-2.0);
    return c;
  }
  throw InvalidArgument("unknown floor camera '" + name + "' (one of: default, wide, tele)");
}

CalibrationSequence makeCalibrationSequence(const FloorCameraModel& camera, const CalibrationSequenceSpec& spec) {
  camera.validate();
  // Where the optical axis meets the floor, robot at the origin.
  const Eigen::Vector3d axis = camera.R_robot_camera().col(2);
  const Eigen::Vector3d hit = camera.centre_robot() - camera.z_m / axis.z() * axis;
  CalibrationSequence seq;
  seq.square = spec.square;
  seq.square.center_world = Vec2(hit.x(), hit.y());
  seq.square.yaw_rad = spec.square_yaw_rad;
  const Eigen::Matrix3d G = robotFloorHomography(camera);
  auto inView = [&](const Pose2& pose) {
    for (const Vec2& w : seq.square.vertices()) {
      const Vec2 r = pose.inverse().apply(w);
      const Eigen::Vector3d q = G * Eigen::Vector3d(r.x(), r.y(), 1.0);
      if (!(q.z() > 0)) return false;
      const double u = q.x() / q.z(), v = q.y() / q.z();
      if (u < spec.margin_px || v < spec.margin_px || u > camera.width - 1 - spec.margin_px ||
          v > camera.height - 1 - spec.margin_px)
        return false;
    }
    return true;
  };
  // Turns about the robot's centre and translations, so that T is determined (CAMERA.md).
  const Pose2 pattern[] = {{0, 0, 0},
                           {-0.12, 0.0, 0.0},
                           {0.0, 0.0, degToRad(12)},
                           {0.0, 0.0, degToRad(-12)},
                           {-0.10, 0.08, degToRad(20)},
                           {-0.08, -0.10, degToRad(-22)},
                           {0.08, 0.04, degToRad(6)},
                           {-0.20, 0.05, degToRad(-5)},
                           {-0.05, 0.15, degToRad(28)},
                           {-0.05, -0.15, degToRad(-28)},
                           {0.0, 0.0, degToRad(5)}};
  for (const Pose2& p : pattern) {
    if (static_cast<int>(seq.robot_poses_world.size()) >= spec.max_views) break;
    if (inView(p)) seq.robot_poses_world.push_back(p);
    else if (seq.robot_poses_world.empty())
      throw InvalidArgument("calibration sequence: the square does not fit in the first image");
  }
  if (static_cast<int>(seq.robot_poses_world.size()) < spec.min_views)
    throw InvalidArgument("calibration sequence: only " + std::to_string(seq.robot_poses_world.size()) +
                          " poses show the whole square");
  seq.truth = trueFloorCalibration(camera, seq.square, seq.robot_poses_world.front());
  return seq;
}

}  // namespace selfloc::sim
