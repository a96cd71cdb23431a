// The acceptance page's model: pure functions over the daemon's acceptance summaries, report
// records (daemon/acceptance/report_schema.json), joints, calibrations and histories
// (web/API.md, "Acceptance"). No DOM here, so that node --test covers it
// (tests/acceptance_model.test.mjs). A verdict never lies: what the records show wins over a
// milder verdict, and a battery that did not finish never reads PASS.

import { fmt, unitOf } from './units.js';

export const VERDICTS = ['PASS', 'MARGINAL', 'FAIL', 'ERROR'];
const RANK = { PASS: 0, MARGINAL: 1, FAIL: 2, ERROR: 3 };
export const TERMINAL_STATES = new Set(['finished', 'cancelled', 'interrupted']);

/** "pass" / "PASS" -> "PASS"; null, undefined, "" -> null; anything else upper-cased as it is. */
export function normVerdict(v) {
  if (v === null || v === undefined || v === '') return null;
  return String(v).toUpperCase();
}

/** The most severe of the verdicts given (ERROR > FAIL > MARGINAL > PASS); null when none. An
 *  unknown verdict string counts as ERROR: it is not a pass. */
export function worstVerdict(list) {
  let worst = null;
  for (const raw of list) {
    const v = normVerdict(raw);
    if (v === null) continue;
    const r = RANK[v] ?? RANK.ERROR;
    if (worst === null || r > (RANK[worst] ?? RANK.ERROR)) worst = v in RANK ? v : 'ERROR';
  }
  return worst;
}

/** The badge of a verdict, in the dashboard's verdict colours: PASS green (as "completed"),
 *  MARGINAL amber, FAIL red (as "failed"), ERROR red and striped; no verdict grey. */
export function verdictBadge(v) {
  const n = normVerdict(v);
  if (n === null) return { label: 'no verdict', cls: 'queued', state: 'none' };
  const cls = { PASS: 'completed', MARGINAL: 'marginal', FAIL: 'failed', ERROR: 'error' }[n] ?? 'error';
  return { label: n, cls, state: n.toLowerCase() };
}

/** A report's unit as the dashboard writes units: "N m" -> "N·m", "kg m^2" -> "kg·m²". */
export function fmtUnit(u) {
  if (typeof u !== 'string' || u === '' || u === '1' || u === '-') return '';
  return unitOf('x', { x: u });
}

/** "0.49 N·m/A", "not measured" for a null value. */
export function valueText(value, unit) {
  if (value === null || value === undefined) return 'not measured';
  const u = fmtUnit(unit);
  return u ? `${fmt(value)} ${u}` : fmt(value);
}

/** A measurement's limits: "−0.1 … 0.1 N·m", "≤ 0.03 N·m", "≥ 0.9", "no limits". */
export function limitText(m) {
  const u = fmtUnit(m.unit);
  const w = (v) => (u ? `${fmt(v)} ${u}` : fmt(v));
  const lo = typeof m.low === 'number' ? m.low : null;
  const hi = typeof m.high === 'number' ? m.high : null;
  if (lo !== null && hi !== null) return `${fmt(lo)} … ${w(hi)}`;
  if (hi !== null) return `≤ ${w(hi)}`;
  if (lo !== null) return `≥ ${w(lo)}`;
  return 'no limits';
}

/** "marginal within 0.02 N·m of a limit", or "" without a band. */
export function marginalText(m) {
  if (typeof m.marginal !== 'number' || !(m.marginal > 0)) return '';
  const u = fmtUnit(m.unit);
  return `marginal within ${fmt(m.marginal)}${u ? ` ${u}` : ''} of a limit`;
}

const DATE_RE = /^(\d{4})-(\d{2})-(\d{2})$/;

/** Whether `s` is a real calendar date written YYYY-MM-DD. */
export function isDate(s) {
  const m = typeof s === 'string' ? s.match(DATE_RE) : null;
  if (!m) return false;
  const d = new Date(Date.UTC(Number(m[1]), Number(m[2]) - 1, Number(m[3])));
  return d.getUTCFullYear() === Number(m[1]) && d.getUTCMonth() === Number(m[2]) - 1 && d.getUTCDate() === Number(m[3]);
}

/** Today's date, UTC, as YYYY-MM-DD (the daemon's dates are UTC dates). */
export function todayUtc(now = new Date()) {
  return now.toISOString().slice(0, 10);
}

const dayNumber = (s) => Date.UTC(Number(s.slice(0, 4)), Number(s.slice(5, 7)) - 1, Number(s.slice(8, 10))) / 86400000;

/** Days from a to b (YYYY-MM-DD both). */
export function daysBetween(a, b) {
  return Math.round(dayNumber(b) - dayNumber(a));
}

export const DUE_SOON_DAYS = 30;

/**
 * The state of a joint's calibration on `today` (YYYY-MM-DD):
 *  {state: 'none' | 'invalid' | 'past_due' | 'due_today' | 'due_soon' | 'ok', days, text}.
 * days: from today to the due date (negative when past). The daemon refuses an acceptance
 * with no calibration or one past its due date (409, calibration.due_on).
 */
export function calibrationState(cal, today = todayUtc()) {
  if (!cal) return { state: 'none', days: null, text: 'No calibration: an acceptance is refused until one is added.' };
  if (!isDate(cal.due_on)) return { state: 'invalid', days: null, text: `The due date "${cal.due_on}" is not a date (YYYY-MM-DD).` };
  const days = daysBetween(today, cal.due_on);
  if (days < 0) {
    const n = -days;
    return { state: 'past_due', days, text: `Calibration PAST DUE since ${cal.due_on} (${n} day${n === 1 ? '' : 's'} ago): an acceptance is refused until a new calibration is added.` };
  }
  if (days === 0) return { state: 'due_today', days, text: `Calibration due today (${cal.due_on}).` };
  if (days <= DUE_SOON_DAYS) return { state: 'due_soon', days, text: `Calibration due in ${days} day${days === 1 ? '' : 's'} (${cal.due_on}).` };
  return { state: 'ok', days, text: `Calibration valid until ${cal.due_on}.` };
}

// ---- forms ----------------------------------------------------------------------------------

export const JOINT_FIELDS = ['serial', 'variant', 'profile', 'firmware_version'];
export const CALIBRATION_FIELDS = ['sensor_serial', 'calibrated_on', 'due_on', 'scale', 'offset_Nm'];

/**
 * Checks a calibration form's values (strings as typed) and returns {value, errors}: value is
 * the request body (numbers parsed), errors [{field, message}] with the API's field names,
 * prefixed by `prefix` ("calibration." when nested in a joint).
 */
export function checkCalibration(v, prefix = '') {
  const errors = [];
  const f = (k) => `${prefix}${k}`;
  const str = (k) => (typeof v[k] === 'string' ? v[k].trim() : v[k] === undefined || v[k] === null ? '' : String(v[k]));
  const out = {};
  out.sensor_serial = str('sensor_serial');
  if (!out.sensor_serial) errors.push({ field: f('sensor_serial'), message: 'the torque sensor\u2019s serial is required' });
  for (const k of ['calibrated_on', 'due_on']) {
    out[k] = str(k);
    if (!out[k]) errors.push({ field: f(k), message: 'required (YYYY-MM-DD)' });
    else if (!isDate(out[k])) errors.push({ field: f(k), message: `"${out[k]}" is not a date (YYYY-MM-DD)` });
  }
  if (isDate(out.calibrated_on) && isDate(out.due_on) && out.due_on < out.calibrated_on) {
    errors.push({ field: f('due_on'), message: `the due date ${out.due_on} is before the calibration date ${out.calibrated_on}` });
  }
  for (const k of ['scale', 'offset_Nm']) {
    const s = str(k);
    const n = Number(s);
    if (s === '') errors.push({ field: f(k), message: 'required (a number)' });
    else if (!Number.isFinite(n)) errors.push({ field: f(k), message: `"${s}" is not a number` });
    else out[k] = n;
  }
  if (typeof out.scale === 'number' && !(out.scale > 0)) errors.push({ field: f('scale'), message: 'the scale must be positive' });
  return { value: out, errors };
}

/** Checks a new joint's values (with its first calibration under `calibration`); the firmware
 *  version may be empty, as the daemon allows. */
export function checkJoint(v) {
  const errors = [];
  const out = {};
  for (const k of JOINT_FIELDS) {
    out[k] = typeof v[k] === 'string' ? v[k].trim() : '';
    if (!out[k] && k !== 'firmware_version') errors.push({ field: k, message: 'required' });
  }
  if (out.serial && !/^[A-Za-z0-9._-]{1,64}$/.test(out.serial)) {
    errors.push({ field: 'serial', message: 'letters, digits, ".", "_" and "-" only, at most 64' });
  }
  const cal = checkCalibration(v.calibration || {}, 'calibration.');
  out.calibration = cal.value;
  return { value: out, errors: [...errors, ...cal.errors] };
}

/**
 * Which form field an API error names, among `fields` (the form's own names, e.g.
 * "calibration.due_on" or "due_on"): the exact name; else the name with a "calibration." prefix
 * added or removed; else the last path segment; null when none fits (shown at the form's top).
 */
export function fieldFor(apiField, fields) {
  if (!apiField) return null;
  const f = String(apiField).replace(/^body\./, '');
  if (fields.includes(f)) return f;
  const alts = [f.replace(/^calibration\./, ''), `calibration.${f}`];
  for (const a of alts) if (fields.includes(a)) return a;
  const last = f.split(/[./]/).pop();
  return fields.find((x) => x === last || x.endsWith(`.${last}`)) ?? null;
}

// ---- a battery: records as they arrive -------------------------------------------------------

/** The identity of a record: one header, one verdict, one test end per test, one measurement per
 *  test and name. A record seen again (the stream and a poll both bring it) replaces the first. */
export function recordKey(r) {
  switch (r?.record) {
    case 'header': return 'header';
    case 'verdict': return 'verdict';
    case 'measurement': return `m:${r.test}:${r.name}`;
    case 'test': case 'test_error': return `t:${r.test}`;
    default: return `?:${JSON.stringify(r)}`;
  }
}

/** `records` with `rec` merged in (new array; order of first arrival kept). */
export function mergeRecord(records, rec) {
  if (!rec || typeof rec !== 'object') return records;
  const k = recordKey(rec);
  const i = records.findIndex((r) => recordKey(r) === k);
  if (i < 0) return [...records, rec];
  const out = records.slice();
  out[i] = rec;
  return out;
}

/** Merges a full list (GET /acceptance/{id}) with records already shown (from the stream). */
export function mergeRecords(records, more) {
  let out = records;
  for (const r of more || []) out = mergeRecord(out, r);
  return out;
}

/**
 * The battery as the page shows it, from the summary (GET /acceptance/{id}, or a list's entry)
 * and the report records so far:
 *  {header, tests: [{name, gate, state, measurements, end, error, verdict}], counts,
 *   headline: {label, cls, state, text}, verdict, problems: [str], complete}.
 * Test state: 'pending' (not started), 'running' (measurements, no end yet, battery running),
 * 'done', 'gate_failed', 'error' (a test_error record), 'not_run' (skipped after a gate or an
 * error), 'incomplete' (the battery ended without the test's end record).
 */
export function batteryModel(summary, records = []) {
  const s = summary || {};
  const header = records.find((r) => r.record === 'header') || null;
  const final = records.find((r) => r.record === 'verdict') || null;
  const state = s.state || (final ? 'finished' : 'running');
  const terminal = TERMINAL_STATES.has(state);
  const names = [];
  const add = (n) => { if (typeof n === 'string' && !names.includes(n)) names.push(n); };
  (header?.tests || []).forEach(add);
  (s.recipe?.tests || []).forEach(add);
  records.forEach((r) => { if (r.test) add(r.test); });
  const skipped = new Set(Array.isArray(final?.skipped) ? final.skipped : []);
  let stopped = false; // a gate failed or a test errored: the rest do not run
  const tests = names.map((name) => {
    const measurements = records.filter((r) => r.record === 'measurement' && r.test === name);
    const end = records.find((r) => (r.record === 'test' || r.record === 'test_error') && r.test === name) || null;
    let tstate;
    if (end?.record === 'test_error') tstate = 'error';
    else if (end?.status === 'gate_failed') tstate = 'gate_failed';
    else if (end) tstate = 'done';
    else if (skipped.has(name) || (stopped && terminal)) tstate = 'not_run';
    else if (measurements.length) tstate = terminal ? 'incomplete' : 'running';
    else tstate = terminal ? 'not_run' : 'pending';
    if (tstate === 'error' || tstate === 'gate_failed') stopped = true;
    // A gate that failed has FAIL measurements; the battery it stopped is ERROR (below).
    const verdict = tstate === 'error' || tstate === 'incomplete'
      ? 'ERROR' : worstVerdict(measurements.map((m) => m.verdict));
    return { name, gate: Boolean(end?.gate), state: tstate, measurements, end, error: end?.record === 'test_error' ? end : null, verdict };
  });
  const ms = records.filter((r) => r.record === 'measurement');
  const counts = { pass: 0, marginal: 0, fail: 0, error: tests.filter((t) => t.state === 'error' || t.state === 'gate_failed').length };
  for (const m of ms) {
    const v = normVerdict(m.verdict);
    if (v === 'PASS') counts.pass++;
    else if (v === 'MARGINAL') counts.marginal++;
    else counts.fail++; // FAIL, or anything that is not a pass
  }
  const broken = tests.some((t) => ['error', 'gate_failed', 'incomplete'].includes(t.state));
  // What the records say: their measurements, a broken test, the verdict record itself.
  const fromRecords = worstVerdict([...ms.map((m) => m.verdict), broken ? 'ERROR' : null, final?.verdict]);
  const given = normVerdict(s.verdict);
  const problems = [];
  let verdict = worstVerdict([given, fromRecords]);
  if (given !== null && fromRecords !== null && RANK[fromRecords] > (RANK[given] ?? 3)) {
    problems.push(`The daemon's verdict ${given} is milder than its records show (${fromRecords}); ${fromRecords} is shown.`);
  }
  for (const t of tests) {
    if (t.error) {
      const trip = t.error.trip ? ` (trip ${t.error.trip.reason} at tick ${t.error.trip.tick}${t.error.trip.value !== null && t.error.trip.value !== undefined ? `, value ${fmt(t.error.trip.value)}` : ''})` : '';
      problems.push(`Test ${t.name} could not run: ${t.error.reason}${trip}${t.error.aborted ? ' (aborted)' : ''}.`);
    }
    if (t.state === 'gate_failed') problems.push(`Gate ${t.name} failed: the battery stopped.`);
  }
  const norm = (x) => String(x).toLowerCase().replace(/[.\s]+$/, '');
  if (final && Array.isArray(final.reasons)) for (const r of final.reasons) if (!problems.some((p) => norm(p) === norm(r))) problems.push(r);
  const done = tests.filter((t) => ['done', 'gate_failed', 'error'].includes(t.state)).length;
  const complete = state === 'finished' && Boolean(final);
  let headline;
  if (state === 'queued') {
    headline = { label: 'QUEUED', cls: 'queued', state: 'queued', text: 'Waiting in the queue.' };
  } else if (state === 'running') {
    const so = fromRecords && fromRecords !== 'PASS' ? fromRecords : null;
    headline = so
      ? { label: `${so} so far`, cls: verdictBadge(so).cls, state: so.toLowerCase(), text: `Running: ${done} of ${tests.length} tests done; the battery can no longer pass.` }
      : { label: 'RUNNING', cls: 'running', state: 'running', text: `Running: ${done} of ${tests.length} tests done.` };
  } else if (state === 'interrupted' || state === 'cancelled') {
    const what = state === 'interrupted' ? 'INTERRUPTED' : 'CANCELLED';
    const partial = ms.length || done ? ` ${done} of ${tests.length} tests finished; the partial report is kept.` : ' No test ran.';
    headline = {
      label: verdict && verdict !== 'PASS' ? `${what} · ${verdict}` : what,
      cls: ms.length || done || state === 'interrupted' ? 'error' : 'cancelled',
      state,
      text: `${state === 'interrupted' ? 'The battery was interrupted (the daemon stopped while it ran): it has no final verdict and is not a pass.' : 'The battery was cancelled: it has no final verdict and is not a pass.'}${partial}`,
    };
    if (verdict === 'PASS') verdict = null; // an unfinished battery is never a pass
  } else if (state === 'finished' && !final && verdict === 'PASS') {
    headline = { label: 'ERROR', cls: 'error', state: 'error', text: 'Finished without a verdict record: the report is incomplete.' };
    verdict = 'ERROR';
  } else {
    const b = verdictBadge(verdict);
    headline = { label: verdict ?? 'no verdict', cls: b.cls, state: b.state, text: verdictSentence(verdict, counts) };
  }
  return { header, tests, counts, headline, verdict, problems, complete, state, final };
}

function verdictSentence(v, c) {
  const n = `${c.pass} pass, ${c.marginal} marginal, ${c.fail} fail${c.error ? `, ${c.error} test${c.error === 1 ? '' : 's'} in error` : ''}`;
  switch (v) {
    case 'PASS': return `Every measurement within its limits (${n}).`;
    case 'MARGINAL': return `Within the limits, but near one (${n}).`;
    case 'FAIL': return `A measurement is outside its limits (${n}).`;
    case 'ERROR': return `A test could not run (a trip, an abort or a failed gate): ${n}.`;
    default: return n;
  }
}

/** The counts line of a summary: "24 pass · 0 marginal · 1 fail · 0 error". */
export function countsText(c) {
  if (!c || typeof c !== 'object') return '—';
  return ['pass', 'marginal', 'fail', 'error'].map((k) => `${Number.isFinite(c[k]) ? c[k] : 0} ${k}`).join(' · ');
}

// ---- plots of the report's test records -----------------------------------------------------

const sorted = (x) => x.every((v, i) => i === 0 || (v !== null && x[i - 1] !== null && v >= x[i - 1]));
const POINT_SET = 200;

/** A report plot as uPlot can draw it (functions of x): {series, points} with each series' x
 *  sorted, or null. A short series in no x order (K_t's current steps, the friction plateaus of
 *  both directions) is a set of points: sorted and drawn as points. A long one (the torque-twist
 *  loop) is not a function of x and is left to the certificate. */
export function plotSeries(p) {
  if (!Array.isArray(p?.series) || !p.series.length) return null;
  let points = false;
  const series = [];
  for (const s of p.series) {
    if (!Array.isArray(s.x) || !Array.isArray(s.y) || s.x.length < 2 || s.x.length !== s.y.length) return null;
    if (sorted(s.x)) { series.push(s); continue; }
    if (s.x.length > POINT_SET) return null;
    const idx = s.x.map((_, i) => i).filter((i) => s.x[i] !== null).sort((a, b) => s.x[a] - s.x[b]);
    series.push({ ...s, x: idx.map((i) => s.x[i]), y: idx.map((i) => s.y[i]) });
    points = true;
  }
  return { series, points };
}

// ---- history and the golden comparison ------------------------------------------------------

/** "+1.25 σ", "−0.40 σ"; null (the golden sd is 0) -> "sd 0". */
export function fmtZ(z) {
  if (z === null || z === undefined) return 'sd 0';
  if (!Number.isFinite(z)) return '—';
  return `${z >= 0 ? '+' : '−'}${Math.abs(z).toFixed(2)} σ`;
}

/** How far off the golden spread a z is: 'ok' (|z| <= 2), 'warn' (<= 3), 'far' (> 3), 'none'. */
export function zLevel(z) {
  if (z === null || z === undefined || !Number.isFinite(z)) return 'none';
  const a = Math.abs(z);
  return a <= 2 ? 'ok' : a <= 3 ? 'warn' : 'far';
}

/**
 * GET /joints/{serial}/history as a table: measurements as rows, batteries (newest first) as
 * columns. -> {batteries: [summary], rows: [{name, unit, golden: {n, mean, sd, min, max} | null,
 * cells: [{value, unit, verdict, golden_z} | null]}]}. Row order: as the newest battery lists
 * them, then any others.
 */
export function historyTable(history) {
  const batteries = [...(history?.acceptances || [])].sort((a, b) => (b.id ?? 0) - (a.id ?? 0));
  const names = [];
  const units = new Map();
  for (const b of batteries) {
    for (const m of b.measurements || []) {
      if (!names.includes(m.name)) names.push(m.name);
      if (!units.has(m.name) && m.unit !== undefined) units.set(m.name, m.unit);
    }
  }
  const golden = history?.golden?.measurements || null;
  if (golden) for (const n of Object.keys(golden)) if (!names.includes(n)) names.push(n);
  const rows = names.map((name) => ({
    name,
    unit: units.get(name) ?? '',
    golden: golden?.[name] ?? null,
    cells: batteries.map((b) => (b.measurements || []).find((m) => m.name === name) ?? null),
  }));
  return { batteries, rows, goldenSerials: history?.golden?.serials ?? null };
}

/** "0.49 ± 0.002 N·m/A (n 3)" for a golden entry. */
export function goldenText(g, unit) {
  if (!g) return '—';
  const u = fmtUnit(unit);
  return `${fmt(g.mean)} ± ${fmt(g.sd)}${u ? ` ${u}` : ''} (n ${g.n})`;
}

/** Parses the golden serials field: "S1, S2 S3" -> ["S1", "S2", "S3"] (unique, in order). */
export function parseSerials(text) {
  return [...new Set(String(text || '').split(/[\s,;]+/).map((s) => s.trim()).filter(Boolean))];
}
