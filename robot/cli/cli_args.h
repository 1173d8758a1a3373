#pragma once
// Command-line arguments of the `selfloc` subcommands, parsed with CLI11: positionals and --name value /
// --flag options, each declared with its help text so that --help and error messages come from one place.
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace selfloc::cli {

struct OptionSpec {
  std::string name;        // without the leading dashes
  std::string value_name;  // empty for a flag
  std::string help;
  std::string default_value;
};

struct CommandSpec {
  std::string name;
  std::string usage;        // e.g. "LOG I J"
  std::string summary;
  std::vector<std::string> positionals;  // names, for the count check
  std::vector<OptionSpec> options;
  std::string details;      // extra text for --help
};

class Args {
 public:
  // Parses argv[first..]; throws InvalidArgument on unknown options, missing values or a wrong number
  // of positionals. help() is true when --help/-h was given (nothing else is checked then).
  Args(const CommandSpec& spec, int argc, char** argv, int first);
  bool help() const { return help_; }
  const std::string& positional(std::size_t k) const { return positionals_.at(k); }
  bool flag(const std::string& name) const;
  std::string get(const std::string& name) const;  // the value or the spec's default
  std::optional<std::string> maybe(const std::string& name) const;
  double getDouble(const std::string& name) const;
  long getInt(const std::string& name) const;

 private:
  const CommandSpec& spec_;
  std::vector<std::string> positionals_;
  std::map<std::string, std::string> values_;
  bool help_ = false;
};

std::string helpText(const CommandSpec& spec);
// Splits "a,b,,c" at `sep` into its non-empty parts ("a", "b", "c").
std::vector<std::string> splitList(const std::string& text, char sep);
// Parses a whole number / a finite number, naming `what` in the error.
long parseInt(const std::string& text, const std::string& what);
double parseDouble(const std::string& text, const std::string& what);

}  // namespace selfloc::cli
