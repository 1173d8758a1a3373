#include "sensors/sim/omni_render.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "engine/error.h"

namespace selfloc::sim {
namespace {

using Eigen::Vector3d;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = 1e-9;

// Surface keys: which surface a sample sees (pixels whose corners see different keys are supersampled).
constexpr int kHousing = -1, kFloor = 0, kCeiling = 1, kPlate = 2, kFirstFace = 3;

struct VFace {                 // a vertical rectangle over the segment a-b, z in [z0, z1]
  Vec2 a, b;
  double z0, z1;
  double grey;
  Vec2 normal;                 // unit; two-sided faces turn it toward the viewer
  bool two_sided;
};

struct HRect {                 // the underside of a lintel
  Vec2 lo, hi;
  double z;
  double grey;
};

struct Scene {
  std::vector<VFace> faces;
  std::vector<HRect> undersides;
  double ceiling_m, ceiling_grey, floor_grey;
};

Scene buildScene(const OmniPlan& plan) {
  Scene s{{}, {}, plan.ceiling_m, plan.ceiling_grey, plan.floor_grey};
  for (const auto& w : plan.walls) {
    const Vec2 t = (w.b - w.a).normalized();
    s.faces.push_back({w.a, w.b, 0.0, plan.ceiling_m, w.grey, Vec2(t.y(), -t.x()), true});
  }
  for (const auto& b : plan.blocks) {
    const Vec2 c[4] = {{b.lo.x(), b.lo.y()}, {b.hi.x(), b.lo.y()}, {b.hi.x(), b.hi.y()}, {b.lo.x(), b.hi.y()}};
    for (int k = 0; k < 4; ++k) {
      const Vec2 t = (c[(k + 1) % 4] - c[k]).normalized();
      s.faces.push_back({c[k], c[(k + 1) % 4], b.z_bottom_m, plan.ceiling_m, b.grey, Vec2(t.y(), -t.x()), false});
    }
    if (b.z_bottom_m > 0.0) s.undersides.push_back({b.lo, b.hi, b.z_bottom_m, b.grey});
  }
  return s;
}

std::uint32_t hash3(std::int64_t x, std::int64_t y, std::uint32_t seed) {
  std::uint64_t h = static_cast<std::uint64_t>(x) * 0x9E3779B97F4A7C15ull ^
                    static_cast<std::uint64_t>(y) * 0xC2B2AE3D27D4EB4Full ^ (seed * 0x165667B19E3779F9ull);
  h ^= h >> 29;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 32;
  return static_cast<std::uint32_t>(h);
}

// Smooth value noise in [-1, 1]: hashed lattice values blended with a smoothstep.
double valueNoise(double x, double y, std::uint32_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  double tx = x - fx, ty = y - fy;
  tx = tx * tx * (3 - 2 * tx);
  ty = ty * ty * (3 - 2 * ty);
  auto v = [&](std::int64_t a, std::int64_t b) { return hash3(a, b, seed) / 2147483647.5 - 1.0; };
  const double top = v(ix, iy) + tx * (v(ix + 1, iy) - v(ix, iy));
  const double bot = v(ix, iy + 1) + tx * (v(ix + 1, iy + 1) - v(ix, iy + 1));
  return top + ty * (bot - top);
}

double texture(double x, double y, std::uint32_t seed, double amplitude) {
  return amplitude * (0.7 * valueNoise(x / 0.35, y / 0.35, seed) + 0.3 * valueNoise(x / 0.08, y / 0.08, seed + 7));
}

struct Hit {
  double s = kInf;
  int key = kHousing;
  double grey = 0.0;
};

struct Tracer {
  const Scene& scene;
  const OmniRenderOptions& opt;
  Vec2 robot_xy;
  Vec2 light;

  // The nearest surface along X(s) = O + s R, s > 0 (world frame).
  Hit trace(const Vector3d& O, const Vector3d& R) const {
    Hit best;
    const Vec2 o(O.x(), O.y()), r(R.x(), R.y());
    if (R.z() < 0.0) {
      // The robot's top plate lies between the mirror and the floor.
      const double sp = (opt.plate_height_m - O.z()) / R.z();
      if (sp > kEps && (o + sp * r - robot_xy).norm() <= opt.robot_radius_m) {
        best = {sp, kPlate, opt.plate_grey};
      } else {
        const double sf = -O.z() / R.z();
        const Vec2 f = o + sf * r;
        best = {sf, kFloor, scene.floor_grey + texture(f.x(), f.y(), 11, opt.texture_amplitude)};
      }
    } else if (R.z() > 0.0) {
      best = {(scene.ceiling_m - O.z()) / R.z(), kCeiling, scene.ceiling_grey};
    }
    for (std::size_t k = 0; k < scene.faces.size(); ++k) {
      const VFace& f = scene.faces[k];
      const Vec2 e = f.b - f.a;
      const double den = r.x() * e.y() - r.y() * e.x();
      if (std::abs(den) < 1e-15) continue;
      const Vec2 w = f.a - o;
      const double s = (w.x() * e.y() - w.y() * e.x()) / den;
      if (s <= kEps || s >= best.s) continue;
      const double t = (w.x() * r.y() - w.y() * r.x()) / den;
      if (t < 0.0 || t > 1.0) continue;
      const double z = O.z() + s * R.z();
      if (z < f.z0 || z > f.z1) continue;
      Vec2 n = f.normal;
      if (f.two_sided && n.dot(r) > 0.0) n = -n;
      const double lit = (1.0 - opt.shading) + opt.shading * (0.5 + 0.5 * n.dot(light));
      const double along = t * e.norm();
      best = {s, kFirstFace + static_cast<int>(k),
              f.grey * lit + texture(along + 13.0 * k, z, 23, opt.texture_amplitude)};
    }
    if (R.z() > 0.0) {
      for (std::size_t k = 0; k < scene.undersides.size(); ++k) {
        const HRect& u = scene.undersides[k];
        const double s = (u.z - O.z()) / R.z();
        if (s <= kEps || s >= best.s) continue;
        const Vec2 p = o + s * r;
        if (p.x() < u.lo.x() || p.x() > u.hi.x() || p.y() < u.lo.y() || p.y() > u.hi.y()) continue;
        best = {s, kFirstFace + static_cast<int>(scene.faces.size() + k), 0.8 * u.grey};
      }
    }
    return best;
  }
};

// A surface's colour: its grey with a slight tint per surface, so the image is colour.
cv::Vec3f tinted(int key, double grey) {
  if (key == kHousing) return cv::Vec3f(grey, grey, grey);
  const std::uint32_t h = hash3(key, 3, 5);
  const double tb = 1.0 + 0.06 * ((h & 255) / 255.0 - 0.5), tr = 1.0 + 0.06 * (((h >> 8) & 255) / 255.0 - 0.5);
  return cv::Vec3f(static_cast<float>(grey * tb), static_cast<float>(grey), static_cast<float>(grey * tr));
}

// The world ray of a sensor-frame viewing ray turned by azimuth `phi` about the axis.
void worldRay(const omni::ViewingRay& ray, double phi, const Pose2& pose, double h, Vector3d& O, Vector3d& R) {
  const double c = std::cos(phi + pose.theta), s = std::sin(phi + pose.theta);
  const Vector3d& P = ray.mirror_point;
  const Vector3d& r = ray.direction;
  O = Vector3d(pose.x + c * P.x() - s * P.y(), pose.y + s * P.x() + c * P.y(), h + P.z());
  R = Vector3d(c * r.x() - s * r.y(), s * r.x() + c * r.y(), r.z());
}

float bilinear(const cv::Mat& img, double u, double v) {
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= img.cols || y0 + 1 >= img.rows) return -1.0f;
  const double fx = u - x0, fy = v - y0;
  const float* r0 = img.ptr<float>(y0);
  const float* r1 = img.ptr<float>(y0 + 1);
  return static_cast<float>((1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]));
}

}  // namespace

void OmniRenderOptions::validate() const {
  if (supersample < 1 || supersample > 16) throw InvalidArgument("render supersample must lie in [1, 16]");
  if (!(noise_sigma >= 0.0 && noise_sigma < 100.0)) throw InvalidArgument("render noise_sigma must lie in [0, 100)");
  if (!(texture_amplitude >= 0.0 && texture_amplitude < 100.0))
    throw InvalidArgument("render texture_amplitude must lie in [0, 100)");
  if (!(robot_radius_m >= 0.0)) throw InvalidArgument("render robot_radius_m must be >= 0");
  if (!(plate_height_m > 0.0)) throw InvalidArgument("render plate_height_m must be > 0");
  if (!(shading >= 0.0 && shading <= 1.0)) throw InvalidArgument("render shading must lie in [0, 1]");
}

OmniFrame renderOmniFrame(const OmniPlan& plan, const omni::OmniSensor& sensor, const Pose2& pose,
                          const OmniRenderOptions& opt, std::uint64_t seed) {
  opt.validate();
  sensor.validate();
  if (opt.plate_height_m >= sensor.camera.pinhole_height_m)
    throw InvalidArgument("render plate_height_m must lie below the pinhole");
  const Scene scene = buildScene(plan);
  const double la = degToRad(opt.light_azimuth_deg);
  const Tracer tracer{scene, opt, pose.translation(), Vec2(std::cos(la), std::sin(la))};
  const double h = sensor.camera.pinhole_height_m;
  const int W = sensor.camera.image_width, H = sensor.camera.image_height;

  auto sample = [&](double u, double v, int& key) -> cv::Vec3f {
    auto ray = omni::pixelToRay(sensor, u, v);
    if (!ray) {
      key = kHousing;
      return tinted(kHousing, opt.housing_grey);
    }
    Vector3d O, R;
    // pixelToRay's ray already lies in the pixel's half-plane: no extra turn.
    worldRay(*ray, 0.0, pose, h, O, R);
    const Hit hit = tracer.trace(O, R);
    key = hit.key * 4 + static_cast<int>(ray->part);
    return tinted(hit.key, hit.grey);
  };

  // Corners of the pixels first; a pixel whose four corners see one surface is their mean.
  cv::Mat corner_colour(H + 1, W + 1, CV_32FC3);
  cv::Mat corner_key(H + 1, W + 1, CV_32S);
  for (int y = 0; y <= H; ++y)
    for (int x = 0; x <= W; ++x) corner_colour.at<cv::Vec3f>(y, x) = sample(x - 0.5, y - 0.5, corner_key.at<int>(y, x));
  cv::Mat clean(H, W, CV_32FC3);
  const int n = opt.supersample;
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const int k = corner_key.at<int>(y, x);
      cv::Vec3f c;
      if (k == corner_key.at<int>(y, x + 1) && k == corner_key.at<int>(y + 1, x) && k == corner_key.at<int>(y + 1, x + 1)) {
        c = 0.25f * (corner_colour.at<cv::Vec3f>(y, x) + corner_colour.at<cv::Vec3f>(y, x + 1) +
                     corner_colour.at<cv::Vec3f>(y + 1, x) + corner_colour.at<cv::Vec3f>(y + 1, x + 1));
      } else {
        c = cv::Vec3f(0, 0, 0);
        int unused = 0;
        for (int a = 0; a < n; ++a)
          for (int b = 0; b < n; ++b) c += sample(x - 0.5 + (b + 0.5) / n, y - 0.5 + (a + 0.5) / n, unused);
        c *= 1.0f / (n * n);
      }
      clean.at<cv::Vec3f>(y, x) = c;
    }
  }

  OmniFrame frame;
  cv::Mat noisy = clean.clone();
  if (opt.noise_sigma > 0.0) {
    cv::Mat noise(H, W, CV_32FC3);
    cv::RNG rng(seed * 0x9E3779B97F4A7C15ull + 1);
    rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0.0), cv::Scalar::all(opt.noise_sigma));
    noisy += noise;
  }
  noisy.convertTo(frame.image, CV_8UC3);  // saturating, rounded

  // ---- truth ----
  cv::Mat grey_bgr, grey;
  clean.convertTo(grey_bgr, CV_8UC3);
  cv::cvtColor(grey_bgr, grey, cv::COLOR_BGR2GRAY);
  grey.convertTo(grey, CV_32F);
  const double rim = omni::rimImageRadius(sensor);
  const double step = 0.25;
  const auto landmarks = plan.verticalEdges();
  const Pose2 inv = pose.inverse();
  for (std::size_t li = 0; li < landmarks.size(); ++li) {
    const Vec2 q = inv.apply(landmarks[li].xy);
    const double d = q.norm();
    if (d <= opt.robot_radius_m) continue;
    const double phi = std::atan2(q.y(), q.x());
    // Is the edge's point at height z_E along this ray the first thing the ray meets?
    auto seenAt = [&](double rho, double* z_out) {
      auto ray = omni::radiusToRay(sensor, rho);
      if (!ray) return false;
      Vector3d O, R;
      worldRay(*ray, phi, pose, h, O, R);
      const double rxy = std::hypot(R.x(), R.y());
      const double rho_P = std::hypot(ray->mirror_point.x(), ray->mirror_point.y());
      if (rxy < 1e-12 || d < rho_P) return false;
      const double sE = (d - rho_P) / rxy;
      const double zE = O.z() + sE * R.z();
      if (z_out) *z_out = zE;
      if (zE < -1e-6 || zE > landmarks[li].top_m) return false;
      return tracer.trace(O, R).s >= sE - 1e-4;
    };
    OmniEdgeTruth t;
    t.landmark = static_cast<int>(li);
    t.world_xy = landmarks[li].xy;
    t.azimuth_rad = phi;
    t.distance_m = d;
    std::vector<double> seen;
    for (double rho = 0.5 * step; rho < rim; rho += step)
      if (seenAt(rho, nullptr)) seen.push_back(rho);
    if (seen.empty()) continue;
    t.rho_min_px = seen.front();
    t.rho_max_px = seen.back();
    t.imaged_length_px = step * seen.size();
    if (auto rc = omni::floorImageRadius(sensor, d)) {
      // At the contact's own radius the ray meets the floor exactly at the edge; only something nearer
      // (the robot's plate, another face) hides the contact.
      auto ray = omni::radiusToRay(sensor, *rc);
      if (ray) {
        Vector3d O, R;
        worldRay(*ray, phi, pose, h, O, R);
        const double rxy = std::hypot(R.x(), R.y());
        const double sE = (d - std::hypot(ray->mirror_point.x(), ray->mirror_point.y())) / rxy;
        if (tracer.trace(O, R).s >= sE - 1e-4) {
          t.contact_imaged = true;
          t.contact_rho_px = *rc;
        }
      }
    }
    // Contrast: the two sides of the radial line, 2 px of arc either side.
    std::vector<double> diffs;
    for (double rho : seen) {
      if (std::fmod(rho, 1.0) > step) continue;  // one sample per pixel of radius
      const double da = 2.0 / std::max(rho, 2.0);
      const Eigen::Vector2d p1 = omni::pixelAt(sensor.camera, rho, phi - da), p2 = omni::pixelAt(sensor.camera, rho, phi + da);
      const float g1 = bilinear(grey, p1.x(), p1.y()), g2 = bilinear(grey, p2.x(), p2.y());
      if (g1 >= 0.0f && g2 >= 0.0f) diffs.push_back(std::abs(g1 - g2));
    }
    if (!diffs.empty()) {
      std::nth_element(diffs.begin(), diffs.begin() + diffs.size() / 2, diffs.end());
      t.contrast = diffs[diffs.size() / 2];
    }
    frame.edges.push_back(t);
  }
  return frame;
}

std::vector<bool> eligibleEdges(const std::vector<OmniEdgeTruth>& edges) {
  std::vector<bool> ok(edges.size(), false);
  for (std::size_t i = 0; i < edges.size(); ++i) {
    bool isolated = true;
    for (std::size_t j = 0; j < edges.size() && isolated; ++j)
      if (j != i && std::abs(wrapAngle(edges[i].azimuth_rad - edges[j].azimuth_rad)) < degToRad(1.5)) isolated = false;
    ok[i] = isolated && edges[i].contrast >= 8.0 && edges[i].imaged_length_px >= 8.0;
  }
  return ok;
}

}  // namespace selfloc::sim
