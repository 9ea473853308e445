// Mesh vertex shader: world-space position, normal and tangent for the fragment shader.
// The mesh is drawn in world space (no model transform: meshes are centred in the unit sphere).

layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in vec3 aTangent;

uniform mat4 uClipFromWorld;

// The masked model view draws the mesh twice and shades where the depth is equal: both programs
// must place every vertex bit for bit alike (renderer.cpp, HighlightPasses).
invariant gl_Position;

out vec3 vPosition;
out vec3 vNormal;
out vec3 vTangent;

void main() {
  vPosition = aPosition;
  vNormal = aNormal;
  vTangent = aTangent;
  gl_Position = uClipFromWorld * vec4(aPosition, 1.0);
}
