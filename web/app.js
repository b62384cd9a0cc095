// anchord dashboard: wires the stream and the REST API to the views.
//
//   header      #conn (stream state), #camera-state (source state and frame age),
//               frame rate, source, counts          <- stream `stats`, GET /api/v1/health
//   camera      camera.js                           <- stream `camera`
//   map         map.js                              <- anchor.* positions, stats.table
//   anchors     the list below (#anchors)           <- snapshot + anchor.*, or /anchors?at= in past mode
//   actions     timeline.js                         <- action.predicted, GET /api/v1/actions
//   detail      detail.js                           <- /anchors/{id}, /history, /events, /affordances
//   time bar    #time-slider, #time-live            -> GET /api/v1/anchors?at=T, /history per anchor
//   sentence    #sentence-form                      -> POST /api/v1/sentences
//
// "Now" is always the daemon's clock: the latest stream `t`, never the browser's.

import { el, setText, anchorColour, pct, duration, clock, topCategories } from './util.js';
import { get, post, query, token, setToken } from './api.js';
import { Stream } from './stream.js';
import { CameraView } from './camera.js';
import { MapView } from './map.js';
import { Timeline } from './timeline.js';
import { Detail } from './detail.js';

const TRAIL_S = 10;             // map trails: the last 10 s of positions
const FRAME_STALE_S = 2;        // no frame for longer: the camera is down
const RENDER_INTERVAL_MS = 100; // at most 10 renders a second, whatever the message rate
const HEALTH_INTERVAL_MS = 3000;
const ACTIONS_INTERVAL_MS = 2000;
const DETAIL_INTERVAL_MS = 2000;

const $ = (id) => document.getElementById(id);

// ---- State --------------------------------------------------------------
const state = {
  conn: 'connecting',
  connMessage: 'connecting…',
  now: null,          // the daemon's time: the latest frame message's t (reset by each snapshot)
  wallNow: null,      // the daemon's wall clock: the latest stats t
  start: null,        // the slider's start on the frame clock: the first frame t seen, or the oldest anchor's created
  uptime: null,       // health.uptime_s: the start is now - uptime before any frame stamp is known
  anchors: new Map(), // anchor_id -> the REST anchor, live
  lastEvent: new Map(), // anchor_id -> {type, t}: the last event other than tracked
  trails: new Map(),  // anchor_id -> [{t, x, y, z}], live, the last TRAIL_S
  historyTrails: new Map(), // anchor_id -> samples from the history API (selected anchor)
  stats: null,        // the last stats message
  health: null,       // the last GET /api/v1/health body
  framesSeenAt: 0,    // performance.now() when frames_received last grew (older daemons)
  framesReceived: -1,
  mode: 'live',       // live | past
  pastT: null,
  past: null,         // {t, anchors: Map, trails: Map} in past mode
  selected: null,
};

// ---- Views --------------------------------------------------------------
const camera = new CameraView({ onSelect: select });
const map = new MapView({ onSelect: select });
const timeline = new Timeline({ onSelect: select });
const detail = new Detail({
  // Whether asking /api/v1/affordances can answer: null (ask), or why not.
  conceptnetUnavailable: () => {
    const h = state.health;
    if (h && !h.conceptnet) return 'the daemon keeps no database, so it has no ConceptNet service';
    if (h && h.conceptnet && h.conceptnet.offline && state.affordsKnown === false) {
      return 'the offline ConceptNet base is empty (import it with anchord conceptnet import)';
    }
    return null;
  },
  onHistory: (id, samples) => {
    state.historyTrails = new Map([[id, samples.slice(-TRAIL_S * 40)]]);
  },
});
const anchorRows = new Map(); // anchor_id -> row nodes

// ---- Stream -------------------------------------------------------------
const stream = new Stream({
  onState: (s, message) => {
    state.conn = s;
    state.connMessage = message;
    renderHeader();
  },
  onMessage: handleMessage,
});

function handleMessage(m) {
  const t = Number(m.t);
  // Frame messages carry the frame's stamp (the clock the history and the
  // sentence windows use); `stats` carries the daemon's wall clock, which runs
  // ahead when frames come slower than their stamps (the sim under load).
  // t <= 0: no frame yet (a snapshot before the first frame has t 0).
  if (Number.isFinite(t) && t > 0) {
    if (m.type === 'stats') state.wallNow = t;
    else if (m.type === 'snapshot') {
      // A new connection: its daemon may be another one (restarted, with
      // lower stamps): now is its t, and older trails and events go.
      if (state.now != null && t < state.now) {
        state.trails.clear();
        state.lastEvent.clear();
        state.start = null;
      }
      state.now = t;
    } else if (state.now == null || t > state.now) state.now = t;
    if (m.type !== 'stats' && (state.start == null || t < state.start)) state.start = t;
  }
  switch (m.type) {
    case 'snapshot':
      state.anchors = new Map();
      for (const a of m.anchors || []) {
        state.anchors.set(a.anchor_id, a);
        // Anchors created before the page opened: the slider reaches back to the oldest (same clock).
        if (state.now != null && Number.isFinite(a.created) && a.created > 0 && a.created <= state.now
            && (state.start == null || a.created < state.start)) state.start = a.created;
      }
      // Per-anchor state of anchors gone while the page was not connected.
      for (const map of [state.trails, state.lastEvent, state.historyTrails]) {
        for (const id of [...map.keys()]) if (!state.anchors.has(id)) map.delete(id);
      }
      for (const a of m.actions || []) timeline.update(a, t);
      for (const a of state.anchors.values()) addTrailPoint(a);
      pollActions();
      pollHealth();
      break;
    case 'stats':
      state.stats = m;
      state.statsAt = performance.now();
      if (m.frames_received !== state.framesReceived) {
        state.framesReceived = m.frames_received;
        state.framesSeenAt = performance.now();
      }
      renderHeader();
      break;
    case 'camera':
      camera.show(m);
      camera.stopPolling();
      break;
    case 'action.predicted':
      timeline.update(m.action, t);
      break;
    case 'error':
      // A refused subscribe (an older daemon without `camera`): stream.js
      // subscribes again without it; show the still image instead.
      if (!stream.supports('camera')) camera.startPolling();
      break;
    default:
      if (m.type.startsWith('anchor.')) anchorMessage(m, t);
  }
  scheduleRender();
}

function anchorMessage(m, t) {
  const id = m.anchor_id;
  const a = m.anchor;
  if (!id) return;
  if (m.type === 'anchor.deleted' || m.type === 'anchor.merged' || (a && a.state === 'deleted')) {
    state.anchors.delete(id);
    state.trails.delete(id);
    state.lastEvent.delete(id);
    if (state.selected === id && m.type === 'anchor.merged' && m.details && m.details.into) select(m.details.into);
    return;
  }
  if (a) state.anchors.set(id, a);
  if (m.type !== 'anchor.tracked') state.lastEvent.set(id, { type: m.type.slice('anchor.'.length), t });
  if (a) addTrailPoint(a);
}

function addTrailPoint(a) {
  const p = a.position;
  if (!p || !Number.isFinite(p.t)) return;
  let trail = state.trails.get(a.anchor_id);
  if (!trail) state.trails.set(a.anchor_id, (trail = []));
  if (trail.length && trail[trail.length - 1].t >= p.t) return;
  trail.push({ t: p.t, x: p.x, y: p.y, z: p.z });
  const from = p.t - TRAIL_S;
  let drop = 0;
  while (drop < trail.length && trail[drop].t < from) drop++;
  if (drop) trail.splice(0, drop);
}

// ---- Polling (guarded; failures show in the page only) -------------------
// Only while the stream is live: with the daemon down every fetch would fail
// (and the browser logs each failed request); the stream's retries suffice.
let healthTimer = null;
async function pollHealth() {
  clearTimeout(healthTimer);
  healthTimer = null;
  const answer = state.conn === 'live' ? await get('api/v1/health', 2500) : null;
  if (answer && answer.ok && answer.body) {
    state.health = answer.body;
    const h = answer.body;
    // The fallback start (renderSlider) when no frame stamp is known yet.
    state.uptime = Number.isFinite(h.uptime_s) ? h.uptime_s : null;
    renderHeader();
  }
  if (!healthTimer) healthTimer = setTimeout(pollHealth, HEALTH_INTERVAL_MS);
}

async function pollActions() {
  if (state.conn !== 'live') return;
  const answer = await get('api/v1/actions', 2500);
  if (answer.ok && answer.body && state.now != null) {
    timeline.reconcile(answer.body.live || [], answer.body.finished || [], state.now);
    state.actionModel = answer.body.model;
    // `affords` is null without an offline ConceptNet base: then the detail
    // panel does not ask /affordances (it would be a 503 for every concept).
    const live = answer.body.live || [];
    if (live.length) state.affordsKnown = live.some((a) => a.affords && (a.affords.mover != null || a.affords.partner != null));
    scheduleRender();
  }
}
setInterval(pollActions, ACTIONS_INTERVAL_MS);

// ---- Selection ----------------------------------------------------------
function select(id) {
  if (id === state.selected && id != null) return;
  state.selected = id || null;
  state.historyTrails = new Map();
  camera.select(state.selected);
  detail.select(state.selected, viewTime());
  scheduleRender();
}
$('detail').addEventListener('deselect', () => select(null));

setInterval(() => {
  if (state.selected && state.mode === 'live' && state.conn === 'live' && state.now != null) detail.refresh(state.now, true, { poll: true });
}, DETAIL_INTERVAL_MS);

// ---- Time slider (past mode) ----------------------------------------------
const slider = $('time-slider');
let pastTimer = null;
let pastGeneration = 0;

function viewTime() {
  return state.mode === 'past' ? state.pastT : state.now ?? 0;
}

function onSlide() {
  const max = Number(slider.max);
  const value = Number(slider.value);
  if (state.now == null || value >= max - 0.25) {  // the right end is live
    if (state.mode !== 'live') goLive();
    return;
  }
  state.mode = 'past';
  state.pastT = value;
  document.body.dataset.mode = 'past';
  $('time-live').disabled = false;
  renderTimeLabel();
  clearTimeout(pastTimer);
  pastTimer = setTimeout(loadPast, 200);  // one request per pause of the slider
}
slider.addEventListener('input', onSlide);
slider.addEventListener('change', onSlide);

function goLive() {
  state.mode = 'live';
  state.pastT = null;
  state.past = null;
  pastGeneration++;
  document.body.dataset.mode = 'live';
  $('time-live').disabled = true;
  if (state.now != null) slider.value = slider.max;
  if (state.selected) detail.refresh(state.now ?? 0, true);
  scheduleRender();
}
$('time-live').addEventListener('click', goLive);

// The anchor space at pastT (GET /api/v1/anchors?at=T) and each anchor's
// trail over the TRAIL_S before it (GET /api/v1/anchors/{id}/history).
async function loadPast() {
  const t = state.pastT;
  const generation = ++pastGeneration;
  setText($('anchors-info'), `loading ${clock(t)}…`);
  const answer = await get(`api/v1/anchors${query({ at: t.toFixed(3) })}`);
  if (generation !== pastGeneration || state.mode !== 'past') return;
  if (!answer.ok) {
    state.past = { t, anchors: new Map(), trails: new Map(), error: answer.message };
    scheduleRender();
    return;
  }
  const anchors = new Map();
  for (const a of answer.body.anchors || []) anchors.set(a.anchor_id, a);
  state.past = { t, anchors, trails: new Map() };
  if (state.selected) detail.refresh(t, true);
  scheduleRender();
  // Trails: only for the anchors seen in the TRAIL_S before t.
  const recent = [...anchors.values()].filter((a) => a.position && a.position.t >= t - TRAIL_S);
  await Promise.all(recent.map(async (a) => {
    const h = await get(`api/v1/anchors/${encodeURIComponent(a.anchor_id)}/history${query({ from: (t - TRAIL_S).toFixed(3), to: t.toFixed(3), limit: 400 })}`);
    if (generation === pastGeneration && h.ok && h.body) state.past.trails.set(a.anchor_id, h.body.samples || []);
  }));
  if (generation === pastGeneration) scheduleRender();
}

function renderTimeLabel() {
  const label = $('time-label');
  if (state.mode === 'past') setText(label, `${duration(state.now - state.pastT)} ago · ${clock(state.pastT)}`);
  else setText(label, state.now != null ? `live · ${clock(state.now)}` : 'live');
}

function renderSlider() {
  if (state.now == null) return;
  const start = Math.min(state.start ?? state.now - (state.uptime ?? 0), state.now - 1);
  slider.min = start.toFixed(1);
  slider.max = state.now.toFixed(1);
  if (state.mode === 'live') slider.value = slider.max;
  renderTimeLabel();
}

// ---- Sentence form ------------------------------------------------------
$('sentence-form').addEventListener('submit', async (event) => {
  event.preventDefault();
  const result = $('sentence-result');
  const text = $('sentence-text').value.trim();
  const fromAgo = Number($('sentence-from').value);
  const toAgo = Number($('sentence-to').value);
  const showError = (message, field, words, status) => {
    result.dataset.state = 'error';
    result.replaceChildren(el('b', {}, 'refused: '), message);
    if (status === 401 || status === 403) {
      // The daemon was started with --token: writes need it (reads do not).
      result.append(el('span', { class: 'token-hint' }, ' — this daemon needs a token: put it in the token field'));
      tokenInput.classList.add('needs-token');
    }
    if (field) result.append(el('span', { class: 'field' }, ` (field: ${field})`));
    if (words) result.append(el('span', { class: 'field' }, ` words: ${Array.isArray(words) ? words.join(', ') : words}`));
  };
  if (state.now == null) {
    showError('no time from the daemon yet (the stream is not connected)');
    return;
  }
  if ($('sentence-from').value === '' || !Number.isFinite(fromAgo)) return showError('"from" must be a number of seconds ago', 'from');
  if ($('sentence-to').value === '' || !Number.isFinite(toAgo)) return showError('"to" must be a number of seconds ago', 'to');
  // Seconds ago -> epoch seconds on the daemon's clock.
  const from = Number((state.now - fromAgo).toFixed(3));
  const to = Number((state.now - toAgo).toFixed(3));
  const button = $('sentence-submit');
  button.disabled = true;
  result.dataset.state = 'pending';
  result.replaceChildren('sending…');
  const answer = await post('api/v1/sentences', { text, from, to });
  button.disabled = false;
  if (!answer.ok || !answer.body) {
    showError(answer.message || 'refused', answer.field, answer.words, answer.status);
    return;
  }
  tokenInput.classList.remove('needs-token');
  const e = answer.body;
  const bindings = el('ul', { class: 'bindings' });
  for (const b of e.anchors || []) {
    bindings.append(el('li', { 'data-anchor-id': b.anchor_id },
      `${b.phrase} → `, el('b', { style: { color: anchorColour(b.anchor_id) } }, b.anchor_id),
      ` (${b.role}${b.trajectory_slot ? `, ${b.trajectory_slot}` : ''})`));
  }
  result.dataset.state = 'ok';
  result.dataset.episodeId = e.episode_id;
  result.replaceChildren(el('b', {}, `episode ${e.episode_id}`), `: ${e.action}, ${clock(e.from)}–${clock(e.to)} `, bindings);
});

// ---- Token --------------------------------------------------------------
const tokenInput = $('token');
tokenInput.value = token();
tokenInput.addEventListener('change', () => {
  setToken(tokenInput.value.trim());
  tokenInput.classList.remove('needs-token');
});

// ---- Rendering ----------------------------------------------------------
let renderPending = false;
let lastRender = 0;
function scheduleRender() {
  if (renderPending) return;
  renderPending = true;
  const wait = Math.max(0, RENDER_INTERVAL_MS - (performance.now() - lastRender));
  setTimeout(() => requestAnimationFrame(render), wait);
}

function render() {
  renderPending = false;
  lastRender = performance.now();
  renderSlider();
  const past = state.mode === 'past' ? state.past : null;
  const anchors = past ? past.anchors : state.anchors;
  const at = viewTime();
  const trails = new Map(past ? past.trails : state.trails);
  if (!past) for (const [id, samples] of state.historyTrails) {
    // The selected anchor's trail from the history API, joined to the live one.
    const live = trails.get(id) || [];
    const first = live.length ? live[0].t : Infinity;
    trails.set(id, [...samples.filter((s) => s.t < first && s.t >= at - TRAIL_S), ...live]);
  }
  const list = [...anchors.values()];
  map.render(list, trails, state.stats ? state.stats.table : null, state.selected);
  renderAnchors(list, at, past);
  timeline.render(state.now ?? 0, state.selected);
}

// The anchor list: one row per anchor (data-anchor-id, data-state), active first.
function renderAnchors(list, at, past) {
  const root = $('anchors');
  const visible = list.filter((a) => a.state !== 'deleted')
    // Active ones by id, then the lost ones, most recently seen first.
    .sort((a, b) => (a.state === 'lost') - (b.state === 'lost')
      || (a.state === 'lost' ? b.last_seen - a.last_seen : 0)
      || a.anchor_id.localeCompare(b.anchor_id, undefined, { numeric: true }));
  const active = visible.filter((a) => a.state === 'active').length;
  let info = `${active} active, ${visible.length - active} lost`;
  if (past) info = past.error ? `at ${clock(past.t)}: ${past.error}` : `at ${clock(past.t)}: ${info}`;
  setText($('anchors-info'), info);
  const seen = new Set();
  visible.forEach((a, index) => {
    seen.add(a.anchor_id);
    const row = anchorRow(a.anchor_id);
    if (root.children[index] !== row.node) root.insertBefore(row.node, root.children[index] || null);
    row.node.dataset.state = a.state === 'lost' ? 'lost' : 'active';
    row.node.classList.toggle('selected', a.anchor_id === state.selected);
    setText(row.state, a.state);
    setText(row.category, a.category);
    setText(row.dist, topCategories(a.category_distribution, 3).map(([c, p]) => `${c} ${pct(p)}`).join(' · ') || '–');
    setText(row.age, `age ${duration(at - a.created)}`);
    const last = past ? null : state.lastEvent.get(a.anchor_id);
    const seenAgo = `seen ${duration(at - a.last_seen)} ago`;
    setText(row.event, last ? `${last.type} ${duration(at - last.t)} ago · ${seenAgo}` : seenAgo);
  });
  for (const [id, row] of anchorRows) {
    if (!seen.has(id)) {
      row.node.remove();
      anchorRows.delete(id);
    }
  }
  if (!visible.length && !root.querySelector('.empty')) root.append(el('p', { class: 'empty' }, past ? 'no anchor at that time' : 'no anchors yet'));
  if (visible.length) root.querySelectorAll('.empty').forEach((n) => n.remove());
}

function anchorRow(id) {
  let row = anchorRows.get(id);
  if (row) return row;
  const state_ = el('span', { class: 'state' });
  const category = el('b', { class: 'category' });
  const dist = el('span', { class: 'dist-text' });
  const age = el('span');
  const event = el('span');
  // Line 1: colour, id, state, category, distribution; line 2: age and last event.
  const node = el('div', { class: 'anchor-row', 'data-anchor-id': id, role: 'button', tabindex: '0' },
    el('span', { class: 'swatch', style: { background: anchorColour(id) } }),
    el('span', { class: 'anchor-id mono' }, id), state_, category, dist,
    el('span', { class: 'meta' }, age, ' · ', event));
  node.addEventListener('click', () => select(id));
  node.addEventListener('keydown', (e) => {
    if (e.key === 'Enter' || e.key === ' ') {
      e.preventDefault();
      select(id);
    }
  });
  row = { node, state: state_, category, dist, age, event };
  anchorRows.set(id, row);
  return row;
}

// The header: connection, camera state, frame rate, source, counts.
function renderHeader() {
  const conn = $('conn');
  conn.dataset.state = state.conn;
  document.body.dataset.conn = state.conn;  // style.css greys the last known values while down
  setText(conn, state.conn === 'live' ? 'live' : state.conn === 'down' ? state.connMessage : 'connecting…');
  const s = state.stats;
  const h = state.health;
  setText($('stat-rate'), s ? Number(s.frame_rate).toFixed(1) : h ? Number(h.frame_rate).toFixed(1) : '–');
  setText($('stat-anchors'), s ? s.anchors : h ? h.anchors : '–');
  setText($('stat-actions'), s ? s.live_actions : h && h.live_actions != null ? h.live_actions : '–');
  setText($('stat-source'), h ? h.source : '–');
  setText($('stat-model'), (state.actionModel && state.actionModel.state) || (h && h.action_model) || '–');
  renderCameraState();
}

// #camera-state: down when the stream is down, the source ended or failed, or
// no frame arrived for FRAME_STALE_S (stats.last_frame_age_s; on an older
// daemon, the time since stats.frames_received last grew).
function renderCameraState() {
  const s = state.stats;
  const h = state.health;
  let down = true;
  let message;
  const sourceState = (s && s.source_state) || (h && h.source_state);
  const sourceError = (s && s.source_error) || (h && h.source_error);
  let age = null;
  if (s && 'last_frame_age_s' in s) {
    // The age when the stats were sent, plus the time since they arrived.
    age = s.last_frame_age_s == null ? null : s.last_frame_age_s + (performance.now() - state.statsAt) / 1000;
  }
  else if (state.framesSeenAt) age = (performance.now() - state.framesSeenAt) / 1000 - 1;  // stats are 1 s apart
  if (state.conn !== 'live') message = 'camera unknown: daemon unreachable';
  else if (sourceState === 'failed') message = `camera down: source failed${sourceError ? `: ${sourceError}` : ''}`;
  else if (sourceState === 'ended') message = 'camera down: the source ended';
  else if (age == null) message = sourceState === 'starting' ? 'camera starting: no frame yet' : 'camera: no frame yet';
  else if (age > FRAME_STALE_S) message = `camera down: no frame for ${duration(age)}`;
  else {
    down = false;
    message = `camera ok${s ? ` · ${Number(s.frame_rate).toFixed(0)} fps` : ''}`;
  }
  const node = $('camera-state');
  node.dataset.state = down ? 'down' : 'ok';
  setText(node, message);
  camera.setDown(down, message);
}
setInterval(renderCameraState, 1000);

// ---- Hidden tab ---------------------------------------------------------
// No camera images (about 40 KB each, 10 a second) while nobody sees them.
function onVisibility() {
  if (document.visibilityState === 'hidden') stream.pause('camera');
  else stream.resume('camera');
}
document.addEventListener('visibilitychange', onVisibility);

// ---- Start --------------------------------------------------------------
if (document.visibilityState === 'hidden') stream.pause('camera');
stream.connect();
pollHealth();
render();
