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
const distance = (a, b) => Math.hypot(...a.map((c, n) => c - b[n]));  // math.dist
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

/** quat.format_quaternion: 'a + bi - cj ...', each term's sign shown, -0.000 as +0.000. */
export function formatQuaternion(q, digits = 3) {
  let text = '';
  q.forEach((value, n) => {
    const negative = value < 0 && Number(Math.abs(value).toFixed(digits)) !== 0;
    const term = `${Math.abs(value).toFixed(digits)}${['', 'i', 'j', 'k'][n]}`;
    text = text ? `${text}${negative ? ' - ' : ' + '}${term}` : `${negative ? '-' : ''}${term}`;
  });
  return text;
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

  /** Demonstrator.from_geodesic: the state with geodesic w (q = e^w), a w within 1e-6 of length pi
   * taken to end on -1 exactly (single precision rounds pi up). */
  static fromGeodesic(w, epsilon, sMax, beltTrick) {
    const demonstrator = new Demonstrator(epsilon, sMax, beltTrick), l = hypot(w);
    if (Math.abs(l - PI) <= SNAP_DISTANCE) demonstrator.set(MINUS_ONE, scaled(w, PI / l));
    else if (l > PI) throw new RangeError(`a belt state needs |w| <= pi, got |w| = ${l} for w = ${w}`);
    else demonstrator.set(exp(w), w);
    return demonstrator;
  }

  /** Demonstrator.from_state: the state (q, w) exactly, q not computed again from w (a
   * multiplication's q differs from e^w by rounding); RangeError unless |w| <= pi and q = e^w to 1e-9. */
  static fromState(state, epsilon, sMax, beltTrick) {
    const q = state.q.map(Number), w = state.w.map(Number);
    if (![...q, ...w].every(Number.isFinite) || hypot(w) > PI * (1 + 1e-12)) {
      throw new RangeError(`a belt state needs a finite w with |w| <= pi, got w = ${w}`);
    }
    if (distance(q, exp(w)) > 1e-9) throw new RangeError(`q = ${q} is not e^w for w = ${w}`);
    const demonstrator = new Demonstrator(epsilon, sMax, beltTrick);
    demonstrator.set(q, w);
    return demonstrator;
  }

  get state() { return { q: this.q.slice(), w: this.w.slice() }; }
  get atMinusOne() { return equal(this.q, MINUS_ONE); }

  set(q, w) {
    this.sliding = false;  // a belt trick under way (slideTowards): it ends on pi times the heading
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
      const heading = scaled(u, -1), angle = angleBetween(this.direction(), heading);
      if (angle > this.sMax || (this.sliding && angle > 0)) return this.slideTowards(heading);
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
    if (distance(near, MINUS_ONE) <= SNAP_DISTANCE) {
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
    const state = this.set(MINUS_ONE, scaled(d1, PI / hypot(d1)));
    this.sliding = true;
    return state;
  }

  multiply(axis) {  // multiply_by an imaginary: q on the right times u, in regulated steps
    let target = normalized(product(this.q, [0, ...AXES[axis]]));
    if (distance(target, MINUS_ONE) <= SNAP_DISTANCE) target = MINUS_ONE;  // -1 itself, not a rounding beside it
    const bound = this.maxStepsForMultiplication(PI / 2), states = [];
    for (;;) {
      const remaining = principalLog(product(conjugate(this.q), target), K), angle = hypot(remaining);
      if (angle <= 1e-13) break;
      if (states.length === bound) throw new Error(`multiplication by ${axis} took more than ${bound} steps`);
      const arrival = principalLog(target, this.direction());
      if (angle <= this.epsilon && equatorDistance(this.w, arrival) <= this.sMax) {
        states.push(this.set(target, arrival));  // the last step: on q u itself
        break;
      }
      states.push(this.advance(scaled(remaining, 1 / angle), Math.min(this.epsilon, angle)));
    }
    const final = this.set(target, principalLog(target, this.direction()));
    if (states.length) states[states.length - 1] = final; else states.push(final);
    return states;
  }

  turn(axis, turn) {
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
    if (!this.atMinusOne) {
      throw new RangeError('a belt trick needs the -1 state (where the belt has a full twist), the demonstrator is at '
        + `q = ${formatQuaternion(this.q)}`);
    }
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
// The same grammar to the character: ASCII's white space, ASCII decimal numbers, captions of what
// the captions' fonts set, strings taken as code points (as Python's), the same messages.

const MAX_TOKENS = 1000, MAX_CHARACTERS = 20000, MAX_TURN_DEGREES = 7200, MAX_PAUSE_SECONDS = 600;
const MAX_CAPTION_CHARACTERS = 200;
const SYNTAX = 'expected i, j, k, -i, -j, -k, reset, trick, pause, pause:SECONDS, hold:AXIS:DEGREES, '
  + '"caption", +"caption" or ="caption" (after a move)';
export const WHITE_SPACE = ' \t\n\u000b\u000c\r';
const NUMBER = /^[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?$/;
const SUPERSCRIPT_DIGITS = '\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079';
const SUBSCRIPT_CHARACTERS = '\u2080\u2081\u2082\u2083\u2084\u2085\u2086\u2087\u2088\u2089'
  + '\u208a\u208b\u2090\u2091\u2092\u2093\u2095\u2096\u2097\u2098\u2099\u209a\u209b\u209c';
/** program.CAPTION_CHARACTERS: printable ASCII, − × · ° π, superscript digits and subscripts. */
export const CAPTION_CHARACTERS = new Set([...Array.from({ length: 95 }, (_, n) => String.fromCharCode(32 + n)),
  '\u2212', '\u00d7', '\u00b7', '\u00b0', '\u03c0', ...SUPERSCRIPT_DIGITS, ...SUBSCRIPT_CHARACTERS]);
const ESCAPES = { '\\': '\\\\', '\t': '\\t', '\n': '\\n', '\r': '\\r' };
const hex = (code, digits) => code.toString(16).padStart(digits, '0');

/** program.quoted: the text in quotes as Python's repr quotes it, every character a caption cannot
 * hold escaped. */
export function quoted(text) {
  const quote = text.includes("'") && !text.includes('"') ? '"' : "'";
  let shown = '';
  for (const character of text) {
    const code = character.codePointAt(0);
    if (character === quote) shown += `\\${character}`;
    else if (character in ESCAPES) shown += ESCAPES[character];
    else if (CAPTION_CHARACTERS.has(character)) shown += character;
    else shown += code < 0x100 ? `\\x${hex(code, 2)}` : code < 0x10000 ? `\\u${hex(code, 4)}` : `\\U${hex(code, 8)}`;
  }
  return quote + shown + quote;
}

const SHOWN_CHARACTERS = 40;  // of a token or a program echoed in a message

/** program.shown: quoted, cut after ``limit`` characters ('...' and the length said). */
export function shown(text, limit = SHOWN_CHARACTERS) {
  const chars = Array.from(text);
  return chars.length <= limit ? quoted(text) : `${quoted(chars.slice(0, limit).join(''))}... (${chars.length} characters)`;
}

const problem = (position, token, message) => `program token ${position} ${shown(token)}: ${message}`;
const startsWith = (chars, index, prefix) => [...prefix].every((c, n) => chars[index + n] === c);
const opensCaption = (chars, index) => (startsWith(chars, index, '"') ? 1
  : startsWith(chars, index, '+"') || startsWith(chars, index, '="') ? 2 : 0);

/** program.tokenize: [[position, token]], quotes kept. */
export function tokenize(text) {
  if (typeof text !== 'string') throw new RangeError(`a program is a string of tokens, got ${text}`);
  const chars = Array.from(text);
  if (chars.length > MAX_CHARACTERS) throw new RangeError(`a program has at most ${MAX_CHARACTERS} characters, got ${chars.length}`);
  const tokens = [];
  let index = 0;
  while (index < chars.length) {  // each pass consumes at least one character
    if (WHITE_SPACE.includes(chars[index])) { index++; continue; }
    if (tokens.length === MAX_TOKENS) {
      throw new RangeError(`a program has at most ${MAX_TOKENS} tokens; token ${MAX_TOKENS + 1} starts at character `
        + `${index + 1}: ${quoted(chars.slice(index, index + 20).join(''))}`);
    }
    const quote = opensCaption(chars, index);
    let end;
    if (quote) {
      end = chars.indexOf('"', index + quote);
      if (end < 0) throw new RangeError(problem(tokens.length + 1, chars.slice(index, index + 20).join(''), 'the caption has no closing quote'));
      end += 1;
    } else {
      end = index;
      while (end < chars.length && !WHITE_SPACE.includes(chars[end]) && !opensCaption(chars, end)) end++;
    }
    tokens.push([tokens.length + 1, chars.slice(index, end).join('')]);
    index = end;
  }
  return tokens;
}

function number(position, token, text, name, maximum) {
  if (!NUMBER.test(text)) throw new RangeError(problem(position, token, `${name} ${shown(text)} is not a number`));
  const value = Number(text);
  if (!(Number.isFinite(value) && value > 0 && value <= maximum)) {
    const given = Array.from(text).length <= SHOWN_CHARACTERS ? text : shown(text);
    throw new RangeError(problem(position, token, `${name} must be in (0, ${maximum}], got ${given}`));
  }
  return value;
}

const HOLD_SYNTAX = 'a hold is hold:AXIS:DEGREES, AXIS one of i, j, k, -i, -j, -k';

function makeMove(position, token, caption, added) {
  const move = { token, position, caption, added, reached: null };
  if (token in AXES) return { ...move, kind: 'multiply', axis: token };
  if (token === 'reset') return { ...move, kind: 'reset' };
  if (token === 'trick') return { ...move, kind: 'trick' };
  const colon = token.indexOf(':'), name = colon < 0 ? token : token.slice(0, colon), rest = token.slice(colon + 1);
  if (name === 'pause') {
    if (colon < 0) return { ...move, kind: 'pause', seconds: null };
    return { ...move, kind: 'pause', seconds: number(position, token, rest, 'the pause', MAX_PAUSE_SECONDS) };
  }
  if (name === 'hold') {
    const second = colon < 0 ? -1 : rest.indexOf(':'), axis = second < 0 ? rest : rest.slice(0, second);
    if (colon < 0 || !(axis in AXES) || second < 0) throw new RangeError(problem(position, token, HOLD_SYNTAX));
    return { ...move, kind: 'turn', axis, degrees: number(position, token, rest.slice(second + 1), 'the turn', MAX_TURN_DEGREES) };
  }
  throw new RangeError(problem(position, token, 'unknown token'));
}

const strip = (text) => {
  const chars = Array.from(text);
  let a = 0, b = chars.length;
  while (a < b && WHITE_SPACE.includes(chars[a])) a++;
  while (b > a && WHITE_SPACE.includes(chars[b - 1])) b--;
  return chars.slice(a, b);
};
const isControl = (character) => { const code = character.codePointAt(0); return code < 0x20 || (code >= 0x7f && code < 0xa0); };

function captionText(position, token) {
  const body = strip(token.slice(token.indexOf('"') + 1, -1));
  if (!body.length) throw new RangeError(problem(position, token, 'the caption is empty'));
  if (body.length > MAX_CAPTION_CHARACTERS) throw new RangeError(problem(position, token, `a caption has at most ${MAX_CAPTION_CHARACTERS} characters`));
  if (body.some(isControl)) throw new RangeError(problem(position, token, 'the caption has a control character'));
  const missing = body.find((character) => !CAPTION_CHARACTERS.has(character));
  if (missing !== undefined) {
    const code = missing.codePointAt(0).toString(16).toUpperCase().padStart(4, '0');
    throw new RangeError(problem(position, token, `the captions' fonts have no ${quoted(missing)} (U+${code}): a caption `
      + 'holds printable ASCII, \u2212 \u00d7 \u00b7 \u00b0, superscript digits and subscripts'));
  }
  return body.join('');
}

function reachedProblem(moves, caption, added) {
  if (caption !== null || added !== null) return "a state's caption follows its move, not another caption";
  if (!moves.length) return "a state's caption follows the move that reaches the state";
  if (moves[moves.length - 1].reached !== null) return 'two captions for one state';
  return null;
}

/** The moves of a program; RangeError naming each bad token (the first five) before any move. */
export function parse(text) {
  const moves = [], problems = [];
  let caption = null, added = null;
  for (const [position, token] of tokenize(text)) {
    if (token.startsWith('="')) {
      const reason = reachedProblem(moves, caption, added);
      if (reason) problems.push(problem(position, token, reason));
      else moves[moves.length - 1] = { ...moves[moves.length - 1], reached: captionText(position, token) };
      continue;
    }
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
  if (caption !== null || added !== null) throw new RangeError(`the program ends with a caption (${shown(caption || added)}) and no move for it`);
  return moves;
}

function moveStates(move, demonstrator) {
  if (move.kind === 'multiply') return demonstrator.multiply(move.axis);
  if (move.kind === 'trick') return demonstrator.beltTrick();
  if (move.kind === 'turn') return demonstrator.turn(move.axis, move.degrees * (PI / 180));
  return [];
}

function maxSteps(move, demonstrator) {
  return { multiply: () => demonstrator.maxStepsForMultiplication(PI / 2), trick: () => demonstrator.beltTrickSteps(),
           turn: () => demonstrator.maxStepsForTurn(move.degrees * (PI / 180)),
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

// np.interp(x, along, [0, 1, ... n]) for along increasing from 0: where x falls among the steps.
function interpolatedIndex(x, along) {
  const last = along.length - 1;
  if (x >= along[last]) return last;
  let low = 0, high = last;  // along[low] <= x < along[high]
  while (high - low > 1) { const middle = (low + high) >> 1; if (along[middle] <= x) low = middle; else high = middle; }
  return (1 / (along[low + 1] - along[low])) * (x - along[low]) + low;
}

/** pacing._sample: the run through ``points`` eased over ``frames`` frames, a step a share of the
 * frames; ``byLength``: each step's share its length's (the angle it turns the geodesic by). */
function sample(points, frames, byLength = false) {
  const result = [];
  let along = null;
  if (byLength && points.length > 2) {
    along = [0];
    for (let n = 1; n < points.length; n++) {
      const a = points[n - 1], b = points[n];
      along.push(along[n - 1] + Math.atan2(length(cross(a, b)), dot(a, b)));
    }
  }
  for (let n = 1; n <= frames; n++) {
    const ease = smoothstep(n / frames);
    let position;
    if (along === null) position = ease * (points.length - 1);
    else position = along[along.length - 1] > 0 ? interpolatedIndex(ease * along[along.length - 1], along) : ease;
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
      const where = move === null ? 'the lead-in' : `move ${move.position} ${shown(move.token)}`;
      throw new RangeError(`the movie would pass ${this.pace.max_frames} frames at ${where} (${this.pace.fps} fps): shorten the program or the durations`);
    }
    this.w.push(...ws);
    this.q.push(...qs);
  }

  leadIn(seconds = this.pace.lead_in_seconds) {
    const frames = paceFrames(this.pace, seconds);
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
      w = sample(points, frames, kind === 'trick');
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
        throw new RangeError(`move ${move.position} ${shown(move.token)}: ${error.message}`);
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

/** pacing.schedule: the frames of a program from 1, with the lead-in. */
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
  if (move.kind === 'turn') return `holding ${signed(move.axis)}`;
  if (move.kind === 'reset') return 'reset';
  return null;
}

/** _Words.turning: the text while the tag turns over frames [first, last) of ``segment``: moving's,
 * and for a turning hold whose twist unwinds there to none (after its belt trick) what the readout shows. */
function turning(segment, first, last, w) {
  const move = segment.move;
  if (move === null) return null;
  if (move.kind === 'turn' && last > first && length(w[last - 1]) < 1e-6 && 1e-6 < length(w[first])) {
    return `holding ${signed(move.axis)}: the twist unwinds, the exponent shrinks to 0`;
  }
  return moving(segment);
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
      else held = algebra(before, move, after) || (move.kind === 'turn' ? `${signed(move.axis)} held through ${formatG(move.degrees)}\u00b0` : moving(segment));
      if (after === '1' && length(segment.state.w) < 1e-6) {
        if (tricked && move.kind !== 'reset') held += '\nback to 1 after 720\u00b0';
        tricked = false;
      }
    }
    held = held === null ? previousHeld : held;
    let parts = [], edge = segment.start;
    for (const [a, b0] of segment.tricks) {
      const b = Math.min(b0, segment.still);
      parts.push([edge, a, turning(segment, edge, a, builder.w)], [a, b, trickText(axisOf(builder.w[a - 1]))]);
      edge = b;
    }
    parts.push([edge, segment.still, turning(segment, edge, segment.still + 1, builder.w)], [segment.still, segment.end, held]);
    if (move !== null && move.caption !== null) parts = [[segment.start, segment.end, move.caption]];
    if (move !== null && move.reached !== null && move.reached !== undefined) {
      parts = parts.map(([start, end, text]) => [start, Math.min(end, segment.still), text]);
      parts.push([segment.still, segment.end, move.reached]);
    }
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

// --- reading time (captions.readable, pacing.Schedule.held_longer) ------------------------------

export const READING_RATE = 15, SHORTEST_CAPTION_SECONDS = 2;
const MAX_READINGS = 8;
const LINE_BREAK = /\r\n|[\n\r\u000b\u000c\u001c\u001d\u001e\u0085\u2028\u2029]/;  // str.splitlines
const SPACE = '[\\t\\n\\v\\f\\r\\u001c-\\u001f \\u0085\\u00a0\\u1680\\u2000-\\u200a\\u2028\\u2029\\u202f\\u205f\\u3000]';  // str.isspace
const PYTHON_SPACE = new RegExp(`^${SPACE}+|${SPACE}+$`, 'gu');
const pythonStrip = (text) => text.replace(PYTHON_SPACE, '');  // str.strip

/** captions.lines_of: a caption as subtitle lines, each trimmed, empty ones left out. */
export function linesOf(text) {
  const lines = text.split(LINE_BREAK);
  if (lines.length && lines[lines.length - 1] === '') lines.pop();
  return lines.map(pythonStrip).filter((line) => line);
}

/** captions.reading_seconds: its characters (lines joined by spaces) at READING_RATE, at least 2 s. */
export const readingSeconds = (text) => Math.max(SHORTEST_CAPTION_SECONDS, Array.from(linesOf(text).join(' ')).length / READING_RATE);
/** captions.reading_milliseconds: reading_seconds in whole milliseconds, rounded up. */
export const readingMilliseconds = (text) => Math.ceil(pyRound(readingSeconds(text) * 1000, 6));

/** pacing.Schedule.held_longer, in place on a built program: for each [frame, count, later] of
 * ``holds``, ``count`` copies of the state at frame - 1 inserted before ``frame``, as part of what
 * starts there (``later``) or of what ends there; RangeError past the pace's max_frames. */
export function heldLonger(builder, holds) {
  holds = holds.filter(([, count]) => count > 0).sort((a, b) => a[0] - b[0] || a[1] - b[1] || a[2] - b[2]);
  const frames = builder.w.length;
  if (holds.some(([frame]) => !(frame >= 1 && frame <= frames))) {
    throw new RangeError(`a hold is added before a frame from 1 to ${frames}: ${JSON.stringify(holds)}`);
  }
  if (frames + holds.reduce((sum, [, count]) => sum + count, 0) > builder.pace.max_frames) {
    throw new RangeError(`the movie would pass ${builder.pace.max_frames} frames (${formatG(builder.pace.fps)} fps) with its `
      + 'captions held long enough to read: shorten the program, its captions or the durations');
  }
  const repeats = Array(frames).fill(1);
  for (const [frame, count] of holds) repeats[frame - 1] += count;
  const moved = (boundary) => boundary + holds.reduce(
    (sum, [frame, count, later]) => sum + (boundary > frame || (boundary === frame && !later) ? count : 0), 0);
  builder.segments = builder.segments.map((segment) => ({ ...segment, start: moved(segment.start), still: moved(segment.still),
    end: moved(segment.end), tricks: segment.tricks.map(([a, b]) => [moved(a), moved(b)]) }));
  const repeated = (values) => values.flatMap((value, n) => Array(repeats[n]).fill(value));
  builder.w = repeated(builder.w);
  builder.q = repeated(builder.q);
  return builder;
}

/** captions.readable, in place on a built program: still frames added where a caption is too
 * short to read (readingSeconds): a state's caption holds the state longer, a move's (or a run's)
 * shows first over the state before it, still. */
export function readable(builder, cuesOf = cues) {
  if (builder.pace.narration && builder.pace.narration.length) return builder;  // the teacher's cues set the time
  const fps = builder.pace.fps, ms = (frame) => roundHalfEven(frame * 1000 / fps);
  for (let pass = 0; pass < MAX_READINGS; pass++) {  // each pass holds every short caption long enough; the next checks
    const holds = [];
    for (const cue of cuesOf(builder)) {
      const reading = readingMilliseconds(cue.text), short = reading - (cue.end - cue.start);
      if (short <= 0) continue;
      const first = roundHalfEven(cue.start * fps / 1000), last = roundHalfEven(cue.end * fps / 1000);
      let count = Math.ceil(short * fps / 1000);
      while (ms(last + count) - cue.start < reading) count += 1;
      const still = builder.w.slice(first, last).every((w) => equal(w, builder.w[first]));
      holds.push(still || first === 0 ? [last, count, false] : [first, count, true]);
    }
    if (!holds.length) return builder;
    heldLonger(builder, holds);
  }
  throw new Error(`captions still too short to read after ${MAX_READINGS} passes`);
}

// --- captions typeset (presentation/typeset.py: typeset, layout, wrap, fit_caption) -----------
// ``layout`` is web_twin.readout_layout(): the glyphs' advances ("style character" keys), the
// scripts' scale, raise and lowering, the line spacing.

const SUBSCRIPT_OF = Object.fromEntries([...SUBSCRIPT_CHARACTERS].map((c, n) => [c, n < 10 ? String(n) : '+\u2212aeoxhklmnpst'[n - 10]]));
const isLetter = (c) => c !== undefined && c !== '' && /^\p{L}$/u.test(c);
const isAlnum = (c) => c !== undefined && c !== '' && /^[\p{L}\p{N}]$/u.test(c);

function styleOf(chars, index) {  // bold for an i, j or k standing alone (the imaginaries)
  const alone = !(index > 0 && isLetter(chars[index - 1])) && !isLetter(chars[index + 1]);
  return 'ijk'.includes(chars[index]) && alone ? 'bold' : 'regular';
}
const loweredComma = (chars, index) => chars[index] === ',' && index > 0 && index < chars.length - 1
  && chars[index - 1] in SUBSCRIPT_OF && chars[index + 1] in SUBSCRIPT_OF;

/** typeset.typeset: one line as glyphs [{character, style, x, y, scale}]. */
export function typesetLine(text, layout) {
  const advance = (c, style = 'regular') => layout.advances[`${style} ${c}`];
  const chars = Array.from(text), glyphs = [];
  let x = 0;
  const put = (character, style = 'regular', y = 0, scale = 1) => {
    glyphs.push({ character, style, x, y, scale });
    x += advance(character, style) * scale;
  };
  chars.forEach((character, index) => {
    if (SUPERSCRIPT_DIGITS.includes(character)) put(String(SUPERSCRIPT_DIGITS.indexOf(character)), 'regular', layout.script_raise, layout.script_scale);
    else if (character in SUBSCRIPT_OF || loweredComma(chars, index)) {
      put(SUBSCRIPT_OF[character] || character, 'regular', -layout.script_lower, layout.script_scale);
    } else if (character === ' ') x += advance(' ');
    else {
      const following = chars[index + 1], preceding = index ? chars[index - 1] : '';
      const minus = character === '-' && (isAlnum(following) || following === '(') && !isLetter(preceding);
      put(minus ? MINUS : character, styleOf(chars, index));
    }
  });
  return glyphs;
}

const lineWidth = (glyphs, layout) => glyphs.reduce((w, g) => Math.max(w, g.x + layout.advances[`${g.style} ${g.character}`] * g.scale), 0);
const setWidth = (text, layout) => lineWidth(typesetLine(text, layout), layout);

/** typeset.layout: lines (split at newlines) as glyphs, LINE_SPACING apart, left or centred. */
export function layoutLines(text, layout, align = 'left') {
  return text.split('\n').flatMap((line, number) => {
    const glyphs = typesetLine(line, layout), shift = align === 'center' ? -0.5 * lineWidth(glyphs, layout) : 0;
    return glyphs.map((g) => ({ ...g, x: g.x + shift, y: g.y - number * layout.line_spacing }));
  });
}

function greedy(words, width, layout) {
  const lines = [];
  let line = '';
  for (const word of words) {
    const longer = line ? `${line} ${word}` : word;
    if (line && setWidth(longer, layout) > width) { lines.push(line); line = word; } else line = longer;
  }
  return [...lines, line];
}

/** typeset.wrap: the lines of text, each broken at spaces where wider than width ems, balanced. */
export function wrap(text, width, layout) {
  const lines = [];
  for (const paragraph of text.split('\n')) {
    const words = paragraph.split(' '), first = greedy(words, width, layout);
    let narrow = Math.max(...words.map((word) => setWidth(word, layout))), wide = width;
    for (let n = 0; n < 24; n++) {
      const middle = 0.5 * (narrow + wide);
      if (greedy(words, middle, layout).length <= first.length) wide = middle; else narrow = middle;
    }
    lines.push(...(first.length > 1 ? greedy(words, wide, layout) : first));
  }
  return lines;
}

/** typeset.caption_width: the ems of caption that fit across a frame of resolution inside its margins. */
export const captionWidth = (resolution, layout) => (1 - 2 * layout.caption_margin) * resolution[0] / resolution[1] / layout.caption_height;

/** typeset.fit_caption: the caption wrapped to a frame of resolution; RangeError saying why it
 * does not fit: a word wider than a line, more lines of its own than ``lines``, or more characters
 * than ``lines`` lines take (how many fit). */
export function fitCaption(text, resolution, layout, lines = 2) {
  const width = captionWidth(resolution, layout), wrapped = wrap(text, width, layout);
  if (wrapped.length <= lines && wrapped.every((line) => setWidth(line, layout) <= width)) return wrapped.join('\n');
  const all = Array.from(text), cut = (chars, n) => (chars.length > n ? `${chars.slice(0, n).join('')}...` : chars.join(''));
  const quotedText = quoted(cut(all, 40)), size = `${resolution[0]}x${resolution[1]}`;
  const wide = text.split(/[ \n]+/).find((word) => word && setWidth(word, layout) > width);
  if (wide !== undefined) {
    const letters = Array.from(wide), fit = Math.floor(width / (setWidth(wide, layout) / letters.length));
    throw new RangeError(`the caption ${quotedText} has a word wider than a line at ${size}: ${quoted(cut(letters, 20))} `
      + `(${letters.length} characters; about ${fit} fit on a line)`);
  }
  const paragraphs = text.split('\n').length;
  if (paragraphs > lines) {
    throw new RangeError(`the caption ${quotedText} has ${paragraphs} lines of its own, more than the ${lines} a caption shows`);
  }
  const characters = Array.from(text.replaceAll('\n', '')), mean = setWidth(characters.join(''), layout) / Math.max(1, characters.length);
  throw new RangeError(`the caption ${quotedText} (${characters.length} characters) does not fit in ${lines} lines at `
    + `${size}: about ${Math.floor(lines * width / mean)} characters fit`);
}

/** The captions a program's author wrote (program.written_captions), each checked to fit a frame of resolution. */
export function fitCaptions(moves, resolution, layout) {
  for (const move of moves) for (const text of [move.caption, move.added, move.reached]) if (text !== null && text !== undefined) fitCaption(text, resolution, layout);
}

/** What the command line takes of a program at a resolution: its moves (parse), its captions fitted
 * (render.py's check_captions), then its steps bounded; RangeError naming the problem. */
export function acceptProgram(text, resolution, layout, demonstrator = new Demonstrator()) {
  const moves = parse(text);
  fitCaptions(moves, resolution, layout);
  checkSteps(moves, demonstrator);
  return moves;
}

// --- the readout (presentation/typeset.py's readout: the same glyphs at the same places) ------

/** Python's f"{value:.{digits}f}": the nearest decimal, an exact tie (a binary fraction) to even,
 * where toFixed takes the one farther from zero. */
function fixed(value, digits) {
  const text = value.toFixed(digits), exact = value.toFixed(100);  // every digit of a double near 1
  const point = exact.indexOf('.');
  if (!/^50*$/.test(exact.slice(point + 1 + digits))) return text;
  const towardZero = exact.slice(0, digits ? point + 1 + digits : point);
  return Number(towardZero.slice(-1)) % 2 === 0 ? towardZero : text;
}
const pyRound = (value, digits) => Number(fixed(value, digits));  // Python's round(value, digits)
const gcd = (a, b) => (b ? gcd(b, a % b) : a);

/** quat.ANGLES: how an exponential form writes its angle. */
export const ANGLES = ['radians', 'degrees'];
const PI_LETTER = '\u03c0';

// quat.any_axis: the state prints as +-1 to `digits` decimals, so its exponential form names no axis
export function anyAxis(w, digits = 3) {
  const half = Math.hypot(...w), sine = half > 0 ? Math.sin(half) / half : 1;
  return Math.max(...w.map((c) => Math.abs(sine * c))) < 0.5 * 10 ** -digits;
}

/** quat.pi_fraction: [m, d] with m/d in lowest terms, 0 < m/d <= 1, d <= 6, when value prints to
 * `decimals` places as m pi/d does; null otherwise. */
export function piFraction(value, decimals = 3) {
  const shown = pyRound(value, decimals);
  for (let d = 1; d <= 6; d++) {
    const m = roundHalfEven(shown * d / PI);
    if (m > 0 && m <= d && gcd(m, d) === 1 && pyRound(m * PI / d, decimals) === shown) return [m, d];
  }
  return null;
}

/** quat.pi_text: 'π', 'π/2', '3π/4'. */
export const piText = (m, d) => `${m !== 1 ? m : ''}${PI_LETTER}${d !== 1 ? `/${d}` : ''}`;

/** quat.principal_axis: [index 0, 1 or 2 for i, j, k, sign] of a unit u that prints to `digits`
 * places as +-i, +-j or +-k; null otherwise. */
export function principalAxis(u, digits = 3) {
  const components = u.map((c) => pyRound(c, digits));
  const big = [0, 1, 2].filter((n) => components[n] !== 0);
  if (big.length === 1 && Math.abs(components[big[0]]) === 1) return [big[0], components[big[0]] > 0 ? 1 : -1];
  return null;
}

/** typeset.readout: the two lines of the readout of the belt state w (|w| <= pi), q and its
 * exponential form with its angle in `angles` ("radians", as a class writes it, or "degrees"),
 * as glyphs [{character, style, x, y, scale}], as many for every state (blanks after the end). */
export function readoutGlyphs(w, layout, angles = 'radians') {
  const advance = (character, style = 'regular') => layout.advances[`${style} ${character}`];
  const [one, two] = readoutLines(w, 3, 4, angles, layout);
  const last = two[two.length - 1], end = last.x + advance(last.character, last.style) * last.scale;
  const blank = { character: ' ', style: 'regular', x: end, y: -layout.line_spacing, scale: 1 };
  const blanks = readoutGlyphCount(layout) - one.length - two.length;
  return [...one, ...two, ...Array.from({ length: blanks }, () => ({ ...blank }))];
}

let glyphCount = null;  // the count depends on the digits alone, not on the advances

/** typeset._readout_glyph_count: as many glyphs as the longest form (an axis, not a principal
 * one, in degrees or in radians with a multiple of pi). */
function readoutGlyphCount(layout) {
  if (glyphCount === null) {
    const longest = [0, 5 * PI / 6 * 0.6, 5 * PI / 6 * 0.8];
    glyphCount = Math.max(...[[0, 0, 1], longest].flatMap((w) => ANGLES.map((angles) => {
      const [one, two] = readoutLines(w, 3, 4, angles, layout);
      return one.length + two.length;
    })));
  }
  return glyphCount;
}

/** typeset._Pen: glyphs set at a pen that advances by each glyph's width. */
function makePen(layout) {
  const at = { x: 0, glyphs: [] };
  at.advance = (character, style = 'regular') => layout.advances[`${style} ${character}`];
  at.put = (character, style = 'regular', y = 0, scale = 1) => {
    at.glyphs.push({ character, style, x: at.x, y, scale });
    at.x += at.advance(character, style) * scale;
  };
  return at;
}

/** typeset._signed: the sign always shown, so one width whatever the value; "+0.000" for a value rounding to 0. */
function setSigned(at, value, digits, y = 0, scale = 1) {
  const text = fixed(Math.abs(value), digits);
  at.put(value < 0 && Number(text) !== 0 ? MINUS : '+', 'regular', y, scale);
  for (const c of text) at.put(c, 'regular', y, scale);
}

/** typeset._significant: a number to `figures` significant digits, always the same width. */
function setSignificant(at, value, figures, y = 0, scale = 1) {
  let decimals = figures - 1;
  while (decimals > 0 && pyRound(value, decimals) >= 10 ** (figures - decimals)) decimals -= 1;
  const end = at.x + (figures * at.advance('0') + at.advance('.')) * scale;
  for (const c of fixed(value, decimals)) at.put(c, 'regular', y, scale);
  at.x = end;
}

/** typeset._sum: ±a ± b i ± c j ..., the first sign shown, then "+" or "−" between spaced terms. */
function setSum(at, values, units, digits, y = 0, scale = 1) {
  values.forEach((value, n) => {
    if (n) {
      const text = fixed(Math.abs(value), digits);
      at.x += at.advance(' ') * scale;
      at.put(value < 0 && Number(text) !== 0 ? MINUS : '+', 'regular', y, scale);
      at.x += at.advance(' ') * scale;
      for (const c of text) at.put(c, 'regular', y, scale);
    } else setSigned(at, value, digits, y, scale);
    if (units[n]) at.put(units[n], 'bold', y, scale);
  });
}

/** typeset._readout_lines: q = ±r ± x i ± y j ± z k, then = e^((theta/2)u) under its "=". */
function readoutLines(w, digits, angleFigures, angles, layout) {
  const [x, y, z] = w.map(Number), half = Math.hypot(x, y, z);
  if (!(Number.isFinite(half) && half <= PI * (1 + 1e-12))) {
    throw new RangeError(`a readout needs a finite geodesic with |w| <= pi, got ${JSON.stringify([x, y, z])}`);
  }
  if (!ANGLES.includes(angles)) throw new RangeError(`angles must be one of ${ANGLES.join(', ')}, got ${quoted(String(angles))}`);
  const sine = half > 0 ? Math.sin(half) / half : 1;
  let at = makePen(layout);
  at.put('q'); at.x += at.advance(' ');
  const equals = at.x;
  at.put('='); at.x += at.advance(' ');
  setSum(at, [Math.cos(half), sine * x, sine * y, sine * z], ['', 'i', 'j', 'k'], digits);
  const lineOne = at.glyphs;
  at = makePen(layout);
  at.x = equals;
  at.put('='); at.x += at.advance(' ');
  at.put('e');
  if (angles === 'degrees') degreesExponent(at, [x, y, z], half, digits, angleFigures, layout);
  else radiansExponent(at, [x, y, z], half, digits, layout);
  return [lineOne, at.glyphs.map((g) => ({ ...g, y: g.y - layout.line_spacing }))];
}

/** typeset._degrees_exponent: (theta°/2)(±u_x i ± u_y j ± u_z k), raised; "(any axis)" at ±1. */
function degreesExponent(at, w, half, digits, angleFigures, layout) {
  const raise = layout.script_raise, scale = layout.script_scale, noAxis = anyAxis(w, digits);
  at.put('(', 'regular', raise, scale);
  setSignificant(at, noAxis ? (Math.cos(half) > 0 ? 0 : 360) : 2 * half * (180 / PI), angleFigures, raise, scale);
  for (const c of '\u00b0/2)(') at.put(c, 'regular', raise, scale);
  if (noAxis) {
    ['any', 'axis'].forEach((word, n) => {
      if (n) at.x += at.advance(' ') * scale;
      for (const c of word) at.put(c, 'regular', raise, scale);
    });
  } else setSum(at, w.map((c) => c / half), ['i', 'j', 'k'], digits, raise, scale);
  at.put(')', 'regular', raise, scale);
}

/** typeset._radians_exponent: theta/2 u, raised, as a class writes it: a multiple of pi as such,
 * a principal axis by name ("−(π/2)k"), another in brackets; at ±1 "0u" or "πu", ", any axis u". */
function radiansExponent(at, w, half, digits, layout) {
  const raise = layout.script_raise, scale = layout.script_scale;
  if (anyAxis(w, digits)) {
    at.put(Math.cos(half) < 0 ? PI_LETTER : '0', 'regular', raise, scale);
    at.put('u', 'regular', raise, scale);
    at.put(',');
    for (const word of ['any', 'axis', 'u']) {
      at.x += at.advance(' ');
      for (const c of word) at.put(c);
    }
    return;
  }
  const u = w.map((c) => c / half), principal = principalAxis(u, digits), fraction = piFraction(half);
  if (principal !== null && principal[1] < 0) at.put(MINUS, 'regular', raise, scale);
  for (const c of fraction ? `(${piText(...fraction)})` : fixed(half, 3)) at.put(c, 'regular', raise, scale);
  if (principal !== null) {
    at.put('ijk'[principal[0]], 'bold', raise, scale);
    return;
  }
  at.put('(', 'regular', raise, scale);
  setSum(at, u, ['i', 'j', 'k'], digits, raise, scale);
  at.put(')', 'regular', raise, scale);
}

/** typeset.text_of: placed glyphs as plain text, a line each: a space where the pen skipped a gap,
 * "^" before a raised run (in brackets when longer than one glyph), "_" before a lowered one. */
export function textOf(glyphs, layout) {
  const lines = new Map();
  for (const g of glyphs) {
    const number = roundHalfEven(-g.y / layout.line_spacing);
    if (!lines.has(number)) lines.set(number, []);
    lines.get(number).push(g);
  }
  const braced = (line, script, start, count) => (script === '^' && count > 1 ? `${line.slice(0, start)}(${line.slice(start)})` : line);
  return [...lines.keys()].sort((a, b) => a - b).map((number) => {
    const baseline = -number * layout.line_spacing;
    let end = null, script = '', line = '', runStart = 0, runCount = 0;
    for (const g of [...lines.get(number)].sort((a, b) => a.x - b.x)) {
      if (g.character === ' ') continue;
      const shift = g.y > baseline + 0.5 * layout.script_raise ? '^' : g.y < baseline - 0.5 * layout.script_lower ? '_' : '';
      if (script && shift !== script) line = braced(line, script, runStart, runCount);
      if (end !== null && g.x - end > 0.2 * g.scale && !(shift && shift !== script) && !line.endsWith('(')) line += ' ';
      if (shift && shift !== script) { line += shift; runStart = line.length; runCount = 0; }
      line += g.character;
      runCount += 1;
      end = g.x + layout.advances[`${g.style} ${g.character}`] * g.scale;
      script = shift;
    }
    return script ? braced(line, script, runStart, runCount) : line;
  }).join('\n');
}

// --- the rotation ball (core/rotation_ball.py: SO(3) as the ball of radius pi, its jumps to the antipode) ---

export const BALL_SURFACE = 1e-6;  // rotation_ball.SURFACE: samples this near q0 = 0 are on the surface
export const BALL_UNIT_TOLERANCE = 1e-5;  // rotation_ball.UNIT_TOLERANCE
const SMALLEST_ROTATION = 1e-12;  // lift.SMALLEST
const dot4 = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
const listed = (values) => `[${values.map((c) => (Number.isInteger(c) ? c.toFixed(1) : String(c))).join(', ')}]`;

/** lift.unit_quaternions: the quaternions (n arrays of 4) as unit quaternions; RangeError naming the
 * first that is zero, infinite or NaN, or off unit length by more than ``tolerance`` if one is given. */
export function unitQuaternions(quaternions, tolerance = null) {
  if (!Array.isArray(quaternions) || quaternions.length === 0 || quaternions.some((q) => q === null || q.length !== 4)) {
    throw new RangeError('expected a sequence of quaternions (n, 4)');
  }
  return quaternions.map((given, n) => {
    const q = Array.from(given, Number), scale = Math.max(...q.map(Math.abs));
    const scaledQ = q.map((c) => c / (scale > 0 ? scale : 1));
    const size = q.every(Number.isFinite) ? scale * Math.sqrt(dot4(scaledQ, scaledQ)) : NaN;
    if (!(size > SMALLEST_ROTATION)) throw new RangeError(`quaternion ${n} is no rotation: ${listed(q)}`);
    if (tolerance !== null && Math.abs(size - 1) > tolerance) {
      throw new RangeError(`quaternion ${n} is not a unit quaternion: ${listed(q)} (length ${Number(size.toPrecision(6))})`);
    }
    const norm = Math.sqrt(dot4(scaledQ, scaledQ));
    return scaledQ.map((c) => c / norm);
  });
}

/** rotation_ball._signs: the sign making each sample its representative (that of q0 off the surface,
 * on it continuity from the last sample off it before, or for a path that starts on it the first after). */
function ballSigns(q) {
  const count = q.length, lift = [1];
  for (let n = 1; n < count; n++) lift.push(lift[n - 1] * (dot4(q[n], q[n - 1]) < 0 ? -1 : 1));
  const off = q.map((r) => Math.abs(r[0]) > BALL_SURFACE);
  if (!off.some(Boolean)) return lift;
  const before = [], after = new Array(count);
  for (let n = 0, last = -1; n < count; n++) { if (off[n]) last = n; before.push(last); }
  for (let n = count - 1, next = count; n >= 0; n--) { if (off[n]) next = n; after[n] = next; }
  return lift.map((sign, n) => {
    const anchor = before[n] >= 0 ? before[n] : after[n];
    return (q[anchor][0] > 0 ? 1 : -1) * lift[anchor] * sign;
  });
}

/** rotation_ball._points: p = theta n of each representative, theta = 2 atan2(|v|, |r0|) <= pi. */
function ballPoint(r) {
  const v = r.slice(1), sine = Math.sqrt(dot(v, v)), angle = 2 * Math.atan2(sine, Math.abs(r[0]));
  return scaled(v, sine > 0 ? angle / sine : 0);
}

/** rotation_ball._exits: where the shortest turn from ``before`` to the far side's ``after`` leaves the ball. */
function ballExit(before, after) {
  const onward = scaled(after, -1), x = [0, 1, 2, 3].map((n) => Math.abs(onward[0]) * before[n] + Math.max(before[0], 0) * onward[n]);
  const v = x.slice(1);
  return scaled(v, PI / Math.sqrt(dot(v, v)));
}

/** rotation_ball.path: the ball's path of sampled rotations (unit quaternions of either sign,
 * consecutive ones less than half a turn apart): {points, crossings, exits, representatives}. */
export function ballPath(quaternions) {
  const q = unitQuaternions(quaternions, BALL_UNIT_TOLERANCE), signs = ballSigns(q);
  const representatives = q.map((r, n) => scaled(r, signs[n]));
  const crossings = [];
  for (let n = 1; n < q.length; n++) if (dot4(representatives[n], representatives[n - 1]) < 0) crossings.push(n);
  return {
    points: representatives.map(ballPoint),
    crossings,
    exits: crossings.map((n) => ballExit(representatives[n - 1], representatives[n])),
    representatives,
  };
}

/** BallPath.pieces: the path as polylines, split at the crossings, each ending at its exit and the
 * next beginning at the antipode. */
export function ballPieces(path) {
  const bounds = [0, ...path.crossings, path.points.length];
  return path.crossings.concat([null]).map((_, n) => [
    ...(n > 0 ? [scaled(path.exits[n - 1], -1)] : []),
    ...path.points.slice(bounds[n], bounds[n + 1]),
    ...(n < path.crossings.length ? [path.exits[n]] : []),
  ]);
}
