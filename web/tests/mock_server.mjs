#!/usr/bin/env node
// Dev mock of jointrigd's HTTP API (web/API.md shapes): serves web/static and /vendor/uplot, an
// in-memory scheduler whose experiments go queued -> running -> completed in a few seconds, and
// the /api/v1/stream WebSocket (telemetry at 50 messages/s with 4 samples each, supervisor,
// queue and timing events). Node's standard library only.
//
//   node tests/mock_server.mjs [--port 8090] [--host 127.0.0.1] [--no-auth]
//                              [--token SECRET:NAME:ROLE]... [--quiet]
// Default tokens: admin-secret (admin), operator-secret (operator), viewer-secret (viewer).

import { createServer } from 'node:http';
import { readFile, stat } from 'node:fs/promises';
import { readFileSync } from 'node:fs';
import { dirname, extname, join, normalize, resolve, sep } from 'node:path';
import { fileURLToPath } from 'node:url';

import { acceptWebSocket } from './mock/websocket.mjs';
import { acceptanceRoutes } from './mock/acceptance.mjs';
import { planSchema, CONTROLLERS } from './mock/plan_schema.mjs';
import { PROFILES, simulate, measuredFrf, metricsOf, design, loopCurve, loopMargins, bodeCurve, logspace, rng } from './mock/physics.mjs';
import { validate, pathString } from '../static/js/schema.js';

const HERE = dirname(fileURLToPath(import.meta.url));
const WEB = resolve(HERE, '..');
const STATIC_ROOT = join(WEB, 'static');
const UPLOT_ROOT = join(WEB, 'node_modules', 'uplot', 'dist');
const VERSION = '0.1.0-mock';

const MIME = { '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8',
  '.mjs': 'text/javascript; charset=utf-8', '.css': 'text/css; charset=utf-8', '.json': 'application/json',
  '.svg': 'image/svg+xml', '.png': 'image/png', '.ico': 'image/x-icon' };
const ROLES = { none: 0, viewer: 1, operator: 2, admin: 3 };

class ApiError extends Error {
  constructor(status, code, message, field = null) {
    super(message);
    Object.assign(this, { status, code, field });
  }
}
const badRequest = (message, field = null) => new ApiError(400, 'bad_request', message, field);
const notFound = (message) => new ApiError(404, 'not_found', message);
const conflict = (message, field = null) => new ApiError(409, 'conflict', message, field);

export function startMock(options = {}) {
  const opts = {
    port: 0, host: '127.0.0.1', auth: true, quiet: true,
    tokens: [
      { secret: 'admin-secret', name: 'admin', role: 'admin' },
      { secret: 'operator-secret', name: 'operator', role: 'operator' },
      { secret: 'viewer-secret', name: 'viewer', role: 'viewer' },
    ],
    ...options,
  };
  const log = (...a) => { if (!opts.quiet) console.log(new Date().toISOString(), ...a); };
  const started = Date.now();
  const profile = PROFILES.default;

  // ---- state -----------------------------------------------------------------------------
  const experiments = new Map();
  let nextId = 1;
  const queue = { paused: false, running: null, order: [] };
  let supervisor = { state: 'ok', reason: null, tick: null, detail: null };
  const sockets = new Set();
  const tokens = opts.tokens.map((t) => ({ ...t, created_at: new Date().toISOString() }));

  const nowIso = () => new Date().toISOString();
  const tick = () => Math.floor(((Date.now() - started) / 1000) / profile.period_s);
  const queueJson = () => ({ paused: queue.paused, running: queue.running, order: [...queue.order] });
  const broadcast = (msg) => { const s = JSON.stringify(msg); for (const ws of sockets) ws.send(s); };
  const queueEvent = (event, id = null, status = null) =>
    broadcast({ type: 'queue', event, id, status, queue: queueJson() });

  function timing(ticks, scale = 1) {
    const r = rng(ticks % 1000 + 3);
    const j = () => 1 + 0.05 * r.normal();
    return {
      ticks, overruns: Math.floor(ticks / 2.5e6),
      wakeup_latency_us: { p50: 6.1 * j(), p99: 21.4 * j() * scale, p999: 38.7 * j() * scale, max: 92.3 * scale },
      compute_us: { p50: 2.4 * j(), p99: 4.9 * j(), p999: 7.8 * j(), max: 19.6 },
    };
  }
  let lastRunTiming = null;

  function experimentJson(e) {
    const pos = queue.order.indexOf(e.id);
    return {
      id: e.id, type: e.plan.type, status: e.status, plan: e.plan, submitted_by: e.submitted_by,
      created_at: e.created_at, started_at: e.started_at, finished_at: e.finished_at,
      queue_position: pos >= 0 ? pos : null, trip: e.trip, error: e.error,
      run: e.run, metrics: e.metrics,
    };
  }

  // Samples and FRF are made on demand (deterministic from plan and seed) and kept.
  function simOf(e) {
    if (!e.sim) e.sim = simulate(e.plan, PROFILES[e.plan.profile] || profile);
    return e.sim;
  }
  function frfOf(e) {
    if (e.plan.type !== 'backdrive' && e.plan.type !== 'frf') return null;
    if (!e.frf) {
      const p = (PROFILES[e.plan.profile] || profile).plant;
      e.frf = measuredFrf(p, e.plan.controller?.type || 'none', e.plan.seed ?? 1,
        e.plan.w_min_rad_s ?? 1, e.plan.w_max_rad_s ?? 3000);
      if (e.plan.type === 'frf') { e.frf.input = e.plan.input; e.frf.output = e.plan.output; }
    }
    return e.frf;
  }

  function runInfo(e) {
    const d = design(e.plan.profile in PROFILES ? e.plan.profile : 'default', e.plan.controller?.type || 'none',
      e.plan.controller?.poles_rad_s || [], e.plan.controller?.options || {});
    const duration = Math.min(e.plan.duration_s ?? 2, 8);
    return {
      seed: e.plan.seed ?? 1, software_version: VERSION, profile: e.plan.profile || 'default',
      gains: d.gains, channels: ['theta_m_rad', 'omega_m_rad_s', 'iq_A', 'tau_s_Nm', 'a_l_rad_s2',
        'theta_l_rad', 'omega_l_rad_s', 'tau_d_Nm', 'iq_ref_A'],
      period_s: profile.period_s, samples: Math.round(duration / profile.period_s),
    };
  }

  function addExperiment(plan, who, extra = {}) {
    const e = { id: nextId++, plan, status: 'queued', submitted_by: who, created_at: nowIso(),
      started_at: null, finished_at: null, trip: null, error: null, run: null, metrics: null, ...extra };
    experiments.set(e.id, e);
    return e;
  }

  function finish(e, status, fields = {}) {
    Object.assign(e, { status, finished_at: nowIso(), ...fields });
    if (status === 'completed') e.metrics = metricsOf(e.plan, simOf(e), frfOf(e));
    queue.running = null;
    lastRunTiming = timing(e.run ? e.run.samples : 0, 1.1);
    queueEvent('finished', e.id, status);
    log('finished', e.id, status);
  }

  // ---- seeded history: a page and a half of past runs -----------------------------------------
  const seedTypes = ['step', 'backdrive', 'frf', 'contact', 'ke_sweep'];
  for (let i = 0; i < 28; i++) {
    const type = seedTypes[i % seedTypes.length];
    const alt = planSchema.oneOf.find((a) => a.properties.type.enum[0] === type);
    const plan = JSON.parse(JSON.stringify(Object.fromEntries(Object.entries(alt.properties)
      .filter(([, s]) => 'default' in s).map(([k, s]) => [k, s.default]))));
    if (type === 'backdrive') plan.disturbance = { shape: 'chirp', amplitude_Nm: 2, f0_hz: 0.5, f1_hz: 200 };
    if (type === 'step') plan.step = { amplitude: 5, t_step_s: 0.1 };
    plan.controller = { type: CONTROLLERS[i % CONTROLLERS.length], poles_rad_s: [], options: {} };
    plan.seed = 100 + i;
    plan.name = `history ${i + 1}`;
    const t0 = new Date(Date.now() - (28 - i) * 3600e3);
    const e = addExperiment(plan, i % 3 ? 'operator' : 'admin', {
      created_at: t0.toISOString(), started_at: new Date(t0.getTime() + 5e3).toISOString(),
      finished_at: new Date(t0.getTime() + 12e3).toISOString(),
    });
    e.run = runInfo(e);
    if (i % 9 === 4) {
      e.status = 'tripped';
      e.trip = { state: 'tripped', reason: 'instability', tick: 41234 + i, detail: 'growing oscillation in τs at 52 Hz' };
    } else if (i % 11 === 7) {
      e.status = 'cancelled'; e.run = null; e.started_at = null; e.error = 'cancelled by operator';
    } else {
      e.status = 'completed';
      e.metrics = metricsOf(e.plan, simOf(e), frfOf(e));
      e.sim = null; e.frf = null; // made again on demand; keeps the mock small
    }
  }

  // ---- scheduler: one experiment at a time, a few seconds each ---------------------------------
  const scheduler = setInterval(() => {
    const now = Date.now();
    if (queue.running !== null) {
      const e = experiments.get(queue.running);
      if (now - e.startedMs >= e.runtimeMs) finish(e, 'completed');
      return;
    }
    if (queue.paused || supervisor.state === 'tripped' || queue.order.length === 0) return;
    const id = queue.order.shift();
    const e = experiments.get(id);
    e.status = 'running';
    e.started_at = nowIso();
    e.startedMs = now;
    const duration = Math.min(e.plan.duration_s ?? 2, 8);
    e.runtimeMs = e.plan.mode === 'fast' ? 600 : Math.max(1500, Math.min(duration, 4) * 1000);
    e.run = runInfo(e);
    simOf(e);
    queue.running = id;
    queueEvent('started', id, 'running');
    log('started', id);
  }, 50);

  // ---- telemetry -----------------------------------------------------------------------------
  let rigT = 0;
  const noise = rng(7);
  const live = { tau_s_Nm: 0, omega_l_rad_s: 0, a_l_rad_s2: 0, iq_A: 0 };
  const telemetry = setInterval(() => {
    const dt = 0.005;
    const channels = { tau_s_Nm: [], omega_l_rad_s: [], a_l_rad_s2: [], iq_A: [] };
    const e = queue.running !== null ? experiments.get(queue.running) : null;
    for (let k = 0; k < 4; k++) {
      const t = rigT + k * dt;
      if (e && supervisor.state === 'ok') {
        const sim = simOf(e);
        const frac = Math.min(1, (Date.now() + k * 5 - e.startedMs) / e.runtimeMs);
        const i = Math.min(sim.n - 1, Math.floor(frac * (sim.n - 1)));
        for (const c of Object.keys(channels)) channels[c].push(sim.channels[c][i]);
      } else {
        const idle = supervisor.state === 'ok' ? 1 : 0;
        channels.tau_s_Nm.push(idle * (0.05 * Math.sin(2 * Math.PI * 0.7 * t)) + 0.02 * noise.normal());
        channels.omega_l_rad_s.push(0.002 * noise.normal());
        channels.a_l_rad_s2.push(0.5 * noise.normal());
        channels.iq_A.push(idle * 0.01 * noise.normal());
      }
    }
    for (const c of Object.keys(live)) live[c] = channels[c][3];
    broadcast({ type: 'telemetry', t_s: rigT, dt_s: dt, experiment: e ? e.id : null, channels });
    rigT += 4 * dt;
  }, 20);
  // The running experiment's progress (API.md "Progress"), on its run-time clock.
  const progress = () => {
    const e = queue.running !== null ? experiments.get(queue.running) : null;
    if (!e) return null;
    const duration = e.plan.duration_s ?? 2;
    const points = Array.isArray(e.plan.points) ? Math.max(1, e.plan.points.length) : 1;
    const total = duration * points;
    const elapsed = Math.min(total, (total * (Date.now() - e.startedMs)) / e.runtimeMs);
    const ticks = Math.round(total / profile.period_s);
    return { tick: Math.round(elapsed / profile.period_s), ticks, point: Math.min(points, Math.floor(elapsed / duration) + 1), points,
      elapsed_s: elapsed, duration_s: total, remaining_s: total - elapsed };
  };
  const timingTimer = setInterval(() => {
    const p = progress();
    broadcast({ type: 'timing', ...timing(tick()), ...(p ? { experiment: queue.running, progress: p } : {}) });
  }, 1000);

  // ---- HTTP ------------------------------------------------------------------------------------
  function identify(req, url) {
    if (!opts.auth) return { role: 'admin', name: 'local' };
    let token = '';
    const h = req.headers.authorization || '';
    if (h.startsWith('Bearer ')) token = h.slice(7);
    if (!token && url.searchParams.has('token')) token = url.searchParams.get('token');
    if (!token) return { role: 'none', name: '' };
    const t = tokens.find((x) => x.secret === token);
    if (!t) throw new ApiError(401, 'unauthorized', 'unknown or revoked token');
    return { role: t.role, name: t.name };
  }

  const need = (who, role) => {
    if (ROLES[who.role] >= ROLES[role]) return;
    if (who.role === 'none') throw new ApiError(401, 'unauthorized', 'a bearer token is required');
    throw new ApiError(403, 'forbidden', `this needs the ${role} role; your token is ${who.role}`);
  };

  const getExp = (idStr) => {
    const id = Number(idStr);
    if (!Number.isInteger(id) || id <= 0) throw badRequest(`experiment id must be a positive integer, got '${idStr}'`, 'id');
    const e = experiments.get(id);
    if (!e) throw notFound(`no experiment ${id}`);
    return e;
  };

  function intParam(url, key, fallback, lo, hi) {
    if (!url.searchParams.has(key)) return fallback;
    const s = url.searchParams.get(key);
    const v = Number(s);
    if (!/^\d+$/.test(s) || v < lo || v > hi) throw badRequest(`${key} must be an integer in ${lo}..${hi}, got '${s}'`, key);
    return v;
  }

  function samplesOf(e, url) {
    if (!e.run) throw notFound(`experiment ${e.id} has no recorded samples (status ${e.status})`);
    const sim = simOf(e);
    let available = sim.n;
    if (e.status === 'running') available = Math.floor(sim.n * Math.min(1, (Date.now() - e.startedMs) / e.runtimeMs));
    const names = url.searchParams.has('channels')
      ? url.searchParams.get('channels').split(',').filter(Boolean) : Object.keys(sim.channels);
    for (const n of names) if (!sim.channels[n]) throw badRequest(`unknown channel '${n}'`, 'channels');
    const sec = (k) => {
      if (!url.searchParams.has(k)) return null;
      const v = Number(url.searchParams.get(k));
      if (!Number.isFinite(v) || v < 0) throw badRequest(`${k} must be a non-negative number of seconds`, k);
      return v;
    };
    const t0 = sec('t0_s'); const t1 = sec('t1_s');
    if (t0 !== null && t1 !== null && t1 <= t0) throw badRequest('t1_s must be after t0_s', 't1_s');
    const dec = intParam(url, 'decimate', 1, 1, 1000000);
    const i0 = t0 === null ? 0 : Math.ceil(t0 / sim.period_s);
    const i1 = Math.min(available, t1 === null ? available : Math.floor(t1 / sim.period_s) + 1);
    const idx = [];
    for (let i = i0; i < i1; i += dec) idx.push(i);
    return { period_s: sim.period_s, decimate: dec, first_index: i0, names, idx, sim };
  }

  // POST /analysis/{kind}: the daemon's request validation and document shapes (web/API.md),
  // with made-up loops; poles, robustness and ke-boundary are not in the mock.
  const ANALYSIS_FIELDS = ['profile', 'controller', 'options', 'poles_rad_s', 'ke_ratios', 'w_min_rad_s',
    'w_max_rad_s', 'points', 'discrete', 'sensor_lags', 'torque_sensor_lag', 'accelerometer_lag',
    'current_bandwidth_rad_s', 'free_load', 'cut', 'input', 'output', 'ke_min', 'ke_max'];
  const ANALYSIS_KINDS = ['design', 'bode', 'margins', 'poles', 'drivability', 'robustness', 'ke-boundary', 'response'];
  function analysis(kind, body) {
    if (!ANALYSIS_KINDS.includes(kind)) throw notFound(`no analysis '${kind}' (known: ${ANALYSIS_KINDS.join(', ')})`);
    if (!['design', 'bode', 'margins', 'drivability'].includes(kind)) throw notFound(`analysis '${kind}' is not in the mock (design, bode, margins, drivability)`);
    for (const k of Object.keys(body)) {
      if (!ANALYSIS_FIELDS.includes(k)) throw badRequest(`${k}: unknown field (known: ${ANALYSIS_FIELDS.join(', ')})`, k);
    }
    const prof = body.profile ?? 'default';
    const ctrl = body.controller;
    if (typeof ctrl !== 'string') throw badRequest('controller: is required', 'controller');
    if (!PROFILES[prof]) throw badRequest(`profile: unknown profile '${prof}' (known: ${Object.keys(PROFILES).join(', ')})`, 'profile');
    if (!CONTROLLERS.includes(ctrl)) throw badRequest(`controller.type: unknown controller '${ctrl}' (known: ${CONTROLLERS.join(', ')})`, 'controller');
    const opt = body.options ?? {};
    if (typeof opt !== 'object' || Array.isArray(opt)) throw badRequest('options: must be an object of numbers', 'options');
    for (const [k, v] of Object.entries(opt)) {
      if (typeof v !== 'number' || !(v > 0)) throw badRequest(`controller.options.${k} must be positive and finite`, `options.${k}`);
    }
    const numbers = (v, field) => {
      if (!Array.isArray(v) || v.some((x) => typeof x !== 'number' || !(x > 0))) throw badRequest(`${field}: must be positive numbers`, field);
      return v;
    };
    const poles = numbers(body.poles_rad_s ?? [], 'poles_rad_s');
    if (kind === 'design') return design(prof, ctrl, poles, opt);

    const ratios = numbers(body.ke_ratios ?? [], 'ke_ratios');
    if (ratios.length > 8) throw badRequest(`ke_ratios: at most 8 ratios (got ${ratios.length})`, 'ke_ratios');
    if (body.free_load && ratios.length) throw badRequest('free_load: conflicts with ke_ratios', 'free_load');
    const { plant, period_s: Ts } = PROFILES[prof];
    const discrete = body.discrete ?? false;
    const lo = body.w_min_rad_s ?? 1;
    if (body.w_max_rad_s !== undefined && !(body.w_max_rad_s > 0)) throw badRequest('w_max_rad_s: must be positive (leave it out for the default)', 'w_max_rad_s');
    const hi = body.w_max_rad_s ?? (discrete ? Math.PI / Ts : 1e5);
    const n = body.points ?? 1000;
    if (!(lo > 0)) throw badRequest('w_min_rad_s: must be positive and finite', 'w_min_rad_s');
    if (!(hi > lo) || (discrete && hi > Math.PI / Ts)) throw badRequest('w_max_rad_s: must be finite and greater than w_min_rad_s', 'w_max_rad_s');
    if (!Number.isInteger(n) || n < 2 || n > 5000) throw badRequest(`points: must be an integer in 2..5000`, 'points');
    const w = logspace(lo, hi, n);
    const use = body.free_load ? [0] : ratios.length ? ratios : [kind === 'drivability' ? 0 : 1];
    const head = { what: kind, controller: ctrl, profile: prof, discrete, period_s: discrete ? Ts : 0, Ken_Nm_rad: opt.Ken_Nm_rad ?? plant.Ke_Nm_rad };
    if (body.cut === '') throw badRequest('cut: must name a signal', 'cut');
    const cut = body.cut ?? (['none', 'dob', 'ltc_dob'].includes(ctrl) ? 'iq_ref_A' : 'ctrl.loop_feedback');
    if (kind === 'bode') return { ...head, cut, curves: use.map((r) => loopCurve(plant, ctrl, r, w)) };
    if (kind === 'margins') {
      return { ...head, cut, headline: 'gain_margin_dB and phase_margin_deg are at the lowest-frequency crossover', results: use.map((r) => loopMargins(plant, ctrl, r)) };
    }
    if (kind === 'response') {
      // A made-up closed loop: second order at 300 rad/s, damping 0.7, DC gain 1.
      const wn = 300;
      const zeta = 0.7;
      const curve = (r) => {
        const mag = [];
        const ph = [];
        for (const x of w) {
          const re = wn * wn - x * x;
          const im = 2 * zeta * wn * x;
          mag.push(20 * Math.log10((wn * wn) / Math.hypot(re, im)));
          ph.push((-Math.atan2(im, re) * 180) / Math.PI);
        }
        const bw = w.find((x, i) => mag[i] < -3) ?? null;
        return { ke_ratio: r, order: 2, dc_gain: 1, dc_gain_dB: 0, bandwidth_rad_s: bw, peak_dB: Math.max(...mag),
          peak_omega_rad_s: w[mag.indexOf(Math.max(...mag))], peak_at_grid_edge: false, omega_rad_s: w, magnitude_dB: mag, phase_deg: ph };
      };
      return { ...head, input: body.input ?? 'ref', output: body.output ?? 'plant.tau_s_true_Nm',
        bandwidth: 'the lowest frequency at which |G| falls 3 dB below |G(0)|', results: use.map(curve) };
    }
    const ideal = -1 / plant.Jl_kgm2;
    const gbfCurve = () => {
      const c = bodeCurve(plant, ctrl, w);
      return { low_frequency_dB: c.mag_db[0], peak_dB: Math.max(...c.mag_db), peak_omega_rad_s: w[c.mag_db.indexOf(Math.max(...c.mag_db))],
        omega_rad_s: w, magnitude_dB: c.mag_db, phase_deg: c.phase_deg };
    };
    return {
      ...head,
      ideal: { G_bf: { value: ideal, magnitude_dB: 20 * Math.log10(-ideal) } },
      inputs: 'tau_l^ext: external torque on the load (the mock gives G_bf only)',
      results: use.map((r) => ({ ke_ratio: r, functions: { G_bf: gbfCurve() } })),
    };
  }

  async function readBody(req) {
    const chunks = [];
    let size = 0;
    for await (const c of req) {
      size += c.length;
      if (size > 1 << 20) throw new ApiError(413, 'payload_too_large', 'request body exceeds 1048576 bytes');
      chunks.push(c);
    }
    return Buffer.concat(chunks).toString('utf8');
  }
  const jsonBody = (text) => {
    if (!text) throw badRequest('a JSON body is required', 'body');
    try { return JSON.parse(text); } catch (err) { throw badRequest(`body is not valid JSON: ${err.message}`, 'body'); }
  };

  const acceptance = acceptanceRoutes({ need, badRequest, notFound, conflict, broadcast, nowIso, paused: () => queue.paused });

  async function api(req, url, who) {
    const m = req.method;
    const p = url.pathname.replace(/^\/api\/v1/, '');
    const seg = p.split('/').filter(Boolean);
    const body = m === 'POST' || m === 'PATCH' ? await readBody(req) : '';
    const acc = acceptance(m, seg, url, body, who, jsonBody);
    if (acc !== undefined) return acc;

    if (m === 'GET' && p === '/health') {
      return { status: 'ok', version: VERSION, auth: opts.auth, rig: 'sim', profile: profile.name, supervisor, queue: queueJson() };
    }
    if (m === 'GET' && p === '/openapi.json') return JSON.parse(readFileSync(join(WEB, 'openapi.json'), 'utf8'));
    if (m === 'GET' && p === '/rig') {
      need(who, 'viewer');
      return {
        profile: { name: profile.name, description: profile.description, period_s: profile.period_s, plant: profile.plant, limits: profile.limits },
        mode: 'paced',
        live: { t_s: rigT, sensors: { theta_m_rad: 0, omega_m_rad_s: 0, iq_A: live.iq_A, tau_s_Nm: live.tau_s_Nm, a_l_rad_s2: live.a_l_rad_s2, theta_l_rad: 0, omega_l_rad_s: live.omega_l_rad_s, tau_d_Nm: 0 }, iq_ref_A: live.iq_A, tau_d_cmd_Nm: 0 },
        supervisor,
        timing: { since_start: timing(tick()), last_run: lastRunTiming },
      };
    }
    if (m === 'GET' && p === '/plan-schema') { need(who, 'viewer'); return planSchema; }
    if (seg[0] === 'experiments' && seg.length === 1) {
      if (m === 'GET') {
        need(who, 'viewer');
        const status = url.searchParams.get('status');
        const type = url.searchParams.get('type');
        const limit = intParam(url, 'limit', 50, 1, 1000);
        const offset = intParam(url, 'offset', 0, 0, Number.MAX_SAFE_INTEGER);
        const all = [...experiments.values()].reverse()
          .filter((e) => (!status || e.status === status) && (!type || e.plan.type === type));
        return { items: all.slice(offset, offset + limit).map(experimentJson), total: all.length, limit, offset };
      }
      if (m === 'POST') {
        need(who, 'operator');
        const plan = jsonBody(body);
        if (typeof plan !== 'object' || plan === null || Array.isArray(plan)) throw badRequest('plan must be a JSON object', 'body');
        if (typeof plan.type !== 'string') throw badRequest('type is required', 'type');
        const errors = validate(planSchema, plan);
        if (errors.length) {
          const f = pathString(errors[0].path);
          throw badRequest(`${f || 'plan'}: ${errors[0].message}`, f || null);
        }
        if (!PROFILES[plan.profile ?? 'default']) throw badRequest(`unknown profile '${plan.profile}'`, 'profile');
        // A rule the schema cannot state, so that a server-side field error reaches the form.
        const d = plan.disturbance;
        if (d?.shape === 'chirp' && !(d.f1_hz > d.f0_hz)) {
          throw badRequest(`disturbance.f1_hz must be above f0_hz (${d.f0_hz} Hz)`, 'disturbance.f1_hz');
        }
        const e = addExperiment(plan, who.name);
        queue.order.push(e.id);
        queueEvent('submitted', e.id, 'queued');
        log('submitted', e.id, plan.type);
        return [201, experimentJson(e)];
      }
    }
    if (seg[0] === 'experiments' && seg.length >= 2) {
      const e = getExp(seg[1]);
      const sub = seg[2] ?? '';
      if (m === 'GET' && sub === '') { need(who, 'viewer'); return experimentJson(e); }
      if (m === 'POST' && sub === 'cancel') {
        need(who, 'operator');
        if (e.status !== 'queued') throw conflict(`experiment ${e.id} is ${e.status}, not queued`, 'id');
        queue.order = queue.order.filter((x) => x !== e.id);
        Object.assign(e, { status: 'cancelled', finished_at: nowIso(), error: `cancelled by ${who.name}` });
        queueEvent('cancelled', e.id, 'cancelled');
        return experimentJson(e);
      }
      if (m === 'POST' && sub === 'abort') {
        need(who, 'operator');
        if (e.status !== 'running') throw conflict(`experiment ${e.id} is ${e.status}, not running`, 'id');
        finish(e, 'cancelled', { error: `aborted by ${who.name}` });
        return experimentJson(e);
      }
      if (m === 'POST' && sub === 'rerun') {
        need(who, 'operator');
        const n = addExperiment(JSON.parse(JSON.stringify(e.plan)), who.name);
        queue.order.push(n.id);
        queueEvent('submitted', n.id, 'queued');
        return [201, experimentJson(n)];
      }
      if (m === 'GET' && sub === 'samples') {
        need(who, 'viewer');
        const s = samplesOf(e, url);
        const t = s.idx.map((i) => i * s.period_s);
        if ((url.searchParams.get('format') ?? 'json') === 'csv') {
          const rows = [`t_s,${s.names.join(',')}`];
          s.idx.forEach((i, r) => rows.push([t[r], ...s.names.map((n) => s.sim.channels[n][i])].join(',')));
          return { csv: `${rows.join('\n')}\n` };
        }
        if (url.searchParams.has('format') && url.searchParams.get('format') !== 'json') throw badRequest('format must be json or csv', 'format');
        return { period_s: s.period_s, decimate: s.decimate, first_index: s.first_index, t_s: t,
          channels: Object.fromEntries(s.names.map((n) => [n, s.idx.map((i) => s.sim.channels[n][i])])) };
      }
      if (m === 'GET' && sub === 'metrics') {
        need(who, 'viewer');
        if (!e.metrics) throw notFound(`experiment ${e.id} has no metrics (status ${e.status})`);
        return e.metrics;
      }
      if (m === 'GET' && sub === 'frf') {
        need(who, 'viewer');
        if (e.status !== 'completed') throw conflict(`experiment ${e.id} is ${e.status}; no response to show`);
        const f = frfOf(e);
        if (!f) throw conflict(`a ${e.plan.type} experiment has no frequency response`);
        return f;
      }
    }
    if (p === '/queue' && m === 'GET') { need(who, 'viewer'); return queueJson(); }
    if (p === '/queue/pause' && m === 'POST') { need(who, 'operator'); queue.paused = true; queueEvent('paused'); return queueJson(); }
    if (p === '/queue/resume' && m === 'POST') { need(who, 'operator'); queue.paused = false; queueEvent('resumed'); return queueJson(); }
    if (p === '/queue/move' && m === 'POST') {
      need(who, 'operator');
      const b = jsonBody(body);
      if (!Number.isInteger(b.id) || b.id <= 0) throw badRequest('id must be a positive integer', 'id');
      if (!Number.isInteger(b.position) || b.position < 0) throw badRequest('position must be a non-negative integer', 'position');
      const i = queue.order.indexOf(b.id);
      if (i < 0) throw conflict(`experiment ${b.id} is not queued`, 'id');
      queue.order.splice(i, 1);
      queue.order.splice(Math.min(b.position, queue.order.length), 0, b.id);
      queueEvent('moved', b.id, 'queued');
      return queueJson();
    }
    if (seg[0] === 'analysis' && seg.length === 2 && m === 'POST') {
      need(who, 'viewer');
      const b = body ? jsonBody(body) : {};
      return analysis(seg[1], b);
    }
    if (p === '/estop' && m === 'POST') {
      need(who, 'viewer');
      if (supervisor.state !== 'tripped') {
        supervisor = { state: 'tripped', reason: 'estop', tick: tick(), detail: `e-stop by ${who.name}` };
        broadcast({ type: 'supervisor', ...supervisor });
        if (queue.running !== null) finish(experiments.get(queue.running), 'tripped', { trip: { ...supervisor } });
        log('estop by', who.name);
      }
      return supervisor;
    }
    if (p === '/reset' && m === 'POST') {
      need(who, 'admin');
      if (supervisor.state !== 'tripped') throw conflict('the supervisor is not tripped');
      supervisor = { state: 'ok', reason: null, tick: null, detail: null };
      broadcast({ type: 'supervisor', ...supervisor });
      return supervisor;
    }
    if (p === '/tokens' && m === 'GET') {
      need(who, 'admin');
      return { tokens: tokens.map(({ name, role, created_at }) => ({ name, role, created_at })) };
    }
    if (p === '/tokens' && m === 'POST') {
      need(who, 'admin');
      const b = jsonBody(body);
      if (typeof b.name !== 'string' || !b.name) throw badRequest('name must be a non-empty string', 'name');
      if (!['viewer', 'operator', 'admin'].includes(b.role)) throw badRequest('role must be viewer, operator or admin', 'role');
      if (tokens.some((t) => t.name === b.name)) throw conflict(`token '${b.name}' exists`, 'name');
      const t = { name: b.name, role: b.role, secret: `mock-${Math.random().toString(36).slice(2)}`, created_at: nowIso() };
      tokens.push(t);
      return [201, { name: t.name, role: t.role, token: t.secret }];
    }
    if (seg[0] === 'tokens' && seg.length === 2 && m === 'DELETE') {
      need(who, 'admin');
      const i = tokens.findIndex((t) => t.name === decodeURIComponent(seg[1]));
      if (i < 0) throw notFound(`no token '${seg[1]}'`);
      tokens.splice(i, 1);
      return { revoked: seg[1] };
    }
    throw notFound(`no route ${m} ${url.pathname}`);
  }

  function send(res, status, type, body) {
    res.writeHead(status, { 'Content-Type': type, 'Cache-Control': 'no-store', Server: 'jointrig-mock' });
    res.end(body);
  }
  const sendError = (res, e) => send(res, e.status, 'application/json',
    JSON.stringify({ error: { code: e.code, message: e.message, field: e.field ?? null } }));

  async function serveFile(res, root, rel) {
    const file = normalize(join(root, rel));
    if (!file.startsWith(root + sep) && file !== root) return sendError(res, notFound(`no such file: ${rel}`));
    try {
      let f = file;
      if ((await stat(f)).isDirectory()) f = join(f, 'index.html');
      const data = await readFile(f);
      send(res, 200, MIME[extname(f)] || 'application/octet-stream', data);
    } catch {
      sendError(res, notFound(`no such file: ${rel}`));
    }
  }

  const server = createServer(async (req, res) => {
    const url = new URL(req.url, 'http://mock');
    try {
      if (url.pathname.startsWith('/api/')) {
        const who = identify(req, url);
        const out = await api(req, url, who);
        const [status, body] = Array.isArray(out) ? out : [200, out];
        if (body && typeof body.csv === 'string') return send(res, 200, 'text/csv; charset=utf-8', body.csv);
        if (body && typeof body.text === 'string' && typeof body.type === 'string') return send(res, status, body.type, body.text);
        return send(res, status, 'application/json', JSON.stringify(body));
      }
      if (req.method !== 'GET' && req.method !== 'HEAD') throw new ApiError(405, 'method_not_allowed', 'static files are read-only');
      const path = decodeURIComponent(url.pathname);
      if (path.includes('..')) throw notFound(`no such file: ${path}`);
      if (path.startsWith('/vendor/uplot/')) return serveFile(res, UPLOT_ROOT, path.slice('/vendor/uplot/'.length));
      return serveFile(res, STATIC_ROOT, path.slice(1));
    } catch (e) {
      if (e instanceof ApiError) return sendError(res, e);
      console.error(e);
      return sendError(res, new ApiError(500, 'internal', String(e.message || e)));
    }
  });

  server.on('upgrade', (req, socket) => {
    const url = new URL(req.url, 'http://mock');
    let who;
    try { who = identify(req, url); } catch { who = null; }
    if (url.pathname !== '/api/v1/stream' || !who || ROLES[who.role] < ROLES.viewer) {
      socket.end('HTTP/1.1 401 Unauthorized\r\nContent-Type: application/json\r\nConnection: close\r\n\r\n' +
        JSON.stringify({ error: { code: 'unauthorized', message: 'a token is required for the stream', field: null } }));
      return;
    }
    const ws = acceptWebSocket(req, socket);
    sockets.add(ws);
    ws.onclose = () => sockets.delete(ws);
    ws.send(JSON.stringify({ type: 'supervisor', ...supervisor }));
    ws.send(JSON.stringify({ type: 'timing', ...timing(tick()) }));
  });

  return new Promise((resolveStart, rejectStart) => {
    server.once('error', rejectStart);
    server.listen(opts.port, opts.host, () => {
      const { port } = server.address();
      const url = `http://${opts.host}:${port}`;
      resolveStart({
        url, port,
        close: () => new Promise((r) => {
          clearInterval(scheduler); clearInterval(telemetry); clearInterval(timingTimer);
          for (const ws of sockets) ws.close(1001);
          server.closeAllConnections?.();
          server.close(() => r());
        }),
      });
    });
  });
}

// ---- command line ---------------------------------------------------------------------------
if (process.argv[1] && resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const args = process.argv.slice(2);
  const o = { port: 8090, quiet: false };
  const custom = [];
  for (let i = 0; i < args.length; i++) {
    const a = args[i];
    if (a === '--port') o.port = Number(args[++i]);
    else if (a === '--host') o.host = args[++i];
    else if (a === '--no-auth') o.auth = false;
    else if (a === '--quiet') o.quiet = true;
    else if (a === '--token') {
      const [secret, name, role] = args[++i].split(':');
      custom.push({ secret, name: name || secret, role: role || 'admin' });
    } else {
      console.error(`unknown argument ${a}\nusage: node tests/mock_server.mjs [--port N] [--host H] [--no-auth] [--token SECRET:NAME:ROLE]... [--quiet]`);
      process.exit(2);
    }
  }
  if (custom.length) o.tokens = custom;
  const m = await startMock(o);
  console.log(`jointrig mock listening on ${m.url} (auth ${o.auth === false ? 'off' : 'on'})`);
  const stop = async () => { await m.close(); process.exit(0); };
  process.on('SIGINT', stop);
  process.on('SIGTERM', stop);
}
