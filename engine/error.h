#pragma once
// The one exception hierarchy at selfloc's library boundary. Every layer throws these (or classes
// derived from them); the CLI catches selfloc::Error and prints "selfloc: error: <what()>".
#include <cstddef>
#include <stdexcept>
#include <string>

namespace selfloc {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

// An argument or option outside its documented domain.
class InvalidArgument : public Error {
 public:
  explicit InvalidArgument(const std::string& what) : Error(what) {}
};

// Input that could not be read as the format it claims to be. what() is "FILE:LINE: MESSAGE" (LINE is
// 1-based; 0 when the problem concerns the whole file, e.g. an empty or unreadable file).
class ParseError : public Error {
 public:
  ParseError(std::string file, std::size_t line, const std::string& message)
      : Error(file + ":" + std::to_string(line) + ": " + message),
        file_(std::move(file)),
        line_(line),
        message_(message) {}
  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  std::size_t line_;
  std::string message_;
};

// A file that could not be opened, read or written.
class IoError : public Error {
 public:
  explicit IoError(const std::string& what) : Error(what) {}
};

}  // namespace selfloc
