// DOM pieces the acceptance pages share: verdict badges, the calibration warning, small forms
// whose API errors land at the field they name, and fetching the certificate and the report
// with the bearer token (a plain link cannot carry it).

import { API, ApiError, errorBox, token } from './api.js';
import { h, replace } from './dom.js';
import { state } from './store.js';
import { calibrationState, fieldFor, verdictBadge } from './acceptance_model.js';

/** A verdict badge ("PASS", "FAIL", ...) in the verdict colours; the verdict also as data-state. */
export function verdictEl(v, testid, big = false) {
  const b = verdictBadge(v);
  return h('span', { class: `badge badge-${b.cls}${big ? ' badge-big' : ''}`, 'data-testid': testid, 'data-state': b.state }, b.label);
}

/** The calibration cell: version, due date and its state (PAST DUE loud). */
export function calibrationEl(cal, testid) {
  const c = calibrationState(cal);
  if (!cal) return h('span', { class: 'cal-state', 'data-state': c.state, 'data-testid': testid }, 'none');
  const label = { past_due: 'PAST DUE', due_today: 'due today', due_soon: `due in ${c.days} d`, ok: 'valid', invalid: 'bad date' }[c.state];
  return h('span', { 'data-testid': testid },
    `v${cal.version} · due ${cal.due_on} `,
    h('span', { class: c.state === 'past_due' ? 'badge badge-error' : 'cal-state', 'data-state': c.state, title: c.text }, label));
}

/** Whether the signed-in caller may create and queue (operator or admin); null when unknown. */
export const canOperate = () => (state.auth === false ? true : state.canOperate);

/**
 * A small form: fields [{name, label, type?, hint?, value?, options?, attrs?}] ->
 * {el, inputs: {name: input}, values(), showErrors([{field, message}]), clear(), setError(err)}.
 * setError(ApiError) puts the message at the field that error.field names (fieldFor) and in a
 * box at the form's top naming the field; the box alone when no field fits.
 */
export function simpleForm({ id, fields, submitLabel, onSubmit, testid, legend, extra = null }) {
  const inputs = {};
  const errs = {};
  const rows = {};
  const top = h('div', { 'aria-live': 'assertive', 'data-testid': `${testid}-errors` });
  const submit = h('button', { type: 'submit', class: 'primary', 'data-testid': `${testid}-submit` }, submitLabel);
  const fieldEls = fields.map((f) => {
    const fid = `${id}-${f.name.replace(/\./g, '-')}`;
    const errId = `${fid}-error`;
    const common = { id: fid, name: f.name, 'data-testid': `${testid}-${f.name}`, 'aria-describedby': errId, ...(f.attrs || {}) };
    const input = f.options
      ? h('select', common, f.options.map((o) => h('option', { value: o.value, selected: o.value === f.value }, o.label)))
      : h('input', { type: f.type || 'text', value: f.value ?? '', ...common });
    inputs[f.name] = input;
    errs[f.name] = h('span', { class: 'field-error', id: errId, 'data-testid': `${testid}-error-${f.name}` });
    rows[f.name] = h('div', { class: 'field' }, h('label', { for: fid }, f.label),
      h('div', { class: 'control' }, input, f.hint ? h('span', { class: 'hint' }, f.hint) : null, errs[f.name]));
    return { f, row: rows[f.name] };
  });
  const groups = [];
  let current = null;
  for (const { f, row } of fieldEls) {
    if (f.group) {
      if (!current || current.name !== f.group) { current = { name: f.group, rows: [] }; groups.push(current); }
      current.rows.push(row);
    } else {
      current = null;
      groups.push({ name: null, rows: [row] });
    }
  }
  const clear = () => {
    top.replaceChildren();
    for (const n of Object.keys(inputs)) {
      errs[n].textContent = '';
      inputs[n].removeAttribute('aria-invalid');
      rows[n].classList.remove('invalid');
    }
  };
  const showErrors = (list) => {
    for (const e of list) {
      const n = fieldFor(e.field, Object.keys(inputs));
      if (!n) continue;
      errs[n].textContent = errs[n].textContent ? `${errs[n].textContent}; ${e.message}` : e.message;
      inputs[n].setAttribute('aria-invalid', 'true');
      rows[n].classList.add('invalid');
    }
    const first = list.map((e) => fieldFor(e.field, Object.keys(inputs))).find(Boolean);
    if (first) inputs[first].focus();
  };
  const el = h('form', { class: 'simple-form', novalidate: true, 'data-testid': testid, 'aria-label': legend,
    onsubmit: async (ev) => {
      ev.preventDefault();
      clear();
      submit.disabled = true;
      try { await onSubmit(api); } finally { submit.disabled = false; }
    } },
  top,
  groups.map((g) => (g.name ? h('fieldset', {}, h('legend', {}, g.name), g.rows) : g.rows)),
  extra,
  h('div', { class: 'row' }, submit));
  const api = {
    el, inputs, submit,
    values() {
      const out = {};
      for (const [n, i] of Object.entries(inputs)) out[n] = i.value;
      return out;
    },
    clear,
    showErrors,
    setError(err) {
      top.append(errorBox(err));
      // The daemon's messages begin with the field ("serial: ..."): said once, by the field.
      const message = err instanceof ApiError && err.field && err.message.startsWith(`${err.field}: `) ? err.message.slice(err.field.length + 2) : err?.message;
      if (err instanceof ApiError && err.field) showErrors([{ field: err.field, message }]);
    },
  };
  return api;
}

/** Nested values: {"calibration.due_on": x} -> {calibration: {due_on: x}}. */
export function nest(flat) {
  const out = {};
  for (const [k, v] of Object.entries(flat)) {
    const parts = k.split('.');
    let o = out;
    for (const p of parts.slice(0, -1)) o = (o[p] ??= {});
    o[parts.at(-1)] = v;
  }
  return out;
}

/** GET `path` under /api/v1 with the bearer token; resolves to the Response; ApiError otherwise. */
export async function fetchWithToken(path) {
  let res;
  try {
    res = await fetch(`${API}${path}`, { headers: token.get() ? { Authorization: `Bearer ${token.get()}` } : {} });
  } catch (e) {
    throw new ApiError(0, 'network', `cannot reach the daemon (${e.message})`);
  }
  if (!res.ok) {
    let err = null;
    try { err = (await res.json()).error; } catch { /* not JSON */ }
    throw new ApiError(res.status, err?.code || `http_${res.status}`, err?.message || res.statusText, err?.field ?? null);
  }
  return res;
}

/** Saves what `path` answers as a file named `filename`. */
export async function downloadFile(path, filename) {
  const res = await fetchWithToken(path);
  const url = URL.createObjectURL(await res.blob());
  const a = h('a', { href: url, download: filename });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

/**
 * Opens the certificate (self-contained HTML) in a new tab. With tokens a plain link would be
 * refused (401: the API takes the token in a header only), so it is fetched with the token and
 * shown from a blob. A blob document inherits the dashboard's Content-Security-Policy, which
 * refuses the certificate's inline <style>: its CSS is applied as a constructed style sheet
 * (CSSOM), which that policy allows. The tab is opened at the click, so that no popup blocker
 * stops it; on an error it is closed and the error thrown.
 */
export async function openCertificate(id) {
  const w = window.open('', '_blank');
  if (!w) throw new ApiError(0, 'client', 'the browser blocked the new tab; use "Download certificate"');
  try {
    w.document.title = `certificate #${id}: loading…`;
    const res = await fetchWithToken(`/acceptance/${id}/certificate`);
    const html = await res.text();
    const url = URL.createObjectURL(new Blob([html], { type: 'text/html' }));
    w.location.replace(url);
    await new Promise((resolve, reject) => {
      const t0 = Date.now();
      const poll = setInterval(() => {
        try {
          if (w.closed) { clearInterval(poll); reject(new ApiError(0, 'client', 'the certificate tab was closed')); return; }
          if (w.location.href === url && w.document.readyState === 'complete') {
            clearInterval(poll);
            resolve();
          } else if (Date.now() - t0 > 15000) {
            clearInterval(poll);
            reject(new ApiError(0, 'client', 'the certificate tab did not load within 15 s'));
          }
        } catch { /* navigating */ }
      }, 25);
    });
    const css = [...w.document.querySelectorAll('style')].map((s) => s.textContent).join('\n');
    if (css) {
      const sheet = new w.CSSStyleSheet();
      sheet.replaceSync(css);
      w.document.adoptedStyleSheets = [sheet];
    }
    setTimeout(() => URL.revokeObjectURL(url), 60000);
    return w;
  } catch (e) {
    try { w.close(); } catch { /* gone */ }
    throw e;
  }
}

/** The "Certificate" and "Report" actions of a battery (finished or partial). */
export function certificateActions(a, onError) {
  const name = `acceptance-${a.serial}-${a.id}`;
  return [
    h('button', { type: 'button', class: 'primary', 'data-testid': 'open-certificate',
      onclick: () => openCertificate(a.id).catch(onError) }, 'Open certificate'),
    h('button', { type: 'button', 'data-testid': 'download-certificate',
      onclick: () => downloadFile(`/acceptance/${a.id}/certificate`, `${name}-certificate.html`).catch(onError) }, 'Download certificate'),
    h('button', { type: 'button', 'data-testid': 'download-report',
      onclick: () => downloadFile(`/acceptance/${a.id}/report`, `${name}.ndjson`).catch(onError) }, 'Report (NDJSON)'),
  ];
}

/** An inline note for a viewer where the forms would be. */
export function viewerNote(what) {
  return h('p', { class: 'viewer-note', 'data-testid': 'viewer-note' },
    `Signed in as a viewer: ${what} needs an operator token.`);
}

export { replace };
