#include "glint/core/validate.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <glm/geometric.hpp>

#include "checks.h"
#include "glint/core/blend.h"

namespace glint {

std::string Problem::toString() const {
  return pointer.empty() ? message : pointer + ": " + message;
}

std::vector<Problem> prefixed(std::vector<Problem> problems, const std::string& prefix) {
  for (Problem& p : problems) p.pointer = prefix + p.pointer;
  return problems;
}

namespace checks {

namespace {
std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

bool Checker::number(double value, double lo, double hi) const {
  if (!std::isfinite(value)) {
    fail("must be a finite number");
    return false;
  }
  if (value < lo || value > hi) {
    fail("must be between " + num(lo) + " and " + num(hi));
    return false;
  }
  return true;
}

bool Checker::numberAbove(double value, double lo, double hi) const {
  if (!std::isfinite(value)) {
    fail("must be a finite number");
    return false;
  }
  if (!(value > lo) || value > hi) {
    fail("must be > " + num(lo) + " and <= " + num(hi));
    return false;
  }
  return true;
}

bool Checker::integer(long long value, long long lo, long long hi) const {
  if (value < lo || value > hi) {
    fail("must be between " + std::to_string(lo) + " and " + std::to_string(hi));
    return false;
  }
  return true;
}

bool Checker::color(Rgb c) const {
  for (int i = 0; i < 3; ++i)
    if (!at(i).number(c[i], 0, kMaxTexelValue)) return false;
  return true;
}

bool Checker::direction(Vec3 d) const {
  if (const char* problem = directionProblem(d)) {
    fail(problem);
    return false;
  }
  return true;
}

namespace {
// Well-formed UTF-8 (RFC 3629): no overlongs, no surrogates, nothing above U+10FFFF.
bool validUtf8(const std::string& s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    int extra = 0;
    std::uint32_t cp = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      extra = 1, cp = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      extra = 2, cp = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      extra = 3, cp = c & 0x07;
    } else {
      return false;
    }
    if (i + extra >= s.size()) return false;  // truncated sequence
    for (int k = 1; k <= extra; ++k) {
      const auto cc = static_cast<unsigned char>(s[i + k]);
      if ((cc & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (cc & 0x3F);
    }
    static constexpr std::uint32_t kMinForLength[] = {0, 0x80, 0x800, 0x10000};
    if (cp < kMinForLength[extra] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
    i += extra + 1;
  }
  return true;
}
}  // namespace

bool Checker::name(const std::string& s) const {
  if (s.size() > kMaxNameLength) {
    fail("must be at most " + std::to_string(kMaxNameLength) + " bytes long");
    return false;
  }
  return utf8(s);
}

bool Checker::utf8(const std::string& s) const {
  if (validUtf8(s)) return true;
  fail("must be valid UTF-8");
  return false;
}

bool Checker::configIndex(const Document& doc, int index) const {
  return integer(index, 0, static_cast<long long>(doc.highlight.configs.size()) - 1);
}

void checkLights(const Checker& c, const std::vector<DirectionalLight>& lights) {
  if (lights.empty() || lights.size() > static_cast<std::size_t>(kMaxLights)) {
    c.fail("must hold between 1 and " + std::to_string(kMaxLights) + " lights");
    return;
  }
  for (std::size_t i = 0; i < lights.size(); ++i) {
    c.at(i).at("direction").direction(lights[i].direction);
    c.at(i).at("color").color(lights[i].color);
  }
}

void checkCamera(const Checker& c, const Camera& camera) {
  c.at("yaw").number(camera.yaw, -1e6, 1e6);
  c.at("pitch").number(camera.pitch, -90, 90);
  c.at("distance").number(camera.distance, 0.1, 1000);
  c.at("fovY").number(camera.fovY, 1, 170);
  const Checker target = c.at("target");
  if (!isFinite(camera.target)) {
    target.fail("must be finite numbers");
  } else if (!(glm::length(camera.target) <= kMaxCameraTarget)) {
    target.fail("must be at most " + std::to_string(static_cast<int>(kMaxCameraTarget)) +
                " from the origin (every mesh lies within 1 of it)");
  }
}

void checkMesh(const Checker& c, const std::string& mesh) {
  if (mesh.empty() || mesh.size() > kMaxNameLength) {
    c.fail("must be 1 to " + std::to_string(kMaxNameLength) + " characters");
    return;
  }
  const bool plain = std::all_of(mesh.begin(), mesh.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.';
  });
  if (!plain) c.fail("may only hold letters, digits, '-', '_' and '.'");
}

void checkControlPoint(const Checker& c, const ControlPoint& p) {
  c.at("radius").number(p.radius, kMinCurveRadius, kMaxCurveRadius);
  c.at("tangentLeft").number(p.tangentLeft, -kMaxCurveTangent, kMaxCurveTangent);
  c.at("tangentRight").number(p.tangentRight, -kMaxCurveTangent, kMaxCurveTangent);
}

void checkAngles(const Checker& c, const std::vector<double>& angles) {
  if (angles.size() < static_cast<std::size_t>(kMinControlPoints) ||
      angles.size() > static_cast<std::size_t>(kMaxControlPoints)) {
    c.fail("must hold between " + std::to_string(kMinControlPoints) + " and " +
           std::to_string(kMaxControlPoints) + " angles");
    return;
  }
  for (std::size_t i = 0; i < angles.size(); ++i) {
    if (!std::isfinite(angles[i]) || angles[i] < 0 || angles[i] >= kTwoPi) {
      c.at(i).fail("must be in [0, 2pi)");
    } else if (i > 0 && !(angles[i] > angles[i - 1] + 1e-9)) {
      c.at(i).fail("must be greater than the previous angle (angles are sorted)");
    }
  }
}

Vec3 storedKey(Vec3 key) {
  if (directionProblem(key)) return key;
  return std::abs(lengthOf(key) - 1.0) <= 1e-12 ? key : safeNormalize(key, Vec3(0, 0, 1));
}

void checkKey(const Checker& c, Vec3 key) {
  if (!c.direction(key)) return;
  if (storedKey(key).z < -1e-9)
    c.fail("must not point below the horizon (z >= 0 in the local frame T, B, N)");
}

void checkKeyDistinct(const Checker& c, const Highlight& h, Vec3 key, int self) {
  if (directionProblem(key)) return;
  for (std::size_t k = 0; k < h.configs.size(); ++k) {
    if (static_cast<int>(k) == self) continue;
    const Vec3 other = h.configs[k].key;
    if (directionProblem(other)) continue;
    if (angleBetween(storedKey(key), storedKey(other)) < kMinKeySeparation) {
      c.fail("equals the key-direction of configuration " + std::to_string(k) +
             " (keys must be at least " + num(kMinKeySeparation) + " rad apart)");
      return;
    }
  }
}

}  // namespace checks

namespace {

template <typename Texel>
void checkLayer(const checks::Checker& c, const Layer<Texel>& layer, int size) {
  if (layer.width() != size || layer.height() != size) {
    c.fail("must be " + std::to_string(size) + " x " + std::to_string(size) + " (layerSize)");
    return;
  }
  const auto texels = layer.texels();
  for (std::size_t i = 0; i < texels.size(); ++i) {
    bool good;
    if constexpr (std::is_same_v<Texel, float>) {
      good = std::isfinite(texels[i]) && texels[i] >= 0 && texels[i] <= checks::kMaxTexelValue;
    } else {
      good = true;
      for (int ch = 0; ch < 3; ++ch)
        good = good && std::isfinite(texels[i][ch]) && texels[i][ch] >= 0 &&
               texels[i][ch] <= checks::kMaxTexelValue;
    }
    if (!good) {
      c.fail("texel " + std::to_string(i) + " (x " + std::to_string(i % size) + ", y " +
             std::to_string(i / size) + ") must be finite, >= 0 and <= 10000");
      return;
    }
  }
}

}  // namespace

std::vector<Problem> validateDocument(const Document& doc) {
  std::vector<Problem> problems;
  const checks::Checker root(problems);
  root.at("name").name(doc.name);
  checks::checkContent(root, doc.description, doc.scene, doc.highlight);
  return problems;
}

namespace checks {

void checkContent(const Checker& root, const std::string& description, const Scene& s,
                  const Highlight& h) {
  if (description.size() > 4096)
    root.at("description").fail("must be at most 4096 bytes");
  else
    root.at("description").utf8(description);

  const checks::Checker scene = root.at("scene");
  scene.at("diffuse").color(s.diffuse);
  scene.at("background").color(s.background);
  checks::checkLights(scene.at("lights"), s.lights);
  checks::checkMesh(scene.at("mesh"), s.mesh);
  checks::checkCamera(scene.at("camera"), s.camera);
  scene.at("tangentRotation").number(s.tangentRotation, -360, 360);

  const checks::Checker hc = root.at("highlight");
  checks::checkAngles(hc.at("angles"), h.angles);
  hc.at("layerSize").integer(h.layerSize, kMinLayerSize, kMaxLayerSize);
  if (h.configs.empty() || h.configs.size() > static_cast<std::size_t>(kMaxConfigurations)) {
    hc.at("configs").fail("must hold between 1 and " + std::to_string(kMaxConfigurations) +
                          " configurations");
  } else {
    hc.at("selected").integer(h.selected, 0, static_cast<long long>(h.configs.size()) - 1);
  }
  for (std::size_t k = 0; k < h.configs.size(); ++k) {
    const Configuration& cfg = h.configs[k];
    const checks::Checker cc = hc.at("configs").at(k);
    cc.at("name").name(cfg.name);
    checks::checkKey(cc.at("key"), cfg.key);
    checks::checkKeyDistinct(cc.at("key"), h, cfg.key, static_cast<int>(k));
    if (cfg.points.size() != h.angles.size()) {
      cc.at("points").fail("must hold one control point per angle (" +
                           std::to_string(h.angles.size()) + "), not " +
                           std::to_string(cfg.points.size()));
    } else {
      for (std::size_t i = 0; i < cfg.points.size(); ++i)
        checks::checkControlPoint(cc.at("points").at(i), cfg.points[i]);
    }
    if (h.layerSize >= kMinLayerSize && h.layerSize <= kMaxLayerSize) {
      checkLayer(cc.at("color"), cfg.color, h.layerSize);
      checkLayer(cc.at("intensity"), cfg.intensity, h.layerSize);
    }
  }
}

}  // namespace checks

}  // namespace glint
