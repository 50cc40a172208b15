// The capture guide (phone): the camera picture with, for the chosen view, a template head
// outline turned to that azimuth and a line for the top of the hair; "take photo" uploads
// the frame as NNN.jpg. Views still missing are marked. Without getUserMedia (a page on
// http:// from another machine is not a secure context), the phone's own camera app is used
// through a file input.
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
// Guide layout, as fractions of the frame height.
export const HAIR_TOP = 0.16;
const HEAD_TOP = 0.22;
const HEAD_HEIGHT = 0.46;  // crown to chin

const state = {
  views: [],
  view: '000',
  facing: 'environment',
  stream: null
};
window.captureGuide = state;

/**
 * Draws the template head at azimuth `deg` (0 front, 90 the subject's left side, as the
 * capture convention: at 90 the face points to the image's left) and the hair-top line.
 */
export function drawGuide(ctx, w, h, deg) {
  const a = (deg * Math.PI) / 180;
  const s = Math.sin(a);
  const c = Math.cos(a);
  const face = -s;  // image-x direction the face points to
  const hh = HEAD_HEIGHT * h;
  const cx = w / 2;
  const cy = HEAD_TOP * h + 0.42 * hh;
  const rx = hh * (0.33 + 0.07 * Math.abs(s));
  const ry = 0.42 * hh;
  ctx.clearRect(0, 0, w, h);
  ctx.lineWidth = Math.max(2, h / 250);
  ctx.lineCap = 'round';
  ctx.lineJoin = 'round';

  // Hair-top line.
  ctx.strokeStyle = 'rgba(255, 220, 0, 0.95)';
  ctx.setLineDash([h / 60, h / 90]);
  ctx.beginPath();
  ctx.moveTo(w * 0.12, HAIR_TOP * h);
  ctx.lineTo(w * 0.88, HAIR_TOP * h);
  ctx.stroke();
  ctx.setLineDash([]);
  ctx.fillStyle = 'rgba(255, 220, 0, 0.95)';
  ctx.font = `${Math.round(h / 40)}px system-ui, sans-serif`;
  ctx.fillText('top of the hair', w * 0.12, HAIR_TOP * h - h / 100);

  ctx.strokeStyle = 'rgba(255, 255, 255, 0.9)';
  // Skull, open below where the jaw meets it (the back of the head reaches lower).
  const chinY = HEAD_TOP * h + hh;
  const chinX = cx + face * rx * 0.45 * Math.abs(s) ** 0.7;
  ctx.beginPath();
  if (c > -0.3) {
    const front = Math.asin(0.35);
    const back = front + 0.55 * Math.abs(s);
    const tR = face < 0 ? back : front;
    const tL = Math.PI - (face < 0 ? front : back);
    ctx.ellipse(cx, cy, rx, ry, 0, tL, 2 * Math.PI + tR);
    // Jaw and chin, toward the side the face points to.
    const [lx, ly] = [cx + rx * Math.cos(tL), cy + ry * Math.sin(tL)];
    const [rxp, ryp] = [cx + rx * Math.cos(tR), cy + ry * Math.sin(tR)];
    ctx.moveTo(lx, ly);
    ctx.quadraticCurveTo(lx + (chinX - lx) * 0.15, chinY - 0.04 * hh, chinX, chinY);
    ctx.quadraticCurveTo(rxp + (chinX - rxp) * 0.15, chinY - 0.04 * hh, rxp, ryp);
  } else {
    ctx.ellipse(cx, cy, rx, ry, 0, 0, 2 * Math.PI);
  }
  ctx.stroke();
  // Features of the visible face: eye line, nose.
  if (c > -0.05) {
    const eyeY = cy + 0.12 * hh;
    const mid = cx + face * rx * s * s * 0.6 + face * rx * Math.abs(s) * 0.2;
    ctx.beginPath();
    for (const side of [-1, 1]) {
      const ex = mid + side * rx * 0.38 * c;
      ctx.moveTo(ex - rx * 0.12 * c, eyeY);
      ctx.lineTo(ex + rx * 0.12 * c, eyeY);
    }
    const noseX = cx + face * (rx * Math.abs(s) * 1.05);
    ctx.moveTo(cx + face * rx * Math.abs(s) * 0.85, eyeY + 0.02 * hh);
    ctx.lineTo(noseX + face * 0.04 * hh * Math.abs(s), eyeY + 0.16 * hh);
    ctx.lineTo(cx + face * rx * Math.abs(s) * 0.8, eyeY + 0.19 * hh);
    ctx.stroke();
  }
  // The ear on the camera's side (sides and diagonals).
  if (Math.abs(s) > 0.3) {
    const earX = cx - face * rx * (0.75 * c + 0.1);
    ctx.beginPath();
    ctx.ellipse(earX, cy + 0.12 * hh, rx * 0.12, 0.1 * hh, 0, 0, 2 * Math.PI);
    ctx.stroke();
  }
  // Neck.
  ctx.beginPath();
  const nx = c < -0.3 ? cx : chinX - face * rx * 0.35;
  ctx.moveTo(nx - rx * 0.45, chinY - 0.05 * hh);
  ctx.lineTo(nx - rx * 0.5, chinY + 0.2 * hh);
  ctx.moveTo(nx + rx * 0.45, chinY - 0.05 * hh);
  ctx.lineTo(nx + rx * 0.5, chinY + 0.2 * hh);
  ctx.stroke();
  // Label.
  ctx.fillStyle = 'rgba(255, 255, 255, 0.95)';
  ctx.fillText(`${String(deg).padStart(3, '0')}°`, w * 0.04, h * 0.96);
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
  drawGuide(g.getContext('2d'), w, h, Number(state.view));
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
  $('cam-status').textContent =
      'the browser gives this page no live camera: “take photo” opens the camera app';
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
const cap = await refresh();
select(cap.missing[0] || '000');
await startCamera();
window.captureReady = true;
