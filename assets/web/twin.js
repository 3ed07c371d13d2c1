// The web twin's player: the exported .glb, state and captions are in the page (see
// qd_addon/exports/web_twin.py). Every number shown comes from the exported state; the typeset
// readout lays out the exported w as presentation/typeset.py does (qd_core.js's port).
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { readoutGlyphs } from 'qd/core';
import { cameraOf, fitCamera } from 'qd/view';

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

const INSET_LAYER = 1;  // the tag alone, seen by the inset's camera
const canvas = element('view');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: !mask, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
const scene = new THREE.Scene();
scene.background = new THREE.Color(mask ? 0x000000 : 0xd9d9d9);
const view = state.camera;
const { camera, controls } = cameraOf(view, canvas);
let dirty = true;  // the view needs drawing: idle pages draw nothing
controls.addEventListener('change', () => { dirty = true; });
if (!mask) {
  const sky = new THREE.HemisphereLight(0xffffff, 0x666666, 2.0), headlight = new THREE.DirectionalLight(0xffffff, 1.5);
  headlight.position.set(0.5, 1, 1);
  for (const light of [sky, headlight]) light.layers.enable(INSET_LAYER);
  scene.add(sky);
  camera.add(headlight);
  scene.add(camera);
}

// The movies' tag inset: the tag from above its demonstrator, i to the right and -k up.
const inset = mask ? null : state.inset;
let insetTag = null, insetCamera = null;
if (inset) {
  const half = inset.span / 2;
  insetCamera = new THREE.OrthographicCamera(-half, half, half, -half, 0.01, 100);
  insetCamera.layers.set(INSET_LAYER);
}
const insetBackdrop = inset ? new THREE.Color().setRGB(...inset.backdrop) : null;

function renderInset() {
  if (!insetTag) return;
  const width = canvas.clientWidth, height = canvas.clientHeight;
  const side = Math.round(0.3 * Math.min(width, height)), margin = Math.round(0.03 * height);
  const centre = new THREE.Box3().setFromObject(insetTag).getCenter(new THREE.Vector3());
  insetCamera.position.copy(centre).addScaledVector(new THREE.Vector3().fromArray(inset.toward), 10);
  insetCamera.up.fromArray(inset.up);
  insetCamera.lookAt(centre);
  const background = scene.background;
  scene.background = insetBackdrop;
  renderer.setViewport(width - side - margin, height - side - margin, side, side);
  renderer.setScissor(width - side - margin, height - side - margin, side, side);
  renderer.setScissorTest(true);
  renderer.render(scene, insetCamera);
  renderer.setScissorTest(false);
  renderer.setViewport(0, 0, width, height);
  scene.background = background;
}

// The readout typeset as in the movies (typeset.readout's glyphs, i, j, k in the axes' colours),
// for one belt; its text (as the movie's readout objects print it) stays in #readout.
const SVG = 'http://www.w3.org/2000/svg';
const typeset = state.belts.length === 1 && state.readout_layout ? element('typeset') : null;
const axisColour = Object.fromEntries(Object.entries(state.axes || {})
  .map(([axis, rgb]) => [axis, `#${new THREE.Color().setRGB(...rgb).getHexString()}`]));
if (typeset) document.body.classList.add('typeset');

function showTypeset(w, text) {
  const glyphs = readoutGlyphs(w, state.readout_layout);
  if (typeset.childElementCount !== glyphs.length) {
    typeset.replaceChildren(...glyphs.map(() => document.createElementNS(SVG, 'text')));
    const right = Math.max(...glyphs.map((g) => g.x + g.scale * 0.8));
    typeset.setAttribute('viewBox', `-0.1 -1.1 ${right + 0.2} 2.6`);
  }
  glyphs.forEach((g, n) => {
    const slot = typeset.children[n];
    slot.textContent = g.character;
    slot.setAttribute('x', g.x);
    slot.setAttribute('y', -g.y);
    slot.setAttribute('font-size', g.scale);
    slot.setAttribute('font-weight', g.style === 'bold' ? 'bold' : 'normal');
    slot.style.fill = g.style === 'bold' ? axisColour[g.character] || '' : '';
  });
  typeset.setAttribute('aria-label', text);
}

function resize() {
  renderer.setSize(canvas.clientWidth, canvas.clientHeight, false);
  fitCamera(camera, view, canvas.clientWidth / canvas.clientHeight);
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
    if (typeset) showTypeset(state.states[state.belts[0]][f - first].w, element('readout').textContent);
    const t = Math.round((f - first) * 1000 / fps);  // whole milliseconds, as the cues are written
    const cue = cues.find((c) => c.start <= t && t < c.end);
    element('caption').textContent = cue ? cue.text : '';
    dirty = true;
  }
  if (!dirty && !playing) return;
  dirty = false;
  renderer.render(scene, camera);
  renderInset();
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
window.addEventListener('resize', () => { resize(); dirty = true; update(); });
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
  if (inset) {
    const tags = new Set(inset.nodes);
    for (const [object, name] of names) {
      if (!tags.has(name)) continue;
      insetTag = object;
      object.traverse((part) => part.layers.enable(INSET_LAYER));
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
