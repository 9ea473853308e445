// Errors for requests and documents: a value carrying a message and where it happened, as a
// JSON pointer relative to the thing being checked ("/configs/2/points/5/radius"). Core never
// throws for bad input; it returns Result.
#pragma once

#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace glint {

struct Problem {
  std::string pointer;  ///< JSON pointer of the offending field ("" for the whole value)
  std::string message;  ///< what is wrong, in plain words ("must be > 0")
  bool operator==(const Problem&) const = default;
  /// "pointer: message" (or just the message for the root).
  std::string toString() const;
};

/// Prefixes every problem's pointer (used when a value is checked as part of a larger one).
std::vector<Problem> prefixed(std::vector<Problem> problems, const std::string& prefix);

template <typename T>
class Result {
 public:
  Result(T value) : state_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Problem problem) : state_(std::vector<Problem>{std::move(problem)}) {}  // NOLINT
  Result(std::vector<Problem> problems) : state_(std::move(problems)) {}         // NOLINT

  bool ok() const { return state_.index() == 0; }
  explicit operator bool() const { return ok(); }
  T& value() { return std::get<0>(state_); }
  const T& value() const { return std::get<0>(state_); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  const std::vector<Problem>& problems() const { return std::get<1>(state_); }
  /// The first problem's text (for one-line error output).
  std::string error() const { return ok() ? std::string() : problems().front().toString(); }

 private:
  std::variant<T, std::vector<Problem>> state_;
};

}  // namespace glint
