#include "glint/core/history.h"

namespace glint {

Result<AppliedOp> History::apply(Document& doc, const Op& op, const FitOptions& fitOptions) {
  Result<AppliedOp> applied = applyOp(doc, op, fitOptions);
  if (applied) {
    done_.push_back({op, applied->inverse, doc.version});
    undone_.clear();
  }
  return applied;
}

bool History::undo(Document& doc) {
  if (done_.empty()) return false;
  LoggedOp last = std::move(done_.back());
  done_.pop_back();
  // The inverse was valid for exactly this state, so applying it cannot fail.
  Result<AppliedOp> applied = applyOp(doc, last.inverse);
  if (!applied) return false;
  undone_.push_back({last.op, applied->inverse, doc.version});
  return true;
}

bool History::redo(Document& doc) {
  if (undone_.empty()) return false;
  LoggedOp next = std::move(undone_.back());
  undone_.pop_back();
  // Re-apply by the recorded redo (the inverse of the inverse): a sketch-fit is not re-run.
  Result<AppliedOp> applied = applyOp(doc, next.inverse);
  if (!applied) return false;
  done_.push_back({next.op, applied->inverse, doc.version});
  return true;
}

}  // namespace glint
