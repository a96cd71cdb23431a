// The dev mock's acceptance routes (web/API.md "Acceptance", issue 14): joints and calibration
// versions in memory, one recipe, and batteries that replay a real `jointrig accept` report
// (tests/fixtures/acceptance_*.ndjson: nominal, or friction +50 % for a serial containing
// "FRIC", or a failed gate for "ZERO") one record every 120 ms over the stream.
// It is a development aid for the page, not a model of the daemon's rules beyond the contract.

import { readFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const FIXTURES = join(dirname(fileURLToPath(import.meta.url)), '..', 'fixtures');
const report = (name) => readFileSync(join(FIXTURES, `acceptance_${name}.ndjson`), 'utf8').split('\n').filter(Boolean).map((l) => JSON.parse(l));
const DATE = /^\d{4}-\d{2}-\d{2}$/;

export function acceptanceRoutes({ need, badRequest, notFound, conflict, broadcast, nowIso, paused = () => false, stepMs = 120 }) {
  const joints = new Map();
  const acceptances = [];
  const nominal = report('nominal');
  const header = nominal[0];
  const recipe = { name: header.recipe.name, version: header.recipe.version, hash: header.recipe.sha256, controller: header.recipe.controller, tests: header.tests };

  const today = () => nowIso().slice(0, 10);
  const str = (b, k, field = k) => {
    if (typeof b[k] !== 'string' || !b[k].trim()) throw badRequest(`${field} must be a non-empty string`, field);
    return b[k].trim();
  };
  const calibrationOf = (b, prefix) => {
    if (!b || typeof b !== 'object') throw badRequest(`${prefix || 'calibration'} must be an object`, prefix || 'calibration');
    const c = { sensor_serial: str(b, 'sensor_serial', `${prefix}sensor_serial`) };
    for (const k of ['calibrated_on', 'due_on']) {
      if (typeof b[k] !== 'string' || !DATE.test(b[k])) throw badRequest(`${prefix}${k} must be a date YYYY-MM-DD`, `${prefix}${k}`);
      c[k] = b[k];
    }
    if (c.due_on < c.calibrated_on) throw badRequest(`${prefix}due_on is before calibrated_on`, `${prefix}due_on`);
    for (const k of ['scale', 'offset_Nm']) {
      if (typeof b[k] !== 'number' || !Number.isFinite(b[k])) throw badRequest(`${prefix}${k} must be a number`, `${prefix}${k}`);
      c[k] = b[k];
    }
    if (!(c.scale > 0)) throw badRequest(`${prefix}scale must be positive`, `${prefix}scale`);
    return c;
  };
  const summary = (a) => {
    const ms = a.records.filter((r) => r.record === 'measurement');
    const n = (v) => ms.filter((m) => m.verdict === v).length;
    return { id: a.id, experiment_id: a.id + 1000, serial: a.serial, recipe: { name: recipe.name, version: recipe.version, hash: recipe.hash },
      calibration_version: a.calibration_version, state: a.state, verdict: a.verdict, message: a.message ?? null, submitted_at: a.submitted_at, started_at: a.started_at,
      finished_at: a.finished_at, counts: { pass: n('pass'), marginal: n('marginal'), fail: n('fail'), error: a.records.filter((r) => r.record === 'test_error').length + (a.verdict === 'ERROR' ? 0 : 0) } };
  };
  const jointJson = (j) => {
    const cal = j.calibrations.at(-1) ?? null;
    const last = acceptances.filter((a) => a.serial === j.serial).at(-1);
    return { serial: j.serial, variant: j.variant, profile: j.profile, firmware_version: j.firmware_version, created_at: j.created_at,
      calibration: cal, last_acceptance: last ? { id: last.id, state: last.state, verdict: last.verdict, finished_at: last.finished_at } : null };
  };
  const getJoint = (s) => {
    const j = joints.get(decodeURIComponent(s));
    if (!j) throw notFound(`no joint '${decodeURIComponent(s)}'`);
    return j;
  };
  const measurementsOf = (a) => a.records.filter((r) => r.record === 'measurement').map((m) => ({ name: m.name, unit: m.unit, value: m.value, verdict: m.verdict }));

  function run(a) {
    if (paused()) { a.timer = setTimeout(() => run(a), 200); return; } // as the queue: held while paused
    const src = /FRIC/i.test(a.serial) ? report('friction') : /ZERO/i.test(a.serial) ? report('gate') : nominal;
    a.state = 'running';
    a.started_at = nowIso();
    broadcast({ type: 'acceptance', id: a.id, state: 'running', verdict: null });
    let i = 0;
    const step = () => {
      if (a.state !== 'running') return;
      const r = i === 0 ? { ...src[0], serial: a.serial, joint: { serial: a.serial } } : src[i];
      a.records.push(r);
      broadcast({ type: 'acceptance', id: a.id, record: r });
      i++;
      if (i < src.length) { a.timer = setTimeout(step, stepMs); return; }
      a.state = 'finished';
      a.verdict = String(r.verdict).toUpperCase();
      a.finished_at = nowIso();
      broadcast({ type: 'acceptance', id: a.id, state: 'finished', verdict: a.verdict });
    };
    a.timer = setTimeout(step, stepMs);
  }

  /** Answers an acceptance route, or returns undefined when the path is not one. */
  return function handle(m, seg, url, body, who, jsonBody) {
    if (seg[0] === 'recipes' && seg.length === 1 && m === 'GET') { need(who, 'viewer'); return { recipes: [recipe] }; }
    if (seg[0] === 'joints' && seg.length === 1) {
      if (m === 'GET') { need(who, 'viewer'); return { joints: [...joints.values()].map(jointJson) }; }
      if (m === 'POST') {
        need(who, 'operator');
        const b = jsonBody(body);
        const serial = str(b, 'serial');
        if (joints.has(serial)) throw conflict(`joint '${serial}' exists`, 'serial');
        // As the daemon: the record only (its calibrations are POSTed to .../calibrations).
        for (const k of Object.keys(b)) if (!['serial', 'variant', 'profile', 'firmware_version'].includes(k)) throw badRequest(`${k}: unknown field (allowed: serial, variant, profile, firmware_version)`, k);
        const j = { serial, variant: str(b, 'variant'), profile: str(b, 'profile'), firmware_version: typeof b.firmware_version === 'string' ? b.firmware_version : '', created_at: nowIso(), calibrations: [] };
        joints.set(serial, j);
        return [201, jointJson(j)];
      }
    }
    if (seg[0] === 'joints' && seg.length >= 2) {
      const j = getJoint(seg[1]);
      if (seg.length === 2 && m === 'GET') { need(who, 'viewer'); return jointJson(j); }
      if (seg[2] === 'calibrations' && m === 'GET') { need(who, 'viewer'); return { calibrations: j.calibrations }; }
      if (seg[2] === 'calibrations' && m === 'POST') {
        need(who, 'operator');
        const c = { version: j.calibrations.length + 1, ...calibrationOf(jsonBody(body), ''), created_at: nowIso() };
        j.calibrations.push(c);
        return [201, c];
      }
      if (seg[2] === 'history' && m === 'GET') {
        need(who, 'viewer');
        const goldenParam = url.searchParams.get('golden');
        const list = acceptances.filter((a) => a.serial === j.serial).map((a) => ({ ...summary(a), measurements: measurementsOf(a) }));
        if (!goldenParam) return { serial: j.serial, acceptances: list, golden: null };
        const serials = goldenParam.split(',').filter(Boolean);
        const values = {};
        for (const s of serials) {
          if (!joints.has(s)) throw notFound(`no joint '${s}' (golden)`);
          const last = acceptances.filter((a) => a.serial === s && a.state === 'finished').at(-1);
          if (!last) throw conflict(`golden joint '${s}' has no finished acceptance`, 'golden');
          for (const x of measurementsOf(last)) if (x.value !== null) (values[x.name] ??= []).push(x.value);
        }
        const measurements = {};
        for (const [name, v] of Object.entries(values)) {
          const mean = v.reduce((s, x) => s + x, 0) / v.length;
          const sd = v.length > 1 ? Math.sqrt(v.reduce((s, x) => s + (x - mean) ** 2, 0) / (v.length - 1)) : 0;
          measurements[name] = { n: v.length, mean, sd, min: Math.min(...v), max: Math.max(...v) };
        }
        for (const a of list) for (const x of a.measurements) {
          const g = measurements[x.name];
          x.golden_z = g && g.sd > 0 && x.value !== null ? (x.value - g.mean) / g.sd : null;
        }
        return { serial: j.serial, acceptances: list, golden: { serials, measurements } };
      }
    }
    if (seg[0] === 'acceptance' && seg.length === 1) {
      if (m === 'GET') {
        need(who, 'viewer');
        const s = url.searchParams.get('serial');
        return { acceptances: acceptances.filter((a) => !s || a.serial === s).map(summary) };
      }
      if (m === 'POST') {
        need(who, 'operator');
        const b = jsonBody(body);
        const j = getJoint(str(b, 'serial'));
        if (str(b, 'recipe') !== recipe.name) throw badRequest(`unknown recipe '${b.recipe}'`, 'recipe');
        const cal = j.calibrations.at(-1);
        if (!cal) throw conflict(`joint '${j.serial}' has no calibration`, 'calibration');
        if (cal.due_on < today()) throw conflict(`the calibration v${cal.version} of '${j.serial}' was due on ${cal.due_on}`, 'calibration.due_on');
        const a = { id: acceptances.length + 1, serial: j.serial, calibration_version: cal.version, state: 'queued', verdict: null, records: [], submitted_at: nowIso(), started_at: null, finished_at: null };
        acceptances.push(a);
        setTimeout(() => run(a), stepMs);
        return [202, summary(a)];
      }
    }
    if (seg[0] === 'acceptance' && seg.length >= 2) {
      const a = acceptances.find((x) => x.id === Number(seg[1]));
      if (!a) throw notFound(`no acceptance ${seg[1]}`);
      need(who, 'viewer');
      if (seg.length === 2 && m === 'GET') return { ...summary(a), records: a.records };
      if (seg[2] === 'report' && m === 'GET') return { text: a.records.map((r) => JSON.stringify(r)).join('\n') + '\n', type: 'application/x-ndjson' };
      if (seg[2] === 'certificate' && m === 'GET') {
        return { text: `<!doctype html><html><head><meta charset="utf-8"><title>Certificate ${a.serial}</title><style>body{font-family:sans-serif;max-width:980px;margin:24px auto}svg{width:600px;height:200px}</style></head><body><h1>Acceptance certificate: joint ${a.serial} (mock)</h1><p><span id="verdict">${a.verdict ?? 'INCOMPLETE'}</span></p><figure id="plot-mock"><svg viewBox="0 0 600 200"><polyline points="0,200 300,20 600,120" fill="none" stroke="#0072B2"/></svg></figure></body></html>`, type: 'text/html; charset=utf-8' };
      }
    }
    return undefined;
  };
}
