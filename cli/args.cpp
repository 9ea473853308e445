#include "args.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace glint::cli {

Result<Args> Args::parse(const std::vector<std::string>& argv,
                         const std::vector<std::string>& valueOptions,
                         const std::vector<std::string>& flags) {
  Args a;
  auto known = [](const std::vector<std::string>& list, const std::string& s) {
    return std::find(list.begin(), list.end(), s) != list.end();
  };
  for (std::size_t i = 0; i < argv.size(); ++i) {
    const std::string& arg = argv[i];
    // Options are the names given ("--size", "-o"); anything else that starts with "--" is an
    // unknown option, and the rest are positionals (negative numbers included).
    const bool named = known(valueOptions, arg.substr(0, arg.find('='))) || known(flags, arg);
    if (!named && (arg.rfind("--", 0) != 0 || arg == "--")) {
      a.positionals_.push_back(arg);
      continue;
    }
    std::string name = arg, inlineValue;
    bool hasInline = false;
    if (const auto eq = arg.find('='); eq != std::string::npos) {
      name = arg.substr(0, eq);
      inlineValue = arg.substr(eq + 1);
      hasInline = true;
    }
    if (known(flags, name)) {
      a.flags_[name] = true;
    } else if (known(valueOptions, name)) {
      if (hasInline) {
        a.values_[name] = inlineValue;
      } else if (i + 1 < argv.size()) {
        a.values_[name] = argv[++i];
      } else {
        return Problem{name, "needs a value"};
      }
    } else {
      return Problem{name, "unknown option"};
    }
  }
  return a;
}

std::optional<std::string> Args::value(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

Result<std::vector<double>> parseNumbers(const std::string& text, std::size_t count) {
  std::vector<double> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string part =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(part.c_str(), &end);
    if (part.empty() || end != part.c_str() + part.size())
      return Problem{"", "'" + part + "' is not a number"};
    // strtod sets ERANGE on underflow too ("5e-324", a denormal; "1e-400", 0): those are finite.
    if (!std::isfinite(v)) return Problem{"", "'" + part + "' is not a finite number"};
    out.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (out.size() != count)
    return Problem{"", "expected " + std::to_string(count) + " comma-separated numbers, got " +
                           std::to_string(out.size())};
  return out;
}

Result<Vec3> Args::vec3(const std::string& name) const {
  const auto v = value(name);
  if (!v) return Problem{name, "is required (x,y,z)"};
  auto n = parseNumbers(*v, 3);
  if (!n) return Problem{name, n.problems()[0].message};
  return Vec3(n.value()[0], n.value()[1], n.value()[2]);
}

Result<Vec2> Args::vec2(const std::string& name) const {
  const auto v = value(name);
  if (!v) return Problem{name, "is required (a,b)"};
  auto n = parseNumbers(*v, 2);
  if (!n) return Problem{name, n.problems()[0].message};
  return Vec2(n.value()[0], n.value()[1]);
}

Result<long long> Args::integer(const std::string& name, long long lo, long long hi) const {
  const auto v = value(name);
  if (!v) return Problem{name, "is required"};
  char* end = nullptr;
  errno = 0;
  const long long n = std::strtoll(v->c_str(), &end, 10);
  if (v->empty() || end != v->c_str() + v->size() || errno == ERANGE)
    return Problem{name, "'" + *v + "' is not an integer"};
  if (n < lo || n > hi)
    return Problem{name, "must be between " + std::to_string(lo) + " and " + std::to_string(hi)};
  return n;
}

}  // namespace glint::cli
