#include "robot/config/configuration.h"

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <string_view>
#include <type_traits>

#include "engine/error.h"
#include "robot/config/frontend_fields.h"
#include "robot/config/option_fields.h"
#include "robot/io/atomic_file.h"

namespace selfloc::config {
namespace {

std::size_t lineOf(const YAML::Node& n) { return static_cast<std::size_t>(n.Mark().line + 1); }

// Reads the keys of one YAML map into one options struct; keys it does not know are errors.
class Reader {
 public:
  Reader(const YAML::Node& node, const std::string& name, std::string prefix)
      : node_(node), name_(name), prefix_(std::move(prefix)) {
    if (node_ && !node_.IsNull() && !node_.IsMap())
      throw ParseError(name_, lineOf(node_), (prefix_.empty() ? std::string("the file") : "'" + prefix_ + "'") +
                                                 " must be a map of keys");
  }

  template <class T> void field(const char* key, T& value, const char* /*doc*/) {
    const YAML::Node n = child(key);
    if (!n) return;
    const std::string where = prefix_ + key;
    if (!n.IsScalar()) throw ParseError(name_, lineOf(n), "'" + where + "' must be a single value");
    try {
      value = scalar<T>(n, where);
    } catch (const ParseError&) {
      throw;
    } catch (const std::exception& e) {
      throw ParseError(name_, lineOf(n), "'" + where + "': " + e.what());
    }
  }

  template <class T> void section(const char* key, T& value) {
    const YAML::Node n = child(key);
    if (!n) return;
    Reader sub(n, name_, prefix_ + key + ".");
    fields(sub, value);
    sub.finish();
  }

  void finish() const {
    if (!node_ || !node_.IsMap()) return;
    for (const auto& kv : node_) {
      // A key may itself be a map or a list in YAML (`? a: b`); no knob is named so.
      if (!kv.first.IsScalar())
        throw ParseError(name_, lineOf(kv.first), (prefix_.empty() ? std::string("a top-level key")
                                                                      : "a key under '" + prefix_.substr(0, prefix_.size() - 1) + "'") +
                                                      " that is not a plain name");
      const std::string key = kv.first.Scalar();
      if (!seen_.count(key)) throw ParseError(name_, lineOf(kv.first), "unknown key '" + prefix_ + key + "'");
    }
  }

  // The value under `key`, marked as read; an undefined node when absent (no insertion: const lookup).
  YAML::Node child(const char* key) {
    if (!node_ || !node_.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node& c = node_;  // const: operator[] must not insert
    YAML::Node n = c[key];
    if (n) seen_.insert(key);
    return n;
  }

 private:
  template <class T> T scalar(const YAML::Node& n, const std::string& where) const {
    const std::string text = n.Scalar();
    auto bad = [&](const std::string& what) { return ParseError(name_, lineOf(n), "'" + where + "' " + what + ", got '" + text + "'"); };
    if constexpr (std::is_same_v<T, bool>) {
      bool b;
      if (!YAML::convert<bool>::decode(n, b)) throw bad("must be true or false");
      return b;
    } else if constexpr (std::is_same_v<T, double>) {
      double d;
      const auto r = std::from_chars(text.data(), text.data() + text.size(), d);
      if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(d)) throw bad("must be a finite number");
      return d;
    } else if constexpr (std::is_integral_v<T>) {
      long long v;
      const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
      if (r.ec != std::errc() || r.ptr != text.data() + text.size()) throw bad("must be a whole number");
      const bool fits = std::is_unsigned_v<T>
                            ? v >= 0 && static_cast<unsigned long long>(v) <= std::numeric_limits<T>::max()
                            : v >= static_cast<long long>(std::numeric_limits<T>::min()) &&
                                  v <= static_cast<long long>(std::numeric_limits<T>::max());
      if (!fits) throw bad("is out of range");
      return static_cast<T>(v);
    } else if constexpr (std::is_same_v<T, Method>) {
      return Method::parse(text);
    } else if constexpr (std::is_same_v<T, LocalizerDecision>) {
      if (text == "likelihood") return LocalizerDecision::Likelihood;
      if (text == "eq12") return LocalizerDecision::SegmentVote;
      throw bad("must be likelihood or eq12");
    } else {
      static_assert(sizeof(T) == 0, "no reader for this field type");
    }
  }

  YAML::Node node_;
  const std::string& name_;
  std::string prefix_;
  std::set<std::string> seen_;
};

// The shortest text that reads back as the same double.
std::string exact(double d) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, d);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";  // stays a float for a human reader
  return s;
}

class Writer {
 public:
  explicit Writer(YAML::Emitter& out) : out_(out) {}
  template <class T> void field(const char* key, const T& value, const char* doc) {
    out_ << YAML::Key << key << YAML::Value;
    if constexpr (std::is_same_v<T, bool>) out_ << (value ? "true" : "false");
    else if constexpr (std::is_same_v<T, double>) out_ << exact(value);
    else if constexpr (std::is_integral_v<T>) out_ << std::to_string(value);
    else if constexpr (std::is_same_v<T, Method>) out_ << value.name();
    else if constexpr (std::is_same_v<T, LocalizerDecision>) out_ << (value == LocalizerDecision::Likelihood ? "likelihood" : "eq12");
    if (doc && *doc) out_ << YAML::Comment(doc);
  }
  template <class T> void section(const char* key, T& value) {
    out_ << YAML::Key << key << YAML::Value << YAML::BeginMap;
    fields(*this, value);
    out_ << YAML::EndMap;
  }

 private:
  YAML::Emitter& out_;
};

// The top level of the file, walked by both.
template <class V> void topLevel(V& v, Configuration& c) {
  v.field("threads", c.threads, "worker threads of every engine object (0: all cores); --threads overrides");
  v.field("max_cells", c.max_cells, "the most cells of any grid or index (a memory bound: 4 to 13 bytes a cell)");
  v.section("extraction", c.extraction);
  v.section("matcher", c.matcher);
  v.section("localizer", c.localizer);
  v.section("integrate", c.integrate);
  v.section("vote_grid", c.vote_grid);
  v.section("segment_map", c.segment_map);
  v.section("vectorize", c.vectorize);
  frontEndSections(v, *c.front_ends);
}

}  // namespace

FrontEndsBox::FrontEndsBox() : p_(std::make_unique<FrontEnds>()) {}
FrontEndsBox::FrontEndsBox(const FrontEndsBox& other) : p_(std::make_unique<FrontEnds>(*other.p_)) {}
FrontEndsBox& FrontEndsBox::operator=(const FrontEndsBox& other) {
  *p_ = *other.p_;
  return *this;
}
FrontEndsBox::~FrontEndsBox() = default;

void FrontEnds::validate() const {
  floorcam.analysis.validate();
  floorcam.calibration.validate();
  floorcam.square.validate();
  floorcam.mapping.validate();
  omni.edges.validate();
  omni.localizer.validate();
  planning.obstacles.validate();
  planning.grow.validate();
  planning.visibility.validate();
  planning.grid_planner.validate();
  coop.filter.validate();
}

void writeConfigurationBeside(const std::string& output_path, const Configuration& c) {
  std::string stem = output_path;
  for (const std::string_view ext : {std::string_view(".json"), std::string_view(".yaml")})
    if (stem.size() > ext.size() && stem.compare(stem.size() - ext.size(), ext.size(), ext) == 0) {
      stem.resize(stem.size() - ext.size());
      break;
    }
  writeFileAtomically(stem + ".config.yaml", configurationYaml(c));
}

Configuration defaultConfiguration() {
  Configuration c;
  c.matcher.method = Method::parse("all");
  c.integrate.matcher.method = Method::parse("all");
  return c;
}

Configuration parseConfiguration(const std::string& text, const std::string& name, Configuration base) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ParseError(name, static_cast<std::size_t>(e.mark.line + 1), "not valid YAML: " + e.msg);
  }
  Reader r(root, name, "");
  topLevel(r, base);
  r.finish();
  if (base.threads < 0 || base.threads > 4096) throw ParseError(name, 0, "'threads' must be in [0, 4096]");
  if (base.max_cells < 1 || base.max_cells > (1L << 31))
    throw ParseError(name, 0, "'max_cells' must be in [1, 2^31], got " + std::to_string(base.max_cells));
  try {
    base.extraction.validate();
    base.matcher.validate();
    base.localizer.validate();
    base.integrate.validate();
    base.vote_grid.validate();
    base.segment_map.validate();
    base.vectorize.validate();
    base.front_ends->validate();
  } catch (const InvalidArgument& e) {
    throw ParseError(name, 0, e.what());
  }
  return base;
}

Configuration loadConfiguration(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot read the configuration file " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return parseConfiguration(ss.str(), path);
}

std::string configurationYaml(const Configuration& c) {
  YAML::Emitter out;
  out.SetIndent(2);
  Configuration copy = c;
  Writer w(out);
  out << YAML::BeginMap;
  topLevel(w, copy);
  out << YAML::EndMap;
  return std::string("# selfloc configuration: metres and radians; a key ending in _deg is in degrees.\n") +
         out.c_str() + "\n";
}

}  // namespace selfloc::config
