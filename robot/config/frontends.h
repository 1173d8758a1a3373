#pragma once
// The front ends' part of the one configuration (robot/config/configuration.h): the floor camera, the
// omnidirectional camera, path planning, the cooperative filter and the live service. Kept out of
// configuration.h because the camera headers bring OpenCV: a file that only needs the laser sections
// includes configuration.h, a front-end command includes this too. Their keys are listed once, in
// robot/config/frontend_fields.h.
#include "engine/cooperative/cooperative_options.h"
#include "engine/planning/planning_options.h"
#include "robot/config/configuration.h"
#include "robot/service/service_options.h"
#include "sensors/floorcam/calibration.h"
#include "sensors/floorcam/floor_analysis_options.h"
#include "sensors/floorcam/floor_mapping.h"
#include "sensors/floorcam/square_detection.h"
#include "sensors/omni/omni_localizer.h"
#include "sensors/omni/radial_edges.h"

namespace selfloc::config {

// `selfloc floorcam` (paper section 2.2).
struct FloorcamSection {
  floorcam::FloorAnalysisOptions analysis;        // analyze, map: the free floor of a frame
  floorcam::CalibrationOptions calibration;       // calibrate
  floorcam::SquareDetectionOptions square;        // calibrate: the white square in each image
  floorcam::FloorMappingOptions mapping;          // map: a frame's mask into the vote grid
};

// `selfloc omni` (paper section 3).
struct OmniSection {
  omni::RadialEdgeOptions edges;          // edges, tracks, localize: the radial lines of a frame
  omni::OmniLocalizerOptions localizer;   // localize (its tracker: tracks too)
};

// `selfloc plan` (paper section 2.3).
struct PlanningSection {
  planning::ObstacleOptions obstacles;
  planning::GrowOptions grow;
  planning::VisibilityOptions visibility;
  planning::GridPlannerOptions grid_planner;
};

// `selfloc coop` (paper section 5).
struct CoopSection {
  coop::DistributedFilterOptions filter;
};

// `selfloc serve` (issue 17): the map and the tracking; ports, addresses and limits stay options.
struct ServiceSection {
  service::ServiceMapOptions map;
  service::TrackerOptions tracker;
};

struct FrontEnds {
  FloorcamSection floorcam;
  OmniSection omni;
  PlanningSection planning;
  CoopSection coop;
  ServiceSection service;
  // Every section's validate() but the service's, whose checks live in selfloc::service (above this
  // library): `selfloc serve` checks those (validateServiceSection). Throws InvalidArgument.
  void validate() const;
};

// The service section's checks (defined inline: they call robot/service, which links this library).
inline void validateServiceSection(const ServiceSection& s) {
  s.map.validate();
  s.tracker.validate();
}

// The configuration's resolved front-end part, written back (for FILE.config.yaml beside a report).
inline FrontEnds& frontEnds(Configuration& c) { return *c.front_ends; }
inline const FrontEnds& frontEnds(const Configuration& c) { return *c.front_ends; }

// --config FILE's configuration, or the defaults when `path` is empty.
inline Configuration configurationOrDefaults(const std::string& path) {
  return path.empty() ? defaultConfiguration() : loadConfiguration(path);
}

// FILE.json (or FILE.yaml) -> FILE.config.yaml (any other name: NAME.config.yaml), written atomically.
void writeConfigurationBeside(const std::string& output_path, const Configuration& c);

}  // namespace selfloc::config
