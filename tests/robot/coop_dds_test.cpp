// `selfloc coop robot` as separate processes over Cyclone DDS on loopback: four robots end with the
// estimates, covariances and cross-covariances of the centralized filter (eq. 21) run on the same
// simulated hall; a robot whose message is lost on the way is reported by the others, not ignored.
// Each test uses its own DDS domain id (from the process id) so parallel runs do not hear each other,
// and every child is bounded in time and killed by its pid if it overruns.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "engine/cooperative/centralized_filter.h"
#include "robot/coop/hall_scenario.h"
#include "temp_dir.h"

extern char** environ;

namespace selfloc::coop {
namespace {

namespace fs = std::filesystem;
const std::string kBinary = std::string(SELFLOC_BIN_DIR) + "/selfloc";

struct Child {
  pid_t pid = -1;
  int status = -1;
  bool exited = false;
  std::string out, err;
};

std::string slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

class CoopDds : public selfloc::testing::TempDirTest {
 protected:
  void SetUp() override {
    if (!fs::exists(kBinary)) GTEST_SKIP() << kBinary << " not built";
    TempDirTest::SetUp();
  }

  // A domain id of this process, distinct per test (`offset`).
  static int domain(int offset) { return 1 + static_cast<int>((::getpid() * 3 + offset) % 199); }

  pid_t spawn(const std::vector<std::string>& args, const std::string& tag) {
    std::vector<std::string> full = {kBinary};
    full.insert(full.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : full) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    const std::string out = path(tag + ".out"), err = path(tag + ".err");
    posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, kBinary.c_str(), &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    EXPECT_EQ(rc, 0) << "posix_spawn " << kBinary;
    return rc == 0 ? pid : -1;
  }

  // Waits for every child up to `seconds`; kills (by pid) and fails those still running.
  std::vector<Child> waitAll(const std::vector<pid_t>& pids, const std::vector<std::string>& tags, double seconds) {
    std::vector<Child> kids(pids.size());
    for (std::size_t k = 0; k < pids.size(); ++k) kids[k].pid = pids[k];
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    for (;;) {
      bool running = false;
      for (auto& c : kids) {
        if (c.exited || c.pid <= 0) continue;
        int st = 0;
        if (::waitpid(c.pid, &st, WNOHANG) == c.pid) {
          c.exited = true;
          c.status = st;
        } else {
          running = true;
        }
      }
      if (!running) break;
      if (std::chrono::steady_clock::now() > deadline) {
        for (auto& c : kids)
          if (!c.exited && c.pid > 0) {
            ::kill(c.pid, SIGKILL);
            ::waitpid(c.pid, &c.status, 0);
            ADD_FAILURE() << "robot process " << c.pid << " did not finish within " << seconds << " s";
          }
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    for (std::size_t k = 0; k < kids.size(); ++k) {
      kids[k].out = slurp(path(tags[k] + ".out"));
      kids[k].err = slurp(path(tags[k] + ".err"));
    }
    return kids;
  }
};

Mat3 mat(const nlohmann::json& a) {
  Mat3 m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = a.at(static_cast<std::size_t>(3 * r + c)).get<double>();
  return m;
}

TEST_F(CoopDds, FourRobotProcessesEndWithTheCentralizedEstimates) {
  HallOptions h;
  h.robots = 4;
  h.steps = 25;
  h.seed = 3;
  h.measure_probability = 0.5;
  h.width_m = 20.0;
  const int dom = domain(0);
  std::vector<pid_t> pids;
  std::vector<std::string> tags;
  for (int k = 0; k < h.robots; ++k) {
    tags.push_back("robot" + std::to_string(k));
    pids.push_back(spawn({"coop", "robot", "--id", std::to_string(k), "--robots", std::to_string(h.robots), "--steps",
                          std::to_string(h.steps), "--seed", std::to_string(h.seed), "--measure-probability", "0.5",
                          "--domain", std::to_string(dom), "--timeout", "20", "--quiet", "--out", path(tags.back() + ".json")},
                         tags.back()));
  }
  const std::vector<Child> kids = waitAll(pids, tags, 120.0);

  const HallScenario s = makeHallScenario(h);
  CentralizedFilter central(s.initial_estimate, s.initial_covariance);
  const CentralizedRun cr = runCentralized(s, central);
  ASSERT_GT(cr.applied, 10);
  double worst = 0.0;
  for (int k = 0; k < h.robots; ++k) {
    const Child& c = kids[static_cast<std::size_t>(k)];
    ASSERT_TRUE(c.exited && WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0) << "robot " << k << ": " << c.err;
    const auto j = nlohmann::json::parse(slurp(path(tags[static_cast<std::size_t>(k)] + ".json")));
    EXPECT_EQ(j.at("measurements_applied").get<int>(), cr.applied) << "robot " << k;
    const auto& p = j.at("pose");
    const PoseVec x(p.at(0).get<double>(), p.at(1).get<double>(), p.at(2).get<double>());
    const PoseVec xc = central.pose(k);
    for (int a = 0; a < 3; ++a) {
      const double d = a == 2 ? wrapAngle(x(a) - xc(a)) : x(a) - xc(a);
      worst = std::max(worst, std::abs(d) / std::max(std::abs(xc(a)), std::sqrt(central.block(k, k)(a, a))));
    }
    for (int l = 0; l < h.robots; ++l) {
      const Mat3 got = mat(j.at("cross_covariances").at(static_cast<std::size_t>(l)));
      const Mat3 want = central.block(k, l);
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
          worst = std::max(worst, std::abs(got(a, b) - want(a, b)) /
                                      std::sqrt(central.block(k, k)(a, a) * central.block(l, l)(b, b)));
    }
    EXPECT_EQ(mat(j.at("covariance")), mat(j.at("cross_covariances").at(static_cast<std::size_t>(k))));
  }
  EXPECT_LT(worst, 1e-9);
  // The robots did become correlated (the comparison is not of independent filters).
  EXPECT_GT(central.block(0, 1).cwiseAbs().maxCoeff() + central.block(2, 3).cwiseAbs().maxCoeff(), 1e-5);
}

TEST_F(CoopDds, ALostMessageIsReportedNotIgnored) {
  const int dom = domain(1);
  std::vector<pid_t> pids;
  const std::vector<std::string> tags = {"robot0", "robot1"};
  for (int k = 0; k < 2; ++k) {
    std::vector<std::string> args = {"coop", "robot", "--id", std::to_string(k), "--robots", "2", "--steps", "10",
                                     "--seed", "2", "--measure-probability", "1", "--domain", std::to_string(dom),
                                     "--timeout", "15", "--quiet"};
    if (k == 1) args.insert(args.end(), {"--drop-seq", "3"});
    pids.push_back(spawn(args, tags[static_cast<std::size_t>(k)]));
  }
  const std::vector<Child> kids = waitAll(pids, tags, 120.0);  // generous: a loaded host starts processes slowly
  for (const Child& c : kids) {
    ASSERT_TRUE(c.exited && WIFEXITED(c.status)) << c.err;
    EXPECT_EQ(WEXITSTATUS(c.status), 1) << c.err;
    EXPECT_NE(c.err.find("selfloc: error: "), std::string::npos) << c.err;
  }
  EXPECT_NE(kids[0].err.find("missed message(s) 3 of robot 1"), std::string::npos) << kids[0].err;
}

TEST_F(CoopDds, BadOptionsAreClearErrors) {
  const std::vector<pid_t> pids = {spawn({"coop", "robot", "--id", "4", "--robots", "4"}, "a"),
                                   spawn({"coop", "robot", "--id", "0", "--robots", "2", "--domain", "999"}, "b"),
                                   spawn({"coop", "simulate", "--robots", "0"}, "c"),
                                   spawn({"coop", "scaling", "--robots-list", "10,x"}, "d")};
  const std::vector<Child> kids = waitAll(pids, {"a", "b", "c", "d"}, 120.0);
  const std::vector<std::string> needles = {"--id 4 is not a robot", "--domain must be in [0, 200]", "--robots", "'x' is not a whole number"};
  for (std::size_t k = 0; k < kids.size(); ++k) {
    ASSERT_TRUE(kids[k].exited && WIFEXITED(kids[k].status)) << kids[k].err;
    EXPECT_EQ(WEXITSTATUS(kids[k].status), 1) << kids[k].err;
    EXPECT_NE(kids[k].err.find("selfloc: error: "), std::string::npos) << kids[k].err;
    EXPECT_NE(kids[k].err.find(needles[k]), std::string::npos) << kids[k].err;
  }
}

}  // namespace
}  // namespace selfloc::coop
