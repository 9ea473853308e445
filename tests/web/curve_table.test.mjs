// The studio's curve (web/js/curve.js, the module the page loads) against core's own table of
// d(theta) (tests/data/polar_curve_table.json, written and checked by
// tests/core/curve_table_test.cpp), under node: no browser, no server. The browser tests draw
// their expectations with the same module (common.mjs re-exports it), so what they compare the
// studio against is the curve core evaluates, not a third copy of the formula.
//
// Tolerance 1e-12 in plane units: both sides evaluate the same cubic in doubles, but JavaScript
// and C++ may group the Hermite terms differently (a few ulps of radii under 1).
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

import { curveRadius } from '../../web/js/curve.js';

const here = path.dirname(fileURLToPath(import.meta.url));
const table = JSON.parse(fs.readFileSync(path.join(here, '..', 'data', 'polar_curve_table.json'), 'utf8'));
const kTolerance = 1e-12;

let checked = 0, worst = 0;
const failures = [];
for (const curve of table.curves) {
  for (const [theta, expected] of curve.samples) {
    const got = curveRadius(curve.angles, curve.points, theta);
    const error = Math.abs(got - expected);
    worst = Math.max(worst, error);
    if (!(error <= kTolerance)) failures.push(`${curve.name} at theta ${theta}: curve.js ${got}, core ${expected}`);
    checked += 1;
  }
}
assert(table.curves.length >= 4 && checked > 200, `the table holds only ${checked} samples`);
assert.deepEqual(failures, [], `web/js/curve.js disagrees with core:\n${failures.slice(0, 20).join('\n')}`);
console.log(`ok - web/js/curve.js matches core's table: ${checked} samples of ${table.curves.length} curves, largest difference ${worst.toExponential(2)}`);
