#pragma once
// A small command-line parser: `mvp <command> [--name value | --flag]...`, with the options of
// each command declared up front so that an unknown or malformed option is a clear error.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mvp::tools {

struct OptionSpec {
  std::string name;   // without the leading "--"
  std::string value;  // placeholder shown in help ("DIR", "N"); empty for a flag
  std::string help;
};

class Args {
 public:
  // Parses argv[first..argc) against `specs`; throws mvp::Error for an unknown option, a
  // missing value or a stray positional argument. `--help` is always accepted.
  Args(int argc, char** argv, int first, const std::vector<OptionSpec>& specs);

  bool help() const { return help_; }
  bool flag(const std::string& name) const;
  std::optional<std::string> get(const std::string& name) const;
  std::string get_or(const std::string& name, const std::string& fallback) const;
  std::string required(const std::string& name) const;
  // Integer and number values, validated ("--seed: 'x' is not an integer").
  long long integer_or(const std::string& name, long long fallback, long long min,
                       long long max) const;
  std::uint64_t uint64_or(const std::string& name, std::uint64_t fallback) const;
  double number_or(const std::string& name, double fallback) const;

 private:
  std::map<std::string, std::string> values_;
  std::map<std::string, bool> flags_;
  bool help_ = false;
};

std::string usage(const std::string& command, const std::string& summary,
                  const std::vector<OptionSpec>& specs);

// --mask-border PX (generate, demo, eval-depth): StrategyOptions::mask_border_px, 0..64.
OptionSpec mask_border_spec();
std::optional<int> mask_border_option(const Args& args);

// The non-empty items of a comma-separated list ("a,,b" -> {"a", "b"}).
std::vector<std::string> split_list(const std::string& list);

}  // namespace mvp::tools
