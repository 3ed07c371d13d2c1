// The rotation ball beside the belt, shared by the pages (twin.js, live.js), drawn as the movies'
// inset draws it (qd_addon/pipeline/ball_inset.py): the rotations as the ball of radius pi seen
// from its own eyepoint, its outline, the i, j, k axes and the i-k circle, the path so far, the
// tag's rotation as a dark point, orange dots where the path leaves through the surface and comes
// back in at the opposite point, and under it the count of jumps. The path is the core's
// (rotation_ball.path: the twin's data, or qd_core.js's ballPath of the live frames). No motion of
// its own: it changes only with the frame shown.

const SVG = 'http://www.w3.org/2000/svg';
const LABEL_REACH = 1.25, LABEL_CLEARANCE = 0.3, LABEL_HALF_HEIGHT = 0.42, LABEL_HALF_WIDTH = 0.33;  // ball_inset's, in ems
const PATH_WIDTH = 0.048, JUMP_RADIUS = 0.06, MARKER_RADIUS = 0.09;  // of the ball's radius (ball_display's)
const OUTLINE_WIDTH = 2, LINE_WIDTH = 1.5;  // px

/** A linear RGB colour as CSS (sRGB), as three.js and Blender's Standard view show it. */
export function css(rgb) {
  const encode = (c) => (c <= 0.0031308 ? 12.92 * c : 1.055 * c ** (1 / 2.4) - 0.055);
  return `rgb(${rgb.map((c) => Math.round(255 * Math.min(1, Math.max(0, encode(c))))).join(' ')})`;
}

export const jumpsText = (count) => `${count} jump${count === 1 ? '' : 's'}`;  // ball_inset.count_text

/**
 * The path up to sample ``n`` of a ball path ({points, crossings, exits}): its pieces as polylines
 * (each ending at its exit, the next beginning at the antipode, both reached at the crossing's
 * sample, as ball_display.path_geometry keys them), the jumps' dots (exits and entries) and the
 * count of jumps so far.
 */
export function soFar(path, n) {
  const bounds = [0, ...path.crossings, path.points.length], pieces = [], dots = [];
  for (let m = 0; m + 1 < bounds.length && bounds[m] <= n; m++) {
    const piece = path.points.slice(bounds[m], Math.min(bounds[m + 1], n + 1));
    if (m > 0) piece.unshift(path.exits[m - 1].map((c) => -c));
    if (m < path.crossings.length && path.crossings[m] <= n) {
      piece.push(path.exits[m]);
      dots.push(path.exits[m], path.exits[m].map((c) => -c));
    }
    pieces.push(piece);
  }
  return { pieces, dots, jumps: dots.length / 2 };
}

function make(name, attributes = {}, parent = null) {
  const node = document.createElementNS(SVG, name);
  for (const [key, value] of Object.entries(attributes)) node.setAttribute(key, value);
  if (parent) parent.appendChild(node);
  return node;
}

export class BallView {
  /** Draw into ``svg`` (sized by the page's layout) the ball ``look`` describes (web_twin.ball_look). */
  constructor(svg, look) {
    Object.assign(this, { svg, look, path: null, n: 0, geometry: null });
    const colour = (name) => css(look.colours[name]);
    svg.replaceChildren();
    this.shell = make('circle', { fill: colour('shell'), 'fill-opacity': look.shell_opacity }, svg);
    this.circle = make('polyline', { fill: 'none', stroke: colour('circle'), 'stroke-width': LINE_WIDTH }, svg);
    this.axes = [...'ijk'].map((axis) => make('line', { stroke: colour(axis), 'stroke-width': LINE_WIDTH }, svg));
    this.outline = make('circle', { fill: 'none', stroke: colour('outline'), 'stroke-width': OUTLINE_WIDTH }, svg);
    this.pieces = make('g', { fill: 'none', stroke: colour('path'), 'stroke-linecap': 'round', 'stroke-linejoin': 'round' }, svg);
    this.dots = make('g', { fill: colour('jump') }, svg);
    this.marker = make('circle', { fill: colour('marker') }, svg);
    this.labels = [...'ijk'].map((axis) => {
      const label = make('text', { 'font-weight': 'bold', 'text-anchor': 'middle', 'dominant-baseline': 'central', fill: css(look.labels[axis]) }, svg);
      label.textContent = axis;
      return label;
    });
    this.count = make('text', { 'text-anchor': 'middle', class: 'count' }, svg);
    svg.setAttribute('role', 'img');
    new ResizeObserver(() => this.layout()).observe(svg);  // the page's layout sizes the svg
  }

  /** Where ball point p is drawn, in the svg's pixels. */
  place(p) {
    const { centre, scale } = this.geometry, [right, up] = this.look.view;
    return [centre[0] + scale * (right[0] * p[0] + right[1] * p[1] + right[2] * p[2]),
            centre[1] - scale * (up[0] * p[0] + up[1] * p[1] + up[2] * p[2])];
  }

  /** Fit the ball to the svg's box: labels around it, the count under it (on each resize). */
  layout() {
    const box = this.svg.getBoundingClientRect(), em = parseFloat(getComputedStyle(this.svg).fontSize);
    const room = 1.25 * em, under = 1.5 * em;
    const radius = Math.max(8, Math.min(box.width / 2 - room, (box.height - under) / 2 - room));
    this.svg.setAttribute('viewBox', `0 0 ${box.width} ${box.height}`);
    this.geometry = { centre: [box.width / 2, room + radius], radius, scale: radius / Math.PI, em };
    const [cx, cy] = this.geometry.centre;
    for (const disc of [this.shell, this.outline]) Object.entries({ cx, cy, r: radius }).forEach(([k, v]) => disc.setAttribute(k, v));
    const turn = Array.from({ length: 97 }, (_, n) => 2 * Math.PI * n / 96);
    this.circle.setAttribute('points', turn.map((a) => this.place([Math.PI * Math.cos(a), 0, Math.PI * Math.sin(a)]).join(',')).join(' '));
    [[1, 0, 0], [0, 1, 0], [0, 0, 1]].forEach((axis, n) => {
      const [x1, y1] = this.place(axis.map((c) => -Math.PI * c)), [x2, y2] = this.place(axis.map((c) => Math.PI * c));
      Object.entries({ x1, y1, x2, y2 }).forEach(([k, v]) => this.axes[n].setAttribute(k, v));
      // as ball_inset._labels: beyond the axis's end, or clear of the outline where it is foreshortened
      const along = [x2 - cx, y2 - cy], length = Math.hypot(...along), unit = along.map((c) => c / length);
      const extent = em * (LABEL_HALF_WIDTH * Math.abs(unit[0]) + LABEL_HALF_HEIGHT * Math.abs(unit[1]));
      const reach = Math.max(LABEL_REACH * length, radius + LABEL_CLEARANCE * em + extent);
      this.labels[n].setAttribute('x', cx + reach * unit[0]);
      this.labels[n].setAttribute('y', cy + reach * unit[1]);
    });
    this.count.setAttribute('x', cx);
    this.count.setAttribute('y', cy + radius + room + 0.35 * em);
    this.pieces.setAttribute('stroke-width', Math.max(3, PATH_WIDTH * radius));
    this.marker.setAttribute('r', Math.max(6, MARKER_RADIUS * radius));
    this.drawn = null;
    if (this.path) this.show(this.path, this.n);
  }

  /** Show the path ``path`` (the core's ball path) up to its sample ``n``, the marker at that sample. */
  show(path, n) {
    n = Math.max(0, Math.min(path.points.length - 1, n));
    this.path = path;
    this.n = n;
    if (!this.geometry) this.layout();
    if (this.drawn && this.drawn.path === path && this.drawn.n === n) return;
    this.drawn = { path, n };
    const shown = soFar(path, n);
    const line = (points) => points.map((p) => this.place(p).map((c) => c.toFixed(2)).join(',')).join(' ');
    while (this.pieces.childElementCount > shown.pieces.length) this.pieces.lastChild.remove();
    while (this.pieces.childElementCount < shown.pieces.length) make('polyline', {}, this.pieces);
    shown.pieces.forEach((piece, m) => this.pieces.children[m].setAttribute('points', line(piece)));
    if (this.dots.childElementCount !== shown.dots.length) {
      this.dots.replaceChildren(...shown.dots.map(() => make('circle', { r: Math.max(5, JUMP_RADIUS * this.geometry.radius) })));
    }
    shown.dots.forEach((p, m) => {
      const [x, y] = this.place(p);
      this.dots.children[m].setAttribute('cx', x);
      this.dots.children[m].setAttribute('cy', y);
    });
    const [x, y] = this.place(path.points[n]);
    this.marker.setAttribute('cx', x);
    this.marker.setAttribute('cy', y);
    const count = jumpsText(shown.jumps);
    if (this.count.textContent !== count) {
      this.count.textContent = count;
      this.svg.setAttribute('aria-label', `the rotation ball: the tag's rotation as a point, its axis times its angle; `
        + `the path so far ${count} to the opposite point`);
    }
  }

  /** What is drawn, for tests and scripts: the sample shown, its point, the jumps so far, and in
   * the page's CSS pixels the ball's centre and radius and the marker's centre. */
  state() {
    if (!this.path) return null;
    const box = this.svg.getBoundingClientRect(), page = ([x, y]) => [box.left + x, box.top + y];
    const shown = soFar(this.path, this.n);
    return {
      sample: this.n,
      point: this.path.points[this.n].slice(),
      jumps: shown.jumps,
      count: this.count.textContent,
      centre: page(this.geometry.centre),
      radius: this.geometry.radius,
      marker: page(this.place(this.path.points[this.n])),
      dots: shown.dots.map((p) => page(this.place(p))),
      drawn: shown.pieces.map((piece) => piece.map((p) => p.slice())),
    };
  }
}
