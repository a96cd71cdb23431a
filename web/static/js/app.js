// The shell: hash router, top bar (supervisor state, stream state, E-STOP, Reset), sign-in
// guard, health polling as a fallback for the stream, and the admin probe for Reset.

import { get, post, request, showError, showNotice, token, ApiError } from './api.js';
import { bus, state, isFresh, sinceLastUpdate } from './store.js';
import { connectStream } from './ws.js';
import { h, replace } from './dom.js';

import signin from './pages/signin.js';
import rig from './pages/rig.js';
import queue from './pages/queue.js';
import results from './pages/results.js';
import run from './pages/run.js';
import analysis from './pages/analysis.js';
import compare from './pages/compare.js';
import acceptance from './pages/acceptance.js';
import acceptanceRun from './pages/acceptance_run.js';
import jointHistory from './pages/joint_history.js';

const ROUTES = [
  { re: /^\/signin$/, page: signin, nav: null },
  { re: /^\/rig$/, page: rig, nav: 'rig' },
  { re: /^\/queue$/, page: queue, nav: 'queue' },
  { re: /^\/results$/, page: results, nav: 'results' },
  { re: /^\/results\/(\d+)$/, page: run, nav: 'results' },
  { re: /^\/analysis$/, page: analysis, nav: 'analysis' },
  { re: /^\/compare$/, page: compare, nav: 'results' },
  { re: /^\/acceptance$/, page: acceptance, nav: 'acceptance' },
  { re: /^\/acceptance\/(\d+)$/, page: acceptanceRun, nav: 'acceptance' },
  { re: /^\/acceptance\/joint\/([^/]+)$/, page: jointHistory, nav: 'acceptance' },
];

const main = document.getElementById('main');
let unmount = null;
let stream = null;
let currentPath = null;

export function navigate(path) {
  if (location.hash === `#${path}`) route();
  else location.hash = `#${path}`;
}

function signedIn() {
  return !state.auth || Boolean(token.get());
}

async function route() {
  const path = location.hash.replace(/^#/, '') || '/rig';
  const [pathname, qs] = path.split('?');
  if (pathname !== '/signin' && state.health && !signedIn()) {
    navigate(`/signin?next=${encodeURIComponent(pathname)}`);
    return;
  }
  const match = ROUTES.map((r) => ({ r, m: pathname.match(r.re) })).find((x) => x.m);
  if (!match) { navigate('/rig'); return; }
  if (unmount) { try { unmount(); } catch (e) { console.error(e); } unmount = null; }
  currentPath = pathname;
  document.querySelectorAll('.nav a').forEach((a) => {
    if (a.dataset.route === match.r.nav) a.setAttribute('aria-current', 'page');
    else a.removeAttribute('aria-current');
  });
  document.getElementById('errors').replaceChildren();
  main.replaceChildren();
  delete main.dataset.ready;
  const params = { match: match.m, query: new URLSearchParams(qs || '') };
  document.title = `${match.r.page.title || 'jointrig'} · jointrig`;
  try {
    unmount = (await match.r.page.mount(main, params, app)) || null;
  } catch (e) {
    console.error(e);
    showError(e);
  }
  main.focus({ preventScroll: true });
}

// ---- top bar ----------------------------------------------------------------------------------
const supEl = document.getElementById('supervisor-state');
const wsEl = document.getElementById('ws-status');
const estop = document.getElementById('estop');
const reset = document.getElementById('reset');
const banner = document.getElementById('trip-banner');
const topbar = document.getElementById('topbar');

const staleBanner = document.getElementById('stale-banner');
const estopAlert = document.getElementById('estop-alert');
const pausedBanner = document.getElementById('paused-banner');
const queueEl = document.getElementById('queue-status');

/** The top bar's queue badge and the paused banner (with the daemon's reason when it gives one). */
function renderQueue() {
  const q = state.queue;
  if (!isFresh() || !q) {
    queueEl.className = 'badge badge-unknown';
    queueEl.dataset.state = 'unknown';
    queueEl.textContent = q ? `UNKNOWN (last update ${sinceLastUpdate()} ago)` : 'unknown';
    pausedBanner.hidden = true;
    return;
  }
  const running = q.running !== null && q.running !== undefined;
  queueEl.className = `badge badge-${q.paused ? 'paused' : running ? 'running' : 'open'}`;
  queueEl.dataset.state = q.paused ? 'paused' : running ? 'running' : 'idle';
  queueEl.textContent = `${running ? `running #${q.running}` : 'idle'}${q.paused ? ' · paused' : ''}`;
  pausedBanner.hidden = !q.paused;
  if (q.paused) {
    const why = q.paused_reason ?? q.reason ?? null;
    pausedBanner.dataset.cause = q.paused_cause ?? '';
    replace(pausedBanner, h('strong', {}, 'Queue paused'),
      h('span', { 'data-testid': 'paused-reason' }, why ? `: ${typeof why === 'string' ? why : JSON.stringify(why)}` : ' (by an operator, or after an e-stop).'),
      ' No queued experiment starts until an operator resumes the queue (Queue page).');
  }
}

/** Unknown state: the stream is down and the daemon does not answer. Never a stale green OK. */
function renderStale() {
  const fresh = isFresh();
  staleBanner.hidden = fresh;
  if (!fresh) {
    replace(staleBanner, h('strong', {}, 'Connection to the daemon lost: '),
      `the supervisor and queue state are UNKNOWN (last update ${sinceLastUpdate()} ago). `,
      'What is shown below may be out of date. The E-STOP is tried anyway; use the hardware e-stop if the rig must stop now.');
    supEl.className = 'badge badge-unknown';
    supEl.dataset.state = 'unknown';
    supEl.textContent = `UNKNOWN (last update ${sinceLastUpdate()} ago)`;
    estop.dataset.state = 'unknown';
  }
  renderQueue();
  return fresh;
}

function renderSupervisor(s) {
  if (!renderStale() || !s) return;
  const tripped = s.state === 'tripped';
  supEl.className = `badge badge-${tripped ? 'tripped' : s.state === 'ok' ? 'ok' : 'unknown'}`;
  supEl.dataset.state = s.state;
  supEl.textContent = tripped ? `TRIPPED: ${s.reason ?? 'unknown'}` : s.state.toUpperCase();
  estop.dataset.state = s.state;
  estop.setAttribute('aria-label', tripped ? `E-STOP (supervisor tripped: ${s.reason ?? 'unknown'})` : 'E-STOP');
  topbar.classList.toggle('tripped', tripped);
  banner.hidden = !tripped;
  if (tripped) {
    replace(banner,
      h('span', {}, `SUPERVISOR TRIPPED — ${s.reason ?? 'unknown reason'}`),
      s.tick !== null && s.tick !== undefined ? h('span', {}, ` at tick ${s.tick}`) : null,
      s.detail ? h('span', {}, ` (${s.detail})`) : null,
      h('span', {}, '. Commands are ramped to zero; no experiment starts until the trip is reset.'),
      state.isAdmin === false ? h('span', {}, ' Reset needs an admin token.') : null);
  }
  reset.hidden = !tripped;
  reset.disabled = state.isAdmin === false;
  reset.title = state.isAdmin === false ? 'Needs an admin token' : 'Clear the latched trip (admin)';
}

bus.on('supervisor', () => renderSupervisor(state.supervisor));
bus.on('queue', () => renderQueue());
bus.on('health', () => { renderSupervisor(state.supervisor); renderInfo(); });
bus.on('role', () => { renderSupervisor(state.supervisor); renderWho(); });
bus.on('ws-status', (s) => {
  wsEl.textContent = s;
  wsEl.dataset.state = s;
  wsEl.className = `badge badge-${s === 'open' ? 'open' : s === 'reconnecting' ? 'reconnecting' : 'closed'}`;
});
// After a reconnect the stream may have missed a supervisor change: ask once. When it drops,
// ask at once too: a daemon that does not answer turns the state unknown now, not in 5 s.
bus.on('ws-open', () => refreshHealth());
let lastWs = 'closed';
bus.on('ws-status', (s) => {
  if (lastWs === 'open' && s !== 'open') refreshHealth();
  lastWs = s;
  renderSupervisor(state.supervisor);
});
// Once a second: the age of the last update while stale; the state itself once fresh again
// (not every second: the trip banner is an alert, read out on each change).
let wasStale = false;
setInterval(() => {
  const stale = !isFresh();
  if (stale || wasStale) renderSupervisor(state.supervisor);
  else renderQueue();
  wasStale = stale;
}, 1000);

function renderInfo() {
  const hl = state.health;
  if (!hl) return;
  document.getElementById('daemon-info').textContent =
    `jointrigd ${hl.version} · rig ${hl.rig} · profile ${hl.profile} · auth ${hl.auth ? 'on' : 'off (loopback, everyone is admin)'}`;
}

function renderWho() {
  const who = document.getElementById('who');
  const out = document.getElementById('signout');
  if (!state.auth) { who.textContent = 'no tokens configured'; out.hidden = true; return; }
  if (!token.get()) { who.textContent = 'signed out'; out.hidden = true; return; }
  who.textContent = state.isAdmin === true ? 'signed in (admin)'
    : state.isAdmin === false ? (state.canOperate === true ? 'signed in (operator)' : state.canOperate === false ? 'signed in (viewer)' : 'signed in (operator or viewer)')
    : 'signed in';
  out.hidden = false;
}

/** The loud e-stop alert: what happened to the request, and what to do. */
function estopFailed(e) {
  const needsToken = e instanceof ApiError && e.status === 401;
  const forbidden = e instanceof ApiError && e.status === 403;
  estopAlert.hidden = false;
  replace(estopAlert,
    h('strong', { 'data-testid': 'estop-alert-title' }, needsToken ? 'E-STOP NOT SENT: a token is needed.' : 'E-STOP NOT DELIVERED.'),
    ' ',
    needsToken
      ? h('span', {}, 'The daemon accepts an e-stop from any signed-in role (viewer is enough). ',
        h('a', { href: `#/signin?next=${encodeURIComponent(currentPath || '/rig')}` }, 'Sign in with a token'),
        ' (made on the daemon\u2019s host with ', h('code', {}, 'jointrigd token create'), '), or stop the rig at the hardware e-stop.')
      : h('span', {}, `${forbidden ? 'The daemon refused it' : 'The request did not reach the daemon or failed'}: ${e?.message || e}. `,
        'The rig is NOT known to be stopped: use the hardware e-stop, then check the supervisor state.'),
    h('button', { type: 'button', class: 'dismiss', 'aria-label': 'Dismiss', onclick: () => { estopAlert.hidden = true; } }, '×'));
  estopAlert.dataset.kind = needsToken ? 'token' : 'failed';
}

estop.addEventListener('click', async () => {
  // No confirmation: an e-stop must act on the first press. Signed out (with tokens), the
  // request would be a bare 401: say what is needed instead.
  estopAlert.hidden = true;
  if (state.auth && !token.get()) {
    estopFailed(new ApiError(401, 'unauthorized', 'no token'));
    return;
  }
  estop.disabled = true;
  try {
    const r = await request('POST', '/estop', { tokenOverride: token.get() });
    const s = r && r.state ? r : r?.supervisor;
    if (s) bus.emit('supervisor', { type: 'supervisor', ...s });
    refreshHealth();
  } catch (e) {
    estopFailed(e);
  } finally {
    estop.disabled = false;
  }
});

reset.addEventListener('click', async () => {
  reset.disabled = true;
  try {
    const r = await post('/reset');
    const s = r && r.state ? r : r?.supervisor;
    if (s) bus.emit('supervisor', { type: 'supervisor', ...s });
    await refreshHealth();
    showNotice('Trip reset.');
  } catch (e) {
    showError(e);
  } finally {
    reset.disabled = state.isAdmin === false;
  }
});

document.getElementById('signout').addEventListener('click', () => {
  token.clear();
  state.isAdmin = null;
  bus.emit('role');
  stream?.close();
  stream = null;
  navigate('/signin');
});

bus.on('auth-required', () => {
  if (currentPath === '/signin' || !state.auth) return;
  navigate(`/signin?next=${encodeURIComponent(currentPath || '/rig')}&reason=401`);
});

// ---- health and role ----------------------------------------------------------------------------
let healthFailing = false;
async function refreshHealth() {
  try {
    const hl = await get('/health');
    bus.emit('health', hl);
    if (healthFailing) { healthFailing = false; document.querySelector('[data-testid="error"][data-code="network"]')?.remove(); }
    return hl;
  } catch (e) {
    state.healthOk = false;
    if (!healthFailing) showError(e);
    healthFailing = true;
    renderSupervisor(state.supervisor);
    return null;
  }
}

/** Whether the caller is admin: GET /tokens is admin-only and changes nothing (200 or 403).
 *  Whether a non-admin may operate: POST /queue/move with an empty body is refused 403 for a
 *  viewer (the role is checked first) and 400 (no id) for an operator, and moves nothing. */
async function probeRole() {
  if (!state.auth) { state.isAdmin = true; state.canOperate = true; bus.emit('role'); return; }
  if (!token.get()) { state.isAdmin = null; state.canOperate = null; bus.emit('role'); return; }
  try {
    await get('/tokens');
    state.isAdmin = true;
  } catch (e) {
    state.isAdmin = e instanceof ApiError && e.status === 403 ? false : null;
  }
  if (state.isAdmin) {
    state.canOperate = true;
  } else {
    try {
      await post('/queue/move', {});
      state.canOperate = true; // not expected: the empty body is invalid
    } catch (e) {
      state.canOperate = e instanceof ApiError && e.status === 403 ? false : e instanceof ApiError && e.status === 400 ? true : null;
    }
  }
  bus.emit('role');
}

export const app = {
  navigate,
  /** After sign-in: reconnect the stream with the new token and learn the role. */
  async signedIn() {
    if (stream) stream.restart();
    else stream = connectStream();
    await probeRole();
  },
  refreshHealth,
};

async function start() {
  window.addEventListener('hashchange', route);
  await refreshHealth();
  renderWho();
  // Without a token the daemon refuses the stream (when it has tokens): wait for sign-in.
  if (signedIn()) stream = connectStream();
  probeRole();
  setInterval(refreshHealth, 5000);
  await route();
}

start();
