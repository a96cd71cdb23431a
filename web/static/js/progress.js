// The running experiment's progress (the stream's timing messages carry it, API.md "Progress"):
// a <progress> bar with "point k of N · elapsed 1.2 s of 3.0 s · 1.8 s remaining".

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

/** The progress line of experiment `id`, or a note that it is not known yet. */
export function progressLine(id) {
  const p = state.progress;
  if (!p || p.experiment !== id || !(p.duration_s > 0)) {
    return h('span', { class: 'muted', 'data-testid': `progress-${id}`, 'data-state': 'unknown' }, 'progress: waiting for the stream');
  }
  return h('span', { class: 'progress-line', 'data-testid': `progress-${id}`, 'data-state': 'known' },
    h('progress', { max: String(p.duration_s), value: String(p.elapsed_s), 'aria-label': `Experiment ${id} progress` }),
    h('span', {}, progressText(p)));
}
