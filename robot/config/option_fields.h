#pragma once
// Every knob of every options struct, named once: the configuration file's reader and writer both walk
// these lists (robot/config/configuration.cpp), so a field cannot be readable but not written, or
// documented under another name. A visitor V has
//   v.field(key, value, doc)     for double, int, std::size_t, unsigned, bool (and the enums below)
//   v.section(key, options)      for a nested struct, visited with its own fields()
// Units: metres and radians, as the code uses them; a key ending in _deg holds degrees in the code too.
#include "engine/grid/likelihood_field.h"
#include "engine/grid/vectorize.h"
#include "engine/grid/vote_grid.h"
#include "engine/localization/voting_localizer.h"
#include "engine/mapping/integrator.h"
#include "engine/mapping/loop_closure.h"
#include "engine/mapping/segment_map.h"
#include "engine/matching/matcher.h"
#include "engine/points/point_map.h"
#include "engine/points/point_refinement.h"
#include "sensors/laser/segment_extraction.h"

namespace selfloc::config {

template <class V> void fields(V& v, CornerOptions& o) {
  v.field("vertex_tolerance", o.vertex_tolerance, "m: two segments whose lines cross within this of both make a corner");
  v.field("min_amplitude", o.min_amplitude, "rad: flatter corners are not landmarks");
  v.field("max_amplitude", o.max_amplitude, "rad: sharper corners are not landmarks");
}

template <class V> void fields(V& v, GeneratorOptions& o) {
  v.field("amplitude_tolerance", o.amplitude_tolerance, "rad: corners paired only when their amplitudes agree this well");
  v.field("histogram_buckets", o.histogram_buckets, "orientation histogram buckets of the perpendicular generator (K)");
  v.field("histogram_spread", o.histogram_spread, "neighbouring buckets that also count as the principal direction");
  v.field("random_initial_pool", o.random_initial_pool, "longest segments the random generator starts from");
  v.field("random_draws_per_segment", o.random_draws_per_segment, "random draws per segment of the pool");
}

template <class V> void fields(V& v, MatchTestOptions& o) {
  v.field("max_angle", o.max_angle, "rad: matched segments are this parallel");
  v.field("max_distance", o.max_distance, "m: each end of the overlap within this of the other line");
  v.field("min_overlap", o.min_overlap, "m: shorter overlaps do not count");
}

template <class V> void fields(V& v, RefineOptions& o) {
  v.field("iterations", o.iterations, "Gauss-Newton iterations on the matched segments");
  v.section("test", o.test);
  v.field("converged_translation", o.converged_translation, "m: a step shorter than this stops");
  v.field("converged_rotation", o.converged_rotation, "rad: a turn smaller than this stops");
  v.field("min_eigen_ratio", o.min_eigen_ratio, "directions weaker than this share of the strongest are not moved");
}

template <class V> void fields(V& v, PointRefineOptions& o) {
  v.field("iterations", o.iterations, "point-to-line iterations");
  v.field("max_distance_start", o.max_distance_start, "m: correspondence gate at the first iteration");
  v.field("max_distance_end", o.max_distance_end, "m: gate at the last");
  v.field("max_distance_mid", o.max_distance_mid, "m: a middle gate held until the step stops (0: none)");
  v.field("stage_converged", o.stage_converged, "m: a held gate is left when the step is shorter");
  v.field("huber_scale", o.huber_scale, "m: Huber kernel scale (0: least squares)");
  v.field("normal_neighbour_distance", o.normal_neighbour_distance, "m: neighbours that give a return its line");
}

template <class V> void fields(V& v, PointVoteOptions& o) {
  v.field("window", o.window, "m: translations searched either way");
  v.field("cell", o.cell, "m: translation bins");
  v.field("per_rotation", o.per_rotation, "peaks kept per rotation");
  v.field("nms_translation", o.nms_translation, "m: peaks closer than this are one");
}

template <class V> void fields(V& v, MatcherOptions& o) {
  v.field("method", o.method, "generators: successive, random, perpendicular, all, or a '+'-joined union");
  v.section("corners", o.corners);
  v.section("generators", o.generators);
  v.section("test", o.test);
  v.section("refine", o.refine);
  v.section("final_test", o.final_test);
  v.field("free_space_weight", o.free_space_weight, "measure lost per metre of segment moved into seen-empty space");
  v.field("free_space_margin", o.free_space_margin, "m: how deep in free space a segment must lie to count");
  v.field("free_space_step", o.free_space_step, "m: sampling step along segments for the free-space check");
  v.field("point_refine", o.point_refine, "polish the winner on the raw returns");
  v.section("point_refinement", o.point_refinement);
  v.field("point_refine_max_shift", o.point_refine_max_shift, "m: the polish may move the winner this far");
  v.section("prior_free_polish", o.prior_free_polish);
  v.field("prior_free_polish_max_shift", o.prior_free_polish_max_shift, "m: the same without a prior");
  v.field("point_inlier_distance", o.point_inlier_distance, "m: a return agrees within this");
  v.field("max_corners", o.max_corners, "strongest corners kept per map");
  v.field("refine_top", o.refine_top, "best distinct candidates refined");
  v.field("segment_ends", o.segment_ends, "segment ends as virtual corners without a prior (corridors)");
  v.field("segment_end_min_length", o.segment_end_min_length, "m: shorter segments give no end candidate");
  v.field("segment_end_max_segments", o.segment_end_max_segments, "longest segments per map used for ends");
  v.field("segment_end_refine", o.segment_end_refine, "segment-end candidates refined");
  v.field("segment_end_point_weight", o.segment_end_point_weight, "measure per agreeing raw return in the ranking");
  v.field("segment_end_point_stride", o.segment_end_point_stride, "every n-th return sampled for that");
  v.field("prefilter_segments", o.prefilter_segments, "longest segments of M2 in the prefilter measure");
  v.field("prefilter_keep", o.prefilter_keep, "candidates kept by the prefilter");
  v.field("refine_min_eigen_ratio", o.refine_min_eigen_ratio, "truncated Gauss-Newton step without a prior");
  v.field("point_score_weight", o.point_score_weight, "score per return on the other scan's surface");
  v.field("point_score_distance", o.point_score_distance, "m: on the surface within this");
  v.field("point_score_gate", o.point_score_gate, "m: the surface is the line through the nearest return within this");
  v.field("point_conflict_weight", o.point_conflict_weight, "score lost per return moved into free space");
  v.field("point_conflict_stride", o.point_conflict_stride, "every n-th return checked for that");
  v.field("point_vote", o.point_vote, "correlative point vote for weak or ambiguous winners");
  v.field("point_vote_below", o.point_vote_below, "runs when the winner scores under this share of a perfect overlap");
  v.field("point_vote_ambiguity", o.point_vote_ambiguity, "or has a rival elsewhere within this");
  v.field("point_vote_rotations", o.point_vote_rotations, "strongest rotation peaks searched");
  v.field("point_vote_bin", o.point_vote_bin, "rad: rotation vote bins");
  v.field("point_vote_stride", o.point_vote_stride, "every n-th return of M2 votes");
  v.section("point_vote_search", o.point_vote_search);
  v.field("point_vote_refine", o.point_vote_refine, "best point-vote peaks refined");
  v.field("nms_translation", o.nms_translation, "m: candidates closer than this are one");
  v.field("nms_rotation", o.nms_rotation, "rad: and turned less than this");
  v.field("random_good_fraction", o.random_good_fraction, "random generator: a draw is good above this share");
  v.field("random_seed", o.random_seed, "seed of the random generator");
}

template <class V> void fields(V& v, PointMapOptions& o) {
  v.field("voxel", o.voxel, "m: returns thinned to one per voxel");
  v.field("normal_radius", o.normal_radius, "m: neighbours that fit a return's line");
  v.field("normal_min_points", o.normal_min_points, "fewer neighbours: no line");
  v.field("max_thickness", o.max_thickness, "m: a thicker neighbourhood is not a line");
  v.field("cell", o.cell, "m: lookup grid");
}

template <class V> void fields(V& v, PointMatchOptions& o) {
  v.field("iterations", o.iterations, "Gauss-Newton iterations against the point map");
  v.field("final_iterations", o.final_iterations, "iterations at the final gate");
  v.field("max_distance_start", o.max_distance_start, "m: first gate");
  v.field("max_distance_end", o.max_distance_end, "m: last gate");
  v.field("robust_scale", o.robust_scale, "m: robust kernel scale");
  v.field("point_to_point_weight", o.point_to_point_weight, "weight of returns with no line");
  v.field("damping", o.damping, "Levenberg damping");
  v.field("converged_translation", o.converged_translation, "m");
  v.field("converged_rotation", o.converged_rotation, "rad");
  v.field("inlier_distance", o.inlier_distance, "m: a return agrees within this");
  v.field("point_sigma", o.point_sigma, "m: noise of a return, for the covariance");
}

template <class V> void fields(V& v, PoseSearchOptions& o) {
  v.field("window_translation", o.window_translation, "m: searched either way");
  v.field("window_rotation", o.window_rotation, "rad: searched either way");
  v.field("resolution", o.resolution, "m: translation step");
  v.field("rotation_step", o.rotation_step, "rad");
  v.field("sigma", o.sigma, "m: score kernel");
  v.field("max_points", o.max_points, "returns scored per pose");
  v.field("per_rotation", o.per_rotation, "peaks kept per rotation");
  v.field("candidates", o.candidates, "poses returned");
  v.field("nms_translation", o.nms_translation, "m");
  v.field("nms_rotation", o.nms_rotation, "rad");
  v.field("max_cells", o.max_cells, "largest search grid (memory bound)");
}

template <class V> void fields(V& v, LikelihoodFieldOptions& o) {
  v.field("cell", o.cell, "m");
  v.field("sigma", o.sigma, "m");
  v.field("max_distance", o.max_distance, "m");
  v.field("max_angle", o.max_angle, "rad");
}

template <class V> void fields(V& v, LocalizerOptions& o) {
  v.section("map_corners", o.map_corners);
  v.section("partial_corners", o.partial_corners);
  v.field("max_amplitude_difference", o.max_amplitude_difference, "rad: corner pairs of similar amplitude (section 2.4)");
  v.field("max_partial_corners", o.max_partial_corners, "strongest corners of the partial map");
  v.field("hypothesis_weight", o.hypothesis_weight, "eq. 11's 10");
  v.field("cell", o.cell, "m: the Gaussian sum's array");
  v.field("sigma", o.sigma, "m: each hypothesis' Gaussian");
  v.field("gaussian_cutoff", o.gaussian_cutoff, "sigmas where a Gaussian is cut");
  v.field("margin", o.margin, "m: array margin around the map");
  v.field("max_maxima", o.max_maxima, "local maxima examined (0: all)");
  v.field("orientations_per_maximum", o.orientations_per_maximum, "orientations per maximum (0: all)");
  v.section("coarse_field", o.coarse_field);
  v.section("field", o.field);
  v.field("coarse_step", o.coarse_step, "m");
  v.field("max_coarse_samples", o.max_coarse_samples, "");
  v.field("screen_samples", o.screen_samples, "");
  v.field("screen_fraction", o.screen_fraction, "");
  v.field("fine_step", o.fine_step, "m");
  v.field("refine_top", o.refine_top, "");
  v.field("conflict_weight", o.conflict_weight, "");
  v.field("conflict_margin", o.conflict_margin, "m");
  v.field("conflict_ray_stride", o.conflict_ray_stride, "");
  v.field("orientation_bin", o.orientation_bin, "rad");
  v.section("refine", o.refine);
  v.section("refine_tight", o.refine_tight);
  v.field("K", o.K, "eq. 12");
  v.field("K1", o.K1, "eq. 12 (degrees of amplitude, as the paper writes it)");
  v.field("K2", o.K2, "eq. 12 (m)");
  v.field("pair_max_angle", o.pair_max_angle, "rad");
  v.field("pair_max_distance", o.pair_max_distance, "m");
  v.field("distinct_translation", o.distinct_translation, "m: the runner-up is another place beyond this");
  v.field("distinct_rotation", o.distinct_rotation, "rad");
  v.field("decide", o.decide, "likelihood or eq12");
}

template <class V> void fields(V& v, LoopClosureOptions& o) {
  v.field("stride", o.stride, "every n-th scan looks for a loop");
  v.field("min_gap", o.min_gap, "scans between the two ends of a loop");
  v.field("candidates", o.candidates, "nearest older scans tried");
  v.field("radius", o.radius, "m: older scans within this of the estimate");
  v.field("gate_translation", o.gate_translation, "m");
  v.field("gate_rotation_deg", o.gate_rotation_deg, "deg");
  v.field("relocalize_stride", o.relocalize_stride, "every n-th scan relocalized prior-free");
  v.field("relocalize_half", o.relocalize_half, "scans either side in the query");
  v.field("relocalize_rebuild", o.relocalize_rebuild, "scans between rebuilds of the old map");
  v.field("relocalize_radius", o.relocalize_radius, "m");
  v.field("relocalize_max_gate", o.relocalize_max_gate, "m: the part of the old map searched, around the estimate");
  v.field("track_loops", o.track_loops, "later loop ends searched where the last loop puts the estimate");
  v.field("relocalize_reuse", o.relocalize_reuse, "m: a localizer serves while the estimate stays this near");
  v.field("relocalize_cell", o.relocalize_cell, "m: square of scan positions");
  v.field("relocalize_cell_scans", o.relocalize_cell_scans, "most recent scans of each square in the old map");
  v.section("localizer", o.localizer);
  v.field("submap_half", o.submap_half, "");
  v.field("min_point_inliers", o.min_point_inliers, "");
  v.field("max_free_conflict", o.max_free_conflict, "");
  v.field("free_margin", o.free_margin, "m");
  v.field("max_refine_shift", o.max_refine_shift, "m");
  v.field("marginal_min_point_inliers", o.marginal_min_point_inliers, "");
  v.field("marginal_max_free_conflict", o.marginal_max_free_conflict, "");
  v.field("max_correction", o.max_correction, "m");
  v.field("drift_per_metre", o.drift_per_metre, "");
  v.field("rounds", o.rounds, "");
  v.field("covariance_from_points", o.covariance_from_points, "");
  v.field("point_sigma", o.point_sigma, "m");
  v.field("min_sigma_translation", o.min_sigma_translation, "m");
  v.field("min_sigma_rotation", o.min_sigma_rotation, "rad");
  v.field("max_sigma_translation", o.max_sigma_translation, "m");
  v.field("max_sigma_rotation", o.max_sigma_rotation, "rad");
  v.field("sequential_sigma_translation", o.sequential_sigma_translation, "m");
  v.field("sequential_sigma_rotation", o.sequential_sigma_rotation, "rad");
  v.field("fallback_sigma_translation", o.fallback_sigma_translation, "m");
  v.field("fallback_sigma_rotation", o.fallback_sigma_rotation, "rad");
  v.field("loop_sigma_translation", o.loop_sigma_translation, "m");
  v.field("loop_sigma_rotation", o.loop_sigma_rotation, "rad");
  v.field("consistency_translation", o.consistency_translation, "m");
  v.field("consistency_rotation_deg", o.consistency_rotation_deg, "deg");
  v.field("alternative_cost_ratio", o.alternative_cost_ratio, "");
  v.field("alternative_cost_tie", o.alternative_cost_tie, "");
}

template <class V> void fields(V& v, IntegrateOptions& o) {
  v.field("use_odometry", o.use_odometry, "ODOM increments as the prior");
  v.field("local_map_scans", o.local_map_scans, "previous scans whose segments form the local map");
  v.field("min_measure_fraction", o.min_measure_fraction, "");
  v.field("prior_max_translation", o.prior_max_translation, "m: odometry gate");
  v.field("prior_max_rotation_deg", o.prior_max_rotation_deg, "deg");
  v.field("loop_closure", o.loop_closure, "");
  v.section("loops", o.loops);
  v.field("submap", o.submap, "refine on the returns of the last scans");
  v.field("submap_scans", o.submap_scans, "");
  v.field("submap_min_inliers", o.submap_min_inliers, "");
  v.field("submap_max_shift", o.submap_max_shift, "m");
  v.field("submap_odometry_margin", o.submap_odometry_margin, "");
  v.field("submap_guess_margin", o.submap_guess_margin, "");
  v.field("weak_match_margin", o.weak_match_margin, "");
  v.field("recovery", o.recovery, "");
  v.field("recovery_gate_translation", o.recovery_gate_translation, "m");
  v.field("recovery_gate_rotation_deg", o.recovery_gate_rotation_deg, "deg");
  v.field("recovery_rotation_step_deg", o.recovery_rotation_step_deg, "deg");
  v.field("recovery_max_rotation_deg", o.recovery_max_rotation_deg, "deg");
  v.field("recovery_min_inliers", o.recovery_min_inliers, "");
  v.field("odometry_sigma_translation", o.odometry_sigma_translation, "m");
  v.field("odometry_sigma_rotation_deg", o.odometry_sigma_rotation_deg, "deg");
  v.field("search_without_odometry", o.search_without_odometry, "");
  v.section("search", o.search);
  v.field("search_conflict_weight", o.search_conflict_weight, "");
  v.field("search_conflict_scans", o.search_conflict_scans, "");
  v.field("search_free_margin", o.search_free_margin, "m");
  v.field("search_min_inliers", o.search_min_inliers, "");
  v.field("search_motion_weight_rotation", o.search_motion_weight_rotation, "per rad");
  v.field("search_motion_weight_translation", o.search_motion_weight_translation, "per m");
  v.field("search_guess_margin", o.search_guess_margin, "");
  v.field("search_trigger_inliers", o.search_trigger_inliers, "");
  v.field("anchored_min_inliers", o.anchored_min_inliers, "odometry-anchored refinement before a fallback (0: never)");
  v.field("anchored_max_shift", o.anchored_max_shift, "m: the most it may move the odometry");
  v.field("anchored_max_rotation_deg", o.anchored_max_rotation_deg, "deg");
  v.field("anchored_weak", o.anchored_weak, "weigh anchored steps like fallbacks in the pose graph");
  v.field("step_check", o.step_check, "before a fallback: the odometry-anchored refinement if consistent with the odometry");
  v.field("check_weak", o.check_weak, "weigh checked steps like fallbacks in the pose graph");
  v.field("check_min_inliers", o.check_min_inliers, "");
  v.field("check_max_chi2", o.check_max_chi2, "of the correction under the odometry sigmas (3 dof)");
  v.field("check_max_conflict", o.check_max_conflict, "returns in free space, at most");
  v.field("guess_sigma_translation", o.guess_sigma_translation, "m: last motion as a prior of the hypotheses (0: none)");
  v.field("guess_sigma_rotation_deg", o.guess_sigma_rotation_deg, "deg");
  v.field("search_restart_offset", o.search_restart_offset, "m");
  v.field("search_restart_rotation_deg", o.search_restart_rotation_deg, "deg");
  v.field("alternative_margin", o.alternative_margin, "");
  v.field("alternative_min_distance", o.alternative_min_distance, "m");
  v.section("point_map", o.point_map);
  v.section("point_match", o.point_match);
  v.section("matcher", o.matcher);
}

template <class V> void fields(V& v, laser::SegmentExtractionOptions& o) {
  v.field("split_distance", o.split_distance, "m: split-and-merge splits where a point is further from the line");
  v.field("split_distance_per_metre", o.split_distance_per_metre, "m per m of range added to that");
  v.field("break_distance", o.break_distance, "m: a range jump breaks a segment");
  v.field("break_distance_factor", o.break_distance_factor, "times the ray spacing at that range");
  v.field("merge_angle", o.merge_angle, "rad: neighbouring segments this parallel are merged");
  v.field("min_points", o.min_points, "fewer returns make no segment");
  v.field("min_length", o.min_length, "m: shorter segments are dropped");
  v.field("end_outlier_distance", o.end_outlier_distance, "m");
  v.field("corner_snap_distance", o.corner_snap_distance, "m");
}

template <class V> void fields(V& v, VoteGridOptions& o) {
  v.field("resolution", o.resolution, "m: cell size (section 2.3: 5 cm)");
  v.field("free_vote", o.free_vote, "added when a cell is seen free");
  v.field("occupied_vote", o.occupied_vote, "subtracted when a return falls in it");
  v.field("min_vote", o.min_vote, "");
  v.field("max_vote", o.max_vote, "");
  v.field("hit_margin", o.hit_margin, "m");
  v.field("max_hit_margin", o.max_hit_margin, "m");
  v.field("max_surface_gap", o.max_surface_gap, "m");
  v.field("free_threshold", o.free_threshold, "votes at or above: free");
  v.field("occupied_threshold", o.occupied_threshold, "votes at or below: obstacle");
  v.field("neighbour_support", o.neighbour_support, "");
}

template <class V> void fields(V& v, SegmentMergeOptions& o) {
  v.field("max_angle", o.max_angle, "rad");
  v.field("max_distance", o.max_distance, "m");
  v.field("max_gap", o.max_gap, "m");
  v.field("min_support", o.min_support, "");
  v.field("max_rounds", o.max_rounds, "");
}

template <class V> void fields(V& v, VectorizeOptions& o) {
  v.field("min_length", o.min_length, "m");
  v.field("max_line_distance", o.max_line_distance, "m");
  v.field("max_angle_difference", o.max_angle_difference, "rad");
  v.field("min_cells", o.min_cells, "");
  v.field("fill_unknown_gaps", o.fill_unknown_gaps, "");
  v.field("close_obstacle_gaps", o.close_obstacle_gaps, "");
  v.field("fill_seams", o.fill_seams, "");
}

}  // namespace selfloc::config
