// Unit tests of static/js/progress.js: the running experiment's progress comes from the stream's
// timing messages, and falls back to the experiment's started_at until the first one arrives.
import { test } from 'node:test';
import assert from 'node:assert/strict';

import { progressFromStart, progressOf, progressText } from '../static/js/progress.js';
import { state } from '../static/js/store.js';

const t0 = Date.parse('2026-12-22T03:00:00Z');
const step = { id: 7, type: 'step', started_at: '2026-12-22T03:00:00Z', plan: { duration_s: 3 } };
const sweep = { id: 8, type: 'ke_sweep', started_at: '2026-12-22T03:00:00Z', plan: { duration_s: 2, points: [{}, {}, {}] } };

test('without a timing message, progress is estimated from started_at and the plan duration', () => {
  state.progress = null;
  const p = progressOf(7, step, t0 + 1200);
  assert.equal(p.estimated, true);
  assert.equal(p.experiment, 7);
  assert.equal(p.points, 1);
  assert.equal(p.point, 1);
  assert.ok(Math.abs(p.elapsed_s - 1.2) < 1e-9);
  assert.equal(p.duration_s, 3);
  assert.ok(Math.abs(p.remaining_s - 1.8) < 1e-9);
  assert.equal(progressText(p), 'elapsed 1.2 s of 3 s · 1.8 s remaining');
});

test('a ke_sweep estimate counts its points, each the plan duration long', () => {
  state.progress = null;
  const p = progressFromStart(sweep, t0 + 4500);
  assert.equal(p.points, 3);
  assert.equal(p.point, 3);
  assert.equal(p.duration_s, 6);
  assert.ok(Math.abs(p.remaining_s - 1.5) < 1e-9);
  assert.match(progressText(p), /^point 3 of 3 · /);
});

test('the estimate stays within the run: before its start and after its duration', () => {
  assert.equal(progressFromStart(step, t0 - 5000).elapsed_s, 0);
  const late = progressFromStart(sweep, t0 + 60000);
  assert.equal(late.elapsed_s, 6);
  assert.equal(late.remaining_s, 0);
  assert.equal(late.point, 3);
});

test('a timing message wins over the estimate, for its own experiment only', () => {
  state.progress = { experiment: 7, point: 1, points: 1, elapsed_s: 0.5, duration_s: 3, remaining_s: 2.5 };
  assert.equal(progressOf(7, step, t0 + 2000), state.progress);
  assert.equal(progressOf(8, sweep, t0 + 1000).estimated, true);
  state.progress = null;
});

test('no estimate without a start time or a duration', () => {
  state.progress = null;
  assert.equal(progressOf(7, null, t0), null);
  assert.equal(progressOf(7, { ...step, started_at: null }, t0), null);
  assert.equal(progressOf(7, { ...step, started_at: 'not a time' }, t0), null);
  assert.equal(progressOf(7, { ...step, plan: {} }, t0), null);
  assert.equal(progressOf(7, { ...step, id: 9 }, t0), null);
});
