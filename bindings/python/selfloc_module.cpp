// The Python module `selfloc` (pybind11): the engine and the laser front end with numpy arrays in and
// out. It adds no logic of its own: each function calls what the `selfloc` command calls, so a script
// and the command line give the same numbers. The GIL is released around every long computation; the
// engine objects a call makes are its own, so calls from several Python threads are safe.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "engine/cooperative/centralized_filter.h"
#include "engine/cooperative/distributed_filter.h"
#include "engine/error.h"
#include "engine/grid/occupancy_grid.h"
#include "engine/localization/voting_localizer.h"
#include "engine/matching/matcher.h"
#include "engine/vision/moment_image.h"
#include "robot/config/configuration.h"
#include "robot/protocols/integrate_log.h"
#include "robot/protocols/integration_outputs.h"
#include "robot/protocols/relocalize_protocol.h"
#include "sensors/laser/carmen_log.h"
#include "sensors/laser/segment_extraction.h"

namespace py = pybind11;
using namespace selfloc;

namespace {

py::array_t<double> posesArray(const std::vector<Pose2>& poses) {
  py::array_t<double> a({static_cast<py::ssize_t>(poses.size()), py::ssize_t{3}});
  auto m = a.mutable_unchecked<2>();
  for (std::size_t k = 0; k < poses.size(); ++k) {
    m(k, 0) = poses[k].x;
    m(k, 1) = poses[k].y;
    m(k, 2) = poses[k].theta;
  }
  return a;
}

// A scan handed in from Python: a LaserScan, or anything with `ranges` (and optionally angle_min,
// angle_increment) that numpy can read.
laser::LaserScan scanOf(const py::object& o) {
  if (py::isinstance<laser::LaserScan>(o)) return o.cast<laser::LaserScan>();
  laser::LaserScan s;
  const auto r = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(
      py::hasattr(o, "ranges") ? o.attr("ranges") : o);
  if (!r || r.ndim() != 1) throw InvalidArgument("a scan is a LaserScan or a 1-D array of ranges (metres)");
  s.ranges.assign(r.data(), r.data() + r.size());
  laser::setCarmenFan(s, s.ranges.size());
  if (py::hasattr(o, "angle_min")) s.angle_min = o.attr("angle_min").cast<double>();
  if (py::hasattr(o, "angle_increment")) s.angle_increment = o.attr("angle_increment").cast<double>();
  return s;
}

// Keyword arguments onto the configuration, as a YAML text through the one configuration reader, so a
// misspelt option is the same error as in a --config file.
config::Configuration configurationOf(const py::kwargs& kwargs, const char* section) {
  std::string yaml;
  for (const auto& kv : kwargs) {
    const std::string key = py::str(kv.first);
    const std::string value = py::str(py::module_::import("json").attr("dumps")(kv.second));
    if (key == "threads" || key == "config") continue;
    yaml += "  " + key + ": " + value + "\n";
  }
  config::Configuration c = kwargs.contains("config")
                                ? config::loadConfiguration(kwargs["config"].cast<std::string>())
                                : config::defaultConfiguration();
  if (!yaml.empty()) c = config::parseConfiguration(std::string(section) + ":\n" + yaml, "keyword arguments", c);
  if (kwargs.contains("threads")) c.threads = kwargs["threads"].cast<int>();
  if (c.threads < 0) throw InvalidArgument("threads must be >= 0");
  c.matcher.threads = c.localizer.threads = c.integrate.threads = c.threads;
  return c;
}

// An N x 4 array (ax, ay, bx, by) as segments, and back.
std::vector<Segment> segmentsOf(const py::object& o, const char* what) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(o);
  if (!a || a.ndim() != 2 || a.shape(1) != 4)
    throw InvalidArgument(std::string(what) + " must be an N x 4 array of segments (ax, ay, bx, by)");
  std::vector<Segment> out;
  const auto r = a.unchecked<2>();
  for (py::ssize_t k = 0; k < r.shape(0); ++k) {
    const Segment s{Vec2(r(k, 0), r(k, 1)), Vec2(r(k, 2), r(k, 3))};
    if (!s.a.allFinite() || !s.b.allFinite())
      throw InvalidArgument(std::string(what) + ": segment " + std::to_string(k) + " has a non-finite end");
    out.push_back(s);
  }
  return out;
}

py::array_t<double> segmentsArray(const std::vector<Segment>& segments) {
  py::array_t<double> a({static_cast<py::ssize_t>(segments.size()), py::ssize_t{4}});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t k = 0; k < segments.size(); ++k) {
    const Segment& s = segments[k];
    w(k, 0) = s.a.x(), w(k, 1) = s.a.y(), w(k, 2) = s.b.x(), w(k, 3) = s.b.y();
  }
  return a;
}

// A partial map from Python: a scan (segments and free space, extracted as the keyword arguments say)
// or an N x 4 array of segments.
PartialMap partialOf(const py::object& o, const py::kwargs& kwargs) {
  PartialMap partial;
  if (py::isinstance<laser::LaserScan>(o) || py::hasattr(o, "ranges")) {
    partial = laser::extractPartialMap(scanOf(o), configurationOf(kwargs, "extraction").extraction);
  } else {
    if (kwargs.size() > 0) throw InvalidArgument("extraction options apply to a scan, not to segments");
    partial.segments = segmentsOf(o, "partial");
  }
  if (partial.segments.empty()) throw InvalidArgument("partial: the partial map has no segment");
  return partial;
}

py::dict localizationDict(const LocalizationResult& r) {
  py::dict d;
  d["found"] = r.found;
  d["pose"] = py::make_tuple(r.pose.x, r.pose.y, r.pose.theta);
  d["score"] = r.score;
  d["runner_up"] = py::make_tuple(r.runner_up.x, r.runner_up.y, r.runner_up.theta);
  d["runner_up_score"] = r.runner_up_score;
  d["confidence"] = r.confidence;
  d["partial_corners"] = r.partial_corners;
  d["hypotheses"] = r.hypotheses;
  d["maxima"] = r.maxima;
  return d;
}

coop::PoseVec poseVecOf(const py::object& o, const char* what) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(o);
  if (!a || a.size() != 3) throw InvalidArgument(std::string(what) + " must be (x, y, theta)");
  return coop::PoseVec(a.data()[0], a.data()[1], a.data()[2]);
}

coop::Mat3 mat3Of(const py::object& o, const char* what) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(o);
  if (!a || a.ndim() != 2 || a.shape(0) != 3 || a.shape(1) != 3) throw InvalidArgument(std::string(what) + " must be a 3 x 3 array");
  coop::Mat3 m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = a.data()[r * 3 + c];
  return m;
}

py::array_t<double> matrixArray(const Eigen::MatrixXd& m) {
  py::array_t<double> a({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  auto w = a.mutable_unchecked<2>();
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) w(r, c) = m(r, c);
  return a;
}

// Initial poses (N x 3) and covariances (N x 3 x 3) of a fleet.
void fleetOf(const py::object& poses, const py::object& covariances, std::vector<coop::PoseVec>& p,
             std::vector<coop::Mat3>& c) {
  const auto P = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(poses);
  const auto C = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(covariances);
  if (!P || P.ndim() != 2 || P.shape(1) != 3) throw InvalidArgument("poses must be an N x 3 array (x, y, theta)");
  if (!C || C.ndim() != 3 || C.shape(0) != P.shape(0) || C.shape(1) != 3 || C.shape(2) != 3)
    throw InvalidArgument("covariances must be an N x 3 x 3 array, one per pose");
  for (py::ssize_t k = 0; k < P.shape(0); ++k) {
    p.emplace_back(P.data()[3 * k], P.data()[3 * k + 1], P.data()[3 * k + 2]);
    coop::Mat3 m;
    for (int r = 0; r < 3; ++r)
      for (int q = 0; q < 3; ++q) m(r, q) = C.data()[9 * k + 3 * r + q];
    c.push_back(m);
  }
}

// The measurement of a Python call: kind and its arguments, as in engine/cooperative/measurements.h.
coop::Measurement measurementOf(const std::string& kind, const py::kwargs& kw) {
  auto num = [&](const char* k) {
    if (!kw.contains(k)) throw InvalidArgument(kind + " measurement: missing " + k);
    return kw[k].cast<double>();
  };
  auto idx = [&](const char* k) {
    if (!kw.contains(k)) throw InvalidArgument(kind + " measurement: missing " + k);
    return kw[k].cast<int>();
  };
  if (kind == "relative_pose") {
    const coop::PoseVec t = poseVecOf(kw["T_ij"], "T_ij");
    return coop::relativePose(idx("i"), idx("j"), Pose2(t.x(), t.y(), t.z()), mat3Of(kw["covariance"], "covariance"));
  }
  if (kind == "bearing") return coop::bearing(idx("i"), idx("j"), num("bearing"), num("sigma"));
  if (kind == "landmark") {
    if (!kw.contains("landmark")) throw InvalidArgument("landmark measurement: missing landmark");
    const auto l = kw["landmark"].cast<std::vector<double>>();
    if (l.size() != 2) throw InvalidArgument("landmark measurement: landmark must be (x, y)");
    return coop::landmarkRangeBearing(idx("i"), Vec2(l[0], l[1]), num("range"), num("bearing"), num("sigma_range"),
                                      num("sigma_bearing"));
  }
  if (kind == "range") {
    const coop::PoseVec s = kw.contains("sensor") ? poseVecOf(kw["sensor"], "sensor") : coop::PoseVec::Zero();
    return coop::rangeToBody(idx("i"), idx("j"), num("range"), num("sigma"), Pose2(s.x(), s.y(), s.z()), num("direction"),
                             num("body_radius"));
  }
  throw InvalidArgument("unknown measurement kind '" + kind + "' (relative_pose, bearing, landmark, range)");
}

coop::Odometry odometryOf(const py::object& increment, const py::object& covariance) {
  const coop::PoseVec u = poseVecOf(increment, "increment");
  coop::Odometry o;
  o.increment = Pose2(u.x(), u.y(), u.z());
  o.covariance = covariance.is_none() ? coop::Mat3::Zero() : mat3Of(covariance, "covariance");
  return o;
}

}  // namespace

PYBIND11_MODULE(selfloc, m) {
  m.doc() =
      "selfloc: self-localization of mobile robots by map matching (Gini et al.).\n"
      "read_log, segments, match, integrate, localize / Localizer, moment_image, CooperativeFleet /\n"
      "CentralizedFilter; errors are selfloc.Error (ParseError, InvalidArgument, IoError).";

  static py::exception<Error> error(m, "Error");
  static py::exception<ParseError> parse_error(m, "ParseError", error.ptr());
  static py::exception<InvalidArgument> invalid(m, "InvalidArgument", error.ptr());
  static py::exception<IoError> io_error(m, "IoError", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ParseError& e) {
      parse_error(e.what());
    } catch (const InvalidArgument& e) {
      invalid(e.what());
    } catch (const IoError& e) {
      io_error(e.what());
    } catch (const Error& e) {
      error(e.what());
    }
  });

  py::class_<laser::LaserScan>(m, "LaserScan", "One laser scan (ROS LaserScan conventions, metres and radians).")
      .def(py::init([](py::array_t<double, py::array::c_style | py::array::forcecast> ranges) {
             laser::LaserScan s;
             if (ranges.ndim() != 1) throw InvalidArgument("ranges must be a 1-D array");
             s.ranges.assign(ranges.data(), ranges.data() + ranges.size());
             laser::setCarmenFan(s, s.ranges.size());
             return s;
           }),
           py::arg("ranges"), "A scan over the 180-degree CARMEN fan (BENCHMARK.md's beam angles).")
      .def_readwrite("angle_min", &laser::LaserScan::angle_min)
      .def_readwrite("angle_increment", &laser::LaserScan::angle_increment)
      .def_readwrite("range_min", &laser::LaserScan::range_min)
      .def_readwrite("range_max", &laser::LaserScan::range_max)
      .def_readwrite("stamp", &laser::LaserScan::stamp)
      .def_property_readonly("ranges", [](const laser::LaserScan& s) { return py::array_t<double>(s.ranges.size(), s.ranges.data()); })
      .def("points", [](const laser::LaserScan& s) {
        const auto pts = s.validPoints();
        py::array_t<double> a({static_cast<py::ssize_t>(pts.size()), py::ssize_t{2}});
        auto w = a.mutable_unchecked<2>();
        for (std::size_t k = 0; k < pts.size(); ++k) w(k, 0) = pts[k].x(), w(k, 1) = pts[k].y();
        return a;
      }, "The valid returns as an N x 2 array in the robot frame (metres).")
      .def("__len__", &laser::LaserScan::size);

  py::class_<laser::CarmenLog>(m, "Log", "A CARMEN log: its scans, the poses on its lines and its odometry.")
      .def_readonly("path", &laser::CarmenLog::path)
      .def_property_readonly("scans", [](const laser::CarmenLog& l) {
        py::list out;
        for (const auto& s : l.scans) out.append(s.scan);
        return out;
      })
      .def_property_readonly("poses", [](const laser::CarmenLog& l) {
        std::vector<Pose2> p;
        for (const auto& s : l.scans) p.push_back(s.pose);
        return posesArray(p);
      }, "N x 3 (x, y, theta): the pose on each FLASER line (the reference in corrected logs)")
      .def_property_readonly("odometry", [](const laser::CarmenLog& l) {
        std::vector<Pose2> p;
        for (const auto& s : l.scans) p.push_back(s.odom);
        return posesArray(p);
      }, "N x 3: the odometry pose on each FLASER line")
      .def_property_readonly("stamps", [](const laser::CarmenLog& l) {
        std::vector<double> t;
        for (const auto& s : l.scans) t.push_back(s.stamp);
        return py::array_t<double>(t.size(), t.data());
      })
      .def("__len__", [](const laser::CarmenLog& l) { return l.scans.size(); });

  m.def("read_log", [](const std::string& path, bool skip_bad_lines) {
    laser::ReadOptions ro;
    ro.skip_bad_lines = skip_bad_lines;
    py::gil_scoped_release release;
    return laser::readCarmenLog(path, ro);
  }, py::arg("path"), py::arg("skip_bad_lines") = false,
        "Reads a CARMEN log (plain or gzip). A malformed line raises ParseError naming file and line.");

  m.def("segments", [](const py::object& scan, const py::kwargs& kwargs) {
    const config::Configuration c = configurationOf(kwargs, "extraction");
    const PartialMap pm = laser::extractPartialMap(scanOf(scan), c.extraction);
    py::array_t<double> a({static_cast<py::ssize_t>(pm.segments.size()), py::ssize_t{4}});
    auto w = a.mutable_unchecked<2>();
    for (std::size_t k = 0; k < pm.segments.size(); ++k) {
      const Segment& s = pm.segments[k];
      w(k, 0) = s.a.x(), w(k, 1) = s.a.y(), w(k, 2) = s.b.x(), w(k, 3) = s.b.y();
    }
    return a;
  }, py::arg("scan"), "The directed segments of a scan as an N x 4 array (ax, ay, bx, by), robot frame. "
                      "Keyword arguments set the extraction options (see `selfloc config`).");

  m.def("match", [](const py::object& scan_i, const py::object& scan_j, std::optional<std::vector<double>> prior,
                    const py::kwargs& kwargs) {
    const config::Configuration c = configurationOf(kwargs, "matcher");
    const laser::LaserScan si = scanOf(scan_i), sj = scanOf(scan_j);
    std::optional<Prior> p;
    if (prior) {
      if (prior->size() != 3) throw InvalidArgument("prior must be (x, y, theta)");
      p = Prior{Pose2((*prior)[0], (*prior)[1], (*prior)[2])};
    }
    MatchResult r;
    {
      py::gil_scoped_release release;
      const Matcher matcher(c.matcher);
      r = matcher.match(laser::extractPartialMap(si, c.extraction), laser::extractPartialMap(sj, c.extraction), p);
    }
    py::dict d;
    d["pose"] = py::make_tuple(r.T_1_2.x, r.T_1_2.y, r.T_1_2.theta);
    d["measure"] = r.measure;
    d["measure_fraction"] = r.measure_fraction;
    d["found"] = r.found;
    d["candidates"] = r.candidates_evaluated;
    return d;
  }, py::arg("scan_i"), py::arg("scan_j"), py::arg("prior") = py::none(),
        "Integrates scan j's partial map onto scan i's (paper section 4): a dict with pose (x, y, theta) = "
        "T_ij (scan j in scan i's frame), measure (metres matched), found and candidates (evaluated). "
        "Keyword arguments set matcher options (method='all', threads=0, ...).");

  m.def("integrate", [](const std::string& path, const py::kwargs& kwargs) {
    const config::Configuration c = configurationOf(kwargs, "integrate");
    laser::CarmenLog log;
    IntegrationResult r;
    IntegrationReport report;
    OccupancyGrid grid;
    {
      py::gil_scoped_release release;
      log = laser::readCarmenLog(path);
      r = integrateLog(log, c.integrate, {}, c.extraction);
      report = reportOf(log, r, c.integrate.use_odometry && r.odometry_intervals > 0, true);
      report.loop_closure = c.integrate.loop_closure;
      grid = occupancyOf(buildVoteGrid(r.maps, r.poses, c.vote_grid));
    }
    py::array_t<std::int8_t> g({static_cast<py::ssize_t>(grid.height), static_cast<py::ssize_t>(grid.width)});
    auto w = g.mutable_unchecked<2>();
    for (long y = 0; y < grid.height; ++y)
      for (long x = 0; x < grid.width; ++x) {
        const CellState s = grid.at(x, y);
        w(y, x) = s == CellState::Free ? 0 : s == CellState::Obstacle ? 100 : -1;
      }
    py::dict d;
    d["trajectory"] = posesArray(r.poses);
    d["grid"] = g;
    d["grid_origin"] = py::make_tuple(grid.origin.x(), grid.origin.y());
    d["grid_resolution"] = grid.resolution;
    d["report"] = py::module_::import("json").attr("loads")(reportJson(report));
    return d;
  }, py::arg("path"),
        "Integrates a whole log (protocol P3): a dict with trajectory (N x 3), grid (the vote grid as a 2-D "
        "int8 array, row 0 = lowest y: 0 free, 100 obstacle, -1 unknown, as ROS OccupancyGrid), "
        "grid_origin, grid_resolution and report (report.json's keys). Keyword arguments set integrate "
        "options (use_odometry=False, loop_closure=False, threads=0, config='FILE').");

  m.def("moment_image", [](py::array image, int window, int grid_step, int threads) {
    // No forcecast: a float image would be truncated to 8 bits without a word.
    const auto a = py::array_t<std::uint8_t, py::array::c_style>::ensure(image);
    if (!a || (a.ndim() != 2 && a.ndim() != 3))
      throw InvalidArgument("moment image: the image must be an H x W or H x W x C array of 8-bit values");
    const int channels = a.ndim() == 3 ? static_cast<int>(a.shape(2)) : 1;
    const ImageView8 view{a.data(), static_cast<int>(a.shape(1)), static_cast<int>(a.shape(0)), channels,
                          static_cast<std::ptrdiff_t>(a.shape(1) * channels)};
    MomentImage out;
    {
      py::gil_scoped_release release;
      MomentKernel kernel({window, grid_step, threads});
      if (grid_step == 1) kernel.dense(view, out);
      else kernel.sparse(view, out);
    }
    std::vector<py::ssize_t> shape(a.shape(), a.shape() + a.ndim());
    py::array_t<float> mean(shape), m4(shape);
    std::memcpy(mean.mutable_data(), out.mean.data(), out.mean.size() * sizeof(float));
    std::memcpy(m4.mutable_data(), out.moment4.data(), out.moment4.size() * sizeof(float));
    return py::make_tuple(mean, m4);
  }, py::arg("image"), py::arg("window") = 7, py::arg("grid_step") = 1, py::arg("threads") = 0,
        "The moment image of eq. 9 (paper section 2.2): for an H x W (x C) uint8 array, the window mean and "
        "4th central moment of every pixel and channel, as two float32 arrays of the same shape. grid_step "
        "> 1: the sparse kernel (exact on every grid_step-th row and column, bilinear in between). Windows "
        "are clipped at the border.");

  py::class_<VotingLocalizer>(m, "Localizer",
                              "A complete map ready for prior-free localization by hypothesis voting (paper "
                              "section 2.4). Building it (corners, grids) is the long part; localize() reuses it.")
      .def(py::init([](const py::object& map_segments, const py::kwargs& kwargs) {
             const config::Configuration c = configurationOf(kwargs, "localizer");
             std::vector<Segment> map = segmentsOf(map_segments, "map_segments");
             if (map.empty()) throw InvalidArgument("map_segments: the map has no segment");
             py::gil_scoped_release release;
             return std::make_unique<VotingLocalizer>(std::move(map), c.localizer);
           }),
           py::arg("map_segments"),
           "map_segments: N x 4 (ax, ay, bx, by), world frame. Keyword arguments set localizer options "
           "(threads=0, decide='likelihood', ...).")
      .def("localize", [](const VotingLocalizer& loc, const py::object& partial_segments, const py::kwargs& kwargs) {
             const PartialMap partial = partialOf(partial_segments, kwargs);
             LocalizationResult r;
             {
               py::gil_scoped_release release;
               r = loc.localize(partial);
             }
             return localizationDict(r);
           }, py::arg("partial"),
           "Where is the partial map in the map: `partial` is a scan (its segments and free space, extracted "
           "with the keyword arguments' extraction options) or an N x 4 array of segments in the robot frame. "
           "A dict with found, pose "
           "(x, y, theta) = the robot in the map frame, score, runner_up, runner_up_score, confidence, "
           "partial_corners, hypotheses, maxima.")
      .def_property_readonly("map_segments", [](const VotingLocalizer& l) { return segmentsArray(l.mapSegments()); },
                             "the map's segments as the localizer merged them (N x 4)")
      .def_property_readonly("threads", &VotingLocalizer::threads);

  m.def("localize", [](const py::object& map_segments, const py::object& partial_segments, const py::kwargs& kwargs) {
    const config::Configuration c = configurationOf(kwargs, "localizer");
    std::vector<Segment> map = segmentsOf(map_segments, "map_segments");
    if (map.empty()) throw InvalidArgument("map_segments: the map has no segment");
    const PartialMap partial = partialOf(partial_segments, {});
    LocalizationResult r;
    {
      py::gil_scoped_release release;
      r = VotingLocalizer(std::move(map), c.localizer).localize(partial);
    }
    return localizationDict(r);
  }, py::arg("map_segments"), py::arg("partial"),
        "Localizes a partial map (a scan, or N x 4 segments in the robot frame) in a complete map with no "
        "prior (paper section 2.4): Localizer(map, **options).localize(partial) in one call; the same dict.");

  m.def("complete_map", [](const laser::CarmenLog& log, const py::kwargs& kwargs) {
    const config::Configuration c = configurationOf(kwargs, "extraction");
    CompleteMap map;
    {
      py::gil_scoped_release release;
      map = buildCompleteMap(log, c.extraction);
    }
    return segmentsArray(map.segments);
  }, py::arg("log"),
        "Protocol P2's complete map of a log: the even scans' segments at their reference poses, merged "
        "where they overlap, as an N x 4 array (what `selfloc relocalize` localizes in).");

  using coop::CentralizedFilter;
  using coop::DistributedFleet;
  py::class_<DistributedFleet>(m, "CooperativeFleet",
                               "Cooperative localization of n robots in the distributed form (paper section 5, "
                               "eqs. 22-25): each robot keeps its pose, covariance and its cross-correlations; "
                               "all robots in this process, messages passed by value.")
      .def(py::init([](const py::object& poses, const py::object& covariances, int threads) {
             std::vector<coop::PoseVec> p;
             std::vector<coop::Mat3> c;
             fleetOf(poses, covariances, p, c);
             coop::DistributedFilterOptions o;
             o.threads = threads;
             return std::make_unique<DistributedFleet>(p, c, o);
           }),
           py::arg("poses"), py::arg("covariances"), py::arg("threads") = 1,
           "poses: N x 3 (x, y, theta), covariances: N x 3 x 3, independent initial estimates.")
      .def_property_readonly("robots", &DistributedFleet::robots)
      .def("predict", [](DistributedFleet& f, int robot, const py::object& increment, const py::object& covariance) {
             f.predict(robot, odometryOf(increment, covariance));
           }, py::arg("robot"), py::arg("increment"), py::arg("covariance") = py::none(),
           "Robot k moves by the odometry increment (dx, dy, dtheta) in its own frame, with covariance Q (3 x 3).")
      .def("update", [](DistributedFleet& f, const std::string& kind, const py::kwargs& kw) {
             const coop::Measurement meas = measurementOf(kind, kw);
             py::gil_scoped_release release;
             f.update(meas);
           }, py::arg("kind"),
           "One measurement: update('relative_pose', i=, j=, T_ij=(x, y, theta), covariance=3x3), "
           "update('bearing', i=, j=, bearing=, sigma=), update('landmark', i=, landmark=(x, y), range=, "
           "bearing=, sigma_range=, sigma_bearing=), update('range', i=, j=, range=, sigma=, direction=, "
           "body_radius=, sensor=(x, y, theta)).")
      .def_property_readonly("poses", [](const DistributedFleet& f) {
             Eigen::MatrixXd p(f.robots(), 3);
             for (int k = 0; k < f.robots(); ++k) p.row(k) = f.robot(k).pose().transpose();
             return matrixArray(p);
           }, "N x 3 poses")
      .def("covariance", [](const DistributedFleet& f) { return matrixArray(f.jointCovariance()); },
           "The 3N x 3N joint covariance assembled from the robots' rows (O(n^2)).");

  py::class_<CentralizedFilter>(m, "CentralizedFilter",
                                "The centralized reference of cooperative localization (eq. 21): the joint "
                                "state and its 3N x 3N covariance in one place.")
      .def(py::init([](const py::object& poses, const py::object& covariances) {
             std::vector<coop::PoseVec> p;
             std::vector<coop::Mat3> c;
             fleetOf(poses, covariances, p, c);
             return std::make_unique<CentralizedFilter>(p, c);
           }),
           py::arg("poses"), py::arg("covariances"))
      .def_property_readonly("robots", &CentralizedFilter::robots)
      .def("predict", [](CentralizedFilter& f, int robot, const py::object& increment, const py::object& covariance) {
             f.predict(robot, odometryOf(increment, covariance));
           }, py::arg("robot"), py::arg("increment"), py::arg("covariance") = py::none())
      .def("update", [](CentralizedFilter& f, const std::string& kind, const py::kwargs& kw) {
             const coop::Measurement meas = measurementOf(kind, kw);
             py::gil_scoped_release release;
             f.update(meas);
           }, py::arg("kind"), "The same measurements as CooperativeFleet.update.")
      .def_property_readonly("poses", [](const CentralizedFilter& f) {
             Eigen::MatrixXd p(f.robots(), 3);
             for (int k = 0; k < f.robots(); ++k) p.row(k) = f.pose(k).transpose();
             return matrixArray(p);
           })
      .def("covariance", [](const CentralizedFilter& f) { return matrixArray(f.covariance()); });
}
