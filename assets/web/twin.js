// The lesson page: the movie's animation (the exported .glb) with its captions typeset as in the
// movie, the readout, the inset and the narration's sound, in time; paused, the viewer takes over
// (qd_core.js computes the demonstrator from the state shown, w and all) and resumes the lesson.
// What is in the page: qd_addon/exports/web_twin.py.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import * as core from 'qd/core';
import { cameraOf, fitCamera } from 'qd/view';
import { KEY_MOVES, LiveRun, beltMesh, reported, showBelt, tagPose, tokenOf, wireKeys } from 'qd/demonstrator';
import { BallView } from 'qd/ball';

const element = (id) => document.getElementById(id);
const state = JSON.parse(element('qd-state').textContent);
const cues = parseCaptions(element('qd-captions').textContent);
const subtitles = element('qd-subtitles').textContent.trim() ? parseCaptions(element('qd-subtitles').textContent) : [];
const mask = location.hash === '#mask';  // flat white belts and tags on black, for silhouette tests
const first = state.frame_start, last = state.frame_end, fps = state.fps;
const lastTime = (last - first) / fps;  // the last frame's start, in seconds from the first's
const layout = state.readout_layout, angles = state.readout_angles;  // the lead belt's readout, as its movie writes it
const takeOver = state.live;  // null: the lesson has no single demonstrator to take over
const reducedMotion = window.matchMedia('(prefers-reduced-motion: reduce)');
if (mask) document.body.classList.add('mask');
if (!takeOver) {
  document.body.classList.add('single-only');
  element('takeover-note').textContent = 'This lesson has several demonstrators: it plays and steps; the live page takes one over.';
}

function parseCaptions(text) {
  const cueTime = (h, m, s, ms) => ((+h * 60 + +m) * 60 + +s) * 1000 + +ms;
  const entities = { amp: '&', lt: '<', gt: '>' };  // the WebVTT text's character references
  const timing = /^(\d+):(\d\d):(\d\d)\.(\d\d\d) --> (\d+):(\d\d):(\d\d)\.(\d\d\d)$/;
  return text.replace(/^WEBVTT\n\n/, '').split('\n\n').filter(Boolean).map((block) => {
    const lines = block.split('\n'), t = timing.exec(lines[1]);
    const words = lines.slice(2).join('\n').replace(/&(amp|lt|gt);/g, (_, name) => entities[name]);
    return { start: cueTime(...t.slice(1, 5)), end: cueTime(...t.slice(5, 9)), text: words };
  });
}

function base64Bytes(text) {
  const binary = atob(text.trim()), bytes = new Uint8Array(binary.length);
  for (let n = 0; n < binary.length; n++) bytes[n] = binary.charCodeAt(n);
  return bytes;
}

function gunzip(bytes) {  // the .glb, gzipped
  return new Response(new Blob([bytes]).stream().pipeThrough(new DecompressionStream('gzip'))).arrayBuffer();
}

// --- the scene ------------------------------------------------------------------------------

const INSET_LAYER = 1;  // the tag alone, seen by the inset's camera
const canvas = element('view'), stage = element('stage');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: !mask, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
const scene = new THREE.Scene();
scene.background = new THREE.Color(mask ? 0x000000 : 0xd9d9d9);
const view = state.camera;
const { camera, controls } = cameraOf(view, canvas);
const firstView = { position: camera.position.clone(), quaternion: camera.quaternion.clone(), target: controls.target.clone() };
const viewDepth = camera.position.distanceTo(controls.target);
let dirty = true;  // the view needs drawing: idle pages draw nothing
let following = Boolean(state.camera_path);  // the view follows the movie's camera until the viewer turns it
controls.addEventListener('change', () => { dirty = true; });
controls.addEventListener('start', () => { following = false; });
if (!mask) {
  const sky = new THREE.HemisphereLight(0xffffff, 0x666666, 2.0), headlight = new THREE.DirectionalLight(0xffffff, 1.5);
  headlight.position.set(0.5, 1, 1);
  for (const light of [sky, headlight]) light.layers.enable(INSET_LAYER);
  scene.add(sky);
  camera.add(headlight);
  scene.add(camera);
}

// The movies' tag inset, at the view's bottom right: the tag from above its demonstrator, i to the
// right and -k up.
const inset = mask ? null : state.inset;
let insetTag = null, insetCamera = null;
if (inset) {
  const half = inset.span / 2;
  insetCamera = new THREE.OrthographicCamera(-half, half, half, -half, 0.01, 100);
  insetCamera.layers.set(INSET_LAYER);
}
const insetBackdrop = inset ? new THREE.Color().setRGB(...inset.backdrop) : null;

function insetSquare() {
  const width = canvas.clientWidth, height = canvas.clientHeight;
  const side = Math.round(0.3 * Math.min(width, height)), margin = Math.round(0.03 * height);
  return { x: width - side - margin, y: margin, side };  // from the bottom left, in CSS pixels
}

function renderInset() {
  if (!insetTag) return;
  const { x, y, side } = insetSquare();
  const centre = new THREE.Box3().setFromObject(insetTag).getCenter(new THREE.Vector3());
  insetCamera.position.copy(centre).addScaledVector(new THREE.Vector3().fromArray(inset.toward), 10);
  insetCamera.up.fromArray(inset.up);
  insetCamera.lookAt(centre);
  const background = scene.background;
  scene.background = insetBackdrop;
  renderer.setViewport(x, y, side, side);
  renderer.setScissor(x, y, side, side);
  renderer.setScissorTest(true);
  renderer.render(scene, insetCamera);
  renderer.setScissorTest(false);
  renderer.setViewport(0, 0, canvas.clientWidth, canvas.clientHeight);
  scene.background = background;
}

// The rotation ball (--rotation-ball) at the view's right above the inset, under two lines of
// captions (and one of the narration), as in the movies; under the readout where the page is one column.
const ballView = state.ball && !mask ? new BallView(element('ball'), state.ball) : null;
if (ballView) document.body.classList.add('ball');

function placeBall() {
  if (!ballView) return;
  const { y, side } = insetSquare(), height = canvas.clientHeight, margin = Math.round(0.03 * height);
  const em = parseFloat(getComputedStyle(element('ball')).fontSize);
  const captions = parseFloat(getComputedStyle(element('texts')).fontSize) * (0.4 + 2 * 1.25 + (subtitles.length ? 1.6 : 0) + 0.4);
  const bottom = y + side + margin, around = 2 * 1.25 * em, under = 1.5 * em;
  const diameter = Math.max(0, Math.min(side, height - bottom - captions - around - under));
  const style = element('ball').style;
  style.setProperty('--ball-width', `${diameter + around}px`);
  style.setProperty('--ball-height', `${diameter + around + under}px`);
  style.setProperty('--ball-right', `${margin}px`);
  style.setProperty('--ball-bottom', `${bottom}px`);
}

/** The ball at frame f: the lesson's path, or taken over, the path of the lesson's rotations up to
 * the frame paused and the live moves' after it (qd_core.js's ballPath, the core's path). */
function showBall(f) {
  if (!ballView) return;
  if (!live) { ballView.show(state.ball, f - first); return; }
  const paused = frameAt(live.pausedAt) - first, keyed = live.run.builder.q;
  if (!live.ball || live.ball.count !== keyed.length) {
    const lesson = state.states[state.belts[0]].slice(0, paused + 1).map((s) => s.q);
    live.ball = { count: keyed.length, path: core.ballPath([...lesson, ...keyed.slice(1)]) };
  }
  ballView.show(live.ball.path, paused + live.run.state().frame);
}

function placeInsetFrame() {
  const frame = element('inset-frame');
  if (!insetTag) return;
  const { x, y, side } = insetSquare(), border = 3;
  Object.assign(frame.style, { left: `${x - border}px`, top: `${canvas.clientHeight - y - side - border}px`,
                               width: `${side}px`, height: `${side}px` });
  frame.classList.add('shown');
}

// --- typeset texts: the readout and the captions, glyph for glyph as typeset.py places them ----

const SVG = 'http://www.w3.org/2000/svg';
const axisColour = Object.fromEntries(Object.entries(state.axes || {})
  .map(([axis, rgb]) => [axis, `#${new THREE.Color().setRGB(...rgb).getHexString()}`]));
for (const axis of 'ijk') document.querySelectorAll(`b.${axis}`).forEach((b) => { b.style.color = axisColour[axis]; });

/** Set ``glyphs`` into ``svg`` (viewBox in ems, ``box``: [x, y, width, height]) and size it in ems. */
function setGlyphs(svg, glyphs, box) {
  if (svg.childElementCount !== glyphs.length) svg.replaceChildren(...glyphs.map(() => document.createElementNS(SVG, 'text')));
  glyphs.forEach((g, n) => {
    const slot = svg.children[n];
    slot.textContent = g.character;
    slot.setAttribute('x', g.x);
    slot.setAttribute('y', -g.y);
    slot.setAttribute('font-size', g.scale);
    slot.setAttribute('font-weight', g.style === 'bold' ? 'bold' : 'normal');
    slot.style.fill = g.style === 'bold' ? axisColour[g.character] || '' : '';
  });
  svg.setAttribute('viewBox', box.join(' '));
  svg.style.width = `${box[2]}em`;
  svg.style.height = `${box[3]}em`;
}

const typeset = state.belts.length === 1 && layout ? element('typeset') : null;
if (typeset) document.body.classList.add('typeset');
let readoutWidth = null;

function showReadout(w, text) {
  element('readout').textContent = text;
  if (!typeset) return;
  const glyphs = core.readoutGlyphs(w, layout, angles);
  if (readoutWidth === null) readoutWidth = Math.max(...glyphs.map((g) => g.x + g.scale * 0.8)) + 0.2;
  setGlyphs(typeset, glyphs, [-0.1, -1.1, readoutWidth, 2.6]);
  typeset.setAttribute('aria-label', text);
}

let captionShown = null;

/** The caption, typeset as the movie's (bold i, j, k in the axes' colours, raised exponents, true
 * minus signs), wrapped as the movie wraps it where the view is wide enough, else to the view. */
function showCaption(text) {
  const fontPx = parseFloat(getComputedStyle(element('texts')).fontSize);
  const room = 0.96 * stage.clientWidth / fontPx - 0.6;
  const width = Math.max(4, Math.min(core.captionWidth(state.resolution, layout), room));
  const key = `${width.toFixed(3)} ${text}`;
  if (key === captionShown) return;
  captionShown = key;
  const svg = element('caption');
  element('spoken').textContent = text;
  svg.setAttribute('aria-label', text);
  if (!text) { svg.replaceChildren(); return; }
  const lines = core.wrap(text, width, layout);
  const glyphs = core.layoutLines(lines.join('\n'), layout, 'center');
  const widest = Math.max(...lines.map((line) => {
    const set = core.typesetLine(line, layout);
    return set.length ? Math.max(...set.map((g) => g.x + layout.advances[`${g.style} ${g.character}`] * g.scale)) : 0;
  }));
  const pad = 0.3;
  setGlyphs(svg, glyphs, [-widest / 2 - pad, -1.05, widest + 2 * pad, (lines.length - 1) * layout.line_spacing + 1.4]);
}

function cueAt(list, milliseconds) {
  const cue = list.find((c) => c.start <= milliseconds && milliseconds < c.end);
  return cue ? cue.text : '';
}

// --- the lesson's clock: seconds from the first frame, the sound its master while it plays -----

let t = 0, playing = false, speed = 1, before = performance.now(), clockAt = before;
let sound = null;  // the narration's <audio>, when the lesson has one
let mixer = null, actions = [];

function frameAt(seconds) { return Math.min(last, first + Math.floor(seconds * fps + 1e-6)); }
function shownFrame() { return live ? frameAt(live.pausedAt) : frameAt(t); }

function status(text) { element('status').textContent = text; }

function controlsShow() {
  const on = playing && !live;
  element('play').textContent = on ? 'pause' : 'play';
  element('play').setAttribute('aria-label', on ? 'pause' : 'play');
  element('scrub').value = shownFrame();
  const clock = (s) => `${Math.floor(s / 60)}:${(s % 60).toFixed(1).padStart(4, '0')}`;
  element('time').textContent = `${clock(live ? live.pausedAt : t)} / ${clock(lastTime + 1 / fps)}`;
  element('scrub').setAttribute('aria-valuetext', `${(live ? live.pausedAt : t).toFixed(1)} seconds`);
}

function soundCovers(seconds) { return sound !== null && seconds < sound.duration - 1e-3; }

/** Play the lesson from the time shown (from the start at its end); after a take-over, resume. A
 * promise: it rejects if the browser keeps the sound from starting (then nothing plays). */
async function play() {
  if (live) return resume();
  if (t >= lastTime) seek(0);
  playing = true;
  clockAt = performance.now();
  controlsShow();
  if (soundCovers(t)) {
    sound.playbackRate = speed;
    try {
      await sound.play();
    } catch (error) {
      playing = false;
      controlsShow();
      status('The browser kept the sound from starting: press play.');
      throw error;
    }
  }
  status('');
  return lessonState();
}

function pause() {
  catchUp();
  playing = false;
  if (sound) sound.pause();
  controlsShow();
  return lessonState();
}

/** Show the lesson at ``seconds`` (after a take-over, back in the lesson), playing on if it was. */
function seek(seconds) {
  if (live) leaveLive();
  t = Math.min(lastTime, Math.max(0, Number(seconds) || 0));
  clockAt = performance.now();
  if (sound) {
    sound.currentTime = Math.min(t, sound.duration);
    if (playing && soundCovers(t) && sound.paused) sound.play().catch(() => pause());
    if (!soundCovers(t)) sound.pause();
  }
  dirty = true;
  update();
  return lessonState();
}

/** Bring the lesson's time up to now, however seldom the page draws: the sound's time while it
 * plays, else the clock's at the chosen speed; paused at the end. */
function catchUp() {
  const now = performance.now(), seconds = (now - clockAt) / 1000;
  clockAt = now;
  if (!playing || live) return;
  if (soundCovers(t) && !sound.ended) {
    if (!sound.paused) t = Math.max(t, Math.min(sound.currentTime, lastTime));  // the sound's clock; until it starts, wait
  } else t += seconds * speed;
  if (t >= lastTime) {
    t = lastTime;
    playing = false;
    if (sound) sound.pause();
  }
}

// --- the held states: stepping ---------------------------------------------------------------

const holds = (state.holds || []).map(([a, b]) => ({ start: (a - first) / fps, end: (b + 1 - first) / fps }));

function holdIndex(seconds) {  // the last hold that starts at or before ``seconds``
  let found = -1;
  holds.forEach((hold, n) => { if (hold.start <= seconds + 1e-6) found = n; });
  return found;
}

/** The next held state's start (paused there); false at the last. */
function next() {
  const from = live ? live.pausedAt : t;
  const target = holds.find((hold) => hold.start > from + 1e-6);
  pause();
  if (!target) { if (live) seek(from); return false; }
  seek(target.start);
  return lessonState();
}

/** The held state before the one shown (or the one a move left, during the move), paused there. */
function previous() {
  const from = live ? live.pausedAt : t, n = holdIndex(from);
  const target = n >= 0 && from < holds[n].end - 1e-6 ? n - 1 : n;
  pause();
  seek(target >= 0 ? holds[target].start : 0);
  return lessonState();
}

// --- taking over: the demonstrator live from the state shown ----------------------------------

const zUp = new THREE.Matrix4().makeRotationX(-Math.PI / 2);  // Blender's Z-up world in three.js's Y-up
const zUpInverse = new THREE.Matrix4().makeRotationX(Math.PI / 2);
let live = null;  // {run: LiveRun, pausedAt: the lesson's time}
let lessonBelts = [], lessonTags = [], liveBelt = null, placement = null;

function buildLive(names) {
  if (!takeOver) return;
  const byName = new Map([...names].map(([object, name]) => [name, object]));
  lessonBelts = takeOver.belt_nodes.map((name) => byName.get(name)).filter(Boolean);
  lessonTags = takeOver.tag_nodes.map((name) => byName.get(name)).filter(Boolean);
  const exported = {};
  for (const belt of lessonBelts) belt.traverse((part) => { if (part.isMesh) for (const m of [part.material].flat()) exported[m.name] = m; });
  const white = new THREE.MeshBasicMaterial({ color: 0xffffff, side: THREE.DoubleSide });
  const materials = ['front', 'back', 'edge'].map((part) => {
    if (mask) return white;
    const found = exported[takeOver.shape.materials[part]];
    if (found) return found;
    return new THREE.MeshStandardMaterial({ color: new THREE.Color().setRGB(...takeOver.shape.colours[part]),
                                            side: THREE.DoubleSide, flatShading: true, roughness: 0.6 });
  });
  const world = new THREE.Group();
  world.matrixAutoUpdate = false;
  world.matrix.copy(zUp);
  placement = new THREE.Group();
  placement.matrixAutoUpdate = false;
  placement.matrix.set(...takeOver.shape.matrix.flat());
  liveBelt = beltMesh(takeOver.shape, materials);
  placement.add(liveBelt);
  world.add(placement);
  world.visible = false;
  scene.add(world);
  liveBelt.userData.world = world;
}

function lessonState() {
  catchUp();
  const f = shownFrame(), belt = state.belts[0];
  const at = belt !== undefined ? state.states[belt][f - first] : null;
  if (live) {
    const shown = live.run.state();
    return { q: shown.q, w: shown.w, time: live.pausedAt, live: true, frame: f };
  }
  return { q: at ? at.q.slice() : null, w: at ? at.w.slice() : null, time: t, live: false, frame: f };
}

function enterLive() {
  if (live) return true;
  if (!takeOver || !liveBelt) { status('This lesson has more than one demonstrator: it can be played, not taken over.'); return false; }
  pause();
  const f = frameAt(t);
  live = { run: new LiveRun({ pace: takeOver.pace, settings: takeOver.settings, start: { w: state.states[state.belts[0]][f - first].w },
                              resolution: state.resolution, layout }), pausedAt: t };
  for (const belt of lessonBelts) belt.visible = false;
  liveBelt.userData.world.visible = true;
  document.body.classList.add('live');
  element('resume').disabled = false;
  status('');
  dirty = true;
  return true;
}

function leaveLive() {
  if (!live) return;
  t = live.pausedAt;
  live = null;
  for (const belt of lessonBelts) belt.visible = true;
  liveBelt.userData.world.visible = false;
  document.body.classList.remove('live');
  element('resume').disabled = true;
  shown = null;
  dirty = true;
}

/** Back to the lesson at the time it was paused, in the lesson's state, and play on. */
function resume() {
  const at = live ? live.pausedAt : t;
  leaveLive();
  seek(at);
  return play();
}

function poseLiveTag(q, w) {
  const pose = tagPose(q, w, takeOver.shape);
  const local = new THREE.Matrix4().compose(pose.position, pose.quaternion, new THREE.Vector3(1, 1, 1));
  const world = zUp.clone().multiply(placement.matrix).multiply(local).multiply(zUpInverse);
  for (const tag of lessonTags) world.decompose(tag.position, tag.quaternion, tag.scale);
}

/** Key ``program`` live from the state shown (taking over if the lesson plays); resolves when played. */
function run(program) {
  if (!enterLive()) return Promise.reject(new Error(element('status').textContent));
  return reported(live.run.run(program), status);
}

// --- drawing ---------------------------------------------------------------------------------

let shown = null;

function resize() {
  renderer.setSize(canvas.clientWidth, canvas.clientHeight, false);
  fitCamera(camera, view, canvas.clientWidth / canvas.clientHeight);
  placeInsetFrame();
  placeBall();
  captionShown = null;
  shown = null;
}

function followCamera(f) {
  if (!following || reducedMotion.matches || !state.camera_path) return;
  const [x, y, z, qx, qy, qz, qw] = state.camera_path[f - first];
  camera.position.set(x, y, z);
  camera.quaternion.set(qx, qy, qz, qw);
  controls.target.copy(camera.position).addScaledVector(new THREE.Vector3(0, 0, -1).applyQuaternion(camera.quaternion), viewDepth);
  dirty = true;
}

function update() {
  const f = shownFrame();
  if (live) {
    const { q, w, frame } = live.run.state();
    if (frame !== live.drawn) {
      live.drawn = frame;
      showBelt(liveBelt, w, takeOver.shape);
      poseLiveTag(q, w);
      showReadout(w, core.textOf(core.readoutGlyphs(w, layout, angles), layout));  // as the baked frames' text
      showCaption(live.run.caption());
      showBall(f);
      element('subtitle').textContent = '';
      dirty = true;
    }
  } else {
    if (mixer) {  // posed at a time, never advanced: the exporter writes frame f at time f / fps
      const frame = Math.min(last, first + t * fps);
      for (const action of actions) action.time = Math.min(frame / fps, action.getClip().duration);
      mixer.update(0);
    }
    if (f !== shown) {
      shown = f;
      // as the movie: both lines for one belt, q alone for each of several
      const text = state.belts.map((belt) => state.states[belt][f - first].readout)
        .map((words) => (state.belts.length > 1 ? words.split('\n')[0] : words)).join('\n');
      showReadout(state.belts.length ? state.states[state.belts[0]][f - first].w : [0, 0, 0], text);
      const milliseconds = Math.round((f - first) * 1000 / fps);  // whole milliseconds, as the cues are written
      showCaption(cueAt(cues, milliseconds));
      showBall(f);
      followCamera(f);
      dirty = true;
    }
    const words = cueAt(subtitles, Math.round(t * 1000));  // the narration's cues, at the sound's times
    if (element('subtitle').textContent !== words) element('subtitle').textContent = words;
  }
  controlsShow();
  if (!dirty && !playing) return;
  dirty = false;
  renderer.render(scene, camera);
  renderInset();
  if (sound && !live) {  // what is heard as each frame is drawn: the sound's time, the frame's
    drawn.push([sound.currentTime, (f - first) / fps, t, sound.paused]);
    if (drawn.length > 2000) drawn.splice(0, 1000);
  }
}
const drawn = [];

function tick(now) {
  const seconds = (now - before) / 1000;
  before = now;
  if (live) live.run.tick(seconds); else catchUp();
  update();
  requestAnimationFrame(tick);
}

// --- the viewer's controls: buttons, keys ------------------------------------------------------

function setFrame(frame) { pause(); seek((Math.min(last, Math.max(first, frame)) - first) / fps); }
function stepFrame(direction) { setFrame(shownFrame() + direction); }
function setCaptions(on) {
  document.body.classList.toggle('no-captions', !on);
  element('captions').setAttribute('aria-pressed', String(on));
}

function turnView(azimuth, polar, scale = 1) {
  following = false;
  const offset = camera.position.clone().sub(controls.target);
  const up = camera.up.clone().normalize(), right = new THREE.Vector3().crossVectors(offset, up).normalize();
  offset.applyAxisAngle(up, azimuth).applyAxisAngle(right, polar).multiplyScalar(scale);
  camera.position.copy(controls.target).add(offset);
  camera.lookAt(controls.target);
  controls.update();
  dirty = true;
}

function firstViewAgain() {
  camera.position.copy(firstView.position);
  camera.quaternion.copy(firstView.quaternion);
  controls.target.copy(firstView.target);
  controls.update();
  following = Boolean(state.camera_path);
  shown = null;
  dirty = true;
}

element('scrub').min = first;
element('scrub').max = last;
element('scrub').addEventListener('input', (event) => setFrame(+event.target.value));
element('play').addEventListener('click', () => { (playing && !live ? Promise.resolve(pause()) : play()).catch(() => {}); });
element('next').addEventListener('click', () => next());
element('previous').addEventListener('click', () => previous());
element('resume').addEventListener('click', () => { resume().catch(() => {}); });
element('speed').addEventListener('change', (event) => {
  speed = +event.target.value;
  if (sound) sound.playbackRate = speed;
});
element('captions').addEventListener('click', () => setCaptions(document.body.classList.contains('no-captions')));
element('mute').addEventListener('click', () => {
  sound.muted = !sound.muted;
  element('mute').setAttribute('aria-pressed', String(!sound.muted));
});
wireKeys((token) => run(token).catch(() => {}));

const KEYS = {
  ' ': () => element('play').click(), PageDown: next, PageUp: previous, ArrowRight: next, ArrowLeft: previous,
  ',': () => stepFrame(-1), '.': () => stepFrame(1), Home: () => { pause(); seek(0); }, End: () => { pause(); seek(lastTime); },
  Escape: () => { if (live) resume().catch(() => {}); }, c: () => element('captions').click(),
  m: () => { if (sound) element('mute').click(); }, '+': () => turnView(0, 0, 0.85), '=': () => turnView(0, 0, 0.85),
  '-': () => turnView(0, 0, 1 / 0.85), v: firstViewAgain,
};
const TURNS = { ArrowLeft: [-0.15, 0], ArrowRight: [0.15, 0], ArrowUp: [0, -0.1], ArrowDown: [0, 0.1] };
window.addEventListener('keydown', (event) => {
  const target = event.target, tag = target.tagName;
  if (event.ctrlKey || event.metaKey || event.altKey) return;
  if ((tag === 'INPUT' && target.type !== 'range') || tag === 'SELECT' || tag === 'TEXTAREA') {
    if (event.key === 'Escape') KEYS.Escape();
    return;  // typing a number or choosing an axis
  }
  if (tag === 'INPUT' && event.key.startsWith('Arrow')) return;  // the time slider's own steps
  if (tag === 'BUTTON' && (event.key === ' ' || event.key === 'Enter')) return;  // the button's own press
  if (tag === 'SUMMARY' && (event.key === ' ' || event.key === 'Enter')) return;
  let action = null;
  if (event.shiftKey && TURNS[event.key]) action = () => turnView(...TURNS[event.key]);
  else if (event.key in KEY_MOVES) action = () => run(tokenOf(KEY_MOVES[event.key])).catch(() => {});
  else if (KEYS[event.key]) action = KEYS[event.key];
  if (action) { event.preventDefault(); action(); }
});
new ResizeObserver(() => { if (mixer) { resize(); update(); } }).observe(canvas);  // the window, or the readout's row
reducedMotion.addEventListener('change', () => { if (reducedMotion.matches) firstViewAgain(); });

// --- loading ---------------------------------------------------------------------------------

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
  buildLive(names);
}

function loadSound() {
  const text = element('qd-sound').textContent.trim();
  if (!text || !state.sound) return Promise.resolve();
  sound = new Audio(URL.createObjectURL(new Blob([base64Bytes(text)], { type: state.sound.type })));
  sound.preload = 'auto';
  element('mute').hidden = false;
  element('mute').setAttribute('aria-pressed', 'true');
  sound.addEventListener('ended', () => { if (playing) dirty = true; });
  return new Promise((done, fail) => {
    sound.addEventListener('loadedmetadata', done, { once: true });
    sound.addEventListener('error', () => fail(new Error('the sound did not decode')), { once: true });
  });
}

const ready = Promise.all([
  gunzip(base64Bytes(element('qd-glb').textContent)).then((glb) => new GLTFLoader().parseAsync(glb, '')),
  loadSound(),
]).then(([gltf]) => {
  prepare(gltf);
  resize();
  seek(0);
  document.body.classList.add('ready');
  stage.setAttribute('aria-busy', 'false');
  requestAnimationFrame(tick);
}, (error) => {
  const notice = element('loading');
  notice.textContent = `The lesson could not load: ${error.message}`;
  notice.classList.add('failed');
  throw error;
});

const lesson = {
  ready,
  play,
  pause,
  seek,
  resume,
  next,
  previous,
  holds: () => holds.map((hold) => ({ ...hold })),
  idle: () => (live ? live.run.idle().then(() => lessonState()) : Promise.resolve(lessonState())),
  state: lessonState,
};

// For scripts, tests and course pages: the lesson, the live demonstrator, the frame shown.
window.qd = {
  ready,
  lesson,
  live: {
    run,
    state: () => (live ? live.run.state() : { q: lessonState().q, w: lessonState().w, frame: shownFrame() }),
    // taken over: the live frames keyed (from the frame paused, its index in the lesson), else null
    frames: () => (live ? { w: live.run.builder.w, q: live.run.builder.q, paused: frameAt(live.pausedAt) - first } : null),
    idle: () => lesson.idle(),
    caption: () => element('caption').getAttribute('aria-label'),
    core,
  },
  setFrame,
  step: (direction) => (direction > 0 ? next() : previous()),
  play,
  pause,
  frame: () => { catchUp(); return shownFrame(); },
  readout: () => element('readout').textContent,
  ball: () => (ballView ? ballView.state() : null),  // the rotation ball drawn (BallView.state), or null
  caption: () => element('caption').getAttribute('aria-label'),
  sound: () => sound,
  drawn: () => drawn.splice(0),  // [the sound's time, the frame's time, the lesson's time, paused] a frame drawn since
  view: () => ({ position: camera.position.toArray(), quaternion: camera.quaternion.toArray(), target: controls.target.toArray() }),
};
