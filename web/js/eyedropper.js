// The eyedropper's reading of the page's mirror: a configuration's colour and intensity under a
// point of the colour area (layer space) or of the result on the plane (plane space). The 3D view
// asks the server instead (a `pick` answers the blended colour and intensity there).
//
// Plane to layer is core's toLayerSpace (core/src/paint.cpp): r and theta of the plane point,
// s = r / d(theta) through the configuration's own curve (1 on the outline), then polar
// (a, b) = (theta / 2pi, s) or Cartesian (a, b) = (0.5 + 0.5 s cos theta, 0.5 + 0.5 s sin theta).
// The texel read is the nearest one (the eyedropper takes a texel's value, it does not filter).

import { curveRadius, wrapAngle } from './curve.js';

/**
 * The layer point (a, b) of plane point [x, y] for configuration `config` of `highlight`, and s,
 * the point's radius over the curve's there: s > 1 is outside the highlight (no layer shows).
 */
export function layerPointOfPlane(highlight, config, [x, y]) {
  const r = Math.hypot(x, y);
  const theta = r > 0 ? wrapAngle(Math.atan2(y, x)) : 0;
  const s = r / curveRadius(highlight.angles, config.points, theta);
  const ab = config.parameterisation === 'polar'
    ? [theta / (2 * Math.PI), s]
    : [0.5 + 0.5 * s * Math.cos(theta), 0.5 + 0.5 * s * Math.sin(theta)];
  return { ab, s };
}

/**
 * The texel of `config`'s layers (n x n, the mirror's Float32Arrays, row 0 at b = 0) nearest
 * layer point [a, b]: {color: [r, g, b] linear, intensity}. A polar layer wraps in a (the angle),
 * everything else is clamped to the layer.
 */
export function layerTexel(n, config, [a, b]) {
  const clamp = (v) => Math.min(n - 1, Math.max(0, v));
  const across = config.parameterisation === 'polar' ? a - Math.floor(a) : Math.min(1, Math.max(0, a));
  const x = clamp(Math.floor(across * n));
  const y = clamp(Math.floor(Math.min(1, Math.max(0, b)) * n));
  const i = y * n + x;
  return { color: Array.from(config.color.subarray(3 * i, 3 * i + 3)), intensity: config.intensity[i] };
}
