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

#include "engine/error.h"
#include "engine/grid/occupancy_grid.h"
#include "engine/matching/matcher.h"
#include "robot/config/configuration.h"
#include "robot/protocols/integrate_log.h"
#include "robot/protocols/integration_outputs.h"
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

}  // namespace

PYBIND11_MODULE(selfloc, m) {
  m.doc() =
      "selfloc: self-localization of mobile robots by map matching (Gini et al.).\n"
      "read_log, segments, match, integrate; errors are selfloc.Error (ParseError, InvalidArgument, IoError).";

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
}
