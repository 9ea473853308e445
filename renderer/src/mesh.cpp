// Procedural meshes (mesh.h): one lathe for the sphere, torus and vase, a grid for the plane.
// All geometry is computed in double and rounded to float once, at the end.
#include "glint/renderer/mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <string>
#include <utility>

#include <glm/geometric.hpp>

#include "glint/core/types.h"

namespace glint::renderer {
namespace {

using glint::kPi;
using glint::kTwoPi;

/// Clamps a resolution argument into [lo, hi], noting the change in `warnings`.
int clampResolution(int value, int lo, int hi, const char* what,
                    std::vector<std::string>& warnings) {
  const int clamped = std::clamp(value, lo, hi);
  if (clamped != value) {
    warnings.push_back(std::string(what) + " " + std::to_string(value) + " clamped to " +
                       std::to_string(clamped) + " (allowed " + std::to_string(lo) + " to " +
                       std::to_string(hi) + ")");
  }
  return clamped;
}

void pushVertex(Mesh& mesh, glint::Vec3 p, glint::Vec3 n, glint::Vec3 t, glint::Vec2 uv) {
  mesh.positions.emplace_back(glm::vec3(p));
  mesh.normals.emplace_back(glm::vec3(glm::normalize(n)));
  mesh.tangents.emplace_back(glm::vec3(glm::normalize(t)));
  mesh.uvs.emplace_back(glm::vec2(uv));
}

void pushTriangle(Mesh& mesh, std::uint32_t a, std::uint32_t b, std::uint32_t c) {
  mesh.indices.push_back(a);
  mesh.indices.push_back(b);
  mesh.indices.push_back(c);
}

/// Revolves a profile about +Y (the lathe of mesh.h). Rows whose sample has r == 0 are poles.
/// Column j sits at phi_j = 2 pi j / segments; column `segments` repeats column 0 exactly (phi = 0)
/// with u = 1.
void revolve(Mesh& mesh, const std::vector<ProfileSample>& profile, int segments) {
  const auto columns = static_cast<std::size_t>(segments);
  std::vector<double> sinPhi(columns + 1), cosPhi(columns + 1);
  std::vector<double> sinMid(columns), cosMid(columns);
  for (std::size_t j = 0; j <= columns; ++j) {
    const double phi = j == columns ? 0.0 : kTwoPi * static_cast<double>(j) / segments;
    sinPhi[j] = std::sin(phi);
    cosPhi[j] = std::cos(phi);
    if (j < columns) {
      const double mid = kTwoPi * (static_cast<double>(j) + 0.5) / segments;
      sinMid[j] = std::sin(mid);
      cosMid[j] = std::cos(mid);
    }
  }

  // First vertex index of each row; a pole row has `columns` vertices, any other columns + 1.
  std::vector<std::uint32_t> rowStart(profile.size());
  for (std::size_t i = 0; i < profile.size(); ++i) {
    const ProfileSample& s = profile[i];
    rowStart[i] = static_cast<std::uint32_t>(mesh.positions.size());
    const double v = s.v;
    if (s.r == 0.0) {
      // Pole: the normal is +-Y; the tangent is the longitude direction of the column's middle.
      const glint::Vec3 n(0.0, s.normalY >= 0 ? 1.0 : -1.0, 0.0);
      for (std::size_t j = 0; j < columns; ++j) {
        pushVertex(mesh, {0.0, s.y, 0.0}, n, {cosMid[j], 0.0, -sinMid[j]},
                   {(static_cast<double>(j) + 0.5) / segments, v});
      }
    } else {
      for (std::size_t j = 0; j <= columns; ++j) {
        const double sp = sinPhi[j], cp = cosPhi[j];
        pushVertex(mesh, {s.r * sp, s.y, s.r * cp}, {s.normalR * sp, s.normalY, s.normalR * cp},
                   {cp, 0.0, -sp}, {static_cast<double>(j) / segments, v});
      }
    }
  }

  for (std::size_t i = 0; i + 1 < profile.size(); ++i) {
    const bool lowerPole = profile[i].r == 0.0;
    const bool upperPole = profile[i + 1].r == 0.0;
    if (lowerPole && upperPole) continue;  // a segment along the axis has no area
    for (std::size_t j = 0; j < columns; ++j) {
      const auto jj = static_cast<std::uint32_t>(j);
      // Quad corners a = (j, i), b = (j + 1, i), c = (j + 1, i + 1), d = (j, i + 1).
      if (lowerPole) {
        // a and b are the same point: keep (a, c, d).
        pushTriangle(mesh, rowStart[i] + jj, rowStart[i + 1] + jj + 1, rowStart[i + 1] + jj);
      } else if (upperPole) {
        // c and d are the same point: keep (a, b, c).
        pushTriangle(mesh, rowStart[i] + jj, rowStart[i] + jj + 1, rowStart[i + 1] + jj);
      } else {
        const std::uint32_t a = rowStart[i] + jj, b = a + 1;
        const std::uint32_t d = rowStart[i + 1] + jj, c = d + 1;
        pushTriangle(mesh, a, b, c);
        pushTriangle(mesh, a, c, d);
      }
    }
  }
}

// --- The vase's profile -------------------------------------------------------------------------

constexpr double kVaseHeight = 1.6;       // outer wall height (before scaling)
constexpr double kVaseWall = 0.04;        // wall thickness
constexpr double kVaseFootRound = 0.05;   // radius of the rounded foot
constexpr double kVaseInnerRound = 0.06;  // radius of the rounded inner corner
constexpr double kVaseInnerDepth = 0.30;  // the inner wall ends at h = this (in the belly)
constexpr int kVaseMinRings = 24;

/// A smooth piece of the profile: position and outward unit normal at t in [0, 1].
struct ProfilePoint {
  glint::Vec2 p;  ///< (r, y)
  glint::Vec2 n;  ///< outward unit normal (n_r, n_y)
};
using ProfilePiece = std::function<ProfilePoint(double)>;

/// The outer wall point and its normal at height parameter h: P = (f(h), H h),
/// P' = (f'(h), H), outward normal = normalize(y', -r') = normalize(H, -f'(h)).
ProfilePoint outerWall(double h) {
  const VaseProfilePoint f = vaseOuterRadius(h);
  return {{f.radius, kVaseHeight * h}, glm::normalize(glint::Vec2(kVaseHeight, -f.slope))};
}

/// A circular arc of radius rho about `centre`, angle a0 -> a1. The outward normal is the radial
/// direction for a counter-clockwise arc (a1 > a0, convex corner) and points to the centre for
/// a clockwise one (concave corner): in both cases normalize(y', -r').
ProfilePiece arc(glint::Vec2 centre, double rho, double a0, double a1) {
  return [=](double t) {
    const double a = a0 + (a1 - a0) * t;
    const glint::Vec2 radial(std::cos(a), std::sin(a));
    return ProfilePoint{centre + rho * radial, a1 > a0 ? radial : -radial};
  };
}

/// A straight horizontal piece at height y from r0 to r1, normal (0, ny).
ProfilePiece horizontal(double y, double r0, double r1, double ny) {
  return [=](double t) { return ProfilePoint{{r0 + (r1 - r0) * t, y}, {0.0, ny}}; };
}

double angleOfVec(glint::Vec2 v) {
  return std::atan2(v.y, v.x);
}

/// The pieces of the closed vase profile, walked counter-clockwise around the wall's cross-section
/// (solid on the left), and the least number of bands each gets.
std::vector<std::pair<ProfilePiece, int>> vasePieces() {
  const ProfilePoint bottomOfWall = outerWall(0.0);
  const ProfilePoint topOfWall = outerWall(1.0);
  const ProfilePoint innerStart = outerWall(kVaseInnerDepth);

  // Foot: convex quarter-ish circle tangent to the bottom disk (normal -Y) and to the wall.
  const glint::Vec2 footCentre = bottomOfWall.p - kVaseFootRound * bottomOfWall.n;
  const double bottomY = footCentre.y - kVaseFootRound;
  // Lip: a half circle from the outer wall's top to the inner wall's top, over the rim.
  const glint::Vec2 lipCentre = topOfWall.p - 0.5 * kVaseWall * topOfWall.n;
  const double lipAngle = angleOfVec(topOfWall.n);
  // Inner corner: concave arc from the inner wall (normal -n) down to the inner floor (normal +Y).
  const glint::Vec2 innerEnd = innerStart.p - kVaseWall * innerStart.n;
  const glint::Vec2 cornerCentre = innerEnd - kVaseInnerRound * innerStart.n;
  const double floorY = cornerCentre.y - kVaseInnerRound;

  std::vector<std::pair<ProfilePiece, int>> pieces;
  pieces.emplace_back(horizontal(bottomY, 0.0, footCentre.x, -1.0), 3);
  pieces.emplace_back(arc(footCentre, kVaseFootRound, -0.5 * kPi, angleOfVec(bottomOfWall.n)), 3);
  pieces.emplace_back([](double t) { return outerWall(t); }, 8);
  pieces.emplace_back(arc(lipCentre, 0.5 * kVaseWall, lipAngle, lipAngle + kPi), 4);
  // Inner wall: the outer wall offset by the thickness along -n, walked downwards; for an offset
  // curve the normal is parallel to the base curve's (while thickness < radius of curvature).
  pieces.emplace_back(
      [](double t) {
        const ProfilePoint o = outerWall(1.0 + (kVaseInnerDepth - 1.0) * t);
        return ProfilePoint{o.p - kVaseWall * o.n, -o.n};
      },
      3);
  pieces.emplace_back(arc(cornerCentre, kVaseInnerRound, angleOfVec(innerStart.n), -0.5 * kPi), 3);
  pieces.emplace_back(horizontal(floorY, cornerCentre.x, 0.0, 1.0), 3);
  return pieces;
}

}  // namespace

VaseProfilePoint vaseOuterRadius(double h) {
  // radius(h) = a0 + a1 g((h - m1) / s1) + a2 g((h - 1) / s2), g(x) = exp(-x^2):
  // a base radius, a belly bump centred at m1 and a lip flare centred at the rim (h = 1), where
  // it is flat (the rim is vertical). Between them the radius dips to a neck of about 0.18.
  constexpr double a0 = 0.16, a1 = 0.32, m1 = 0.35, s1 = 0.25, a2 = 0.11, s2 = 0.11;
  const double x1 = (h - m1) / s1, g1 = std::exp(-x1 * x1);
  const double x2 = (h - 1.0) / s2, g2 = std::exp(-x2 * x2);
  return {a0 + a1 * g1 + a2 * g2, a1 * (-2.0 * x1 / s1) * g1 + a2 * (-2.0 * x2 / s2) * g2};
}

std::vector<ProfileSample> vaseProfile(int rings) {
  rings = std::max(rings, kVaseMinRings);
  const auto pieces = vasePieces();

  // Arc length of each piece from a dense polyline (positions only; exact normals come later).
  constexpr int kDense = 1024;
  std::vector<std::vector<double>> cumulative(pieces.size());
  std::vector<double> lengths(pieces.size());
  double total = 0;
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    cumulative[k].resize(kDense + 1);
    glint::Vec2 previous = pieces[k].first(0.0).p;
    for (int i = 1; i <= kDense; ++i) {
      const glint::Vec2 p = pieces[k].first(static_cast<double>(i) / kDense).p;
      cumulative[k][static_cast<std::size_t>(i)] =
          cumulative[k][static_cast<std::size_t>(i - 1)] + glm::distance(p, previous);
      previous = p;
    }
    lengths[k] = cumulative[k].back();
    total += lengths[k];
  }

  // Bands per piece: each its minimum, the rest shared by length (largest remainder).
  std::vector<int> bands(pieces.size());
  int minimum = 0;
  for (std::size_t k = 0; k < pieces.size(); ++k) minimum += pieces[k].second;
  const int spare = std::max(rings - minimum, 0);
  std::vector<std::pair<double, std::size_t>> remainders;
  int given = 0;
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    const double ideal = spare * lengths[k] / total;
    const int whole = static_cast<int>(std::floor(ideal));
    bands[k] = pieces[k].second + whole;
    given += whole;
    remainders.emplace_back(ideal - whole, k);
  }
  std::sort(remainders.begin(), remainders.end(), std::greater<>());
  for (std::size_t i = 0; given < spare; ++i, ++given) ++bands[remainders[i].second];

  // Samples uniform in arc length within each piece; pieces share their end points.
  std::vector<ProfileSample> samples;
  double before = 0;  // arc length of the pieces already walked
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    const std::vector<double>& c = cumulative[k];
    for (int i = k == 0 ? 0 : 1; i <= bands[k]; ++i) {
      const double target = lengths[k] * i / bands[k];
      // Invert the arc-length table by linear interpolation between dense samples.
      const auto it = std::lower_bound(c.begin(), c.end(), target);
      double t = 1.0;
      if (it == c.begin()) {
        t = 0.0;
      } else if (it != c.end()) {
        const auto hi = static_cast<double>(it - c.begin());
        const double f = (target - *(it - 1)) / std::max(*it - *(it - 1), 1e-300);
        t = (hi - 1.0 + f) / kDense;
      }
      if (i == bands[k]) t = 1.0;
      const ProfilePoint pp = pieces[k].first(t);
      samples.push_back({pp.p.x, pp.p.y, pp.n.x, pp.n.y, (before + target) / total});
    }
    before += lengths[k];
  }
  // The two ends are on the axis: poles.
  samples.front().r = 0.0;
  samples.front().v = 0.0;
  samples.back().r = 0.0;
  samples.back().v = 1.0;
  return samples;
}

Mesh makeSphere(int segments, int rings) {
  Mesh mesh;
  mesh.name = "sphere";
  segments = clampResolution(segments, kMinProceduralResolution, kMaxProceduralResolution,
                             "sphere segments", mesh.warnings);
  rings = clampResolution(rings, 2, kMaxProceduralResolution, "sphere rings", mesh.warnings);
  // Row i at polar angle theta = pi (1 - i / rings) from +Y: south pole (v = 0) to north (v = 1).
  std::vector<ProfileSample> profile(static_cast<std::size_t>(rings) + 1);
  for (int i = 0; i <= rings; ++i) {
    const double v = static_cast<double>(i) / rings;
    const double theta = kPi * (1.0 - v);
    const bool pole = i == 0 || i == rings;
    const double r = pole ? 0.0 : std::sin(theta);
    const double y = i == 0 ? -1.0 : (i == rings ? 1.0 : std::cos(theta));
    profile[static_cast<std::size_t>(i)] = {r, y, r, y, v};  // normal = position
  }
  revolve(mesh, profile, segments);
  return mesh;
}

Mesh makeTorus(int major, int minor, double majorRadius, double minorRadius) {
  Mesh mesh;
  mesh.name = "torus";
  major = clampResolution(major, kMinProceduralResolution, kMaxProceduralResolution,
                          "torus major segments", mesh.warnings);
  minor = clampResolution(minor, kMinProceduralResolution, kMaxProceduralResolution,
                          "torus minor segments", mesh.warnings);
  if (!(majorRadius > 0.0) || !std::isfinite(majorRadius)) {
    mesh.warnings.push_back("torus major radius " + std::to_string(majorRadius) +
                            " is not a positive number: 0.7 used");
    majorRadius = 0.7;
  }
  const double lo = 0.01 * majorRadius, hi = 0.99 * majorRadius;
  if (!(minorRadius >= lo && minorRadius <= hi)) {
    const double clamped = std::isfinite(minorRadius) ? std::clamp(minorRadius, lo, hi) : lo;
    mesh.warnings.push_back("torus minor radius " + std::to_string(minorRadius) + " clamped to " +
                            std::to_string(clamped) + " (0.01 to 0.99 times the major radius)");
    minorRadius = clamped;
  }
  // Into the unit sphere: the farthest points are at majorRadius + minorRadius.
  const double scale = 1.0 / (majorRadius + minorRadius);
  const double big = majorRadius * scale, small = minorRadius * scale;
  // Row i at tube angle beta = 2 pi i / minor, from the outer equator upwards (counter-clockwise
  // in the (r, y) half plane, the tube's inside on the left); row `minor` repeats row 0.
  std::vector<ProfileSample> profile(static_cast<std::size_t>(minor) + 1);
  for (int i = 0; i <= minor; ++i) {
    const double beta = i == minor ? 0.0 : kTwoPi * i / minor;
    const double c = std::cos(beta), s = std::sin(beta);
    profile[static_cast<std::size_t>(i)] = {big + small * c, small * s, c, s,
                                            static_cast<double>(i) / minor};
  }
  revolve(mesh, profile, major);
  return mesh;
}

Mesh makeVase(int segments, int rings) {
  Mesh mesh;
  mesh.name = "vase";
  segments = clampResolution(segments, kMinProceduralResolution, kMaxProceduralResolution,
                             "vase segments", mesh.warnings);
  rings =
      clampResolution(rings, kVaseMinRings, kMaxProceduralResolution, "vase rings", mesh.warnings);
  std::vector<ProfileSample> profile = vaseProfile(rings);
  // Centre (the bounding box is symmetric about the axis; centre it in y) and scale so that the
  // farthest profile point, hence the farthest vertex, is at distance 1.
  double yMin = profile.front().y, yMax = profile.front().y;
  for (const ProfileSample& s : profile) {
    yMin = std::min(yMin, s.y);
    yMax = std::max(yMax, s.y);
  }
  const double yCentre = 0.5 * (yMin + yMax);
  double farthest = 0;
  for (const ProfileSample& s : profile) {
    farthest = std::max(farthest, std::hypot(s.r, s.y - yCentre));
  }
  for (ProfileSample& s : profile) {
    s.r /= farthest;
    s.y = (s.y - yCentre) / farthest;
  }
  revolve(mesh, profile, segments);
  return mesh;
}

Mesh makePlane(int divisions) {
  Mesh mesh;
  mesh.name = "plane";
  divisions =
      clampResolution(divisions, 1, kMaxProceduralResolution, "plane divisions", mesh.warnings);
  const double half = std::sqrt(0.5);  // corners at distance 1
  const auto n = static_cast<std::uint32_t>(divisions);
  for (std::uint32_t i = 0; i <= n; ++i) {
    const double v = static_cast<double>(i) / divisions;
    for (std::uint32_t j = 0; j <= n; ++j) {
      const double u = static_cast<double>(j) / divisions;
      pushVertex(mesh, {half * (2.0 * u - 1.0), half * (2.0 * v - 1.0), 0.0}, {0, 0, 1}, {1, 0, 0},
                 {u, v});
    }
  }
  for (std::uint32_t i = 0; i < n; ++i) {
    for (std::uint32_t j = 0; j < n; ++j) {
      const std::uint32_t a = i * (n + 1) + j, b = a + 1, d = a + n + 1, c = d + 1;
      pushTriangle(mesh, a, b, c);
      pushTriangle(mesh, a, c, d);
    }
  }
  return mesh;
}

std::optional<Mesh> makeProceduralMesh(std::string_view name) {
  if (name == "sphere") return makeSphere();
  if (name == "torus") return makeTorus();
  if (name == "vase") return makeVase();
  if (name == "plane") return makePlane();
  return std::nullopt;
}

}  // namespace glint::renderer
