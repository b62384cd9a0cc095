// The action predictions as a timeline: one row per recognised pair
// (data-action-id), with its action, probability and anchors, and bars over
// the last 60 s: each bar is one stretch of the pair's recognition, coloured by
// the action it was read as, as tall as its probability.
//
// Reads the stream's `action.predicted` (the live pairs when the recognition
// changed) and the snapshot's `actions`; GET /api/v1/actions (polled by
// app.js) says which pairs ended, since the stream only carries live ones.

import { el, svg, setAttrs, setText, actionColour, anchorColour, pct } from './util.js';

export const WINDOW_S = 60;
const BAR_WIDTH = 600;
const BAR_HEIGHT = 22;
const SAMPLE_S = 0.1;  // keep at most one point per 0.1 s (recognition samples at 10 Hz)

export class Timeline {
  constructor({ onSelect }) {
    this.root = document.getElementById('timeline');
    this.onSelect = onSelect;
    this.actions = new Map();  // action_id -> {action, points: [{t, action, p}], ...}
    this.rows = new Map();     // action_id -> row nodes
    this.empty = el('p', { class: 'empty' }, 'no action recognised in the last 60 s');
    this.root.append(this.empty);
  }

  // One RecognizedAction (from action.predicted, the snapshot or /actions) at time t.
  update(action, t) {
    if (!action || action.action_id == null) return;
    const id = String(action.action_id);
    let entry = this.actions.get(id);
    if (!entry) {
      entry = { points: [] };
      this.actions.set(id, entry);
      const start = Number(action.start);
      if (Number.isFinite(start) && start < t) entry.points.push({ t: start, action: action.action, p: action.probability });
    }
    Object.assign(entry, {
      action_id: id, action: action.action, probability: Number(action.probability) || 0,
      anchors: Array.isArray(action.anchors) ? action.anchors : [], current: action.current || {},
      start: action.start, end: action.end ?? entry.end ?? null, last: action.last ?? t,
    });
    const last = entry.points[entry.points.length - 1];
    const at = Number.isFinite(Number(action.last)) ? Number(action.last) : t;
    // A new bar when the reading changes (another action, or the probability
    // by 3 points or more); else the last bar grows. Keeps ~tens of bars per
    // row rather than 600 (10 Hz over 60 s).
    const changed = !last || last.action !== action.action || Math.abs(last.p - entry.probability) >= 0.03;
    if (changed && (!last || at - last.t >= SAMPLE_S || last.action !== action.action)) {
      entry.points.push({ t: at, action: action.action, p: entry.probability });
    }
  }

  // The ids /api/v1/actions lists as live; every other pair has ended.
  reconcile(live, finished, now) {
    const liveIds = new Set(live.map((a) => String(a.action_id)));
    for (const a of finished) {
      const entry = this.actions.get(String(a.action_id));
      if (entry && entry.end == null) entry.end = a.end ?? now;
    }
    for (const [id, entry] of this.actions) if (!liveIds.has(id) && entry.end == null) entry.end = entry.last ?? now;
    for (const a of live) this.update(a, now);
  }

  render(now, selected) {
    const from = now - WINDOW_S;
    for (const [id, entry] of this.actions) {
      entry.points = entry.points.filter((p, i, all) => i === all.length - 1 || all[i + 1].t >= from);
      const end = entry.end ?? now;
      if (end < from) this.actions.delete(id);
    }
    const order = [...this.actions.values()].sort((a, b) => (a.end == null) - (b.end == null) || Number(a.action_id) - Number(b.action_id)).reverse();
    this.empty.hidden = order.length > 0;
    const seen = new Set();
    order.forEach((entry, index) => {
      seen.add(entry.action_id);
      const row = this.row(entry.action_id);
      // Keep the rows in order (live first, newest first), moving only what moved.
      if (this.root.children[index + 1] !== row.node) this.root.insertBefore(row.node, this.root.children[index + 1] || null);
      const [mover, partner] = entry.anchors;
      row.node.classList.toggle('ended', entry.end != null);
      row.node.classList.toggle('selected', selected != null && entry.anchors.includes(selected));
      setAttrs(row.node, { 'data-action': entry.action, 'data-probability': entry.probability.toFixed(3) });
      setText(row.action, entry.action);
      row.action.style.color = actionColour(entry.action);
      setText(row.prob, pct(entry.probability));
      setAnchor(row.mover, mover);
      setAnchor(row.partner, partner);
      setText(row.status, entry.end != null ? 'ended' : `now: ${currentReading(entry.current)}`);
      this.drawBars(row, entry, from, now);
    });
    for (const [id, row] of this.rows) {
      if (!seen.has(id)) {
        row.node.remove();
        this.rows.delete(id);
      }
    }
  }

  row(id) {
    let row = this.rows.get(id);
    if (row) return row;
    const action = el('b', { class: 'action-name' });
    const prob = el('span', { class: 'prob mono' });
    const mover = el('button', { type: 'button', class: 'link' });
    const partner = el('button', { type: 'button', class: 'link' });
    const status = el('span', { class: 'sub' });
    const bars = svg('svg', { class: 'bars', viewBox: `0 0 ${BAR_WIDTH} ${BAR_HEIGHT}`, preserveAspectRatio: 'none' });
    for (const b of [mover, partner]) b.addEventListener('click', () => b.dataset.anchor && this.onSelect(b.dataset.anchor));
    const node = el('div', { class: 'action-row', 'data-action-id': id },
      el('div', { class: 'action-label' }, el('span', { class: 'mono sub' }, `#${id}`), ' ', action, ' ', prob, ' ',
        mover, el('span', { class: 'sub' }, ' → '), partner, ' ', status),
      bars);
    row = { node, action, prob, mover, partner, status, bars };
    this.rows.set(id, row);
    return row;
  }

  drawBars(row, entry, from, now) {
    const x = (t) => ((Math.max(t, from) - from) / WINDOW_S) * BAR_WIDTH;
    const rects = [];
    const end = entry.end ?? now;
    for (let i = 0; i < entry.points.length; i++) {
      const p = entry.points[i];
      const t1 = i + 1 < entry.points.length ? entry.points[i + 1].t : end;
      if (t1 < from) continue;
      const w = x(t1) - x(p.t);
      if (w <= 0) continue;
      const h = Math.max(1, (Number(p.p) || 0) * BAR_HEIGHT);
      rects.push(svg('rect', { x: x(p.t).toFixed(2), width: (w + 0.3).toFixed(2), y: (BAR_HEIGHT - h).toFixed(2), height: h.toFixed(2), fill: actionColour(p.action) }));
    }
    row.bars.replaceChildren(...rects);
  }
}

function setAnchor(button, id) {
  setText(button, id || '?');
  if (id) button.dataset.anchor = id;  // not data-anchor-id: that marks the list's and map's anchors
  button.style.color = id ? anchorColour(id) : '';
}

// "stir 99% · pour 1%": the last sample's two best classes.
function currentReading(current) {
  return Object.entries(current || {}).sort((a, b) => b[1] - a[1]).slice(0, 2)
    .map(([k, p]) => `${k} ${pct(p)}`).join(' · ') || '–';
}
