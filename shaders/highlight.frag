// The highlight, shaded: the GLSL twin of core's HighlightEvaluator (core/src/evaluator.cpp).
// Every step names the core function it mirrors; docs/model.md has the math. Which code is
// compiled is chosen by the GLINT_* defines of renderer/src/feature_set.cpp (shaderDefines):
// one program per feature set, nothing a document does not use.

#if GLINT_VIEW_PREPASS
// The prepass marks, per pixel, whether the highlight pass must shade it (renderer.cpp).
#extension GL_ARB_shader_stencil_export : require
#endif

const float kPi = 3.14159265358979323846;
const float kTwoPi = 6.28318530717958647692;
const float kMinCurveRadius = 1e-3;     // polar_curve.h
const float kPlaneFrameEpsilon = 1e-5;  // frame.h
const float kHorizonFadeWidth = 0.02;   // evaluator.h
// highlight()'s bound on the plane radius is uMaxCurveRadius * kBoundMargin; the prepass marks
// with a wider one, so that a pixel the highlight pass could light is never left unmarked.
const float kBoundMargin = 1.001;
const float kPrepassBoundMargin = 1.01;

#if GLINT_VIEW_PLANE
in vec2 vPlane;
uniform vec3 uLocalLight;  // the light in the local frame (T, B, N): chooses the blend
#elif GLINT_FROM_SURFACES
// The model view shaded from its surfaces (renderer.h, renderUnderLights): a full-screen pass
// reads, at its own pixel, what the G-buffer view wrote there from the mesh's interpolated
// attributes (float32, so exactly the values the mesh pass's inputs would hold). main() fills
// these from the textures before anything reads them.
uniform sampler2D uSurfaceNormal;    // rgb the normal, a 1 where the mesh covers the pixel
uniform sampler2D uSurfaceTangent;   // rgb the tangent
uniform sampler2D uSurfacePosition;  // rgb the world position
vec3 vPosition;
vec3 vNormal;
vec3 vTangent;
uniform vec3 uEye;
#else
in vec3 vPosition;
in vec3 vNormal;
in vec3 vTangent;
uniform vec3 uEye;
#endif

#if GLINT_VIEW_GBUFFER
layout(location = 0) out vec4 outNormal;
layout(location = 1) out vec4 outTangent;
layout(location = 2) out vec4 outView;
layout(location = 3) out vec4 outPosition;
#else
layout(location = 0) out vec4 outColor;
#endif

// GLINT_LIGHTS: 1, or kMaxLights when the variant takes several (GLINT_LIGHT_COUNT is then the
// uniform uLightCount, 1 to kMaxLights).
uniform vec3 uLightDirection[GLINT_LIGHTS];  // unit, towards the light
uniform vec3 uLightColor[GLINT_LIGHTS];
#if GLINT_LIGHTS > 1
uniform int uLightCount;
#endif
uniform vec3 uDiffuse;
uniform vec3 uBackground;
uniform bool uEncodeSrgb;  // write sRGB-encoded values (8-bit frames) or linear (float targets)

// types.h scaledByLargest and safeNormalize: v divided by its largest component first, so that
// |v|^2 neither under- nor overflows (float32 squares overflow from 1.8e19 and underflow below
// 1e-19); the zero vector (no direction) gives +Z, as core's fallbacks do.
vec3 scaledByLargest(vec3 v) {
  float m = max(max(abs(v.x), abs(v.y)), abs(v.z));
  return m > 0.0 ? v / m : v;
}
vec3 safeNormalize(vec3 v) {
  v = scaledByLargest(v);
  return v == vec3(0.0) ? vec3(0.0, 0.0, 1.0) : normalize(v);
}

#if GLINT_HAS_HIGHLIGHT || GLINT_VIEW_PREPASS
// >= every d(theta) of every configuration: farther views are outside (gpu_data.h).
uniform float uMaxCurveRadius;

// The early outs of highlight() below, shared with the prepass so that both decide alike: the
// mirror direction r of the light about the unit normal n, and whether the highlight can be
// non-zero at all: the light above the horizon, the view in front of the sketching plane, and
// the plane radius sin(V, R) (known before the plane frame) within `bound`.
bool mayHighlight(vec3 n, vec3 light, vec3 view, float bound, out float nDotL, out vec3 r,
                  out float pz) {
  nDotL = dot(n, light);
  r = vec3(0.0);
  pz = 0.0;
  if (nDotL <= 0.0) return false;
  r = safeNormalize(2.0 * nDotL * n - light);
  pz = dot(view, r);
  if (pz <= 0.0) return false;
  return 1.0 - pz * pz < bound * bound;
}
#endif

// The G-buffer and the baseline draw no highlight: none of its data or code is compiled in.
#if GLINT_HAS_HIGHLIGHT
// The shader only reads its storage buffers, so depth can be tested before it runs (Mesa
// otherwise assumes a shader with buffers has side effects and tests depth afterwards).
layout(early_fragment_tests) in;
// ---- configurations ----------------------------------------------------------------------------
// GLINT_CONFIGS sizes the arrays: 1 (Single) or 3 (Canonical), where it is also the count, or
// kMaxConfigurations (General), where the count GLINT_CONFIG_COUNT is the uniform uConfigCount.
#if GLINT_BLEND_GENERAL
uniform int uConfigCount;
#endif

// ---- curve data --------------------------------------------------------------------------------
// Curve segments (gpu_data.h): uSegments[k * uPointCount + i] = power-basis coefficients of
// configuration k's segment i in its local parameter t; then uPointCount entries (angle_i, ...).
layout(std430, binding = 0) readonly buffer CurveBuffer { vec4 uSegments[]; };
uniform int uPointCount;
uniform vec2 uTangentRotation;  // (cos, sin) of Scene::tangentRotation
#if GLINT_CURVE_LUT
// uLut[k * uLutSize + j] = (d_k(2 pi j / K), the step to the next sample), unclamped.
layout(std430, binding = 1) readonly buffer LutBuffer { vec2 uLut[]; };
uniform int uLutSize;
#endif

// ---- layers ------------------------------------------------------------------------------------
// uLayers: RGBA16F array, slice k = configuration k: rgb colour, a intensity; GL_LINEAR with
// GL_REPEAT horizontally for polar slices is chosen per lookup (two samplers share the texture).
#if GLINT_COLOR_TEXTURED || GLINT_INTENSITY_TEXTURED
uniform sampler2DArray uLayersPolar;      // wrap S: repeat, T: clamp
uniform sampler2DArray uLayersCartesian;  // wrap S and T: clamp
#endif
// Per configuration: rgb colour, a intensity (a uniform layer's value, a described one's fill).
uniform vec4 uConstantLayer[GLINT_CONFIGS];
#if GLINT_ANY_POLAR && GLINT_ANY_CARTESIAN
uniform uint uCartesianMask;  // bit k: configuration k's layers are Cartesian
#endif
#if GLINT_COLOR_TEXTURED || GLINT_INTENSITY_TEXTURED || GLINT_DESCRIBED_LAYERS
// Per configuration (gpu_data.h layerSources): x its texture slice (-1: none); y, z where its
// colour and intensity come from: -1 the slice, -2 the constant, >= 0 the first vec4 of its
// gradients in uLayerParameters; w the colour's gradient count + 8 x the intensity's.
uniform ivec4 uLayerSource[GLINT_CONFIGS];
#endif

#if GLINT_DESCRIBED_LAYERS
// ---- described layers (core/gradient.h, layer_description.h) ----------------------------------
// Each gradient: vec4(kind 0 linear 1 radial 2 angular, stop count n, opacity, 0),
// vec4(start, end), then n x vec4(position, rgb) (layer_storage.h encodeLayerParameters).
layout(std430, binding = 2) readonly buffer LayerParameterBuffer { vec4 uLayerParameters[]; };

// gradientParameter: t at layer-space point p.
float gradientParameter(int kind, vec2 start, vec2 end, vec2 p) {
  vec2 axis = end - start;
  if (kind == 0) return dot(p - start, axis) / dot(axis, axis);
  if (kind == 1) return distance(p, start) / sqrt(dot(axis, axis));
  vec2 d = p - start;
  if (!(dot(d, d) > 0.0)) return 0.0;
  // wrapAngle of the angle from the axis, into [0, 2pi), over 2pi.
  float a = mod(atan(d.y, d.x) - atan(axis.y, axis.x), kTwoPi);
  return a >= kTwoPi ? 0.0 : a / kTwoPi;
}

// gradientColor: the stops at uLayerParameters[first .. first + count) at t, as the first stop's
// colour plus each segment's change times how far t has come through it (0 before it, 1 after
// it; a segment of zero length steps after its position). That is core's search for the segment
// holding t, without the early returns: a pixel block whose pixels lie in different segments
// runs the loop once instead of once per segment (llvmpipe runs both sides of a branch).
vec3 gradientColor(int first, int count, float t) {
  vec4 a = uLayerParameters[first];
  vec3 c = a.yzw;
  for (int i = first + 1; i < first + count; ++i) {
    vec4 b = uLayerParameters[i];
    float span = b.x - a.x;
    float f = span > 0.0 ? clamp((t - a.x) / span, 0.0, 1.0) : (t > b.x ? 1.0 : 0.0);
    c += (b.yzw - a.yzw) * f;
    a = b;
  }
  return c;
}

// evaluateDescription: the fill, then each gradient blended over it with its opacity. An
// intensity layer passes its fill in x and reads x (a stop's grey is its red).
vec3 describedLayer(vec3 fill, int offset, int count, vec2 p) {
  vec3 v = fill;
  for (int g = 0; g < count; ++g) {
    vec4 head = uLayerParameters[offset];
    vec4 ends = uLayerParameters[offset + 1];
    int stops = int(head.y);
    float t = gradientParameter(int(head.x), ends.xy, ends.zw, p);
    v += (gradientColor(offset + 2, stops, t) - v) * head.z;
    offset += 2 + stops;
  }
  return v;
}
#endif

// ---- blend -------------------------------------------------------------------------------------
#if GLINT_BLEND_CANONICAL
uniform int uCanonicalAxis[3];  // key k is local axis uCanonicalAxis[k] (0 T, 1 B, 2 N)
#elif GLINT_BLEND_GENERAL
uniform vec2 uKeyProjected[GLINT_CONFIGS];  // stereographic images of the keys (blend.h)
uniform int uTriangleCount;
uniform ivec3 uTriangles[32];
uniform int uHullEdgeCount;
uniform ivec2 uHullEdges[32];
// Keys closer than kKeyMergeAngle blend as one (blend.h): key k receives the weight of key
// uKeyGroup[k] (its group's first key, the one the triangles name) times uKeyShare[k].
uniform int uKeyGroup[GLINT_CONFIGS];
uniform float uKeyShare[GLINT_CONFIGS];
#endif

float weights[GLINT_CONFIGS];

// blend.h: liftAboveHorizon + stereographicFromDirection
vec2 stereographic(vec3 d) {
  d = safeNormalize(d);
  if (d.z < 0.0) {
    vec2 h = d.xy;
    float len = length(h);
    d = len > 1e-30 ? vec3(h / len, 0.0) : vec3(0.0, 0.0, 1.0);
  }
  return d.xy / (1.0 + d.z);
}

float orient(vec2 a, vec2 b, vec2 c) {
  vec2 u = b - a, v = c - a;
  return u.x * v.y - u.y * v.x;
}

#if GLINT_BLEND_GENERAL
// KeyBlender::generalWeights: the weights of the groups' first keys (0 for the others).
void groupWeights(vec3 localLight) {
  for (int k = 0; k < GLINT_CONFIG_COUNT; ++k) weights[k] = 0.0;
  if (uHullEdgeCount == 0) {  // every key in one group
    weights[0] = 1.0;
    return;
  }
  vec2 p = stereographic(localLight);
  for (int t = 0; t < uTriangleCount; ++t) {
    ivec3 tri = uTriangles[t];
    vec2 a = uKeyProjected[tri.x], b = uKeyProjected[tri.y], c = uKeyProjected[tri.z];
    float area = orient(a, b, c);
    float wa = orient(p, b, c) / area;
    float wb = orient(a, p, c) / area;
    float wc = 1.0 - wa - wb;
    const float kInside = -1e-6;  // float: a looser edge test than core's -1e-12
    if (wa >= kInside && wb >= kInside && wc >= kInside) {
      vec3 w = max(vec3(wa, wb, wc), 0.0);
      w /= (w.x + w.y + w.z);
      weights[tri.x] = w.x;
      weights[tri.y] = w.y;
      weights[tri.z] = w.z;
      return;
    }
  }
  // Outside the hull: its nearest point.
  float best = 1e30;
  ivec2 bestEdge = uHullEdges[0];
  float bestT = 0.0;
  for (int e = 0; e < uHullEdgeCount; ++e) {
    vec2 a = uKeyProjected[uHullEdges[e].x], b = uKeyProjected[uHullEdges[e].y];
    vec2 ab = b - a;
    float t = clamp(dot(p - a, ab) / dot(ab, ab), 0.0, 1.0);
    float d = distance(p, a + t * ab);
    if (d < best) {
      best = d;
      bestEdge = uHullEdges[e];
      bestT = t;
    }
  }
  weights[bestEdge.x] = 1.0 - bestT;
  weights[bestEdge.y] += bestT;
}
#endif

// KeyBlender::weights
void computeWeights(vec3 localLight) {
#if GLINT_BLEND_SINGLE
  weights[0] = 1.0;
#elif GLINT_BLEND_CANONICAL
  vec3 l = safeNormalize(localLight);
  vec3 sq = l * l;
  float inv = 1.0 / (sq.x + sq.y + sq.z);
  for (int k = 0; k < 3; ++k) weights[k] = sq[uCanonicalAxis[k]] * inv;
#else
  groupWeights(localLight);
  float grouped[GLINT_CONFIGS] = weights;
  for (int k = 0; k < GLINT_CONFIG_COUNT; ++k) weights[k] = grouped[uKeyGroup[k]] * uKeyShare[k];
#endif
}

// ---- the curve ---------------------------------------------------------------------------------

float angleOf(vec2 p) {  // types.h angleOf: atan2 in [0, 2pi)
  float a = atan(p.y, p.x);
  return a < 0.0 ? a + kTwoPi : a;
}

float angleAt(int i) { return uSegments[GLINT_CONFIG_COUNT * uPointCount + i].x; }

// locateSegment: segment index, local parameter t, and length h.
void locate(float theta, out int index, out float t, out float h) {
#if GLINT_UNIFORM_ANGLES
  h = kTwoPi / float(uPointCount);
  float scaled = theta / h;
  index = min(int(scaled), uPointCount - 1);
  t = clamp(scaled - float(index), 0.0, 1.0);
#else
  int lo = 0, hi = uPointCount;  // the last angle <= theta
  while (hi - lo > 1) {
    int mid = (lo + hi) / 2;
    if (angleAt(mid) <= theta) lo = mid; else hi = mid;
  }
  float a0 = angleAt(0);
  index = theta < a0 ? uPointCount - 1 : lo;
  float start = angleAt(index);
  float end = index + 1 < uPointCount ? angleAt(index + 1) : a0 + kTwoPi;
  float local = theta >= start ? theta - start : theta + kTwoPi - start;
  h = end - start;
  t = clamp(local / h, 0.0, 1.0);
#endif
}

// The blended curve radius d(theta), clamped (HighlightEvaluator::shadeOnPlane).
float curveRadius(float theta) {
#if GLINT_CURVE_LUT
  float x = theta / kTwoPi * float(uLutSize);
  int j0 = int(floor(x));
  float f = x - float(j0);
  j0 = min(j0, uLutSize - 1);
  float d = 0.0;
  for (int k = 0; k < GLINT_CONFIG_COUNT; ++k) {
    vec2 lut = uLut[k * uLutSize + j0];  // ("sample" is reserved in GLSL 4)
    d += weights[k] * (lut.x + lut.y * f);
  }
  return max(d, kMinCurveRadius);
#else
  int i0;
  float t, h;
  locate(theta, i0, t, h);  // h is folded into the coefficients
  // hermiteSegment, blended per configuration, in the power basis (one read per configuration).
  vec4 c = vec4(0.0);
  for (int k = 0; k < GLINT_CONFIG_COUNT; ++k) c += weights[k] * uSegments[k * uPointCount + i0];
  float d = c.x + t * (c.y + t * (c.z + t * c.w));
  return max(d, kMinCurveRadius);
#endif
}

// ---- the highlight on the plane ----------------------------------------------------------------

// Colour * intensity at plane point (r, theta) for the current weights; 0 outside the curve.
vec3 highlightOnPlane(float r, float theta) {
  float s = r / curveRadius(theta);
  if (!(s < 1.0)) return vec3(0.0);
  vec3 color = vec3(0.0);
  float intensity = 0.0;
#if GLINT_ANY_POLAR
  vec2 polar = vec2(theta / kTwoPi, s);  // layerFromTexture(polar): angle along, radius across
#endif
#if GLINT_ANY_CARTESIAN
  vec2 cartesian = vec2(0.5 + 0.5 * s * cos(theta), 0.5 + 0.5 * s * sin(theta));
#endif
  for (int k = 0; k < GLINT_CONFIG_COUNT; ++k) {
    float w = weights[k];
    if (w == 0.0) continue;
    vec4 layer = uConstantLayer[k];
#if GLINT_COLOR_TEXTURED || GLINT_INTENSITY_TEXTURED || GLINT_DESCRIBED_LAYERS
    ivec4 source = uLayerSource[k];
    // layerFromTexture: where this configuration's lookup lands in layer space.
#if GLINT_ANY_POLAR && GLINT_ANY_CARTESIAN
    bool isCartesian = ((uCartesianMask >> uint(k)) & 1u) != 0u;
    vec2 at = isCartesian ? cartesian : polar;
#elif GLINT_ANY_CARTESIAN
    vec2 at = cartesian;
#else
    vec2 at = polar;
#endif
#endif
#if GLINT_COLOR_TEXTURED || GLINT_INTENSITY_TEXTURED
    if (source.x >= 0) {
      vec4 fetched;
#if GLINT_ANY_POLAR && GLINT_ANY_CARTESIAN
      fetched = isCartesian ? texture(uLayersCartesian, vec3(at, float(source.x)))
                            : texture(uLayersPolar, vec3(at, float(source.x)));
#elif GLINT_ANY_CARTESIAN
      fetched = texture(uLayersCartesian, vec3(at, float(source.x)));
#else
      fetched = texture(uLayersPolar, vec3(at, float(source.x)));
#endif
#if GLINT_COLOR_TEXTURED
      if (source.y == -1) layer.rgb = fetched.rgb;
#endif
#if GLINT_INTENSITY_TEXTURED
      if (source.z == -1) layer.a = fetched.a;
#endif
    }
#endif
#if GLINT_DESCRIBED_LAYERS
    if (source.y >= 0) layer.rgb = describedLayer(layer.rgb, source.y, source.w & 7, at);
    if (source.z >= 0) layer.a = describedLayer(vec3(layer.a), source.z, source.w >> 3, at).x;
#endif
    color += w * layer.rgb;
    intensity += w * layer.a;
  }
  return color * intensity;
}

#if !GLINT_VIEW_PLANE
// HighlightEvaluator::highlight for world-space N, T, L, V.
vec3 highlight(vec3 normal, vec3 tangent, vec3 light, vec3 view) {
  vec3 n = safeNormalize(normal);
  float nDotL, pz;
  vec3 r;
  // A view outside every configuration's curve (gpu_data.h's bound, with 0.1% margin for float
  // rounding) is done.
  if (!mayHighlight(n, light, view, uMaxCurveRadius * kBoundMargin, nDotL, r, pz))
    return vec3(0.0);
  // withTangentRotation (Rodrigues about the normal), then makeLocalFrame: Gram-Schmidt, with
  // Duff et al.'s basis for a degenerate tangent.
  tangent = tangent * uTangentRotation.x + cross(n, tangent) * uTangentRotation.y +
            n * (dot(n, tangent) * (1.0 - uTangentRotation.x));
  tangent = scaledByLargest(tangent);
  vec3 projected = tangent - dot(tangent, n) * n;
  vec3 t;
  if (dot(projected, projected) > 1e-12 * dot(tangent, tangent) && dot(projected, projected) > 0.0) {
    t = safeNormalize(projected);
  } else {
    float sign = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (sign + n.z);
    float b = n.x * n.y * a;
    t = vec3(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
  }
  vec3 bt = cross(n, t);
  // makeSketchPlaneFrame
  vec3 txr = cross(t, r);
  float len2 = dot(txr, txr);
  vec3 x = len2 >= kPlaneFrameEpsilon * kPlaneFrameEpsilon ? txr * inversesqrt(len2)
                                                           : safeNormalize(cross(bt, r));
  vec3 y = cross(r, x);
  // planeCoordinates
  float px = dot(view, x), py = dot(view, y);
  float fade = smoothstep(0.0, kHorizonFadeWidth, nDotL) * smoothstep(0.0, kHorizonFadeWidth, pz);
  computeWeights(vec3(dot(light, t), dot(light, bt), nDotL));
  float radius = sqrt(px * px + py * py);
  float theta = radius > 0.0 ? angleOf(vec2(px, py)) : 0.0;
  return highlightOnPlane(radius, theta) * fade;
}
#endif

#endif  // GLINT_HAS_HIGHLIGHT

vec3 encode(vec3 linear) {
  if (!uEncodeSrgb) return linear;
  vec3 c = clamp(linear, 0.0, 1.0);
  return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), c));
}

void main() {
#if GLINT_VIEW_GBUFFER
  outNormal = vec4(vNormal, 1.0);
  outTangent = vec4(vTangent, 1.0);
  outView = vec4(safeNormalize(uEye - vPosition), 1.0);
  outPosition = vec4(vPosition, 1.0);
#elif GLINT_VIEW_PLANE
  float radius = length(vPlane);
  if (radius > 1.0) {
    outColor = vec4(encode(uBackground), 1.0);
    return;
  }
  computeWeights(uLocalLight);
  float theta = radius > 0.0 ? angleOf(vPlane) : 0.0;
  outColor = vec4(encode(highlightOnPlane(radius, theta)), 1.0);
#else
#if GLINT_FROM_SURFACES
  ivec2 pixel = ivec2(gl_FragCoord.xy);
  vec4 surfaceNormal = texelFetch(uSurfaceNormal, pixel, 0);
  // No mesh here: the target keeps its clear (the background, no stencil mark), as in the mesh pass.
  if (surfaceNormal.a == 0.0) discard;
  vNormal = surfaceNormal.xyz;
  vTangent = texelFetch(uSurfaceTangent, pixel, 0).xyz;
  vPosition = texelFetch(uSurfacePosition, pixel, 0).xyz;
#endif
  vec3 n = safeNormalize(vNormal);
  vec3 v = safeNormalize(uEye - vPosition);
  vec3 color = vec3(0.0);
#if GLINT_VIEW_PREPASS
  int marked = 0;
#endif
  for (int i = 0; i < GLINT_LIGHT_COUNT; ++i) {
    vec3 l = uLightDirection[i];
#if GLINT_VIEW_BASELINE
    // Blinn-Phong, the benchmark's yardstick: same mesh, same lights, no highlight model.
    vec3 hv = safeNormalize(l + v);
    float spec = pow(max(dot(n, hv), 0.0), 64.0) * step(0.0, dot(n, l));
    color += uLightColor[i] * (uDiffuse * max(dot(n, l), 0.0) + vec3(spec));
#elif GLINT_VIEW_PREPASS
    // What the model view writes where highlight() is zero for every light (the same sum,
    // without its zero term), and a mark where it may not be.
    float nDotL, pz;
    vec3 r;
    if (mayHighlight(n, l, v, uMaxCurveRadius * kPrepassBoundMargin, nDotL, r, pz)) marked = 1;
#if GLINT_DIFFUSE
    color += uLightColor[i] * (uDiffuse * max(dot(n, l), 0.0));
#endif
#else
    vec3 lit = highlight(vNormal, vTangent, l, v);
#if GLINT_DIFFUSE
    lit += uDiffuse * max(dot(n, l), 0.0);
#endif
    color += uLightColor[i] * lit;
#endif
  }
#if GLINT_VIEW_PREPASS
  gl_FragStencilRefARB = marked;
#endif
  outColor = vec4(encode(color), 1.0);
#endif
}
