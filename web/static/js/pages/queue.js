// Queue: the running experiment (abort), the queued list (move up/down, cancel), pause/resume,
// and the submit form generated from GET /plan-schema with a JSON preview / fallback.

import { get, post, showError, errorBox, showNotice } from '../api.js';
import { h, replace, badge, throttle } from '../dom.js';
import { bus, state, isFresh, sinceLastUpdate } from '../store.js';
import { createForm } from '../form.js';
import { loadPlanSchema, controllerOf } from '../plan.js';
import { fmtTime } from '../units.js';
import { progressLine } from '../progress.js';

export default {
  title: 'Queue',
  async mount(root, { query } = { query: new URLSearchParams() }) {
    const offs = [];
    const fromId = query?.get('from') ? Number(query.get('from')) : null;
    const exampleSel = h('select', { id: 'example-plan', 'data-testid': 'example-plan', disabled: true }, h('option', { value: '' }, 'loading…'));
    const sourceNote = h('div', { 'aria-live': 'polite', 'data-testid': 'plan-source' });
    const runningBox = h('div', { 'data-testid': 'queue-running' });
    const stateBadge = h('span', { 'data-testid': 'queue-state' });
    const pauseBtn = h('button', { type: 'button', 'data-testid': 'queue-pause' }, 'Pause queue');
    const resumeBtn = h('button', { type: 'button', 'data-testid': 'queue-resume' }, 'Resume queue');
    const list = h('ol', { class: 'queue-list', 'data-testid': 'queue-list', 'aria-label': 'Queued experiments, next first' });
    const queueErrors = h('div');
    const formHost = h('div', { 'data-testid': 'plan-form' }, h('p', { class: 'empty' }, 'loading the plan schema…'));
    const formErrors = h('div', { 'aria-live': 'assertive' });
    const submitResult = h('div', { 'aria-live': 'polite', 'data-testid': 'submit-result' });
    const jsonArea = h('textarea', { id: 'plan-json', rows: 24, spellcheck: 'false', 'data-testid': 'plan-json', 'aria-describedby': 'plan-json-hint' });
    const submitBtn = h('button', { type: 'submit', class: 'primary', 'data-testid': 'submit-plan', disabled: true }, 'Submit plan');
    const submitJsonBtn = h('button', { type: 'button', 'data-testid': 'submit-json' }, 'Submit this JSON');
    const loadJsonBtn = h('button', { type: 'button', 'data-testid': 'load-json', disabled: true }, 'Load JSON into the form');

    root.append(
      h('div', { class: 'page-head' }, h('h1', {}, 'Queue'), stateBadge, pauseBtn, resumeBtn),
      queueErrors,
      h('section', { class: 'card', 'aria-labelledby': 'q-h' },
        h('h2', { id: 'q-h' }, 'Running and queued'), runningBox, list),
      h('section', { class: 'card', 'aria-labelledby': 's-h' },
        h('h2', { id: 's-h' }, 'Submit an experiment'),
        h('div', { class: 'toolbar' }, h('label', { for: 'example-plan' }, 'Load an example plan (rigs/plans)', exampleSel)),
        sourceNote,
        h('div', { class: 'grid grid-2' },
          h('form', { novalidate: true, 'aria-labelledby': 's-h', onsubmit: (ev) => { ev.preventDefault(); submitForm(); } },
            formHost, formErrors, h('div', { class: 'row', style: 'margin-top:0.75rem' }, submitBtn), submitResult),
          h('div', {},
            h('label', { for: 'plan-json', style: 'font-weight:700' }, 'Plan as JSON'),
            h('p', { class: 'hint muted', id: 'plan-json-hint' }, 'Follows the form as you edit it. Edit it to submit JSON directly, or load it into the form.'),
            jsonArea,
            h('div', { class: 'row', style: 'margin-top:0.5rem' }, submitJsonBtn, loadJsonBtn)))));

    // ---- queue ----
    const details = new Map();
    const act = async (fn, okText) => {
      queueErrors.replaceChildren();
      try {
        await fn();
        if (okText) showNotice(okText, queueErrors);
      } catch (e) {
        queueErrors.append(errorBox(e));
      }
      refresh();
    };

    const renderQueue = (q) => {
      if (!isFresh()) {
        replace(stateBadge, h('span', { class: 'badge badge-unknown', 'data-testid': 'queue-state-badge', 'data-state': 'unknown' },
          `queue state unknown (last update ${sinceLastUpdate()} ago)`));
        replace(runningBox, h('p', { class: 'empty', 'data-testid': 'queue-unknown' },
          `Unknown: the daemon does not answer (last update ${sinceLastUpdate()} ago). The last known queue is shown below; it may be out of date.`));
        return;
      }
      const paused = q.paused;
      replace(stateBadge, h('span', { class: `badge badge-${paused ? 'paused' : 'open'}`, 'data-testid': 'queue-state-badge',
        'data-state': paused ? 'paused' : 'accepting' }, paused ? 'queue paused' : 'queue running'));
      pauseBtn.hidden = paused;
      resumeBtn.hidden = !paused;
      if (q.running !== null && q.running !== undefined) {
        const e = details.get(q.running);
        replace(runningBox, h('div', { class: 'running-box' },
          badge('running', `status-${q.running}`),
          h('a', { href: `#/results/${q.running}` }, `#${q.running}`),
          h('strong', {}, e ? e.type : ''), e?.plan?.name ? h('span', {}, `“${e.plan.name}”`) : null,
          e ? h('span', { class: 'muted' }, `controller ${controllerOf(e.plan)} · started ${fmtTime(e.started_at)} · by ${e.submitted_by}`) : null,
          h('span', { class: 'spacer' }),
          progressLine(q.running, e),
          h('button', { type: 'button', class: 'danger', 'data-testid': 'abort-running', 'aria-label': `Abort running experiment ${q.running}`,
            onclick: () => act(() => post(`/experiments/${q.running}/abort`), `Abort requested for #${q.running}.`) }, 'Abort')));
      } else {
        const why = q.paused_reason ?? null;
        replace(runningBox, h('p', { class: 'empty' }, state.supervisor?.state === 'tripped'
          ? 'Nothing running: the supervisor is tripped.' : paused ? `Nothing running: the queue is paused${why ? `: ${why}` : ''}.` : 'Nothing running.'));
      }
      if (!q.order.length) {
        replace(list, h('li', { class: 'empty' }, 'The queue is empty.'));
        return;
      }
      replace(list, q.order.map((id, pos) => {
        const e = details.get(id);
        return h('li', { 'data-testid': `queue-item-${id}` },
          h('span', { class: 'pos', 'aria-label': `position ${pos}` }, String(pos)),
          badge('queued', `status-${id}`),
          h('span', { class: 'what' },
            h('a', { href: `#/results/${id}` }, `#${id}`), ' ',
            h('strong', {}, e ? e.type : '…'), e?.plan?.name ? ` “${e.plan.name}”` : '',
            e ? h('span', { class: 'muted' }, ` · ${controllerOf(e.plan)} · by ${e.submitted_by} · ${fmtTime(e.created_at)}`) : null),
          h('button', { type: 'button', class: 'small', disabled: pos === 0, 'data-testid': `move-up-${id}`, 'aria-label': `Move experiment ${id} up`,
            onclick: () => act(() => post('/queue/move', { id, position: pos - 1 })) }, '↑ Up'),
          h('button', { type: 'button', class: 'small', disabled: pos === q.order.length - 1, 'data-testid': `move-down-${id}`, 'aria-label': `Move experiment ${id} down`,
            onclick: () => act(() => post('/queue/move', { id, position: pos + 1 })) }, '↓ Down'),
          h('button', { type: 'button', class: 'small danger', 'data-testid': `cancel-${id}`, 'aria-label': `Cancel experiment ${id}`,
            onclick: () => act(() => post(`/experiments/${id}/cancel`), `Cancelled #${id}.`) }, 'Cancel'));
      }));
    };

    let lastQueue = null;
    const refresh = throttle(async () => {
      try {
        const q = await get('/queue');
        lastQueue = q;
        const ids = [...q.order, ...(q.running !== null && q.running !== undefined ? [q.running] : [])];
        const missing = ids.filter((id) => !details.has(id) || details.get(id).status !== (id === q.running ? 'running' : 'queued'));
        if (missing.length) {
          const listed = await get('/experiments', { status: 'queued', limit: 1000 });
          for (const e of listed.items) details.set(e.id, e);
          if (q.running !== null && q.running !== undefined) details.set(q.running, await get(`/experiments/${q.running}`));
        }
        renderQueue(q);
      } catch (e) {
        queueErrors.replaceChildren(errorBox(e));
      }
    }, 300);
    refresh();
    offs.push(bus.on('queue', refresh), bus.on('supervisor', () => lastQueue && renderQueue(lastQueue)),
      bus.on('timing', () => lastQueue && renderQueue(lastQueue)));
    const tick = setInterval(() => { if (lastQueue) renderQueue(lastQueue); }, 1000);
    const poll = setInterval(refresh, 5000);
    pauseBtn.addEventListener('click', () => act(() => post('/queue/pause'), 'Queue paused: the running experiment continues.'));
    resumeBtn.addEventListener('click', () => act(() => post('/queue/resume'), 'Queue resumed.'));

    // ---- submit ----
    let form = null;
    const syncJson = () => {
      if (!form) return;
      jsonArea.value = JSON.stringify(form.getValue() ?? {}, null, 2);
    };

    const submit = async (plan, fromForm) => {
      formErrors.replaceChildren();
      submitResult.replaceChildren();
      submitBtn.disabled = true;
      submitJsonBtn.disabled = true;
      try {
        const e = await post('/experiments', plan);
        details.set(e.id, e);
        replace(submitResult, h('div', { class: 'notice', role: 'status' },
          h('div', { class: 'msg' }, `Submitted experiment `, h('a', { href: `#/results/${e.id}`, 'data-testid': 'submitted-link', 'data-id': e.id }, `#${e.id}`),
            ` (${e.type}), ${e.status}${e.queue_position !== null && e.queue_position !== undefined ? `, queue position ${e.queue_position}` : ''}.`)));
        refresh();
      } catch (err) {
        formErrors.append(errorBox(err));
        if (fromForm && form && err.field) form.showErrors([{ path: err.field, message: err.message }]);
      } finally {
        submitBtn.disabled = !form;
        submitJsonBtn.disabled = false;
      }
    };

    function submitForm() {
      if (!form) return;
      const errors = form.validate();
      if (errors.length) { form.focusSummary(); return; }
      submit(form.getValue(), true);
    }

    /** Puts `plan` into the form and the JSON box, with a note of where it came from. */
    function loadPlan(plan, note) {
      formErrors.replaceChildren();
      jsonArea.value = JSON.stringify(plan, null, 2);
      if (form) {
        form.setValue(plan);
        const w = form.warnings();
        if (w.length) formErrors.append(errorBox({ message: w.join('; ') }));
        syncJson();
      }
      replace(sourceNote, h('p', { class: 'notice', role: 'status' }, h('span', { class: 'msg' }, note)));
    }

    // ---- example plans (GET /plans/examples) ----
    let examples = [];
    get('/plans/examples').then((r) => {
      examples = Array.isArray(r?.plans) ? r.plans : [];
      replace(exampleSel, h('option', { value: '' }, examples.length ? '— choose —' : 'none'),
        examples.map((x, i) => h('option', { value: String(i) }, `${x.file}: ${x.plan?.name || x.plan?.type || ''}`)));
      exampleSel.disabled = !examples.length;
    }, (e) => {
      replace(exampleSel, h('option', { value: '' }, e instanceof Error && e.status === 404 ? 'this daemon serves none' : 'could not load'));
    });
    exampleSel.addEventListener('change', () => {
      const x = examples[Number(exampleSel.value)];
      if (exampleSel.value !== '' && x) loadPlan(x.plan, `Loaded the example plan ${x.file}; edit it, then submit.`);
    });

    submitJsonBtn.addEventListener('click', () => {
      let plan;
      try {
        plan = JSON.parse(jsonArea.value);
      } catch (e) {
        formErrors.replaceChildren(errorBox({ message: `the JSON does not parse: ${e.message}` }));
        return;
      }
      submit(plan, false);
    });
    loadJsonBtn.addEventListener('click', () => {
      formErrors.replaceChildren();
      try {
        form.setValue(JSON.parse(jsonArea.value));
        const w = form.warnings();
        if (w.length) formErrors.append(errorBox({ message: w.join('; ') }));
        syncJson();
      } catch (e) {
        formErrors.append(errorBox({ message: `the JSON does not parse: ${e.message}` }));
      }
    });

    try {
      const schema = await loadPlanSchema();
      form = createForm(schema, { idPrefix: 'plan', rootLabel: 'Experiment type', testid: 'generated-form', onChange: syncJson,
        collapsed: ['rig', 'safety', 'recording'] });
      replace(formHost, form.element);
      submitBtn.disabled = false;
      loadJsonBtn.disabled = false;
      syncJson();
      if (fromId) {
        try {
          const src = await get(`/experiments/${fromId}`);
          loadPlan(src.plan, `Editing a copy of experiment #${fromId}'s plan (${src.type}); submitting makes a new experiment.`);
        } catch (e) {
          formErrors.append(errorBox(e));
        }
      }
    } catch (e) {
      replace(formHost, h('p', { class: 'empty' }, 'The plan schema could not be loaded; write the plan as JSON on the right.'));
      formErrors.append(errorBox(e));
      jsonArea.value = JSON.stringify({ type: 'step' }, null, 2);
    }

    return () => {
      clearInterval(poll);
      clearInterval(tick);
      offs.forEach((off) => off());
    };
  },
};
