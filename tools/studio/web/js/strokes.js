// The stroke model of one view: a list of operations painted, in order, into an image of the
// photo's size in the segment node's colours (nodes/segment/README.md). Undo and redo move
// operations between two stacks; the PNG that is saved has exact palette colours only.

export const TOOLS = {
  rect: {
    label: 'Rectangle',
    color: [0, 255, 0],
    key: 'r',
    hint: 'drag a box around the hair; outside it is not hair'
  },
  hair: {label: 'Hair brush', color: [0, 0, 255], key: 'h', hint: 'paint over hair'},
  notHair:
      {label: 'Not-hair brush', color: [255, 0, 0], key: 'n', hint: 'paint over what is not hair'},
  hairShape: {
    label: 'Hair shape',
    color: [0, 255, 255],
    key: 'a',
    hint: 'outline a region: its filled convex hull is hair'
  },
  notHairShape: {
    label: 'Not-hair shape',
    color: [255, 255, 0],
    key: 's',
    hint: 'outline a region: its filled convex hull is not hair'
  },
  eraser: {label: 'Eraser', color: null, key: 'e', hint: 'remove strokes'},
};

const PALETTE = Object.values(TOOLS).filter((t) => t.color).map((t) => t.color);
const RECT_WIDTH = 3;

const css = (c) => `rgb(${c[0]},${c[1]},${c[2]})`;

/** Convex hull (Andrew's monotone chain) of [x, y] points, counter-clockwise. */
export function convexHull(points) {
  const p = [...points].sort((a, b) => a[0] - b[0] || a[1] - b[1]);
  if (p.length < 3) return p;
  const cross = (o, a, b) => (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
  const lower = [];
  for (const q of p) {
    while (lower.length >= 2 && cross(lower[lower.length - 2], lower[lower.length - 1], q) <= 0)
      lower.pop();
    lower.push(q);
  }
  const upper = [];
  for (let i = p.length - 1; i >= 0; i--) {
    const q = p[i];
    while (upper.length >= 2 && cross(upper[upper.length - 2], upper[upper.length - 1], q) <= 0)
      upper.pop();
    upper.push(q);
  }
  return lower.slice(0, -1).concat(upper.slice(0, -1));
}

/** Paints one operation into a 2D context of the photo's size. */
export function paintOp(ctx, op) {
  ctx.save();
  ctx.lineCap = 'round';
  ctx.lineJoin = 'round';
  if (op.tool === 'eraser') ctx.globalCompositeOperation = 'destination-out';
  const color = op.tool === 'eraser' ? 'rgb(0,0,0)' : css(TOOLS[op.tool].color);
  ctx.strokeStyle = color;
  ctx.fillStyle = color;
  const pts = op.points;
  if (op.tool === 'rect') {
    const [a, b] = [pts[0], pts[pts.length - 1]];
    ctx.lineWidth = RECT_WIDTH;
    ctx.strokeRect(
        Math.min(a[0], b[0]), Math.min(a[1], b[1]), Math.abs(b[0] - a[0]), Math.abs(b[1] - a[1]));
  } else if (op.tool === 'hairShape' || op.tool === 'notHairShape') {
    const hull = convexHull(pts);
    if (hull.length >= 3) {
      ctx.beginPath();
      ctx.moveTo(hull[0][0], hull[0][1]);
      for (const q of hull.slice(1)) ctx.lineTo(q[0], q[1]);
      ctx.closePath();
      ctx.fill();
    } else {
      ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.moveTo(pts[0][0], pts[0][1]);
      for (const q of pts) ctx.lineTo(q[0], q[1]);
      ctx.stroke();
    }
  } else {
    ctx.lineWidth = op.size;
    ctx.beginPath();
    ctx.moveTo(pts[0][0], pts[0][1]);
    if (pts.length === 1) ctx.lineTo(pts[0][0] + 0.01, pts[0][1]);  // a dab
    for (const q of pts.slice(1)) ctx.lineTo(q[0], q[1]);
    ctx.stroke();
  }
  ctx.restore();
}

/**
 * Snaps RGBA pixels to the palette: alpha below 128, and colours farther than the segment
 * node's palette threshold (100) from every palette colour (the black of a stroke image
 * painted on black, blends), become transparent black; the rest the nearest palette colour,
 * opaque (antialiased edges would otherwise be colours the segment node does not know).
 */
export function snapToPalette(data) {
  for (let i = 0; i < data.length; i += 4) {
    if (data[i + 3] < 128) {
      data[i] = data[i + 1] = data[i + 2] = data[i + 3] = 0;
      continue;
    }
    let best = PALETTE[0];
    let bestD = Infinity;
    for (const c of PALETTE) {
      const d = (data[i] - c[0]) ** 2 + (data[i + 1] - c[1]) ** 2 + (data[i + 2] - c[2]) ** 2;
      if (d < bestD) [best, bestD] = [c, d];
    }
    if (bestD > 100 * 100) {
      data[i] = data[i + 1] = data[i + 2] = data[i + 3] = 0;
      continue;
    }
    data[i] = best[0];
    data[i + 1] = best[1];
    data[i + 2] = best[2];
    data[i + 3] = 255;
  }
  return data;
}

export class StrokeDocument {
  constructor(width, height) {
    this.width = width;
    this.height = height;
    this.base = null;  // strokes loaded from the capture (an image), painted first
    this.ops = [];
    this.undone = [];
    this.savedLength = 0;
  }
  push(op) {
    this.ops.push(op);
    this.undone = [];
  }
  undo() {
    if (this.ops.length) this.undone.push(this.ops.pop());
  }
  redo() {
    if (this.undone.length) this.ops.push(this.undone.pop());
  }
  get canUndo() {
    return this.ops.length > 0;
  }
  get canRedo() {
    return this.undone.length > 0;
  }
  clear() {
    // Clearing is an operation too, so it can be undone: an eraser over everything.
    this.push({
      tool: 'eraser',
      size: 4 * Math.max(this.width, this.height),
      points: [[this.width / 2, this.height / 2]]
    });
  }
  /** Takes strokes saved before (an image of any size) as the base, palette pixels only. */
  setBase(image) {
    const c = document.createElement('canvas');
    c.width = this.width;
    c.height = this.height;
    const ctx = c.getContext('2d', {willReadFrequently: true});
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(image, 0, 0, this.width, this.height);
    const img = ctx.getImageData(0, 0, this.width, this.height);
    snapToPalette(img.data);
    ctx.putImageData(img, 0, 0);
    this.base = c;
  }
  /** Paints everything (base, then the operations) into ctx. */
  render(ctx, extra = null) {
    ctx.clearRect(0, 0, this.width, this.height);
    if (this.base) ctx.drawImage(this.base, 0, 0, this.width, this.height);
    for (const op of this.ops) paintOp(ctx, op);
    if (extra) paintOp(ctx, extra);
  }
  /** The PNG to save: palette colours on transparent black. */
  async toPng() {
    const c = document.createElement('canvas');
    c.width = this.width;
    c.height = this.height;
    const ctx = c.getContext('2d', {willReadFrequently: true});
    this.render(ctx);
    const img = ctx.getImageData(0, 0, this.width, this.height);
    snapToPalette(img.data);
    ctx.putImageData(img, 0, 0);
    return new Promise((resolve) => c.toBlob(resolve, 'image/png'));
  }
}
