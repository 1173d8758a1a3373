#include "sensors/omni/mirror_model.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "engine/error.h"

namespace selfloc::omni {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kApexTolerance_m = 1e-6;  // CAMERA.md: the redundant apex height agrees to 1e-6

bool finitePositive(double x) { return std::isfinite(x) && x > 0.0; }

// Step 1 for a pixel at image radius rho on the forward half-plane: d = normalize((rho / f, 0, 1)).
Eigen::Vector3d cameraDirAtRadius(double focal_px, double rho_px) {
  return Eigen::Vector3d(rho_px / focal_px, 0.0, 1.0).normalized();
}

// Step 3, cone of apex z_a and half-angle theta: t = z_a / (d_z - s_d / tan(theta)).
std::optional<double> coneHitT(const Eigen::Vector3d& d, double apex_m, double half_angle_rad) {
  const double s_d = std::hypot(d.x(), d.y());
  const double den = d.z() - s_d / std::tan(half_angle_rad);
  if (!(den > 0.0)) return std::nullopt;
  return apex_m / den;
}

Eigen::Vector3d coneNormal(const Eigen::Vector3d& d, double half_angle_rad) {
  const double s_d = std::hypot(d.x(), d.y());
  // On the axis e_r is undefined; the apex is a single point, and any e_r in the pixel's half-plane
  // gives the limit of its neighbours (the forward one for the exact centre).
  Eigen::Vector2d e_r = s_d > 0.0 ? Eigen::Vector2d(d.x() / s_d, d.y() / s_d) : Eigen::Vector2d(1.0, 0.0);
  return Eigen::Vector3d(std::cos(half_angle_rad) * e_r.x(), std::cos(half_angle_rad) * e_r.y(),
                         -std::sin(half_angle_rad));
}

// Step 3, sphere of centre (0, 0, z_c) and radius R: t = b - sqrt(b^2 - (z_c^2 - R^2)), b = z_c d_z.
std::optional<double> sphereHitT(const Eigen::Vector3d& d, double center_m, double radius_m) {
  const double b = center_m * d.z();
  const double disc = b * b - (center_m * center_m - radius_m * radius_m);
  if (disc < 0.0) return std::nullopt;
  return b - std::sqrt(disc);
}

ViewingRay finish(MirrorPart part, const Eigen::Vector3d& d, double t, const Eigen::Vector3d& n) {
  ViewingRay ray;
  ray.part = part;
  ray.camera_dir = d;
  ray.mirror_point = t * d;
  ray.normal = n;
  ray.direction = (d - 2.0 * d.dot(n) * n).normalized();  // step 4
  return ray;
}

// The hit of d on one given part, without the part's radial limits (used for the bands' ends and the
// inverse, where the classification at exactly the junction must not flip between parts).
std::optional<ViewingRay> hitOnPart(const OmniSensor& sensor, MirrorPart part, const Eigen::Vector3d& d) {
  if (part == MirrorPart::Sphere) {
    const auto& m = std::get<MultipartMirror>(sensor.mirror);
    auto t = sphereHitT(d, m.sphere_center_height_m, m.sphere_radius_m);
    if (!t || *t <= 0.0) return std::nullopt;
    Eigen::Vector3d P = *t * d;
    return finish(part, d, *t, (P - Eigen::Vector3d(0, 0, m.sphere_center_height_m)) / m.sphere_radius_m);
  }
  double apex = 0.0, theta = 0.0;
  if (part == MirrorPart::Cone) {
    const auto& m = std::get<ConeMirror>(sensor.mirror);
    apex = m.apex_height_m;
    theta = m.half_angle_rad;
  } else {
    const auto& m = std::get<MultipartMirror>(sensor.mirror);
    apex = m.coneApexHeight();
    theta = m.cone_half_angle_rad;
  }
  auto t = coneHitT(d, apex, theta);
  if (!t || *t <= 0.0) return std::nullopt;
  return finish(part, d, *t, coneNormal(d, theta));
}

double radialOf(const Eigen::Vector3d& P) { return std::hypot(P.x(), P.y()); }

std::optional<ViewingRay> rayOfCameraDir(const OmniSensor& sensor, const Eigen::Vector3d& d) {
  if (const auto* cone = std::get_if<ConeMirror>(&sensor.mirror)) {
    auto ray = hitOnPart(sensor, MirrorPart::Cone, d);
    if (!ray || radialOf(ray->mirror_point) > cone->rim_radius_m) return std::nullopt;
    return ray;
  }
  const auto& m = std::get<MultipartMirror>(sensor.mirror);
  if (auto ray = hitOnPart(sensor, MirrorPart::Sphere, d); ray && radialOf(ray->mirror_point) <= m.junction_radius_m)
    return ray;
  auto ray = hitOnPart(sensor, MirrorPart::MultipartCone, d);
  if (!ray) return std::nullopt;
  const double rho_P = radialOf(ray->mirror_point);
  if (!(rho_P > m.junction_radius_m && rho_P <= m.rim_radius_m)) return std::nullopt;
  return ray;
}

std::optional<double> partFloorDistance(const OmniSensor& sensor, MirrorPart part, double rho_px) {
  auto ray = hitOnPart(sensor, part, cameraDirAtRadius(sensor.camera.focal_px, rho_px));
  if (!ray) return std::nullopt;
  return rayFloorDistance(*ray, sensor.camera.pinhole_height_m);
}

// The image radius at which a part's reflected rays turn from descending to rising, if inside [lo, hi].
// r_z of a cone part is cos(2 theta - alpha) (alpha the camera ray's angle off the axis), so its horizon
// is at alpha = 2 theta - 90 deg; the sphere's is found by bisection.
double descendingLimit(const OmniSensor& sensor, MirrorPart part, double lo, double hi) {
  auto descends = [&](double rho) {
    auto ray = hitOnPart(sensor, part, cameraDirAtRadius(sensor.camera.focal_px, rho));
    return ray && ray->direction.z() < 0.0;
  };
  if (descends(hi)) return hi;
  if (!descends(lo)) return lo;
  for (int i = 0; i < 200 && hi - lo > 1e-12; ++i) {
    const double mid = 0.5 * (lo + hi);
    (descends(mid) ? lo : hi) = mid;
  }
  return lo;
}

// ---- MIRROR.yaml ------------------------------------------------------------------------------------

int lineOf(const YAML::Node& node) { return node.Mark().line >= 0 ? node.Mark().line + 1 : 0; }

YAML::Node child(const YAML::Node& parent, const std::string& key, const std::string& path,
                 const std::string& file) {
  if (!parent.IsMap()) throw ParseError(file, lineOf(parent), fmt::format("'{}' must be a map", path));
  YAML::Node n = parent[key];
  if (!n) {
    throw ParseError(file, lineOf(parent),
                     fmt::format("missing key '{}{}'", path.empty() ? "" : path + ".", key));
  }
  return n;
}

double number(const YAML::Node& parent, const std::string& key, const std::string& path, const std::string& file) {
  YAML::Node n = child(parent, key, path, file);
  const std::string full = path.empty() ? key : path + "." + key;
  double value = 0.0;
  try {
    value = n.as<double>();
  } catch (const YAML::Exception&) {
    throw ParseError(file, lineOf(n), fmt::format("'{}' must be a number", full));
  }
  if (!std::isfinite(value)) throw ParseError(file, lineOf(n), fmt::format("'{}' must be finite", full));
  return value;
}

int integer(const YAML::Node& parent, const std::string& key, const std::string& file) {
  YAML::Node n = child(parent, key, "", file);
  try {
    return n.as<int>();
  } catch (const YAML::Exception&) {
    throw ParseError(file, lineOf(n), fmt::format("'{}' must be an integer", key));
  }
}

}  // namespace

// ---- validation ---------------------------------------------------------------------------------------

void OmniCamera::validate() const {
  if (image_width <= 0 || image_height <= 0)
    throw InvalidArgument(fmt::format("image_width and image_height must be > 0 (got {} x {})", image_width, image_height));
  if (!finitePositive(focal_px)) throw InvalidArgument(fmt::format("camera.focal_px must be > 0 (got {})", focal_px));
  if (!finitePositive(pinhole_height_m))
    throw InvalidArgument(fmt::format("camera.pinhole_height_m must be > 0 (got {})", pinhole_height_m));
  if (!(std::isfinite(u0_px) && u0_px >= -0.5 && u0_px <= image_width - 0.5))
    throw InvalidArgument(fmt::format("camera.u0_px = {} lies outside an image {} px wide", u0_px, image_width));
  if (!(std::isfinite(v0_px) && v0_px >= -0.5 && v0_px <= image_height - 0.5))
    throw InvalidArgument(fmt::format("camera.v0_px = {} lies outside an image {} px high", v0_px, image_height));
}

void ConeMirror::validate() const {
  if (!finitePositive(apex_height_m))
    throw InvalidArgument(fmt::format(
        "cone.apex_height_m must be > 0 (got {}): otherwise t = z_a / (d_z - s_d / tan(theta)) is never a "
        "hit in front of the camera", apex_height_m));
  if (!(half_angle_rad > 0.0 && half_angle_rad < kPi / 2))
    throw InvalidArgument(fmt::format("cone.half_angle_deg must lie in (0, 90) (got {})", half_angle_rad / kDeg));
  if (!finitePositive(rim_radius_m))
    throw InvalidArgument(fmt::format("cone.rim_radius_m must be > 0 (got {})", rim_radius_m));
}

double MultipartMirror::coneApexHeight() const {
  return sphere_center_height_m -
         std::sqrt(sphere_radius_m * sphere_radius_m - junction_radius_m * junction_radius_m) -
         junction_radius_m / std::tan(cone_half_angle_rad);
}

void MultipartMirror::validate() const {
  if (!finitePositive(sphere_radius_m))
    throw InvalidArgument(fmt::format("multipart.sphere_radius_m must be > 0 (got {})", sphere_radius_m));
  if (!(std::isfinite(sphere_center_height_m) && sphere_center_height_m > sphere_radius_m))
    throw InvalidArgument(fmt::format(
        "multipart.sphere_center_height_m = {} must exceed sphere_radius_m = {} (the pinhole is outside the "
        "sphere)", sphere_center_height_m, sphere_radius_m));
  if (!(junction_radius_m > 0.0 && junction_radius_m < sphere_radius_m))
    throw InvalidArgument(fmt::format("multipart.junction_radius_m = {} must lie in (0, sphere_radius_m = {})",
                                      junction_radius_m, sphere_radius_m));
  // The pinhole sees the sphere's lower cap out to the tangent circle of radius R sqrt(z_c^2 - R^2) / z_c;
  // a junction beyond it would hide part of the cap behind the sphere's silhouette.
  const double silhouette = sphere_radius_m *
      std::sqrt(sphere_center_height_m * sphere_center_height_m - sphere_radius_m * sphere_radius_m) /
      sphere_center_height_m;
  if (junction_radius_m >= silhouette)
    throw InvalidArgument(fmt::format(
        "multipart.junction_radius_m = {} lies beyond the sphere's silhouette seen from the pinhole ({:.6f} m)",
        junction_radius_m, silhouette));
  if (!(cone_half_angle_rad > 0.0 && cone_half_angle_rad < kPi / 2))
    throw InvalidArgument(fmt::format("multipart.cone_half_angle_deg must lie in (0, 90) (got {})",
                                      cone_half_angle_rad / kDeg));
  if (!(coneApexHeight() > 0.0))
    throw InvalidArgument(fmt::format("multipart: the cone's apex z_a = {} m is not above the pinhole",
                                      coneApexHeight()));
  if (!(std::isfinite(rim_radius_m) && rim_radius_m > junction_radius_m))
    throw InvalidArgument(fmt::format("multipart.rim_radius_m = {} must exceed junction_radius_m = {}",
                                      rim_radius_m, junction_radius_m));
}

void OmniSensor::validate() const {
  camera.validate();
  std::visit([](const auto& m) { m.validate(); }, mirror);
}

OmniSensor exampleConeSensor() { return OmniSensor{}; }

OmniSensor exampleMultipartSensor() {
  OmniSensor s;
  s.camera.focal_px = 300.0;
  s.mirror = MultipartMirror{};
  return s;
}

const char* mirrorPartName(MirrorPart part) {
  switch (part) {
    case MirrorPart::Cone: return "cone";
    case MirrorPart::Sphere: return "sphere";
    case MirrorPart::MultipartCone: return "multipart cone";
  }
  return "?";
}

// ---- optics -------------------------------------------------------------------------------------------

double pixelAzimuth(const OmniCamera& cam, double u, double v) {
  double phi = std::atan2(u - cam.u0_px, cam.v0_px - v);
  if (phi <= -kPi) phi += 2 * kPi;
  return phi;
}

double pixelImageRadius(const OmniCamera& cam, double u, double v) {
  return std::hypot(u - cam.u0_px, v - cam.v0_px);
}

Eigen::Vector2d pixelAt(const OmniCamera& cam, double rho_px, double azimuth_rad) {
  return {cam.u0_px + rho_px * std::sin(azimuth_rad), cam.v0_px - rho_px * std::cos(azimuth_rad)};
}

std::optional<ViewingRay> pixelToRay(const OmniSensor& sensor, double u, double v) {
  const auto& cam = sensor.camera;
  const Eigen::Vector3d d =
      Eigen::Vector3d((cam.v0_px - v) / cam.focal_px, (u - cam.u0_px) / cam.focal_px, 1.0).normalized();
  auto ray = rayOfCameraDir(sensor, d);
  if (!ray) return std::nullopt;
  ray->azimuth_rad = pixelAzimuth(cam, u, v);
  ray->image_radius_px = pixelImageRadius(cam, u, v);
  return ray;
}

std::optional<ViewingRay> radiusToRay(const OmniSensor& sensor, double rho_px) {
  auto ray = rayOfCameraDir(sensor, cameraDirAtRadius(sensor.camera.focal_px, rho_px));
  if (!ray) return std::nullopt;
  ray->azimuth_rad = 0.0;
  ray->image_radius_px = rho_px;
  return ray;
}

std::optional<double> rayFloorDistance(const ViewingRay& ray, double pinhole_height_m) {
  const Eigen::Vector3d& r = ray.direction;
  if (!(r.z() < 0.0)) return std::nullopt;
  const double s_f = -(pinhole_height_m + ray.mirror_point.z()) / r.z();  // step 5
  return radialOf(ray.mirror_point) + s_f * std::hypot(r.x(), r.y());
}

std::optional<double> floorDistance(const OmniSensor& sensor, double rho_px) {
  auto ray = radiusToRay(sensor, rho_px);
  if (!ray) return std::nullopt;
  return rayFloorDistance(*ray, sensor.camera.pinhole_height_m);
}

double rimImageRadius(const OmniSensor& sensor) {
  const double f = sensor.camera.focal_px;
  if (const auto* c = std::get_if<ConeMirror>(&sensor.mirror))
    return f * c->rim_radius_m / (c->apex_height_m + c->rim_radius_m / std::tan(c->half_angle_rad));
  const auto& m = std::get<MultipartMirror>(sensor.mirror);
  return f * m.rim_radius_m / (m.coneApexHeight() + m.rim_radius_m / std::tan(m.cone_half_angle_rad));
}

std::optional<double> junctionImageRadius(const OmniSensor& sensor) {
  const auto* m = std::get_if<MultipartMirror>(&sensor.mirror);
  if (!m) return std::nullopt;
  const double z_j = m->sphere_center_height_m -
                     std::sqrt(m->sphere_radius_m * m->sphere_radius_m - m->junction_radius_m * m->junction_radius_m);
  return sensor.camera.focal_px * m->junction_radius_m / z_j;
}

std::vector<FloorBand> floorBands(const OmniSensor& sensor) {
  std::vector<FloorBand> bands;
  auto addBand = [&](MirrorPart part, double lo, double hi) {
    const double top = descendingLimit(sensor, part, lo, hi);
    if (!(top > lo)) return;
    FloorBand b;
    b.part = part;
    b.rho_min_px = lo;
    b.rho_max_px = top;
    b.floor_min_m = partFloorDistance(sensor, part, lo).value_or(0.0);
    auto far = top < hi ? std::nullopt : partFloorDistance(sensor, part, top);
    b.floor_max_m = far ? *far : std::numeric_limits<double>::infinity();
    bands.push_back(b);
  };
  const double rim = rimImageRadius(sensor);
  if (sensor.isCone()) {
    addBand(MirrorPart::Cone, 0.0, rim);
  } else {
    const double junction = *junctionImageRadius(sensor);
    addBand(MirrorPart::Sphere, 0.0, junction);
    addBand(MirrorPart::MultipartCone, junction, rim);
  }
  return bands;
}

std::optional<double> floorImageRadius(const OmniSensor& sensor, double distance_m) {
  if (!std::isfinite(distance_m)) return std::nullopt;
  for (const FloorBand& b : floorBands(sensor)) {
    if (distance_m < b.floor_min_m || distance_m > b.floor_max_m) continue;
    double lo = b.rho_min_px, hi = b.rho_max_px;
    for (int i = 0; i < 200 && hi - lo > 1e-10; ++i) {
      const double mid = 0.5 * (lo + hi);
      auto D = partFloorDistance(sensor, b.part, mid);
      // Past the horizon (numerically) counts as infinitely far.
      (D && *D < distance_m ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }
  return std::nullopt;
}

// ---- MIRROR.yaml --------------------------------------------------------------------------------------

OmniSensor parseMirrorYaml(const std::string& text, const std::string& name) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ParseError(name, e.mark.line >= 0 ? e.mark.line + 1 : 0, e.msg);
  }
  if (!root.IsMap()) throw ParseError(name, 0, "a mirror file must be a YAML map");
  OmniSensor s;
  const YAML::Node model_node = child(root, "model", "", name);
  const std::string model = model_node.IsScalar() ? model_node.as<std::string>() : "";
  s.camera.image_width = integer(root, "image_width", name);
  s.camera.image_height = integer(root, "image_height", name);
  const YAML::Node cam = child(root, "camera", "", name);
  s.camera.focal_px = number(cam, "focal_px", "camera", name);
  s.camera.u0_px = number(cam, "u0_px", "camera", name);
  s.camera.v0_px = number(cam, "v0_px", "camera", name);
  s.camera.pinhole_height_m = number(cam, "pinhole_height_m", "camera", name);
  int geometry_line = lineOf(root);
  if (model == "cone") {
    const YAML::Node c = child(root, "cone", "", name);
    geometry_line = lineOf(c);
    ConeMirror m;
    m.apex_height_m = number(c, "apex_height_m", "cone", name);
    m.half_angle_rad = number(c, "half_angle_deg", "cone", name) * kDeg;
    m.rim_radius_m = number(c, "rim_radius_m", "cone", name);
    s.mirror = m;
  } else if (model == "multipart") {
    const YAML::Node c = child(root, "multipart", "", name);
    geometry_line = lineOf(c);
    MultipartMirror m;
    m.sphere_radius_m = number(c, "sphere_radius_m", "multipart", name);
    m.sphere_center_height_m = number(c, "sphere_center_height_m", "multipart", name);
    m.cone_half_angle_rad = number(c, "cone_half_angle_deg", "multipart", name) * kDeg;
    m.junction_radius_m = number(c, "junction_radius_m", "multipart", name);
    const double apex = number(c, "cone_apex_height_m", "multipart", name);
    m.rim_radius_m = number(c, "rim_radius_m", "multipart", name);
    s.mirror = m;
    try {
      m.validate();
    } catch (const InvalidArgument& e) {
      throw ParseError(name, geometry_line, e.what());
    }
    if (std::abs(apex - m.coneApexHeight()) > kApexTolerance_m)
      throw ParseError(name, lineOf(c["cone_apex_height_m"]),
                       fmt::format("multipart.cone_apex_height_m = {} disagrees with z_c - sqrt(R^2 - r_j^2) - "
                                   "r_j / tan(theta) = {:.9f} (tolerance 1e-6 m)", apex, m.coneApexHeight()));
  } else {
    throw ParseError(name, lineOf(model_node), fmt::format("model must be 'cone' or 'multipart' (got '{}')", model));
  }
  try {
    s.camera.validate();
    std::visit([](const auto& m) { m.validate(); }, s.mirror);
  } catch (const InvalidArgument& e) {
    throw ParseError(name, geometry_line, e.what());
  }
  return s;
}

OmniSensor readMirrorYaml(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError("cannot open mirror file " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return parseMirrorYaml(ss.str(), path);
}

std::string formatMirrorYaml(const OmniSensor& s) {
  const auto& c = s.camera;
  std::string out = fmt::format(
      "model: {}\nimage_width: {}\nimage_height: {}\ncamera:\n  focal_px: {}\n  u0_px: {}\n  v0_px: {}\n"
      "  pinhole_height_m: {}\n",
      s.isCone() ? "cone" : "multipart", c.image_width, c.image_height, c.focal_px, c.u0_px, c.v0_px,
      c.pinhole_height_m);
  if (const auto* m = std::get_if<ConeMirror>(&s.mirror)) {
    out += fmt::format("cone:\n  apex_height_m: {}\n  half_angle_deg: {}\n  rim_radius_m: {}\n", m->apex_height_m,
                       m->half_angle_rad / kDeg, m->rim_radius_m);
  } else {
    const auto& p = std::get<MultipartMirror>(s.mirror);
    out += fmt::format(
        "multipart:\n  sphere_radius_m: {}\n  sphere_center_height_m: {}\n  cone_half_angle_deg: {}\n"
        "  junction_radius_m: {}\n  cone_apex_height_m: {:.12f}\n  rim_radius_m: {}\n",
        p.sphere_radius_m, p.sphere_center_height_m, p.cone_half_angle_rad / kDeg, p.junction_radius_m,
        p.coneApexHeight(), p.rim_radius_m);
  }
  return out;
}

void checkImageSize(const OmniSensor& sensor, int width, int height, const std::string& what) {
  if (width != sensor.camera.image_width || height != sensor.camera.image_height)
    throw InvalidArgument(fmt::format("{} is {} x {} px but the mirror file says {} x {}", what, width, height,
                                      sensor.camera.image_width, sensor.camera.image_height));
}

}  // namespace selfloc::omni
