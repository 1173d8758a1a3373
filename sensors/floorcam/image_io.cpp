#include "sensors/floorcam/image_io.h"

#include <cstring>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "engine/error.h"

namespace selfloc::floorcam {

namespace {
bool startsWith(const std::string& s, const char* magic, std::size_t n) {
  return s.size() >= n && std::memcmp(s.data(), magic, n) == 0;
}
}  // namespace

cv::Mat decodeColorImage(const std::string& bytes, const std::string& name) {
  if (bytes.empty()) throw IoError(name + ": the image file is empty");
  // libpng and libjpeg decode a cut-off file partly (with a warning on stderr at most): check the
  // formats' end markers first so a truncated frame is an error rather than a half-grey image.
  if (startsWith(bytes, "\x89PNG\r\n\x1a\n", 8)) {
    if (bytes.size() < 20 || bytes.compare(bytes.size() - 8, 4, "IEND") != 0)
      throw ParseError(name, 0, "truncated PNG (no IEND chunk at the end)");
  } else if (startsWith(bytes, "\xff\xd8", 2)) {
    std::size_t end = bytes.size();
    while (end > 2 && (bytes[end - 1] == '\0' || bytes[end - 1] == '\n')) --end;  // padding after EOI
    if (end < 4 || static_cast<unsigned char>(bytes[end - 2]) != 0xff || static_cast<unsigned char>(bytes[end - 1]) != 0xd9)
      throw ParseError(name, 0, "truncated JPEG (no end-of-image marker)");
  }
  const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
  cv::Mat img;
  try {
    img = cv::imdecode(raw, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw ParseError(name, 0, std::string("not a readable image: ") + e.what());
  }
  if (img.empty() || img.cols <= 0 || img.rows <= 0) throw ParseError(name, 0, "not a readable image");
  if (img.depth() != CV_8U) {
    cv::Mat c;
    img.convertTo(c, CV_8U, img.depth() == CV_16U ? 1.0 / 257.0 : 1.0);
    img = c;
  }
  if (img.channels() == 1) cv::cvtColor(img, img, cv::COLOR_GRAY2BGR);
  else if (img.channels() == 4) cv::cvtColor(img, img, cv::COLOR_BGRA2BGR);
  else if (img.channels() != 3) throw ParseError(name, 0, "unsupported channel count " + std::to_string(img.channels()));
  return img;
}

cv::Mat readColorImage(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open image " + path);
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw IoError("cannot read image " + path);
  in.seekg(0, std::ios::beg);
  std::string bytes(static_cast<std::size_t>(size), '\0');
  if (size > 0 && !in.read(bytes.data(), size)) throw IoError("cannot read image " + path);
  return decodeColorImage(bytes, path);
}

}  // namespace selfloc::floorcam
