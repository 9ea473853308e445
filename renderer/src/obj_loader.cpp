// Wavefront OBJ import (mesh.h): a validating scan of the text, tinyobjloader for the parse and
// triangulation, then deduplication, unit-sphere normalisation, normals and tangents.
#include <tiny_obj_loader.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>

#include "glint/core/frame.h"
#include "glint/core/types.h"
#include "glint/renderer/mesh.h"

namespace glint::renderer {
namespace {

using glint::Vec2;
using glint::Vec3;

Problem lineProblem(std::size_t line, std::string message) {
  return Problem{"/line/" + std::to_string(line), std::move(message)};
}

/// "12,345" (warnings quote counts of up to millions). Built forwards, not with insert():
/// GCC 12 gives a false -Wrestrict on string::insert at -O2.
std::string withCommas(std::size_t n) {
  const std::string digits = std::to_string(n);
  std::string out;
  out.reserve(digits.size() + digits.size() / 3);
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return out;
}

bool isBlank(char c) {
  return c == ' ' || c == '\t' || c == '\v' || c == '\f';
}

/// Walks a line's whitespace-separated tokens, stopping at a '#' comment (lazily: a face line
/// may have millions of corners).
class Tokens {
 public:
  explicit Tokens(std::string_view line) : line_(line) {}
  std::optional<std::string_view> next() {
    while (pos_ < line_.size() && isBlank(line_[pos_])) ++pos_;
    if (pos_ >= line_.size() || line_[pos_] == '#') return std::nullopt;
    const std::size_t start = pos_;
    while (pos_ < line_.size() && !isBlank(line_[pos_])) ++pos_;
    return line_.substr(start, pos_ - start);
  }

 private:
  std::string_view line_;
  std::size_t pos_ = 0;
};

/// Parses a whole token as a number (from_chars: locale-independent; accepts "nan", "inf").
std::optional<double> parseNumber(std::string_view token) {
  if (token.size() > 1 && token.front() == '+' && token[1] != '-') token.remove_prefix(1);
  double value = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  // Out of range (1e400) is reported as such and later as not finite.
  if (ec == std::errc::result_out_of_range) return std::numeric_limits<double>::infinity();
  if (ec != std::errc() || end != token.data() + token.size()) return std::nullopt;
  return value;
}

std::optional<long long> parseIndex(std::string_view token) {
  if (token.size() > 1 && token.front() == '+') token.remove_prefix(1);
  long long value = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || end != token.data() + token.size()) return std::nullopt;
  return value;
}

/// Calls `visit(lineNumber, line)` for each line, splitting at "\n", "\r\n" and a lone "\r"
/// (tinyobjloader's safeGetline does the same, so line numbers agree with it).
template <typename Visit>
std::optional<Problem> forEachLine(std::string_view text, Visit&& visit) {
  std::size_t line = 1, start = 0;
  while (start <= text.size()) {
    std::size_t end = start;
    while (end < text.size() && text[end] != '\n' && text[end] != '\r') ++end;
    if (auto problem = visit(line, text.substr(start, end - start))) return problem;
    if (end >= text.size()) break;
    start = end + (text[end] == '\r' && end + 1 < text.size() && text[end + 1] == '\n' ? 2 : 1);
    ++line;
  }
  return std::nullopt;
}

struct ScanCounts {
  ObjLimits limits;
  std::size_t positions = 0;
  std::size_t normals = 0;
  std::size_t texcoords = 0;
  std::size_t triangles = 0;
  std::size_t shortFaces = 0;  ///< faces with fewer than 3 corners (tinyobjloader drops them)
  std::size_t firstShortFaceLine = 0;
};

/// Pass 1: counts v / vn / vt and checks that every coordinate is a finite float.
std::optional<Problem> scanCoordinates(std::string_view text, ScanCounts& counts) {
  constexpr double kFloatMax = std::numeric_limits<float>::max();
  return forEachLine(text, [&](std::size_t line, std::string_view s) -> std::optional<Problem> {
    Tokens t(s);
    const std::optional<std::string_view> keyword = t.next();
    if (!keyword) return std::nullopt;
    std::size_t need = 0;
    if (*keyword == "v") {
      need = 3;
      if (++counts.positions > counts.limits.maxPositions)
        return lineProblem(line, "more than " + withCommas(counts.limits.maxPositions) +
                                     " vertex positions (the most this mesh may have)");
    } else if (*keyword == "vn") {
      need = 3;
      ++counts.normals;
    } else if (*keyword == "vt") {
      need = 1;
      ++counts.texcoords;
    } else {
      return std::nullopt;
    }
    std::size_t have = 0;
    while (const std::optional<std::string_view> token = t.next()) {
      ++have;
      const std::optional<double> x = parseNumber(*token);
      if (!x) return lineProblem(line, "'" + std::string(*token) + "' is not a number");
      if (!std::isfinite(*x) || std::fabs(*x) > kFloatMax) {
        return lineProblem(line, "coordinate '" + std::string(*token) +
                                     "' is not finite (NaN, infinite or beyond float range)");
      }
    }
    if (have < need) {
      return lineProblem(line, "'" + std::string(*keyword) + "' needs " + std::to_string(need) +
                                   " coordinates, has " + std::to_string(have));
    }
    return std::nullopt;
  });
}

/// Pass 2: checks every face corner "v", "v/t", "v//n" or "v/t/n" against the counts of pass 1
/// (negative indices count back from the elements defined so far, as the OBJ format says) and
/// counts the triangles triangulation will make.
std::optional<Problem> scanFaces(std::string_view text, ScanCounts& counts) {
  std::size_t seenV = 0, seenVn = 0, seenVt = 0;
  return forEachLine(text, [&](std::size_t line, std::string_view s) -> std::optional<Problem> {
    Tokens t(s);
    const std::optional<std::string_view> keyword = t.next();
    if (!keyword) return std::nullopt;
    if (*keyword == "v") ++seenV;
    if (*keyword == "vn") ++seenVn;
    if (*keyword == "vt") ++seenVt;
    if (*keyword != "f") return std::nullopt;
    std::size_t corners = 0;
    while (const std::optional<std::string_view> corner = t.next()) {
      ++corners;
      // Up to three '/'-separated fields: position, texture coordinate, normal.
      std::string_view rest = *corner;
      for (int field = 0; field < 3; ++field) {
        const std::size_t slash = rest.find('/');
        const std::string_view f = rest.substr(0, slash);
        const bool last = slash == std::string_view::npos;
        if (!f.empty() || field == 0) {
          static constexpr const char* kNames[3] = {"vertex", "texture coordinate", "normal"};
          const std::size_t seen = field == 0 ? seenV : (field == 1 ? seenVt : seenVn);
          const std::size_t total =
              field == 0 ? counts.positions : (field == 1 ? counts.texcoords : counts.normals);
          const std::optional<long long> index = parseIndex(f);
          if (!index) {
            return lineProblem(line, "face corner '" + std::string(*corner) + "' is not an index");
          }
          // Positive: 1-based into the whole file; negative: relative to the last one defined.
          const long long resolved =
              *index > 0 ? *index : static_cast<long long>(seen) + *index + 1;
          if (*index == 0 || resolved < 1 || resolved > static_cast<long long>(total)) {
            return lineProblem(line, "face corner '" + std::string(*corner) + "' refers to " +
                                         kNames[field] + " " + std::to_string(*index) +
                                         ", which does not exist (the file has " +
                                         std::to_string(total) + ")");
          }
        }
        if (last) break;
        rest.remove_prefix(slash + 1);
      }
    }
    if (corners < 3) {
      if (counts.shortFaces++ == 0) counts.firstShortFaceLine = line;
      return std::nullopt;
    }
    counts.triangles += corners - 2;
    if (counts.triangles > counts.limits.maxTriangles) {
      return lineProblem(line, "more than " + withCommas(counts.limits.maxTriangles) +
                                   " triangles (the most this mesh may have)");
    }
    return std::nullopt;
  });
}

struct CornerKey {
  int position;
  int normal;
  int texcoord;
  bool operator==(const CornerKey&) const = default;
};
struct CornerKeyHash {
  std::size_t operator()(const CornerKey& k) const {
    std::size_t h = std::hash<int>()(k.position);
    h ^= std::hash<int>()(k.normal) + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    h ^= std::hash<int>()(k.texcoord) + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    return h;
  }
};

/// Drops tinyobjloader's warnings that the scan already reports or that concern materials
/// (which Glint does not use).
void forwardParserWarnings(const std::string& warning, std::vector<std::string>& out) {
  std::istringstream lines(warning);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.empty() || line == ".") continue;
    if (line.find("aterial") != std::string::npos || line.find("mtl") != std::string::npos ||
        line.find("Degenerated face") != std::string::npos) {
      continue;
    }
    out.push_back("tinyobjloader: " + line);
  }
}

}  // namespace

Result<Mesh> parseObj(const std::string& text, std::string name, const ObjLimits& limits) {
  // 1. Validating scan (line-numbered errors, size caps before anything is built).
  ScanCounts counts;
  counts.limits = limits;
  counts.limits.maxTriangles = std::min(counts.limits.maxTriangles, kMaxTriangles);
  if (auto problem = scanCoordinates(text, counts)) return *problem;
  if (auto problem = scanFaces(text, counts)) return *problem;
  if (counts.triangles == 0)
    return Problem{"", "the file has no triangles (no face with 3 or more vertices)"};

  // 2. Parse and triangulate.
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromString(text, std::string(), config)) {
    return Problem{"", "OBJ parse failed: " + reader.Error()};
  }
  Mesh mesh;
  mesh.name = std::move(name);
  forwardParserWarnings(reader.Warning(), mesh.warnings);
  if (counts.shortFaces > 0) {
    mesh.warnings.push_back(withCommas(counts.shortFaces) +
                            " faces with fewer than 3 vertices skipped (the first at line " +
                            std::to_string(counts.firstShortFaceLine) + ")");
  }
  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  const std::size_t positionCount = attrib.vertices.size() / 3;
  const std::size_t normalCount = attrib.normals.size() / 3;
  const std::size_t texcoordCount = attrib.texcoords.size() / 2;
  for (const std::vector<tinyobj::real_t>* values :
       {&attrib.vertices, &attrib.normals, &attrib.texcoords}) {
    for (tinyobj::real_t x : *values) {
      if (!std::isfinite(x)) return Problem{"", "a coordinate is not finite after parsing"};
    }
  }
  auto filePosition = [&](int i) {
    const auto k = static_cast<std::size_t>(i) * 3;
    return Vec3(attrib.vertices[k], attrib.vertices[k + 1], attrib.vertices[k + 2]);
  };

  // 3. Deduplicate corners by their (position, normal, uv) index triple; drop triangles that
  //    repeat a position (zero area whatever the coordinates).
  std::unordered_map<CornerKey, std::uint32_t, CornerKeyHash> vertexOf;
  vertexOf.reserve(counts.triangles * 2);
  std::vector<CornerKey> corners;  // the key of each output vertex
  std::size_t droppedTriangles = 0;
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    const std::vector<tinyobj::index_t>& idx = shape.mesh.indices;
    for (std::size_t f = 0; f + 2 < idx.size(); f += 3) {
      CornerKey key[3];
      for (int c = 0; c < 3; ++c) {
        const tinyobj::index_t& i = idx[f + static_cast<std::size_t>(c)];
        key[c] = {i.vertex_index, i.normal_index, i.texcoord_index};
        // The scan checked the indices; this guards against a parser that resolves differently.
        if (i.vertex_index < 0 || static_cast<std::size_t>(i.vertex_index) >= positionCount ||
            i.normal_index < -1 ||
            (i.normal_index >= 0 && static_cast<std::size_t>(i.normal_index) >= normalCount) ||
            i.texcoord_index < -1 ||
            (i.texcoord_index >= 0 &&
             static_cast<std::size_t>(i.texcoord_index) >= texcoordCount)) {
          return Problem{"", "a face refers to an element that does not exist"};
        }
      }
      if (key[0].position == key[1].position || key[1].position == key[2].position ||
          key[0].position == key[2].position) {
        ++droppedTriangles;
        continue;
      }
      for (const CornerKey& k : key) {
        const auto [it, inserted] =
            vertexOf.try_emplace(k, static_cast<std::uint32_t>(corners.size()));
        if (inserted) corners.push_back(k);
        mesh.indices.push_back(it->second);
      }
    }
  }
  if (droppedTriangles > 0) {
    mesh.warnings.push_back(withCommas(droppedTriangles) +
                            " degenerate triangles dropped (a vertex repeated)");
  }
  if (mesh.indices.empty()) {
    return Problem{"", "the file has no triangles (every face is degenerate)"};
  }
  if (mesh.triangleCount() > kMaxTriangles) {
    return Problem{"", "more than " + withCommas(kMaxTriangles) + " triangles"};
  }
  const std::size_t n = corners.size();

  // 4. Centre (bounding box of the used vertices) and scale into the unit sphere.
  Vec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  for (const CornerKey& k : corners) {
    const Vec3 p = filePosition(k.position);
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  const Vec3 centre = 0.5 * (lo + hi);
  double radius = 0;
  for (const CornerKey& k : corners) {
    radius = std::max(radius, glm::length(filePosition(k.position) - centre));
  }
  if (!(radius > 0.0) || !std::isfinite(radius)) {
    return Problem{"", "all vertices are at the same point (the mesh has no extent)"};
  }
  std::vector<Vec3> positions(n);
  for (std::size_t i = 0; i < n; ++i) {
    positions[i] = (filePosition(corners[i].position) - centre) / radius;
  }
  mesh.positions.resize(n);
  for (std::size_t i = 0; i < n; ++i) mesh.positions[i] = glm::vec3(positions[i]);
  // From here on the float positions are the geometry (what the GPU gets, what tests check).
  for (std::size_t i = 0; i < n; ++i) positions[i] = Vec3(mesh.positions[i]);

  // 5. Normals: the file's, else the area-weighted smooth normal of the position.
  std::vector<Vec3> normals(n);
  std::vector<char> needsNormal(n, 0);
  std::size_t missingNormals = 0, zeroNormals = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int ni = corners[i].normal;
    if (ni >= 0) {
      const auto k = static_cast<std::size_t>(ni) * 3;
      const Vec3 fileNormal(attrib.normals[k], attrib.normals[k + 1], attrib.normals[k + 2]);
      const double len2 = glm::dot(fileNormal, fileNormal);
      if (len2 > 1e-24) {
        normals[i] = fileNormal / std::sqrt(len2);
        continue;
      }
      ++zeroNormals;
    } else {
      ++missingNormals;
    }
    needsNormal[i] = 1;
  }
  if (missingNormals + zeroNormals > 0) {
    // Sum of (p1 - p0) x (p2 - p0) over the triangles around each file position, so that corners
    // sharing a position but not a uv (a texture seam) get the same normal.
    std::unordered_map<int, Vec3> smooth;
    for (std::size_t f = 0; f < mesh.indices.size(); f += 3) {
      const std::uint32_t a = mesh.indices[f], b = mesh.indices[f + 1], c = mesh.indices[f + 2];
      const Vec3 faceNormal = glm::cross(positions[b] - positions[a], positions[c] - positions[a]);
      for (std::uint32_t v : {a, b, c}) {
        if (needsNormal[v]) smooth[corners[v].position] += faceNormal;
      }
    }
    std::size_t noArea = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!needsNormal[i]) continue;
      const Vec3 sum = smooth[corners[i].position];
      if (glm::dot(sum, sum) > 1e-300) {
        normals[i] = glm::normalize(sum);
      } else {
        // Only zero-area triangles (or ones that cancel) around it: point away from the centre.
        normals[i] = glint::safeNormalize(positions[i], Vec3(0, 0, 1));
        ++noArea;
      }
    }
    if (missingNormals > 0) {
      mesh.warnings.push_back(
          withCommas(missingNormals) + " of " + withCommas(n) +
          " vertices have no normal in the file: area-weighted smooth normals computed");
    }
    if (zeroNormals > 0) {
      mesh.warnings.push_back(withCommas(zeroNormals) + " of " + withCommas(n) +
                              " vertices have a zero-length normal in the file: area-weighted "
                              "smooth normals used instead");
    }
    if (noArea > 0) {
      mesh.warnings.push_back(withCommas(noArea) + " of " + withCommas(n) +
                              " vertices touch only zero-area triangles: normal points away "
                              "from the mesh centre");
    }
  }
  mesh.normals.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    mesh.normals[i] = glm::vec3(normals[i]);
    normals[i] = Vec3(mesh.normals[i]);  // orthogonalise tangents against what is stored
  }

  // 6. Tangents, Lengyel 2001: per triangle dP/du = (t2 e1 - t1 e2) / (s1 t2 - s2 t1), summed
  //    per vertex, Gram-Schmidt against N; a fallback from the normal where there is none.
  mesh.uvs.assign(n, glm::vec2(0.0f));
  std::vector<Vec2> uvs(n, Vec2(0.0));
  for (std::size_t i = 0; i < n; ++i) {
    if (corners[i].texcoord < 0) continue;
    const auto k = static_cast<std::size_t>(corners[i].texcoord) * 2;
    uvs[i] = Vec2(attrib.texcoords[k], attrib.texcoords[k + 1]);
    mesh.uvs[i] = glm::vec2(uvs[i]);
  }
  std::vector<Vec3> dPdu(n, Vec3(0.0));
  for (std::size_t f = 0; f < mesh.indices.size(); f += 3) {
    const std::uint32_t a = mesh.indices[f], b = mesh.indices[f + 1], c = mesh.indices[f + 2];
    if (corners[a].texcoord < 0 || corners[b].texcoord < 0 || corners[c].texcoord < 0) continue;
    const Vec3 e1 = positions[b] - positions[a], e2 = positions[c] - positions[a];
    const Vec2 w1 = uvs[b] - uvs[a], w2 = uvs[c] - uvs[a];
    const double det = w1.x * w2.y - w2.x * w1.y;
    // Zero uv area (also relative to the uv edges: a sliver's dP/du is noise).
    if (!(std::fabs(det) > 1e-9 * (std::fabs(w1.x * w2.y) + std::fabs(w2.x * w1.y)))) continue;
    const Vec3 sdir = (w2.y * e1 - w1.y * e2) / det;
    if (!glint::isFinite(sdir)) continue;
    dPdu[a] += sdir;
    dPdu[b] += sdir;
    dPdu[c] += sdir;
  }
  mesh.tangents.resize(n);
  std::size_t noUv = 0, degenerateUv = 0;
  for (std::size_t i = 0; i < n; ++i) {
    // The same Gram-Schmidt and Duff et al. fallback the shading frame uses (core frame.h).
    const glint::LocalFrame frame = glint::makeLocalFrame(normals[i], dPdu[i]);
    if (frame.tangentFromFallback) ++(corners[i].texcoord < 0 ? noUv : degenerateUv);
    mesh.tangents[i] = glm::vec3(frame.tangent);
  }
  if (noUv > 0) {
    mesh.warnings.push_back(withCommas(noUv) + " of " + withCommas(n) +
                            " vertices have no texture coordinates: tangent built from the normal "
                            "alone (Duff et al. 2017)");
  }
  if (degenerateUv > 0) {
    mesh.warnings.push_back(withCommas(degenerateUv) + " of " + withCommas(n) +
                            " vertices have degenerate texture coordinates (zero-area uv "
                            "triangles, or dP/du along the normal): tangent built from the "
                            "normal alone (Duff et al. 2017)");
  }
  return mesh;
}

Result<Mesh> loadObj(const std::string& path) {
  std::error_code ec;
  const std::filesystem::path p(path);
  if (!std::filesystem::is_regular_file(p, ec)) {
    const bool exists = std::filesystem::exists(p, ec);
    return Problem{
        "", "cannot read '" + path +
                "': " + (exists ? std::string("not a regular file") : std::string("no such file"))};
  }
  std::ifstream in(p, std::ios::binary);
  if (!in) {
    return Problem{"", "cannot read '" + path + "': " + std::strerror(errno)};
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) {
    return Problem{"", "cannot read '" + path + "': " + std::strerror(errno)};
  }
  return parseObj(buffer.str(), p.stem().string());
}

}  // namespace glint::renderer
