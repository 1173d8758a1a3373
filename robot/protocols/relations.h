#pragma once
// Protocol P3b of ../shared/BENCHMARK.md: a trajectory scored against the manually verified relations of
// the Freiburg SLAM benchmark (Kuemmerle et al., "On measuring the accuracy of SLAM algorithms", 2009).
// A relation (t1, t2, D) is the pose of the robot at t2 in the frame of its pose at t1. With P1, P2 the
// trajectory's poses at t1 and t2 and Delta = P1^-1 * P2, a relation's errors are
//   translational |t(Delta) - t(D)|          (the benchmark's own evaluator),
//   translational |t(Delta * D^-1)|          (Cartographer's evaluator: adds the rotation error times
//                                             the relation's length),
//   rotational    |wrap(theta(Delta) - theta(D))|.
// Poses are found by exact stamp (raw ipc timestamps, within 20 us): a relation whose scans the
// trajectory lacks is counted and skipped, never bridged by odometry or interpolation (the raw odometry
// alone is about as far off as the errors measured). File formats: ../shared/datasets/relations/README.md.
#include <cstddef>
#include <string>
#include <vector>

#include "engine/geometry/pose2.h"
#include "robot/io/trajectory.h"

namespace selfloc {

// ---- Files -----------------------------------------------------------------------------------------

struct Relation {
  double t1 = 0.0, t2 = 0.0;  // raw ipc timestamps (s)
  Pose2 D;                    // pose at t2 in the frame of the pose at t1 (m, rad)
  std::size_t line = 0;       // 1-based line in its file
};

// Reads a `.relations` file: one relation a line, `t1 t2 x y z roll pitch yaw` (m, rad), blanks or tabs
// between fields; blank lines and lines starting with '#' are skipped. ParseError "FILE:LINE: ..." for a
// field count other than 8, a field that is not a finite number, a relation that is not planar (|z|,
// |roll| or |pitch| above 1e-6) or t1 == t2; a file without a relation is a ParseError with line 0. A
// file that cannot be opened is an IoError.
std::vector<Relation> readRelations(const std::string& path);

struct ScanMapRow {
  std::size_t index = 0;           // the FLASER line of the corrected log, counted from 0
  double corrected_stamp = 0.0;    // that line's stamp as the corrected log prints it
  double raw_stamp = 0.0;          // the raw ipc timestamp of the same scan
  std::size_t raw_scan_index = 0;  // its position among the raw log's scans
  std::size_t line = 0;
};

// Reads a `.scanmap` file: `index corrected_log_timestamp raw_ipc_timestamp raw_scan_index` a line,
// '#' comments and blank lines skipped. ParseError "FILE:LINE: ..." for a field count other than 4, a
// field that is not a number (the two indices whole and >= 0), an index that is not the row's position
// (0, 1, 2, ...), or a raw stamp that appears twice; no row at all is a ParseError with line 0.
std::vector<ScanMapRow> readScanMap(const std::string& path);

// ---- One relation ----------------------------------------------------------------------------------

struct RelationError {
  double trans_m = 0.0;               // |t(Delta) - t(D)|
  double trans_cartographer_m = 0.0;  // |t(Delta * D^-1)|
  double rot_rad = 0.0;               // |wrap(theta(Delta) - theta(D))|, in [0, pi]
};

// The errors of relation D given the trajectory's poses p1 (at t1) and p2 (at t2).
RelationError relationError(const Pose2& p1, const Pose2& p2, const Pose2& D);

// ---- A whole trajectory ----------------------------------------------------------------------------

struct RelationOptions {
  // A relation stamp matches a trajectory pose within this (s). Relations and raw logs print stamps
  // to 1-10 us; intel's scans come in bursts under 1 ms apart, so a looser rule would pair a relation
  // with the wrong scan (../shared/datasets/relations/README.md).
  double stamp_tolerance_s = 20e-6;
  void validate() const;  // InvalidArgument unless 0 <= stamp_tolerance_s < 1e-3 (and finite)
};

struct Moments {
  double mean = 0.0;  // NaN when n == 0
  double std = 0.0;   // sample standard deviation (n - 1); NaN when n < 2
};

// Mean and sample standard deviation of `values`.
Moments momentsOf(const std::vector<double>& values);

struct RelationResult {
  std::size_t relation = 0;  // index into the relations given
  RelationError error;
};

struct RelationReport {
  std::size_t relations = 0;  // in the file
  std::size_t used = 0;       // both stamps matched
  std::size_t skipped = 0;    // relations - used
  std::size_t missing_stamps = 0;  // distinct relation stamps without a trajectory pose
  Moments trans_m, trans_cartographer_m, rot_deg;
  // The papers also give the statistics of the squared errors (m^2, deg^2).
  Moments trans_sq_m2, trans_cartographer_sq_m2, rot_sq_deg2;
  double trans_max_m = 0.0, rot_max_deg = 0.0;  // NaN when used == 0
  std::vector<RelationResult> per_relation;     // the used relations, in file order
};

// Scores `trajectory` (stamps in the relations' clock, strictly increasing as readTum guarantees)
// against `relations`. A stamp matches the pose of nearest stamp if it is within the tolerance.
// Throws InvalidArgument for bad options or a trajectory whose stamps are not strictly increasing.
RelationReport evaluateRelations(const Trajectory& trajectory, const std::vector<Relation>& relations,
                                 const RelationOptions& options = {});

// ---- Corrected logs onto the raw clock -------------------------------------------------------------

struct RawClockTrajectory {
  Trajectory trajectory;       // raw ipc stamps, sorted by stamp
  std::size_t unmapped = 0;    // poses of the input without a row of the scan map
  bool by_index = false;       // the stamps were read as scan indices (see below)
};

// Puts a trajectory of a corrected log on the raw clock: the k-th FLASER line's pose gets row k's raw
// stamp. Which pose is the k-th follows selfloc's stamp rule (scanStamps, robot/io/trajectory.h): when
// the scan map's corrected stamps are strictly increasing, a pose is row k's when its stamp is within
// `tolerance_s` of row k's corrected stamp; otherwise (csail prints 1.13486e+09 for every line) the
// trajectory's stamps are the scan indices and a pose of stamp k (a whole number) is row k's. Poses
// that fit no row are counted in `unmapped` and left out. Throws InvalidArgument when the scan map is
// empty or two poses fall on one row.
RawClockTrajectory toRawClock(const Trajectory& trajectory, const std::vector<ScanMapRow>& scan_map,
                              double tolerance_s = 20e-6);

}  // namespace selfloc
