// REST access to anchord's /api/v1 (README "API"). Every call is guarded: it
// never throws and never logs; a failure comes back as a value the caller
// shows in the page (a down daemon is a normal state, not a console error).

const TOKEN_KEY = 'anchord.token';

export function token() {
  try {
    return localStorage.getItem(TOKEN_KEY) || '';
  } catch {
    return '';  // storage disabled: run without a token
  }
}

export function setToken(value) {
  try {
    if (value) localStorage.setItem(TOKEN_KEY, value);
    else localStorage.removeItem(TOKEN_KEY);
  } catch {
    // storage disabled: the token lives only in the input field
  }
}

// Returns {ok, status, body, message, field, words}:
//   ok      true for a 2xx answer
//   status  the HTTP status, or 0 when the daemon could not be reached
//   body    the parsed JSON body (null when none or not JSON)
//   message the error's `error.message`, or a description of the failure
//   field   the error's `details.field` when given; words its `details.words`
export async function request(method, path, payload, timeoutMs = 8000) {
  const headers = { Accept: 'application/json' };
  const init = { method, headers, cache: 'no-store' };
  if (payload !== undefined) {
    headers['Content-Type'] = 'application/json';
    init.body = JSON.stringify(payload);
  }
  // Writes carry the token when one is set (reads stay open on the daemon).
  const t = token();
  if (t && method !== 'GET') headers.Authorization = `Bearer ${t}`;
  const controller = new AbortController();
  const timer = setTimeout(() => controller.abort(), timeoutMs);
  init.signal = controller.signal;
  let response;
  try {
    response = await fetch(path, init);
  } catch (e) {
    clearTimeout(timer);
    const timedOut = e && e.name === 'AbortError';
    return { ok: false, status: 0, body: null, message: timedOut ? 'daemon did not answer in time' : 'daemon unreachable' };
  }
  let body = null;
  try {
    const text = await response.text();
    body = text ? JSON.parse(text) : null;
  } catch {
    body = null;  // not JSON (a proxy's error page, a cut connection)
  }
  clearTimeout(timer);
  const error = body && body.error;
  return {
    ok: response.ok,
    status: response.status,
    body,
    message: error ? String(error.message || error.status || response.status) : response.ok ? '' : `HTTP ${response.status}`,
    field: error && error.details ? error.details.field : undefined,
    words: error && error.details ? error.details.words : undefined,
  };
}

export const get = (path, timeoutMs) => request('GET', path, undefined, timeoutMs);
export const post = (path, payload) => request('POST', path, payload);

// Query string from an object, skipping null/undefined members.
export function query(params) {
  const q = new URLSearchParams();
  for (const [k, v] of Object.entries(params)) if (v != null) q.set(k, String(v));
  const s = q.toString();
  return s ? `?${s}` : '';
}
