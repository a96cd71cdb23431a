// The shell: hash router, top bar (supervisor state, stream state, E-STOP, Reset), sign-in
// guard, health polling as a fallback for the stream, and the admin probe for Reset.

import { get, post, showError, showNotice, token, ApiError } from './api.js';
import { bus, state } from './store.js';
import { connectStream } from './ws.js';
import { h, replace } from './dom.js';

import signin from './pages/signin.js';
import rig from './pages/rig.js';
import queue from './pages/queue.js';
import results from './pages/results.js';
import run from './pages/run.js';
import analysis from './pages/analysis.js';

const ROUTES = [
  { re: /^\/signin$/, page: signin, nav: null },
  { re: /^\/rig$/, page: rig, nav: 'rig' },
  { re: /^\/queue$/, page: queue, nav: 'queue' },
  { re: /^\/results$/, page: results, nav: 'results' },
  { re: /^\/results\/(\d+)$/, page: run, nav: 'results' },
  { re: /^\/analysis$/, page: analysis, nav: 'analysis' },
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

function renderSupervisor(s) {
  if (!s) return;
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
bus.on('health', () => { renderSupervisor(state.supervisor); renderInfo(); });
bus.on('role', () => { renderSupervisor(state.supervisor); renderWho(); });
bus.on('ws-status', (s) => {
  wsEl.textContent = s;
  wsEl.dataset.state = s;
  wsEl.className = `badge badge-${s === 'open' ? 'open' : s === 'reconnecting' ? 'reconnecting' : 'closed'}`;
});
// After a reconnect the stream may have missed a supervisor change: ask once.
bus.on('ws-open', () => refreshHealth());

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
  who.textContent = state.isAdmin === true ? 'signed in (admin)' : state.isAdmin === false ? 'signed in (operator or viewer)' : 'signed in';
  out.hidden = false;
}

estop.addEventListener('click', async () => {
  // No confirmation: an e-stop must act on the first press.
  estop.disabled = true;
  try {
    const r = await post('/estop');
    const s = r && r.state ? r : r?.supervisor;
    if (s) bus.emit('supervisor', { type: 'supervisor', ...s });
    refreshHealth();
  } catch (e) {
    showError(e);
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
    if (!healthFailing) showError(e);
    healthFailing = true;
    return null;
  }
}

/** Whether the caller is admin: GET /tokens is admin-only and changes nothing (200 or 403). */
async function probeRole() {
  if (!state.auth) { state.isAdmin = true; bus.emit('role'); return; }
  if (!token.get()) { state.isAdmin = null; bus.emit('role'); return; }
  try {
    await get('/tokens');
    state.isAdmin = true;
  } catch (e) {
    state.isAdmin = e instanceof ApiError && e.status === 403 ? false : null;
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
