// The capture guide (phone): the camera picture with, for the chosen view, the template head
// (assets/ict/head.obj) as the server projects it for that azimuth, and a line for the top of
// the hair; "take photo" uploads the frame as NNN.jpg. Views still missing are marked.
// Without getUserMedia (a page on http:// from another machine is not a secure context; the
// studio's --https makes it one), the phone's own camera app is used through a file input.
import {api} from './api.js';

const $ = (id) => document.getElementById(id);
const NAMES = {
  0: 'front: the face looks into the camera',
  45: 'front-left: the camera at the subject’s left-front',
  90: 'left side: the camera at the subject’s left',
  135: 'back-left',
  180: 'back: the camera behind the head',
  225: 'back-right',
  270: 'right side: the camera at the subject’s right',
  315: 'front-right: the camera at the subject’s right-front',
};
// Guide layout, as fractions of the frame height: the head's top (where the hair-top line
// goes) and the crown-to-chin height.
export const HEAD_TOP = 0.16;
const HEAD_HEIGHT = 0.46;

const state = {
  views: [],
  view: '000',
  facing: 'environment',
  stream: null,
  guide: null,  // /api/guide.json: the template head seen from each azimuth
  drawn: null   // the outline last drawn, in canvas pixels (for tests)
};
window.captureGuide = state;

/** Canvas pixels of a guide polyline (u, v in cm: u to the right, v down from the crown). */
export function placeGuide(flat, w, h, chin) {
  const scale = (HEAD_HEIGHT * h) / chin;
  const pts = [];
  for (let i = 0; i + 1 < flat.length; i += 2)
    pts.push([w / 2 + flat[i] * scale, HEAD_TOP * h + flat[i + 1] * scale]);
  return pts;
}

function polyline(ctx, pts, closed) {
  ctx.beginPath();
  pts.forEach(([x, y], i) => (i ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
  if (closed) ctx.closePath();
  ctx.stroke();
}

/**
 * Draws the template head as the server projected it for azimuth `deg` (0 front, 90 the
 * subject's left side: the face points to the image's left), and the hair-top line at
 * the head's top. Returns the outline in canvas pixels (empty without guide data).
 */
export function drawGuide(ctx, w, h, deg, guide) {
  ctx.clearRect(0, 0, w, h);
  ctx.lineWidth = Math.max(2, h / 250);
  ctx.lineCap = 'round';
  ctx.lineJoin = 'round';

  ctx.strokeStyle = 'rgba(255, 220, 0, 0.95)';
  ctx.setLineDash([h / 60, h / 90]);
  ctx.beginPath();
  ctx.moveTo(w * 0.12, HEAD_TOP * h);
  ctx.lineTo(w * 0.88, HEAD_TOP * h);
  ctx.stroke();
  ctx.setLineDash([]);
  ctx.fillStyle = 'rgba(255, 220, 0, 0.95)';
  ctx.font = `${Math.round(h / 40)}px system-ui, sans-serif`;
  ctx.fillText('top of the hair', w * 0.12, HEAD_TOP * h - h / 100);

  const view = guide?.views.find((v) => v.azimuth === deg);
  let outline = [];
  if (view) {
    ctx.strokeStyle = 'rgba(255, 255, 255, 0.9)';
    outline = placeGuide(view.outline, w, h, guide.chin);
    polyline(ctx, outline, true);
    ctx.lineWidth = Math.max(1, h / 400);
    for (const f of view.features) polyline(ctx, placeGuide(f, w, h, guide.chin), false);
  }
  ctx.fillStyle = 'rgba(255, 255, 255, 0.95)';
  ctx.fillText(`${String(deg).padStart(3, '0')}°`, w * 0.04, h * 0.96);
  return outline;
}

async function refresh() {
  const cap = await api.capture();
  state.views = cap.views;
  $('missing').textContent =
      cap.missing.length ? `missing: ${cap.missing.join(' ')}` : 'all eight views taken';
  const box = $('view-buttons');
  box.replaceChildren();
  for (const v of cap.views) {
    const b = document.createElement('button');
    b.textContent = v.id;
    b.dataset.view = v.id;
    b.className = (v.photo ? 'done' : '') + (v.id === state.view ? ' active' : '');
    b.title = v.photo ? `${v.photo_file} taken (take again to replace)` : 'missing';
    b.addEventListener('click', () => select(v.id));
    box.append(b);
  }
  return cap;
}

function select(id) {
  state.view = id;
  for (const b of document.querySelectorAll('#view-buttons button'))
    b.classList.toggle('active', b.dataset.view === id);
  $('instructions').textContent = `${id}° — ${
      NAMES[Number(
          id)]}. Head inside the outline, top of the hair on the yellow line; the same distance and height for every view.`;
  redrawGuide();
}

function redrawGuide() {
  const v = $('video');
  const g = $('guide');
  const w = v.videoWidth || 720;
  const h = v.videoHeight || 960;
  g.width = w;
  g.height = h;
  state.drawn = {
    view: state.view,
    width: w,
    height: h,
    outline: drawGuide(g.getContext('2d'), w, h, Number(state.view), state.guide)
  };
}

async function startCamera() {
  if (state.stream)
    for (const t of state.stream.getTracks()) t.stop();
  if (!navigator.mediaDevices?.getUserMedia) return useFileInput();
  try {
    state.stream = await navigator.mediaDevices.getUserMedia({
      video: {facingMode: state.facing, width: {ideal: 1080}, height: {ideal: 1440}},
      audio: false
    });
  } catch (e) {
    $('cam-status').textContent = `no camera: ${e.message}`;
    return useFileInput();
  }
  const v = $('video');
  v.srcObject = state.stream;
  await new Promise(
      (r) => (v.readyState >= 1 ? r() : v.addEventListener('loadedmetadata', r, {once: true})));
  await v.play().catch(() => {});
  $('cam-status').textContent = '';
  redrawGuide();
  $('shoot').disabled = false;
  state.cameraReady = true;
}

/** Fallback: the phone's camera app through <input capture>. */
function useFileInput() {
  // Over plain http from another machine the page is not a secure context: say how to get
  // the live camera rather than leave the user guessing.
  $('cam-status').textContent = window.isSecureContext
      ? 'the browser gives this page no live camera: “take photo” opens the camera app'
      : 'no live camera over plain http: “take photo” opens the camera app (start the studio ' +
          'with --https for the live camera)';
  const input = document.createElement('input');
  input.type = 'file';
  input.accept = 'image/*';
  input.capture = 'environment';
  input.hidden = true;
  input.addEventListener('change', async () => {
    if (!input.files[0]) return;
    const bmp = await createImageBitmap(input.files[0]);  // EXIF orientation applied
    const c = document.createElement('canvas');
    c.width = bmp.width;
    c.height = bmp.height;
    c.getContext('2d').drawImage(bmp, 0, 0);
    await upload(c);
    input.value = '';
  });
  document.body.append(input);
  $('shoot').disabled = false;
  $('shoot').onclick = () => input.click();
  state.fileInput = true;
}

async function upload(canvas) {
  const view = state.view;
  $('status').textContent = `uploading ${view}.jpg…`;
  $('status').className = '';
  const blob = await new Promise((r) => canvas.toBlob(r, 'image/jpeg', 0.92));
  try {
    const r = await api.putPhoto(view, blob);
    $('status').textContent = `saved ${r.file} (${r.width} x ${r.height})`;
    const cap = await refresh();
    const next = cap.missing.find((m) => m > view) || cap.missing[0];
    select(next || view);
  } catch (e) {
    $('status').textContent = `not saved: ${e.message}`;
    $('status').className = 'error';
  }
}

async function shoot() {
  const v = $('video');
  if (!v.videoWidth || state.counting) return;
  // The self-timer: time to lift a selfie stick or step back after pressing.
  const seconds = Number($('timer').value);
  if (seconds > 0) {
    state.counting = true;
    const box = $('countdown');
    box.hidden = false;
    for (let t = seconds; t > 0; t--) {
      box.textContent = t;
      await new Promise((r) => setTimeout(r, 1000));
    }
    box.hidden = true;
    state.counting = false;
  }
  const c = document.createElement('canvas');
  c.width = v.videoWidth;
  c.height = v.videoHeight;
  c.getContext('2d').drawImage(v, 0, 0);
  await upload(c);
}

$('shoot').onclick = shoot;
$('switch').addEventListener('click', () => {
  state.facing = state.facing === 'environment' ? 'user' : 'environment';
  startCamera();
});
window.addEventListener('resize', redrawGuide);
try {
  state.guide = await api.guide();
} catch (e) {
  $('status').textContent = `no head outline: ${e.message}`;
  $('status').className = 'error';
}
const cap = await refresh();
select(cap.missing[0] || '000');
await startCamera();
window.captureReady = true;
