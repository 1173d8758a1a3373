#pragma once
// Outputs are written to PATH.tmp and renamed over PATH, so an interrupted run never leaves a
// half-written file where a user (or nav2) expects a complete one. A set of outputs that belong
// together (integrate's folder) is written into a temporary folder beside it and swapped in whole
// (OutputFolder), so a kill at any point leaves the folder wholly old or wholly new.
#include <string>
#include <vector>

namespace selfloc {

// Writes `content` to `path` atomically; throws IoError naming the path on failure.
void writeFileAtomically(const std::string& path, const std::string& content);

// Before a long computation: throws InvalidArgument naming `option` (e.g. "--json") unless the file
// `path` can be written (its folder exists and is writable, and `path` is not a folder).
void checkOutputFile(const std::string& path, const std::string& option);

// Before a long computation: throws InvalidArgument naming `option` unless `dir` can be replaced by an
// OutputFolder: its parent exists (or can be created) and is writable, and `dir` is absent or a folder
// holding only names in `known` (and their .tmp), so that swapping it never removes a user's files.
void checkOutputFolder(const std::string& dir, const std::vector<std::string>& known, const std::string& option);

// A folder of outputs written as one: files go into a temporary folder `.NAME.tmp-PID` beside `dir`;
// commit() swaps it with `dir` (renameat2 RENAME_EXCHANGE: one atomic step; a plain rename when
// `dir` is absent) and removes the old contents. Temporaries left by earlier runs that were killed
// (their process is gone) are removed on construction. Not committed: the destructor removes the
// temporary folder and `dir` is untouched.
class OutputFolder {
 public:
  OutputFolder(const std::string& dir, const std::vector<std::string>& known);
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;
  // `name` inside the temporary folder.
  std::string path(const std::string& name) const;
  void commit();

 private:
  std::string dir_, tmp_;
  bool committed_ = false;
};

// Test hook of the atomic outputs: with SELFLOC_TEST_FAIL_AT=N in the environment, the Nth call (each
// file write and each step of a folder swap) ends the process at once with status 86, as a kill
// would. Only tests set the variable.
void testFailPoint();

}  // namespace selfloc
