// Analysis: designed gains, Bode curves and margins for any profile and controller, without
// running anything (POST /analysis/design, /analysis/bode, /analysis/margins).

import { post, errorBox } from '../api.js';
import { h, replace } from '../dom.js';
import { state } from '../store.js';
import { createForm } from '../form.js';
import { bodePlot, COLORS, DASH } from '../plots.js';
import { loadPlanSchema, controllerTypes, DEFAULT_CONTROLLERS } from '../plan.js';
import { fmt, unitOf, nameOf } from '../units.js';

const DESIGN_KEYS = ['profile', 'controller', 'poles_rad_s', 'options'];
const MARGIN_KEYS = [...DESIGN_KEYS, 'discrete'];
const BODE_KEYS = [...MARGIN_KEYS, 'what', 'w_min_rad_s', 'w_max_rad_s', 'points'];

function requestSchema(controllers, profile) {
  return {
    type: 'object',
    required: ['profile', 'controller'],
    properties: {
      profile: { type: 'string', title: 'Rig profile', default: profile, description: 'Builtin profile name (default, printed) or a TOML path on the daemon' },
      controller: { type: 'string', title: 'Controller', enum: controllers, default: controllers.includes('dob') ? 'dob' : controllers[0] },
      poles_rad_s: { type: 'array', title: 'Closed-loop poles [rad/s]', items: { type: 'number', exclusiveMinimum: 0 }, default: [], description: 'For pole-placement designs; empty: the design default' },
      options: { type: 'object', title: 'Design options', additionalProperties: { type: 'number' }, default: {}, description: 'SI values named with their unit, e.g. g_dm_rad_s = 628, Ken_Nm_rad = 2592' },
      discrete: { type: 'boolean', title: 'Discrete time (at the profile\u2019s control period)', default: false },
      what: { type: 'string', title: 'Bode: response', default: 'gbf', description: 'gbf: load acceleration per disturbance torque (back-drivability)' },
      w_min_rad_s: { type: 'number', title: 'Bode: lowest frequency [rad/s]', exclusiveMinimum: 0, default: 1 },
      w_max_rad_s: { type: 'number', title: 'Bode: highest frequency [rad/s]', exclusiveMinimum: 0, default: 10000 },
      points: { type: 'integer', title: 'Bode: points', minimum: 2, maximum: 10000, default: 400 },
    },
  };
}

const pick = (obj, keys) => Object.fromEntries(keys.filter((k) => obj[k] !== undefined).map((k) => [k, obj[k]]));

function valuesTable(obj, testid) {
  return h('table', { class: 'kv', 'data-testid': testid }, h('tbody', {}, Object.entries(obj || {}).map(([k, v]) =>
    h('tr', {}, h('th', { scope: 'row' }, h('code', {}, k), unitOf(k) ? h('span', { class: 'unit' }, ` [${unitOf(k)}]`) : null),
      h('td', { class: 'num' }, typeof v === 'object' && v !== null ? JSON.stringify(v) : fmt(v))))));
}

export default {
  title: 'Analysis',
  async mount(root) {
    const formHost = h('div');
    const errors = h('div', { 'aria-live': 'assertive' });
    const designBox = h('div', { 'data-testid': 'design-result' }, h('p', { class: 'empty' }, 'Press “Design gains” or “Run all”.'));
    const marginsBox = h('div', { 'data-testid': 'margins-result' }, h('p', { class: 'empty' }, 'Press “Margins” or “Run all”.'));
    const bodeBox = h('div', {}, h('p', { class: 'empty' }, 'Press “Bode” or “Run all”.'));
    const btn = (label, testid, kinds, primary) => h('button', { type: 'button', class: primary ? 'primary' : null, 'data-testid': testid, onclick: () => run(kinds) }, label);

    root.append(
      h('div', { class: 'page-head' }, h('h1', {}, 'Analysis')),
      h('div', { class: 'grid grid-2' },
        h('section', { class: 'card', 'aria-labelledby': 'a-h' },
          h('h2', { id: 'a-h' }, 'Profile and controller'),
          h('form', { novalidate: true, onsubmit: (ev) => { ev.preventDefault(); run(['design', 'bode', 'margins']); } },
            formHost,
            h('div', { class: 'row', style: 'margin-top:0.75rem' },
              h('button', { type: 'submit', class: 'primary', 'data-testid': 'analysis-all' }, 'Run all'),
              btn('Design gains', 'analysis-design', ['design']),
              btn('Bode', 'analysis-bode', ['bode']),
              btn('Margins', 'analysis-margins', ['margins'])),
            errors)),
        h('div', {},
          h('section', { class: 'card', 'aria-labelledby': 'd-h' }, h('h2', { id: 'd-h' }, 'Designed gains'), designBox),
          h('section', { class: 'card', 'aria-labelledby': 'm-h' }, h('h2', { id: 'm-h' }, 'Stability margins'), marginsBox))),
      h('section', { class: 'card', 'aria-labelledby': 'b-h', style: 'margin-top:1rem' }, h('h2', { id: 'b-h' }, 'Bode plot'), bodeBox));

    let controllers = DEFAULT_CONTROLLERS;
    try { controllers = controllerTypes(await loadPlanSchema()); } catch { /* the defaults will do */ }
    const form = createForm(requestSchema(controllers, state.health?.profile || 'default'), { idPrefix: 'an', testid: 'analysis-form' });
    formHost.append(form.element);

    let bode = null;
    let lastMargins = null;
    let lastBode = null;

    const renderBode = () => {
      bode?.destroy();
      bode = null;
      if (!lastBode) return;
      bodeBox.replaceChildren();
      const b = lastBode;
      const curves = b.curves.map((c, i) => ({ label: c.name, w: b.w_rad_s, mag_db: c.mag_db, phase_deg: c.phase_deg, color: COLORS[i % COLORS.length], dash: i ? DASH.analytic : undefined, width: 2 }));
      const markers = [];
      if (lastMargins?.gain_crossover_rad_s) markers.push({ x: lastMargins.gain_crossover_rad_s, label: 'ωgc' });
      if (lastMargins?.phase_crossover_rad_s) markers.push({ x: lastMargins.phase_crossover_rad_s, label: 'ωpc' });
      bode = bodePlot(bodeBox, { curves, idealDb: b.ideal_mag_db ?? null, idealLabel: 'ideal 1/J_ln', magLabel: 'Magnitude [dB]', testid: 'analysis-bode-plot', markers });
      if (markers.length) bodeBox.append(h('p', { class: 'muted' }, 'Dashed verticals: gain crossover ωgc and phase crossover ωpc of the margins analysis (of its own loop, not of the plotted response).'));
    };

    async function run(kinds) {
      errors.replaceChildren();
      const errs = form.validate();
      if (errs.length) { form.focusSummary(); return; }
      const v = form.getValue();
      const jobs = kinds.map(async (kind) => {
        const keys = kind === 'design' ? DESIGN_KEYS : kind === 'margins' ? MARGIN_KEYS : BODE_KEYS;
        try {
          const r = await post(`/analysis/${kind}`, pick(v, keys));
          if (kind === 'design') {
            replace(designBox,
              h('p', {}, h('code', {}, r.controller), ' on profile ', h('code', {}, r.profile), r.reference ? [' · reference: ', r.reference] : null),
              h('h3', {}, 'Gains'), Object.keys(r.gains || {}).length ? valuesTable(r.gains, 'design-gains') : h('p', { class: 'empty' }, 'This controller has no gains.'),
              h('h3', {}, 'Derived frequencies'), valuesTable(r.frequencies, 'design-frequencies'));
          } else if (kind === 'margins') {
            lastMargins = r;
            const crossings = Array.isArray(r.crossings) ? r.crossings : [];
            const cols = [...new Set(crossings.flatMap((c) => Object.keys(c)))];
            replace(marginsBox,
              valuesTable(pick(r, ['gain_margin_db', 'phase_margin_deg', 'gain_crossover_rad_s', 'phase_crossover_rad_s']), 'margins-table'),
              crossings.length ? [h('h3', {}, 'Crossings'), h('table', { 'data-testid': 'margins-crossings' },
                h('thead', {}, h('tr', {}, cols.map((c) => h('th', { scope: 'col' }, nameOf(c), unitOf(c) ? ` [${unitOf(c)}]` : '')))),
                h('tbody', {}, crossings.map((c) => h('tr', {}, cols.map((k) => h('td', { class: typeof c[k] === 'number' ? 'num' : null }, fmt(c[k])))))))] : null);
            renderBode();
          } else {
            lastBode = r;
            renderBode();
          }
        } catch (e) {
          errors.append(errorBox(e));
          if (e.field) form.showErrors([{ path: e.field, message: e.message }]);
        }
      });
      await Promise.all(jobs);
    }

    return () => bode?.destroy();
  },
};
