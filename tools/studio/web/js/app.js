// The stroke editor page: the eight views, the editor of one, "Build hair" with per-node
// progress, and the result (strands over each photo, and an orbitable 3D view).
import {api, loadImage} from './api.js';
import {StrokeDocument, TOOLS} from './strokes.js';

const $ = (id) => document.getElementById(id);
const BRIGHTNESS = {
  none: 'none',
  brighten: 'brightness(1.6)',
  darken: 'brightness(0.6)',
  contrast: 'contrast(1.8)'
};

const state = {
  capture: null,
  view: null,  // id being edited
  doc: null,
  tool: 'hair',
  size: 14,
  drawing: null,  // the operation being drawn
  saving: false,
};
// For tests and the console.
window.studio = state;

// ---- the views ----
async function refreshCapture() {
  state.capture = await api.capture();
  $('capture-name').textContent = state.capture.capture;
  const box = $('views');
  box.replaceChildren();
  for (const v of state.capture.views) {
    const el = document.createElement('div');
    el.className = 'view' + (v.id === state.view ? ' selected' : '');
    el.dataset.view = v.id;
    if (v.photo) {
      const img = document.createElement('img');
      img.alt = `view ${v.id}`;
      img.src = api.url(v.id, v.overlay ? 'overlay' : 'photo');
      el.append(img);
    } else {
      const m = document.createElement('div');
      m.className = 'missing';
      m.textContent = 'no photo';
      el.append(m);
    }
    const b = document.createElement('div');
    b.className = 'badges';
    b.textContent = `${v.id}°` + (v.strokes ? ' · strokes' : '') + (v.overlay ? ' · mask' : '');
    el.append(b);
    if (v.photo) el.addEventListener('click', () => openView(v.id));
    box.append(el);
  }
}

// ---- the editor ----
function buildToolbar() {
  const box = $('tools');
  for (const [name, t] of Object.entries(TOOLS)) {
    const b = document.createElement('button');
    b.dataset.tool = name;
    b.title = `${t.hint} (${t.key})`;
    if (t.color) {
      const s = document.createElement('span');
      s.className = 'swatch';
      s.style.background = `rgb(${t.color})`;
      b.append(s);
    }
    b.append(t.label);
    b.addEventListener('click', () => setTool(name));
    box.append(b);
  }
  setTool(state.tool);
  $('brush-size').addEventListener('input', (e) => {
    state.size = Number(e.target.value);
    $('brush-size-value').textContent = state.size;
  });
  $('brightness').addEventListener('change', (e) => {
    $('photo').style.filter = BRIGHTNESS[e.target.value];
  });
  $('undo').addEventListener('click', () => {
    state.doc.undo();
    redraw();
  });
  $('redo').addEventListener('click', () => {
    state.doc.redo();
    redraw();
  });
  $('clear').addEventListener('click', () => {
    state.doc.clear();
    redraw();
  });
  $('save').addEventListener('click', save);
  document.addEventListener('keydown', (e) => {
    if (!state.doc || e.target.tagName === 'INPUT' || e.target.tagName === 'SELECT') return;
    const k = e.key.toLowerCase();
    if ((e.ctrlKey || e.metaKey) && k === 'z') {
      e.preventDefault();
      e.shiftKey ? state.doc.redo() : state.doc.undo();
      redraw();
    } else if ((e.ctrlKey || e.metaKey) && k === 'y') {
      e.preventDefault();
      state.doc.redo();
      redraw();
    } else if ((e.ctrlKey || e.metaKey) && k === 's') {
      e.preventDefault();
      save();
    } else if (!e.ctrlKey && !e.metaKey) {
      const name = Object.keys(TOOLS).find((n) => TOOLS[n].key === k);
      if (name) setTool(name);
    }
  });
  const canvas = $('strokes');
  canvas.addEventListener('pointerdown', (e) => {
    if (!state.doc) return;
    canvas.setPointerCapture(e.pointerId);
    state.drawing = {tool: state.tool, size: state.size, points: [toImage(e)]};
    redraw();
  });
  canvas.addEventListener('pointermove', (e) => {
    if (!state.drawing) return;
    const p = toImage(e);
    const pts = state.drawing.points;
    if (state.drawing.tool === 'rect')
      pts[1] = p;
    else
      pts.push(p);
    redraw();
  });
  const finish = () => {
    if (!state.drawing) return;
    state.doc.push(state.drawing);
    state.drawing = null;
    redraw();
  };
  canvas.addEventListener('pointerup', finish);
  canvas.addEventListener('pointercancel', finish);
}

function setTool(name) {
  state.tool = name;
  for (const b of document.querySelectorAll('#tools button'))
    b.classList.toggle('active', b.dataset.tool === name);
  $('hint').textContent = `${TOOLS[name].label}: ${TOOLS[name].hint}`;
}

/** Pointer position in photo pixels (the canvas is shown scaled, letterboxed by contain). */
function toImage(e) {
  const c = $('strokes');
  const r = c.getBoundingClientRect();
  const scale = Math.min(r.width / c.width, r.height / c.height);
  const ox = (r.width - c.width * scale) / 2;
  const oy = (r.height - c.height * scale) / 2;
  const x = (e.clientX - r.left - ox) / scale;
  const y = (e.clientY - r.top - oy) / scale;
  return [
    Math.round(Math.max(0, Math.min(c.width - 1, x))),
    Math.round(Math.max(0, Math.min(c.height - 1, y)))
  ];
}

function redraw() {
  const c = $('strokes');
  const ctx = c.getContext('2d');
  state.doc.render(ctx, state.drawing);
  $('undo').disabled = !state.doc.canUndo;
  $('redo').disabled = !state.doc.canRedo;
}

async function openView(id) {
  state.view = id;
  for (const el of document.querySelectorAll('.view'))
    el.classList.toggle('selected', el.dataset.view === id);
  const photo = await loadImage(api.url(id, 'photo'));
  if (!photo) return setStatus(`cannot load the photo of view ${id}`, true);
  $('photo').src = photo.src;
  const c = $('strokes');
  c.width = photo.naturalWidth;
  c.height = photo.naturalHeight;
  $('stage').style.aspectRatio = `${c.width} / ${c.height}`;
  $('mask-pane').style.aspectRatio = `${c.width} / ${c.height}`;
  state.doc = new StrokeDocument(c.width, c.height);
  const saved = await loadImage(api.url(id, 'strokes'));
  if (saved) state.doc.setBase(saved);
  $('editor').hidden = false;
  $('editing').textContent = `view ${id}° — ${photo.naturalWidth} x ${photo.naturalHeight}` +
      (saved ? ' (saved strokes loaded)' : '');
  await showOverlay();
  setStatus('');
  redraw();
}

async function showOverlay() {
  const img = await loadImage(api.url(state.view, 'overlay'));
  $('overlay').hidden = !img;
  $('no-overlay').hidden = !!img;
  if (img) $('overlay').src = img.src;
}

function setStatus(text, error = false) {
  $('status').textContent = text;
  $('status').classList.toggle('error', error);
}

async function save() {
  if (!state.doc || state.saving) return;
  state.saving = true;
  $('save').disabled = true;
  const view = state.view;
  setStatus(`saving ${view}.strokes.png and segmenting…`);
  const t0 = performance.now();
  try {
    const r = await api.putStrokes(view, await state.doc.toPng());
    const secs = ((performance.now() - t0) / 1000).toFixed(1);
    const what = r.ran.length ? `${r.ran.join(', ')} ran` :
                                `${r.cached.join(', ')} was cached (same strokes)`;
    setStatus(`saved ${r.strokes}; ${what}; ${secs} s`);
    state.lastSave = r;
    await showOverlay();
    await refreshCapture();
  } catch (e) {
    setStatus(`not saved: ${e.message}`, true);
  } finally {
    state.saving = false;
    $('save').disabled = false;
  }
}

// ---- build ----
async function startBuild() {
  $('build-button').disabled = true;
  $('build-log').hidden = true;
  try {
    await api.startBuild();
  } catch (e) {
    $('build-summary').textContent = `cannot build: ${e.message}`;
    $('build-summary').className = 'error';
    $('build-button').disabled = false;
    return;
  }
  pollBuild();
}

function showProgress(b) {
  const list = $('progress');
  list.replaceChildren();
  for (const n of b.nodes) {
    const li = document.createElement('li');
    li.className = n.state;
    li.dataset.node = n.id;
    const bar = document.createElement('span');
    bar.className = 'bar';
    const fill = document.createElement('i');
    fill.style.width = `${Math.round((n.state === 'waiting' ? 0 : n.fraction) * 100)}%`;
    bar.append(fill);
    li.append(bar, `${n.id} ${n.state}${n.message ? ` (${n.message})` : ''}`);
    list.append(li);
  }
  $('build-summary').className = b.state === 'failed' ? 'error' : '';
  $('build-summary').textContent =
      `${b.state}: ${b.finished} of ${b.total} nodes, ${b.seconds.toFixed(1)} s`;
}

async function pollBuild() {
  let b;
  try {
    b = await api.build();
  } catch (e) {
    $('build-summary').textContent = e.message;
    setTimeout(pollBuild, 1000);
    return;
  }
  showProgress(b);
  if (b.state === 'running') {
    setTimeout(pollBuild, 250);
    return;
  }
  $('build-button').disabled = false;
  if (b.state === 'failed') {
    $('build-log').hidden = false;
    $('build-log').textContent = b.log || '';
    return;
  }
  if (b.state === 'done') {
    await refreshCapture();
    if (state.view) await showOverlay();
    await showResult();
  }
}

async function showResult() {
  $('result').hidden = false;
  const box = $('strand-pictures');
  box.replaceChildren();
  for (const v of state.capture.views.filter((v) => v.strands)) {
    const f = document.createElement('figure');
    const img = document.createElement('img');
    img.src = api.url(v.id, 'strands');
    img.alt = `strands over view ${v.id}`;
    const cap = document.createElement('figcaption');
    cap.textContent = `${v.id}°`;
    f.append(img, cap);
    box.append(f);
  }
  try {
    const {showStrands} = await import('./viewer3d.js');
    await showStrands($('viewer-canvas'), $('viewer-status'));
  } catch (e) {
    $('viewer-status').textContent =
        `3D view unavailable: ${e.message} (run npm ci in tools/studio/web)`;
    $('viewer-status').className = 'error';
  }
}

// ---- start ----
buildToolbar();
$('build-button').addEventListener('click', startBuild);
await refreshCapture();
const first = state.capture.views.find((v) => v.photo);
if (first) await openView(first.id);
// A build still running (or done) when the page opens.
const b = await api.build();
if (b.state === 'running') {
  $('build-button').disabled = true;
  pollBuild();
} else if (b.state === 'done') {
  showProgress(b);
  await showResult();
} else if (state.capture.views.some((v) => v.strands))
  await showResult();
window.studioReady = true;
