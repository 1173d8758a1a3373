#pragma once
// Line-by-line reading with a bound on the line length, for the text readers of robot/io (TUM
// trajectories, segment maps). A line longer than the bound (a stream with no newline such as
// /dev/zero, a corrupt file) is a ParseError naming the file and the line as soon as the bound is
// passed: memory stays at the bound, never the whole stream.
#include <cstddef>
#include <istream>
#include <string>

namespace selfloc {

inline constexpr std::size_t kMaxLineBytes = std::size_t{1} << 20;  // 1 MiB, far above any real line

class BoundedLineReader {
 public:
  BoundedLineReader(std::istream& in, std::string file, std::size_t max_bytes = kMaxLineBytes);
  // The next line without its '\n' (a last line without one included); false at the end.
  bool next(std::string& line);
  std::size_t lineNumber() const { return number_; }  // 1-based, of the line last returned
  bool anyByte() const { return any_; }               // the stream held at least one byte

 private:
  std::istream& in_;
  std::string file_;
  std::size_t max_, number_ = 0;
  bool any_ = false;
};

}  // namespace selfloc
