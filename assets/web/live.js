// The live page: the demonstrator computed in the browser (qd_core.js), drawn with three.js.
// The scene's camera, shapes and colours come from the page's data (qd_addon/exports/live_page.py).
import * as THREE from 'three';
import * as core from 'qd/core';
import { boundingSphere, cameraOf, fitCamera, fitView } from 'qd/view';
import { KEY_MOVES, LiveRun, beltMesh, reported, showBelt, tagPose, tokenOf, wireKeys } from 'qd/demonstrator';
import { BallView } from 'qd/ball';

const element = (id) => document.getElementById(id);
const data = JSON.parse(element('qd-live').textContent);
const mask = location.hash === '#mask';  // white belt and tag on black, for silhouette tests
if (mask) document.body.classList.add('mask');
const linear = (rgb) => new THREE.Color().setRGB(rgb[0], rgb[1], rgb[2]);

// --- the scene: Blender's Z-up world turned into three.js's Y-up ----------------------------
const canvas = element('view');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: !mask, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
renderer.autoClear = false;
const scene = new THREE.Scene();
scene.background = new THREE.Color(mask ? 0x000000 : 0xd9d9d9);
const world = new THREE.Group();
world.rotation.x = -Math.PI / 2;
scene.add(world);
const view = data.camera;
const { camera, controls } = cameraOf(view, canvas);
let dirty = true;  // the view needs drawing: idle pages draw nothing
controls.addEventListener('change', () => { dirty = true; });

function lit(target, withCamera) {
  target.add(new THREE.HemisphereLight(0xffffff, 0x666666, 2.0));
  const headlight = new THREE.DirectionalLight(0xffffff, 1.5);
  headlight.position.set(0.5, 1, 1);
  (withCamera || target).add(headlight);
}
if (!mask) { lit(scene, camera); scene.add(camera); }

const white = new THREE.MeshBasicMaterial({ color: 0xffffff, side: THREE.DoubleSide });
const shaded = (colour, options = {}) => (mask ? white : new THREE.MeshStandardMaterial({
  color: colour, side: THREE.DoubleSide, flatShading: true, roughness: 0.6, ...options }));

function triangles(part) {  // flat positions and a colour a triangle, as the exporter wrote them
  const geometry = new THREE.BufferGeometry(), colours = new Float32Array(part.positions.length);
  part.colours.forEach((rgb, n) => { for (let v = 0; v < 3; v++) colours.set(rgb, 9 * n + 3 * v); });
  geometry.setAttribute('position', new THREE.Float32BufferAttribute(part.positions, 3));
  geometry.setAttribute('color', new THREE.Float32BufferAttribute(colours, 3));
  return geometry;
}

const shape = data.belt;
const placement = new THREE.Group();
placement.matrixAutoUpdate = false;
placement.matrix.set(...shape.matrix.flat());
world.add(placement);
if (data.stand && !mask) world.add(new THREE.Mesh(triangles(data.stand), shaded(0xffffff, { vertexColors: true })));

const ribbonMesh = beltMesh(shape, ['front', 'back', 'edge'].map((n) => shaded(linear(shape.colours[n]))));
placement.add(ribbonMesh);
const tagGeometry = data.tag ? triangles(data.tag) : new THREE.BoxGeometry(0.216, 0.01, 0.18);
const tag = new THREE.Mesh(tagGeometry, shaded(0xffffff, { vertexColors: true }));
placement.add(tag);

// --- the inset: the tag from above its demonstrator, i to the right and -k up (as the movies) --
const SPAN = 5 * shape.half_width;
const insetScene = new THREE.Scene();
insetScene.background = linear(data.inset.backdrop);
lit(insetScene);
const pivot = new THREE.Group(), insetTag = new THREE.Mesh(tagGeometry, tag.material);
tagGeometry.computeBoundingBox();
insetTag.position.copy(tagGeometry.boundingBox.getCenter(new THREE.Vector3()).negate());
pivot.add(insetTag);
insetScene.add(pivot);
const insetCamera = new THREE.OrthographicCamera(-SPAN / 2, SPAN / 2, SPAN / 2, -SPAN / 2, 0.01, 10);
insetCamera.position.set(0, 2, 0);
insetCamera.up.set(0, 0, -1);
insetCamera.lookAt(0, 0, 0);

// --- the rotation ball (--rotation-ball): under the controls, the path of the frames keyed ------
const ballView = data.ball && !mask ? new BallView(element('ball'), data.ball) : null;
if (ballView) document.body.classList.add('ball');
let ballPath = null;  // {count: the frames it is the path of, path: core.ballPath's}

function showBall(f) {
  if (!ballView) return;
  const keyed = liveRun.builder.q;
  if (!ballPath || ballPath.count !== keyed.length) ballPath = { count: keyed.length, path: core.ballPath(keyed) };
  ballView.show(ballPath.path, f);
}

function resize() {
  renderer.setSize(canvas.clientWidth, canvas.clientHeight, false);
  fitCamera(camera, view, canvas.clientWidth / canvas.clientHeight);
}

function render() {
  dirty = false;
  const width = canvas.clientWidth, height = canvas.clientHeight;
  renderer.setViewport(0, 0, width, height);
  renderer.setScissorTest(false);
  renderer.clear();
  renderer.render(scene, camera);
  if (mask) return;
  const side = Math.round(0.3 * height), margin = Math.round(0.03 * height);
  renderer.setViewport(width - side - margin, height - side - margin, side, side);
  renderer.setScissor(width - side - margin, height - side - margin, side, side);
  renderer.setScissorTest(true);
  renderer.clear();
  renderer.render(insetScene, insetCamera);
}

// --- the readout: typeset.readout's glyphs at their places, i, j, k in the axes' colours ----
const SVG = 'http://www.w3.org/2000/svg';
const readout = element('readout');
const axisColour = Object.fromEntries(Object.entries(data.axes).map(([a, rgb]) => [a, `#${linear(rgb).getHexString()}`]));
for (const axis of 'ijk') document.querySelectorAll(`b.${axis}`).forEach((b) => { b.style.color = axisColour[axis]; });
let readoutSlots = [];

function showReadout(w) {
  const glyphs = core.readoutGlyphs(w, data.readout, data.readout_angles);
  if (readoutSlots.length !== glyphs.length) {
    readout.replaceChildren();
    readoutSlots = glyphs.map(() => readout.appendChild(document.createElementNS(SVG, 'text')));
    const right = Math.max(...glyphs.map((g) => g.x + g.scale * 0.8));
    readout.setAttribute('viewBox', `-0.1 -1.1 ${right + 0.2} ${2.6}`);
  }
  glyphs.forEach((g, n) => {
    const slot = readoutSlots[n];
    slot.textContent = g.character;
    slot.setAttribute('x', g.x);
    slot.setAttribute('y', -g.y);
    slot.setAttribute('font-size', g.scale);
    slot.setAttribute('font-weight', g.style === 'bold' ? 'bold' : 'normal');
    slot.style.fill = g.style === 'bold' ? axisColour[g.character] : '';
  });
  readout.setAttribute('aria-label', core.textOf(glyphs, data.readout).replace('\n', ', '));
}

// --- the demonstrator and its frames ---------------------------------------------------------
let pace = { ...core.DEFAULT_PACE, ...data.pace };
const liveRun = new LiveRun({ pace, resolution: data.size, layout: data.readout });
let before = performance.now();

let drawn = null;
function draw() {
  const f = liveRun.shown();
  if (f === drawn) return false;
  drawn = f;
  const { q, w } = liveRun.state();
  showBelt(ribbonMesh, w, shape);
  const pose = tagPose(q, w, shape);
  tag.position.copy(pose.position);
  tag.quaternion.copy(pose.quaternion);
  pivot.quaternion.copy(tag.quaternion);
  showReadout(w);
  showBall(f);
  const caption = liveRun.caption();
  if (element('caption').textContent !== caption) element('caption').textContent = caption;  // announced once
  return true;
}

function status(text) { element('status').textContent = text; }

/** Key the program's moves after those queued; a promise that resolves when they have played. */
function run(program) { return reported(liveRun.run(program), status); }

function tick() {
  const now = performance.now();
  liveRun.tick((now - before) / 1000);
  before = now;
  if (draw() || dirty) render();
  requestAnimationFrame(tick);
}

// --- controls --------------------------------------------------------------------------------
wireKeys((token) => run(token).catch(() => {}));
element('program').value = data.program;
element('program-form').addEventListener('submit', (event) => { event.preventDefault(); run(element('program').value).catch(() => {}); });
document.querySelectorAll('[data-pace]').forEach((input) => {
  input.value = pace[input.dataset.pace];
  input.addEventListener('change', () => {
    const value = Number(input.value), [low, high] = [Number(input.min), Number(input.max)];
    if (!(Number.isFinite(value) && value >= low && value <= high && (low > 0 || value >= 0))) {
      status(`${input.dataset.pace.replace('_', ' ')} must be a number from ${low} to ${high}, got ${input.value}`);
      input.value = pace[input.dataset.pace];
      return;
    }
    pace = { ...pace, [input.dataset.pace]: value };
    liveRun.setPace(pace);  // the frames so far stay; the new pace keys the next moves
    status('');
  });
});
window.addEventListener('keydown', (event) => {
  const typing = ['INPUT', 'SELECT', 'TEXTAREA'].includes(event.target.tagName);
  if (typing || event.ctrlKey || event.metaKey || event.altKey || !(event.key in KEY_MOVES)) return;
  event.preventDefault();
  run(tokenOf(KEY_MOVES[event.key])).catch(() => {});
});
window.addEventListener('resize', () => { resize(); drawn = null; });

resize();
draw();
if (!mask) {  // the stand, and all the belt and tag can reach: a ball of the belt's length and the tag about the fixed end
  placement.updateMatrixWorld(true);
  const reach = new THREE.Sphere(new THREE.Vector3().setFromMatrixPosition(placement.matrixWorld), 1.1 * shape.length);
  fitView(camera, controls, boundingSphere(world, reach), 1);
}
render();
requestAnimationFrame(tick);

// For tests and for course pages that embed the demonstrator.
window.qd = {
  ready: Promise.resolve(),
  live: {
    run,
    state: () => liveRun.state(),
    seek: (frame) => { liveRun.seek(frame); draw(); render(); },
    frames: () => ({ w: liveRun.builder.w, q: liveRun.builder.q, cues: liveRun.cues }),
    idle: () => liveRun.idle(),
    caption: () => element('caption').textContent,
    core,
  },
  ball: () => (ballView ? ballView.state() : null),  // the rotation ball drawn (BallView.state), or null
};
