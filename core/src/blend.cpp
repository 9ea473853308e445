#include "glint/core/blend.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <glm/geometric.hpp>

namespace glint {

namespace {

constexpr double kSameKeyTolerance = 1e-9;

Vec3 liftAboveHorizon(Vec3 d) {
  d = safeNormalize(d, Vec3(0, 0, 1));
  if (d.z < 0) d = safeNormalize(Vec3(d.x, d.y, 0), Vec3(0, 0, 1));
  return d;
}

double cross2(Vec2 a, Vec2 b) {
  return a.x * b.y - a.y * b.x;
}

// Twice the signed area of triangle abc.
double orient(Vec2 a, Vec2 b, Vec2 c) {
  return cross2(b - a, c - a);
}

// Strictly inside the circumcircle of counter-clockwise abc.
bool inCircumcircle(Vec2 a, Vec2 b, Vec2 c, Vec2 p) {
  const Vec2 ad = a - p, bd = b - p, cd = c - p;
  const double det = (ad.x * ad.x + ad.y * ad.y) * cross2(bd, cd) -
                     (bd.x * bd.x + bd.y * bd.y) * cross2(ad, cd) +
                     (cd.x * cd.x + cd.y * cd.y) * cross2(ad, bd);
  return det > 1e-12;
}

// Bowyer-Watson Delaunay triangulation; fine for the few keys a highlight has (<= 16).
std::vector<std::array<int, 3>> delaunay(const std::vector<Vec2>& points) {
  const int n = static_cast<int>(points.size());
  std::vector<Vec2> all = points;
  // A super-triangle far larger than the unit disk the points lie in.
  all.push_back({0, 1e3});
  all.push_back({-1e3, -1e3});
  all.push_back({1e3, -1e3});
  std::vector<std::array<int, 3>> tris{{n, n + 1, n + 2}};
  for (int i = 0; i < n; ++i) {
    const Vec2 p = all[i];
    std::vector<std::array<int, 3>> keep;
    std::map<std::pair<int, int>, int> edgeCount;  // boundary of the cavity
    for (const auto& t : tris) {
      if (inCircumcircle(all[t[0]], all[t[1]], all[t[2]], p)) {
        for (int e = 0; e < 3; ++e) {
          int a = t[e], b = t[(e + 1) % 3];
          ++edgeCount[{std::min(a, b), std::max(a, b)}];
        }
      } else {
        keep.push_back(t);
      }
    }
    // Re-create the cavity's boundary edges with the new point, counter-clockwise.
    for (const auto& t : tris) {
      if (!inCircumcircle(all[t[0]], all[t[1]], all[t[2]], p)) continue;
      for (int e = 0; e < 3; ++e) {
        int a = t[e], b = t[(e + 1) % 3];
        if (edgeCount[{std::min(a, b), std::max(a, b)}] != 1) continue;
        std::array<int, 3> nt{a, b, i};
        if (orient(all[a], all[b], p) < 0) std::swap(nt[0], nt[1]);
        keep.push_back(nt);
      }
    }
    tris = std::move(keep);
  }
  std::vector<std::array<int, 3>> out;
  for (const auto& t : tris) {
    if (t[0] < n && t[1] < n && t[2] < n &&
        std::abs(orient(all[t[0]], all[t[1]], all[t[2]])) > 1e-14)
      out.push_back(t);
  }
  return out;
}

}  // namespace

int BlendWeights::dominant() const {
  if (count == 0) return -1;
  int best = 0;
  for (int k = 1; k < count; ++k)
    if (values[k] > values[best]) best = k;
  return best;
}

Vec2 stereographicFromDirection(Vec3 localDirection) {
  const Vec3 d = liftAboveHorizon(localDirection);
  return Vec2(d.x, d.y) / (1.0 + d.z);
}

Vec3 directionFromStereographic(Vec2 p) {
  const double q = glm::dot(p, p);
  return Vec3(2.0 * p.x, 2.0 * p.y, 1.0 - q) / (1.0 + q);
}

KeyBlender::KeyBlender(std::span<const Vec3> keys) {
  count_ = std::min(static_cast<int>(keys.size()), kMaxConfigurations);
  for (int k = 0; k < kMaxConfigurations; ++k) {
    groupOf_[k] = k;
    share_[k] = 1;
  }
  if (count_ <= 1) {
    mode_ = BlendMode::Single;
    return;
  }
  std::vector<Vec3> lifted(count_);
  for (int k = 0; k < count_; ++k) lifted[k] = liftAboveHorizon(keys[k]);

  // The paper's canonical keys T, B, N, in any order.
  if (count_ == 3) {
    std::array<bool, 3> seen{};
    bool canonical = true;
    for (int k = 0; k < 3 && canonical; ++k) {
      int axis = -1;
      for (int a = 0; a < 3; ++a)
        if (std::abs(lifted[k][a] - 1.0) < kSameKeyTolerance) axis = a;
      if (axis < 0 || seen[axis])
        canonical = false;
      else {
        seen[axis] = true;
        canonicalAxisOfKey_[k] = axis;
      }
    }
    if (canonical) {
      mode_ = BlendMode::Canonical;
      return;
    }
  }

  // Groups of keys closer than kKeyMergeAngle (single linkage; coincident keys, which validation
  // rejects, are one group too): each blends as one key at its mean, named by its first key.
  for (int k = 0; k < count_; ++k)
    for (int j = 0; j < k; ++j)
      if (angleBetween(lifted[j], lifted[k]) < kKeyMergeAngle) {
        const int from = std::max(groupOf_[j], groupOf_[k]),
                  to = std::min(groupOf_[j], groupOf_[k]);
        for (int m = 0; m <= k; ++m)
          if (groupOf_[m] == from) groupOf_[m] = to;
      }
  std::vector<int> unique;
  std::array<Vec3, kMaxConfigurations> sum{};
  std::array<int, kMaxConfigurations> size{};
  for (int k = 0; k < count_; ++k) {
    if (groupOf_[k] == k) unique.push_back(k);
    sum[groupOf_[k]] += lifted[k];
    ++size[groupOf_[k]];
  }
  projected_.resize(count_);
  for (int k = 0; k < count_; ++k) {
    share_[k] = 1.0 / size[groupOf_[k]];
    merged_ = merged_ || size[groupOf_[k]] > 1;
    projected_[k] = stereographicFromDirection(groupOf_[k] == k ? sum[k] : lifted[k]);
  }
  if (unique.size() == 1) {
    mode_ = BlendMode::Single;
    return;
  }

  bool collinear = true;
  for (std::size_t i = 2; i < unique.size() && collinear; ++i)
    collinear = std::abs(orient(projected_[unique[0]], projected_[unique[1]],
                                projected_[unique[i]])) < 1e-12;
  if (collinear) {
    mode_ = BlendMode::Arc;
    const Vec2 origin = projected_[unique[0]];
    const Vec2 dir = glm::normalize(projected_[unique[1]] - origin);
    arcOrder_ = unique;
    std::sort(arcOrder_.begin(), arcOrder_.end(), [&](int a, int b) {
      return glm::dot(projected_[a] - origin, dir) < glm::dot(projected_[b] - origin, dir);
    });
    for (std::size_t i = 0; i + 1 < arcOrder_.size(); ++i)
      hullEdges_.push_back({arcOrder_[i], arcOrder_[i + 1]});
    return;
  }

  mode_ = BlendMode::Triangulated;
  std::vector<Vec2> pts;
  for (int u : unique) pts.push_back(projected_[u]);
  for (auto t : delaunay(pts)) triangles_.push_back({unique[t[0]], unique[t[1]], unique[t[2]]});
  std::map<std::pair<int, int>, int> edgeCount;
  for (const auto& t : triangles_)
    for (int e = 0; e < 3; ++e)
      ++edgeCount[{std::min(t[e], t[(e + 1) % 3]), std::max(t[e], t[(e + 1) % 3])}];
  for (const auto& [edge, c] : edgeCount)
    if (c == 1) hullEdges_.push_back({edge.first, edge.second});
}

BlendWeights KeyBlender::generalWeights(Vec3 localLight) const {
  BlendWeights w;
  w.count = count_;
  if (count_ == 0) return w;
  switch (mode_) {
    case BlendMode::Single:  // all keys in one group: its first takes it (then shared)
    case BlendMode::Canonical:
      w.values[0] = 1;
      return w;
    case BlendMode::Arc:
      return arcWeights(stereographicFromDirection(localLight));
    case BlendMode::Triangulated:
      return triangulatedWeights(stereographicFromDirection(localLight));
  }
  return w;
}

BlendWeights KeyBlender::arcWeights(Vec2 p) const {
  BlendWeights w;
  w.count = count_;
  const Vec2 origin = projected_[arcOrder_.front()];
  const Vec2 dir = glm::normalize(projected_[arcOrder_.back()] - origin);
  const double s = glm::dot(p - origin, dir);
  auto param = [&](int k) { return glm::dot(projected_[k] - origin, dir); };
  if (s <= param(arcOrder_.front())) {
    w.values[arcOrder_.front()] = 1;
    return w;
  }
  for (std::size_t i = 0; i + 1 < arcOrder_.size(); ++i) {
    const double s0 = param(arcOrder_[i]), s1 = param(arcOrder_[i + 1]);
    if (s <= s1) {
      const double t = std::clamp((s - s0) / (s1 - s0), 0.0, 1.0);
      w.values[arcOrder_[i]] = 1 - t;
      w.values[arcOrder_[i + 1]] = t;
      return w;
    }
  }
  w.values[arcOrder_.back()] = 1;
  return w;
}

BlendWeights KeyBlender::triangulatedWeights(Vec2 p) const {
  BlendWeights w;
  w.count = count_;
  for (const auto& t : triangles_) {
    const Vec2 a = projected_[t[0]], b = projected_[t[1]], c = projected_[t[2]];
    const double area = orient(a, b, c);
    const double wa = orient(p, b, c) / area;
    const double wb = orient(a, p, c) / area;
    const double wc = 1.0 - wa - wb;
    constexpr double kInside = -1e-12;
    if (wa >= kInside && wb >= kInside && wc >= kInside) {
      const double ca = std::max(wa, 0.0), cb = std::max(wb, 0.0), cc = std::max(wc, 0.0);
      const double sum = ca + cb + cc;
      w.values[t[0]] = ca / sum;
      w.values[t[1]] = cb / sum;
      w.values[t[2]] = cc / sum;
      return w;
    }
  }
  // Outside the hull: the nearest point of its boundary.
  double best = INFINITY;
  std::array<int, 2> bestEdge{hullEdges_.front()};
  double bestT = 0;
  for (const auto& e : hullEdges_) {
    const Vec2 a = projected_[e[0]], b = projected_[e[1]];
    const Vec2 ab = b - a;
    const double t = std::clamp(glm::dot(p - a, ab) / glm::dot(ab, ab), 0.0, 1.0);
    const double d = glm::distance(p, a + t * ab);
    if (d < best) {
      best = d;
      bestEdge = e;
      bestT = t;
    }
  }
  w.values[bestEdge[0]] = 1 - bestT;
  w.values[bestEdge[1]] += bestT;
  return w;
}

}  // namespace glint
