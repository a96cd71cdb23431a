// Results: experiments newest first, filtered by status and type, paged.

import { get, errorBox } from '../api.js';
import { h, replace, badge, throttle } from '../dom.js';
import { bus } from '../store.js';
import { loadPlanSchema, experimentTypes, controllerOf } from '../plan.js';
import { fmtTime, fmt, unitOf } from '../units.js';
import { verdictOf } from '../result_model.js';

const STATUSES = ['queued', 'running', 'completed', 'failed', 'tripped', 'cancelled', 'interrupted'];

// The one metric worth a column, per type (others are on the run's page).
const KEY_METRIC = { step: 'overshoot_pct', backdrive: 'gbf_low_db', frf: 'mean_coherence', contact: 'impact_torque_Nm', ke_sweep: 'all_stable' };

export default {
  title: 'Results',
  async mount(root, { query }, app) {
    const f = {
      status: query.get('status') || '',
      type: query.get('type') || '',
      limit: Number(query.get('limit')) || 20,
      offset: Number(query.get('offset')) || 0,
    };
    const statusSel = h('select', { id: 'f-status', 'data-testid': 'filter-status' },
      h('option', { value: '' }, 'any'), STATUSES.map((s) => h('option', { value: s }, s)));
    const typeSel = h('select', { id: 'f-type', 'data-testid': 'filter-type' }, h('option', { value: '' }, 'any'));
    const limitSel = h('select', { id: 'f-limit', 'data-testid': 'filter-limit' }, [10, 20, 50, 100].map((n) => h('option', { value: n }, n)));
    const openId = h('input', { id: 'open-id', type: 'number', min: 1, step: 1, style: 'width:7rem', 'data-testid': 'open-id' });
    const tbody = h('tbody', {});
    const errors = h('div');
    const pageInfo = h('span', { 'data-testid': 'results-page-info', 'aria-live': 'polite' });
    const prev = h('button', { type: 'button', 'data-testid': 'results-prev' }, '← Newer');
    const next = h('button', { type: 'button', 'data-testid': 'results-next' }, 'Older →');
    const picked = new Set();
    const compareBtn = h('button', { type: 'button', class: 'primary', 'data-testid': 'compare-selected', disabled: true,
      onclick: () => app.navigate(`/compare?ids=${[...picked].sort((a, b) => a - b).join(',')}`) }, 'Compare selected');
    const syncCompare = () => { compareBtn.disabled = picked.size < 2; compareBtn.textContent = `Compare selected (${picked.size})`; };

    root.append(
      h('div', { class: 'page-head' }, h('h1', {}, 'Results')),
      h('section', { class: 'card' },
        h('div', { class: 'toolbar', role: 'search', 'aria-label': 'Filter experiments' },
          h('label', { for: 'f-status' }, 'Status', statusSel),
          h('label', { for: 'f-type' }, 'Type', typeSel),
          h('label', { for: 'f-limit' }, 'Per page', limitSel),
          h('span', { class: 'spacer' }),
          h('form', { class: 'row', onsubmit: (ev) => { ev.preventDefault(); if (openId.value) app.navigate(`/results/${openId.value}`); } },
            h('label', { for: 'open-id' }, 'Open experiment #', openId), h('button', { type: 'submit' }, 'Open'))),
        errors,
        h('div', { class: 'table-wrap' }, h('table', { 'data-testid': 'results-table' },
          h('thead', {}, h('tr', {}, ['Pick', 'ID', 'Type', 'Name', 'Status', 'Verdict', 'Controller', 'Key metric', 'Submitted by', 'Created', 'Finished']
            .map((c) => h('th', { scope: 'col', class: c === 'ID' || c === 'Key metric' ? 'num' : null }, c)))),
          tbody)),
        h('div', { class: 'pager' }, prev, next, pageInfo, h('span', { class: 'spacer' }), compareBtn)));

    statusSel.value = f.status;
    limitSel.value = String(f.limit);
    loadPlanSchema().then((s) => experimentTypes(s), () => experimentTypes(null)).then((types) => {
      typeSel.append(...types.map((t) => h('option', { value: t }, t)));
      typeSel.value = f.type;
    });

    const setUrl = () => {
      const q = new URLSearchParams();
      if (f.status) q.set('status', f.status);
      if (f.type) q.set('type', f.type);
      if (f.limit !== 20) q.set('limit', f.limit);
      if (f.offset) q.set('offset', f.offset);
      const s = q.toString();
      history.replaceState(null, '', `#/results${s ? `?${s}` : ''}`);
    };

    const load = throttle(async () => {
      try {
        const r = await get('/experiments', { status: f.status, type: f.type, limit: f.limit, offset: f.offset });
        errors.replaceChildren();
        if (!r.items.length) {
          replace(tbody, h('tr', {}, h('td', { colspan: 11, class: 'empty' }, 'No experiments match.')));
        } else {
          replace(tbody, r.items.map((e) => {
            const km = KEY_METRIC[e.type];
            const mv = e.metrics && km && km in e.metrics ? `${km} = ${fmt(e.metrics[km])}${unitOf(km) ? ` ${unitOf(km)}` : ''}` : '';
            const v = verdictOf(e);
            const pick = h('input', { type: 'checkbox', class: 'compare-pick', checked: picked.has(e.id), 'data-testid': `compare-pick-${e.id}`,
              'aria-label': `Pick experiment ${e.id} to compare`,
              onchange: () => { if (pick.checked) picked.add(e.id); else picked.delete(e.id); syncCompare(); } });
            return h('tr', { 'data-testid': `results-row-${e.id}` },
              h('td', {}, pick),
              h('td', { class: 'num' }, h('a', { href: `#/results/${e.id}`, 'data-testid': `results-link-${e.id}` }, `#${e.id}`)),
              h('td', {}, e.type),
              h('td', {}, e.plan?.name || ''),
              h('td', {}, badge(e.status, `status-${e.id}`), e.trip?.reason ? h('span', { class: 'muted' }, ` ${e.trip.reason}`) : null),
              h('td', {}, v.status === 'pending' ? '' : h('span', { class: `badge badge-${v.status === 'pass' ? 'completed' : 'failed'}`, 'data-testid': `verdict-${e.id}`, 'data-state': v.status, title: v.reasons.join('; ') }, v.status.toUpperCase())),
              h('td', {}, h('code', {}, controllerOf(e.plan))),
              h('td', { class: 'num' }, h('code', {}, mv)),
              h('td', {}, e.submitted_by),
              h('td', {}, fmtTime(e.created_at)),
              h('td', {}, fmtTime(e.finished_at)));
          }));
        }
        const from = r.total ? r.offset + 1 : 0;
        const to = r.offset + r.items.length;
        pageInfo.textContent = `${from}–${to} of ${r.total}`;
        prev.disabled = r.offset === 0;
        next.disabled = to >= r.total;
      } catch (e) {
        replace(errors, errorBox(e));
      }
    }, 400);

    const refilter = () => {
      f.status = statusSel.value;
      f.type = typeSel.value;
      f.limit = Number(limitSel.value);
      f.offset = 0;
      setUrl();
      load();
    };
    statusSel.addEventListener('change', refilter);
    typeSel.addEventListener('change', refilter);
    limitSel.addEventListener('change', refilter);
    prev.addEventListener('click', () => { f.offset = Math.max(0, f.offset - f.limit); setUrl(); load(); });
    next.addEventListener('click', () => { f.offset += f.limit; setUrl(); load(); });

    load();
    const off = bus.on('queue', load);
    const poll = setInterval(load, 10000);
    return () => { off(); clearInterval(poll); };
  },
};
