// libFuzzer target: the OBJ importer, as `POST /api/docs/{id}/mesh` runs it on an uploaded file
// (and `glint serve` again on every stored mesh at start).
//
// Feeds: the input as OBJ text to renderer::parseObj with the limits the REST route passes (the
// server's maxObjTriangles and maxObjVertices): its validating scan, then tinyobjloader,
// deduplication, unit-sphere scaling, normals and tangents.
// Checks: nothing crashes, leaks or trips ASan/UBSan; a failure has a problem whose pointer is ""
// or "/line/N"; a mesh keeps the promises of mesh.h: every per-vertex array has one entry per
// vertex, three indices per triangle, each < the vertex count, at most kMaxTriangles triangles,
// no triangle repeating a vertex, finite values, every position within the unit sphere, unit
// normals, and unit tangents orthogonal to their normal (to float precision).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include <glm/geometric.hpp>

#include "fuzz_util.h"
#include "glint/renderer/mesh.h"
#include "glint/server/session.h"

namespace fuzz = glint::fuzz;
namespace renderer = glint::renderer;

namespace {

bool finite(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

std::string show(const glm::vec3& v) {
  return "(" + std::to_string(v.x) + ", " + std::to_string(v.y) + ", " + std::to_string(v.z) + ")";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(fuzz::asText(data, size));
  const glint::server::Limits limits;
  glint::Result<renderer::Mesh> mesh = renderer::parseObj(
      text, "fuzz", renderer::ObjLimits{limits.maxObjTriangles, limits.maxObjVertices});
  if (!mesh) {
    GLINT_FUZZ_CHECK(!mesh.problems().empty(), "a failed import without a problem");
    for (const glint::Problem& p : mesh.problems())
      GLINT_FUZZ_CHECK(p.pointer.empty() || p.pointer.rfind("/line/", 0) == 0,
                       "unexpected pointer " + p.pointer);
    return 0;
  }
  const renderer::Mesh& m = mesh.value();
  const std::size_t n = m.positions.size();
  GLINT_FUZZ_CHECK(n > 0 && m.normals.size() == n && m.tangents.size() == n && m.uvs.size() == n,
                   "per-vertex arrays differ in length");
  GLINT_FUZZ_CHECK(!m.indices.empty() && m.indices.size() % 3 == 0, "not whole triangles");
  GLINT_FUZZ_CHECK(m.triangleCount() <= limits.maxObjTriangles, "too many triangles");
  for (std::size_t i = 0; i < m.indices.size(); i += 3) {
    const std::uint32_t a = m.indices[i], b = m.indices[i + 1], c = m.indices[i + 2];
    GLINT_FUZZ_CHECK(a < n && b < n && c < n, "an index beyond the vertices");
    GLINT_FUZZ_CHECK(a != b && b != c && a != c, "a triangle repeats a vertex");
  }
  for (std::size_t i = 0; i < n; ++i) {
    const glm::vec3 &p = m.positions[i], &nn = m.normals[i], &t = m.tangents[i];
    GLINT_FUZZ_CHECK(finite(p) && finite(nn) && finite(t) && std::isfinite(m.uvs[i].x) &&
                         std::isfinite(m.uvs[i].y),
                     "vertex " + std::to_string(i) + " is not finite");
    GLINT_FUZZ_CHECK(glm::length(p) <= 1.0f + 1e-5f,
                     "vertex " + std::to_string(i) + " " + show(p) + " outside the unit sphere");
    GLINT_FUZZ_CHECK(std::fabs(glm::length(nn) - 1.0f) < 1e-4f,
                     "normal " + std::to_string(i) + " " + show(nn) + " is not unit");
    GLINT_FUZZ_CHECK(std::fabs(glm::length(t) - 1.0f) < 1e-4f,
                     "tangent " + std::to_string(i) + " " + show(t) + " is not unit");
    GLINT_FUZZ_CHECK(
        std::fabs(glm::dot(t, nn)) < 1e-4f,
        "tangent " + std::to_string(i) + " " + show(t) + " not orthogonal to " + show(nn));
  }
  return 0;
}
