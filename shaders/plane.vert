// Full-screen triangle for the sketching-plane view: vPlane covers [-1, 1]^2 (times the
// extent) across the viewport.

uniform float uPlaneExtent;

out vec2 vPlane;

void main() {
  const vec2 corners[3] = vec2[3](vec2(-1.0, -1.0), vec2(3.0, -1.0), vec2(-1.0, 3.0));
  vec2 c = corners[gl_VertexID];
  // The renderer reads frames back with row 0 on top by flipping Y in clip space (renderer.cpp);
  // the plane view flips too, so that +y of the plane is up in the picture.
  vPlane = vec2(c.x, -c.y) * uPlaneExtent;
  gl_Position = vec4(c, 0.0, 1.0);
}
