// The studio in a real browser: headless Debian Chromium driven by playwright-core, against
// `hairgraph studio` on a free loopback port over a copy of samples/bob.
//   HAIRGRAPH_CLI=build/bin/hairgraph node --test test/
// (tools/studio/web/test/run.sh, which ctest runs, sets it up). Screenshots go to
// $STUDIO_SHOTS (default: build/studio-screenshots).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { createHash } from 'node:crypto';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const source = path.resolve(here, '../../../..');
const cli = process.env.HAIRGRAPH_CLI || path.join(source, 'build/bin/hairgraph');
const shots = process.env.STUDIO_SHOTS || path.join(source, 'build/studio-screenshots');
const browserPath = process.env.CHROMIUM || '/usr/bin/chromium';
fs.mkdirSync(shots, { recursive: true });

const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'hairgraph-studio-browser-'));
const servers = [];
let browser;

const sha = (file) => createHash('sha256').update(fs.readFileSync(file)).digest('hex');

/** Starts `hairgraph studio` on a free port; resolves its base URL. */
function startStudio(capture, name) {
  const out = path.join(tmp, `${name}-out`);
  const child = spawn(cli, ['studio', '--capture', capture, '--port', '0', '--out', out,
    '--cache', path.join(tmp, `${name}-cache`), '--jobs', '2'], { stdio: ['ignore', 'pipe', 'pipe'] });
  servers.push(child);
  let err = '';
  child.stderr.on('data', (d) => { err += d; });
  return new Promise((resolve, reject) => {
    let text = '';
    child.stdout.on('data', (d) => {
      text += d;
      const m = text.match(/on (http:\/\/127\.0\.0\.1:\d+)\//);
      if (m) resolve({ url: m[1], out, child });
    });
    child.on('exit', (code) => reject(new Error(`studio exited with ${code}: ${err}`)));
  });
}

async function newPage(url) {
  const page = await browser.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error' && !/status of (404|409)/.test(m.text())) errors.push(m.text()); });
  await page.goto(url);
  return { page, errors };
}

before(async () => {
  // A persistent context is how playwright takes a fresh --user-data-dir of ours.
  browser = await chromium.launchPersistentContext(fs.mkdtempSync(path.join(tmp, 'profile-')), {
    executablePath: browserPath,
    headless: true,
    viewport: {width: 1500, height: 1000},
    args: [
      '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      // WebGL on the CPU for the 3D view; a fake camera for the capture guide.
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
      '--use-fake-device-for-media-stream', '--use-fake-ui-for-media-stream'
    ],
  });
});

after(async () => {
  await browser?.close();
  for (const s of servers) s.kill('SIGTERM');
  fs.rmSync(tmp, { recursive: true, force: true });
});

test('stroke editor: draw, save, only that view is re-segmented, then build hair and orbit the 3D view', { timeout: 600_000 }, async () => {
  const capture = path.join(tmp, 'bob');
  fs.cpSync(path.join(source, 'samples/bob'), capture, { recursive: true });
  const studio = await startStudio(capture, 'bob');
  const { page, errors } = await newPage(studio.url + '/');
  await page.waitForFunction(() => window.studioReady === true);
  assert.equal(await page.locator('.view').count(), 8);

  await page.click('.view[data-view="045"]');
  await page.waitForFunction(() => window.studio.view === '045' && window.studio.doc);
  const strokesFile = path.join(capture, '045.strokes.png');
  const before = sha(strokesFile);

  // Photo pixel -> page coordinates on the scaled, letterboxed canvas.
  const box = await page.locator('#strokes').boundingBox();
  const scale = Math.min(box.width / 540, box.height / 720);
  const ox = box.x + (box.width - 540 * scale) / 2;
  const oy = box.y + (box.height - 720 * scale) / 2;
  const at = (x, y) => [ox + x * scale, oy + y * scale];
  const drag = async (pts) => {
    await page.mouse.move(...at(...pts[0]));
    await page.mouse.down();
    for (const p of pts.slice(1)) await page.mouse.move(...at(...p), { steps: 4 });
    await page.mouse.up();
  };
  await page.fill('#brush-size', '20');
  await page.dispatchEvent('#brush-size', 'input');
  await page.click('button[data-tool="rect"]');
  await drag([[40, 30], [300, 400], [500, 700]]);
  await page.click('button[data-tool="hair"]');
  await drag([[230, 150], [270, 140], [310, 150]]);
  await page.click('button[data-tool="notHair"]');
  await drag([[260, 420], [280, 470]]);
  await page.click('button[data-tool="hairShape"]');
  await drag([[200, 200], [260, 190], [250, 260], [205, 250]]);
  await page.click('button[data-tool="notHairShape"]');
  await drag([[240, 330], [300, 330], [270, 390]]);
  await page.click('button[data-tool="eraser"]');
  await drag([[270, 465], [285, 480]]);
  const ops = () => page.evaluate(() => window.studio.doc.ops.map((o) => o.tool).join(' '));
  assert.equal(await ops(), 'rect hair notHair hairShape notHairShape eraser');
  await page.click('#undo');
  await page.click('#undo');
  assert.equal(await ops(), 'rect hair notHair hairShape');
  await page.click('#redo');
  await page.click('#redo');
  assert.equal(await ops(), 'rect hair notHair hairShape notHairShape eraser');
  assert.equal(await page.$eval('#redo', (b) => b.disabled), true);
  await page.selectOption('#brightness', 'brighten');
  assert.equal(await page.$eval('#photo', (e) => e.style.filter), 'brightness(1.6)');

  await page.click('#save');
  await page.waitForFunction(() => window.studio.lastSave, null, { timeout: 120_000 });
  const saved = await page.evaluate(() => window.studio.lastSave);
  // The first save also makes the view's automatic guess (the guess node: photo only).
  assert.deepEqual(saved.ran, ['guess[045]', 'segment[045]']);
  assert.equal(saved.nodes.length, 2, "only 045's guess and segment took part");
  assert.notEqual(sha(strokesFile), before, 'the strokes file changed');
  assert.ok(fs.existsSync(path.join(studio.out, 'pictures/masks/045.png')), 'the new mask overlay exists');
  for (const v of ['000', '090', '135', '180', '225', '270', '315'])
    assert.ok(!fs.existsSync(path.join(studio.out, `pictures/masks/${v}.png`)), `view ${v} was not segmented`);
  assert.match(await page.textContent('#status'), /segment\[045\] ran/);

  // The saved PNG holds the strokes in the segment node's colours where they were drawn.
  const px = await page.evaluate(async () => {
    const img = new Image();
    img.src = `/api/views/045/strokes?t=${Date.now()}`;
    await img.decode();
    const c = document.createElement('canvas');
    c.width = img.width;
    c.height = img.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(img, 0, 0);
    const get = (x, y) => Array.from(ctx.getImageData(x, y, 1, 1).data);
    return { size: [img.width, img.height], rect: get(40, 300), hair: get(270, 141), notHair: get(265, 430),
      shape: get(228, 225), notShape: get(270, 350), erased: get(283, 478) };
  });
  assert.deepEqual(px.size, [540, 720]);
  assert.deepEqual(px.rect, [0, 255, 0, 255]);
  assert.deepEqual(px.hair, [0, 0, 255, 255]);
  assert.deepEqual(px.notHair, [255, 0, 0, 255]);
  assert.deepEqual(px.shape, [0, 255, 255, 255]);
  assert.deepEqual(px.notShape, [255, 255, 0, 255]);
  assert.deepEqual(px.erased.slice(0, 3), [0, 0, 0], 'the eraser removed paint');
  await page.waitForFunction(() => !document.getElementById('overlay').hidden);
  const imagesLoaded = () => page.waitForFunction(
      () => [...document.querySelectorAll('.view img')].every((i) => i.complete && i.naturalWidth > 0));
  await imagesLoaded();
  await page.screenshot({ path: path.join(shots, 'editor-saved.png') });

  // Build hair: progress per node, then the strands over each photo and the 3D view.
  await page.click('#build-button');
  await page.waitForSelector('#progress li', { timeout: 30_000 });
  const total = await page.locator('#progress li').count();
  assert.ok(total > 20, `${total} nodes listed`);
  await page.screenshot({ path: path.join(shots, 'build-progress.png') });
  assert.equal(await page.$eval('#no-overlay', (e) => e.offsetParent), null, 'no "no mask" note over the mask');
  await page.waitForFunction(() => window.studioViewer && window.studioViewer.strands > 0, null, { timeout: 540_000 });
  assert.match(await page.textContent('#build-summary'), /^done/);
  const states = await page.$$eval('#progress li', (l) => l.map((e) => e.className));
  assert.ok(states.every((s) => s === 'ran' || s === 'cached'), states.join(' '));
  assert.equal(await page.$eval('#progress li[data-node="segment[045]"]', (e) => e.className), 'cached',
    'the build reused the segment the save made');
  assert.equal(await page.locator('#strand-pictures img').count(), 8);
  await page.waitForFunction(() => [...document.querySelectorAll('#strand-pictures img')].every((i) => i.complete && i.naturalWidth > 0));

  const canvasPixels = () => page.evaluate(() => {
    const c = document.getElementById('viewer-canvas');
    const t = document.createElement('canvas');
    t.width = c.width;
    t.height = c.height;
    const ctx = t.getContext('2d');
    ctx.drawImage(c, 0, 0);
    const d = ctx.getImageData(0, 0, t.width, t.height).data;
    let lit = 0;
    let sum = 0;
    for (let i = 0; i < d.length; i += 4) {
      const v = d[i] + d[i + 1] + d[i + 2];
      if (v > 90) lit++;
      sum = (sum * 31 + v) % 1000000007;
    }
    return { lit: lit / (d.length / 4), sum };
  });
  const front = await canvasPixels();
  assert.ok(front.lit > 0.03, `the 3D view shows something (${(front.lit * 100).toFixed(1)}% lit)`);
  await page.locator('#viewer').scrollIntoViewIfNeeded();
  await page.screenshot({ path: path.join(shots, 'result-3d.png'), fullPage: true });
  const vb = await page.locator('#viewer-canvas').boundingBox();
  await page.mouse.move(vb.x + vb.width / 2, vb.y + vb.height / 2);
  await page.mouse.down();
  await page.mouse.move(vb.x + vb.width / 2 + 300, vb.y + vb.height / 2, { steps: 10 });
  await page.mouse.up();
  const orbited = await canvasPixels();
  assert.notEqual(orbited.sum, front.sum, 'orbiting changes the picture');
  await page.locator('#viewer').screenshot({ path: path.join(shots, 'result-3d-orbited.png') });
  assert.deepEqual(errors, []);
  await page.close();
});

test('capture guide: fake camera, template outline, upload NNN.jpg, missing views shown', { timeout: 120_000 }, async () => {
  const capture = path.join(tmp, 'empty');
  const studio = await startStudio(capture, 'empty');
  const { page, errors } = await newPage(studio.url + '/capture.html');
  await page.waitForFunction(() => window.captureReady === true && window.captureGuide.cameraReady, null, { timeout: 30_000 });
  assert.match(await page.textContent('#missing'), /missing: 000 045 090 135 180 225 270 315/);
  // The outline drawn is the server's projection of the template head (guide.json), scaled
  // crown to chin to 0.46 of the frame with the head's top on the hair-top line (0.16).
  const served = await (await fetch(studio.url + '/api/guide.json')).json();
  const checkOutline = async (view) => {
    const drawn = await page.evaluate(() => window.captureGuide.drawn);
    assert.equal(drawn.view, view);
    const flat = served.views.find((v) => v.azimuth === Number(view)).outline;
    const scale = (0.46 * drawn.height) / served.chin;
    const want = [];
    for (let i = 0; i < flat.length; i += 2)
      want.push([drawn.width / 2 + flat[i] * scale, 0.16 * drawn.height + flat[i + 1] * scale]);
    assert.equal(drawn.outline.length, want.length);
    drawn.outline.forEach((p, i) => {
      assert.ok(Math.hypot(p[0] - want[i][0], p[1] - want[i][1]) < 1e-6, `${view} point ${i}`);
    });
    assert.ok(Math.abs(Math.min(...want.map((p) => p[1])) - 0.16 * drawn.height) < 1, 'top on the line');
    // The guide canvas is painted along the outline.
    const alpha = await page.evaluate((pts) => {
      const ctx = document.getElementById('guide').getContext('2d');
      return pts.map(([x, y]) => ctx.getImageData(Math.floor(x), Math.floor(y), 1, 1).data[3]);
    }, want);
    assert.ok(alpha.filter((a) => a > 0).length >= 0.9 * alpha.length, `${view}: the outline is drawn`);
    return { want, width: drawn.width };
  };
  const front = await checkOutline('000');
  await page.screenshot({ path: path.join(shots, 'capture-000.png') });
  await page.click('#shoot');
  await page.waitForFunction(
      () => /^missing: 045 /.test(document.getElementById('missing').textContent), null,
      {timeout: 30_000});
  assert.match(await page.textContent('#status'), /saved 000\.jpg \(\d+ x \d+\)/);
  assert.ok(fs.existsSync(path.join(capture, '000.jpg')));
  const head = fs.readFileSync(path.join(capture, '000.jpg')).subarray(0, 2);
  assert.deepEqual([...head], [0xff, 0xd8], 'a JPEG');
  assert.match(await page.textContent('#missing'), /missing: 045 090 135 180 225 270 315/);
  assert.equal(await page.evaluate(() => window.captureGuide.view), '045', 'moves on to the next missing view');
  assert.equal(await page.$eval('#view-buttons button[data-view="000"]', (b) => b.classList.contains('done')), true);
  await page.click('#view-buttons button[data-view="090"]');
  const side = await checkOutline('090');
  // At 090 the face points to the image's left: the outline reaches further left of the
  // centre than right, where the front view is about symmetric.
  const reach = ({ want, width }) => [width / 2 - Math.min(...want.map((p) => p[0])),
    Math.max(...want.map((p) => p[0])) - width / 2];
  assert.ok(reach(side)[0] > reach(side)[1] * 1.2, `090 reach ${reach(side)}`);
  assert.ok(Math.abs(reach(front)[0] - reach(front)[1]) < 0.05 * reach(front)[1], `000 reach ${reach(front)}`);
  await page.screenshot({ path: path.join(shots, 'capture-090.png') });
  assert.deepEqual(fs.readdirSync(capture).sort(), ['000.jpg']);
  // A view whose photo is there in another format: the page shows the server's error and
  // nothing is written.
  fs.writeFileSync(path.join(capture, '135.png'), 'not really a png');
  await page.click('#view-buttons button[data-view="135"]');
  await page.click('#shoot');
  await page.waitForFunction(() => document.getElementById('status').classList.contains('error'));
  assert.match(await page.textContent('#status'), /not saved: view 135 already has 135\.png/);
  await page.screenshot({path: path.join(shots, 'capture-error.png')});
  fs.rmSync(path.join(capture, '135.png'));
  // The self-timer (selfie stick): a countdown, then the photo.
  await page.click('#view-buttons button[data-view="090"]');
  await page.selectOption('#timer', '3');
  await page.click('#shoot');
  await page.waitForSelector('#countdown:not([hidden])');
  assert.equal(await page.textContent('#countdown'), '3');
  await page.waitForFunction(
      () => /saved 090\.jpg/.test(document.getElementById('status').textContent), null,
      {timeout: 30_000});
  assert.deepEqual(fs.readdirSync(capture).sort(), ['000.jpg', '090.jpg']);
  assert.deepEqual(errors, []);
  await page.close();
});
