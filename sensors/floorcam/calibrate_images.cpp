#include "sensors/floorcam/calibrate_images.h"

#include <chrono>
#include <filesystem>
#include <map>

#include "engine/error.h"

namespace selfloc::floorcam {

ImageCalibration calibrateFromImages(const std::vector<CalibrationImage>& images, const std::vector<PoseLine>& poses,
                                     const std::string& poses_name, const CalibrationOptions& options,
                                     const SquareDetectionOptions& detection) {
  options.validate();
  detection.validate();
  if (static_cast<int>(images.size()) < options.min_images)
    throw InvalidArgument("calibration needs at least " + std::to_string(options.min_images) + " images, got " +
                          std::to_string(images.size()));
  std::map<std::string, std::size_t> line_of, image_of;
  for (std::size_t k = 0; k < poses.size(); ++k) line_of[poses[k].image_name] = k;
  for (std::size_t i = 0; i < images.size(); ++i) {
    const std::string base = std::filesystem::path(images[i].path).filename().string();
    if (!line_of.count(base)) throw InvalidArgument("image " + images[i].path + " has no line in " + poses_name);
    if (!image_of.emplace(base, i).second) throw InvalidArgument("image name " + base + " is given twice");
  }
  ImageCalibration out;
  const auto t0 = std::chrono::steady_clock::now();
  const CalibrationImage* first = nullptr;
  // POSES.txt's order: its first line's image defines frame S and the robot frame of T.
  for (const PoseLine& l : poses) {
    const auto it = image_of.find(l.image_name);
    if (it == image_of.end()) continue;
    const CalibrationImage& im = images[it->second];
    if (im.image.empty()) throw InvalidArgument("image " + im.path + " is empty");
    if (!first) {
      first = &im;
    } else if (im.image.size() != first->image.size()) {
      throw InvalidArgument("image " + im.path + " is " + std::to_string(im.image.cols) + " x " +
                            std::to_string(im.image.rows) + " but " + first->path + " is " +
                            std::to_string(first->image.cols) + " x " + std::to_string(first->image.rows) +
                            ": all calibration images must have one size");
    }
    std::string why;
    const auto sq = detectSquare(im.image, detection, &why);
    if (!sq) throw InvalidArgument("no calibration square found in image " + im.path + ": " + why);
    out.views.push_back({im.path, sq->vertices_px, l.pose});
  }
  const auto t1 = std::chrono::steady_clock::now();
  out.result = calibrateFloorCamera(out.views, first->image.cols, first->image.rows, options);
  const auto t2 = std::chrono::steady_clock::now();
  out.detect_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  out.estimate_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
  return out;
}

}  // namespace selfloc::floorcam
