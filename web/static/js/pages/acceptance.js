// Acceptance (issue 14): the joints (serial, variant, profile, firmware, calibration and its due
// date, the last acceptance's verdict), forms to add a joint with its first calibration and to
// add a calibration version, the form that queues an acceptance (a joint and a recipe), and
// the acceptances so far. A viewer sees all of it but the forms.

import { get, post, errorBox, showNotice } from '../api.js';
import { h, replace, badge, throttle } from '../dom.js';
import { bus, state } from '../store.js';
import { fmtTime } from '../units.js';
import { calibrationState, checkCalibration, checkJoint, countsText, todayUtc } from '../acceptance_model.js';
import { calibrationEl, canOperate, nest, simpleForm, verdictEl, viewerNote } from '../acceptance_ui.js';

/** The calibration fields of a form; `prefix` "calibration." when nested in the joint's form. */
function calibrationFields(prefix, group) {
  const today = todayUtc();
  const nextYear = `${Number(today.slice(0, 4)) + 1}${today.slice(4)}`;
  return [
    { name: `${prefix}sensor_serial`, label: 'Torque sensor serial', group, attrs: { autocomplete: 'off' } },
    { name: `${prefix}calibrated_on`, label: 'Calibrated on', group, value: today, hint: 'YYYY-MM-DD (UTC)', attrs: { placeholder: 'YYYY-MM-DD', inputmode: 'numeric' } },
    { name: `${prefix}due_on`, label: 'Due on', group, value: nextYear, hint: 'YYYY-MM-DD: after it, acceptances of this joint are refused', attrs: { placeholder: 'YYYY-MM-DD', inputmode: 'numeric' } },
    { name: `${prefix}scale`, label: 'Scale', group, value: '1', hint: 'sensor reading × scale (dimensionless)', attrs: { inputmode: 'decimal' } },
    { name: `${prefix}offset_Nm`, label: 'Offset [N·m]', group, value: '0', attrs: { inputmode: 'decimal' } },
  ];
}

export default {
  title: 'Acceptance',
  async mount(root, { query }, app) {
    const offs = [];
    const errors = h('div');
    const jointsBody = h('tbody', {});
    const dueWarning = h('div', { 'data-testid': 'due-warning' });
    const listBody = h('tbody', {});
    const formsBox = h('div', { class: 'grid grid-2', style: 'margin-top:1rem' });
    const queueBox = h('div');
    root.append(
      h('div', { class: 'page-head' }, h('h1', {}, 'Acceptance')),
      errors,
      h('section', { class: 'card', 'aria-labelledby': 'j-h' },
        h('h2', { id: 'j-h' }, 'Joints'),
        dueWarning,
        h('div', { class: 'table-wrap' }, h('table', { 'data-testid': 'joints-table' },
          h('thead', {}, h('tr', {}, ['Serial', 'Variant', 'Profile', 'Firmware', 'Calibration', 'Last acceptance', 'Created']
            .map((c) => h('th', { scope: 'col', class: 'nowrap' }, c)))),
          jointsBody))),
      h('section', { class: 'card', 'aria-labelledby': 'run-h' }, h('h2', { id: 'run-h' }, 'Run an acceptance'), queueBox),
      formsBox,
      h('section', { class: 'card', style: 'margin-top:1rem', 'aria-labelledby': 'a-h' },
        h('h2', { id: 'a-h' }, 'Acceptances'),
        h('div', { class: 'table-wrap' }, h('table', { 'data-testid': 'acceptances-table' },
          h('thead', {}, h('tr', {}, ['ID', 'Serial', 'Recipe', 'Calibration', 'State', 'Verdict', 'Counts', 'Submitted', 'Finished']
            .map((c) => h('th', { scope: 'col', class: c === 'ID' ? 'num' : null }, c)))),
          listBody))));

    let joints = [];
    let recipes = null;
    let recipesError = null;

    const renderJoints = () => {
      const today = todayUtc();
      const due = joints.filter((j) => ['past_due', 'none', 'invalid'].includes(calibrationState(j.calibration, today).state));
      replace(dueWarning, due.length ? h('div', { class: 'due-alert', role: 'alert', 'data-testid': 'calibration-warning' },
        h('strong', {}, due.length === 1 ? '1 joint cannot be accepted: ' : `${due.length} joints cannot be accepted: `),
        due.map((j, i) => [i ? '; ' : '', h('code', {}, j.serial), ` ${calibrationState(j.calibration, today).text}`])) : null);
      if (!joints.length) {
        replace(jointsBody, h('tr', {}, h('td', { colspan: 7, class: 'empty' }, 'No joints yet.')));
        return;
      }
      replace(jointsBody, joints.map((j) => {
        const c = calibrationState(j.calibration, today);
        const la = j.last_acceptance;
        return h('tr', { 'data-testid': `joint-row-${j.serial}`, class: c.state === 'past_due' ? 'past-due' : null, 'data-calibration': c.state },
          h('th', { scope: 'row' }, h('a', { href: `#/acceptance/joint/${encodeURIComponent(j.serial)}`, 'data-testid': `joint-link-${j.serial}` }, j.serial)),
          h('td', { class: 'nowrap' }, j.variant), h('td', { class: 'nowrap' }, j.profile), h('td', { class: 'nowrap' }, j.firmware_version),
          h('td', {}, calibrationEl(j.calibration, `joint-calibration-${j.serial}`),
            j.calibration ? h('span', { class: 'detail muted' }, `sensor ${j.calibration.sensor_serial}, calibrated ${j.calibration.calibrated_on}`) : null),
          h('td', {}, la
            ? h('span', { class: 'row' }, verdictEl(la.verdict, `joint-verdict-${j.serial}`),
              h('a', { href: `#/acceptance/${la.id}` }, `#${la.id}`), h('span', { class: 'muted' }, `${la.state}${la.finished_at ? ` · ${fmtTime(la.finished_at)}` : ''}`))
            : h('span', { class: 'muted' }, 'none')),
          h('td', {}, fmtTime(j.created_at)));
      }));
    };

    const renderList = (list) => {
      if (!list.length) {
        replace(listBody, h('tr', {}, h('td', { colspan: 9, class: 'empty' }, 'No acceptance has been queued.')));
        return;
      }
      replace(listBody, [...list].sort((a, b) => b.id - a.id).map((a) => h('tr', { 'data-testid': `acceptance-row-${a.id}` },
        h('td', { class: 'num' }, h('a', { href: `#/acceptance/${a.id}`, 'data-testid': `acceptance-link-${a.id}` }, `#${a.id}`)),
        h('td', {}, h('a', { href: `#/acceptance/joint/${encodeURIComponent(a.serial)}` }, a.serial)),
        h('td', {}, `${a.recipe?.name ?? '—'} v${a.recipe?.version ?? '?'}`),
        h('td', {}, a.calibration_version === null || a.calibration_version === undefined ? '—' : `v${a.calibration_version}`),
        h('td', {}, badge(a.state, `acceptance-state-${a.id}`)),
        h('td', {}, verdictEl(a.state === 'finished' ? a.verdict : a.verdict === 'PASS' ? null : a.verdict, `acceptance-verdict-${a.id}`)),
        h('td', {}, countsText(a.counts)),
        h('td', {}, fmtTime(a.submitted_at)),
        h('td', {}, fmtTime(a.finished_at)))));
    };

    const load = throttle(async () => {
      try {
        const [j, a] = await Promise.all([get('/joints'), get('/acceptance')]);
        joints = Array.isArray(j?.joints) ? j.joints : [];
        errors.replaceChildren();
        renderJoints();
        renderList(Array.isArray(a?.acceptances) ? a.acceptances : []);
        renderForms();
        root.dataset.ready = 'true';
      } catch (e) {
        replace(errors, errorBox(e));
      }
    }, 300);

    // ---- forms (operator) ----
    let jointForm = null;
    let pendingCalibration = null; // a joint added whose calibration was refused
    let calForm = null;
    let queueForm = null;
    let renderedFor = null;
    function renderForms() {
      const can = canOperate();
      const key = `${can}|${joints.map((j) => `${j.serial}:${j.calibration?.version ?? 0}`).join(',')}|${recipes ? recipes.length : recipesError ? 'x' : '-'}`;
      if (key === renderedFor) return; // keep what is being typed
      renderedFor = key;
      if (can === false) {
        replace(formsBox);
        replace(queueBox, viewerNote('queueing an acceptance'));
        formsBox.append(h('section', { class: 'card' }, h('h2', {}, 'Joints and calibrations'), viewerNote('adding a joint or a calibration')));
        return;
      }
      const serialOptions = joints.map((j) => {
        const c = calibrationState(j.calibration);
        const note = c.state === 'past_due' ? ' (calibration PAST DUE)' : c.state === 'none' ? ' (no calibration)' : '';
        return { value: j.serial, label: `${j.serial}${note}` };
      });
      const keep = (f, name) => f?.inputs[name]?.value;

      // Queue an acceptance.
      const prevQ = { serial: keep(queueForm, 'serial') ?? query.get('serial') ?? '', recipe: keep(queueForm, 'recipe') ?? '' };
      if (!joints.length || !recipes?.length) {
        replace(queueBox, h('p', { class: 'empty', 'data-testid': 'queue-acceptance-empty' },
          !joints.length ? 'Add a joint first (below).' : recipesError ? `No recipes: ${recipesError.message}` : recipes ? 'The daemon has no recipes (rigs/recipes).' : 'loading the recipes…'));
        queueForm = null;
      } else {
        const recipeInfo = h('p', { class: 'muted', 'data-testid': 'recipe-tests' });
        const calInfo = h('p', { 'data-testid': 'queue-calibration' });
        queueForm = simpleForm({
          extra: [calInfo, recipeInfo],
          id: 'qa', testid: 'queue-acceptance', legend: 'Run an acceptance', submitLabel: 'Queue the acceptance',
          fields: [
            { name: 'serial', label: 'Joint', options: serialOptions, value: prevQ.serial || serialOptions[0].value },
            { name: 'recipe', label: 'Recipe', value: prevQ.recipe || recipes[0].name,
              options: recipes.map((r) => ({ value: r.name, label: `${r.name} v${r.version} · ${r.controller} · ${r.tests?.length ?? 0} tests · sha256 ${String(r.hash).slice(0, 12)}…` })) },
          ],
          onSubmit: async (f) => {
            try {
              const a = await post('/acceptance', { serial: f.inputs.serial.value, recipe: f.inputs.recipe.value });
              app.navigate(`/acceptance/${a.id}`);
            } catch (e) { f.setError(e); }
          },
        });
        const sync = () => {
          const r = recipes.find((x) => x.name === queueForm.inputs.recipe.value);
          recipeInfo.textContent = r ? `Tests, in order: ${(r.tests || []).join(', ')}.` : '';
          const j = joints.find((x) => x.serial === queueForm.inputs.serial.value);
          const c = calibrationState(j?.calibration);
          replace(calInfo, j ? h('span', { class: 'cal-state', 'data-state': c.state }, c.text) : null);
        };
        queueForm.inputs.recipe.addEventListener('change', sync);
        queueForm.inputs.serial.addEventListener('change', sync);
        sync();
        replace(queueBox, h('p', { class: 'muted' }, 'The battery runs in the queue like any experiment (cancel, abort, pause and the e-stop apply); its measurements appear live on its page.'),
          queueForm.el);
      }

      // Add a joint with its first calibration.
      const prevJ = jointForm ? jointForm.values() : null;
      jointForm = simpleForm({
        id: 'nj', testid: 'joint-form', legend: 'Add a joint', submitLabel: 'Add the joint',
        fields: [
          { name: 'serial', label: 'Serial', attrs: { autocomplete: 'off', required: true } },
          { name: 'variant', label: 'Variant', value: 'default' },
          { name: 'profile', label: 'Nominal profile', value: state.health?.profile || 'default', hint: 'a rig profile name' },
          { name: 'firmware_version', label: 'Firmware version', hint: 'optional' },
          ...calibrationFields('calibration.', 'First calibration of the torque sensor'),
        ],
        // Two requests (POST /joints takes the record only): the joint, then its calibration.
        // When the calibration is refused the joint exists without one; submitting again then
        // adds the calibration only.
        onSubmit: async (f) => {
          const v = nest(f.values());
          const checked = checkJoint(v);
          if (checked.errors.length) { f.showErrors(checked.errors); return; }
          const { calibration, ...record } = checked.value;
          if (!record.firmware_version) delete record.firmware_version;
          try {
            if (pendingCalibration !== record.serial) await post('/joints', record);
            pendingCalibration = record.serial;
          } catch (e) { f.setError(e); return; }
          try {
            const c = await post(`/joints/${encodeURIComponent(record.serial)}/calibrations`, calibration);
            pendingCalibration = null;
            showNotice(`Added joint ${record.serial} with calibration v${c.version} (due ${c.due_on}).`, errors, 'joint-added');
            for (const n of ['serial', 'firmware_version', 'calibration.sensor_serial']) f.inputs[n].value = '';
          } catch (e) {
            f.setError(e);
            showNotice(`Joint ${record.serial} was added without a calibration: correct the calibration and submit again to add it.`, f.el.firstElementChild, 'joint-without-calibration');
          }
          load();
        },
      });
      if (prevJ) for (const [k, v] of Object.entries(prevJ)) jointForm.inputs[k].value = v;

      // Add a calibration version to a joint.
      const prevC = calForm ? calForm.values() : null;
      if (joints.length) {
        calForm = simpleForm({
          id: 'nc', testid: 'calibration-form', legend: 'Add a calibration', submitLabel: 'Add the calibration',
          fields: [
            { name: 'serial', label: 'Joint', options: serialOptions, value: prevC?.serial ?? serialOptions[0].value },
            ...calibrationFields('', null),
          ],
          onSubmit: async (f) => {
            const v = f.values();
            const checked = checkCalibration(v);
            if (checked.errors.length) { f.showErrors(checked.errors); return; }
            try {
              const c = await post(`/joints/${encodeURIComponent(v.serial)}/calibrations`, checked.value);
              showNotice(`Added calibration v${c.version} to ${v.serial} (due ${c.due_on}).`, errors, 'calibration-added');
              f.inputs.sensor_serial.value = '';
              load();
            } catch (e) { f.setError(e); }
          },
        });
        if (prevC) for (const [k, v] of Object.entries(prevC)) if (calForm.inputs[k]) calForm.inputs[k].value = v;
      } else {
        calForm = null;
      }
      replace(formsBox,
        h('section', { class: 'card', 'aria-labelledby': 'nj-h' }, h('h2', { id: 'nj-h' }, 'Add a joint'), jointForm.el),
        h('section', { class: 'card', 'aria-labelledby': 'nc-h' }, h('h2', { id: 'nc-h' }, 'Add a calibration'),
          h('p', { class: 'muted' }, 'A calibration is never changed: a new one is a new version, and acceptances use the newest.'),
          calForm ? calForm.el : h('p', { class: 'empty' }, 'Add a joint first.')));
    }

    get('/recipes').then((r) => {
      recipes = Array.isArray(r?.recipes) ? r.recipes : [];
      const bad = Array.isArray(r?.errors) ? r.errors : [];
      if (bad.length) errors.append(h('div', { class: 'warning-box', role: 'alert', 'data-testid': 'recipe-errors' },
        h('strong', {}, 'Recipe files the daemon refused: '), bad.map((x, i) => [i ? '; ' : '', h('code', {}, x.file), `: ${x.message}`])));
      renderForms();
    },
      (e) => { recipesError = e; recipes = null; renderForms(); });
    await load();
    offs.push(bus.on('acceptance', (m) => { if (m.state) load(); }), bus.on('role', () => renderForms()));
    const poll = setInterval(load, 10000);
    return () => { clearInterval(poll); offs.forEach((off) => off()); };
  },
};
