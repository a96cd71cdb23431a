// A form generated from a JSON Schema (the API.md subset), for plans and analysis requests.
//
// Mapping:
//   object with properties      -> <fieldset> with <legend> (title), one field per property
//   object with only additionalProperties {schema} -> key/value rows with Add/Remove
//   oneOf                       -> a <select> of the alternatives (title, else the value of the
//                                  single-valued "discriminator" property) and the chosen
//                                  alternative's fields below; fields common to two
//                                  alternatives keep their values on a switch (optional
//                                  ones only when valid)
//   enum (2+ values)            -> <select>; enum of one value / const -> fixed, not shown
//   number / integer            -> <input type=number> (step any / 1), min/max attributes, the
//                                  range (minimum, exclusiveMinimum, maximum) in the hint
//   string / boolean            -> text input / checkbox
//   array of numbers or strings -> one text input, comma-separated
//   array of anything else      -> repeated sub-forms with Add/Remove
//   anything unsupported        -> a JSON textarea for that part
// title -> label (units from the key's suffix appended when the title has none), description ->
// hint (aria-describedby), default -> initial value, required -> "*" and a required error.
// Validation is schema.js's validate(); errors (client or server) land next to their field,
// found by path ("disturbance.amplitude_Nm"), and in a summary at the top.
// $ref (local "#/$defs/x" pointers, as in the daemon's schema) is resolved against the schema
// given to createForm, node by node (schema.js deref), sibling keywords over the target.
// An optional oneOf without a default starts "— not set —" and is left out of the value.

import { h, newId } from './dom.js';
import {
  alternatives, altLabel, defaultValue, deref, discriminatorOf, matchAlternative, normalizeField, pathString,
  rangeHint, typeOfSchema, validate,
} from './schema.js';
import { labelOf, nameOf, unitOf } from './units.js';

const isObject = (v) => v !== null && typeof v === 'object' && !Array.isArray(v);

function labelText(schema, key) {
  if (schema.title) {
    const u = key ? unitOf(key) : '';
    return u && !schema.title.includes('[') ? `${schema.title} [${u}]` : schema.title;
  }
  return key !== undefined ? labelOf(String(key)) : '';
}

function hintText(schema, root) {
  const parts = [];
  if (schema.description) parts.push(schema.description);
  const r = rangeHint(schema);
  if (r) parts.push(`range ${r}`);
  const items = schema.items && typeof schema.items === 'object' ? rangeHint(schema.items, root) : '';
  if (items) parts.push(`each ${items}`);
  return parts.join(' · ');
}

/** The label/hint/error frame around one input. */
function field(schema, path, meta, input, ctx) {
  const p = pathString(path);
  const id = input.id || (input.id = newId(ctx.idPrefix));
  const hint = hintText(schema, ctx.root);
  const hintEl = hint ? h('div', { class: 'hint', id: `${id}-hint` }, hint) : null;
  const errEl = h('div', { class: 'field-error', id: `${id}-err`, 'data-error-for': p });
  input.setAttribute('aria-describedby', [hintEl ? `${id}-hint` : null, `${id}-err`].filter(Boolean).join(' '));
  input.dataset.role = 'input';
  if (!input.dataset.testid) input.dataset.testid = `field-${p || 'root'}`;
  if (meta.required) input.setAttribute('aria-required', 'true');
  return h('div', { class: 'field', 'data-path': p },
    h('label', { for: id },
      meta.label ?? labelText(schema, meta.key),
      meta.required ? h('span', { class: 'req', 'aria-hidden': 'true' }, ' *') : null,
      meta.key !== undefined ? h('span', { class: 'key' }, String(meta.key)) : null),
    h('div', { class: 'control' }, input, hintEl, errEl));
}

function buildNode(schema, path, ctx, meta) {
  schema = deref(schema, ctx.root);
  if (!schema || typeof schema !== 'object') return jsonNode({}, path, ctx, meta);
  if (Array.isArray(schema.oneOf)) return oneOfNode(schema, path, ctx, meta);
  if ('const' in schema || (Array.isArray(schema.enum) && schema.enum.length === 1)) return constNode(schema, path, ctx, meta);
  if (Array.isArray(schema.enum)) return enumNode(schema, path, ctx, meta);
  const type = typeOfSchema(schema);
  if (type === 'object') {
    if (schema.properties) return objectNode(schema, path, ctx, meta);
    if (isObject(deref(schema.additionalProperties, ctx.root))) return mapNode(schema, path, ctx, meta);
    return jsonNode(schema, path, ctx, meta);
  }
  if (type === 'array') {
    const it = schema.items && typeof schema.items === 'object' ? deref(schema.items, ctx.root) : {};
    const itType = typeOfSchema(it, ctx.root);
    if (['number', 'integer', 'string'].includes(itType) && !it.enum && !it.oneOf) return listNode(schema, path, ctx, meta, itType);
    if (itType === 'object' || it.oneOf) return arrayNode(schema, path, ctx, meta);
    return jsonNode(schema, path, ctx, meta);
  }
  if (type === 'number' || type === 'integer') return numberNode(schema, path, ctx, meta, type === 'integer');
  if (type === 'string') return textNode(schema, path, ctx, meta);
  if (type === 'boolean') return booleanNode(schema, path, ctx, meta);
  return jsonNode(schema, path, ctx, meta);
}

function numberNode(schema, path, ctx, meta, integer) {
  const input = h('input', {
    type: 'number', step: integer ? '1' : 'any', inputmode: integer ? 'numeric' : 'decimal',
    min: schema.minimum, max: schema.maximum, oninput: ctx.changed,
  });
  return {
    el: field(schema, path, meta, input, ctx),
    get() {
      if (input.value === '') {
        if (input.validity.badInput) ctx.parseError(path, 'is not a number');
        return undefined;
      }
      return Number(input.value);
    },
    set(v) { input.value = typeof v === 'number' && Number.isFinite(v) ? String(v) : ''; },
  };
}

function textNode(schema, path, ctx, meta) {
  const input = h('input', { type: 'text', autocomplete: 'off', spellcheck: 'false', oninput: ctx.changed });
  const keepEmpty = meta.required || 'default' in schema;
  return {
    el: field(schema, path, meta, input, ctx),
    get() { return input.value === '' && !keepEmpty ? undefined : input.value; },
    set(v) { input.value = v === undefined || v === null ? '' : String(v); },
  };
}

function booleanNode(schema, path, ctx, meta) {
  if (meta.required || 'default' in schema) {
    const input = h('input', { type: 'checkbox', onchange: ctx.changed });
    return {
      el: field(schema, path, meta, input, ctx),
      get() { return input.checked; },
      set(v) { input.checked = v === true; },
    };
  }
  const sel = h('select', { onchange: ctx.changed },
    h('option', { value: '' }, '— not set —'), h('option', { value: 'true' }, 'true'), h('option', { value: 'false' }, 'false'));
  return {
    el: field(schema, path, meta, sel, ctx),
    get() { return sel.value === '' ? undefined : sel.value === 'true'; },
    set(v) { sel.value = v === true ? 'true' : v === false ? 'false' : ''; },
  };
}

function enumNode(schema, path, ctx, meta) {
  const optional = !meta.required && !('default' in schema);
  const sel = h('select', { onchange: ctx.changed },
    optional ? h('option', { value: '' }, '— not set —') : null,
    schema.enum.map((v, i) => h('option', { value: String(i) }, String(v))));
  return {
    el: field(schema, path, meta, sel, ctx),
    get() { return sel.value === '' ? undefined : schema.enum[Number(sel.value)]; },
    set(v) {
      const i = schema.enum.findIndex((e) => JSON.stringify(e) === JSON.stringify(v));
      sel.value = i >= 0 ? String(i) : optional ? '' : '0';
    },
  };
}

function constNode(schema, path, ctx, meta) {
  const value = 'const' in schema ? schema.const : schema.enum[0];
  const el = meta.hidden ? null : field(schema, path, meta,
    h('input', { type: 'text', readonly: true, value: String(value) }), ctx);
  return { el, get: () => value, set() {} };
}

function objectNode(schema, path, ctx, meta) {
  const required = new Set(schema.required || []);
  const hide = new Set(meta.hideKeys || []);
  const children = Object.entries(schema.properties || {}).map(([key, s]) => ({
    key,
    node: buildNode(s, [...path, key], ctx, { key, required: required.has(key), hidden: hide.has(key) }),
  }));
  const body = children.map((c) => c.node.el).filter(Boolean);
  const p = pathString(path);
  let el;
  if (meta.bare) {
    el = h('div', { class: 'object' }, body);
  } else {
    const hint = hintText(schema, ctx.root);
    el = h('fieldset', { class: 'object', 'data-path': p },
      h('legend', {}, meta.label ?? labelText(schema, meta.key),
        meta.required ? h('span', { class: 'req', 'aria-hidden': 'true' }, ' *') : null),
      hint ? h('div', { class: 'hint' }, hint) : null,
      h('div', { class: 'field-error', 'data-error-for': p }),
      body);
    // Rarely changed groups (the sim overrides) start folded; a field error unfolds them.
    if ((ctx.collapsed || []).includes(p)) {
      el = h('details', { class: 'collapsed-object', 'data-collapsed': p, 'data-testid': `collapsed-${p}` },
        h('summary', {}, meta.label ?? labelText(schema, meta.key), h('span', { class: 'muted' }, ' (optional, folded)')), el);
    }
  }
  return {
    el,
    get() {
      const out = {};
      for (const c of children) {
        const v = c.node.get();
        if (v !== undefined) out[c.key] = v;
      }
      if (!meta.required && !meta.bare && !('default' in schema) && Object.keys(out).length === 0) return undefined;
      return out;
    },
    set(v) {
      const obj = isObject(v) ? v : {};
      for (const c of children) c.node.set(obj[c.key]);
      for (const k of Object.keys(obj)) {
        if (!(schema.properties || {})[k]) ctx.warn(`"${pathString([...path, k])}" is not in the form's schema and was left out`);
      }
    },
  };
}

function mapNode(schema, path, ctx, meta) {
  const valueSchema = deref(schema.additionalProperties, ctx.root);
  const vType = typeOfSchema(valueSchema, ctx.root);
  const rows = h('div', { class: 'map-rows' });
  const p = pathString(path);
  const label = meta.label ?? labelText(schema, meta.key);
  const addRow = (k = '', v = undefined) => {
    const keyIn = h('input', { type: 'text', placeholder: 'name_with_unit', 'aria-label': `${label}: name`, spellcheck: 'false', oninput: () => { row.dataset.path = pathString([...path, keyIn.value]); ctx.changed(); } });
    const valIn = vType === 'number' || vType === 'integer'
      ? h('input', { type: 'number', step: vType === 'integer' ? '1' : 'any', 'aria-label': `${label}: value`, oninput: ctx.changed })
      : h('input', { type: 'text', 'aria-label': `${label}: value (JSON)`, oninput: ctx.changed });
    const row = h('div', { class: 'map-row', 'data-path': pathString([...path, k]) }, keyIn, h('span', { 'aria-hidden': 'true' }, '='), valIn,
      h('button', { type: 'button', class: 'small', 'aria-label': `Remove ${label} entry`, onclick: () => { row.remove(); ctx.changed(); } }, 'Remove'));
    keyIn.value = k;
    valIn.value = v === undefined ? '' : vType === 'number' || vType === 'integer' || vType === 'string' ? String(v) : JSON.stringify(v);
    row.keyIn = keyIn;
    row.valIn = valIn;
    rows.append(row);
    return row;
  };
  const addButton = h('button', { type: 'button', class: 'small', 'data-testid': `add-${p}`, onclick: () => { addRow().keyIn.focus(); ctx.changed(); } }, `Add entry`);
  const hint = hintText(schema, ctx.root);
  const el = h('fieldset', { class: 'object map', 'data-path': p },
    h('legend', {}, label, meta.key !== undefined ? h('span', { class: 'key' }, String(meta.key)) : null),
    hint ? h('div', { class: 'hint' }, hint) : null,
    h('div', { class: 'field-error', 'data-error-for': p }),
    rows, addButton);
  const keepEmpty = meta.required || 'default' in schema;
  return {
    el,
    get() {
      const out = {};
      for (const row of rows.children) {
        const k = row.keyIn.value.trim();
        if (!k) continue;
        const rowPath = [...path, k];
        if (k in out) ctx.parseError(rowPath, 'appears twice');
        const raw = row.valIn.value;
        if (vType === 'number' || vType === 'integer') {
          if (raw === '') { ctx.parseError(rowPath, 'needs a value'); continue; }
          out[k] = Number(raw);
        } else if (vType === 'string') {
          out[k] = raw;
        } else {
          try { out[k] = JSON.parse(raw); } catch { ctx.parseError(rowPath, 'is not valid JSON'); }
        }
      }
      return Object.keys(out).length === 0 && !keepEmpty ? undefined : out;
    },
    set(v) {
      rows.replaceChildren();
      if (isObject(v)) for (const [k, x] of Object.entries(v)) addRow(k, x);
    },
  };
}

function listNode(schema, path, ctx, meta, itemType) {
  const numeric = itemType !== 'string';
  const input = h('input', { type: 'text', inputmode: numeric ? 'decimal' : undefined, spellcheck: 'false',
    placeholder: numeric ? 'e.g. 0.5, 1, 2' : 'comma-separated', oninput: ctx.changed });
  const keepEmpty = meta.required || 'default' in schema;
  return {
    el: field({ ...schema, description: [schema.description, 'comma-separated'].filter(Boolean).join(' · ') }, path, meta, input, ctx),
    get() {
      const s = input.value.trim();
      if (!s) return keepEmpty ? [] : undefined;
      const parts = numeric ? s.split(/[\s,;]+/).filter(Boolean) : s.split(',').map((x) => x.trim());
      if (!numeric) return parts;
      return parts.map((tok, i) => {
        const v = Number(tok);
        if (!Number.isFinite(v)) ctx.parseError([...path, i], `"${tok}" is not a number`);
        return v;
      });
    },
    set(v) { input.value = Array.isArray(v) ? v.join(', ') : ''; },
  };
}

function arrayNode(schema, path, ctx, meta) {
  const itemSchema = schema.items || {};
  const list = h('div', { class: 'array-items' });
  let items = [];
  const p = pathString(path);
  const label = meta.label ?? labelText(schema, meta.key);
  const render = (values) => {
    list.replaceChildren();
    items = values.map((v, i) => {
      const node = buildNode(itemSchema, [...path, i], ctx, { label: `${label} ${i + 1}`, required: true });
      node.set(v);
      const box = h('div', { class: 'array-item' }, node.el,
        h('button', { type: 'button', class: 'small', onclick: () => { const vals = items.map((it) => it.get()); vals.splice(i, 1); render(vals); ctx.changed(); } }, `Remove ${label} ${i + 1}`));
      list.append(box);
      return node;
    });
  };
  const el = h('fieldset', { class: 'object array', 'data-path': p },
    h('legend', {}, label, meta.key !== undefined ? h('span', { class: 'key' }, String(meta.key)) : null),
    h('div', { class: 'field-error', 'data-error-for': p }),
    list,
    h('button', { type: 'button', class: 'small', onclick: () => { render([...items.map((it) => it.get()), defaultValue(itemSchema, ctx.root)]); ctx.changed(); } }, `Add ${label}`));
  const keepEmpty = meta.required || 'default' in schema;
  return {
    el,
    get() { const v = items.map((it) => it.get()); return v.length === 0 && !keepEmpty ? undefined : v; },
    set(v) { render(Array.isArray(v) ? v : []); },
  };
}

function jsonNode(schema, path, ctx, meta) {
  const input = h('textarea', { rows: 3, spellcheck: 'false', oninput: ctx.changed });
  return {
    el: field({ ...schema, description: [schema.description, 'JSON'].filter(Boolean).join(' · ') }, path, meta, input, ctx),
    get() {
      if (input.value.trim() === '') return undefined;
      try { return JSON.parse(input.value); } catch (e) { ctx.parseError(path, `is not valid JSON (${e.message})`); return undefined; }
    },
    set(v) { input.value = v === undefined ? '' : JSON.stringify(v, null, 2); },
  };
}

function oneOfNode(schema, path, ctx, meta) {
  const alts = alternatives(schema, ctx.root);
  const disc = (a) => discriminatorOf(a, ctx.root);
  const p = pathString(path);
  const id = newId(ctx.idPrefix);
  const firstDisc = alts.map(disc).find(Boolean);
  // Optional and without a default: "not set" is a choice of its own (and the initial one).
  const optional = !meta.root && !meta.required && !('default' in schema);
  const selectLabel = meta.root ? ctx.rootLabel : firstDisc ? nameOf(firstDisc.key) : 'Kind';
  const select = h('select', {
    id, class: 'oneof-select', 'data-testid': meta.root ? 'plan-type' : `oneof-${p}`,
    onchange: () => { switchTo(select.value === '' ? -1 : Number(select.value), true); ctx.changed(); },
  }, optional ? h('option', { value: '', 'data-value': '' }, '— not set —') : null,
  alts.map((a, i) => h('option', { value: String(i), 'data-value': disc(a)?.value ?? '' }, altLabel(a, i, ctx.root))));
  const desc = h('p', { class: 'alt-description', id: `${id}-desc` });
  select.setAttribute('aria-describedby', `${id}-desc`);
  const body = h('div', { class: 'alt-body' });
  const selectRow = h('div', { class: 'field', 'data-path': meta.root ? '' : `${p}.__kind` },
    h('label', { for: id }, selectLabel, firstDisc && !meta.root ? h('span', { class: 'key' }, firstDisc.key) : null),
    h('div', { class: 'control' }, select, desc));
  const errEl = h('div', { class: 'field-error', 'data-error-for': p });
  const el = meta.root
    ? h('div', { class: 'oneof', 'data-path': p }, errEl, selectRow, body)
    : h('fieldset', { class: 'oneof', 'data-path': p },
      h('legend', {}, meta.label ?? labelText(schema, meta.key), meta.required ? h('span', { class: 'req', 'aria-hidden': 'true' }, ' *') : null,
        meta.key !== undefined ? h('span', { class: 'key' }, String(meta.key)) : null),
      schema.description ? h('div', { class: 'hint' }, schema.description) : null,
      errEl, selectRow, body);

  let index = -1;
  let current = null;
  function switchTo(i, carry) {
    const oldAlt = alts[index];
    const old = carry && current ? current.get() : undefined;
    index = i;
    if (i < 0) {
      select.value = '';
      current = null;
      body.replaceChildren();
      desc.textContent = '';
      return;
    }
    select.value = String(i);
    const alt = alts[i];
    const d = disc(alt);
    current = typeOfSchema(alt, ctx.root) === 'object' && alt.properties
      ? objectNode(alt, path, ctx, { ...meta, bare: true, required: true, hideKeys: d ? [d.key] : [] })
      : buildNode(alt, path, ctx, { ...meta, label: altLabel(alt, i, ctx.root) });
    body.replaceChildren(current.el);
    desc.textContent = alt.description || '';
    let v = defaultValue(alt, ctx.root);
    if (isObject(old) && isObject(v) && oldAlt) {
      for (const [k, s] of Object.entries(alt.properties || {})) {
        if (k === d?.key || !(k in old)) continue;
        const before = (oldAlt.properties || {})[k];
        if (!before || JSON.stringify(before) !== JSON.stringify(s)) continue;
        // An optional field keeps only a complete value: a half-filled one (the previous type
        // required it) would otherwise block the new type's submission.
        if ((alt.required || []).includes(k) || validate(s, old[k], [], ctx.root).length === 0) v[k] = old[k];
      }
    }
    current.set(v);
  }
  switchTo(optional ? -1 : 0, false);
  return {
    el,
    get() { return current ? current.get() : undefined; },
    set(v) {
      const i = v === undefined ? (optional ? -1 : 0) : matchAlternative(schema, v, ctx.root);
      if (i !== index) switchTo(i, false);
      if (current) current.set(v === undefined ? defaultValue(alts[i], ctx.root) : v);
    },
  };
}

/**
 * createForm(schema, {onChange, idPrefix, rootLabel, testid}) ->
 *   {element, getValue(), setValue(v), validate(), showErrors(errors), clearErrors(),
 *    focusField(path), warnings()}
 * errors: [{path: [..] | "a.b", message}]; validate() shows and returns them.
 */
export function createForm(schema, { onChange = () => {}, idPrefix = 'f', rootLabel = 'Kind', testid, collapsed = [] } = {}) {
  let quiet = true;
  const parseErrors = [];
  const warnings = [];
  const ctx = {
    idPrefix, rootLabel, root: schema, collapsed,
    changed: () => { if (!quiet) onChange(); },
    parseError: (path, message) => parseErrors.push({ path, message }),
    warn: (m) => warnings.push(m),
  };
  const summary = h('div', { class: 'error-summary', role: 'alert', tabindex: '-1', 'data-testid': 'form-errors', hidden: true });
  const top = deref(schema, schema);
  const type = typeOfSchema(top, schema);
  const root = Array.isArray(top.oneOf) || type !== 'object' || !top.properties
    ? buildNode(schema, [], ctx, { root: true, required: true, label: rootLabel })
    : objectNode(top, [], ctx, { root: true, bare: true, required: true });
  const element = h('div', { class: 'jsf', 'data-testid': testid }, summary, root.el);
  root.set(defaultValue(schema));
  quiet = false;

  function getValue() {
    parseErrors.length = 0;
    return root.get();
  }

  function errorTarget(pathStr) {
    const segs = pathStr ? pathStr.split('.') : [];
    for (let n = segs.length; n >= 0; n--) {
      const p = segs.slice(0, n).join('.');
      const el = element.querySelector(`.field-error[data-error-for="${CSS.escape(p)}"]`);
      if (el) return { el, exact: n === segs.length, path: p };
    }
    return null;
  }

  function clearErrors() {
    summary.hidden = true;
    summary.replaceChildren();
    element.querySelectorAll('.field-error').forEach((e) => { e.textContent = ''; });
    element.querySelectorAll('[aria-invalid]').forEach((e) => e.removeAttribute('aria-invalid'));
    element.querySelectorAll('.invalid').forEach((e) => e.classList.remove('invalid'));
  }

  function focusField(pathStr) {
    const t = errorTarget(pathStr);
    const wrapper = t?.el.closest('[data-path]');
    const input = wrapper?.querySelector('input:not([type=hidden]), select, textarea');
    const folded = t?.el.closest('details.collapsed-object');
    if (folded) folded.open = true;
    if (input) { input.focus(); input.scrollIntoView({ block: 'center' }); }
  }

  function showErrors(errors) {
    clearErrors();
    if (!errors.length) return 0;
    const items = [];
    for (const e of errors) {
      const p = Array.isArray(e.path) ? pathString(e.path) : normalizeField(e.path) ?? '';
      const t = errorTarget(p);
      if (t) {
        const msg = t.exact ? e.message : `${p.slice(t.path.length).replace(/^\./, '')} ${e.message}`;
        t.el.textContent = t.el.textContent ? `${t.el.textContent}; ${msg}` : msg;
        const wrapper = t.el.closest('[data-path]');
        const folded = t.el.closest('details.collapsed-object');
        if (folded) folded.open = true;
        wrapper?.classList.add('invalid');
        wrapper?.querySelector('input, select, textarea')?.setAttribute('aria-invalid', 'true');
      }
      const label = t?.el.closest('[data-path]')?.querySelector('label, legend')?.firstChild?.textContent || p || 'plan';
      items.push(h('li', {}, h('button', { type: 'button', onclick: () => focusField(p) }, `${label.trim()}${p ? ` (${p})` : ''}`), `: ${e.message}`));
    }
    summary.replaceChildren(h('strong', {}, `${errors.length} problem${errors.length > 1 ? 's' : ''} in the form`), h('ul', {}, items));
    summary.hidden = false;
    return errors.length;
  }

  function check() {
    const value = getValue();
    const errors = [...parseErrors, ...(value === undefined ? [{ path: [], message: 'is empty' }] : validate(schema, value))];
    showErrors(errors);
    return errors;
  }

  return {
    element,
    getValue,
    setValue(v) { warnings.length = 0; quiet = true; root.set(v); quiet = false; onChange(); },
    validate: check,
    showErrors,
    clearErrors,
    focusField,
    focusSummary() { if (!summary.hidden) summary.focus(); },
    warnings: () => [...warnings],
  };
}
