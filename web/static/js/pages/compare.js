// Compare two or more experiments (#/compare?ids=1,2,3): verdicts and scalar metrics side by
// side, and their time plots overlaid, with the analysis prediction of each step run.

import { get, errorBox } from '../api.js';
import { h, replace, badge } from '../dom.js';
import { createPlot, mergeX, COLORS, DASH } from '../plots.js';
import { controllerOf } from '../plan.js';
import { fmt, labelOf, nameOf, symbolOf, unitOf } from '../units.js';
import { verdictOf } from '../result_model.js';
import { predictStep } from '../prediction.js';
import { loadSamples, scalarMetrics } from './run.js';

const DEFAULT = ['tau_s_Nm', 'omega_l_rad_s'];

export default {
  title: 'Compare',
  async mount(root, { query }) {
    const ids = [...new Set(String(query.get('ids') || '').split(',').map(Number).filter((n) => Number.isInteger(n) && n > 0))];
    const errors = h('div');
    const table = h('div', { 'data-testid': 'compare-metrics' });
    const picker = h('fieldset', { class: 'channel-picker', 'data-testid': 'compare-channels' }, h('legend', {}, 'Channels'));
    const plotsBox = h('div', { 'data-testid': 'compare-plots' });
    root.append(h('div', { class: 'page-head' }, h('h1', {}, `Compare ${ids.map((i) => `#${i}`).join(', ')}`)), errors,
      h('section', { class: 'card' }, h('h2', {}, 'Metrics side by side'), table),
      h('section', { class: 'card', style: 'margin-top:1rem' }, h('h2', {}, 'Time plots overlaid'), picker, plotsBox));
    if (ids.length < 2) { errors.append(errorBox({ message: 'pick two or more experiments on the Results page' })); return undefined; }

    const runs = [];
    for (const id of ids) {
      try {
        const e = await get(`/experiments/${id}`);
        const s = e.run ? await loadSamples(e, 2000) : null;
        let prediction = null;
        if (e.type === 'step' && s) {
          const out = s.channels[e.metrics?.output] ? e.metrics.output : 'tau_s_Nm';
          prediction = await predictStep(e, out, s.t_s).then((p) => ({ ...p, channel: out }), () => null);
        }
        runs.push({ e, s, prediction });
      } catch (err) {
        errors.append(errorBox(err));
      }
    }

    // ---- metrics ----
    const keys = [];
    for (const { e } of runs) for (const [k] of scalarMetrics(e.metrics)) if (!keys.includes(k)) keys.push(k);
    const cell = (e, k) => {
      const v = e.metrics?.[k];
      return v === undefined ? '' : typeof v === 'string' ? v : fmt(v);
    };
    replace(table, h('div', { class: 'table-wrap' }, h('table', { class: 'compact', 'data-testid': 'compare-table' },
      h('thead', {}, h('tr', {}, h('th', { scope: 'col' }, 'Metric'), h('th', { scope: 'col' }, 'Unit'),
        runs.map(({ e }) => h('th', { scope: 'col', class: 'num' }, h('a', { href: `#/results/${e.id}` }, `#${e.id}`))))),
      h('tbody', {},
        h('tr', {}, h('th', { scope: 'row' }, 'Type · controller'), h('td', {}), runs.map(({ e }) => h('td', { class: 'num' }, `${e.type} · ${controllerOf(e.plan)}`))),
        h('tr', {}, h('th', { scope: 'row' }, 'Status'), h('td', {}), runs.map(({ e }) => h('td', { class: 'num' }, badge(e.status)))),
        h('tr', {}, h('th', { scope: 'row' }, 'Verdict'), h('td', {}), runs.map(({ e }) => {
          const v = verdictOf(e);
          return h('td', { class: 'num', title: v.reasons.join('; ') }, v.status.toUpperCase());
        })),
        keys.map((k) => h('tr', { 'data-testid': `compare-row-${k}` }, h('th', { scope: 'row' }, nameOf(k)), h('td', {}, unitOf(k)),
          runs.map(({ e }) => h('td', { class: 'num' }, cell(e, k)))))))));

    // ---- plots ----
    const withSamples = runs.filter((r) => r.s);
    const chans = [...new Set(withSamples.flatMap((r) => Object.keys(r.s.channels)))].filter((c) => c !== 't_s');
    const selected = new Set(DEFAULT.filter((c) => chans.includes(c)));
    const plots = [];
    const draw = () => {
      plots.splice(0).forEach((p) => p.destroy());
      plotsBox.replaceChildren();
      for (const c of [...selected]) {
        const list = [];
        const series = [];
        withSamples.forEach((r, i) => {
          if (!r.s.channels[c]) return;
          list.push({ x: r.s.t_s, y: r.s.channels[c] });
          series.push({ label: `#${r.e.id} ${r.e.type} ${controllerOf(r.e.plan)}`, color: COLORS[i % COLORS.length], dash: i ? DASH.overlay : undefined });
          if (r.prediction?.y && r.prediction.channel === c) {
            list.push({ x: r.s.t_s, y: r.prediction.y });
            series.push({ label: `#${r.e.id} analysis prediction`, color: COLORS[i % COLORS.length], dash: DASH.analytic, width: 2 });
          }
        });
        if (!list.length) continue;
        const m = mergeX(list);
        plots.push(createPlot(plotsBox, { title: labelOf(c), xLabel: 'Time t [s]', yLabel: `${symbolOf(c)}${unitOf(c) ? ` [${unitOf(c)}]` : ''}`,
          series, data: [m.x, ...m.ys], height: 260, syncKey: 'compare', testid: `compare-plot-${c}` }));
      }
      if (!plots.length) plotsBox.append(h('p', { class: 'empty' }, 'Choose a channel above.'));
    };
    replace(picker, h('legend', {}, 'Channels'), chans.map((c) => {
      const cb = h('input', { type: 'checkbox', checked: selected.has(c), 'data-testid': `compare-channel-${c}`,
        onchange: () => { if (cb.checked) selected.add(c); else selected.delete(c); draw(); } });
      return h('label', {}, cb, ` ${labelOf(c)}`);
    }));
    draw();
    root.dataset.ready = 'true';
    return () => plots.forEach((p) => p.destroy());
  },
};
