#include "cli/args.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "mvp/core/error.hpp"

namespace mvp::tools {

Args::Args(int argc, char** argv, int first, const std::vector<OptionSpec>& specs) {
  for (int i = first; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      help_ = true;
      continue;
    }
    if (a.rfind("--", 0) != 0)
      detail::fail("unexpected argument '", a, "' (options start with --)");
    std::string name = a.substr(2), value;
    bool inline_value = false;
    if (const auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      inline_value = true;
    }
    const OptionSpec* spec = nullptr;
    for (const OptionSpec& s : specs)
      if (s.name == name) spec = &s;
    if (!spec) detail::fail("unknown option --", name, " (see --help)");
    if (spec->value.empty()) {
      if (inline_value) detail::fail("--", name, " takes no value");
      flags_[name] = true;
      continue;
    }
    if (!inline_value) {
      if (i + 1 >= argc) detail::fail("--", name, " needs a value (", spec->value, ")");
      value = argv[++i];
    }
    if (values_.count(name)) detail::fail("--", name, " given twice");
    values_[name] = value;
  }
}

bool Args::flag(const std::string& name) const {
  return flags_.count(name) > 0;
}

std::optional<std::string> Args::get(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

std::string Args::get_or(const std::string& name, const std::string& fallback) const {
  return get(name).value_or(fallback);
}

std::string Args::required(const std::string& name) const {
  const auto v = get(name);
  if (!v) detail::fail("--", name, " is required (see --help)");
  return *v;
}

long long Args::integer_or(const std::string& name, long long fallback, long long min,
                           long long max) const {
  const auto v = get(name);
  if (!v) return fallback;
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(v->c_str(), &end, 10);
  if (v->empty() || *end != '\0' || errno == ERANGE)
    detail::fail("--", name, ": '", *v, "' is not an integer");
  if (x < min || x > max) detail::fail("--", name, ": ", x, " outside [", min, ", ", max, "]");
  return x;
}

std::uint64_t Args::uint64_or(const std::string& name, std::uint64_t fallback) const {
  const auto v = get(name);
  if (!v) return fallback;
  char* end = nullptr;
  errno = 0;
  const unsigned long long x = std::strtoull(v->c_str(), &end, 10);
  if (v->empty() || (*v)[0] == '-' || *end != '\0' || errno == ERANGE)
    detail::fail("--", name, ": '", *v, "' is not a non-negative 64-bit integer");
  return x;
}

double Args::number_or(const std::string& name, double fallback) const {
  const auto v = get(name);
  if (!v) return fallback;
  char* end = nullptr;
  const double x = std::strtod(v->c_str(), &end);
  if (v->empty() || *end != '\0' || std::isnan(x))
    detail::fail("--", name, ": '", *v, "' is not a number");
  return x;
}

std::string usage(const std::string& command, const std::string& summary,
                  const std::vector<OptionSpec>& specs) {
  std::ostringstream os;
  os << "usage: mvp " << command << " [options]\n\n" << summary << "\n\noptions:\n";
  for (const OptionSpec& s : specs) {
    std::string left = "  --" + s.name + (s.value.empty() ? "" : " " + s.value);
    if (left.size() < 28)
      left.resize(28, ' ');
    else
      left += "\n" + std::string(28, ' ');
    os << left << s.help << "\n";
  }
  os << "  --help                    this text\n";
  return os.str();
}

OptionSpec mask_border_spec() {
  return {"mask-border", "PX",
          "pixels the masks may bleed over their objects: the object strategy lets no point that "
          "close to a mask's edge decide the mask's depth (default 3; 0 for exact masks)"};
}

std::optional<int> mask_border_option(const Args& args) {
  if (!args.get("mask-border")) return std::nullopt;
  return int(args.integer_or("mask-border", 0, 0, 64));
}

std::vector<std::string> split_list(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

}  // namespace mvp::tools
