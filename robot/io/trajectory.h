#pragma once
// Trajectories (stamped SE(2) poses), their TUM files, and their evaluation against a reference:
// protocol P3 of ../shared/BENCHMARK.md (ATE after the best rigid SE(2) alignment, RPE at 1 m spacing).
#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "engine/geometry/pose2.h"
#include "sensors/laser/carmen_log.h"

namespace selfloc {

struct StampedPose {
  double stamp = 0.0;  // seconds (or the scan index, see scanStamp)
  Pose2 pose;
};
using Trajectory = std::vector<StampedPose>;

// ---- TUM files ------------------------------------------------------------------------------------
// One pose a line: `t x y z qx qy qz qw`, z = 0 and (qx, qy, qz, qw) = (0, 0, sin(theta/2), cos(theta/2));
// t with 9 decimals, the rest with 6. A first comment line names the fields.
// Throws InvalidArgument (before writing anything) for what readTum would reject: an empty trajectory,
// a non-finite value, stamps that are not strictly increasing.
std::string formatTum(const Trajectory& trajectory);
// formatTum written via writeFileAtomically (PATH.tmp renamed over PATH); IoError when it cannot be.
void writeTum(const Trajectory& trajectory, const std::string& path);

// Reads a TUM trajectory. Lines starting with '#' (after blanks) and blank lines are skipped; fields are
// separated by blanks or tabs; z is read and ignored. theta = 2 atan2(qz, qw).
// ParseError "FILE:LINE: ..." for: a field count other than 8, a field that is not a number, NaN or
// infinity, a quaternion whose norm is off 1 by more than 1e-3, a quaternion that is not a pure yaw
// (|qx| or |qy| > 1e-3), a stamp not after the previous pose's. A file without any pose is a
// ParseError with line 0. A file that cannot be opened (missing, a directory) is an IoError.
Trajectory readTum(const std::string& path);

// ---- Alignment and errors -------------------------------------------------------------------------

// The rigid SE(2) transform T (rotation and translation, no scale) minimizing
// sum_k |T.apply(estimate[k]) - reference[k]|^2, in closed form (Horn / Umeyama in 2-D): the rotation
// is atan2(sum e'_k x r'_k, sum e'_k . r'_k) over the centred points, the translation maps the
// estimate's centroid onto the reference's. With a single point (or all points equal) the rotation is 0.
// Throws InvalidArgument for empty or different-length inputs.
Pose2 alignSE2(const std::vector<Vec2>& estimate, const std::vector<Vec2>& reference);

// ATE (P3): RMSE of |T.apply(estimate[k]) - reference[k]| with T = alignSE2(estimate, reference).
// `alignment`, when given, receives T. Same preconditions as alignSE2.
double ate(const std::vector<Vec2>& estimate, const std::vector<Vec2>& reference, Pose2* alignment = nullptr);

struct RelativeErrors {
  double trans_m = 0.0;    // mean |E.t| (metres); NaN when pairs == 0
  double rot_deg = 0.0;    // mean |E.theta| (degrees); NaN when pairs == 0
  std::size_t pairs = 0;
};

// RPE (P3): for each k, l = the first later index whose reference position is at least `spacing`
// from reference[k]'s (k without such an l is skipped); E = (ref_k^-1 ref_l)^-1 (est_k^-1 est_l).
// Invariant to a rigid motion of either trajectory, so no alignment is needed. Throws InvalidArgument
// for different lengths or spacing <= 0 (or not finite).
RelativeErrors rpe(const std::vector<Pose2>& estimate, const std::vector<Pose2>& reference, double spacing = 1.0);

struct AlignedErrors {
  double ate_rmse_m = 0.0;
  double rpe_trans_m = 0.0;  // NaN when rpe_pairs == 0 (the reference never moves `spacing`)
  double rpe_rot_deg = 0.0;  // NaN when rpe_pairs == 0
  std::size_t poses = 0;     // estimate poses associated with a reference pose (and evaluated)
  std::size_t rpe_pairs = 0;
  Pose2 alignment;           // T of the ATE: maps the estimate's frame into the reference's
};

// Stamp tolerance of the association of evaluateTrajectory (seconds).
inline constexpr double kStampTolerance = 1e-3;

// Evaluates `estimate` against `reference` (P3). Poses are associated by stamp: each estimate pose
// with the reference pose of the nearest stamp, if within kStampTolerance (an exact match included).
// The estimate may cover a subset of the reference (or have extra poses): unassociated poses are left
// out, and `poses` says how many were associated. A reference pose is used at most once (when two
// estimate poses fall on it, the nearer in stamp is kept). The associated pairs are evaluated in
// reference order. Throws InvalidArgument when fewer than 2 poses are associated, when the reference
// stamps are not strictly increasing, or for a bad rpe_spacing.
AlignedErrors evaluateTrajectory(const Trajectory& estimate, const Trajectory& reference, double rpe_spacing = 1.0);

// Adds the P3 error keys to a report's JSON object: poses, ate_rmse_m, rpe_trans_m, rpe_rot_deg,
// rpe_pairs (NaN errors become null).
void writeErrorFields(nlohmann::ordered_json& j, const AlignedErrors& e);

// ---- Reference trajectories of logs ----------------------------------------------------------------

// The stamp rule of selfloc's trajectories of a log (the reference here, `selfloc integrate`'s TUM):
// scan i's stamp is its LogScan::stamp (ipc timestamp) when the log's FLASER stamps are all finite and
// strictly increasing; otherwise (some logs have 0 stamps, or repeats) it is the scan index i, for every
// scan of that log. scanStamps computes the rule once for the whole log (O(n)); scanStamp(log, i) is
// scanStamps(log)[i] but checks the whole log on each call, so prefer scanStamps in a loop.
std::vector<double> scanStamps(const laser::CarmenLog& log);
double scanStamp(const laser::CarmenLog& log, std::size_t i);  // throws InvalidArgument if i is out of range

// The FLASER reference poses (LogScan::pose) of a log, stamped by the rule above.
Trajectory referenceTrajectory(const laser::CarmenLog& log);

}  // namespace selfloc
