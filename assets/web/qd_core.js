// The demonstrator's mathematics in the page: a port of qd_addon/core (quat, belt, demonstrator)
// and qd_addon/presentation (program, pacing, captions, typeset's readout), function for function,
// so that fixtures written by the Python core check it (tests/web/test_live.py). No DOM here.

const PI = Math.PI;
export const AXES = { i: [1, 0, 0], j: [0, 1, 0], k: [0, 0, 1], '-i': [-1, 0, 0], '-j': [0, -1, 0], '-k': [0, 0, -1] };
const ONE = [1, 0, 0, 0], MINUS_ONE = [-1, 0, 0, 0], K = [0, 0, 1];
const PI_BELOW = PI * (1 - 2 ** -50);
const BISECTIONS = 60, FULL_SWING = 0.95, SNAP_DISTANCE = 1e-6;
export const MAX_STEPS = 100000;

// --- quat (section 2, eq. 4-7) ---------------------------------------------------------------

const length = (v) => Math.sqrt(v.reduce((sum, c) => sum + c * c, 0));
const hypot = (v) => Math.hypot(...v);
const scaled = (v, f) => v.map((c) => f * c);
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];

export function product(p, q) {
  const [w1, x1, y1, z1] = p, [w2, x2, y2, z2] = q;
  return [w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
          w1 * y2 + y1 * w2 + z1 * x2 - x1 * z2, w1 * z2 + z1 * w2 + x1 * y2 - y1 * x2];
}
const conjugate = (q) => [q[0], -q[1], -q[2], -q[3]];

/** e^w = cos|w| + sin|w| w/|w| (section 2.1). */
export function exp(w) {
  const half = hypot(w);
  if (half === 0) return [1, 0, 0, 0];
  const scale = Math.sin(half) / half;
  return [Math.cos(half), scale * w[0], scale * w[1], scale * w[2]];
}

/** R(q) v = q v q^-1 (eq. 7) for a unit q. */
export function rotate(q, v) {
  const u = q.slice(1), uv = cross(u, v), uuv = cross(u, uv);
  return [0, 1, 2].map((n) => v[n] + 2 * (q[0] * uv[n] + uuv[n]));
}

function principalLog(q, directionAtMinusOne) {
  const sinHalf = hypot(q.slice(1));
  if (sinHalf === 0) return q[0] > 0 ? [0, 0, 0] : scaled(directionAtMinusOne, PI);
  return scaled(q.slice(1), Math.atan2(sinHalf, q[0]) / sinHalf);
}
const normalized = (q) => scaled(q, 1 / Math.sqrt(q.reduce((s, c) => s + c * c, 0)));

// --- the belt (section 4.2, eq. 13-14) --------------------------------------------------------

const T0 = [0, 0, 1], B0 = [1, 0, 0], N0 = [0, 1, 0];
const SMALL_ANGLE = 1e-4, STRAIGHT = 1e-12;

function rodrigues(u, v, phi) {  // R_u(phi) v = cos phi v + sin phi (u x v) + (1 - cos phi) u (u.v)
  const c = Math.cos(phi), s = Math.sin(phi), uv = cross(u, v), along = dot(u, v);
  return [0, 1, 2].map((n) => c * v[n] + s * uv[n] + (1 - c) * u[n] * along);
}

function axisAndAngle(w) {
  const half = Math.sqrt(dot(w, w));
  return [half > 0 ? scaled(w, 1 / half) : T0, 2 * half];
}

/** The spine x(s) = length * integral_0^s t (eq. 14), in closed form. */
export function spinePoint(w, s, beltLength = 1) {
  const [u, theta] = axisAndAngle(w);
  let S, C;
  if (theta > SMALL_ANGLE) {
    S = Math.sin(s * theta) / theta;
    C = (1 - Math.cos(s * theta)) / theta;
  } else {
    const x2 = (s * theta) ** 2;
    S = s * (1 - x2 / 6 + x2 * x2 / 120);
    C = s * (s * theta) * (0.5 - x2 / 24 + x2 * x2 / 720);
  }
  const ut = cross(u, T0), along = dot(u, T0);
  return [0, 1, 2].map((n) => beltLength * (S * T0[n] + C * ut[n] + (s - S) * u[n] * along));
}

/** The ribbon of state w: x(s) +- rho b(s) +- (thickness/2) n(s), 4 vertices a sample in the
 * order of core.belt.Ribbon: (+b, +n), (-b, +n), (+b, -n), (-b, -n). */
export function ribbon(w, shape, out = new Float32Array(12 * shape.samples)) {
  const { samples, half_width: rho, thickness, length: beltLength } = shape;
  const half = Math.sqrt(dot(w, w));
  const u = 2 * half < STRAIGHT ? T0 : scaled(w, 1 / half), theta = 2 * half < STRAIGHT ? 0 : 2 * half;
  const h = 0.5 * thickness, corners = [[rho, h], [-rho, h], [rho, -h], [-rho, -h]];
  for (let k = 0; k < samples; k++) {
    const s = k / (samples - 1), x = spinePoint(u.map((c) => c * theta / 2), s, beltLength);
    const b = rodrigues(u, B0, s * theta), n = rodrigues(u, N0, s * theta);
    corners.forEach(([a, c], corner) => {
      for (let m = 0; m < 3; m++) out[12 * k + 3 * corner + m] = x[m] + a * b[m] + c * n[m];
    });
  }
  return out;
}

// --- the regulated demonstrator (sections 4.1, 4.3, 5.1; eq. 12, 16-18) -----------------------

function angleBetween(a, b) {
  return Math.atan2(hypot(cross(a, b)), dot(a, b));
}

export function equatorDistance(w0, w1) {
  if (Math.max(hypot(w0), hypot(w1)) <= PI / 2) return 0;
  return angleBetween(w0, w1);
}

function defaultBeltTrickAxis(d) {
  let axis = 0;
  for (let n = 1; n < 3; n++) if (Math.abs(d[n]) < Math.abs(d[axis])) axis = n;
  const p = [0, 1, 2].map((n) => (n === axis ? 1 : 0) - d[axis] * d[n]);
  return scaled(p, 1 / hypot(p));
}

export const equal = (a, b) => a.every((c, n) => c === b[n]);

export class Demonstrator {
  constructor(epsilon = 0.02, sMax = 0.1, beltTrick = 'automatic') {
    if (!(epsilon >= 0.0005 && epsilon <= 0.5)) throw new RangeError(`epsilon must be in [0.0005, 0.5], got ${epsilon}`);
    if (!(sMax >= 0.005 && Number.isFinite(sMax))) throw new RangeError(`s_max must be at least 0.005, got ${sMax}`);
    if (!['automatic', 'explicit'].includes(beltTrick)) throw new RangeError(`unknown belt trick mode ${beltTrick}`);
    Object.assign(this, { epsilon, sMax, mode: beltTrick });
    this.reset();
  }

  get state() { return { q: this.q.slice(), w: this.w.slice() }; }
  get atMinusOne() { return equal(this.q, MINUS_ONE); }

  set(q, w) {
    this.q = q.slice();
    this.w = hypot(w) > PI_BELOW ? scaled(w, PI_BELOW / hypot(w)) : w.slice();
    return this.state;
  }

  reset() { return this.set(ONE, [0, 0, 0]); }

  beltTrickSteps() { return Math.ceil(PI / this.sMax); }
  passageSteps() { return 3 * Math.ceil(PI / this.sMax) + 3; }
  maxStepsForMultiplication(angle) { return Math.ceil(angle / this.epsilon) + this.passageSteps(); }
  maxStepsForTurn(turn) {
    return Math.ceil(turn / (2 * this.epsilon)) + 1 + (Math.floor(turn / (4 * PI)) + 1) * this.passageSteps();
  }

  direction() {
    const l = hypot(this.w);
    return l > 0 ? scaled(this.w, 1 / l) : K;
  }

  turned(u, angle) {
    const q1 = normalized(product(this.q, exp(scaled(u, angle))));
    return [q1, principalLog(q1, this.direction())];
  }

  advance(u, size) {
    if (this.atMinusOne) {
      const heading = scaled(u, -1);
      if (angleBetween(this.direction(), heading) > this.sMax) return this.slideTowards(heading);
    }
    const [q1, w1] = this.turned(u, size);
    if (equatorDistance(this.w, w1) <= this.sMax) return this.set(q1, w1);
    if (this.mode === 'explicit') return this.steerToMinusOne();
    return this.regulated(u, size);
  }

  regulated(u, size) {
    const w0 = this.w;
    let low = 0, high = 1, best = null, swing = 0;
    for (let n = 0; n < BISECTIONS; n++) {
      const middle = 0.5 * (low + high), trial = this.turned(u, middle * size);
      const trialSwing = equatorDistance(w0, trial[1]);
      if (trialSwing <= this.sMax) {
        low = middle; best = trial; swing = trialSwing;
        if (swing >= FULL_SWING * this.sMax) break;
      } else high = middle;
    }
    if (swing >= 0.5 * this.sMax) return this.set(...best);
    const near = best !== null ? best[0] : this.q;
    if (Math.hypot(...near.map((c, n) => c - MINUS_ONE[n])) <= SNAP_DISTANCE) {
      return this.set(MINUS_ONE, scaled(this.direction(), PI));
    }
    return this.set(...(best !== null ? best : this.turned(u, size)));
  }

  steerToMinusOne() {
    const d = this.direction(), l = hypot(this.w) + this.epsilon;
    if (l >= PI) return this.set(MINUS_ONE, scaled(d, PI));
    const w1 = scaled(d, l);
    return this.set(exp(w1), w1);
  }

  slideTowards(heading, via = null) {
    const d = this.direction();
    if (angleBetween(d, heading) <= this.sMax) return this.set(MINUS_ONE, scaled(heading, PI));
    if (via === null) {
      const along = dot(heading, d), perpendicular = heading.map((h, n) => h - along * d[n]);
      const l = hypot(perpendicular);
      via = l > 1e-9 ? scaled(perpendicular, 1 / l) : defaultBeltTrickAxis(d);
    }
    const d1 = d.map((c, n) => Math.cos(this.sMax) * c + Math.sin(this.sMax) * via[n]);
    return this.set(MINUS_ONE, scaled(d1, PI / hypot(d1)));
  }

  multiply(axis) {  // multiply_by an imaginary: q on the right times u, in regulated steps
    const target = normalized(product(this.q, [0, ...AXES[axis]]));
    const bound = this.maxStepsForMultiplication(PI / 2), states = [];
    for (;;) {
      const remaining = principalLog(product(conjugate(this.q), target), K), angle = hypot(remaining);
      if (angle <= 1e-13) break;
      if (states.length === bound) throw new Error(`multiplication by ${axis} took more than ${bound} steps`);
      states.push(this.advance(scaled(remaining, 1 / angle), Math.min(this.epsilon, angle)));
    }
    const final = this.set(target, principalLog(target, this.direction()));
    if (states.length) states[states.length - 1] = final; else states.push(final);
    return states;
  }

  hold(axis, turn) {
    const u = AXES[axis], bound = this.maxStepsForTurn(turn), states = [];
    let turned = 0;
    for (let n = 0; n < bound; n++) {
      if (turned >= turn - 1e-9) return states;
      const before = this.q;
      states.push(this.advance(u, Math.min(this.epsilon, 0.5 * (turn - turned))));
      const relative = product(conjugate(before), this.q);
      turned += 2 * Math.atan2(hypot(relative.slice(1)), Math.abs(relative[0]));
    }
    if (turned >= turn - 1e-9) return states;
    throw new Error(`holding ${axis} took more than its stated ${bound} steps`);
  }

  beltTrick() {
    if (!this.atMinusOne) throw new RangeError('a belt trick needs the −1 state (where the belt has a full twist)');
    const d = this.direction(), via = defaultBeltTrickAxis(d), along = dot(via, d);
    const perpendicular = via.map((v, n) => v - along * d[n]), opposite = scaled(d, -1);
    const states = [this.slideTowards(opposite, scaled(perpendicular, 1 / hypot(perpendicular)))];
    for (let n = 0; n < this.beltTrickSteps(); n++) {
      if (angleBetween(this.direction(), opposite) <= 1e-12) return states;
      states.push(this.slideTowards(opposite));
    }
    throw new Error(`the belt trick took more than its stated ${this.beltTrickSteps()} steps`);
  }
}

// --- the program language (presentation/program.py) -------------------------------------------

const MAX_TOKENS = 1000, MAX_CHARACTERS = 20000, MAX_HOLD_DEGREES = 7200, MAX_PAUSE_SECONDS = 600;
const MAX_CAPTION_CHARACTERS = 200;
const SYNTAX = 'expected i, j, k, -i, -j, -k, reset, trick, pause, pause:SECONDS, hold:AXIS:DEGREES, "caption" or +"caption"';

const problem = (position, token, message) => `program token ${position} '${token}': ${message}`;

function tokenize(text) {
  if (typeof text !== 'string') throw new RangeError(`a program is a string of tokens, got ${text}`);
  if (text.length > MAX_CHARACTERS) throw new RangeError(`a program has at most ${MAX_CHARACTERS} characters, got ${text.length}`);
  const tokens = [], space = /\s/;
  let index = 0;
  while (index < text.length) {
    if (space.test(text[index])) { index++; continue; }
    if (tokens.length === MAX_TOKENS) throw new RangeError(`a program has at most ${MAX_TOKENS} tokens`);
    const quote = text.startsWith('"', index) ? 1 : text.startsWith('+"', index) ? 2 : 0;
    let end;
    if (quote) {
      end = text.indexOf('"', index + quote);
      if (end < 0) throw new RangeError(problem(tokens.length + 1, text.slice(index, index + 20), 'the caption has no closing quote'));
      end += 1;
    } else {
      end = index;
      while (end < text.length && !space.test(text[end]) && text[end] !== '"') end++;
    }
    tokens.push([tokens.length + 1, text.slice(index, end)]);
    index = end;
  }
  return tokens;
}

function number(position, token, text, name, maximum) {
  const value = /^\s*[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?\s*$/.test(text) ? parseFloat(text) : NaN;
  if (Number.isNaN(value) && !/^\s*[+-]?(inf|infinity|nan)\s*$/i.test(text)) {
    throw new RangeError(problem(position, token, `${name} '${text}' is not a number`));
  }
  if (!(Number.isFinite(value) && value > 0 && value <= maximum)) {
    throw new RangeError(problem(position, token, `${name} must be in (0, ${maximum}], got ${text}`));
  }
  return value;
}

function makeMove(position, token, caption, added) {
  const move = { token, position, caption, added };
  if (token in AXES) return { ...move, kind: 'multiply', axis: token };
  if (token === 'reset') return { ...move, kind: 'reset' };
  if (token === 'trick') return { ...move, kind: 'trick' };
  const colon = token.indexOf(':'), name = colon < 0 ? token : token.slice(0, colon), rest = token.slice(colon + 1);
  if (name === 'pause') {
    if (colon < 0) return { ...move, kind: 'pause', seconds: null };
    return { ...move, kind: 'pause', seconds: number(position, token, rest, 'the pause', MAX_PAUSE_SECONDS) };
  }
  if (name === 'hold' && colon >= 0) {
    const second = rest.indexOf(':'), axis = second < 0 ? rest : rest.slice(0, second);
    if (!(axis in AXES) || second < 0) {
      throw new RangeError(problem(position, token, 'a hold is hold:AXIS:DEGREES, AXIS one of i, j, k, -i, -j, -k'));
    }
    return { ...move, kind: 'hold', axis, degrees: number(position, token, rest.slice(second + 1), 'the turn', MAX_HOLD_DEGREES) };
  }
  throw new RangeError(problem(position, token, name === 'hold' ? 'a hold is hold:AXIS:DEGREES, AXIS one of i, j, k, -i, -j, -k' : 'unknown token'));
}

function captionText(position, token) {
  const body = token.slice(token.indexOf('"') + 1, -1).trim();
  if (!body) throw new RangeError(problem(position, token, 'the caption is empty'));
  if (body.length > MAX_CAPTION_CHARACTERS) throw new RangeError(problem(position, token, `a caption has at most ${MAX_CAPTION_CHARACTERS} characters`));
  if (/[\p{Cc}\p{Cf}\p{Zl}\p{Zp}]/u.test(body)) throw new RangeError(problem(position, token, 'the caption has a control character'));
  return body;
}

/** The moves of a program; RangeError naming each bad token (the first five) before any move. */
export function parse(text) {
  const moves = [], problems = [];
  let caption = null, added = null;
  for (const [position, token] of tokenize(text)) {
    if (token.startsWith('"') || token.startsWith('+"')) {
      const body = captionText(position, token);
      if (token.startsWith('+')) added = added === null ? body : `${added}\n${body}`;
      else if (caption !== null) throw new RangeError(problem(position, token, 'two captions for one move'));
      else caption = body;
      continue;
    }
    try { moves.push(makeMove(position, token, caption, added)); } catch (error) { problems.push(error.message); }
    caption = added = null;
  }
  if (problems.length) {
    const more = problems.length > 5 ? ` (and ${problems.length - 5} more)` : '';
    throw new RangeError(`${problems.slice(0, 5).join('; ')}${more}; ${SYNTAX}`);
  }
  if (caption !== null || added !== null) throw new RangeError(`the program ends with a caption ('${caption || added}') and no move for it`);
  return moves;
}

function moveStates(move, demonstrator) {
  if (move.kind === 'multiply') return demonstrator.multiply(move.axis);
  if (move.kind === 'trick') return demonstrator.beltTrick();
  if (move.kind === 'hold') return demonstrator.hold(move.axis, move.degrees * (PI / 180));
  return [];
}

function maxSteps(move, demonstrator) {
  return { multiply: () => demonstrator.maxStepsForMultiplication(PI / 2), trick: () => demonstrator.beltTrickSteps(),
           hold: () => demonstrator.maxStepsForTurn(move.degrees * (PI / 180)),
           reset: () => Math.ceil(PI / demonstrator.epsilon), pause: () => 0 }[move.kind]();
}

// --- the pace (presentation/pacing.py) --------------------------------------------------------

export const TAG_POINTS = [[0, 0, 0], [0.108, 0, 0.18], [-0.108, 0, 0.18], [0.108, 0, 0], [-0.108, 0, 0]];
export const DEFAULT_PACE = { fps: 30, multiply_seconds: 1.5, hold_seconds: 2.5, trick_seconds: 5, trick_speed_ratio: 3,
  pause_seconds: 1, lead_in_seconds: 0.6, reset_seconds: 1.2, tag_points: TAG_POINTS, max_frames: 108000 };
const MAX_RETIMINGS = 12;

export function roundHalfEven(x) {  // Python's round()
  const r = Math.round(x);
  return Math.abs(x % 1) === 0.5 && r % 2 !== 0 ? r - 1 : r;
}
/** numpy's pairwise summation (np.sum), so that totals agree with the core's to the last bit. */
export function pairwiseSum(values, start = 0, count = values.length) {
  if (count < 8) {
    let total = 0;
    for (let n = start; n < start + count; n++) total += values[n];
    return total;
  }
  if (count <= 128) {
    const r = values.slice(start, start + 8);
    let n = 8;
    for (; n < count - (count % 8); n += 8) for (let m = 0; m < 8; m++) r[m] += values[start + n + m];
    let total = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for (; n < count; n++) total += values[start + n];
    return total;
  }
  let half = Math.floor(count / 2);
  half -= half % 8;
  return pairwiseSum(values, start, half) + pairwiseSum(values, start + half, count - half);
}
const paceFrames = (pace, seconds) => Math.ceil(seconds * pace.fps - 1e-9);

function tagPoints(w, points) {
  const end = spinePoint(w, 1), q = exp(w);
  return points.map((p) => { const r = rotate(q, p); return [end[0] + r[0], end[1] + r[1], end[2] + r[2]]; });
}

export function tagSpeeds(ws, points) {
  const placed = ws.map((w) => tagPoints(w, points)), speeds = [];
  for (let n = 1; n < placed.length; n++) {
    speeds.push(Math.max(...placed[n].map((p, m) => length(p.map((c, a) => c - placed[n - 1][m][a])))));
  }
  return speeds;
}

const smoothstep = (u) => { u = Math.min(1, Math.max(0, u)); return u * u * (3 - 2 * u); };

const unit = (v, fallback) => { const l = length(v); return l > 1e-6 ? scaled(v, 1 / l) : fallback; };

// At right angles to the unit u: along u x k, or u x i where u is along k (pacing._across).
const across = (u) => unit(cross(u, [0, 0, 1]), unit(cross(u, [1, 0, 0]), u));

// w a fraction f of the way from a to b (pacing._between): the length interpolated, the direction
// along the great circle through both at an even pace; from a direction to its opposite, the
// circle through u x k.
function between(a, b, f) {
  const la = length(a), lb = length(b);
  if (!(la > 1e-9 && lb > 1e-9)) return a.map((c, n) => (1 - f) * c + f * b[n]);
  const ua = unit(a, a), ub = unit(b, b), cosine = Math.min(1, Math.max(-1, dot(ua, ub)));
  const towards = unit(ub.map((c, n) => c - cosine * ua[n]), across(ua));
  const angle = Math.acos(cosine) * f, l = (1 - f) * la + f * lb;
  return ua.map((c, n) => (Math.cos(angle) * c + Math.sin(angle) * towards[n]) * l);
}

function sample(points, frames) {
  const result = [];
  for (let n = 1; n <= frames; n++) {
    const position = smoothstep(n / frames) * (points.length - 1);
    const index = Math.min(Math.trunc(position), points.length - 2);
    result.push(between(points[index], points[index + 1], position - index));
  }
  return result;
}

function turnAngle(qs) {
  const angles = [];
  for (let n = 1; n < qs.length; n++) {
    const r = product(conjugate(qs[n - 1]), qs[n]);
    angles.push(2 * Math.atan2(length(r.slice(1)), Math.abs(r[0])));
  }
  return pairwiseSum(angles);
}

function isTrickStep(before, after, epsilon, sMax) {
  if (equal(before.q, after.q)) return !equal(before.w, after.w);
  return equatorDistance(before.w, after.w) >= 0.5 * sMax && turnAngle([before.q, after.q]) < 2 * epsilon * (1 - 1e-6);
}

function runs(start, states, epsilon, sMax) {
  const result = [];
  let previous = start;
  for (const state of states) {
    const kind = isTrickStep(previous, state, epsilon, sMax) ? 'trick' : 'turn';
    if (result.length && result[result.length - 1][0] === kind) result[result.length - 1][1].push(state);
    else result.push([kind, [state]]);
    previous = state;
  }
  return result;
}

function shrinking(state, epsilon) {
  const steps = Math.ceil(length(state.w) / epsilon), result = [];
  for (let n = 1; n <= steps; n++) { const w = scaled(state.w, 1 - n / steps); result.push({ q: exp(w), w }); }
  return result;
}

const turnFrames = (pace, turn) => Math.max(1, paceFrames(pace, pace.multiply_seconds * turn / PI));

export function referenceSpeeds(pace, epsilon, sMax) {
  const fastest = [], frames = turnFrames(pace, PI);
  for (const axis of ['i', 'k']) {
    const demonstrator = new Demonstrator(epsilon, sMax), start = demonstrator.state;
    const points = [start.w, ...demonstrator.multiply(axis).map((s) => s.w)];
    fastest.push(Math.max(...tagSpeeds([start.w, ...sample(points, frames)], pace.tag_points)));
  }
  return [Math.min(...fastest), Math.max(...fastest)];
}

/** The frames of a program, built move by move (pacing._Builder): w, q per frame and the segments. */
export class Builder {
  constructor(pace, demonstrator) {
    Object.assign(this, { pace, demonstrator, w: [demonstrator.w], q: [demonstrator.q], segments: [] });
    const [slower, faster] = referenceSpeeds(pace, demonstrator.epsilon, demonstrator.sMax);
    this.caps = { trick: pace.trick_speed_ratio * slower, turn: pace.trick_speed_ratio * faster };
  }

  append(ws, qs, move) {
    if (this.w.length + ws.length > this.pace.max_frames) {
      const where = move === null ? 'the lead-in' : `move ${move.position} '${move.token}'`;
      throw new RangeError(`the movie would pass ${this.pace.max_frames} frames at ${where} (${this.pace.fps} fps): shorten the program or the durations`);
    }
    this.w.push(...ws);
    this.q.push(...qs);
  }

  leadIn() {
    const frames = paceFrames(this.pace, this.pace.lead_in_seconds);
    this.append(Array(frames).fill(this.w[0]), Array(frames).fill(this.q[0]), null);
    this.segments.push({ move: null, start: 0, still: 0, end: frames + 1, state: this.demonstrator.state, tricks: [] });
  }

  runFrames(kind, previous, states, reset) {
    const points = [previous.w, ...states.map((s) => s.w)], pace = this.pace, cap = this.caps[kind];
    let frames;
    if (kind === 'trick') {
      const path = pairwiseSum(tagSpeeds(points, pace.tag_points));
      frames = Math.max(paceFrames(pace, pace.trick_seconds), Math.ceil(1.5 * path / cap));
    } else {
      frames = turnFrames(pace, turnAngle([previous.q, ...states.map((s) => s.q)]));
      if (reset) frames = Math.max(frames, paceFrames(pace, pace.reset_seconds));  // never faster than a turn
    }
    let w;
    for (let n = 0; ; n++) {
      w = sample(points, frames);
      const fastest = Math.max(...tagSpeeds([previous.w, ...w], pace.tag_points));
      if (fastest <= cap) break;
      if (n === MAX_RETIMINGS - 1) throw new Error(`a ${kind} could not be slowed under ${cap} belt lengths a frame`);
      frames = Math.ceil(frames * fastest / cap * 1.01);
    }
    const still = states.every((s) => equal(s.q, previous.q));
    const q = w.map((x) => (still ? previous.q.slice() : exp(x)));
    const last = states[states.length - 1];
    q[q.length - 1] = last.q; w[w.length - 1] = last.w;
    return [w, q];
  }

  move(move) {
    const pace = this.pace, start = this.w.length, demonstrator = this.demonstrator;
    let previous = demonstrator.state, states, still;
    if (move.kind === 'pause') {
      states = []; still = paceFrames(pace, move.seconds || pace.pause_seconds);
    } else if (move.kind === 'reset') {
      states = shrinking(previous, demonstrator.epsilon); still = paceFrames(pace, pace.hold_seconds);
      demonstrator.reset();
    } else {
      try { states = moveStates(move, demonstrator); } catch (error) {
        throw new RangeError(`move ${move.position} '${move.token}': ${error.message}`);
      }
      still = paceFrames(pace, pace.hold_seconds);
    }
    const tricks = [];
    for (const [kind, run] of runs(previous, states, demonstrator.epsilon, demonstrator.sMax)) {
      const [w, q] = this.runFrames(kind, previous, run, move.kind === 'reset');
      if (kind === 'trick') tricks.push([this.w.length, this.w.length + w.length]);
      this.append(w, q, move);
      previous = run[run.length - 1];
    }
    const arrival = states.length ? this.w.length - 1 : start;
    this.append(Array(still).fill(this.w[this.w.length - 1]), Array(still).fill(this.q[this.q.length - 1]), move);
    this.segments.push({ move, start, still: arrival, end: this.w.length, state: demonstrator.state, tricks });
  }
}

export function checkSteps(moves, demonstrator) {
  const steps = moves.reduce((sum, move) => sum + maxSteps(move, demonstrator), 0);
  if (steps > MAX_STEPS) throw new RangeError(`the program could take up to ${steps} steps, more than the ${MAX_STEPS} steps (frames) an animation may have`);
}

/** pacing.timeline: the frames of a program from 1, with the lead-in. */
export function timeline(program, pace = DEFAULT_PACE, settings = {}) {
  const moves = parse(program), demonstrator = new Demonstrator(settings.epsilon, settings.s_max, settings.belt_trick);
  checkSteps(moves, demonstrator);
  const builder = new Builder(pace, demonstrator);
  builder.leadIn();
  for (const move of moves) builder.move(move);
  return builder;
}

// --- captions (presentation/captions.py) ------------------------------------------------------

export const MINUS = '\u2212', TIMES = '\u00d7';
const SUPERSCRIPTS = '\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079';
const NAMED = [[[1, 0, 0, 0], '1'], [[0, 1, 0, 0], 'i'], [[0, 0, 1, 0], 'j'], [[0, 0, 0, 1], 'k']];
const signed = (name) => name.replaceAll('-', MINUS);

export function stateName(q) {
  for (const [unit, name] of NAMED) {
    for (const [sign, prefix] of [[1, ''], [-1, MINUS]]) {
      if (Math.max(...q.map((c, n) => Math.abs(c - sign * unit[n]))) <= 1e-6) return prefix + name;
    }
  }
  return null;
}
const factor = (name) => (name.startsWith(MINUS) ? `(${name})` : name);
const power = (name, exponent) => factor(name) + (exponent !== 1 ? String(exponent).replace(/\d/g, (d) => SUPERSCRIPTS[d]) : '');

function trickText(axisName) {
  if (axisName === null) return 'belt trick';
  const opposite = axisName.startsWith(MINUS) ? axisName.slice(1) : MINUS + axisName;
  return `belt trick: ${power(axisName, 2)} = ${power(opposite, 2)}`;
}

function axisOf(w) {
  const l = length(w);
  return l === 0 ? null : stateName([0, ...scaled(w, 1 / l)]);
}

function algebra(before, move, after) {
  let f, isPower;
  if (move.kind === 'multiply') { f = factor(signed(move.axis)); isPower = false; } else {
    const exponent = move.degrees / 180;
    if (Math.abs(exponent - roundHalfEven(exponent)) > 1e-9) return null;
    f = power(signed(move.axis), roundHalfEven(exponent)); isPower = roundHalfEven(exponent) !== 1;
  }
  if (after === null || before === null) return null;
  if (before === '1') return isPower ? `${f} = ${after}` : `q = ${after}`;
  return `${factor(before)} ${f} = ${after}`;
}

function moving(segment) {
  const move = segment.move;
  if (move.kind === 'multiply') return `${TIMES} ${factor(signed(move.axis))}`;
  if (move.kind === 'hold') return `holding ${signed(move.axis)}`;
  if (move.kind === 'reset') return 'reset';
  return null;
}

const formatG = (x) => String(Number(x.toPrecision(6)));  // Python's {:g} for the degrees of a hold

/** The cues of a built program: [{start, end, text}] in milliseconds, as captions.cues. */
export function cues(builder) {
  const fps = builder.pace.fps, ms = (frame) => roundHalfEven(frame * 1000 / fps), result = [];
  let tricked = false, before = null, previousHeld = null;
  for (const segment of builder.segments) {
    const move = segment.move, after = stateName(segment.state.q);
    let held;
    tricked = tricked || segment.tricks.length > 0;
    if (move === null) held = after ? `q = ${after}` : 'the start';
    else if (move.kind === 'pause') held = null;
    else {
      if (move.kind === 'reset') held = 'back to 1';
      else if (move.kind === 'trick') held = `${MINUS}1 again, the twist reversed`;
      else held = algebra(before, move, after) || (move.kind === 'hold' ? `${signed(move.axis)} held through ${formatG(move.degrees)}\u00b0` : moving(segment));
      if (after === '1' && length(segment.state.w) < 1e-6) {
        if (tricked && move.kind !== 'reset') held += '\nback to 1 after 720\u00b0';
        tricked = false;
      }
    }
    held = held === null ? previousHeld : held;
    let parts = [], edge = segment.start;
    for (const [a, b0] of segment.tricks) {
      const b = Math.min(b0, segment.still);
      parts.push([edge, a, move ? moving(segment) : null], [a, b, trickText(axisOf(builder.w[a - 1]))]);
      edge = b;
    }
    parts.push([edge, segment.still, move ? moving(segment) : null], [segment.still, segment.end, held]);
    if (move !== null && move.caption !== null) parts = [[segment.start, segment.end, move.caption]];
    for (const [start, end, text0] of parts) {
      if (end <= start) continue;
      let text = text0 || held;
      if (move !== null && move.added) text = `${text}\n${move.added}`;
      result.push({ start: ms(start), end: ms(end), text });
    }
    before = after; previousHeld = held;
  }
  return result;
}

// --- the readout (presentation/typeset.py's readout: the same glyphs at the same places) ------

export function readoutGlyphs(w, layout) {
  const { advances, script_scale: scriptScale, script_raise: scriptRaise, line_spacing: lineSpacing } = layout;
  const advance = (character, style = 'regular') => advances[`${style} ${character}`];
  const [fullOne, fullTwo] = readoutLines([0, 0, 1], advance, scriptScale, scriptRaise, lineSpacing);
  const [one, two] = readoutLines(w, advance, scriptScale, scriptRaise, lineSpacing);
  const last = two[two.length - 1], end = last.x + advance(last.character, last.style) * last.scale;
  const blank = { character: ' ', style: 'regular', x: end, y: -lineSpacing, scale: 1 };
  const blanks = fullOne.length + fullTwo.length - one.length - two.length;  // one glyph count for every state
  return [...one, ...two, ...Array.from({ length: blanks }, () => ({ ...blank }))];
}

// typeset.any_axis: the state prints as +-1 to `digits` decimals, so its exponential form names no axis
export function anyAxis(w, digits = 3) {
  const half = Math.hypot(...w), sine = half > 0 ? Math.sin(half) / half : 1;
  return Math.max(...w.map((c) => Math.abs(sine * c))) < 0.5 * 10 ** -digits;
}

function readoutLines(w, advance, scriptScale, scriptRaise, lineSpacing) {
  let pen = { x: 0, glyphs: [] };
  const put = (character, style = 'regular', y = 0, scale = 1) => {
    pen.glyphs.push({ character, style, x: pen.x, y, scale });
    pen.x += advance(character, style) * scale;
  };
  const signed = (value, digits, y = 0, scale = 1) => {  // the sign always shown: one width whatever the value
    const text = Math.abs(value).toFixed(digits);
    put(value < 0 && Number(text) !== 0 ? MINUS : '+', 'regular', y, scale);
    for (const c of text) put(c, 'regular', y, scale);
  };
  const significant = (value, figures, y, scale) => {  // always `figures` digits and a point
    let decimals = figures - 1;
    while (decimals > 0 && Number(value.toFixed(decimals)) >= 10 ** (figures - decimals)) decimals -= 1;
    const end = pen.x + (figures * advance('0') + advance('.')) * scale;
    for (const c of value.toFixed(decimals)) put(c, 'regular', y, scale);
    pen.x = end;
  };
  const sum = (values, units, digits, y = 0, scale = 1) => values.forEach((value, n) => {
    if (n) {
      const text = Math.abs(value).toFixed(digits);
      pen.x += advance(' ') * scale;
      put(value < 0 && Number(text) !== 0 ? MINUS : '+', 'regular', y, scale);
      pen.x += advance(' ') * scale;
      for (const c of text) put(c, 'regular', y, scale);
    } else signed(value, digits, y, scale);
    if (units[n]) put(units[n], 'bold', y, scale);
  });
  const [x, y, z] = w, half = Math.hypot(x, y, z);
  const sine = half > 0 ? Math.sin(half) / half : 1;
  put('q'); pen.x += advance(' ');
  const equalsAt = pen.x;
  put('='); pen.x += advance(' ');
  sum([Math.cos(half), sine * x, sine * y, sine * z], ['', 'i', 'j', 'k'], 3);
  const lineOne = pen.glyphs;
  pen = { x: equalsAt, glyphs: [] };
  put('='); pen.x += advance(' ');
  put('e');
  put('(', 'regular', scriptRaise, scriptScale);
  const noAxis = anyAxis(w, 3);
  significant(noAxis ? (Math.cos(half) > 0 ? 0 : 360) : 2 * half * 180 / PI, 4, scriptRaise, scriptScale);
  for (const c of '\u00b0/2)(') put(c, 'regular', scriptRaise, scriptScale);
  if (noAxis) {
    ['any', 'axis'].forEach((word, n) => {
      if (n) pen.x += advance(' ') * scriptScale;
      for (const c of word) put(c, 'regular', scriptRaise, scriptScale);
    });
  } else sum([x / half, y / half, z / half], ['i', 'j', 'k'], 3, scriptRaise, scriptScale);
  put(')', 'regular', scriptRaise, scriptScale);
  return [lineOne, pen.glyphs.map((g) => ({ ...g, y: g.y - lineSpacing }))];
}
