// One experiment: summary, metrics, time plots of its samples (decimated to a few thousand
// points), its Bode plot (measured vs analytic vs the ideal 1/J_ln, coherence) and an overlay
// of a second experiment on the same channels.

import { get, post, errorBox, token, API, ApiError } from '../api.js';
import { h, replace, badge } from '../dom.js';
import { bus } from '../store.js';
import { createPlot, bodePlot, mergeX, COLORS, DASH } from '../plots.js';
import { controllerOf } from '../plan.js';
import { fmt, fmtTime, labelOf, nameOf, unitOf, symbolOf, responseLabel, responseUnit } from '../units.js';

const TERMINAL = new Set(['completed', 'failed', 'tripped', 'cancelled', 'interrupted']);
const DEFAULT_CHANNELS = ['tau_s_Nm', 'omega_l_rad_s', 'a_l_rad_s2', 'iq_A', 'tau_d_Nm'];
const TARGET_POINTS = 3000;

/** How many samples a run recorded: run.samples where the server gives it (the dev mock), else
 *  estimated from the plan's duration and the run's period (jointrigd's run has no count);
 *  null when neither is known. */
function sampleCount(e) {
  const r = e.run;
  if (!r) return null;
  if (typeof r.samples === 'number') return r.samples;
  const d = e.plan?.duration_s;
  return typeof d === 'number' && r.period_s > 0 ? Math.round(d / r.period_s) + 1 : null;
}

/** GET samples with a decimation that leaves about TARGET_POINTS per channel. */
async function loadSamples(e) {
  const n = sampleCount(e) ?? 0;
  const decimate = Math.max(1, Math.ceil(n / TARGET_POINTS));
  return get(`/experiments/${e.id}/samples`, { decimate });
}

function kv(rows, testid) {
  return h('table', { class: 'kv', 'data-testid': testid }, h('tbody', {},
    rows.filter(Boolean).map(([k, v]) => h('tr', {}, h('th', { scope: 'row' }, k), h('td', {}, v ?? '—')))));
}

function metricsTable(m) {
  const entries = Object.entries(m || {}).filter(([k]) => k !== 'type');
  if (!entries.length) return h('p', { class: 'empty', 'data-testid': 'metrics-table' }, 'No metrics (the run did not complete).');
  return h('table', { 'data-testid': 'metrics-table' },
    h('thead', {}, h('tr', {}, h('th', { scope: 'col' }, 'Metric'), h('th', { scope: 'col', class: 'num' }, 'Value'), h('th', { scope: 'col' }, 'Unit'), h('th', { scope: 'col' }, 'Key'))),
    h('tbody', {}, entries.map(([k, v]) => h('tr', { 'data-testid': `metric-${k}` },
      h('th', { scope: 'row' }, nameOf(k)), h('td', { class: 'num' }, fmt(v)), h('td', {}, unitOf(k) || '—'), h('td', {}, h('code', {}, k))))));
}

async function downloadCsv(id) {
  const res = await fetch(`${API}/experiments/${id}/samples?format=csv`, {
    headers: token.get() ? { Authorization: `Bearer ${token.get()}` } : {},
  });
  if (!res.ok) {
    let err = null;
    try { err = (await res.json()).error; } catch { /* not JSON */ }
    throw new ApiError(res.status, err?.code || `http_${res.status}`, err?.message || res.statusText, err?.field ?? null);
  }
  const url = URL.createObjectURL(await res.blob());
  const a = h('a', { href: url, download: `jointrig-experiment-${id}.csv` });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

export default {
  title: 'Experiment',
  async mount(root, { match, query }, app) {
    const id = Number(match[1]);
    const offs = [];
    const cleanup = [];
    let compareId = query.get('compare') ? Number(query.get('compare')) : null;

    const head = h('div', { class: 'page-head' });
    const errors = h('div');
    const summary = h('div');
    const metricsBox = h('div');
    const planBox = h('details', {}, h('summary', {}, 'Plan (JSON)'));
    const picker = h('fieldset', { class: 'channel-picker', 'data-testid': 'channel-picker' }, h('legend', {}, 'Channels'));
    const compareIn = h('input', { id: 'compare-id', type: 'number', min: 1, step: 1, style: 'width:7rem', 'data-testid': 'overlay-id' });
    const compareInfo = h('span', { class: 'muted', 'data-testid': 'overlay-info', 'aria-live': 'polite' });
    const timeBox = h('div', { 'data-testid': 'time-plots' });
    const bodeBox = h('div');
    const identBox = h('div');

    root.append(head, errors,
      h('div', { class: 'grid grid-2' },
        h('section', { class: 'card', 'aria-labelledby': 'sum-h' }, h('h2', { id: 'sum-h' }, 'Summary'), summary, planBox),
        h('section', { class: 'card', 'aria-labelledby': 'met-h' }, h('h2', { id: 'met-h' }, 'Metrics'), metricsBox)),
      h('section', { class: 'card', 'aria-labelledby': 'ts-h', style: 'margin-top:1rem' },
        h('h2', { id: 'ts-h' }, 'Time plots'),
        h('form', { class: 'toolbar', onsubmit: (ev) => { ev.preventDefault(); setCompare(compareIn.value ? Number(compareIn.value) : null); } },
          h('label', { for: 'compare-id' }, 'Overlay experiment #', compareIn),
          h('button', { type: 'submit', 'data-testid': 'overlay-apply' }, 'Overlay'),
          h('button', { type: 'button', 'data-testid': 'overlay-clear', onclick: () => { compareIn.value = ''; setCompare(null); } }, 'Clear overlay'),
          compareInfo),
        picker, timeBox),
      h('section', { class: 'card', 'aria-labelledby': 'bode-h', style: 'margin-top:1rem' },
        h('h2', { id: 'bode-h' }, 'Frequency response'), bodeBox, identBox));

    let exp = null;
    let samples = null;
    let frf = null;
    let frfReason = null; // why there is no FRF (the daemon's 409 message)
    let other = null; // {exp, samples, frf}
    const selected = new Set();

    const renderHead = () => {
      const actions = [];
      actions.push(h('button', { type: 'button', 'data-testid': 'rerun', onclick: async () => {
        try { const n = await post(`/experiments/${id}/rerun`); app.navigate(`/results/${n.id}`); } catch (e) { errors.append(errorBox(e)); }
      } }, 'Rerun'));
      if (exp.status === 'queued') {
        actions.push(h('button', { type: 'button', class: 'danger', 'data-testid': 'run-cancel', onclick: () => post(`/experiments/${id}/cancel`).then(reload, (e) => errors.append(errorBox(e))) }, 'Cancel'));
      }
      if (exp.status === 'running') {
        actions.push(h('button', { type: 'button', class: 'danger', 'data-testid': 'run-abort', onclick: () => post(`/experiments/${id}/abort`).then(reload, (e) => errors.append(errorBox(e))) }, 'Abort'));
      }
      if (exp.run) {
        actions.push(h('button', { type: 'button', 'data-testid': 'download-csv', onclick: () => downloadCsv(id).catch((e) => errors.append(errorBox(e))) }, 'Download CSV'));
      }
      replace(head, h('h1', {}, `Experiment #${id}: ${exp.type}`), badge(exp.status, 'run-status'), ...actions);
    };

    const renderSummary = () => {
      const r = exp.run;
      replace(summary, kv([
        ['Name', exp.plan?.name || '—'],
        ['Controller', h('code', {}, controllerOf(exp.plan))],
        ['Submitted by', exp.submitted_by],
        ['Created', fmtTime(exp.created_at)],
        ['Started', fmtTime(exp.started_at)],
        ['Finished', fmtTime(exp.finished_at)],
        exp.queue_position !== null && exp.queue_position !== undefined ? ['Queue position', String(exp.queue_position)] : null,
        exp.trip ? ['Trip', h('span', { 'data-testid': 'run-trip' }, `${exp.trip.reason ?? '?'} at tick ${exp.trip.tick ?? '?'}${exp.trip.detail ? ` — ${exp.trip.detail}` : ''}`)] : null,
        exp.error ? ['Error', h('span', { 'data-testid': 'run-error' }, exp.error)] : null,
        r ? ['Profile', r.profile] : null,
        r ? ['Seed', String(r.seed)] : null,
        r ? ['Software', r.software_version] : null,
        r ? ['Period [µs]', `${fmt(r.period_s * 1e6)} (${fmt(1 / r.period_s / 1000)} kHz)`] : null,
        r && typeof r.samples === 'number' ? ['Samples', `${fmt(r.samples)} (${fmt(r.samples * r.period_s)} s)`] : null,
      ], 'run-summary'),
      r && r.gains && Object.keys(r.gains).length ? h('details', { open: true }, h('summary', {}, 'Designed gains'),
        h('table', { class: 'kv', 'data-testid': 'run-gains' }, h('tbody', {}, Object.entries(r.gains).map(([k, v]) =>
          h('tr', {}, h('th', { scope: 'row' }, h('code', {}, k), unitOf(k) ? h('span', { class: 'unit' }, ` [${unitOf(k)}]`) : null), h('td', { class: 'num' }, fmt(v))))))) : null);
      replace(planBox, h('summary', {}, 'Plan (JSON)'), h('pre', { class: 'mono', 'data-testid': 'run-plan' }, JSON.stringify(exp.plan, null, 2)));
      replace(metricsBox, metricsTable(exp.metrics));
    };

    const plots = [];
    const renderTimePlots = () => {
      plots.splice(0).forEach((p) => p.destroy());
      timeBox.replaceChildren();
      if (!samples) return;
      const chans = [...selected].filter((c) => samples.channels[c]);
      if (!chans.length) { timeBox.append(h('p', { class: 'empty' }, 'Choose a channel above.')); return; }
      for (const c of chans) {
        const series = [{ label: `#${id} ${labelOf(c)}`, color: COLORS[0] }];
        const list = [{ x: samples.t_s, y: samples.channels[c] }];
        if (other?.samples?.channels?.[c]) {
          series.push({ label: `#${other.exp.id} ${labelOf(c)}`, color: COLORS[1], dash: DASH.overlay });
          list.push({ x: other.samples.t_s, y: other.samples.channels[c] });
        }
        const m = mergeX(list);
        plots.push(createPlot(timeBox, { title: labelOf(c), xLabel: 'Time t [s]', yLabel: `${symbolOf(c)}${unitOf(c) ? ` [${unitOf(c)}]` : ''}`, series,
          data: [m.x, ...m.ys], height: 220, syncKey: `run-${id}`, testid: `time-plot-${c}` }));
      }
    };

    const renderPicker = () => {
      replace(picker, h('legend', {}, `Channels (every ${samples ? samples.decimate : '?'}th sample${typeof exp.run?.samples === 'number' ? ` of ${fmt(exp.run.samples)}` : ''})`),
        Object.keys(samples?.channels || {}).map((c) => {
          const cb = h('input', { type: 'checkbox', checked: selected.has(c), 'data-testid': `channel-${c}`,
            onchange: () => { if (cb.checked) selected.add(c); else selected.delete(c); renderTimePlots(); } });
          return h('label', {}, cb, ` ${labelOf(c)}`);
        }));
    };

    let bode = null;
    const renderBode = () => {
      bode?.destroy();
      bode = null;
      bodeBox.replaceChildren();
      identBox.replaceChildren();
      if (!frf) {
        bodeBox.append(h('p', { class: 'empty', 'data-testid': 'bode-none' }, frfReason || 'No frequency response for this experiment.'));
        return;
      }
      const curves = [
        { label: `measured #${id}`, w: frf.w_rad_s, mag_db: frf.measured.mag_db, phase_deg: frf.measured.phase_deg, color: COLORS[0] },
      ];
      if (frf.analytic) curves.push({ label: 'analytic', w: frf.w_rad_s, mag_db: frf.analytic.mag_db, phase_deg: frf.analytic.phase_deg, color: COLORS[2], dash: DASH.analytic, width: 2 });
      const coherence = frf.measured.coherence ? [{ label: `γ² #${id}`, w: frf.w_rad_s, values: frf.measured.coherence, color: COLORS[0] }] : [];
      if (other?.frf) {
        curves.push({ label: `measured #${other.exp.id}`, w: other.frf.w_rad_s, mag_db: other.frf.measured.mag_db, phase_deg: other.frf.measured.phase_deg, color: COLORS[1], dash: DASH.overlay });
        if (other.frf.measured.coherence) coherence.push({ label: `γ² #${other.exp.id}`, w: other.frf.w_rad_s, values: other.frf.measured.coherence, color: COLORS[1], dash: DASH.overlay });
      }
      // jointrigd's response is G_bf = a_l / tau_l^ext, its input and output named in words.
      const gbf = /^tau_l\^ext/.test(frf.input || '');
      bodeBox.append(h('p', { class: 'muted', 'data-testid': 'bode-caption' }, `From ${frf.input} to ${frf.output}; magnitude in dB${gbf ? ' re 1 (rad/s²)/(N·m)' : responseUnit(frf.input, frf.output)}. Solid: measured (H1); ${frf.analytic ? `dashed: analytic${frf.analytic_model ? ` (${frf.analytic_model})` : ''}; ` : `no analytic curve for this run${frf.analytic_model ? ` (${frf.analytic_model.replace(/^none: /, '')})` : ''}; `}dotted: ideal 1/J`, h('sub', {}, 'ln'), ` = ${fmt(frf.ideal_mag_db)} dB.`));
      bode = bodePlot(bodeBox, { curves, idealDb: frf.ideal_mag_db, idealLabel: 'ideal 1/J_ln', coherence, magLabel: gbf ? '|G_bf| [dB]' : responseLabel(frf.input, frf.output), testid: 'bode-plot' });
      if (frf.identified && Object.keys(frf.identified).length) {
        identBox.append(h('h3', {}, 'Identified from the measurement'), h('table', { class: 'kv', 'data-testid': 'frf-identified' }, h('tbody', {},
          Object.entries(frf.identified).map(([k, v]) => h('tr', {}, h('th', { scope: 'row' }, h('code', {}, k), unitOf(k) ? h('span', { class: 'unit' }, ` [${unitOf(k)}]`) : null), h('td', { class: 'num' }, fmt(v)))))));
      }
    };

    const loadFrf = async (e) => {
      try {
        return { frf: await get(`/experiments/${e.id}/frf`), reason: null };
      } catch (err) {
        if (err instanceof ApiError && (err.status === 409 || err.status === 404)) return { frf: null, reason: err.message };
        throw err;
      }
    };

    async function setCompare(otherId) {
      compareId = otherId;
      const q = otherId ? `?compare=${otherId}` : '';
      history.replaceState(null, '', `#/results/${id}${q}`);
      other = null;
      compareInfo.textContent = '';
      if (otherId) {
        try {
          compareInfo.textContent = `loading #${otherId}…`;
          const oe = await get(`/experiments/${otherId}`);
          const os = oe.run ? await loadSamples(oe) : null;
          const of = oe.run ? (await loadFrf(oe)).frf : null;
          other = { exp: oe, samples: os, frf: of };
          compareInfo.textContent = `overlaid: #${oe.id} ${oe.type} (${oe.status})${os ? '' : ', no samples'}`;
          compareIn.value = String(otherId);
        } catch (err) {
          compareInfo.textContent = '';
          errors.append(errorBox(err));
        }
      }
      renderTimePlots();
      renderBode();
    }

    let loadedData = false;
    async function reload() {
      try {
        exp = await get(`/experiments/${id}`);
      } catch (e) {
        replace(head, h('h1', {}, `Experiment #${id}`));
        errors.append(errorBox(e));
        return;
      }
      renderHead();
      renderSummary();
      if (!TERMINAL.has(exp.status)) {
        if (!loadedData) {
          timeBox.replaceChildren(h('p', { class: 'empty', 'data-testid': 'run-waiting' }, `The experiment is ${exp.status}; its plots appear here when it has finished. The Rig page shows it live.`));
          bodeBox.replaceChildren(h('p', { class: 'empty' }, `The experiment is ${exp.status}.`));
        }
        return;
      }
      if (loadedData) return;
      loadedData = true;
      if (exp.run && (sampleCount(exp) ?? 1) > 0) {
        try {
          samples = await loadSamples(exp);
          const chans = Object.keys(samples.channels);
          for (const c of DEFAULT_CHANNELS) if (chans.includes(c)) selected.add(c);
          if (!selected.size) chans.slice(0, 4).forEach((c) => selected.add(c));
          renderPicker();
        } catch (e) {
          errors.append(errorBox(e));
        }
      } else {
        timeBox.replaceChildren(h('p', { class: 'empty' }, 'No samples were recorded.'));
      }
      if (exp.run) {
        try { ({ frf, reason: frfReason } = await loadFrf(exp)); } catch (e) { errors.append(errorBox(e)); }
      }
      if (compareId) await setCompare(compareId);
      else { renderTimePlots(); renderBode(); }
    }

    await reload();
    offs.push(bus.on('queue', (m) => { if (m.id === id || m.queue?.running === id) reload(); }));
    const poll = setInterval(() => { if (exp && !TERMINAL.has(exp.status)) reload(); }, 2000);
    cleanup.push(() => clearInterval(poll));

    return () => {
      offs.forEach((off) => off());
      cleanup.forEach((c) => c());
      plots.forEach((p) => p.destroy());
      bode?.destroy();
    };
  },
};
