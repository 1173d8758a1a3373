#include "robot/io/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "engine/error.h"

namespace selfloc {

namespace fs = std::filesystem;

void testFailPoint() {
  // Read at every call (a file write costs far more): a test sets it in a child process midway.
  const char* v = std::getenv("SELFLOC_TEST_FAIL_AT");
  if (v == nullptr) return;
  static std::atomic<long> calls{0};
  if (++calls == std::strtol(v, nullptr, 10)) std::_Exit(86);
}

void writeFileAtomically(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw IoError("cannot write " + tmp + ": " + std::strerror(errno));
  const bool ok = std::fwrite(content.data(), 1, content.size(), f) == content.size();
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) {
    std::remove(tmp.c_str());
    throw IoError("cannot write " + tmp + ": " + std::strerror(errno));
  }
  testFailPoint();
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw IoError("cannot rename " + tmp + " to " + path + ": " + std::strerror(errno));
  }
}

namespace {

// The folder that holds `path` ("." for a bare name).
fs::path parentOf(const fs::path& path) {
  const fs::path p = path.parent_path();
  return p.empty() ? fs::path(".") : p;
}

// `dir` without a trailing separator, so that parent_path and filename mean the folder itself.
fs::path folderPath(const std::string& dir) {
  fs::path p(dir);
  while (!p.empty() && p.filename().empty() && p != p.root_path()) p = p.parent_path();
  return p;
}

void requireWritableFolder(const fs::path& folder, const std::string& what, const std::string& option) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw InvalidArgument(option + " " + what + ": the folder " + folder.string() + " does not exist");
  if (::access(folder.c_str(), W_OK | X_OK) != 0)
    throw InvalidArgument(option + " " + what + ": the folder " + folder.string() + " is not writable (" +
                          std::strerror(errno) + ")");
}

bool processAlive(long pid) { return pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM); }

}  // namespace

void checkOutputFile(const std::string& path, const std::string& option) {
  if (path.empty()) throw InvalidArgument(option + ": empty file name");
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InvalidArgument(option + " " + path + " is a folder, not a file");
  requireWritableFolder(parentOf(fs::path(path)), path, option);
}

void checkOutputFolder(const std::string& dir, const std::vector<std::string>& known, const std::string& option) {
  const fs::path d = folderPath(dir);
  if (d.empty()) throw InvalidArgument(option + ": empty folder name");
  if (d.filename() == "." || d.filename() == ".." || d == d.root_path())
    throw InvalidArgument(option + " " + dir + ": name a folder of its own (the outputs replace it whole)");
  std::error_code ec;
  const fs::path parent = parentOf(d);
  fs::create_directories(parent, ec);
  requireWritableFolder(parent, dir, option);
  const fs::file_status st = fs::symlink_status(d, ec);
  if (!fs::exists(st)) return;
  if (!fs::is_directory(st)) throw InvalidArgument(option + " " + dir + " exists and is not a folder");
  for (const fs::directory_entry& e : fs::directory_iterator(d, ec)) {
    std::string name = e.path().filename().string();
    if (name.size() > 4 && name.ends_with(".tmp")) name.resize(name.size() - 4);
    bool ours = false;
    for (const std::string& k : known) ours = ours || name == k;
    if (!ours)
      throw InvalidArgument(option + " " + dir + " holds " + e.path().filename().string() +
                            ", which selfloc did not write: the outputs replace the folder whole, so name a new "
                            "or empty folder (or one an earlier run wrote)");
  }
  if (ec) throw InvalidArgument(option + " " + dir + ": cannot list the folder: " + ec.message());
}

OutputFolder::OutputFolder(const std::string& dir, const std::vector<std::string>& known) {
  checkOutputFolder(dir, known, "output folder");
  const fs::path d = folderPath(dir), parent = parentOf(d);
  dir_ = d.string();
  const std::string prefix = "." + d.filename().string() + ".tmp-";
  std::error_code ec;
  // Temporaries of earlier runs that were killed: their process is gone.
  for (const fs::directory_entry& e : fs::directory_iterator(parent, ec)) {
    const std::string name = e.path().filename().string();
    if (!name.starts_with(prefix)) continue;
    char* end = nullptr;
    const long pid = std::strtol(name.c_str() + prefix.size(), &end, 10);
    if (processAlive(pid)) continue;
    // A run killed between the two renames of the fallback swap: its .old is the only complete set.
    if (std::string(end) == ".old" && !fs::exists(fs::symlink_status(d, ec))) fs::rename(e.path(), d, ec);
    else fs::remove_all(e.path(), ec);
  }
  tmp_ = (parent / (prefix + std::to_string(::getpid()))).string();
  fs::remove_all(tmp_, ec);
  if (!fs::create_directory(tmp_, ec) || ec)
    throw IoError("cannot create the temporary folder " + tmp_ + ": " + ec.message());
}

OutputFolder::~OutputFolder() {
  std::error_code ec;
  if (!tmp_.empty()) fs::remove_all(tmp_, ec);
}

std::string OutputFolder::path(const std::string& name) const { return (fs::path(tmp_) / name).string(); }

void OutputFolder::commit() {
  if (committed_) return;
  testFailPoint();
  std::error_code ec;
  if (fs::exists(fs::symlink_status(dir_, ec))) {
    // One atomic step: DIR becomes the new set and the temporary name holds the old one.
    if (::renameat2(AT_FDCWD, tmp_.c_str(), AT_FDCWD, dir_.c_str(), RENAME_EXCHANGE) == 0) {
      testFailPoint();
    } else if (errno == EINVAL || errno == ENOSYS || errno == ENOTSUP) {
      // A file system without the exchange: move the old set aside, then the new one in. A kill
      // between the two leaves DIR absent and the old set at .old, which the next run puts back.
      const std::string old = tmp_ + ".old";
      if (std::rename(dir_.c_str(), old.c_str()) != 0)
        throw IoError("cannot rename " + dir_ + " to " + old + ": " + std::strerror(errno));
      testFailPoint();
      if (std::rename(tmp_.c_str(), dir_.c_str()) != 0) {
        const int saved = errno;
        std::rename(old.c_str(), dir_.c_str());
        throw IoError("cannot rename " + tmp_ + " to " + dir_ + ": " + std::strerror(saved));
      }
      fs::rename(old, tmp_, ec);
    } else {
      throw IoError("cannot swap " + tmp_ + " with " + dir_ + ": " + std::strerror(errno));
    }
  } else if (std::rename(tmp_.c_str(), dir_.c_str()) != 0) {
    throw IoError("cannot rename " + tmp_ + " to " + dir_ + ": " + std::strerror(errno));
  }
  committed_ = true;
  fs::remove_all(tmp_, ec);  // the old set, or nothing
  testFailPoint();
}

}  // namespace selfloc
