// The 3D result: the exported guides (template head frame, cm, Y up, face along +Z) on the
// template head, orbitable. three.js comes from the web folder's node_modules (npm ci),
// served by the studio under /vendor/three, so nothing is fetched from the network.
import * as THREE from 'three';
import {OrbitControls} from 'three/addons/controls/OrbitControls.js';
import {OBJLoader} from 'three/addons/loaders/OBJLoader.js';

import {api} from './api.js';

let viewer = null;

export async function showStrands(canvas, status) {
  status.textContent = 'loading strands…';
  const [data, headText] = await Promise.all([
    api.strands(),
    fetch('/api/head.obj').then((r) => (r.ok ? r.text() : null)),
  ]);
  if (!viewer) viewer = makeViewer(canvas);
  const {scene, camera, controls, render} = viewer;
  for (const o of [...viewer.content]) scene.remove(o);
  viewer.content = [];

  // Strands as line segments, coloured root (dark) to tip (light).
  const pos = [];
  const col = [];
  const root = new THREE.Color(0x5a3a1a);
  const tip = new THREE.Color(0xf0c080);
  for (const s of data.strands) {
    const n = s.length / 3;
    for (let i = 0; i + 1 < n; i++) {
      for (const k of [i, i + 1]) {
        pos.push(s[3 * k], s[3 * k + 1], s[3 * k + 2]);
        const c = root.clone().lerp(tip, n > 1 ? k / (n - 1) : 0);
        col.push(c.r, c.g, c.b);
      }
    }
  }
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(pos, 3));
  g.setAttribute('color', new THREE.Float32BufferAttribute(col, 3));
  const lines = new THREE.LineSegments(g, new THREE.LineBasicMaterial({vertexColors: true}));
  scene.add(lines);
  viewer.content.push(lines);

  if (headText) {
    const head = new OBJLoader().parse(headText);
    head.traverse((o) => {
      // See-through, like the strand pictures: guides close to or under the template
      // scalp stay visible.
      if (o.isMesh) {
        o.material = new THREE.MeshStandardMaterial(
            {color: 0xc8a890, roughness: 0.8, transparent: true, opacity: 0.45, depthWrite: false});
        o.renderOrder = 1;
      }
    });
    scene.add(head);
    viewer.content.push(head);
  }

  // Frame the hair from the front-left, as view 045 sees it.
  g.computeBoundingSphere();
  const {center, radius} = g.boundingSphere;
  controls.target.copy(center);
  const dir = new THREE.Vector3(0.5, 0.15, 1).normalize();
  camera.position.copy(center).addScaledVector(dir, radius * 2.6);
  camera.near = radius / 50;
  camera.far = radius * 20;
  camera.updateProjectionMatrix();
  controls.update();
  render();
  status.textContent =
      `${data.count} guides, ${pos.length / 6} segments (drag to orbit, wheel to zoom)`;
  window.studioViewer = {strands: data.count, segments: pos.length / 6, camera, controls, render};
}

function makeViewer(canvas) {
  // preserveDrawingBuffer: tests read the pixels back.
  const renderer = new THREE.WebGLRenderer({canvas, antialias: true, preserveDrawingBuffer: true});
  renderer.setPixelRatio(window.devicePixelRatio);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x0d0e11);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 1.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.5);
  sun.position.set(1, 2, 3);
  scene.add(sun);
  const camera = new THREE.PerspectiveCamera(35, 1, 0.1, 1000);
  const controls = new OrbitControls(camera, canvas);
  const render = () => {
    const w = canvas.clientWidth;
    const h = canvas.clientHeight;
    if (canvas.width !== Math.round(w * renderer.getPixelRatio()) ||
        canvas.height !== Math.round(h * renderer.getPixelRatio())) {
      renderer.setSize(w, h, false);
      camera.aspect = w / h;
      camera.updateProjectionMatrix();
    }
    renderer.render(scene, camera);
  };
  controls.addEventListener('change', render);
  window.addEventListener('resize', render);
  return {renderer, scene, camera, controls, render, content: []};
}
