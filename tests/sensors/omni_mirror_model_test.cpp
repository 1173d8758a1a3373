// The mirror models against CAMERA.md section 2: the optics of steps 1-6 recomputed independently
// (the mirror point by bisection along the camera ray, the reflection law checked as a law), the
// numbers that step 6 quotes, the inverse of the floor map, and MIRROR.yaml's errors.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "engine/error.h"
#include "engine/geometry/pose2.h"
#include "sensors/omni/mirror_model.h"

namespace selfloc::omni {
namespace {

constexpr double kPi = 3.14159265358979323846;

const char* kConeYaml = R"(model: cone
image_width: 640
image_height: 480
camera:
  focal_px: 240.0
  u0_px: 321.7
  v0_px: 238.4
  pinhole_height_m: 0.55
cone:
  apex_height_m: 0.04
  half_angle_deg: 65.0
  rim_radius_m: 0.06876
)";

const char* kMultipartYaml = R"(model: multipart
image_width: 640
image_height: 480
camera:
  focal_px: 240.0
  u0_px: 321.7
  v0_px: 238.4
  pinhole_height_m: 0.55
multipart:
  sphere_radius_m: 0.05
  sphere_center_height_m: 0.082329
  cone_half_angle_deg: 66.3982
  junction_radius_m: 0.019312
  cone_apex_height_m: 0.027771156
  rim_radius_m: 0.031807
)";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

// Signed "outside" of the mirror surface at a point of the sensor frame, for the bisection below:
// negative below the surface (the camera's side).
double surfaceSide(const OmniSensor& s, const Eigen::Vector3d& p) {
  const double rho = std::hypot(p.x(), p.y());
  if (const auto* c = std::get_if<ConeMirror>(&s.mirror)) return p.z() - (c->apex_height_m + rho / std::tan(c->half_angle_rad));
  const auto& m = std::get<MultipartMirror>(s.mirror);
  if (rho <= m.junction_radius_m) return p.z() - (m.sphere_center_height_m - std::sqrt(m.sphere_radius_m * m.sphere_radius_m - rho * rho));
  return p.z() - (m.coneApexHeight() + rho / std::tan(m.cone_half_angle_rad));
}

TEST(OmniMirrorModel, PixelRayMeetsTheMirrorWhereTheContractSays) {
  for (const OmniSensor& s : {parseMirrorYaml(kConeYaml), parseMirrorYaml(kMultipartYaml)}) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> U(0, 640), V(0, 480);
    int checked = 0;
    for (int k = 0; k < 3000; ++k) {
      const double u = U(rng), v = V(rng);
      auto ray = pixelToRay(s, u, v);
      // Step 1: the camera ray; march along it to the first sign change of the surface (independent of
      // the closed forms).
      const Eigen::Vector3d d =
          Eigen::Vector3d((s.camera.v0_px - v) / s.camera.focal_px, (u - s.camera.u0_px) / s.camera.focal_px, 1).normalized();
      double lo = 0.0, hi = -1.0;
      for (double t = 0.0; t < 0.3; t += 2e-4)
        if (surfaceSide(s, t * d) > 0.0) {
          hi = t;
          lo = t - 2e-4;
          break;
        }
      const double rim = std::holds_alternative<ConeMirror>(s.mirror) ? std::get<ConeMirror>(s.mirror).rim_radius_m
                                                                        : std::get<MultipartMirror>(s.mirror).rim_radius_m;
      if (hi < 0.0) {
        EXPECT_FALSE(ray.has_value());
        continue;
      }
      for (int i = 0; i < 80; ++i) (surfaceSide(s, 0.5 * (lo + hi) * d) > 0 ? hi : lo) = 0.5 * (lo + hi);
      const Eigen::Vector3d P = 0.5 * (lo + hi) * d;
      if (std::hypot(P.x(), P.y()) > rim) {
        EXPECT_FALSE(ray.has_value()) << u << " " << v;
        continue;
      }
      ASSERT_TRUE(ray.has_value()) << u << " " << v;
      EXPECT_LT((ray->mirror_point - P).norm(), 1e-9);
      EXPECT_LT((ray->camera_dir - d).norm(), 1e-12);
      // Step 2: the azimuth, and the ray stays in its vertical half-plane.
      EXPECT_NEAR(ray->azimuth_rad, std::atan2(u - s.camera.u0_px, s.camera.v0_px - v), 1e-12);
      EXPECT_NEAR(std::atan2(ray->direction.y(), ray->direction.x()), ray->azimuth_rad, 1e-9);
      // Step 4 as a law: the normal is the surface's (orthogonal to the surface's tangents), the angle of
      // incidence equals the angle of reflection, d, n and r are coplanar.
      const Eigen::Vector3d n = ray->normal;
      const Eigen::Vector3d e_r(std::cos(ray->azimuth_rad), std::sin(ray->azimuth_rad), 0.0);
      const double h = 1e-7;
      const double rho_P = std::hypot(P.x(), P.y());
      const Eigen::Vector3d along =
          (Eigen::Vector3d(e_r.x() * (rho_P + h), e_r.y() * (rho_P + h), 0) + Eigen::Vector3d(0, 0, P.z() - surfaceSide(s, P + h * e_r) + surfaceSide(s, P))) -
          P;
      EXPECT_NEAR(n.norm(), 1.0, 1e-12);
      EXPECT_NEAR(n.dot(along.normalized()), 0.0, 1e-5);
      EXPECT_NEAR(ray->direction.dot(n), -d.dot(n), 1e-12);
      EXPECT_NEAR(d.cross(n).dot(ray->direction), 0.0, 1e-12);
      ++checked;
    }
    EXPECT_GT(checked, 1000);
  }
}

TEST(OmniMirrorModel, ConeNumbersOfStep6) {
  const OmniSensor s = parseMirrorYaml(kConeYaml);
  EXPECT_NEAR(*floorDistance(s, 1e-6), 0.70, 0.005);  // the image centre sees the floor at 0.70 m
  const auto bands = floorBands(s);
  ASSERT_EQ(bands.size(), 1u);
  EXPECT_NEAR(bands[0].rho_max_px, 201.0, 1.0);      // the horizon
  EXPECT_TRUE(std::isinf(bands[0].floor_max_m));
  EXPECT_NEAR(rimImageRadius(s), 229.0, 0.5);
  auto rim_ray = radiusToRay(s, rimImageRadius(s) - 1e-6);
  ASSERT_TRUE(rim_ray);
  EXPECT_NEAR(radToDeg(std::atan2(rim_ray->direction.z(), std::hypot(rim_ray->direction.x(), rim_ray->direction.y()))), 3.7, 0.1);
  EXPECT_FALSE(radiusToRay(s, rimImageRadius(s) + 0.01));
  EXPECT_FALSE(floorDistance(s, 205.0));  // above the horizon
}

TEST(OmniMirrorModel, MultipartNumbersOfStep6AndItsBlindRing) {
  // Step 6's distances hold at the example's f = 240; its image radii (160, 229 px) at f = 300.
  for (double f : {240.0, 300.0}) {
    OmniSensor s = parseMirrorYaml(kMultipartYaml);
    s.camera.focal_px = f;
    const auto bands = floorBands(s);
    ASSERT_EQ(bands.size(), 2u);
    EXPECT_EQ(bands[0].part, MirrorPart::Sphere);
    EXPECT_NEAR(bands[0].floor_max_m, 2.0, 0.005);
    EXPECT_EQ(bands[1].part, MirrorPart::MultipartCone);
    EXPECT_NEAR(bands[1].floor_min_m, 2.25, 0.02);
    EXPECT_NEAR(bands[1].floor_max_m, 6.2, 0.05);
    EXPECT_NEAR(bands[0].rho_max_px, bands[1].rho_min_px, 1e-9);
    EXPECT_NEAR(*junctionImageRadius(s), 160.0 * f / 300.0, 0.5);
    EXPECT_NEAR(rimImageRadius(s), 229.0 * f / 300.0, 0.5);
    // No part images the floor between 2.0 and 2.25 m.
    for (double D = 2.01; D < 2.24; D += 0.02) EXPECT_FALSE(floorImageRadius(s, D)) << D;
    EXPECT_TRUE(floorImageRadius(s, 1.99));
    EXPECT_TRUE(floorImageRadius(s, 2.3));
    EXPECT_FALSE(floorImageRadius(s, 7.0));  // beyond the rim's floor
  }
}

TEST(OmniMirrorModel, FloorMapAndItsInverseInvertEachOther) {
  for (const OmniSensor& s : {parseMirrorYaml(kConeYaml), parseMirrorYaml(kMultipartYaml), exampleMultipartSensor()}) {
    for (const FloorBand& b : floorBands(s)) {
      double last = -1.0;
      for (int k = 1; k < 200; ++k) {
        const double rho = b.rho_min_px + (b.rho_max_px - b.rho_min_px) * k / 200.0;
        const auto D = floorDistance(s, rho);
        ASSERT_TRUE(D) << rho;
        EXPECT_GT(*D, last);  // monotone on the part
        last = *D;
        const auto back = floorImageRadius(s, *D);
        ASSERT_TRUE(back);
        EXPECT_NEAR(*back, rho, 1e-6);
        // And the other way round, from a distance.
        const auto r2 = floorImageRadius(s, 0.999 * *D + 0.001 * b.floor_min_m);
        if (r2) {
          EXPECT_NEAR(*floorDistance(s, *r2), 0.999 * *D + 0.001 * b.floor_min_m, 1e-9 * (1 + *D));
        }
      }
    }
  }
}

TEST(OmniMirrorModel, PixelAtInvertsAzimuthAndRadius) {
  const OmniCamera cam;
  for (double phi = -3.1; phi < 3.14; phi += 0.37) {
    const Eigen::Vector2d p = pixelAt(cam, 123.4, phi);
    EXPECT_NEAR(pixelAzimuth(cam, p.x(), p.y()), phi, 1e-12);
    EXPECT_NEAR(pixelImageRadius(cam, p.x(), p.y()), 123.4, 1e-9);
  }
  // Straight up in the image is forward, to the right is left (a mirror view).
  EXPECT_NEAR(pixelAzimuth(cam, cam.u0_px, cam.v0_px - 10), 0.0, 1e-12);
  EXPECT_NEAR(pixelAzimuth(cam, cam.u0_px + 10, cam.v0_px), kPi / 2, 1e-12);
}

TEST(OmniMirrorYaml, RoundTripsAndReadsTheContractsExample) {
  for (const char* text : {kConeYaml, kMultipartYaml}) {
    const OmniSensor a = parseMirrorYaml(text);
    const OmniSensor b = parseMirrorYaml(formatMirrorYaml(a));
    EXPECT_EQ(formatMirrorYaml(a), formatMirrorYaml(b));
    EXPECT_DOUBLE_EQ(rimImageRadius(a), rimImageRadius(b));
  }
  // The contract's example carries both sections; the other model's section is ignored.
  const std::string both = std::string(kConeYaml) + std::string(kMultipartYaml).substr(std::string(kMultipartYaml).find("multipart:\n  sphere"));
  EXPECT_TRUE(parseMirrorYaml(both).isCone());
}

TEST(OmniMirrorYaml, MissingKeysAndImpossibleGeometryAreClearErrors) {
  auto expectError = [](const std::string& text, const std::string& mention) {
    try {
      parseMirrorYaml(text, "MIRROR.yaml");
      ADD_FAILURE() << "no error for " << mention;
    } catch (const ParseError& e) {
      EXPECT_NE(std::string(e.what()).find("MIRROR.yaml"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(mention), std::string::npos) << e.what();
    }
  };
  expectError(replaced(kConeYaml, "  focal_px: 240.0\n", ""), "camera.focal_px");
  expectError(replaced(kConeYaml, "  rim_radius_m: 0.06876\n", ""), "cone.rim_radius_m");
  expectError(replaced(kMultipartYaml, "  cone_apex_height_m: 0.027771156\n", ""), "multipart.cone_apex_height_m");
  expectError(replaced(kConeYaml, "model: cone", "model: paraboloid"), "model");
  expectError(replaced(kConeYaml, "apex_height_m: 0.04", "apex_height_m: -0.04"), "cone.apex_height_m");
  expectError(replaced(kConeYaml, "half_angle_deg: 65.0", "half_angle_deg: 95.0"), "half_angle_deg");
  expectError(replaced(kConeYaml, "focal_px: 240.0", "focal_px: abc"), "camera.focal_px");
  expectError(replaced(kConeYaml, "u0_px: 321.7", "u0_px: 700"), "u0_px");
  expectError(replaced(kMultipartYaml, "rim_radius_m: 0.031807", "rim_radius_m: 0.015"), "rim_radius_m");
  expectError(replaced(kMultipartYaml, "junction_radius_m: 0.019312", "junction_radius_m: 0.06"), "junction_radius_m");
  expectError(replaced(kMultipartYaml, "sphere_center_height_m: 0.082329", "sphere_center_height_m: 0.04"), "sphere_center_height_m");
  // The redundant apex height must agree to 1e-6 m.
  expectError(replaced(kMultipartYaml, "cone_apex_height_m: 0.027771156", "cone_apex_height_m: 0.027781156"), "cone_apex_height_m");
  EXPECT_NO_THROW(parseMirrorYaml(replaced(kMultipartYaml, "cone_apex_height_m: 0.027771156", "cone_apex_height_m: 0.0277716")));
  expectError("[1, 2]", "map");
  EXPECT_THROW(readMirrorYaml("/nonexistent/MIRROR.yaml"), IoError);
}

TEST(OmniMirrorYaml, AnImageOfAnotherSizeIsAnError) {
  const OmniSensor s = parseMirrorYaml(kConeYaml);
  EXPECT_NO_THROW(checkImageSize(s, 640, 480, "a.png"));
  try {
    checkImageSize(s, 800, 600, "a.png");
    ADD_FAILURE();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("a.png"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("640 x 480"), std::string::npos);
  }
}

}  // namespace
}  // namespace selfloc::omni
