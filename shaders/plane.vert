// Full-screen triangle for the sketching-plane view: vPlane covers [-1, 1]^2 (times the
// extent) across the viewport.

uniform float uPlaneExtent;

out vec2 vPlane;

void main() {
  const vec2 corners[3] = vec2[3](vec2(-1.0, -1.0), vec2(3.0, -1.0), vec2(-1.0, 3.0));
  vec2 c = corners[gl_VertexID];
  vPlane = c * uPlaneExtent;
  gl_Position = vec4(c, 0.0, 1.0);
}
