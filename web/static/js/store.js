// Shared state and a small event bus. Events: "supervisor", "queue", "telemetry", "timing"
// (WebSocket messages, by their type), "health", "ws-status", "auth-required", "role".

class Bus extends EventTarget {
  emit(type, detail) { this.dispatchEvent(new CustomEvent(type, { detail })); }
  /** Subscribes; returns the unsubscribe function (pages call it on unmount). */
  on(type, fn) {
    const listener = (ev) => fn(ev.detail);
    this.addEventListener(type, listener);
    return () => this.removeEventListener(type, listener);
  }
}

export const bus = new Bus();

/** Latest known values, for pages that mount after an event went by. */
export const state = {
  health: null,      // GET /health
  supervisor: null,  // Supervisor
  queue: null,       // Queue
  timing: null,      // Timing (from the stream)
  wsStatus: 'closed',
  auth: true,        // health.auth
  isAdmin: null,     // true / false / null (unknown)
};

bus.on('supervisor', (s) => { state.supervisor = stripType(s); });
// A stream message carries the queue's summary (no order): it updates what it has.
bus.on('queue', (q) => { if (q?.queue) state.queue = { ...state.queue, ...q.queue }; });
bus.on('timing', (t) => { state.timing = stripType(t); });
bus.on('health', (hl) => {
  state.health = hl;
  state.auth = hl.auth !== false;
  if (hl.supervisor) state.supervisor = hl.supervisor;
  if (hl.queue) state.queue = hl.queue;
});
bus.on('ws-status', (s) => { state.wsStatus = s; });

function stripType(m) {
  if (!m || typeof m !== 'object') return m;
  const { type, ...rest } = m;
  return rest;
}
