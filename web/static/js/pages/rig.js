// Rig: live telemetry plots (rolling ~5 s), supervisor state, RT timing and bus health, profile
// summary.

import { get, showError } from '../api.js';
import { h, replace, badge } from '../dom.js';
import { bus, state, isFresh, sinceLastUpdate } from '../store.js';
import { progressLine } from '../progress.js';
import { busHealthTable } from '../bus_health.js';
import { createPlot, Ring, COLORS } from '../plots.js';
import { fmt, labelOf, unitOf, nameOf, symbolOf } from '../units.js';

const LIVE = ['tau_s_Nm', 'omega_l_rad_s', 'a_l_rad_s2', 'iq_A'];
const WINDOW_S = 5;

function timingTable(t, testid) {
  if (!t) return h('p', { class: 'empty', 'data-testid': testid }, 'no data yet');
  const row = (name, q) => h('tr', {},
    h('th', { scope: 'row' }, name),
    ['p50', 'p99', 'p999', 'max'].map((k) => h('td', { class: 'num' }, fmt(q?.[k], 3))));
  return h('table', { class: 'compact', 'data-testid': testid },
    h('thead', {}, h('tr', {}, h('th', { scope: 'col' }, ''), ['p50', 'p99', 'p99.9', 'max'].map((k) => h('th', { scope: 'col', class: 'num' }, `${k} [µs]`)))),
    h('tbody', {},
      row('Wake-up latency', t.wakeup_latency_us),
      row('Compute time', t.compute_us),
      h('tr', {}, h('th', { scope: 'row' }, 'Ticks'), h('td', { class: 'num', colspan: 4, 'data-testid': `${testid}-ticks` }, fmt(t.ticks))),
      h('tr', {}, h('th', { scope: 'row' }, 'Overruns'), h('td', { class: 'num', colspan: 4, 'data-testid': `${testid}-overruns` }, fmt(t.overruns)))));
}

function kvTable(obj, caption, testid) {
  return h('table', { class: 'kv', 'data-testid': testid },
    caption ? h('caption', {}, caption) : null,
    h('tbody', {}, Object.entries(obj || {}).map(([k, v]) => h('tr', {},
      h('th', { scope: 'row' }, h('code', {}, k), unitOf(k) ? h('span', { class: 'unit' }, ` [${unitOf(k)}]`) : null),
      h('td', { class: 'num' }, fmt(v))))));
}

export default {
  title: 'Rig',
  async mount(root) {
    const offs = [];
    const supBox = h('div', { 'data-testid': 'rig-supervisor' });
    const liveInfo = h('span', { class: 'muted', 'data-testid': 'live-experiment' });
    const progressBox = h('span', { 'data-testid': 'rig-progress' });
    const freezeBtn = h('button', { type: 'button', 'aria-pressed': 'false', 'data-testid': 'live-freeze' }, 'Freeze');
    const plotsEl = h('div', { class: 'plots-live', 'data-testid': 'live-plots' });
    const values = h('dl', { class: 'live-values', 'data-testid': 'live-values' });
    const timingNow = h('div');
    const timingLast = h('div');
    const busNow = h('div');
    const busLast = h('div');
    const profileBox = h('div', { 'data-testid': 'profile-summary' }, h('p', { class: 'empty' }, 'loading…'));

    root.append(
      h('div', { class: 'page-head' }, h('h1', {}, 'Rig')),
      h('div', { class: 'grid grid-rig' },
        h('section', { class: 'card', 'aria-labelledby': 'sup-h' }, h('h2', { id: 'sup-h' }, 'Safety supervisor'), supBox),
        h('section', { class: 'card', 'aria-labelledby': 'tim-h' }, h('h2', { id: 'tim-h' }, 'Real-time timing'),
          h('h3', {}, 'Since start (live)'), timingNow, h('h3', {}, 'Last run'), timingLast),
        h('section', { class: 'card', 'aria-labelledby': 'bus-h', 'data-testid': 'rig-bus-health' }, h('h2', { id: 'bus-h' }, 'Bus health'),
          h('h3', {}, 'Last run'), busLast, h('h3', {}, 'Since start'), busNow),
        h('section', { class: 'card', 'aria-labelledby': 'prof-h' }, h('h2', { id: 'prof-h' }, 'Profile'), profileBox)),
      h('section', { class: 'card', 'aria-labelledby': 'live-h', style: 'margin-top:1rem' },
        h('div', { class: 'row' }, h('h2', { id: 'live-h', style: 'margin:0' }, `Live telemetry (last ${WINDOW_S} s)`), liveInfo, progressBox, h('span', { class: 'spacer' }), freezeBtn),
        values, plotsEl));

    // ---- supervisor ----
    const renderSup = () => {
      const s = state.supervisor;
      if (!isFresh()) {
        replace(supBox, h('p', {}, h('span', { class: 'badge badge-unknown', 'data-testid': 'rig-supervisor-state', 'data-state': 'unknown' }, 'unknown')),
          h('p', { class: 'muted' }, `No answer from the daemon: last update ${sinceLastUpdate()} ago${s ? `, when it read ${s.state}${s.reason ? ` (${s.reason})` : ''}` : ''}.`));
        return;
      }
      if (!s) { replace(supBox, h('p', { class: 'empty' }, 'unknown')); return; }
      replace(supBox,
        h('p', {}, badge(s.state, 'rig-supervisor-state')),
        h('table', { class: 'kv' }, h('tbody', {},
          h('tr', {}, h('th', {}, 'Reason'), h('td', { 'data-testid': 'rig-supervisor-reason' }, s.reason ?? '—')),
          h('tr', {}, h('th', {}, 'Tick'), h('td', { class: 'num' }, s.tick ?? '—')),
          h('tr', {}, h('th', {}, 'Detail'), h('td', {}, s.detail ?? '—')))),
        s.state === 'tripped' ? h('p', { class: 'muted' }, 'Latched: cleared only by Reset (admin), not by starting another experiment.') : null);
    };
    renderSup();
    offs.push(bus.on('supervisor', renderSup), bus.on('health', renderSup));
    const supTimer = setInterval(renderSup, 1000);
    offs.push(() => clearInterval(supTimer));
    // The running experiment's record, for the progress estimate from its started_at until the
    // first timing message (fetched once per running experiment).
    let running = null;
    let fetching = null;
    const renderProgress = () => {
      const id = state.progress?.experiment ?? state.queue?.running ?? null;
      if (id === null || id === undefined) { progressBox.replaceChildren(); return; }
      if (state.progress?.experiment !== id && (running?.id !== id || !running.started_at) && fetching !== id) {
        fetching = id;
        get(`/experiments/${id}`).then((e) => { running = e; renderProgress(); }, () => {}).finally(() => { fetching = null; });
      }
      replace(progressBox, progressLine(id, running?.id === id ? running : null));
    };
    offs.push(bus.on('timing', renderProgress), bus.on('queue', renderProgress), bus.on('health', renderProgress));
    const progressTimer = setInterval(renderProgress, 1000);
    offs.push(() => clearInterval(progressTimer));
    renderProgress();

    // ---- timing ----
    const renderTimingNow = (t) => replace(timingNow, timingTable(t, 'timing-table'));
    let lastRun = null;
    renderTimingNow(state.timing);
    replace(timingLast, timingTable(null, 'timing-last-table'));
    offs.push(bus.on('timing', () => renderTimingNow(state.timing)));

    // ---- profile (and timing from /rig) ----
    const loadRig = async () => {
      try {
        const r = await get('/rig');
        const p = r.profile || {};
        replace(profileBox,
          h('table', { class: 'kv' }, h('tbody', {},
            h('tr', {}, h('th', {}, 'Name'), h('td', { 'data-testid': 'profile-name' }, p.name ?? '—')),
            h('tr', {}, h('th', {}, 'Description'), h('td', {}, p.description ?? '—')),
            h('tr', {}, h('th', {}, 'Control period ', h('span', { class: 'unit' }, '[µs]')), h('td', { class: 'num' },
              p.period_s ? `${fmt(p.period_s * 1e6)} (${fmt(1 / p.period_s / 1000)} kHz)` : '—')),
            h('tr', {}, h('th', {}, 'Pacing'), h('td', {}, r.mode ?? '—')))),
          h('details', {}, h('summary', {}, 'Plant parameters'), kvTable(p.plant, null, 'profile-plant')),
          h('details', { open: true }, h('summary', {}, 'Limits'), kvTable(p.limits, null, 'profile-limits')));
        if (!state.timing && r.timing?.since_start) renderTimingNow(r.timing.since_start);
        lastRun = r.timing?.last_run ?? null;
        replace(timingLast, timingTable(lastRun, 'timing-last-table'));
        // A rig without a bus has null in both; before the first run, last_run is null.
        const noBus = !r.timing?.since_start?.rig_health;
        replace(busLast, lastRun || noBus ? busHealthTable(lastRun?.rig_health ?? null, 'bus-last-table')
          : h('p', { class: 'empty', 'data-testid': 'bus-last-table' }, 'no run yet'));
        replace(busNow, busHealthTable(r.timing?.since_start?.rig_health ?? null, 'bus-now-table'));
      } catch (e) {
        replace(profileBox, h('p', { class: 'empty' }, 'not available'));
        showError(e);
      }
    };
    loadRig();
    offs.push(bus.on('queue', (m) => { if (m.event === 'finished') loadRig(); }));

    // ---- live plots ----
    const ring = new Ring(Math.ceil(WINDOW_S * 1000), LIVE); // room for up to 1 kHz telemetry
    const plots = LIVE.map((c, i) => createPlot(plotsEl, {
      title: labelOf(c), xLabel: 'Time t − now [s]', yLabel: `${symbolOf(c)} [${unitOf(c)}]`, height: 200, xRange: [-WINDOW_S, 0],
      series: [{ label: labelOf(c), color: COLORS[i] }], testid: `live-plot-${c}`,
    }));
    const valueEls = Object.fromEntries(LIVE.map((c) => [c, h('dd', { class: 'live-value', 'data-testid': `live-value-${c}` }, '—')]));
    replace(values, LIVE.map((c) => h('div', {}, h('dt', {}, `${nameOf(c)} [${unitOf(c)}]`), valueEls[c])));

    let frozen = false;
    let dirty = false;
    let lastExperiment;
    freezeBtn.addEventListener('click', () => {
      frozen = !frozen;
      freezeBtn.setAttribute('aria-pressed', String(frozen));
      freezeBtn.textContent = frozen ? 'Resume' : 'Freeze';
    });
    offs.push(bus.on('telemetry', (m) => {
      const n = Math.max(...LIVE.map((c) => m.channels?.[c]?.length ?? 0));
      const last = ring.lastT();
      // A daemon restart starts its clock again: drop the old window.
      if (last !== null && m.t_s < last - 1) ring.clear();
      for (let k = 0; k < n; k++) {
        const v = {};
        for (const c of LIVE) v[c] = m.channels?.[c]?.[k];
        ring.push(m.t_s + k * m.dt_s, v);
      }
      if (m.experiment !== lastExperiment) {
        lastExperiment = m.experiment;
        liveInfo.textContent = m.experiment ? `streaming experiment #${m.experiment}` : 'idle (no experiment running)';
      }
      dirty = true;
    }));
    let raf = 0;
    let lastDraw = 0;
    const draw = (ts) => {
      raf = requestAnimationFrame(draw);
      if (!dirty || frozen || ts - lastDraw < 50) return; // ~20 frames/s is plenty to read
      lastDraw = ts;
      dirty = false;
      LIVE.forEach((c, i) => {
        const [t, y] = ring.window(c);
        plots[i].setData([t, y]);
        valueEls[c].textContent = y.length ? fmt(y[y.length - 1], 3) : '—';
      });
    };
    raf = requestAnimationFrame(draw);

    return () => {
      cancelAnimationFrame(raf);
      offs.forEach((off) => off());
      plots.forEach((p) => p.destroy());
    };
  },
};
