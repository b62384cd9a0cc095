// The live stream: WebSocket /api/v1/stream (README "The stream").
//
// Connects, subscribes to the types the dashboard shows (camera is sent only
// on request), hands every message to `onMessage`, and reconnects by itself
// with backoff (0.5 s doubling to 5 s; back to 0.5 s once a snapshot arrived).
// A socket that says nothing for 5 s (stats come once a second) is taken as
// dead and reopened, and so is one that has not opened within 5 s (a hung
// connect). Types can be paused (the camera while the tab is hidden): they are
// unsubscribed and left out of the subscribe on a reconnect until resumed.
// `onState` gets 'connecting' | 'live' | 'down' and a human-readable reason.

export const STREAM_TYPES = [
  'anchor.acquired', 'anchor.reacquired', 'anchor.tracked', 'anchor.lost',
  'anchor.deleted', 'anchor.merged', 'anchor.relabelled',
  'action.predicted', 'stats', 'camera',
];

const MIN_BACKOFF_MS = 500;
const MAX_BACKOFF_MS = 5000;
const SILENCE_MS = 5000;
const CONNECT_MS = 5000;

export class Stream {
  constructor({ onMessage, onState }) {
    this.onMessage = onMessage;
    this.onState = onState;
    this.backoff = MIN_BACKOFF_MS;
    this.socket = null;
    this.lastMessage = 0;
    this.retryTimer = null;
    this.types = STREAM_TYPES.slice();
    this.sentTypes = [];      // the types of the last subscribe (an error's /types/N indexes them)
    this.paused = new Set();  // types left out for now (pause/resume)
    this.connectStarted = 0;
    this.watchdog = setInterval(() => this.checkSilence(), 1000);
  }

  url() {
    const u = new URL('api/v1/stream', window.location.href);
    u.protocol = u.protocol === 'https:' ? 'wss:' : 'ws:';
    return u.href;
  }

  connect() {
    this.retryTimer = null;
    this.onState('connecting', 'connecting to the daemon…');
    let socket;
    try {
      socket = new WebSocket(this.url());
    } catch {
      this.scheduleRetry('cannot open the stream');
      return;
    }
    this.socket = socket;
    this.connectStarted = performance.now();
    this.lastMessage = performance.now();
    socket.onopen = () => {
      if (socket !== this.socket) return;
      this.lastMessage = performance.now();
      this.subscribe();
    };
    socket.onmessage = (event) => {
      if (socket !== this.socket) return;
      this.lastMessage = performance.now();
      let message;
      try {
        message = JSON.parse(event.data);
      } catch {
        return;  // the daemon sends only JSON text; ignore anything else
      }
      if (!message || typeof message.type !== 'string') return;
      if (message.type === 'snapshot') {
        this.backoff = MIN_BACKOFF_MS;  // a working connection: the next failure retries fast again
        this.onState('live', 'live');
      }
      if (message.type === 'error') this.onSubscribeError(message);
      this.onMessage(message);
    };
    // A refused connection fires error then close; the close does the retry.
    socket.onerror = () => {};
    socket.onclose = () => {
      if (socket !== this.socket) return;
      this.socket = null;
      this.scheduleRetry('daemon unreachable');
    };
  }

  // A daemon that does not know a type answers the subscribe with an error
  // naming it (`details.field` "/types/N"); subscribe again without it, so the
  // rest of the dashboard keeps working on an older daemon.
  onSubscribeError(message) {
    const field = message.error && message.error.details && message.error.details.field;
    const match = typeof field === 'string' && field.match(/^\/types\/(\d+)$/);
    if (!match) return;
    const refused = this.sentTypes[Number(match[1])];
    const index = this.types.indexOf(refused);
    if (index >= 0) {
      this.types.splice(index, 1);
      this.subscribe();
    }
  }

  subscribe() {
    this.sentTypes = this.types.filter((t) => !this.paused.has(t));
    this.send({ type: 'subscribe', types: this.sentTypes });
  }

  // Stops (pause) or restarts (resume) one type on the open connection; a
  // reconnect subscribes without the paused ones.
  pause(type) {
    if (this.paused.has(type)) return;
    this.paused.add(type);
    if (this.supports(type)) this.send({ type: 'unsubscribe', types: [type] });
  }

  // The whole list again, so that the subscription is what subscribe() says
  // whatever the daemon's rules for a partial list (an older daemon narrowed
  // to [type] alone; README "The stream").
  resume(type) {
    if (!this.paused.delete(type)) return;
    if (this.supports(type)) this.subscribe();
  }

  send(message) {
    if (this.socket && this.socket.readyState === WebSocket.OPEN) {
      try {
        this.socket.send(JSON.stringify(message));
      } catch {
        // closing: the close handler reconnects
      }
    }
  }

  supports(type) {
    return this.types.includes(type);
  }

  scheduleRetry(reason) {
    if (this.retryTimer) return;
    const delay = this.backoff;
    this.backoff = Math.min(MAX_BACKOFF_MS, this.backoff * 2);
    this.onState('down', `${reason}, retrying in ${(delay / 1000).toFixed(1)} s`);
    this.types = STREAM_TYPES.slice();  // the daemon may have been upgraded meanwhile
    this.retryTimer = setTimeout(() => this.connect(), delay);
  }

  checkSilence() {
    if (!this.socket) return;
    const now = performance.now();
    if (this.socket.readyState === WebSocket.CONNECTING && now - this.connectStarted > CONNECT_MS) {
      this.abandon('no connection within 5 s');
    } else if (this.socket.readyState === WebSocket.OPEN && now - this.lastMessage > SILENCE_MS) {
      this.abandon('daemon silent for 5 s');
    }
  }

  // Closes the current socket (its close handler then ignores it) and retries.
  abandon(reason) {
    const socket = this.socket;
    this.socket = null;
    try {
      socket.close();
    } catch {
      // already closing
    }
    this.scheduleRetry(reason);
  }
}
