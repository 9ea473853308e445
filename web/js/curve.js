// The periodic polar Hermite curve of core/polar_curve.h, for drawing only: the studio never
// fits or shades (the server does), it only draws the curve the document holds. Same formula:
// d(theta) = h00 rho_i + h10 h tr_i + h01 rho_{i+1} + h11 h tl_{i+1}, clamped at 1e-3.
// And the warning shown while a stroke is drawn: starShaped follows core/fit.h's rule, so that
// it agrees with the fit report that comes after the stroke.

const TWO_PI = 2 * Math.PI;

export function wrapAngle(theta) {
  const t = theta % TWO_PI;
  return t < 0 ? t + TWO_PI : t;
}

/** Segment index and local parameter of theta among sorted periodic angles. */
export function locate(angles, theta) {
  const n = angles.length;
  const a = wrapAngle(theta);
  let i = n - 1;
  for (let k = 0; k < n; ++k) {
    if (angles[k] > a) { i = k - 1; break; }
  }
  if (i < 0) i = n - 1;
  const start = angles[i];
  const end = i + 1 < n ? angles[i + 1] : angles[0] + TWO_PI;
  const h = end - start;
  let local = a - start;
  if (local < 0) local += TWO_PI;
  return { index: i, t: Math.min(Math.max(local / h, 0), 1), h };
}

export function curveRadius(angles, points, theta) {
  const n = angles.length;
  const { index, t, h } = locate(angles, theta);
  const p0 = points[index];
  const p1 = points[(index + 1) % n];
  const t2 = t * t, t3 = t2 * t;
  const d = (2 * t3 - 3 * t2 + 1) * p0.radius + (t3 - 2 * t2 + t) * h * (p0.tangentRight ?? 0) +
            (-2 * t3 + 3 * t2) * p1.radius + (t3 - t2) * h * (p1.tangentLeft ?? 0);
  return Math.max(d, 1e-3);
}

/** Points along the curve as [x, y] in plane coordinates. */
export function sampleCurve(angles, points, count = 360) {
  const out = [];
  for (let k = 0; k <= count; ++k) {
    const theta = (TWO_PI * k) / count;
    const r = curveRadius(angles, points, theta);
    out.push([r * Math.cos(theta), r * Math.sin(theta)]);
  }
  return out;
}

/**
 * The stroke's hand jitter in plane units, as core's strokeJitter measures it (core/fit.h,
 * "Jitter"): the robust spread of each point's radius about the median radius of its 8
 * neighbours along the stroke. 0 for strokes under 12 points.
 */
export function strokeJitter(stroke) {
  const n = stroke.length;
  if (n < 12) return 0;
  const r = stroke.map(([x, y]) => Math.hypot(x, y));
  const deviations = [];
  const around = [];
  for (let i = 0; i < n; ++i) {
    // The 8 points around i, the window shifted inward at an end.
    const lo = Math.max(0, Math.min(i - 4, n - 9));
    around.length = 0;
    for (let j = lo; j < lo + 9; ++j) if (j !== i) around.push(r[j]);
    around.sort((a, b) => a - b);
    deviations.push(Math.abs(r[i] - (around[3] + around[4]) / 2));
  }
  deviations.sort((a, b) => a - b);
  return (1.4826 * deviations[Math.floor(n / 2)]) / Math.sqrt(1 + Math.PI / 16);
}

/**
 * Whether a stroke is star-shaped about the centre: its polar angle never turns back, by the
 * rule of core/fit.h ("Star shape"): a reversal counts only once the angle has gone back by more
 * than min(10 sigma / r, 0.5 rad) from the furthest it reached, sigma the stroke's jitter, so a
 * trembling hand is not a fold while a C or a Z still is. At least 0.02 rad: pointer positions
 * are whole pixels. A stroke under 12 points is not judged (its jitter cannot be measured yet).
 */
export function starShaped(stroke) {
  if (stroke.length < 12) return true;
  const sigma = strokeJitter(stroke);
  let direction = 0;
  let previous = Math.atan2(stroke[0][1], stroke[0][0]);
  let unwrapped = 0;
  let extreme = 0;
  for (let k = 1; k < stroke.length; ++k) {
    const [x, y] = stroke[k];
    const r = Math.hypot(x, y);
    if (r < 1e-4) return false;
    const a = Math.atan2(y, x);
    let step = a - previous;
    if (step > Math.PI) step -= TWO_PI;
    if (step < -Math.PI) step += TWO_PI;
    previous = a;
    unwrapped += step;
    const tolerance = Math.max(0.02, Math.min((10 * sigma) / r, 0.5));
    if (direction === 0) {
      if (Math.abs(unwrapped) > tolerance) {
        direction = Math.sign(unwrapped);
        extreme = unwrapped;
      }
      continue;
    }
    if ((unwrapped - extreme) * direction > 0) extreme = unwrapped;
    else if ((extreme - unwrapped) * direction > tolerance) return false;
  }
  return true;
}
