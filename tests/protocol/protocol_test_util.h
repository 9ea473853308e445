// Helpers shared by the protocol tests: comparing problem lists and a small valid document.
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "glint/core/document.h"
#include "glint/core/result.h"

namespace glint::test {

inline std::string show(const std::vector<Problem>& problems) {
  std::string out;
  for (const Problem& p : problems) out += "\n  {\"" + p.pointer + "\", \"" + p.message + "\"}";
  return problems.empty() ? "\n  (no problems)" : out;
}

template <typename T>
std::vector<Problem> problemsOf(const Result<T>& result) {
  return result.ok() ? std::vector<Problem>{} : result.problems();
}

/// The same problems, in any order.
inline ::testing::AssertionResult sameProblems(std::vector<Problem> actual,
                                               std::vector<Problem> expected) {
  const auto byText = [](const Problem& a, const Problem& b) {
    return a.toString() < b.toString();
  };
  std::sort(actual.begin(), actual.end(), byText);
  std::sort(expected.begin(), expected.end(), byText);
  if (actual == expected) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "problems:" << show(actual) << "\nexpected:" << show(expected);
}

inline ::testing::AssertionResult hasProblem(const std::vector<Problem>& actual,
                                             const Problem& expected) {
  if (std::find(actual.begin(), actual.end(), expected) != actual.end())
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "no {\"" << expected.pointer << "\", \""
                                       << expected.message << "\"} among:" << show(actual);
}

/// A valid document small enough to edit by hand in tests: 4 angles, 4 x 4 layers, a uniform
/// colour layer (written as a fill) and an intensity layer that is not uniform (written as data).
inline Document smallDocument() {
  Document d;
  d.name = "small";
  d.highlight.layerSize = 4;
  d.highlight.angles = uniformAngles(4);
  d.highlight.configs = {makeConfiguration("normal", {0, 0, 1}, 4, 0.3, 4, {1, 0.5, 0.25}, 1.0)};
  d.highlight.configs[0].intensity.at(1, 2) = 0.5f;
  return d;
}

}  // namespace glint::test
