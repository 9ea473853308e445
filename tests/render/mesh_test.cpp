// Procedural meshes and OBJ import (renderer/include/glint/renderer/mesh.h). No GL needed.
#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "glint/core/frame.h"
#include "glint/renderer/mesh.h"

namespace glint::renderer {
namespace {

// Float tolerance for unit length and orthogonality. Every vector is computed in double,
// normalised, then rounded to float component by component: each component moves by at most
// 2^-24 relative (6e-8), so |length - 1| and |T.N| stay below about 2e-7. 1e-5 leaves a margin of
// 50 and still catches any real error (a tangent 0.06 degrees off N's plane gives 1e-3).
constexpr double kUnitTolerance = 1e-5;
// Positions are rounded to float after scaling to the unit sphere: |p| <= 1 + 1.2e-7.
constexpr double kSphereTolerance = 1e-6;

bool finite(glm::vec3 v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
glm::dvec3 d(glm::vec3 v) {
  return glm::dvec3(v);
}

/// Everything mesh.h promises of every mesh: consistent arrays, indices in range, finite
/// values, unit normals and tangents, tangents orthogonal to normals, inside the unit sphere
/// (touching it), centred, and for every triangle a geometric normal (p1 - p0) x (p2 - p0) on
/// the same side as each of its three vertex normals (counter-clockwise winding seen from the
/// side the normals point to). `centreTolerance`: how far the bounding box's centre may be from
/// the origin (a coarse procedural mesh is centred on its analytic shape, not on its box).
void expectValidMesh(const Mesh& m, double centreTolerance = 1e-6) {
  SCOPED_TRACE(m.name);
  const std::size_t n = m.positions.size();
  ASSERT_GT(n, 0u);
  ASSERT_EQ(m.normals.size(), n);
  ASSERT_EQ(m.tangents.size(), n);
  ASSERT_EQ(m.uvs.size(), n);
  ASSERT_EQ(m.indices.size() % 3, 0u);
  ASSERT_GT(m.triangleCount(), 0u);
  std::size_t badVertices = 0;
  double farthest = 0;
  glm::dvec3 lo(1e9), hi(-1e9);
  for (std::size_t i = 0; i < n; ++i) {
    const bool ok = finite(m.positions[i]) && finite(m.normals[i]) && finite(m.tangents[i]) &&
                    std::isfinite(m.uvs[i].x) && std::isfinite(m.uvs[i].y) &&
                    std::fabs(glm::length(d(m.normals[i])) - 1.0) < kUnitTolerance &&
                    std::fabs(glm::length(d(m.tangents[i])) - 1.0) < kUnitTolerance &&
                    std::fabs(glm::dot(d(m.normals[i]), d(m.tangents[i]))) < kUnitTolerance;
    if (!ok && badVertices++ < 5) {
      ADD_FAILURE() << "vertex " << i << ": p (" << m.positions[i].x << ", " << m.positions[i].y
                    << ", " << m.positions[i].z << ") |n| " << glm::length(d(m.normals[i]))
                    << " |t| " << glm::length(d(m.tangents[i])) << " t.n "
                    << glm::dot(d(m.normals[i]), d(m.tangents[i]));
    }
    farthest = std::max(farthest, glm::length(d(m.positions[i])));
    lo = glm::min(lo, d(m.positions[i]));
    hi = glm::max(hi, d(m.positions[i]));
  }
  EXPECT_EQ(badVertices, 0u);
  EXPECT_LE(farthest, 1.0 + kSphereTolerance);
  EXPECT_GE(farthest, 1.0 - kSphereTolerance);  // scaled to touch it
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(0.5 * (lo[k] + hi[k]), 0.0, centreTolerance) << "axis " << k;
  }

  std::size_t badTriangles = 0;
  for (std::size_t f = 0; f < m.indices.size(); f += 3) {
    const std::uint32_t a = m.indices[f], b = m.indices[f + 1], c = m.indices[f + 2];
    ASSERT_LT(a, n);
    ASSERT_LT(b, n);
    ASSERT_LT(c, n);
    const glm::dvec3 face =
        glm::cross(d(m.positions[b]) - d(m.positions[a]), d(m.positions[c]) - d(m.positions[a]));
    bool ok = glm::length(face) > 0;
    for (std::uint32_t v : {a, b, c}) ok = ok && glm::dot(face, d(m.normals[v])) > 0;
    if (!ok && badTriangles++ < 5) ADD_FAILURE() << "triangle " << f / 3 << " winding/normals";
  }
  EXPECT_EQ(badTriangles, 0u);
}

/// Welds vertices by exact position and checks that every directed edge is matched by exactly
/// one opposite edge: a closed, consistently oriented (orientable, watertight) surface.
void expectClosedAndOriented(const Mesh& m) {
  SCOPED_TRACE(m.name);
  std::map<std::tuple<float, float, float>, std::uint32_t> weld;
  std::vector<std::uint32_t> id(m.positions.size());
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    const auto key = std::make_tuple(m.positions[i].x, m.positions[i].y, m.positions[i].z);
    id[i] = weld.emplace(key, static_cast<std::uint32_t>(weld.size())).first->second;
  }
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  for (std::size_t f = 0; f < m.indices.size(); f += 3) {
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = id[m.indices[f + static_cast<std::size_t>(e)]];
      const std::uint32_t b = id[m.indices[f + static_cast<std::size_t>((e + 1) % 3)]];
      ++directed[{a, b}];
    }
  }
  std::size_t bad = 0;
  for (const auto& [edge, count] : directed) {
    const auto reverse = directed.find({edge.second, edge.first});
    if (count != 1 || reverse == directed.end() || reverse->second != 1) ++bad;
  }
  EXPECT_EQ(bad, 0u) << "of " << directed.size() << " directed edges";
}

// --- Procedural meshes ---------------------------------------------------------------------------

TEST(Sphere, DefaultHasAbout35kTriangles) {
  const Mesh m = makeSphere();
  // 2 * segments * (rings - 1) = 2 * 132 * 132; the paper's timing used 35,000.
  EXPECT_EQ(m.triangleCount(), 34848u);
  EXPECT_GE(m.triangleCount(), 34000u);
  EXPECT_LE(m.triangleCount(), 36000u);
  // 132 vertices per pole row, 133 (with the seam column) in each of the 132 other rows.
  EXPECT_EQ(m.vertexCount(), 2u * 132 + 132u * 133);
  EXPECT_TRUE(m.warnings.empty());
  expectValidMesh(m);
  expectClosedAndOriented(m);
}

TEST(Sphere, NormalIsPositionAndOutward) {
  const Mesh m = makeSphere(24, 12);
  for (std::size_t i = 0; i < m.vertexCount(); ++i) {
    EXPECT_NEAR(glm::length(d(m.positions[i])), 1.0, 1e-6);
    EXPECT_NEAR(glm::distance(d(m.normals[i]), d(m.positions[i])), 0.0, 1e-6);
    EXPECT_GT(glm::dot(d(m.normals[i]), d(m.positions[i])), 0.0);
  }
  expectValidMesh(m);
}

TEST(Sphere, TangentIsTheLongitudeDirectionAlongU) {
  const Mesh m = makeSphere(16, 8);
  for (std::size_t i = 0; i < m.vertexCount(); ++i) {
    const double phi = 2.0 * glint::kPi * m.uvs[i].x;
    // dP/du for P = (sin(theta) sin(phi), cos(theta), sin(theta) cos(phi)), phi = 2 pi u.
    const glm::dvec3 expected(std::cos(phi), 0.0, -std::sin(phi));
    EXPECT_NEAR(glm::distance(d(m.tangents[i]), expected), 0.0, 1e-6) << "vertex " << i;
  }
  // Facing the default camera (+Z) the tangent is +X and B = N x T is +Y (v grows upwards).
  for (std::size_t i = 0; i < m.vertexCount(); ++i) {
    if (glm::distance(d(m.positions[i]), glm::dvec3(0, 0, 1)) < 1e-6) {
      EXPECT_NEAR(glm::distance(d(m.tangents[i]), glm::dvec3(1, 0, 0)), 0.0, 1e-6);
      const glm::dvec3 b = glm::cross(d(m.normals[i]), d(m.tangents[i]));
      EXPECT_NEAR(glm::distance(b, glm::dvec3(0, 1, 0)), 0.0, 1e-6);
    }
  }
}

TEST(Sphere, PoleTangentsAreDefined) {
  const Mesh m = makeSphere();
  int poles = 0;
  for (std::size_t i = 0; i < m.vertexCount(); ++i) {
    if (std::fabs(std::fabs(m.positions[i].y) - 1.0f) > 0.0f) continue;
    ++poles;
    ASSERT_TRUE(finite(m.tangents[i]));
    EXPECT_NEAR(glm::length(d(m.tangents[i])), 1.0, kUnitTolerance);
    EXPECT_NEAR(glm::dot(d(m.tangents[i]), d(m.normals[i])), 0.0, kUnitTolerance);
    EXPECT_NEAR(std::fabs(m.normals[i].y), 1.0, kUnitTolerance);
  }
  EXPECT_EQ(poles, 2 * 132);
}

TEST(Sphere, OutOfRangeResolutionIsClampedWithAWarning) {
  const Mesh m = makeSphere(1, 1);
  EXPECT_EQ(m.warnings.size(), 2u);
  EXPECT_EQ(m.triangleCount(), 2u * kMinProceduralResolution * (2 - 1));
  expectValidMesh(m, 0.5);  // three columns: the box is lopsided, the sphere's centre is not
  expectClosedAndOriented(m);
  EXPECT_FALSE(makeSphere(kMaxProceduralResolution + 1, 4).warnings.empty());
}

TEST(Torus, CountsNormalsOutwardFromTheTube) {
  const Mesh m = makeTorus();
  EXPECT_EQ(m.triangleCount(), 2u * 128 * 64);
  EXPECT_TRUE(m.warnings.empty());
  expectValidMesh(m);
  expectClosedAndOriented(m);
  // The defaults touch the unit sphere already: tube centre at 0.7, tube radius 0.3.
  for (std::size_t i = 0; i < m.vertexCount(); ++i) {
    const glm::dvec3 p = d(m.positions[i]);
    const glm::dvec3 centre = 0.7 * glm::normalize(glm::dvec3(p.x, 0.0, p.z));
    EXPECT_NEAR(glm::distance(p, centre), 0.3, 1e-6);
    EXPECT_GT(glm::dot(d(m.normals[i]), p - centre), 0.0);
    EXPECT_NEAR(glm::distance(d(m.normals[i]), (p - centre) / 0.3), 0.0, 1e-5);
  }
}

TEST(Torus, IsScaledIntoTheUnitSphereAndClampsItsTube) {
  const Mesh scaled = makeTorus(16, 8, 2.0, 1.0);
  EXPECT_TRUE(scaled.warnings.empty());
  expectValidMesh(scaled);
  const Mesh clamped = makeTorus(16, 8, 0.5, 0.9);  // tube wider than the hole
  ASSERT_EQ(clamped.warnings.size(), 1u);
  EXPECT_NE(clamped.warnings[0].find("minor radius"), std::string::npos);
  expectValidMesh(clamped);
  expectClosedAndOriented(clamped);
  expectValidMesh(makeTorus(16, 8, NAN, NAN));
}

TEST(Vase, ProfileHasBellyNeckAndLip) {
  double belly = 0, neck = 1e9, hBelly = 0, hNeck = 0;
  for (int i = 0; i <= 1000; ++i) {
    const double h = i / 1000.0;
    const double r = vaseOuterRadius(h).radius;
    EXPECT_GT(r, 0.1);
    if (h < 0.6 && r > belly) belly = r, hBelly = h;
    if (h > 0.5 && h < 0.95 && r < neck) neck = r, hNeck = h;
    // The analytic slope matches a central difference.
    if (i > 0 && i < 1000) {
      const double fd =
          (vaseOuterRadius(h + 1e-6).radius - vaseOuterRadius(h - 1e-6).radius) / 2e-6;
      EXPECT_NEAR(vaseOuterRadius(h).slope, fd, 1e-5) << "h " << h;
    }
  }
  const double foot = vaseOuterRadius(0.0).radius, lip = vaseOuterRadius(1.0).radius;
  EXPECT_GT(belly, 2.0 * neck) << "belly at h " << hBelly << ", neck at h " << hNeck;
  EXPECT_GT(lip, 1.2 * neck);
  EXPECT_GT(belly, 1.5 * foot);
  EXPECT_LT(hBelly, hNeck);
  // The rim is nearly vertical (the belly's tail leaves a slope of -0.008 against a height of
  // 1.6, a quarter of a degree; the rounded lip follows whatever the slope is).
  EXPECT_NEAR(vaseOuterRadius(1.0).slope, 0.0, 0.02);
}

TEST(Vase, ProfileIsClosedSimpleAndOutward) {
  const std::vector<ProfileSample> p = vaseProfile(128);
  ASSERT_EQ(p.size(), 129u);
  // Closed: it starts and ends on the axis (poles), and is off the axis in between.
  EXPECT_EQ(p.front().r, 0.0);
  EXPECT_EQ(p.back().r, 0.0);
  EXPECT_EQ(p.front().v, 0.0);
  EXPECT_EQ(p.back().v, 1.0);
  EXPECT_LT(p.front().normalY, -0.999);  // bottom faces down
  EXPECT_GT(p.back().normalY, 0.999);    // inner floor faces up
  for (std::size_t i = 1; i + 1 < p.size(); ++i) EXPECT_GT(p[i].r, 1e-3) << "row " << i;
  double area2 = 0;  // twice the signed area of the profile closed along the axis
  for (std::size_t i = 0; i + 1 < p.size(); ++i) {
    const glm::dvec2 a(p[i].r, p[i].y), b(p[i + 1].r, p[i + 1].y);
    EXPECT_GT(p[i + 1].v, p[i].v);
    EXPECT_NEAR(std::hypot(p[i].normalR, p[i].normalY), 1.0, 1e-12);
    // Each segment's right-hand normal (dy, -dr) agrees with the sample normals at its ends:
    // walked counter-clockwise, the analytic normals point out of the wall.
    const glm::dvec2 seg = b - a;
    const glm::dvec2 right = glm::normalize(glm::dvec2(seg.y, -seg.x));
    EXPECT_GT(glm::dot(right, glm::dvec2(p[i].normalR, p[i].normalY)), 0.9) << "row " << i;
    EXPECT_GT(glm::dot(right, glm::dvec2(p[i + 1].normalR, p[i + 1].normalY)), 0.9) << "row " << i;
    area2 += a.x * b.y - b.x * a.y;
  }
  area2 += p.back().r * p.front().y - p.front().r * p.back().y;  // the axis (r = 0): adds 0
  EXPECT_GT(area2, 0.0);  // counter-clockwise: the wall is on the left
  // Simple: no two non-adjacent segments cross (the inner wall never meets the outer one).
  auto cross2 = [](glm::dvec2 u, glm::dvec2 v) { return u.x * v.y - u.y * v.x; };
  for (std::size_t i = 0; i + 1 < p.size(); ++i) {
    for (std::size_t j = i + 2; j + 1 < p.size(); ++j) {
      const glm::dvec2 a(p[i].r, p[i].y), b(p[i + 1].r, p[i + 1].y);
      const glm::dvec2 c(p[j].r, p[j].y), e(p[j + 1].r, p[j + 1].y);
      const bool crosses = cross2(b - a, c - a) * cross2(b - a, e - a) < 0 &&
                           cross2(e - c, a - c) * cross2(e - c, b - c) < 0;
      EXPECT_FALSE(crosses) << "segments " << i << " and " << j;
    }
  }
}

TEST(Vase, MeshIsValidAndWatertight) {
  const Mesh m = makeVase();
  // 2 * segments * (rings - 1) with both profile ends on the axis.
  EXPECT_EQ(m.triangleCount(), 2u * 128 * 127);
  EXPECT_TRUE(m.warnings.empty());
  expectValidMesh(m);
  expectClosedAndOriented(m);
  // Tangent along the revolution: horizontal and perpendicular to the radius.
  for (std::size_t i = 0; i < m.vertexCount(); ++i) {
    EXPECT_EQ(m.tangents[i].y, 0.0f);
    const glm::dvec2 radial(m.positions[i].x, m.positions[i].z);
    if (glm::length(radial) > 1e-3) {
      EXPECT_NEAR(glm::dot(glm::normalize(radial), glm::dvec2(m.tangents[i].x, m.tangents[i].z)),
                  0.0, 1e-5);
    }
  }
  const Mesh small = makeVase(7, 1);  // rings below the minimum the profile needs
  EXPECT_FALSE(small.warnings.empty());
  expectValidMesh(small, 0.1);  // seven columns: the box is not centred
  expectClosedAndOriented(small);
}

TEST(Plane, SquareFacingPlusZ) {
  const Mesh m = makePlane();
  EXPECT_EQ(m.triangleCount(), 2u);
  EXPECT_EQ(m.vertexCount(), 4u);
  expectValidMesh(m);
  for (std::size_t i = 0; i < m.vertexCount(); ++i) {
    EXPECT_EQ(m.positions[i].z, 0.0f);
    EXPECT_NEAR(glm::length(d(m.positions[i])), 1.0, 1e-6);  // corners on the unit circle
    EXPECT_EQ(m.normals[i], glm::vec3(0, 0, 1));
    EXPECT_EQ(m.tangents[i], glm::vec3(1, 0, 0));
    EXPECT_NEAR(m.uvs[i].x, 0.5 + m.positions[i].x / std::sqrt(2.0), 1e-6);
    EXPECT_NEAR(m.uvs[i].y, 0.5 + m.positions[i].y / std::sqrt(2.0), 1e-6);
  }
  const Mesh fine = makePlane(10);
  EXPECT_EQ(fine.triangleCount(), 200u);
  EXPECT_EQ(fine.vertexCount(), 121u);
  expectValidMesh(fine);
}

TEST(Procedural, ByName) {
  for (const char* name : {"sphere", "torus", "vase", "plane"}) {
    const std::optional<Mesh> m = makeProceduralMesh(name);
    ASSERT_TRUE(m.has_value()) << name;
    EXPECT_EQ(m->name, name);
    expectValidMesh(*m);
  }
  EXPECT_FALSE(makeProceduralMesh("cube").has_value());
  EXPECT_FALSE(makeProceduralMesh("").has_value());
  EXPECT_FALSE(makeProceduralMesh("Sphere").has_value());
}

// --- OBJ import ----------------------------------------------------------------------------------

class ObjTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("glint_mesh_test_" + std::to_string(::getpid()) + "_" + info->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::string write(const std::string& name, const std::string& text) {
    const std::filesystem::path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << text;
    return path.string();
  }
  std::filesystem::path dir_;
};

bool hasWarning(const Mesh& m, const std::string& part) {
  return std::any_of(m.warnings.begin(), m.warnings.end(),
                     [&](const std::string& w) { return w.find(part) != std::string::npos; });
}

// A cube from -1 to 1 (offset and scaled below) with one normal and the same four uvs per face;
// faces counter-clockwise seen from outside, u along the face's first edge.
const char* const kCube = R"(# cube with normals and uvs
v -1 -1 -1
v  1 -1 -1
v  1  1 -1
v -1  1 -1
v -1 -1  1
v  1 -1  1
v  1  1  1
v -1  1  1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
vn 0 0 -1
vn 1 0 0
vn -1 0 0
vn 0 1 0
vn 0 -1 0
f 5/1/1 6/2/1 7/3/1 8/4/1
f 2/1/2 1/2/2 4/3/2 3/4/2
f 6/1/3 2/2/3 3/3/3 7/4/3
f 1/1/4 5/2/4 8/3/4 4/4/4
f 8/1/5 7/2/5 3/3/5 4/4/5
f 1/1/6 2/2/6 6/3/6 5/4/6
)";

TEST_F(ObjTest, CubeWithUvsAndNormals) {
  const Result<Mesh> r = loadObj(write("cube.obj", kCube));
  ASSERT_TRUE(r.ok()) << r.error();
  const Mesh& m = r.value();
  EXPECT_EQ(m.name, "cube");
  EXPECT_EQ(m.triangleCount(), 12u);
  // 36 corners, 4 distinct (position, normal, uv) triples per face.
  EXPECT_EQ(m.vertexCount(), 24u);
  EXPECT_TRUE(m.warnings.empty()) << m.warnings.front();
  expectValidMesh(m);
  expectClosedAndOriented(m);
  for (std::size_t i = 0; i < m.vertexCount(); ++i) {
    // Corners of the cube land on the unit sphere.
    EXPECT_NEAR(glm::length(d(m.positions[i])), 1.0, 1e-6);
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(std::fabs(m.positions[i][k]), 1.0 / std::sqrt(3.0), 1e-6);
    // The front face (+Z): u runs along +X, so the tangent is +X (Lengyel, no fallback).
    if (m.normals[i] == glm::vec3(0, 0, 1)) {
      EXPECT_NEAR(glm::distance(d(m.tangents[i]), glm::dvec3(1, 0, 0)), 0.0, 1e-6);
    }
    // Top face (+Y): first edge 8 -> 7 is +X.
    if (m.normals[i] == glm::vec3(0, 1, 0)) {
      EXPECT_NEAR(glm::distance(d(m.tangents[i]), glm::dvec3(1, 0, 0)), 0.0, 1e-6);
    }
  }
}

TEST_F(ObjTest, CentresAndScalesIntoTheUnitSphere) {
  // The same cube, 5 times larger and moved to (10, 20, 30): the same mesh after import.
  std::string moved;
  std::istringstream lines(kCube);
  for (std::string line; std::getline(lines, line);) {
    double x, y, z;
    if (std::sscanf(line.c_str(), "v %lf %lf %lf", &x, &y, &z) == 3) {
      line = "v " + std::to_string(10 + 5 * x) + " " + std::to_string(20 + 5 * y) + " " +
             std::to_string(30 + 5 * z);
    }
    moved += line + "\n";
  }
  const Result<Mesh> a = parseObj(kCube, "a");
  const Result<Mesh> b = parseObj(moved, "b");
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->vertexCount(), b->vertexCount());
  for (std::size_t i = 0; i < a->vertexCount(); ++i) {
    EXPECT_NEAR(glm::distance(d(a->positions[i]), d(b->positions[i])), 0.0, 1e-6);
  }
}

TEST_F(ObjTest, QuadWithoutUvsFallsBackToDuff) {
  const Result<Mesh> r = loadObj(write("quad.obj",
                                       "v 0 0 0\nv 2 0 0\nv 2 2 0\nv 0 2 0\n"
                                       "vn 0 0 1\n"
                                       "f 1//1 2//1 3//1 4//1\n"));
  ASSERT_TRUE(r.ok()) << r.error();
  const Mesh& m = r.value();
  EXPECT_EQ(m.triangleCount(), 2u);
  EXPECT_EQ(m.vertexCount(), 4u);
  expectValidMesh(m);
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_NE(m.warnings[0].find("4 of 4 vertices have no texture coordinates"), std::string::npos)
      << m.warnings[0];
  const glm::dvec3 expected = glint::tangentFromNormal({0, 0, 1});
  for (const glm::vec3& t : m.tangents) EXPECT_NEAR(glm::distance(d(t), expected), 0.0, 1e-7);
}

TEST_F(ObjTest, MissingNormalsAreAreaWeightedAndSmooth) {
  // A flat quad (exactly predictable) and a seam: the two quads share positions 2 and 5 but
  // not their uvs, so those are separate vertices; they must still get one smooth normal.
  const Result<Mesh> flat = loadObj(write("flat.obj",
                                          "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                                          "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                                          "f 1/1 2/2 3/3 4/4\n"));
  ASSERT_TRUE(flat.ok()) << flat.error();
  EXPECT_EQ(flat->vertexCount(), 4u);
  expectValidMesh(flat.value());
  for (const glm::vec3& n : flat->normals) EXPECT_EQ(n, glm::vec3(0, 0, 1));
  EXPECT_TRUE(hasWarning(flat.value(), "4 of 4 vertices have no normal"));
  EXPECT_FALSE(hasWarning(flat.value(), "texture coordinates"));  // uvs are fine

  // A roof: two quads meeting at the ridge x = 0 at 90 degrees, uvs split along the ridge.
  const Result<Mesh> roof = loadObj(write("roof.obj",
                                          "v -1 0 0\nv 0 0 1\nv 0 1 1\nv -1 1 0\nv 1 0 0\nv 1 1 0\n"
                                          "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                                          "f 1/1 2/2 3/3 4/4\n"
                                          "f 2/1 5/2 6/3 3/4\n"));
  ASSERT_TRUE(roof.ok()) << roof.error();
  EXPECT_EQ(roof->vertexCount(), 8u);  // ridge positions appear with two uvs each
  expectValidMesh(roof.value());
  // On the ridge, corners with the same position share one normal, between the two faces'
  // normals (-1, 0, 1) and (1, 0, 1) (area-weighted per triangle, so not exactly halfway: each
  // quad is split in two and a ridge corner may be in one or both halves).
  int ridge = 0;
  for (std::size_t i = 0; i < roof->vertexCount(); ++i) {
    if (roof->positions[i].x != 0.0f) continue;
    ++ridge;
    const glm::dvec3 n = d(roof->normals[i]);
    EXPECT_GT(glm::dot(n, glm::dvec3(-1, 0, 1)), 0.0);
    EXPECT_GT(glm::dot(n, glm::dvec3(1, 0, 1)), 0.0);
    EXPECT_NEAR(n.y, 0.0, 1e-7);
    for (std::size_t j = 0; j < roof->vertexCount(); ++j) {
      if (j != i && roof->positions[j] == roof->positions[i]) {
        EXPECT_EQ(roof->normals[j], roof->normals[i]) << "seam split the smooth normal";
        EXPECT_NE(roof->uvs[j], roof->uvs[i]);
      }
    }
  }
  EXPECT_EQ(ridge, 4);
}

TEST_F(ObjTest, DegenerateUvsFallBackWithAReason) {
  const Result<Mesh> r = loadObj(write("degenerate_uv.obj",
                                       "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                                       "vt 0.5 0.5\nvn 0 0 1\n"
                                       "f 1/1/1 2/1/1 3/1/1 4/1/1\n"));
  ASSERT_TRUE(r.ok()) << r.error();
  expectValidMesh(r.value());
  EXPECT_TRUE(hasWarning(r.value(), "4 of 4 vertices have degenerate texture coordinates"));
}

TEST_F(ObjTest, NegativeIndicesAndPolygons) {
  // A hexagon (ear clipping: 4 triangles) written with relative indices.
  std::string text;
  for (int i = 0; i < 6; ++i) {
    text += "v " + std::to_string(std::cos(i * glint::kPi / 3)) + " " +
            std::to_string(std::sin(i * glint::kPi / 3)) + " 0\n";
  }
  text += "f -6 -5 -4 -3 -2 -1\n";
  const Result<Mesh> r = parseObj(text, "hexagon");
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->triangleCount(), 4u);
  EXPECT_EQ(r->vertexCount(), 6u);
  expectValidMesh(r.value());
}

TEST_F(ObjTest, UnreadableFile) {
  const std::string missing = (dir_ / "missing.obj").string();
  const Result<Mesh> r = loadObj(missing);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.problems()[0].pointer, "");
  EXPECT_NE(r.problems()[0].message.find(missing), std::string::npos) << r.error();
  const Result<Mesh> dir = loadObj(dir_.string());
  ASSERT_FALSE(dir.ok());
  EXPECT_EQ(dir.problems()[0].pointer, "");
}

TEST_F(ObjTest, BrokenFilesNameTheLine) {
  struct Case {
    const char* text;
    const char* pointer;
    const char* message;
  };
  const Case cases[] = {
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 5\n", "/line/4", "vertex 5, which does not exist"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", "/line/4", "vertex 0"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", "/line/4", "vertex -4"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n", "/line/4", "texture coordinate 1"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//2 2//2 3//2\n", "/line/4", "normal 2"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", "/line/4", "not an index"},
      {"v 0 0 0\nv 1 abc 0\nv 0 1 0\nf 1 2 3\n", "/line/2", "'abc' is not a number"},
      {"v 0 0 0\r\nv 1 0\r\nv 0 1 0\r\nf 1 2 3\r\n", "/line/2", "needs 3 coordinates, has 2"},
      {"v 0 0 0\nv 1 0 0\nvn 0 0\n", "/line/3", "needs 3"},
  };
  for (const Case& c : cases) {
    const Result<Mesh> r = loadObj(write("broken.obj", c.text));
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_EQ(r.problems()[0].pointer, c.pointer) << c.text;
    EXPECT_NE(r.problems()[0].message.find(c.message), std::string::npos) << r.error();
  }
}

TEST_F(ObjTest, NonFiniteCoordinatesAreErrors) {
  for (const char* bad : {"nan", "NaN", "-nan", "inf", "-Infinity", "1e39", "1e400"}) {
    const std::string text =
        std::string("# comment\nv 0 0 0\nv 1 ") + bad + " 0\nv 0 1 0\nf 1 2 3\n";
    const Result<Mesh> r = loadObj(write("nan.obj", text));
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.problems()[0].pointer, "/line/3") << bad;
    EXPECT_NE(r.problems()[0].message.find("not finite"), std::string::npos) << r.error();
  }
  const Result<Mesh> badNormal = parseObj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn nan 0 1\nf 1 2 3\n");
  ASSERT_FALSE(badNormal.ok());
  EXPECT_EQ(badNormal.problems()[0].pointer, "/line/4");
  const Result<Mesh> badUv = parseObj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 inf\nf 1 2 3\n");
  ASSERT_FALSE(badUv.ok());
  EXPECT_EQ(badUv.problems()[0].pointer, "/line/4");
}

TEST_F(ObjTest, NoTrianglesIsAnError) {
  for (const char* text : {"", "# nothing\n", "v 0 0 0\nv 1 0 0\nv 0 1 0\n",
                           "v 0 0 0\nv 1 0 0\nf 1 2\n", "v 0 0 0\nv 1 0 0\nf 1 2 2\nf 1 1 1\n"}) {
    const Result<Mesh> r = loadObj(write("empty.obj", text));
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_EQ(r.problems()[0].pointer, "");
    EXPECT_NE(r.problems()[0].message.find("no triangles"), std::string::npos) << r.error();
  }
  // All vertices at one point: no extent to scale.
  const Result<Mesh> point = parseObj("v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n");
  ASSERT_FALSE(point.ok());
  EXPECT_NE(point.error().find("same point"), std::string::npos) << point.error();
}

TEST_F(ObjTest, DegenerateAndShortFacesAreDroppedWithWarnings) {
  const Result<Mesh> r = parseObj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 1 2\nf 1 2\n");
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->triangleCount(), 1u);
  EXPECT_TRUE(hasWarning(r.value(), "1 degenerate triangles dropped"));
  EXPECT_TRUE(hasWarning(r.value(), "fewer than 3 vertices skipped (the first at line 6)"));
}

TEST_F(ObjTest, TooManyTrianglesIsRefusedBeforeBuilding) {
  // One polygon with kMaxTriangles + 3 corners would triangulate into kMaxTriangles + 1.
  std::string text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf";
  text.reserve(text.size() + 2 * (kMaxTriangles + 3) + 1);
  for (std::size_t i = 0; i < kMaxTriangles + 3; ++i) text += " 1";
  text += "\n";
  const auto start = std::chrono::steady_clock::now();
  const Result<Mesh> r = parseObj(text);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.problems()[0].pointer, "/line/4");
  EXPECT_NE(r.error().find("10,000,000"), std::string::npos) << r.error();
  EXPECT_LT(seconds, 10.0);  // refused by the scan, not after parsing
}

TEST(ObjBunny, LoadsGlmarksBunnyWhenInstalled) {
  const std::string path = "/usr/share/glmark2/models/bunny.obj";
  if (!std::filesystem::exists(path)) {
    GTEST_SKIP() << path << " not installed (Debian package glmark2-data)";
  }
  const auto start = std::chrono::steady_clock::now();
  const Result<Mesh> r = loadObj(path);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(r.ok()) << r.error();
  const Mesh& m = r.value();
  std::cout << "bunny: " << m.triangleCount() << " triangles, " << m.vertexCount()
            << " vertices, loaded in " << ms << " ms\n";
  for (const std::string& w : m.warnings) std::cout << "  warning: " << w << "\n";
  EXPECT_EQ(m.name, "bunny");
  EXPECT_EQ(m.triangleCount(), 69666u);
  EXPECT_TRUE(hasWarning(m, "have no normal in the file"));
  EXPECT_TRUE(hasWarning(m, "have no texture coordinates"));
  // Arrays, finiteness, unit vectors and the unit sphere as for every mesh; winding against the
  // computed smooth normals is checked separately (a scanned mesh has a few folded triangles).
  ASSERT_EQ(m.normals.size(), m.vertexCount());
  double farthest = 0;
  std::size_t bad = 0;
  for (std::size_t i = 0; i < m.vertexCount(); ++i) {
    farthest = std::max(farthest, glm::length(d(m.positions[i])));
    if (!finite(m.positions[i]) || !finite(m.tangents[i]) ||
        std::fabs(glm::length(d(m.normals[i])) - 1.0) > kUnitTolerance ||
        std::fabs(glm::dot(d(m.normals[i]), d(m.tangents[i]))) > kUnitTolerance) {
      ++bad;
    }
  }
  EXPECT_EQ(bad, 0u);
  EXPECT_NEAR(farthest, 1.0, kSphereTolerance);
  std::size_t against = 0;
  for (std::size_t f = 0; f < m.indices.size(); f += 3) {
    const std::uint32_t a = m.indices[f], b = m.indices[f + 1], c = m.indices[f + 2];
    const glm::dvec3 face =
        glm::cross(d(m.positions[b]) - d(m.positions[a]), d(m.positions[c]) - d(m.positions[a]));
    const glm::dvec3 average = d(m.normals[a]) + d(m.normals[b]) + d(m.normals[c]);
    if (!(glm::dot(face, average) > 0)) ++against;
  }
  std::cout << "  triangles whose face normal opposes their vertex normals: " << against << "\n";
  EXPECT_LT(against, m.triangleCount() / 1000);
}

}  // namespace
}  // namespace glint::renderer
