#include "robot/cli/cli_args.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "engine/error.h"

namespace selfloc::cli {

std::vector<std::string> splitList(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find(sep, start), text.size());
    if (end > start) out.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

long parseInt(const std::string& text, const std::string& what) {
  long v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size())
    throw InvalidArgument(what + ": '" + text + "' is not a whole number");
  return v;
}

double parseDouble(const std::string& text, const std::string& what) {
  double v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(v))
    throw InvalidArgument(what + ": '" + text + "' is not a finite number");
  return v;
}

Args::Args(const CommandSpec& spec, int argc, char** argv, int first) : spec_(spec) {
  for (int k = first; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--help" || a == "-h") {
      help_ = true;
      return;
    }
    if (a.size() > 2 && a.rfind("--", 0) == 0) {
      std::string name = a.substr(2), value;
      const auto eq = name.find('=');
      bool has_value = false;
      if (eq != std::string::npos) value = name.substr(eq + 1), name = name.substr(0, eq), has_value = true;
      const OptionSpec* o = nullptr;
      for (const auto& s : spec.options)
        if (s.name == name) o = &s;
      if (!o) throw InvalidArgument("unknown option --" + name + " for '" + spec.name + "' (see --help)");
      if (o->value_name.empty()) {
        if (has_value) throw InvalidArgument("--" + name + " takes no value");
        values_[name] = "1";
      } else {
        if (!has_value) {
          if (k + 1 >= argc) throw InvalidArgument("--" + name + " needs a value " + o->value_name);
          value = argv[++k];
        }
        values_[name] = value;
      }
    } else {
      positionals_.push_back(a);
    }
  }
  if (positionals_.size() != spec.positionals.size())
    throw InvalidArgument("'" + spec.name + "' takes " + std::to_string(spec.positionals.size()) +
                          " argument(s) (" + spec.usage + "), got " +
                          std::to_string(positionals_.size()) + " (see --help)");
}

bool Args::flag(const std::string& name) const { return values_.count(name) > 0; }

std::optional<std::string> Args::maybe(const std::string& name) const {
  const auto it = values_.find(name);
  if (it != values_.end()) return it->second;
  for (const auto& s : spec_.options)
    if (s.name == name && !s.default_value.empty()) return s.default_value;
  return std::nullopt;
}

std::string Args::get(const std::string& name) const { return maybe(name).value_or(""); }

double Args::getDouble(const std::string& name) const { return parseDouble(get(name), "--" + name); }
long Args::getInt(const std::string& name) const { return parseInt(get(name), "--" + name); }

std::string helpText(const CommandSpec& spec) {
  std::string t = "usage: selfloc " + spec.name + " " + spec.usage + " [options]\n\n" + spec.summary + "\n";
  if (!spec.details.empty()) t += "\n" + spec.details + "\n";
  t += "\noptions:\n";
  for (const auto& o : spec.options) {
    std::string left = "  --" + o.name + (o.value_name.empty() ? "" : " " + o.value_name);
    if (left.size() < 26) left.resize(26, ' ');
    else left += "\n" + std::string(26, ' ');
    t += left + o.help + (o.default_value.empty() ? "" : " (default: " + o.default_value + ")") + "\n";
  }
  t += "  --help                  show this help\n";
  return t;
}

}  // namespace selfloc::cli
