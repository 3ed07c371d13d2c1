// The web twin's player: the exported .glb, state and captions are in the page (see
// qd_addon/web_twin.py). Every number shown comes from the exported state; nothing is recomputed.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const element = (id) => document.getElementById(id);
const state = JSON.parse(element('qd-state').textContent);
const cues = parseCaptions(element('qd-captions').textContent);
const mask = location.hash === '#mask';  // flat white belts and tags on black, for silhouette tests
const first = state.frame_start, last = state.frame_end;

function parseCaptions(text) {
  const cueTime = (h, m, s, ms) => ((+h * 60 + +m) * 60 + +s) * 1000 + +ms;
  const entities = { amp: '&', lt: '<', gt: '>' };  // the WebVTT text's character references
  const timing = /^(\d+):(\d\d):(\d\d)\.(\d\d\d) --> (\d+):(\d\d):(\d\d)\.(\d\d\d)$/;
  return text.replace(/^WEBVTT\n\n/, '').split('\n\n').filter(Boolean).map((block) => {
    const lines = block.split('\n'), t = timing.exec(lines[1]);
    const text = lines.slice(2).join('\n').replace(/&(amp|lt|gt);/g, (_, name) => entities[name]);
    return { start: cueTime(...t.slice(1, 5)), end: cueTime(...t.slice(5, 9)), text };
  });
}

function gunzipBase64(text) {  // the .glb, gzipped then base64-encoded
  const binary = atob(text.trim()), bytes = new Uint8Array(binary.length);
  for (let n = 0; n < binary.length; n++) bytes[n] = binary.charCodeAt(n);
  return new Response(new Blob([bytes]).stream().pipeThrough(new DecompressionStream('gzip'))).arrayBuffer();
}

const canvas = element('view');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: !mask, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
const scene = new THREE.Scene();
scene.background = new THREE.Color(mask ? 0x000000 : 0xd9d9d9);
const view = state.camera;
const camera = new THREE.PerspectiveCamera(view.fov, view.aspect, view.near, view.far);
camera.position.fromArray(view.position);
camera.up.fromArray(view.up);
const controls = new OrbitControls(camera, canvas);
controls.target.fromArray(view.target);
camera.lookAt(controls.target);
controls.update();
if (!mask) {
  scene.add(new THREE.HemisphereLight(0xffffff, 0x666666, 2.0));
  const headlight = new THREE.DirectionalLight(0xffffff, 1.5);
  headlight.position.set(0.5, 1, 1);
  camera.add(headlight);
  scene.add(camera);
}

function resize() {
  const width = canvas.clientWidth, height = canvas.clientHeight;
  renderer.setSize(width, height, false);
  camera.aspect = width / height;
  // Blender's sensor fit: the field of view spans the width (HORIZONTAL) or the height
  const half = Math.tan(THREE.MathUtils.degToRad(view.fov) / 2);
  const vertical = view.fit === 'VERTICAL' ? half : half / camera.aspect;
  camera.fov = THREE.MathUtils.radToDeg(2 * Math.atan(vertical));
  camera.updateProjectionMatrix();
}

let mixer = null, actions = [], frame = first, playing = false, speed = 1, shown = null, before = 0;
const fps = state.fps;

function shownFrame() { return Math.min(last, Math.max(first, Math.floor(frame + 1e-6))); }

function update() {
  if (mixer) {  // posed at a time, never advanced: the exporter writes frame f at time f / fps
    for (const action of actions) action.time = Math.min(frame / fps, action.getClip().duration);
    mixer.update(0);
  }
  const f = shownFrame();
  if (f !== shown) {
    shown = f;
    element('scrub').value = f;
    element('frame').textContent = `frame ${f} of ${last}`;
    // as the movie: both lines for one belt, q alone for each of several
    element('readout').textContent = state.belts.map((belt) => state.states[belt][f - first].readout)
      .map((text) => state.belts.length > 1 ? text.split('\n')[0] : text).join('\n');
    const t = Math.round((f - first) * 1000 / fps);  // whole milliseconds, as the cues are written
    const cue = cues.find((c) => c.start <= t && t < c.end);
    element('caption').textContent = cue ? cue.text : '';
  }
  renderer.render(scene, camera);
}

function setFrame(f) { frame = Math.min(last, Math.max(first, f)); shown = null; update(); }
function setPlaying(on) {
  if (on && !playing) before = performance.now();
  playing = on && frame < last;
  element('play').textContent = playing ? 'pause' : 'play';
  element('play').setAttribute('aria-label', playing ? 'pause' : 'play');
}
function step(direction) {
  const f = shownFrame();
  const stops = direction > 0 ? state.stops.filter((s) => s > f) : state.stops.filter((s) => s < f).reverse();
  setFrame(stops.length ? stops[0] : (direction > 0 ? last : first));
}

element('scrub').min = first;
element('scrub').max = last;
element('scrub').addEventListener('input', (event) => { setPlaying(false); setFrame(+event.target.value); });
element('play').addEventListener('click', () => {
  if (!playing && frame >= last) setFrame(first);
  setPlaying(!playing);
});
element('next').addEventListener('click', () => step(1));
element('previous').addEventListener('click', () => step(-1));
element('speed').addEventListener('change', (event) => { speed = +event.target.value; });
window.addEventListener('keydown', (event) => {
  const keys = { ' ': () => element('play').click(), PageDown: () => step(1), PageUp: () => step(-1),
                 ArrowRight: () => setFrame(shownFrame() + 1), ArrowLeft: () => setFrame(shownFrame() - 1) };
  if (keys[event.key] && event.target.tagName !== 'SELECT') { event.preventDefault(); keys[event.key](); }
});
window.addEventListener('resize', () => { resize(); update(); });
if (mask) document.body.classList.add('mask');

function tick() {
  const now = performance.now();
  if (playing) {
    frame = Math.min(last, frame + (now - before) / 1000 * fps * speed);
    if (frame >= last) setPlaying(false);
  }
  before = now;
  update();
  requestAnimationFrame(tick);
}

function prepare(gltf) {
  const names = new Map();
  gltf.scene.traverse((object) => {
    const found = gltf.parser.associations.get(object);
    if (found && found.nodes !== undefined) names.set(object, gltf.parser.json.nodes[found.nodes].name);
  });
  const silhouette = new Set(state.silhouette), morphing = new Set(state.morphing);
  const white = new THREE.MeshBasicMaterial({ color: 0xffffff });
  for (const [object, name] of names) {
    if (mask) {
      object.visible = silhouette.has(name);
      object.traverse((part) => { if (part.isMesh) part.material = white; });
    } else if (morphing.has(name)) {  // no normals exported for the morph targets: shade from the surface
      object.traverse((part) => {
        if (part.isMesh) { part.material.flatShading = true; part.material.needsUpdate = true; }
      });
    }
  }
  scene.add(gltf.scene);
  mixer = new THREE.AnimationMixer(gltf.scene);
  actions = gltf.animations.map((clip) => mixer.clipAction(clip).play());
}

const ready = gunzipBase64(element('qd-glb').textContent)
  .then((glb) => new GLTFLoader().parseAsync(glb, ''))
  .then((gltf) => {
    prepare(gltf);
    resize();
    setFrame(first);
    requestAnimationFrame(tick);
  });

// For scripts and tests: the page's own state, as shown.
window.qd = {
  ready, setFrame, step, play: () => setPlaying(true), pause: () => setPlaying(false),
  frame: shownFrame, readout: () => element('readout').textContent, caption: () => element('caption').textContent,
};
