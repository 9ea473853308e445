// Shared field checks for validate.cpp (documents), ops.cpp (ops) and layer_description.cpp, so
// that a value is judged the same way wherever it appears. Internal to core.
#pragma once

#include <string>
#include <vector>

#include "glint/core/document.h"
#include "glint/core/result.h"

namespace glint::checks {

/// Collects problems under a JSON pointer prefix.
class Checker {
 public:
  explicit Checker(std::vector<Problem>& out, std::string prefix = "")
      : out_(&out), prefix_(std::move(prefix)) {}
  Checker at(const std::string& field) const { return Checker(*out_, prefix_ + "/" + field); }
  Checker at(std::size_t index) const { return at(std::to_string(index)); }
  void fail(std::string message) const { out_->push_back({prefix_, std::move(message)}); }
  bool ok() const { return out_->empty(); }
  /// Adds problems found by another check, their pointers relative to this one.
  void absorb(const std::vector<Problem>& problems) const {
    for (const Problem& p : problems) out_->push_back({prefix_ + p.pointer, p.message});
  }
  const std::string& pointer() const { return prefix_; }

  /// value finite and within [lo, hi]; names the range in the message.
  bool number(double value, double lo, double hi) const;
  /// value finite and in (lo, hi].
  bool numberAbove(double value, double lo, double hi) const;
  bool integer(long long value, long long lo, long long hi) const;
  bool color(Rgb c) const;                ///< finite, each channel in [0, kMaxTexelValue]
  bool direction(Vec3 d) const;           ///< a direction: directionProblem (types.h)
  bool name(const std::string& s) const;  ///< at most kMaxNameLength bytes of valid UTF-8
  bool utf8(const std::string& s) const;
  bool configIndex(const Document& doc, int index) const;

 private:
  std::vector<Problem>* out_;
  std::string prefix_;
};

/// Largest value a colour or intensity may hold (HDR highlights are allowed).
inline constexpr double kMaxTexelValue = 1e4;
inline constexpr std::size_t kMaxNameLength = 128;

/// A document's content as validateDocument judges it (every field but the name and the
/// version), under `root` ("/description", "/scene/...", "/highlight/..."): a document's, or a
/// set-document op's.
void checkContent(const Checker& root, const std::string& description, const Scene& scene,
                  const Highlight& highlight);
void checkLights(const Checker& c, const std::vector<DirectionalLight>& lights);
void checkCamera(const Checker& c, const Camera& camera);
void checkMesh(const Checker& c, const std::string& mesh);
void checkControlPoint(const Checker& c, const ControlPoint& p);
void checkAngles(const Checker& c, const std::vector<double>& angles);
/// A key as set-key-direction and add-configuration store it: unit length (divided by its largest
/// component first, types.h); a key already unit to 1e-12 is kept bit for bit, so that re-applying
/// a saved key (an inverse) restores it exactly. Keys are checked as stored, so that an op that
/// validates leaves a document that validates.
Vec3 storedKey(Vec3 key);
/// Key-direction: a direction (types.h), not below the horizon.
void checkKey(const Checker& c, Vec3 key);
/// `key` differs from every other configuration's key (excluding `self`).
void checkKeyDistinct(const Checker& c, const Highlight& h, Vec3 key, int self);
/// A gradient's parameters (a gradient op's, or one of a layer description's: gradient.h):
/// finite ends that differ, 1 to maxStops stops sorted by position in [0, 1], colours, opacity
/// in [0, 1]. Defined in layer_description.cpp.
void checkGradient(const Checker& c, Vec2 start, Vec2 end, const std::vector<GradientStop>& stops,
                   std::size_t maxStops, double opacity);

}  // namespace glint::checks
