// The stroke model's pure parts, without a browser: convex hulls and the palette snap that
// makes saved strokes exact segment-node colours.
import assert from 'node:assert/strict';
import {test} from 'node:test';

import {convexHull, snapToPalette, TOOLS} from '../js/strokes.js';

test('convex hull drops inner and collinear points, counter-clockwise from the lowest x', () => {
  const pts = [[0, 0], [4, 0], [4, 4], [0, 4], [2, 2], [2, 0], [1, 3]];
  assert.deepEqual(convexHull(pts), [[0, 0], [4, 0], [4, 4], [0, 4]]);
  assert.deepEqual(convexHull([[1, 1], [3, 3]]), [[1, 1], [3, 3]]);
});

test('palette snap: exact colours, opaque; far colours and low alpha become transparent', () => {
  const px = Uint8ClampedArray.from([
    10, 5, 240, 200,   // near blue, opaque enough -> hair blue
    250, 250, 10, 255,  // near yellow
    0, 0, 255, 100,     // blue but mostly transparent -> nothing
    0, 0, 0, 255,       // black (a stroke image painted on black) -> nothing
    128, 0, 128, 255,   // a blend of red and blue: near neither -> nothing
    20, 230, 20, 255,   // near green
  ]);
  snapToPalette(px);
  assert.deepEqual(Array.from(px), [
    0, 0, 255, 255, 255, 255, 0, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 0, 255,
  ]);
});

test('the tools use the segment node palette', () => {
  assert.deepEqual(TOOLS.hair.color, [0, 0, 255]);
  assert.deepEqual(TOOLS.notHair.color, [255, 0, 0]);
  assert.deepEqual(TOOLS.hairShape.color, [0, 255, 255]);
  assert.deepEqual(TOOLS.notHairShape.color, [255, 255, 0]);
  assert.deepEqual(TOOLS.rect.color, [0, 255, 0]);
  assert.equal(TOOLS.eraser.color, null);
});
