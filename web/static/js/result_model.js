// What a result page reads out of an experiment, without the DOM (tested in
// tests/result_model.test.mjs): the verdict and its reasons, expectations, trips, timing
// warnings, the points of a ke_sweep in its samples, contact instants, the fitted FRF of an frf
// run and a step response predicted from a frequency response.
//
// The verdict fields are read defensively: a daemon that reports them (`verdict`,
// `expectations`, `timing_warnings`, on the experiment or in its metrics) is believed; one that
// does not gets the same rule applied here, so that a trip, an unstable point or a failed
// expectation is never shown as a pass.

const TERMINAL = new Set(['completed', 'failed', 'tripped', 'cancelled', 'interrupted']);

const isObj = (v) => v !== null && typeof v === 'object' && !Array.isArray(v);
const num = (v) => (typeof v === 'number' && Number.isFinite(v) ? v : null);

/** Expectations [{metric, unit, point, min, max, value, status, passed, reason}] of `e`. */
export function expectationsOf(e) {
  const list = e?.expectations ?? e?.verdict?.expectations ?? e?.metrics?.expectations;
  if (!Array.isArray(list)) return [];
  return list.filter(isObj).map((x) => ({
    metric: String(x.metric ?? '?'),
    unit: typeof x.unit === 'string' ? x.unit : '',
    point: Number.isInteger(x.point) ? x.point : null,
    min: num(x.min),
    max: num(x.max),
    value: num(x.value),
    status: typeof x.status === 'string' ? x.status : (x.passed === false ? 'fail' : 'pass'),
    passed: x.passed !== undefined ? Boolean(x.passed) : x.status !== 'fail',
    reason: typeof x.reason === 'string' ? x.reason : '',
  }));
}

/** Every trip of `e`: the experiment's and each ke_sweep point's, [{reason, tick, value, point}]. */
export function tripsOf(e) {
  const out = [];
  const add = (t, point) => {
    if (!isObj(t) || (!t.reason && t.state !== 'tripped')) return;
    const key = `${t.reason}|${t.tick}`;
    if (out.some((o) => `${o.reason}|${o.tick}` === key)) return;
    out.push({ reason: t.reason ?? 'unknown', tick: Number.isInteger(t.tick) ? t.tick : null, value: num(t.value), detail: t.detail ?? null, point });
  };
  const points = Array.isArray(e?.metrics?.points) ? e.metrics.points : [];
  points.forEach((p, i) => add(p?.trip, i));
  if (Array.isArray(e?.trips)) e.trips.forEach((t) => add(t, Number.isInteger(t?.point) ? t.point : null));
  add(e?.trip, null);
  return out;
}

const warningText = (x) => (typeof x === 'string' ? x : isObj(x) ? (x.message ?? x.reason ?? JSON.stringify(x)) : String(x));
const warningList = (e) => {
  const w = e?.warnings ?? e?.timing_warnings ?? e?.run?.timing_warnings ?? e?.run?.timing?.warnings ?? e?.metrics?.timing_warnings;
  return Array.isArray(w) ? w : [];
};

/** The run's timing warnings as text (API.md RunWarning: {code, message, ...}, e.g.
 *  timing_degraded; every code but bus_degraded): the daemon's own, else none (the page shows
 *  the timing figures anyway). */
export function timingWarningsOf(e) {
  return warningList(e).filter((x) => !(isObj(x) && x.code === 'bus_degraded')).map(warningText);
}

/** The run's bus warnings as text (RunWarning code bus_degraded: missing or late feedback frames,
 *  send failures, error frames, a bus that left error-active). */
export function busWarningsOf(e) {
  return warningList(e).filter((x) => isObj(x) && x.code === 'bus_degraded').map(warningText);
}

/**
 * The rows of a bus-health table (API.md RigHealth), or null for a rig without a bus (`h` null
 * or absent). Each row: {key, label, value (number, string or null: not known for this window),
 * unit, bad (true where the figure means trouble)}. `bus_load` reads in %, the bit rate in kbit/s.
 */
export function busHealthRows(h) {
  if (!isObj(h)) return null;
  const count = (key, label, unit, badWhenPositive = false) => {
    const v = num(h[key]);
    return { key, label, value: v, unit, bad: badWhenPositive && v !== null && v > 0 };
  };
  const stateRow = (key, label) => {
    const v = typeof h[key] === 'string' ? h[key] : null;
    return { key, label, value: v, unit: '', bad: v !== null && v !== 'error_active' };
  };
  const load = num(h.bus_load);
  const bitrate = num(h.bitrate_bit_s);
  return [
    count('periods', 'Bus periods', 'periods'),
    { ...count('complete_periods', 'Complete periods', 'periods'), bad: num(h.complete_periods) !== null && num(h.periods) !== null && h.complete_periods < h.periods },
    count('frames_sent', 'Frames sent', 'frames'),
    count('frames_received', 'Frames received', 'frames'),
    count('missing_frames', 'Missing feedback frames', 'frames', true),
    count('late_frames', 'Late feedback frames', 'frames', true),
    count('send_failures', 'Send failures', 'frames', true),
    count('error_frames', 'Error frames', 'frames', true),
    stateRow('bus_state_end', 'Bus state at the end'),
    stateRow('bus_state_worst', 'Worst bus state'),
    count('tx_error_counter_max', 'Largest transmit error counter (TEC)', ''),
    count('rx_error_counter_max', 'Largest receive error counter (REC)', ''),
    { key: 'bus_load', label: 'Bus load (budget of one period)', value: load === null ? null : load * 100, unit: '%', bad: false },
    { key: 'bitrate_bit_s', label: 'Bit rate', value: bitrate === null ? null : bitrate / 1000, unit: 'kbit/s', bad: false },
  ];
}

/** Why a ke_sweep point fails, or null when it passes. */
export function pointProblem(p) {
  if (!isObj(p)) return 'no result';
  if (p.trip?.reason) return `tripped: ${p.trip.reason}`;
  if (p.stable === null || p.stable === undefined) return typeof p.end === 'string' ? p.end : 'not run';
  if (p.stable === false) return 'unstable';
  if (p.metrics_error) return String(p.metrics_error);
  return null;
}

/**
 * The verdict {status: "pass" | "fail" | "pending", reasons: [str], source: "daemon" | "page"}.
 * The daemon's, where it gives one; else: a status other than completed, a trip, a failed or
 * unstable point, a failed expectation or an `end` other than completed fail the experiment.
 */
export function verdictOf(e) {
  if (!e) return { status: 'pending', reasons: [], source: 'page' };
  const v = e.verdict ?? e.metrics?.verdict;
  if (typeof v === 'string' || isObj(v)) {
    const raw = typeof v === 'string' ? v : (v.status ?? v.verdict ?? (v.passed === true ? 'pass' : v.passed === false ? 'fail' : null));
    const status = /^(pass|passed|ok)$/i.test(String(raw)) ? 'pass' : /^(fail|failed)$/i.test(String(raw)) ? 'fail' : null;
    if (status) {
      const reasons = Array.isArray(v.reasons) ? v.reasons.map(String) : typeof v.reason === 'string' ? [v.reason] : [];
      return { status, reasons, source: 'daemon' };
    }
  }
  if (!TERMINAL.has(e.status)) return { status: 'pending', reasons: [`the experiment is ${e.status}`], source: 'page' };
  const reasons = [];
  if (e.status !== 'completed') reasons.push(`the experiment ended ${e.status}${e.error ? `: ${e.error}` : e.message ? `: ${e.message}` : ''}`);
  for (const t of tripsOf(e)) {
    reasons.push(`trip ${t.reason}${t.tick !== null ? ` at tick ${t.tick}` : ''}${t.point !== null ? ` (point ${t.point + 1})` : ''}`);
  }
  const m = e.metrics;
  if (isObj(m)) {
    if (typeof m.end === 'string' && m.end !== 'completed' && !reasons.some((r) => r.includes(m.end))) reasons.push(`the run ended: ${m.end}`);
    if (m.metrics_error) reasons.push(`no metrics: ${m.metrics_error}`);
    if (m.stable === false) reasons.push('the response is unstable');
    if (Array.isArray(m.points)) {
      m.points.forEach((p, i) => {
        const why = pointProblem(p);
        if (why && !why.startsWith('tripped')) reasons.push(`point ${i + 1} (K_e/K_en ${Number(p?.ratio ?? NaN).toPrecision(3)}): ${why}`);
      });
    }
    if (m.failed === true && !reasons.length) reasons.push('the run failed');
  }
  for (const x of expectationsOf(e)) if (!x.passed) reasons.push(`expectation ${x.metric}: ${x.reason || 'FAIL'}`);
  return { status: reasons.length ? 'fail' : 'pass', reasons, source: 'page' };
}

/**
 * The points of a ke_sweep in its samples: the recorded experiment time t_s restarts at 0 for
 * each point. t: that channel's values -> [[start, end), ...] index ranges.
 */
export function splitPoints(t) {
  const out = [];
  if (!t || !t.length) return out;
  let start = 0;
  for (let i = 1; i < t.length; i++) {
    if (t[i] < t[i - 1]) { out.push([start, i]); start = i; }
  }
  out.push([start, t.length]);
  return out;
}

/**
 * Contact instants by the contact metric's rule (rt_core/experiment/metrics.hpp): a contact begins when
 * theta_l exceeds theta_c and ends only below theta_c - hysteresis.
 * -> [{start_s, end_s | null}]
 */
export function contactInstants(t, theta, thetaC, hysteresis = 2e-5) {
  const out = [];
  let inContact = false;
  for (let i = 0; i < theta.length; i++) {
    const v = theta[i];
    if (v === null || !Number.isFinite(v)) continue;
    if (!inContact && v > thetaC) { inContact = true; out.push({ start_s: t[i], end_s: null }); }
    else if (inContact && v < thetaC - hysteresis) { inContact = false; out[out.length - 1].end_s = t[i]; }
  }
  return out;
}

/**
 * The fitted two-inertia response of an frf run's identification (rt_core/experiment/frf.hpp's model,
 * identify() in rt_core/experiment/metrics.hpp): for the current input a_m / tau_m =
 * (1/J_m) (s^2 + 2 zeta_z omega_a s + omega_a^2) / (s^2 + 2 zeta_p omega_r s + omega_r^2).
 * Returns {mag_db, phase_deg} at w_rad_s, or null when the identification lacks a value.
 */
export function frfFit(id, wRadS, input = 'current') {
  if (!isObj(id) || input !== 'current') return null;
  const wa = num(id.omega_a_rad_s);
  const wr = num(id.omega_r_rad_s);
  const jm = num(id.Jm_kgm2);
  const zz = num(id.zeta_zero);
  const zp = num(id.zeta_pole);
  if ([wa, wr, jm, zz, zp].some((v) => v === null) || !(jm > 0)) return null;
  const mag = [];
  const phase = [];
  for (const w of wRadS) {
    const nr = wa * wa - w * w;
    const ni = 2 * zz * wa * w;
    const dr = wr * wr - w * w;
    const di = 2 * zp * wr * w;
    const den = dr * dr + di * di;
    const re = (nr * dr + ni * di) / den / jm;
    const im = (ni * dr - nr * di) / den / jm;
    mag.push(20 * Math.log10(Math.hypot(re, im)));
    phase.push((Math.atan2(im, re) * 180) / Math.PI);
  }
  return { mag_db: mag, phase_deg: phase };
}

// Sine integral Si(x) for |x| small (series); the step response below needs it only below the
// grid's first frequency.
function si(x) {
  let term = x;
  let sum = x;
  for (let k = 1; k < 12; k++) {
    term *= (-x * x) / ((2 * k) * (2 * k + 1));
    sum += term / (2 * k + 1);
  }
  return sum;
}

/**
 * The unit-step response of a stable, causal, real system from its frequency response on a
 * grid: s(t) = (2/pi) int_0^inf Re G(j w) sin(w t) / w dw, with Re G(j w) / w linear between
 * grid points and each piece integrated exactly (so an oscillating sin(w t) needs no dense grid),
 * and Re G(j w) taken as Re G(j w_0) below the first grid point (the Si(w_0 t) term).
 * w: increasing [rad/s]; magDb, phaseDeg: |G| in dB and its phase in degrees; t: times [s].
 */
export function stepFromFrequencyResponse(w, magDb, phaseDeg, t) {
  const n = w.length;
  const f = new Array(n);
  for (let i = 0; i < n; i++) {
    const m = magDb[i];
    const p = phaseDeg[i];
    f[i] = m === null || p === null ? 0 : (10 ** (m / 20)) * Math.cos((p * Math.PI) / 180) / w[i];
  }
  const re0 = f[0] * w[0];
  return t.map((tt) => {
    if (!(tt > 0)) return 0;
    let sum = re0 * si(w[0] * tt);
    for (let i = 0; i + 1 < n; i++) {
      const a = w[i];
      const b = w[i + 1];
      const slope = (f[i + 1] - f[i]) / (b - a);
      // int_a^b (f_a + slope (x - a)) sin(x t) dx, exactly.
      const ca = Math.cos(a * tt);
      const cb = Math.cos(b * tt);
      const sa = Math.sin(a * tt);
      const sb = Math.sin(b * tt);
      sum += (f[i] * (ca - cb)) / tt + slope * ((-(b - a) * cb) / tt + (sb - sa) / (tt * tt));
    }
    return (2 / Math.PI) * sum;
  });
}
