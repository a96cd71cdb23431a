// The running experiment's progress (the stream's timing messages carry it, API.md "Progress"):
// a <progress> bar with "point k of N · elapsed 1.2 s of 3.0 s · 1.8 s remaining". Until the first
// timing message, it is estimated from the experiment's `started_at` and its plan's duration.

import { h } from './dom.js';
import { state } from './store.js';
import { fmt } from './units.js';

/** The progress text of `p` ({point, points, elapsed_s, duration_s, remaining_s}). */
export function progressText(p) {
  const parts = [];
  if (p.points > 1) parts.push(`point ${p.point} of ${p.points}`);
  parts.push(`elapsed ${fmt(p.elapsed_s, 3)} s of ${fmt(p.duration_s, 3)} s`);
  parts.push(`${fmt(p.remaining_s, 3)} s remaining`);
  return parts.join(' · ');
}

/**
 * The progress of a running experiment `e` ({id, type, plan, started_at}) estimated from its
 * `started_at` and its plan's duration, for when no timing message has come yet: the wall clock
 * since the start, so a daemon that runs faster than real time (--pace fast) finishes sooner.
 * {experiment, point, points, elapsed_s, duration_s, remaining_s, estimated: true}, or null when
 * `e` has no valid start time or duration. `now`: ms since the epoch.
 */
export function progressFromStart(e, now = Date.now()) {
  const started = typeof e?.started_at === 'string' ? Date.parse(e.started_at) : NaN;
  const perPoint = Number(e?.plan?.duration_s);
  if (!Number.isFinite(started) || !(perPoint > 0)) return null;
  const points = e.type === 'ke_sweep' && Array.isArray(e.plan?.points) && e.plan.points.length > 0 ? e.plan.points.length : 1;
  const duration = perPoint * points;
  const elapsed = Math.min(duration, Math.max(0, (now - started) / 1000));
  return {
    experiment: e.id,
    point: Math.min(points, Math.floor(elapsed / perPoint) + 1),
    points,
    elapsed_s: elapsed,
    duration_s: duration,
    remaining_s: duration - elapsed,
    estimated: true,
  };
}

/** The progress of experiment `id`: the stream's, else estimated from `e`'s start; or null. */
export function progressOf(id, e, now = Date.now()) {
  const p = state.progress;
  if (p && p.experiment === id && p.duration_s > 0) return p;
  return e && e.id === id ? progressFromStart(e, now) : null;
}

/** The progress line of experiment `id` (`e`: its record, for the fallback to `started_at`), or a
 *  note that it is not known yet. */
export function progressLine(id, e = null) {
  const p = progressOf(id, e);
  if (!p) {
    return h('span', { class: 'muted', 'data-testid': `progress-${id}`, 'data-state': 'unknown' }, 'progress: waiting for the stream');
  }
  return h('span', { class: 'progress-line', 'data-testid': `progress-${id}`, 'data-state': p.estimated ? 'estimated' : 'known' },
    h('progress', { max: String(p.duration_s), value: String(p.elapsed_s), 'aria-label': `Experiment ${id} progress` }),
    h('span', {}, progressText(p)),
    p.estimated ? h('span', { class: 'muted', title: 'No timing message from the daemon yet: from the experiment\u2019s start time and its plan\u2019s duration' }, ' (estimated from the start time)') : null);
}
