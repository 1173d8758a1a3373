#pragma once
// `selfloc floorcam analyze | map | evaluate` (paper sections 2.2-2.3, CAMERA.md section 1), added to
// the floorcam group by addFloorcamAnalysisCommands (declared in robot/cli/floorcam_command.h).
#include "robot/cli/floorcam_command.h"
