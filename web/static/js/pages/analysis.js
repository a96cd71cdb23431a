// Analysis: designed gains, the open loop's Bode plot with its stability margins, the
// closed-loop command response, and the back-drivability G_bf against the ideal 1/J_ln, for any
// profile and controller, without running anything (POST /analysis/design, /analysis/bode,
// /analysis/margins, /analysis/response, /analysis/drivability; the documents of
// `jointrig analyze --json`, web/API.md).

import { post, errorBox } from '../api.js';
import { h, replace } from '../dom.js';
import { state } from '../store.js';
import { createForm } from '../form.js';
import { bodePlot, COLORS, DASH } from '../plots.js';
import { loadPlanSchema, controllerTypes, DEFAULT_CONTROLLERS } from '../plan.js';
import { fmt, unitOf } from '../units.js';

const DESIGN_KEYS = ['profile', 'controller', 'poles_rad_s', 'options'];
const LOOP_KEYS = [...DESIGN_KEYS, 'ke_ratios', 'free_load', 'plant', 'discrete', 'sensor_lags', 'w_min_rad_s', 'w_max_rad_s', 'points'];
const KEYS = { design: DESIGN_KEYS, bode: [...LOOP_KEYS, 'cut'], margins: [...LOOP_KEYS, 'cut'], response: [...LOOP_KEYS, 'input', 'output'], drivability: LOOP_KEYS };
const ALL_KINDS = ['design', 'bode', 'margins', 'response', 'drivability'];

function requestSchema(controllers, profile) {
  const preferred = ['errc_ltc', 'dob'].find((c) => controllers.includes(c)) ?? controllers[0];
  return {
    type: 'object',
    required: ['profile', 'controller'],
    properties: {
      profile: { type: 'string', title: 'Rig profile', default: profile, description: 'A builtin profile (default, printed) or the daemon\u2019s own' },
      controller: { type: 'string', title: 'Controller', enum: controllers, default: preferred },
      poles_rad_s: { type: 'array', title: 'Closed-loop poles [rad/s]', items: { type: 'number', exclusiveMinimum: 0 }, description: 'For pole-placement designs; empty: the design default' },
      options: { type: 'object', title: 'Design options', additionalProperties: { type: 'number' }, description: 'SI values named with their unit, e.g. g_dm_rad_s = 628, Ken_Nm_rad = 2592' },
      ke_ratios: { type: 'array', title: 'Environment K_e / K_en', items: { type: 'number', exclusiveMinimum: 0 }, description: 'At most 8, comma separated; empty: 1 (drivability: a free load)' },
      free_load: { type: 'boolean', title: 'Free load (K_e = 0) instead of the ratios', default: false },
      plant: { type: 'string', title: 'Plant', enum: ['nominal', 'sim'], default: 'nominal', description: 'nominal: the profile\u2019s [plant]; sim: the simulated rig\u2019s linear plant from [sim] (D_s, D_e, J_l + J_d, its current loop and sensor lags; leave the sensor lags off). Designed for the nominal plant either way' },
      discrete: { type: 'boolean', title: 'Discrete time (at the profile\u2019s control period)', default: false },
      sensor_lags: { type: 'boolean', title: 'Torque sensor and accelerometer lags', default: false },
      w_min_rad_s: { type: 'number', title: 'Lowest frequency [rad/s]', exclusiveMinimum: 0, default: 1 },
      w_max_rad_s: { type: 'number', title: 'Highest frequency [rad/s]', exclusiveMinimum: 0, description: 'Empty: 1e5, or the Nyquist frequency in discrete time' },
      points: { type: 'integer', title: 'Points', minimum: 2, maximum: 5000, default: 1000 },
      cut: { type: 'string', title: 'Open the loop at', description: 'A signal of the loop; empty: ctrl.loop_feedback where the controller has one, else iq_ref_A' },
      input: { type: 'string', title: 'Command response from', enum: ['ref', 'tau_ext_in_Nm', 'tau_m_Nm'], default: 'ref', description: 'ref: the controller\u2019s reference (jointrig design names its unit); tau_ext_in_Nm: an external torque on the load; tau_m_Nm: a motor torque the controller does not see' },
      output: { type: 'string', title: 'Command response to', description: 'A signal of the loop, plant.<output> or ctrl.<signal>; empty: plant.tau_s_true_Nm' },
    },
  };
}

const pick = (obj, keys) => Object.fromEntries(keys.filter((k) => obj[k] !== undefined).map((k) => [k, obj[k]]));
const ratioLabel = (r) => (r === 0 ? 'free load' : `K_e = ${fmt(r)} K_en`);

/** Key/value table; `units` (the design document's) gives a key's unit, else its suffix does. */
function valuesTable(obj, testid, units) {
  const unit = (k) => (units && units[k] && units[k] !== '-' ? units[k] : unitOf(k));
  return h('table', { class: 'kv', 'data-testid': testid }, h('tbody', {}, Object.entries(obj || {}).map(([k, v]) =>
    h('tr', {}, h('th', { scope: 'row' }, h('code', {}, k), unit(k) ? h('span', { class: 'unit' }, ` [${unit(k)}]`) : null),
      h('td', { class: 'num' }, typeof v === 'object' && v !== null ? JSON.stringify(v) : fmt(v))))));
}

function marginsTable(doc) {
  const at = (m, w) => (m === null || m === undefined ? '—' : `${fmt(m)} @ ${fmt(w)}`);
  const cols = ['K_e / K_en', 'Closed loop', 'GM [dB] @ ω [rad/s]', 'PM [°] @ ω [rad/s]', 'min GM [dB]', 'min PM [°]', 'Crossings φ / |L|'];
  return h('table', { 'data-testid': 'margins-table' },
    h('thead', {}, h('tr', {}, cols.map((c) => h('th', { scope: 'col' }, c)))),
    h('tbody', {}, doc.results.map((r, i) => h('tr', { 'data-testid': `margins-row-${i}` },
      h('td', { class: 'num' }, fmt(r.ke_ratio)),
      h('td', { 'data-testid': `margins-stability-${i}`, 'data-state': r.closed_loop }, r.closed_loop),
      h('td', { class: 'num' }, at(r.gain_margin_dB, r.gain_margin_omega_rad_s)),
      h('td', { class: 'num' }, at(r.phase_margin_deg, r.phase_margin_omega_rad_s)),
      h('td', { class: 'num' }, fmt(r.smallest_gain_margin_dB)),
      h('td', { class: 'num' }, fmt(r.smallest_phase_margin_deg)),
      h('td', { class: 'num' }, `${r.phase_crossovers.length} / ${r.gain_crossovers.length}`)))));
}

export default {
  title: 'Analysis',
  async mount(root) {
    const formHost = h('div');
    const errors = h('div', { 'aria-live': 'assertive' });
    const designBox = h('div', { 'data-testid': 'design-result' }, h('p', { class: 'empty' }, 'Press “Design gains” or “Run all”.'));
    const marginsBox = h('div', { 'data-testid': 'margins-result' }, h('p', { class: 'empty' }, 'Press “Margins” or “Run all”.'));
    const bodeBox = h('div', {}, h('p', { class: 'empty' }, 'Press “Bode” or “Run all”.'));
    const drivBox = h('div', {}, h('p', { class: 'empty' }, 'Press “Back-drivability” or “Run all”.'));
    const respBox = h('div', {}, h('p', { class: 'empty' }, 'Press “Command response” or “Run all”.'));
    const btn = (label, testid, kinds) => h('button', { type: 'button', 'data-testid': testid, onclick: () => run(kinds) }, label);

    root.append(
      h('div', { class: 'page-head' }, h('h1', {}, 'Analysis')),
      h('div', { class: 'grid grid-2' },
        h('section', { class: 'card', 'aria-labelledby': 'a-h' },
          h('h2', { id: 'a-h' }, 'Profile and controller'),
          h('form', { novalidate: true, onsubmit: (ev) => { ev.preventDefault(); run(ALL_KINDS); } },
            formHost,
            h('div', { class: 'row', style: 'margin-top:0.75rem' },
              h('button', { type: 'submit', class: 'primary', 'data-testid': 'analysis-all' }, 'Run all'),
              btn('Design gains', 'analysis-design', ['design']),
              btn('Bode', 'analysis-bode', ['bode', 'margins']),
              btn('Margins', 'analysis-margins', ['margins']),
              btn('Command response', 'analysis-response', ['response']),
              btn('Back-drivability', 'analysis-drivability', ['drivability'])),
            errors)),
        h('div', {},
          h('section', { class: 'card', 'aria-labelledby': 'd-h' }, h('h2', { id: 'd-h' }, 'Designed gains'), designBox),
          h('section', { class: 'card', 'aria-labelledby': 'm-h' }, h('h2', { id: 'm-h' }, 'Stability margins'), marginsBox))),
      h('section', { class: 'card', 'aria-labelledby': 'b-h', style: 'margin-top:1rem' }, h('h2', { id: 'b-h' }, 'Open loop (Bode)'), bodeBox),
      h('section', { class: 'card', 'aria-labelledby': 'r-h', style: 'margin-top:1rem' }, h('h2', { id: 'r-h' }, 'Closed-loop command response'), respBox),
      h('section', { class: 'card', 'aria-labelledby': 'g-h', style: 'margin-top:1rem' }, h('h2', { id: 'g-h' }, 'Back-drivability G', h('sub', {}, 'bf'), ' = a', h('sub', {}, 'l'), ' / τ', h('sub', {}, 'l'), h('sup', {}, 'ext')), drivBox));

    let controllers = DEFAULT_CONTROLLERS;
    try { controllers = controllerTypes(await loadPlanSchema()); } catch { /* the defaults will do */ }
    const form = createForm(requestSchema(controllers, state.health?.profile || 'default'), { idPrefix: 'an', testid: 'analysis-form' });
    formHost.append(form.element);

    let bode = null;
    let driv = null;
    let resp = null;
    let lastMargins = null;
    let lastBode = null;

    const renderBode = () => {
      bode?.destroy();
      bode = null;
      if (!lastBode) return;
      bodeBox.replaceChildren();
      const b = lastBode;
      const curves = b.curves.map((c, i) => ({ label: `L, ${ratioLabel(c.ke_ratio)}`, w: c.omega_rad_s, mag_db: c.magnitude_dB, phase_deg: c.phase_deg, color: COLORS[i % COLORS.length], dash: i ? DASH.analytic : undefined, width: 2 }));
      // The headline crossovers of the margins analysis, when it is of the same loop.
      const markers = [];
      const same = lastMargins && lastMargins.controller === b.controller && lastMargins.cut === b.cut && lastMargins.discrete === b.discrete;
      for (const r of same ? lastMargins.results : []) {
        const tag = lastMargins.results.length > 1 ? ` ${fmt(r.ke_ratio)}` : '';
        if (r.phase_margin_omega_rad_s) markers.push({ x: r.phase_margin_omega_rad_s, label: `ωgc${tag}` });
        if (r.gain_margin_omega_rad_s) markers.push({ x: r.gain_margin_omega_rad_s, label: `ωpc${tag}` });
      }
      bodeBox.append(h('p', { class: 'muted', 'data-testid': 'analysis-bode-caption' },
        `Open loop L of ${b.controller} on ${b.profile}, cut at `, h('code', {}, b.cut), `${b.discrete ? ', discrete time' : ''}; the closed loop is L / (1 + L). Dotted: 0 dB.`,
        markers.length ? ' Dashed verticals: gain crossover ωgc and phase crossover ωpc of the margins.' : ''));
      bode = bodePlot(bodeBox, { curves, idealDb: 0, idealLabel: '0 dB', magLabel: '|L| [dB]', testid: 'analysis-bode-plot', markers });
    };

    const renderDrivability = (d) => {
      driv?.destroy();
      driv = null;
      drivBox.replaceChildren();
      const curves = d.results.map((r, i) => {
        const g = r.functions.G_bf;
        return { label: `G_bf, ${ratioLabel(r.ke_ratio)}`, w: g.omega_rad_s, mag_db: g.magnitude_dB, phase_deg: g.phase_deg, color: COLORS[i % COLORS.length], dash: i ? DASH.analytic : undefined, width: 2 };
      });
      const ideal = d.ideal.G_bf.magnitude_dB;
      drivBox.append(h('p', { class: 'muted', 'data-testid': 'drivability-caption' },
        `Load acceleration per external torque on the load, ${d.controller} on ${d.profile}; magnitude in dB re 1 (rad/s²)/(N·m). Dotted: the ideal 1/J`, h('sub', {}, 'ln'), ` = ${fmt(ideal)} dB (2.8). The external torque opposes positive motion, so G`, h('sub', {}, 'bf'), ' is negative (180°) at low frequency.'));
      driv = bodePlot(drivBox, { curves, idealDb: ideal, idealLabel: 'ideal 1/J_ln', magLabel: '|G_bf| [dB]', testid: 'drivability-plot' });
    };

    const renderResponse = (d) => {
      resp?.destroy();
      resp = null;
      respBox.replaceChildren();
      const curves = d.results.map((r, i) => ({ label: `${ratioLabel(r.ke_ratio)}`, w: r.omega_rad_s, mag_db: r.magnitude_dB, phase_deg: r.phase_deg, color: COLORS[i % COLORS.length], dash: i ? DASH.analytic : undefined, width: 2 }));
      const summary = d.results.map((r) => `${ratioLabel(r.ke_ratio)}: DC gain ${r.dc_gain === null ? '—' : fmt(r.dc_gain)}, −3 dB bandwidth ${r.bandwidth_rad_s === null ? '—' : `${fmt(r.bandwidth_rad_s)} rad/s`}`).join('; ');
      respBox.append(h('p', { class: 'muted', 'data-testid': 'response-caption' },
        `Closed loop of ${d.controller} on ${d.profile} from `, h('code', {}, d.input), ' to ', h('code', {}, d.output), `${d.discrete ? ', discrete time' : ''}. ${summary}. Dotted: 0 dB.`));
      resp = bodePlot(respBox, { curves, idealDb: 0, idealLabel: '0 dB', magLabel: '|G| [dB]', testid: 'response-plot' });
    };

    async function run(kinds) {
      errors.replaceChildren();
      const errs = form.validate();
      if (errs.length) { form.focusSummary(); return; }
      const v = form.getValue();
      const jobs = kinds.map(async (kind) => {
        try {
          const r = await post(`/analysis/${kind}`, pick(v, KEYS[kind]));
          if (kind === 'design') {
            replace(designBox,
              h('p', {}, h('code', {}, r.controller), ' on profile ', h('code', {}, r.profile), r.reference ? [' · reference: ', r.reference] : null),
              h('h3', {}, 'Gains'), Object.keys(r.gains || {}).length ? valuesTable(r.gains, 'design-gains', r.units) : h('p', { class: 'empty' }, 'This controller has no gains.'),
              h('h3', {}, 'Derived frequencies'), valuesTable(r.frequencies, 'design-frequencies', r.units));
          } else if (kind === 'margins') {
            lastMargins = r;
            replace(marginsBox,
              h('p', { class: 'muted' }, 'Open loop cut at ', h('code', {}, r.cut), '. GM and PM at the lowest-frequency crossovers (the dissertation\u2019s tables); the smallest over all crossovers beside them.'),
              h('div', { class: 'table-wrap' }, marginsTable(r)));
            renderBode();
          } else if (kind === 'bode') {
            lastBode = r;
            renderBode();
          } else if (kind === 'response') {
            renderResponse(r);
          } else {
            renderDrivability(r);
          }
        } catch (e) {
          errors.append(errorBox(e));
          if (e.field) form.showErrors([{ path: e.field, message: e.message }]);
        }
      });
      await Promise.all(jobs);
    }

    return () => { bode?.destroy(); driv?.destroy(); resp?.destroy(); };
  },
};
