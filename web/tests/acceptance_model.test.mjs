// Unit tests of static/js/acceptance_model.js against real report records: the fixtures are
// `jointrig accept` reports (plots thinned to 12 points) of a nominal joint (PASS), one with
// friction +50 % (FAIL) and one with a 0.5 N m torque-sensor offset (the self-check gate fails:
// ERROR), made by
//   jointrig accept --serial SN-0001 --recipe rigs/recipes/default.toml --out DIR
//   (--profile with [sim.defects] friction_scale = 1.5 / torque_offset_Nm = 0.5).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

import {
  batteryModel, calibrationState, checkCalibration, checkJoint, countsText, fieldFor, fmtUnit, fmtZ,
  goldenText, historyTable, isDate, limitText, marginalText, mergeRecord, mergeRecords, normVerdict,
  parseSerials, plotSeries, valueText, verdictBadge, worstVerdict, zLevel,
} from '../static/js/acceptance_model.js';

const HERE = dirname(fileURLToPath(import.meta.url));
const report = (name) => readFileSync(join(HERE, 'fixtures', `acceptance_${name}.ndjson`), 'utf8')
  .split('\n').filter(Boolean).map((l) => JSON.parse(l));
const nominal = report('nominal');
const friction = report('friction');
const gate = report('gate');
const summary = (state, verdict, extra = {}) => ({ id: 7, serial: 'SN-0001', state, verdict, recipe: { name: 'default', version: '1', hash: 'bae1' }, ...extra });

test('verdicts: normalised, ranked, and coloured as the dashboard colours them', () => {
  assert.equal(normVerdict('pass'), 'PASS');
  assert.equal(normVerdict(null), null);
  assert.equal(worstVerdict(['pass', 'MARGINAL', null, 'pass']), 'MARGINAL');
  assert.equal(worstVerdict(['pass', 'fail', 'marginal']), 'FAIL');
  assert.equal(worstVerdict(['fail', 'error']), 'ERROR');
  assert.equal(worstVerdict(['pass', 'bogus']), 'ERROR', 'an unknown verdict is not a pass');
  assert.equal(worstVerdict([]), null);
  assert.deepEqual(verdictBadge('pass'), { label: 'PASS', cls: 'completed', state: 'pass' });
  assert.equal(verdictBadge('FAIL').cls, 'failed');
  assert.equal(verdictBadge('marginal').cls, 'marginal');
  assert.equal(verdictBadge('error').cls, 'error');
  assert.equal(verdictBadge(null).label, 'no verdict');
});

test('units, values and limits as a page writes them', () => {
  assert.equal(fmtUnit('N m'), 'N·m');
  assert.equal(fmtUnit('kg m^2'), 'kg·m²');
  assert.equal(fmtUnit('N m s/rad'), 'N·m·s/rad');
  assert.equal(fmtUnit(''), '');
  const kt = nominal.find((r) => r.name === 'kt_Nm_A');
  assert.equal(valueText(kt.value, kt.unit), '0.49 N·m/A');
  assert.equal(valueText(null, 'N m'), 'not measured');
  assert.equal(limitText(kt), '0.4655 … 0.5145 N·m/A');
  assert.equal(marginalText(kt), 'marginal within 0.005 N·m/A of a limit');
  const noise = nominal.find((r) => r.name === 'torque_noise_rms_Nm');
  assert.equal(limitText(noise), '≤ 0.03 N·m');
  const coh = nominal.find((r) => r.name === 'frf_coherence');
  assert.equal(limitText(coh), '≥ 0.9');
  assert.equal(limitText({ unit: 'A', low: null, high: null }), 'no limits');
  assert.equal(marginalText({ unit: 'A', marginal: null }), '');
});

test('calibration state: past due is loud, due soon is said, none and nonsense too', () => {
  const cal = (due) => ({ version: 1, due_on: due });
  assert.equal(calibrationState(null, '2026-12-22').state, 'none');
  const past = calibrationState(cal('2026-12-01'), '2026-12-22');
  assert.equal(past.state, 'past_due');
  assert.equal(past.days, -21);
  assert.match(past.text, /PAST DUE since 2026-12-01 \(21 days ago\)/);
  assert.equal(calibrationState(cal('2026-12-21'), '2026-12-22').text.includes('(1 day ago)'), true);
  assert.equal(calibrationState(cal('2026-12-22'), '2026-12-22').state, 'due_today');
  assert.equal(calibrationState(cal('2027-01-10'), '2026-12-22').state, 'due_soon');
  assert.equal(calibrationState(cal('2027-06-30'), '2026-12-22').state, 'ok');
  assert.equal(calibrationState(cal('2027-02-30'), '2026-12-22').state, 'invalid');
  // Across a year boundary and a leap day.
  assert.equal(calibrationState(cal('2028-03-01'), '2028-02-28').days, 2);
});

test('the joint and calibration forms are checked with the API\u2019s field names', () => {
  assert.equal(isDate('2026-02-28'), true);
  assert.equal(isDate('2026-02-29'), false);
  assert.equal(isDate('26-02-01'), false);
  const good = { serial: 'SN-0001', variant: 'default', profile: 'default', firmware_version: '1.2.3',
    calibration: { sensor_serial: 'TS-9', calibrated_on: '2026-12-01', due_on: '2027-12-01', scale: '1.0', offset_Nm: '-0.01' } };
  const ok = checkJoint(good);
  assert.deepEqual(ok.errors, []);
  assert.deepEqual(ok.value.calibration, { sensor_serial: 'TS-9', calibrated_on: '2026-12-01', due_on: '2027-12-01', scale: 1, offset_Nm: -0.01 });
  const bad = checkJoint({ ...good, serial: 'a b', variant: ' ', calibration: { ...good.calibration, due_on: '2026-11-30', scale: '0', offset_Nm: 'x' } });
  assert.deepEqual(bad.errors.map((e) => e.field), ['variant', 'serial', 'calibration.due_on', 'calibration.offset_Nm', 'calibration.scale']);
  assert.match(bad.errors.find((e) => e.field === 'calibration.due_on').message, /before the calibration date/);
  const cal = checkCalibration({ sensor_serial: '', calibrated_on: '2026-13-01', due_on: '', scale: '', offset_Nm: '0' });
  assert.deepEqual(cal.errors.map((e) => e.field), ['sensor_serial', 'calibrated_on', 'due_on', 'scale']);
});

test('an API error lands at the field it names', () => {
  const joint = ['serial', 'variant', 'profile', 'firmware_version', 'calibration.sensor_serial', 'calibration.due_on', 'calibration.scale'];
  assert.equal(fieldFor('serial', joint), 'serial');
  assert.equal(fieldFor('calibration.due_on', joint), 'calibration.due_on');
  assert.equal(fieldFor('due_on', joint), 'calibration.due_on');
  assert.equal(fieldFor('body.scale', joint), 'calibration.scale');
  const calForm = ['sensor_serial', 'calibrated_on', 'due_on', 'scale', 'offset_Nm'];
  assert.equal(fieldFor('calibration.due_on', calForm), 'due_on');
  assert.equal(fieldFor('recipe', calForm), null);
  assert.equal(fieldFor(null, calForm), null);
});

test('a nominal battery: every test done, PASS, counts as the report counts them', () => {
  const b = batteryModel(summary('finished', 'PASS'), nominal);
  assert.deepEqual(b.tests.map((t) => t.name), ['self_check', 'kt', 'breakaway', 'friction', 'torque_twist', 'frf']);
  assert.ok(b.tests.every((t) => t.state === 'done' && t.verdict === 'PASS'));
  assert.equal(b.tests[0].gate, true);
  assert.equal(b.verdict, 'PASS');
  assert.equal(b.headline.label, 'PASS');
  assert.equal(b.headline.cls, 'completed');
  const final = nominal.find((r) => r.record === 'verdict');
  assert.deepEqual({ pass: b.counts.pass, marginal: b.counts.marginal, fail: b.counts.fail }, final.counts);
  assert.deepEqual(b.problems, []);
  assert.equal(b.complete, true);
  assert.equal(countsText(b.counts), '24 pass · 0 marginal · 0 fail · 0 error');
});

test('friction +50 %: FAIL on the friction and breakaway tests only', () => {
  const b = batteryModel(summary('finished', 'FAIL'), friction);
  assert.equal(b.verdict, 'FAIL');
  assert.equal(b.headline.cls, 'failed');
  const failed = b.tests.filter((t) => t.verdict === 'FAIL').map((t) => t.name);
  assert.deepEqual(failed, ['breakaway', 'friction']);
  assert.ok(b.problems.some((p) => /coulomb_Nm/.test(p)), b.problems.join(' | '));
});

test('a failed gate stops the battery: ERROR, the rest not run', () => {
  const b = batteryModel(summary('finished', 'ERROR'), gate);
  assert.equal(b.verdict, 'ERROR');
  assert.equal(b.headline.label, 'ERROR');
  assert.equal(b.headline.cls, 'error');
  assert.equal(b.tests[0].state, 'gate_failed');
  assert.equal(b.tests[0].verdict, 'FAIL');
  assert.deepEqual(b.tests.slice(1).map((t) => t.state), ['not_run', 'not_run', 'not_run', 'not_run', 'not_run']);
  assert.ok(b.problems.some((p) => /Gate self_check failed/.test(p)));
});

test('a verdict never lies: a milder daemon verdict than the records is overruled and said', () => {
  const b = batteryModel(summary('finished', 'PASS'), friction);
  assert.equal(b.verdict, 'FAIL');
  assert.match(b.problems[0], /milder than its records show \(FAIL\)/);
  // Finished, but the verdict record is missing: not a pass.
  const cut = nominal.filter((r) => r.record !== 'verdict');
  const c = batteryModel(summary('finished', null), cut);
  assert.equal(c.verdict, 'ERROR');
  assert.equal(c.complete, false);
});

test('live: records arrive one by one; the running test, pending tests, FAIL so far', () => {
  let recs = [];
  const upTo = (n) => { for (const r of friction.slice(recs.length, n)) recs = mergeRecord(recs, r); };
  upTo(1);
  let b = batteryModel(summary('running', null), recs);
  assert.equal(b.headline.label, 'RUNNING');
  assert.ok(b.tests.every((t) => t.state === 'pending'));
  upTo(3); // two self_check measurements
  b = batteryModel(summary('running', null), recs);
  assert.equal(b.tests[0].state, 'running');
  assert.equal(b.tests[0].measurements.length, 2);
  assert.equal(b.tests[1].state, 'pending');
  const firstFail = friction.findIndex((r) => r.verdict === 'fail');
  upTo(firstFail + 1);
  b = batteryModel(summary('running', null), recs);
  assert.equal(b.headline.label, 'FAIL so far');
  assert.equal(b.headline.cls, 'failed');
  // The same record from a poll and from the stream counts once.
  const n = recs.length;
  recs = mergeRecords(recs, friction.slice(0, firstFail + 1));
  assert.equal(recs.length, n);
  recs = mergeRecord(recs, { ...recs[1], value: 1 });
  assert.equal(recs.length, n);
  assert.equal(recs[1].value, 1);
});

test('interrupted (kill -9) and cancelled batteries are never a pass, with the partial report', () => {
  const partial = nominal.slice(0, 9); // header, self_check (3 + end), kt (3 + end)
  const b = batteryModel(summary('interrupted', null), partial);
  assert.equal(b.verdict, null);
  assert.equal(b.headline.label, 'INTERRUPTED');
  assert.equal(b.headline.cls, 'error');
  assert.match(b.headline.text, /2 of 6 tests finished; the partial report is kept/);
  assert.deepEqual(b.tests.map((t) => t.state), ['done', 'done', 'not_run', 'not_run', 'not_run', 'not_run']);
  // Killed in the middle of a test: that test is incomplete, an ERROR.
  const mid = nominal.slice(0, 7);
  const m = batteryModel(summary('interrupted', 'ERROR'), mid);
  assert.equal(m.tests[1].state, 'incomplete');
  assert.equal(m.headline.label, 'INTERRUPTED · ERROR');
  const c = batteryModel(summary('cancelled', null), []);
  assert.equal(c.headline.label, 'CANCELLED');
  assert.equal(c.headline.cls, 'cancelled');
  assert.match(c.headline.text, /No test ran/);
  assert.equal(batteryModel(summary('queued', null), []).headline.label, 'QUEUED');
});

test('a test that errored (a trip) is named with its trip, and the battery is ERROR', () => {
  const recs = [...nominal.slice(0, 5), { record: 'test_error', test: 'kt', reason: 'the supervisor tripped', trip: { reason: 'current_limit', tick: 1234, value: 12.5 }, aborted: false, wall_time_s: 0.1, sim_time_s: 1 }];
  const b = batteryModel(summary('finished', 'ERROR'), recs);
  assert.equal(b.tests[1].state, 'error');
  assert.equal(b.verdict, 'ERROR');
  assert.match(b.problems.join(' | '), /Test kt could not run: the supervisor tripped \(trip current_limit at tick 1234, value 12\.5\)/);
});

test('history: batteries newest first, measurements as rows, the golden spread and z', () => {
  const h = {
    serial: 'SN-0002',
    acceptances: [
      { id: 3, verdict: 'PASS', measurements: [{ name: 'kt_Nm_A', unit: 'N m/A', value: 0.49, verdict: 'pass', golden_z: 0.5 }] },
      { id: 9, verdict: 'FAIL', measurements: [{ name: 'kt_Nm_A', unit: 'N m/A', value: 0.44, verdict: 'fail', golden_z: -25 }, { name: 'coulomb_Nm', unit: 'N m', value: 0.015, verdict: 'fail', golden_z: null }] },
    ],
    golden: { serials: ['G1', 'G2'], measurements: { kt_Nm_A: { n: 2, mean: 0.49, sd: 0.002, min: 0.488, max: 0.492 }, coulomb_Nm: { n: 2, mean: 0.01, sd: 0, min: 0.01, max: 0.01 } } },
  };
  const t = historyTable(h);
  assert.deepEqual(t.batteries.map((b) => b.id), [9, 3]);
  assert.deepEqual(t.rows.map((r) => r.name), ['kt_Nm_A', 'coulomb_Nm']);
  assert.equal(t.rows[1].cells[1], null, 'battery 3 has no coulomb_Nm');
  assert.equal(t.rows[0].cells[0].value, 0.44);
  assert.equal(goldenText(t.rows[0].golden, t.rows[0].unit), '0.49 ± 0.002 N·m/A (n 2)');
  assert.deepEqual(t.goldenSerials, ['G1', 'G2']);
  assert.equal(fmtZ(0.5), '+0.50 σ');
  assert.equal(fmtZ(-25), '−25.00 σ');
  assert.equal(fmtZ(null), 'sd 0');
  assert.deepEqual([zLevel(1.9), zLevel(-2.5), zLevel(4), zLevel(null)], ['ok', 'warn', 'far', 'none']);
  assert.deepEqual(historyTable({ acceptances: [], golden: null }).rows, []);
  assert.deepEqual(parseSerials(' G1, G2;G3  G1 '), ['G1', 'G2', 'G3']);
});

test('report plots: functions of x as they are, short unordered sets sorted as points, loops left out', () => {
  const plotOf = (test, id) => nominal.find((r) => r.record === 'test' && r.test === test).plots.find((p) => p.id === id);
  const self = plotSeries(plotOf('self_check', 'self_check'));
  assert.equal(self.points, false);
  assert.deepEqual(self.series[0].x, plotOf('self_check', 'self_check').series[0].x);
  const kt = plotSeries(plotOf('kt', 'kt'));
  assert.equal(kt.points, true);
  for (const s of kt.series) assert.ok(s.x.every((v, i) => i === 0 || v >= s.x[i - 1]), `${s.name} sorted`);
  // Sorting keeps each (x, y) pair together.
  const raw = plotOf('kt', 'kt').series[0];
  const pairs = new Set(raw.x.map((x, i) => `${x}:${raw.y[i]}`));
  assert.ok(kt.series[0].x.every((x, i) => pairs.has(`${x}:${kt.series[0].y[i]}`)));
  const loop = { id: 'torque_twist', series: [{ name: 'loop', x: Array.from({ length: 3000 }, (_, i) => Math.sin(i / 300)), y: Array.from({ length: 3000 }, (_, i) => Math.sin(i / 300 + 0.1)) }] };
  assert.equal(plotSeries(loop), null);
  assert.equal(plotSeries({ series: [] }), null);
  assert.equal(plotSeries({ series: [{ name: 'a', x: [1, 2], y: [1] }] }), null);
});
