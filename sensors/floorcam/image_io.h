#pragma once
// Reading the floor camera's images with a clear error for a missing, empty, unreadable or truncated
// file (OpenCV's imread would return an empty or a partly decoded image without saying why).
#include <opencv2/core.hpp>
#include <string>

namespace selfloc::floorcam {

// An 8-bit, 3-channel BGR image (grey and 4-channel images are converted). Throws IoError naming the
// path when the file cannot be opened or is empty, and ParseError(path, 0, ...) when it is not a
// decodable image or a PNG / JPEG whose end marker is missing (truncated).
cv::Mat readColorImage(const std::string& path);

// The same on bytes already in memory; `name` is used in messages.
cv::Mat decodeColorImage(const std::string& bytes, const std::string& name);

}  // namespace selfloc::floorcam
