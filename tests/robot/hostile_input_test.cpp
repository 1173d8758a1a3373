// Issue #19's corrupted-input corpus and memory bound. Every reader gets its valid seed (the fuzzers'
// corpus) empty, cut short, bit-flipped and made huge: the answer is a parse or a selfloc::Error that
// names the file, never another exception (the sanitizer passes run this too). Then the commands run
// under a capped address space on inputs that once took gigabytes: they end with a clear error.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "engine/error.h"
#include "robot/config/configuration.h"
#include "robot/io/map_io.h"
#include "robot/io/segment_map_io.h"
#include "robot/io/trajectory.h"
#include "sensors/floorcam/calibration_io.h"
#include "sensors/floorcam/image_io.h"
#include "sensors/laser/carmen_log.h"
#include "sensors/omni/mirror_model.h"
#include "temp_dir.h"

namespace selfloc {
namespace {

namespace fs = std::filesystem;

std::string readBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// The corpus files of the camera harnesses hold several files split at NUL bytes: the first one.
std::string firstPart(const fs::path& p) {
  const std::string bytes = readBytes(p);
  return bytes.substr(0, bytes.find('\0'));
}

const fs::path kCorpus = fs::path(SELFLOC_SOURCE_DIR) / "tests/fuzz/corpus";

// A reader that takes a path.
struct Reader {
  std::string name;
  std::string seed;                                   // file of the corpus
  std::function<void(const std::string&)> read;       // throws selfloc::Error on bad input
  bool line_bounded = true;                           // a 2 MiB line is refused
  bool empty_is_valid = false;                        // an empty file means something
};

std::vector<Reader> readers() {
  return {
      {"carmen", "carmen/small.log", [](const std::string& p) { laser::readCarmenLog(p); }},
      {"tum", "tum/traj.tum", [](const std::string& p) { readTum(p); }},
      {"segment map", "segment_map/map.txt", [](const std::string& p) { readSegmentMap(p); }},
      {"configuration", "configuration/small.yaml",
       [](const std::string& p) { config::parseConfiguration(readBytes(p), p); }, false,
       true},  // an empty YAML document sets no key: the defaults
      {"mirror", "omni_files/cone_drive.txt",
       [](const std::string& p) { omni::parseMirrorYaml(firstPart(p), p); }, false},
      {"calibration", "floorcam_files/calib_and_poses.txt",
       [](const std::string& p) { floorcam::parseCalibrationYaml(firstPart(p), p); }, false},
      {"image", "image/frame_128x96.png", [](const std::string& p) { floorcam::readColorImage(p); }, false},
  };
}

// The variants of a seed: empty, cut at a third and two thirds, 24 single-bit flips spread over it,
// and (for the line-bounded readers) a 2 MiB line appended.
std::vector<std::pair<std::string, std::string>> variants(const std::string& seed, bool line_bounded) {
  std::vector<std::pair<std::string, std::string>> v;
  v.emplace_back("empty", "");
  v.emplace_back("cut at 1/3", seed.substr(0, seed.size() / 3));
  v.emplace_back("cut at 2/3", seed.substr(0, 2 * seed.size() / 3));
  for (int k = 0; k < 24; ++k) {
    std::string flipped = seed;
    const std::size_t at = (static_cast<std::size_t>(k) * 7919u) % seed.size();
    flipped[at] = static_cast<char>(flipped[at] ^ (1 << (k % 8)));
    v.emplace_back("bit " + std::to_string(k % 8) + " of byte " + std::to_string(at), flipped);
  }
  if (line_bounded) v.emplace_back("a 2 MiB line", seed + std::string(2u << 20, '7') + "\n");
  return v;
}

class HostileInput : public testing::TempDirTest {};

TEST_F(HostileInput, EveryReaderAnswersCorruptedFilesWithAnErrorNamingTheFile) {
  for (const Reader& r : readers()) {
    const std::string seed = readBytes(kCorpus / r.seed);
    ASSERT_FALSE(seed.empty()) << r.seed;
    // The seed itself reads: the variants start from a valid file.
    const std::string good = write("good", seed);
    EXPECT_NO_THROW(r.read(good)) << r.name;
    for (const auto& [what, bytes] : variants(seed, r.line_bounded)) {
      SCOPED_TRACE(r.name + ", " + what);
      const std::string file = write(r.name + " input", bytes);
      bool refused = false;
      try {
        r.read(file);
      } catch (const Error& e) {
        refused = true;
        EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << "the error does not name the file: " << e.what();
      } catch (const std::exception& e) {
        ADD_FAILURE() << "not a selfloc::Error: " << e.what();
      }
      if ((what == "empty" && !r.empty_is_valid) || what == "a 2 MiB line") {
        EXPECT_TRUE(refused);
      }
    }
  }
}

// ---- the commands under a capped address space --------------------------------------------------

const std::string kBinary = std::string(SELFLOC_BIN_DIR) + "/selfloc";

class CappedCommands : public testing::TempDirTest {
 protected:
  void SetUp() override {
    if (!fs::exists(kBinary)) GTEST_SKIP() << kBinary << " not built (unit-test-only build)";
#if defined(__SANITIZE_ADDRESS__)
    GTEST_SKIP() << "ASan reserves terabytes of address space: no cap possible";
#endif
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
    GTEST_SKIP() << "the sanitizers reserve terabytes of address space: no cap possible";
#endif
#endif
    TempDirTest::SetUp();
  }

  // `selfloc ARGS` in a shell whose address space is capped at kCapKiB; exit code and stderr.
  std::pair<int, std::string> run(const std::string& args) const {
    const std::string err = path(".stderr");
    const std::string cmd = "ulimit -v " + std::to_string(kCapKiB) + " && '" + kBinary + "' " + args +
                            " >/dev/null 2>'" + err + "' </dev/null";
    const int status = std::system(("bash -c \"" + cmd + "\"").c_str());
    const int code = status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return {code, readBytes(err)};
  }

  void expectCleanError(const std::string& args, const std::string& needle) const {
    const auto [code, err] = run(args);
    SCOPED_TRACE(args);
    EXPECT_EQ(code, 1) << err;
    EXPECT_NE(err.find("selfloc: error: "), std::string::npos) << err;
    EXPECT_NE(err.find(needle), std::string::npos) << "expected '" << needle << "' in: " << err;
    EXPECT_EQ(err.find("bad_alloc"), std::string::npos) << err;
    EXPECT_EQ(err.find("unexpected"), std::string::npos) << err;
  }

  // 1.5 GiB of address space: a few hundred MB above what a normal run of these commands maps (the
  // binary, its libraries, two threads' stacks and arenas), far below what the inputs below once took.
  static constexpr long kCapKiB = 1536L * 1024L;
};

// One FLASER line of n rays at 2 m, at pose (x, 0, 0).
std::string flaser(std::size_t n, double x, double stamp) {
  std::string s = "FLASER " + std::to_string(n);
  for (std::size_t k = 0; k < n; ++k) s += k % 2 ? " 2.5" : " 2.0";
  const std::string pose = " " + std::to_string(x) + " 0 0";
  return s + pose + pose + " " + std::to_string(stamp) + " host " + std::to_string(stamp) + "\n";
}

TEST_F(CappedCommands, HostileInputsEndInAClearErrorWithinTheCap) {
  // The control: a normal run fits in the cap, so the errors below come from the inputs.
  std::string log;
  for (int k = 0; k < 4; ++k) log += flaser(181, 0.3 * k, k);
  const std::string good = write("good.log", log);
  {
    const auto [code, err] = run("segments '" + good + "' 0");
    EXPECT_EQ(code, 0) << err;
  }
  // A FLASER line of 1,500,000 rays (it once took 757 MB and 104 s).
  expectCleanError("segments '" + write("huge.log", flaser(1500000, 0, 0)) + "' 0", "huge.log:1");
  // A stream without a newline.
  expectCleanError("segments /dev/zero 0", "/dev/zero");
  // A map_server map of 1e-6 m cells (10^12 cells for this 1 m image) and one of 1e12 m cells.
  std::string pgm = "P5\n20 20\n255\n" + std::string(400, '\xfe');
  write("map.pgm", pgm);
  const std::string tiny = write("tiny.yaml", "image: map.pgm\nresolution: 1e-9\norigin: [0, 0, 0]\nnegate: 0\n"
                                              "occupied_thresh: 0.65\nfree_thresh: 0.196\n");
  expectCleanError("localize '" + tiny + "' '" + good + "' 0", "tiny.yaml");
  const std::string vast = write("vast.yaml", "image: map.pgm\nresolution: 1e12\norigin: [0, 0, 0]\nnegate: 0\n"
                                              "occupied_thresh: 0.65\nfree_thresh: 0.196\n");
  expectCleanError("localize '" + vast + "' '" + good + "' 0", "vast.yaml");
  // A segment map with one wall 1000 km from the others (it once ended in std::bad_alloc).
  const std::string far = write("far.txt", "# selfloc segment map v1\n0 0 5 0\n5 0 5 5\n5 5 0 5\n1e6 0 1e6 3\n");
  expectCleanError("localize '" + far + "' '" + good + "' 0", "max_cells");
}

}  // namespace
}  // namespace selfloc
