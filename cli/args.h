// Command-line parsing for the glint program: "--name value" options and positionals, with
// errors that name the option. Numbers must be finite.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "glint/core/result.h"
#include "glint/core/types.h"

namespace glint::cli {

class Args {
 public:
  /// Parses argv after the subcommand. `flags` are options without a value (e.g. "--open").
  static Result<Args> parse(const std::vector<std::string>& argv,
                            const std::vector<std::string>& valueOptions,
                            const std::vector<std::string>& flags);

  const std::vector<std::string>& positionals() const { return positionals_; }
  bool has(const std::string& name) const { return values_.count(name) > 0; }
  bool flag(const std::string& name) const { return flags_.count(name) > 0; }
  std::optional<std::string> value(const std::string& name) const;

  /// The option as "x,y,z" (three finite numbers); problems name the option.
  Result<Vec3> vec3(const std::string& name) const;
  /// The option as "a,b".
  Result<Vec2> vec2(const std::string& name) const;
  Result<long long> integer(const std::string& name, long long lo, long long hi) const;

 private:
  std::vector<std::string> positionals_;
  std::map<std::string, std::string> values_;
  std::map<std::string, bool> flags_;
};

/// Splits "1,2,3" into finite numbers; an error names what is wrong.
Result<std::vector<double>> parseNumbers(const std::string& text, std::size_t count);

}  // namespace glint::cli
