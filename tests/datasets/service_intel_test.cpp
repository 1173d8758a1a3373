// The live service on a real log: intel streamed into the map `selfloc integrate` makes of it, with
// no initial pose, through an in-process server on a loopback port; and a robot kidnapped mid-log.
// The map has its own frame: errors are counted after the rigid alignment of ATE.
#include <gtest/gtest.h>

#include <filesystem>

#include "robot/protocols/integrate_log.h"
#include "robot/protocols/integration_outputs.h"
#include "robot/service/localization_server.h"
#include "robot/service/replay_client.h"
#include "robot/service/service_map.h"
#include "shared_logs.h"

namespace selfloc {
namespace {

TEST(ServiceIntel, ReplayedIntoItsIntegratedMapTheServiceHoldsTheRobot) {
  REQUIRE_SHARED_LOG(log, "intel");
  const auto dir = std::filesystem::temp_directory_path() / "selfloc_service_intel_map";
  std::filesystem::create_directories(dir);
  IntegrateOptions io;
  const IntegrationResult integrated = integrateLog(log, io);
  writeIntegrationOutputs(log, integrated, reportOf(log, integrated, true, true), dir.string());
  service::ServerOptions so;
  so.listen = "127.0.0.1:0";
  so.threads = 2;
  // The defaults: background relocalization that waits when the relocalization thread is idle (one
  // robot: every time), so each fix comes on its own frame.
  ASSERT_TRUE(so.relocalize_async);
  ASSERT_TRUE(so.relocalize_wait_when_idle);
  so.map.localizer.threads = 1;
  service::LocalizationServer server(service::loadServiceMap((dir / "map.yaml").string(), so.map), so, "intel");

  service::ReplayOptions o;
  o.target = server.address();
  o.frames = 400;
  const service::ReplayReport r = service::replayLog(log, o);
  EXPECT_EQ(r.dropped, 0u);
  EXPECT_EQ(r.errors, 0u);
  EXPECT_GE(r.first_fix_frame, 0);
  EXPECT_LE(r.first_fix_frame, 2) << "the first relocalization comes within the first 3 frames";
  // Floor below the target of 0.05 m, with room for the map's own error.
  EXPECT_LT(r.median_trans_err_after_fix_m, 0.08);

  o.skip_at = 150;
  o.skip_count = 200;
  const service::ReplayReport k = service::replayLog(log, o);
  EXPECT_GE(k.kidnap_recovery_frames, 1);
  EXPECT_LE(k.kidnap_recovery_frames, 5);
  EXPECT_LT(k.median_trans_err_after_fix_m, 0.1);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace selfloc
