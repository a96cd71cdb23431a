// The bus-health table (API.md RigHealth) of the Rig page and the run's result page: a row per
// counter with its unit, the figures that mean trouble marked; "no bus (simulated rig)" for a
// rig without one.

import { h } from './dom.js';
import { busHealthRows } from './result_model.js';
import { fmt } from './units.js';

/** `health` a RigHealth or null; `testid` names the table (rows: `${testid}-${key}`). */
export function busHealthTable(health, testid) {
  const rows = busHealthRows(health);
  if (!rows) return h('p', { class: 'empty', 'data-testid': testid, 'data-state': 'no-bus' }, 'no bus (simulated rig)');
  return h('table', { class: 'compact', 'data-testid': testid, 'data-state': rows.some((r) => r.bad) ? 'degraded' : 'clean' },
    h('tbody', {}, rows.map((r) => h('tr', { 'data-testid': `${testid}-${r.key}` },
      h('th', { scope: 'row' }, r.label, r.unit ? h('span', { class: 'unit' }, ` [${r.unit}]`) : null),
      h('td', { class: 'num' }, r.value === null ? '—' : typeof r.value === 'number' ? fmt(r.value, r.key === 'bus_load' ? 3 : 6) : h('code', {}, r.value),
        r.bad ? h('strong', { class: 'bad' }, ' ⚠') : null)))));
}
