// A linear op log with undo and redo for one editor (the server keeps one per user and resolves
// conflicts between users; see docs/architecture.md).
#pragma once

#include <cstdint>
#include <vector>

#include "glint/core/ops.h"

namespace glint {

struct LoggedOp {
  Op op;
  Op inverse;
  std::uint64_t version = 0;  ///< document version after the op
};

class History {
 public:
  /// Applies and records an op; clears the redo stack.
  Result<AppliedOp> apply(Document& doc, const Op& op, const FitOptions& fitOptions = {});
  /// Undoes the last op (applies its inverse); false when there is nothing to undo.
  bool undo(Document& doc);
  /// Re-applies the last undone op; false when there is nothing to redo.
  bool redo(Document& doc);

  bool canUndo() const { return !done_.empty(); }
  bool canRedo() const { return !undone_.empty(); }
  const std::vector<LoggedOp>& log() const { return done_; }

 private:
  /// Pops the last entry of `from`, applies its inverse, pushes the result onto `to`.
  static bool replayLast(Document& doc, std::vector<LoggedOp>& from, std::vector<LoggedOp>& to);

  std::vector<LoggedOp> done_;
  std::vector<LoggedOp> undone_;
};

}  // namespace glint
