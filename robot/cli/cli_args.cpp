#include "robot/cli/cli_args.h"

#include <algorithm>
#include <charconv>
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstring>
#include <map>
#include <utility>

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
  // --help anywhere shows the command's help (helpText, from the spec); nothing else is checked then.
  for (int k = first; k < argc; ++k)
    if (std::strcmp(argv[k], "--help") == 0 || std::strcmp(argv[k], "-h") == 0) {
      help_ = true;
      return;
    }
  CLI::App app{spec.summary, "selfloc " + spec.name};
  app.set_help_flag();     // handled above
  app.allow_extras(true);  // unknown options are collected and refused below, by name
  std::vector<std::string> positionals;
  app.add_option("ARGUMENTS", positionals);  // counted below, against spec.positionals
  std::map<std::string, std::string> text;
  std::vector<std::pair<const OptionSpec*, CLI::Option*>> declared;
  for (const OptionSpec& o : spec.options) {
    CLI::Option* opt = o.value_name.empty()
                           ? app.add_flag("--" + o.name)->disable_flag_override()
                           : app.add_option("--" + o.name, text[o.name])->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
    declared.emplace_back(&o, opt);
  }
  try {
    app.parse(argc - first + 1, argv + first - 1);  // CLI11 skips the first word, as it does a program name
  } catch (const CLI::ArgumentMismatch& e) {
    // CLI11 names the option first ("--json: 1 required TEXT missing", "skip-bad-lines was given a
    // disallowed flag override"); say it as the other errors do.
    const std::string what = e.what();
    const std::string name = what.substr(0, what.find_first_of(": "));
    for (const auto& [o, opt] : declared)
      if (name == o->name || name == "--" + o->name)
        throw InvalidArgument(o->value_name.empty() ? "--" + o->name + " takes no value"
                                                    : "--" + o->name + " needs a value " + o->value_name);
    throw InvalidArgument(what + " (see --help)");
  } catch (const CLI::ParseError& e) {
    throw InvalidArgument(std::string(e.what()) + " (see --help)");
  }
  std::vector<std::string> rest = app.remaining();
  rest.erase(std::remove(rest.begin(), rest.end(), "--"), rest.end());  // "--" ends the options, as usual
  for (const std::string& extra : rest)
    if (extra.size() > 1 && extra[0] == '-')
      throw InvalidArgument("unknown option " + extra.substr(0, extra.find('=')) + " for '" + spec.name + "' (see --help)");
  positionals_ = positionals;
  for (const std::string& extra : rest) positionals_.push_back(extra);  // counted with the others
  for (const auto& [o, opt] : declared)
    if (opt->count() > 0) values_[o->name] = o->value_name.empty() ? "1" : text[o->name];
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
