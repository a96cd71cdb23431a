// One experiment: its verdict (reasons, expectations, trips, timing), summary and scalar
// metrics, the result of its type (step: output, reference and the analysis prediction;
// ke_sweep: one row per point and the points' responses overlaid; frf: the measured current ->
// motor-acceleration FRF, its fit, coherence and the identified parameters; backdrive: G_bf
// measured against analytic; contact: the contact instants), time plots of its samples
// (decimated to a few thousand points) and an overlay of another experiment. Plots download as
// PNG.

import { get, post, errorBox, token, API, ApiError } from '../api.js';
import { h, replace, badge } from '../dom.js';
import { bus } from '../store.js';
import { createPlot, bodePlot, mergeX, COLORS, DASH } from '../plots.js';
import { controllerOf } from '../plan.js';
import { fmt, fmtTime, labelOf, nameOf, unitOf, symbolOf, responseLabel, responseUnit, ordinal } from '../units.js';
import { verdictOf, expectationsOf, tripsOf, timingWarningsOf, busWarningsOf, pointProblem, splitPoints, contactInstants, frfFit } from '../result_model.js';
import { busHealthTable } from '../bus_health.js';
import { predictStep } from '../prediction.js';

const TERMINAL = new Set(['completed', 'failed', 'tripped', 'cancelled', 'interrupted']);
// The time plots shown first (the others are a click away): what the type is about.
const DEFAULT_CHANNELS = {
  backdrive: ['tau_s_Nm', 'a_l_rad_s2', 'tau_d_Nm'],
  frf: ['iq_A', 'omega_m_rad_s', 'tau_s_Nm'],
  contact: ['tau_s_Nm', 'omega_l_rad_s', 'iq_A'],
  other: ['tau_s_Nm', 'omega_l_rad_s', 'iq_A'],
};
const TARGET_POINTS = 3000;

/** How many samples a run recorded: run.samples, else estimated from the plan's duration. */
export function sampleCount(e) {
  const r = e.run;
  if (!r) return null;
  if (typeof r.samples === 'number') return r.samples;
  const d = e.plan?.duration_s;
  const n = Array.isArray(e.plan?.points) ? e.plan.points.length : 1;
  return typeof d === 'number' && r.period_s > 0 ? (Math.round(d / r.period_s) + 1) * n : null;
}

/** GET samples with a decimation that leaves about TARGET_POINTS per channel. */
export async function loadSamples(e, target = TARGET_POINTS) {
  const n = sampleCount(e) ?? 0;
  const decimate = Math.max(1, Math.ceil(n / target));
  return get(`/experiments/${e.id}/samples`, { decimate });
}

function kv(rows, testid) {
  return h('table', { class: 'kv', 'data-testid': testid }, h('tbody', {},
    rows.filter(Boolean).map(([k, v]) => h('tr', {}, h('th', { scope: 'row' }, k), h('td', {}, v ?? '—')))));
}

const withUnit = (v, unit) => (unit ? `${fmt(v)} ${unit}` : fmt(v));

/** The scalar metrics (numbers, booleans, short strings): arrays and objects have their own views. */
export function scalarMetrics(m) {
  return Object.entries(m || {}).filter(([k, v]) => k !== 'type' && (v === null || ['number', 'boolean', 'string'].includes(typeof v)));
}

function metricsTable(m) {
  const entries = scalarMetrics(m);
  if (!entries.length) return h('p', { class: 'empty', 'data-testid': 'metrics-table' }, m?.points ? 'Per point: see the points table below.' : 'No metrics (the run did not complete).');
  return h('div', { class: 'table-wrap' }, h('table', { 'data-testid': 'metrics-table' },
    h('thead', {}, h('tr', {}, h('th', { scope: 'col' }, 'Metric'), h('th', { scope: 'col', class: 'num' }, 'Value'), h('th', { scope: 'col' }, 'Unit'), h('th', { scope: 'col' }, 'Key'))),
    h('tbody', {}, entries.map(([k, v]) => h('tr', { 'data-testid': `metric-${k}` },
      h('th', { scope: 'row' }, nameOf(k)), h('td', { class: typeof v === 'string' ? 'text-value' : 'num' }, typeof v === 'string' ? v : fmt(v, /coherence/.test(k) ? 6 : 4)),
      h('td', {}, typeof v === 'number' ? unitOf(k) : ''), h('td', {}, h('code', {}, k)))))));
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

/** The verdict card: PASS/FAIL with its reasons, expectations, trips and timing. */
function verdictCard(e) {
  const v = verdictOf(e);
  const ex = expectationsOf(e);
  const trips = tripsOf(e);
  const warnings = timingWarningsOf(e);
  const busWarnings = busWarningsOf(e);
  const t = e.run?.timing;
  const label = v.status === 'pass' ? 'PASS' : v.status === 'fail' ? 'FAIL' : 'PENDING';
  const cls = v.status === 'pass' ? 'completed' : v.status === 'fail' ? 'failed' : 'queued';
  return h('section', { class: `card verdict verdict-${v.status}`, 'aria-labelledby': 'verdict-h', 'data-testid': 'verdict' },
    h('div', { class: 'row' }, h('h2', { id: 'verdict-h', style: 'margin:0' }, 'Verdict'),
      h('span', { class: `badge badge-${cls} badge-big`, 'data-testid': 'verdict-status', 'data-state': v.status }, label),
      v.source === 'page' && v.status !== 'pending' ? h('span', { class: 'muted' }, '(from the status, trips, points and expectations)') : null),
    v.reasons.length ? h('ul', { class: 'reasons', 'data-testid': 'verdict-reasons' }, v.reasons.map((r) => h('li', {}, r))) : null,
    trips.length ? h('div', { class: 'table-wrap' }, h('table', { class: 'compact', 'data-testid': 'trips-table' },
      h('caption', {}, 'Trips'),
      h('thead', {}, h('tr', {}, ['Point', 'Reason', 'Tick', 'Value', 'Detail'].map((c) => h('th', { scope: 'col' }, c)))),
      h('tbody', {}, trips.map((x) => h('tr', {},
        h('td', { class: 'num' }, x.point === null ? 'experiment' : String(x.point + 1)),
        h('td', { 'data-testid': 'trip-reason' }, h('code', {}, x.reason)),
        h('td', { class: 'num' }, x.tick === null ? '' : String(x.tick)),
        h('td', { class: 'num' }, x.value === null ? '' : fmt(x.value)),
        h('td', {}, x.detail ?? '')))))) : null,
    ex.length ? h('div', { class: 'table-wrap' }, h('table', { class: 'compact', 'data-testid': 'expectations-table' },
      h('caption', {}, 'Expectations'),
      h('thead', {}, h('tr', {}, ['Metric', 'Point', 'Value', 'Limit', 'Result', 'Why'].map((c) => h('th', { scope: 'col' }, c)))),
      h('tbody', {}, ex.map((x) => {
        const unit = x.unit ? unitOf('x', { x: x.unit }) : unitOf(x.metric);
        const limit = [x.min !== null ? `≥ ${withUnit(x.min, unit)}` : null, x.max !== null ? `≤ ${withUnit(x.max, unit)}` : null].filter(Boolean).join(', ');
        return h('tr', { 'data-testid': `expectation-${x.metric}` },
          h('th', { scope: 'row' }, h('code', {}, x.metric)),
          h('td', { class: 'num' }, x.point === null ? '' : String(x.point + 1)),
          h('td', { class: 'num' }, x.value === null ? 'not measured' : withUnit(x.value, unit)),
          h('td', { class: 'num' }, limit),
          h('td', {}, h('span', { class: `badge badge-${x.passed ? (x.status === 'marginal' ? 'paused' : 'completed') : 'failed'}`, 'data-state': x.status }, x.status.toUpperCase())),
          h('td', {}, x.reason));
      })))) : null,
    warnings.length ? h('div', { class: 'warning-box', role: 'alert', 'data-testid': 'timing-warnings' },
      h('strong', {}, 'Timing degraded: '), warnings.join('; ')) : null,
    t ? h('p', { class: 'muted', 'data-testid': 'run-timing' },
      `Timing: ${fmt(t.overruns)} overrun${t.overruns === 1 ? '' : 's'} in ${fmt(t.ticks)} ticks, worst wake-up ${fmt(t.wakeup_latency_us?.max, 3)} µs (p99 ${fmt(t.wakeup_latency_us?.p99, 3)} µs), worst compute ${fmt(t.compute_us?.max, 3)} µs, ${fmt(t.dropped_frames ?? 0)} frames dropped.`) : null,
    busWarnings.length ? h('div', { class: 'warning-box', role: 'alert', 'data-testid': 'bus-warnings' },
      h('strong', {}, 'Bus degraded: '), busWarnings.map((w) => w.replace(/^bus degraded:\s*/i, '')).join('; ')) : null,
    t ? h('details', { 'data-testid': 'run-bus-health', open: busWarnings.length > 0 },
      h('summary', {}, 'Bus health over the run'), busHealthTable(t.rig_health ?? null, 'run-bus-table')) : null);
}

/** An acceptance battery runs as an experiment of type acceptance: its measurements, verdicts
 *  (MARGINAL too, which this page's PASS/FAIL cannot say) and certificate are on its page. */
function acceptanceNote(exp) {
  const link = h('span', { 'data-testid': 'acceptance-of-experiment' }, 'the acceptance page');
  get('/acceptance', { serial: exp.plan?.serial }).then((r) => {
    const a = (r?.acceptances || []).find((x) => x.experiment_id === exp.id);
    if (a) replace(link, h('a', { href: `#/acceptance/${a.id}` }, `acceptance #${a.id}`), ` (${a.state}${a.verdict ? `, ${a.verdict}` : ''})`);
  }, () => { /* the plain note stays */ });
  return h('div', { class: 'notice', role: 'note' }, h('div', { class: 'msg' },
    `This experiment is the acceptance battery of joint ${exp.plan?.serial ?? '?'} (recipe ${exp.plan?.recipe ?? '?'}): its measurements, their verdicts and the certificate are on `, link, '.'));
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
    const verdictBox = h('div');
    const summary = h('div');
    const metricsBox = h('div');
    const planBox = h('details', {}, h('summary', {}, 'Plan (JSON)'));
    const resultBox = h('div');
    const picker = h('fieldset', { class: 'channel-picker', 'data-testid': 'channel-picker' }, h('legend', {}, 'Channels'));
    const compareIn = h('input', { id: 'compare-id', type: 'number', min: 1, step: 1, style: 'width:7rem', 'data-testid': 'overlay-id' });
    const compareInfo = h('span', { class: 'muted', 'data-testid': 'overlay-info', 'aria-live': 'polite' });
    const timeBox = h('div', { 'data-testid': 'time-plots' });

    root.append(head, errors, verdictBox,
      h('div', { class: 'grid grid-2', style: 'margin-top:1rem' },
        h('section', { class: 'card', 'aria-labelledby': 'sum-h' }, h('h2', { id: 'sum-h' }, 'Summary'), summary, planBox),
        h('section', { class: 'card', 'aria-labelledby': 'met-h' }, h('h2', { id: 'met-h' }, 'Metrics'), metricsBox)),
      resultBox,
      h('section', { class: 'card', 'aria-labelledby': 'ts-h', style: 'margin-top:1rem' },
        h('h2', { id: 'ts-h' }, 'Time plots'),
        h('form', { class: 'toolbar', onsubmit: (ev) => { ev.preventDefault(); setCompare(compareIn.value ? Number(compareIn.value) : null); } },
          h('label', { for: 'compare-id' }, 'Overlay experiment #', compareIn),
          h('button', { type: 'submit', 'data-testid': 'overlay-apply' }, 'Overlay'),
          h('button', { type: 'button', 'data-testid': 'overlay-clear', onclick: () => { compareIn.value = ''; setCompare(null); } }, 'Clear overlay'),
          compareInfo),
        picker, timeBox));

    let exp = null;
    let units = {};
    let samples = null;
    let frf = null;
    let frfReason = null;
    let other = null; // {exp, samples}
    const selected = new Set();
    const plots = [];
    const resultPlots = [];

    const renderHead = () => {
      const actions = [];
      if (exp.type === 'acceptance') {
        // The daemon refuses to rerun a battery (409): a new one checks the calibration again.
        actions.push(h('a', { class: 'button', href: `#/acceptance?serial=${encodeURIComponent(exp.plan?.serial ?? '')}`, 'data-testid': 'acceptance-again' }, 'New acceptance of this joint'));
      } else {
        actions.push(h('button', { type: 'button', 'data-testid': 'rerun', onclick: async () => {
          try { const n = await post(`/experiments/${id}/rerun`); app.navigate(`/results/${n.id}`); } catch (e) { errors.append(errorBox(e)); }
        } }, 'Rerun'));
        actions.push(h('a', { class: 'button', href: `#/queue?from=${id}`, 'data-testid': 'edit-as-new' }, `Edit as new from #${id}`));
      }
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
      replace(verdictBox, exp.type === 'acceptance' ? acceptanceNote(exp) : null, verdictCard(exp));
      replace(summary, kv([
        ['Name', exp.plan?.name || '—'],
        ['Controller', h('code', {}, controllerOf(exp.plan))],
        ['Submitted by', exp.submitted_by],
        ['Created', fmtTime(exp.created_at)],
        ['Started', fmtTime(exp.started_at)],
        ['Finished', fmtTime(exp.finished_at)],
        exp.queue_position !== null && exp.queue_position !== undefined ? ['Queue position', String(exp.queue_position)] : null,
        exp.error ? ['Error', h('span', { 'data-testid': 'run-error' }, exp.error)] : null,
        r ? ['Profile', r.profile] : null,
        r ? ['Seed', String(r.seed)] : null,
        r ? ['Software', r.software_version] : null,
        r ? ['Period', `${fmt(r.period_s * 1e6)} µs (${fmt(1 / r.period_s / 1000)} kHz)`] : null,
        r && typeof r.samples === 'number' ? ['Samples', `${fmt(r.samples)} (${fmt(r.samples * r.period_s)} s)`] : null,
      ], 'run-summary'),
      r && r.gains && Object.keys(r.gains).length ? h('details', { open: true }, h('summary', {}, 'Designed gains'),
        h('table', { class: 'kv', 'data-testid': 'run-gains' }, h('tbody', {}, Object.entries(r.gains).map(([k, v]) =>
          h('tr', {}, h('th', { scope: 'row' }, h('code', {}, k), unitOf(k, units) ? h('span', { class: 'unit' }, ` [${unitOf(k, units)}]`) : null), h('td', { class: 'num' }, fmt(v))))))) : null);
      replace(planBox, h('summary', {}, 'Plan (JSON)'), h('pre', { class: 'mono', 'data-testid': 'run-plan' }, JSON.stringify(exp.plan, null, 2)));
      replace(metricsBox, exp.type === 'acceptance' && !exp.metrics
        ? h('p', { class: 'empty', 'data-testid': 'metrics-table' }, 'The battery’s measurements are on its acceptance page (above).')
        : metricsTable(exp.metrics));
    };

    // ---- the result of the experiment's type --------------------------------------------------
    const card = (title, testid, ...children) => h('section', { class: 'card', style: 'margin-top:1rem', 'aria-label': title, 'data-testid': testid },
      h('h2', {}, title), ...children);
    const col = (c) => samples?.channels?.[c] ?? null;
    const yLabelOf = (c) => `${symbolOf(c)}${unitOf(c) ? ` [${unitOf(c)}]` : ''}`;

    async function renderStep() {
      const m = exp.metrics || {};
      const out = col(m.output) ? m.output : 'tau_s_Nm';
      const y = col(out);
      const ref = col('ref');
      const note = h('p', { class: 'muted', 'data-testid': 'step-caption' });
      const box = h('div');
      resultBox.append(card('Step response', 'result-step', note, box));
      if (!y) { replace(note, 'No samples of the output were recorded.'); return; }
      const series = [{ label: `${labelOf(out)} #${id}`, color: COLORS[0] }];
      const data = [samples.t_s, y];
      if (ref) { series.push({ label: 'reference', color: '#000000', dash: DASH.ideal }); data.push(ref); }
      const p = await predictStep(exp, out, samples.t_s).catch((err) => ({ error: err.message }));
      if (p?.y) { series.push({ label: `analysis prediction (${p.model})`, color: COLORS[2], dash: DASH.analytic, width: 2 }); data.push(p.y); }
      replace(note, `Output ${out}${m.output && m.output !== out ? ` (the metrics read ${m.output}, which is derived, not recorded)` : ''}; `,
        ref ? 'dotted: the reference as the controller received it; ' : '',
        p?.y ? `dashed: the closed-loop response that POST /analysis/response predicts for this controller and plant (${p.model}).` : `no analysis prediction: ${p?.error || 'none'}.`);
      resultPlots.push(createPlot(box, { title: `Step response #${id}`, xLabel: 'Time t [s]', yLabel: yLabelOf(out), series, data, height: 300, testid: 'step-plot' }));
    }

    function renderKeSweep() {
      const points = Array.isArray(exp.metrics?.points) ? exp.metrics.points : [];
      const rows = points.map((p, i) => {
        const why = pointProblem(p);
        return h('tr', { 'data-testid': `point-${i}` },
          h('td', { class: 'num' }, String(i + 1)),
          h('td', { class: 'num' }, fmt(p.Ke_Nm_rad)),
          h('td', { class: 'num' }, fmt(p.Ken_Nm_rad)),
          h('td', { class: 'num' }, fmt(p.ratio ?? (p.Ke_Nm_rad / p.Ken_Nm_rad))),
          h('td', {}, p.stable === true ? 'yes' : p.stable === false ? h('strong', { class: 'bad' }, 'no') : 'not run'),
          h('td', { class: 'num' }, fmt(p.growth_rate_1_s)),
          h('td', { class: 'num' }, fmt(p.overshoot_pct)),
          h('td', { class: 'num' }, p.settling_time_s === null && p.stable !== null ? 'not settled' : fmt(p.settling_time_s)),
          h('td', {}, p.trip?.reason ? `${p.trip.reason} at tick ${p.trip.tick ?? '?'}${p.trip.value !== null && p.trip.value !== undefined ? ` (${fmt(p.trip.value)})` : ''}` : ''),
          h('td', {}, h('span', { class: `badge badge-${why ? 'failed' : 'completed'}`, 'data-testid': `point-verdict-${i}`, 'data-state': why ? 'fail' : 'pass' }, why ? 'FAIL' : 'PASS'),
            why ? h('span', { class: 'muted' }, ` ${why}`) : null));
      });
      const table = h('div', { class: 'table-wrap' }, h('table', { class: 'compact', 'data-testid': 'points-table' },
        h('thead', {}, h('tr', {}, ['#', 'K_e [N·m/rad]', 'K_en [N·m/rad]', 'K_e/K_en', 'Stable', 'Growth rate [1/s]', 'Overshoot [%]', 'Settling [s]', 'Trip', 'Verdict']
          .map((c) => h('th', { scope: 'col', class: /\[/.test(c) || c === '#' || c === 'K_e/K_en' ? 'num' : '' }, c)))),
        h('tbody', {}, rows)));
      const box = h('div');
      const output = points.find((p) => p?.output)?.output;
      const chan = col(output) ? output : 'tau_s_Nm';
      resultBox.append(card('Points', 'result-ke-sweep', table,
        h('p', { class: 'muted' }, `Growth rate: of the ${symbolOf('tau_s_Nm')} oscillation's envelope, negative when it decays. Responses overlaid: ${chan}${output && output !== chan ? ` (the metrics read ${output}, derived from τs and al, not recorded)` : ''}, each point's time from its own start.`), box));
      const t = col('t_s');
      const y = col(chan);
      if (!t || !y) { box.append(h('p', { class: 'empty' }, 'No samples to overlay.')); return; }
      const ranges = splitPoints(t);
      const list = ranges.map(([a, b]) => ({ x: t.slice(a, b), y: y.slice(a, b) }));
      const ref = col('ref');
      const series = ranges.map((_, i) => ({ label: `point ${i + 1}: K_e/K_en ${fmt(points[i]?.ratio)}`, color: COLORS[i % COLORS.length] }));
      if (ref && ranges.length) { list.push({ x: t.slice(...ranges[0]), y: ref.slice(...ranges[0]) }); series.push({ label: 'reference', color: '#000000', dash: DASH.ideal }); }
      const mm = mergeX(list);
      resultPlots.push(createPlot(box, { title: `Responses of the ${ranges.length} points`, xLabel: 'Time from the point\u2019s start [s]', yLabel: yLabelOf(chan), series, data: [mm.x, ...mm.ys], height: 320, testid: 'points-plot' }));
    }

    function renderFrf() {
      const m = exp.metrics || {};
      const box = h('div');
      const ident = h('div');
      resultBox.append(card('Frequency response', 'result-frf', box, ident));
      const f = Array.isArray(m.frequency_hz) ? m.frequency_hz : [];
      if (!f.length) { box.append(h('p', { class: 'empty', 'data-testid': 'bode-none' }, 'The run has no frequency response in its metrics.')); return; }
      const w = f.map((x) => 2 * Math.PI * x);
      const current = m.input === 'current';
      const curves = [{ label: `measured #${id} (H1)`, w, mag_db: m.magnitude_db, phase_deg: m.phase_deg, color: COLORS[0] }];
      const fit = m.identified ? frfFit(m.identification, w, m.input) : null;
      if (fit) curves.push({ label: 'two-inertia fit', w, mag_db: fit.mag_db, phase_deg: fit.phase_deg, color: COLORS[1], dash: DASH.analytic, width: 2 });
      const coherence = Array.isArray(m.coherence) ? [{ label: `γ² #${id}`, w, values: m.coherence, color: COLORS[0] }] : [];
      const id0 = m.identification || {};
      const markers = [id0.omega_a_rad_s ? { x: id0.omega_a_rad_s, label: 'ωa' } : null, id0.omega_r_rad_s ? { x: id0.omega_r_rad_s, label: 'ωr' } : null].filter(Boolean);
      box.append(h('p', { class: 'muted', 'data-testid': 'bode-caption' },
        `The response the experiment excites: ${current ? 'motor acceleration over motor torque, a_m / τ_m = a_m / (K_t i_q), from the current excitation' : 'a_l / τ_d, from the disturbance excitation'}, in dB re 1 1/(kg·m²), over the fit band ${fmt(f[0])}–${fmt(f[f.length - 1])} Hz; mean coherence ${fmt(m.mean_coherence, 6)}. `,
        fit ? 'Dashed: the fitted two-inertia model (rt_core/experiment/frf.hpp).' : m.identified ? '' : `Not identified: ${m.identification_error || 'no reason given'}.`));
      resultPlots.push(bodePlot(box, { curves, coherence, markers, magLabel: current ? '|a_m/τ_m| [dB]' : '|a_l/τ_d| [dB]', testid: 'bode-plot' }));
      if (m.identified) {
        const rows = [['omega_a_rad_s', 'Antiresonance ωa'], ['omega_r_rad_s', 'Resonance ωr'], ['Jm_kgm2', 'Motor inertia Jm'], ['Jl_kgm2', 'Load inertia Jl (load side, the actuator\u2019s rotor included)'], ['Ks_Nm_rad', 'Torsional stiffness Ks'], ['zeta_zero', 'Damping ratio of the zeros ζz'], ['zeta_pole', 'Damping ratio of the poles ζp']];
        ident.append(h('h3', {}, 'Identified from the measurement'), h('table', { class: 'compact', 'data-testid': 'frf-identified' },
          h('thead', {}, h('tr', {}, h('th', { scope: 'col' }, 'Parameter'), h('th', { scope: 'col', class: 'num' }, 'Value'), h('th', { scope: 'col' }, 'Unit'), h('th', { scope: 'col' }, 'Key'))),
          h('tbody', {}, rows.filter(([k]) => k in id0).map(([k, name]) => h('tr', { 'data-testid': `identified-${k}` },
            h('th', { scope: 'row' }, name), h('td', { class: 'num' }, fmt(id0[k])), h('td', {}, unitOf(k)), h('td', {}, h('code', {}, k)))))));
      }
    }

    function renderBackdrive() {
      const box = h('div');
      resultBox.append(card('Frequency response', 'result-backdrive', box));
      if (!frf) { box.append(h('p', { class: 'empty', 'data-testid': 'bode-none' }, frfReason || 'No frequency response for this experiment.')); return; }
      const curves = [{ label: `measured #${id}`, w: frf.w_rad_s, mag_db: frf.measured.mag_db, phase_deg: frf.measured.phase_deg, color: COLORS[0] }];
      if (frf.analytic) curves.push({ label: 'analytic', w: frf.w_rad_s, mag_db: frf.analytic.mag_db, phase_deg: frf.analytic.phase_deg, color: COLORS[2], dash: DASH.analytic, width: 2 });
      const coherence = frf.measured.coherence ? [{ label: `γ² #${id}`, w: frf.w_rad_s, values: frf.measured.coherence, color: COLORS[0] }] : [];
      const gbf = /^tau_l\^ext/.test(frf.input || '');
      box.append(h('p', { class: 'muted', 'data-testid': 'bode-caption' }, `From ${frf.input} to ${frf.output}; magnitude in dB${gbf ? ' re 1 (rad/s²)/(N·m)' : responseUnit(frf.input, frf.output)}. Solid: measured (H1); ${frf.analytic ? `dashed: analytic${frf.analytic_model ? ` (${frf.analytic_model})` : ''}; ` : `no analytic curve for this run${frf.analytic_model ? ` (${frf.analytic_model.replace(/^none: /, '')})` : ''}; `}dotted: ideal 1/J`, h('sub', {}, 'ln'), ` = ${fmt(frf.ideal_mag_db)} dB.`));
      resultPlots.push(bodePlot(box, { curves, idealDb: frf.ideal_mag_db, idealLabel: 'ideal 1/J_ln', coherence, magLabel: gbf ? '|G_bf| [dB]' : responseLabel(frf.input, frf.output), testid: 'bode-plot' }));
    }

    function renderContact() {
      const m = exp.metrics || {};
      const box = h('div');
      const note = h('p', { class: 'muted', 'data-testid': 'contact-caption' });
      resultBox.append(card('Contact', 'result-contact', note, box));
      const t = samples?.t_s;
      const th = col('theta_l_rad');
      const thetaC = exp.plan?.rig?.environment?.theta_c_rad;
      if (!t || !th) { replace(note, 'No load-angle samples.'); return; }
      const hyst = exp.plan?.metrics?.hysteresis_rad ?? 2e-5;
      const found = typeof thetaC === 'number' ? contactInstants(t, th, thetaC, hyst) : [];
      const markers = found.map((c, i) => ({ x: c.start_s, label: `contact ${i + 1}` }));
      if (!found.length && typeof m.first_contact_s === 'number') markers.push({ x: m.first_contact_s, label: 'first contact' });
      replace(note, `Vertical lines: the instants θl crosses the wall at θc = ${fmt(thetaC)} rad (the metric's rule, with ${fmt(hyst)} rad hysteresis), `,
        `${found.length} found in the plotted samples (${samples.decimate === 1 ? 'every sample' : `every ${ordinal(samples.decimate)}`}); the metrics count ${fmt(m.contacts)} contact${m.contacts === 1 ? '' : 's'}, the first at ${fmt(m.first_contact_s)} s.`);
      const wall = t.map(() => thetaC ?? null);
      resultPlots.push(createPlot(box, { title: 'Load angle and the wall', xLabel: 'Time t [s]', yLabel: yLabelOf('theta_l_rad'),
        series: [{ label: labelOf('theta_l_rad'), color: COLORS[0] }, { label: 'wall θc', color: '#000000', dash: DASH.ideal }], data: [t, th, wall], height: 260, testid: 'contact-plot', markers }));
      if (col('tau_s_Nm')) {
        resultPlots.push(createPlot(box, { title: 'Torsion torque at the contacts', xLabel: 'Time t [s]', yLabel: yLabelOf('tau_s_Nm'),
          series: [{ label: labelOf('tau_s_Nm'), color: COLORS[1] }], data: [t, col('tau_s_Nm')], height: 220, testid: 'contact-torque-plot', markers }));
      }
    }

    async function renderResult() {
      resultPlots.splice(0).forEach((p) => p.destroy());
      resultBox.replaceChildren();
      try {
        if (exp.type === 'step') await renderStep();
        else if (exp.type === 'ke_sweep') renderKeSweep();
        else if (exp.type === 'frf') renderFrf();
        else if (exp.type === 'backdrive') renderBackdrive();
        else if (exp.type === 'contact') renderContact();
      } catch (e) {
        console.error(e);
        resultBox.append(errorBox(e));
      }
    }

    // ---- time plots ----------------------------------------------------------------------------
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
        plots.push(createPlot(timeBox, { title: labelOf(c), xLabel: exp.type === 'ke_sweep' ? 'Time t [s] (the points one after another)' : 'Time t [s]', yLabel: yLabelOf(c), series,
          data: [m.x, ...m.ys], height: 220, syncKey: `run-${id}`, testid: `time-plot-${c}` }));
      }
    };

    const renderPicker = () => {
      const every = samples ? (samples.decimate === 1 ? 'every sample' : `every ${ordinal(samples.decimate)} sample`) : '';
      replace(picker, h('legend', {}, `Channels (${every}${typeof exp.run?.samples === 'number' ? ` of ${fmt(exp.run.samples)}` : ''})`),
        Object.keys(samples?.channels || {}).filter((c) => c !== 't_s').map((c) => {
          const cb = h('input', { type: 'checkbox', checked: selected.has(c), 'data-testid': `channel-${c}`,
            onchange: () => { if (cb.checked) selected.add(c); else selected.delete(c); renderTimePlots(); } });
          return h('label', {}, cb, ` ${labelOf(c)}`);
        }));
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
          other = { exp: oe, samples: os };
          compareInfo.textContent = `overlaid: #${oe.id} ${oe.type} (${oe.status})${os ? '' : ', no samples'}`;
          compareIn.value = String(otherId);
        } catch (err) {
          compareInfo.textContent = '';
          errors.append(errorBox(err));
        }
      }
      renderTimePlots();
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
        if (!loadedData) timeBox.replaceChildren(h('p', { class: 'empty', 'data-testid': 'run-waiting' }, `The experiment is ${exp.status}; its plots appear here when it has finished. The Rig and Queue pages show its progress.`));
        return;
      }
      if (loadedData) return;
      loadedData = true;
      // Units of the gains from the design document of the run's controller (else the suffixes).
      if (exp.run?.gains && Object.keys(exp.run.gains).length) {
        try {
          const d = await post('/analysis/design', { controller: controllerOf(exp.plan), profile: exp.run.profile });
          if (d?.units && typeof d.units === 'object') { units = d.units; renderSummary(); }
        } catch { /* a profile or controller this daemon no longer has: the suffixes remain */ }
      }
      if (exp.run && (sampleCount(exp) ?? 1) > 0) {
        try {
          samples = await loadSamples(exp);
          const chans = Object.keys(samples.channels);
          for (const c of DEFAULT_CHANNELS[exp.type] || DEFAULT_CHANNELS.other) if (chans.includes(c)) selected.add(c);
          if (!selected.size) chans.filter((c) => c !== 't_s').slice(0, 4).forEach((c) => selected.add(c));
          renderPicker();
        } catch (e) {
          errors.append(errorBox(e));
        }
      } else {
        timeBox.replaceChildren(h('p', { class: 'empty' }, 'No samples were recorded.'));
      }
      if (exp.run && exp.type === 'backdrive') {
        try { ({ frf, reason: frfReason } = await loadFrf(exp)); } catch (e) { errors.append(errorBox(e)); }
      }
      await renderResult();
      if (compareId) await setCompare(compareId);
      else renderTimePlots();
      root.dataset.ready = 'true';
    }

    await reload();
    offs.push(bus.on('queue', (m) => { if (m.id === id || m.queue?.running === id) reload(); }));
    const poll = setInterval(() => { if (exp && !TERMINAL.has(exp.status)) reload(); }, 2000);
    cleanup.push(() => clearInterval(poll));

    return () => {
      offs.forEach((off) => off());
      cleanup.forEach((c) => c());
      plots.forEach((p) => p.destroy());
      resultPlots.forEach((p) => p.destroy());
    };
  },
};
