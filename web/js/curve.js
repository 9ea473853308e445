// The periodic polar Hermite curve of core/polar_curve.h, for drawing only: the studio never
// fits or shades (the server does), it only draws the curve the document holds. Same formula:
// d(theta) = h00 rho_i + h10 h tr_i + h01 rho_{i+1} + h11 h tl_{i+1}, clamped at 1e-3.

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

/** Whether a stroke is star-shaped about the centre: its polar angle never turns back. */
export function starShaped(stroke) {
  if (stroke.length < 3) return true;
  let direction = 0;
  let previous = Math.atan2(stroke[0][1], stroke[0][0]);
  for (let k = 1; k < stroke.length; ++k) {
    const [x, y] = stroke[k];
    if (Math.hypot(x, y) < 1e-4) return false;
    const a = Math.atan2(y, x);
    let step = a - previous;
    if (step > Math.PI) step -= TWO_PI;
    if (step < -Math.PI) step += TWO_PI;
    if (Math.abs(step) > 1e-3) {
      const sign = Math.sign(step);
      if (direction !== 0 && sign !== direction && Math.abs(step) > 0.02) return false;
      direction = direction || sign;
    }
    previous = a;
  }
  return true;
}
