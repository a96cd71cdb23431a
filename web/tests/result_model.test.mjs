// Unit tests of static/js/result_model.js: verdicts that never lie, ke_sweep points in the
// samples, contact instants, the FRF fit and the step response from a frequency response.
import { test } from 'node:test';
import assert from 'node:assert/strict';

import { busHealthRows, busWarningsOf, contactInstants, expectationsOf, frfFit, splitPoints, stepFromFrequencyResponse, timingWarningsOf, tripsOf, verdictOf } from '../static/js/result_model.js';

const point = (ratio, extra = {}) => ({ ratio, Ke_Nm_rad: ratio * 2592, Ken_Nm_rad: 2592, stable: true, end: 'completed', ...extra });

test('a completed run with stable metrics passes', () => {
  const v = verdictOf({ status: 'completed', metrics: { type: 'step', stable: true, end: 'completed' }, trip: null });
  assert.equal(v.status, 'pass');
  assert.deepEqual(v.reasons, []);
});

test('an unstable or tripped ke_sweep point fails the experiment, even when its status says completed', () => {
  const e = { status: 'completed', trip: null, metrics: { all_stable: false, points: [point(5), point(5.5, { stable: false, trip: { reason: 'instability', tick: 4200, value: 12.5 } })] } };
  const v = verdictOf(e);
  assert.equal(v.status, 'fail');
  assert.match(v.reasons.join(' | '), /trip instability at tick 4200 \(point 2\)/);
  const trips = tripsOf(e);
  assert.deepEqual(trips, [{ reason: 'instability', tick: 4200, value: 12.5, detail: null, point: 1 }]);
  const unstable = verdictOf({ status: 'completed', metrics: { points: [point(1), point(2, { stable: false })] } });
  assert.equal(unstable.status, 'fail');
  assert.match(unstable.reasons[0], /point 2 .*unstable/);
});

test('a failed expectation fails, and the daemon verdict is believed when given', () => {
  const e = { status: 'completed', metrics: { stable: true }, expectations: [{ metric: 'overshoot_pct', unit: '%', max: 5, value: 7.3, status: 'fail', passed: false, reason: '7.3 % is above the maximum 5 %' }] };
  assert.equal(expectationsOf(e)[0].passed, false);
  assert.equal(verdictOf(e).status, 'fail');
  assert.match(verdictOf(e).reasons[0], /above the maximum 5 %/);
  const d = verdictOf({ status: 'completed', verdict: { status: 'fail', reasons: ['point 2 unstable'] } });
  assert.deepEqual(d, { status: 'fail', reasons: ['point 2 unstable'], source: 'daemon' });
  assert.equal(verdictOf({ status: 'tripped', trip: { reason: 'estop', tick: 10 } }).status, 'fail');
  assert.equal(verdictOf({ status: 'running' }).status, 'pending');
});

test("the daemon's Verdict {passed, reasons} and RunWarning {code, message} (web/API.md)", () => {
  assert.deepEqual(verdictOf({ status: 'completed', verdict: { passed: true, reasons: [] } }), { status: 'pass', reasons: [], source: 'daemon' });
  const failed = verdictOf({ status: 'tripped', verdict: { passed: false, reasons: ['tripped: torsion_torque_limit at tick 1234 (value 3.02)'] } });
  assert.equal(failed.status, 'fail');
  assert.match(failed.reasons[0], /torsion_torque_limit/);
  assert.equal(verdictOf({ status: 'running', verdict: null }).status, 'pending');
  assert.deepEqual(timingWarningsOf({ warnings: [{ code: 'timing_degraded', message: '669 overruns, worst wake-up 14.9 ms' }] }), ['669 overruns, worst wake-up 14.9 ms']);
  assert.deepEqual(timingWarningsOf({ warnings: [] }), []);
});

test('ke_sweep points are cut where the recorded experiment time restarts', () => {
  assert.deepEqual(splitPoints([0, 1, 2, 0, 1, 2, 0, 1]), [[0, 3], [3, 6], [6, 8]]);
  assert.deepEqual(splitPoints([0, 1]), [[0, 2]]);
});

test('contacts begin above theta_c and end below theta_c - hysteresis', () => {
  const t = [0, 1, 2, 3, 4, 5, 6];
  const th = [0, 0.021, 0.0199999, 0.02001, 0.019, 0.0201, 0.0201];
  assert.deepEqual(contactInstants(t, th, 0.02, 2e-5), [{ start_s: 1, end_s: 4 }, { start_s: 5, end_s: null }]);
});

test('the FRF fit is 1/J_m at high frequency and has its notch at omega_a', () => {
  const id = { omega_a_rad_s: 285, omega_r_rad_s: 340, Jm_kgm2: 1.4e-4, zeta_zero: 0.02, zeta_pole: 0.035 };
  const f = frfFit(id, [1e6, 285, 340]);
  assert.ok(Math.abs(f.mag_db[0] - 20 * Math.log10(1 / 1.4e-4)) < 0.01);
  assert.ok(f.mag_db[1] < f.mag_db[0] - 10, 'a notch at omega_a');
  assert.ok(f.mag_db[2] > f.mag_db[0] + 10, 'a peak at omega_r');
  assert.equal(frfFit({ omega_a_rad_s: 1 }, [1]), null);
});

test('the step response of 1/(1 + s/a) from its frequency response is 1 - exp(-a t)', () => {
  const a = 100;
  const w = [];
  for (let k = 0; k <= 3000; k++) w.push(10 ** (-1 + (6 * k) / 3000));
  const mag = w.map((x) => -10 * Math.log10(1 + (x / a) ** 2));
  const ph = w.map((x) => (-Math.atan(x / a) * 180) / Math.PI);
  const t = [0.001, 0.01, 0.02, 0.05];
  const s = stepFromFrequencyResponse(w, mag, ph, t);
  t.forEach((tt, i) => assert.ok(Math.abs(s[i] - (1 - Math.exp(-a * tt))) < 0.01, `t=${tt}: ${s[i]}`));
});

test('bus warnings are told apart from timing warnings', () => {
  const e = { warnings: [{ code: 'timing_degraded', message: '3 overruns' }, { code: 'bus_degraded', message: 'bus degraded: 40 missing and 0 late feedback frames' }] };
  assert.deepEqual(timingWarningsOf(e), ['3 overruns']);
  assert.deepEqual(busWarningsOf(e), ['bus degraded: 40 missing and 0 late feedback frames']);
  assert.deepEqual(busWarningsOf({ warnings: [] }), []);
});

test('bus health rows: none for a rig without a bus, trouble marked, units converted', () => {
  assert.equal(busHealthRows(null), null);
  assert.equal(busHealthRows(undefined), null);
  const clean = { periods: 351, complete_periods: 351, frames_sent: 1071, frames_received: 1755, missing_frames: 0, late_frames: 0, send_failures: 0, error_frames: 0, bus_state_end: 'error_active', bus_state_worst: 'error_active', tx_error_counter_max: 0, rx_error_counter_max: 0, bus_load: 0.4375, bitrate_bit_s: 1e6 };
  const rows = busHealthRows(clean);
  assert.equal(rows.length, 14);
  assert.ok(rows.every((r) => !r.bad));
  const by = Object.fromEntries(rows.map((r) => [r.key, r]));
  assert.equal(by.frames_sent.value, 1071);
  assert.equal(by.frames_sent.unit, 'frames');
  assert.equal(by.bus_load.value, 43.75);
  assert.equal(by.bus_load.unit, '%');
  assert.equal(by.bitrate_bit_s.value, 1000);
  assert.equal(by.bitrate_bit_s.unit, 'kbit/s');
  const bad = busHealthRows({ ...clean, complete_periods: 340, missing_frames: 44, bus_state_worst: 'error_passive', tx_error_counter_max: null });
  const b = Object.fromEntries(bad.map((r) => [r.key, r]));
  assert.equal(b.missing_frames.bad, true);
  assert.equal(b.complete_periods.bad, true);
  assert.equal(b.bus_state_worst.bad, true);
  assert.equal(b.bus_state_end.bad, false);
  assert.equal(b.late_frames.bad, false);
  assert.equal(b.tx_error_counter_max.value, null); // since start: not known
});
