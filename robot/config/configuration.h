#pragma once
// The one configuration: every options struct of the commands, with the code's defaults, overridable
// from a YAML file (`--config FILE`). robot/config/defaults.yaml is that file with every default
// written out (a test keeps it equal to the code). Unknown keys are an error naming the key and line,
// so a misspelt knob never silently does nothing. Each run writes the resolved configuration beside its
// report (configurationYaml).
#include <memory>
#include <string>

#include "engine/grid/cell_limit.h"
#include "engine/grid/vectorize.h"
#include "engine/grid/vote_grid.h"
#include "engine/localization/voting_localizer.h"
#include "engine/mapping/integrator.h"
#include "engine/mapping/segment_map.h"
#include "engine/matching/matcher.h"
#include "sensors/laser/segment_extraction.h"

namespace selfloc::config {

struct FrontEnds;  // robot/config/frontends.h: the cameras', planning's, coop's and the service's sections

// Holds the front ends' sections by value (deep copies) without their headers (OpenCV) here.
class FrontEndsBox {
 public:
  FrontEndsBox();
  FrontEndsBox(const FrontEndsBox& other);
  FrontEndsBox& operator=(const FrontEndsBox& other);
  ~FrontEndsBox();
  FrontEnds& operator*() { return *p_; }
  const FrontEnds& operator*() const { return *p_; }
  FrontEnds* operator->() { return p_.get(); }
  const FrontEnds* operator->() const { return p_.get(); }

 private:
  std::unique_ptr<FrontEnds> p_;
};

struct Configuration {
  // Worker threads of every engine object a command makes (0: all cores). The one thread setting:
  // --threads overrides it, and the commands hand it to each matcher, localizer and pose graph.
  int threads = 0;
  long max_cells = static_cast<long>(kDefaultMaxCells);  // every grid and index (engine/grid/cell_limit.h)
  laser::SegmentExtractionOptions extraction;  // scans -> segments (paper section 4)
  MatcherOptions matcher;                      // match, pairs (section 4)
  LocalizerOptions localizer;                  // localize, relocalize (section 2.4)
  IntegrateOptions integrate;                  // integrate (sections 4, 2.3)
  VoteGridOptions vote_grid;                   // the maps integrate writes (section 2.3)
  SegmentMergeOptions segment_map;             // the merged segment map integrate writes
  VectorizeOptions vectorize;                  // a map_server grid -> walls (localize)
  FrontEndsBox front_ends;                     // floorcam, omni, planning, coop, service (frontends.h)
};

// The defaults of the code, with the project's default method ("all").
Configuration defaultConfiguration();

// The defaults overlaid with the keys of the YAML file at `path`. Throws ParseError(path, line, ...) for
// unknown keys, values of the wrong type or out of range, and IoError when the file cannot be read.
Configuration loadConfiguration(const std::string& path);

// Parses YAML text (`name` is used in error messages) onto `base`.
Configuration parseConfiguration(const std::string& text, const std::string& name,
                                 Configuration base = defaultConfiguration());

// Every knob with its value, in the file's format; loading it gives back the same configuration.
std::string configurationYaml(const Configuration& c);

}  // namespace selfloc::config
