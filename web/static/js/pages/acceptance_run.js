// One acceptance battery, live: its verdict (as loud as a run's: ERROR, FAIL and an interrupted
// battery are never shown as a pass), per test a table of its measurements (value with unit,
// limits, verdict, reason) as they arrive over the stream ({"type": "acceptance", "id",
// "record"}), polled when the stream is down, the test's plots once it ends, and the
// certificate, the report and the joint's history.

import { get, post, errorBox } from '../api.js';
import { h, replace, badge, throttle } from '../dom.js';
import { bus, state } from '../store.js';
import { createPlot, mergeX, COLORS } from '../plots.js';
import { fmt, fmtTime } from '../units.js';
import { batteryModel, countsText, limitText, marginalText, mergeRecord, mergeRecords, plotSeries, TERMINAL_STATES, valueText } from '../acceptance_model.js';
import { canOperate, certificateActions, verdictEl } from '../acceptance_ui.js';

const TEST_STATE_LABEL = { pending: 'waiting', running: 'running…', done: 'done', gate_failed: 'GATE FAILED', error: 'ERROR', not_run: 'not run', incomplete: 'INCOMPLETE' };

function kv(rows, testid) {
  return h('table', { class: 'kv', 'data-testid': testid }, h('tbody', {},
    rows.filter(Boolean).map(([k, v]) => h('tr', {}, h('th', { scope: 'row' }, k), h('td', {}, v ?? '—')))));
}


export default {
  title: 'Acceptance',
  async mount(root, { match }) {
    const id = Number(match[1]);
    const offs = [];
    const head = h('div', { class: 'page-head' });
    const errors = h('div');
    const verdictBox = h('div');
    const summaryBox = h('div');
    const testsBox = h('div', { 'data-testid': 'acceptance-tests' });
    const liveNote = h('span', { class: 'muted', 'data-testid': 'live-source', 'aria-live': 'polite' });
    root.append(head, errors, verdictBox,
      h('section', { class: 'card', 'aria-labelledby': 'as-h' }, h('h2', { id: 'as-h' }, 'Summary'), summaryBox),
      h('div', { class: 'row', style: 'margin-top:1rem' }, h('h2', { style: 'margin:0' }, 'Tests'), liveNote),
      testsBox);

    let summary = null;
    let records = [];
    const plots = new Map(); // test -> [plot]
    const plotBoxes = new Map();
    const onError = (e) => errors.append(errorBox(e));

    const renderHead = () => {
      const actions = [];
      const can = canOperate() !== false;
      if (can && summary.state === 'queued' && summary.experiment_id) {
        actions.push(h('button', { type: 'button', class: 'danger', 'data-testid': 'acceptance-cancel',
          onclick: () => post(`/experiments/${summary.experiment_id}/cancel`).then(reload, onError) }, 'Cancel'));
      }
      if (can && summary.state === 'running' && summary.experiment_id) {
        actions.push(h('button', { type: 'button', class: 'danger', 'data-testid': 'acceptance-abort',
          onclick: () => post(`/experiments/${summary.experiment_id}/abort`).then(reload, onError) }, 'Abort'));
      }
      if (summary.state !== 'queued') actions.push(...certificateActions(summary, onError));
      actions.push(h('a', { class: 'button', href: `#/acceptance/joint/${encodeURIComponent(summary.serial)}`, 'data-testid': 'history-link' }, `History of ${summary.serial}`));
      replace(head, h('h1', {}, `Acceptance #${id}: ${summary.serial}`), badge(summary.state, 'acceptance-state'), ...actions);
    };

    const render = () => {
      const m = batteryModel(summary, records);
      renderHead();
      const hl = m.headline;
      replace(verdictBox, h('section', { class: 'card acc-verdict', 'data-cls': hl.cls, 'aria-labelledby': 'av-h', 'data-testid': 'acceptance-verdict' },
        h('div', { class: 'headline' },
          h('h2', { id: 'av-h', style: 'margin:0' }, 'Battery verdict'),
          h('span', { class: `badge badge-${hl.cls} badge-big`, 'data-testid': 'battery-verdict', 'data-state': hl.state, 'data-verdict': m.verdict ?? '' }, hl.label),
          h('span', { 'data-testid': 'battery-counts' }, countsText(m.counts))),
        h('p', { 'data-testid': 'battery-text', style: 'margin:0.4rem 0 0' }, hl.text),
        summary.message ? h('p', { class: 'muted', 'data-testid': 'battery-message' }, summary.message) : null,
        m.problems.length ? h('ul', { class: 'problems', 'data-testid': 'battery-problems' }, m.problems.map((p) => h('li', {}, p))) : null));
      const hd = m.header;
      replace(summaryBox, kv([
        ['Joint', h('a', { href: `#/acceptance/joint/${encodeURIComponent(summary.serial)}` }, summary.serial)],
        ['Recipe', `${summary.recipe?.name ?? '—'} v${summary.recipe?.version ?? '?'}`],
        ['Recipe SHA-256', h('code', { 'data-testid': 'recipe-hash' }, summary.recipe?.hash ?? hd?.recipe?.sha256 ?? '—')],
        hd?.recipe?.controller ? ['Controller', h('code', {}, hd.recipe.controller)] : null,
        ['Calibration', summary.calibration_version === null || summary.calibration_version === undefined ? '—' : `v${summary.calibration_version}`],
        hd ? ['Profile', `${hd.profile?.name ?? '—'}`] : null,
        hd ? ['Software', hd.software_version] : null,
        summary.experiment_id ? ['Experiment', h('a', { href: `#/results/${summary.experiment_id}` }, `#${summary.experiment_id}`)] : null,
        ['Submitted', fmtTime(summary.submitted_at)],
        ['Started', fmtTime(summary.started_at)],
        ['Finished', fmtTime(summary.finished_at)],
        m.final ? ['Time', `${fmt(m.final.sim_time_s)} s simulated in ${fmt(m.final.wall_time_s)} s`] : null,
      ], 'acceptance-summary'));

      // Tests: a card each, rebuilt as records arrive; plots made once per ended test and kept.
      for (const box of plotBoxes.values()) box.remove();
      replace(testsBox, m.tests.length ? m.tests.map((t, i) => {
        const st = t.state;
        const card = h('section', { class: 'card acc-test', 'data-testid': `test-${t.name}`, 'data-state': st, 'data-verdict': t.verdict ?? '', 'aria-labelledby': `t-${t.name}` },
          h('div', { class: 'test-head' },
            h('h3', { id: `t-${t.name}` }, `${i + 1}. ${t.name}`),
            t.gate ? h('span', { class: 'badge badge-queued', title: 'A failed gate stops the battery' }, 'gate') : null,
            h('span', { class: `badge badge-${st === 'done' ? 'done' : st}`, 'data-testid': `test-state-${t.name}`, 'data-state': st }, TEST_STATE_LABEL[st] ?? st),
            t.verdict ? verdictEl(t.verdict, `test-verdict-${t.name}`) : null,
            t.end ? h('span', { class: 'muted' }, `${fmt(t.end.sim_time_s)} s simulated, ${fmt(t.end.wall_time_s)} s wall`) : null),
          t.error ? h('div', { class: 'error-box', role: 'alert', 'data-testid': `test-error-${t.name}` },
            h('div', { class: 'msg' }, h('strong', {}, 'This test could not run: '), t.error.reason,
              t.error.trip ? ` — trip ${t.error.trip.reason} at tick ${t.error.trip.tick}${t.error.trip.value !== null && t.error.trip.value !== undefined ? ` (value ${fmt(t.error.trip.value)})` : ''}` : '',
              t.error.aborted ? ' — aborted' : '', '. The joint was left safe; the battery is ERROR.')) : null,
          st === 'gate_failed' ? h('div', { class: 'error-box', role: 'alert' }, h('div', { class: 'msg' }, h('strong', {}, 'Gate failed: '), 'the battery stopped after this test.')) : null,
          st === 'incomplete' ? h('div', { class: 'error-box', role: 'alert' }, h('div', { class: 'msg' }, h('strong', {}, 'Incomplete: '), 'the battery ended while this test ran; its measurements so far are kept.')) : null,
          t.measurements.length ? h('div', { class: 'table-wrap' }, h('table', { class: 'compact', 'data-testid': `measurements-${t.name}` },
            h('thead', {}, h('tr', {}, ['Measurement', 'Value', 'Limits', 'Verdict', 'Reason'].map((c) => h('th', { scope: 'col', class: c === 'Value' || c === 'Limits' ? 'num' : null }, c)))),
            h('tbody', {}, t.measurements.map((x) => {
              const v = String(x.verdict || '').toUpperCase();
              return h('tr', { 'data-testid': `measurement-${t.name}-${x.name}`, 'data-verdict': v },
                h('th', { scope: 'row' }, h('code', {}, x.name)),
                h('td', { class: 'num', 'data-testid': 'm-value' }, valueText(x.value, x.unit)),
                h('td', { class: 'num', title: marginalText(x) || null }, limitText(x)),
                h('td', {}, verdictEl(x.verdict, `m-verdict-${x.name}`)),
                h('td', { class: 'reason' }, x.reason, x.detail ? h('span', { class: 'detail' }, x.detail) : null));
            })))) : h('p', { class: 'empty' }, st === 'pending' ? 'Waiting for its turn.' : st === 'running' ? 'Running: no measurement yet.' : st === 'not_run' ? 'Not run.' : 'No measurements.'));
        if (t.end?.record === 'test' && Array.isArray(t.end.plots) && t.end.plots.length) {
          if (!plotBoxes.has(t.name)) {
            const box = h('div', { class: 'acc-plots', 'data-testid': `test-plots-${t.name}` });
            plotBoxes.set(t.name, box);
            card.append(box);
            const made = [];
            for (const p of t.end.plots) {
              const ps = plotSeries(p);
              if (!ps) {
                box.append(h('p', { class: 'muted', 'data-testid': `plot-elsewhere-${p.id}` }, `${p.title}: drawn in the certificate.`));
                continue;
              }
              const { x, ys } = mergeX(ps.series.map((s) => ({ x: s.x, y: s.y })));
              made.push(createPlot(box, { title: p.title, xLabel: p.x_label, yLabel: p.y_label, logX: /frequency/i.test(p.x_label) && x[0] > 0,
                series: ps.series.map((s, k) => ({ label: s.name, color: COLORS[k % COLORS.length], points: ps.points || x.length < 40 })),
                data: [x, ...ys], height: 220, testid: `plot-${p.id}` }));
            }
            plots.set(t.name, made);
          } else {
            card.append(plotBoxes.get(t.name));
          }
        }
        return card;
      }) : h('p', { class: 'empty' }, summary.state === 'queued' ? 'Queued: the tests appear here as the battery runs.' : 'No report records yet.'));
      liveNote.textContent = TERMINAL_STATES.has(summary.state) ? `${records.length} records.`
        : state.wsStatus === 'open' ? `Live over the stream · ${records.length} records so far.` : `Stream down: polled every 2 s · ${records.length} records so far.`;
      root.dataset.state = summary.state;
      root.dataset.verdict = m.verdict ?? '';
    };
    const renderSoon = throttle(render, 150);

    async function reload() {
      try {
        const a = await get(`/acceptance/${id}`);
        const { records: recs, ...rest } = a;
        summary = rest;
        records = mergeRecords(records, Array.isArray(recs) ? recs : []);
        render();
        root.dataset.ready = 'true';
      } catch (e) {
        replace(errors, errorBox(e));
      }
    }

    await reload();
    offs.push(bus.on('acceptance', (msg) => {
      if (msg?.id !== id || !summary) return;
      if (msg.record && typeof msg.record === 'object') {
        records = mergeRecord(records, msg.record);
        if (summary.state === 'queued') summary = { ...summary, state: 'running' };
        renderSoon();
      }
      if (typeof msg.state === 'string') {
        summary = { ...summary, state: msg.state, verdict: msg.verdict ?? summary.verdict };
        renderSoon();
        reload(); // the times and the counts; at the end, every record
      }
    }));
    offs.push(bus.on('ws-status', () => summary && renderSoon()), bus.on('role', () => summary && renderSoon()));
    let lastPoll = Date.now();
    const poll = setInterval(() => {
      if (!summary || TERMINAL_STATES.has(summary.state)) return;
      if (state.wsStatus !== 'open' || Date.now() - lastPoll > 10000) { lastPoll = Date.now(); reload(); }
    }, 2000);
    return () => {
      clearInterval(poll);
      offs.forEach((off) => off());
      for (const list of plots.values()) list.forEach((p) => p.destroy());
    };
  },
};
