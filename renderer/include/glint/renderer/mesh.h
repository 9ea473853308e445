// Triangle meshes for the renderer: the procedural shapes of the studio (sphere, torus, vase,
// plane) and Wavefront OBJ import. This half of the renderer has no GL in it: a Mesh is plain
// arrays that the GL half uploads as they are (one vertex = position, normal, tangent, uv).
//
// Conventions, shared by every mesh this file makes:
//
//  * World axes: +Y up, the default camera on +Z looking at the origin (core's Camera with yaw = 0,
//    pitch = 0). Surfaces of revolution (sphere, torus, vase) turn about +Y.
//  * Unit sphere: every mesh is centred at the origin and scaled uniformly so that its farthest
//    vertex lies at distance 1. A camera that frames the unit sphere therefore frames any mesh,
//    and uniform scaling leaves normals unchanged. "Centred": an OBJ's bounding-box centre is
//    moved to the origin; a procedural shape is centred analytically (its bounding box is
//    centred too unless a resolution too coarse to be symmetric, e.g. 3 columns, is asked for).
//  * Winding: triangles are counter-clockwise seen from outside, i.e. the front face of OpenGL's
//    default glFrontFace(GL_CCW). For a triangle (p0, p1, p2) the geometric normal
//    (p1 - p0) x (p2 - p0) points the same way as its vertex normals (outwards).
//  * Normals are unit and point outwards. Procedural meshes have analytic normals; OBJ files keep
//    theirs or get area-weighted smooth normals (below).
//  * Tangents are unit, orthogonal to the normal (to float precision; the shader
//    re-orthogonalises, docs/model.md "Frames": Gram-Schmidt against N) and point along +u, the
//    direction in which the first texture coordinate grows: T = normalize(dP/du - (dP/du . N) N).
//    The bitangent is not stored: the model uses B = N x T. For the procedural meshes (u, v) is
//    right-handed about N (dP/du x dP/dv points along N), so B = N x T is the +v direction.
//  * Texture coordinates (u, v) lie in [0, 1]^2, v growing upwards (OpenGL's convention).
//
// Index type: 32-bit (GL_UNSIGNED_INT). The triangle count is capped at kMaxTriangles.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "glint/core/result.h"

namespace glint::renderer {

/// Most triangles a mesh may have (an OBJ with more is refused; 10 million triangles need about
/// 600 MB of vertex data). The paper's timing used 35,000.
inline constexpr std::size_t kMaxTriangles = 10'000'000;

/// Bounds for the resolution arguments of the procedural meshes (out-of-range values are clamped
/// and noted in Mesh::warnings). 2048 keeps every shape under kMaxTriangles.
inline constexpr int kMinProceduralResolution = 3;
inline constexpr int kMaxProceduralResolution = 2048;

/// An indexed triangle mesh. All per-vertex arrays have the same length; `indices` holds three
/// entries per triangle, each < positions.size().
struct Mesh {
  std::string name;
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;   ///< unit, outwards
  std::vector<glm::vec3> tangents;  ///< unit, orthogonal to the normal, along +u
  std::vector<glm::vec2> uvs;
  std::vector<std::uint32_t> indices;
  /// What was repaired or approximated while building the mesh (fallback tangents, recomputed
  /// normals, dropped faces, clamped arguments), one sentence each. Empty for a clean mesh.
  std::vector<std::string> warnings;

  std::size_t vertexCount() const { return positions.size(); }
  std::size_t triangleCount() const { return indices.size() / 3; }
};

// --- Procedural meshes ---------------------------------------------------------------------------
//
// The three surfaces of revolution are built by one lathe: a profile curve (r(s), y(s)) in the
// half plane r >= 0, sampled at rows s_0..s_n, is revolved about +Y:
//
//   P(s, phi) = (r(s) sin phi, y(s), r(s) cos phi),   phi = 2 pi u,  u in [0, 1]
//   dP/dphi   = r(s) (cos phi, 0, -sin phi)           -> T = (cos phi, 0, -sin phi)
//   N(s, phi) = (n_r sin phi, n_y, n_r cos phi),      (n_r, n_y) = normalize(y'(s), -r'(s))
//
// phi = 0 is the +Z side facing the default camera, where T = +X. The profile is walked
// counter-clockwise around the solid's cross-section (the solid on its left, e.g. upwards on the
// outside), which makes (n_r, n_y), the right-hand normal of the walk, point outwards, and
// dP/du x dP/dv point along N. Quads (u_j, v_i) (u_j+1, v_i) (u_j+1, v_i+1) (u_j, v_i+1) are split
// into the two counter-clockwise triangles (0, 1, 2) and (0, 2, 3). A profile point on the axis (r
// = 0) is a pole: its row holds one vertex per column (u at the column's middle, tangent the
// longitude direction of that middle, so the tangent is defined there too) and its quads become
// single triangles. The column u = 1 repeats u = 0 (a texture seam; positions and normals agree
// there).

/// UV sphere of radius 1. `segments` columns around +Y, `rings` bands from the south pole (v = 0)
/// to the north pole (v = 1): 2 * segments * (rings - 1) triangles, 34,848 by default (the
/// paper's timing used 35,000). Normal = position; tangent = normalize(dP/du), the longitude
/// direction (cos phi, 0, -sin phi), also at the poles.
Mesh makeSphere(int segments = 132, int rings = 133);

/// Torus about +Y: tube centre at distance `majorRadius` from the axis, tube radius
/// `minorRadius`. u goes around the axis (`major` columns), v around the tube (`minor` rows,
/// starting at the outer equator and going up first). 2 * major * minor triangles. Scaled into
/// the unit sphere when majorRadius + minorRadius != 1 (the defaults touch it exactly). A tube
/// radius outside [0.01, 0.99] x majorRadius is clamped into it (at majorRadius and beyond the
/// tube meets the axis and the torus has no well-defined outside); a major radius that is not a
/// positive number becomes 0.7. Both are noted in Mesh::warnings.
Mesh makeTorus(int major = 128, int minor = 64, double majorRadius = 0.7, double minorRadius = 0.3);

/// A closed lathe vase like the paper's Figures 8 and 9. The outer wall is radius(h), a smooth
/// function of the height with a foot, a belly, a narrow neck and a flared lip (sum of Gaussian
/// bumps, see vaseOuterRadius). The profile is one closed-to-the-axis curve: bottom disk from the
/// axis, rounded foot, outer wall, rounded lip (a half circle), inner wall (the outer wall offset
/// inwards by the wall thickness along its normal), a rounded inner corner and the inner floor
/// back to the axis. Every joint is tangent-continuous, so normals are continuous everywhere;
/// the mesh is watertight (after welding the u seam). The cavity reaches down to the belly
/// (h = 0.3). Rows are spread by arc length (`rings` bands in all, at least 24, each piece a few);
/// `segments` columns. 2 * segments * (rings - 1) triangles: 32,512 by default.
Mesh makeVase(int segments = 128, int rings = 128);

/// The vase's outer radius at height parameter h in [0, 1] (before the unit-sphere scaling, in
/// units where the vase is 1.6 high) and its derivative d radius / d h. Exposed for tests.
struct VaseProfilePoint {
  double radius = 0;
  double slope = 0;  ///< d radius / d h
};
VaseProfilePoint vaseOuterRadius(double h);

/// One row of a lathe profile, as makeVase samples it (exposed so tests can check the curve).
struct ProfileSample {
  double r = 0;        ///< distance from the axis (>= 0; exactly 0 at a pole)
  double y = 0;        ///< height
  double normalR = 0;  ///< outward unit normal in the (r, y) half plane
  double normalY = 0;
  double v = 0;  ///< texture coordinate (arc-length fraction along the profile)
};
/// The vase's profile (before scaling), from the bottom pole to the inner floor's pole.
std::vector<ProfileSample> vaseProfile(int rings = 128);

/// Square of side sqrt(2) in the XY plane facing +Z (corners on the unit circle), split into
/// `divisions` x `divisions` quads: normal +Z, tangent +X, uv = (x, y) mapped onto [0, 1]^2.
Mesh makePlane(int divisions = 1);

/// The procedural mesh of that name with default resolution: "sphere", "torus", "vase",
/// "plane" (Scene::mesh); nullopt for any other name.
std::optional<Mesh> makeProceduralMesh(std::string_view name);

// --- OBJ import ----------------------------------------------------------------------------------
//
// Parsing is done by tinyobjloader; loadObj adds, in order:
//  1. A scan of the text that rejects, with the pointer "/line/<n>" (1-based line number):
//     a non-finite or out-of-float-range coordinate in v, vn or vt (NaN, inf, 1e39), a number
//     that does not parse, a face index that is 0 or refers to a vertex that does not exist,
//     and more triangles or positions than ObjLimits allows (counted before the mesh is built).
//  2. Triangulation (tinyobjloader: quads split along the shorter diagonal, larger polygons by ear
//     clipping); triangles that repeat a position index are dropped (with a warning).
//  3. Vertex deduplication: one output vertex per distinct (position, normal, uv) index triple.
//  4. Centring and uniform scaling into the unit sphere (see above); zero extent is an error.
//  5. Normals: given ones are normalised. Corners without a normal (or a zero one) get the
//     area-weighted smooth normal of their position, sum over the triangles around that
//     position of (p1 - p0) x (p2 - p0) (twice the area times the unit face normal), so that a
//     texture seam does not split the shading.
//  6. Tangents by Lengyel's method ("Computing Tangent Space Basis Vectors for an Arbitrary
//     Mesh", 2001): for each triangle with edges e1 = p1 - p0, e2 = p2 - p0 and uv differences
//     (s1, t1), (s2, t2), dP/du = (t2 e1 - t1 e2) / (s1 t2 - s2 t1); summed per vertex, then
//     Gram-Schmidt against the normal. A vertex without uv, or whose uv triangles are all
//     degenerate (zero uv area) or whose dP/du lies along N, takes the tangent of Duff et al. 2017
//     from its normal alone (glint::tangentFromNormal); Mesh::warnings says how many and why.
//
// Errors: pointer "" for an unreadable file, a parse failure, no triangles, zero extent.
// Materials (mtllib, usemtl), groups, lines and points are ignored.

/// Reads and imports an OBJ file. Mesh::name is the file's name without directory or extension.
Result<Mesh> loadObj(const std::string& path);

/// What an OBJ may hold, checked by the scan before tinyobjloader allocates anything (a server
/// passes tighter ones: an upload's size in memory is about 100 bytes per triangle).
struct ObjLimits {
  std::size_t maxTriangles = kMaxTriangles;  ///< after triangulation; never above kMaxTriangles
  std::size_t maxPositions = kMaxTriangles;  ///< "v" lines
};

/// Imports OBJ text held in memory (e.g. an upload); `name` becomes Mesh::name.
Result<Mesh> parseObj(const std::string& text, std::string name = "obj",
                      const ObjLimits& limits = {});

}  // namespace glint::renderer
