// The top-down map of the table: each anchor where it is, with its trail.
//
// Positions are in the camera frame (x right, y down, z forward, metres).
// With the table plane n.p + d = 0 from the stream's `stats.table` (n pointing
// up towards the camera), a point p maps to table coordinates
//   U = p.u,  V = p.v,  u = unit(e_x - (e_x.n) n),  v = n x u
// (u: the camera's x axis laid on the table; v: away from the camera along the
// table). Before a table is known, (U, V) = (x, z). The origin is the camera's
// foot on the table, drawn as a small triangle when in view; V grows upwards
// on screen (the camera looks up the map).
//
// Each anchor is <g class="anchor" data-anchor-id data-x=U data-y=V> holding
// its <polyline class="trail">, a marker and its symbol.

import { svg, setAttrs, setText, anchorColour } from './util.js';

const WIDTH = 480;
const HEIGHT = 360;
const MARGIN = 28;

export function tableBasis(table) {
  if (!Array.isArray(table) || table.length < 3) return null;
  let [a, b, c] = table.map(Number);
  const norm = Math.hypot(a, b, c);
  if (!(norm > 1e-9)) return null;
  const n = [a / norm, b / norm, c / norm];
  const dot = n[0];  // e_x . n
  let u = [1 - dot * n[0], -dot * n[1], -dot * n[2]];
  const un = Math.hypot(...u);
  if (!(un > 1e-6)) return null;  // plane perpendicular to the camera's x axis: not a table
  u = u.map((x) => x / un);
  const v = [n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0]];
  return { u, v };
}

// Camera-frame position -> [U, V] on the table.
export function project(basis, p) {
  if (!basis) return [p.x, p.z];
  const { u, v } = basis;
  return [p.x * u[0] + p.y * u[1] + p.z * u[2], p.x * v[0] + p.y * v[1] + p.z * v[2]];
}

export class MapView {
  constructor({ onSelect }) {
    this.root = document.getElementById('map');
    this.info = document.getElementById('map-info');
    this.onSelect = onSelect;
    this.gridLayer = svg('g', { class: 'grid' });
    this.anchorLayer = svg('g', { class: 'anchors' });
    this.cameraMark = svg('path', { class: 'camera-mark', d: 'M0,0 l-7,12 h14 z' });
    this.root.append(this.gridLayer, this.cameraMark, this.anchorLayer);
    this.nodes = new Map();  // anchor_id -> {group, trail, marker, label}
    this.bounds = null;      // [minU, maxU, minV, maxV] in metres, kept while it fits
    this.gridKey = '';
  }

  // anchors: [{anchor_id, category, state, position}], trails: Map id -> [{x,y,z}],
  // table: stats.table or null, selected: anchor id or null.
  render(anchors, trails, table, selected) {
    const basis = tableBasis(table);
    setText(this.info, basis ? 'table plane · metres' : 'camera x, z (no table yet) · metres');
    const items = [];
    for (const a of anchors) {
      if (!a.position || a.state === 'deleted') continue;
      const [u, v] = project(basis, a.position);
      if (!Number.isFinite(u) || !Number.isFinite(v)) continue;
      const trail = (trails.get(a.anchor_id) || []).map((p) => project(basis, p));
      items.push({ a, u, v, trail });
    }
    this.fit(items);
    const [minU, maxU, minV, maxV] = this.bounds;
    const scale = Math.min((WIDTH - 2 * MARGIN) / (maxU - minU), (HEIGHT - 2 * MARGIN) / (maxV - minV));
    const ox = WIDTH / 2 - ((minU + maxU) / 2) * scale;
    const oy = HEIGHT / 2 + ((minV + maxV) / 2) * scale;
    const sx = (u) => ox + u * scale;
    const sy = (v) => oy - v * scale;
    this.drawGrid(sx, sy);
    // The camera's foot, when it is in view (the map fits the anchors, not the camera).
    const inView = minU <= 0 && maxU >= 0 && minV <= 0 && maxV >= 0;
    this.cameraMark.setAttribute('visibility', inView ? 'visible' : 'hidden');
    this.cameraMark.setAttribute('transform', `translate(${sx(0).toFixed(1)},${sy(0).toFixed(1)})`);

    const seen = new Set();
    for (const { a, u, v, trail } of items) {
      const id = a.anchor_id;
      seen.add(id);
      const node = this.node(id);
      setAttrs(node.group, {
        'data-x': u.toFixed(3), 'data-y': v.toFixed(3), 'data-state': a.state,
        class: `anchor${a.state === 'lost' ? ' lost' : ''}${id === selected ? ' selected' : ''}`,
      });
      node.trail.setAttribute('points', trail.map(([tu, tv]) => `${sx(tu).toFixed(1)},${sy(tv).toFixed(1)}`).join(' '));
      setAttrs(node.marker, { cx: sx(u).toFixed(1), cy: sy(v).toFixed(1) });
      setAttrs(node.label, { x: (sx(u) + 7).toFixed(1), y: (sy(v) - 6).toFixed(1) });
      // Labels for the active and the selected anchors only: lost ones would crowd the map.
      setText(node.label, a.state === 'lost' && id !== selected ? '' : id);
      setText(node.title, `${id} (${a.category}, ${a.state}) U ${u.toFixed(2)} m, V ${v.toFixed(2)} m`);
    }
    for (const [id, node] of this.nodes) {
      if (!seen.has(id)) {
        node.group.remove();
        this.nodes.delete(id);
      }
    }
  }

  node(id) {
    let node = this.nodes.get(id);
    if (node) return node;
    const colour = anchorColour(id);
    const trail = svg('polyline', { class: 'trail', stroke: colour });
    const marker = svg('circle', { class: 'marker', r: 5, fill: colour, stroke: colour });
    const label = svg('text', { class: 'map-label', fill: colour });
    const title = svg('title');
    const group = svg('g', { class: 'anchor', 'data-anchor-id': id }, trail, marker, label, title);
    group.addEventListener('click', () => this.onSelect(id));
    this.anchorLayer.append(group);
    node = { group, trail, marker, label, title };
    this.nodes.set(id, node);
    return node;
  }

  // Keeps the view still: grows to fit every point (rounded out to 0.25 m,
  // at least 1 m each way) and shrinks only when the points fill less than a
  // third of it, so the map does not jump with every frame.
  fit(items) {
    let b = [Infinity, -Infinity, Infinity, -Infinity];
    const add = (u, v) => {
      b = [Math.min(b[0], u), Math.max(b[1], u), Math.min(b[2], v), Math.max(b[3], v)];
    };
    for (const { u, v, trail } of items) {
      add(u, v);
      for (const [tu, tv] of trail) add(tu, tv);
    }
    if (!Number.isFinite(b[0])) {  // nothing to show: keep the last view, or 1 m in front of the camera
      if (!this.bounds) this.bounds = [-0.5, 0.5, 0.5, 1.5];
      return;
    }
    const step = 0.25;
    const want = [Math.floor(b[0] / step) * step - step / 2, Math.ceil(b[1] / step) * step + step / 2,
      Math.floor(b[2] / step) * step - step / 2, Math.ceil(b[3] / step) * step + step / 2];
    for (const [lo, hi] of [[0, 1], [2, 3]]) {
      if (want[hi] - want[lo] < 1) {
        const mid = (want[hi] + want[lo]) / 2;
        want[lo] = mid - 0.5;
        want[hi] = mid + 0.5;
      }
    }
    const cur = this.bounds;
    const fits = cur && want[0] >= cur[0] && want[1] <= cur[1] && want[2] >= cur[2] && want[3] <= cur[3];
    const area = (x) => (x[1] - x[0]) * (x[3] - x[2]);
    if (!fits || area(want) < area(cur) / 3) this.bounds = want;
  }

  // Metres grid: a line every 0.1 m, stronger and labelled every 0.5 m.
  drawGrid(sx, sy) {
    const [minU, maxU, minV, maxV] = this.bounds;
    const key = `${this.bounds.join(',')}`;
    if (key === this.gridKey) return;
    this.gridKey = key;
    this.gridLayer.replaceChildren();
    const lines = [];
    const labels = [];
    for (let i = Math.ceil(minU * 10); i <= Math.floor(maxU * 10); i++) {
      const x = sx(i / 10).toFixed(1);
      const major = i % 5 === 0;
      lines.push(svg('line', { x1: x, x2: x, y1: sy(minV), y2: sy(maxV), class: major ? 'major' : 'minor' }));
      if (major) labels.push(svg('text', { x: +x + 2, y: HEIGHT - 4, class: 'grid-label' }, `${(i / 10).toFixed(1)}`));
    }
    for (let i = Math.ceil(minV * 10); i <= Math.floor(maxV * 10); i++) {
      const y = sy(i / 10).toFixed(1);
      const major = i % 5 === 0;
      lines.push(svg('line', { x1: sx(minU), x2: sx(maxU), y1: y, y2: y, class: major ? 'major' : 'minor' }));
      if (major) labels.push(svg('text', { x: 2, y: +y - 2, class: 'grid-label' }, `${(i / 10).toFixed(1)}`));
    }
    this.gridLayer.append(...lines, ...labels);
  }
}
