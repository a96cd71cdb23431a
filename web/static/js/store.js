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
  canOperate: null,  // operator or admin: true / false (a viewer) / null (unknown)
  progress: null,    // {experiment, point, points, elapsed_s, duration_s, remaining_s} (timing messages)
  lastUpdate: 0,     // Date.now() of the last stream message or successful GET /health
  healthOk: true,    // whether the last GET /health answered
};

/** Whether the supervisor and queue shown are current: the stream is open, or the last health
 *  poll answered within 7 s. Otherwise they are unknown (daemon stopped, network down). */
export function isFresh(now = Date.now()) {
  if (state.wsStatus === 'open') return true;
  return state.healthOk && now - state.lastUpdate < 7000;
}

/** "12 s", "3 min 5 s", "never": the age of the last update. */
export function sinceLastUpdate(now = Date.now()) {
  if (!state.lastUpdate) return 'never';
  const s = Math.max(0, Math.round((now - state.lastUpdate) / 1000));
  return s < 120 ? `${s} s` : `${Math.floor(s / 60)} min ${s % 60} s`;
}

bus.on('supervisor', (s) => { state.supervisor = stripType(s); });
// A stream message carries the queue's summary (no order): it updates what it has.
bus.on('queue', (q) => { if (q?.queue) state.queue = { ...state.queue, ...q.queue }; });
bus.on('timing', (t) => {
  state.timing = stripType(t);
  if (t?.progress && typeof t.progress === 'object') state.progress = { experiment: t.experiment, ...t.progress };
});
bus.on('health', (hl) => {
  state.health = hl;
  state.lastUpdate = Date.now();
  state.healthOk = true;
  state.auth = hl.auth !== false;
  if (hl.supervisor) state.supervisor = hl.supervisor;
  if (hl.queue) state.queue = hl.queue;
});
bus.on('ws-status', (s) => { state.wsStatus = s; });
for (const type of ['supervisor', 'queue', 'telemetry', 'timing']) bus.on(type, () => { state.lastUpdate = Date.now(); });
bus.on('queue', (q) => {
  if (q?.event === 'finished' && state.progress?.experiment === q.id) state.progress = null;
  // The runner's started and finished events carry no summary, only which experiment: without
  // this the top bar said "idle" for up to one health poll (5 s) into a run.
  if (!state.queue) return;
  if (q?.event === 'started') state.queue = { ...state.queue, running: q.id };
  if (q?.event === 'finished' && state.queue.running === q.id) state.queue = { ...state.queue, running: null };
});

function stripType(m) {
  if (!m || typeof m !== 'object') return m;
  const { type, ...rest } = m;
  return rest;
}
