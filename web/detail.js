// The detail panel for the chosen anchor (#detail, data-anchor-id):
//   - the anchor itself            GET /api/v1/anchors/{id}
//   - a plot of its position       GET /api/v1/anchors/{id}/history?from=&to=   (#detail-plot: x, y, z against time)
//   - its events                   GET /api/v1/events?anchor_id={id}, and merges into it (GET /api/v1/events?kind=merge)
//   - for each relabel or merge, the ConceptNet evidence: the event's details
//     (action, partner, score) and GET /api/v1/affordances?concept=&action= (affords, score, via, edges)
// The plot covers the 60 s before "now" (the daemon's time, or the slider's time in past mode).

import { el, svg, setText, anchorColour, actionColour, pct, duration, clock, topCategories } from './util.js';
import { get, query } from './api.js';

const PLOT_WINDOW_S = 60;
const PLOT_W = 600;
const PLOT_H = 180;
const PAD = { left: 44, right: 10, top: 10, bottom: 22 };
const AXES = [['x', '#c0392b'], ['y', '#27ae60'], ['z', '#2c6fbb']];

export class Detail {
  constructor({ onHistory, conceptnetUnavailable }) {
    this.conceptnetUnavailable = conceptnetUnavailable;
    this.conceptnetError = null;  // the first failure's message: not asked again until "ask again"
    this.root = document.getElementById('detail');
    this.onHistory = onHistory;  // (id, samples) -> the map uses them as the trail
    this.id = null;
    this.generation = 0;
    this.evidence = new Map();   // "concept|action" -> Promise of the affordance answer
    this.request = 0;            // the latest refresh's number: older answers are dropped
    this.loadingGeneration = null;  // the selection (generation) whose load is in flight
  }

  // Chooses an anchor (null clears the panel).
  select(id, at) {
    this.id = id;
    this.generation++;
    this.evidenceKey = null;
    this.root.replaceChildren();
    if (!id) {
      this.root.removeAttribute('data-anchor-id');
      this.root.append(el('p', { class: 'empty' }, 'select an anchor in the list or on the map'));
      return;
    }
    this.root.setAttribute('data-anchor-id', id);
    this.header = el('div', { class: 'detail-head' });
    this.plot = svg('svg', { id: 'detail-plot', viewBox: `0 0 ${PLOT_W} ${PLOT_H}`, preserveAspectRatio: 'none', role: 'img', 'aria-label': `position history of ${id}` });
    this.plotNote = el('p', { class: 'sub' }, 'loading history…');
    this.events = el('div', { class: 'detail-events' }, el('p', { class: 'sub' }, 'loading events…'));
    this.evidenceBox = el('div', { class: 'detail-evidence' });
    const close = el('button', { type: 'button', class: 'close', title: 'close' }, '×');
    close.addEventListener('click', () => this.root.dispatchEvent(new CustomEvent('deselect', { bubbles: true })));
    this.root.append(
      el('div', { class: 'detail-title' }, el('span', { class: 'swatch', style: { background: anchorColour(id) } }), el('b', {}, id), close),
      this.header,
      el('div', { class: 'detail-cols' },
        el('div', { class: 'detail-plot-box' },
          el('h3', {}, 'position (camera frame, m) against time'),
          el('div', { class: 'legend' }, ...AXES.map(([k, c]) => el('span', { style: { color: c } }, `— ${k}`))),
          this.plot, this.plotNote),
        el('div', {}, el('h3', {}, 'events'), this.events)),
      el('h3', {}, 'ConceptNet evidence (relabels and merges)'), this.evidenceBox);
    this.refresh(at, true);
  }

  // Reloads the anchor, its history and (when `withEvents`) its events, as of
  // time `at`. A `poll` (the 2 s live refresh) is skipped while a load of the
  // same selection is in flight; any other call loads, and only the newest
  // call's answers are shown (a new selection, the slider, going live).
  async refresh(at, withEvents, { poll = false } = {}) {
    const id = this.id;
    if (!id) return;
    const generation = this.generation;
    if (poll && this.loadingGeneration === generation) return;
    const request = ++this.request;
    this.loadingGeneration = generation;
    const from = at - PLOT_WINDOW_S;
    const enc = encodeURIComponent(id);
    try {
      const [anchor, history, events, merges] = await Promise.all([
        get(`api/v1/anchors/${enc}`),
        get(`api/v1/anchors/${enc}/history${query({ from: from.toFixed(3), to: at.toFixed(3), limit: 5000 })}`),
        withEvents ? get(`api/v1/events${query({ anchor_id: id, limit: 1000 })}`) : null,
        withEvents ? get(`api/v1/events${query({ kind: 'merge', limit: 1000 })}`) : null,
      ]);
      if (generation !== this.generation || request !== this.request) return;
      this.showAnchor(anchor, at);
      this.showHistory(history, from, at);
      if (withEvents) this.showEvents(events, merges, at);
    } finally {
      if (request === this.request) this.loadingGeneration = null;
    }
  }

  showAnchor(answer, at) {
    if (!answer.ok) {
      this.header.replaceChildren(el('p', { class: 'error' }, answer.status === 404 ? 'this anchor no longer exists' : answer.message));
      return;
    }
    const a = answer.body;
    const p = a.position;
    const fields = [
      ['category', a.category], ['state', a.state + (a.confirmed ? '' : ' (unconfirmed)')],
      ['confidence', pct(a.confidence)], ['observations', a.observations],
      ['age', duration(at - a.created)], ['last seen', `${duration(at - a.last_seen)} ago`],
      ['position', p ? `x ${p.x.toFixed(3)} y ${p.y.toFixed(3)} z ${p.z.toFixed(3)} m` : '–'],
    ];
    if (a.deleted_at != null) fields.push(['deleted', clock(a.deleted_at)]);
    const dl = el('dl', { class: 'facts' });
    for (const [k, v] of fields) dl.append(el('dt', {}, k), el('dd', {}, String(v)));
    const dist = el('div', { class: 'dist' });
    for (const [category, q] of topCategories(a.category_distribution, 5)) {
      dist.append(el('div', { class: 'dist-row' }, el('span', {}, category),
        el('span', { class: 'dist-bar' }, el('span', { style: { width: `${(q * 100).toFixed(1)}%` } })),
        el('span', { class: 'mono' }, pct(q))));
    }
    this.header.replaceChildren(dl, dist);
  }

  showHistory(answer, from, to) {
    if (!answer.ok) {
      this.plot.replaceChildren();
      setText(this.plotNote, answer.status === 0 ? 'history unavailable: daemon unreachable' : `history unavailable: ${answer.message}`);
      return;
    }
    const samples = (answer.body && answer.body.samples) || [];
    this.onHistory(this.id, samples);
    setText(this.plotNote, samples.length ? `${samples.length} samples, ${clock(from)} to ${clock(to)}` : 'no position samples in the last 60 s');
    let lo = Infinity;
    let hi = -Infinity;
    for (const s of samples) for (const [k] of AXES) { lo = Math.min(lo, s[k]); hi = Math.max(hi, s[k]); }
    if (!(hi > lo)) { lo = (Number.isFinite(lo) ? lo : 0) - 0.5; hi = lo + 1; }
    const margin = (hi - lo) * 0.08;
    lo -= margin;
    hi += margin;
    const x = (t) => PAD.left + ((t - from) / (to - from)) * (PLOT_W - PAD.left - PAD.right);
    const y = (v) => PAD.top + (1 - (v - lo) / (hi - lo)) * (PLOT_H - PAD.top - PAD.bottom);
    const parts = [];
    // Value grid: five levels with labels; time ticks every 10 s (seconds before the end).
    for (let i = 0; i <= 4; i++) {
      const v = lo + ((hi - lo) * i) / 4;
      parts.push(svg('line', { class: 'plot-grid', x1: PAD.left, x2: PLOT_W - PAD.right, y1: y(v), y2: y(v) }),
        svg('text', { class: 'plot-label', x: 2, y: y(v) + 3 }, v.toFixed(2)));
    }
    for (let s = 0; s <= PLOT_WINDOW_S; s += 10) {
      const t = to - s;
      parts.push(svg('line', { class: 'plot-grid', x1: x(t), x2: x(t), y1: PAD.top, y2: PLOT_H - PAD.bottom }),
        svg('text', { class: 'plot-label', x: x(t) - 8, y: PLOT_H - 6 }, s ? `-${s}s` : 'now'));
    }
    for (const [k, colour] of AXES) {
      // A gap over 0.5 s (the anchor was lost) breaks the line.
      let points = [];
      const flush = () => {
        if (points.length) parts.push(svg('polyline', { class: 'plot-line', 'data-axis': k, stroke: colour, points: points.join(' ') }));
        points = [];
      };
      let prev = null;
      for (const s of samples) {
        if (prev != null && s.t - prev > 0.5) flush();
        points.push(`${x(s.t).toFixed(1)},${y(s[k]).toFixed(1)}`);
        prev = s.t;
      }
      flush();
    }
    this.plot.replaceChildren(...parts);
  }

  showEvents(answer, merges, at) {
    if (!answer.ok) {
      this.events.replaceChildren(el('p', { class: 'error' }, `events unavailable: ${answer.message}`));
      return;
    }
    const own = (answer.body && answer.body.events) || [];
    const into = merges && merges.ok ? (merges.body.events || []).filter((e) => e.details && e.details.into === this.id) : [];
    const all = [...own, ...into.filter((e) => !own.some((o) => o.event_id === e.event_id))]
      .filter((e) => e.t <= at + 0.001)
      .sort((a, b) => b.t - a.t);
    const list = el('ol', { class: 'event-list' });
    for (const e of all.slice(0, 60)) {
      list.append(el('li', { 'data-kind': e.kind },
        el('span', { class: 'mono sub' }, clock(e.t)), ' ', el('b', {}, e.kind), ' ',
        el('span', {}, eventSummary(e, this.id))));
    }
    if (!all.length) list.append(el('li', { class: 'sub' }, 'no events'));
    if (all.length > 60) list.append(el('li', { class: 'sub' }, `… and ${all.length - 60} older`));
    this.events.replaceChildren(list);
    const evidence = all.filter((e) => e.kind === 'relabel' || e.kind === 'merge');
    const key = evidence.map((e) => e.event_id).join(',');
    if (key !== this.evidenceKey) {  // redraw (and ask ConceptNet) only for new events
      this.evidenceKey = key;
      this.showEvidence(evidence);
    }
  }

  // The ConceptNet evidence behind each relabel and merge (paper 4.4): the
  // feedback's reading (action, partner, score) and the affordance edges of
  // the chosen category for that action.
  async showEvidence(events) {
    const generation = this.generation;
    if (!events.length) {
      this.evidenceBox.replaceChildren(el('p', { class: 'sub' }, 'no relabel or merge for this anchor'));
      return;
    }
    const cards = events.map((e) => {
      const d = e.details || {};
      const concept = e.kind === 'relabel' ? d.to : null;
      const card = el('div', { class: 'evidence', 'data-event-id': e.event_id, 'data-kind': e.kind },
        el('div', {}, el('b', {}, e.kind === 'merge' ? `merge ${e.anchor_id} → ${d.into}` : `relabel ${d.from} → ${d.to}`),
          ' ', el('span', { class: 'sub' }, clock(e.t))),
        el('div', {}, 'while ', el('b', { style: { color: actionColour(d.action) } }, d.action || '?'),
          ' with ', el('b', {}, d.partner || '?'), ', score ', el('span', { class: 'mono' }, d.score || '?')));
      return { e, card, concept };
    });
    this.evidenceBox.replaceChildren(...cards.map((c) => c.card));
    const category = this.root.querySelector('.facts dd');  // the anchor's category, shown above
    for (const { e, card, concept } of cards) {
      const d = e.details || {};
      const c = concept || (category && category.textContent) || '';
      if (!c || !d.action) continue;
      // One failure (an empty offline base, upstream down) stops the asking:
      // each failed request is a line in the browser console.
      const why = this.conceptnetError || (this.conceptnetUnavailable && this.conceptnetUnavailable());
      if (why) {
        const again = el('button', { type: 'button', class: 'link' }, 'ask again');
        again.addEventListener('click', () => {
          this.conceptnetError = null;
          this.evidence.clear();
          this.showEvidence(events);
        });
        card.append(el('p', { class: 'sub' }, `no ConceptNet edges: ${why} `, again));
        continue;
      }
      const answer = await this.affordance(c, d.action);
      if (generation !== this.generation) return;
      if (!answer.ok) this.conceptnetError = answer.message;
      card.append(affordanceView(c, d.action, answer));
    }
  }

  affordance(concept, action) {
    const key = `${concept}|${action}`;
    if (!this.evidence.has(key)) {
      this.evidence.set(key, get(`api/v1/affordances${query({ concept, action })}`));
    }
    return this.evidence.get(key);
  }
}

function eventSummary(e, selected) {
  const d = e.details || {};
  switch (e.kind) {
    case 'action': return `${d.phase || ''} ${d.action || ''} ${d.probability ? pct(d.probability) : ''} as ${d.role || '?'} with ${d.with || '?'}`;
    case 'merge': return e.anchor_id === selected ? `into ${d.into}` : `${e.anchor_id} merged in (${d.action}, score ${d.score})`;
    case 'relabel': return `${d.from} → ${d.to} (${d.action}, score ${d.score})`;
    default: return Object.entries(d).map(([k, v]) => `${k} ${v}`).join(', ');
  }
}

function affordanceView(concept, action, answer) {
  if (!answer.ok) {
    return el('p', { class: 'error' }, `affordance of ${concept} for ${action}: ${answer.message}`);
  }
  const a = answer.body;
  const edges = el('ul', { class: 'edges' });
  for (const edge of (a.edges || []).slice(0, 8)) {
    const text = edge.surfaceText
      ? edge.surfaceText.replace(/\[\[|\]\]/g, '')
      : `${edge.start && edge.start.label} ${edge.rel && edge.rel.label} ${edge.end && edge.end.label}`;
    edges.append(el('li', {}, text, ' ', el('span', { class: 'mono sub' }, `w ${Number(edge.weight).toFixed(2)}`)));
  }
  if (!(a.edges || []).length) edges.append(el('li', { class: 'sub' }, 'no edges'));
  return el('div', { class: 'affordance' },
    el('div', {}, `${a.concept} ${a.affords ? 'affords' : 'does not afford'} ${a.action}: score `,
      el('span', { class: 'mono' }, Number(a.score).toFixed(2)), ` (${a.source}`,
      a.via && a.via.length ? `, via ${a.via.join(', ')})` : ')'),
    edges);
}
