// The history of one joint: its record and calibration versions, every acceptance battery with
// its verdict, and its measurements battery by battery, optionally against golden units (each
// measurement's golden mean ± sd and its z = (value − mean)/sd).

import { get, errorBox } from '../api.js';
import { h, replace, badge } from '../dom.js';
import { fmtTime } from '../units.js';
import { calibrationState, countsText, fmtUnit, fmtZ, goldenText, historyTable, parseSerials, valueText, zLevel } from '../acceptance_model.js';
import { calibrationEl, verdictEl } from '../acceptance_ui.js';

const MAX_COLUMNS = 8;

export default {
  title: 'Joint history',
  async mount(root, { match, query }, app) {
    const serial = decodeURIComponent(match[1]);
    const errors = h('div');
    const jointBox = h('div');
    const calBox = h('div');
    const listBody = h('tbody', {});
    const goldenBox = h('div', { 'data-testid': 'golden-pick' });
    const tableBox = h('div', { 'data-testid': 'history-measurements' });
    let golden = parseSerials(query.get('golden'));

    root.append(
      h('div', { class: 'page-head' }, h('h1', {}, `Joint ${serial}`),
        h('a', { class: 'button', href: `#/acceptance?serial=${encodeURIComponent(serial)}`, 'data-testid': 'run-this-joint' }, 'Run an acceptance')),
      errors,
      h('div', { class: 'grid grid-2' },
        h('section', { class: 'card', 'aria-labelledby': 'jr-h' }, h('h2', { id: 'jr-h' }, 'Record'), jointBox),
        h('section', { class: 'card', 'aria-labelledby': 'jc-h' }, h('h2', { id: 'jc-h' }, 'Calibrations of the torque sensor'), calBox)),
      h('section', { class: 'card', style: 'margin-top:1rem', 'aria-labelledby': 'jh-h' },
        h('h2', { id: 'jh-h' }, 'Acceptances'),
        h('div', { class: 'table-wrap' }, h('table', { 'data-testid': 'history-table' },
          h('thead', {}, h('tr', {}, ['ID', 'Finished', 'Recipe', 'Calibration', 'State', 'Verdict', 'Counts'].map((c) => h('th', { scope: 'col', class: 'nowrap' }, c)))),
          listBody))),
      h('section', { class: 'card', style: 'margin-top:1rem', 'aria-labelledby': 'jm-h' },
        h('h2', { id: 'jm-h' }, 'Measurements, battery by battery'),
        goldenBox, tableBox));

    const renderJoint = (j) => {
      const c = calibrationState(j.calibration);
      replace(jointBox, h('table', { class: 'kv', 'data-testid': 'joint-record' }, h('tbody', {},
        [['Serial', j.serial], ['Variant', j.variant], ['Nominal profile', j.profile], ['Firmware', j.firmware_version],
          ['Calibration', calibrationEl(j.calibration, 'history-calibration')], ['Created', fmtTime(j.created_at)]]
          .map(([k, v]) => h('tr', {}, h('th', { scope: 'row' }, k), h('td', {}, v ?? '—'))))),
      ['past_due', 'none', 'invalid'].includes(c.state) ? h('div', { class: 'due-alert', role: 'alert', 'data-testid': 'calibration-warning' }, c.text) : null);
    };

    const renderCalibrations = (list) => {
      if (!list.length) { replace(calBox, h('p', { class: 'empty' }, 'None: an acceptance is refused until one is added.')); return; }
      replace(calBox, h('div', { class: 'table-wrap' }, h('table', { class: 'compact', 'data-testid': 'calibrations-table' },
        h('thead', {}, h('tr', {}, ['Version', 'Sensor', 'Calibrated', 'Due', 'Scale', 'Offset [N·m]', 'Added'].map((c) => h('th', { scope: 'col', class: 'nowrap' }, c)))),
        h('tbody', {}, [...list].sort((a, b) => b.version - a.version).map((c) => h('tr', {},
          h('td', { class: 'num' }, `v${c.version}`), h('td', {}, c.sensor_serial), h('td', {}, c.calibrated_on), h('td', {}, c.due_on),
          h('td', { class: 'num' }, String(c.scale)), h('td', { class: 'num' }, String(c.offset_Nm)), h('td', {}, fmtTime(c.created_at))))))));
    };

    const renderGoldenPick = (joints) => {
      const others = joints.filter((j) => j.serial !== serial);
      const boxes = others.map((j) => h('input', { type: 'checkbox', value: j.serial, checked: golden.includes(j.serial), 'data-testid': `golden-${j.serial}` }));
      replace(goldenBox,
        h('p', { class: 'muted' }, 'Compare with golden units: pick their serials; each measurement is then shown against the golden mean ± sd, with z = (value − mean)/sd.'),
        others.length ? h('div', { class: 'golden-pick', role: 'group', 'aria-label': 'Golden units' },
          boxes.map((b) => h('label', {}, b, ` ${b.value}`))) : h('p', { class: 'empty' }, 'No other joints to compare with.'),
        h('div', { class: 'row' },
          h('button', { type: 'button', class: 'primary', 'data-testid': 'golden-apply', disabled: !others.length,
            onclick: () => { golden = boxes.filter((b) => b.checked).map((b) => b.value); app.navigate(`/acceptance/joint/${encodeURIComponent(serial)}${golden.length ? `?golden=${golden.map(encodeURIComponent).join(',')}` : ''}`); } },
          'Compare with the golden units'),
          golden.length ? h('button', { type: 'button', 'data-testid': 'golden-clear', onclick: () => app.navigate(`/acceptance/joint/${encodeURIComponent(serial)}`) }, 'No comparison') : null));
    };

    const renderHistory = (hist) => {
      const t = historyTable(hist);
      if (!t.batteries.length) {
        replace(listBody, h('tr', {}, h('td', { colspan: 7, class: 'empty' }, 'No acceptance of this joint yet.')));
        replace(tableBox, h('p', { class: 'empty' }, 'No measurements yet.'));
        return;
      }
      replace(listBody, t.batteries.map((a) => h('tr', { 'data-testid': `history-row-${a.id}` },
        h('td', { class: 'num' }, h('a', { href: `#/acceptance/${a.id}`, 'data-testid': `history-link-${a.id}` }, `#${a.id}`)),
        h('td', {}, fmtTime(a.finished_at ?? a.submitted_at)),
        h('td', {}, `${a.recipe?.name ?? '—'} v${a.recipe?.version ?? '?'}`),
        h('td', {}, a.calibration_version === null || a.calibration_version === undefined ? '—' : `v${a.calibration_version}`),
        h('td', {}, badge(a.state, `history-state-${a.id}`)),
        h('td', {}, verdictEl(a.state === 'finished' ? a.verdict : a.verdict === 'PASS' ? null : a.verdict, `history-verdict-${a.id}`)),
        h('td', {}, countsText(a.counts)))));
      const cols = t.batteries.slice(0, MAX_COLUMNS);
      const withGolden = Boolean(hist.golden);
      replace(tableBox,
        withGolden ? h('p', { 'data-testid': 'golden-serials' }, `Golden units: ${(t.goldenSerials || []).join(', ')}.`) : null,
        t.batteries.length > cols.length ? h('p', { class: 'muted' }, `The newest ${cols.length} of ${t.batteries.length} batteries.`) : null,
        t.rows.length ? h('div', { class: 'table-wrap' }, h('table', { class: 'compact', 'data-testid': 'history-matrix' },
          h('thead', {}, h('tr', {}, h('th', { scope: 'col' }, 'Measurement'),
            withGolden ? h('th', { scope: 'col', class: 'num' }, 'Golden mean ± sd') : null,
            cols.map((a) => h('th', { scope: 'col', class: 'num' }, h('a', { href: `#/acceptance/${a.id}` }, `#${a.id}`), ' ', verdictEl(a.state === 'finished' ? a.verdict : null, null))))),
          h('tbody', {}, t.rows.map((r) => h('tr', { 'data-testid': `history-m-${r.name}` },
            h('th', { scope: 'row' }, h('code', {}, r.name), r.unit ? h('span', { class: 'unit' }, ` [${fmtUnit(r.unit) || r.unit}]`) : null),
            withGolden ? h('td', { class: 'num', 'data-testid': `golden-${r.name}` }, goldenText(r.golden, r.unit)) : null,
            r.cells.slice(0, cols.length).map((c) => h('td', { class: 'num', 'data-verdict': c ? String(c.verdict).toUpperCase() : '' }, c
              ? [valueText(c.value, c.unit ?? r.unit), ' ', verdictEl(c.verdict, null),
                withGolden && 'golden_z' in c ? h('span', { class: `detail z-${zLevel(c.golden_z)}`, 'data-testid': `z-${r.name}` }, ` z ${fmtZ(c.golden_z)}`) : null]
              : '—'))))))) : h('p', { class: 'empty' }, 'No measurements recorded.'));
    };

    const enc = encodeURIComponent(serial);
    const [j, cals, all] = await Promise.allSettled([get(`/joints/${enc}`), get(`/joints/${enc}/calibrations`), get('/joints')]);
    if (j.status === 'fulfilled') renderJoint(j.value); else errors.append(errorBox(j.reason));
    if (cals.status === 'fulfilled') renderCalibrations(Array.isArray(cals.value?.calibrations) ? cals.value.calibrations : []);
    else if (j.status === 'fulfilled') errors.append(errorBox(cals.reason));
    if (all.status === 'fulfilled') renderGoldenPick(Array.isArray(all.value?.joints) ? all.value.joints : []);
    try {
      renderHistory(await get(`/joints/${enc}/history`, golden.length ? { golden: golden.join(',') } : undefined));
    } catch (e) {
      if (j.status === 'fulfilled') errors.append(errorBox(e));
      // The joint exists, so a golden serial was refused (unknown, or without batteries): the
      // history without the comparison, under the error that names it.
      if (golden.length && j.status === 'fulfilled') {
        try { renderHistory(await get(`/joints/${enc}/history`)); } catch { /* said above */ }
      }
    }
    root.dataset.ready = 'true';
  },
};
