#pragma once
// Protocol P2 of ../shared/BENCHMARK.md ("relocalize"): the complete map is every even scan of a log
// placed at its reference pose; each query (scans i with i mod 10 = 1) is localized in it with no
// prior, by the voting localizer of paper section 2.4.
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "engine/localization/voting_localizer.h"
#include "engine/grid/vote_grid.h"
#include "sensors/laser/carmen_log.h"
#include "sensors/laser/segment_extraction.h"

namespace selfloc {

// Which segments the complete map is made of: the even scans' segments merged, or the segments
// vectorized from their vote grid (the path of a map_server map from any tool).
enum class MapSource { Segments, Grid };
MapSource parseMapSource(const std::string& s);  // "segments" | "grid"
std::string mapSourceName(MapSource m);
LocalizerDecision parseDecision(const std::string& s);  // "likelihood" | "eq12"
std::string decisionName(LocalizerDecision d);

struct RelocalizeOptions {
  MapSource map = MapSource::Segments;
  std::size_t scans_per_query = 1;  // 1: scan i alone; 3: scans i, i-2, i-4 placed by reference
  std::size_t query_modulo = 10;    // queries are the scans with i mod query_modulo == query_residue
  std::size_t query_residue = 1;
  int threads = 0;  // 0: all cores
  double correct_translation = 0.20;  // metres
  double correct_rotation_deg = 3.0;  // degrees
  laser::SegmentExtractionOptions extraction;
  LocalizerOptions localizer;  // threads is set from the field above
  std::size_t limit = 0;       // run only the first `limit` queries (0: all)
};

// The complete map of P2: segments of the even scans at their reference poses, merged where they
// overlap, and their vote grid.
struct CompleteMap {
  std::vector<Segment> raw_segments;  // every even scan's segments, world frame
  std::vector<Segment> segments;      // merged, or vectorized from the grid
  VoteGrid grid;
};
CompleteMap buildCompleteMap(const laser::CarmenLog& log, const laser::SegmentExtractionOptions& extraction,
                             MapSource source = MapSource::Segments);

// The partial map of a query: scan i, and with scans_per_query 3 scans i-2 and i-4 placed by their
// reference poses relative to i (those that exist), in scan i's frame; free space of scan i.
PartialMap queryMap(const laser::CarmenLog& log, std::size_t i, std::size_t scans_per_query,
                    const laser::SegmentExtractionOptions& extraction);

struct QueryOutcome {
  std::size_t scan = 0;
  Pose2 truth, estimate;
  PoseError error;
  bool correct = false;
  bool found = false;
  double ms = 0.0;  // segment extraction of the query's scans + localization
  double score = 0.0, runner_up_score = 0.0, confidence = 0.0;
  std::size_t hypotheses = 0;
};

struct RelocalizeSummary {
  std::size_t queries = 0;
  double correct_rate = 0.0;
  double median_trans_err_m = 0.0, median_rot_err_deg = 0.0;
  double mean_ms = 0.0, median_ms = 0.0;
  double mean_hypotheses = 0.0;
};

struct RelocalizeReport {
  std::string dataset;
  std::string map = "segments";
  std::string decide = "likelihood";
  std::size_t scans_per_query = 1;
  int threads = 1;  // the worker threads the localizer used
  std::size_t map_raw_segments = 0, map_segments = 0, map_corners = 0;
  std::size_t map_cells = 0;  // cells of the complete map's vote grid (its bounds)
  double map_seconds = 0.0;   // building the complete map and the localizer
  std::vector<QueryOutcome> outcomes;
  RelocalizeSummary summary;
};

RelocalizeReport runRelocalize(const laser::CarmenLog& log, const RelocalizeOptions& options,
                               const std::function<void(std::size_t, std::size_t)>& progress = {});

RelocalizeSummary summarize(const std::vector<QueryOutcome>& outcomes);
std::string relocalizeJson(const RelocalizeReport& report);
std::string relocalizeTable(const RelocalizeReport& report);

}  // namespace selfloc
