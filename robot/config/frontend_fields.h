#pragma once
// The front ends' knobs (robot/config/frontends.h), named once for the configuration's reader and
// writer, as robot/config/option_fields.h does for the laser sections (the same visitor). Kept apart so
// that option_fields.h brings neither OpenCV nor robot/service to the files that include it.
#include "robot/config/frontends.h"
#include "robot/config/option_fields.h"

namespace selfloc::config {

// ---- floor camera (paper section 2.2) ----

template <class V> void fields(V& v, MomentImageOptions& o) {
  v.field("window_px", o.window_px, "px: side of the moment window of eq. 9 (odd, 1..15)");
  v.field("grid_step_px", o.grid_step_px, "px: the sparse kernel's grid spacing (1: dense)");
  v.field("threads", o.threads, "threads of the moment kernel (0: all cores); --threads overrides");
}

template <class V> void fields(V& v, floorcam::FloorThresholdOptions& o) {
  v.field("l_static", o.l_static, "HSL lightness (0..1): the static part of eq. 10's threshold on L");
  v.field("l_dynamic", o.l_dynamic, "times the floor sample's robust spread of L");
  v.field("h_static_deg", o.h_static_deg, "deg: the static part of the threshold on hue");
  v.field("h_dynamic", o.h_dynamic, "times the sample's robust circular spread of hue");
  v.field("min_saturation_for_hue", o.min_saturation_for_hue, "HSL S (0..1): hue is tested only above this");
  v.field("s_static", o.s_static, "HSL S (0..1): the static part of the threshold on saturation");
  v.field("s_dynamic", o.s_dynamic, "times the sample's robust spread of S");
  v.field("moment_gain", o.moment_gain, "eq. 10: moment_max = this times the sample's moment percentile");
  v.field("moment_percentile", o.moment_percentile, "(0..1] the percentile of the sample's 4th moments");
  v.field("min_filter", o.min_filter, "(0..1): eq. 10's filter below this is an obstacle whatever the colour");
  v.field("illumination_fit", o.illumination_fit, "reference L as a quadratic surface from a first pass");
}

template <class V> void fields(V& v, floorcam::FloorAnalysisOptions& o) {
  v.section("moments", o.moments);
  v.field("sparse_moments", o.sparse_moments, "moments on the sparse grid (false: every pixel); --dense overrides");
  v.section("threshold", o.threshold);
  v.field("sample_size_px", o.sample_size_px, "px: side of the floor sample square at the bottom centre");
  v.field("morphology_px", o.morphology_px, "px: opening and closing square (odd, 1: none)");
  v.field("min_region_px", o.min_region_px, "px: smaller free blobs and obstacle holes are removed");
  v.field("polygon_epsilon_px", o.polygon_epsilon_px, "px: the free-floor polygon is simplified by at most this");
  v.field("polygon_max_range_m", o.polygon_max_range_m, "m: the polygon's rays are clipped to this");
}

template <class V> void fields(V& v, floorcam::HomographyFitOptions& o) {
  v.field("max_iterations", o.max_iterations, "Levenberg-Marquardt iterations");
  v.field("relative_tolerance", o.relative_tolerance, "stop when the squared error improves by less than this share");
}

template <class V> void fields(V& v, floorcam::CalibrationOptions& o) {
  v.field("square_side_m", o.square_side_m, "m: side of the white square (the paper's 21 cm); --square overrides");
  v.field("min_images", o.min_images, "fewer calibration images are refused");
  v.field("max_iterations", o.max_iterations, "Levenberg-Marquardt iterations of each stage");
  v.field("joint_refinement", o.joint_refinement, "refine M and T together at the end");
  v.field("min_pose_information", o.min_pose_information,
          "m per m (and per rad): the poses must determine T at least this well");
  v.section("homography", o.homography);
}

template <class V> void fields(V& v, floorcam::SquareDetectionOptions& o) {
  v.field("min_area_px", o.min_area_px, "px^2: the square's smallest image area");
  v.field("max_area_fraction", o.max_area_fraction, "its largest share of the image");
  v.field("min_fill", o.min_fill, "contour area / quadrilateral area of a candidate");
  v.field("min_contrast", o.min_contrast, "grey levels between the square's inside and its surroundings");
  v.field("border_margin_px", o.border_margin_px, "px: vertices closer to the border are refused");
  v.field("max_edge_rms_px", o.max_edge_rms_px, "px: edge points' spread about a side's fitted line");
}

template <class V> void fields(V& v, floorcam::FloorMappingOptions& o) {
  v.field("column_step_px", o.column_step_px, "px: every n-th image column is a ray; --column-step overrides");
  v.field("max_range_m", o.max_range_m, "m: floor farther than this is not mapped; --max-range overrides");
  v.field("min_obstacle_px", o.min_obstacle_px, "px: shorter non-free runs up a column are skipped");
}

template <class V> void fields(V& v, FloorcamSection& o) {
  v.section("analysis", o.analysis);
  v.section("calibration", o.calibration);
  v.section("square", o.square);
  v.section("mapping", o.mapping);
}

// ---- omnidirectional camera (paper section 3) ----

template <class V> void fields(V& v, omni::PanoramaOptions& o) {
  v.field("azimuth_step_deg", o.azimuth_step_deg, "deg: row spacing of the unwrapped image");
  v.field("radius_step_px", o.radius_step_px, "px: column spacing");
  v.field("inner_radius_px", o.inner_radius_px, "px: the first column's image radius");
  v.field("rim_margin_px", o.rim_margin_px, "px: the last column stays this far inside the rim");
  v.field("pad_rows", o.pad_rows, "rows repeated at both ends (no wrap-around in the filters)");
}

template <class V> void fields(V& v, omni::RadialEdgeOptions& o) {
  v.section("panorama", o.panorama);
  v.field("min_run_px", o.min_run_px, "px: shortest radial run of gradient that makes an edge");
  v.field("max_gap_px", o.max_gap_px, "px: weak samples bridged inside a run");
  v.field("hysteresis", o.hysteresis, "a run extends over samples above this share of the threshold");
  v.field("max_drift_rows", o.max_drift_rows, "rows: a line drifting more over its run is not radial");
  v.field("noise_factor", o.noise_factor, "gradient threshold in robust noise units of its radius");
  v.field("min_contrast", o.min_contrast, "grey levels: and at least this step");
  v.field("rim_reach_px", o.rim_reach_px, "px: a line must reach this close to the rim ...");
  v.field("long_run_px", o.long_run_px, "px: ... unless it is at least this long");
  v.field("suppression_deg", o.suppression_deg, "deg: non-maximum suppression across azimuth");
  v.field("contact_search_px", o.contact_search_px, "px: the floor contact is looked for this far out of the run's end");
  v.field("contact_samples", o.contact_samples, "floor/wall boundary samples on each side of the line ...");
  v.field("contact_first_arc_px", o.contact_first_arc_px, "px: ... from this arc away from it, 1 px apart");
  v.field("contact_agree_px", o.contact_agree_px, "px: the two sides' floor contacts are averaged when this close");
  v.field("blind_margin_px", o.blind_margin_px, "px: an end this close to a mirror part boundary is no contact");
}

template <class V> void fields(V& v, OdometryNoise& o) {
  v.field("trans_sigma_per_m", o.trans_sigma_per_m, "m per m driven: along-track and lateral error");
  v.field("rot_sigma_per_m", o.rot_sigma_per_m, "rad per m driven: heading drift");
  v.field("rot_sigma_per_rad", o.rot_sigma_per_rad, "rad per rad turned");
  v.field("trans_sigma_floor_m", o.trans_sigma_floor_m, "m per increment (keeps P positive definite)");
  v.field("rot_sigma_floor_rad", o.rot_sigma_floor_rad, "rad per increment");
}

template <class V> void fields(V& v, omni::EdgeTrackerOptions& o) {
  v.field("azimuth_sigma_rad", o.azimuth_sigma_rad, "rad: detector azimuth noise");
  v.field("azimuth_process_sigma_rad", o.azimuth_process_sigma_rad, "rad per frame: what the motion model misses");
  v.field("distance_sigma_rel", o.distance_sigma_rel, "share of the distance (paper 3.2: about 2%)");
  v.field("distance_sigma_floor_m", o.distance_sigma_floor_m, "m");
  v.field("initial_inverse_distance_per_m", o.initial_inverse_distance_per_m, "1/m: an edge first seen without a floor contact");
  v.field("initial_inverse_distance_sigma_per_m", o.initial_inverse_distance_sigma_per_m, "1/m");
  v.field("max_inverse_distance_per_m", o.max_inverse_distance_per_m, "1/m: nothing is nearer than its inverse");
  v.section("odometry", o.odometry);
  v.field("gate_probability", o.gate_probability, "chi-square gate of a detection against a track");
  v.field("max_gate_rad", o.max_gate_rad, "rad: and at most this far, however uncertain the track");
  v.field("min_birth_separation_rad", o.min_birth_separation_rad, "rad: no new track this close to a prediction");
  v.field("confirm_hits", o.confirm_hits, "hits before a track counts as an edge");
  v.field("tentative_max_misses", o.tentative_max_misses, "an unconfirmed track dies at this many misses");
  v.field("max_misses", o.max_misses, "a confirmed track dies after this many misses in a row");
  v.field("common_rotation_min_tracks", o.common_rotation_min_tracks, "confirmed tracks agreeing on a common rotation (0: never)");
  v.field("keep_finished", o.keep_finished, "keep dead tracks (omni tracks keeps them anyway)");
}

template <class V> void fields(V& v, omni::TriangulationOptions& o) {
  v.field("azimuth_sigma_rad", o.azimuth_sigma_rad, "rad: for the result's covariance");
  v.field("min_parallax_rad", o.min_parallax_rad, "rad: rays closer to parallel fix no point");
  v.field("max_iterations", o.max_iterations, "Gauss-Newton iterations on the azimuth residuals");
}

template <class V> void fields(V& v, omni::ReferenceSelectionOptions& o) {
  v.field("max_references", o.max_references, "edges per frame at most (section 3.3)");
  v.field("sectors", o.sectors, "azimuth sectors they are spread over");
  v.field("min_age_frames", o.min_age_frames, "frames an edge must have been tracked");
  v.field("near_distance_m", o.near_distance_m, "m: nearer edges score fully, farther ones as 1/D");
  v.field("ahead_weight", o.ahead_weight, "score of an edge ahead or behind (1: lateral)");
}

// The measurement sigmas of the re-localization are the localizer's own (not listed here).
template <class V> void fields(V& v, omni::RelocalizationOptions& o) {
  v.field("gate_sigmas", o.gate_sigmas, "a detection is explained within this many sigmas");
  v.field("ambiguity_margin", o.ambiguity_margin, "a match refines the pose only if no other map edge fits within this");
  v.field("min_pair_separation_m", o.min_pair_separation_m, "m: two points this close fix no heading");
  v.field("min_range_m", o.min_range_m, "m: map edges considered lie beyond this ...");
  v.field("max_range_m", o.max_range_m, "m: ... and within this of a hypothesis");
  v.field("min_inliers", o.min_inliers, "detections the answer must explain ...");
  v.field("min_distance_inliers", o.min_distance_inliers, "... of which this many with a matching distance");
  v.field("min_inlier_share", o.min_inlier_share, "... and this share of the detections with a distance");
  v.field("min_score_margin", o.min_score_margin, "score the best must beat every distinct pose by");
  v.field("distinct_position_m", o.distinct_position_m, "m: poses further apart are distinct ...");
  v.field("distinct_heading_rad", o.distinct_heading_rad, "rad: ... or turned more");
  v.field("refine_best", o.refine_best, "hypotheses refined after the first scoring");
}

template <class V> void fields(V& v, omni::OmniRecoveryOptions& o) {
  v.field("enabled", o.enabled, "detect a lost pose filter and re-localize from the map");
  v.field("min_ranged_tracks", o.min_ranged_tracks, "tracks with a distance a frame needs to test the filter");
  v.field("min_consistent_share", o.min_consistent_share, "a frame is inconsistent when fewer of them fit a map edge");
  v.field("lost_frames", o.lost_frames, "inconsistent frames in a row: lost");
  v.field("confirm_frames", o.confirm_frames, "re-localizations on consecutive frames that must agree ...");
  v.field("agree_position_m", o.agree_position_m, "m: ... to within this ...");
  v.field("agree_heading_rad", o.agree_heading_rad, "rad: ... and this");
  v.field("restart_sigma_xy_m", o.restart_sigma_xy_m, "m: the restarted filter's position sigma (at least)");
  v.field("restart_sigma_theta_rad", o.restart_sigma_theta_rad, "rad: its heading sigma (at least)");
  v.section("relocalization", o.relocalization);
}

template <class V> void fields(V& v, omni::OmniLocalizerOptions& o) {
  v.section("tracker", o.tracker);
  v.section("odometry", o.odometry);
  v.field("initial_sigma_xy_m", o.initial_sigma_xy_m, "m: the initial pose's position uncertainty");
  v.field("initial_sigma_theta_rad", o.initial_sigma_theta_rad, "rad");
  v.field("bearing_sigma_rad", o.bearing_sigma_rad, "rad: an edge's azimuth noise in the update; --bearing-sigma-deg overrides");
  v.field("use_distance", o.use_distance, "floor-contact distances in the update; --no-distance overrides");
  v.field("distance_sigma_floor_m", o.distance_sigma_floor_m, "m: sigma(D) = floor + rel D + quad D^2");
  v.field("distance_sigma_rel", o.distance_sigma_rel, "share of D");
  v.field("distance_sigma_quad_per_m", o.distance_sigma_quad_per_m, "1/m");
  v.field("min_landmark_range_m", o.min_landmark_range_m, "m: map edges considered lie beyond this ...");
  v.field("max_landmark_range_m", o.max_landmark_range_m, "m: ... and within this of the predicted pose");
  v.field("gate_probability", o.gate_probability, "chi-square gate of a track against a map edge");
  v.field("ambiguity_margin", o.ambiguity_margin, "Mahalanobis^2 the runner-up must exceed the best by");
  v.field("min_track_hits", o.min_track_hits, "a track is used from this many hits on");
  v.field("label_max_failures", o.label_max_failures, "failed gates before a track forgets its map edge");
  v.field("triangulation_views", o.triangulation_views, "views of a track triangulated for its distance");
  v.field("triangulated_range_max_rel_sigma", o.triangulated_range_max_rel_sigma, "share of D a triangulated sigma must stay below");
  v.section("triangulation", o.triangulation);
  v.section("selection", o.selection);
  v.section("recovery", o.recovery);
}

template <class V> void fields(V& v, OmniSection& o) {
  v.section("edges", o.edges);
  v.section("localizer", o.localizer);
}

// ---- path planning (paper section 2.3) ----

template <class V> void fields(V& v, planning::ObstacleOptions& o) {
  v.field("unknown_is_obstacle", o.unknown_is_obstacle, "unknown cells are obstacles; --unknown overrides");
  v.field("closing_cells", o.closing_cells, "cells: closing joins wall fragments up to twice this apart; --closing");
  v.field("min_obstacle_area_m2", o.min_obstacle_area_m2, "m^2: smaller obstacle components are dropped; --min-obstacle");
  v.field("min_hole_area_m2", o.min_hole_area_m2, "m^2: smaller enclosed free pockets are filled; --min-hole");
  v.field("smoothing_m", o.smoothing_m, "m: outline notches up to this deep are filled; --smoothing");
}

template <class V> void fields(V& v, planning::GrowOptions& o) {
  v.field("robot_width_m", o.robot_width_m, "m: obstacles grow by half of it; --robot-width overrides");
  v.field("max_arc_step_rad", o.max_arc_step_rad, "rad: largest angle one edge of a grown corner covers");
}

template <class V> void fields(V& v, planning::VisibilityOptions& o) {
  v.field("bucket_m", o.bucket_m, "m: side of the buckets that index the grown obstacles");
  v.field("contact_tolerance_m", o.contact_tolerance_m, "m: a segment is blocked only deeper than this");
}

template <class V> void fields(V& v, planning::GridPlannerOptions& o) {
  v.field("max_expansions", o.max_expansions, "cells the A* baseline expands before it gives up");
}

template <class V> void fields(V& v, PlanningSection& o) {
  v.section("obstacles", o.obstacles);
  v.section("grow", o.grow);
  v.section("visibility", o.visibility);
  v.section("grid_planner", o.grid_planner);
}

// ---- cooperative localization (paper section 5) ----

template <class V> void fields(V& v, coop::DistributedFilterOptions& o) {
  v.field("threads", o.threads, "threads of a robot's cross-correlation update (0: all cores); --threads overrides");
  v.field("grain", o.grain, "robots per parallel chunk of that update");
}

template <class V> void fields(V& v, CoopSection& o) { v.section("filter", o.filter); }

// ---- live service (issue 17) ----

template <class V> void fields(V& v, service::ServiceMapOptions& o) {
  v.field("segment_point_step_m", o.segment_point_step_m, "m: a segment map becomes wall points this far apart");
  v.section("point_map", o.point_map);
  v.section("vectorize", o.vectorize);
  v.section("localizer", o.localizer);
}

template <class V> void fields(V& v, service::TrackerOptions& o) {
  v.section("match", o.match);
  v.field("min_inliers", o.min_inliers, "share of a frame's returns on the walls to be TRACKED; --track-min-inliers");
  v.field("max_correction_m", o.max_correction_m, "m: a larger correction of the prior is a jump");
  v.field("max_correction_rad", o.max_correction_rad, "rad");
  v.field("odometry_sigma_m", o.odometry_sigma_m, "m per frame: the prior's standard deviation");
  v.field("odometry_sigma_rad", o.odometry_sigma_rad, "rad per frame");
  v.field("lost_after", o.lost_after, "frames in a row that fail to track before relocalizing");
  v.field("relocalize_candidates", o.relocalize_candidates, "the voting localizer's best answers refined");
  v.field("relocalize_min_inliers", o.relocalize_min_inliers, "share of returns agreeing for a relocalization");
  v.field("relocalize_conflict_per_m", o.relocalize_conflict_per_m, "score lost per m of wall in seen-free space");
  v.field("relocalize_conflict_margin_m", o.relocalize_conflict_margin_m, "m: how deep in free space that wall lies");
  v.field("relocalize_scans", o.relocalize_scans, "frames localized together; --relocalize-scans overrides");
  v.field("relocalize_min_scans", o.relocalize_min_scans, "frames before one is tried; --relocalize-min-scans");
  v.field("relocalize_min_confidence", o.relocalize_min_confidence, "1 - runner-up / winner; --relocalize-min-confidence");
  v.section("extraction", o.extraction);
}

template <class V> void fields(V& v, ServiceSection& o) {
  v.section("map", o.map);
  v.section("tracker", o.tracker);
}

// The front ends' top-level sections, in the file's order.
template <class V> void frontEndSections(V& v, FrontEnds& f) {
  v.section("floorcam", f.floorcam);
  v.section("omni", f.omni);
  v.section("planning", f.planning);
  v.section("coop", f.coop);
  v.section("service", f.service);
}

}  // namespace selfloc::config
