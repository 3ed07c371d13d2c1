// The live demonstrator, shared by the pages (live.js, twin.js): moves keyed at the page's pace
// from a state and played in real time (qd_core.js computes them), and the belt drawn from its
// state w (section 4.2, eq. 13-14).
import * as THREE from 'three';
import * as core from 'qd/core';

/** The ribbon's faces for ``samples`` samples of 4 vertices (core.belt.Ribbon's order): the top
 * (+n) in the front's material, the bottom in the back's, the edges and ends in the third. */
function ribbonFaces(samples) {
  const groups = [[], [], []];
  for (let k = 0; k + 1 < samples; k++) {
    const [a, b] = [4 * k, 4 * k + 4];
    groups[0].push(a, a + 1, b + 1, a, b + 1, b);
    groups[1].push(a + 2, b + 3, a + 3, a + 2, b + 2, b + 3);
    groups[2].push(a, b, b + 2, a, b + 2, a + 2, a + 1, a + 3, b + 3, a + 1, b + 3, b + 1);
  }
  const end = 4 * (samples - 1);
  groups[2].push(0, 2, 3, 0, 3, 1, end, end + 1, end + 3, end, end + 3, end + 2);
  const geometry = new THREE.BufferGeometry();
  geometry.setIndex(groups.flat());
  let start = 0;
  groups.forEach((indices, n) => { geometry.addGroup(start, indices.length, n); start += indices.length; });
  return geometry;
}

/** A mesh of the belt whose vertices ``showBelt`` writes, in the belt's own frame (Blender's
 * Z-up coordinates, as the exporter's ``shape``: samples, half_width, thickness, length). */
export function beltMesh(shape, materials) {
  const geometry = ribbonFaces(shape.samples);
  geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(12 * shape.samples), 3));
  const mesh = new THREE.Mesh(geometry, materials);
  mesh.frustumCulled = false;
  return mesh;
}

/** Write the belt of state w into ``mesh`` (beltMesh's). */
export function showBelt(mesh, w, shape) {
  const positions = mesh.geometry.getAttribute('position');
  core.ribbon(w, shape, positions.array);
  positions.needsUpdate = true;
}

/** Where the tag of state (q, w) sits in the belt's frame: its position and rotation. */
export function tagPose(q, w, shape) {
  return {
    position: new THREE.Vector3().fromArray(core.spinePoint(w, 1, shape.length)),
    quaternion: new THREE.Quaternion(q[1], q[2], q[3], q[0]),
  };
}

/**
 * The demonstrator keyed live: moves queued at ``pace`` after a start state (``start.w``, through
 * Demonstrator.from_geodesic: the twist carried, not only q) or from 1 after the pace's lead-in,
 * played at the pace's frame rate by ``tick``. ``resolution`` and ``layout`` are the frame and
 * the glyph metrics a program's captions must fit (as the command line checks them).
 */
export class LiveRun {
  constructor({ pace, settings = {}, start = null, resolution, layout }) {
    this.pace = { ...core.DEFAULT_PACE, ...pace };
    this.resolution = resolution;
    this.layout = layout;
    const demonstrator = start
      ? core.Demonstrator.fromGeodesic(start.w, settings.epsilon, settings.s_max, settings.belt_trick)
      : new core.Demonstrator(settings.epsilon, settings.s_max, settings.belt_trick);
    this.builder = new core.Builder(this.pace, demonstrator);
    this.builder.leadIn(start ? 0 : this.pace.lead_in_seconds);
    // Taken over, the start state has been on screen as long as the lesson was paused: its
    // caption is not held again before the first move (the moves' captions are).
    this.captionsToRead = start ? (builder) => core.cues(builder).filter((cue) => cue.start > 0) : core.cues;
    this.cues = core.cues(this.builder);
    this.playhead = 0;
    this.playing = true;
    this.waiting = [];
  }

  get last() { return this.builder.w.length - 1; }

  /** The frame shown (an index into the run's frames). */
  shown() { return Math.min(this.last, Math.floor(this.playhead + 1e-6)); }

  state() {
    const f = this.shown();
    return { q: this.builder.q[f].slice(), w: this.builder.w[f].slice(), frame: f };
  }

  /** The caption at the frame shown (the steps' words, as the movies caption them). */
  caption() {
    const t = core.roundHalfEven(this.shown() * 1000 / this.pace.fps);
    const cue = this.cues.find((c) => c.start <= t && t < c.end);
    return cue ? cue.text : '';
  }

  /** Key ``program`` after the moves queued (what the command line takes, checked first), each
   * caption on screen long enough to read (core.readable, as a movie's captions.readable); a
   * promise that resolves when its moves have played. A program refused rejects and changes nothing. */
  run(program) {
    const builder = this.builder;
    const saved = { w: builder.w.slice(), q: builder.q.slice(), segments: builder.segments.slice(), state: builder.demonstrator.state };
    try {
      const moves = core.acceptProgram(program, this.resolution, this.layout, builder.demonstrator);
      for (const move of moves) builder.move(move);
      core.readable(builder, this.captionsToRead);
    } catch (error) {
      Object.assign(builder, { w: saved.w, q: saved.q, segments: saved.segments });
      builder.demonstrator.set(saved.state.q, saved.state.w);
      return Promise.reject(error);
    }
    this.playing = true;
    this.cues = core.cues(builder);
    return this.idle();
  }

  /** A promise that settles when the moves queued so far have played. */
  idle() {
    const end = this.last;
    if (this.shown() >= end) return Promise.resolve(this.state());
    return new Promise((done) => this.waiting.push({ end, done }));
  }

  /** Advance the playhead by ``seconds`` of real time; whether the frame shown changed. */
  tick(seconds) {
    const before = this.shown();
    if (this.playing) this.playhead = Math.min(this.last, this.playhead + seconds * this.pace.fps);
    this.waiting = this.waiting.filter((w) => (this.shown() >= w.end ? (w.done(this.state()), false) : true));
    return this.shown() !== before;
  }

  /** Show frame ``frame`` and stop there. */
  seek(frame) {
    this.playing = false;
    this.playhead = Math.min(this.last, Math.max(0, frame));
  }

  /** The pace for the moves keyed from now on (those keyed keep theirs). */
  setPace(pace) {
    this.pace = { ...this.pace, ...pace };
    const next = new core.Builder(this.pace, this.builder.demonstrator);
    Object.assign(this.builder, { pace: this.pace, caps: next.caps });
  }
}

/** The moves the keys name (keys.html's buttons): i, j, k, shift for minus, r, t, h. */
export const KEY_MOVES = { i: 'i', j: 'j', k: 'k', I: '-i', J: '-j', K: '-k', r: 'reset', t: 'trick', h: 'hold' };

/** The token of a move a key or button names: the hold is the one its axis and angle fields ask for. */
export function tokenOf(move) {
  const field = (id) => document.getElementById(id).value;
  return move === 'hold' ? `hold:${field('hold-axis')}:${field('hold-degrees')}` : move;
}

/** Each take-over button keys its move through ``press(token)``. */
export function wireKeys(press) {
  document.querySelectorAll('[data-move]').forEach((button) => button.addEventListener('click', () => press(tokenOf(button.dataset.move))));
}

/** ``played`` (a run's promise) with its refusal written by ``status``, which is cleared now. */
export function reported(played, status) {
  played.catch((error) => status(error.message));
  status('');
  return played;
}
