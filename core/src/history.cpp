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

bool History::replayLast(Document& doc, std::vector<LoggedOp>& from, std::vector<LoggedOp>& to) {
  if (from.empty()) return false;
  LoggedOp last = std::move(from.back());
  from.pop_back();
  // The recorded inverse was made for exactly this state, so applying it cannot fail; a redo
  // applies the inverse of the undo, so a sketch-fit is restored, not re-run.
  Result<AppliedOp> applied = applyOp(doc, last.inverse);
  if (!applied) return false;
  to.push_back({std::move(last.op), std::move(applied->inverse), doc.version});
  return true;
}

bool History::undo(Document& doc) {
  return replayLast(doc, done_, undone_);
}
bool History::redo(Document& doc) {
  return replayLast(doc, undone_, done_);
}

}  // namespace glint
