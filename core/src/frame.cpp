#include "glint/core/frame.h"

#include <cmath>

#include <glm/geometric.hpp>

namespace glint {

Vec3 tangentFromNormal(Vec3 n) {
  // Duff, Burgess, Christensen, Hery, Kensler, Liani, Villemin, "Building an Orthonormal Basis,
  // Revisited", JCGT 6(1), 2017, listing 3. copysign makes it exact for n.z = -0.0 too.
  const double sign = std::copysign(1.0, n.z);
  const double a = -1.0 / (sign + n.z);
  const double b = n.x * n.y * a;
  return {1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x};
}

}  // namespace glint
