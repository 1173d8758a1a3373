#pragma once
// The omnidirectional sensor of paper section 3: a pinhole camera looking straight up into a mirror of
// revolution. The optics are the binding interface /work/shared/CAMERA.md section 2 ("Pixel to viewing
// ray", steps 1-6), implemented here exactly and for any geometry that fits it: a cone (apex down) or a
// multipart mirror (a spherical cap joined at the junction circle to a reversed cone, with the blind ring
// of floor distances that neither part images).
//
// Sensor frame: origin at the pinhole, z up along the mirror axis, x the robot's forward, y its left.
// Pixels: u the column, v the row, (0, 0) the centre of the top-left pixel.
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Core>

namespace selfloc::omni {

struct OmniCamera {
  int image_width = 640;
  int image_height = 480;
  double focal_px = 240.0;          // f
  double u0_px = 321.7;             // principal point = image of the mirror axis
  double v0_px = 238.4;
  double pinhole_height_m = 0.55;   // h, above the floor
  // Throws InvalidArgument naming the field: sizes > 0, f > 0, h > 0, (u0, v0) inside the image.
  void validate() const;
};

struct ConeMirror {
  double apex_height_m = 0.04;                        // z_a above the pinhole (apex points at the camera)
  double half_angle_rad = 65.0 * 3.14159265358979323846 / 180.0;  // theta, axis to surface
  double rim_radius_m = 0.06876;
  // Throws InvalidArgument: z_a > 0 (else the denominator of t never gives a hit in front of the camera),
  // 0 < theta < 90 deg, rim > 0.
  void validate() const;
};

struct MultipartMirror {
  double sphere_radius_m = 0.05;                      // R
  double sphere_center_height_m = 0.082329;           // z_c above the pinhole
  double cone_half_angle_rad = 66.3982 * 3.14159265358979323846 / 180.0;
  double junction_radius_m = 0.019312;                // r_j
  double rim_radius_m = 0.031807;
  // z_a = z_c - sqrt(R^2 - r_j^2) - r_j / tan(theta): the reversed cone meets the sphere at the junction.
  double coneApexHeight() const;
  // Throws InvalidArgument: R > 0, z_c > R (the pinhole outside the sphere), 0 < r_j < R, the junction
  // in front of the sphere's silhouette as seen from the pinhole, 0 < theta < 90 deg, z_a > 0,
  // rim > r_j.
  void validate() const;
};

using Mirror = std::variant<ConeMirror, MultipartMirror>;

struct OmniSensor {
  OmniCamera camera;
  Mirror mirror = ConeMirror{};
  void validate() const;  // camera and mirror
  bool isCone() const { return std::holds_alternative<ConeMirror>(mirror); }
};

// CAMERA.md's example sensors (cone: f = 240; multipart: the step-6 figures hold at f = 300, see
// docs/omni.md).
OmniSensor exampleConeSensor();
OmniSensor exampleMultipartSensor();

enum class MirrorPart { Cone, Sphere, MultipartCone };
const char* mirrorPartName(MirrorPart part);

// Step 1-4: the viewing ray of a pixel.
struct ViewingRay {
  MirrorPart part = MirrorPart::Cone;
  Eigen::Vector3d camera_dir = Eigen::Vector3d::UnitZ();  // d, unit
  Eigen::Vector3d mirror_point = Eigen::Vector3d::Zero(); // P = t d, sensor frame (m)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();      // n at P, unit
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();   // r = d - 2 (d . n) n, unit
  double azimuth_rad = 0.0;                               // phi = atan2(u - u0, v0 - v)
  double image_radius_px = 0.0;                           // rho
};

// Step 2: the azimuth of a pixel, counter-clockwise from forward, in (-pi, pi].
double pixelAzimuth(const OmniCamera& cam, double u, double v);
double pixelImageRadius(const OmniCamera& cam, double u, double v);
// The pixel at image radius rho and azimuth phi (inverse of the two above).
Eigen::Vector2d pixelAt(const OmniCamera& cam, double rho_px, double azimuth_rad);

// The viewing ray of pixel (u, v), or nullopt when the pixel sees no mirror (step 3's last line).
std::optional<ViewingRay> pixelToRay(const OmniSensor& sensor, double u, double v);
// The same for the pixel at image radius rho on the forward half-plane (azimuth 0); the ray of any other
// pixel at that radius is this one turned about the axis.
std::optional<ViewingRay> radiusToRay(const OmniSensor& sensor, double rho_px);

// Step 5: where a viewing ray meets the floor, as the horizontal distance D from the axis; nullopt when
// the ray does not descend (r_z >= 0).
std::optional<double> rayFloorDistance(const ViewingRay& ray, double pinhole_height_m);

// Step 6: D of the image radius rho; nullopt where rho sees no mirror or the ray does not meet the floor.
std::optional<double> floorDistance(const OmniSensor& sensor, double rho_px);

// One mirror part's radii that image the floor. D grows strictly with rho on [rho_min_px, rho_max_px];
// floor_max_m is +inf when the part's floor range ends at the horizon.
struct FloorBand {
  MirrorPart part = MirrorPart::Cone;
  double rho_min_px = 0.0, rho_max_px = 0.0;
  double floor_min_m = 0.0, floor_max_m = 0.0;
};
// The bands in order of radius (one for the cone, up to two for the multipart mirror; floor distances
// between two bands form the blind ring).
std::vector<FloorBand> floorBands(const OmniSensor& sensor);

// The inverse of floorDistance: the image radius of the floor at distance D from the axis, by bisection
// on the band that images D (to 1e-9 px); nullopt in the blind ring, nearer than the first band or beyond
// the last.
std::optional<double> floorImageRadius(const OmniSensor& sensor, double distance_m);

// Image radius of the mirror's rim (the mirror's image is the disc rho <= this), and for a multipart
// mirror the radius of the junction circle (the boundary between sphere and cone; nullopt for a cone).
double rimImageRadius(const OmniSensor& sensor);
std::optional<double> junctionImageRadius(const OmniSensor& sensor);

// MIRROR.yaml (CAMERA.md section 2) with yaml-cpp. A missing key, a value of the wrong type, or geometry
// that does not fit the model raise ParseError naming the file, the key and its line; an unreadable file
// raises IoError. Unknown keys and the other model's section are ignored. The multipart section's
// redundant cone_apex_height_m must agree with its formula to 1e-6 m.
OmniSensor readMirrorYaml(const std::string& path);
OmniSensor parseMirrorYaml(const std::string& text, const std::string& name = "<mirror>");
std::string formatMirrorYaml(const OmniSensor& sensor);

// An image of width x height taken with `sensor`: throws InvalidArgument naming `what` (the image's
// file) and the mirror file's size when they differ.
void checkImageSize(const OmniSensor& sensor, int width, int height, const std::string& what);

}  // namespace selfloc::omni
