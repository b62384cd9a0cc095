// Small helpers shared by the dashboard's modules: DOM building (text only
// through textContent, never innerHTML), colours and formatting.

const SVG_NS = 'http://www.w3.org/2000/svg';

// Creates an HTML element. `attrs` are set as attributes (class, data-*, ...),
// but `style`, an object of CSSOM properties ({color: 'red'}), is set through
// node.style: the page's Content-Security-Policy (style-src 'self', no
// 'unsafe-inline') blocks style attributes, not CSSOM writes. Children are
// nodes or strings (strings become text nodes, so they are escaped).
export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  setAttrs(node, attrs);
  for (const child of children) if (child != null) node.append(child);
  return node;
}

// The same for SVG elements.
export function svg(tag, attrs = {}, ...children) {
  const node = document.createElementNS(SVG_NS, tag);
  setAttrs(node, attrs);
  for (const child of children) if (child != null) node.append(child);
  return node;
}

export function setAttrs(node, attrs) {
  for (const [key, value] of Object.entries(attrs)) {
    if (key === 'style') {
      if (value == null) continue;
      if (typeof value !== 'object') throw new TypeError('style: give an object of properties (the CSP blocks style attributes)');
      for (const [prop, v] of Object.entries(value)) node.style[prop] = v;
    } else if (value == null || value === false) node.removeAttribute(key);
    else node.setAttribute(key, value === true ? '' : String(value));
  }
}

// Sets a node's text only when it changed (cheap to call on every render).
export function setText(node, text) {
  const s = String(text);
  if (node.textContent !== s) node.textContent = s;
}

// A stable colour per anchor id: FNV-1a hash of the id to a hue; saturation
// and lightness fixed so every colour reads on the light background.
export function anchorColour(id) {
  let h = 0x811c9dc5;
  for (let i = 0; i < id.length; i++) {
    h ^= id.charCodeAt(i);
    h = Math.imul(h, 0x01000193) >>> 0;
  }
  return `hsl(${h % 360} 70% 38%)`;
}

// Colours for the five action classes (and a grey for anything else).
const ACTION_COLOURS = {
  stir: '#1f77b4', pour: '#d62728', put: '#2ca02c', slice: '#9467bd', grate: '#ff7f0e',
};
export function actionColour(action) {
  return ACTION_COLOURS[action] || '#7f7f7f';
}

export function pct(p) {
  return `${Math.round((Number(p) || 0) * 100)}%`;
}

// "4.2 s", "3 min 10 s", "2 h 5 min" for a duration in seconds.
export function duration(s) {
  if (!Number.isFinite(s)) return '–';
  if (s < 0) s = 0;
  if (s < 60) return `${s.toFixed(s < 10 ? 1 : 0)} s`;
  if (s < 3600) return `${Math.floor(s / 60)} min ${Math.floor(s % 60)} s`;
  return `${Math.floor(s / 3600)} h ${Math.floor((s % 3600) / 60)} min`;
}

// Wall-clock time of an epoch second, as the daemon's (UTC-agnostic) local time.
export function clock(t) {
  if (!Number.isFinite(t)) return '–';
  return new Date(t * 1000).toLocaleTimeString([], { hour12: false });
}

export function clamp(x, lo, hi) {
  return Math.min(hi, Math.max(lo, x));
}

// The top `n` categories of a distribution, best first: [[category, p], ...].
export function topCategories(distribution, n = 3) {
  return Object.entries(distribution || {})
    .filter(([, p]) => p >= 0.005)  // what would show as 0%
    .sort((a, b) => b[1] - a[1])
    .slice(0, n);
}
