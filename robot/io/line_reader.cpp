#include "robot/io/line_reader.h"

#include <streambuf>

#include "engine/error.h"

namespace selfloc {

BoundedLineReader::BoundedLineReader(std::istream& in, std::string file, std::size_t max_bytes)
    : in_(in), file_(std::move(file)), max_(max_bytes) {}

bool BoundedLineReader::next(std::string& line) {
  line.clear();
  std::streambuf* buf = in_.rdbuf();
  if (buf == nullptr || !in_.good()) return false;
  using Traits = std::char_traits<char>;
  for (;;) {
    const Traits::int_type c = buf->sbumpc();
    if (Traits::eq_int_type(c, Traits::eof())) {
      in_.setstate(std::ios::eofbit);
      if (line.empty()) return false;
      ++number_;
      return true;
    }
    any_ = true;
    if (Traits::to_char_type(c) == '\n') {
      ++number_;
      return true;
    }
    if (line.size() >= max_)
      throw ParseError(file_, number_ + 1,
                       "line longer than " + std::to_string(max_) + " bytes (no newline within the bound)");
    line.push_back(Traits::to_char_type(c));
  }
}

}  // namespace selfloc
